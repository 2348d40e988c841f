// Fault tests (issue 7, docs/security.md): divergence on the wire, a client that stops reading,
// connect/disconnect churn, shutdown under load. Each test starts its own server on 127.0.0.1
// and checks, besides its own subject, that the `default` session kept real time meanwhile.
//
// Under ASan/TSan (net_support.hpp: kSanitized) the churn loop runs 200 cycles instead of 1,000,
// the RSS bound is not enforced (ASan's quarantine holds freed memory by design) and time limits
// are widened (under TSan the real-time probe only checks that the default session kept
// running); the Release pass runs everything at full size.
#include <gtest/gtest.h>
#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <sstream>
#include <thread>
#include <vector>

#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "timing_support.hpp"

// quadlab::faults_test: a unity build puts several test files in one translation unit.
namespace quadlab::faults_test {
namespace {

using Clock = std::chrono::steady_clock;
using testnet::kSanitized;

using testtime::Seconds;
using testtime::WaitFor;

std::string Get(int port, const std::string& path) {
  auto r = testing_support::HttpClient{port}.Get(path);
  EXPECT_TRUE(r) << path;
  if (!r) return {};
  EXPECT_EQ(r->status, 200) << path << " " << r->body.substr(0, 300);
  return r->body;
}

int Send(int port, const std::string& method, const std::string& path, const std::string& body) {
  const testing_support::HttpClient cli{port};
  httplib::Result r = method == "PATCH"
                          ? cli.Patch(path, body)
                          : (method == "DELETE" ? cli.Delete(path) : cli.Post(path, body));
  return r ? r->status : -1;
}

/// The default session's sim time against the wall clock, from construction to Check().
/// Each reading brackets the server's instant by the request's round trip (its midpoint is the
/// wall time, half of it the error), and Check() measures over at least 2 s: on a loaded machine
/// a request can take 100 ms, which over the 0.6 s some tests last was the whole 10 %.
class RealTimeProbe {
 public:
  explicit RealTimeProbe(int port) : port_(port) { Read(w0_, t0_, e0_); }
  double SimTime() const {
    return Json::parse(Get(port_, "/api/sessions/default"))["t"].get<double>();
  }
  void Check() const {
    constexpr double kMinWindow = 2.0;
    while (Seconds(Clock::now() - w0_) < kMinWindow)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    Clock::time_point w1;
    double t1 = 0, e1 = 0;
    Read(w1, t1, e1);
    const double wall = Seconds(w1 - w0_);
    const double sim = t1 - t0_;
    // The sim advances once per frame tick (1/60 s): one tick at each end is not a deviation.
    const double slack = e0_ + e1 + 2.0 / 60;
    // Release: within 10 %; ASan: 25 %. TSan slows every instrumented thread 5-15x and the
    // CI machine has 2 shared cores: with 100 streams or a connect loop beside it the default
    // session measured 0.27x there, so under TSan only "it kept running" is checked.
    if (testnet::kTsan) {
      EXPECT_GT(sim / wall, 0.1) << "default session: " << sim << " s of sim time in " << wall
                                 << " s of wall time";
      return;
    }
    const double tol = kSanitized ? 0.25 : 0.10;
    EXPECT_NEAR(sim, wall, tol * wall + slack)
        << "default session: " << sim << " s of sim time in " << wall << " s of wall time"
        << " (readings +- " << e0_ << ", " << e1 << " s)";
  }

