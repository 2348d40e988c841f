// POST /api/simulate with a "sweep" member: decoding, limits, the answer's shape, envelope
// ordering, and independence of the thread count. Calls the route handlers directly (no sockets).
#include <gtest/gtest.h>

#include <string>

#include "api.hpp"
#include "sweep_runner.hpp"

// quadlab::sweep_api_test: a unity build puts several test files in one translation unit.
namespace quadlab::sweep_api_test {
namespace {

class SweepApiTest : public ::testing::Test {
 protected:
  SweepApiTest() : sessions_(SessionOptions{}, 4), api_(sessions_, ApiOptions{}) {}

  ApiResponse Simulate(const std::string& body, const std::string& format = "") {
    for (const Route& r : api_.routes()) {
      if (r.method == "POST" && r.path == "/api/simulate") {
        ApiRequest q;
        q.method = "POST";
        q.path = "/api/simulate";
        q.body = body;
        if (!format.empty()) q.query["format"] = format;
        return r.handler(q);
      }
    }
    ADD_FAILURE() << "no simulate route";
    return {};
  }
  static void ExpectError(const ApiResponse& r, int status, const std::string& field) {
    EXPECT_EQ(r.status, status) << r.body;
    const Json j = Json::parse(r.body);
    ASSERT_TRUE(j.contains("error")) << r.body;
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty());
    EXPECT_EQ(j["error"].value("field", ""), field) << r.body;
  }

  SessionManager sessions_;
  Api api_;
};

TEST_F(SweepApiTest, MonteCarloAnswersMembersSummaryAndOrderedEnvelopes) {
  const auto r = Simulate(R"({"scenario":"paper-4.2","duration":3,"sweep":{"seeds":8,
      "uncertainty":{"mass":0.1,"inertia":0.2,"drag":0.5,"disturbance":0.2},
      "envelope_period":0.1}})");
  ASSERT_EQ(r.status, 200) << r.body;
  const Json j = Json::parse(r.body);
  EXPECT_EQ(j["size"], 8);
  ASSERT_EQ(j["members"].size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const Json& m = j["members"][i];
    EXPECT_EQ(m["index"], i);
    EXPECT_EQ(m["status"], "ok");
    EXPECT_TRUE(m["drawn"].contains("plant.dm"));
    EXPECT_TRUE(m["vehicles"][0]["metrics"]["z"]["iae"].is_number());
  }
  EXPECT_FALSE(j["summary"].empty());
  for (const Json& row : j["summary"]) EXPECT_LE(row["p5"].get<double>(), row["p95"].get<double>());
  const Json& env = j["envelope"];
  ASSERT_EQ(env["t"].size(), 31u);  // 0, 0.1, ..., 3.0
  const Json& cols = env["vehicles"][0]["columns"];
  for (const char* c : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    ASSERT_TRUE(cols.contains(c)) << c;
    const Json& b = cols[c];
    for (std::size_t k = 0; k < env["t"].size(); ++k) {
      const double p5 = b["p5"][k], p25 = b["p25"][k], p50 = b["p50"][k], p75 = b["p75"][k],
                   p95 = b["p95"][k];
      EXPECT_LE(p5, p25);
      EXPECT_LE(p25, p50);
      EXPECT_LE(p50, p75);
      EXPECT_LE(p75, p95);
    }
  }
  // The members differ (different draws), so the band has width somewhere.
  EXPECT_LT(cols["z"]["p5"][20].get<double>(), cols["z"]["p95"][20].get<double>());
}

TEST_F(SweepApiTest, ParameterGridTimesSeeds) {
  const auto r = Simulate(R"({"duration":1,"controllers":["pid-adrc","smc"],
      "sweep":{"param_sets":[{"pid.x.kp":1},{"pid.x.kp":2}],"seeds":3,
               "envelope_columns":["z"]}})");
  ASSERT_EQ(r.status, 200) << r.body;
  const Json j = Json::parse(r.body);
  EXPECT_EQ(j["size"], 6);
  EXPECT_EQ(j["members"][3]["set"], 1);
  EXPECT_EQ(j["envelope"]["vehicles"].size(), 2u);
  EXPECT_EQ(j["envelope"]["vehicles"][0]["columns"].size(), 1u);
}

