// Cost of the linear analysis (issue 16 §5: linearisation, poles and every response for one
// vehicle in <= 50 ms, so that it can rerun on every gain change). docs/performance.md.
//   build/bench/analysis_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include "analysis.hpp"

namespace {

using namespace quadlab;

OperatingPointSpec Hover() {
  OperatingPointSpec s;
  s.reference = {4, 3, 6, 0.785};
  return s;
}

Params Defaults() {
  Params p;
  p.smc.boundary = 0.1;  // sgn() has no linearisation
  return p;
}

// Everything POST /api/analyze computes per vehicle: equilibrium (Newton), linearisation,
// poles, 6 loops and 6 disturbance responses on 200 frequencies.
void Full(benchmark::State& st, ControllerKind k) {
  const Params p = Defaults();
  const AnalysisOptions opt;
  for (auto _ : st) benchmark::DoNotOptimize(Analyze(p, k, 0.001, Hover(), opt));
}
BENCHMARK_CAPTURE(Full, pid_adrc, ControllerKind::kPidAdrc)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Full, ladrc, ControllerKind::kLadrc)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Full, pid, ControllerKind::kPid)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Full, smc, ControllerKind::kSmc)->Unit(benchmark::kMillisecond);

// The parts, for pid-adrc (33 states).
void Equilibrium(benchmark::State& st) {
  const Params p = Defaults();
  for (auto _ : st)
    benchmark::DoNotOptimize(FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, Hover()));
}
BENCHMARK(Equilibrium)->Unit(benchmark::kMicrosecond);

void Linearisation(benchmark::State& st) {
  const Params p = Defaults();
  const OperatingPoint op = FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, Hover());
  for (auto _ : st) benchmark::DoNotOptimize(Linearize(p, ControllerKind::kPidAdrc, 0.001, op));
}
BENCHMARK(Linearisation)->Unit(benchmark::kMicrosecond);

void PolesOnly(benchmark::State& st) {
  const Params p = Defaults();
  const OperatingPoint op = FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, Hover());
  const LinearModel lm = Linearize(p, ControllerKind::kPidAdrc, 0.001, op);
  for (auto _ : st) benchmark::DoNotOptimize(Poles(lm));
}
BENCHMARK(PolesOnly)->Unit(benchmark::kMicrosecond);

void OneLoop(benchmark::State& st) {
  const Params p = Defaults();
  const OperatingPoint op = FindOperatingPoint(p, ControllerKind::kPidAdrc, 0.001, Hover());
  const LinearModel lm = Linearize(p, ControllerKind::kPidAdrc, 0.001, op);
  const auto w = LogGrid(0.01, 1000, static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(Loop(lm, 3, w));
}
BENCHMARK(OneLoop)->Arg(200)->Arg(2000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
