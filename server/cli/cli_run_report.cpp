// `quadlab run`: runs the decoded request (a sweep or a single run, batch.hpp and
// sweep_runner.hpp), writes the series and prints the tables (cli_run_support.hpp).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "cli_run_support.hpp"
#include "sim.hpp"
#include "sweep_runner.hpp"

namespace quadlab::run_cli {

namespace {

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

}  // namespace

void PrintList() {
  std::printf("scenarios:\n");
  for (const Scenario& s : Scenarios())
    std::printf("  %-14s %s (%g s)\n", s.id.c_str(), s.name.c_str(), s.duration);
  std::printf("controllers:\n");
  for (ControllerKind k : kAllControllers)
    std::printf("  %-14s %s\n", std::string(ControllerId(k)).c_str(),
                std::string(ControllerName(k)).c_str());
}

int RunSweepAndReport(const SimulateSpec& spec, const RunOptions& opt, const std::string& out) {
  const SimConfig& cfg = spec.config;
  const auto t0 = std::chrono::steady_clock::now();
  auto run = RunSimulateSweep(spec, opt.threads);
  if (!run) throw AsUsageError(run.error());
  const SweepOutcome& o = run.value();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::FILE* table = stdout;
  if (!out.empty() && !WriteOutput(out, SweepToJson(o.spec, o.members, o.envelope).dump(), &table))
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
                 std::string(kAxisNames[row.axis]).c_str(), row.metric, row.n, Cell(row.p5).c_str(),
                 Cell(row.p50).c_str(), Cell(row.p95).c_str());
  return 0;
}

int RunSingleAndReport(const SimulateSpec& spec, const RunOptions& opt, const std::string& out,
                       const std::string& format) {
  const SimConfig& cfg = spec.config;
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

}  // namespace quadlab::run_cli
