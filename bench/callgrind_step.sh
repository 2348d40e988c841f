#!/bin/sh
# Repeatable instruction counts per closed-loop step (paper 4.1, 20 000 steps), C++ vs the C
# baseline, from valgrind's callgrind on the equivalence test. Usage: bench/callgrind_step.sh [build-dir]
set -eu
B=${1:-build-bench}
T=$B/bench/baseline_equivalence_test
OUT=$(mktemp)
valgrind --tool=callgrind --callgrind-out-file="$OUT" "$T" >/dev/null 2>&1
callgrind_annotate --inclusive=yes "$OUT" 2>/dev/null | awk '
  function n(s) { gsub(",", "", s); return s + 0 }
  /:qlc_step / { c = n($1) }
  /quadlab::Simulation::Step\(\)/ { sim = n($1) }
  /quadlab::AnyController::Update\(/ { ctl += n($1) }
  /quadlab::Rk4Step\(quadlab::PlantParams const&, quadlab::State const&, quadlab::Input const&/ { rk = n($1) }
  END {
    # the C loop runs in both tests (40 000 steps); Simulation and the bare step 20 000 each;
    # AnyController::Update is called in both C++ tests.
    printf "C baseline      %6.0f instructions/step\n", c / 40000
    printf "C++ bare step   %6.0f instructions/step (controller %.0f, called inline by Simulation: see below)\n", (ctl / 2 + rk) / 20000, ctl / 40000
    printf "Simulation::Step %6.0f instructions/step (one vehicle, paper 4.1)\n", sim / 20000
  }'
rm -f "$OUT"
