// The wire format without JSON values (docs/api.md, docs/architecture.md): the message types
// (errors, results, the decoded requests and their limits, frame and batch meta) and every
// encoder and decoder whose signature has no nlohmann::json in it: they take and give text.
// codec.hpp adds the functions on JSON values; layers that only pass messages on (live/)
// include this header and never nlohmann's. Encoders never emit a non-finite number (NaN and
// infinities become null, or an empty CSV cell). Decoders never throw: they return a value or
// an ApiError that a handler sends as is.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "controllers.hpp"
#include "disturbances.hpp"
#include "metrics.hpp"
#include "params.hpp"
#include "scenario.hpp"
#include "sim.hpp"
#include "sweep.hpp"

namespace quadlab {

// ---------------------------------------------------------------------------------------------
// Errors and results

/// An API error: HTTP status, machine code, human message, optional field, and per-field details
/// (PATCH params lists every bad key). Encoded as {"error": {"code","message","field"?,"errors"?}}.
struct ApiError {
  int status{400};
  std::string code{"bad_request"};
  std::string message;
  std::string field;
  std::vector<ApiError> errors;
};

ApiError MakeError(int status, std::string code, std::string message, std::string field = {});
std::string EncodeError(const ApiError& e);

/// A decoded value or the error that rejected it.
template <class T>
class Result {
 public:
  Result(T v) : v_(std::in_place_index<0>, std::move(v)) {}         // NOLINT(implicit)
  Result(ApiError e) : v_(std::in_place_index<1>, std::move(e)) {}  // NOLINT(implicit)
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<0>(v_); }
  const T& value() const { return std::get<0>(v_); }
  const ApiError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, ApiError> v_;
};

// ---------------------------------------------------------------------------------------------
// Numbers

/// Shortest round-trip decimal form of v ("null" if v is not finite).
void AppendJsonNumber(std::string& out, double v);
/// Shortest round-trip decimal form of v (nothing if v is not finite): a CSV cell.
void AppendCsvNumber(std::string& out, double v);

// ---------------------------------------------------------------------------------------------
// Series (batch runs, history) and metrics

/// What a batch (or history) document says about the run besides the series.
struct BatchMeta {
  std::string scenario;
  double duration{0};  // requested duration (s)
  double dt{0.001};    // physics step (s)
  double sample_period{0.01};
  std::uint64_t seed{1};
  std::string divergence;  // the failed vehicles' reasons; empty if none failed
  RunStatus status{RunStatus::kOk};
};
/// The meta of a run of `sim` for `duration` seconds (divergence read from sim).
BatchMeta MetaOf(const Simulation& sim, double duration);

/// {"scenario","duration","dt","sample_period","seed","status","reason","columns",
///  "vehicles":[{"controller","status","failure","series":{col:[...]},"metrics":{axis:{...}}}]};
/// NaN -> null. status: ok | partial | diverged; a vehicle's status: ok | diverged | runaway,
/// failure {"t","reason"} or null; a failed vehicle's series end where it failed.
std::string EncodeSeriesJson(const std::vector<SeriesResult>& runs, const BatchMeta& meta);
/// One CSV for all vehicles: header `t,controller,x,...,status,reason` (SampleColumns() with
/// `controller` after `t`, then status and reason), rows grouped by vehicle, empty cells for
/// NaN, shortest round-trip numbers. Sample rows leave status and reason empty; a vehicle that
/// failed gets one closing row after its last sample: t = the failure time, the controller,
/// empty cells, then its status (diverged | runaway) and the reason.
std::string EncodeSeriesCsv(const std::vector<SeriesResult>& runs);
/// The first line of every EncodeSeriesCsv answer, its newline included: it depends on no run,
/// so the HTTP layer can send it while the run computes (issue 12, item 4).
const std::string& SeriesCsvHeader();

std::string EncodeMetricsJson(const std::array<AxisMetrics, 6>& m);
/// The metric names in order (rise_time ... recovery_time).
const std::vector<std::string>& MetricNames();

// ---------------------------------------------------------------------------------------------
// Live frames

/// running | paused | partial (running, some vehicles failed: the others fly on) | diverged
/// (every vehicle failed).
enum class SessionStatus { kRunning, kPaused, kDiverged, kPartial };
std::string_view StatusId(SessionStatus s);

/// Session-level fields of a frame that the simulation does not know.
struct FrameMeta {
  std::string session;
  std::uint64_t seq{0};
  SessionStatus status{SessionStatus::kRunning};
  std::string reason;  // divergence reason (empty: null)
  double time_scale{1};
  double rtf{0};  // measured real-time factor
  bool realtime{true};
};

/// The frame / snapshot of docs/api.md. `samples[i]` are vehicle i's samples since the previous
/// frame (may be shorter than the vehicle list: missing ones are empty).
std::string EncodeFrame(const Simulation& sim, const FrameMeta& meta,
                        const std::vector<std::vector<Sample>>& samples);

std::string_view ParamKindId(ParamKind k);

// ---------------------------------------------------------------------------------------------
// Request decoders (bodies of docs/api.md). All are noexcept in effect: any failure is an
// ApiError (400 malformed / wrong type / unknown key, 422 invalid value).

