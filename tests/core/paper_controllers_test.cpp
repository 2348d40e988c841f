// Claims that only the paper's controllers make true: the SMC is a sliding-mode controller (its
// sliding variables reach the boundary layer and stay there, its switching term matters, its
// boundary layer smooths the input), the comparison of §4.1 flips at smc.lambda between 0.55
// and 0.6 (docs/paper-reproduction.md), the ESO's z3 compensates (not only estimates) the §4.2
// disturbance, and the optional rotor limits and the printed Eq. 8 fly in closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "sim.hpp"
#include "test_support.hpp"

// quadlab::paper_controllers_test: a unity build puts several test files in one translation unit.
namespace quadlab::paper_controllers_test {
namespace {

using test::kDeg;

using Patch = std::vector<std::pair<std::string, double>>;

Simulation Make(const char* scenario, std::vector<ControllerKind> ks, const Patch& patch) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = std::move(ks);
  Simulation sim(cfg);
  const auto errors = sim.Patch(patch);
  EXPECT_TRUE(errors.empty()) << errors[0].message;
  sim.Reset();
  return sim;
}

/// Every physics step of one SMC vehicle: its sliding variables and inputs.
struct SmcTrace {
  std::vector<double> t, sx, sy, sz, syaw, u2, u3, u4;
};

SmcTrace FlySmc(const char* scenario, const Patch& patch, double duration = 20) {
  Simulation sim = Make(scenario, {ControllerKind::kSmc}, patch);
  SmcTrace tr;
  const auto steps = static_cast<int>(std::lround(duration / sim.dt()));
  for (int k = 0; k < steps; ++k) {
    sim.Step();
    const ControllerOutput& o = sim.vehicles()[0].out;
    tr.t.push_back(sim.time());
    tr.sx.push_back(o.s_x);
    tr.sy.push_back(o.s_y);
    tr.sz.push_back(o.s_z);
    tr.syaw.push_back(o.s_yaw);
    tr.u2.push_back(o.u.u2);
    tr.u3.push_back(o.u.u3);
    tr.u4.push_back(o.u.u4);
  }
  EXPECT_FALSE(sim.diverged()) << sim.divergence_reason();
  return tr;
}

/// The first time from which |s| stays <= band to the end (NaN if it never settles there).
double EntersAndStays(const std::vector<double>& t, const std::vector<double>& s, double band) {
  double since = t.empty() ? NAN : t.front();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!(std::fabs(s[i]) <= band)) since = i + 1 < t.size() ? t[i + 1] : NAN;
  }
  return since;
}

double TotalVariation(const std::vector<double>& u) {
  double tv = 0;
  for (std::size_t i = 1; i < u.size(); ++i) tv += std::fabs(u[i] - u[i - 1]);
  return tv;
}

// ---------------------------------------------------------------- the SMC is an SMC

// With a boundary layer of width w the SMC's four sliding variables reach |S| <= w and stay
// inside for the rest of the flight (measured, paper 4.1, w = 0.05: S_yaw from 0.95 s, S_x, S_y
// from 4.3-4.5 s, S_z from 5.0 s), and sat(S/w) smooths the input: the total variation of U2, U3
// is 3.2 and 8.4 rad/s^2 against 1.8e4 and 1.4e4 with sgn. A controller without sliding
// variables (NaN) or without the boundary layer fails.
TEST(PaperSmc, SlidingVariablesReachTheBoundaryLayerAndStay) {
  const double w = 0.05;
  const SmcTrace bl = FlySmc("paper-4.1", {{"smc.boundary", w}});
  const std::pair<const char*, const std::vector<double>*> s[] = {
      {"S_x", &bl.sx}, {"S_y", &bl.sy}, {"S_z", &bl.sz}, {"S_yaw", &bl.syaw}};
  for (const auto& [name, v] : s) {
    const double since = EntersAndStays(bl.t, *v, w);
    EXPECT_LT(since, 8.0) << name << " is not inside |S| <= " << w << " from 8 s on";
  }
  const SmcTrace sgn = FlySmc("paper-4.1", {});
  EXPECT_LT(TotalVariation(bl.u2), 0.01 * TotalVariation(sgn.u2));
  EXPECT_LT(TotalVariation(bl.u3), 0.01 * TotalVariation(sgn.u3));
  EXPECT_LT(TotalVariation(bl.u4), 0.01 * TotalVariation(sgn.u4));
}

