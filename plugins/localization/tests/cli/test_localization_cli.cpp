// `handeye locate ...` end to end: the real binary and plugin on temporary projects. The happy
// path (simulate, train, evaluate, export with the ONNX file run by cv::dnn, capture, replay)
// and every bad input of the issue (one line, exit code, nothing stored), plus SIGKILL during
// an import and a training losing nothing acknowledged.
#include <handeye/localize/capture.h>
#include <handeye/localize/simulator.h>
#include <handeye/project/project.h>

#include <handeye/testsupport/commalocale.h>
#include <handeye/testsupport/process.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <QCoreApplication>
#include <QProcess>

#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>

#include <handeye/localize/ann.h>
#include <sstream>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

namespace fs = std::filesystem;
using namespace handeye;
using nlohmann::json;

namespace {

using testsupport::Output;
using testsupport::q;
using testsupport::TempDir;

Output run(const QStringList& args, int timeoutMs = 240000) {
  return testsupport::runProcess(QStringLiteral(HANDEYE_BIN), args, timeoutMs);
}

json lastJson(const std::string& out) {
  const auto end = out.find_last_not_of("\n");
  const auto start = out.rfind('\n', end);
  return json::parse(out.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1));
}

fs::path newProject(const TempDir& dir, const std::string& name = "p.handeye") {
  const fs::path f = dir / name;
  auto p = project::Project::create(f);
  EXPECT_TRUE(p.ok()) << p.message();
  return f;
}

// A project with the simulated table set (made once, copied per test).
fs::path tableTemplate() {
  static TempDir dir;
  static fs::path f = [] {
    fs::path file = newProject(dir, "table.handeye");
    Output o = run({"locate", "simulate", q(file), "--dataset", "table"});
    EXPECT_EQ(o.exitCode, 0) << o.err;
    return file;
  }();
  return f;
}
fs::path copyTable(const TempDir& dir) {
  fs::copy_file(tableTemplate(), dir / "t.handeye");
  return dir / "t.handeye";
}

std::size_t datasetCount(const fs::path& f) {
  auto p = project::Project::open(f, true);
  EXPECT_TRUE(p.ok()) << p.message();
  auto d = (*p)->locStore().datasets();
  EXPECT_TRUE(d.ok()) << d.message();
  return d->size();
}

// One "error: ..." line containing `message`, exit code `code`, no dataset added.
void expectRefused(const fs::path& project, const QStringList& args, const std::string& message, int code = 1) {
  const bool existed = fs::exists(project);
  const std::size_t before = existed ? datasetCount(project) : 0;
  Output o = run(args);
  EXPECT_EQ(o.exitCode, code) << o.err;
  EXPECT_EQ(o.err.rfind("error: ", 0), 0u) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_NE(o.err.find(message), std::string::npos) << "got: " << o.err;
  if (existed) EXPECT_EQ(datasetCount(project), before);
  else EXPECT_FALSE(fs::exists(project));
}

std::string header() {
  return "v0,v1,v2,v3,v4,v5,v6,v7,v8,v9,v10,v11,v12,p0,p1,p2";
}

// A CSV of simulated rows in a shuffled column order.
void writeCsv(const fs::path& f, int rows, std::uint64_t seed, bool withSplit) {
  localize::SimulatorParams sp;
  sp.seed = seed;
  sp.points3d = rows;
  const auto d = localize::Simulator(sp).dataset3d();
  std::ofstream out(f);
  out.precision(17);
  out << "p2,v12,v11,v10,v9,v8,v7,v6,v5,v4,v3,v2,v1,v0,p1,p0" << (withSplit ? ",split,point" : "") << "\n";
  int i = 0;
  for (const auto& s : d.rows) {
    out << s.p[2];
    for (int k = 12; k >= 0; --k) out << ',' << s.v[k];
    out << ',' << s.p[1] << ',' << s.p[0];
    if (withSplit) out << ',' << (i % 4 == 0 ? "test" : "train") << ',' << i;
    out << '\n';
    ++i;
  }
}

}  // namespace

