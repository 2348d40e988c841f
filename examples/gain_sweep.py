#!/usr/bin/env python3
"""Gain sweep through QuadLab's batch API (Python standard library only).

Runs one POST /api/simulate per gain value and prints, per gain and controller, the step
metrics of an axis (settling time, overshoot, rise time), its IAE, and the disturbance metrics
(peak deviation and recovery time after the last disturbance onset): the scripted-test use of
the server.

    quadlab serve &                        # or any running server
    python3 examples/gain_sweep.py                          # pid.z.kp on z, paper-4.1
    python3 examples/gain_sweep.py --param adrc.roll.beta1 --values 10,30,90 --axis roll \\
        --scenario paper-4.2 --controllers pid-adrc,smc
    python3 examples/gain_sweep.py --url http://127.0.0.1:9000 ...   # another server

--url is the server's base URL (default http://127.0.0.1:8080, what `quadlab serve` uses).
A server that needs a token (docs/security.md) gets it from QUADLAB_TOKEN, sent as
`Authorization: Bearer`: QUADLAB_TOKEN=$(cat ~/.local/share/quadlab/token) python3 ...

Roll and pitch have no set-point step of their own: their references come from the position
loop and start at 0, so settling time, overshoot and rise time are "-" (not applicable) for them
in hover scenarios. What a sweep of an attitude gain changes shows in IAE and, in paper-4.2
(unit steps on the attitude channels at t = 10 s), in the peak deviation and recovery time.
"""

import argparse
import json
import math
import os
import sys
import urllib.error
import urllib.request


def simulate(base, body):
    headers = {"Content-Type": "application/json", "X-QuadLab-Source": "gain_sweep"}
    if os.environ.get("QUADLAB_TOKEN"):
        headers["Authorization"] = "Bearer " + os.environ["QUADLAB_TOKEN"]
    req = urllib.request.Request(
        base + "/api/simulate",
        data=json.dumps(body).encode(),
        headers=headers,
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
    ap.add_argument("--url", default="http://127.0.0.1:8080",
                    help="base URL of the QuadLab server (default %(default)s)")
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
    ang = args.axis in ("roll", "pitch", "yaw")
    dev = "peak [deg]" if ang else "peak [m]"
    print(f"{'value':>10} {'controller':>10} {'settling [s]':>13} {'overshoot [%]':>14} "
          f"{'rise [s]':>9} {'IAE':>9} {dev:>11} {'recovery [s]':>13}  status")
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
            peak = m.get("peak_deviation")
            if peak is not None and ang:
                peak = math.degrees(peak)
            print(f"{v:>10g} {veh['controller']:>10} {fmt(m['settling_time']):>13} "
                  f"{fmt(m['overshoot']):>14} {fmt(m['rise_time']):>9} {fmt(m['iae']):>9} "
                  f"{fmt(peak):>11} {fmt(m.get('recovery_time')):>13}  "
                  f"{result['status']}{'' if result['reason'] is None else ': ' + result['reason']}")


if __name__ == "__main__":
    main()
