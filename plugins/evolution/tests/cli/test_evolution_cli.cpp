// `handeye evolve ...` end to end: the real binary and plugin on temporary projects. Covers the
// happy path (run, status, export, graph, apply), resume after SIGKILL giving the uninterrupted
// result, and every bad input (message, exit code, no stored row changed).
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/objects.h>
#include <handeye/common/numbers.h>
#include <handeye/demo/demo.h>
#include <handeye/project/project.h>

#include <handeye/testsupport/demoproject.h>
#include <handeye/testsupport/process.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <QCoreApplication>
#include <QProcess>

#include <handeye/cgp/apply.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

namespace fs = std::filesystem;
using namespace handeye;
using project::Project;
using project::Role;
using nlohmann::json;

namespace {

using testsupport::copyDemo;
using testsupport::Output;
using testsupport::q;
using testsupport::TempDir;

Output runHandeye(const QStringList& args, int timeoutMs = 240000) {
  return testsupport::runProcess(QStringLiteral(HANDEYE_BIN), args, timeoutMs);
}

QStringList evolve(std::initializer_list<QString> args) {
  QStringList l{"evolve"};
  for (const auto& a : args) l << a;
  return l;
}

// Everything a command could change, counted through the Project API.
struct Rows {
  std::size_t runs = 0, artefacts = 0, stats = 0, bests = 0;
  std::vector<std::string> statuses;
  bool operator==(const Rows&) const = default;
};
Rows countRows(const fs::path& file) {
  Rows rows;
  auto p = Project::open(file, true);
  EXPECT_TRUE(p.ok()) << p.message();
  if (!p.ok()) return rows;
  auto runs = (*p)->runs();
  rows.runs = runs->size();
  rows.artefacts = (*p)->artefacts()->size();
  for (const auto& r : *runs) {
    rows.stats += (*p)->generationStats(r.id)->size();
    rows.bests += (*p)->bests(r.id)->size();
    rows.statuses.push_back(r.status);
  }
  return rows;
}

// One-line error, exit code 1, message contained, nothing stored changed.
void expectRefused(const fs::path& project, const QStringList& args, const std::string& message) {
  const Rows before = fs::exists(project) ? countRows(project) : Rows{};
  Output o = runHandeye(args);
  EXPECT_EQ(o.exitCode, 1) << args.join(' ').toStdString() << "\n" << o.err;
  EXPECT_NE(o.err.find(message), std::string::npos)
      << args.join(' ').toStdString() << "\nstderr: " << o.err;
  std::string line = o.err;
  while (!line.empty() && line.back() == '\n') line.pop_back();
  EXPECT_EQ(line.find('\n'), std::string::npos) << "not one line: " << o.err;
  EXPECT_EQ(o.err.rfind("error: ", 0), 0u) << "no error: prefix: " << o.err;
  if (fs::exists(project)) {
    EXPECT_EQ(countRows(project), before) << args.join(' ').toStdString();
  }
}

QStringList smallRun(const fs::path& project, const QString& evaluations = "160") {
  return evolve({"run", q(project), "--class", "icub-fingertips", "--islands", "2", "--sync-interval", "10",
                 "--nodes", "20", "--max-evaluations", evaluations, "--working-size", "80x60", "--threads",
                 "2", "--seed", "3"});
}

struct Spec {
  std::string name;
  cv::Size size{40, 30};
  Role role = Role::Train;
  int maskValue = -1;  // -1 square, 0 all background, 255 all foreground
};
fs::path makeProject(const TempDir& dir, const std::vector<Spec>& specs) {
  fs::path file = dir.path() / "small.handeye";
  auto p = Project::create(file);
  auto cls = (*p)->addClass("blob");
  int i = 0;
  for (const auto& s : specs) {
    cv::Mat img(s.size, CV_8UC3, cv::Scalar::all(30));
    cv::rectangle(img, cv::Rect(4, 4, 10 + i, 10 + i), cv::Scalar::all(220), cv::FILLED);
    ++i;
    auto id = (*p)->addImage(s.name, img, s.role);
    cv::Mat mask(s.size, CV_8UC1, cv::Scalar(0));
    if (s.maskValue < 0)
      cv::rectangle(mask, cv::Rect(4, 4, 9 + i, 9 + i), cv::Scalar(255), cv::FILLED);
    else
      mask.setTo(s.maskValue);
    EXPECT_TRUE((*p)->saveMask(*id, *cls, mask).ok());
  }
  return file;
}

json statRows(const fs::path& file, project::Id run) {
  auto p = Project::open(file, true);
  json rows = json::array();
  auto stats = (*p)->generationStats(run);
  EXPECT_TRUE(stats.ok()) << stats.message();
  if (stats.ok())
    for (const auto& s : *stats)
    rows.push_back({s.island, s.generation, s.evaluations, s.bestFitness, s.meanFitness});
  return rows;
}

}  // namespace

