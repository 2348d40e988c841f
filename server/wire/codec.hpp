// JSON / CSV codec of the QuadLab wire format (docs/api.md): pure functions, no sockets, no
// threads. This header holds the functions on JSON values (nlohmann::ordered_json: members keep
// their insertion order); the message types and the text-level encoders and decoders are in
// messages.hpp, which it includes. Encoders never emit a non-finite number (NaN and infinities
// become null). Decoders never throw: they return a value or an ApiError.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "messages.hpp"

namespace quadlab {

using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// Errors and numbers

/// {"error": {"code","message","field"?,"errors"?}} (EncodeError is its text).
Json ErrorToJson(const ApiError& e);
/// A finite value as a JSON number, anything else as null.
Json Num(double v);

// ---------------------------------------------------------------------------------------------
// Series (batch runs, history) and metrics

/// {"status": "ok"|"diverged"|"runaway", "failure": {"t","reason"} | null} members of a vehicle.
void AddFailureJson(Json& vehicle, const VehicleFailure& f);
/// {"rise_time",...,"recovery_time"} of one axis; NaN -> null.
Json AxisMetricsToJson(const AxisMetrics& m);
/// {"x":{...},"y":{...},"z":{...},"roll":{...},"pitch":{...},"yaw":{...}}
Json MetricsToJson(const std::array<AxisMetrics, 6>& m);
/// Columnar samples {"controller", "t":[...], "x":[...], ...} of one vehicle.
Json SamplesToJson(ControllerKind kind, const std::vector<Sample>& samples);

// ---------------------------------------------------------------------------------------------
// Live frames and the tables

/// The frame / snapshot of docs/api.md (EncodeFrame, messages.hpp, is its text).
Json FrameToJson(const Simulation& sim, const FrameMeta& meta,
                 const std::vector<std::vector<Sample>>& samples);
/// The disturbances of a simulation at its current time (id, spec, active, remaining).
Json DisturbancesToJson(const Simulation& sim);
/// The same for `items` at time `t` (a session's list, taken under its lock).
Json DisturbancesToJson(double t, const std::vector<ActiveDisturbance>& items);
Json DisturbanceSpecToJson(const DisturbanceSpec& s);
/// The parameter table with the values of `p`: [{"key","group",...,"value","kind","doc"}].
Json ParamsToJson(const Params& p);
Json ParamInfoToJson(const ParamInfo& info);
Json ScenariosToJson();
Json ControllersToJson();
Json ReferenceToJson(const Reference& r);

// ---------------------------------------------------------------------------------------------
// Decoders of a parsed document (the text-level ones, messages.hpp, parse and call these)

/// Parses a JSON document (400 bad_json if malformed; empty body -> empty object if allowed).
Result<Json> ParseJsonBody(std::string_view body, bool empty_is_object = false);
Result<ParamPatchRequest> DecodeParamPatchJson(const Json& j, const DecodeLimits& lim = {});
Result<DisturbanceSpec> DecodeDisturbanceJson(const Json& j, double now,
                                              std::string_view path = "");
Result<ReferencePatch> DecodeReferenceJson(const Json& j, const DecodeLimits& lim = {});

}  // namespace quadlab
