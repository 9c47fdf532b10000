"""Issue 29 on MuJoCo: your own controllers on ``python -m dualctl.mujoco``
(``--controller NAME=module:attr``) and the wheel slip it logs."""

import csv
import json
import math
import sys

import numpy as np
import pytest

import dualctl

mujoco = pytest.importorskip("mujoco")  # the package depends on it: never skipped in CI

from dualctl.mujoco import MujocoPlant, montecarlo_trial, run_loop, summarize  # noqa: E402
from dualctl.mujoco.__main__ import main  # noqa: E402
from dualctl.mujoco.plant import SLIP_THRESHOLD  # noqa: E402

# A module of controllers, imported by the command line from the current
# directory (the test's folder), as `python -m` would.
MODULE = '''
import math
import dualctl


class UtDua:
    """UT-DUA by delegation, built for the trial's seed."""

    def reset(self, scenario, seed):
        self.c = dualctl.Controller("ut-dua", scenario)
        self.c.reset_estimate(scenario.prior_draw(seed))

    def step(self, t, pose, nu, reference):
        return self.c.step(t, pose, nu, reference)[0]


class Zero:
    def reset(self, scenario, seed):
        pass

    def step(self, t, pose, nu, reference):
        return (0.0, 0.0)


class Boom:
    def reset(self, scenario, seed):
        pass

    def step(self, t, pose, nu, reference):
        raise RuntimeError("sensor gone")


NOT_A_FACTORY = 3
'''


