// Schema migrations: numbered SQL files in migrations/ (0001_init.sql, ...),
// embedded into the binary at build time and applied in order at start-up.
//
// The table schema_version records each applied version (one row per file).
// Each migration runs in its own BEGIN IMMEDIATE transaction with its version
// row, so a crash mid-migration leaves the previous version intact. A database
// whose version is newer than the newest embedded migration is refused: an old
// binary must never write to a schema it does not know.
#pragma once

#include <string>
#include <vector>

#include "server/sqlite_db.h"

namespace prism::server {

struct Migration {
  int version = 0;   // the file name's number: 0001_init.sql -> 1
  std::string name;  // the file name
  std::string sql;
};

// The migrations/ files compiled into this binary, in version order.
const std::vector<Migration>& EmbeddedMigrations();

// The highest applied version (0 for a fresh database).
StatusOr<int> SchemaVersion(Database& db);

// Brings `db` to the newest version in `migrations` (sorted by version, no gaps
// required). Returns the resulting version.
StatusOr<int> ApplyMigrations(Database& db, const std::vector<Migration>& migrations);

}  // namespace prism::server
