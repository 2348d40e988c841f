#!/usr/bin/env python3
"""QuadLab's own mutation check (docs/testing.md).

Each mutation is a replacement of unique code text (so it survives code moving between files
or around in one): it is applied to a scratch copy of the tree, the copy is rebuilt
incrementally in one persistent scratch build (build-mutants/), the tests that guard the
behaviour run, and the text is restored. A mutation is

  killed    the tests fail (or time out),
  survived  the tests pass: a behaviour no test checks,
  stale     its text is no longer in the file exactly once (the code changed: update it),
  invalid   it does not compile.

Only "killed" counts; the run fails unless every selected mutation is killed. Timing-sensitive
tests (wall-clock thresholds, TIMING below) are never run for a mutation: their failure would
not be a kill.

  scripts/mutants.sh                 every mutation (about 20 min on 2 cores)
  scripts/mutants.sh --ci            the CI subset (marked ci=True; a few minutes)
  scripts/mutants.sh --only a,b      the named ones
  scripts/mutants.sh --list          list them
  scripts/mutants.sh --check         only check that every mutation still applies (no build)
  scripts/mutants.sh --in-place DIR  mutate the tree itself and rebuild in DIR (an existing
                                     Release build, e.g. build/): what CI does, to skip the
                                     scratch build's first full compile. The original text is
                                     journalled in DIR/mutants-journal and restored on exit,
                                     on a signal, and by the next run if one was killed.
  --budget S --rotate KEY            what CI runs (scripts/test.sh): the CI subset from an
                                     index picked by KEY (the commit), none started that
                                     would end after S seconds; the ones not reached are
                                     listed, and the next commits start elsewhere.
"""
import json
import signal
import argparse
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Tests with wall-clock thresholds (docs/testing.md lists them): never part of a kill.
TIMING = [
    "Faults.*",
    "ServerTest.FramesAt60HzWithIncreasingIdAndWallClockTime",
    "ServerTest.StatusEventOnPauseAndStreamEndsOnDelete",
    "ServerTest.ConcurrentStreamsAllReceiveFrames",
    "ServerLimits.*",
    "ValuesTest.TimeScaleTwoRunsTwiceAsFast",
]

CORE, SERVER = "core_tests", "server_tests"
# Default test selections per binary (gtest filters): what a mutation there should trip.
CORE_ALL = "*"
SERVER_VALUES = "ValuesTest.*:HistoryRing.*:Codec*.*:SweepApi*.*:SweepRunner.*:CliRunTest.*"


def M(id, file, edits, binary=CORE, tests=None, ci=False, what=""):
    return dict(id=id, file=file, edits=edits, binary=binary,
                tests=tests or (CORE_ALL if binary == CORE else SERVER_VALUES), ci=ci, what=what)


