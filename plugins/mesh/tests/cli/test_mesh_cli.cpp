// `handeye mesh ...` end to end: the real binary and plugin on temporary projects, the JSON shapes
// of the issue, the stored rows, exported files read back with VTK, the picture without a display,
// and the bad inputs (one line, exit code, nothing stored).

#include <handeye/mesh/recording.h>
#include <handeye/meshvtk/meshio.h>
#include <handeye/project/project.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <QProcess>
#include <QProcessEnvironment>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using namespace handeye;
using nlohmann::json;

namespace {

struct Output {
  int exitCode = -1;
  std::string out, err;
  json last() const {
    std::istringstream ss(out);
    std::string line, lastLine;
    while (std::getline(ss, line))
      if (!line.empty()) lastLine = line;
    return json::parse(lastLine, nullptr, false);
  }
};

Output run(const QStringList& args, const QProcessEnvironment& env = QProcessEnvironment::systemEnvironment()) {
  QProcess p;
  p.setProcessEnvironment(env);
  p.start(QStringLiteral(HANDEYE_BIN), args);
  Output o;
  if (!p.waitForStarted(10000)) return o;
  p.waitForFinished(240000);
  o.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -2;
  o.out = p.readAllStandardOutput().toStdString();
  o.err = p.readAllStandardError().toStdString();
  return o;
}

QString q(const fs::path& p) { return QString::fromStdString(p.string()); }

struct MeshCli : ::testing::Test {
  fs::path dir;
  fs::path project;
  void SetUp() override {
    std::random_device rd;
    dir = fs::temp_directory_path() / ("handeye_mesh_cli_" + std::to_string(rd()));
    fs::create_directories(dir);
    project = dir / "p.handeye";
    ASSERT_EQ(run({"project", "create", q(project)}).exitCode, 0);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  int recordings() {
    auto p = project::Project::open(project, true);
    auto r = (*p)->meshStore().recordings();
    return r.ok() ? int(r->size()) : -1;
  }
  int meshes() {
    auto p = project::Project::open(project, true);
    auto r = (*p)->meshStore().meshes();
    return r.ok() ? int(r->size()) : -1;
  }
};

bool oneErrorLine(const Output& o) {
  return o.err.rfind("error: ", 0) == 0 && o.err.find('\n') == o.err.size() - 1;
}

}  // namespace

TEST_F(MeshCli, SimulateFuseEvaluateRenderExport) {
  auto sim = run({"mesh", "simulate", q(project), "--object", "spam", "--trials", "2", "--views", "3", "--json"});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const json s = sim.last();
  ASSERT_EQ(s["recordings"].size(), 2u);
  EXPECT_EQ(s["recordings"][0]["name"], "spam-v3-s1-01");
  EXPECT_EQ(s["recordings"][0]["views"], 3);
  EXPECT_EQ(recordings(), 2);
  // Same names again: refused whole, nothing added.
  auto again = run({"mesh", "simulate", q(project), "--object", "spam", "--trials", "3", "--views", "3"});
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_EQ(again.err, "error: recording 'spam-v3-s1-01' already exists (choose another --seed)\n");
  EXPECT_EQ(recordings(), 2);

  auto fuse = run({"mesh", "fuse", q(project), "--json"});
  ASSERT_EQ(fuse.exitCode, 0) << fuse.err;
  const json f = fuse.last();
  ASSERT_EQ(f["meshes"].size(), 4u);  // one per recording and method
  for (const auto& m : f["meshes"]) {
    for (const char* key : {"id", "recording", "method", "points", "triangles", "ms"}) EXPECT_TRUE(m.contains(key)) << key;
    EXPECT_EQ(m["points"], 18);  // Table I: 3 views, 18 points
    EXPECT_GE(m["triangles"].get<int>(), 8);
    EXPECT_GT(m["ms"].get<double>(), 0);
  }
  EXPECT_EQ(meshes(), 4);

  const fs::path plot = dir / "fig8.png";
  auto eval = run({"mesh", "evaluate", q(project), "--json", "--plot", q(plot)});
  ASSERT_EQ(eval.exitCode, 0) << eval.err;
  const json e = eval.last();
  ASSERT_EQ(e["objects"].size(), 1u);
  const json& o = e["objects"][0];
  EXPECT_EQ(o["name"], "spam");
  EXPECT_EQ(o["recordings"], 2);
  const double mean = o["e_mean_mm"]["mean"].get<double>();
  EXPECT_GT(mean, 0);
  EXPECT_LT(mean, 100);  // a 97 x 50 x 82 mm can
  EXPECT_LE(o["e_mean_mm"]["min"].get<double>(), mean);
  EXPECT_GE(o["e_mean_mm"]["max"].get<double>(), mean);
  EXPECT_GT(o["mask_iou"].get<double>(), 0.7);
  EXPECT_DOUBLE_EQ(e["mean_e_mean_mm"].get<double>(), mean);
  EXPECT_LT(e["quadrature_error_mm"].get<double>(), 2.0);
  EXPECT_EQ(e["table_i"][0]["views"], 3);
  const cv::Mat fig = cv::imread(plot.string());
  ASSERT_FALSE(fig.empty());
  EXPECT_EQ(fig.cols, 1100);

  const int meshId = f["meshes"][1]["id"].get<int>();
  // The picture without a display: the command starts its own Xvfb.
  auto env = QProcessEnvironment::systemEnvironment();
  env.remove("DISPLAY");
  const fs::path png = dir / "mesh.png";
  auto render = run({"mesh", "render", q(project), QString::number(meshId), "--out", q(png), "--size", "400x300", "--json"}, env);
  ASSERT_EQ(render.exitCode, 0) << render.err;
  EXPECT_TRUE(render.last()["own_display"].get<bool>());
  const cv::Mat pic = cv::imread(png.string());
  ASSERT_EQ(pic.size(), cv::Size(400, 300));
  cv::Mat grey;
  cv::cvtColor(pic, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey < 150), 400);  // mesh, points and sphere, not an empty background

