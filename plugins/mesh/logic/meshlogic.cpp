#include "meshlogic.h"

#include <handeye/meshrecords/records.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

namespace handeye::meshplugin {

using mesh::Vec3;
using nlohmann::json;
using project::MeshRecord;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Vec3> toPoints(const std::vector<float>& xyz) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) out.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  return out;
}

Vec3 boxCentre(const std::vector<Vec3>& pts) {
  Vec3 lo = Vec3::Constant(1e18), hi = -lo;
  for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  return pts.empty() ? Vec3::Zero() : Vec3((lo + hi) / 2);
}

}  // namespace

Result<Id> storeRecording(project::Project& p, const mesh::Recording& rec, const std::string& source) {
  return meshrecords::storeRecording(p, rec, source);
}

Result<std::vector<ImportedRecording>> importRecordings(project::Project& p, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return fail("recording folder '" + dir.string() + "' does not exist");
  std::vector<fs::path> folders;
  if (fs::exists(dir / "views.csv", ec)) {
    folders.push_back(dir);
  } else {
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (std::error_code skip; e.is_directory(skip) && fs::exists(e.path() / "views.csv", skip))
        folders.push_back(e.path());  // an unreadable entry is not a recording
    if (ec) return fail("cannot list '" + dir.string() + "': " + ec.message());
    std::sort(folders.begin(), folders.end());
    if (folders.empty()) return fail("'" + dir.string() + "' has no views.csv and no recording folders with one");
  }
  std::vector<mesh::Recording> recs;
  for (const auto& f : folders) {
    auto r = mesh::readRecording(f);
    if (!r) return fail(r.message());
    recs.push_back(std::move(*r));
  }
  std::vector<ImportedRecording> out;
  auto stored = p.transaction([&]() -> Result<void> {
    for (const auto& r : recs) {
      HANDEYE_TRY(id, storeRecording(p, r, "imported"));
      out.push_back({*id, r.name, r.object, r.views.size(), r.groundTruth.size()});
    }
    return success();
  });
  if (!stored) return fail(stored.message());
  return out;
}

Result<mesh::Recording> loadRecording(project::Project& p, Id id) { return meshrecords::loadRecording(p, id); }

Result<std::vector<mesh::MeshPoint>> recordingPoints(const mesh::Recording& rec, const mesh::ViewParams& params,
                                                     std::vector<std::string>* rejected,
                                                     std::vector<meshvtk::CameraPose>* cameras) {
  std::vector<Eigen::Quaterniond> qs;
  for (const auto& v : rec.views) qs.push_back(v.orientation);
  const auto kept = mesh::selectViews(qs);
  std::vector<mesh::MeshPoint> points;
  for (std::size_t i = 0, k = 0; i < rec.views.size(); ++i) {
    if (k < kept.size() && kept[k] == int(i)) {
      ++k;
    } else {
      if (rejected)
        rejected->push_back("view " + std::to_string(rec.views[i].index) +
                            ": turned by less than pi/8 since the last kept view");
      continue;
    }
    auto a = mesh::analyseView(mesh::viewInput(rec.views[i]), params);
    if (!a.ok()) {
      if (rejected) rejected->push_back(a.message());
      continue;
    }
    points.insert(points.end(), a->points.begin(), a->points.end());
    if (cameras) cameras->push_back({a->cameraPosition, rec.views[i].orientation});
  }
  return points;
}

Result<FuseOutcome> fuseRecording(project::Project& p, Id recording, mesh::Method method,
                                  const mesh::ViewParams& params) {
  HANDEYE_TRY(rec, loadRecording(p, recording));
  FuseOutcome out;
  out.recording = rec->name;
  out.method = method;
  std::vector<meshvtk::CameraPose> cameras;
  const auto t0 = std::chrono::steady_clock::now();
  HANDEYE_TRY(points, recordingPoints(*rec, params, &out.rejected, &cameras));
  auto fused = mesh::fuse(*points, method);
  const auto t1 = std::chrono::steady_clock::now();
  if (!fused.ok()) {
    std::string why = fused.message();
    if (!out.rejected.empty()) why += "; " + out.rejected.front();
    if (out.rejected.size() > 1) why += " (and " + std::to_string(out.rejected.size() - 1) + " more)";
    return fail("recording '" + rec->name + "': " + why);
  }
  out.ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  out.views = int(cameras.size());
  out.points = int(points->size());
  out.triangles = int(fused->mesh.faces.size());
  MeshRecord m;
  m.recording = recording;
  m.method = mesh::methodName(method);
  m.views = out.views, m.points = out.points, m.triangles = out.triangles, m.ms = out.ms;
  json params_ = {{"depth_model", mesh::depthModelName(params.depthModel)},
                  {"erosions", params.erosions},
                  {"dilations", params.dilations},
                  {"min_view_turn_rad", kPi / 8},
                  {"rejected", out.rejected},
                  {"dropped_points", fused->dropped},
                  {"iterations", fused->iterations},
                  {"flips", fused->flips},
                  {"frame", "world axes, origin at the estimated object centre, mm"}};
  m.paramsJson = params_.dump();
  for (const auto& pt : *points)
    m.inputPoints.insert(m.inputPoints.end(), {pt.p.x(), pt.p.y(), pt.p.z(), double(int(pt.kind)), double(pt.view)});
  for (const auto& c : cameras)
    m.cameras.insert(m.cameras.end(), {c.position.x(), c.position.y(), c.position.z(), c.orientation.w(),
                                       c.orientation.x(), c.orientation.y(), c.orientation.z()});
  for (const auto& v : fused->mesh.vertices) m.vertices.insert(m.vertices.end(), {v.x(), v.y(), v.z()});
  for (const auto& f : fused->mesh.faces) m.faces.insert(m.faces.end(), {f[0], f[1], f[2]});
  HANDEYE_TRY(id, p.meshStore().addMesh(m));
  out.meshId = *id;
  return out;
}

