// Active disturbance rejection control building blocks (Han 2009), paper §3.1.
#pragma once

#include <cmath>
#include <limits>

namespace quadlab {

/// sgn(x): -1, 0 or +1 (fhan in the TD, and the sliding-mode switch of Eq. 16).
inline double Sign(double x) { return (x > 0) - (x < 0); }

/// Eq. 7: fal(e, alpha, delta) = e / delta^(1-alpha) for |e| <= delta, |e|^alpha sign(e)
/// beyond. Continuous at |e| = delta. delta <= 0 degenerates to |e|^alpha sign(e) (guarded: no
/// division by zero).
double Fal(double e, double alpha, double delta);

/// Fal with the linear-zone divisor delta^(1-alpha) supplied by the caller: the same value as
/// Fal(e, alpha, delta) when div == std::pow(delta, 1 - alpha) (bit for bit, except that
/// alpha = 0.5 uses sqrt, which may differ from pow in the last bit). pow is the dearest
/// operation of the ADRC step and delta^(1-alpha) depends on parameters only (FalDivisor).
double FalDiv(double e, double alpha, double delta, double div);

/// Memo of delta^(1-alpha) for the (alpha, delta) last asked for; recomputed only when a
/// parameter changes, so live parameter patches take effect on the next step.
struct FalDivisor {
  double alpha{std::numeric_limits<double>::quiet_NaN()};
  double delta{std::numeric_limits<double>::quiet_NaN()};
  double div{1};
  double Get(double a, double d) {
    if (a != alpha || d != delta) {
      alpha = a;
      delta = d;
      div = std::pow(d, 1.0 - a);
    }
    return div;
  }
};

/// Han's time-optimal synthesis function fhan(x1, x2, r, h0), branch-free discrete form (Han
/// 2009, Eq. 19). Drives x1 -> 0 with acceleration bounded by r, without overshoot.
double Fhan(double x1, double x2, double r, double h0);

/// Discrete tracking differentiator: v1 tracks v, v2 approximates dv/dt (replaces the
/// continuous sign() form of Eq. 5, which chatters).
struct TrackingDifferentiator {
  double v1{0}, v2{0};
  void Reset(double v) {
    v1 = v;
    v2 = 0;
  }
  /// One step of length h. `error` is v1 - v (passed in so the yaw loop can wrap it).
  void StepError(double error, double r, double h0, double h);
  void Step(double v, double r, double h0, double h) { StepError(v1 - v, r, h0, h); }
};

struct EsoGains {
  double beta1{30}, beta2{300}, beta3{1000};
  double alpha1{0.5}, alpha2{0.25}, delta{0.01};
  double b0{2};
};

/// Eq. 6: third-order nonlinear extended state observer for y'' = f + b0 u. z3 estimates the
/// total disturbance f. Explicit Euler with step h, as in Han's discrete ADRC.
struct ExtendedStateObserver {
  double z1{0}, z2{0}, z3{0};
  void Reset(double y) {
    z1 = y;
    z2 = 0;
    z3 = 0;
  }
  /// `error` is z1 - y (the yaw loop passes the wrapped difference); u is the input applied
  /// during the step.
  void StepError(double error, double u, const EsoGains& g, double h);
  void Step(double y, double u, const EsoGains& g, double h) { StepError(z1 - y, u, g, h); }
  /// StepError with the fal divisors delta^(1-alpha1), delta^(1-alpha2) supplied (FalDivisor).
  void StepErrorDiv(double error, double u, const EsoGains& g, double h, double div1, double div2);
};

/// Eq. 8: nonlinear state error feedback u0 = k1 fal(e1, a3, d) + k2 fal(e2, a4, d).
double Nlsef(double e1, double e2, double k1, double k2, double alpha3, double alpha4,
             double delta);
/// Nlsef with the fal divisors delta^(1-alpha3), delta^(1-alpha4) supplied (FalDivisor).
double NlsefDiv(double e1, double e2, double k1, double k2, double alpha3, double alpha4,
                double delta, double div3, double div4);

/// Linear ESO of Gao 2003 (bandwidth parameterisation): beta = (3 wo, 3 wo^2, wo^3).
struct LinearEso {
  double z1{0}, z2{0}, z3{0};
  void Reset(double y) {
    z1 = y;
    z2 = 0;
    z3 = 0;
  }
  void StepError(double error, double u, double wo, double b0, double h);
};

}  // namespace quadlab
