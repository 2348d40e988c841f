// `quadlab run`: the headless runner. Its flags come from the batch request's one description
// (simulate_fields.hpp) through CLI11; they make the JSON body of POST /api/simulate, which the
// same decoder reads and the same batch path runs (batch.hpp). Writes the series as CSV or
// JSON and prints a metrics table.
#include "cli_run.hpp"

#include <signal.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "cli_run_support.hpp"
#include "cli_usage.hpp"
#include "gainset.hpp"
#include "gainset_store.hpp"

namespace quadlab {

namespace run_cli {

namespace {

using Form = SimulateField::Form;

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

  std::string out = opt.out, format = opt.format;
  if (!format.empty() && out.empty()) out = "-";
  if (format.empty()) {
    const bool json_ext = out.size() > 5 && out.compare(out.size() - 5, 5, ".json") == 0;
    format = json_ext ? "json" : "csv";
  }

  if (spec.sweep) return RunSweepAndReport(spec, opt, out);
  return RunSingleAndReport(spec, opt, out, format);
}

}  // namespace

}  // namespace run_cli

int RunMain(const std::vector<std::string>& args) {
  signal(SIGXFSZ, SIG_IGN);  // a file-size limit fails a write, it does not kill the run
  try {
    return run_cli::Run(args);
  } catch (const run_cli::UsageError& e) {
    std::fprintf(stderr, "quadlab run: %s\n", e.what());
    return 2;
  }
}

}  // namespace quadlab
