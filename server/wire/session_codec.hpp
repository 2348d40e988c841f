// JSON of what a live session answers (live/session_types.hpp), for the handlers in api/. The
// session itself never encodes: it returns these structs (and its SSE events go through
// session_events.hpp). Not in the fuzzer's build (tests/CMakeLists.txt): encoders only.
#pragma once

#include "codec.hpp"
#include "session_types.hpp"

namespace quadlab {

/// GET /api/sessions (one element), POST /api/sessions ("session").
Json SessionInfoToJson(const SessionInfo& s);
/// Schema Status: {"session","status","reason","vehicles","t","time_scale","realtime",
/// "scenario","seq"}.
Json SessionStateToJson(const SessionState& s);
/// The status object, then "reset" when the request had if_unused.
Json ControlOutcomeToJson(const ControlOutcome& o);
/// {"session", "changed": {key: new value}}.
Json PatchOutcomeToJson(const PatchOutcome& o);
/// {"session", "reference": {x, y, z, yaw}}.
Json ReferenceOutcomeToJson(const ReferenceOutcome& o);
/// [{...spec, "id", "active", "state", "end", "remaining"}] (DisturbancesToJson, codec.hpp).
Json DisturbanceListToJson(const DisturbanceList& d);
/// Schema ParamHistory: {"capacity","can_undo","can_redo","changes":[...],"session"}.
Json ParamHistoryToJson(const ParamHistory& h);

}  // namespace quadlab
