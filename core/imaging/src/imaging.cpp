#include <handeye/imaging/imaging.h>

#include "files.h"

#include <cgpruntime.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace handeye::imaging {

namespace {

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}


}  // namespace

const char* channelName(Channel c) {
  switch (c) {
    case Channel::Grey: return "grey";
    case Channel::Red: return "red";
    case Channel::Green: return "green";
    case Channel::Blue: return "blue";
    case Channel::Hue: return "hue";
    case Channel::Saturation: return "saturation";
    case Channel::Value: return "value";
  }
  return "unknown";
}

namespace {

using Split = void (*)(const cv::Mat&, cv::Size, std::array<cv::Mat, 7>&);

Result<std::array<cv::Mat, kChannelCount>> split(const cv::Mat& image, cv::Size working, Split how) {
  if (image.empty()) return fail("image is empty");
  if (image.depth() != CV_8U) return fail("image must be 8-bit, got depth " +
                                          std::to_string(image.depth()));
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4) {
    return fail("image must have 1, 3 or 4 channels, got " + std::to_string(image.channels()));
  }
  if (working.width < 0 || working.height < 0 || (working.width == 0) != (working.height == 0)) {
    return fail("working size " + sizeText(working.width, working.height) + " is not valid");
  }
  // The CGP runtime's own split, so that exported filters see exactly these inputs.
  std::array<cv::Mat, kChannelCount> out;
  how(image, working, out);
  for (const cv::Mat& m : out) {
    if (m.empty()) {
      return fail("cannot split image " + sizeText(image.cols, image.rows) + " into channels");
    }
  }
  return out;
}

}  // namespace

Result<std::array<cv::Mat, kChannelCount>> inputChannels(const cv::Mat& image, cv::Size working) {
  return split(image, working, &cgprt::splitInputs);
}

Result<std::array<cv::Mat, kChannelCount>> inputChannels8(const cv::Mat& image, cv::Size working) {
  return split(image, working, &cgprt::splitInputs8);
}

cv::Mat resizeMask(const cv::Mat& mask, cv::Size size) {
  if (mask.empty() || size.width <= 0 || size.height <= 0) return cv::Mat();
  cv::Mat binary;
  cv::Mat single = mask;
  if (single.channels() > 1) cv::extractChannel(mask, single, 0);
  cv::compare(single, 0, binary, cv::CMP_NE);
  if (binary.size() == size) return binary;
  cv::Mat out;
  cv::resize(binary, out, size, 0, 0, cv::INTER_NEAREST);
  return out;
}

Confusion confusion(const cv::Mat& predicted, const cv::Mat& truth) {
  CV_Assert(predicted.size() == truth.size() && predicted.type() == CV_8UC1 &&
            truth.type() == CV_8UC1);
  Confusion c;
  for (int y = 0; y < predicted.rows; ++y) {
    const std::uint8_t* p = predicted.ptr<std::uint8_t>(y);
    const std::uint8_t* t = truth.ptr<std::uint8_t>(y);
    std::int64_t tp = 0, fp = 0, fn = 0;
    for (int x = 0; x < predicted.cols; ++x) {
      const bool pv = p[x] != 0;
      const bool tv = t[x] != 0;
      tp += pv && tv;
      fp += pv && !tv;
      fn += !pv && tv;
    }
    c.tp += tp;
    c.fp += fp;
    c.fn += fn;
    c.tn += predicted.cols - tp - fp - fn;
  }
  return c;
}

double mcc(const Confusion& c) {
  // Long double: the products of four counts of a large image overflow 64-bit integers.
  const long double tp = c.tp, fp = c.fp, tn = c.tn, fn = c.fn;
  const long double denominator = (tp + fp) * (tp + fn) * (tn + fp) * (tn + fn);
  if (denominator <= 0) return 0.0;
  return static_cast<double>((tp * tn - fp * fn) / std::sqrt(denominator));
}

