#include "model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quadlab {

double& At(Disturbance& d, Channel c) {
  switch (c) {
    case Channel::kX:
      return d.x;
    case Channel::kY:
      return d.y;
    case Channel::kZ:
      return d.z;
    case Channel::kRoll:
      return d.roll;
    case Channel::kPitch:
      return d.pitch;
    case Channel::kYaw:
      break;
  }
  return d.yaw;
}

double At(const Disturbance& d, Channel c) { return At(const_cast<Disturbance&>(d), c); }

// Eq. 1, with (docs/model.md §1): l*K4, l*K5 for the paper's "IK4", "IK5"; cos(phi)cos(theta)
// in the z equation unless literal_z; the commanded angular accelerations U2..U4 become torques
// through the nominal inertia Iin and act through the true one Ii = Iin (1 + dI); likewise U1
// is a thrust through the nominal mass acting on the true mass m (1 + dm), and the true drag
// coefficients are Ki (1 + dK). With dI = dm = dK = 0 this is exactly the paper's Eq. 1.
State Derivative(const PlantParams& pp, const State& s, const Input& u, const Disturbance& d) {
  return Derivative(pp, s, TrigOf(s), u, d);
}

// Trig once per evaluation (three sincos), or none when the caller already has it (the
// controller of the same step needs the same values: Simulation::Step).
State Derivative(const PlantParams& pp, const State& s, const AttitudeTrig& t, const Input& u,
                 const Disturbance& d) {
  const double sphi = t.sphi, cphi = t.cphi, sth = t.sth, spsi = t.spsi, cpsi = t.cpsi;
  const double zf = VerticalThrustFactor(pp, t);
  const double k = 1.0 + pp.dI;  // true / nominal inertia
  const double I1 = pp.I1 * k, I2 = pp.I2 * k, I3 = pp.I3 * k;
  const double km = 1.0 + pp.dm;  // true / nominal mass
  const double m = pp.m * km;
  const double kK = 1.0 + pp.dK;  // true / nominal drag
  const double u1 = u.u1 / km;
  State ds;
  ds.x = s.vx;
  ds.y = s.vy;
  ds.z = s.vz;
  ds.vx = u1 * (cpsi * sth * cphi + spsi * sphi) - kK * pp.K1 * s.vx / m + d.x;
  ds.vy = u1 * (spsi * sth * cphi - cpsi * sphi) - kK * pp.K2 * s.vy / m + d.y;
  ds.vz = u1 * zf - pp.g - kK * pp.K3 * s.vz / m + d.z;
  ds.roll = s.p;
  ds.pitch = s.q;
  ds.yaw = s.r;
  ds.p = u.u2 / k - kK * pp.l * pp.K5 * s.p / I2 + d.roll;
  ds.q = u.u3 / k - kK * pp.l * pp.K4 * s.q / I1 + d.pitch;
  ds.r = u.u4 / k - kK * pp.K6 * s.r / I3 + d.yaw;
  return ds;
}

State Rk4Step(const PlantParams& pp, const State& s, const Input& u, const Disturbance& d,
              double h) {
  return Rk4Step(pp, s, Derivative(pp, s, u, d), u, d, h);
}

State Rk4Step(const PlantParams& pp, const State& s, const State& k1, const Input& u,
              const Disturbance& d, double h) {
  const State k2 = Derivative(pp, s + (0.5 * h) * k1, u, d);
  const State k3 = Derivative(pp, s + (0.5 * h) * k2, u, d);
  const State k4 = Derivative(pp, s + h * k3, u, d);
  return s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// X frame, rotors 1..4 at front-left, front-right, rear-right, rear-left (45 deg off the body
// axes, arm l); 1 and 3 spin one way, 2 and 4 the other. With d = l / sqrt(2):
//   m U1 = F1 + F2 + F3 + F4
//   I2n U2 (roll)  = d (F1 + F4 - F2 - F3)
//   I1n U3 (pitch) = d (F3 + F4 - F1 - F2)
//   I3n U4 (yaw)   = c (F1 - F2 + F3 - F4)
Input ApplyActuatorLimits(const PlantParams& pp, const Input& u) {
  if (pp.rotor_limits == 0) return u;
  const double d = pp.l / std::numbers::sqrt2;
  const double T = pp.m * u.u1;
  const double L = pp.I2 * u.u2 / d;         // F1 + F4 - F2 - F3
  const double M = pp.I1 * u.u3 / d;         // F3 + F4 - F1 - F2
  const double N = pp.I3 * u.u4 / pp.c_yaw;  // F1 - F2 + F3 - F4
  double F[4] = {(T + L - M + N) / 4, (T - L - M - N) / 4, (T - L + M + N) / 4,
                 (T + L + M - N) / 4};
  for (double& f : F) f = std::clamp(f, 0.0, pp.f_max);
  Input out;
  out.u1 = (F[0] + F[1] + F[2] + F[3]) / pp.m;
  out.u2 = d * (F[0] + F[3] - F[1] - F[2]) / pp.I2;
  out.u3 = d * (F[2] + F[3] - F[0] - F[1]) / pp.I1;
  out.u4 = pp.c_yaw * (F[0] - F[1] + F[2] - F[3]) / pp.I3;
  return out;
}

bool IsFinite(const State& s) {
  const double v[] = {s.x, s.y, s.z, s.vx, s.vy, s.vz, s.roll, s.pitch, s.yaw, s.p, s.q, s.r};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

double WrapPi(double a) {
  if (a > -std::numbers::pi && a <= std::numbers::pi) return a;
  a = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
}

}  // namespace quadlab
