// Value-level server tests: what the server answers for a known run — frames, history (JSON
// and CSV), batch runs (JSON and CSV), metrics, sweep summaries and envelopes — compared field
// by field, sample by sample, with the core's own values for the same run (tests/server/
// recorded_request.hpp names every field independently of the codec). A swapped field, column
// or metric fails here; so does a time scale that is not applied.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "http_server.hpp"
#include "in_process_server.hpp"
#include "recorded_request.hpp"
#include "sweep.hpp"

// quadlab::values_test: a unity build puts several test files in one translation unit.
namespace quadlab::values_test {
namespace {

using testrec::Differs;
using testrec::Exchange;
using testrec::Field;
using testrec::SampleFields;

class ValuesTest : public testing_support::SuiteServer<ValuesTest> {
 protected:
  static void SetUpTestSuite() {
    ServerOptions opt;
    opt.create_default = false;
    StartSuiteServer(opt);
  }
  static Exchange Send(const std::string& method, const std::string& path,
                       const std::string& body = "") {
    return testrec::Send(Port(), method, path, body);
  }
};

/// The core's run of a config: a fresh Simulation, the patch applied at t = 0.
Simulation CoreSim(const char* scenario, std::vector<ControllerKind> ks, std::uint64_t seed,
                   const std::vector<std::pair<std::string, double>>& patch = {}) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = std::move(ks);
  cfg.seed = seed;
  Simulation sim(cfg);
  EXPECT_TRUE(sim.Patch(patch).empty());
  return sim;
}

/// Compares columnar series {"t":[...],"x":[...],...} with the core's samples, every column
/// and every sample; returns the number of mismatches (the first few are printed).
int CompareSeries(const Json& series, const std::vector<Sample>& want, const std::string& what) {
  int bad = 0;
  for (const Field& f : SampleFields()) {
    if (!series.contains(f.name) || !series[f.name].is_array() ||
        series[f.name].size() != want.size()) {
      ADD_FAILURE() << what << ": column " << f.name << " missing or of the wrong length";
      ++bad;
      continue;
    }
    for (std::size_t k = 0; k < want.size(); ++k) {
      const std::string d = Differs(series[f.name][k], f.get(want[k]));
      if (!d.empty() && ++bad <= 5)
        ADD_FAILURE() << what << " " << f.name << "[" << k << "]: " << d;
    }
  }
  return bad;
}

/// Checks a CSV (header t,controller,<columns>; rows grouped by vehicle) against the core.
void CompareCsv(const std::string& csv, const std::vector<SeriesResult>& want) {
  std::istringstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const auto header = testrec::SplitCsv(line);
  // t, controller, the sample fields, then status and reason (empty on every sample row; a
  // failed vehicle's closing row fills them, docs/api.md).
  ASSERT_EQ(header.size(), SampleFields().size() + 3) << line;
  EXPECT_EQ(header[0], "t");
  EXPECT_EQ(header[1], "controller");
  EXPECT_EQ(header[header.size() - 2], "status");
  EXPECT_EQ(header.back(), "reason");
  // Column index of each field by its header name.
  std::map<std::string, std::size_t> col;
  for (std::size_t c = 0; c < header.size(); ++c) col[header[c]] = c;
  for (const Field& f : SampleFields()) ASSERT_TRUE(col.count(f.name)) << f.name;
  int bad = 0;
  std::size_t rows = 0;
  for (const SeriesResult& v : want)
    for (const Sample& s : v.samples) {
      ASSERT_TRUE(std::getline(in, line)) << "CSV ends after " << rows << " rows";
      ++rows;
      const auto cells = testrec::SplitCsv(line);
      ASSERT_EQ(cells.size(), header.size()) << line;
      EXPECT_EQ(cells[1], ControllerId(v.kind));
      EXPECT_EQ(cells[cells.size() - 2], "") << "status on a sample row";
      EXPECT_EQ(cells.back(), "") << "reason on a sample row";
      for (const Field& f : SampleFields()) {
        const double got = testrec::CsvValue(cells[col[f.name]]), w = f.get(s);
        const bool same = std::isfinite(w) ? got == w : cells[col[f.name]].empty();
        if (!same && ++bad <= 5)
          ADD_FAILURE() << "CSV row " << rows << " " << f.name << ": want " << w << ", got '"
                        << cells[col[f.name]] << "'";
      }
    }
  EXPECT_FALSE(std::getline(in, line) && !line.empty()) << "extra CSV row: " << line;
  EXPECT_EQ(bad, 0);
}

// ---------------------------------------------------------------- batch runs

constexpr const char* kSimulateBody =
    R"({"scenario":"paper-4.2","controllers":["pid-adrc","smc"],"duration":12,"seed":3,)"
    R"("params":{"adrc.roll.k1":7},)"
    R"("disturbances":[{"kind":"gust","channel":"y","magnitude":1.5,"start":4,"duration":2}]})";

std::vector<SeriesResult> CoreSimulateRun() {
  Simulation sim = CoreSim("paper-4.2", {ControllerKind::kPidAdrc, ControllerKind::kSmc}, 3,
                           {{"adrc.roll.k1", 7}});
  DisturbanceSpec g;
  g.kind = DisturbanceKind::kGust;
  g.channel = Channel::kY;
  g.magnitude = 1.5;
  g.start = 4;
  g.duration = 2;
  sim.disturbances().Add(g);
  return RunBatch(sim, 12);
}

TEST_F(ValuesTest, SimulateJsonIsTheCoresRunFieldByField) {
  const Exchange x = Send("POST", "/api/simulate", kSimulateBody);
  ASSERT_EQ(x.status, 200) << x.response.substr(0, 300);
  const Json j = x.json();
  const auto want = CoreSimulateRun();
  ASSERT_EQ(j["vehicles"].size(), want.size());
  EXPECT_EQ(j["status"], "ok");
  std::vector<std::string> names;
  for (const Field& f : SampleFields()) names.emplace_back(f.name);
  EXPECT_EQ(j["columns"].get<std::vector<std::string>>(), names);
  for (std::size_t i = 0; i < want.size(); ++i) {
    const Json& v = j["vehicles"][i];
    EXPECT_EQ(v["controller"], ControllerId(want[i].kind));
    EXPECT_EQ(CompareSeries(v["series"], want[i].samples, "simulate"), 0);
    EXPECT_EQ(testrec::CompareMetrics(v["metrics"], want[i].metrics,
                                      [](const std::string& m) { ADD_FAILURE() << m; }),
              0);
  }
  // The run is not trivial: some axis has a defined rise and settling time that differ (a swap
  // of the two shows), and the step at 10 s gives a peak deviation.
  bool distinct = false;
  for (const auto& m : want[0].metrics)
    distinct = distinct || (std::isfinite(m.rise_time) && std::isfinite(m.settling_time) &&
                            m.rise_time != m.settling_time);
  EXPECT_TRUE(distinct);
  EXPECT_TRUE(std::isfinite(want[0].metrics[3].peak_deviation));
}

TEST_F(ValuesTest, SimulateCsvIsTheCoresRunCellByCell) {
  const Exchange x = Send("POST", "/api/simulate?format=csv", kSimulateBody);
  ASSERT_EQ(x.status, 200) << x.response.substr(0, 300);
  EXPECT_EQ(x.content_type.rfind("text/csv", 0), 0u) << x.content_type;
  CompareCsv(x.response, CoreSimulateRun());
}

// ---------------------------------------------------------------- a stepped session

/// A session created to be stepped, advanced by `steps` physics steps in two commands.
std::string SteppedSession(int port, int steps) {
  const Exchange c = testrec::Send(
      port, "POST", "/api/sessions",
      R"({"scenario":"paper-4.2","controllers":["pid-adrc","smc"],"seed":7,"realtime":false,)"
      R"("params":{"smc.lambda":0.8}})");
  EXPECT_EQ(c.status, 201) << c.response;
  const std::string id = c.json()["id"];
  const int first = steps / 3;
  for (int n : {first, steps - first}) {
    const Exchange s = testrec::Send(port, "POST", "/api/sessions/" + id + "/control",
                                     R"({"action":"step","steps":)" + std::to_string(n) + "}");
    EXPECT_EQ(s.status, 200) << s.response;
  }
  return id;
}

Simulation CoreStepped(int steps, std::vector<SeriesResult>* samples = nullptr) {
  Simulation sim = CoreSim("paper-4.2", {ControllerKind::kPidAdrc, ControllerKind::kSmc}, 7,
                           {{"smc.lambda", 0.8}});
  const double duration = steps * sim.dt();
  if (samples) {
    *samples = RunBatch(sim, duration);
  } else {
    for (int k = 0; k < steps; ++k) sim.Step();
  }
  return sim;
}

TEST_F(ValuesTest, SnapshotFrameIsTheCoresStateFieldByField) {
  constexpr int kSteps = 10500;  // 10.5 s: past the §4.2 step at 10 s (peak deviation defined)
  const std::string id = SteppedSession(server_->port(), kSteps);
  const Exchange x = Send("GET", "/api/sessions/" + id);
  ASSERT_EQ(x.status, 200);
  const Json f = x.json();
  const Simulation sim = CoreStepped(kSteps);
  EXPECT_EQ(f["t"], sim.time());
  EXPECT_EQ(f["status"], "paused");
  const Reference ref = sim.CurrentReference();
  EXPECT_EQ(Differs(f["reference"]["x"], ref.x), "");
  EXPECT_EQ(Differs(f["reference"]["y"], ref.y), "");
  EXPECT_EQ(Differs(f["reference"]["z"], ref.z), "");
  EXPECT_EQ(Differs(f["reference"]["yaw"], ref.yaw), "");
  ASSERT_EQ(f["vehicles"].size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Vehicle& v = sim.vehicles()[i];
    const Json& j = f["vehicles"][i];
    EXPECT_EQ(j["controller"], ControllerId(v.kind));
    const std::pair<const char*, double> state[] = {
        {"x", v.state.x},     {"y", v.state.y},   {"z", v.state.z},       {"vx", v.state.vx},
        {"vy", v.state.vy},   {"vz", v.state.vz}, {"roll", v.state.roll}, {"pitch", v.state.pitch},
        {"yaw", v.state.yaw}, {"p", v.state.p},   {"q", v.state.q},       {"r", v.state.r}};
    for (const auto& [k, want] : state)
      EXPECT_EQ(Differs(j["state"][k], want), "") << "state." << k;
    EXPECT_EQ(Differs(j["attitude_ref"]["roll"], v.out.roll_ref), "");
    EXPECT_EQ(Differs(j["attitude_ref"]["pitch"], v.out.pitch_ref), "");
    EXPECT_EQ(Differs(j["attitude_ref"]["yaw"], v.out.yaw_ref), "");
    const std::pair<const char*, double> input[] = {
        {"u1", v.out.u.u1}, {"u2", v.out.u.u2}, {"u3", v.out.u.u3}, {"u4", v.out.u.u4}};
    for (const auto& [k, want] : input) EXPECT_EQ(Differs(j["input"][k], want), "") << k;
    const std::pair<const char*, double> dist[] = {{"x", v.dist.x},         {"y", v.dist.y},
                                                   {"z", v.dist.z},         {"roll", v.dist.roll},
                                                   {"pitch", v.dist.pitch}, {"yaw", v.dist.yaw}};
    for (const auto& [k, want] : dist) EXPECT_EQ(Differs(j["disturbance"][k], want), "") << k;
    const char* axes[] = {"roll", "pitch", "yaw"};
    for (int a = 0; a < 3; ++a) {
      const AxisInternals& ai = v.out.axis[a];
      const Json& ij = j["internals"][axes[a]];
      const std::pair<const char*, double> in[] = {
          {"td_x1", ai.td_x1},   {"td_x2", ai.td_x2}, {"eso_z1", ai.eso_z1},  {"eso_z2", ai.eso_z2},
          {"eso_z3", ai.eso_z3}, {"u0", ai.u0},       {"f_true", v.f_true[a]}};
      for (const auto& [k, want] : in) EXPECT_EQ(Differs(ij[k], want), "") << axes[a] << "." << k;
    }
    const std::pair<const char*, double> smc[] = {
        {"s_x", v.out.s_x}, {"s_y", v.out.s_y}, {"s_z", v.out.s_z}, {"s_yaw", v.out.s_yaw}};
    for (const auto& [k, want] : smc) EXPECT_EQ(Differs(j["internals"]["smc"][k], want), "") << k;
    std::array<AxisMetrics, 6> m;
    for (int a = 0; a < 6; ++a) m[a] = sim.Metrics(i, a);
    EXPECT_EQ(
        testrec::CompareMetrics(j["metrics"], m, [](const std::string& s) { ADD_FAILURE() << s; }),
        0);
  }
  // Distinct values where a swap would hide: roll and pitch, rise and settling time.
  const Vehicle& v0 = sim.vehicles()[0];
  EXPECT_NE(v0.state.roll, v0.state.pitch);
  EXPECT_NE(sim.Metrics(0, 0).rise_time, sim.Metrics(0, 0).settling_time);
  EXPECT_NE(v0.dist.roll, v0.dist.pitch);  // independent noise per channel
  Send("DELETE", "/api/sessions/" + id);
}

TEST_F(ValuesTest, StreamedFrameSamplesAreTheCoresSamples) {
  constexpr int kSteps = 2400;  // 2.4 s: 240 samples, under a frame's 256
  const std::string id = SteppedSession(server_->port(), kSteps);
  std::vector<SeriesResult> want;
  CoreStepped(kSteps, &want);
  // The latest frame, once the session thread has published the one after the last step.
  httplib::Client cli("127.0.0.1", server_->port());
  cli.set_read_timeout(10, 0);
  std::string buf;
  Json frame;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  cli.Get(("/api/sessions/" + id + "/events").c_str(), [&](const char* d, std::size_t n) {
    buf.append(d, n);
    std::size_t end;
    while ((end = buf.find("\n\n")) != std::string::npos) {
      const std::string block = buf.substr(0, end);
      buf.erase(0, end + 2);
      const auto data = block.find("data: ");
      if (block.rfind("event: frame", 0) == 0 && data != std::string::npos) {
        Json j = Json::parse(block.substr(data + 6), nullptr, false);
        if (!j.is_discarded() && j["t"] == kSteps * 0.001) frame = std::move(j);
      }
    }
    return frame.is_null() && std::chrono::steady_clock::now() < deadline;
  });
  ASSERT_FALSE(frame.is_null()) << "no frame at t = 2.4 s";
  ASSERT_EQ(frame["samples"].size(), 2u);
  std::size_t compared = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    const Json& s = frame["samples"][i];
    EXPECT_EQ(s["controller"], ControllerId(want[i].kind));
    const auto& ts = s["t"];
    ASSERT_GT(ts.size(), 50u);
    // Frame samples are the last ones recorded: align them with the core's by time.
    std::vector<Sample> w;
    for (const auto& t : ts) {
      const auto k = static_cast<std::size_t>(std::llround(t.get<double>() / 0.01));
      ASSERT_LT(k, want[i].samples.size());
      w.push_back(want[i].samples[k]);
    }
    EXPECT_EQ(CompareSeries(s, w, "frame samples"), 0);
    compared += w.size();
  }
  EXPECT_GT(compared, 100u);
  Send("DELETE", "/api/sessions/" + id);
}

