#include "schema.h"

#include "statement.h"

#include <string>

namespace handeye::project::detail {
namespace {

#define HANDEYE_NOW "(strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))"

// v1: images, label classes, mask revisions, artefacts.
// Saved content is append-only: a mask revision and an image's pixels are never rewritten
// (triggers enforce it); only an image's role and a class's name / colour change in place.
const char* const kV1 = R"sql(
CREATE TABLE images (
  id        INTEGER PRIMARY KEY,
  name      TEXT    NOT NULL UNIQUE CHECK (length(name) > 0),
  hash      TEXT    NOT NULL UNIQUE CHECK (length(hash) = 64),
  width     INTEGER NOT NULL CHECK (width BETWEEN 1 AND 8192),
  height    INTEGER NOT NULL CHECK (height BETWEEN 1 AND 8192),
  channels  INTEGER NOT NULL CHECK (channels IN (1, 3)),
  role      TEXT    NOT NULL DEFAULT 'train' CHECK (role IN ('train', 'validation', 'unused')),
  created   TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  png       BLOB    NOT NULL  -- last: reading a column after a blob walks its overflow pages
);
CREATE TRIGGER images_pixels_are_immutable
  BEFORE UPDATE OF name, hash, width, height, channels, png ON images
  BEGIN SELECT RAISE(ABORT, 'stored image pixels are never rewritten'); END;

CREATE TABLE label_classes (
  id        INTEGER PRIMARY KEY,
  name      TEXT    NOT NULL UNIQUE CHECK (length(trim(name)) > 0),
  color     TEXT    NOT NULL DEFAULT '#ff0000',
  created   TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(
);

CREATE TABLE masks (
  id          INTEGER PRIMARY KEY,
  image_id    INTEGER NOT NULL REFERENCES images (id),
  class_id    INTEGER NOT NULL REFERENCES label_classes (id) ON DELETE CASCADE,
  revision    INTEGER NOT NULL CHECK (revision >= 1),
  foreground  INTEGER NOT NULL CHECK (foreground >= 0),
  note        TEXT    NOT NULL DEFAULT '',
  created     TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  png         BLOB    NOT NULL,  -- 1-bit greyscale PNG, decodes to 0/255
  UNIQUE (image_id, class_id, revision)
);
-- maskCountOfClass, latestMasks and the cascade of deleteClass look masks up by class.
CREATE INDEX masks_by_class ON masks (class_id, image_id, revision);
CREATE TRIGGER masks_are_append_only
  BEFORE UPDATE ON masks
  BEGIN SELECT RAISE(ABORT, 'mask revisions are never rewritten'); END;

CREATE TABLE artefacts (
  id        INTEGER PRIMARY KEY,
  kind      TEXT    NOT NULL CHECK (length(kind) > 0),
  name      TEXT    NOT NULL CHECK (length(name) > 0),
  meta      TEXT    NOT NULL DEFAULT '{}' CHECK (json_valid(meta)),
  created   TEXT    NOT NULL DEFAULT )sql" HANDEYE_NOW R"sql(,
  data      BLOB    NOT NULL
);
CREATE INDEX artefacts_by_kind ON artefacts (kind, id);
)sql";

#undef HANDEYE_NOW

Result<int> userVersion(sqlite3* db) {
  HANDEYE_TRY(stmt, Statement::prepare(db, "PRAGMA user_version", "cannot read the schema version"));
  HANDEYE_TRY(row, stmt->step());
  if (!*row) return fail("cannot read the schema version: no row");
  return stmt->int32(0);
}

}  // namespace

const char* migrationSql(int version) {
  switch (version) {
    case 1: return kV1;
    case 2:
    case 3: return runStoreMigration(version);
    case 4: return locStoreMigration();
    case 5: return meshStoreMigration();
    default: return nullptr;
  }
}

Result<void> migrate(sqlite3* db, int target) {
  HANDEYE_TRY(current, userVersion(db));
  for (int version = *current + 1; version <= target; ++version) {
    const char* sql = migrationSql(version);
    if (!sql) return fail("no migration to schema version " + std::to_string(version));
    const std::string context = "cannot migrate to schema version " + std::to_string(version);
    // IMMEDIATE: take the write lock first so that two processes opening the same old file
    // do not both start the same step; the loser re-reads the version after the lock.
    HANDEYE_TRY(begun, exec(db, "BEGIN IMMEDIATE", context));
    auto step = [&]() -> Result<void> {
      HANDEYE_TRY(now, userVersion(db));
      if (*now >= version) return success();  // another connection migrated meanwhile
      HANDEYE_TRY(ddl, exec(db, sql, context));
      const std::string bump = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                               "; PRAGMA user_version = " + std::to_string(version);
      HANDEYE_TRY(bumped, exec(db, bump.c_str(), context));
      return success();
    };
    Result<void> done = step();
    if (!done.ok()) {
      sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
      return done;
    }
    Result<void> committed = exec(db, "COMMIT", context);
    if (!committed.ok()) {
      sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
      return committed;
    }
  }
  return success();
}

}  // namespace handeye::project::detail
