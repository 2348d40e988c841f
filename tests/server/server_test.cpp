// Integration tests: an in-process server on a free port, driven by httplib's client.
#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

#include "api.hpp"
#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "timing_support.hpp"

// quadlab::server_test: a unity build puts several test files in one translation unit.
namespace quadlab::server_test {
namespace {

using Clock = std::chrono::steady_clock;

struct SseEvent {
  std::string event, id, data;
  Clock::time_point at;
};

/// Reads an SSE stream until `done(events)` says so or `seconds` pass (checked on every chunk;
/// heartbeats guarantee chunks).
std::vector<SseEvent> ReadEvents(int port, const std::string& path, double seconds,
                                 const std::function<bool(const std::vector<SseEvent>&)>& done = {},
                                 int* status = nullptr) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(5, 0);
  std::vector<SseEvent> events;
  std::string buf;
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  auto res = cli.Get(path, [&](const char* data, std::size_t n) {
    buf.append(data, n);
    std::size_t end;
    while ((end = buf.find("\n\n")) != std::string::npos) {
      std::string block = buf.substr(0, end);
      buf.erase(0, end + 2);
      SseEvent e;
      e.at = Clock::now();
      std::stringstream ss(block);
      std::string line;
      while (std::getline(ss, line)) {
        if (line.rfind("event: ", 0) == 0)
          e.event = line.substr(7);
        else if (line.rfind("id: ", 0) == 0)
          e.id = line.substr(4);
        else if (line.rfind("data: ", 0) == 0)
          e.data = line.substr(6);
      }
      if (!e.event.empty()) events.push_back(std::move(e));
    }
    if (done && done(events)) return false;
    return Clock::now() < deadline;
  });
  if (status) *status = res ? res->status : (res.error() == httplib::Error::Canceled ? 200 : -1);
  return events;
}

/// Sends raw bytes, returns what the server answers (until it closes, the body's closing "}}"
/// has come, or 2 s pass).
std::string RawExchange(int port, const std::string& request) {
  const int fd = testnet::Connect(port);
  if (fd < 0) return {};
  (void)testnet::SendAll(fd, request);
  std::string out = testnet::ReadUntil(fd, 2000, [](const std::string& b) {
    const auto head = b.find("\r\n\r\n");
    return head != std::string::npos && b.find("}}", head) != std::string::npos;
  });
  ::close(fd);
  return out;
}

class ServerTest : public testing_support::SuiteServer<ServerTest> {
 protected:
  static void SetUpTestSuite() {
    ServerOptions opt;
    opt.max_streams = 8;
    opt.threads = 32;
    opt.max_sessions = 12;
    opt.session.max_disturbances = 8;
    StartSuiteServer(opt);
  }

  /// Creates a session and returns its id (deleted by the caller when it matters).
  static std::string CreateSession(const std::string& body) {
    auto r = Post("/api/sessions", body);
    EXPECT_TRUE(r);
    if (!r) return {};
    EXPECT_EQ(r->status, 201) << r->body;
    return Json::parse(r->body)["id"];
  }
};

// --- plain endpoints --------------------------------------------------------------------------

TEST_F(ServerTest, HealthScenariosControllers) {
  Json h = GetJson("/api/health");
  EXPECT_EQ(h["status"], "ok");
  EXPECT_TRUE(h["version"].is_string());
  Json s = GetJson("/api/scenarios");
  ASSERT_TRUE(s.is_array());
  std::set<std::string> ids;
  for (const auto& x : s) ids.insert(x["id"]);
  EXPECT_TRUE(ids.count("paper-4.1"));
  EXPECT_TRUE(ids.count("paper-4.2"));
  Json c = GetJson("/api/controllers");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0]["id"], "pid-adrc");
  EXPECT_EQ(GetJson("/api/params").size(), ParamTable().size());
}

// Without a web root the server answers / with its placeholder page (not an empty 200).
TEST_F(ServerTest, PlaceholderPageWithoutAWebRoot) {
  auto r = Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type").rfind("text/html", 0), 0u);
  EXPECT_NE(r->body.find("<h1>QuadLab</h1>"), std::string::npos) << r->body;
}

