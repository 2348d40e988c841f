#include "analysis.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>

#include "controller_state.hpp"
#include "format.hpp"

namespace quadlab {

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

constexpr int kPlantStates = 12;
constexpr int kInputs = 12;   // 6 disturbance channels + 6 break inputs
constexpr int kOutputs = 12;  // 6 positions/angles + 6 break-point signals
constexpr const char* kPlantNames[kPlantStates] = {"x",    "y",     "z",   "vx", "vy", "vz",
                                                   "roll", "pitch", "yaw", "p",  "q",  "r"};
constexpr const char* kAxis[kAnalysisAxes] = {"x", "y", "z", "roll", "pitch", "yaw"};

void ToVector(const State& s, double* v) {
  const double a[kPlantStates] = {s.x,    s.y,     s.z,   s.vx, s.vy, s.vz,
                                  s.roll, s.pitch, s.yaw, s.p,  s.q,  s.r};
  std::copy(a, a + kPlantStates, v);
}

State ToState(const double* v) {
  return {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11]};
}

// Phi(x, w): exactly Simulation::Step for one vehicle (controller update with the state at the
// start of the step, actuator limits, RK4 at h with the input and disturbance held), plus the
// break inputs and the break-point signals.
class StepMap {
 public:
  StepMap(const Params& p, ControllerKind k, double h, const Reference& ref)
      : p_(p), h_(h), ref_(ref), proto_(k), nc_(ControllerStateSize(k)) {}
  int n() const { return kPlantStates + nc_; }

  void Eval(const VectorXd& x, const VectorXd& w, VectorXd& next, VectorXd& y,
            ControllerOutput* out_copy = nullptr) const {
    AnyController c = proto_;
    if (nc_ > 0) SetControllerState(c, x.data() + kPlantStates);
    const State s = ToState(x.data());
    Reference r = ref_;
    r.ax += w[6];
    r.ay += w[7];
    const Disturbance d{w[0], w[1], w[2], w[3], w[4], w[5]};
    const AttitudeTrig tr = TrigOf(s);
    ControllerOutput out = c.Update(p_, s, tr, r, h_);
    out.u.u1 += w[8];
    out.u.u2 += w[9];
    out.u.u3 += w[10];
    out.u.u4 += w[11];
    if (out_copy) *out_copy = out;
    y.resize(kOutputs);
    y << s.x, s.y, s.z, s.roll, s.pitch, s.yaw, out.ax_cmd, out.ay_cmd, out.u.u1, out.u.u2,
        out.u.u3, out.u.u4;
    const Input u = ApplyActuatorLimits(p_.plant, out.u);
    const State k1 = Derivative(p_.plant, s, tr, u, d);
    const State sn = Rk4Step(p_.plant, s, k1, u, d, h_);
    next.resize(n());
    ToVector(sn, next.data());
    if (nc_ > 0) GetControllerState(c, next.data() + kPlantStates);
  }

 private:
  const Params& p_;
  double h_;
  Reference ref_;
  AnyController proto_;
  int nc_;
};