/// Limits the decoders enforce (the server may configure them).
struct DecodeLimits {
  double max_batch_duration{600};        // s
  std::size_t max_batch_samples{60001};  // per vehicle: duration / sample_period + 1
  std::size_t max_controllers{8};
  std::size_t max_disturbances{64};     // per request
  std::size_t max_params{1024};         // keys per patch
  double max_reference{1000};           // |x|, |y|, |z| (m); |yaw| <= 100 rad
  std::int64_t max_steps{100000};       // control "step"
  std::size_t max_sweep_members{2000};  // POST /api/simulate with "sweep"
  /// Budgets in vehicle-steps (duration / dt x controllers), not simulated seconds: a run at
  /// dt = 1e-4 costs ten times one at the default 0.001 (issue 12).
  /// A single run: 600 s x all 4 controllers at dt = 0.001 (--max-batch-duration scales it).
  double max_run_steps{600.0 / 0.001 * static_cast<double>(kAllControllers.size())};
  /// A sweep: members x controllers x duration / dt, x 2 with counterfactual twins
  /// (40 000 simulated s at the default dt).
  double max_sweep_steps{4e7};
  double min_time_scale{0.1}, max_time_scale{10};
};

/// PATCH params: every key/value pair; per-key problems (unknown key, wrong type, not finite)
/// are collected in `errors` rather than failing the whole decode, so that the handler can
/// merge them with range errors and answer one 422 listing everything.
struct ParamPatchRequest {
  std::vector<std::pair<std::string, double>> values;
  std::vector<ParamError> errors;
};
Result<ParamPatchRequest> DecodeParamPatch(std::string_view body, const DecodeLimits& lim = {});
/// 422 invalid_params listing every error (message says nothing was changed).
ApiError ParamErrorsToApiError(const std::vector<ParamError>& errors);

/// A disturbance spec. `now`: the start when none is given (live session time; 0 for batches).
Result<DisturbanceSpec> DecodeDisturbance(std::string_view body, double now);

/// POST .../reference: any subset of {x, y, z, yaw}.
struct ReferencePatch {
  std::optional<double> x, y, z, yaw;
};
Result<ReferencePatch> DecodeReference(std::string_view body, const DecodeLimits& lim = {});
/// The set-point `base` with the fields of `patch` replaced.
Reference ApplyReferencePatch(Reference base, const ReferencePatch& patch);

/// POST /api/sessions.
struct SessionSpec {
  std::string id;  // empty: the server picks one
  std::string scenario{"paper-4.1"};
  std::vector<ControllerKind> controllers{ControllerKind::kPidAdrc};
  std::uint64_t seed{1};
  bool realtime{true};  // false: created paused, advanced by "step" (or "resume")
  double time_scale{1};
  ParamPatchRequest params;  // initial parameter changes (after the scenario's overrides)
};
Result<SessionSpec> DecodeSessionSpec(std::string_view body, const DecodeLimits& lim = {});

/// The optional "sweep" member of POST /api/simulate (src/sweep.hpp): a grid of parameter
/// sets and/or N seeds with uniform uncertainty per member.
struct SweepRequest {
  std::vector<std::vector<std::pair<std::string, double>>> param_sets;
  std::size_t seeds{0};
  UncertaintyRanges ranges;  // relative half-widths (kUncertaintyFields)
  double envelope_period{0.1};
  std::vector<std::string> envelope_columns{"x", "y", "z", "roll", "pitch", "yaw"};
  bool counterfactual{false};  // counterfactual disturbance metrics per member (twice the cost)
  std::size_t members() const {
    return std::max<std::size_t>(1, param_sets.size()) * std::max<std::size_t>(1, seeds);
  }
};

/// POST /api/simulate.
struct SimulateSpec {
  SimConfig config;
  double duration{0};  // 0: the scenario's suggested duration
  ParamPatchRequest params;
  std::vector<DisturbanceSpec> disturbances;  // added to the scenario's
  std::optional<ReferencePatch> reference;    // set-point override {x,y,z,yaw}
  std::optional<SweepRequest> sweep;          // many runs: answered with SweepToJson
};
Result<SimulateSpec> DecodeSimulateSpec(std::string_view body, const DecodeLimits& lim = {});

/// POST .../control.
struct ControlRequest {
  enum class Action { kNone, kPause, kResume, kReset, kStep, kLoad, kUndo, kRedo, kRevert };
  Action action{Action::kNone};
  std::int64_t steps{1};
  std::uint64_t revert_to{0};  // revert: the change id to return to (0: before the first)
  std::optional<double> time_scale;
  // load:
  std::optional<std::string> scenario;
  std::optional<std::vector<ControllerKind>> controllers;
  std::optional<std::uint64_t> seed;
  // reset only: do it only if nobody uses the session (Session::Control); answers "reset".
  bool if_unused{false};
};
/// The control actions by wire name (decoder, ActionId and the OpenAPI enum read this list).
inline constexpr std::array<std::pair<std::string_view, ControlRequest::Action>, 8>
    kControlActions = {{{"pause", ControlRequest::Action::kPause},
                        {"resume", ControlRequest::Action::kResume},
                        {"reset", ControlRequest::Action::kReset},
                        {"step", ControlRequest::Action::kStep},
                        {"load", ControlRequest::Action::kLoad},
                        {"undo", ControlRequest::Action::kUndo},
                        {"redo", ControlRequest::Action::kRedo},
                        {"revert", ControlRequest::Action::kRevert}}};
std::string_view ActionId(ControlRequest::Action a);
Result<ControlRequest> DecodeControl(std::string_view body, const DecodeLimits& lim = {});

/// Query parameter helpers: `since` (a finite number) and `format` (json|csv).
Result<double> DecodeSince(std::string_view text);

}  // namespace quadlab
