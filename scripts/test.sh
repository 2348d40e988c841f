#!/usr/bin/env bash
# Installs what is missing (including Chromium and clang for the browser tests and the fuzzer),
# builds, and runs every test through ctest:
#   1. Release build (build/): the browser tests against the Release binary; the benchmarks
#      are built
#   2. the mutation check: every mutation of scripts/mutants.py still applies (--check)
#   3. the core and server tests under AddressSanitizer + UndefinedBehaviorSanitizer
#      (build-asan/), then a slice of the mutation check's CI subset in that build (a 100 s
#      budget), the server tests under ThreadSanitizer (build-tsan/)
#   4. a bounded 30 s libFuzzer run over the request decoders (build-fuzz/, clang)
# QUADLAB_TEST_FAST=1 instead builds everything in Release and runs every test there (unit,
# server, browser): the quick loop while working, no sanitizers.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" --test
cd "$ROOT"
status=0
if [[ "${QUADLAB_TEST_FAST:-0}" == 1 ]]; then
  # Everything in the Release build: unit, server and browser tests.
  cmake -S . -B build -DQUADLAB_UNIT_TESTS=ON >/dev/null
  cmake --build build -j2
  ctest --test-dir build --output-on-failure --timeout 600 || status=1
else
  # The Release build runs the browser tests (and builds the benchmarks); the unit and server
  # tests are built and run under the sanitizers below, not twice (docs/testing.md). The browser
  # tests run two at a time: 318 s against 330 s one at a time (Chromium computes, so little is
  # saved); this is the form the last fresh-clone run verified.
  echo "== Release: browser tests"
  cmake -S . -B build -DQUADLAB_UNIT_TESTS=OFF >/dev/null
  cmake --build build -j2
  ctest --test-dir build -L '^browser$' -j2 --output-on-failure --timeout 600 || status=1
  # Every mutation of scripts/mutants.py must still apply (seconds, no build). A slice of the
  # CI subset is run after the ASan tests, within a time budget (below); run the whole subset
  # (scripts/mutants.sh --ci), or the whole list, before landing a change to guarded code.
  echo "== mutation check: every mutation still applies"
  scripts/mutants.sh --check || status=1

  # The checking builds at -O1 -g1 (line tables only), asserts on: ASan's recommended level, and
  # at -O2 -g GCC 12 took over 25 min for the ASan build alone on 2 cores (docs/testing.md has
  # the measured stage times).
  SAN_OPT="-O1 -g1"
  # The sanitized tests run two at a time (-j2): they wait on sockets and timers more than they
  # compute. Those with wall-clock thresholds (docs/testing.md, "Wall-clock thresholds") run
  # after them, one at a time: two at once starved Faults.ClientThatStopsReading...'s heavy
  # session under TSan (21 frames in 4 s).
  TIMED='^(Faults|ServerLimits|SlowClients|BatchShutdown|BatchCancel|StoreStressTest|StoreCrashTest)[.]|^ServerTest[.](FramesAt60Hz|ConcurrentStreams)|^ValuesTest[.]TimeScale|^HistoryTest[.]Autosaves'
  sanitized_ctest() {  # build dir, label regex, per-test timeout[, tests to leave out]
    local rc=0
    local skip="$TIMED${4:+|$4}"
    ctest --test-dir "$1" -L "$2" -E "$skip" -j2 --output-on-failure --timeout "$3" || rc=1
    ctest --test-dir "$1" -L "$2" -R "$TIMED" --output-on-failure --timeout "$3" || rc=1
    return $rc
  }
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer: core and server tests"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$SAN_OPT" \
        "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$SAN_OPT" -DQUADLAB_SANITIZE=ON -DQUADLAB_BENCH=OFF >/dev/null
  cmake --build build-asan -j2 --target core_tests server_tests
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    sanitized_ctest build-asan '^(core|server)$' 600 || status=1

  # A slice of the CI subset, in place in the ASan build (its objects are there already): the
  # core mutations only (one rebuilds a unity batch of src/ and relinks core_tests, about
  # 50-150 s; a server one took 200 s), starting at an index picked by the commit, none started
  # that would end after 100 s: one per run as measured, the next commits start elsewhere.
  echo "== mutation check: a slice of the CI subset (100 s budget)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
    scripts/mutants.sh --in-place build-asan --ci --binary core_tests --budget 100 \
      --rotate "$(git rev-parse HEAD 2>/dev/null || date +%F)" --leave-build-stale || status=1

  # The golden tests compare bytes of single-threaded runs (64 s under TSan, the longest test);
  # they run under ASan above, and the threads they touch (the sweep runner) have tests of their
  # own here.
  echo "== ThreadSanitizer: server tests"
  cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$SAN_OPT" \
        "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$SAN_OPT" -DQUADLAB_TSAN=ON -DQUADLAB_BENCH=OFF >/dev/null
  cmake --build build-tsan -j2 --target server_tests
  TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$ROOT/tests/tsan.supp" \
    sanitized_ctest build-tsan '^server$' 900 '^GoldenTest[.]' || status=1

  echo "== libFuzzer: request decoders, 30 s"
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$SAN_OPT" -DQUADLAB_FUZZ=ON -DQUADLAB_BENCH=OFF >/dev/null
  cmake --build build-fuzz -j2 --target decode_fuzz
  ctest --test-dir build-fuzz -L '^fuzz$' --output-on-failure || status=1
fi
exit $status
