#pragma once
// The mesh plugin's storage in a project file (schema version 5, its own migration step):
// mesh_recordings (one per recorded or simulated grasp, with its ground-truth cloud and approach),
// mesh_views (mask, image, 8x8 ToF grid, orientation, intrinsics per view), mesh_meshes (fused
// meshes with their input points and camera poses) and mesh_evaluations (e_mean and the per-
// direction errors). Everything is insert-only (triggers refuse updates). MeshStore works on its
// Project's connection and transactions, like RunStore.

#include <handeye/common/result.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace handeye::project {

using Id = std::int64_t;
class Project;

/// One view as stored: PNG bytes and numbers (core/mesh decodes them).
struct MeshViewRecord {
  Id id = 0;
  int view = 0;
  double qw = 1, qx = 0, qy = 0, qz = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  std::array<double, 64> depth{};       ///< ToF zones row-major (NaN kept)
  std::vector<std::uint8_t> imagePng;
  std::vector<std::uint8_t> maskPng;
  std::vector<std::uint8_t> gtMaskPng;  ///< empty when there is no ground-truth mask
};

struct MeshRecordingRecord {
  Id id = 0;
  std::string name;     ///< unique, the recording's folder name
  std::string object;   ///< object class (banana, ...)
  std::string source;   ///< "simulated" or "imported"
  std::string metaJson = "{}";
  std::string approachJson = "[]";  ///< [[frame, qw, qx, qy, qz, distance_mm], ...]
  std::vector<float> groundTruth;   ///< x y z triples in mm, empty when unknown
  int views = 0;                    ///< set when listed
  std::string created;
};

struct MeshRecord {
  Id id = 0;
  Id recording = 0;
  std::string recordingName;  ///< set when read
  std::string method;         ///< "paper" or "hull"
  int views = 0;              ///< views that gave points
  int points = 0;             ///< input points
  int triangles = 0;
  double ms = 0;              ///< fusion wall time
  std::string paramsJson = "{}";    ///< parameters and rejected views
  std::vector<double> inputPoints;  ///< x y z kind view per input point (kind 0 = surface)
  std::vector<double> cameras;      ///< x y z qw qx qy qz per used view (object frame)
  std::vector<double> vertices;     ///< x y z per vertex
  std::vector<std::int32_t> faces;  ///< a b c per triangle
  std::string created;
};

struct MeshEvaluationRecord {
  Id id = 0;
  Id mesh = 0;
  double eMean = 0, eMin = 0, eMax = 0, quadratureError = 0;
  int nPhi = 0, nZ = 0;
  double maskIou = -1;            ///< < 0 when no ground-truth mask
  std::string detailJson = "{}";
  std::vector<float> sphere;      ///< e per direction of the nPhi x nZ grid
  std::string created;
};

/// Typed access to the mesh tables; a light view (`project.meshStore()`), not thread-safe.
/// On a project of schema version < 5 opened read-only every call fails with "... has schema
/// version N without mesh tables; open it writable to upgrade it".
class MeshStore {
 public:
  explicit MeshStore(Project& project) : m_project(project) {}

  /// Stores a recording and its views in one transaction; a taken name is "recording 'x'
  /// already exists", no views is an error.
  Result<Id> addRecording(const MeshRecordingRecord& rec, const std::vector<MeshViewRecord>& views);
  /// All recordings (without ground truth), by name.
  Result<std::vector<MeshRecordingRecord>> recordings();
  /// One recording with its ground truth, by id or name ("recording 'x' does not exist").
  Result<MeshRecordingRecord> recording(Id id);
  Result<MeshRecordingRecord> recordingByName(const std::string& name);
  /// The views of a recording with their blobs, by view number.
  Result<std::vector<MeshViewRecord>> views(Id recording);

  /// Stores a fused mesh.
  Result<Id> addMesh(const MeshRecord& mesh);
  /// Meshes without their arrays, oldest first; recording 0 = all.
  Result<std::vector<MeshRecord>> meshes(Id recording = 0);
  /// One mesh with its arrays ("mesh 42 does not exist").
  Result<MeshRecord> mesh(Id id);

  /// Stores an evaluation of a mesh.
  Result<Id> addEvaluation(const MeshEvaluationRecord& e);
  /// The newest evaluation of a mesh, with its sphere; nullopt when it has none.
  Result<std::optional<MeshEvaluationRecord>> latestEvaluation(Id mesh);

  /// Whether the project has these tables (schema 5 on); an older file opened read-only has not.
  bool hasTables() const;

 private:
  Result<void> requireWritable(const std::string& action) const;
  Result<void> requireTables(const std::string& action) const;
  sqlite3* db() const;
  Project& m_project;
};

}  // namespace handeye::project
