// Linear analysis (issue 16): the linearised step map against hand-derived discrete
// characteristic polynomials, their continuous limits, the equilibrium search, stability
// against simulated divergence, margins of known loops, and the nonlinear simulation.
#include "analysis.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "controller_state.hpp"
#include "sim.hpp"
#include "tuning.hpp"

// quadlab::analysis_test: a unity build puts several test files in one translation unit.
namespace quadlab::analysis_test {
namespace {

using cd = std::complex<double>;

Params ZeroDrag() {
  Params p;
  for (double* k : {&p.plant.K1, &p.plant.K2, &p.plant.K3, &p.plant.K4, &p.plant.K5, &p.plant.K6})
    *k = 0;
  return p;
}

LinearModel Model(const Params& p, ControllerKind k, double h, Reference ref = {0, 0, 2, 0}) {
  OperatingPointSpec spec;
  spec.reference = ref;
  return Linearize(p, k, h, FindOperatingPoint(p, k, h, spec));
}

int StateIndex(const LinearModel& lm, const std::string& name) {
  const auto it = std::find(lm.state_names.begin(), lm.state_names.end(), name);
  EXPECT_NE(it, lm.state_names.end()) << name;
  return static_cast<int>(it - lm.state_names.begin());
}

Eigen::MatrixXd SubBlock(const LinearModel& lm, const std::vector<std::string>& names) {
  const int k = static_cast<int>(names.size());
  Eigen::MatrixXd m(k, k);
  std::vector<int> idx;
  for (const auto& n : names) idx.push_back(StateIndex(lm, n));
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) m(i, j) = lm.a(idx[i], idx[j]);
  return m;
}

// Monic polynomial with the given roots, coefficients highest power first (real parts).
std::vector<double> PolyFromRoots(const std::vector<cd>& roots) {
  std::vector<cd> c{1.0};
  for (const cd& r : roots) {
    std::vector<cd> n(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      n[i] += c[i];
      n[i + 1] -= r * c[i];
    }
    c = n;
  }
  std::vector<double> out;
  for (const cd& v : c) out.push_back(v.real());
  return out;
}

std::vector<cd> Eigenvalues(const Eigen::MatrixXd& m) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(m, false);
  std::vector<cd> v;
  for (int i = 0; i < m.rows(); ++i) v.push_back(es.eigenvalues()[i]);
  return v;
}

// Characteristic polynomial of the discrete loop in the delta operator s = (z - 1) / h:
// det(sI - (A - I)/h), with the pure-delay root z = 0 (s = -1/h, the state u_prev) removed.
std::vector<double> DeltaPoly(const Eigen::MatrixXd& A, double h, bool drop_delay) {
  const int n = static_cast<int>(A.rows());
  std::vector<cd> s = Eigenvalues((A - Eigen::MatrixXd::Identity(n, n)) / h);
  if (drop_delay) {
    auto it = std::min_element(s.begin(), s.end(), [](cd a, cd b) { return a.real() < b.real(); });
    EXPECT_NEAR(it->real() * h, -1.0, 1e-6);  // the delay root
    s.erase(it);
  }
  return PolyFromRoots(s);
}

// Hand derivation (docs/analysis.md §3): the LADRC axis of src/controllers.cpp on the plant
// phi'' = u (drag 0, b0 = true gain 1) is, per step,
//   ESO (Euler, last input): z+ = z + h (A_o z + B u_prev - L (z1 - phi)), L = (3wo, 3wo^2, wo^3)
//   law with the updated z:  u = wc^2 (r - z1+) - 2 wc z2+ - z3+
//   RK4 (exact here):        phi+ = phi + h p + h^2/2 u, p+ = p + h u, u_prev+ = u
// Eliminating gives det(zI - A) = z P5(z) and, with z = 1 + h s, P5(1 + h s) / h^5 =
std::vector<double> LadrcDeltaPoly(double wo, double wc, double h) {
  const double c2 = wc * wc, o2 = wo * wo, o3 = o2 * wo;
  return {
      1,
      2 * wc + 3 * wo + h * h * (1.5 * c2 * wo + 3 * wc * o2 + 0.5 * o3),
      c2 + 6 * wc * wo + 3 * o2 + h * (4.5 * c2 * wo + 9 * wc * o2 + 1.5 * o3) +
          h * h * (1.5 * c2 * o2 + wc * o3),
      3 * c2 * wo + 6 * wc * o2 + o3 + h * (4.5 * c2 * o2 + 3 * wc * o3) + h * h * 0.5 * c2 * o3,
      3 * c2 * o2 + 2 * wc * o3 + h * 1.5 * c2 * o3,
      c2 * o3};
}

