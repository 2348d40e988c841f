// Raw-socket helpers for the hostile-input and fault tests (bad_input_test.cpp,
// faults_test.cpp): every request goes to 127.0.0.1 only, byte for byte as written, so that the
// tests can send what no well-behaved client would (foreign Host, chunked or oversized bodies,
// encoded paths) and can stall or drop connections on purpose.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace quadlab::testnet {

// Sanitizer builds run the same tests; loops that are cheap in Release are scaled down there
// (and timeouts widened), see each use. The ASan build does not instrument the test code
// (CMakeLists.txt), so it says so with QUADLAB_SANITIZED.
#if defined(QUADLAB_SANITIZED) || defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

#if defined(__SANITIZE_THREAD__)
constexpr bool kTsan = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
constexpr bool kTsan = true;
#else
constexpr bool kTsan = false;
#endif
#else
constexpr bool kTsan = false;
#endif

/// A connected TCP socket to 127.0.0.1:port (-1 on failure). `rcvbuf` > 0 sets SO_RCVBUF
/// before connecting (so that the advertised window is small from the start); `from` (a
/// 127.x.y.z address) binds the socket's own end to it, as a client on that address.
inline int Connect(int port, int rcvbuf = 0, const char* from = nullptr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  if (from) {
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &src.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0) {
      ::close(fd);
      return -1;
    }
  }
  if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline bool SendAll(int fd, const std::string& data) {
  std::size_t off = 0;
  while (off < data.size()) {
    const auto n = ::send(fd, data.data() + off, data.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

/// Reads until the peer closes, `stop(buffer)` is true, or `timeout_ms` pass.
template <class Stop>
std::string ReadUntil(int fd, int timeout_ms, Stop stop) {
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  char buf[8192];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
    const auto n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (stop(out)) break;
  }
  return out;
}

/// A parsed HTTP/1.1 answer (Content-Length bodies; chunked bodies are de-chunked).
struct RawResponse {
  int status{-1};
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  std::string raw;
};

inline std::string LowerAscii(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline RawResponse ParseResponse(const std::string& raw) {
  RawResponse r;
  r.raw = raw;
  const auto head_end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || head_end == std::string::npos) return r;
  r.status = std::atoi(raw.c_str() + 9);
  std::size_t pos = raw.find("\r\n") + 2;
  while (pos < head_end) {
    const auto eol = raw.find("\r\n", pos);
    const std::string line = raw.substr(pos, eol - pos);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string v = line.substr(colon + 1);
      while (!v.empty() && v.front() == ' ') v.erase(0, 1);
      r.headers[LowerAscii(line.substr(0, colon))] = v;
    }
    pos = eol + 2;
  }
  std::string body = raw.substr(head_end + 4);
  if (LowerAscii(r.headers["transfer-encoding"]) == "chunked") {
    std::string plain;
    std::size_t p = 0;
    while (p < body.size()) {
      const auto eol = body.find("\r\n", p);
      if (eol == std::string::npos) break;
      const std::size_t n = std::strtoul(body.substr(p, eol - p).c_str(), nullptr, 16);
      if (n == 0) break;
      plain += body.substr(eol + 2, n);
      p = eol + 2 + n + 2;
    }
    body = plain;
  }
  r.body = body;
  return r;
}

/// "Host: 127.0.0.1:port\r\n", the Host line of every request a test sends to `port`.
inline std::string HostHeader(int port) {
  return "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
}

/// A request to 127.0.0.1:port: the request line, Host, `headers` (whole "Name: value\r\n"
/// lines), Content-Type application/json and Content-Length when there is a body (or always, with
/// `always_length`), "Connection: close" if `close`, the blank line and the body.
inline std::string Request(int port, const std::string& method, const std::string& target,
                           const std::string& headers = {}, const std::string& body = {},
                           bool close = true, bool always_length = false) {
  std::string r = method + " " + target + " HTTP/1.1\r\n" + HostHeader(port) + headers;
  if (!body.empty() || always_length)
    r +=
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  return r + (close ? "Connection: close\r\n\r\n" : "\r\n") + body;
}

/// Sends `request` (complete bytes) on a fresh connection and reads the answer: until the
/// server closes, or the headers plus Content-Length bytes have arrived.
inline RawResponse Exchange(int port, const std::string& request, int timeout_ms = 5000) {
  const int fd = Connect(port);
  if (fd < 0) return {};
  (void)SendAll(fd, request);  // the server may answer and close before reading it all
  const std::string raw = ReadUntil(fd, timeout_ms, [](const std::string& b) {
    const auto head = b.find("\r\n\r\n");
    if (head == std::string::npos) return false;
    const std::string h = LowerAscii(b.substr(0, head));
    const auto cl = h.find("\r\ncontent-length:");
    if (cl == std::string::npos) return false;
    const std::size_t n = std::strtoul(h.c_str() + cl + 17, nullptr, 10);
    return b.size() >= head + 4 + n;
  });
  ::close(fd);
  return ParseResponse(raw);
}

/// /proc/self/task entries: the threads of this process.
inline int ThreadCount() {
  int n = 0;
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator("/proc/self/task", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++n;
  return n;
}

/// Resident set size in KiB (VmRSS of /proc/self/status).
inline long RssKiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

}  // namespace quadlab::testnet
