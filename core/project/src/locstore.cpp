// LocalizationStore: the localization tables (schema v4), in their own store like RunStore.
#include <handeye/project/locstore.h>
#include <handeye/project/project.h>

#include "schema.h"
#include "statement.h"

#include <sqlite3.h>

#include <string>

namespace handeye::project {

using detail::Statement;

namespace detail {
namespace {

#define HANDEYE_NOW "(strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))"

// v4: localization datasets, rows, models, evaluations. Rows, models and evaluations are
// insert-only; a dataset is written with all its rows in one transaction.
const char* const kV4 = R"sql(
CREATE TABLE loc_datasets (
  id            INTEGER PRIMARY KEY,
  name          TEXT    NOT NULL UNIQUE CHECK (length(trim(name)) > 0),
  kind          TEXT    NOT NULL CHECK (kind IN ('table', '3d')),
  source        TEXT    NOT NULL,
  image_width   INTEGER NOT NULL CHECK (image_width BETWEEN 1 AND 8192),
  image_height  INTEGER NOT NULL CHECK (image_height BETWEEN 1 AND 8192),
  meta          TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(meta)),
  created       TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(
);

CREATE TABLE loc_rows (
  id          INTEGER PRIMARY KEY,
  dataset_id  INTEGER NOT NULL REFERENCES loc_datasets (id) ON DELETE CASCADE,
  row_number  INTEGER NOT NULL CHECK (row_number >= 1),
  source      TEXT    NOT NULL,
  split       TEXT    NOT NULL DEFAULT '' CHECK (split IN ('', 'train', 'test', 'relative')),
  point       INTEGER NOT NULL DEFAULT -1,
  pose        INTEGER NOT NULL DEFAULT -1,
  flags       INTEGER NOT NULL DEFAULT 0,
  rejection   TEXT    NOT NULL DEFAULT '',
  v0 REAL, v1 REAL, v2 REAL, v3 REAL, v4 REAL, v5 REAL, v6 REAL, v7 REAL, v8 REAL, v9 REAL,
  v10 REAL, v11 REAL, v12 REAL,
  p0 REAL, p1 REAL, p2 REAL,
  truth       TEXT    NOT NULL DEFAULT '',
  UNIQUE (dataset_id, row_number)
);

CREATE TABLE loc_models (
  id          INTEGER PRIMARY KEY,
  dataset_id  INTEGER NOT NULL REFERENCES loc_datasets (id) ON DELETE CASCADE,
  kind        TEXT    NOT NULL CHECK (kind IN ('ann', 'ann3', 'gp')),
  seed        INTEGER NOT NULL,
  settings    TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(settings)),
  summary     TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(summary)),
  created     TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  model       TEXT    NOT NULL CHECK (json_valid(model))
);
CREATE INDEX loc_models_by_dataset ON loc_models (dataset_id, kind, id);

CREATE TABLE loc_evaluations (
  id          INTEGER PRIMARY KEY,
  dataset_id  INTEGER NOT NULL REFERENCES loc_datasets (id) ON DELETE CASCADE,
  result      TEXT    NOT NULL CHECK (json_valid(result)),
  created     TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  scatter     BLOB    NOT NULL  -- last: reading a column after a blob walks its overflow pages
);
CREATE INDEX loc_evaluations_by_dataset ON loc_evaluations (dataset_id, id);

CREATE TRIGGER loc_rows_are_append_only BEFORE UPDATE ON loc_rows
  BEGIN SELECT RAISE(ABORT, 'localization rows are never rewritten'); END;
CREATE TRIGGER loc_models_are_append_only BEFORE UPDATE ON loc_models
  BEGIN SELECT RAISE(ABORT, 'localization models are never rewritten'); END;
CREATE TRIGGER loc_evaluations_are_append_only BEFORE UPDATE ON loc_evaluations
  BEGIN SELECT RAISE(ABORT, 'localization evaluations are never rewritten'); END;
)sql";

#undef HANDEYE_NOW

}  // namespace

const char* locStoreMigration() { return kV4; }

}  // namespace detail

