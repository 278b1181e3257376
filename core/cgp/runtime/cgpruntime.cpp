#include "cgpruntime.h"

// The CGP-IP function set (paper 000, Table I). Depends on OpenCV core, imgproc, video and
// features2d and the standard library only: this file is copied verbatim into exported filters.
//
// Conventions shared by every kernel (see resources/cgp-functions.tsv):
//  - a, b are CV_32FC1 of one size; other inputs are converted / replaced by a in run<>().
//  - integer genes p1, p2 lie in [-16, 16] (Table II); kernel radii use |p1|, |p2|.
//  - "to 8 bits" means min-max normalisation of the image to [0, 255] (a constant image gives 0).
//  - expensive detectors work on a copy area-downsampled to a bounded width (below).
//  - every result is sanitised (sanitize(), or the same clamp fused into the kernel's last
//    pass); cv::Exception inside a kernel gives a zero image. kernelInRange skips the pass for
//    functions that cannot leave [-kLimit, kLimit] when their inputs are inside it.
//  - Scratch roles: t[0], t[1] hold full-size CV_32F temporaries (cheap functions), t[2..5]
//    reduced-size or 8-bit ones, so that mixing functions rarely reallocates.

#include <opencv2/core/hal/hal.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
#define CGPRT_X86_FMA 1
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

namespace cgprt {

namespace {

using Impl = void (*)(const cv::Mat& a, const cv::Mat& b, const Params& p, cv::Mat& dst,
                      Scratch& s);

// canny and goodFeaturesToTrack work at <= 160 columns; findCircles, SIFT and optical flow at
// <= 80; grabCut at <= 32: enough for hand-sized blobs, and it bounds their worst-case cost
// (bench/cgp_functions measures them on noise, their worst case).
constexpr int kSmallWidth = 160;
constexpr int kTinyWidth = 80;
constexpr int kGrabCutWidth = 32;

int iabs(int v) { return v < 0 ? -v : v; }
int clampInt(int v, int lo, int hi) { return std::min(std::max(v, lo), hi); }
// Table II ranges: the runtime never trusts genes to be in range.
int gene16(int v) { return clampInt(v, -16, 16); }
int radius(int v) { return iabs(gene16(v)); }

// p0 is unbounded (Table II); keep it finite and well inside float range.
double realGene(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? 0.0 : (v > 0 ? 1e30 : -1e30);
  return std::clamp(v, -1e30, 1e30);
}

bool overlaps(const cv::Mat& x, const cv::Mat& y) {
  if (x.empty() || y.empty()) return false;
  return x.datastart < y.dataend && y.datastart < x.dataend;
}

void zeros(cv::Mat& dst, cv::Size size) {
  dst.create(size, CV_32FC1);
  dst.setTo(cv::Scalar::all(0));
}

// Min-max normalisation to 8 bits (constant image -> 0).
void to8u(const cv::Mat& a, cv::Mat& out) { cv::normalize(a, out, 0, 255, cv::NORM_MINMAX, CV_8U); }

// Integer area-downsampling factor so that the width is <= maxWidth.
int smallFactor(const cv::Mat& a, int maxWidth) {
  return std::max(1, (a.cols + maxWidth - 1) / maxWidth);
}
void downsample(const cv::Mat& a, int f, cv::Mat& out) {
  if (f <= 1) {
    a.copyTo(out);
    return;
  }
  cv::resize(a, out, cv::Size(std::max(1, a.cols / f), std::max(1, a.rows / f)), 0, 0,
             cv::INTER_AREA);
}

// Box mean over a kx x ky window (BORDER_REFLECT_101, as cv::blur). cv::blur on CV_32F sums in
// double and costs the same for every size; a separable float filter is ~3x faster up to 9 taps.
void boxMean(const cv::Mat& a, cv::Mat& d, cv::Size k) {
  if (k.width > 9 || k.height > 9) {
    cv::blur(a, d, k);
    return;
  }
  static const std::array<cv::Mat, 5> taps = [] {  // 1, 3, 5, 7, 9 taps of 1 / n
    std::array<cv::Mat, 5> t;
    for (int i = 0; i < 5; ++i)
      t[std::size_t(i)] = cv::Mat(2 * i + 1, 1, CV_32F, cv::Scalar::all(1.0 / (2 * i + 1)));
    return t;
  }();
  cv::sepFilter2D(a, d, CV_32F, taps[std::size_t(k.width / 2)], taps[std::size_t(k.height / 2)]);
}

// ---- arithmetic ---------------------------------------------------------------------------

// sanitize() of one value / one vector, for kernels that fuse it into their last pass.
inline float clampValue(float v) {
  v = v == v ? v : 0.0f;  // NaN -> 0
  v = v < kLimit ? v : kLimit;
  return v > -kLimit ? v : -kLimit;
}
#if CV_SIMD128
inline cv::v_float32x4 clampValue(cv::v_float32x4 v) {
  v = cv::v_select(v == v, v, cv::v_setzero_f32());
  return cv::v_min(cv::v_max(v, cv::v_setall_f32(-kLimit)), cv::v_setall_f32(kLimit));
}
#endif

// d = sanitize(op(a, b)) in one pass, for an op that is one IEEE operation per pixel, so that
// the vector and the scalar form give the bits of cv::add, cv::subtract, cv::multiply or
// cv::absdiff followed by sanitize().
template <class Op>
void fusedBinary(const cv::Mat& a, const cv::Mat& b, cv::Mat& d, Op op) {
  d.create(a.size(), CV_32FC1);
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    float* pd = d.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    for (; x + 4 <= a.cols; x += 4)
      cv::v_store(pd + x, clampValue(op(cv::v_load(pa + x), cv::v_load(pb + x))));
#endif
    for (; x < a.cols; ++x) pd[x] = clampValue(op(pa[x], pb[x]));
  }
}
struct AddOp {
  template <class T> T operator()(T x, T y) const { return x + y; }
};
struct SubOp {
  template <class T> T operator()(T x, T y) const { return x - y; }
};
struct MulOp {
  template <class T> T operator()(T x, T y) const { return x * y; }
};
struct AbsdiffOp {
  float operator()(float x, float y) const { return std::abs(x - y); }
#if CV_SIMD128
  cv::v_float32x4 operator()(cv::v_float32x4 x, cv::v_float32x4 y) const { return cv::v_abs(x - y); }
#endif
};

void kAbsdiff(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  fusedBinary(a, b, d, AbsdiffOp{});
}
void kAdd(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  fusedBinary(a, b, d, AddOp{});
}
void kAddc(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  a.convertTo(d, CV_32F, 1.0, realGene(p.p0));
}
void kAvg(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  cv::addWeighted(a, 0.5, b, 0.5, 0.0, d);
}
void kDiv(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  d.create(a.size(), CV_32FC1);
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    float* pd = d.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f);
    for (; x + 4 <= a.cols; x += 4) {
      const cv::v_float32x4 num = cv::v_load(pa + x), den = cv::v_load(pb + x);
      const cv::v_float32x4 isZero = den == zero;
      cv::v_store(pd + x, cv::v_select(isZero, zero, num / cv::v_select(isZero, one, den)));
    }
#endif
    for (; x < a.cols; ++x) {
      const bool zero = pb[x] == 0.0f;
      const float q = pa[x] / (zero ? 1.0f : pb[x]);
      pd[x] = zero ? 0.0f : q;
    }
  }
}
void kExp(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  cv::min(a, 88.0, s.t[0]);  // exp(88) < FLT_MAX
  cv::exp(s.t[0], d);
}
// max(|a|, floor) in one pass; false (and `out` unspecified) when a holds a NaN, which
// OpenCV's cv::max treats differently in its vector and scalar loops.
bool absAtLeast(const cv::Mat& a, float floor, cv::Mat& out) {
  out.create(a.size(), CV_32FC1);
  bool nan = false;
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    float* po = out.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    const cv::v_float32x4 f = cv::v_setall_f32(floor);
    cv::v_float32x4 ok = cv::v_setall_f32(0.0f) == cv::v_setall_f32(0.0f);
    for (; x + 4 <= a.cols; x += 4) {
      const cv::v_float32x4 v = cv::v_load(pa + x);
      ok = ok & (v == v);
      cv::v_store(po + x, cv::v_max(cv::v_abs(v), f));
    }
    nan = nan || !cv::v_check_all(ok);
#endif
    for (; x < a.cols; ++x) {
      nan = nan || pa[x] != pa[x];
      const float v = std::abs(pa[x]);
      po[x] = v > floor ? v : floor;
    }
  }
  return !nan;
}
void kLog(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  if (!absAtLeast(a, 1e-6f, s.t[0])) {
    cv::absdiff(a, cv::Scalar::all(0), s.t[0]);
    cv::max(s.t[0], 1e-6, s.t[0]);
  }
  cv::log(s.t[0], d);
}
void kMax(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  cv::max(a, b, d);
}
void kMin(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  cv::min(a, b, d);
}
void kMul(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  fusedBinary(a, b, d, MulOp{});
}
void kMulc(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  a.convertTo(d, CV_32F, realGene(p.p0), 0.0);
}
// |a| ^ power, sanitised. Integer powers and +-0.5 go to cv::pow; every other power is computed
// as cv::pow's general case computes it (in blocks of 1024 values of the continuous image:
// hal::log32f, the product with the power in double, hal::exp32f; 0 ^ negative = inf), with
// its two scalar loops vectorised and sanitize() fused into the last: the same bits, about 1.7x
// faster.
void kPow(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const double power = std::clamp(realGene(p.p0), -16.0, 16.0);
  const int ipower = cvRound(power);
  if (std::fabs(ipower - power) < DBL_EPSILON || std::fabs(std::fabs(power) - 0.5) < DBL_EPSILON ||
      !a.isContinuous()) {
    cv::absdiff(a, cv::Scalar::all(0), s.t[0]);
    cv::pow(s.t[0], power, d);
    sanitize(d);
    return;
  }
  d.create(a.size(), CV_32FC1);
  const int len = static_cast<int>(a.total());
  const float* pa = a.ptr<float>();
  float* pd = d.ptr<float>();
  constexpr int kBlock = 1024;  // cv::pow's BLOCK_SIZE: hal::log32f / exp32f see the same runs
  float bx[kBlock];  // |a| of the block: the bits of cv::absdiff(a, 0) (x - 0 is x, -0 gives +0)
  const bool negative = power < 0;
  for (int j = 0; j < len; j += kBlock) {
    const int n = std::min(len - j, kBlock);
    float* by = pd + j;
    {
      int k = 0;
#if CV_SIMD128
      for (; k + 4 <= n; k += 4) cv::v_store(bx + k, cv::v_abs(cv::v_load(pa + j + k)));
#endif
      for (; k < n; ++k) bx[k] = std::abs(pa[j + k]);
    }
    cv::hal::log32f(bx, by, n);
    int k = 0;
#if CV_SIMD128_64F
    const cv::v_float64x2 pw = cv::v_setall_f64(power);
    for (; k + 4 <= n; k += 4) {
      const cv::v_float32x4 v = cv::v_load(by + k);
      cv::v_store(by + k, cv::v_cvt_f32(cv::v_cvt_f64(v) * pw, cv::v_cvt_f64_high(v) * pw));
    }
#endif
    for (; k < n; ++k) by[k] = static_cast<float>(by[k] * power);
    cv::hal::exp32f(by, by, n);
    // cv::pow's fix-up (x = 0: inf for a negative power; x < 0: NaN), then sanitize().
    k = 0;
#if CV_SIMD128
    const cv::v_float32x4 zero = cv::v_setzero_f32(), limit = cv::v_setall_f32(kLimit);
    for (; k + 4 <= n; k += 4) {
      const cv::v_float32x4 xv = cv::v_load(bx + k);
      cv::v_float32x4 v = cv::v_load(by + k);
      if (negative) v = cv::v_select(xv == zero, limit, v);
      cv::v_store(by + k, clampValue(cv::v_select(xv < zero, zero, v)));
    }
#endif
    for (; k < n; ++k) {
      float v = by[k];
      if (negative && bx[k] == 0.0f) v = kLimit;
      if (bx[k] < 0.0f) v = 0.0f;
      by[k] = clampValue(v);
    }
  }
}
void kSqrt(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  cv::absdiff(a, cv::Scalar::all(0), s.t[0]);
  cv::sqrt(s.t[0], d);
}
void kSub(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch&) {
  fusedBinary(a, b, d, SubOp{});
}
void kSubc(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  a.convertTo(d, CV_32F, 1.0, -realGene(p.p0));
}
void kThreshold(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  cv::threshold(a, d, std::clamp(realGene(p.p0), -1e7, 1e7), 255.0, cv::THRESH_BINARY);
}
void kThresholdInv(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  cv::threshold(a, d, std::clamp(realGene(p.p0), -1e7, 1e7), 255.0, cv::THRESH_BINARY_INV);
}
void kConst(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  d.create(a.size(), CV_32FC1);
  d.setTo(cv::Scalar::all(std::clamp(realGene(p.p0), -double(kLimit), double(kLimit))));
}

