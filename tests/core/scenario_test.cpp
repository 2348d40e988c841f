// The paper's scenarios flown end to end (§4.1, §4.2), the other presets, determinism.
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "sim.hpp"
#include "test_support.hpp"

// quadlab::scenario_test: a unity build puts several test files in one translation unit.
namespace quadlab::scenario_test {
namespace {

using test::kDeg;
using test::MaxAbs;
using test::Mean;
using test::PeakToPeak;
using test::SampleAt;
using test::Window;

std::vector<SeriesResult> Fly(const std::string& scenario, std::vector<ControllerKind> kinds,
                              double duration, std::uint64_t seed = 1) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = std::move(kinds);
  cfg.seed = seed;
  Simulation sim(cfg);
  auto out = RunBatch(sim, duration);
  EXPECT_FALSE(sim.diverged()) << sim.divergence_reason();
  return out;
}

// Cached runs: each 20 s flight is shared by the tests that look at it.
const std::vector<SeriesResult>& Paper41() {
  static const auto r = Fly("paper-4.1", {kAllControllers.begin(), kAllControllers.end()}, 20);
  return r;
}
const std::vector<Sample>& Paper42PidAdrc() {
  static const auto r = Fly("paper-4.2", {ControllerKind::kPidAdrc}, 20);
  return r[0].samples;
}

const std::vector<Sample>& Samples41(ControllerKind k) {
  for (const auto& r : Paper41())
    if (r.kind == k) return r.samples;
  throw std::logic_error("missing controller");
}

// ---------------------------------------------------------------- §4.1

void ExpectReachesTarget(ControllerKind k, double pos_tol, double yaw_tol) {
  const auto& s = Samples41(k);
  ASSERT_NEAR(s.back().t, 20.0, 1e-9) << ControllerId(k);
  const Sample& end = s.back();
  EXPECT_NEAR(end.s.x, 4.0, pos_tol) << ControllerId(k);
  EXPECT_NEAR(end.s.y, 3.0, pos_tol) << ControllerId(k);
  EXPECT_NEAR(end.s.z, 6.0, pos_tol) << ControllerId(k);
  EXPECT_NEAR(end.s.yaw, 45 * kDeg, yaw_tol) << ControllerId(k);
}

void ExpectTiltBounded(ControllerKind k, double max_tilt) {
  const auto& s = Samples41(k);
  EXPECT_LT(MaxAbs(Window(s, "roll", 0, 20)), max_tilt) << ControllerId(k);
  EXPECT_LT(MaxAbs(Window(s, "pitch", 0, 20)), max_tilt) << ControllerId(k);
}

TEST(PaperScenario41, PidAdrcHoversAtTargetBy20s) {
  // The paper's Fig. 3-4: [4, 3, 6] and 45 deg yaw. "A few cm" and 0.5 deg: a hovering vehicle
  // that has converged, versus errors of metres and tens of degrees at the start.
  ExpectReachesTarget(ControllerKind::kPidAdrc, 0.05, 0.5 * kDeg);
}

TEST(PaperScenario41, PidAdrcTiltStaysWithin20Degrees) {
  ExpectTiltBounded(ControllerKind::kPidAdrc, 20 * kDeg);
}

TEST(PaperScenario41, PidAdrcNoSustainedOscillation) {
  // A limit cycle (the NLSEF pitfall of issue 2: ~0.7 deg with alpha4 = 1.5) would show as a
  // roll/pitch peak-to-peak that does not die out; a settled loop moves < 0.05 deg in the last
  // 5 s (one fourteenth of that limit cycle).
  const auto& s = Samples41(ControllerKind::kPidAdrc);
  EXPECT_LT(PeakToPeak(Window(s, "roll", 15, 20)), 0.05 * kDeg);
  EXPECT_LT(PeakToPeak(Window(s, "pitch", 15, 20)), 0.05 * kDeg);
  EXPECT_LT(PeakToPeak(Window(s, "yaw", 15, 20)), 0.05 * kDeg);
}

TEST(PaperScenario41, SmcReachesTargetWithBoundedTilt) {
  // The paper's comparison controller with sgn() chatters, so a looser band than PID/ADRC:
  // 10 cm and 1 deg of the target; tilt within the same 20 deg.
  ExpectReachesTarget(ControllerKind::kSmc, 0.10, 1.0 * kDeg);
  ExpectTiltBounded(ControllerKind::kSmc, 20 * kDeg);
}

TEST(PaperScenario41, CascadedPidReachesTarget) {
  ExpectReachesTarget(ControllerKind::kPid, 0.05, 0.5 * kDeg);
  ExpectTiltBounded(ControllerKind::kPid, 20 * kDeg);
}

TEST(PaperScenario41, LadrcReachesTarget) {
  ExpectReachesTarget(ControllerKind::kLadrc, 0.05, 0.5 * kDeg);
  ExpectTiltBounded(ControllerKind::kLadrc, 20 * kDeg);
}

// ---------------------------------------------------------------- §4.2

TEST(PaperScenario42, AttitudeBackWithin1DegreeAfterUnitStep) {
  // Unit step of 1 rad/s^2 on roll, pitch and yaw at t = 10 s (with noise throughout): by
  // t = 14 s each angle is back within 1 deg of its reference, and stays there.
  const auto& s = Paper42PidAdrc();
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const auto y = Window(s, axis, 14, 20);
    const auto r = Window(s, std::string(axis) + "_ref", 14, 20);
    ASSERT_EQ(y.size(), r.size());
    double worst = 0;
    for (std::size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::fabs(r[i] - y[i]));
    EXPECT_LT(worst, 1 * kDeg) << axis;
  }
}

