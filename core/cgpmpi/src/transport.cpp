// Rank-to-rank messages with deadlines for the island model. Only point-to-point calls that can
// be polled (MPI_Isend / MPI_Irecv + MPI_Test): a collective would wait for a dead rank forever.
// A message is an 8-byte length followed by chunks of at most kChunk bytes (MPI counts are int).
#include <handeye/cgpmpi/transport.h>

#include <handeye/common/numbers.h>

#include <mpi.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace handeye::cgpmpi {
namespace {

constexpr std::size_t kChunk = std::size_t(1) << 28;  // 256 MiB
constexpr int kChunkTag = 1000;
// Tags; a gather's answer (every rank's parts) uses its tag + 1.
constexpr int kTagState = 100, kTagDecision = 102, kTagBroadcast = 110, kTagGather = 120;

std::string mpiError(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  if (MPI_Error_string(code, text, &len) != MPI_SUCCESS) return "MPI error " + std::to_string(code);
  return std::string(text, static_cast<size_t>(len));
}

std::string packParts(const std::vector<std::string>& parts) {
  std::string out;
  auto put = [&](std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(parts.size());
  for (const std::string& p : parts) {
    put(p.size());
    out += p;
  }
  return out;
}

Result<std::vector<std::string>> unpackParts(const std::string& bytes, std::size_t expected) {
  std::size_t at = 0;
  auto get = [&](std::uint64_t& v) {
    if (bytes.size() - at < sizeof v) return false;
    std::memcpy(&v, bytes.data() + at, sizeof v);
    at += sizeof v;
    return true;
  };
  std::uint64_t n = 0;
  if (!get(n) || n != expected) return fail("rank 0 sent a malformed message");
  std::vector<std::string> parts;
  for (std::uint64_t i = 0; i < n; ++i) {
    std::uint64_t len = 0;
    if (!get(len) || bytes.size() - at < len) return fail("rank 0 sent a malformed message");
    parts.emplace_back(bytes.data() + at, len);
    at += len;
  }
  return parts;
}

/// "rank 2" / "ranks 1, 2".
std::string rankList(const std::vector<int>& ranks) {
  std::string s = ranks.size() == 1 ? "rank " : "ranks ";
  for (size_t i = 0; i < ranks.size(); ++i) s += (i ? ", " : "") + std::to_string(ranks[i]);
  return s;
}

std::string secondsText(double s) { return numbers::fixed(s, 1); }

/// Polls until every request completed (0), the deadline passed (1) or MPI failed (2, `error`).
int waitAll(std::vector<MPI_Request>& requests, std::chrono::steady_clock::time_point deadline,
            std::string& error) {
  for (int polls = 0;; ++polls) {
    int done = 0;
    const int rc = MPI_Testall(static_cast<int>(requests.size()), requests.data(), &done,
                               MPI_STATUSES_IGNORE);
    if (rc != MPI_SUCCESS) {
      error = mpiError(rc);
      return 2;
    }
    if (done) return 0;
    if (std::chrono::steady_clock::now() >= deadline) return 1;
    // Spin briefly (the usual case on one host: the message is microseconds away), then
    // sleep so that a waiting rank leaves the cores to the ranks still computing.
    if (polls > 200) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

}  // namespace

bool launchedByMpi() { return launcherRank() >= 0; }

int launcherRank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') {
      char* end = nullptr;
      const long r = std::strtol(v, &end, 10);
      if (end != v && *end == '\0' && r >= 0) return static_cast<int>(r);
    }
  return -1;
}

// ---- Session -------------------------------------------------------------------------------

Result<std::unique_ptr<Session>> Session::start() {
  if (!launchedByMpi())
    return fail("--mpi needs an MPI launcher (mpirun -np N handeye evolve run --mpi ..., or srun "
                "under Slurm); this process was started without one");
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) return fail("MPI is already initialised in this process");
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    return fail("MPI cannot be initialised (MPI_Init_thread failed)");
  // Errors come back as codes (a lost peer is reported, not an abort inside the library).
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  std::unique_ptr<Session> s(new Session);
  MPI_Comm_rank(MPI_COMM_WORLD, &s->m_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &s->m_size);
  return s;
}

Session::~Session() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

void Session::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; in case it does
}

// ---- Transport -----------------------------------------------------------------------------

Transport::Transport(double timeoutSeconds) : m_timeout(std::max(0.1, timeoutSeconds)) {
  MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &m_size);
}

Result<void> Transport::lost(const std::string& message) {
  m_broken = true;
  return fail(message);
}

