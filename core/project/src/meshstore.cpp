// MeshStore: the mesh plugin's tables (schema v5), in their own store like RunStore.

#include <handeye/project/meshstore.h>
#include <handeye/project/project.h>

#include "schema.h"
#include "statement.h"

#include <sqlite3.h>

#include <cstring>
#include <string>

namespace handeye::project {

using detail::Statement;

namespace detail {
namespace {

#define HANDEYE_NOW "(strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))"

// v5: mesh recordings, views, meshes, evaluations; all insert-only.
const char* const kV5 = R"sql(
CREATE TABLE mesh_recordings (
  id        INTEGER PRIMARY KEY,
  name      TEXT    NOT NULL UNIQUE CHECK (length(trim(name)) > 0),
  object    TEXT    NOT NULL CHECK (length(object) > 0),
  source    TEXT    NOT NULL CHECK (source IN ('simulated', 'imported')),
  meta      TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(meta)),
  approach  TEXT    NOT NULL DEFAULT '[]' CHECK (json_valid(approach)),
  created   TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  ground_truth BLOB  -- float32 x y z triples (mm), NULL when unknown
);

CREATE TABLE mesh_views (
  id            INTEGER PRIMARY KEY,
  recording_id  INTEGER NOT NULL REFERENCES mesh_recordings (id) ON DELETE CASCADE,
  view          INTEGER NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  fx REAL NOT NULL CHECK (fx > 0), fy REAL NOT NULL CHECK (fy > 0), cx REAL NOT NULL, cy REAL NOT NULL,
  width   INTEGER NOT NULL CHECK (width > 0),
  height  INTEGER NOT NULL CHECK (height > 0),
  depth   BLOB NOT NULL CHECK (length(depth) = 512),  -- 64 float64, NaN kept
  image   BLOB NOT NULL,
  mask    BLOB NOT NULL,
  gt_mask BLOB,
  UNIQUE (recording_id, view)
);

CREATE TABLE mesh_meshes (
  id            INTEGER PRIMARY KEY,
  recording_id  INTEGER NOT NULL REFERENCES mesh_recordings (id) ON DELETE CASCADE,
  method        TEXT    NOT NULL CHECK (method IN ('paper', 'hull')),
  views         INTEGER NOT NULL,
  points        INTEGER NOT NULL,
  triangles     INTEGER NOT NULL,
  ms            REAL    NOT NULL,
  params        TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(params)),
  created       TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  input     BLOB NOT NULL,  -- float64 x y z kind view per input point
  cameras   BLOB NOT NULL,  -- float64 x y z qw qx qy qz per view
  vertices  BLOB NOT NULL,  -- float64 x y z
  faces     BLOB NOT NULL   -- int32 a b c
);
CREATE INDEX mesh_meshes_by_recording ON mesh_meshes (recording_id, id);

CREATE TABLE mesh_evaluations (
  id                INTEGER PRIMARY KEY,
  mesh_id           INTEGER NOT NULL REFERENCES mesh_meshes (id) ON DELETE CASCADE,
  e_mean            REAL    NOT NULL,
  e_min             REAL    NOT NULL,
  e_max             REAL    NOT NULL,
  quadrature_error  REAL    NOT NULL,
  n_phi             INTEGER NOT NULL,
  n_z               INTEGER NOT NULL,
  mask_iou          REAL,
  detail            TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(detail)),
  created           TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  sphere            BLOB    NOT NULL  -- float32 e per direction
);
CREATE INDEX mesh_evaluations_by_mesh ON mesh_evaluations (mesh_id, id);

CREATE TRIGGER mesh_recordings_are_append_only BEFORE UPDATE ON mesh_recordings
  BEGIN SELECT RAISE(ABORT, 'mesh recordings are never rewritten'); END;
CREATE TRIGGER mesh_views_are_append_only BEFORE UPDATE ON mesh_views
  BEGIN SELECT RAISE(ABORT, 'mesh views are never rewritten'); END;
CREATE TRIGGER mesh_meshes_are_append_only BEFORE UPDATE ON mesh_meshes
  BEGIN SELECT RAISE(ABORT, 'meshes are never rewritten'); END;
