#include "capturelogic.h"

#include <handeye/cgp/apply.h>
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>

namespace handeye::localization {

using nlohmann::json;
using namespace handeye::localize;

Result<SegmentFn> segmentFilter(project::Project& p, const std::string& filter) {
  if (filter == "threshold")
    return SegmentFn([](const cv::Mat& bgr) -> Result<cv::Mat> { return redThreshold(bgr); });
  char* end = nullptr;
  const long long id = std::strtoll(filter.c_str(), &end, 10);
  if (filter.empty() || end != filter.c_str() + filter.size() || id <= 0)
    return fail("--filter '" + filter + "' is not 'threshold' or an evolution run id");
  HANDEYE_TRY(run, p.runStore().run(id));
  HANDEYE_TRY(bests, p.runStore().bests(id));
  if (bests->empty()) return fail("run " + std::to_string(id) + " has no best filter yet");
  // The run's final filter, by the rule every reader of stored runs uses.
  const auto& final = (*bests)[cgp::finalRowIndexOfRun(*bests, run->settingsJson)];
  HANDEYE_TRY(genome, cgp::fromJson(final.genomeJson));
  cv::Size working;
  json ds = json::parse(run->datasetJson, nullptr, false);
  if (!ds.is_discarded() && ds.contains("workingSize") && ds["workingSize"].is_array() && ds["workingSize"].size() == 2)
    working = {ds["workingSize"][0].get<int>(), ds["workingSize"][1].get<int>()};
  auto g = std::make_shared<cgp::Genome>(std::move(*genome));
  return SegmentFn([g, working](const cv::Mat& bgr) -> Result<cv::Mat> {
    HANDEYE_TRY(r, cgp::applyFilter(*g, bgr, working));
    return r->mask;
  });
}

Result<CaptureResult> capture(project::Project& p, const CaptureRequest& req) {
  HANDEYE_TRY(filter, segmentFilter(p, req.filter));
  std::unique_ptr<FrameSource> source;
  std::unique_ptr<Simulator> sim;
  SimulatorParams sp;
  sp.seed = req.seed;
  if (req.replayDir.empty()) {
    sim = std::make_unique<Simulator>(sp);
    source = std::make_unique<SimulatorSource>(*sim, req.posesPerPoint, req.seed);
  } else {
    HANDEYE_TRY(replay, ReplaySource::open(req.replayDir));
    source = std::move(*replay);
  }
  Dataset d;
  d.name = req.name;
  d.kind = "table";
  CaptureResult out;
  bool anyFound = false, allTruth = true;
  int frames = 0;
  for (;;) {
    HANDEYE_TRY(frame, source->next());
    if (!*frame) break;
    ++frames;
    if (!(*frame)->truth) allTruth = false;
    HANDEYE_TRY(s, captureSample(**frame, *filter));
    if (s->rejection.empty()) anyFound = true;
    else ++out.reasons[s->rejection];
    if (!d.rows.empty() && d.rows.front().p[2] != s->p[2]) d.kind = "3d";
    d.rows.push_back(std::move(*s));
  }
  if (frames == 0) return fail("the source gave no frames");
  if (!allTruth) return fail("some frames have no true position (p0..p2); a dataset needs them to learn from");
  if (!anyFound)
    return fail("the filter '" + req.filter + "' found the object in none of the " + std::to_string(frames) +
                " frames; nothing stored");
  json meta{{"capture", {{"filter", req.filter}, {"source", source->kind()}, {"frames", frames}}}};
  if (!req.replayDir.empty()) meta["capture"]["replay"] = req.replayDir;
  else meta["simulator"] = {{"seed", sp.seed}, {"robot_seed", sp.robotSeed}, {"encoder_noise_deg", sp.encoderNoiseDeg},
                            {"pixel_noise_px", sp.pixelNoisePx}, {"mount_rotation_deg", sp.mountRotationDeg},
                            {"mount_translation_mm", sp.mountTranslationMm}, {"focal_drift", sp.focalDrift},
                            {"centre_drift_px", sp.centreDriftPx}};
  HANDEYE_TRY(stored, storeDataset(p, std::move(d), source->kind() == "replay" ? "replay" : "capture", meta, req.seed));
  out.stored = *stored;
  return out;
}

}  // namespace handeye::localization