// Half-width of the narrowest linear zone the perturbations must stay inside (infinity when
// the controller is smooth at the point), and an error when a nonlinearity has no derivative.
double NarrowestZone(const Params& p, ControllerKind k, double h) {
  double zone = std::numeric_limits<double>::infinity();
  if (k == ControllerKind::kPidAdrc) {
    for (int i = 0; i < 3; ++i) {
      const AdrcAxisParams& a = p.adrc[i];
      // The ESO's fal calls use delta (alpha1, alpha2), the NLSEF's delta_c (alpha3, alpha4).
      const struct {
        const char* key;
        double delta, alpha_a, alpha_b;
      } fals[2] = {{".delta", a.eso.delta, a.eso.alpha1, a.eso.alpha2},
                   {".delta_c", a.delta_c, a.alpha3, a.alpha4}};
      for (const auto& f : fals) {
        if (f.delta > 0) {
          zone = std::min(zone, f.delta);
        } else if (f.alpha_a < 1.0 || f.alpha_b < 1.0) {
          throw AnalysisError("no_linearisation",
                              std::string("adrc.") + kAxis[3 + i] + f.key +
                                  " = 0: fal(e) = |e|^alpha sign(e) with alpha < 1 has no "
                                  "derivative at e = 0 (hover); give fal a linear zone");
        }
      }
      const double h0 = std::max(a.h0, h);
      zone = std::min(zone, a.r * h0 * h0);  // fhan is linear for |x1 + h0 x2| <= r h0^2
    }
  } else if (k == ControllerKind::kSmc) {
    if (!(p.smc.boundary > 0))
      throw AnalysisError("no_linearisation",
                          "the sliding-mode controller uses sgn(S), which has no derivative at "
                          "S = 0, i.e. exactly at hover; set smc.boundary > 0 (a boundary "
                          "layer, sat(S / w)) to analyse it");
    zone = p.smc.boundary;
  }
  return zone;
}

struct Jacobians {
  MatrixXd A, B, C, D;
  VectorXd dx, dw;
};

Jacobians Jacobian(const StepMap& f, const VectorXd& x0, double zone) {
  const int n = f.n();
  const double cbrt_eps = std::cbrt(std::numeric_limits<double>::epsilon());  // 6.06e-6
  const double cap = 0.05 * zone;
  Jacobians J;
  J.A.resize(n, n);
  J.B.resize(n, kInputs);
  J.C.resize(kOutputs, n);
  J.D.resize(kOutputs, kInputs);
  J.dx.resize(n);
  J.dw.resize(kInputs);
  const VectorXd w0 = VectorXd::Zero(kInputs);
  VectorXd xp, xm, yp, ym;
  for (int i = 0; i < n; ++i) {
    const double d = std::min(cbrt_eps * std::max(1.0, std::fabs(x0[i])), cap);
    VectorXd a = x0, b = x0;
    a[i] += d;
    b[i] -= d;
    const double dd = a[i] - b[i];  // the step actually taken (representable)
    f.Eval(a, w0, xp, yp);
    f.Eval(b, w0, xm, ym);
    J.A.col(i) = (xp - xm) / dd;
    J.C.col(i) = (yp - ym) / dd;
    J.dx[i] = d;
  }
  for (int j = 0; j < kInputs; ++j) {
    const double d = std::min(cbrt_eps, cap);
    VectorXd a = w0, b = w0;
    a[j] = d;
    b[j] = -d;
    f.Eval(x0, a, xp, yp);
    f.Eval(x0, b, xm, ym);
    J.B.col(j) = (xp - xm) / (2 * d);
    J.D.col(j) = (yp - ym) / (2 * d);
    J.dw[j] = d;
  }
  return J;
}

std::vector<double> RowMajor(const MatrixXd& m) {
  std::vector<double> v(static_cast<std::size_t>(m.rows() * m.cols()));
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) v[static_cast<std::size_t>(i * m.cols() + j)] = m(i, j);
  return v;
}

Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Mat(
    const std::vector<double>& v, int rows, int cols) {
  return {v.data(), rows, cols};
}

VectorXd PointVector(const OperatingPoint& op, int n) {
  VectorXd x(n);
  ToVector(op.plant, x.data());
  for (int i = kPlantStates; i < n; ++i) x[i] = op.controller[i - kPlantStates];
  return x;
}

double Residual(const StepMap& f, const VectorXd& x, VectorXd* r_out = nullptr) {
  VectorXd next, y;
  f.Eval(x, VectorXd::Zero(kInputs), next, y);
  VectorXd r = next - x;
  if (r_out) *r_out = r;
  return r.allFinite() ? r.cwiseAbs().maxCoeff() : std::numeric_limits<double>::infinity();
}

