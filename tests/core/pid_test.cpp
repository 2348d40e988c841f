// Pid (controllers.hpp): the outer loop's and the cascaded baseline's PID with anti-windup.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "controllers.hpp"

// quadlab::pid_test: a unity build puts several test files in one translation unit.
namespace quadlab::pid_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

PidGains Gains(double kp, double ki, double kd, double i_limit, double i_zone = kInf) {
  PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  g.i_limit = i_limit;
  g.i_zone = i_zone;
  return g;
}

TEST(PidTest, ProportionalAndDerivativeTerms) {
  Pid pid;
  // No integral gain: output is exactly kp e + kd de (1e-12: rounding).
  EXPECT_NEAR(pid.Update(Gains(2, 0, 0.5, 0), 0.3, -1.0, 0.01, 100), 2 * 0.3 - 0.5, 1e-12);
  EXPECT_EQ(pid.integral, 0.0);
}

TEST(PidTest, IntegratesErrorWhenUnsaturated) {
  Pid pid;
  const PidGains g = Gains(1, 0.5, 0, 10);
  const double e = 0.2, h = 0.01;
  double out = 0;
  for (int k = 0; k < 100; ++k) out = pid.Update(g, e, 0, h, 100);
  // 100 steps of e h: integral = 100 * 0.2 * 0.01 = 0.2 (rectangle rule, exact up to rounding).
  EXPECT_NEAR(pid.integral, 0.2, 1e-12);
  EXPECT_NEAR(out, 1 * e + 0.5 * 0.2, 1e-12);
}

TEST(PidTest, IntegralFrozenWhileSaturatedInErrorDirection) {
  Pid pid;
  // kp e = 10 > out_limit = 5 with e > 0: the output is saturated in the error's direction, so
  // integrating would only wind up. The integral must not move.
  const PidGains g = Gains(10, 1, 0, 100);
  for (int k = 0; k < 1000; ++k) pid.Update(g, 1.0, 0, 0.01, 5);
  EXPECT_EQ(pid.integral, 0.0);
  for (int k = 0; k < 1000; ++k) pid.Update(g, -1.0, 0, 0.01, 5);  // same, negative side
  EXPECT_EQ(pid.integral, 0.0);
}

TEST(PidTest, IntegratesBackOutOfSaturation) {
  Pid pid;
  pid.integral = 8.0;  // wound up: ki * integral = 8 alone exceeds out_limit = 5
  const PidGains g = Gains(1, 1, 0, 100);
  // Small negative error: the unsaturated output 8 - 0.1 is still beyond the limit, but the
  // error drives it back, so integration must continue (by e h = -0.001 per step).
  pid.Update(g, -0.1, 0, 0.01, 5);
  EXPECT_NEAR(pid.integral, 8.0 - 0.001, 1e-12);
}

TEST(PidTest, IntegralContributionClampedByILimit) {
  Pid pid;
  const PidGains g = Gains(0, 4, 0, 1.0);  // ki * integral must stay within +-1
  for (int k = 0; k < 10000; ++k) pid.Update(g, 0.5, 0, 0.01, 100);
  EXPECT_NEAR(g.ki * pid.integral, 1.0, 1e-12);
  for (int k = 0; k < 20000; ++k) pid.Update(g, -0.5, 0, 0.01, 100);
  EXPECT_NEAR(g.ki * pid.integral, -1.0, 1e-12);
}

TEST(PidTest, IntegralSeparationZone) {
  const PidGains g = Gains(1, 1, 0, 100, /*i_zone=*/0.5);
  Pid far;
  for (int k = 0; k < 100; ++k) far.Update(g, 0.8, 0, 0.01, 100);  // |e| >= zone: off
  EXPECT_EQ(far.integral, 0.0);
  Pid near;
  for (int k = 0; k < 100; ++k) near.Update(g, 0.4, 0, 0.01, 100);  // inside: integrates
  EXPECT_NEAR(near.integral, 0.4, 1e-12);
}

TEST(PidTest, ZeroIntegralGainKeepsNoIntegral) {
  Pid pid;
  pid.integral = 3.0;
  pid.Update(Gains(1, 0, 0, 1), 0.1, 0, 0.01, 100);
  EXPECT_EQ(pid.integral, 0.0);  // a stale integral must not reappear when ki is raised later
}

TEST(PidTest, NonFiniteErrorDoesNotPoisonIntegral) {
  Pid pid;
  const PidGains g = Gains(1, 1, 0, 10);
  pid.Update(g, 0.1, 0, 0.01, 100);
  const double before = pid.integral;
  pid.Update(g, std::numeric_limits<double>::quiet_NaN(), 0, 0.01, 100);
  pid.Update(g, kInf, 0, 0.01, 100);
  EXPECT_EQ(pid.integral, before);
  EXPECT_TRUE(std::isfinite(pid.Update(g, 0.1, 0, 0.01, 100)));
}

}  // namespace
}  // namespace quadlab::pid_test
