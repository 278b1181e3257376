// COCO instances JSON: export with RLE or polygon segmentations, import of both.

#include "shared.h"

#include <handeye/imaging/imaging.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>
#include <set>
#include <stdexcept>

namespace fs = std::filesystem;
using nlohmann::json;

namespace handeye::interchange {

using detail::quoted;
using detail::sizeText;

namespace {

std::string nowUtc() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// The marker of the files this version writes: one object per annotation, and each image's
// labelled categories listed (so an image labelled "nothing here" keeps its empty mask).
constexpr const char* kObjectsKey = "handeye_objects";
constexpr const char* kLabelledKey = "handeye_labelled_category_ids";

/// One 8-connected component of a mask: a COCO object.
struct Component {
  cv::Rect box;
  int area = 0;
  cv::Mat mask;  ///< CV_8UC1 0/255 over `box`
};

std::vector<Component> componentsOf(const cv::Mat& mask) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Component> out;
  for (int l = 1; l < n; ++l) {
    Component c;
    c.box = {stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
             stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT)};
    c.area = stats.at<int>(l, cv::CC_STAT_AREA);
    cv::compare(labels(c.box), l, c.mask, cv::CMP_EQ);
    out.push_back(std::move(c));
  }
  return out;
}

/// The component with its holes (background not 4-connected to the outside) filled.
cv::Mat withoutHoles(const cv::Mat& component) {
  cv::Mat padded;
  cv::copyMakeBorder(component, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::floodFill(padded, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
  cv::Mat filled;
  cv::compare(padded(cv::Rect(1, 1, component.cols, component.rows)), 128, filled, cv::CMP_NE);
  return filled;
}

}  // namespace

Result<CocoExport> exportCoco(project::Project& project, const fs::path& file,
                              const std::string& className, bool polygons) {
  try {
    HANDEYE_TRY(classes, project.classes());
    std::vector<project::LabelClass> chosen;
    for (const auto& c : classes.value()) {
      if (className.empty() || c.name == className) chosen.push_back(c);
    }
    if (!className.empty() && chosen.empty()) {
      return fail("class '" + className + "' does not exist");
    }
    HANDEYE_TRY(images, project.images());
    json doc;
    doc["info"] = {{"description", "exported by handeye"},
                   {"date_created", nowUtc()},
                   {"version", "1.0"},
                   {kObjectsKey, true}};
    doc["licenses"] = json::array();
    json categories = json::array();
    json annotations = json::array();
    std::map<project::Id, std::vector<project::Id>> labelled;  // image -> category ids
    CocoExport report;
    std::set<project::Id> holeImages;
    for (const auto& c : chosen) {
      categories.push_back({{"id", c.id}, {"name", c.name}, {"supercategory", ""},
                            {"color", c.color}});
      HANDEYE_TRY(latest, project.latestMasks(c.id));
      for (const auto& info : latest.value()) {
        HANDEYE_TRY(loaded, project.loadMask(info.imageId, c.id, info.revision));
        if (!loaded.value()) continue;
        labelled[info.imageId].push_back(c.id);
        const cv::Mat mask = imaging::resizeMask(*loaded.value(), loaded.value()->size());
        // Each object its own annotation with iscrowd 0: detectron2, MMDetection, the YOLO
        // converters and COCOeval skip or ignore iscrowd-1 annotations, and an instance is one
        // object, not the union of a class's objects in an image.
        cv::Mat whole;
        if (!polygons) whole = cv::Mat::zeros(mask.size(), CV_8UC1);
        for (const Component& k : componentsOf(mask)) {
          json a = {{"id", report.objects + 1},
                    {"image_id", info.imageId},
                    {"category_id", c.id},
                    {"area", k.area},
                    {"bbox", json::array({k.box.x, k.box.y, k.box.width, k.box.height})},
                    {"iscrowd", 0}};
          if (polygons) {
            // COCO polygons cannot hold holes (pycocotools unions an object's polygons), so
            // an object's outer boundary is written and its holes are reported.
            const cv::Mat outer = withoutHoles(k.mask);
            const int filledArea = cv::countNonZero(outer);
            if (filledArea != k.area) {
              ++report.filledHoles;
              holeImages.insert(info.imageId);
              a["area"] = filledArea;  // the area of what the polygons hold
            }
            json polys = json::array();
            for (auto poly : imaging::maskPolygons(outer)) {
              for (std::size_t i = 0; i < poly.size(); i += 2) {
                poly[i] += k.box.x;
                poly[i + 1] += k.box.y;
              }
              polys.push_back(std::move(poly));
            }
            a["segmentation"] = std::move(polys);
          } else {
            whole(k.box).setTo(255, k.mask);
            const imaging::Rle rle = imaging::encodeRle(whole);
            whole(k.box).setTo(0);
            a["segmentation"] = {{"size", {rle.height, rle.width}},
                                 {"counts", imaging::rleToString(rle)}};
          }
          annotations.push_back(std::move(a));
          ++report.objects;
        }
      }
    }
    json jsonImages = json::array();
    for (const auto& i : images.value()) {
      json entry = {{"id", i.id},
                    {"file_name", i.name + ".png"},
                    {"width", i.width},
                    {"height", i.height},
                    {"handeye_role", project::roleName(i.role)}};
      auto l = labelled.find(i.id);
      entry[kLabelledKey] = l == labelled.end() ? json::array() : json(l->second);
      jsonImages.push_back(std::move(entry));
    }
    report.images = static_cast<int>(jsonImages.size());
    report.holeImages = static_cast<int>(holeImages.size());
    doc["images"] = jsonImages;
    doc["categories"] = categories;
    doc["annotations"] = annotations;
    HANDEYE_TRY(written, writeFileAtomically(file, doc.dump(1)));
    return report;
  } catch (const std::exception& e) {
    return fail("cannot export coco " + quoted(file) + ": " + e.what());
  }
}

namespace {

// A number field that is not a whole number in its range: reported as a message, never
// converted (nlohmann's get<int>() of 1e12 is undefined behaviour: UBSan in fuzz_coco_json
// reports it on the seeds huge_width.json / huge_ids.json).
struct BadNumber : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The value of a JSON integer field; throws BadNumber naming `what` when it is not a whole
/// number in [lo, hi].
long long wholeNumber(const json& v, const std::string& what, long long lo, long long hi) {
  const std::string range = " is not a whole number in [" + std::to_string(lo) + ", " +
                            std::to_string(hi) + "]";
  if (v.is_number_unsigned()) {
    const auto u = v.get<unsigned long long>();
    if (u > static_cast<unsigned long long>(hi)) throw BadNumber(what + " " + v.dump() + range);
    return static_cast<long long>(u);
  }
  if (v.is_number_integer()) {
    const long long i = v.get<long long>();
    if (i < lo || i > hi) throw BadNumber(what + " " + v.dump() + range);
    return i;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    // Both bounds are exact doubles for the ranges used here (|bound| <= 2^53).
    if (!std::isfinite(d) || d != std::floor(d) || d < double(lo) || d > double(hi))
      throw BadNumber(what + " " + v.dump() + range);
    return static_cast<long long>(d);
  }
  throw BadNumber(what + " " + v.dump() + " is not a number");
}

// Image sides (beyond any camera, and within int); ids as JSON numbers exact in a double.
constexpr long long kMaxSide = 1 << 20;
constexpr long long kMaxId = (1LL << 53) - 1;

int sideNumber(const json& v, const std::string& what) {
  return static_cast<int>(wholeNumber(v, what, 0, kMaxSide));
}
long long idNumber(const json& v, const std::string& what) { return wholeNumber(v, what, -kMaxId, kMaxId); }

// Decodes one annotation's segmentation into a mask of the image's size. Its polygons are
// united as pycocotools unites them (each filled on its own), or with `evenOdd` filled together
// (the holes of earlier handeye files are polygons of their own).
Result<cv::Mat> decodeSegmentation(const json& seg, int width, int height,
                                   const std::string& where, bool evenOdd, int& clipped) {
  if (seg.is_object()) {
    if (!seg.contains("size") || !seg["size"].is_array() || seg["size"].size() != 2 ||
        !seg.contains("counts")) {
      return fail(where + ": rle segmentation needs \"size\" [h, w] and \"counts\"");
    }
    const int h = sideNumber(seg["size"][0], where + ": rle height");
    const int w = sideNumber(seg["size"][1], where + ": rle width");
    if (h != height || w != width) {
      return fail(where + ": rle size is " + sizeText(w, h) + " but the image is " +
                  sizeText(width, height));
    }
    imaging::Rle rle;
    if (seg["counts"].is_string()) {
      auto parsed = imaging::rleFromString(seg["counts"].get<std::string>(), h, w);
      if (!parsed) return fail(where + ": " + parsed.message());
      rle = parsed.value();
    } else if (seg["counts"].is_array()) {
      rle.height = h;
      rle.width = w;
      for (const json& c : seg["counts"]) {
        if (!c.is_number_integer() || (!c.is_number_unsigned() && c.get<long long>() < 0) ||
            c.get<unsigned long long>() > 0xffffffffULL) {
          return fail(where + ": rle counts must be non-negative integers below 2^32");
        }
        rle.counts.push_back(static_cast<std::uint32_t>(c.get<unsigned long long>()));
      }
    } else {
      return fail(where + ": rle counts must be a string or a list");
    }
    auto mask = imaging::decodeRle(rle);
    if (!mask) return fail(where + ": " + mask.message());
    return mask.value();
  }
  if (seg.is_array()) {
    std::vector<std::vector<double>> polys;
    for (const json& p : seg) {
      if (!p.is_array()) return fail(where + ": a polygon must be a list of numbers");
      std::vector<double> flat;
      for (const json& v : p) {
        if (!v.is_number()) return fail(where + ": a polygon must be a list of numbers");
        flat.push_back(v.get<double>());
      }
      // Tools draw to the image's edge and round or drag a little past it: within 2 % of a
      // side, a point is moved onto the edge, as pycocotools clips it; farther out is an error.
      for (std::size_t k = 0; k + 1 < flat.size(); k += 2) {
        const double side[2] = {static_cast<double>(width), static_cast<double>(height)};
        for (int a = 0; a < 2; ++a) {
          double& v = flat[k + a];
          const double slack = 0.02 * side[a];
          if (std::isfinite(v) && ((v < 0 && v >= -slack) || (v > side[a] && v <= side[a] + slack))) {
            v = std::clamp(v, 0.0, side[a]);
            ++clipped;
          }
        }
      }
      polys.push_back(std::move(flat));
    }
    auto mask = imaging::rasterisePolygons(
        {width, height}, polys, evenOdd ? imaging::PolygonFill::EvenOdd : imaging::PolygonFill::Union);
    if (!mask) return fail(where + ": " + mask.message());
    return mask.value();
  }
  return fail(where + ": segmentation must be an rle object or a list of polygons");
}

}  // namespace

Result<MaskImport> importCoco(project::Project& project, const fs::path& file,
                              const std::string& className, Progress onImported) {
  HANDEYE_TRY(text, detail::readFile(file));
  const std::string name = "coco " + quoted(file);
  json doc;
  try {
    doc = json::parse(text.value());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e3032
    return fail(name + " is not valid JSON: " + e.what());
  }
  try {
    if (!doc.is_object() || !doc.contains("images") || !doc["images"].is_array() ||
        !doc.contains("annotations") || !doc["annotations"].is_array() ||
        !doc.contains("categories") || !doc["categories"].is_array()) {
      return fail(name + " has no \"images\", \"annotations\" and \"categories\" lists");
    }
    HANDEYE_TRY(known, detail::imagesByName(project));
    MaskImport report;
    const json* info = doc.contains("info") && doc["info"].is_object() ? &doc["info"] : nullptr;
    const bool evenOdd = info && info->value("description", json()) == "exported by handeye" &&
                         !info->value(kObjectsKey, false);
    // COCO image id -> project image (matched by file stem).
    std::map<long long, project::ImageInfo> imageOf;
    std::set<long long> unmatched;
    for (const json& i : doc["images"]) {
      const long long id = idNumber(i.at("id"), "image id");
      const std::string stem = fs::path(i.at("file_name").get<std::string>()).stem().string();
      auto match = known.value().find(stem);
      if (match == known.value().end()) {
        report.skipped.push_back(i.at("file_name").get<std::string>());
        unmatched.insert(id);
        continue;
      }
      const auto& info = match->second;
      if (i.contains("width") && i.contains("height") &&
          (sideNumber(i["width"], "image '" + stem + "': width") != info.width ||
           sideNumber(i["height"], "image '" + stem + "': height") != info.height)) {
        return fail(name + ": image '" + stem + "' is " +
                    sizeText(sideNumber(i["width"], "width"), sideNumber(i["height"], "height")) +
                    " but the project image is " + sizeText(info.width, info.height));
      }
      imageOf.emplace(id, info);
    }
    std::map<long long, std::pair<std::string, std::string>> categoryOf;  // name, colour
    std::map<std::string, std::string> colors;
    for (const json& c : doc["categories"]) {
      const std::string cname = c.at("name").get<std::string>();
      const std::string color = c.contains("color") && c["color"].is_string()
                                    ? c["color"].get<std::string>()
                                    : std::string();
      categoryOf[idNumber(c.at("id"), "category '" + cname + "': id")] = {cname, color};
      colors[cname] = color;
    }
    if (!className.empty()) {
      bool found = false;
      for (const auto& [id, c] : categoryOf) found = found || c.first == className;
      if (!found) return fail(name + " has no category '" + className + "'");
    }
    // Union of every annotation of one (image, category), in first-seen order.
    std::map<std::pair<long long, std::string>, std::size_t> slot;
    std::vector<detail::PendingMask> pending;
    int index = 0;
    int clipped = 0;  // polygon coordinates just outside their image, moved onto its edge
    for (const json& a : doc["annotations"]) {
      ++index;
      const std::string where = name + ": annotation " + std::to_string(index);
      const long long imageId = idNumber(a.at("image_id"), where + ": image_id");
      const long long categoryId = idNumber(a.at("category_id"), where + ": category_id");
      auto category = categoryOf.find(categoryId);
      if (category == categoryOf.end()) {
        return fail(where + " has unknown category_id " + std::to_string(categoryId));
      }
      if (!className.empty() && category->second.first != className) continue;
      auto image = imageOf.find(imageId);
      if (image == imageOf.end()) {
        if (unmatched.count(imageId)) continue;
        return fail(where + " has unknown image_id " + std::to_string(imageId));
      }
      if (!a.contains("segmentation")) return fail(where + " has no segmentation");
      if (a["segmentation"].is_array() && a["segmentation"].empty()) {
        // A box-only annotation (CVAT writes rectangles so): an empty mask would label the
        // object in the box as background.
        report.warnings.push_back("annotation " + std::to_string(index) + " (image '" +
                                  image->second.name + "') has a box but no segmentation: not imported");
        continue;
      }
      HANDEYE_TRY(mask, decodeSegmentation(a["segmentation"], image->second.width,
                                           image->second.height, where, evenOdd, clipped));
      const auto key = std::make_pair(imageId, category->second.first);
      auto s = slot.find(key);
      if (s == slot.end()) {
        slot.emplace(key, pending.size());
        pending.push_back({image->second.id, image->second.name, category->second.first,
                           mask.value()});
      } else {
        cv::bitwise_or(pending[s->second].mask, mask.value(), pending[s->second].mask);
      }
    }
    if (clipped > 0) {
      report.warnings.push_back(std::to_string(clipped) +
                                " polygon coordinate(s) just outside their image were moved onto its edge");
    }
    // Categories an image was labelled for that have no object there: an empty mask.
    for (const json& i : doc["images"]) {
      if (!i.contains(kLabelledKey)) continue;
      const long long imageId = idNumber(i.at("id"), "image id");
      auto image = imageOf.find(imageId);
      if (image == imageOf.end()) continue;
      if (!i[kLabelledKey].is_array()) {
        return fail(name + ": image '" + image->second.name + "': " + kLabelledKey + " must be a list of category ids");
      }
      for (const json& c : i[kLabelledKey]) {
        const long long categoryId = idNumber(c, "image '" + image->second.name + "': labelled category id");
        auto category = categoryOf.find(categoryId);
        if (category == categoryOf.end()) {
          return fail(name + ": image '" + image->second.name + "' is labelled for unknown category_id " +
                      std::to_string(categoryId));
        }
        if (!className.empty() && category->second.first != className) continue;
        const auto key = std::make_pair(imageId, category->second.first);
        if (slot.count(key)) continue;
        slot.emplace(key, pending.size());
        pending.push_back({image->second.id, image->second.name, category->second.first,
                           cv::Mat::zeros(image->second.height, image->second.width, CV_8UC1)});
      }
    }
    HANDEYE_TRY(saved, detail::saveMasks(project, pending, colors, "import coco", onImported));
    report.imported = saved.value();
    return report;
  } catch (const BadNumber& e) {
    const std::string m = e.what();
    return fail(m.rfind(name, 0) == 0 ? m : name + ": " + m);
  } catch (const json::exception& e) {
    return fail(name + " is not a coco instances file: " + e.what());
  } catch (const cv::Exception& e) {
    return fail(name + ": " + e.what());
  }
}

}  // namespace handeye::interchange