namespace {

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

constexpr const char* kDatasetColumns =
    "SELECT d.id, d.name, d.kind, d.source, d.image_width, d.image_height, d.meta, d.created, "
    "(SELECT count(*) FROM loc_rows r WHERE r.dataset_id = d.id), "
    "(SELECT count(*) FROM loc_rows r WHERE r.dataset_id = d.id AND r.rejection <> '') "
    "FROM loc_datasets d ";

LocDatasetRecord readDataset(const Statement& s) {
  LocDatasetRecord d;
  d.id = s.int64(0);
  d.name = s.text(1);
  d.kind = s.text(2);
  d.source = s.text(3);
  d.imageWidth = s.int32(4);
  d.imageHeight = s.int32(5);
  d.metaJson = s.text(6);
  d.created = s.text(7);
  d.rowCount = s.int32(8);
  d.rejectedCount = s.int32(9);
  return d;
}

constexpr const char* kModelColumns =
    "SELECT id, dataset_id, kind, seed, settings, summary, created, model FROM loc_models ";

LocModelRecord readModel(const Statement& s) {
  LocModelRecord m;
  m.id = s.int64(0);
  m.dataset = s.int64(1);
  m.kind = s.text(2);
  m.seed = static_cast<std::uint64_t>(s.int64(3));
  m.settingsJson = s.text(4);
  m.summaryJson = s.text(5);
  m.created = s.text(6);
  m.modelJson = s.text(7);
  return m;
}

}  // namespace

sqlite3* LocalizationStore::db() const { return m_project.handle(); }

bool LocalizationStore::hasTables() const { return m_project.schemaVersion() >= 4; }

Result<void> LocalizationStore::require(const std::string& action, bool write) const {
  if (write && m_project.readOnly())
    return fail(action + ": project " + quoted(m_project.path()) + " is open read-only");
  if (!hasTables())
    return fail(action + ": project " + quoted(m_project.path()) + " has schema version " +
                std::to_string(m_project.schemaVersion()) +
                " without localization tables; open it writable to upgrade it");
  return success();
}

Result<Id> LocalizationStore::createDataset(const LocDatasetRecord& d, const std::vector<LocRow>& rows) {
  const std::string action = "cannot store dataset '" + d.name + "'";
  HANDEYE_TRY(ok, require(action, true));
  Id id = 0;
  HANDEYE_TRY(written, m_project.transaction([&]() -> Result<void> {
    {
      HANDEYE_TRY(s, Statement::prepare(db(), "SELECT 1 FROM loc_datasets WHERE name = ?1", action));
      s->bind(1, d.name);
      HANDEYE_TRY(row, s->step());
      if (*row) return fail("dataset '" + d.name + "' already exists");
    }
    HANDEYE_TRY(s, Statement::prepare(db(),
                                      "INSERT INTO loc_datasets (name, kind, source, image_width, "
                                      "image_height, meta) VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING id",
                                      action));
    s->bind(1, d.name).bind(2, d.kind).bind(3, d.source).bind(4, d.imageWidth).bind(5, d.imageHeight);
    s->bind(6, d.metaJson.empty() ? std::string("{}") : d.metaJson);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    HANDEYE_TRY(end, s->run());
    HANDEYE_TRY(ins, Statement::prepare(
                         db(),
                         "INSERT INTO loc_rows (dataset_id, row_number, source, split, point, pose, "
                         "flags, rejection, v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11, v12, "
                         "p0, p1, p2, truth) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, "
                         "?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25)",
                         action));
    int number = 0;
    for (const LocRow& r : rows) {
      ins->reset();
      ++number;
      ins->bind(1, id).bind(2, r.rowNumber > 0 ? r.rowNumber : number);
      ins->bind(3, r.source.empty() ? d.source : r.source).bind(4, r.split).bind(5, r.point);
      ins->bind(6, r.pose).bind(7, std::int64_t(r.flags)).bind(8, r.rejection);
      for (int k = 0; k < 13; ++k) ins->bind(9 + k, r.v[k]);
      for (int k = 0; k < 3; ++k) ins->bind(22 + k, r.p[k]);
      ins->bind(25, r.truthJson);
      HANDEYE_TRY(done, ins->run());
    }
    return success();
  }));
  return id;
}

Result<std::vector<LocDatasetRecord>> LocalizationStore::datasets() {
  HANDEYE_TRY(ok, require("cannot list localization datasets", false));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kDatasetColumns) + "ORDER BY d.id",
                                    "cannot list localization datasets"));
  std::vector<LocDatasetRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readDataset(*s));
  }
  return out;
}

Result<LocDatasetRecord> LocalizationStore::dataset(const std::string& name) {
  HANDEYE_TRY(all, datasets());
  std::string have;
  for (const auto& d : *all) {
    if (d.name == name) return d;
    have += (have.empty() ? "" : ", ") + d.name;
  }
  return fail("no localization dataset '" + name + "' (" + (have.empty() ? "the project has none" : "have: " + have) + ")");
}

