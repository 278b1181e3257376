// Throughput of the CGP-IP evaluator on a fixed workload: the 8 first training images of the
// demo iCub fingertip task (320x240), 50-node genomes, the full function set, and one real 1+4 ES
// trace of kTraceGenerations generations from a fixed seed, recorded once at start-up and then
// replayed (same parents, same offspring, same accept decisions) by each variant:
//   plain       every active node of every offspring computed afresh
//   skip        + offspring whose active genes are unchanged take the parent's fitness
//   skip_reuse  + unchanged active nodes reuse the parent's node images
// on one thread and on all hardware threads (one independent island per thread).
// Counters: items_per_second = evaluations/s (skipped offspring included, as in the engine's
// statistics), node_evals_per_s, evals_per_s_per_thread, speedup (vs. plain in this process),
// and, because the machine may be shared, the same per CPU second of the whole process:
// evals_per_cpu_s (= evaluations/s per busy core) and speedup_cpu.
#include "v1evaluator.h"

#include <handeye/cgp/evaluator.h>
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/threshold.h>
#include <handeye/demo/demo.h>

#include <cgpruntime.h>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <thread>
#include <utility>
#include <vector>

using namespace handeye;
using namespace handeye::cgp;

namespace {

constexpr int kTraceGenerations = 500;  // 4 offspring each: 2000 evaluations
constexpr int kOffspring = 4;
constexpr std::uint64_t kSeed = 2026;

struct Trace {
  Genome initial;
  std::vector<std::array<Genome, kOffspring>> offspring;
};

struct Workload {
  Dataset data;
  Trace trace;
  std::string error;
};

// One generation of the 1+4 ES on `e` (selection exactly as the engine's); returns the child
// that became the parent, -1 when none did.
int step(Evaluator& e, const std::array<Genome, kOffspring>& kids, Genome& parent) {
  double best = 2.0;
  int chosen = -1;
  for (int k = 0; k < kOffspring; ++k) {
    const Score s = e.evaluate(kids[static_cast<size_t>(k)]);
    if (s.fitness <= best) {
      best = s.fitness;
      chosen = k;
      e.keepLast();
    }
  }
  if (chosen < 0 || best > e.parentScore().fitness) return -1;
  e.acceptKept();
  parent = kids[static_cast<size_t>(chosen)];
  return chosen;
}

const Workload& workload() {
  static const Workload w = [] {
    Workload w;
    std::vector<LabelledImage> images;
    for (const demo::DemoImage& d : demo::icubFingertipTask()) {
      if (d.role != project::Role::Train || images.size() == 8) continue;
      images.push_back(LabelledImage{d.name, d.image, d.mask, false});
    }
    auto data = makeDataset(images, {}, false);
    if (!data.ok()) {
      w.error = data.message();
      return w;
    }
    w.data = std::move(data.value());
    EvolveParams params;  // 50 nodes, full function set
    auto spec = mutationSpec(params);
    Rng rng(kSeed);
    Evaluator e(w.data.train);
    Genome parent = randomGenome(*spec, rng);
    w.trace.initial = parent;
    e.setParent(parent);
    for (int g = 0; g < kTraceGenerations; ++g) {
      std::array<Genome, kOffspring> kids;
      for (Genome& k : kids) k = mutate(parent, *spec, rng);
      step(e, kids, parent);
      w.trace.offspring.push_back(std::move(kids));
    }
    std::fprintf(stderr, "trace: %d generations, final fitness %.4f\n", kTraceGenerations,
                 e.parentScore().fitness);
    return w;
  }();
  return w;
}

// Replays the trace once; returns node kernels run.
std::int64_t replay(const Workload& w, EvaluatorOptions opt) {
  Evaluator e(w.data.train, opt);
  Genome parent = w.trace.initial;
  e.setParent(parent);
  const std::int64_t before = e.nodeEvaluations();
  for (const auto& kids : w.trace.offspring) step(e, kids, parent);
  return e.nodeEvaluations() - before;
}

double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::map<int, double>& plainCpuRate() {  // threads -> evaluations per CPU second, plain
  static std::map<int, double> m;
  return m;
}

std::map<int, double>& plainRate() {  // threads -> evaluations/s of the plain evaluator
  static std::map<int, double> m;
  return m;
}

void runVariant(benchmark::State& state, EvaluatorOptions opt, int threads, bool isPlain) {
  const Workload& w = workload();
  if (!w.error.empty()) {
    state.SkipWithError(w.error.c_str());
    return;
  }
  cv::setNumThreads(1);  // as in the engine: parallelism comes from islands only
  const std::int64_t evalsPerReplay = static_cast<std::int64_t>(w.trace.offspring.size()) * kOffspring;
  std::int64_t evals = 0, nodes = 0;
  double seconds = 0, cpu = 0;
  for (auto _ : state) {
    const double c0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::int64_t> n(static_cast<size_t>(threads), 0);
    if (threads == 1) {
      n[0] = replay(w, opt);
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t)
        pool.emplace_back([&, t] { n[static_cast<size_t>(t)] = replay(w, opt); });
      for (std::thread& t : pool) t.join();
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu += processCpuSeconds() - c0;
    for (std::int64_t v : n) nodes += v;
    evals += evalsPerReplay * threads;
  }
  const double rate = evals / seconds;
  state.SetItemsProcessed(evals);
  state.counters["node_evals_per_s"] = benchmark::Counter(static_cast<double>(nodes), benchmark::Counter::kIsRate);
  state.counters["evals_per_s_per_thread"] = rate / threads;
  state.counters["evals_per_cpu_s"] = evals / cpu;
  state.counters["nodes_per_eval"] = static_cast<double>(nodes) / static_cast<double>(evals);
  if (isPlain) {
    plainRate()[threads] = rate;
    plainCpuRate()[threads] = evals / cpu;
  }
  auto it = plainRate().find(threads);
  if (it == plainRate().end()) {
    // Plain was filtered out: measure it once here, outside the timed loop.
    const double c0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    replay(w, EvaluatorOptions{false, false});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    plainCpuRate()[threads] = evalsPerReplay / (processCpuSeconds() - c0);
    it = plainRate().emplace(threads, evalsPerReplay / s * threads).first;
  }
  state.counters["speedup"] = rate / it->second;
  state.counters["speedup_cpu"] = (evals / cpu) / plainCpuRate()[threads];
}

void BM_Plain(benchmark::State& s) { runVariant(s, {false, false}, static_cast<int>(s.range(0)), true); }
void BM_Skip(benchmark::State& s) { runVariant(s, {true, false}, static_cast<int>(s.range(0)), false); }
void BM_SkipReuse(benchmark::State& s) { runVariant(s, {true, true}, static_cast<int>(s.range(0)), false); }

int allThreads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// Each iteration replays the whole trace; one iteration is seconds of work already.
// The automatic threshold's pass over one 320x240 output (a smooth filter response with a few
// NaN-free outliers) and its mask: pixels per second of ThresholdSearch::add.
// Arg 0: a smooth output with noise (every pixel in another bin than its neighbour); arg 1:
// a binary output (threshold, morphology of one, canny: 0 and 255 only), where runs of pixels
// fall in one bin.
void BM_ThresholdAdd(benchmark::State& state) {
  cv::Mat out(240, 320, CV_32FC1), mask(240, 320, CV_8UC1);
  cv::RNG rng(5);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const bool fg = (x / 40 + y / 30) % 5 == 0;
      mask.at<std::uint8_t>(y, x) = fg ? 255 : 0;
      const double v = 60.0 + 40.0 * std::sin(x * 0.05) * std::cos(y * 0.07) + (fg ? 30.0 : 0.0) +
                       rng.gaussian(8.0);
      out.at<float>(y, x) = static_cast<float>(state.range(0) == 0 ? v : (v > 90.0 ? 255.0 : 0.0));
    }
  ThresholdSearch search;
  for (auto _ : state) {
    search.reset();
    search.add(out, mask);
    benchmark::DoNotOptimize(search.fitnessBound(0, 0, 1.0));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(out.total()));
}
BENCHMARK(BM_ThresholdAdd)->ArgName("binary")->Arg(0)->Arg(1);

