#!/usr/bin/env python3
"""Statistics of series columns over a time window, from a `quadlab run` CSV on stdin or a file.

  build/quadlab run --duration 30 --out - --quiet | scripts/series_stats.py --from 25 roll pitch

prints, per vehicle and column: min, max, peak-to-peak and mean over [--from, --to]. Angles are
reported in degrees when --deg is given. Python standard library only.
"""
import argparse
import csv
import math
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("columns", nargs="+")
    ap.add_argument("--file", default="-")
    ap.add_argument("--from", dest="t0", type=float, default=-math.inf)
    ap.add_argument("--to", dest="t1", type=float, default=math.inf)
    ap.add_argument("--deg", action="store_true", help="scale values by 180/pi")
    a = ap.parse_args()
    f = sys.stdin if a.file == "-" else open(a.file, newline="")
    rows = csv.DictReader(f)
    missing = [c for c in a.columns if c not in (rows.fieldnames or [])]
    if missing:
        sys.exit(f"series_stats: unknown column(s) {', '.join(missing)}")
    k = 180 / math.pi if a.deg else 1.0
    acc = {}
    for r in rows:
        t = float(r["t"])
        if not (a.t0 <= t <= a.t1):
            continue
        for c in a.columns:
            if r[c] == "":
                continue
            acc.setdefault((r["controller"], c), []).append(float(r[c]) * k)
    print(f"{'vehicle':10} {'column':14} {'min':>12} {'max':>12} {'p2p':>12} {'mean':>12}")
    for (veh, c), v in acc.items():
        print(f"{veh:10} {c:14} {min(v):12.5g} {max(v):12.5g} {max(v) - min(v):12.5g} {sum(v) / len(v):12.5g}")


if __name__ == "__main__":
    main()
