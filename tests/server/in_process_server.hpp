// The HTTP fixtures of the server tests: an HttpServer in the test's own process on a free port
// (StartServer; StartInProcessServer with a data folder of the test's own, never the user's),
// httplib request helpers for it (HttpClient, ExpectError), SuiteServer, a fixture with one
// server per test suite and those helpers as static members, and DataDirServerTest, a fixture
// with a server and a data folder per test. Raw-socket requests are in net_support.hpp.
#pragma once

#include <gtest/gtest.h>
#include <httplib.h>

#include <memory>
#include <string>
#include <utility>

#include "codec.hpp"
#include "http_server.hpp"
#include "temp_dir.hpp"

namespace quadlab::testing_support {

/// Starts `opt` on a free port (opt.port is set to 0); a failed start is a test failure with the
/// server's message.
inline std::unique_ptr<HttpServer> StartServer(ServerOptions opt) {
  opt.port = 0;
  auto s = std::make_unique<HttpServer>(std::move(opt));
  std::string err;
  EXPECT_TRUE(s->Start(&err)) << err;
  return s;
}

/// Starts a server with 8 streams and 24 workers (enough for the tests' parallel clients) and
/// `data_dir` as its data folder; a failed start is a test failure with the server's message.
inline std::unique_ptr<HttpServer> StartInProcessServer(const std::string& data_dir) {
  ServerOptions opt;
  opt.max_streams = 8;
  opt.threads = 24;
  opt.data_dir = data_dir;
  return StartServer(std::move(opt));
}

/// httplib requests to 127.0.0.1:port, each on a fresh client with `read_timeout_s` and
/// `headers` on every request; bodies are application/json.
struct HttpClient {
  int port;
  int read_timeout_s{30};
  httplib::Headers headers{};

  httplib::Client Client() const {
    httplib::Client cli("127.0.0.1", port);
    cli.set_read_timeout(read_timeout_s, 0);
    return cli;
  }
  httplib::Result Get(const std::string& path) const { return Client().Get(path.c_str(), headers); }
  httplib::Result Post(const std::string& path, const std::string& body) const {
    return Client().Post(path.c_str(), headers, body, "application/json");
  }
  httplib::Result Put(const std::string& path, const std::string& body) const {
    return Client().Put(path.c_str(), headers, body, "application/json");
  }
  httplib::Result Patch(const std::string& path, const std::string& body) const {
    return Client().Patch(path.c_str(), headers, body, "application/json");
  }
  httplib::Result Delete(const std::string& path) const {
    return Client().Delete(path.c_str(), headers);
  }
  /// GET `path`, expected to answer 200; its body parsed (null if there was no answer).
  Json GetJson(const std::string& path) const {
    auto r = Get(path);
    EXPECT_TRUE(r);
    if (!r) return {};
    EXPECT_EQ(r->status, 200) << path << " " << r->body;
    return Json::parse(r->body);
  }
};

/// `r` is the server's JSON error answer: `status`, Content-Type application/json, a body
/// {"error":{"code":code,"message":"..."}}.
inline void ExpectError(const httplib::Result& r, int status, const std::string& code) {
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  Json j = Json::parse(r->body, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r->body;
  EXPECT_EQ(j["error"]["code"], code) << r->body;
  EXPECT_TRUE(j["error"]["message"].is_string());
}

/// A fixture with one server for the whole suite `Suite` (the CRTP parameter gives each suite
/// its own): Suite::SetUpTestSuite() calls StartSuiteServer(options); the server stops in
/// TearDownTestSuite(). The request helpers are static, with a read timeout of 30 s.
template <class Suite>
class SuiteServer : public ::testing::Test {
 protected:
  static void StartSuiteServer(ServerOptions opt) { server_ = StartServer(std::move(opt)); }
  static void TearDownTestSuite() { server_.reset(); }

  static int Port() { return server_->port(); }
  static HttpClient Http() { return HttpClient{Port()}; }
  static httplib::Client Client() { return Http().Client(); }
  static httplib::Result Get(const std::string& path) { return Http().Get(path); }
  static httplib::Result Post(const std::string& path, const std::string& body) {
    return Http().Post(path, body);
  }
  static httplib::Result Put(const std::string& path, const std::string& body) {
    return Http().Put(path, body);
  }
  static httplib::Result Patch(const std::string& path, const std::string& body) {
    return Http().Patch(path, body);
  }
  static httplib::Result Delete(const std::string& path) { return Http().Delete(path); }
  static Json GetJson(const std::string& path) { return Http().GetJson(path); }
  static void ExpectError(const httplib::Result& r, int status, const std::string& code) {
    testing_support::ExpectError(r, status, code);
  }

  static inline std::unique_ptr<HttpServer> server_;
};

/// A fixture with a fresh data folder (TempDir(tag)) and a server on it per test
/// (StartInProcessServer), and `cli_`, a `ClientT{port}` for it (an HttpClient or one derived
/// from it). A test may restart `server_` on the same `dir_`.
template <class ClientT>
class DataDirServerTest : public ::testing::Test {
 protected:
  explicit DataDirServerTest(const std::string& tag) : dir_(tag) {}
  void SetUp() override {
    server_ = StartInProcessServer(dir_.path());
    cli_ = ClientT{server_->port()};
  }
  TempDir dir_;
  std::unique_ptr<HttpServer> server_;
  ClientT cli_{0};
};

}  // namespace quadlab::testing_support
