#pragma once
// The automatic output threshold of engine 2: the cut of a filter's output that maximises the
// MCC against the training masks, found over the output's own range in one pass. No Qt.

#include <handeye/imaging/imaging.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace handeye::cgp {

/// Finds the threshold t (a float value) for which `output > t` has the largest |MCC| pooled
/// over the outputs added, and the exact confusion of that cut, in one pass over the pixels.
///
/// Each finite pixel is binned by the top 18 bits of its float's order-preserving bit pattern
/// (sign, exponent, 9 mantissa bits): 512 bins per octave at every magnitude, so an output in
/// [0, 1], [1000, 2000] or [-1e6, 1e6] is cut to 0.2 % of its values, a few outliers never
/// coarsen the cut, and no range pass, sort or copy of the outputs is needed. Cuts fall on bin
/// boundaries, which are exact float boundaries, so the confusion of the chosen cut is counted
/// exactly (NaN pixels are never foreground, as in `output > t`). Where several neighbouring
/// cuts score the same best MCC (empty bins between the classes), the middle of them: the cut
/// with the widest margin on both sides, which generalises best to new images.
class ThresholdSearch {
 public:
  struct Best {
    double threshold = 0.0;       ///< a float value; foreground is `output > threshold`
    imaging::Confusion confusion;  ///< of that cut, over every output added
  };
  ThresholdSearch();
  /// Forgets every output added.
  void reset();
  /// Adds one output (CV_32FC1) and its mask (CV_8UC1, non-zero = foreground, same size).
  /// Fewer than 2^32 pixels in all.
  void add(const cv::Mat& output, const cv::Mat& mask);
  /// The best cut over the outputs added so far. A constant output gives its value (nothing
  /// foreground); no pixel at all gives 0.
  Best best() const;
  /// The lowest fitness (1 - |MCC|) any cut can still reach once outputs holding
  /// `restPositives` foreground and `restNegatives` background pixels are added, whatever
  /// those outputs are: fitnessBound() of every cut's confusion so far, minimised over the cuts.
  /// Cuts only fall on bin boundaries, so the cut best() will choose is among them. The scan
  /// stops at the first cut whose bound is at most `enough` (the caller only asks whether the
  /// bound exceeds it), returning that cut's bound.
  double fitnessBound(std::int64_t restPositives, std::int64_t restNegatives, double enough = 0.0) const;

 private:
  std::vector<std::uint64_t> m_bins;  ///< per bin: pixels (low 32 bits), foreground (high 32)
  std::vector<std::uint8_t> m_pages;  ///< per 64 bins: 1 when any of them may be non-zero
  std::vector<std::uint32_t> m_keys;  ///< one row's bin indices (scratch of add)
  std::uint32_t m_minKey = 0xffffffffu, m_maxKey = 0;  ///< of the non-NaN pixels added; min > max: none
  std::int64_t m_nanAll = 0, m_nanFg = 0;
  std::int64_t m_all = 0, m_fg = 0;  ///< every pixel added (NaN included)
};

/// One-shot form of ThresholdSearch: the threshold for `outputs` against `masks` (one per output).
double bestThreshold(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks);

}  // namespace handeye::cgp
