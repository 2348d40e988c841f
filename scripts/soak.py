#!/usr/bin/env python3
"""Mixed soak of `quadlab serve` (issue 12, item 8): memory over time under the "heavier mix".

  nice -n 10 scripts/soak.py --quadlab build/quadlab --minutes 30 --out soak.csv

starts the server on a free loopback port (its own temporary --data folder), then runs at once:
  - 25 SSE readers on the default session (frames counted, seq checked to never go back),
  - 10 PATCHes a second of the default session's gains, a disturbance every 5 s (cleared every
    minute), a control action every 10 s (time_scale 2, 1, pause + resume),
  - a batch run (POST /api/simulate, two controllers, 20 s: a ~5 MB answer) every 2 s,
  - a 100-member sweep every 20 s, the history as CSV every 10 s,
  - a session created and deleted every 2 s,
and samples the server's RSS, threads and open fds from /proc every --every seconds. Prints a
table and writes it as CSV (--out). Exit status 1 if any request failed (a 5xx, a refused
connection, a seq going back) or the server did not exit with 0 after SIGTERM, else 0.
A leak check (LeakSanitizer replaces malloc in the uninstrumented server and reports leaks at
its exit, on stderr):
  scripts/soak.py --minutes 3 --server-env LD_PRELOAD=/usr/lib/x86_64-linux-gnu/liblsan.so.0 Python standard library only. A benchmark, not a test.
"""
import argparse
import http.client
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time

ERRORS = []
COUNTS = {}
LOCK = threading.Lock()
STOP = threading.Event()


def note(kind, ok=True, what=""):
    with LOCK:
        COUNTS[kind] = COUNTS.get(kind, 0) + 1
        if not ok and len(ERRORS) < 50:
            ERRORS.append(f"{kind}: {what}")


def request(port, method, path, body=None, timeout=120):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        headers = {"Content-Type": "application/json"} if body is not None else {}
        c.request(method, path, body=None if body is None else json.dumps(body), headers=headers)
        r = c.getresponse()
        data = r.read()
        return r.status, data
    finally:
        c.close()


def every(period, fn):
    def loop():
        nxt = time.monotonic()
        while not STOP.is_set():
            try:
                fn()
            except Exception as e:  # a refused or broken connection counts as a failure
                note(fn.__name__, False, repr(e))
            nxt += period
            STOP.wait(max(0.0, nxt - time.monotonic()))
    t = threading.Thread(target=loop, daemon=True)
    t.start()
    return t


def sse_reader(port, frames):
    idx = len(frames)
    frames.append(0)
    last_seq = -1
    while not STOP.is_set():
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
            c.request("GET", "/api/sessions/default/events")
            r = c.getresponse()
            if r.status != 200:
                note("sse", False, f"status {r.status}")
                STOP.wait(1)
                continue
            buf = b""
            while not STOP.is_set():
                chunk = r.read1(65536)
                if not chunk:
                    break
                buf += chunk
                while b"\n\n" in buf:
                    ev, buf = buf.split(b"\n\n", 1)
                    if ev.startswith(b"event: frame"):
                        m = re.search(rb'"seq":(\d+)', ev)
                        if m:
                            seq = int(m.group(1))
                            if seq < last_seq:
                                note("sse", False, f"seq {seq} after {last_seq}")
                            last_seq = seq
                        frames[idx] += 1
            c.close()
        except Exception as e:
            if not STOP.is_set():
                note("sse", False, repr(e))
                STOP.wait(1)


