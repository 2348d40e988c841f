// OpenAPI schemas of the gain sets (/api/gainsets, issue 15) and of comparisons
// (openapi_schemas.hpp).
#include "gainset.hpp"
#include "openapi_schemas.hpp"

namespace quadlab::openapi {

void AddGainSetSchemas(Json& sc) {
  // Gain sets (issue 15): the controller keys of the table only (pid, adrc, smc, ladrc, att_pid).
  {
    Json gains = ParamPatchSchema();
    Json only = Json::object();
    for (const ParamInfo* info : GainTable()) only[info->key] = gains["properties"][info->key];
    gains["properties"] = std::move(only);
    gains["description"] =
        "Controller values by key (pid.*, adrc.*, smc.*, ladrc.*, att_pid.*); keys left out "
        "take the table's defaults. Plant and scenario keys are not gains (422 not_a_gain).";
    sc["GainValues"] = std::move(gains);
  }
  const Json gainset_name = {{"type", "string"},
                             {"pattern", "^[A-Za-z0-9 _.-]{1,64}$"},
                             {"description",
                              "1-64 characters of [A-Za-z0-9 _.-]; the server's own sets are "
                              "autosave:<session> and restart:<session>"}};
  const Json gainset_summary = {
      {"name", gainset_name},
      {"note", {{"type", "string"}}},
      {"created", {{"type", "string"}, {"format", "date-time"}}},
      {"updated", {{"type", "string"}, {"format", "date-time"}}},
      {"controllers",
       {{"type", "array"},
        {"items", {{"type", "string"}}},
        {"description", "informational: the controllers it was tuned with"}}},
      {"scenario", {{"type", "string"}, {"description", "informational: the scenario"}}},
      {"non_default",
       {{"type", "integer"}, {"description", "values that differ from the defaults"}}},
      {"reserved", {{"type", "boolean"}, {"description", "an autosave or restart point"}}}};
  sc["GainSetList"] = {{"type", "array"},
                       {"items", {{"type", "object"}, {"properties", gainset_summary}}}};
  {
    Json props = gainset_summary;
    props["params"] = Ref("GainValues");
    props["warnings"] = {{"type", "array"},
                         {"items", {{"type", "string"}}},
                         {"description",
                          "a set saved by another version: keys unknown today, values out of "
                          "today's range (the default is used), keys missing (defaults)"}};
    sc["GainSet"] = {{"type", "object"}, {"properties", std::move(props)}};
  }
  sc["GainSetPut"] = {
      {"type", "object"},
      {"description",
       "params, or from_session (a snapshot of that session's current values), not both. "
       "201 created, 200 replaced; a rejected write changes nothing."},
      {"properties",
       {{"note", {{"type", "string"}, {"maxLength", 2000}}},
        {"params", Ref("GainValues")},
        {"from_session", {{"type", "string"}}},
        {"controllers", {{"type", "array"}, {"items", StringEnum(ControllerIdList(), "")}}},
        {"scenario", StringEnum(ScenarioIdList(), "")}}}};
}

void AddCompareSchemas(Json& sc, const SharedParts& parts) {
  const Json& scenario = parts.scenario;
  Json side = {{"type", "object"},
               {"description",
                "exactly one of gainset, params (gains; keys left out: "
                "defaults), session (its current values)"},
               {"properties",
                {{"gainset", {{"type", "string"}}},
                 {"params", Ref("GainValues")},
                 {"session", {{"type", "string"}}}}}};
  sc["CompareSpec"] = {
      {"type", "object"},
      {"required", {"a", "b"}},
      {"additionalProperties", false},
      {"properties",
       {{"scenario", scenario},
        {"duration", {{"type", "number"}, {"description", "s (default: the scenario's)"}}},
        {"seed", {{"type", "integer"}, {"minimum", 0}}},
        {"controller", StringEnum(ControllerIdList(), "one controller (default pid-adrc)")},
        {"disturbances", {{"type", "array"}, {"items", Ref("DisturbanceSpec")}}},
        {"sample_period", {{"type", "number"}}},
        {"dt", {{"type", "number"}}},
        {"a", side},
        {"b", side}}}};
  Json cell = {
      {"type", "object"},
      {"properties",
       {{"a", {{"type", "number"}, {"nullable", true}}},
        {"b", {{"type", "number"}, {"nullable", true}}},
        {"diff", {{"type", "number"}, {"nullable", true}, {"description", "b - a"}}},
        {"percent",
         {{"type", "number"}, {"nullable", true}, {"description", "100 (b - a) / |a|"}}}}}};
  Json run = {{"type", "object"},
              {"properties",
               {{"series", {{"type", "object"}}},
                {"metrics", {{"type", "object"}}},
                {"status", StringEnum({"ok", "diverged"}, "")},
                {"warnings", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}};
  sc["CompareResult"] = {
      {"type", "object"},
      {"properties",
       {{"a", run},
        {"b", run},
        {"delta",
         {{"type", "object"},
          {"description", "axis -> metric -> {a, b, diff, percent}"},
          {"additionalProperties", {{"type", "object"}, {"additionalProperties", cell}}}}}}}};
  sc["GainSetApply"] = {{"type", "object"},
                        {"required", {"name"}},
                        {"additionalProperties", false},
                        {"properties", {{"name", {{"type", "string"}}}}}};
}

}  // namespace quadlab::openapi
