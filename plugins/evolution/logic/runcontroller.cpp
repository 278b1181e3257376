#include "runcontroller.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace handeye::evolution {

namespace {

using nlohmann::json;
using project::Id;
using project::Project;

std::string fileName(const Project& p) { return p.path().filename().string(); }

std::string maskHash(const cv::Mat& mask) {
  cv::Mat m = mask.isContinuous() ? mask : mask.clone();
  return project::sha256Hex(m.data, m.total() * m.elemSize());
}

json scoreJson(const cgp::Score& s) {
  return json{{"fitness", s.fitness}, {"mcc", s.mcc},           {"iou", s.iou},
              {"precision", s.precision}, {"recall", s.recall}, {"inverted", s.inverted}};
}

// Loads image + mask of one entry; the mask revision is explicit so a resumed run sees the masks
// it started with even when the user has drawn newer revisions since.
Result<cgp::LabelledImage> loadEntry(Project& project, Id classId, const DatasetEntry& e) {
  HANDEYE_TRY(image, project.loadImage(e.imageId));
  HANDEYE_TRY(mask, project.loadMask(e.imageId, classId, e.maskRevision));
  if (!mask->has_value())
    return fail("image '" + e.name + "' has no mask revision " + std::to_string(e.maskRevision));
  cgp::LabelledImage li;
  li.name = e.name;
  li.image = *image;
  li.mask = **mask;
  li.validation = e.role == project::Role::Validation;
  return li;
}

}  // namespace

std::string ProjectDataset::toJson() const {
  json images = json::array();
  for (const auto& e : entries)
    images.push_back({{"id", e.imageId},
                      {"name", e.name},
                      {"role", project::roleName(e.role)},
                      {"hash", e.imageHash},
                      {"maskRevision", e.maskRevision},
                      {"maskHash", e.maskHash}});
  json j{{"class", className},
         {"classId", classId},
         {"imageSize", {imageSize.width, imageSize.height}},
         {"workingSize", {workingSize.width, workingSize.height}},
         {"train", dataset.train.size()},
         {"validation", dataset.validation.size()},
         {"images", images}};
  return j.dump();
}

Result<std::string> defaultClassName(Project& project) {
  HANDEYE_TRY(classes, project.classes());
  std::vector<std::string> withMasks;
  for (const auto& c : *classes) {
    HANDEYE_TRY(masks, project.latestMasks(c.id));
    if (!masks->empty()) withMasks.push_back(c.name);
  }
  if (withMasks.size() == 1) return withMasks.front();
  if (withMasks.empty())
    return fail("no class of '" + fileName(project) +
                "' has masks; label some images first (handeye project import-masks)");
  std::string list;
  for (const auto& n : withMasks) list += (list.empty() ? "" : ", ") + n;
  return fail("several classes of '" + fileName(project) + "' have masks (" + list +
              "); choose one with --class");
}

Result<ProjectDataset> buildDataset(Project& project, const std::string& className,
                                    cv::Size workingSize, bool requireValidation) {
  HANDEYE_TRY(cls, project.classByName(className));
  if (!cls->has_value()) {
    HANDEYE_TRY(classes, project.classes());
    std::string list;
    for (const auto& c : *classes) list += (list.empty() ? "" : ", ") + c.name;
    return fail("class '" + className + "' does not exist in '" + fileName(project) +
                "' (classes: " + (list.empty() ? std::string("none") : list) + ")");
  }
  ProjectDataset out;
  out.className = className;
  out.classId = (*cls)->id;
  HANDEYE_TRY(masks, project.latestMasks(out.classId));
  if (masks->empty())
    return fail("class '" + className + "' has no masks in '" + fileName(project) + "'");
  std::vector<project::MaskInfo> sorted = *masks;
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.imageId < b.imageId; });
  std::vector<cgp::LabelledImage> labelled;
  for (const auto& m : sorted) {
    HANDEYE_TRY(info, project.image(m.imageId));
    if (info->role == project::Role::Unused) continue;
    DatasetEntry e;
    e.imageId = info->id;
    e.name = info->name;
    e.role = info->role;
    e.imageHash = info->hash;
    e.maskRevision = m.revision;
    HANDEYE_TRY(li, loadEntry(project, out.classId, e));
    e.maskHash = maskHash(li->mask);
    out.entries.push_back(e);
    labelled.push_back(std::move(*li));
  }
  if (labelled.empty())
    return fail("every image with a mask of class '" + className + "' in '" + fileName(project) +
                "' is marked unused");
  HANDEYE_TRY(ds, cgp::makeDataset(labelled, workingSize, requireValidation));
  out.imageSize = labelled.front().image.size();
  out.workingSize = workingSize.empty() ? out.imageSize : workingSize;
  out.dataset = std::move(*ds);
  return out;
}

