// The batch request's decoder (POST /api/simulate, and `quadlab run`'s flags made into the
// same body): its fields and ranges are declared in simulate_fields.hpp.
#include <cmath>
#include <string>

#include "codec.hpp"
#include "decode_support.hpp"
#include "simulate_fields.hpp"  // SimulateFields: the ranges of the batch request
#include "sweep.hpp"            // SweepSteps

namespace quadlab {

using namespace decode;  // NOLINT: the wire layer's own helpers

namespace {

/// The "sweep" member; `s` is the rest of the request (duration, sample period, controllers).
Result<SweepRequest> DecodeSweepJson(const Json& j, const SimulateSpec& s,
                                     const DecodeLimits& lim) {
  if (!j.is_object()) return BadType("sweep", "an object");
  if (auto e = CheckKeys(j, "sweep",
                         {"param_sets", "seeds", "uncertainty", "envelope_period",
                          "envelope_columns", "counterfactual"}))
    return *e;
  if (s.reference)
    return MakeError(422, "invalid", "reference cannot be combined with sweep", "reference");
  SweepRequest w;
  if (auto it = j.find("param_sets"); it != j.end()) {
    if (!it->is_array()) return BadType("sweep.param_sets", "an array of parameter objects");
    if (it->size() > lim.max_sweep_members) {
      return MakeError(
          422, "out_of_range",
          "sweep.param_sets has more than " + std::to_string(lim.max_sweep_members) + " entries",
          "sweep.param_sets");
    }
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string f = "sweep.param_sets[" + std::to_string(i) + "]";
      auto p = DecodeParamPatchJson((*it)[i], lim);
      if (!p) {
        ApiError e = p.error();
        e.field = f;
        e.message = f + ": " + e.message;
        return e;
      }
      // Unknown keys, wrong types and ranges: one 422 listing every error of this set.
      Params check;
      std::vector<ParamError> errors = p.value().errors;
      auto range = ApplyParamPatch(check, p.value().values);
      errors.insert(errors.end(), range.begin(), range.end());
      if (!errors.empty()) {
        ApiError e = ParamErrorsToApiError(errors);
        e.field = f;
        e.message = f + ": " + e.message;
        return e;
      }
      w.param_sets.push_back(p.value().values);
    }
  }
  std::optional<std::uint64_t> seeds;
  if (auto e = ReadUnsigned(j, "sweep", "seeds", 0, lim.max_sweep_members, seeds)) return *e;
  if (seeds) w.seeds = static_cast<std::size_t>(*seeds);
  if (auto it = j.find("uncertainty"); it != j.end()) {
    if (!it->is_object()) return BadType("sweep.uncertainty", "an object");
    for (auto u = it->begin(); u != it->end(); ++u) {
      bool known = false;
      for (const UncertaintyField& f : kUncertaintyFields) known = known || u.key() == f.name;
      if (!known) {
        std::vector<std::string> names;
        for (const UncertaintyField& f : kUncertaintyFields) names.emplace_back(f.name);
        const std::string f = "sweep.uncertainty." + u.key();
        return MakeError(400, "bad_request",
                         "unknown field '" + f + "' (allowed: " + Join(names) + ")", f);
      }
    }
    const SimulateField& f = SimulateFieldAt("sweep.uncertainty");
    for (const UncertaintyField& u : kUncertaintyFields) {
      std::optional<double> v;
      if (auto e = ReadNumber(*it, "sweep.uncertainty", u.name, f.lo, f.hi, v)) return *e;
      if (v) w.ranges.*u.member = *v;
    }
    if (w.seeds == 0 && w.ranges.any())
      return MakeError(422, "invalid", "sweep.uncertainty needs sweep.seeds >= 1", "sweep.seeds");
  }
  if (w.param_sets.empty() && w.seeds == 0)
    return MakeError(422, "invalid", "sweep needs param_sets or seeds (or both)", "sweep");
  {
    std::optional<bool> cf;
    if (auto e = ReadBool(j, "sweep", "counterfactual", cf)) return *e;
    w.counterfactual = cf.value_or(false);
  }
  if (w.members() > lim.max_sweep_members) {
    return MakeError(422, "out_of_range",
                     "the sweep has " + std::to_string(w.members()) + " members (param_sets x " +
                         "seeds); at most " + std::to_string(lim.max_sweep_members),
                     "sweep");
  }
  // The budget counts steps (issue 12): at dt = 1e-4 a member costs ten times what it costs at
  // the default 0.001; the twin runs of counterfactual metrics are as dear as the members.
  const double cost = SweepSteps(w.members(), s.config.controllers.size(), s.duration, s.config.dt,
                                 w.counterfactual);
  if (cost > lim.max_sweep_steps) {
    return MakeError(422, "out_of_range",
                     "members x controllers x duration / dt" +
                         std::string(w.counterfactual ? " x 2 (counterfactual)" : "") + " is " +
                         std::to_string(std::llround(cost)) + " steps; at most " +
                         std::to_string(std::llround(lim.max_sweep_steps)) +
                         " per request (fewer members, a shorter duration or a larger dt)",
                     "sweep");
  }
  std::optional<double> period;
  if (auto e = ReadNumber(j, "sweep", "envelope_period", s.config.sample_period,
                          std::max(s.config.sample_period, s.duration), period))
    return *e;
  if (period) w.envelope_period = *period;
  const double ratio = w.envelope_period / s.config.dt;
  if (std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio) {
    return MakeError(422, "invalid", "sweep.envelope_period must be an integer multiple of dt",
                     "sweep.envelope_period");
  }
  if (auto it = j.find("envelope_columns"); it != j.end()) {
    if (!it->is_array()) return BadType("sweep.envelope_columns", "an array of column names");
    const auto& cols = SampleColumns();
    if (it->size() > cols.size()) {
      return MakeError(422, "out_of_range", "sweep.envelope_columns has too many entries",
                       "sweep.envelope_columns");
    }
    w.envelope_columns.clear();
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string f = "sweep.envelope_columns[" + std::to_string(i) + "]";
      if (!(*it)[i].is_string()) return BadType(f, "a column name");
      const auto& c = (*it)[i].get_ref<const std::string&>();
      if (std::find(cols.begin(), cols.end(), c) == cols.end())
        return MakeError(422, "invalid", "unknown column '" + c.substr(0, 64) + "'", f);
      w.envelope_columns.push_back(c);
    }
  }
  return w;
}

}  // namespace

