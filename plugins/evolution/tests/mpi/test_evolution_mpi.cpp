// `mpirun --oversubscribe -np N handeye evolve run --mpi` end to end (issue #12): the real
// binary under Open MPI on copies of the demo project. Over 1, 2 and 3 ranks the run must give
// the threaded run's --json object, stored statistics, new bests and checkpoint; bad input
// gets one specific error line and a non-zero exit with nothing stored; a rank that stops
// answering or is killed ends the run with its last checkpoint stored, and resume continues it
// to the threaded run's answer.
#include <handeye/demo/demo.h>
#include <handeye/project/project.h>

#include <handeye/testsupport/demoproject.h>
#include <handeye/testsupport/process.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <QCoreApplication>
#include <QProcess>
#include <QProcessEnvironment>

#include <filesystem>
#include <random>

namespace fs = std::filesystem;
using namespace handeye;
using nlohmann::json;

namespace {

using testsupport::copyDemo;
using testsupport::Output;
using testsupport::q;
using testsupport::TempDir;

Output start(const QString& program, const QStringList& args, const QProcessEnvironment& env = {}) {
  return testsupport::runProcess(program, args, 120000, env);
}

Output runHandeye(const QStringList& args) { return start(QStringLiteral(HANDEYE_BIN), args); }

/// mpirun --oversubscribe -np N handeye ARGS (also as the MPMD form when `args2` is given).
Output mpirun(int ranks, const QStringList& args, const QProcessEnvironment& env = {},
              const QStringList& args2 = {}) {
  QStringList a{"--oversubscribe"};
  for (const QString& k : env.keys()) a << "-x" << k;
  a << "-np" << QString::number(ranks) << QStringLiteral(HANDEYE_BIN) << args;
  if (!args2.isEmpty()) a << ":" << "-np" << "1" << QStringLiteral(HANDEYE_BIN) << args2;
  return start(QStringLiteral(HANDEYE_TEST_MPIEXEC), a, env);
}

QStringList runArgs(const fs::path& project, const QString& islands = "3") {
  return {"evolve", "run", q(project), "--class", "icub-fingertips", "--islands", islands, "--sync-interval", "10",
          "--nodes", "20", "--max-evaluations", "400", "--working-size", "80x60", "--threads",
          "1", "--seed", "3", "--json"};
}

// What a run stored, without wall-clock fields.
struct Stored {
  std::string status;
  json stats = json::array();
  std::vector<std::string> bests;
  std::int64_t checkpointGeneration = -1;
  json checkpoint;
  std::size_t runs = 0;
};
Stored stored(const fs::path& file) {
  Stored s;
  auto p = project::Project::open(file, true);
  EXPECT_TRUE(p.ok()) << p.message();
  if (!p.ok()) return s;
  auto runs = (*p)->runs();
  s.runs = runs->size();
  if (runs->empty()) return s;
  const project::Id id = runs->front().id;
  s.status = runs->front().status;
  const auto stats = (*p)->generationStats(id).value();
  for (const auto& g : stats)
    s.stats.push_back({g.island, g.generation, g.evaluations, g.bestFitness, g.meanFitness, g.skipped});
  const auto bests = (*p)->bests(id).value();
  for (const auto& b : bests) s.bests.push_back(b.genomeJson);
  auto cp = (*p)->latestCheckpoint(id).value();
  if (cp) {
    s.checkpointGeneration = cp->generation;
    s.checkpoint = json::parse(cp->stateJson);
    s.checkpoint.erase("seconds");
  }
  return s;
}

#define REQUIRE_MPI()                                                                          \
  if (!HANDEYE_TEST_MPI_BUILT) GTEST_SKIP() << "this build has no MPI support (no MPI C bindings found)"; \
  if (std::string(HANDEYE_TEST_MPIEXEC).empty()) GTEST_SKIP() << "mpirun / mpiexec was not found"

void expectSameRun(const json& a, const json& b, const std::string& what) {
  for (const char* k : {"status", "stopReason", "evaluations", "skipped", "generations",
                        "distinctParents", "train", "validation", "genome"})
    EXPECT_EQ(a[k], b[k]) << what << ": " << k;
}

}  // namespace