std::vector<std::string> StateNames(ControllerKind k) {
  std::vector<std::string> n(kPlantNames, kPlantNames + kPlantStates);
  for (auto& s : ControllerStateNames(k)) n.push_back(s);
  return n;
}

}  // namespace

LinearModel Linearize(const Params& p, ControllerKind k, double h, const OperatingPoint& op) {
  const double zone = NarrowestZone(p, k, h);
  const StepMap f(p, k, h, op.reference);
  const int n = f.n();
  if (static_cast<int>(op.controller.size()) != n - kPlantStates)
    throw AnalysisError("bad_operating_point", "the controller state has " +
                                                   std::to_string(op.controller.size()) +
                                                   " values; " + std::string(ControllerId(k)) +
                                                   " has " + std::to_string(n - kPlantStates));
  const VectorXd x0 = PointVector(op, n);
  const Jacobians J = Jacobian(f, x0, zone);
  if (!J.A.allFinite() || !J.B.allFinite() || !J.C.allFinite() || !J.D.allFinite())
    throw AnalysisError("diverged", "the linearisation is not finite at the operating point");
  LinearModel lm;
  lm.kind = k;
  lm.h = h;
  lm.n = n;
  lm.m = kInputs;
  lm.p = kOutputs;
  lm.state_names = StateNames(k);
  for (const char* a : kAxis) lm.input_names.push_back(std::string("dist_") + a);
  for (const char* a : kAxis) lm.input_names.push_back(std::string("break_") + a);
  for (const char* a : kAxis) lm.output_names.push_back(a);
  for (const char* a : kAxis) lm.output_names.push_back(std::string("loop_") + a);
  lm.A = RowMajor(J.A);
  lm.B = RowMajor(J.B);
  lm.C = RowMajor(J.C);
  lm.D = RowMajor(J.D);
  lm.x0.assign(x0.data(), x0.data() + n);
  lm.state_step.assign(J.dx.data(), J.dx.data() + n);
  lm.input_step.assign(J.dw.data(), J.dw.data() + kInputs);
  return lm;
}