TEST(SweepRunner, ResultIsIndependentOfThreadCount) {
  SweepSpec s;
  s.config.scenario = "paper-4.2";
  s.duration = 2;
  s.seeds = 6;
  s.ranges = {0.1, 0.2, 0.5, 0.2};
  const auto one = RunSweepParallel(s, 1);
  const auto two = RunSweepParallel(s, 2);
  const std::string a = SweepToJson(s, one, ComputeEnvelope(s, one)).dump();
  const std::string b = SweepToJson(s, two, ComputeEnvelope(s, two)).dump();
  EXPECT_EQ(a, b);  // bit-identical (shortest round-trip numbers)
}

TEST_F(SweepApiTest, Errors) {
  ExpectError(Simulate(R"({"sweep":{"seeds":2001}})"), 422, "sweep.seeds");
  ExpectError(Simulate(R"({"sweep":{"seeds":50,"param_sets":[{},{},{},{},{},{},{},{},{},{},
      {},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},
      {},{},{}]}})"),
              422, "sweep");  // 43 x 50 members
  ExpectError(Simulate(R"({"duration":600,"sweep":{"seeds":100}})"), 422, "sweep");
  ExpectError(Simulate(R"({"sweep":{}})"), 422, "sweep");
  ExpectError(Simulate(R"({"sweep":[]})"), 400, "sweep");
  ExpectError(Simulate(R"({"sweep":{"seed":3}})"), 400, "sweep.seed");
  ExpectError(Simulate(R"({"sweep":{"uncertainty":{"mass":0.1}}})"), 422, "sweep.seeds");
  ExpectError(Simulate(R"({"sweep":{"seeds":2,"uncertainty":{"mass":0.9}}})"), 422,
              "sweep.uncertainty.mass");
  ExpectError(Simulate(R"({"sweep":{"seeds":2,"uncertainty":{"weight":0.1}}})"), 400,
              "sweep.uncertainty.weight");
  ExpectError(Simulate(R"({"sweep":{"param_sets":[{"pid.x.kp":-1}]}})"), 422,
              "sweep.param_sets[0]");
  ExpectError(Simulate(R"({"sweep":{"param_sets":[{"no.such":1}]}})"), 422, "sweep.param_sets[0]");
  ExpectError(Simulate(R"({"sweep":{"seeds":2,"envelope_columns":["foo"]}})"), 422,
              "sweep.envelope_columns[0]");
  ExpectError(Simulate(R"({"sweep":{"seeds":2,"envelope_period":0.015}})"), 422, "sweep");
  ExpectError(Simulate(R"({"sweep":{"seeds":2},"reference":{"x":1}})"), 422, "reference");
  ExpectError(Simulate(R"({"sweep":{"seeds":2}})", "csv"), 422, "format");
  ExpectError(Simulate(R"({"params":{"pid.x.kp":-1},"sweep":{"seeds":2}})"), 422, "pid.x.kp");
}

TEST(SweepApiLimit, ConcurrencyLimitAppliesToSweeps) {
  SessionManager sessions(SessionOptions{}, 2);
  ApiOptions opt;
  opt.max_concurrent_batches = 0;  // every batch is past the limit
  Api api(sessions, opt);
  int found = 0;
  for (const Route& r : api.routes()) {
    if (r.method != "POST" || r.path != "/api/simulate") continue;
    ++found;
    ApiRequest q;
    q.body = R"({"duration":1,"sweep":{"seeds":2}})";
    const ApiResponse res = r.handler(q);
    EXPECT_EQ(res.status, 503) << res.body;
    EXPECT_NE(res.body.find("\"limit_reached\""), std::string::npos) << res.body;
  }
  ASSERT_EQ(found, 1) << "no POST /api/simulate route: the limit was never exercised";
}

