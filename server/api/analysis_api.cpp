#include "analysis_api.hpp"

#include <cmath>
#include <numbers>
#include <set>

#include "analysis.hpp"
#include "controller_state.hpp"

namespace quadlab {

namespace {

constexpr const char* kAxisIds[kAnalysisAxes] = {"x", "y", "z", "roll", "pitch", "yaw"};
constexpr const char* kPlantIds[12] = {"x",    "y",     "z",   "vx", "vy", "vz",
                                       "roll", "pitch", "yaw", "p",  "q",  "r"};

/// One vehicle to analyse: its controller, parameters, step and operating point.
struct Target {
  ControllerKind kind;
  OperatingPointSpec op;
  std::string label;  // "vehicle 0 (pid-adrc)" in errors
};

struct Request {
  std::optional<std::string> session, scenario;
  ParamPatchRequest params;
  std::optional<std::vector<ControllerKind>> controllers;
  bool op_current{false};  // operating_point: "current"
  std::optional<ReferencePatch> op_hover;
  AnalysisOptions opt;
  double dt{0.001};
  bool dt_given{false};
};

Result<double> NumberField(const Json& j, const std::string& f) {
  if (!j.is_number()) return MakeError(400, "bad_type", f + " must be a number", f);
  const double v = j.get<double>();
  if (!std::isfinite(v)) return MakeError(422, "not_finite", f + " must be finite", f);
  return v;
}

Result<Request> Decode(std::string_view body, const DecodeLimits& lim) {
  auto parsed = ParseJsonBody(body);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  if (!j.is_object()) return MakeError(400, "bad_type", "the body must be a JSON object");
  static const std::set<std::string> known = {
      "session", "scenario", "params", "controller", "controllers", "operating_point",
      "axes",    "w_min",    "w_max",  "points",     "dt"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key()))
      return MakeError(400, "unknown_field", "unknown field '" + it.key().substr(0, 64) + "'",
                       it.key());
  Request r;
  if (auto it = j.find("session"); it != j.end()) {
    if (!it->is_string()) return MakeError(400, "bad_type", "session must be a string", "session");
    r.session = it->get<std::string>();
  }
  if (auto it = j.find("scenario"); it != j.end()) {
    if (!it->is_string())
      return MakeError(400, "bad_type", "scenario must be a string", "scenario");
    r.scenario = it->get<std::string>();
  }
  if (r.session.has_value() == r.scenario.has_value())
    return MakeError(422, "invalid", "give exactly one of session or scenario", "session");
  if (auto it = j.find("params"); it != j.end()) {
    if (r.session)
      return MakeError(422, "invalid",
                       "params go with a scenario; a session's parameters are its own (PATCH "
                       "/api/sessions/{id}/params)",
                       "params");
    auto p = DecodeParamPatchJson(*it, lim);
    if (!p) return p.error();
    r.params = p.value();
  }
  for (const char* key : {"controller", "controllers"}) {
    auto it = j.find(key);
    if (it == j.end()) continue;
    if (r.controllers)
      return MakeError(422, "invalid", "give controller or controllers, not both", key);
    std::vector<std::string> ids;
    if (it->is_string()) {
      ids.push_back(it->get<std::string>());
    } else if (it->is_array() && !it->empty() && it->size() <= lim.max_controllers) {
      for (const auto& v : *it) {
        if (!v.is_string())
          return MakeError(400, "bad_type", std::string(key) + " must hold strings", key);
        ids.push_back(v.get<std::string>());
      }
    } else {
      return MakeError(400, "bad_type",
                       std::string(key) + " must be a controller id or a non-empty array of them",
                       key);
    }
    std::vector<ControllerKind> ks;
    for (const auto& id : ids) {
      auto k = ParseControllerId(id);
      if (!k)
        return MakeError(
            422, "invalid",
            "unknown controller '" + id.substr(0, 64) + "' (pid-adrc, smc, pid or ladrc)", key);
      if (std::find(ks.begin(), ks.end(), *k) == ks.end()) ks.push_back(*k);
    }
    r.controllers = ks;
  }
  if (auto it = j.find("operating_point"); it != j.end()) {
    if (it->is_string()) {
      if (*it != "current" && *it != "hover")
        return MakeError(422, "invalid",
                         "operating_point must be \"hover\", \"current\" or {x, y, z, yaw}",
                         "operating_point");
      r.op_current = *it == "current";
      if (r.op_current && !r.session)
        return MakeError(422, "invalid",
                         "operating_point \"current\" needs a session (a live vehicle)",
                         "operating_point");
    } else {
      auto ref = DecodeReferenceJson(*it, lim);
      if (!ref) {
        ApiError e = ref.error();
        e.field = "operating_point" + (e.field.empty() ? "" : "." + e.field);
        return e;
      }
      r.op_hover = ref.value();
    }
  }
  if (auto it = j.find("axes"); it != j.end()) {
    if (!it->is_array() || it->empty())
      return MakeError(400, "bad_type", "axes must be a non-empty array of axis names", "axes");
    r.opt.axes.clear();
    for (const auto& v : *it) {
      if (!v.is_string()) return MakeError(400, "bad_type", "axes must hold strings", "axes");
      const auto& s = v.get_ref<const std::string&>();
      int a = -1;
      for (int i = 0; i < kAnalysisAxes; ++i)
        if (s == kAxisIds[i]) a = i;
      if (a < 0)
        return MakeError(
            422, "unknown_axis",
            "unknown axis '" + s.substr(0, 64) + "' (one of x, y, z, roll, pitch, yaw)", "axes");
      if (std::find(r.opt.axes.begin(), r.opt.axes.end(), a) == r.opt.axes.end())
        r.opt.axes.push_back(a);
    }
  }
  if (auto it = j.find("w_min"); it != j.end()) {
    auto v = NumberField(*it, "w_min");
    if (!v) return v.error();
    r.opt.w_min = v.value();
  }
  if (auto it = j.find("w_max"); it != j.end()) {
    auto v = NumberField(*it, "w_max");
    if (!v) return v.error();
    r.opt.w_max = v.value();
  }
  if (!(r.opt.w_min > 0) || !(r.opt.w_max > r.opt.w_min) || r.opt.w_max > 1e6)
    return MakeError(422, "bad_grid", "need 0 < w_min < w_max <= 1e6 rad/s", "w_min");
  if (auto it = j.find("points"); it != j.end()) {
    if (!it->is_number_integer())
      return MakeError(400, "bad_type", "points must be an integer", "points");
    const auto n = it->get<std::int64_t>();
    if (n < 2 || n > kMaxAnalyzePoints)
      return MakeError(422, "bad_grid",
                       "points must be in [2, " + std::to_string(kMaxAnalyzePoints) +
                           "] (the grid is too large)",
                       "points");
    r.opt.points = static_cast<int>(n);
  }
  if (auto it = j.find("dt"); it != j.end()) {
    if (r.session)
      return MakeError(422, "invalid", "dt goes with a scenario; a session has its own", "dt");
    auto v = NumberField(*it, "dt");
    if (!v) return v.error();
    if (!(v.value() >= 1e-4 && v.value() <= 0.01))
      return MakeError(422, "out_of_range", "dt must be in [0.0001, 0.01] s", "dt");
    r.dt = v.value();
    r.dt_given = true;
  }
  return r;
}

Json ResponseJson(const FrequencyResponse& f) {
  Json w = Json::array(), m = Json::array(), p = Json::array();
  for (std::size_t i = 0; i < f.w.size(); ++i) {
    w.push_back(Num(f.w[i]));
    m.push_back(Num(f.mag_db[i]));
    p.push_back(Num(f.phase_deg[i]));
  }
  return Json{{"w", std::move(w)}, {"mag_db", std::move(m)}, {"phase_deg", std::move(p)}};
}

Json StateJson(const State& s) {
  const double v[12] = {s.x, s.y, s.z, s.vx, s.vy, s.vz, s.roll, s.pitch, s.yaw, s.p, s.q, s.r};
  Json j = Json::object();
  for (int i = 0; i < 12; ++i) j[kPlantIds[i]] = Num(v[i]);
  return j;
}

Json ResultJson(const AnalysisResult& r, std::size_t vehicle) {
  Json poles = Json::array();
  for (const PoleInfo& p : r.poles) {
    Json d = Json::array(), part = Json::array();
    for (std::size_t i = 0; i < p.dominant_states.size(); ++i) {
      d.push_back(p.dominant_states[i]);
      part.push_back(Num(p.participation[i]));
    }
    poles.push_back(Json{{"re", p.has_s ? Num(p.s.real()) : Json(nullptr)},
                         {"im", p.has_s ? Num(p.s.imag()) : Json(nullptr)},
                         {"wn", p.has_s ? Num(p.wn) : Json(nullptr)},
                         {"zeta", p.has_s ? Num(p.zeta) : Json(nullptr)},
                         {"z_re", Num(p.z.real())},
                         {"z_im", Num(p.z.imag())},
                         {"z_abs", Num(std::abs(p.z))},
                         {"dominant_states", std::move(d)},
                         {"participation", std::move(part)}});
  }
  Json loops = Json::object();
  for (const LoopResult& l : r.loops) {
    Json j = ResponseJson(l.L);
    j["gain_margin_db"] = Num(l.gain_margin_db);
    j["phase_crossover"] = Num(l.phase_crossover);
    j["gain_margin_low_db"] = Num(l.gain_margin_low_db);
    j["phase_crossover_low"] = Num(l.phase_crossover_low);
    j["phase_margin_deg"] = Num(l.phase_margin_deg);
    j["crossover"] = Num(l.crossover);
    j["ms"] = Num(l.ms);
    loops[kAxisIds[l.axis]] = std::move(j);
  }
  Json dist = Json::object();
  for (const auto& [axis, f] : r.disturbance) dist[kAxisIds[axis]] = ResponseJson(f);
  Json items = Json::array();
  for (const LinearZoneItem& z : r.linear_zone)
    items.push_back(Json{
        {"name", z.name}, {"value", Num(z.value)}, {"limit", Num(z.limit)}, {"inside", z.inside}});
  Json cstate = Json::object();
  const auto names = ControllerStateNames(r.kind);
  for (std::size_t i = 0; i < names.size(); ++i) cstate[names[i]] = Num(r.op.controller[i]);
  Json steps = Json::object();
  for (int i = 0; i < r.model.n; ++i) steps[r.model.state_names[i]] = Num(r.model.state_step[i]);
  Json notes = Json::array();
  for (const auto& n : r.notes) notes.push_back(n);
  return Json{{"vehicle", vehicle},
              {"controller", std::string(ControllerId(r.kind))},
              {"h", r.model.h},
              {"operating_point", Json{{"reference", Json{{"x", Num(r.op.reference.x)},
                                                          {"y", Num(r.op.reference.y)},
                                                          {"z", Num(r.op.reference.z)},
                                                          {"yaw", Num(r.op.reference.yaw)}}},
                                       {"equilibrium", r.op.equilibrium},
                                       {"residual", Num(r.op.residual)},
                                       {"newton_iterations", r.op.newton_iterations},
                                       {"state", StateJson(r.op.plant)},
                                       {"controller_state", std::move(cstate)}}},
              {"stable", r.stable},
              {"spectral_radius", Num(r.spectral_radius)},
              {"poles", std::move(poles)},
              {"loops", std::move(loops)},
              {"disturbance_response", std::move(dist)},
              {"linear_zone",
               Json{{"local_approximation", r.local_approximation}, {"items", std::move(items)}}},
              {"perturbation", std::move(steps)},
              {"notes", std::move(notes)}};
}

}  // namespace

