// `quadlab serve`: argument parsing, signals, and the server's lifetime.
#include "serve.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <malloc.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "auth.hpp"
#include "http_server.hpp"

namespace quadlab {

namespace {

void ServeUsage(std::FILE* f) {
  std::fprintf(
      f,
      "usage: quadlab serve [options]\n"
      "  --port N                 TCP port (default 8080; 0 = any free port)\n"
      "  --bind ADDR              address to bind (default 127.0.0.1, loopback only)\n"
      "  --web-root DIR           folder served at / (default: the source tree's web/)\n"
      "  --allow-host NAME        accept this Host header too (repeatable; DNS-rebinding guard)\n"
      "  --max-streams N          open SSE streams before 503 (default 128)\n"
      "  --threads N              HTTP worker threads (default max-streams + 32)\n"
      "  --max-sessions N         live sessions, default included (default 16)\n"
      "  --max-disturbances N     disturbances per session (default 64)\n"
      "  --max-batch-duration S   longest POST /api/simulate run in seconds (default 600); a run\n"
      "                           may cost S / 0.001 x 4 vehicle-steps (a smaller dt: shorter)\n"
      "  --history S              seconds of samples kept per session (default 120)\n"
      "  --max-body BYTES         request body cap (default 262144)\n"
      "  --data DIR               data folder: DIR/quadlab.db holds the gain sets (default\n"
      "                           $XDG_DATA_HOME/quadlab, else ~/.local/share/quadlab)\n"
      "  --log                    access log on stderr (never shows a token)\n"
      "Access control (docs/security.md): beyond loopback every /api request needs a token;\n"
      "on loopback only when one is given. Precedence: --token > --token-file > QUADLAB_TOKEN\n"
      "> the token kept in DATA/token (made at first use, mode 0600, so links survive a\n"
      "restart). Tokens: 16-256 characters of A-Z a-z 0-9 - . _ ~ + / =\n"
      "  --token TOKEN            the operator token (visible to other users in `ps`: prefer\n"
      "                           --token-file or QUADLAB_TOKEN on a shared machine)\n"
      "  --token-file FILE        read the operator token from FILE's first line\n"
      "  --viewer-token TOKEN     the read-only viewer token (also visible in `ps`; else\n"
      "                           QUADLAB_VIEWER_TOKEN, else kept in DATA/viewer-token)\n"
      "  --new-token              replace the kept tokens with new ones (old links stop working)\n"
      "  --cookie-secure          mark the token cookie Secure (behind an https proxy)\n"
      "The start-up lines print the operator and viewer links (http://HOST:PORT/?token=...).\n"
      "Exit status: 0 after SIGINT/SIGTERM; 2 on bad arguments, an unusable token or an\n"
      "unusable data folder.\n");
}

std::optional<long long> ParseInt(const std::string& s, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno != 0 || v < lo || v > hi) return std::nullopt;
  return v;
}

std::optional<double> ParseReal(const std::string& s, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !(v >= lo && v <= hi)) return std::nullopt;
  return v;
}

std::string DefaultWebRoot() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path src = fs::path(QUADLAB_SOURCE_DIR) / "web";
  if (fs::is_directory(src, ec)) return src.string();
  if (fs::is_directory("web", ec)) return "web";
  return {};
}

}  // namespace

