// httplib.h is included here only; no Eigen in this translation unit (NOTES-deps: <resolv.h>).
#include "http_server.hpp"

#include <httplib.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <future>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "auth.hpp"
#include "gainset.hpp"  // params.hpp is already in through http_server.hpp
#include "http_front.hpp"

namespace quadlab {

namespace {

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool IsIpLiteral(const std::string& h) {
  if (h.empty()) return false;
  if (h.front() == '[') return h.back() == ']';
  return std::all_of(h.begin(), h.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; });
}

void SendError(httplib::Response& res, const ApiError& e) {
  res.status = e.status;
  res.set_content(EncodeError(e), "application/json");
}

std::string_view DefaultCode(int status) {
  switch (status) {
    case 400:
      return "bad_request";
    case 401:
      return "unauthorized";
    case 403:
      return "forbidden_origin";
    case 404:
      return "not_found";
    case 405:
      return "method_not_allowed";
    case 408:
      return "timeout";
    case 411:
      return "length_required";
    case 413:
      return "payload_too_large";
    case 414:
      return "uri_too_long";
    case 415:
      return "unsupported_media_type";
    case 416:
      return "bad_request";
    case 421:
      return "misdirected_request";
    case 431:
      return "header_too_large";
    case 503:
      return "limit_reached";
    default:
      return status >= 500 ? "internal" : "bad_request";
  }
}

/// Why binding host:port fails (httplib only says that it did): the same bind, done here with
/// the same options, and its errno as text ("address already in use").
std::string BindError(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res))
    return ::gai_strerror(rc);
  std::string why = "unknown error";
  for (addrinfo* a = res; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    const bool ok = ::bind(fd, a->ai_addr, a->ai_addrlen) == 0;
    const int err = errno;
    ::close(fd);
    if (ok) continue;  // free again by now: a race with another process
    why = std::strerror(err);
    break;
  }
  ::freeaddrinfo(res);
  for (auto& c : why) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return why;
}

/// The answer of a route handler, as httplib's response.
void Apply(const ApiResponse& a, httplib::Response& res) {
  res.status = a.status;
  for (const auto& [k, v] : a.headers) res.set_header(k, v);
  if (a.content_type.rfind("text/html", 0) != 0) res.set_header("Cache-Control", "no-store");
  res.set_content(a.body, a.content_type);
}

}  // namespace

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

