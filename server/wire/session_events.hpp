// The data of a live session's SSE events (docs/api.md, "Events") as text: the session thread
// (live/session.cpp) publishes them and needs no JSON of its own. The frame is EncodeFrame
// (messages.hpp). Defined in session_codec.cpp.
#pragma once

#include <string>
#include <string_view>

#include "params.hpp"
#include "session_types.hpp"

namespace quadlab {

/// `event: status`: the status object with "event": why it was sent.
std::string EncodeStatusEvent(const SessionState& s, std::string_view why);
/// `event: params`: {"session", "values": {key: value}} of every parameter.
std::string EncodeParamsEvent(const std::string& session, const Params& p);

}  // namespace quadlab
