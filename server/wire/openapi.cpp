// OpenAPI 3.0 document generated from the route table and the parameter table, so that the
// document cannot drift from what the server routes and validates.
#include <cmath>
#include <regex>

#include "api.hpp"
#include "gainset.hpp"
#include "simulate_fields.hpp"

namespace quadlab {

namespace {

Json Ref(const std::string& name) { return Json{{"$ref", "#/components/schemas/" + name}}; }

Json NumberSchema(const std::string& description) {
  return Json{{"type", "number"}, {"description", description}};
}

Json StringEnum(const std::vector<std::string>& values, const std::string& description) {
  return Json{{"type", "string"}, {"enum", values}, {"description", description}};
}

template <class List>
std::vector<std::string> Ids(const List& ids) {
  return std::vector<std::string>(ids.begin(), ids.end());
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

Json Schemas() {
  Json sc = Json::object();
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
  const DecodeLimits lim{};
  Json controllers = {{"type", "array"},
                      {"minItems", 1},
                      {"maxItems", lim.max_controllers},
                      {"uniqueItems", true},
                      {"items", StringEnum(ControllerIdList(), "controller id")}};
  Json scenario = StringEnum(ScenarioIdList(), "scenario preset id");
  sc["Reference"] = {{"type", "object"},
                     {"additionalProperties", false},
                     {"properties",
                      {{"x", NumberSchema("m")},
                       {"y", NumberSchema("m")},
                       {"z", NumberSchema("m")},
                       {"yaw", NumberSchema("rad")}}}};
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
  Json axis_metrics = Json::object();
  for (auto a : kAxisNames)
    axis_metrics[std::string(a)] = {{"type", "object"}, {"properties", metric}};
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
  const Json vehicle_status = StringEnum(
      {"ok", "diverged", "runaway"},
      "diverged: non-finite or absurd state; runaway: left the box of limits.box m around the "
      "reference or tilted past limits.tilt. A failed vehicle's series end at failure.t.");
  const Json failure = {
      {"type", "object"},
      {"nullable", true},
      {"properties",
       {{"t", {{"type", "number"}, {"description", "sim time of the failure (s)"}}},
        {"reason", {{"type", "string"}}}}}};
  const Json session_status = StringEnum(
      {"running", "paused", "partial", "diverged"},
      "partial: running, some vehicles failed (diverged or ran away), the others fly on; "
      "diverged: every vehicle failed");
  const Json run_status = StringEnum(
      {"ok", "partial", "diverged"},
      "partial: some vehicles failed and the others flew on; diverged: every vehicle failed");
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
  {
    // GET/POST /api/sessions/{id}/params/bandwidth (server/tuning_api.cpp, src/tuning.hpp).
    const Json bw = {
        {"type", "object"},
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
  {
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
            {"description",
             "which vehicles (session) or controllers (scenario; default pid-adrc)"}}},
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
  {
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
  }
  sc["GainSetApply"] = {{"type", "object"},
                        {"required", {"name"}},
                        {"additionalProperties", false},
                        {"properties", {{"name", {{"type", "string"}}}}}};
  return sc;
}

}  // namespace

Json BuildOpenApi(const std::vector<Route>& routes, const std::string& version) {
  Json paths = Json::object();
  static const std::regex param_re(R"(\{([A-Za-z_]+)\})");
  for (const auto& r : routes) {
    Json op = Json::object();
    op["operationId"] = r.operation_id;
    op["summary"] = r.summary;
    Json params = Json::array();
    for (auto it = std::sregex_iterator(r.path.begin(), r.path.end(), param_re);
         it != std::sregex_iterator(); ++it) {
      params.push_back(Json{{"name", (*it)[1].str()},
                            {"in", "path"},
                            {"required", true},
                            {"schema", {{"type", "string"}}}});
    }
    for (const auto& q : r.query) {
      Json schema = q == "format" ? Json{{"type", "string"}, {"enum", {"json", "csv"}}}
                                  : Json{{"type", "number"}};
      params.push_back(Json{{"name", q}, {"in", "query"}, {"required", false}, {"schema", schema}});
    }
    if (!params.empty()) op["parameters"] = std::move(params);
    if (r.batch)
      op["description"] =
          "At most two batch runs at once (503 limit_reached). A run still computing after 1 s "
          "is answered 200 with a chunked JSON body that starts with spaces (one every 250 ms "
          "while it runs; JSON allows white space before the value): a client that went away "
          "makes such a write fail and its run is cancelled, its slot free at once. A "
          "half-closed client (it sent its whole request) is answered. A CSV answer sends its "
          "first line (the column names) a byte at a time instead: the same bytes as an "
          "unpadded answer. Shutdown cancels every run.";
    if (!r.request_schema.empty()) {
      op["requestBody"] = {
          {"required", r.request_schema != "SessionSpec" && r.request_schema != "SimulateSpec"},
          {"content", {{"application/json", {{"schema", Ref(r.request_schema)}}}}}};
    }
    Json content = Json::object();
    Json schema = r.response_schema.empty() ? Json{{"type", "object"}} : Ref(r.response_schema);
    if (r.content_type == "application/json") {
      content["application/json"] = {{"schema", schema}};
      if (r.response_schema == "Series" || r.response_schema == "SimulateResult")
        content["text/csv"] = {{"schema", {{"type", "string"}}}};
    } else {
      content[r.content_type] = {{"schema", {{"type", "string"}}}};
    }
    op["responses"] = {
        {std::to_string(r.success), {{"description", r.summary}, {"content", content}}},
        {"default",
         {{"description", "error"},
          {"content", {{"application/json", {{"schema", Ref("Error")}}}}}}}};
    // Access control (issue 20, docs/security.md): the role each route needs.
    const Json error_body = {{"application/json", {{"schema", Ref("Error")}}}};
    op["x-quadlab-role"] = std::string(RoleName(r.role));
    if (r.role == Role::kNone) {
      op["security"] = Json::array(
          {Json::object(), Json{{"bearer", Json::array()}}, Json{{"cookie", Json::array()}}});
    } else {
      op["responses"]["401"] = {
          {"description",
           "no token or a wrong one (when the server needs a token: always beyond loopback)"},
          {"content", error_body}};
      op["responses"]["429"] = {
          {"description",
           "too many wrong tokens from this address; the Retry-After header says when to retry"},
          {"content", error_body}};
      if (r.role == Role::kOperator)
        op["responses"]["403"] = {
            {"description",
             "forbidden_role: the viewer token may not do this; or forbidden_origin: a request "
             "from another web site"},
            {"content", error_body}};
    }
    if (r.operation_id == "dashboard")
      op["responses"]["303"] = {
          {"description",
           "GET /?token=TOKEN: a valid token is set as the HttpOnly SameSite=Strict cookie "
           "quadlab-token-PORT and the browser is sent to / without it in the address bar"}};
    std::string method = r.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[r.path][method] = std::move(op);
  }
  return Json{
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "QuadLab API"},
        {"version", version},
        {"description",
         "Real-time quadrotor control lab: PID/ADRC (and SMC, PID, LADRC) sessions, "
         "Server-Sent Events, batch runs. SI units, radians. See docs/api.md."}}},
      {"servers", Json::array({Json{{"url", "http://127.0.0.1:8080"}}})},
      {"paths", std::move(paths)},
      // Operator or viewer token; needed beyond loopback, optional on it (--token).
      {"security", Json::array({Json{{"bearer", Json::array()}}, Json{{"cookie", Json::array()}}})},
      {"components",
       {{"schemas", Schemas()},
        {"securitySchemes",
         {{"bearer",
           {{"type", "http"},
            {"scheme", "bearer"},
            {"description",
             "Authorization: Bearer TOKEN (the operator or the viewer token printed at "
             "start-up)"}}},
          {"cookie",
           {{"type", "apiKey"},
            {"in", "cookie"},
            {"name", "quadlab-token-PORT"},
            {"description",
             "set by GET /?token=TOKEN; PORT is the server's port (browsers share "
             "cookies between ports)"}}}}}}}};
}

}  // namespace quadlab