MUTATIONS = [
    # ------------------------------------------------------------------ controllers
    M("smc-is-cascaded-pid", "src/controllers.cpp",
      [("impl_.emplace<SmcController>();", "impl_.emplace<CascadedPidController>();")],
      ci=True, what="the SMC vehicle flies the cascaded PID"),
    M("smc-no-switching-term", "src/controllers.cpp",
      [("const double wx = Rx + c.M * Switch(Sx, c.boundary) + c.lambda * Sx;",
        "const double wx = Rx + c.lambda * Sx;"),
       ("const double wy = Ry + c.M * Switch(Sy, c.boundary) + c.lambda * Sy;",
        "const double wy = Ry + c.lambda * Sy;")],
      ci=True, what="M sgn(S) dropped from the under-actuated law"),
    M("smc-boundary-ignored", "src/controllers.cpp",
      [("return w > 0 ? std::clamp(s / w, -1.0, 1.0) : Sign(s);", "return Sign(s);")],
      ci=True, what="sat(S/w) replaced by sgn(S)"),
    M("smc-no-lambda", "src/controllers.cpp",
      [("+ c.M * Switch(Sx, c.boundary) + c.lambda * Sx;", "+ c.M * Switch(Sx, c.boundary);"),
       ("+ c.M * Switch(Sy, c.boundary) + c.lambda * Sy;", "+ c.M * Switch(Sy, c.boundary);")],
      what="lambda S dropped from the under-actuated law"),
    M("smc-altitude-no-reaching", "src/controllers.cpp",
      [("c.eps1 * Switch(sz, c.boundary) + c.alpha1 * sz + c.k1 * dez", "c.k1 * dez")],
      what="altitude reaching law dropped"),
    M("td-skipped", "src/controllers.cpp",
      [("td.StepError(diff(td.v1 - r[i]), a.r, std::max(a.h0, h), h);",
        "td.v1 = r[i];\n    td.v2 = 0;")],
      ci=True, what="the TD passes the reference through (v1 = r)"),
    M("eso-beta3-zero", "src/adrc.cpp",
      [("double div1, double div2) {\n  const double fe = FalDiv(e, g.alpha1, g.delta, div1);\n"
        "  const double fe1 = FalDiv(e, g.alpha2, g.delta, div2);\n"
        "  const double z1n = z1 + h * (z2 - g.beta1 * e);\n"
        "  const double z2n = z2 + h * (z3 - g.beta2 * fe + g.b0 * u);\n"
        "  const double z3n = z3 + h * (-g.beta3 * fe1);",
        "double div1, double div2) {\n  const double fe = FalDiv(e, g.alpha1, g.delta, div1);\n"
        "  const double fe1 = FalDiv(e, g.alpha2, g.delta, div2);\n"
        "  const double z1n = z1 + h * (z2 - g.beta1 * e);\n"
        "  const double z2n = z2 + h * (z3 - g.beta2 * fe + g.b0 * u);\n"
        "  const double z3n = z3 + 0 * h * (-g.beta3 * fe1);")],
      what="the ESO's z3 never moves (beta3 = 0) in the controller's ESO"),
    M("eso-no-b0u", "src/adrc.cpp",
      [("double div1, double div2) {\n  const double fe = FalDiv(e, g.alpha1, g.delta, div1);\n"
        "  const double fe1 = FalDiv(e, g.alpha2, g.delta, div2);\n"
        "  const double z1n = z1 + h * (z2 - g.beta1 * e);\n"
        "  const double z2n = z2 + h * (z3 - g.beta2 * fe + g.b0 * u);",
        "double div1, double div2) {\n  const double fe = FalDiv(e, g.alpha1, g.delta, div1);\n"
        "  const double fe1 = FalDiv(e, g.alpha2, g.delta, div2);\n"
        "  const double z1n = z1 + h * (z2 - g.beta1 * e);\n"
        "  const double z2n = z2 + h * (z3 - g.beta2 * fe);")],
      what="the ESO ignores the input b0 u"),
    M("eso-error-sign", "src/controllers.cpp",
      [("eso.StepErrorDiv(diff(eso.z1 - y[i]), u_prev_[i]",
        "eso.StepErrorDiv(diff(y[i] - eso.z1), u_prev_[i]")],
      what="the ESO's error sign flipped"),
    M("adrc-law-without-z3", "src/controllers.cpp",
      [(": (u0 - eso.z3) / a.eso.b0;", ": u0 / a.eso.b0;")],
      ci=True, what="z3 dropped from Han's control law"),
    M("adrc-printed-law-ignored", "src/controllers.cpp",
      [("p.adrc_printed_law != 0 ? u0 - eso.z3 / a.eso.b0", "false ? u0 - eso.z3 / a.eso.b0")],
      what="adrc.printed_law = 1 does nothing"),
    M("nlsef-no-k2", "src/controllers.cpp",
      [("const double e1 = diff(td.v1 - eso.z1), e2 = td.v2 - eso.z2;",
        "const double e1 = diff(td.v1 - eso.z1), e2 = 0.0 * (td.v2 - eso.z2);")],
      what="the NLSEF loses its rate term"),
    M("eso-fed-command-not-applied", "src/sim.cpp",
      [("v.controller.Applied(v.out.u);", "")],
      what="with rotor limits the ESO sees the command, not the applied input"),
    M("ladrc-ignores-z3", "src/controllers.cpp",
      [("u[i] = Finite((u0 - eso.z3) / a.b0);", "u[i] = Finite(u0 / a.b0);")],
      what="the LADRC baseline does not compensate"),
    M("fal-linear-region-ignored", "src/adrc.cpp",
      [("  if (delta > 0 && ae <= delta) return e / div;\n", "")],
      what="fal without its linear region near 0"),
    M("fhan-sign", "src/adrc.cpp",
      [("return -r * (a / d - Sign(a)) * sa - r * Sign(a);",
        "return r * (a / d - Sign(a)) * sa - r * Sign(a);")],
      what="Han's fhan with a sign error"),
    M("pid-no-integral", "src/controllers.cpp",
      [("return g.kp * e + g.ki * integral + g.kd * de;\n}", "return g.kp * e + g.kd * de;\n}")],
      what="the PID integral term dropped"),
    M("inverse-roll-sign", "src/controllers.cpp",
      [("roll_d = std::asin(std::clamp((axp * spsi - ayp * cpsi) / u1, -1.0, 1.0));",
        "roll_d = std::asin(std::clamp((axp * spsi + ayp * cpsi) / u1, -1.0, 1.0));")],
      what="the robust inverse's roll equation"),
    M("tilt-clamp-dropped", "src/controllers.cpp",
      [("    roll_d = std::clamp(roll_d, -op.tilt_max, op.tilt_max);\n", "")],
      what="no tilt clamp on the desired roll"),
    # ------------------------------------------------------------------ plant
    M("plant-no-drag-x", "src/model.cpp",
      [("- kK * pp.K1 * s.vx / m + d.x;", "+ d.x;")], what="no x drag in Eq. 1"),
    M("plant-inertia-error-ignored", "src/model.cpp",
      [("const double k = 1.0 + pp.dI;  // true / nominal inertia",
        "const double k = 1.0;  // true / nominal inertia")],
      what="the 5 % inertia error of paper 4.2 has no effect"),
    M("rotor-limits-no-clamp", "src/model.cpp",
      [("for (double& f : F) f = std::clamp(f, 0.0, pp.f_max);", "")],
      what="rotor thrusts unclamped"),
    # ------------------------------------------------------------------ disturbances
    M("dist-step-magnitude", "src/disturbances.cpp",
      [("        v = s.magnitude;\n        break;", "        v = 0.5 * s.magnitude;\n        break;")],
      what="a step of half its magnitude"),
    M("dist-impulse-not-per-step", "src/disturbances.cpp",
      [("v = since < 0.5 * h ? s.magnitude / h : 0.0;", "v = since < 0.5 * h ? s.magnitude : 0.0;")],
      what="an impulse not divided by the step"),
    M("dist-gust-shape", "src/disturbances.cpp",
      [("v = 0.5 * s.magnitude * (1 - std::cos(2 * std::numbers::pi * since / s.duration));",
        "v = s.magnitude;")],
      what="a gust as a plain step"),
    M("dist-sine-frequency", "src/disturbances.cpp",
      [("std::sin(2 * std::numbers::pi * s.frequency * since)",
        "std::sin(std::numbers::pi * s.frequency * since)")],
      what="a sine at half its frequency"),
    M("dist-noise-half-hold", "src/disturbances.cpp",
      [("std::floor(std::max(since, 0.0) / s.sample_time + 1e-9));\n        if (!a.noise_valid",
        "std::floor(std::max(since, 0.0) / (0.5 * s.sample_time) + 1e-9));\n        if (!a.noise_valid")],
      what="noise resampled twice per sample_time, not held for it"),
    M("dist-dryden-white", "src/disturbances.cpp",
      [("const double phi = std::exp(-s.sample_time / s.tau);", "const double phi = 0;")],
      what="Dryden turbulence without its correlation"),
    M("dist-onset-missed", "src/disturbances.cpp",
      [("if (since >= -0.5 * h && since < 0.5 * h) return true;", "if (false) return true;")],
      what="no disturbance onset: peak deviation and recovery never measured"),
    # ------------------------------------------------------------------ metrics
    M("metric-rise-20-percent", "src/metrics.hpp",
      [("if (std::isnan(t10_) && frac >= 0.1) t10_ = t;",
        "if (std::isnan(t10_) && frac >= 0.2) t10_ = t;")],
      what="rise time from 20 % instead of 10 %"),
    M("metric-settling-from-t0", "src/metrics.cpp",
      [("m.settling_time = t_out_band_ - t0_;", "m.settling_time = t_out_band_;")],
      what="settling time not relative to the segment start"),
    M("metric-overshoot-percent", "src/metrics.cpp",
      [("((y_ext_ - y0_) / step_ - 1.0) * 100.0", "((y_ext_ - y0_) / step_ - 1.0)")],
      what="overshoot as a fraction, not %"),
    M("metric-iae-squared", "src/metrics.hpp",
      [("iae_ += ae * h;", "iae_ += ae * ae * h;")], what="IAE integrates e^2"),
    M("metric-tv-signed", "src/metrics.hpp",
      [("tv_ += std::fabs(u - u_last_);", "tv_ += u - u_last_;")],
      what="total variation without the absolute value"),
    M("metric-recovery-from-onset", "src/metrics.cpp",
      [("m.error_recovery_time = t_out_recovery_ - t_dist_;", "m.error_recovery_time = t_out_recovery_;")],
      what="recovery time not relative to the onset"),
    M("metric-peak-before-onset", "src/metrics.cpp",
      [("  t_dist_ = t;\n  peak_ = 0;", "  t_dist_ = t;")],
      what="the peak deviation keeps what came before the disturbance"),
    # ------------------------------------------------------------------ parameter table
    M("params-no-range-check", "src/params.cpp",
      [("} else if (value < info->min || value > info->max) {", "} else if (false) {")],
      what="out-of-range values accepted"),
    M("params-no-integer-check", "src/params.cpp",
      [("} else if (info->kind != ParamKind::kReal && value != std::floor(value)) {",
        "} else if (false) {")],
      what="0.5 accepted for a boolean"),
    M("params-partial-apply", "src/params.cpp",
      [("  if (!errors.empty()) return errors;\n  for (const auto& [key, value] : patch)",
        "  for (const auto& [key, value] : patch)")],
      what="a bad patch half-applies"),
    # ------------------------------------------------------------------ sweeps
    M("sweep-percentile-rank-off-by-one", "src/sweep.cpp",
      [("const auto lo = static_cast<std::size_t>(std::floor(pos));",
        "const auto lo = static_cast<std::size_t>(std::ceil(pos));")],
      ci=True, what="envelope and summary percentiles one rank off (one function since issue 11)"),
    M("sweep-seeds-all-equal", "src/sweep.cpp",
      [("m.seed = s.config.seed + index % per_set;", "m.seed = s.config.seed;")],
      what="every Monte Carlo member with the same seed"),
    M("sweep-summary-unsorted", "src/sweep.cpp",
      [("std::sort(vals.begin(), vals.end());\n        r.p5", "r.p5")],
      binary=SERVER, what="summary percentiles read from the unsorted values"),
    # ------------------------------------------------------------------ encoders and pacing
    M("frame-roll-pitch-swapped", "server/wire/codec.cpp",
      [('{"roll", Num(s.roll)}, {"pitch", Num(s.pitch)}',
        '{"roll", Num(s.pitch)}, {"pitch", Num(s.roll)}')],
      binary=SERVER, ci=True, what="roll and pitch swapped in the frame's state"),
    M("frame-input-u2-u3-swapped", "server/wire/codec.cpp",
      [('{"u2", Num(v.out.u.u2)},\n                   {"u3", Num(v.out.u.u3)}',
        '{"u2", Num(v.out.u.u3)},\n                   {"u3", Num(v.out.u.u2)}')],
      binary=SERVER, what="u2 and u3 swapped in the frame"),
    M("frame-z3-is-z2", "server/wire/codec.cpp",
      [('{"eso_z3", Num(ai.eso_z3)}', '{"eso_z3", Num(ai.eso_z2)}')],
      binary=SERVER, what="the frame's z3 is z2"),
    M("metrics-rise-settling-swapped", "src/metrics.hpp",
      [('{"rise_time", &AxisMetrics::rise_time},\n    {"settling_time", &AxisMetrics::settling_time},',
        '{"rise_time", &AxisMetrics::settling_time},\n    {"settling_time", &AxisMetrics::rise_time},')],
      binary=SERVER, ci=True, what="rise and settling time swapped in the metrics JSON"),
    M("csv-roll-pitch-swapped", "server/wire/codec.cpp",
      [("AppendCsvNumber(out, SampleValue(s, c));",
        "AppendCsvNumber(out, SampleValue(s, c == 7 ? 8 : c == 8 ? 7 : c));")],
      binary=SERVER, ci=True, what="roll and pitch columns swapped in the CSV"),
    M("series-columns-swapped", "src/sim.cpp",
      [('QL_COL("roll", s.s.roll),\n    QL_COL("pitch", s.s.pitch),',
        'QL_COL("roll", s.s.pitch),\n    QL_COL("pitch", s.s.roll),')],
      binary=SERVER, what="roll and pitch swapped in the core's column table"),
    M("time-scale-ignored", "server/live/session.cpp",
      [("budget_ += std::min(wall, opt_.max_catchup) * time_scale_;",
        "budget_ += std::min(wall, opt_.max_catchup);")],
      binary=SERVER, tests="ValuesTest.TimeScaleTwoRunsTwiceAsFast", ci=True,
      what="time_scale does not change the pacing"),
    M("history-ring-unbounded", "server/live/session.cpp",
      [("while (h.size() > history_cap_) h.pop_front();", "")],
      binary=SERVER, tests="HistoryRing.*", what="the history never drops old samples"),
]

