// Datasets of core/localize in a project's LocalizationStore.
#include <handeye/localize/datasetstore.h>

#include <algorithm>

namespace handeye::localize {

using nlohmann::json;

namespace {

project::LocRow toRow(const Sample& s, int number) {
  project::LocRow r;
  r.rowNumber = number;
  r.split = splitName(s.split);
  r.point = s.point;
  r.pose = s.pose;
  r.flags = s.flags;
  r.rejection = s.rejection;
  std::copy(s.v.begin(), s.v.end(), r.v.begin());
  std::copy(s.p.begin(), s.p.end(), r.p.begin());
  if (!s.trueJoints.empty()) r.truthJson = json{{"joints", s.trueJoints}}.dump();
  return r;
}

Sample fromRow(const project::LocRow& r) {
  Sample s;
  std::copy(r.v.begin(), r.v.end(), s.v.begin());
  std::copy(r.p.begin(), r.p.end(), s.p.begin());
  s.point = r.point;
  s.pose = r.pose;
  s.flags = r.flags;
  s.rejection = r.rejection;
  auto split = parseSplit(r.split);
  s.split = split.ok() ? *split : Split::Unassigned;
  if (!r.truthJson.empty()) {
    try {
      s.trueJoints = json::parse(r.truthJson).at("joints").get<std::vector<double>>();
    } catch (const std::exception&) {
    }
  }
  return s;
}

}  // namespace

json simulatorJson(const SimulatorParams& p) {
  return json{{"seed", p.seed},
              {"robot_seed", p.robotSeed},
              {"encoder_noise_deg", p.encoderNoiseDeg},
              {"pixel_noise_px", p.pixelNoisePx},
              {"mount_rotation_deg", p.mountRotationDeg},
              {"mount_translation_mm", p.mountTranslationMm},
              {"focal_drift", p.focalDrift},
              {"centre_drift_px", p.centreDriftPx},
              {"poses_per_point", p.posesPerPoint},
              {"points_3d", p.points3d},
              {"gaze_jitter_deg", p.gazeJitterDeg}};
}

SimulatorParams simulatorFromJson(const json& j) {
  SimulatorParams p;
  p.seed = j.value("seed", p.seed);
  p.robotSeed = j.value("robot_seed", p.robotSeed);
  p.encoderNoiseDeg = j.value("encoder_noise_deg", p.encoderNoiseDeg);
  p.pixelNoisePx = j.value("pixel_noise_px", p.pixelNoisePx);
  p.mountRotationDeg = j.value("mount_rotation_deg", p.mountRotationDeg);
  p.mountTranslationMm = j.value("mount_translation_mm", p.mountTranslationMm);
  p.focalDrift = j.value("focal_drift", p.focalDrift);
  p.centreDriftPx = j.value("centre_drift_px", p.centreDriftPx);
  p.posesPerPoint = j.value("poses_per_point", p.posesPerPoint);
  p.points3d = j.value("points_3d", p.points3d);
  p.gazeJitterDeg = j.value("gaze_jitter_deg", p.gazeJitterDeg);
  return p;
}

Result<LoadedDataset> loadDataset(project::Project& p, const std::string& name) {
  auto store = p.locStore();
  HANDEYE_TRY(rec, name.empty() ? store.latestDataset() : store.dataset(name));
  HANDEYE_TRY(rows, store.rows(rec->id));
  LoadedDataset out;
  out.record = *rec;
  out.data.name = rec->name;
  out.data.kind = rec->kind;
  out.data.imageWidth = rec->imageWidth;
  out.data.imageHeight = rec->imageHeight;
  for (const auto& r : *rows) out.data.rows.push_back(fromRow(r));
  try {
    const json meta = json::parse(rec->metaJson);
    if (meta.contains("simulator")) out.simulator = simulatorFromJson(meta.at("simulator"));
  } catch (const std::exception&) {
  }
  return out;
}

Result<StoredDataset> storeDataset(project::Project& p, Dataset data, const std::string& source,
                                   const json& meta, std::uint64_t seed) {
  if (data.rows.empty()) return fail("dataset '" + data.name + "' is empty: no rows to store");
  HANDEYE_TRY(checked, checkRows(data.rows, data.limits()));
  assignSplit(data.rows, seed);
  StoredDataset st;
  st.name = data.name;
  for (const Sample& s : data.rows) {
    ++st.rows;
    if (!s.rejection.empty()) ++st.rejected;
    else if (s.split == Split::Train) ++st.train;
    else if (s.split == Split::Test) ++st.test;
    else if (s.split == Split::Relative) ++st.relative;
    if (s.flags & kOutsideLimits) ++st.flagged;
  }
  if (st.train + st.test == 0) return fail("dataset '" + data.name + "' has no usable rows (all rejected)");
  if (st.test < 5)
    return fail("the test split of dataset '" + data.name + "' has " + std::to_string(st.test) +
                " rows; at least 5 are needed to report errors");
  if (st.train < 10)
    return fail("the training split of dataset '" + data.name + "' has " + std::to_string(st.train) +
                " rows; at least 10 are needed");
  project::LocDatasetRecord rec;
  rec.name = data.name;
  rec.kind = data.kind;
  rec.source = source;
  rec.imageWidth = data.imageWidth;
  rec.imageHeight = data.imageHeight;
  rec.metaJson = meta.dump();
  std::vector<project::LocRow> rows;
  int n = 0;
  for (const Sample& s : data.rows) {
    rows.push_back(toRow(s, ++n));
    rows.back().source = source;
  }
  HANDEYE_TRY(id, p.locStore().createDataset(rec, rows));
  st.id = *id;
  return st;
}

Result<StoredDataset> simulateDataset(project::Project& p, const std::string& kind, std::uint64_t seed,
                               const std::string& name) {
  if (kind != "table" && kind != "3d") return fail("--dataset '" + kind + "' is not table or 3d");
  SimulatorParams params;
  params.seed = seed;
  Simulator sim(params);
  Dataset d = kind == "table" ? sim.tableDataset() : sim.dataset3d();
  d.name = name.empty() ? kind : name;
  json meta{{"simulator", simulatorJson(params)}, {"kind", kind}};
  return storeDataset(p, std::move(d), "simulator", meta, seed);
}

}  // namespace handeye::localize
