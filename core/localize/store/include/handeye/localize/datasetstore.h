#pragma once
// core/localize datasets in a project (LocalizationStore): conversion of rows both ways, the
// simulator settings kept in a dataset's meta JSON (so the noise floor can be recomputed), and
// storing a checked, split dataset in one transaction. No Qt.

#include <handeye/common/result.h>
#include <handeye/localize/features.h>
#include <handeye/localize/simulator.h>
#include <handeye/project/project.h>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace handeye::localize {

/// A stored dataset with its rows converted for core/localize.
struct LoadedDataset {
  project::LocDatasetRecord record;
  Dataset data;
  std::optional<SimulatorParams> simulator;  ///< set for simulated datasets
};

/// The dataset `name`, or the newest when name is empty.
Result<LoadedDataset> loadDataset(project::Project& p, const std::string& name);

/// What a new dataset holds.
struct StoredDataset {
  project::Id id = 0;
  std::string name;
  int rows = 0, train = 0, test = 0, relative = 0, flagged = 0, rejected = 0;
};

/// Checks `data` (non-finite values and duplicates with their row numbers; rows outside the
/// Table 1 limits flagged), gives unassigned rows the 80/20 split (seeded), requires at least 5
/// test and 10 training rows, and stores it with all rows in one transaction.
Result<StoredDataset> storeDataset(project::Project& p, Dataset data, const std::string& source,
                                   const nlohmann::json& meta, std::uint64_t seed);

/// Simulates the table (section 5.1) or 3D (section 5.2) dataset and stores it (name defaults
/// to the kind).
Result<StoredDataset> simulateDataset(project::Project& p, const std::string& kind,
                                      std::uint64_t seed, const std::string& name);

/// The simulator settings as stored in a dataset's meta JSON ("simulator" key) and back.
nlohmann::json simulatorJson(const SimulatorParams& p);
SimulatorParams simulatorFromJson(const nlohmann::json& j);

}  // namespace handeye::localize
