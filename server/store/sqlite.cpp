#include "sqlite.hpp"

#include <sqlite3.h>

#include <cstring>

namespace quadlab::sql {

Db::Db(const std::string& path, int flags) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    const int sys = db_ ? sqlite3_system_errno(db_) : 0;
    if (sys != 0) msg += std::string(" (") + std::strerror(sys) + ")";
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw SqliteError(msg, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
}

Db::~Db() { sqlite3_close_v2(db_); }

void Db::Throw(int rc, std::string_view context) const {
  std::string msg = sqlite3_errmsg(db_);
  const int primary = rc & 0xff;
  if (primary == SQLITE_IOERR || primary == SQLITE_FULL || primary == SQLITE_CANTOPEN) {
    if (const int sys = sqlite3_system_errno(db_); sys != 0)
      msg += std::string(" (") + std::strerror(sys) + ")";
    else
      msg += " (SQLite code " + std::to_string(rc) + ")";
  }
  if (!context.empty()) msg = std::string(context) + ": " + msg;
  throw SqliteError(msg, rc);
}

void Db::Exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  sqlite3_free(err);
  if (rc != SQLITE_OK) Throw(rc, "");
}

Stmt Db::Prepare(std::string_view sql) {
  sqlite3_stmt* s = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &s, nullptr);
  if (rc != SQLITE_OK) Throw(rc, "");
  return Stmt(*this, s);
}

std::string Db::QueryText(const char* sql) {
  Stmt s = Prepare(sql);
  return s.Step() ? s.Text(0) : std::string();
}

std::int64_t Db::QueryInt(const char* sql) {
  Stmt s = Prepare(sql);
  return s.Step() ? s.Int(0) : 0;
}

std::int64_t Db::Changes() const { return sqlite3_changes64(db_); }

void Db::BusyTimeout(int ms) { sqlite3_busy_timeout(db_, ms); }

Stmt::~Stmt() { sqlite3_finalize(s_); }

Stmt& Stmt::Bind(int i, std::string_view text) {
  const int rc =
      sqlite3_bind_text(s_, i, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) db_->Throw(rc, "bind");
  return *this;
}

Stmt& Stmt::Bind(int i, double v) {
  const int rc = sqlite3_bind_double(s_, i, v);
  if (rc != SQLITE_OK) db_->Throw(rc, "bind");
  return *this;
}

Stmt& Stmt::Bind(int i, std::int64_t v) {
  const int rc = sqlite3_bind_int64(s_, i, v);
  if (rc != SQLITE_OK) db_->Throw(rc, "bind");
  return *this;
}

bool Stmt::Step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  db_->Throw(rc, "");
}

void Stmt::Run() {
  while (Step()) {
  }
}

void Stmt::Reset() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

std::string Stmt::Text(int col) const {
  const auto* p = sqlite3_column_text(s_, col);
  const int n = sqlite3_column_bytes(s_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
           : std::string();
}

double Stmt::Real(int col) const { return sqlite3_column_double(s_, col); }
std::int64_t Stmt::Int(int col) const { return sqlite3_column_int64(s_, col); }
bool Stmt::IsNull(int col) const { return sqlite3_column_type(s_, col) == SQLITE_NULL; }

Transaction::Transaction(Db& db) : db_(db) { db_.Exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::Commit() {
  db_.Exec("COMMIT");
  done_ = true;
}

}  // namespace quadlab::sql
