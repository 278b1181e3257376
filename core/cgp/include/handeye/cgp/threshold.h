#pragma once
// The automatic output threshold of engine 2: the cut of a filter's output that maximises the
// MCC against the training masks, found over the output's own range. No Qt.

#include <opencv2/core.hpp>

#include <vector>

namespace handeye::cgp {

/// The threshold t (a float value) for which `output > t` has the largest |MCC| pooled over
/// `outputs` (CV_32FC1) against `masks` (CV_8UC1, non-zero = foreground, one per output, same
/// sizes). Searched on a 1024-bin histogram of [min, max] of the outputs, then on 1024 bins
/// around the best cut, so an output whose range is [0, 1] or [-1e6, 1e6] is cut as finely as
/// one in [0, 255]. Non-finite pixels are ignored; a constant output gives its value.
double bestThreshold(const std::vector<const cv::Mat*>& outputs, const std::vector<const cv::Mat*>& masks);

}  // namespace handeye::cgp