double iou(const Confusion& c) {
  const long double u = static_cast<long double>(c.tp) + c.fp + c.fn;
  if (u <= 0) return 1.0;  // both masks empty: they agree perfectly
  return static_cast<double>(c.tp / u);
}

double precision(const Confusion& c) {
  const long double d = static_cast<long double>(c.tp) + c.fp;
  return d <= 0 ? 0.0 : static_cast<double>(c.tp / d);
}

double recall(const Confusion& c) {
  const long double d = static_cast<long double>(c.tp) + c.fn;
  return d <= 0 ? 0.0 : static_cast<double>(c.tp / d);
}

ObjectErrors& ObjectErrors::operator+=(const ObjectErrors& o) {
  truthObjects += o.truthObjects;
  missedObjects += o.missedObjects;
  predictedObjects += o.predictedObjects;
  falseObjects += o.falseObjects;
  pixels += o.pixels;
  withoutFalse += o.withoutFalse;
  boundariesOnly += o.boundariesOnly;
  return *this;
}

ObjectErrors objectErrors(const cv::Mat& predicted, const cv::Mat& truth) {
  CV_Assert(predicted.size() == truth.size() && predicted.type() == CV_8UC1 &&
            truth.type() == CV_8UC1);
  const cv::Mat p = predicted != 0, t = truth != 0;
  cv::Mat pl, tl;
  const int np = cv::connectedComponents(p, pl, 8, CV_32S);
  const int nt = cv::connectedComponents(t, tl, 8, CV_32S);
  // touchesTruth[l]: predicted component l has a truth pixel; found[l]: truth component l has a
  // predicted pixel (index 0, the background, is never read).
  std::vector<char> touchesTruth(np, 0), found(nt, 0);
  for (int y = 0; y < p.rows; ++y) {
    const int* a = pl.ptr<int>(y);
    const int* b = tl.ptr<int>(y);
    for (int x = 0; x < p.cols; ++x)
      if (a[x] && b[x]) touchesTruth[a[x]] = found[b[x]] = 1;
  }
  ObjectErrors e;
  e.predictedObjects = np - 1;
  e.truthObjects = nt - 1;
  for (int l = 1; l < np; ++l) e.falseObjects += !touchesTruth[l];
  for (int l = 1; l < nt; ++l) e.missedObjects += !found[l];
  cv::Mat kept(p.size(), CV_8UC1), completed(p.size(), CV_8UC1);
  for (int y = 0; y < p.rows; ++y) {
    const int* a = pl.ptr<int>(y);
    const int* b = tl.ptr<int>(y);
    std::uint8_t* k = kept.ptr<std::uint8_t>(y);
    std::uint8_t* c = completed.ptr<std::uint8_t>(y);
    for (int x = 0; x < p.cols; ++x) {
      k[x] = a[x] && touchesTruth[a[x]] ? 255 : 0;
      c[x] = k[x] || (b[x] && !found[b[x]]) ? 255 : 0;
    }
  }
  e.pixels = confusion(p, t);
  e.withoutFalse = confusion(kept, t);
  e.boundariesOnly = confusion(completed, t);
  return e;
}