Result<LocDatasetRecord> LocalizationStore::latestDataset() {
  HANDEYE_TRY(all, datasets());
  if (all->empty())
    return fail("project " + quoted(m_project.path()) +
                " has no localization dataset; make one with `handeye locate simulate` or `locate import`");
  return all->back();
}

Result<std::vector<LocRow>> LocalizationStore::rows(Id dataset) {
  const std::string action = "cannot read the rows of dataset " + std::to_string(dataset);
  HANDEYE_TRY(ok, require(action, false));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                    "SELECT id, row_number, source, split, point, pose, flags, "
                                    "rejection, v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11, "
                                    "v12, p0, p1, p2, truth FROM loc_rows WHERE dataset_id = ?1 "
                                    "ORDER BY row_number",
                                    action));
  s->bind(1, dataset);
  std::vector<LocRow> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    LocRow r;
    r.id = s->int64(0);
    r.rowNumber = s->int32(1);
    r.source = s->text(2);
    r.split = s->text(3);
    r.point = s->int32(4);
    r.pose = s->int32(5);
    r.flags = std::uint32_t(s->int64(6));
    r.rejection = s->text(7);
    for (int k = 0; k < 13; ++k) r.v[k] = s->isNull(8 + k) ? 0.0 : s->real(8 + k);
    for (int k = 0; k < 3; ++k) r.p[k] = s->isNull(21 + k) ? 0.0 : s->real(21 + k);
    r.truthJson = s->text(24);
    out.push_back(std::move(r));
  }
  return out;
}

Result<Id> LocalizationStore::addModel(const LocModelRecord& m) {
  const std::string action = "cannot store a " + m.kind + " model";
  HANDEYE_TRY(ok, require(action, true));
  Id id = 0;
  HANDEYE_TRY(written, m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(db(),
                                      "INSERT INTO loc_models (dataset_id, kind, seed, settings, "
                                      "summary, model) VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING id",
                                      action));
    s->bind(1, m.dataset).bind(2, m.kind).bind(3, std::int64_t(m.seed)).bind(4, m.settingsJson);
    s->bind(5, m.summaryJson).bind(6, m.modelJson);
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::vector<LocModelRecord>> LocalizationStore::models(Id dataset) {
  HANDEYE_TRY(ok, require("cannot list localization models", false));
  HANDEYE_TRY(s, Statement::prepare(db(), std::string(kModelColumns) + "WHERE dataset_id = ?1 ORDER BY id",
                                    "cannot list localization models"));
  s->bind(1, dataset);
  std::vector<LocModelRecord> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readModel(*s));
  }
  return out;
}

Result<std::optional<LocModelRecord>> LocalizationStore::latestModel(Id dataset, const std::string& kind) {
  HANDEYE_TRY(ok, require("cannot read a localization model", false));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                    std::string(kModelColumns) +
                                        "WHERE dataset_id = ?1 AND kind = ?2 ORDER BY id DESC LIMIT 1",
                                    "cannot read a localization model"));
  s->bind(1, dataset).bind(2, kind);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<LocModelRecord>();
  return std::optional<LocModelRecord>(readModel(*s));
}

Result<Id> LocalizationStore::addEvaluation(const LocEvaluationRecord& e) {
  const std::string action = "cannot store an evaluation";
  HANDEYE_TRY(ok, require(action, true));
  Id id = 0;
  HANDEYE_TRY(written, m_project.transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(db(),
                                      "INSERT INTO loc_evaluations (dataset_id, result, scatter) "
                                      "VALUES (?1, ?2, ?3) RETURNING id",
                                      action));
    s->bind(1, e.dataset).bind(2, e.resultJson).bindBlob(3, e.scatterPng.data(), e.scatterPng.size());
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::optional<LocEvaluationRecord>> LocalizationStore::latestEvaluation(Id dataset) {
  HANDEYE_TRY(ok, require("cannot read an evaluation", false));
  HANDEYE_TRY(s, Statement::prepare(db(),
                                    "SELECT id, dataset_id, result, created, scatter FROM "
                                    "loc_evaluations WHERE dataset_id = ?1 ORDER BY id DESC LIMIT 1",
                                    "cannot read an evaluation"));
  s->bind(1, dataset);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<LocEvaluationRecord>();
  LocEvaluationRecord e;
  e.id = s->int64(0);
  e.dataset = s->int64(1);
  e.resultJson = s->text(2);
  e.created = s->text(3);
  e.scatterPng = s->blob(4);
  return std::optional<LocEvaluationRecord>(std::move(e));
}

}  // namespace handeye::project