TEST(PaperScenario42, NoSteadyAttitudeOffset) {
  // Without disturbance estimation the step would leave a steady offset: with z3 = 0 the
  // equilibrium of Han's law needs k1 fal(e) = b0 (1 + dI) d, i.e. |e| = (2.1/6)^(1/0.75) rad
  // ~ 14 deg. The ESO must remove it: the mean error over 16-20 s (noise averages out) below
  // 0.1 deg, 1/100 of that.
  const auto& s = Paper42PidAdrc();
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const auto y = Window(s, axis, 16, 20);
    const auto r = Window(s, std::string(axis) + "_ref", 16, 20);
    std::vector<double> e(y.size());
    for (std::size_t i = 0; i < y.size(); ++i) e[i] = r[i] - y[i];
    EXPECT_LT(std::fabs(Mean(e)), 0.1 * kDeg) << axis;
  }
}

TEST(PaperScenario42, EsoZ3FollowsTheStep) {
  // The ESO models angle'' = z3 + b0 u; the truth f_true = angle'' - b0 u. Once the loop has
  // settled after the step, angle'' ~ 0 and u ~ -(1 + dI) d (the plant's input gain is
  // 1 / (1 + dI)), so f_true ~ b0 (1 + dI) d: the step moves z3 by b0 (1 + dI) * 1 = 2.1.
  // Checked on 1 s window means (the 0.2 rad/s^2 noise has a 10 ms sample time and averages to
  // ~0.02 over 1 s): z3's shift within 0.1 of 2.1, and z3 within 0.1 of f_true in every window
  // from 11 s on (one ESO time constant after the step is long passed).
  const auto& s = Paper42PidAdrc();
  const double expected_shift = 2.0 * 1.05 * 1.0;
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const std::string z3 = std::string(axis) + "_eso_z3", f = std::string(axis) + "_f_true";
    const double before = Mean(Window(s, z3, 7, 10));
    const double after = Mean(Window(s, z3, 15, 20));
    EXPECT_NEAR(after - before, expected_shift, 0.1) << axis;
    for (double t0 = 11; t0 < 20; t0 += 1) {
      EXPECT_NEAR(Mean(Window(s, z3, t0, t0 + 1)), Mean(Window(s, f, t0, t0 + 1)), 0.1)
          << axis << " window at " << t0 << " s";
    }
    // Before the step there is no external disturbance (only zero-mean noise): z3 near 0 + the
    // b0 mismatch term, which vanishes at hover (u ~ 0).
    EXPECT_NEAR(before, 0.0, 0.1) << axis;
  }
}

TEST(PaperScenario42, StepIsVisibleInTheRecordedDisturbance) {
  const auto& s = Paper42PidAdrc();
  // dist_roll = step (1 after t = 10) + noise of std 0.2: window means tell them apart.
  EXPECT_NEAR(Mean(Window(s, "dist_roll", 2, 9.9)), 0.0, 0.05);
  EXPECT_NEAR(Mean(Window(s, "dist_roll", 10.1, 20)), 1.0, 0.05);
  EXPECT_GT(PeakToPeak(Window(s, "dist_roll", 2, 9.9)), 0.2);  // the noise is really there
}

// ---------------------------------------------------------------- determinism

bool BitIdentical(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  if (a.size() != b.size()) return false;
  const std::size_t n = SampleColumns().size();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = SampleValue(a[i], c), y = SampleValue(b[i], c);
      if (std::memcmp(&x, &y, sizeof x) != 0) return false;  // NaN-safe, -0 != +0
    }
  return true;
}

