"""Issue 25 #17: every array argument takes any ArrayLike -- a strided or
reversed view (`a[::2]`), a misaligned or Fortran-ordered array, float32 or
int arrays, lists, tuples, numpy scalars -- and gives what the contiguous
float64 array gives; what cannot be converted still gets the package's
clear error."""

from __future__ import annotations

import numpy as np
import pytest

import dualctl
from dualctl import _dualctl


def _strided(values) -> np.ndarray:
    """`values` as a non-contiguous float64 view (every other element)."""
    a = np.zeros(2 * len(values))
    a[::2] = values
    v = a[::2]
    assert not v.flags.c_contiguous
    return v


def _misaligned(values) -> np.ndarray:
    """`values` as a float64 array at an odd address."""
    buf = np.zeros(8 * len(values) + 1, dtype=np.uint8)
    a = np.frombuffer(buf.data, dtype=np.float64, count=len(values), offset=1)
    a.setflags(write=True)
    a[:] = values
    assert not a.flags.aligned
    return a


def _forms(values):
    """The same numbers in every accepted form."""
    v = list(values)
    return {
        "strided": _strided(v),
        "reversed": np.array(v[::-1])[::-1],
        "misaligned": _misaligned(v),
        "float32": np.array(v, dtype=np.float32).astype(np.float64).astype(np.float32),
        "list": v,
        "tuple": tuple(v),
        "numpy scalars": [np.float64(x) for x in v],
    }


def _exact(values):
    """float32-representable values, so that every form is the same number."""
    return [float(np.float32(x)) for x in values]


POSE = _exact([0.1, -0.2, 0.3])
NU = _exact([1.5, -0.5])


def _two_steps(c, sc, pose, nu, ref):
    first = c.step(0.0, pose, nu)[0]
    second = c.step(sc.period, pose, nu, ref, applied_torque=nu, y=nu)[0]
    return first, second


def test_controller_step_takes_any_layout():
    sc = dualctl.Scenario.default()
    ref = np.array([sc.reference(0.0), sc.reference(sc.period)])
    want = _two_steps(dualctl.Controller("ut-dua", sc), sc, np.array(POSE), np.array(NU), ref)
    for name, pose in _forms(POSE).items():
        nu = _forms(NU)[name]
        got = _two_steps(dualctl.Controller("ut-dua", sc), sc, pose, nu, ref)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w, err_msg=name)
    big = np.zeros((4, 10))
    big[::2, ::2] = ref
    refs = {
        "strided": big[::2, ::2],
        "fortran": np.asfortranarray(ref),
        "lists": ref.tolist(),
        "tuples": tuple(map(tuple, ref.tolist())),
        "rows of strided arrays": [_strided(ref[0]), _strided(ref[1])],
    }
    for name, r in refs.items():
        got = _two_steps(dualctl.Controller("ut-dua", sc), sc, POSE, NU, r)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w, err_msg=name)
    # A float32 reference is its float32 values.
    r32 = ref.astype(np.float32)
    want32 = _two_steps(dualctl.Controller("ut-dua", sc), sc, POSE, NU, r32.astype(np.float64))
    got32 = _two_steps(dualctl.Controller("ut-dua", sc), sc, POSE, NU, r32)
    np.testing.assert_array_equal(got32[1], want32[1])


def test_reset_estimate_takes_any_layout():
    c = dualctl.Controller("ekf-dua")
    z = c.estimate * 0.5
    p = c.covariance * 2.0
    c.reset_estimate(z, p)
    want = (c.estimate, c.covariance)
    big_z = np.zeros(2 * len(z))
    big_z[::2] = z
    big_p = np.zeros((2 * len(z), 2 * len(z)))
    big_p[::2, ::2] = p
    for zz, pp in [
        (big_z[::2], big_p[::2, ::2]),
        (z[::-1].copy()[::-1], np.asfortranarray(p)),
        (z.tolist(), p.tolist()),
        (tuple(z), tuple(map(tuple, p))),
    ]:
        d = dualctl.Controller("ekf-dua")
        assert d.reset_estimate(zz, pp)
        np.testing.assert_array_equal(d.estimate, want[0])
        np.testing.assert_array_equal(d.covariance, want[1])


def test_plant_takes_any_layout():
    robot = dualctl.Robot.neurobot()
    want = dualctl.Plant(robot, np.array(POSE), np.array(NU))
    want.advance(np.array(NU), 0.05)
    want.reset(np.array(POSE), np.array(NU))
    want.advance(np.array(NU), 0.05)
    for name, pose in _forms(POSE).items():
        nu = _forms(NU)[name]
        p = dualctl.Plant(robot, pose, nu)
        p.advance(nu, 0.05)
        p.reset(pose, nu)
        p.advance(nu, 0.05)
        np.testing.assert_array_equal(p.pose, want.pose, err_msg=name)
        np.testing.assert_array_equal(p.nu, want.nu, err_msg=name)
    # Integers are real numbers too.
    q = dualctl.Plant(robot, [0, 0, 0], np.array([1, 1]))
    q.advance((0, 0), 0.05)
    assert np.all(np.isfinite(q.pose))


