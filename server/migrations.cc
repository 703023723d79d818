#include "server/migrations.h"

#include <chrono>

namespace prism::server {
namespace {

Status EnsureVersionTable(Database& db) {
  return db.ExecScript(
      "CREATE TABLE IF NOT EXISTS schema_version ("
      "  version INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_at INTEGER NOT NULL)");
}

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

StatusOr<int> SchemaVersion(Database& db) {
  PRISM_RETURN_IF_ERROR(EnsureVersionTable(db));
  PRISM_ASSIGN_OR_RETURN(Statement q, db.Prepare("SELECT COALESCE(MAX(version), 0) FROM schema_version"));
  PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
  return row ? static_cast<int>(q.Int(0)) : 0;
}

StatusOr<int> ApplyMigrations(Database& db, const std::vector<Migration>& migrations) {
  PRISM_ASSIGN_OR_RETURN(int current, SchemaVersion(db));
  const int newest = migrations.empty() ? 0 : migrations.back().version;
  if (current > newest)
    return FailedPrecondition("database '" + db.path() + "' has schema version " + std::to_string(current) +
                              ", newer than this binary knows (" + std::to_string(newest) +
                              "); run a newer prism-server, or restore a backup made for this version");
  for (const Migration& m : migrations) {
    if (m.version <= current) continue;
    PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(db));
    // Another process may have migrated between our read and the write lock.
    PRISM_ASSIGN_OR_RETURN(int now_version, SchemaVersion(db));
    if (now_version >= m.version) continue;
    PRISM_RETURN_IF_ERROR(db.ExecScript(m.sql).WithContext("migration " + m.name));
    PRISM_ASSIGN_OR_RETURN(Statement ins,
                           db.Prepare("INSERT INTO schema_version (version, name, applied_at) VALUES (?1, ?2, ?3)"));
    ins.Bind(1, m.version).Bind(2, m.name).Bind(3, NowMs());
    PRISM_RETURN_IF_ERROR(ins.Run());
    PRISM_RETURN_IF_ERROR(tx->Commit());
    current = m.version;
  }
  return current;
}

}  // namespace prism::server