std::string ReadSourceFile(const std::string& rel) {
  std::ifstream f(std::string(QUADLAB_SOURCE_DIR) + "/" + rel, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// With the web root of `quadlab serve`, / is the dashboard's index.html byte for byte, and the
// module it loads and its stylesheet come with their own content types.
TEST(Dashboard, DashboardIsServed) {
  ServerOptions opt;
  opt.port = 0;
  opt.web_root = std::string(QUADLAB_SOURCE_DIR) + "/web";
  HttpServer server(opt);
  std::string err;
  ASSERT_TRUE(server.Start(&err)) << err;
  httplib::Client cli("127.0.0.1", server.port());
  cli.set_read_timeout(30, 0);
  struct File {
    const char *url, *path, *type;
  };
  for (const File& f : {File{"/", "web/index.html", "text/html"},
                        File{"/js/main.js", "web/js/main.js", "text/javascript"},
                        File{"/style.css", "web/style.css", "text/css"}}) {
    const std::string want = ReadSourceFile(f.path);
    ASSERT_GT(want.size(), 100u) << f.path;
    auto r = cli.Get(f.url);
    ASSERT_TRUE(r) << f.url;
    EXPECT_EQ(r->status, 200) << f.url;
    EXPECT_EQ(r->get_header_value("Content-Type").rfind(f.type, 0), 0u)
        << f.url << ": " << r->get_header_value("Content-Type");
    EXPECT_TRUE(r->body == want) << f.url << ": " << r->body.size() << " bytes, file has "
                                 << want.size();
  }
  EXPECT_NE(ReadSourceFile("web/index.html").find("/js/main.js"), std::string::npos);
  server.Stop();
}

// httplib would brotli-compress JSON and JavaScript for a browser (seconds per megabyte): the
// server refuses to compress at all, it only talks over loopback.
TEST_F(ServerTest, ResponsesAreNotCompressedEvenWhenTheClientAcceptsIt) {
  const std::string host = "Host: 127.0.0.1:" + std::to_string(Port()) + "\r\n";
  const std::string reply =
      RawExchange(Port(), "GET /api/scenarios HTTP/1.1\r\n" + host +
                              "Accept-Encoding: gzip, deflate, br\r\nConnection: close\r\n\r\n");
  ASSERT_NE(reply.find("200 OK"), std::string::npos) << reply.substr(0, 200);
  const std::string head = reply.substr(0, reply.find("\r\n\r\n"));
  EXPECT_EQ(head.find("Content-Encoding"), std::string::npos) << head;
  EXPECT_NE(reply.find("paper-4.1"), std::string::npos);  // plain JSON in the body
}

TEST_F(ServerTest, OpenApiListsEveryRouteAndParameter) {
  Json doc = GetJson("/api/openapi.json");
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  for (const Route& r : server_->api().routes()) {
    std::string m = r.method;
    for (auto& ch : m) ch = static_cast<char>(std::tolower(ch));
    ASSERT_TRUE(doc["paths"].contains(r.path)) << r.path;
    EXPECT_TRUE(doc["paths"][r.path].contains(m)) << r.method << " " << r.path;
  }
  const Json& props = doc["components"]["schemas"]["ParamPatch"]["properties"];
  for (const auto& p : ParamTable()) EXPECT_TRUE(props.contains(p.key)) << p.key;
  // And every documented path/method is actually routed (not 404/405 for lack of a route).
  std::size_t ops = 0;
  for (const auto& [path, methods] : doc["paths"].items()) ops += methods.size();
  EXPECT_EQ(ops, server_->api().routes().size());
}

TEST_F(ServerTest, UnknownRouteAndMethodAreJsonErrors) {
  ExpectError(Get("/api/nope"), 404, "not_found");
  ExpectError(Get("/api/sessions/nope"), 404, "not_found");
  ExpectError(Delete("/api/health"), 405, "method_not_allowed");
}

// --- sessions ---------------------------------------------------------------------------------

TEST_F(ServerTest, SessionLifecycle) {
  const std::string id =
      CreateSession(R"({"scenario":"paper-4.2","controllers":["pid-adrc","smc"],"seed":3})");
  Json list = GetJson("/api/sessions");
  bool found = false;
  for (const auto& s : list) found = found || s["id"] == id;
  EXPECT_TRUE(found);
  Json snap = GetJson("/api/sessions/" + id);
  EXPECT_EQ(snap["session"], id);
  EXPECT_EQ(snap["scenario"], "paper-4.2");
  EXPECT_EQ(snap["vehicles"].size(), 2u);
  EXPECT_EQ(snap["vehicles"][1]["controller"], "smc");
  auto d = Delete("/api/sessions/" + id);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->status, 200);
  ExpectError(Get("/api/sessions/" + id), 404, "not_found");
  ExpectError(Delete("/api/sessions/" + id), 404, "not_found");
}

TEST_F(ServerTest, SessionErrors) {
  ExpectError(Delete("/api/sessions/default"), 409, "conflict");
  ExpectError(Post("/api/sessions", R"({"controllers":["warp"]})"), 422, "invalid");
  ExpectError(Post("/api/sessions", R"({"colour":"red"})"), 400, "bad_request");
  ExpectError(Post("/api/sessions", R"({"seed":"x"})"), 400, "bad_type");
  ExpectError(Post("/api/sessions", "{nope"), 400, "bad_json");
  ExpectError(Post("/api/sessions", R"({"params":{"adrc.roll.beta1":-1}})"), 422, "invalid_params");
  const std::string id = CreateSession(R"({"id":"named-1","realtime":false})");
  EXPECT_EQ(id, "named-1");
  ExpectError(Post("/api/sessions", R"({"id":"named-1"})"), 409, "conflict");
  Delete("/api/sessions/named-1");
}

TEST_F(ServerTest, SessionLimitGives503) {
  std::vector<std::string> ids;
  for (int i = 0; i < 20; ++i) {
    auto r = Post("/api/sessions", R"({"realtime":false})");
    ASSERT_TRUE(r);
    if (r->status == 503) {
      ExpectError(r, 503, "limit_reached");
      break;
    }
    ASSERT_EQ(r->status, 201);
    ids.push_back(Json::parse(r->body)["id"]);
  }
  EXPECT_LT(ids.size(), 20u);
  EXPECT_EQ(GetJson("/api/health")["status"], "ok");
  for (const auto& id : ids) Delete("/api/sessions/" + id);
}

// --- params, reference, disturbances, control ------------------------------------------------

TEST_F(ServerTest, PatchParamsIsAllOrNothing) {
  const std::string id = CreateSession(R"({"realtime":false})");
  const std::string base = "/api/sessions/" + id + "/params";
  auto value = [&](const std::string& key) {
    for (const auto& p : GetJson(base))
      if (p["key"] == key) return p["value"].get<double>();
    ADD_FAILURE() << key;
    return 0.0;
  };
  const double before = value("adrc.roll.beta2");
  auto bad = Patch(base, R"({"adrc.roll.beta2": 350, "adrc.roll.beta1": -5, "nope": 1})");
  ExpectError(bad, 422, "invalid_params");
  Json err = Json::parse(bad->body)["error"];
  EXPECT_EQ(err["errors"].size(), 2u);
  EXPECT_EQ(value("adrc.roll.beta2"), before);  // nothing changed
  auto ok = Patch(base, R"({"adrc.roll.beta2": 350, "adrc.roll.beta1": 40})");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(value("adrc.roll.beta2"), 350);
  EXPECT_EQ(value("adrc.roll.beta1"), 40);
  ExpectError(Patch(base, "[]"), 400, "bad_type");
  ExpectError(Patch("/api/sessions/zzz/params", "{}"), 404, "not_found");
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, ReferenceSubsetKeepsOtherAxes) {
  const std::string id = CreateSession(R"({"realtime":false})");
  auto r = Post("/api/sessions/" + id + "/reference", R"({"z": 2.5})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  Json snap = GetJson("/api/sessions/" + id);
  EXPECT_DOUBLE_EQ(snap["reference"]["z"], 2.5);
  EXPECT_DOUBLE_EQ(snap["reference"]["x"], 4.0);  // paper-4.1 target kept
  ExpectError(Post("/api/sessions/" + id + "/reference", R"({"z": "high"})"), 400, "bad_type");
  ExpectError(Post("/api/sessions/" + id + "/reference", R"({"z": 1e7})"), 422, "out_of_range");
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, DisturbancesAddListDeleteClearAndLimit) {
  const std::string id = CreateSession(R"({"realtime":false})");
  const std::string base = "/api/sessions/" + id + "/disturbances";
  auto a = Post(base, R"({"kind":"step","channel":"roll","magnitude":1,"start":0.5})");
  ASSERT_TRUE(a);
  ASSERT_EQ(a->status, 201) << a->body;
  const auto did = Json::parse(a->body)["id"].get<std::uint64_t>();
  Json list = GetJson(base);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["kind"], "step");
  EXPECT_TRUE(list[0]["duration"].is_null());
  ExpectError(Post(base, R"({"kind":"step"})"), 422, "invalid");
  ExpectError(Post(base, R"({"kind":"step","channel":"roll","duration":-1})"), 422, "out_of_range");
  ExpectError(Delete(base + "/999"), 404, "not_found");
  auto d = Delete(base + "/" + std::to_string(did));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->status, 200);
  EXPECT_EQ(GetJson(base).size(), 0u);
  for (int i = 0; i < 8; ++i)
    ASSERT_EQ(Post(base, R"({"kind":"sine","channel":"x"})")->status, 201);
  ExpectError(Post(base, R"({"kind":"sine","channel":"x"})"), 503, "limit_reached");
  auto c = Delete(base);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, 200);
  EXPECT_EQ(GetJson(base).size(), 0u);
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, HealthHasAnInstanceIdAndTheTimeScaleLimits) {
  Json h = GetJson("/api/health");
  ASSERT_TRUE(h["instance"].is_string());
  EXPECT_EQ(h["instance"].get<std::string>().size(), 16u);
  EXPECT_EQ(GetJson("/api/health")["instance"], h["instance"]);  // stable while it runs
  EXPECT_EQ(h["limits"]["time_scale"]["min"], 0.1);
  EXPECT_EQ(h["limits"]["time_scale"]["max"], 10);
  // Another server process (here: another Api) has another id.
  SessionManager sessions(SessionOptions{}, 2);
  Api other(sessions, ApiOptions{});
  ApiRequest q;
  q.method = "GET";
  q.path = "/api/health";
  std::string other_id;
  for (const auto& r : other.routes())
    if (r.path == "/api/health") other_id = Json::parse(r.handler(q).body)["instance"];
  EXPECT_EQ(other_id.size(), 16u);
  EXPECT_NE(other_id, h["instance"]);
}

