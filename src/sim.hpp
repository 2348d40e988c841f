// A simulation: one or more vehicles (one per controller) flying the same reference through the
// very same disturbance realisation; fixed-step, deterministic, no clocks.
#pragma once

#include <array>
#include <cstdint>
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

struct Vehicle {
  ControllerKind kind;
  AnyController controller;
  State state{};
  ControllerOutput out{};  // last controller output (input held over the current step)
  Disturbance dist{};      // disturbance during the last step
  std::array<double, 3> f_true{};
  std::array<AxisMetricsAccumulator, 6> metrics{};  // x, y, z, roll, pitch, yaw
  explicit Vehicle(ControllerKind k) : kind(k), controller(k) {}
};

struct SimConfig {
  std::string scenario{"paper-4.1"};
  std::vector<ControllerKind> controllers{ControllerKind::kPidAdrc};
  std::uint64_t seed{1};
  double dt{0.001};            // physics step (s)
  double sample_period{0.01};  // recording period (s), an integer multiple of dt
};

/// Divergence thresholds: beyond them the state is "absurd" and the run stops.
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
  /// One physics step of every vehicle. Returns true if a sample was recorded at the new time.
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

  bool diverged() const { return !divergence_.empty(); }
  const std::string& divergence_reason() const { return divergence_; }

 private:
  void RestartMetrics();
  void CheckDivergence();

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
  DivergenceLimits limits_{};
};

/// A batch run's result per vehicle.
struct SeriesResult {
  ControllerKind kind;
  std::vector<Sample> samples;
  std::array<AxisMetrics, 6> metrics;
};

/// Runs `sim` for `duration` seconds (stops early on divergence), recording every sample,
/// including the one at t = 0.
std::vector<SeriesResult> RunBatch(Simulation& sim, double duration);

}  // namespace quadlab
