// The `mesh` commands (README "Mesh plugin"). Every failure is one `error:` line naming the input;
// writes are transactions, so a failed command leaves the project as it was.

#include "meshcommands.h"

#include <handeye/common/numbers.h>

#include "boxplot.h"
#include "meshlogic.h"

#include <handeye/mesh/simulator.h>
#include "vtkbackend.h"

#include <handeye/meshvtk/meshio.h>
#include <handeye/meshvtk/render.h>
#include <handeye/project/project.h>

#include <handeye/api/invocation.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <QCommandLineParser>
#include <QFileInfo>
#include <QRegularExpression>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>

namespace handeye::meshplugin {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

QString q(const std::string& s) { return QString::fromStdString(s); }
std::string s(const QString& t) { return t.toStdString(); }

std::string fmt(double v, int digits = 1) { return numbers::fixed(v, digits); }

// A mesh command's run: api::Invocation (usage errors exit 2) and its JSON result line.
struct Invocation : api::Invocation {
  Invocation(api::CommandIO& io_, const QString& name, const QString& description)
      : api::Invocation(io_, "handeye mesh " + name, description, 2) {}
  void warn(const std::string& message) { api::Invocation::warn(q(message)); }
  void printJson(const json& j) {
    io.out << q(j.dump()) << '\n';
    io.out.flush();
  }
};

Result<std::unique_ptr<project::Project>> openProject(const QString& path, bool readOnly) {
  if (!QFileInfo::exists(path)) return fail("project '" + s(path) + "' does not exist");
  auto p = project::Project::open(s(path), readOnly);
  if (!p.ok()) return fail(p.message());
  return std::move(*p);
}

Result<int> intOption(const Invocation& inv, const char* name, int fallback, int lo, int hi) {
  if (!inv.isSet(name)) return fallback;
  bool ok = false;
  const int v = inv.value(name).toInt(&ok);
  if (!ok || v < lo || v > hi)
    return fail("--" + std::string(name) + " '" + s(inv.value(name)) + "' must be an integer from " +
                std::to_string(lo) + " to " + std::to_string(hi));
  return v;
}

Result<double> doubleOption(const Invocation& inv, const char* name, double fallback, double lo, double hi) {
  if (!inv.isSet(name)) return fallback;
  bool ok = false;
  const double v = inv.value(name).toDouble(&ok);
  if (!ok || !std::isfinite(v) || v < lo || v > hi)
    return fail("--" + std::string(name) + " '" + s(inv.value(name)) + "' must be a number from " + fmt(lo, 2) +
                " to " + fmt(hi, 2));
  return v;
}

Result<std::pair<int, int>> sizeOption(const Invocation& inv, const char* name, int w, int h) {
  if (!inv.isSet(name)) return std::pair{w, h};
  const QRegularExpression re("^(\\d{1,5})x(\\d{1,5})$");
  const auto m = re.match(inv.value(name));
  if (!m.hasMatch()) return fail("--" + std::string(name) + " '" + s(inv.value(name)) + "' is not WIDTHxHEIGHT");
  return std::pair{m.captured(1).toInt(), m.captured(2).toInt()};
}

Result<project::Id> meshIdArgument(const QString& text) {
  bool ok = false;
  const qlonglong v = text.toLongLong(&ok);
  if (!ok || v <= 0) return fail("mesh '" + s(text) + "' is not a mesh id (a positive integer; see mesh list)");
  return project::Id(v);
}

Result<std::vector<mesh::Method>> methodsOption(const Invocation& inv, bool bothByDefault) {
  if (!inv.isSet("method")) {
    if (bothByDefault) return std::vector<mesh::Method>{mesh::Method::Paper, mesh::Method::Hull};
    return std::vector<mesh::Method>{mesh::Method::Paper};
  }
  HANDEYE_TRY(m, mesh::parseMethod(s(inv.value("method"))));
  return std::vector<mesh::Method>{*m};
}

// Writes through a temporary file beside `out` and renames it, so a failure leaves nothing.
Result<void> writeAtomically(const fs::path& out, const std::function<Result<void>(const fs::path&)>& write) {
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) return fail("cannot write '" + out.string() + "': folder '" + dir.string() + "' does not exist");
  const fs::path tmp = dir / ("." + out.filename().string() + ".part" + out.extension().string());
  auto r = write(tmp);
  std::error_code ec;
  if (!r.ok()) {
    fs::remove(tmp, ec);
    return r;
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return fail("cannot write '" + out.string() + "': " + ec.message());
  }
  return success();
}

