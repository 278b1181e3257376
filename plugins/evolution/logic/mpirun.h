#pragma once
// `evolve run --mpi` / `evolve resume --mpi`: one CGP-IP run spread over the ranks of an MPI job
// (issue #12). Every rank calls runOverMpi() with the same command line. Rank 0 alone opens the
// project, builds the dataset and sends it (with the params and the checkpoint to resume from)
// to the others, stores every epoch exactly as a local run and prints; the other ranks evolve
// their islands and print nothing on stdout. Without MPI support in the build every call fails
// with one line saying so.

#include "runcontroller.h"

#include <handeye/common/result.h>

#include <filesystem>

namespace handeye::evolution {

/// True when this build has MPI support (core/cgpmpi was built).
bool mpiBuiltIn();
/// The rank the MPI launcher gave this process (from its environment), -1 when none.
int mpiLauncherRank();

struct MpiJob {
  std::filesystem::path project;
  RunRequest request;          ///< a new run (resumeRun == 0)
  project::Id resumeRun = 0;   ///< or: resume this run
  double timeoutSeconds = 30;  ///< a rank silent this long past the own epoch's duration is lost
};

struct MpiOutcome {
  int rank = 0;
  /// Rank 0: the run's outcome or its error (to print). Other ranks: an error only they can
  /// report (rank 0 lost) or an empty message when rank 0 reports the problem.
  Result<RunOutcome> outcome = fail("");
  /// A rank was lost: end with endMpi(true, ...) (MPI_Finalize would wait for it).
  bool lost = false;
  /// Rank 0 told this rank that it lost another one: rank 0 reports and ends the job.
  bool notified = false;
};

/// This process's part of the job: the whole run (with its result) on rank 0. Rank 0 calls
/// `note` once the run record exists, with a line naming the ranks' islands and the resume
/// command (printed before anything can cut the job short).
MpiOutcome runOverMpi(const MpiJob& job, const RunController::ProgressFn& onProgress,
                      const std::function<void(const std::string&)>& note = {});
/// Ends the MPI session: MPI_Finalize, or MPI_Abort(code) of the whole job when a rank was lost
/// (after waiting for rank 0 to end it when `notified`, so that rank 0's report gets out).
void endMpi(bool lost, bool notified, int code);

}  // namespace handeye::evolution
