// Why two histogram levels: one fixed bin width fails on outputs with outliers (a few pixels
// at 1e6 leave every other pixel in bin 0); the second level re-bins the two bins around the
// first level's best cut. The score the evaluator reports is recounted exactly at the chosen
// threshold, so the histogram only has to choose well, not count exactly.
#include <handeye/cgp/threshold.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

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

// Best cut position in bins (foreground = bins >= the cut plus everything above). Where several
// neighbouring cuts score the same best MCC (empty bins between the classes), the middle of
// them: the cut with the widest margin on both sides, which generalises best to new images.
double bestCut(const Histogram& h, double& bestMcc) {
  std::int64_t pos = h.fgBelow + h.fgAbove, n = h.allBelow + h.allAbove;
  for (int b = 0; b < kBins; ++b) {
    pos += h.fg[static_cast<size_t>(b)];
    n += h.all[static_cast<size_t>(b)];
  }
  std::int64_t tp = h.fgAbove, pred = h.allAbove;
  int high = kBins, low = kBins;
  bestMcc = absMcc(double(tp), double(pred), double(pos), double(n));
  for (int c = kBins - 1; c >= 0; --c) {
    tp += h.fg[static_cast<size_t>(c)];
    pred += h.all[static_cast<size_t>(c)];
    const double m = absMcc(double(tp), double(pred), double(pos), double(n));
    if (m > bestMcc) {
      bestMcc = m;
      high = low = c;
    } else if (m == bestMcc && low == c + 1 && h.all[static_cast<size_t>(c)] == 0) {
      low = c;
    }
  }
  return 0.5 * (low + high);
}

// The value at quantile q of v (v is reordered).
double quantile(std::vector<float>& v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

double bestThreshold(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks) {
  // The search range: from a subsample, the 1 % and 99 % quantiles of each class, so that a
  // few extreme pixels do not stretch the bins (cuts beyond them cannot score well anyway).
  std::vector<float> fgValues, bgValues;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t k = 0; k < outputs.size(); ++k) {
    const cv::Mat& o = *outputs[k];
    for (int y = 0; y < o.rows; ++y) {
      const float* p = o.ptr<float>(y);
      const std::uint8_t* m = masks[k]->ptr<std::uint8_t>(y);
      for (int x = 0; x < o.cols; ++x) {
        if (!std::isfinite(p[x])) continue;
        lo = std::min(lo, double(p[x]));
        hi = std::max(hi, double(p[x]));
        if (m[x] != 0)
          fgValues.push_back(p[x]);
        else if (((x + y) & 7) == 0)
          bgValues.push_back(p[x]);
      }
    }
  }
  if (!(lo < hi)) return std::isfinite(lo) ? lo : 0.0;
  if (!fgValues.empty() && !bgValues.empty()) {
    const double rlo = std::min(quantile(fgValues, 0.01), quantile(bgValues, 0.01));
    const double rhi = std::max(quantile(fgValues, 0.99), quantile(bgValues, 0.99));
    if (rlo < rhi) {
      lo = rlo;
      hi = rhi;
    }
  }
  // Level 1 over [lo, hi] (hi nudged up so the maximum falls in the last bin).
  const double top = std::nextafter(hi, std::numeric_limits<double>::infinity());
  Histogram h1;
  count(outputs, masks, lo, top, h1);
  double m1 = 0;
  const double c1 = bestCut(h1, m1);
  const double w1 = (top - lo) / kBins;
  double cut = lo + c1 * w1;
  // Level 2 over one bin on either side of the cut.
  const double lo2 = cut - w1, hi2 = cut + w1;
  if (hi2 > lo2) {
    Histogram h2;
    count(outputs, masks, lo2, hi2, h2);
    double m2 = 0;
    const double c2 = bestCut(h2, m2);
    if (m2 >= m1) cut = lo2 + c2 * (hi2 - lo2) / kBins;
  }
  // Foreground is v >= cut; as `v > t`, t is the largest float below the cut.
  float t = static_cast<float>(cut);
  if (static_cast<double>(t) >= cut) t = std::nextafter(t, -std::numeric_limits<float>::infinity());
  return static_cast<double>(t);
}

}  // namespace handeye::cgp
