#include "gainset_api.hpp"

#include <sqlite3.h>

#include <cmath>
#include <set>

#include "api.hpp"
#include "session_codec.hpp"

namespace quadlab {

namespace {

constexpr std::size_t kMaxNote = 2000;

Json ControllersJson(const std::string& csv) {
  Json a = Json::array();
  std::size_t pos = 0;
  while (pos < csv.size()) {
    auto end = csv.find(',', pos);
    if (end == std::string::npos) end = csv.size();
    if (end > pos) a.push_back(csv.substr(pos, end - pos));
    pos = end + 1;
  }
  return a;
}

std::string ControllersCsv(const std::vector<ControllerKind>& ks) {
  std::string s;
  for (auto k : ks) s += (s.empty() ? "" : ",") + std::string(ControllerId(k));
  return s;
}

Json ValuesJson(const GainValues& v) {
  Json o = Json::object();
  for (const auto& [k, x] : v) o[k] = Num(x);
  return o;
}

}  // namespace

Json CompareDelta(const std::array<AxisMetrics, 6>& a, const std::array<AxisMetrics, 6>& b);

Json GainSetToJson(const GainSetRecord& r, bool with_params) {
  const ResolvedGains g = ResolveStoredGains(r.values);
  Json j = {{"name", r.name},
            {"note", r.note},
            {"created", IsoTime(r.created_ms)},
            {"updated", IsoTime(r.updated_ms)},
            {"controllers", ControllersJson(r.controllers)},
            {"scenario", r.scenario},
            {"non_default", CountNonDefault(g.values)},
            {"reserved", IsReservedGainSetName(r.name)}};
  if (with_params) {
    j["params"] = ValuesJson(g.values);
    j["warnings"] = g.warnings;
  }
  return j;
}

std::optional<ApiError> CheckReadableName(const std::string& name) {
  if (IsReadableGainSetName(name)) return std::nullopt;
  return MakeError(400, "bad_name", GainSetNameError(name), "name");
}

Result<GainSetPut> DecodeGainSetPutJson(const Json& j, const DecodeLimits& lim) {
  if (!j.is_object()) return MakeError(400, "bad_type", "the body must be a JSON object");
  GainSetPut p;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const Json& v = it.value();
    if (k == "note") {
      if (!v.is_string()) return MakeError(400, "bad_type", "note must be a string", "note");
      p.note = v.get<std::string>();
      if (p.note.size() > kMaxNote)
        return MakeError(422, "out_of_range",
                         "note has more than " + std::to_string(kMaxNote) + " bytes", "note");
    } else if (k == "from_session") {
      if (!v.is_string())
        return MakeError(400, "bad_type", "from_session must be a session id", "from_session");
      p.from_session = v.get<std::string>();
    } else if (k == "params") {
      auto d = DecodeParamPatchJson(v, lim);
      if (!d) {
        ApiError e = d.error();
        if (e.field.empty()) e.field = "params";
        return e;
      }
      p.params = d.value();
    } else if (k == "controllers") {
      if (!v.is_array())
        return MakeError(400, "bad_type", "controllers must be an array of ids", "controllers");
      std::vector<ControllerKind> ks;
      for (const auto& c : v) {
        auto kind = c.is_string() ? ParseControllerId(c.get<std::string>()) : std::nullopt;
        if (!kind)
          return MakeError(422, "invalid", "controllers: unknown controller id", "controllers");
        ks.push_back(*kind);
      }
      p.controllers = ks;
    } else if (k == "scenario") {
      if (!v.is_string() || !FindScenario(v.get<std::string>()))
        return MakeError(422, "invalid", "scenario: unknown scenario id", "scenario");
      p.scenario = v.get<std::string>();
    } else if (k == "name" || k == "created" || k == "updated" || k == "non_default" ||
               k == "reserved" || k == "warnings") {
      // Read-only fields of an exported set (same schema as GET): ignored, so that a file
      // from `quadlab gainset export` or a GET can be sent back as it is.
    } else {
      return MakeError(400, "unknown_field",
                       "unknown field '" + k.substr(0, 64) +
                           "' (note, params, from_session, controllers, scenario)",
                       k.substr(0, 64));
    }
  }
  if (p.from_session && (j.contains("params")))
    return MakeError(400, "bad_request", "give either params or from_session, not both",
                     "from_session");
  return p;
}

Result<GainSetPut> DecodeGainSetPut(std::string_view body, const DecodeLimits& lim) {
  auto j = ParseJsonBody(body, true);
  if (!j) return j.error();
  try {
    return DecodeGainSetPutJson(j.value(), lim);
  } catch (const std::exception&) {
    return MakeError(400, "bad_request", "the request could not be decoded");
  }
}

