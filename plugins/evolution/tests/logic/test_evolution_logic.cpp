// Evolution logic on real temporary projects: runs store their epochs, pause / resume give the
// uninterrupted result, every bad input is refused with its message and stores nothing.
#include "runartefacts.h"
#include "runcontroller.h"

#include <handeye/cgp/evolution.h>
#include <handeye/demo/demo.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>

#include <handeye/testsupport/demoproject.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <map>
#include <nlohmann/json.hpp>

#include <opencv2/imgproc.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;
using namespace handeye;
using evolution::RunController;
using evolution::RunRequest;
using project::Project;
using project::Role;

namespace {

using testsupport::copyDemo;
using testsupport::TempDir;

// Sizes of the demo fingertip task, from the task itself.
std::size_t icubImages() { return demo::icubFingertipTask().size(); }
int icubValidation() {
  int n = 0;
  for (const auto& d : demo::icubFingertipTask()) n += d.role == Role::Validation;
  return n;
}

// A tiny cheap run: 2 islands, 3 epochs of 10 generations at 80x60.
RunRequest smallRequest(std::int64_t evaluations = 240) {
  RunRequest r;
  r.className = "icub-fingertips";
  r.params.islands = 2;
  r.params.syncInterval = 10;
  r.params.nodes = 20;
  r.params.seed = 7;
  r.params.threads = 2;
  r.params.maxEvaluations = evaluations;
  r.params.workingSize = {80, 60};
  return r;
}

struct Rows {
  std::size_t runs = 0, artefacts = 0, stats = 0, bests = 0;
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
  }
  return rows;
}

cv::Mat square(cv::Size size, int side, bool bgr) {
  cv::Mat img(size, bgr ? CV_8UC3 : CV_8UC1, cv::Scalar::all(30));
  cv::rectangle(img, cv::Rect(5, 5, side, side), cv::Scalar::all(220), cv::FILLED);
  return img;
}

// A small project with one class "blob": images with a bright square and its mask.
struct Spec {
  std::string name;
  cv::Size size{40, 30};
  Role role = Role::Train;
  int maskValue = -1;  // -1: the square; 0: all background; 255: all foreground
};
fs::path makeProject(const TempDir& dir, const std::vector<Spec>& specs) {
  fs::path file = dir.path() / "small.handeye";
  auto p = Project::create(file);
  EXPECT_TRUE(p.ok()) << p.message();
  auto cls = (*p)->addClass("blob");
  EXPECT_TRUE(cls.ok()) << cls.message();
  int i = 0;
  for (const auto& s : specs) {
    cv::Mat img = square(s.size, 10 + i, true);
    ++i;
    auto id = (*p)->addImage(s.name, img, s.role);
    EXPECT_TRUE(id.ok()) << id.message();
    cv::Mat mask;
    if (s.maskValue < 0) {
      cv::cvtColor(img, mask, cv::COLOR_BGR2GRAY);
      cv::threshold(mask, mask, 128, 255, cv::THRESH_BINARY);
    } else {
      mask = cv::Mat(s.size, CV_8UC1, cv::Scalar(s.maskValue));
    }
    auto m = (*p)->saveMask(*id, *cls, mask);
    EXPECT_TRUE(m.ok()) << m.message();
  }
  return file;
}

nlohmann::json statRowsJson(const fs::path& file, project::Id run) {
  auto p = Project::open(file, true);
  nlohmann::json rows = nlohmann::json::array();
  auto stats = (*p)->generationStats(run);
  EXPECT_TRUE(stats.ok()) << stats.message();
  if (stats.ok())
    for (const auto& s : *stats)
    rows.push_back({s.island, s.generation, s.evaluations, s.bestFitness, s.meanFitness});
  return rows;
}

}  // namespace

