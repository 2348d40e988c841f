// Disturbance signals (DESIGN.md §4): shapes, seeded noise and Dryden turbulence, validation.
#include "disturbances.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

// quadlab::disturbances_test: a unity build puts several test files in one translation unit.
namespace quadlab::disturbances_test {
namespace {

constexpr double kH = 0.001;

DisturbanceSpec Spec(DisturbanceKind kind, Channel ch, double magnitude, double start = 0,
                     double duration = kForever) {
  DisturbanceSpec s;
  s.kind = kind;
  s.channel = ch;
  s.magnitude = magnitude;
  s.start = start;
  s.duration = duration;
  return s;
}

// Values of one channel for steps k = 0 .. n-1.
std::vector<double> Series(DisturbanceSet& set, Channel ch, int n, double h = kH) {
  std::vector<double> v;
  v.reserve(n);
  for (int k = 0; k < n; ++k) v.push_back(At(set.Evaluate(k, h), ch));
  return v;
}

TEST(DisturbanceTest, StepHasValueAndDuration) {
  // Step of 2.5 from t = 0.5 s for 0.25 s: exactly the 250 physics steps k = 500 .. 749 carry
  // it, on its own channel only.
  DisturbanceSet set;
  set.Add(Spec(DisturbanceKind::kStep, Channel::kPitch, 2.5, 0.5, 0.25));
  int active = 0;
  for (int k = 0; k < 1500; ++k) {
    const Disturbance d = set.Evaluate(k, kH);
    const bool on = k >= 500 && k < 750;
    EXPECT_EQ(d.pitch, on ? 2.5 : 0.0) << "k " << k;
    EXPECT_EQ(d.roll, 0.0);
    EXPECT_EQ(d.x, 0.0);
    active += d.pitch != 0;
  }
  EXPECT_EQ(active, 250);
}

TEST(DisturbanceTest, ImpulseGivesVelocityChangeOfMagnitude) {
  // The impulse is magnitude / h in the one step containing `start`: it integrates to a
  // velocity change of exactly `magnitude`, checked on the sum and through the plant (no drag,
  // hover thrust: only p changes). 1e-12: rounding of magnitude / h * h.
  DisturbanceSet set;
  set.Add(Spec(DisturbanceKind::kImpulse, Channel::kRoll, 0.7, 0.3));
  PlantParams pp;
  pp.K5 = 0;
  State s;
  double sum = 0;
  int nonzero = 0;
  for (int k = 0; k < 1000; ++k) {
    const Disturbance d = set.Evaluate(k, kH);
    sum += d.roll * kH;
    nonzero += d.roll != 0;
    s = Rk4Step(pp, s, {pp.g, 0, 0, 0}, d, kH);
  }
  EXPECT_EQ(nonzero, 1);
  EXPECT_NEAR(sum, 0.7, 1e-12);
  EXPECT_NEAR(s.p, 0.7, 1e-12);
  EXPECT_TRUE(set.OnsetInStep(300, kH));
  EXPECT_FALSE(set.OnsetInStep(301, kH));
}

TEST(DisturbanceTest, GustIsOneMinusCosinePeakingAtMidDuration) {
  // magnitude/2 (1 - cos(2 pi (t - start)/T)): 0 at the start, the full magnitude at
  // start + T/2, symmetric about it, 0 again after T. Formula values to 1e-12.
  const double mag = 3.0, start = 1.0, T = 2.0;
  DisturbanceSet set;
  set.Add(Spec(DisturbanceKind::kGust, Channel::kX, mag, start, T));
  const std::vector<double> v = Series(set, Channel::kX, 4000);
  int argmax = 0;
  for (int k = 0; k < 4000; ++k) {
    if (v[k] > v[argmax]) argmax = k;
    const double since = k * kH - start;
    const double expect = (since >= -1e-9 && since < T - 1e-9)
                              ? 0.5 * mag * (1 - std::cos(2 * std::numbers::pi * since / T))
                              : 0.0;
    EXPECT_NEAR(v[k], expect, 1e-12) << "k " << k;
  }
  EXPECT_NEAR(argmax * kH, start + T / 2, kH);
  EXPECT_NEAR(v[argmax], mag, 1e-12);
  EXPECT_NEAR(v[1500], v[2500], 1e-12);  // symmetric about the peak at k = 2000
}

TEST(DisturbanceTest, SineHasAmplitudeAndFrequency) {
  DisturbanceSpec s = Spec(DisturbanceKind::kSine, Channel::kYaw, 0.4, 0.2);
  s.frequency = 2.0;
  DisturbanceSet set;
  set.Add(s);
  const std::vector<double> v = Series(set, Channel::kYaw, 3000);
  for (int k = 0; k < 3000; ++k) {
    const double since = k * kH - 0.2;
    const double expect = since >= -1e-9 ? 0.4 * std::sin(2 * std::numbers::pi * 2.0 * since) : 0;
    EXPECT_NEAR(v[k], expect, 1e-12) << "k " << k;
  }
}

struct Stats {
  double mean, stddev, lag1;  // lag1: autocorrelation at one sample
};

Stats SampleStats(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= v.size();
  double var = 0, cov = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    var += (v[i] - m) * (v[i] - m);
    if (i > 0) cov += (v[i] - m) * (v[i - 1] - m);
  }
  return {m, std::sqrt(var / v.size()), cov / var};
}

TEST(DisturbanceTest, NoiseHasStandardDeviationMagnitude) {
  // One new Gaussian sample per sample_time; evaluated at h = sample_time, N = 40000
  // independent samples. Standard errors: mean sigma / sqrt(N) = 0.005 sigma, standard
  // deviation ~ sigma / sqrt(2N) = 0.0035 sigma, lag-1 correlation 1 / sqrt(N) = 0.005.
  // Tolerances are 4 standard errors (a false failure ~1 in 10^4 seeds).
  const double sigma = 0.3, ts = 0.01;
  const int n = 40000;
  DisturbanceSpec s = Spec(DisturbanceKind::kNoise, Channel::kZ, sigma);
  s.sample_time = ts;
  DisturbanceSet set(7);
  set.Add(s);
  const Stats st = SampleStats(Series(set, Channel::kZ, n, ts));
  EXPECT_NEAR(st.mean, 0, 4 * sigma / std::sqrt(n));
  EXPECT_NEAR(st.stddev, sigma, 4 * sigma / std::sqrt(2.0 * n));
  EXPECT_NEAR(st.lag1, 0, 4 / std::sqrt(n));
}

TEST(DisturbanceTest, NoiseIsHeldForItsSampleTime) {
  // sample_time 10 ms at 1 ms steps: the value changes only every 10 steps.
  DisturbanceSpec s = Spec(DisturbanceKind::kNoise, Channel::kRoll, 1.0);
  s.sample_time = 0.01;
  DisturbanceSet set;
  set.Add(s);
  const std::vector<double> v = Series(set, Channel::kRoll, 1000);
  int changes = 0;
  for (int k = 1; k < 1000; ++k) {
    if (k % 10 != 0)
      EXPECT_EQ(v[k], v[k - 1]) << "k " << k;
    else
      changes += v[k] != v[k - 1];
  }
  EXPECT_EQ(changes, 99);  // a continuous Gaussian never repeats a value
}

TEST(DisturbanceTest, NoiseIsSeedDeterministic) {
  DisturbanceSpec s = Spec(DisturbanceKind::kNoise, Channel::kRoll, 1.0);
  auto run = [&](std::uint64_t seed) {
    DisturbanceSet set(seed);
    set.Add(s);
    return Series(set, Channel::kRoll, 500);
  };
  EXPECT_EQ(run(42), run(42));  // bit-identical
  EXPECT_NE(run(42), run(43));
  // Two noise sources in one set are independent streams, not copies of each other.
  DisturbanceSet set(42);
  set.Add(s);
  DisturbanceSpec s2 = s;
  s2.channel = Channel::kPitch;
  set.Add(s2);
  int same = 0;
  for (int k = 0; k < 500; ++k) {
    const Disturbance d = set.Evaluate(k, kH);
    same += d.roll == d.pitch;
  }
  EXPECT_EQ(same, 0);
  EXPECT_EQ(GaussianAt(1, 2, 3), GaussianAt(1, 2, 3));
}

TEST(DisturbanceTest, DrydenHasRmsMagnitudeAndIsCorrelated) {
  // First-order Dryden: x+ = phi x + sigma sqrt(1 - phi^2) n, phi = exp(-Ts / tau). Stationary
  // rms sigma and lag-1 autocorrelation phi. With tau = 0.1 s, Ts = 0.01 s (phi = 0.905) over
  // N = 60000 samples, the variance estimate has relative standard error
  // sqrt(2 (1 + phi^2) / ((1 - phi^2) N)) = 0.018, i.e. 0.9 % on the rms: tolerance 4 %. The
  // lag-1 estimate's standard error is ~ sqrt((1 - phi^2) / N) ~ 0.002: tolerance 0.01.
  const double sigma = 0.5, tau = 0.1, ts = 0.01;
  DisturbanceSpec s = Spec(DisturbanceKind::kDryden, Channel::kY, sigma);
  s.tau = tau;
  s.sample_time = ts;
  DisturbanceSet set(3);
  set.Add(s);
  const std::vector<double> v = Series(set, Channel::kY, 60000, ts);
  const Stats st = SampleStats(v);
  double rms = 0;
  for (double x : v) rms += x * x;
  rms = std::sqrt(rms / v.size());
  EXPECT_NEAR(rms, sigma, 0.04 * sigma);
  EXPECT_NEAR(st.lag1, std::exp(-ts / tau), 0.01);
  // Evaluated at a finer physics step it is the same sequence, held over each sample_time.
  DisturbanceSet fine(3);
  fine.Add(s);
  for (int k = 0; k < 2000; ++k)
    EXPECT_EQ(At(fine.Evaluate(k, kH), Channel::kY), v[k / 10]) << "k " << k;
}

TEST(DisturbanceTest, SeveralAtOnceAddUp) {
  DisturbanceSpec sine = Spec(DisturbanceKind::kSine, Channel::kRoll, 0.5, 0.1);
  sine.frequency = 3;
  const std::vector<DisturbanceSpec> specs = {
      Spec(DisturbanceKind::kStep, Channel::kRoll, 1.0, 0.2), sine,
      Spec(DisturbanceKind::kGust, Channel::kRoll, 2.0, 0.3, 0.4),
      Spec(DisturbanceKind::kStep, Channel::kX, -0.3, 0.0)};
  DisturbanceSet all(5);
  for (const auto& s : specs) all.Add(s);
  std::vector<DisturbanceSet> single;
  for (const auto& s : specs) {
    single.emplace_back(5);
    single.back().Add(s);
  }
  for (int k = 0; k < 1000; ++k) {
    const Disturbance d = all.Evaluate(k, kH);
    double roll = 0, x = 0;
    for (auto& s : single) {
      const Disturbance di = s.Evaluate(k, kH);
      roll += di.roll;
      x += di.x;
    }
    EXPECT_NEAR(d.roll, roll, 1e-12) << "k " << k;
    EXPECT_NEAR(d.x, x, 1e-12) << "k " << k;
    EXPECT_EQ(d.pitch, 0);
  }
}

TEST(DisturbanceTest, RemoveAndResetTo) {
  DisturbanceSet set;
  const auto a = set.Add(Spec(DisturbanceKind::kStep, Channel::kRoll, 1.0));
  const auto b = set.Add(Spec(DisturbanceKind::kStep, Channel::kRoll, 2.0));
  EXPECT_NE(a, b);
  EXPECT_NEAR(set.Evaluate(0, kH).roll, 3.0, 1e-15);
  EXPECT_TRUE(set.Remove(a));
  EXPECT_FALSE(set.Remove(a));
  EXPECT_NEAR(set.Evaluate(0, kH).roll, 2.0, 1e-15);
  set.ResetTo({Spec(DisturbanceKind::kStep, Channel::kYaw, 0.5)});
  ASSERT_EQ(set.items().size(), 1u);
  EXPECT_EQ(set.items()[0].id, 1u);  // ids restart
  const Disturbance d = set.Evaluate(0, kH);
  EXPECT_EQ(d.roll, 0);
  EXPECT_EQ(d.yaw, 0.5);
}

TEST(DisturbanceTest, OnsetOnlyForDeterministicKinds) {
  DisturbanceSet set;
  set.Add(Spec(DisturbanceKind::kNoise, Channel::kRoll, 1.0, 0.5));
  EXPECT_FALSE(set.OnsetInStep(500, kH));
  set.Add(Spec(DisturbanceKind::kStep, Channel::kRoll, 1.0, 0.5));
  EXPECT_TRUE(set.OnsetInStep(500, kH));
  EXPECT_FALSE(set.OnsetInStep(499, kH));
}

TEST(DisturbanceValidationTest, RejectsBadSpecsNamingTheField) {
  struct Case {
    DisturbanceSpec spec;
    const char* field;
  };
  auto with = [](DisturbanceKind k, auto mutate) {
    DisturbanceSpec s = Spec(k, Channel::kRoll, 1.0, 0, 1.0);
    mutate(s);
    return s;
  };
  const Case cases[] = {
      {with(DisturbanceKind::kStep, [](auto& s) { s.magnitude = NAN; }), "magnitude"},
      {with(DisturbanceKind::kStep, [](auto& s) { s.magnitude = 1e6; }), "magnitude"},
      {with(DisturbanceKind::kNoise, [](auto& s) { s.magnitude = -0.1; }), "magnitude"},
      {with(DisturbanceKind::kStep, [](auto& s) { s.start = -1; }), "start"},
      {with(DisturbanceKind::kStep, [](auto& s) { s.start = INFINITY; }), "start"},
      {with(DisturbanceKind::kStep, [](auto& s) { s.duration = 0; }), "duration"},
      {with(DisturbanceKind::kStep, [](auto& s) { s.duration = NAN; }), "duration"},
      {with(DisturbanceKind::kGust, [](auto& s) { s.duration = kForever; }), "duration"},
      {with(DisturbanceKind::kSine, [](auto& s) { s.frequency = 1000; }), "frequency"},
      {with(DisturbanceKind::kSine, [](auto& s) { s.frequency = -1; }), "frequency"},
      {with(DisturbanceKind::kNoise, [](auto& s) { s.sample_time = 0; }), "sample_time"},
      {with(DisturbanceKind::kDryden, [](auto& s) { s.tau = 0; }), "tau"},
      {with(DisturbanceKind::kDryden, [](auto& s) { s.tau = NAN; }), "tau"},
  };
  for (const Case& c : cases) {
    std::string field;
    const std::string msg = ValidateDisturbance(c.spec, &field);
    EXPECT_FALSE(msg.empty()) << c.field;
    EXPECT_EQ(field, c.field) << msg;
  }
}

TEST(DisturbanceValidationTest, AcceptsValidSpecs) {
  for (int k = 0; k < 6; ++k) {
    DisturbanceSpec s = Spec(static_cast<DisturbanceKind>(k), Channel::kZ, 0.5, 2.0, 1.5);
    std::string field = "untouched";
    EXPECT_EQ(ValidateDisturbance(s, &field), "") << DisturbanceKindId(s.kind);
    EXPECT_EQ(field, "untouched");
  }
  // A step until cleared (infinite duration) and a negative step are fine.
  EXPECT_EQ(ValidateDisturbance(Spec(DisturbanceKind::kStep, Channel::kX, -2.0)), "");
}

TEST(DisturbanceIdTest, KindsAndChannelsRoundTrip) {
  for (int k = 0; k < 6; ++k) {
    const auto kind = static_cast<DisturbanceKind>(k);
    EXPECT_EQ(ParseDisturbanceKind(DisturbanceKindId(kind)), kind);
    const auto ch = static_cast<Channel>(k);
    EXPECT_EQ(ParseChannel(ChannelId(ch)), ch);
  }
  EXPECT_EQ(DisturbanceKindId(DisturbanceKind::kDryden), "dryden");
  EXPECT_EQ(ChannelId(Channel::kPitch), "pitch");
  EXPECT_FALSE(ParseDisturbanceKind("ramp").has_value());
  EXPECT_FALSE(ParseChannel("w").has_value());
}

}  // namespace
}  // namespace quadlab::disturbances_test