Result<ProjectDataset> datasetOfRun(Project& project, const project::RunRecord& run) {
  json j = json::parse(run.datasetJson, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("images"))
    return fail("run " + std::to_string(run.id) + " has no readable dataset record");
  ProjectDataset out;
  std::vector<cgp::LabelledImage> labelled;
  cv::Size requested;
  try {
    out.className = j.at("class").get<std::string>();
    out.classId = j.at("classId").get<Id>();
    out.imageSize = {j.at("imageSize").at(0).get<int>(), j.at("imageSize").at(1).get<int>()};
    out.workingSize = {j.at("workingSize").at(0).get<int>(), j.at("workingSize").at(1).get<int>()};
    if (auto it = j.find("requestedWorkingSize"); it != j.end())
      requested = {it->at(0).get<int>(), it->at(1).get<int>()};
    for (const auto& ji : j.at("images")) {
      DatasetEntry e;
      e.imageId = ji.at("id").get<Id>();
      e.name = ji.at("name").get<std::string>();
      auto role = project::parseRole(ji.at("role").get<std::string>());
      if (!role) return fail("run " + std::to_string(run.id) + " records an unknown image role");
      e.role = *role;
      e.imageHash = ji.at("hash").get<std::string>();
      e.maskRevision = ji.at("maskRevision").get<int>();
      e.maskHash = ji.at("maskHash").get<std::string>();
      out.entries.push_back(e);
    }
  } catch (const json::exception& ex) {
    return fail("run " + std::to_string(run.id) + " has a malformed dataset record: " + ex.what());
  }
  const std::string runName = "run " + std::to_string(run.id);
  for (const auto& e : out.entries) {
    auto info = project.image(e.imageId);
    if (!info.ok())
      return fail("image '" + e.name + "' of " + runName + " is no longer in '" +
                  fileName(project) + "'");
    if (info->hash != e.imageHash)
      return fail("image '" + e.name + "' changed since " + runName + " started");
    auto li = loadEntry(project, out.classId, e);
    if (!li.ok())
      return fail("mask of image '" + e.name + "' used by " + runName +
                  " cannot be read: " + li.message());
    if (maskHash(li->mask) != e.maskHash)
      return fail("mask of image '" + e.name + "' changed since " + runName + " started");
    labelled.push_back(std::move(*li));
  }
  if (labelled.empty()) return fail(runName + " has an empty dataset record");
  HANDEYE_TRY(ds, cgp::makeDataset(labelled, requested, false));
  out.dataset = std::move(*ds);
  return out;
}

project::BestRecord bestRecord(const cgp::NewBest& b) {
  project::BestRecord r;
  r.generation = b.generation;
  r.evaluations = b.evaluations;
  r.island = b.island;
  r.seconds = b.seconds;
  r.trainFitness = b.train.fitness;
  r.trainMcc = b.train.mcc;
  r.trainIou = b.train.iou;
  r.validationMcc = b.validation.mcc;
  r.validationIou = b.validation.iou;
  r.genomeJson = cgp::toJson(b.genome);
  return r;
}

Result<project::RunRecord> findRun(Project& project, Id runId) {
  HANDEYE_TRY(all, project.runs());
  for (const auto& r : *all)
    if (r.id == runId) return r;
  return fail("run " + std::to_string(runId) + " does not exist in '" + fileName(project) + "'");
}

Result<project::BestRecord> finalBestOfRun(Project& project, Id runId) {
  HANDEYE_TRY(run, findRun(project, runId));
  HANDEYE_TRY(bests, project.bests(runId));
  if (bests->empty())
    return fail("run " + std::to_string(runId) + " has no best genome yet");
  return (*bests)[cgp::finalRowIndexOfRun(*bests, run->settingsJson)];
}

