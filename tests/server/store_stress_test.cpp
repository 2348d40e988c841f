// The gain-set store under load and under a crash (issue 15): concurrent saves, applies and
// lists through the HTTP API; kill -9 of a real server while clients save.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include "gainset_store.hpp"
#include "http_server.hpp"
#include "net_support.hpp"
#include "serve_process.hpp"
#include "temp_dir.hpp"

// quadlab::store_stress_test: a unity build puts several test files in one translation unit.
namespace quadlab::store_stress_test {
namespace {

using testing_support::ReadAll;
using testing_support::TempDir;
using Clock = std::chrono::steady_clock;

double Beta1(long n) { return 10.0 + static_cast<double>(n % 900); }
double K1(long n) { return 1.0 + static_cast<double>(n % 190); }

/// True if a set's JSON is one whole write: its note "i:n" matches both values.
bool Consistent(const Json& j) {
  const std::string note = j["note"];
  const auto colon = note.find(':');
  if (colon == std::string::npos) return false;
  const long n = std::stol(note.substr(colon + 1));
  return j["params"]["adrc.roll.beta1"] == Beta1(n) && j["params"]["adrc.roll.k1"] == K1(n);
}

std::string SetBody(int i, long n) {
  return Json{{"note", std::to_string(i) + ":" + std::to_string(n)},
              {"params", {{"adrc.roll.beta1", Beta1(n)}, {"adrc.roll.k1", K1(n)}}}}
      .dump();
}

TEST(StoreStressTest, EightSaveWhileEightApplyAndEightList) {
  TempDir dir("quadlab_stress");
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 8;
  opt.threads = 64;
  opt.data_dir = dir.path();
  HttpServer server(opt);
  ASSERT_TRUE(server.Start());
  const int port = server.port();
  // 10 s in every build, as issue 15 asks: CI runs the server tests only sanitized (ASan+UBSan,
  // TSan), so a shorter sanitized run was the only one CI ever made. The operations are slower
  // there, not fewer kinds of overlap; scripts/test.sh runs this test alone (TIMED).
  const double seconds = 10.0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);

