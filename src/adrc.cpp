#include "adrc.hpp"

#include <cmath>

namespace quadlab {

// Eq. 7.
double Fal(double e, double alpha, double delta) {
  const double ae = std::fabs(e);
  if (delta > 0 && ae <= delta) return e / std::pow(delta, 1.0 - alpha);
  return std::pow(ae, alpha) * Sign(e);
}

double FalDiv(double e, double alpha, double delta, double div) {
  const double ae = std::fabs(e);
  if (delta > 0 && ae <= delta) return e / div;
  // The two exponents of the defaults that have a cheap exact form (alpha4 = 1, alpha1 = 0.5):
  // pow(ae, 1) is ae exactly; sqrt is correctly rounded and pow(ae, 0.5) is within 0.52 ulp,
  // so the two agree but for a last-bit rounding in rare cases (tests/core/fastpath_test.cpp).
  const double p = alpha == 1.0 ? ae : alpha == 0.5 ? std::sqrt(ae) : std::pow(ae, alpha);
  return p * Sign(e);
}

// Han 2009, Eq. 19: the branch-free discrete time-optimal control function.
double Fhan(double x1, double x2, double r, double h0) {
  const double d = r * h0 * h0;
  const double a0 = h0 * x2;
  const double y = x1 + a0;
  const double a1 = std::sqrt(d * (d + 8.0 * std::fabs(y)));
  const double a2 = a0 + Sign(y) * (a1 - d) / 2.0;
  const double sy = (Sign(y + d) - Sign(y - d)) / 2.0;
  const double a = (a0 + y - a2) * sy + a2;
  const double sa = (Sign(a + d) - Sign(a - d)) / 2.0;
  return -r * (a / d - Sign(a)) * sa - r * Sign(a);
}

void TrackingDifferentiator::StepError(double error, double r, double h0, double h) {
  const double fh = Fhan(error, v2, r, h0);
  v1 += h * v2;
  v2 += h * fh;
}

// Eq. 6, explicit Euler.
void ExtendedStateObserver::StepError(double e, double u, const EsoGains& g, double h) {
  const double fe = Fal(e, g.alpha1, g.delta);
  const double fe1 = Fal(e, g.alpha2, g.delta);
  const double z1n = z1 + h * (z2 - g.beta1 * e);
  const double z2n = z2 + h * (z3 - g.beta2 * fe + g.b0 * u);
  const double z3n = z3 + h * (-g.beta3 * fe1);
  z1 = z1n;
  z2 = z2n;
  z3 = z3n;
}

void ExtendedStateObserver::StepErrorDiv(double e, double u, const EsoGains& g, double h,
                                         double div1, double div2) {
  const double fe = FalDiv(e, g.alpha1, g.delta, div1);
  const double fe1 = FalDiv(e, g.alpha2, g.delta, div2);
  const double z1n = z1 + h * (z2 - g.beta1 * e);
  const double z2n = z2 + h * (z3 - g.beta2 * fe + g.b0 * u);
  const double z3n = z3 + h * (-g.beta3 * fe1);
  z1 = z1n;
  z2 = z2n;
  z3 = z3n;
}

// Eq. 8 (first three lines).
double Nlsef(double e1, double e2, double k1, double k2, double alpha3, double alpha4,
             double delta) {
  return k1 * Fal(e1, alpha3, delta) + k2 * Fal(e2, alpha4, delta);
}

double NlsefDiv(double e1, double e2, double k1, double k2, double alpha3, double alpha4,
                double delta, double div3, double div4) {
  return k1 * FalDiv(e1, alpha3, delta, div3) + k2 * FalDiv(e2, alpha4, delta, div4);
}

void LinearEso::StepError(double e, double u, double wo, double b0, double h) {
  const double b1 = 3 * wo, b2 = 3 * wo * wo, b3 = wo * wo * wo;
  const double z1n = z1 + h * (z2 - b1 * e);
  const double z2n = z2 + h * (z3 - b2 * e + b0 * u);
  const double z3n = z3 + h * (-b3 * e);
  z1 = z1n;
  z2 = z2n;
  z3 = z3n;
}

}  // namespace quadlab