Result<GainSetRecord> GainSetFromPut(const std::string& name, const GainSetPut& put) {
  GainSetRecord r;
  r.name = name;
  r.note = put.note;
  if (put.controllers) r.controllers = ControllersCsv(*put.controllers);
  if (put.scenario) r.scenario = *put.scenario;
  std::vector<ParamError> errors = put.params.errors;
  GainValues full;
  auto more = CheckGainValues(put.params.values, &full);
  errors.insert(errors.end(), more.begin(), more.end());
  if (!errors.empty()) {
    ApiError e = ParamErrorsToApiError(errors);
    e.message = "params: " + e.message;
    return e;
  }
  r.values = std::move(full);
  return r;
}

ApiError StoreError(const sql::SqliteError& e) {
  switch (e.primary()) {
    case SQLITE_FULL:
    case SQLITE_IOERR:
    case SQLITE_READONLY:
      return MakeError(
          507, "storage_full",
          std::string("the gain set could not be written (") + e.what() + "); nothing was changed");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return MakeError(503, "busy", "the database is busy; retry shortly");
    default:
      return MakeError(500, "storage_error", std::string("storage error: ") + e.what());
  }
}

Json CompareDelta(const std::array<AxisMetrics, 6>& a, const std::array<AxisMetrics, 6>& b) {
  const Json ja = MetricsToJson(a), jb = MetricsToJson(b);
  Json delta = Json::object();
  for (auto axis : kAxisNames) {
    const std::string ax(axis);
    Json row = Json::object();
    for (const auto& m : MetricNames()) {
      const Json& va = ja[ax][m];
      const Json& vb = jb[ax][m];
      Json cell = {{"a", va}, {"b", vb}, {"diff", nullptr}, {"percent", nullptr}};
      if (va.is_number() && vb.is_number()) {
        const double x = va.get<double>(), y = vb.get<double>();
        cell["diff"] = Num(y - x);
        if (x != 0)
          cell["percent"] = Num(100.0 * (y - x) / std::abs(x));
        else if (y == 0)
          cell["percent"] = 0.0;
      }
      row[m] = std::move(cell);
    }
    delta[ax] = std::move(row);
  }
  return delta;
}

Result<Json> Api::RunCompare(const std::string& body) {
  const DecodeLimits lim = sessions_.options().limits;
  auto parsed = ParseJsonBody(body);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  if (!j.is_object()) return MakeError(400, "bad_type", "the body must be a JSON object");
  static const std::set<std::string> kKeys = {
      "scenario",      "duration", "seed", "controller", "disturbances",
      "sample_period", "dt",       "a",    "b"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!kKeys.count(it.key()))
      return MakeError(400, "unknown_field",
                       "unknown field '" + it.key().substr(0, 64) +
                           "' (scenario, duration, seed, controller, disturbances, "
                           "sample_period, dt, a, b)",
                       it.key().substr(0, 64));
  Json common = Json::object();
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "a" && it.key() != "b" && it.key() != "controller")
      common[it.key()] = it.value();
  if (j.contains("controller")) {
    if (!j["controller"].is_string())
      return MakeError(400, "bad_type", "controller must be a controller id", "controller");
    common["controllers"] = Json::array({j["controller"]});
  }
  Json out = Json::object();
  std::array<AxisMetrics, 6> metrics[2];
  for (int side = 0; side < 2; ++side) {
    const std::string f = side == 0 ? "a" : "b";
    if (!j.contains(f)) return MakeError(400, "bad_request", f + " is required", f);
    const Json& s = j[f];
    if (!s.is_object() || s.size() != 1 ||
        !(s.contains("gainset") || s.contains("params") || s.contains("session")))
      return MakeError(400, "bad_type",
                       f + " must be {\"gainset\": name}, {\"params\": {...}} or "
                           "{\"session\": id}",
                       f);
    GainValues values;
    Json warnings = Json::array();
    if (s.contains("gainset")) {
      if (!s["gainset"].is_string())
        return MakeError(400, "bad_type", f + ".gainset must be a name", f + ".gainset");
      const std::string name = s["gainset"].get<std::string>();
      if (auto e = CheckReadableName(name)) {
        ApiError err = *e;
        err.field = f + ".gainset";
        return err;
      }
      auto store = store_;
      if (!store) return MakeError(503, "no_store", "no gain-set store");
      std::optional<GainSetRecord> rec;
      try {
        rec = store->Get(name);
      } catch (const sql::SqliteError& e) {
        return StoreError(e);
      }
      if (!rec) return MakeError(404, "not_found", "no gain set '" + name + "'", f + ".gainset");
      auto g = ResolveStoredGains(rec->values);
      values = g.values;
      warnings = g.warnings;
    } else if (s.contains("params")) {
      auto d = DecodeParamPatchJson(s["params"], lim);
      if (!d) {
        ApiError e = d.error();
        e.field = f + ".params";
        return e;
      }
      GainSetPut put;
      put.params = d.value();
      auto rec = GainSetFromPut("compare", put);
      if (!rec) {
        ApiError e = rec.error();
        e.message = f + "." + e.message;
        return e;
      }
      values = rec.value().values;
    } else {
      if (!s["session"].is_string())
        return MakeError(400, "bad_type", f + ".session must be a session id", f + ".session");
      auto sess = sessions_.Find(s["session"].get<std::string>());
      if (!sess)
        return MakeError(404, "not_found", "no session '" + s["session"].get<std::string>() + "'",
                         f + ".session");
      values = sess->GainSetSnapshot().values;
    }
    Json spec = common;
    Json p = Json::object();
    for (const auto& [k, v] : values) p[k] = v;
    spec["params"] = std::move(p);
    auto decoded = DecodeSimulateSpec(spec.dump(), lim);
    if (!decoded) return decoded.error();
    if (decoded.value().config.controllers.size() != 1)
      return MakeError(422, "invalid", "compare runs one controller", "controller");
    BatchMeta meta;
    auto runs = RunSimulate(decoded.value(), &meta);
    if (!runs) return runs.error();
    const SeriesResult& r = runs.value().at(0);
    metrics[side] = r.metrics;
    Json series = SamplesToJson(r.kind, r.samples);
    out[f] = Json{{"series", std::move(series)},
                  {"metrics", MetricsToJson(r.metrics)},
                  {"status", meta.divergence.empty() ? "ok" : "diverged"},
                  {"reason", meta.divergence.empty() ? Json(nullptr) : Json(meta.divergence)},
                  {"warnings", std::move(warnings)}};
    if (side == 0) {
      out["scenario"] = meta.scenario;
      out["duration"] = meta.duration;
      out["seed"] = meta.seed;
      out["controller"] = std::string(ControllerId(r.kind));
    }
  }
  out["delta"] = CompareDelta(metrics[0], metrics[1]);
  return out;
}

