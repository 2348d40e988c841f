// A simulation: one or more vehicles (one per controller) flying the same reference through the
// very same disturbance realisation; fixed-step, deterministic, no clocks.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "controllers.hpp"
#include "disturbances.hpp"
#include "metrics.hpp"
#include "model.hpp"
#include "params.hpp"
#include "scenario.hpp"

namespace quadlab {

/// One recorded sample of one vehicle: the columns of DESIGN.md §7.
struct Sample {
  double t{0};
  State s{};
  double x_ref{0}, y_ref{0}, z_ref{0};
  double roll_ref{0}, pitch_ref{0}, yaw_ref{0};
  Input u{};
  Disturbance d{};
  std::array<AxisInternals, 3> axis{};
  /// The total disturbance of each attitude axis as its ESO models it, f = angle'' - b0 u
  /// (model error, drag, inertia error and external disturbance): what z3 should track.
  std::array<double, 3> f_true{};
};

/// Series column names in order (t, x, ..., yaw_f_true) and a value accessor by index.
const std::vector<std::string>& SampleColumns();
double SampleValue(const Sample& s, std::size_t column);

inline constexpr std::array<std::string_view, 6> kAxisNames = {"x",    "y",     "z",
                                                               "roll", "pitch", "yaw"};

/// How a vehicle ended: still flying, diverged (non-finite or absurd numbers), or a runaway
/// (left the box around the reference or tilted past the limit, FailureLimits).
enum class VehicleStatus { kOk = 0, kDiverged, kRunaway };
std::string_view VehicleStatusId(VehicleStatus s);  // "ok", "diverged", "runaway"

/// A vehicle's failure: what, when (sim time, s) and why. status kOk: none.
struct VehicleFailure {
  VehicleStatus status{VehicleStatus::kOk};
  double t{0};
  std::string reason;  // "vehicle 1 (smc): ... at t = 3.2 s"
  bool failed() const { return status != VehicleStatus::kOk; }
};

/// The run as a whole: every vehicle flying (ok), some failed (partial: the others fly on),
/// or all failed (diverged: nothing left to step).
enum class RunStatus { kOk = 0, kPartial, kDiverged };
std::string_view RunStatusId(RunStatus s);  // "ok", "partial", "diverged"

struct Vehicle {
  ControllerKind kind;
  AnyController controller;
  State state{};
  ControllerOutput out{};  // last controller output (input held over the current step)
  Disturbance dist{};      // disturbance during the last step
  std::array<double, 3> f_true{};
  std::array<AxisMetricsAccumulator, 6> metrics{};  // x, y, z, roll, pitch, yaw
  VehicleFailure failure{};  // once failed, the vehicle is frozen (no steps, no metrics)
  bool landed{false};        // on the ground plane after the last step (plant.ground = 1)
  bool failed() const { return failure.failed(); }
  explicit Vehicle(ControllerKind k) : kind(k), controller(k) {}
};

struct SimConfig {
  std::string scenario{"paper-4.1"};
  std::vector<ControllerKind> controllers{ControllerKind::kPidAdrc};
  std::uint64_t seed{1};
  double dt{0.001};            // physics step (s)
  double sample_period{0.01};  // recording period (s), an integer multiple of dt
};

/// Divergence thresholds: beyond them the state is "absurd" and the vehicle stops (the
/// configurable runaway limits, Params::limits, are checked after these).
struct DivergenceLimits {
  double max_position{1e4};  // m
  double max_speed{1e3};     // m/s
  double max_tilt{3.0};      // rad, |roll| or |pitch|
  double max_rate{1e3};      // rad/s
  double max_yaw{1e4};       // rad (yaw is not wrapped)
};

class Simulation {
 public:
  /// Throws std::invalid_argument for an unknown scenario, no controllers, or a bad dt /
  /// sample period (messages say which).
  explicit Simulation(const SimConfig& cfg);
  /// Builds from an already validated parameter set (scenario overrides not re-applied).
  Simulation(const SimConfig& cfg, const Params& params);

  /// Back to t = 0 from the scenario's start state. What the user set is kept: parameters,
  /// reference, and the disturbance list (ids unchanged; each fires again at its start time,
  /// noise with the same realisation). A new Simulation gives the scenario's pristine setup.
  void Reset();
  /// One physics step of every vehicle still flying (a failed vehicle stays frozen where it
  /// failed; the others fly on). Returns true if a sample was recorded at the new time; false
  /// without advancing once every vehicle has failed.
  bool Step();

  double time() const { return static_cast<double>(k_) * cfg_.dt; }
  std::int64_t step_index() const { return k_; }
  double dt() const { return cfg_.dt; }
  double sample_period() const { return cfg_.sample_period; }
  const SimConfig& config() const { return cfg_; }
  const Scenario& scenario() const { return *scenario_; }

  Params& params() { return params_; }
  const Params& params() const { return params_; }
  /// ApplyParamPatch on this simulation's parameters (all or nothing).
  std::vector<ParamError> Patch(const std::vector<std::pair<std::string, double>>& patch);