// ---------------------------------------------------------------------------- simulate

int simulateCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "simulate",
                 "Simulate grasp approaches of the paper's six objects (banana, spam, showergel, pitcher, bowl, "
                 "hammer) seen by the hand camera with ToF, IMU and segmentation noise, and store them as "
                 "recordings named <object>-v<views>-s<seed>-<trial>. The recordings are written in the import "
                 "layout (into --out, else a temporary folder) and imported from there.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.parser.addOption({"object", "one object (default: all six)", "NAME"});
  inv.parser.addOption({"views", "views per approach, 1 to 5 (default 2, the paper's usual)", "N"});
  inv.parser.addOption({"trials", "approaches per object (default 1; the paper: 10)", "N"});
  inv.parser.addOption({"seed", "random seed (default 1)", "N"});
  inv.parser.addOption({"size", "camera image size, 320x240 or 88x72 (default 320x240)", "WxH"});
  inv.parser.addOption({"out", "also keep the recording folders in DIR", "DIR"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto views = intOption(inv, "views", 2, 1, 5);
  if (!views) return inv.error(views.message());
  auto trials = intOption(inv, "trials", 1, 1, 100);
  if (!trials) return inv.error(trials.message());
  auto seed = intOption(inv, "seed", 1, 0, 1000000000);
  if (!seed) return inv.error(seed.message());
  auto size = sizeOption(inv, "size", 320, 240);
  if (!size) return inv.error(size.message());
  std::vector<std::string> objects = mesh::objectNames();
  if (inv.isSet("object")) {
    auto o = mesh::simObject(s(inv.value("object")));
    if (!o) return inv.error(o.message());
    objects = {o->name};
  }
  fs::path outDir;
  bool temporary = false;
  if (inv.isSet("out")) {
    outDir = s(inv.value("out"));
    std::error_code ec;
    fs::create_directories(outDir, ec);
    if (ec || !fs::is_directory(outDir)) return inv.error("cannot create folder '" + outDir.string() + "'");
  } else {
    outDir = fs::temp_directory_path() / ("handeye-simulate-" + std::to_string(::getpid()));
    fs::remove_all(outDir);
    fs::create_directories(outDir);
    temporary = true;
  }
  struct Cleanup {
    fs::path dir;
    bool on;
    ~Cleanup() {
      std::error_code ec;
      if (on) fs::remove_all(dir, ec);
    }
  } cleanup{outDir, temporary};

  auto proj = openProject(inv.pos()[0], false);
  if (!proj) return inv.error(proj.message());
  project::Project& p = **proj;
  auto existing = p.meshStore().recordings();
  if (!existing) return inv.error(existing.message());
  std::set<std::string> taken;
  for (const auto& r : *existing) taken.insert(r.name);

  json out = json::array();
  auto stored = p.transaction([&]() -> Result<void> {
    for (std::size_t oi = 0; oi < objects.size(); ++oi)
      for (int t = 1; t <= *trials; ++t) {
        char name[128];
        std::snprintf(name, sizeof name, "%s-v%d-s%d-%02d", objects[oi].c_str(), *views, *seed, t);
        if (taken.count(name))
          return fail("recording '" + std::string(name) + "' already exists (choose another --seed)");
        mesh::SimParams sp;
        sp.object = objects[oi];
        sp.views = *views;
        sp.width = size->first, sp.height = size->second;
        sp.seed = std::uint64_t(*seed) * 1000003ull + std::uint64_t(t) * 7919ull + oi;
        HANDEYE_TRY(rec, mesh::simulate(sp, name));
        const fs::path dir = outDir / name;
        HANDEYE_TRY(written, mesh::writeRecording(*rec, dir));
        HANDEYE_TRY(back, mesh::readRecording(dir));  // the import path: interchangeable by construction
        HANDEYE_TRY(id, storeRecording(p, *back, "simulated"));
        out.push_back({{"id", *id}, {"name", name}, {"object", back->object}, {"views", back->views.size()},
                       {"ground_truth_points", back->groundTruth.size()},
                       {"folder", temporary ? json(nullptr) : json(dir.string())}});
        if (!io.json) io.out << "simulated " << name << " (" << back->views.size() << " views)\n";
      }
    return success();
  });
  if (!stored) return inv.error(stored.message());
  if (io.json) inv.printJson({{"recordings", out}});
  else if (!temporary) io.out << "recording folders in " << q(outDir.string()) << "\n";
  return 0;
}

// ---------------------------------------------------------------------------- import

int importCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "import",
                 "Import recordings: DIR is one recording folder (images/, masks/, views.csv, optionally "
                 "ground_truth.xyz, gt_masks/, approach.csv, recording.json) or a folder of them. Every folder "
                 "is checked first; then all are stored in one transaction. A recording is named after its folder.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.positional("DIR", "recording folder, or a folder of recording folders", "DIR");
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  auto proj = openProject(inv.pos()[0], false);
  if (!proj) return inv.error(proj.message());
  auto recs = importRecordings(**proj, fs::path(s(inv.pos()[1])));
  if (!recs) return inv.error(recs.message());
  if (io.json) {
    json out = json::array();
    for (const auto& r : *recs)
      out.push_back({{"id", r.id}, {"name", r.name}, {"object", r.object}, {"views", r.views},
                     {"ground_truth_points", r.groundTruthPoints}});
    inv.printJson({{"recordings", out}});
  } else {
    for (const auto& r : *recs) io.out << "imported " << q(r.name) << " (" << r.views << " views, object " << q(r.object) << ")\n";
  }
  return 0;
}

