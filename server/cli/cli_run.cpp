// `quadlab run`: the headless runner. Its flags come from the batch request's one description
// (simulate_fields.hpp) through CLI11; they make the JSON body of POST /api/simulate, which the
// same decoder reads and the same batch path runs (batch.hpp). Writes the series as CSV or
// JSON and prints a metrics table.
#include "cli_run.hpp"

#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "batch.hpp"
#include "cli_usage.hpp"
#include "codec.hpp"
#include "format.hpp"
#include "gainset.hpp"
#include "gainset_store.hpp"
#include "sim.hpp"
#include "sweep_runner.hpp"

namespace quadlab {

namespace {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Said after the options in `quadlab run --help`.
constexpr const char* kRunFooter =
    R"(A sweep (--sweep, --seeds or --uncertainty) runs many members on all cores; its output is
JSON: per-member metrics, their percentiles, and percentile envelopes of x, y, z, roll, pitch,
yaw. A single run always measures the disturbance counterfactually: peak_dev and recov_s are
the run minus the same run without the disturbance of the last onset; peak_err and err_rec_s
are the raw |ref - y| figures, residual settling included (docs/model.md §7).
The request is the body of POST /api/simulate (docs/api.md), decoded by the same code; the
command line's limits are larger than a server's (docs/api.md, "Limits").
Exit status: 0 ok, 1 some vehicle failed (diverged, or ran away: left the box of limits.box
metres around the reference or tilted past limits.tilt; the others fly on), 2 bad arguments
(or an unusable data folder). A sweep exits 0 and flags each failed member ("failed": true).
)";

/// A finite number, the whole of `s`; else a usage error naming `what`.
double ParseNumber(const std::string& what, const std::string& s) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != s.size() || s.empty() || !std::isfinite(v))
    throw UsageError(what + ": '" + s + "' is not a finite number");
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

using Form = SimulateField::Form;

/// doc[path] for a dotted path ("sweep.seeds" -> doc["sweep"]["seeds"]).
Json& At(Json& doc, std::string_view path) {
  Json* j = &doc;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    j = &(*j)[std::string(path.substr(start, dot - start))];
    if (dot == std::string_view::npos) return *j;
    start = dot + 1;
  }
}

/// "K=V" split at the first '='; a usage error naming `flag` and `expected` otherwise.
std::pair<std::string, std::string> KeyValue(const std::string& flag, const std::string& kv,
                                             const char* expected) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos)
    throw UsageError(flag + ": expected " + expected + ", got '" + kv + "'");
  return {kv.substr(0, eq), kv.substr(eq + 1)};
}

/// The JSON value of one field from its flag's occurrences (SimulateField::Form).
Json FieldValue(const SimulateField& f, const std::vector<std::string>& given) {
  const std::string flag(f.flag);
  const std::string& last = given.back();
  switch (f.form) {
    case Form::kString:
      return last;
    case Form::kNumber:
      return ParseNumber(flag, last);
    case Form::kInteger: {
      // Digits: an exact unsigned integer; anything else numeric goes to the decoder, which
      // names the range (or "must be an integer").
      std::uint64_t u = 0;
      const auto [p, ec] = std::from_chars(last.data(), last.data() + last.size(), u);
      if (!last.empty() && ec == std::errc() && p == last.data() + last.size()) return u;
      char* end = nullptr;
      const double v = std::strtod(last.c_str(), &end);
      if (last.empty() || *end != '\0' || !std::isfinite(v))
        throw UsageError(flag + ": '" + last + "' is not an integer");
      return v;
    }
    case Form::kList: {
      Json a = Json::array();
      for (const std::string& item : Split(last, ',')) a.push_back(item);
      return a;
    }
    case Form::kKeyValue: {
      Json o = Json::object();
      for (const std::string& kv : given) {
        const auto [k, v] = KeyValue(flag, kv, "KEY=VALUE");
        o[k] = ParseNumber(flag + " " + k, v);
      }
      return o;
    }
    case Form::kJson: {
      Json a = Json::array();
      for (const std::string& text : given) {
        auto j = ParseJsonBody(text);
        if (!j) throw UsageError(flag + ": " + j.error().message);
        a.push_back(j.value());
      }
      return a;
    }
    case Form::kGrid: {
      // The Cartesian product; each later flag varies slowest.
      std::vector<Json> grid{Json::object()};
      for (const std::string& kv : given) {
        const auto [key, values] = KeyValue(flag, kv, "KEY=V1,V2,...");
        std::vector<Json> next;
        for (const std::string& v : Split(values, ','))
          for (Json p : grid) {
            p[key] = ParseNumber(flag + " " + key, v);
            next.push_back(std::move(p));
          }
        if (next.empty()) throw UsageError(flag + " " + key + ": no values");
        grid = std::move(next);
      }
      return grid;
    }
    case Form::kWidths: {
      Json o = Json::object();
      for (const std::string& kv : Split(last, ',')) {
        const auto [k, v] = KeyValue(flag, kv, "NAME=WIDTH");
        o[k] = ParseNumber(flag + " " + k, v);
      }
      return o;
    }
    case Form::kSwitch:
      return true;
    case Form::kNone:
      break;
  }
  return nullptr;
}

