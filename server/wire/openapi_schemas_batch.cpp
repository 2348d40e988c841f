// OpenAPI schemas of POST /api/simulate: the request, sweeps and their results, and the
// series of a batch run (openapi_schemas.hpp).
#include <cmath>

#include "openapi_schemas.hpp"
#include "simulate_fields.hpp"

namespace quadlab::openapi {

namespace {

/// The batch request's fields (simulate_fields.hpp: the one description the decoder and
/// `quadlab run` read too) set the description and the range of their properties in
/// SimulateSpec and Sweep; what the API adds (its budgets) follows the field's own doc.
void ApplySimulateFields(Json& sc, const DecodeLimits& lim) {
  for (const SimulateField& f : SimulateFields()) {
    const bool in_sweep = f.json.rfind("sweep.", 0) == 0;
    const std::string name(in_sweep ? f.json.substr(6) : f.json);
    Json& p = sc[in_sweep ? "Sweep" : "SimulateSpec"]["properties"][name];
    if (p.contains("$ref")) continue;  // params, reference: their own schemas
    const std::string extra = p.value("description", "");
    p["description"] = f.doc + (extra.empty() ? "" : ". " + extra);
    double lo = f.lo, hi = f.hi;
    if (f.json == "duration") hi = lim.max_batch_duration;
    if (f.json == "sweep.seeds") hi = static_cast<double>(lim.max_sweep_members);
    const bool numeric = f.form == SimulateField::Form::kNumber ||
                         (f.form == SimulateField::Form::kInteger && f.json != "seed");
    if (numeric && std::isfinite(lo)) p["minimum"] = lo;
    if (numeric && std::isfinite(hi)) p["maximum"] = hi;
    if (f.form == SimulateField::Form::kWidths)
      for (const UncertaintyField& u : kUncertaintyFields)
        p["properties"][u.name] = {{"type", "number"}, {"minimum", f.lo}, {"maximum", f.hi}};
  }
}

}  // namespace

void AddSimulateSchemas(Json& sc, const SharedParts& parts) {
  const DecodeLimits& lim = parts.lim;
  const Json& controllers = parts.controllers;
  const Json& scenario = parts.scenario;
  const Json& axis_metrics = parts.axis_metrics;
  const Json& vehicle_status = parts.vehicle_status;
  const Json& failure = parts.failure;
  const Json& run_status = parts.run_status;
  sc["SimulateSpec"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"properties",
       {{"scenario", scenario},
        {"controllers", controllers},
        {"duration",
         {{"type", "number"},
          {"minimum", 0},
          {"maximum", lim.max_batch_duration},
          {"description",
           "A single run costs controllers x duration / dt steps, at most " +
               std::to_string(static_cast<long long>(lim.max_run_steps)) +
               " (600 s x all 4 controllers at the default dt = 0.001, a tenth of that at 1e-4); "
               "else 422 out_of_range"}}},
        {"params", Ref("ParamPatch")},
        {"disturbances",
         {{"type", "array"},
          {"maxItems", lim.max_disturbances},
          {"items", Ref("DisturbanceSpec")}}},
        {"seed", {{"type", "integer"}, {"minimum", 0}}},
        {"sample_period", {{"type", "number"}, {"default", 0.01}}},
        {"dt", {{"type", "number"}, {"minimum", 1e-4}, {"maximum", 0.01}, {"default", 0.001}}},
        {"reference", Ref("Reference")},
        {"sweep", Ref("Sweep")}}}};
  Json num_array = {{"type", "array"}, {"items", {{"type", "number"}, {"nullable", true}}}};
  sc["Sweep"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"description",
       "Many runs of the request on all cores: one member per parameter set x seed. Members "
       "<= " +
           std::to_string(lim.max_sweep_members) +
           "; members x controllers x duration / dt (x 2 with counterfactual) <= " +
           std::to_string(static_cast<long long>(lim.max_sweep_steps)) +
           " steps (40 000 simulated s at dt = 0.001, 4 000 at 1e-4). Not with reference or "
           "?format=csv."},
      {"properties",
       {{"param_sets",
         {{"type", "array"}, {"maxItems", lim.max_sweep_members}, {"items", Ref("ParamPatch")}}},
        {"seeds", {{"type", "integer"}, {"minimum", 0}, {"maximum", lim.max_sweep_members}}},
        {"uncertainty", {{"type", "object"}, {"additionalProperties", false}}},
        {"envelope_period", {{"type", "number"}, {"default", 0.1}}},
        {"envelope_columns",
         {{"type", "array"},
          {"items", {{"type", "string"}}},
          {"default", {"x", "y", "z", "roll", "pitch", "yaw"}}}},
        {"counterfactual",
         {{"type", "boolean"},
          {"default", false},
          {"description", "counts twice against the cost limit"}}}}}};
  ApplySimulateFields(sc, lim);
  Json member = {{"type", "object"},
                 {"properties",
                  {{"index", {{"type", "integer"}}},
                   {"set", {{"type", "integer"}}},
                   {"seed", {{"type", "integer"}}},
                   {"drawn",
                    {{"type", "object"},
                     {"description", "the drawn plant.dm / plant.dI / plant.dK"},
                     {"additionalProperties", {{"type", "number"}}}}},
                   {"status", run_status},
                   {"failed",
                    {{"type", "boolean"},
                     {"description", "some vehicle of this member diverged or ran away"}}},
                   {"reason", {{"type", "string"}, {"nullable", true}}},
                   {"vehicles",
                    {{"type", "array"},
                     {"items",
                      {{"type", "object"},
                       {"properties",
                        {{"controller", {{"type", "string"}}},
                         {"status", vehicle_status},
                         {"failure", failure},
                         {"metrics", {{"type", "object"}, {"properties", axis_metrics}}}}}}}}}}}};
  Json summary_row = {{"type", "object"},
                      {"properties",
                       {{"controller", {{"type", "string"}}},
                        {"axis", {{"type", "string"}}},
                        {"metric", {{"type", "string"}}},
                        {"n", {{"type", "integer"}}},
                        {"mean", {{"type", "number"}, {"nullable", true}}},
                        {"p5", {{"type", "number"}, {"nullable", true}}},
                        {"p50", {{"type", "number"}, {"nullable", true}}},
                        {"p95", {{"type", "number"}, {"nullable", true}}}}}};
  Json bands = {{"type", "object"},
                {"properties",
                 {{"p5", num_array},
                  {"p25", num_array},
                  {"p50", num_array},
                  {"p75", num_array},
                  {"p95", num_array}}}};
  Json env_vehicle = {{"type", "object"},
                      {"properties",
                       {{"controller", {{"type", "string"}}},
                        {"columns",
                         {{"type", "object"},
                          {"description", "column -> {p5, p25, p50, p75, p95}: series over t"},
                          {"additionalProperties", bands}}}}}};
  Json envelope = {{"type", "object"},
                   {"properties",
                    {{"t", num_array},
                     {"percentiles", {{"type", "array"}, {"items", {{"type", "number"}}}}},
                     {"vehicles", {{"type", "array"}, {"items", env_vehicle}}}}}};
  sc["SweepResult"] = {{"type", "object"},
                       {"description", "Answer of POST /api/simulate with a sweep"},
                       {"properties",
                        {{"scenario", {{"type", "string"}}},
                         {"duration", {{"type", "number"}}},
                         {"size", {{"type", "integer"}}},
                         {"controllers", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                         {"members", {{"type", "array"}, {"items", member}}},
                         {"summary", {{"type", "array"}, {"items", summary_row}}},
                         {"envelope", envelope}}}};
  sc["SimulateResult"] = {{"oneOf", Json::array({Ref("Series"), Ref("SweepResult")})}};
}