CREATE TRIGGER mesh_evaluations_are_append_only BEFORE UPDATE ON mesh_evaluations
  BEGIN SELECT RAISE(ABORT, 'mesh evaluations are never rewritten'); END;
)sql";

#undef HANDEYE_NOW

}  // namespace

const char* meshStoreMigration() { return kV5; }

}  // namespace detail

namespace {

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

template <class T>
std::vector<T> blobAs(const Statement& s, int col) {
  const auto bytes = s.blob(col);
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

template <class T>
void bindVector(Statement& s, int i, const std::vector<T>& v) {
  static const std::uint8_t empty = 0;
  s.bindBlob(i, v.empty() ? static_cast<const void*>(&empty) : v.data(), v.size() * sizeof(T));
}

constexpr const char* kRecordingColumns =
    "SELECT r.id, r.name, r.object, r.source, r.meta, r.approach, r.created, "
    "(SELECT count(*) FROM mesh_views v WHERE v.recording_id = r.id) ";

MeshRecordingRecord readRecording(const Statement& s) {
  MeshRecordingRecord r;
  r.id = s.int64(0);
  r.name = s.text(1);
  r.object = s.text(2);
  r.source = s.text(3);
  r.metaJson = s.text(4);
  r.approachJson = s.text(5);
  r.created = s.text(6);
  r.views = s.int32(7);
  return r;
}

constexpr const char* kMeshColumns =
    "SELECT m.id, m.recording_id, r.name, m.method, m.views, m.points, m.triangles, m.ms, m.params, "
    "m.created ";

MeshRecord readMesh(const Statement& s) {
  MeshRecord m;
  m.id = s.int64(0);
  m.recording = s.int64(1);
  m.recordingName = s.text(2);
  m.method = s.text(3);
  m.views = s.int32(4);
  m.points = s.int32(5);
  m.triangles = s.int32(6);
  m.ms = s.real(7);
  m.paramsJson = s.text(8);
  m.created = s.text(9);
  return m;
}

}  // namespace

sqlite3* MeshStore::db() const { return m_project.handle(); }

Result<void> MeshStore::requireWritable(const std::string& action) const {
  if (m_project.readOnly())
    return fail(action + ": project " + quoted(m_project.path()) + " is open read-only");
  return success();
}

bool MeshStore::hasTables() const { return m_project.schemaVersion() >= 5; }

Result<void> MeshStore::requireTables(const std::string& action) const {
  if (!hasTables())
    return fail(action + ": project " + quoted(m_project.path()) + " has schema version " +
                std::to_string(m_project.schemaVersion()) + " without mesh tables; open it writable to upgrade it");
  return success();
}

Result<Id> MeshStore::addRecording(const MeshRecordingRecord& rec, const std::vector<MeshViewRecord>& views) {
  const std::string action = "cannot store recording '" + rec.name + "'";
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(tables, requireTables(action));
  if (views.empty()) return fail(action + ": it has no views");
  if (rec.source != "simulated" && rec.source != "imported")
    return fail(action + ": source must be simulated or imported");
  Id id = 0;
  HANDEYE_TRY(done, m_project.transaction([&]() -> Result<void> {
    {
      HANDEYE_TRY(exists, Statement::prepare(db(), "SELECT 1 FROM mesh_recordings WHERE name = ?1", action));
      exists->bind(1, rec.name);
      HANDEYE_TRY(row, exists->step());
      if (*row) return fail("recording '" + rec.name + "' already exists");
    }
    HANDEYE_TRY(s, Statement::prepare(db(),
                                       "INSERT INTO mesh_recordings (name, object, source, meta, approach, "
                                       "ground_truth) VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING id",
                                       action));
    s->bind(1, rec.name).bind(2, rec.object).bind(3, rec.source);
    s->bind(4, rec.metaJson.empty() ? std::string("{}") : rec.metaJson);
    s->bind(5, rec.approachJson.empty() ? std::string("[]") : rec.approachJson);
    if (!rec.groundTruth.empty()) bindVector(*s, 6, rec.groundTruth);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    HANDEYE_TRY(finished, s->run());
    for (const auto& view : views) {
      // One statement per view: a view without a ground-truth mask leaves gt_mask unbound (NULL).
      HANDEYE_TRY(v, Statement::prepare(db(),
                                         "INSERT INTO mesh_views (recording_id, view, qw, qx, qy, qz, fx, fy, cx, "
                                         "cy, width, height, depth, image, mask, gt_mask) VALUES (?1, ?2, ?3, ?4, "
                                         "?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)",
                                         action));
      v->bind(1, id).bind(2, view.view).bind(3, view.qw).bind(4, view.qx).bind(5, view.qy).bind(6, view.qz);
      v->bind(7, view.fx).bind(8, view.fy).bind(9, view.cx).bind(10, view.cy);
      v->bind(11, view.width).bind(12, view.height);
      v->bindBlob(13, view.depth.data(), sizeof(double) * 64);
      bindVector(*v, 14, view.imagePng);
      bindVector(*v, 15, view.maskPng);
      if (!view.gtMaskPng.empty()) bindVector(*v, 16, view.gtMaskPng);
      HANDEYE_TRY(ran, v->run());
    }
    return success();
  }));
  return id;
}

Result<std::vector<MeshRecordingRecord>> MeshStore::recordings() {
  HANDEYE_TRY(tables, requireTables("cannot list recordings"));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kRecordingColumns) + "FROM mesh_recordings r ORDER BY r.name",
                                     "cannot list recordings"));
  std::vector<MeshRecordingRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readRecording(*s));
  }
  return out;
}

