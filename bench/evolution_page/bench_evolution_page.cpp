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
double headless(benchmark::State& state) {
  const std::string path = freshCopy();
  RunController controller(path);
  const auto t0 = std::chrono::steady_clock::now();
  auto out = controller.start(request());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!out) {
    state.SkipWithError(out.error().message.c_str());
    return 0.0;
  }
  return static_cast<double>(out->summary.evaluations) / s;
}

/// Evaluations per second of the same run on a worker thread with the page open on its file.
double withPage(benchmark::State& state, int* previews, int* points) {
  BenchHost host;
  host.path = QString::fromStdString(freshCopy());
  EvolutionPage page(&host);  // its own QTimer polls at 4 Hz
  page.resize(1280, 800);
  page.show();
  QApplication::processEvents();
  RunController controller(host.path.toStdString());
  std::atomic<bool> done{false};
  double seconds = 0.0;
  std::int64_t evaluations = 0;
  std::string error;
  std::thread worker([&] {
    const auto t0 = std::chrono::steady_clock::now();
    auto out = controller.start(request());
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
    return 0.0;
  }
  return static_cast<double>(evaluations) / seconds;
}

void BM_EvaluationsPerSecond(benchmark::State& state) {
  double sumHeadless = 0.0, sumPage = 0.0;
  int n = 0, previews = 0, points = 0;
  for (auto _ : state) {
    double h = 0.0, p = 0.0;
    if (n % 2 == 0) {
      h = headless(state);
      p = withPage(state, &previews, &points);
    } else {
      p = withPage(state, &previews, &points);
      h = headless(state);
    }
    sumHeadless += h;
    sumPage += p;
    ++n;
  }
  if (n == 0 || sumHeadless <= 0.0) return;
  state.counters["headless_evals_per_s"] = sumHeadless / n;
  state.counters["page_evals_per_s"] = sumPage / n;
  state.counters["page_over_headless"] = sumPage / sumHeadless;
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
