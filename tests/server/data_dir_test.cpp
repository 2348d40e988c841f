// The data folder seen from outside (issue 15): `quadlab serve|run|gainset --data DIR`, the
// default folder, and a folder that cannot be used (exit 2 with the path and the reason; never
// a crash, never a silently new empty database). The server runs as a real process here.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "cli_gainset.hpp"
#include "cli_run.hpp"
#include "codec.hpp"
#include "gainset_store.hpp"
#include "temp_dir.hpp"

// quadlab::data_dir_test: a unity build puts several test files in one translation unit.
namespace quadlab::data_dir_test {
namespace {

using testing_support::ReadAll;
using testing_support::TempDir;
using testing_support::WriteAll;

struct ProcResult {
  int exit_code{-1};  // -1: did not exit in time (killed)
  std::string out, err;
};

/// Runs `quadlab <args>` with stdout/stderr to files; `fsize` > 0 sets RLIMIT_FSIZE (bytes),
/// `env` entries are added to the environment. Waits up to `seconds`.
ProcResult RunQuadlab(const std::vector<std::string>& args, const TempDir& logs, double seconds,
                      long fsize = 0, const std::vector<std::string>& env = {}) {
  const std::string out = logs / "stdout", err = logs / "stderr";
  const pid_t pid = fork();
  if (pid == 0) {
    if (fsize > 0) {
      rlimit rl{static_cast<rlim_t>(fsize), static_cast<rlim_t>(fsize)};
      setrlimit(RLIMIT_FSIZE, &rl);
    }
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    for (const auto& kv : env) putenv(const_cast<char*>(kv.c_str()));
    std::vector<std::string> a = {QUADLAB_BIN};
    a.insert(a.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv(QUADLAB_BIN, argv.data());
    _exit(127);
  }
  ProcResult r;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  for (;;) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.out = ReadAll(out);
  r.err = ReadAll(err);
  return r;
}

/// `quadlab serve --port 0 --data dir` must refuse to start: exit 2, the path and `reason` on
/// stderr.
void ExpectServeRefuses(const std::string& dir, const std::string& path, const std::string& reason,
                        long fsize = 0) {
  TempDir logs("quadlab_logs");
  auto r = RunQuadlab({"serve", "--port", "0", "--data", dir}, logs, 20, fsize);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("serving"), std::string::npos) << r.out;
}

TEST(DataDirTest, ServeRefusesAFolderUnderARegularFile) {
  TempDir dir;
  WriteAll(dir / "file", "x");
  ExpectServeRefuses(dir / "file/data", dir / "file/data", "Not a directory");
}

TEST(DataDirTest, ServeRefusesACorruptedDatabase) {
  TempDir dir;
  const std::string junk(16384, '\x33');
  WriteAll(dir / "quadlab.db", junk);
  ExpectServeRefuses(dir.path(), dir / "quadlab.db", "not an SQLite database");
  EXPECT_EQ(ReadAll(dir / "quadlab.db"), junk);  // untouched, not replaced by an empty one
}

TEST(DataDirTest, ServeRefusesAForeignDatabase) {
  TempDir dir;
  {
    sql::Db db(dir / "quadlab.db", 0x00000002 | 0x00000004);  // READWRITE | CREATE
    db.Exec("CREATE TABLE invoices(id INTEGER PRIMARY KEY, total REAL)");
  }
  ExpectServeRefuses(dir.path(), dir / "quadlab.db", "not a QuadLab database");
}

TEST(DataDirTest, ServeRefusesAFullDiskOnAFreshFolder) {
  TempDir dir;
  // RLIMIT_FSIZE (ulimit -f): no file may grow past 1 KB, as on a full disk.
  ExpectServeRefuses(dir / "data", dir / "data", "File too large", 1024);
}

TEST(DataDirTest, ServeRefusesAFullDiskAndKeepsTheData) {
  TempDir dir;
  {
    auto store = GainSetStore::Open(dir.path());
    GainSetRecord r;
    r.name = "precious";
    r.values = {{"adrc.roll.beta1", 55}};
    store->Put(r);
  }
  ExpectServeRefuses(dir.path(), dir.path(), "File too large", 2048);
  auto store = GainSetStore::Open(dir.path());
  ASSERT_TRUE(store->Get("precious"));
  EXPECT_EQ(store->IntegrityCheck(), "ok");
}

TEST(DataDirTest, ServeUsesXdgDataHomeByDefault) {
  TempDir xdg, logs;
  const std::string env = "XDG_DATA_HOME=" + xdg.path();
  // An address that is not this machine's: serve opens the store, then fails to bind (exit 2).
  auto r = RunQuadlab({"serve", "--port", "0", "--bind", "203.0.113.1"}, logs, 20, 0, {env});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot bind"), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::exists(xdg / "quadlab/quadlab.db")) << r.err;
}

TEST(DataDirTest, ResolveDataDir) {
  std::string why;
  EXPECT_EQ(ResolveDataDir("/x/y", &why), "/x/y");
  const char* old_xdg = std::getenv("XDG_DATA_HOME");
  const std::string saved = old_xdg ? old_xdg : "";
  setenv("XDG_DATA_HOME", "/data/xdg", 1);
  EXPECT_EQ(ResolveDataDir("", &why), "/data/xdg/quadlab");
  setenv("XDG_DATA_HOME", "relative/ignored", 1);  // the spec: only absolute paths count
  const char* home = std::getenv("HOME");
  if (home) {
    EXPECT_EQ(ResolveDataDir("", &why), std::string(home) + "/.local/share/quadlab");
  }
  if (old_xdg)
    setenv("XDG_DATA_HOME", saved.c_str(), 1);
  else
    unsetenv("XDG_DATA_HOME");
}

// --- quadlab run --gainset, quadlab gainset ---------------------------------------------------

TEST(GainSetCliTest, RunFliesASavedSet) {
  TempDir dir;
  {
    auto store = GainSetStore::Open(dir.path());
    GainSetRecord r;
    r.name = "fast x";
    r.values = {{"pid.x.kp", 1.2}, {"pid.x.kd", 2.0}};
    store->Put(r);
  }
  const std::string a = dir / "a.json", b = dir / "b.json", c = dir / "c.json";
  const std::vector<std::string> common = {"--duration", "4", "--quiet", "--format", "json"};
  auto with = [&](std::vector<std::string> extra, const std::string& out) {
    extra.insert(extra.end(), common.begin(), common.end());
    extra.push_back("--out");
    extra.push_back(out);
    return RunMain(extra);
  };
  ASSERT_EQ(with({"--gainset", "fast x", "--data", dir.path()}, a), 0);
  ASSERT_EQ(with({"--set", "pid.x.kp=1.2", "--set", "pid.x.kd=2"}, b), 0);
  ASSERT_EQ(with({}, c), 0);
  EXPECT_EQ(ReadAll(a), ReadAll(b));  // exactly the set's values
  EXPECT_NE(ReadAll(a), ReadAll(c));
  EXPECT_EQ(RunMain({"--gainset", "nope", "--data", dir.path(), "--quiet"}), 2);
  EXPECT_EQ(RunMain({"--gainset", "a;b", "--data", dir.path(), "--quiet"}), 2);
  WriteAll(dir / "file", "x");
  EXPECT_EQ(RunMain({"--data", dir / "file/sub", "--quiet", "--duration", "1"}), 2);
}

TEST(GainSetCliTest, ExportImportRoundTrip) {
  TempDir dir, other;
  {
    auto store = GainSetStore::Open(dir.path());
    GainSetRecord r;
    r.name = "mine";
    r.note = "tuned on 4.2";
    r.scenario = "paper-4.2";
    r.values = {{"adrc.yaw.k2", 9.25}};
    store->Put(r);
  }
  const std::string file = dir / "mine.json";
  ASSERT_EQ(GainSetMain({"export", "mine", "--out", file, "--data", dir.path()}), 0);
  Json j = Json::parse(ReadAll(file));
  EXPECT_EQ(j["name"], "mine");
  EXPECT_EQ(j["params"]["adrc.yaw.k2"], 9.25);
  ASSERT_EQ(GainSetMain({"import", file, "--data", other.path()}), 0);
  EXPECT_EQ(GainSetMain({"import", file, "--data", other.path()}), 2);  // exists
  EXPECT_EQ(GainSetMain({"import", file, "--replace", "--data", other.path()}), 0);
  auto back = GainSetStore::Open(other.path())->Get("mine");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->note, "tuned on 4.2");
  EXPECT_EQ(back->scenario, "paper-4.2");
  bool found = false;
  for (const auto& [k, v] : back->values) found = found || (k == "adrc.yaw.k2" && v == 9.25);
  EXPECT_TRUE(found);

