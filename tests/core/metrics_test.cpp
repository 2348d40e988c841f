// AxisMetricsAccumulator (DESIGN.md §5) against responses with known analytical metrics.
#include "metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

// quadlab::metrics_test: a unity build puts several test files in one translation unit.
namespace quadlab::metrics_test {
namespace {

constexpr double kH = 0.001;

// Feeds y(t) for t = h, 2h, ..., T (as the simulation does: one sample after each step).
AxisMetricsAccumulator Feed(double y0, double target, const std::function<double(double)>& y,
                            double T, double band = 0.02, double tol = 0.0175,
                            const std::function<double(double)>& u = nullptr) {
  AxisMetricsAccumulator acc;
  acc.Start(0.0, y0, target, band, tol);
  const int n = static_cast<int>(std::lround(T / kH));
  for (int k = 1; k <= n; ++k) {
    const double t = k * kH;
    const double yt = y(t);
    acc.Add(t, yt, target - yt, u ? u(t) : NAN, kH);
  }
  return acc;
}

// First time in [a, b] where g crosses zero (g(a) and g(b) of opposite signs), by bisection.
double Root(const std::function<double(double)>& g, double a, double b) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    ((g(a) < 0) == (g(m) < 0) ? a : b) = m;
  }
  return 0.5 * (a + b);
}

TEST(MetricsTest, FirstOrderStepMatchesAnalyticalValues) {
  // y = A (1 - exp(-t / tau)): 10 % at tau ln(10/9), 90 % at tau ln 10, so rise = tau ln 9;
  // inside the 2 % band from tau ln 50 on; no overshoot. The accumulator sees samples every h,
  // so each crossing time is known to within one sample: tolerance h.
  for (double A : {2.0, -3.0}) {
    const double tau = 0.5;
    const auto acc = Feed(
        0, A, [&](double t) { return A * (1 - std::exp(-t / tau)); }, 5.0);
    const AxisMetrics m = acc.Result();
    EXPECT_NEAR(m.rise_time, tau * std::log(9.0), kH) << "A " << A;
    EXPECT_NEAR(m.settling_time, tau * std::log(50.0), kH) << "A " << A;
    EXPECT_NEAR(m.overshoot, 0.0, 1e-12) << "A " << A;
    EXPECT_NEAR(m.steady_state_error, A * std::exp(-5.0 / tau), 1e-12);
  }
}

TEST(MetricsTest, FirstOrderStepFromNonZeroStart) {
  // Falling from 5 to 2: the metrics are about progress along the step, so the same numbers.
  const double tau = 0.3;
  const auto acc = Feed(
      5, 2, [&](double t) { return 2 + 3 * std::exp(-t / tau); }, 3.0);
  const AxisMetrics m = acc.Result();
  EXPECT_NEAR(m.rise_time, tau * std::log(9.0), kH);
  EXPECT_NEAR(m.settling_time, tau * std::log(50.0), kH);
}

TEST(MetricsTest, SecondOrderStepMatchesAnalyticalValues) {
  // Underdamped y = 1 - exp(-z w t) sin(wd t + acos z) / sqrt(1 - z^2), z = 0.4, w = 3 rad/s.
  // Overshoot 100 exp(-z pi / sqrt(1 - z^2)) % at t = pi / wd (sampling near the flat peak
  // loses < y'' h^2 / 2 ~ 1e-5 %: tolerance 1e-3 %). Rise and settling times from the closed form
  // by root finding (the last exit from the 2 % band is the last root of |1 - y| = 0.02);
  // tolerance one sample.
  const double z = 0.4, w = 3, wd = w * std::sqrt(1 - z * z), phi = std::acos(z);
  auto y = [&](double t) {
    return 1 - std::exp(-z * w * t) * std::sin(wd * t + phi) / std::sqrt(1 - z * z);
  };
  const double T = 10;
  const AxisMetrics m = Feed(0, 1, y, T).Result();
  EXPECT_NEAR(m.overshoot, 100 * std::exp(-z * std::numbers::pi / std::sqrt(1 - z * z)), 1e-3);
  const double tp = std::numbers::pi / wd;
  const double t10 = Root([&](double t) { return y(t) - 0.1; }, 0, tp);
  const double t90 = Root([&](double t) { return y(t) - 0.9; }, 0, tp);
  EXPECT_NEAR(m.rise_time, t90 - t10, kH);
  // Last exit: scan back from T on a fine grid for the last time |1 - y| > 0.02, then refine.
  double ts = 0;
  for (double t = T; t > 0; t -= 1e-4)
    if (std::fabs(1 - y(t)) > 0.02) {
      ts = Root([&](double s) { return std::fabs(1 - y(s)) - 0.02; }, t, t + 1e-4);
      break;
    }
  ASSERT_GT(ts, tp);
  EXPECT_NEAR(m.settling_time, ts, kH);
  // The envelope estimate 4 / (z w) is only a rule of thumb; the exact value is below it.
  EXPECT_LT(m.settling_time, 4 / (z * w));
}

