"""A closed loop written in Python with Controller + Plant equals simulate;
two threads give the sequential results; memory does not grow."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import dualctl


def python_loop(kind: str, sc: dualctl.Scenario):
    plant = dualctl.Plant.for_scenario(sc)
    c = dualctl.Controller(kind, sc)
    T = sc.period
    poses, taus = [], []
    for k in range(sc.k_end + 1):
        t = k * T
        pose, nu = plant.state
        tau, _ = c.step(t, pose, nu)
        poses.append(pose)
        taus.append(tau)
        plant.advance(tau, T)
    return np.array(poses), np.array(taus)


@pytest.mark.parametrize("kind", ["ut-dua", "ekf-cau", "ntna", "ptna"])
def test_python_closed_loop_equals_simulate(kind, short):
    # Noise-free, so that the loop's readings are the plant's true speeds.
    sc = short.with_values({"simulation.noise_std": 0.0})
    run = dualctl.simulate(kind, sc)
    poses, taus = python_loop(kind, sc)
    ts = run.timeseries
    np.testing.assert_array_equal(poses, np.stack([ts["x"], ts["y"], ts["phi"]], 1))
    np.testing.assert_array_equal(taus, np.stack([ts["tau_r"], ts["tau_l"]], 1))


def test_two_threads_equal_sequential(short):
    kinds = ["ut-dua", "ekf-dua"]
    seq = [python_loop(k, short) for k in kinds]
    out = [None, None]

    def work(i):
        out[i] = python_loop(kinds[i], short)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(seq, out):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    # simulate releases the GIL: two at once equal two in turn.
    runs = [None, None]

    def sim(i):
        runs[i] = dualctl.simulate(kinds[i], short, seed=i)

    ts = [threading.Thread(target=sim, args=(i,)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for i, k in enumerate(kinds):
        r = dualctl.simulate(k, short, seed=i)
        np.testing.assert_array_equal(r.timeseries["tau_r"], runs[i].timeseries["tau_r"])


def _rss_kib() -> int:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    import resource

    return pages * resource.getpagesize() // 1024


@pytest.mark.parametrize("kind,calls", [("ntna", 1_000_000), ("ut-dua", 100_000)])
def test_step_calls_do_not_grow_memory(kind, calls):
    c = dualctl.Controller(kind)
    pose = np.zeros(3)
    nu = np.zeros(2)
    T = c.period
    # An explicit reference (rows t and t + T), a robot at rest at the origin.
    ref = np.zeros((2, 5))
    for k in range(10_000):  # warm-up: allocator pools, caches
        tau, d = c.step(k * T, pose, nu, ref)
    before = _rss_kib()
    for k in range(10_000, 10_000 + calls):
        tau, d = c.step(k * T, pose, nu, ref)
    after = _rss_kib()
    assert after - before < 4096, f"RSS grew by {after - before} KiB over {calls} steps"
    assert np.isfinite(tau).all()


def test_robot_defaults_are_neurobots():
    """A parameter left out of Robot(...) is Neurobot's (Table I, written
    once in the core), and one given replaces only itself."""
    n = dualctl.Robot.neurobot()
    assert dualctl.Robot() == n
    heavy = dualctl.Robot(m_c=30.0)
    assert heavy.m_c == 30.0 and heavy.r == n.r and heavy.I_w == n.I_w
    with pytest.raises(ValueError, match="robot.r"):
        dualctl.Robot(r=-1.0)


def test_plant_substeps_default_is_the_scenarios():
    """Plant(robot)'s substeps default (the one literal its signature must
    show) is simulation.substeps' default, not a second value."""
    import inspect

    default = inspect.signature(dualctl.Plant).parameters["substeps"].default
    assert default == dualctl.Scenario.default().to_dict()["simulation"]["substeps"]


def test_stub_defaults_are_the_schemas():
    """Every keyword default in the stubs (`_dualctl.pyi`, the API contract)
    whose name is a scenario key's is that key's default in the schema
    (`Scenario.default()`), and no docstring of the stubs restates a key's
    default as a number: the schema states each default once."""
    import ast
    import pathlib
    import re

    keys = {}
    for section, table in dualctl.Scenario.default().to_dict().items():
        if isinstance(table, dict):
            for name, value in table.items():
                keys.setdefault(name, set()).add(repr(value))
    stub = pathlib.Path(dualctl.__file__).with_name("_dualctl.pyi")
    tree = ast.parse(stub.read_text())
    checked = 0
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            args = node.args.args + node.args.kwonlyargs
            defaults = [None] * (len(node.args.args) - len(node.args.defaults))
            defaults += node.args.defaults + node.args.kw_defaults
            for arg, d in zip(args, defaults):
                if d is None or arg.arg not in keys:
                    continue
                value = ast.literal_eval(d)
                if value is None:
                    continue
                assert repr(value) in keys[arg.arg], (node.name, arg.arg, value, keys[arg.arg])
                checked += 1
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            assert not re.search(r"\(default \d", node.value), node.value[:120]
    assert checked >= 1
