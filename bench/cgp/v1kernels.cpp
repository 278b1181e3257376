#include "v1kernels.h"

#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

namespace handeye::cgp::v1 {
namespace {

// Engine 1's sanitize: every value read and written back.
void sanitize(cv::Mat& m) {
  for (int y = 0; y < m.rows; ++y) {
    float* p = m.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    const cv::v_float32x4 lo = cv::v_setall_f32(-cgprt::kLimit), hi = cv::v_setall_f32(cgprt::kLimit);
    const cv::v_float32x4 zero = cv::v_setzero_f32();
    for (; x + 4 <= m.cols; x += 4) {
      cv::v_float32x4 v = cv::v_load(p + x);
      v = cv::v_select(v == v, v, zero);
      cv::v_store(p + x, cv::v_min(cv::v_max(v, lo), hi));
    }
#endif
    for (; x < m.cols; ++x) {
      float v = p[x] == p[x] ? p[x] : 0.0f;
      v = v < cgprt::kLimit ? v : cgprt::kLimit;
      p[x] = v > -cgprt::kLimit ? v : -cgprt::kLimit;
    }
  }
}

// Engine 1's run<> wrapper for inputs the evaluator hands over (CV_32FC1 of one size, dst
// apart from them), its exception guard and its sanitising pass.
template <void (*F)(const cv::Mat&, const cv::Mat&, double, cv::Mat&, cgprt::Scratch&)>
void run(const cv::Mat& a, const cv::Mat& b, const cgprt::Params& p, cv::Mat& dst,
         cgprt::Scratch& s) {
  try {
    F(a, b.empty() || b.size() != a.size() ? a : b, p.p0, dst, s);
  } catch (...) {
    dst.create(a.size(), CV_32FC1);
    dst.setTo(cv::Scalar::all(0));
  }
  sanitize(dst);
}

double realGene(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? 0.0 : (v > 0 ? 1e30 : -1e30);
  return std::clamp(v, -1e30, 1e30);
}

void absdiff(const cv::Mat& a, const cv::Mat& b, double, cv::Mat& d, cgprt::Scratch&) {
  cv::absdiff(a, b, d);
}
void add(const cv::Mat& a, const cv::Mat& b, double, cv::Mat& d, cgprt::Scratch&) { cv::add(a, b, d); }
void sub(const cv::Mat& a, const cv::Mat& b, double, cv::Mat& d, cgprt::Scratch&) {
  cv::subtract(a, b, d);
}
void mul(const cv::Mat& a, const cv::Mat& b, double, cv::Mat& d, cgprt::Scratch&) {
  cv::multiply(a, b, d);
}
void pow(const cv::Mat& a, const cv::Mat&, double p0, cv::Mat& d, cgprt::Scratch& s) {
  cv::absdiff(a, cv::Scalar::all(0), s.t[0]);
  cv::pow(s.t[0], std::clamp(realGene(p0), -16.0, 16.0), d);
}

void log(const cv::Mat& a, const cv::Mat&, double, cv::Mat& d, cgprt::Scratch& s) {
  cv::absdiff(a, cv::Scalar::all(0), s.t[0]);
  cv::max(s.t[0], 1e-6, s.t[0]);
  cv::log(s.t[0], d);
}
void normalizeImage(const cv::Mat& a, const cv::Mat&, double, cv::Mat& d, cgprt::Scratch&) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(a, &lo, &hi);
  const double m = std::max(std::abs(lo), std::abs(hi));
  if (!(m > 1e-30)) {
    d.create(a.size(), CV_32FC1);
    d.setTo(cv::Scalar::all(0));
    return;
  }
  a.convertTo(d, CV_32F, 1.0 / m);
}
// The morphology differences read p1, not p0: their own wrapper.
template <int Op>
void morphologyDifference(const cv::Mat& a, const cv::Mat&, const cgprt::Params& p, cv::Mat& d,
                          cgprt::Scratch&) {
  const int r = std::abs(std::clamp(p.p1, -16, 16));
  if (r == 0) {
    d.create(a.size(), CV_32FC1);
    d.setTo(cv::Scalar::all(0));
  } else {
    cv::morphologyEx(a, d, Op, cv::Mat(), cv::Point(-1, -1), r, cv::BORDER_REPLICATE);
  }
  sanitize(d);
}

// gauss and unsharpen: cv::GaussianBlur (they read p1).
template <bool Sharpen>
void blur(const cv::Mat& a, const cv::Mat&, const cgprt::Params& p, cv::Mat& d, cgprt::Scratch& s) {
  const int k = 2 * std::abs(std::clamp(p.p1, -16, 16)) + 1;
  if (k == 1) {
    a.copyTo(d);
  } else if (!Sharpen) {
    cv::GaussianBlur(a, d, cv::Size(k, k), 0.0);
  } else {
    cv::GaussianBlur(a, s.t[0], cv::Size(k, k), 0.0);
    cv::addWeighted(a, 2.0, s.t[0], -1.0, 0.0, d);
  }
  sanitize(d);
}

void boxMean(const cv::Mat& a, cv::Mat& d, int k) {
  if (k > 9) {
    cv::blur(a, d, cv::Size(k, k));
    return;
  }
  const cv::Mat taps(k, 1, CV_32F, cv::Scalar::all(1.0 / k));
  cv::sepFilter2D(a, d, CV_32F, taps, taps);
}
void localNormalize(const cv::Mat& a, const cv::Mat&, const cgprt::Params& p, cv::Mat& d,
                    cgprt::Scratch& s) {
  const int k = 2 * std::abs(std::clamp(p.p1, -16, 16)) + 3;
  boxMean(a, s.t[0], k);
  cv::multiply(a, a, d);
  boxMean(d, s.t[1], k);
  for (int y = 0; y < a.rows; ++y) {
    const float* m = s.t[0].ptr<float>(y);
    float* sq = s.t[1].ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) sq[x] = std::max(sq[x] - m[x] * m[x], 0.0f);
  }
  cv::sqrt(s.t[1], s.t[1]);
  d.create(a.size(), CV_32FC1);
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* m = s.t[0].ptr<float>(y);
    const float* sd = s.t[1].ptr<float>(y);
    float* pd = d.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) pd[x] = (pa[x] - m[x]) / (sd[x] + 0.01f);
  }
  sanitize(d);
}

}  // namespace

cgprt::Kernel kernel(int index) {
  static const std::vector<cgprt::Kernel> table = [] {
    std::vector<cgprt::Kernel> t;
    for (int i = 0; i < cgprt::functionCount(); ++i) {
      const std::string_view name = cgprt::functions()[i].name;
      t.push_back(name == "absdiff" ? run<absdiff>
                  : name == "add"   ? run<add>
                  : name == "sub"   ? run<sub>
                  : name == "mul"   ? run<mul>
                  : name == "pow"   ? run<pow>
                  : name == "log"   ? run<log>
                  : name == "normalizeImage"     ? run<normalizeImage>
                  : name == "MorphologyGradient" ? morphologyDifference<cv::MORPH_GRADIENT>
                  : name == "MorphologyTopHat"   ? morphologyDifference<cv::MORPH_TOPHAT>
                  : name == "MorphologyBlackHat" ? morphologyDifference<cv::MORPH_BLACKHAT>
                  : name == "localNormalize"     ? localNormalize
                  : name == "gauss"              ? blur<false>
                  : name == "unsharpen"          ? blur<true>
                                    : cgprt::functions()[i].kernel);
    }
    return t;
  }();
  return table[static_cast<std::size_t>(index)];
}

}  // namespace handeye::cgp::v1