TEST_F(ValuesTest, HistoryJsonAndCsvAreTheCoresSamples) {
  constexpr int kSteps = 3000;
  const std::string id = SteppedSession(server_->port(), kSteps);
  std::vector<SeriesResult> want;
  CoreStepped(kSteps, &want);
  ASSERT_EQ(want[0].samples.size(), 301u);
  const Exchange j = Send("GET", "/api/sessions/" + id + "/history");
  ASSERT_EQ(j.status, 200);
  const Json h = j.json();
  ASSERT_EQ(h["vehicles"].size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(h["vehicles"][i]["controller"], ControllerId(want[i].kind));
    EXPECT_EQ(CompareSeries(h["vehicles"][i]["series"], want[i].samples, "history"), 0);
    EXPECT_EQ(testrec::CompareMetrics(h["vehicles"][i]["metrics"], want[i].metrics,
                                      [](const std::string& s) { ADD_FAILURE() << s; }),
              0);
  }
  const Exchange c = Send("GET", "/api/sessions/" + id + "/history?format=csv");
  ASSERT_EQ(c.status, 200);
  CompareCsv(c.response, want);
  // since=T keeps the samples with t > T, still the core's values.
  const Exchange s = Send("GET", "/api/sessions/" + id + "/history?since=2.5");
  ASSERT_EQ(s.status, 200);
  const Json hs = s.json();
  std::vector<Sample> tail(want[1].samples.begin() + 251, want[1].samples.end());
  EXPECT_EQ(CompareSeries(hs["vehicles"][1]["series"], tail, "history since"), 0);
  Send("DELETE", "/api/sessions/" + id);
}