TEST(EvolveMpi, SameAnswerAsTheThreadedRunOnOneTwoAndThreeRanks) {
  REQUIRE_MPI();
  TempDir dir;
  const fs::path local = copyDemo(dir, "local.handeye");
  Output threaded = runHandeye(runArgs(local));
  ASSERT_EQ(threaded.exitCode, 0) << threaded.err;
  const json reference = json::parse(threaded.out);
  const Stored ref = stored(local);
  ASSERT_GE(ref.stats.size(), 3u * 10u * 2u);  // several epochs
  ASSERT_GE(ref.bests.size(), 2u);
  for (int ranks = 1; ranks <= 3; ++ranks) {
    const std::string what = std::to_string(ranks) + " ranks";
    const fs::path file = copyDemo(dir, "mpi" + std::to_string(ranks) + ".handeye");
    Output o = mpirun(ranks, runArgs(file) << "--mpi");
    ASSERT_EQ(o.exitCode, 0) << what << "\n" << o.err;
    // Rank 0 prints one JSON object; the other ranks print nothing on stdout.
    ASSERT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << what << "\n" << o.out;
    const json j = json::parse(o.out);
    expectSameRun(j, reference, what);
    // The same object as a threaded run's: the same keys.
    std::vector<std::string> ka, kb;
    for (auto it = j.begin(); it != j.end(); ++it) ka.push_back(it.key());
    for (auto it = reference.begin(); it != reference.end(); ++it) kb.push_back(it.key());
    EXPECT_EQ(ka, kb) << what;
    const Stored s = stored(file);
    EXPECT_EQ(s.status, "finished") << what;
    EXPECT_EQ(s.stats, ref.stats) << what;
    EXPECT_EQ(s.bests, ref.bests) << what;
    EXPECT_EQ(s.checkpointGeneration, ref.checkpointGeneration) << what;
    EXPECT_EQ(s.checkpoint, ref.checkpoint) << what;
  }
}

TEST(EvolveMpi, BadInputGetsOneClearLineAndANonZeroExit) {
  REQUIRE_MPI();
  TempDir dir;
  const fs::path file = copyDemo(dir, "bad.handeye");
  auto expectRefused = [&](const Output& o, const std::string& message, const std::string& what) {
    EXPECT_NE(o.exitCode, 0) << what;
    EXPECT_NE(o.exitCode, -3) << what << ": hung";
    EXPECT_NE(o.err.find("error: " + message), std::string::npos) << what << "\n" << o.err;
    // handeye's own lines: exactly one error line (mpirun adds its banner around it).
    std::size_t lines = 0;
    for (std::size_t at = o.err.find("error: "); at != std::string::npos; at = o.err.find("error: ", at + 1))
      ++lines;
    EXPECT_EQ(lines, 1u) << what << "\n" << o.err;
    // --json: rank 0's one error object; the other ranks print nothing on stdout.
    ASSERT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << what << "\n" << o.out;
    const json j = json::parse(o.out, nullptr, false);
    EXPECT_EQ(j.value("ok", true), false) << what;
    EXPECT_NE(j.value("error", std::string()).find(message), std::string::npos) << what;
    EXPECT_EQ(stored(file).runs, 0u) << what << ": something was stored";
  };
  expectRefused(runHandeye(runArgs(file) << "--mpi"),
                "--mpi needs an MPI launcher (mpirun -np N handeye evolve run --mpi ...", "no mpirun");
  expectRefused(mpirun(3, runArgs(file, "2") << "--mpi"),
                "3 ranks but only 2 islands; start at most 2 ranks or raise --islands", "too many ranks");
  QStringList other = runArgs(file) << "--mpi";
  other[other.indexOf("--seed") + 1] = "4";
  expectRefused(mpirun(1, runArgs(file) << "--mpi", {}, other),
                "rank 1 of 2 was started with other settings or another handeye build than rank 0",
                "different settings");
  expectRefused(mpirun(2, runArgs(dir.path() / "elsewhere.handeye") << "--mpi"),
                "project '" + (dir.path() / "elsewhere.handeye").string() +
                    "' does not exist on rank 0 (rank 0 opens the project; the other ranks need not see it)",
                "project not on rank 0");
  // Refused by the engine on rank 0 before the dataset goes out.
  expectRefused(mpirun(2, runArgs(file) << "--mpi" << "--functions" << "frobnicate"),
                "unknown function 'frobnicate'", "unknown function");
  expectRefused(mpirun(2, runArgs(file) << "--mpi" << "--mpi-timeout" << "-1"),
                "--mpi-timeout '-1' is not a positive number of seconds", "bad timeout");
}