TEST(EvolutionLogic, ShortRunStoresStatsBestsCheckpointAndGenomeArtefact) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  RunController controller(file);
  std::vector<evolution::RunProgress> seen;
  auto out = controller.start(smallRequest(), [&](const evolution::RunProgress& p) {
    EXPECT_EQ(controller.activeRun(), p.runId);
    EXPECT_TRUE(controller.isRunning());
    seen.push_back(p);
  });
  ASSERT_TRUE(out.ok()) << out.message();
  EXPECT_FALSE(controller.isRunning());
  EXPECT_EQ(controller.activeRun(), 0);
  EXPECT_EQ(out->status, "finished");
  EXPECT_EQ(out->summary.stopReason, "max evaluations");
  EXPECT_EQ(out->validationImages, icubValidation());
  // One report when the run record exists, then one per stored epoch.
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.front().evaluations, 0);
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GT(seen[i].evaluations, seen[i - 1].evaluations);
    EXPECT_EQ(seen[i].checkpoints, int(i));
  }

  auto p = Project::open(file, true);
  ASSERT_TRUE(p.ok());
  auto runs = (*p)->runs();
  ASSERT_EQ(runs->size(), 1u);
  const auto& run = runs->front();
  EXPECT_EQ(run.id, out->runId);
  EXPECT_EQ(run.status, "finished");
  EXPECT_EQ(run.seed, 7u);
  EXPECT_EQ(run.className, "icub-fingertips");
  EXPECT_EQ(run.engineVersion, cgp::kEngineVersion);
  auto settings = cgp::paramsFromJson(run.settingsJson);
  ASSERT_TRUE(settings.ok()) << settings.message();
  EXPECT_EQ(settings->islands, 2);
  EXPECT_EQ(settings->maxEvaluations, 240);
  auto ds = nlohmann::json::parse(run.datasetJson);
  EXPECT_EQ(ds["images"].size(), icubImages());
  EXPECT_EQ(ds["validation"], icubValidation());
  for (const auto& e : ds["images"]) {
    EXPECT_EQ(e["hash"].get<std::string>().size(), 64u);
    EXPECT_EQ(e["maskHash"].get<std::string>().size(), 64u);
  }
  auto result = nlohmann::json::parse(run.resultJson);
  EXPECT_EQ(result["stopReason"], "max evaluations");
  EXPECT_EQ(result["evaluations"], out->summary.evaluations);
  EXPECT_EQ(result["skipped"], out->summary.skipped);
  EXPECT_GT(out->summary.skipped, 0);
  EXPECT_GT(result["peakMemoryBytes"].get<std::int64_t>(), 0);

  // Stats: one row per island and generation.
  auto stats = (*p)->generationStats(run.id);
  EXPECT_EQ(std::int64_t(stats->size()), 2 * out->summary.generations);
  for (const auto& s : *stats) {
    EXPECT_GE(s.island, 0);
    EXPECT_LT(s.island, 2);
    EXPECT_GT(s.evaluations, 0);
    EXPECT_GE(s.seconds, 0.0);
  }
  auto bests = (*p)->bests(run.id);
  ASSERT_FALSE(bests->empty());
  // Two islands, the default ensemble of 3 groups: one group per island. Each group's new bests
  // improve on its own previous one; the last row is the groups' vote.
  std::map<int, double> lastOfGroup;
  for (std::size_t i = 0; i + 1 < bests->size(); ++i) {
    const auto& b = (*bests)[i];
    ASSERT_TRUE(b.island == 0 || b.island == 1) << b.island;
    if (lastOfGroup.count(b.island)) EXPECT_LT(b.trainFitness, lastOfGroup[b.island]);
    lastOfGroup[b.island] = b.trainFitness;
  }
  EXPECT_EQ(lastOfGroup.size(), 2u);
  EXPECT_EQ(bests->back().island, cgp::kEnsembleIsland);
  // The summary is the final filter: the stored row that finalBestOfRun() picks (the vote).
  auto final = evolution::finalBestOfRun(**p, run.id);
  ASSERT_TRUE(final.ok()) << final.message();
  EXPECT_DOUBLE_EQ(final->trainMcc, out->summary.train.mcc);
  EXPECT_DOUBLE_EQ(final->trainFitness, out->summary.train.fitness);
  EXPECT_DOUBLE_EQ(final->validationMcc, out->summary.validation.mcc);
  EXPECT_EQ(cgp::fromJson(final->genomeJson).value(), out->summary.best);
  auto cp = (*p)->latestCheckpoint(run.id);
  ASSERT_TRUE(cp->has_value());
  EXPECT_EQ((*cp)->generation, out->summary.generations);
  EXPECT_EQ((*cp)->evaluations, out->summary.evaluations);

  // The final best is an artefact the labeler can show.
  auto arts = (*p)->artefacts("genome");
  ASSERT_EQ(arts->size(), 1u);
  EXPECT_EQ(arts->front().name, "run-" + std::to_string(run.id) + "-best");
  auto art = (*p)->artefact(arts->front().id);
  std::string data(art->data.begin(), art->data.end());
  auto g = cgp::fromJson(data);
  ASSERT_TRUE(g.ok()) << g.message();
  EXPECT_EQ(*g, out->summary.best);
}