OperatingPoint FindOperatingPoint(const Params& p, ControllerKind k, double h,
                                  const OperatingPointSpec& spec) {
  if (!(h > 0) || !std::isfinite(h)) throw AnalysisError("bad_operating_point", "h must be > 0");
  const double zone = NarrowestZone(p, k, h);
  OperatingPoint op;
  op.reference = spec.reference;
  op.reference.vx = op.reference.vy = op.reference.vz = 0;  // hover: a set-point
  op.reference.ax = op.reference.ay = op.reference.az = 0;
  const int nc = ControllerStateSize(k);
  const StepMap f(p, k, h, op.reference);
  const int n = f.n();
  if (spec.plant) {
    op.plant = *spec.plant;
    if (!IsFinite(op.plant)) throw AnalysisError("bad_operating_point", "non-finite state");
    if (spec.controller) {
      if (static_cast<int>(spec.controller->size()) != nc)
        throw AnalysisError("bad_operating_point", "the controller state needs " +
                                                       std::to_string(nc) + " values for " +
                                                       std::string(ControllerId(k)));
      op.controller = *spec.controller;
    } else {
      AnyController c(k);
      c.Reset(p, op.plant);
      op.controller.resize(nc);
      if (nc) GetControllerState(c, op.controller.data());
    }
    const VectorXd x = PointVector(op, n);
    op.residual = Residual(f, x);
    if (!std::isfinite(op.residual))
      throw AnalysisError("diverged", "the step map is not finite at the given point");
    op.equilibrium = op.residual <= 1e-9 * std::max(1.0, x.cwiseAbs().maxCoeff());
    return op;
  }
  // Hover at the reference: the vehicle at rest there, the controller reset at that state,
  // then Newton on g(x) = Phi(x, 0) - x with the central-difference Jacobian.
  State s0;
  s0.x = op.reference.x;
  s0.y = op.reference.y;
  s0.z = op.reference.z;
  s0.yaw = op.reference.yaw;
  AnyController c(k);
  c.Reset(p, s0);
  op.plant = s0;
  op.controller.resize(nc);
  if (nc) GetControllerState(c, op.controller.data());
  VectorXd x = PointVector(op, n);
  VectorXd r;
  double res = Residual(f, x, &r);
  // Accept at 1e-10 (relative); iterate on to 1e-15 while it still improves: the integrators
  // move by h e per step, so a residual of 1e-10 would leave position errors of 1e-7 m.
  const auto tol = [&] { return 1e-10 * std::max(1.0, x.cwiseAbs().maxCoeff()); };
  int it = 0;
  for (; it < 40 && res > 1e-5 * tol(); ++it) {
    const Jacobians J = Jacobian(f, x, zone);
    if (!J.A.allFinite()) break;
    const MatrixXd G = J.A - MatrixXd::Identity(n, n);
    const VectorXd dx = G.colPivHouseholderQr().solve(-r);
    if (!dx.allFinite()) break;
    // Damped: halve the step until the residual decreases (the clamps make g nonsmooth).
    double lambda = 1;
    VectorXd xn, rn;
    double resn = res;
    for (int ls = 0; ls < 20; ++ls, lambda *= 0.5) {
      xn = x + lambda * dx;
      resn = Residual(f, xn, &rn);
      if (resn < res) break;
    }
    if (!(resn < res)) break;
    x = xn;
    r = rn;
    res = resn;
  }
  op.newton_iterations = it;
  op.residual = res;
  if (!(res <= tol())) {
    int worst = 0;
    if (r.allFinite()) r.cwiseAbs().maxCoeff(&worst);
    const auto names = StateNames(k);
    throw AnalysisError(
        "no_equilibrium",
        "no hover equilibrium at the reference for " + std::string(ControllerId(k)) + ": after " +
            std::to_string(it) + " Newton steps the state '" + names[worst] + "' still moves by " +
            FormatG(std::fabs(r.allFinite() ? r[worst] : res), 4) +
            " per step (an integrator at its clamp cannot hold the load, or the loop has no "
            "fixed point there); give an operating point");
  }
  op.plant = ToState(x.data());
  op.controller.assign(x.data() + kPlantStates, x.data() + n);
  op.equilibrium = true;
  return op;
}

std::vector<PoleInfo> Poles(const LinearModel& lm) {
  const MatrixXd A = Mat(lm.A, lm.n, lm.n);
  Eigen::EigenSolver<MatrixXd> es(A, true);
  if (es.info() != Eigen::Success) throw AnalysisError("diverged", "eigenvalues did not converge");
  const Eigen::VectorXcd lam = es.eigenvalues();
  const MatrixXcd V = es.eigenvectors();
  // Participation factors p_ki = |v_ki w_ik| with W = V^-1 (left eigenvectors). A defective
  // eigenvalue (the triple observer pole) makes V nearly singular; then the right
  // eigenvector's magnitudes alone are used.
  Eigen::PartialPivLU<MatrixXcd> lu(V);
  MatrixXcd W = lu.inverse();
  const bool use_left = W.allFinite() && W.cwiseAbs().maxCoeff() < 1e8;
  std::vector<PoleInfo> out;
  out.reserve(static_cast<std::size_t>(lm.n));
  for (int i = 0; i < lm.n; ++i) {
    PoleInfo pi;
    pi.z = lam[i];
    if (std::abs(pi.z) < 1e-12) {
      pi.has_s = false;
      pi.s = cd(-std::numeric_limits<double>::infinity(), 0);
      pi.wn = std::numeric_limits<double>::infinity();
      pi.zeta = 1;
    } else {
      pi.s = std::log(pi.z) / lm.h;
      pi.wn = std::abs(pi.s);
      pi.zeta = pi.wn > 0 ? -pi.s.real() / pi.wn : 1.0;
    }
    std::vector<double> part(static_cast<std::size_t>(lm.n));
    for (int kx = 0; kx < lm.n; ++kx)
      part[kx] = use_left ? std::abs(V(kx, i) * W(i, kx)) : std::abs(V(kx, i));
    const double sum = std::accumulate(part.begin(), part.end(), 0.0);
    std::vector<int> idx(static_cast<std::size_t>(lm.n));
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return part[a] > part[b]; });
    for (int j = 0; j < std::min(3, lm.n); ++j) {
      const double pj = sum > 0 ? part[idx[j]] / sum : 0;
      if (j > 0 && pj < 0.1) break;
      pi.dominant_states.push_back(lm.state_names[idx[j]]);
      pi.participation.push_back(pj);
    }
    out.push_back(std::move(pi));
  }
  std::stable_sort(out.begin(), out.end(), [](const PoleInfo& a, const PoleInfo& b) {
    const double ra = std::abs(a.z), rb = std::abs(b.z);
    if (ra != rb) return ra > rb;
    return a.z.imag() > b.z.imag();
  });
  return out;
}

