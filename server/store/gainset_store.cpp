#include "gainset_store.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>

namespace quadlab {

namespace fs = std::filesystem;

namespace {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Version 1: the first schema. Later versions are reached by Migrate(), never by editing this.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE gainsets(
  name TEXT PRIMARY KEY,
  note TEXT NOT NULL DEFAULT '',
  created INTEGER NOT NULL,
  updated INTEGER NOT NULL);
CREATE TABLE gainset_values(
  set_name TEXT NOT NULL REFERENCES gainsets(name) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value REAL NOT NULL,
  PRIMARY KEY(set_name, key)) WITHOUT ROWID;
PRAGMA application_id = 1363430466;
PRAGMA user_version = 1;
)sql";

// 1 -> 2: the controller kinds and the scenario a set was tuned on (informational).
constexpr const char* kMigrate1To2 = R"sql(
ALTER TABLE gainsets ADD COLUMN controllers TEXT NOT NULL DEFAULT '';
ALTER TABLE gainsets ADD COLUMN scenario TEXT NOT NULL DEFAULT '';
PRAGMA user_version = 2;
)sql";

static_assert(GainSetStore::kApplicationId == 1363430466);

std::string Reason(const sql::SqliteError& e) {
  if (e.primary() == SQLITE_NOTADB) return std::string("not an SQLite database (") + e.what() + ")";
  if (e.primary() == SQLITE_CORRUPT)
    return std::string("the database is corrupted (") + e.what() + ")";
  return e.what();
}

}  // namespace

void CreateSchema(sql::Db& db) {
  db.Exec(kSchemaV1);
  for (int v = 1; v < GainSetStore::kSchemaVersion; ++v) Migrate(db, v);
}

void Migrate(sql::Db& db, int from) {
  switch (from) {
    case 1:
      db.Exec(kMigrate1To2);
      break;
    default:
      throw std::logic_error("no migration from schema " + std::to_string(from));
  }
}

std::string ResolveDataDir(const std::string& given, std::string* error) {
  if (!given.empty()) return given;
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg && xdg[0] == '/') return (fs::path(xdg) / "quadlab").string();
  const char* home = std::getenv("HOME");
  if (home && home[0] != '\0') return (fs::path(home) / ".local/share/quadlab").string();
  if (error) *error = "no --data folder given and neither XDG_DATA_HOME nor HOME is set";
  return {};
}

std::string IsoTime(std::int64_t ms) {
  const std::time_t s = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms % 1000));
  return buf;
}

GainSetStore::GainSetStore(std::unique_ptr<sql::Db> db, std::string path)
    : db_(std::move(db)), path_(std::move(path)) {}

