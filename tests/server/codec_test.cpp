// Codec tests: pure functions, no sockets.
#include "codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

// quadlab::codec_test: a unity build puts several test files in one translation unit.
namespace quadlab::codec_test {
namespace {

std::vector<SeriesResult> ShortRun(std::vector<ControllerKind> kinds, double duration) {
  SimConfig cfg;
  cfg.controllers = std::move(kinds);
  Simulation sim(cfg);
  return RunBatch(sim, duration);
}

std::vector<std::string> SplitLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

TEST(CodecNumbers, NonFiniteBecomesNullOrEmpty) {
  std::string j, c;
  AppendJsonNumber(j, std::nan(""));
  AppendCsvNumber(c, INFINITY);
  EXPECT_EQ(j, "null");
  EXPECT_EQ(c, "");
}

TEST(CodecNumbers, ShortestRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, 123456789.123456789, -2.5}) {
    std::string s;
    AppendCsvNumber(s, v);
    EXPECT_EQ(std::stod(s), v) << s;
  }
}

TEST(CodecSeries, CsvHasDocumentedColumnsAndIncreasingTime) {
  auto runs = ShortRun({ControllerKind::kPidAdrc, ControllerKind::kSmc}, 0.5);
  const std::string csv = EncodeSeriesCsv(runs);
  std::stringstream ss(csv);
  std::string line;
  ASSERT_TRUE(std::getline(ss, line));
  auto header = SplitLine(line);
  std::vector<std::string> expected = SampleColumns();
  expected.insert(expected.begin() + 1, "controller");
  expected.push_back("status");  // the closing row of a failed vehicle: status, reason
  expected.push_back("reason");
  EXPECT_EQ(header, expected);
  std::map<std::string, double> last_t;
  std::size_t rows = 0;
  while (std::getline(ss, line)) {
    auto cells = SplitLine(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    const double t = std::stod(cells[0]);
    if (last_t.count(cells[1])) {
      EXPECT_GT(t, last_t[cells[1]]);
    }
    last_t[cells[1]] = t;
    ++rows;
    EXPECT_EQ(line.find("nan"), std::string::npos);
  }
  EXPECT_EQ(rows, runs[0].samples.size() + runs[1].samples.size());
  EXPECT_EQ(last_t.size(), 2u);
}

TEST(CodecSeries, JsonParsesWithNullForNaN) {
  auto runs = ShortRun({ControllerKind::kSmc}, 0.2);  // SMC has no ESO signals: NaN -> null
  BatchMeta meta;
  meta.scenario = "paper-4.1";
  meta.duration = 0.2;
  const std::string s = EncodeSeriesJson(runs, meta);
  EXPECT_EQ(s.find("nan"), std::string::npos);
  Json j = Json::parse(s);
  EXPECT_EQ(j["vehicles"][0]["controller"], "smc");
  EXPECT_EQ(j["vehicles"][0]["series"]["t"].size(), runs[0].samples.size());
  EXPECT_TRUE(j["vehicles"][0]["series"]["roll_eso_z3"][0].is_null());
  EXPECT_TRUE(j["vehicles"][0]["metrics"].contains("yaw"));
  EXPECT_TRUE(j["vehicles"][0]["metrics"]["x"].contains("settling_time"));
}

TEST(CodecFrame, HasSchemaFieldsAndNoNonFinite) {
  SimConfig cfg;
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kSmc};
  Simulation sim(cfg);
  for (int i = 0; i < 100; ++i) sim.Step();
  FrameMeta meta;
  meta.session = "x";
  meta.seq = 7;
  const Json j = FrameToJson(sim, meta, {{sim.MakeSample(0)}, {}});
  for (const char* k : {"session", "seq", "t", "status", "time_scale", "rtf", "reference",
                        "vehicles", "samples", "disturbances"})
    EXPECT_TRUE(j.contains(k)) << k;
  const Json& v = j["vehicles"][0];
  for (const char* k :
       {"controller", "state", "attitude_ref", "input", "disturbance", "internals", "metrics"})
    EXPECT_TRUE(v.contains(k)) << k;
  EXPECT_TRUE(v["internals"]["roll"].contains("eso_z3"));
  EXPECT_EQ(j["samples"][0]["t"].size(), 1u);
  EXPECT_EQ(j["samples"][1]["t"].size(), 0u);
  EXPECT_EQ(j.dump().find("nan"), std::string::npos);
}

TEST(CodecDecode, ParamPatchCollectsEveryKeyError) {
  auto r = DecodeParamPatch(R"({"adrc.roll.beta1": 40, "nope": 1, "pid.x.kp": "a"})");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value().values.size(), 1u);
  EXPECT_EQ(r.value().errors.size(), 2u);
  EXPECT_FALSE(DecodeParamPatch("[1,2]").ok());
  EXPECT_EQ(DecodeParamPatch("{").error().code, "bad_json");
}

TEST(CodecDecode, DisturbanceDefaultsAndErrors) {
  auto d = DecodeDisturbance(R"({"kind":"step","channel":"roll"})", 12.5);
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(d.value().start, 12.5);
  EXPECT_TRUE(std::isinf(d.value().duration));
  auto g = DecodeDisturbance(R"({"kind":"gust","channel":"x","duration":null})", 0);
  ASSERT_TRUE(g.ok());
  EXPECT_DOUBLE_EQ(g.value().duration, 2.0);
  EXPECT_EQ(DecodeDisturbance(R"({"channel":"roll"})", 0).error().status, 422);
  EXPECT_EQ(DecodeDisturbance(R"({"kind":"step","channel":"roll","bogus":1})", 0).error().status,
            400);
  EXPECT_EQ(
      DecodeDisturbance(R"({"kind":"step","channel":"roll","magnitude":"1"})", 0).error().code,
      "bad_type");
  EXPECT_EQ(
      DecodeDisturbance(R"({"kind":"step","channel":"roll","magnitude":1e300})", 0).error().code,
      "out_of_range");
  EXPECT_EQ(
      DecodeDisturbance(R"({"kind":"step","channel":"roll","magnitude":1e999})", 0).error().status,
      400);
  EXPECT_EQ(DecodeDisturbance(R"({"kind":"warp","channel":"roll"})", 0).error().field, "kind");
}

