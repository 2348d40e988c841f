// The plant (paper Eq. 1 with docs/model.md's corrections), RK4, rotor allocation.
#include "model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

// quadlab::model_test: a unity build puts several test files in one translation unit.
namespace quadlab::model_test {
namespace {

State Integrate(const PlantParams& pp, State s, const Input& u, const Disturbance& d, double h,
                double duration) {
  const int n = static_cast<int>(std::lround(duration / h));
  for (int k = 0; k < n; ++k) s = Rk4Step(pp, s, u, d, h);
  return s;
}

double MaxAbsDiff(const State& a, const State& b) {
  const double v[] = {a.x - b.x,     a.y - b.y,   a.z - b.z,       a.vx - b.vx,
                      a.vy - b.vy,   a.vz - b.vz, a.roll - b.roll, a.pitch - b.pitch,
                      a.yaw - b.yaw, a.p - b.p,   a.q - b.q,       a.r - b.r};
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

TEST(PlantTest, HoverEquilibriumStaysPut) {
  // Level, at rest, U1 = g: every derivative of Eq. 1 is exactly zero (cos 0 = 1, no drag at
  // zero speed), so 10 s of RK4 must not move the vehicle at all (any yaw: U1 acts along z).
  const PlantParams pp;
  for (double yaw : {0.0, 0.7, -2.5}) {
    State s;
    s.x = 1;
    s.y = -2;
    s.z = 5;
    s.yaw = yaw;
    const State end = Integrate(pp, s, {pp.g, 0, 0, 0}, {}, 0.001, 10.0);
    EXPECT_NEAR(MaxAbsDiff(end, s), 0.0, 1e-12) << "yaw " << yaw;
  }
}

TEST(PlantTest, FreeFallMatchesGravity) {
  // U1 = 0: z'' = -g - (K3/m) z'. Without drag z = z0 - g t^2 / 2. With drag, the exact solution
  // z = z0 - (g m/K3) (t - (m/K3)(1 - exp(-K3 t/m))); it differs from the drag-free parabola by
  // about g K3 t^3 / (6 m) (first term of the series), which bounds the comparison with -g t^2/2.
  // RK4 at h = 1 ms on this linear system is accurate to ~1e-12 (tolerance 1e-9).
  const double t = 2.0;
  PlantParams pp;
  State s;
  s.z = 50;
  {
    PlantParams no_drag = pp;
    no_drag.K3 = 0;
    const State end = Integrate(no_drag, s, {}, {}, 0.001, t);
    EXPECT_NEAR(end.z, 50 - 0.5 * pp.g * t * t, 1e-9);
    EXPECT_NEAR(end.vz, -pp.g * t, 1e-9);
  }
  const State end = Integrate(pp, s, {}, {}, 0.001, t);
  const double c = pp.K3 / pp.m;
  const double exact = 50 - (pp.g / c) * (t - (1 - std::exp(-c * t)) / c);
  EXPECT_NEAR(end.z, exact, 1e-9);
  EXPECT_NEAR(end.vz, -(pp.g / c) * (1 - std::exp(-c * t)), 1e-9);
  EXPECT_NEAR(end.z, 50 - 0.5 * pp.g * t * t, 1.1 * pp.g * c * t * t * t / 6);
  EXPECT_GT(end.z, 50 - 0.5 * pp.g * t * t);  // drag slows the fall
  EXPECT_EQ(end.x, 0.0);                      // no lateral motion when level
  EXPECT_EQ(end.y, 0.0);
}

TEST(PlantTest, DragDecaysVelocityExponentially) {
  // Level hover thrust, initial velocity v0: v' = -(K/m) v, so v(t) = v0 exp(-K t / m) and the
  // distance travelled is v0 (m/K)(1 - exp(-K t/m)). Larger K than the paper's so the decay is
  // substantial over 4 s. Angular rates decay at l K5 / I2 (roll), l K4 / I1 (pitch), K6 / I3
  // (yaw), with the true inertia I (1 + dI). RK4 on a linear ODE: 1e-9.
  PlantParams pp;
  pp.K1 = 0.8;
  pp.K2 = 0.4;
  pp.K3 = 1.0;
  pp.K4 = 0.5;
  pp.K5 = 0.9;
  pp.K6 = 0.6;
  pp.dI = 0.25;
  const double t = 4.0;
  auto decay = [t](double rate) { return std::exp(-rate * t); };
  {
    State s;  // level, translating: the attitude does not change, only drag acts
    s.vx = 3;
    s.vy = -2;
    s.vz = 1;
    const State end = Integrate(pp, s, {pp.g, 0, 0, 0}, {}, 0.001, t);
    EXPECT_NEAR(end.vx, 3 * decay(pp.K1 / pp.m), 1e-9);
    EXPECT_NEAR(end.vy, -2 * decay(pp.K2 / pp.m), 1e-9);
    EXPECT_NEAR(end.vz, 1 * decay(pp.K3 / pp.m), 1e-9);
    EXPECT_NEAR(end.x, 3 * (pp.m / pp.K1) * (1 - decay(pp.K1 / pp.m)), 1e-9);
  }
  {
    PlantParams free = pp;  // rotating in free fall without gravity: no translation at all
    free.g = 0;
    State s;
    s.p = 0.5;
    s.q = -0.4;
    s.r = 0.3;
    const State end = Integrate(free, s, {}, {}, 0.001, t);
    const double k = 1 + pp.dI;
    const double rp = pp.l * pp.K5 / (pp.I2 * k), rq = pp.l * pp.K4 / (pp.I1 * k),
                 rr = pp.K6 / (pp.I3 * k);
    EXPECT_NEAR(end.p, 0.5 * decay(rp), 1e-9);
    EXPECT_NEAR(end.q, -0.4 * decay(rq), 1e-9);
    EXPECT_NEAR(end.r, 0.3 * decay(rr), 1e-9);
    EXPECT_NEAR(end.roll, 0.5 / rp * (1 - decay(rp)), 1e-9);
    EXPECT_EQ(end.x, 0.0);
  }
}

State SmoothTrajectory(double h) {
  // Tilted, rotating, thrusting: the translational equations see time-varying trig terms.
  PlantParams pp;
  pp.K1 = 0.3;
  pp.K3 = 0.2;
  State s;
  s.roll = 0.2;
  s.pitch = -0.3;
  s.yaw = 0.4;
  s.p = 0.8;
  s.q = 0.5;
  s.r = -0.6;
  s.vx = 1;
  const Input u{11.0, -0.4, 0.7, 0.3};
  return Integrate(pp, s, u, {0.1, -0.2, 0.05, 0.02, 0, -0.03}, h, 1.0);
}

TEST(PlantTest, Rk4ConvergesAtFourthOrder) {
  // Global error of RK4 is C h^4: halving h divides it by 16. The reference uses h = 1/3200
  // (error ~ 1e-6 of the coarsest run's); ratios between 14 and 18 confirm the order (a
  // third-order method would give 8, a fifth-order one 32).
  const State ref = SmoothTrajectory(1.0 / 3200);
  double prev = NAN;
  for (double h : {0.1, 0.05, 0.025}) {
    const double err = MaxAbsDiff(SmoothTrajectory(h), ref);
    ASSERT_GT(err, 1e-11) << "error drowned in rounding at h = " << h;
    if (!std::isnan(prev)) {
      const double ratio = prev / err;
      EXPECT_GT(ratio, 14.0) << "h " << h;
      EXPECT_LT(ratio, 18.0) << "h " << h;
    }
    prev = err;
  }
}

TEST(PlantTest, InertiaErrorScalesAngularResponse) {
  // Commanded angular accelerations become torques through the nominal inertia and act through
  // the true one, (1 + dI) times larger: the response is divided by (1 + dI). Checked on the
  // derivative (exact ratio) and on the angle after 1 s from rest without drag,
  // u t^2 / (2 (1 + dI)).
  for (double dI : {-0.3, 0.05, 0.5, 1.0}) {
    PlantParams nominal;
    nominal.K4 = nominal.K5 = nominal.K6 = 0;
    PlantParams perturbed = nominal;
    perturbed.dI = dI;
    const Input u{9.8, 0.4, -0.7, 1.1};
    const State d0 = Derivative(nominal, {}, u, {});
    const State d1 = Derivative(perturbed, {}, u, {});
    EXPECT_NEAR(d1.p, d0.p / (1 + dI), 1e-14);
    EXPECT_NEAR(d1.q, d0.q / (1 + dI), 1e-14);
    EXPECT_NEAR(d1.r, d0.r / (1 + dI), 1e-14);
    const State end = Integrate(perturbed, {}, u, {}, 0.001, 1.0);
    EXPECT_NEAR(end.roll, 0.4 / (2 * (1 + dI)), 1e-12);
    EXPECT_NEAR(end.yaw, 1.1 / (2 * (1 + dI)), 1e-12);
  }
}

TEST(PlantTest, MassAndDragErrorsActOnTheTruePlant) {
  // U1 is thrust per nominal mass: on the true mass m (1 + dm) it gives U1 / (1 + dm); the true
  // drag is K (1 + dK) over the true mass. So hover thrust U1 = g leaves a net z'' =
  // g / (1 + dm) - g, and a velocity decays at K (1 + dK) / (m (1 + dm)). dm = dK = 0: Eq. 1.
  PlantParams pp;
  pp.dm = 0.25;
  pp.dK = 3.0;
  State s;
  s.vx = 2;
  const State d = Derivative(pp, s, {pp.g, 0.5, 0, 0}, {});
  EXPECT_NEAR(d.vz, pp.g / 1.25 - pp.g, 1e-12);
  EXPECT_NEAR(d.vx, -4.0 * pp.K1 * 2 / (pp.m * 1.25), 1e-12);
  EXPECT_NEAR(d.p, 0.5, 1e-12);  // the angular channels do not depend on the mass
  const PlantParams nominal;
  const State d0 = Derivative(nominal, s, {pp.g, 0.5, 0, 0}, {});
  EXPECT_NEAR(d0.vz, 0.0, 1e-12);
  EXPECT_NEAR(d0.vx, -pp.K1 * 2 / pp.m, 1e-12);
}

TEST(PlantTest, LiteralZSwitchUsesCosPhiCosPsi) {
  // Default z equation: U1 cos(phi) cos(theta); literal_z = 1: the paper's cos(phi) cos(psi).
  // The x, y equations do not change. Values from the formulas; 1e-12: rounding.
  PlantParams pp;
  State s;
  s.roll = 0.3;
  s.pitch = 0.5;
  s.yaw = 1.0;
  s.vz = 0.7;
  const Input u{12, 0, 0, 0};
  const State phys = Derivative(pp, s, u, {});
  EXPECT_NEAR(phys.vz, 12 * std::cos(0.3) * std::cos(0.5) - pp.g - pp.K3 * 0.7 / pp.m, 1e-12);
  EXPECT_NEAR(VerticalThrustFactor(pp, 0.3, 0.5, 1.0), std::cos(0.3) * std::cos(0.5), 1e-15);
  pp.literal_z = 1;
  const State lit = Derivative(pp, s, u, {});
  EXPECT_NEAR(lit.vz, 12 * std::cos(0.3) * std::cos(1.0) - pp.g - pp.K3 * 0.7 / pp.m, 1e-12);
  EXPECT_NEAR(VerticalThrustFactor(pp, 0.3, 0.5, 1.0), std::cos(0.3) * std::cos(1.0), 1e-15);
  EXPECT_EQ(lit.vx, phys.vx);
  EXPECT_EQ(lit.vy, phys.vy);
}

TEST(PlantTest, LateralAccelerationsFollowEq1) {
  // x'' = U1 (cos psi sin theta cos phi + sin psi sin phi), y'' = U1 (sin psi sin theta cos phi -
  // cos psi sin phi) (drag zero here); the thrust vector has length U1 in any attitude.
  PlantParams pp;
  pp.K1 = pp.K2 = pp.K3 = 0;
  pp.g = 0;
  State s;
  s.roll = 0.25;
  s.pitch = -0.4;
  s.yaw = 2.0;
  const State d = Derivative(pp, s, {7, 0, 0, 0}, {});
  const double cf = std::cos(0.25), sf = std::sin(0.25), st = std::sin(-0.4), cp = std::cos(2.0),
               sp = std::sin(2.0);
  EXPECT_NEAR(d.vx, 7 * (cp * st * cf + sp * sf), 1e-12);
  EXPECT_NEAR(d.vy, 7 * (sp * st * cf - cp * sf), 1e-12);
  EXPECT_NEAR(std::hypot(d.vx, d.vy, d.vz), 7.0, 1e-12);
}

TEST(PlantTest, DisturbanceAddsOnEveryChannel) {
  const PlantParams pp;
  const Disturbance d{0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
  const State base = Derivative(pp, {}, {pp.g, 0, 0, 0}, {});
  const State with = Derivative(pp, {}, {pp.g, 0, 0, 0}, d);
  EXPECT_NEAR(with.vx - base.vx, 0.1, 1e-15);
  EXPECT_NEAR(with.vy - base.vy, -0.2, 1e-15);
  EXPECT_NEAR(with.vz - base.vz, 0.3, 1e-15);
  EXPECT_NEAR(with.p - base.p, -0.4, 1e-15);
  EXPECT_NEAR(with.q - base.q, 0.5, 1e-15);
  EXPECT_NEAR(with.r - base.r, -0.6, 1e-15);
  Disturbance e;
  for (int c = 0; c < kNumChannels; ++c) At(e, static_cast<Channel>(c)) = c + 1.0;
  EXPECT_EQ(e.x, 1);
  EXPECT_EQ(e.roll, 4);
  EXPECT_EQ(e.yaw, 6);
}

// Independent X-frame allocation (docs: rotors FL, FR, RR, RL; arm at 45 deg): rotor forces
// from an Input, to check what ApplyActuatorLimits returns.
std::array<double, 4> RotorForces(const PlantParams& pp, const Input& u) {
  const double d = pp.l / std::numbers::sqrt2;
  const double T = pp.m * u.u1, L = pp.I2 * u.u2 / d, M = pp.I1 * u.u3 / d,
               N = pp.I3 * u.u4 / pp.c_yaw;
  return {(T + L - M + N) / 4, (T - L - M - N) / 4, (T - L + M + N) / 4, (T + L + M - N) / 4};
}

TEST(RotorLimitsTest, OffPassesInputsUnchanged) {
  const PlantParams pp;  // rotor_limits = 0
  const Input u{100, -50, 20, 7};
  const Input out = ApplyActuatorLimits(pp, u);
  EXPECT_EQ(out.u1, u.u1);
  EXPECT_EQ(out.u2, u.u2);
  EXPECT_EQ(out.u3, u.u3);
  EXPECT_EQ(out.u4, u.u4);
}

TEST(RotorLimitsTest, UnsaturatedInputsRoundTrip) {
  // Near hover every rotor carries ~m g / 4 = 4.9 N, well inside [0, 15] N: allocation and its
  // inverse must give back the inputs (1e-12: rounding through the 4x4 map).
  PlantParams pp;
  pp.rotor_limits = 1;
  for (const Input& u :
       {Input{pp.g, 0, 0, 0}, Input{10.5, 0.8, -0.6, 0.05}, Input{8.0, -0.6, 0.5, -0.03}}) {
    for (double f : RotorForces(pp, u)) ASSERT_TRUE(f > 0 && f < pp.f_max);
    const Input out = ApplyActuatorLimits(pp, u);
    EXPECT_NEAR(out.u1, u.u1, 1e-12);
    EXPECT_NEAR(out.u2, u.u2, 1e-12);
    EXPECT_NEAR(out.u3, u.u3, 1e-12);
    EXPECT_NEAR(out.u4, u.u4, 1e-12);
  }
  for (double f : RotorForces(pp, {pp.g, 0, 0, 0})) EXPECT_NEAR(f, pp.m * pp.g / 4, 1e-12);
}

TEST(RotorLimitsTest, SaturatedRotorForcesClamp) {
  PlantParams pp;
  pp.rotor_limits = 1;
  // All four rotors asked for 20 N: each clamps at f_max, U1 = 4 f_max / m.
  const Input full = ApplyActuatorLimits(pp, {40, 0, 0, 0});
  EXPECT_NEAR(full.u1, 4 * pp.f_max / pp.m, 1e-12);
  EXPECT_NEAR(full.u2, 0, 1e-12);
  // Zero thrust with a roll command: two rotors would need negative thrust; they clamp at 0.
  const Input neg = ApplyActuatorLimits(pp, {0, 5, 0, 0});
  for (double f : RotorForces(pp, neg)) EXPECT_GE(f, -1e-12);
  EXPECT_GE(neg.u1, 0);
  // A huge roll demand at hover: forces end within [0, f_max], roll keeps its sign but loses
  // magnitude.
  const Input big{pp.g, 200, 0, 0};
  const Input sat = ApplyActuatorLimits(pp, big);
  for (double f : RotorForces(pp, sat)) {
    EXPECT_GE(f, -1e-12);
    EXPECT_LE(f, pp.f_max + 1e-12);
  }
  EXPECT_GT(sat.u2, 0);
  EXPECT_LT(sat.u2, big.u2);
}

TEST(WrapPiTest, WrapsIntoHalfOpenInterval) {
  const double pi = std::numbers::pi;
  EXPECT_NEAR(WrapPi(0.5), 0.5, 0);
  EXPECT_NEAR(WrapPi(3 * pi / 2), -pi / 2, 1e-12);
  EXPECT_NEAR(WrapPi(-3 * pi / 2), pi / 2, 1e-12);
  EXPECT_NEAR(WrapPi(7 * pi + 0.1), -pi + 0.1, 1e-9);
  EXPECT_EQ(WrapPi(pi), pi);   // (-pi, pi]: +pi stays
  EXPECT_EQ(WrapPi(-pi), pi);  // -pi maps to +pi
  for (double a = -20; a < 20; a += 0.37) {
    const double w = WrapPi(a);
    EXPECT_GT(w, -pi);
    EXPECT_LE(w, pi);
    EXPECT_NEAR(std::remainder(a - w, 2 * pi), 0, 1e-12);  // same angle on the circle
  }
}

}  // namespace
}  // namespace quadlab::model_test
