// Reading one mask file the way `project import-masks` does (imaging::readMask: decode, then the
// check that the file is not a label image of several classes) against the reader it replaced
// (decode, then any non-zero pixel: maskFromPixels), on a 0/255 hand mask and on a colour label
// image, at 640x480 and 4000x3000.

#include <handeye/imaging/imaging.h>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;

// A hand-sized disc with fingers: a 0/255 grey mask, or the same shapes as two CVAT colours.
std::string maskFile(int width, int height, bool colour) {
  const fs::path file = fs::temp_directory_path() /
                        ("handeye_bench_mask_" + std::to_string(width) + (colour ? "_colour.png" : "_grey.png"));
  if (fs::exists(file)) return file.string();
  cv::Mat m(height, width, colour ? CV_8UC3 : CV_8UC1, cv::Scalar::all(0));
  const cv::Scalar hand = colour ? cv::Scalar(83, 50, 250) : cv::Scalar(255);
  const cv::Scalar cup = colour ? cv::Scalar(255, 221, 51) : cv::Scalar(255);
  cv::circle(m, {width / 2, height / 2}, height / 4, hand, cv::FILLED);
  for (int f = 0; f < 4; ++f)
    cv::rectangle(m, cv::Rect(width / 2 - height / 5 + f * height / 10, height / 8, height / 20, height / 3), hand,
                  cv::FILLED);
  cv::rectangle(m, cv::Rect(width / 10, height / 2, width / 8, height / 3), cup, cv::FILLED);
  cv::imwrite(file.string(), m);
  return file.string();
}

void BM_ReadMask(benchmark::State& state) {
  const bool colour = state.range(2) != 0;
  const std::string file = maskFile(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), colour);
  handeye::imaging::MaskValues values;
  if (colour) values = handeye::imaging::parseMaskValues("#fa3253").value();
  for (auto _ : state) {
    auto mask = handeye::imaging::readMask(file, values);
    if (!mask) state.SkipWithError(mask.message().c_str());
    benchmark::DoNotOptimize(mask);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(1));
}

void BM_PlainNonZeroRead(benchmark::State& state) {
  const std::string file = maskFile(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                                    state.range(2) != 0);
  for (auto _ : state) {
    const cv::Mat decoded = cv::imread(file, cv::IMREAD_UNCHANGED);
    cv::Mat mask = handeye::imaging::maskFromPixels(decoded);
    benchmark::DoNotOptimize(mask.data);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(1));
}

// {width, height, colour}: the grey file goes through the label-image check (Auto), the colour
// file is read by its chosen colour.
#define MASK_SIZES Args({640, 480, 0})->Args({4000, 3000, 0})->Args({640, 480, 1})->Args({4000, 3000, 1})
BENCHMARK(BM_ReadMask)->MASK_SIZES->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlainNonZeroRead)->MASK_SIZES->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