// (s + wc)^2 (s + wo)^3, the continuous design.
std::vector<double> LadrcContinuous(double wo, double wc) {
  return PolyFromRoots({-wc, -wc, -wo, -wo, -wo});
}

// Delta-operator coefficients back to z: P(z) = sum_k q_k h^(n-k) (z - 1)^k.
std::vector<double> DeltaToZ(const std::vector<double>& q, double h) {
  const int n = static_cast<int>(q.size()) - 1;
  std::vector<double> p(q.size(), 0.0);  // highest power first
  for (int k = 0; k <= n; ++k) {         // q[n - k] multiplies s^k
    const double c = q[n - k] * std::pow(h, n - k);
    // (z - 1)^k = sum_j C(k, j) z^j (-1)^(k - j)
    double binom = 1;
    for (int j = 0; j <= k; ++j) {
      p[n - j] += c * binom * (((k - j) % 2) ? -1 : 1);
      binom = binom * (k - j) / (j + 1);
    }
  }
  return p;
}

double MaxRelDiff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    m = std::max(m, std::fabs(a[i] - b[i]) / std::max(1.0, std::fabs(b[i])));
  return m;
}

const std::vector<std::string> kLadrcRoll = {"roll",        "p",           "roll.eso_z1",
                                             "roll.eso_z2", "roll.eso_z3", "roll.u_prev"};

TEST(AnalysisTest, HoverEquilibriumIsAtTheReferenceWithTheIntegralHoldingTheMassError) {
  // dm = 5 %: the true plant needs U1 = g (1 + dm); the controller feeds g forward, so the z
  // integrator must supply g dm: integral = g dm / ki (0.3) = 1.6333.
  Params p;
  p.plant.dm = 0.05;
  OperatingPointSpec spec;
  spec.reference = {1, -2, 3, 0.5};
  for (ControllerKind k :
       {ControllerKind::kPidAdrc, ControllerKind::kLadrc, ControllerKind::kPid}) {
    const OperatingPoint op = FindOperatingPoint(p, k, 0.001, spec);
    EXPECT_TRUE(op.equilibrium);
    EXPECT_LT(op.residual, 1e-9);
    EXPECT_NEAR(op.plant.x, 1, 1e-9);
    EXPECT_NEAR(op.plant.y, -2, 1e-9);
    EXPECT_NEAR(op.plant.z, 3, 1e-9);
    EXPECT_NEAR(op.plant.yaw, 0.5, 1e-9);
    EXPECT_NEAR(op.controller[2], 9.8 * 0.05 / 0.3, 1e-7) << ControllerId(k);
    EXPECT_GE(op.newton_iterations, 1);
  }
  // 20 %: g dm = 1.96 m/s^2 exceeds the integral limit of 1 m/s^2: the equilibrium hangs
  // below the reference by (1.96 - 1) / kp = 0.48 m with the integrator at its clamp, and the
  // answer is marked as a local approximation (the clamp is not linear).
  p.plant.dm = 0.2;
  const OperatingPoint low = FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, spec);
  EXPECT_NEAR(low.plant.z, 3 - (9.8 * 0.2 - 1.0) / 2.0, 1e-6);
  const AnalysisResult lr = Analyze(p, ControllerKind::kPidAdrc, 0.001, spec, {});
  EXPECT_TRUE(lr.local_approximation);
  bool clamp_flagged = false;
  for (const auto& z : lr.linear_zone) clamp_flagged |= z.name == "pid.z.i_limit" && !z.inside;
  EXPECT_TRUE(clamp_flagged);
  // A vehicle that cannot lift itself (g (1 + dm) = 40 > u1_max = 30) has no hover at all.
  p.plant.g = 20;
  p.plant.dm = 1;
  try {
    FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, spec);
    FAIL() << "no equilibrium expected";
  } catch (const AnalysisError& e) {
    EXPECT_EQ(e.code(), "no_equilibrium") << e.what();
  }
}