Result<Json> RunAnalyze(std::string_view body, SessionManager& sessions, const DecodeLimits& lim) {
  auto req = Decode(body, lim);
  if (!req) return req.error();
  Request& q = req.value();
  Params params;
  double h = q.dt;
  std::vector<Target> targets;
  auto hover_at = [&](Reference base) {
    if (q.op_hover) base = ApplyReferencePatch(base, *q.op_hover);
    OperatingPointSpec s;
    s.reference = {base.x, base.y, base.z, base.yaw};
    return s;
  };
  if (q.session) {
    auto s = sessions.Find(*q.session);
    if (!s) return MakeError(404, "not_found", "no session '" + *q.session + "'", "session");
    // A consistent snapshot between two physics steps: parameters, reference, states.
    s->WithSimulation([&](const Simulation& sim) {
      params = sim.params();
      h = sim.dt();
      const Reference ref = sim.CurrentReference();
      for (std::size_t i = 0; i < sim.vehicles().size(); ++i) {
        const Vehicle& v = sim.vehicles()[i];
        if (q.controllers &&
            std::find(q.controllers->begin(), q.controllers->end(), v.kind) == q.controllers->end())
          continue;
        Target t{v.kind, hover_at(ref), "vehicle " + std::to_string(i)};
        if (q.op_current) {
          t.op.reference = ref;
          t.op.plant = v.state;
          std::vector<double> c(static_cast<std::size_t>(ControllerStateSize(v.kind)));
          if (!c.empty()) GetControllerState(v.controller, c.data());
          t.op.controller = c;
        }
        targets.push_back(std::move(t));
      }
    });
    if (targets.empty())
      return MakeError(422, "invalid", "the session flies none of the requested controllers",
                       "controller");
  } else {
    const Scenario* sc = FindScenario(*q.scenario);
    if (!sc) return MakeError(422, "invalid", "unknown scenario '" + *q.scenario + "'", "scenario");
    if (auto e = ApplyParamPatch(params, sc->params); !e.empty())
      return MakeError(500, "internal", "scenario parameters: " + e[0].message);
    if (!q.params.errors.empty()) return ParamErrorsToApiError(q.params.errors);
    if (auto e = ApplyParamPatch(params, q.params.values); !e.empty())
      return ParamErrorsToApiError(e);
    const std::vector<ControllerKind> ks =
        q.controllers ? *q.controllers : std::vector<ControllerKind>{ControllerKind::kPidAdrc};
    const Reference ref = sc->reference.At(0);
    for (ControllerKind k : ks) targets.push_back({k, hover_at(ref), ""});
  }
  Json vehicles = Json::array();
  std::size_t i = 0;
  for (const Target& t : targets) {
    try {
      const AnalysisResult r = Analyze(params, t.kind, h, t.op, q.opt);
      vehicles.push_back(ResultJson(r, i));
    } catch (const AnalysisError& e) {
      std::string who = std::string(ControllerId(t.kind));
      if (!t.label.empty()) who = t.label + " (" + who + ")";
      return MakeError(422, e.code(), who + ": " + e.what());
    }
    ++i;
  }
  return Json{{"vehicles", std::move(vehicles)}};
}

}  // namespace quadlab
