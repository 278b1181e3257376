// Tests of the CGP-IP engine (evaluator, evolution, dataset). Tiny synthetic images keep the
// whole suite fast; nothing here compares against numbers copied from a run.
#include <handeye/cgp/ensemble.h>
#include <handeye/cgp/evaluator.h>
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/objects.h>
#include <handeye/cgp/settings.h>
#include <handeye/cgp/threshold.h>
#include <handeye/imaging/imaging.h>

#include <cgpruntime.h>

#include <gtest/gtest.h>

#include <bit>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <cstring>
#include <random>

using namespace handeye;
using namespace handeye::cgp;

namespace {

// A textured scene with a bright square (the foreground) and a few distractor blobs.
LabelledImage scene(const std::string& name, int seed, cv::Size size = {40, 30}, bool validation = false) {
  cv::RNG rng(static_cast<std::uint64_t>(seed) * 7919u + 13u);
  LabelledImage li;
  li.name = name;
  li.validation = validation;
  li.image = cv::Mat(size, CV_8UC3);
  rng.fill(li.image, cv::RNG::UNIFORM, cv::Scalar::all(20), cv::Scalar::all(90));
  for (int k = 0; k < 3; ++k)
    cv::circle(li.image, {rng.uniform(0, size.width), rng.uniform(0, size.height)}, rng.uniform(2, 6),
               cv::Scalar(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 120)), -1);
  li.mask = cv::Mat::zeros(size, CV_8UC1);
  const int s = size.height / 3;
  const cv::Rect r(rng.uniform(0, size.width - s), rng.uniform(0, size.height - s), s, s);
  li.image(r).setTo(cv::Scalar(230, 235, 240));
  li.mask(r).setTo(255);
  return li;
}

Dataset dataset(int train, int validation, int seed = 1, cv::Size size = {40, 30}) {
  std::vector<LabelledImage> images;
  // (names built with append: GCC 12 warns falsely on "t" + std::to_string(i), -Wrestrict)
  for (int i = 0; i < train; ++i) {
    std::string name = "t";
    name.append(std::to_string(i));
    images.push_back(scene(name, seed + i, size));
  }
  for (int i = 0; i < validation; ++i) {
    std::string name = "v";
    name.append(std::to_string(i));
    images.push_back(scene(name, seed + 100 + i, size, true));
  }
  auto d = makeDataset(images, {}, validation > 0);
  EXPECT_TRUE(d.ok()) << d.message();
  return d.value();
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

bool sameConfusion(const imaging::Confusion& a, const imaging::Confusion& b) {
  return a.tp == b.tp && a.fp == b.fp && a.tn == b.tn && a.fn == b.fn;
}

// Settings as a run stored them before `key` existed: the JSON of `p` without it, read back.
EvolveParams storedWithout(const EvolveParams& p, const char* key) {
  nlohmann::json j = nlohmann::json::parse(toJson(p));
  EXPECT_TRUE(j.contains(key)) << key;
  j.erase(key);
  auto read = paramsFromJson(j.dump());
  EXPECT_TRUE(read.ok()) << read.message();
  return read.ok() ? read.value() : EvolveParams{};
}

EvolveParams smallParams() {
  EvolveParams p;
  p.islands = 4;
  p.ensemble = 1;  // one group: the island model's tests (Ensemble.* set their own)
  p.objects = "off";  // the paper's final filter: these tests pin the search (Objects.* set theirs)
  p.syncInterval = 10;  // epochs of 160 offspring: these tests count and stop at epochs
  p.nodes = 20;
  p.seed = 42;
  p.maxEvaluations = 0;
  p.targetFitness = -1.0;  // never: these runs stop by epoch count
  p.threads = 1;
  return p;
}

// Everything of an epoch except wall-clock time.
std::string epochKey(const Epoch& e) {
  std::string k = std::to_string(e.generation) + "/" + std::to_string(e.evaluations) + "/" +
                  std::to_string(e.skipped) + ";";
  char buf[96];
  for (const IslandStat& s : e.stats) {
    std::snprintf(buf, sizeof buf, "%d,%lld,%lld,%.17g,%.17g,%d;", s.island,
                  static_cast<long long>(s.generation), static_cast<long long>(s.evaluations),
                  s.bestFitness, s.meanFitness, s.skipped);
    k += buf;
  }
  for (const NewBest& b : e.bests) {
    std::snprintf(buf, sizeof buf, "B%d,%lld,%.17g;", b.island, static_cast<long long>(b.generation),
                  b.train.fitness);
    k += buf + toJson(b.genome);
  }
  return k;
}

struct RunLog {
  std::vector<std::string> epochs;
  std::vector<std::string> checkpoints;
  std::vector<Epoch> raw;
  Summary summary;
};

RunLog runFor(Evolution& e, int epochs) {
  RunLog log;
  int n = 0;
  auto r = e.run([&](const Epoch& ep) {
    log.epochs.push_back(epochKey(ep));
    log.checkpoints.push_back(ep.checkpointJson);
    log.raw.push_back(ep);
    return ++n < epochs;
  });
  EXPECT_TRUE(r.ok()) << r.message();
  if (r.ok()) log.summary = r.value();
  return log;
}

}  // namespace

// ---- dataset ----------------------------------------------------------------------------

TEST(Dataset, BuildsSevenPlanesAndBinaryMasks) {
  auto d = makeDataset({scene("a", 1), scene("b", 2), scene("c", 3, {40, 30}, true)});
  ASSERT_TRUE(d.ok()) << d.message();
  ASSERT_EQ(d->train.size(), 2u);
  ASSERT_EQ(d->validation.size(), 1u);
  EXPECT_EQ(d->validation[0].name, "c");
  for (const cv::Mat& m : d->train[0].inputs) {
    EXPECT_EQ(m.type(), CV_8UC1);  // compact: a quarter of the float planes' memory
    EXPECT_EQ(m.size(), cv::Size(40, 30));
  }
  // Their float form is the paper's inputs exactly: grey, R, G, B, H scaled to [0, 255), S, V.
  const cv::Mat bgr = scene("a", 1).image;
  cv::Mat grey, hsv, ch[3], bgrPlanes[3];
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::split(hsv, ch);
  cv::split(bgr, bgrPlanes);
  const cv::Mat expected8[7] = {grey, bgrPlanes[2], bgrPlanes[1], bgrPlanes[0], ch[0], ch[1], ch[2]};
  const std::array<cv::Mat, kInputCount> f = floatInputs(d->train[0].inputs);
  for (int k = 0; k < kInputCount; ++k) {
    cv::Mat expected;
    expected8[k].convertTo(expected, CV_32F, k == 4 ? 255.0 / 180.0 : 1.0);
    EXPECT_EQ(f[static_cast<size_t>(k)].type(), CV_32FC1);
    EXPECT_TRUE(identical(f[static_cast<size_t>(k)], expected)) << "plane " << k;
  }
  cv::Mat notBinary = (d->train[0].mask != 0) & (d->train[0].mask != 255);
  EXPECT_EQ(cv::countNonZero(notBinary), 0);
}

TEST(Dataset, WorkingSizeResizesInputsAndMasks) {
  auto d = makeDataset({scene("a", 1), scene("v", 2, {40, 30}, true)}, {20, 15});
  ASSERT_TRUE(d.ok()) << d.message();
  EXPECT_EQ(d->train[0].inputs[3].size(), cv::Size(20, 15));
  EXPECT_EQ(d->train[0].mask.size(), cv::Size(20, 15));
}

TEST(Dataset, NoTrainingMask) {
  LabelledImage a = scene("a", 1);
  a.mask = cv::Mat();
  EXPECT_EQ(makeDataset({a, scene("v", 2, {40, 30}, true)}).message(), "no training image has a mask");
  EXPECT_EQ(makeDataset({}).message(), "no training image has a mask");
}

TEST(Dataset, AllBackgroundAndAllForeground) {
  LabelledImage a = scene("a", 1);
  a.mask.setTo(0);
  EXPECT_EQ(makeDataset({a}, {}, false).message(), "the masks of the training images are all background");
  a.mask.setTo(255);
  EXPECT_EQ(makeDataset({a}, {}, false).message(), "the masks of the training images are all foreground");
}

TEST(Dataset, ImagesOfDifferentSizes) {
  EXPECT_EQ(makeDataset({scene("a", 1, {32, 24}), scene("b", 2, {64, 48})}, {}, false).message(),
            "image 'b' is 64x48 but 'a' is 32x24; all images of a run must have one size");
}

TEST(Dataset, MaskOfWrongSize) {
  LabelledImage a = scene("x", 1, {64, 48});
  a.mask = cv::Mat::zeros(24, 32, CV_8UC1);
  EXPECT_EQ(makeDataset({a}, {}, false).message(), "mask of 'x' is 32x24 but its image is 64x48");
}

TEST(Dataset, ValidationRequired) {
  EXPECT_EQ(makeDataset({scene("a", 1)}).message(),
            "the validation set is empty (mark at least one image as validation)");
  EXPECT_TRUE(makeDataset({scene("a", 1)}, {}, false).ok());
}

TEST(Dataset, EmptyImageAndBadTypes) {
  LabelledImage a = scene("e", 1);
  a.image = cv::Mat();
  EXPECT_EQ(makeDataset({a}, {}, false).message(), "image 'e' is empty");
  LabelledImage b = scene("m", 1);
  b.mask.convertTo(b.mask, CV_32F);
  EXPECT_EQ(makeDataset({b}, {}, false).message(), "mask of 'm' is not an 8-bit single-channel image");
}

// ---- rng, mutation, params ------------------------------------------------------------------

TEST(Rng, RangeAndStateRoundTrip) {
  Rng r(5, 2);
  int lo = 100, hi = -100;
  for (int i = 0; i < 5000; ++i) {
    const int v = r.uniformInt(-3, 4);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    const double u = r.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
  EXPECT_EQ(lo, -3);
  EXPECT_EQ(hi, 4);
  const std::string s = r.state();
  const int a = r.uniformInt(0, 1000000);
  Rng q;
  ASSERT_TRUE(q.setState(s));
  EXPECT_EQ(q.uniformInt(0, 1000000), a);
  EXPECT_FALSE(q.setState("not a state"));
  EXPECT_NE(Rng(5, 0).uniformInt(0, 1 << 30), Rng(5, 1).uniformInt(0, 1 << 30));
}

TEST(Mutation, ChangesAboutTenPercentOfGenesAndStaysValid) {
  EvolveParams p;
  p.mutation = "point";  // the paper's rate
  p.p0RedrawRate = 0.0;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  Rng rng(3);
  Genome g = randomGenome(*spec, rng);
  ASSERT_TRUE(validate(g).ok()) << validate(g).message();
  int changedTotal = 0;
  for (int k = 0; k < 200; ++k) {
    Genome c = mutate(g, *spec, rng);
    ASSERT_TRUE(validate(c).ok()) << validate(c).message();
    for (size_t i = 0; i < g.nodes.size(); ++i) {
      const Node& a = g.nodes[i];
      const Node& b = c.nodes[i];
      changedTotal += (a.function != b.function) + (a.con0 != b.con0) + (a.con1 != b.con1) +
                      (a.p0 != b.p0) + (a.p1 != b.p1) + (a.p2 != b.p2) + (a.gaborFreq != b.gaborFreq) +
                      (a.gaborOrient != b.gaborOrient);
    }
  }
  // 40 of 400 genes drawn per offspring; some draws repeat a gene or its value.
  const double mean = changedTotal / 200.0;
  EXPECT_GT(mean, 30.0);
  EXPECT_LE(mean, 40.0);
}

// Goldman and Punch: exactly one gene that the parent's active graph reads changes per child
// (inactive genes may change on the way); p0 is sometimes redrawn far from its old value.
TEST(Mutation, SingleActiveChangesExactlyOneActiveGene) {
  EvolveParams p;
  p.mutation = "single-active";
  p.p0RedrawRate = 0.5;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  EXPECT_TRUE(spec->singleActive);
  Rng rng(9);
  Genome g = randomGenome(*spec, rng);
  int bigP0Jumps = 0, inactiveChanges = 0;
  for (int k = 0; k < 300; ++k) {
    const Genome c = mutate(g, *spec, rng);
    ASSERT_TRUE(validate(c).ok()) << validate(c).message();
    std::vector<int> act = activeNodes(g);
    int activeChanged = 0;
    for (size_t i = 0; i < g.nodes.size(); ++i) {
      const Node& a = g.nodes[i];
      const Node& b = c.nodes[i];
      const unsigned uses = cgprt::functions()[a.function].uses;
      const bool isActive = std::find(act.begin(), act.end(), int(i)) != act.end();
      const bool sel = uses & cgprt::kInputSelect;
      const int read = (a.function != b.function) + ((uses & cgprt::kUsesA) && !sel && a.con0 != b.con0) +
                       ((uses & cgprt::kUsesB) && !sel && a.con1 != b.con1) +
                       ((uses & cgprt::kUsesP0) && a.p0 != b.p0) + ((uses & cgprt::kUsesP1) && a.p1 != b.p1) +
                       ((uses & cgprt::kUsesP2) && a.p2 != b.p2) +
                       ((uses & cgprt::kUsesGaborFreq) && a.gaborFreq != b.gaborFreq) +
                       ((uses & cgprt::kUsesGaborOrient) && a.gaborOrient != b.gaborOrient);
      if (isActive) activeChanged += read;
      if (!isActive && !(a == b)) ++inactiveChanges;
      if (std::fabs(a.p0 - b.p0) > 2.0001) ++bigP0Jumps;
    }
    EXPECT_EQ(activeChanged, 1) << "child " << k;
    g = c;  // walk on, so the active graph changes too
  }
  EXPECT_GT(inactiveChanges, 0);
  EXPECT_GT(bigP0Jumps, 0);
}

TEST(Mutation, FunctionSubsetAndUnknownName) {
  EvolveParams p;
  p.functions = {"gauss", "INP", "add"};
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok()) << spec.message();
  Rng rng(1);
  Genome g = randomGenome(*spec, rng);
  for (int k = 0; k < 20; ++k) g = mutate(g, *spec, rng);
  for (const Node& n : g.nodes) {
    const std::string name = cgprt::functions()[n.function].name;
    EXPECT_TRUE(name == "gauss" || name == "INP" || name == "add") << name;
  }
  p.functions = {"gauss", "nosuch"};
  EXPECT_EQ(mutationSpec(p).message(), "unknown function 'nosuch'");
}

TEST(Params, JsonRoundTripAndErrors) {
  EvolveParams p;
  p.islands = 3;
  p.seed = 0xFFFFFFFFFFFFull;
  p.functions = {"gauss", "INP"};
  p.workingSize = {160, 120};
  p.targetFitness = 0.125;
  auto q = paramsFromJson(toJson(p));
  ASSERT_TRUE(q.ok()) << q.message();
  EXPECT_EQ(q->islands, 3);
  EXPECT_EQ(q->seed, p.seed);
  EXPECT_EQ(q->functions, p.functions);
  EXPECT_EQ(q->workingSize, p.workingSize);
  EXPECT_EQ(q->targetFitness, 0.125);
  EXPECT_EQ(q->threshold, "auto");
  EXPECT_EQ(q->mutation, "single-active");
  EXPECT_EQ(q->migration, "ring");
  p.threshold = "gene";
  p.migration = "best-to-worst";
  p.migrationMargin = 0.02;
  p.p0RedrawRate = 0.25;
  q = paramsFromJson(toJson(p));
  ASSERT_TRUE(q.ok()) << q.message();
  EXPECT_EQ(q->threshold, "gene");
  EXPECT_EQ(q->migration, "best-to-worst");
  EXPECT_EQ(q->migrationMargin, 0.02);
  EXPECT_EQ(q->p0RedrawRate, 0.25);
  // Settings stored by engine 1 (params version 1) ran the paper's choices.
  auto v1 = paramsFromJson(R"({"format":"handeye-cgp-params","version":1,"islands":8})");
  ASSERT_TRUE(v1.ok()) << v1.message();
  EXPECT_EQ(v1->threshold, "gene");
  EXPECT_EQ(v1->mutation, "point");
  EXPECT_EQ(v1->migration, "best-to-all");
  EXPECT_EQ(v1->p0RedrawRate, 0.0);
  EXPECT_EQ(paramsFromJson("{").message(), "params JSON does not parse");
  EXPECT_NE(paramsFromJson(R"({"islands":"many"})").message().find("'islands'"), std::string::npos);
}