// The threaded run of runArgs() as the reference, then the same run over 3 ranks on another
// copy of the demo project, one of which HANDEYE_TEST_MPI_LOSE makes stop answering.
class LostRank : public ::testing::Test {
 protected:
  void SetUp() override {
    REQUIRE_MPI();
    local = copyDemo(dir, "local.handeye");
    threaded = runHandeye(runArgs(local));
    ASSERT_EQ(threaded.exitCode, 0) << threaded.err;
  }
  Output runLosing(const std::string& name, const QString& lose, const QStringList& extra = {}) {
    file = copyDemo(dir, name);
    QProcessEnvironment env;
    env.insert("HANDEYE_TEST_MPI_LOSE", lose);
    return mpirun(3, runArgs(file) << "--mpi" << extra, env);
  }
  TempDir dir;
  fs::path local, file;
  Output threaded;
};

TEST_F(LostRank, AStalledRankStopsTheRunAtItsCheckpointAndResumeFinishesIt) {
  // Rank 1 freezes before generation 30's exchange.
  Output o = runLosing("stalled.handeye", "1@30:hang", {"--mpi-timeout", "1"});
  EXPECT_NE(o.exitCode, 0);
  EXPECT_NE(o.exitCode, -3) << "hung";
  EXPECT_NE(o.err.find("error: run 1 stopped: rank 1 of 3 sent nothing for "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("its checkpoint of generation 20 is stored; continue with: handeye evolve resume"),
            std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;  // rank 0's error object
  EXPECT_EQ(json::parse(o.out, nullptr, false).value("ok", true), false) << o.out;
  const Stored s = stored(file);
  EXPECT_EQ(s.status, "paused");
  EXPECT_EQ(s.checkpointGeneration, 20);

  // Resumed on another number of ranks, it ends as the threaded run did.
  Output resumed = mpirun(2, {"evolve", "resume", q(file), "1", "--json", "--mpi"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  expectSameRun(json::parse(resumed.out), json::parse(threaded.out), "resumed");
  EXPECT_EQ(stored(file).stats, stored(local).stats);
  EXPECT_EQ(stored(file).bests, stored(local).bests);
}

TEST_F(LostRank, AKilledRankEndsTheJobWithItsCheckpointStoredAndResumeFinishesIt) {
  Output o = runLosing("killed.handeye", "2@30:kill");  // SIGKILL before generation 30's exchange
  EXPECT_NE(o.exitCode, 0);
  EXPECT_NE(o.exitCode, -3) << "hung";
  // The launcher ends the job at once and names the rank; rank 0 said at the start how to
  // continue.
  EXPECT_NE(o.err.find("process rank 2"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("run 1 over 3 ranks (islands 0 on rank 0, 1 on rank 1, 2 on rank 2); if the job "
                       "ends early, continue with: handeye evolve resume " + file.string() + " 1"),
            std::string::npos) << o.err;
  EXPECT_EQ(o.out, "");
  const Stored s = stored(file);
  EXPECT_EQ(s.status, "running");  // interrupted: resumable
  EXPECT_EQ(s.checkpointGeneration, 20);

  Output resumed = runHandeye({"evolve", "resume", q(file), "1", "--json"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  expectSameRun(json::parse(resumed.out), json::parse(threaded.out), "resumed");
  EXPECT_EQ(stored(file).stats, stored(local).stats);
}

TEST(EvolveMpi, WithoutMpiSupportTheOptionSaysSo) {
  if (HANDEYE_TEST_MPI_BUILT) GTEST_SKIP() << "this build has MPI support (tested above)";
  TempDir dir;
  const fs::path file = copyDemo(dir, "nompi.handeye");
  Output o = runHandeye(runArgs(file) << "--mpi");
  EXPECT_EQ(o.exitCode, 1);
  EXPECT_NE(o.err.find("error: --mpi: this handeye was built without MPI support"), std::string::npos) << o.err;
}

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