BENCHMARK(BM_Plain)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_Skip)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_SkipReuse)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

// ---- the real workload: v1 (engine version 1's evaluator) against the engine's evaluator ----
//
// The genomes of a real evolution on the demo fingertip task (its 10 training images, 320x240,
// class icub-fingertips as projects/demo makes it): the engine's run (8 islands, engine 2 defaults,
// fixed seed) to generation kWarmGenerations at start-up, then its largest island parent continues as one
// 1+4 ES island for kRealGenerations generations, recorded (parent, offspring and which child the
// selection took) once on those 10 images and once on 100 (the task from ten demo seeds), from
// the same parent and mutation seed. Each evaluator replays the trace of its image set and is
// checked to reach the recorded decisions on its own (same answers).
// "computed" offspring are those v1 evaluates (a changed active gene); v2 skips more of them
// (neutral gene values) but the rate is counted on the same offspring for both. Rates are per
// CPU second of the process (= per busy core), as the machine may be shared.

// Seed 2 from generation 1000: the issue asks for real genomes of at least 8 active nodes. Engine
// 2's genomes on this task stay small: at generation 1000 the largest island parent has 9 active
// nodes with seed 2, 7 with seed 3, 5 with seed 4 (seed 1: 5 at generation 500, 7 at 2000).
constexpr int kDefaultWarmGenerations = 1000;
constexpr int kRealGenerations = 250;
constexpr std::uint64_t kRealSeed = 2;