// The switching term M sgn(S) drives the under-actuated surfaces in finite time: with the
// paper's M = 10, S_x and S_y stay within 0.1 from 7.5 and 7.3 s; with M = 0 (only lambda S,
// an exponential approach) from 14.9 and 14.7 s. With sgn the sliding variables then stay near
// zero (|S_x|, |S_y| <= 0.1 to the end).
TEST(PaperSmc, SwitchingTermDrivesTheSlidingVariablesToZero) {
  const SmcTrace with = FlySmc("paper-4.1", {});
  const SmcTrace without = FlySmc("paper-4.1", {{"smc.M", 0}});
  for (const auto& [name, a, b] :
       {std::tuple{"S_x", &with.sx, &without.sx}, std::tuple{"S_y", &with.sy, &without.sy}}) {
    const double t_with = EntersAndStays(with.t, *a, 0.1);
    const double t_without = EntersAndStays(without.t, *b, 0.1);
    EXPECT_LT(t_with, 9.0) << name;
    EXPECT_GT(t_without, t_with + 4.0) << name << ": M sgn(S) makes no difference";
  }
  // Altitude and yaw have their own switching gains eps1, eps4: sgn keeps them at zero.
  EXPECT_LT(EntersAndStays(with.t, with.sz, 0.01), 6.0);
  EXPECT_LT(EntersAndStays(with.t, with.syaw, 0.01), 2.0);
}

// docs/paper-reproduction.md: "PID/ADRC settles faster laterally" holds for smc.lambda up to
// about 0.55. x settling time (2 % band), paper 4.1: PID/ADRC 6.272 s; SMC 6.377 s at
// lambda = 0.55 and 6.199 s at 0.6. The test pins the flip, so a change to either controller
// that moves it shows up here (and the doc must be updated).
TEST(PaperSmc, ComparisonFlipsBetweenLambda055And06) {
  auto settle_x = [](double lambda) {
    Simulation sim = Make("paper-4.1", {ControllerKind::kPidAdrc, ControllerKind::kSmc},
                          {{"smc.lambda", lambda}});
    const auto r = RunBatch(sim, 20);
    return std::pair{r[0].metrics[0].settling_time, r[1].metrics[0].settling_time};
  };
  const auto [adrc55, smc55] = settle_x(0.55);
  const auto [adrc60, smc60] = settle_x(0.6);
  EXPECT_NEAR(adrc55, 6.272, 0.01);
  EXPECT_EQ(adrc55, adrc60);  // the SMC's gain cannot change the other vehicle
  EXPECT_LT(adrc55, smc55) << "lambda 0.55: PID/ADRC must settle first";
  EXPECT_GT(adrc60, smc60) << "lambda 0.6: the SMC settles first";
}

// ---------------------------------------------------------------- the ESO compensates

// Paper 4.2: the unit step on the attitude channels at t = 10 s is rejected because the law
// subtracts z3. With z3 held at zero (beta3 = 0 on every axis: the law without z3) the NLSEF
// alone leaves a large offset. Measured mean |attitude error| over 10-20 s: 0.10-0.13 deg with
// z3, 13.7-13.9 deg without.
TEST(PaperEso, CompensationByZ3RejectsTheStep) {
  auto mean_error = [](const Patch& p) {
    Simulation sim = Make("paper-4.2", {ControllerKind::kPidAdrc}, p);
    const auto r = RunBatch(sim, 20);
    std::array<double, 3> m{};
    const char* axes[] = {"roll", "pitch", "yaw"};
    for (int a = 0; a < 3; ++a) {
      const auto y = test::Window(r[0].samples, axes[a], 10, 20);
      const auto ref = test::Window(r[0].samples, std::string(axes[a]) + "_ref", 10, 20);
      std::vector<double> e;
      for (std::size_t i = 0; i < y.size(); ++i) e.push_back(std::fabs(WrapPi(y[i] - ref[i])));
      m[a] = test::Mean(e);
    }
    return m;
  };
  const auto with = mean_error({});
  const auto without =
      mean_error({{"adrc.roll.beta3", 0}, {"adrc.pitch.beta3", 0}, {"adrc.yaw.beta3", 0}});
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(with[a], 0.3 * kDeg) << a;
    EXPECT_GT(without[a], 5 * kDeg) << a;
    EXPECT_LT(with[a], 0.1 * without[a]) << a;
  }
}

