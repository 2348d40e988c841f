// The reader thread of FrontServer (http_front.hpp): one epoll loop owns every connection
// that has no complete request yet, buffers its bytes, checks its head as they come
// (http_front_parse.cpp), enforces the deadlines and the caps, and hands a complete request to
// a worker (Dispatch).
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "http_front_conn.hpp"

namespace quadlab {

namespace {
using Clock = FrontClock;
using front::Parse;
using front::Verdict;
}  // namespace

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
