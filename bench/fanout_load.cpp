// Live fan-out load tool (issue 6, targets 3-5): starts `quadlab serve` on a loopback port,
// attaches SSE clients to the `default` session and measures, per configuration:
//   - frames/s of every client (min, median), real-time factor (mean of the frames' rtf, and
//     simulated time / wall time seen by the clients), server CPU (/proc/<pid>/stat utime +
//     stime over the window, % of one core) and RSS, in a quiet window;
//   - then, with the clients still attached, REST latency (GET snapshot + PATCH params on a
//     scratch session, p50/p99) and command latency (PATCH params -> `event: params` and the
//     next frame; POST reference -> first frame with the new reference; POST disturbance ->
//     first frame that lists it), p50/p99.
//   fanout_load --quadlab build/quadlab [--clients 1,100] [--window 10] [--probes 100]
//   fanout_load --quadlab build/quadlab --grow   (the "How cost grows" table)
// Loopback only; every loop is bounded; the server it started is stopped at the end.
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double Now() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }
void Sleep(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

/// The number after `"key":` (first occurrence at or after `from`), or NaN.
double Field(const std::string& s, const char* key, std::size_t from = 0) {
  const std::string k = std::string("\"") + key + "\":";
  const auto p = s.find(k, from);
  if (p == std::string::npos) return std::nan("");
  return std::strtod(s.c_str() + p + k.size(), nullptr);
}

// ---------------------------------------------------------------------------------------------
// The server under test

struct Server {
  pid_t pid{-1};
  int port{0};
  std::string data_dir;
  bool Start(const std::string& bin, int port_, const std::vector<std::string>& extra) {
    port = port_;
    // A private data folder: a load run never writes to the user's gain sets.
    char tmpl[] = "/tmp/quadlab-fanout-XXXXXX";
    if (!mkdtemp(tmpl)) return false;
    data_dir = tmpl;
    pid = fork();
    if (pid == 0) {
      std::vector<std::string> args = {bin,      "serve", "--port", std::to_string(port),
                                       "--data", data_dir};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      std::freopen("/dev/null", "w", stderr);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    for (int i = 0; i < 100; ++i) {  // up to 5 s for the listener
      httplib::Client c("127.0.0.1", port);
      if (auto r = c.Get("/api/health"); r && r->status == 200) return true;
      Sleep(0.05);
    }
    return false;
  }
  void Stop() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
      pid = -1;
    }
    if (!data_dir.empty()) std::filesystem::remove_all(data_dir);
    data_dir.clear();
  }
  double CpuSeconds() const {  // utime + stime
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string s((std::istreambuf_iterator<char>(f)), {});
    const auto rp = s.rfind(')');
    std::istringstream in(s.substr(rp + 2));
    std::string tok;
    double ut = 0, st = 0;
    for (int i = 3; i <= 15 && in >> tok; ++i) {
      if (i == 14) ut = std::stod(tok);
      if (i == 15) st = std::stod(tok);
    }
    return (ut + st) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  double RssMb() const {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
      if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
    return 0;
  }
};

// ---------------------------------------------------------------------------------------------
// SSE clients

struct ClientStats {
  std::atomic<long> frames{0};
  std::atomic<double> last_t{0};
  std::mutex m;
  double rtf_sum{0};
  long rtf_n{0};
};

/// Reads the stream until `stop`; calls `on_event(event, data, recv_time)` for every message.
template <class F>
void ReadStream(int port, const std::string& session, const std::atomic<bool>& stop, F on_event) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(5, 0);
  std::string buf;
  cli.Get(("/api/sessions/" + session + "/events").c_str(), [&](const char* d, std::size_t n) {
    buf.append(d, n);
    std::size_t end;
    while ((end = buf.find("\n\n")) != std::string::npos) {
      const double at = Now();
      std::string block = buf.substr(0, end);
      buf.erase(0, end + 2);
      if (block.rfind("event: ", 0) != 0) continue;
      const auto nl = block.find('\n');
      const std::string event = block.substr(7, nl - 7);
      const auto dp = block.find("data: ");
      if (dp != std::string::npos) on_event(event, block.substr(dp + 6), at);
    }
    return !stop.load();
  });
}