  std::atomic<long> saves{0}, applies{0}, lists{0}, torn{0}, errors{0};
  std::vector<long> last_acked(8, -1);
  // Operations done per thread (3 per i: saver, applier, lister), each written by its thread only.
  std::vector<long> done(24, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {  // saver i: set "c<i>", n = 0, 1, 2, ...
      httplib::Client c("127.0.0.1", port);
      c.set_read_timeout(30, 0);
      for (long n = 0; Clock::now() < end; ++n) {
        auto r = c.Put("/api/gainsets/c" + std::to_string(i), SetBody(i, n), "application/json");
        if (r && (r->status == 200 || r->status == 201)) {
          last_acked[i] = n;
          ++saves;
          ++done[3 * i];
        } else {
          ++errors;
        }
      }
    });
    threads.emplace_back([&, i] {  // applier: applies the sets to the default session
      httplib::Client c("127.0.0.1", port);
      c.set_read_timeout(30, 0);
      for (long n = 0; Clock::now() < end; ++n) {
        auto r =
            c.Post("/api/sessions/default/gainset",
                   Json{{"name", "c" + std::to_string((i + n) % 8)}}.dump(), "application/json");
        if (r && r->status == 200) {
          ++applies;
          ++done[3 * i + 1];
        } else if (!r || r->status != 404)  // 404: not saved yet
          ++errors;
      }
    });
    threads.emplace_back([&, i] {  // lister: the list, then one set in full
      httplib::Client c("127.0.0.1", port);
      c.set_read_timeout(30, 0);
      for (long n = 0; Clock::now() < end; ++n) {
        auto r = c.Get("/api/gainsets");
        if (!r || r->status != 200) {
          ++errors;
          continue;
        }
        ++lists;
        ++done[3 * i + 2];
        for (const auto& item : Json::parse(r->body))
          if (!item["name"].is_string()) ++torn;
        auto one = c.Get("/api/gainsets/c" + std::to_string((i + n) % 8));
        if (one && one->status == 200 && !Consistent(Json::parse(one->body))) ++torn;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(torn.load(), 0);
  EXPECT_EQ(errors.load(), 0);
  // No thread starved: every saver, applier and lister finished several operations in the 10 s
  // (Release does about 30 each; under TSan at -O1 lists came to 44 in all, so no total floor:
  // speed is for the benchmarks, this checks that the store serves all three kinds at once).
  for (int k = 0; k < 24; ++k)
    EXPECT_GE(done[k], 2) << (k % 3 == 0 ? "saver " : k % 3 == 1 ? "applier " : "lister ") << k / 3;
  // Nothing lost: every set holds its saver's last acknowledged write.
  for (int i = 0; i < 8; ++i) {
    auto r = httplib::Client("127.0.0.1", port).Get("/api/gainsets/c" + std::to_string(i));
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    const Json j = Json::parse(r->body);
    EXPECT_EQ(j["note"], std::to_string(i) + ":" + std::to_string(last_acked[i]));
    EXPECT_TRUE(Consistent(j));
  }
  EXPECT_EQ(server.api().store()->IntegrityCheck(), "ok");
  std::printf("[ stress   ] %ld saves, %ld applies, %ld lists in %.0f s\n", saves.load(),
              applies.load(), lists.load(), seconds);
}

// --- kill -9 ------------------------------------------------------------------------------

TEST(StoreCrashTest, EveryAcknowledgedSetSurvivesKillNine) {
  TempDir dir("quadlab_crash"), logs("quadlab_crash_logs");
  auto p = testproc::ServeProcess::Start(QUADLAB_BIN, dir.path(), logs / "serve.out");
  ASSERT_GT(p.port(), 0) << p.Log();
  std::mutex m;
  std::map<std::string, std::string> acked;  // name -> the 2xx answer's body
  std::atomic<bool> stop{false};
  std::vector<std::thread> clients;
  for (int i = 0; i < 4; ++i) {
    clients.emplace_back([&, i] {
      httplib::Client c("127.0.0.1", p.port());
      c.set_read_timeout(5, 0);
      for (long n = 0; !stop; ++n) {
        const std::string name = "k" + std::to_string(i) + "-" + std::to_string(n);
        auto r = c.Put("/api/gainsets/" + name, SetBody(i, n), "application/json");
        if (r && r->status == 201) {
          std::lock_guard lk(m);
          acked[name] = r->body;
        }
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(testnet::kSanitized ? 3000 : 1500));
  p.Signal(SIGKILL);  // mid-write, most likely
  p.Reap();
  stop = true;
  for (auto& t : clients) t.join();
  ASSERT_GT(acked.size(), 20u);

  {  // the file as the crash left it (WAL recovery on open)
    sql::Db db(dir / "quadlab.db", 0x00000002);  // SQLITE_OPEN_READWRITE
    EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  }
  auto q = testproc::ServeProcess::Start(QUADLAB_BIN, dir.path(), logs / "serve.out");
  ASSERT_GT(q.port(), 0) << q.Log();
  httplib::Client c("127.0.0.1", q.port());
  std::size_t same = 0;
  for (const auto& [name, body] : acked) {
    auto r = c.Get("/api/gainsets/" + name);
    ASSERT_TRUE(r) << name << ": " << httplib::to_string(r.error()) << "\n"
                   << ReadAll(logs / "serve.out");
    EXPECT_EQ(r->status, 200) << name;
    EXPECT_EQ(r->body, body) << name;  // byte-equal to what the PUT answered
    same += r->body == body;
  }
  EXPECT_EQ(same, acked.size());
  q.Signal(SIGTERM);
  const int status = q.Reap();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::printf("[ crash    ] %zu acknowledged sets, all back after kill -9\n", acked.size());
}

}  // namespace
}  // namespace quadlab::store_stress_test
