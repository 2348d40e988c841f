// Tuning by bandwidth on a live session (issue 16 §4): GET/POST
// /api/sessions/{id}/params/bandwidth. The formulas are src/tuning.* (one implementation); this
// file only decodes the request and turns it into one parameter patch, applied as one change.
#pragma once

#include <string_view>

#include "codec.hpp"
#include "params.hpp"

namespace quadlab {

/// {"pid-adrc": {"roll": {"wo", "wc", "b0"}, "pitch": ..., "yaw": ...}, "ladrc": {...}}: the
/// bandwidths the current gains correspond to (CurrentBandwidths).
Json BandwidthsJson(const Params& p);

/// Decodes {"controller": "pid-adrc"|"ladrc", "axes": {"roll": {"wo"?, "wc"?, "b0"?}, ...}}
/// and turns it into the gains of BandwidthPatch for every axis given, against the current
/// parameters `p`: only the gains of the fields given (wo: the ESO's beta1..3 or wo; wc: the
/// law's k1, k2 or wc; b0: b0), so a field left out leaves its gains exactly as they are. Errors:
/// 400 (malformed, wrong type, unknown field), 422 (unknown controller or axis, wo/wc/b0 not > 0,
/// no linear zone to match). The patch's own ranges are checked when it is applied.
Result<ParamPatchRequest> DecodeBandwidthRequest(std::string_view body, const Params& p);

}  // namespace quadlab
