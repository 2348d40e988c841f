// Abandoned batch runs (issue 12, item 4, docs/security.md): a batch run whose client went away
// is cancelled and its slot is free at once; a half-closed client still gets its answer; SIGTERM
// cancels running batches and the real binary exits within 2 s.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "serve_process.hpp"
#include "temp_dir.hpp"
#include "timing_support.hpp"

// quadlab::batch_cancel_test: a unity build puts several test files in one translation unit.
namespace quadlab::batch_cancel_test {
namespace {

using Clock = std::chrono::steady_clock;
using testnet::Connect;
using testnet::Exchange;
using testnet::RawResponse;
using testnet::SendAll;
using testtime::Since;

std::string Post(int port, const std::string& target, const std::string& body) {
  return testnet::Request(port, "POST", target, {}, body, false, true);
}

// Long runs: many seconds each even on an idle machine (the budget's limits).
constexpr const char* kLongSweep = R"({"duration":20,"sweep":{"seeds":2000}})";  // 4e7 steps
constexpr const char* kLongRun =  // 2.4e6 steps on one thread, twice with the counterfactual twin
    R"({"duration":60,"dt":0.0001,"sample_period":0.01,"controllers":["pid-adrc","smc","ladrc","pid"],)"
    R"("disturbances":[{"kind":"step","channel":"roll","magnitude":0.1,"start":1}]})";
constexpr const char* kTiny = R"({"duration":0.5})";

/// Seconds until a tiny batch run is answered 200 (not 503: every slot busy), polling every
/// 50 ms; a large number if it never is within `limit` seconds.
double SecondsUntilASlotIsFree(int port, double limit) {
  const auto t0 = Clock::now();
  while (Since(t0) < limit) {
    const RawResponse r = Exchange(port, Post(port, "/api/simulate", kTiny), 10000);
    if (r.status == 200) return Since(t0);
    EXPECT_EQ(r.status, 503) << r.body;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 1e9;
}

/// POSTs `body` to `target`, shuts the sending side (a FIN: the whole request is sent) and reads
/// the chunked answer to its end (`raw` keeps the bytes); status -1 if none came.
RawResponse HalfClosedExchange(int port, const std::string& target, const std::string& body,
                               std::string& raw) {
  const int fd = Connect(port);
  if (fd < 0 || !SendAll(fd, Post(port, target, body))) {
    if (fd >= 0) ::close(fd);
    return {};
  }
  ::shutdown(fd, SHUT_WR);
  raw = testnet::ReadUntil(fd, 120000, [](const std::string& b) {
    return b.size() >= 5 && b.compare(b.size() - 5, 5, "0\r\n\r\n") == 0;
  });
  ::close(fd);
  return testnet::ParseResponse(raw);
}

class BatchCancel : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions opt;
    opt.max_streams = 4;
    opt.threads = 16;
    opt.max_concurrent_batches = 1;
    opt.batch_commit_ms = 200;  // the padded answer even for a run of a second
    server_ = testing_support::StartServer(opt);
  }
  int Port() const { return server_->port(); }
  std::unique_ptr<HttpServer> server_;
};

// The issue: after sweeps whose clients disconnected at 1.5 s, the batch slots stayed busy
// (503) for at least 36 s. Now a new batch gets the slot within ~1 s of the disconnect: the
// padding write fails, the run is cancelled, the core stops within a few thousand steps.
TEST_F(BatchCancel, ADisconnectedSweepFreesItsSlotAtOnce) {
  // (The single run's cancellation is checked through the handler in
  // SimulateCancel.SetFlagCancelsSweepsAndSingleRuns and at shutdown below.)
  for (const char* body : {kLongSweep}) {
    SCOPED_TRACE(body);
    const int fd = Connect(Port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, Post(Port(), "/api/simulate", body)));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    // The slot is taken (the run is long)...
    const RawResponse busy = Exchange(Port(), Post(Port(), "/api/simulate", kTiny));
    ASSERT_EQ(busy.status, 503) << busy.body;
    ::close(fd);  // ... and its client goes away (a normal close: only a FIN)
    const double s = SecondsUntilASlotIsFree(Port(), 15);
    std::printf("[ cancel  ] slot free %.2f s after the client closed\n", s);
    EXPECT_LT(s, 2.0) << "the abandoned run kept its slot";
  }
}

