// The private side of FrontServer (http_front.hpp): a connection as the reader thread and the
// workers hand it over, and the incremental check of its request head. http_front.cpp is the
// worker side (httplib's stream over a buffered request, keep-alive, pipelining, hand-overs),
// http_front_reader.cpp the reader thread (epoll, deadlines, caps), http_front_parse.cpp the
// parse of the request head.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

#include "http_front.hpp"

namespace quadlab {

using FrontClock = std::chrono::steady_clock;

struct FrontServer::Conn {
  enum class State { kIdle, kRequest, kLinger };
  int fd{-1};
  std::string buf;             // received, from the start of the current request
  std::size_t pos{0};          // worker: bytes of buf consumed by httplib
  std::size_t request_end{0};  // end of the current complete request in buf
  bool close_after{false};     // its body was not buffered (refused by size or framing)
  bool eof{false};             // the client shut its sending side down
  State state{State::kIdle};
  FrontClock::time_point deadline;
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

namespace front {

/// What Parse found: a request still incomplete, complete (request_end set), or refused.
struct Verdict {
  enum Kind { kIncomplete, kComplete, kError } kind{kIncomplete};
  int status{0};
  std::string code, message;
  bool send_continue{false};
};

/// Checks the buffered request head and finds the end of the request. Incremental: each call
/// continues where the last stopped, so a head trickled byte by byte costs linear time.
Verdict Parse(FrontServer::Conn& c, const FrontLimits& lim);

}  // namespace front

}  // namespace quadlab
