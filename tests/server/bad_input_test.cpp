// The hostile-input corpus (issue 7, docs/security.md): a table of malformed or hostile requests
// across every endpoint, sent byte for byte over a raw socket to an in-process server on
// 127.0.0.1. Each must get a 4xx with a JSON body {"error":{"code","message"}}, the server must
// keep answering, and nothing may change: the parameters, the sessions list and the
// disturbances of the default session and of a test session are compared before and after the
// whole corpus.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "temp_dir.hpp"

// quadlab::bad_input_test: a unity build puts several test files in one translation unit.
namespace quadlab::bad_input_test {
namespace {

namespace fs = std::filesystem;
using testnet::Exchange;
using testnet::RawResponse;

constexpr const char* kSecret = "TOP-SECRET-outside-the-web-root";
constexpr const char* kTestSession = "bi-test";

class BadInputTest : public testing_support::SuiteServer<BadInputTest> {
 protected:
  static void SetUpTestSuite() {
    // A web root of our own (index.html, sub/page.js) with a secret file next to it, outside.
    dir_ = std::make_unique<testing_support::TempDir>("quadlab-badinput");
    const fs::path dir = dir_->path();
    fs::create_directories(dir / "web" / "sub");
    std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>t</title>\n";
    std::ofstream(dir / "web" / "sub" / "page.js") << "export const ok = 1;\n";
    std::ofstream(dir / "secret.txt") << kSecret << "\n";
    ServerOptions opt;
    opt.web_root = (dir / "web").string();
    opt.max_streams = 8;
    opt.threads = 32;
    opt.max_sessions = 8;
    opt.session.max_disturbances = 8;
    StartSuiteServer(opt);
  }
  static void TearDownTestSuite() {
    SuiteServer::TearDownTestSuite();
    dir_.reset();
  }

  static std::string Host() { return "127.0.0.1:" + std::to_string(Port()); }

