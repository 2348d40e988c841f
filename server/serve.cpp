// `quadlab serve`: argument parsing, signals, and the server's lifetime.
#include "serve.hpp"

#include <malloc.h>
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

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
      "  --max-batch-duration S   longest POST /api/simulate run in seconds (default 600)\n"
      "  --history S              seconds of samples kept per session (default 120)\n"
      "  --max-body BYTES         request body cap (default 262144)\n"
      "  --data DIR               data folder: DIR/quadlab.db holds the gain sets (default\n"
      "                           $XDG_DATA_HOME/quadlab, else ~/.local/share/quadlab)\n"
      "  --log                    access log on stderr\n"
      "Exit status: 0 after SIGINT/SIGTERM; 2 on bad arguments or an unusable data folder.\n");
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
  std::fflush(stdout);
  int sig = 0;
  sigwait(&set, &sig);
  std::printf("quadlab serve: %s, shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  std::fflush(stdout);
  server.Stop();
  return 0;
}

}  // namespace quadlab
