// Fidelity fixes of issue 13: the NLSEF's own delta, the cascaded-PID attitude anti-windup,
// per-vehicle failures and runaways, counterfactual disturbance metrics, the ground plane.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>

#include "adrc.hpp"
#include "controllers.hpp"
#include "params.hpp"
#include "sim.hpp"
#include "sweep.hpp"
#include "test_support.hpp"

// quadlab::fidelity_test: a unity build puts several test files in one translation unit.
namespace quadlab::fidelity_test {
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

// ------------------------------------------------------------------ items 3, 4: failures

// The pid baseline with an undamped, very stiff attitude loop fails; the pid-adrc vehicle beside
// it flies on to the end.
Simulation TwoVehiclesOneUnstable() {
  SimConfig cfg;
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kPid};
  Simulation sim(cfg);
  EXPECT_TRUE(sim.Patch({{"att_pid.roll.kd", 0},
                         {"att_pid.roll.kp", 1000},
                         {"att_pid.pitch.kd", 0},
                         {"att_pid.pitch.kp", 1000}})
                  .empty());
  sim.Reset();
  return sim;
}

TEST(VehicleFailureTest, OneFailingVehicleDoesNotStopTheOthers) {
  Simulation sim = TwoVehiclesOneUnstable();
  const auto out = RunBatch(sim, 10.0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(sim.status(), RunStatus::kPartial);
  EXPECT_FALSE(sim.diverged());
  EXPECT_EQ(sim.time(), 10.0);
  // The pid vehicle failed, with a time and a reason naming it; its samples end there.
  const VehicleFailure& f = out[1].failure;
  ASSERT_TRUE(f.failed());
  EXPECT_GT(f.t, 0.0);
  EXPECT_LT(f.t, 10.0);
  EXPECT_NE(f.reason.find("(pid)"), std::string::npos) << f.reason;
  EXPECT_NE(sim.divergence_reason().find(f.reason), std::string::npos);
  ASSERT_FALSE(out[1].samples.empty());
  EXPECT_LE(out[1].samples.back().t, f.t + 1e-9);
  // The pid-adrc vehicle flew the whole 10 s and reached its target.
  EXPECT_FALSE(out[0].failure.failed());
  EXPECT_NEAR(out[0].samples.back().t, 10.0, 1e-9);
  EXPECT_EQ(out[0].samples.size(), 1001u);
  EXPECT_NEAR(out[0].samples.back().s.z, 6.0, 0.1);
  EXPECT_TRUE(std::isfinite(out[0].metrics[2].settling_time));
  // The failed vehicle is frozen: more steps leave it where it was.
  const State frozen = sim.vehicles()[1].state;
  sim.Step();
  EXPECT_EQ(sim.vehicles()[1].state.x, frozen.x);
  EXPECT_EQ(sim.vehicles()[1].state.roll, frozen.roll);
  // Reset brings every vehicle back.
  sim.Reset();
  EXPECT_EQ(sim.status(), RunStatus::kOk);
  EXPECT_FALSE(sim.vehicles()[1].failed());
}

TEST(VehicleFailureTest, TiltPastTheLimitIsARunaway) {
  // paper-4.1: PID/ADRC pitches to 13.7 deg, the SMC to 7.2 deg. A limit of 0.15 rad (8.6 deg)
  // makes the first a runaway and lets the second fly on.
  SimConfig cfg;
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kSmc};
  Simulation sim(cfg);
  ASSERT_TRUE(sim.Patch({{"limits.tilt", 0.15}}).empty());
  const auto out = RunBatch(sim, 10.0);
  EXPECT_EQ(sim.status(), RunStatus::kPartial);
  EXPECT_EQ(out[0].failure.status, VehicleStatus::kRunaway);
  EXPECT_NE(out[0].failure.reason.find("runaway"), std::string::npos) << out[0].failure.reason;
  EXPECT_FALSE(out[1].failure.failed());
  EXPECT_NEAR(out[1].samples.back().t, 10.0, 1e-9);
  // With the default limit (90 deg) nobody fails.
  Simulation ok(cfg);
  RunBatch(ok, 10.0);
  EXPECT_EQ(ok.status(), RunStatus::kOk);
}

