// A small RAII layer over the SQLite C API: a connection, prepared statements
// with bound parameters, and BEGIN IMMEDIATE transactions. Errors are Status.
//
// Database::Open configures every connection the same way: WAL journal,
// busy_timeout, foreign keys on, synchronous=NORMAL (durable in WAL mode
// across process crashes). Not thread-safe: the caller serialises access.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "common/util/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace prism::server {

class Statement {
 public:
  Statement(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite. A bind error is reported by the next Step().
  Statement& Bind(int index, int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<int64_t>(value)); }
  Statement& Bind(int index, double value);
  Statement& Bind(int index, std::string_view text);
  Statement& Bind(int index, const char* text) { return Bind(index, std::string_view(text)); }
  Statement& Bind(int index, const std::string& text) { return Bind(index, std::string_view(text)); }
  Statement& BindNull(int index);
  template <typename T>
  Statement& Bind(int index, const std::optional<T>& value) {
    return value ? Bind(index, *value) : BindNull(index);
  }

  // true: a row is available; false: the statement is done.
  StatusOr<bool> Step();
  // Steps until done (for statements that return no rows, or whose rows don't matter).
  Status Run();
  // Makes the statement runnable again with new bindings (for loops of inserts).
  void Reset();

  bool IsNull(int column) const;
  int64_t Int(int column) const;
  double Double(int column) const;
  std::string Text(int column) const;
  std::optional<int64_t> OptInt(int column) const;
  std::optional<double> OptDouble(int column) const;
  std::optional<std::string> OptText(int column) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_;
  int bind_error_ = 0;
};

class Database {
 public:
  // Opens (creating if needed) the file at `path` and its parent directory.
  static StatusOr<std::unique_ptr<Database>> Open(const std::string& path, int busy_timeout_ms = 5000);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  StatusOr<Statement> Prepare(std::string_view sql);
  // Runs a parameterless SQL script (migrations, PRAGMAs). Never for user data.
  Status ExecScript(const std::string& sql);
  int64_t Changes() const;
  const std::string& path() const { return path_; }

 private:
  Database() = default;
  sqlite3* db_ = nullptr;
  std::string path_;
};

// BEGIN IMMEDIATE on construction (takes the write lock up front, so two
// writers never deadlock upgrading); ROLLBACK on destruction unless committed.
class Transaction {
 public:
  static StatusOr<std::unique_ptr<Transaction>> Begin(Database& db);
  ~Transaction();
  Status Commit();

 private:
  explicit Transaction(Database& db) : db_(db) {}
  Database& db_;
  bool done_ = false;
};

}  // namespace prism::server
