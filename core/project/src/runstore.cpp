// RunStore: the evolution runs' tables (schema v2), moved out of Project so that each domain's
// tables have their own store (DESIGN.md "The project database").

#include <handeye/project/project.h>
#include <handeye/project/runstore.h>

#include "schema.h"
#include "statement.h"

#include <sqlite3.h>

#include <string>

namespace handeye::project {

using detail::Statement;

namespace detail {
namespace {

#define HANDEYE_NOW "(strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))"

// v2: evolution runs. The runs row is the only run row ever updated (status, result, updated);
// generations, bests and checkpoints are insert-only.
const char* const kV2 = R"sql(
CREATE TABLE runs (
  id              INTEGER PRIMARY KEY,
  status          TEXT    NOT NULL
                  CHECK (status IN ('running', 'paused', 'stopped', 'finished', 'failed')),
  seed            INTEGER NOT NULL,  -- the uint64 seed's bit pattern as int64
  class_name      TEXT    NOT NULL,
  engine_version  TEXT    NOT NULL,
  settings        TEXT    NOT NULL DEFAULT '{}',
  dataset         TEXT    NOT NULL DEFAULT '{}',
  result          TEXT    NOT NULL DEFAULT '',
  created         TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  updated         TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(
);

CREATE TABLE run_generations (
  id            INTEGER PRIMARY KEY,
  run_id        INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  island        INTEGER NOT NULL,
  generation    INTEGER NOT NULL,
  evaluations   INTEGER NOT NULL,
  best_fitness  REAL    NOT NULL,
  mean_fitness  REAL    NOT NULL,
  seconds       REAL    NOT NULL
);
CREATE INDEX run_generations_by_run ON run_generations (run_id, id);

CREATE TABLE run_bests (
  id              INTEGER PRIMARY KEY,
  run_id          INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  generation      INTEGER NOT NULL,
  evaluations     INTEGER NOT NULL,
  island          INTEGER NOT NULL,
  seconds         REAL    NOT NULL,
  train_fitness   REAL    NOT NULL,
  train_mcc       REAL    NOT NULL,
  train_iou       REAL    NOT NULL,
  validation_mcc  REAL    NOT NULL,
  validation_iou  REAL    NOT NULL,
  genome          TEXT    NOT NULL
);
CREATE INDEX run_bests_by_run ON run_bests (run_id, id);

CREATE TABLE run_checkpoints (
  id           INTEGER PRIMARY KEY,
  run_id       INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  generation   INTEGER NOT NULL,
  evaluations  INTEGER NOT NULL,
  created      TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  state        TEXT    NOT NULL
);
CREATE INDEX run_checkpoints_by_run ON run_checkpoints (run_id, id);

CREATE TRIGGER run_generations_are_append_only BEFORE UPDATE ON run_generations
  BEGIN SELECT RAISE(ABORT, 'run statistics are never rewritten'); END;
CREATE TRIGGER run_bests_are_append_only BEFORE UPDATE ON run_bests
  BEGIN SELECT RAISE(ABORT, 'run bests are never rewritten'); END;
CREATE TRIGGER run_checkpoints_are_append_only BEFORE UPDATE ON run_checkpoints
  BEGIN SELECT RAISE(ABORT, 'run checkpoints are never rewritten'); END;
)sql";

#undef HANDEYE_NOW

}  // namespace

// v3: offspring skipped unchanged, per island and generation (never counted as evaluations).
constexpr const char* kV3 = R"sql(
ALTER TABLE run_generations ADD COLUMN skipped INTEGER NOT NULL DEFAULT 0;
)sql";

const char* runStoreMigration(int version) {
  switch (version) {
    case 2: return kV2;
    case 3: return kV3;
    default: return nullptr;
  }
}

}  // namespace detail

