// The incremental check of a request head (http_front_conn.hpp): size, line count, folding,
// duplicate framing headers, Expect; and where the request (head and body) ends.
#include <algorithm>
#include <cstdlib>

#include "http_front_conn.hpp"

namespace quadlab::front {

namespace {

Verdict Fail(int status, std::string code, std::string message) {
  Verdict v;
  v.kind = Verdict::kError;
  v.status = status;
  v.code = std::move(code);
  v.message = std::move(message);
  return v;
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

}  // namespace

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

}  // namespace quadlab::front
