#pragma once
// CGP-IP islands over Open MPI (issue #12). MPI is only a transport for the engine's island
// model (cgp::IslandTransport): every rank evolves its block of islands, the islands' state goes
// to rank 0 and back after every epoch, and every rank performs the same synchronisation, so a
// run over N ranks gives the threaded run's answer. Every wait has a deadline: a rank that does
// not answer is named and the transport is `broken()` (never a hang). No Qt.

#include <handeye/cgp/evolution.h>
#include <handeye/common/result.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace handeye::cgpmpi {

/// True when an MPI launcher (mpirun / mpiexec, srun with PMIx) started this process: its
/// environment names a rank (OMPI_COMM_WORLD_RANK, PMIX_RANK, PMI_RANK).
bool launchedByMpi();
/// The rank the launcher gave this process from its environment, -1 when none (usable before
/// MPI is initialised, e.g. to keep the other ranks quiet while parsing options).
int launcherRank();

/// The process's MPI session: MPI_Init_thread (funneled: only the calling thread talks MPI)
/// and MPI_Finalize at destruction, unless abort() ended the job first.
class Session {
 public:
  /// Fails when no launcher started the process or MPI cannot be initialised.
  static Result<std::unique_ptr<Session>> start();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return m_rank; }
  int size() const { return m_size; }
  /// Ends the whole job with `code` (MPI_Abort): what a rank does when another one is lost,
  /// since MPI_Finalize would wait for it.
  [[noreturn]] void abort(int code);

 private:
  Session() = default;
  int m_rank = 0;
  int m_size = 1;
};

/// Messages between the ranks of MPI_COMM_WORLD (needs a Session), each wait with a deadline:
/// the own work's duration (an epoch of the islands, measured) plus `timeoutSeconds`.
class Transport final : public cgp::IslandTransport {
 public:
  explicit Transport(double timeoutSeconds = 30.0);
  int rank() const override { return m_rank; }
  int size() const override { return m_size; }
  /// Every rank's part in rank order on every rank: gathered on rank 0, sent back to each.
  Result<std::vector<std::string>> exchange(const std::string& mine,
                                            std::int64_t generation) override;
  Result<std::string> decide(const std::string& decision, std::int64_t generation) override;

  /// Rank 0's `payload` on every rank (the others pass anything); waits at most `seconds` (rank
  /// 0: for each rank in turn).
  /// `what` names the message in errors ("the run's dataset").
  Result<std::string> broadcast(const std::string& payload, double seconds, const std::string& what);
  /// Every rank's `mine` on every rank, in rank order; waits at most `seconds`.
  Result<std::vector<std::string>> allGather(const std::string& mine, double seconds,
                                             const std::string& what);

  /// True once a rank did not answer in time or MPI reported an error: the job cannot go on
  /// (the run is left resumable from its last stored checkpoint).
  bool broken() const { return m_broken; }
  /// True when rank 0 told this rank that it lost another one (rank 0 reports that loss).
  bool notified() const { return m_notified; }
  /// Wall time from the start of every exchange() to the end of the following decide(): the
  /// synchronisation of the run (waiting for the other ranks, the messages, the sequential
  /// synchronise and rank 0's storing), seconds.
  double syncSeconds() const { return m_syncSeconds; }
  /// Of syncSeconds(): the time inside the transport's own calls (messages and waiting).
  double messageSeconds() const { return m_messageSeconds; }
  /// Of syncSeconds(), on rank 0: waiting for the last rank's islands to arrive, i.e. for the
  /// slowest rank's epoch (the load imbalance a threaded run has at its epoch's end, too).
  double waitSeconds() const { return m_waitSeconds; }
  /// Bytes this rank sent and received in exchange() and decide().
  std::int64_t bytes() const { return m_bytes; }

 private:
  using Clock = std::chrono::steady_clock;
  Result<void> send(int dest, int tag, const std::string& data, Clock::time_point deadline,
                    const std::string& what);
  Result<std::string> receive(int source, int tag, Clock::time_point deadline, const std::string& what);
  Result<std::vector<std::string>> gatherAll(const std::string& mine, int tag,
                                             Clock::time_point deadline, const std::string& what);
  Result<void> lost(const std::string& message);
  Clock::time_point deadlineAfterWork() const;

  int m_rank = 0;
  int m_size = 1;
  double m_timeout = 30.0;
  bool m_broken = false;
  bool m_notified = false;
  Clock::time_point m_workStart = Clock::now();  ///< end of the previous decide()
  Clock::time_point m_syncStart{};
  double m_workSeconds = 0.0;  ///< the latest epoch's own work
  double m_syncSeconds = 0.0;
  double m_messageSeconds = 0.0;
  double m_waitSeconds = 0.0;
  std::int64_t m_bytes = 0;
};

/// The engine's dataset as bytes, exactly (the input planes and masks as they are, so every rank
/// evaluates the same numbers without the project), and back.
std::string packDataset(const cgp::Dataset& dataset);
Result<cgp::Dataset> unpackDataset(const std::string& bytes);

}  // namespace handeye::cgpmpi
