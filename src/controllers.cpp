#include "controllers.hpp"

#include <algorithm>
#include <cmath>

#include "adrc.hpp"

namespace quadlab {

namespace {

// sgn(S), or sat(S / w) with a boundary layer of width w > 0.
inline double Switch(double s, double w) { return w > 0 ? std::clamp(s / w, -1.0, 1.0) : Sign(s); }
inline double Finite(double v) { return std::isfinite(v) ? v : 0.0; }

struct IdEntry {
  ControllerKind kind;
  std::string_view id, name, description;
};
constexpr IdEntry kIds[] = {
    {ControllerKind::kPidAdrc, "pid-adrc", "PID/ADRC (paper)",
     "The paper's double closed loop: PID on position (Eq. 11-13) with the robust inverse for "
     "the desired roll and pitch; ADRC on each attitude axis: tracking differentiator (Han's "
     "fhan), nonlinear extended state observer (Eq. 6-7) and nonlinear state error feedback "
     "(Eq. 8)."},
    {ControllerKind::kSmc, "smc", "Sliding mode (paper Eq. 16)",
     "The paper's comparison controller after Xu & Ozguner 2006: linear sliding surfaces with a "
     "reaching law for altitude and yaw; a fourth-order surface for the under-actuated x-theta "
     "and y-phi subsystems. sgn() by default (chattering), boundary layer optional."},
    {ControllerKind::kPid, "pid", "Cascaded PID (baseline)",
     "The same PID position loop, with a PID on each attitude angle instead of ADRC (derivative "
     "on the measured rate, anti-windup)."},
    {ControllerKind::kLadrc, "ladrc", "Linear ADRC (baseline)",
     "The same PID position loop, with linear ADRC on attitude (Gao 2003): a linear ESO of "
     "bandwidth wo and a PD of bandwidth wc, u = (u0 - z3) / b0."},
};

}  // namespace

std::string_view ControllerId(ControllerKind k) { return kIds[static_cast<int>(k)].id; }
std::string_view ControllerName(ControllerKind k) { return kIds[static_cast<int>(k)].name; }
std::string_view ControllerDescription(ControllerKind k) {
  return kIds[static_cast<int>(k)].description;
}
std::optional<ControllerKind> ParseControllerId(std::string_view id) {
  for (const auto& e : kIds)
    if (e.id == id) return e.kind;
  return std::nullopt;
}

double Pid::Update(const PidGains& g, double e, double de, double h, double out_limit) {
  const double unsat = g.kp * e + g.ki * integral + g.kd * de;
  // Conditional integration: freeze while saturated in the direction of the error.
  // Integral separation: no integration far from the set-point (|e| >= i_zone), where the
  // proportional term does the work and an integrator would only wind up.
  const bool saturated =
      (std::fabs(unsat) >= out_limit && e * unsat > 0) || !(std::fabs(e) < g.i_zone);
  const double next = integral + e * h;
  if (!saturated && std::isfinite(next)) integral = next;
  if (g.ki > 0) {
    const double lim = g.i_limit / g.ki;
    integral = std::clamp(integral, -lim, lim);
  } else {
    integral = 0;
  }
  return g.kp * e + g.ki * integral + g.kd * de;
}

// Eq. 11-13 and the robust inverse (DESIGN.md §3): desired accelerations from PID, U1 with
// gravity and drag feed-forward, then roll and pitch set-points from the x and y equations
// combined so that no division by cos(psi) or sin(psi) occurs.
void PositionLoop::Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h, ControllerOutput& out) {
  const PlantParams& pp = p.plant;
  const OuterLoopParams& op = p.pid;
  if (op.tilt_max != tilt_max_) {
    tilt_max_ = op.tilt_max;
    tan_tilt_max_ = std::tan(op.tilt_max);
  }
  const double a_lat_max = pp.g * tan_tilt_max_;
  const double ax = ref.ax + px_.Update(op.x, ref.x - s.x, ref.vx - s.vx, h, a_lat_max);
  const double ay = ref.ay + py_.Update(op.y, ref.y - s.y, ref.vy - s.vy, h, a_lat_max);
  const double az = ref.az + pz_.Update(op.z, ref.z - s.z, ref.vz - s.vz, h, op.u1_max - pp.g);
  out.ax_cmd = ax;
  out.ay_cmd = ay;
  out.az_cmd = az;

  // Eq. 13 (with the integral term of Eq. 11 kept): the same thrust factor as the plant.
  const double zf = std::max(VerticalThrustFactor(pp, tr), 0.2);
  const double u1 = std::clamp((az + pp.g + pp.K3 * s.vz / pp.m) / zf, 0.0, op.u1_max);
  out.u.u1 = u1;

  const double axp = ax + pp.K1 * s.vx / pp.m;
  const double ayp = ay + pp.K2 * s.vy / pp.m;
  const double spsi = tr.spsi, cpsi = tr.cpsi;
  double roll_d = 0, pitch_d = 0;
  if (u1 > 1e-6) {
    roll_d = std::asin(std::clamp((axp * spsi - ayp * cpsi) / u1, -1.0, 1.0));
    roll_d = std::clamp(roll_d, -op.tilt_max, op.tilt_max);
    pitch_d = std::asin(std::clamp((axp * cpsi + ayp * spsi) / (u1 * std::cos(roll_d)), -1.0, 1.0));
    pitch_d = std::clamp(pitch_d, -op.tilt_max, op.tilt_max);
  }
  out.roll_ref = roll_d;
  out.pitch_ref = pitch_d;
  out.yaw_ref = ref.yaw;
}

