#!/usr/bin/env python3
"""Writes tests/golden/api_requests.json: the recorded request set of the API golden test
(tests/server/golden_test.cpp). Run once to (re)make the corpus; the corpus, not this script,
is the test's input, so a change here shows up as a diff of the corpus in review.

The requests run in order on one fresh Api (no sockets, no default session), against paused
sessions (realtime: false) advanced only by "step", so every answer is deterministic apart from
the wall-clock fields the test masks.
"""
import json
import os

R = []


def req(method, path, body=None, query=None, note=""):
    if body is not None and not isinstance(body, str):
        body = json.dumps(body)
    r = {"method": method, "path": path}
    if query:
        r["query"] = query
    if body is not None:
        r["body"] = body
    if note:
        r["note"] = note
    R.append(r)


S = "/api/sessions"
g = S + "/g1"

# --- the read-only catalogue
for p in ["/", "/api/health", "/api/whoami", "/api/openapi.json", "/api/scenarios",
          "/api/controllers", "/api/params", S]:
    req("GET", p)

# --- sessions: good and bad specs
req("POST", S, {"id": "g1", "scenario": "paper-4.2", "controllers": ["pid-adrc", "smc"],
                "seed": 7, "realtime": False})
req("POST", S, {"id": "g2", "scenario": "paper-4.1", "controllers": ["pid", "ladrc"],
                "realtime": False, "time_scale": 2, "params": {"adrc.roll.beta1": 40}})
req("POST", S, {"id": "g1", "realtime": False}, note="duplicate id")
for body in ["", "{", "[]", "null", "42", '"x"', '{"id": "g3", "realtime": false,}',
             {"bogus": 1}, {"id": "bad id!", "realtime": False}, {"id": "x" * 65},
             {"id": 5}, {"scenario": "nope"}, {"scenario": 3}, {"controllers": []},
             {"controllers": ["nope"]}, {"controllers": "pid"}, {"controllers": [1]},
             {"controllers": ["pid"] * 9}, {"seed": -1}, {"seed": 1.5}, {"seed": "7"},
             {"realtime": "no"}, {"time_scale": 0}, {"time_scale": 11}, {"time_scale": 0.05},
             {"time_scale": "fast"}, {"params": {"nope.key": 1}}, {"params": {"adrc.roll.beta1": "a"}},
             {"params": {"adrc.roll.beta1": -5}}, {"params": []}, {"params": {"adrc.roll.beta1": None}}]:
    req("POST", S, body)
# The empty body made a running session (s1): gone before anything lists it.
req("DELETE", S + "/s1")
req("GET", S)
req("GET", g)
req("GET", S + "/nope")
req("GET", S + "/bad%20id")

# --- parameters
req("GET", g + "/params")
req("PATCH", g + "/params", {"adrc.roll.beta1": 40, "adrc.roll.beta2": 533})
req("PATCH", g + "/params", {"pid.x.kp": 0.7}, note="a second change for the history")
for body in ["", "{", "[]", "1", {}, {"nope": 1}, {"adrc.roll.beta1": "x"},
             {"adrc.roll.beta1": True}, {"adrc.roll.beta1": None}, {"adrc.roll.beta1": -1},
             {"adrc.roll.beta1": 1e300}, {"adrc.roll.beta1": 40, "nope": 2, "pid.x.kp": -3},
             {"adrc.roll.beta1": [1]}, {"adrc.roll.beta1": {"v": 1}}]:
    req("PATCH", g + "/params", body)
req("GET", g + "/params/history")
req("GET", g + "/params/bandwidth")
req("POST", g + "/params/bandwidth", {"controller": "ladrc", "axes": {"roll": {"wo": 40, "wc": 8}}})
req("POST", g + "/params/bandwidth", {"controller": "pid-adrc", "axes": {"roll": {"wo": 20}, "pitch": {"wo": 20}}})
for body in ["", "{", {}, {"controller": "nope", "axes": {}}, {"controller": "smc", "axes": {"roll": {"wo": 20}}},
             {"controller": "ladrc", "axes": {"nope": {"wo": 20}}}, {"controller": "ladrc", "axes": {"roll": {"wo": -1}}},
             {"controller": "ladrc", "axes": {"roll": {"wo": "x"}}}, {"controller": "ladrc", "axes": {"roll": {"bogus": 1}}},
             {"controller": "ladrc", "axes": []}, {"controller": "ladrc", "axes": {"roll": {"wo": 1e9}}}]:
    req("POST", g + "/params/bandwidth", body)
