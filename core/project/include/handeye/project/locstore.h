#pragma once
// The localization tables of a project (schema version 4, their own migration step):
// loc_datasets (a named set of rows and where it came from), loc_rows (13 features, 3 targets,
// source, split, reference point, flags and the rejection reason of a rejected capture),
// loc_models (trained ANN / GP models as JSON with their training summary) and loc_evaluations
// (the Table 2 / Table 3 figures as JSON and the Fig. 8 scatter as PNG). Rows, models and
// evaluations are insert-only; a dataset and all its rows are stored in one transaction.

#include <handeye/common/result.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace handeye::project {

using Id = std::int64_t;
class Project;

struct LocDatasetRecord {
  Id id = 0;
  std::string name;
  std::string kind = "table";  ///< "table" or "3d"
  std::string source;          ///< "simulator", "csv", "capture", "replay"
  int imageWidth = 320, imageHeight = 240;
  std::string metaJson = "{}";  ///< e.g. simulator settings, the CSV file
  std::string created;
  int rowCount = 0;     ///< set when read back
  int rejectedCount = 0;
};

struct LocRow {
  Id id = 0;
  int rowNumber = 0;       ///< 1-based within the dataset
  std::string source;      ///< as the dataset's, or per row
  std::string split;       ///< "train", "test", "relative" or ""
  int point = -1;          ///< reference point id, -1 when none
  int pose = -1;
  std::uint32_t flags = 0;
  std::string rejection;   ///< non-empty: rejected (features may be partly unknown)
  std::array<double, 13> v{};
  std::array<double, 3> p{};
  std::string truthJson;   ///< simulator ground truth (true joints), empty for real data
};

struct LocModelRecord {
  Id id = 0;
  Id dataset = 0;
  std::string kind;          ///< "ann", "ann3", "gp"
  std::uint64_t seed = 0;
  std::string settingsJson = "{}";
  std::string modelJson;     ///< the model (core/localize's JSON)
  std::string summaryJson = "{}";  ///< runs, best / average errors, curve
  std::string created;
};

struct LocEvaluationRecord {
  Id id = 0;
  Id dataset = 0;
  std::string resultJson;
  std::vector<std::uint8_t> scatterPng;
  std::string created;
};

/// Typed access to the localization tables; a light view like RunStore (`project.locStore()`).
class LocalizationStore {
 public:
  explicit LocalizationStore(Project& project) : m_project(project) {}

  /// Stores a dataset and all its rows in one transaction. A name in use: "dataset 'table'
  /// already exists"; nothing is stored on any failure.
  Result<Id> createDataset(const LocDatasetRecord& dataset, const std::vector<LocRow>& rows);
  /// All datasets, oldest first, with their row counts.
  Result<std::vector<LocDatasetRecord>> datasets();
  /// The dataset of this name; "no localization dataset 'x' (have: table, 3d)" otherwise.
  Result<LocDatasetRecord> dataset(const std::string& name);
  /// The newest dataset; "the project has no localization dataset ..." when there is none.
  Result<LocDatasetRecord> latestDataset();
  /// The rows of a dataset in row order.
  Result<std::vector<LocRow>> rows(Id dataset);
  /// Stores a trained model.
  Result<Id> addModel(const LocModelRecord& model);
  /// The models of a dataset, oldest first.
  Result<std::vector<LocModelRecord>> models(Id dataset);
  /// The newest model of a kind, nullopt when none.
  Result<std::optional<LocModelRecord>> latestModel(Id dataset, const std::string& kind);
  /// Stores an evaluation.
  Result<Id> addEvaluation(const LocEvaluationRecord& evaluation);
  /// The newest evaluation of a dataset, nullopt when none.
  Result<std::optional<LocEvaluationRecord>> latestEvaluation(Id dataset);

  /// Whether the project has these tables (schema 4 on); an older file opened read-only has not.
  bool hasTables() const;

 private:
  Result<void> require(const std::string& action, bool write) const;
  sqlite3* db() const;
  Project& m_project;
};

}  // namespace handeye::project
