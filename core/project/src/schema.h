#pragma once
// The handeye schema and its forward-only migrations, private to core/project (and its tests,
// which build old-version files from these steps).

#include <handeye/common/result.h>

#include <sqlite3.h>

#include <cstdint>

namespace handeye::project::detail {

/// PRAGMA application_id of every handeye project: "HEYE" in ASCII.
inline constexpr std::int32_t kApplicationId = 0x48455945;

/// The SQL that takes a file from schema version `version - 1` to `version` (1-based), without
/// the user_version bump; nullptr for an unknown version.
const char* migrationSql(int version);

/// The steps to schema versions 2 (the run tables of RunStore) and 3 (their skipped counts),
/// defined in runstore.cpp; nullptr for another version.
const char* runStoreMigration(int version);

/// The step to schema version 5: the mesh tables of MeshStore (defined in meshstore.cpp).
const char* meshStoreMigration();

/// The step to schema version 4: the localization tables of LocalizationStore (locstore.cpp).
const char* locStoreMigration();

/// Migrates db from its user_version up to `target`, one transaction per step (each step also
/// sets application_id and user_version inside its transaction).
Result<void> migrate(sqlite3* db, int target);

}  // namespace handeye::project::detail
