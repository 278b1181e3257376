#include "mpirun.h"

#include <handeye/cgp/evolution.h>

#if HANDEYE_HAVE_MPI
#include <handeye/cgpmpi/transport.h>
#endif

#include <nlohmann/json.hpp>

#include <dlfcn.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace handeye::evolution {

#if !HANDEYE_HAVE_MPI

bool mpiBuiltIn() { return false; }
int mpiLauncherRank() { return -1; }
MpiOutcome runOverMpi(const MpiJob&, const RunController::ProgressFn&,
                      const std::function<void(const std::string&)>&) {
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

/// "islands 0-2 on rank 0, 3-5 on rank 1, 6-7 on rank 2".
std::string islandMap(int ranks, int islands) {
  std::string out = "islands ";
  // (appended piece by piece: GCC 12 warns falsely on "-" + std::to_string(), -Wrestrict)
  for (int r = 0; r < ranks; ++r) {
    const auto [first, last] = cgp::islandsOf(r, ranks, islands);
    if (r > 0) out.append(", ");
    out.append(std::to_string(first));
    if (last - first > 1) out.append("-").append(std::to_string(last - 1));
    out.append(" on rank ").append(std::to_string(r));
  }
  return out;
}

MpiOutcome rootPart(const MpiJob& job, cgpmpi::Transport& t, const RunController::ProgressFn& onProgress,
                    const std::function<void(const std::string&)>& note) {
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
  int islands = job.request.params.islands;  // a resumed run's come with its settings
  d.share = [&](const cgp::EvolveParams& params, const cgp::Dataset& dataset,
                const std::string& checkpoint) -> Result<void> {
    shared = true;
    islands = params.islands;
    const json header{{"go", true}, {"params", json::parse(cgp::toJson(params))}, {"checkpoint", checkpoint}};
    HANDEYE_TRY(sent, t.broadcast(startMessage(header, cgpmpi::packDataset(dataset)), startWait,
                                  "the run's dataset"));
    return success();
  };
  d.lost = [&] { return t.broken(); };
  controller.distribute(d);
  // When a rank dies the launcher names it and ends the job at once (rank 0 included): the
  // line that tells how to continue is printed first. Every completed epoch is stored.
  bool noted = false;
  auto progress = [&](const RunProgress& p) {
    if (!noted && note) {
      noted = true;
      note("run " + std::to_string(p.runId) + " over " + std::to_string(t.size()) + " ranks (" +
           islandMap(t.size(), islands) + "); if the job ends early, continue with: handeye evolve resume " +
           job.project.string() + " " + std::to_string(p.runId));
    }
    if (onProgress) onProgress(p);
  };
  o.outcome = job.resumeRun > 0 ? controller.resume(job.resumeRun, progress)
                                : controller.start(job.request, progress);
  abortOthers();
  o.lost = t.broken();
  // Failed after the others got the dataset but before the run started (e.g. the run record
  // could not be written): they wait for the first epoch's islands, so the job is ended.
  if (!o.outcome.ok() && shared && !noted) o.lost = true;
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

MpiOutcome runOverMpi(const MpiJob& job, const RunController::ProgressFn& onProgress,
                      const std::function<void(const std::string&)>& note) {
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
  return rank == 0 ? rootPart(job, t, onProgress, note) : otherPart(job, t, rank);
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