// ---- evaluator ------------------------------------------------------------------------------

TEST(Evaluator, DecodeAgreesWithActiveNodes) {
  EvolveParams p;
  auto spec = mutationSpec(p);
  Rng rng(11);
  Plan plan;
  for (int k = 0; k < 300; ++k) {
    const Genome g = randomGenome(*spec, rng);
    decode(g, plan);
    EXPECT_EQ(plan.active, activeNodes(g));
  }
}

// Compact (CV_8UC1) input planes are converted per image as the evaluator needs them: scores,
// thresholds and node outputs are those of the same samples with float planes, bit for bit,
// with and without a memory budget (transient buffers), and when the output node is an input.
TEST(Evaluator, CompactPlanesScoreAsFloatPlanes) {
  const Dataset d = dataset(2, 0, 5, {32, 24});
  ASSERT_EQ(d.train[0].inputs[4].type(), CV_8UC1);
  std::vector<Sample> floats = d.train;
  for (Sample& s : floats) s.inputs = floatInputs(s.inputs);
  ASSERT_EQ(floats[0].inputs[4].type(), CV_32FC1);
  EvolveParams p;
  p.nodes = 20;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  const int inp = cgprt::findFunction("INP");
  ASSERT_GE(inp, 0);
  int inputOutputs = 0, checked = 0;
  for (int variant = 0; variant < 3; ++variant) {
    EvaluatorOptions o;
    o.autoThreshold = variant >= 1;
    o.screen = variant == 1;
    if (variant == 2) o.memoryLimitBytes = 3 * 32 * 24 * sizeof(float);  // mostly transient
    Rng rng(700 + variant);
    Evaluator compact(d.train, o), plain(floats, o);
    Genome parent = randomGenome(*spec, rng);
    ASSERT_EQ(compact.setParent(parent).fitness, plain.setParent(parent).fitness);
    for (int gen = 0; gen < 60; ++gen) {
      Genome child = mutate(parent, *spec, rng);
      if (gen % 5 == 0) child.nodes.back().function = inp;  // the output is an input plane
      bool skipped = false, skippedPlain = false, screened = false, screenedPlain = false;
      const Score a = compact.evaluate(child, &skipped, &screened);
      const Score b = plain.evaluate(child, &skippedPlain, &screenedPlain);
      ASSERT_EQ(skipped, skippedPlain);
      ASSERT_EQ(screened, screenedPlain);
      ASSERT_EQ(a.fitness, b.fitness) << "variant " << variant << " gen " << gen;
      ASSERT_EQ(a.threshold, b.threshold);
      ASSERT_EQ(a.inverted, b.inverted);
      ASSERT_TRUE(sameConfusion(a.confusion, b.confusion));
      const bool outputIsInput = cgprt::functions()[child.nodes.back().function].uses & cgprt::kInputSelect;
      inputOutputs += outputIsInput && !skipped;
      if (!screened)
        for (int i = 0; i < static_cast<int>(d.train.size()); ++i)
          ASSERT_TRUE(identical(compact.lastOutput(i), plain.lastOutput(i)))
              << "variant " << variant << " gen " << gen << " image " << i;
      ++checked;
      if (a.fitness <= compact.parentScore().fitness && !screened) {
        compact.keepLast();
        plain.keepLast();
        compact.acceptKept();
        plain.acceptKept();
        parent = child;
      }
    }
  }
  EXPECT_EQ(checked, 180);
  EXPECT_GT(inputOutputs, 10);
}

