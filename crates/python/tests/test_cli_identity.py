"""simulate and montecarlo equal what `dualctl simulate` / `dualctl
montecarlo` write for the same scenario and seed, value for value."""

from __future__ import annotations

import csv
import json
import math
import subprocess

import numpy as np
import pytest

import dualctl


def _cell(text: str, like: np.ndarray):
    if like.dtype.kind == "U":
        return text
    if like.dtype.kind == "f":
        return math.nan if text == "" else float(text)
    if like.dtype.kind == "b":
        assert text in ("0", "1"), text
        return text == "1"
    return int(text)


def _same(a, b) -> bool:
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


@pytest.mark.parametrize("kind", dualctl.KINDS)
def test_simulate_equals_the_cli(kind, cli, short, short_file, tmp_path):
    out = tmp_path / kind
    subprocess.run(
        [cli, "simulate", "--controller", kind, "--scenario", str(short_file),
         "--seed", "3", "--out", str(out)],
        check=True, capture_output=True,
    )
    run = dualctl.simulate(kind, short, seed=3)
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == dualctl.TIMESERIES_COLUMNS
    assert list(run.timeseries) == rows[0]
    body = rows[1:]
    assert len(body) == run.instants == run.k_end + 1
    for j, name in enumerate(rows[0]):
        col = run.timeseries[name]
        assert len(col) == len(body), name
        for i, r in enumerate(body):
            want = _cell(r[j], col)
            got = col[i].item()
            assert _same(got, want), (name, i, got, want)
    meta = json.loads((out / "run.json").read_text())
    assert meta["max_torque"] == run.max_torque
    assert meta["max_pose_error"] == run.max_pose_error
    cost = meta["cost"]
    assert (cost is None and math.isinf(run.cost)) or cost == run.cost
    assert meta["robot"] == run.robot.to_dict()


def test_montecarlo_20_trials_equals_the_cli(cli, short, short_file, tmp_path):
    out = tmp_path / "mc"
    subprocess.run(
        [cli, "montecarlo", "--trials", "20", "--scenario", str(short_file),
         "--seed", "5", "--threads", "2", "--out", str(out)],
        check=True, capture_output=True,
    )
    mc = dualctl.montecarlo(short, trials=20, seed=5, threads=2)
    with open(out / "costs.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == dualctl.COSTS_COLUMNS
    assert list(mc.costs) == rows[0]
    body = rows[1:]
    assert len(body) == 20 * 8
    for j, name in enumerate(rows[0]):
        col = mc.costs[name]
        for i, r in enumerate(body):
            text = r[j]
            got = col[i].item()
            if col.dtype.kind == "b":
                want = text == "true"
            elif col.dtype.kind == "U":
                want = text
            elif col.dtype.kind == "i":
                want = int(text)
            else:
                want = math.nan if text == "" else float(text)
            assert _same(got, want), (name, i, got, want)
    assert json.loads((out / "stats.json").read_text()) == mc.stats
    df = mc.to_pandas()
    assert list(df.columns) == list(dualctl.COSTS_COLUMNS) and len(df) == 160


def test_montecarlo_with_faults_equals_the_cli(cli, tmp_path):
    """Issue 25, item 6: a scenario's faults are injected by montecarlo as
    by `dualctl montecarlo` (the same rows and stats.json, which names
    them), and change the costs."""
    text = '[trajectory]\nduration = 3.0\n'
    faulty_file = tmp_path / "freeze.toml"
    faulty_file.write_text('faults = ["freeze@1,duration=30"]\n' + text)
    out = tmp_path / "mc"
    subprocess.run(
        [cli, "montecarlo", "--trials", "4", "--scenario", str(faulty_file),
         "--seed", "5", "--threads", "2", "--out", str(out)],
        check=True, capture_output=True,
    )
    faulty = dualctl.Scenario.from_toml(faulty_file)
    mc = dualctl.montecarlo(faulty, trials=4, seed=5, threads=2)
    plain = dualctl.montecarlo(dualctl.Scenario.from_toml_str(text), trials=4, seed=5, threads=2)
    stats = json.loads((out / "stats.json").read_text())
    assert stats["faults"] == ["freeze@1,duration=30"]
    assert stats == mc.stats
    with open(out / "costs.csv", newline="") as f:
        rows = list(csv.reader(f))[1:]
    assert [float(r[2]) for r in rows] == [c.item() for c in mc.costs["cost"]]
    assert list(mc.costs["load_mass"]) == list(plain.costs["load_mass"])
    assert list(mc.costs["cost"]) != list(plain.costs["cost"])
    assert "faults" not in plain.stats


def test_the_mujoco_front_end_refuses_faults():
    """Issue 25, item 6: the MuJoCo loop injects no faults, so a scenario
    with faults is refused by name rather than run without them."""
    s = dualctl.Scenario.from_toml_str('faults = ["freeze@1,duration=2"]\n')
    for call in (s.check_mujoco_period, lambda: s.experiment_setup("tracking")):
        with pytest.raises(dualctl.ConfigError) as e:
            call()
        assert e.value.key == "faults" and "MuJoCo" in str(e.value)


def test_k_end_and_instants_are_run_jsons_numbers(cli, short, short_file, tmp_path):
    """One name, one number (issue 27: `Scenario.steps` was k_end, 600, where
    run.json's `settings.steps` of the same run is the instants, 601):
    `k_end` and `instants` agree with run.json; the old `steps` warns."""
    import warnings

    out = tmp_path / "run"
    subprocess.run(
        [cli, "simulate", "--controller", "ut-dua", "--scenario", str(short_file), "--out", str(out)],
        check=True, capture_output=True,
    )
    meta = json.loads((out / "run.json").read_text())
    run = dualctl.simulate("ut-dua", short)
    assert short.instants == meta["settings"]["steps"] == meta["steps"] == run.instants
    assert short.k_end == run.k_end == short.instants - 1
    assert short.k_end == round(short.duration / short.period)
    for obj, name in ((short, "Scenario"), (run, "Run")):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            assert obj.steps == obj.k_end
        assert len(w) == 1 and issubclass(w[0].category, DeprecationWarning), w
        assert str(w[0].message).startswith(f"{name}.steps is deprecated: it is k_end ({obj.k_end}), "
                                             f"one less than run.json's steps ({obj.instants}")
    assert f"instants={run.instants}" in repr(run)
