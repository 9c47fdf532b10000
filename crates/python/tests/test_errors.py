"""Bad input -> the right exception and the core's message; a fault-injected
loop never returns a non-finite torque; no Rust panic reaches Python."""

from __future__ import annotations

import math
import subprocess
import threading
import _thread

import numpy as np
import pytest

import dualctl
from dualctl import _dualctl


def test_unknown_kind_and_safety():
    with pytest.raises(ValueError, match=r"unknown controller 'foo' \(expected one of: ekf-hce"):
        dualctl.Controller("foo")
    with pytest.raises(ValueError, match="unknown controller 'bar'"):
        dualctl.simulate("bar")
    with pytest.raises(ValueError, match="unknown safety preset 'tight'"):
        dualctl.Controller("ut-dua", safety="tight")
    assert dualctl.Controller("UT-DUA").kind == "ut-dua"


def test_unknown_and_out_of_range_keys():
    s = dualctl.Scenario.default()
    with pytest.raises(dualctl.ConfigError) as e:
        s.with_values({"controller.nope": 1.0})
    assert e.value.key == "controller.nope" and "a known key" in str(e.value)
    with pytest.raises(dualctl.ConfigError) as e:
        s.with_values({"controller.k_d": 3.0})
    assert str(e.value) == "controller.k_d = 3: must be in (-1, 1)"
    assert (e.value.key, e.value.value, e.value.allowed) == ("controller.k_d", "3", "in (-1, 1)")
    with pytest.raises(dualctl.ConfigError, match=r"controller\.k_d = NaN"):
        s.with_values({"controller.k_d": math.nan})
    with pytest.raises(dualctl.ConfigError, match=r"controller\.nope = 1: must be a known key of \[controller\]"):
        dualctl.Scenario.from_dict({"controller": {"nope": 1}})
    with pytest.raises(dualctl.ConfigError, match="montecarlo.trials"):
        dualctl.montecarlo(trials=1)
    with pytest.raises(dualctl.ConfigError, match="threads"):
        dualctl.montecarlo(trials=2, threads=0)
    with pytest.raises(TypeError):
        s.with_values({"controller.k_d": object()})
    # Round trips.
    t = s.with_values({"trajectory.v0": 1.5})
    assert dualctl.Scenario.from_toml_str(t.to_toml()) == t
    assert dualctl.Scenario.from_dict(t.to_dict()) == t


SEED_ALLOWED = "must be an integer in [0, 9223372036854775807] (2^63 - 1, the largest TOML integer)"


def test_seeds_beyond_the_one_range_are_refused():
    """Issue 25, item 5: a seed above 2^63 - 1 is refused by every
    function taking one, with the schema's one range (it was clamped)."""
    for seed in (2**63, 2**64 - 1):
        for call in (
            lambda: dualctl.simulate("ut-dua", seed=seed),
            lambda: dualctl.montecarlo(trials=2, seed=seed),
            lambda: dualctl.Controller("ut-dua", seed=seed),
            lambda: dualctl.Scenario.from_dict({"simulation": {"seed": seed}}),
            lambda: dualctl.Scenario.default().with_values({"simulation.seed": seed}),
        ):
            with pytest.raises(dualctl.ConfigError) as e:
                call()
            assert e.value.key == "simulation.seed", str(e.value)
            assert SEED_ALLOWED in str(e.value)
            assert str(seed) in str(e.value)
    dualctl.Controller("ut-dua", seed=2**63 - 1)


def test_fixed_length_arrays_check_their_length():
    """Issue 25, item 11: a third friction value was silently dropped."""
    for bad in ([0.1, 0.2, 0.3], [0.1]):
        with pytest.raises(dualctl.ConfigError) as e:
            dualctl.Scenario.from_dict({"robot": {"friction": bad}})
        assert e.value.key == "robot.friction", str(e.value)
        assert "exactly 2 numbers" in str(e.value)
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.Scenario.default().with_values({"controller.q1": [1.0, 1.0, 1.0]})
    assert e.value.key == "controller.q1", str(e.value)


def test_blind_stop_and_change_threshold_are_checked_as_their_keys():
    """Issue 25: the new controller keys from Python, every bad kind of value."""
    s = dualctl.Scenario.default()
    for key in ("controller.blind_stop", "controller.change_threshold"):
        for bad in (math.nan, -math.inf, -1.0, "x", [1.0]):
            with pytest.raises(dualctl.ConfigError) as e:
                s.with_values({key: bad})
            assert e.value.key == key, str(e.value)
        with pytest.raises(TypeError):
            s.with_values({key: None})  # None is no TOML value
    with pytest.raises(dualctl.ConfigError) as e:
        s.with_values({"controller.change_threshold": 0.0})
    assert e.value.key == "controller.change_threshold"
    for ok in (0.0, math.inf, 1e300, 2):
        s.with_values({"controller.blind_stop": ok})
    for ok in (math.inf, 1e300, 40):
        s.with_values({"controller.change_threshold": ok})
    # A blind stop of 0.2 s stops a robot whose sensor freezes for good.
    r = dualctl.simulate(
        "ekf-dua",
        s.with_values({"controller.blind_stop": 0.2, "controller.safety": "robust",
                       "trajectory.duration": 4.0}),
        faults=["freeze@1,duration=2.5"],
    )
    assert r.counters["blind_stops"] > 0, r.counters