// The core guarantee: the fast path gives bit-identical node outputs and confusion to the plain
// runFilter + thresholdOutput path, along real accept/reject traces, skipped children included.
TEST(Evaluator, BitIdenticalToPlainOnMutationTraces) {
  const Dataset d = dataset(2, 0, 5, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  int checked = 0, skippedSeen = 0, reusedSeen = 0;
  for (int trace = 0; trace < 6; ++trace) {
    Rng rng(100 + trace);
    Evaluator fast(d.train);
    Genome parent = randomGenome(*spec, rng);
    Score ps = fast.setParent(parent);
    for (int gen = 0; gen < 90; ++gen) {
      double bestFit = 2.0;
      Genome best;
      for (int k = 0; k < 4; ++k) {
        Genome child = mutate(parent, *spec, rng);
        const std::int64_t before = fast.nodeEvaluations();
        bool skipped = false;
        const Score s = fast.evaluate(child, &skipped);
        skippedSeen += skipped;
        const std::int64_t ran = fast.nodeEvaluations() - before;
        if (!skipped && ran < static_cast<std::int64_t>(d.train.size()) * 2) ++reusedSeen;
        Genome plainChild = child;
        const Score plain = scoreGenome(plainChild, d.train);
        ASSERT_EQ(s.fitness, plain.fitness) << "trace " << trace << " gen " << gen;
        ASSERT_EQ(s.inverted, plain.inverted);
        ASSERT_TRUE(sameConfusion(s.confusion, plain.confusion));
        for (size_t i = 0; i < d.train.size(); ++i) {
          plainChild.inverted = false;
          const cv::Mat ref = runFilter(plainChild, d.train[i].inputs);
          ASSERT_TRUE(identical(fast.lastOutput(static_cast<int>(i)), ref))
              << "trace " << trace << " gen " << gen << " child " << k;
        }
        ++checked;
        if (s.fitness <= bestFit) {
          bestFit = s.fitness;
          best = child;
          fast.keepLast();
        }
      }
      if (bestFit <= ps.fitness) {
        fast.acceptKept();
        parent = best;
        ps = fast.parentScore();
        ASSERT_EQ(ps.fitness, bestFit);
      }
    }
  }
  EXPECT_EQ(checked, 6 * 90 * 4);
  EXPECT_GT(skippedSeen, 0);
  EXPECT_GT(reusedSeen, 0);
}

TEST(Evaluator, SkipsNeutralChangesAndReusesUnchangedNodes) {
  const Dataset d = dataset(2, 0, 9, {32, 24});
  const int gauss = cgprt::findFunction("gauss");
  const int add = cgprt::findFunction("add");
  const int inp = cgprt::findFunction("INP");
  ASSERT_GE(gauss, 0);
  ASSERT_GE(add, 0);
  ASSERT_GE(inp, 0);
  // node 0: INP -> input 0; node 1: gauss(node 0); node 2 (inactive): gauss; node 3 = out:
  // add(node 1, input). Connection 2 of node 3 reads node 1; connection 5 reads input 1.
  Genome g;
  g.nodes.resize(4);
  g.nodes[0].function = inp;
  g.nodes[1] = Node{gauss, 1, 1, 0.0, 2, 0, 0, 0};
  g.nodes[2] = Node{gauss, 1, 1, 0.0, 3, 0, 0, 0};
  g.nodes[3] = Node{add, 2, 5, 0.0, 0, 0, 0, 0};
  g.threshold = 100;
  Evaluator e(d.train);
  const Score parent = e.setParent(g);

  Genome inactive = g;  // an inactive node and a gene `add` does not read
  inactive.nodes[2].p1 = 7;
  inactive.nodes[3].p1 = 9;
  bool skipped = false;
  std::int64_t before = e.nodeEvaluations();
  Score s = e.evaluate(inactive, &skipped);
  EXPECT_TRUE(skipped);
  EXPECT_EQ(e.nodeEvaluations(), before);
  EXPECT_EQ(s.fitness, parent.fitness);

  Genome thresholdOnly = g;  // same images, new threshold: nothing recomputed, re-counted
  thresholdOnly.threshold = 140;
  before = e.nodeEvaluations();
  s = e.evaluate(thresholdOnly, &skipped);
  EXPECT_FALSE(skipped);
  EXPECT_EQ(e.nodeEvaluations(), before);
  EXPECT_EQ(s.fitness, scoreGenome(thresholdOnly, d.train).fitness);

  Genome outputChanged = g;  // only the output node recomputes (node 1 reused)
  outputChanged.nodes[3].con1 = 6;
  before = e.nodeEvaluations();
  s = e.evaluate(outputChanged, &skipped);
  EXPECT_FALSE(skipped);
  EXPECT_EQ(e.nodeEvaluations() - before, static_cast<std::int64_t>(d.train.size()));
  EXPECT_EQ(s.fitness, scoreGenome(outputChanged, d.train).fitness);

  Genome paramChanged = g;  // gauss reads p1: node 1 and the output recompute
  paramChanged.nodes[1].p1 = 4;
  before = e.nodeEvaluations();
  s = e.evaluate(paramChanged, &skipped);
  EXPECT_EQ(e.nodeEvaluations() - before, 2 * static_cast<std::int64_t>(d.train.size()));
  EXPECT_EQ(s.fitness, scoreGenome(paramChanged, d.train).fitness);

  // With both optimisations off every active kernel runs every time.
  Evaluator plain(d.train, EvaluatorOptions{false, false});
  plain.setParent(g);
  before = plain.nodeEvaluations();
  s = plain.evaluate(inactive, &skipped);
  EXPECT_FALSE(skipped);
  EXPECT_EQ(plain.nodeEvaluations() - before, 2 * static_cast<std::int64_t>(d.train.size()));
  EXPECT_EQ(s.fitness, parent.fitness);
}

namespace {

struct Scored {
  Score score;
  bool screened = false;
};

// `generations` generations of a 1+4 ES from `parent` (the current parent of both evaluators),
// each child scored by `a` and `b` in turn and the two scores handed to `check`; `lead` (a or b) selects, and
// both accept the same child, after which their parents must score alike.
void lockstepTrace(Evaluator& a, Evaluator& b, const Evaluator& lead, const MutationSpec& spec, Rng& rng,
                   Genome parent, int generations,
                   const std::function<void(const Scored&, const Scored&)>& check) {
  for (int gen = 0; gen < generations; ++gen) {
    double best = 2.0;
    Genome bestChild;
    for (int k = 0; k < 4; ++k) {
      const Genome child = mutate(parent, spec, rng);
      Scored x, y;
      x.score = a.evaluate(child, nullptr, &x.screened);
      y.score = b.evaluate(child, nullptr, &y.screened);
      check(x, y);
      if (::testing::Test::HasFatalFailure()) return;
      const double f = (&lead == &a ? x : y).score.fitness;
      if (f <= best) {
        best = f;
        bestChild = child;
        a.keepLast();
        b.keepLast();
      }
    }
    if (best <= lead.parentScore().fitness) {
      a.acceptKept();
      b.acceptKept();
      parent = bestChild;
      ASSERT_EQ(a.parentScore().fitness, b.parentScore().fitness) << "generation " << gen;
      ASSERT_EQ(a.parentGenome().threshold, b.parentGenome().threshold);
    }
  }
}

}  // namespace

// A change masked downstream: the recomputed node equals the parent's image, so the nodes it
// feeds are reused and the child takes the parent's score, with either threshold.
TEST(Evaluator, OutputEqualToTheParentsStopsRecomputation) {
  const Dataset d = dataset(3, 0, 13, {32, 24});
  const int inp = cgprt::findFunction("INP");
  const int gauss = cgprt::findFunction("gauss");
  const int threshold = cgprt::findFunction("threshold");
  const int max = cgprt::findFunction("max");
  ASSERT_GE(std::min({inp, gauss, threshold, max}), 0);
  // node 0: INP -> input 0; node 1: gauss(node 0); node 2: threshold(node 1) at 1e7, all 0;
  // node 3 = out: max(node 0, node 2), which is input 0 whatever node 1 computes.
  Genome g;
  g.nodes.resize(4);
  g.nodes[0].function = inp;
  g.nodes[1] = Node{gauss, 1, 1, 0.0, 1, 0, 0, 0};
  g.nodes[2] = Node{threshold, 1, 1, 1e7, 0, 0, 0, 0};
  g.nodes[3] = Node{max, 3, 1, 0.0, 0, 0, 0, 0};
  g.threshold = 100;
  Genome child = g;
  child.nodes[1].p1 = 2;  // another radius: node 1 and 2 recompute, node 2 equals the parent's
  const auto images = static_cast<std::int64_t>(d.train.size());
  for (const bool automatic : {false, true}) {
    EvaluatorOptions on, off;
    on.autoThreshold = off.autoThreshold = automatic;
    off.compareOutputs = false;
    Evaluator compared(d.train, on), plain(d.train, off);
    const Score parent = compared.setParent(g);
    plain.setParent(g);
    std::int64_t before = compared.nodeEvaluations();
    bool skipped = true;
    const Score s = compared.evaluate(child, &skipped);
    EXPECT_FALSE(skipped);
    EXPECT_EQ(compared.nodeEvaluations() - before, 2 * images) << automatic;
    before = plain.nodeEvaluations();
    const Score p = plain.evaluate(child);
    EXPECT_EQ(plain.nodeEvaluations() - before, 3 * images) << automatic;
    EXPECT_EQ(s.fitness, p.fitness);
    EXPECT_EQ(s.fitness, parent.fitness);
    EXPECT_EQ(s.threshold, p.threshold);
    EXPECT_TRUE(sameConfusion(s.confusion, p.confusion));
    EXPECT_GT(s.mcc, 0.0);  // a real score, not a degenerate one
    for (int i = 0; i < static_cast<int>(images); ++i)
      EXPECT_TRUE(identical(compared.lastOutput(i), plain.lastOutput(i)));
    // A child that does change the output: every node after the change recomputes.
    Genome changed = child;
    changed.nodes[2].p0 = 50;
    before = compared.nodeEvaluations();
    const Score c = compared.evaluate(changed);
    EXPECT_EQ(compared.nodeEvaluations() - before, 3 * images);
    EXPECT_EQ(c.fitness, plain.evaluate(changed).fitness);
  }
}

// On random mutation traces, comparing node images changes no score, threshold or decision,
// and saves kernels (with and without a memory budget).
TEST(Evaluator, ComparingOutputsChangesNoScore) {
  const Dataset d = dataset(4, 0, 17, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  std::int64_t kernelsOn = 0, kernelsOff = 0;
  for (const bool automatic : {false, true}) {
    for (int trace = 0; trace < 4; ++trace) {
      Rng rng(700 + trace);
      EvaluatorOptions on, off;
      on.screen = off.screen = true;
      on.autoThreshold = off.autoThreshold = automatic;
      off.compareOutputs = false;
      // Odd traces compare within a budget of 8 node images for 4 samples: some of the
      // parent's images are transient, so the comparison finds no image to compare there.
      if (trace % 2 == 1) on.memoryLimitBytes = 8 * 32 * 24 * sizeof(float);
      Evaluator a(d.train, on), b(d.train, off);
      const Genome parent = randomGenome(*spec, rng);
      a.setParent(parent);
      b.setParent(parent);
      const std::int64_t a0 = a.nodeEvaluations(), b0 = b.nodeEvaluations();
      lockstepTrace(a, b, a, *spec, rng, parent, 60, [&](const Scored& x, const Scored& y) {
        if (!x.screened && !y.screened) {
          ASSERT_EQ(x.score.fitness, y.score.fitness) << automatic << " trace " << trace;
          ASSERT_EQ(x.score.threshold, y.score.threshold);
        } else {  // screened by either: both above the parent
          ASSERT_GT(x.score.fitness, a.parentScore().fitness);
          ASSERT_GT(y.score.fitness, b.parentScore().fitness);
        }
      });
      if (HasFatalFailure()) return;
      kernelsOn += a.nodeEvaluations() - a0;
      kernelsOff += b.nodeEvaluations() - b0;
    }
  }
  EXPECT_LT(kernelsOn, kernelsOff);
}

// One image's score for the per-image fitness: MCC, or 2 * accuracy - 1 on a one-class mask;
// inverting the prediction flips its sign either way.
TEST(PerImage, ImageScoreAndItsSign) {
  auto conf = [](std::int64_t tp, std::int64_t fp, std::int64_t fn, std::int64_t tn) {
    imaging::Confusion c;
    c.tp = tp, c.fp = fp, c.fn = fn, c.tn = tn;
    return c;
  };
  EXPECT_DOUBLE_EQ(imageScore(conf(0, 0, 0, 100)), 1.0);    // all background, none predicted
  EXPECT_DOUBLE_EQ(imageScore(conf(0, 100, 0, 0)), -1.0);   // all background, all predicted
  EXPECT_DOUBLE_EQ(imageScore(conf(0, 25, 0, 75)), 0.5);
  EXPECT_DOUBLE_EQ(imageScore(conf(40, 0, 0, 0)), 1.0);     // all foreground, all predicted
  EXPECT_DOUBLE_EQ(imageScore(conf(10, 5, 3, 82)), imaging::mcc(conf(10, 5, 3, 82)));
  for (const imaging::Confusion& c : {conf(0, 25, 0, 75), conf(10, 5, 3, 82), conf(7, 0, 0, 0)})
    EXPECT_DOUBLE_EQ(imageScore(conf(c.fn, c.tn, c.tp, c.fp)), -imageScore(c));
  // The mean, and inversion when it is negative: a filter right on one image and inverted on
  // two scores as their inversion.
  const Score s = scorePerImage({conf(10, 0, 0, 90), conf(0, 10, 90, 0), conf(0, 10, 90, 0)});
  EXPECT_TRUE(s.inverted);
  EXPECT_NEAR(s.mcc, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.fitness, 2.0 / 3.0, 1e-12);
  EXPECT_EQ(s.confusion.tp, 180);  // the pooled confusion of the inverted prediction
}

// The evaluator's per-image fitness is the mean of each image's score, with the gene threshold
// and with the automatic one (whose cut is the pooled search's), and differs from the pooled.
TEST(PerImage, EvaluatorScoresTheMeanOfEachImage) {
  const Dataset d = dataset(4, 0, 23, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  int differs = 0;
  for (const bool automatic : {false, true}) {
    EvaluatorOptions per, pooled;
    per.perImage = true;
    per.autoThreshold = pooled.autoThreshold = automatic;
    // A budget of 6 node images for 4 samples: outputs go through transient buffers too.
    per.memoryLimitBytes = 6 * 32 * 24 * sizeof(float);
    Rng rng(900);
    for (int k = 0; k < 40; ++k) {
      Genome g = randomGenome(*spec, rng);
      Evaluator a(d.train, per), b(d.train, pooled);
      const Score s = a.setParent(g);
      const Score q = b.setParent(g);
      ASSERT_EQ(s.threshold, q.threshold) << k;  // the same cut
      Genome plain = g;
      plain.threshold = s.threshold;
      plain.inverted = false;
      std::vector<imaging::Confusion> each;
      double sum = 0;
      for (const Sample& sample : d.train) {
        each.push_back(imaging::confusion(thresholdOutput(plain, runFilter(plain, sample.inputs)), sample.mask));
        sum += imageScore(each.back());
      }
      const double mean = sum / double(d.train.size());
      ASSERT_NEAR(s.fitness, 1.0 - std::fabs(mean), 1e-12) << k;
      ASSERT_EQ(s.inverted, mean < 0);
      ASSERT_EQ(s.fitness, scorePerImage(each).fitness);
      differs += std::fabs(s.fitness - q.fitness) > 1e-6;
    }
  }
  EXPECT_GT(differs, 10);
}

// With the gene threshold, screening on the per-image bound decides as full evaluation.
TEST(PerImage, ScreeningDecidesAsFullEvaluation) {
  const Dataset d = dataset(6, 0, 29, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  p.threshold = "gene";
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  int screenedSeen = 0;
  for (int trace = 0; trace < 4; ++trace) {
    Rng rng(950 + trace);
    EvaluatorOptions on, off;
    on.perImage = off.perImage = true;
    on.screen = true;
    Evaluator fast(d.train, on), full(d.train, off);
    const Genome parent = randomGenome(*spec, rng);
    fast.setParent(parent);
    full.setParent(parent);
    lockstepTrace(fast, full, full, *spec, rng, parent, 60, [&](const Scored& a, const Scored& b) {
      if (a.screened) {
        ++screenedSeen;
        ASSERT_GT(a.score.fitness, fast.parentScore().fitness);
        ASSERT_LE(a.score.fitness, b.score.fitness + 1e-12);  // a lower bound of the full fitness
      } else {
        ASSERT_EQ(a.score.fitness, b.score.fitness);
      }
    });
    if (HasFatalFailure()) return;
  }
  EXPECT_GT(screenedSeen, 0);
}

// Steady state allocates no node images: re-evaluating the same offspring reuses the pool.
TEST(Evaluator, SteadyStateReusesBuffers) {
  const Dataset d = dataset(2, 0, 13, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  Rng rng(77);
  Evaluator e(d.train);
  Genome parent = randomGenome(*spec, rng);
  e.setParent(parent);
  std::vector<Genome> kids;
  for (int k = 0; k < 8; ++k) kids.push_back(mutate(parent, *spec, rng));
  for (const Genome& k : kids) e.evaluate(k);
  const std::size_t warm = e.bufferCount();
  EXPECT_GT(warm, 0u);
  for (int round = 0; round < 3; ++round)
    for (const Genome& k : kids) e.evaluate(k);
  EXPECT_EQ(e.bufferCount(), warm);
}

// Screening decides exactly as full evaluation: a screened offspring's fitness is a lower bound
// above the parent's, every other offspring carries its full fitness, the same children are
// accepted, and an accepted (selected) offspring's score is its full scoreGenome score.
TEST(Evaluator, ScreeningDecidesAsFullEvaluation) {
  const Dataset d = dataset(6, 0, 51, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  // With the gene threshold and with the automatic one (the bound then covers every cut).
  for (const bool automatic : {false, true}) {
  int screenedSeen = 0, accepted = 0;
  for (int trace = 0; trace < 4; ++trace) {
    Rng rng(300 + trace);
    EvaluatorOptions on, off;
    on.screen = true;
    on.autoThreshold = off.autoThreshold = automatic;
    // Odd traces screen within a budget of 10 node images for 6 samples: the samples screened
    // first take the buffers of the last ones as the order follows the parent.
    if (trace % 2 == 1) on.memoryLimitBytes = 10 * 32 * 24 * sizeof(float);
    Evaluator fast(d.train, on);
    Evaluator full(d.train, off);
    Genome parent = randomGenome(*spec, rng);
    fast.setParent(parent);
    full.setParent(parent);
    for (int gen = 0; gen < 80; ++gen) {
      double bestFast = 2.0, bestFull = 2.0;
      int chosenFast = -1, chosenFull = -1;
      std::vector<Genome> kids;
      for (int k = 0; k < 4; ++k) {
        kids.push_back(mutate(parent, *spec, rng));
        bool screened = false;
        const Score a = fast.evaluate(kids.back(), nullptr, &screened);
        const Score b = full.evaluate(kids.back());
        if (screened) {
          ++screenedSeen;
          EXPECT_LE(a.fitness, b.fitness);
          EXPECT_GT(a.fitness, fast.parentScore().fitness);
          EXPECT_GT(b.fitness, full.parentScore().fitness);
        } else {
          ASSERT_EQ(a.fitness, b.fitness);
          ASSERT_TRUE(sameConfusion(a.confusion, b.confusion));
        }
        if (a.fitness <= bestFast) { bestFast = a.fitness; chosenFast = k; fast.keepLast(); }
        if (b.fitness <= bestFull) { bestFull = b.fitness; chosenFull = k; full.keepLast(); }
      }
      const bool acceptFast = bestFast <= fast.parentScore().fitness;
      const bool acceptFull = bestFull <= full.parentScore().fitness;
      ASSERT_EQ(acceptFast, acceptFull) << "trace " << trace << " gen " << gen;
      if (acceptFull) {
        ASSERT_EQ(chosenFast, chosenFull);
        fast.acceptKept();
        full.acceptKept();
        parent = kids[static_cast<size_t>(chosenFull)];
        ++accepted;
        Genome chosen = fast.parentGenome();
        ASSERT_EQ(chosen.threshold, full.parentGenome().threshold);
        const Score plain = scoreGenome(chosen, d.train);
        ASSERT_EQ(fast.parentScore().fitness, plain.fitness);
        ASSERT_TRUE(sameConfusion(fast.parentScore().confusion, plain.confusion));
      }
    }
  }
  EXPECT_GT(screenedSeen, 0) << automatic;
  EXPECT_GT(accepted, 0) << automatic;
  }
}

// Screening visits the samples where the parent errs most first (an offspring mostly errs where
// its parent does, so the bound tightens soonest); the order follows every new parent.
TEST(Evaluator, ScreeningOrderFollowsTheParentsErrors) {
  const Dataset d = dataset(7, 0, 91, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  EvaluatorOptions on;
  on.screen = true;
  Evaluator e(d.train, on);
  Rng rng(17);
  int orders = 0, distinctOrders = 0;
  std::vector<size_t> previous;
  for (int k = 0; k < 40; ++k) {
    const Genome g = randomGenome(*spec, rng);
    const Score s = e.setParent(g);
    std::vector<std::int64_t> errors;
    Genome plain = g;
    plain.inverted = false;
    for (const Sample& sample : d.train) {
      const imaging::Confusion c = imaging::confusion(thresholdOutput(plain, runFilter(plain, sample.inputs)), sample.mask);
      errors.push_back(s.inverted ? c.tp + c.tn : c.fp + c.fn);
    }
    const std::vector<size_t>& order = e.screeningOrder();
    ASSERT_EQ(order.size(), d.train.size());
    for (size_t i = 1; i < order.size(); ++i) ASSERT_GE(errors[order[i - 1]], errors[order[i]]) << k;
    ++orders;
    distinctOrders += order != previous;
    previous = order;
  }
  EXPECT_GT(distinctOrders, orders / 4);
}

// fitnessBound() is a bound: no prediction on the remaining pixels does better. Brute force over
// every (TP, FP) the remaining positives and negatives allow.
TEST(Evaluator, FitnessBoundIsALowerBoundOnEveryCompletion) {
  std::mt19937 gen(5);
  int checked = 0;
  for (int round = 0; round < 300; ++round) {
    auto draw = [&](int hi) { return static_cast<std::int64_t>(gen() % static_cast<unsigned>(hi + 1)); };
    imaging::Confusion partial;
    partial.tp = draw(20);
    partial.fp = draw(20);
    partial.tn = draw(40);
    partial.fn = draw(20);
    const std::int64_t pos = draw(15), neg = draw(30);
    const double bound = fitnessBound(partial, pos, neg);
    for (std::int64_t tp = 0; tp <= pos; ++tp)
      for (std::int64_t fp = 0; fp <= neg; ++fp) {
        imaging::Confusion c = partial;
        c.tp += tp;
        c.fn += pos - tp;
        c.fp += fp;
        c.tn += neg - fp;
        ASSERT_LE(bound, scoreConfusion(c).fitness + 1e-12)
            << partial.tp << " " << partial.fp << " " << partial.tn << " " << partial.fn << " / " << pos
            << " " << neg << " at " << tp << " " << fp;
        ++checked;
      }
  }
  EXPECT_GT(checked, 10000);
  // Nothing left to decide: the bound is the score itself.
  imaging::Confusion c{};
  c.tp = 5;
  c.fp = 2;
  c.tn = 30;
  c.fn = 3;
  EXPECT_DOUBLE_EQ(fitnessBound(c, 0, 0), scoreConfusion(c).fitness);
}

// Gene values with equal canonical genes are neutral: every kernel computes identical images.
TEST(Evaluator, EqualCanonicalGenesGiveIdenticalImages) {
  cv::Mat a(72, 96, CV_32FC1), b(72, 96, CV_32FC1);
  cv::RNG rng(9);
  rng.fill(a, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(a, a, {5, 5}, 0);
  cv::circle(a, {40, 30}, 12, cv::Scalar::all(240), -1);
  rng.fill(b, cv::RNG::UNIFORM, 0.0, 255.0);
  std::mt19937 gen(3);
  int pairs = 0, functionsWithPairs = 0;
  for (int f = 0; f < cgprt::functionCount(); ++f) {
    if (!cgprt::functions()[f].kernel) continue;
    std::map<std::array<double, 5>, cv::Mat> seen;
    int before = pairs;
    for (int k = 0; k < 60; ++k) {
      Node n;
      n.function = f;
      n.p0 = static_cast<double>(static_cast<int>(gen() % 65) - 32) / 2.0;
      n.p1 = static_cast<int>(gen() % 33) - 16;
      n.p2 = static_cast<int>(gen() % 33) - 16;
      n.gaborFreq = static_cast<int>(gen() % 17);
      n.gaborOrient = static_cast<int>(gen() % 17) - 8;
      cv::Mat out;
      cgprt::Scratch s;
      cgprt::apply(f, a, b, cgprt::Params{n.p0, n.p1, n.p2, n.gaborFreq, n.gaborOrient}, out, s);
      auto [it, fresh] = seen.try_emplace(canonicalGenes(n), out);
      if (!fresh) {
        ++pairs;
        ASSERT_TRUE(identical(it->second, out)) << cgprt::functions()[f].name << " p1 " << n.p1 << " p2 " << n.p2;
      }
    }
    functionsWithPairs += pairs > before;
  }
  EXPECT_GT(functionsWithPairs, 30);
}

// A memory budget changes speed only: scores equal the unlimited evaluator's, and the pool
// stays within the budget.
TEST(Evaluator, MemoryBudgetKeepsResultsAndBoundsThePool) {
  const Dataset d = dataset(5, 0, 61, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  const std::size_t imageBytes = 32 * 24 * sizeof(float);
  EvaluatorOptions small;
  small.memoryLimitBytes = 12 * imageBytes;
  Evaluator limited(d.train, small);
  Evaluator unlimited(d.train);
  Rng rng(71);
  Genome parent = randomGenome(*spec, rng);
  limited.setParent(parent);
  unlimited.setParent(parent);
  for (int gen = 0; gen < 120; ++gen) {
    double best = 2.0;
    int chosen = -1;
    std::vector<Genome> kids;
    for (int k = 0; k < 4; ++k) {
      kids.push_back(mutate(parent, *spec, rng));
      const Score a = limited.evaluate(kids.back());
      const Score b = unlimited.evaluate(kids.back());
      ASSERT_EQ(a.fitness, b.fitness);
      ASSERT_TRUE(sameConfusion(a.confusion, b.confusion));
      if (a.fitness <= best) { best = a.fitness; chosen = k; limited.keepLast(); unlimited.keepLast(); }
    }
    if (best <= unlimited.parentScore().fitness) {
      limited.acceptKept();
      unlimited.acceptKept();
      parent = kids[static_cast<size_t>(chosen)];
    }
  }
  EXPECT_LE(limited.bufferCount(), 12u);
  EXPECT_GT(unlimited.bufferCount(), 12u);
  EXPECT_GT(limited.nodeEvaluations(), unlimited.nodeEvaluations());  // reuse degraded
}

TEST(Evaluator, InvertedWhenMccNegative) {
  const Dataset d = dataset(2, 0, 3);
  const int inp = cgprt::findFunction("INP");
  Genome g;
  g.nodes.resize(1);
  g.nodes[0].function = inp;  // grey input: the square is bright
  g.threshold = 200;
  Evaluator e(d.train);
  const Score up = e.setParent(g);
  EXPECT_FALSE(up.inverted);
  EXPECT_GT(up.mcc, 0.9);
  // thresholdInv of the grey input (square -> 0): negative MCC, recovered by inversion.
  const int inv = cgprt::findFunction("thresholdInv");
  ASSERT_GE(inv, 0);
  Genome h;
  h.nodes.resize(2);
  h.nodes[0].function = inp;
  h.nodes[1] = Node{inv, 1, 1, 200.0, 0, 0, 0, 0};
  h.threshold = 100;
  const Score down = e.setParent(h);
  EXPECT_TRUE(down.inverted);
  EXPECT_NEAR(down.mcc, up.mcc, 0.05);
  EXPECT_EQ(down.fitness, scoreGenome(h, d.train).fitness);
  EXPECT_TRUE(scoreGenome(h, d.train).inverted);
}

TEST(Evaluator, ConfusionAboveMatchesThresholdOutputAtAwkwardThresholds) {
  cv::Mat out(16, 16, CV_32FC1);
  cv::randu(out, 99.0, 101.0);
  out.at<float>(0, 0) = 100.3f;
  cv::Mat mask = cv::Mat::zeros(16, 16, CV_8UC1);
  mask(cv::Rect(0, 0, 8, 8)).setTo(255);
  for (double t : {100.3, static_cast<double>(100.3f), 100.0, 99.5000001, -1.0}) {
    Genome g;
    g.threshold = t;
    const auto a = confusionAbove(out, t, mask);
    const auto b = imaging::confusion(thresholdOutput(g, out), mask);
    EXPECT_TRUE(sameConfusion(a, b)) << t;
  }
  // Rows longer than the vector loop's 127-step lane counts, odd widths (the scalar tail),
  // NaN outputs (never foreground) and mask values other than 255.
  for (const cv::Size size : {cv::Size(2100, 3), cv::Size(37, 5), cv::Size(5, 9)}) {
    cv::Mat o(size, CV_32FC1), m(size, CV_8UC1);
    cv::randu(o, 0.0, 10.0);
    cv::randu(m, 0, 3);
    m.setTo(255, m == 2);
    for (int i = 0; i < o.cols; i += 3) o.at<float>(o.rows - 1, i) = std::nanf("");
    Genome g;
    g.threshold = 4.2;
    EXPECT_TRUE(sameConfusion(confusionAbove(o, g.threshold, m),
                              imaging::confusion(thresholdOutput(g, o), m)))
        << size;
  }
}

// ---- evolution ------------------------------------------------------------------------------

TEST(Evolution, CreateChecksParams) {
  EvolveParams p = smallParams();
  p.islands = 0;
  auto e = Evolution::create(p, dataset(1, 0));
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("islands"), std::string::npos);
  p = smallParams();
  p.functions = {"frobnicate"};
  EXPECT_EQ(Evolution::create(p, dataset(1, 0)).message(), "unknown function 'frobnicate'");
  EXPECT_EQ(Evolution::create(smallParams(), Dataset{}).message(), "the dataset has no training image");
}

TEST(Evolution, IdenticalForAnyThreadCount) {
  const Dataset d = dataset(2, 1, 21, {32, 24});
  EvolveParams p = smallParams();
  p.threads = 1;
  auto a = Evolution::create(p, d);
  p.threads = 3;
  auto b = Evolution::create(p, d);
  ASSERT_TRUE(a.ok() && b.ok());
  const RunLog la = runFor(**a, 3);
  const RunLog lb = runFor(**b, 3);
  ASSERT_EQ(la.epochs.size(), 3u);
  EXPECT_EQ(la.epochs, lb.epochs);
  EXPECT_EQ(la.summary.best, lb.summary.best);
  EXPECT_EQ(la.summary.train.fitness, lb.summary.train.fitness);
  EXPECT_EQ(la.summary.stopReason, "cancelled");
  // Each epoch has syncInterval rows per island; evaluations are the computed offspring only,
  // skipped ones are counted apart, and the rows' running count agrees with both.
  EXPECT_EQ(la.raw[0].stats.size(), static_cast<size_t>(p.islands * p.syncInterval));
  EXPECT_EQ(la.raw[2].evaluations + la.raw[2].skipped, 3 * p.islands * p.offspring * p.syncInterval);
  EXPECT_GT(la.raw[2].skipped, 0);
  // (the count after a generation sums that generation of every island in island order)
  std::vector<IslandStat> rows;
  for (const Epoch& e : la.raw) rows.insert(rows.end(), e.stats.begin(), e.stats.end());
  std::sort(rows.begin(), rows.end(), [](const IslandStat& x, const IslandStat& y) {
    return x.generation != y.generation ? x.generation < y.generation : x.island < y.island;
  });
  std::int64_t computed = 0;
  for (const IslandStat& s : rows) {
    computed += p.offspring - s.skipped;
    EXPECT_EQ(s.evaluations, computed);
  }
  EXPECT_EQ(computed, la.raw[2].evaluations);
  EXPECT_EQ(la.raw[2].generation, 3 * p.syncInterval);
  ASSERT_FALSE(la.raw[0].bests.empty());
  for (const Epoch& e : la.raw)
    for (const IslandStat& s : e.stats) EXPECT_LE(s.bestFitness, s.meanFitness + 1e-12);
}

TEST(Evolution, ResumeContinuesExactly) {
  const Dataset d = dataset(2, 1, 31, {32, 24});
  EvolveParams p = smallParams();
  p.threads = 2;
  auto whole = Evolution::create(p, d);
  ASSERT_TRUE(whole.ok());
  const RunLog full = runFor(**whole, 6);
  ASSERT_EQ(full.epochs.size(), 6u);

  auto first = Evolution::create(p, d);
  ASSERT_TRUE(first.ok());
  const RunLog head = runFor(**first, 3);
  ASSERT_EQ(head.epochs.size(), 3u);
  auto resumed = Evolution::resume(head.checkpoints.back(), d);
  ASSERT_TRUE(resumed.ok()) << resumed.message();
  const RunLog tail = runFor(**resumed, 3);
  ASSERT_EQ(tail.epochs.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(head.epochs[static_cast<size_t>(i)], full.epochs[static_cast<size_t>(i)]);
    EXPECT_EQ(tail.epochs[static_cast<size_t>(i)], full.epochs[static_cast<size_t>(i + 3)]) << i;
  }
  EXPECT_EQ(tail.summary.best, full.summary.best);
  EXPECT_EQ(tail.summary.evaluations, full.summary.evaluations);
  EXPECT_EQ(tail.summary.skipped, full.summary.skipped);
  EXPECT_EQ(tail.summary.validation.fitness, full.summary.validation.fitness);
}

TEST(Evolution, ResumeRefusesBadCheckpoints) {
  const Dataset d = dataset(2, 1, 31, {32, 24});
  EXPECT_EQ(Evolution::resume("{nope", d).message(), "checkpoint JSON does not parse");
  EXPECT_EQ(Evolution::resume(R"({"format":"other"})", d).message(),
            "checkpoint JSON is not a handeye-cgp-checkpoint");
  auto e = Evolution::create(smallParams(), d);
  ASSERT_TRUE(e.ok());
  const RunLog log = runFor(**e, 1);
  ASSERT_EQ(log.checkpoints.size(), 1u);
  const auto other = dataset(3, 1, 31, {32, 24});
  EXPECT_NE(Evolution::resume(log.checkpoints[0], other).message().find("not on this dataset"),
            std::string::npos);
  nlohmann::json j = nlohmann::json::parse(log.checkpoints[0]);
  j["islands"][1]["rng"] = "garbage";
  EXPECT_EQ(Evolution::resume(j.dump(), d).message(), "checkpoint island 1 has a malformed random state");
}

// Skipped offspring are never counted as evaluations: max evaluations stops on computed ones.
TEST(Evolution, MaxEvaluationsStopsWithinOneEpoch) {
  EvolveParams p = smallParams();
  p.islands = 2;
  p.maxEvaluations = 100;  // at most 80 per epoch
  auto e = Evolution::create(p, dataset(1, 0, 41, {32, 24}));
  ASSERT_TRUE(e.ok());
  int epochs = 0;
  std::vector<std::int64_t> counts;
  auto s = (*e)->run([&](const Epoch& ep) {
    counts.push_back(ep.evaluations);
    return ++epochs < 100;
  });
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->stopReason, "max evaluations");
  EXPECT_GE(s->evaluations, 100);
  ASSERT_GE(counts.size(), 2u);
  EXPECT_LT(counts[counts.size() - 2], 100);  // the first epoch to reach it stops the run
  EXPECT_GT(s->skipped, 0);
  // Every offspring is either computed or skipped, never both.
  EXPECT_EQ(s->evaluations + s->skipped, std::int64_t(epochs) * p.islands * p.offspring * p.syncInterval);
}

TEST(Evolution, MaxSecondsStopsAtAnEpochBoundary) {
  EvolveParams p = smallParams();
  p.maxSeconds = 1e-6;  // already over after the first epoch
  auto e = Evolution::create(p, dataset(1, 0, 45, {32, 24}));
  ASSERT_TRUE(e.ok());
  auto s = (*e)->run(nullptr);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->stopReason, "max seconds");
  EXPECT_EQ(s->generations, p.syncInterval);
  EXPECT_GE(s->seconds, p.maxSeconds);
}

TEST(Evolution, CancelFlagStopsAfterTheEpoch) {
  std::atomic<bool> cancel{true};
  auto e = Evolution::create(smallParams(), dataset(1, 0, 43, {32, 24}));
  ASSERT_TRUE(e.ok());
  auto s = (*e)->run(nullptr, &cancel);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->stopReason, "cancelled");
  EXPECT_EQ(s->generations, smallParams().syncInterval);
}

// A bright square on a dark texture: evolution must find it quickly and stop on the target.
TEST(Evolution, SolvesEasyTaskAndStopsOnTargetFitness) {
  EvolveParams p;
  p.islands = 4;
  p.nodes = 20;
  p.seed = 7;
  p.threads = 2;
  p.targetFitness = 0.05;
  p.maxEvaluations = 8000;
  auto e = Evolution::create(p, dataset(3, 1, 51));
  ASSERT_TRUE(e.ok());
  auto s = (*e)->run(nullptr);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->stopReason, "target fitness");
  EXPECT_GT(s->train.mcc, 0.95);
  EXPECT_LE(s->train.fitness, 0.05);
  EXPECT_EQ(s->best.inverted, s->train.inverted);
  // The best genome, scored plainly, gives the reported fitness.
  const Dataset d = dataset(3, 1, 51);
  EXPECT_EQ(scoreGenome(s->best, d.train).fitness, s->train.fitness);
  EXPECT_EQ(scoreGenome(s->best, d.validation).fitness, s->validation.fitness);
}

TEST(Evolution, ValidationNeverAffectsSelection) {
  const Dataset a = dataset(2, 1, 61, {32, 24});
  Dataset b = a;
  b.validation = dataset(1, 2, 999, {32, 24}).validation;
  EvolveParams p = smallParams();
  auto ea = Evolution::create(p, a);
  auto eb = Evolution::create(p, b);
  ASSERT_TRUE(ea.ok() && eb.ok());
  const RunLog la = runFor(**ea, 3);
  const RunLog lb = runFor(**eb, 3);
  EXPECT_EQ(la.epochs, lb.epochs);
  EXPECT_EQ(la.summary.best, lb.summary.best);
  EXPECT_NE(la.summary.validation.confusion.tp + la.summary.validation.confusion.fn,
            lb.summary.validation.confusion.tp + lb.summary.validation.confusion.fn);
}

// ---- engine 2: threshold from the output, island models ---------------------------------------

namespace {
// An output whose background lies in [lo, lo + gap * span) and foreground above, on a mask.
void rangedOutput(double lo, double span, cv::Mat& out, cv::Mat& mask, int seed) {
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  out.create(30, 40, CV_32FC1);
  mask = cv::Mat::zeros(30, 40, CV_8UC1);
  mask(cv::Rect(5, 5, 12, 10)).setTo(255);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const bool fg = mask.at<std::uint8_t>(y, x) != 0;
      out.at<float>(y, x) = static_cast<float>(lo + span * (fg ? rng.uniform(0.62, 1.0) : rng.uniform(0.0, 0.58)));
    }
}
}  // namespace

TEST(Threshold, FollowsTheOutputRange) {
  for (auto [lo, span] : {std::pair{0.0, 255.0}, {1000.0, 1000.0}, {-0.004, 0.01}, {-3e6, 1e6}}) {
    cv::Mat out, mask;
    rangedOutput(lo, span, out, mask, 3);
    const double t = bestThreshold({&out}, {&mask});
    // Inside the output's own range, near the middle of the gap between the classes.
    double maxBg = -1e300, minFg = 1e300;
    for (int i = 0; i < int(out.total()); ++i)
      (mask.data[i] ? minFg : maxBg) =
          mask.data[i] ? std::min(minFg, double(out.at<float>(i))) : std::max(maxBg, double(out.at<float>(i)));
    EXPECT_GE(t, maxBg) << lo;
    EXPECT_LT(t, minFg) << lo;
    EXPECT_NEAR(t, 0.5 * (maxBg + minFg), 0.25 * (minFg - maxBg)) << lo;
    EXPECT_EQ(static_cast<double>(static_cast<float>(t)), t);
    const Score s = scoreConfusion(confusionAbove(out, t, mask));
    EXPECT_EQ(s.mcc, 1.0) << lo;
  }
  // An outlier far above does not coarsen the cut; inverted classes are cut as well.
  cv::Mat out, mask;
  rangedOutput(0.0, 1.0, out, mask, 4);
  out.at<float>(29, 39) = 1e7f;
  cv::Mat neg = -out;
  // (the outlier is a background pixel: one false positive is the best cut can do)
  EXPECT_GT(scoreConfusion(confusionAbove(out, bestThreshold({&out}, {&mask}), mask)).mcc, 0.99);
  const Score inv = scoreConfusion(confusionAbove(neg, bestThreshold({&neg}, {&mask}), mask));
  EXPECT_TRUE(inv.inverted);
  EXPECT_GT(inv.mcc, 0.99);
  cv::Mat flat(4, 4, CV_32FC1, cv::Scalar(7.0f)), m4 = cv::Mat::zeros(4, 4, CV_8UC1);
  EXPECT_EQ(bestThreshold({&flat}, {&m4}), 7.0);
}

// The search's confusion is the exact count of `output > threshold`, over several outputs with
// negative values, -0, +-inf and NaN, and reset() forgets everything added before.
TEST(Threshold, SearchCountsItsCutExactly) {
  cv::RNG rng(17);
  ThresholdSearch search;
  for (int trial = 0; trial < 30; ++trial) {
    search.reset();
    std::vector<cv::Mat> outs, masks;
    const double scale = std::pow(10.0, rng.uniform(-4.0, 6.0));
    const double offset = rng.uniform(-2.0, 2.0) * scale;
    for (int k = 0; k < 3; ++k) {
      cv::Mat out(24, 31, CV_32FC1), mask = cv::Mat::zeros(24, 31, CV_8UC1);
      for (int i = 0; i < int(out.total()); ++i) {
        const bool fg = rng.uniform(0.0, 1.0) < 0.2;
        mask.data[i] = fg ? 255 : 0;
        float v = static_cast<float>(offset + scale * (rng.gaussian(1.0) + (fg ? 1.5 : 0.0)));
        const int odd = rng.uniform(0, 200);
        if (odd == 0) v = std::numeric_limits<float>::quiet_NaN();
        if (odd == 1) v = -0.0f;
        if (odd == 2) v = 0.0f;
        if (odd == 3) v = std::numeric_limits<float>::infinity();
        if (odd == 4) v = -std::numeric_limits<float>::infinity();
        out.at<float>(i) = v;
      }
      outs.push_back(out);
      masks.push_back(mask);
    }
    for (size_t k = 0; k < outs.size(); ++k) search.add(outs[k], masks[k]);
    const ThresholdSearch::Best best = search.best();
    EXPECT_EQ(static_cast<double>(static_cast<float>(best.threshold)), best.threshold);
    imaging::Confusion exact;
    for (size_t k = 0; k < outs.size(); ++k) exact += confusionAbove(outs[k], best.threshold, masks[k]);
    EXPECT_TRUE(sameConfusion(exact, best.confusion)) << trial;
    // Separable classes in every trial: the cut is far better than chance and not the trivial one.
    EXPECT_GT(scoreConfusion(exact).mcc, 0.4) << trial;
    // No other cut among the output values scores a higher |MCC| than one bin's width allows.
    double bestOther = 0;
    for (int probe = 0; probe < 40; ++probe) {
      const double t = offset + scale * rng.uniform(-2.0, 3.5);
      imaging::Confusion c;
      for (size_t k = 0; k < outs.size(); ++k) c += confusionAbove(outs[k], t, masks[k]);
      bestOther = std::max(bestOther, scoreConfusion(c).mcc);
    }
    EXPECT_GE(scoreConfusion(exact).mcc, bestOther - 0.01) << trial;
  }
  // After reset a constant output is cut at its own value, nothing foreground.
  search.reset();
  cv::Mat flat(5, 6, CV_32FC1, cv::Scalar(-3.5f)), none = cv::Mat::zeros(5, 6, CV_8UC1);
  search.add(flat, none);
  EXPECT_EQ(search.best().threshold, -3.5);
  EXPECT_EQ(search.best().confusion.tn, 30);
}

// add() reads rows four pixels at a time and the rest one by one: the same pixels laid out as one
// column (every pixel on the scalar path) give the same cut, confusion and bound, also for rows
// that hold only NaN, only an infinity among NaN, only -0, or extremes beside NaN.
TEST(Threshold, VectorAndScalarPathsAgree) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  cv::RNG rng(23);
  std::vector<std::vector<float>> rows = {
      {nan, nan, nan, nan, nan, nan, nan, nan},
      {nan, inf, nan, nan, nan, nan, nan, nan},
      {nan, nan, -inf, nan, nan, nan, nan, nan},
      {-0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f},
      {3.0f, nan, -7.5f, 1e30f, -1e30f, 0.0f, -0.0f, 2.0f},
      {inf, -inf, nan, 5.0f, 5.0f, 5.0f, 4.0f, 6.0f},
  };
  for (int r = 0; r < 6; ++r) {
    std::vector<float> row(8);
    for (float& v : row) v = static_cast<float>(rng.gaussian(10.0));
    rows.push_back(row);
  }
  int checked = 0;
  ThresholdSearch vector, scalar;  // reused: reset() must forget the previous case
  for (size_t first = 0; first < rows.size(); ++first)
    for (size_t count : {size_t{1}, size_t{2}, size_t{6}}) {
      if (first + count > rows.size()) continue;
      cv::Mat out(static_cast<int>(count), 8, CV_32FC1), mask(static_cast<int>(count), 8, CV_8UC1);
      for (size_t i = 0; i < count; ++i)
        for (int x = 0; x < 8; ++x) {
          out.at<float>(static_cast<int>(i), x) = rows[first + i][static_cast<size_t>(x)];
          mask.at<std::uint8_t>(static_cast<int>(i), x) = (x + static_cast<int>(i)) % 3 == 0 ? 255 : 0;
        }
      vector.reset();
      scalar.reset();
      vector.add(out, mask);
      scalar.add(out.reshape(1, static_cast<int>(out.total())), mask.reshape(1, static_cast<int>(mask.total())));
      SCOPED_TRACE(::testing::Message() << "rows " << first << " + " << count);
      const ThresholdSearch::Best a = vector.best(), b = scalar.best();
      EXPECT_TRUE(a.threshold == b.threshold || (std::isnan(a.threshold) && std::isnan(b.threshold)))
          << a.threshold << " " << b.threshold;
      EXPECT_TRUE(sameConfusion(a.confusion, b.confusion));
      for (std::int64_t rest : {0, 10, 1000})
        EXPECT_EQ(vector.fitnessBound(rest, 3 * rest), scalar.fitnessBound(rest, 3 * rest));
      ++checked;
    }
  EXPECT_GT(checked, 25);
}

// A binary output (threshold, canny, morphology of one: two values in long runs) lands whole
// rows in one bin: every pixel counts once whatever its lane, in rows whose width is no multiple
// of the lanes, and reset forgets every lane.
TEST(Threshold, BinaryOutputsCountEveryPixelOnce) {
  ThresholdSearch search;
  for (int cols : {1, 2, 3, 5, 13, 64}) {
    search.reset();
    cv::Mat out(11, cols, CV_32FC1), mask(11, cols, CV_8UC1);
    std::int64_t fgHigh = 0, high = 0, fg = 0;
    for (int i = 0; i < int(out.total()); ++i) {
      const bool on = (i * 7) % 5 < 3;       // runs of 255 and of 0
      const bool isFg = on != (i % 6 == 0);  // the mask, with every sixth pixel wrong
      out.at<float>(i) = on ? 255.0f : 0.0f;
      mask.data[i] = isFg ? 255 : 0;
      high += on;
      fg += isFg;
      fgHigh += on && isFg;
    }
    search.add(out, mask);
    const ThresholdSearch::Best best = search.best();
    EXPECT_GE(best.threshold, 0.0) << cols;
    EXPECT_LT(best.threshold, 255.0) << cols;
    EXPECT_EQ(best.confusion.tp, fgHigh) << cols;
    EXPECT_EQ(best.confusion.fp, high - fgHigh) << cols;
    EXPECT_EQ(best.confusion.fn, fg - fgHigh) << cols;
    EXPECT_EQ(best.confusion.tn, std::int64_t(out.total()) - high - (fg - fgHigh)) << cols;
  }
}

// Classes separated by a wide gap of empty bins (many empty pages, on both sides of zero): the cut
// is the middle of the gap in key order (the widest margin), as the search documents.
TEST(Threshold, AWideGapIsCutInItsMiddle) {
  auto key = [](float v) {
    const std::uint32_t b = std::bit_cast<std::uint32_t>(v + 0.0f);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
  };
  auto value = [](std::uint32_t k) {
    return std::bit_cast<float>((k & 0x80000000u) ? (k & ~0x80000000u) : ~k);
  };
  for (const auto& [bgHigh, fgLow] : std::vector<std::pair<float, float>>{{-500.0f, 3e-3f}, {1.0f, 1000.0f},
                                                                          {-2e4f, -1.5f}}) {
    cv::Mat out(20, 20, CV_32FC1), mask = cv::Mat::zeros(20, 20, CV_8UC1);
    for (int i = 0; i < 400; ++i) {
      const bool fg = i % 3 == 0;
      mask.data[i] = fg ? 255 : 0;
      out.at<float>(i) = fg ? fgLow * (fgLow > 0 ? 1.0f + 0.001f * float(i % 7) : 1.0f - 0.001f * float(i % 7))
                            : bgHigh * (bgHigh > 0 ? 1.0f - 0.001f * float(i % 5) : 1.0f + 0.001f * float(i % 5));
    }
    ThresholdSearch search;
    search.add(out, mask);
    const ThresholdSearch::Best best = search.best();
    const double t = best.threshold;
    EXPECT_GT(t, bgHigh);
    EXPECT_LT(t, fgLow);
    EXPECT_EQ(scoreConfusion(best.confusion).mcc, 1.0);
    // Bins are 2^14 keys: the gap runs from the bin after the background's top to the
    // foreground's bottom bin; the cut is at the middle key of those bins' starts.
    const std::uint64_t low = (std::uint64_t{key(bgHigh) >> 14} + 1) << 14;
    const std::uint64_t high = std::uint64_t{key(fgLow) >> 14} << 14;
    const float expected = std::nextafter(value(static_cast<std::uint32_t>(low + (high - low) / 2)),
                                          -std::numeric_limits<float>::infinity());
    EXPECT_EQ(t, static_cast<double>(expected)) << bgHigh << " " << fgLow;
  }
}

// With the automatic threshold the evaluator writes the chosen threshold into the genome, and
// that genome scored plainly (runFilter + thresholdOutput) gives the same confusion.
TEST(Threshold, EvaluatorScoresTheWrittenThresholdExactly) {
  const Dataset d = dataset(2, 0, 71, {32, 24});
  EvolveParams p;
  p.nodes = 20;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  EvaluatorOptions options;
  options.autoThreshold = true;
  Evaluator e(d.train, options);
  Evaluator gene(d.train);
  Rng rng(5);
  int better = 0;
  for (int k = 0; k < 40; ++k) {
    Genome g = randomGenome(*spec, rng);
    const Score s = e.setParent(g);
    const Genome& chosen = e.parentGenome();
    EXPECT_EQ(chosen.threshold, s.threshold);
    Genome plain = chosen;
    const Score ref = scoreGenome(plain, d.train);
    EXPECT_TRUE(sameConfusion(ref.confusion, s.confusion)) << k;
    EXPECT_EQ(ref.fitness, s.fitness);
    if (s.fitness < gene.setParent(g).fitness) ++better;
    EXPECT_LE(s.fitness, gene.setParent(g).fitness + 1e-9) << k;
  }
  EXPECT_GT(better, 10);
}

namespace {
std::vector<double> islandFitness(const std::string& checkpoint) {
  std::vector<double> f;
  const nlohmann::json j = nlohmann::json::parse(checkpoint);
  for (const auto& is : j.at("islands")) f.push_back(is.at("fitness").get<double>());
  return f;
}
}  // namespace

// Screening is exact: with it on or off a run makes the same selections, so the same parents,
// bests and evaluation counts (with the gene threshold and with the automatic one).
TEST(Evolution, ScreeningLeavesTheRunUnchanged) {
  const Dataset d = dataset(4, 1, 91, {32, 24});
  for (const char* threshold : {"gene", "auto"}) {
    EvolveParams p = smallParams();
    p.threshold = threshold;
    p.screening = "exact";
    auto on = Evolution::create(p, d);
    p.screening = "off";
    auto off = Evolution::create(p, d);
    ASSERT_TRUE(on.ok() && off.ok());
    const RunLog a = runFor(**on, 6), b = runFor(**off, 6);
    ASSERT_EQ(a.raw.size(), b.raw.size());
    for (size_t k = 0; k < a.raw.size(); ++k) {
      EXPECT_EQ(a.raw[k].evaluations, b.raw[k].evaluations) << threshold;
      EXPECT_EQ(a.raw[k].skipped, b.raw[k].skipped) << threshold;
      EXPECT_EQ(islandFitness(a.raw[k].checkpointJson), islandFitness(b.raw[k].checkpointJson)) << threshold;
    }
    EXPECT_EQ(a.summary.best, b.summary.best) << threshold;
    EXPECT_EQ(a.summary.train.fitness, b.summary.train.fitness) << threshold;
    EXPECT_EQ(a.summary.validation.fitness, b.summary.validation.fitness) << threshold;
  }
}

TEST(Evolution, FinalBestIndexRule) {
  EXPECT_EQ(finalBestIndex({}, true), 0u);
  EXPECT_EQ(finalBestIndex({0.3, 0.7, 0.5}, false), 2u);
  EXPECT_EQ(finalBestIndex({0.3, 0.7, 0.5}, true), 1u);
  EXPECT_EQ(finalBestIndex({0.3, 0.7, 0.7, 0.2}, true), 2u);  // ties go to the later
  EXPECT_EQ(finalBestIndex({0.0, 0.0, 0.0}, true), 2u);       // no validation: the last
}

// The final filter follows the selection setting: "train" is the last new best, "validation"
// the new best with the highest validation MCC (what finalBestIndex finds in the stored bests);
// both runs are the same search.
TEST(Evolution, SelectionPicksTheFinalFilter) {
  int differing = 0;
  EvolveParams p = smallParams();
  p.threshold = "gene";  // slower to solve: several new bests per run
  for (int seed = 0; seed < 8; ++seed) {
    Dataset d = dataset(3, 3, 97 + seed, {32, 24});
    // Validation masks shifted off their objects: validation disagrees with training progress,
    // so the best validation MCC is not always the last new best's.
    for (Sample& v : d.validation) {
      const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 4, 0, 1, 3);
      cv::warpAffine(v.mask, v.mask, shift, v.mask.size(), cv::INTER_NEAREST);
    }
    p.seed = 40 + static_cast<std::uint64_t>(seed);
    p.selection = "train";
    auto byTrain = Evolution::create(p, d);
    p.selection = "validation";
    auto byValidation = Evolution::create(p, d);
    ASSERT_TRUE(byTrain.ok() && byValidation.ok());
    const RunLog t = runFor(**byTrain, 12), v = runFor(**byValidation, 12);
    std::vector<NewBest> bests;
    for (const Epoch& ep : v.raw) bests.insert(bests.end(), ep.bests.begin(), ep.bests.end());
    ASSERT_FALSE(bests.empty());
    std::vector<double> mccs;
    for (const NewBest& b : bests) mccs.push_back(b.validation.mcc);
    EXPECT_EQ(t.summary.best, bests.back().genome);
    const std::size_t k = finalBestIndex(mccs, true);
    const NewBest& chosen = bests[k];
    EXPECT_EQ(v.summary.best, chosen.genome);
    EXPECT_EQ(v.summary.validation.mcc, chosen.validation.mcc);
    EXPECT_EQ(v.summary.train.fitness, chosen.train.fitness);
    EXPECT_GE(v.summary.validation.mcc, t.summary.validation.mcc);
    differing += k + 1 < bests.size() ? 1 : 0;
  }
  EXPECT_GT(differing, 0);  // some run's validation choice is not its last new best
  // Stored settings keep the choice; settings stored before it existed read as "train".
  auto back = paramsFromJson(toJson(p));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->selection, "validation");
  EXPECT_EQ(storedWithout(p, "selection").selection, "train");
}