// HANDEYE_BENCH_WARM overrides the warm-up generations (the trace starts there; at least 500).
constexpr int kMinWarmGenerations = 500;
int warmGenerations() {
  const char* v = std::getenv("HANDEYE_BENCH_WARM");
  return v != nullptr ? std::max(kMinWarmGenerations, std::atoi(v)) : kDefaultWarmGenerations;
}
const int kWarmGenerations = warmGenerations();

// HANDEYE_BENCH_SEED overrides the seed (to look at other runs); the table names the seed.
std::uint64_t realSeed() {
  const char* v = std::getenv("HANDEYE_BENCH_SEED");
  return v != nullptr ? std::strtoull(v, nullptr, 10) : kRealSeed;
}

struct RealTrace {
  Genome initial;                                  ///< the parent at generation kWarmGenerations
  std::vector<std::array<Genome, kOffspring>> offspring;
  std::vector<int> accepted;                       ///< chosen child per generation, -1 = none
  double medianActive = 0;   ///< active nodes per offspring, median
  double medianKernels = 0;  ///< of them, nodes that run a kernel (not input selection)
  std::int64_t computed = 0;                       ///< offspring v1 does not skip
  double finalFitness = 1.0;
};

struct RealWorkload {
  Dataset ten, hundred;  ///< the demo's 10 training images; 100 images from ten demo seeds
  RealTrace trace, trace100;  ///< recorded on ten / on hundred, from the same parent and seed
  RealTrace traceAuto;        ///< on ten with the automatic threshold (engine 2's default)
  std::string error;
};

// Active nodes (input-selection nodes included, as CGP counts them) and active kernel nodes.
std::pair<int, int> countActive(const Genome& g) {
  Plan plan;
  decode(g, plan);
  int n = 0;
  for (int i : plan.active) n += plan.selected[static_cast<size_t>(i)] < 0 ? 1 : 0;
  return {static_cast<int>(plan.active.size()), n};
}

Result<Dataset> demoDataset(int seeds) {
  std::vector<LabelledImage> images;
  for (int k = 0; k < seeds; ++k)
    for (const demo::DemoImage& d : demo::icubFingertipTask(2 + static_cast<std::uint64_t>(k)))
      if (d.role == project::Role::Train) images.push_back(LabelledImage{d.name, d.image, d.mask, false});
  return makeDataset(images, {}, false);
}