TEST(VehicleFailureTest, LeavingTheBoxIsARunawayAndAllFailedStopsTheRun) {
  // setpoint-step: a 1 m step in x, y and z. With a box of 0.5 m both vehicles start out of it.
  SimConfig cfg;
  cfg.scenario = "setpoint-step";
  cfg.controllers = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
  Simulation sim(cfg);
  ASSERT_TRUE(sim.Patch({{"limits.box", 0.5}}).empty());
  const auto out = RunBatch(sim, 5.0);
  EXPECT_EQ(sim.status(), RunStatus::kDiverged);
  EXPECT_TRUE(sim.diverged());
  for (const auto& r : out) {
    EXPECT_EQ(r.failure.status, VehicleStatus::kRunaway);
    EXPECT_NE(r.failure.reason.find("box"), std::string::npos) << r.failure.reason;
  }
  EXPECT_LT(sim.time(), 0.01);
  EXPECT_FALSE(sim.Step());  // nothing left to fly
  // The default box is 1 km: the drift of an undamped position loop is a runaway, not just
  // "not settled".
  EXPECT_EQ(FindParam("limits.box")->def, 1000);
  EXPECT_EQ(FindParam("limits.tilt")->def, 1.5708);
}

TEST(VehicleFailureTest, SweepMemberFlagsThePartialFailure) {
  SweepSpec s;
  s.config.controllers = {ControllerKind::kPidAdrc, ControllerKind::kPid};
  s.duration = 10;
  s.params = {{"att_pid.roll.kd", 0},
              {"att_pid.roll.kp", 1000},
              {"att_pid.pitch.kd", 0},
              {"att_pid.pitch.kp", 1000}};
  s.seeds = 1;
  const SweepMember m = RunSweepMember(s, 0);
  EXPECT_EQ(m.status, RunStatus::kPartial);
  EXPECT_TRUE(m.failed());
  ASSERT_EQ(m.failures.size(), 2u);
  EXPECT_FALSE(m.failures[0].failed());
  EXPECT_TRUE(m.failures[1].failed());
  // pid-adrc's trace runs to the end, pid's ends at its failure.
  EXPECT_TRUE(std::isfinite(m.traces[0][2].back()));
  EXPECT_TRUE(std::isnan(m.traces[1][2].back()));
  EXPECT_TRUE(std::isfinite(m.metrics[0][2].settling_time));
}

// ------------------------------------------------------------------ item 1: disturbance metrics

// paper-4.2: unit steps on roll, pitch and yaw at t = 10 s, noise on them from t = 0.
TEST(CounterfactualTest, StepMetricsMeasureTheStepNotTheSettling) {
  SimConfig cfg;
  cfg.scenario = "paper-4.2";
  Simulation sim(cfg);
  const auto out = RunBatch(sim, 30.0);
  const auto& m = out[0].metrics;
  // z: the attitude step moves the altitude by 2.5e-7 m; what the raw figure sees is the
  // residual settling of the 6 m climb (4.5 cm, 5.1 s).
  EXPECT_LT(m[2].peak_deviation, 1e-4);
  EXPECT_GT(m[2].peak_error, 0.02);
  EXPECT_GT(m[2].error_recovery_time, 3.0);
  EXPECT_EQ(m[2].recovery_time, 0.0);  // never left the band around the undisturbed run
  // x: the step's own effect (8.6 cm) is smaller than the raw error after it (12.5 cm). It
  // also hastens the residual settling, so the run is 1.9 cm on the other side of the
  // undisturbed one at 19 s and back within 1.75 cm of it only after about 11 s.
  EXPECT_GT(m[0].peak_deviation, 0.05);
  EXPECT_LT(m[0].peak_deviation, m[0].peak_error - 0.02);
  EXPECT_GT(m[0].recovery_time, 8.0);
  EXPECT_LT(m[0].recovery_time, 14.0);
}

TEST(CounterfactualTest, EqualsTheRunMinusTheRunWithoutThatDisturbance) {
  SimConfig cfg;
  cfg.scenario = "paper-4.2";
  Simulation sim(cfg);
  Simulation twin(cfg);
  // The twin without the three steps (ids 4-6: the noise keeps ids 1-3 and its realisation).
  std::vector<std::uint64_t> steps;
  for (const auto& a : twin.disturbances().items())
    if (a.spec.kind == DisturbanceKind::kStep) steps.push_back(a.id);
  ASSERT_EQ(steps.size(), 3u);
  for (auto id : steps) twin.disturbances().Remove(id);
  const auto out = RunBatch(sim, 20.0);
  const auto ref = RunBatch(twin, 20.0, false);
  double peak = 0;
  for (std::size_t k = 0; k < out[0].samples.size(); ++k)
    if (out[0].samples[k].t > 10)
      peak = std::max(peak, std::fabs(out[0].samples[k].s.x - ref[0].samples[k].s.x));
  // Sampled every 10 ms against the physics rate: equal within what 10 ms can change.
  EXPECT_NEAR(out[0].metrics[0].peak_deviation, peak, 1e-3 * peak);
  EXPECT_GE(out[0].metrics[0].peak_deviation, peak);
  // Before the onset the two runs are one and the same.
  EXPECT_EQ(test::SampleAt(out[0].samples, 9.99).s.z, test::SampleAt(ref[0].samples, 9.99).s.z);
}