TEST(DeterminismTest, SameSeedGivesBitIdenticalRun) {
  const auto a = Fly("paper-4.2", {ControllerKind::kPidAdrc, ControllerKind::kSmc}, 12, 9);
  const auto b = Fly("paper-4.2", {ControllerKind::kPidAdrc, ControllerKind::kSmc}, 12, 9);
  for (std::size_t v = 0; v < a.size(); ++v) EXPECT_TRUE(BitIdentical(a[v].samples, b[v].samples));
}

TEST(DeterminismTest, DifferentSeedGivesDifferentRun) {
  const auto a = Fly("paper-4.2", {ControllerKind::kPidAdrc}, 5, 1);
  const auto b = Fly("paper-4.2", {ControllerKind::kPidAdrc}, 5, 2);
  EXPECT_FALSE(BitIdentical(a[0].samples, b[0].samples));
  // Same seed on a noise-free scenario: the seed must not matter at all.
  const auto c = Fly("paper-4.1", {ControllerKind::kPidAdrc}, 5, 1);
  const auto d = Fly("paper-4.1", {ControllerKind::kPidAdrc}, 5, 2);
  EXPECT_TRUE(BitIdentical(c[0].samples, d[0].samples));
}

TEST(DeterminismTest, VehiclesInOneRunDoNotInteract) {
  // A comparison run must fly each vehicle exactly as a run of its own would, through the very
  // same disturbance realisation.
  const auto both = Fly("paper-4.2", {ControllerKind::kSmc, ControllerKind::kPidAdrc}, 12);
  const auto alone = Fly("paper-4.2", {ControllerKind::kPidAdrc}, 12);
  EXPECT_TRUE(BitIdentical(both[1].samples, alone[0].samples));
  for (std::size_t i = 0; i < both[0].samples.size(); i += 97)
    EXPECT_EQ(both[0].samples[i].d.roll, both[1].samples[i].d.roll);
}

// ---------------------------------------------------------------- presets

TEST(ScenarioTest, PresetsAreWellFormed) {
  std::set<std::string> ids;
  for (const Scenario& s : Scenarios()) {
    EXPECT_TRUE(ids.insert(s.id).second) << s.id;
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.description.empty());
    EXPECT_GT(s.duration, 0);
    for (const auto& d : s.disturbances) EXPECT_EQ(ValidateDisturbance(d), "") << s.id;
    Params p;
    EXPECT_TRUE(ApplyParamPatch(p, s.params).empty()) << s.id;
    EXPECT_EQ(FindScenario(s.id), &s);
  }
  EXPECT_EQ(FindScenario("paper-4.3"), nullptr);
}

TEST(ScenarioTest, PaperScenariosAsThePaperDescribesThem) {
  const Scenario* a = FindScenario("paper-4.1");
  ASSERT_NE(a, nullptr);
  const Reference r = a->reference.At(0);
  EXPECT_EQ(r.x, 4);
  EXPECT_EQ(r.y, 3);
  EXPECT_EQ(r.z, 6);
  EXPECT_NEAR(r.yaw, 45 * kDeg, 1e-12);
  EXPECT_TRUE(a->disturbances.empty());
  EXPECT_EQ(a->initial.z, 0);
  const Scenario* b = FindScenario("paper-4.2");
  ASSERT_NE(b, nullptr);
  Params p;
  ASSERT_TRUE(ApplyParamPatch(p, b->params).empty());
  EXPECT_EQ(p.plant.dI, 0.05);  // 5 % inertia error
  int steps = 0, noise = 0;
  for (const auto& d : b->disturbances) {
    EXPECT_TRUE(d.channel == Channel::kRoll || d.channel == Channel::kPitch ||
                d.channel == Channel::kYaw);
    if (d.kind == DisturbanceKind::kStep) {
      ++steps;
      EXPECT_EQ(d.magnitude, 1.0);
      EXPECT_EQ(d.start, 10.0);
    }
    if (d.kind == DisturbanceKind::kNoise) {
      ++noise;
      EXPECT_EQ(d.start, 0.0);
    }
  }
  EXPECT_EQ(steps, 3);
  EXPECT_EQ(noise, 3);
}