// kRealGenerations generations of one 1+4 ES island from `initial` on `d`'s training images,
// recorded, with the gene threshold (v1's answers) or the automatic one (engine 2's default). The engine's evaluator with exact screening decides (the same run as without
// screening, faster to generate); which offspring v1 computes depends on the genomes only, so a
// v1 evaluator on one image counts them.
RealTrace recordTrace(const Dataset& d, const Genome& initial, const EvolveParams& params,
                      bool autoThreshold) {
  RealTrace t;
  auto spec = mutationSpec(params);
  Rng rng(realSeed(), 1000);
  EvaluatorOptions opt;
  opt.screen = true;
  opt.autoThreshold = autoThreshold;
  Evaluator e(d.train, opt);
  const std::vector<Sample> first(d.train.begin(), d.train.begin() + 1);
  v1::Evaluator counter(first);
  Genome parent = initial;
  t.initial = parent;
  e.setParent(parent);
  counter.setParent(parent);
  std::vector<int> active, activeKernels;
  for (int g = 0; g < kRealGenerations; ++g) {
    std::array<Genome, kOffspring> kids;
    for (Genome& k : kids) k = mutate(parent, *spec, rng);
    for (const Genome& kid : kids) {  // v1's view, against the same parent
      bool skipped = false;
      counter.evaluate(kid, &skipped);
      t.computed += skipped ? 0 : 1;
      const auto [all, kernels] = countActive(kid);
      active.push_back(all);
      activeKernels.push_back(kernels);
    }
    const int accepted = step(e, kids, parent);
    if (accepted >= 0) counter.setParent(parent);
    t.offspring.push_back(kids);
    t.accepted.push_back(accepted);
  }
  std::sort(active.begin(), active.end());
  t.medianActive = active.empty() ? 0 : active[active.size() / 2];
  std::sort(activeKernels.begin(), activeKernels.end());
  t.medianKernels = activeKernels.empty() ? 0 : activeKernels[activeKernels.size() / 2];
  t.finalFitness = e.parentScore().fitness;
  return t;
}

const RealWorkload& realWorkload() {
  static const RealWorkload w = [] {
    RealWorkload w;
    auto ten = demoDataset(1);
    auto hundred = demoDataset(10);
    if (!ten.ok() || !hundred.ok()) {
      w.error = !ten.ok() ? ten.message() : hundred.message();
      return w;
    }
    w.ten = std::move(ten.value());
    w.hundred = std::move(hundred.value());
    // The engine's own run (one group of 8 islands synchronised every 10 generations, on all
    // training images, as the trace was first recorded) to generation kWarmGenerations; its
    // largest island parent then continues as one island.
    EvolveParams params;
    params.islands = 8;
    params.syncInterval = 10;
    params.ensemble = 1;  // one group, all training images per epoch: the run first recorded
    params.subset = 0;
    params.seed = realSeed();
    params.maxEvaluations = 0;
    params.targetFitness = -1.0;
    auto evolution = Evolution::create(params, w.ten);
    if (!evolution.ok()) {
      w.error = evolution.message();
      return w;
    }
    std::string checkpoint;
    auto ran = (*evolution)->run([&](const Epoch& ep) {
      checkpoint = ep.checkpointJson;
      return ep.generation < kWarmGenerations;
    });
    const nlohmann::json cp = nlohmann::json::parse(checkpoint, nullptr, false);
    if (!ran.ok() || cp.is_discarded() || !cp.contains("best")) {
      w.error = "the warm-up run failed: " +
                (!ran.ok() ? ran.message() : cp.is_discarded() ? "unreadable checkpoint" : "no best in the checkpoint");
      return w;
    }
    // The checkpoint stores nodes as [function, c0, c1, p0, p1, p2, gf, go].
    auto parse = [](const nlohmann::json& gj) {
      Genome g;
      g.threshold = gj.at("threshold").get<double>();
      for (const auto& n : gj.at("nodes")) {
        Node node;
        node.function = cgprt::findFunction(n.at(0).get<std::string>());
        node.con0 = n.at(1).get<int>();
        node.con1 = n.at(2).get<int>();
        node.p0 = n.at(3).get<double>();
        node.p1 = n.at(4).get<int>();
        node.p2 = n.at(5).get<int>();
        node.gaborFreq = n.at(6).get<int>();
        node.gaborOrient = n.at(7).get<int>();
        g.nodes.push_back(node);
      }
      return g;
    };
    // Of the islands' parents at that generation, the largest (most active kernel nodes; ties:
    // the lower island): the workload is about the cost of real, grown genomes.
    Genome bestGenome;
    int most = -1;
    for (const auto& island : cp.at("islands")) {
      const Genome g = parse(island.at("parent"));
      const int kernels = countActive(g).second;
      std::fprintf(stderr, "generation %d island parent: %d active nodes, %d kernels, fitness %.4f\n",
                   kWarmGenerations, countActive(g).first, kernels, island.at("fitness").get<double>());
      if (kernels > most) {
        most = kernels;
        bestGenome = g;
      }
    }
    w.trace = recordTrace(w.ten, bestGenome, params, false);
    w.trace100 = recordTrace(w.hundred, bestGenome, params, false);
    w.traceAuto = recordTrace(w.ten, bestGenome, params, true);
    return w;
  }();
  return w;
}