struct Fleet {
  std::vector<std::unique_ptr<ClientStats>> stats;
  std::vector<std::thread> threads;
  std::atomic<bool> stop{false};
  void Start(int port, const std::string& session, int n) {
    for (int i = 0; i < n; ++i) stats.push_back(std::make_unique<ClientStats>());
    for (int i = 0; i < n; ++i) {
      ClientStats* s = stats[static_cast<std::size_t>(i)].get();
      threads.emplace_back([this, port, session, s] {
        ReadStream(port, session, stop,
                   [s](const std::string& ev, const std::string& data, double) {
                     if (ev != "frame") return;
                     const double t = Field(data, "t"), rtf = Field(data, "rtf");
                     s->last_t = t;
                     {
                       std::lock_guard lk(s->m);
                       s->rtf_sum += rtf;
                       ++s->rtf_n;
                     }
                     ++s->frames;
                   });
      });
    }
  }
  void Stop() {
    stop = true;
    for (auto& t : threads) t.join();
    threads.clear();
  }
};

struct WindowResult {
  double fps_min{0}, fps_median{0}, rtf_frames{0}, rtf_clock{0}, cpu_pct{0}, rss_mb{0};
};

WindowResult MeasureWindow(Server& srv, Fleet& fleet, double seconds) {
  const std::size_t n = fleet.stats.size();
  std::vector<long> f0(n);
  std::vector<double> t0(n);
  for (std::size_t i = 0; i < n; ++i) {
    f0[i] = fleet.stats[i]->frames;
    t0[i] = fleet.stats[i]->last_t;
    std::lock_guard lk(fleet.stats[i]->m);
    fleet.stats[i]->rtf_sum = 0;
    fleet.stats[i]->rtf_n = 0;
  }
  const double w0 = Now(), c0 = srv.CpuSeconds();
  Sleep(seconds);
  const double w1 = Now(), c1 = srv.CpuSeconds();
  WindowResult r;
  std::vector<double> fps, rtf, clk;
  for (std::size_t i = 0; i < n; ++i) {
    fps.push_back(static_cast<double>(fleet.stats[i]->frames - f0[i]) / (w1 - w0));
    clk.push_back((fleet.stats[i]->last_t - t0[i]) / (w1 - w0));
    std::lock_guard lk(fleet.stats[i]->m);
    if (fleet.stats[i]->rtf_n) rtf.push_back(fleet.stats[i]->rtf_sum / fleet.stats[i]->rtf_n);
  }
  r.fps_min = fps.empty() ? 0 : *std::min_element(fps.begin(), fps.end());
  r.fps_median = Percentile(fps, 50);
  r.rtf_frames = Percentile(rtf, 50);
  r.rtf_clock = Percentile(clk, 50);
  r.cpu_pct = 100 * (c1 - c0) / (w1 - w0);
  r.rss_mb = srv.RssMb();
  return r;
}

// ---------------------------------------------------------------------------------------------
// REST and command latency

/// One extra SSE listener on the probed session that keeps the last messages with their
/// arrival time, so that a probe can look for the first one reflecting its command.
struct Probe {
  struct Msg {
    double at;
    std::string event, data;
  };
  std::mutex m;
  std::condition_variable cv;
  std::deque<Msg> msgs;
  std::atomic<bool> stop{false};
  std::thread th;
  void Start(int port, const std::string& session) {
    th = std::thread([this, port, session] {
      ReadStream(port, session, stop,
                 [this](const std::string& ev, const std::string& d, double at) {
                   {
                     std::lock_guard lk(m);
                     msgs.push_back({at, ev, d});
                     while (msgs.size() > 400) msgs.pop_front();
                   }
                   cv.notify_all();
                 });
    });
  }
  void Stop() {
    stop = true;
    th.join();
  }
  /// Arrival time of the first message after `since` matching `pred` (waits up to 2 s), or -1.
  template <class P>
  double WaitFor(double since, P pred) {
    std::unique_lock lk(m);
    const auto deadline = Clock::now() + std::chrono::seconds(2);
    for (;;) {
      for (const Msg& x : msgs)
        if (x.at >= since && pred(x)) return x.at;
      if (cv.wait_until(lk, deadline) == std::cv_status::timeout) return -1;
    }
  }
};

struct Latencies {
  std::vector<double> rest_get, rest_patch, params_event, params_frame, reference, disturbance;
};

void Print(const char* name, const std::vector<double>& v) {
  std::printf("  %-34s n=%3zu  p50 %7.2f ms  p99 %7.2f ms  max %7.2f ms\n", name, v.size(),
              Percentile(v, 50) * 1e3, Percentile(v, 99) * 1e3,
              v.empty() ? 0 : *std::max_element(v.begin(), v.end()) * 1e3);
}

