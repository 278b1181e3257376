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
#include <handeye/cgp/evaluator.h>
#include <handeye/cgp/evolution.h>
#include <handeye/demo/demo.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <map>
#include <thread>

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

// One generation of the 1+4 ES on `e` (selection exactly as the engine's).
void step(Evaluator& e, const std::array<Genome, kOffspring>& kids, Genome& parent) {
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
  if (chosen >= 0 && best <= e.parentScore().fitness) {
    e.acceptKept();
    parent = kids[static_cast<size_t>(chosen)];
  }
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
BENCHMARK(BM_Plain)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_Skip)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_SkipReuse)->Arg(1)->Arg(allThreads())->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
