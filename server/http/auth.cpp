#include "auth.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>

namespace quadlab {

std::string_view RoleName(Role r) {
  switch (r) {
    case Role::kOperator:
      return "operator";
    case Role::kViewer:
      return "viewer";
    default:
      return "none";
  }
}

Role RequiredRole(std::string_view op) {
  // The one table: every route's role by operationId. Not listed: operator.
  struct Entry {
    std::string_view op;
    Role role;
  };
  static constexpr Entry kTable[] = {
      // Open: the page shell and a liveness probe that reveals nothing without a token.
      {"dashboard", Role::kNone},
      {"health", Role::kNone},
      // Read: a viewer watches sessions, plots and metrics and reads the API.
      {"whoami", Role::kViewer},
      {"openapi", Role::kViewer},
      {"listScenarios", Role::kViewer},
      {"listControllers", Role::kViewer},
      {"paramTable", Role::kViewer},
      {"listSessions", Role::kViewer},
      {"getSession", Role::kViewer},
      {"getParams", Role::kViewer},
      {"getBandwidths", Role::kViewer},
      {"paramHistory", Role::kViewer},
      {"listDisturbances", Role::kViewer},
      {"history", Role::kViewer},
      {"events", Role::kViewer},
      {"listGainSets", Role::kViewer},
      {"getGainSet", Role::kViewer},
      // POST but changes nothing: the linear analysis of a live session or a scenario.
      {"analyze", Role::kViewer},
      // Operator (listed for the reader; the default): createSession, deleteSession,
      // patchParams, tuneByBandwidth, setReference, addDisturbance, clearDisturbances, deleteDisturbance,
      // control, simulate (batch runs), compare (two batch runs), putGainSet, deleteGainSet,
      // applyGainSet.
  };
  for (const auto& e : kTable)
    if (e.op == op) return e.role;
  return Role::kOperator;
}

bool TokenEquals(std::string_view a, std::string_view b) {
  return TokenEqualsCounted(a, b, nullptr);
}

bool TokenEqualsCounted(std::string_view a, std::string_view b, std::size_t* visited) {
  // Every byte of the longer string is visited whatever the contents; a length difference
  // is folded into the same accumulator (no early return).
  const std::size_t n = std::max(a.size(), b.size());
  volatile unsigned char diff = a.size() == b.size() ? 0 : 1;
  std::size_t i = 0;
  for (; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  if (visited) *visited = i;
  return diff == 0;
}

std::string NewToken() {
  unsigned char buf[24];
  std::size_t got = 0;
  while (got < sizeof buf) {
    const ssize_t n = ::getrandom(buf + got, sizeof buf - got, 0);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  if (got < sizeof buf) {  // no getrandom (old kernel): /dev/urandom
    std::ifstream f("/dev/urandom", std::ios::binary);
    f.read(reinterpret_cast<char*>(buf), sizeof buf);
    if (f.gcount() != static_cast<std::streamsize>(sizeof buf))
      throw std::runtime_error("no random bytes from the OS (getrandom, /dev/urandom)");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : buf) {
    out += kHex[c >> 4];
    out += kHex[c & 15];
  }
  return out;
}

std::string TokenProblem(std::string_view t) {
  if (t.empty()) return "the token is empty";
  if (t.size() < kMinTokenLength)
    return "the token is " + std::to_string(t.size()) + " characters; at least " +
           std::to_string(kMinTokenLength) + " are needed";
  if (t.size() > kMaxTokenLength)
    return "the token is longer than " + std::to_string(kMaxTokenLength) + " characters";
  for (char c : t)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
          c == '.' || c == '_' || c == '~' || c == '+' || c == '/' || c == '='))
      return "the token may hold only A-Z a-z 0-9 - . _ ~ + / =";
  return {};
}

bool IsLoopbackBind(const std::string& bind) {
  std::string b = bind;
  for (auto& c : b) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (b == "localhost" || b == "::1" || b == "[::1]") return true;
  if (b.rfind("127.", 0) != 0) return false;
  return std::all_of(b.begin(), b.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; });
}

