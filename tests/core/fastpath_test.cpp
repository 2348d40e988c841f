// The speed-ups of the hot paths (docs/performance.md) keep the reference functions' values:
// each fast path is compared with the plain one it replaces.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "adrc.hpp"

// quadlab::fastpath_test: a unity build puts several test files in one translation unit.
namespace quadlab::fastpath_test {
namespace {

// Errors spanning the linear zone and far beyond, both signs, and exact zeros.
std::vector<double> Errors() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lg(-6, 1), u01(0, 1);
  std::vector<double> v{0.0, -0.0, 0.01, -0.01, 1.0, -1.0};
  for (int i = 0; i < 20000; ++i) v.push_back((u01(rng) < 0.5 ? -1 : 1) * std::pow(10, lg(rng)));
  return v;
}

TEST(FastPath, FalDivMatchesFalBitForBit) {
  for (double alpha : {0.25, 0.5, 0.75, 1.0, 1.25, 1.5})
    for (double delta : {0.0, 0.001, 0.01, 0.2}) {
      FalDivisor memo;
      for (double e : Errors()) {
        const double fast = FalDiv(e, alpha, delta, memo.Get(alpha, delta));
        const double ref = Fal(e, alpha, delta);
        if (alpha == 0.5)  // sqrt instead of pow: at most one last-bit rounding apart
          ASSERT_LE(std::fabs(fast - ref), std::fabs(std::nextafter(ref, 2 * ref) - ref))
              << "e=" << e << " delta=" << delta;
        else
          ASSERT_EQ(fast, ref) << "e=" << e << " alpha=" << alpha << " delta=" << delta;
      }
    }
}

TEST(FastPath, FalDivisorFollowsParameterChanges) {
  FalDivisor memo;
  EXPECT_EQ(memo.Get(0.5, 0.01), std::pow(0.01, 0.5));
  EXPECT_EQ(memo.Get(0.25, 0.01), std::pow(0.01, 0.75));
  EXPECT_EQ(memo.Get(0.25, 0.04), std::pow(0.04, 0.75));
}

TEST(FastPath, EsoAndNlsefWithDivisorsMatchPlain) {
  const EsoGains g{};
  ExtendedStateObserver a, b;
  a.Reset(0.1);
  b.Reset(0.1);
  FalDivisor d1, d2, d3, d4;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 0.05);
  for (int k = 0; k < 5000; ++k) {
    const double y = n(rng), u = n(rng) * 10;
    a.StepError(a.z1 - y, u, g, 0.001);
    b.StepErrorDiv(b.z1 - y, u, g, 0.001, d1.Get(g.alpha1, g.delta), d2.Get(g.alpha2, g.delta));
    // alpha1 = 0.5 goes through sqrt: last-bit differences, no drift.
    ASSERT_NEAR(a.z1, b.z1, 1e-12);
    ASSERT_NEAR(a.z2, b.z2, 1e-9);
    ASSERT_NEAR(a.z3, b.z3, 1e-9);
    const double e1 = n(rng), e2 = n(rng);
    ASSERT_EQ(
        NlsefDiv(e1, e2, 6, 8, 0.75, 1.0, g.delta, d3.Get(0.75, g.delta), d4.Get(1.0, g.delta)),
        Nlsef(e1, e2, 6, 8, 0.75, 1.0, g.delta));
  }
}

}  // namespace
}  // namespace quadlab::fastpath_test
