// Access control (issue 20, server/auth.*, docs/security.md): the token checks in their order
// (Host 421, Origin 403, token 401, role 403), the viewer role over every route of the route
// table, the cookie flow, /api/health without a token, rate limiting of wrong tokens per client
// address (clients bound to 127.0.0.2 and above), the token never in the access log or in an
// error body, the constant-time compare, and `quadlab serve`'s token sources.
#include "auth.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "codec.hpp"
#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "serve.hpp"
#include "serve_process.hpp"
#include "temp_dir.hpp"

// quadlab::auth_test: a unity build puts several test files in one translation unit.
namespace quadlab::auth_test {
namespace {

using testing_support::TempDir;
using testnet::RawResponse;

constexpr const char* kOp = "operator-token-0123456789abcdef";
constexpr const char* kViewer = "viewer-token-0123456789abcdef";

/// One request from `from` (a 127.x.y.z address) to 127.0.0.1:port; the answer parsed.
RawResponse ExchangeFrom(const char* from, int port, const std::string& request,
                         int timeout_ms = 10000) {
  const int fd = testnet::Connect(port, 0, from);
  if (fd < 0) return {};
  (void)testnet::SendAll(fd, request);
  const std::string raw = testnet::ReadUntil(fd, timeout_ms, [](const std::string& b) {
    const auto head = b.find("\r\n\r\n");
    if (head == std::string::npos) return false;
    const std::string h = testnet::LowerAscii(b.substr(0, head));
    const auto cl = h.find("\r\ncontent-length:");
    if (cl == std::string::npos) return h.find("text/event-stream") != std::string::npos;
    return b.size() >= head + 4 + std::strtoul(h.c_str() + cl + 17, nullptr, 10);
  });
  ::close(fd);
  return testnet::ParseResponse(raw);
}

class Auth : public ::testing::Test {
 protected:
  void StartServer(ServerOptions opt) {
    opt.max_streams = opt.max_streams == ServerOptions{}.max_streams ? 8 : opt.max_streams;
    opt.threads = 48;
    server_ = testing_support::StartServer(opt);
  }
  void SetUp() override {
    ServerOptions opt;
    opt.token = kOp;
    opt.viewer_token = kViewer;
    StartServer(opt);
  }
  int Port() const { return server_->port(); }
  /// Methods with a body get a Content-Length even when it is empty.
  std::string Req(const std::string& method, const std::string& target,
                  const std::string& headers = {}, const std::string& body = {}) const {
    return testnet::Request(Port(), method, target, headers, body, true,
                            method == "POST" || method == "PATCH" || method == "PUT");
  }
  static std::string Bearer(const std::string& t) { return "Authorization: Bearer " + t + "\r\n"; }
  RawResponse Send(const std::string& request, const char* from = "127.0.0.1") const {
    return ExchangeFrom(from, Port(), request);
  }
  static std::string Code(const RawResponse& r) {
    try {
      return Json::parse(r.body)["error"]["code"].get<std::string>();
    } catch (...) {
      return "(no error code: " + r.body.substr(0, 200) + ")";
    }
  }
  /// A route's path with its parameters filled in: the default session, disturbance 1, gain set x.
  static std::string Concrete(const Route& r) {
    std::string p = std::regex_replace(r.path, std::regex(R"(\{id\})"), "default");
    p = std::regex_replace(p, std::regex(R"(\{did\})"), "1");
    return std::regex_replace(p, std::regex(R"(\{name\})"), "x");
  }
  std::unique_ptr<HttpServer> server_;
};

TEST(AuthUnit, TokenEqualsComparesEveryByte) {
  EXPECT_TRUE(TokenEquals("0123456789abcdef", "0123456789abcdef"));
  EXPECT_FALSE(TokenEquals("0123456789abcdef", "1123456789abcdef"));  // first byte
  EXPECT_FALSE(TokenEquals("0123456789abcdef", "0123456789abcdeF"));  // last byte
  EXPECT_FALSE(TokenEquals("0123456789abcdef", "0123456789abcde"));   // a prefix
  EXPECT_FALSE(TokenEquals("0123456789abcde", "0123456789abcdef"));
  EXPECT_FALSE(TokenEquals("", "0123456789abcdef"));
  EXPECT_FALSE(TokenEquals("0123456789abcdef", ""));
  EXPECT_FALSE(TokenEquals(std::string("abc\0def", 7), "abc"));  // a NUL ends nothing
  EXPECT_FALSE(TokenEquals("abc", std::string("abc\0", 4)));  // the length counts, not only bytes
  EXPECT_TRUE(TokenEquals("", ""));
  // Every byte of the longer string is visited, wherever the first difference is: the work
  // done does not tell an attacker how long a prefix was right.
  const std::string t(48, 'a');
  for (std::size_t at : {std::size_t{0}, std::size_t{1}, std::size_t{24}, std::size_t{47}}) {
    std::string g = t;
    g[at] = 'b';
    std::size_t visited = 0;
    EXPECT_FALSE(TokenEqualsCounted(t, g, &visited));
    EXPECT_EQ(visited, 48u) << "difference at " << at;
  }
  std::size_t visited = 0;
  EXPECT_FALSE(TokenEqualsCounted(t, "b", &visited));
  EXPECT_EQ(visited, 48u);
  EXPECT_FALSE(TokenEqualsCounted("b", t + t, &visited));
  EXPECT_EQ(visited, 96u);
}

TEST(AuthUnit, NewTokensAreLongRandomAndValid) {
  const std::string a = NewToken(), b = NewToken();
  EXPECT_EQ(a.size(), 48u);  // 192 bits
  EXPECT_NE(a, b);
  EXPECT_EQ(TokenProblem(a), "");
  EXPECT_NE(TokenProblem(""), "");
  EXPECT_NE(TokenProblem("fifteen-chars.."), "");
  EXPECT_EQ(TokenProblem("sixteen-chars..."), "");
  EXPECT_NE(TokenProblem(std::string(257, 'a')), "");
  EXPECT_NE(TokenProblem("sixteen chars..."), "");  // a blank
  EXPECT_NE(TokenProblem("sixteen-chars..;"), "");  // would end the cookie
}

TEST(AuthUnit, LoopbackAndCookies) {
  EXPECT_TRUE(IsLoopbackBind("127.0.0.1"));
  EXPECT_TRUE(IsLoopbackBind("127.1.2.3"));
  EXPECT_TRUE(IsLoopbackBind("::1"));
  EXPECT_TRUE(IsLoopbackBind("localhost"));
  EXPECT_FALSE(IsLoopbackBind("0.0.0.0"));
  EXPECT_FALSE(IsLoopbackBind("::"));
  EXPECT_FALSE(IsLoopbackBind("192.168.1.5"));
  EXPECT_FALSE(IsLoopbackBind("127.example.com"));
  EXPECT_EQ(TokenCookieName(8080), "quadlab-token-8080");
  EXPECT_EQ(CookieValue("a=1; quadlab-token-8080=xyz; b=2", "quadlab-token-8080"), "xyz");
  EXPECT_EQ(CookieValue("quadlab-token-80800=xyz", "quadlab-token-8080"), "");
  EXPECT_EQ(CookieValue("quadlab-token-9090=xyz", "quadlab-token-8080"), "");
}

TEST(AuthUnit, LimiterCountsDifferentWrongTokensPerClient) {
  using namespace std::chrono;
  FailureLimiter lim(3, seconds(60));
  const auto t0 = FailureLimiter::Clock::now();
  for (int i = 0; i < 10; ++i) lim.Fail("a", "same-wrong-token", t0);
  EXPECT_EQ(lim.RetryAfter("a", t0), 0);  // a stale cookie repeated: counted once
  lim.Fail("a", "second", t0 + seconds(1));
  EXPECT_EQ(lim.RetryAfter("a", t0 + seconds(1)), 0);
  lim.Fail("a", "third", t0 + seconds(2));
  EXPECT_EQ(lim.RetryAfter("a", t0 + seconds(2)), 58);  // until the first is 60 s old
  EXPECT_EQ(lim.RetryAfter("b", t0 + seconds(2)), 0);   // per client
  EXPECT_EQ(lim.RetryAfter("a", t0 + seconds(60)), 0);  // the first one expired
}

TEST(AuthUnit, EveryWriteRouteNeedsTheOperator) {
  SessionManager sessions(SessionOptions{}, 4);
  Api api(sessions, ApiOptions{});
  std::size_t writes = 0;
  for (const Route& r : api.routes()) {
    EXPECT_EQ(r.role, RequiredRole(r.operation_id)) << r.operation_id;
    if (r.method != "GET" && r.operation_id != "analyze") {
      EXPECT_EQ(r.role, Role::kOperator) << r.method << " " << r.path;
      ++writes;
    }
    if (r.method == "GET" && r.operation_id != "dashboard" && r.operation_id != "health") {
      EXPECT_EQ(r.role, Role::kViewer) << r.method << " " << r.path;
    }
  }
  EXPECT_GE(writes, 12u);
  EXPECT_EQ(RequiredRole("someRouteAddedLater"), Role::kOperator);  // safe default
}

TEST(AuthUnit, OpenApiDeclaresTheSchemesRolesAndRefusals) {
  SessionManager sessions(SessionOptions{}, 4);
  Api api(sessions, ApiOptions{});
  const Json doc = Json::parse(api.OpenApiJson());
  EXPECT_EQ(doc["components"]["securitySchemes"]["bearer"]["scheme"], "bearer");
  EXPECT_EQ(doc["components"]["securitySchemes"]["cookie"]["in"], "cookie");
  for (const Route& r : api.routes()) {
    std::string m = r.method;
    for (auto& c : m) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const Json& op = doc["paths"][r.path][m];
    EXPECT_EQ(op["x-quadlab-role"], std::string(RoleName(r.role))) << r.path;
    const Json& res = op["responses"];
    EXPECT_EQ(res.contains("401"), r.role != Role::kNone) << r.method << " " << r.path;
    EXPECT_EQ(res.contains("429"), r.role != Role::kNone) << r.method << " " << r.path;
    EXPECT_EQ(res.contains("403"), r.role == Role::kOperator) << r.method << " " << r.path;
  }
}

// No token: 401 on every route of the table except the open ones; /api/health then says only
// that the server is up.
TEST_F(Auth, NoTokenIsRefusedOnEveryApiRoute) {
  std::size_t checked = 0;
  for (const Route& r : server_->api().routes()) {
    RawResponse a = Send(Req(r.method, Concrete(r), "", r.method == "GET" ? "" : "{}"));
    if (r.role == Role::kNone) {
      EXPECT_EQ(a.status, 200) << r.method << " " << r.path;
      continue;
    }
    EXPECT_EQ(a.status, 401) << r.method << " " << r.path << ": " << a.body;
    EXPECT_EQ(Code(a), "unauthorized") << r.path;
    EXPECT_NE(a.headers["www-authenticate"].find("Bearer"), std::string::npos);
    ++checked;
  }
  EXPECT_GE(checked, 25u);
  EXPECT_EQ(Send(Req("GET", "/api/no-such-route")).status, 401);
  RawResponse h = Send(Req("GET", "/api/health"));
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(Json::parse(h.body), (Json{{"status", "ok"}}));
  RawResponse full = Send(Req("GET", "/api/health", Bearer(kViewer)));
  EXPECT_TRUE(Json::parse(full.body).contains("version")) << full.body;
  EXPECT_TRUE(Json::parse(full.body).contains("sessions"));
}

TEST_F(Auth, WrongEmptyAndOverlongTokensAre401AndNeverEchoed) {
  const std::string wrong = "wrong-token-but-long-enough-0123";
  const std::string overlong(4000, 'q');  // far past any token, within the header caps
  for (const std::string& h :
       {Bearer(wrong), std::string("Authorization: Bearer \r\n"), Bearer(overlong),
        std::string("Authorization: Basic b3BlcmF0b3I=\r\n"), Bearer(std::string(kOp) + "x"),
        Bearer(std::string(kOp).substr(0, 20)),
        "Cookie: " + TokenCookieName(Port()) + "=" + wrong + "\r\n",
        // The right token under another port's cookie name is not this server's cookie.
        "Cookie: " + TokenCookieName(Port() + 1) + "=" + kOp + "\r\n"}) {
    RawResponse a = Send(Req("GET", "/api/sessions", h));
    EXPECT_EQ(a.status, 401) << h.substr(0, 80) << " " << a.body;
    EXPECT_EQ(Code(a), "unauthorized");
    EXPECT_EQ(a.raw.find(wrong), std::string::npos);
    EXPECT_EQ(a.raw.find("qqqqqqqqqqqqqqqq"), std::string::npos);
    EXPECT_EQ(a.raw.find(kOp), std::string::npos);
  }
  // Past httplib's header-line cap (8 KiB) it is refused before any check, not echoed either.
  RawResponse huge = Send(Req("GET", "/api/sessions", Bearer(std::string(20000, 'q'))));
  EXPECT_GE(huge.status, 400);
  EXPECT_LT(huge.status, 500);
  EXPECT_EQ(huge.raw.find("qqqqqqqqqqqqqqqq"), std::string::npos);
  // Bearer is case-insensitive; both tokens work.
  EXPECT_EQ(Send(Req("GET", "/api/sessions", "Authorization: bearer " + std::string(kOp) + "\r\n"))
                .status,
            200);
  EXPECT_EQ(Send(Req("GET", "/api/sessions", Bearer(kViewer))).status, 200);
}

TEST_F(Auth, ChecksRunHostThenOriginThenTokenThenRole) {
  // Host first: a foreign Host is 421 whatever the token.
  const std::string foreign =
      "PATCH /api/sessions/default/params HTTP/1.1\r\nHost: evil.example:" +
      std::to_string(Port()) +
      "\r\nContent-Type: application/json\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{}";
  EXPECT_EQ(Send(foreign).status, 421);
  // Origin second: another site's page is 403 forbidden_origin, with or without a token.
  const std::string evil = "Origin: http://evil.example\r\n";
  EXPECT_EQ(Code(Send(Req("PATCH", "/api/sessions/default/params", evil, "{}"))),
            "forbidden_origin");
  EXPECT_EQ(Code(Send(Req("PATCH", "/api/sessions/default/params", evil + Bearer(kViewer), "{}"))),
            "forbidden_origin");
  // Then the token (401), then the role (403 forbidden_role).
  EXPECT_EQ(Send(Req("PATCH", "/api/sessions/default/params", "", "{}")).status, 401);
  RawResponse v = Send(
      Req("PATCH", "/api/sessions/default/params", Bearer(kViewer), R"({"adrc.roll.beta1": 31})"));
  EXPECT_EQ(v.status, 403);
  EXPECT_EQ(Code(v), "forbidden_role");
  EXPECT_NE(v.body.find("viewer"), std::string::npos) << v.body;
  // The token check comes before the body checks: no token learns nothing about the body.
  EXPECT_EQ(Send(Req("POST", "/api/sessions", "Content-Type: text/plain\r\n")).status, 401);
}

// The viewer on every write route of the table: 403 naming the role, and nothing changed.
TEST_F(Auth, ViewerIsRefusedOnEveryWriteRouteAndChangesNothing) {
  const std::string before_params =
      Send(Req("GET", "/api/sessions/default/params", Bearer(kOp))).body;
  // The sessions as a viewer could change them (time and stream counts move by themselves).
  auto sessions = [&] {
    Json j = Json::parse(Send(Req("GET", "/api/sessions", Bearer(kOp))).body);
    for (auto& s : j) s.erase("t"), s.erase("streams");
    return j;
  };
  const Json before_sessions = sessions();
  const std::string before_disturbances =
      Send(Req("GET", "/api/sessions/default/disturbances", Bearer(kOp))).body;
  const std::string before_gainsets = Send(Req("GET", "/api/gainsets", Bearer(kOp))).body;
  std::size_t writes = 0;
  for (const Route& r : server_->api().routes()) {
    const std::string body = r.operation_id == "patchParams" ? R"({"adrc.roll.beta1": 31})"
                             : r.operation_id == "control"   ? R"({"action": "pause"})"
                                                             : "{}";
    RawResponse a =
        Send(Req(r.method, Concrete(r), Bearer(kViewer), r.method == "GET" ? "" : body));
    if (r.role == Role::kOperator) {
      EXPECT_EQ(a.status, 403) << r.method << " " << r.path << ": " << a.body;
      EXPECT_EQ(Code(a), "forbidden_role") << r.path;
      ++writes;
    } else if (!r.streaming) {
      EXPECT_NE(a.status, 401) << r.path;
      EXPECT_NE(a.status, 403) << r.path;
    }
  }
  EXPECT_GE(writes, 12u);
  EXPECT_EQ(Send(Req("GET", "/api/sessions/default/params", Bearer(kOp))).body, before_params);
  EXPECT_EQ(sessions(), before_sessions);
  EXPECT_EQ(Send(Req("GET", "/api/sessions/default/disturbances", Bearer(kOp))).body,
            before_disturbances);
  EXPECT_EQ(Send(Req("GET", "/api/gainsets", Bearer(kOp))).body, before_gainsets);
  // The operator may.
  EXPECT_EQ(
      Send(Req("PATCH", "/api/sessions/default/params", Bearer(kOp), R"({"adrc.roll.beta1": 31})"))
          .status,
      200);
  const Json who = Json::parse(Send(Req("GET", "/api/whoami", Bearer(kViewer))).body);
  EXPECT_EQ(who["role"], "viewer");
  EXPECT_EQ(who["can_write"], false);
  EXPECT_EQ(who["token_required"], true);
  EXPECT_EQ(Json::parse(Send(Req("GET", "/api/whoami", Bearer(kOp))).body)["role"], "operator");
}

// Who changed what: the change history keeps the role, and the client label when one is given.
TEST_F(Auth, ChangeHistoryRecordsTheRoleAndTheClientLabel) {
  ASSERT_EQ(
      Send(Req("PATCH", "/api/sessions/default/params",
               Bearer(kOp) + "X-QuadLab-Source: bench-script\r\n", R"({"adrc.roll.beta1": 31})"))
          .status,
      200);
  const Json h =
      Json::parse(Send(Req("GET", "/api/sessions/default/params/history", Bearer(kViewer))).body);
  ASSERT_EQ(h["changes"].size(), 1u) << h.dump();
  EXPECT_EQ(h["changes"][0]["source"], "bench-script");
  EXPECT_EQ(h["changes"][0]["role"], "operator");
  // Without a token in force (loopback, no --token): "local".
  ServerOptions open;
  StartServer(open);
  ASSERT_EQ(
      Send(Req("PATCH", "/api/sessions/default/params", "", R"({"adrc.roll.beta1": 31})")).status,
      200);
  const Json l = Json::parse(Send(Req("GET", "/api/sessions/default/params/history")).body);
  ASSERT_EQ(l["changes"].size(), 1u) << l.dump();
  EXPECT_EQ(l["changes"][0]["role"], "local");
  EXPECT_EQ(l["changes"][0]["source"], "api");
}

TEST_F(Auth, LinkSetsAPerPortHttpOnlyStrictCookieAndRedirects) {
  RawResponse a = Send(Req("GET", std::string("/?token=") + kOp + "&session=lab2"));
  EXPECT_EQ(a.status, 303) << a.raw;
  EXPECT_EQ(a.headers["location"], "/?session=lab2");
  const std::string cookie = a.headers["set-cookie"];
  EXPECT_EQ(cookie.rfind(TokenCookieName(Port()) + "=" + kOp + ";", 0), 0u) << cookie;
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  EXPECT_NE(cookie.find("Path=/"), std::string::npos);
  EXPECT_EQ(cookie.find("Secure"), std::string::npos);  // only with --cookie-secure
  EXPECT_EQ(Send(Req("GET", "/?token=" + std::string(kOp))).headers["location"], "/");
  // A wrong token: the same redirect, no cookie (the page then asks for one).
  RawResponse w = Send(Req("GET", "/?token=not-the-token-0123456789"));
  EXPECT_EQ(w.status, 303);
  EXPECT_EQ(w.headers.count("set-cookie"), 0u);
  // The cookie opens the API, its event stream included.
  const std::string c = "Cookie: other=1; " + TokenCookieName(Port()) + "=" + kOp + "\r\n";
  EXPECT_EQ(Json::parse(Send(Req("GET", "/api/whoami", c)).body)["role"], "operator");
  RawResponse sse = Send(Req("GET", "/api/sessions/default/events", c));
  EXPECT_EQ(sse.status, 200) << sse.raw.substr(0, 300);
  EXPECT_NE(sse.headers["content-type"].find("text/event-stream"), std::string::npos);
  EXPECT_EQ(Send(Req("GET", "/api/sessions/default/events")).status, 401);
}

TEST_F(Auth, ViewersCannotTakeTheStreamsKeptForOperators) {
  ServerOptions opt;
  opt.token = kOp;
  opt.viewer_token = kViewer;
  opt.max_streams = 4;  // one kept for operators (max_streams / 4)
  StartServer(opt);
  std::vector<int> open;
  auto open_stream = [&](const char* token) {
    const int fd = testnet::Connect(Port());
    testnet::SendAll(fd, Req("GET", "/api/sessions/default/events", Bearer(token)));
    const std::string head = testnet::ReadUntil(
        fd, 10000, [](const std::string& b) { return b.find("\r\n\r\n") != std::string::npos; });
    open.push_back(fd);
    return testnet::ParseResponse(head).status;
  };
  for (int i = 0; i < 3; ++i) EXPECT_EQ(open_stream(kViewer), 200) << i;
  EXPECT_EQ(open_stream(kViewer), 503);
  EXPECT_EQ(open_stream(kOp), 200);
  for (int fd : open) ::close(fd);
}

// Wrong tokens from one address: 429 with Retry-After after the limit, whatever it presents
// then (a right guess included); other addresses are not affected. Clients bind 127.0.0.2+.
TEST_F(Auth, WrongTokensAreRateLimitedPerClientAddress) {
  ServerOptions opt;
  opt.token = kOp;
  opt.viewer_token = kViewer;
  opt.auth_fail_limit = 3;
  opt.auth_fail_window_ms = 60000;
  opt.access_log = true;
  ::testing::internal::CaptureStderr();
  StartServer(opt);
  const char* a = "127.0.0.2";
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(Send(Req("GET", "/api/sessions",
                       Bearer("wrong-guess-number-" + std::to_string(i) + "-0123456789")),
                   a)
                  .status,
              401);
  RawResponse limited = Send(Req("GET", "/api/sessions", Bearer(kOp)), a);
  EXPECT_EQ(limited.status, 429) << limited.body;
  EXPECT_EQ(Code(limited), "too_many_requests");
  const int retry = std::atoi(limited.headers["retry-after"].c_str());
  EXPECT_GE(retry, 55);
  EXPECT_LE(retry, 60);
  // The open routes too (else /api/health would answer guesses), and the link.
  EXPECT_EQ(Send(Req("GET", "/api/health", Bearer(kOp)), a).status, 429);
  EXPECT_EQ(Send(Req("GET", "/?token=" + std::string(kOp)), a).status, 429);
  // Without a token the address still gets the page and the bare health answer.
  EXPECT_EQ(Send(Req("GET", "/api/health"), a).status, 200);
  // Another address is not limited.
  EXPECT_EQ(Send(Req("GET", "/api/sessions", Bearer(kOp)), "127.0.0.3").status, 200);
  // One wrong token repeated (a stale cookie) is counted once.
  const std::string stale = "Cookie: " + TokenCookieName(Port()) + "=stale-token-0123456789\r\n";
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(Send(Req("GET", "/api/sessions", stale), "127.0.0.4").status, 401) << i;
  EXPECT_EQ(Send(Req("GET", "/api/sessions", Bearer(kOp)), "127.0.0.4").status, 200);
  // The access log names the address and the refusal, never a token (nor the link's query).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the log line follows the answer
  server_.reset();
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("127.0.0.2 GET /api/sessions -> 401"), std::string::npos) << log;
  EXPECT_NE(log.find("127.0.0.2 GET /api/sessions -> 429"), std::string::npos) << log;
  EXPECT_NE(log.find("127.0.0.2 GET / -> 429"), std::string::npos) << log;
  EXPECT_EQ(log.find(kOp), std::string::npos) << log;
  EXPECT_EQ(log.find("wrong-guess"), std::string::npos) << log;
  EXPECT_EQ(log.find("stale-token"), std::string::npos) << log;
  EXPECT_EQ(log.find("token="), std::string::npos) << log;
}

TEST(AuthStart, BeyondLoopbackNeedsAToken) {
  ServerOptions opt;
  opt.port = 0;
  opt.bind = "0.0.0.0";
  HttpServer s(opt);
  std::string err;
  EXPECT_FALSE(s.Start(&err));
  EXPECT_NE(err.find("needs a token"), std::string::npos) << err;
  ServerOptions shortt;
  shortt.port = 0;
  shortt.token = "short";
  HttpServer s2(shortt);
  EXPECT_FALSE(s2.Start(&err));
  EXPECT_NE(err.find("at least 16"), std::string::npos) << err;
}

TEST(ServeTokens, PrecedenceAndTheKeptToken) {
  TempDir dir("quadlab-auth");
  auto resolve = [&](std::vector<std::string> args, const char* env, std::string* error,
                     const std::string& bind = "127.0.0.1") {
    args.push_back("--bind");
    args.push_back(bind);
    ServeArgs a = ParseServeArgs(args);
    EXPECT_EQ(a.error, "");
    ServerOptions opt = a.options;
    opt.data_dir = dir.path();
    return ResolveTokens(a, env, nullptr, &opt, error) ? opt : ServerOptions{};
  };
  std::string err;
  // Loopback, nothing given: no token (as before issue 20), and no file made.
  EXPECT_EQ(resolve({}, nullptr, &err).token, "");
  EXPECT_FALSE(std::filesystem::exists(dir / "token"));
  // Beyond loopback: a token made and kept (0600), the same one at the next start.
  const ServerOptions first = resolve({}, nullptr, &err, "0.0.0.0");
  ASSERT_EQ(first.token.size(), 48u) << err;
  EXPECT_EQ(first.viewer_token.size(), 48u);
  EXPECT_NE(first.token, first.viewer_token);
  struct stat st {};
  ASSERT_EQ(::stat((dir / "token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600);
  ASSERT_EQ(::stat((dir / "viewer-token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600);
  EXPECT_EQ(resolve({}, nullptr, &err, "0.0.0.0").token, first.token);
  // --new-token replaces both.
  const ServerOptions renewed = resolve({"--new-token"}, nullptr, &err, "0.0.0.0");
  EXPECT_NE(renewed.token, first.token);
  EXPECT_NE(renewed.viewer_token, first.viewer_token);
  EXPECT_EQ(resolve({}, nullptr, &err, "0.0.0.0").token, renewed.token);
  // QUADLAB_TOKEN beats the kept one, and turns the token on over loopback.
  EXPECT_EQ(resolve({}, "env-token-0123456789", &err).token, "env-token-0123456789");
  // --token-file beats QUADLAB_TOKEN.
  std::ofstream(dir / "given") << "  file-token-0123456789 \n";
  EXPECT_EQ(resolve({"--token-file", dir / "given"}, "env-token-0123456789", &err).token,
            "file-token-0123456789");
  // --token beats everything.
  EXPECT_EQ(resolve({"--token", "flag-token-0123456789", "--token-file", dir / "given"},
                    "env-token-0123456789", &err)
                .token,
            "flag-token-0123456789");
  // Unusable tokens: refused (exit 2 in ServeMain), with the reason.
  ServeArgs a = ParseServeArgs({"--token-file", dir / "given"});
  std::ofstream(dir / "given") << "short\n";
  ServerOptions opt;
  opt.data_dir = dir.path();
  EXPECT_FALSE(ResolveTokens(a, nullptr, nullptr, &opt, &err));
  EXPECT_NE(err.find("at least 16"), std::string::npos) << err;
  EXPECT_FALSE(ResolveTokens(ParseServeArgs({}), "", nullptr, &opt, &err));
  EXPECT_NE(err.find("QUADLAB_TOKEN"), std::string::npos) << err;
  a = ParseServeArgs({"--token-file", dir / "missing"});
  EXPECT_FALSE(ResolveTokens(a, nullptr, nullptr, &opt, &err));
  EXPECT_NE(err.find("cannot read"), std::string::npos) << err;
}

TEST(ServeTokens, ShortOrEmptyTokenOnTheCommandLineIsABadArgument) {
  for (const char* t : {"", "short", "fifteen-chars.."}) {
    const ServeArgs a = ParseServeArgs({"--token", t});
    EXPECT_NE(a.error.find("--token"), std::string::npos) << t;
    EXPECT_NE(a.error.find(t[0] ? "at least 16" : "empty"), std::string::npos) << a.error;
  }
  EXPECT_NE(ParseServeArgs({"--viewer-token", "short"}).error, "");
  EXPECT_EQ(ParseServeArgs({"--token", "sixteen-chars..."}).error, "");
}

TEST(ServeTokens, ExitStatus2ForAShortToken) {
  const std::string cmd =
      "timeout 20 " + std::string(QUADLAB_BIN) + " serve --port 0 --token short 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
}

// --- the start-up links (issue 20: "usable URLs with a real host, not 0.0.0.0, and the viewer
// link beside") -------------------------------------------------------------------------------

/// The IPv4 addresses of this machine's interfaces.
std::vector<std::string> LocalIpv4() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (::inet_ntop(AF_INET, &in->sin_addr, buf, sizeof buf)) out.emplace_back(buf);
  }
  ::freeifaddrs(list);
  return out;
}

TEST(ServeLinks, LinkHostIsARealHostNeverTheWildcard) {
  auto host = [](const std::string& bind, std::vector<std::string> allowed = {}) {
    ServerOptions o;
    o.bind = bind;
    o.allowed_hosts = std::move(allowed);
    return LinkHost(o);
  };
  // The first --allow-host: the name the Host check accepts, so the link passes it.
  EXPECT_EQ(host("0.0.0.0", {"lab.example", "other.example"}), "lab.example");
  EXPECT_EQ(host("127.0.0.1", {"lab.example"}), "lab.example");
  // A bound address is the link's host; an IPv6 literal in brackets.
  EXPECT_EQ(host("127.0.0.1"), "127.0.0.1");
  EXPECT_EQ(host("localhost"), "127.0.0.1");
  EXPECT_EQ(host("192.168.7.20"), "192.168.7.20");
  EXPECT_EQ(host("fe80::1"), "[fe80::1]");
  // Every interface: an address of this machine beyond loopback (127.0.0.1 only if it has none).
  const std::vector<std::string> mine = LocalIpv4();
  bool beyond = false;
  for (const auto& a : mine) beyond |= a.rfind("127.", 0) != 0;
  for (const char* any : {"0.0.0.0", "::"}) {
    const std::string h = host(any);
    in_addr parsed{};
    ASSERT_EQ(::inet_pton(AF_INET, h.c_str(), &parsed), 1) << any << " -> " << h;
    EXPECT_NE(h, "0.0.0.0");
    EXPECT_NE(std::find(mine.begin(), mine.end(), h), mine.end()) << h << " is not an address here";
    if (beyond)
      EXPECT_NE(h.rfind("127.", 0), 0u) << any << " -> " << h;
    else
      EXPECT_EQ(h, "127.0.0.1");
  }
}

/// The operator and viewer lines `quadlab serve` printed, or "" (see ServeMain).
std::string LinkLine(const std::string& log, const std::string& role) {
  const auto at = log.find("  " + role + " (");
  if (at == std::string::npos) return "";
  return log.substr(at, log.find('\n', at) - at);
}

TEST(ServeLinks, StartUpPrintsTheOperatorAndTheViewerLink) {
  TempDir dir("quadlab-links");
  {  // On loopback with --allow-host: the links use that name.
    auto srv = testproc::ServeProcess::Start(
        QUADLAB_BIN, dir.path(), dir / "a.out",
        {"--token", kOp, "--viewer-token", kViewer, "--allow-host", "lab.example"});
    ASSERT_GT(srv.port(), 0) << srv.Log();
    const std::string base = "http://lab.example:" + std::to_string(srv.port()) + "/?token=";
    const std::string log = srv.Log();
    EXPECT_EQ(LinkLine(log, "operator"), "  operator (may change everything): " + base + kOp)
        << log;
    EXPECT_EQ(LinkLine(log, "viewer"), "  viewer (watch and read only):     " + base + kViewer)
        << log;
  }
  {  // Bound to every interface (a token is then required): never 0.0.0.0 in a link, but the
     // address LinkHost finds, the same in both links.
    auto srv = testproc::ServeProcess::Start(
        QUADLAB_BIN, dir.path(), dir / "b.out",
        {"--bind", "0.0.0.0", "--token", kOp, "--viewer-token", kViewer});
    ASSERT_GT(srv.port(), 0) << srv.Log();
    ServerOptions any;
    any.bind = "0.0.0.0";
    const std::string base =
        "http://" + LinkHost(any) + ":" + std::to_string(srv.port()) + "/?token=";
    const std::string log = srv.Log();
    EXPECT_EQ(log.find("0.0.0.0"), std::string::npos) << log;
    EXPECT_NE(LinkLine(log, "operator").find(base + kOp), std::string::npos) << log;
    EXPECT_NE(LinkLine(log, "viewer").find(base + kViewer), std::string::npos) << log;
  }
  {  // Loopback without a token: no links, and the line says how to turn one on.
    auto srv = testproc::ServeProcess::Start(QUADLAB_BIN, dir.path(), dir / "c.out");
    ASSERT_GT(srv.port(), 0) << srv.Log();
    const std::string log = srv.Log();
    EXPECT_EQ(log.find("?token="), std::string::npos) << log;
    EXPECT_NE(log.find("no token needed"), std::string::npos) << log;
  }
}

}  // namespace
}  // namespace quadlab::auth_test
