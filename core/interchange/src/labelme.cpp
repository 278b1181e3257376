// labelme JSON import (polygon, rectangle, circle and mask shapes).

#include "shared.h"

#include <handeye/imaging/imaging.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace handeye::interchange {

using detail::quoted;
using detail::sizeText;

namespace {

constexpr double kPi = 3.14159265358979323846;
// Largest image side accepted from a labelme file (far beyond any camera; keeps sizes in int).
constexpr int kMaxSide = 1 << 20;

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// A "mask" shape (labelme 5.3 on, e.g. from its AI masks): points are the inclusive pixel
// corners (x1, y1), (x2, y2) of a box, truncated to integers as labelme does, and "mask" is a
// base64 PNG of exactly that box (labelme writes 0/1; any non-zero pixel is foreground).
Result<cv::Mat> maskShape(const json& shape, const std::vector<cv::Point2d>& pts, cv::Size size) {
  if (pts.size() != 2) return fail("needs 2 points (the box's corners)");
  if (!shape.contains("mask") || !shape["mask"].is_string()) {
    return fail("has no \"mask\" (a base64 PNG)");
  }
  const int x1 = static_cast<int>(std::min(pts[0].x, pts[1].x));
  const int y1 = static_cast<int>(std::min(pts[0].y, pts[1].y));
  const int x2 = static_cast<int>(std::max(pts[0].x, pts[1].x));
  const int y2 = static_cast<int>(std::max(pts[0].y, pts[1].y));
  if (x2 >= size.width || y2 >= size.height) {
    return fail("has its box's corner (" + std::to_string(x2) + ", " + std::to_string(y2) +
                ") outside the " + sizeText(size.width, size.height) + " image");
  }
  auto bytes = detail::decodeBase64(shape["mask"].get<std::string>());
  if (!bytes) return fail("has a \"mask\" that is not base64: " + bytes.message());
  // The size from the PNG header, checked before decoding: a file may claim any size.
  const std::vector<std::uint8_t>& png = bytes.value();
  const auto declared = imaging::declaredSize(png.data(), png.size());
  if (!declared) return fail("has a \"mask\" that is not a PNG image");
  const cv::Size box(x2 - x1 + 1, y2 - y1 + 1);
  if (*declared != box) {
    return fail("has a " + sizeText(declared->width, declared->height) + " mask for its " +
                sizeText(box.width, box.height) + " box");
  }
  cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  if (decoded.empty() || decoded.size() != box) {
    return fail("has a \"mask\" that is not a readable PNG image");
  }
  cv::Mat out(size, CV_8UC1, cv::Scalar(0));
  imaging::maskFromPixels(decoded).copyTo(out(cv::Rect(cv::Point(x1, y1), box)));
  return out;
}

// One labelme file, parsed and rasterised but not saved.
Result<void> readLabelmeFile(const fs::path& file, const std::map<std::string, project::ImageInfo>& known,
                             const std::string& className, std::vector<detail::PendingMask>& pending,
                             MaskImport& report) {
  const std::string name = "labelme " + quoted(file);
  HANDEYE_TRY(text, detail::readFile(file));
  json doc;
  try {
    doc = json::parse(text.value());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e3032
    return fail(name + " is not valid JSON: " + e.what());
  }
  try {
    if (!doc.is_object() || !doc.contains("shapes") || !doc["shapes"].is_array()) {
      return fail(name + " has no \"shapes\" list");
    }
    // imagePath is relative to the JSON file in labelme; only its stem matters here.
    std::string stem = file.stem().string();
    if (doc.contains("imagePath") && doc["imagePath"].is_string() &&
        !doc["imagePath"].get<std::string>().empty()) {
      std::string p = doc["imagePath"].get<std::string>();
      std::replace(p.begin(), p.end(), '\\', '/');  // files written on Windows
      stem = fs::path(p).stem().string();
    }
    auto image = known.find(stem);
    if (image == known.end()) {
      report.skipped.push_back(file.filename().string());
      return success();
    }
    const project::ImageInfo& info = image->second;
    // imageWidth / imageHeight are optional; when present they must be pixel counts that match
    // the stored image. Read as double first: get<int>() of 1e12 would overflow.
    for (const char* key : {"imageWidth", "imageHeight"}) {
      if (!doc.contains(key) || doc[key].is_null()) continue;
      const json& v = doc[key];
      const double d = v.is_number() ? v.get<double>() : -1.0;
      if (!v.is_number() || !std::isfinite(d) || d < 1 || d > kMaxSide || d != std::floor(d)) {
        return fail(name + ": " + key + " " + v.dump() + " is not a pixel count (1 to " +
                    std::to_string(kMaxSide) + ")");
      }
    }
    if (doc.contains("imageWidth") && doc.contains("imageHeight") &&
        doc["imageWidth"].is_number() && doc["imageHeight"].is_number() &&
        (doc["imageWidth"].get<double>() != info.width ||
         doc["imageHeight"].get<double>() != info.height)) {
      return fail(name + " is for a " +
                  sizeText(static_cast<int>(doc["imageWidth"].get<double>()),
                           static_cast<int>(doc["imageHeight"].get<double>())) +
                  " image but '" + stem + "' is " + sizeText(info.width, info.height));
    }
    const cv::Size size(info.width, info.height);
    std::map<std::string, cv::Mat> byLabel;
    std::vector<std::string> order;
    int index = 0;
    for (const json& shape : doc["shapes"]) {
      ++index;
      // Files of old labelme versions have no shape_type, or null: a polygon.
      const std::string type = shape.contains("shape_type") && !shape["shape_type"].is_null()
                                   ? shape["shape_type"].get<std::string>()
                                   : std::string("polygon");
      const std::string label = shape.at("label").get<std::string>();
      const std::string what = type + " " + std::to_string(index);
      if (label.empty()) return fail(name + ": " + what + " has an empty label");
      if (!className.empty() && label != className) continue;
      std::vector<cv::Point2d> pts;
      for (const json& p : shape.at("points")) {
        if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
          return fail(name + ": " + what + " has a point that is not [x, y]");
        }
        pts.emplace_back(p[0].get<double>(), p[1].get<double>());
      }
      for (const cv::Point2d& p : pts) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || p.x < 0 || p.y < 0 ||
            p.x > size.width || p.y > size.height) {
          return fail(name + ": " + what + " has point (" + numberText(p.x) + ", " +
                      numberText(p.y) + ") outside the " + sizeText(size.width, size.height) +
                      " image");
        }
      }
      // labelme points are pixel centres: shift to handeye's pixel-corner convention.
      std::vector<double> flat;
      auto add = [&](double x, double y) {
        flat.push_back(std::clamp(x + 0.5, 0.0, static_cast<double>(size.width)));
        flat.push_back(std::clamp(y + 0.5, 0.0, static_cast<double>(size.height)));
      };
      if (type == "polygon") {
        if (pts.size() < 3) {
          return fail(name + ": " + what + " has " + std::to_string(pts.size()) +
                      " points, at least 3 are needed");
        }
        for (const auto& p : pts) add(p.x, p.y);
      } else if (type == "rectangle") {
        if (pts.size() != 2) return fail(name + ": " + what + " needs 2 points");
        const double x0 = std::min(pts[0].x, pts[1].x), x1 = std::max(pts[0].x, pts[1].x);
        const double y0 = std::min(pts[0].y, pts[1].y), y1 = std::max(pts[0].y, pts[1].y);
        // labelme fills the corner pixels too: the rectangle covers [x0, x1] in pixel centres.
        add(x0 - 0.5, y0 - 0.5);
        add(x1 + 0.5, y0 - 0.5);
        add(x1 + 0.5, y1 + 0.5);
        add(x0 - 0.5, y1 + 0.5);
      } else if (type == "circle") {
        if (pts.size() != 2) return fail(name + ": " + what + " needs 2 points");
        const double r = std::hypot(pts[1].x - pts[0].x, pts[1].y - pts[0].y);
        const int n = std::max(16, static_cast<int>(std::ceil(2 * kPi * r)));
        for (int k = 0; k < n; ++k) {
          const double t = 2 * kPi * k / n;
          add(pts[0].x + (r + 0.5) * std::cos(t), pts[0].y + (r + 0.5) * std::sin(t));
        }
      } else if (type != "mask") {
        report.warnings.push_back(file.filename().string() + ": " + what + " ignored (" +
                                  type + " has no area)");
        continue;
      }
      auto filled = type == "mask" ? maskShape(shape, pts, size)
                                   : imaging::rasterisePolygons(size, {flat});
      // maskShape says what the shape lacks; rasterisePolygons names its polygon itself.
      if (!filled) {
        return fail(name + ": " + what + (type == "mask" ? " " : ": ") + filled.message());
      }
      auto it = byLabel.find(label);
      if (it == byLabel.end()) {
        byLabel.emplace(label, filled.value());
        order.push_back(label);
      } else {
        // Shapes of one label unite (labelme has no holes within one label).
        cv::bitwise_or(it->second, filled.value(), it->second);
      }
    }
    for (const std::string& label : order) {
      pending.push_back({info.id, info.name, label, byLabel[label]});
    }
    return success();
  } catch (const json::exception& e) {
    return fail(name + " is not a labelme file: " + e.what());
  } catch (const cv::Exception& e) {
    return fail(name + ": " + e.what());
  }
}

}  // namespace