@pytest.fixture
def here(tmp_path, monkeypatch):
    """A folder holding ``mj_own_ctl.py``, the current directory, with
    sys.path restored afterwards."""
    (tmp_path / "mj_own_ctl.py").write_text(MODULE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    sys.modules.pop("mj_own_ctl", None)
    yield tmp_path
    sys.modules.pop("mj_own_ctl", None)


def _costs(folder):
    return list(csv.DictReader(open(folder / "costs.csv", encoding="utf-8")))


# ------------------------------------------------------------ wheel slip


def _plant(friction, nu=(0.0, 0.0)):
    s = dualctl.Scenario.default()
    return MujocoPlant(s.robot(), dict(s.mujoco, floor_friction=friction), period=0.05, nu=nu)


def test_slip_is_nil_rolling_at_constant_speed_on_a_high_friction_floor():
    p = _plant(1.0, nu=(2.0, 2.0))
    hold = np.array(p.robot.friction) * 2.0  # the viscous torque at 2 rad/s
    for _ in range(40):  # 2 s
        p.advance(hold)
    assert np.allclose(p.nu, 2.0, atol=0.01)  # it kept rolling at 2 rad/s (0.125 m/s)
    assert p.slip_peak < 1e-4 and p.slip_time == 0.0 and p.slip_first is None
    # The identity behind it: r omega equals the wheel centres' speed.
    v = np.hypot(*p.data.qvel[0:2])
    assert abs(p.robot.r * p.nu[0] - v) < 1e-4


def test_full_motor_torque_stays_within_the_friction_cone_of_a_high_friction_floor():
    p = _plant(1.0)
    for _ in range(20):
        p.advance((6.24, 6.24))  # the motors' continuous torque, from rest
    assert p.slip_peak < SLIP_THRESHOLD / 5 and p.slip_first is None


def test_torque_beyond_the_friction_cone_spins_the_wheels_and_braking_skids_them():
    p = _plant(0.05)  # mu = 0.05: the cone allows about 0.05 m g r per wheel
    for _ in range(20):  # 1 s at 6.24 N m
        p.advance((6.24, 6.24))
    assert p.slip_peak > 0.5 and p.slip_first is not None and p.slip_first <= 0.002
    assert p.slip_time == pytest.approx(1.0, abs=0.01)  # slipping all the time
    assert np.all(p.period_slip > 0.5)  # spinning: r omega ahead of the ground
    v = float(np.hypot(*p.data.qvel[0:2]))
    assert p.robot.r * p.nu[0] > 3 * v
    # Wheels braked hard while the robot slides forward: s < 0 (skidding).
    q = _plant(0.05, nu=(10.0, 10.0))
    q.advance((-6.24, -6.24))
    assert np.all(q.period_slip < -0.1) and q.slip_first is not None


def test_slip_is_logged_in_the_time_series_and_summarised():
    # PTNA (unlimited torque) asked for a step in the reference speed on
    # the default floor: its first torques exceed the friction cone.
    s = dualctl.Scenario.default().with_values({"trajectory.duration": 1.0, "trajectory.ramp": 0.1})
    p = MujocoPlant(s.robot(), s.mujoco, period=s.period)
    r = run_loop("ptna", s, p, seed=0, duration=1.0)
    assert not r.diverged
    c = r.columns
    assert len(c["slip_r"]) == len(c["t"]) == 21
    peak = float(np.max(np.abs(np.r_[c["slip_r"], c["slip_l"]])))
    # The per-period peaks' largest is the run's (both from 1 ms samples).
    assert peak == pytest.approx(r.slip_peak, rel=1e-12) and peak > SLIP_THRESHOLD
    first = np.nonzero(np.maximum(np.abs(c["slip_r"]), np.abs(c["slip_l"])) > SLIP_THRESHOLD)[0][0]
    assert c["t"][first - 1] < r.slip_first <= c["t"][first] + 1e-12
    summ = summarize("PTNA", r, s.period, 0.0, 0.5)
    assert summ["peak_slip_speed"] == r.slip_peak
    assert summ["first_slip_time"] == r.slip_first and 0 < summ["time_slipping"] <= 1.0


# ------------------------------------------------------- own controllers


def test_the_montecarlo_trial_gives_a_delegate_the_builtins_run_and_slip(here, monkeypatch):
    monkeypatch.syspath_prepend(str(here))
    import mj_own_ctl

    sc = dualctl.Scenario.default().with_values({"trajectory.duration": 1.0, "trajectory.ramp": 0.1})
    rows = montecarlo_trial(sc, 0, controllers={"mine": mj_own_ctl.UtDua})
    by = {r["controller"]: r for r in rows}
    for k in ("cost", "partial_cost", "max_torque", "slip_peak", "slip_time", "slip_first"):
        assert by["mine"][k] == by["UT-DUA"][k], k
    with pytest.raises(ValueError, match="is a built-in controller's name"):
        montecarlo_trial(sc, 0, controllers={"Ut-Dua": mj_own_ctl.UtDua})
    with pytest.raises(ValueError, match="differ only in case"):
        montecarlo_trial(sc, 0, controllers={"a": mj_own_ctl.Zero, "A": mj_own_ctl.Zero})


@pytest.mark.parametrize("threads", ["1", "2"])
def test_the_command_line_runs_a_controller_from_the_current_directory(here, threads):
    out = here / "mc"
    args = ["montecarlo", "--trials", "2", "--duration", "1", "--threads", threads, "--out", str(out),
            "--controller", "mine=mj_own_ctl:UtDua", "--controller", "still=mj_own_ctl:Zero"]
    assert main(args) == 0
    rows = _costs(out)
    assert [r["controller"] for r in rows[:10]] == [
        dualctl.Controller(k).label for k in dualctl.KINDS] + ["mine", "still"]
    by = {(r["trial"], r["controller"]): r for r in rows}
    for t in ("0", "1"):
        # Common random numbers: the delegate's run is UT-DUA's.
        for k in ("cost", "max_torque", "slip_peak", "slip_time", "slip_first"):
            assert by[(t, "mine")][k] == by[(t, "UT-DUA")][k]
        assert by[(t, "still")]["max_torque"] == "0.0"
    stats = json.loads((out / "stats.json").read_text())
    assert [c["name"] for c in stats["controllers"]][8:] == ["mine", "still"]
    assert stats == dualctl.analyse(out / "costs.csv", controllers=["mine", "still"]).to_dict()
    mine = next(c for c in stats["controllers"] if c["name"] == "mine")
    ut = next(c for c in stats["controllers"] if c["name"] == "UT-DUA")
    assert mine["median"] == ut["median"] and mine["rank"] is None
    assert "| mine " in (out / "report.md").read_text() or "mine" in (out / "report.md").read_text()
    assert "mine" in (out / "summary.csv").read_text()


def test_the_command_line_runs_one_in_the_experiment(here):
    sc = here / "short.toml"
    sc.write_text("[experiment]\nduration = 2.0\nreset_time = 1.0\n")
    out = here / "ex"
    assert main(["experiment", "line-reset", "--scenario", str(sc), "--controllers", "ntna",
                 "--controller", "still=mj_own_ctl:Zero", "--out", str(out)]) == 0
    summ = json.loads((out / "summary.json").read_text())
    assert [s["controller"] for s in summ["summaries"]] == ["NTNA", "still"]
    still = summ["summaries"][1]
    assert still["peak_applied_torque"] == 0.0 and not still["diverged"]
    assert still["time_slipping"] == 0.0 and still["first_slip_time"] is None
    ts = list(csv.DictReader(open(out / "timeseries-still.csv")))
    assert len(ts) == 401 and {r["tau_r"] for r in ts} == {"0.0"} and "slip_r" in ts[0]


def test_a_failing_controller_fails_its_runs_the_rest_is_written(here, capsys):
    out = here / "mc"
    assert main(["montecarlo", "--trials", "2", "--duration", "1", "--threads", "1", "--out", str(out),
                 "--controller", "boom=mj_own_ctl:Boom"]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == 'error: controller "boom" failed in trial 0: RuntimeError: sensor gone (and 1 more failed runs)'
    rows = [r for r in _costs(out) if r["controller"] == "boom"]
    assert len(rows) == 2 and all(r["diverged"] == "true" and r["cost"] == "inf" for r in rows)
    assert (out / "stats.json").exists()
    # In the experiment: the other runs and the outputs, no time series of it.
    sc = here / "short.toml"
    sc.write_text("[experiment]\nduration = 1.0\nreset_time = 0.5\n")
    ex = here / "ex"
    assert main(["experiment", "tracking", "--scenario", str(sc), "--controllers", "ntna",
                 "--controller", "boom=mj_own_ctl:Boom", "--out", str(ex)]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == 'error: controller "boom" failed in tracking, seed 0: RuntimeError: sensor gone'
    summ = json.loads((ex / "summary.json").read_text())
    assert [(s["controller"], s["diverged"]) for s in summ["summaries"]] == [("NTNA", False), ("boom", True)]
    assert (ex / "timeseries-ntna.csv").exists() and not (ex / "timeseries-boom.csv").exists()


@pytest.mark.parametrize("value, words", [
    ("mine", "must be NAME=module:attr"),
    ("=mj_own_ctl:UtDua", "the name is empty"),
    ("UT-DUA=mj_own_ctl:UtDua", "is a built-in controller's name"),
    ("ce-rls=mj_own_ctl:UtDua", "is a built-in controller's name"),
    ("a,b=mj_own_ctl:UtDua", "holds a comma"),
    ("mine=mj_own_ctl", "the factory must be module:attr"),
    ("mine=no_such_module_here:UtDua", "cannot import module 'no_such_module_here'"),
    ("mine=mj_own_ctl:Missing", "module 'mj_own_ctl' has no attribute 'Missing'"),
    ("mine=mj_own_ctl:NOT_A_FACTORY", "is a int, not a factory"),
])
@pytest.mark.parametrize("cmd", ["montecarlo", "experiment"])
def test_bad_controller_values_are_refused_in_one_line_writing_nothing(here, capsys, value, words, cmd):
    out = here / "never"
    args = (["montecarlo", "--trials", "2", "--duration", "1"] if cmd == "montecarlo"
            else ["experiment", "tracking", "--duration", "1"])
    assert main(args + ["--controller", value, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: --controller = {value!r}: ") and words in err, err
    assert not out.exists()


def test_two_names_that_differ_only_in_case_are_refused(here, capsys):
    out = here / "never"
    assert main(["montecarlo", "--trials", "2", "--duration", "1", "--out", str(out),
                 "--controller", "mine=mj_own_ctl:UtDua", "--controller", "MINE=mj_own_ctl:Zero"]) == 2
    assert "given twice" in capsys.readouterr().err and not out.exists()