TEST(LocateCli, EveryCommandAnswersHelp) {
  for (const char* c : {"simulate", "import", "capture", "train", "sweep", "evaluate", "export"}) {
    Output o = run({"locate", c, "--help"});
    EXPECT_EQ(o.exitCode, 0) << c;
    EXPECT_NE(o.out.find("Usage: handeye locate " + std::string(c)), std::string::npos) << o.out;
  }
}

TEST(LocateCli, SimulateTrainEvaluateExport) {
  TempDir dir;
  const fs::path f = copyTable(dir);
  Output t = run({"locate", "train", q(f), "--model", "ann", "--runs", "2", "--json"});
  ASSERT_EQ(t.exitCode, 0) << t.err;
  const json tj = lastJson(t.out);
  EXPECT_TRUE(tj["ok"].get<bool>());
  EXPECT_EQ(tj["runs"].size(), 2u);
  EXPECT_GT(tj["test_mean_cm"].get<double>(), 0.1);
  Output g = run({"locate", "train", q(f), "--model", "gp", "--generations", "15", "--json"});
  ASSERT_EQ(g.exitCode, 0) << g.err;
  EXPECT_EQ(lastJson(g.out)["formulas"].size(), 2u);
  Output e = run({"locate", "evaluate", q(f), "--json", "--scatter", q(dir / "fig8.png")});
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const json ej = lastJson(e.out);
  for (const char* m : {"ann", "gp", "baseline", "floor"}) {
    ASSERT_TRUE(ej["models"].contains(m)) << m;
    for (const char* k : {"mean_2d_cm", "median_2d_cm", "std_2d_cm", "mean_x_cm", "mean_y_cm"})
      EXPECT_TRUE(ej["models"][m]["test"][k].is_number()) << m << " " << k;
    EXPECT_EQ(ej["models"][m]["test"]["mean_abs_mm"].size(), 3u);
    EXPECT_TRUE(ej["models"][m]["train"]["mean_2d_cm"].is_number());
  }
  EXPECT_FALSE(ej["models"].contains("ann3"));  // not trained: absent
  const double ann = ej["models"]["ann"]["test"]["mean_2d_cm"], floor = ej["models"]["floor"]["test"]["mean_2d_cm"];
  EXPECT_GT(ann, floor);
  EXPECT_LT(ann, ej["models"]["baseline"]["test"]["mean_2d_cm"].get<double>());
  EXPECT_EQ(ej["relative"].size(), 9u);  // Table 3
  EXPECT_FALSE(cv::imread((dir / "fig8.png").string()).empty());
  // The plain output is the table.
  Output plain = run({"locate", "evaluate", q(f)});
  EXPECT_NE(plain.out.find("Average 2D Error (cm)"), std::string::npos);
  EXPECT_NE(plain.out.find("Table 3"), std::string::npos);
  {
    auto p = project::Project::open(f, true);
    auto ds = (*p)->locStore().latestDataset();
    auto ev = (*p)->locStore().latestEvaluation(ds->id);
    ASSERT_TRUE(ev.ok() && *ev);
    EXPECT_EQ(json::parse((*ev)->resultJson)["models"]["ann"]["test"]["mean_2d_cm"].get<double>(), ann);
    EXPECT_FALSE((*ev)->scatterPng.empty());
  }
  // Export: the ONNX file in cv::dnn gives the in-app estimates of the evaluation.
  Output x = run({"locate", "export", q(f), "ann", "--out", q(dir / "out"), "--json"});
  ASSERT_EQ(x.exitCode, 0) << x.err;
  for (const char* file : {"ann.json", "ann.h", "ann.onnx"}) EXPECT_TRUE(fs::exists(dir / "out" / file)) << file;
  cv::dnn::Net net = cv::dnn::readNetFromONNX((dir / "out" / "ann.onnx").string());
  auto p = project::Project::open(f, true);
  auto ds = (*p)->locStore().latestDataset();
  auto rows = (*p)->locStore().rows(ds->id);
  auto model = (*p)->locStore().latestModel(ds->id, "ann");
  auto m = localize::AnnModel::fromJson((*model)->modelJson);
  ASSERT_TRUE(m.ok());
  cv::Mat in(10, 13, CV_32F);
  for (int r = 0; r < 10; ++r)
    for (int k = 0; k < 13; ++k) in.at<float>(r, k) = float((*rows)[r].v[k]);
  net.setInput(in);
  cv::Mat out = net.forward();
  for (int r = 0; r < 10; ++r) {
    localize::Features v;
    for (int k = 0; k < 13; ++k) v[k] = in.at<float>(r, k);
    const auto y = m->predict(v);
    EXPECT_NEAR(out.at<float>(r, 0), y[0], 2e-5);
    EXPECT_NEAR(out.at<float>(r, 1), y[1], 2e-5);
  }
  Output gx = run({"locate", "export", q(f), "gp", "--out", q(dir / "out")});
  ASSERT_EQ(gx.exitCode, 0) << gx.err;
  std::ifstream txt(dir / "out" / "gp.txt");
  std::string line;
  std::getline(txt, line);
  EXPECT_EQ(line.rfind("x = ", 0), 0u);
}