// ---- normalisation ------------------------------------------------------------------------

void kNormalize(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  cv::normalize(a, d, 0, 255, cv::NORM_MINMAX, CV_32F);
}
void kNormalize2(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  if (!(sd[0] > 1e-12)) {
    zeros(d, a.size());
    return;
  }
  a.convertTo(d, CV_32F, 1.0 / sd[0], -mean[0] / sd[0]);
}
// The smallest and largest value of a, as cv::minMaxLoc gives them; false when a holds a NaN
// (which cv::minMaxLoc skips in some loops and not in others) or no pixel.
bool valueRange(const cv::Mat& a, double& lo, double& hi) {
  if (a.empty()) return false;
  float mn = a.ptr<float>(0)[0], mx = mn;
  bool nan = false;
#if CV_SIMD128
  cv::v_float32x4 vmn = cv::v_setall_f32(mn), vmx = vmn;
  cv::v_float32x4 ok = vmn == vmn;
#endif
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    for (; x + 4 <= a.cols; x += 4) {
      const cv::v_float32x4 v = cv::v_load(pa + x);
      ok = ok & (v == v);
      vmn = cv::v_min(vmn, v);
      vmx = cv::v_max(vmx, v);
    }
#endif
    for (; x < a.cols; ++x) {
      nan = nan || pa[x] != pa[x];
      mn = pa[x] < mn ? pa[x] : mn;
      mx = pa[x] > mx ? pa[x] : mx;
    }
  }
#if CV_SIMD128
  nan = nan || !cv::v_check_all(ok);
  mn = std::min(mn, cv::v_reduce_min(vmn));
  mx = std::max(mx, cv::v_reduce_max(vmx));
#endif
  if (nan || mn != mn) return false;
  lo = mn;
  hi = mx;
  return true;
}
void kNormalizeImage(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  double lo = 0, hi = 0;
  if (!valueRange(a, lo, hi)) cv::minMaxLoc(a, &lo, &hi);
  const double m = std::max(std::abs(lo), std::abs(hi));
  if (!(m > 1e-30)) {
    zeros(d, a.size());
    return;
  }
  a.convertTo(d, CV_32F, 1.0 / m);
}
void kLocalNormalize(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d,
                     Scratch& s) {
  const int k = 2 * radius(p.p1) + 3;
  boxMean(a, s.t[0], cv::Size(k, k));  // local mean
  cv::multiply(a, a, d);  // d is free until the last loop (run<> keeps it apart from a)
  boxMean(d, s.t[1], cv::Size(k, k));  // local mean of squares
  // One pass: std = sqrt(max(mean of squares - mean^2, 0)), (a - mean) / (std + 0.01), then
  // sanitize(); + 0.01 keeps flat regions (std = 0) at 0 instead of dividing by zero.
  d.create(a.size(), CV_32FC1);
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* m = s.t[0].ptr<float>(y);
    const float* sq = s.t[1].ptr<float>(y);
    float* pd = d.ptr<float>(y);
    int x = 0;
#if CV_SIMD128
    const cv::v_float32x4 zero = cv::v_setzero_f32(), eps = cv::v_setall_f32(0.01f);
    for (; x + 4 <= a.cols; x += 4) {
      const cv::v_float32x4 mv = cv::v_load(m + x);
      const cv::v_float32x4 var = cv::v_load(sq + x) - mv * mv;
      // std::max(var, 0): a NaN variance stays NaN (v_max would give 0)
      const cv::v_float32x4 sd = cv::v_sqrt(cv::v_select(var < zero, zero, var));
      cv::v_store(pd + x, clampValue((cv::v_load(pa + x) - mv) / (sd + eps)));
    }
#endif
    for (; x < a.cols; ++x) {
      const float sd = std::sqrt(std::max(sq[x] - m[x] * m[x], 0.0f));
      pd[x] = clampValue((pa[x] - m[x]) / (sd + 0.01f));
    }
  }
}

// ---- filters ------------------------------------------------------------------------------

