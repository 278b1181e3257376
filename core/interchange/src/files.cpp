// Folders of images and mask PNGs, and atomic file writes.

#include "shared.h"

#include <handeye/imaging/imaging.h>

#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>

namespace fs = std::filesystem;

namespace handeye::interchange {

using detail::quoted;
using detail::sizeText;

namespace {

constexpr int kMaxSide = 8192;  // project::Project::addImage refuses larger images

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The labels of `className` named by the label map an export put beside its mask folder (or
// one folder up): CVAT's labelmap.txt ("hand:250,50,83::", colours) or labelme2voc's
// class_names.txt (one name per line, the line's index is the value). Names compare without
// case. Sets `source` to the file used.
std::optional<imaging::MaskValues> labelsFromLabelMap(const fs::path& dir, const std::string& className,
                                                      fs::path& source) {
  std::error_code ec;
  fs::path here = fs::absolute(dir, ec).lexically_normal();
  if (!here.has_filename()) here = here.parent_path();  // "masks/"
  for (const fs::path& folder : {here, here.parent_path()}) {
    if (folder.empty()) continue;
    const fs::path labelmap = folder / "labelmap.txt";
    if (fs::is_regular_file(labelmap, ec)) {
      std::ifstream in(labelmap);
      std::string line;
      while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        const auto colon = line.find(':');
        if (colon == std::string::npos || lower(line.substr(0, colon)) != lower(className)) continue;
        int r = -1, g = -1, b = -1;
        if (std::sscanf(line.c_str() + colon + 1, "%d,%d,%d", &r, &g, &b) != 3 || r < 0 || g < 0 || b < 0 ||
            r > 255 || g > 255 || b > 255)
          continue;
        imaging::MaskValues v;
        v.kind = imaging::MaskValues::Kind::Colors;
        v.colors.push_back({std::uint8_t(r), std::uint8_t(g), std::uint8_t(b)});
        source = labelmap;
        return v;
      }
    }
    const fs::path names = folder / "class_names.txt";
    if (fs::is_regular_file(names, ec)) {
      std::ifstream in(names);
      std::string line;
      for (int index = 0; std::getline(in, line); ++index) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (lower(line) != lower(className)) continue;
        imaging::MaskValues v;
        v.kind = imaging::MaskValues::Kind::Values;
        v.values.push_back(index);
        source = names;
        return v;
      }
    }
  }
  return std::nullopt;
}

// Decoded, checked image waiting to be committed.
struct PendingImage {
  std::string name;
  cv::Mat pixels;
  fs::path file;  ///< the file it comes from
};

}  // namespace

bool isImageFile(const fs::path& file) {
  return imaging::isImageExtension(file.extension().string());
}

Result<std::vector<fs::path>> listImageFiles(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return fail("folder " + quoted(dir) + " does not exist");
  if (!fs::is_directory(dir, ec)) return fail(quoted(dir) + " is not a folder");
  std::vector<fs::path> files;
  fs::directory_iterator it(dir, ec);
  if (ec) return fail("cannot list folder " + quoted(dir) + ": " + ec.message());
  for (const fs::directory_entry& e : it) {
    std::error_code fileEc;
    if (e.is_regular_file(fileEc) && isImageFile(e.path())) {
      files.push_back(dir / e.path().filename());
    }
  }
  if (files.empty()) {
    return fail("folder " + quoted(dir) + " has no images (" + imaging::imageExtensionsText() + ")");
  }
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return files;
}