TEST(LocateCli, HiddenAutoChoosesTheSizeOnHeldOutTrainingRows) {
  TempDir dir;
  const fs::path f = copyTable(dir);
  Output a = run({"locate", "train", q(f), "--model", "ann", "--hidden", "auto", "--runs", "1", "--json"});
  ASSERT_EQ(a.exitCode, 0) << a.err;
  const json aj = lastJson(a.out);
  ASSERT_EQ(aj["hidden_selection"].size(), 6u);
  int chosen = 0;
  double best = 1e300;
  for (const auto& row : aj["hidden_selection"])
    if (row["validation_rmse_cm"].get<double>() < best) {
      best = row["validation_rmse_cm"].get<double>();
      chosen = row["hidden"].get<int>();
    }
  EXPECT_EQ(aj["settings"]["hidden"][0].get<int>(), chosen);
  // The chosen size trains exactly as asking for it by number does (the same seeds).
  Output n = run({"locate", "train", q(f), "--model", "ann", "--hidden", QString::number(chosen), "--runs", "1", "--json"});
  ASSERT_EQ(n.exitCode, 0) << n.err;
  const json nj = lastJson(n.out);
  EXPECT_FALSE(nj.contains("hidden_selection"));
  EXPECT_EQ(nj["test_mean_cm"].get<double>(), aj["test_mean_cm"].get<double>());
  EXPECT_NEAR(nj["runs"][0]["validation_rmse_cm"].get<double>(), best, 1e-12);
  expectRefused(f, {"locate", "train", q(f), "--model", "ann3", "--hidden", "auto"}, "--hidden auto chooses the paper network's size");
  expectRefused(f, {"locate", "train", q(f), "--model", "ann", "--hidden", "often"}, "--hidden 'often' is not an integer", 2);
}

TEST(LocateCli, SweepAndThe3dSet) {
  TempDir dir;
  const fs::path f = copyTable(dir);
  Output sw = run({"locate", "sweep", q(f), "--from", "2", "--to", "3", "--trials", "2", "--json"});
  ASSERT_EQ(sw.exitCode, 0) << sw.err;
  const json sj = lastJson(sw.out);
  ASSERT_EQ(sj["rows"].size(), 2u);
  for (const auto& r : sj["rows"]) {
    EXPECT_LE(r["min_cm"].get<double>(), r["mean_cm"].get<double>());
    EXPECT_LE(r["mean_cm"].get<double>(), r["max_cm"].get<double>());
  }
  Output s3 = run({"locate", "simulate", q(f), "--dataset", "3d", "--seed", "2", "--json"});
  ASSERT_EQ(s3.exitCode, 0) << s3.err;
  EXPECT_EQ(lastJson(s3.out)["rows"].get<int>(), 1036);
  Output t = run({"locate", "train", q(f), "--model", "ann", "--runs", "1", "--hidden", "4", "--dataset", "3d"});
  ASSERT_EQ(t.exitCode, 0) << t.err;
  Output e = run({"locate", "evaluate", q(f), "--dataset", "3d", "--json"});
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const json ej = lastJson(e.out);
  EXPECT_TRUE(ej["models"]["ann"]["test"]["mean_abs_mm"][2].is_number());  // z for a 3D model
  EXPECT_TRUE(ej["models"]["ann"]["test"]["mean_3d_mm"].is_number());
  EXPECT_FALSE(ej.contains("relative"));
}