namespace {

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

bool validStatus(const std::string& s) {
  return s == "running" || s == "paused" || s == "stopped" || s == "finished" || s == "failed";
}

constexpr const char* kRunColumns =
    "SELECT id, status, seed, class_name, engine_version, settings, dataset, result, created, "
    "updated FROM runs ";

RunRecord readRun(const Statement& s) {
  RunRecord r;
  r.id = s.int64(0);
  r.status = s.text(1);
  r.seed = static_cast<std::uint64_t>(s.int64(2));
  r.className = s.text(3);
  r.engineVersion = s.text(4);
  r.settingsJson = s.text(5);
  r.datasetJson = s.text(6);
  r.resultJson = s.text(7);
  r.created = s.text(8);
  r.updated = s.text(9);
  return r;
}

Result<void> requireRun(sqlite3* db, Id id) {
  HANDEYE_TRY(s, Statement::prepare(db, "SELECT 1 FROM runs WHERE id = ?1",
                                     "cannot read run " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("run " + std::to_string(id) + " does not exist");
  return success();
}

}  // namespace

sqlite3* RunStore::db() const { return m_project.handle(); }

Result<void> RunStore::requireWritable(const std::string& action) const {
  if (m_project.readOnly())
    return fail(action + ": project " + quoted(m_project.path()) + " is open read-only");
  return success();
}

Result<void> RunStore::requireRuns(const std::string& action) const {
  const int version = m_project.schemaVersion();
  if (version < 2)
    return fail(action + ": project " + quoted(m_project.path()) + " has schema version " +
                std::to_string(version) + " without run tables; open it writable to upgrade it");
  return success();
}

Result<Id> RunStore::createRun(const RunRecord& run) {
  const std::string action = "cannot create a run";
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(v2, requireRuns(action));
  const std::string status = run.status.empty() ? "running" : run.status;
  if (!validStatus(status))
    return fail(action + ": unknown status '" + status +
                "' (expected running, paused, stopped, finished or failed)");
  Id id = 0;
  HANDEYE_TRY(written, m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(
                       db(),
                       "INSERT INTO runs (status, seed, class_name, engine_version, settings, "
                       "dataset, result) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) RETURNING id",
                       action));
    s->bind(1, status).bind(2, static_cast<std::int64_t>(run.seed)).bind(3, run.className);
    s->bind(4, run.engineVersion).bind(5, run.settingsJson).bind(6, run.datasetJson);
    s->bind(7, run.resultJson);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<void> RunStore::setRunStatus(Id run, const std::string& status, const std::string& resultJson) {
  const std::string action = "cannot set the status of run " + std::to_string(run);
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(v2, requireRuns(action));
  if (!validStatus(status))
    return fail(action + ": unknown status '" + status +
                "' (expected running, paused, stopped, finished or failed)");
  return m_project.transaction([&]() -> Result<void> {
    // The only UPDATE of the run tables: an empty resultJson keeps the stored result.
    HANDEYE_TRY(s, Statement::prepare(
                       db(),
                       "UPDATE runs SET status = ?1, result = CASE WHEN ?2 = '' THEN result ELSE "
                       "?2 END, updated = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?3",
                       action));
    s->bind(1, status).bind(2, resultJson).bind(3, run);
    HANDEYE_TRY(done, s->run());
    if (sqlite3_changes(db()) == 0) return fail("run " + std::to_string(run) + " does not exist");
    return success();
  });
}

Result<std::vector<RunRecord>> RunStore::runs() {
  HANDEYE_TRY(v2, requireRuns("cannot list runs"));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kRunColumns) + "ORDER BY id",
                                     "cannot list runs"));
  std::vector<RunRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readRun(*s));
  }
  return out;
}

Result<RunRecord> RunStore::run(Id id) {
  const std::string action = "cannot read run " + std::to_string(id);
  HANDEYE_TRY(v2, requireRuns(action));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kRunColumns) + "WHERE id = ?1", action));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("run " + std::to_string(id) + " does not exist");
  return readRun(*s);
}

Result<void> RunStore::writeEpoch(Id run, const EpochWrite& epoch) {
  const std::string action = "cannot store an epoch of run " + std::to_string(run);
  HANDEYE_TRY(writable, requireWritable(action));
  HANDEYE_TRY(v2, requireRuns(action));
  return m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(exists, requireRun(db(), run));
    if (!epoch.stats.empty()) {
      HANDEYE_TRY(s, Statement::prepare(
                         db(),
                         "INSERT INTO run_generations (run_id, island, generation, evaluations, "
                         "best_fitness, mean_fitness, seconds, skipped) "
                         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                         action));
      for (const GenerationStat& g : epoch.stats) {
        s->reset();
        s->bind(1, run).bind(2, g.island).bind(3, g.generation).bind(4, g.evaluations);
        s->bind(5, g.bestFitness).bind(6, g.meanFitness).bind(7, g.seconds).bind(8, g.skipped);
        HANDEYE_TRY(done, s->run());
      }
    }
    if (!epoch.bests.empty()) {
      HANDEYE_TRY(s, Statement::prepare(
                         db(),
                         "INSERT INTO run_bests (run_id, generation, evaluations, island, seconds, "
                         "train_fitness, train_mcc, train_iou, validation_mcc, validation_iou, "
                         "genome) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
                         action));
      for (const BestRecord& b : epoch.bests) {
        s->reset();
        s->bind(1, run).bind(2, b.generation).bind(3, b.evaluations).bind(4, b.island);
        s->bind(5, b.seconds).bind(6, b.trainFitness).bind(7, b.trainMcc).bind(8, b.trainIou);
        s->bind(9, b.validationMcc).bind(10, b.validationIou).bind(11, b.genomeJson);
        HANDEYE_TRY(done, s->run());
      }
    }
    if (epoch.checkpoint) {
      const Checkpoint& c = *epoch.checkpoint;
      HANDEYE_TRY(s, Statement::prepare(db(),
                                        "INSERT INTO run_checkpoints (run_id, generation, "
                                        "evaluations, state) VALUES (?1, ?2, ?3, ?4)",
                                        action));
      s->bind(1, run).bind(2, c.generation).bind(3, c.evaluations).bind(4, c.stateJson);
      HANDEYE_TRY(done, s->run());
    }
    return success();
  });
}