namespace {

cv::Mat greyBgr(const cv::Mat& image) {
  cv::Mat eight = cgprt::toEightBit(image);
  cv::Mat grey;
  if (eight.channels() == 3) {
    cv::cvtColor(eight, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = eight;
  }
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

void blend(cv::Mat& bgr, const cv::Mat& where, const cv::Scalar& color, double alpha) {
  for (int y = 0; y < bgr.rows; ++y) {
    cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* w = where.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      if (!w[x]) continue;
      for (int k = 0; k < 3; ++k) {
        row[x][k] = cv::saturate_cast<std::uint8_t>((1.0 - alpha) * row[x][k] + alpha * color[k]);
      }
    }
  }
}

}  // namespace

cv::Mat confusionOverlay(const cv::Mat& image, const cv::Mat& predicted, const cv::Mat& truth) {
  if (image.empty()) return cv::Mat();
  cv::Mat out = greyBgr(image);
  const cv::Mat p = resizeMask(predicted, out.size());
  if (p.empty()) return out;
  constexpr double kAlpha = 0.6;
  if (truth.empty()) {
    blend(out, p, cv::Scalar(0, 255, 0), kAlpha);
    return out;
  }
  const cv::Mat t = resizeMask(truth, out.size());
  cv::Mat tp, fn, fp, notP, notT;
  cv::bitwise_not(p, notP);
  cv::bitwise_not(t, notT);
  cv::bitwise_and(p, t, tp);
  cv::bitwise_and(notP, t, fn);
  cv::bitwise_and(p, notT, fp);
  blend(out, tp, cv::Scalar(0, 255, 0), kAlpha);  // Fig. 5: green true positives
  blend(out, fn, cv::Scalar(0, 0, 255), kAlpha);  // red false negatives
  blend(out, fp, cv::Scalar(255, 0, 0), kAlpha);  // blue false positives
  return out;
}

cv::Mat maskOverlay(const cv::Mat& image, const cv::Mat& mask, const cv::Scalar& color,
                    double alpha) {
  if (image.empty()) return cv::Mat();
  cv::Mat out = cgprt::toEightBit(image);
  if (out.channels() == 1) {
    cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  } else {
    out = out.clone();
  }
  const cv::Mat m = resizeMask(mask, out.size());
  if (m.empty()) return out;
  blend(out, m, color, std::clamp(alpha, 0.0, 1.0));
  return out;
}

// ---- COCO RLE, exactly as pycocotools' maskApi.c --------------------------------------------

Rle encodeRle(const cv::Mat& mask) {
  Rle r;
  r.height = mask.rows;
  r.width = mask.cols;
  if (mask.empty()) return r;
  const cv::Mat m = resizeMask(mask, mask.size());
  // Column-major (Fortran) order; the first count is background and may be 0.
  std::uint8_t previous = 0;
  std::uint32_t run = 0;
  for (int x = 0; x < m.cols; ++x) {
    for (int y = 0; y < m.rows; ++y) {
      const std::uint8_t v = m.at<std::uint8_t>(y, x) ? 1 : 0;
      if (v != previous) {
        r.counts.push_back(run);
        run = 0;
        previous = v;
      }
      ++run;
    }
  }
  r.counts.push_back(run);
  return r;
}

Result<cv::Mat> decodeRle(const Rle& rle) {
  if (rle.height < 0 || rle.width < 0) {
    return fail("rle size " + sizeText(rle.width, rle.height) + " is negative");
  }
  const std::uint64_t area = static_cast<std::uint64_t>(rle.height) * rle.width;
  std::uint64_t sum = 0;
  for (std::uint32_t c : rle.counts) sum += c;
  if (sum != area) {
    return fail("rle counts add up to " + std::to_string(sum) + " pixels but the mask is " +
                sizeText(rle.width, rle.height) + " (" + std::to_string(area) + " pixels)");
  }
  cv::Mat out(rle.height, rle.width, CV_8UC1, cv::Scalar(0));
  std::uint64_t index = 0;
  bool foreground = false;
  for (std::uint32_t c : rle.counts) {
    if (foreground) {
      for (std::uint64_t i = index; i < index + c; ++i) {
        const int x = static_cast<int>(i / rle.height);
        const int y = static_cast<int>(i % rle.height);
        out.at<std::uint8_t>(y, x) = 255;
      }
    }
    index += c;
    foreground = !foreground;
  }
  return out;
}

std::string rleToString(const Rle& rle) {
  std::string s;
  for (std::size_t i = 0; i < rle.counts.size(); ++i) {
    long long x = rle.counts[i];
    if (i > 2) x -= static_cast<long long>(rle.counts[i - 2]);  // delta from two counts back
    bool more = true;
    while (more) {
      char c = static_cast<char>(x & 0x1f);
      x >>= 5;  // arithmetic shift, as in maskApi.c
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

Result<Rle> rleFromString(const std::string& s, int height, int width) {
  if (height < 0 || width < 0) {
    return fail("rle size " + sizeText(width, height) + " is negative");
  }
  Rle r;
  r.height = height;
  r.width = width;
  std::size_t p = 0;
  while (p < s.size()) {
    long long x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= s.size()) return fail("rle string ends inside a number at character " +
                                     std::to_string(p));
      const int c = static_cast<unsigned char>(s[p]) - 48;
      if (c < 0 || c > 63) {
        return fail("rle string has invalid character '" + std::string(1, s[p]) +
                    "' at position " + std::to_string(p));
      }
      if (k > 12) return fail("rle string has a number too long at position " + std::to_string(p));
      x |= static_cast<long long>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= -1LL << (5 * k);  // sign-extend a negative delta
    }
    if (r.counts.size() > 2) x += static_cast<long long>(r.counts[r.counts.size() - 2]);
    if (x < 0 || x > 0xffffffffLL) {
      return fail("rle string decodes to an invalid count " + std::to_string(x) + " at run " +
                  std::to_string(r.counts.size() + 1));
    }
    r.counts.push_back(static_cast<std::uint32_t>(x));
  }
  std::uint64_t sum = 0;
  for (std::uint32_t c : r.counts) sum += c;
  const std::uint64_t area = static_cast<std::uint64_t>(height) * width;
  if (sum != area) {
    return fail("rle counts add up to " + std::to_string(sum) + " pixels but the mask is " +
                sizeText(width, height) + " (" + std::to_string(area) + " pixels)");
  }
  return r;
}

// ---- polygons --------------------------------------------------------------------------------
//
// Convention (as COCO's bbox): pixel (x, y) covers [x, x+1) x [y, y+1) and belongs to a polygon
// when its centre (x + 0.5, y + 0.5) lies inside under the even-odd rule. maskPolygons returns
// the crack boundary (the edges between foreground and background pixels, vertices on pixel
// corners), so rasterisePolygons(maskPolygons(m)) gives back exactly m, holes and 1-px features
// included. The outer boundaries and the holes found by cv::findContours with RETR_CCOMP name
// the same regions, but their vertices are pixel centres, which cannot round-trip 1-px parts.

std::vector<std::vector<double>> maskPolygons(const cv::Mat& mask) {
  std::vector<std::vector<double>> polys;
  if (mask.empty()) return polys;
  const cv::Mat m = resizeMask(mask, mask.size());
  const int w = m.cols, h = m.rows;
  auto fg = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && m.at<std::uint8_t>(y, x) != 0;
  };
  // Directed boundary edges with the foreground on the right (y down), keyed by start corner.
  // Direction: 0 = +x, 1 = +y, 2 = -x, 3 = -y.
  const int cw = w + 1;
  std::multimap<long long, int> edges;  // corner index -> direction
  auto key = [&](int x, int y) { return static_cast<long long>(y) * cw + x; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!fg(x, y)) continue;
      if (!fg(x, y - 1)) edges.emplace(key(x, y), 0);          // top edge, going +x
      if (!fg(x + 1, y)) edges.emplace(key(x + 1, y), 1);      // right edge, going +y
      if (!fg(x, y + 1)) edges.emplace(key(x + 1, y + 1), 2);  // bottom edge, going -x
      if (!fg(x - 1, y)) edges.emplace(key(x, y + 1), 3);      // left edge, going -y
    }
  }
  static const int dx[4] = {1, 0, -1, 0};
  static const int dy[4] = {0, 1, 0, -1};
  while (!edges.empty()) {
    auto it = edges.begin();
    const long long startKey = it->first;
    int x = static_cast<int>(startKey % cw), y = static_cast<int>(startKey / cw);
    int dir = it->second;
    edges.erase(it);
    std::vector<double> poly;
    int lastDir = -1;
    const int sx = x, sy = y;
    while (true) {
      if (dir != lastDir) {
        poly.push_back(x);
        poly.push_back(y);
        lastDir = dir;
      }
      x += dx[dir];
      y += dy[dir];
      if (x == sx && y == sy) break;
      // At a saddle corner two edges leave; turning right keeps diagonal foreground pixels
      // apart (either choice gives the same pixels under even-odd filling).
      auto range = edges.equal_range(key(x, y));
      auto chosen = range.first;
      if (std::distance(range.first, range.second) > 1) {
        for (auto e = range.first; e != range.second; ++e) {
          if (e->second == (dir + 1) % 4) chosen = e;
        }
      }
      if (chosen == edges.end() || chosen->first != key(x, y)) break;  // cannot happen
      dir = chosen->second;
      edges.erase(chosen);
    }
    if (poly.size() >= 6) polys.push_back(std::move(poly));
  }
  return polys;
}

