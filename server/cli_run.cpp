// `quadlab run`: the headless runner. Same core as the server; prints a metrics table.
#include "cli_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "sim.hpp"

namespace quadlab {

namespace {

void PrintMetricsTable(std::FILE* f, const std::vector<SeriesResult>& results) {
  std::fprintf(f, "%-9s %-6s %9s %9s %10s %10s %9s %10s %10s %10s\n", "vehicle", "axis",
               "rise[s]", "settle[s]", "overshoot%", "sse", "iae", "tv", "peak_dev", "recov[s]");
  auto num = [](double v, char* buf, std::size_t n) {
    if (std::isfinite(v))
      std::snprintf(buf, n, "%.4g", v);
    else
      std::snprintf(buf, n, "-");
    return buf;
  };
  for (const auto& r : results) {
    for (int a = 0; a < 6; ++a) {
      const AxisMetrics& m = r.metrics[a];
      char b[8][32];
      std::fprintf(f, "%-9s %-6s %9s %9s %10s %10s %9s %10s %10s %10s\n",
                   std::string(ControllerId(r.kind)).c_str(), std::string(kAxisNames[a]).c_str(),
                   num(m.rise_time, b[0], 32), num(m.settling_time, b[1], 32),
                   num(m.overshoot, b[2], 32), num(m.steady_state_error, b[3], 32),
                   num(m.iae, b[4], 32), num(m.tv, b[5], 32), num(m.peak_deviation, b[6], 32),
                   num(m.recovery_time, b[7], 32));
    }
  }
}

}  // namespace

int RunMain(const std::vector<std::string>& args) {
  SimConfig cfg;
  double duration = -1;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      return args[++i];
    };
    if (a == "--scenario") cfg.scenario = value();
    else if (a == "--duration") duration = std::stod(value());
    else throw std::invalid_argument("unknown option " + a);
  }
  Simulation sim(cfg);
  if (duration < 0) duration = sim.scenario().duration;
  auto results = RunBatch(sim, duration);
  PrintMetricsTable(stdout, results);
  return 0;
}

}  // namespace quadlab