// A batch run (issue 12, item 4). httplib 0.11.4 cannot tell that a client went away while a
// handler computes, and a client that closes its socket normally sends only a FIN, which a
// half-closed client (one that sent its whole request and waits for the answer) sends too:
// only a write shows the difference (the second write to a closed peer fails). So the handler
// runs on a thread of its own with a cancel flag; a run that takes longer than
// batch_commit_ms is answered 200 with a chunked body, and a byte is written while it computes;
// a failed write cancels the run: the core stops within kCancelPollSteps steps and the batch
// slot is free at once. JSON gets a space every batch_pad_ms (white space before the value).
// CSV has no white space to spare, but its first line depends on no run (SeriesCsvHeader):
// it goes out one byte at a time, every batch_pad_ms or every 1/40 of the time spent so far,
// whichever is longer, so that its 400 bytes outlast any run the step budget allows (hours)
// and a client that left is seen within 2.5 % of the run's time. The answer's bytes are the
// same as an unpadded one's (JSON: after its leading spaces). The status is then fixed: an
// error after that point (only a cancellation at shutdown can happen; the request was
// validated before) ends the transfer without its last chunk.
void HttpServer::Impl::RunBatchRoute(const std::function<ApiResponse(const ApiRequest&)>& handler,
                                     ApiRequest q, httplib::Response& res) {
  auto job = std::make_shared<BatchJob>();
  {
    std::lock_guard lk(batches_m);
    if (stopping) job->cancel = true;
    batches.insert(job);
  }
  auto forget = [this, job] {
    std::lock_guard lk(batches_m);
    batches.erase(job);
  };
  const auto fmt = q.query.find("format");
  const bool csv = fmt != q.query.end() && fmt->second == "csv";
  q.cancel = &job->cancel;
  const auto t0 = std::chrono::steady_clock::now();
  job->result = std::async(std::launch::async, [handler, q = std::move(q)] { return handler(q); });
  if (job->result.wait_for(std::chrono::milliseconds(opt.batch_commit_ms)) ==
      std::future_status::ready) {
    const ApiResponse a = job->result.get();
    forget();
    Apply(a, res);
    return;
  }
  res.status = 200;
  res.set_header("Cache-Control", "no-store");
  const auto pad = std::chrono::milliseconds(std::max(10, opt.batch_pad_ms));
  // What has been sent while the run computes: JSON's spaces (not part of the answer), or the
  // first `sent` bytes of the CSV answer.
  auto sent = std::make_shared<std::size_t>(0);
  res.set_chunked_content_provider(
      csv ? "text/csv; charset=utf-8" : "application/json",
      [job, pad, csv, t0, sent](std::size_t, httplib::DataSink& sink) {
        const std::string& header = SeriesCsvHeader();
        for (;;) {
          auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(pad);
          if (csv) {
            const auto spent = std::chrono::steady_clock::now() - t0;
            wait =
                std::max(wait, std::chrono::duration_cast<std::chrono::milliseconds>(spent / 40));
          }
          if (job->result.wait_for(wait) == std::future_status::ready) {
            const ApiResponse a = job->result.get();
            if (a.status != 200) return false;  // too late for its status: cut short
            std::size_t off = 0;
            if (csv) {
              // (Every 200 CSV answer starts with its header; cut short if one did not.)
              if (a.body.compare(0, *sent, header, 0, *sent) != 0) return false;
              off = *sent;
            }
            constexpr std::size_t kPiece = 1 << 20;
            for (; off < a.body.size(); off += kPiece)
              if (!sink.write(a.body.data() + off, std::min(kPiece, a.body.size() - off)))
                return false;
            sink.done();
            return true;
          }
          // The probe: a space, or the CSV header's next byte (the last one is kept for the
          // answer, so that a header alone never looks like a whole empty answer).
          bool ok = true;
          if (!csv)
            ok = sink.write(" ", 1);
          else if (*sent + 1 < header.size())
            ok = sink.write(header.data() + (*sent)++, 1);
          if (!ok) {  // the client is gone (a reset or a failed write)
            job->cancel = true;
            return false;
          }
        }
      },
      [job, forget](bool) {
        job->cancel = true;  // (no effect once the run is over)
        if (job->result.valid()) job->result.wait();
        forget();
      });
}

void HttpServer::Impl::AutosaveOnce() {
  for (const auto& s : sessions.List()) {
    const std::uint64_t v = s->param_version();  // read first: a later change saves again
    auto it = autosaved.find(s->id());
    if (v == 0 || (it != autosaved.end() && it->second == v)) continue;
    GainSetRecord r = s->GainSetSnapshot();
    r.name = AutosaveName(s->id());
    r.note = "autosave of session " + s->id();
    try {
      store->Put(r);
      autosaved[s->id()] = v;
      autosave_failed = false;
    } catch (const sql::SqliteError& e) {
      if (!autosave_failed)
        std::fprintf(stderr, "quadlab serve: autosave of '%s' failed: %s (retrying)\n",
                     s->id().c_str(), e.what());
      autosave_failed = true;
    }
  }
}