Result<void> Transport::send(int dest, int tag, const std::string& data, Clock::time_point deadline,
                             const std::string& what) {
  const std::uint64_t len = data.size();
  std::vector<MPI_Request> req(1);
  MPI_Isend(&len, 1, MPI_UINT64_T, dest, tag, MPI_COMM_WORLD, &req[0]);
  for (std::size_t at = 0; at < data.size(); at += kChunk) {
    req.emplace_back();
    MPI_Isend(data.data() + at, static_cast<int>(std::min(kChunk, data.size() - at)), MPI_BYTE, dest,
              tag + kChunkTag, MPI_COMM_WORLD, &req.back());
  }
  const Clock::time_point start = Clock::now();
  std::string error;
  const int rc = waitAll(req, deadline, error);
  m_bytes += static_cast<std::int64_t>(data.size());
  if (rc == 1)
    return lost("rank " + std::to_string(dest) + " of " + std::to_string(m_size) + " took nothing for " +
                secondsText(std::chrono::duration<double>(Clock::now() - start).count()) + " s of " +
                what + " (its process died or hangs)");
  if (rc == 2) return lost("sending " + what + " to rank " + std::to_string(dest) + " failed: " + error);
  return success();
}

Result<std::string> Transport::receive(int source, int tag, Clock::time_point deadline,
                                       const std::string& what) {
  const Clock::time_point start = Clock::now();
  std::uint64_t len = 0;
  std::vector<MPI_Request> req(1);
  MPI_Irecv(&len, 1, MPI_UINT64_T, source, tag, MPI_COMM_WORLD, &req[0]);
  std::string error;
  auto late = [&] {
    return "rank " + std::to_string(source) + " of " + std::to_string(m_size) + " sent nothing for " +
           secondsText(std::chrono::duration<double>(Clock::now() - start).count()) +
           " s (waiting for " + what + "); its process died or hangs";
  };
  int rc = waitAll(req, deadline, error);
  if (rc == 1) return lost(late()).error();
  if (rc == 2) return lost("receiving " + what + " from rank " + std::to_string(source) + " failed: " + error).error();
  std::string data(len, '\0');
  req.clear();
  for (std::size_t at = 0; at < data.size(); at += kChunk) {
    req.emplace_back();
    MPI_Irecv(data.data() + at, static_cast<int>(std::min(kChunk, data.size() - at)), MPI_BYTE, source,
              tag + kChunkTag, MPI_COMM_WORLD, &req.back());
  }
  rc = waitAll(req, deadline, error);
  if (rc == 1) return lost(late()).error();
  if (rc == 2) return lost("receiving " + what + " from rank " + std::to_string(source) + " failed: " + error).error();
  m_bytes += static_cast<std::int64_t>(data.size());
  return data;
}

Result<std::vector<std::string>> Transport::gatherAll(const std::string& mine, int tag,
                                                      Clock::time_point deadline,
                                                      const std::string& what) {
  if (m_size == 1) return std::vector<std::string>{mine};
  if (m_rank != 0) {
    HANDEYE_TRY(s, send(0, tag, mine, deadline, what));
    // Longer than rank 0's own deadline: when a third rank is lost, rank 0 says so first.
    HANDEYE_TRY(all, receive(0, tag + 1, deadline + (deadline - Clock::now()), what + " of every rank"));
    std::uint64_t n = 1;
    if (all->size() >= sizeof n) std::memcpy(&n, all->data(), sizeof n);
    if (n == 0) {  // rank 0 lost another rank: its notice
      m_notified = true;
      return lost("rank 0 ended the run: " + all->substr(sizeof n)).error();
    }
    return unpackParts(*all, static_cast<std::size_t>(m_size));
  }
  // Rank 0: the headers of every rank at once, so that every rank missing at the deadline is
  // named, not only the first.
  const Clock::time_point start = Clock::now();
  std::vector<std::string> parts(static_cast<size_t>(m_size));
  parts[0] = mine;
  std::vector<std::uint64_t> lengths(static_cast<size_t>(m_size), 0);
  std::vector<MPI_Request> headers(static_cast<size_t>(m_size), MPI_REQUEST_NULL);
  for (int r = 1; r < m_size; ++r)
    MPI_Irecv(&lengths[size_t(r)], 1, MPI_UINT64_T, r, tag, MPI_COMM_WORLD, &headers[size_t(r)]);
  std::vector<bool> have(static_cast<size_t>(m_size), false);
  have[0] = true;
  int missing = m_size - 1;
  for (int polls = 0; missing > 0; ++polls) {
    for (int r = 1; r < m_size; ++r) {
      if (have[size_t(r)]) continue;
      int done = 0;
      const int rc = MPI_Test(&headers[size_t(r)], &done, MPI_STATUS_IGNORE);
      if (rc != MPI_SUCCESS)
        return lost("receiving " + what + " from rank " + std::to_string(r) + " failed: " + mpiError(rc)).error();
      if (!done) continue;
      std::string& data = parts[size_t(r)];
      data.assign(lengths[size_t(r)], '\0');
      std::vector<MPI_Request> req;
      for (std::size_t at = 0; at < data.size(); at += kChunk) {
        req.emplace_back();
        MPI_Irecv(data.data() + at, static_cast<int>(std::min(kChunk, data.size() - at)), MPI_BYTE, r,
                  tag + kChunkTag, MPI_COMM_WORLD, &req.back());
      }
      std::string error;
      const int w = waitAll(req, deadline, error);
      if (w != 0)
        return lost("rank " + std::to_string(r) + " of " + std::to_string(m_size) + " stopped sending " +
                    what + (w == 2 ? ": " + error : " (its process died or hangs)")).error();
      m_bytes += static_cast<std::int64_t>(data.size());
      have[size_t(r)] = true;
      --missing;
    }
    if (missing == 0) break;
    if (Clock::now() >= deadline) {
      std::vector<int> absent;
      for (int r = 1; r < m_size; ++r)
        if (!have[size_t(r)]) absent.push_back(r);
      const std::string message =
          rankList(absent) + " of " + std::to_string(m_size) + " sent nothing for " +
          secondsText(std::chrono::duration<double>(Clock::now() - start).count()) +
          " s (waiting for " + what + "); " +
          (absent.size() == 1 ? "its process died or hangs" : "their processes died or hang");
      // The ranks that answered learn that the run ends (rank 0 reports it), instead of
      // running into their own deadline.
      const std::string notice = packParts({}) + message;
      for (int r = 1; r < m_size; ++r)
        if (have[size_t(r)]) (void)send(r, tag + 1, notice, Clock::now() + std::chrono::seconds(1), what);
      return lost(message).error();
    }
    if (polls > 200) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  m_waitSeconds += std::chrono::duration<double>(Clock::now() - start).count();
  const std::string all = packParts(parts);
  for (int r = 1; r < m_size; ++r) {
    HANDEYE_TRY(s, send(r, tag + 1, all, deadline, what + " of every rank"));
  }
  return parts;
}

Transport::Clock::time_point Transport::deadlineAfterWork() const {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(m_timeout + m_workSeconds));
}