// ---------------------------------------------------------------- options in closed loop

// plant.rotor_limits = 1 (docs/model.md §1): the yaw authority is 0.6 rad/s^2, so the 45 deg
// turn of paper 4.1 saturates U4. The ESOs are fed the input the rotors gave (not the command),
// so z3 keeps tracking the true total disturbance and both ADRC vehicles reach the hover
// point; fed the command, z3 absorbs the saturation and both flip (measured: diverged at
// 8.2 s). Measured with the limits: final error 0.04 m (pid-adrc, ladrc), mean |z3 - f| after
// 0.5 s at most 0.11 rad/s^2 (pid-adrc) and 0.001 (ladrc).
TEST(ClosedLoopOptions, RotorLimitsSaturateYetTheAdrcVehiclesArrive) {
  Simulation sim = Make("paper-4.1", {ControllerKind::kPidAdrc, ControllerKind::kLadrc},
                        {{"plant.rotor_limits", 1}});
  double u4_max = 0;
  std::vector<std::vector<Sample>> samples(2);
  for (int k = 0; k < 20000 && !sim.diverged(); ++k) {
    if (sim.Step())
      for (std::size_t i = 0; i < 2; ++i) samples[i].push_back(sim.MakeSample(i));
    for (const Vehicle& v : sim.vehicles()) u4_max = std::max(u4_max, std::fabs(v.out.u.u4));
  }
  ASSERT_FALSE(sim.diverged()) << sim.divergence_reason();
  EXPECT_NEAR(u4_max, 0.6, 1e-9);  // saturated at the yaw authority c (F1 + F3) / I3
  for (std::size_t i = 0; i < 2; ++i) {
    const State& s = sim.vehicles()[i].state;
    EXPECT_LT(std::hypot(s.x - 4, s.y - 3, s.z - 6), 0.1) << i;
    EXPECT_NEAR(WrapPi(s.yaw - 45 * kDeg), 0, 0.5 * kDeg) << i;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> d;
      for (const Sample& x : samples[i])
        if (x.t > 0.5) d.push_back(std::fabs(x.axis[a].eso_z3 - x.f_true[a]));
      EXPECT_LT(test::Mean(d), 0.3) << "vehicle " << i << " axis " << a;
    }
  }
}

// adrc.printed_law = 1 (Eq. 8 as printed, u = u0 - z3/b0) flies paper 4.1 too, with the loop
// gain doubled (docs/model.md §3): x settles in 6.29 s instead of 6.27 s and the yaw overshoot
// drops from 9.9 % to 4.4 %.
TEST(ClosedLoopOptions, PrintedLawFliesPaper41WithLessYawOvershoot) {
  auto fly = [](double printed) {
    Simulation sim = Make("paper-4.1", {ControllerKind::kPidAdrc}, {{"adrc.printed_law", printed}});
    auto r = RunBatch(sim, 20);
    EXPECT_FALSE(sim.diverged()) << sim.divergence_reason();
    return r[0];
  };
  const SeriesResult han = fly(0), printed = fly(1);
  const State& s = printed.samples.back().s;
  EXPECT_NEAR(s.x, 4, 0.05);
  EXPECT_NEAR(s.y, 3, 0.05);
  EXPECT_NEAR(s.z, 6, 0.05);
  EXPECT_NEAR(WrapPi(s.yaw - 45 * kDeg), 0, 0.5 * kDeg);
  EXPECT_NEAR(printed.metrics[0].settling_time, 6.29, 0.05);
  EXPECT_NEAR(han.metrics[5].overshoot, 9.9, 0.5);
  EXPECT_NEAR(printed.metrics[5].overshoot, 4.4, 0.5);
}

}  // namespace
}  // namespace quadlab::paper_controllers_test