TEST(Evolution, IslandModelsMigrateAsTheirOptionSays) {
  const Dataset d = dataset(2, 0, 81, {32, 24});
  // A margin no fitness difference can exceed: islands never adopt, so all stay distinct.
  EvolveParams p = smallParams();
  p.migration = "ring";
  p.migrationMargin = 1.0;
  auto isolated = Evolution::create(p, d);
  ASSERT_TRUE(isolated.ok());
  const RunLog li = runFor(**isolated, 4);
  ASSERT_EQ(li.raw.size(), 4u);
  for (const Epoch& ep : li.raw) EXPECT_EQ(ep.distinctParents, p.islands);
  // Paper: every worse island adopts the shared best at once.
  p.migration = "best-to-all";
  p.migrationMargin = 0.0;
  auto all = Evolution::create(p, d);
  ASSERT_TRUE(all.ok());
  RunLog la = runFor(**all, 4);
  for (const Epoch& ep : la.raw) {
    const std::vector<double> f = islandFitness(ep.checkpointJson);
    for (double x : f) EXPECT_EQ(x, f[0]);
  }
  // Ring: after the synchronisation, island i is no worse than island i-1 was before it.
  p.migration = "ring";
  auto ring = Evolution::create(p, d);
  ASSERT_TRUE(ring.ok());
  RunLog lr = runFor(**ring, 4);
  int moreDistinct = 0;
  for (size_t k = 0; k < lr.raw.size(); ++k) {
    const Epoch& ep = lr.raw[k];
    std::vector<double> before(static_cast<size_t>(p.islands));
    for (const IslandStat& s : ep.stats) before[static_cast<size_t>(s.island)] = s.bestFitness;
    const std::vector<double> after = islandFitness(ep.checkpointJson);
    for (int i = 0; i < p.islands; ++i)
      EXPECT_LE(after[static_cast<size_t>(i)], before[static_cast<size_t>((i + p.islands - 1) % p.islands)]);
    // distinctParents counts the distinct parents the checkpoint holds.
    const nlohmann::json j = nlohmann::json::parse(ep.checkpointJson);
    std::vector<std::string> parents;
    for (const auto& is : j.at("islands")) {
      const std::string g = is.at("parent").dump();
      if (std::find(parents.begin(), parents.end(), g) == parents.end()) parents.push_back(g);
    }
    EXPECT_EQ(ep.distinctParents, static_cast<int>(parents.size()));
    moreDistinct += ep.distinctParents > 1;
  }
  EXPECT_GT(moreDistinct, 0);
}