req("GET", g + "/params")

# --- reference
req("POST", g + "/reference", {"z": 8, "yaw": 1.57})
req("POST", g + "/reference", {"x": 1})
for body in ["", "{", "[]", {}, {"z": "8"}, {"z": 1001}, {"x": -1e4}, {"yaw": 101}, {"w": 1},
             {"z": None}, {"z": True}]:
    req("POST", g + "/reference", body)

# --- disturbances
for body in [{"kind": "step", "channel": "roll", "magnitude": 1},
             {"kind": "gust", "channel": "x", "magnitude": 2, "start": 30, "duration": 3},
             {"kind": "impulse", "channel": "z", "magnitude": 0.5, "start": 1},
             {"kind": "sine", "channel": "pitch", "magnitude": 0.2, "frequency": 1, "start": 0, "duration": 5},
             {"kind": "noise", "channel": "yaw", "magnitude": 0.1, "start": 0, "duration": 2},
             {"kind": "wind", "channel": "x", "magnitude": 1},
             {"kind": "dryden", "channel": "x", "magnitude": 1},
             {"kind": "step", "channel": "roll", "magnitude": 1, "start": 2, "duration": 1}]:
    req("POST", g + "/disturbances", body)
for body in ["", "{", "[]", {}, {"kind": "nope", "channel": "roll"}, {"kind": "step"},
             {"kind": "step", "channel": "nope", "magnitude": 1}, {"kind": "step", "channel": "roll", "magnitude": "1"},
             {"kind": "gust", "channel": "x", "magnitude": 2, "duration": -1},
             {"kind": "step", "channel": "roll", "magnitude": 1e12},
             {"kind": "sine", "channel": "roll", "magnitude": 1, "frequency": -1},
             {"kind": "step", "channel": "roll", "magnitude": 1, "start": -5},
             {"kind": "step", "channel": "roll", "magnitude": 1, "bogus": 2},
             {"kind": 3, "channel": "roll"}]:
    req("POST", g + "/disturbances", body)
req("GET", g + "/disturbances")

# --- control: stepping (never resume: a running session would make answers time-dependent)
req("POST", g + "/control", {"action": "step", "steps": 500})
req("GET", g + "/disturbances")
req("DELETE", g + "/disturbances/1")
req("DELETE", g + "/disturbances/1", note="already gone")
req("DELETE", g + "/disturbances/99999")
req("DELETE", g + "/disturbances/abc")
req("POST", g + "/control", {"action": "step", "steps": 1500})
req("GET", g)
req("GET", g + "/history", query={"since": "1.5"})
req("GET", g + "/history", query={"since": "1.9", "format": "csv"})
for q in [{"since": "abc"}, {"since": "nan"}, {"format": "xml"}, {"since": "1e400"}]:
    req("GET", g + "/history", query=q)
for body in ["", "{", "[]", {}, {"action": "nope"}, {"action": 3}, {"action": "step", "steps": 0},
             {"action": "step", "steps": -1}, {"action": "step", "steps": 100001},
             {"action": "step", "steps": "10"}, {"action": "step", "steps": 1.5},
             {"time_scale": 0}, {"time_scale": 20}, {"action": "load", "scenario": "nope"},
             {"action": "load", "controllers": []}, {"action": "load", "seed": -3},
             {"action": "revert", "to": -1}, {"action": "pause", "bogus": 1},
             {"action": "reset", "if_unused": "yes"}]:
    req("POST", g + "/control", body)
