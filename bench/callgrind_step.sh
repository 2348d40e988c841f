#!/bin/sh
# Repeatable instruction counts per step from valgrind's callgrind (wall-clock numbers on this
# shared machine are noisy). Each figure is (Ir of N = 20000 steps - Ir of N = 0) / 20000, so
# start-up is excluded. Usage: bench/callgrind_step.sh [build-dir | path/to/step_profile]
set -eu
B=${1:-build-bench}
P=$B/bench/step_profile
[ -x "$B" ] && [ -f "$B" ] && P=$B
ir() {
  out=$(mktemp)
  valgrind --tool=callgrind --callgrind-out-file="$out" "$P" "$@" >/dev/null 2>&1
  callgrind_annotate "$out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1 }'
  rm -f "$out"
}
per_step() {
  a=$(ir "$1" "$2" "$3" 0)
  b=$(ir "$1" "$2" "$3" 20000)
  echo $(( (b - a) / 20000 ))
}
printf "%-10s %-10s %-9s %s\n" mode scenario ctrl "instructions/step"
printf "%-10s %-10s %-9s %s\n" c paper-4.1 pid-adrc "$(per_step c paper-4.1 pid-adrc)"
for c in pid-adrc smc pid ladrc; do
  printf "%-10s %-10s %-9s %s\n" bare paper-4.1 $c "$(per_step bare paper-4.1 $c)"
done
for s in paper-4.1 paper-4.2; do
  for c in pid-adrc smc pid ladrc; do
    printf "%-10s %-10s %-9s %s\n" sim $s $c "$(per_step sim $s $c)"
  done
done