TEST(ReferenceTrajectoryTest, PathDerivativesAreConsistent) {
  // The feed-forward velocity and acceleration must be the time derivatives of the path
  // (central differences with dt = 1e-4: error ~ R w^3 dt^2 ~ 1e-8; tolerance 1e-6).
  for (const char* id : {"circle", "figure-eight"}) {
    const Scenario* s = FindScenario(id);
    ASSERT_NE(s, nullptr) << id;
    const ReferenceTrajectory& tr = s->reference;
    for (double t = 1.0; t < 30; t += 2.3) {
      const double dt = 1e-4;
      const Reference a = tr.At(t - dt), b = tr.At(t), c = tr.At(t + dt);
      EXPECT_NEAR((c.x - a.x) / (2 * dt), b.vx, 1e-6) << id << " t " << t;
      EXPECT_NEAR((c.y - a.y) / (2 * dt), b.vy, 1e-6) << id << " t " << t;
      EXPECT_NEAR((c.vx - a.vx) / (2 * dt), b.ax, 1e-6) << id << " t " << t;
      EXPECT_NEAR((c.vy - a.vy) / (2 * dt), b.ay, 1e-6) << id << " t " << t;
    }
    // The path starts where the vehicle starts (no jump at t = 0).
    const Reference r0 = tr.At(0);
    EXPECT_NEAR(r0.x, s->initial.x, 1e-12) << id;
    EXPECT_NEAR(r0.y, s->initial.y, 1e-12) << id;
    EXPECT_NEAR(r0.z, s->initial.z, 1e-12) << id;
  }
}

/// Final position error allowed per scenario and controller, each with its reason. Measured
/// (`RunBatch` over the scenario's duration, sample period 0.1 s), in m:
///   setpoint-step  pid-adrc 0.046, smc 0.000, pid 0.044, ladrc 0.043
///   circle         pid-adrc 0.006, smc 0.006, pid 0.038, ladrc 0.039
///   figure-eight   pid-adrc 0.009, smc 0.006, pid 0.049, ladrc 0.043
///   paper-4.2      pid-adrc 0.017, smc 0.215, pid 0.369, ladrc 0.027
///   gusty-hover    pid-adrc 0.49,  smc 0.92,  pid 0.64,  ladrc 0.58
/// A controller that loses its defining term ends 0.3-0.7 m off in the deterministic ones.
double FinalErrorTolerance(const std::string& scenario, ControllerKind k, double kp) {
  const bool outer_pid_lag = k == ControllerKind::kPid || k == ControllerKind::kLadrc;
  if (scenario == "setpoint-step")
    return 0.06;  // 1 m steps on x, y, z, 15 s: the last 2-5 % of the x and y steps remain
  if (scenario == "circle" || scenario == "figure-eight")
    // Paths tracked with feed-forward: the ADRC and SMC attitude loops keep up within 1 cm;
    // the PID and LADRC attitude loops lag by a few cm.
    return outer_pid_lag ? 0.07 : 0.02;
  if (scenario == "paper-4.2") {
    // The unit step on the attitude channels at 10 s: the ESOs (pid-adrc, ladrc) estimate and
    // cancel it; the SMC (no estimate of it) holds it with a position offset; the cascaded PID
    // rejects it only through its slow attitude integral (ki = 2), the largest offset at 20 s.
    if (k == ControllerKind::kSmc) return 0.3;
    if (k == ControllerKind::kPid) return 0.5;
    return 0.05;
  }
  // gusty-hover: the Dryden wind (rms 0.5 m/s^2 per axis, tau = 2 s, slow next to the position
  // loop) deflects the vehicle quasi-statically by a / kp; at a 2-sigma gust on both axes that
  // is sqrt(2) * 2 * 0.5 / kp (2.4 m), for every controller (the SMC's surfaces are stiffer
  // but it has no integral action).
  return std::sqrt(2.0) * 2 * 0.5 / kp;
}

TEST(ScenarioTest, EveryPresetFliesWithEveryController) {
  // No preset may make a controller diverge, and every vehicle ends near its reference, within
  // a tolerance per scenario and controller (FinalErrorTolerance).
  for (const Scenario& sc : Scenarios()) {
    if (sc.id == "paper-4.1") continue;  // covered above
    SimConfig cfg;
    cfg.scenario = sc.id;
    cfg.controllers = {kAllControllers.begin(), kAllControllers.end()};
    cfg.sample_period = 0.1;
    Simulation sim(cfg);
    const auto out = RunBatch(sim, sc.duration);
    ASSERT_FALSE(sim.diverged()) << sc.id << ": " << sim.divergence_reason();
    const double kp = std::min(sim.params().pid.x.kp, sim.params().pid.y.kp);
    for (const auto& v : out) {
      const Sample& e = v.samples.back();
      EXPECT_LT(std::hypot(e.s.x - e.x_ref, e.s.y - e.y_ref, e.s.z - e.z_ref),
                FinalErrorTolerance(sc.id, v.kind, kp))
          << sc.id << " " << ControllerId(v.kind);
    }
  }
}

}  // namespace
}  // namespace quadlab::scenario_test
