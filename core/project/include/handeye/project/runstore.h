#pragma once
// The evolution runs' storage in a project file: the tables runs, run_generations, run_bests and
// run_checkpoints (schema versions 2 and 3, their own migration steps). RunStore works on its Project's
// connection and transactions; Project keeps the file, the migrations and the shared tables.

#include <handeye/common/result.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace handeye::project {

using Id = std::int64_t;
class Project;

struct RunRecord {
  Id id = 0;
  std::string status;         ///< "running", "paused", "stopped", "finished", "failed"
  std::uint64_t seed = 0;
  std::string className;      ///< label class of the dataset
  std::string engineVersion;  ///< core/cgp version that wrote the run
  std::string settingsJson;   ///< full settings (islands, nodes, rates, stop rules, resolution ...)
  std::string datasetJson;    ///< image ids and roles at the time the run started
  std::string resultJson;     ///< final summary, empty while running
  std::string created;
  std::string updated;
};

/// One island's state after one generation.
struct GenerationStat {
  std::int64_t rowId = 0;  ///< set when read back; use with generationStats(afterRowId)
  int island = 0;
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;  ///< evaluations of the whole run so far
  double bestFitness = 1.0;
  double meanFitness = 1.0;
  double seconds = 0.0;          ///< wall-clock seconds of the run so far
  std::int64_t skipped = 0;      ///< offspring of this generation skipped unchanged (schema 3)
};

/// A new overall best individual.
struct BestRecord {
  std::int64_t rowId = 0;
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;
  int island = 0;
  double seconds = 0.0;
  double trainFitness = 1.0;
  double trainMcc = 0.0;
  double trainIou = 0.0;
  double validationMcc = 0.0;  ///< 0 when there are no validation images
  double validationIou = 0.0;
  std::string genomeJson;
};

/// Everything needed to resume a run exactly (opaque JSON written by core/cgp).
struct Checkpoint {
  std::int64_t rowId = 0;
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;
  std::string stateJson;
  std::string created;
};

/// One synchronisation step of a run, stored in one short transaction so that a reader (the
/// GUI, another process) sees whole epochs only and a killed run resumes from the last one.
struct EpochWrite {
  std::vector<GenerationStat> stats;
  std::vector<BestRecord> bests;
  std::optional<Checkpoint> checkpoint;
};

/// Typed access to the run tables of one open project. A light view: make one whenever needed
/// (`project.runStore()`); it must not outlive its Project. Not thread-safe, like Project.
/// Every call on a project of schema version 1 opened read-only fails with "... has schema
/// version 1 without run tables; open it writable to upgrade it".
class RunStore {
 public:
  explicit RunStore(Project& project) : m_project(project) {}

  /// Inserts a run (id, created, updated are set here; an empty status means "running").
  Result<Id> createRun(const RunRecord& run);
  /// Sets status (one of RunRecord::status's values) and `updated`; an empty resultJson keeps the
  /// stored result. The run row is the only run row ever updated; stats, bests and checkpoints
  /// are insert-only. Unknown run: "run 42 does not exist".
  Result<void> setRunStatus(Id run, const std::string& status, const std::string& resultJson = {});
  /// All runs, oldest first.
  Result<std::vector<RunRecord>> runs();
  /// One run; "run 42 does not exist" for an unknown id.
  Result<RunRecord> run(Id id);
  /// Stores one epoch (stats, new bests, checkpoint) in one transaction.
  Result<void> writeEpoch(Id run, const EpochWrite& epoch);
  /// Stats with rowId > afterRowId, in insertion order (for incremental polling).
  Result<std::vector<GenerationStat>> generationStats(Id run, std::int64_t afterRowId = 0);
  /// New bests with rowId > afterRowId, oldest first.
  Result<std::vector<BestRecord>> bests(Id run, std::int64_t afterRowId = 0);
  /// The newest checkpoint of a run, std::nullopt when it has none.
  Result<std::optional<Checkpoint>> latestCheckpoint(Id run);

 private:
  Result<void> requireWritable(const std::string& action) const;
  Result<void> requireRuns(const std::string& action) const;
  sqlite3* db() const;
  Project& m_project;
};

}  // namespace handeye::project