std::unique_ptr<GainSetStore> GainSetStore::OpenInMemory() {
  auto db = std::make_unique<sql::Db>(":memory:", SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  db->Exec("PRAGMA foreign_keys = ON");
  sql::Transaction tx(*db);
  CreateSchema(*db);
  tx.Commit();
  return std::make_unique<GainSetStore>(std::move(db), "");
}

std::unique_ptr<GainSetStore> GainSetStore::Open(const std::string& dir) {
  if (dir.empty()) throw StoreOpenError("(empty)", "no data directory given");
  std::error_code ec;
  const fs::path d(dir);
  if (fs::exists(d, ec) && !fs::is_directory(d, ec))
    throw StoreOpenError(dir, "exists and is not a directory");
  fs::create_directories(d, ec);
  if (ec) throw StoreOpenError(dir, "cannot create the data directory: " + ec.message());
  // Room to write: a 64 KiB probe file, synced and removed. A full disk or a file-size limit
  // (ulimit -f) is named here with the OS's reason ("No space left on device", "File too
  // large"); SQLite reports both only as "disk I/O error".
  {
    const std::string probe = (d / (".quadlab-probe-" + std::to_string(::getpid()))).string();
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0)
      throw StoreOpenError(
          dir, std::string("cannot write in the data directory: ") + std::strerror(errno));
    std::string block(64 * 1024, '\0');
    std::size_t done = 0;
    int err = 0;
    while (done < block.size()) {
      const ssize_t n = ::write(fd, block.data() + done, block.size() - done);
      if (n <= 0) {
        err = n < 0 ? errno : ENOSPC;
        break;
      }
      done += static_cast<std::size_t>(n);
    }
    if (err == 0 && ::fsync(fd) != 0) err = errno;
    ::close(fd);
    ::unlink(probe.c_str());
    if (err != 0)
      throw StoreOpenError(
          dir, std::string("the data directory is full or limited: ") + std::strerror(err));
  }
  const std::string path = (d / "quadlab.db").string();
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec))
    throw StoreOpenError(path, "exists and is not a regular file");
  const bool existed = fs::exists(path, ec) && fs::file_size(path, ec) > 0;

  std::unique_ptr<sql::Db> db;
  try {
    db = std::make_unique<sql::Db>(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db->BusyTimeout(5000);
    // The header first: a file that is not SQLite fails here (SQLITE_NOTADB).
    const std::int64_t app = db->QueryInt("PRAGMA application_id");
    const std::int64_t version = db->QueryInt("PRAGMA user_version");
    const std::int64_t tables = db->QueryInt("SELECT count(*) FROM sqlite_master");
    const bool fresh = app == 0 && version == 0 && tables == 0;
    if (!fresh && app != kApplicationId) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "application_id 0x%llx, %lld table(s)",
                    static_cast<unsigned long long>(app), static_cast<long long>(tables));
      throw StoreOpenError(path, std::string("not a QuadLab database (") + buf +
                                     "); move it away or choose another --data folder");
    }
    if (version > kSchemaVersion)
      throw StoreOpenError(path, "written by a newer QuadLab (schema " + std::to_string(version) +
                                     "; this build knows up to " + std::to_string(kSchemaVersion) +
                                     ")");
    if (existed && !fresh) {
      const std::string check = db->QueryText("PRAGMA quick_check");
      if (check != "ok") throw StoreOpenError(path, "the database is corrupted: " + check);
    }
    const std::string mode = db->QueryText("PRAGMA journal_mode = WAL");
    if (mode != "wal") throw StoreOpenError(path, "cannot use WAL journal mode (got " + mode + ")");
    db->Exec("PRAGMA synchronous = FULL");
    db->Exec("PRAGMA foreign_keys = ON");
    {
      sql::Transaction tx(*db);
      if (fresh) {
        CreateSchema(*db);
      } else {
        for (std::int64_t v = version; v < kSchemaVersion; ++v) Migrate(*db, static_cast<int>(v));
      }
      // A write on every start: a full disk or a read-only file is found now, not at the
      // first save.
      db->Prepare("INSERT OR REPLACE INTO meta(key, value) VALUES('last_open', ?1)")
          .Bind(1, IsoTime(NowMs()))
          .Run();
      tx.Commit();
    }
  } catch (const sql::SqliteError& e) {
    throw StoreOpenError(path, Reason(e));
  }
  return std::make_unique<GainSetStore>(std::move(db), path);
}

int GainSetStore::schema_version() {
  std::lock_guard lk(m_);
  return static_cast<int>(db_->QueryInt("PRAGMA user_version"));
}

void GainSetStore::PutLocked(const GainSetRecord& r, bool* created) {
  const std::int64_t now = NowMs();
  auto find = db_->Prepare("SELECT created FROM gainsets WHERE name = ?1");
  find.Bind(1, r.name);
  *created = !find.Step();
  // One statement for both (SQLite's UPSERT): a new set gets created = updated = now, a
  // replaced one keeps its created time and loses its old values.
  db_->Prepare(
         "INSERT INTO gainsets(name, note, created, updated, controllers, scenario) "
         "VALUES(?1, ?2, ?3, ?3, ?4, ?5) ON CONFLICT(name) DO UPDATE SET note = excluded.note, "
         "updated = excluded.updated, controllers = excluded.controllers, "
         "scenario = excluded.scenario")
      .Bind(1, r.name)
      .Bind(2, r.note)
      .Bind(3, now)
      .Bind(4, r.controllers)
      .Bind(5, r.scenario)
      .Run();
  if (!*created)
    db_->Prepare("DELETE FROM gainset_values WHERE set_name = ?1").Bind(1, r.name).Run();
  auto ins = db_->Prepare("INSERT INTO gainset_values(set_name, key, value) VALUES(?1, ?2, ?3)");
  for (const auto& [k, v] : r.values) {
    ins.Bind(1, r.name).Bind(2, k).Bind(3, v);
    ins.Run();
    ins.Reset();
  }
}