Result<SimulateSpec> DecodeSimulateSpec(std::string_view body, const DecodeLimits& lim) {
  auto parsed = ParseJsonBody(body, true);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  return Guard<SimulateSpec>([&]() -> Result<SimulateSpec> {
    if (!j.is_object()) return BadType("the body", "a JSON object");
    if (auto e = CheckKeys(j, "",
                           {"scenario", "controllers", "duration", "params", "disturbances", "seed",
                            "sample_period", "dt", "reference", "sweep"}))
      return *e;
    SimulateSpec s;
    std::optional<std::string> scenario;
    if (auto e = ReadString(j, "", "scenario", scenario)) return *e;
    if (scenario) {
      if (auto e = CheckScenario(*scenario, "scenario")) return *e;
      s.config.scenario = *scenario;
    }
    if (auto it = j.find("controllers"); it != j.end()) {
      auto c = DecodeControllers(*it, "controllers", lim);
      if (!c) return c.error();
      s.config.controllers = c.value();
    }
    std::optional<std::uint64_t> seed;
    if (auto e = ReadUnsigned(j, "", "seed", 0, UINT64_MAX, seed)) return *e;
    if (seed) s.config.seed = *seed;
    std::optional<double> dt, sp, duration;
    const SimulateField &fdt = SimulateFieldAt("dt"), &fsp = SimulateFieldAt("sample_period");
    if (auto e = ReadNumber(j, "", "dt", fdt.lo, fdt.hi, dt)) return *e;
    if (dt) s.config.dt = *dt;
    if (auto e = ReadNumber(j, "", "sample_period", fsp.lo, fsp.hi, sp)) return *e;
    if (sp) s.config.sample_period = *sp;
    const double ratio = s.config.sample_period / s.config.dt;
    if (ratio < 1 - 1e-9 || std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio) {
      return MakeError(422, "invalid", "sample_period must be an integer multiple of dt",
                       "sample_period");
    }
    if (auto e = ReadNumber(j, "", "duration", 0, lim.max_batch_duration, duration)) return *e;
    const Scenario* sc = FindScenario(s.config.scenario);
    s.duration = (duration && *duration > 0) ? *duration : (sc ? sc->duration : 20.0);
    if (s.duration > lim.max_batch_duration) {
      return MakeError(422, "out_of_range",
                       "duration must be in " + FormatRange(0, lim.max_batch_duration), "duration");
    }
    const double samples = std::floor(s.duration / s.config.sample_period + 1e-9) + 1;
    if (samples > static_cast<double>(lim.max_batch_samples)) {
      return MakeError(422, "out_of_range",
                       "duration / sample_period gives more than " +
                           std::to_string(lim.max_batch_samples) +
                           " samples per vehicle; raise sample_period or shorten duration",
                       "duration");
    }
    if (j.find("sweep") == j.end()) {
      // A single run's budget in steps (a sweep has its own, below).
      const double steps =
          SweepSteps(1, s.config.controllers.size(), s.duration, s.config.dt, false);
      if (steps > lim.max_run_steps) {
        return MakeError(422, "out_of_range",
                         "controllers x duration / dt is " + std::to_string(std::llround(steps)) +
                             " steps; at most " + std::to_string(std::llround(lim.max_run_steps)) +
                             " per run (a shorter duration, a larger dt or fewer controllers)",
                         "duration");
      }
    }
    if (auto e = ReadParams(j, lim, s.params)) return *e;
    if (auto it = j.find("disturbances"); it != j.end()) {
      if (!it->is_array()) return BadType("disturbances", "an array of disturbance specs");
      if (it->size() > lim.max_disturbances) {
        return MakeError(422, "out_of_range",
                         "more than " + std::to_string(lim.max_disturbances) + " disturbances",
                         "disturbances");
      }
      for (std::size_t i = 0; i < it->size(); ++i) {
        auto d = DecodeDisturbanceJson((*it)[i], 0.0, "disturbances[" + std::to_string(i) + "]");
        if (!d) return d.error();
        s.disturbances.push_back(d.value());
      }
    }
    if (auto it = j.find("reference"); it != j.end()) {
      auto r = DecodeReferenceJson(*it, lim);
      if (!r) {
        ApiError e = r.error();
        if (!e.field.empty()) e.field = "reference." + e.field;
        e.message = "reference: " + e.message;
        return e;
      }
      s.reference = r.value();
    }
    if (auto it = j.find("sweep"); it != j.end()) {
      auto sw = DecodeSweepJson(*it, s, lim);
      if (!sw) return sw.error();
      s.sweep = std::move(sw.value());
    }
    return s;
  });
}

}  // namespace quadlab
