#pragma once
// The simulator: the paper's six test objects as parametric shapes (signed distance functions)
// with their real dimensions, on a table, seen by the hand camera along an approach, with the
// sensor noise of Sec. IV's hand: 8x8 ToF, IMU orientation, segmentation errors. It produces
// Recordings (recording.h), so a simulated set and a real recording are interchangeable.
//
// Noise model (stated, physically plausible, not tuned to the result):
//  - ToF: each zone reads the nearest surface over a 6 x 6 ray sub-grid of the zone, plus Gaussian
//    noise of sigma = max(tofSigmaMm, tofSigmaRel * distance): 3 mm / 3 %, the accuracy class of
//    miniature multizone ToF sensors (e.g. ST VL53L5CX, "±5 %" outside its best range);
//  - IMU: the orientation is perturbed by a rotation whose axis-angle vector has Gaussian
//    components of sigma imuSigmaDeg = 1.5 degrees (9-axis fusion heading/tilt accuracy);
//  - segmentation: the mask boundary moves by a smooth random field of sigma maskJitterPx
//    (2 px at 320 x 240, scaled with the width), which gives mask IoUs near the paper's 0.85-0.96;
//  - image: Lambert shading plus Gaussian pixel noise of sigma 3 grey levels.

#include <handeye/common/result.h>
#include <handeye/mesh/recording.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace handeye::mesh {

/// A test object: its signed distance (mm, object frame: z up, bounding-box centre at the origin,
/// resting on the table plane z = -halfExtent.z) and how it looks.
struct SimObject {
  std::string name;
  std::string dimensions;  ///< e.g. "97 x 50 x 82 mm (YCB 010 potted meat can)"
  Vec3 halfExtent = Vec3::Zero();
  Vec3 colourBgr = Vec3::Zero();  ///< 0..255
  std::function<double(const Vec3&)> sdf;
};

/// banana, spam, showergel, pitcher, bowl, hammer (the paper's order of Sec. VII).
const std::vector<std::string>& objectNames();
/// One object; an unknown name lists the known ones.
Result<SimObject> simObject(const std::string& name);

struct SimParams {
  std::string object = "banana";
  int views = 2;                 ///< 1..5 along the approach (the paper: mostly 2)
  int width = 320, height = 240; ///< 320x240 or 88x72
  double hfovDeg = 60;           ///< horizontal field of view of the hand camera
  std::uint64_t seed = 1;
  double tofSigmaMm = 3, tofSigmaRel = 0.03;
  double imuSigmaDeg = 1.5;
  double maskJitterPx = 2.0;     ///< at 320 pixels width
  int groundTruthPoints = 3000;
  int approachFrames = 12;       ///< frames after the last view down to 20 mm
};

/// Simulates one grasp approach of params.object. Errors: unknown object, views outside 1..5,
/// image size below 32 x 24.
Result<Recording> simulate(const SimParams& params, const std::string& name);

/// Ground-truth mask and depth of a camera pose (for tests): renders the object.
struct SimFrame {
  cv::Mat image, mask;
  DepthGrid depth{};
};
SimFrame renderFrame(const SimObject& object, double yaw, const Eigen::Matrix3d& cameraToWorld,
                     const Vec3& cameraPosition, const Intrinsics& k, int width, int height);

}  // namespace handeye::mesh