// Item 6 with item 4: a client that sent its whole request and shut its sending side (FIN)
// still wants the answer: the run is not cancelled on EOF, the padded answer is valid JSON.
TEST_F(BatchCancel, AHalfClosedClientGetsItsWholePaddedAnswer) {
  const std::string body = R"({"duration":10,"sweep":{"seeds":240}})";  // >> 1 s of work
  std::string raw;
  RawResponse r = HalfClosedExchange(Port(), "/api/simulate", body, raw);
  ASSERT_EQ(r.status, 200) << raw.substr(0, 300);
  EXPECT_EQ(r.headers["transfer-encoding"], "chunked") << "the run was short: no padding tested";
  ASSERT_FALSE(r.body.empty());
  EXPECT_EQ(r.body.front(), ' ');  // the padding
  const Json j = Json::parse(r.body, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.body.substr(0, 200);
  EXPECT_EQ(j["members"].size(), 240u);
}

// The same for a CSV answer (`?format=csv`), which has no white space to spare: its first
// line (the column names, known before the run) goes out a byte at a time while it computes.
TEST_F(BatchCancel, ADisconnectedCsvRunFreesItsSlotAtOnce) {
  const int fd = Connect(Port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, Post(Port(), "/api/simulate?format=csv", kLongRun)));
  // (Closed early: the run takes about 2.5 s on an idle machine, the budget's limit.)
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const RawResponse busy = Exchange(Port(), Post(Port(), "/api/simulate", kTiny));
  ASSERT_EQ(busy.status, 503) << "the run should still hold the slot: " << busy.body;
  ::close(fd);
  const double s = SecondsUntilASlotIsFree(Port(), 30);
  std::printf("[ cancel  ] CSV: slot free %.2f s after the client closed\n", s);
  EXPECT_LT(s, 2.0) << "the abandoned CSV run kept its slot";
}

// A half-closed client of a CSV run gets the whole answer, byte for byte what an unpadded
// answer is (the same request through a server that never pads).
TEST_F(BatchCancel, AHalfClosedClientGetsTheWholeCsvAnswer) {
  // 1.2e6 steps, twice (4e5 under the sanitizers, several times slower): >> the 200 ms before
  // the answer is committed.
  const std::string body =
      std::string(R"({"duration":)") + (testnet::kSanitized ? "10" : "30") +
      R"(,"dt":0.0001,"sample_period":0.05,"controllers":["pid-adrc","smc","ladrc","pid"]})";
  std::string raw;
  RawResponse r = HalfClosedExchange(Port(), "/api/simulate?format=csv", body, raw);
  ASSERT_EQ(r.status, 200) << raw.substr(0, 300);
  EXPECT_EQ(r.headers["transfer-encoding"], "chunked") << "the run was short: nothing trickled";
  EXPECT_EQ(r.headers["content-type"].rfind("text/csv", 0), 0u) << r.headers["content-type"];

  ServerOptions opt;
  opt.batch_commit_ms = 600000;  // never pads
  auto plain = testing_support::StartServer(opt);
  RawResponse want =
      Exchange(plain->port(), Post(plain->port(), "/api/simulate?format=csv", body), 120000);
  ASSERT_EQ(want.status, 200);
  EXPECT_TRUE(want.headers["transfer-encoding"].empty());
  ASSERT_GT(want.body.size(), 10000u);
  EXPECT_TRUE(r.body == want.body) << "sizes " << r.body.size() << " vs " << want.body.size()
                                   << "; starts: " << r.body.substr(0, 120);
}

// --- SIGTERM, against the binary ---------------------------------------------------------------

// The issue: SIGTERM waited for a running batch (11 s; over 60 s for a dt = 1e-4 sweep). Both
// slots busy, one with a JSON sweep (padded) and one with a CSV run (never padded: only the
// shutdown's cancel stops it), clients still connected: the server exits within 2 s.
TEST(BatchShutdown, SigtermCancelsRunningBatchesAndExitsWithinTwoSeconds) {
  if (testnet::kSanitized) GTEST_SKIP() << "timing target: Release only";
  testing_support::TempDir data("quadlab_batch_sigterm");
  auto srv = testproc::ServeProcess::Start(QUADLAB_BINARY, data.path(), data / "serve.out");
  ASSERT_GT(srv.port(), 0) << "no port line from quadlab serve: " << srv.Log();
  const int a = Connect(srv.port()), b = Connect(srv.port());
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  SendAll(a, Post(srv.port(), "/api/simulate", kLongSweep));
  SendAll(b, Post(srv.port(), "/api/simulate?format=csv", kLongRun));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const RawResponse busy = Exchange(srv.port(), Post(srv.port(), "/api/simulate", kTiny));
  EXPECT_EQ(busy.status, 503) << "both batch slots should be busy: " << busy.body;

  const auto t0 = Clock::now();
  ASSERT_TRUE(srv.Signal(SIGTERM));
  const int st = srv.WaitExit(30);
  const double exit_s = Since(t0);
  std::printf("[ cancel  ] SIGTERM to exit with two batches running: %.3f s\n", exit_s);
  ::close(a);
  ::close(b);
  ASSERT_NE(st, -1) << "quadlab serve did not exit within 30 s of SIGTERM";
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  EXPECT_LT(exit_s, 2.0);
}

}  // namespace
}  // namespace quadlab::batch_cancel_test
