"""How much the dual laws probe, from Python (issue 30): ``dualctl.probing``
equals ``dualctl probing`` byte for byte, its runs are the Monte Carlo's,
and bad input is refused in one line before anything is written."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

import dualctl


def short(duration: float = 4.0) -> dualctl.Scenario:
    return dualctl.Scenario.default().with_values({"trajectory.duration": duration})


def test_the_files_equal_the_cli_byte_for_byte(cli, tmp_path, short_file):
    a, b = tmp_path / "py", tmp_path / "cli"
    sc = dualctl.Scenario.from_toml(short_file)
    r = dualctl.probing(sc, trials=3, seed=4, bin=2.0, threads=1, out=a)
    assert r.out is not None and r.trials == 3 and r.seed == 4 and r.bin == 2.0
    subprocess.run(
        [cli, "probing", "--scenario", str(short_file), "--trials", "3", "--seed", "4",
         "--bin", "2", "--threads", "2", "--out", str(b)],
        check=True,
        capture_output=True,
    )
    for f in ["probing.csv", "probing-trials.csv", "probing.json", "probing.md", "probing.png"]:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    # The arrays are the CSV's columns, in its order.
    lines = (a / "probing.csv").read_text().splitlines()
    assert list(r.bins) == lines[0].split(",")
    first = lines[1].split(",")
    assert first[0] == r.bins["controller"][0] == "EKF-DUA"
    assert float(first[4]) == r.bins["probing_median_nm"][0]
    trials = (a / "probing-trials.csv").read_text().splitlines()
    assert list(r.per_trial) == trials[0].split(",")
    assert len(r.per_trial["trial"]) == 6
    assert [s["controller"] for s in r.summaries] == ["EKF-DUA", "UT-DUA"]
    assert "| UT-DUA |" in r.table


def test_the_runs_are_the_monte_carlos():
    sc = short()
    r = dualctl.probing(sc, trials=3, threads=2)
    mc = dualctl.montecarlo(sc, trials=3, threads=2).costs
    for i, (trial, c) in enumerate(zip(r.per_trial["trial"], r.per_trial["controller"])):
        row = (mc["trial"] == trial) & (mc["controller"] == c)
        cau = (mc["trial"] == trial) & (mc["controller"] == c.replace("-DUA", "-CAU"))
        assert r.per_trial["cost"][i] == mc["cost"][row][0]
        assert r.per_trial["cost_cautious"][i] == mc["cost"][cau][0]
    # Q3 = -0.8 Q1 gives back part of the caution, never more than all of it.
    p, c = r.per_trial["probing_rms_nm"], r.per_trial["caution_rms_nm"]
    assert np.all((p > 0) & (p < c))


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"bin": math.nan}, dualctl.ConfigError, "bin = NaN"),
        ({"bin": math.inf}, dualctl.ConfigError, "bin = inf"),
        ({"bin": -math.inf}, dualctl.ConfigError, "bin = -inf"),
        ({"bin": 0.0}, dualctl.ConfigError, "bin = 0"),
        ({"bin": -1.0}, dualctl.ConfigError, "bin = -1"),
        ({"bin": 1e300}, dualctl.ConfigError, "the run's duration (4 s)"),
        ({"bin": "1"}, TypeError, "bin"),
        ({"bin": [1.0]}, TypeError, "bin: must be a number of seconds, not list"),
        ({"bin": True}, TypeError, "bin: must be a number of seconds, not bool"),
        ({"trials": 0}, dualctl.ConfigError, "montecarlo.trials"),
        ({"trials": 10**7}, dualctl.ConfigError, "montecarlo.trials"),
        ({"threads": 0}, dualctl.ConfigError, "threads"),
    ],
)
def test_bad_input_is_refused_in_one_line_before_anything_runs(kwargs, exc, needle, tmp_path):
    out = tmp_path / "pr"
    with pytest.raises(exc) as e:
        dualctl.probing(short(), trials=kwargs.pop("trials", 2), out=out, **kwargs)
    msg = str(e.value)
    assert needle in msg and "\n" not in msg, msg
    assert not out.exists()


def test_a_folder_with_results_is_not_overwritten(tmp_path):
    a = tmp_path / "pr"
    dualctl.probing(short(2.0), trials=2, out=a)
    before = (a / "probing.csv").read_bytes()
    with pytest.raises(ValueError, match="is not empty"):
        dualctl.probing(short(2.0), trials=2, bin=0.5, out=a)
    assert (a / "probing.csv").read_bytes() == before
    r = dualctl.probing(short(2.0), trials=2, bin=0.5, out=a, force=True)
    assert len(r.bins["t_start_s"]) == 8
    assert (a / "probing.csv").read_bytes() != before


def test_a_scenarios_baselines_are_refused_by_name(tmp_path):
    sc = short().with_values({"montecarlo.baselines": ["pi"]})
    with pytest.raises(dualctl.ConfigError, match=r"montecarlo.baselines = \[pi\]: must be \[\] for probing"):
        dualctl.probing(sc, trials=2, out=tmp_path / "pr")
    assert not (tmp_path / "pr").exists()
