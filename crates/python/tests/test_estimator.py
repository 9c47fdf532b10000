"""dualctl.Estimator (issue 28): the estimator of the unknown dynamics alone.

Fed the (x, tau, y) a running Controller learns from, it ends bit for bit
where the controller's estimator ends; `fit` on a recorded `simulate` run
reproduces the run's estimator columns and the controller's final (z, P);
`predict` adds Q_rho exactly; bad inputs raise naming the argument."""

from __future__ import annotations

import _thread
import pathlib
import threading

import numpy as np
import pytest

import dualctl

#: The controller kinds whose estimator is each Estimator kind.
PAIRS = [("ut-dua", "ukf"), ("ekf-dua", "ekf"), ("ut-hce", "ukf"), ("ekf-cau", "ekf")]


def scenario(short: dualctl.Scenario, duration: float = 4.0, **values) -> dualctl.Scenario:
    return short.with_values({"trajectory.duration": duration, "controller.safety": "paper", **values})


def controller_loop(kind: str, est_kind: str, sc: dualctl.Scenario, check_every_step: bool = True):
    """simulate's closed loop (the stepped _IdealLoop: its noise stream)
    driven by a Controller, with an Estimator fed what the controller learns
    from: x_{k-1} = (nu_{k-1}, 1), the torque applied over the last period,
    y_k = nu_k - nu_{k-1}. Returns the controller and the estimator."""
    loop = dualctl._dualctl._IdealLoop(sc)
    c = dualctl.Controller(kind, sc)
    e = dualctl.Estimator(est_kind, sc)
    np.testing.assert_array_equal(e.x, c.x)
    np.testing.assert_array_equal(e.P, c.P)
    nu_prev = None
    while True:
        nu = np.array(loop.nu_measured)
        applied = loop.applied_torque
        tau, diag = c.step(loop.t, loop.pose, nu, applied_torque=applied)
        if nu_prev is not None:
            status, innovation = e.update(np.append(nu_prev, 1.0), applied, nu - nu_prev)
            assert status == diag.update == "ran"
            np.testing.assert_array_equal(innovation, diag.innovation)
            assert e.nis == diag.nis
        if check_every_step or loop.k == loop.k_end:
            np.testing.assert_array_equal(e.estimate, c.estimate)
            np.testing.assert_array_equal(e.covariance, c.covariance)
        nu_prev = nu
        if loop.step(tau) is None:
            break
    assert loop.finished and not loop.diverged
    return c, e


@pytest.mark.parametrize("kind,est_kind", PAIRS)
def test_estimator_follows_a_running_controller_bit_for_bit(kind, est_kind, short):
    # The default measurement noise: the readings the controller got.
    c, e = controller_loop(kind, est_kind, scenario(short))
    assert e.estimate.tobytes() == c.estimate.tobytes()
    assert e.covariance.tobytes() == c.covariance.tobytes()
    # The estimator learned: it moved away from its prior.
    assert not np.array_equal(e.estimate, dualctl.Estimator(est_kind, scenario(short)).estimate)


def test_noise_free_and_other_network_size(short):
    sc = scenario(short, **{"simulation.noise_std": 0.0, "controller.neurons": 3})
    c, e = controller_loop("ut-cau", "ukf", sc, check_every_step=False)
    assert e.neurons == c.neurons == 3 and e.dim == 17
    np.testing.assert_array_equal(e.P, c.P)


def test_update_from_forms_x_and_y_as_the_controller(short):
    sc = scenario(short, 1.0)
    a, b = dualctl.Estimator("ekf", sc), dualctl.Estimator("ekf", sc)
    nu_prev, nu, tau = np.array([0.3, -0.2]), np.array([0.41, -0.05]), np.array([0.02, 0.01])
    ra = a.update(np.append(nu_prev, 1.0), tau, nu - nu_prev)
    rb = b.update_from(nu_prev, nu, tau)
    assert ra[0] == rb[0] == "ran"
    np.testing.assert_array_equal(ra[1], rb[1])
    np.testing.assert_array_equal(a.P, b.P)
    np.testing.assert_array_equal(a.x, b.x)


