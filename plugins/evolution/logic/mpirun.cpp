#include "mpirun.h"

#include <handeye/cgp/evolution.h>

#if HANDEYE_HAVE_MPI
#include <handeye/cgpmpi/transport.h>
#endif

#include <nlohmann/json.hpp>

#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

namespace handeye::evolution {

#if !HANDEYE_HAVE_MPI

bool mpiBuiltIn() { return false; }
int mpiLauncherRank() { return -1; }
MpiOutcome runOverMpi(const MpiJob&, const RunController::ProgressFn&) {
  MpiOutcome o;
  o.outcome = fail("--mpi: this handeye was built without MPI support (install libopenmpi-dev and "
                   "rebuild; see the README's MPI section)");
  return o;
}
void endMpi(bool, bool, int) {}

#else

namespace {

using nlohmann::json;

std::unique_ptr<cgpmpi::Session> g_session;

// ---- what every rank must agree on -----------------------------------------------------------

std::string fileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "unreadable:" + path;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  return project::sha256Hex(bytes.data(), bytes.size());
}

/// The binary (the executable and this plugin, which holds the engine) and everything of the
/// command line that shapes the run.
std::string jobHash(const MpiJob& job) {
  Dl_info info{};
  std::string module = "unknown";
  if (dladdr(reinterpret_cast<void*>(&jobHash), &info) != 0 && info.dli_fname != nullptr)
    module = fileHash(info.dli_fname);
  const json j{{"engine", cgp::kEngineVersion},
               {"executable", fileHash("/proc/self/exe")},
               {"module", module},
               {"settings", json::parse(cgp::toJson(job.request.params))},
               {"class", job.request.className},
               {"allowNoValidation", job.request.allowNoValidation},
               {"resume", job.resumeRun},
               {"timeout", job.timeoutSeconds}};
  const std::string text = j.dump();
  return project::sha256Hex(text.data(), text.size());
}

// ---- the start message: rank 0 -> every rank ---------------------------------------------------

std::string startMessage(const json& header, const std::string& dataset) {
  const std::string h = header.dump();
  const std::uint64_t len = h.size();
  std::string out(reinterpret_cast<const char*>(&len), sizeof len);
  return out + h + dataset;
}

Result<std::pair<json, std::string>> readStart(const std::string& bytes) {
  std::uint64_t len = 0;
  if (bytes.size() < sizeof len) return fail("rank 0 sent a malformed start message");
  std::memcpy(&len, bytes.data(), sizeof len);
  if (bytes.size() - sizeof len < len) return fail("rank 0 sent a malformed start message");
  json h = json::parse(bytes.substr(sizeof len, len), nullptr, false);
  if (h.is_discarded() || !h.is_object()) return fail("rank 0 sent a malformed start message");
  return std::make_pair(std::move(h), bytes.substr(sizeof len + len));
}

// ---- rank 0 ends with a line of its own when the launcher tears the job down -------------------
// When a rank dies, mpirun (and srun) name it and terminate the others with SIGTERM. Every
// completed epoch is already stored, so rank 0 only says where the run stands: the line is
// written by the handler with write(2), prepared after every stored epoch.

char g_lines[2][1024];
std::atomic<int> g_line{-1};

extern "C" void onTerminate(int) {
  const int i = g_line.load();
  if (i >= 0) {
    const ssize_t w = ::write(2, g_lines[i], std::strlen(g_lines[i]));
    (void)w;
    // The launcher forwards the rank's stderr; leave it a moment to read the line.
    const timespec pause{0, 100 * 1000 * 1000};
    nanosleep(&pause, nullptr);
  }
  _exit(1);
}

void prepareLine(const std::string& text) {
  const int next = g_line.load() == 0 ? 1 : 0;
  std::snprintf(g_lines[next], sizeof g_lines[next], "%s\n", text.c_str());
  g_line.store(next);
}

struct TerminateScope {
  struct sigaction previous {};
  TerminateScope() {
    struct sigaction sa {};
    sa.sa_handler = onTerminate;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, &previous);
  }
  ~TerminateScope() {
    sigaction(SIGTERM, &previous, nullptr);
    g_line.store(-1);
  }
};

std::string terminatedLine(const std::string& project, project::Id run, std::int64_t generation,
                           bool checkpointed) {
  return "error: the MPI launcher terminated the job (a rank ended or the job was cancelled; the "
         "launcher names it above); run " + std::to_string(run) +
         (checkpointed ? " keeps its checkpoint of generation " + std::to_string(generation)
                       : " has no checkpoint yet") +
         "; continue with: handeye evolve resume " + project + " " + std::to_string(run);
}