// A run of 4 epochs gives the same epochs and final filter on 1 and 3 threads, and a run
// resumed from its epoch-2 checkpoint equals it; returns that checkpoint.
std::string expectReproducibleAndResumable(EvolveParams p, const Dataset& d) {
  p.threads = 1;
  auto a = Evolution::create(p, d);
  p.threads = 3;
  auto b = Evolution::create(p, d);
  EXPECT_TRUE(a.ok() && b.ok());
  if (!a.ok() || !b.ok()) return {};
  const RunLog la = runFor(**a, 4), lb = runFor(**b, 4);
  EXPECT_EQ(la.epochs, lb.epochs);
  EXPECT_EQ(la.summary.best, lb.summary.best);
  auto first = Evolution::create(p, d);
  EXPECT_TRUE(first.ok());
  if (!first.ok()) return {};
  const RunLog head = runFor(**first, 2);
  auto resumed = Evolution::resume(head.checkpoints.back(), d);
  EXPECT_TRUE(resumed.ok()) << resumed.message();
  if (!resumed.ok()) return {};
  const RunLog tail = runFor(**resumed, 2);
  EXPECT_EQ(tail.epochs[1], la.epochs[3]);
  EXPECT_EQ(tail.summary.best, la.summary.best);
  EXPECT_EQ(tail.summary.validation.fitness, la.summary.validation.fitness);
  return head.checkpoints.back();
}

