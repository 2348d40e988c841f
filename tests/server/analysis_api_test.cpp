// POST /api/analyze (issue 16 §5): the answer's shape, that it follows the gains, a live
// session's vehicles, and every bad input (a JSON error, nothing changed). Calls the route
// handler directly (no sockets).
#include <gtest/gtest.h>

#include <string>

#include "api.hpp"

// quadlab::analysis_api_test: a unity build puts several test files in one translation unit.
namespace quadlab::analysis_api_test {
namespace {

class AnalyzeApiTest : public ::testing::Test {
 protected:
  AnalyzeApiTest() : sessions_(SessionOptions{}, 4), api_(sessions_, ApiOptions{}) {}
  ~AnalyzeApiTest() override { sessions_.StopAll(); }

  ApiResponse Analyze(const std::string& body) {
    for (const Route& r : api_.routes()) {
      if (r.method == "POST" && r.path == "/api/analyze") {
        ApiRequest q;
        q.method = "POST";
        q.path = r.path;
        q.body = body;
        return r.handler(q);
      }
    }
    ADD_FAILURE() << "no analyze route";
    return {};
  }
  Json Ok(const std::string& body) {
    const ApiResponse r = Analyze(body);
    EXPECT_EQ(r.status, 200) << r.body.substr(0, 400);
    return Json::parse(r.body);
  }
  void ExpectError(const std::string& body, int status, const std::string& code) {
    const ApiResponse r = Analyze(body);
    EXPECT_EQ(r.status, status) << body << " -> " << r.body.substr(0, 400);
    const Json j = Json::parse(r.body);
    ASSERT_TRUE(j.contains("error")) << r.body;
    EXPECT_EQ(j["error"]["code"], code) << body << " -> " << r.body;
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty());
  }

