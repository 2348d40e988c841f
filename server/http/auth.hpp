// Access control (issue 20, docs/security.md): the operator and viewer tokens, the role each
// route needs, the constant-time compare, the per-port cookie, the failed-attempt limiter and
// the token file kept in the data folder. No sockets here: http_server.cpp applies the checks.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace quadlab {

/// Who a request is. Ordered: a route that needs kViewer accepts kOperator too.
enum class Role { kNone = 0, kViewer = 1, kOperator = 2 };
std::string_view RoleName(Role r);  // "none" | "viewer" | "operator"

/// The role a route needs, by its operationId: the one table of issue 20. Open routes
/// (kNone) answer without a token; kViewer routes read; everything else (every route that
/// changes something, and any route not listed) needs the operator.
Role RequiredRole(std::string_view operation_id);

/// Equal over all bytes of both strings in time that depends only on their lengths (never on
/// where they first differ).
bool TokenEquals(std::string_view a, std::string_view b);
/// TokenEquals, also telling how many byte positions it visited (always the longer length:
/// tests/server/auth_test.cpp).
bool TokenEqualsCounted(std::string_view a, std::string_view b, std::size_t* visited);

/// A new token: 24 bytes from the OS (getrandom, else /dev/urandom) as 48 hex digits. Throws
/// std::runtime_error if the OS gives no randomness.
std::string NewToken();

constexpr std::size_t kMinTokenLength = 16;
constexpr std::size_t kMaxTokenLength = 256;
/// "" if `t` can be a token (16-256 characters of A-Z a-z 0-9 - . _ ~ + / =, which fit in a
/// Bearer header, a cookie and a URL query unescaped); else why not.
std::string TokenProblem(std::string_view t);

/// True if `bind` is a loopback address (127.0.0.0/8, ::1, localhost).
bool IsLoopbackBind(const std::string& bind);

/// The cookie that carries the token: named per port, since browsers share cookies between
/// the ports of one host.
std::string TokenCookieName(int port);
/// The value of cookie `name` in a Cookie header ("" if absent).
std::string CookieValue(const std::string& cookie_header, const std::string& name);

/// Reads a token file (first line, surrounding blanks removed); "" and *error on failure.
std::string ReadTokenFile(const std::string& path, std::string* error);
/// The token kept in `dir`/`name` (mode 0600): read it, or make and store one when it is
/// absent or `renew`. "" and *error on failure (unreadable, bad content, cannot write).
std::string KeptToken(const std::string& dir, const std::string& name, bool renew,
                      std::string* error);

/// Failed token attempts per client address: after `limit` different wrong tokens within
/// `window`, the address gets 429 until the oldest of them is `window` old. A wrong token that
/// repeats one already counted (a page with a stale cookie firing its first requests) does not
/// count again. Thread-safe; at most `max_clients` addresses are tracked (oldest dropped).
class FailureLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  FailureLimiter(std::size_t limit, std::chrono::milliseconds window,
                 std::size_t max_clients = 4096);
  /// Seconds the client must wait (>= 1), or 0 if it may try.
  int RetryAfter(const std::string& client, Clock::time_point now = Clock::now());
  /// Records a failed attempt with token `presented`.
  void Fail(const std::string& client, std::string_view presented,
            Clock::time_point now = Clock::now());

 private:
  struct Entry {
    std::deque<std::pair<Clock::time_point, std::uint64_t>> fails;  // time, hash of the token
    Clock::time_point last;
  };
  void Prune(Entry& e, Clock::time_point now) const;
  std::size_t limit_;
  std::chrono::milliseconds window_;
  std::size_t max_clients_;
  std::mutex m_;
  std::map<std::string, Entry> clients_;
};

}  // namespace quadlab
