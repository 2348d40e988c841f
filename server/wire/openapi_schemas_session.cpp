// OpenAPI schemas of the live session: its parameters, disturbances and reference, the
// session spec, control and status, the stream frame and the change history
// (openapi_schemas.hpp).
#include <cmath>

#include "openapi_schemas.hpp"

namespace quadlab::openapi {

Json SchemaOf(const Message& m, const SharedParts& parts) {
  using T = MessageField::Type;
  Json props = Json::object();
  Json required = Json::array();
  for (const MessageField& f : m.fields) {
    const std::string name(f.name);
    if (f.required) required.push_back(name);
    Json p = Json::object();
    switch (f.type) {
      case T::kPart:
        if (f.part == "controllers")
          p = parts.controllers;
        else if (f.part == "scenario")
          p = parts.scenario;
        else
          p = Ref(f.part);
        break;
      case T::kEnum:
        p = {{"type", "string"}, {"enum", f.ids}};
        break;
      case T::kString:
        p = {{"type", "string"}};
        if (!f.pattern.empty()) p["pattern"] = "^" + f.pattern + "$";
        break;
      case T::kBool:
        p = {{"type", "boolean"}};
        if (f.def) p["default"] = *f.def != 0;
        break;
      case T::kNumber:
      case T::kInteger:
        p = {{"type", f.type == T::kNumber ? "number" : "integer"}};
        if (f.nullable) p["nullable"] = true;
        if (f.exclusive_lo) p["exclusiveMinimum"] = true;
        if (std::isfinite(f.lo)) p["minimum"] = f.lo;
        // (An integer bound of 2^64 - 1 is every uint64: no maximum to state.)
        if (std::isfinite(f.hi) && !(f.type == T::kInteger && f.hi >= 1.8446744073709552e19))
          p["maximum"] = f.hi;
        if (f.def) p["default"] = *f.def;
        break;
    }
    if (!f.doc.empty() && f.type != T::kPart)
      p["description"] = f.doc;
    else if (!f.doc.empty())
      p = Json{{"allOf", Json::array({p})}, {"description", f.doc}};
    props[name] = std::move(p);
  }
  Json schema = {{"type", "object"}};
  if (!required.empty()) schema["required"] = std::move(required);
  schema["additionalProperties"] = false;
  schema["properties"] = std::move(props);
  return schema;
}

void AddParamSchemas(Json& sc) {
  sc["Param"] = {{"type", "object"},
                 {"properties",
                  {{"key", {{"type", "string"}}},
                   {"group", {{"type", "string"}}},
                   {"label", {{"type", "string"}}},
                   {"unit", {{"type", "string"}}},
                   {"min", {{"type", "number"}}},
                   {"max", {{"type", "number"}}},
                   {"step", {{"type", "number"}}},
                   {"default", {{"type", "number"}}},
                   {"value", {{"type", "number"}}},
                   {"kind", StringEnum({"real", "integer", "bool"}, "value kind")},
                   {"slider", StringEnum({"linear", "log"},
                                         "how a slider maps its travel: log from slider_min "
                                         "to max where the range spans 3+ decades")},
                   {"slider_min",
                    {{"type", "number"},
                     {"description",
                      "value at the slider's left end (log: > 0; smaller values "
                      "are typed in)"}}},
                   {"doc", {{"type", "string"}}}}}};
  sc["ParamList"] = {{"type", "array"}, {"items", Ref("Param")}};
  sc["ParamPatch"] = ParamPatchSchema();
  const SharedParts parts = MakeSharedParts();
  sc["DisturbanceSpec"] = SchemaOf(DisturbanceMessage(), parts);
  sc["Reference"] = SchemaOf(ReferenceMessage(parts.lim), parts);
}

void AddSessionSpecSchema(Json& sc, const SharedParts& parts) {
  sc["SessionSpec"] = SchemaOf(SessionSpecMessage(parts.lim), parts);
}

void AddControlSchemas(Json& sc, const SharedParts& parts) {
  const Json& vehicle_status = parts.vehicle_status;
  const Json& failure = parts.failure;
  const Json& session_status = parts.session_status;
  sc["Control"] = SchemaOf(ControlMessage(parts.lim), parts);
  sc["Status"] = {
      {"type", "object"},
      {"properties",
       {{"session", {{"type", "string"}}},
        {"status", session_status},
        {"event", StringEnum({"diverged", "vehicle_failed", "pause", "resume", "reset", "step",
                              "load", "time_scale"},
                             "SSE status events: why it was sent (vehicle_failed: one more "
                             "vehicle failed, the others fly on)")},
        {"reason", {{"type", "string"}, {"nullable", true}}},
        {"vehicles",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"properties",
             {{"controller", {{"type", "string"}}},
              {"status", vehicle_status},
              {"failure", failure}}}}}}},
        {"t", {{"type", "number"}}},
        {"time_scale", {{"type", "number"}}},
        {"seq", {{"type", "integer"}}},
        {"reset", {{"type", "boolean"}, {"description", "with if_unused only"}}}}}};
}

