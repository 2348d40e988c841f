// Golden tests: the outputs of `quadlab run` (every scenario x controller, CSV and JSON, plus
// sweeps, flags and bad arguments) and the API's answers to a recorded set of requests are
// byte-identical to the recorded ones in tests/golden/. Written before the wire layer's
// refactor (issue 11) as its safety net: a change of any answer, an error message included,
// fails here and names the request.
//
// The API answers come from the route handlers called in-process (no sockets) on a fresh Api
// with paused sessions (realtime: false, advanced only by "step"), so nothing depends on the
// clock apart from the fields masked below (wall-clock times, measured rates, the instance id).
//
// To re-record after an intended change: QUADLAB_GOLDEN_UPDATE=1 build/tests/server_tests
// --gtest_filter='GoldenTest.*', then review `git diff tests/golden/`.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "api.hpp"
#include "gainset_store.hpp"
#include "temp_dir.hpp"

#ifndef QUADLAB_GOLDEN_DIR
#error "QUADLAB_GOLDEN_DIR must name tests/golden (tests/CMakeLists.txt)"
#endif

// quadlab::golden_test: a unity build puts several test files in one translation unit.
namespace quadlab::golden_test {
namespace {

using testing_support::ReadAll;
using testing_support::TempDir;
using testing_support::WriteAll;

const std::string kDir = QUADLAB_GOLDEN_DIR;

bool Updating() {
  const char* u = std::getenv("QUADLAB_GOLDEN_UPDATE");
  return u && std::string(u) == "1";
}

/// FNV-1a, 64 bits: a change detector for bodies too large to keep in the golden file.
std::string Fnv1a(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

/// A body as kept in a golden file: verbatim up to 4 KB, else its length and hash.
Json Kept(const std::string& s) {
  if (s.size() <= 4096) return s;
  return Json{{"length", s.size()}, {"fnv1a64", Fnv1a(s)}};
}

/// Fields whose values come from the clock or the OS, not from the request: replaced by
/// "<masked>" wherever they occur. Found by recording twice and comparing (`seq` counts the
/// session thread's publications, which a paused session also makes on its own schedule).
const std::set<std::string>& MaskedKeys() {
  static const std::set<std::string> keys = {"rtf",     "instance", "created",
                                             "updated", "wall",     "seq"};
  return keys;
}

void Mask(Json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (MaskedKeys().count(it.key()))
        it.value() = "<masked>";
      else
        Mask(it.value());
    }
  } else if (j.is_array()) {
    for (Json& e : j) Mask(e);
  }
}

/// Compares `actual` with the golden file `name` line by line (one JSON document per line),
/// naming the first lines that differ; with QUADLAB_GOLDEN_UPDATE=1 rewrites the file instead.
void CompareWithGolden(const std::string& name, const std::vector<std::string>& actual) {
  const std::string path = kDir + "/" + name;
  std::string text;
  for (const std::string& line : actual) text += line + "\n";
  if (Updating()) {
    WriteAll(path, text);
    GTEST_SKIP() << "re-recorded " << path;
  }
  const std::string expected_text = ReadAll(path);
  ASSERT_FALSE(expected_text.empty())
      << path << " is missing: record it with QUADLAB_GOLDEN_UPDATE=1";
  std::vector<std::string> expected;
  std::istringstream in(expected_text);
  for (std::string line; std::getline(in, line);) expected.push_back(line);
  EXPECT_EQ(actual.size(), expected.size()) << name << ": number of records";
  int shown = 0;
  for (std::size_t i = 0; i < std::min(actual.size(), expected.size()) && shown < 5; ++i) {
    if (actual[i] != expected[i]) {
      ++shown;
      ADD_FAILURE() << name << " record " << i
                    << " differs\n  expected: " << expected[i].substr(0, 2000)
                    << "\n  actual:   " << actual[i].substr(0, 2000);
    }
  }
  if (shown) {
    const std::string got = ::testing::TempDir() + name + ".actual";
    WriteAll(got, text);
    ADD_FAILURE() << "the whole answer set is in " << got;
  }
}

// ------------------------------------------------------------------------------ the API

/// Percent-decoding of a path, as the HTTP layer (httplib) does before matching routes.
std::string DecodePath(const std::string& p) {
  std::string out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] == '%' && i + 2 < p.size() && std::isxdigit(static_cast<unsigned char>(p[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(p[i + 2]))) {
      out += static_cast<char>(std::stoi(p.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += p[i];
    }
  }
  return out;
}

/// What the route table answers to one request (the HTTP layer's guards are not involved:
/// every request comes from a local operator).
Json Answer(Api& api, const Json& rec) {
  ApiRequest q;
  q.method = rec.at("method").get<std::string>();
  q.path = DecodePath(rec.at("path").get<std::string>());
  q.body = rec.value("body", std::string());
  if (rec.contains("query"))
    for (const auto& [k, v] : rec["query"].items()) q.query[k] = v.get<std::string>();
  Json out{{"method", q.method}, {"path", rec["path"]}};
  for (const Route& r : api.routes()) {
    if (r.method != q.method || r.streaming) continue;
    std::smatch m;
    if (!std::regex_match(q.path, m, std::regex(r.pattern))) continue;
    for (std::size_t i = 1; i < m.size(); ++i) q.captures.push_back(m[i]);
    const ApiResponse res = r.handler(q);
    out["status"] = res.status;
    out["content_type"] = res.content_type;
    Json body = Json::parse(res.body, nullptr, false);
    if (!body.is_discarded() && res.content_type == "application/json") {
      Mask(body);
      out["body"] = Kept(body.dump());
    } else {
      out["body"] = Kept(res.body);
    }
    if (!res.headers.empty()) out["headers"] = res.headers;
    return out;
  }
  out["status"] = "no route";
  return out;
}

TEST(GoldenTest, ApiAnswersToTheRecordedRequestsAreUnchanged) {
  const Json requests = Json::parse(ReadAll(kDir + "/api_requests.json"), nullptr, false);
  ASSERT_TRUE(requests.is_array() && requests.size() > 200) << "tests/golden/api_requests.json";
  SessionManager sessions(SessionOptions{}, 16);
  ApiOptions opt;
  opt.version = "golden";
  opt.instance = "golden";
  Api api(sessions, opt);
  api.SetStore(GainSetStore::OpenInMemory());
  std::vector<std::string> lines;
  for (const Json& rec : requests) lines.push_back(Answer(api, rec).dump());
  sessions.StopAll();
  CompareWithGolden("api_answers.jsonl", lines);
}

// ------------------------------------------------------------------------------ quadlab run

struct Exit {
  int code{-1};
  std::string out, err;
};

/// Runs the quadlab binary with `args`, its standard output and error captured in files.
Exit RunQuadlab(const std::vector<std::string>& args, const TempDir& tmp) {
  const std::string out = tmp / "stdout", err = tmp / "stderr";
  // Everything the child needs is made before fork(): between fork and exec it only calls
  // async-signal-safe functions (no allocation: another thread may hold malloc's lock).
  std::vector<std::string> all{QUADLAB_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int fe = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fo < 0 || fe < 0 || ::dup2(fo, 1) < 0 || ::dup2(fe, 2) < 0) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  EXPECT_GT(pid, 0) << "fork failed";
  Exit e;
  int st = 0;
  ::waitpid(pid, &st, 0);
  e.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  e.out = ReadAll(out);
  e.err = ReadAll(err);
  return e;
}

std::vector<std::vector<std::string>> RunCases() {
  std::vector<std::vector<std::string>> cases;
  for (const char* sc :
       {"paper-4.1", "paper-4.2", "setpoint-step", "circle", "figure-eight", "gusty-hover"})
    for (const char* c : {"pid-adrc", "smc", "pid", "ladrc"})
      for (const char* f : {"csv", "json"})
        cases.push_back({"run", "--scenario", sc, "--controllers", c, "--format", f, "--out", "-"});
  const std::vector<std::vector<std::string>> more = {
      {"run", "--scenario", "paper-4.2", "--controllers", "pid-adrc,smc,pid,ladrc", "--quiet",
       "--format", "json", "--out", "-"},
      {"run", "--scenario", "paper-4.2", "--controllers", "pid-adrc,smc"},
      {"run", "--duration", "3", "--seed", "5", "--dt", "0.002", "--sample-period", "0.02", "--out",
       "-"},
      {"run", "--set", "adrc.roll.beta1=40", "--set", "pid.z.kp=2", "--duration", "4", "--out",
       "-"},
      {"run", "--disturbance", R"({"kind":"step","channel":"roll","magnitude":1,"start":2})",
       "--duration", "5"},
      {"run", "--scenario", "paper-4.2", "--duration", "2", "--seeds", "4", "--uncertainty",
       "mass=0.1,inertia=0.2,drag=0.5,disturbance=0.2", "--threads", "2", "--out", "-"},
      {"run", "--scenario", "paper-4.1", "--duration", "2", "--sweep", "adrc.roll.beta1=20,40",
       "--sweep", "pid.z.kp=1,2", "--threads", "1", "--out", "-"},
      {"run", "--scenario", "paper-4.2", "--duration", "2", "--seeds", "2", "--counterfactual",
       "--out", "-"},
      {"run", "--list"},
      {"run", "--help"},
      {"--help"},
      {},
      {"bogus"},
      {"run", "--bogus"},
      {"run", "--scenario", "nope"},
      {"run", "--controllers", "pid-adrc,nope"},
      {"run", "--duration", "abc"},
      {"run", "--duration", "-1"},
      {"run", "--duration", "3601"},
      {"run", "--seed", "x"},
      {"run", "--dt", "0"},
      {"run", "--sample-period", "0.0015"},
      {"run", "--set", "nope=1"},
      {"run", "--set", "adrc.roll.beta1"},
      {"run", "--set", "adrc.roll.beta1=-5"},
      {"run", "--disturbance", "{"},
      {"run", "--disturbance", R"({"kind":"nope"})"},
      {"run", "--format", "xml"},
      {"run", "--seeds", "0"},
      {"run", "--seeds", "100001"},
      {"run", "--uncertainty", "mass=0.6"},
      {"run", "--uncertainty", "nope=0.1"},
      {"run", "--sweep", "adrc.roll.beta1"},
      {"run", "--sweep", "nope=1,2"},
      {"run", "--threads", "-2"},
      {"run", "--scenario"},
  };
  cases.insert(cases.end(), more.begin(), more.end());
  return cases;
}

TEST(GoldenTest, QuadlabRunOutputsAreUnchanged) {
  TempDir tmp("quadlab_golden");
  std::vector<std::string> lines;
  for (const auto& args : RunCases()) {
    // Never the user's gain sets: --data only where the command takes it.
    std::vector<std::string> a = args;
    if (!a.empty() && a[0] == "run" && a.size() > 1 && a[1] != "--help" && a[1] != "--list")
      a.insert(a.begin() + 1, {"--data", tmp.path() + "/data"});
    Exit e = RunQuadlab(a, tmp);
    // A sweep's summary line reports its wall time and rate.
    static const std::regex wall(R"(in [0-9.]+ s wall \([0-9.]+ M steps/s\))");
    e.err = std::regex_replace(e.err, wall, "in <masked> s wall (<masked> M steps/s)");
    lines.push_back(
        Json{{"args", args}, {"exit", e.code}, {"stdout", Kept(e.out)}, {"stderr", Kept(e.err)}}
            .dump());
  }
  CompareWithGolden("run_outputs.jsonl", lines);
}

// ------------------------------------------------------------------------------ one path

/// The route handler's answer to POST /api/simulate with `body` (and `format`, if given).
ApiResponse Simulate(Api& api, const std::string& body, const std::string& format = "") {
  for (const Route& r : api.routes()) {
    if (r.method != "POST" || r.path != "/api/simulate") continue;
    ApiRequest q;
    q.method = "POST";
    q.path = r.path;
    q.body = body;
    if (!format.empty()) q.query["format"] = format;
    return r.handler(q);
  }
  ADD_FAILURE() << "no simulate route";
  return {};
}

// The two doors of a batch run decode the same request and run it through the same path
// (server/batch.hpp): the same bytes out, the same words for the same mistake.
TEST(GoldenTest, TheCommandLineAndTheApiGiveTheSameAnswer) {
  TempDir tmp("quadlab_doors");
  SessionManager sessions(SessionOptions{}, 4);
  Api api(sessions, ApiOptions{});
  const std::string dist = R"({"kind":"step","channel":"yaw","magnitude":0.5,"start":1})";
  struct Case {
    std::vector<std::string> args;
    std::string body, format;
  };
  const std::vector<Case> same = {
      {{"--scenario", "paper-4.2", "--controllers", "pid-adrc,smc", "--duration", "2", "--set",
        "adrc.roll.beta1=40", "--disturbance", dist, "--seed", "3", "--format", "json"},
       R"({"scenario":"paper-4.2","controllers":["pid-adrc","smc"],"duration":2,"seed":3,
           "params":{"adrc.roll.beta1":40},"disturbances":[)" +
           dist + "]}",
       ""},
      {{"--duration", "1.5", "--dt", "0.002", "--sample-period", "0.02", "--format", "csv"},
       R"({"duration":1.5,"dt":0.002,"sample_period":0.02})",
       "csv"},
      {{"--scenario", "paper-4.2", "--duration", "1", "--seeds", "3", "--uncertainty",
        "mass=0.1,drag=0.2", "--counterfactual", "--envelope-period", "0.5"},
       R"({"scenario":"paper-4.2","duration":1,"sweep":{"seeds":3,"counterfactual":true,
           "uncertainty":{"mass":0.1,"drag":0.2},"envelope_period":0.5}})",
       ""},
      {{"--duration", "1", "--sweep", "pid.x.kp=0.5,0.7", "--sweep", "pid.x.kd=1,2",
        "--envelope-columns", "x,roll"},
       R"({"duration":1,"sweep":{"param_sets":[{"pid.x.kp":0.5,"pid.x.kd":1},
           {"pid.x.kp":0.7,"pid.x.kd":1},{"pid.x.kp":0.5,"pid.x.kd":2},{"pid.x.kp":0.7,"pid.x.kd":2}],
           "envelope_columns":["x","roll"]}})",
       ""},
  };
  for (const Case& c : same) {
    std::vector<std::string> args{"run", "--quiet", "--out", "-"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const Exit e = RunQuadlab(args, tmp);
    const ApiResponse r = Simulate(api, c.body, c.format);
    ASSERT_EQ(e.code, 0) << e.err;
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_GT(r.body.size(), 1000u);
    EXPECT_TRUE(e.out == r.body) << c.body << "\n  cli: " << e.out.substr(0, 300)
                                 << "\n  api: " << r.body.substr(0, 300);
  }
  // The same mistake: the API's message is what the command line says, after the flag.
  const std::vector<Case> refused = {
      {{"--dt", "0"}, R"({"dt":0})", ""},
      {{"--sample-period", "0.0015"}, R"({"sample_period":0.0015})", ""},
      {{"--scenario", "nope"}, R"({"scenario":"nope"})", ""},
      {{"--controllers", "pid,pid"}, R"({"controllers":["pid","pid"]})", ""},
      {{"--seeds", "2", "--uncertainty", "mass=0.6"},
       R"({"sweep":{"seeds":2,"uncertainty":{"mass":0.6}}})",
       ""},
      {{"--seeds", "2", "--envelope-columns", "x,nope"},
       R"({"sweep":{"seeds":2,"envelope_columns":["x","nope"]}})",
       ""},
      {{"--disturbance", R"({"kind":"step","channel":"up"})"},
       R"({"disturbances":[{"kind":"step","channel":"up"}]})",
       ""},
  };
  for (const Case& c : refused) {
    std::vector<std::string> args{"run"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const Exit e = RunQuadlab(args, tmp);
    const ApiResponse r = Simulate(api, c.body);
    EXPECT_EQ(e.code, 2) << c.body;
    ASSERT_GE(r.status, 400) << c.body;
    const std::string message = Json::parse(r.body)["error"]["message"];
    EXPECT_NE(e.err.find(": " + message + "\n"), std::string::npos)
        << c.body << "\n  api: " << message << "\n  cli: " << e.err;
  }
  sessions.StopAll();
}

}  // namespace
}  // namespace quadlab::golden_test
