// `quadlab run`: the headless runner. The same core and codec as the server's /api/simulate;
// writes the series as CSV or JSON and prints a metrics table.
#include "cli_run.hpp"

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "codec.hpp"
#include "gainset.hpp"
#include "gainset_store.hpp"
#include "sim.hpp"
#include "sweep_runner.hpp"

namespace quadlab {

namespace {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

constexpr const char* kRunHelp =
    R"(usage: quadlab run [options]

Runs a scenario headless, faster than real time, and prints a metrics table.

  --scenario ID          scenario preset (default paper-4.1; --list shows them)
  --controllers A,B      controllers, one vehicle each: pid-adrc, smc, pid, ladrc
                         (default pid-adrc)
  --duration S           simulated seconds (default: the scenario's)
  --seed N               seed of every random disturbance (default 1)
  --dt S                 physics step (default 0.001)
  --sample-period S      recording period, a multiple of dt (default 0.01)
  --set KEY=VALUE        change a parameter (repeatable; see GET /api/sessions/default/params)
  --disturbance JSON     add a disturbance, e.g. '{"kind":"step","channel":"roll","start":5}'
                         (repeatable; the spec of docs/api.md)
  --format csv|json      series format (default: from --out's extension, else csv)
  --out FILE             write the series there ("-": standard output; the table then goes
                         to standard error)
  --gainset NAME         fly a saved gain set (every controller key; --set still applies
                         after it); see `quadlab gainset list`
  --data DIR             data folder of the gain sets (default $XDG_DATA_HOME/quadlab,
                         else ~/.local/share/quadlab)
  --quiet                no metrics table
  --list                 list scenarios and controllers

Sweeps and Monte Carlo (many runs on all cores; the output is JSON: per-run metrics, their
percentiles, and percentile envelopes of x, y, z, roll, pitch, yaw):
  --sweep KEY=V1,V2,...  one run per value (repeatable: the Cartesian product)
  --seeds N              N runs per parameter set, seeds seed, seed+1, ...
  --uncertainty SPEC     relative half-widths drawn per run, e.g.
                         mass=0.1,inertia=0.2,drag=0.5,disturbance=0.2 (each in [0, 0.5])
  --threads N            worker threads (default: all cores)
  --counterfactual       also run each member without its last disturbance onset, for the
                         counterfactual peak_deviation / recovery_time (twice the cost; without
                         it the sweep reports onset_peak_deviation / onset_recovery_time)
A single run always measures the disturbance counterfactually: peak_dev and recov_s are the run
minus the same run without the disturbance of the last onset; peak_err and err_rec_s are the raw
|ref - y| figures, residual settling included (docs/model.md §7).
Exit status: 0 ok, 1 some vehicle failed (diverged, or ran away: left the box of limits.box
metres around the reference or tilted past limits.tilt; the others fly on), 2 bad arguments
(or an unusable data folder). A sweep exits 0 and flags each failed member ("failed": true).
)";

double ParseNumber(const std::string& opt, const std::string& s) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != s.size() || s.empty() || !std::isfinite(v))
    throw UsageError(opt + ": '" + s + "' is not a finite number");
  return v;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

std::string Cell(double v) {
  char buf[32];
  if (std::isfinite(v))
    std::snprintf(buf, sizeof buf, "%.4g", v);
  else
    std::snprintf(buf, sizeof buf, "-");
  return buf;
}

void PrintMetricsTable(std::FILE* f, const std::vector<SeriesResult>& results) {
  std::fprintf(f, "%-9s %-6s %8s %9s %10s %11s %9s %9s %10s %9s %9s %9s %9s\n", "vehicle", "axis",
               "rise_s", "settle_s", "overshoot%", "ss_error", "iae", "tv", "effort", "peak_dev",
               "recov_s", "peak_err", "err_rec_s");
  for (const auto& r : results) {
    for (int a = 0; a < 6; ++a) {
      const AxisMetrics& m = r.metrics[a];
      std::fprintf(f, "%-9s %-6s %8s %9s %10s %11s %9s %9s %10s %9s %9s %9s %9s\n",
                   std::string(ControllerId(r.kind)).c_str(), std::string(kAxisNames[a]).c_str(),
                   Cell(m.rise_time).c_str(), Cell(m.settling_time).c_str(),
                   Cell(m.overshoot).c_str(), Cell(m.steady_state_error).c_str(),
                   Cell(m.iae).c_str(), Cell(m.tv).c_str(), Cell(m.effort).c_str(),
                   Cell(m.peak_deviation).c_str(), Cell(m.recovery_time).c_str(),
                   Cell(m.peak_error).c_str(), Cell(m.error_recovery_time).c_str());
    }
    if (r.failure.failed())
      std::fprintf(f, "%-9s %s (metrics up to t = %g s): %s\n",
                   std::string(ControllerId(r.kind)).c_str(),
                   std::string(VehicleStatusId(r.failure.status)).c_str(), r.failure.t,
                   r.failure.reason.c_str());
  }
}

/// Writes `text` to the file `out`, or to standard output for "-" (the metrics table then goes
/// to standard error through *table). False, with a message, if the file cannot be written.
bool WriteOutput(const std::string& out, const std::string& text, std::FILE** table) {
  if (out == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    *table = stderr;
    return true;
  }
  std::ofstream f(out, std::ios::binary);
  f << text;
  if (!f) std::fprintf(stderr, "quadlab run: cannot write '%s'\n", out.c_str());
  return static_cast<bool>(f);
}

void PrintList() {
  std::printf("scenarios:\n");
  for (const Scenario& s : Scenarios())
    std::printf("  %-14s %s (%g s)\n", s.id.c_str(), s.name.c_str(), s.duration);
  std::printf("controllers:\n");
  for (ControllerKind k : kAllControllers)
    std::printf("  %-14s %s\n", std::string(ControllerId(k)).c_str(),
                std::string(ControllerName(k)).c_str());
}

int Run(const std::vector<std::string>& args) {
  SimConfig cfg;
  double duration = -1;
  std::string format, out;
  bool quiet = false;
  std::vector<std::pair<std::string, double>> patch;
  std::vector<DisturbanceSpec> disturbances;
  std::vector<ParamPatch> grid{ParamPatch{}};
  std::size_t seeds = 0;
  unsigned threads = 0;
  UncertaintyRanges ranges;
  bool sweep = false;
  bool counterfactual = false;
  std::string gainset, data_dir;
  bool data_given = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kRunHelp, stdout);
      return 0;
    } else if (a == "--list") {
      PrintList();
      return 0;
    } else if (a == "--scenario") {
      cfg.scenario = value();
      if (!FindScenario(cfg.scenario))
        throw UsageError("--scenario: unknown scenario '" + cfg.scenario + "' (see --list)");
    } else if (a == "--controllers") {
      cfg.controllers.clear();
      for (const std::string& id : Split(value(), ',')) {
        auto k = ParseControllerId(id);
        if (!k) throw UsageError("--controllers: unknown controller '" + id + "' (see --list)");
        cfg.controllers.push_back(*k);
      }
      if (cfg.controllers.empty()) throw UsageError("--controllers: none given");
    } else if (a == "--duration") {
      duration = ParseNumber(a, value());
      if (duration <= 0 || duration > 3600) throw UsageError("--duration must be in (0, 3600] s");
    } else if (a == "--seed") {
      const std::string s = value();
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 19)
        throw UsageError("--seed: '" + s + "' is not a non-negative integer");
      cfg.seed = std::stoull(s);
    } else if (a == "--dt") {
      cfg.dt = ParseNumber(a, value());
    } else if (a == "--sample-period") {
      cfg.sample_period = ParseNumber(a, value());
    } else if (a == "--set") {
      const std::string kv = value();
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw UsageError("--set: expected KEY=VALUE, got '" + kv + "'");
      patch.emplace_back(kv.substr(0, eq),
                         ParseNumber("--set " + kv.substr(0, eq), kv.substr(eq + 1)));
    } else if (a == "--disturbance") {
      auto j = ParseJsonBody(value());
      if (!j) throw UsageError("--disturbance: " + j.error().message);
      auto d = DecodeDisturbanceJson(j.value(), 0.0);
      if (!d) throw UsageError("--disturbance: " + d.error().message);
      disturbances.push_back(d.value());
    } else if (a == "--format") {
      format = value();
      if (format != "csv" && format != "json") throw UsageError("--format must be csv or json");
    } else if (a == "--out") {
      out = value();
    } else if (a == "--sweep") {
      const std::string kv = value();
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw UsageError("--sweep: expected KEY=V1,V2,...");
      const std::string key = kv.substr(0, eq);
      std::vector<ParamPatch> next;
      for (const std::string& v : Split(kv.substr(eq + 1), ','))
        for (ParamPatch p : grid) {
          p.emplace_back(key, ParseNumber("--sweep " + key, v));
          next.push_back(std::move(p));
        }
      if (next.empty()) throw UsageError("--sweep " + key + ": no values");
      grid = std::move(next);
      sweep = true;
    } else if (a == "--seeds") {
      const double n = ParseNumber(a, value());
      if (n < 1 || n > 100000 || n != std::floor(n))
        throw UsageError("--seeds must be an integer in [1, 100000]");
      seeds = static_cast<std::size_t>(n);
      sweep = true;
    } else if (a == "--threads") {
      const double n = ParseNumber(a, value());
      if (n < 1 || n > 256 || n != std::floor(n))
        throw UsageError("--threads must be an integer in [1, 256]");
      threads = static_cast<unsigned>(n);
    } else if (a == "--counterfactual") {
      counterfactual = true;
    } else if (a == "--uncertainty") {
      for (const std::string& kv : Split(value(), ',')) {
        const auto eq = kv.find('=');
        const std::string k = kv.substr(0, eq);
        if (eq == std::string::npos) throw UsageError("--uncertainty: expected NAME=WIDTH");
        const double w = ParseNumber("--uncertainty " + k, kv.substr(eq + 1));
        if (k == "mass")
          ranges.mass = w;
        else if (k == "inertia")
          ranges.inertia = w;
        else if (k == "drag")
          ranges.drag = w;
        else if (k == "disturbance")
          ranges.disturbance = w;
        else
          throw UsageError("--uncertainty: unknown '" + k + "' (mass, inertia, drag, disturbance)");
      }
      sweep = true;
    } else if (a == "--gainset") {
      gainset = value();
      if (!IsReadableGainSetName(gainset))
        throw UsageError("--gainset: " + GainSetNameError(gainset));
    } else if (a == "--data") {
      data_dir = value();
      if (data_dir.empty()) throw UsageError("--data needs a folder");
      data_given = true;
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      throw UsageError("unknown option '" + a + "' (see --help)");
    }
  }
  if (!gainset.empty() || data_given) {
    // The store is opened only when asked for: a plain run never touches the data folder.
    std::string why;
    const std::string dir = ResolveDataDir(data_dir, &why);
    if (dir.empty()) throw UsageError(why);
    std::unique_ptr<GainSetStore> store;
    try {
      store = GainSetStore::Open(dir);
    } catch (const StoreOpenError& e) {
      throw UsageError(std::string("data: ") + e.what());
    }
    if (!gainset.empty()) {
      std::optional<GainSetRecord> rec;
      try {
        rec = store->Get(gainset);
      } catch (const sql::SqliteError& e) {
        throw UsageError(std::string("data: ") + e.what());
      }
      if (!rec) throw UsageError("--gainset: no gain set '" + gainset + "' in " + store->path());
      const ResolvedGains g = ResolveStoredGains(rec->values);
      for (const auto& w : g.warnings)
        std::fprintf(stderr, "quadlab run: gain set '%s': %s\n", gainset.c_str(), w.c_str());
      patch.insert(patch.begin(), g.values.begin(), g.values.end());  // --set applies after it
    }
  }
  if (!format.empty() && out.empty()) out = "-";
  if (format.empty()) {
    const bool json_ext = out.size() > 5 && out.compare(out.size() - 5, 5, ".json") == 0;
    format = json_ext ? "json" : "csv";
  }

  if (sweep) {
    if (format == "csv" && !out.empty() && out != "-") format = "json";
    SweepSpec spec;
    spec.config = cfg;
    spec.duration = duration < 0 ? 0 : duration;
    spec.params = patch;
    spec.disturbances = disturbances;
    if (grid.size() > 1 || !grid[0].empty()) spec.param_sets = grid;
    spec.seeds = seeds;
    spec.ranges = ranges;
    spec.counterfactual = counterfactual;
    if (spec.seeds == 0 &&
        (ranges.mass > 0 || ranges.inertia > 0 || ranges.drag > 0 || ranges.disturbance > 0))
      throw UsageError("--uncertainty needs --seeds N");
    if (SweepSize(spec) > 100000) throw UsageError("a sweep is limited to 100000 runs");
    if (const std::string e = ValidateSweep(spec); !e.empty()) throw UsageError(e);
    if (spec.duration == 0) spec.duration = FindScenario(cfg.scenario)->duration;
    const auto t0 = std::chrono::steady_clock::now();
    const auto members = RunSweepParallel(spec, threads);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Envelope env = ComputeEnvelope(spec, members);
    const Json j = SweepToJson(spec, members, env);
    std::FILE* table = stdout;
    if (!out.empty() && !WriteOutput(out, j.dump(), &table)) return 2;
    std::size_t diverged = 0;  // members with a failed vehicle (diverged or runaway)
    for (const auto& m : members) diverged += m.failed();
    if (!quiet) {
      std::fprintf(
          table, "sweep: %zu runs of %s, %g s each, in %.2f s wall (%.1f M steps/s); %zu failed\n",
          members.size(), cfg.scenario.c_str(), spec.duration, wall,
          static_cast<double>(members.size()) * spec.duration / cfg.dt *
              static_cast<double>(cfg.controllers.size()) / wall / 1e6,
          diverged);
      if (spec.seeds == 0) {
        // A grid: one row per parameter set and vehicle.
        std::fprintf(table, "%-5s %-9s %-40s %9s %9s %9s %9s %9s\n", "set", "vehicle", "parameters",
                     "x_settle", "x_os%", "y_settle", "z_settle", "yaw_os%");
        for (const SweepMember& m : members) {
          std::string ps;
          for (const auto& [k, v] : spec.param_sets[m.set])
            ps += (ps.empty() ? "" : " ") + k + "=" + Cell(v);
          for (std::size_t v = 0; v < m.metrics.size(); ++v) {
            const auto& mm = m.metrics[v];
            std::fprintf(
                table, "%-5zu %-9s %-40s %9s %9s %9s %9s %9s%s\n", m.set,
                std::string(ControllerId(cfg.controllers[v])).c_str(), ps.c_str(),
                Cell(mm[0].settling_time).c_str(), Cell(mm[0].overshoot).c_str(),
                Cell(mm[1].settling_time).c_str(), Cell(mm[2].settling_time).c_str(),
                Cell(mm[5].overshoot).c_str(),
                v < m.failures.size() && m.failures[v].failed()
                    ? (std::string("  ") + std::string(VehicleStatusId(m.failures[v].status)))
                          .c_str()
                    : "");
          }
        }
        return 0;
      }
      std::fprintf(table, "%-9s %-6s %-15s %6s %11s %11s %11s\n", "vehicle", "axis", "metric", "n",
                   "p5", "p50", "p95");
      for (const SummaryRow& row : SummarizeSweep(spec, members))
        std::fprintf(table, "%-9s %-6s %-15s %6zu %11s %11s %11s\n",
                     std::string(ControllerId(cfg.controllers[row.vehicle])).c_str(),
                     std::string(kAxisNames[row.axis]).c_str(), row.metric, row.n,
                     Cell(row.p5).c_str(), Cell(row.p50).c_str(), Cell(row.p95).c_str());
    }
    return 0;
  }

  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(cfg);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const auto errors = sim->Patch(patch);
  if (!errors.empty()) {
    std::string msg;
    for (const auto& e : errors) msg += (msg.empty() ? "" : "; ") + e.message;
    throw UsageError("--set: " + msg + " (nothing applied)");
  }
  if (!patch.empty()) sim->Reset();  // controllers start from the patched parameters
  for (const auto& d : disturbances) sim->disturbances().Add(d);
  if (duration < 0) duration = sim->scenario().duration;

  const auto results = RunBatch(*sim, duration);

  std::FILE* table = stdout;
  if (!out.empty() &&
      !WriteOutput(out,
                   format == "json" ? EncodeSeriesJson(results, MetaOf(*sim, duration))
                                    : EncodeSeriesCsv(results),
                   &table))
    return 2;
  if (!quiet) {
    std::fprintf(table, "scenario %s, %g s, seed %llu, dt %g s\n", cfg.scenario.c_str(), duration,
                 static_cast<unsigned long long>(cfg.seed), cfg.dt);
    PrintMetricsTable(table, results);
  }
  if (sim->any_failed()) {  // a runaway counts as a failure, like a divergence
    for (const auto& r : results)
      if (r.failure.failed()) std::fprintf(stderr, "quadlab run: %s\n", r.failure.reason.c_str());
    if (sim->status() == RunStatus::kPartial)
      std::fprintf(stderr, "quadlab run: partial: %zu of %zu vehicles failed, the others flew on\n",
                   sim->failed_count(), results.size());
    return 1;
  }
  return 0;
}

}  // namespace

int RunMain(const std::vector<std::string>& args) {
  signal(SIGXFSZ, SIG_IGN);  // a file-size limit fails a write, it does not kill the run
  try {
    return Run(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "quadlab run: %s\n", e.what());
    return 2;
  }
}

}  // namespace quadlab