TEST(Evolution, PaperSettingsStayReproducibleAndResumable) {
  const Dataset d = dataset(2, 1, 91, {32, 24});
  EvolveParams p = smallParams();
  p.threshold = "gene";
  p.mutation = "point";
  p.p0RedrawRate = 0.0;
  p.migration = "best-to-all";
  EXPECT_FALSE(expectReproducibleAndResumable(p, d).empty());
}

TEST(Evolution, ChecksTheSearchSettings) {
  EvolveParams p = smallParams();
  p.migration = "everywhere";
  EXPECT_EQ(Evolution::create(p, dataset(1, 0)).message(),
            "migration 'everywhere' is not one of ring, best-to-worst, best-to-all");
  p = smallParams();
  p.threshold = "otsu";
  EXPECT_EQ(Evolution::create(p, dataset(1, 0)).message(), "threshold 'otsu' is not one of auto, gene");
  p = smallParams();
  p.p0RedrawRate = 2;
  EXPECT_NE(Evolution::create(p, dataset(1, 0)).message().find("p0RedrawRate"), std::string::npos);
}

// ---- the settings table -----------------------------------------------------------------------

TEST(Settings, OneDescriptionDrivesTextChecksAndJson) {
  const EvolveParams defaults;
  const nlohmann::json stored = nlohmann::json::parse(toJson(defaults));
  for (const Setting& st : settings()) {
    EXPECT_EQ(findSetting(st.key), &st);
    EXPECT_EQ(findSetting(st.option), &st);
    EXPECT_TRUE(stored.contains(st.key)) << st.key;  // the stored JSON has every setting
    EvolveParams p;
    ASSERT_TRUE(setSetting(p, st, settingText(defaults, st)).ok()) << st.key;
    EXPECT_EQ(toJson(p), toJson(defaults)) << st.key;  // text round trip
    EXPECT_NE(std::string(st.help), "");
    if (st.isChoice()) {
      for (const char* c : st.choices) EXPECT_TRUE(setSetting(p, st, c).ok()) << c;
      EXPECT_NE(setSetting(p, st, "nonsense").message().find("is not one of"), std::string::npos);
    } else {
      EXPECT_NE(setSetting(p, st, "1e400").message(), "") << st.key;
      const std::string tooBig = st.max > 1e18       ? std::string("40000000000000000000")
                                 : st.isInteger() ? std::to_string(static_cast<long long>(st.max) + 1)
                                                  : std::to_string(st.max * 2 + 2);
      EXPECT_NE(setSetting(p, st, tooBig).message().find("is outside"), std::string::npos) << st.key;
    }
  }
  EvolveParams p;
  EXPECT_EQ(setSetting(p, *findSetting("islands"), "0").message(), "--islands '0' is outside [1, 1024]");
  EXPECT_EQ(setSetting(p, *findSetting("seed"), "abc").message(), "--seed 'abc' is not an integer");
  EXPECT_EQ(setSetting(p, *findSetting("mutation-rate"), "x").message(), "--mutation-rate 'x' is not a number");
  ASSERT_TRUE(setSetting(p, *findSetting("seed"), "18446744073709551615").ok());
  EXPECT_EQ(p.seed, 18446744073709551615ull);  // integers are parsed as integers, not doubles
  ASSERT_TRUE(setSetting(p, *findSetting("migration-margin"), "0.05").ok());
  EXPECT_EQ(p.migrationMargin, 0.05);
  p.islands = 0;
  EXPECT_EQ(checkSettings(p).message(), "islands = 0 is outside [1, 1024]");
}

// The vote of the members' own masks, pixel by pixel: foreground where more than half say so.
cv::Mat memberVote(const std::vector<Genome>& members, const std::array<cv::Mat, kInputCount>& inputs) {
  cv::Mat count = cv::Mat::zeros(inputs[0].size(), CV_32S);
  for (const Genome& g : members) {
    const cv::Mat mask = thresholdOutput(g, runFilter(g, inputs));
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) count.at<int>(y, x) += mask.at<unsigned char>(y, x) ? 1 : 0;
  }
  cv::Mat vote(count.size(), CV_8UC1);
  for (int y = 0; y < vote.rows; ++y)
    for (int x = 0; x < vote.cols; ++x)
      vote.at<unsigned char>(y, x) = 2 * count.at<int>(y, x) > static_cast<int>(members.size()) ? 255 : 0;
  return vote;
}

// The ensemble genome gives exactly the members' majority vote: random members of every size,
// input-selection nodes (whose pointer must not cross members), an output that is an input,
// inverted members, and thresholds that are not floats (halfway between two float outputs).
TEST(Ensemble, VoteGenomeIsTheMembersMajorityBitForBit) {
  const Dataset d = dataset(3, 0, 9, {32, 24});
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  const int inp = cgprt::findFunction("INP"), skip = cgprt::findFunction("SKIP");
  Rng rng(77);
  int mixed = 0, notMember = 0, halfway = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int k = 1 + trial % 5;
    std::vector<Genome> members;
    for (int m = 0; m < k; ++m) {
      Genome g = randomGenome(*spec, rng);
      if (trial % 7 == 3 && m == 0) {  // the output is an input-selection node
        g.nodes.back().function = skip;
        g.nodes.back().p1 = 3;
      }
      if (trial % 4 == 1) g.nodes[0].function = inp;  // moves the pointer when active
      const cv::Mat out = runFilter(g, d.train[0].inputs);
      // A cut inside the output's range: halfway between a pixel's value and the float below.
      const float v = out.at<float>(rng.uniformInt(0, out.rows - 1), rng.uniformInt(0, out.cols - 1));
      const float below = std::nextafter(v, -std::numeric_limits<float>::infinity());
      g.threshold = rng.uniformInt(0, 1) ? (double(v) + double(below)) / 2 : double(v);
      halfway += static_cast<float>(g.threshold) != g.threshold;
      g.inverted = rng.uniformInt(0, 1) == 1;
      members.push_back(g);
    }
    auto e = voteGenome(members);
    ASSERT_TRUE(e.ok()) << e.message();
    EXPECT_TRUE(selectedInputs(*e) == std::vector<int>(e->nodes.size(), -1)) << "no input-selection node is left";
    EXPECT_EQ(activeNodes(*e).size(), e->nodes.size()) << "only active nodes are copied";
    for (const Sample& s : d.train) {
      const cv::Mat expected = memberVote(members, s.inputs);
      const cv::Mat got = thresholdOutput(*e, runFilter(*e, s.inputs));
      ASSERT_TRUE(identical(got, expected)) << "trial " << trial << " (" << k << " members)";
      const int fg = cv::countNonZero(expected);
      mixed += fg > 0 && fg < expected.rows * expected.cols;
      if (k > 1) notMember += !identical(expected, thresholdOutput(members[0], runFilter(members[0], s.inputs)));
    }
  }
  EXPECT_GT(mixed, 60);      // most votes have both classes: the comparison can fail
  EXPECT_GT(notMember, 20);  // and the vote is not just the first member's mask
  EXPECT_GT(halfway, 10);    // thresholds that a float cannot hold were exercised
}

TEST(Ensemble, VoteGenomeErrors) {
  EXPECT_EQ(voteGenome({}).message(), "an ensemble needs at least one member");
  Genome bad;
  bad.nodes.resize(2);
  bad.nodes[1].con0 = 0;
  EXPECT_EQ(voteGenome({Genome{}, bad}).message(), "ensemble member 1: the genome has no nodes");
  Genome ok;
  ok.nodes.resize(1);
  EXPECT_EQ(voteGenome({ok, bad}).message(), "ensemble member 2: node 1: con0 = 0 is outside [1, 9]");
}

// Groups of islands evolve apart (migration never crosses a group), each keeps its own new
// bests and validation choice, and the final filter is the vote of the groups' choices.
TEST(Ensemble, GroupsEvolveApartAndTheirFinalFiltersVote) {
  Dataset d = dataset(3, 2, 61, {32, 24});
  EvolveParams p = smallParams();
  p.islands = 6;
  p.ensemble = 3;
  p.migration = "best-to-all";  // with one group every island would hold the same parent
  p.threshold = "gene";         // slower to solve: several new bests per group
  auto e = Evolution::create(p, d);
  ASSERT_TRUE(e.ok()) << e.message();
  const RunLog log = runFor(**e, 8);
  int groupsDiffer = 0;
  for (const Epoch& ep : log.raw) {
    const std::vector<double> f = islandFitness(ep.checkpointJson);
    ASSERT_EQ(f.size(), 6u);
    for (int g = 0; g < 3; ++g) EXPECT_EQ(f[size_t(2 * g)], f[size_t(2 * g + 1)]) << "within a group: best-to-all";
    groupsDiffer += f[0] != f[2] || f[2] != f[4];
    EXPECT_EQ(nlohmann::json::parse(ep.checkpointJson).at("groups").size(), 3u);
  }
  EXPECT_GT(groupsDiffer, 0) << "no island adopts another group's parent";
  // Each group's own new bests: better each time, and its choice by validation MCC.
  std::vector<std::vector<NewBest>> byGroup(3);
  for (const Epoch& ep : log.raw)
    for (const NewBest& b : ep.bests) {
      ASSERT_GE(b.island, 0);
      ASSERT_LT(b.island, 6);
      auto& rows = byGroup[size_t(b.island / 2)];
      if (!rows.empty()) EXPECT_LT(b.train.fitness, rows.back().train.fitness);
      rows.push_back(b);
    }
  std::vector<Genome> members;
  for (const auto& rows : byGroup) {
    ASSERT_FALSE(rows.empty());
    std::vector<double> mccs;
    for (const NewBest& b : rows) mccs.push_back(b.validation.mcc);
    members.push_back(rows[finalBestIndex(mccs, true)].genome);
  }
  auto vote = voteGenome(members);
  ASSERT_TRUE(vote.ok());
  const Summary& s = log.summary;
  ASSERT_EQ(s.finalRows.size(), 1u);
  EXPECT_EQ(s.finalRows[0].island, kEnsembleIsland);
  EXPECT_EQ(s.finalRows[0].genome, s.best);
  Genome expected = *vote;
  expected.inverted = s.best.inverted;
  EXPECT_EQ(s.best, expected);
  EXPECT_EQ(scoreGenome(s.best, d.train).fitness, s.train.fitness);
  EXPECT_EQ(scoreGenome(s.best, d.validation).fitness, s.validation.fitness);
  // One group: no vote, the final filter is one of its new bests.
  p.ensemble = 1;
  auto single = Evolution::create(p, d);
  ASSERT_TRUE(single.ok());
  const RunLog one = runFor(**single, 3);
  EXPECT_TRUE(one.summary.finalRows.empty());
  EXPECT_TRUE(nlohmann::json::parse(one.checkpoints.back()).contains("best"));
}

TEST(Ensemble, ReproducibleForAnyThreadCountAndResumesExactly) {
  const Dataset d = dataset(2, 1, 63, {32, 24});
  EvolveParams p = smallParams();
  p.islands = 5;  // groups of 2, 2 and 1 island
  p.ensemble = 3;
  const std::string checkpoint = expectReproducibleAndResumable(p, d);
  ASSERT_FALSE(checkpoint.empty());
  // A checkpoint whose group list does not match its params is refused.
  nlohmann::json bad = nlohmann::json::parse(checkpoint);
  bad.at("groups").erase(0);
  EXPECT_EQ(Evolution::resume(bad.dump(), d).message(), "checkpoint has 2 groups but its params say 3");
}

TEST(Ensemble, SettingsAndTheStoredRowRule) {
  EvolveParams p = smallParams();
  p.islands = 2;
  p.ensemble = 3;
  EXPECT_EQ(groupCount(p), 2);  // at most one group per island
  {
    auto two = Evolution::create(p, dataset(2, 1));
    ASSERT_TRUE(two.ok()) << two.message();
    const RunLog log = runFor(**two, 1);
    EXPECT_EQ(nlohmann::json::parse(log.checkpoints.back()).at("groups").size(), 2u);
    ASSERT_EQ(log.summary.finalRows.size(), 1u);  // two groups vote (both must agree)
  }
  {
    p.islands = 1;  // one island: one group, no vote; its checkpoint resumes
    auto one = Evolution::create(p, dataset(2, 1));
    ASSERT_TRUE(one.ok()) << one.message();
    const RunLog log = runFor(**one, 1);
    EXPECT_TRUE(log.summary.finalRows.empty());
    auto resumed = Evolution::resume(log.checkpoints.back(), dataset(2, 1));
    EXPECT_TRUE(resumed.ok()) << resumed.message();
  }
  p.islands = 12;
  EXPECT_EQ(groupCount(p), 3);
  p.ensemble = 1;
  EXPECT_EQ(groupCount(p), 1);
  p.ensemble = 0;
  EXPECT_EQ(Evolution::create(p, dataset(1, 0)).message(), "ensemble = 0 is outside [1, 64]");
  // Settings stored before the setting existed had one group.
  EXPECT_EQ(storedWithout(EvolveParams{}, "ensemble").ensemble, 1);
  // The final row: the last vote when there is one, else the new-best rule.
  EXPECT_EQ(finalRowIndex({0.3, 0.9, 0.5}, {0, 1, kEnsembleIsland}, true), 2u);
  EXPECT_EQ(finalRowIndex({0.3, 0.9, 0.5, 0.95, 0.4}, {0, kEnsembleIsland, 1, 2, kEnsembleIsland}, true), 4u);
  EXPECT_EQ(finalRowIndex({0.3, 0.9, 0.5}, {0, 1, 2}, true), 1u);
  // New bests after the last final row (resumed since, then killed): the new-best rule over
  // the new bests, whatever the stale final row's validation MCC.
  EXPECT_EQ(finalRowIndex({0.3, 0.99, 0.5, 0.95, 0.4}, {0, kEnsembleIsland, 1, 2, 0}, true), 3u);
  EXPECT_EQ(finalRowIndex({0.3, 0.99, 0.5, 0.95, 0.4}, {0, kEnsembleIsland, 1, 2, 0}, false), 4u);
  EXPECT_EQ(finalRowIndex({0.99}, {kEnsembleIsland}, true), 0u);
  EXPECT_EQ(finalRowIndex({}, {}, true), 0u);
  EXPECT_EQ(finalRowIndex({0.3, 0.9, 0.5}, {0, 1, 2}, false), 2u);
  EvolveParams q;
  q.selection = "validation";
  EXPECT_EQ(finalRowIndexOfRun({0.3, 0.9, 0.5}, {0, 1, 2}, toJson(q)), 1u);
  q.selection = "train";
  EXPECT_EQ(finalRowIndexOfRun({0.3, 0.9, 0.5}, {0, 1, 2}, toJson(q)), 2u);
  EXPECT_EQ(finalRowIndexOfRun({0.3, 0.9, 0.5}, {0, 1, 2}, "not json"), 2u);
}