TEST(AnalysisTest, LadrcCharacteristicPolynomialEqualsTheHandDerivedDiscreteOne) {
  // Coefficient by coefficient in z (the roll block: roll, p, z1..z3, u_prev; its rows do not
  // depend on the rest, since the roll reference is an input to it): det(zI - A) = z P5(z).
  const double h = 0.001;
  for (auto [wo, wc] : {std::pair{30.0, 6.0}, {50.0, 10.0}, {100.0, 20.0}, {20.0, 15.0}}) {
    Params p = ZeroDrag();
    p.ladrc[0] = {wo, wc, 1.0};
    const LinearModel lm = Model(p, ControllerKind::kLadrc, h);
    const Eigen::MatrixXd A = SubBlock(lm, kLadrcRoll);
    std::vector<double> pz = PolyFromRoots(Eigenvalues(A));
    std::vector<double> hand = DeltaToZ(LadrcDeltaPoly(wo, wc, h), h);
    hand.push_back(0);  // times z
    ASSERT_EQ(pz.size(), hand.size());
    for (std::size_t i = 0; i < pz.size(); ++i)
      EXPECT_NEAR(pz[i], hand[i], 1e-9) << "wo " << wo << " wc " << wc << " z^" << 6 - i;
    // The same in the delta operator, where the h terms are visible: relative 1e-6.
    EXPECT_LT(MaxRelDiff(DeltaPoly(A, h, true), LadrcDeltaPoly(wo, wc, h)), 1e-6);
    // And it is not the continuous design: the h and h^2 terms matter at h = 1 ms.
    EXPECT_GT(MaxRelDiff(DeltaPoly(A, h, true), LadrcContinuous(wo, wc)), 1e-3);
  }
}

TEST(AnalysisTest, LadrcPolynomialApproachesTheContinuousDesignAsTheStepShrinks) {
  // (s + wc)^2 (s + wo)^3 mapped to discrete time: in the delta operator the coefficients of
  // the discrete loop converge to it at O(h).
  for (auto [wo, wc] : {std::pair{30.0, 6.0}, {80.0, 12.0}}) {
    Params p = ZeroDrag();
    p.ladrc[0] = {wo, wc, 1.0};
    const auto cont = LadrcContinuous(wo, wc);
    double prev = 0;
    for (double h : {1e-3, 1e-4, 1e-5}) {
      const LinearModel lm = Model(p, ControllerKind::kLadrc, h);
      const double err = MaxRelDiff(DeltaPoly(SubBlock(lm, kLadrcRoll), h, true), cont);
      EXPECT_LT(err, 20 * h * wo) << "h " << h;  // O(h): the h term 4.5 wc^2 wo / ...
      if (prev > 0) {
        EXPECT_LT(err, prev / 5) << "h " << h;
      }
      prev = err;
    }
    EXPECT_LT(prev, 2e-2);
  }
}

TEST(AnalysisTest, PidAttitudeLoopMatchesItsDiscreteAndTextbookPolynomials) {
  // u = kp e + ki I+ - kd p, I+ = I + h e, e = -phi, phi'' = u: by hand, in s = (z - 1) / h,
  //   s^3 + (kd + h kp / 2 + h^2 ki / 2) s^2 + (kp + 3 h ki / 2) s + ki,
  // which tends to the textbook s^3 + kd s^2 + kp s + ki.
  for (auto [kp, ki, kd] : {std::tuple{36.0, 2.0, 12.0}, {100.0, 20.0, 15.0}, {9.0, 1.0, 5.0}}) {
    Params p = ZeroDrag();
    p.att_pid[0].gains.kp = kp;
    p.att_pid[0].gains.ki = ki;
    p.att_pid[0].gains.kd = kd;
    p.att_pid[0].gains.i_limit = 100;
    for (double h : {1e-3, 1e-4}) {
      const LinearModel lm = Model(p, ControllerKind::kPid, h);
      const auto q = DeltaPoly(SubBlock(lm, {"roll", "p", "roll.integral"}), h, false);
      const std::vector<double> hand = {1, kd + h * kp / 2 + h * h * ki / 2, kp + 1.5 * h * ki, ki};
      EXPECT_LT(MaxRelDiff(q, hand), 1e-7) << kp << " " << h;
      EXPECT_LT(MaxRelDiff(q, {1, kd, kp, ki}), 2 * h * kp) << kp << " " << h;
    }
  }
}

