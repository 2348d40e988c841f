// The private side of HttpServer (http_server.hpp): its state (HttpServer::Impl) and the
// helpers its three files share. http_server.cpp sets the server up (routes, error handler)
// and starts and stops it, http_guards.cpp checks every request before routing (Host, Origin,
// tokens and roles, body rules), http_streaming.cpp serves the answers that outlive their
// handler (SSE streams, padded batch runs). httplib.h is included only by these files and
// http_front.cpp; no Eigen in them (NOTES-deps: <resolv.h>).
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "auth.hpp"
#include "gainset.hpp"  // params.hpp is already in through http_server.hpp
#include "http_front.hpp"
#include "http_server.hpp"

namespace quadlab {

inline std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline void SendError(httplib::Response& res, const ApiError& e) {
  res.status = e.status;
  res.set_content(EncodeError(e), "application/json");
}

/// The answer of a route handler, as httplib's response.
inline void Apply(const ApiResponse& a, httplib::Response& res) {
  res.status = a.status;
  for (const auto& [k, v] : a.headers) res.set_header(k, v);
  if (a.content_type.rfind("text/html", 0) != 0) res.set_header("Cache-Control", "no-store");
  res.set_content(a.body, a.content_type);
}

/// A batch run in flight: its cancel flag (read by the core) and its handler's answer. The
/// future (std::async) waits for the handler's thread when it goes, so `cancel` outlives it.
/// (Outside the anonymous namespace: HttpServer::Impl holds a set of them, and in a unity
/// build this file is not the main file, so GCC warns about -Wsubobject-linkage.)
struct BatchJob {
  CancelFlag cancel{false};
  std::future<ApiResponse> result;
};

struct HttpServer::Impl {
  ServerOptions opt;
  SessionManager sessions;
  Api api;
  FrontServer svr;  // httplib::Server with our connection layer (http_front.hpp)
  std::thread listener;
  std::atomic<bool> stopping{false};
  std::atomic<bool> stopped{false};
  int port{-1};
  int listen_fd{-1};  // the listening socket (set by the socket-options hook)
  struct RoutePattern {
    std::string method;
    std::regex re;
    Role role;
  };
  std::vector<RoutePattern> route_patterns;
  // Access control (issue 20).
  FailureLimiter limiter;
  std::atomic<std::size_t> viewer_streams{0};
  bool token_required() const { return !opt.token.empty(); }
  /// The token a request presents: Authorization: Bearer, else the per-port cookie ("" none).
  std::string Presented(const httplib::Request& req) const;
  /// The role of a presented token (kNone if it is neither token); both are always compared.
  Role RoleOfToken(const std::string& presented) const;
  /// The caller's role as the handlers see it: operator when no token is needed.
  Role RoleOf(const httplib::Request& req) const {
    return token_required() ? RoleOfToken(Presented(req)) : Role::kOperator;
  }
  /// The role the route of (method, path) needs: kNone outside /api, kViewer for an /api
  /// path that no route serves (it then answers 404/405 to a valid token only).
  Role RequiredRoleOf(const std::string& method, const std::string& path) const;
  /// The token checks of the pre-routing handler: true if it answered.
  bool CheckAccess(httplib::Request& req, httplib::Response& res);
  /// Every check of a request before routing (http_guards.cpp): Handled if it answered.
  httplib::Server::HandlerResponse PreRoute(httplib::Request& req, httplib::Response& res);
  std::shared_ptr<GainSetStore> store;
  // Autosave (issue 15): a thread that saves each session's values when they changed.
  std::thread autosaver;
  std::mutex autosave_m;
  std::condition_variable autosave_cv;
  bool autosave_stop{false};
  std::map<std::string, std::uint64_t> autosaved;  // session id -> param_version saved
  bool autosave_failed{false};                     // reported once on stderr
  void AutosaveOnce();

  static SessionOptions WithLimits(const ServerOptions& o) { return o.session; }

  explicit Impl(ServerOptions o)
      : opt(std::move(o)),
        sessions(WithLimits(opt), opt.max_sessions),
        api(sessions, ApiOptions{opt.max_concurrent_batches, QUADLAB_VERSION, opt.max_streams, {}}),
        svr(FrontLimitsOf(opt),
            [](int status, const std::string& code, const std::string& msg) {
              return EncodeError(MakeError(status, code, msg));
            }),
        limiter(opt.auth_fail_limit, std::chrono::milliseconds(opt.auth_fail_window_ms)) {}

  static FrontLimits FrontLimitsOf(const ServerOptions& o) {
    FrontLimits l;
    l.max_head_bytes = o.max_head_bytes;
    l.max_header_lines = o.max_header_lines;
    l.max_body = o.max_body;
    l.request_timeout_ms = o.request_timeout_s * 1000;
    l.keep_alive_timeout_ms = o.keep_alive_timeout_s * 1000;
    l.write_timeout_ms = o.write_timeout_s * 1000;
    return l;
  }

  // Batch runs in flight (issue 12): Stop() cancels them all.
  std::mutex batches_m;
  std::set<std::shared_ptr<BatchJob>> batches;
  void RunBatchRoute(const std::function<ApiResponse(const ApiRequest&)>& handler, ApiRequest q,
                     httplib::Response& res);

  void Setup();
  void ServeEvents(const httplib::Request& req, httplib::Response& res);
};

}  // namespace quadlab