// cv::GaussianBlur(a, d, (k, k), 0) on CV_32F, sigma from k, BORDER_REFLECT_101, with the
// bits of OpenCV's own AVX2 + FMA code: per pixel the same operations in the same order (row
// pass: acc = 0, then acc = fma(x[j], kx[j], acc) over the k taps, with OpenCV's own forms for
// k = 3 and 5; column pass: acc = fma(centre, ky0, 0), then acc = fma(up_j + down_j, ky_j, acc)),
// so only the schedule differs: four independent accumulators per row strip and four output
// rows per column step, which share the rows they load: 1.4-1.7x as fast as OpenCV for k >= 5.
// Used only where that per-pixel order is OpenCV's: widths that are a multiple of 8 (OpenCV
// finishes other widths with scalar code), two rows or more, whole images (OpenCV reads a
// view's surroundings), an AVX2 + FMA processor, and a one-time check that this OpenCV build
// gives the same bits (another build or version may order its operations differently: then
// OpenCV's call is used everywhere).
namespace gaussfast {

constexpr int kMaxTaps = 33;  // 2 * 16 + 1

const std::vector<float>& taps(int k) {
  static const std::array<std::vector<float>, kMaxTaps + 1> table = [] {
    std::array<std::vector<float>, kMaxTaps + 1> t;
    for (int n = 3; n <= kMaxTaps; n += 2) {
      const cv::Mat g = cv::getGaussianKernel(n, 0.0, CV_32F);
      t[static_cast<size_t>(n)].assign(g.ptr<float>(), g.ptr<float>() + n);
    }
    return t;
  }();
  return table[static_cast<size_t>(k)];
}

#if CGPRT_X86_FMA
__attribute__((target("avx2,fma"))) void blur(const cv::Mat& a, cv::Mat& d, int k, cv::Mat& tmp) {
  const std::vector<float>& kf = taps(k);
  const int r = k / 2, width = a.cols, height = a.rows;
  tmp.create(height, width, CV_32F);  // the row pass's result
  std::vector<float> line(static_cast<size_t>(width + 2 * r));
  std::vector<int> border(static_cast<size_t>(2 * r));
  for (int i = 0; i < r; ++i) {
    border[static_cast<size_t>(i)] = cv::borderInterpolate(i - r, width, cv::BORDER_REFLECT_101);
    border[static_cast<size_t>(r + i)] = cv::borderInterpolate(width + i, width, cv::BORDER_REFLECT_101);
  }
  __m256 kv[kMaxTaps];
  for (int j = 0; j < k; ++j) kv[j] = _mm256_set1_ps(kf[static_cast<size_t>(j)]);
  const __m256 zero = _mm256_setzero_ps();
  float* buf = line.data();
  for (int y = 0; y < height; ++y) {
    const float* s = a.ptr<float>(y);
    for (int i = 0; i < r; ++i) {
      buf[i] = s[border[static_cast<size_t>(i)]];
      buf[r + width + i] = s[border[static_cast<size_t>(r + i)]];
    }
    std::copy(s, s + width, buf + r);
    float* o = tmp.ptr<float>(y);
    int x = 0;
    if (k == 3) {
      for (; x < width; x += 8) {
        const float* c = buf + x + 1;
        const __m256 side = _mm256_mul_ps(_mm256_add_ps(_mm256_loadu_ps(c - 1), _mm256_loadu_ps(c + 1)), kv[0]);
        _mm256_storeu_ps(o + x, _mm256_fmadd_ps(_mm256_loadu_ps(c), kv[1], side));
      }
    } else if (k == 5) {
      for (; x < width; x += 8) {
        const float* c = buf + x + 2;
        const __m256 near = _mm256_fmadd_ps(
            _mm256_loadu_ps(c), kv[2], _mm256_mul_ps(_mm256_add_ps(_mm256_loadu_ps(c - 1), _mm256_loadu_ps(c + 1)), kv[1]));
        _mm256_storeu_ps(o + x, _mm256_fmadd_ps(_mm256_add_ps(_mm256_loadu_ps(c - 2), _mm256_loadu_ps(c + 2)), kv[0], near));
      }
    } else {
      for (; x + 32 <= width; x += 32) {
        const float* q = buf + x;
        __m256 s0 = zero, s1 = zero, s2 = zero, s3 = zero;
        for (int j = 0; j < k; ++j) {
          s0 = _mm256_fmadd_ps(_mm256_loadu_ps(q + j), kv[j], s0);
          s1 = _mm256_fmadd_ps(_mm256_loadu_ps(q + j + 8), kv[j], s1);
          s2 = _mm256_fmadd_ps(_mm256_loadu_ps(q + j + 16), kv[j], s2);
          s3 = _mm256_fmadd_ps(_mm256_loadu_ps(q + j + 24), kv[j], s3);
        }
        _mm256_storeu_ps(o + x, s0);
        _mm256_storeu_ps(o + x + 8, s1);
        _mm256_storeu_ps(o + x + 16, s2);
        _mm256_storeu_ps(o + x + 24, s3);
      }
      for (; x < width; x += 8) {
        const float* q = buf + x;
        __m256 s0 = zero;
        for (int j = 0; j < k; ++j) s0 = _mm256_fmadd_ps(_mm256_loadu_ps(q + j), kv[j], s0);
        _mm256_storeu_ps(o + x, s0);
      }
    }
  }
  d.create(height, width, CV_32F);  // a is fully read: d may be a
  std::vector<const float*> rowPtr(static_cast<size_t>(height + 2 * r));
  for (int y = -r; y < height + r; ++y)
    rowPtr[static_cast<size_t>(y + r)] = tmp.ptr<float>(cv::borderInterpolate(y, height, cv::BORDER_REFLECT_101));
  const float* const* R = rowPtr.data() + r;  // R[y] for y in [-r, height + r)
  const __m256* ky = kv + r;
  int y = 0;
  if (k == 3) {
    for (; y < height; ++y) {
      float* o = d.ptr<float>(y);
      for (int x = 0; x < width; x += 8) {
        const __m256 centre = _mm256_fmadd_ps(_mm256_loadu_ps(R[y] + x), ky[0], zero);
        const __m256 pair = _mm256_add_ps(_mm256_loadu_ps(R[y - 1] + x), _mm256_loadu_ps(R[y + 1] + x));
        _mm256_storeu_ps(o + x, _mm256_fmadd_ps(pair, ky[1], centre));
      }
    }
    return;
  }
  // Four output rows y..y+3 per step; u_t holds row y+t+j and l_t row y+t-j at tap j.
  for (; y + 4 <= height; y += 4) {
    float* o0 = d.ptr<float>(y);
    float* o1 = d.ptr<float>(y + 1);
    float* o2 = d.ptr<float>(y + 2);
    float* o3 = d.ptr<float>(y + 3);
    for (int x = 0; x < width; x += 8) {
      const __m256 c0 = _mm256_loadu_ps(R[y] + x), c1 = _mm256_loadu_ps(R[y + 1] + x);
      const __m256 c2 = _mm256_loadu_ps(R[y + 2] + x), c3 = _mm256_loadu_ps(R[y + 3] + x);
      __m256 s0 = _mm256_fmadd_ps(c0, ky[0], zero), s1 = _mm256_fmadd_ps(c1, ky[0], zero);
      __m256 s2 = _mm256_fmadd_ps(c2, ky[0], zero), s3 = _mm256_fmadd_ps(c3, ky[0], zero);
      __m256 u0 = c1, u1 = c2, u2 = c3, u3 = _mm256_loadu_ps(R[y + 4] + x);
      __m256 l0 = _mm256_loadu_ps(R[y - 1] + x), l1 = c0, l2 = c1, l3 = c2;
      for (int j = 1;; ++j) {
        s0 = _mm256_fmadd_ps(_mm256_add_ps(u0, l0), ky[j], s0);
        s1 = _mm256_fmadd_ps(_mm256_add_ps(u1, l1), ky[j], s1);
        s2 = _mm256_fmadd_ps(_mm256_add_ps(u2, l2), ky[j], s2);
        s3 = _mm256_fmadd_ps(_mm256_add_ps(u3, l3), ky[j], s3);
        if (j == r) break;
        u0 = u1;
        u1 = u2;
        u2 = u3;
        u3 = _mm256_loadu_ps(R[y + 4 + j] + x);
        l3 = l2;
        l2 = l1;
        l1 = l0;
        l0 = _mm256_loadu_ps(R[y - 1 - j] + x);
      }
      _mm256_storeu_ps(o0 + x, s0);
      _mm256_storeu_ps(o1 + x, s1);
      _mm256_storeu_ps(o2 + x, s2);
      _mm256_storeu_ps(o3 + x, s3);
    }
  }
  for (; y < height; ++y) {
    float* o = d.ptr<float>(y);
    for (int x = 0; x < width; x += 8) {
      __m256 s0 = _mm256_fmadd_ps(_mm256_loadu_ps(R[y] + x), ky[0], zero);
      for (int j = 1; j <= r; ++j)
        s0 = _mm256_fmadd_ps(_mm256_add_ps(_mm256_loadu_ps(R[y + j] + x), _mm256_loadu_ps(R[y - j] + x)), ky[j], s0);
      _mm256_storeu_ps(o + x, s0);
    }
  }
}

// Whether this processor and this OpenCV build give blur() OpenCV's bits: checked once, on
// random images of several shapes (both kinds of row strips, 2 to 37 rows, taps reaching beyond
// the image) at every kernel size. The taps come from cv::getGaussianKernel as GaussianBlur's do;
// should another version derive them otherwise, this check fails and OpenCV's call is used.
bool agrees() {
  static const bool ok = [] {
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return false;
    if (!cv::checkHardwareSupport(CV_CPU_AVX2) || !cv::checkHardwareSupport(CV_CPU_FMA3)) return false;
    cv::RNG rng(20261221);
    cv::Mat tmp;
    for (const cv::Size size : {cv::Size(40, 37), cv::Size(64, 9), cv::Size(8, 2)}) {
      cv::Mat a(size, CV_32F);
      rng.fill(a, cv::RNG::UNIFORM, -1e6, 1e6);
      for (int n = 3; n <= kMaxTaps; n += 2) {
        cv::Mat expected, got;
        cv::GaussianBlur(a, expected, cv::Size(n, n), 0.0);
        blur(a, got, n, tmp);
        for (int y = 0; y < a.rows; ++y)
          if (std::memcmp(expected.ptr(y), got.ptr(y), static_cast<size_t>(a.cols) * sizeof(float)) != 0)
            return false;
      }
    }
    return true;
  }();
  return ok;
}
#endif

}  // namespace gaussfast

// d = cv::GaussianBlur(a, (k, k), sigma 0), by gaussfast::blur() where that gives its bits.
void gaussBlur(const cv::Mat& a, cv::Mat& d, int k, cv::Mat& tmp) {
#if CGPRT_X86_FMA
  if (a.type() == CV_32FC1 && a.cols % 8 == 0 && a.rows >= 2 && !a.isSubmatrix() && k >= 3 &&
      k <= gaussfast::kMaxTaps && gaussfast::agrees()) {
    gaussfast::blur(a, d, k, tmp);
    return;
  }
#endif
  (void)tmp;
  cv::GaussianBlur(a, d, cv::Size(k, k), 0.0);
}

}  // namespace

bool fastGaussActive() {
#if CGPRT_X86_FMA
  return gaussfast::agrees();
#else
  return false;
#endif
}

