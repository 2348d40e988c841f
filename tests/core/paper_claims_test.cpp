// The paper's claims (§4.1, §4.2), locked as assertions on real runs of the default
// configuration: behaviours, not exact curves. docs/paper-reproduction.md discusses each one.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim.hpp"

// quadlab::paper_claims_test: a unity build puts several test files in one translation unit.
namespace quadlab::paper_claims_test {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

struct Run {
  std::vector<SeriesResult> r;  // [0] pid-adrc, [1] smc
};

Run Fly(const char* scenario) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kSmc};
  Simulation sim(cfg);
  Run run{RunBatch(sim, 20)};
  EXPECT_FALSE(sim.diverged()) << sim.divergence_reason();
  return run;
}

template <class F>
double MaxAbs(const std::vector<Sample>& s, double t0, double t1, F f) {
  double m = 0;
  for (const Sample& x : s)
    if (x.t >= t0 && x.t <= t1) m = std::max(m, std::fabs(f(x)));
  return m;
}

template <class F>
double Mean(const std::vector<Sample>& s, double t0, double t1, F f) {
  double sum = 0;
  int n = 0;
  for (const Sample& x : s)
    if (x.t >= t0 && x.t <= t1) sum += f(x), ++n;
  return sum / n;
}

const Run& Paper41() {
  static const Run r = Fly("paper-4.1");
  return r;
}
const Run& Paper42() {
  static const Run r = Fly("paper-4.2");
  return r;
}

// "the position coordinates x, y, z converge rapidly to their corresponding desired value in
// both methods": within 5 cm of [4, 3, 6] at 20 s (2 % of the smallest step is 6 cm).
TEST(PaperClaims41, BothMethodsReachTheHoverPoint) {
  for (const SeriesResult& v : Paper41().r) {
    const State& s = v.samples.back().s;
    EXPECT_NEAR(s.x, 4, 0.05) << ControllerId(v.kind);
    EXPECT_NEAR(s.y, 3, 0.05) << ControllerId(v.kind);
    EXPECT_NEAR(s.z, 6, 0.05) << ControllerId(v.kind);
    EXPECT_NEAR(WrapPi(s.yaw - 45 * kDeg), 0, 0.5 * kDeg) << ControllerId(v.kind);
  }
}

// "the range is within ±20°".
TEST(PaperClaims41, RollAndPitchStayWithin20Degrees) {
  for (const SeriesResult& v : Paper41().r) {
    EXPECT_LT(MaxAbs(v.samples, 0, 20, [](const Sample& s) { return s.s.roll; }), 20 * kDeg);
    EXPECT_LT(MaxAbs(v.samples, 0, 20, [](const Sample& s) { return s.s.pitch; }), 20 * kDeg);
  }
}

// "the convergence rate of PID/ADRC control is faster than sliding mode control": x and y
// settle earlier (with the SMC's lambda = 0.5, a gain the paper does not give; see the doc).
TEST(PaperClaims41, PidAdrcSettlesFasterThanSmcLaterally) {
  const auto& r = Paper41().r;
  for (int axis : {0, 1}) {
    const double adrc = r[0].metrics[axis].settling_time, smc = r[1].metrics[axis].settling_time;
    ASSERT_TRUE(std::isfinite(adrc) && std::isfinite(smc));
    EXPECT_LT(adrc, smc) << kAxisNames[axis];
  }
}

// "the fluctuation ranges of pitch and roll angles are larger than sliding mode control".
TEST(PaperClaims41, SmcRollAndPitchFluctuateLess) {
  const auto& r = Paper41().r;
  auto roll = [](const Sample& s) { return s.s.roll; };
  auto pitch = [](const Sample& s) { return s.s.pitch; };
  EXPECT_LT(MaxAbs(r[1].samples, 0, 20, roll), MaxAbs(r[0].samples, 0, 20, roll));
  EXPECT_LT(MaxAbs(r[1].samples, 0, 20, pitch), MaxAbs(r[0].samples, 0, 20, pitch));
}

// §4.2: "the position coordinates can still converge to reference value" (PID/ADRC).
TEST(PaperClaims42, PidAdrcPositionStillConverges) {
  const State& s = Paper42().r[0].samples.back().s;
  EXPECT_NEAR(s.x, 4, 0.05);
  EXPECT_NEAR(s.y, 3, 0.05);
  EXPECT_NEAR(s.z, 6, 0.05);
}

// "slight concussions in attitude angles at the time t = 10s ... converge to desired value
// after a short period": a visible (> 0.3 deg) but small (< 5 deg) deviation after the step,
// and within 0.5 deg of the reference from t = 13 s on.
TEST(PaperClaims42, AttitudeDipsAtTheStepThenRecovers) {
  const auto& s = Paper42().r[0].samples;
  double (*err[3])(const Sample&) = {[](const Sample& x) { return x.s.roll - x.roll_ref; },
                                     [](const Sample& x) { return x.s.pitch - x.pitch_ref; },
                                     [](const Sample& x) { return WrapPi(x.s.yaw - x.yaw_ref); }};
  for (int a = 0; a < 3; ++a) {
    const double peak = MaxAbs(s, 10, 12, err[a]);
    EXPECT_GT(peak, 0.3 * kDeg) << a;
    EXPECT_LT(peak, 5 * kDeg) << a;
    EXPECT_LT(MaxAbs(s, 13, 20, err[a]), 0.5 * kDeg) << a;
  }
}

