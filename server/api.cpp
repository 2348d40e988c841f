#include "api.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "analysis_api.hpp"
#include "sweep_runner.hpp"
#include "tuning_api.hpp"

namespace quadlab {

namespace {

constexpr const char* kId = R"(([A-Za-z0-9_-]{1,64}))";

std::string SessionPath(const std::string& tail) {
  return std::string("/api/sessions/") + kId + tail;
}

/// Releases a counter slot on scope exit.
struct SlotGuard {
  std::atomic<std::size_t>& n;
  ~SlotGuard() { --n; }
};

Result<std::string> Format(const ApiRequest& r) {
  auto it = r.query.find("format");
  if (it == r.query.end() || it->second == "json") return std::string("json");
  if (it->second == "csv") return std::string("csv");
  return MakeError(400, "bad_request", "format must be json or csv", "format");
}

}  // namespace

std::string SourceOf(const ApiRequest& r, const std::string& fallback) {
  const std::string& s = r.source;
  if (s.empty() || s.size() > 32) return fallback;
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
          c == '.' || c == ':' || c == '-'))
      return fallback;
  return s;
}

std::string ActorRole(const ApiRequest& r) {
  return r.token_required ? std::string(RoleName(r.role)) : std::string("local");
}

ApiResponse JsonResponse(int status, const Json& j) {
  ApiResponse r;
  r.status = status;
  r.body = j.dump(-1, ' ', false, Json::error_handler_t::replace);
  return r;
}

ApiResponse ErrorResponse(const ApiError& e) {
  ApiResponse r;
  r.status = e.status;
  r.body = EncodeError(e);
  return r;
}

const std::string& PlaceholderPage() {
  static const std::string page =
      "<!doctype html><html><head><meta charset=\"utf-8\"><title>QuadLab</title></head>"
      "<body><h1>QuadLab</h1><p>The server is running; the dashboard (web/) is not installed "
      "here.</p><ul><li><a href=\"/api/health\">/api/health</a></li>"
      "<li><a href=\"/api/openapi.json\">/api/openapi.json</a></li>"
      "<li><a href=\"/api/sessions/default\">/api/sessions/default</a></li></ul></body></html>\n";
  return page;
}

namespace {
/// 16 hex digits from the OS's random source and the clock (a server restart gives a new one).
std::string NewInstanceId() {
  std::random_device rd;
  const auto now =
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32 ^ rd()) ^ now;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}
ApiOptions WithInstance(ApiOptions o) {
  if (o.instance.empty()) o.instance = NewInstanceId();
  return o;
}
}  // namespace

Api::Api(SessionManager& sessions, ApiOptions opt)
    : sessions_(sessions), opt_(WithInstance(std::move(opt))) {
  BuildRoutes();
  BuildGainSetRoutes();
  for (Route& r : routes_) r.role = RequiredRole(r.operation_id);
  openapi_ = BuildOpenApi(routes_, opt_.version).dump(2);
}

Result<std::shared_ptr<Session>> Api::FindSession(const ApiRequest& r) const {
  const std::string id = r.captures.empty() ? std::string() : r.captures[0];
  auto s = sessions_.Find(id);
  if (!s) return MakeError(404, "not_found", "no session '" + id + "'", "id");
  return s;
}