std::string TokenCookieName(int port) { return "quadlab-token-" + std::to_string(port); }

std::string CookieValue(const std::string& header, const std::string& name) {
  std::size_t pos = 0;
  while (pos < header.size()) {
    const std::size_t end = std::min(header.find(';', pos), header.size());
    std::string_view item(header.data() + pos, end - pos);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    const auto eq = item.find('=');
    if (eq != std::string_view::npos && item.substr(0, eq) == name) {
      std::string_view v = item.substr(eq + 1);
      if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
      return std::string(v);
    }
    pos = end + 1;
  }
  return {};
}

std::string ReadTokenFile(const std::string& path, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    *error = "cannot read token file '" + path + "': " + std::strerror(errno);
    return {};
  }
  std::string line;
  std::getline(f, line);
  const auto b = line.find_first_not_of(" \t\r\n");
  const auto e = line.find_last_not_of(" \t\r\n");
  line = b == std::string::npos ? std::string() : line.substr(b, e - b + 1);
  if (const std::string why = TokenProblem(line); !why.empty()) {
    *error = "token file '" + path + "': " + why;
    return {};
  }
  return line;
}

std::string KeptToken(const std::string& dir, const std::string& name, bool renew,
                      std::string* error) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  if (!renew) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) return ReadTokenFile(path, error);
  }
  {
    // The data folder may not exist yet (the store makes it later): make it, private.
    std::error_code ec;
    if (std::filesystem::create_directories(dir, ec))
      std::filesystem::permissions(dir, std::filesystem::perms::owner_all, ec);
  }
  const std::string token = NewToken();
  // Written beside and renamed over: a crash leaves the old token or the new, never half.
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    *error = "cannot write token file '" + tmp + "': " + std::strerror(errno);
    return {};
  }
  ::fchmod(fd, 0600);  // also when the file was there with a wider mode
  const std::string line = token + "\n";
  const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size()) &&
                  ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok || ::rename(tmp.c_str(), path.c_str()) != 0) {
    *error = "cannot write token file '" + path + "': " + std::strerror(ok ? errno : err);
    ::unlink(tmp.c_str());
    return {};
  }
  return token;
}

FailureLimiter::FailureLimiter(std::size_t limit, std::chrono::milliseconds window,
                               std::size_t max_clients)
    : limit_(std::max<std::size_t>(1, limit)), window_(window), max_clients_(max_clients) {}

void FailureLimiter::Prune(Entry& e, Clock::time_point now) const {
  while (!e.fails.empty() && now - e.fails.front().first >= window_) e.fails.pop_front();
}

int FailureLimiter::RetryAfter(const std::string& client, Clock::time_point now) {
  std::lock_guard lk(m_);
  auto it = clients_.find(client);
  if (it == clients_.end()) return 0;
  Prune(it->second, now);
  if (it->second.fails.size() < limit_) return 0;
  const auto left = it->second.fails.front().first + window_ - now;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(left).count();
  return static_cast<int>(std::max<long long>(1, (ms + 999) / 1000));
}

void FailureLimiter::Fail(const std::string& client, std::string_view presented,
                          Clock::time_point now) {
  const std::uint64_t h = std::hash<std::string_view>{}(presented);
  std::lock_guard lk(m_);
  if (clients_.size() >= max_clients_ && !clients_.count(client)) {
    // Full: forget the client idle the longest.
    auto oldest = clients_.begin();
    for (auto it = clients_.begin(); it != clients_.end(); ++it)
      if (it->second.last < oldest->second.last) oldest = it;
    clients_.erase(oldest);
  }
  Entry& e = clients_[client];
  e.last = now;
  Prune(e, now);
  for (const auto& f : e.fails)
    if (f.second == h) return;  // the same wrong token again: counted once
  e.fails.emplace_back(now, h);
  while (e.fails.size() > limit_) e.fails.pop_front();
}

}  // namespace quadlab