TEST_F(ServerTest, DisturbanceStateScheduledActiveFinishedAndImpulseIsOneShot) {
  const std::string id = CreateSession(R"({"realtime":false})");
  const std::string base = "/api/sessions/" + id;
  ASSERT_EQ(Post(base + "/disturbances", R"({"kind":"impulse","channel":"roll","magnitude":0.5})")
                ->status,
            201);
  ASSERT_EQ(
      Post(base + "/disturbances", R"({"kind":"gust","channel":"x","start":0.05,"duration":0.1})")
          ->status,
      201);
  ASSERT_EQ(Post(base + "/disturbances", R"({"kind":"step","channel":"yaw","start":1})")->status,
            201);
  auto by_kind = [&](const std::string& kind) {
    for (const auto& d : GetJson(base + "/disturbances"))
      if (d["kind"] == kind) return d;
    return Json();
  };
  EXPECT_EQ(by_kind("gust")["state"], "scheduled");
  EXPECT_EQ(by_kind("step")["state"], "scheduled");
  ASSERT_EQ(Post(base + "/control", R"({"action":"step","steps":100})")->status, 200);  // t = 0.1
  Json imp = by_kind("impulse");
  EXPECT_EQ(imp["state"], "finished") << imp;
  EXPECT_FALSE(imp["active"]);
  EXPECT_TRUE(imp["remaining"].is_null());
  EXPECT_EQ(imp["end"], imp["start"]);
  Json gust = by_kind("gust");
  EXPECT_EQ(gust["state"], "active") << gust;
  EXPECT_NEAR(gust["remaining"].get<double>(), 0.05, 1e-6);
  ASSERT_EQ(Post(base + "/control", R"({"action":"step","steps":100})")->status, 200);  // t = 0.2
  EXPECT_EQ(by_kind("gust")["state"], "finished");
  EXPECT_NEAR(by_kind("gust")["end"].get<double>(), 0.15, 1e-9);
  EXPECT_EQ(by_kind("step")["state"], "scheduled");
  EXPECT_TRUE(by_kind("step")["end"].is_null());
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, ResetIfUnusedOnlyResetsASessionNobodyUses) {
  const std::string id = CreateSession(R"({"time_scale":4})");
  const std::string base = "/api/sessions/" + id;
  auto session_info = [&]() {
    for (const auto& s : GetJson("/api/sessions"))
      if (s["id"] == id) return s;
    return Json();
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Json info = session_info();
  EXPECT_FALSE(info["touched"]);
  ASSERT_GT(info["t"].get<double>(), 0.1);
  // Never read, never changed, no stream: reset, and that reset is not a change.
  auto r = Post(base + "/control", R"({"action":"reset","if_unused":true})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  Json st = Json::parse(r->body);
  EXPECT_TRUE(st["reset"]);
  EXPECT_LT(st["t"].get<double>(), 0.05);
  EXPECT_FALSE(session_info()["touched"]);
  // Read by a script just now: not reset.
  GetJson(base + "/params");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  st = Json::parse(Post(base + "/control", R"({"action":"reset","if_unused":true})")->body);
  EXPECT_FALSE(st["reset"]);
  EXPECT_GT(st["t"].get<double>(), 0.1);
  // Changed by a request: never again (a rejected request changes nothing, touched included).
  ExpectError(Patch(base + "/params", R"({"adrc.roll.beta1": -5})"), 422, "invalid_params");
  EXPECT_FALSE(session_info()["touched"]);
  ASSERT_EQ(Post(base + "/reference", R"({"z": 3})")->status, 200);
  EXPECT_TRUE(session_info()["touched"]);
  // A session a script changed (and never read) is not reset either.
  const std::string id2 = CreateSession(R"({"time_scale":4})");
  ASSERT_EQ(Post("/api/sessions/" + id2 + "/reference", R"({"z": 3})")->status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  st = Json::parse(
      Post("/api/sessions/" + id2 + "/control", R"({"action":"reset","if_unused":true})")->body);
  EXPECT_FALSE(st["reset"]);
  EXPECT_GT(st["t"].get<double>(), 0.1);
  Delete("/api/sessions/" + id2);
  // if_unused belongs to reset alone.
  ExpectError(Post(base + "/control", R"({"action":"pause","if_unused":true})"), 422, "invalid");
  ExpectError(Post(base + "/control", R"({"action":"reset","if_unused":1})"), 400, "bad_type");
  Delete(base);
}

TEST_F(ServerTest, ControlPauseStepResumeTimeScaleLoad) {
  const std::string id = CreateSession(R"({"realtime":false})");
  const std::string ctl = "/api/sessions/" + id + "/control";
  Json snap = GetJson("/api/sessions/" + id);
  EXPECT_EQ(snap["status"], "paused");
  EXPECT_EQ(snap["t"], 0.0);
  auto s = Post(ctl, R"({"action":"step","steps":100})");
  ASSERT_TRUE(s);
  ASSERT_EQ(s->status, 200) << s->body;
  EXPECT_NEAR(Json::parse(s->body)["t"].get<double>(), 0.1, 1e-9);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_NEAR(GetJson("/api/sessions/" + id)["t"].get<double>(), 0.1, 1e-9);  // paused: still
  ASSERT_EQ(Post(ctl, R"({"action":"resume","time_scale":2})")->status, 200);
  // Resumed: time advances (the deadline is not a speed; how fast time_scale 2 runs is
  // ValuesTest.TimeScaleTwoRunsTwiceAsFast's business).
  EXPECT_TRUE(testtime::WaitFor(
      [&] {
        snap = GetJson("/api/sessions/" + id);
        return snap["t"].get<double>() > 0.3;
      },
      10));
  EXPECT_EQ(snap["status"], "running");
  EXPECT_EQ(snap["time_scale"], 2.0);
  ASSERT_EQ(Post(ctl, R"({"action":"pause"})")->status, 200);
  ASSERT_EQ(Post(ctl, R"({"action":"reset"})")->status, 200);
  snap = GetJson("/api/sessions/" + id);
  EXPECT_EQ(snap["t"], 0.0);
  EXPECT_EQ(snap["status"], "paused");
  auto l =
      Post(ctl, R"({"action":"load","scenario":"paper-4.2","controllers":["pid-adrc","smc"]})");
  ASSERT_TRUE(l);
  ASSERT_EQ(l->status, 200) << l->body;
  snap = GetJson("/api/sessions/" + id);
  EXPECT_EQ(snap["scenario"], "paper-4.2");
  EXPECT_EQ(snap["vehicles"].size(), 2u);
  ExpectError(Post(ctl, R"({"action":"fly"})"), 422, "invalid");
  ExpectError(Post(ctl, R"({"time_scale":50})"), 422, "out_of_range");
  ExpectError(Post(ctl, R"({"action":"step","steps":100000000})"), 422, "out_of_range");
  Delete("/api/sessions/" + id);
}

// --- history and batch ------------------------------------------------------------------------

TEST_F(ServerTest, HistoryCsvParsesWithDocumentedColumns) {
  const std::string id = CreateSession(R"({"realtime":false,"controllers":["pid-adrc","ladrc"]})");
  ASSERT_EQ(Post("/api/sessions/" + id + "/control", R"({"action":"step","steps":1000})")->status,
            200);
  auto r = Get("/api/sessions/" + id + "/history?format=csv");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type").rfind("text/csv", 0), 0u);
  std::stringstream ss(r->body);
  std::string line;
  std::getline(ss, line);
  std::string expected = "t,controller";
  for (std::size_t c = 1; c < SampleColumns().size(); ++c) expected += "," + SampleColumns()[c];
  expected += ",status,reason";  // filled only in the closing row of a vehicle that failed
  EXPECT_EQ(line, expected);
  std::map<std::string, std::vector<double>> times;
  while (std::getline(ss, line)) {
    const auto c1 = line.find(',');
    const auto c2 = line.find(',', c1 + 1);
    times[line.substr(c1 + 1, c2 - c1 - 1)].push_back(std::stod(line.substr(0, c1)));
  }
  ASSERT_EQ(times.size(), 2u);
  for (const auto& [ctl, ts] : times) {
    EXPECT_EQ(ts.size(), 101u) << ctl;  // t = 0, 0.01, ..., 1.0
    for (std::size_t i = 1; i < ts.size(); ++i) EXPECT_GT(ts[i], ts[i - 1]);
  }
  Json j = GetJson("/api/sessions/" + id + "/history?since=0.5");
  EXPECT_EQ(j["vehicles"][0]["series"]["t"].size(), 50u);
  ExpectError(Get("/api/sessions/" + id + "/history?format=xml"), 400, "bad_request");
  ExpectError(Get("/api/sessions/" + id + "/history?since=abc"), 400, "bad_request");
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, SimulateJsonAndCsv) {
  auto r = Post("/api/simulate",
                R"({"scenario":"paper-4.1","controllers":["pid-adrc","smc"],"duration":3,
                    "sample_period":0.05,"disturbances":[{"kind":"step","channel":"roll",
                    "magnitude":0.5,"start":1}]})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  EXPECT_EQ(r->body.find("nan"), std::string::npos);
  Json j = Json::parse(r->body);
  EXPECT_DOUBLE_EQ(j["duration"], 3.0);
  ASSERT_EQ(j["vehicles"].size(), 2u);
  EXPECT_EQ(j["vehicles"][0]["series"]["t"].size(), 61u);
  EXPECT_TRUE(j["vehicles"][1]["metrics"]["z"].contains("overshoot"));
  auto c = Client().Post("/api/simulate?format=csv", R"({"duration":1,"sample_period":0.1})",
                         "application/json");
  ASSERT_TRUE(c);
  ASSERT_EQ(c->status, 200);
  EXPECT_EQ(c->body.rfind("t,controller,x,", 0), 0u);
  ExpectError(Post("/api/simulate", R"({"duration":100000})"), 422, "out_of_range");
  ExpectError(Post("/api/simulate", R"({"disturbances":[{"kind":"step","channel":"w"}]})"), 422,
              "invalid");
}

// --- streaming --------------------------------------------------------------------------------

// Frames come at about 60 Hz, sim time keeps wall time and no sample is lost. Statistical on a
// loaded machine: measured over 2 s windows (up to three), the frame-rate and rtf floors scaled
// by what a plain 60 Hz thread achieved meanwhile (testtime::LoadMeter).
TEST_F(ServerTest, FramesAt60HzWithIncreasingIdAndWallClockTime) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    testtime::LoadMeter load;
    int status = 0;
    auto events = ReadEvents(Port(), "/api/sessions/default/events", 2.0, {}, &status);
    const double fraction = load.rate_fraction();
    load.Stop();
    std::vector<SseEvent> frames;
    for (const auto& e : events)
      if (e.event == "frame") frames.push_back(e);
    ASSERT_GT(frames.size(), 20u);
    for (std::size_t i = 1; i < frames.size(); ++i)
      ASSERT_GT(std::stoull(frames[i].id), std::stoull(frames[i - 1].id));
    const double span = std::chrono::duration<double>(frames.back().at - frames[1].at).count();
    const double rate = static_cast<double>(frames.size() - 2) / span;
    const Json first = Json::parse(frames[1].data), last = Json::parse(frames.back().data);
    EXPECT_EQ(last["seq"].get<std::uint64_t>(), std::stoull(frames.back().id));
    const double sim = last["t"].get<double>() - first["t"].get<double>();
    // Samples since the previous frame: about 100 Hz / 60 Hz per frame, none lost. A reader
    // that lags gets the latest frame only (docs/api.md), so frames may be skipped under load:
    // count over consecutive ids only, each pair within one sample of (t_i - t_{i-1}) / 0.01.
    std::size_t n = 0, pairs = 0;
    double consecutive_sim = 0;
    double prev_t = first["t"].get<double>();
    for (std::size_t i = 2; i < frames.size(); ++i) {
      const Json f = Json::parse(frames[i].data);
      const double t = f["t"].get<double>();
      if (std::stoull(frames[i].id) == std::stoull(frames[i - 1].id) + 1) {
        n += f["samples"][0]["t"].size();
        consecutive_sim += t - prev_t;
        ++pairs;
      }
      prev_t = t;
    }
    ASSERT_GT(pairs, 10u);
    const double gaps = static_cast<double>(frames.size() - 2 - pairs);
    EXPECT_NEAR(static_cast<double>(n), consecutive_sim / 0.01, 3.0 + gaps);
    const bool ok = rate > 40.0 * fraction && rate < 80.0 && std::fabs(sim / span - 1) < 0.2 &&
                    last["rtf"].get<double>() > 0.7 * fraction;
    std::printf("[ frames  ] %.1f Hz, sim/wall %.3f, rtf %.2f; load meter %.0f %%\n", rate,
                sim / span, last["rtf"].get<double>(), 100 * fraction);
    if (ok || attempt == 2) {
      EXPECT_GT(rate, 40.0 * fraction);
      EXPECT_LT(rate, 80.0);
      EXPECT_NEAR(sim / span, 1.0, 0.2);  // sim time advances at wall speed
      EXPECT_GT(last["rtf"].get<double>(), 0.7 * fraction);
      break;
    }
  }
}