// Replays the recorded decisions on `samples`; returns node kernels run and checks (when
// `check`) that the evaluator's own selection agrees with them.
template <class E>
std::int64_t replayReal(E& e, const RealTrace& t, bool check, std::string& mismatch) {
  e.setParent(t.initial);
  const std::int64_t before = e.nodeEvaluations();
  for (size_t g = 0; g < t.offspring.size(); ++g) {
    double best = 2.0;
    int chosen = -1;
    const int forced = t.accepted[g];
    for (int k = 0; k < kOffspring; ++k) {
      const Score s = e.evaluate(t.offspring[g][static_cast<size_t>(k)]);
      if (s.fitness <= best) {
        best = s.fitness;
        chosen = k;
      }
      if (forced == k) e.keepLast();
    }
    if (check && mismatch.empty()) {
      const bool accept = best <= e.parentScore().fitness;
      if ((accept ? chosen : -1) != forced)
        mismatch = "generation " + std::to_string(g) + " decides differently";
    }
    if (forced >= 0) e.acceptKept();
  }
  return e.nodeEvaluations() - before;
}

struct RealResult {
  double evalsPerCore = 0, nodeEvalsPerCore = 0;
  double memoryMB = 0;
};
std::map<std::string, RealResult>& realResults() {
  static std::map<std::string, RealResult> m;
  return m;
}

double v2MemoryMB(const Evaluator& e) { return double(e.memoryBytes()) / (1024.0 * 1024.0); }
double v1MemoryMB(const v1::Evaluator& e, const Dataset& d) {
  const cv::Size s = d.train.front().mask.size();
  return double(e.bufferCount()) * s.area() * sizeof(float) / (1024.0 * 1024.0);
}

struct Replay {
  double cpu = 0;          // CPU seconds
  std::int64_t nodes = 0;  // node kernels run
  double memoryMB = 0;
};
// One replay of `trace` from a fresh evaluator; a mismatch with the recorded decisions is
// reported in `mismatch`. `engine`: 1 = v1, 2 = v2 (screening, the default budget), 3 = v2 with
// an unlimited budget, 4 = v2 without screening, 5 = v2 as 2 without comparing node images with
// the parent's (EvaluatorOptions::compareOutputs). `automatic`: the automatic threshold (engine
// 2's default, on the 10 images' trace recorded with it) instead of the gene (v1's answers). v1
// cannot give the automatic threshold's answers: on that trace it replays the recorded decisions
// (the same parents and offspring, its own scores), which measures its cost on the same genomes.
Replay replayOnce(const Dataset& d, const RealTrace& trace, int engine, bool automatic,
                  std::string& mismatch) {
  // Each evaluator also checks that its own selection reaches the recorded decisions (same
  // answers), except v1 on the automatic threshold's trace.
  const bool natural = !(engine == 1 && automatic);
  EvaluatorOptions opt;
  opt.screen = engine != 4;
  opt.autoThreshold = automatic;
  opt.memoryLimitBytes = engine == 3 ? 0 : EvolveParams{}.memoryLimit / 8;  // default, 8 islands
  opt.compareOutputs = engine != 5;
  Replay r;
  const double c0 = processCpuSeconds();
  if (engine == 1) {
    v1::Evaluator e(d.train);
    r.nodes = replayReal(e, trace, natural, mismatch);
    r.memoryMB = v1MemoryMB(e, d);
  } else {
    Evaluator e(d.train, opt);
    r.nodes = replayReal(e, trace, natural, mismatch);
    r.memoryMB = v2MemoryMB(e);
  }
  r.cpu = processCpuSeconds() - c0;
  return r;
}