  const ReferenceTrajectory& reference() const { return ref_; }
  /// Sets a set-point reference (the live page's target); restarts the step metrics.
  void SetReference(const ReferenceTrajectory& r);
  Reference CurrentReference() const { return ref_.At(time()); }

  DisturbanceSet& disturbances() { return dist_; }
  const DisturbanceSet& disturbances() const { return dist_; }

  const std::vector<Vehicle>& vehicles() const { return vehicles_; }
  /// Sample of vehicle i at the current time.
  Sample MakeSample(std::size_t i) const;
  AxisMetrics Metrics(std::size_t vehicle, int axis) const;

  /// Every vehicle failed: the run cannot go on.
  bool diverged() const { return failed_ == vehicles_.size(); }
  /// Some vehicle failed (diverged or ran away).
  bool any_failed() const { return failed_ > 0; }
  std::size_t failed_count() const { return failed_; }
  RunStatus status() const {
    return failed_ == 0                 ? RunStatus::kOk
           : failed_ < vehicles_.size() ? RunStatus::kPartial
                                        : RunStatus::kDiverged;
  }
  /// The failed vehicles' reasons in vehicle order, "; "-separated (empty if none failed).
  const std::string& divergence_reason() const { return divergence_; }

 private:
  void RestartMetrics();
  void CheckFailures();
  void Fail(std::size_t i, VehicleStatus st, double t, const std::string& what);

  SimConfig cfg_;
  const Scenario* scenario_;
  Params params_;
  ReferenceTrajectory ref_;
  DisturbanceSet dist_;
  std::vector<Vehicle> vehicles_;
  std::int64_t k_{0};
  std::int64_t sample_every_{10};
  std::int64_t to_sample_{10};  // steps until the next sample (k_ % sample_every_ == 0)
  std::string divergence_;
  std::size_t failed_{0};
  DivergenceLimits limits_{};
};

/// The counterfactual twin of a batch run (issue 13): the same simulation without the
/// disturbances of the last deterministic onset in [sim.time(), sim.time() + duration) (only
/// those removed; every other disturbance keeps its id, so the noise keeps its realisation),
/// stepped in lockstep. peak_deviation = max |y - y_twin| after the onset, recovery_time = from
/// the onset to the last exit of |y - y_twin| from metrics.recovery_tol: the disturbance's own
/// effect, without the settling that was already there. Doubles the cost of the run.
class Counterfactual {
 public:
  /// Inactive (nothing to remove) if no deterministic disturbance starts in the window.
  Counterfactual(const Simulation& sim, double duration);
  ~Counterfactual();
  Counterfactual(Counterfactual&&) noexcept;
  bool active() const { return twin_ != nullptr; }
  double onset() const { return t_on_; }
  /// After sim.Step(): one step of the twin, then the deviations of every vehicle still flying
  /// in both.
  void Step(const Simulation& sim);
  /// Writes peak_deviation and recovery_time of vehicle i into m (NaN if inactive, or if the
  /// twin's vehicle failed before the run's).
  void Fill(std::size_t i, std::array<AxisMetrics, 6>& m) const;

 private:
  std::unique_ptr<Simulation> twin_;
  double t_on_{0};
  std::vector<std::array<DeviationAccumulator, 6>> acc_;
  std::vector<bool> lost_;  // the twin's vehicle failed: no reference to compare with
};

/// A batch run's result per vehicle.
struct SeriesResult {
  ControllerKind kind;
  std::vector<Sample> samples;  // end at the vehicle's failure, if it failed
  std::array<AxisMetrics, 6> metrics;
  VehicleFailure failure{};
};

/// Cancellation of long runs (issue 12): a flag the caller may set from another thread (the
/// server sets it when the client went away or at shutdown). The core only reads it: between
/// sweep members and every kCancelPollSteps steps, then throws RunCancelled. Null: never.
using CancelFlag = std::atomic<bool>;
inline constexpr std::int64_t kCancelPollSteps = 4096;
inline bool CancelRequested(const CancelFlag* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}
/// Thrown by RunBatch and RunSweepMember when their CancelFlag was set; the run's partial
/// result is dropped.
class RunCancelled : public std::runtime_error {
 public:
  RunCancelled() : std::runtime_error("the run was cancelled") {}
};

/// Runs `sim` for `duration` seconds (stops early once every vehicle failed), recording every
/// sample, including the one at t = 0; a failed vehicle's samples end where it failed.
/// With `counterfactual` (the default), peak_deviation and recovery_time are measured against
/// the Counterfactual twin (when the run has a deterministic disturbance onset); without, they
/// are NaN and only the raw and onset-relative figures are there. Throws RunCancelled when
/// `cancel` is set (checked every kCancelPollSteps steps).
std::vector<SeriesResult> RunBatch(Simulation& sim, double duration, bool counterfactual = true,
                                   const CancelFlag* cancel = nullptr);

}  // namespace quadlab