TEST(LocateCli, ImportChecksEverythingFirst) {
  TempDir dir;
  const fs::path f = newProject(dir);
  // A good file (columns in another order, a split column).
  writeCsv(dir / "good.csv", 60, 3, true);
  Output ok = run({"locate", "import", q(f), q(dir / "good.csv"), "--json"});
  ASSERT_EQ(ok.exitCode, 0) << ok.err;
  const json j = lastJson(ok.out);
  EXPECT_EQ(j["rows"].get<int>(), 60);
  EXPECT_EQ(j["test"].get<int>(), 15);  // the file's own split
  {
    auto p = project::Project::open(f, true);
    auto d = (*p)->locStore().dataset("good");
    ASSERT_TRUE(d.ok()) << d.message();
    EXPECT_EQ(d->kind, "3d");
    auto rows = (*p)->locStore().rows(d->id);
    EXPECT_EQ((*rows)[0].split, "test");
    EXPECT_EQ((*rows)[1].point, 1);
  }
  // Missing columns.
  std::ofstream(dir / "missing.csv") << "v0,v1,v2\n1,2,3\n";
  expectRefused(f, {"locate", "import", q(f), q(dir / "missing.csv")}, "lacks the columns v3, v4, v5");
  // Text in a numeric field, with the row number.
  writeCsv(dir / "text.csv", 30, 4, false);
  {
    std::ifstream in(dir / "text.csv");
    std::string all((std::istreambuf_iterator<char>(in)), {}), out;
    std::stringstream ss(all);
    std::string l;
    int n = 0;
    while (std::getline(ss, l)) {
      if (n == 7) l = l.substr(0, l.find(',')) + ",abc" + l.substr(l.find(',', l.find(',') + 1));
      out += l + "\n";
      ++n;
    }
    std::ofstream(dir / "text.csv") << out;
  }
  expectRefused(f, {"locate", "import", q(f), q(dir / "text.csv")}, "row 7 (line 8): v12 'abc' is not a number");
  // NaN.
  std::ofstream(dir / "nan.csv") << header() << "\n" << "1,2,3,4,5,6,7,8,9,1,1,1,1,0.1,0.2,nan\n";
  expectRefused(f, {"locate", "import", q(f), q(dir / "nan.csv")}, "row 1 (line 2): p2 is not a finite number");
  // A point beyond any int (converting it was undefined behaviour), and a column named twice.
  std::ofstream(dir / "bigpoint.csv") << header() << ",point\n" << "1,2,3,4,5,6,7,8,9,1,1,1,1,0.1,0.2,0.3,1e30\n";
  expectRefused(f, {"locate", "import", q(f), q(dir / "bigpoint.csv")},
                "row 1 (line 2): point '1e30' is not a reference-point number (0 to 1000000000)");
  std::ofstream(dir / "twice.csv") << header() << ",v3\n" << "1,2,3,4,5,6,7,8,9,1,1,1,1,0.1,0.2,0.3,4\n";
  expectRefused(f, {"locate", "import", q(f), q(dir / "twice.csv")}, "column 'v3' appears twice in the header");
  // Empty.
  std::ofstream(dir / "empty.csv") << header() << "\n";
  expectRefused(f, {"locate", "import", q(f), q(dir / "empty.csv")}, "has a header but no data rows");
  std::ofstream(dir / "nothing.csv") << "";
  expectRefused(f, {"locate", "import", q(f), q(dir / "nothing.csv")}, "is empty");
  // A test split with under 5 rows.
  {
    std::ofstream out(dir / "small.csv");
    out << header() << ",split\n";
    for (int i = 0; i < 40; ++i) {
      for (int k = 0; k < 13; ++k) out << i * 13 + k << ',';
      out << "0.1,0.2," << i * 0.01 << ',' << (i < 3 ? "test" : "train") << '\n';
    }
  }
  expectRefused(f, {"locate", "import", q(f), q(dir / "small.csv")}, "test split of dataset 'small' has 3 rows; at least 5 are needed");
  // Duplicates.
  {
    std::ofstream out(dir / "dup.csv");
    out << header() << "\n";
    for (int i = 0; i < 3; ++i) out << "1,2,3,4,5,6,7,8,9,1,1,1,1,0.1,0.2,0.3\n";
  }
  expectRefused(f, {"locate", "import", q(f), q(dir / "dup.csv")}, "row 2 duplicates row 1");
  // The same name twice.
  expectRefused(f, {"locate", "import", q(f), q(dir / "good.csv")}, "dataset 'good' already exists");
  // Usage errors.
  expectRefused(f, {"locate", "simulate", q(f), "--dataset", "moon"}, "--dataset 'moon' is not table or 3d", 2);
  expectRefused(f, {"locate", "train", q(f), "--model", "svm"}, "--model 'svm' is not ann, ann3 or gp", 2);
  expectRefused(f, {"locate", "train", q(f), "--dataset", "nope"}, "no localization dataset 'nope' (have: good)");
  expectRefused(dir / "none.handeye", {"locate", "evaluate", q(dir / "none.handeye")}, "does not exist");
}