def test_scenario_robot_and_bench_take_any_layout():
    sc = dualctl.Scenario.default()
    times = [0.0, 0.5, 1.25]
    want = sc.references(np.array(times))
    for name, t in _forms(times).items():
        np.testing.assert_array_equal(sc.references(t), want, err_msg=name)
    np.testing.assert_array_equal(sc.references(np.arange(3)), sc.references([0.0, 1.0, 2.0]))
    assert dualctl.Robot(friction=_strided([0.125, 0.375])).friction == (0.125, 0.375)
    assert dualctl.Robot(friction=np.array([0.125, 0.375], dtype=np.float32)).friction == (0.125, 0.375)
    assert dualctl.Robot(friction=[0.125, 0.375]).friction == (0.125, 0.375)
    # Scenario values: strided arrays, numpy ints and floats.
    q1 = sc.with_values({"controller.q1": _strided([2.0, 3.0])})
    assert q1.to_dict()["controller"]["q1"] == [2.0, 3.0]
    n = sc.with_values({"controller.neurons": np.int64(4), "controller.k_d": np.float32(0.25)})
    assert (n.neurons, n.to_dict()["controller"]["k_d"]) == (4, 0.25)
    d = dualctl.Scenario.from_dict({"robot": {"friction": np.array([0.1, 0.9, 0.2])[::2]}})
    assert d.to_dict()["robot"]["friction"] == [0.1, 0.2]
    # The bench's input rows: a strided array or lists.
    rows = np.zeros((6, 12))
    rows[:, 4:6] = 0.1
    rows[:, 0] = np.arange(6) * sc.period
    for inputs in (rows[::2, ::2], rows[::2, ::2].tolist()):
        assert _dualctl._time_steps("ntna", inputs, repeats=1) > 0


def test_what_cannot_be_converted_gets_the_clear_error():
    c = dualctl.Controller("ut-dua")
    with pytest.raises(ValueError, match=r"pose: expected shape \(3,\), got shape \(4,\)"):
        c.step(0.0, np.zeros(8)[::2], NU)
    with pytest.raises(ValueError, match=r"pose: expected shape \(3,\), got shape \(3, 1\)"):
        c.step(0.0, np.zeros((6, 1))[::2], NU)
    with pytest.raises(TypeError, match="nu_measured: expected real numbers, got an array of dtype complex128"):
        c.step(0.0, POSE, np.zeros(4, dtype=complex)[::2])
    with pytest.raises(TypeError, match="pose: expected 3 real numbers, got a str"):
        c.step(0.0, "abc", NU)
    with pytest.raises(ValueError, match=r"reference: expected shape \(2, 5\), got shape \(3, 5\)"):
        c.step(0.0, POSE, NU, np.zeros((6, 5))[::2])
    with pytest.raises(ValueError, match=r"reference row: expected shape \(5,\), got shape \(4,\)"):
        c.step(0.0, POSE, NU, np.zeros((2, 8))[:, ::2])
    with pytest.raises(ValueError, match=r"times: expected shape \(n,\), got shape \(2, 2\)"):
        dualctl.Scenario.default().references(np.zeros((4, 2))[::2])
    with pytest.raises(TypeError, match="times: expected n real numbers, got a str"):
        dualctl.Scenario.default().references("0.5")
    with pytest.raises(ValueError, match=r"friction: expected shape \(2,\), got shape \(3,\)"):
        dualctl.Robot(friction=np.zeros(6)[::2])
    with pytest.raises(ValueError, match=r"torque: expected shape \(2,\), got shape \(3,\)"):
        dualctl.Plant(dualctl.Robot.neurobot()).advance([1.0, 2.0, 3.0], 0.05)


def test_a_wrong_shape_is_worded_one_way_for_arrays_and_lists():
    """One wording, `WHAT: expected shape (..), got shape (..)`, whether the
    argument is a numpy array, a strided view, a list or a tuple (issue 27:
    lists said `expected 2 values, got 3`, the reference `got 3 rows`)."""
    import re

    wording = re.compile(r"[a-zA-Z_ ]+: expected shape \((\d+|n)(, \d+)*,?\), got shape \(\d+(, \d+)*,?\)")
    c = dualctl.Controller("ut-dua")
    plant = dualctl.Plant(dualctl.Robot.neurobot())
    calls = [
        lambda v: c.step(0.0, v(4), NU),                      # pose
        lambda v: c.step(0.0, POSE, v(3)),                    # nu_measured
        lambda v: plant.advance(v(3), 0.05),                  # torque
        lambda v: dualctl.Plant(dualctl.Robot.neurobot(), pose=v(2)),
        lambda v: dualctl.Robot(friction=v(3)),
        lambda v: c.reset_estimate(v(3)),                     # z
        lambda v: c.step(0.0, POSE, NU, [v(5)] * 3),          # reference rows
        lambda v: c.step(0.0, POSE, NU, [v(4), v(4)]),        # a reference row
    ]
    makers = [
        lambda n: np.zeros(n),
        lambda n: np.zeros(2 * n)[::2],
        lambda n: [0.0] * n,
        lambda n: tuple([0.0] * n),
    ]
    seen = 0
    for call in calls:
        for make in makers:
            with pytest.raises(ValueError) as e:
                call(make)
            assert wording.fullmatch(str(e.value)), str(e.value)
            seen += 1
    with pytest.raises(ValueError) as e:
        c.reset_estimate(None, [[0.0] * 3] * 3)
    assert wording.fullmatch(str(e.value)), str(e.value)
    assert str(e.value) == "P: expected shape (27, 27), got shape (3, 3)"
    with pytest.raises(ValueError) as e:
        plant.advance([1.0, 2.0, 3.0], 0.05)
    assert str(e.value) == "torque: expected shape (2,), got shape (3,)"
    assert seen == len(calls) * len(makers)
