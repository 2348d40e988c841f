// The connection layer in front of httplib (see http_front.hpp). No Eigen in this translation
// unit (NOTES-deps: httplib.h includes <resolv.h>).
#include "http_front.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_map>

namespace quadlab {

namespace {

using Clock = std::chrono::steady_clock;

// Set by the post-routing handler when the answer says "Connection: close" (a handler's
// refusal: 403, 411, 413, 415...); read by the worker loop of the same thread.
thread_local bool tls_close_after_answer = false;

const char* StatusText(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 414:
      return "URI Too Long";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

bool IsDigits(const std::string& s) {
  return !s.empty() && s.size() <= 19 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string LowerAscii(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

bool AddressOf(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  const int rc = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
                      : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (rc != 0) return false;
  char host[NI_MAXHOST];
  char serv[NI_MAXSERV];
  if (::getnameinfo(reinterpret_cast<sockaddr*>(&a), len, host, sizeof host, serv, sizeof serv,
                    NI_NUMERICHOST | NI_NUMERICSERV) != 0)
    return false;
  ip = host;
  port = std::atoi(serv);
  return true;
}

}  // namespace

struct FrontServer::Conn {
  enum class State { kIdle, kRequest, kLinger };
  int fd{-1};
  std::string buf;             // received, from the start of the current request
  std::size_t pos{0};          // worker: bytes of buf consumed by httplib
  std::size_t request_end{0};  // end of the current complete request in buf
  bool close_after{false};     // its body was not buffered (refused by size or framing)
  bool eof{false};             // the client shut its sending side down
  State state{State::kIdle};
  Clock::time_point deadline;
  std::size_t served{0};  // answers on this connection
  // Incremental parse of the request head (Parse()); reset per request.
  std::size_t scan{0};    // the next line starts here
  std::size_t search{0};  // the search for '\n' resumes here
  std::size_t head_len{0};
  std::size_t lines{0};
  bool request_line_seen{false};
  bool has_cl{false};
  bool te{false};
  std::string cl;
  std::size_t expect_at{std::string::npos};
  std::size_t expect_len{0};

  void ResetParse() {
    pos = request_end = scan = search = head_len = lines = 0;
    request_line_seen = has_cl = te = close_after = false;
    cl.clear();
    expect_at = std::string::npos;
    expect_len = 0;
  }
};

namespace {

struct Verdict {
  enum Kind { kIncomplete, kComplete, kError } kind{kIncomplete};
  int status{0};
  std::string code, message;
  bool send_continue{false};
};

Verdict Fail(int status, std::string code, std::string message) {
  Verdict v;
  v.kind = Verdict::kError;
  v.status = status;
  v.code = std::move(code);
  v.message = std::move(message);
  return v;
}

/// Checks the buffered request head and finds the end of the request. Incremental: each call
/// continues where the last stopped, so a head trickled byte by byte costs linear time.
Verdict Parse(FrontServer::Conn& c, const FrontLimits& lim) {
  using Conn = FrontServer::Conn;
  (void)sizeof(Conn);
  if (c.head_len == 0) {
    if (!c.request_line_seen && c.scan == 0) {
      // Empty lines before the request line are ignored (RFC 9112, 2.2).
      const auto start = c.buf.find_first_not_of("\r\n");
      c.buf.erase(0, start == std::string::npos ? c.buf.size() : start);
      c.search = 0;
      if (c.buf.empty()) return {};
    }
    for (;;) {
      const auto nl = c.buf.find('\n', std::max(c.search, c.scan));
      if (nl == std::string::npos) {
        c.search = c.buf.size();
        if (c.buf.size() > lim.max_head_bytes)
          return c.request_line_seen ? Fail(431, "header_too_large",
                                            "the request head exceeds " +
                                                std::to_string(lim.max_head_bytes) + " bytes")
                                     : Fail(414, "uri_too_long", "the request line is too long");
        return {};
      }
      std::size_t end = nl;  // line is [scan, end), then "\r\n"
      if (end == c.scan || c.buf[end - 1] != '\r') {
        c.buf.insert(end, 1, '\r');  // a bare LF ends a line too (RFC 9112, 2.2): normalised
      } else {
        --end;
      }
      const std::size_t next = end + 2;
      if (next > lim.max_head_bytes)
        return c.request_line_seen ? Fail(431, "header_too_large",
                                          "the request head exceeds " +
                                              std::to_string(lim.max_head_bytes) + " bytes")
                                   : Fail(414, "uri_too_long", "the request line is too long");
      const std::string line = c.buf.substr(c.scan, end - c.scan);
      const std::size_t line_at = c.scan;
      c.scan = c.search = next;
      if (line.empty()) {
        c.head_len = next;
        break;
      }
      if (!c.request_line_seen) {
        c.request_line_seen = true;
        continue;
      }
      if (++c.lines > lim.max_header_lines)
        return Fail(431, "header_too_large",
                    "more than " + std::to_string(lim.max_header_lines) + " header lines");
      if (line[0] == ' ' || line[0] == '\t')
        return Fail(400, "bad_request", "header line folding (obs-fold) is not accepted");
      const auto colon = line.find(':');
      if (colon == std::string::npos || colon == 0)
        return Fail(400, "bad_request", "a header line without a name");
      const std::string name = line.substr(0, colon);
      if (name.find_first_of(" \t") != std::string::npos)
        return Fail(400, "bad_request", "white space in a header name");
      const std::string key = LowerAscii(name);
      if (key == "content-length") {
        if (c.has_cl) return Fail(400, "bad_request", "Content-Length is given more than once");
        c.has_cl = true;
        c.cl = Trim(line.substr(colon + 1));
      } else if (key == "transfer-encoding") {
        c.te = true;
      } else if (key == "expect") {
        c.expect_at = line_at;
        c.expect_len = next - line_at;
      }
    }
  }
  // The head is complete: where does the request end?
  Verdict v;
  v.kind = Verdict::kComplete;
  std::size_t need = c.head_len;
  if (c.te) {
    // Chunked bodies are refused (411 by the handler) and never read: close after the answer.
    c.close_after = true;
  } else if (c.has_cl) {
    if (!IsDigits(c.cl) || std::strtoull(c.cl.c_str(), nullptr, 10) > lim.max_body)
      c.close_after = true;  // 400 / 413 from the handler, the body is not read
    else
      need += static_cast<std::size_t>(std::strtoull(c.cl.c_str(), nullptr, 10));
  }
  if (c.expect_at != std::string::npos) {
    // Expect is answered here: the whole body is buffered before httplib sees the request.
    c.buf.erase(c.expect_at, c.expect_len);
    c.head_len -= c.expect_len;
    need -= c.expect_len;
    c.scan -= c.expect_len;
    c.search = c.scan;
    v.send_continue = c.buf.size() < need && !c.close_after;
    c.expect_at = std::string::npos;
  }
  if (c.buf.size() < need) {
    v.kind = Verdict::kIncomplete;
    return v;
  }
  c.request_end = need;
  return v;
}

}  // namespace

// httplib's view of a connection: reads come from the buffered request, writes go to the
// socket with a per-write timeout and no EOF check (a half-closed client is still answered).
class FrontStream : public httplib::Stream {
 public:
  FrontStream(FrontServer& s, FrontServer::Conn& c) : s_(s), c_(c) {}

  bool is_readable() const override {
    if (c_.pos < c_.buf.size()) return true;
    pollfd p{c_.fd, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;
  }
  bool is_writable() const override {
    if (s_.stopping_) return false;
    pollfd p{c_.fd, POLLOUT, 0};
    const int n = ::poll(&p, 1, s_.lim_.write_timeout_ms);
    return n > 0 && !(p.revents & (POLLERR | POLLHUP | POLLNVAL));
  }
  ssize_t read(char* ptr, size_t size) override {
    if (c_.pos >= c_.buf.size()) {
      // More than the buffered request (only for requests whose body is not buffered): wait
      // for it until the request deadline.
      for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(c_.deadline - Clock::now())
                .count();
        if (left <= 0 || s_.stopping_) return -1;
        pollfd p{c_.fd, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200))) < 0 && errno != EINTR)
          return -1;
        char tmp[4096];
        const auto n = ::recv(c_.fd, tmp, sizeof tmp, MSG_DONTWAIT);
        if (n == 0) return 0;
        if (n < 0) {
          if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
          return -1;
        }
        c_.buf.append(tmp, static_cast<std::size_t>(n));
        break;
      }
    }
    const std::size_t n = std::min(size, c_.buf.size() - c_.pos);
    std::memcpy(ptr, c_.buf.data() + c_.pos, n);
    c_.pos += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (size == 0) return 0;
    for (;;) {
      if (s_.stopping_) return -1;
      const auto n = ::send(c_.fd, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) return n;
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        pollfd p{c_.fd, POLLOUT, 0};
        const int r = ::poll(&p, 1, s_.lim_.write_timeout_ms);
        if (r <= 0 || (p.revents & (POLLERR | POLLHUP | POLLNVAL))) return -1;
        continue;
      }
      return -1;
    }
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    AddressOf(c_.fd, true, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    AddressOf(c_.fd, false, ip, port);
  }
  socket_t socket() const override { return c_.fd; }

 private:
  FrontServer& s_;
  FrontServer::Conn& c_;
};

FrontServer::FrontServer(FrontLimits limits, ErrorBody error_body)
    : lim_(limits), error_body_(std::move(error_body)) {
  epoll_fd_ = ::epoll_create1(EPOLL_CLOEXEC);
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.ptr = nullptr;
  ::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, wake_fd_, &ev);
  set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.get_header_value("Connection") == "close") {
      tls_close_after_answer = true;
      res.headers.erase("Keep-Alive");
    }
  });
  reader_ = std::thread([this] { ReaderLoop(); });
}

FrontServer::~FrontServer() {
  Shutdown();
  if (epoll_fd_ >= 0) ::close(epoll_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

namespace {
// The worker pool as httplib's listen thread owns it: it calls shutdown() and deletes the
// queue when listen() returns. The reader thread enqueues from its own thread, and is joined
// by the thread that calls Shutdown(), not by the listen thread, so nothing TSan can see
// ordered the reader's last enqueue (a notify on the pool's condition variable) before the
// pool's destruction (reported in CI, 2026-12-19). shutdown() takes the front's queue mutex
// and clears its pointer first: every enqueue happens before it, none after.
class FrontQueue final : public httplib::TaskQueue {
 public:
  FrontQueue(std::size_t threads, std::mutex& m, httplib::TaskQueue*& slot)
      : pool_(threads), m_(m), slot_(slot) {}
  void enqueue(std::function<void()> fn) override { pool_.enqueue(std::move(fn)); }
  void shutdown() override {
    {
      std::lock_guard<std::mutex> lock(m_);
      slot_ = nullptr;
    }
    pool_.shutdown();
  }

 private:
  httplib::ThreadPool pool_;
  std::mutex& m_;
  httplib::TaskQueue*& slot_;
};
}  // namespace

httplib::TaskQueue* FrontServer::MakeQueue(std::size_t threads) {
  auto* q = new FrontQueue(threads, queue_mu_, queue_);
  std::lock_guard<std::mutex> lock(queue_mu_);
  queue_ = q;
  return q;
}

void FrontServer::Shutdown() {
  if (!stopping_.exchange(true)) {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
  if (reader_.joinable()) reader_.join();
  std::lock_guard<std::mutex> lock(mu_);
  for (const int fd : open_) ::shutdown(fd, SHUT_RDWR);  // workers blocked on them return
  incoming_.clear();  // (their sockets are closed by the reader's exit; none can be left)
}

std::size_t FrontServer::open_connections() const {
  std::lock_guard<std::mutex> lock(mu_);
  return open_.size();
}

std::size_t FrontServer::pending_connections() const { return pending_; }

std::string FrontServer::ErrorAnswer(int status, const std::string& code,
                                     const std::string& message) {
  const std::string body = error_body_(status, code, message);
  return "HTTP/1.1 " + std::to_string(status) + " " + StatusText(status) +
         "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n" + body;
}

bool FrontServer::process_and_close_socket(socket_t sock) {
  if (stopping_) {
    ::close(sock);
    return true;
  }
  const int flags = ::fcntl(sock, F_GETFL, 0);
  ::fcntl(sock, F_SETFL, flags | O_NONBLOCK);
  int yes = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  auto c = std::make_unique<Conn>();
  c->fd = sock;
  c->deadline = Clock::now() + std::chrono::milliseconds(lim_.request_timeout_ms);
  {
    std::lock_guard<std::mutex> lock(mu_);
    open_.insert(sock);
  }
  ToReader(std::move(c));
  return true;
}

void FrontServer::ToReader(std::unique_ptr<Conn> c) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stopping_) {
      incoming_.push_back(std::move(c));
    }
  }
  if (c) {  // stopping: not handed over
    Close(std::move(c));
    return;
  }
  const std::uint64_t one = 1;
  (void)!::write(wake_fd_, &one, sizeof one);
}