TEST(EvolveCli, EveryCommandAnswersHelp) {
  for (const char* cmd : {"run", "status", "resume", "export", "graph", "apply"}) {
    Output o = runHandeye(evolve({cmd, "--help"}));
    EXPECT_EQ(o.exitCode, 0) << cmd << o.err;
    EXPECT_NE(o.out.find(std::string("Usage: handeye evolve ") + cmd), std::string::npos)
        << o.out;
    EXPECT_NE(o.out.find("--json"), std::string::npos) << cmd;
  }
  Output o = runHandeye(evolve({"run", "--help"}));
  for (const char* opt : {"--seed", "--islands", "--nodes", "--max-evaluations", "--max-seconds",
                          "--target-fitness", "--threads", "--class", "--working-size",
                          "--functions", "--allow-no-validation", "--offspring", "--sync-interval",
                          "--mutation", "--mutation-rate", "--threshold", "--threshold-mutation-rate",
                          "--p0-redraw-rate", "--migration", "--migration-margin", "--memory-limit",
                          "--ensemble", "--group-data", "--objects", "--subset"})
    EXPECT_NE(o.out.find(opt), std::string::npos) << opt;
  // Help derived from the settings table: the default and the paper's value of each setting
  // (the help wraps lines, so whitespace is collapsed first).
  std::string flat;
  for (char c : o.out)
    if (!std::isspace(static_cast<unsigned char>(c)) || (!flat.empty() && flat.back() != ' '))
      flat += std::isspace(static_cast<unsigned char>(c)) ? ' ' : c;
  EXPECT_NE(flat.find("(default 12; paper 8)"), std::string::npos) << flat;
  EXPECT_NE(flat.find("(default ring; paper best-to-all)"), std::string::npos) << flat;
}