// The child process's environment for a locale with a decimal comma; empty when there is none.
QProcessEnvironment commaLocale(const TempDir& dir) {
  QProcessEnvironment env;
  const testsupport::CommaLocale l = testsupport::findCommaLocale(dir.path());
  if (!l.found()) return env;
  if (!l.locPath.empty()) env.insert("LOCPATH", QString::fromStdString(l.locPath));
  env.insert("LC_ALL", QString::fromStdString(l.name));
  return env;
}

// QCoreApplication hands the user's locale to the C library; under de_DE strtod() stopped at
// the '.' of every CSV number ("v0 '48.9656' is not a number") and printf() wrote "0,5". The
// same CSV must import to the same rows, and the exported formulas and JSON must keep '.'.
TEST(LocateCli, NumbersInFilesIgnoreTheUsersLocale) {
  TempDir dir;
  const QProcessEnvironment env = commaLocale(dir);
  if (env.isEmpty()) GTEST_SKIP() << "no locale with a decimal comma (localedef -i de_DE -f UTF-8 de_DE.UTF-8)";
  writeCsv(dir / "rows.csv", 60, 5, false);
  const fs::path c = newProject(dir, "c.handeye"), comma = newProject(dir, "comma.handeye");
  Output inC = run({"locate", "import", q(c), q(dir / "rows.csv")});
  ASSERT_EQ(inC.exitCode, 0) << inC.err;
  Output inComma = testsupport::runProcess(QStringLiteral(HANDEYE_BIN),
                                           {"locate", "import", q(comma), q(dir / "rows.csv")}, 60000, env);
  ASSERT_EQ(inComma.exitCode, 0) << inComma.err;
  EXPECT_EQ(inComma.out, inC.out);
  auto rowsOf = [](const fs::path& f, const std::string& name = "rows") {
    auto p = project::Project::open(f, true);
    EXPECT_TRUE(p.ok()) << p.message();
    auto d = (*p)->locStore().dataset(name);
    EXPECT_TRUE(d.ok()) << d.message();
    auto rows = (*p)->locStore().rows(d->id);
    EXPECT_TRUE(rows.ok()) << rows.message();
    std::vector<double> out;
    for (const auto& r : *rows) {
      for (double v : r.v) out.push_back(v);
      for (double v : r.p) out.push_back(v);
    }
    return out;
  };
  const std::vector<double> a = rowsOf(c), b = rowsOf(comma);
  ASSERT_EQ(a.size(), 60u * 16u);
  EXPECT_EQ(a, b);
  // The same rows as a spreadsheet of such a locale saves them: ';' between the columns and a
  // decimal comma.
  {
    std::ifstream in(dir / "rows.csv");
    std::string all((std::istreambuf_iterator<char>(in)), {});
    std::replace(all.begin(), all.end(), ',', ';');
    std::replace(all.begin(), all.end(), '.', ',');
    std::ofstream(dir / "semi.csv") << all;
  }
  Output semi = run({"locate", "import", q(c), q(dir / "semi.csv")});
  ASSERT_EQ(semi.exitCode, 0) << semi.err;
  EXPECT_EQ(rowsOf(c, "semi"), a);
  // A symbolic-regression model trained and exported under each: the same files, byte for
  // byte (under de_DE the formulas said "0,0008539*v7", and the C++ header compiled that as
  // the comma operator).
  auto trainAndExport = [&](const fs::path& project, const QProcessEnvironment& e, const std::string& out) {
    Output t = testsupport::runProcess(QStringLiteral(HANDEYE_BIN),
                                       {"locate", "train", q(project), "--model", "gp", "--generations", "5", "--dataset", "rows"}, 120000, e);
    EXPECT_EQ(t.exitCode, 0) << t.err;
    Output x = testsupport::runProcess(QStringLiteral(HANDEYE_BIN),
                                       {"locate", "export", q(project), "gp", "--dataset", "rows", "--out", q(dir / out)}, 60000, e);
    EXPECT_EQ(x.exitCode, 0) << x.err;
    return t.out;
  };
  EXPECT_EQ(trainAndExport(comma, env, "comma"), trainAndExport(c, {}, "c"));
  auto text = [](const fs::path& f) {
    std::ifstream in(f);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  for (const char* file : {"gp.txt", "gp.h", "gp.json"}) {
    const std::string inC = text(dir / "c" / file);
    ASSERT_FALSE(inC.empty()) << file;
    EXPECT_EQ(text(dir / "comma" / file), inC) << file;
  }
  EXPECT_NE(text(dir / "c" / "gp.txt").find("0."), std::string::npos);
}

TEST(LocateCli, CaptureFromSimulatorAndReplay) {
  TempDir dir;
  const fs::path f = newProject(dir);
  Output c = run({"locate", "capture", q(f), "--from-simulator", "--filter", "threshold", "--poses", "2", "--json"});
  ASSERT_EQ(c.exitCode, 0) << c.err;
  const json j = lastJson(c.out);
  EXPECT_EQ(j["rows"].get<int>(), 64);
  EXPECT_GT(j["train"].get<int>() + j["test"].get<int>(), 40);
  {
    auto p = project::Project::open(f, true);
    auto d = (*p)->locStore().dataset("capture");
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->rejectedCount, j["rejected"].get<int>());
    auto rows = (*p)->locStore().rows(d->id);
    for (const auto& r : *rows)
      if (!r.rejection.empty()) {
        EXPECT_NE(r.rejection.find("not found"), std::string::npos) << r.rejection;
      }
  }
  // A recorded folder replays; a filter that finds nothing stores nothing.
  localize::Simulator sim;
  localize::SimulatorSource src(sim, 1, 2);
  std::vector<localize::Frame> frames;
  for (int i = 0; i < 32; ++i) frames.push_back(**src.next());
  ASSERT_TRUE(localize::writeReplayFolder(dir / "rec", frames).ok());
  Output r = run({"locate", "capture", q(f), "--replay", q(dir / "rec"), "--name", "replayed", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(lastJson(r.out)["rows"].get<int>(), 32);
  for (auto& fr : frames) {
    fr.left.setTo(cv::Scalar(90, 90, 90));
    fr.right.setTo(cv::Scalar(90, 90, 90));
  }
  ASSERT_TRUE(localize::writeReplayFolder(dir / "grey", frames).ok());
  expectRefused(f, {"locate", "capture", q(f), "--replay", q(dir / "grey"), "--name", "grey"},
                "found the object in none of the 32 frames; nothing stored");
  // An evolved CGP filter of the project as the segmentation: node 0 = R - G (inputs grey, R,
  // G, ...), foreground above 60, stored as the best of a run.
  {
    auto p = project::Project::open(f);
    ASSERT_TRUE(p.ok());
    project::RunRecord rr;
    rr.status = "finished";
    rr.className = "red-block";
    rr.engineVersion = "test";
    rr.datasetJson = "{}";
    auto id = (*p)->runStore().createRun(rr);
    ASSERT_TRUE(id.ok()) << id.message();
    project::EpochWrite ep;
    project::BestRecord b;
    b.genomeJson = R"({"format":"handeye-cgp-genome","version":1,"threshold":60,"inverted":false,)"
                   R"("nodes":[{"f":"sub","c0":2,"c1":3,"p0":0,"p1":0,"p2":0,"gf":0,"go":0}]})";
    ep.bests.push_back(b);
    ASSERT_TRUE((*p)->runStore().writeEpoch(*id, ep).ok());
  }
  Output cg = run({"locate", "capture", q(f), "--replay", q(dir / "rec"), "--filter", "1", "--name", "cgp", "--json"});
  ASSERT_EQ(cg.exitCode, 0) << cg.err;
  {
    auto p = project::Project::open(f, true);
    auto a = (*p)->locStore().rows((*p)->locStore().dataset("replayed")->id);
    auto b = (*p)->locStore().rows((*p)->locStore().dataset("cgp")->id);
    ASSERT_EQ(a->size(), b->size());
    int compared = 0;
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!(*a)[i].rejection.empty() || !(*b)[i].rejection.empty()) continue;
      ++compared;
      EXPECT_NEAR((*a)[i].v[0], (*b)[i].v[0], 1.5);  // both filters find the same block
      EXPECT_NEAR((*a)[i].v[3], (*b)[i].v[3], 1.5);
    }
    EXPECT_GT(compared, 20);
  }
  expectRefused(f, {"locate", "capture", q(f), "--replay", q(dir / "rec"), "--filter", "7"}, "run 7 does not exist");
  expectRefused(f, {"locate", "capture", q(f), "--replay", q(dir / "rec"), "--from-simulator"},
                "give exactly one of --from-simulator and --replay DIR", 2);
}