TEST(AnalysisTest, BandwidthTunedNonlinearAdrcHasTheLadrcPolesInItsLinearZone) {
  // The linear-zone equivalent of BandwidthPatch: pid-adrc's roll loop (TD states excluded:
  // they see only the reference) has the characteristic polynomial of LADRC with the same
  // (wo, wc, b0).
  const double h = 0.001;
  for (auto [wo, wc] : {std::pair{30.0, 6.0}, {60.0, 12.0}}) {
    Params p = ZeroDrag();
    p.ladrc[0] = {wo, wc, 1.0};
    p.adrc[0].delta_c = 0.05;  // the NLSEF's zone differs from the ESO's (delta = 0.01)
    ASSERT_TRUE(
        ApplyParamPatch(p, BandwidthPatch(ControllerKind::kPidAdrc, 0, p, wo, wc, 1.0)).empty());
    const Bandwidths bw = CurrentBandwidths(ControllerKind::kPidAdrc, 0, p);
    EXPECT_NEAR(bw.wo, wo, 1e-12);
    EXPECT_NEAR(bw.wc, wc, 1e-12);
    const LinearModel la = Model(p, ControllerKind::kLadrc, h);
    const LinearModel na = Model(p, ControllerKind::kPidAdrc, h);
    const auto pl = PolyFromRoots(Eigenvalues(SubBlock(la, kLadrcRoll)));
    const auto pn = PolyFromRoots(Eigenvalues(SubBlock(na, kLadrcRoll)));
    for (std::size_t i = 0; i < pl.size(); ++i) EXPECT_NEAR(pn[i], pl[i], 1e-8) << i;
  }
  // The default (untuned) gains are not that: beta1 = 30 would be wo = 10.
  Params p = ZeroDrag();
  const LinearModel na = Model(p, ControllerKind::kPidAdrc, h);
  p.ladrc[0] = {10, 4, 2};
  const LinearModel la = Model(p, ControllerKind::kLadrc, h);
  const auto pl = PolyFromRoots(Eigenvalues(SubBlock(la, kLadrcRoll)));
  const auto pn = PolyFromRoots(Eigenvalues(SubBlock(na, kLadrcRoll)));
  EXPECT_GT(MaxRelDiff(pn, pl), 1e-6);
}

TEST(AnalysisTest, TdIsCriticallyDampedAtOneOverH0InItsLinearZone) {
  // fhan with |x1 + h0 x2| <= r h0^2 is -(x1 + 2 h0 x2) / h0^2: a double pole at z = 1 - h/h0.
  Params p;
  const double h = 0.001;
  const LinearModel lm = Model(p, ControllerKind::kPidAdrc, h);
  const auto z = Eigenvalues(SubBlock(lm, {"roll.td_v1", "roll.td_v2"}));
  for (const cd& v : z) EXPECT_NEAR(std::abs(v - (1 - h / p.adrc[0].h0)), 0, 1e-4);
}