void AddSeriesSchema(Json& sc, const SharedParts& parts) {
  const Json& axis_metrics = parts.axis_metrics;
  const Json& vehicle_status = parts.vehicle_status;
  const Json& failure = parts.failure;
  const Json& run_status = parts.run_status;
  Json columns = Json::object();
  for (const auto& c : SampleColumns())
    columns[c] = {{"type", "array"}, {"items", {{"type", "number"}, {"nullable", true}}}};
  sc["Series"] = {
      {"type", "object"},
      {"description",
       "Batch result or history; CSV with ?format=csv (columns t,controller,...,status,reason; a "
       "failed vehicle's rows end with a closing row t = failure time, status, reason)"},
      {"properties",
       {{"scenario", {{"type", "string"}}},
        {"duration", {{"type", "number"}}},
        {"dt", {{"type", "number"}}},
        {"sample_period", {{"type", "number"}}},
        {"seed", {{"type", "integer"}}},
        {"status", run_status},
        {"reason", {{"type", "string"}, {"nullable", true}}},
        {"columns", {{"type", "array"}, {"items", {{"type", "string"}}}}},
        {"vehicles",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"properties",
             {{"controller", {{"type", "string"}}},
              {"status", vehicle_status},
              {"failure", failure},
              {"series", {{"type", "object"}, {"properties", columns}}},
              {"metrics", {{"type", "object"}, {"properties", axis_metrics}}}}}}}}}}}};
}

}  // namespace quadlab::openapi
