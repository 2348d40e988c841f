// A small RAII wrapper over SQLite's C API (Debian's libsqlite3): a connection, prepared
// statements with bound parameters, and a transaction guard. No SQL is ever built from values:
// every value goes through sqlite3_bind_*. Errors are thrown as SqliteError with SQLite's
// message, its extended result code and, for I/O failures, the OS error (e.g. "File too large").
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace quadlab::sql {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(std::string what, int code) : std::runtime_error(std::move(what)), code_(code) {}
  /// The extended result code (SQLITE_BUSY, SQLITE_FULL, SQLITE_IOERR_WRITE, ...).
  int code() const { return code_; }
  /// The primary result code (code() & 0xff).
  int primary() const { return code_ & 0xff; }

 private:
  int code_;
};

class Stmt;

class Db {
 public:
  /// Opens (flags: SQLITE_OPEN_*; SQLITE_OPEN_FULLMUTEX is always added). Throws on failure.
  Db(const std::string& path, int flags);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  /// Runs SQL text without parameters (schema statements, PRAGMAs, BEGIN/COMMIT).
  void Exec(const char* sql);
  Stmt Prepare(std::string_view sql);
  /// The first column of the first row of a parameterless query, as text ("" if no row).
  std::string QueryText(const char* sql);
  std::int64_t QueryInt(const char* sql);
  std::int64_t Changes() const;
  void BusyTimeout(int ms);
  sqlite3* handle() const { return db_; }
  /// Throws SqliteError for `rc` with the connection's message (and the OS error for I/O).
  [[noreturn]] void Throw(int rc, std::string_view context) const;

 private:
  sqlite3* db_{nullptr};
};

/// A prepared statement; Bind* take 1-based parameter indices. Step() returns true while a row
/// is available. Reset() makes it reusable.
class Stmt {
 public:
  Stmt(Db& db, sqlite3_stmt* s) : db_(&db), s_(s) {}
  ~Stmt();
  Stmt(Stmt&& o) noexcept : db_(o.db_), s_(o.s_) { o.s_ = nullptr; }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& operator=(Stmt&&) = delete;

  Stmt& Bind(int i, std::string_view text);
  Stmt& Bind(int i, double v);
  Stmt& Bind(int i, std::int64_t v);
  bool Step();
  /// Steps a statement that returns no row (INSERT/UPDATE/DELETE).
  void Run();
  void Reset();
  std::string Text(int col) const;
  double Real(int col) const;
  std::int64_t Int(int col) const;
  bool IsNull(int col) const;

 private:
  Db* db_;
  sqlite3_stmt* s_;
};

/// BEGIN IMMEDIATE on construction (the write lock up front, so no deadlock between two
/// writers that both read first); COMMIT by Commit(); ROLLBACK if destroyed before Commit().
class Transaction {
 public:
  explicit Transaction(Db& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  Db& db_;
  bool done_{false};
};

}  // namespace quadlab::sql