bool HttpServer::HostAllowed(const std::string& host_header, const ServerOptions& opt, int port) {
  if (host_header.empty() || host_header.size() > 255) return false;
  std::string host = Lower(host_header), port_text;
  if (host.front() == '[') {
    const auto close = host.find(']');
    if (close == std::string::npos) return false;
    if (close + 1 < host.size()) {
      if (host[close + 1] != ':') return false;
      port_text = host.substr(close + 2);
    }
    host = host.substr(0, close + 1);
  } else if (const auto colon = host.find(':'); colon != std::string::npos) {
    port_text = host.substr(colon + 1);
    host = host.substr(0, colon);
  }
  // The effective port must be this server's exactly: a Host (or Origin) without a port means
  // http's default, 80. Browsers leave ":80" out of a port-80 page's origin, so accepting a
  // port-less "localhost" let any page on port 80 of this machine pass (issue 12, item 3).
  if (port_text.empty() ? port != 80 : port_text != std::to_string(port)) return false;
  if (host == "localhost" || host == "127.0.0.1" || host == "[::1]") return true;
  const std::string bind = Lower(opt.bind);
  if (host == bind || host == "[" + bind + "]") return true;
  for (const auto& a : opt.allowed_hosts)
    if (host == Lower(a)) return true;
  // Bound to every interface: any IP literal is fine (DNS rebinding needs a host name).
  if ((bind == "0.0.0.0" || bind == "::") && IsIpLiteral(host)) return true;
  return false;
}

bool HttpServer::OriginAllowed(const std::string& origin, const ServerOptions& opt, int port) {
  // An origin is scheme://host[:port] with no path; this server speaks plain http only.
  const std::string o = Lower(origin);
  constexpr std::string_view kScheme = "http://";
  if (o.size() <= kScheme.size() || o.compare(0, kScheme.size(), kScheme) != 0) return false;
  const std::string host = o.substr(kScheme.size());
  if (host.find('/') != std::string::npos) return false;
  return HostAllowed(host, opt, port);
}

std::string HttpServer::Impl::Presented(const httplib::Request& req) const {
  const std::string auth = req.get_header_value("Authorization");
  if (!auth.empty()) {
    // "Bearer" is case-insensitive (RFC 9110 11.1); anything else is presented as a whole
    // (and fails the compare).
    if (auth.size() > 7 && Lower(auth.substr(0, 7)) == "bearer ") {
      const auto b = auth.find_first_not_of(' ', 7);
      return b == std::string::npos ? auth : auth.substr(b);
    }
    return auth;
  }
  return CookieValue(req.get_header_value("Cookie"), TokenCookieName(port));
}

Role HttpServer::Impl::RoleOfToken(const std::string& presented) const {
  if (presented.empty()) return Role::kNone;
  const bool op = TokenEquals(presented, opt.token);
  const bool viewer = !opt.viewer_token.empty() && TokenEquals(presented, opt.viewer_token);
  return op ? Role::kOperator : viewer ? Role::kViewer : Role::kNone;
}

Role HttpServer::Impl::RequiredRoleOf(const std::string& method, const std::string& path) const {
  if (path != "/api" && path.rfind("/api/", 0) != 0) return Role::kNone;  // static files
  const std::string m = method == "HEAD" ? "GET" : method;
  for (const auto& r : route_patterns)
    if (r.method == m && std::regex_match(path, r.re)) return r.role;
  return Role::kViewer;
}

