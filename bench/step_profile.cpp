// Runs N steps of one vehicle for instruction counting under callgrind (bench/callgrind_step.sh):
//   step_profile MODE SCENARIO CONTROLLER N
// MODE: sim (Simulation::Step), bare (AnyController::Update + ApplyActuatorLimits + Rk4Step,
// paper-4.1 reference) or c (the C baseline, pid-adrc only). Restarts every 20 s like
// core_bench. Prints a checksum so nothing is optimised away.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "baseline_c.h"
#include "baseline_c_params.hpp"
#include "sim.hpp"

using namespace quadlab;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s sim|bare|c SCENARIO CONTROLLER N\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  const auto kind = ParseControllerId(argv[3]);
  const long n = std::atol(argv[4]);
  if (!kind) return 2;
  double sum = 0;
  if (mode == "sim") {
    SimConfig cfg;
    cfg.scenario = argv[2];
    cfg.controllers = {*kind};
    Simulation sim(cfg);
    for (long k = 0; k < n; ++k) {
      if (sim.step_index() == 20000) sim.Reset();
      sim.Step();
      sum += sim.vehicles()[0].state.x;
    }
  } else if (mode == "bare") {
    const Params params;
    AnyController c(*kind);
    const Reference ref{4, 3, 6, 45 * M_PI / 180};
    State s{};
    c.Reset(params, s);
    for (long k = 0; k < n; ++k) {
      if (k % 20000 == 19999) {
        s = State{};
        c.Reset(params, s);
      }
      const AttitudeTrig tr = TrigOf(s);  // as Simulation::Step: shared with the first stage
      const Input u = ApplyActuatorLimits(params.plant, c.Update(params, s, tr, ref, 0.001).u);
      const State k1 = Derivative(params.plant, s, tr, u, Disturbance{});
      s = Rk4Step(params.plant, s, k1, u, Disturbance{}, 0.001);
      sum += s.x;
    }
  } else {
    const qlc_params p = BaselineParamsFrom(Params{}, Reference{4, 3, 6, 45 * M_PI / 180}, 0.001);
    qlc_vehicle v;
    qlc_reset(&v);
    for (long k = 0; k < n; ++k) {
      if (k % 20000 == 19999) qlc_reset(&v);
      qlc_step(&p, &v);
      sum += v.x[0];
    }
  }
  std::printf("%.17g\n", sum);
  return 0;
}