TEST(MetricsTest, NotReachedGivesNaN) {
  // A response that only gets to 50 % of the step: no 90 % crossing, never in the band.
  const AxisMetrics m = Feed(
                            0, 1, [](double t) { return 0.5 * (1 - std::exp(-t)); }, 10.0)
                            .Result();
  EXPECT_TRUE(std::isnan(m.rise_time));
  EXPECT_TRUE(std::isnan(m.settling_time));
  // No step at all: step metrics are not applicable.
  const AxisMetrics flat = Feed(
                               1, 1, [](double) { return 1.0; }, 1.0)
                               .Result();
  EXPECT_TRUE(std::isnan(flat.rise_time));
  EXPECT_TRUE(std::isnan(flat.overshoot));
  EXPECT_NEAR(flat.iae, 0, 1e-15);
}

TEST(MetricsTest, ErrorIntegralsOfKnownSignal) {
  // e(t) = e0 exp(-t / tau) (a first-order step with y0 = target - e0... here fed directly):
  // IAE = e0 tau (1 - exp(-T/tau)), ISE = e0^2 tau / 2 (1 - exp(-2T/tau)),
  // ITAE = e0 tau^2 (1 - (1 + T/tau) exp(-T/tau)). The accumulator's right-endpoint rectangle
  // rule is low by about h/2 times the integrand's drop (e0 h / 2 for IAE): tolerance e0 h.
  const double e0 = 0.8, tau = 0.4, T = 4.0;
  const auto acc = Feed(
      0, e0, [&](double t) { return e0 - e0 * std::exp(-t / tau); }, T);
  const AxisMetrics m = acc.Result();
  const double x = std::exp(-T / tau);
  EXPECT_NEAR(m.iae, e0 * tau * (1 - x), e0 * kH);
  EXPECT_NEAR(m.ise, e0 * e0 * tau / 2 * (1 - x * x), e0 * e0 * kH);
  EXPECT_NEAR(m.itae, e0 * tau * tau * (1 - (1 + T / tau) * x), e0 * T * kH);
}

TEST(MetricsTest, IaeOfSineIsFourOverOmegaPerPeriod) {
  // integral of |sin(w t)| over n periods = 4 n / w; the rectangle rule on |sin| over whole
  // periods is accurate to O(h^2) per kink: tolerance 10 h covers it.
  const double w = 2 * std::numbers::pi / 0.5;  // 0.5 s period
  AxisMetricsAccumulator acc;
  acc.Start(0, 0, 0, 0.02, 0.0175);
  for (int k = 1; k <= 3000; ++k) acc.Add(k * kH, 0, std::sin(w * k * kH), NAN, kH);  // 6 periods
  EXPECT_NEAR(acc.Result().iae, 4 * 6 / w, 10 * kH);
}

TEST(MetricsTest, EffortAndTotalVariation) {
  // u = 2 constant over 1 s: effort 4; u alternating +-1: tv 2 per change.
  const AxisMetrics c =
      Feed(
          0, 0, [](double) { return 0.0; }, 1.0, 0.02, 0.0175, [](double) { return 2.0; })
          .Result();
  EXPECT_NEAR(c.effort, 4.0, 1e-9);
  EXPECT_NEAR(c.tv, 0.0, 1e-15);
  AxisMetricsAccumulator acc;
  acc.Start(0, 0, 0, 0.02, 0.0175);
  for (int k = 1; k <= 100; ++k) acc.Add(k * kH, 0, 0, (k % 2) ? 1.0 : -1.0, kH);
  EXPECT_NEAR(acc.Result().tv, 2.0 * 99, 1e-12);
  // No input on the axis (NaN): effort and tv are not applicable.
  const AxisMetrics none = Feed(
                               0, 0, [](double) { return 0.0; }, 0.1)
                               .Result();
  EXPECT_TRUE(std::isnan(none.effort));
  EXPECT_TRUE(std::isnan(none.tv));
}

