// Simulation and RunBatch: configuration checks, sampling, series columns, divergence, Reset.
#include "sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>

#include "test_support.hpp"

// quadlab::sim_test: a unity build puts several test files in one translation unit.
namespace quadlab::sim_test {
namespace {

TEST(SampleColumnsTest, NamesAndOrderAsInDesign) {
  // DESIGN.md §7's flat names, time first; the three internals blocks, each ending in f_true.
  std::vector<std::string> expected = {
      "t",  "x",  "y",  "z",      "vx",     "vy",     "vz",        "roll",       "pitch",   "yaw",
      "p",  "q",  "r",  "x_ref",  "y_ref",  "z_ref",  "roll_ref",  "pitch_ref",  "yaw_ref", "u1",
      "u2", "u3", "u4", "dist_x", "dist_y", "dist_z", "dist_roll", "dist_pitch", "dist_yaw"};
  for (const char* a : {"roll", "pitch", "yaw"})
    for (const char* f : {"td_x1", "td_x2", "eso_z1", "eso_z2", "eso_z3", "u0", "f_true"})
      expected.push_back(std::string(a) + "_" + f);
  EXPECT_EQ(SampleColumns(), expected);
}

TEST(SampleColumnsTest, ValuesComeFromTheNamedField) {
  // Fill every field with a distinct number and check each column reads its own field.
  Sample s;
  double v = 1;
  for (double* f :
       {&s.t,        &s.s.x,       &s.s.y,     &s.s.z,     &s.s.vx, &s.s.vy,  &s.s.vz,  &s.s.roll,
        &s.s.pitch,  &s.s.yaw,     &s.s.p,     &s.s.q,     &s.s.r,  &s.x_ref, &s.y_ref, &s.z_ref,
        &s.roll_ref, &s.pitch_ref, &s.yaw_ref, &s.u.u1,    &s.u.u2, &s.u.u3,  &s.u.u4,  &s.d.x,
        &s.d.y,      &s.d.z,       &s.d.roll,  &s.d.pitch, &s.d.yaw})
    *f = v++;
  for (int a = 0; a < 3; ++a) {
    AxisInternals& in = s.axis[a];
    for (double* f : {&in.td_x1, &in.td_x2, &in.eso_z1, &in.eso_z2, &in.eso_z3, &in.u0}) *f = v++;
    s.f_true[a] = v++;
  }
  // In declaration order the values are 1, 2, 3, ...: exactly the column order.
  const auto& cols = SampleColumns();
  ASSERT_EQ(cols.size(), static_cast<std::size_t>(v - 1));
  for (std::size_t c = 0; c < cols.size(); ++c)
    EXPECT_EQ(SampleValue(s, c), static_cast<double>(c + 1)) << cols[c];
}

TEST(SimulationTest, BadConfigThrowsInvalidArgument) {
  auto make = [](auto mutate) {
    SimConfig cfg;
    mutate(cfg);
    return cfg;
  };
  const SimConfig bad[] = {
      make([](SimConfig& c) { c.scenario = "nope"; }),
      make([](SimConfig& c) { c.controllers.clear(); }),
      make([](SimConfig& c) { c.dt = 0; }),
      make([](SimConfig& c) { c.dt = -0.001; }),
      make([](SimConfig& c) { c.dt = 0.05; }),
      make([](SimConfig& c) { c.dt = NAN; }),
      make([](SimConfig& c) { c.sample_period = 0.0015; }),  // not a multiple of 1 ms
      make([](SimConfig& c) { c.sample_period = 0; }),
      make([](SimConfig& c) { c.sample_period = -0.01; }),
      make([](SimConfig& c) { c.sample_period = NAN; }),
  };
  for (const SimConfig& c : bad)
    EXPECT_THROW(Simulation{c}, std::invalid_argument)
        << c.scenario << " dt " << c.dt << " sample " << c.sample_period;
  EXPECT_NO_THROW(Simulation{SimConfig{}});
}

TEST(SimulationTest, SamplesAtTheSamplePeriodWithTimeStrictlyIncreasing) {
  for (double period : {0.001, 0.01, 0.025}) {
    SimConfig cfg;
    cfg.sample_period = period;
    Simulation sim(cfg);
    const auto out = RunBatch(sim, 2.0);
    const auto& s = out[0].samples;
    // t = 0 plus one sample per period: 2 / period + 1 samples.
    ASSERT_EQ(s.size(), static_cast<std::size_t>(std::lround(2.0 / period)) + 1) << period;
    EXPECT_EQ(s.front().t, 0.0);
    for (std::size_t i = 1; i < s.size(); ++i) {
      EXPECT_GT(s[i].t, s[i - 1].t);
      EXPECT_NEAR(s[i].t - s[i - 1].t, period, 1e-9);  // t = k dt: exact up to rounding
    }
    EXPECT_NEAR(s.back().t, 2.0, 1e-9);
    EXPECT_NEAR(sim.time(), 2.0, 1e-9);
  }
}

TEST(SimulationTest, FirstSampleIsTheScenarioStart) {
  SimConfig cfg;
  cfg.scenario = "circle";
  Simulation sim(cfg);
  const Sample s0 = sim.MakeSample(0);
  EXPECT_EQ(s0.t, 0);
  EXPECT_EQ(s0.s.x, sim.scenario().initial.x);
  EXPECT_EQ(s0.s.z, sim.scenario().initial.z);
  EXPECT_EQ(s0.x_ref, sim.scenario().reference.At(0).x);
}

struct DivergingCase {
  const char* name;
  ControllerKind kind;
  std::vector<std::pair<std::string, double>> patch;
};

class DivergenceTest : public ::testing::TestWithParam<DivergingCase> {};

TEST_P(DivergenceTest, DetectedStatesFiniteAndResetRecovers) {
  // Gains that destabilise the attitude loop: the run must stop itself, say why, leave no
  // non-finite number in the state, and a Reset (with sane gains back) must fly again.
  const DivergingCase& c = GetParam();
  SimConfig cfg;
  cfg.controllers = {c.kind};
  Simulation sim(cfg);
  ASSERT_TRUE(sim.Patch(c.patch).empty());
  const auto out = RunBatch(sim, 20.0);
  ASSERT_TRUE(sim.diverged()) << c.name;
  EXPECT_FALSE(sim.divergence_reason().empty());
  EXPECT_NE(sim.divergence_reason().find(std::string(ControllerId(c.kind))), std::string::npos)
      << sim.divergence_reason();
  EXPECT_TRUE(IsFinite(sim.vehicles()[0].state)) << sim.divergence_reason();
  for (const Sample& s : out[0].samples) EXPECT_TRUE(IsFinite(s.s));
  EXPECT_LT(sim.time(), 20.0);  // stopped early
  const auto k = sim.step_index();
  EXPECT_FALSE(sim.Step());  // a diverged run does not advance
  EXPECT_EQ(sim.step_index(), k);

  sim.Reset();
  EXPECT_FALSE(sim.diverged());
  EXPECT_TRUE(sim.divergence_reason().empty());
  EXPECT_EQ(sim.time(), 0.0);
  EXPECT_EQ(sim.vehicles()[0].state.z, sim.scenario().initial.z);
  sim.params() = Params{};
  RunBatch(sim, 20.0);
  EXPECT_FALSE(sim.diverged()) << sim.divergence_reason();
  EXPECT_NEAR(sim.vehicles()[0].state.z, 6.0, 0.1);
}

INSTANTIATE_TEST_SUITE_P(UnstableGains, DivergenceTest,
                         ::testing::Values(DivergingCase{"pid_no_damping",
                                                         ControllerKind::kPid,
                                                         {{"att_pid.roll.kd", 0},
                                                          {"att_pid.roll.kp", 1000},
                                                          {"att_pid.pitch.kd", 0},
                                                          {"att_pid.pitch.kp", 1000}}},
                                           DivergingCase{
                                               "adrc_tiny_b0",
                                               ControllerKind::kPidAdrc,
                                               {{"adrc.roll.b0", 0.05}, {"adrc.pitch.b0", 0.05}}}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(SimulationTest, ResetReproducesTheRunBitForBit) {
  // Reset goes back to t = 0 with the same disturbances, the seed and cleared filter state:
  // the second run must equal the first exactly (noise included).
  SimConfig cfg;
  cfg.scenario = "gusty-hover";  // Dryden (stateful filter), gust, step
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
  Simulation sim(cfg);
  const auto a = RunBatch(sim, 6.0);
  sim.Reset();
  const auto b = RunBatch(sim, 6.0);
  for (std::size_t v = 0; v < a.size(); ++v) {
    ASSERT_EQ(a[v].samples.size(), b[v].samples.size());
    for (std::size_t i = 0; i < a[v].samples.size(); ++i)
      for (std::size_t c = 0; c < SampleColumns().size(); ++c) {
        const double x = SampleValue(a[v].samples[i], c), y = SampleValue(b[v].samples[i], c);
        ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0)
            << SampleColumns()[c] << " at t = " << a[v].samples[i].t;
      }
  }
}

// Nothing the user did is lost by a reset: an added disturbance stays (same id) and fires again
// at its start time; a removed scenario disturbance stays removed; the reference is kept.
TEST(SimulationTest, ResetKeepsUserDisturbancesAndReference) {
  Simulation sim(SimConfig{});
  DisturbanceSpec step;
  step.kind = DisturbanceKind::kStep;
  step.channel = Channel::kPitch;
  step.magnitude = 0.5;
  step.start = 0.05;
  const auto id = sim.disturbances().Add(step);
  ReferenceTrajectory ref;
  ref.x = 1;
  ref.z = 2;
  sim.SetReference(ref);
  for (int k = 0; k < 200; ++k) sim.Step();
  sim.Reset();
  EXPECT_EQ(sim.time(), 0);
  ASSERT_EQ(sim.disturbances().items().size(), 1u);
  EXPECT_EQ(sim.disturbances().items()[0].id, id);
  EXPECT_EQ(sim.CurrentReference().x, 1);
  EXPECT_EQ(sim.CurrentReference().z, 2);
  for (int k = 0; k < 100; ++k) sim.Step();
  EXPECT_EQ(sim.vehicles()[0].dist.pitch, 0.5);  // fired again after the reset
}

TEST(SimulationTest, ScenarioParamsAppliedAndPatchIsAllOrNothing) {
  SimConfig cfg;
  cfg.scenario = "paper-4.2";
  Simulation sim(cfg);
  EXPECT_EQ(sim.params().plant.dI, 0.05);
  EXPECT_EQ(sim.Patch({{"adrc.roll.k1", 7}, {"adrc.roll.k2", -1}}).size(), 1u);
  EXPECT_EQ(sim.params().adrc[0].k1, 6);
  EXPECT_TRUE(sim.Patch({{"adrc.roll.k1", 7}}).empty());
  EXPECT_EQ(sim.params().adrc[0].k1, 7);
  sim.Reset();  // keeps the current parameters
  EXPECT_EQ(sim.params().adrc[0].k1, 7);
}

TEST(SimulationTest, LiveDisturbanceReachesTheVehicleAndTheMetrics) {
  // Hovering on target (setpoint-step after it settled), an impulse of 0.5 rad/s on roll at
  // t = 8 s: the recorded roll rate jumps by ~0.5 rad/s, the metrics report a peak deviation and
  // a recovery time.
  SimConfig cfg;
  cfg.scenario = "setpoint-step";
  Simulation sim(cfg);
  DisturbanceSpec imp;
  imp.kind = DisturbanceKind::kImpulse;
  imp.channel = Channel::kRoll;
  imp.magnitude = 0.5;
  imp.start = 8.0;
  sim.disturbances().Add(imp);
  const auto out = RunBatch(sim, 12.0);
  const auto& s = out[0].samples;
  const Sample& before = test::SampleAt(s, 7.99);
  const Sample& after = test::SampleAt(s, 8.01);
  // Within 10 ms the controller removes at most ~0.1 rad/s of it (its authority is ~10 rad/s^2).
  EXPECT_NEAR(after.s.p - before.s.p, 0.5, 0.15);
  const AxisMetrics roll = out[0].metrics[3];
  EXPECT_GT(roll.peak_deviation, 0.0);
  EXPECT_TRUE(std::isfinite(roll.recovery_time));
  EXPECT_LT(roll.recovery_time, 4.0);
}

TEST(SimulationTest, StepMetricsOfPaperRun) {
  // paper-4.1 z: a 6 m climb. Rise time positive and finite, small overshoot, settled before
  // 20 s, steady-state error a few cm at most.
  Simulation sim(SimConfig{});
  const auto out = RunBatch(sim, 20.0);
  const AxisMetrics z = out[0].metrics[2];
  EXPECT_GT(z.rise_time, 0.1);
  EXPECT_LT(z.rise_time, 15);
  EXPECT_GE(z.overshoot, 0);
  EXPECT_LT(z.overshoot, 20);
  EXPECT_LT(z.settling_time, 20);
  EXPECT_LT(std::fabs(z.steady_state_error), 0.05);
  EXPECT_GT(z.iae, 0);
  EXPECT_GT(z.effort, 0);
  EXPECT_TRUE(std::isnan(out[0].metrics[0].effort));  // no input of its own on x
}

TEST(SimulationTest, SetReferenceRestartsStepMetrics) {
  Simulation sim(SimConfig{});
  RunBatch(sim, 20.0);
  ReferenceTrajectory r;
  r.x = 4;
  r.y = 3;
  r.z = 8;
  r.yaw = 45 * test::kDeg;
  sim.SetReference(r);
  EXPECT_EQ(sim.CurrentReference().z, 8);
  RunBatch(sim, 20.0);
  const AxisMetrics z = sim.Metrics(0, 2);
  // New segment: a 2 m step from ~6 m, measured from 20 s on. Like the first climb it rises in
  // a few seconds (the z loop's kp = 2 1/s^2 gives ~1.4 rad/s) and settles into the 2 % band
  // (4 cm) within the 20 s, with a small overshoot from the integral.
  EXPECT_GT(z.rise_time, 0.3);
  EXPECT_LT(z.rise_time, 5.0);
  EXPECT_LT(z.settling_time, 20.0);
  EXPECT_LT(z.overshoot, 10.0);
  EXPECT_NEAR(sim.vehicles()[0].state.z, 8.0, 0.04);
}

// Issue 12, item 4: RunBatch polls its cancel flag (every kCancelPollSteps steps, from the first)
// and throws RunCancelled without stepping on; a flag that is never set changes nothing.
TEST(SimulationTest, RunBatchStopsWhenCancelledAndAnUnsetFlagChangesNothing) {
  CancelFlag flag{true};
  Simulation sim{SimConfig{}};
  EXPECT_THROW(RunBatch(sim, 20.0, true, &flag), RunCancelled);
  EXPECT_EQ(sim.time(), 0.0);
  flag = false;
  Simulation a{SimConfig{}}, b{SimConfig{}};
  const auto ra = RunBatch(a, 5.0, true, &flag);
  const auto rb = RunBatch(b, 5.0);
  ASSERT_EQ(ra[0].samples.size(), rb[0].samples.size());
  EXPECT_EQ(ra[0].samples.back().s.x, rb[0].samples.back().s.x);
  EXPECT_DOUBLE_EQ(a.time(), 5.0);
}

}  // namespace
}  // namespace quadlab::sim_test
