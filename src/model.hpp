// Quadrotor model of the paper, Eq. 1, with the corrections of docs/model.md.
#pragma once

#include <array>
#include <cmath>

namespace quadlab {

/// Rigid-body state, world frame z up, SI units. p, q, r are the Euler angle rates
/// (roll, pitch, yaw rates) exactly as in the paper's Eq. 1, not body rates.
struct State {
  double x{0}, y{0}, z{0};           // position (m)
  double vx{0}, vy{0}, vz{0};        // velocity (m/s)
  double roll{0}, pitch{0}, yaw{0};  // phi, theta, psi (rad)
  double p{0}, q{0}, r{0};           // roll, pitch, yaw rates (rad/s)
};

/// The paper's inputs: U1 collective thrust / mass (m/s^2); U2, U3, U4 commanded angular
/// accelerations of roll, pitch and yaw (rad/s^2), scaled by the nominal inertia into torques.
struct Input {
  double u1{0}, u2{0}, u3{0}, u4{0};
};

/// Additive disturbance on each channel: translational (m/s^2), rotational (rad/s^2).
struct Disturbance {
  double x{0}, y{0}, z{0}, roll{0}, pitch{0}, yaw{0};
};

/// Channels a disturbance can act on; order matches Disturbance.
enum class Channel { kX = 0, kY, kZ, kRoll, kPitch, kYaw };
inline constexpr int kNumChannels = 6;
double& At(Disturbance& d, Channel c);
double At(const Disturbance& d, Channel c);

/// Physical parameters of the plant (paper §4 values by default). I1..I3 are the nominal
/// inertias the controllers know; the true plant uses Ii (1 + dI).
struct PlantParams {
  double m{2.0};                           // mass (kg)
  double g{9.8};                           // gravity (m/s^2)
  double l{0.2};                           // arm length (m)
  double K1{0.010}, K2{0.010}, K3{0.010};  // translational drag (N s/m)
  double K4{0.012}, K5{0.012}, K6{0.012};  // rotational drag coefficients
  double I1{1.25}, I2{1.25}, I3{2.5};      // nominal moments of inertia (kg m^2)
  double dI{0.0};  // relative inertia error of the true plant: Ii = Iin (1 + dI)
  double dm{0.0};  // relative mass error of the true plant: m_true = m (1 + dm)
  double dK{0.0};  // relative drag error of the true plant: Ki_true = Ki (1 + dK)
  double literal_z{
      0};  // 1: the paper's literal cos(phi)cos(psi) in the z equation; 0: cos(phi)cos(theta)
  double rotor_limits{0};  // 1: saturate through the X-frame rotor allocation
  double f_max{15.0};      // maximum thrust of one rotor (N), used when rotor_limits = 1
  double c_yaw{0.05};  // rotor drag-to-thrust ratio (m): yaw moment = c_yaw * (F1 - F2 + F3 - F4)
  double ground{0};    // 1: a ground plane at z = 0 (no penetration, no velocity into it)
};

/// The ground contact of one step when pp.ground is set: a state at or below z = 0 is put on
/// the plane (z = 0) and its velocity into the ground (vz < 0) is zeroed. Returns true if the
/// vehicle is on the ground (landed) after the step; always false without a ground.
inline bool ApplyGround(const PlantParams& pp, State& s) {
  if (pp.ground == 0 || s.z > 0) return false;
  s.z = 0;
  if (s.vz < 0) s.vz = 0;
  return true;
}

/// cos(phi) * cos(theta) (physical) or cos(phi) * cos(psi) (paper's literal Eq. 1): the factor
/// by which U1 acts on z. Plant and controllers use the same function.
inline double VerticalThrustFactor(const PlantParams& pp, double roll, double pitch, double yaw) {
  return std::cos(roll) * (pp.literal_z != 0 ? std::cos(yaw) : std::cos(pitch));
}

/// sin and cos of the three Euler angles of one state. The step computes them once (sincos) and
/// hands them to the controller and to the first RK4 stage, which see the very same state.
struct AttitudeTrig {
  double sphi, cphi, sth, cth, spsi, cpsi;
};

inline void SinCos(double a, double& s, double& c) {
#if defined(__GNUC__) && !defined(__clang__)
  __builtin_sincos(a, &s, &c);  // one call, the same values as sin(a) and cos(a)
#else  // clang has no __builtin_sincos; it fuses sin + cos into sincos itself at -O2
  s = std::sin(a);
  c = std::cos(a);
#endif
}

inline AttitudeTrig TrigOf(const State& s) {
  AttitudeTrig t;
  SinCos(s.roll, t.sphi, t.cphi);
  SinCos(s.pitch, t.sth, t.cth);
  SinCos(s.yaw, t.spsi, t.cpsi);
  return t;
}

/// VerticalThrustFactor from the precomputed trig of the state.
inline double VerticalThrustFactor(const PlantParams& pp, const AttitudeTrig& t) {
  return t.cphi * (pp.literal_z != 0 ? t.cpsi : t.cth);
}

/// Time derivative of the state, Eq. 1 with l*K4, l*K5 and the true inertia (docs/model.md).
State Derivative(const PlantParams& pp, const State& s, const Input& u, const Disturbance& d);
/// The same with t = TrigOf(s) already known.
State Derivative(const PlantParams& pp, const State& s, const AttitudeTrig& t, const Input& u,
                 const Disturbance& d);

/// One fixed RK4 step of length h (s); input and disturbance are held over the step.
State Rk4Step(const PlantParams& pp, const State& s, const Input& u, const Disturbance& d,
              double h);

/// The same step when the first stage k1 = Derivative(pp, s, u, d) is already known.
State Rk4Step(const PlantParams& pp, const State& s, const State& k1, const Input& u,
              const Disturbance& d, double h);

/// Applies rotor thrust limits through the X-frame allocation when pp.rotor_limits is set:
/// the commanded U is turned into four rotor forces, each clamped to [0, f_max], and back.
Input ApplyActuatorLimits(const PlantParams& pp, const Input& u);

/// True if every field is finite.
bool IsFinite(const State& s);

inline State operator+(const State& a, const State& b) {
  return {a.x + b.x,       a.y + b.y,         a.z + b.z,     a.vx + b.vx, a.vy + b.vy, a.vz + b.vz,
          a.roll + b.roll, a.pitch + b.pitch, a.yaw + b.yaw, a.p + b.p,   a.q + b.q,   a.r + b.r};
}
inline State operator*(double k, const State& a) {
  return {k * a.x,    k * a.y,     k * a.z,   k * a.vx, k * a.vy, k * a.vz,
          k * a.roll, k * a.pitch, k * a.yaw, k * a.p,  k * a.q,  k * a.r};
}

/// Wraps an angle to (-pi, pi].
double WrapPi(double a);

}  // namespace quadlab