namespace {

void kGauss(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int k = 2 * radius(p.p1) + 1;
  if (k == 1) {
    a.copyTo(d);
    return;
  }
  gaussBlur(a, d, k, s.t[1]);
}
void kUnsharpen(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int k = 2 * radius(p.p1) + 1;
  if (k == 1) {
    a.copyTo(d);
    return;
  }
  gaussBlur(a, s.t[0], k, s.t[1]);
  cv::addWeighted(a, 2.0, s.t[0], -1.0, 0.0, d);
}
void kLocalAvg(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const int k = 2 * radius(p.p1) + 3;
  boxMean(a, d, cv::Size(k, k));
}
void kSmoothBlur(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const cv::Size k(2 * radius(p.p1) + 1, 2 * radius(p.p2) + 1);
  if (k.area() == 1) {
    a.copyTo(d);
    return;
  }
  boxMean(a, d, k);
}
void kSmoothMedian(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  // medianBlur on CV_32F supports only 3 and 5.
  cv::medianBlur(a, d, radius(p.p1) <= 8 ? 3 : 5);
}
void kSmoothBilateral(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d,
                      Scratch&) {
  const int diameter = radius(p.p1) <= 8 ? 3 : 5;  // capped: cost grows with diameter^2
  const double sigmaColor = 5.0 * (radius(p.p2) + 1);
  cv::bilateralFilter(a, d, diameter, sigmaColor, double(diameter));
}
int sobelAperture(const Params& p) { return 2 * std::min(radius(p.p1), 3) + 1; }  // 1,3,5,7
void kSobel(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int k = sobelAperture(p);
  cv::Sobel(a, s.t[0], CV_32F, 1, 0, k);
  cv::Sobel(a, s.t[1], CV_32F, 0, 1, k);
  d.create(a.size(), CV_32FC1);
  for (int y = 0; y < a.rows; ++y) {
    const float* gx = s.t[0].ptr<float>(y);
    const float* gy = s.t[1].ptr<float>(y);
    float* pd = d.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) pd[x] = std::abs(gx[x]) + std::abs(gy[x]);
  }
}
void kSobelx(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  cv::Sobel(a, d, CV_32F, 1, 0, sobelAperture(p));
}
void kSobely(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  cv::Sobel(a, d, CV_32F, 0, 1, sobelAperture(p));
}
void kLaplace(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  cv::Laplacian(a, d, CV_32F, sobelAperture(p));
}

const cv::Mat& convolutionKernel(int index) {
  static const std::array<cv::Mat, 8> bank = [] {
    std::array<cv::Mat, 8> k;
    k[0] = (cv::Mat_<float>(3, 3) << 0, -1, 0, -1, 5, -1, 0, -1, 0);       // sharpen
    k[1] = (cv::Mat_<float>(3, 3) << -1, -1, -1, -1, 8, -1, -1, -1, -1);   // 8-neighbour edge
    k[2] = (cv::Mat_<float>(3, 3) << -2, -1, 0, -1, 1, 1, 0, 1, 2);        // emboss
    k[3] = (cv::Mat_<float>(3, 3) << -1, 0, 1, -2, 0, 2, -1, 0, 1);        // Sobel x
    k[4] = (cv::Mat_<float>(3, 3) << -1, -2, -1, 0, 0, 0, 1, 2, 1);        // Sobel y
    k[5] = (cv::Mat_<float>(3, 3) << -1, -1, 2, -1, 2, -1, 2, -1, -1);     // diagonal line
    k[6] = (cv::Mat_<float>(3, 3) << 1, 2, 1, 2, 4, 2, 1, 2, 1) / 16.0f;   // Gaussian
    k[7] = (cv::Mat_<float>(3, 3) << -1, -1, -1, 2, 2, 2, -1, -1, -1);     // horizontal line
    for (auto& m : k) m = cv::Mat(m);  // materialise the MatExpr of k[6]
    return k;
  }();
  return bank[static_cast<std::size_t>(index)];
}
void kRunConvolutionKernel(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d,
                           Scratch&) {
  const int index = ((gene16(p.p1) % 8) + 8) % 8;
  cv::filter2D(a, d, CV_32F, convolutionKernel(index));
}

// Gabor filter with an isotropic Gaussian envelope, computed exactly as two separable passes:
// g(x, y) = e^{-(x^2+y^2)/(2 sigma^2)} cos(kx x + ky y)
//         = [e^{-x^2/2s^2} cos(kx x)][e^{-y^2/2s^2} cos(ky y)] - [.. sin(kx x)][.. sin(ky y)].
// Wavelength lambda = 2 + 0.75 gf pixels (gf in [0, 16] -> [2, 14]), orientation
// theta = go pi / 8 (go in [-8, 8]), kx = 2 pi cos(theta) / lambda, ky = 2 pi sin(theta) /
// lambda, sigma = lambda / 2, phase 0, half-size min(7, ceil(2 sigma)) (at most 15 taps).
struct GaborTaps {
  cv::Mat cosX, cosY, sinX, sinY;  // CV_32F column vectors
};
const GaborTaps& gaborTaps(const Params& p) {
  static const std::vector<GaborTaps> bank = [] {
    std::vector<GaborTaps> k;
    for (int f = 0; f <= 16; ++f) {
      for (int o = -8; o <= 8; ++o) {
        const double lambda = 2.0 + 0.75 * f;
        const double sigma = 0.5 * lambda;
        const int half = std::min(7, int(std::ceil(2.0 * sigma)));
        const double theta = o * std::numbers::pi / 8.0;
        const double kx = 2.0 * std::numbers::pi * std::cos(theta) / lambda;
        const double ky = 2.0 * std::numbers::pi * std::sin(theta) / lambda;
        GaborTaps t{cv::Mat(2 * half + 1, 1, CV_32F), cv::Mat(2 * half + 1, 1, CV_32F),
                    cv::Mat(2 * half + 1, 1, CV_32F), cv::Mat(2 * half + 1, 1, CV_32F)};
        for (int i = -half; i <= half; ++i) {
          const double g = std::exp(-double(i) * i / (2.0 * sigma * sigma));
          t.cosX.at<float>(i + half) = float(g * std::cos(kx * i));
          t.sinX.at<float>(i + half) = float(g * std::sin(kx * i));
          t.cosY.at<float>(i + half) = float(g * std::cos(ky * i));
          t.sinY.at<float>(i + half) = float(g * std::sin(ky * i));
        }
        k.push_back(std::move(t));
      }
    }
    return k;
  }();
  const int f = clampInt(p.gaborFreq, 0, 16);
  const int o = clampInt(p.gaborOrient, -8, 8);
  return bank[static_cast<std::size_t>(f * 17 + (o + 8))];
}
void gaborFilter(const cv::Mat& a, const Params& p, cv::Mat& d, cv::Mat& tmp) {
  const GaborTaps& t = gaborTaps(p);
  // sepFilter2D correlates; the sin taps are odd in both axes, so their product is unchanged.
  cv::sepFilter2D(a, d, CV_32F, t.cosX, t.cosY);
  cv::sepFilter2D(a, tmp, CV_32F, t.sinX, t.sinY);
  cv::subtract(d, tmp, d);
}
void kGabor(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  gaborFilter(a, p, d, s.t[0]);
}
void kResizeThenGabor(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d,
                      Scratch& s) {
  cv::resize(a, s.t[2], cv::Size((a.cols + 1) / 2, (a.rows + 1) / 2), 0, 0, cv::INTER_AREA);
  gaborFilter(s.t[2], p, s.t[3], s.t[4]);
  cv::resize(s.t[3], d, a.size(), 0, 0, cv::INTER_LINEAR);
}

// ---- morphology ---------------------------------------------------------------------------