TEST(EvolutionLogic, PauseThenResumeEqualsUninterruptedRun) {
  TempDir dir;
  fs::path a = copyDemo(dir, "a.handeye");
  fs::path b = copyDemo(dir, "b.handeye");
  const RunRequest req = smallRequest(400);

  auto full = RunController(a).start(req);
  ASSERT_TRUE(full.ok()) << full.message();

  RunController controller(b);
  int epochs = 0;
  auto paused = controller.start(req, [&](const evolution::RunProgress& p) {
    if (p.evaluations > 0 && ++epochs == 2) controller.requestPause();
  });
  ASSERT_TRUE(paused.ok()) << paused.message();
  EXPECT_EQ(paused->status, "paused");
  EXPECT_EQ(paused->summary.stopReason, "cancelled");
  EXPECT_EQ(paused->genomeArtefact, 0);  // not final yet
  {
    auto p = Project::open(b, true);
    EXPECT_EQ((*p)->run(paused->runId)->status, "paused");
    EXPECT_LT((*p)->generationStats(paused->runId)->size(),
              (*Project::open(a, true))->generationStats(full->runId)->size());
  }
  auto resumed = controller.resume(paused->runId);
  ASSERT_TRUE(resumed.ok()) << resumed.message();
  EXPECT_EQ(resumed->status, "finished");
  EXPECT_EQ(resumed->summary.evaluations, full->summary.evaluations);
  EXPECT_EQ(resumed->summary.best, full->summary.best);
  EXPECT_DOUBLE_EQ(resumed->summary.train.fitness, full->summary.train.fitness);
  EXPECT_EQ(statRowsJson(a, full->runId), statRowsJson(b, paused->runId));

  // A finished run is not resumable, and nothing changes when refused.
  const Rows before = countRows(b);
  auto again = controller.resume(paused->runId);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.message(), "run " + std::to_string(paused->runId) +
                                 " is finished; only paused, stopped or interrupted (running) runs can "
                                 "be resumed");
  EXPECT_EQ(countRows(b), before);
}

TEST(EvolutionLogic, StopStoresTheBestAndCanBeContinued) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  RunController controller(file);
  auto out = controller.start(smallRequest(100000), [&](const evolution::RunProgress& p) {
    if (p.evaluations > 0) controller.requestStop();
  });
  ASSERT_TRUE(out.ok()) << out.message();
  EXPECT_EQ(out->status, "stopped");
  EXPECT_LT(out->summary.evaluations, 100000);
  EXPECT_GT(out->genomeArtefact, 0);
  // A stopped run continues from the checkpoint of its last epoch (issue 11: the GUI's
  // Resume works for it), counting on from the evaluations it had.
  const auto stoppedAt = out->summary.evaluations;
  auto resumed = controller.resume(out->runId, [&](const evolution::RunProgress& p) {
    if (p.evaluations > stoppedAt) controller.requestStop();
  });
  ASSERT_TRUE(resumed.ok()) << resumed.message();
  EXPECT_EQ(resumed->runId, out->runId);
  EXPECT_EQ(resumed->status, "stopped");
  EXPECT_GT(resumed->summary.evaluations, stoppedAt);
  EXPECT_GT(resumed->genomeArtefact, out->genomeArtefact);
}

TEST(EvolutionLogic, ResumeRefusesOtherEngineVersionAndMissingRun) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  project::Id id = 0;
  {
    auto p = Project::open(file);
    project::RunRecord r;
    r.status = "paused";
    r.seed = 1;
    r.className = "icub-fingertips";
    r.engineVersion = "0";
    r.settingsJson = cgp::toJson(cgp::EvolveParams{});
    r.datasetJson = "{}";
    auto created = (*p)->createRun(r);
    ASSERT_TRUE(created.ok()) << created.message();
    id = *created;
  }
  const Rows before = countRows(file);
  RunController controller(file);
  auto r = controller.resume(id);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "run " + std::to_string(id) + " was written by engine version 0; this build is " +
                             std::string(cgp::kEngineVersion));
  auto missing = controller.resume(id + 41);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.message(),
            "run " + std::to_string(id + 41) + " does not exist in 'demo.handeye'");
  EXPECT_EQ(countRows(file), before);
  EXPECT_EQ((*Project::open(file, true))->run(id)->status, "paused");
}