ServeArgs ParseServeArgs(const std::vector<std::string>& args) {
  ServeArgs out;
  ServerOptions& opt = out.options;
  bool web_root_given = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      out.help = true;
      return out;
    }
    if (a == "--log") {
      opt.access_log = true;
      continue;
    }
    if (a == "--new-token") {
      out.new_token = true;
      continue;
    }
    if (a == "--cookie-secure") {
      opt.cookie_secure = true;
      continue;
    }
    if (i + 1 >= args.size()) {
      out.error = a + " needs a value";
      out.show_usage = true;
      return out;
    }
    const std::string v = args[++i];
    auto bad = [&] {
      out.error = "bad value '" + v + "' for " + a;
      return out;
    };
    if (a == "--port") {
      auto n = ParseInt(v, 0, 65535);
      if (!n) return bad();
      opt.port = static_cast<int>(*n);
    } else if (a == "--bind") {
      if (v.empty()) return bad();
      opt.bind = v;
    } else if (a == "--token" || a == "--viewer-token") {
      // The value is never echoed back (it is a secret).
      if (const std::string why = TokenProblem(v); !why.empty()) {
        out.error = a + ": " + why;
        return out;
      }
      (a == "--token" ? out.token : out.viewer_token) = v;
    } else if (a == "--token-file") {
      if (v.empty()) return bad();
      out.token_file = v;
    } else if (a == "--data") {
      if (v.empty()) return bad();
      opt.data_dir = v;
    } else if (a == "--web-root") {
      opt.web_root = v;
      web_root_given = true;
    } else if (a == "--allow-host") {
      if (v.empty()) return bad();
      opt.allowed_hosts.push_back(v);
    } else if (a == "--max-streams") {
      auto n = ParseInt(v, 1, 10000);
      if (!n) return bad();
      opt.max_streams = static_cast<std::size_t>(*n);
    } else if (a == "--threads") {
      auto n = ParseInt(v, 2, 20000);
      if (!n) return bad();
      opt.threads = static_cast<std::size_t>(*n);
    } else if (a == "--max-sessions") {
      auto n = ParseInt(v, 1, 1000);
      if (!n) return bad();
      opt.max_sessions = static_cast<std::size_t>(*n);
    } else if (a == "--max-disturbances") {
      auto n = ParseInt(v, 1, 10000);
      if (!n) return bad();
      opt.session.max_disturbances = static_cast<std::size_t>(*n);
    } else if (a == "--max-batch-duration") {
      auto d = ParseReal(v, 1, 86400);
      if (!d) return bad();
      opt.session.limits.max_batch_duration = *d;
      opt.session.limits.max_batch_samples =
          static_cast<std::size_t>(*d / 0.01) + 1;  // at the default sample period
      // The step budget of a single run: this duration with every controller at the default
      // dt (a smaller dt buys a shorter run).
      opt.session.limits.max_run_steps = *d / 0.001 * static_cast<double>(kAllControllers.size());
    } else if (a == "--history") {
      auto d = ParseReal(v, 1, 3600);
      if (!d) return bad();
      opt.session.history_seconds = *d;
    } else if (a == "--max-body") {
      auto n = ParseInt(v, 1024, 64ll * 1024 * 1024);
      if (!n) return bad();
      opt.max_body = static_cast<std::size_t>(*n);
    } else {
      out.error = "unknown option '" + a + "'";
      out.show_usage = true;
      return out;
    }
  }
  if (!web_root_given) opt.web_root = DefaultWebRoot();
  return out;
}

bool ResolveTokens(const ServeArgs& args, const char* env_token, const char* env_viewer,
                   ServerOptions* opt, std::string* error) {
  const bool given = !args.token.empty() || !args.token_file.empty() || env_token != nullptr;
  if (!given && !args.new_token && IsLoopbackBind(opt->bind)) {
    opt->token.clear();
    opt->viewer_token.clear();
    return true;
  }
  auto check = [&](const std::string& t, const std::string& what) {
    if (const std::string why = TokenProblem(t); !why.empty()) {
      *error = what + ": " + why;
      return false;
    }
    return true;
  };
  if (!args.token.empty()) {
    opt->token = args.token;
  } else if (!args.token_file.empty()) {
    opt->token = ReadTokenFile(args.token_file, error);
    if (opt->token.empty()) return false;
  } else if (env_token) {
    if (!check(env_token, "QUADLAB_TOKEN")) return false;
    opt->token = env_token;
  } else {
    opt->token = KeptToken(opt->data_dir, "token", args.new_token, error);
    if (opt->token.empty()) return false;
  }
  if (!args.viewer_token.empty()) {
    opt->viewer_token = args.viewer_token;
  } else if (env_viewer) {
    if (!check(env_viewer, "QUADLAB_VIEWER_TOKEN")) return false;
    opt->viewer_token = env_viewer;
  } else {
    opt->viewer_token = KeptToken(opt->data_dir, "viewer-token", args.new_token, error);
    if (opt->viewer_token.empty()) return false;
  }
  if (TokenEquals(opt->token, opt->viewer_token)) {
    *error = "the viewer token must differ from the operator token";
    return false;
  }
  return true;
}

