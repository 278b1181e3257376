// CGP-IP islands over Open MPI (issue #12): evaluations per second of the real engine on the
// bench_cgp workload (the demo's 10 iCub fingertip training images at 320x240, the paper's
// settings: 8 islands, 50 nodes, 1+4 ES, synchronisation every K = 10 generations), with the
// same 8 islands over however many ranks mpirun started, and the share of the run spent in
// synchronisation.
// Run it through bench/cgp/mpi.sh (mpirun -np 1 and -np 2). Every rank runs the same fixed
// iteration (Iterations(1)); only rank 0 reports.
// Counters: evals_per_s (computed offspring per wall second), evals_per_cpu_s (per CPU second of
// all ranks: the machine may be shared), sync_share_pct (from the moment every rank's islands
// are at rank 0 to the start of the next epoch: messages, the sequential synchronise, rank 0's
// checkpoint, the stop decision), wait_share_pct (rank 0 waiting for the slowest rank's epoch:
// load imbalance, which a threaded run has at the end of its epochs too), sync_step_pct (the
// synchronise step and checkpoint alone), ranks, threads (per rank), epochs, kB_per_epoch (sent
// and received by rank 0 per epoch).
#include <handeye/cgp/evolution.h>
#include <handeye/cgpmpi/transport.h>
#include <handeye/demo/demo.h>

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace handeye;
using namespace handeye::cgp;

namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

const Dataset& workload() {
  static const Dataset d = [] {
    std::vector<LabelledImage> images;
    for (const demo::DemoImage& s : demo::icubFingertipTask(2))
      if (s.role == project::Role::Train) images.push_back(LabelledImage{s.name, s.image, s.mask, false});
    auto r = makeDataset(images, {}, false);
    if (!r.ok()) {
      std::fprintf(stderr, "error: %s\n", r.message().c_str());
      std::exit(1);
    }
    return std::move(r.value());
  }();
  return d;
}

std::int64_t budget() {
  const char* v = std::getenv("HANDEYE_BENCH_MPI_EVALUATIONS");
  return v != nullptr && std::atoll(v) > 0 ? std::atoll(v) : 3200;
}

// Arg: threads per rank.
void BM_IslandsOverRanks(benchmark::State& state) {
  const Dataset& data = workload();
  EvolveParams p;
  p.islands = 8;
  p.syncInterval = 10;  // the paper's K, as the figures in the README were measured
  p.seed = 2026;
  p.threads = static_cast<int>(state.range(0));
  p.maxEvaluations = budget();
  p.targetFitness = -1.0;
  cgpmpi::Transport transport(60.0);
  for (auto _ : state) {
    auto e = Evolution::create(p, data, &transport);
    if (!e.ok()) {
      state.SkipWithError(e.message().c_str());
      return;
    }
    const double syncBefore = transport.syncSeconds(), messagesBefore = transport.messageSeconds(),
                 waitBefore = transport.waitSeconds();
    const std::int64_t bytesBefore = transport.bytes();
    const auto start = std::chrono::steady_clock::now();
    const double cpuBefore = cpuSeconds();
    int epochs = 0;
    auto s = (*e)->run([&](const Epoch&) {
      ++epochs;
      return true;
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!s.ok()) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    state.SetIterationTime(seconds);
    // CPU seconds of every rank (the machine may be shared: evaluations per busy core).
    auto cpus = transport.allGather(std::to_string(cpuSeconds() - cpuBefore), 60.0, "the CPU times");
    double cpu = 0;
    if (cpus.ok())
      for (const std::string& c : *cpus) cpu += std::atof(c.c_str());
    state.counters["evals_per_cpu_s"] = cpu > 0 ? double(s->evaluations) / cpu : 0.0;
    state.counters["evals_per_s"] = double(s->evaluations) / seconds;
    state.counters["evaluations"] = double(s->evaluations);
    const double sync = transport.syncSeconds() - syncBefore, wait = transport.waitSeconds() - waitBefore,
                 messages = transport.messageSeconds() - messagesBefore;
    // From the moment every rank's islands are there to the start of the next epoch: the
    // messages, the sequential synchronise, rank 0's checkpoint, the stop decision.
    state.counters["sync_share_pct"] = 100.0 * (sync - wait) / seconds;
    // Rank 0 waiting for the slowest rank's epoch (load imbalance between the ranks).
    state.counters["wait_share_pct"] = 100.0 * wait / seconds;
    // Of sync_share_pct: the synchronise step and checkpoint alone (no messages).
    state.counters["sync_step_pct"] = 100.0 * (sync - messages) / seconds;
    state.counters["ranks"] = transport.size();
    state.counters["threads"] = double(p.threads);
    state.counters["epochs"] = double(s->generations / p.syncInterval);
    state.counters["kB_per_epoch"] =
        double(transport.bytes() - bytesBefore) / 1024.0 / double(std::max<std::int64_t>(1, s->generations / p.syncInterval));
  }
}
BENCHMARK(BM_IslandsOverRanks)->Arg(1)->Arg(2)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) {
  auto session = cgpmpi::Session::start();
  if (!session.ok()) {
    std::fprintf(stderr, "error: %s (run it through bench/cgp/mpi.sh)\n", session.message().c_str());
    return 1;
  }
  // Only rank 0 reports; the others run the same iterations silently.
  if ((*session)->rank() != 0 &&
      (std::freopen("/dev/null", "w", stdout) == nullptr || std::freopen("/dev/null", "w", stderr) == nullptr))
    return 1;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