Result<MeshRecordingRecord> MeshStore::recording(Id id) {
  HANDEYE_TRY(tables, requireTables("cannot read recording " + std::to_string(id)));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kRecordingColumns) + ", r.ground_truth FROM mesh_recordings r WHERE r.id = ?1",
                                     "cannot read recording " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("recording " + std::to_string(id) + " does not exist");
  MeshRecordingRecord r = readRecording(*s);
  if (!s->isNull(8)) r.groundTruth = blobAs<float>(*s, 8);
  return r;
}

Result<MeshRecordingRecord> MeshStore::recordingByName(const std::string& name) {
  HANDEYE_TRY(tables, requireTables("cannot read recording '" + name + "'"));
  HANDEYE_TRY(s, Statement::prepare(db(), "SELECT id FROM mesh_recordings WHERE name = ?1",
                                     "cannot read recording '" + name + "'"));
  s->bind(1, name);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("recording '" + name + "' does not exist");
  return recording(s->int64(0));
}

Result<std::vector<MeshViewRecord>> MeshStore::views(Id recording) {
  const std::string action = "cannot read the views of recording " + std::to_string(recording);
  HANDEYE_TRY(tables, requireTables(action));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                     "SELECT id, view, qw, qx, qy, qz, fx, fy, cx, cy, width, height, depth, "
                                     "image, mask, gt_mask FROM mesh_views WHERE recording_id = ?1 ORDER BY view",
                                     action));
  s->bind(1, recording);
  std::vector<MeshViewRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    MeshViewRecord v;
    v.id = s->int64(0);
    v.view = s->int32(1);
    v.qw = s->real(2), v.qx = s->real(3), v.qy = s->real(4), v.qz = s->real(5);
    v.fx = s->real(6), v.fy = s->real(7), v.cx = s->real(8), v.cy = s->real(9);
    v.width = s->int32(10), v.height = s->int32(11);
    const auto depth = blobAs<double>(*s, 12);
    for (std::size_t i = 0; i < 64 && i < depth.size(); ++i) v.depth[i] = depth[i];
    v.imagePng = s->blob(13);
    v.maskPng = s->blob(14);
    if (!s->isNull(15)) v.gtMaskPng = s->blob(15);
    out.push_back(std::move(v));
  }
  return out;
}

