// Mask files: 0/non-zero masks and label images (a class's values, palette indices or colours).

#include <handeye/imaging/imaging.h>

#include "files.h"

#include <cgpruntime.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <unordered_map>
#include <utility>

namespace handeye::imaging {

namespace {

using Rgb = std::array<std::uint8_t, 3>;

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

using detail::extensionOf;
using detail::lower;
using detail::pngPalette;

std::string colorText(const Rgb& c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

bool isLossy(const std::string& path) {
  const std::string ext = extensionOf(path);
  return ext == "jpg" || ext == "jpeg" || ext == "jpe" || ext == "jfif";
}

/// A decoded mask file split into what its pixels say.
struct Decoded {
  std::vector<cv::Mat> planes;  ///< 1 (grey, also for colour files whose pixels are all grey) or 3 (B, G, R)
  cv::Mat opaque;               ///< CV_8UC1: 255 where the pixel is not transparent
  std::vector<Rgb> palette;     ///< a palette PNG's palette (its pixels decode to these colours)
};

Decoded split(const cv::Mat& raw, std::vector<Rgb> palette) {
  Decoded d;
  cv::split(raw, d.planes);
  if (d.planes.size() == 4 || d.planes.size() == 2) {  // the last plane is alpha
    cv::compare(d.planes.back(), 0, d.opaque, cv::CMP_NE);
    d.planes.pop_back();
  } else {
    d.opaque = cv::Mat(raw.size(), CV_8UC1, cv::Scalar(255));
  }
  if (d.planes.size() == 3 && palette.empty() &&
      cv::norm(d.planes[0], d.planes[1], cv::NORM_INF) == 0.0 &&
      cv::norm(d.planes[1], d.planes[2], cv::NORM_INF) == 0.0) {
    d.planes.resize(1);
  }
  d.palette = std::move(palette);
  return d;
}

/// The labels of a decoded file: its distinct non-zero opaque values (or colours), most pixels
/// first, with how many of their pixels are inside a region of that label (the pixel and its
/// four neighbours alike). Only for 8-bit and 16-bit files (float masks are maps, not label
/// images).
struct Label {
  std::uint64_t key = 0;
  int pixels = 0;
  int interior = 0;
};

// The labels of a grey file, read in its own type (the common case: one pass, no key buffer).
template <typename T>
std::vector<Label> greyLabelsOf(const cv::Mat& plane, const cv::Mat& opaque) {
  const int w = plane.cols, h = plane.rows;
  std::vector<Label> table(std::size_t(1) << (8 * sizeof(T)));
  for (int y = 0; y < h; ++y) {
    const T* row = plane.ptr<T>(y);
    const T* up = y > 0 ? plane.ptr<T>(y - 1) : nullptr;
    const T* down = y + 1 < h ? plane.ptr<T>(y + 1) : nullptr;
    const std::uint8_t* op = opaque.ptr<std::uint8_t>(y);
    const std::uint8_t* opUp = y > 0 ? opaque.ptr<std::uint8_t>(y - 1) : nullptr;
    const std::uint8_t* opDown = y + 1 < h ? opaque.ptr<std::uint8_t>(y + 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      const T v = row[x];
      if (v == 0 || !op[x]) continue;
      Label& l = table[v];
      ++l.pixels;
      if (up && down && x > 0 && x + 1 < w && row[x - 1] == v && row[x + 1] == v && up[x] == v && down[x] == v &&
          op[x - 1] && op[x + 1] && opUp[x] && opDown[x])
        ++l.interior;
    }
  }
  std::vector<Label> out;
  for (std::size_t v = 1; v < table.size(); ++v)
    if (table[v].pixels) out.push_back({v, table[v].pixels, table[v].interior});
  return out;
}

std::vector<Label> labelsOf(const Decoded& d) {
  const int depth = d.planes[0].depth();
  if (depth != CV_8U && depth != CV_16U) return {};
  std::vector<Label> out;
  if (d.planes.size() == 1) {
    out = depth == CV_8U ? greyLabelsOf<std::uint8_t>(d.planes[0], d.opaque)
                         : greyLabelsOf<std::uint16_t>(d.planes[0], d.opaque);
    std::sort(out.begin(), out.end(), [](const Label& a, const Label& b) {
      return a.pixels != b.pixels ? a.pixels > b.pixels : a.key < b.key;
    });
    return out;
  }
  const int bits = depth == CV_8U ? 8 : 16;
  const int w = d.opaque.cols, h = d.opaque.rows;
  // A colour file: one key per pixel (0: black or transparent), R, G, B from high to low.
  std::vector<std::uint64_t> keys(static_cast<std::size_t>(w) * h, 0);
  cv::Mat p[3];
  for (std::size_t c = 0; c < d.planes.size(); ++c) d.planes[c].convertTo(p[c], CV_32S);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* op = d.opaque.ptr<std::uint8_t>(y);
    const int* r0 = p[0].ptr<int>(y);
    const int* r1 = p[1].ptr<int>(y);
    const int* r2 = p[2].ptr<int>(y);
    std::uint64_t* k = keys.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      if (!op[x]) continue;
      k[x] = (std::uint64_t(r2[x]) << (2 * bits)) | (std::uint64_t(r1[x]) << bits) | std::uint64_t(r0[x]);
    }
  }
  std::unordered_map<std::uint64_t, Label> byKey;
  for (int y = 0; y < h; ++y) {
    const std::uint64_t* k = keys.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      if (k[x] == 0) continue;
      Label& l = byKey[k[x]];
      l.key = k[x];
      ++l.pixels;
      if (x > 0 && x + 1 < w && y > 0 && y + 1 < h && k[x - 1] == k[x] && k[x + 1] == k[x] && k[x - w] == k[x] &&
          k[x + w] == k[x])
        ++l.interior;
    }
  }
  for (const auto& [key, l] : byKey) out.push_back(l);
  std::sort(out.begin(), out.end(), [](const Label& a, const Label& b) {
    return a.pixels != b.pixels ? a.pixels > b.pixels : a.key < b.key;
  });
  return out;
}