Result<LoadedMesh> loadMesh(project::Project& p, Id id) {
  HANDEYE_TRY(m, p.meshStore().mesh(id));
  LoadedMesh out;
  out.record = *m;
  for (std::size_t i = 0; i + 2 < m->vertices.size(); i += 3)
    out.mesh.vertices.emplace_back(m->vertices[i], m->vertices[i + 1], m->vertices[i + 2]);
  const int nv = int(out.mesh.vertices.size());
  for (std::size_t i = 0; i + 2 < m->faces.size(); i += 3) {
    const std::array<int, 3> f{m->faces[i], m->faces[i + 1], m->faces[i + 2]};
    for (int v : f)
      if (v < 0 || v >= nv) return fail("mesh " + std::to_string(id) + " is corrupt: a face names vertex " + std::to_string(v));
    out.mesh.faces.push_back(f);
  }
  for (std::size_t i = 0; i + 4 < m->inputPoints.size(); i += 5) {
    out.points.push_back({Vec3(m->inputPoints[i], m->inputPoints[i + 1], m->inputPoints[i + 2]),
                          m->inputPoints[i + 3] == 0 ? mesh::PointKind::Surface : mesh::PointKind::Uncertain,
                          int(m->inputPoints[i + 4])});
  }
  for (std::size_t i = 0; i + 6 < m->cameras.size(); i += 7)
    out.cameras.push_back({Vec3(m->cameras[i], m->cameras[i + 1], m->cameras[i + 2]),
                           Eigen::Quaterniond(m->cameras[i + 3], m->cameras[i + 4], m->cameras[i + 5], m->cameras[i + 6])});
  return out;
}

Result<EvaluateOutcome> evaluateMesh(project::Project& p, Id id) {
  HANDEYE_TRY(m, loadMesh(p, id));
  HANDEYE_TRY(rec, loadRecording(p, m->record.recording));
  if (rec->groundTruth.size() < 4) return fail("recording '" + rec->name + "' has no ground truth to evaluate against");
  EvaluateOutcome out;
  out.meshId = id;
  out.recording = rec->name;
  out.object = rec->object;
  out.method = m->record.method;
  out.views = m->record.views, out.points = m->record.points, out.triangles = m->record.triangles;
  out.ms = m->record.ms;
  HANDEYE_TRY(err, mesh::sphereError(m->mesh.vertices, rec->groundTruth));
  out.error = *err;
  double iouSum = 0;
  int iouCount = 0;
  for (const auto& v : rec->views)
    if (!v.gtMask.empty()) iouSum += mesh::maskIou(v.mask, v.gtMask), ++iouCount;
  out.maskIou = iouCount ? iouSum / iouCount : -1;
  // Baseline: no fusion, the first usable view's six points alone (same depth model as the mesh).
  mesh::ViewParams vp;
  const auto params = json::parse(m->record.paramsJson, nullptr, false);
  if (params.is_object() && params.contains("depth_model") && params["depth_model"].is_string())
    if (auto dm = mesh::parseDepthModel(params["depth_model"].get<std::string>()); dm.ok()) vp.depthModel = *dm;
  for (const auto& v : rec->views) {
    auto a = mesh::analyseView(mesh::viewInput(v), vp);
    if (!a.ok()) continue;
    std::vector<Vec3> pts;
    for (const auto& pt : a->points) pts.push_back(pt.p);
    if (auto e = mesh::sphereError(pts, rec->groundTruth); e.ok()) out.baselineSingleView = e->eMean;
    break;
  }
  project::MeshEvaluationRecord e;
  e.mesh = id;
  e.eMean = err->eMean, e.eMin = err->eMin, e.eMax = err->eMax, e.quadratureError = err->quadratureError;
  e.nPhi = err->nPhi, e.nZ = err->nZ;
  e.maskIou = out.maskIou;
  e.detailJson = json{{"baseline_single_view_mm", out.baselineSingleView},
                      {"quadrature", "midpoint rule, equal-area grid; error = |grid - half grid|"}}
                     .dump();
  for (double v : err->e) e.sphere.push_back(float(v));
  HANDEYE_TRY(eid, p.meshStore().addEvaluation(e));
  out.evaluationId = *eid;
  return out;
}