Latencies MeasureLatency(int port, Probe& probe, int probes) {
  Latencies L;
  httplib::Client c("127.0.0.1", port);
  c.set_keep_alive(true);
  c.set_tcp_nodelay(true);
  c.set_read_timeout(5, 0);
  const auto json = "application/json";
  for (int i = 0; i < probes; ++i) {
    // REST on the scratch session.
    double t0 = Now();
    auto g = c.Get("/api/sessions/scratch");
    if (g && g->status == 200) L.rest_get.push_back(Now() - t0);
    t0 = Now();
    auto p = c.Patch("/api/sessions/scratch/params",
                     std::string("{\"pid.x.kp\":") + (i % 2 ? "1.1" : "1.2") + "}", json);
    if (p && p->status == 200) L.rest_patch.push_back(Now() - t0);

    // PATCH params on the streamed session -> event: params, then the next frame.
    const char* kp = i % 2 ? "1.05" : "1.1";
    const std::string want = std::string("\"pid.x.kp\":") + kp;
    t0 = Now();
    c.Patch("/api/sessions/default/params", std::string("{\"pid.x.kp\":") + kp + "}", json);
    const double ev = probe.WaitFor(t0, [&](const Probe::Msg& m) {
      return m.event == "params" && m.data.find(want) != std::string::npos;
    });
    if (ev > 0) {
      L.params_event.push_back(ev - t0);
      const double fr = probe.WaitFor(ev, [](const Probe::Msg& m) { return m.event == "frame"; });
      if (fr > 0) L.params_frame.push_back(fr - t0);
    }
    // POST reference -> the first frame with it.
    Sleep(0.001 * ((i * 5) % 17));
    const double x = i % 2 ? 4.0 : 4.25;
    t0 = Now();
    c.Post("/api/sessions/default/reference", "{\"x\":" + std::to_string(x) + "}", json);
    const double rf = probe.WaitFor(t0, [&](const Probe::Msg& m) {
      if (m.event != "frame") return false;
      const auto at = m.data.find("\"reference\":{");
      return at != std::string::npos && Field(m.data, "x", at) == x;
    });
    if (rf > 0) L.reference.push_back(rf - t0);
    // POST disturbance -> the first frame that lists it (then removed again).
    Sleep(0.001 * ((i * 11) % 17));
    t0 = Now();
    auto d = c.Post("/api/sessions/default/disturbances",
                    R"({"kind":"step","channel":"roll","magnitude":0.001,"duration":0.05})", json);
    if (d && d->status == 201) {
      const long id = static_cast<long>(Field(d->body, "id"));
      const std::string key = "\"id\":" + std::to_string(id) + ",";
      const double df = probe.WaitFor(t0, [&](const Probe::Msg& m) {
        if (m.event != "frame") return false;
        const auto at = m.data.find("\"disturbances\":[");
        return at != std::string::npos && m.data.find(key, at) != std::string::npos;
      });
      if (df > 0) L.disturbance.push_back(df - t0);
      c.Delete(("/api/sessions/default/disturbances/" + std::to_string(id)).c_str());
    }
    Sleep(0.01 + 0.001 * ((i * 7) % 17));  // commands at every phase of the 60 Hz frame clock
  }
  return L;
}

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, ',')) v.push_back(std::stoi(x));
  return v;
}

bool Post(int port, const std::string& path, const std::string& body) {
  httplib::Client c("127.0.0.1", port);
  auto r = c.Post(path.c_str(), body, "application/json");
  return r && r->status / 100 == 2;
}