bool GainSetStore::Put(const GainSetRecord& r) {
  std::lock_guard lk(m_);
  sql::Transaction tx(*db_);
  bool created = false;
  PutLocked(r, &created);
  tx.Commit();
  return created;
}

std::optional<GainSetRecord> GainSetStore::GetLocked(const std::string& name) {
  auto s = db_->Prepare(
      "SELECT name, note, created, updated, controllers, scenario FROM gainsets WHERE name = ?1");
  s.Bind(1, name);
  if (!s.Step()) return std::nullopt;
  GainSetRecord r;
  r.name = s.Text(0);
  r.note = s.Text(1);
  r.created_ms = s.Int(2);
  r.updated_ms = s.Int(3);
  r.controllers = s.Text(4);
  r.scenario = s.Text(5);
  auto v = db_->Prepare("SELECT key, value FROM gainset_values WHERE set_name = ?1 ORDER BY key");
  v.Bind(1, name);
  while (v.Step()) r.values.emplace_back(v.Text(0), v.Real(1));
  return r;
}

std::optional<GainSetRecord> GainSetStore::Get(const std::string& name) {
  std::lock_guard lk(m_);
  // One read transaction: the row and its values come from the same snapshot.
  db_->Exec("BEGIN");
  try {
    auto r = GetLocked(name);
    db_->Exec("COMMIT");
    return r;
  } catch (...) {
    sqlite3_exec(db_->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

bool GainSetStore::Delete(const std::string& name) {
  std::lock_guard lk(m_);
  sql::Transaction tx(*db_);
  db_->Prepare("DELETE FROM gainsets WHERE name = ?1").Bind(1, name).Run();
  const bool deleted = db_->Changes() > 0;
  tx.Commit();
  return deleted;
}

std::vector<GainSetRecord> GainSetStore::List() {
  std::lock_guard lk(m_);
  std::vector<GainSetRecord> out;
  db_->Exec("BEGIN");
  try {
    std::vector<std::string> names;
    auto s = db_->Prepare("SELECT name FROM gainsets ORDER BY name");
    while (s.Step()) names.push_back(s.Text(0));
    for (const auto& n : names)
      if (auto r = GetLocked(n)) out.push_back(std::move(*r));
    db_->Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return out;
}

std::vector<std::string> GainSetStore::MoveAutosavesToRestart() {
  std::lock_guard lk(m_);
  std::vector<std::string> moved;
  sql::Transaction tx(*db_);
  std::vector<std::string> names;
  {
    auto s = db_->Prepare("SELECT name FROM gainsets WHERE substr(name, 1, 9) = 'autosave:'");
    while (s.Step()) names.push_back(s.Text(0));
  }
  for (const auto& n : names) {
    auto r = GetLocked(n);
    if (!r) continue;
    const std::string id = n.substr(9);
    r->name = "restart:" + id;
    db_->Prepare("DELETE FROM gainsets WHERE name = ?1").Bind(1, r->name).Run();
    bool created = false;
    PutLocked(*r, &created);
    db_->Prepare("DELETE FROM gainsets WHERE name = ?1").Bind(1, n).Run();
    moved.push_back(id);
  }
  tx.Commit();
  return moved;
}

std::string GainSetStore::IntegrityCheck() {
  std::lock_guard lk(m_);
  std::string out;
  auto s = db_->Prepare("PRAGMA integrity_check");
  while (s.Step()) out += (out.empty() ? "" : "; ") + s.Text(0);
  return out;
}

}  // namespace quadlab