void AddFrameSchema(Json& sc, const SharedParts& parts) {
  const Json& axis_metrics = parts.axis_metrics;
  const Json& vehicle_status = parts.vehicle_status;
  const Json& failure = parts.failure;
  const Json& session_status = parts.session_status;
  sc["Frame"] = {{"type", "object"},
                 {"description", "A stream frame / snapshot (docs/api.md)"},
                 {"properties",
                  {{"session", {{"type", "string"}}},
                   {"seq", {{"type", "integer"}}},
                   {"t", {{"type", "number"}}},
                   {"status", session_status},
                   {"reason", {{"type", "string"}, {"nullable", true}}},
                   {"time_scale", {{"type", "number"}}},
                   {"rtf", {{"type", "number"}}},
                   {"scenario", {{"type", "string"}}},
                   {"sample_period", {{"type", "number"}}},
                   {"reference", Ref("Reference")},
                   {"vehicles",
                    {{"type", "array"},
                     {"items",
                      {{"type", "object"},
                       {"description",
                        "controller, status, failure, landed, state, attitude_ref, input, "
                        "disturbance, internals, metrics (docs/api.md)"},
                       {"properties",
                        {{"controller", {{"type", "string"}}},
                         {"status", vehicle_status},
                         {"failure", failure},
                         {"landed",
                          {{"type", "boolean"},
                           {"description",
                            "on the ground plane (plant.ground = 1); always false without it"}}},
                         {"metrics", {{"type", "object"}, {"properties", axis_metrics}}}}}}}}},
                   {"disturbances", {{"type", "array"}, {"items", {{"type", "object"}}}}},
                   {"samples", {{"type", "array"}, {"items", {{"type", "object"}}}}}}}};
}

void AddParamHistorySchema(Json& sc) {
  sc["ParamHistory"] = {
      {"type", "object"},
      {"properties",
       {{"session", {{"type", "string"}}},
        {"capacity", {{"type", "integer"}}},
        {"can_undo", {{"type", "boolean"}}},
        {"can_redo", {{"type", "boolean"}}},
        {"changes",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"properties",
             {{"id", {{"type", "integer"}}},
              {"t", {{"type", "number"}, {"description", "sim time (s)"}}},
              {"wall", {{"type", "string"}, {"format", "date-time"}}},
              {"source",
               {{"type", "string"},
                {"description",
                 "X-QuadLab-Source of the request (page, script, ...; default api), or gainset, "
                 "load, revert"}}},
              {"note", {{"type", "string"}}},
              {"role",
               StringEnum({"operator", "local", ""},
                          "who made it: operator (token in force), local (no token needed), "
                          "\"\" (the server itself)")},
              {"undone", {{"type", "boolean"}, {"description", "undone; redo re-applies it"}}},
              {"changes",
               {{"type", "object"},
                {"additionalProperties",
                 {{"type", "object"},
                  {"properties",
                   {{"old", {{"type", "number"}}}, {"new", {{"type", "number"}}}}}}}}}}}}}}}}}};
}

}  // namespace quadlab::openapi