TEST(CounterfactualTest, WithoutATwinOnlyTheOnsetRelativeFigures) {
  // A live session (stepped, no RunBatch) or a run asked without the counterfactual.
  SimConfig cfg;
  cfg.scenario = "paper-4.2";
  Simulation sim(cfg);
  const auto out = RunBatch(sim, 14.0, false);
  const AxisMetrics& z = out[0].metrics[2];
  EXPECT_TRUE(std::isnan(z.peak_deviation));
  EXPECT_TRUE(std::isnan(z.recovery_time));
  // Relative to the error at the onset: max |e(t) - e(10 s)| (here the residual settling goes
  // on, and the figure sees it, but not the residual itself).
  const double e0 =
      test::SampleAt(out[0].samples, 10.0).z_ref - test::SampleAt(out[0].samples, 10.0).s.z;
  double dev = 0;
  for (const Sample& s : out[0].samples)
    if (s.t > 10) dev = std::max(dev, std::fabs(s.z_ref - s.s.z - e0));
  EXPECT_NEAR(z.onset_peak_deviation, dev, 1e-3 * dev);
  EXPECT_LT(z.onset_peak_deviation, z.peak_error);
  // No deterministic onset at all: no disturbance figures, with or without a twin.
  Simulation calm(SimConfig{});
  const auto c = RunBatch(calm, 5.0);
  EXPECT_TRUE(std::isnan(c[0].metrics[0].peak_deviation));
  EXPECT_TRUE(std::isnan(c[0].metrics[0].onset_peak_deviation));
}

TEST(CounterfactualTest, SweepComputesItOnlyWhenAsked) {
  SweepSpec s;
  s.config.scenario = "paper-4.2";
  s.duration = 14;
  s.seeds = 1;
  const SweepMember plain = RunSweepMember(s, 0);
  EXPECT_TRUE(std::isnan(plain.metrics[0][0].peak_deviation));
  EXPECT_TRUE(std::isfinite(plain.metrics[0][0].onset_peak_deviation));
  s.counterfactual = true;
  const SweepMember cf = RunSweepMember(s, 0);
  SimConfig cfg;
  cfg.scenario = "paper-4.2";
  Simulation sim(cfg);
  const auto single = RunBatch(sim, 14.0);
  for (int a = 0; a < 6; ++a) {
    EXPECT_EQ(cf.metrics[0][a].peak_deviation, single[0].metrics[0 + a].peak_deviation) << a;
    const double r1 = cf.metrics[0][a].recovery_time, r2 = single[0].metrics[a].recovery_time;
    EXPECT_TRUE(r1 == r2 || (std::isnan(r1) && std::isnan(r2))) << a;
  }
  EXPECT_TRUE(std::isfinite(cf.metrics[0][0].peak_deviation));
}

// ------------------------------------------------------------------ item 5: ground plane

TEST(GroundTest, DescentStopsAtTheGroundAndReportsLanded) {
  auto descend = [](double ground) {
    SimConfig cfg;
    cfg.scenario = "setpoint-step";  // hovering at z = 2
    Simulation sim(cfg);
    EXPECT_TRUE(sim.Patch({{"plant.ground", ground}}).empty());
    sim.Reset();
    ReferenceTrajectory r = sim.reference();
    r.z = -3;  // below the ground
    sim.SetReference(r);
    const auto out = RunBatch(sim, 10.0);
    double zmin = 1e9, vz_at_min = 0;
    for (const Sample& s : out[0].samples)
      if (s.s.z < zmin) {
        zmin = s.s.z;
        vz_at_min = s.s.vz;
      }
    return std::make_tuple(zmin, sim.vehicles()[0].landed, vz_at_min, sim.vehicles()[0].state);
  };
  const auto [z_free, landed_free, vz_free, s_free] = descend(0);
  EXPECT_LT(z_free, -1.0);  // free space: it flies through z = 0
  EXPECT_FALSE(landed_free);
  const auto [z_ground, landed, vz, s] = descend(1);
  EXPECT_EQ(z_ground, 0.0);  // no penetration
  EXPECT_TRUE(landed);
  EXPECT_EQ(s.z, 0.0);
  EXPECT_GE(s.vz, 0.0);                          // no velocity into the ground
  EXPECT_EQ(FindParam("plant.ground")->def, 0);  // the paper's scenarios are unchanged
}

}  // namespace
}  // namespace quadlab::fidelity_test