int FanOut(const std::string& bin, int port, const std::vector<int>& clients, double window,
           int probes) {
  std::printf("load: %s\n",
              [] {
                std::ifstream f("/proc/loadavg");
                std::string s;
                std::getline(f, s);
                return s;
              }()
                  .c_str());
  for (int n : clients) {
    Server srv;
    if (!srv.Start(bin, port, {"--max-streams", std::to_string(std::max(64, n + 16))})) {
      std::fprintf(stderr, "fanout_load: server did not start\n");
      return 1;
    }
    Post(port, "/api/sessions", R"({"id":"scratch","realtime":false})");  // paused: REST only
    Fleet fleet;
    fleet.Start(port, "default", n);
    Sleep(2.0);  // connect and settle
    const WindowResult w = MeasureWindow(srv, fleet, window);
    std::printf(
        "clients %3d: frames/s min %.2f median %.2f | rtf (frames) %.4f, sim/wall %.4f | "
        "server CPU %.1f %% of one core | RSS %.1f MB\n",
        n, w.fps_min, w.fps_median, w.rtf_frames, w.rtf_clock, w.cpu_pct, w.rss_mb);
    if (probes > 0) {
      Probe probe;
      probe.Start(port, "default");
      Sleep(0.5);
      const double c0 = srv.CpuSeconds(), w0 = Now();
      const long f0 = fleet.stats.empty() ? 0 : fleet.stats[0]->frames.load();
      Latencies L = MeasureLatency(port, probe, probes);
      const double dw = Now() - w0;
      long fmin = 1L << 40;
      for (auto& s : fleet.stats) fmin = std::min(fmin, s->frames.load());
      (void)f0;
      std::printf("  during the probes (%.1f s): server CPU %.1f %%\n", dw,
                  100 * (srv.CpuSeconds() - c0) / dw);
      Print("REST GET snapshot (scratch)", L.rest_get);
      Print("REST PATCH params (scratch)", L.rest_patch);
      Print("PATCH params -> event: params", L.params_event);
      Print("PATCH params -> next frame", L.params_frame);
      Print("POST reference -> first frame with it", L.reference);
      Print("POST disturbance -> first frame listing", L.disturbance);
      probe.Stop();
    }
    fleet.Stop();
    srv.Stop();
  }
  return 0;
}

int Grow(const std::string& bin, int port, double window) {
  struct Config {
    const char* what;
    int vehicles, sessions, clients;
  };
  const Config configs[] = {{"vehicles", 1, 1, 1},  {"vehicles", 2, 1, 1},  {"vehicles", 4, 1, 1},
                            {"sessions", 1, 10, 1}, {"sessions", 1, 50, 1}, {"clients", 1, 1, 10},
                            {"clients", 1, 1, 100}};
  const char* kinds[] = {"\"pid-adrc\"", "\"smc\"", "\"pid\"", "\"ladrc\""};
  std::printf("%-9s %8s %8s %7s %9s %12s %9s %8s\n", "growing", "vehicles", "sessions", "clients",
              "CPU %", "ns/veh-step", "RSS MB", "min fps");
  for (const Config& c : configs) {
    Server srv;
    if (!srv.Start(bin, port, {"--max-sessions", "64", "--max-streams", "128"})) return 1;
    std::string list;
    for (int v = 0; v < c.vehicles; ++v) list += std::string(v ? "," : "") + kinds[v];
    Post(port, "/api/sessions/default/control",
         "{\"action\":\"load\",\"controllers\":[" + list + "]}");
    for (int s = 1; s < c.sessions; ++s)
      Post(port, "/api/sessions", "{\"scenario\":\"paper-4.2\",\"controllers\":[" + list + "]}");
    Fleet fleet;
    fleet.Start(port, "default", c.clients);
    Sleep(2.0);
    const WindowResult w = MeasureWindow(srv, fleet, window);
    const double vehicle_steps = 1000.0 * c.sessions * c.vehicles;  // per wall second
    std::printf("%-9s %8d %8d %7d %9.1f %12.0f %9.1f %8.2f\n", c.what, c.vehicles, c.sessions,
                c.clients, w.cpu_pct, w.cpu_pct / 100 / vehicle_steps * 1e9, w.rss_mb, w.fps_min);
    std::fflush(stdout);
    fleet.Stop();
    srv.Stop();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  signal(SIGPIPE, SIG_IGN);
  std::string bin;
  std::vector<int> clients = {1, 100};
  double window = 10;
  int probes = 100, port = 18950;
  bool grow = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--quadlab")
      bin = next();
    else if (a == "--clients")
      clients = ParseList(next());
    else if (a == "--window")
      window = std::stod(next());
    else if (a == "--probes")
      probes = std::stoi(next());
    else if (a == "--port")
      port = std::stoi(next());
    else if (a == "--grow")
      grow = true;
    else {
      std::fprintf(stderr,
                   "usage: fanout_load --quadlab BIN [--clients 1,100] [--window S] "
                   "[--probes N] [--port P] [--grow]\n");
      return 2;
    }
  }
  if (bin.empty()) {
    std::fprintf(stderr, "fanout_load: --quadlab BIN is required\n");
    return 2;
  }
  window = std::clamp(window, 1.0, 120.0);
  probes = std::clamp(probes, 0, 1000);
  return grow ? Grow(bin, port, window) : FanOut(bin, port, clients, window, probes);
}
