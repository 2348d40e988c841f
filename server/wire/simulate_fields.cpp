#include "simulate_fields.hpp"

#include <limits>
#include <stdexcept>

namespace quadlab {

namespace {

constexpr double kByLimits = std::numeric_limits<double>::quiet_NaN();

std::vector<SimulateField> MakeFields() {
  using F = SimulateField::Form;
  std::string controllers;
  for (ControllerKind k : kAllControllers)
    controllers += (controllers.empty() ? "" : ", ") + std::string(ControllerId(k));
  std::string widths;
  for (const auto& u : kUncertaintyFields)
    widths += (widths.empty() ? "" : ", ") + std::string(u.name);
  // The docs are shared by `quadlab run --help` and the OpenAPI document: they name no door.
  return {
      {"scenario", "--scenario", "ID", F::kString, 0, 0,
       "scenario preset (default paper-4.1; GET /api/scenarios, quadlab run --list)"},
      {"controllers", "--controllers", "A,B", F::kList, 0, 0,
       "controllers, one vehicle each: " + controllers + " (default pid-adrc)"},
      {"duration", "--duration", "S", F::kNumber, 0, kByLimits,
       "simulated seconds; absent or 0: the scenario's own"},
      {"seed", "--seed", "N", F::kInteger, 0, 18446744073709551615.0,
       "seed of every random disturbance (default 1)"},
      {"dt", "--dt", "S", F::kNumber, 1e-4, 0.01, "physics step in s (default 0.001)"},
      {"sample_period", "--sample-period", "S", F::kNumber, 1e-4, 1.0,
       "recording period in s, an integer multiple of dt (default 0.01)"},
      {"params", "--set", "KEY=VALUE", F::kKeyValue, 0, 0,
       "parameter changes (repeatable; the table: GET /api/params)"},
      {"disturbances", "--disturbance", "JSON", F::kJson, 0, 0,
       "disturbances added to the scenario's, e.g. "
       "{\"kind\":\"step\",\"channel\":\"roll\",\"start\":5} (repeatable; docs/api.md)"},
      {"reference", "", "", F::kNone, 0, 0, "set-point override {x, y, z, yaw}"},
      {"sweep.param_sets", "--sweep", "KEY=V1,V2,...", F::kGrid, 0, 0,
       "one member per parameter set, applied after params (repeated flags: the Cartesian "
       "product)"},
      {"sweep.seeds", "--seeds", "N", F::kInteger, 0, kByLimits,
       "Monte Carlo members per parameter set: seeds seed, seed+1, ..."},
      {"sweep.uncertainty", "--uncertainty", "SPEC", F::kWidths, 0, kMaxUncertainty,
       "relative half-widths of uniform draws per member (" + widths +
           "): true mass, inertia, drag = nominal x (1 + U(-w, w)); every disturbance "
           "magnitude x (1 + U(-w, w)); e.g. mass=0.1,inertia=0.2,drag=0.5,disturbance=0.2"},
      {"sweep.counterfactual", "--counterfactual", "", F::kSwitch, 0, 0,
       "also run each member without its last disturbance onset, for the counterfactual "
       "peak_deviation / recovery_time (twice the cost; without it the summary has "
       "onset_peak_deviation / onset_recovery_time)"},
      {"sweep.envelope_period", "--envelope-period", "S", F::kNumber, kByLimits, kByLimits,
       "period of the percentile envelopes in s, a multiple of the sample period, at most "
       "the duration (default 0.1)"},
      {"sweep.envelope_columns", "--envelope-columns", "A,B", F::kList, 0, 0,
       "series columns of the envelopes (default x, y, z, roll, pitch, yaw)"},
  };
}

}  // namespace

const std::vector<SimulateField>& SimulateFields() {
  static const std::vector<SimulateField> fields = MakeFields();
  return fields;
}

const SimulateField& SimulateFieldAt(std::string_view json) {
  for (const SimulateField& f : SimulateFields())
    if (f.json == json) return f;
  throw std::out_of_range("no simulate field " + std::string(json));
}

DecodeLimits CommandLineLimits() {
  DecodeLimits l;
  l.max_batch_duration = 3600;             // s
  l.max_batch_samples = 3600 * 10000 + 1;  // 3600 s at the smallest sample period, 1e-4 s
  l.max_controllers = 8;
  l.max_disturbances = 1024;
  l.max_sweep_members = 100000;
  l.max_run_steps = 3600.0 / 1e-4 * 8;  // every controller twice over at the smallest dt
  l.max_sweep_steps = std::numeric_limits<double>::infinity();  // the user's own cores
  return l;
}

}  // namespace quadlab