@pytest.mark.parametrize("kind,est_kind", PAIRS[:2])
def test_fit_on_a_recorded_run_reproduces_the_controller(kind, est_kind, short):
    sc = scenario(short)
    run = dualctl.simulate(kind, sc)
    ts = run.timeseries
    nu = np.stack([ts["nu_r_meas"], ts["nu_l_meas"]], 1)
    tau = np.stack([ts["tau_r"], ts["tau_l"]], 1)
    e = dualctl.Estimator(est_kind, sc)
    out = e.fit(nu, tau)
    # Per row, the run's own estimator columns, to the bit.
    np.testing.assert_array_equal(out["innovation"], np.stack([ts["innov_r"], ts["innov_l"]], 1))
    np.testing.assert_array_equal(out["nis"], ts["nis"])
    np.testing.assert_array_equal(out["trace_p"], ts["trace_p"])
    assert list(out["update"]) == list(ts["update"])
    assert out["update"][0] == "first-step" and np.isnan(out["nis"][0])
    # The final (z, P): the controller's after the same run.
    c, _ = controller_loop(kind, est_kind, sc, check_every_step=False)
    assert e.x.tobytes() == c.x.tobytes()
    assert e.P.tobytes() == c.P.tobytes()
    # fit continues from the estimator's state: two halves equal the whole.
    h = dualctl.Estimator(est_kind, sc)
    k = len(nu) // 2
    h.fit(nu[: k + 1], tau[: k + 1])
    second = h.fit(nu[k:], tau[k:])
    np.testing.assert_array_equal(second["nis"][1:], out["nis"][k + 1 :])
    np.testing.assert_array_equal(h.P, e.P)
    # Any layout and nested lists are accepted (as every array argument).
    s = dualctl.Estimator(est_kind, sc)
    s.fit(np.asfortranarray(nu), tau.tolist())
    np.testing.assert_array_equal(s.x, e.x)


def test_predict_adds_q_rho_exactly(short):
    for est_kind in ("ekf", "ukf"):
        sc = scenario(short, 1.0, **{"controller.q_rho": 1e-3})
        e = dualctl.Estimator(est_kind, sc)
        e.update_from([0.1, 0.2], [0.15, 0.1], [0.05, -0.02])
        before, z = e.P, e.x
        e.predict()
        np.testing.assert_array_equal(e.P, before + 1e-3 * np.eye(e.dim))
        np.testing.assert_array_equal(e.x, z)
        np.testing.assert_array_equal(e.Q, 1e-3 * np.eye(e.dim))
        np.testing.assert_array_equal(e.R, 1e-4 * np.eye(2))


def test_settings_z0_and_reset(short):
    sc = scenario(short, 1.0, **{"controller.p0": 0.25})
    e = dualctl.Estimator("UKF", sc, seed=7)
    np.testing.assert_array_equal(e.P, 0.25 * np.eye(27))
    np.testing.assert_array_equal(e.x, dualctl.Controller("ut-dua", sc, seed=7).x)
    assert e.kind == "ukf" and e.nis is None
    assert dualctl.Estimator("ekf", sc).scenario == sc
    assert repr(e) == 'Estimator("ukf", neurons=5, dim=27)'
    z0 = np.linspace(-0.1, 0.1, 27)
    g = dualctl.Estimator("ekf", sc, z0=z0)
    np.testing.assert_array_equal(g.x, z0)
    g.update_from([0.1, 0.2], [0.15, 0.1], [0.05, -0.02])
    assert g.nis is not None and g.nis > 0
    g.reset()
    np.testing.assert_array_equal(g.x, z0)
    np.testing.assert_array_equal(g.P, 0.25 * np.eye(27))
    g.reset(np.zeros(27) + 0.5, 2 * np.eye(27))
    np.testing.assert_array_equal(g.P, 2 * np.eye(27))
    # x and P are copies: writing them does not touch the estimator.
    x = g.x
    x[:] = 9.0
    assert g.x[0] == 0.5
    with pytest.raises(AttributeError):
        g.x = np.zeros(27)  # type: ignore[misc]


def test_moments(short):
    sc = scenario(short, 1.0)
    for est_kind, kind in (("ekf", "ekf-dua"), ("ukf", "ut-dua")):
        e = dualctl.Estimator(est_kind, sc)
        m = e.moments([0.2, -0.1, 1.0], [0.2, 0.2])
        assert m["f_hat"].shape == (2,) and m["g_hat"].shape == (2, 2)
        assert m["n_gg"].shape == (2, 2) and m["n_gf"].shape == (2,) and m["exact"] is True
        # Ĝ is G̃(ĝ) = [[g1, g2], [g2, g1]] of the last two weights.
        g1, g2 = e.x[-2:]
        if est_kind == "ekf":
            np.testing.assert_array_equal(m["g_hat"], [[g1, g2], [g2, g1]])
        # N_GG is a covariance term: symmetric, positive semi-definite.
        np.testing.assert_array_equal(m["n_gg"], m["n_gg"].T)
        assert np.all(np.linalg.eigvalsh(m["n_gg"]) >= 0)
        # Moments leave (z, P) alone.
        before = e.P
        e.moments([0.3, 0.1, 1.0], [1.0, 1.0])
        np.testing.assert_array_equal(e.P, before)


