// Sweeps and Monte Carlo (src/sweep.hpp): member identity, determinism, draws within their
// ranges, parameter sets applied, envelopes ordered.
#include "sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

// quadlab::sweep_test: a unity build puts several test files in one translation unit.
namespace quadlab::sweep_test {
namespace {

SweepSpec ShortSpec() {
  SweepSpec s;
  s.config.scenario = "paper-4.2";
  s.config.controllers = {ControllerKind::kPidAdrc};
  s.duration = 2;  // short: these tests check bookkeeping, not flight
  return s;
}

TEST(SweepTest, SizeIsSetsTimesSeeds) {
  SweepSpec s = ShortSpec();
  EXPECT_EQ(SweepSize(s), 1u);
  s.seeds = 4;
  EXPECT_EQ(SweepSize(s), 4u);
  s.param_sets = {{{"pid.x.kp", 0.5}}, {{"pid.x.kp", 0.6}}, {{"pid.x.kp", 0.7}}};
  EXPECT_EQ(SweepSize(s), 12u);
  EXPECT_THROW(RunSweepMember(s, 12), std::invalid_argument);
}

TEST(SweepTest, MemberIsDeterministicAndSeedsDiffer) {
  SweepSpec s = ShortSpec();
  s.seeds = 3;
  s.ranges.mass = 0.1;
  const SweepMember a = RunSweepMember(s, 1), b = RunSweepMember(s, 1), c = RunSweepMember(s, 2);
  ASSERT_EQ(a.traces[0][0].size(), b.traces[0][0].size());
  EXPECT_EQ(0, std::memcmp(a.traces[0][3].data(), b.traces[0][3].data(),
                           a.traces[0][3].size() * sizeof(double)));
  EXPECT_EQ(a.seed, s.config.seed + 1);
  EXPECT_NE(a.traces[0][3], c.traces[0][3]);  // roll under another noise realisation
}

TEST(SweepTest, UncertaintyDrawsStayWithinTheirRanges) {
  SweepSpec s = ShortSpec();
  s.duration = 0.1;
  s.seeds = 50;
  s.ranges = {0.1, 0.2, 0.5, 0.3};
  double min_dm = 1, max_dm = -1;
  for (std::size_t i = 0; i < SweepSize(s); ++i) {
    const SweepMember m = RunSweepMember(s, i);
    ASSERT_EQ(m.drawn.size(), 3u);
    for (const auto& [key, v] : m.drawn) {
      if (key == "plant.dm") {
        EXPECT_LE(std::fabs(v), 0.1);
        min_dm = std::min(min_dm, v), max_dm = std::max(max_dm, v);
      }
      if (key == "plant.dI") {
        EXPECT_LE(std::fabs(v - 0.05), 0.2);  // paper-4.2 has dI = 0.05
      }
      if (key == "plant.dK") {
        EXPECT_LE(std::fabs(v), 0.5);
      }
    }
  }
  // 50 uniform draws on [-0.1, 0.1] spread over most of it (fails if the draw were constant).
  EXPECT_LT(min_dm, -0.05);
  EXPECT_GT(max_dm, 0.05);
}

TEST(SweepTest, ParameterSetsAreApplied) {
  SweepSpec s = ShortSpec();
  s.config.scenario = "paper-4.1";
  s.duration = 4;
  s.param_sets = {{{"pid.x.kp", 0.3}}, {{"pid.x.kp", 0.9}}};
  const SweepMember slow = RunSweepMember(s, 0), fast = RunSweepMember(s, 1);
  EXPECT_EQ(slow.set, 0u);
  EXPECT_EQ(fast.set, 1u);
  // x at 4 s is further along with the larger proportional gain.
  EXPECT_GT(fast.traces[0][0].back(), slow.traces[0][0].back() + 0.1);
}

TEST(SweepTest, EnvelopeIsOrderedAndCollapsesForOneMember) {
  SweepSpec s = ShortSpec();
  s.seeds = 8;
  s.ranges.inertia = 0.2;
  std::vector<SweepMember> members;
  for (std::size_t i = 0; i < SweepSize(s); ++i) members.push_back(RunSweepMember(s, i));
  const Envelope env = ComputeEnvelope(s, members);
  ASSERT_EQ(env.t.size(), members[0].traces[0][0].size());
  EXPECT_NEAR(env.t[1] - env.t[0], s.envelope_period, 1e-12);
  for (std::size_t c = 0; c < s.envelope_columns.size(); ++c)
    for (std::size_t k = 0; k < env.t.size(); ++k)
      for (int p = 0; p + 1 < 5; ++p) EXPECT_LE(env.bands[0][c][p][k], env.bands[0][c][p + 1][k]);
  const Envelope one = ComputeEnvelope(s, {members[3]});
  for (std::size_t k = 0; k < one.t.size(); ++k)
    for (int p = 0; p < 5; ++p) EXPECT_EQ(one.bands[0][3][p][k], members[3].traces[0][3][k]);
}

// The envelope's percentiles are linear interpolation between closest ranks, per point, over
// the members where the value is defined: hand-computed for five values (and a NaN left out).
TEST(SweepTest, EnvelopePercentilesInterpolateBetweenRanks) {
  SweepSpec s;
  s.envelope_columns = {"x"};
  std::vector<SweepMember> members;
  for (double v : {10.0, 2.0, kNaN, 4.0, 1.0, 3.0}) {
    SweepMember m;
    m.traces = {{{v, -v}}};  // one vehicle, one column, two points
    members.push_back(m);
  }
  const Envelope env = ComputeEnvelope(s, members);
  ASSERT_EQ(env.t.size(), 2u);
  // Sorted 1, 2, 3, 4, 10: rank p/100 * 4.
  const double want[5] = {1.2, 2.0, 3.0, 4.0, 8.8};  // p5, p25, p50, p75, p95
  for (int p = 0; p < 5; ++p) {
    EXPECT_NEAR(env.bands[0][0][p][0], want[p], 1e-12) << kEnvelopePercentiles[p];
    EXPECT_NEAR(env.bands[0][0][p][1], -want[4 - p], 1e-12) << kEnvelopePercentiles[p];
  }
}

TEST(SweepTest, ValidateNamesTheProblem) {
  SweepSpec s = ShortSpec();
  EXPECT_EQ(ValidateSweep(s), "");
  s.param_sets = {{{"nope", 1}}};
  EXPECT_NE(ValidateSweep(s).find("nope"), std::string::npos);
  s = ShortSpec();
  s.envelope_columns = {"x", "bogus"};
  EXPECT_NE(ValidateSweep(s).find("bogus"), std::string::npos);
  s = ShortSpec();
  s.ranges.mass = 0.7;
  EXPECT_NE(ValidateSweep(s), "");
  s = ShortSpec();
  s.envelope_period = 0.015;  // not a multiple of the 0.01 s sample period
  EXPECT_NE(ValidateSweep(s), "");
  s = ShortSpec();
  s.config.scenario = "nope";
  EXPECT_NE(ValidateSweep(s), "");
}

TEST(SweepTest, DivergedMemberReportsAndMasksItsTrace) {
  SweepSpec s = ShortSpec();
  s.config.scenario = "paper-4.1";
  s.config.controllers = {ControllerKind::kPid};
  s.params = {{"att_pid.roll.kd", 0},
              {"att_pid.roll.kp", 1000},
              {"att_pid.pitch.kd", 0},
              {"att_pid.pitch.kp", 1000}};
  s.duration = 10;
  const SweepMember m = RunSweepMember(s, 0);
  ASSERT_FALSE(m.divergence.empty());
  EXPECT_TRUE(std::isnan(m.traces[0][3].back()));
  EXPECT_TRUE(std::isfinite(m.traces[0][3].front()));
}

// Issue 12, item 4: a set cancel flag stops a member within kCancelPollSteps steps (RunCancelled);
// a flag that is never set changes nothing.
TEST(SweepTest, CancelFlagStopsAMemberAndAnUnsetOneChangesNothing) {
  SweepSpec s = ShortSpec();
  s.duration = 10;  // 10 000 steps: past the first poll at kCancelPollSteps
  s.seeds = 2;
  CancelFlag flag{true};
  EXPECT_THROW(RunSweepMember(s, 0, &flag), RunCancelled);
  flag = false;
  s.duration = 5;
  const SweepMember a = RunSweepMember(s, 1, &flag), b = RunSweepMember(s, 1);
  ASSERT_EQ(a.traces[0][3].size(), b.traces[0][3].size());
  EXPECT_EQ(0, std::memcmp(a.traces[0][3].data(), b.traces[0][3].data(),
                           a.traces[0][3].size() * sizeof(double)));
}

// The budget counts steps: dt = 1e-4 costs ten times dt = 1e-3; counterfactual twins double it.
TEST(SweepTest, StepsCountDtAndTwins) {
  EXPECT_DOUBLE_EQ(SweepSteps(1000, 1, 20, 0.001, false), 2e7);
  EXPECT_DOUBLE_EQ(SweepSteps(1000, 1, 20, 0.0001, false), 2e8);
  EXPECT_DOUBLE_EQ(SweepSteps(10, 2, 20, 0.001, true), 8e5);
}

}  // namespace
}  // namespace quadlab::sweep_test