// Rectangular structuring element (2 rx + 1) x (2 ry + 1) as a view of one shared block.
cv::Mat rectElement(int rx, int ry) {
  static const cv::Mat ones = cv::Mat::ones(33, 33, CV_8U);
  return ones(cv::Rect(0, 0, 2 * rx + 1, 2 * ry + 1));
}
// An empty kernel with `iterations = r` is OpenCV's 3x3 square applied r times, which it
// turns into one (2r+1)^2 square pass.
void kDilate(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const int r = radius(p.p1);
  if (r == 0) {
    a.copyTo(d);
    return;
  }
  cv::dilate(a, d, cv::Mat(), cv::Point(-1, -1), r, cv::BORDER_REPLICATE);
}
void kErode(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const int r = radius(p.p1);
  if (r == 0) {
    a.copyTo(d);
    return;
  }
  cv::erode(a, d, cv::Mat(), cv::Point(-1, -1), r, cv::BORDER_REPLICATE);
}
void kLocalMax(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const int rx = radius(p.p1), ry = radius(p.p2);
  if (rx == 0 && ry == 0) {
    a.copyTo(d);
    return;
  }
  cv::dilate(a, d, rectElement(rx, ry), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
}
void kLocalMin(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  const int rx = radius(p.p1), ry = radius(p.p2);
  if (rx == 0 && ry == 0) {
    a.copyTo(d);
    return;
  }
  cv::erode(a, d, rectElement(rx, ry), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
}
// Opening or closing (the differences are morphologyDifference below).
void morphology(const cv::Mat& a, const Params& p, int op, cv::Mat& d) {
  const int r = radius(p.p1);
  if (r == 0) {  // 1x1 element: open / close are the identity
    a.copyTo(d);
    return;
  }
  cv::morphologyEx(a, d, op, cv::Mat(), cv::Point(-1, -1), r, cv::BORDER_REPLICATE);
}
// Gradient, top-hat and black-hat as cv::morphologyEx composes them (gradient = dilate(a) -
// erode(a), top-hat = a - dilate(erode(a)), black-hat = erode(dilate(a)) - a, each with the
// (2r+1)^2 square and BORDER_REPLICATE), the subtraction fused with sanitize().
void morphologyDifference(const cv::Mat& a, const Params& p, int op, cv::Mat& d, Scratch& s) {
  const int r = radius(p.p1);
  if (r == 0) {  // 1x1 element: the differences are 0
    zeros(d, a.size());
    return;
  }
  const cv::Point anchor(-1, -1);
  cv::Mat& t0 = s.t[0];
  cv::Mat& t1 = s.t[1];
  if (op == cv::MORPH_GRADIENT) {
    cv::erode(a, t0, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    cv::dilate(a, t1, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    fusedBinary(t1, t0, d, SubOp{});
  } else if (op == cv::MORPH_TOPHAT) {
    cv::erode(a, t0, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    cv::dilate(t0, t1, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    fusedBinary(a, t1, d, SubOp{});
  } else {
    cv::dilate(a, t0, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    cv::erode(t0, t1, cv::Mat(), anchor, r, cv::BORDER_REPLICATE);
    fusedBinary(t1, a, d, SubOp{});
  }
}
void kBlackHat(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  morphologyDifference(a, p, cv::MORPH_BLACKHAT, d, s);
}
void kClose(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  morphology(a, p, cv::MORPH_CLOSE, d);
}
void kGradient(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  morphologyDifference(a, p, cv::MORPH_GRADIENT, d, s);
}
void kOpen(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  morphology(a, p, cv::MORPH_OPEN, d);
}
void kTopHat(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  morphologyDifference(a, p, cv::MORPH_TOPHAT, d, s);
}

// ---- geometry -----------------------------------------------------------------------------

// Moves content by (dx, dy) (right / down positive); vacated pixels replicate the edge.
void shiftBy(const cv::Mat& a, int dx, int dy, cv::Mat& d) {
  dx = clampInt(dx, -(a.cols - 1), a.cols - 1);
  dy = clampInt(dy, -(a.rows - 1), a.rows - 1);
  const cv::Rect roi(std::max(0, -dx), std::max(0, -dy), a.cols - iabs(dx), a.rows - iabs(dy));
  cv::copyMakeBorder(a(roi), d, std::max(dy, 0), std::max(-dy, 0), std::max(dx, 0),
                     std::max(-dx, 0), cv::BORDER_REPLICATE);
}
void kShift(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch&) {
  shiftBy(a, gene16(p.p1), gene16(p.p2), d);
}
void kShiftDown(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  shiftBy(a, 0, 1, d);
}
void kShiftLeft(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  shiftBy(a, -1, 0, d);
}
void kShiftRight(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  shiftBy(a, 1, 0, d);
}
void kShiftUp(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  shiftBy(a, 0, -1, d);
}
void kPyrDown(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  if (a.cols < 2 || a.rows < 2) {
    a.copyTo(d);
    return;
  }
  cv::pyrDown(a, s.t[2]);
  cv::pyrUp(s.t[2], d, a.size());
}
void kPyrUp(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch&) {
  if (a.cols < 2 || a.rows < 2) {
    a.copyTo(d);
    return;
  }
  const int w = (a.cols + 1) / 2, h = (a.rows + 1) / 2;
  cv::pyrUp(a(cv::Rect((a.cols - w) / 2, (a.rows - h) / 2, w, h)), d, a.size());
}
void scaleDownUp(const cv::Mat& a, const Params& p, int down, int up, cv::Mat& d, Scratch& s) {
  const int f = radius(p.p1) + 2;
  cv::resize(a, s.t[2], cv::Size(std::max(1, a.cols / f), std::max(1, a.rows / f)), 0, 0, down);
  cv::resize(s.t[2], d, a.size(), 0, 0, up);
}
void kNearestNeighbourImg(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d,
                          Scratch& s) {
  scaleDownUp(a, p, cv::INTER_NEAREST, cv::INTER_NEAREST, d, s);
}
void kReScale(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  scaleDownUp(a, p, cv::INTER_AREA, cv::INTER_LINEAR, d, s);
}
void kResize(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int g = gene16(p.p1);
  if (g == 0) {
    a.copyTo(d);
    return;
  }
  const double z = std::exp2(g / 8.0);  // zoom factor in [1/4, 4]
  if (g > 0) {  // zoom in: the centred 1/z region fills the image
    const int w = std::max(1, int(std::lround(a.cols / z)));
    const int h = std::max(1, int(std::lround(a.rows / z)));
    cv::resize(a(cv::Rect((a.cols - w) / 2, (a.rows - h) / 2, w, h)), d, a.size(), 0, 0,
               cv::INTER_LINEAR);
    return;
  }
  // zoom out: shrink, centre, replicate the edges around it
  const int w = std::max(1, int(std::lround(a.cols * z)));
  const int h = std::max(1, int(std::lround(a.rows * z)));
  cv::resize(a, s.t[2], cv::Size(w, h), 0, 0, cv::INTER_AREA);
  const int left = (a.cols - w) / 2, top = (a.rows - h) / 2;
  cv::copyMakeBorder(s.t[2], d, top, a.rows - h - top, left, a.cols - w - left,
                     cv::BORDER_REPLICATE);
}

// Forward / inverse DCT (orthonormal, cv::dct) on a copy padded (edge replicated) to even
// sizes whose halves are DFT-friendly, cropped back to a's size.
void dctPadded(const cv::Mat& a, int flags, cv::Mat& d, Scratch& s) {
  const int w = 2 * cv::getOptimalDFTSize((a.cols + 1) / 2);
  const int h = 2 * cv::getOptimalDFTSize((a.rows + 1) / 2);
  if (w == a.cols && h == a.rows) {
    cv::dct(a, d, flags);
    return;
  }
  cv::copyMakeBorder(a, s.t[0], 0, h - a.rows, 0, w - a.cols, cv::BORDER_REPLICATE);
  cv::dct(s.t[0], s.t[1], flags);
  s.t[1](cv::Rect(0, 0, a.cols, a.rows)).copyTo(d);
}
void kDctFwd(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  dctPadded(a, 0, d, s);
}
void kDctInv(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  dctPadded(a, cv::DCT_INVERSE, d, s);
}

// ---- detectors (8-bit, reduced resolution) ------------------------------------------------

void kCanny(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  // At <= 160 columns: hysteresis on a noisy full-resolution image costs milliseconds.
  const int f = smallFactor(a, kSmallWidth);
  downsample(a, f, s.t[2]);
  to8u(s.t[2], s.t[3]);
  const double low = 8.0 * radius(p.p1);
  const double high = low + 8.0 * radius(p.p2) + 8.0;
  cv::Canny(s.t[3], s.t[4], low, high, 3);
  if (f > 1) {
    cv::resize(s.t[4], s.t[5], a.size(), 0, 0, cv::INTER_NEAREST);
    s.t[5].convertTo(d, CV_32F);
  } else {
    s.t[4].convertTo(d, CV_32F);
  }
}

void kFindCircles(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  // HOUGH_GRADIENT_ALT at <= 80 columns: plain HOUGH_GRADIENT takes hundreds of milliseconds
  // on noise or texture (it checks every candidate centre against every edge pixel).
  const int f = smallFactor(a, kTinyWidth);
  downsample(a, f, s.t[2]);
  to8u(s.t[2], s.t[3]);
  const cv::Mat& img = s.t[3];
  zeros(d, a.size());
  if (img.cols < 8 || img.rows < 8) return;
  std::vector<cv::Vec3f> circles;
  const double cannyHigh = 40.0 + 5.0 * (gene16(p.p1) + 16);  // [40, 200]
  const double perfectness = 0.5 + 0.025 * radius(p.p2);     // [0.5, 0.9]
  const int maxRadius = std::max(4, std::min(img.cols, img.rows) / 3);
  cv::HoughCircles(img, circles, cv::HOUGH_GRADIENT_ALT, 1.5, std::max(4, img.rows / 8),
                   cannyHigh, perfectness, 2, maxRadius);
  const std::size_t n = std::min<std::size_t>(circles.size(), 32);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point c(int(std::lround(circles[i][0] * f)), int(std::lround(circles[i][1] * f)));
    cv::circle(d, c, std::max(1, int(std::lround(circles[i][2] * f))), cv::Scalar::all(255),
               cv::FILLED);
  }
}

void kFindShapes(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const double mean = cv::mean(a)[0];
  cv::compare(a, mean, s.t[5], cv::CMP_GT);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(s.t[5], contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  const double minArea = double(radius(p.p1)) * radius(p.p1);
  std::vector<std::vector<cv::Point>> kept;
  for (auto& c : contours)
    if (cv::contourArea(c) >= minArea) kept.push_back(std::move(c));
  zeros(d, a.size());
  if (!kept.empty()) cv::drawContours(d, kept, -1, cv::Scalar::all(255), cv::FILLED);
}

void kGoodFeatures(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int f = smallFactor(a, kSmallWidth);
  downsample(a, f, s.t[2]);
  to8u(s.t[2], s.t[3]);
  zeros(d, a.size());
  if (s.t[3].cols < 3 || s.t[3].rows < 3) return;
  std::vector<cv::Point2f> corners;
  const int maxCorners = 10 + 2 * (gene16(p.p1) + 16);  // [10, 74]
  const double quality = 0.01 * (radius(p.p2) + 1);     // [0.01, 0.17]
  cv::goodFeaturesToTrack(s.t[3], corners, maxCorners, quality, 3.0);
  const int r = std::max(2, 2 * f);
  for (const auto& c : corners)
    cv::circle(d, cv::Point(int(std::lround(c.x * f)), int(std::lround(c.y * f))), r,
               cv::Scalar::all(255), cv::FILLED);
}

void kSift(const cv::Mat& a, const cv::Mat&, const Params& p, cv::Mat& d, Scratch& s) {
  const int f = smallFactor(a, kTinyWidth);
  downsample(a, f, s.t[2]);
  to8u(s.t[2], s.t[3]);
  zeros(d, a.size());
  if (s.t[3].cols < 8 || s.t[3].rows < 8) return;
  thread_local cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kps;
  sift->detect(s.t[3], kps);
  // SIFT merges per-thread results in any order: sort by a total order so the kept set and
  // the drawing order are the same on every run.
  std::sort(kps.begin(), kps.end(), [](const cv::KeyPoint& x, const cv::KeyPoint& y) {
    if (x.response != y.response) return x.response > y.response;
    if (x.pt.y != y.pt.y) return x.pt.y < y.pt.y;
    if (x.pt.x != y.pt.x) return x.pt.x < y.pt.x;
    if (x.size != y.size) return x.size < y.size;
    return x.octave < y.octave;
  });
  const std::size_t n = std::min<std::size_t>(kps.size(), std::size_t(16 + 2 * radius(p.p1)));
  if (n == 0 || !(kps[0].response > 0.0f)) return;
  const float best = kps[0].response;
  // Weakest first so that the strongest disc wins where discs overlap.
  for (std::size_t i = n; i-- > 0;) {
    const auto& k = kps[i];
    const int r = std::clamp(int(std::lround(0.5 * k.size * f)), 1, 4 * f + 4);
    cv::circle(d, cv::Point(int(std::lround(k.pt.x * f)), int(std::lround(k.pt.y * f))), r,
               cv::Scalar::all(255.0 * k.response / best), cv::FILLED);
  }
}

void kGrabCut(const cv::Mat& a, const cv::Mat&, const Params&, cv::Mat& d, Scratch& s) {
  // At <= 32 columns (GMM + graph cut cost grows fast), mask seeded from a > mean(a) as probable
  // fore-/background, 1 iteration.
  const int f = smallFactor(a, kGrabCutWidth);
  const cv::Size small(std::max(1, a.cols / f), std::max(1, a.rows / f));
  cv::resize(a, s.t[0], small, 0, 0, cv::INTER_AREA);
  const double mean = cv::mean(s.t[0])[0];
  cv::compare(s.t[0], mean, s.t[1], cv::CMP_GT);  // 255 = seed foreground
  const int fg = cv::countNonZero(s.t[1]);
  const int bg = int(s.t[1].total()) - fg;
  // Each GMM has 5 components: k-means needs at least 5 samples per class.
  if (fg >= 5 && bg >= 5) {
    to8u(s.t[0], s.t[2]);
    cv::cvtColor(s.t[2], s.t[3], cv::COLOR_GRAY2BGR);
    s.t[1].convertTo(s.t[4], CV_8U, 1.0 / 255.0, cv::GC_PR_BGD);  // 2 or 3 (GC_PR_FGD)
    cv::Mat bgdModel, fgdModel;
    // grabCut's k-means seeds from cv::theRNG(): fix it for determinism, restore after.
    cv::RNG& rng = cv::theRNG();
    const std::uint64_t saved = rng.state;
    rng.state = 0x9e3779b97f4a7c15ull;
    try {
      cv::grabCut(s.t[3], s.t[4], cv::Rect(), bgdModel, fgdModel, 1, cv::GC_INIT_WITH_MASK);
    } catch (...) {
      rng.state = saved;
      throw;
    }
    rng.state = saved;
    cv::bitwise_and(s.t[4], cv::Scalar::all(1), s.t[1]);  // GC_FGD = 1, GC_PR_FGD = 3
    s.t[1].convertTo(s.t[1], CV_8U, 255.0);
  }
  cv::resize(s.t[1], s.t[2], a.size(), 0, 0, cv::INTER_NEAREST);
  s.t[2].convertTo(d, CV_32F);
}

void kOpticFlow(const cv::Mat& a, const cv::Mat& b, const Params&, cv::Mat& d, Scratch& s) {
  // Farneback flow from b (previous) to a (next) at <= 80 columns; both images share one
  // 8-bit scaling so that brightness relations survive.
  const int f = smallFactor(a, kTinyWidth);
  downsample(a, f, s.t[0]);
  downsample(b, f, s.t[1]);
  double loA = 0, hiA = 0, loB = 0, hiB = 0;
  cv::minMaxLoc(s.t[0], &loA, &hiA);
  cv::minMaxLoc(s.t[1], &loB, &hiB);
  const double lo = std::min(loA, loB), hi = std::max(hiA, hiB);
  if (!(hi - lo > 1e-12) || s.t[0].cols < 8 || s.t[0].rows < 8) {
    zeros(d, a.size());
    return;
  }
  const double scale = 255.0 / (hi - lo);
  s.t[0].convertTo(s.t[2], CV_8U, scale, -lo * scale);
  s.t[1].convertTo(s.t[3], CV_8U, scale, -lo * scale);
  cv::calcOpticalFlowFarneback(s.t[3], s.t[2], s.t[4], 0.5, 1, 9, 2, 5, 1.1, 0);
  s.t[5].create(s.t[4].size(), CV_32FC1);
  for (int y = 0; y < s.t[4].rows; ++y) {
    const cv::Vec2f* fl = s.t[4].ptr<cv::Vec2f>(y);
    float* m = s.t[5].ptr<float>(y);
    for (int x = 0; x < s.t[4].cols; ++x)
      m[x] = float(f) * std::sqrt(fl[x][0] * fl[x][0] + fl[x][1] * fl[x][1]);
  }
  cv::resize(s.t[5], d, a.size(), 0, 0, cv::INTER_LINEAR);
}

// ---- the common wrapper -------------------------------------------------------------------

// How a kernel's result is kept finite within [-kLimit, kLimit].
enum class Range {
  kSanitise,  // the wrapper sanitises the result
  kSelf,      // the kernel sanitises its own result (fused into its last pass)
  kKeeps,     // from inputs within the range the result is within it: sanitised only when the
              // inputs are not known to be (`kernel`, not `kernelInRange`)
};

// Normalises the inputs (CV_32FC1, b of a's size, no aliasing with dst), runs the kernel,
// turns any exception into a zero image and sanitises the result as R says.
template <Impl F, Range R, bool kInRange>
void run(const cv::Mat& a0, const cv::Mat& b0, const Params& p, cv::Mat& dst, Scratch& s) {
  const cv::Size size = a0.size();
  if (a0.empty()) {
    dst.release();
    return;
  }
  try {
    cv::Mat a = a0, b = b0;  // headers only, unless a conversion is needed
    if (a.type() != CV_32FC1) {
      if (a.channels() != 1) cv::extractChannel(a0, a, 0);
      a.convertTo(a, CV_32F);
    }
    if (b.empty() || b.size() != size) {
      b = a;
    } else if (b.type() != CV_32FC1) {
      if (b.channels() != 1) cv::extractChannel(b0, b, 0);
      b.convertTo(b, CV_32F);
    }
    if (overlaps(dst, a) || overlaps(dst, b)) {
      cv::Mat out;
      F(a, b, p, out, s);
      dst = out;
    } else {
      F(a, b, p, dst, s);
    }
    if (dst.size() != size || dst.type() != CV_32FC1) zeros(dst, size);
  } catch (...) {  // cv::Exception, std::bad_alloc: never let an exception leave a kernel
    try {
      dst = cv::Mat();
      zeros(dst, size);
    } catch (...) {
      dst = cv::Mat();
    }
  }
  if constexpr (R == Range::kSanitise || (R == Range::kKeeps && !kInRange)) sanitize(dst);
}

// Each kernel's Range; kSanitise unless listed below.
template <Impl F>
constexpr Range kRangeOf = Range::kSanitise;

template <Impl F>
constexpr FunctionInfo entry(const char* name, unsigned uses) {
  return {name, uses, run<F, kRangeOf<F>, false>, run<F, kRangeOf<F>, true>};
}
// The kernel with the sanitising `kernel` behaviour (the named wrappers of exported code).
template <Impl F>
void runChecked(const cv::Mat& a, const cv::Mat& b, const Params& p, cv::Mat& dst, Scratch& s) {
  run<F, kRangeOf<F>, false>(a, b, p, dst, s);
}

constexpr unsigned A = kUsesA, B = kUsesB, P0 = kUsesP0, P1 = kUsesP1, P2 = kUsesP2,
                   GF = kUsesGaborFreq, GO = kUsesGaborOrient, INP = kInputSelect;

// kSelf: the kernel sanitises its own last pass. kKeeps: its result lies within the range of
// its inputs (a selection, an order statistic or a convex mean of them), within a fixed range
// (0 / 255 masks, [0, 255], [-1, 1], log and sqrt of [0, kLimit]) or is clamped (const).
template <> constexpr Range kRangeOf<kAbsdiff> = Range::kSelf;
template <> constexpr Range kRangeOf<kAdd> = Range::kSelf;
template <> constexpr Range kRangeOf<kAvg> = Range::kKeeps;
template <> constexpr Range kRangeOf<kCanny> = Range::kKeeps;
template <> constexpr Range kRangeOf<kDilate> = Range::kKeeps;
template <> constexpr Range kRangeOf<kErode> = Range::kKeeps;
template <> constexpr Range kRangeOf<kFindCircles> = Range::kKeeps;
template <> constexpr Range kRangeOf<kFindShapes> = Range::kKeeps;
template <> constexpr Range kRangeOf<kGoodFeatures> = Range::kKeeps;
template <> constexpr Range kRangeOf<kGrabCut> = Range::kKeeps;
template <> constexpr Range kRangeOf<kLocalMax> = Range::kKeeps;
template <> constexpr Range kRangeOf<kLocalMin> = Range::kKeeps;
template <> constexpr Range kRangeOf<kLocalNormalize> = Range::kSelf;
template <> constexpr Range kRangeOf<kLog> = Range::kKeeps;
template <> constexpr Range kRangeOf<kMax> = Range::kKeeps;
template <> constexpr Range kRangeOf<kMin> = Range::kKeeps;
template <> constexpr Range kRangeOf<kMul> = Range::kSelf;
template <> constexpr Range kRangeOf<kNearestNeighbourImg> = Range::kKeeps;
template <> constexpr Range kRangeOf<kNormalize> = Range::kKeeps;
template <> constexpr Range kRangeOf<kNormalizeImage> = Range::kKeeps;
template <> constexpr Range kRangeOf<kPow> = Range::kSelf;
template <> constexpr Range kRangeOf<kBlackHat> = Range::kSelf;
template <> constexpr Range kRangeOf<kGradient> = Range::kSelf;
template <> constexpr Range kRangeOf<kTopHat> = Range::kSelf;
template <> constexpr Range kRangeOf<kShift> = Range::kKeeps;
template <> constexpr Range kRangeOf<kShiftDown> = Range::kKeeps;
template <> constexpr Range kRangeOf<kShiftLeft> = Range::kKeeps;
template <> constexpr Range kRangeOf<kShiftRight> = Range::kKeeps;
template <> constexpr Range kRangeOf<kShiftUp> = Range::kKeeps;
template <> constexpr Range kRangeOf<kSmoothMedian> = Range::kKeeps;
template <> constexpr Range kRangeOf<kSqrt> = Range::kKeeps;
template <> constexpr Range kRangeOf<kSub> = Range::kSelf;
template <> constexpr Range kRangeOf<kThreshold> = Range::kKeeps;
template <> constexpr Range kRangeOf<kThresholdInv> = Range::kKeeps;
template <> constexpr Range kRangeOf<kClose> = Range::kKeeps;
template <> constexpr Range kRangeOf<kOpen> = Range::kKeeps;
template <> constexpr Range kRangeOf<kConst> = Range::kKeeps;

// Order: Table I, then "const" and the input-selection functions. The genome stores function
// names in JSON, so this order only needs to match resources/cgp-functions.tsv.
const FunctionInfo kFunctions[] = {
    entry<kAbsdiff>("absdiff", A | B),
    entry<kAdd>("add", A | B),
    entry<kAddc>("addc", A | P0),
    entry<kAvg>("avg", A | B),
    entry<kCanny>("canny", A | P1 | P2),
    entry<kDctFwd>("dCTFwdReal", A),
    entry<kDctInv>("dCTInvReal", A),
    entry<kDilate>("dilate", A | P1),
    entry<kDiv>("div", A | B),
    entry<kErode>("erode", A | P1),
    entry<kExp>("exp", A),
    entry<kFindCircles>("findCircles", A | P1 | P2),
    entry<kFindShapes>("findShapes", A | P1),
    entry<kGabor>("gabor", A | GF | GO),
    entry<kGauss>("gauss", A | P1),
    entry<kGoodFeatures>("goodFeaturesToTrack", A | P1 | P2),
    entry<kGrabCut>("grabCut", A),
    entry<kLaplace>("laplace", A | P1),
    entry<kLocalAvg>("localAvg", A | P1),
    entry<kLocalMax>("localMax", A | P1 | P2),
    entry<kLocalMin>("localMin", A | P1 | P2),
    entry<kLocalNormalize>("localNormalize", A | P1),
    entry<kLog>("log", A),
    entry<kMax>("max", A | B),
    entry<kMin>("min", A | B),
    entry<kMul>("mul", A | B),
    entry<kMulc>("mulc", A | P0),
    entry<kNearestNeighbourImg>("nearestNeighbourImg", A | P1),
    entry<kNormalize>("normalize", A),
    entry<kNormalize2>("normalize2", A),
    entry<kNormalizeImage>("normalizeImage", A),
    entry<kOpticFlow>("opticFlow", A | B),
    entry<kPow>("pow", A | P0),
    entry<kPyrDown>("pyrDown", A),
    entry<kPyrUp>("pyrUp", A),
    entry<kReScale>("reScale", A | P1),
    entry<kResize>("resize", A | P1),
    entry<kResizeThenGabor>("resizeThenGabor", A | GF | GO),
    entry<kRunConvolutionKernel>("runConvolutionKernel", A | P1),
    entry<kSift>("sIFTa", A | P1),
    entry<kShift>("shift", A | P1 | P2),
    entry<kShiftDown>("shiftDown", A),
    entry<kShiftLeft>("shiftLeft", A),
    entry<kShiftRight>("shiftRight", A),
    entry<kShiftUp>("shiftUp", A),
    entry<kSmoothBilateral>("smoothBilataral", A | P1 | P2),
    entry<kSmoothBlur>("smoothBlur", A | P1 | P2),
    entry<kSmoothMedian>("smoothMedian", A | P1),
    entry<kSobel>("sobel", A | P1),
    entry<kSobelx>("sobelx", A | P1),
    entry<kSobely>("sobely", A | P1),
    entry<kSqrt>("sqrt", A),
    entry<kSub>("sub", A | B),
    entry<kSubc>("subc", A | P0),
    entry<kThreshold>("threshold", A | P0),
    entry<kThresholdInv>("thresholdInv", A | P0),
    entry<kUnsharpen>("unsharpen", A | P1),
    entry<kBlackHat>("MorphologyBlackHat", A | P1),
    entry<kClose>("MorphologyClose", A | P1),
    entry<kGradient>("MorphologyGradient", A | P1),
    entry<kOpen>("MorphologyOpen", A | P1),
    entry<kTopHat>("MorphologyTopHat", A | P1),
    entry<kConst>("const", P0),
    {"INP", INP, nullptr, nullptr},
    {"INPP", INP, nullptr, nullptr},
    {"SKIP", INP | P1, nullptr, nullptr},
};
constexpr int kFunctionCount = int(sizeof(kFunctions) / sizeof(kFunctions[0]));

Scratch& threadScratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

const FunctionInfo* functions() { return kFunctions; }
int functionCount() { return kFunctionCount; }

int findFunction(std::string_view name) {
  for (int i = 0; i < kFunctionCount; ++i)
    if (name == kFunctions[i].name) return i;
  return -1;
}

namespace {
// True when every value of the row is finite and within [-kLimit, kLimit] (NaN fails |v| <= L).
bool rowInRange(const float* p, int cols) {
  int x = 0;
  bool ok = true;
#if CV_SIMD128
  const cv::v_float32x4 hi = cv::v_setall_f32(kLimit);
  cv::v_float32x4 all = cv::v_reinterpret_as_f32(cv::v_setall_s32(-1));
  for (; x + 4 <= cols; x += 4) all = all & (cv::v_abs(cv::v_load(p + x)) <= hi);
  ok = cv::v_check_all(cv::v_reinterpret_as_s32(all));
#endif
  for (; x < cols; ++x) ok = ok && std::abs(p[x]) <= kLimit;
  return ok;
}
void sanitizeRow(float* p, int cols) {
  int x = 0;
#if CV_SIMD128
  // OpenCV universal intrinsics: fast whatever the exported code's optimisation flags.
  for (; x + 4 <= cols; x += 4) cv::v_store(p + x, clampValue(cv::v_load(p + x)));
#endif
  for (; x < cols; ++x) p[x] = clampValue(p[x]);
}
}  // namespace

void sanitize(cv::Mat& m) {
  if (m.empty() || m.depth() != CV_32F) return;
  const int cols = m.cols * m.channels();
  // Results are nearly always within the range already: rows are only read until one is not,
  // and written from there on.
  int y = 0;
  while (y < m.rows && rowInRange(m.ptr<float>(y), cols)) ++y;
  for (; y < m.rows; ++y) sanitizeRow(m.ptr<float>(y), cols);
}

bool selectInput(int index, const Params& p, int& ptr, int& selected) {
  if (index < 0 || index >= kFunctionCount || !(kFunctions[index].uses & kInputSelect))
    return false;
  const auto wrap = [](int v) { return ((v % kInputCount) + kInputCount) % kInputCount; };
  const std::string_view name = kFunctions[index].name;
  ptr = wrap(ptr);
  if (name == "INP") {
    selected = ptr;
    ptr = wrap(ptr + 1);
  } else if (name == "INPP") {
    selected = ptr;
    ptr = wrap(ptr - 1);
  } else {  // SKIP
    ptr = wrap(ptr + p.p1);
    selected = ptr;
  }
  return true;
}

void splitInputs8(const cv::Mat& image8u, cv::Size working, std::array<cv::Mat, 7>& out) {
  for (auto& m : out) m.release();
  if (image8u.empty()) return;
  try {
    cv::Mat img = image8u;
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
    if (!working.empty() && working != img.size())
      cv::resize(img, img, working, 0, 0, cv::INTER_AREA);
    if (img.channels() == 1) {
      const cv::Mat grey = img.clone();  // never the caller's pixels
      const cv::Mat zeros = cv::Mat::zeros(img.size(), CV_8UC1);
      out = {grey, grey, grey, grey, zeros, zeros, grey};
      return;
    }
    if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
    if (img.channels() != 3) return;
    cv::cvtColor(img, out[0], cv::COLOR_BGR2GRAY);
    cv::Mat bgr[3];
    cv::split(img, bgr);
    out[1] = bgr[2];
    out[2] = bgr[1];
    out[3] = bgr[0];
    cv::Mat hsv;
    cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
    cv::Mat ch[3];
    cv::split(hsv, ch);
    out[4] = ch[0];
    out[5] = ch[1];
    out[6] = ch[2];
  } catch (...) {
    for (auto& m : out) m.release();
  }
}

void inputToFloat(const cv::Mat& plane, int k, cv::Mat& out) {
  if (plane.depth() == CV_32F) {
    out = plane;
    return;
  }
  plane.convertTo(out, CV_32F, k == 4 ? 255.0 / 180.0 : 1.0);  // OpenCV hue is [0, 180)
}

cv::Mat toEightBit(const cv::Mat& in) {
  cv::Mat m = in;
  if (m.depth() == CV_16U) {
    m.convertTo(m, CV_8U, 1.0 / 257.0);
  } else if (m.depth() == CV_32F || m.depth() == CV_64F) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(m.reshape(1), &lo, &hi);
    const double scale = hi <= 1.0 ? 255.0 : 1.0;  // [0, 1] float files are common
    m.convertTo(m, CV_8U, scale);
  } else if (m.depth() != CV_8U) {
    m.convertTo(m, CV_8U);
  }
  if (m.channels() == 4) {
    cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  } else if (m.channels() == 2) {
    cv::extractChannel(m, m, 0);
  }
  return m;
}

std::string pageName(const std::string& stem, int index, int count) {
  if (count <= 1) return stem;
  const std::string number = std::to_string(index + 1);
  const std::size_t width = std::max<std::size_t>(3, std::to_string(count).size());
  return stem + "_" + std::string(width > number.size() ? width - number.size() : 0, '0') + number;
}

void splitInputs(const cv::Mat& image8u, cv::Size working, std::array<cv::Mat, 7>& out) {
  std::array<cv::Mat, 7> planes;
  splitInputs8(image8u, working, planes);
  for (auto& m : out) m.release();
  if (planes[0].empty()) return;
  try {
    for (int k = 0; k < 7; ++k) inputToFloat(planes[static_cast<size_t>(k)], k, out[static_cast<size_t>(k)]);
  } catch (...) {
    for (auto& m : out) m.release();
  }
}

std::vector<ObjectShape> objectShapes(const cv::Mat& mask8u, cv::Mat& labels) {
  labels.release();
  if (mask8u.empty()) return {};
  CV_Assert(mask8u.type() == CV_8UC1);
  const int n = cv::connectedComponents(mask8u, labels, 8, CV_32S);
  if (n <= 1) return {};
  cv::Mat dist;
  cv::distanceTransform(mask8u, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  struct Sums {
    double n = 0, x = 0, y = 0, xx = 0, yy = 0, xy = 0;
    float maxDist = 0.0f;
  };
  std::vector<Sums> sums(static_cast<size_t>(n));
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const float* d = dist.ptr<float>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] == 0) continue;
      Sums& s = sums[static_cast<size_t>(l[x])];
      s.n += 1;
      s.x += x;
      s.y += y;
      s.xx += double(x) * x;
      s.yy += double(y) * y;
      s.xy += double(x) * y;
      s.maxDist = std::max(s.maxDist, d[x]);
    }
  }
  std::vector<ObjectShape> shapes(static_cast<size_t>(n - 1));
  for (int k = 1; k < n; ++k) {
    const Sums& s = sums[static_cast<size_t>(k)];
    ObjectShape& o = shapes[static_cast<size_t>(k - 1)];
    o.area = s.n;
    o.width = 2.0 * double(s.maxDist);
    const double mx = s.x / s.n, my = s.y / s.n;
    // A pixel is a unit square: its own variance 1/12 along each axis keeps a line's minor axis > 0.
    const double a = s.xx / s.n - mx * mx + 1.0 / 12.0, b = s.yy / s.n - my * my + 1.0 / 12.0;
    const double c = s.xy / s.n - mx * my;
    const double half = (a + b) / 2.0, disc = std::sqrt(std::max(0.0, half * half - (a * b - c * c)));
    const double major = half + disc, minor = std::max(half - disc, 1.0 / 12.0);
    o.elongation = std::sqrt(major / minor);
  }
  return shapes;
}

void growMask(cv::Mat& mask8u, int steps) {
  if (steps == 0 || mask8u.empty()) return;
  const cv::Mat cross = cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3));
  // OpenCV's default border for morphology: outside the image never wins the max or the min.
  if (steps > 0)
    cv::dilate(mask8u, mask8u, cross, cv::Point(-1, -1), steps);
  else
    cv::erode(mask8u, mask8u, cross, cv::Point(-1, -1), -steps);
}

void keepObjects(cv::Mat& mask8u, const ObjectBounds& bounds) {
  if (mask8u.empty()) return;
  if (bounds.dropsComponents()) dropObjects(mask8u, bounds);
  growMask(mask8u, bounds.grow);
}

void dropObjects(cv::Mat& mask8u, const ObjectBounds& bounds) {
  cv::Mat labels;
  const std::vector<ObjectShape> shapes = objectShapes(mask8u, labels);
  std::vector<unsigned char> keep(shapes.size() + 1, 0);
  for (size_t k = 0; k < shapes.size(); ++k) keep[k + 1] = bounds.keeps(shapes[k]) ? 255 : 0;
  for (int y = 0; y < mask8u.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    unsigned char* m = mask8u.ptr<unsigned char>(y);
    for (int x = 0; x < mask8u.cols; ++x) m[x] = keep[static_cast<size_t>(l[x])];
  }
}

namespace fn {

#define CGPRT_FN_A(name, impl)                                   \
  cv::Mat name(const cv::Mat& a, const Params& p) {              \
    cv::Mat d;                                                   \
    runChecked<impl>(a, cv::Mat(), p, d, threadScratch());       \
    return d;                                                    \
  }
#define CGPRT_FN_AB(name, impl)                                  \
  cv::Mat name(const cv::Mat& a, const cv::Mat& b, const Params& p) { \
    cv::Mat d;                                                   \
    runChecked<impl>(a, b, p, d, threadScratch());               \
    return d;                                                    \
  }

CGPRT_FN_AB(absdiff, kAbsdiff)
CGPRT_FN_AB(add, kAdd)
CGPRT_FN_A(addc, kAddc)
CGPRT_FN_AB(avg, kAvg)
CGPRT_FN_A(canny, kCanny)
CGPRT_FN_A(dCTFwdReal, kDctFwd)
CGPRT_FN_A(dCTInvReal, kDctInv)
CGPRT_FN_A(dilate, kDilate)
CGPRT_FN_AB(div, kDiv)
CGPRT_FN_A(erode, kErode)
CGPRT_FN_A(exp, kExp)
CGPRT_FN_A(findCircles, kFindCircles)
CGPRT_FN_A(findShapes, kFindShapes)
CGPRT_FN_A(gabor, kGabor)
CGPRT_FN_A(gauss, kGauss)
CGPRT_FN_A(goodFeaturesToTrack, kGoodFeatures)
CGPRT_FN_A(grabCut, kGrabCut)
CGPRT_FN_A(laplace, kLaplace)
CGPRT_FN_A(localAvg, kLocalAvg)
CGPRT_FN_A(localMax, kLocalMax)
CGPRT_FN_A(localMin, kLocalMin)
CGPRT_FN_A(localNormalize, kLocalNormalize)
CGPRT_FN_A(log, kLog)
CGPRT_FN_AB(max, kMax)
CGPRT_FN_AB(min, kMin)
CGPRT_FN_AB(mul, kMul)
CGPRT_FN_A(mulc, kMulc)
CGPRT_FN_A(nearestNeighbourImg, kNearestNeighbourImg)
CGPRT_FN_A(normalize, kNormalize)
CGPRT_FN_A(normalize2, kNormalize2)
CGPRT_FN_A(normalizeImage, kNormalizeImage)
CGPRT_FN_AB(opticFlow, kOpticFlow)
CGPRT_FN_A(pow, kPow)
CGPRT_FN_A(pyrDown, kPyrDown)
CGPRT_FN_A(pyrUp, kPyrUp)
CGPRT_FN_A(reScale, kReScale)
CGPRT_FN_A(resize, kResize)
CGPRT_FN_A(resizeThenGabor, kResizeThenGabor)
CGPRT_FN_A(runConvolutionKernel, kRunConvolutionKernel)
CGPRT_FN_A(sIFTa, kSift)
CGPRT_FN_A(shift, kShift)
CGPRT_FN_A(shiftDown, kShiftDown)
CGPRT_FN_A(shiftLeft, kShiftLeft)
CGPRT_FN_A(shiftRight, kShiftRight)
CGPRT_FN_A(shiftUp, kShiftUp)
CGPRT_FN_A(smoothBilataral, kSmoothBilateral)
CGPRT_FN_A(smoothBlur, kSmoothBlur)
CGPRT_FN_A(smoothMedian, kSmoothMedian)
CGPRT_FN_A(sobel, kSobel)
CGPRT_FN_A(sobelx, kSobelx)
CGPRT_FN_A(sobely, kSobely)
CGPRT_FN_A(sqrt, kSqrt)
CGPRT_FN_AB(sub, kSub)
CGPRT_FN_A(subc, kSubc)
CGPRT_FN_A(threshold, kThreshold)
CGPRT_FN_A(thresholdInv, kThresholdInv)
CGPRT_FN_A(unsharpen, kUnsharpen)
CGPRT_FN_A(MorphologyBlackHat, kBlackHat)
CGPRT_FN_A(MorphologyClose, kClose)
CGPRT_FN_A(MorphologyGradient, kGradient)
CGPRT_FN_A(MorphologyOpen, kOpen)
CGPRT_FN_A(MorphologyTopHat, kTopHat)

#undef CGPRT_FN_A
#undef CGPRT_FN_AB

cv::Mat constant(cv::Size size, const Params& p) {
  cv::Mat d;
  if (size.width <= 0 || size.height <= 0) return d;
  const cv::Mat shape(size, CV_32FC1);  // only its size is read
  runChecked<kConst>(shape, cv::Mat(), p, d, threadScratch());
  return d;
}

}  // namespace fn

}  // namespace cgprt