def test_bad_inputs_name_the_argument(short):
    sc = scenario(short, 1.0)
    with pytest.raises(dualctl.ConfigError, match=r'kind = "kf".*ekf.*ukf') as ei:
        dualctl.Estimator("kf", sc)
    assert ei.value.key == "kind"
    with pytest.raises(ValueError, match=r"z0: expected shape \(27,\), got shape \(3,\)"):
        dualctl.Estimator("ekf", sc, z0=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"z0\[4\] = NaN: must be finite"):
        dualctl.Estimator("ekf", sc, z0=np.where(np.arange(27) == 4, np.nan, 0.1))
    with pytest.raises(dualctl.ConfigError, match=r"z0"):
        dualctl.Estimator("ukf", sc, z0=np.zeros(27))  # a zero gain: inert
    e = dualctl.Estimator("ukf", sc)
    with pytest.raises(ValueError, match=r"x_prev: expected shape \(3,\), got shape \(2,\)"):
        e.update([0.1, 0.2], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"y\[1\] = inf: must be finite"):
        e.update([0.1, 0.2, 1.0], [0.0, 0.0], [0.0, np.inf])
    with pytest.raises(ValueError, match=r"tau_prev\[0\] = NaN: must be finite"):
        e.update_from([0.1, 0.2], [0.1, 0.2], [np.nan, 0.0])
    with pytest.raises(TypeError, match=r"nu: expected real numbers"):
        e.fit(np.array([["a", "b"]]), np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"nu: expected shape \(K, 2\), got shape \(4, 3\)"):
        e.fit(np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"tau: expected shape \(4, 2\) \(the rows of nu\), got shape \(3, 2\)"):
        e.fit(np.zeros((4, 2)), np.zeros((3, 2)))
    bad = np.zeros((4, 2))
    bad[2, 1] = np.nan
    before = e.P
    with pytest.raises(ValueError, match=r"nu\[2, 1\] = NaN: must be finite"):
        e.fit(bad, np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"P: expected shape \(27, 27\)"):
        e.reset(None, np.eye(3))
    with pytest.raises(ValueError, match=r"P\[0, 1\] = inf: must be finite"):
        p = np.eye(27)
        p[0, 1] = np.inf
        e.reset(None, p)
    with pytest.raises(ValueError, match=r"q4\[0\] = NaN"):
        e.moments([0.0, 0.0, 1.0], [np.nan, 0.0])
    # A refused input changed nothing.
    np.testing.assert_array_equal(e.P, before)
    # Empty and one-row runs: nothing to learn.
    out = e.fit(np.zeros((1, 2)), np.zeros((1, 2)))
    assert list(out["update"]) == ["first-step"] and out["innovation"].shape == (1, 2)
    assert e.fit(np.zeros((0, 2)), np.zeros((0, 2)))["nis"].shape == (0,)
    np.testing.assert_array_equal(e.P, before)


def test_fit_releases_the_gil(short):
    sc = scenario(short, 1.0)
    rng = np.random.default_rng(0)
    nu = np.cumsum(rng.normal(0, 0.01, (40_000, 2)), 0)
    tau = rng.normal(0, 0.05, (40_000, 2))
    e = dualctl.Estimator("ukf", sc)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        out = e.fit(nu, tau)
    finally:
        stop.set()
        t.join()
    assert np.all(np.isfinite(out["nis"][1:]))
    # The other thread ran while fit was busy (about 0.15 s of UKF steps).
    assert len(ticks) > 10


def test_ctrl_c_stops_fit_with_the_estimator_unchanged(short):
    sc = scenario(short, 1.0)
    rng = np.random.default_rng(1)
    nu = np.cumsum(rng.normal(0, 0.01, (2_000_000, 2)), 0)
    tau = rng.normal(0, 0.05, (2_000_000, 2))
    e = dualctl.Estimator("ukf", sc)
    e.update_from([0.1, 0.2], [0.15, 0.1], [0.05, -0.02])
    before_x, before_p = e.x, e.P
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            e.fit(nu, tau)
    finally:
        timer.cancel()
    np.testing.assert_array_equal(e.x, before_x)
    np.testing.assert_array_equal(e.P, before_p)


def test_the_docs_snippet_runs():
    """docs/python.md's Estimator snippet, as pasted (it cannot rot)."""
    doc = (pathlib.Path(__file__).resolve().parents[3] / "docs" / "python.md").read_text()
    section = doc.split("## System identification: `Estimator`", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "docs/python.md", "exec"), {})


@pytest.mark.parametrize("est_kind", ["ekf", "ukf"])
def test_a_refused_update_keeps_z_and_adds_q_rho(est_kind, short):
    # Finite but absurd inputs overflow the innovation covariance: the core
    # refuses the update (the controller's "numerical" status).
    e = dualctl.Estimator(est_kind, scenario(short, 1.0))
    p, z = e.P, e.x
    assert e.update([1e200, 1e200, 1.0], [1e200, 1e200], [0.0, 0.0]) == ("numerical", None)
    np.testing.assert_array_equal(e.P, p + e.Q)
    np.testing.assert_array_equal(e.x, z)
    assert e.nis is None
