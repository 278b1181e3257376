// Evaluations per second of the same short run (fixed seed, fixed evaluation budget) headless
// and with the Evolution page open: the run executes on a worker thread while the GUI thread
// runs its event loop and the page polls the project at 4 Hz, drawing the chart and computing
// the Fig. 2 / code / graph preview of every new best. Both are measured in every iteration
// (order alternating) and reported with their ratio (bar: page / headless >= 0.95).

#include "evolutionpage.h"
#include "fitnesschart.h"
#include "runcontroller.h"

#include <handeye/demo/demo.h>

#include <benchmark/benchmark.h>

#include <QApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFile>
#include <QTemporaryDir>
#include <QTimer>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include <time.h>

using namespace handeye;
using namespace handeye::evolution;

namespace {

QTemporaryDir* gDir = nullptr;
std::string gDemo;
int gCopies = 0;

class BenchHost : public api::HostContext {
 public:
  QString path;
  api::JobRunner runner;
  QString projectPath() const override { return path; }
  api::JobRunner* jobs() override { return &runner; }
  void log(const QString&) override {}
  void showStatus(const QString&) override {}
};

/// CPU seconds of the calling thread (the run's own work, apart from other load on the machine).
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Evaluations per wall-clock second and per CPU second of the run's thread.
struct Rate {
  double wall = 0.0;
  double cpu = 0.0;
};

std::string freshCopy() {
  const QString to = gDir->filePath(QStringLiteral("run_%1.handeye").arg(++gCopies));
  return QFile::copy(QString::fromStdString(gDemo), to) ? to.toStdString() : std::string();
}

RunRequest request() {
  RunRequest r;
  r.className = "icub-fingertips";
  r.params.seed = 7;
  r.params.islands = 2;
  r.params.threads = 1;
  r.params.maxEvaluations = 3000;
  r.params.workingSize = cv::Size(160, 120);
  return r;
}

/// Evaluations per second of the run on the calling thread, no page.
Rate headless(benchmark::State& state) {
  const std::string path = freshCopy();
  RunController controller(path);
  const double c0 = threadCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  auto out = controller.start(request());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = threadCpuSeconds() - c0;
  if (!out) {
    state.SkipWithError(out.error().message.c_str());
    return {};
  }
  const double n = static_cast<double>(out->summary.evaluations);
  return {n / s, n / cpu};
}

/// Evaluations per second of the same run on a worker thread with the page open on its file.
Rate withPage(benchmark::State& state, int* previews, int* points) {
  BenchHost host;
  host.path = QString::fromStdString(freshCopy());
  EvolutionPage page(&host);  // its own QTimer polls at 4 Hz
  page.resize(1280, 800);
  page.show();
  QApplication::processEvents();
  RunController controller(host.path.toStdString());
  std::atomic<bool> done{false};
  double seconds = 0.0, cpu = 0.0;
  std::int64_t evaluations = 0;
  std::string error;
  std::thread worker([&] {
    const double c0 = threadCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    auto out = controller.start(request());
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu = threadCpuSeconds() - c0;
    if (out)
      evaluations = out->summary.evaluations;
    else
      error = out.error().message;
    done = true;
  });
  QEventLoop loop;
  QTimer check;
  QObject::connect(&check, &QTimer::timeout, &loop, [&] {
    if (done) loop.quit();
  });
  check.start(20);
  loop.exec();
  worker.join();
  *previews = page.previewCount();
  *points = page.chart()->overallPointCount();
  if (!error.empty()) {
    state.SkipWithError(error.c_str());
    return {};
  }
  return {static_cast<double>(evaluations) / seconds, static_cast<double>(evaluations) / cpu};
}

void BM_EvaluationsPerSecond(benchmark::State& state) {
  Rate sumHeadless, sumPage;
  int n = 0, previews = 0, points = 0;
  for (auto _ : state) {
    Rate h, p;
    if (n % 2 == 0) {
      h = headless(state);
      p = withPage(state, &previews, &points);
    } else {
      p = withPage(state, &previews, &points);
      h = headless(state);
    }
    sumHeadless.wall += h.wall;
    sumHeadless.cpu += h.cpu;
    sumPage.wall += p.wall;
    sumPage.cpu += p.cpu;
    ++n;
  }
  if (n == 0 || sumHeadless.wall <= 0.0 || sumHeadless.cpu <= 0.0) return;
  state.counters["headless_evals_per_s"] = sumHeadless.wall / n;
  state.counters["page_evals_per_s"] = sumPage.wall / n;
  // Wall-clock ratio: on a shared machine this includes the CPU the page's own threads take.
  state.counters["page_over_headless"] = sumPage.wall / sumHeadless.wall;
  // Per CPU second of the run's thread: whether the page slows the run itself (locks, I/O).
  state.counters["page_over_headless_cpu"] = sumPage.cpu / sumHeadless.cpu;
  state.counters["previews_last"] = previews;
  state.counters["chart_points_last"] = points;
}
BENCHMARK(BM_EvaluationsPerSecond)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  gDir = new QTemporaryDir();
  gDemo = gDir->filePath(QStringLiteral("demo.handeye")).toStdString();
  if (auto made = demo::createDemoProject(gDemo); !made) {
    std::fprintf(stderr, "cannot create the demo project: %s\n", made.error().message.c_str());
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  delete gDir;
  return 0;
}