Result<cgp::Genome> bestGenomeOfRun(Project& project, Id runId) {
  HANDEYE_TRY(best, finalBestOfRun(project, runId));
  auto g = cgp::fromJson(best->genomeJson);
  if (!g.ok())
    return fail("best genome of run " + std::to_string(runId) + " is unreadable: " + g.message());
  return std::move(*g);
}

Result<cgp::Genome> readGenomeFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail("genome file '" + file.string() + "' cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  auto g = cgp::fromJson(ss.str());
  if (!g.ok()) return fail("genome file '" + file.string() + "': " + g.message());
  return std::move(*g);
}

Result<cv::Size> parseSize(const std::string& text) {
  const auto x = text.find('x');
  auto bad = [&] {
    return fail("working size '" + text + "' is not WxH with positive integers (e.g. 160x120)");
  };
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return bad();
  const std::string w = text.substr(0, x), h = text.substr(x + 1);
  auto digits = [](const std::string& s) {
    return !s.empty() && s.size() < 6 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(w) || !digits(h)) return bad();
  cv::Size size(std::stoi(w), std::stoi(h));
  if (size.width <= 0 || size.height <= 0) return bad();
  return size;
}

// ---- RunController ---------------------------------------------------------------------------

RunController::RunController(std::filesystem::path projectFile)
    : m_projectFile(std::move(projectFile)) {}

const std::filesystem::path& RunController::projectFile() const { return m_projectFile; }
void RunController::requestPause() {
  m_stopMode.store(1);
  m_cancel.store(true);
}
void RunController::requestStop() {
  m_stopMode.store(2);
  m_cancel.store(true);
}
project::Id RunController::activeRun() const { return m_activeRun.load(); }
bool RunController::isRunning() const { return m_running.load(); }

namespace {
// Marks a controller running for the duration of one call.
struct RunningGuard {
  std::atomic<bool>& running;
  std::atomic<project::Id>& active;
  ~RunningGuard() {
    active.store(0);
    running.store(false);
  }
};
}  // namespace

Result<RunOutcome> RunController::start(const RunRequest& request, const ProgressFn& onProgress) {
  bool expected = false;
  if (!m_running.compare_exchange_strong(expected, true))
    return fail("a run is already active in this controller");
  RunningGuard guard{m_running, m_activeRun};
  m_cancel.store(false);
  m_stopMode.store(0);

  HANDEYE_TRY(project, Project::open(m_projectFile));
  std::string className = request.className;
  if (className.empty()) {
    HANDEYE_TRY(def, defaultClassName(**project));
    className = *def;
  }
  HANDEYE_TRY(data, buildDataset(**project, className, request.params.workingSize,
                                 !request.allowNoValidation));
  // Everything is validated (params by create) before the run record is written.
  HANDEYE_TRY(evo, cgp::Evolution::create(request.params, data->dataset, m_distribution.transport));
  if (m_distribution.share) {
    HANDEYE_TRY(shared, m_distribution.share(request.params, data->dataset, ""));
  }

  project::RunRecord record;
  record.status = "running";
  record.seed = request.params.seed;
  record.className = className;
  record.engineVersion = cgp::kEngineVersion;
  record.settingsJson = cgp::toJson(request.params);
  json dj = json::parse(data->toJson());
  dj["requestedWorkingSize"] = {request.params.workingSize.width,
                                request.params.workingSize.height};
  record.datasetJson = dj.dump();
  HANDEYE_TRY(runId, (*project)->createRun(record));
  return execute(**project, *runId, std::move(*evo), *data, onProgress);
}

