#include "runartefacts.h"

#include "runcontroller.h"

#include <handeye/cgp/export.h>
#include <handeye/imaging/imaging.h>

#if __has_include(<handeye/cgp/apply.h>)
#include <handeye/cgp/apply.h>
#define HANDEYE_EVOLUTION_HAVE_APPLY 1
#endif
#if __has_include(<handeye/cgp/graph.h>)
#include <handeye/cgp/graph.h>
#define HANDEYE_EVOLUTION_HAVE_GRAPH 1
#endif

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

// The filter output thresholded to a 0/255 mask at the image's own size.
Result<cv::Mat> maskOf(const RunFilter& f, const cv::Mat& image, const std::string& name) {
#ifdef HANDEYE_EVOLUTION_HAVE_APPLY
  auto r = cgp::applyFilter(f.genome, image, f.workingSize);
  if (!r.ok()) return fail("applying the filter to '" + name + "' failed: " + r.message());
  return r->mask;
#else
  try {
    auto inputs = imaging::inputChannels(image, f.workingSize);
    if (!inputs.ok()) return fail("image '" + name + "': " + inputs.message());
    cv::Mat mask = cgp::thresholdOutput(f.genome, cgp::runFilter(f.genome, *inputs));
    if (mask.size() != image.size())
      cv::resize(mask, mask, image.size(), 0, 0, cv::INTER_NEAREST);
    return mask;
  } catch (const cv::Exception& e) {
    return fail("applying the filter to '" + name + "' failed: " + e.what());
  }
#endif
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
  HANDEYE_TRY(bests, project.bests(runId));
  const project::BestRecord& best = bests->back();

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
#ifdef HANDEYE_EVOLUTION_HAVE_GRAPH
  HANDEYE_TRY(written, cgp::writeGraph(filter->genome, *inputs, out));
  (void)written;
  return used;
#else
  (void)inputs;
  return fail("graph drawing is not available in this build (core/cgp has no graph.h)");
#endif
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
      HANDEYE_TRY(img, imaging::readImage(arg));
      j.image = *img;
      j.stem = fs::path(arg).stem().string();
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
    HANDEYE_TRY(mask, maskOf(filter, j.image, j.arg));
    ApplyItem item;
    item.image = j.arg;
    item.maskFile = outDir / (j.stem + ".png");
    item.foreground = cv::countNonZero(*mask);
    HANDEYE_TRY(w, imaging::writePng(item.maskFile.string(), *mask));
    (void)w;
    if (!j.truth.empty()) {
      const imaging::Confusion c = imaging::confusion(*mask, j.truth);
      item.mcc = imaging::mcc(c);
      item.iou = imaging::iou(c);
      item.overlayFile = outDir / (j.stem + "_overlay.png");
      HANDEYE_TRY(wo, imaging::writePng(item.overlayFile.string(),
                                        imaging::confusionOverlay(j.image, *mask, j.truth)));
      (void)wo;
    }
    out.push_back(std::move(item));
  }
  return out;
}

}  // namespace handeye::evolution