def proc_stats(pid):
    rss = hwm = threads = 0
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1]) / 1024
            elif line.startswith("VmHWM:"):
                hwm = int(line.split()[1]) / 1024
            elif line.startswith("Threads:"):
                threads = int(line.split()[1])
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    return rss, hwm, threads, fds


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quadlab", default="build/quadlab")
    ap.add_argument("--minutes", type=float, default=30)
    ap.add_argument("--every", type=float, default=30, help="seconds between samples")
    ap.add_argument("--readers", type=int, default=25)
    ap.add_argument("--out", default="", help="CSV file of the samples")
    ap.add_argument("--port", type=int, default=0, help="use a running server on this port instead")
    ap.add_argument("--pid", type=int, default=0, help="its process id (with --port)")
    ap.add_argument("--server-env", action="append", default=[], metavar="NAME=VALUE",
                    help="environment of the server only (repeatable), e.g. LD_PRELOAD=...")
    a = ap.parse_args()

    proc = None
    if a.port:
        port, pid = a.port, a.pid
    else:
        data = tempfile.mkdtemp(prefix="quadlab-soak-")
        env = dict(os.environ)
        env.update(kv.split("=", 1) for kv in a.server_env)
        proc = subprocess.Popen([a.quadlab, "serve", "--port", "0", "--data", data],
                                stdout=subprocess.PIPE, text=True, env=env)
        line = proc.stdout.readline()
        m = re.search(r"http://[^:]+:(\d+)/", line)
        if not m:
            sys.exit(f"soak: the server did not start: {line!r}")
        port, pid = int(m.group(1)), proc.pid

    frames = []
    threads = [threading.Thread(target=sse_reader, args=(port, frames), daemon=True)
               for _ in range(a.readers)]
    for t in threads:
        t.start()

    state = {"patch": 0, "ctl": 0, "sess": 0}

    def patch():
        state["patch"] += 1
        st, _ = request(port, "PATCH", "/api/sessions/default/params",
                        {"pid.x.kp": 1.0 + 0.1 * (state["patch"] % 5)})
        note("patch", st == 200, st)

    def disturb():
        st, _ = request(port, "POST", "/api/sessions/default/disturbances",
                        {"kind": "impulse", "channel": "roll", "magnitude": 0.5})
        note("disturbance", st == 201, st)

    def clear():
        st, _ = request(port, "DELETE", "/api/sessions/default/disturbances")
        note("clear", st == 200, st)

    def control():
        state["ctl"] += 1
        bodies = [[{"time_scale": 2}], [{"time_scale": 1}],
                  [{"action": "pause"}, {"action": "resume"}]][state["ctl"] % 3]
        for body in bodies:
            st, _ = request(port, "POST", "/api/sessions/default/control", body)
            note("control", st == 200, st)

    def simulate():
        st, data = request(port, "POST", "/api/simulate",
                           {"scenario": "paper-4.2", "controllers": ["pid-adrc", "smc"],
                            "duration": 20})
        note("simulate", st in (200, 503), f"{st} {data[:200]!r}")

    def sweep():
        st, data = request(port, "POST", "/api/simulate",
                           {"scenario": "paper-4.2", "duration": 10,
                            "sweep": {"seeds": 100, "uncertainty": {"mass": 0.1}}})
        note("sweep", st in (200, 503), f"{st} {data[:200]!r}")

    def history():
        st, _ = request(port, "GET", "/api/sessions/default/history?format=csv")
        note("history", st == 200, st)

    def session():
        state["sess"] += 1
        sid = f"soak{state['sess'] % 4}"
        st, _ = request(port, "POST", "/api/sessions", {"id": sid})
        note("session", st == 201, st)
        st, _ = request(port, "DELETE", f"/api/sessions/{sid}")
        note("session", st == 200, st)

    for period, fn in [(0.1, patch), (5, disturb), (60, clear), (10, control), (2, simulate),
                       (20, sweep), (10, history), (2, session)]:
        every(period, fn)

    rows = []
    t0 = time.monotonic()
    end = t0 + a.minutes * 60
    print(f"{'t (s)':>7} {'RSS MiB':>8} {'peak MiB':>9} {'threads':>8} {'fds':>5} {'frames/s':>9}"
          f" {'requests':>9} {'errors':>7}", flush=True)
    last_frames, last_t = 0, t0
    while True:
        now = time.monotonic()
        try:
            rss, hwm, nthreads, fds = proc_stats(pid)
        except OSError:
            note("server", False, "the server process is gone")
            break
        total = sum(frames)
        fps = (total - last_frames) / (now - last_t) / max(1, a.readers) if now > last_t else 0
        last_frames, last_t = total, now
        with LOCK:
            nreq = sum(v for k, v in COUNTS.items())
            nerr = len(ERRORS)
        row = (round(now - t0), round(rss, 1), round(hwm, 1), nthreads, fds, round(fps, 1), nreq, nerr)
        rows.append(row)
        print(f"{row[0]:>7} {row[1]:>8} {row[2]:>9} {row[3]:>8} {row[4]:>5} {row[5]:>9} {row[6]:>9}"
              f" {row[7]:>7}", flush=True)
        if now >= end:
            break
        time.sleep(min(a.every, max(0.0, end - now)))
    STOP.set()
    if a.out:
        with open(a.out, "w") as f:
            f.write("t_s,rss_mib,peak_rss_mib,threads,fds,frames_per_s_per_reader,requests,errors\n")
            for r in rows:
                f.write(",".join(str(x) for x in r) + "\n")
    with LOCK:
        print("requests:", ", ".join(f"{k} {v}" for k, v in sorted(COUNTS.items())))
        for e in ERRORS:
            print("error:", e)
        failed = bool(ERRORS)
    if proc:
        proc.send_signal(signal.SIGTERM)
        try:
            rc = proc.wait(60)  # (a LeakSanitizer run checks for leaks at exit)
            print(f"server exit status {rc} after SIGTERM")
            failed = failed or rc != 0
        except subprocess.TimeoutExpired:
            proc.kill()
            print("the server did not exit within 60 s of SIGTERM")
            failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