MpiOutcome rootPart(const MpiJob& job, cgpmpi::Transport& t, const RunController::ProgressFn& onProgress) {
  MpiOutcome o;
  const double startWait = std::max(600.0, job.timeoutSeconds);
  bool shared = false;
  auto abortOthers = [&] {
    if (!shared && !t.broken()) (void)t.broadcast(startMessage(json{{"go", false}}, ""), startWait, "the start message");
  };
  std::error_code ec;
  if (!std::filesystem::exists(job.project, ec)) {
    abortOthers();
    o.outcome = fail("project '" + job.project.string() +
                     "' does not exist on rank 0 (rank 0 opens the project; the other ranks need not see it)");
    o.lost = t.broken();
    return o;
  }
  RunController controller(job.project);
  RunController::Distribution d;
  d.transport = &t;
  d.share = [&](const cgp::EvolveParams& params, const cgp::Dataset& dataset,
                const std::string& checkpoint) -> Result<void> {
    shared = true;
    const json header{{"go", true}, {"params", json::parse(cgp::toJson(params))}, {"checkpoint", checkpoint}};
    HANDEYE_TRY(sent, t.broadcast(startMessage(header, cgpmpi::packDataset(dataset)), startWait,
                                  "the run's dataset"));
    return success();
  };
  d.lost = [&] { return t.broken(); };
  controller.distribute(d);
  TerminateScope terminate;
  auto progress = [&](const RunProgress& p) {
    prepareLine(terminatedLine(job.project.string(), p.runId, p.generation,
                               p.checkpoints > 0 || p.generation > 0));
    if (onProgress) onProgress(p);
  };
  o.outcome = job.resumeRun > 0 ? controller.resume(job.resumeRun, progress)
                                : controller.start(job.request, progress);
  abortOthers();
  o.lost = t.broken();
  return o;
}

MpiOutcome otherPart(const MpiJob& job, cgpmpi::Transport& t, int rank) {
  MpiOutcome o;
  o.rank = rank;
  const std::string self = "rank " + std::to_string(rank) + ": ";
  auto start = t.broadcast("", std::max(600.0, job.timeoutSeconds), "the run's dataset");
  if (!start.ok()) {
    o.outcome = fail(self + start.message());
    o.lost = true;
    return o;
  }
  auto message = readStart(*start);
  if (!message.ok()) {
    o.outcome = fail(self + message.message());
    return o;
  }
  const json& header = message->first;
  if (!header.value("go", false)) return o;  // rank 0 reports why
  auto dataset = cgpmpi::unpackDataset(message->second);
  if (!dataset.ok()) {
    o.outcome = fail(self + dataset.message());
    return o;
  }
  const std::string checkpoint = header.value("checkpoint", std::string());
  Result<std::unique_ptr<cgp::Evolution>> evo = fail("");
  if (checkpoint.empty()) {
    auto params = cgp::paramsFromJson(header.at("params").dump());
    if (!params.ok()) return o;  // rank 0 fails the same way and reports it
    evo = cgp::Evolution::create(*params, std::move(*dataset), &t);
  } else {
    evo = cgp::Evolution::resume(checkpoint, std::move(*dataset), &t);
  }
  if (!evo.ok()) return o;  // the same params and data fail the same way on rank 0
  auto summary = (*evo)->run(nullptr, nullptr);
  o.lost = t.broken();
  o.notified = t.notified();
  if (!summary.ok()) {
    // A lost rank 0 only this rank can report; an engine error rank 0 reports itself.
    if (o.lost && !t.notified()) o.outcome = fail(self + summary.message());
    return o;
  }
  o.outcome = RunOutcome{};
  return o;
}

}  // namespace

bool mpiBuiltIn() { return true; }
int mpiLauncherRank() { return cgpmpi::launcherRank(); }

MpiOutcome runOverMpi(const MpiJob& job, const RunController::ProgressFn& onProgress) {
  MpiOutcome o;
  auto session = cgpmpi::Session::start();
  if (!session.ok()) {
    o.rank = std::max(0, cgpmpi::launcherRank());
    o.outcome = session.error();
    return o;
  }
  g_session = std::move(*session);
  const int rank = g_session->rank(), size = g_session->size();
  o.rank = rank;
  cgpmpi::Transport t(job.timeoutSeconds);

  // Every rank must run the same job with the same binary.
  const std::string hash = jobHash(job);
  auto hashes = t.allGather(hash, job.timeoutSeconds + 60.0, "the settings hash");
  if (!hashes.ok()) {
    o.outcome = fail(rank == 0 ? hashes.message() : "rank " + std::to_string(rank) + ": " + hashes.message());
    o.lost = true;
    return o;
  }
  for (int r = 1; r < size; ++r)
    if ((*hashes)[size_t(r)] != (*hashes)[0]) {
      // Every rank sees the mismatch; rank 0 says it.
      o.outcome = fail(rank != 0 ? std::string()
                                 : "rank " + std::to_string(r) + " of " + std::to_string(size) +
                                       " was started with other settings or another handeye "
                                       "build than rank 0 (settings hash " +
                                       (*hashes)[size_t(r)].substr(0, 12) + " against " +
                                       (*hashes)[0].substr(0, 12) +
                                       "); start every rank with the same command line and binary");
      return o;
    }
  if (job.resumeRun == 0 && size > job.request.params.islands) {
    o.outcome = fail(rank != 0 ? std::string()
                               : std::to_string(size) + " ranks but only " +
                                     std::to_string(job.request.params.islands) +
                                     " islands; start at most " +
                                     std::to_string(job.request.params.islands) +
                                     " ranks or raise --islands (every rank evolves at least one island)");
    return o;
  }
  return rank == 0 ? rootPart(job, t, onProgress) : otherPart(job, t, rank);
}

void endMpi(bool lost, bool notified, int code) {
  if (!g_session) return;
  // Rank 0 stores the run's state, prints and aborts the job; until then this rank waits.
  if (lost && notified) std::this_thread::sleep_for(std::chrono::seconds(60));
  if (lost) g_session->abort(code == 0 ? 1 : code);
  g_session.reset();
}

#endif

}  // namespace handeye::evolution