// ---------------------------------------------------------------- PID/ADRC (the paper)

void PidAdrcController::Reset(const Params&, const State& s) {
  outer_.Reset();
  const double ang[3] = {s.roll, s.pitch, s.yaw};
  for (int i = 0; i < 3; ++i) {
    td_[i].Reset(ang[i]);
    eso_[i].Reset(ang[i]);
    eso_[i].z2 = i == 0 ? s.p : i == 1 ? s.q : s.r;
    u_prev_[i] = 0;
  }
}

ControllerOutput PidAdrcController::Update(const Params& p, const State& s, const AttitudeTrig& tr,
                                           const Reference& ref, double h) {
  ControllerOutput out;
  outer_.Update(p, s, tr, ref, h, out);
  const double y[3] = {s.roll, s.pitch, s.yaw};
  const double r[3] = {out.roll_ref, out.pitch_ref, out.yaw_ref};
  double u[3];
  for (int i = 0; i < 3; ++i) {
    const AdrcAxisParams& a = p.adrc[i];
    const bool wrap = i == 2;  // yaw errors live on the circle
    auto diff = [wrap](double v) { return wrap ? WrapPi(v) : v; };
    TrackingDifferentiator& td = td_[i];
    ExtendedStateObserver& eso = eso_[i];
    td.StepError(diff(td.v1 - r[i]), a.r, std::max(a.h0, h), h);  // Han's discrete TD
    // The fal divisors delta^(1-alpha) are memoised per axis (same values as Fal computes).
    auto& fd = fal_div_[i];
    const double dl = a.eso.delta;
    eso.StepErrorDiv(diff(eso.z1 - y[i]), u_prev_[i], a.eso, h, fd[0].Get(a.eso.alpha1, dl),
                     fd[1].Get(a.eso.alpha2, dl));                // Eq. 6, last applied u
    const double e1 = diff(td.v1 - eso.z1), e2 = td.v2 - eso.z2;  // Eq. 8
    const double dc = a.delta_c;                                  // the NLSEF's own linear zone
    const double u0 = NlsefDiv(e1, e2, a.k1, a.k2, a.alpha3, a.alpha4, dc, fd[2].Get(a.alpha3, dc),
                               fd[3].Get(a.alpha4, dc));
    // Han's law (u0 - z3) / b0 by default; Eq. 8 as printed, u0 - z3 / b0, on request.
    const double ui = p.adrc_printed_law != 0 ? u0 - eso.z3 / a.eso.b0 : (u0 - eso.z3) / a.eso.b0;
    u[i] = Finite(ui);
    u_prev_[i] = u[i];
    out.axis[i] = {td.v1, td.v2, eso.z1, eso.z2, eso.z3, u0};
  }
  out.u.u2 = u[0];
  out.u.u3 = u[1];
  out.u.u4 = u[2];
  return out;
}

// ---------------------------------------------------------------- sliding mode (Eq. 16)

void SmcController::Reset(const Params&, const State&) {}