/// The flag that set the field an error names ("sweep.uncertainty.mass" -> --uncertainty),
/// or "" when no single flag did.
std::string FlagOf(const ApiError& e) {
  const std::string& f = e.field;
  if (e.code == "invalid_params") return f.rfind("sweep.param_sets", 0) == 0 ? "--sweep" : "--set";
  if (f == "sweep") return "--sweep/--seeds";
  const SimulateField* best = nullptr;
  for (const SimulateField& d : SimulateFields()) {
    if (d.flag.empty() || f.compare(0, d.json.size(), d.json) != 0) continue;
    const char next = f.size() > d.json.size() ? f[d.json.size()] : '\0';
    if ((next == '\0' || next == '.' || next == '[') &&
        (!best || d.json.size() > best->json.size()))
      best = &d;
  }
  return best ? std::string(best->flag) : std::string();
}

/// A decoder's or runner's error in the words of the command line.
UsageError AsUsageError(const ApiError& e) {
  std::string msg = e.message;
  if (!e.errors.empty()) {  // invalid_params: every parameter's own message
    msg.clear();
    for (const ApiError& pe : e.errors) msg += (msg.empty() ? "" : "; ") + pe.message;
    msg += " (nothing applied)";
  }
  const std::string flag = FlagOf(e);
  return UsageError(flag.empty() ? msg : flag + ": " + msg);
}

/// The range of a field for its usage line, with the command line's limits ("" when the
/// request's other fields set it).
std::string RangeText(const SimulateField& f, const DecodeLimits& lim) {
  double lo = f.lo, hi = f.hi;
  if (f.json == "duration") hi = lim.max_batch_duration;
  if (f.json == "sweep.seeds") hi = static_cast<double>(lim.max_sweep_members);
  if (f.json == "seed" || !std::isfinite(lo) || !std::isfinite(hi)) return "";
  return " (in [" + FormatG(lo, 6) + ", " + FormatG(hi, 6) + "])";
}

/// What the command line says besides the request.
struct RunOptions {
  std::string format, out, gainset, data_dir;
  unsigned threads{0};
  bool quiet{false}, list{false}, data_given{false};
};