bool HttpServer::Impl::CheckAccess(httplib::Request& req, httplib::Response& res) {
  if (!token_required()) return false;
  const bool is_page = req.path == "/" && (req.method == "GET" || req.method == "HEAD");
  const bool link = is_page && req.has_param("token");
  const std::string presented = link ? req.get_param_value("token") : Presented(req);
  const Role need = RequiredRoleOf(req.method, req.path);
  // Static files never look at a token (the page shell holds nothing secret; a browser sends
  // its cookie with each of them).
  if (need == Role::kNone && !link && req.path != "/api/health") return false;
  if (presented.empty() && !link) {
    if (need == Role::kNone) return false;
    SendError(res, MakeError(401, "unauthorized",
                             "this server needs a token: open the link that `quadlab serve` "
                             "printed at start-up (/?token=...), or send Authorization: Bearer "
                             "TOKEN"));
    res.set_header("WWW-Authenticate", "Bearer realm=\"quadlab\"");
    return true;
  }
  // A token is presented (to any route, the open ones too: /api/health would otherwise answer
  // guesses): a client address with too many wrong ones waits, whatever it presents now.
  if (const int wait = limiter.RetryAfter(req.remote_addr)) {
    SendError(res, MakeError(429, "too_many_requests",
                             "too many wrong tokens from " + req.remote_addr + "; retry in " +
                                 std::to_string(wait) + " s"));
    res.set_header("Retry-After", std::to_string(wait));
    return true;
  }
  const Role role = RoleOfToken(presented);
  if (role == Role::kNone) limiter.Fail(req.remote_addr, presented);
  if (link) {
    // The browser's way in (Jupyter-style): the token becomes a cookie of this port, and the
    // address bar (history, screenshots, a shoulder) no longer shows it. Other query
    // parameters (?session=) are kept. A wrong token sets nothing: the page then asks.
    std::string query;
    for (const auto& [k, v] : req.params)
      if (k != "token")
        query += (query.empty() ? "?" : "&") + k + "=" + httplib::detail::encode_query_param(v);
    res.status = 303;
    res.set_header("Location", "/" + query);
    res.set_header("Cache-Control", "no-store");
    res.set_header("Referrer-Policy", "no-referrer");
    if (role != Role::kNone)
      res.set_header("Set-Cookie", TokenCookieName(port) + "=" + presented +
                                       "; Path=/; HttpOnly; SameSite=Strict; Max-Age=2592000" +
                                       (opt.cookie_secure ? "; Secure" : ""));
    res.set_content("", "text/plain");
    return true;
  }
  if (need == Role::kNone) return false;
  if (role == Role::kNone) {
    SendError(res, MakeError(401, "unauthorized",
                             "the token is not valid for this server (replaced with "
                             "--new-token?); use the link printed at start-up"));
    res.set_header("WWW-Authenticate", "Bearer realm=\"quadlab\", error=\"invalid_token\"");
    return true;
  }
  if (role < need) {
    SendError(res, MakeError(403, "forbidden_role",
                             "the " + std::string(RoleName(role)) + " token may not " + req.method +
                                 " " + req.path +
                                 ": watching and reading only; the operator token changes "
                                 "things"));
    return true;
  }
  return false;
}

void HttpServer::Impl::ServeEvents(const httplib::Request& req, httplib::Response& res) {
  auto session = sessions.Find(req.matches[1].str());
  if (!session) {
    SendError(res, MakeError(404, "not_found", "no session '" + req.matches[1].str() + "'", "id"));
    return;
  }
  if (stopping) {
    SendError(res, MakeError(503, "limit_reached", "the server is shutting down"));
    return;
  }
  if (++api.open_streams > opt.max_streams) {
    --api.open_streams;
    SendError(res, MakeError(503, "limit_reached",
                             "at most " + std::to_string(opt.max_streams) +
                                 " open event streams; close one (one EventSource per page)"));
    return;
  }
  // Viewers cannot take the slots kept for operators (issue 20).
  const bool viewer = RoleOf(req) == Role::kViewer;
  if (viewer) {
    const std::size_t kept = opt.operator_streams
                                 ? std::min(opt.operator_streams, opt.max_streams - 1)
                                 : opt.max_streams / 4;
    if (++viewer_streams > opt.max_streams - kept) {
      --viewer_streams;
      --api.open_streams;
      SendError(res, MakeError(503, "limit_reached",
                               "every event stream open to viewers is in use (" +
                                   std::to_string(opt.max_streams - kept) +
                                   "; the others are kept for operators)"));
      return;
    }
  }
  ++session->streams;
  struct StreamState {
    std::shared_ptr<SseHub> hub;
    SseHub::Cursor cursor;
    bool first{true};
    std::vector<SseHub::Message> msgs;
  };
  auto st = std::make_shared<StreamState>();
  st->hub = session->hub();
  st->cursor = st->hub->NewCursor();
  const int heartbeat = std::max(50, opt.heartbeat_ms);
  const int retry = opt.retry_ms;
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");
  // Exactly "text/event-stream": with a charset httplib may compress and never flush.
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, st, heartbeat, retry](std::size_t, httplib::DataSink& sink) {
        if (st->first) {
          st->first = false;
          const std::string hello = "retry: " + std::to_string(retry) + "\n: quadlab\n\n";
          if (!sink.write(hello.data(), hello.size())) return false;
        }
        st->msgs.clear();
        if (stopping ||
            !st->hub->Wait(st->cursor, std::chrono::milliseconds(heartbeat), st->msgs)) {
          // Server stopping: drop the connection (false) rather than end the response cleanly.
          // After a clean end httplib keeps the connection for the client's next request, up
          // to keep_alive_timeout_s, and Stop() joins every worker: with 100 open streams whose
          // clients keep their connections (as browsers do), Stop() took 2.0 s
          // (tests/server/faults_test.cpp, ShutdownWithHundredOpenStreams...).
          if (stopping) return false;
          sink.done();  // session deleted: end the stream
          return true;
        }
        if (st->msgs.empty()) return sink.write(": hb\n\n", 6);
        for (const auto& m : st->msgs)
          if (!sink.write(m->data(), m->size())) return false;  // client gone
        return true;
      },
      [this, session, viewer](bool) {
        --api.open_streams;
        --session->streams;
        if (viewer) --viewer_streams;
      });
}