// With several groups the target fitness is the vote's: a run stops at the first epoch whose
// vote reaches it, and the stored vote is then at most the target.
TEST(Ensemble, TargetFitnessIsTheVotes) {
  const Dataset d = dataset(2, 1, 67, {32, 24});
  EvolveParams p = smallParams();
  p.islands = 6;
  p.ensemble = 3;
  p.maxEvaluations = 20000;
  int stoppedByTarget = 0;
  for (double target : {1.0, 0.5, 0.3}) {
    p.targetFitness = target;
    auto e = Evolution::create(p, d);
    ASSERT_TRUE(e.ok());
    int epochs = 0;
    auto s = (*e)->run([&](const Epoch&) { return ++epochs < 100; });
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(s->finalRows.size(), 1u);
    if (s->stopReason == "target fitness") {
      ++stoppedByTarget;
      EXPECT_LE(s->train.fitness, target);
    } else {
      EXPECT_GT(s->train.fitness, target) << s->stopReason;
    }
    if (target == 1.0) EXPECT_EQ(epochs, 1);  // any vote reaches 1
  }
  EXPECT_GE(stoppedByTarget, 2);
}

// --group-data folds: the labelled images, training then validation, cut into one contiguous
// fold per group; each group validates on its fold and trains on the rest.
TEST(Ensemble, FoldsSplitTheLabelledImages) {
  const Dataset d = dataset(5, 2, 71, {32, 24});
  EvolveParams p = smallParams();
  p.islands = 6;
  p.ensemble = 3;
  p.groupData = "folds";
  auto groups = groupDatasets(p, d);
  ASSERT_TRUE(groups.ok()) << groups.message();
  ASSERT_EQ(groups->size(), 3u);
  auto names = [](const std::vector<Sample>& v) {
    std::string s;
    for (const Sample& x : v) s += x.name + " ";
    return s;
  };
  EXPECT_EQ(names((*groups)[0].validation), "t0 t1 t2 ");
  EXPECT_EQ(names((*groups)[0].train), "t3 t4 v0 v1 ");
  EXPECT_EQ(names((*groups)[1].validation), "t3 t4 ");
  EXPECT_EQ(names((*groups)[1].train), "t0 t1 t2 v0 v1 ");
  EXPECT_EQ(names((*groups)[2].validation), "v0 v1 ");
  EXPECT_EQ(names((*groups)[2].train), "t0 t1 t2 t3 t4 ");
  // The planes are the dataset's own (shared, not copied).
  EXPECT_EQ((*groups)[2].train[0].inputs[0].data, d.train[0].inputs[0].data);
  // Shared, or one group: every group gets the dataset as it is.
  p.groupData = "shared";
  auto shared = groupDatasets(p, d);
  ASSERT_TRUE(shared.ok());
  ASSERT_EQ(shared->size(), 3u);
  EXPECT_EQ(names((*shared)[1].train), "t0 t1 t2 t3 t4 ");
  EXPECT_EQ(names((*shared)[1].validation), "v0 v1 ");
  p.groupData = "folds";
  p.ensemble = 1;
  auto one = groupDatasets(p, d);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(names((*one)[0].validation), "v0 v1 ");
  // Errors name what is missing.
  p.ensemble = 3;
  EXPECT_EQ(Evolution::create(p, dataset(1, 1)).message(),
            "--group-data folds needs a fold per group: 3 groups but 2 labelled images (label more, "
            "lower --ensemble, or use --group-data shared)");
  Dataset blank = dataset(3, 0, 72, {32, 24});
  for (size_t k = 1; k < 3; ++k) blank.train[k].mask.setTo(0);  // foreground only in t0
  EXPECT_EQ(Evolution::create(p, blank).message(),
            "--group-data folds: group 0 would train on images with no foreground (its fold holds "
            "'t0'); label more images or use --group-data shared");
  // Stored settings without it read as shared.
  EXPECT_EQ(storedWithout(EvolveParams{}, "groupData").groupData, "shared");
  p.groupData = "cross";
  EXPECT_EQ(Evolution::create(p, d).message(), "groupData 'cross' is not one of shared, folds");
}

// Each group's new bests are scored on its own fold; the vote is trained on every labelled
// image, and its validation is out of fold: each member on the fold it never trained on.
TEST(Ensemble, FoldsTrainEachGroupOnItsOwnImagesAndValidateOutOfFold) {
  const Dataset d = dataset(4, 2, 73, {32, 24});
  EvolveParams p = smallParams();
  p.islands = 6;
  p.ensemble = 3;
  p.groupData = "folds";
  p.threshold = "gene";  // several new bests per group
  auto groups = groupDatasets(p, d);
  ASSERT_TRUE(groups.ok());
  auto e = Evolution::create(p, d);
  ASSERT_TRUE(e.ok()) << e.message();
  const RunLog log = runFor(**e, 6);
  std::vector<std::vector<NewBest>> byGroup(3);
  for (const Epoch& ep : log.raw)
    for (const NewBest& b : ep.bests) {
      ASSERT_GE(b.island, 0);
      const size_t g = size_t(b.island / 2);
      const Dataset& own = (*groups)[g];
      EXPECT_EQ(scoreGenome(b.genome, own.train).fitness, b.train.fitness);
      EXPECT_TRUE(sameConfusion(scoreGenome(b.genome, own.validation).confusion, b.validation.confusion));
      byGroup[g].push_back(b);
    }
  std::vector<Genome> members;
  imaging::Confusion oof;
  for (const auto& rows : byGroup) {
    ASSERT_FALSE(rows.empty());
    std::vector<double> mccs;
    for (const NewBest& b : rows) mccs.push_back(b.validation.mcc);
    const NewBest& chosen = rows[finalBestIndex(mccs, true)];
    members.push_back(chosen.genome);
    oof += chosen.validation.confusion;
  }
  const Summary& s = log.summary;
  ASSERT_EQ(s.finalRows.size(), 1u);
  auto vote = voteGenome(members);
  ASSERT_TRUE(vote.ok());
  Genome expected = *vote;
  expected.inverted = s.best.inverted;
  EXPECT_EQ(s.best, expected);
  std::vector<Sample> all = d.train;
  all.insert(all.end(), d.validation.begin(), d.validation.end());
  EXPECT_EQ(scoreGenome(s.best, all).fitness, s.train.fitness);
  EXPECT_TRUE(sameConfusion(s.validation.confusion, scoreConfusion(oof).confusion));
  EXPECT_EQ(s.validation.mcc, scoreConfusion(oof).mcc);
  EXPECT_NE(s.validation.mcc, scoreGenome(s.best, d.validation).mcc) << "not the vote on images it trained on";
  // The shared split gives other runs: the groups see other images.
  p.groupData = "shared";
  auto sharedRun = Evolution::create(p, d);
  ASSERT_TRUE(sharedRun.ok());
  EXPECT_NE(runFor(**sharedRun, 6).epochs, log.epochs);
  // Reproducible over threads, resumes exactly.
  p.groupData = "folds";
  EXPECT_FALSE(expectReproducibleAndResumable(p, d).empty());
}

// ---- The object filter of the final filter ------------------------------------------------------

namespace {

// Bright 6 x 6 squares (the parts) and bright 18 x 2 bars of the very same colour (not parts)
// on a dark texture: no pixel filter tells them apart, their shapes do.
LabelledImage squaresAndBars(const std::string& name, int seed, bool validation = false) {
  cv::RNG rng(static_cast<std::uint64_t>(seed) * 104729u + 7u);
  const cv::Size size(48, 36);
  LabelledImage li;
  li.name = name;
  li.validation = validation;
  li.image = cv::Mat(size, CV_8UC3);
  rng.fill(li.image, cv::RNG::UNIFORM, cv::Scalar::all(20), cv::Scalar::all(90));
  li.mask = cv::Mat::zeros(size, CV_8UC1);
  for (int k = 0; k < 2; ++k) {  // squares in the top half, one per side
    const cv::Rect r(rng.uniform(0, 16) + 24 * k, rng.uniform(0, 10), 6, 6);
    li.image(r).setTo(cv::Scalar(225, 230, 235));
    li.mask(r).setTo(255);
  }
  for (int k = 0; k < 2; ++k)  // bars in the bottom half, as wide as the squares
    li.image(cv::Rect(rng.uniform(0, 6) + 24 * k, 22 + rng.uniform(0, 8), 18, 6)).setTo(cv::Scalar(225, 230, 235));
  return li;
}

Dataset squaresAndBarsDataset() {
  std::vector<LabelledImage> images;
  for (int i = 0; i < 4; ++i) images.push_back(squaresAndBars("t" + std::to_string(i), 10 + i));
  for (int i = 0; i < 2; ++i) images.push_back(squaresAndBars("v" + std::to_string(i), 50 + i, true));
  auto d = makeDataset(images);
  EXPECT_TRUE(d.ok()) << d.message();
  return d.value();
}

}  // namespace

// The learner keeps the components the truth supports: bars (elongated) and a block (large)
// among true squares are dropped, each bound halfway between the kept and the dropped values.
TEST(Objects, LearnerDropsTheComponentsTheTruthLacks) {
  cv::Mat truth = cv::Mat::zeros(60, 80, CV_8UC1);
  for (int k = 0; k < 3; ++k) truth(cv::Rect(5 + 20 * k, 5, 6, 6)).setTo(255);
  cv::Mat predicted = truth.clone();
  predicted(cv::Rect(5, 20, 24, 2)).setTo(255);   // a bar: area 48, elongation 12
  predicted(cv::Rect(40, 20, 30, 30)).setTo(255);  // a block: area 900, elongation 1
  ObjectLearner learner;
  learner.add(predicted, truth);
  EXPECT_EQ(learner.components(), 5u);
  const ObjectFit fit = learner.learn(0.0);
  ASSERT_TRUE(fit.bounds.active());
  EXPECT_LT(imaging::mcc(fit.before), 0.5);
  EXPECT_EQ(fit.after.fp, 0);
  EXPECT_EQ(fit.after.fn, 0);
  cv::Mat kept = predicted.clone();
  cgprt::keepObjects(kept, fit.bounds);
  EXPECT_EQ(cv::countNonZero(kept != truth), 0);
  // Margins: a square a little larger or smaller than the labelled ones is still kept.
  EXPECT_TRUE(fit.bounds.keeps({40.0, 6.0, 1.0}));
  EXPECT_TRUE(fit.bounds.keeps({30.0, 6.0, 1.0}));
  EXPECT_FALSE(fit.bounds.keeps({900.0, 30.0, 1.0}));
  EXPECT_FALSE(fit.bounds.keeps({48.0, 2.0, 12.0}));
  // Nothing to gain: exact masks, or no component at all, leave the filter inactive (no margin).
  ObjectLearner exact;
  exact.add(truth, truth);
  EXPECT_FALSE(exact.learn(0.0).bounds.active());
  ObjectLearner blank;
  blank.add(cv::Mat::zeros(60, 80, CV_8UC1), truth);
  const ObjectFit none = blank.learn(2.0);
  EXPECT_FALSE(none.bounds.active());
  EXPECT_EQ(none.before.fn, cv::countNonZero(truth));
  EXPECT_EQ(describeObjects(none.bounds), "every component");
  cgprt::ObjectBounds b;
  b.minArea = 31.5;
  b.minWidth = 2.5;
  b.maxWidth = 14;
  b.maxElongation = 1.97;
  EXPECT_EQ(describeObjects(b), "area >= 31.5, width 2.5-14, elongation <= 1.97");
  cgprt::ObjectBounds large;
  large.maxArea = 3129.5;
  EXPECT_EQ(describeObjects(large), "area <= 3130");
}

// With a margin, the sides the training images leave open close a factor beyond the objects
// kept: exact masks of 6x6 squares (area 36, width 6, elongation 1) drop nothing of their own
// but give area 9-144 (the factor squared), width 3-12 and elongation <= 2.
TEST(Objects, MarginsCloseTheSidesTheTrainingImagesLeaveOpen) {
  cv::Mat truth = cv::Mat::zeros(60, 80, CV_8UC1);
  for (int k = 0; k < 3; ++k) truth(cv::Rect(5 + 20 * k, 5, 6, 6)).setTo(255);
  ObjectLearner exact;
  exact.add(truth, truth);
  const ObjectFit fit = exact.learn(2.0);
  ASSERT_TRUE(fit.bounds.active());
  EXPECT_TRUE(sameConfusion(fit.before, fit.after));
  cgprt::ObjectShape square;
  {
    cv::Mat labels;
    const auto shapes = cgprt::objectShapes(truth, labels);
    ASSERT_EQ(shapes.size(), 3u);
    square = shapes[0];
  }
  EXPECT_DOUBLE_EQ(fit.bounds.minArea, square.area / 4.0);
  EXPECT_DOUBLE_EQ(fit.bounds.maxArea, square.area * 4.0);
  EXPECT_DOUBLE_EQ(fit.bounds.minWidth, square.width / 2.0);
  EXPECT_DOUBLE_EQ(fit.bounds.maxWidth, square.width * 2.0);
  EXPECT_EQ(fit.bounds.minElongation, 0.0) << "below 1 it would drop nothing";
  EXPECT_DOUBLE_EQ(fit.bounds.maxElongation, square.elongation * 2.0);
  // On a new image: a square twice as large is kept, a block and a thin bar are not.
  cv::Mat next = cv::Mat::zeros(60, 80, CV_8UC1);
  next(cv::Rect(2, 2, 12, 12)).setTo(255);    // area 144: kept
  next(cv::Rect(30, 2, 30, 30)).setTo(255);   // area 900, width 30: dropped
  next(cv::Rect(2, 40, 40, 2)).setTo(255);    // width 2, elongation 20: dropped
  cv::Mat kept = next.clone();
  cgprt::keepObjects(kept, fit.bounds);
  EXPECT_EQ(cv::countNonZero(kept), 144);
  EXPECT_EQ(cv::countNonZero(kept(cv::Rect(2, 2, 12, 12))), 144);

  // A margin is not set where it would lower the training MCC: a large true block among the
  // squares is "mostly object" too, so the range spans it and it stays.
  cv::Mat truth2 = truth.clone();
  truth2(cv::Rect(30, 25, 40, 30)).setTo(255);
  ObjectLearner withBlock;
  withBlock.add(truth2, truth2);
  const ObjectFit fit2 = withBlock.learn(2.0);
  EXPECT_TRUE(sameConfusion(fit2.before, fit2.after));
  EXPECT_EQ(fit2.after.fn, 0);
  EXPECT_GE(fit2.bounds.maxArea, 1200.0 * 4.0);
  EXPECT_DOUBLE_EQ(fit2.bounds.minWidth, square.width / 2.0);
  // A component that is less than half object does not widen the range, and a margin that
  // would drop it (and its object pixels) is refused: the training MCC never falls.
  cv::Mat predicted = truth.clone(), truth3 = truth.clone();
  predicted(cv::Rect(30, 25, 40, 30)).setTo(255);
  truth3(cv::Rect(30, 25, 19, 30)).setTo(255);  // 570 of its 1,200 pixels are object
  ObjectLearner half;
  half.add(predicted, truth3);
  const ObjectFit fit3 = half.learn(2.0);
  EXPECT_TRUE(sameConfusion(fit3.before, fit3.after));
  EXPECT_EQ(fit3.bounds.maxArea, cgprt::ObjectBounds::kNone);
  EXPECT_EQ(fit3.bounds.maxWidth, cgprt::ObjectBounds::kNone);
  EXPECT_DOUBLE_EQ(fit3.bounds.minArea, square.area / 4.0) << "the margins that cost nothing stay";
}