// ---------------------------------------------------------------------------- list

int listCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "list", "List the project's mesh recordings and meshes.");
  inv.positional("PROJECT", "project file", "PROJECT");
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto proj = openProject(inv.pos()[0], true);
  if (!proj) return inv.error(proj.message());
  auto recs = (*proj)->meshStore().recordings();
  if (!recs) return inv.error(recs.message());
  auto meshes = (*proj)->meshStore().meshes();
  if (!meshes) return inv.error(meshes.message());
  if (io.json) {
    json r = json::array(), m = json::array();
    for (const auto& x : *recs)
      r.push_back({{"id", x.id}, {"name", x.name}, {"object", x.object}, {"source", x.source}, {"views", x.views}});
    for (const auto& x : *meshes)
      m.push_back({{"id", x.id}, {"recording", x.recordingName}, {"method", x.method}, {"views", x.views},
                   {"points", x.points}, {"triangles", x.triangles}, {"ms", x.ms}});
    inv.printJson({{"recordings", r}, {"meshes", m}});
    return 0;
  }
  io.out << recs->size() << " recording(s)\n";
  for (const auto& x : *recs)
    io.out << "  " << q(x.name) << "\t" << q(x.object) << "\t" << q(x.source) << "\t" << x.views << " views\n";
  io.out << meshes->size() << " mesh(es)\n";
  for (const auto& x : *meshes)
    io.out << "  " << x.id << "\t" << q(x.recordingName) << "\t" << q(x.method) << "\t" << x.points << " points\t"
           << x.triangles << " triangles\t" << q(fmt(x.ms, 3)) << " ms\n";
  return 0;
}

// ---------------------------------------------------------------------------- fuse

int fuseCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "fuse",
                 "Fuse every recording's views into a convex mesh (Sec. V.B): per view two erosions and two "
                 "dilations, centroid, principal axes, axis end points (surface) and two points along the view "
                 "(uncertain), ToF depth, IMU orientation; views closer than pi/8 to the last kept one are "
                 "skipped. Methods: paper (the heuristic with edge flips and exclusion scores) and hull (the "
                 "exact convex-hull formulation on qhull); default both. Meshes are stored in the world's axes "
                 "with the origin at the estimated object centre, in mm.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.parser.addOption({"method", "paper or hull (default: both)", "NAME"});
  inv.parser.addOption({"recording", "only this recording", "NAME"});
  inv.parser.addOption({"depth-model", "lengths at the estimated object centre (centre, default) or at the ToF "
                                       "distance as in the paper's text (tof)", "NAME"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto methods = methodsOption(inv, true);
  if (!methods) return inv.error(methods.message());
  mesh::ViewParams viewParams;
  if (inv.isSet("depth-model")) {
    auto dm = mesh::parseDepthModel(s(inv.value("depth-model")));
    if (!dm) return inv.error(dm.message());
    viewParams.depthModel = *dm;
  }
  auto proj = openProject(inv.pos()[0], false);
  if (!proj) return inv.error(proj.message());
  project::Project& p = **proj;
  std::vector<project::MeshRecordingRecord> recs;
  if (inv.isSet("recording")) {
    auto r = p.meshStore().recordingByName(s(inv.value("recording")));
    if (!r) return inv.error(r.message());
    recs.push_back(*r);
  } else {
    auto all = p.meshStore().recordings();
    if (!all) return inv.error(all.message());
    recs = *all;
  }
  if (recs.empty()) return inv.error("project '" + s(inv.pos()[0]) + "' has no recordings (mesh simulate or mesh import)");
  json meshes = json::array(), failed = json::array();
  std::string lastError;
  for (const auto& r : recs)
    for (auto m : *methods) {
      auto f = fuseRecording(p, r.id, m, viewParams);
      if (!f) {
        lastError = f.message();
        failed.push_back({{"recording", r.name}, {"method", mesh::methodName(m)}, {"error", f.message()}});
        if (recs.size() * methods->size() > 1) inv.warn(f.message());
        continue;
      }
      for (const auto& why : f->rejected) if (!io.json) inv.warn("recording '" + r.name + "': " + why);
      meshes.push_back({{"id", f->meshId}, {"recording", f->recording}, {"method", mesh::methodName(m)},
                        {"points", f->points}, {"triangles", f->triangles}, {"ms", f->ms}, {"views", f->views}});
      if (!io.json)
        io.out << "mesh " << f->meshId << "\t" << q(f->recording) << "\t" << mesh::methodName(m) << "\t" << f->views
               << " views\t" << f->points << " points\t" << f->triangles << " triangles\t" << q(fmt(f->ms, 3)) << " ms\n";
    }
  if (meshes.empty()) return inv.error(lastError);
  if (io.json) inv.printJson({{"meshes", meshes}, {"failed", failed}});
  return 0;
}

// ---------------------------------------------------------------------------- evaluate

int evaluateCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "evaluate",
                 "Evaluate the newest mesh of each recording against its ground-truth cloud (Sec. VII.B): "
                 "e(phi, theta) = |d - d_GT| and e_mean over the unit sphere (midpoint rule on a 64 x 32 "
                 "equal-area grid; the stated quadrature error is the difference to the 32 x 16 grid). Per "
                 "object: e_mean over its recordings, the mask IoU where ground-truth masks exist, and the "
                 "single-view baseline (no fusion); then Table I (views, points, triangles, run time).");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.parser.addOption({"method", "the meshes of this method, paper or hull (default paper)", "NAME"});
  inv.parser.addOption({"plot", "also draw Fig. 8's two box plots (IoU, e_mean per object) into FILE.png", "FILE"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto methods = methodsOption(inv, false);
  if (!methods) return inv.error(methods.message());
  const std::string method = mesh::methodName(methods->front());
  auto proj = openProject(inv.pos()[0], false);
  if (!proj) return inv.error(proj.message());
  project::Project& p = **proj;
  auto latest = latestMeshes(p, method);
  if (!latest) return inv.error(latest.message());
  if (latest->empty()) return inv.error("project has no " + method + " meshes; run `handeye mesh fuse` first");
  struct ObjectStats {
    std::vector<double> e, iou, baseline;
  };
  std::map<std::string, ObjectStats> byObject;
  std::vector<std::string> order;
  struct TableRow {
    int meshes = 0;
    double points = 0, triangles = 0, ms = 0;
  };
  std::map<int, TableRow> table;
  double worstQuadrature = 0;
  int skipped = 0;
  for (const auto& m : *latest) {
    auto e = evaluateMesh(p, m.id);
    if (!e) {
      ++skipped;
      inv.warn(e.message());
      continue;
    }
    if (!byObject.count(e->object)) order.push_back(e->object);
    auto& st = byObject[e->object];
    st.e.push_back(e->error.eMean);
    if (e->maskIou >= 0) st.iou.push_back(e->maskIou);
    if (e->baselineSingleView >= 0) st.baseline.push_back(e->baselineSingleView);
    worstQuadrature = std::max(worstQuadrature, e->error.quadratureError);
    auto& row = table[e->views];
    row.meshes++, row.points += e->points, row.triangles += e->triangles, row.ms += e->ms;
  }
  if (byObject.empty()) return inv.error("no " + method + " mesh could be evaluated (no ground truth?)");
  // Paper order for the known objects, then the others by name.
  std::vector<std::string> sorted;
  for (const auto& n : mesh::objectNames())
    if (byObject.count(n)) sorted.push_back(n);
  for (const auto& n : order)
    if (std::find(sorted.begin(), sorted.end(), n) == sorted.end()) sorted.push_back(n);
  auto mean = [](const std::vector<double>& v) {
    double t = 0;
    for (double x : v) t += x;
    return v.empty() ? 0.0 : t / double(v.size());
  };
  json objects = json::array();
  double meanOfMeans = 0, baselineOfMeans = 0;
  int baselineCount = 0;
  for (const auto& n : sorted) {
    const auto& st = byObject[n];
    const double m = mean(st.e);
    meanOfMeans += m;
    json o = {{"name", n},
              {"recordings", st.e.size()},
              {"e_mean_mm", {{"mean", m}, {"min", *std::min_element(st.e.begin(), st.e.end())},
                             {"max", *std::max_element(st.e.begin(), st.e.end())}}},
              {"mask_iou", st.iou.empty() ? json(nullptr) : json(mean(st.iou))},
              {"baseline_single_view_e_mean_mm", st.baseline.empty() ? json(nullptr) : json(mean(st.baseline))}};
    if (!st.baseline.empty()) baselineOfMeans += mean(st.baseline), ++baselineCount;
    objects.push_back(o);
  }
  meanOfMeans /= double(sorted.size());
  json tableI = json::array();
  for (const auto& [views, row] : table)
    tableI.push_back({{"views", views}, {"meshes", row.meshes}, {"points", row.points / row.meshes},
                      {"triangles", row.triangles / row.meshes}, {"ms", row.ms / row.meshes}});
  if (inv.isSet("plot")) {
    std::vector<BoxSeries> iou, err;
    for (const auto& n : sorted) {
      iou.push_back({n, byObject[n].iou});
      err.push_back({n, byObject[n].e});
    }
    const cv::Mat img = drawFigure8(iou, err, method);
    const fs::path out = s(inv.value("plot"));
    auto w = writeAtomically(out, [&](const fs::path& tmp) -> Result<void> {
      if (!cv::imwrite(tmp.string(), img)) return fail("cannot write '" + out.string() + "'");
      return success();
    });
    if (!w) return inv.error(w.message());
  }
  if (io.json) {
    inv.printJson({{"objects", objects},
                   {"mean_e_mean_mm", meanOfMeans},
                   {"method", method},
                   {"quadrature_error_mm", worstQuadrature},
                   {"baseline_single_view_mean_e_mean_mm", baselineCount ? json(baselineOfMeans / baselineCount) : json(nullptr)},
                   {"table_i", tableI},
                   {"skipped", skipped}});
    return 0;
  }
  io.out << "e_mean per object (" << q(method) << " meshes; quadrature error at most " << q(fmt(worstQuadrature, 2)) << " mm)\n";
  io.out << "  object       recordings  e_mean mean   min    max   mask IoU  single view\n";
  for (const auto& o : objects) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-12s %10d  %10.1f %6.1f %6.1f  %8s  %11s\n", o["name"].get<std::string>().c_str(),
                  o["recordings"].get<int>(), o["e_mean_mm"]["mean"].get<double>(), o["e_mean_mm"]["min"].get<double>(),
                  o["e_mean_mm"]["max"].get<double>(),
                  o["mask_iou"].is_null() ? "-" : fmt(o["mask_iou"].get<double>(), 3).c_str(),
                  o["baseline_single_view_e_mean_mm"].is_null() ? "-" : fmt(o["baseline_single_view_e_mean_mm"].get<double>(), 1).c_str());
    io.out << line;
  }
  io.out << "mean e_mean over " << sorted.size() << " object(s): " << q(fmt(meanOfMeans, 1)) << " mm (the paper: 43.8 mm)\n";
  io.out << "Table I: views  points  triangles  run time (ms, mean per mesh)\n";
  for (const auto& [views, row] : table) {
    char line[160];
    std::snprintf(line, sizeof line, "  %5d  %6.1f  %9.1f  %8.3f   (%d meshes)\n", views, row.points / row.meshes,
                  row.triangles / row.meshes, row.ms / row.meshes, row.meshes);
    io.out << line;
  }
  return 0;
}