// Issue 12, item 4: the budget counts steps, not simulated seconds. What is accepted at the
// default dt = 0.001 costs ten times as much at dt = 1e-4 and is refused, naming the steps.
TEST(SimulateBudget, CountsStepsNotSimulatedSeconds) {
  const DecodeLimits lim;
  auto ok = [&](const std::string& body) {
    auto r = DecodeSimulateSpec(body, lim);
    EXPECT_TRUE(r.ok()) << body << ": " << (r.ok() ? "" : r.error().message);
  };
  auto refused = [&](const std::string& body, const std::string& field) {
    auto r = DecodeSimulateSpec(body, lim);
    ASSERT_FALSE(r.ok()) << body;
    EXPECT_EQ(r.error().status, 422) << body;
    EXPECT_EQ(r.error().code, "out_of_range") << body;
    EXPECT_EQ(r.error().field, field) << body;
    EXPECT_NE(r.error().message.find("steps"), std::string::npos) << r.error().message;
  };
  // Sweeps: 1000 x 20 s x 1 controller = 2e7 steps at dt 0.001; 2e8 at 1e-4 (limit 4e7).
  ok(R"({"duration":20,"sweep":{"seeds":1000}})");
  refused(R"({"duration":20,"dt":0.0001,"sweep":{"seeds":1000}})", "sweep");
  ok(R"({"duration":20,"dt":0.0001,"sweep":{"seeds":100}})");  // 2e7
  // Counterfactual twins count twice: 2 x 1000 x 20 s = 4e7 (the limit), 2 x 1001 x 20 s past it.
  ok(R"({"duration":20,"sweep":{"seeds":1000,"counterfactual":true}})");
  refused(R"({"duration":20,"sweep":{"seeds":1001,"counterfactual":true}})", "sweep");
  // Single runs: 600 s x all 4 controllers at dt 0.001 = 2.4e6 steps is the most; at 1e-4,
  // 600 s of one controller (6e6) is past it, 240 s (2.4e6) is not.
  ok(R"({"duration":600,"controllers":["pid-adrc","smc","ladrc","pid"]})");
  refused(R"({"duration":600,"dt":0.0001,"sample_period":0.01})", "duration");
  ok(R"({"duration":240,"dt":0.0001,"sample_period":0.01})");
  refused(R"({"duration":100,"dt":0.0001,"controllers":["pid-adrc","smc","ladrc","pid"]})",
          "duration");  // 4e6
}

// A set cancel flag: no member runs to its end, RunCancelled; the route answers 503 cancelled.
TEST(SimulateCancel, SetFlagCancelsSweepsAndSingleRuns) {
  SweepSpec s;
  s.config.scenario = "paper-4.2";
  s.duration = 10;
  s.seeds = 8;
  CancelFlag flag{true};
  EXPECT_THROW(RunSweepParallel(s, 2, &flag), RunCancelled);
  flag = false;
  s.duration = 1;
  s.seeds = 2;
  EXPECT_EQ(RunSweepParallel(s, 2, &flag).size(), 2u);

  SessionManager sessions(SessionOptions{}, 2);
  Api api(sessions, ApiOptions{});
  int found = 0;
  for (const Route& r : api.routes()) {
    if (r.method != "POST" || r.path != "/api/simulate") continue;
    ++found;
    EXPECT_TRUE(r.batch) << "the HTTP layer must run simulate as a cancellable batch";
    flag = true;
    for (const char* body : {R"({"duration":10,"sweep":{"seeds":4}})", R"({"duration":10})"}) {
      ApiRequest q;
      q.body = body;
      q.cancel = &flag;
      const ApiResponse res = r.handler(q);
      EXPECT_EQ(res.status, 503) << body << ": " << res.body;
      EXPECT_NE(res.body.find("\"cancelled\""), std::string::npos) << res.body;
      q.cancel = nullptr;  // the same request without a flag runs
      EXPECT_EQ(r.handler(q).status, 200) << body;
    }
  }
  ASSERT_EQ(found, 1);
}

}  // namespace
}  // namespace quadlab::sweep_api_test