Result<MaskImport> importLabelme(project::Project& project, const fs::path& path,
                                 const std::string& className, Progress onImported) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail("labelme " + quoted(path) + " does not exist");
  std::vector<fs::path> files;
  if (fs::is_directory(path, ec)) {
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file() && e.path().extension() == ".json") {
        files.push_back(path / e.path().filename());
      }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) return fail("folder " + quoted(path) + " has no labelme .json files");
  } else {
    files.push_back(path);
  }
  HANDEYE_TRY(known, detail::imagesByName(project));
  MaskImport report;
  std::vector<detail::PendingMask> pending;
  for (const fs::path& f : files) {
    HANDEYE_TRY(ok, readLabelmeFile(f, known.value(), className, pending, report));
  }
  // Two files for one image and label unite as well.
  std::vector<detail::PendingMask> merged;
  for (auto& m : pending) {
    auto same = std::find_if(merged.begin(), merged.end(), [&](const detail::PendingMask& o) {
      return o.image == m.image && o.className == m.className;
    });
    if (same == merged.end()) {
      merged.push_back(m);
    } else {
      cv::bitwise_or(same->mask, m.mask, same->mask);
    }
  }
  HANDEYE_TRY(saved, detail::saveMasks(project, merged, {}, "import labelme", onImported));
  report.imported = saved.value();
  return report;
}

}  // namespace handeye::interchange
