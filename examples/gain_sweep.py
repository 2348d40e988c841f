#!/usr/bin/env python3
"""Gain sweep through QuadLab's batch API (Python standard library only).

Runs one POST /api/simulate per gain value and prints the settling time and overshoot of an
axis per gain: the scripted-test use of the server.

    quadlab serve &                        # or any running server
    python3 examples/gain_sweep.py                          # pid.z.kp on z, paper-4.1
    python3 examples/gain_sweep.py --param adrc.roll.beta1 --values 10,30,90 --axis roll \\
        --scenario paper-4.2 --controllers pid-adrc,smc
"""

import argparse
import json
import sys
import urllib.error
import urllib.request


def simulate(base, body):
    req = urllib.request.Request(
        base + "/api/simulate",
        data=json.dumps(body).encode(),
        headers={"Content-Type": "application/json"},
        method="POST",
    )
    try:
        with urllib.request.urlopen(req, timeout=300) as resp:
            return json.load(resp)
    except urllib.error.HTTPError as e:
        err = json.load(e).get("error", {})
        sys.exit(f"HTTP {e.code} {err.get('code')}: {err.get('message')}")
    except urllib.error.URLError as e:
        sys.exit(f"cannot reach {base}: {e.reason} (is `quadlab serve` running?)")


def fmt(v, unit=""):
    return "-" if v is None else f"{v:.3f}{unit}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--param", default="pid.z.kp", help="parameter key to sweep")
    ap.add_argument("--values", default="1,2,4,8", help="comma-separated values")
    ap.add_argument("--axis", default="z", choices=["x", "y", "z", "roll", "pitch", "yaw"])
    ap.add_argument("--scenario", default="paper-4.1")
    ap.add_argument("--controllers", default="pid-adrc", help="comma-separated controller ids")
    ap.add_argument("--duration", type=float, default=20.0, help="seconds of simulated time")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    values = [float(v) for v in args.values.split(",") if v.strip()]
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    print(f"{args.scenario}: sweep {args.param}, metrics of axis {args.axis}, "
          f"{args.duration:g} s each")
    print(f"{'value':>10} {'controller':>10} {'settling [s]':>13} {'overshoot [%]':>14} "
          f"{'rise [s]':>9} {'IAE':>9}  status")
    for v in values:
        result = simulate(args.url, {
            "scenario": args.scenario,
            "controllers": controllers,
            "duration": args.duration,
            "seed": args.seed,
            "sample_period": 0.01,
            "params": {args.param: v},
        })
        for veh in result["vehicles"]:
            m = veh["metrics"][args.axis]
            print(f"{v:>10g} {veh['controller']:>10} {fmt(m['settling_time']):>13} "
                  f"{fmt(m['overshoot']):>14} {fmt(m['rise_time']):>9} {fmt(m['iae']):>9}  "
                  f"{result['status']}{'' if result['reason'] is None else ': ' + result['reason']}")


if __name__ == "__main__":
    main()