Result<int> importImages(project::Project& project, const fs::path& dir, project::Role role,
                         Progress onImported, std::vector<SamePixels>* samePixels) {
  HANDEYE_TRY(files, listImageFiles(dir));
  HANDEYE_TRY(known, detail::imagesByName(project));
  // Phase 1: decode and check everything; nothing is written when any file is wrong.
  std::vector<PendingImage> pending;
  std::map<std::string, std::string> names;  // stored name -> "file" or "file page N"
  for (const fs::path& file : files.value()) {
    // A size the project cannot store is refused before the file is decoded.
    if (const auto declared = imaging::declaredSize(file.string());
        declared && (declared->width > kMaxSide || declared->height > kMaxSide)) {
      return fail("image " + quoted(file) + " is " + sizeText(declared->width, declared->height) + ", larger than " +
                  sizeText(kMaxSide, kMaxSide));
    }
    // A multi-page TIFF (an image stack) gives one image per page, "<stem>_001" on.
    auto pages = imaging::readImagePages(file.string());
    if (!pages) return pages.error();
    const int count = static_cast<int>(pages.value().size());
    for (int page = 0; page < count; ++page) {
      const std::string stem = imaging::pageName(file.stem().string(), page, count);
      const std::string where = count > 1 ? " page " + std::to_string(page + 1) : std::string();
      const std::string what = file.filename().string() + where;
      auto twin = names.find(stem);
      if (twin != names.end()) {
        return fail("folder " + quoted(dir) + " has two images named '" + stem + "' (" + twin->second + ", " +
                    what + ")");
      }
      names.emplace(stem, what);
      const cv::Mat& m = pages.value()[page];
      if (m.cols > kMaxSide || m.rows > kMaxSide) {
        return fail("image " + quoted(file) + where + " is " + sizeText(m.cols, m.rows) + ", larger than " +
                    sizeText(kMaxSide, kMaxSide));
      }
      auto existing = known.value().find(stem);
      if (existing != known.value().end()) {
        HANDEYE_TRY(stored, project.loadImage(existing->second.id));
        const cv::Mat& s = stored.value();
        const bool same = s.size() == m.size() && s.type() == m.type() && cv::norm(s, m, cv::NORM_INF) == 0.0;
        if (!same) {
          return fail("image " + quoted(file) + where + ": the project already has a different image named '" +
                      stem + "'");
        }
      }
      pending.push_back({stem, m, file});
    }
  }
  // Phase 2: one transaction per image, so that a killed import keeps every image it reported.
  // addImage stores each content once and returns the id of pixels it already has; when that
  // id carries another name, this name was not stored and must not be reported as imported.
  std::map<project::Id, std::string> nameOf;
  for (const auto& [name, info] : known.value()) nameOf.emplace(info.id, name);
  const int total = static_cast<int>(pending.size());
  int imported = 0;
  for (int i = 0; i < total; ++i) {
    project::Id id = 0;
    auto added = project.transaction([&]() -> Result<void> {
      HANDEYE_TRY(stored, project.addImage(pending[i].name, pending[i].pixels, role));
      id = stored.value();
      return success();
    });
    if (!added) return fail("cannot import " + quoted(pending[i].file) + ": " + added.message());
    const auto named = nameOf.emplace(id, pending[i].name).first;
    if (named->second != pending[i].name) {
      if (samePixels) samePixels->push_back({pending[i].name, named->second});
      continue;
    }
    ++imported;
    if (onImported) onImported(pending[i].name, i + 1, total);
  }
  return imported;
}

Result<MaskImport> importMasks(project::Project& project, const fs::path& dir,
                               const std::string& className, Progress onImported,
                               imaging::MaskValues values) {
  if (className.empty()) return fail("a class name is needed to import masks");
  MaskImport report;
  if (values.kind == imaging::MaskValues::Kind::Auto) {
    fs::path source;
    if (auto named = labelsFromLabelMap(dir, className, source)) {
      values = *named;
      report.warnings.push_back("the labels of '" + className + "' are " + imaging::maskValuesText(values) +
                                ", as " + quoted(source) + " names them");
    }
  }
  HANDEYE_TRY(files, listImageFiles(dir));
  HANDEYE_TRY(known, detail::imagesByName(project));
  std::vector<detail::PendingMask> pending;
  std::set<std::string> seen;
  // Datasets often name a mask after its image plus a suffix ("img_004_mask.png", ISIC's
  // "_segmentation"): the exact stem first, then the stem without one of these.
  static const char* kSuffixes[] = {"_mask", "-mask", ".mask", "_masks", "_label", "-label", "_labels",
                                    "_gt", "-gt", "_seg", "-seg", "_segmentation"};
  std::map<std::string, int> bySuffix;
  int empty = 0;  // masks with no foreground pixel
  for (const fs::path& file : files.value()) {
    // A multi-page TIFF holds the masks of an image stack, whose pages import as
    // "<stem>_001" on: the file matches when its first page's name does.
    const int count = imaging::pageCount(file.string());
    const std::string fileStem = file.stem().string();
    const auto matches = [&](const std::string& base) {
      return known.value().count(imaging::pageName(base, 0, count)) > 0;
    };
    std::string base = matches(fileStem) ? fileStem : std::string();
    for (const char* suffix : kSuffixes) {
      if (!base.empty()) break;
      const std::string sfx = suffix;
      if (fileStem.size() > sfx.size() && lower(fileStem.substr(fileStem.size() - sfx.size())) == sfx &&
          matches(fileStem.substr(0, fileStem.size() - sfx.size()))) {
        base = fileStem.substr(0, fileStem.size() - sfx.size());
        ++bySuffix[sfx];
      }
    }
    if (base.empty()) {
      report.skipped.push_back(file.filename().string());
      continue;
    }
    // A one-page mask must have its image's size: a file that declares another is refused
    // before it is decoded.
    if (const auto image = known.value().find(base); count == 1 && image != known.value().end()) {
      const auto declared = imaging::declaredSize(file.string());
      if (declared && (declared->width != image->second.width || declared->height != image->second.height)) {
        return fail("mask " + quoted(file) + " is " + sizeText(declared->width, declared->height) + " but its image '" +
                    base + "' is " + sizeText(image->second.width, image->second.height));
      }
    }
    auto pages = imaging::readMaskPages(file.string(), values);
    if (!pages) return pages.error();
    if (static_cast<int>(pages.value().size()) != count) {
      return fail("mask " + quoted(file) + " has " + std::to_string(count) + " pages but " +
                  std::to_string(pages.value().size()) + " decode");
    }
    for (int page = 0; page < count; ++page) {
      const std::string stem = imaging::pageName(base, page, count);
      const std::string where = count > 1 ? " page " + std::to_string(page + 1) : std::string();
      auto image = known.value().find(stem);
      if (image == known.value().end()) {
        report.skipped.push_back(file.filename().string() + where);
        continue;
      }
      if (!seen.insert(stem).second) {
        return fail("folder " + quoted(dir) + " has two masks for image '" + stem + "'");
      }
      const cv::Mat& mask = pages.value()[page];
      if (cv::countNonZero(mask) == 0) ++empty;
      const auto& info = image->second;
      if (mask.cols != info.width || mask.rows != info.height) {
        return fail("mask " + quoted(file) + where + " is " + sizeText(mask.cols, mask.rows) + " but its image '" +
                    stem + "' is " + sizeText(info.width, info.height));
      }
      pending.push_back({info.id, info.name, className, mask});
    }
  }
  if (pending.empty()) {
    return fail("none of the " + std::to_string(files.value().size()) + " files in " + quoted(dir) +
                " is named like a project image (masks are matched by file stem, as '" +
                files.value().front().filename().string() + "' would be to an image '" +
                files.value().front().stem().string() + "')");
  }
  const bool chosen = values.kind == imaging::MaskValues::Kind::Values ||
                      values.kind == imaging::MaskValues::Kind::Colors;
  if (chosen && empty == static_cast<int>(pending.size())) {
    return fail("none of the " + std::to_string(pending.size()) + " masks in " + quoted(dir) +
                " holds the labels '" + imaging::maskValuesText(values) + "': nothing was imported");
  }
  if (chosen && empty > 0) {
    report.warnings.push_back(std::to_string(empty) + " mask(s) hold none of the labels '" +
                              imaging::maskValuesText(values) + "': their images are labelled as holding no '" +
                              className + "'");
  }
  for (const auto& [suffix, count] : bySuffix) {
    report.warnings.push_back(std::to_string(count) + " mask(s) matched their image without the suffix '" +
                              suffix + "'");
  }
  HANDEYE_TRY(saved, detail::saveMasks(project, pending, {}, "import", onImported));
  report.imported = saved.value();
  return report;
}