TEST_F(ServerTest, ParamChangeAndDisturbanceAppearInNextEvents) {
  const std::string id = CreateSession(R"({})");
  std::thread poke([id] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    Patch("/api/sessions/" + id + "/params", R"({"adrc.roll.k1": 7.5})");
    Post("/api/sessions/" + id + "/disturbances",
         R"({"kind":"step","channel":"roll","magnitude":0.25})");
  });
  bool saw_params = false, saw_dist = false;
  ReadEvents(Port(), "/api/sessions/" + id + "/events", 15.0, [&](const auto& evs) {
    const auto& e = evs.empty() ? SseEvent{} : evs.back();
    if (e.event == "params") {
      Json j = Json::parse(e.data);
      saw_params = saw_params || j["values"]["adrc.roll.k1"] == 7.5;
    }
    if (e.event == "frame" && saw_params) {
      Json j = Json::parse(e.data);
      saw_dist = saw_dist ||
                 (j["disturbances"].size() == 1 && j["vehicles"][0]["disturbance"]["roll"] == 0.25);
    }
    return saw_params && saw_dist;
  });
  poke.join();
  EXPECT_TRUE(saw_params);
  EXPECT_TRUE(saw_dist);
  Delete("/api/sessions/" + id);
}

TEST_F(ServerTest, StatusEventOnPauseAndStreamEndsOnDelete) {
  const std::string id = CreateSession(R"({})");
  std::atomic<double> deleted_at{0};
  const auto t0 = Clock::now();
  std::thread poke([id, &deleted_at, t0] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    Post("/api/sessions/" + id + "/control", R"({"action":"pause"})");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    Delete("/api/sessions/" + id);
    deleted_at = std::chrono::duration<double>(Clock::now() - t0).count();
  });
  // The reader's own deadline (20 s) is far beyond the delete: ending before it means the
  // delete ended the stream. 5 s after the delete answered is a deadline, not a speed.
  auto events = ReadEvents(Port(), "/api/sessions/" + id + "/events", 20.0);
  const double ended_at = std::chrono::duration<double>(Clock::now() - t0).count();
  poke.join();
  EXPECT_LT(ended_at, deleted_at.load() + 5.0) << "the stream did not end with the session";
  bool paused = false;
  for (const auto& e : events)
    paused = paused || (e.event == "status" && Json::parse(e.data)["status"] == "paused");
  EXPECT_TRUE(paused);
}

