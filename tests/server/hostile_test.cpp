// Hostile clients that the corpus of bad_input_test.cpp missed (issue 12, docs/security.md):
// Range amplification, a second server on the same port, port-less Origin/Host. Each test
// starts its own server on 127.0.0.1 and speaks raw HTTP/1.1 over sockets (net_support.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "serve.hpp"
#include "temp_dir.hpp"

// quadlab::hostile_test: a unity build puts several test files in one translation unit.
namespace quadlab::hostile_test {
namespace {

namespace fs = std::filesystem;
using testnet::Exchange;
using testnet::RawResponse;

/// A server with a web root of its own (index.html of a known size), on a free port.
class Hostile : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "web");
    std::ofstream(dir_ / "web" / "index.html") << kIndex;
    ServerOptions opt;
    opt.web_root = (dir_ / "web").string();
    opt.max_streams = 8;
    opt.threads = 32;
    server_ = testing_support::StartServer(opt);
  }
  void TearDown() override { server_.reset(); }  // the folder goes with the fixture
  int Port() const { return server_->port(); }
  std::string Req(const std::string& method, const std::string& target,
                  const std::string& headers = {}, const std::string& body = {}) const {
    return testnet::Request(Port(), method, target, headers, body);
  }
  RawResponse Send(const std::string& request, int timeout_ms = 30000) const {
    return Exchange(Port(), request, timeout_ms);
  }

  static constexpr const char* kIndex = "<!doctype html><title>hostile</title>0123456789\n";
  testing_support::TempDir tmp_{"quadlab-hostile"};
  fs::path dir_{tmp_.path()};
  std::unique_ptr<HttpServer> server_;
};

std::string ManyRanges(int n) {
  std::string h = "Range: bytes=";
  for (int i = 0; i < n; ++i) h += i ? ",0-" : "0-";
  return h + "\r\n";
}

// Item 1: httplib applied Range to API answers (Range: bytes=0-5 on /api/health answered
// `{"stat`) and built multi-range answers in memory, one copy of the body per range.
TEST_F(Hostile, ApiAnswersIgnoreRange) {
  RawResponse r = Send(Req("GET", "/api/health", "Range: bytes=0-5\r\n"));
  EXPECT_EQ(r.status, 200) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers.count("content-range"), 0u);
  EXPECT_FALSE(Json::parse(r.body, nullptr, false).is_discarded()) << r.body;

  r = Send(Req("GET", "/api/sessions/default/history", ManyRanges(40)));
  EXPECT_EQ(r.status, 200) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers.count("content-range"), 0u);
  EXPECT_EQ(r.headers["content-type"], "application/json");
  EXPECT_FALSE(Json::parse(r.body, nullptr, false).is_discarded()) << r.body.substr(0, 200);

  r = Send(Req("POST", "/api/simulate", ManyRanges(3), R"({"duration":1})"));
  EXPECT_EQ(r.status, 200) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers.count("content-range"), 0u);
  EXPECT_FALSE(Json::parse(r.body, nullptr, false).is_discarded()) << r.body.substr(0, 200);

  // Errors too: a 404 is a whole JSON body, never a slice of one.
  r = Send(Req("GET", "/nope.js", "Range: bytes=0-3\r\n"));
  EXPECT_EQ(r.status, 404) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers.count("content-range"), 0u);
  EXPECT_FALSE(Json::parse(r.body, nullptr, false).is_discarded()) << r.body;
}

TEST_F(Hostile, StaticFilesHonourOneRangeAndIgnoreSeveral) {
  const std::string index = kIndex;
  RawResponse r = Send(Req("GET", "/index.html", "Range: bytes=0-4\r\n"));
  EXPECT_EQ(r.status, 206) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers["content-range"], "bytes 0-4/" + std::to_string(index.size()));
  EXPECT_EQ(r.body, index.substr(0, 5));
  r = Send(Req("GET", "/index.html", "Range: bytes=0-4,6-9\r\n"));
  EXPECT_EQ(r.status, 200) << r.raw.substr(0, 300);
  EXPECT_EQ(r.headers.count("content-range"), 0u);
  EXPECT_EQ(r.body, index);
}

