// Issue 13 on the wire: per-vehicle failures and runaways (live, batch, CSV, CLI exit status,
// sweeps), the counterfactual disturbance metrics, the ground plane's `landed`, the schema.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "api.hpp"
#include "cli_run.hpp"
#include "codec.hpp"
#include "session.hpp"

// quadlab::fidelity_api_test: a unity build puts several test files in one translation unit.
namespace quadlab::fidelity_api_test {
namespace {

/// GET /api/sessions/{id}'s body: the latest frame with the samples of no frame.
std::string Snapshot(const Session& s) {
  std::string body;
  s.WithFrame([&](const Simulation& sim, const FrameMeta& m) { body = EncodeFrame(sim, m, {}); });
  return body;
}

std::string TempPath(const char* ext) {
  return ::testing::TempDir() + "quadlab_fidelity_" + std::to_string(::getpid()) + ext;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

// paper-4.1 with a tilt limit of 0.15 rad: PID/ADRC (13.7 deg of pitch) runs away, the SMC
// (7.2 deg) flies on.
const std::vector<std::string> kRunaway = {"--controllers", "pid-adrc,smc",    "--duration", "5",
                                           "--set",         "limits.tilt=0.15"};

TEST(FidelityCli, RunawayExitsWith1AndTheCsvSaysWhenAndWhy) {
  const std::string path = TempPath(".csv");
  std::vector<std::string> args = kRunaway;
  args.insert(args.end(), {"--out", path, "--quiet"});
  EXPECT_EQ(RunMain(args), 1);
  const auto lines = Lines(ReadFile(path));
  ASSERT_GT(lines.size(), 2u);
  EXPECT_NE(lines[0].find(",status,reason"), std::string::npos);
  // pid-adrc's rows end with the closing row; smc's run to t = 5.
  std::size_t closing = 0, smc_rows = 0;
  const auto header_commas = std::count(lines[0].begin(), lines[0].end(), ',');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.find(",runaway,\"") != std::string::npos) {
      ++closing;
      EXPECT_EQ(l.find(",pid-adrc,"), l.find(',')) << l;
      EXPECT_NE(l.find("roll or pitch beyond"), std::string::npos) << l;
      ASSERT_LT(i + 1, lines.size());
      EXPECT_EQ(lines[i + 1].find(",smc,"), lines[i + 1].find(',')) << "smc's rows follow";
    }
    if (l.find(",smc,") == l.find(',')) ++smc_rows;
    // Every row has the header's number of cells (the reason has no comma).
    EXPECT_EQ(std::count(l.begin(), l.end(), ','), header_commas) << l;
  }
  EXPECT_EQ(closing, 1u);
  EXPECT_EQ(smc_rows, 501u);
  std::remove(path.c_str());
  // The same run's JSON: status partial, the vehicle marked, its series shorter.
  const std::string jpath = TempPath(".json");
  args = kRunaway;
  args.insert(args.end(), {"--out", jpath, "--quiet"});
  EXPECT_EQ(RunMain(args), 1);
  const Json j = Json::parse(ReadFile(jpath));
  EXPECT_EQ(j["status"], "partial");
  EXPECT_EQ(j["vehicles"][0]["status"], "runaway");
  EXPECT_GT(j["vehicles"][0]["failure"]["t"].get<double>(), 0.0);
  EXPECT_TRUE(j["vehicles"][0]["failure"]["reason"].is_string());
  EXPECT_EQ(j["vehicles"][1]["status"], "ok");
  EXPECT_TRUE(j["vehicles"][1]["failure"].is_null());
  EXPECT_LT(j["vehicles"][0]["series"]["t"].size(), j["vehicles"][1]["series"]["t"].size());
  EXPECT_EQ(j["vehicles"][1]["series"]["t"].size(), 501u);
  std::remove(jpath.c_str());
  // Without the limit the same run is fine.
  EXPECT_EQ(RunMain({"--controllers", "pid-adrc,smc", "--duration", "5", "--quiet"}), 0);
}

TEST(FidelityCli, SweepFlagsFailedMembersAndCounterfactualOnRequest) {
  const std::string path = TempPath(".json");
  ASSERT_EQ(RunMain({"--sweep", "limits.tilt=0.15,1.5", "--controllers", "pid-adrc,smc",
                     "--duration", "5", "--threads", "2", "--out", path, "--quiet"}),
            0);
  Json j = Json::parse(ReadFile(path));
  ASSERT_EQ(j["members"].size(), 2u);
  EXPECT_EQ(j["members"][0]["status"], "partial");
  EXPECT_EQ(j["members"][0]["failed"], true);
  EXPECT_EQ(j["members"][0]["vehicles"][0]["status"], "runaway");
  EXPECT_EQ(j["members"][0]["vehicles"][1]["status"], "ok");
  EXPECT_EQ(j["members"][1]["failed"], false);
  // paper-4.2 sweep: onset-relative figures by default, counterfactual ones on request.
  auto metrics_of = [&](const Json& doc) {
    std::vector<std::string> names;
    for (const auto& r : doc["summary"])
      if (r["axis"] == "x") names.push_back(r["metric"]);
    return names;
  };
  auto has = [](const std::vector<std::string>& v, const char* n) {
    return std::find(v.begin(), v.end(), n) != v.end();
  };
  ASSERT_EQ(RunMain({"--scenario", "paper-4.2", "--seeds", "2", "--duration", "12", "--out", path,
                     "--quiet"}),
            0);
  j = Json::parse(ReadFile(path));
  EXPECT_EQ(j["counterfactual"], false);
  EXPECT_TRUE(has(metrics_of(j), "onset_peak_deviation"));
  EXPECT_FALSE(has(metrics_of(j), "peak_deviation"));
  EXPECT_TRUE(j["members"][0]["vehicles"][0]["metrics"]["x"]["peak_deviation"].is_null());
  ASSERT_EQ(RunMain({"--scenario", "paper-4.2", "--seeds", "2", "--duration", "12",
                     "--counterfactual", "--out", path, "--quiet"}),
            0);
  j = Json::parse(ReadFile(path));
  EXPECT_EQ(j["counterfactual"], true);
  EXPECT_TRUE(has(metrics_of(j), "peak_deviation"));
  EXPECT_TRUE(j["members"][0]["vehicles"][0]["metrics"]["x"]["peak_deviation"].is_number());
  std::remove(path.c_str());
}

TEST(FidelityApi, SimulateReportsTheCounterfactualAndTheRawFigure) {
  SimulateSpec spec;
  spec.config.scenario = "paper-4.2";
  spec.duration = 20;
  BatchMeta meta;
  auto runs = RunSimulate(spec, &meta);
  ASSERT_TRUE(runs);
  const Json j = Json::parse(EncodeSeriesJson(runs.value(), meta));
  const Json& z = j["vehicles"][0]["metrics"]["z"];
  EXPECT_LT(z["peak_deviation"].get<double>(), 1e-4);  // the step's own effect on z
  EXPECT_GT(z["peak_error"].get<double>(), 0.02);      // the residual climb, raw
  EXPECT_TRUE(z["onset_peak_deviation"].is_number());
  EXPECT_TRUE(z["error_recovery_time"].is_number() || z["error_recovery_time"].is_null());
  // A sweep member of /api/simulate asks with "counterfactual": true.
  auto bad = DecodeSimulateSpec(R"({"sweep":{"seeds":2,"counterfactual":"yes"}})");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().field, "sweep.counterfactual");
  auto ok = DecodeSimulateSpec(R"({"sweep":{"seeds":2,"counterfactual":true}})");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(ok.value().sweep->counterfactual);
}