TEST_F(ServerTest, ConcurrentStreamsAllReceiveFrames) {
  std::vector<std::thread> threads;
  std::vector<std::size_t> counts(4, 0);
  // Every stream gets frames: each reads until it has 21 (about 0.35 s at 60 Hz; the deadline
  // of 15 s is not a rate: the 60 Hz rate itself is FramesAt60HzWithIncreasingIdAndWallClockTime's
  // business). REST keeps answering while the streams are open.
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      counts[i] = ReadEvents(Port(), "/api/sessions/default/events", 15.0, [](const auto& evs) {
                    return evs.size() > 20;
                  }).size();
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(GetJson("/api/health")["status"], "ok");
  for (auto& t : threads) t.join();
  for (auto c : counts) EXPECT_GT(c, 20u);
}

TEST_F(ServerTest, DivergenceStopsWithReasonAndResetRecovers) {
  // b0 far below the plant's true gain makes the roll loop unstable (flips within ~1 s).
  const std::string id = CreateSession(R"({"params":{"adrc.roll.b0":0.1}})");
  const std::string base = "/api/sessions/" + id;
  Json snap;
  testtime::WaitFor(  // a deadline (it flips within ~1 s of sim time), not a speed
      [&] {
        snap = GetJson(base);
        return snap["status"] == "diverged";
      },
      30);
  ASSERT_EQ(snap["status"], "diverged");
  EXPECT_TRUE(snap["reason"].is_string());
  const std::string body = Get(base)->body;
  EXPECT_EQ(body.find("nan"), std::string::npos);
  EXPECT_EQ(body.find("inf"), std::string::npos);
  const double t = snap["t"];
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(GetJson(base)["t"].get<double>(), t);  // stopped itself
  ExpectError(Post(base + "/control", R"({"action":"resume"})"), 409, "conflict");
  ASSERT_EQ(Patch(base + "/params", R"({"adrc.roll.b0":2})")->status, 200);
  ASSERT_EQ(Post(base + "/control", R"({"action":"reset"})")->status, 200);
  // Running again with time advancing past 1 s (a deadline, not a speed).
  EXPECT_TRUE(testtime::WaitFor(
      [&] {
        snap = GetJson(base);
        return snap["t"].get<double>() > 1.0;
      },
      20));
  EXPECT_EQ(snap["status"], "running");
  Delete(base);
}