// Memory bound: a header of 200 "0-" ranges on a ~1 MB answer asked for 200 copies of it.
TEST_F(Hostile, RangeHeadersCannotAmplifyMemory) {
  const std::string spec = R"({"duration":10,"controllers":["pid-adrc","smc"]})";
  const RawResponse plain = Send(Req("POST", "/api/simulate", "", spec));
  ASSERT_EQ(plain.status, 200);
  ASSERT_GT(plain.body.size(), 1000000u);
  const long before = testnet::RssKiB();
  for (int i = 0; i < 3; ++i) {
    const RawResponse r = Send(Req("POST", "/api/simulate", ManyRanges(200), spec));
    EXPECT_EQ(r.status, 200);
    EXPECT_LT(r.raw.size(), plain.raw.size() + 4096) << "a Range header multiplied the answer";
  }
  const long grown_mb = (testnet::RssKiB() - before) / 1024;
  std::printf("[ memory  ] RSS +%ld MB after 3 x 200 ranges on a %zu-byte answer\n", grown_mb,
              plain.body.size());
  if (!testnet::kSanitized) {
    EXPECT_LT(grown_mb, 50);
  }
}

// Item 9: httplib's default socket options set SO_REUSEPORT, so a second server on the same
// port started silently and the kernel split the connections between the two.
TEST_F(Hostile, SecondServerOnTheSamePortFailsWithAddressInUse) {
  ServerOptions opt;
  opt.port = Port();
  opt.max_streams = 2;
  opt.threads = 4;
  opt.create_default = false;
  HttpServer second(opt);
  std::string err;
  ASSERT_FALSE(second.Start(&err)) << "a second server bound the same port";
  EXPECT_NE(err.find("address already in use"), std::string::npos) << err;
  // `quadlab serve` on that port exits 2 (on a thread of its own: ServeMain blocks signals in
  // the thread that calls it).
  int rc = -1;
  std::thread t([&] {
    // Its own --data: never the user's ~/.local/share/quadlab (the store opens before the bind).
    rc = ServeMain({"--port", std::to_string(Port()), "--web-root", (dir_ / "web").string(),
                    "--data", (dir_ / "data").string()});
  });
  t.join();
  EXPECT_EQ(rc, 2);
  // Every connection still reaches the first server (one session list for all of them).
  for (int i = 0; i < 6; ++i) {
    const RawResponse r = Send(Req("POST", "/api/sessions", "", R"({"realtime":false})"));
    ASSERT_EQ(r.status, 201) << r.raw.substr(0, 300);
  }
  const RawResponse list = Send(Req("GET", "/api/sessions"));
  EXPECT_EQ(Json::parse(list.body).size(), 7u) << list.body.substr(0, 300);
}

// Item 3 (and the Host half of item 7): "http://localhost" means port 80; on another port it
// is another origin, any page on port 80 of this machine.
TEST_F(Hostile, OriginAndHostWithoutPortMeanPort80) {
  ServerOptions opt;
  for (const char* o : {"http://localhost", "http://127.0.0.1", "http://[::1]"}) {
    EXPECT_FALSE(HttpServer::OriginAllowed(o, opt, 8080)) << o;
    EXPECT_TRUE(HttpServer::OriginAllowed(o, opt, 80)) << o;
    EXPECT_FALSE(HttpServer::OriginAllowed(std::string(o) + ":80", opt, 8080)) << o;
    const std::string host = std::string(o).substr(7);
    EXPECT_FALSE(HttpServer::HostAllowed(host, opt, 8080)) << host;
    EXPECT_TRUE(HttpServer::HostAllowed(host, opt, 80)) << host;
  }
  EXPECT_FALSE(HttpServer::OriginAllowed("http://localhost:", opt, 8080));
  EXPECT_FALSE(HttpServer::HostAllowed("localhost:", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("http://localhost:08080", opt, 8080));

  auto ids = [&] {
    std::vector<std::string> v;
    for (const auto& s : Json::parse(Send(Req("GET", "/api/sessions")).body)) v.push_back(s["id"]);
    return v;
  };
  const auto before = ids();
  for (const char* o : {"http://localhost", "http://127.0.0.1", "http://[::1]"}) {
    const RawResponse r = Send(Req("POST", "/api/sessions", std::string("Origin: ") + o + "\r\n",
                                   R"({"realtime":false})"));
    EXPECT_EQ(r.status, 403) << o << " " << r.raw.substr(0, 300);
  }
  for (const char* h : {"localhost", "127.0.0.1", "[::1]"}) {
    const RawResponse r = Send("GET /api/health HTTP/1.1\r\nHost: " + std::string(h) +
                               "\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(r.status, 421) << h << " " << r.raw.substr(0, 300);
  }
  EXPECT_EQ(ids(), before);
}

}  // namespace
}  // namespace quadlab::hostile_test