  // A file from another version: unknown keys are dropped, a value out of range refuses it.
  WriteAll(dir / "old.json", R"({"name":"old","params":{"adrc.roll.legacy":1,"smc.M":11}})");
  EXPECT_EQ(GainSetMain({"import", dir / "old.json", "--data", other.path()}), 0);
  WriteAll(dir / "bad.json", R"({"name":"bad","params":{"smc.M":-5}})");
  EXPECT_EQ(GainSetMain({"import", dir / "bad.json", "--data", other.path()}), 2);
  EXPECT_FALSE(GainSetStore::Open(other.path())->Get("bad"));
  WriteAll(dir / "broken.json", "{nope");
  EXPECT_EQ(GainSetMain({"import", dir / "broken.json", "--data", other.path()}), 2);

  EXPECT_EQ(GainSetMain({"list", "--data", other.path()}), 0);
  EXPECT_EQ(GainSetMain({"show", "nope", "--data", other.path()}), 1);
  EXPECT_EQ(GainSetMain({"delete", "old", "--data", other.path()}), 0);
  EXPECT_EQ(GainSetMain({"delete", "old", "--data", other.path()}), 1);
  EXPECT_EQ(GainSetMain({"frobnicate", "--data", other.path()}), 2);
  EXPECT_EQ(GainSetMain({}), 2);
}

}  // namespace
}  // namespace quadlab::data_dir_test