# time-scale-ignored is guarded by a wall-clock test (a ratio of two sessions' pacing over the
# same window, retried): it is the one timing test run for a mutation, by name.
for m in MUTATIONS:
    m.setdefault("allow_timing", m["id"] == "time-scale-ignored")


def log(*a):
    print(*a, flush=True)


def tracked_files():
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return [f for f in out.splitlines() if f and os.path.isfile(os.path.join(ROOT, f))]


def sync_tree(tree):
    """Copies the repository's files into the scratch tree, touching only files that differ."""
    changed = 0
    for f in tracked_files():
        src, dst = os.path.join(ROOT, f), os.path.join(tree, f)
        with open(src, "rb") as fh:
            data = fh.read()
        if os.path.exists(dst):
            with open(dst, "rb") as fh:
                if fh.read() == data:
                    continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(dst, "wb") as fh:
            fh.write(data)
        changed += 1
    return changed


def apply(tree, m):
    """Applies m's edits to the scratch tree; returns (original text, None) or (None, why)."""
    path = os.path.join(tree, m["file"])
    if not os.path.exists(path):
        return None, "file %s is gone" % m["file"]
    with open(path) as fh:
        text = fh.read()
    new = text
    for old, rep in m["edits"]:
        n = new.count(old)
        if n != 1:
            return None, "%r found %d times in %s" % (old[:60], n, m["file"])
        new = new.replace(old, rep)
    with open(path, "w") as fh:
        fh.write(new)
    return text, None