Result<cv::Mat> rasterisePolygons(cv::Size size, const std::vector<std::vector<double>>& polys,
                                  PolygonFill fill) {
  if (size.width <= 0 || size.height <= 0) {
    return fail("cannot rasterise polygons into an empty " + sizeText(size.width, size.height) +
                " image");
  }
  for (std::size_t i = 0; i < polys.size(); ++i) {
    const auto& p = polys[i];
    if (p.size() % 2 != 0) {
      return fail("polygon " + std::to_string(i + 1) + " has an odd number of coordinates (" +
                  std::to_string(p.size()) + ")");
    }
    if (p.size() < 6) {
      return fail("polygon " + std::to_string(i + 1) + " has " + std::to_string(p.size() / 2) +
                  " points, at least 3 are needed");
    }
    for (std::size_t k = 0; k < p.size(); k += 2) {
      const double x = p[k], y = p[k + 1];
      if (!std::isfinite(x) || !std::isfinite(y) || x < 0 || y < 0 || x > size.width ||
          y > size.height) {
        return fail("polygon " + std::to_string(i + 1) + " has point (" + numberText(x) + ", " +
                    numberText(y) + ") outside the " + sizeText(size.width, size.height) +
                    " image");
      }
    }
  }
  cv::Mat out(size, CV_8UC1, cv::Scalar(0));
  std::vector<double> xs;
  // Even-odd fills every polygon in one pass; a union fills each polygon in a pass of its own.
  const std::size_t passes = fill == PolygonFill::Union ? polys.size() : 1;
  for (std::size_t pass = 0; pass < passes; ++pass) {
    const std::size_t first = fill == PolygonFill::Union ? pass : 0;
    const std::size_t last = fill == PolygonFill::Union ? pass + 1 : polys.size();
    for (int y = 0; y < size.height; ++y) {
      const double yc = y + 0.5;
      xs.clear();
      for (std::size_t i = first; i < last; ++i) {
        const auto& p = polys[i];
        const std::size_t n = p.size() / 2;
        for (std::size_t k = 0; k < n; ++k) {
          const double x1 = p[2 * k], y1 = p[2 * k + 1];
          const double x2 = p[2 * ((k + 1) % n)], y2 = p[2 * ((k + 1) % n) + 1];
          // Half-open rule: an edge counts when the scanline separates its end points.
          if ((y1 <= yc) == (y2 <= yc)) continue;
          xs.push_back(x1 + (yc - y1) * (x2 - x1) / (y2 - y1));
        }
      }
      std::sort(xs.begin(), xs.end());
      std::uint8_t* row = out.ptr<std::uint8_t>(y);
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        // Pixel x is inside when xa < x + 0.5 <= xb.
        const int from = std::max(0, static_cast<int>(std::floor(xs[k] - 0.5)) + 1);
        const int to = std::min(size.width - 1, static_cast<int>(std::floor(xs[k + 1] - 0.5)));
        for (int x = from; x <= to; ++x) row[x] = 255;
      }
    }
  }
  return out;
}

