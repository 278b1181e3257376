// Speed of the project database's hot paths: saving a mask (every brush stroke in the labeler),
// loading it back, adding an image.

#include <handeye/project/project.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace handeye::project;

namespace {

struct TempProject {
  TempProject() {
    std::string tmpl = (fs::temp_directory_path() / "handeye-bench-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) std::abort();
    dir = tmpl;
    auto p = Project::create(dir / "bench.handeye");
    if (!p.ok()) std::abort();
    project = std::move(p).value();
  }
  ~TempProject() {
    project.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path dir;
  std::unique_ptr<Project> project;
};

cv::Mat handMask(int width, int height) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8UC1);
  cv::ellipse(mask, {width / 2, height / 2}, {width / 4, height / 5}, 25, 0, 360, 255, -1);
  cv::circle(mask, {width / 3, height / 3}, height / 10, 0, -1);
  return mask;
}

void BM_SaveMask(benchmark::State& state) {
  const int width = int(state.range(0));
  const int height = int(state.range(1));
  TempProject t;
  cv::Mat image(height, width, CV_8UC3);
  cv::randu(image, 0, 256);
  const Id img = t.project->addImage("cam", image).value();
  const Id cls = t.project->addClass("hand").value();
  const cv::Mat mask = handMask(width, height);
  for (auto _ : state) {
    auto saved = t.project->saveMask(img, cls, mask, "brush");
    if (!saved.ok()) state.SkipWithError(saved.message().c_str());
    benchmark::DoNotOptimize(saved);
  }
}
BENCHMARK(BM_SaveMask)->Args({640, 480})->Args({1280, 960})->Unit(benchmark::kMillisecond);

void BM_LoadMask(benchmark::State& state) {
  TempProject t;
  cv::Mat image(960, 1280, CV_8UC3);
  cv::randu(image, 0, 256);
  const Id img = t.project->addImage("cam", image).value();
  const Id cls = t.project->addClass("hand").value();
  (void)t.project->saveMask(img, cls, handMask(1280, 960));
  for (auto _ : state) {
    auto mask = t.project->loadMask(img, cls);
    if (!mask.ok()) state.SkipWithError(mask.message().c_str());
    benchmark::DoNotOptimize(mask);
  }
}
BENCHMARK(BM_LoadMask)->Unit(benchmark::kMillisecond);

void BM_AddImage(benchmark::State& state) {
  TempProject t;
  cv::Mat image(480, 640, CV_8UC3);
  cv::randu(image, 0, 256);
  int i = 0;
  for (auto _ : state) {
    image.at<cv::Vec3b>(0, 0)[0] = std::uint8_t(i);  // new pixels each time: no dedup shortcut
    image.at<cv::Vec3b>(0, 1)[0] = std::uint8_t(i >> 8);
    auto id = t.project->addImage("img_" + std::to_string(i++), image);
    if (!id.ok()) state.SkipWithError(id.message().c_str());
  }
}
BENCHMARK(BM_AddImage)->Unit(benchmark::kMillisecond);

void BM_Sha256(benchmark::State& state) {
  std::string data(std::size_t(state.range(0)), 'x');
  for (auto _ : state) benchmark::DoNotOptimize(sha256Hex(data.data(), data.size()));
  state.SetBytesProcessed(std::int64_t(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Sha256)->Arg(1 << 20);

}  // namespace

BENCHMARK_MAIN();