req("POST", g + "/control", {"action": "pause"})
req("POST", g + "/control", {"time_scale": 0.5})
req("POST", g + "/control", {"action": "undo"})
req("GET", g + "/params/history")
req("POST", g + "/control", {"action": "redo"})
req("POST", g + "/control", {"action": "undo"})
req("POST", g + "/control", {"action": "undo"})
req("POST", g + "/control", {"action": "undo"})
req("POST", g + "/control", {"action": "revert", "to": 0})
req("GET", g + "/params/history")
req("POST", g + "/control", {"action": "step", "steps": 10})
req("POST", g + "/control", {"action": "reset"})
req("GET", g)
req("POST", g + "/control", {"action": "load", "scenario": "setpoint-step", "controllers": ["ladrc"], "seed": 3})
req("POST", g + "/control", {"action": "step", "steps": 200})
req("GET", g)
req("DELETE", g + "/disturbances")
req("GET", g + "/disturbances")

# --- the same routes on a session that does not exist
for m, tail, body in [("GET", "", None), ("DELETE", "", None), ("GET", "/params", None),
                      ("PATCH", "/params", {"pid.x.kp": 1}), ("GET", "/params/history", None),
                      ("GET", "/params/bandwidth", None), ("POST", "/reference", {"z": 1}),
                      ("GET", "/disturbances", None), ("POST", "/disturbances", {"kind": "step", "channel": "roll"}),
                      ("DELETE", "/disturbances", None), ("POST", "/control", {"action": "pause"}),
                      ("GET", "/history", None), ("POST", "/gainset", {"name": "a"})]:
    req(m, S + "/nope" + tail, body)

# --- batch runs
SIM = "/api/simulate"
req("POST", SIM, {"scenario": "paper-4.2", "controllers": ["pid-adrc", "smc"], "duration": 2, "seed": 1,
                  "sample_period": 0.05, "params": {"adrc.roll.beta1": 40},
                  "disturbances": [{"kind": "step", "channel": "yaw", "magnitude": 0.5, "start": 1}],
                  "reference": {"z": 5}})
req("POST", SIM, {"duration": 1, "sample_period": 0.1}, query={"format": "csv"})
for sc in ["paper-4.1", "paper-4.2", "setpoint-step", "circle", "figure-eight", "gusty-hover"]:
    req("POST", SIM, {"scenario": sc, "controllers": ["pid-adrc", "smc", "pid", "ladrc"], "duration": 1,
                      "sample_period": 0.1})
req("POST", SIM, {"duration": 1, "dt": 0.002, "sample_period": 0.01})
req("POST", SIM, {"duration": 1}, query={"format": "xml"})
for body in ["", "{", "[]", {"bogus": 1}, {"duration": -1}, {"duration": 601}, {"duration": "5"},
             {"dt": 0}, {"dt": 0.5}, {"dt": 1e-5}, {"sample_period": 0.0015}, {"sample_period": -1},
             {"scenario": "nope"}, {"controllers": ["nope"]}, {"seed": -1}, {"params": {"nope": 1}},
             {"params": {"adrc.roll.beta1": -1}}, {"disturbances": {}}, {"disturbances": [{"kind": "nope"}]},
             {"disturbances": [{"kind": "step", "channel": "roll", "magnitude": 1}] * 65},
             {"reference": {"z": 5000}}, {"reference": 3}, {"duration": 600, "dt": 0.0001},
             {"duration": 600, "sample_period": 0.001}]:
    req("POST", SIM, body)
# sweeps
req("POST", SIM, {"scenario": "paper-4.2", "duration": 1, "sweep": {"seeds": 3,
                  "uncertainty": {"mass": 0.1, "inertia": 0.2, "drag": 0.5, "disturbance": 0.2},
                  "envelope_period": 0.25}})
req("POST", SIM, {"scenario": "paper-4.1", "duration": 1, "sweep": {"param_sets": [{"adrc.roll.beta1": 20}, {"adrc.roll.beta1": 40}],
                  "seeds": 2, "envelope_period": 0.5}})
req("POST", SIM, {"scenario": "paper-4.2", "duration": 1, "sweep": {"seeds": 2, "counterfactual": True,
                  "envelope_period": 0.5, "envelope_columns": ["z", "roll"]}})
