// POST /api/analyze (issue 16): linear analysis of a live session's vehicles or of a scenario
// with parameters, answered as JSON (docs/api.md, docs/analysis.md). Eigen stays inside
// src/analysis.cpp: this translation unit only sees plain vectors.
#pragma once

#include <string_view>

#include "codec.hpp"
#include "session.hpp"

namespace quadlab {

inline constexpr int kMaxAnalyzePoints = 2000;  // frequencies per response (API limit)

/// Decodes the request, takes the operating point (a consistent snapshot of the session, or a
/// fresh simulation of the scenario) and runs Analyze for each selected vehicle. Errors: 400
/// (malformed, wrong type, unknown key), 404 (unknown session), 422 (unknown axis or
/// controller, bad grid, no equilibrium, no linearisation, diverged).
Result<Json> RunAnalyze(std::string_view body, SessionManager& sessions, const DecodeLimits& lim);

}  // namespace quadlab
