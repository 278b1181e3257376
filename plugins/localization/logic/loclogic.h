#pragma once
// The localization plugin's headless logic: datasets between the project (LocalizationStore)
// and core/localize, simulation, CSV import, training, evaluation and export. The `locate`
// commands and the page call these; no widgets.

#include <handeye/common/result.h>
#include <handeye/localize/ann.h>
#include <handeye/localize/datasetstore.h>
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

using localize::LoadedDataset;
using localize::StoredDataset;
using localize::loadDataset;
using localize::storeDataset;

/// Simulates and stores the table or 3D dataset (localize::simulateDataset).
Result<StoredDataset> simulate(project::Project& p, const std::string& kind, std::uint64_t seed,
                               const std::string& name);

/// Imports a CSV (header v0..v12, p0..p2 in any order, optional split and point columns).
/// kind "" = "table" when every p2 is equal, else "3d". Checks everything before storing.
Result<StoredDataset> importCsv(project::Project& p, const std::filesystem::path& csv,
                                const std::string& name, const std::string& kind,
                                std::uint64_t seed, int imageWidth, int imageHeight);

/// TrainRequest::hidden value: the paper network's size is chosen among kHiddenCandidates by the
/// lowest error on the held-out part of the training rows (kSelectionRuns runs each), as the
/// paper chose its size from Fig. 7 but without reading the test rows.
inline constexpr int kHiddenAuto = -1;
inline constexpr int kHiddenCandidates[] = {5, 10, 15, 20, 25, 30};
inline constexpr int kSelectionRuns = 3;

struct TrainRequest {
  std::string dataset;     ///< empty: the newest
  std::string model = "ann";
  std::uint64_t seed = 1;
  int hidden = 0;          ///< 0: the model's default; kHiddenAuto: chosen on held-out rows (ann)
  int runs = 0;            ///< 0: the model's default (10 for ann)
  int generations = 0;     ///< gp: 0 = the default (120)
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