Result<std::vector<GenerationStat>> RunStore::generationStats(Id run, std::int64_t afterRowId) {
  const std::string action = "cannot read the statistics of run " + std::to_string(run);
  HANDEYE_TRY(v2, requireRuns(action));
  HANDEYE_TRY(exists, requireRun(db(), run));
  // A version-2 file opened read-only has no skipped column: it reads as 0 there.
  const std::string sql = std::string("SELECT id, island, generation, evaluations, best_fitness, "
                                      "mean_fitness, seconds, ") +
                          (m_project.schemaVersion() >= 3 ? "skipped" : "0") +
                          " FROM run_generations WHERE run_id = ?1 AND id > ?2 ORDER BY id";
  HANDEYE_TRY(s, Statement::prepare(db(), sql.c_str(), action));
  s->bind(1, run).bind(2, afterRowId);
  std::vector<GenerationStat> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    GenerationStat g;
    g.rowId = s->int64(0);
    g.island = s->int32(1);
    g.generation = s->int64(2);
    g.evaluations = s->int64(3);
    g.bestFitness = s->real(4);
    g.meanFitness = s->real(5);
    g.seconds = s->real(6);
    g.skipped = s->int64(7);
    out.push_back(g);
  }
  return out;
}

Result<std::vector<BestRecord>> RunStore::bests(Id run, std::int64_t afterRowId) {
  const std::string action = "cannot read the bests of run " + std::to_string(run);
  HANDEYE_TRY(v2, requireRuns(action));
  HANDEYE_TRY(exists, requireRun(db(), run));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                    "SELECT id, generation, evaluations, island, seconds, "
                                    "train_fitness, train_mcc, train_iou, validation_mcc, "
                                    "validation_iou, genome FROM run_bests WHERE run_id = ?1 AND "
                                    "id > ?2 ORDER BY id",
                                    action));
  s->bind(1, run).bind(2, afterRowId);
  std::vector<BestRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    BestRecord b;
    b.rowId = s->int64(0);
    b.generation = s->int64(1);
    b.evaluations = s->int64(2);
    b.island = s->int32(3);
    b.seconds = s->real(4);
    b.trainFitness = s->real(5);
    b.trainMcc = s->real(6);
    b.trainIou = s->real(7);
    b.validationMcc = s->real(8);
    b.validationIou = s->real(9);
    b.genomeJson = s->text(10);
    out.push_back(std::move(b));
  }
  return out;
}

Result<std::optional<Checkpoint>> RunStore::latestCheckpoint(Id run) {
  const std::string action = "cannot read the checkpoint of run " + std::to_string(run);
  HANDEYE_TRY(v2, requireRuns(action));
  HANDEYE_TRY(exists, requireRun(db(), run));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                    "SELECT id, generation, evaluations, state, created FROM "
                                    "run_checkpoints WHERE run_id = ?1 ORDER BY id DESC LIMIT 1",
                                    action));
  s->bind(1, run);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<Checkpoint>();
  Checkpoint c;
  c.rowId = s->int64(0);
  c.generation = s->int64(1);
  c.evaluations = s->int64(2);
  c.stateJson = s->text(3);
  c.created = s->text(4);
  return std::optional<Checkpoint>(std::move(c));
}


// ---- Project's forwarders ---------------------------------------------------------------------

Result<Id> Project::createRun(const RunRecord& run) { return runStore().createRun(run); }
Result<void> Project::setRunStatus(Id run, const std::string& status, const std::string& resultJson) {
  return runStore().setRunStatus(run, status, resultJson);
}
Result<std::vector<RunRecord>> Project::runs() { return runStore().runs(); }
Result<RunRecord> Project::run(Id id) { return runStore().run(id); }
Result<void> Project::writeEpoch(Id run, const EpochWrite& epoch) { return runStore().writeEpoch(run, epoch); }
Result<std::vector<GenerationStat>> Project::generationStats(Id run, std::int64_t afterRowId) {
  return runStore().generationStats(run, afterRowId);
}
Result<std::vector<BestRecord>> Project::bests(Id run, std::int64_t afterRowId) {
  return runStore().bests(run, afterRowId);
}
Result<std::optional<Checkpoint>> Project::latestCheckpoint(Id run) { return runStore().latestCheckpoint(run); }

}  // namespace handeye::project
