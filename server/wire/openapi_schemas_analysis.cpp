// OpenAPI schemas of bandwidth tuning (.../params/bandwidth) and POST /api/analyze
// (openapi_schemas.hpp).
#include "openapi_schemas.hpp"

namespace quadlab::openapi {

void AddTuningSchemas(Json& sc) {
  // GET/POST /api/sessions/{id}/params/bandwidth (server/tuning_api.cpp, src/tuning.hpp).
  const Json bw = {{"type", "object"},
                   {"properties",
                    {{"wo", {{"type", "number"}, {"description", "observer bandwidth (rad/s)"}}},
                     {"wc", {{"type", "number"}, {"description", "controller bandwidth (rad/s)"}}},
                     {"b0", {{"type", "number"}, {"description", "input gain estimate"}}}}}};
  const Json per_axis = {{"type", "object"},
                         {"properties", {{"roll", bw}, {"pitch", bw}, {"yaw", bw}}}};
  const Json all = {{"type", "object"},
                    {"description",
                     "per controller (pid-adrc, ladrc) and attitude axis: the bandwidths the "
                     "current gains correspond to (pid-adrc: wo = beta1/3, wc = k2 / (2 "
                     "delta_c^(1-alpha4)))"},
                    {"properties", {{"pid-adrc", per_axis}, {"ladrc", per_axis}}}};
  sc["Bandwidths"] = {{"type", "object"},
                      {"properties", {{"session", {{"type", "string"}}}, {"bandwidths", all}}}};
  Json bw_in = bw;
  bw_in["additionalProperties"] = false;
  bw_in["description"] = "each > 0; a missing one keeps the axis's current value";
  sc["BandwidthRequest"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"required", Json::array({"controller", "axes"})},
      {"description",
       "ladrc: sets ladrc.<axis>.wo, .wc, .b0. pid-adrc: beta1 = 3wo, beta2 = 3wo^2 "
       "delta^(1-alpha1), beta3 = wo^3 delta^(1-alpha2), k1 = wc^2 delta_c^(1-alpha3), k2 = "
       "2wc delta_c^(1-alpha4), b0 (the linear-zone equivalent of the LADRC poles). All axes "
       "in one change, all or nothing (422 invalid_params names a gain out of its range)."},
      {"properties",
       {{"controller", StringEnum({"pid-adrc", "ladrc"}, "which controller's gains")},
        {"axes",
         {{"type", "object"},
          {"additionalProperties", false},
          {"properties", {{"roll", bw_in}, {"pitch", bw_in}, {"yaw", bw_in}}}}}}}};
  sc["BandwidthResult"] = {{"type", "object"},
                           {"properties",
                            {{"session", {{"type", "string"}}},
                             {"changed",
                              {{"type", "object"},
                               {"additionalProperties", {{"type", "number"}}},
                               {"description", "every gain key set, with its new value"}}},
                             {"bandwidths", all}}}};
}

void AddAnalyzeSchemas(Json& sc) {
  // POST /api/analyze (server/analysis_api.cpp, docs/analysis.md).
  const Json axes = StringEnum(Ids(kAxisNames), "axis");
  const Json nums = {{"type", "array"}, {"items", {{"type", "number"}, {"nullable", true}}}};
  const Json nnum = {{"type", "number"}, {"nullable", true}};
  const Json response = {{"type", "object"},
                         {"properties", {{"w", nums}, {"mag_db", nums}, {"phase_deg", nums}}}};
  Json loop = response;
  loop["description"] =
      "L(e^{jwh}) broken at the axis's plant input (U1 for z, U2..U4 for roll, pitch, yaw, "
      "the commanded acceleration for x, y); margins null when there is no crossing";
  for (const char* k : {"gain_margin_db", "phase_crossover", "gain_margin_low_db",
                        "phase_crossover_low", "phase_margin_deg", "crossover", "ms"})
    loop["properties"][k] = nnum;
  sc["AnalyzeRequest"] = {
      {"type", "object"},
      {"additionalProperties", false},
      {"description", "Exactly one of session or scenario."},
      {"properties",
       {{"session", {{"type", "string"}, {"description", "a live session id"}}},
        {"scenario", StringEnum(ScenarioIdList(), "a scenario preset (with params)")},
        {"params", Ref("ParamPatch")},
        {"controller",
         {{"oneOf", Json::array({StringEnum(ControllerIdList(), "one controller"),
                                 {{"type", "array"}, {"items", {{"type", "string"}}}}})},
          {"description", "which vehicles (session) or controllers (scenario; default pid-adrc)"}}},
        {"operating_point",
         {{"oneOf", Json::array({StringEnum({"hover", "current"},
                                            "hover at the reference (default) or the "
                                            "vehicle's current state (session only)"),
                                 Ref("Reference")})},
          {"description", "hover point {x, y, z, yaw}; missing fields: the current reference"}}},
        {"axes", {{"type", "array"}, {"items", axes}}},
        {"w_min", {{"type", "number"}, {"default", 0.01}, {"description", "rad/s"}}},
        {"w_max",
         {{"type", "number"},
          {"default", 1000},
          {"description", "rad/s; capped at 0.999 pi/dt (Nyquist)"}}},
        {"points", {{"type", "integer"}, {"minimum", 2}, {"maximum", 2000}, {"default", 200}}},
        {"dt",
         {{"type", "number"},
          {"minimum", 0.0001},
          {"maximum", 0.01},
          {"default", 0.001},
          {"description", "physics step for a scenario (s)"}}}}}};
  const Json pole = {
      {"type", "object"},
      {"properties",
       {{"re", nnum},
        {"im", nnum},
        {"wn", nnum},
        {"zeta", nnum},
        {"z_re", {{"type", "number"}}},
        {"z_im", {{"type", "number"}}},
        {"z_abs", {{"type", "number"}}},
        {"dominant_states", {{"type", "array"}, {"items", {{"type", "string"}}}}},
        {"participation", nums}}},
      {"description", "s = ln(z)/h (null for z = 0, a pure delay), wn = |s|, zeta = -Re s/|s|"}};
  const Json vehicle = {
      {"type", "object"},
      {"properties",
       {{"vehicle", {{"type", "integer"}}},
        {"controller", {{"type", "string"}}},
        {"h", {{"type", "number"}}},
        {"operating_point", {{"type", "object"}}},
        {"stable", {{"type", "boolean"}}},
        {"spectral_radius", {{"type", "number"}}},
        {"poles", {{"type", "array"}, {"items", pole}}},
        {"loops", {{"type", "object"}, {"additionalProperties", loop}}},
        {"disturbance_response", {{"type", "object"}, {"additionalProperties", response}}},
        {"linear_zone", {{"type", "object"}}},
        {"perturbation", {{"type", "object"}, {"additionalProperties", {{"type", "number"}}}}},
        {"notes", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}};
  sc["AnalyzeResult"] = {{"type", "object"},
                         {"properties", {{"vehicles", {{"type", "array"}, {"items", vehicle}}}}}};
}

}  // namespace quadlab::openapi