// The step's own effect (issue 13: the counterfactual figures, the run minus the same run
// without the step; docs/paper-reproduction.md §4.2 quotes them), not the raw |ref - y| after
// it. Each figure is locked at the precision the doc states it (half a unit of its last digit:
// 1.02 deg +- 0.005 deg, 0.42 s +- 0.005 s, 8.6 cm +- 0.05 cm), so a change that makes the
// doc's numbers wrong fails here; the run is deterministic (seed 1), so only floating-point
// differences between builds (-O1 sanitized, -O3 Release) are left, which are far smaller.
TEST(PaperClaims42, TheStepsOwnEffectIsWhatTheDocQuotes) {
  const auto& m = Paper42().r[0].metrics;  // pid-adrc; [0..5] = x y z roll pitch yaw
  constexpr double kHalfCentiDeg = 0.005 * kDeg;
  EXPECT_NEAR(m[3].peak_deviation, 1.02 * kDeg, kHalfCentiDeg);
  EXPECT_NEAR(m[4].peak_deviation, 1.02 * kDeg, kHalfCentiDeg);
  EXPECT_NEAR(m[5].peak_deviation, 1.17 * kDeg, kHalfCentiDeg);
  EXPECT_NEAR(m[3].recovery_time, 0.42, 0.005);
  EXPECT_NEAR(m[4].recovery_time, 0.42, 0.005);
  EXPECT_NEAR(m[5].recovery_time, 0.58, 0.005);
  // The raw figures the doc gives beside them (1.42, 1.30, 1.11 deg) are larger on roll and
  // pitch: they count the climb's residual attitude error too.
  EXPECT_NEAR(m[3].peak_error, 1.42 * kDeg, kHalfCentiDeg);
  EXPECT_NEAR(m[4].peak_error, 1.30 * kDeg, kHalfCentiDeg);
  EXPECT_NEAR(m[5].peak_error, 1.11 * kDeg, kHalfCentiDeg);
  // x: 8.6 cm (raw 12.5 cm); within 20 s it does not get back within 1.75 cm of the
  // undisturbed run (11.4 s with --duration 30), so no recovery time.
  EXPECT_NEAR(m[0].peak_deviation, 0.086, 0.0005);
  EXPECT_NEAR(m[0].peak_error, 0.125, 0.0005);
  EXPECT_TRUE(std::isnan(m[0].recovery_time)) << m[0].recovery_time;
  // z: the attitude step moves the altitude by 2.5e-7 m ("about 0"); the raw 4.5 cm is the
  // climb's residual settling. 1e-6 m: four times the measured effect, 45,000 times below the
  // raw figure.
  EXPECT_LT(m[2].peak_deviation, 1e-6);
  EXPECT_EQ(m[2].recovery_time, 0.0);  // never left the band around the undisturbed run
  EXPECT_NEAR(m[2].peak_error, 0.045, 0.0005);
}

// "the white gaussian noise ..., the unit step disturbance ... and the model uncertainties have
// been compensated effectively": z3 follows the true total disturbance — about 0 before the
// step and about b0 (1 + dI) = 2.1 rad/s^2 after it (u settles near -(1 + dI) to cancel the
// unit step, so f = angle'' - b0 u = 2 x 1.05) — with an rms error near the noise's 0.2.
TEST(PaperClaims42, EsoEstimatesAndCompensatesTheTotalDisturbance) {
  const auto& s = Paper42().r[0].samples;
  for (int a = 0; a < 3; ++a) {
    auto z3f = [a](const Sample& x) { return x.axis[a].eso_z3; };
    auto ff = [a](const Sample& x) { return x.f_true[a]; };
    auto dz = [a](const Sample& x) { return x.axis[a].eso_z3 - x.f_true[a]; };
    auto dz2 = [a](const Sample& x) {
      const double d = x.axis[a].eso_z3 - x.f_true[a];
      return d * d;
    };
    EXPECT_NEAR(Mean(s, 6, 9.5, z3f), 0.0, 0.1) << a;
    EXPECT_NEAR(Mean(s, 12, 20, z3f), 2.1, 0.15) << a;
    EXPECT_NEAR(Mean(s, 12, 20, dz), 0.0, 0.05) << a;
    EXPECT_NEAR(Mean(s, 12, 20, z3f), Mean(s, 12, 20, ff), 0.05) << a;
    EXPECT_LT(std::sqrt(Mean(s, 12, 20, dz2)), 0.3) << a;
  }
}

}  // namespace
}  // namespace quadlab::paper_claims_test
