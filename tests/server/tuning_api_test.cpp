// Tuning by bandwidth on a session (issue 16 §4): GET/POST /api/sessions/{id}/params/bandwidth.
// The gains it sets follow Gao's parameterisation (and the fal linear-zone equivalent for
// pid-adrc), all axes of a request are ONE change (one undo restores them), and bad input is a
// JSON error that changes nothing. Calls the route handlers directly (no sockets).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "api.hpp"
#include "session_codec.hpp"

// quadlab::tuning_api_test: a unity build puts several test files in one translation unit.
namespace quadlab::tuning_api_test {
namespace {

class BandwidthApiTest : public ::testing::Test {
 protected:
  BandwidthApiTest() : sessions_(SessionOptions{}, 4), api_(sessions_, ApiOptions{}) {
    SessionSpec spec;
    spec.id = "bw";
    spec.controllers = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
    spec.realtime = false;
    auto s = sessions_.Create(spec);
    EXPECT_TRUE(s) << s.error().message;
    if (s) session_ = s.value();
  }
  ~BandwidthApiTest() override { sessions_.StopAll(); }

  ApiResponse Call(const std::string& method, const std::string& body,
                   const std::string& id = "bw") {
    for (const Route& r : api_.routes()) {
      if (r.method == method && r.path == "/api/sessions/{id}/params/bandwidth") {
        ApiRequest q;
        q.method = method;
        q.path = r.path;
        q.captures = {id};
        q.body = body;
        q.source = "page";
        return r.handler(q);
      }
    }
    ADD_FAILURE() << "no " << method << " bandwidth route";
    return {};
  }
  Json Ok(const std::string& method, const std::string& body) {
    const ApiResponse r = Call(method, body);
    EXPECT_EQ(r.status, 200) << body << " -> " << r.body.substr(0, 400);
    return Json::parse(r.body);
  }
  double Value(const std::string& key) {
    double v = NAN;
    session_->WithSimulation([&](const Simulation& sim) {
      const ParamInfo* info = FindParam(key);
      EXPECT_NE(info, nullptr) << key;
      if (info) v = GetParam(sim.params(), *info);
    });
    return v;
  }
  std::size_t Changes() { return session_->ParamChanges().changes.size(); }
  void ExpectError(const std::string& body, int status, const std::string& code,
                   const std::string& id = "bw") {
    const double wo = Value("ladrc.roll.wo"), beta1 = Value("adrc.roll.beta1");
    const std::size_t n = Changes();
    const ApiResponse r = Call("POST", body, id);
    EXPECT_EQ(r.status, status) << body << " -> " << r.body.substr(0, 400);
    const Json j = Json::parse(r.body);
    ASSERT_TRUE(j.contains("error")) << r.body;
    EXPECT_EQ(j["error"]["code"], code) << body << " -> " << r.body;
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty());
    EXPECT_EQ(Value("ladrc.roll.wo"), wo) << body;  // nothing changed
    EXPECT_EQ(Value("adrc.roll.beta1"), beta1) << body;
    EXPECT_EQ(Changes(), n) << body;
  }