std::string labelText(const Decoded& d, std::uint64_t key) {
  if (d.planes.size() == 1) return std::to_string(key);
  const int bits = d.planes[0].depth() == CV_8U ? 8 : 16;
  const std::uint64_t m = (std::uint64_t(1) << bits) - 1;
  const std::uint64_t r = (key >> (2 * bits)) & m, g = (key >> bits) & m, b = key & m;
  if (bits == 16) return "(" + std::to_string(r) + ", " + std::to_string(g) + ", " + std::to_string(b) + ")";
  const Rgb c = {std::uint8_t(r), std::uint8_t(g), std::uint8_t(b)};
  for (std::size_t i = 0; i < d.palette.size(); ++i) {
    if (d.palette[i] == c) return std::to_string(i) + " (" + colorText(c) + ")";
  }
  return colorText(c);
}

/// "1 (5120 px), 2 (3004 px)": at most `count` labels.
std::string largestText(const Decoded& d, const std::vector<Label>& labels, std::size_t count) {
  std::string out;
  for (std::size_t i = 0; i < labels.size() && i < count; ++i) {
    out += (i ? ", " : "") + labelText(d, labels[i].key) + " (" + std::to_string(labels[i].pixels) + " px)";
  }
  if (labels.size() > count) out += " and " + std::to_string(labels.size() - count) + " more";
  if (out.empty()) out = "none";
  return out;
}

cv::Mat colorMatch(const Decoded& d, const Rgb& c) {
  cv::Mat out(d.opaque.size(), CV_8UC1, cv::Scalar(255)), eq;
  if (d.planes.size() == 1) {  // a grey file (a palette PNG a decoder gave as grey)
    if (c[0] != c[1] || c[1] != c[2]) return cv::Mat::zeros(d.opaque.size(), CV_8UC1);
    cv::compare(d.planes[0], c[0], out, cv::CMP_EQ);
    return out;
  }
  for (int k = 0; k < 3; ++k) {
    cv::compare(d.planes[k], c[2 - k], eq, cv::CMP_EQ);  // planes are B, G, R
    cv::bitwise_and(out, eq, out);
  }
  return out;
}

}  // namespace

Result<MaskValues> parseMaskValues(const std::string& text) {
  MaskValues out;
  const std::string t = lower(trimmed(text));
  if (t.empty() || t == "auto") return out;
  if (t == "any") {
    out.kind = MaskValues::Kind::AnyNonZero;
    return out;
  }
  std::size_t start = 0;
  while (start <= t.size()) {
    const std::size_t comma = std::min(t.find(',', start), t.size());
    const std::string item = trimmed(t.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) return fail("labels '" + text + "' have an empty item (write '1,2' or '#800000,#00ff00')");
    if (item[0] == '#') {
      if (item.size() != 7 || item.find_first_not_of("0123456789abcdef", 1) != std::string::npos) {
        return fail("label '" + item + "' is not a colour #rrggbb");
      }
      const unsigned long v = std::stoul(item.substr(1), nullptr, 16);
      out.colors.push_back({std::uint8_t(v >> 16), std::uint8_t(v >> 8), std::uint8_t(v)});
    } else {
      if (item.size() > 5 || item.find_first_not_of("0123456789") != std::string::npos ||
          std::stoul(item) > 65535) {
        return fail("label '" + item + "' is neither a value in [0, 65535] nor a colour #rrggbb");
      }
      out.values.push_back(static_cast<int>(std::stoul(item)));
    }
  }
  if (!out.values.empty() && !out.colors.empty()) {
    return fail("labels '" + text + "' mix values and colours: a file holds one or the other");
  }
  out.kind = out.colors.empty() ? MaskValues::Kind::Values : MaskValues::Kind::Colors;
  return out;
}