TEST(CodecDecode, SessionAndSimulateSpecs) {
  auto s = DecodeSessionSpec(R"({"scenario":"paper-4.2","controllers":["pid-adrc","smc"],
                                  "seed":7,"realtime":false})");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s.value().controllers.size(), 2u);
  EXPECT_FALSE(s.value().realtime);
  EXPECT_TRUE(DecodeSessionSpec("").ok());  // all defaults
  EXPECT_EQ(DecodeSessionSpec(R"({"controllers":["x"]})").error().status, 422);
  EXPECT_EQ(DecodeSessionSpec(R"({"controllers":[]})").error().status, 422);
  EXPECT_EQ(DecodeSessionSpec(R"({"controllers":["smc","smc"]})").error().status, 422);
  EXPECT_EQ(DecodeSessionSpec(R"({"seed":-1})").error().status, 422);
  EXPECT_EQ(DecodeSessionSpec(R"({"seed":1.5})").error().code, "not_integer");
  EXPECT_EQ(DecodeSessionSpec(R"({"id":"a b"})").error().field, "id");
  EXPECT_EQ(DecodeSessionSpec(R"({"scenario":"nope"})").error().field, "scenario");

  auto b = DecodeSimulateSpec(R"({"duration":5,"disturbances":[{"kind":"step","channel":"yaw"}],
                                   "reference":{"z":2}})");
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_DOUBLE_EQ(b.value().disturbances[0].start, 0.0);
  EXPECT_EQ(DecodeSimulateSpec(R"({"duration":1e6})").error().field, "duration");
  EXPECT_EQ(DecodeSimulateSpec(R"({"sample_period":0.0015})").error().field, "sample_period");
  EXPECT_EQ(DecodeSimulateSpec(R"({"disturbances":[{"kind":"step"}]})").error().field,
            "disturbances[0].channel");
  EXPECT_EQ(DecodeSimulateSpec(R"({"duration":600,"sample_period":0.001})").error().field,
            "duration");  // too many samples
}

TEST(CodecDecode, ControlAndReference) {
  auto c = DecodeControl(R"({"action":"step","steps":10})");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.value().steps, 10);
  EXPECT_TRUE(DecodeControl(R"({"time_scale":2})").ok());
  EXPECT_EQ(DecodeControl(R"({"time_scale":20})").error().code, "out_of_range");
  EXPECT_EQ(DecodeControl(R"({"action":"fly"})").error().status, 422);
  EXPECT_EQ(DecodeControl(R"({"action":"pause","steps":3})").error().field, "steps");
  EXPECT_EQ(DecodeControl(R"({"action":"step","steps":0})").error().field, "steps");
  auto l = DecodeControl(R"({"action":"load","scenario":"paper-4.2","controllers":["smc"]})");
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(*l.value().scenario, "paper-4.2");
  EXPECT_EQ(DecodeControl(R"({"action":"pause","scenario":"paper-4.2"})").error().status, 422);

  auto r = DecodeReference(R"({"x":1,"yaw":0.5})");
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r.value().y.has_value());
  EXPECT_EQ(DecodeReference(R"({"x":1e9})").error().code, "out_of_range");
  EXPECT_EQ(DecodeReference(R"({"w":1})").error().status, 400);
  EXPECT_EQ(DecodeReference(R"({"x":null})").error().code, "bad_type");
}

// Decoders must never throw, whatever the bytes (a cheap in-process fuzz).
TEST(CodecDecode, NeverThrowsOnGarbage) {
  std::mt19937 rng(42);
  const std::vector<std::string> seeds = {
      R"({"kind":"step","channel":"roll","magnitude":1,"start":2,"duration":null})",
      R"({"scenario":"paper-4.1","controllers":["pid-adrc","smc"],"duration":3,"params":{"a":1},
          "disturbances":[{"kind":"noise","channel":"x"}],"reference":{"x":1}})",
      R"({"action":"load","steps":5,"time_scale":1,"controllers":["smc"],"seed":1})",
      R"({"adrc.roll.beta1": 40, "smc.M": true})"};
  for (int i = 0; i < 3000; ++i) {
    std::string s = seeds[i % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t pos = rng() % s.size();
      switch (rng() % 3) {
        case 0:
          s[pos] = static_cast<char>(rng() % 256);
          break;
        case 1:
          s.erase(pos, 1 + rng() % 4);
          break;
        default: {
          const char c = "{}[]\",:0e-9nt"[rng() % 13];
          s.insert(s.begin() + static_cast<std::ptrdiff_t>(pos), c);
        }
      }
    }
    EXPECT_NO_THROW({
      (void)DecodeParamPatch(s);
      (void)DecodeDisturbance(s, 1.0);
      (void)DecodeSessionSpec(s);
      (void)DecodeSimulateSpec(s);
      (void)DecodeReference(s);
      (void)DecodeControl(s);
    });
  }
}

}  // namespace
}  // namespace quadlab::codec_test