@pytest.mark.parametrize(
    "text",
    [
        "[controller]\nperiod = 0.05\nk_d = 3\n",
        "[robot]\nfriction = [0.1, 0.2, 0.3]\n",
        "[controller]\nperiod = \"x\"\n",
        "[controller]\nsafety = \"robustish\"\n",
        "[robot]\nfriction = [0.1, -1.0]\n",
        "[controller]\nnope = 1\n",
        "[trajectory\n",
    ],
)
def test_bad_scenario_files_give_the_clis_message(text, cli, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.Scenario.from_toml(p)
    r = subprocess.run([cli, "scenario", "check", str(p)], capture_output=True, text=True)
    assert r.returncode == 2
    assert str(e.value) in r.stderr
    assert str(e.value).startswith(f"{p}:")
    assert e.value.file == str(p)
    with pytest.raises(OSError, match="cannot read scenario"):
        dualctl.Scenario.from_toml(tmp_path / "missing.toml")


def test_wrong_shapes_and_dtypes():
    c = dualctl.Controller("ut-dua")
    with pytest.raises(ValueError, match=r"pose: expected shape \(3,\)"):
        c.step(0.0, np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match=r"pose: expected shape \(3,\)"):
        c.step(0.0, np.zeros((3, 1)), np.zeros(2))
    with pytest.raises(ValueError, match=r"nu_measured: expected shape \(2,\), got shape \(3,\)"):
        c.step(0.0, [0, 0, 0], [0, 0, 0])
    with pytest.raises(TypeError, match="dtype complex128"):
        c.step(0.0, np.zeros(3, dtype=complex), np.zeros(2))
    with pytest.raises(TypeError, match="got a str"):
        c.step(0.0, "abc", np.zeros(2))
    with pytest.raises(TypeError):
        c.step("now", np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="reference: expected shape"):
        c.step(0.0, np.zeros(3), np.zeros(2), reference=np.zeros((3, 5)))
    with pytest.raises(ValueError, match="t = NaN"):
        c.step(math.nan, np.zeros(3), np.zeros(2))
    # A clock in other units would make the reference integrate for hours.
    with pytest.raises(ValueError, match=r"t = 1.7e9: must be a finite time <= 40.05 s"):
        c.step(1.7e9, np.zeros(3), np.zeros(2))
    # int arrays are real numbers
    tau, _ = c.step(0.0, np.zeros(3, dtype=np.int32), [0, 0])
    assert tau.shape == (2,) and tau.dtype == np.float64
    with pytest.raises(ValueError, match=r"z: expected shape \(27,\)"):
        c.reset_estimate(np.zeros(3))
    with pytest.raises(ValueError, match=r"P: expected shape \(27, 27\)"):
        c.reset_estimate(None, np.eye(3))
    with pytest.raises(ValueError, match="not finite"):
        c.reset_estimate(np.full(27, math.nan))
    assert c.reset_estimate() is True
    assert dualctl.Controller("ntna").reset_estimate() is False
    p = dualctl.Plant(dualctl.Robot.neurobot())
    with pytest.raises(ValueError, match="torque = NaN"):
        p.advance([math.nan, 0.0], 0.05)
    with pytest.raises(ValueError, match="dt = 0"):
        p.advance([0.0, 0.0], 0.0)
    with pytest.raises(dualctl.ConfigError, match=r"robot\.r = -1"):
        dualctl.Robot(r=-1.0)
    with pytest.raises(dualctl.ConfigError, match="simulation.substeps"):
        dualctl.Plant(dualctl.Robot.neurobot(), substeps=0)


def test_bad_faults():
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.simulate("ut-dua", faults=["boom@1"])
    assert e.value.key == "faults" and "boom@1" in str(e.value)
    with pytest.raises(dualctl.ConfigError, match="faults"):
        dualctl.simulate("ut-dua", faults=["spike@1000,magnitude=40"])


@pytest.mark.parametrize("text", ["spike@x", "boom@1", "spike", "spike@1,magnitude=", "spike@1,magnitude=1,magnitude=2"])
def test_a_bad_fault_is_named_once(text):
    """The message names the fault text once, as the value (issue 27: it
    said `faults = "spike@x": must be fault 'spike@x': time 'x' ...`)."""
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.simulate("ut-dua", faults=[text])
    message = str(e.value)
    assert message.count(text) == 1, message
    assert message.startswith(f'faults = "{text}": must be a fault KIND@T[,param=value...]: '), message
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.Scenario.from_toml_str(f'faults = ["{text}"]\n').with_values({})
    assert str(e.value).count(text) == 1, str(e.value)
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.simulate("ut-dua", faults=["spike@x"])
    assert str(e.value) == (
        "faults = \"spike@x\": must be a fault KIND@T[,param=value...]: "
        "time 'x' must be a finite number >= 0 (s)"
    )


def test_fault_injected_loops_never_return_a_non_finite_torque(short):
    rng = np.random.default_rng(7)  # seeded
    bad = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0]
    for kind in dualctl.KINDS:
        for safety in dualctl.SAFETY_PRESETS:
            c = dualctl.Controller(kind, short, safety=safety)
            T = c.period
            plant = dualctl.Plant.for_scenario(short)
            for k in range(300):
                pose, nu = plant.state
                if rng.random() < 0.2:
                    pose = pose.copy()
                    pose[rng.integers(3)] = bad[rng.integers(len(bad))]
                if rng.random() < 0.2:
                    nu = nu.copy()
                    nu[rng.integers(2)] = bad[rng.integers(len(bad))]
                t = k * T if rng.random() > 0.05 else bad[rng.integers(len(bad))]
                ref = None
                if rng.random() < 0.05:
                    ref = np.full((2, 5), bad[rng.integers(len(bad))])
                if ref is None and not (math.isfinite(t) and t <= short.duration + T):
                    with pytest.raises(ValueError, match="must be a finite time"):
                        c.step(t, pose, nu, ref)
                else:
                    tau, d = c.step(t, pose, nu, ref)
                    assert np.isfinite(tau).all(), (kind, safety, k, tau, d)
                    if plant.is_sane():
                        plant.advance(np.clip(tau, -50, 50), T)
    for kind in dualctl.KINDS:
        r = dualctl.simulate(
            kind, short,
            faults=["nan@1", "spike@2,magnitude=40", "freeze@3", "reset@4", "drop@5"],
        )
        assert np.isfinite(r.timeseries["tau_r"]).all()
        assert np.isfinite(r.timeseries["tau_l"]).all()