Result<RunOutcome> RunController::resume(Id runId, const ProgressFn& onProgress) {
  bool expected = false;
  if (!m_running.compare_exchange_strong(expected, true))
    return fail("a run is already active in this controller");
  RunningGuard guard{m_running, m_activeRun};
  m_cancel.store(false);
  m_stopMode.store(0);

  HANDEYE_TRY(project, Project::open(m_projectFile));
  HANDEYE_TRY(run, findRun(**project, runId));
  const std::string name = "run " + std::to_string(runId);
  if (run->engineVersion != cgp::kEngineVersion)
    return fail(name + " was written by engine version " + run->engineVersion +
                "; this build is " + cgp::kEngineVersion);
  // A stopped run keeps the checkpoint of its last epoch like a paused one: it continues too.
  if (run->status != "running" && run->status != "paused" && run->status != "stopped")
    return fail(name + " is " + run->status +
                "; only paused, stopped or interrupted (running) runs can be resumed");
  HANDEYE_TRY(data, datasetOfRun(**project, *run));
  HANDEYE_TRY(checkpoint, (*project)->latestCheckpoint(runId));
  std::unique_ptr<cgp::Evolution> evo;
  if (checkpoint->has_value()) {
    auto r = cgp::Evolution::resume((*checkpoint)->stateJson, data->dataset, m_distribution.transport);
    if (!r.ok()) return fail("cannot resume " + name + ": " + r.message());
    evo = std::move(*r);
  } else {
    // Killed before its first checkpoint: nothing but the record was stored, start it afresh.
    HANDEYE_TRY(params, cgp::paramsFromJson(run->settingsJson));
    HANDEYE_TRY(r, cgp::Evolution::create(*params, data->dataset, m_distribution.transport));
    evo = std::move(*r);
  }
  if (m_distribution.share) {
    HANDEYE_TRY(shared, m_distribution.share(evo->params(), data->dataset,
                                             checkpoint->has_value() ? (*checkpoint)->stateJson : ""));
  }
  HANDEYE_TRY(st, (*project)->setRunStatus(runId, "running"));
  (void)st;
  return execute(**project, runId, std::move(evo), *data, onProgress);
}

