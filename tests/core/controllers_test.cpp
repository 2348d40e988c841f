// Controllers: the position loop's robust inverse (DESIGN.md §3), PID/ADRC, SMC, baselines and
// the AnyController dispatch.
#include "controllers.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

// quadlab::controllers_test: a unity build puts several test files in one translation unit.
namespace quadlab::controllers_test {
namespace {

using test::kDeg;

// PositionLoop with zero position/velocity error (the reference sits on the state) outputs the
// reference's feed-forward accelerations as its desired accelerations. Its U1 uses the current
// attitude's thrust factor, so the attitude it asks for is found as a fixed point: fly at the
// angles it asked for and ask again until they stop changing (a contraction for moderate tilt).
ControllerOutput SolveInverse(const Params& p, State s, const Reference& ref) {
  ControllerOutput out;
  for (int it = 0; it < 200; ++it) {
    PositionLoop loop;  // fresh: no integral state carried between iterations
    loop.Update(p, s, ref, 0.001, out);
    const double change = std::fabs(out.roll_ref - s.roll) + std::fabs(out.pitch_ref - s.pitch);
    s.roll = out.roll_ref;
    s.pitch = out.pitch_ref;
    if (change < 1e-15) break;
  }
  return out;
}

TEST(InverseTest, DesiredAccelerationsRoundTripThroughPlant) {
  // desired (ax, ay, az) -> PositionLoop -> (U1, roll_d, pitch_d) -> Eq. 1 -> (x'', y'', z'')
  // must give back (ax, ay, az), drag included (the loop feeds K v / m forward). Checked at
  // yaw angles including 90 deg and 180 deg, where the single-equation inverse of the paper's
  // Eq. 14 divides by zero. 1e-9: the fixed point converges to rounding.
  Params p;
  for (double yaw_deg : {0.0, 30.0, 45.0, 90.0, 135.0, 180.0, -90.0, -150.0}) {
    for (const auto& a : {std::array<double, 3>{1.5, -1.0, 0.5}, std::array<double, 3>{-2, 2.5, -1},
                          std::array<double, 3>{0.0, 3.0, 2.0}}) {
      State s;
      s.x = 1;
      s.y = 2;
      s.z = 3;
      s.vx = 2.0;  // non-zero velocity: the drag terms must be compensated
      s.vy = -1.5;
      s.vz = 0.5;
      s.yaw = yaw_deg * kDeg;
      Reference ref;
      ref.x = s.x;
      ref.y = s.y;
      ref.z = s.z;
      ref.vx = s.vx;
      ref.vy = s.vy;
      ref.vz = s.vz;
      ref.ax = a[0];
      ref.ay = a[1];
      ref.az = a[2];
      ref.yaw = s.yaw;
      const ControllerOutput out = SolveInverse(p, s, ref);
      EXPECT_NEAR(out.ax_cmd, a[0], 1e-12);
      EXPECT_NEAR(out.az_cmd, a[2], 1e-12);
      ASSERT_LT(std::fabs(out.roll_ref), p.pid.tilt_max);  // not clamped: exact inverse expected
      ASSERT_LT(std::fabs(out.pitch_ref), p.pid.tilt_max);
      s.roll = out.roll_ref;
      s.pitch = out.pitch_ref;
      const State d = Derivative(p.plant, s, out.u, {});
      EXPECT_NEAR(d.vx, a[0], 1e-9) << "yaw " << yaw_deg;
      EXPECT_NEAR(d.vy, a[1], 1e-9) << "yaw " << yaw_deg;
      EXPECT_NEAR(d.vz, a[2], 1e-9) << "yaw " << yaw_deg;
    }
  }
}

TEST(InverseTest, LiteralZRoundTripUsesSameThrustFactor) {
  // With the paper's literal cos(phi) cos(psi) the controller must use the same factor as the
  // plant, or z'' would miss az. (Only away from psi = 90 deg, where that factor vanishes.)
  Params p;
  p.plant.literal_z = 1;
  for (double yaw_deg : {0.0, 30.0, -50.0}) {
    State s;
    s.yaw = yaw_deg * kDeg;
    Reference ref;
    ref.yaw = s.yaw;
    ref.ax = 1.0;
    ref.ay = 0.8;
    ref.az = 1.2;
    const ControllerOutput out = SolveInverse(p, s, ref);
    s.roll = out.roll_ref;
    s.pitch = out.pitch_ref;
    const State d = Derivative(p.plant, s, out.u, {});
    EXPECT_NEAR(d.vz, 1.2, 1e-9) << "yaw " << yaw_deg;
    EXPECT_NEAR(d.vx, 1.0, 1e-9) << "yaw " << yaw_deg;
    EXPECT_NEAR(d.vy, 0.8, 1e-9) << "yaw " << yaw_deg;
  }
}

TEST(InverseTest, TiltClampedForLargeAccelerations) {
  Params p;
  State s;
  s.yaw = 0.3;
  Reference ref;
  ref.yaw = s.yaw;
  ref.ax = 50;  // far beyond g tan(30 deg)
  ref.ay = -40;
  PositionLoop loop;
  ControllerOutput out;
  loop.Update(p, s, ref, 0.001, out);
  EXPECT_LE(std::fabs(out.roll_ref), p.pid.tilt_max);
  EXPECT_LE(std::fabs(out.pitch_ref), p.pid.tilt_max);
  EXPECT_TRUE(std::isfinite(out.roll_ref) && std::isfinite(out.pitch_ref));
  EXPECT_LE(out.u.u1, p.pid.u1_max);
}

TEST(InverseTest, PositionErrorCommandsAccelerationTowardsTarget) {
  // Target 1 m ahead in world x, yaw 90 deg: the body must tilt so that x'' > 0 (the sign
  // convention of Eq. 1) and the y'' it produces must be ~0.
  Params p;
  State s;
  s.yaw = 90 * kDeg;
  Reference ref;
  ref.x = 1;
  ref.yaw = s.yaw;
  PositionLoop loop;
  ControllerOutput out;
  loop.Update(p, s, ref, 0.001, out);
  EXPECT_GT(out.ax_cmd, 0);
  s.roll = out.roll_ref;
  s.pitch = out.pitch_ref;
  const State d = Derivative(p.plant, s, out.u, {});
  EXPECT_GT(d.vx, 0.5 * out.ax_cmd);
  EXPECT_NEAR(d.vy, 0, 1e-9);
}

// ---------------------------------------------------------------- closed loop at equilibrium

TEST(ControllersTest, HoldEquilibriumAtTheSetPoint) {
  // Starting exactly at the set-point (level, at rest, yaw on target), every controller should
  // command exactly hover (U1 = g, no moments), so the vehicle must not drift. 1e-9 m over 3 s
  // allows for rounding only; SMC's sgn(0) = 0 keeps it still too.
  for (ControllerKind k : kAllControllers) {
    Params p;
    AnyController c(k);
    State s;
    s.x = 4;
    s.y = 3;
    s.z = 6;
    s.yaw = 45 * kDeg;
    Reference ref;
    ref.x = 4;
    ref.y = 3;
    ref.z = 6;
    ref.yaw = 45 * kDeg;
    c.Reset(p, s);
    const State s0 = s;
    for (int i = 0; i < 3000; ++i) {
      const ControllerOutput out = c.Update(p, s, ref, 0.001);
      s = Rk4Step(p.plant, s, out.u, {}, 0.001);
    }
    EXPECT_NEAR(s.x, s0.x, 1e-9) << ControllerId(k);
    EXPECT_NEAR(s.y, s0.y, 1e-9) << ControllerId(k);
    EXPECT_NEAR(s.z, s0.z, 1e-9) << ControllerId(k);
    EXPECT_NEAR(s.roll, 0, 1e-9) << ControllerId(k);
    EXPECT_NEAR(s.yaw, s0.yaw, 1e-9) << ControllerId(k);
  }
}

TEST(ControllersTest, ReportInternalsOfTheirOwnKind) {
  Params p;
  State s;
  Reference ref;
  ref.z = 1;
  ref.yaw = 0.2;
  for (ControllerKind k : kAllControllers) {
    AnyController c(k);
    c.Reset(p, s);
    const ControllerOutput out = c.Update(p, s, ref, 0.001);
    const bool eso = k == ControllerKind::kPidAdrc || k == ControllerKind::kLadrc;
    EXPECT_EQ(std::isfinite(out.axis[0].eso_z3), eso) << ControllerId(k);
    EXPECT_EQ(std::isfinite(out.axis[2].td_x1), eso) << ControllerId(k);
    EXPECT_EQ(std::isfinite(out.s_z), k == ControllerKind::kSmc) << ControllerId(k);
    EXPECT_TRUE(std::isfinite(out.u.u1) && std::isfinite(out.u.u4)) << ControllerId(k);
    EXPECT_GT(out.u.u1, p.plant.g) << ControllerId(k);  // target above: climb
    EXPECT_GT(out.u.u4, 0) << ControllerId(k);          // yaw target ahead: positive moment
  }
}

TEST(PidAdrcTest, PrintedLawDoesNotDivideU0ByB0) {
  // On the first update after Reset the ESO has seen no error and no input, so z3 = 0 and the
  // two laws differ only in how they scale u0: Han's (u0 - z3)/b0 = u0/b0, the printed
  // u0 - z3/b0 = u0. With b0 = 2 the printed law's input is exactly twice Han's.
  Params p;
  State s;
  Reference ref;
  ref.yaw = 0.5;  // a yaw error gives a non-zero u0 on the yaw axis
  PidAdrcController han;
  han.Reset(p, s);
  const ControllerOutput a = han.Update(p, s, ref, 0.001);
  Params printed = p;
  printed.adrc_printed_law = 1;
  PidAdrcController lit;
  lit.Reset(printed, s);
  const ControllerOutput b = lit.Update(printed, s, ref, 0.001);
  ASSERT_EQ(a.axis[2].eso_z3, 0.0);
  ASSERT_NE(a.axis[2].u0, 0.0);
  EXPECT_NEAR(a.u.u4, a.axis[2].u0 / p.adrc[2].eso.b0, 1e-15);
  EXPECT_NEAR(b.u.u4, 2 * a.u.u4, 1e-15);
}

TEST(PidAdrcTest, YawErrorWrapsAcrossPi) {
  // Reference at +179 deg, vehicle at -179 deg: the short way is -2 deg, so the yaw moment must be
  // negative (turning "down" through +-180), not +358 deg the long way round.
  Params p;
  State s;
  s.yaw = -179 * kDeg;
  Reference ref;
  ref.yaw = 179 * kDeg;
  for (ControllerKind k : kAllControllers) {
    AnyController c(k);
    c.Reset(p, s);
    ControllerOutput out;
    for (int i = 0; i < 50; ++i) out = c.Update(p, s, ref, 0.001);
    EXPECT_LT(out.u.u4, 0) << ControllerId(k);
  }
}

TEST(ControllerIdTest, IdsRoundTrip) {
  for (ControllerKind k : kAllControllers) {
    const auto parsed = ParseControllerId(ControllerId(k));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, k);
    EXPECT_FALSE(ControllerName(k).empty());
    EXPECT_FALSE(ControllerDescription(k).empty());
    EXPECT_EQ(AnyController(k).kind(), k);
  }
  EXPECT_EQ(ControllerId(ControllerKind::kPidAdrc), "pid-adrc");
  EXPECT_EQ(ControllerId(ControllerKind::kSmc), "smc");
  EXPECT_EQ(ControllerId(ControllerKind::kPid), "pid");
  EXPECT_EQ(ControllerId(ControllerKind::kLadrc), "ladrc");
  EXPECT_FALSE(ParseControllerId("adrc").has_value());
  EXPECT_FALSE(ParseControllerId("").has_value());
}

}  // namespace
}  // namespace quadlab::controllers_test
