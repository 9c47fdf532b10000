"""``dualctl.experiment``: Section IV-B (Fig. 9 on the realistic Neurobot
plant) from Python, equal to ``dualctl experiment``, with the baselines of
``experiment.baselines`` and Python controllers beside the tests' own."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

import dualctl


def short(**values) -> dualctl.Scenario:
    v = {"experiment.duration": 1.0, "experiment.reset_time": 0.5}
    v.update(values)
    return dualctl.Scenario.default().with_values(v)


class Hold:
    """Zero torque; records what it is given (class-level, per factory)."""

    calls: list = []

    def reset(self, scenario, seed):
        self.seed = seed
        Hold.calls.append(("reset", seed, scenario.to_dict()["experiment"]["duration"]))

    def step(self, t, pose, nu, reference):
        Hold.calls.append(("step", t))
        return (0.0, 0.0)


class Raises:
    def reset(self, scenario, seed):
        self.k = 0

    def step(self, t, pose, nu, reference):
        self.k += 1
        if self.k == 20:
            raise ZeroDivisionError("boom at step 20")
        return [0.0, 0.0]


def names(summary):
    return [s["controller"] for s in summary["summaries"]]


def test_equals_the_cli_and_takes_the_baselines(tmp_path, cli):
    sc = short(**{"experiment.baselines": ["ce-rls", "pi"], "simulation.seed": 3})
    r = dualctl.experiment("tracking", tmp_path / "py", scenario=sc)
    assert names(r) == ["UT-DUA", "EKF-DUA", "NTNA", "PI", "CE-RLS"]
    assert r == json.loads((tmp_path / "py" / "summary.json").read_text())
    subprocess.run(
        [cli, "experiment", "tracking", "--duration", "1", "--seed", "3",
         "--controllers", "pi,ce-rls", "--out", str(tmp_path / "cli")],
        check=True, capture_output=True,
    )
    assert r == json.loads((tmp_path / "cli" / "summary.json").read_text())
    for f in ("timeseries-pi.csv", "timeseries-ce-rls.csv", "fig9ab.png"):
        assert (tmp_path / "py" / f).exists(), f


def test_a_python_controller_runs_beside_the_tests_own(tmp_path):
    Hold.calls = []
    sc = short()
    r = dualctl.experiment("all", tmp_path / "with", scenario=sc, seed=7, controllers={"hold": Hold})
    plain = dualctl.experiment("all", tmp_path / "plain", scenario=sc, seed=7)
    for test, own in (("tracking", 3), ("line_reset", 6)):
        got = r[test]
        assert names(got)[-1] == "hold"
        assert got["custom_controllers"] == ["hold"]
        # The built-ins' summaries are those of the run without it.
        assert got["summaries"][:own] == plain[test]["summaries"]
        hold = got["summaries"][-1]
        assert not hold["diverged"] and math.isfinite(hold["cost"])
    assert (tmp_path / "with" / "tracking" / "timeseries-hold.csv").exists()
    assert (tmp_path / "with" / "line-reset" / "timeseries-hold.csv").exists()
    # reset got the experiment's scenario and seed; the steps are 5 ms apart.
    resets = [c for c in Hold.calls if c[0] == "reset"]
    assert resets == [("reset", 7, 1.0), ("reset", 7, 1.0)]
    steps = [c[1] for c in Hold.calls if c[0] == "step"]
    assert steps[:3] == [0.0, 0.005, 0.01]
    assert len(steps) == 2 * 201  # round(1 s / 5 ms) + 1 instants per test


def test_an_exception_fails_its_run_and_raises_once_done(tmp_path):
    with pytest.raises(dualctl.ControllerError) as e:
        dualctl.experiment(
            "tracking", tmp_path / "x", scenario=short(), seeds=2, controllers={"bad": Raises}
        )
    err = e.value
    assert "boom at step 20" in str(err) and err.controller == "bad"
    # Seed 0's run for the files, then each seed's run for seeds.csv.
    assert err.trial == 0 and [f[1] for f in err.failures] == [0, 0, 1]
    result = err.result
    bad = [s for s in result["summaries"] if s["controller"] == "bad"][0]
    assert bad["diverged"]
    # The experiment finished: its files and the other controllers' runs.
    assert (tmp_path / "x" / "seeds.csv").exists()
    assert len(result["seeds"]["medians"]) == 4


def test_bad_arguments_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ValueError, match="experiment"):
        dualctl.experiment("circle", tmp_path / "a")
    with pytest.raises(dualctl.ConfigError, match="experiment.baselines"):
        dualctl.experiment("tracking", tmp_path / "b", scenario=short(**{"experiment.baselines": ["ut-dua"]}))
    with pytest.raises(ValueError, match="built-in"):
        dualctl.experiment("tracking", tmp_path / "c", scenario=short(), controllers={"UT-DUA": Hold})
    with pytest.raises(dualctl.ConfigError, match="controller"):
        dualctl.experiment(
            "tracking", tmp_path / "d",
            scenario=short(**{"controller.period": 0.01}),
        )
    for d in "abcd":
        assert not (tmp_path / d).exists(), d
