// The connection layer in front of httplib's request handling (issue 12, docs/security.md).
//
// httplib 0.11.4 gives each accepted connection a worker thread for its whole life: a client
// that trickles its request one byte per read timeout holds that worker without end
// (slowloris), idle keep-alive connections hold workers, there is no cap on the number of
// header lines, pipelined requests are lost with the per-request read buffer, a half-closed
// client is never answered (its write path checks for EOF), and "Connection: close" set by a
// handler is not honoured. FrontServer overrides httplib's (private, virtual)
// process_and_close_socket:
//
//  - one reader thread (epoll) owns every connection that has no complete request yet: it
//    buffers bytes, checks the request head (size, line count, folding, duplicate framing
//    headers) and enforces a deadline for the whole request (head and body);
//  - only a complete request (head + Content-Length body, all buffered) is handed to a worker,
//    which runs httplib's protected process_request on a stream over that buffer; the worker
//    then keeps pipelined requests, or gives the connection back to the reader;
//  - every open socket is known, so Shutdown() can end them all at once.
//
// Only http_server_impl.hpp includes this header (it includes httplib.h; no Eigen here).
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_set>
#include <vector>

namespace quadlab {

struct FrontLimits {
  std::size_t max_head_bytes{32 * 1024};  // request line + header lines; past it 431
  std::size_t max_header_lines{100};      // past it 431
  std::size_t max_body{256 * 1024};       // bigger bodies are not buffered (the handler: 413)
  int request_timeout_ms{10000};          // whole request, head and body; past it 408
  int keep_alive_timeout_ms{2000};        // idle time between requests on a connection
  int write_timeout_ms{2000};             // one blocked write; past it the connection drops
  std::size_t max_pending{1024};          // connections without a complete request
  std::size_t max_buffered{64u << 20};    // bytes held for incomplete requests, all together
  int linger_ms{1000};                    // after an error answer, unread input is discarded
};

class FrontServer : public httplib::Server {
 public:
  /// `error_body(status, code, message)` makes the JSON of an error answered by this layer.
  using ErrorBody = std::function<std::string(int, const std::string&, const std::string&)>;
  FrontServer(FrontLimits limits, ErrorBody error_body);
  ~FrontServer() override;

  /// The task queue httplib asks for (new_task_queue); the reader hands requests to it.
  httplib::TaskQueue* MakeQueue(std::size_t threads);
  /// Stops the reader (its connections are closed) and shuts every other open socket down, so
  /// that workers blocked on them return at once. Call before httplib's stop().
  void Shutdown();

  /// Open connections and those waiting for a complete request (tests, /api/health).
  std::size_t open_connections() const;
  std::size_t pending_connections() const;

  struct Conn;

 private:
  bool process_and_close_socket(socket_t sock) override;

  void ReaderLoop();
  void ToReader(std::unique_ptr<Conn> c);
  void Serve(std::unique_ptr<Conn> c);
  void Close(std::unique_ptr<Conn> c);
  void Reject(std::unique_ptr<Conn> c, int status, const std::string& code,
              const std::string& message);
  void Dispatch(std::unique_ptr<Conn> c);
  std::string ErrorAnswer(int status, const std::string& code, const std::string& message);

  const FrontLimits lim_;
  const ErrorBody error_body_;
  std::mutex queue_mu_;                 // guards queue_ (MakeQueue, Dispatch, its shutdown)
  httplib::TaskQueue* queue_{nullptr};  // the worker pool; null once the listen thread shut it
  std::atomic<bool> stopping_{false};

  mutable std::mutex mu_;  // guards open_, incoming_
  std::unordered_set<int> open_;
  std::vector<std::unique_ptr<Conn>> incoming_;
  std::atomic<std::size_t> pending_{0};

  int epoll_fd_{-1};
  int wake_fd_{-1};
  std::thread reader_;

  friend class FrontStream;
};

}  // namespace quadlab