// The recorded workload for a BM_Real* benchmark (OpenCV on one thread, as in the engine), or
// nullptr once `state` is skipped with the recording's error.
const RealWorkload* realWorkloadFor(benchmark::State& state) {
  const RealWorkload& w = realWorkload();
  if (!w.error.empty()) {
    state.SkipWithError(w.error.c_str());
    return nullptr;
  }
  cv::setNumThreads(1);
  return &w;
}

void BM_Real(benchmark::State& state) {
  const RealWorkload* workload = realWorkloadFor(state);
  if (workload == nullptr) return;
  const RealWorkload& w = *workload;
  const int engine = static_cast<int>(state.range(0));
  const int images = static_cast<int>(state.range(1));
  const bool automatic = state.range(2) != 0;
  const Dataset& d = images == 10 ? w.ten : w.hundred;
  const RealTrace& trace = automatic ? w.traceAuto : images == 10 ? w.trace : w.trace100;
  // A replay of the 10 images' trace takes seconds, and on a shared machine a neighbour's burst
  // (cache and memory bandwidth taken) moves one replay by 10 % or more, for minutes at a time:
  // each row replays it five times from a fresh evaluator and reports the fastest replay, since
  // a disturbance only ever adds CPU time (the 100 images' replays take long enough for one).
  // BM_RealPaired measures the headline ratio against such slow phases.
  const int rounds = images == 10 ? 5 : 1;
  std::vector<Replay> replays;
  std::string mismatch;
  for (auto _ : state)
    for (int round = 0; round < rounds; ++round)
      replays.push_back(replayOnce(d, trace, engine, automatic, mismatch));
  if (!mismatch.empty()) {
    state.SkipWithError(mismatch.c_str());
    return;
  }
  const Replay& best = *std::min_element(replays.begin(), replays.end(),
                                         [](const Replay& x, const Replay& y) { return x.cpu < y.cpu; });
  const double evals = double(trace.computed);
  RealResult r{evals / best.cpu, double(best.nodes) / best.cpu, best.memoryMB};
  state.counters["evals_per_cpu_s"] = r.evalsPerCore;
  state.counters["node_evals_per_cpu_s"] = r.nodeEvalsPerCore;
  state.counters["memory_per_island_MB"] = best.memoryMB;
  state.counters["median_active_nodes"] = trace.medianActive;
  realResults()[std::to_string(engine) + "/" + std::to_string(images) + "/" + std::to_string(automatic)] = r;
}

// The headline ratio, v2's defaults against v1 on the 10 images' gene-threshold trace, from
// replays that alternate v1, v2, v1, v2 ...: a slow phase of the machine then slows both of a
// pair, where BM_Real's rows, minutes apart, can fall on either side of one.
struct PairedRatio {
  int pairs = 0;  // 0: not measured
  double median = 0, min = 0, max = 0;  // of v1 CPU time / v2 CPU time: the evaluations/s ratio
};
PairedRatio& pairedRatio() {
  static PairedRatio p;
  return p;
}
void BM_RealPaired(benchmark::State& state) {
  const RealWorkload* w = realWorkloadFor(state);
  if (w == nullptr) return;
  const int pairs = static_cast<int>(state.range(0));
  std::string mismatch;
  std::vector<double> ratios;
  for (auto _ : state)
    for (int i = 0; i < pairs; ++i) {
      const Replay one = replayOnce(w->ten, w->trace, 1, false, mismatch);
      const Replay two = replayOnce(w->ten, w->trace, 2, false, mismatch);
      ratios.push_back(one.cpu / two.cpu);
    }
  if (!mismatch.empty()) {
    state.SkipWithError(mismatch.c_str());
    return;
  }
  std::sort(ratios.begin(), ratios.end());
  PairedRatio& r = pairedRatio();
  r = {static_cast<int>(ratios.size()), ratios[ratios.size() / 2], ratios.front(), ratios.back()};
  state.counters["ratio_median"] = r.median;
  state.counters["ratio_min"] = r.min;
  state.counters["ratio_max"] = r.max;
}
BENCHMARK(BM_RealPaired)->ArgName("pairs")->Arg(5)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