Result<RunOutcome> RunController::execute(Project& project, Id runId,
                                          std::unique_ptr<cgp::Evolution> evolution,
                                          const ProjectDataset& data,
                                          const ProgressFn& onProgress) {
  m_activeRun.store(runId);
  const cgp::EvolveParams& params = evolution->params();
  RunProgress progress;
  progress.runId = runId;
  progress.maxEvaluations = std::max<std::int64_t>(0, params.maxEvaluations);
  progress.maxSeconds = std::max(0.0, params.maxSeconds);
  // A resumed run reports the best it already has.
  if (auto old = project.bests(runId); old.ok() && !old->empty()) {
    const auto& b = old->back();
    progress.bestFitness = b.trainFitness;
    progress.trainMcc = b.trainMcc;
    progress.validationMcc = b.validationMcc;
    progress.generation = b.generation;
    progress.evaluations = b.evaluations;
  }
  if (auto cp = project.latestCheckpoint(runId); cp.ok() && cp->has_value()) {
    progress.generation = (*cp)->generation;
    progress.evaluations = (*cp)->evaluations;
    const auto state = json::parse((*cp)->stateJson, nullptr, false);
    if (state.is_object() && state.contains("skipped") && state["skipped"].is_number_integer())
      progress.skipped = state["skipped"].get<std::int64_t>();
  }
  m_skipped.store(progress.skipped);
  if (onProgress) onProgress(progress);

  std::string writeError;
  auto onEpoch = [&](const cgp::Epoch& epoch) -> bool {
    project::EpochWrite w;
    w.stats.reserve(epoch.stats.size());
    for (const auto& s : epoch.stats) {
      project::GenerationStat g;
      g.island = s.island;
      g.generation = s.generation;
      g.evaluations = s.evaluations;
      g.bestFitness = s.bestFitness;
      g.meanFitness = s.meanFitness;
      g.seconds = epoch.seconds;
      g.skipped = s.skipped;
      w.stats.push_back(g);
    }
    for (const auto& b : epoch.bests) {
      w.bests.push_back(bestRecord(b));
      progress.bestFitness = b.train.fitness;
      progress.trainMcc = b.train.mcc;
      progress.validationMcc = b.validation.mcc;
    }
    if (!epoch.checkpointJson.empty()) {
      project::Checkpoint c;
      c.generation = epoch.generation;
      c.evaluations = epoch.evaluations;
      c.stateJson = epoch.checkpointJson;
      w.checkpoint = std::move(c);
    }
    auto written = project.writeEpoch(runId, w);
    if (!written.ok()) {
      writeError = written.message();
      return false;
    }
    progress.generation = epoch.generation;
    progress.evaluations = epoch.evaluations;
    progress.skipped = epoch.skipped;
    m_skipped.store(epoch.skipped);
    progress.seconds = epoch.seconds;
    if (w.checkpoint) ++progress.checkpoints;
    if (onProgress) onProgress(progress);
    return true;
  };

  auto summary = evolution->run(onEpoch, &m_cancel);
  const std::string name = "run " + std::to_string(runId);
  if (!writeError.empty() || !summary.ok()) {
    const std::string msg = !writeError.empty()
                                ? "storing an epoch of " + name + " failed: " + writeError
                                : name + " failed: " + summary.message();
    if (writeError.empty() && m_distribution.lost && m_distribution.lost()) {
      // A process of the run was lost: every completed epoch is stored, so the run stays
      // resumable from its latest checkpoint (on any number of processes).
      std::string where = "no checkpoint yet";
      if (auto cp = project.latestCheckpoint(runId); cp.ok() && cp->has_value())
        where = "its checkpoint of generation " + std::to_string((*cp)->generation) + " is stored";
      const std::string stopped = name + " stopped: " + summary.message() + "; " + where +
                                  "; continue with: handeye evolve resume " +
                                  project.path().string() + " " + std::to_string(runId);
      (void)project.setRunStatus(runId, "paused",
                                 json{{"status", "paused"}, {"stopReason", "process lost"},
                                      {"error", stopped}}.dump());
      return fail(stopped);
    }
    (void)project.setRunStatus(runId, "failed", json{{"error", msg}}.dump());
    return fail(msg);
  }

  RunOutcome out;
  out.runId = runId;
  out.summary = std::move(*summary);
  out.validationImages = int(data.dataset.validation.size());
  out.outOfFold = !out.summary.finalRows.empty() && cgp::groupsOnFolds(params);
  const bool cancelled = out.summary.stopReason == "cancelled";
  out.status = !cancelled ? "finished" : (m_stopMode.load() == 1 ? "paused" : "stopped");
  json result{{"status", out.status},
              {"stopReason", out.summary.stopReason},
              {"evaluations", out.summary.evaluations},
              {"skipped", out.summary.skipped},
              {"peakMemoryBytes", out.summary.peakMemoryBytes},
              {"generations", out.summary.generations},
              {"seconds", out.summary.seconds},
              {"className", data.className},
              {"train", scoreJson(out.summary.train)},
              // null, not zeros, for a run without validation images (--allow-no-validation)
              {"validation", data.dataset.validation.empty() ? json(nullptr)
                                                             : scoreJson(out.summary.validation)},
              {"validationImages", data.dataset.validation.size()}};
  const std::string genomeJson = cgp::toJson(out.summary.best);
  auto stored = project.transaction([&]() -> Result<void> {
    // The final row (a vote, or a final filter with its object filter): the run's last row (cgp::finalRowIndex).
    if (!out.summary.finalRows.empty()) {
      project::EpochWrite w;
      for (const auto& b : out.summary.finalRows) w.bests.push_back(bestRecord(b));
      HANDEYE_TRY(written, project.writeEpoch(runId, w));
    }
    if (out.status != "paused") {
      json meta{{"run", runId},
                {"className", data.className},
                {"fitness", out.summary.train.fitness},
                {"trainMcc", out.summary.train.mcc},
                {"trainIou", out.summary.train.iou},
                {"validationMcc", out.summary.validation.mcc},
                {"validationIou", out.summary.validation.iou},
                {"workingSize", {data.workingSize.width, data.workingSize.height}}};
      std::vector<std::uint8_t> bytes(genomeJson.begin(), genomeJson.end());
      HANDEYE_TRY(id, project.addArtefact("genome", "run-" + std::to_string(runId) + "-best",
                                          bytes, meta.dump()));
      out.genomeArtefact = *id;
      result["genomeArtefact"] = *id;
    }
    out.resultJson = result.dump();
    return project.setRunStatus(runId, out.status, out.resultJson);
  });
  if (!stored.ok()) return fail("storing the result of " + name + " failed: " + stored.message());
  return out;
}

}  // namespace handeye::evolution