TEST(EvolutionLogic, DefaultClassNeedsExactlyOneLabelledClass) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  auto p = Project::open(file);
  auto def = evolution::defaultClassName(**p);
  ASSERT_FALSE(def.ok());
  EXPECT_EQ(def.message(), "several classes of 'demo.handeye' have masks (nao-hand, "
                           "icub-fingertips); choose one with --class");
  const Rows before = countRows(file);
  RunRequest req = smallRequest();
  req.className.clear();
  auto out = RunController(file).start(req);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.message(), def.message());
  EXPECT_EQ(countRows(file), before);

  TempDir small;
  fs::path one = makeProject(small, {{"a"}, {"b", {40, 30}, Role::Validation}});
  auto q = Project::open(one);
  auto only = evolution::defaultClassName(**q);
  ASSERT_TRUE(only.ok()) << only.message();
  EXPECT_EQ(*only, "blob");
}

TEST(EvolutionLogic, BadDatasetsAreRefusedAndStoreNothing) {
  struct Case {
    const char* what;
    std::vector<Spec> specs;
    std::string className;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"unknown class", {{"a"}, {"v", {40, 30}, Role::Validation}}, "hand",
       "class 'hand' does not exist in 'small.handeye' (classes: blob)"},
      {"all background", {{"a", {40, 30}, Role::Train, 0}, {"v", {40, 30}, Role::Validation}},
       "blob", "all background"},
      {"all foreground", {{"a", {40, 30}, Role::Train, 255}, {"v", {40, 30}, Role::Validation}},
       "blob", "all foreground"},
      {"different sizes", {{"a"}, {"b", {48, 36}}, {"v", {40, 30}, Role::Validation}}, "blob",
       "one size"},
      {"no validation", {{"a"}, {"b"}}, "blob", "validation set is empty"},
      {"only unused", {{"a", {40, 30}, Role::Unused}}, "blob", "is marked unused"},
  };
  for (const auto& c : cases) {
    TempDir dir;
    fs::path file = makeProject(dir, c.specs);
    const Rows before = countRows(file);
    RunRequest req = smallRequest();
    req.className = c.className;
    req.params.workingSize = {};
    auto out = RunController(file).start(req);
    ASSERT_FALSE(out.ok()) << c.what;
    EXPECT_NE(out.message().find(c.expected), std::string::npos)
        << c.what << ": " << out.message();
    EXPECT_EQ(countRows(file), before) << c.what;
  }
}

TEST(EvolutionLogic, ClassWithoutMasksIsRefused) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  {
    auto p = Project::open(file);
    ASSERT_TRUE((*p)->addClass("empty").ok());
  }
  const Rows before = countRows(file);
  RunRequest req = smallRequest();
  req.className = "empty";
  auto out = RunController(file).start(req);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.message(), "class 'empty' has no masks in 'demo.handeye'");
  EXPECT_EQ(countRows(file), before);
}

TEST(EvolutionLogic, NoValidationAllowedOnRequest) {
  TempDir dir;
  fs::path file = makeProject(dir, {{"a"}, {"b"}});
  RunRequest req = smallRequest(80);
  req.className = "blob";
  req.params.workingSize = {};
  req.allowNoValidation = true;
  auto out = RunController(file).start(req);
  ASSERT_TRUE(out.ok()) << out.message();
  EXPECT_EQ(out->validationImages, 0);
  EXPECT_EQ(countRows(file).runs, 1u);
}

TEST(EvolutionLogic, BadParamsAreRefusedBeforeAnythingIsStored) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  const Rows before = countRows(file);
  RunRequest req = smallRequest();
  req.params.functions = {"gauss", "no-such-function"};
  auto out = RunController(file).start(req);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.message().find("no-such-function"), std::string::npos) << out.message();
  EXPECT_EQ(countRows(file), before);
}

