// The C baseline (bench/baseline_c.c) and the C++ pid-adrc controller fly the same paper-4.1
// trajectory, so that the step benchmarks compare the same work.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "baseline_c.h"
#include "baseline_c_params.hpp"
#include "sim.hpp"

// baseline_equivalence_test: a unity build puts several test files in one translation unit.
namespace baseline_equivalence_test {
namespace {

using quadlab::ControllerKind;

double MaxAbsDiff(const quadlab::State& s, const double* x) {
  const double c[12] = {s.x, s.y, s.z, s.vx, s.vy, s.vz, s.roll, s.pitch, s.yaw, s.p, s.q, s.r};
  double m = 0;
  for (int j = 0; j < 12; ++j) m = std::max(m, std::fabs(c[j] - x[j]));
  return m;
}

TEST(BaselineEquivalence, Paper41TrajectoryMatchesSimulation) {
  quadlab::SimConfig cfg;
  cfg.scenario = "paper-4.1";
  cfg.controllers = {ControllerKind::kPidAdrc};
  quadlab::Simulation sim(cfg);
  const qlc_params p = BaselineParamsFrom(sim.params(), sim.CurrentReference(), sim.dt());
  qlc_vehicle v;
  qlc_reset(&v);
  ASSERT_DOUBLE_EQ(p.h, sim.dt());

  double worst_state = 0, worst_u = 0;
  const int steps = 20000;  // 20 s
  for (int k = 0; k < steps; ++k) {
    sim.Step();
    qlc_step(&p, &v);
    const auto& veh = sim.vehicles()[0];
    worst_state = std::max(worst_state, MaxAbsDiff(veh.state, v.x));
    const double u[4] = {veh.out.u.u1, veh.out.u.u2, veh.out.u.u3, veh.out.u.u4};
    for (int j = 0; j < 4; ++j) worst_u = std::max(worst_u, std::fabs(u[j] - v.u[j]));
    ASSERT_LT(worst_state, 1e-9) << "state differs at step " << k;
  }
  EXPECT_LT(worst_u, 1e-8);
  // And it really flew the scenario: at [4, 3, 6], yaw 45 deg.
  EXPECT_NEAR(v.x[0], 4, 0.05);
  EXPECT_NEAR(v.x[1], 3, 0.05);
  EXPECT_NEAR(v.x[2], 6, 0.05);
  EXPECT_NEAR(v.x[8], 45 * M_PI / 180, 0.01);
  RecordProperty("max_state_diff", std::to_string(worst_state));
  std::printf("max |state diff| = %.3g, max |u diff| = %.3g over %d steps\n", worst_state, worst_u,
              steps);
}

// The same with the bare C++ step the benchmark times (controller + limits + RK4).
TEST(BaselineEquivalence, Paper41TrajectoryMatchesBareStep) {
  quadlab::Params params;
  quadlab::AnyController c(ControllerKind::kPidAdrc);
  quadlab::State s{};
  c.Reset(params, s);
  const quadlab::Reference ref{4, 3, 6, 45 * M_PI / 180};
  const quadlab::Disturbance d{};
  const qlc_params p = BaselineParamsFrom(params, ref, 0.001);
  qlc_vehicle v;
  qlc_reset(&v);
  double worst = 0;
  for (int k = 0; k < 20000; ++k) {
    quadlab::Input u = c.Update(params, s, ref, 0.001).u;
    u = quadlab::ApplyActuatorLimits(params.plant, u);
    s = quadlab::Rk4Step(params.plant, s, u, d, 0.001);
    qlc_step(&p, &v);
    worst = std::max(worst, MaxAbsDiff(s, v.x));
  }
  EXPECT_LT(worst, 1e-9);
}

// The C file's own defaults are the C++ defaults (the benchmarks use BaselineParamsFrom, so
// this only keeps baseline_c.c readable on its own).
TEST(BaselineEquivalence, CDefaultsAreTheCppDefaults) {
  qlc_params c;
  qlc_default_params(&c);
  const qlc_params from =
      BaselineParamsFrom(quadlab::Params{}, quadlab::Reference{4, 3, 6, 45 * M_PI / 180}, 0.001);
  const double* a = reinterpret_cast<const double*>(&c);
  const double* b = reinterpret_cast<const double*>(&from);
  static_assert(sizeof(qlc_params) % sizeof(double) == 0);
  for (std::size_t i = 0; i < sizeof(qlc_params) / sizeof(double); ++i)
    EXPECT_EQ(a[i], b[i]) << "field " << i << " of qlc_params";
}

}  // namespace
}  // namespace baseline_equivalence_test