TEST(MetricsTest, DisturbancePeakAndRecovery) {
  // At rest on target; at t_d = 1 s a disturbance throws the error to e(t) = a exp(-(t - t_d)/
  // tau). Peak deviation a (sampled just after onset: within a h / tau); recovery when e falls
  // below the tolerance: tau ln(a / tol) after the onset, within one sample.
  const double a = 0.2, tau = 0.25, tol = 0.0175, td = 1.0;
  AxisMetricsAccumulator acc;
  acc.Start(0, 0, 0, 0.02, tol);
  for (int k = 1; k <= 4000; ++k) {
    const double t = k * kH;
    if (k == 1000) acc.OnDisturbance(td);
    const double e = t > td ? a * std::exp(-(t - td) / tau) : 0.0;
    acc.Add(t, -e, e, NAN, kH);
  }
  const AxisMetrics m = acc.Result();
  EXPECT_NEAR(m.peak_error, a, a * kH / tau);
  EXPECT_NEAR(m.error_recovery_time, tau * std::log(a / tol), kH);
  // The error was 0 at the onset: the onset-relative figures are the same here.
  EXPECT_EQ(m.onset_peak_deviation, m.peak_error);
  EXPECT_EQ(m.onset_recovery_time, m.error_recovery_time);
  // The counterfactual figures need a second run (Counterfactual): NaN from the accumulator.
  EXPECT_TRUE(std::isnan(m.peak_deviation));
  EXPECT_TRUE(std::isnan(m.recovery_time));
  // Without a disturbance these are NaN.
  EXPECT_TRUE(std::isnan(Feed(
                             0, 1, [](double) { return 1.0; }, 1.0)
                             .Result()
                             .peak_error));
}

TEST(MetricsTest, SecondOnsetRestartsPeakAndRecovery) {
  // Two disturbances: a large one at 1 s (e = 0.5 decaying), a small one at 3 s (e = 0.05
  // decaying). The figures after the last onset are the second one's only, and the time
  // origins say where the segment and the last onset are.
  const double tau = 0.1, tol = 0.0175;
  AxisMetricsAccumulator acc;
  acc.Start(0.5, 0, 0, 0.02, tol);
  for (int k = 501; k <= 5000; ++k) {
    const double t = k * kH;
    if (k == 1000) acc.OnDisturbance(1.0);
    if (k == 3000) acc.OnDisturbance(3.0);
    double e = 0;
    if (t > 1.0 && t <= 3.0) e = 0.5 * std::exp(-(t - 1.0) / tau);
    if (t > 3.0) e = 0.05 * std::exp(-(t - 3.0) / tau);
    acc.Add(t, -e, e, NAN, kH);
  }
  const AxisMetrics m = acc.Result();
  EXPECT_NEAR(m.peak_error, 0.05, 0.05 * kH / tau);  // not the first onset's 0.5
  EXPECT_NEAR(m.onset_peak_deviation, 0.05, 0.05 * kH / tau);
  EXPECT_NEAR(m.error_recovery_time, tau * std::log(0.05 / tol), kH);
  EXPECT_EQ(m.segment_start, 0.5);
  EXPECT_EQ(m.disturbance_onset, 3.0);
  // Before any onset the onset is NaN.
  AxisMetricsAccumulator quiet;
  quiet.Start(2.0, 0, 1, 0.02, tol);
  quiet.Add(2.001, 0.1, 0.9, NAN, kH);
  EXPECT_TRUE(std::isnan(quiet.Result().disturbance_onset));
  EXPECT_EQ(quiet.Result().segment_start, 2.0);
}

}  // namespace
}  // namespace quadlab::metrics_test
