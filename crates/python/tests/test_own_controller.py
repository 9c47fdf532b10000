"""Bring your own controller from Python (issue 29): any object with
``reset(scenario, seed)`` and ``step(t, pose, nu, reference) -> torque``
runs in ``dualctl.montecarlo(..., controllers=...)`` beside the eight with
common random numbers, and is checked like them."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import dualctl


def short(duration: float = 3.0) -> dualctl.Scenario:
    return dualctl.Scenario.default().with_values({"trajectory.duration": duration})


class UtDua:
    """UT-DUA by delegation to dualctl's own controller, built for the
    trial's seed: the study's own run of UT-DUA, step for step."""

    def reset(self, scenario, seed):
        self.c = dualctl.Controller("ut-dua", scenario)
        self.c.reset_estimate(scenario.prior_draw(seed))

    def step(self, t, pose, nu, reference):
        return self.c.step(t, pose, nu, reference)[0]


class NanLater:
    """Zero torque, then NaN from the tenth step."""

    def reset(self, scenario, seed):
        self.k = 0

    def step(self, t, pose, nu, reference):
        self.k += 1
        return (math.nan, 0.0) if self.k >= 10 else [0.0, 0.0]


def column(result, label):
    c = result.costs
    return c["cost"][c["controller"] == label]


def test_a_delegate_equals_the_builtin_bit_for_bit():
    sc = short()
    r = dualctl.montecarlo(sc, trials=3, threads=2, controllers={"py-ut-dua": UtDua})
    plain = dualctl.montecarlo(sc, trials=3, threads=2)
    ours, builtin = column(r, "py-ut-dua"), column(r, "UT-DUA")
    assert len(ours) == 3
    assert ours.tobytes() == builtin.tobytes()
    # The eight's rows are those of the study without it.
    keep = r.costs["controller"] != "py-ut-dua"
    assert r.costs["cost"][keep].tobytes() == plain.costs["cost"].tobytes()
    # Table II: an extra row after the eight, no rank.
    rows = r.stats["controllers"]
    assert [c["name"] for c in rows][8:] == ["py-ut-dua"]
    assert rows[8]["rank"] is None and rows[8]["median"] == rows[5]["median"]
    assert "py-ut-dua" in r.table
    # Its figures draw it.
    assert r.plot("boxplot").png != plain.plot("boxplot").png


def test_a_plain_function_factory_and_a_nan_torque_diverges():
    r = dualctl.montecarlo(short(), trials=2, threads=1, controllers={"nan": lambda: NanLater()})
    c = r.costs
    mask = c["controller"] == "nan"
    assert c["diverged"][mask].all()
    assert np.isinf(c["cost"][mask]).all()
    assert (c["diverged_at"][mask] < 1.0).all()
    assert r.stats["controllers"][8]["n_diverged"] == 2


class RaisesInTrialTwo:
    def reset(self, scenario, seed):
        self.seed = seed
        self.k = 0

    def step(self, t, pose, nu, reference):
        self.k += 1
        if self.seed == TRIAL_TWO_SEED[0] and self.k == 5:
            raise ZeroDivisionError("boom at step five")
        return (0.0, 0.0)


TRIAL_TWO_SEED: list[int] = []


def test_an_exception_names_its_trial_and_message_and_keeps_the_rest():
    # The trial seeds the controllers see, in trial order.
    seen: dict[int, int] = {}

    class Spy:
        def reset(self, scenario, seed):
            seen[len(seen)] = seed

        def step(self, t, pose, nu, reference):
            return (0.0, 0.0)

    dualctl.montecarlo(short(1.0), trials=3, threads=1, controllers={"spy": Spy})
    TRIAL_TWO_SEED[:] = [seen[2]]
    with pytest.raises(dualctl.ControllerError) as info:
        dualctl.montecarlo(short(), trials=3, threads=2, controllers={"bad": RaisesInTrialTwo})
    e = info.value
    assert str(e) == 'controller "bad" failed in trial 2: ZeroDivisionError: boom at step five'
    assert (e.controller, e.trial) == ("bad", 2)
    assert e.failures == [("bad", 2, "ZeroDivisionError: boom at step five")]
    assert isinstance(e.__cause__, ZeroDivisionError)
    # Nothing else is lost: the whole result, the failed run marked diverged.
    c = e.result.costs
    bad = c["controller"] == "bad"
    assert list(c["diverged"][bad]) == [False, False, True]
    assert len(c["cost"]) == 3 * 9


def test_a_failing_reset_and_a_wrong_torque_are_failures():
    class BadReset:
        def reset(self, scenario, seed):
            raise RuntimeError("no robot here")

        def step(self, t, pose, nu, reference):
            return (0.0, 0.0)

    class ThreeTorques:
        def reset(self, scenario, seed):
            pass

        def step(self, t, pose, nu, reference):
            return (0.0, 0.0, 0.0)

    with pytest.raises(dualctl.ControllerError) as info:
        dualctl.montecarlo(
            short(1.0), trials=2, threads=1, controllers={"a": BadReset, "b": ThreeTorques}
        )
    failures = info.value.failures
    assert len(failures) == 4
    assert failures[0] == ("a", 0, "RuntimeError: no robot here")
    assert failures[1][:2] == ("b", 0) and "two numbers, not 3" in failures[1][2]
    assert "(4 failed runs in all: see .failures)" in str(info.value)


@pytest.mark.parametrize(
    "name, why",
    [("UT-DUA", "built-in"), ("ntna", "built-in"), ("", "empty"), ("a,b", "comma")],
)
def test_bad_names_are_refused_in_one_line(name, why):
    with pytest.raises(ValueError) as info:
        dualctl.montecarlo(short(1.0), trials=2, controllers={name: UtDua})
    assert why in str(info.value) and "\n" not in str(info.value)


def test_a_factory_must_be_callable():
    with pytest.raises(TypeError, match="factory"):
        dualctl.montecarlo(short(1.0), trials=2, controllers={"x": UtDua()})


class Zero:
    def reset(self, scenario, seed):
        pass

    def step(self, t, pose, nu, reference):
        return (0.0, 0.0)


def test_the_cost_of_a_python_controller_per_step():
    """The overhead measured for docs/own-controller.md, one thread: eight
    trivial Python controllers (returning ``(0.0, 0.0)``) beside the eight
    built-ins, against the eight built-ins alone; best of five of each.
    Prints the Python controller's time per step (the difference over the
    Python steps) and the built-ins' mean time per step."""
    sc = short(20.0)
    trials = 4
    steps = trials * (sc.k_end + 1)
    python = {f"zero-{i}": Zero for i in range(8)}
    best = {}
    for label, kw in [("plain", {}), ("python", {"controllers": python})]:
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            dualctl.montecarlo(sc, trials=trials, threads=1, **kw)
            times.append(time.perf_counter() - t0)
        best[label] = min(times)
    python_step = (best["python"] - best["plain"]) / (8 * steps)
    builtin_step = best["plain"] / (8 * steps)
    print(
        f"\nper step: a trivial Python controller {python_step * 1e6:.1f} us, "
        f"a built-in (mean of the eight) {builtin_step * 1e6:.1f} us"
    )
    assert math.isfinite(python_step) and builtin_step > 0