// The growth: masks that stop a pixel short of their objects' edges grow by one; masks a pixel
// too large shrink by one; exact masks stay; the counts match the masks' own confusion.
TEST(Objects, GrowthCorrectsMasksThatStopShortOfTheEdges) {
  cv::Mat truth = cv::Mat::zeros(60, 80, CV_8UC1);
  cv::circle(truth, {20, 20}, 8, cv::Scalar(255), cv::FILLED);
  cv::circle(truth, {55, 35}, 11, cv::Scalar(255), cv::FILLED);
  const cv::Mat cross = cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3));
  cv::Mat small, large;
  cv::erode(truth, small, cross);
  cv::dilate(truth, large, cross);
  auto chosen = [&](const cv::Mat& predicted, int maxGrow) {
    ObjectLearner learner;
    learner.add(predicted, truth);
    GrowthLearner growth(learner.learn(0.0).bounds, maxGrow);
    growth.add(predicted, truth);
    return growth.choose(learner.learn(0.0));
  };
  const ObjectFit up = chosen(small, 2);
  EXPECT_EQ(up.bounds.grow, 1);
  EXPECT_EQ(up.after.fp + up.after.fn, 0) << "an eroded disc dilated by the same cross is the disc";
  EXPECT_GT(up.before.fn, 0);
  const ObjectFit down = chosen(large, 2);
  EXPECT_EQ(down.bounds.grow, -1);
  EXPECT_EQ(down.after.fp + down.after.fn, 0);
  EXPECT_EQ(chosen(truth, 2).bounds.grow, 0);
  EXPECT_FALSE(chosen(truth, 2).bounds.active());
  EXPECT_EQ(chosen(small, 0).bounds.grow, 0) << "no candidates but 0";
  // Two pixels short: the growth of two wins over one.
  cv::Mat smaller;
  cv::erode(truth, smaller, cross, cv::Point(-1, -1), 2);
  EXPECT_EQ(chosen(smaller, 2).bounds.grow, 2);
  EXPECT_EQ(chosen(smaller, 1).bounds.grow, 1);
  // keepObjects applies the growth after the bounds; the learner's counts are those masks'.
  cgprt::ObjectBounds b = up.bounds;
  cv::Mat applied = small.clone();
  cgprt::keepObjects(applied, b);
  EXPECT_TRUE(sameConfusion(imaging::confusion(applied, truth), up.after));
  EXPECT_EQ(describeObjects(b), "any shape, grown by 1 pixel");
  b.minArea = 31.5;
  b.grow = -2;
  EXPECT_EQ(describeObjects(b), "area >= 31.5, shrunk by 2 pixels");
  // Erosion does not eat from the image border (outside counts as foreground).
  cv::Mat full(10, 10, CV_8UC1, cv::Scalar(255));
  cgprt::growMask(full, -1);
  EXPECT_EQ(cv::countNonZero(full), 100);
}

// "shape" changes nothing in the search; it learns the final filter's object filter on the
// training images, stores it as the run's last row, and scores it on its filtered masks.
TEST(Objects, FinalFilterKeepsTheShapesItsTrainingImagesSupport) {
  const Dataset d = squaresAndBarsDataset();
  EvolveParams p = smallParams();
  auto off = Evolution::create(p, d);
  ASSERT_TRUE(off.ok()) << off.message();
  const RunLog plain = runFor(**off, 1);
  p.objects = "shape";
  auto on = Evolution::create(p, d);
  ASSERT_TRUE(on.ok()) << on.message();
  const RunLog shaped = runFor(**on, 1);
  EXPECT_EQ(plain.epochs, shaped.epochs) << "the object filter changed the search";
  EXPECT_TRUE(plain.summary.finalRows.empty());
  ASSERT_EQ(shaped.summary.finalRows.size(), 1u);
  const NewBest& row = shaped.summary.finalRows[0];
  EXPECT_EQ(row.island, kEnsembleIsland);
  EXPECT_EQ(row.genome, shaped.summary.best);
  ASSERT_TRUE(row.genome.objects.active());
  Genome without = row.genome;
  without.objects = {};
  EXPECT_EQ(without, plain.summary.best);
  // Its scores are those of its filtered masks, higher on both sets (the same bars are dropped).
  const Score train = scoreMasks(row.genome, d.train), validation = scoreMasks(row.genome, d.validation);
  EXPECT_EQ(row.train.mcc, train.mcc);
  EXPECT_EQ(row.validation.mcc, validation.mcc);
  EXPECT_TRUE(sameConfusion(shaped.summary.train.confusion, train.confusion));
  EXPECT_GT(train.mcc, plain.summary.train.mcc);
  EXPECT_GT(validation.mcc, plain.summary.validation.mcc);
  EXPECT_EQ(learnObjects(plain.summary.best, d.train, p.objectMargin, p.objectGrowth).bounds, row.genome.objects);
  // The same final filter, object filter included, on 1 and 3 threads and after a resume.
  EXPECT_FALSE(expectReproducibleAndResumable(p, d).empty());
  // Stored settings without the setting read as the paper's "off".
  EXPECT_EQ(nlohmann::json::parse(toJson(p)).at("objects"), "shape");
  EXPECT_EQ(storedWithout(p, "objects").objects, "off");
  // ... and without the margin as none (their bounds were only those that raised the MCC).
  EXPECT_EQ(p.objectMargin, 2.0);
  EXPECT_EQ(storedWithout(p, "objectMargin").objectMargin, 0.0);
  EXPECT_EQ(p.objectGrowth, 2);
  EXPECT_EQ(storedWithout(p, "objectGrowth").objectGrowth, 0);
  p.objectMargin = 0.5;
  EXPECT_EQ(Evolution::create(p, d).message(), "objectMargin 0.5 is below 1 (0 = no margin)");
  p.objectMargin = 2.0;
  p.objects = "blobs";
  EXPECT_EQ(Evolution::create(p, d).message(), "objects 'blobs' is not one of shape, off");
}

// With several groups the vote gets the filter (the members vote as they are); with folds it
// does not (its out-of-fold validation would score images the filter was learnt on).
TEST(Objects, TheVoteGetsItsOwnFilterButNotOnFolds) {
  const Dataset d = squaresAndBarsDataset();
  EvolveParams p = smallParams();
  p.islands = 6;
  p.ensemble = 3;
  p.objects = "shape";
  auto e = Evolution::create(p, d);
  ASSERT_TRUE(e.ok()) << e.message();
  const RunLog log = runFor(**e, 3);
  ASSERT_EQ(log.summary.finalRows.size(), 1u);
  const Genome& vote = log.summary.finalRows[0].genome;
  EXPECT_TRUE(vote.objects.active());
  Genome plainVote = vote;
  plainVote.objects = {};
  EXPECT_EQ(learnObjects(plainVote, d.train, p.objectMargin, p.objectGrowth).bounds, vote.objects);
  EXPECT_EQ(log.summary.finalRows[0].validation.mcc, scoreMasks(vote, d.validation).mcc);
  // A vote cannot hold its members' own filters.
  EXPECT_EQ(voteGenome({vote}).message(), "member 0 has an object filter, which a vote cannot hold");
  p.groupData = "folds";
  auto f = Evolution::create(p, d);
  ASSERT_TRUE(f.ok()) << f.message();
  const RunLog folds = runFor(**f, 3);
  ASSERT_EQ(folds.summary.finalRows.size(), 1u);
  EXPECT_FALSE(folds.summary.finalRows[0].genome.objects.active());
}

// ---- subsets of the training images (EvolveParams::subset) ---------------------------------

// Islands search each epoch on a few of the training images, but every new best, and every
// parent the islands compare at synchronisation, is scored on all of them; the subsets come from
// the seed alone, so the run is the same for any thread count and resumes exactly.
TEST(Subsets, SearchOnFewImagesScoresBestsOnAll) {
  const Dataset d = dataset(6, 1, 91, {32, 24});
  EvolveParams p = smallParams();
  p.subset = 2;
  EXPECT_FALSE(expectReproducibleAndResumable(p, d).empty());
  auto e = Evolution::create(p, d);
  ASSERT_TRUE(e.ok()) << e.message();
  const RunLog log = runFor(**e, 5);
  int bests = 0;
  for (const Epoch& ep : log.raw)
    for (const NewBest& b : ep.bests) {
      Evaluator all(d.train);  // the gene threshold: the one the run wrote into the genome
      EXPECT_EQ(all.setParent(b.genome).fitness, b.train.fitness) << "generation " << b.generation;
      ++bests;
    }
  EXPECT_GT(bests, 0);
  Evaluator all(d.train);
  EXPECT_EQ(all.setParent(log.summary.best).fitness, log.summary.train.fitness);
  // The islands' own statistics are on their subsets: the search differs from the full one.
  p.subset = 0;
  auto whole = Evolution::create(p, d);
  ASSERT_TRUE(whole.ok());
  EXPECT_NE(runFor(**whole, 5).epochs, log.epochs);
}

// A subset of at least the training images is the search on all of them, exactly.
TEST(Subsets, AsManyAsTheTrainingImagesIsTheFullSearch) {
  const Dataset d = dataset(3, 1, 91, {32, 24});
  EvolveParams p = smallParams();
  p.subset = 0;
  auto plain = Evolution::create(p, d);
  ASSERT_TRUE(plain.ok());
  const RunLog reference = runFor(**plain, 3);
  for (int subset : {3, 8, 100}) {
    p.subset = subset;
    auto e = Evolution::create(p, d);
    ASSERT_TRUE(e.ok());
    const RunLog log = runFor(**e, 3);
    EXPECT_EQ(log.epochs, reference.epochs) << subset;
    EXPECT_EQ(log.summary.best, reference.summary.best) << subset;
  }
  // Runs stored before the setting existed searched on every image.
  p.subset = 5;
  EXPECT_EQ(storedWithout(p, "subset").subset, 0);
}

// A subset is drawn again while it lacks foreground (or background): with one image of four
// holding the part and subsets of one, every epoch searches on that image, so every island ends
// every epoch with a filter that finds it (on an all-background image every MCC is 0).
TEST(Subsets, DrawsSubsetsThatHoldBothClasses) {
  std::vector<LabelledImage> images;
  for (int i = 0; i < 4; ++i) {
    std::string name = "t";
    name.append(std::to_string(i));
    images.push_back(scene(name, 91 + i, {32, 24}));
    if (i != 2) images.back().mask.setTo(0);
  }
  auto d = makeDataset(images, {}, false);
  ASSERT_TRUE(d.ok()) << d.message();
  EvolveParams p = smallParams();
  p.subset = 1;
  auto e = Evolution::create(p, *d);
  ASSERT_TRUE(e.ok()) << e.message();
  const RunLog log = runFor(**e, 6);
  int rows = 0;
  for (const Epoch& ep : log.raw)
    for (const IslandStat& s : ep.stats)
      if (s.generation == ep.generation) {
        EXPECT_LT(s.bestFitness, 0.9) << "island " << s.island << " generation " << s.generation;
        ++rows;
      }
  EXPECT_EQ(rows, 6 * p.islands);
}

// The draw: k distinct images, ascending; uniform without weights; with weights, each image in
// proportion to its weight (one image weighted 1.1 among three of 0.1, subsets of one: drawn
// 1.1 / 1.4 of the time).
TEST(Subsets, DrawsInProportionToTheWeights) {
  Rng rng(7, 3);
  std::vector<int> counts(4, 0);
  for (int t = 0; t < 4000; ++t) {
    const std::vector<int> s = drawSubset({}, 4, 2, rng);
    ASSERT_EQ(s.size(), 2u);
    EXPECT_LT(s[0], s[1]);
    for (int i : s) ++counts[size_t(i)];
  }
  for (int c : counts) EXPECT_NEAR(c / 8000.0, 0.25, 0.02);
  counts.assign(4, 0);
  for (int t = 0; t < 4000; ++t) ++counts[size_t(drawSubset({0.1, 0.1, 1.1, 0.1}, 0, 1, rng).at(0))];
  EXPECT_NEAR(counts[2] / 4000.0, 1.1 / 1.4, 0.02);
  EXPECT_NEAR(counts[0] / 4000.0, 0.1 / 1.4, 0.02);
  EXPECT_EQ(drawSubset({0.1, 0.1, 1.1, 0.1}, 0, 9, rng), (std::vector<int>{0, 1, 2, 3}));
}

// "hard" weights the draw by the shared best's errors: a different run from "uniform", just as
// reproducible, and its bests still scored on every training image.
TEST(Subsets, HardDrawIsItsOwnReproducibleRun) {
  const Dataset d = dataset(6, 1, 91, {32, 24});
  EvolveParams p = smallParams();
  p.subset = 2;
  p.subsetDraw = "uniform";
  auto u = Evolution::create(p, d);
  p.subsetDraw = "hard";
  EXPECT_FALSE(expectReproducibleAndResumable(p, d).empty());
  auto h = Evolution::create(p, d);
  ASSERT_TRUE(u.ok() && h.ok());
  const RunLog lu = runFor(**u, 5), lh = runFor(**h, 5);
  EXPECT_NE(lu.epochs, lh.epochs);
  Evaluator all(d.train);
  EXPECT_EQ(all.setParent(lh.summary.best).fitness, lh.summary.train.fitness);
}

// An evaluator on other samples of the same size takes over another's node buffers: it
// allocates no new ones while it needs no more, keeps within its budget, and scores exactly as a
// fresh evaluator (what the subset epochs rely on).
TEST(Subsets, EvaluatorsHandOverTheirBuffers) {
  const Dataset d = dataset(6, 0, 61, {32, 24});
  const std::vector<Sample> first(d.train.begin(), d.train.begin() + 3);
  const std::vector<Sample> second(d.train.begin() + 3, d.train.end());
  EvolveParams p;
  p.nodes = 30;
  auto spec = mutationSpec(p);
  EvaluatorOptions screened;
  screened.screen = true;
  screened.autoThreshold = true;
  Rng rng(71);
  Genome parent = randomGenome(*spec, rng);
  Evaluator a(first, screened);
  a.setParent(parent);
  for (int k = 0; k < 40; ++k) a.evaluate(mutate(parent, *spec, rng));
  const std::size_t owned = a.bufferCount();
  ASSERT_GT(owned, 0u);
  std::vector<cv::Mat> buffers = a.releaseBuffers();
  EXPECT_EQ(a.bufferCount(), 0u);
  EXPECT_GE(buffers.size(), owned);
  Evaluator b(second, screened), fresh(second, screened);
  b.takeBuffers(std::move(buffers));
  EXPECT_EQ(b.bufferCount(), owned);
  EXPECT_EQ(b.setParent(parent).fitness, fresh.setParent(parent).fitness);
  for (int k = 0; k < 40; ++k) {
    const Genome child = mutate(parent, *spec, rng);
    const Score x = b.evaluate(child), y = fresh.evaluate(child);
    ASSERT_EQ(x.fitness, y.fitness) << k;
    ASSERT_TRUE(sameConfusion(x.confusion, y.confusion)) << k;
  }
  // A budget smaller than what it is handed: the rest are transient, the pool stays within it.
  screened.memoryLimitBytes = 4 * 32 * 24 * sizeof(float);
  Evaluator c(second, screened);
  c.takeBuffers(b.releaseBuffers());
  EXPECT_EQ(c.bufferCount(), 4u);
  EXPECT_EQ(c.setParent(parent).fitness, fresh.setParent(parent).fitness);
}