// ---- files -------------------------------------------------------------------------------------

namespace detail {

Result<cv::Mat> readAny(const std::string& path, const char* what, int flags) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return fail(std::string(what) + " '" + path + "' does not exist");
  }
  if (std::filesystem::is_directory(path, ec)) {
    return fail(std::string(what) + " '" + path + "' is a folder, not a file");
  }
  // OpenCV's decoders refuse images of more than 2^30 pixels (OPENCV_IO_MAX_IMAGE_PIXELS):
  // say so rather than that the file is broken.
  auto undecoded = [&](const std::string& detail) {
    const auto declared = declaredSize(path);
    if (declared && double(declared->width) * double(declared->height) > double(1 << 30)) {
      return fail(std::string(what) + " '" + path + "' declares " + sizeText(declared->width, declared->height) +
                  " pixels, more than the 2^30 OpenCV decodes");
    }
    return fail(std::string(what) + " '" + path + "' does not decode" + detail);
  };
  cv::Mat m;
  try {
    m = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    return undecoded(std::string(": ") + e.what());
  }
  if (m.data == nullptr) return undecoded("");
  if (m.empty() || m.cols == 0 || m.rows == 0) {
    return fail(std::string(what) + " '" + path + "' is " + sizeText(m.cols, m.rows));
  }
  return m;
}

}  // namespace detail

