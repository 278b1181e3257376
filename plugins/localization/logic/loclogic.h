#pragma once
// The localization plugin's headless logic: datasets between the project (LocalizationStore)
// and core/localize, simulation, CSV import, training, evaluation and export. The `locate`
// commands and the page call these; no widgets.

#include <handeye/common/result.h>
#include <handeye/localize/ann.h>
#include <handeye/localize/evaluate.h>
#include <handeye/localize/features.h>
#include <handeye/localize/simulator.h>
#include <handeye/localize/symreg.h>
#include <handeye/project/project.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace handeye::localization {

/// A stored dataset with its rows converted for core/localize.
struct LoadedDataset {
  project::LocDatasetRecord record;
  localize::Dataset data;
  std::optional<localize::SimulatorParams> simulator;  ///< set for simulated datasets
};

/// The dataset `name`, or the newest when name is empty.
Result<LoadedDataset> loadDataset(project::Project& p, const std::string& name);

/// What a new dataset holds.
struct StoredDataset {
  project::Id id = 0;
  std::string name;
  int rows = 0, train = 0, test = 0, relative = 0, flagged = 0, rejected = 0;
};

/// Simulates the table (section 5.1) or 3D (section 5.2) dataset and stores it; the name
/// defaults to the kind. Rows get an 80/20 split (seeded).
Result<StoredDataset> simulate(project::Project& p, const std::string& kind, std::uint64_t seed,
                               const std::string& name);

/// Imports a CSV (header v0..v12, p0..p2 in any order, optional split and point columns).
/// kind "" = "table" when every p2 is equal, else "3d". Checks everything before storing.
Result<StoredDataset> importCsv(project::Project& p, const std::filesystem::path& csv,
                                const std::string& name, const std::string& kind,
                                std::uint64_t seed, int imageWidth, int imageHeight);

/// Stores `data` (checked, split assigned) as a new dataset.
Result<StoredDataset> storeDataset(project::Project& p, localize::Dataset data,
                                   const std::string& source, const nlohmann::json& meta,
                                   std::uint64_t seed);

struct TrainRequest {
  std::string dataset;     ///< empty: the newest
  std::string model = "ann";
  std::uint64_t seed = 1;
  int hidden = 0;          ///< 0: the model's default
  int runs = 0;            ///< 0: the model's default (10 for ann)
};

/// Progress of training: a text line about the state and, for networks, a curve point.
using TrainProgress = std::function<bool(const std::string& stage, const localize::CurvePoint* point)>;

/// Trains and stores a model; returns its summary JSON (model id, runs, best and average test
/// errors, epochs, formula text for gp).
Result<nlohmann::json> train(project::Project& p, const TrainRequest& request,
                             const TrainProgress& progress = {});

/// Every model kind's estimator from a stored model record.
Result<localize::Estimator> estimatorOf(const project::LocModelRecord& model, int axes);

/// Evaluates the newest model of each kind, the baseline and (simulated data) the noise floor
/// on the test and training rows, builds Table 3 and the Fig. 8 scatter, stores it and returns
/// the JSON of the issue ({"models": {...}, "relative": [...], ...}).
Result<nlohmann::json> evaluate(project::Project& p, const std::string& dataset,
                                const std::filesystem::path& scatterPng = {});

/// Writes a model's exports into dir (JSON, C++ header; ONNX for networks; formula text for
/// gp) and returns the files written.
Result<std::vector<std::string>> exportModel(project::Project& p, const std::string& dataset,
                                             const std::string& kind,
                                             const std::filesystem::path& dir);

/// Fig. 7: test error of one axis (x) against the number of hidden neurons, min / mean / max
/// over `trials` trainings each.
Result<nlohmann::json> sweep(project::Project& p, const std::string& dataset, int from, int to,
                             int trials, std::uint64_t seed,
                             const std::function<bool(int hidden, int trial)>& progress = {});

}  // namespace handeye::localization