TEST(AnalysisTest, DefaultsAreStableAndAFarTooSmallB0HasAPoleOutsideTheUnitCircleAndDiverges) {
  Params p;
  p.smc.boundary = 0.1;
  OperatingPointSpec spec;
  spec.reference = {0, 0, 3, 0};
  for (ControllerKind k : kAllControllers) {
    const AnalysisResult r = Analyze(p, k, 0.001, spec, {});
    EXPECT_TRUE(r.stable) << ControllerId(k) << " radius " << r.spectral_radius;
    EXPECT_LT(r.spectral_radius, 1.0);
    EXPECT_FALSE(r.local_approximation) << ControllerId(k);
  }
  // b0 = 0.05 for a true gain of 1: the ESO's input channel 20x too weak.
  for (auto [k, key] : {std::pair{ControllerKind::kPidAdrc, "adrc.roll.b0"},
                        {ControllerKind::kLadrc, "ladrc.roll.b0"}}) {
    Params bad;
    ASSERT_TRUE(ApplyParamPatch(bad, {{key, 0.05}}).empty());
    const AnalysisResult r = Analyze(bad, k, 0.001, spec, {});
    EXPECT_FALSE(r.stable) << key;
    EXPECT_GT(r.spectral_radius, 1.0);
    bool roll_mode = false;  // the unstable mode is a roll mode
    for (const PoleInfo& pi : r.poles)
      if (std::abs(pi.z) > 1)
        for (const auto& s : pi.dominant_states) roll_mode |= s.rfind("roll", 0) == 0 || s == "p";
    EXPECT_TRUE(roll_mode) << key;
    SimConfig cfg;
    cfg.scenario = "gusty-hover";
    cfg.controllers = {k};
    Simulation sim(cfg, bad);
    sim.disturbances().Clear();
    DisturbanceSpec kick;  // a small nudge to leave the equilibrium
    kick.kind = DisturbanceKind::kImpulse;
    kick.channel = Channel::kRoll;
    kick.magnitude = 0.01;
    kick.start = 0.1;
    sim.disturbances().Add(kick);
    RunBatch(sim, 20);
    EXPECT_TRUE(sim.diverged()) << key;
    // ... and with the default b0 the same run does not.
    Simulation ok(cfg, Params{});
    ok.disturbances().Clear();
    ok.disturbances().Add(kick);
    RunBatch(ok, 20);
    EXPECT_FALSE(ok.diverged());
  }
}

TEST(AnalysisTest, SmcWithoutABoundaryLayerHasNoLinearisation) {
  Params p;
  try {
    Analyze(p, ControllerKind::kSmc, 0.001, {}, {});
    FAIL();
  } catch (const AnalysisError& e) {
    EXPECT_EQ(e.code(), "no_linearisation");
    EXPECT_NE(std::string(e.what()).find("smc.boundary"), std::string::npos);
  }
  p.smc.boundary = 0.05;
  EXPECT_NO_THROW(Analyze(p, ControllerKind::kSmc, 0.001, {{0, 0, 3, 0}, {}, {}}, {}));
}

// Bad input "a diverged linearisation" (§5): the wire cannot reach it (POST /api/analyze bounds
// the operating point to +-1000 m, where the step map stays finite), so the analysis is called
// directly at a given point whose state is finite but whose step overflows: vx = 1.5e308 m/s
// (RK4 sums k1 + 2 k2 + 2 k3 + k4 of the position's derivative, vx, which is inf).
TEST(AnalysisTest, AStepMapThatOverflowsIsADivergedLinearisation) {
  const Params p;
  OperatingPointSpec spec;
  spec.reference = {0, 0, 2, 0};
  State s;
  s.z = 2;
  s.vx = 1.5e308;
  spec.plant = s;
  const auto code_of = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const AnalysisError& e) {
      return e.code() + ": " + e.what();
    }
    return "no error";
  };
  // Analyze (what the API calls) stops at the operating point: its step is not finite.
  for (ControllerKind k : {ControllerKind::kPidAdrc, ControllerKind::kLadrc, ControllerKind::kPid})
    EXPECT_EQ(code_of([&] { Analyze(p, k, 0.001, spec, {}); }),
              "diverged: the step map is not finite at the given point")
        << ControllerId(k);
  // Linearize at such a point (no check of the point first): its Jacobian is not finite.
  OperatingPoint op;
  op.reference = spec.reference;
  op.plant = s;
  AnyController c(ControllerKind::kPidAdrc);
  c.Reset(p, s);
  op.controller.resize(static_cast<std::size_t>(ControllerStateSize(ControllerKind::kPidAdrc)));
  GetControllerState(c, op.controller.data());
  EXPECT_EQ(code_of([&] { Linearize(p, ControllerKind::kPidAdrc, 0.001, op); }),
            "diverged: the linearisation is not finite at the operating point");
  // The same point with a finite step is analysed (the error is about the overflow, not the
  // speed): vx = 100 m/s gives a local approximation, not an error.
  s.vx = 100;
  spec.plant = s;
  EXPECT_EQ(code_of([&] { Analyze(p, ControllerKind::kPidAdrc, 0.001, spec, {}); }), "no error");
}

