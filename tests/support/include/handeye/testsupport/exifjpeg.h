#pragma once
// A camera-style JPEG: the pixels as stored, and an EXIF Orientation saying how to turn them
// upright (1 upright, 3 upside down, 6 turn 90 degrees clockwise, ...).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace handeye::testsupport {

/// `jpeg` (a JFIF file's bytes) with an EXIF APP1 segment right after SOI: "Exif\0\0", a
/// little-endian TIFF header and one IFD entry, Orientation (0x0112, SHORT, count 1) = `value`.
inline std::vector<std::uint8_t> withExifOrientation(const std::vector<std::uint8_t>& jpeg, std::uint8_t value) {
  const std::vector<std::uint8_t> app1 = {
      0xFF, 0xE1, 0x00, 0x22, 'E', 'x', 'i', 'f', 0, 0,                       // marker, length 34
      'I', 'I', 0x2A, 0x00, 0x08, 0x00, 0x00, 0x00,                             // TIFF header, IFD at 8
      0x01, 0x00,                                                               // one entry
      0x12, 0x01, 0x03, 0x00, 0x01, 0x00, 0x00, 0x00, value, 0x00, 0x00, 0x00,  // Orientation
      0x00, 0x00, 0x00, 0x00};                                                  // no next IFD
  if (jpeg.size() < 2) return jpeg;
  std::vector<std::uint8_t> out(jpeg.begin(), jpeg.begin() + 2);
  out.insert(out.end(), app1.begin(), app1.end());
  out.insert(out.end(), jpeg.begin() + 2, jpeg.end());
  return out;
}

/// `jpeg` with the width and height of its first start-of-frame segment replaced: a small file
/// that declares a huge image, as a broken or hostile file may (its data no longer fits).
/// Unchanged when it has no such segment.
inline std::vector<std::uint8_t> withDeclaredSize(std::vector<std::uint8_t> jpeg, std::uint16_t width,
                                                   std::uint16_t height) {
  for (std::size_t at = 2; at + 9 < jpeg.size();) {
    if (jpeg[at] != 0xFF) break;
    const std::uint8_t m = jpeg[at + 1];
    const std::size_t length = (std::size_t(jpeg[at + 2]) << 8) | jpeg[at + 3];
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      jpeg[at + 5] = std::uint8_t(height >> 8), jpeg[at + 6] = std::uint8_t(height);
      jpeg[at + 7] = std::uint8_t(width >> 8), jpeg[at + 8] = std::uint8_t(width);
      break;
    }
    at += 2 + length;
  }
  return jpeg;
}

}  // namespace handeye::testsupport
