#pragma once
// A camera-style JPEG: the pixels as stored, and an EXIF Orientation saying how to turn them
// upright (1 upright, 3 upside down, 6 turn 90 degrees clockwise, ...).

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

}  // namespace handeye::testsupport
