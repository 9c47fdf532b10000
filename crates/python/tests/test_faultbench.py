"""The fault bench from Python (issue 29): ``dualctl.faultbench`` equals
``dualctl faultbench``, and a Python controller runs as a column of it on
the built-ins' robots, noise and ``z_0``."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

import dualctl


class UtDua:
    """UT-DUA by delegation to dualctl's own controller, built from the
    scenario the bench gives ``reset`` (its robust layers) and the seed."""

    def reset(self, scenario, seed):
        self.c = dualctl.Controller("ut-dua", scenario)
        self.c.reset_estimate(scenario.prior_draw(seed))

    def step(self, t, pose, nu, reference):
        return self.c.step(t, pose, nu, reference)[0]


def rows(result, controller):
    r = result.runs
    keep = r["controller"] == controller
    return {k: v[keep] for k, v in r.items()}


def test_a_python_delegate_runs_every_case_as_the_builtin():
    r = dualctl.faultbench(kinds=["ut-dua"], seeds=1, threads=2, controllers={"py-ut-dua": UtDua})
    assert r.controllers == ["ut-dua", "py-ut-dua"]
    assert r.seeds == 1 and r.out is None
    ours, builtin = rows(r, "py-ut-dua"), rows(r, "ut-dua")
    assert len(ours["fault"]) == len(builtin["fault"]) == 19
    assert list(ours["fault"]) == list(builtin["fault"])
    # A reset fault (the resets rows, the storms) redraws UT-DUA's estimate
    # and does not reach a registered controller; every other case is the
    # same run, measured the same.
    same = ~np.isin(builtin["fault"], ["resets", "storm"])
    assert same.sum() == 15
    for col in ["diverged", "peak_error_m"]:
        assert ours[col][same].tobytes() == builtin[col][same].tobytes(), col
    rec_a, rec_b = ours["recovery_s"][same], builtin["recovery_s"][same]
    assert np.array_equal(rec_a, rec_b, equal_nan=True)
    # Flags: UT-DUA's counters raise them; a Python controller reports none.
    assert builtin["flagged"].any()
    assert not ours["flagged"].any() and set(ours["flags"]) == {""}
    assert "| fault | level | UT-DUA | py-ut-dua |" in r.table
    cells = r.to_pandas("cells") if _has_pandas() else None
    if cells is not None:
        assert len(cells) == 2 * 19


def _has_pandas() -> bool:
    try:
        import pandas  # noqa: F401
    except ImportError:
        return False
    return True


def test_the_files_equal_the_cli_byte_for_byte(cli, tmp_path):
    a, b = tmp_path / "py", tmp_path / "cli"
    r = dualctl.faultbench(kinds=["ekf-dua", "pi"], seeds=1, threads=1, out=a)
    assert r.out is not None
    subprocess.run(
        [cli, "faultbench", "--controllers", "ekf-dua,pi", "--seeds", "1", "--threads", "2", "--out", str(b)],
        check=True,
        capture_output=True,
    )
    for f in ["faultbench.csv", "faultbench-runs.csv", "faultbench.md", "faultbench.png"]:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    # The arrays are the CSV's columns (an empty field is NaN).
    header = (a / "faultbench.csv").read_text().splitlines()[0].split(",")
    assert list(r.cells) == header
    first = (a / "faultbench.csv").read_text().splitlines()[1].split(",")
    assert first[2] == r.cells["controller"][0]
    assert float(first[5]) == r.cells["peak_error_median_m"][0]
    # A second run into the same folder is refused, and nothing changes.
    before = (a / "faultbench.csv").read_bytes()
    with pytest.raises(ValueError, match="is not empty"):
        dualctl.faultbench(kinds=["pi"], seeds=1, out=a)
    assert (a / "faultbench.csv").read_bytes() == before


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"kinds": "ut-dua"}, TypeError, "not a str"),
        ({"kinds": [1]}, TypeError, "kinds"),
        ({"kinds": ["ntna"]}, dualctl.ConfigError, "kinds = ntna"),
        ({"kinds": ["nope"]}, ValueError, "nope"),
        ({"kinds": ["pi", "pi"]}, dualctl.ConfigError, "each controller once"),
        ({"kinds": []}, dualctl.ConfigError, "kinds = []: must be at least one controller"),
        ({"seeds": 0}, dualctl.ConfigError, "seeds"),
        ({"seeds": 10**6}, dualctl.ConfigError, "seeds"),
        ({"blind_stop": math.nan}, dualctl.ConfigError, "controller.blind_stop"),
        ({"blind_stop": -1.0}, dualctl.ConfigError, "controller.blind_stop"),
        ({"threads": 0}, dualctl.ConfigError, "threads"),
        ({"controllers": {"UT-DUA": UtDua}}, ValueError, "built-in"),
        ({"controllers": {"x": 3}}, TypeError, "factory"),
        # What the bench replaces or ignores, set in its scenario.
        ({"scenario": dualctl.Scenario.from_dict({"montecarlo": {"trials": 3}})}, dualctl.ConfigError, "montecarlo = [montecarlo]"),
        ({"scenario": dualctl.Scenario.from_dict({"experiment": {"seeds": 2}})}, dualctl.ConfigError, "experiment = [experiment]"),
        ({"scenario": dualctl.Scenario.from_dict({"simulation": {"seed": 7}})}, dualctl.ConfigError, "simulation.seed = 7"),
        ({"scenario": dualctl.Scenario.from_dict({"robot": {"load_mass": 2.5}})}, dualctl.ConfigError, "robot.load_mass = 2.5"),
    ],
)
def test_bad_input_is_refused_in_one_line_before_anything_runs(kwargs, exc, needle, tmp_path):
    out = tmp_path / "fb"
    with pytest.raises(exc) as e:
        dualctl.faultbench(seeds=kwargs.pop("seeds", 1), out=out, **kwargs)
    msg = str(e.value)
    assert needle in msg and "\n" not in msg, msg
    assert not out.exists()


def test_an_exception_fails_its_run_and_the_bench_finishes():
    class RaisesOnSeedOne:
        def reset(self, scenario, seed):
            self.seed = seed

        def step(self, t, pose, nu, reference):
            if self.seed == 1 and t > 1.0:
                raise RuntimeError("boom")
            return (0.0, 0.0)

    with pytest.raises(dualctl.ControllerError) as e:
        dualctl.faultbench(kinds=["pi"], seeds=2, threads=2, controllers={"bad": RaisesOnSeedOne})
    err = e.value
    assert err.controller == "bad" and err.trial == 1
    assert "boom" in str(err)
    # Every run of seed 1 failed (19), none of seed 0; the rest finished.
    assert len(err.failures) == 19
    res = err.result
    bad = rows(res, "bad")
    assert bad["diverged"][bad["seed"] == 1].all()
    assert not bad["diverged"][bad["seed"] == 0].any()
    assert len(rows(res, "pi")["fault"]) == 2 * 19