const char* maskValuesHelp() {
  return "grey values or palette indices (1 or 1,2), colours (#fa3253 or #fa3253,#33ddff), or any (every "
         "non-zero pixel)";
}

std::string maskValuesText(const MaskValues& values) {
  switch (values.kind) {
    case MaskValues::Kind::Auto: return "auto";
    case MaskValues::Kind::AnyNonZero: return "any";
    case MaskValues::Kind::Values: {
      std::string out;
      for (int v : values.values) out += (out.empty() ? "" : ",") + std::to_string(v);
      return out;
    }
    case MaskValues::Kind::Colors: {
      std::string out;
      for (const Rgb& c : values.colors) out += (out.empty() ? "" : ",") + colorText(c);
      return out;
    }
  }
  return "auto";
}

namespace {

// One decoded page of a mask file (`name` for messages: "mask 'a.png'" or "mask 'a.tif' page
// 3"; `palette`: a palette PNG's).
Result<cv::Mat> maskOfPage(const cv::Mat& m, const std::string& name, bool lossy, const std::vector<Rgb>& palette,
                           const MaskValues& values) {
  try {
    if (values.kind == MaskValues::Kind::Auto || values.kind == MaskValues::Kind::AnyNonZero) {
      // JPEG rings around every edge: "any non-zero" would grow each object by its artefacts
      // (11 % more pixels on a 70x60 ellipse at quality 90). Such masks are cut at about half
      // their brightest colour value (above 127 in 0/255 masks; a 0/1 label image saved as JPEG
      // keeps its ones).
      double cut = 0.0;
      if (lossy) {
        double brightest = 0.0;
        cv::minMaxLoc(m.reshape(1), nullptr, &brightest);  // JPEG has no alpha channel
        cut = std::max(0.0, (brightest - 1.0) / 2.0);     // 255: above 127; 1 or 2: above 0
      }
      if (values.kind == MaskValues::Kind::Auto && !lossy) {
        // Several labels, each on a real share of the file, are classes (or ilastik's
        // label 1 and label 2, with no zero at all), not one mask's soft or noisy edges.
        const Decoded d = split(m, palette);
        const std::vector<Label> labels = labelsOf(d);
        long long nonZero = 0;
        for (const Label& l : labels) nonZero += l.pixels;
        // A class of a label image covers regions: a real share of the file's pixels, a tenth
        // of them inside. A soft, resized or feathered 0/255 mask has many values, its edge
        // values in bands a pixel or two wide; a file with very many labels is instance ids,
        // whose union is the class.
        std::vector<Label> large;
        for (const Label& l : labels)
          if (l.pixels >= 16 && l.pixels * 100LL >= nonZero && l.interior * 10LL >= l.pixels) large.push_back(l);
        if (large.size() >= 2 && labels.size() <= 64) {
          return fail(name + " holds several labels: " + largestText(d, large, 5) +
                      ": choose the class's labels ('1', '1,2' or '#rrggbb'), or 'any' to take "
                      "every non-zero pixel");
        }
      }
      return maskFromPixels(m, cut);
    }
    if (lossy) {
      return fail(name + " is a JPEG, whose compression changes values and colours: labels can only "
                         "be chosen in lossless files (PNG, BMP, TIFF, PGM ...)");
    }
    const Decoded d = split(m, palette);
    cv::Mat out(m.size(), CV_8UC1, cv::Scalar(0)), eq;
    if (values.kind == MaskValues::Kind::Values) {
      if (!d.palette.empty()) {
        for (int v : values.values) {
          if (v >= static_cast<int>(d.palette.size())) {
            return fail(name + " has no palette index " + std::to_string(v) + " (its palette has " +
                        std::to_string(d.palette.size()) + " entries)");
          }
          const Rgb c = d.palette[v];
          for (std::size_t i = 0; i < d.palette.size(); ++i) {
            if (static_cast<int>(i) != v && d.palette[i] == c) {
              return fail(name + ": palette indices " + std::to_string(std::min<std::size_t>(i, v)) + " and " +
                          std::to_string(std::max<std::size_t>(i, v)) + " have one colour (" + colorText(c) +
                          "), so their pixels cannot be told apart");
            }
          }
          cv::bitwise_or(out, colorMatch(d, c), out);
        }
      } else if (d.planes.size() == 1) {
        for (int v : values.values) {
          cv::compare(d.planes[0], v, eq, cv::CMP_EQ);
          cv::bitwise_or(out, eq, out);
        }
      } else {
        return fail(name + " is a colour image: name its labels as colours (its largest: " +
                    largestText(d, labelsOf(d), 3) + ")");
      }
    } else {
      if (d.planes.size() == 1) {
        for (const Rgb& c : values.colors) {
          if (c[0] != c[1] || c[1] != c[2]) {
            return fail(name + " is a grey image: name its labels as values (its largest: " +
                        largestText(d, labelsOf(d), 3) + ")");
          }
          cv::compare(d.planes[0], c[0], eq, cv::CMP_EQ);
          cv::bitwise_or(out, eq, out);
        }
      } else if (d.planes[0].depth() != CV_8U) {
        return fail(name + " is a 16-bit colour image: only 8-bit colour files are read by colour");
      } else {
        for (const Rgb& c : values.colors) cv::bitwise_or(out, colorMatch(d, c), out);
      }
    }
    cv::bitwise_and(out, d.opaque, out);  // a transparent pixel is background
    return out;
  } catch (const cv::Exception& e) {
    return fail(name + " cannot be read as a mask: " + e.what());
  }
}

bool isTiff(const std::string& path) {
  const std::string ext = extensionOf(path);
  return ext == "tif" || ext == "tiff";
}

// The pages of a multi-page TIFF read with `flags`; an empty list for a file of one page (or
// one imgcodecs cannot count: the one-page reader then says what is wrong).
std::vector<cv::Mat> tiffPages(const std::string& path, int flags) {
  if (!isTiff(path)) return {};
  try {
    if (cv::imcount(path, flags) < 2) return {};
    std::vector<cv::Mat> pages;
    if (!cv::imreadmulti(path, pages, flags)) return {};
    return pages.size() > 1 ? pages : std::vector<cv::Mat>{};
  } catch (const cv::Exception&) {
    return {};
  }
}

}  // namespace