std::string LinkHost(const ServerOptions& opt) {
  if (!opt.allowed_hosts.empty()) return opt.allowed_hosts.front();
  const std::string& b = opt.bind;
  if (b == "localhost" || b == "127.0.0.1") return "127.0.0.1";
  if (b != "0.0.0.0" && b != "::") return b.find(':') != std::string::npos ? "[" + b + "]" : b;
  // Every interface: a real address of this machine (IP literals pass the Host check then).
  std::string found;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) == 0) {
    for (ifaddrs* a = list; a && found.empty(); a = a->ifa_next) {
      if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
      const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
      if ((ntohl(in->sin_addr.s_addr) >> 24) == 127) continue;
      char buf[INET_ADDRSTRLEN];
      if (::inet_ntop(AF_INET, &in->sin_addr, buf, sizeof buf)) found = buf;
    }
    ::freeifaddrs(list);
  }
  return found.empty() ? "127.0.0.1" : found;
}

int ServeMain(const std::vector<std::string>& args) {
  // Memory (issue 12, docs/performance.md): glibc gives each of the 160+ worker threads an
  // arena of its own, and each kept the freed multi-MB answer buffers of the last requests it
  // served (RSS 13 -> 110 MiB over a 10-minute soak, still rising). Two arenas, and buffers of
  // 1 MiB and more mapped on their own (returned to the system when freed).
  mallopt(M_ARENA_MAX, 2);
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  const ServeArgs parsed = ParseServeArgs(args);
  if (parsed.help) {
    ServeUsage(stdout);
    return 0;
  }
  if (!parsed.error.empty()) {
    std::fprintf(stderr, "quadlab serve: %s\n", parsed.error.c_str());
    if (parsed.show_usage) ServeUsage(stderr);
    return 2;
  }
  ServerOptions opt = parsed.options;
  {
    std::string why;
    opt.data_dir = ResolveDataDir(opt.data_dir, &why);
    if (opt.data_dir.empty()) {
      std::fprintf(stderr, "quadlab serve: %s\n", why.c_str());
      return 2;
    }
  }
  {
    std::string why;
    if (!ResolveTokens(parsed, std::getenv("QUADLAB_TOKEN"), std::getenv("QUADLAB_VIEWER_TOKEN"),
                       &opt, &why)) {
      std::fprintf(stderr, "quadlab serve: %s\n", why.c_str());
      return 2;
    }
  }

  // Block SIGINT/SIGTERM in every thread (the workers inherit this mask) and wait for them here.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  // A file-size limit (ulimit -f) must fail the write (EFBIG: a clear storage error), not kill
  // the server.
  signal(SIGXFSZ, SIG_IGN);

  HttpServer server(opt);
  std::string error;
  if (!server.Start(&error)) {
    std::fprintf(stderr, "quadlab serve: %s\n", error.c_str());
    return 2;
  }
  const std::string host = (opt.bind == "0.0.0.0" || opt.bind == "::") ? "127.0.0.1" : opt.bind;
  std::printf("QuadLab %s serving http://%s:%d/  (web root: %s; data: %s; Ctrl-C to stop)\n",
              QUADLAB_VERSION,
              host.find(':') != std::string::npos ? ("[" + host + "]").c_str() : host.c_str(),
              server.port(), opt.web_root.empty() ? "placeholder page" : opt.web_root.c_str(),
              server.api().store()->path().c_str());
  // The only output that shows the tokens (docs/security.md): the links to open, as Jupyter
  // prints them.
  if (!opt.token.empty()) {
    const std::string base = "http://" + LinkHost(opt) + ":" + std::to_string(server.port());
    std::printf("  operator (may change everything): %s/?token=%s\n", base.c_str(),
                opt.token.c_str());
    std::printf("  viewer (watch and read only):     %s/?token=%s\n", base.c_str(),
                opt.viewer_token.c_str());
  } else {
    std::printf("  no token needed (loopback); --token or --bind beyond loopback turns it on\n");
  }
  std::fflush(stdout);
  int sig = 0;
  sigwait(&set, &sig);
  std::printf("quadlab serve: %s, shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  std::fflush(stdout);
  server.Stop();
  return 0;
}

}  // namespace quadlab
