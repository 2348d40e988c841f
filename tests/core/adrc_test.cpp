// ADRC building blocks (Han 2009; paper Eq. 5-8): fal, fhan, TD, ESO, NLSEF, linear ESO.
#include "adrc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

// quadlab::adrc_test: a unity build puts several test files in one translation unit.
namespace quadlab::adrc_test {
namespace {

// ---------------------------------------------------------------- fal (Eq. 7)

TEST(FalTest, ContinuousAtPlusMinusDelta) {
  // fal switches formula at |e| = delta; both sides must meet there. The slope of either branch
  // is at most delta^(alpha-1) (<= 1e3 here), so stepping 1e-12 across the switch can move the
  // value by < 1e-9: any jump larger than that is a discontinuity.
  for (double alpha : {0.25, 0.5, 0.75, 1.0, 1.5}) {
    for (double delta : {0.001, 0.01, 0.1, 1.0}) {
      for (double sign : {1.0, -1.0}) {
        const double at = sign * delta;
        const double inside = Fal(at * (1 - 1e-12), alpha, delta);
        const double outside = Fal(at * (1 + 1e-12), alpha, delta);
        EXPECT_NEAR(inside, outside, 1e-9) << "alpha " << alpha << " delta " << delta;
        // Both branches equal sign * delta^alpha at the boundary.
        EXPECT_NEAR(Fal(at, alpha, delta), sign * std::pow(delta, alpha), 1e-12);
      }
    }
  }
}

TEST(FalTest, LinearInsideAndPowerLawOutside) {
  const double alpha = 0.5, delta = 0.04;
  // Inside: e / delta^(1 - alpha) = e / 0.2; outside: |e|^alpha sign(e). 1e-12: rounding only.
  EXPECT_NEAR(Fal(0.02, alpha, delta), 0.02 / 0.2, 1e-12);
  EXPECT_NEAR(Fal(-0.01, alpha, delta), -0.01 / 0.2, 1e-12);
  EXPECT_NEAR(Fal(4.0, alpha, delta), 2.0, 1e-12);
  EXPECT_NEAR(Fal(-9.0, alpha, delta), -3.0, 1e-12);
  EXPECT_EQ(Fal(0.0, alpha, delta), 0.0);
}

TEST(FalTest, IsOddAndMonotonic) {
  for (double alpha : {0.25, 0.75, 1.25}) {
    double prev = -INFINITY;
    for (double e = -2.0; e <= 2.0; e += 0.001) {
      const double v = Fal(e, alpha, 0.05);
      EXPECT_EQ(v, -Fal(-e, alpha, 0.05));
      EXPECT_GE(v, prev);  // nondecreasing: fal is a monotone gain shaping
      prev = v;
    }
  }
}

TEST(FalTest, ZeroDeltaGuardGivesFinitePowerLaw) {
  // delta = 0 would divide by 0^(1 - alpha) = 0 in the linear zone; the guard must fall back to
  // the pure power law |e|^alpha sign(e) and never return inf or NaN, also at e = 0.
  for (double alpha : {0.25, 0.5, 1.0, 1.5}) {
    for (double e : {0.0, 1e-300, -1e-12, 0.3, -2.0}) {
      const double v = Fal(e, alpha, 0.0);
      EXPECT_TRUE(std::isfinite(v)) << "e " << e << " alpha " << alpha;
      EXPECT_NEAR(v, std::copysign(std::pow(std::fabs(e), alpha), e) * (e != 0), 1e-12);
    }
    EXPECT_TRUE(std::isfinite(Fal(0.1, alpha, -1.0)));  // negative delta: same guard
  }
}

// ---------------------------------------------------------------- fhan and the TD

TEST(FhanTest, BoundedByRAndDrivesTowardsZero) {
  // fhan is a bounded acceleration command: |fhan| <= r, and it pushes x1 back towards 0.
  const double r = 3.0, h0 = 0.01;
  for (double x1 = -2; x1 <= 2; x1 += 0.05)
    for (double x2 = -2; x2 <= 2; x2 += 0.05)
      EXPECT_LE(std::fabs(Fhan(x1, x2, r, h0)), r * (1 + 1e-12));
  EXPECT_EQ(Fhan(1.0, 0.0, r, h0), -r);  // far away at rest: full deceleration towards 0
  EXPECT_EQ(Fhan(-1.0, 0.0, r, h0), r);
  EXPECT_EQ(Fhan(0.0, 0.0, r, h0), 0.0);
}

struct StepRun {
  double t_reach;    // first time |v1 - target| <= 1 % of the step
  double overshoot;  // max (v1 - target) * sign(step)
  double max_accel;  // max |dv2 / h|
  double final_v1, final_v2;
};

StepRun RunTdStep(double step, double r, double h0, double h, double duration) {
  TrackingDifferentiator td;
  td.Reset(0.0);
  StepRun out{NAN, -INFINITY, 0, 0, 0};
  const int n = static_cast<int>(std::lround(duration / h));
  for (int k = 1; k <= n; ++k) {
    const double v2_before = td.v2;
    td.Step(step, r, h0, h);
    out.max_accel = std::max(out.max_accel, std::fabs(td.v2 - v2_before) / h);
    out.overshoot = std::max(out.overshoot, (td.v1 - step) * (step > 0 ? 1 : -1));
    if (std::isnan(out.t_reach) && std::fabs(td.v1 - step) <= 0.01 * std::fabs(step))
      out.t_reach = k * h;
  }
  out.final_v1 = td.v1;
  out.final_v2 = td.v2;
  return out;
}

TEST(FhanTest, StepReachedWithoutOvershootInAboutTimeOptimalTime) {
  // Rest-to-rest over a distance A with |acceleration| <= r takes at least T = 2 sqrt(A / r)
  // (bang-bang). The last 1 % of the distance takes sqrt(2 * 0.01 A / r) in the time-optimal
  // profile, so reaching the 1 % band earlier than T - that is impossible (minus one step of
  // discretisation); Han's discrete fhan should be within ~10 % of T (h0 = 10 h rounds the
  // switching). "No overshoot": beyond the target by < 0.1 % of the step.
  for (double step : {1.0, -0.5, 3.0}) {
    for (double r : {1.5, 10.0}) {
      const double h = 0.001, h0 = 0.01;
      const double T = 2 * std::sqrt(std::fabs(step) / r);
      const StepRun run = RunTdStep(step, r, h0, h, 3 * T + 1);
      const double earliest = T - std::sqrt(2 * 0.01 * std::fabs(step) / r) - h;
      ASSERT_FALSE(std::isnan(run.t_reach)) << "step " << step << " r " << r;
      EXPECT_GE(run.t_reach, earliest) << "faster than time-optimal: step " << step << " r " << r;
      EXPECT_LE(run.t_reach, 1.1 * T) << "step " << step << " r " << r;
      EXPECT_LE(run.overshoot, 1e-3 * std::fabs(step)) << "step " << step << " r " << r;
      EXPECT_NEAR(run.final_v1, step, 1e-6 * std::fabs(step));  // settled exactly on the step
      EXPECT_NEAR(run.final_v2, 0.0, 1e-6);
    }
  }
}

TEST(TdTest, TracksStepWithAccelerationBoundedByR) {
  // v2 += h fhan and |fhan| <= r: the TD's acceleration never exceeds r; 1e-9 covers rounding of
  // the difference quotient.
  for (double r : {1.5, 20.0, 400.0}) {
    const StepRun run = RunTdStep(0.8, r, 0.01, 0.001, 4.0);
    EXPECT_LE(run.max_accel, r + 1e-9) << "r " << r;
    // The bound is also used: a step this large needs full acceleration at the start.
    EXPECT_GE(run.max_accel, 0.99 * r) << "r " << r;
    EXPECT_NEAR(run.final_v1, 0.8, 1e-3);
  }
}

TEST(TdTest, ActsAsCriticallyDampedFilterOnSlowSignals) {
  // For small errors (|x1 + h0 x2| <= r h0^2) fhan is linear: fhan = -(x1 + 2 h0 x2) / h0^2, a
  // critically damped second-order filter with double pole 1/h0. At frequencies w << 1/h0 it is
  // a pure delay of 2 h0 (plus ~h for the explicit Euler update); its gain error is
  // O((w h0)^2) ~ 1e-4 here. So v1(t) ~ v(t - 2 h0 - h), v2(t) ~ v'(t - 2 h0 - h): the residual
  // after that delay is bounded by the gain error and the delay's uncertainty of one step
  // (w h = 5e-4); tolerance 2e-3. r = 500 keeps the errors inside the linear zone.
  const double w = 0.5, r = 500, h0 = 0.01, h = 0.001;
  const double delay = 2 * h0 + h;
  TrackingDifferentiator td;
  td.Reset(0.0);
  double max_e1 = 0, max_e2 = 0, max_raw = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * h;
    td.Step(std::sin(w * t), r, h0, h);
    const double tn = t + h;
    if (t > 2.0) {
      max_e1 = std::max(max_e1, std::fabs(td.v1 - std::sin(w * (tn - delay))));
      max_e2 = std::max(max_e2, std::fabs(td.v2 - w * std::cos(w * (tn - delay))));
      max_raw = std::max(max_raw, std::fabs(td.v1 - std::sin(w * tn)));
    }
  }
  EXPECT_LT(max_e1, 2e-3);
  EXPECT_LT(max_e2, 2e-3);
  EXPECT_GT(max_raw, 0.5 * w * delay);  // the delay is real: v1 is not simply v
}

// ---------------------------------------------------------------- ESO (Eq. 6)

// Double integrator y'' = f(t) + b u, integrated exactly over each step for the held u and the
// midpoint value of f, stabilised by a PD on the true state that does NOT cancel f (so y
// settles off zero and the ESO has to find f on its own).
struct DoubleIntegrator {
  double y{0}, yd{0};
  void Step(double f, double b, double u, double h) {
    const double a = f + b * u;
    y += h * yd + 0.5 * h * h * a;
    yd += h * a;
  }
};

template <class F>
double EsoMaxLateError(const EsoGains& g, F f, double duration, double settle, double* z1_err,
                       double* z2_err) {
  const double h = 0.001;
  DoubleIntegrator plant;
  plant.y = 0.2;  // start off the observer's initial estimate
  ExtendedStateObserver eso;
  eso.Reset(0.0);
  double u = 0, max_err = 0;
  *z1_err = *z2_err = 0;
  const int n = static_cast<int>(std::lround(duration / h));
  for (int k = 0; k < n; ++k) {
    const double t = k * h;
    eso.Step(plant.y, u, g, h);  // u applied during the last step, as in the controller
    u = (-25.0 * plant.y - 10.0 * plant.yd) / g.b0;
    plant.Step(f(t + 0.5 * h), g.b0, u, h);
    if (t >= settle) {
      max_err = std::max(max_err, std::fabs(eso.z3 - f(t)));
      *z1_err = std::max(*z1_err, std::fabs(eso.z1 - plant.y));
      *z2_err = std::max(*z2_err, std::fabs(eso.z2 - plant.yd));
    }
  }
  return max_err;
}

TEST(EsoTest, TracksConstantDisturbance) {
  // For constant f the ESO's equilibrium is e = 0, z2 = y', z3 = f exactly (z3 is an
  // integrator of fal(e)); after 3 s the observer (effective bandwidth ~10-30 rad/s) has long
  // converged: 1e-3 of |f| allows for the residual of a slowly decaying tail.
  const EsoGains g;  // the paper's beta = (30, 300, 1000), alpha = (0.5, 0.25), b0 = 2
  for (double f0 : {1.5, -0.7, 3.0}) {
    double e1, e2;
    const double err = EsoMaxLateError(
        g, [f0](double) { return f0; }, 6.0, 3.0, &e1, &e2);
    EXPECT_LT(err, 1e-3 * std::fabs(f0)) << "f " << f0;
    EXPECT_LT(e1, 1e-4);
    EXPECT_LT(e2, 1e-3);
  }
}

TEST(EsoTest, TracksSlowlyVaryingDisturbance) {
  // f = A sin(w t). Inside fal's linear zone the ESO is linear with gains
  // b2 = beta2 delta^(alpha1 - 1), b3 = beta3 delta^(alpha2 - 1); its z3 error to a ramp of
  // slope f' is f' b2 / b3. With max |f'| = A w this gives the expected lag; allow twice it.
  const EsoGains g;
  const double A = 1.0, w = 0.5;
  const double b2 = g.beta2 * std::pow(g.delta, g.alpha1 - 1);
  const double b3 = g.beta3 * std::pow(g.delta, g.alpha2 - 1);
  const double lag = A * w * b2 / b3;
  double e1, e2;
  const double err = EsoMaxLateError(
      g, [&](double t) { return A * std::sin(w * t); }, 20.0, 3.0, &e1, &e2);
  EXPECT_LT(err, 2 * lag);
  EXPECT_LT(err, 0.1 * A);  // and the estimate is useful: within 10 % of the amplitude
}

TEST(EsoTest, EstimatesInputGainMismatchAsDisturbance) {
  // The true plant has input gain 1, the ESO assumes b0 = 2 (the paper's setting). The ESO
  // lumps the difference into z3: f_total = f + (1 - b0) u. At the PD's equilibrium y'' = 0
  // so f + u = 0 and f_total = f - (1 - b0) f = b0 f. Tolerance as in the constant case.
  const EsoGains g;  // b0 = 2
  const double f0 = 0.8, h = 0.001;
  DoubleIntegrator plant;
  ExtendedStateObserver eso;
  eso.Reset(0.0);
  double u = 0;
  for (int k = 0; k < 8000; ++k) {
    eso.Step(plant.y, u, g, h);
    u = -25.0 * plant.y - 10.0 * plant.yd;
    plant.Step(f0, 1.0, u, h);
  }
  EXPECT_NEAR(eso.z3, g.b0 * f0, 2e-3);
}

// ---------------------------------------------------------------- NLSEF (Eq. 8)

TEST(NlsefTest, SignsFollowTheErrors) {
  const double k1 = 6, k2 = 8, a3 = 0.75, a4 = 1.0, d = 0.01;
  EXPECT_GT(Nlsef(0.1, 0.0, k1, k2, a3, a4, d), 0);  // reference ahead: push forward
  EXPECT_LT(Nlsef(-0.1, 0.0, k1, k2, a3, a4, d), 0);
  EXPECT_GT(Nlsef(0.0, 0.2, k1, k2, a3, a4, d), 0);  // rate error alone
  EXPECT_LT(Nlsef(0.0, -0.2, k1, k2, a3, a4, d), 0);
  EXPECT_EQ(Nlsef(0.0, 0.0, k1, k2, a3, a4, d), 0);
  for (double e1 : {-0.3, 0.005, 1.2})
    for (double e2 : {-2.0, 0.001, 0.4})
      EXPECT_EQ(Nlsef(e1, e2, k1, k2, a3, a4, d), -Nlsef(-e1, -e2, k1, k2, a3, a4, d));
}

TEST(NlsefTest, LinearZoneAndLargeErrorLimits) {
  const double k1 = 6, k2 = 8, a3 = 0.75, a4 = 0.5, d = 0.01;
  // Inside |e| <= delta: a PD with gains k delta^(alpha - 1) (1e-12: rounding).
  EXPECT_NEAR(Nlsef(0.004, -0.002, k1, k2, a3, a4, d),
              k1 * 0.004 * std::pow(d, a3 - 1) + k2 * -0.002 * std::pow(d, a4 - 1), 1e-12);
  // Beyond: k |e|^alpha, which for alpha < 1 grows slower than the linear k e (large errors
  // are not punished with large inputs: the point of the nonlinear feedback).
  EXPECT_NEAR(Nlsef(16.0, 0.0, k1, k2, a3, a4, d), k1 * 8.0, 1e-12);
  EXPECT_LT(Nlsef(16.0, 0.0, k1, k2, a3, a4, d), k1 * 16.0);
  EXPECT_NEAR(Nlsef(0.0, -4.0, k1, k2, a3, a4, d), -k2 * 2.0, 1e-12);
  // alpha = 1 is exactly a PD: k1 e1 + k2 e2 for any errors.
  EXPECT_NEAR(Nlsef(0.7, -1.3, k1, k2, 1.0, 1.0, d), k1 * 0.7 - k2 * 1.3, 1e-12);
}

// ---------------------------------------------------------------- linear ESO (Gao 2003)

TEST(LinearEsoTest, TracksConstantDisturbance) {
  // Poles all at -wo = -30 rad/s: after 2 s the error has decayed by e^-60 (times a polynomial
  // factor); 1e-6 leaves room for rounding of the Euler update.
  const double wo = 30, b0 = 1, h = 0.001, f0 = -1.2;
  DoubleIntegrator plant;
  plant.y = 0.1;
  LinearEso eso;
  eso.Reset(0.0);
  double u = 0;
  for (int k = 0; k < 3000; ++k) {
    eso.StepError(eso.z1 - plant.y, u, wo, b0, h);
    u = -25.0 * plant.y - 10.0 * plant.yd;
    plant.Step(f0, b0, u, h);
  }
  EXPECT_NEAR(eso.z3, f0, 1e-6);
  EXPECT_NEAR(eso.z1, plant.y, 1e-6);
}

}  // namespace
}  // namespace quadlab::adrc_test