/// Every SSE event of `kind` published so far on the hub, as parsed JSON.
std::vector<Json> Events(SseHub& hub, SseHub::Cursor& c, const std::string& kind) {
  std::vector<SseHub::Message> msgs;
  hub.Wait(c, std::chrono::milliseconds(0), msgs);
  std::vector<Json> out;
  for (const auto& m : msgs) {
    if (m->rfind("event: " + kind + "\n", 0) != 0) continue;
    const auto d = m->find("data: ");
    out.push_back(Json::parse(m->substr(d + 6)));
  }
  return out;
}

TEST(FidelityLive, AFailedVehicleIsAnnouncedAndTheOthersFlyOn) {
  SessionManager mgr(SessionOptions{}, 4);
  SessionSpec spec;
  spec.id = "fail";
  spec.controllers = {ControllerKind::kPidAdrc, ControllerKind::kSmc};
  spec.realtime = false;  // stepped
  spec.params.values = {{"limits.tilt", 0.15}};
  auto created = mgr.Create(spec);
  ASSERT_TRUE(created) << created.error().message;
  auto s = created.value();
  auto hub = s->hub();
  SseHub::Cursor cur = hub->NewCursor();
  ControlRequest step;
  step.action = ControlRequest::Action::kStep;
  step.steps = 5000;
  ASSERT_TRUE(s->Control(step));
  bool announced = false;
  for (const Json& e : Events(*hub, cur, "status"))
    if (e["event"] == "vehicle_failed") {
      announced = true;
      EXPECT_EQ(e["vehicles"][0]["status"], "runaway");
      EXPECT_EQ(e["vehicles"][1]["status"], "ok");
      EXPECT_TRUE(e["reason"].is_string());
    }
  EXPECT_TRUE(announced) << "no status event for the runaway";
  Json snap = Json::parse(Snapshot(*s));
  EXPECT_NEAR(snap["t"].get<double>(), 5.0, 1e-9);  // the session went on
  EXPECT_EQ(snap["vehicles"][0]["status"], "runaway");
  const double t_fail = snap["vehicles"][0]["failure"]["t"];
  ControlRequest resume;
  resume.action = ControlRequest::Action::kResume;
  ASSERT_TRUE(s->Control(resume));
  EXPECT_EQ(Json::parse(Snapshot(*s))["status"], "partial");
  // History: the runaway's samples end at its failure; the CSV says so in its closing row.
  BatchMeta meta;
  const auto hist = s->History(-1, &meta);
  ASSERT_EQ(hist.size(), 2u);
  EXPECT_LE(hist[0].samples.back().t, t_fail + 1e-9);
  EXPECT_GE(hist[1].samples.back().t, 5.0 - 1e-9);
  EXPECT_EQ(Json::parse(EncodeSeriesJson(hist, meta))["status"], "partial");
  EXPECT_NE(EncodeSeriesCsv(hist).find(",runaway,\""), std::string::npos);
  // Live: no counterfactual.
  EXPECT_TRUE(snap["vehicles"][1]["metrics"]["x"].contains("onset_peak_deviation"));
  mgr.StopAll();
}