def test_montecarlo_interrupt_leaves_no_half_state(short):
    calls = []

    def progress(n):
        calls.append(n)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _dualctl.montecarlo(short, 40, 0, 1, progress)
    # A real Ctrl-C (SIGINT delivered to the main thread) while it runs.
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        dualctl.montecarlo(short, trials=200, threads=1)
    timer.join()
    a = dualctl.montecarlo(short, trials=3, threads=1)
    b = dualctl.montecarlo(short, trials=3, threads=2)
    assert a.stats == b.stats
    np.testing.assert_array_equal(a.costs["cost"], b.costs["cost"])


def test_progress_bar_and_help(short, capsys):
    r = dualctl.montecarlo(short, trials=2, progress=True)
    assert r.trials == 2
    assert "trials" in capsys.readouterr().err
    assert "pose: measured (x m, y m, phi rad)" in dualctl.Controller.step.__doc__
    assert "N m" in dualctl.Controller.__doc__ or "torque" in dualctl.Controller.__doc__


def test_integers_beyond_64_bits_get_the_keys_own_range():
    """An int no TOML integer holds is refused with the range the study
    layer states for the key (as for 2^63), not a range of the binding's."""
    base = dualctl.Scenario.default()
    for key in ("simulation.seed", "montecarlo.trials", "simulation.substeps"):
        with pytest.raises(dualctl.ConfigError) as at_2_63:
            base.with_values({key: 2**63})
        for big in (2**70, -(2**70)):
            with pytest.raises(dualctl.ConfigError) as e:
                base.with_values({key: big})
            assert (e.value.key, e.value.value) == (key, str(big))
            assert e.value.allowed == at_2_63.value.allowed


def test_a_mistyped_key_is_answered_with_the_nearest_one():
    """Issue 27, item 12: a typo gets the nearest key, as clap does for flags."""
    s = dualctl.Scenario.default()
    with pytest.raises(dualctl.ConfigError, match=r"did you mean `controller\.k_d`\?"):
        s.with_values({"controller.kd": 0.1})
    with pytest.raises(dualctl.ConfigError, match=r"did you mean `friction`\?"):
        dualctl.Scenario.from_toml_str("[robot]\nfrction = [0.2, 0.2]\n")