for sw in [{}, {"seeds": 0}, {"seeds": 2001}, {"seeds": "3"}, {"bogus": 1},
           {"seeds": 2, "uncertainty": {"mass": 0.6}}, {"seeds": 2, "uncertainty": {"mass": -0.1}},
           {"seeds": 2, "uncertainty": {"nope": 0.1}}, {"param_sets": [{"nope": 1}]}, {"grid": {"adrc.roll.beta1": [1, 2]}},
           {"param_sets": []}, {"param_sets": {"adrc.roll.beta1": 1}}, {"param_sets": [{"adrc.roll.beta1": "a"}]},
           {"param_sets": [{"adrc.roll.beta1": -1}, {"adrc.roll.beta1": 2}]}, {"seeds": 2, "envelope_period": 0},
           {"seeds": 2, "envelope_period": 0.0015}, {"seeds": 2, "envelope_columns": ["nope"]},
           {"seeds": 2, "counterfactual": "yes"}, []]:
    req("POST", SIM, {"duration": 1, "sweep": sw})

# --- analysis
AN = "/api/analyze"
req("POST", AN, {"session": "g2"})
req("POST", AN, {"scenario": "paper-4.1", "params": {"adrc.roll.beta1": 40}})
for body in ["", "{", {}, {"session": "nope"}, {"scenario": "nope"}, {"bogus": 1},
             {"scenario": "paper-4.1", "params": {"nope": 1}}, {"session": "g2", "scenario": "paper-4.1"}]:
    req("POST", AN, body)

# --- gain sets and compare
GS = "/api/gainsets"
req("GET", GS)
req("PUT", GS + "/stiff%20roll", {"note": "beta1 doubled", "params": {"adrc.roll.beta1": 60}})
req("PUT", GS + "/live", {"note": "what flies now", "from_session": "g2"})
req("PUT", GS + "/stiff%20roll", {"note": "again", "params": {"adrc.roll.beta1": 61}}, note="replace")
for name, body in [("bad%2Fname", {"params": {}}), ("x" * 65, {"params": {}}), ("ok", ""), ("ok", "{"),
                   ("ok", {"bogus": 1}), ("ok", {"params": {"nope": 1}}), ("ok", {"params": {"adrc.roll.beta1": -1}}),
                   ("ok", {"from_session": "nope"}), ("ok", {"note": 3}), ("ok", {"params": {"plant.dI": 0.1}}),
                   ("ok", {"note": "n" * 5000})]:
    req("PUT", GS + "/" + name, body)
req("GET", GS)
req("GET", GS + "/stiff%20roll")
req("GET", GS + "/nope")
req("POST", g + "/gainset", {"name": "stiff roll"})
req("POST", S + "/g2/gainset", {"name": "nope"})
req("POST", S + "/g2/gainset", {"bogus": 1})
req("GET", g + "/params/history")
req("POST", "/api/compare", {"scenario": "paper-4.2", "duration": 1, "seed": 1, "controller": "pid-adrc",
                             "a": {"gainset": "stiff roll"}, "b": {"session": "g2"}})
req("POST", "/api/compare", {"scenario": "paper-4.1", "duration": 1, "controller": "ladrc",
                             "a": {"params": {"ladrc.roll.wo": 30}}, "b": {"params": {}}})
for body in ["", "{", {}, {"a": {"gainset": "nope"}, "b": {"params": {}}}, {"a": {"params": {}}},
             {"a": {"bogus": 1}, "b": {"params": {}}}, {"a": {"params": {}}, "b": {"params": {}}, "duration": 601},
             {"a": {"params": {}}, "b": {"params": {}}, "controller": "nope"}]:
    req("POST", "/api/compare", body)
req("DELETE", GS + "/stiff%20roll")
req("DELETE", GS + "/stiff%20roll", note="already gone")
req("GET", GS)

# --- deleting sessions
req("DELETE", S + "/g2")
req("DELETE", S + "/g2", note="already gone")
req("GET", S)

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "api_requests.json")
with open(out, "w") as f:
    f.write("[\n" + ",\n".join(json.dumps(r, ensure_ascii=False) for r in R) + "\n]\n")
print(f"{len(R)} requests -> {out}")
