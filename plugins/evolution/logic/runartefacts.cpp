#include "runartefacts.h"

#include "runcontroller.h"

#include <handeye/cgp/export.h>
#include <handeye/imaging/imaging.h>

#include <handeye/cgp/apply.h>
#include <handeye/cgp/graph.h>

#include <nlohmann/json.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <optional>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

namespace handeye::evolution {

namespace {

using nlohmann::json;
using project::Id;
namespace fs = std::filesystem;

std::string fileName(const project::Project& p) { return p.path().filename().string(); }

std::string exportName(Id run, const std::string& className) {
  std::string n = "run" + std::to_string(run);
  if (!className.empty()) n += "_";
  for (char c : className)
    n += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
  return n;
}

Result<std::string> readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail("cannot read '" + file.string() + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

Result<RunFilter> filterOfRun(project::Project& project, Id runId) {
  HANDEYE_TRY(run, findRun(project, runId));
  HANDEYE_TRY(genome, bestGenomeOfRun(project, runId));
  RunFilter f;
  f.genome = std::move(*genome);
  f.className = run->className;
  json ds = json::parse(run->datasetJson, nullptr, false);
  if (!ds.is_discarded() && ds.contains("workingSize") && ds["workingSize"].is_array() &&
      ds["workingSize"].size() == 2)
    f.workingSize = {ds["workingSize"][0].get<int>(), ds["workingSize"][1].get<int>()};
  return f;
}

Result<ExportResult> exportRun(project::Project& project, Id runId, const fs::path& dir,
                               const std::string& name) {
  HANDEYE_TRY(filter, filterOfRun(project, runId));
  HANDEYE_TRY(run, findRun(project, runId));
  HANDEYE_TRY(chosen, finalBestOfRun(project, runId));
  const project::BestRecord& best = *chosen;

  cgp::ExportOptions opt;
  opt.name = name.empty() ? exportName(runId, run->className) : name;
  opt.working = filter->workingSize;
  opt.source = "project " + fileName(project) + ", run " + std::to_string(runId) + " (seed " +
               std::to_string(run->seed) + ", class " + run->className + "), generation " +
               std::to_string(best.generation) + ", " + std::to_string(best.evaluations) +
               " evaluations";
  auto fmt = [](double v) {
    std::ostringstream o;
    o.precision(4);
    o << std::fixed << v;
    return o.str();
  };
  opt.scores = {{"training fitness (1 - |MCC|)", fmt(best.trainFitness)},
                {"training MCC", fmt(best.trainMcc)},
                {"training IoU", fmt(best.trainIou)},
                {"validation MCC", fmt(best.validationMcc)},
                {"validation IoU", fmt(best.validationIou)}};
  opt.overwrite = true;  // exportFilter replaces only a previous export of ours
  HANDEYE_TRY(written, cgp::exportFilter(filter->genome, dir, opt));
  (void)written;

  ExportResult out;
  out.dir = dir;
  json files = json::object();
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string rel = fs::relative(it->path(), dir).generic_string();
    HANDEYE_TRY(text, readText(it->path()));
    files[rel] = *text;
    out.files.push_back(rel);
  }
  if (ec) return fail("cannot list the export in '" + dir.string() + "': " + ec.message());
  std::sort(out.files.begin(), out.files.end());
  json blob{{"format", "handeye-cgp-export"}, {"version", 1}, {"files", files}};
  const std::string data = blob.dump();
  json meta{{"run", runId},
            {"name", opt.name},
            {"dir", fs::absolute(dir).string()},
            {"files", out.files},
            {"validationMcc", best.validationMcc},
            {"trainMcc", best.trainMcc}};
  HANDEYE_TRY(id, project.addArtefact("cgp-export", "run-" + std::to_string(runId) + "-export",
                                      std::vector<std::uint8_t>(data.begin(), data.end()),
                                      meta.dump()));
  out.artefactId = *id;
  return out;
}

Result<std::string> graphOfRun(project::Project& project, Id runId, const fs::path& out,
                               const std::string& imageName) {
  HANDEYE_TRY(filter, filterOfRun(project, runId));
  const std::string ext = out.extension().string();
  if (ext != ".svg" && ext != ".png" && ext != ".dot")
    return fail("graph file '" + out.string() + "' must end in .svg, .png or .dot");
  Id imageId = 0;
  std::string used = imageName;
  if (!imageName.empty()) {
    HANDEYE_TRY(info, project.imageByName(imageName));
    if (!info->has_value())
      return fail("image '" + imageName + "' is not in '" + fileName(project) + "'");
    imageId = (*info)->id;
  } else {
    HANDEYE_TRY(run, findRun(project, runId));
    json ds = json::parse(run->datasetJson, nullptr, false);
    if (!ds.is_discarded() && ds.contains("images"))
      for (const auto& e : ds["images"])
        if (e.value("role", "") == "train") {
          imageId = e.value("id", Id(0));
          used = e.value("name", "");
          break;
        }
    if (imageId == 0) return fail("run " + std::to_string(runId) + " has no training image");
  }
  HANDEYE_TRY(image, project.loadImage(imageId));
  HANDEYE_TRY(inputs, imaging::inputChannels(*image, filter->workingSize));
  HANDEYE_TRY(written, cgp::writeGraph(filter->genome, *inputs, out));
  (void)written;
  return used;
}

Result<std::vector<ApplyItem>> applyToImages(project::Project& project, const ApplySource& source,
                                             const std::vector<std::string>& images,
                                             const fs::path& outDir) {
  RunFilter filter;
  if (source.runId > 0) {
    HANDEYE_TRY(f, filterOfRun(project, source.runId));
    filter = std::move(*f);
  } else {
    HANDEYE_TRY(g, readGenomeFile(source.genomeFile));
    filter.genome = std::move(*g);
    // A bare genome has no class: use the project's only labelled class for overlays, if any.
    if (auto c = defaultClassName(project); c.ok()) filter.className = *c;
  }
  if (images.empty()) return fail("no images given");
  std::optional<Id> classId;
  if (!filter.className.empty()) {
    HANDEYE_TRY(cls, project.classByName(filter.className));
    if (cls->has_value()) classId = (*cls)->id;
  }

  // Load and check every input before writing anything.
  struct Job {
    std::string arg, stem;
    cv::Mat image, truth;
  };
  std::vector<Job> jobs;
  std::set<std::string> stems;
  for (const auto& arg : images) {
    Job j;
    j.arg = arg;
    std::error_code ec;
    if (fs::is_regular_file(arg, ec)) {
      // A multi-page TIFF (an image stack): one mask per page, named as the import names the
      // pages and the exported program names its masks.
      HANDEYE_TRY(pages, imaging::readImagePages(arg));
      const int count = static_cast<int>(pages->size());  // the last page goes on as j below
      for (int page = 0; page + 1 < count; ++page) {
        Job p;
        p.arg = arg + " page " + std::to_string(page + 1);
        p.image = (*pages)[static_cast<std::size_t>(page)];
        p.stem = imaging::pageName(fs::path(arg).stem().string(), page, count);
        if (!stems.insert(p.stem).second)
          return fail("two images have the stem '" + p.stem + "'; their masks would overwrite");
        jobs.push_back(std::move(p));
      }
      if (count > 1) j.arg = arg + " page " + std::to_string(count);
      j.image = pages->back();
      j.stem = imaging::pageName(fs::path(arg).stem().string(), count - 1, count);
    } else {
      HANDEYE_TRY(info, project.imageByName(arg));
      if (!info->has_value())
        return fail("image '" + arg + "' is neither a file nor an image of '" +
                    fileName(project) + "'");
      HANDEYE_TRY(img, project.loadImage((*info)->id));
      j.image = *img;
      j.stem = fs::path(arg).stem().string();
      if (classId) {
        HANDEYE_TRY(mask, project.loadMask((*info)->id, *classId));
        if (mask->has_value()) j.truth = **mask;
      }
    }
    if (j.stem.empty()) return fail("image '" + arg + "' has no file stem to name its mask");
    if (!stems.insert(j.stem).second)
      return fail("two images have the stem '" + j.stem + "'; their masks would overwrite");
    jobs.push_back(std::move(j));
  }
  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec || !fs::is_directory(outDir))
    return fail("cannot create output folder '" + outDir.string() + "'" +
                (ec ? ": " + ec.message() : std::string()));

  std::vector<ApplyItem> out;
  for (const auto& j : jobs) {
    // Same path as the exported program: inputs at the working size, mask at the image's size.
    auto applied = cgp::applyFilter(filter.genome, j.image, filter.workingSize, j.truth);
    if (!applied.ok())
      return fail("applying the filter to '" + j.arg + "' failed: " + applied.message());
    ApplyItem item;
    item.image = j.arg;
    item.maskFile = outDir / (j.stem + ".png");
    item.foreground = cv::countNonZero(applied->mask);
    HANDEYE_TRY(w, imaging::writePng(item.maskFile.string(), applied->mask));
    (void)w;
    if (applied->hasTruth) {
      item.mcc = imaging::mcc(applied->confusion);
      item.iou = imaging::iou(applied->confusion);
      item.objects = imaging::objectErrors(applied->mask, j.truth);
      item.overlayFile = outDir / (j.stem + "_overlay.png");
      HANDEYE_TRY(wo, imaging::writePng(item.overlayFile.string(), applied->overlay));
      (void)wo;
    }
    out.push_back(std::move(item));
  }
  return out;
}

}  // namespace handeye::evolution
