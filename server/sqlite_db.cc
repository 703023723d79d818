#include "server/sqlite_db.h"

#include <filesystem>

#include <sqlite3.h>

namespace prism::server {
namespace {

Status SqlError(sqlite3* db, int rc, std::string_view what) {
  const char* msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  const StatusCode code = (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) ? StatusCode::kUnavailable : StatusCode::kInternal;
  return Status(code, "sqlite: " + std::string(what) + ": " + msg);
}

}  // namespace

Statement::Statement(Statement&& o) noexcept : db_(o.db_), stmt_(o.stmt_), bind_error_(o.bind_error_) {
  o.stmt_ = nullptr;
}

Statement::~Statement() {
  if (stmt_) sqlite3_finalize(stmt_);
}

Statement& Statement::Bind(int index, int64_t value) {
  if (int rc = sqlite3_bind_int64(stmt_, index, value); rc != SQLITE_OK && !bind_error_) bind_error_ = rc;
  return *this;
}

Statement& Statement::Bind(int index, double value) {
  if (int rc = sqlite3_bind_double(stmt_, index, value); rc != SQLITE_OK && !bind_error_) bind_error_ = rc;
  return *this;
}

Statement& Statement::Bind(int index, std::string_view text) {
  if (int rc = sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
      rc != SQLITE_OK && !bind_error_)
    bind_error_ = rc;
  return *this;
}

Statement& Statement::BindNull(int index) {
  if (int rc = sqlite3_bind_null(stmt_, index); rc != SQLITE_OK && !bind_error_) bind_error_ = rc;
  return *this;
}

StatusOr<bool> Statement::Step() {
  if (bind_error_) return SqlError(db_, bind_error_, "bind");
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqlError(db_, rc, sqlite3_sql(stmt_));
}

Status Statement::Run() {
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool row, Step());
    if (!row) return Status::Ok();
  }
}

void Statement::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  bind_error_ = 0;
}

bool Statement::IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
int64_t Statement::Int(int c) const { return sqlite3_column_int64(stmt_, c); }
double Statement::Double(int c) const { return sqlite3_column_double(stmt_, c); }
std::string Statement::Text(int c) const {
  const unsigned char* p = sqlite3_column_text(stmt_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : std::string();
}
std::optional<int64_t> Statement::OptInt(int c) const {
  return IsNull(c) ? std::nullopt : std::optional<int64_t>(Int(c));
}
std::optional<double> Statement::OptDouble(int c) const {
  return IsNull(c) ? std::nullopt : std::optional<double>(Double(c));
}

std::optional<std::string> Statement::OptText(int c) const {
  return IsNull(c) ? std::nullopt : std::optional<std::string>(Text(c));
}

StatusOr<std::unique_ptr<Database>> Database::Open(const std::string& path, int busy_timeout_ms) {
  std::error_code ec;
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) return FailedPrecondition("cannot create directory '" + parent.string() + "' for the database: " + ec.message());
  std::unique_ptr<Database> db(new Database());
  db->path_ = path;
  const int rc = sqlite3_open_v2(path.c_str(), &db->db_,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) return SqlError(db->db_, rc, "open '" + path + "'");
  sqlite3_extended_result_codes(db->db_, 1);
  sqlite3_busy_timeout(db->db_, busy_timeout_ms);
  PRISM_RETURN_IF_ERROR(db->ExecScript("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;")
                            .WithContext("configuring '" + path + "'"));
  // journal_mode=WAL silently stays on the old mode for some filesystems; check.
  PRISM_ASSIGN_OR_RETURN(Statement q, db->Prepare("PRAGMA journal_mode"));
  PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
  if (!row || q.Text(0) != "wal")
    return FailedPrecondition("database '" + path + "' could not switch to WAL mode (journal_mode=" +
                              (row ? q.Text(0) : std::string("?")) + "); put it on a local filesystem");
  return db;
}

Database::~Database() {
  if (db_) sqlite3_close_v2(db_);
}

StatusOr<Statement> Database::Prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) return SqlError(db_, rc, "prepare: " + std::string(sql));
  return Statement(db_, stmt);
}

Status Database::ExecScript(const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    return Status(rc == SQLITE_BUSY ? StatusCode::kUnavailable : StatusCode::kInternal, "sqlite: " + msg);
  }
  return Status::Ok();
}

int64_t Database::Changes() const { return sqlite3_changes64(db_); }

StatusOr<std::unique_ptr<Transaction>> Transaction::Begin(Database& db) {
  PRISM_RETURN_IF_ERROR(db.ExecScript("BEGIN IMMEDIATE"));
  return std::unique_ptr<Transaction>(new Transaction(db));
}

Transaction::~Transaction() {
  if (!done_) (void)db_.ExecScript("ROLLBACK");
}

Status Transaction::Commit() {
  done_ = true;
  Status st = db_.ExecScript("COMMIT");
  if (!st.ok()) (void)db_.ExecScript("ROLLBACK");
  return st;
}

}  // namespace prism::server