// ---------------------------------------------------------------------------- render

int renderCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "render",
                 "Render a mesh with VTK offscreen into a PNG: the mesh, the ground-truth cloud (blue), surface "
                 "points (red spheres) and uncertain points (orange cubes), the camera poses (green cones) and "
                 "the e(phi, theta) heat-map sphere. Without $DISPLAY a private Xvfb is started.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.positional("MESH", "mesh id (see mesh list / mesh fuse)", "MESH");
  inv.parser.addOption({"out", "the PNG to write", "FILE.png"});
  inv.parser.addOption({"size", "picture size (default 1024x768)", "WxH"});
  inv.parser.addOption({"azimuth", "camera azimuth in degrees (default 35)", "DEG"});
  inv.parser.addOption({"elevation", "camera elevation in degrees (default 25)", "DEG"});
  inv.parser.addOption({"zoom", "zoom factor (default 1)", "Z"});
  inv.parser.addOption({"no-cameras", "do not draw the camera poses"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  if (!inv.isSet("out")) return inv.error("--out FILE.png is required", 2);
  const fs::path out = s(inv.value("out"));
  if (out.extension() != ".png") return inv.error("--out '" + out.string() + "' must end in .png", 2);
  auto id = meshIdArgument(inv.pos()[1]);
  if (!id) return inv.error(id.message());
  auto size = sizeOption(inv, "size", 1024, 768);
  if (!size) return inv.error(size.message());
  auto az = doubleOption(inv, "azimuth", 35, -360, 360);
  if (!az) return inv.error(az.message());
  auto el = doubleOption(inv, "elevation", 25, -89, 89);
  if (!el) return inv.error(el.message());
  auto zoom = doubleOption(inv, "zoom", 1, 0.1, 20);
  if (!zoom) return inv.error(zoom.message());
  auto proj = openProject(inv.pos()[0], true);
  if (!proj) return inv.error(proj.message());
  auto scene = meshScene(**proj, *id);
  if (!scene) return inv.error(scene.message());
  meshvtk::RenderParams rp;
  rp.width = size->first, rp.height = size->second;
  rp.azimuthDeg = *az, rp.elevationDeg = *el, rp.zoom = *zoom;
  rp.showCameras = !inv.isSet("no-cameras");
  auto vtk = vtkApi();
  if (!vtk) return inv.error(vtk.message());
  auto img = (*vtk)->renderScene(*scene, rp);
  if (!img) return inv.error("cannot render mesh " + std::to_string(*id) + ": " + img.message());
  auto w = writeAtomically(out, [&](const fs::path& tmp) -> Result<void> {
    if (!cv::imwrite(tmp.string(), *img)) return fail("cannot write '" + out.string() + "'");
    return success();
  });
  if (!w) return inv.error(w.message());
  const char* display = std::getenv("DISPLAY");
  if (io.json)
    inv.printJson({{"out", out.string()}, {"width", rp.width}, {"height", rp.height}, {"mesh", *id},
                   {"display", display ? display : ""}, {"own_display", (*vtk)->startedOwnDisplay()}});
  else
    io.out << "wrote " << q(out.string()) << " (" << rp.width << "x" << rp.height << ", mesh " << *id << ")\n";
  return 0;
}

// ---------------------------------------------------------------------------- export

int exportCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "export",
                 "Export a mesh as PLY, STL or OBJ (through VTK's writers; mm, world axes, origin at the "
                 "estimated object centre), or its diameters d(phi, theta), d_GT and e on a 16 x 8 grid as CSV "
                 "or JSON.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.positional("MESH", "mesh id", "MESH");
  inv.parser.addOption({"format", "ply, stl, obj, csv or json (diameters)", "FORMAT"});
  inv.parser.addOption({"out", "the file to write", "FILE"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  if (!inv.isSet("format")) return inv.error("--format ply|stl|obj|csv|json is required", 2);
  if (!inv.isSet("out")) return inv.error("--out FILE is required", 2);
  const std::string format = s(inv.value("format"));
  const fs::path out = s(inv.value("out"));
  auto id = meshIdArgument(inv.pos()[1]);
  if (!id) return inv.error(id.message());
  const bool table = format == "csv" || format == "json";
  std::optional<meshvtk::Format> meshFormat;
  if (!table) {
    // Parsed here: meshvtk's own parseFormat lives in the late-loaded library.
    if (format == "ply") meshFormat = meshvtk::Format::Ply;
    else if (format == "stl") meshFormat = meshvtk::Format::Stl;
    else if (format == "obj") meshFormat = meshvtk::Format::Obj;
    else return inv.error("unknown format '" + format + "' (expected ply, stl, obj, csv or json)", 2);
  }
  auto proj = openProject(inv.pos()[0], true);
  if (!proj) return inv.error(proj.message());
  Result<void> written = success();
  if (meshFormat) {
    auto m = loadMesh(**proj, *id);
    if (!m) return inv.error(m.message());
    auto vtk = vtkApi();
    if (!vtk) return inv.error(vtk.message());
    written = writeAtomically(out, [&](const fs::path& tmp) { return (*vtk)->writeMesh(m->mesh, tmp, *meshFormat); });
  } else {
    auto rows = diameterTable(**proj, *id);
    if (!rows) return inv.error(rows.message());
    written = writeAtomically(out, [&](const fs::path& tmp) -> Result<void> {
      std::ofstream f(tmp);
      if (format == "csv") {
        f << "phi_rad,theta_rad,d_mm,d_gt_mm,e_mm\n";
        for (const auto& r : *rows)
          f << fmt(r.phi, 6) << "," << fmt(r.theta, 6) << "," << fmt(r.d, 3) << ","
            << (r.dGt < 0 ? std::string() : fmt(r.dGt, 3)) << "," << (r.e < 0 ? std::string() : fmt(r.e, 3)) << "\n";
      } else {
        json a = json::array();
        for (const auto& r : *rows)
          a.push_back({{"phi", r.phi}, {"theta", r.theta}, {"d_mm", r.d},
                       {"d_gt_mm", r.dGt < 0 ? json(nullptr) : json(r.dGt)}, {"e_mm", r.e < 0 ? json(nullptr) : json(r.e)}});
        f << json{{"mesh", *id}, {"diameters", a}}.dump(1) << "\n";
      }
      if (!f.flush()) return fail("cannot write '" + out.string() + "'");
      return success();
    });
  }
  if (!written) return inv.error(written.message());
  if (io.json) inv.printJson({{"out", out.string()}, {"format", format}, {"mesh", *id}});
  else io.out << "wrote " << q(out.string()) << " (" << q(format) << ", mesh " << *id << ")\n";
  return 0;
}

// ---------------------------------------------------------------------------- grasp

int graspCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "grasp",
                 "Replay the grasp controller (Sec. VI) on a recording's approach: the finger aperture is 30 % "
                 "wider than the mesh's diameter across the hand (the image x axis) at the hand's orientation, "
                 "and the diameter itself once the ToF distance is under 60 mm.");
  inv.positional("PROJECT", "project file", "PROJECT");
  inv.positional("MESH", "mesh id", "MESH");
  inv.parser.addOption({"out", "also write the table as CSV", "FILE.csv"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  auto id = meshIdArgument(inv.pos()[1]);
  if (!id) return inv.error(id.message());
  auto proj = openProject(inv.pos()[0], true);
  if (!proj) return inv.error(proj.message());
  auto rows = graspReplay(**proj, *id);
  if (!rows) return inv.error(rows.message());
  if (inv.isSet("out")) {
    const fs::path out = s(inv.value("out"));
    auto w = writeAtomically(out, [&](const fs::path& tmp) -> Result<void> {
      std::ofstream f(tmp);
      f << "frame,distance_mm,diameter_mm,aperture_mm,phase\n";
      for (const auto& r : *rows)
        f << r.frame.frame << "," << fmt(r.frame.distanceMm, 2) << "," << fmt(r.command.diameterMm, 2) << ","
          << fmt(r.command.apertureMm, 2) << "," << (r.command.grasp ? "grasp" : "pre-grasp") << "\n";
      if (!f.flush()) return fail("cannot write '" + out.string() + "'");
      return success();
    });
    if (!w) return inv.error(w.message());
  }
  if (io.json) {
    json a = json::array();
    for (const auto& r : *rows)
      a.push_back({{"frame", r.frame.frame}, {"distance_mm", r.frame.distanceMm}, {"diameter_mm", r.command.diameterMm},
                   {"aperture_mm", r.command.apertureMm}, {"phase", r.command.grasp ? "grasp" : "pre-grasp"}});
    inv.printJson({{"mesh", *id}, {"frames", a}});
    return 0;
  }
  io.out << "frame  distance_mm  diameter_mm  aperture_mm  phase\n";
  for (const auto& r : *rows) {
    char line[128];
    std::snprintf(line, sizeof line, "%5d  %11.1f  %11.1f  %11.1f  %s\n", r.frame.frame, r.frame.distanceMm,
                  r.command.diameterMm, r.command.apertureMm, r.command.grasp ? "grasp" : "pre-grasp");
    io.out << line;
  }
  return 0;
}

}  // namespace

QList<api::Command> meshCommands() {
  return {
      {"mesh", "simulate", "Simulate grasp approaches of the six test objects as recordings", simulateCommand},
      {"mesh", "import", "Import recording folders (images, masks, views.csv, ground truth)", importCommand},
      {"mesh", "list", "List mesh recordings and meshes", listCommand},
      {"mesh", "fuse", "Fuse each recording's views into a convex mesh (paper / hull)", fuseCommand},
      {"mesh", "evaluate", "e_mean per object against the ground truth, mask IoU, Table I", evaluateCommand},
      {"mesh", "render", "Render a mesh with VTK offscreen into a PNG", renderCommand},
      {"mesh", "export", "Export a mesh (PLY, STL, OBJ) or its diameters (CSV, JSON)", exportCommand},
      {"mesh", "grasp", "Replay the grasp aperture controller on a recorded approach", graspCommand},
  };
}

}  // namespace handeye::meshplugin
