#include "v1kernels.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

namespace handeye::cgp::v1 {
namespace {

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
  cgprt::sanitize(dst);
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
  cgprt::sanitize(d);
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
                                    : cgprt::functions()[i].kernel);
    }
    return t;
  }();
  return table[static_cast<std::size_t>(index)];
}

}  // namespace handeye::cgp::v1