def restore(tree, m, text):
    with open(os.path.join(tree, m["file"]), "w") as fh:
        fh.write(text)


def recover(journal):
    """Restores a file a killed --in-place run left mutated."""
    if not os.path.exists(journal):
        return
    with open(journal) as jf:
        j = json.load(jf)
    with open(j["file"], "w") as fh:
        fh.write(j["text"])
    os.remove(journal)
    log("mutants: restored %s, left mutated by an interrupted run" % j["file"])


def build(bdir, target, timeout=1800):
    r = subprocess.run(["cmake", "--build", bdir, "-j", os.environ.get("QUADLAB_JOBS", "2"),
                        "--target", target], capture_output=True, text=True, timeout=timeout)
    return r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def gtest_filter(m):
    neg = "" if m["allow_timing"] else "-" + ":".join(TIMING)
    return m["tests"] + (neg if "-" not in m["tests"] else "")


def run_tests(bdir, m, timeout):
    exe = os.path.join(bdir, "tests", m["binary"])
    try:
        r = subprocess.run([exe, "--gtest_filter=" + gtest_filter(m), "--gtest_brief=1"],
                           capture_output=True, text=True, timeout=timeout,
                           cwd=os.path.join(bdir, "tests"))
    except subprocess.TimeoutExpired:
        return "timeout", ""
    failed = [l.split("]", 1)[1].strip().split(" ")[0] for l in r.stdout.splitlines()
              if l.startswith("[  FAILED  ]") and "listed below" not in l and "," not in l]
    if r.returncode == 0:
        return "pass", ""
    return "fail", " ".join(sorted(set(failed)))[:200]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--ci", action="store_true", help="only the CI subset")
    ap.add_argument("--only", help="comma-separated mutation ids")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--check", action="store_true", help="check that every mutation applies")
    ap.add_argument("--build-dir", default=os.path.join(ROOT, "build-mutants"))
    ap.add_argument("--timeout", type=int, default=600, help="per test run, seconds")
    ap.add_argument("--in-place", metavar="DIR", help="mutate the tree itself, build in DIR")
    ap.add_argument("--binary", metavar="NAME",
                    help="only the mutations guarded by this test binary (core_tests, "
                         "server_tests)")
    ap.add_argument("--budget", type=float, metavar="S",
                    help="start no mutation that would end after S seconds (the first always "
                         "runs; the rest: not run, listed)")
    ap.add_argument("--rotate", metavar="KEY",
                    help="start the selection at an index picked by KEY (e.g. the commit id), "
                         "so that runs with a budget cover the whole selection in turn")
    ap.add_argument("--leave-build-stale", action="store_true",
                    help="do not rebuild DIR at the end (it then holds the last mutant's "
                         "objects: for a throwaway build such as CI's)")
    a = ap.parse_args()

    sel = MUTATIONS
    if a.ci:
        sel = [m for m in sel if m["ci"]]
    if a.only:
        want = a.only.split(",")
        unknown = [w for w in want if w not in {m["id"] for m in MUTATIONS}]
        if unknown:
            log("mutants: unknown mutation(s): " + ", ".join(unknown))
            return 2
        sel = [m for m in MUTATIONS if m["id"] in want]
    if a.binary:
        sel = [m for m in sel if m["binary"] == a.binary]
        if not sel:
            log("mutants: no selected mutation is guarded by %s" % a.binary)
            return 2
    if a.rotate and sel:
        import hashlib
        k = int(hashlib.sha256(a.rotate.encode()).hexdigest(), 16) % len(sel)
        sel = sel[k:] + sel[:k]
    if a.list:
        for m in sel:
            log("%-34s %-24s %-12s %s%s" % (m["id"], m["file"], m["binary"], m["what"],
                                           "  [ci]" if m["ci"] else ""))
        log("%d mutations (%d in the CI subset)" % (len(sel), sum(m["ci"] for m in sel)))
        return 0
    if a.check:
        bad = 0
        for m in sel:
            with open(os.path.join(ROOT, m["file"])) as fh:
                text = fh.read()
            for old, _ in m["edits"]:
                if text.count(old) != 1:
                    log("stale: %s: %r found %d times in %s" % (m["id"], old[:60],
                                                                 text.count(old), m["file"]))
                    bad += 1
        log("mutants --check: %d of %d apply" % (len(sel) - bad, len(sel)))
        return 1 if bad else 0

    t_start = time.time()
    journal = None
    if a.in_place:
        tree, bdir = ROOT, os.path.abspath(a.in_place)
        if not os.path.exists(os.path.join(bdir, "CMakeCache.txt")):
            log("mutants: %s is not a configured build directory" % bdir)
            return 2
        journal = os.path.join(bdir, "mutants-journal")
        recover(journal)
    else:
        tree = os.path.join(a.build_dir, "tree")
        bdir = os.path.join(a.build_dir, "build")
        os.makedirs(tree, exist_ok=True)
        log("mutants: syncing %s (%d files changed)" % (tree, sync_tree(tree)))
        if not os.path.exists(os.path.join(bdir, "CMakeCache.txt")):
            # No unity build: a mutation edits one file, and rebuilding only that file is the
            # point of the persistent scratch build (a unity batch is 8 files).
            subprocess.run(["cmake", "-S", tree, "-B", bdir, "-DCMAKE_BUILD_TYPE=Release",
                            "-DQUADLAB_BENCH=OFF", "-DQUADLAB_UNITY=OFF"], check=True,
                           capture_output=True)
    # A signal restores the file being mutated (the finally below) before the script exits.
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda n, f: sys.exit(128 + n))
    binaries = sorted({m["binary"] for m in sel})
    # The unmutated tree must build and pass every selected test run: else nothing is measured.
    for b in binaries:
        ok, out = build(bdir, b)
        if not ok:
            log("mutants: the unmutated tree does not build:\n" + out)
            return 1
    log("mutants: baseline built (%.0f s)" % (time.time() - t_start))

    # The unmutated tests of a mutation run just before it (with a budget, only those of the
    # mutations that run): a mutation is measured only against tests that pass without it.
    seen = set()
    results, not_run = [], []
    for m in sel:
        # (The first always runs; a later one only if it would end within the budget, taking
        # the longest one so far as its cost.)
        if (a.budget is not None and results and
                time.time() - t_start + max(r[3] for r in results) > a.budget):
            not_run.append(m)
            continue
        key = (m["binary"], gtest_filter(m))
        if key not in seen:
            seen.add(key)
            st, failed = run_tests(bdir, m, a.timeout)
            if st != "pass":
                log("mutants: unmutated tests fail for %s (%s): %s" % (m["id"], m["tests"],
                                                                       failed))
                return 1
        t0 = time.time()
        if journal:  # the original text first, so that a killed run can be undone
            with open(os.path.join(tree, m["file"])) as fh:
                with open(journal, "w") as jf:
                    json.dump({"file": os.path.join(tree, m["file"]), "text": fh.read()}, jf)
        text, why = apply(tree, m)
        if text is None:
            results.append((m, "stale", why, 0))
            log("  %-34s stale    %s" % (m["id"], why))
            continue
        try:
            ok, out = build(bdir, m["binary"])
            if not ok:
                status, detail = "invalid", out.strip().splitlines()[-1] if out.strip() else ""
            else:
                st, failed = run_tests(bdir, m, a.timeout)
                status = "killed" if st in ("fail", "timeout") else "survived"
                detail = failed if st == "fail" else st
        finally:
            restore(tree, m, text)
            if journal and os.path.exists(journal):
                os.remove(journal)
        dt = time.time() - t0
        results.append((m, status, detail, dt))
        log("  %-34s %-8s %5.0f s  %s" % (m["id"], status, dt, detail))
    # Leave the build matching the tree.
    if a.leave_build_stale:
        log("mutants: %s left with the last mutant's objects (--leave-build-stale)" % bdir)
    else:
        for b in binaries:
            build(bdir, b)

    killed = sum(1 for r in results if r[1] == "killed")
    log("")
    log("mutation score: %d / %d killed (%.0f s)" % (killed, len(results), time.time() - t_start))
    for status in ("survived", "stale", "invalid"):
        ids = [r[0]["id"] for r in results if r[1] == status]
        if ids:
            log("  %s: %s" % (status, ", ".join(ids)))
    if not_run:
        log("  not run (budget of %.0f s spent): %s" % (a.budget,
                                                        ", ".join(m["id"] for m in not_run)))
    return 0 if killed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
