#pragma once
// Evolution runs over a project file: the dataset of a class, starting, resuming, pausing and
// stopping a CGP-IP run with every epoch stored as it happens. Shared by the `evolve` commands
// and the evolution page. QtCore-free plain C++ (core libraries only); usable from a worker
// thread: every call opens its own Project connection (SQLite WAL lets the GUI read meanwhile).

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <opencv2/core.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace handeye::evolution {

/// One image of a run's dataset as recorded in the run's dataset JSON.
struct DatasetEntry {
  project::Id imageId = 0;
  std::string name;
  project::Role role = project::Role::Train;  ///< Train or Validation (unused images are excluded)
  std::string imageHash;                      ///< ImageInfo::hash at the time the run started
  int maskRevision = 0;                       ///< revision of the mask used
  std::string maskHash;                       ///< SHA-256 of the mask's 0/255 pixels
};

/// The dataset of one class, read from a project: the engine's samples plus the record of
/// which images, masks and roles they came from (stored with the run, checked on resume).
struct ProjectDataset {
  std::string className;
  project::Id classId = 0;
  cv::Size imageSize;    ///< size of the stored images
  cv::Size workingSize;  ///< size the engine evaluates at (== imageSize when not resized)
  std::vector<DatasetEntry> entries;
  cgp::Dataset dataset;
  /// {"class":..,"classId":..,"imageSize":[w,h],"workingSize":[w,h],"images":[{"id","name","role",
  /// "hash","maskRevision","maskHash"},...]}
  std::string toJson() const;
};

/// The only class that has masks; an error naming the classes when none or several have masks
/// ("several classes have masks (icub-fingertips, nao-hand); choose one with --class").
Result<std::string> defaultClassName(project::Project& project);

/// Builds the dataset of `className`: every image with a latest mask of the class, train or
/// validation by its role, unused images excluded. Fails with the engine's / a specific message
/// on an unknown class, no masks, all-background or all-foreground masks, images of different
/// sizes, and an empty validation set when requireValidation.
Result<ProjectDataset> buildDataset(project::Project& project, const std::string& className,
                                    cv::Size workingSize = {}, bool requireValidation = true);

/// Rebuilds the dataset a run was started with from its dataset JSON, loading the recorded mask
/// revisions and verifying image and mask hashes ("image 'icub_03' changed since run 4 started").
Result<ProjectDataset> datasetOfRun(project::Project& project, const project::RunRecord& run);

/// What to start.
struct RunRequest {
  cgp::EvolveParams params;       ///< engine settings (seed, islands, stop rules ...)
  std::string className;          ///< empty = defaultClassName()
  bool allowNoValidation = false; ///< allow a dataset without validation images
};

/// Progress of the active run, reported after the run record exists and after every epoch.
struct RunProgress {
  project::Id runId = 0;
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;     ///< computed offspring (skipped ones excluded)
  std::int64_t skipped = 0;         ///< offspring skipped unchanged (parent's fitness, not computed)
  std::int64_t maxEvaluations = 0;  ///< 0 when there is no evaluation budget
  double seconds = 0.0;
  double maxSeconds = 0.0;          ///< 0 when there is no time budget
  double bestFitness = 1.0;
  double trainMcc = 0.0;            ///< of the best so far
  double validationMcc = 0.0;       ///< of the best so far
  int checkpoints = 0;              ///< checkpoints written by this call so far
};

/// How a run call ended.
struct RunOutcome {
  project::Id runId = 0;
  std::string status;      ///< "finished", "paused" or "stopped"
  cgp::Summary summary;    ///< the engine's summary (best genome and scores)
  project::Id genomeArtefact = 0;  ///< artefact "run-<id>-best" (finished / stopped runs), else 0
  std::string resultJson;  ///< as stored with setRunStatus
  int validationImages = 0;  ///< size of the validation set (0: validation scores are empty)
  bool outOfFold = false;    ///< the final vote's validation is out of fold (runValidatesOutOfFold)
};

/// Runs start or resume on the calling thread (blocking); pause / stop may be requested from any
/// thread. One controller runs one run at a time.
class RunController {
 public:
  /// Called on the running thread after the run record exists and after every stored epoch.
  using ProgressFn = std::function<void(const RunProgress&)>;

  /// A controller for one project file (each run opens its own connection).
  explicit RunController(std::filesystem::path projectFile);
  RunController(const RunController&) = delete;
  RunController& operator=(const RunController&) = delete;

  /// Validates the request (class, dataset, params) before anything is stored, then creates the
  /// run (status "running"), runs the engine writing every epoch in one transaction, and sets
  /// the final status with a result JSON. Errors before the run starts leave the file untouched;
  /// an error while running marks the run "failed".
  Result<RunOutcome> start(const RunRequest& request, const ProgressFn& onProgress = {});
  /// Continues run `runId` from its latest checkpoint (or from the start when it has none) with
  /// the same dataset. Refuses unknown runs, finished / stopped runs, runs written by another
  /// engine version ("run 3 was written by engine version 0; this build is 1") and changed data.
  Result<RunOutcome> resume(project::Id runId, const ProgressFn& onProgress = {});

  /// Spreads the next start() / resume() over processes (`evolve run --mpi`, this process being
  /// rank 0): the engine exchanges islands through `transport`; `share` is called with the
  /// params, the dataset and the checkpoint to resume from ("" for a new run) once the engine
  /// accepted them, before anything is stored (its error ends the call with nothing stored); when
  /// the run fails and `lost` says a process was lost, the run is left "paused" (resumable from
  /// its last stored checkpoint) instead of "failed".
  struct Distribution {
    cgp::IslandTransport* transport = nullptr;
    std::function<Result<void>(const cgp::EvolveParams&, const cgp::Dataset&,
                               const std::string& checkpointJson)>
        share;
    std::function<bool()> lost;
  };
  void distribute(Distribution distribution) { m_distribution = std::move(distribution); }

  /// Asks the active run to stop after the current epoch with status "paused" (resumable).
  void requestPause();
  /// Asks the active run to stop after the current epoch with status "stopped" (final).
  void requestStop();
  /// The run being executed, 0 when none (thread-safe).
  project::Id activeRun() const;
  /// True while start() / resume() executes (thread-safe).
  bool isRunning() const;
  /// Skipped offspring of the active run at its latest epoch (thread-safe; 0 when none).
  std::int64_t activeSkipped() const { return m_skipped.load(); }
  /// The project file.
  const std::filesystem::path& projectFile() const;

 private:
  Result<RunOutcome> execute(project::Project& project, project::Id runId,
                             std::unique_ptr<cgp::Evolution> evolution,
                             const ProjectDataset& data, const ProgressFn& onProgress);

  std::filesystem::path m_projectFile;
  std::atomic<bool> m_cancel{false};
  std::atomic<int> m_stopMode{0};  // 0 none, 1 pause, 2 stop
  std::atomic<project::Id> m_activeRun{0};
  std::atomic<bool> m_running{false};
  std::atomic<std::int64_t> m_skipped{0};
  Distribution m_distribution;
};

/// The stored row of a new best (or of an ensemble's vote).
project::BestRecord bestRecord(const cgp::NewBest& b);
/// "run 7 does not exist in 'demo.handeye'" when absent, else the record.
Result<project::RunRecord> findRun(project::Project& project, project::Id runId);
/// The run's final filter among its stored rows (cgp::finalRowIndex with the run's `selection`
/// setting: an ensemble's vote; else the best validation MCC, or the newest for "train" and for
/// runs stored before the setting); fails when the run has no best yet.
Result<project::BestRecord> finalBestOfRun(project::Project& project, project::Id runId);
/// The genome of finalBestOfRun(): what apply, export and graph use.
Result<cgp::Genome> bestGenomeOfRun(project::Project& project, project::Id runId);
/// Reads a genome JSON file ("genome file 'g.json' ...: <fromJson message>").
Result<cgp::Genome> readGenomeFile(const std::filesystem::path& file);
/// Parses "320x240"; fails with "working size '32x' is not WxH with positive integers".
Result<cv::Size> parseSize(const std::string& text);

}  // namespace handeye::evolution