void HttpServer::Impl::Setup() {
  const std::size_t threads = opt.threads ? opt.threads : opt.max_streams + 32;
  // Workers run complete requests only (http_front.hpp): slow or idle connections wait in the
  // front layer's reader thread, not here.
  svr.new_task_queue = [this, threads] { return svr.MakeQueue(threads); };
  // No Nagle: httplib writes the headers and the body separately, and the second small write
  // waited for the client's delayed ACK (a PATCH answered in 44 ms instead of < 1 ms).
  svr.set_tcp_nodelay(true);
  svr.set_keep_alive_timeout(opt.keep_alive_timeout_s);
  svr.set_write_timeout(opt.write_timeout_s, 0);
  svr.set_payload_max_length(opt.max_body);
  svr.set_default_headers({{"X-Content-Type-Options", "nosniff"}});
  // httplib 0.11 listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG, compiled into the
  // .so): a burst of connections (100 streams opened at once in
  // tests/server/faults_test.cpp; EventSources of many tabs reconnecting after a restart)
  // overflowed it, the kernel dropped handshakes and clients waited 1, 3, 7 s... for their
  // SYN retries. Keep httplib's socket options, remember the socket, and listen() again with
  // a larger backlog once bound (Start(); Linux updates the backlog of a listening socket).
  //
  // httplib's default_socket_options set SO_REUSEPORT on Linux: a second `quadlab serve` on the
  // same port then bound silently and the kernel split the connections between the two
  // servers (issue 12, item 9). SO_REUSEADDR only: fast restarts (TIME_WAIT) still work, a
  // port in use fails to bind.
  svr.set_socket_options([this](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    listen_fd = sock;
  });

  svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    using HR = httplib::Server::HandlerResponse;
    // No response compression. httplib 0.11 picks brotli at its slowest setting whenever the
    // client accepts it: three.js took 4.9 s and a 3 MB /api/simulate answer 13 s to compress,
    // for a server that only talks over loopback. httplib decides from this request header
    // after routing; the Request it passes here is a non-const object (Server::process_request
    // owns it), so erasing the header is well defined.
    auto& mreq = const_cast<httplib::Request&>(req);
    mreq.headers.erase("Accept-Encoding");
    // Range (issue 12, item 1): httplib applies it to every answer and builds a multi-range
    // answer in memory, one copy of the body per range: 40 "0-" ranges on a history answer
    // took 435 MB. API answers ignore Range (a full 200, no Content-Range; RFC 9110 allows
    // ignoring it); static files honour a single range and ignore several. Cleared here,
    // before any answer is made (httplib reads req.ranges only when it writes the answer).
    // (The file handler answers 206 whenever a Range header is present: it goes too.)
    if (req.ranges.size() > 1 || req.path.rfind("/api", 0) == 0 ||
        (req.method != "GET" && req.method != "HEAD")) {
      mreq.ranges.clear();
      mreq.headers.erase("Range");
    }
    if (!HttpServer::HostAllowed(req.get_header_value("Host"), opt, port)) {
      SendError(res, MakeError(421, "misdirected_request",
                               "the Host header does not name this server (DNS rebinding "
                               "protection); use http://localhost:" +
                                   std::to_string(port)));
      return HR::Handled;
    }
    // Cross-site requests (docs/security.md): a page of any web site can make the user's
    // browser send requests to 127.0.0.1. Browsers name that page in `Origin` on every
    // POST/PATCH/DELETE (also "simple" no-cors ones and form posts) and on every CORS request
    // (fetch, EventSource). The dashboard is served by this server, so its requests carry this
    // server's own origin or none; any other Origin (another site, another local port, "null"
    // from a sandboxed frame or file://) is refused before the request can change anything.
    // No Access-Control-Allow-Origin header is ever sent, so a cross-site page cannot read
    // any answer either. Clients that are not browsers (curl, scripts) send no Origin.
    if (req.has_header("Origin") &&
        !HttpServer::OriginAllowed(req.get_header_value("Origin"), opt, port)) {
      SendError(res, MakeError(403, "forbidden_origin",
                               "requests from another web site (Origin: " +
                                   req.get_header_value("Origin").substr(0, 100) +
                                   ") are not accepted; open http://localhost:" +
                                   std::to_string(port) + "/ instead"));
      res.set_header("Connection", "close");
      return HR::Handled;
    }
    // Access control (issue 20): token (401, 429 after too many wrong ones), then role (403).
    if (CheckAccess(mreq, res)) return HR::Handled;
    // httplib decodes %00 into the path and its file handler then opens the path's c_str():
    // GET /index.html%00.txt served index.html (tests/server/bad_input_test.cpp). Not a way
    // out of the web root (the part before the NUL is validated), but no name has a NUL.
    if (req.path.find('\0') != std::string::npos) {
      SendError(res, MakeError(400, "bad_request", "the path contains a NUL byte"));
      return HR::Handled;
    }
    const bool has_body_method = req.method == "POST" || req.method == "PATCH" ||
                                 req.method == "PUT" || req.method == "DELETE";
    if (!has_body_method) return HR::Unhandled;
    const std::string te = Lower(req.get_header_value("Transfer-Encoding"));
    if (!te.empty() && te != "identity") {
      SendError(res, MakeError(411, "length_required",
                               "chunked request bodies are not accepted; send Content-Length"));
      res.set_header("Connection", "close");
      return HR::Handled;
    }
    std::size_t length = 0;
    const std::string cl = req.get_header_value("Content-Length");
    if (!cl.empty()) {
      char* end = nullptr;
      const unsigned long long v = std::strtoull(cl.c_str(), &end, 10);
      // Digits only: strtoull also takes "-2" (as 2^64 - 2) and leading blanks.
      if (end == cl.c_str() || *end != '\0' || cl.find_first_not_of("0123456789") != cl.npos) {
        SendError(res, MakeError(400, "bad_request", "bad Content-Length"));
        res.set_header("Connection", "close");
        return HR::Handled;
      }
      if (v > opt.max_body) {
        SendError(res, MakeError(413, "payload_too_large",
                                 "the body exceeds " + std::to_string(opt.max_body) + " bytes"));
        res.set_header("Connection", "close");
        return HR::Handled;
      }
      length = static_cast<std::size_t>(v);
    }
    // A body must be JSON. A Content-Type that is given must be JSON even with no body: an
    // empty text/plain form post (a "simple" cross-site request from a browser too old to send
    // Origin) would otherwise reach POST /api/sessions, whose spec may be empty, and create a
    // session (found by tests/server/bad_input_test.cpp).
    if (length > 0 || req.has_header("Content-Type")) {
      const std::string ct = Lower(req.get_header_value("Content-Type"));
      const std::string media = ct.substr(0, ct.find(';'));
      if (media != "application/json") {
        SendError(res, MakeError(415, "unsupported_media_type",
                                 "request bodies must be Content-Type: application/json"));
        res.set_header("Connection", "close");
        return HR::Handled;
      }
    }
    return HR::Unhandled;
  });

  svr.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        SendError(res, MakeError(500, "internal", "internal error"));
      });

  svr.set_error_handler(httplib::Server::HandlerWithResponse(
      [this](const httplib::Request& req, httplib::Response& res) {
        using HR = httplib::Server::HandlerResponse;
        // An error answer is whole: httplib applies Range after this handler (a 404 of a
        // static path with a Range header was a slice of the JSON error).
        const_cast<httplib::Request&>(req).ranges.clear();
        if (!res.body.empty()) return HR::Unhandled;  // our handlers' JSON errors
        if (res.status == 404) {
          std::vector<std::string> allow;
          for (const auto& [method, re, role] : route_patterns)
            if (std::regex_match(req.path, re) && method != req.method) allow.push_back(method);
          if (!allow.empty() && req.method != "HEAD") {
            std::string list;
            for (const auto& m : allow) list += (list.empty() ? "" : ", ") + m;
            SendError(res, MakeError(405, "method_not_allowed",
                                     req.method + " is not allowed on " + req.path +
                                         " (allowed: " + list + ")"));
            res.set_header("Allow", list);
            return HR::Handled;
          }
          SendError(res, MakeError(404, "not_found", "no route " + req.method + " " + req.path));
          return HR::Handled;
        }
        const int status = res.status;
        SendError(res, MakeError(status, std::string(DefaultCode(status)),
                                 "request refused (HTTP " + std::to_string(status) + ")"));
        return HR::Handled;
      }));

  if (opt.access_log) {
    // The path only, never the query (GET /?token=...) nor any header: the log never shows a
    // token. The client address tells whose attempts were refused (401, 429).
    svr.set_logger([](const httplib::Request& req, const httplib::Response& res) {
      std::fprintf(stderr, "%s %s %s -> %d\n", req.remote_addr.c_str(), req.method.c_str(),
                   req.path.c_str(), res.status);
    });
  }

  for (const Route& r : api.routes()) {
    route_patterns.push_back({r.method, std::regex(r.pattern), r.role});
    if (r.streaming) {
      svr.Get(r.pattern, [this](const httplib::Request& req, httplib::Response& res) {
        ServeEvents(req, res);
      });
      continue;
    }
    auto handler = r.handler;
    auto fn = [this, handler, batch = r.batch](const httplib::Request& req,
                                               httplib::Response& res) {
      ApiRequest q;
      q.method = req.method;
      q.path = req.path;
      for (std::size_t i = 1; i < req.matches.size(); ++i) q.captures.push_back(req.matches[i]);
      for (const auto& [k, v] : req.params) q.query.emplace(k, v);
      q.body = req.body;
      q.source = req.get_header_value("X-QuadLab-Source");
      q.role = RoleOf(req);
      q.token_required = token_required();
      if (batch) {
        RunBatchRoute(handler, std::move(q), res);
        return;
      }
      Apply(handler(q), res);
    };
    if (r.method == "GET")
      svr.Get(r.pattern, fn);
    else if (r.method == "POST")
      svr.Post(r.pattern, fn);
    else if (r.method == "PATCH")
      svr.Patch(r.pattern, fn);
    else if (r.method == "PUT")
      svr.Put(r.pattern, fn);
    else if (r.method == "DELETE")
      svr.Delete(r.pattern, fn);
  }
}

