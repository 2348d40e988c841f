// The HTTP layer: binds the route table (api.hpp) to cpp-httplib, serves the SSE streams and
// the web folder, and applies the hardening of NOTES-deps.md (Host check, body rules, limits,
// timeouts, exception handler). httplib.h stays out of this header (pimpl).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "api.hpp"
#include "session.hpp"

namespace quadlab {

struct ServerOptions {
  std::string bind{"127.0.0.1"};
  int port{8080};                // 0: any free port (tests)
  std::string web_root;          // served at /; empty: a placeholder page
  std::size_t max_streams{128};  // open SSE streams; past it, 503
  std::size_t threads{0};        // worker pool; 0: max_streams + 32
  std::size_t max_sessions{16};
  std::size_t max_body{256 * 1024};  // bytes
  std::size_t max_concurrent_batches{2};
  std::vector<std::string> allowed_hosts;  // extra Host names accepted (besides localhost...)
  int keep_alive_timeout_s{2};             // idle time between requests on a connection
  int request_timeout_s{10};          // whole request (head and body) from its first byte; then 408
  int write_timeout_s{2};             // one blocked write; then the connection is dropped
  std::size_t max_header_lines{100};  // past it 431
  std::size_t max_head_bytes{32 * 1024};  // request line + headers; past it 431
  int heartbeat_ms{1000};                 // SSE heartbeat comment when no frame came in this time
  int retry_ms{2000};                     // SSE retry: advice to the browser
  /// Batch runs (POST /api/simulate, issue 12): one still running after batch_commit_ms is
  /// answered 200 with a chunked JSON body that starts with a space every batch_pad_ms until
  /// the result is there (JSON allows white space before the value; a CSV answer sends its
  /// first line a byte at a time instead, see RunBatchRoute). A client that went away
  /// makes such a write fail, and its run is cancelled; a half-closed client is still answered.
  int batch_commit_ms{1000};
  int batch_pad_ms{250};
  bool access_log{false};
  bool create_default{true};
  /// The data folder (DIR/quadlab.db holds the gain sets). Empty: an in-memory store that
  /// forgets at exit (in-process tests); `quadlab serve` always gives one (--data, default
  /// $XDG_DATA_HOME/quadlab or ~/.local/share/quadlab).
  std::string data_dir;
  /// How often each session's changed controller values are autosaved as
  /// "autosave:<session>" (issue 15: at most 2 s after the last change).
  int autosave_ms{500};
  /// Access control (issue 20, docs/security.md). The operator token: empty means no token is
  /// needed, which Start() accepts only on a loopback bind address. `quadlab serve` fills it
  /// (--token, --token-file, QUADLAB_TOKEN, or the one kept in the data folder).
  std::string token;
  std::string viewer_token;         // read-only role; empty: none
  std::size_t operator_streams{0};  // stream slots a viewer cannot take; 0: max_streams / 4
  std::size_t auth_fail_limit{10};  // different wrong tokens per client address per window
  int auth_fail_window_ms{60000};   // then 429 with Retry-After
  bool cookie_secure{false};        // the token cookie's Secure flag (behind a TLS proxy)
  SessionOptions session{};
};

class HttpServer {
 public:
  explicit HttpServer(ServerOptions opt);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and serves on a background thread; returns false (with a message in *error) if the
  /// socket cannot be bound or the options are unusable.
  bool Start(std::string* error = nullptr);
  /// Ends every stream, stops the listener and joins; idempotent, returns within about 1 s.
  void Stop();
  int port() const;
  const ServerOptions& options() const;
  SessionManager& sessions();
  Api& api();

  /// True if `host` (a Host header value) names this server: localhost, the bound address or
  /// an allowed name, with this port or none. Exposed for tests.
  static bool HostAllowed(const std::string& host, const ServerOptions& opt, int port);
  /// True if `origin` (an Origin header value) is this server's own: http:// and a host that
  /// HostAllowed accepts. Any other origin is a page of another site (403). Exposed for tests.
  static bool OriginAllowed(const std::string& origin, const ServerOptions& opt, int port);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadlab
