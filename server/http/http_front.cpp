// The connection layer in front of httplib (see http_front.hpp), its worker side: httplib's
// stream over a buffered request, keep-alive and pipelining, hand-overs to the reader thread
// (http_front_reader.cpp) and error answers. No Eigen in this translation unit (NOTES-deps:
// httplib.h includes <resolv.h>).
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

#include "http_front_conn.hpp"

namespace quadlab {

namespace {

using Clock = FrontClock;
using front::Parse;
using front::Verdict;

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

}  // namespace quadlab