TEST(AnalysisTest, PolesReportContinuousEquivalentsAndDominantStates) {
  Params p = ZeroDrag();
  p.ladrc[0] = {30, 6, 1};
  const LinearModel lm = Model(p, ControllerKind::kLadrc, 0.001);
  const auto poles = Poles(lm);
  ASSERT_EQ(static_cast<int>(poles.size()), lm.n);
  for (const PoleInfo& pi : poles) {
    if (!pi.has_s) {
      EXPECT_LT(std::abs(pi.z), 1e-12);
      continue;
    }
    EXPECT_NEAR(std::abs(std::exp(pi.s * lm.h) - pi.z), 0, 1e-12);
    EXPECT_NEAR(pi.wn, std::abs(pi.s), 1e-12);
    EXPECT_NEAR(pi.zeta, -pi.s.real() / std::abs(pi.s), 1e-12);
    ASSERT_FALSE(pi.dominant_states.empty());
  }
  // Yaw has no outer loop: its controller poles are the discrete (s + 6)^2 split by the step
  // (the double root is defective: -5.47 and -6.98 at h = 1 ms), dominated by yaw states.
  int found = 0;
  for (const PoleInfo& pi : poles)
    if (pi.has_s && std::abs(pi.s + 6.0) < 1.5) {
      ++found;
      const std::string& d = pi.dominant_states[0];
      EXPECT_TRUE(d == "yaw" || d == "r" || d.rfind("yaw.", 0) == 0) << d;
      EXPECT_NEAR(pi.zeta, 1.0, 1e-9);  // real
    }
  EXPECT_EQ(found, 2);
  // The three pure delays (u_prev) are z = 0, without a continuous equivalent.
  int delays = 0;
  for (const PoleInfo& pi : poles)
    if (!pi.has_s) {
      ++delays;
      EXPECT_NE(pi.dominant_states[0].find("u_prev"), std::string::npos);
    }
  EXPECT_EQ(delays, 3);
  // Sorted by |z|, descending.
  for (std::size_t i = 1; i < poles.size(); ++i)
    EXPECT_GE(std::abs(poles[i - 1].z), std::abs(poles[i].z) - 1e-15);
  // Perturbations reported per state, none beyond cbrt(eps) * max(1, |x|).
  ASSERT_EQ(static_cast<int>(lm.state_step.size()), lm.n);
  for (int i = 0; i < lm.n; ++i) {
    EXPECT_GT(lm.state_step[i], 0);
    EXPECT_LE(lm.state_step[i], 6.1e-6 * std::max(1.0, std::fabs(lm.x0[i])));
  }
}

TEST(AnalysisTest, PerturbationsStayInsideTheNarrowestLinearZone) {
  Params p;
  p.adrc[1].r = 0.01;  // fhan zone r h0^2 = 1e-6
  const LinearModel lm = Model(p, ControllerKind::kPidAdrc, 0.001);
  for (double d : lm.state_step) EXPECT_LE(d, 0.05 * 1e-6 + 1e-18);
}

TEST(AnalysisTest, ControllerStateRoundTrips) {
  for (ControllerKind k : kAllControllers) {
    AnyController c(k);
    const int n = ControllerStateSize(k);
    EXPECT_EQ(static_cast<int>(ControllerStateNames(k).size()), n);
    std::vector<double> v(n), w(n);
    for (int i = 0; i < n; ++i) v[i] = 0.1 * (i + 1);
    SetControllerState(c, v.data());
    GetControllerState(c, w.data());
    EXPECT_EQ(v, w);
  }
  EXPECT_EQ(ControllerStateSize(ControllerKind::kPidAdrc), 21);
  EXPECT_EQ(ControllerStateSize(ControllerKind::kLadrc), 15);
  EXPECT_EQ(ControllerStateSize(ControllerKind::kPid), 6);
  EXPECT_EQ(ControllerStateSize(ControllerKind::kSmc), 0);
}

// L(jw) of a continuous loop on a grid, for the margin arithmetic alone.
std::vector<cd> Sampled(const std::vector<double>& w, cd (*L)(cd)) {
  std::vector<cd> v;
  for (double x : w) v.push_back(L(cd(0, x)));
  return v;
}