ControllerOutput SmcController::Update(const Params& p, const State& s, const AttitudeTrig& tr,
                                       const Reference& ref, double) {
  const PlantParams& pp = p.plant;
  const SmcParams& c = p.smc;
  ControllerOutput out;

  // Altitude: e = z_d - z, S_z = k1 e + de; U1 from the reaching law and V = e^2/2 + S^2/2.
  const double ez = ref.z - s.z, dez = ref.vz - s.vz;
  const double sz = c.k1 * ez + dez;
  const double zf = std::max(VerticalThrustFactor(pp, tr), 0.2);
  const double u1 = std::clamp((c.eps1 * Switch(sz, c.boundary) + c.alpha1 * sz + c.k1 * dez +
                                ref.az + pp.g + pp.K3 * s.vz / pp.m + ez) /
                                   zf,
                               0.0, p.pid.u1_max);

  // Yaw, the same structure (the angular acceleration input, drag feed-forward with I3n).
  const double epsi = WrapPi(ref.yaw - s.yaw), depsi = -s.r;
  const double spsi_s = c.k4 * epsi + depsi;
  const double u4 = c.eps4 * Switch(spsi_s, c.boundary) + c.alpha4 * spsi_s + c.k4 * depsi +
                    pp.K6 * s.r / pp.I3 + epsi;

  // Under-actuated x-theta / y-phi: x1 = (x, y), x3 = (theta, phi), x4 = (q, p).
  // f1 = U1 A(psi_d) g(x3) + drag, B = df1/dx3 = U1 A J, J = dg/dx3; S = c1 e1 + c2 e2 + c3 e3 + e4
  // with e3, e4 the acceleration and jerk errors; dS/dt = R + B U = -M sgn(S) - lambda S.
  const double cpd = std::cos(ref.yaw), spd = std::sin(ref.yaw);
  const double sth = tr.sth, cth = tr.cth;
  const double sph = tr.sphi, cph = tr.cphi;
  const double gx = sth * cph, gy = sph;
  const double dxm = -pp.K1 / pp.m, dym = -pp.K2 / pp.m;  // D = df1/dx2
  const double f1x = u1 * (cpd * gx + spd * gy) + dxm * s.vx;
  const double f1y = u1 * (spd * gx - cpd * gy) + dym * s.vy;
  // J = [[cth cph, -sth sph], [0, cph]], B = U1 A J with A = [[cpd, spd], [spd, -cpd]].
  const double J11 = cth * cph, J12 = -sth * sph, J22 = cph;
  const double B11 = u1 * cpd * J11, B12 = u1 * (cpd * J12 + spd * J22);
  const double B21 = u1 * spd * J11, B22 = u1 * (spd * J12 - cpd * J22);
  const double q = s.q, pr = s.p;
  const double df1x = dxm * f1x + B11 * q + B12 * pr;
  const double df1y = dym * f1y + B21 * q + B22 * pr;
  // dJ/dt, then dB/dt = U1 A dJ/dt (U1 and psi_d held constant).
  const double dJ11 = -sth * cph * q - cth * sph * pr, dJ12 = -cth * sph * q - sth * cph * pr;
  const double dJ22 = -sph * pr;
  const double dB11 = u1 * cpd * dJ11, dB12 = u1 * (cpd * dJ12 + spd * dJ22);
  const double dB21 = u1 * spd * dJ11, dB22 = u1 * (spd * dJ12 - cpd * dJ22);
  const double f2q = -pp.l * pp.K4 * q / pp.I1, f2p = -pp.l * pp.K5 * pr / pp.I2;

  const double e1x = s.x - ref.x, e1y = s.y - ref.y;
  const double e2x = s.vx - ref.vx, e2y = s.vy - ref.vy;
  const double e3x = f1x - ref.ax, e3y = f1y - ref.ay;
  const double e4x = df1x, e4y = df1y;  // reference jerk taken as zero
  const double Sx = c.c1 * e1x + c.c2 * e2x + c.c3 * e3x + e4x;
  const double Sy = c.c1 * e1y + c.c2 * e2y + c.c3 * e3y + e4y;
  const double Rx = c.c1 * e2x + c.c2 * e3x + c.c3 * e4x + dxm * df1x + dB11 * q + dB12 * pr +
                    B11 * f2q + B12 * f2p;
  const double Ry = c.c1 * e2y + c.c2 * e3y + c.c3 * e4y + dym * df1y + dB21 * q + dB22 * pr +
                    B21 * f2q + B22 * f2p;
  const double wx = Rx + c.M * Switch(Sx, c.boundary) + c.lambda * Sx;
  const double wy = Ry + c.M * Switch(Sy, c.boundary) + c.lambda * Sy;
  double u3 = 0, u2 = 0;
  const double det = B11 * B22 - B12 * B21;
  if (std::fabs(det) > 1e-9) {  // U = -B^-1 w
    u3 = -(B22 * wx - B12 * wy) / det;
    u2 = -(-B21 * wx + B11 * wy) / det;
  }
  out.u = {u1, Finite(u2), Finite(u3), Finite(u4)};
  out.roll_ref = 0;  // the SMC has no attitude set-point: its surfaces drive roll and pitch
  out.pitch_ref = 0;
  out.yaw_ref = ref.yaw;
  out.s_x = Sx;
  out.s_y = Sy;
  out.s_z = sz;
  out.s_yaw = spsi_s;
  return out;
}

