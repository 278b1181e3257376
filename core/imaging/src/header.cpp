// The size an image file declares in its header, read without decoding the image (imaging.h:
// declaredSize). A file of a few hundred bytes may declare 20000x15000 pixels; decoding it
// first would allocate gigabytes before any check could refuse it.

#include <handeye/imaging/imaging.h>

#include "files.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace handeye::imaging {

namespace {

// Reads up to n bytes at an offset; returns how many it read.
using ReadSome = std::function<std::size_t(std::uint64_t offset, std::uint8_t* out, std::size_t n)>;

// Reads exactly n bytes at an offset; false when the source has fewer.
class Source {
 public:
  explicit Source(ReadSome some) : m_some(std::move(some)) {}
  bool operator()(std::uint64_t offset, std::uint8_t* out, std::size_t n) const { return m_some(offset, out, n) == n; }
  std::size_t some(std::uint64_t offset, std::uint8_t* out, std::size_t n) const { return m_some(offset, out, n); }

 private:
  ReadSome m_some;
};

std::uint32_t be(const std::uint8_t* p, int n) {
  std::uint32_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}
std::uint32_t le(const std::uint8_t* p, int n) {
  std::uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::optional<cv::Size> sizeOf(std::uint64_t width, std::uint64_t height) {
  constexpr std::uint64_t kMax = 1u << 30;  // far beyond any decoder's limit, and within int
  if (width == 0 || height == 0 || width > kMax || height > kMax) return std::nullopt;
  return cv::Size(static_cast<int>(width), static_cast<int>(height));
}

bool isPng(const Source& read) {
  static const std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::uint8_t sig[8];
  return read(0, sig, sizeof sig) && std::memcmp(sig, kPng, sizeof kPng) == 0;
}

Source fileSource(std::ifstream& f) {
  return Source([&f](std::uint64_t offset, std::uint8_t* out, std::size_t n) -> std::size_t {
    f.clear();
    f.seekg(static_cast<std::streamoff>(offset));
    if (!f) return 0;
    f.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    return static_cast<std::size_t>(f.gcount());
  });
}

// PNG: the IHDR chunk comes first (width and height big-endian).
std::optional<cv::Size> png(const Source& read) {
  std::uint8_t h[24];
  if (!read(0, h, sizeof h) || std::memcmp(h + 12, "IHDR", 4) != 0) return std::nullopt;
  return sizeOf(be(h + 16, 4), be(h + 20, 4));
}

// JPEG: the segments up to the first start-of-frame marker (SOF0-SOF15 but DHT C4, JPG C8 and
// DAC CC), whose height and width follow its length and precision.
std::optional<cv::Size> jpeg(const Source& read) {
  std::uint64_t at = 2;
  for (int segment = 0; segment < 100000; ++segment) {
    std::uint8_t m[2];
    if (!read(at, m, 2)) return std::nullopt;
    if (m[0] != 0xFF) {
      // libjpeg skips bytes that are not a marker ("extraneous bytes before marker") and
      // decodes what follows: so must the size it will allocate be found.
      std::uint8_t block[4096];
      const std::size_t n = read.some(at, block, sizeof block);
      const auto ff = std::find(block, block + n, std::uint8_t(0xFF));
      if (n == 0) return std::nullopt;
      at += static_cast<std::uint64_t>(ff - block);
      continue;
    }
    if (m[1] == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    // Markers without a length, and a stuffed 0 (FF 00), which libjpeg skips as it skips
    // extraneous bytes.
    if (m[1] == 0x00 || m[1] == 0x01 || m[1] == 0xD8 || (m[1] >= 0xD0 && m[1] <= 0xD7)) {
      at += 2;
      continue;
    }
    if (m[1] == 0xD9 || m[1] == 0xDA) return std::nullopt;  // the image ends or its data begins
    std::uint8_t s[7];
    if (!read(at + 2, s, 2)) return std::nullopt;
    const std::uint32_t length = be(s, 2);
    if (length < 2) return std::nullopt;
    const bool frame = m[1] >= 0xC0 && m[1] <= 0xCF && m[1] != 0xC4 && m[1] != 0xC8 && m[1] != 0xCC;
    if (frame) {
      if (length < 7 || !read(at + 2, s, 7)) return std::nullopt;
      return sizeOf(be(s + 5, 2), be(s + 3, 2));
    }
    at += 2 + length;
  }
  return std::nullopt;
}

// BMP: the DIB header's size says its kind: 12 (OS/2, 16-bit sides), else 32-bit sides, the
// height negative for a top-down bitmap.
std::optional<cv::Size> bmp(const Source& read) {
  std::uint8_t h[26];
  if (!read(0, h, sizeof h)) return std::nullopt;
  const std::uint32_t dib = le(h + 14, 4);
  if (dib == 12) return sizeOf(le(h + 18, 2), le(h + 20, 2));
  if (dib < 40) return std::nullopt;
  const auto height = static_cast<std::int32_t>(le(h + 22, 4));
  const std::uint64_t rows = height < 0 ? std::uint64_t(-std::int64_t(height)) : std::uint64_t(height);
  return sizeOf(le(h + 18, 4), rows);
}

// TIFF (classic, not BigTIFF): the first image file directory's ImageWidth (256) and
// ImageLength (257), each a SHORT or a LONG, in the file's byte order.
std::optional<cv::Size> tiff(const Source& read) {
  std::uint8_t h[8];
  if (!read(0, h, sizeof h)) return std::nullopt;
  const bool little = h[0] == 'I';
  auto num = [&](const std::uint8_t* p, int n) { return little ? le(p, n) : be(p, n); };
  if (num(h + 2, 2) != 42) return std::nullopt;
  const std::uint64_t ifd = num(h + 4, 4);
  std::uint8_t c[2];
  if (!read(ifd, c, 2)) return std::nullopt;
  const std::uint32_t entries = num(c, 2);
  std::uint64_t width = 0, height = 0;
  for (std::uint32_t i = 0; i < entries && (width == 0 || height == 0); ++i) {
    std::uint8_t e[12];
    if (!read(ifd + 2 + 12 * std::uint64_t(i), e, sizeof e)) return std::nullopt;
    const std::uint32_t tag = num(e, 2), type = num(e + 2, 2);
    if (tag != 256 && tag != 257) continue;
    if (type != 3 && type != 4) return std::nullopt;
    (tag == 256 ? width : height) = type == 3 ? num(e + 8, 2) : num(e + 8, 4);
  }
  return sizeOf(width, height);
}

std::optional<cv::Size> declared(const Source& read) {
  std::uint8_t magic[4];
  if (!read(0, magic, 4)) return std::nullopt;
  if (isPng(read)) return png(read);
  if (magic[0] == 0xFF && magic[1] == 0xD8 && magic[2] == 0xFF) return jpeg(read);
  if (magic[0] == 'B' && magic[1] == 'M') return bmp(read);
  if ((magic[0] == 'I' && magic[1] == 'I') || (magic[0] == 'M' && magic[1] == 'M')) return tiff(read);
  return std::nullopt;
}

}  // namespace

std::optional<cv::Size> declaredSize(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  return declared(fileSource(f));
}

std::optional<cv::Size> declaredSize(const std::uint8_t* bytes, std::size_t size) {
  return declared(Source([bytes, size](std::uint64_t offset, std::uint8_t* out, std::size_t n) -> std::size_t {
    if (offset >= size) return 0;
    const std::size_t k = std::min<std::size_t>(n, static_cast<std::size_t>(size - offset));
    std::copy(bytes + offset, bytes + offset + k, out);
    return k;
  }));
}

namespace detail {

std::vector<std::array<std::uint8_t, 3>> pngPalette(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return {};
  const Source read = fileSource(f);
  if (!isPng(read)) return {};
  bool indexed = false;
  std::vector<std::array<std::uint8_t, 3>> palette;
  std::uint64_t at = 8;
  for (int chunk = 0; chunk < 1000; ++chunk) {
    std::uint8_t head[8];
    if (!read(at, head, sizeof head)) return {};
    const std::uint32_t length = be(head, 4);
    const std::string type(reinterpret_cast<const char*>(head + 4), 4);
    if (type == "IDAT" || type == "IEND" || length > (1u << 24)) break;
    std::vector<std::uint8_t> data(length);
    if (length > 0 && !read(at + 8, data.data(), length)) return {};
    at += 8 + std::uint64_t(length) + 4;  // the chunk, then its CRC
    if (type == "IHDR" && length >= 10) indexed = data[9] == 3;
    if (type == "PLTE" && length % 3 == 0) {
      palette.clear();
      for (std::uint32_t i = 0; i + 2 < length; i += 3) palette.push_back({data[i], data[i + 1], data[i + 2]});
    }
  }
  return indexed ? palette : std::vector<std::array<std::uint8_t, 3>>{};
}

}  // namespace detail

}  // namespace handeye::imaging
