// Keys: a float's bits, flipped so that unsigned order is numeric order (negative values have
// every bit inverted, non-negative ones the sign bit set). -0 is folded into +0 first, because
// `output > t` treats them alike. A bin is 2^14 consecutive keys.
#include <handeye/cgp/threshold.h>

#include <handeye/cgp/evaluator.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <opencv2/core/hal/intrin.hpp>

namespace handeye::cgp {
namespace {

constexpr int kShift = 14;
constexpr std::size_t kBinCount = std::size_t{1} << (32 - kShift);
constexpr std::uint32_t kSign = 0x80000000u;
// Bins are grouped in pages of 64 with a flag each, so that clearing and scanning skip the empty
// stretches: an output that crosses zero spans every exponent below its magnitude on both sides
// (about 136,000 bins), of which it fills a few thousand.
constexpr int kPageShift = 6;
constexpr std::size_t kPageSize = std::size_t{1} << kPageShift;
// Every bin has four lanes, side by side; pixel x of a row adds to lane x % 4. Runs of pixels in
// one bin (flat regions, saturated or binary outputs) would otherwise chain each add on the
// previous store to the same word; four lanes let four adds be in flight. A bin is the sum of
// its lanes.
constexpr std::size_t kLanes = 4;

inline std::uint32_t keyOf(std::uint32_t bits) { return (bits & kSign) ? ~bits : (bits | kSign); }
inline float valueOf(std::uint32_t key) {
  return std::bit_cast<float>((key & kSign) ? (key & ~kSign) : ~key);
}
// A bin: pixel count in the low 32 bits, foreground count in the high 32 bits.
inline std::int64_t binAll(std::uint64_t bin) { return static_cast<std::int64_t>(bin & 0xffffffffu); }
inline std::int64_t binFg(std::uint64_t bin) { return static_cast<std::int64_t>(bin >> 32); }
static_assert(kLanes == 4, "binAt() and the unrolled loop of add() name four lanes");
inline std::uint64_t binAt(const std::uint64_t* bins, std::size_t bin) {
  const std::uint64_t* l = bins + bin * kLanes;
  return (l[0] + l[1]) + (l[2] + l[3]);
}

double absMcc(double tp, double pred, double pos, double n) {
  const double fp = pred - tp, fn = pos - tp, tn = n - pred - fn;
  const double d = pred * pos * (n - pred) * (n - pos);
  return d > 0 ? std::fabs(tp * tn - fp * fn) / std::sqrt(d) : 0.0;
}

}  // namespace

// + the NaN bin (and its page)
ThresholdSearch::ThresholdSearch() : m_bins((kBinCount + 1) * kLanes), m_pages((kBinCount >> kPageShift) + 1) { reset(); }

void ThresholdSearch::reset() {
  if (m_minKey <= m_maxKey)
    for (std::size_t p = (m_minKey >> kShift) >> kPageShift; p <= (m_maxKey >> kShift) >> kPageShift; ++p) {
      if (!m_pages[p]) continue;
      std::fill_n(m_bins.begin() + static_cast<std::ptrdiff_t>((p << kPageShift) * kLanes), kPageSize * kLanes, 0);
      m_pages[p] = 0;
    }
  m_minKey = std::numeric_limits<std::uint32_t>::max();
  m_maxKey = 0;
  m_nanAll = m_nanFg = m_all = m_fg = 0;
}

void ThresholdSearch::add(const cv::Mat& output, const cv::Mat& mask) {
  CV_Assert(output.type() == CV_32FC1 && mask.type() == CV_8UC1 && output.size() == mask.size());
  // Two passes per row. First the bins and the key range, four pixels at a time (OpenCV's
  // universal intrinsics; NaN keys lie outside [key(-inf), key(+inf)] and go to the extra bin
  // kBinCount). Then the histogram, branch-free, one 64-bit add per pixel: count in the low
  // half, foreground in the high half.
  constexpr std::uint32_t kLowest = 0x007fffffu, kHighest = 0xff800000u;  // key(-inf), key(+inf)
  constexpr auto kNanBin = static_cast<std::uint32_t>(kBinCount);
  std::uint32_t lo = m_minKey, hi = m_maxKey;
  std::uint64_t* bins = m_bins.data();
  m_keys.resize(static_cast<std::size_t>(output.cols));
  std::uint32_t* index = m_keys.data();
  const int cols = output.cols;
  auto scalarBin = [&](float v, std::uint32_t& rowLo, std::uint32_t& rowHi) {
    const std::uint32_t key = keyOf(std::bit_cast<std::uint32_t>(v + 0.0f));  // -0 -> +0
    const bool finite = key >= kLowest && key <= kHighest;
    rowLo = std::min(rowLo, finite ? key : 0xffffffffu);
    rowHi = std::max(rowHi, finite ? key : 0u);
    return finite ? key >> kShift : kNanBin;
  };
  for (int y = 0; y < output.rows; ++y) {
    const float* o = output.ptr<float>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    std::uint32_t rowLo = 0xffffffffu, rowHi = 0;
    int x = 0;
#if CV_SIMD128
    {
      // The key range from the float range: keys are monotone in the value and -0 is folded,
      // so the smallest and largest non-NaN value give the smallest and largest key. Native
      // float min / max and compares (the unsigned ones are several instructions each without
      // SSE4.1). NaN compares unequal to itself and goes to the NaN bin.
      const cv::v_float32x4 zero = cv::v_setzero_f32();
      const cv::v_float32x4 inf = cv::v_setall_f32(std::numeric_limits<float>::infinity());
      const cv::v_float32x4 minusInf = cv::v_setall_f32(-std::numeric_limits<float>::infinity());
      const cv::v_uint32x4 sign = cv::v_setall_u32(kSign), nanBin = cv::v_setall_u32(kNanBin);
      cv::v_float32x4 vLo = inf, vHi = minusInf;
      for (; x + 4 <= cols; x += 4) {
        const cv::v_float32x4 v = cv::v_load(o + x) + zero;  // -0 -> +0
        const cv::v_float32x4 number = v == v;
        vLo = cv::v_min(vLo, cv::v_select(number, v, inf));
        vHi = cv::v_max(vHi, cv::v_select(number, v, minusInf));
        const cv::v_int32x4 bits = cv::v_reinterpret_as_s32(v);
        // keyOf: negative values have every bit inverted, the others the sign bit set.
        const cv::v_uint32x4 flip = cv::v_reinterpret_as_u32(bits >> 31) | sign;
        const cv::v_uint32x4 key = cv::v_reinterpret_as_u32(bits) ^ flip;
        cv::v_store(index + x, cv::v_select(cv::v_reinterpret_as_u32(number), key >> kShift, nanBin));
      }
      const float lo = cv::v_reduce_min(vLo), hi = cv::v_reduce_max(vHi);
      if (lo <= hi) {  // else every value was NaN (or there was none)
        rowLo = keyOf(std::bit_cast<std::uint32_t>(lo));
        rowHi = keyOf(std::bit_cast<std::uint32_t>(hi));
      }
    }
#endif
    for (; x < cols; ++x) index[x] = scalarBin(o[x], rowLo, rowHi);
    lo = std::min(lo, rowLo);
    hi = std::max(hi, rowHi);
    std::uint8_t* pages = m_pages.data();
    auto count = [&](int i, std::size_t lane) {
      bins[std::size_t{index[i]} * kLanes + lane] += 1u | (std::uint64_t{m[i] != 0} << 32);
      pages[index[i] >> kPageShift] = 1;
    };
    int i = 0;
    for (; i + 4 <= cols; i += 4) {
      count(i, 0);
      count(i + 1, 1);
      count(i + 2, 2);
      count(i + 3, 3);
    }
    for (; i < cols; ++i) count(i, static_cast<std::size_t>(i) % kLanes);
  }
  const std::uint64_t nan = binAt(bins, kNanBin);
  std::fill_n(bins + std::size_t{kNanBin} * kLanes, kLanes, 0);
  m_pages[kNanBin >> kPageShift] = 0;
  m_minKey = lo;
  m_maxKey = hi;
  m_nanAll += binAll(nan);
  m_nanFg += binFg(nan);
  m_all += static_cast<std::int64_t>(output.total());
  m_fg += cv::countNonZero(mask);
}

ThresholdSearch::Best ThresholdSearch::best() const {
  Best best;
  if (m_minKey > m_maxKey) return best;
  const std::size_t first = m_minKey >> kShift, last = m_maxKey >> kShift;
  const std::int64_t pos = m_fg, n = m_all;
  // Cut c: foreground = bins >= c. Start above the last bin (nothing foreground) and walk down.
  std::int64_t tp = 0, pred = 0, bestTp = 0, bestPred = 0;
  double bestMcc = 0.0;
  std::size_t high = last + 1, low = last + 1;
  for (std::size_t c = last + 1; c-- > first;) {
    if (!m_pages[c >> kPageShift]) {
      // A whole empty page (within [first, last]): as many empty bins.
      const std::size_t start = std::max(first, (c >> kPageShift) << kPageShift);
      if (low == c + 1 && high <= last) low = start;  // empty bins right below the best cut tie
      c = start;
      continue;
    }
    const std::uint64_t bin = binAt(m_bins.data(), c);
    if (bin == 0) {
      if (low == c + 1 && high <= last) low = c;  // an empty bin right below the best cut ties
      continue;
    }
    tp += binFg(bin);
    pred += binAll(bin);
    const double m = absMcc(double(tp), double(pred), double(pos), double(n));
    if (m > bestMcc) {
      bestMcc = m;
      high = low = c;
      bestTp = tp;
      bestPred = pred;
    }
  }
  best.confusion.tp = bestTp;
  best.confusion.fp = bestPred - bestTp;
  best.confusion.fn = pos - bestTp;
  best.confusion.tn = n - bestPred - best.confusion.fn;
  if (high > last) {
    // No cut separates anything: nothing is foreground (v > the largest value).
    best.threshold = static_cast<double>(valueOf(m_maxKey));
    return best;
  }
  // Any key in [low, high] bins' start keys gives the same cut; take the middle one. The
  // smallest foreground value is valueOf(cutKey); t is the float just below it.
  const std::uint64_t lowKey = std::uint64_t{low} << kShift, highKey = std::uint64_t{high} << kShift;
  const auto cutKey = static_cast<std::uint32_t>(std::max<std::uint64_t>(lowKey + (highKey - lowKey) / 2, 0x007fffffu));
  best.threshold = static_cast<double>(std::nextafter(valueOf(cutKey), -std::numeric_limits<float>::infinity()));
  return best;
}

double ThresholdSearch::fitnessBound(std::int64_t restPositives, std::int64_t restNegatives,
                                     double enough) const {
  if (m_minKey > m_maxKey) return 0.0;
  const std::size_t first = m_minKey >> kShift, last = m_maxKey >> kShift;
  const std::int64_t pos = m_fg, n = m_all;
  imaging::Confusion c;  // nothing foreground
  c.fn = pos;
  c.tn = n - pos;
  double bound = cgp::fitnessBound(c, restPositives, restNegatives);
  for (std::size_t b = last + 1; b-- > first && bound > enough;) {
    if (!m_pages[b >> kPageShift]) {  // skip the empty page
      b = std::max(first, (b >> kPageShift) << kPageShift);
      continue;
    }
    const std::uint64_t bin = binAt(m_bins.data(), b);
    if (bin == 0) continue;
    const std::int64_t all = binAll(bin), fg = binFg(bin);
    c.tp += fg;
    c.fn -= fg;
    c.fp += all - fg;
    c.tn -= all - fg;
    bound = std::min(bound, cgp::fitnessBound(c, restPositives, restNegatives));
  }
  return bound;
}

double bestThreshold(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks) {
  ThresholdSearch search;
  for (std::size_t k = 0; k < outputs.size(); ++k) search.add(*outputs[k], *masks[k]);
  return search.best().threshold;
}

}  // namespace handeye::cgp