 private:
  void Read(Clock::time_point& mid, double& t, double& err) const {
    const auto a = Clock::now();
    t = SimTime();
    const auto b = Clock::now();
    mid = a + (b - a) / 2;
    err = Seconds(b - a) / 2;
  }
  int port_;
  Clock::time_point w0_;
  double t0_{0}, e0_{0};
};

/// True if a JSON document holds no non-finite number in any form: it must parse strictly
/// (NaN, Infinity, 1e999 are not JSON) and no string may stand in for one.
bool FiniteJson(const std::string& text, std::string* why) {
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    *why = "not strict JSON: " + text.substr(0, 200);
    return false;
  }
  std::function<bool(const Json&)> walk = [&](const Json& v) {
    if (v.is_number_float() && !std::isfinite(v.get<double>())) return false;
    if (v.is_string()) {
      std::string s = testnet::LowerAscii(v.get<std::string>());
      if (!s.empty() && (s[0] == '-' || s[0] == '+')) s.erase(0, 1);
      if (s == "nan" || s == "inf" || s == "infinity") {
        *why = "a string stands in for a number: " + v.get<std::string>();
        return false;
      }
    }
    if (v.is_structured())
      for (const auto& x : v)
        if (!walk(x)) return false;
    return true;
  };
  return walk(j);
}

/// Every CSV cell (but the controller column) is empty or a finite number.
bool FiniteCsv(const std::string& csv, std::string* why) {
  std::stringstream ss(csv);
  std::string line;
  std::getline(ss, line);  // header
  // Every column is numeric but controller (the 2nd) and the closing status, reason (the last
  // two, filled only in the closing row of a vehicle that failed).
  const auto ncols = static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1;
  std::size_t rows = 0;
  while (std::getline(ss, line)) {
    ++rows;
    std::stringstream ls(line);
    std::string cell;
    for (int col = 0; std::getline(ls, cell, ','); ++col) {
      if (col == 1 || col >= ncols - 2 || cell.empty()) continue;
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (*end != '\0' || !std::isfinite(v)) {
        *why = "cell '" + cell + "' in row " + std::to_string(rows);
        return false;
      }
    }
  }
  if (rows == 0) *why = "no rows";
  return rows > 0;
}

/// Collects a whole SSE stream (raw text) on a background thread until stopped.
class StreamTap {
 public:
  StreamTap(int port, std::string path) {
    thread_ = std::thread([this, port, path] {
      httplib::Client cli("127.0.0.1", port);
      cli.set_read_timeout(10, 0);
      auto res = cli.Get(path.c_str(), [this](const char* d, std::size_t n) {
        std::lock_guard lk(m_);
        text_.append(d, n);
        const auto now = Clock::now();
        for (std::size_t at = text_.find("event: frame", scanned_); at != std::string::npos;
             at = text_.find("event: frame", at + 1))
          frame_times_.push_back(now);
        scanned_ = text_.size() > 12 ? text_.size() - 12 : 0;
        return !stop_.load();
      });
      status_ = res ? res->status : (res.error() == httplib::Error::Canceled ? 200 : -1);
    });
  }
  ~StreamTap() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::string text() {
    std::lock_guard lk(m_);
    return text_;
  }
  std::vector<Clock::time_point> frame_times() {
    std::lock_guard lk(m_);
    return frame_times_;
  }
  int status() const { return status_; }