TEST(AnalysisTest, MarginsOfKnownLoops) {
  const std::vector<double> w = LogGrid(0.01, 1000, 400);
  {
    // 1 / (s (s + 1)): |L| = 1 at w^2 = (sqrt 5 - 1) / 2, PM = 90 - atan(wc); no phase crossing.
    LoopResult r;
    Margins(w, Sampled(w, [](cd s) { return 1.0 / (s * (s + 1.0)); }), r);
    const double wc = std::sqrt((std::sqrt(5.0) - 1) / 2);
    EXPECT_NEAR(r.crossover, wc, 2e-3 * wc);
    EXPECT_NEAR(r.phase_margin_deg, 90 - std::atan(wc) * 180 / std::numbers::pi, 0.2);
    EXPECT_TRUE(std::isnan(r.gain_margin_db));
    EXPECT_NEAR(r.L.phase_deg.front(), -90, 1);  // integrator: starts at -90, not +270
  }
  {
    // 4 / (s + 1)^3: phase -180 at w = sqrt 3 where |L| = 1/2 (GM 6.02 dB); |L| = 1 at
    // w^2 = 4^(2/3) - 1, PM = 180 - 3 atan(wc).
    LoopResult r;
    Margins(w, Sampled(w, [](cd s) { return 4.0 / ((s + 1.0) * (s + 1.0) * (s + 1.0)); }), r);
    EXPECT_NEAR(r.gain_margin_db, 20 * std::log10(2.0), 0.02);
    EXPECT_NEAR(r.phase_crossover, std::sqrt(3.0), 5e-3);
    const double wc = std::sqrt(std::pow(4.0, 2.0 / 3) - 1);
    EXPECT_NEAR(r.crossover, wc, 3e-3 * wc);
    EXPECT_NEAR(r.phase_margin_deg, 180 - 3 * std::atan(wc) * 180 / std::numbers::pi, 0.2);
    // Ms = max 1 / |1 + L|, against a dense independent evaluation.
    double ms = 0;
    for (double x = 0.01; x < 1000; x *= 1.0005) {
      const cd s(0, x);
      ms = std::max(ms, 1.0 / std::abs(1.0 + 4.0 / ((s + 1.0) * (s + 1.0) * (s + 1.0))));
    }
    EXPECT_NEAR(r.ms, ms, 0.01 * ms);
  }
  {
    // Unstable in closed loop (GM < 0): 16 / (s + 1)^3, |L| = 2 at the phase crossing.
    LoopResult r;
    Margins(w, Sampled(w, [](cd s) { return 16.0 / ((s + 1.0) * (s + 1.0) * (s + 1.0)); }), r);
    EXPECT_NEAR(r.gain_margin_low_db, -20 * std::log10(2.0), 0.02);
    EXPECT_TRUE(std::isnan(r.gain_margin_db));
    EXPECT_LT(r.phase_margin_deg, 0);
  }
}

TEST(AnalysisTest, AttitudeLoopBrokenAtThePlantInputIsTheDiscretePidTimesThePlant) {
  // Position loop off (its gains 0) so that the roll loop is the attitude loop alone. Broken at
  // U2, by hand: L(z) = (kp + ki h + ki h / (z - 1)) Gphi(z) + kd Gp(z), with RK4 exact on
  // phi'' = u: Gphi = h^2 (z + 1) / (2 (z - 1)^2), Gp = h / (z - 1).
  Params p = ZeroDrag();
  p.pid.x = p.pid.y = PidGains{0, 0, 0, 0, 0.5};
  p.att_pid[0].gains.i_limit = 100;
  const double h = 0.001, kp = 36, ki = 2, kd = 12;
  const LinearModel lm = Model(p, ControllerKind::kPid, h);
  const std::vector<double> w = LogGrid(0.01, 1000, 200);
  const LoopResult r = Loop(lm, 3, w);
  double worst_db = 0, worst_deg = 0;
  std::vector<cd> hand;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const cd z = std::polar(1.0, w[i] * h);
    const cd L =
        (kp + ki * h + ki * h / (z - 1.0)) * (h * h * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0))) +
        kd * h / (z - 1.0);
    hand.push_back(L);
    worst_db = std::max(worst_db, std::fabs(20 * std::log10(std::abs(L)) - r.L.mag_db[i]));
    double dph = std::remainder(std::arg(L) * 180 / std::numbers::pi - r.L.phase_deg[i], 360.0);
    worst_deg = std::max(worst_deg, std::fabs(dph));
  }
  EXPECT_LT(worst_db, 1e-5);
  EXPECT_LT(worst_deg, 1e-4);
  LoopResult expect;
  Margins(w, hand, expect);
  EXPECT_NEAR(r.phase_margin_deg, expect.phase_margin_deg, 1e-4);
  EXPECT_NEAR(r.crossover, expect.crossover, 1e-6 * expect.crossover);
  EXPECT_NEAR(r.ms, expect.ms, 1e-6);
  // A type-3 loop, (kp s + ki) / s^3 at low frequency: -270 + atan(kp w / ki); crossover
  // near kd = 12 rad/s; conditionally stable (a gain-reduction margin below 0 dB).
  EXPECT_NEAR(r.L.phase_deg.front(), -270 + std::atan(kp * 0.01 / ki) * 180 / std::numbers::pi,
              0.1);
  EXPECT_LT(r.gain_margin_low_db, 0);
  EXPECT_GT(r.crossover, 8);
  EXPECT_LT(r.crossover, 16);
}