  // No display and no Xvfb: one line, no file.
  auto noX = env;
  noX.insert("PATH", "/nonexistent");
  const fs::path none = dir / "none.png";
  auto failed = run({"mesh", "render", q(project), QString::number(meshId), "--out", q(none)}, noX);
  EXPECT_EQ(failed.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(failed)) << failed.err;
  EXPECT_NE(failed.err.find("Xvfb is not installed"), std::string::npos) << failed.err;
  EXPECT_FALSE(fs::exists(none));

  // Exports read back by VTK's readers match the stored mesh.
  auto p = project::Project::open(project, true);
  auto stored = (*p)->meshStore().mesh(meshId);
  ASSERT_TRUE(stored.ok());
  for (const char* format : {"ply", "stl", "obj"}) {
    const fs::path file = dir / (std::string("mesh.") + format);
    auto ex = run({"mesh", "export", q(project), QString::number(meshId), "--format", format, "--out", q(file)});
    ASSERT_EQ(ex.exitCode, 0) << ex.err;
    auto back = meshvtk::readMesh(file, *meshvtk::parseFormat(format));
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_EQ(back->faces.size() * 3, stored->faces.size()) << format;
    EXPECT_EQ(back->vertices.size() * 3, stored->vertices.size()) << format;
  }
  auto csv = run({"mesh", "export", q(project), QString::number(meshId), "--format", "csv", "--out", q(dir / "d.csv")});
  ASSERT_EQ(csv.exitCode, 0) << csv.err;
  std::ifstream in(dir / "d.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "phi_rad,theta_rad,d_mm,d_gt_mm,e_mm");
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 16 * 8);
  auto badFormat = run({"mesh", "export", q(project), QString::number(meshId), "--format", "3ds", "--out", q(dir / "x")});
  EXPECT_EQ(badFormat.exitCode, 2);
  EXPECT_TRUE(oneErrorLine(badFormat));

  auto grasp = run({"mesh", "grasp", q(project), QString::number(meshId), "--json"});
  ASSERT_EQ(grasp.exitCode, 0) << grasp.err;
  const json g = grasp.last();
  ASSERT_EQ(g["frames"].size(), 12u);
  EXPECT_EQ(g["frames"][0]["phase"], "pre-grasp");
  EXPECT_EQ(g["frames"].back()["phase"], "grasp");
  EXPECT_NEAR(g["frames"][0]["aperture_mm"].get<double>(), 1.3 * g["frames"][0]["diameter_mm"].get<double>(), 1e-6);
}