void Api::BuildRoutes() {
  auto add = [this](Route r) { routes_.push_back(std::move(r)); };
  const DecodeLimits lim = sessions_.options().limits;

  {
    Route r;
    r.method = "GET", r.path = "/", r.pattern = "/", r.operation_id = "dashboard";
    r.summary = "The dashboard page (web/), or a placeholder when it is not installed";
    r.content_type = "text/html";
    r.handler = [](const ApiRequest&) {
      ApiResponse res;
      res.content_type = "text/html; charset=utf-8";
      res.body = PlaceholderPage();
      return res;
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/health", r.pattern = "/api/health";
    r.operation_id = "health", r.summary = "Liveness and version";
    r.response_schema = "Health";
    r.handler = [this, lim](const ApiRequest& q) {
      // Open to everyone, but without a valid token it says only that the server is up.
      if (q.role == Role::kNone) return JsonResponse(200, Json{{"status", "ok"}});
      return JsonResponse(
          200,
          Json{{"status", "ok"},
               {"version", opt_.version},
               {"instance", opt_.instance},
               {"sessions", sessions_.List().size()},
               {"streams", open_streams.load()},
               {"limits",
                {{"time_scale", {{"min", lim.min_time_scale}, {"max", lim.max_time_scale}}}}}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/whoami", r.pattern = "/api/whoami";
    r.operation_id = "whoami";
    r.summary = "The caller's role (operator or viewer) and whether this server needs a token";
    r.response_schema = "WhoAmI";
    r.handler = [](const ApiRequest& q) {
      return JsonResponse(200, Json{{"role", RoleName(q.role)},
                                    {"token_required", q.token_required},
                                    {"can_write", q.role == Role::kOperator}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/openapi.json", r.pattern = "/api/openapi.json";
    r.operation_id = "openapi", r.summary = "This OpenAPI 3 document";
    r.handler = [this](const ApiRequest&) {
      ApiResponse res;
      res.body = openapi_;
      return res;
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/scenarios", r.pattern = "/api/scenarios";
    r.operation_id = "listScenarios", r.summary = "Scenario presets";
    r.handler = [](const ApiRequest&) { return JsonResponse(200, ScenariosToJson()); };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/controllers", r.pattern = "/api/controllers";
    r.operation_id = "listControllers", r.summary = "Controller kinds with descriptions";
    r.handler = [](const ApiRequest&) { return JsonResponse(200, ControllersToJson()); };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/params", r.pattern = "/api/params";
    r.operation_id = "paramTable", r.summary = "The parameter table with default values";
    r.response_schema = "ParamList";
    r.handler = [](const ApiRequest&) { return JsonResponse(200, ParamsToJson(Params{})); };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions", r.pattern = "/api/sessions";
    r.operation_id = "listSessions", r.summary = "Live sessions";
    r.handler = [this](const ApiRequest&) {
      Json list = Json::array();
      for (const auto& s : sessions_.List()) list.push_back(SessionInfoToJson(s->Info()));
      return JsonResponse(200, list);
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/sessions", r.pattern = "/api/sessions";
    r.operation_id = "createSession", r.summary = "Create a live session";
    r.request_schema = "SessionSpec", r.success = 201;
    r.handler = [this, lim](const ApiRequest& q) {
      auto spec = DecodeSessionSpec(q.body, lim);
      if (!spec) return ErrorResponse(spec.error());
      auto s = sessions_.Create(spec.value());
      if (!s) return ErrorResponse(s.error());
      auto res = JsonResponse(
          201, Json{{"id", s.value()->id()}, {"session", SessionInfoToJson(s.value()->Info())}});
      res.headers.emplace_back("Location", "/api/sessions/" + s.value()->id());
      return res;
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}", r.pattern = SessionPath("");
    r.operation_id = "getSession", r.summary = "Snapshot (the frame schema, without samples)";
    r.response_schema = "Frame";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      ApiResponse res;
      res.body = s.value()->Snapshot();
      return res;
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "DELETE", r.path = "/api/sessions/{id}", r.pattern = SessionPath("");
    r.operation_id = "deleteSession", r.summary = "Delete a session (not `default`)";
    r.handler = [this](const ApiRequest& q) {
      const std::string id = q.captures.at(0);
      if (auto e = sessions_.Delete(id)) return ErrorResponse(*e);
      return JsonResponse(200, Json{{"id", id}, {"deleted", true}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/params", r.pattern = SessionPath("/params");
    r.operation_id = "getParams", r.summary = "The parameter table with the current values";
    r.response_schema = "ParamList";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      return JsonResponse(200, s.value()->ParamsJson());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/params/history",
    r.pattern = SessionPath("/params/history");
    r.operation_id = "paramHistory";
    r.summary =
        "Accepted parameter changes (last 1000; source from X-QuadLab-Source, drags merged), "
        "with the undo cursor";
    r.response_schema = "ParamHistory";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      return JsonResponse(200, s.value()->ParamHistoryJson());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "PATCH", r.path = "/api/sessions/{id}/params", r.pattern = SessionPath("/params");
    r.operation_id = "patchParams";
    r.summary = "Change parameters: all applied, or none and 422 listing every error";
    r.request_schema = "ParamPatch";
    r.handler = [this, lim](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      auto patch = DecodeParamPatch(q.body, lim);
      if (!patch) return ErrorResponse(patch.error());
      auto out = s.value()->PatchParams(patch.value(), SourceOf(q, "api"), ActorRole(q));
      if (!out) return ErrorResponse(out.error());
      return JsonResponse(200, out.value());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/params/bandwidth",
    r.pattern = SessionPath("/params/bandwidth");
    r.operation_id = "getBandwidths";
    r.summary =
        "The observer and controller bandwidths (wo, wc) and b0 the current ADRC and LADRC "
        "attitude gains correspond to (src/tuning.hpp)";
    r.response_schema = "Bandwidths";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      Json bw;
      s.value()->WithSimulation([&](const Simulation& sim) { bw = BandwidthsJson(sim.params()); });
      return JsonResponse(200, Json{{"session", s.value()->id()}, {"bandwidths", std::move(bw)}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/sessions/{id}/params/bandwidth",
    r.pattern = SessionPath("/params/bandwidth");
    r.operation_id = "tuneByBandwidth";
    r.summary =
        "Tune by bandwidth: wo, wc, b0 per attitude axis turned into the ADRC or LADRC gains "
        "(beta = 3wo, 3wo^2, wo^3; kp = wc^2, kd = 2wc; linear-zone equivalent for fal) and "
        "applied as ONE parameter change (one undo)";
    r.request_schema = "BandwidthRequest";
    r.response_schema = "BandwidthResult";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      const std::string body(q.body);
      auto out = s.value()->PatchParamsFrom(
          [&](const Params& p) { return DecodeBandwidthRequest(body, p); }, SourceOf(q, "api"),
          ActorRole(q));
      if (!out) return ErrorResponse(out.error());
      Json j = std::move(out.value());
      s.value()->WithSimulation(
          [&](const Simulation& sim) { j["bandwidths"] = BandwidthsJson(sim.params()); });
      return JsonResponse(200, j);
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/sessions/{id}/reference",
    r.pattern = SessionPath("/reference");
    r.operation_id = "setReference", r.summary = "Set-point {x, y, z, yaw} (any subset)";
    r.request_schema = "Reference";
    r.handler = [this, lim](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      auto ref = DecodeReference(q.body, lim);
      if (!ref) return ErrorResponse(ref.error());
      auto out = s.value()->SetReference(ref.value());
      if (!out) return ErrorResponse(out.error());
      return JsonResponse(200, out.value());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/disturbances",
    r.pattern = SessionPath("/disturbances");
    r.operation_id = "listDisturbances", r.summary = "Disturbances of the session";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      return JsonResponse(200, s.value()->DisturbancesJson());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/sessions/{id}/disturbances",
    r.pattern = SessionPath("/disturbances");
    r.operation_id = "addDisturbance", r.summary = "Add a disturbance (no start: now)";
    r.request_schema = "DisturbanceSpec", r.success = 201;
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      auto spec = DecodeDisturbance(q.body, s.value()->Time());
      if (!spec) return ErrorResponse(spec.error());
      auto id = s.value()->AddDisturbance(spec.value());
      if (!id) return ErrorResponse(id.error());
      return JsonResponse(201, Json{{"id", id.value()}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "DELETE", r.path = "/api/sessions/{id}/disturbances",
    r.pattern = SessionPath("/disturbances");
    r.operation_id = "clearDisturbances", r.summary = "Clear every disturbance";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      s.value()->ClearDisturbances();
      return JsonResponse(200, Json{{"cleared", true}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "DELETE", r.path = "/api/sessions/{id}/disturbances/{did}",
    r.pattern = SessionPath("/disturbances/([0-9]{1,19})");
    r.operation_id = "deleteDisturbance", r.summary = "Remove one disturbance";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      const std::string& text = q.captures.at(1);
      std::uint64_t did = 0;
      auto rc = std::from_chars(text.data(), text.data() + text.size(), did);
      if (rc.ec != std::errc() || !s.value()->RemoveDisturbance(did))
        return ErrorResponse(MakeError(404, "not_found", "no disturbance " + text, "did"));
      return JsonResponse(200, Json{{"id", did}, {"deleted", true}});
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/sessions/{id}/control", r.pattern = SessionPath("/control");
    r.operation_id = "control";
    r.summary =
        "pause | resume | reset | step (steps) | load (scenario, controllers, seed) | undo | "
        "redo | revert (to: a change id); time_scale";
    r.request_schema = "Control", r.response_schema = "Status";
    r.handler = [this, lim](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      auto c = DecodeControl(q.body, lim);
      if (!c) return ErrorResponse(c.error());
      auto out = s.value()->Control(c.value(), ActorRole(q));
      if (!out) return ErrorResponse(out.error());
      return JsonResponse(200, out.value());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/history", r.pattern = SessionPath("/history");
    r.operation_id = "history", r.summary = "Recorded samples (ring buffer), JSON or CSV";
    r.query = {"format", "since"};
    r.response_schema = "Series";
    r.handler = [this](const ApiRequest& q) {
      auto s = FindSession(q);
      if (!s) return ErrorResponse(s.error());
      auto fmt = Format(q);
      if (!fmt) return ErrorResponse(fmt.error());
      auto it = q.query.find("since");
      auto since = DecodeSince(it == q.query.end() ? std::string_view() : it->second);
      if (!since) return ErrorResponse(since.error());
      BatchMeta meta;
      auto runs = s.value()->History(since.value(), &meta);
      ApiResponse res;
      if (fmt.value() == "csv") {
        res.content_type = "text/csv; charset=utf-8";
        res.body = EncodeSeriesCsv(runs);
      } else {
        res.body = EncodeSeriesJson(runs, meta);
      }
      return res;
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "GET", r.path = "/api/sessions/{id}/events", r.pattern = SessionPath("/events");
    r.operation_id = "events";
    r.summary = "Server-Sent Events: frame (~60 Hz, id = seq), params, status; heartbeats";
    r.content_type = "text/event-stream", r.streaming = true;
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/analyze", r.pattern = "/api/analyze";
    r.operation_id = "analyze";
    r.summary =
        "Linear analysis at hover (or the vehicle's current point): closed-loop poles, loop "
        "transfer broken at each plant input with gain/phase margins, disturbance responses, "
        "linear zones (docs/analysis.md)";
    r.request_schema = "AnalyzeRequest", r.response_schema = "AnalyzeResult";
    r.handler = [this, lim](const ApiRequest& q) {
      auto out = RunAnalyze(q.body, sessions_, lim);
      if (!out) return ErrorResponse(out.error());
      return JsonResponse(200, out.value());
    };
    add(std::move(r));
  }
  {
    Route r;
    r.method = "POST", r.path = "/api/simulate", r.pattern = "/api/simulate";
    r.operation_id = "simulate";
    r.summary =
        "Batch run faster than real time: series + metrics per vehicle (JSON or CSV); with "
        "\"sweep\": many runs on all cores, per-run metrics, percentiles and envelopes";
    r.request_schema = "SimulateSpec", r.response_schema = "SimulateResult";
    r.query = {"format"};
    r.batch = true;
    r.handler = [this, lim](const ApiRequest& q) {
      auto fmt = Format(q);
      if (!fmt) return ErrorResponse(fmt.error());
      auto spec = DecodeSimulateSpec(q.body, lim);
      if (!spec) return ErrorResponse(spec.error());
      if (++active_batches_ > opt_.max_concurrent_batches) {
        --active_batches_;
        return ErrorResponse(
            MakeError(503, "limit_reached", "too many batch runs at once; retry shortly"));
      }
      SlotGuard guard{active_batches_};
      // Cancelled (the client went away, or shutdown): the slot is free as soon as the core
      // has stopped, within a few thousand steps. Nobody reads this answer.
      const auto cancelled = [] {
        return ErrorResponse(MakeError(
            503, "cancelled", "the run was cancelled (the client went away or the server stops)"));
      };
      if (spec.value().sweep) {
        if (fmt.value() == "csv")
          return ErrorResponse(MakeError(
              422, "invalid", "format=csv is not available for a sweep (JSON only)", "format"));
        Result<SweepOutcome> out = MakeError(500, "internal", "internal error");
        try {
          out = RunSimulateSweep(spec.value(), 0, q.cancel);
        } catch (const RunCancelled&) {
          return cancelled();
        }
        if (!out) return ErrorResponse(out.error());
        const SweepOutcome& o = out.value();
        return JsonResponse(200, SweepToJson(o.spec, o.members, o.envelope));
      }
      BatchMeta meta;
      Result<std::vector<SeriesResult>> runs = MakeError(500, "internal", "internal error");
      try {
        runs = RunSimulate(spec.value(), &meta, q.cancel);
      } catch (const RunCancelled&) {
        return cancelled();
      }
      if (!runs) return ErrorResponse(runs.error());
      ApiResponse res;
      if (fmt.value() == "csv") {
        res.content_type = "text/csv; charset=utf-8";
        res.body = EncodeSeriesCsv(runs.value());
      } else {
        res.body = EncodeSeriesJson(runs.value(), meta);
      }
      return res;
    };
    add(std::move(r));
  }
}

}  // namespace quadlab
