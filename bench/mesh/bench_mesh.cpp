// Mesh fusion speed (Google Benchmark). The paper (Table I) fuses 5 views (30 points) of the YCB
// bowl in 588 ms on a 400 MHz Cortex-A9; the issue asks for < 1 ms on one core and no worse than
// O(n log n) in the number of points up to 10,000 (the hull method; the paper's heuristic is
// O(n^2) per round by construction and is measured up to 1,000).
//
//   build/bin/bench_mesh                          all
//   build/bin/bench_mesh --benchmark_filter=Table  the 1-5 view rows of Table I

#include <handeye/mesh/fusion.h>
#include <handeye/mesh/metrics.h>
#include <handeye/mesh/simulator.h>
#include <handeye/mesh/view.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <random>

using namespace handeye::mesh;

namespace {

// The fusion input of a simulated approach of the bowl with `views` views (seeded, cached).
const std::vector<MeshPoint>& bowlPoints(int views) {
  static std::map<int, std::vector<MeshPoint>> cache;
  auto it = cache.find(views);
  if (it != cache.end()) return it->second;
  std::vector<MeshPoint> pts;
  for (std::uint64_t seed = 1; pts.size() < std::size_t(6 * views) && seed < 50; ++seed) {
    pts.clear();
    SimParams sp;
    sp.object = "bowl";
    sp.views = views;
    sp.seed = seed;
    sp.groundTruthPoints = 10;
    auto rec = simulate(sp, "bowl");
    if (!rec) break;
    for (const auto& v : rec->views)
      if (auto a = analyseView(viewInput(v)); a.ok()) pts.insert(pts.end(), a->points.begin(), a->points.end());
  }
  return cache.emplace(views, pts).first->second;
}

// n points of many noisy views of an ellipsoid (one third uncertain), like a long recording.
std::vector<MeshPoint> cloud(int n) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  std::vector<MeshPoint> pts;
  for (int i = 0; i < n; ++i) {
    Vec3 d(g(rng), g(rng), g(rng));
    d.normalize();
    const bool uncertain = i % 3 == 2;
    const double r = uncertain ? 1.15 : 1.0 + 0.02 * g(rng);
    pts.push_back({Vec3(80 * d.x(), 40 * d.y(), 30 * d.z()) * r, uncertain ? PointKind::Uncertain : PointKind::Surface, i / 6});
  }
  return pts;
}

void tableI(benchmark::State& state, Method method) {
  const auto& pts = bowlPoints(int(state.range(0)));
  if (pts.size() < 4) {
    state.SkipWithError("the simulated bowl approach gave too few points");
    return;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    auto r = fuse(pts, method);
    benchmark::DoNotOptimize(r);
    triangles = r.ok() ? r->mesh.faces.size() : 0;
  }
  state.counters["points"] = double(pts.size());
  state.counters["triangles"] = double(triangles);
}

void BM_TableI_Paper(benchmark::State& s) { tableI(s, Method::Paper); }
void BM_TableI_Hull(benchmark::State& s) { tableI(s, Method::Hull); }
BENCHMARK(BM_TableI_Paper)->DenseRange(1, 5)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TableI_Hull)->DenseRange(1, 5)->Unit(benchmark::kMicrosecond);

void curve(benchmark::State& state, Method method) {
  const auto pts = cloud(int(state.range(0)));
  for (auto _ : state) {
    auto r = fuse(pts, method);
    benchmark::DoNotOptimize(r);
    if (!r) state.SkipWithError(r.message().c_str());
  }
  state.SetComplexityN(state.range(0));
}
void BM_FusionCurve_Hull(benchmark::State& s) { curve(s, Method::Hull); }
void BM_FusionCurve_Paper(benchmark::State& s) { curve(s, Method::Paper); }
BENCHMARK(BM_FusionCurve_Hull)->RangeMultiplier(2)->Range(32, 10240)->Unit(benchmark::kMicrosecond)->Complexity(benchmark::oNLogN);
BENCHMARK(BM_FusionCurve_Paper)->RangeMultiplier(2)->Range(32, 1024)->Unit(benchmark::kMicrosecond)->Complexity();

void BM_ViewAnalysis(benchmark::State& state) {
  SimParams sp;
  sp.object = "spam";
  sp.width = int(state.range(0));
  sp.height = sp.width * 3 / 4;
  sp.groundTruthPoints = 10;
  auto rec = simulate(sp, "spam");
  const ViewInput v = viewInput(rec->views[0]);
  for (auto _ : state) benchmark::DoNotOptimize(analyseView(v));
}
BENCHMARK(BM_ViewAnalysis)->Arg(88)->Arg(320)->Unit(benchmark::kMicrosecond);

void BM_EMean(benchmark::State& state) {
  SimParams sp;
  sp.object = "bowl";
  auto rec = simulate(sp, "bowl");
  const auto& pts = bowlPoints(2);
  std::vector<Vec3> verts;
  for (const auto& p : pts) verts.push_back(p.p);
  for (auto _ : state) benchmark::DoNotOptimize(sphereError(verts, rec->groundTruth));
}
BENCHMARK(BM_EMean)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