int Run(const std::vector<std::string>& args) {
  CLI::App app{"Runs a scenario headless, faster than real time, and prints a metrics table.",
               "quadlab run"};
  app.footer(kRunFooter);
  constexpr const char* kRunGroup = "The run (the fields of POST /api/simulate)";
  constexpr const char* kSweepGroup = "Sweeps and Monte Carlo (its \"sweep\" member)";
  constexpr const char* kOutputGroup = "Output and data";
  // Each flag's occurrences, by the field it sets (SimulateFields: one description).
  std::map<std::string, std::vector<std::string>> given;
  for (const SimulateField& f : SimulateFields()) {
    if (f.form == Form::kNone) continue;
    const bool sweep = f.json.rfind("sweep.", 0) == 0;
    const std::string help = f.doc + RangeText(f, CommandLineLimits());
    std::vector<std::string>& dst = given[std::string(f.json)];
    if (f.form == Form::kSwitch) {
      app.add_flag_function(
             std::string(f.flag), [&dst](std::int64_t) { dst.assign(1, "true"); }, help)
          ->group(sweep ? kSweepGroup : kRunGroup);
      continue;
    }
    CLI::Option* o = app.add_option(std::string(f.flag), dst, help)
                         ->type_name(std::string(f.value))
                         ->allow_extra_args(false)
                         ->group(sweep ? kSweepGroup : kRunGroup);
    const bool repeatable =
        f.form == Form::kKeyValue || f.form == Form::kJson || f.form == Form::kGrid;
    if (!repeatable) o->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  }
  RunOptions opt;
  std::string threads;
  app.add_option("--threads", threads, "worker threads of a sweep, 1 to 256 (default: all cores)")
      ->type_name("N")
      ->group(kSweepGroup);
  app.add_option("--format", opt.format,
                 "series format, csv or json (default: from --out's extension, else csv)")
      ->type_name("csv|json")
      ->group(kOutputGroup);
  app.add_option("--out", opt.out,
                 "write the series there (\"-\": standard output; the table then goes to "
                 "standard error)")
      ->type_name("FILE")
      ->group(kOutputGroup);
  app.add_option("--gainset", opt.gainset,
                 "fly a saved gain set (every controller key; --set still applies after it); "
                 "see `quadlab gainset list`")
      ->type_name("NAME")
      ->group(kOutputGroup);
  app.add_option("--data", opt.data_dir,
                 "data folder of the gain sets (default $XDG_DATA_HOME/quadlab, else "
                 "~/.local/share/quadlab)")
      ->type_name("DIR")
      ->group(kOutputGroup);
  app.add_flag("--quiet", opt.quiet, "no metrics table")->group(kOutputGroup);
  app.add_flag("--list", opt.list, "list scenarios and controllers")->group(kOutputGroup);

  std::vector<std::string> argv_rev(args.rbegin(), args.rend());  // CLI11 parses a reversed list
  try {
    app.parse(argv_rev);
  } catch (const CLI::CallForHelp&) {
    std::fputs(CliUsage(app).c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    throw UsageError(std::string(e.what()) + " (see --help)");
  }
  if (opt.list) {
    PrintList();
    return 0;
  }
  if (!threads.empty()) {
    const double n = ParseNumber("--threads", threads);
    if (n < 1 || n > 256 || n != std::floor(n))
      throw UsageError("--threads must be an integer in [1, 256]");
    opt.threads = static_cast<unsigned>(n);
  }
  opt.data_given = app.count("--data") > 0;
  if (opt.data_given && opt.data_dir.empty()) throw UsageError("--data needs a folder");
  if (!opt.format.empty() && opt.format != "csv" && opt.format != "json")
    throw UsageError("--format must be csv or json");
  if (!opt.gainset.empty() && !IsReadableGainSetName(opt.gainset))
    throw UsageError("--gainset: " + GainSetNameError(opt.gainset));

  // The request, as the API would receive it.
  Json doc = Json::object();
  bool sweep = false;
  for (const SimulateField& f : SimulateFields()) {
    const auto it = given.find(std::string(f.json));
    if (it == given.end() || it->second.empty()) continue;
    if (f.form == Form::kSwitch && f.json == "sweep.counterfactual") {
      // A single run always measures counterfactually; the flag matters in a sweep only.
      At(doc, f.json) = true;
      continue;
    }
    At(doc, f.json) = FieldValue(f, it->second);
    sweep = sweep || f.json.rfind("sweep.", 0) == 0;
  }
  if (!sweep) doc.erase("sweep");
  if (!opt.gainset.empty() || opt.data_given) {
    // The store is opened only when asked for: a plain run never touches the data folder.
    std::string why;
    const std::string dir = ResolveDataDir(opt.data_dir, &why);
    if (dir.empty()) throw UsageError(why);
    std::unique_ptr<GainSetStore> store;
    try {
      store = GainSetStore::Open(dir);
    } catch (const StoreOpenError& e) {
      throw UsageError(std::string("data: ") + e.what());
    }
    if (!opt.gainset.empty()) {
      std::optional<GainSetRecord> rec;
      try {
        rec = store->Get(opt.gainset);
      } catch (const sql::SqliteError& e) {
        throw UsageError(std::string("data: ") + e.what());
      }
      if (!rec)
        throw UsageError("--gainset: no gain set '" + opt.gainset + "' in " + store->path());
      const ResolvedGains g = ResolveStoredGains(rec->values);
      for (const auto& w : g.warnings)
        std::fprintf(stderr, "quadlab run: gain set '%s': %s\n", opt.gainset.c_str(), w.c_str());
      Json params = Json::object();  // --set applies after the gain set
      for (const auto& [k, v] : g.values) params[k] = v;
      if (doc.contains("params"))
        for (const auto& [k, v] : doc["params"].items()) params[k] = v;
      doc["params"] = std::move(params);
    }
  }
  auto decoded = DecodeSimulateSpec(doc.dump(), CommandLineLimits());
  if (!decoded) throw AsUsageError(decoded.error());
  const SimulateSpec& spec = decoded.value();
  const SimConfig& cfg = spec.config;

  std::string out = opt.out, format = opt.format;
  if (!format.empty() && out.empty()) out = "-";
  if (format.empty()) {
    const bool json_ext = out.size() > 5 && out.compare(out.size() - 5, 5, ".json") == 0;
    format = json_ext ? "json" : "csv";
  }

  if (spec.sweep) {
    const auto t0 = std::chrono::steady_clock::now();
    auto run = RunSimulateSweep(spec, opt.threads);
    if (!run) throw AsUsageError(run.error());
    const SweepOutcome& o = run.value();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::FILE* table = stdout;
    if (!out.empty() &&
        !WriteOutput(out, SweepToJson(o.spec, o.members, o.envelope).dump(), &table))
      return 2;
    std::size_t diverged = 0;  // members with a failed vehicle (diverged or runaway)
    for (const auto& m : o.members) diverged += m.failed();
    if (opt.quiet) return 0;
    std::fprintf(table,
                 "sweep: %zu runs of %s, %g s each, in %.2f s wall (%.1f M steps/s); %zu failed\n",
                 o.members.size(), cfg.scenario.c_str(), o.spec.duration, wall,
                 static_cast<double>(o.members.size()) * o.spec.duration / cfg.dt *
                     static_cast<double>(cfg.controllers.size()) / wall / 1e6,
                 diverged);
    if (o.spec.seeds == 0) {
      // A grid: one row per parameter set and vehicle.
      std::fprintf(table, "%-5s %-9s %-40s %9s %9s %9s %9s %9s\n", "set", "vehicle", "parameters",
                   "x_settle", "x_os%", "y_settle", "z_settle", "yaw_os%");
      for (const SweepMember& m : o.members) {
        std::string ps;
        for (const auto& [k, v] : o.spec.param_sets[m.set])
          ps += (ps.empty() ? "" : " ") + k + "=" + Cell(v);
        for (std::size_t v = 0; v < m.metrics.size(); ++v) {
          const auto& mm = m.metrics[v];
          const bool failed = v < m.failures.size() && m.failures[v].failed();
          std::fprintf(
              table, "%-5zu %-9s %-40s %9s %9s %9s %9s %9s%s\n", m.set,
              std::string(ControllerId(cfg.controllers[v])).c_str(), ps.c_str(),
              Cell(mm[0].settling_time).c_str(), Cell(mm[0].overshoot).c_str(),
              Cell(mm[1].settling_time).c_str(), Cell(mm[2].settling_time).c_str(),
              Cell(mm[5].overshoot).c_str(),
              failed ? ("  " + std::string(VehicleStatusId(m.failures[v].status))).c_str() : "");
        }
      }
      return 0;
    }
    std::fprintf(table, "%-9s %-6s %-15s %6s %11s %11s %11s\n", "vehicle", "axis", "metric", "n",
                 "p5", "p50", "p95");
    for (const SummaryRow& row : SummarizeSweep(o.spec, o.members))
      std::fprintf(table, "%-9s %-6s %-15s %6zu %11s %11s %11s\n",
                   std::string(ControllerId(cfg.controllers[row.vehicle])).c_str(),
                   std::string(kAxisNames[row.axis]).c_str(), row.metric, row.n,
                   Cell(row.p5).c_str(), Cell(row.p50).c_str(), Cell(row.p95).c_str());
    return 0;
  }

  BatchMeta meta;
  auto runs = RunSimulate(spec, &meta);
  if (!runs) throw AsUsageError(runs.error());
  const std::vector<SeriesResult>& results = runs.value();
  std::FILE* table = stdout;
  if (!out.empty() &&
      !WriteOutput(out,
                   format == "json" ? EncodeSeriesJson(results, meta) : EncodeSeriesCsv(results),
                   &table))
    return 2;
  if (!opt.quiet) {
    std::fprintf(table, "scenario %s, %g s, seed %llu, dt %g s\n", cfg.scenario.c_str(),
                 spec.duration, static_cast<unsigned long long>(cfg.seed), cfg.dt);
    PrintMetricsTable(table, results);
  }
  if (meta.status != RunStatus::kOk) {  // a runaway counts as a failure, like a divergence
    std::size_t failed = 0;
    for (const auto& r : results) {
      if (!r.failure.failed()) continue;
      ++failed;
      std::fprintf(stderr, "quadlab run: %s\n", r.failure.reason.c_str());
    }
    if (meta.status == RunStatus::kPartial)
      std::fprintf(stderr, "quadlab run: partial: %zu of %zu vehicles failed, the others flew on\n",
                   failed, results.size());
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