std::vector<double> LogGrid(double w_min, double w_max, int points) {
  if (!(w_min > 0) || !(w_max > w_min) || !std::isfinite(w_max))
    throw AnalysisError("bad_grid", "need 0 < w_min < w_max (rad/s)");
  if (points < 2 || points > kMaxAnalysisPoints)
    throw AnalysisError("bad_grid",
                        "points must be in [2, " + std::to_string(kMaxAnalysisPoints) + "]");
  std::vector<double> w(static_cast<std::size_t>(points));
  const double a = std::log10(w_min), b = std::log10(w_max);
  for (int i = 0; i < points; ++i) w[i] = std::pow(10.0, a + (b - a) * i / (points - 1));
  return w;
}

namespace {

// T(z) = C (zI - A)^-1 B + D for the selected inputs (columns) at every grid point: one LU of
// (zI - A) per frequency, shared by all inputs. Result [freq][output][input].
std::vector<MatrixXcd> Transfer(const LinearModel& lm, const std::vector<int>& inputs,
                                const std::vector<double>& w) {
  const MatrixXd A = Mat(lm.A, lm.n, lm.n);
  const MatrixXd Bf = Mat(lm.B, lm.n, lm.m);
  const MatrixXd Cf = Mat(lm.C, lm.p, lm.n);
  const MatrixXd Df = Mat(lm.D, lm.p, lm.m);
  MatrixXcd B(lm.n, static_cast<int>(inputs.size()));
  MatrixXcd D(lm.p, static_cast<int>(inputs.size()));
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    B.col(static_cast<int>(j)) = Bf.col(inputs[j]).cast<cd>();
    D.col(static_cast<int>(j)) = Df.col(inputs[j]).cast<cd>();
  }
  const MatrixXcd C = Cf.cast<cd>();
  const MatrixXcd Ac = A.cast<cd>();
  std::vector<MatrixXcd> out;
  out.reserve(w.size());
  MatrixXcd M(lm.n, lm.n);
  for (double wi : w) {
    const cd z = std::polar(1.0, wi * lm.h);
    M = -Ac;
    M.diagonal().array() += z;
    Eigen::PartialPivLU<MatrixXcd> lu(M);
    out.push_back(C * lu.solve(B) + D);
  }
  return out;
}

FrequencyResponse ToResponse(const std::vector<double>& w, const std::vector<cd>& g) {
  FrequencyResponse r;
  r.w = w;
  r.mag_db.resize(g.size());
  r.phase_deg.resize(g.size());
  double prev = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    r.mag_db[i] = 20 * std::log10(std::abs(g[i]));
    double ph = std::arg(g[i]) * 180 / std::numbers::pi;
    if (i == 0) {
      if (ph > 0) ph -= 360;  // start in (-360, 0]: integrators show as -90, -180, -270
    } else {
      ph += 360 * std::round((prev - ph) / 360);  // unwrap: the branch nearest the last point
    }
    r.phase_deg[i] = ph;
    prev = ph;
  }
  return r;
}

