#include "bestpreview.h"

#include "runcontroller.h"

#include <handeye/cgp/apply.h>
#include <handeye/cgp/export.h>
#include <handeye/cgp/graph.h>
#include <handeye/imaging/imaging.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace handeye::evolution {
namespace {

cv::Mat toBgr(const cv::Mat& m) {
  cv::Mat out;
  if (m.channels() == 1)
    cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  else if (m.channels() == 4)
    cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  else
    out = m.clone();
  return out;
}

cv::Mat greyOf(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 1)
    grey = image;
  else
    cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// The float output scaled to 8 bits for display; a constant output shows mid-grey.
cv::Mat scaledOutput(const cv::Mat& output, cv::Size size) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(output, &lo, &hi);
  cv::Mat u8;
  if (hi - lo < 1e-12)
    u8 = cv::Mat(output.size(), CV_8UC1, cv::Scalar(128));
  else
    output.convertTo(u8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  if (u8.size() != size) cv::resize(u8, u8, size, 0, 0, cv::INTER_NEAREST);
  return toBgr(u8);
}

// One preview row: the image, its truth (black without one), the filter's output, thresholded
// mask, overlay and confusion view, and the MCC when the image has a truth mask.
PreviewRow previewRow(const std::string& name, bool validation, bool hasTruth, const cv::Mat& image,
                      const cv::Mat& truth, const cgp::ApplyResult& applied) {
  PreviewRow row;
  row.name = name;
  row.validation = validation;
  row.hasTruth = hasTruth;
  const cv::Mat grey = greyOf(image);
  row.input = toBgr(grey);
  row.truth = toBgr(truth);
  row.output = scaledOutput(applied.output, image.size());
  row.thresholded = toBgr(applied.mask);
  row.overlay = imaging::maskOverlay(grey, applied.mask, cv::Scalar(0, 220, 255), 0.55);
  row.confusion = applied.overlay;
  row.mcc = hasTruth ? imaging::mcc(applied.confusion) : 0.0;
  if (hasTruth) row.objects = imaging::objectErrors(applied.mask, truth);
  return row;
}

Result<std::string> renderSvg(const cgp::Genome& g, const std::array<cv::Mat, cgp::kInputCount>& in) {
  static std::atomic<int> counter{0};
  const auto dir = std::filesystem::temp_directory_path() /
                   ("handeye-preview-" + std::to_string(::getpid()) + "-" +
                    std::to_string(counter.fetch_add(1)));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const auto file = dir / "graph.svg";
  auto written = cgp::writeGraph(g, in, file);
  std::string text;
  if (written.ok()) {
    std::ifstream f(file, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  std::filesystem::remove_all(dir, ec);
  if (!written.ok()) return written.error();
  return text;
}

}  // namespace

RunFigures runFigures(const std::string& resultJson) {
  RunFigures f;
  const auto j = nlohmann::json::parse(resultJson, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return f;
  auto number = [](const nlohmann::json& o, const char* key) {
    return o.is_object() && o.contains(key) && o[key].is_number() ? o[key].get<double>() : -1.0;
  };
  f.evaluations = number(j, "evaluations");
  f.skipped = number(j, "skipped");
  f.validationImages = number(j, "validationImages");
  if (j.contains("train")) f.trainMcc = number(j["train"], "mcc");
  if (j.contains("validation")) f.validationMcc = number(j["validation"], "mcc");
  return f;
}

bool runHasValidation(const std::string& datasetJson) {
  const auto j = nlohmann::json::parse(datasetJson, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("validation") && j["validation"].is_number() &&
         j["validation"].get<double>() > 0;
}

bool runValidatesOutOfFold(const std::string& settingsJson) {
  auto params = cgp::paramsFromJson(settingsJson);
  return params.ok() && cgp::groupsOnFolds(*params);
}

Result<BestPreview> makeBestPreview(const std::filesystem::path& projectFile, std::int64_t runId,
                                    const std::string& genomeJson, bool withGraph) {
  HANDEYE_TRY(genome, cgp::fromJson(genomeJson));
  HANDEYE_TRY(project, project::Project::open(projectFile, true));
  HANDEYE_TRY(run, findRun(**project, runId));
  HANDEYE_TRY(data, datasetOfRun(**project, *run));

  BestPreview preview;
  preview.runId = runId;
  preview.genome = *genome;
  const cv::Size working = data->workingSize == data->imageSize ? cv::Size() : data->workingSize;
  for (std::size_t i = 0; i < data->entries.size(); ++i) {
    const DatasetEntry& e = data->entries[i];
    HANDEYE_TRY(image, (*project)->loadImage(e.imageId));
    HANDEYE_TRY(mask, (*project)->loadMask(e.imageId, data->classId, e.maskRevision));
    if (!mask->has_value()) return fail("image '" + e.name + "' lost its mask revision");
    const cv::Mat truth = **mask;
    HANDEYE_TRY(applied, cgp::applyFilter(*genome, *image, working, truth));
    preview.rows.push_back(
        previewRow(e.name, e.role == project::Role::Validation, true, *image, truth, *applied));
  }

  cgp::ExportOptions options;
  options.working = working;
  options.source = "run " + std::to_string(runId);
  preview.code = cgp::exportedFilterSource(*genome, options);
  if (withGraph) {
    if (data->dataset.train.empty()) {
      preview.graphError = "the run has no training image to draw thumbnails from";
    } else {
      auto svg = renderSvg(*genome, data->dataset.train.front().inputs);
      if (svg.ok())
        preview.svg = std::move(*svg);
      else
        preview.graphError = svg.error().message;
    }
  }
  return preview;
}

Result<std::vector<PreviewRow>> applyPreview(const std::filesystem::path& projectFile, std::int64_t runId,
                                             const std::string& genomeJson,
                                             const std::vector<project::Id>& images) {
  HANDEYE_TRY(genome, cgp::fromJson(genomeJson));
  HANDEYE_TRY(project, project::Project::open(projectFile, true));
  HANDEYE_TRY(run, findRun(**project, runId));
  HANDEYE_TRY(data, datasetOfRun(**project, *run));
  const cv::Size working = data->workingSize == data->imageSize ? cv::Size() : data->workingSize;
  std::vector<PreviewRow> rows;
  for (const project::Id id : images) {
    HANDEYE_TRY(info, (*project)->image(id));
    HANDEYE_TRY(image, (*project)->loadImage(id));
    HANDEYE_TRY(mask, (*project)->loadMask(id, data->classId));
    const bool hasTruth = mask->has_value() && (**mask).size() == image->size();
    const cv::Mat truth = hasTruth ? **mask : cv::Mat::zeros(image->size(), CV_8UC1);
    HANDEYE_TRY(applied, cgp::applyFilter(*genome, *image, working, hasTruth ? truth : cv::Mat()));
    rows.push_back(
        previewRow(info->name, info->role == project::Role::Validation, hasTruth, *image, truth, *applied));
  }
  return rows;
}

}  // namespace handeye::evolution