// The fundamental of one column over the samples with t >= t0 (an integer number of periods
// of f): the complex amplitude Y with y ~ Im(Y e^{j w t}).
cd Fundamental(const std::vector<Sample>& samples, double f, double t0,
               double (*get)(const Sample&)) {
  cd acc = 0;
  int n = 0;
  const double w = 2 * std::numbers::pi * f;
  for (const Sample& s : samples)
    if (s.t >= t0 - 1e-9 && s.t < samples.back().t - 1e-9) {
      acc += get(s) * std::exp(cd(0, -w * s.t));
      ++n;
    }
  return cd(0, 2.0) * acc / static_cast<double>(n);
}

TEST(AnalysisTest, SineIdentificationThroughTheNonlinearSimulationMatchesTheLinearModel) {
  // A 0.01 rad/s^2 sine on the roll disturbance channel, hovering, through RunBatch; the roll
  // fundamental over whole periods against T_d->roll(e^{jwh}).
  for (ControllerKind k : {ControllerKind::kPidAdrc, ControllerKind::kLadrc}) {
    Params p;
    AnalysisOptions opt;
    opt.axes = {3};
    std::vector<double> freqs = {0.05, 0.2, 0.5, 1, 2, 5, 10};
    opt.w_min = 2 * std::numbers::pi * 0.05;
    opt.w_max = 2 * std::numbers::pi * 10;
    opt.points = 200;
    const AnalysisResult ar = Analyze(p, k, 0.001, {{0, 0, 3, 0}, {}, {}}, opt);
    ASSERT_EQ(ar.disturbance.size(), 1u);
    for (double f : freqs) {
      SimConfig cfg;
      cfg.scenario = "gusty-hover";  // hover at (0, 0, 3) from rest there
      cfg.controllers = {k};
      Simulation sim(cfg, p);
      sim.disturbances().Clear();
      DisturbanceSpec d;
      d.kind = DisturbanceKind::kSine;
      d.channel = Channel::kRoll;
      d.magnitude = 0.01;
      d.frequency = f;
      sim.disturbances().Add(d);
      const double settle = std::max(30.0, 3 / f), periods = std::max(4.0, std::ceil(2 * f));
      const auto res = RunBatch(sim, settle + periods / f);
      ASSERT_FALSE(sim.diverged());
      const cd y = Fundamental(res[0].samples, f, settle, [](const Sample& s) { return s.s.roll; });
      const cd g = y / 0.01;
      // The linear model at exactly this frequency.
      const LinearModel& lm = ar.model;
      const FrequencyResponse fr = Response(lm, 3, 3, {2 * std::numbers::pi * f});
      const double db = 20 * std::log10(std::abs(g)) - fr.mag_db[0];
      const double deg =
          std::remainder(std::arg(g) * 180 / std::numbers::pi - fr.phase_deg[0], 360.0);
      // The issue asks 1 dB and 5 degrees; measured 1e-4 dB and 3e-3 degrees (docs/analysis.md).
      EXPECT_LT(std::fabs(db), 0.05) << ControllerId(k) << " f " << f;
      EXPECT_LT(std::fabs(deg), 0.5) << ControllerId(k) << " f " << f;
    }
  }
}
}  // namespace
}  // namespace quadlab::analysis_test
