// HttpServer: its set-up (the route table bound to httplib, the error handler), start, stop and
// the autosave thread. The request checks are in http_guards.cpp, the streams and batch runs in
// http_streaming.cpp (http_server_impl.hpp).
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "http_server_impl.hpp"

namespace quadlab {

namespace {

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

}  // namespace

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
    // The Request it passes here is a non-const object (Server::process_request owns it): the
    // checks may clear some of its headers (PreRoute, http_guards.cpp).
    return PreRoute(const_cast<httplib::Request&>(req), res);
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