Result<void> writeFileAtomically(const fs::path& file, const std::string& bytes) {
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return fail("cannot write " + quoted(file) + ": folder " + quoted(dir) + " does not exist");
  }
  const fs::path temp = dir / ("." + file.filename().string() + ".tmp-" + std::to_string(::getpid()));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) return fail("cannot write " + quoted(file) + ": " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      const std::string reason = std::strerror(errno);
      out.close();
      fs::remove(temp, ec);
      return fail("cannot write " + quoted(file) + ": " + reason);
    }
  }
  fs::rename(temp, file, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    return fail("cannot write " + quoted(file) + ": " + ec.message());
  }
  return success();
}

namespace {

Result<void> writePngAtomically(const fs::path& file, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) return fail("cannot encode " + quoted(file) + " as png");
  } catch (const cv::Exception& e) {
    return fail("cannot encode " + quoted(file) + " as png: " + e.what());
  }
  return writeFileAtomically(file, std::string(bytes.begin(), bytes.end()));
}

Result<void> makeFolder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    return fail("cannot create folder " + quoted(dir) + ": " +
                (ec ? ec.message() : std::string("a file is in the way")));
  }
  return success();
}

}  // namespace

Result<int> exportMasks(project::Project& project, const fs::path& dir,
                        const std::string& className) {
  HANDEYE_TRY(classes, project.classes());
  std::vector<project::LabelClass> chosen;
  for (const auto& c : classes.value()) {
    if (className.empty() || c.name == className) chosen.push_back(c);
  }
  if (!className.empty() && chosen.empty()) return fail("class '" + className + "' does not exist");
  HANDEYE_TRY(images, project.images());
  std::map<project::Id, std::string> names;
  for (const auto& i : images.value()) names.emplace(i.id, i.name);
  int written = 0;
  for (const auto& c : chosen) {
    HANDEYE_TRY(latest, project.latestMasks(c.id));
    if (latest.value().empty()) continue;
    const fs::path folder = dir / c.name;
    HANDEYE_TRY(made, makeFolder(folder));
    for (const auto& info : latest.value()) {
      HANDEYE_TRY(mask, project.loadMask(info.imageId, c.id, info.revision));
      if (!mask.value()) continue;
      HANDEYE_TRY(ok, writePngAtomically(folder / (names[info.imageId] + ".png"),
                                         imaging::resizeMask(*mask.value(),
                                                             mask.value()->size())));
      ++written;
    }
  }
  return written;
}

Result<int> exportImages(project::Project& project, const fs::path& dir) {
  HANDEYE_TRY(images, project.images());
  HANDEYE_TRY(made, makeFolder(dir));
  int written = 0;
  for (const auto& info : images.value()) {
    HANDEYE_TRY(pixels, project.loadImage(info.id));
    HANDEYE_TRY(ok, writePngAtomically(dir / (info.name + ".png"), pixels.value()));
    ++written;
  }
  return written;
}

}  // namespace handeye::interchange