// --- hardening --------------------------------------------------------------------------------

TEST_F(ServerTest, HostHeaderIsChecked) {
  auto r = Client().Get("/api/health", {{"Host", "evil.example:" + std::to_string(Port())}});
  ExpectError(r, 421, "misdirected_request");
  auto ok = Client().Get("/api/health", {{"Host", "localhost:" + std::to_string(Port())}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  ServerOptions opt;
  EXPECT_FALSE(HttpServer::HostAllowed("127.0.0.1:9999", opt, 8080));
  EXPECT_TRUE(HttpServer::HostAllowed("[::1]:8080", opt, 8080));
  EXPECT_FALSE(HttpServer::HostAllowed("192.168.1.2:8080", opt, 8080));
  opt.bind = "0.0.0.0";
  EXPECT_TRUE(HttpServer::HostAllowed("192.168.1.2:8080", opt, 8080));
  EXPECT_FALSE(HttpServer::HostAllowed("rebind.example:8080", opt, 8080));
}

TEST_F(ServerTest, BodyRules) {
  ExpectError(Client().Post("/api/simulate", "{}", "text/plain"), 415, "unsupported_media_type");
  ExpectError(Client().Post("/api/simulate", std::string(300 * 1024, ' '), "application/json"), 413,
              "payload_too_large");
  // A chunked body is refused before it is read (raw socket: httplib's client would fail
  // writing the rest of the body once the server has answered and closed).
  const std::string reply = RawExchange(
      Port(), "POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(Port()) +
                  "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
                  "5\r\nhello\r\n");
  EXPECT_EQ(reply.rfind("HTTP/1.1 411", 0), 0u) << reply;
  EXPECT_NE(reply.find("length_required"), std::string::npos);
}

// --- separate servers: stream cap and shutdown ------------------------------------------------

TEST(ServerLimits, StreamCapGives503WhileRestAnswers) {
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 2;
  opt.threads = 8;
  HttpServer server(opt);
  ASSERT_TRUE(server.Start());
  std::atomic<bool> quit{false};
  std::vector<std::thread> readers;
  for (int i = 0; i < 2; ++i) {
    readers.emplace_back([&] {
      ReadEvents(server.port(), "/api/sessions/default/events", 10.0,
                 [&](const auto&) { return quit.load(); });
    });
  }
  testtime::WaitFor([&] { return server.api().open_streams.load() == 2; }, 15);
  ASSERT_EQ(server.api().open_streams.load(), 2u);
  httplib::Client cli("127.0.0.1", server.port());
  auto r = cli.Get("/api/sessions/default/events");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_NE(r->body.find("limit_reached"), std::string::npos);
  auto h = cli.Get("/api/health");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  quit = true;
  for (auto& t : readers) t.join();
  for (int i = 0; i < 200 && server.api().open_streams > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(server.api().open_streams.load(), 0u);  // released when clients go
}

TEST(ServerLimits, CleanShutdownWithOpenStreams) {
  ServerOptions opt;
  opt.port = 0;
  auto server = std::make_unique<HttpServer>(opt);
  ASSERT_TRUE(server->Start());
  const int port = server->port();
  std::vector<std::thread> readers;
  for (int i = 0; i < 3; ++i)
    readers.emplace_back([port] { ReadEvents(port, "/api/sessions/default/events", 20.0); });
  testtime::WaitFor([&] { return server->api().open_streams.load() == 3; }, 15);
  ASSERT_EQ(server->api().open_streams.load(), 3u);
  // Stop() returns within about 1 s (http_server.hpp), plus what waking and joining threads
  // costs on this machine right now (testtime::WakeAndJoinSeconds: ms when idle).
  const double wake = testtime::WakeAndJoinSeconds(8);
  const auto t0 = Clock::now();
  server->Stop();
  const double stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(stop_s, 1.0 + 3 * wake);
  for (auto& t : readers) t.join();  // the streams ended (their own deadline is 20 s)
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 3.0 + 3 * wake);
}

}  // namespace
}  // namespace quadlab::server_test