 private:
  std::mutex m_;
  std::string text_;
  std::size_t scanned_{0};
  std::vector<Clock::time_point> frame_times_;
  std::atomic<bool> stop_{false};
  std::atomic<int> status_{0};
  std::thread thread_;
};

/// The `data:` payloads of the events named `event` in a raw SSE text.
std::vector<std::string> EventData(const std::string& sse, const std::string& event) {
  std::vector<std::string> out;
  const std::string tag = "event: " + event + "\n";
  for (std::size_t at = sse.find(tag); at != std::string::npos; at = sse.find(tag, at + 1)) {
    const auto d = sse.find("data: ", at);
    const auto end = sse.find("\n\n", d);
    if (d == std::string::npos || end == std::string::npos) break;  // cut off at the end
    out.push_back(sse.substr(d + 6, end - d - 6));
  }
  return out;
}

// -------------------------------------------------------------------------------------------

TEST(Faults, DestabilisingGainsDivergeWithoutNonFiniteOnTheWireAndResetRecovers) {
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 8;
  opt.threads = 32;
  HttpServer server(opt);
  ASSERT_TRUE(server.Start());
  const int port = server.port();
  RealTimeProbe probe(port);
  const std::string base = "/api/sessions/div";
  ASSERT_EQ(Send(port, "POST", "/api/sessions",
                 R"({"id":"div","controllers":["pid-adrc","ladrc"],"time_scale":4})"),
            201);
  double b0_default = 0;
  for (const auto& p : Json::parse(Get(port, base + "/params")))
    if (p["key"] == "adrc.roll.b0") b0_default = p["default"];
  ASSERT_GT(b0_default, 0.5);

  StreamTap tap(port, base + "/events");
  ASSERT_TRUE(WaitFor([&] { return server.api().open_streams.load() == 1; }, 10));
  // b0 far below the plant's true gain: the roll loop blows up within a second or two.
  ASSERT_EQ(Send(port, "PATCH", base + "/params", R"({"adrc.roll.b0":0.05,"ladrc.roll.b0":0.05})"),
            200);
  Json snap;
  ASSERT_TRUE(WaitFor(
      [&] {
        snap = Json::parse(Get(port, base));
        return snap["status"] == "diverged";
      },
      kSanitized ? 60 : 20));
  EXPECT_TRUE(snap["reason"].is_string() && !snap["reason"].get<std::string>().empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  tap.Stop();

  // On the wire: every frame, the snapshot, the history as JSON and CSV.
  std::string why;
  const std::string sse = tap.text();
  const auto frames = EventData(sse, "frame");
  ASSERT_GE(frames.size(), 2u);  // at 4x it may diverge within a few frames
  for (const auto& f : frames) ASSERT_TRUE(FiniteJson(f, &why)) << why;
  for (const auto& e : EventData(sse, "status")) ASSERT_TRUE(FiniteJson(e, &why)) << why;
  for (const auto& e : EventData(sse, "params")) ASSERT_TRUE(FiniteJson(e, &why)) << why;
  EXPECT_EQ(Json::parse(frames.back())["status"], "diverged");
  bool saw_status = false;
  for (const auto& e : EventData(sse, "status"))
    saw_status = saw_status || Json::parse(e)["status"] == "diverged";
  EXPECT_TRUE(saw_status) << "no event: status for the divergence";
  EXPECT_TRUE(FiniteJson(Get(port, base), &why)) << why;
  EXPECT_TRUE(FiniteJson(Get(port, base + "/history"), &why)) << why;
  EXPECT_TRUE(FiniteJson(Get(port, base + "/disturbances"), &why)) << why;
  EXPECT_TRUE(FiniteJson(Get(port, "/api/sessions"), &why)) << why;
  EXPECT_TRUE(FiniteCsv(Get(port, base + "/history?format=csv"), &why)) << why;
  // A batch run of the same gains diverges too, and says so, finitely.
  {
    httplib::Client cli("127.0.0.1", port);
    cli.set_read_timeout(60, 0);
    const std::string spec = R"({"duration":10,"params":{"adrc.roll.b0":0.05}})";
    auto r = cli.Post("/api/simulate", spec, "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    EXPECT_TRUE(FiniteJson(r->body, &why)) << why;
    EXPECT_EQ(Json::parse(r->body)["status"], "diverged");
    auto c = cli.Post("/api/simulate?format=csv", spec, "application/json");
    ASSERT_TRUE(c);
    EXPECT_TRUE(FiniteCsv(c->body, &why)) << why;
  }

  // Reset with sane gains recovers: running again, time advancing, still finite.
  const std::string fix = "{\"adrc.roll.b0\":" + Json(b0_default).dump() +
                          ",\"ladrc.roll.b0\":" + Json(b0_default).dump() + "}";
  ASSERT_EQ(Send(port, "PATCH", base + "/params", fix), 200);
  ASSERT_EQ(Send(port, "POST", base + "/control", R"({"action":"reset"})"), 200);
  // Running again with time advancing (1 s of sim time is 0.25 s of wall time at 4x; the
  // deadline is not a speed).
  EXPECT_TRUE(WaitFor(
      [&] {
        snap = Json::parse(Get(port, base));
        return snap["t"].get<double>() > 1.0;
      },
      20));
  EXPECT_EQ(snap["status"], "running");
  EXPECT_TRUE(FiniteCsv(Get(port, base + "/history?format=csv"), &why)) << why;
  probe.Check();
}

TEST(Faults, ClientThatStopsReadingIsDroppedWithoutSlowingOthers) {
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 3;  // the stalled reader + two good ones: at the cap
  opt.threads = 16;
  ASSERT_EQ(opt.write_timeout_s, 2);
  HttpServer server(opt);
  ASSERT_TRUE(server.Start());
  const int port = server.port();
  RealTimeProbe probe(port);
  // A heavy session (4 vehicles at 10x: ~17 samples per vehicle per frame) fills the stalled
  // reader's socket buffers quickly. Under sanitizers 10x would starve the 2 cores: 3x.
  const std::string heavy = std::string(R"({"id":"heavy","time_scale":)") +
                            (kSanitized ? "3" : "10") +
                            R"(,"controllers":["pid-adrc","smc","pid","ladrc"]})";
  ASSERT_EQ(Send(port, "POST", "/api/sessions", heavy), 201);
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  const int slow = testnet::Connect(port, /*rcvbuf=*/2048);
  ASSERT_GE(slow, 0);
  ASSERT_TRUE(testnet::SendAll(slow, "GET /api/sessions/heavy/events HTTP/1.1\r\n" + host +
                                         "Accept: text/event-stream\r\n\r\n"));
  ASSERT_TRUE(WaitFor([&] { return server.api().open_streams.load() == 1; }, 10));
  const auto t_stall = Clock::now();
  testtime::LoadMeter load;                            // over the good clients' whole window
  StreamTap same(port, "/api/sessions/heavy/events");  // a good client of the same session
  StreamTap other(port, "/api/sessions/default/events");
  ASSERT_TRUE(WaitFor([&] { return server.api().open_streams.load() == 3; }, 10));

  // Dropped once its buffers are full and a write has blocked for the 2 s write timeout.
  ASSERT_TRUE(WaitFor([&] { return server.api().open_streams.load() == 2; }, kSanitized ? 60 : 20))
      << "the stalled reader was never dropped";
  const double dropped_after = Seconds(Clock::now() - t_stall);
  std::printf("[ faults  ] stalled reader dropped after %.2f s\n", dropped_after);
  EXPECT_GE(dropped_after, 1.5);  // not before the write timeout
  // Its slot is free again: a new stream is accepted at the cap.
  {
    StreamTap late(port, "/api/sessions/default/events");
    EXPECT_TRUE(WaitFor([&] { return EventData(late.text(), "frame").size() >= 3; }, 10));
    late.Stop();
    EXPECT_EQ(late.status(), 200);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  same.Stop();
  other.Stop();
  ::close(slow);

  // The good clients got ~60 Hz throughout, including while the stalled one blocked a writer.
  // The bounds (50-70 Hz, gaps < 250 ms on an idle machine) are scaled by what a plain 60 Hz
  // thread of this process achieved over the same time (LoadMeter): load delays it as much as
  // the server's threads, a stalled writer blocking the server does not.
  const double fraction = load.rate_fraction(), meter_gap = load.max_gap();
  load.Stop();
  std::printf("[ faults  ] load meter: %.0f %% of its ticks, max gap %.0f ms\n", 100 * fraction,
              meter_gap * 1000);
  // A writer blocked by the stalled reader shows as a gap of about the 2 s write timeout; that
  // is what the gap bound catches. The rate floor is lower for the heavy session (4 vehicles at
  // 10x, CPU-bound: on a loaded machine its own steps, not the stalled reader, slow it; measured
  // 44 Hz at load 24 while the light session and the meter kept 58 Hz and 98 %). Under TSan at
  // -O1 the heavy session's own steps held it to 16 Hz with the meter at 100 % and a largest gap
  // of 127 ms (fresh-clone run, 2026-12-20): its floor there is 10 Hz, and the gap bound is what
  // tells a blocked writer (about the 2 s write timeout) from slow steps.
  for (auto* tap : {&same, &other}) {
    const double floor_hz = kSanitized ? (tap == &same ? 10.0 : 30.0) : tap == &same ? 35.0 : 50.0;
    const auto t = tap->frame_times();
    ASSERT_GT(t.size(), 30u);
    const double span = Seconds(t.back() - t.front());
    const double rate = static_cast<double>(t.size() - 1) / span;
    double max_gap = 0;
    for (std::size_t i = 1; i < t.size(); ++i)
      max_gap = std::max(max_gap, Seconds(t[i] - t[i - 1]));
    std::printf("[ faults  ] good client: %.1f Hz over %.2f s, max gap %.0f ms\n", rate, span,
                max_gap * 1000);
    EXPECT_GT(rate, floor_hz * fraction);
    EXPECT_LT(rate, 70.0);
    EXPECT_LT(max_gap, (kSanitized ? 1.0 : 0.25) + 2 * meter_gap);
  }
  probe.Check();
}

TEST(Faults, ThousandStreamConnectDisconnectCyclesLeakNoThreadsOrMemory) {
  ServerOptions opt;
  opt.port = 0;  // default cap (128) and pool (160): a closed stream lingers until its next write
  HttpServer server(opt);
  ASSERT_TRUE(server.Start());
  const int port = server.port();
  RealTimeProbe probe(port);
  const std::string request =
      "GET /api/sessions/default/events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
      "\r\n\r\n";
  std::atomic<int> ok{0}, refused{0}, failed{0};
  // One cycle: connect, ask for the stream, read up to the first frame, hang up.
  auto cycles = [&](int n) {
    for (int i = 0; i < n; ++i) {
      for (int attempt = 0;; ++attempt) {
        const int fd = testnet::Connect(port);
        if (fd < 0) {
          ++failed;
          break;
        }
        testnet::SendAll(fd, request);
        const std::string got = testnet::ReadUntil(fd, 10000, [](const std::string& b) {
          return b.find("event: frame") != std::string::npos ||
                 b.find(" 503 ") != std::string::npos;
        });
        ::close(fd);
        if (got.find("event: frame") != std::string::npos) {
          ++ok;
          break;
        }
        if (got.find(" 503 ") != std::string::npos && attempt < 100) {  // at the cap: retry
          ++refused;
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        ++failed;
        break;
      }
    }
  };
  auto settle = [&] {
    EXPECT_TRUE(WaitFor([&] { return server.api().open_streams.load() == 0; }, 15));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  };
  cycles(50);  // warm-up: pool threads, allocator arenas, the first frames
  settle();
  const int threads0 = testnet::ThreadCount();
  const long rss0 = testnet::RssKiB();
  // 1,000 cycles in Release; 200 under ASan/TSan (each cycle is ~10x slower there).
  const int total = kSanitized ? 200 : 1000;
  constexpr int kWorkers = 2;
  ok = 0;
  const auto t0 = Clock::now();
  std::vector<std::thread> workers;
  for (int w = 0; w < kWorkers; ++w) workers.emplace_back(cycles, total / kWorkers);
  for (auto& w : workers) w.join();
  const double took = Seconds(Clock::now() - t0);
  settle();
  const int threads1 = testnet::ThreadCount();
  const long rss1 = testnet::RssKiB();
  std::printf(
      "[ faults  ] %d cycles in %.2f s (%d refused at the cap and retried); threads %d -> %d; "
      "RSS %ld -> %ld KiB\n",
      ok.load(), took, refused.load(), threads0, threads1, rss0, rss1);
  EXPECT_EQ(ok.load(), total);
  EXPECT_EQ(failed.load(), 0);
  EXPECT_LE(threads1, threads0 + 2);  // small slack: a late client or timer thread
  if (!kSanitized) {
    EXPECT_LE(rss1 - rss0, 8 * 1024) << "RSS grew by " << (rss1 - rss0) << " KiB";
  }
  EXPECT_EQ(Json::parse(Get(port, "/api/health"))["streams"], 0);
  probe.Check();
}

TEST(Faults, ShutdownWithHundredOpenStreamsTakesUnderOneSecond) {
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 128;  // >= 100
  auto server = std::make_unique<HttpServer>(opt);
  ASSERT_TRUE(server->Start());
  const int port = server->port();
  RealTimeProbe probe(port);
  constexpr int kStreams = 100;
  const std::string request =
      "GET /api/sessions/default/events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
      "\r\n\r\n";
  std::vector<int> fds;
  for (int i = 0; i < kStreams; ++i) {
    const int fd = testnet::Connect(port);
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(testnet::SendAll(fd, request));
    fds.push_back(fd);
  }
  // One thread drains all 100 streams (they must not stall) and notes when each one ends.
  std::atomic<int> ended{0};
  std::atomic<bool> quit{false};
  std::thread drain([&] {
    std::vector<pollfd> p;
    for (int fd : fds) p.push_back(pollfd{fd, POLLIN, 0});
    char buf[65536];
    while (!quit && ended < kStreams) {
      if (::poll(p.data(), p.size(), 50) <= 0) continue;
      for (auto& x : p) {
        if (x.fd < 0 || !(x.revents & (POLLIN | POLLHUP | POLLERR))) continue;
        if (::recv(x.fd, buf, sizeof buf, 0) <= 0) {
          x.fd = -1;  // ended
          ++ended;
        }
      }
    }
  });
  ASSERT_TRUE(
      WaitFor([&] { return server->api().open_streams.load() == kStreams; }, kSanitized ? 60 : 15))
      << server->api().open_streams.load() << " streams open";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // all of them streaming
  EXPECT_EQ(ended.load(), 0);
  probe.Check();
  // What waking and joining 100 threads costs on this machine right now (ms when idle): the
  // scheduling share of stopping 100 stream threads, allowed on top of the 1 s.
  const double wake = testtime::WakeAndJoinSeconds(kStreams);
  const auto t0 = Clock::now();
  server->Stop();
  const double stop_s = Seconds(Clock::now() - t0);
  std::printf("[ faults  ] Stop() with %d open streams: %.3f s (waking %d threads: %.3f s)\n",
              kStreams, stop_s, kStreams, wake);
  // Under 1 s; TSan serialises the 100 stream threads' exits, allow it 3 s.
  EXPECT_LT(stop_s, (testnet::kTsan ? 3.0 : 1.0) + 3 * wake);
  EXPECT_TRUE(WaitFor([&] { return ended.load() == kStreams; }, 3)) << ended.load() << " ended";
  quit = true;
  drain.join();
  for (int fd : fds) ::close(fd);
  server.reset();
}

}  // namespace
}  // namespace quadlab::faults_test