  SessionManager sessions_;
  Api api_;
  std::shared_ptr<Session> session_;
};

TEST_F(BandwidthApiTest, GetReadsTheBandwidthsOfTheCurrentGains) {
  const Json j = Ok("GET", "");
  const Json& bw = j["bandwidths"];
  for (const char* a : {"roll", "pitch", "yaw"}) {
    const std::string ax = a;
    EXPECT_DOUBLE_EQ(bw["ladrc"][ax]["wo"].get<double>(), Value("ladrc." + ax + ".wo"));
    EXPECT_DOUBLE_EQ(bw["ladrc"][ax]["wc"].get<double>(), Value("ladrc." + ax + ".wc"));
    EXPECT_DOUBLE_EQ(bw["ladrc"][ax]["b0"].get<double>(), Value("ladrc." + ax + ".b0"));
    EXPECT_DOUBLE_EQ(bw["pid-adrc"][ax]["wo"].get<double>(), Value("adrc." + ax + ".beta1") / 3);
    const double dc = Value("adrc." + ax + ".delta_c"), a4 = Value("adrc." + ax + ".alpha4");
    EXPECT_NEAR(bw["pid-adrc"][ax]["wc"].get<double>(),
                Value("adrc." + ax + ".k2") / (2 * std::pow(dc, 1 - a4)), 1e-9);
    EXPECT_DOUBLE_EQ(bw["pid-adrc"][ax]["b0"].get<double>(), Value("adrc." + ax + ".b0"));
  }
}

TEST_F(BandwidthApiTest, LadrcSetsWoWcB0InOneChangeThatOneUndoReverts) {
  const double wo0 = Value("ladrc.roll.wo"), wc0 = Value("ladrc.roll.wc");
  const double b0 = Value("ladrc.roll.b0"), pitch0 = Value("ladrc.pitch.wo");
  const std::size_t n = Changes();
  const Json j = Ok("POST", R"({"controller":"ladrc","axes":{"roll":{"wo":41,"wc":13}}})");
  EXPECT_EQ(j["changed"]["ladrc.roll.wo"], 41);
  EXPECT_EQ(j["changed"]["ladrc.roll.wc"], 13);
  EXPECT_DOUBLE_EQ(j["bandwidths"]["ladrc"]["roll"]["wo"].get<double>(), 41);
  EXPECT_EQ(Value("ladrc.roll.wo"), 41);
  EXPECT_EQ(Value("ladrc.roll.wc"), 13);
  EXPECT_EQ(Value("ladrc.roll.b0"), b0);  // not given: kept
  EXPECT_EQ(Value("ladrc.pitch.wo"), pitch0);
  ASSERT_EQ(Changes(), n + 1);
  const Json last = ParamHistoryToJson(session_->ParamChanges())["changes"].back();
  EXPECT_EQ(last["source"], "page");
  EXPECT_TRUE(last["changes"].contains("ladrc.roll.wo"));
  EXPECT_TRUE(last["changes"].contains("ladrc.roll.wc"));
  ControlRequest undo;
  undo.action = ControlRequest::Action::kUndo;
  ASSERT_TRUE(session_->Control(undo));
  EXPECT_EQ(Value("ladrc.roll.wo"), wo0);
  EXPECT_EQ(Value("ladrc.roll.wc"), wc0);
}

TEST_F(BandwidthApiTest, PidAdrcGetsTheLinearZoneEquivalentOnEveryAxisAsOneChange) {
  const std::size_t n = Changes();
  const double before = Value("adrc.pitch.beta1");
  Ok("POST",
     R"({"controller":"pid-adrc","axes":{"roll":{"wo":20,"wc":6,"b0":1.2},"yaw":{"wo":15}}})");
  const double d = Value("adrc.roll.delta"), dc = Value("adrc.roll.delta_c");
  EXPECT_NEAR(Value("adrc.roll.beta1"), 60, 1e-9);
  EXPECT_NEAR(Value("adrc.roll.beta2"), 3 * 400 * std::pow(d, 1 - Value("adrc.roll.alpha1")), 1e-9);
  EXPECT_NEAR(Value("adrc.roll.beta3"), 8000 * std::pow(d, 1 - Value("adrc.roll.alpha2")), 1e-6);
  EXPECT_NEAR(Value("adrc.roll.k1"), 36 * std::pow(dc, 1 - Value("adrc.roll.alpha3")), 1e-9);
  EXPECT_NEAR(Value("adrc.roll.k2"), 12 * std::pow(dc, 1 - Value("adrc.roll.alpha4")), 1e-9);
  EXPECT_EQ(Value("adrc.roll.b0"), 1.2);
  EXPECT_NEAR(Value("adrc.yaw.beta1"), 45, 1e-9);
  EXPECT_EQ(Value("adrc.pitch.beta1"), before);
  EXPECT_EQ(Changes(), n + 1);  // both axes: one record
  const Json bw = Ok("GET", "")["bandwidths"]["pid-adrc"];
  EXPECT_NEAR(bw["roll"]["wo"].get<double>(), 20, 1e-12);
  EXPECT_NEAR(bw["roll"]["wc"].get<double>(), 6, 1e-12);
}

TEST_F(BandwidthApiTest, AFieldLeftOutLeavesItsGainsAsTheyAre) {
  // The paper's defaults are no bandwidth design (k1 = 6 is wc 4.36, k2 = 8 is wc 4): moving wo
  // must not rewrite k1 from wc^2.
  const double k1 = Value("adrc.roll.k1"), k2 = Value("adrc.roll.k2"), b0 = Value("adrc.roll.b0");
  const Json j = Ok("POST", R"({"controller":"pid-adrc","axes":{"roll":{"wo":12}}})");
  EXPECT_EQ(j["changed"].size(), 3u) << j.dump();  // beta1, beta2, beta3
  EXPECT_NEAR(Value("adrc.roll.beta1"), 36, 1e-9);
  EXPECT_EQ(Value("adrc.roll.k1"), k1);
  EXPECT_EQ(Value("adrc.roll.k2"), k2);
  EXPECT_EQ(Value("adrc.roll.b0"), b0);
  const double beta1 = Value("adrc.roll.beta1");
  Ok("POST", R"({"controller":"pid-adrc","axes":{"roll":{"wc":5}}})");
  EXPECT_EQ(Value("adrc.roll.beta1"), beta1);
  EXPECT_NEAR(Value("adrc.roll.k2"),
              10 * std::pow(Value("adrc.roll.delta_c"), 1 - Value("adrc.roll.alpha4")), 1e-9);
}

TEST_F(BandwidthApiTest, BadInputGetsAJsonErrorAndChangesNothing) {
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{}}})", 422, "invalid");
  ExpectError("", 400, "bad_json");
  ExpectError("[1]", 400, "bad_type");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{"wo":30}},"x":1})", 400, "unknown_field");
  ExpectError(R"({"axes":{"roll":{"wo":30}}})", 422, "invalid");
  ExpectError(R"({"controller":"smc","axes":{"roll":{"wo":30}}})", 422, "invalid");
  ExpectError(R"({"controller":"nope","axes":{"roll":{"wo":30}}})", 422, "invalid");
  ExpectError(R"({"controller":"ladrc"})", 422, "invalid");
  ExpectError(R"({"controller":"ladrc","axes":{}})", 422, "invalid");
  ExpectError(R"({"controller":"ladrc","axes":[1]})", 400, "bad_type");
  ExpectError(R"({"controller":"ladrc","axes":{"x":{"wo":30}}})", 422, "unknown_axis");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":3}})", 400, "bad_type");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{"wq":3}}})", 400, "unknown_field");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{"wo":"30"}}})", 400, "bad_type");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{"wo":-1}}})", 422, "out_of_range");
  ExpectError(R"({"controller":"pid-adrc","axes":{"roll":{"wc":0}}})", 422, "out_of_range");
  // Valid bandwidths whose gains leave the parameter table's range: all or nothing, even with
  // a good axis in the same request.
  ExpectError(R"({"controller":"pid-adrc","axes":{"pitch":{"wo":20},"roll":{"wo":1e6}}})", 422,
              "invalid_params");
  ExpectError(R"({"controller":"ladrc","axes":{"roll":{"wo":30}}})", 404, "not_found", "nope");
}

}  // namespace
}  // namespace quadlab::tuning_api_test
