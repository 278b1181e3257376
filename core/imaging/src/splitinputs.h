#pragma once
// The seven CGP-IP inputs. Must compute exactly what cgprt::splitInputs computes in exported
// filters; forwards to it once core/cgp/runtime provides it.

#include <opencv2/core.hpp>

#include <array>

namespace handeye::imaging::detail {

/// grey, R, G, B, H, S, V of an 8-bit BGR image as CV_32F in [0, 255] (hue scaled 255/180),
/// resized with INTER_AREA first when `working` is non-empty. Throws cv::Exception.
void splitInputs(const cv::Mat& bgr8u, cv::Size working, std::array<cv::Mat, 7>& out);

}  // namespace handeye::imaging::detail
