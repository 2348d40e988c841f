#include "api.hpp"

#include <chrono>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "analysis_api.hpp"
#include "sweep_runner.hpp"

namespace quadlab {

namespace {

constexpr const char* kId = R"(([A-Za-z0-9_-]{1,64}))";

/// Releases a counter slot on scope exit.
struct SlotGuard {
  std::atomic<std::size_t>& n;
  ~SlotGuard() { --n; }
};

}  // namespace

Result<std::string> FormatOf(const ApiRequest& r) {
  auto it = r.query.find("format");
  if (it == r.query.end() || it->second == "json") return std::string("json");
  if (it->second == "csv") return std::string("csv");
  return MakeError(400, "bad_request", "format must be json or csv", "format");
}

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

// ---------------------------------------------------------------------------------------------
// The route table: one row per route (method, path, operation, schemas, handler). httplib's
// routes (http_server.cpp), the OpenAPI paths (openapi.cpp) and the tests' list of endpoints
// all read routes(); a path's regex comes from its template (PatternOf).

std::string PatternOf(const std::string& path) {
  static const std::pair<const char*, const char*> kParams[] = {
      {"{id}", kId},                // a session
      {"{did}", "([0-9]{1,19})"},   // a disturbance
      {"{name}", "([^/]{1,256})"},  // a gain set (the handler checks the name's rules)
  };
  std::string out = path;
  for (const auto& [param, re] : kParams)
    for (auto at = out.find(param); at != std::string::npos; at = out.find(param))
      out.replace(at, std::string(param).size(), re);
  return out;
}

void Api::AddRoutes(const std::vector<RouteDecl>& table) {
  for (const RouteDecl& d : table) {
    Route r;
    r.method = d.method;
    r.path = d.path;
    r.pattern = PatternOf(d.path);
    r.operation_id = d.operation_id;
    r.summary = d.summary;
    r.request_schema = d.request;
    r.response_schema = d.response;
    r.query = d.query;
    r.success = d.success;
    r.content_type = d.content_type;
    r.streaming = d.streaming;
    r.batch = d.batch;
    if (d.handler) {
      r.handler = [this, h = d.handler](const ApiRequest& q) { return h(*this, q); };
    } else if (d.on_session) {
      // The session of {id} first: 404 if there is none.
      r.handler = [this, h = d.on_session](const ApiRequest& q) {
        auto s = FindSession(q);
        if (!s) return ErrorResponse(s.error());
        return h(*this, q, *s.value());
      };
    }
    routes_.push_back(std::move(r));
  }
}

namespace {

/// A handler's Result as an answer: the JSON with `status`, or the error.
ApiResponse Answer(const Result<Json>& r, int status = 200) {
  return r ? JsonResponse(status, r.value()) : ErrorResponse(r.error());
}

}  // namespace

ApiResponse BodyResponse(std::string body) {
  ApiResponse res;
  res.body = std::move(body);
  return res;
}

ApiResponse SeriesResponse(const std::string& format, const std::vector<SeriesResult>& runs,
                           const BatchMeta& meta) {
  ApiResponse res;
  if (format == "csv") {
    res.content_type = "text/csv; charset=utf-8";
    res.body = EncodeSeriesCsv(runs);
  } else {
    res.body = EncodeSeriesJson(runs, meta);
  }
  return res;
}

void Api::BuildRoutes() {
  using Q = const ApiRequest&;
  AddRoutes({
      {.method = "GET",
       .path = "/",
       .operation_id = "dashboard",
       .summary = "The dashboard page (web/), or a placeholder when it is not installed",
       .content_type = "text/html",
       .handler =
           [](Api&, Q) {
             ApiResponse res = BodyResponse(PlaceholderPage());
             res.content_type = "text/html; charset=utf-8";
             return res;
           }},
      {.method = "GET",
       .path = "/api/health",
       .operation_id = "health",
       .summary = "Liveness and version",
       .response = "Health",
       .handler = [](Api& a, Q q) { return JsonResponse(200, a.HealthJson(q.role)); }},
      {.method = "GET",
       .path = "/api/whoami",
       .operation_id = "whoami",
       .summary = "The caller's role (operator or viewer) and whether this server needs a token",
       .response = "WhoAmI",
       .handler =
           [](Api&, Q q) {
             return JsonResponse(200, Json{{"role", RoleName(q.role)},
                                           {"token_required", q.token_required},
                                           {"can_write", q.role == Role::kOperator}});
           }},
      {.method = "GET",
       .path = "/api/openapi.json",
       .operation_id = "openapi",
       .summary = "This OpenAPI 3 document",
       .handler = [](Api& a, Q) { return BodyResponse(a.openapi_); }},
      {.method = "GET",
       .path = "/api/scenarios",
       .operation_id = "listScenarios",
       .summary = "Scenario presets",
       .handler = [](Api&, Q) { return JsonResponse(200, ScenariosToJson()); }},
      {.method = "GET",
       .path = "/api/controllers",
       .operation_id = "listControllers",
       .summary = "Controller kinds with descriptions",
       .handler = [](Api&, Q) { return JsonResponse(200, ControllersToJson()); }},
      {.method = "GET",
       .path = "/api/params",
       .operation_id = "paramTable",
       .summary = "The parameter table with default values",
       .response = "ParamList",
       .handler = [](Api&, Q) { return JsonResponse(200, ParamsToJson(Params{})); }},
  });
  BuildSessionRoutes();  // session_api.cpp: /api/sessions and below
  AddRoutes({
      {.method = "POST",
       .path = "/api/analyze",
       .operation_id = "analyze",
       .summary = "Linear analysis at hover (or the vehicle's current point): closed-loop "
                  "poles, loop transfer broken at each plant input with gain/phase margins, "
                  "disturbance responses, linear zones (docs/analysis.md)",
       .request = "AnalyzeRequest",
       .response = "AnalyzeResult",
       .handler = [](Api& a, Q q) { return Answer(RunAnalyze(q.body, a.sessions_, a.limits())); }},
      {.method = "POST",
       .path = "/api/simulate",
       .operation_id = "simulate",
       .summary = "Batch run faster than real time: series + metrics per vehicle (JSON or CSV); "
                  "with \"sweep\": many runs on all cores, per-run metrics, percentiles and "
                  "envelopes",
       .request = "SimulateSpec",
       .response = "SimulateResult",
       .query = {"format"},
       .batch = true,
       .handler = [](Api& a, Q q) { return a.Simulate(q); }},
  });
}

ApiResponse Api::Simulate(const ApiRequest& q) {
  auto fmt = FormatOf(q);
  if (!fmt) return ErrorResponse(fmt.error());
  auto spec = DecodeSimulateSpec(q.body, limits());
  if (!spec) return ErrorResponse(spec.error());
  if (++active_batches_ > opt_.max_concurrent_batches) {
    --active_batches_;
    return ErrorResponse(
        MakeError(503, "limit_reached", "too many batch runs at once; retry shortly"));
  }
  SlotGuard guard{active_batches_};
  // Cancelled (the client went away, or shutdown): the slot is free as soon as the core has
  // stopped, within a few thousand steps. Nobody reads this answer.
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
  return SeriesResponse(fmt.value(), runs.value(), meta);
}

Json Api::HealthJson(Role role) const {
  // Open to everyone, but without a valid token it says only that the server is up.
  if (role == Role::kNone) return Json{{"status", "ok"}};
  const DecodeLimits lim = limits();
  return Json{
      {"status", "ok"},
      {"version", opt_.version},
      {"instance", opt_.instance},
      {"sessions", sessions_.List().size()},
      {"streams", open_streams.load()},
      {"limits", {{"time_scale", {{"min", lim.min_time_scale}, {"max", lim.max_time_scale}}}}}};
}

}  // namespace quadlab