// ---------------------------------------------------------------- sweeps

double Percentile(std::vector<double> v, double p) {  // linear between closest ranks
  std::sort(v.begin(), v.end());
  const double pos = p / 100 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

TEST_F(ValuesTest, SweepMembersSummaryAndEnvelopesAreTheCoresRuns) {
  const double kps[] = {0.4, 0.5, 0.6, 0.8, 1.0, 1.2};
  std::string sets;
  for (double kp : kps)
    sets += (sets.empty() ? "" : ",") + std::string(R"({"pid.x.kp":)") + std::to_string(kp) + "}";
  const Exchange x =
      Send("POST", "/api/simulate",
           R"({"scenario":"paper-4.1","controllers":["pid-adrc","smc"],)"
           R"("duration":8,"sweep":{"param_sets":[)" +
               sets + R"(],"envelope_period":0.5,"envelope_columns":["x","pitch"]}})");
  ASSERT_EQ(x.status, 200) << x.response.substr(0, 300);
  const Json j = x.json();
  const std::size_t n = std::size(kps);
  ASSERT_EQ(j["members"].size(), n);
  // The core's runs, one per parameter set.
  std::vector<std::vector<SeriesResult>> runs;
  for (double kp : kps) {
    Simulation sim = CoreSim("paper-4.1", {ControllerKind::kPidAdrc, ControllerKind::kSmc}, 1,
                             {{"pid.x.kp", kp}});
    runs.push_back(RunBatch(sim, 8));
  }
  for (std::size_t m = 0; m < n; ++m)
    for (std::size_t v = 0; v < 2; ++v)
      EXPECT_EQ(
          testrec::CompareMetrics(j["members"][m]["vehicles"][v]["metrics"], runs[m][v].metrics,
                                  [&](const std::string& s) { ADD_FAILURE() << m << " " << s; }),
          0);
  // Summary: mean and percentiles over the members, recomputed here from the core's metrics.
  int checked = 0;
  for (const Json& row : j["summary"]) {
    const std::string ctl = row["controller"], axis = row["axis"], metric = row["metric"];
    const std::size_t v = ctl == "pid-adrc" ? 0 : 1;
    const int a =
        static_cast<int>(std::find(std::begin(testrec::kAxes), std::end(testrec::kAxes), axis) -
                         std::begin(testrec::kAxes));
    ASSERT_LT(a, 6) << axis;
    double AxisMetrics::*mem = nullptr;
    for (const auto& f : testrec::MetricFields())
      if (metric == f.name) mem = f.member;
    ASSERT_NE(mem, nullptr) << metric;
    std::vector<double> vals;
    for (const auto& r : runs)
      if (std::isfinite(r[v].metrics[a].*mem)) vals.push_back(r[v].metrics[a].*mem);
    EXPECT_EQ(row["n"], vals.size()) << ctl << " " << axis << " " << metric;
    if (vals.empty()) continue;
    double mean = 0;
    for (double y : vals) mean += y;
    mean /= static_cast<double>(vals.size());
    EXPECT_NEAR(row["mean"].get<double>(), mean, 1e-12 * (1 + std::fabs(mean))) << metric;
    for (const auto& [key, p] : {std::pair{"p5", 5.0}, {"p50", 50.0}, {"p95", 95.0}}) {
      const double want = Percentile(vals, p);
      EXPECT_NEAR(row[key].get<double>(), want, 1e-12 * (1 + std::fabs(want)))
          << ctl << " " << axis << " " << metric << " " << key;
    }
    ++checked;
  }
  EXPECT_GE(checked, 20);
  // Envelopes: every 0.5 s, percentiles over the members of the core's samples.
  const Json& env = j["envelope"];
  ASSERT_EQ(env["t"].size(), 17u);  // 0, 0.5, ..., 8
  const char* cols[] = {"x", "pitch"};
  int bands = 0;
  for (std::size_t v = 0; v < 2; ++v)
    for (const char* col : cols) {
      const Field* f = nullptr;
      for (const Field& g : SampleFields())
        if (std::string(g.name) == col) f = &g;
      ASSERT_NE(f, nullptr);
      for (std::size_t k = 0; k < env["t"].size(); ++k) {
        std::vector<double> at;
        for (const auto& r : runs) at.push_back(f->get(r[v].samples[k * 50]));
        for (const auto& [key, p] :
             {std::pair{"p5", 5.0}, {"p25", 25.0}, {"p50", 50.0}, {"p75", 75.0}, {"p95", 95.0}}) {
          const double want = Percentile(at, p);
          const Json& got = env["vehicles"][v]["columns"][col][key][k];
          ASSERT_TRUE(got.is_number()) << col << " " << key << " " << k;
          EXPECT_NEAR(got.get<double>(), want, 1e-12 * (1 + std::fabs(want)))
              << col << " " << key << " t " << k * 0.5;
          ++bands;
        }
      }
    }
  EXPECT_EQ(bands, 2 * 2 * 17 * 5);
}

// ---------------------------------------------------------------- time scale

// time_scale 2 runs the simulation at about twice the sim time per wall second of time_scale 1.
// Both sessions are measured over the same wall window, so a loaded machine slows both alike;
// the ratio must be near 2 (1x would give 1). Retried: it is a statistical property.
TEST_F(ValuesTest, TimeScaleTwoRunsTwiceAsFast) {
  auto create = [&](double scale) {
    const Exchange c =
        Send("POST", "/api/sessions",
             R"({"scenario":"paper-4.1","time_scale":)" + std::to_string(scale) + "}");
    EXPECT_EQ(c.status, 201) << c.response;
    return c.json()["id"].get<std::string>();
  };
  const std::string one = create(1), two = create(2);
  auto times = [&] {
    const Json list = Send("GET", "/api/sessions").json();  // one request: the same instant
    double a = NAN, b = NAN;
    for (const auto& s : list) {
      if (s["id"] == one) a = s["t"];
      if (s["id"] == two) b = s["t"];
    }
    return std::pair{a, b};
  };
  double ratio = NAN;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto [a0, b0] = times();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const auto [a1, b1] = times();
    ratio = (b1 - b0) / (a1 - a0);
    if (ratio > 1.7 && ratio < 2.3) break;
  }
  EXPECT_GT(ratio, 1.7);
  EXPECT_LT(ratio, 2.3);
  Send("DELETE", "/api/sessions/" + one);
  Send("DELETE", "/api/sessions/" + two);
}

}  // namespace
}  // namespace quadlab::values_test