int AxisIndex(int axis) {
  if (axis < 0 || axis >= kAnalysisAxes)
    throw AnalysisError("unknown_axis", "axis index " + std::to_string(axis) + " out of range");
  return axis;
}

}  // namespace

FrequencyResponse Response(const LinearModel& lm, int input, int output,
                           const std::vector<double>& w) {
  const auto T = Transfer(lm, {input}, w);
  std::vector<cd> g(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) g[i] = T[i](output, 0);
  return ToResponse(w, g);
}

void Margins(const std::vector<double>& w, const std::vector<cd>& L, LoopResult& out) {
  const FrequencyResponse r = ToResponse(w, L);
  out.L = r;
  out.ms = 0;
  for (const cd& l : L) out.ms = std::max(out.ms, 1.0 / std::abs(1.0 + l));
  // Gain crossovers |L| = 1 (log-linear interpolation in dB against log w): the smallest
  // phase margin among them. Phase crossovers (phase = -180 + k 360) where |L| < 1: the
  // smallest gain margin (how much the gain may rise); where |L| > 1 (a conditionally stable
  // loop, e.g. the type-3 attitude loops at low frequency): the gain-reduction margin.
  double best_pm = std::numeric_limits<double>::infinity();
  double best_gm = std::numeric_limits<double>::infinity();
  double best_gm_low = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < w.size(); ++i) {
    const double m0 = r.mag_db[i - 1], m1 = r.mag_db[i];
    const double p0 = r.phase_deg[i - 1], p1 = r.phase_deg[i];
    const double lw0 = std::log10(w[i - 1]), lw1 = std::log10(w[i]);
    if ((m0 >= 0) != (m1 >= 0) && std::isfinite(m0) && std::isfinite(m1)) {
      const double t = m0 / (m0 - m1);
      const double ph = p0 + t * (p1 - p0);
      double pm = std::remainder(ph + 180, 360.0);  // (-180, 180]
      if (pm <= -180) pm += 360;
      if (std::fabs(pm) < std::fabs(best_pm)) {
        best_pm = pm;
        out.phase_margin_deg = pm;
        out.crossover = std::pow(10.0, lw0 + t * (lw1 - lw0));
      }
    }
    // Branch index of the phase relative to -180: a change means a crossing of -180 mod 360.
    const double k0 = std::floor((p0 + 180) / 360), k1 = std::floor((p1 + 180) / 360);
    if (k0 != k1) {
      const double target = -180 + 360 * std::max(k0, k1);
      const double t = (target - p0) / (p1 - p0);
      const double gm = -(m0 + t * (m1 - m0));
      if (gm >= 0 && gm < best_gm) {  // the gain may rise by this much
        best_gm = gm;
        out.gain_margin_db = gm;
        out.phase_crossover = std::pow(10.0, lw0 + t * (lw1 - lw0));
      } else if (gm < 0 && -gm < best_gm_low) {  // ... or fall by this much (conditional)
        best_gm_low = -gm;
        out.gain_margin_low_db = gm;
        out.phase_crossover_low = std::pow(10.0, lw0 + t * (lw1 - lw0));
      }
    }
  }
}

LoopResult Loop(const LinearModel& lm, int axis, const std::vector<double>& w) {
  AxisIndex(axis);
  const auto T = Transfer(lm, {kAnalysisAxes + axis}, w);
  // The signal at the break point is s = S v with S the input sensitivity 1 / (1 + L) (other
  // loops closed): L = 1 / S - 1.
  std::vector<cd> L(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) L[i] = 1.0 / T[i](kAnalysisAxes + axis, 0) - 1.0;
  LoopResult out;
  out.axis = axis;
  Margins(w, L, out);
  return out;
}