def test_the_docs_python_recipe_runs_as_written():
    """docs/own-controller.md's Python block, as written."""
    from conftest import REPO

    text = (REPO / "docs" / "own-controller.md").read_text()
    block = text.split("<!-- own-controller:python -->")[1].split("<!-- /own-controller:python -->")[0]
    code = block.split("```python\n")[1].split("```")[0]
    exec(compile(code, "docs/own-controller.md", "exec"), {"__name__": "docs"})


def test_a_what_if_study_runs_them_at_every_point(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('trials = 2\n[[factor]]\nkey = "trajectory.duration"\nlevels = [2.0, 3.0]\n')
    r = dualctl.study(f, tmp_path / "out", threads=2, controllers={"py-ut-dua": UtDua})
    assert len(r.points) == 2
    for p in r.points:
        c = p["costs"]
        ours = c["cost"][c["controller"] == "py-ut-dua"]
        assert len(ours) == 2
        assert ours.tobytes() == c["cost"][c["controller"] == "UT-DUA"].tobytes()
        assert p["stats"]["controllers"][8]["name"] == "py-ut-dua"
    assert (tmp_path / "out" / "study.csv").read_text().count(",py-ut-dua,") == 2

    class Fails:
        def reset(self, scenario, seed):
            self.duration = scenario.duration

        def step(self, t, pose, nu, reference):
            if self.duration == 3.0:
                raise KeyError("the long point")
            return (0.0, 0.0)

    with pytest.raises(dualctl.ControllerError) as info:
        dualctl.study(f, tmp_path / "out2", threads=1, controllers={"f": Fails})
    assert str(info.value).startswith('controller "f" failed in point 1, trial 0: KeyError')
    assert info.value.point == 1
    assert [x[:3] for x in info.value.failures] == [("f", 1, 0), ("f", 1, 1)]
    assert len(info.value.result.points) == 2


def test_the_mujoco_montecarlo_trial_runs_them():
    pytest.importorskip("mujoco")
    from dualctl.mujoco import montecarlo_trial

    sc = short(1.0)
    rows = montecarlo_trial(sc, 0, controllers={"py-ut-dua": UtDua, "nan": NanLater})
    assert [r["controller"] for r in rows[8:]] == ["py-ut-dua", "nan"]
    by = {r["controller"]: r for r in rows}
    # The same plant draw, noise seed and start: the delegate is UT-DUA.
    assert by["py-ut-dua"]["cost"] == by["UT-DUA"]["cost"]
    assert by["nan"]["diverged"] and by["nan"]["cost"] == math.inf
    # The analysis takes the rows (two trials: Table II needs them).
    rows += montecarlo_trial(sc, 1, controllers={"py-ut-dua": UtDua, "nan": NanLater})
    import pandas as pd

    with pytest.raises(ValueError, match="py-ut-dua. is not a controller"):
        dualctl.analyse(pd.DataFrame(rows))  # names it was not told of
    a = dualctl.analyse(pd.DataFrame(rows), controllers=["py-ut-dua", "nan"]).to_dict()
    assert [c["name"] for c in a["controllers"]][8:] == ["nan", "py-ut-dua"]

    class Raises:
        def reset(self, scenario, seed):
            pass

        def step(self, t, pose, nu, reference):
            raise OSError("sensor gone")

    with pytest.raises(dualctl.ControllerError) as info:
        montecarlo_trial(sc, 3, controllers={"r": Raises})
    assert str(info.value) == 'controller "r" failed in trial 3: OSError: sensor gone'
    assert len(info.value.result) == 9 and info.value.result[8]["diverged"]
