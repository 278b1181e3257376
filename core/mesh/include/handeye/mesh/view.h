#pragma once
// Sec. V.B, per view: mask -> opening -> centroid, principal axes, axis end points -> depth from
// the 8x8 ToF grid -> millimetres -> points in the object frame. And the pi/8 view rule.
//
// Conventions (README "Mesh recordings"): the quaternion is the camera's orientation in the world
// (its matrix has as columns the camera's x = image right, y = image down, z = optical axis in
// world coordinates); ToF zone (row J, column I) covers the angles atan2(y, z) (rows) and
// atan2(x, z) (columns) of a 45 degree field centred on the optical axis, split 8 x 8, and holds the
// distance in mm from the camera to the nearest surface seen in it.

#include <handeye/common/result.h>
#include <handeye/mesh/geometry.h>

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace handeye::mesh {

/// Pinhole intrinsics in pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// The ToF sensor's 8 x 8 zones, row-major: zones[J * 8 + I] is row J, column I (mm; 0, negative
/// or NaN mark an invalid zone).
using DepthGrid = std::array<double, 64>;

/// The ToF field of view (Sec. IV's sensor: 45 degrees, 8 x 8 zones).
inline constexpr double kTofFieldRad = 45.0 * 3.14159265358979323846 / 180.0;
inline constexpr int kTofZones = 8;

/// One recorded view as the pipeline needs it.
struct ViewInput {
  int index = 0;                 ///< view number (K of view_K)
  cv::Mat mask;                  ///< CV_8UC1, non-zero = object
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< camera in world
  Intrinsics intrinsics;
  DepthGrid depth{};
};

/// Which depth turns pixels into millimetres (the ToF reads the distance to the front surface).
/// "tof" / "centre" on the command line.
enum class DepthModel {
  Tof,     ///< Sec. V.B literally: lengths at the ToF distance; the centre h3 behind the front
  Centre,  ///< lengths at the estimated centre depth Z_c = Z_front / (1 - k / f), see view.cpp
};

/// Parameters of the per-view step (defaults: the paper's, except the depth model: Centre was
/// chosen on simulated seed set A and confirmed on the held-out set B, README "Mesh plugin").
struct ViewParams {
  DepthModel depthModel = DepthModel::Centre;
  int erosions = 2;           ///< Sec. V.B: two erosions ...
  int dilations = 2;          ///< ... and two dilations (3 x 3 cross)
  double sampleStep = 0.5;    ///< pixels between samples along an axis
  int minPixels = 12;         ///< fewer object pixels after the opening: the view is rejected
  int maxCutEnds = 2;         ///< more axis ends cut by the border than this: rejected
};

/// Everything the per-view step found (for inspection and tests).
struct ViewAnalysis {
  int index = 0;
  int pixels = 0;                        ///< object pixels after the opening
  Eigen::Vector2d centroid{0, 0};        ///< pixels
  std::array<Eigen::Vector2d, 2> axes;   ///< unit principal axes, major first
  /// Pixel distance from the centroid to the mask's end along +axis / -axis: [axis][0 = +, 1 = -].
  std::array<std::array<double, 2>, 2> reach{};
  std::array<std::array<bool, 2>, 2> cut{};  ///< that end reached the image border
  bool touchesBorder = false;
  int tofRow = 0, tofCol = 0;            ///< the zone used
  double tofMm = 0;                      ///< its reading
  double centreDepthMm = 0;              ///< z of the estimated object centre, camera frame
  Vec3 centreCamera = Vec3::Zero();      ///< the object centre in the camera frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< camera -> world
  Vec3 cameraPosition = Vec3::Zero();    ///< in the object frame (origin = object centre)
  std::vector<MeshPoint> points;         ///< object frame: 4 axis ends + 2 along the view
};

/// "tof" / "centre"; parseDepthModel lists both on an unknown name.
const char* depthModelName(DepthModel m);
Result<DepthModel> parseDepthModel(const std::string& name);

/// The 3 x 3 cross opening (erosions then dilations) of a mask, as 0 / 255.
cv::Mat openMask(const cv::Mat& mask, int erosions, int dilations);

/// The ToF zone (row, column) that sees the pixel (u, v); pixels outside the ToF field clamp to
/// the nearest border zone.
std::array<int, 2> tofZone(const Intrinsics& k, double u, double v);

/// Runs Sec. V.B on one view. A view that cannot give points is an error whose message says why,
/// naming the view: "view 3: mask is empty after the opening (2 erosions, 2 dilations)", "view 3:
/// object touches all four image borders", "view 3: quaternion has length 0.87, expected 1",
/// "view 3: no valid ToF zone at the object centre (zone 4,3 reads nan)" ... An invalid centre
/// zone falls back to the nearest valid zone of its 3 x 3 neighbourhood (documented degenerate
/// case); never a NaN in the output.
Result<ViewAnalysis> analyseView(const ViewInput& view, const ViewParams& params = {});

/// Angle in radians between two orientations.
double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

/// Sec. V.B: indices of the views to keep, the first always, then each one whose orientation
/// turned by more than `minAngle` (pi/8) since the last kept one.
std::vector<int> selectViews(const std::vector<Eigen::Quaterniond>& orientations,
                             double minAngle = 3.14159265358979323846 / 8.0);

}  // namespace handeye::mesh