BENCHMARK(BM_Real)
    ->ArgNames({"engine", "images", "auto"})
    ->Args({1, 10, 0})
    ->Args({5, 10, 0})
    ->Args({2, 10, 0})
    ->Args({3, 10, 0})
    ->Args({1, 100, 0})
    ->Args({2, 100, 0})
    ->Args({3, 100, 0})
    ->Args({1, 10, 1})
    ->Args({4, 10, 1})
    ->Args({5, 10, 1})
    ->Args({2, 10, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

void printRealTable() {
  auto& r = realResults();
  if (r.empty()) return;  // BM_Real was filtered out: do not record the workload only to print it
  const RealWorkload& w = realWorkload();
  if (!w.error.empty()) return;
  std::printf("\nreal workload: demo icub-fingertips, 320x240, seed %llu, the largest island parent at "
              "generation %d, then %d generations of one 1+4 island recorded on each image set\n",
              static_cast<unsigned long long>(realSeed()), kWarmGenerations, kRealGenerations);
  auto describe = [](const char* what, const RealTrace& t) {
    std::printf("  %-26s %zu offspring, %lld computed by v1, median active nodes %.0f (%.0f of them "
                "kernels), final parent fitness %.4f\n",
                what, t.offspring.size() * kOffspring, static_cast<long long>(t.computed),
                t.medianActive, t.medianKernels, t.finalFitness);
  };
  describe("10 images, gene threshold:", w.trace);
  describe("100 images, gene threshold:", w.trace100);
  describe("10 images, auto threshold:", w.traceAuto);
  std::printf("%-44s %7s %16s %20s %14s %8s\n", "evaluator", "images", "evals/s per core",
              "node-evals/s per core", "MB per island", "vs v1");
  struct Row {
    int engine, images, automatic;
    const char* name;
  };
  const Row rows[] = {
      {1, 10, 0, "v1"},
      {5, 10, 0, "v2 without output comparison"},
      {2, 10, 0, "v2 (768 MB / 8 islands)"},
      {3, 10, 0, "v2 (unlimited memory)"},
      {1, 100, 0, "v1"},
      {2, 100, 0, "v2 (768 MB / 8 islands)"},
      {3, 100, 0, "v2 (unlimited memory)"},
      {1, 10, 1, "v1 (its own scores, recorded decisions)"},
      {4, 10, 1, "v2 auto threshold, no screening"},
      {5, 10, 1, "v2 auto, screening, no output comparison"},
      {2, 10, 1, "v2 auto threshold, screening (the defaults)"},
  };
  for (const Row& row : rows) {
    const std::string tail = "/" + std::to_string(row.images) + "/" + std::to_string(row.automatic);
    auto it = r.find(std::to_string(row.engine) + tail);
    if (it == r.end()) continue;
    if (row.engine == 1 && row.automatic) std::printf("the automatic threshold's trace:\n");
    auto base = r.find("1" + tail);
    const double ratio = base == r.end() ? 0.0 : it->second.evalsPerCore / base->second.evalsPerCore;
    std::printf("%-44s %7d %16.1f %20.1f %14.1f %7.2fx\n", row.name, row.images, it->second.evalsPerCore,
                it->second.nodeEvalsPerCore, it->second.memoryMB, ratio);
  }
}

void printPairedRatio() {
  const PairedRatio& r = pairedRatio();
  if (r.pairs == 0) return;
  std::printf("\nv2 (768 MB / 8 islands) against v1, 10 images, gene threshold, %d alternating pairs of "
              "replays: median %.2fx (%.2fx to %.2fx)\n",
              r.pairs, r.median, r.min, r.max);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  printRealTable();
  printPairedRatio();
  benchmark::Shutdown();
  return 0;
}