  SessionManager sessions_;
  Api api_;
};

TEST_F(AnalyzeApiTest, ScenarioAnswersPolesLoopsMarginsAndDisturbanceResponses) {
  const Json j = Ok(R"({"scenario":"paper-4.1","controller":["pid-adrc","ladrc"]})");
  ASSERT_EQ(j["vehicles"].size(), 2u);
  for (const Json& v : j["vehicles"]) {
    EXPECT_TRUE(v["stable"].get<bool>());
    EXPECT_LT(v["spectral_radius"].get<double>(), 1.0);
    EXPECT_FALSE(v["linear_zone"]["local_approximation"].get<bool>());
    EXPECT_TRUE(v["operating_point"]["equilibrium"].get<bool>());
    EXPECT_NEAR(v["operating_point"]["state"]["z"].get<double>(), 6, 1e-9);  // paper 4.1 hover
    const std::size_t n = v["poles"].size();
    EXPECT_EQ(n, v["perturbation"].size());
    EXPECT_GE(n, 27u);
    for (const Json& p : v["poles"]) {
      EXPECT_LT(p["z_abs"].get<double>(), 1.0);
      EXPECT_FALSE(p["dominant_states"].empty());
    }
    for (const char* a : {"x", "y", "z", "roll", "pitch", "yaw"}) {
      const Json& l = v["loops"][a];
      ASSERT_EQ(l["w"].size(), 200u) << a;
      EXPECT_EQ(l["mag_db"].size(), 200u);
      EXPECT_EQ(l["phase_deg"].size(), 200u);
      EXPECT_GT(l["phase_margin_deg"].get<double>(), 30) << a;
      EXPECT_GT(l["crossover"].get<double>(), 0.5) << a;
      EXPECT_GE(l["ms"].get<double>(), 1.0) << a;
      EXPECT_EQ(v["disturbance_response"][a]["mag_db"].size(), 200u);
    }
  }
  EXPECT_EQ(j["vehicles"][0]["controller"], "pid-adrc");
  EXPECT_EQ(j["vehicles"][1]["controller"], "ladrc");
}

TEST_F(AnalyzeApiTest, TheAnswerFollowsTheGains) {
  // A faster LADRC roll controller: higher crossover, different poles; pitch unchanged.
  const std::string base =
      R"({"scenario":"paper-4.1","controller":"ladrc","axes":["roll","pitch"])";
  const Json a = Ok(base + "}");
  const Json b = Ok(base + R"(,"params":{"ladrc.roll.wc":12}})");
  const Json& la = a["vehicles"][0]["loops"];
  const Json& lb = b["vehicles"][0]["loops"];
  // Measured: 16.3 -> 20.8 rad/s (the observer, wo = 30, bounds it).
  EXPECT_GT(lb["roll"]["crossover"].get<double>(), 1.15 * la["roll"]["crossover"].get<double>());
  EXPECT_NEAR(lb["pitch"]["crossover"].get<double>(), la["pitch"]["crossover"].get<double>(),
              1e-9 * la["pitch"]["crossover"].get<double>());
  EXPECT_NE(a["vehicles"][0]["poles"].dump(), b["vehicles"][0]["poles"].dump());
  EXPECT_FALSE(lb.contains("x"));  // only the axes asked for
}

TEST_F(AnalyzeApiTest, SessionVehiclesAtHoverAndAtTheirCurrentState) {
  SessionSpec spec;
  spec.id = "an";
  spec.controllers = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
  spec.realtime = false;
  auto s = sessions_.Create(spec);
  ASSERT_TRUE(s) << s.error().message;
  const Json j = Ok(R"({"session":"an"})");
  ASSERT_EQ(j["vehicles"].size(), 2u);
  EXPECT_EQ(j["vehicles"][1]["controller"], "ladrc");
  const Json only = Ok(R"({"session":"an","controller":"ladrc","axes":["yaw"]})");
  ASSERT_EQ(only["vehicles"].size(), 1u);
  EXPECT_EQ(only["vehicles"][0]["controller"], "ladrc");
  // At t = 0 the vehicles rest at the origin, far from the reference [4, 3, 6]: as a point
  // that is no equilibrium (local approximation), unlike hover.
  const Json cur = Ok(R"({"session":"an","operating_point":"current","axes":["roll"]})");
  for (const Json& v : cur["vehicles"]) {
    EXPECT_FALSE(v["operating_point"]["equilibrium"].get<bool>());
    EXPECT_TRUE(v["linear_zone"]["local_approximation"].get<bool>());
  }
  // A gain patch on the session shows in the next answer.
  const std::string roll = R"({"session":"an","controller":"ladrc","axes":["roll"]})";
  const double before = Ok(roll)["vehicles"][0]["loops"]["roll"]["crossover"].get<double>();
  ParamPatchRequest patch;
  patch.values = {{"ladrc.roll.wc", 12}};
  ASSERT_TRUE(s.value()->PatchParams(patch));
  EXPECT_GT(Ok(roll)["vehicles"][0]["loops"]["roll"]["crossover"].get<double>(), 1.15 * before);
  // A hover point given by the caller.
  const Json at = Ok(R"({"session":"an","operating_point":{"x":1,"z":2},"axes":["z"]})");
  EXPECT_NEAR(at["vehicles"][0]["operating_point"]["state"]["z"].get<double>(), 2, 1e-9);
  EXPECT_NEAR(at["vehicles"][0]["operating_point"]["state"]["y"].get<double>(), 3, 1e-9);
}

TEST_F(AnalyzeApiTest, BadInputGetsAJsonError) {
  ExpectError("", 400, "bad_json");
  ExpectError("[1]", 400, "bad_type");
  ExpectError(R"({"scenario":"paper-4.1","bogus":1})", 400, "unknown_field");
  ExpectError(R"({})", 422, "invalid");
  ExpectError(R"({"scenario":"paper-4.1","session":"default"})", 422, "invalid");
  ExpectError(R"({"session":"nope"})", 404, "not_found");
  ExpectError(R"({"scenario":"nope"})", 422, "invalid");
  ExpectError(R"({"scenario":"paper-4.1","axes":["roll","heave"]})", 422, "unknown_axis");
  ExpectError(R"({"scenario":"paper-4.1","points":100000})", 422, "bad_grid");
  ExpectError(R"({"scenario":"paper-4.1","w_min":10,"w_max":1})", 422, "bad_grid");
  ExpectError(R"({"scenario":"paper-4.1","points":2.5})", 400, "bad_type");
  ExpectError(R"({"scenario":"paper-4.1","controller":"lqr"})", 422, "invalid");
  ExpectError(R"({"scenario":"paper-4.1","params":{"adrc.roll.b0":-1}})", 422, "invalid_params");
  ExpectError(R"({"scenario":"paper-4.1","operating_point":"current"})", 422, "invalid");
  ExpectError(R"({"scenario":"paper-4.1","dt":1})", 422, "out_of_range");
  // SMC with sgn(): no linearisation at S = 0, which is hover; with a boundary layer it works.
  ExpectError(R"({"scenario":"paper-4.1","controller":"smc"})", 422, "no_linearisation");
  Ok(R"({"scenario":"paper-4.1","controller":"smc","params":{"smc.boundary":0.1}})");
  // A vehicle that cannot lift itself: g (1 + dm) = 40 > u1_max = 30.
  ExpectError(R"({"scenario":"paper-4.1","params":{"plant.g":20,"plant.dm":1}})", 422,
              "no_equilibrium");
}

TEST_F(AnalyzeApiTest, OpenApiDocumentsTheRoute) {
  const Json doc = Json::parse(api_.OpenApiJson());
  ASSERT_TRUE(doc["paths"].contains("/api/analyze"));
  EXPECT_TRUE(doc["components"]["schemas"].contains("AnalyzeRequest"));
  EXPECT_TRUE(doc["components"]["schemas"]["AnalyzeRequest"]["properties"].contains("axes"));
  EXPECT_TRUE(doc["components"]["schemas"].contains("AnalyzeResult"));
}

}  // namespace
}  // namespace quadlab::analysis_api_test