Result<meshvtk::MeshScene> meshScene(project::Project& p, Id id) {
  HANDEYE_TRY(m, loadMesh(p, id));
  HANDEYE_TRY(r, p.meshStore().recording(m->record.recording));
  meshvtk::MeshScene scene;
  scene.mesh = m->mesh;
  scene.points = m->points;
  scene.cameras = m->cameras;
  auto gt = toPoints(r->groundTruth);
  const Vec3 shift = boxCentre(m->mesh.vertices) - boxCentre(gt);
  for (auto& g : gt) g += shift;
  scene.groundTruth = gt;
  char caption[256];
  if (gt.size() >= 4) {
    auto e = mesh::sphereError(m->mesh.vertices, toPoints(r->groundTruth), 64, 32);
    if (e.ok()) {
      scene.sphereNPhi = e->nPhi, scene.sphereNZ = e->nZ, scene.sphereErrors = e->e;
      std::snprintf(caption, sizeof caption, "%s, %s mesh %lld: %zu vertices, %zu triangles; e_mean %.1f mm (+- %.2f)",
                    r->name.c_str(), m->record.method.c_str(), (long long)id, m->mesh.vertices.size(),
                    m->mesh.faces.size(), e->eMean, e->quadratureError);
    } else {
      std::snprintf(caption, sizeof caption, "%s, %s mesh %lld", r->name.c_str(), m->record.method.c_str(), (long long)id);
    }
  } else {
    std::snprintf(caption, sizeof caption, "%s, %s mesh %lld: %zu vertices, %zu triangles (no ground truth)",
                  r->name.c_str(), m->record.method.c_str(), (long long)id, m->mesh.vertices.size(), m->mesh.faces.size());
  }
  scene.caption = caption;
  return scene;
}

Result<std::vector<DiameterRow>> diameterTable(project::Project& p, Id id, int nPhi, int nZ) {
  HANDEYE_TRY(m, loadMesh(p, id));
  HANDEYE_TRY(r, p.meshStore().recording(m->record.recording));
  const auto gt = toPoints(r->groundTruth);
  std::vector<DiameterRow> rows;
  const auto dirs = mesh::sphereGrid(nPhi, nZ);
  for (const auto& u : dirs) {
    DiameterRow row;
    row.theta = std::acos(std::clamp(u.z(), -1.0, 1.0));
    row.phi = std::atan2(u.y(), u.x());
    if (row.phi < 0) row.phi += 2 * kPi;
    row.d = mesh::diameter(m->mesh.vertices, u);
    if (gt.size() >= 4) {
      row.dGt = mesh::diameter(gt, u);
      row.e = std::abs(row.d - row.dGt);
    }
    rows.push_back(row);
  }
  return rows;
}

Result<std::vector<mesh::GraspRow>> graspReplay(project::Project& p, Id id, const mesh::GraspParams& params) {
  HANDEYE_TRY(m, loadMesh(p, id));
  HANDEYE_TRY(rec, loadRecording(p, m->record.recording));
  std::vector<mesh::ApproachFrame> frames = rec->approach;
  if (frames.empty())
    for (const auto& v : rec->views) {
      const auto z = mesh::tofZone(v.intrinsics, v.intrinsics.cx, v.intrinsics.cy);
      frames.push_back({v.index, v.orientation, v.depth[z[0] * 8 + z[1]]});
    }
  return mesh::replayApproach(m->mesh, frames, params);
}

Result<std::vector<MeshRecord>> latestMeshes(project::Project& p, const std::string& method) {
  HANDEYE_TRY(all, p.meshStore().meshes());
  std::map<std::string, MeshRecord> newest;
  for (const auto& m : *all)
    if (m.method == method) newest[m.recordingName] = m;  // oldest first: the last one wins
  std::vector<MeshRecord> out;
  for (auto& [name, m] : newest) out.push_back(m);
  return out;
}

}  // namespace handeye::meshplugin
