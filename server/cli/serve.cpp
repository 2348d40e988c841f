// `quadlab serve`: argument parsing (CLI11; every flag declared once in ServeFlags, the usage
// text generated from them), signals, and the server's lifetime.
#include "serve.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <malloc.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "auth.hpp"
#include "cli_usage.hpp"
#include "format.hpp"
#include "http_server.hpp"

namespace quadlab {

namespace {

constexpr const char* kServerGroup = "Server";
constexpr const char* kLimitsGroup = "Limits";
constexpr const char* kAccessGroup = "Access control (see below)";

/// Said after the options in `quadlab serve --help`.
constexpr const char* kServeFooter =
    R"(Access control (docs/security.md): beyond loopback every /api request needs a token;
on loopback only when one is given. Precedence: --token > --token-file > QUADLAB_TOKEN
> the token kept in DATA/token (made at first use, mode 0600, so links survive a
restart). Tokens: 16-256 characters of A-Z a-z 0-9 - . _ ~ + / =
The start-up lines print the operator and viewer links (http://HOST:PORT/?token=...).
Exit status: 0 after SIGINT/SIGTERM; 2 on bad arguments, an unusable token or an
unusable data folder.
)";

/// One flag of `quadlab serve`: everything the parser and the usage text know of it.
struct ServeFlag {
  std::string name;   // "--port"
  std::string meta;   // its value's metavariable; "" for a switch (no value)
  std::string help;   // the usage line (range and default included)
  const char* group;  // the usage text's heading
  bool repeatable;    // every occurrence applies (else each one overwrites the last)
  /// Sets the field from one value (a switch: ""); "" if applied, else what is wrong with it.
  std::function<std::string(const std::string& value, ServeArgs& out)> apply;
  bool secret{false};  // a token: a bad value is never echoed back
};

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

std::string FlagRange(double lo, double hi) {
  return "[" + FormatG(lo, 12) + ", " + FormatG(hi, 12) + "]";
}

ServeFlag SwitchFlag(std::string name, std::string help, const char* group,
                     std::function<void(ServeArgs&)> set) {
  return {std::move(name),
          "",
          std::move(help),
          group,
          false,
          [set = std::move(set)](const std::string&, ServeArgs& out) {
            set(out);
            return std::string();
          }};
}

/// A value that must not be empty.
ServeFlag TextFlag(std::string name, std::string meta, std::string help, const char* group,
                   std::function<void(ServeArgs&, const std::string&)> set,
                   bool repeatable = false) {
  return {std::move(name),
          std::move(meta),
          std::move(help),
          group,
          repeatable,
          [set = std::move(set)](const std::string& v, ServeArgs& out) {
            if (v.empty()) return std::string("must not be empty");
            set(out, v);
            return std::string();
          }};
}

/// A decimal integer in [lo, hi].
ServeFlag IntegerFlag(std::string name, std::string meta, std::string help, const char* group,
                      long long lo, long long hi, const std::string& def,
                      std::function<void(ServeArgs&, long long)> set) {
  const std::string range = FlagRange(static_cast<double>(lo), static_cast<double>(hi));
  return {std::move(name),
          std::move(meta),
          help + " (an integer in " + range + "; default " + def + ")",
          group,
          false,
          [=](const std::string& v, ServeArgs& out) {
            const auto n = ParseInt(v, lo, hi);
            if (!n) return "an integer in " + range;
            set(out, *n);
            return std::string();
          }};
}

/// A number in [lo, hi].
ServeFlag RealFlag(std::string name, std::string meta, std::string help, const char* group,
                   double lo, double hi, double def, std::function<void(ServeArgs&, double)> set) {
  const std::string range = FlagRange(lo, hi);
  return {std::move(name),
          std::move(meta),
          help + " (in " + range + "; default " + FormatG(def, 12) + ")",
          group,
          false,
          [=](const std::string& v, ServeArgs& out) {
            const auto d = ParseReal(v, lo, hi);
            if (!d) return "a number in " + range;
            set(out, *d);
            return std::string();
          }};
}

/// A token (issue 20): checked here, never echoed back (it is a secret).
ServeFlag TokenFlag(std::string name, std::string help,
                    std::function<void(ServeArgs&, const std::string&)> set) {
  return {std::move(name),
          "TOKEN",
          std::move(help),
          kAccessGroup,
          false,
          [set = std::move(set)](const std::string& v, ServeArgs& out) {
            if (std::string why = TokenProblem(v); !why.empty()) return why;
            set(out, v);
            return std::string();
          },
          true};
}

/// Every flag of `quadlab serve`, in the order of the usage text.
const std::vector<ServeFlag>& ServeFlags() {
  static const std::vector<ServeFlag> flags = [] {
    const ServerOptions def;
    const auto n = [](std::size_t v) { return std::to_string(v); };
    const double vehicles = static_cast<double>(kAllControllers.size());
    return std::vector<ServeFlag>{
        IntegerFlag("--port", "N", "TCP port; 0: any free port", kServerGroup, 0, 65535,
                    std::to_string(def.port),
                    [](ServeArgs& a, long long v) { a.options.port = static_cast<int>(v); }),
        TextFlag("--bind", "ADDR", "address to bind (default " + def.bind + ", loopback only)",
                 kServerGroup, [](ServeArgs& a, const std::string& v) { a.options.bind = v; }),
        {"--web-root", "DIR",
         "folder served at / (default: the source tree's web/; \"\": a placeholder page)",
         kServerGroup, false,
         [](const std::string& v, ServeArgs& a) {
           a.options.web_root = v;
           return std::string();
         }},
        TextFlag(
            "--allow-host", "NAME", "accept this Host header too (repeatable; DNS-rebinding guard)",
            kServerGroup,
            [](ServeArgs& a, const std::string& v) { a.options.allowed_hosts.push_back(v); }, true),
        TextFlag("--data", "DIR",
                 "data folder: DIR/quadlab.db holds the gain sets (default $XDG_DATA_HOME/quadlab, "
                 "else ~/.local/share/quadlab)",
                 kServerGroup, [](ServeArgs& a, const std::string& v) { a.options.data_dir = v; }),
        SwitchFlag("--log", "access log on stderr (never shows a token)", kServerGroup,
                   [](ServeArgs& a) { a.options.access_log = true; }),
        IntegerFlag(
            "--max-streams", "N", "open SSE streams before 503", kLimitsGroup, 1, 10000,
            n(def.max_streams),
            [](ServeArgs& a, long long v) { a.options.max_streams = static_cast<std::size_t>(v); }),
        IntegerFlag(
            "--threads", "N", "HTTP worker threads", kLimitsGroup, 2, 20000, "max-streams + 32",
            [](ServeArgs& a, long long v) { a.options.threads = static_cast<std::size_t>(v); }),
        IntegerFlag("--max-sessions", "N", "live sessions, default included", kLimitsGroup, 1, 1000,
                    n(def.max_sessions),
                    [](ServeArgs& a, long long v) {
                      a.options.max_sessions = static_cast<std::size_t>(v);
                    }),
        IntegerFlag("--max-disturbances", "N", "disturbances per session", kLimitsGroup, 1, 10000,
                    n(def.session.max_disturbances),
                    [](ServeArgs& a, long long v) {
                      a.options.session.max_disturbances = static_cast<std::size_t>(v);
                    }),
        RealFlag("--max-batch-duration", "S",
                 "longest POST /api/simulate run in seconds; a run may cost S / 0.001 x " +
                     FormatG(vehicles) + " vehicle-steps (a smaller dt: shorter)",
                 kLimitsGroup, 1, 86400, def.session.limits.max_batch_duration,
                 [vehicles](ServeArgs& a, double d) {
                   DecodeLimits& lim = a.options.session.limits;
                   lim.max_batch_duration = d;
                   lim.max_batch_samples =
                       static_cast<std::size_t>(d / 0.01) + 1;  // at the default sample period
                   // The step budget of a single run: this duration with every controller at the
                   // default dt (a smaller dt buys a shorter run).
                   lim.max_run_steps = d / 0.001 * vehicles;
                 }),
        RealFlag("--history", "S", "seconds of samples kept per session", kLimitsGroup, 1, 3600,
                 def.session.history_seconds,
                 [](ServeArgs& a, double d) { a.options.session.history_seconds = d; }),
        IntegerFlag(
            "--max-body", "BYTES", "request body cap", kLimitsGroup, 1024, 64ll * 1024 * 1024,
            n(def.max_body),
            [](ServeArgs& a, long long v) { a.options.max_body = static_cast<std::size_t>(v); }),
        TokenFlag("--token",
                  "the operator token (visible to other users in `ps`: prefer --token-file or "
                  "QUADLAB_TOKEN on a shared machine)",
                  [](ServeArgs& a, const std::string& v) { a.token = v; }),
        TextFlag("--token-file", "FILE", "read the operator token from FILE's first line",
                 kAccessGroup, [](ServeArgs& a, const std::string& v) { a.token_file = v; }),
        TokenFlag(
            "--viewer-token",
            "the read-only viewer token (also visible in `ps`; else QUADLAB_VIEWER_TOKEN, else "
            "kept in DATA/viewer-token)",
            [](ServeArgs& a, const std::string& v) { a.viewer_token = v; }),
        SwitchFlag("--new-token", "replace the kept tokens with new ones (old links stop working)",
                   kAccessGroup, [](ServeArgs& a) { a.new_token = true; }),
        SwitchFlag("--cookie-secure", "mark the token cookie Secure (behind an https proxy)",
                   kAccessGroup, [](ServeArgs& a) { a.options.cookie_secure = true; }),
    };
  }();
  return flags;
}

/// The CLI11 command: one option per ServeFlag; an option's raw values go to (*values)[i].
void DeclareServeFlags(CLI::App& app, std::vector<std::vector<std::string>>* values) {
  app.footer(kServeFooter);
  app.allow_extras();  // unknown arguments: named by ParseServeArgs
  const std::vector<ServeFlag>& flags = ServeFlags();
  values->assign(flags.size(), {});
  for (std::size_t i = 0; i < flags.size(); ++i) {
    const ServeFlag& f = flags[i];
    if (f.meta.empty()) {
      app.add_flag(f.name, f.help)->group(f.group)->disable_flag_override();
      continue;
    }
    std::vector<std::string>& dst = values->at(i);
    app.add_option(
           f.name,
           [&dst](const CLI::results_t& r) {
             dst = r;
             return true;
           },
           f.help)
        ->type_name(f.meta)
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->group(f.group);
  }
}

CLI::App ServeApp() {
  return CLI::App{
      "Runs the dashboard server (the web page and the HTTP API of docs/api.md) until "
      "SIGINT or SIGTERM.",
      "quadlab serve"};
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

std::string ServeUsage() {
  CLI::App app = ServeApp();
  std::vector<std::vector<std::string>> values;
  DeclareServeFlags(app, &values);
  return CliUsage(app);
}

ServeArgs ParseServeArgs(const std::vector<std::string>& args) {
  ServeArgs out;
  out.options.web_root = DefaultWebRoot();  // unless --web-root
  CLI::App app = ServeApp();
  std::vector<std::vector<std::string>> values;
  DeclareServeFlags(app, &values);
  std::vector<std::string> argv_rev(args.rbegin(), args.rend());  // CLI11 parses a reversed list
  try {
    app.parse(argv_rev);
  } catch (const CLI::CallForHelp&) {
    out.help = true;
    return out;
  } catch (const CLI::ParseError& e) {  // a missing value, a value given to a switch, ...
    // An option that takes a value takes the next argument whatever it is: only the last
    // argument can lack one.
    const auto& flags = ServeFlags();
    const auto last = std::find_if(flags.begin(), flags.end(), [&](const ServeFlag& f) {
      return !f.meta.empty() && !args.empty() && args.back() == f.name;
    });
    out.error = last != flags.end() ? last->name + " needs a value" : std::string(e.what());
    out.show_usage = true;
    return out;
  }
  if (const std::vector<std::string> rest = app.remaining(); !rest.empty()) {
    out.error = rest.front().rfind('-', 0) == 0 ? "unknown option '" + rest.front() + "'"
                                                : "unexpected argument '" + rest.front() + "'";
    out.show_usage = true;
    return out;
  }
  const std::vector<ServeFlag>& flags = ServeFlags();
  for (std::size_t i = 0; i < flags.size(); ++i) {
    const ServeFlag& f = flags[i];
    if (f.meta.empty()) {
      if (app.count(f.name) > 0) f.apply("", out);
      continue;
    }
    for (const std::string& v : values[i]) {
      if (const std::string why = f.apply(v, out); !why.empty()) {
        out.error =
            f.secret ? f.name + ": " + why : "bad value '" + v + "' for " + f.name + ": " + why;
        return out;
      }
    }
  }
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
    std::fputs(ServeUsage().c_str(), stdout);
    return 0;
  }
  if (!parsed.error.empty()) {
    std::fprintf(stderr, "quadlab serve: %s\n", parsed.error.c_str());
    if (parsed.show_usage) std::fputs(ServeUsage().c_str(), stderr);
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