namespace quadlab::values_test {
namespace {

// The history is a ring of `history_seconds` of samples per vehicle: past its cap the oldest
// samples go, the newest stay, and what stays is still the core's run.
TEST(HistoryRing, DropsTheOldestSamplesAtItsCap) {
  SessionOptions opt;
  opt.history_seconds = 1.5;  // 150 samples at 0.01 s
  SessionManager sessions(opt, 2);
  SessionSpec spec;
  spec.realtime = false;
  spec.controllers = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
  auto created = sessions.Create(spec);
  ASSERT_TRUE(created) << created.error().message;
  Session& s = *created.value();
  ControlRequest step;
  step.action = ControlRequest::Action::kStep;
  step.steps = 1000;  // 1 s: 101 samples (t = 0 included), under the cap
  ASSERT_TRUE(s.Control(step));
  auto h = s.History(-1, nullptr);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].samples.size(), 101u);
  EXPECT_EQ(h[0].samples.front().t, 0.0);
  step.steps = 3000;  // to t = 4 s: 401 samples recorded, the last 150 kept
  ASSERT_TRUE(s.Control(step));
  h = s.History(-1, nullptr);
  Simulation core = CoreSim("paper-4.1", spec.controllers, 1);
  const auto want = RunBatch(core, 4.0);
  for (std::size_t v = 0; v < 2; ++v) {
    ASSERT_EQ(h[v].samples.size(), 150u) << v;
    EXPECT_NEAR(h[v].samples.front().t, 2.51, 1e-9);
    EXPECT_NEAR(h[v].samples.back().t, 4.0, 1e-9);
    for (std::size_t k = 0; k < 150; ++k) {
      const Sample& got = h[v].samples[k];
      const Sample& w = want[v].samples[251 + k];
      for (const Field& f : SampleFields()) {
        const double a = f.get(got), b = f.get(w);
        ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << f.name << " at " << w.t;
      }
    }
  }
  s.Stop();
}

}  // namespace
}  // namespace quadlab::values_test
