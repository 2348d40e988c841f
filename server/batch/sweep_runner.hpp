// Runs a sweep (src/sweep.hpp) on all cores and encodes its result. Shared by `quadlab run
// --sweep...` and `POST /api/simulate` with a "sweep" member.
#pragma once

#include <string>
#include <vector>

#include "codec.hpp"
#include "sweep.hpp"

namespace quadlab {

/// Runs every member of `spec` on `threads` worker threads (0: hardware concurrency), members
/// handed out one at a time through an atomic counter. The result is ordered by member index
/// and does not depend on the thread count. `spec` must validate (ValidateSweep). When
/// `cancel` is set, no further member starts, the running ones stop within kCancelPollSteps
/// steps, and RunCancelled is thrown once every thread has stopped.
std::vector<SweepMember> RunSweepParallel(const SweepSpec& spec, unsigned threads = 0,
                                          const CancelFlag* cancel = nullptr);

/// {"scenario","duration","size","members":[{"index","set","seed","drawn":{...},"status",
///  "reason","metrics":[{"controller","metrics":{axis:{...}}}]}],
///  "summary":[{"controller","axis","metric","p5","p50","p95","mean","n"}] (settling_time,
///  overshoot, iae, peak_deviation, recovery_time of every axis),
///  "envelope":{"t":[...],"percentiles":[5,25,50,75,95],
///              "vehicles":[{"controller","columns":{col:{"p5":[...],...}}}]}}
Json SweepToJson(const SweepSpec& spec, const std::vector<SweepMember>& members,
                 const Envelope& env);

}  // namespace quadlab