// ---------------------------------------------------------------------------------------------

void Api::BuildGainSetRoutes() {
  using Q = const ApiRequest&;
  AddRoutes({
      {.method = "GET",
       .path = "/api/gainsets",
       .operation_id = "listGainSets",
       .summary = "Saved gain sets: name, note, times, how many values differ from the defaults",
       .response = "GainSetList",
       .handler =
           [](Api& a, Q) {
             auto store = a.store_;
             if (!store) return ErrorResponse(MakeError(503, "no_store", "no gain-set store"));
             try {
               Json list = Json::array();
               for (const auto& rec : store->List()) list.push_back(GainSetToJson(rec, false));
               return JsonResponse(200, list);
             } catch (const sql::SqliteError& e) {
               return ErrorResponse(StoreError(e));
             }
           }},
      {.method = "GET",
       .path = "/api/gainsets/{name}",
       .operation_id = "getGainSet",
       .summary = "One gain set: every controller key's value (defaults for keys it lacks)",
       .response = "GainSet",
       .handler =
           [](Api& a, Q q) {
             const std::string name = q.captures.at(0);
             if (auto e = CheckReadableName(name)) return ErrorResponse(*e);
             auto store = a.store_;
             if (!store) return ErrorResponse(MakeError(503, "no_store", "no gain-set store"));
             try {
               auto rec = store->Get(name);
               if (!rec)
                 return ErrorResponse(MakeError(404, "not_found", "no gain set '" + name + "'"));
               return JsonResponse(200, GainSetToJson(*rec, true));
             } catch (const sql::SqliteError& e) {
               return ErrorResponse(StoreError(e));
             }
           }},
      {.method = "PUT",
       .path = "/api/gainsets/{name}",
       .operation_id = "putGainSet",
       .summary =
           "Create (201) or replace (200) a gain set from params (keys left out: defaults) or a "
           "session's current values (from_session)",
       .request = "GainSetPut",
       .response = "GainSet",
       .handler =
           [](Api& a, Q q) {
             const std::string name = q.captures.at(0);
             if (std::string why = GainSetNameError(name); !why.empty()) {
               if (IsReservedGainSetName(name)) why = "'" + name + "' is a name the server keeps";
               return ErrorResponse(MakeError(400, "bad_name", why, "name"));
             }
             auto put = DecodeGainSetPut(q.body, a.limits());
             if (!put) return ErrorResponse(put.error());
             auto store = a.store_;
             if (!store) return ErrorResponse(MakeError(503, "no_store", "no gain-set store"));
             GainSetRecord rec;
             if (put.value().from_session) {
               auto s = a.sessions_.Find(*put.value().from_session);
               if (!s)
                 return ErrorResponse(MakeError(404, "not_found",
                                                "no session '" + *put.value().from_session + "'",
                                                "from_session"));
               rec = s->GainSetSnapshot();
               rec.name = name;
               rec.note = put.value().note;
             } else {
               auto made = GainSetFromPut(name, put.value());
               if (!made) return ErrorResponse(made.error());
               rec = std::move(made.value());
             }
             try {
               const bool created = store->Put(rec);
               auto back = store->Get(name);
               if (!back)
                 return ErrorResponse(MakeError(500, "storage_error", "lost after writing"));
               auto res = JsonResponse(created ? 201 : 200, GainSetToJson(*back, true));
               if (created) res.headers.emplace_back("Location", "/api/gainsets/" + name);
               return res;
             } catch (const sql::SqliteError& e) {
               return ErrorResponse(StoreError(e));
             }
           }},
      {.method = "DELETE",
       .path = "/api/gainsets/{name}",
       .operation_id = "deleteGainSet",
       .summary = "Delete a gain set",
       .handler =
           [](Api& a, Q q) {
             const std::string name = q.captures.at(0);
             if (auto e = CheckReadableName(name)) return ErrorResponse(*e);
             auto store = a.store_;
             if (!store) return ErrorResponse(MakeError(503, "no_store", "no gain-set store"));
             try {
               if (!store->Delete(name))
                 return ErrorResponse(MakeError(404, "not_found", "no gain set '" + name + "'"));
               return JsonResponse(200, Json{{"name", name}, {"deleted", true}});
             } catch (const sql::SqliteError& e) {
               return ErrorResponse(StoreError(e));
             }
           }},
      {.method = "POST",
       .path = "/api/compare",
       .operation_id = "compare",
       .summary =
           "A/B comparison: two batch runs (gain set, params or a session's values) with the very "
           "same scenario, seed and disturbance realisation; series, metrics and their deltas",
       .request = "CompareSpec",
       .response = "CompareResult",
       .handler =
           [](Api& a, Q q) {
             if (++a.active_batches_ > a.opt_.max_concurrent_batches) {
               --a.active_batches_;
               return ErrorResponse(
                   MakeError(503, "limit_reached", "too many batch runs at once; retry shortly"));
             }
             struct Release {
               std::atomic<std::size_t>& n;
               ~Release() { --n; }
             } release{a.active_batches_};
             auto out = a.RunCompare(q.body);
             if (!out) return ErrorResponse(out.error());
             return JsonResponse(200, out.value());
           }},
      {.method = "POST",
       .path = "/api/sessions/{id}/gainset",
       .operation_id = "applyGainSet",
       .summary =
           "Apply a saved gain set to a live session: all or nothing, like PATCH params (same "
           "params event)",
       .request = "GainSetApply",
       .on_session =
           [](Api& a, Q q, Session& s) {
             auto body = ParseJsonBody(q.body);
             if (!body) return ErrorResponse(body.error());
             const Json& j = body.value();
             if (!j.is_object() || !j.contains("name") || !j["name"].is_string())
               return ErrorResponse(
                   MakeError(400, "bad_type", "the body must be {\"name\": ...}", "name"));
             for (auto it = j.begin(); it != j.end(); ++it)
               if (it.key() != "name")
                 return ErrorResponse(MakeError(400, "unknown_field",
                                                "unknown field '" + it.key().substr(0, 64) + "'",
                                                it.key().substr(0, 64)));
             const std::string name = j["name"].get<std::string>();
             if (auto e = CheckReadableName(name)) return ErrorResponse(*e);
             auto store = a.store_;
             if (!store) return ErrorResponse(MakeError(503, "no_store", "no gain-set store"));
             std::optional<GainSetRecord> rec;
             try {
               rec = store->Get(name);
             } catch (const sql::SqliteError& e) {
               return ErrorResponse(StoreError(e));
             }
             if (!rec)
               return ErrorResponse(
                   MakeError(404, "not_found", "no gain set '" + name + "'", "name"));
             const ResolvedGains g = ResolveStoredGains(rec->values);
             ParamPatchRequest patch;
             patch.values = g.values;
             auto out = s.PatchParams(patch, "gainset:" + name, ActorRole(q));
             if (!out) return ErrorResponse(out.error());
             Json res = PatchOutcomeToJson(out.value());
             res["gainset"] = name;
             res["warnings"] = g.warnings;
             return JsonResponse(200, res);
           }},
  });
}

}  // namespace quadlab