void FrontServer::Close(std::unique_ptr<Conn> c) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    open_.erase(c->fd);
  }
  ::close(c->fd);
}

void FrontServer::Reject(std::unique_ptr<Conn> c, int status, const std::string& code,
                         const std::string& message) {
  // Worker side: the answer, then the reader lingers (discarding input) before closing, so
  // that the client reads the answer instead of a reset.
  const std::string a = ErrorAnswer(status, code, message);
  (void)!::send(c->fd, a.data(), a.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(c->fd, SHUT_WR);
  c->state = Conn::State::kLinger;
  c->buf.clear();
  c->deadline = Clock::now() + std::chrono::milliseconds(lim_.linger_ms);
  if (c->eof) {
    Close(std::move(c));
    return;
  }
  ToReader(std::move(c));
}

void FrontServer::Dispatch(std::unique_ptr<Conn> c) {
  std::unique_lock<std::mutex> lock(queue_mu_);
  if (!queue_) {  // the listen thread has shut the pool down
    lock.unlock();
    Close(std::move(c));
    return;
  }
  Conn* raw = c.release();
  queue_->enqueue([this, raw] { Serve(std::unique_ptr<Conn>(raw)); });
}

void FrontServer::Serve(std::unique_ptr<Conn> c) {
  for (;;) {
    if (stopping_) {
      Close(std::move(c));
      return;
    }
    FrontStream strm(*this, *c);
    bool connection_closed = false;
    const bool last = c->close_after || stopping_ || c->served + 1 >= keep_alive_max_count_;
    tls_close_after_answer = false;
    const bool ok = process_request(strm, last, connection_closed, nullptr);
    ++c->served;
    const bool close_after = c->close_after;
    c->buf.erase(0, std::max(c->pos, c->request_end));
    c->ResetParse();
    if (!ok || connection_closed || last || tls_close_after_answer || stopping_) {
      if (ok && !stopping_ && !c->eof && (close_after || !c->buf.empty())) {
        // Unread input (a refused body, more pipelined requests): linger, so that the
        // client reads the answer rather than a reset.
        ::shutdown(c->fd, SHUT_WR);
        c->state = Conn::State::kLinger;
        c->buf.clear();
        c->deadline = Clock::now() + std::chrono::milliseconds(lim_.linger_ms);
        ToReader(std::move(c));
      } else {
        Close(std::move(c));
      }
      return;
    }
    if (c->buf.empty()) {
      if (c->eof) {
        Close(std::move(c));
        return;
      }
      c->state = Conn::State::kIdle;
      c->deadline = Clock::now() + std::chrono::milliseconds(lim_.keep_alive_timeout_ms);
      ToReader(std::move(c));
      return;
    }
    // Pipelined: the next request is (partly) here already.
    c->state = Conn::State::kRequest;
    c->deadline = Clock::now() + std::chrono::milliseconds(lim_.request_timeout_ms);
    Verdict v = Parse(*c, lim_);
    if (v.kind == Verdict::kError) {
      Reject(std::move(c), v.status, v.code, v.message);
      return;
    }
    if (v.send_continue) {
      static const char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
      (void)!::send(c->fd, kContinue, sizeof kContinue - 1, MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    if (v.kind == Verdict::kIncomplete) {
      if (c->eof) {
        Close(std::move(c));
        return;
      }
      ToReader(std::move(c));
      return;
    }
  }
}

void FrontServer::ReaderLoop() {
  std::unordered_map<Conn*, std::unique_ptr<Conn>> conns;
  std::size_t buffered = 0;
  auto drop = [&](Conn* c) -> std::unique_ptr<Conn> {
    ::epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, c->fd, nullptr);
    auto it = conns.find(c);
    std::unique_ptr<Conn> owned = std::move(it->second);
    conns.erase(it);
    buffered -= owned->buf.size();
    pending_ = conns.size();
    return owned;
  };
  // An error answer from the reader: sent, then input is discarded until EOF or linger_ms.
  auto reject = [&](Conn* c, int status, const std::string& code, const std::string& message) {
    const std::string a = ErrorAnswer(status, code, message);
    (void)!::send(c->fd, a.data(), a.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    ::shutdown(c->fd, SHUT_WR);
    buffered -= c->buf.size();
    c->buf.clear();
    c->buf.shrink_to_fit();
    c->state = Conn::State::kLinger;
    c->deadline = Clock::now() + std::chrono::milliseconds(lim_.linger_ms);
    if (c->eof) Close(drop(c));
  };
  // After new bytes (or a hand-over): dispatch a complete request, answer an error, or wait.
  auto progress = [&](Conn* c) {
    if (c->state == Conn::State::kLinger) {
      if (c->eof) Close(drop(c));
      return;
    }
    if (c->buf.empty()) {
      if (c->eof) Close(drop(c));
      return;
    }
    if (c->state == Conn::State::kIdle) {
      c->state = Conn::State::kRequest;
      c->deadline = Clock::now() + std::chrono::milliseconds(lim_.request_timeout_ms);
    }
    const std::size_t before = c->buf.size();
    Verdict v = Parse(*c, lim_);
    buffered = buffered + c->buf.size() - before;  // Parse may normalise line ends
    if (v.send_continue) {
      static const char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
      (void)!::send(c->fd, kContinue, sizeof kContinue - 1, MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    if (v.kind == Verdict::kError) {
      reject(c, v.status, v.code, v.message);
    } else if (v.kind == Verdict::kComplete) {
      Dispatch(drop(c));
    } else if (c->eof) {
      Close(drop(c));  // gave up in the middle of a request
    }
  };

  std::vector<epoll_event> events(256);
  auto last_scan = Clock::now();
  while (!stopping_) {
    const int n = ::epoll_wait(epoll_fd_, events.data(), static_cast<int>(events.size()), 100);
    for (int i = 0; i < n && !stopping_; ++i) {
      if (events[i].data.ptr == nullptr) {
        std::uint64_t v;
        while (::read(wake_fd_, &v, sizeof v) > 0) {
        }
        std::vector<std::unique_ptr<Conn>> in;
        {
          std::lock_guard<std::mutex> lock(mu_);
          in.swap(incoming_);
        }
        for (auto& up : in) {
          Conn* c = up.get();
          if (conns.size() >= lim_.max_pending) {
            // Too many connections without a complete request: the oldest one goes.
            auto oldest = std::min_element(conns.begin(), conns.end(), [](auto& a, auto& b) {
              return a.second->deadline < b.second->deadline;
            });
            if (oldest != conns.end()) {
              Conn* o = oldest->first;
              if (o->state == Conn::State::kRequest)
                reject(o, 503, "limit_reached", "too many open connections");
              if (conns.count(o)) Close(drop(o));
            }
          }
          buffered += c->buf.size();
          conns.emplace(c, std::move(up));
          pending_ = conns.size();
          epoll_event ev{};
          ev.events = EPOLLIN | EPOLLRDHUP;
          ev.data.ptr = c;
          ::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, c->fd, &ev);
          progress(c);
        }
        continue;
      }
      Conn* c = static_cast<Conn*>(events[i].data.ptr);
      if (!conns.count(c)) continue;
      char tmp[16384];
      // At most 1 MiB per event and connection (epoll is level-triggered: the rest comes at
      // the next round), so that one flooding client cannot hold the reader.
      for (int round = 0; round < 64; ++round) {
        const auto r = ::recv(c->fd, tmp, sizeof tmp, MSG_DONTWAIT);
        if (r > 0) {
          if (c->state == Conn::State::kLinger) continue;  // discarded
          if (buffered + static_cast<std::size_t>(r) > lim_.max_buffered) {
            reject(c, 503, "limit_reached", "the server holds too many incomplete requests");
            break;
          }
          c->buf.append(tmp, static_cast<std::size_t>(r));
          buffered += static_cast<std::size_t>(r);
          // Parse as the bytes come (incrementally), so that a flood is cut off at the cap
          // rather than read whole, and a complete request leaves at once.
          progress(c);
          if (!conns.count(c)) {
            c = nullptr;
            break;
          }
          if (c->state == Conn::State::kLinger) break;
          continue;
        }
        if (r == 0) {
          c->eof = true;
          break;
        }
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
          Close(drop(c));
          c = nullptr;
        }
        break;
      }
      if (c && conns.count(c)) progress(c);
    }
    const auto now = Clock::now();
    if (now - last_scan >= std::chrono::milliseconds(100)) {
      last_scan = now;
      std::vector<Conn*> expired;
      for (auto& [p, up] : conns)
        if (now >= up->deadline) expired.push_back(p);
      for (Conn* c : expired) {
        if (!conns.count(c)) continue;
        if (c->state == Conn::State::kRequest)
          reject(c, 408, "timeout",
                 "the request was not complete within " +
                     std::to_string(lim_.request_timeout_ms / 1000) + " s");
        else
          Close(drop(c));
      }
    }
  }
  for (auto& [p, up] : conns) {
    ::epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, up->fd, nullptr);
    Close(std::move(up));
  }
  conns.clear();
  pending_ = 0;
  std::vector<std::unique_ptr<Conn>> in;
  {
    std::lock_guard<std::mutex> lock(mu_);
    in.swap(incoming_);
  }
  for (auto& up : in) Close(std::move(up));
}

}  // namespace quadlab
