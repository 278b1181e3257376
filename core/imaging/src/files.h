#pragma once
// File reading shared by the imaging sources (private).

#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <string>

namespace handeye::imaging::detail {

/// imread with `flags`; "<what> 'x' does not exist", "... is a folder, not a file",
/// "... does not decode", "... is 0x0".
Result<cv::Mat> readAny(const std::string& path, const char* what, int flags);

}  // namespace handeye::imaging::detail