namespace {
// Test hook for the lost-rank tests: HANDEYE_TEST_MPI_LOSE="RANK@GENERATION:kill|hang" makes
// that rank die (SIGKILL) or stop answering (SIGSTOP, a frozen host) when it reaches the
// exchange of that generation.
void testHookLose(int rank, std::int64_t generation) {
  const char* v = std::getenv("HANDEYE_TEST_MPI_LOSE");
  if (v == nullptr) return;
  int r = -1;
  long long g = -1;
  char how[8] = {};
  if (std::sscanf(v, "%d@%lld:%7s", &r, &g, how) != 3 || r != rank || generation < g) return;
  std::raise(std::strcmp(how, "hang") == 0 ? SIGSTOP : SIGKILL);
}
}  // namespace

Result<std::vector<std::string>> Transport::exchange(const std::string& mine,
                                                     std::int64_t generation) {
  testHookLose(m_rank, generation);
  m_syncStart = Clock::now();
  m_workSeconds = std::chrono::duration<double>(m_syncStart - m_workStart).count();
  auto r = gatherAll(mine, kTagState, deadlineAfterWork(),
                     "the islands of generation " + std::to_string(generation));
  m_messageSeconds += std::chrono::duration<double>(Clock::now() - m_syncStart).count();
  return r;
}

Result<std::string> Transport::decide(const std::string& decision, std::int64_t generation) {
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = deadlineAfterWork();
  const std::string what = "the decision after generation " + std::to_string(generation);
  Result<std::string> out = decision;
  if (m_size > 1) {
    if (m_rank == 0) {
      for (int r = 1; r < m_size && out.ok(); ++r) {
        auto s = send(r, kTagDecision, decision, deadline, what);
        if (!s.ok()) out = s.error();
      }
    } else {
      out = receive(0, kTagDecision, deadline, what);
    }
  }
  m_workStart = Clock::now();
  m_messageSeconds += std::chrono::duration<double>(m_workStart - start).count();
  m_syncSeconds += std::chrono::duration<double>(m_workStart - m_syncStart).count();
  return out;
}

Result<std::string> Transport::broadcast(const std::string& payload, double seconds,
                                         const std::string& what) {
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  if (m_rank != 0) {
    auto r = receive(0, kTagBroadcast, deadline, what);
    m_workStart = Clock::now();
    return r;
  }
  // One rank after the other, each with the whole wait (a large dataset to many ranks).
  for (int r = 1; r < m_size; ++r) {
    const Clock::time_point own = r == 1 ? deadline
                                         : Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                              std::chrono::duration<double>(seconds));
    HANDEYE_TRY(s, send(r, kTagBroadcast, payload, own, what));
  }
  m_workStart = Clock::now();
  return payload;
}

Result<std::vector<std::string>> Transport::allGather(const std::string& mine, double seconds,
                                                      const std::string& what) {
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  auto r = gatherAll(mine, kTagGather, deadline, what);
  m_workStart = Clock::now();
  return r;
}

}  // namespace handeye::cgpmpi
