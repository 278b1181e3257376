// bench_labeler: the real LabelerPage offscreen on a temporary project with one 1280x960 image.
//  - BM_BrushSegment: a 200-point stroke, brush radius 20, sent as QMouseEvents; each segment is
//    timed from sending the move event until the dirty rectangle has been repainted
//    (processEvents delivers the UpdateRequest and paints). Reports median / p95 per segment.
//  - BM_SaveMask: Project::saveMask of a 1280x960 mask (one transaction, PNG encoded).
// Bars (issue "Labeler plugin"): < 8 ms per segment (median), < 50 ms per save.

#include "labelerpage.h"

#include <benchmark/benchmark.h>

#include <QApplication>
#include <QMouseEvent>
#include <QTemporaryDir>
#include <QUndoGroup>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

using namespace handeye;
using Clock = std::chrono::steady_clock;

namespace {

QTemporaryDir* gDir = nullptr;
std::string gPath;

cv::Mat sceneImage() {
  cv::Mat img(960, 1280, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(20), cv::Scalar::all(200));
  cv::GaussianBlur(img, img, cv::Size(9, 9), 3);
  cv::circle(img, {640, 480}, 200, cv::Scalar(230, 230, 230), cv::FILLED);
  return img;
}

bool makeProject() {
  gDir = new QTemporaryDir;
  gPath = gDir->filePath(QStringLiteral("bench.handeye")).toStdString();
  auto p = project::Project::create(gPath);
  if (!p) return false;
  return (*p)->addImage("scene", sceneImage()).ok() && (*p)->addClass("hand", "#ff0000").ok();
}

// Counts paint events of the canvas, to make sure every timed segment really painted.
class PaintCounter : public QObject {
 public:
  int paints = 0;
  bool eventFilter(QObject*, QEvent* e) override {
    if (e->type() == QEvent::Paint) ++paints;
    return false;
  }
};

void sendMouse(QWidget* w, QEvent::Type type, const QPointF& pos, Qt::MouseButtons buttons) {
  QMouseEvent e(type, pos, w->mapToGlobal(pos), type == QEvent::MouseMove ? Qt::NoButton : Qt::LeftButton,
                buttons, Qt::NoModifier);
  QApplication::sendEvent(w, &e);
}

void BM_BrushSegment(benchmark::State& state) {
  labeler::LabelerPage page(nullptr);
  page.setWindowTitle(QStringLiteral("bench[*]"));
  page.resize(1500, 1000);
  page.show();
  if (!page.openProject(QString::fromStdString(gPath))) {
    state.SkipWithError("cannot open the bench project");
    return;
  }
  page.session()->setAutosaveDelay(1000000);  // saves are measured in BM_SaveMask
  auto* canvas = page.canvas();
  canvas->fitToWindow();
  canvas->setBrushRadius(20);
  PaintCounter counter;
  canvas->installEventFilter(&counter);
  QApplication::processEvents();

  std::vector<QPointF> points;
  for (int i = 0; i < 200; ++i) {
    const double x = 100 + i * 5.4;
    const double y = 480 + 250 * std::sin(i / 20.0);
    points.push_back(canvas->toWidgetPoint(QPointF(x, y)));
  }
  std::vector<double> segments;
  int paintsBefore = 0;
  int paintedInWindow = 0;
  for (auto _ : state) {
    sendMouse(canvas, QEvent::MouseButtonPress, points[0], Qt::LeftButton);
    QApplication::processEvents();
    paintsBefore = counter.paints;
    for (std::size_t i = 1; i < points.size(); ++i) {
      const auto t0 = Clock::now();
      const int paints = counter.paints;
      sendMouse(canvas, QEvent::MouseMove, points[i], Qt::LeftButton);
      QApplication::processEvents();  // delivers the update request: the dirty rect is painted
      segments.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      if (counter.paints > paints) ++paintedInWindow;
    }
    sendMouse(canvas, QEvent::MouseButtonRelease, points.back(), Qt::NoButton);
    QApplication::processEvents();
    state.PauseTiming();
    page.undoGroup()->undo();  // keep the mask the same for every iteration
    (void)page.session()->flush();
    state.ResumeTiming();
  }
  std::sort(segments.begin(), segments.end());
  state.counters["segments"] = static_cast<double>(segments.size());
  state.counters["median_ms"] = segments[segments.size() / 2];
  state.counters["p95_ms"] = segments[segments.size() * 95 / 100];
  state.counters["paints_last_stroke"] = counter.paints - paintsBefore;
  // Fraction of timed segments whose paint happened inside the timed window (should be 1).
  state.counters["painted_in_window"] = static_cast<double>(paintedInWindow) / segments.size();
}
BENCHMARK(BM_BrushSegment)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_SaveMask(benchmark::State& state) {
  auto p = project::Project::open(gPath);
  if (!p) {
    state.SkipWithError("cannot open the bench project");
    return;
  }
  const auto images = (*p)->images().value();
  const auto cls = (*p)->classByName("hand").value()->id;
  cv::Mat mask = cv::Mat::zeros(960, 1280, CV_8UC1);
  cv::circle(mask, {640, 480}, 200, cv::Scalar(255), cv::FILLED);
  cv::ellipse(mask, {300, 300}, {120, 60}, 30, 0, 360, cv::Scalar(255), cv::FILLED);
  std::vector<double> times;
  int i = 0;
  for (auto _ : state) {
    mask.at<uchar>(i % 960, (i * 7) % 1280) ^= 255;  // a different mask each time
    ++i;
    const auto t0 = Clock::now();
    auto r = (*p)->saveMask(images.front().id, cls, mask, "bench");
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!r) {
      state.SkipWithError(r.message().c_str());
      return;
    }
  }
  std::sort(times.begin(), times.end());
  state.counters["median_ms"] = times[times.size() / 2];
}
BENCHMARK(BM_SaveMask)->Unit(benchmark::kMillisecond)->Iterations(30);

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  if (!makeProject()) return 1;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  delete gDir;
  return 0;
}
