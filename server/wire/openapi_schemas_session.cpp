// OpenAPI schemas of the live session: its parameters, disturbances and reference, the
// session spec, control and status, the stream frame and the change history
// (openapi_schemas.hpp).
#include "openapi_schemas.hpp"

namespace quadlab::openapi {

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
  const DisturbanceLimits dl{};
  sc["DisturbanceSpec"] = {
      {"type", "object"},
      {"required", {"kind", "channel"}},
      {"additionalProperties", false},
      {"properties",
       {{"kind", StringEnum(Ids(kDisturbanceKindIds), "signal")},
        {"channel", StringEnum(Ids(kChannelIds), "channel")},
        {"magnitude",
         {{"type", "number"},
          {"minimum", -dl.max_magnitude},
          {"maximum", dl.max_magnitude},
          {"default", 1},
          {"description", "m/s^2 or rad/s^2 (impulse: m/s or rad/s; noise/dryden: std/rms)"}}},
        {"start",
         {{"type", "number"},
          {"nullable", true},
          {"minimum", 0},
          {"maximum", dl.max_start},
          {"description", "s (sim time); absent or null: now"}}},
        {"duration",
         {{"type", "number"},
          {"nullable", true},
          {"exclusiveMinimum", true},
          {"minimum", 0},
          {"description", "s; absent or null: until cleared (gust: 2 s)"}}},
        {"frequency",
         {{"type", "number"}, {"minimum", 0}, {"maximum", dl.max_frequency}, {"default", 1}}},
        {"sample_time",
         {{"type", "number"},
          {"minimum", dl.min_sample_time},
          {"maximum", dl.max_sample_time},
          {"default", 0.01}}},
        {"tau",
         {{"type", "number"}, {"minimum", dl.min_tau}, {"maximum", dl.max_tau}, {"default", 1}}}}}};
  sc["Reference"] = {{"type", "object"},
                     {"additionalProperties", false},
                     {"properties",
                      {{"x", NumberSchema("m")},
                       {"y", NumberSchema("m")},
                       {"z", NumberSchema("m")},
                       {"yaw", NumberSchema("rad")}}}};
}

void AddSessionSpecSchema(Json& sc, const SharedParts& parts) {
  const DecodeLimits& lim = parts.lim;
  const Json& controllers = parts.controllers;
  const Json& scenario = parts.scenario;
  sc["SessionSpec"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"properties",
       {{"id", {{"type", "string"}, {"pattern", "^[A-Za-z0-9_-]{1,32}$"}}},
        {"scenario", scenario},
        {"controllers", controllers},
        {"seed", {{"type", "integer"}, {"minimum", 0}}},
        {"realtime",
         {{"type", "boolean"},
          {"default", true},
          {"description", "false: created paused, advanced by control step (or resume)"}}},
        {"time_scale",
         {{"type", "number"},
          {"minimum", lim.min_time_scale},
          {"maximum", lim.max_time_scale},
          {"default", 1}}},
        {"params", Ref("ParamPatch")}}}};
}

void AddControlSchemas(Json& sc, const SharedParts& parts) {
  const DecodeLimits& lim = parts.lim;
  const Json& controllers = parts.controllers;
  const Json& scenario = parts.scenario;
  const Json& vehicle_status = parts.vehicle_status;
  const Json& failure = parts.failure;
  const Json& session_status = parts.session_status;
  sc["Control"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"properties",
       {{"action", StringEnum(ActionIds(),
                              "what to do; undo/redo walk the change history "
                              "(GET .../params/history), revert returns to change `to`")},
        {"to",
         {{"type", "integer"},
          {"minimum", 0},
          {"description", "action revert: the change id to return to (0: before the first)"}}},
        {"steps",
         {{"type", "integer"},
          {"minimum", 1},
          {"maximum", lim.max_steps},
          {"description", "physics steps (action step; pauses first)"}}},
        {"time_scale",
         {{"type", "number"}, {"minimum", lim.min_time_scale}, {"maximum", lim.max_time_scale}}},
        {"scenario", scenario},
        {"controllers", controllers},
        {"seed", {{"type", "integer"}, {"minimum", 0}}},
        {"if_unused",
         {{"type", "boolean"},
          {"description",
           "reset only if nobody uses the session: never changed by a request, no other event "
           "stream, no read in the last 10 s; the answer's \"reset\" says whether it did (the "
           "page restarts an untouched default session this way)"}}}}}};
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
