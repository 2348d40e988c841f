// Core benchmarks (issue 6 item 1, issue 2 "Docs and benchmarks"): one closed-loop step per
// controller, the hand-written C baseline of the PID/ADRC step side by side, the full
// Simulation::Step, and whole 20 s paper runs. Numbers and commands: docs/performance.md.
//
// The step benchmarks fly paper 4.1 (rest at the origin -> [4, 3, 6], yaw 45 deg) and start
// over every 20 s of simulated time, so each figure is the mean over a whole flight, not over
// an idle hover; the C and C++ loops restart identically.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "baseline_c.h"
#include "baseline_c_params.hpp"
#include "sim.hpp"

namespace {

using namespace quadlab;

constexpr int kFlightSteps = 20000;  // 20 s at h = 1 ms
constexpr double kH = 0.001;

// AnyController::Update + ApplyActuatorLimits + Rk4Step: the bare closed-loop step, written as
// Simulation::Step does it (the attitude trig computed once for controller and first stage).
void CppStep(benchmark::State& st, ControllerKind kind) {
  const Params params;
  AnyController c(kind);
  const Reference ref{4, 3, 6, 45 * M_PI / 180};
  const Disturbance d{};
  State s{};
  c.Reset(params, s);
  int k = 0;
  for (auto _ : st) {
    if (++k == kFlightSteps) {
      k = 0;
      s = State{};
      c.Reset(params, s);
    }
    const AttitudeTrig tr = TrigOf(s);
    const Input u = ApplyActuatorLimits(params.plant, c.Update(params, s, tr, ref, kH).u);
    s = Rk4Step(params.plant, s, Derivative(params.plant, s, tr, u, d), u, d, kH);
    benchmark::DoNotOptimize(s);
  }
  st.counters["final_x"] = s.x;  // sanity: not optimised away, still flying
}

// The same PID/ADRC step in hand-written C (bench/baseline_c.c, -O2).
void CBaselineStep(benchmark::State& st) {
  const qlc_params p = BaselineParamsFrom(Params{}, Reference{4, 3, 6, 45 * M_PI / 180}, 0.001);
  qlc_vehicle v;
  qlc_reset(&v);
  int k = 0;
  for (auto _ : st) {
    if (++k == kFlightSteps) {
      k = 0;
      qlc_reset(&v);
    }
    qlc_step(&p, &v);
    benchmark::DoNotOptimize(v);
  }
  st.counters["final_x"] = v.x[0];
}

// Simulation::Step: reference, disturbance evaluation, controller, limits, RK4, f_true,
// metrics and divergence check, for one vehicle.
void SimStep(benchmark::State& st, ControllerKind kind, const char* scenario) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = {kind};
  Simulation sim(cfg);
  for (auto _ : st) {
    if (sim.step_index() == kFlightSteps) sim.Reset();
    benchmark::DoNotOptimize(sim.Step());
  }
  if (sim.diverged()) st.SkipWithError(sim.divergence_reason().c_str());
}

// A whole 20 s run through RunBatch (construction, 2001 samples, metrics), one vehicle; without
// the counterfactual twin (which doubles a run that has a disturbance onset, e.g. paper-4.2).
void Run20s(benchmark::State& st, ControllerKind kind, const char* scenario) {
  SimConfig cfg;
  cfg.scenario = scenario;
  cfg.controllers = {kind};
  for (auto _ : st) {
    Simulation sim(cfg);
    auto res = RunBatch(sim, 20.0, false);
    benchmark::DoNotOptimize(res.data());
  }
  st.SetItemsProcessed(st.iterations() * kFlightSteps);  // items/s = steps/s
}

const int kRegistered = [] {
  for (ControllerKind k : kAllControllers) {
    const std::string id(ControllerId(k));
    benchmark::RegisterBenchmark(("Step/cpp/" + id).c_str(), CppStep, k);
    if (k == ControllerKind::kPidAdrc)
      benchmark::RegisterBenchmark("Step/c-baseline/pid-adrc", CBaselineStep);
  }
  for (const char* sc : {"paper-4.1", "paper-4.2"})
    for (ControllerKind k : kAllControllers)
      benchmark::RegisterBenchmark(
          ("SimStep/" + std::string(sc) + "/" + std::string(ControllerId(k))).c_str(), SimStep, k,
          sc);
  for (const char* sc : {"paper-4.1", "paper-4.2"})
    for (ControllerKind k : kAllControllers)
      benchmark::RegisterBenchmark(
          ("Run20s/" + std::string(sc) + "/" + std::string(ControllerId(k))).c_str(), Run20s, k, sc)
          ->Unit(benchmark::kMillisecond);
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