TEST(LocateCli, SigkillDuringImportAndTrainingLosesNothingAcknowledged) {
  TempDir dir;
  const fs::path f = copyTable(dir);
  writeCsv(dir / "big.csv", 3000, 5, false);
  for (int attempt = 0; attempt < 2; ++attempt) {
    QProcess p;
    const QStringList args = attempt == 0
                                 ? QStringList{"locate", "import", q(f), q(dir / "big.csv"), "--name", "big"}
                                 : QStringList{"locate", "train", q(f), "--model", "ann", "--dataset", "table"};
    p.start(QStringLiteral(HANDEYE_BIN), args);
    ASSERT_TRUE(p.waitForStarted(10000));
    std::this_thread::sleep_for(std::chrono::milliseconds(attempt == 0 ? 600 : 1500));
    ::kill(pid_t(p.processId()), SIGKILL);
    p.waitForFinished(10000);
    auto opened = project::Project::open(f, true);
    ASSERT_TRUE(opened.ok()) << opened.message();
    auto sets = (*opened)->locStore().datasets();
    ASSERT_TRUE(sets.ok());
    auto table = (*opened)->locStore().dataset("table");
    ASSERT_TRUE(table.ok());
    EXPECT_EQ(table->rowCount, 1033);  // the acknowledged dataset is whole
    for (const auto& d : *sets)
      if (d.name == "big") {
        EXPECT_EQ(d.rowCount, 3000);  // all or nothing
      }
    EXPECT_EQ((*opened)->integrityCheck().value(), "ok");
  }
}

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