// ---------------------------------------------------------------- baselines

void CascadedPidController::Reset(const Params&, const State&) {
  outer_.Reset();
  for (auto& a : att_) a.Reset();
}

ControllerOutput CascadedPidController::Update(const Params& p, const State& s,
                                               const AttitudeTrig& tr, const Reference& ref,
                                               double h) {
  ControllerOutput out;
  outer_.Update(p, s, tr, ref, h, out);
  const double e[3] = {out.roll_ref - s.roll, out.pitch_ref - s.pitch, WrapPi(out.yaw_ref - s.yaw)};
  const double rate[3] = {s.p, s.q, s.r};
  double u[3];
  for (int i = 0; i < 3; ++i) {
    const AttPidAxisParams& a = p.att_pid[i];
    u[i] =
        Finite(std::clamp(att_[i].Update(a.gains, e[i], -rate[i], h, a.u_max), -a.u_max, a.u_max));
  }
  out.u.u2 = u[0];
  out.u.u3 = u[1];
  out.u.u4 = u[2];
  return out;
}

void LadrcController::Reset(const Params&, const State& s) {
  outer_.Reset();
  const double ang[3] = {s.roll, s.pitch, s.yaw}, rate[3] = {s.p, s.q, s.r};
  for (int i = 0; i < 3; ++i) {
    eso_[i].Reset(ang[i]);
    eso_[i].z2 = rate[i];
    u_prev_[i] = 0;
  }
}

ControllerOutput LadrcController::Update(const Params& p, const State& s, const AttitudeTrig& tr,
                                         const Reference& ref, double h) {
  ControllerOutput out;
  outer_.Update(p, s, tr, ref, h, out);
  const double y[3] = {s.roll, s.pitch, s.yaw};
  const double r[3] = {out.roll_ref, out.pitch_ref, out.yaw_ref};
  double u[3];
  for (int i = 0; i < 3; ++i) {
    const LadrcAxisParams& a = p.ladrc[i];
    auto diff = [i](double v) { return i == 2 ? WrapPi(v) : v; };
    LinearEso& eso = eso_[i];
    eso.StepError(diff(eso.z1 - y[i]), u_prev_[i], a.wo, a.b0, h);
    const double u0 = a.wc * a.wc * diff(r[i] - eso.z1) - 2 * a.wc * eso.z2;
    u[i] = Finite((u0 - eso.z3) / a.b0);
    u_prev_[i] = u[i];
    out.axis[i] = {r[i], 0.0, eso.z1, eso.z2, eso.z3, u0};
  }
  out.u.u2 = u[0];
  out.u.u3 = u[1];
  out.u.u4 = u[2];
  return out;
}

// ---------------------------------------------------------------- dispatch

AnyController::AnyController(ControllerKind k) : kind_(k) {
  switch (k) {
    case ControllerKind::kPidAdrc:
      impl_.emplace<PidAdrcController>();
      break;
    case ControllerKind::kSmc:
      impl_.emplace<SmcController>();
      break;
    case ControllerKind::kPid:
      impl_.emplace<CascadedPidController>();
      break;
    case ControllerKind::kLadrc:
      impl_.emplace<LadrcController>();
      break;
  }
}

void AnyController::Reset(const Params& p, const State& s) {
  std::visit([&](auto& c) { c.Reset(p, s); }, impl_);
}

void AnyController::Applied(const Input& u) {
  std::visit([&](auto& c) { c.Applied(u); }, impl_);
}

ControllerOutput AnyController::Update(const Params& p, const State& s, const AttitudeTrig& tr,
                                       const Reference& ref, double h) {
  return std::visit([&](auto& c) { return c.Update(p, s, tr, ref, h); }, impl_);
}

}  // namespace quadlab
