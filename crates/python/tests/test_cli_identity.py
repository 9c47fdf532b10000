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
    assert len(body) == run.steps + 1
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