TEST(FidelityLive, GroundPlaneShowsLandedInTheFrame) {
  SessionManager mgr(SessionOptions{}, 4);
  SessionSpec spec;
  spec.id = "ground";
  spec.realtime = false;
  spec.params.values = {{"plant.ground", 1}};
  auto created = mgr.Create(spec);
  ASSERT_TRUE(created) << created.error().message;
  // paper-4.1 starts at the origin: on the ground until the climb lifts it off.
  Json snap = Json::parse(Snapshot(*created.value()));
  EXPECT_EQ(snap["vehicles"][0]["landed"], true);
  ControlRequest step;
  step.action = ControlRequest::Action::kStep;
  step.steps = 1000;
  ASSERT_TRUE(created.value()->Control(step));
  snap = Json::parse(Snapshot(*created.value()));
  EXPECT_EQ(snap["vehicles"][0]["landed"], false);
  mgr.StopAll();
}

TEST(FidelityApi, SchemaDescribesStatusesAndTheNewMetrics) {
  SessionManager mgr(SessionOptions{}, 1);
  Api api(mgr, ApiOptions{});
  const Json doc = Json::parse(api.OpenApiJson());
  const std::string text = doc.dump();
  for (const char* s : {"\"partial\"", "\"runaway\"", "vehicle_failed", "onset_peak_deviation",
                        "peak_error", "counterfactual", "landed"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
}

}  // namespace
}  // namespace quadlab::fidelity_api_test
