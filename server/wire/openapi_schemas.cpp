// The OpenAPI schemas' shared helpers and pieces, the service's own schemas (errors, whoami,
// health) and the order of every schema in the document (openapi_schemas.hpp).
#include "openapi_schemas.hpp"

#include <cmath>

#include "gainset.hpp"

namespace quadlab::openapi {

Json Ref(const std::string& name) { return Json{{"$ref", "#/components/schemas/" + name}}; }

Json NumberSchema(const std::string& description) {
  return Json{{"type", "number"}, {"description", description}};
}

Json StringEnum(const std::vector<std::string>& values, const std::string& description) {
  return Json{{"type", "string"}, {"enum", values}, {"description", description}};
}

std::vector<std::string> ActionIds() {
  std::vector<std::string> ids;
  for (const auto& entry : kControlActions) ids.emplace_back(entry.first);
  return ids;
}

std::vector<std::string> ControllerIdList() {
  std::vector<std::string> ids;
  for (auto k : kAllControllers) ids.emplace_back(ControllerId(k));
  return ids;
}

std::vector<std::string> ScenarioIdList() {
  std::vector<std::string> ids;
  for (const auto& s : Scenarios()) ids.push_back(s.id);
  return ids;
}

Json ParamPatchSchema() {
  Json props = Json::object();
  for (const auto& p : ParamTable()) {
    Json s = Json::object();
    std::string desc = p.group + ": " + p.label;
    if (!p.unit.empty()) desc += " [" + p.unit + "]";
    if (!p.doc.empty()) desc += ". " + p.doc;
    if (p.kind == ParamKind::kBool) {
      s["oneOf"] = Json::array(
          {Json{{"type", "boolean"}}, Json{{"type", "integer"}, {"minimum", 0}, {"maximum", 1}}});
    } else {
      s["type"] = p.kind == ParamKind::kInteger ? "integer" : "number";
      s["minimum"] = Num(p.min);
      s["maximum"] = Num(p.max);
      s["multipleOf"] = p.kind == ParamKind::kInteger ? Json(1) : Json(nullptr);
      if (s["multipleOf"].is_null()) s.erase("multipleOf");
    }
    s["default"] = Num(p.def);
    s["description"] = desc;
    props[p.key] = std::move(s);
  }
  return Json{{"type", "object"},
              {"description", "Parameter changes by key; all applied or none (422)."},
              {"properties", std::move(props)},
              {"additionalProperties", false}};
}

SharedParts MakeSharedParts() {
  SharedParts parts;
  const DecodeLimits& lim = parts.lim;
  parts.controllers = {{"type", "array"},
                       {"minItems", 1},
                       {"maxItems", lim.max_controllers},
                       {"uniqueItems", true},
                       {"items", StringEnum(ControllerIdList(), "controller id")}};
  parts.scenario = StringEnum(ScenarioIdList(), "scenario preset id");
  Json metric = Json::object();
  for (const auto& m : MetricNames()) metric[m] = {{"type", "number"}, {"nullable", true}};
  // The disturbance figures, after the last deterministic disturbance onset t_d (model.md §7).
  metric["peak_deviation"]["description"] =
      "counterfactual: max |y - y_undisturbed| after t_d, y_undisturbed the same run without "
      "the disturbance(s) starting at t_d (noise realisation unchanged). Batch runs "
      "(/api/simulate, quadlab run) only; sweeps with counterfactual: true; null live.";
  metric["recovery_time"]["description"] =
      "counterfactual: from t_d to the last exit of |y - y_undisturbed| from "
      "metrics.recovery_tol (0 if never left, null if not back by the end). Batch only.";
  metric["peak_error"]["description"] =
      "raw: max |ref - y| after t_d, the settling error that was already there included";
  metric["error_recovery_time"]["description"] =
      "raw: from t_d to the last exit of |ref - y| from metrics.recovery_tol";
  metric["onset_peak_deviation"]["description"] =
      "relative to the error at the onset: max |e(t) - e(t_d)|, e = ref - y. What a live session "
      "measures (it has no counterfactual), and sweeps without counterfactual: true.";
  metric["onset_recovery_time"]["description"] =
      "relative to the error at the onset: from t_d to the last exit of |e(t) - e(t_d)| from "
      "metrics.recovery_tol";
  // Not metrics but their time origins (so not summarised by sweeps): settling_time counts from
  // segment_start; a page restates it from disturbance_onset when it ended after it.
  metric["segment_start"] = {
      {"type", "number"},
      {"nullable", true},
      {"description", "session time (s) of the step segment's start (the last reference change)"}};
  metric["disturbance_onset"] = {
      {"type", "number"},
      {"nullable", true},
      {"description",
       "session time (s) of the last deterministic disturbance onset t_d; null: none"}};
  parts.axis_metrics = Json::object();
  for (auto a : kAxisNames)
    parts.axis_metrics[std::string(a)] = {{"type", "object"}, {"properties", metric}};
  parts.vehicle_status = StringEnum(
      {"ok", "diverged", "runaway"},
      "diverged: non-finite or absurd state; runaway: left the box of limits.box m around the "
      "reference or tilted past limits.tilt. A failed vehicle's series end at failure.t.");
  parts.failure = {{"type", "object"},
                   {"nullable", true},
                   {"properties",
                    {{"t", {{"type", "number"}, {"description", "sim time of the failure (s)"}}},
                     {"reason", {{"type", "string"}}}}}};
  parts.session_status = StringEnum(
      {"running", "paused", "partial", "diverged"},
      "partial: running, some vehicles failed (diverged or ran away), the others fly on; "
      "diverged: every vehicle failed");
  parts.run_status = StringEnum(
      {"ok", "partial", "diverged"},
      "partial: some vehicles failed and the others flew on; diverged: every vehicle failed");
  return parts;
}

void AddServiceSchemas(Json& sc) {
  sc["Error"] = {{"type", "object"},
                 {"required", {"error"}},
                 {"properties",
                  {{"error",
                    {{"type", "object"},
                     {"required", {"code", "message"}},
                     {"properties",
                      {{"code", {{"type", "string"}}},
                       {"message", {{"type", "string"}}},
                       {"field", {{"type", "string"}}},
                       {"errors",
                        {{"type", "array"},
                         {"items",
                          {{"type", "object"},
                           {"properties",
                            {{"field", {{"type", "string"}}},
                             {"code", {{"type", "string"}}},
                             {"message", {{"type", "string"}}}}}}}}}}}}}}}};
  sc["WhoAmI"] = {{"type", "object"},
                  {"properties",
                   {{"role", StringEnum({"operator", "viewer"}, "the role of the caller's token")},
                    {"token_required", {{"type", "boolean"}}},
                    {"can_write", {{"type", "boolean"}}}}}};
  sc["Health"] = {{"type", "object"},
                  {"description",
                   "Without a valid token (when the server needs one): only {\"status\": \"ok\"}"},
                  {"required", {"status"}},
                  {"properties",
                   {{"status", {{"type", "string"}}},
                    {"version", {{"type", "string"}}},
                    {"instance",
                     {{"type", "string"},
                      {"description",
                       "Random id of this server process: changes when the server restarts "
                       "(every session is then new)"}}},
                    {"sessions", {{"type", "integer"}}},
                    {"streams", {{"type", "integer"}}},
                    {"limits",
                     {{"type", "object"},
                      {"description",
                       "request limits a client offers choices from, e.g. "
                       "{\"time_scale\": {\"min\": 0.1, \"max\": 10}}"}}}}}};
}

Json Schemas() {
  const SharedParts parts = MakeSharedParts();
  Json sc = Json::object();
  AddServiceSchemas(sc);
  AddParamSchemas(sc);
  AddSessionSpecSchema(sc, parts);
  AddSimulateSchemas(sc, parts);
  AddTuningSchemas(sc);
  AddAnalyzeSchemas(sc);
  AddControlSchemas(sc, parts);
  AddSeriesSchema(sc, parts);
  AddFrameSchema(sc, parts);
  AddGainSetSchemas(sc);
  AddParamHistorySchema(sc);
  AddCompareSchemas(sc, parts);
  return sc;
}

}  // namespace quadlab::openapi