TEST(EvolutionLogic, DatasetRecordDetectsChangedMasksButIgnoresNewRevisions) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  RunController controller(file);
  auto out = controller.start(smallRequest(80));
  ASSERT_TRUE(out.ok()) << out.message();
  auto p = Project::open(file);
  auto run = (*p)->run(out->runId);
  // A newer mask revision drawn after the run started does not change the run's dataset.
  auto imgs = (*p)->images();
  auto cls = (*p)->classByName("icub-fingertips");
  const auto& first = imgs->front();
  cv::Mat blank(first.height, first.width, CV_8UC1, cv::Scalar(0));
  cv::rectangle(blank, cv::Rect(1, 1, 5, 5), cv::Scalar(255), cv::FILLED);
  auto latest = (*p)->latestMasks((**cls).id);
  project::Id maskedImage = latest->front().imageId;
  ASSERT_TRUE((*p)->saveMask(maskedImage, (**cls).id, blank, "edit").ok());
  auto again = evolution::datasetOfRun(**p, *run);
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(again->dataset.train.size() + again->dataset.validation.size(), icubImages());
  // A tampered record is caught by the hash check.
  auto j = nlohmann::json::parse(run->datasetJson);
  j["images"][0]["maskHash"] = std::string(64, '0');
  project::RunRecord tampered = *run;
  tampered.datasetJson = j.dump();
  auto bad = evolution::datasetOfRun(**p, tampered);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("changed since run"), std::string::npos) << bad.message();
}

TEST(EvolutionLogic, ExportApplyAndGraphOfARun) {
  TempDir dir;
  fs::path file = copyDemo(dir);
  auto out = RunController(file).start(smallRequest(80));
  ASSERT_TRUE(out.ok()) << out.message();
  auto p = Project::open(file);

  auto ex = evolution::exportRun(**p, out->runId, dir.path() / "export");
  ASSERT_TRUE(ex.ok()) << ex.message();
  EXPECT_TRUE(fs::exists(dir.path() / "export" / "filter.cpp"));
  EXPECT_NE(std::find(ex->files.begin(), ex->files.end(), "cgpruntime.cpp"), ex->files.end());
  auto art = (*p)->artefact(ex->artefactId);
  ASSERT_TRUE(art.ok());
  EXPECT_EQ(art->kind, "cgp-export");
  auto blob = nlohmann::json::parse(std::string(art->data.begin(), art->data.end()));
  EXPECT_EQ(blob["files"].size(), ex->files.size());
  // Exporting again replaces our own export.
  EXPECT_TRUE(evolution::exportRun(**p, out->runId, dir.path() / "export").ok());

  // Apply to a project image with ground truth and to a plain file.
  auto imgs = (*p)->images();
  std::string name;
  for (const auto& i : *imgs)
    if (i.name.rfind("icub", 0) == 0) name = i.name;
  ASSERT_FALSE(name.empty());
  auto info = (*p)->imageByName(name);
  auto image = (*p)->loadImage((**info).id);
  const fs::path loose = dir.path() / "loose_frame.png";
  ASSERT_TRUE(imaging::writePng(loose.string(), *image).ok());
  auto applied = evolution::applyToImages(**p, {out->runId, {}}, {name, loose.string()},
                                          dir.path() / "masks");
  ASSERT_TRUE(applied.ok()) << applied.message();
  ASSERT_EQ(applied->size(), 2u);
  auto m0 = imaging::readMask((*applied)[0].maskFile.string());
  ASSERT_TRUE(m0.ok()) << m0.message();
  EXPECT_EQ(m0->size(), image->size());
  EXPECT_FALSE((*applied)[0].overlayFile.empty());
  EXPECT_TRUE(fs::exists((*applied)[0].overlayFile));
  EXPECT_TRUE((*applied)[1].overlayFile.empty());  // a loose file has no ground truth
  auto m1 = imaging::readMask((*applied)[1].maskFile.string());
  ASSERT_TRUE(m1.ok());
  EXPECT_EQ(cv::countNonZero(*m0 != *m1), 0);  // same pixels, same filter, same mask
  // The MCC against the truth agrees with a recount.
  auto cls = (*p)->classByName("icub-fingertips");
  auto truth = (*p)->loadMask((**info).id, (**cls).id);
  EXPECT_DOUBLE_EQ((*applied)[0].mcc, imaging::mcc(imaging::confusion(*m0, **truth)));
  // An image stack (a multi-page TIFF): one mask per page, <stem>_001 on, each as its page alone.
  const fs::path stack = dir.path() / "frames.tif";
  cv::Mat flipped;
  cv::flip(*image, flipped, 1);
  ASSERT_TRUE(cv::imwritemulti(stack.string(), std::vector<cv::Mat>{*image, flipped}));
  auto pages = evolution::applyToImages(**p, {out->runId, {}}, {stack.string()}, dir.path() / "stack-masks");
  ASSERT_TRUE(pages.ok()) << pages.message();
  ASSERT_EQ(pages->size(), 2u);
  EXPECT_EQ((*pages)[0].image, stack.string() + " page 1");
  EXPECT_EQ((*pages)[1].maskFile, dir.path() / "stack-masks" / "frames_002.png");
  auto first = imaging::readMask((*pages)[0].maskFile.string());
  ASSERT_TRUE(first.ok()) << first.message();
  EXPECT_EQ(cv::countNonZero(*first != *m1), 0);
  auto second = imaging::readMask((*pages)[1].maskFile.string());
  ASSERT_TRUE(imaging::writePng((dir.path() / "flipped.png").string(), flipped).ok());
  auto alone = evolution::applyToImages(**p, {out->runId, {}}, {(dir.path() / "flipped.png").string()},
                                        dir.path() / "flipped-masks");
  ASSERT_TRUE(second.ok() && alone.ok());
  auto aloneMask = imaging::readMask((*alone)[0].maskFile.string());
  ASSERT_TRUE(aloneMask.ok());
  EXPECT_EQ(cv::countNonZero(*second != *aloneMask), 0);

  auto missing = evolution::applyToImages(**p, {out->runId, {}}, {"no_such_image"},
                                          dir.path() / "masks2");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.message(),
            "image 'no_such_image' is neither a file nor an image of 'demo.handeye'");
  EXPECT_FALSE(fs::exists(dir.path() / "masks2"));

  auto dot = evolution::graphOfRun(**p, out->runId, dir.path() / "g.dot");
  ASSERT_TRUE(dot.ok()) << dot.message();
  std::ifstream in(dir.path() / "g.dot");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("digraph"), std::string::npos);
  auto badExt = evolution::graphOfRun(**p, out->runId, dir.path() / "g.txt");
  ASSERT_FALSE(badExt.ok());
  EXPECT_NE(badExt.message().find("must end in .svg, .png or .dot"), std::string::npos);
}