Result<Id> MeshStore::addMesh(const MeshRecord& m) {
  const std::string action = "cannot store a mesh of recording " + std::to_string(m.recording);
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(tables, requireTables(action));
  if (m.method != "paper" && m.method != "hull") return fail(action + ": method must be paper or hull");
  Id id = 0;
  HANDEYE_TRY(done, m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(db(),
                                       "INSERT INTO mesh_meshes (recording_id, method, views, points, triangles, "
                                       "ms, params, input, cameras, vertices, faces) VALUES (?1, ?2, ?3, ?4, ?5, "
                                       "?6, ?7, ?8, ?9, ?10, ?11) RETURNING id",
                                       action));
    s->bind(1, m.recording).bind(2, m.method).bind(3, m.views).bind(4, m.points).bind(5, m.triangles);
    s->bind(6, m.ms).bind(7, m.paramsJson.empty() ? std::string("{}") : m.paramsJson);
    bindVector(*s, 8, m.inputPoints);
    bindVector(*s, 9, m.cameras);
    bindVector(*s, 10, m.vertices);
    bindVector(*s, 11, m.faces);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::vector<MeshRecord>> MeshStore::meshes(Id recording) {
  HANDEYE_TRY(tables, requireTables("cannot list meshes"));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                     std::string(kMeshColumns) +
                                         "FROM mesh_meshes m JOIN mesh_recordings r ON r.id = m.recording_id "
                                         "WHERE ?1 = 0 OR m.recording_id = ?1 ORDER BY m.id",
                                     "cannot list meshes"));
  s->bind(1, recording);
  std::vector<MeshRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readMesh(*s));
  }
  return out;
}

Result<MeshRecord> MeshStore::mesh(Id id) {
  HANDEYE_TRY(tables, requireTables("cannot read mesh " + std::to_string(id)));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                     std::string(kMeshColumns) +
                                         ", m.input, m.cameras, m.vertices, m.faces FROM mesh_meshes m JOIN "
                                         "mesh_recordings r ON r.id = m.recording_id WHERE m.id = ?1",
                                     "cannot read mesh " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("mesh " + std::to_string(id) + " does not exist");
  MeshRecord m = readMesh(*s);
  m.inputPoints = blobAs<double>(*s, 10);
  m.cameras = blobAs<double>(*s, 11);
  m.vertices = blobAs<double>(*s, 12);
  m.faces = blobAs<std::int32_t>(*s, 13);
  return m;
}

Result<Id> MeshStore::addEvaluation(const MeshEvaluationRecord& e) {
  const std::string action = "cannot store an evaluation of mesh " + std::to_string(e.mesh);
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(tables, requireTables(action));
  Id id = 0;
  HANDEYE_TRY(done, m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(db(),
                                       "INSERT INTO mesh_evaluations (mesh_id, e_mean, e_min, e_max, "
                                       "quadrature_error, n_phi, n_z, mask_iou, detail, sphere) VALUES (?1, ?2, "
                                       "?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) RETURNING id",
                                       action));
    s->bind(1, e.mesh).bind(2, e.eMean).bind(3, e.eMin).bind(4, e.eMax).bind(5, e.quadratureError);
    s->bind(6, e.nPhi).bind(7, e.nZ);
    if (e.maskIou >= 0) s->bind(8, e.maskIou);
    s->bind(9, e.detailJson.empty() ? std::string("{}") : e.detailJson);
    bindVector(*s, 10, e.sphere);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::optional<MeshEvaluationRecord>> MeshStore::latestEvaluation(Id mesh) {
  HANDEYE_TRY(tables, requireTables("cannot read the evaluations of mesh " + std::to_string(mesh)));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                     "SELECT id, mesh_id, e_mean, e_min, e_max, quadrature_error, n_phi, n_z, "
                                     "mask_iou, detail, created, sphere FROM mesh_evaluations WHERE mesh_id = ?1 "
                                     "ORDER BY id DESC LIMIT 1",
                                     "cannot read the evaluations of mesh " + std::to_string(mesh)));
  s->bind(1, mesh);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<MeshEvaluationRecord>();
  MeshEvaluationRecord e;
  e.id = s->int64(0);
  e.mesh = s->int64(1);
  e.eMean = s->real(2), e.eMin = s->real(3), e.eMax = s->real(4), e.quadratureError = s->real(5);
  e.nPhi = s->int32(6), e.nZ = s->int32(7);
  e.maskIou = s->isNull(8) ? -1.0 : s->real(8);
  e.detailJson = s->text(9);
  e.created = s->text(10);
  e.sphere = blobAs<float>(*s, 11);
  return std::optional<MeshEvaluationRecord>(std::move(e));
}

}  // namespace handeye::project