HttpServer::HttpServer(ServerOptions opt) : impl_(std::make_unique<Impl>(std::move(opt))) {}

HttpServer::~HttpServer() { Stop(); }

bool HttpServer::Start(std::string* error) {
  auto fail = [&](std::string m) {
    if (error) *error = std::move(m);
    return false;
  };
  Impl& d = *impl_;
  if (d.opt.max_streams < 1) return fail("--max-streams must be at least 1");
  if (d.opt.token.empty() && !IsLoopbackBind(d.opt.bind))
    return fail("binding " + d.opt.bind + " (not loopback) needs a token (docs/security.md)");
  if (!d.opt.token.empty()) {
    if (const std::string why = TokenProblem(d.opt.token); !why.empty()) return fail(why);
  }
  if (!d.opt.viewer_token.empty()) {
    if (d.opt.token.empty()) return fail("a viewer token needs an operator token too");
    if (const std::string why = TokenProblem(d.opt.viewer_token); !why.empty())
      return fail("viewer token: " + why);
    if (TokenEquals(d.opt.viewer_token, d.opt.token))
      return fail("the viewer token must differ from the operator token");
  }
  if (d.opt.threads && d.opt.threads <= d.opt.max_streams)
    return fail("--threads must exceed --max-streams (each open stream holds a worker)");
  if (!d.opt.web_root.empty()) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(d.opt.web_root, ec))
      return fail("web root '" + d.opt.web_root + "' is not a directory");
    // Static files shadow GET handlers: the web folder must never contain api/.
    if (fs::exists(fs::path(d.opt.web_root) / "api", ec))
      return fail("web root '" + d.opt.web_root + "' contains 'api'; refusing to shadow /api");
  }
  // The gain-set store before anything else: a data folder that cannot be used is a clear
  // error at start, never a server that silently forgets.
  try {
    d.store = d.opt.data_dir.empty()
                  ? GainSetStore::OpenInMemory()
                  : std::shared_ptr<GainSetStore>(GainSetStore::Open(d.opt.data_dir));
    d.store->MoveAutosavesToRestart();
  } catch (const StoreOpenError& e) {
    return fail("data: " + std::string(e.what()));
  } catch (const sql::SqliteError& e) {
    return fail("data: " + d.opt.data_dir + ": " + e.what());
  }
  d.api.SetStore(d.store);
  try {
    if (d.opt.create_default) d.sessions.CreateDefault();
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  d.Setup();
  if (!d.opt.web_root.empty() && !d.svr.set_mount_point("/", d.opt.web_root))
    return fail("cannot serve web root '" + d.opt.web_root + "'");
  if (d.opt.port == 0) {
    d.port = d.svr.bind_to_any_port(d.opt.bind);
  } else {
    d.port = d.svr.bind_to_port(d.opt.bind, d.opt.port) ? d.opt.port : -1;
  }
  if (d.port <= 0) {
    d.sessions.StopAll();
    return fail("cannot bind " + d.opt.bind + ":" + std::to_string(d.opt.port) + ": " +
                BindError(d.opt.bind, d.opt.port));
  }
  if (d.listen_fd >= 0) ::listen(d.listen_fd, SOMAXCONN);  // see Setup(): backlog 5 -> 4096
  d.listener = std::thread([&d] { d.svr.listen_after_bind(); });
  d.autosaver = std::thread([&d] {
    std::unique_lock lk(d.autosave_m);
    while (!d.autosave_stop) {
      d.autosave_cv.wait_for(lk, std::chrono::milliseconds(std::max(50, d.opt.autosave_ms)));
      lk.unlock();
      d.AutosaveOnce();
      lk.lock();
    }
  });
  for (int i = 0; i < 200 && !d.svr.is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return true;
}

void HttpServer::Stop() {
  Impl& d = *impl_;
  if (d.stopped.exchange(true)) return;
  {
    // Running batches stop first (within a few thousand steps): their workers then return.
    std::lock_guard lk(d.batches_m);
    d.stopping = true;
    for (const auto& job : d.batches) job->cancel = true;
  }
  if (d.autosaver.joinable()) {
    {
      std::lock_guard lk(d.autosave_m);
      d.autosave_stop = true;
    }
    d.autosave_cv.notify_all();
    d.autosaver.join();
    d.AutosaveOnce();  // the last changes, before the sessions go
  }
  d.sessions.StopAll();  // closes every hub: open streams end at once
  d.svr.Shutdown();      // closes waiting connections, shuts down the ones being answered
  d.svr.stop();
  if (d.listener.joinable()) d.listener.join();
}

int HttpServer::port() const { return impl_->port; }
const ServerOptions& HttpServer::options() const { return impl_->opt; }
SessionManager& HttpServer::sessions() { return impl_->sessions; }
Api& HttpServer::api() { return impl_->api; }

}  // namespace quadlab