std::vector<LinearZoneItem> LinearZones(const Params& p, ControllerKind k, double h,
                                        const OperatingPoint& op) {
  std::vector<LinearZoneItem> z;
  auto add = [&](std::string name, double value, double limit) {
    z.push_back({std::move(name), std::fabs(value), limit, std::fabs(value) <= limit});
  };
  const StepMap f(p, k, h, op.reference);
  const VectorXd x = PointVector(op, f.n());
  VectorXd next, y;
  ControllerOutput out;
  f.Eval(x, VectorXd::Zero(kInputs), next, y, &out);
  const State& s = op.plant;
  const double ang[3] = {s.roll, s.pitch, s.yaw};
  const double ref[3] = {out.roll_ref, out.pitch_ref, out.yaw_ref};
  if (k == ControllerKind::kPidAdrc) {
    for (int i = 0; i < 3; ++i) {
      const AdrcAxisParams& a = p.adrc[i];
      const std::string ax = kAxis[3 + i];
      auto diff = [i](double v) { return i == 2 ? WrapPi(v) : v; };
      const double* c = op.controller.data() + 3 + 6 * i;  // td_v1 td_v2 z1 z2 z3 u_prev
      const double h0 = std::max(a.h0, h);
      const double dfh = a.r * h0 * h0;
      const double e_td = diff(c[0] - ref[i]);
      add(ax + ".td_fhan", e_td + h0 * c[1], dfh);
      add(ax + ".td_fhan_a", e_td + 2 * h0 * c[1], dfh);
      add(ax + ".eso_fal", diff(c[2] - ang[i]), a.eso.delta);
      const AxisInternals& in = out.axis[i];
      add(ax + ".nlsef_fal_e1", diff(in.td_x1 - in.eso_z1), a.delta_c);
      add(ax + ".nlsef_fal_e2", in.td_x2 - in.eso_z2, a.delta_c);
    }
  } else if (k == ControllerKind::kSmc) {
    add("smc.s_x", out.s_x, p.smc.boundary);
    add("smc.s_y", out.s_y, p.smc.boundary);
    add("smc.s_z", out.s_z, p.smc.boundary);
    add("smc.s_yaw", out.s_yaw, p.smc.boundary);
  }
  // An integrator at its clamp (|ki I| = i_limit) has a zero row: strictly inside is linear.
  auto add_clamp = [&](std::string name, double value, double limit) {
    z.push_back({std::move(name), std::fabs(value), limit,
                 std::fabs(value) < limit * (1 - 1e-9) || limit == 0});
  };
  if (k != ControllerKind::kSmc) {
    const PidGains* g[3] = {&p.pid.x, &p.pid.y, &p.pid.z};
    const double e[3] = {op.reference.x - s.x, op.reference.y - s.y, op.reference.z - s.z};
    for (int i = 0; i < 3; ++i) {
      add(std::string("pid.") + kAxis[i] + ".i_zone", e[i], g[i]->i_zone);
      if (g[i]->ki > 0)
        add_clamp(std::string("pid.") + kAxis[i] + ".i_limit", g[i]->ki * op.controller[i],
                  g[i]->i_limit);
    }
    add("pid.tilt_max.roll", out.roll_ref, p.pid.tilt_max);
    add("pid.tilt_max.pitch", out.pitch_ref, p.pid.tilt_max);
  }
  if (k == ControllerKind::kPid) {
    const double e[3] = {ref[0] - s.roll, ref[1] - s.pitch, WrapPi(ref[2] - s.yaw)};
    for (int i = 0; i < 3; ++i) {
      const PidGains& g = p.att_pid[i].gains;
      add(std::string("att_pid.") + kAxis[3 + i] + ".i_zone", e[i], g.i_zone);
      if (g.ki > 0)
        add_clamp(std::string("att_pid.") + kAxis[3 + i] + ".i_limit", g.ki * op.controller[3 + i],
                  g.i_limit);
      const double ua[3] = {out.u.u2, out.u.u3, out.u.u4};
      add_clamp(std::string("att_pid.") + kAxis[3 + i] + ".u_max", ua[i], p.att_pid[i].u_max);
    }
  }
  // U1 inside (0, u1_max): the thrust clamp of Eq. 13.
  add("u1_clamp", out.u.u1 - 0.5 * p.pid.u1_max, 0.5 * p.pid.u1_max);
  if (p.plant.rotor_limits != 0) {
    const Input lim = ApplyActuatorLimits(p.plant, out.u);
    const double dev = std::fabs(lim.u1 - out.u.u1) + std::fabs(lim.u2 - out.u.u2) +
                       std::fabs(lim.u3 - out.u.u3) + std::fabs(lim.u4 - out.u.u4);
    add("rotor_limits", dev, 0.0);
  }
  return z;
}

