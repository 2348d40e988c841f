#include "batch.hpp"

#include <stdexcept>
#include <string>

#include "session.hpp"
#include "sweep_runner.hpp"

namespace quadlab {

Result<std::vector<SeriesResult>> RunSimulate(const SimulateSpec& spec, BatchMeta* meta,
                                              const CancelFlag* cancel) {
  auto built = BuildSimulation(spec.config, spec.params);
  if (!built) return built.error();
  Simulation& sim = *built.value();
  for (const auto& d : spec.disturbances) sim.disturbances().Add(d);
  if (spec.reference) {
    const Reference r = ApplyReferencePatch(sim.CurrentReference(), *spec.reference);
    ReferenceTrajectory traj;
    traj.x = r.x;
    traj.y = r.y;
    traj.z = r.z;
    traj.yaw = r.yaw;
    sim.SetReference(traj);
  }
  auto runs = RunBatch(sim, spec.duration, true, cancel);
  if (meta) *meta = MetaOf(sim, spec.duration);
  return runs;
}

Result<SweepSpec> SweepSpecOf(const SimulateSpec& spec) {
  if (!spec.sweep) return MakeError(422, "invalid", "no sweep in the request", "sweep");
  const SweepRequest& w = *spec.sweep;
  {
    Params check;  // the common parameters: unknown keys, types and ranges in one 422
    if (auto e = ApplyPatchRequest(check, spec.params)) return *e;
  }
  SweepSpec s;
  s.config = spec.config;
  s.duration = spec.duration;
  s.params = spec.params.values;
  s.disturbances = spec.disturbances;
  s.param_sets = w.param_sets;
  s.seeds = w.seeds;
  s.ranges = w.ranges;
  s.envelope_period = w.envelope_period;
  s.counterfactual = w.counterfactual;
  s.envelope_columns = w.envelope_columns;
  if (const std::string e = ValidateSweep(s); !e.empty())
    return MakeError(422, "invalid", "sweep: " + e, "sweep");
  return s;
}

Result<SweepOutcome> RunSimulateSweep(const SimulateSpec& spec, unsigned threads,
                                      const CancelFlag* cancel) {
  auto s = SweepSpecOf(spec);
  if (!s) return s.error();
  try {
    SweepOutcome out;
    out.spec = std::move(s.value());
    out.members = RunSweepParallel(out.spec, threads, cancel);
    out.envelope = ComputeEnvelope(out.spec, out.members);
    return out;
  } catch (const std::invalid_argument& e) {
    return MakeError(422, "invalid", std::string("sweep: ") + e.what(), "sweep");
  }
}

}  // namespace quadlab
