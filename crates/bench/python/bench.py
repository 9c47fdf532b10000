#!/usr/bin/env python3
"""Speed of dualctl from Python (issue 15; a benchmark, not a test).

1. Per-step time of ``Controller.step`` called from Python against the Rust
   step on the same inputs in the same run (``_time_steps``: the same
   controller, reference sampling and applied-torque handling, no Python):
   the difference is the binding's overhead per call (goal <= 1.5 us).
2. A Python user's end-to-end UT-DUA loop: filterpy (the existing peer,
   ``crates/bench/peer/peer.py``, on its exported trace) against dualctl's
   ``Controller.step`` from Python, time per step and ratio (goal >= 100x).

    bash crates/bench/python/run.sh
"""

import argparse
import json
import os
import sys
import time

import numpy as np

import dualctl
from dualctl import _dualctl

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "peer"))


def closed_loop_inputs(kind, scenario):
    """[t, x, y, phi, nu_r, nu_l] of every step of a noise-free closed loop."""
    plant = dualctl.Plant.for_scenario(scenario)
    c = dualctl.Controller(kind, scenario)
    rows = []
    for k in range(scenario.instants):
        t = k * c.period
        pose, nu = plant.state
        rows.append([t, *pose, *nu])
        tau, _ = c.step(t, pose, nu)
        plant.advance(tau, c.period)
    return np.array(rows)


def python_step_time(kind, scenario, inputs, repeats):
    times = []
    poses = [np.ascontiguousarray(r[1:4]) for r in inputs]
    nus = [np.ascontiguousarray(r[4:6]) for r in inputs]
    ts = [float(r[0]) for r in inputs]
    for _ in range(repeats):
        c = dualctl.Controller(kind, scenario)
        step = c.step
        t0 = time.perf_counter()
        for t, p, n in zip(ts, poses, nus):
            step(t, p, n)
        times.append((time.perf_counter() - t0) / len(ts))
    times.sort()
    return times[len(times) // 2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trace", help="the peer's trace (export_trace JSON)")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=4.0, help="peer timing budget")
    a = ap.parse_args()
    sc = dualctl.Scenario.default()
    result = {}
    print(f"== Controller.step from Python vs the Rust step, {sc.instants} steps, "
          f"median of {a.repeats} passes")
    print(f"{'kind':8} {'python us':>10} {'rust us':>9} {'overhead us':>12}")
    for kind in ["ntna", "ekf-dua", "ut-dua"]:
        inputs = closed_loop_inputs(kind, sc)
        py = python_step_time(kind, sc, inputs, a.repeats)
        rs = _dualctl._time_steps(kind, inputs, a.repeats, sc)
        result[kind] = {"python_us": py * 1e6, "rust_us": rs * 1e6, "overhead_us": (py - rs) * 1e6}
        print(f"{kind:8} {py * 1e6:10.2f} {rs * 1e6:9.2f} {(py - rs) * 1e6:12.2f}")
    if a.trace:
        import peer  # crates/bench/peer/peer.py

        with open(a.trace) as fh:
            tr = json.load(fh)
        steps = peer.prepare(tr)
        med, best, n = peer.timing(tr, steps, "shortcut", a.seconds)
        ours = result["ut-dua"]["python_us"]
        result["filterpy_ut_dua_us"] = med
        result["ratio"] = med / ours
        print(f"== UT-DUA per step from Python: filterpy (peer, 'shortcut', {len(steps)} steps) "
              f"{med:.1f} us vs dualctl {ours:.2f} us: {med / ours:.0f}x")
    print("RESULT " + json.dumps(result))


if __name__ == "__main__":
    main()
