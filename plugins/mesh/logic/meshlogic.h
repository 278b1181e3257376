#pragma once
// The mesh plugin's headless operations over a project: recordings in and out of MeshStore,
// fusion of a recording's views into a stored mesh, evaluation against the ground truth, the
// inspection scene, diameters and the grasp replay. The CLI (meshcommands) and the page call these.

#include <handeye/common/result.h>
#include <handeye/mesh/fusion.h>
#include <handeye/mesh/grasp.h>
#include <handeye/mesh/metrics.h>
#include <handeye/mesh/recording.h>
#include <handeye/mesh/view.h>
#include <handeye/meshvtk/render.h>
#include <handeye/project/project.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace handeye::meshplugin {

using project::Id;

/// Stores a recording (PNG-encoded views). source: "simulated" or "imported".
Result<Id> storeRecording(project::Project& p, const mesh::Recording& rec, const std::string& source);

/// A recording stored by importRecordings().
struct ImportedRecording {
  Id id = 0;
  std::string name, object;
  std::size_t views = 0, groundTruthPoints = 0;
};
/// Imports `dir`: one recording folder (images/, masks/, views.csv, optionally
/// ground_truth.xyz, gt_masks/, approach.csv, recording.json) or a folder of them, in name
/// order. Every folder is read and checked first, then all are stored in one transaction: a bad
/// folder is an error naming it and stores nothing. A recording is named after its folder.
Result<std::vector<ImportedRecording>> importRecordings(project::Project& p, const std::filesystem::path& dir);

/// Reads a stored recording back into core/mesh's form.
Result<mesh::Recording> loadRecording(project::Project& p, Id recording);

/// A stored mesh decoded.
struct LoadedMesh {
  project::MeshRecord record;
  mesh::TriMesh mesh;
  std::vector<mesh::MeshPoint> points;
  std::vector<meshvtk::CameraPose> cameras;
};
Result<LoadedMesh> loadMesh(project::Project& p, Id mesh);

/// What a fusion of one recording produced.
struct FuseOutcome {
  Id meshId = 0;
  std::string recording;
  mesh::Method method = mesh::Method::Paper;
  int views = 0;        ///< views that gave points
  int points = 0;
  int triangles = 0;
  double ms = 0;        ///< per-view analysis and fusion, wall clock
  std::vector<std::string> rejected;  ///< one line per rejected view
};

/// Runs the per-view step on the views kept by the pi/8 rule, fuses and stores the mesh. A
/// recording whose views give fewer than 4 non-coplanar points is an error naming the recording
/// and the rejected views.
Result<FuseOutcome> fuseRecording(project::Project& p, Id recording, mesh::Method method,
                                  const mesh::ViewParams& params = {});

/// The points of a recording's usable views (the fusion input), for baselines and tests.
Result<std::vector<mesh::MeshPoint>> recordingPoints(const mesh::Recording& rec,
                                                     const mesh::ViewParams& params,
                                                     std::vector<std::string>* rejected,
                                                     std::vector<meshvtk::CameraPose>* cameras);

/// e_mean of a mesh against its recording's ground truth (stored as an evaluation), plus the
/// mask IoU where ground-truth masks exist (< 0 when none) and the single-view baseline (the
/// hull of the first usable view's points; < 0 when there is none).
struct EvaluateOutcome {
  Id evaluationId = 0;
  Id meshId = 0;
  std::string recording, object, method;
  mesh::SphereError error;
  double maskIou = -1;
  double baselineSingleView = -1;
  int views = 0, points = 0, triangles = 0;
  double ms = 0;
};
/// "recording 'x' has no ground truth" when there is none to compare with.
Result<EvaluateOutcome> evaluateMesh(project::Project& p, Id mesh);

/// The inspection scene of a mesh: mesh, input points, cameras, the ground truth moved so its
/// bounding-box centre sits on the mesh's (the paper positions it by hand; views.csv carries no
/// positions), and the heat-map sphere when there is a ground truth.
Result<meshvtk::MeshScene> meshScene(project::Project& p, Id mesh);

/// d, d_GT and e per direction of the nPhi x nZ grid (d_GT and e < 0 without ground truth).
struct DiameterRow {
  double phi = 0, theta = 0, d = 0, dGt = -1, e = -1;
};
Result<std::vector<DiameterRow>> diameterTable(project::Project& p, Id mesh, int nPhi = 16, int nZ = 8);

/// The grasp controller replayed on the recording's approach (approach.csv), or on its views
/// (distance: the ToF zone at the image centre) when it has none.
Result<std::vector<mesh::GraspRow>> graspReplay(project::Project& p, Id mesh, const mesh::GraspParams& params = {});

/// The newest mesh of each recording for a method (recording name order).
Result<std::vector<project::MeshRecord>> latestMeshes(project::Project& p, const std::string& method);

}  // namespace handeye::meshplugin
