// The batch path (issue 11): `POST /api/simulate` and `quadlab run` fill the same request
// (SimulateSpec, decoded by DecodeSimulateSpec in codec.hpp, its fields declared once in
// simulate_fields.hpp) and run it through the functions here.
#pragma once

#include <vector>

#include "codec.hpp"
#include "simulate_fields.hpp"
#include "sweep.hpp"

namespace quadlab {

/// Runs a decoded single-run request through the core. Throws RunCancelled (sim.hpp) when
/// `cancel` is set.
Result<std::vector<SeriesResult>> RunSimulate(const SimulateSpec& spec, BatchMeta* meta,
                                              const CancelFlag* cancel = nullptr);

/// The sweep of a decoded request with a "sweep" member (422 if it does not validate).
Result<SweepSpec> SweepSpecOf(const SimulateSpec& spec);

/// A finished sweep: what it ran, every member, and the percentile envelopes.
struct SweepOutcome {
  SweepSpec spec;
  std::vector<SweepMember> members;
  Envelope envelope;
};
/// Runs every member of the request's sweep on `threads` threads (0: all cores). Throws
/// RunCancelled when `cancel` is set.
Result<SweepOutcome> RunSimulateSweep(const SimulateSpec& spec, unsigned threads = 0,
                                      const CancelFlag* cancel = nullptr);

}  // namespace quadlab
