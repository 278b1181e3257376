#pragma once
// File reading shared by the imaging sources (private).

#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace handeye::imaging::detail {

/// imread with `flags`; "<what> 'x' does not exist", "... is a folder, not a file",
/// "... does not decode", "... is 0x0".
Result<cv::Mat> readAny(const std::string& path, const char* what, int flags);

/// The palette (RGB) of a palette PNG (colour type 3); empty for any other file, or when the
/// chunks before the image data cannot be read (imread then says what is wrong). header.cpp,
/// beside the other header reads.
std::vector<std::array<std::uint8_t, 3>> pngPalette(const std::string& path);

/// `s` in lower case (ASCII).
std::string lower(std::string s);
/// A file's extension in lower case, without the dot: "png" for "A.PNG", "" for none.
std::string extensionOf(const std::string& path);

}  // namespace handeye::imaging::detail