const std::vector<std::string>& imageExtensions() {
  static const std::vector<std::string> kExtensions = {"png", "jpg", "jpeg", "bmp", "tif",
                                                       "tiff", "webp", "pgm", "ppm", "pnm"};
  return kExtensions;
}

std::string imageExtensionsText() {
  std::string out;
  for (const std::string& e : imageExtensions()) out += (out.empty() ? "" : ", ") + e;
  return out;
}

namespace detail {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string extensionOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext.front() == '.') ext.erase(0, 1);
  return lower(ext);
}

}  // namespace detail

bool isImageExtension(std::string extension) {
  if (!extension.empty() && extension.front() == '.') extension.erase(0, 1);
  extension = detail::lower(extension);
  const auto& known = imageExtensions();
  return std::find(known.begin(), known.end(), extension) != known.end();
}

Result<cv::Mat> readImage(const std::string& path) {
  // Not IMREAD_UNCHANGED: that flag ignores the EXIF orientation, and a camera's JPEG would be
  // stored on its side (or upside down, where masks drawn in labelme or CVAT still fit its size)
  // while every other tool, and the exported filters (IMREAD_COLOR), show it upright. Any depth
  // and any colour keep 16-bit and grey files as they are; an alpha channel is dropped, as
  // cgprt::toEightBit does.
  HANDEYE_TRY(raw, detail::readAny(path, "image", cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR));
  try {
    return cgprt::toEightBit(raw.value());
  } catch (const cv::Exception& e) {
    return fail("image '" + path + "' cannot be converted to 8 bits: " + e.what());
  }
}

cv::Mat maskFromPixels(const cv::Mat& decoded, double cut) {
  std::vector<cv::Mat> planes;
  cv::split(decoded, planes);
  cv::Mat alpha;
  if (planes.size() == 4) {
    alpha = planes[3];
    planes.pop_back();
  }
  cv::Mat out(decoded.size(), CV_8UC1, cv::Scalar(0));
  for (const cv::Mat& p : planes) {
    cv::Mat on;
    cv::compare(p, cut, on, cut == 0.0 ? cv::CMP_NE : cv::CMP_GT);
    cv::bitwise_or(out, on, out);
  }
  if (!alpha.empty()) {
    // A transparent pixel is background whatever its colour.
    cv::Mat opaque;
    cv::compare(alpha, 0, opaque, cv::CMP_NE);
    cv::bitwise_and(out, opaque, out);
  }
  return out;
}

Result<void> writePng(const std::string& path, const cv::Mat& image) {
  if (image.empty()) return fail("cannot write '" + path + "': the image is empty");
  std::vector<std::uint8_t> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) {
      return fail("cannot write '" + path + "': png encoding failed");
    }
  } catch (const cv::Exception& e) {
    return fail("cannot write '" + path + "': " + e.what());
  }
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return fail("cannot write '" + path + "': " + std::strerror(errno));
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) return fail("cannot write '" + path + "': " + std::strerror(errno));
  return success();
}

}  // namespace handeye::imaging