TEST(EvolutionLogic, GenomeFilesAreChecked) {
  TempDir dir;
  cgp::Genome g;
  g.nodes.resize(3);
  g.threshold = 10;
  const std::string good = cgp::toJson(g);
  auto write = [&](const std::string& name, const std::string& text) {
    fs::path f = dir.path() / name;
    std::ofstream(f) << text;
    return f;
  };
  auto ok = evolution::readGenomeFile(write("good.json", good));
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(*ok, g);

  auto truncated = evolution::readGenomeFile(write("t.json", good.substr(0, good.size() / 2)));
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.message().find("truncated"), std::string::npos) << truncated.message();
  EXPECT_NE(truncated.message().find("t.json"), std::string::npos);

  auto j = nlohmann::json::parse(good);
  j["nodes"][1]["f"] = "foo";
  auto unknown = evolution::readGenomeFile(write("u.json", j.dump()));
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("unknown function 'foo'"), std::string::npos)
      << unknown.message();

  j = nlohmann::json::parse(good);
  j["nodes"][2]["p1"] = 40;
  auto range = evolution::readGenomeFile(write("r.json", j.dump()));
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.message().find("p1 = 40 is outside [-16, 16]"), std::string::npos)
      << range.message();

  auto none = evolution::readGenomeFile(dir.path() / "absent.json");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.message().find("cannot be read"), std::string::npos);
}

TEST(EvolutionLogic, ParseSize) {
  auto s = evolution::parseSize("160x120");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(*s, cv::Size(160, 120));
  for (const char* bad : {"", "160", "x120", "160x", "0x10", "a x b", "-5x10", "160x120x3"}) {
    auto r = evolution::parseSize(bad);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.message().find("is not WxH"), std::string::npos);
    }
  }
}
