"""One name per concept (issue 28): the health columns of timeseries.csv
and Run.timeseries carry the core's names, those of Diagnostics and its
counters; flags come out as booleans; the controller answers to filterpy's
``x`` and ``P``; the quick-start loop is one to copy."""

from __future__ import annotations

import math
import pathlib
import runpy

import numpy as np
import pytest

import dualctl

REPO = pathlib.Path(__file__).resolve().parents[3]


def _last_diagnostics(kind: str, scenario: dualctl.Scenario) -> dualctl.Diagnostics:
    plant = dualctl.Plant.for_scenario(scenario)
    c = dualctl.Controller(kind, scenario)
    for k in range(5):
        pose, nu = plant.state
        tau, d = c.step(k * c.period, pose, nu)
        plant.advance(tau, c.period)
    return d


def test_health_columns_are_the_diagnostics_names(short):
    """After ``update``, every column is a Diagnostics field or
    ``counters.<key>`` of Diagnostics.counters; the counters of the last
    row are Run.counters (run.json's counters), key for key."""
    d = _last_diagnostics("ut-dua", short)
    cols = dualctl.TIMESERIES_COLUMNS
    health = cols[cols.index("update"):]
    counters = [c for c in health if c.startswith("counters.")]
    assert counters, health
    for name in health:
        if name.startswith("counters."):
            assert name[len("counters."):] in d.counters, name
        else:
            assert hasattr(d, name), name
    run = dualctl.simulate("ut-dua", short, seed=3, faults=["nan@1,duration=0.5"])
    assert set(run.counters) == set(d.counters) == set(dualctl.Controller("ntna").counters)
    for name in counters:
        assert run.timeseries[name][-1] == run.counters[name[len("counters."):]], name
    assert run.counters["bad_measurement"] > 0
    # No second spelling of a counter survives (the names before issue 28).
    for old in ("n_bad", "n_reopened", "n_covariance", "n_plant_change", "gain_cond"):
        assert old not in cols, old


def test_flags_are_booleans(short):
    """Every flag column (a bool field of Diagnostics, and the plant's
    ``plant_saturated``) is a bool array, and a bool column of to_pandas,
    as ``diverged`` is; no other column is."""
    pd = pytest.importorskip("pandas")
    d = _last_diagnostics("ut-dua", short)
    flags = {n for n in dualctl.TIMESERIES_COLUMNS if isinstance(getattr(d, n, None), bool)}
    flags.add("plant_saturated")
    assert {"saturated", "timing_fault", "gain_suspect", "measurement_fault"} <= flags
    run = dualctl.simulate("ut-dua", short.with_values({"controller.torque_limit": 2.0}), seed=1)
    ts = run.timeseries
    assert {n for n, a in ts.items() if a.dtype == np.bool_} == flags
    assert ts["saturated"].any() and not ts["saturated"].all()
    df = run.to_pandas()
    for name in flags:
        assert df[name].dtype == bool, name
    assert pd.api.types.is_integer_dtype(df["counters.saturated"])
    assert df["counters.saturated"].iloc[-1] == df["saturated"].sum()
    assert isinstance(run.diverged, bool)


@pytest.mark.parametrize("kind", ["ut-dua", "ekf-hce"])
def test_x_and_P_are_estimate_and_covariance(kind, short):
    """filterpy's names: ``x`` is ``estimate``, ``P`` is ``covariance``,
    read-only copies; None for the non-adaptive controllers."""
    plant = dualctl.Plant.for_scenario(short)
    c = dualctl.Controller(kind, short)
    for k in range(10):
        pose, nu = plant.state
        tau, _ = c.step(k * c.period, pose, nu)
        plant.advance(tau, c.period)
    np.testing.assert_array_equal(c.x, c.estimate)
    np.testing.assert_array_equal(c.P, c.covariance)
    assert c.x.shape == (c.P.shape[0],) and c.P.shape == (c.P.shape[0], c.P.shape[0])
    c.x[0] += 1.0  # a copy: the controller's estimate is not written
    np.testing.assert_array_equal(c.x, c.estimate)
    for name in ("x", "P"):
        with pytest.raises(AttributeError):
            setattr(c, name, c.estimate)
    ntna = dualctl.Controller("ntna", short)
    assert ntna.x is None and ntna.P is None


def test_wrap_is_minus_pi_to_pi():
    """The quick-start's angle wrap: into (-pi, pi], pi itself kept."""
    ns = runpy.run_path(str(REPO / "examples" / "python" / "quickstart.py"), run_name="not_main")
    wrap = ns["wrap"]
    for a, want in ((0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (1.5 * math.pi, -0.5 * math.pi),
                    (-1.5 * math.pi, 0.5 * math.pi), (7.0, 7.0 - 2 * math.pi), (-0.1, -0.1)):
        assert wrap(a) == pytest.approx(want, abs=1e-12), a
        assert -math.pi < wrap(a) <= math.pi


def test_quickstart_is_a_loop_to_copy(capsys):
    """examples/python/quickstart.py runs; its limit clips the torque, and
    the clipped torque is what its controller is told (``applied_torque``):
    its estimate is that of a replay told the clipped torques, not that of
    one left to assume its own torques were applied; its cost is summed
    with the heading error wrapped."""
    path = REPO / "examples" / "python" / "quickstart.py"
    ns = runpy.run_path(str(path))
    out = capsys.readouterr().out
    assert out.startswith("UT-DUA, own loop: cost C = "), out
    assert "applied_torque=applied" in path.read_text()

    def replay(tell: bool):
        sc, limit = ns["scenario"], ns["limit"]
        plant = dualctl.Plant.for_scenario(sc)
        ctrl = dualctl.Controller("ut-dua", sc)
        rng = np.random.default_rng(0)
        applied, clipped, cost = None, 0, 0.0
        for k in range(sc.k_end + 1):
            t = k * ctrl.period
            pose, nu = plant.state
            tau, _ = ctrl.step(t, pose, nu + rng.normal(0.0, 0.01, 2),
                               applied_torque=applied if tell else None)
            applied = np.clip(tau, -limit, limit)
            clipped += int((applied != tau).any())
            plant.advance(applied, ctrl.period)
            err = sc.reference(t)[:3] - pose
            err[2] = math.atan2(math.sin(err[2]), math.cos(err[2]))
            cost += float(err @ err) if k else 0.0
        return ctrl.estimate, clipped, cost

    told, clipped, cost = replay(True)
    assert clipped > 0
    np.testing.assert_array_equal(ns["ctrl"].estimate, told)
    assert ns["cost"] == pytest.approx(cost, rel=1e-12)
    untold, _, _ = replay(False)
    assert (untold != told).any()
