// Fidelity fixes of issue 13: the NLSEF's own delta, the cascaded-PID attitude anti-windup,
// per-vehicle failures and runaways, counterfactual disturbance metrics, the ground plane.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "adrc.hpp"
#include "controllers.hpp"
#include "params.hpp"
#include "sim.hpp"
#include "test_support.hpp"

namespace quadlab {
namespace {

using test::kDeg;

// ------------------------------------------------------------------ item 2: NLSEF delta_c

TEST(NlsefDeltaTest, TableHasDeltaCPerAxisDefaultingToTheOldSharedDelta) {
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const ParamInfo* dc = FindParam(std::string("adrc.") + axis + ".delta_c");
    ASSERT_NE(dc, nullptr) << axis;
    EXPECT_EQ(dc->def, 0.01);
    const ParamInfo* d = FindParam(std::string("adrc.") + axis + ".delta");
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(d->def, dc->def);  // no default run changes
    EXPECT_NE(d->doc.find("ESO"), std::string::npos) << d->doc;
  }
}

// The recorded u0 is the NLSEF of the recorded TD and ESO states with delta_c, not with the
// ESO's delta.
TEST(NlsefDeltaTest, NlsefUsesDeltaCAndTheEsoKeepsDelta) {
  auto run = [](double delta, double delta_c) {
    Simulation sim(SimConfig{});
    EXPECT_TRUE(sim.Patch({{"adrc.yaw.delta", delta}, {"adrc.yaw.delta_c", delta_c}}).empty());
    return RunBatch(sim, 1.0)[0].samples.back();
  };
  const AdrcAxisParams a{};
  const Sample s = run(0.01, 0.2);
  const AxisInternals& in = s.axis[2];
  const double e1 = in.td_x1 - in.eso_z1, e2 = in.td_x2 - in.eso_z2;
  ASSERT_GT(std::fabs(e1), 1e-6);
  EXPECT_NEAR(in.u0, Nlsef(e1, e2, a.k1, a.k2, a.alpha3, a.alpha4, 0.2), 1e-9);
  EXPECT_GT(std::fabs(in.u0 - Nlsef(e1, e2, a.k1, a.k2, a.alpha3, a.alpha4, 0.01)), 1e-6);
  // delta_c alone leaves the ESO's first step as it was: z1 after one step equals the default.
  Simulation d(SimConfig{}), c(SimConfig{});
  ASSERT_TRUE(c.Patch({{"adrc.yaw.delta_c", 0.2}}).empty());
  d.Step();
  c.Step();
  EXPECT_EQ(d.vehicles()[0].out.axis[2].eso_z3, c.vehicles()[0].out.axis[2].eso_z3);
}

// docs/model.md §3: alpha4 = 1.5 limit-cycles with the NLSEF's delta at 0.01 (4.5 deg peak to
// peak); delta_c = 0.2 removes the cycle (0.00004 deg) while the ESO keeps delta = 0.01.
TEST(NlsefDeltaTest, LargerNlsefDeltaRemovesTheAlpha4LimitCycle) {
  auto roll_p2p = [](double delta_c) {
    Simulation sim(SimConfig{});
    EXPECT_TRUE(sim.Patch({{"adrc.roll.alpha4", 1.5},
                           {"adrc.pitch.alpha4", 1.5},
                           {"adrc.roll.delta_c", delta_c},
                           {"adrc.pitch.delta_c", delta_c}})
                    .empty());
    const auto out = RunBatch(sim, 30.0);
    return test::PeakToPeak(test::Window(out[0].samples, "roll", 25, 30));
  };
  EXPECT_GT(roll_p2p(0.01), 1.0 * kDeg);
  EXPECT_LT(roll_p2p(0.2), 0.01 * kDeg);
}

// ------------------------------------------------------------------ item 6: pid anti-windup

TEST(AttitudePidWindupTest, TableHasIntegralZoneAndOutputLimit) {
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const std::string k = std::string("att_pid.") + axis + ".";
    const ParamInfo* iz = FindParam(k + "i_zone");
    const ParamInfo* um = FindParam(k + "u_max");
    ASSERT_NE(iz, nullptr) << axis;
    ASSERT_NE(um, nullptr) << axis;
    EXPECT_EQ(iz->unit, "rad");
    EXPECT_EQ(um->unit, "rad/s^2");
  }
}

TEST(AttitudePidWindupTest, OutputIsClampedToTheLimit) {
  Params p;
  p.att_pid[2].u_max = 5;
  CascadedPidController c;
  State s{};
  c.Reset(p, s);
  Reference ref;
  ref.z = 0;
  ref.yaw = 2.0;  // kp e = 72 rad/s^2 unclamped
  const ControllerOutput out = c.Update(p, s, ref, 0.001);
  EXPECT_EQ(out.u.u4, 5.0);
  ref.yaw = -2.0;
  EXPECT_EQ(c.Update(p, s, ref, 0.001).u.u4, -5.0);
}

// Hovering, then a 170 deg yaw step: before the anti-windup the integrator filled up during the
// slew and left yaw 1.3-2.5 deg off for tens of seconds.
double YawErrorAfterStep(const std::vector<std::pair<std::string, double>>& patch) {
  SimConfig cfg;
  cfg.scenario = "setpoint-step";
  cfg.controllers = {ControllerKind::kPid};
  Simulation sim(cfg);
  EXPECT_TRUE(sim.Patch(patch).empty());
  sim.Reset();
  RunBatch(sim, 10.0);
  ReferenceTrajectory r = sim.reference();
  r.yaw = 170 * kDeg;
  sim.SetReference(r);
  const auto out = RunBatch(sim, 20.0);
  double worst = 0;
  for (const Sample& s : out[0].samples)
    if (s.t >= 20) worst = std::max(worst, std::fabs(WrapPi(s.yaw_ref - s.s.yaw)));
  return worst;
}

TEST(AttitudePidWindupTest, LargeYawStepLeavesNoWoundUpOffset) {
  EXPECT_LT(YawErrorAfterStep({}), 0.2 * kDeg);
  // The same with the integral zone and the output limit opened up: the old behaviour.
  EXPECT_GT(YawErrorAfterStep({{"att_pid.yaw.i_zone", 10}, {"att_pid.yaw.u_max", 10000}}),
            1.0 * kDeg);
}

}  // namespace
}  // namespace quadlab
