// Parameter sweeps and Monte Carlo runs (issue 6): many independent batch runs of one scenario,
// per-run metrics and percentile envelopes of the trajectories. Pure and deterministic: member i
// depends only on the spec and i, so members can run on any thread in any order (the threads
// live in server/).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "disturbances.hpp"
#include "metrics.hpp"
#include "sim.hpp"

namespace quadlab {

using ParamPatch = std::vector<std::pair<std::string, double>>;

/// Relative half-widths of uniform uncertainty, drawn per Monte Carlo member: true mass, inertia
/// and drag = nominal x (1 + U(-w, w)) on top of the scenario's dm, dI, dK; every disturbance
/// magnitude x (1 + U(-w, w)).
struct UncertaintyRanges {
  double mass{0}, inertia{0}, drag{0}, disturbance{0};
  bool any() const { return mass > 0 || inertia > 0 || drag > 0 || disturbance > 0; }
};
/// The names of the half-widths (the wire format's and the command line's), in this order.
struct UncertaintyField {
  const char* name;
  double UncertaintyRanges::*member;
};
inline constexpr std::array<UncertaintyField, 4> kUncertaintyFields = {{
    {"mass", &UncertaintyRanges::mass},
    {"inertia", &UncertaintyRanges::inertia},
    {"drag", &UncertaintyRanges::drag},
    {"disturbance", &UncertaintyRanges::disturbance},
}};
/// The largest half-width (a draw keeps every true value positive).
inline constexpr double kMaxUncertainty = 0.5;

struct SweepSpec {
  SimConfig config;                           // scenario, controllers, base seed, dt, sample period
  double duration{0};                         // s; 0: the scenario's
  ParamPatch params;                          // applied to every member
  std::vector<DisturbanceSpec> disturbances;  // added to the scenario's
  std::vector<ParamPatch> param_sets;         // grid: one member per set (after `params`)
  std::size_t seeds{0};                       // Monte Carlo: members per parameter set
  UncertaintyRanges ranges;
  /// Counterfactual disturbance metrics per member (Counterfactual, sim.hpp): doubles the cost,
  /// so off by default; then peak_deviation and recovery_time are NaN and the onset-relative
  /// onset_peak_deviation and onset_recovery_time are the disturbance figures.
  bool counterfactual{false};
  double envelope_period{0.1};  // s, a multiple of the sample period
  std::vector<std::string> envelope_columns{"x", "y", "z", "roll", "pitch", "yaw"};
};

/// Number of members: max(1, |param_sets|) x max(1, seeds).
std::size_t SweepSize(const SweepSpec& s);
/// Empty if every member can be built (scenario, controllers, every parameter set, columns,
/// periods); else the first problem.
std::string ValidateSweep(const SweepSpec& s);

struct SweepMember {
  std::size_t index{0};
  std::size_t set{0};     // index into param_sets (0 if none)
  std::uint64_t seed{0};  // seed of this member's random disturbances and draws
  ParamPatch drawn;       // the uncertainty drawn for this member (plant.dm, ...)
  std::vector<std::array<AxisMetrics, 6>> metrics;  // per vehicle
  std::vector<VehicleFailure> failures;             // per vehicle (status kOk: flew to the end)
  RunStatus status{RunStatus::kOk};                 // ok, partial (some failed), diverged (all)
  std::string divergence;  // the failed vehicles' reasons; empty if none failed
  bool failed() const { return status != RunStatus::kOk; }
  /// [vehicle][column][k]: envelope columns sampled every envelope_period (NaN after that
  /// vehicle failed; the other vehicles' traces go on).
  std::vector<std::vector<std::vector<double>>> traces;
};

/// Runs member `index` (0 <= index < SweepSize). Throws std::invalid_argument if the spec does
/// not validate, RunCancelled when `cancel` is set (checked every kCancelPollSteps steps).
SweepMember RunSweepMember(const SweepSpec& s, std::size_t index,
                           const CancelFlag* cancel = nullptr);

/// The cost of a sweep in vehicle-steps: members x controllers x duration / dt, twice that
/// with counterfactual twins. The server's budget counts this, not simulated seconds: a run
/// at dt = 1e-4 costs ten times one at the default 0.001 (issue 12).
double SweepSteps(std::size_t members, std::size_t controllers, double duration, double dt,
                  bool counterfactual);

struct Envelope {
  std::vector<double> t;
  /// [vehicle][column] -> {p5, p25, p50, p75, p95}, each a series over t.
  std::vector<std::vector<std::array<std::vector<double>, 5>>> bands;
};
inline constexpr std::array<double, 5> kEnvelopePercentiles = {5, 25, 50, 75, 95};

/// Percentile envelopes over all members (NaN samples of diverged members are ignored).
Envelope ComputeEnvelope(const SweepSpec& s, const std::vector<SweepMember>& members);

/// The p-th percentile (0-100) of `sorted` (ascending), by linear interpolation between the
/// closest ranks; NaN if empty. The envelopes and the summary both use it.
double PercentileOfSorted(const std::vector<double>& sorted, double p);

/// One row of a sweep's summary: the distribution of one metric of one axis of one vehicle
/// over the members whose value is finite (members where it is NaN are left out; a metric no
/// member has gets no row).
struct SummaryRow {
  std::size_t vehicle{0};  // index into config.controllers
  int axis{0};             // kAxisNames
  const char* metric{""};  // settling_time, overshoot, iae, then the disturbance figures
  std::size_t n{0};
  double mean{0}, p5{0}, p50{0}, p95{0};
};

/// The summary of `members`: settling_time, overshoot, iae and the disturbance figures, per
/// vehicle and axis. The disturbance figures are peak_deviation and recovery_time when the
/// sweep ran counterfactually, else onset_peak_deviation and onset_recovery_time.
std::vector<SummaryRow> SummarizeSweep(const SweepSpec& s, const std::vector<SweepMember>& members);

}  // namespace quadlab
