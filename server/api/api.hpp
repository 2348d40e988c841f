// The REST API as a route table of thin handlers (decode -> pure function -> encode), with no
// sockets: the HTTP layer (http_server.cpp) binds each route to cpp-httplib, the OpenAPI
// document is generated from the same table, and tests can call handlers directly.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "auth.hpp"
#include "batch.hpp"  // RunSimulate, RunSimulateSweep: the batch path
#include "codec.hpp"
#include "gainset_store.hpp"
#include "session.hpp"

namespace quadlab {

struct ApiRequest {
  std::string method;
  std::string path;
  std::vector<std::string> captures;         // the route pattern's groups, in order
  std::map<std::string, std::string> query;  // first value of each query parameter
  std::string body;
  std::string source;          // the X-QuadLab-Source header ("" if none): who made a change
  Role role{Role::kOperator};  // who is asking (the HTTP layer's token check)
  bool token_required{false};  // the server requires a token (issue 20)
  /// Set by the HTTP layer while a batch route runs (Route::batch): the client went away or
  /// the server is stopping. Long handlers pass it to the core, which stops (issue 12).
  const CancelFlag* cancel{nullptr};
};

/// The source of a change for the history: the request's X-QuadLab-Source if it is 1-32
/// characters of [A-Za-z0-9_.:-], else `fallback`.
std::string SourceOf(const ApiRequest& r, const std::string& fallback);
/// The role a change is recorded with: the token's (operator), or "local" when the server
/// needs no token (loopback without --token).
std::string ActorRole(const ApiRequest& r);

struct ApiResponse {
  int status{200};
  std::string content_type{"application/json"};
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

ApiResponse JsonResponse(int status, const Json& j);
ApiResponse ErrorResponse(const ApiError& e);
/// A body already encoded, sent as is (application/json unless the caller changes it).
ApiResponse BodyResponse(std::string body);
/// The request's ?format=: json (the default) or csv; 400 otherwise.
Result<std::string> FormatOf(const ApiRequest& r);
/// A series (a session's history, a batch run) as JSON or CSV.
ApiResponse SeriesResponse(const std::string& format, const std::vector<SeriesResult>& runs,
                           const BatchMeta& meta);

struct Route {
  std::string method;   // GET | POST | PUT | PATCH | DELETE
  std::string path;     // OpenAPI template, e.g. /api/sessions/{id}
  std::string pattern;  // regex for the router, groups = path parameters
  std::string operation_id;
  std::string summary;
  std::string request_schema;      // components/schemas name of the JSON body, or ""
  std::string response_schema;     // components/schemas name of the success body, or ""
  std::vector<std::string> query;  // query parameter names (documented in OpenAPI)
  int success{200};
  std::string content_type{"application/json"};  // of the success response
  bool streaming{false};                         // SSE: served by the HTTP layer, handler unused
  Role role{Role::kOperator};  // the role it needs: RequiredRole(operation_id) (auth.hpp)
  /// A batch run (POST /api/simulate): the HTTP layer runs the handler on a thread of its own
  /// with ApiRequest::cancel, and cancels it when the client goes away (http_server.cpp).
  bool batch{false};
  std::function<ApiResponse(const ApiRequest&)> handler;
};

class Api;
class Session;

/// One row of the route table (Api::BuildRoutes): what a Route is, without its regex (made
/// from the path's template by PatternOf) and with the handler as a plain function. A handler
/// is either `handler` or `on_session`, which gets the session of {id} (404 when there is none).
struct RouteDecl {
  const char* method{"GET"};
  const char* path{""};  // OpenAPI template: {id} a session, {did} a disturbance, {name} a gain set
  const char* operation_id{""};
  const char* summary{""};
  const char* request{""};   // components/schemas name of the JSON body, or ""
  const char* response{""};  // components/schemas name of the success body, or ""
  int success{200};
  std::vector<std::string> query{};
  const char* content_type{"application/json"};
  bool streaming{false};
  bool batch{false};
  ApiResponse (*handler)(Api&, const ApiRequest&){nullptr};
  ApiResponse (*on_session)(Api&, const ApiRequest&, Session&){nullptr};
};

/// The router's regex of a path template ("/api/sessions/{id}" ->
/// "/api/sessions/([A-Za-z0-9_-]{1,64})").
std::string PatternOf(const std::string& path);

struct ApiOptions {
  std::size_t max_concurrent_batches{2};  // POST /api/simulate running at once
  std::string version{"0.0.0"};
  std::size_t max_streams{128};
  /// Identifies this server process in GET /api/health; a page that sees a new one after a
  /// reconnect knows the server restarted. Empty: a random one is made at start.
  std::string instance;
};

class Api {
 public:
  Api(SessionManager& sessions, ApiOptions opt);

  const std::vector<Route>& routes() const { return routes_; }
  /// The OpenAPI 3 document (generated once from routes() and ParamTable()).
  const std::string& OpenApiJson() const { return openapi_; }
  SessionManager& sessions() { return sessions_; }
  const ApiOptions& options() const { return opt_; }

  /// Open SSE streams (the HTTP layer counts them against options().max_streams).
  std::atomic<std::size_t> open_streams{0};

  /// The gain-set store (set once before serving; without one the gain-set routes answer 503).
  void SetStore(std::shared_ptr<GainSetStore> store) { store_ = std::move(store); }
  const std::shared_ptr<GainSetStore>& store() const { return store_; }

 private:
  void BuildRoutes();
  void BuildSessionRoutes();  // session_api.cpp (/api/sessions and below)
  void BuildGainSetRoutes();  // gainset_api.cpp (gain sets and POST /api/compare)
  void AddRoutes(const std::vector<RouteDecl>& table);
  ApiResponse Simulate(const ApiRequest& q);  // POST /api/simulate
  Json HealthJson(Role role) const;
  DecodeLimits limits() const { return sessions_.options().limits; }
  Result<Json> RunCompare(const std::string& body);
  Result<std::shared_ptr<Session>> FindSession(const ApiRequest& r) const;

  SessionManager& sessions_;
  const ApiOptions opt_;
  std::vector<Route> routes_;
  std::string openapi_;
  std::atomic<std::size_t> active_batches_{0};
  std::shared_ptr<GainSetStore> store_;
};

/// The OpenAPI 3.0 document for a route table.
Json BuildOpenApi(const std::vector<Route>& routes, const std::string& version);

/// The placeholder page served at / when the web root has no index.html.
const std::string& PlaceholderPage();

}  // namespace quadlab
