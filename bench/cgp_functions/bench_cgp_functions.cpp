// Times every CGP-IP function (cgprt::functions()) on a 320x240 CV_32F scene, with steady-state
// buffers (dst and Scratch reused), to find functions too slow for >= 250 evaluations/s.
// Variants: typical genes, largest genes, and uniform noise with the lowest genes (lowest
// detector thresholds: the worst case for canny, findShapes, findCircles, corners, SIFT).
// Run: bench_cgp_functions [--benchmark_filter=gauss]

#include "cgpruntime.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <string>

namespace {

// A deterministic synthetic scene in [0, 255]: a gradient, a few bright discs and noise.
cv::Mat scene(int shift) {
  cv::Mat img(240, 320, CV_32FC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<float>(y, x) = float(x + y) * 0.25f;
  cv::circle(img, cv::Point(100 + shift, 120), 30, cv::Scalar::all(220), cv::FILLED);
  cv::circle(img, cv::Point(220 + shift, 80), 20, cv::Scalar::all(30), cv::FILLED);
  cv::rectangle(img, cv::Rect(200 + shift, 150, 60, 40), cv::Scalar::all(180), cv::FILLED);
  cv::Mat noise(img.size(), CV_32FC1);
  cv::RNG rng(42);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 8.0);
  img += noise;
  return img;
}

// Uniform noise: the worst case for detectors (many edges, contours, corners).
cv::Mat noise(std::uint64_t seed) {
  cv::Mat img(240, 320, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0.0, 255.0);
  return img;
}

void runFunction(benchmark::State& state, int index, cgprt::Params params, bool worst) {
  const cv::Mat a = worst ? noise(1) : scene(0), b = worst ? noise(2) : scene(3);
  cv::Mat dst;
  cgprt::Scratch scratch;
  for (auto _ : state) {
    cgprt::apply(index, a, b, params, dst, scratch);
    benchmark::DoNotOptimize(dst.data);
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // per-core figures, as the engine runs one evaluation per thread
  const cgprt::Params typical{.p0 = 100.0, .p1 = 5, .p2 = -3, .gaborFreq = 8, .gaborOrient = 3};
  const cgprt::Params largest{.p0 = 2.5, .p1 = 16, .p2 = 16, .gaborFreq = 16, .gaborOrient = 8};
  const cgprt::Params lowest{.p0 = 0.0, .p1 = 0, .p2 = 0, .gaborFreq = 0, .gaborOrient = 0};
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    const auto& f = cgprt::functions()[i];
    if (!f.kernel) continue;
    benchmark::RegisterBenchmark((std::string(f.name) + "/typical").c_str(), runFunction, i,
                                 typical, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string(f.name) + "/largest").c_str(), runFunction, i,
                                 largest, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string(f.name) + "/noise_lowest").c_str(), runFunction,
                                 i, lowest, true)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