Result<cv::Mat> readMask(const std::string& path, const MaskValues& values) {
  HANDEYE_TRY(raw, detail::readAny(path, "mask", cv::IMREAD_UNCHANGED));  // keeps the alpha channel
  return maskOfPage(raw.value(), "mask '" + path + "'", isLossy(path), pngPalette(path), values);
}

int pageCount(const std::string& path) {
  if (!isTiff(path)) return 1;
  try {
    return std::max<int>(1, static_cast<int>(cv::imcount(path, cv::IMREAD_UNCHANGED)));
  } catch (const cv::Exception&) {
    return 1;
  }
}

std::string pageName(const std::string& stem, int index, int count) { return cgprt::pageName(stem, index, count); }

Result<std::vector<cv::Mat>> readImagePages(const std::string& path) {
  const std::vector<cv::Mat> pages = tiffPages(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (pages.empty()) {
    HANDEYE_TRY(one, readImage(path));
    return std::vector<cv::Mat>{one.value()};
  }
  std::vector<cv::Mat> out;
  for (std::size_t i = 0; i < pages.size(); ++i) {
    if (pages[i].empty()) return fail("image '" + path + "' page " + std::to_string(i + 1) + " does not decode");
    try {
      out.push_back(cgprt::toEightBit(pages[i]));
    } catch (const cv::Exception& e) {
      return fail("image '" + path + "' page " + std::to_string(i + 1) + " cannot be converted to 8 bits: " + e.what());
    }
  }
  return out;
}

Result<std::vector<cv::Mat>> readMaskPages(const std::string& path, const MaskValues& values) {
  const std::vector<cv::Mat> pages = tiffPages(path, cv::IMREAD_UNCHANGED);
  if (pages.empty()) {
    HANDEYE_TRY(one, readMask(path, values));
    return std::vector<cv::Mat>{one.value()};
  }
  std::vector<cv::Mat> out;
  for (std::size_t i = 0; i < pages.size(); ++i) {
    const std::string name = "mask '" + path + "' page " + std::to_string(i + 1);
    if (pages[i].empty()) return fail(name + " does not decode");
    HANDEYE_TRY(mask, maskOfPage(pages[i], name, false, {}, values));
    out.push_back(mask.value());
  }
  return out;
}

}  // namespace handeye::imaging
