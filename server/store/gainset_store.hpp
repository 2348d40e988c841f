// The gain-set store (issue 15): DIR/quadlab.db, SQLite through the wrapper of sqlite.hpp.
// WAL journal, synchronous=FULL (a PUT that answered 2xx survives a crash of the process and
// of the machine), a 5 s busy timeout (a second server on the same folder waits, it does not
// fail), the schema version in PRAGMA user_version with migrations, and one transaction per
// write. Thread-safe: one connection, one mutex (writes are small and rare; a list is
// microseconds).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sqlite.hpp"

namespace quadlab {

/// A gain set as stored: the values are what was saved (maybe by another version); resolve
/// them with ResolveStoredGains (src/gainset.hpp) before use.
struct GainSetRecord {
  std::string name, note;
  std::string controllers;  // informational: the session's controller ids, comma-separated
  std::string scenario;     // informational: the scenario it was tuned on
  std::int64_t created_ms{0}, updated_ms{0};  // Unix time in ms (set by the store)
  std::vector<std::pair<std::string, double>> values;
};

/// The data folder or its database cannot be used: `path` and a human `reason`.
struct StoreOpenError : std::runtime_error {
  StoreOpenError(std::string path, std::string reason)
      : std::runtime_error(path + ": " + reason),
        path(std::move(path)),
        reason(std::move(reason)) {}
  std::string path, reason;
};

class GainSetStore {
 public:
  static constexpr int kSchemaVersion = 2;
  static constexpr std::int64_t kApplicationId = 0x51444C42;  // "QDLB" in the file header

  /// Opens DIR/quadlab.db, creating DIR and the database on first start, migrating an older
  /// schema, and proving that a write goes through. Throws StoreOpenError for a folder that
  /// cannot be created or written, a full disk, a corrupted database, a file that is not a
  /// QuadLab database, or one written by a newer schema. Never silently starts empty.
  static std::unique_ptr<GainSetStore> Open(const std::string& dir);
  /// A private in-memory database (tests and servers started without a data folder).
  static std::unique_ptr<GainSetStore> OpenInMemory();

  /// The database file ("" in memory).
  const std::string& path() const { return path_; }
  int schema_version();

  /// Creates or replaces `r.name` in one transaction; created is kept on replace, updated is
  /// now. Returns true if the set was created. Throws sql::SqliteError on a failed write
  /// (nothing changed).
  bool Put(const GainSetRecord& r);
  std::optional<GainSetRecord> Get(const std::string& name);
  bool Delete(const std::string& name);
  /// Every set, by name, with its values.
  std::vector<GainSetRecord> List();
  /// Moves every "autosave:<id>" to "restart:<id>" (replacing an older one), in one
  /// transaction: called once at server start. Returns the session ids moved.
  std::vector<std::string> MoveAutosavesToRestart();
  /// PRAGMA integrity_check: "ok" or the problems.
  std::string IntegrityCheck();

  explicit GainSetStore(std::unique_ptr<sql::Db> db, std::string path);

 private:
  void PutLocked(const GainSetRecord& r, bool* created);
  std::optional<GainSetRecord> GetLocked(const std::string& name);

  std::mutex m_;
  std::unique_ptr<sql::Db> db_;
  std::string path_;
};

/// Creates the current schema in an empty database / migrates version `from` to the next.
/// Exposed for the migration tests.
void CreateSchema(sql::Db& db);
void Migrate(sql::Db& db, int from);

/// The data folder: `given` if not empty, else $XDG_DATA_HOME/quadlab (an absolute
/// XDG_DATA_HOME), else $HOME/.local/share/quadlab; "" with *error if there is no HOME.
std::string ResolveDataDir(const std::string& given, std::string* error);

/// Unix time in ms as "2026-12-19T18:07:01.123Z".
std::string IsoTime(std::int64_t ms);

}  // namespace quadlab
