// The checks of every request before routing (issue 12, issue 20, docs/security.md): the
// Host header (DNS rebinding), the Origin (cross-site requests), the token and its role, and
// the body rules (Content-Length, Content-Type, no chunked bodies).
#include <algorithm>
#include <cstdlib>

#include "http_server_impl.hpp"

namespace quadlab {

namespace {

bool IsIpLiteral(const std::string& h) {
  if (h.empty()) return false;
  if (h.front() == '[') return h.back() == ']';
  return std::all_of(h.begin(), h.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; });
}

}  // namespace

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

httplib::Server::HandlerResponse HttpServer::Impl::PreRoute(httplib::Request& mreq,
                                                            httplib::Response& res) {
  using HR = httplib::Server::HandlerResponse;
  const httplib::Request& req = mreq;
  // No response compression. httplib 0.11 picks brotli at its slowest setting whenever the
  // client accepts it: three.js took 4.9 s and a 3 MB /api/simulate answer 13 s to compress,
  // for a server that only talks over loopback. httplib decides from this request header
  // after routing; the Request it passes here is a non-const object (Server::process_request
  // owns it), so erasing the header is well defined.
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
}

}  // namespace quadlab