AnalysisResult Analyze(const Params& p, ControllerKind k, double h, const OperatingPointSpec& spec,
                       const AnalysisOptions& opt) {
  for (int a : opt.axes) AxisIndex(a);
  const double nyquist = std::numbers::pi / h;
  const double w_max = std::min(opt.w_max, 0.999 * nyquist);
  if (opt.w_min >= w_max)
    throw AnalysisError("bad_grid",
                        "w_min must be below min(w_max, pi/h = " + FormatG(nyquist, 4) + " rad/s)");
  const std::vector<double> w = LogGrid(opt.w_min, w_max, opt.points);
  AnalysisResult r;
  r.kind = k;
  r.op = FindOperatingPoint(p, k, h, spec);
  r.model = Linearize(p, k, h, r.op);
  r.poles = Poles(r.model);
  r.spectral_radius = 0;
  for (const PoleInfo& pi : r.poles)
    r.spectral_radius = std::max(r.spectral_radius, std::abs(pi.z));
  r.stable = r.spectral_radius < 1;
  if (w_max < opt.w_max)
    r.notes.push_back("w_max capped at 0.999 pi/h = " + FormatG(w_max, 4) + " rad/s (Nyquist)");
  // One pass over the grid for every requested loop and disturbance channel.
  std::vector<int> inputs;
  std::vector<int> loop_axes;
  for (int a : opt.axes) {
    // The SMC has no position loop of its own (its surfaces act on U2, U3 directly).
    if (k == ControllerKind::kSmc && a < 2) {
      r.notes.push_back(std::string("no ") + kAxis[a] +
                        " loop for smc: x and y act through the roll and pitch inputs");
    } else {
      loop_axes.push_back(a);
      inputs.push_back(kAnalysisAxes + a);
    }
  }
  for (int a : opt.axes) inputs.push_back(a);
  const auto T = Transfer(r.model, inputs, w);
  std::size_t col = 0;
  for (int a : loop_axes) {
    std::vector<cd> L(w.size());
    for (std::size_t i = 0; i < w.size(); ++i)
      L[i] = 1.0 / T[i](kAnalysisAxes + a, static_cast<int>(col)) - 1.0;
    LoopResult lr;
    lr.axis = a;
    Margins(w, L, lr);
    r.loops.push_back(std::move(lr));
    ++col;
  }
  for (int a : opt.axes) {
    std::vector<cd> g(w.size());
    for (std::size_t i = 0; i < w.size(); ++i) g[i] = T[i](a, static_cast<int>(col));
    r.disturbance.emplace_back(a, ToResponse(w, g));
    ++col;
  }
  r.linear_zone = LinearZones(p, k, h, r.op);
  r.local_approximation = !r.op.equilibrium;
  for (const auto& z : r.linear_zone)
    if (!z.inside) r.local_approximation = true;
  if (!r.op.equilibrium)
    r.notes.push_back("the operating point is not an equilibrium (residual " +
                      FormatG(r.op.residual, 4) + "): local approximation");
  return r;
}

}  // namespace quadlab