// --group-data folds: each group trains on the labelled images but its fold; the status names
// the vote's validation as out of fold.
TEST(EvolveCli, FoldsRunSaysWhatItsValidationIs) {
  TempDir dir;
  fs::path project = copyDemo(dir);
  Output run = runHandeye(smallRun(project, "320") << "--group-data" << "folds" << "--json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const json j = json::parse(run.out);
  const int id = j["run"].get<int>();
  Output detail = runHandeye(evolve({"status", q(project), QString::number(id)}));
  ASSERT_EQ(detail.exitCode, 0) << detail.err;
  EXPECT_NE(detail.out.find("(the majority vote of the final filters of 2 groups, each trained on the "
                            "labelled images but its own fold)"),
            std::string::npos)
      << detail.out;
  EXPECT_NE(detail.out.find("(out of fold: each group's filter on its own fold)"), std::string::npos)
      << detail.out;
  EXPECT_NE(detail.out.find("\"groupData\":\"folds\""), std::string::npos) << detail.out;
  // The run's own summary says it too.
  Output text = runHandeye(smallRun(project, "320") << "--group-data" << "folds");
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("out-of-fold MCC "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("(each group's filter on its own fold)"), std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("best validation MCC"), std::string::npos) << text.out;
  // The shared split says neither.
  Output shared = runHandeye(smallRun(project, "320") << "--json");
  ASSERT_EQ(shared.exitCode, 0) << shared.err;
  Output plain = runHandeye(evolve({"status", q(project), QString::number(json::parse(shared.out)["run"].get<int>())}));
  EXPECT_NE(plain.out.find("(the majority vote of the final filters of 2 groups)"), std::string::npos) << plain.out;
  EXPECT_EQ(plain.out.find("out of fold"), std::string::npos) << plain.out;
  Output plainRun = runHandeye(smallRun(project, "320"));
  EXPECT_NE(plainRun.out.find("best validation MCC "), std::string::npos) << plainRun.out;
  EXPECT_EQ(plainRun.out.find("out-of-fold"), std::string::npos) << plainRun.out;
  // Bad input: one line, and the project is unchanged.
  expectRefused(project, smallRun(project) << "--group-data" << "kfold",
                "--group-data 'kfold' is not one of shared, folds");
  TempDir small;
  fs::path two = makeProject(small, {{"a"}, {"v", {40, 30}, Role::Validation}});
  expectRefused(two, evolve({"run", q(two), "--islands", "3", "--group-data", "folds", "--max-evaluations", "80"}),
                "--group-data folds needs a fold per group: 3 groups but 2 labelled images");
  TempDir blank;
  fs::path empty = makeProject(blank, {{"a"}, {"b", {40, 30}, Role::Train, 0}, {"c", {40, 30}, Role::Train, 0},
                                       {"v", {40, 30}, Role::Validation, 0}});
  expectRefused(empty, evolve({"run", q(empty), "--islands", "2", "--group-data", "folds", "--max-evaluations", "80"}),
                "--group-data folds: group 0 would train on images with no foreground (its fold holds 'a' to 'b')");
}

// --objects shape (the default): the final filter's object filter is in its genome, printed by
// the run and by status, and the figures are those of the filtered masks; off stores none.
TEST(EvolveCli, ObjectFilterIsStoredAndPrinted) {
  TempDir dir;
  fs::path project = copyDemo(dir);
  Output run = runHandeye(smallRun(project, "640") << "--ensemble" << "1" << "--json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const json j = json::parse(run.out);
  ASSERT_TRUE(j["genome"].contains("objects")) << run.out;
  const int id = j["run"].get<int>();
  auto genome = cgp::fromJson(j["genome"].dump());
  ASSERT_TRUE(genome.ok()) << genome.message();
  EXPECT_EQ(j["genome"]["version"], genome->objects.grow != 0 ? 3 : 2) << "version 3 holds a growth";
  const std::string bounds = cgp::describeObjects(genome->objects);
  {
    auto p = Project::open(project, true);
    auto bests = (*p)->bests(id);
    ASSERT_TRUE(bests.ok() && !bests->empty());
    // One group: the final row is the chosen new best with the filter, the run's figures its.
    EXPECT_EQ(bests->back().island, cgp::kEnsembleIsland);
    EXPECT_EQ(cgp::fromJson(bests->back().genomeJson).value(), *genome);
    EXPECT_DOUBLE_EQ(bests->back().trainMcc, j["train"]["mcc"].get<double>());
    cgp::Genome plain = *genome;
    plain.objects = {};
    bool found = false;
    for (std::size_t i = 0; i + 1 < bests->size(); ++i)
      found = found || cgp::fromJson((*bests)[i].genomeJson).value() == plain;
    EXPECT_TRUE(found) << "the filtered final filter is not one of the run's new bests";
  }
  Output detail = runHandeye(evolve({"status", q(project), QString::number(id)}));
  ASSERT_EQ(detail.exitCode, 0) << detail.err;
  EXPECT_NE(detail.out.find("object filter:   keeps components with " + bounds + " (learnt on the training images)"),
            std::string::npos)
      << detail.out;
  EXPECT_NE(detail.out.find(", with its object filter)"), std::string::npos) << detail.out;
  EXPECT_EQ(detail.out.find("majority vote"), std::string::npos) << detail.out;
  Output text = runHandeye(smallRun(project, "640") << "--ensemble" << "1");
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("object filter: keeps components with " + bounds + " (the scores above are with it)"),
            std::string::npos)
      << text.out;
  // Off: the paper's filter, no object filter stored or printed.
  Output off = runHandeye(smallRun(project, "640") << "--ensemble" << "1" << "--objects" << "off" << "--json");
  ASSERT_EQ(off.exitCode, 0) << off.err;
  const json o = json::parse(off.out);
  EXPECT_FALSE(o["genome"].contains("objects")) << off.out;
  EXPECT_EQ(o["genome"]["version"], 1);
  Output offDetail = runHandeye(evolve({"status", q(project), QString::number(o["run"].get<int>())}));
  EXPECT_EQ(offDetail.out.find("object filter"), std::string::npos) << offDetail.out;
  expectRefused(project, smallRun(project) << "--objects" << "blobs", "--objects 'blobs' is not one of shape, off");
}

TEST(EvolveCli, RunStatusExportGraphApply) {
  TempDir dir;
  fs::path project = copyDemo(dir);
  Output run = runHandeye(smallRun(project) << "--json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  json j = json::parse(run.out);
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["status"], "finished");
  const int id = j["run"].get<int>();
  EXPECT_GE(j["evaluations"].get<int>(), 160);
  // 160 evaluations of a 20-node genome on the demo's fingertips (seed 3, 80x60) reach a train
  // MCC of 0.205 and a validation MCC of 0.187 on this engine: the filter already finds the
  // fingertips (an all-foreground or all-background output scores 0), with margin for engine
  // changes that keep the run's meaning. The fitness is 1 - |MCC| of the same score.
  EXPECT_GE(j["train"]["mcc"].get<double>(), 0.15) << run.out;
  EXPECT_DOUBLE_EQ(j["train"]["fitness"].get<double>(), 1.0 - std::abs(j["train"]["mcc"].get<double>()));
  EXPECT_LT(j["train"]["fitness"].get<double>(), 1.0);
  ASSERT_FALSE(j["validation"].is_null());
  EXPECT_GE(j["validation"]["mcc"].get<double>(), 0.10) << run.out;
  // Computed and skipped offspring are reported apart; the peak memory is the process's.
  EXPECT_GT(j["skipped"].get<int>(), 0);
  EXPECT_GT(j["peakMemoryBytes"].get<std::int64_t>(), 1 << 20);
  EXPECT_NE(run.err.find("run " + std::to_string(id) + ":"), std::string::npos)
      << "no progress lines: " << run.err;
  {
    auto p = Project::open(project, true);
    auto bests = (*p)->bests(id);
    ASSERT_FALSE(bests->empty());
    // Two islands, the default ensemble: one group each. Evolution improved on its first
    // generation: a group's later new bests have a lower fitness.
    ASSERT_GE(bests->size(), 3u);
    std::map<int, std::pair<double, double>> firstAndLast;  // per group (island)
    for (std::size_t i = 0; i + 1 < bests->size(); ++i) {
      const auto& b = (*bests)[i];
      if (!firstAndLast.count(b.island)) firstAndLast[b.island] = {b.trainFitness, b.trainFitness};
      firstAndLast[b.island].second = b.trainFitness;
    }
    ASSERT_EQ(firstAndLast.size(), 2u);
    int improved = 0;
    for (const auto& [island, fl] : firstAndLast) {
      EXPECT_LE(fl.second, fl.first) << island;
      improved += fl.second < fl.first;
    }
    EXPECT_GT(improved, 0);
    // The run's final filter is the last row, the groups' vote, and the run reports its figures.
    std::vector<double> mccs;
    std::vector<int> islands;
    for (const auto& b : *bests) {
      mccs.push_back(b.validationMcc);
      islands.push_back(b.island);
    }
    const auto* final = &(*bests)[cgp::finalRowIndex(mccs, islands, true)];
    EXPECT_EQ(final, &bests->back());
    EXPECT_EQ(final->island, cgp::kEnsembleIsland);
    EXPECT_DOUBLE_EQ(final->trainMcc, j["train"]["mcc"].get<double>());
    EXPECT_DOUBLE_EQ(final->validationMcc, j["validation"]["mcc"].get<double>());
  }

  // Text output names the run, evaluations and both MCCs.
  Output text = runHandeye(smallRun(project, "80"));
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("best training   MCC"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("best validation MCC"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("unchanged offspring skipped"), std::string::npos) << text.out;
  Output badLimit = runHandeye(smallRun(project) << "--memory-limit" << "1X");
  EXPECT_NE(badLimit.exitCode, 0);
  EXPECT_NE(badLimit.err.find("--memory-limit '1X' is not a size"), std::string::npos) << badLimit.err;

  Output list = runHandeye(evolve({"status", q(project), "--json"}));
  ASSERT_EQ(list.exitCode, 0) << list.err;
  json lj = json::parse(list.out);
  ASSERT_EQ(lj["runs"].size(), 2u);
  EXPECT_EQ(lj["runs"][0]["status"], "finished");
  Output lines = runHandeye(evolve({"status", q(project)}));
  EXPECT_EQ(std::count(lines.out.begin(), lines.out.end(), '\n'), 2) << lines.out;
  Output detail = runHandeye(evolve({"status", q(project), QString::number(id)}));
  ASSERT_EQ(detail.exitCode, 0) << detail.err;
  EXPECT_NE(detail.out.find("status:          finished"), std::string::npos) << detail.out;
  EXPECT_NE(detail.out.find("checkpoint:      generation"), std::string::npos) << detail.out;
  Output dj = runHandeye(evolve({"status", q(project), QString::number(id), "--json"}));
  json d = json::parse(dj.out);
  EXPECT_EQ(d["evaluations"], j["evaluations"]);
  EXPECT_EQ(d["generations"], j["generations"]);

  const Rows beforeExport = countRows(project);
  Output ex = runHandeye(evolve({"export", q(project), QString::number(id), "--out",
                              q(dir.path() / "export"), "--json"}));
  ASSERT_EQ(ex.exitCode, 0) << ex.err;
  EXPECT_TRUE(fs::exists(dir.path() / "export" / "filter.cpp"));
  EXPECT_TRUE(fs::exists(dir.path() / "export" / "CMakeLists.txt"));
  EXPECT_EQ(countRows(project).artefacts, beforeExport.artefacts + 1);
  // Into a folder with a space and a quote: the printed build line pastes into a shell as it is
  // (run here with cmake replaced by printf, one argument per line).
  const fs::path odd = dir.path() / "robot's export";
  Output ex2 = runHandeye(evolve({"export", q(project), QString::number(id), "--out", q(odd)}));
  ASSERT_EQ(ex2.exitCode, 0) << ex2.err;
  const std::string marker = "build it with: ";
  const auto hint = ex2.out.find(marker);
  ASSERT_NE(hint, std::string::npos) << ex2.out;
  std::string line = ex2.out.substr(hint + marker.size());
  line = line.substr(0, line.find('\n'));
  for (std::string::size_type p = 0; (p = line.find("cmake ", p)) != std::string::npos;) line.replace(p, 6, "printf '%s\\n' ");
  Output args = testsupport::runProcess("/bin/sh", {"-c", QString::fromStdString(line)});
  ASSERT_EQ(args.exitCode, 0) << line << "\n" << args.err;
  EXPECT_EQ(args.out, "-S\n" + odd.string() + "\n-B\n" + (odd / "build").string() + "\n--build\n" +
                          (odd / "build").string() + "\n")
      << line;

  Output dot = runHandeye(evolve({"graph", q(project), QString::number(id), "--out",
                               q(dir.path() / "graph.dot")}));
  ASSERT_EQ(dot.exitCode, 0) << dot.err;
  EXPECT_GT(fs::file_size(dir.path() / "graph.dot"), 0u);
  if (fs::exists("/usr/bin/dot")) {
    Output svg = runHandeye(evolve({"graph", q(project), QString::number(id), "--out",
                                 q(dir.path() / "graph.svg"), "--image", "icub_01"}));
    ASSERT_EQ(svg.exitCode, 0) << svg.err;
    std::ifstream in(dir.path() / "graph.svg");
    std::string t((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(t.find("<svg"), std::string::npos);
  }

  Output ap = runHandeye(evolve({"apply", q(project), QString::number(id), "icub_01", "icub_12",
                              "--out", q(dir.path() / "masks"), "--json"}));
  ASSERT_EQ(ap.exitCode, 0) << ap.err;
  for (const char* f : {"icub_01.png", "icub_01_overlay.png", "icub_12.png", "icub_12_overlay.png"})
    EXPECT_TRUE(fs::exists(dir.path() / "masks" / f)) << f;
  json aj = json::parse(ap.out);
  EXPECT_EQ(aj["images"].size(), 2u);
  // The written masks and overlays are the engine's (cgp::applyFilter on the run's best genome at
  // the run's working size), pixel for pixel, and the reported MCC is the engine's confusion's.
  {
    auto p = Project::open(project, true);
    ASSERT_TRUE(p.ok()) << p.message();
    const auto bests = (*p)->bests(id).value();
    ASSERT_FALSE(bests.empty());
    std::vector<double> mccs;
    std::vector<int> islands;
    for (const auto& b : bests) {
      mccs.push_back(b.validationMcc);
      islands.push_back(b.island);
    }
    // The vote of the run's two groups (the default ensemble), one genome like any other.
    ASSERT_EQ(bests.back().island, cgp::kEnsembleIsland);
    auto genome = cgp::fromJson(bests[cgp::finalRowIndex(mccs, islands, true)].genomeJson);
    ASSERT_TRUE(genome.ok()) << genome.message();
    const json ds = json::parse((*p)->run(id)->datasetJson);
    const cv::Size working(ds["workingSize"][0].get<int>(), ds["workingSize"][1].get<int>());
    EXPECT_EQ(working, cv::Size(80, 60));
    const auto cls = (*p)->classByName("icub-fingertips").value();
    ASSERT_TRUE(cls.has_value());
    int index = 0;
    imaging::ObjectErrors pooled;
    for (const char* name : {"icub_01", "icub_12"}) {
      SCOPED_TRACE(name);
      const auto info = (*p)->imageByName(name).value();
      ASSERT_TRUE(info.has_value());
      const cv::Mat image = (*p)->loadImage(info->id).value();
      const auto truth = (*p)->loadMask(info->id, cls->id).value();
      ASSERT_TRUE(truth.has_value());
      auto engine = cgp::applyFilter(*genome, image, working, *truth);
      ASSERT_TRUE(engine.ok()) << engine.message();
      const cv::Mat mask = cv::imread((dir.path() / "masks" / (std::string(name) + ".png")).string(),
                                      cv::IMREAD_UNCHANGED);
      ASSERT_EQ(mask.size(), image.size());
      ASSERT_EQ(mask.type(), CV_8UC1);
      EXPECT_EQ(cv::countNonZero(mask != engine->mask), 0);
      const cv::Mat overlay = cv::imread(
          (dir.path() / "masks" / (std::string(name) + "_overlay.png")).string(), cv::IMREAD_COLOR);
      ASSERT_EQ(overlay.size(), engine->overlay.size());
      EXPECT_EQ(cv::norm(overlay, engine->overlay, cv::NORM_INF), 0.0);
      EXPECT_DOUBLE_EQ(aj["images"][index]["mcc"].get<double>(), imaging::mcc(engine->confusion));
      EXPECT_EQ(aj["images"][index]["foreground"].get<int>(), cv::countNonZero(engine->mask));
      // Its objects: found, missed and false fingertips, as imaging::objectErrors counts them.
      const imaging::ObjectErrors objects = imaging::objectErrors(engine->mask, *truth);
      const json& jo = aj["images"][index]["objects"];
      EXPECT_EQ(jo["truth"].get<int>(), objects.truthObjects);
      EXPECT_GT(objects.truthObjects, 0);
      EXPECT_EQ(jo["missed"].get<int>(), objects.missedObjects);
      EXPECT_EQ(jo["predicted"].get<int>(), objects.predictedObjects);
      EXPECT_EQ(jo["false"].get<int>(), objects.falseObjects);
      pooled += objects;
      ++index;
    }
    // The two images pooled: one confusion over both, not the mean of their MCCs.
    const json& w = aj["withTruth"];
    EXPECT_EQ(w["images"].get<int>(), 2);
    EXPECT_DOUBLE_EQ(w["mcc"].get<double>(), imaging::mcc(pooled.pixels));
    EXPECT_EQ(w["truthObjects"].get<int>(), pooled.truthObjects);
    EXPECT_EQ(w["missedObjects"].get<int>(), pooled.missedObjects);
    EXPECT_EQ(w["falseObjects"].get<int>(), pooled.falseObjects);
    EXPECT_DOUBLE_EQ(w["mccWithoutFalseObjects"].get<double>(), imaging::mcc(pooled.withoutFalse));
    EXPECT_DOUBLE_EQ(w["mccBoundariesOnly"].get<double>(), imaging::mcc(pooled.boundariesOnly));
    EXPECT_GE(w["mccBoundariesOnly"].get<double>(), w["mcc"].get<double>());
  }

  // A genome file exported with the run applies too.
  Output ag = runHandeye(evolve({"apply", q(project), q(dir.path() / "export" / "genome.json"),
                              "icub_01", "--out", q(dir.path() / "masks2")}));
  ASSERT_EQ(ag.exitCode, 0) << ag.err;
  EXPECT_TRUE(fs::exists(dir.path() / "masks2" / "icub_01.png"));
  // A genome file has no class, so no ground truth: no MCC, no objects, no pooled line.
  EXPECT_EQ(ag.out.find("objects found"), std::string::npos) << ag.out;
  EXPECT_EQ(ag.out.find("with a ground truth"), std::string::npos) << ag.out;
  // The run's filter without --json: each image's line, then the images with a truth pooled.
  Output at = runHandeye(evolve({"apply", q(project), QString::number(id), "icub_01", "icub_12", "--out",
                              q(dir.path() / "masks3")}));
  ASSERT_EQ(at.exitCode, 0) << at.err;
  EXPECT_NE(at.out.find("objects found "), std::string::npos) << at.out;
  const std::string pooledLine = "2 images with a ground truth, pooled: MCC " +
                                 numbers::fixed(aj["withTruth"]["mcc"].get<double>(), 4);
  EXPECT_NE(at.out.find(pooledLine), std::string::npos) << at.out;
  EXPECT_NE(at.out.find("MCC without the false objects "), std::string::npos) << at.out;
}

TEST(EvolveCli, ResumeAfterSigkillEqualsUninterruptedRun) {
  TempDir dir;
  fs::path killed = copyDemo(dir, "killed.handeye");
  fs::path whole = copyDemo(dir, "whole.handeye");
  auto args = [](const fs::path& p) {
    return evolve({"run", q(p), "--class", "icub-fingertips", "--islands", "2", "--sync-interval", "10", "--nodes", "30",
                   "--max-evaluations", "2400", "--working-size", "160x120", "--threads", "1",
                   "--seed", "11"});
  };
  QProcess child;
  child.start(QStringLiteral(HANDEYE_BIN), args(killed));
  ASSERT_TRUE(child.waitForStarted(10000));
  // Wait for at least two stored checkpoints (generation >= 2 sync intervals), then SIGKILL.
  bool seen = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    if (child.state() == QProcess::NotRunning) break;
    if (fs::exists(killed)) {
      auto p = Project::open(killed, true);
      if (p.ok()) {
        auto runs = (*p)->runs();
        if (runs.ok() && !runs->empty()) {
          auto cp = (*p)->latestCheckpoint(runs->front().id);
          if (cp.ok() && cp->has_value() && (*cp)->generation >= 20) {
            seen = true;
            break;
          }
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(seen) << "the run ended or stalled before two checkpoints were stored: "
                    << child.readAllStandardError().toStdString();
  ASSERT_EQ(child.state(), QProcess::Running) << "finished before it could be killed";
  child.kill();  // SIGKILL on Unix
  ASSERT_TRUE(child.waitForFinished(10000));
  EXPECT_EQ(child.exitStatus(), QProcess::CrashExit);

  auto p = Project::open(killed, true);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->integrityCheck().value(), "ok");
  const project::Id id = (*p)->runs()->front().id;
  EXPECT_EQ((*p)->run(id)->status, "running");  // interrupted, never finished
  const auto cpBefore = (*p)->latestCheckpoint(id).value();
  ASSERT_TRUE(cpBefore.has_value());
  EXPECT_LT(cpBefore->evaluations, 2400);
  p = Project::open(whole, true);  // release the killed file

  Output resumed = runHandeye(evolve({"resume", q(killed), QString::number(id), "--json"}));
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  Output full = runHandeye(args(whole) << "--json");
  ASSERT_EQ(full.exitCode, 0) << full.err;
  json r = json::parse(resumed.out), f = json::parse(full.out);
  EXPECT_EQ(r["status"], "finished");
  EXPECT_EQ(r["genome"], f["genome"]);
  EXPECT_EQ(r["train"]["fitness"], f["train"]["fitness"]);
  EXPECT_EQ(r["validation"]["mcc"], f["validation"]["mcc"]);
  EXPECT_EQ(r["evaluations"], f["evaluations"]);

  auto a = Project::open(killed, true);
  auto b = Project::open(whole, true);
  auto bestA = (*a)->bests(id).value(), bestB = (*b)->bests(f["run"].get<int>()).value();
  ASSERT_FALSE(bestA.empty());
  EXPECT_EQ(bestA.back().genomeJson, bestB.back().genomeJson);
  EXPECT_EQ(bestA.back().trainFitness, bestB.back().trainFitness);
  EXPECT_EQ(statRows(killed, id), statRows(whole, f["run"].get<int>()));
}

TEST(EvolveCli, BadInputIsRefusedWithOneLineAndNothingStored) {
  TempDir dir;
  fs::path project = copyDemo(dir);
  expectRefused(dir.path() / "absent.handeye",
                evolve({"run", q(dir.path() / "absent.handeye")}), "does not exist");
  EXPECT_FALSE(fs::exists(dir.path() / "absent.handeye"));
  expectRefused(project, evolve({"run", q(project)}), "choose one with --class");
  expectRefused(project, evolve({"run", q(project), "--class", "hand"}),
                "class 'hand' does not exist in 'demo.handeye'");
  expectRefused(project, evolve({"run", q(project), "--seed", "abc"}),
                "--seed 'abc' is not an integer");
  expectRefused(project, evolve({"run", q(project), "--migration", "everywhere"}),
                "--migration 'everywhere' is not one of ring, best-to-worst, best-to-all");
  expectRefused(project, evolve({"run", q(project), "--islands", "0"}),
                "--islands '0' is outside [1, 1024]");
  expectRefused(project, evolve({"run", q(project), "--working-size", "12"}),
                "working size '12' is not WxH");
  expectRefused(project,
                evolve({"run", q(project), "--class", "icub-fingertips", "--functions", "foo"}),
                "foo");
  expectRefused(project, evolve({"run", q(project), "--bogus"}), "unknown option");
  {
    auto p = Project::open(project);
    ASSERT_TRUE((*p)->addClass("empty").ok());
  }
  expectRefused(project, evolve({"run", q(project), "--class", "empty"}),
                "class 'empty' has no masks in 'demo.handeye'");

  // Run ids that do not exist.
  for (const char* cmd : {"status", "resume"})
    expectRefused(project, evolve({cmd, q(project), "99"}),
                  "run 99 does not exist in 'demo.handeye'");
  expectRefused(project, evolve({"export", q(project), "99", "--out", q(dir.path() / "e")}),
                "run 99 does not exist");
  EXPECT_FALSE(fs::exists(dir.path() / "e"));
  expectRefused(project, evolve({"graph", q(project), "99", "--out", q(dir.path() / "g.svg")}),
                "run 99 does not exist");
  expectRefused(project,
                evolve({"apply", q(project), "99", "icub_01", "--out", q(dir.path() / "m")}),
                "run 99 does not exist");
  expectRefused(project, evolve({"resume", q(project), "x7"}), "run 'x7' is not a run id");
  expectRefused(project, evolve({"export", q(project), "1"}), "missing --out");

  // An engine-version mismatch is refused on resume.
  project::Id old = 0;
  {
    auto p = Project::open(project);
    project::RunRecord r;
    r.status = "paused";
    r.className = "icub-fingertips";
    r.engineVersion = "0";
    r.settingsJson = cgp::toJson(cgp::EvolveParams{});
    r.datasetJson = "{}";
    old = (*p)->createRun(r).value();
  }
  expectRefused(project, evolve({"resume", q(project), QString::number(old)}),
                "run " + std::to_string(old) + " was written by engine version 0; this build is " +
                    cgp::kEngineVersion);

  // Genome files: truncated, unknown function, out-of-range gene.
  cgp::Genome g;
  g.nodes.resize(4);
  g.threshold = 50;
  const std::string good = cgp::toJson(g);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.path() / name) << text;
    return q(dir.path() / name);
  };
  json unknown = json::parse(good), range = json::parse(good);
  unknown["nodes"][2]["f"] = "foo";
  range["nodes"][1]["gf"] = 99;
  const std::pair<QString, std::string> genomes[] = {
      {write("trunc.json", good.substr(0, good.size() - 9)), "truncated"},
      {write("unknown.json", unknown.dump()), "unknown function 'foo'"},
      {write("range.json", range.dump()), "gaborFreq = 99 is outside [0, 16]"},
  };
  for (const auto& [file, msg] : genomes) {
    expectRefused(project,
                  evolve({"apply", q(project), file, "icub_01", "--out", q(dir.path() / "am")}),
                  msg);
    EXPECT_FALSE(fs::exists(dir.path() / "am"));
  }
  expectRefused(project,
                evolve({"apply", q(project), write("good.json", good), "nothing_here", "--out",
                        q(dir.path() / "am")}),
                "image 'nothing_here' is neither a file nor an image of 'demo.handeye'");
  EXPECT_FALSE(fs::exists(dir.path() / "am"));
  // An image that does not decode: our one line only (libpng's own "libpng error: ..." line
  // is filtered), the file named, nothing written.
  const QString broken = write("broken.png", std::string("\x89PNG\r\n\x1a\n this is not really a png"));
  {
    Output o = runHandeye(evolve({"apply", q(project), write("good.json", good), broken, "--out",
                                  q(dir.path() / "am")}));
    EXPECT_EQ(o.err.find("libpng"), std::string::npos) << o.err;
  }
  expectRefused(project,
                evolve({"apply", q(project), write("good.json", good), broken, "--out",
                        q(dir.path() / "am")}),
                "image '" + broken.toStdString() + "' does not decode");
  EXPECT_FALSE(fs::exists(dir.path() / "am"));

  // --json errors are one JSON object too.
  Output o = runHandeye(evolve({"status", q(project), "99", "--json"}));
  EXPECT_EQ(o.exitCode, 1);
  json e = json::parse(o.out);
  EXPECT_EQ(e["ok"], false);
  EXPECT_NE(e["error"].get<std::string>().find("run 99"), std::string::npos);
}

TEST(EvolveCli, BadDatasetsAreRefused) {
  struct Case {
    const char* what;
    std::vector<Spec> specs;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"all background", {{"a", {40, 30}, Role::Train, 0}, {"v", {40, 30}, Role::Validation}},
       "all background"},
      {"all foreground", {{"a", {40, 30}, Role::Train, 255}, {"v", {40, 30}, Role::Validation}},
       "all foreground"},
      {"different sizes", {{"a"}, {"b", {44, 30}}, {"v", {40, 30}, Role::Validation}}, "one size"},
      {"empty validation", {{"a"}, {"b"}}, "validation set is empty"},
  };
  for (const auto& c : cases) {
    TempDir dir;
    fs::path project = makeProject(dir, c.specs);
    SCOPED_TRACE(c.what);
    expectRefused(project, evolve({"run", q(project), "--max-evaluations", "80"}), c.message);
  }
  TempDir dir;
  fs::path project = makeProject(dir, {{"a"}, {"b"}});
  Output o = runHandeye(evolve({"run", q(project), "--allow-no-validation", "--max-evaluations",
                             "80", "--islands", "2", "--nodes", "10"}));
  EXPECT_EQ(o.exitCode, 0) << o.err;
  EXPECT_NE(o.out.find("validation: none"), std::string::npos) << o.out;
  EXPECT_EQ(o.out.find("validation MCC"), std::string::npos) << o.out;
  EXPECT_EQ(countRows(project).runs, 1u);
  // Every view of that run says "none" / null instead of a validation MCC of 0.
  Output js = runHandeye(evolve({"run", q(project), "--allow-no-validation", "--max-evaluations",
                                 "80", "--islands", "2", "--nodes", "10", "--json"}));
  ASSERT_EQ(js.exitCode, 0) << js.err;
  const json rj = json::parse(js.out);
  EXPECT_TRUE(rj["validation"].is_null()) << js.out;
  const std::string runId = std::to_string(rj["run"].get<int>());
  Output list = runHandeye(evolve({"status", q(project)}));
  ASSERT_EQ(list.exitCode, 0) << list.err;
  EXPECT_NE(list.out.find("validation: none"), std::string::npos) << list.out;
  EXPECT_EQ(list.out.find("validation MCC"), std::string::npos) << list.out;
  Output detail = runHandeye(evolve({"status", q(project), QString::fromStdString(runId)}));
  ASSERT_EQ(detail.exitCode, 0) << detail.err;
  EXPECT_NE(detail.out.find("validation:      none"), std::string::npos) << detail.out;
  EXPECT_EQ(detail.out.find("validation MCC"), std::string::npos) << detail.out;
  Output dj = runHandeye(evolve({"status", q(project), QString::fromStdString(runId), "--json"}));
  ASSERT_EQ(dj.exitCode, 0) << dj.err;
  const json d = json::parse(dj.out);
  EXPECT_EQ(d["validation"], false);
  EXPECT_TRUE(d["best"]["validationMcc"].is_null()) << dj.out;
  EXPECT_TRUE(d["best"]["validationIou"].is_null()) << dj.out;
  EXPECT_TRUE(d["result"]["validation"].is_null()) << dj.out;
  EXPECT_TRUE(d["best"]["trainMcc"].is_number());
}

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
