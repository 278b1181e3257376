// Why two histogram levels: one fixed bin width fails on outputs with outliers (a few pixels
// at 1e6 leave every other pixel in bin 0); the second level re-bins the two bins around the
// first level's best cut. The score the evaluator reports is recounted exactly at the chosen
// threshold, so the histogram only has to choose well, not count exactly.
#include <handeye/cgp/threshold.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace handeye::cgp {
namespace {

constexpr int kBins = 1024;

struct Histogram {
  std::array<std::int64_t, kBins> fg{}, all{};
  std::int64_t fgBelow = 0, allBelow = 0, fgAbove = 0, allAbove = 0;
};

// Counts pixels of [lo, hi) into kBins bins; below lo / at or above hi into the outer counts.
void count(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks, double lo,
           double hi, Histogram& h) {
  const double scale = kBins / (hi - lo);
  for (size_t k = 0; k < outputs.size(); ++k) {
    const cv::Mat& out = *outputs[k];
    const cv::Mat& mask = *masks[k];
    for (int y = 0; y < out.rows; ++y) {
      const float* o = out.ptr<float>(y);
      const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < out.cols; ++x) {
        const double v = o[x];
        const int t = m[x] != 0;
        if (!std::isfinite(v)) continue;
        if (v < lo) {
          h.fgBelow += t;
          ++h.allBelow;
        } else if (v >= hi) {
          h.fgAbove += t;
          ++h.allAbove;
        } else {
          const int b = std::min(kBins - 1, static_cast<int>((v - lo) * scale));
          h.fg[static_cast<size_t>(b)] += t;
          ++h.all[static_cast<size_t>(b)];
        }
      }
    }
  }
}

double absMcc(double tp, double pred, double pos, double n) {
  const double fp = pred - tp, fn = pos - tp, tn = n - pred - fn;
  const double d = pred * pos * (n - pred) * (n - pos);
  return d > 0 ? std::fabs(tp * tn - fp * fn) / std::sqrt(d) : 0.0;
}

// Best cut index c in [0, kBins]: foreground = bins >= c plus everything above.
int bestCut(const Histogram& h, double& bestMcc) {
  std::int64_t pos = h.fgBelow + h.fgAbove, n = h.allBelow + h.allAbove;
  for (int b = 0; b < kBins; ++b) {
    pos += h.fg[static_cast<size_t>(b)];
    n += h.all[static_cast<size_t>(b)];
  }
  std::int64_t tp = h.fgAbove, pred = h.allAbove;
  int best = kBins;
  bestMcc = absMcc(double(tp), double(pred), double(pos), double(n));
  for (int c = kBins - 1; c >= 0; --c) {
    tp += h.fg[static_cast<size_t>(c)];
    pred += h.all[static_cast<size_t>(c)];
    const double m = absMcc(double(tp), double(pred), double(pos), double(n));
    if (m > bestMcc) {
      bestMcc = m;
      best = c;
    }
  }
  return best;
}

}  // namespace

double bestThreshold(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const cv::Mat* o : outputs)
    for (int y = 0; y < o->rows; ++y) {
      const float* p = o->ptr<float>(y);
      for (int x = 0; x < o->cols; ++x)
        if (std::isfinite(p[x])) {
          lo = std::min(lo, double(p[x]));
          hi = std::max(hi, double(p[x]));
        }
    }
  if (!(lo < hi)) return std::isfinite(lo) ? lo : 0.0;
  // Level 1 over [lo, hi] (hi nudged up so the maximum falls in the last bin).
  const double top = std::nextafter(hi, std::numeric_limits<double>::infinity());
  Histogram h1;
  count(outputs, masks, lo, top, h1);
  double m1 = 0;
  const int c1 = bestCut(h1, m1);
  const double w1 = (top - lo) / kBins;
  // Level 2 over the bins on either side of the cut.
  const double lo2 = lo + std::max(0, c1 - 1) * w1, hi2 = lo + std::min(kBins, c1 + 1) * w1;
  double cut = lo + c1 * w1;
  if (hi2 > lo2) {
    Histogram h2;
    count(outputs, masks, lo2, hi2, h2);
    double m2 = 0;
    const int c2 = bestCut(h2, m2);
    if (m2 >= m1) cut = lo2 + c2 * (hi2 - lo2) / kBins;
  }
  // Foreground is v >= cut; as `v > t`, t is the largest float below the cut.
  float t = static_cast<float>(cut);
  if (static_cast<double>(t) >= cut) t = std::nextafter(t, -std::numeric_limits<float>::infinity());
  return static_cast<double>(t);
}

}  // namespace handeye::cgp