TEST_F(MeshCli, ImportAndItsBadInputs) {
  const fs::path folders = dir / "recs";
  auto sim = run({"mesh", "simulate", q(project), "--object", "bowl", "--size", "88x72", "--out", q(folders)});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const fs::path rec = folders / "bowl-v2-s1-01";
  ASSERT_TRUE(fs::exists(rec / "views.csv"));

  const fs::path other = dir / "q.handeye";
  ASSERT_EQ(run({"project", "create", q(other)}).exitCode, 0);
  auto imported = run({"mesh", "import", q(other), q(rec), "--json"});
  ASSERT_EQ(imported.exitCode, 0) << imported.err;
  EXPECT_EQ(imported.last()["recordings"][0]["name"], "bowl-v2-s1-01");
  EXPECT_EQ(imported.last()["recordings"][0]["object"], "bowl");
  auto twice = run({"mesh", "import", q(other), q(rec)});
  EXPECT_EQ(twice.exitCode, 1);
  EXPECT_EQ(twice.err, "error: recording 'bowl-v2-s1-01' already exists\n");

  auto breakCsv = [&](const std::string& name, const std::function<std::string(std::string)>& edit) {
    const fs::path copy = dir / "bad" / name;
    fs::create_directories(copy.parent_path());
    fs::copy(rec, copy, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    std::ifstream in(copy / "views.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    in.close();
    std::ofstream(copy / "views.csv") << edit(ss.str());
    return copy;
  };
  const int before = recordings();
  // Missing columns.
  auto missing = breakCsv("bowl-missing", [](std::string s) { return s.replace(s.find(",d77"), 4, ""); });
  auto r = run({"mesh", "import", q(project), q(missing)});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(r)) << r.err;
  EXPECT_NE(r.err.find("lacks the column d77"), std::string::npos) << r.err;
  // A quaternion that is not unit length.
  auto quat = breakCsv("bowl-quat", [](std::string s) {
    const auto row = s.find('\n') + 1;
    const auto qw = s.find(',', row) + 1;
    return s.replace(qw, s.find(',', qw) - qw, "3.0");
  });
  r = run({"mesh", "import", q(project), q(quat)});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(r)) << r.err;
  EXPECT_NE(r.err.find("quaternion has length"), std::string::npos) << r.err;
  EXPECT_EQ(recordings(), before);

  // All-empty masks and a depth grid of NaN: the recording imports; fusing it is one line.
  const fs::path empty = dir / "bad" / "bowl-empty";
  fs::copy(rec, empty, fs::copy_options::recursive);
  for (const auto& e : fs::directory_iterator(empty / "masks"))
    cv::imwrite(e.path().string(), cv::Mat::zeros(72, 88, CV_8UC1));
  ASSERT_EQ(run({"mesh", "import", q(project), q(empty)}).exitCode, 0);
  auto fused = run({"mesh", "fuse", q(project), "--recording", "bowl-empty", "--method", "hull"});
  EXPECT_EQ(fused.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(fused)) << fused.err;
  EXPECT_NE(fused.err.find("fewer than 4 non-coplanar points"), std::string::npos) << fused.err;
  EXPECT_NE(fused.err.find("mask is empty after the opening"), std::string::npos) << fused.err;
  const fs::path nan = breakCsv("bowl-nan", [](std::string s) {
    std::string out = s.substr(0, s.find('\n') + 1);
    std::istringstream ss(s.substr(out.size()));
    for (std::string line; std::getline(ss, line);) {
      std::string row;
      int field = 0;
      std::istringstream cells(line);
      for (std::string c; std::getline(cells, c, ','); ++field) row += (field ? "," : "") + (field >= 9 ? "nan" : c);
      out += row + "\n";
    }
    return out;
  });
  ASSERT_EQ(run({"mesh", "import", q(project), q(nan)}).exitCode, 0);
  fused = run({"mesh", "fuse", q(project), "--recording", "bowl-nan", "--json"});
  EXPECT_EQ(fused.exitCode, 1);
  EXPECT_NE(fused.err.find("no valid ToF zone"), std::string::npos) << fused.err;
  const json failedJson = fused.last();  // a NaN number would not parse
  ASSERT_FALSE(failedJson.is_discarded()) << fused.out;
  EXPECT_FALSE(failedJson["ok"].get<bool>());
  EXPECT_EQ(meshes(), 0);
  auto nothing = run({"mesh", "import", q(project), q(dir / "nowhere")});
  EXPECT_EQ(nothing.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(nothing));
}

TEST_F(MeshCli, HelpAndUsage) {
  for (const char* cmd : {"simulate", "import", "list", "fuse", "evaluate", "render", "export", "grasp"}) {
    auto h = run({"mesh", cmd, "--help"});
    EXPECT_EQ(h.exitCode, 0) << cmd;
    EXPECT_NE(h.out.find(std::string("Usage: handeye mesh ") + cmd), std::string::npos) << cmd << h.out;
  }
  auto bad = run({"mesh", "fuse", q(project), "--method", "cgal"});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_EQ(bad.err, "error: unknown fusion method 'cgal' (expected paper or hull)\n");
  auto views = run({"mesh", "simulate", q(project), "--views", "6"});
  EXPECT_EQ(views.exitCode, 1);
  EXPECT_EQ(views.err, "error: --views '6' must be an integer from 1 to 5\n");
  auto noRecordings = run({"mesh", "fuse", q(project)});
  EXPECT_EQ(noRecordings.exitCode, 1);
  EXPECT_TRUE(oneErrorLine(noRecordings));
  auto noMesh = run({"mesh", "render", q(project), "7", "--out", q(dir / "x.png")});
  EXPECT_EQ(noMesh.exitCode, 1);
  EXPECT_EQ(noMesh.err, "error: mesh 7 does not exist\n");
}