  /// A complete request. `headers` are extra header lines ("Name: value\r\n" each); a body gets
  /// a Content-Length (unless `headers` already frames it) and `content_type` if not empty.
  static std::string Req(const std::string& method, const std::string& target,
                         const std::string& body = {},
                         const std::string& content_type = "application/json",
                         const std::string& headers = {}, bool with_host = true) {
    std::string r = method + " " + target + " HTTP/1.1\r\n";
    if (with_host) r += "Host: " + Host() + "\r\n";
    r += headers;
    const bool framed = headers.find("Content-Length") != std::string::npos ||
                        headers.find("Transfer-Encoding") != std::string::npos;
    if (!body.empty() && !content_type.empty()) r += "Content-Type: " + content_type + "\r\n";
    if (!body.empty() && !framed) r += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    r += "Connection: close\r\n\r\n" + body;
    return r;
  }
  static RawResponse Send(const std::string& request) { return Exchange(Port(), request); }
  /// GET over a raw socket (hides SuiteServer's httplib GetJson: this suite speaks raw HTTP).
  static Json GetJson(const std::string& path) {
    RawResponse r = Send(Req("GET", path));
    EXPECT_EQ(r.status, 200) << path << " " << r.body;
    Json j = Json::parse(r.body, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << path << " " << r.body;
    return j;
  }

  /// Everything a request could change, minus what moves by itself (the default session's
  /// time, the disturbances' active/remaining, the stream counts).
  static Json State() {
    Json st;
    Json sessions = Json::array();
    for (auto s : GetJson("/api/sessions")) {
      s.erase("t");
      s.erase("streams");
      sessions.push_back(s);
    }
    st["sessions"] = sessions;
    for (const std::string id : {"default", kTestSession}) {
      const std::string base = "/api/sessions/" + id;
      Json& s = st[id];
      s["params"] = GetJson(base + "/params");
      Json dist = Json::array();
      for (auto d : GetJson(base + "/disturbances")) {
        d.erase("active");
        d.erase("state");
        d.erase("remaining");
        dist.push_back(d);
      }
      s["disturbances"] = dist;
      Json snap = GetJson(base);
      for (const char* k : {"status", "time_scale", "scenario", "seed", "realtime",
                            "reference_path", "dt", "sample_period"})
        s[k] = snap[k];
      for (const auto& v : snap["vehicles"]) s["controllers"].push_back(v["controller"]);
      if (id == kTestSession) {  // paused: its time and reference stand still
        s["t"] = snap["t"];
        s["reference"] = snap["reference"];
      }
    }
    return st;
  }

  static inline std::unique_ptr<testing_support::TempDir> dir_;
};

struct Case {
  std::string name;
  std::string request;
  int status;        // expected status
  std::string code;  // expected error.code
};

TEST_F(BadInputTest, CorpusIsRefusedAndChangesNothing) {
  // The test session: paused, tuned, with a disturbance, so that a change would show.
  {
    RawResponse r = Send(Req(
        "POST", "/api/sessions",
        std::string(R"({"id":")") + kTestSession +
            R"(","realtime":false,"controllers":["pid-adrc","smc"],"params":{"adrc.roll.k1":7}})"));
    ASSERT_EQ(r.status, 201) << r.body;
    r = Send(Req("POST", std::string("/api/sessions/") + kTestSession + "/disturbances",
                 R"({"kind":"step","channel":"roll","magnitude":0.5,"start":1})"));
    ASSERT_EQ(r.status, 201) << r.body;
    r = Send(Req("POST", std::string("/api/sessions/") + kTestSession + "/control",
                 R"({"action":"step","steps":50})"));
    ASSERT_EQ(r.status, 200) << r.body;
  }
  const std::string T = std::string("/api/sessions/") + kTestSession;
  const std::string D = "/api/sessions/default";
  const std::string port = std::to_string(Port());
  const std::string deep_open(100000, '[');
  std::string deep_closed = std::string(50000, '[') + std::string(50000, ']');
  std::string many_params = "{";
  for (int i = 0; i < 1100; ++i) {
    if (i) many_params += ',';
    many_params += "\"k" + std::to_string(i) + "\":1";
  }
  many_params += "}";
  std::string many_dist = R"({"disturbances":[)";
  for (int i = 0; i < 65; ++i) {
    if (i) many_dist += ',';
    many_dist += R"({"kind":"step","channel":"x"})";
  }
  many_dist += "]}";
  std::string many_headers;
  for (int i = 0; i < 101; ++i) many_headers += "X-H" + std::to_string(i) + ": 1\r\n";
  const std::string nine_ctl =
      R"({"controllers":["pid-adrc","smc","pid","ladrc","pid-adrc","smc","pid","ladrc","pid"]})";

  std::vector<Case> cases = {
      // --- POST /api/sessions: broken JSON, wrong types, hostile numbers, unknown keys
      {"session broken json", Req("POST", "/api/sessions", "{nope"), 400, "bad_json"},
      {"session truncated json", Req("POST", "/api/sessions", R"({"seed":)"), 400, "bad_json"},
      {"session trailing garbage", Req("POST", "/api/sessions", R"({} {})"), 400, "bad_json"},
      {"session array body", Req("POST", "/api/sessions", "[]"), 400, "bad_type"},
      {"session string body", Req("POST", "/api/sessions", R"("hi")"), 400, "bad_type"},
      {"session null body", Req("POST", "/api/sessions", "null"), 400, "bad_type"},
      {"session unknown key", Req("POST", "/api/sessions", R"({"colour":"red"})"), 400,
       "bad_request"},
      {"session seed string", Req("POST", "/api/sessions", R"({"seed":"x"})"), 400, "bad_type"},
      {"session seed negative", Req("POST", "/api/sessions", R"({"seed":-1})"), 422,
       "out_of_range"},
      {"session seed fraction", Req("POST", "/api/sessions", R"({"seed":1.5})"), 422,
       "not_integer"},
      {"session seed 1e999", Req("POST", "/api/sessions", R"({"seed":1e999})"), 400, "bad_json"},
      {"session seed 2^64", Req("POST", "/api/sessions", R"({"seed":18446744073709551616})"), 422,
       "not_integer"},  // nlohmann reads 2^64 as a double
      {"session time_scale NaN literal", Req("POST", "/api/sessions", R"({"time_scale":NaN})"), 400,
       "bad_json"},
      {"session time_scale \"NaN\"", Req("POST", "/api/sessions", R"({"time_scale":"NaN"})"), 400,
       "bad_type"},
      {"session time_scale Infinity", Req("POST", "/api/sessions", R"({"time_scale":Infinity})"),
       400, "bad_json"},
      {"session time_scale 0", Req("POST", "/api/sessions", R"({"time_scale":0})"), 422,
       "out_of_range"},
      {"session no controllers", Req("POST", "/api/sessions", R"({"controllers":[]})"), 422,
       "invalid"},
      {"session duplicate controllers",
       Req("POST", "/api/sessions", R"({"controllers":["smc","smc"]})"), 422, "invalid"},
      {"session controllers string", Req("POST", "/api/sessions", R"({"controllers":"pid-adrc"})"),
       400, "bad_type"},
      {"session nine controllers", Req("POST", "/api/sessions", nine_ctl), 422, "out_of_range"},
      {"session unknown scenario", Req("POST", "/api/sessions", R"({"scenario":"../../etc"})"), 422,
       "invalid"},
      {"session id traversal", Req("POST", "/api/sessions", R"({"id":"../default"})"), 422,
       "invalid"},
      {"session id default taken", Req("POST", "/api/sessions", R"({"id":"default"})"), 409,
       "conflict"},
      {"session bad params", Req("POST", "/api/sessions", R"({"params":{"adrc.roll.beta1":-1}})"),
       422, "invalid_params"},
      {"session deep nesting (100000 '[')", Req("POST", "/api/sessions", deep_open), 400,
       "bad_json"},
      {"session deep valid nesting",
       Req("POST", "/api/sessions", R"({"params":)" + deep_closed + "}"), 400, "bad_type"},
      // --- bodies: content types, framing, size
      {"text/plain body (simple cross-site POST)", Req("POST", "/api/sessions", "{}", "text/plain"),
       415, "unsupported_media_type"},
      {"form-urlencoded body",
       Req("POST", "/api/sessions", "id=x", "application/x-www-form-urlencoded"), 415,
       "unsupported_media_type"},
      {"multipart body",
       Req("POST", "/api/sessions", "--b\r\n\r\nx\r\n--b--\r\n", "multipart/form-data; boundary=b"),
       415, "unsupported_media_type"},
      {"empty text/plain form POST",
       Req("POST", "/api/sessions", "", "", "Content-Type: text/plain\r\nContent-Length: 0\r\n"),
       415, "unsupported_media_type"},
      {"body without content type", Req("POST", "/api/sessions", "{}", ""), 415,
       "unsupported_media_type"},
      {"json-ish content type", Req("POST", "/api/sessions", "{}", "application/jsonx"), 415,
       "unsupported_media_type"},
      {"chunked body",
       Req("POST", "/api/sessions", "2\r\n{}\r\n0\r\n\r\n", "application/json",
           "Transfer-Encoding: chunked\r\n"),
       411, "length_required"},
      {"chunked PATCH",
       Req("PATCH", D + "/params", "2\r\n{}\r\n0\r\n\r\n", "application/json",
           "Transfer-Encoding: chunked\r\n"),
       411, "length_required"},
      {"oversized body (Content-Length 300000)",
       Req("POST", "/api/simulate", "{", "application/json", "Content-Length: 300000\r\n"), 413,
       "payload_too_large"},
      {"huge Content-Length",
       Req("POST", "/api/simulate", "{", "application/json",
           "Content-Length: 99999999999999999999999\r\n"),
       413, "payload_too_large"},
      {"Content-Length not a number",
       Req("POST", "/api/sessions", "{}", "application/json", "Content-Length: abc\r\n"), 400,
       "bad_request"},
      {"Content-Length negative",
       Req("POST", "/api/sessions", "{}", "application/json", "Content-Length: -2\r\n"), 400,
       "bad_request"},
      // --- request framing and head (issue 12: the connection layer, server/http_front.cpp)
      {"duplicate Content-Length",
       Req("POST", T + "/reference", "{}", "application/json",
           "Content-Length: 2\r\nContent-Length: 5\r\n"),
       400, "bad_request"},
      {"Transfer-Encoding folded over two lines",
       Req("POST", T + "/reference", "{}", "application/json",
           "Content-Length: 2\r\nTransfer-Encoding:\r\n chunked\r\n"),
       400, "bad_request"},
      {"101 header lines", Req("GET", "/api/health", "", "", many_headers), 431,
       "header_too_large"},
      {"trailing NUL after the JSON", Req("POST", T + "/reference", std::string("{\"z\":3}\0", 8)),
       400, "bad_json"},
      {"sweep seeds wrap at 2^64",
       Req("POST", "/api/simulate",
           R"({"duration":1,"seed":18446744073709551615,"sweep":{"seeds":3}})"),
       422, "invalid"},
      // --- Host (DNS rebinding) and Origin (cross-site requests)
      {"foreign Host",
       Req("GET", "/api/health", "", "", "Host: evil.example:" + port + "\r\n", false), 421,
       "misdirected_request"},
      {"foreign Host on POST",
       Req("POST", D + "/control", R"({"action":"pause"})", "application/json",
           "Host: rebind.evil.example\r\n", false),
       421, "misdirected_request"},
      {"Host with the wrong port",
       Req("GET", "/api/health", "", "", "Host: localhost:1\r\n", false), 421,
       "misdirected_request"},
      {"Host suffix trick",
       Req("GET", "/api/health", "", "", "Host: 127.0.0.1.evil.example:" + port + "\r\n", false),
       421, "misdirected_request"},
      {"no Host header", Req("GET", "/api/health", "", "", "", false), 421, "misdirected_request"},
      {"foreign Origin on a JSON POST",
       Req("POST", D + "/control", R"({"action":"pause"})", "application/json",
           "Origin: http://evil.example\r\n"),
       403, "forbidden_origin"},
      {"foreign Origin, empty no-cors POST",
       Req("POST", "/api/sessions", "", "",
           "Origin: https://evil.example\r\nContent-Length: 0\r\n"),
       403, "forbidden_origin"},
      {"Origin null (sandboxed page)",
       Req("DELETE", T + "/disturbances", "", "", "Origin: null\r\n"), 403, "forbidden_origin"},
      {"Origin of another local port",
       Req("PATCH", D + "/params", R"({"adrc.roll.k1":3})", "application/json",
           "Origin: http://localhost:8888\r\n"),
       403, "forbidden_origin"},
      {"CORS preflight from another site",
       Req("OPTIONS", "/api/sessions", "", "",
           "Origin: http://evil.example\r\nAccess-Control-Request-Method: POST\r\n"
           "Access-Control-Request-Headers: content-type\r\n"),
       403, "forbidden_origin"},
      {"cross-site EventSource",
       Req("GET", D + "/events", "", "", "Origin: http://evil.example\r\n"), 403,
       "forbidden_origin"},
      // --- PATCH params: partly valid, hostile values, unknown keys
      {"patch partly valid (default)",
       Req("PATCH", D + "/params", R"({"adrc.roll.beta1":40,"adrc.roll.beta2":-5})"), 422,
       "invalid_params"},
      {"patch partly valid (test)",
       Req("PATCH", T + "/params", R"({"adrc.roll.k1":3,"nope":1,"adrc.pitch.k1":"x"})"), 422,
       "invalid_params"},
      {"patch \"NaN\" string", Req("PATCH", D + "/params", R"({"adrc.roll.beta1":"NaN"})"), 422,
       "invalid_params"},
      {"patch \"Infinity\" string",
       Req("PATCH", T + "/params", R"({"adrc.roll.beta1":"Infinity"})"), 422, "invalid_params"},
      {"patch 1e999", Req("PATCH", D + "/params", R"({"adrc.roll.beta1":1e999})"), 400, "bad_json"},
      {"patch -1e308", Req("PATCH", D + "/params", R"({"adrc.roll.beta1":-1e308})"), 422,
       "invalid_params"},
      {"patch null value", Req("PATCH", T + "/params", R"({"adrc.roll.beta1":null})"), 422,
       "invalid_params"},
      {"patch object value", Req("PATCH", T + "/params", R"({"adrc.roll.beta1":{"$gt":0}})"), 422,
       "invalid_params"},
      {"patch bool on a real", Req("PATCH", T + "/params", R"({"adrc.roll.beta1":true})"), 422,
       "invalid_params"},
      {"patch duplicate key, last bad",
       Req("PATCH", D + "/params", R"({"adrc.roll.beta1":40,"adrc.roll.beta1":-1})"), 422,
       "invalid_params"},
      {"patch unknown key only", Req("PATCH", D + "/params", R"({"__proto__":1})"), 422,
       "invalid_params"},
      {"patch 1100 keys", Req("PATCH", T + "/params", many_params), 422, "out_of_range"},
      {"patch array body", Req("PATCH", D + "/params", "[1,2]"), 400, "bad_type"},
      {"patch empty body",
       Req("PATCH", D + "/params", "", "",
           "Content-Type: application/json\r\nContent-Length: 0\r\n"),
       400, "bad_json"},
      {"patch deep nesting", Req("PATCH", D + "/params", deep_open), 400, "bad_json"},
      {"patch unknown session", Req("PATCH", "/api/sessions/zzz/params", R"({"adrc.roll.k1":3})"),
       404, "not_found"},
      // --- POST reference
      {"reference string", Req("POST", T + "/reference", R"({"z":"high"})"), 400, "bad_type"},
      {"reference bool", Req("POST", T + "/reference", R"({"z":true})"), 400, "bad_type"},
      {"reference 1e7", Req("POST", D + "/reference", R"({"z":1e7})"), 422, "out_of_range"},
      {"reference partly valid", Req("POST", D + "/reference", R"({"x":1,"z":1e9})"), 422,
       "out_of_range"},
      {"reference yaw 1000", Req("POST", T + "/reference", R"({"yaw":1000})"), 422, "out_of_range"},
      {"reference unknown key", Req("POST", T + "/reference", R"({"w":1})"), 400, "bad_request"},
      {"reference 1e999", Req("POST", T + "/reference", R"({"x":-1e999})"), 400, "bad_json"},
      // --- disturbances
      {"disturbance without channel", Req("POST", T + "/disturbances", R"({"kind":"step"})"), 422,
       "invalid"},
      {"disturbance unknown kind",
       Req("POST", D + "/disturbances", R"({"kind":"laser","channel":"roll"})"), 422, "invalid"},
      {"disturbance magnitude \"NaN\"",
       Req("POST", D + "/disturbances", R"({"kind":"step","channel":"roll","magnitude":"NaN"})"),
       400, "bad_type"},
      {"disturbance magnitude 1e999",
       Req("POST", T + "/disturbances", R"({"kind":"step","channel":"roll","magnitude":1e999})"),
       400, "bad_json"},
      {"disturbance magnitude 1e300",
       Req("POST", D + "/disturbances", R"({"kind":"step","channel":"roll","magnitude":1e300})"),
       422, "out_of_range"},
      {"disturbance negative duration",
       Req("POST", T + "/disturbances", R"({"kind":"step","channel":"roll","duration":-1})"), 422,
       "out_of_range"},
      {"disturbance start -1e308",
       Req("POST", D + "/disturbances", R"({"kind":"step","channel":"x","start":-1e308})"), 422,
       "out_of_range"},
      {"disturbance frequency 1e9",
       Req("POST", D + "/disturbances", R"({"kind":"sine","channel":"x","frequency":1e9})"), 422,
       "out_of_range"},
      {"disturbance sample_time 0",
       Req("POST", T + "/disturbances", R"({"kind":"noise","channel":"x","sample_time":0})"), 422,
       "out_of_range"},
      {"disturbance unknown key",
       Req("POST", T + "/disturbances", R"({"kind":"step","channel":"roll","extra":1})"), 400,
       "bad_request"},
      {"disturbance channel number",
       Req("POST", T + "/disturbances", R"({"kind":"step","channel":3})"), 400, "bad_type"},
      {"disturbance unknown session",
       Req("POST", "/api/sessions/ghost/disturbances", R"({"kind":"step","channel":"x"})"), 404,
       "not_found"},
      {"delete unknown disturbance", Req("DELETE", T + "/disturbances/999"), 404, "not_found"},
      {"delete disturbance 2^64", Req("DELETE", T + "/disturbances/18446744073709551616"), 404,
       "not_found"},
      {"delete disturbance -1", Req("DELETE", T + "/disturbances/-1"), 404, "not_found"},
      {"delete disturbance abc", Req("DELETE", T + "/disturbances/abc"), 404, "not_found"},
      {"delete disturbances of unknown session", Req("DELETE", "/api/sessions/ghost/disturbances"),
       404, "not_found"},
      // --- control
      {"control unknown action", Req("POST", T + "/control", R"({"action":"fly"})"), 422,
       "invalid"},
      {"control action array", Req("POST", D + "/control", R"({"action":["pause"]})"), 400,
       "bad_type"},
      {"control steps 1e8", Req("POST", T + "/control", R"({"action":"step","steps":100000000})"),
       422, "out_of_range"},
      {"control steps negative", Req("POST", T + "/control", R"({"action":"step","steps":-5})"),
       422, "out_of_range"},
      {"control steps fraction", Req("POST", T + "/control", R"({"action":"step","steps":1.5})"),
       422, "not_integer"},
      {"control time_scale 50", Req("POST", D + "/control", R"({"time_scale":50})"), 422,
       "out_of_range"},
      {"control pause with \"NaN\" time_scale",
       Req("POST", D + "/control", R"({"action":"pause","time_scale":"NaN"})"), 400, "bad_type"},
      {"control steps without step", Req("POST", D + "/control", R"({"action":"reset","steps":5})"),
       422, "invalid"},
      {"control load unknown scenario",
       Req("POST", D + "/control", R"({"action":"load","scenario":"nope"})"), 422, "invalid"},
      {"control load unknown controller",
       Req("POST", T + "/control", R"({"action":"load","controllers":["warp"]})"), 422, "invalid"},
      {"control scenario without load",
       Req("POST", D + "/control", R"({"action":"reset","scenario":"paper-4.2"})"), 422, "invalid"},
      {"control empty body",
       Req("POST", D + "/control", "", "",
           "Content-Type: application/json\r\nContent-Length: 0\r\n"),
       400, "bad_json"},
      {"control unknown session",
       Req("POST", "/api/sessions/ghost/control", R"({"action":"pause"})"), 404, "not_found"},
      // --- simulate
      {"simulate duration 1e5", Req("POST", "/api/simulate", R"({"duration":100000})"), 422,
       "out_of_range"},
      {"simulate duration negative", Req("POST", "/api/simulate", R"({"duration":-1})"), 422,
       "out_of_range"},
      {"simulate duration \"NaN\"", Req("POST", "/api/simulate", R"({"duration":"NaN"})"), 400,
       "bad_type"},
      {"simulate dt 0", Req("POST", "/api/simulate", R"({"dt":0})"), 422, "out_of_range"},
      {"simulate sample_period not a multiple",
       Req("POST", "/api/simulate", R"({"sample_period":0.0015})"), 422, "invalid"},
      {"simulate too many samples",
       Req("POST", "/api/simulate", R"({"duration":600,"sample_period":0.001})"), 422,
       "out_of_range"},
      {"simulate bad disturbance",
       Req("POST", "/api/simulate", R"({"disturbances":[{"kind":"step","channel":"w"}]})"), 422,
       "invalid"},
      {"simulate 65 disturbances", Req("POST", "/api/simulate", many_dist), 422, "out_of_range"},
      {"simulate reference 1e9", Req("POST", "/api/simulate", R"({"reference":{"z":1e9}})"), 422,
       "out_of_range"},
      {"simulate nine controllers", Req("POST", "/api/simulate", nine_ctl), 422, "out_of_range"},
      {"simulate ?format=xml", Req("POST", "/api/simulate?format=xml", "{}"), 400, "bad_request"},
      {"simulate ?format=csv%00", Req("POST", "/api/simulate?format=csv%00", "{}"), 400,
       "bad_request"},
      // --- sessions, history, events: unknown ids and query injection
      {"delete default", Req("DELETE", D), 409, "conflict"},
      {"delete unknown session", Req("DELETE", "/api/sessions/nope"), 404, "not_found"},
      {"get unknown session", Req("GET", "/api/sessions/nope"), 404, "not_found"},
      {"session id too long", Req("GET", "/api/sessions/" + std::string(65, 'a')), 404,
       "not_found"},
      {"session id encoded traversal", Req("GET", "/api/sessions/..%2fdefault"), 404, "not_found"},
      {"events of unknown session", Req("GET", "/api/sessions/nope/events"), 404, "not_found"},
      {"history of unknown session", Req("GET", "/api/sessions/nope/history"), 404, "not_found"},
      {"history ?format=xml", Req("GET", D + "/history?format=xml"), 400, "bad_request"},
      {"history ?format= CRLF header injection",
       Req("GET", D + "/history?format=json%0d%0aX-Injected:%201"), 400, "bad_request"},
      {"history ?format=csv' OR 1=1", Req("GET", T + "/history?format=csv%27%20OR%201=1"), 400,
       "bad_request"},
      {"history ?since=nan", Req("GET", D + "/history?since=nan"), 400, "bad_request"},
      {"history ?since=NaN", Req("GET", T + "/history?since=NaN"), 400, "bad_request"},
      {"history ?since=inf", Req("GET", D + "/history?since=inf"), 400, "bad_request"},
      {"history ?since=-Infinity", Req("GET", D + "/history?since=-Infinity"), 400, "bad_request"},
      {"history ?since=1e999", Req("GET", D + "/history?since=1e999"), 400, "bad_request"},
      {"history ?since=0x10", Req("GET", T + "/history?since=0x10"), 400, "bad_request"},
      {"history ?since=1;DROP TABLE", Req("GET", T + "/history?since=1;DROP%20TABLE"), 400,
       "bad_request"},
      {"history ?since=<script>", Req("GET", T + "/history?since=%3Cscript%3E"), 400,
       "bad_request"},
      // --- wrong methods and routes
      {"PUT sessions", Req("PUT", "/api/sessions", "{}"), 405, "method_not_allowed"},
      {"DELETE health", Req("DELETE", "/api/health"), 405, "method_not_allowed"},
      {"POST health", Req("POST", "/api/health", "{}"), 405, "method_not_allowed"},
      {"PATCH session", Req("PATCH", D, "{}"), 405, "method_not_allowed"},
      {"POST events", Req("POST", D + "/events", "{}"), 405, "method_not_allowed"},
      {"GET simulate", Req("GET", "/api/simulate"), 405, "method_not_allowed"},
      {"DELETE params", Req("DELETE", T + "/params"), 405, "method_not_allowed"},
      {"unknown api route", Req("GET", "/api/nope"), 404, "not_found"},
      {"unknown method", Req("BREW", "/api/health"), 400, "bad_request"},
      // --- static files: traversal, encodings, absolute paths
      {"static ../", Req("GET", "/../secret.txt"), 404, "not_found"},
      {"static %2e%2e", Req("GET", "/%2e%2e/secret.txt"), 404, "not_found"},
      {"static %2E%2E%2F", Req("GET", "/%2E%2E%2Fsecret.txt"), 404, "not_found"},
      {"static ..%2f", Req("GET", "/..%2fsecret.txt"), 404, "not_found"},
      {"static sub/../../", Req("GET", "/sub/../../secret.txt"), 404, "not_found"},
      {"static sub/%2e%2e/%2e%2e", Req("GET", "/sub/%2e%2e/%2e%2e/secret.txt"), 404, "not_found"},
      {"static double-encoded", Req("GET", "/%252e%252e/secret.txt"), 404, "not_found"},
      {"static backslashes", Req("GET", "/..%5c..%5csecret.txt"), 404, "not_found"},
      {"static ..././", Req("GET", "/....//....//etc/passwd"), 404, "not_found"},
      {"static absolute /etc/passwd", Req("GET", "/etc/passwd"), 404, "not_found"},
      {"static //etc/passwd", Req("GET", "//etc/passwd"), 404, "not_found"},
      {"static %2fetc%2fpasswd", Req("GET", "/%2fetc%2fpasswd"), 404, "not_found"},
      {"static deep ../ to /etc/passwd", Req("GET", "/../../../../../../etc/passwd"), 404,
       "not_found"},
      {"static NUL byte", Req("GET", "/index.html%00.txt"), 400, "bad_request"},
      {"static missing file", Req("GET", "/nope.js"), 404, "not_found"},
      {"request target without /", Req("GET", "../../etc/passwd"), 404, "not_found"},
  };
  ASSERT_GE(cases.size(), 60u);
  std::printf("[ corpus  ] %zu hostile requests\n", cases.size());

  const Json before = State();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    RawResponse r = Send(c.request);
    EXPECT_EQ(r.status, c.status) << c.name << ": " << r.raw.substr(0, 400);
    EXPECT_GE(r.status, 400);
    EXPECT_LT(r.status, 500);
    EXPECT_EQ(r.headers.count("access-control-allow-origin"), 0u) << c.name;  // no CORS, ever
    EXPECT_EQ(r.headers.count("x-injected"), 0u) << c.name;
    EXPECT_EQ(r.headers["content-type"], "application/json") << c.name;
    const Json j = Json::parse(r.body, nullptr, false);
    if (j.is_discarded() || !j.contains("error") || !j["error"].is_object()) {
      ADD_FAILURE() << c.name << ": not a JSON error body: " << r.body.substr(0, 200);
      continue;
    }
    EXPECT_EQ(j["error"].value("code", ""), c.code) << c.name << ": " << r.body;
    EXPECT_TRUE(j["error"]["message"].is_string()) << c.name;
    // Nothing from outside the web root, nor any internal text.
    EXPECT_EQ(r.raw.find(kSecret), std::string::npos) << c.name;
    EXPECT_EQ(r.raw.find("root:x:0:0"), std::string::npos) << c.name;
    EXPECT_EQ(r.raw.find("what()"), std::string::npos) << c.name;
    // Still up.
    ASSERT_EQ(Send(Req("GET", "/api/health")).status, 200) << "server down after " << c.name;
  }
  const Json after = State();
  EXPECT_EQ(before, after) << "before: " << before.dump().substr(0, 2000)
                           << "\nafter: " << after.dump().substr(0, 2000);
  EXPECT_EQ(GetJson("/api/sessions/default")["status"], "running");
  EXPECT_EQ(Send(Req("DELETE", T)).status, 200);
}

// The defences above must not lock out the page itself: its own origin, its files.
TEST_F(BadInputTest, SameOriginRequestsAndStaticFilesStillWork) {
  RawResponse r = Send(Req("GET", "/"));
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(r.body.find("<title>t</title>"), std::string::npos);
  r = Send(Req("GET", "/sub/page.js"));
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(r.body.find("export const ok"), std::string::npos);
  // The page's own origin, under each name the Host check accepts.
  for (const std::string& origin : {"http://127.0.0.1:" + std::to_string(Port()),
                                    "http://localhost:" + std::to_string(Port())}) {
    SCOPED_TRACE(origin);
    r = Send(Req("POST", "/api/sessions", R"({"realtime":false})", "application/json",
                 "Origin: " + origin + "\r\n"));
    ASSERT_EQ(r.status, 201) << r.body;
    EXPECT_EQ(r.headers.count("access-control-allow-origin"), 0u);
    const std::string id = Json::parse(r.body)["id"];
    r = Send(Req("POST", "/api/sessions/" + id + "/reference", R"({"z":2})", "application/json",
                 "Origin: " + origin + "\r\n"));
    EXPECT_EQ(r.status, 200) << r.body;
    r = Send(Req("DELETE", "/api/sessions/" + id, "", "", "Origin: " + origin + "\r\n"));
    EXPECT_EQ(r.status, 200) << r.body;
  }
  // A request with no Origin at all (curl, scripts) is not a browser's cross-site request.
  r = Send(Req("POST", "/api/sessions", R"({"realtime":false})"));
  ASSERT_EQ(r.status, 201) << r.body;
  const std::string id = Json::parse(r.body)["id"];
  r = Send(Req("POST", "/api/sessions/" + id + "/control", R"({"action":"step"})"));
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(Send(Req("DELETE", "/api/sessions/" + id)).status, 200);
}

TEST(OriginCheck, OnlyThisServersOwnOriginIsAllowed) {
  ServerOptions opt;
  EXPECT_TRUE(HttpServer::OriginAllowed("http://localhost:8080", opt, 8080));
  EXPECT_TRUE(HttpServer::OriginAllowed("http://127.0.0.1:8080", opt, 8080));
  EXPECT_TRUE(HttpServer::OriginAllowed("http://[::1]:8080", opt, 8080));
  EXPECT_TRUE(HttpServer::OriginAllowed("HTTP://LOCALHOST:8080", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("http://localhost:8081", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("https://localhost:8080", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("http://evil.example", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("http://localhost.evil.example:8080", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("http://localhost:8080/path", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("null", opt, 8080));
  EXPECT_FALSE(HttpServer::OriginAllowed("", opt, 8080));
  opt.allowed_hosts = {"quadlab.lan"};
  EXPECT_TRUE(HttpServer::OriginAllowed("http://quadlab.lan:8080", opt, 8080));
}

}  // namespace
}  // namespace quadlab::bad_input_test
