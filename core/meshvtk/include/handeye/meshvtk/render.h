#pragma once
// The mesh inspection picture (Fig. 9 of the paper, plus the inputs): the estimated mesh (grey
// surface, black edges), the ground-truth cloud (blue points), surface points (filled red
// spheres) and uncertain points (orange wireframe cubes), the camera poses (green cones pointing
// along their optical axes) and the heat-map sphere of e(phi, theta) beside the object with its
// colour bar, with a legend of what is shown in the top-left corner. Rendered offscreen with VTK into a cv::Mat, the same picture for `mesh render` and
// the GUI page.

#include <handeye/common/result.h>
#include <handeye/mesh/geometry.h>

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace handeye::meshvtk {

struct CameraPose {
  mesh::Vec3 position = mesh::Vec3::Zero();  ///< object frame, mm
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< camera in world
};

struct MeshScene {
  mesh::TriMesh mesh;
  std::vector<mesh::Vec3> groundTruth;     ///< shown as it is (already placed in the mesh frame)
  std::vector<mesh::MeshPoint> points;     ///< fusion input
  std::vector<CameraPose> cameras;
  int sphereNPhi = 0, sphereNZ = 0;        ///< grid of sphereErrors (metrics.h sphereGrid)
  std::vector<double> sphereErrors;        ///< e per direction; empty: no heat-map sphere
  std::string caption;                     ///< text in the bottom-left corner
};

struct RenderParams {
  int width = 1024, height = 768;
  double azimuthDeg = 35, elevationDeg = 25;  ///< camera turned about the scene's centre
  double zoom = 1.0;
  bool showCameras = true;
};

/// What a click at pixel (x, y) (top-left origin) of a picture hit.
struct PickResult {
  bool hit = false;
  std::string what;   ///< "mesh", "ground truth", "surface point", "uncertain point", "camera", "sphere"
  mesh::Vec3 position = mesh::Vec3::Zero();
  double sphereError = -1;  ///< e at the picked direction when the sphere was hit
};

/// A reusable offscreen renderer (keeps its VTK window; needs ensureDisplay()).
class SceneRenderer {
 public:
  SceneRenderer();
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// Builds the VTK pipeline for a scene (replaces the previous one).
  Result<void> setScene(const MeshScene& scene);
  /// Renders to a BGR image of params' size; an error when there is no display or no OpenGL.
  Result<cv::Mat> render(const RenderParams& params);
  /// Picks what is under pixel (x, y) of the last render.
  Result<PickResult> pick(int x, int y);

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

/// One picture of a scene (ensureDisplay() + SceneRenderer), e.g. for `mesh render`.
Result<cv::Mat> renderScene(const MeshScene& scene, const RenderParams& params = {});

}  // namespace handeye::meshvtk
