"""Closed loops of dualctl's controllers on the MuJoCo plant, the Section
IV-B tests and the Monte Carlo of Section IV-A, with the CLI's figures of
merit (``Summary`` of ``dualctl_sim::experiment``, Table II's costs)."""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import dualctl

from .plant import MujocoPlant

#: Columns of the MuJoCo timeseries CSVs: the CLI's names where they exist,
#: then ``x_true, y_true, phi_true`` (ground truth, differs from x, y, phi
#: with odometry) and ``slip_r, slip_l``: each wheel's longitudinal slip
#: speed ``s = r omega - v_c`` (m/s, plant.py) of largest magnitude over the
#: period that ends at ``t`` (1 ms samples; at ``t = 0`` the start's).
COLUMNS = (
    "t", "x", "y", "phi", "nu_r", "nu_l", "nu_r_meas", "nu_l_meas",
    "x_ref", "y_ref", "phi_ref", "tau_r", "tau_l", "trace_p",
    "tau_req_r", "tau_req_l", "plant_saturated", "pose_error", "update", "nis",
    "x_true", "y_true", "phi_true", "slip_r", "slip_l",
)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class LoopResult:
    """One controller's run: ``columns`` (name -> numpy array), ``diverged``,
    ``diverged_at``, ``cost`` (``inf`` when diverged), ``partial_cost``,
    ``max_torque``, the wall time of the MuJoCo steps and of the controller
    steps (s), and the wheel slip (plant.py, 1 ms samples up to the end or
    the divergence): ``slip_peak`` the largest ``|s|`` of either wheel
    (m/s), ``slip_time`` the seconds with ``|s| > SLIP_THRESHOLD`` on
    either wheel, ``slip_first`` the first such time (s, ``None``: never)."""

    def __init__(self) -> None:
        self.columns: Dict[str, np.ndarray] = {}
        self.diverged = False
        self.diverged_at: Optional[float] = None
        self.cost = 0.0
        self.partial_cost = 0.0
        self.max_torque = 0.0
        self.mujoco_seconds = 0.0
        self.controller_seconds = 0.0
        self.steps = 0
        self.slip_peak = 0.0
        self.slip_time = 0.0
        self.slip_first: Optional[float] = None


class _Own:
    """A ``dualctl.PythonController`` with ``Controller``'s ``step`` and
    ``period`` (no diagnostics; the applied torque is not passed on)."""

    def __init__(self, c: Any, period: float) -> None:
        self.c, self.period = c, period

    def step(self, t, pose, nu, reference, applied_torque=None):
        ref = tuple(tuple(float(x) for x in row) for row in reference)
        tau = np.asarray(self.c.step(t, tuple(pose), tuple(nu), ref), dtype=float)
        if tau.shape != (2,):
            raise ValueError(f"step must return the torque (tau_r, tau_l): two numbers, not shape {tau.shape}")
        return tau, None

    def reset_estimate(self, z: Any) -> None:
        """The line test's estimator reset: passed on if the controller has
        ``reset_estimate``; a controller without one is not reset."""
        f = getattr(self.c, "reset_estimate", None)
        if callable(f):
            f(z)


def check_names(names: Sequence[str]) -> None:
    """Refuses custom controller names as ``dualctl.montecarlo`` does (the
    Rust ``check_name``: not empty, no comma, quote, slash or control
    character, not a built-in's name or label in any case), and two names
    that differ only in case; a ``ValueError`` in one line."""
    seen: Dict[str, str] = {}
    for n in names:
        if not isinstance(n, str):
            raise TypeError("controllers: keys must be str (the names)")
        low = n.lower()
        if low in seen:
            raise ValueError(f"controllers: controller names {seen[low]!r} and {n!r} differ only in case")
        seen[low] = n
    if not names:
        return
    try:  # the names are checked before the (empty) table
        dualctl.analyse({"trial": [], "controller": [], "cost": [], "diverged": []}, controllers=list(names))
    except ValueError as e:
        if str(e).startswith("controllers:"):
            raise ValueError(str(e)) from None


def run_loop(
    kind: str,
    scenario: "dualctl.Scenario",
    plant: MujocoPlant,
    *,
    seed: int,
    duration: float,
    hook: Optional[Callable[[int, "dualctl.Controller"], None]] = None,
    record: bool = True,
    divergence_speed: float = 1e3,
    z0: Optional[np.ndarray] = None,
    controller: Any = None,
) -> LoopResult:
    """Controller ``kind`` (settings and reference from ``scenario``, prior
    draw of ``seed``) on ``plant`` for ``duration`` s: ``round(duration/T)+1``
    control instants; at each, ``hook(k, controller)`` runs first (the line
    test's reset), the controller sees ``plant.measure()`` and is told the
    torque MuJoCo applied over the last period. Cost ``sum ||p_r - p||^2``
    over the instants (true pose, angle wrapped), as the CLI's.

    ``controller``: a ``dualctl.PythonController`` (already ``reset``) run
    instead of ``kind`` (docs/own-controller.md); it is told nothing of the
    applied torque, and a non-finite torque is a divergence."""
    if controller is not None:
        ctrl = _Own(controller, scenario.period)
    elif z0 is None:
        ctrl = dualctl.Controller(kind, scenario, seed=seed)
    else:  # a Monte Carlo trial's seed (> 2^63) as its prior draw
        ctrl = dualctl.Controller(kind, scenario)
        ctrl.reset_estimate(z0)
    T = ctrl.period
    steps = int(round(duration / T))
    out = LoopResult()
    out.steps = steps
    rows: List[tuple] = []
    applied = None
    tc = 0.0
    refs = scenario.references([k * T for k in range(steps + 2)])
    for k in range(steps + 1):
        t = k * T
        pose_m, nu_m = plant.measure()
        true = plant.true_pose
        nu = plant.nu
        if hook is not None:
            hook(k, ctrl)
        ref = refs[k]
        t0 = time.perf_counter()
        if applied is None:
            tau, diag = ctrl.step(t, pose_m, nu_m, refs[k:k + 2])
        else:
            tau, diag = ctrl.step(t, pose_m, nu_m, refs[k:k + 2], applied_torque=applied)
        tc += time.perf_counter() - t0
        e = (ref[0] - true[0], ref[1] - true[1], _wrap(ref[2] - true[2]))
        err = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)
        sane = plant.is_sane() and abs(nu[0]) < divergence_speed and abs(nu[1]) < divergence_speed
        if not sane or not np.all(np.isfinite(tau)):
            out.diverged, out.diverged_at = True, t
            break
        out.partial_cost += err * err
        lim = plant.torque_limit
        tau_c = np.clip(tau, -lim, lim) if lim is not None else tau
        out.max_torque = max(out.max_torque, float(np.hypot(*tau_c)))
        if record:
            rows.append((
                t, pose_m[0], pose_m[1], pose_m[2], nu[0], nu[1], nu_m[0], nu_m[1],
                ref[0], ref[1], ref[2], tau_c[0], tau_c[1],
                diag.trace_p if diag is not None and diag.trace_p is not None else math.nan,
                tau[0], tau[1], int(lim is not None and bool(np.any(np.abs(tau) > lim))),
                err, diag.update if diag is not None else "",
                diag.nis if diag is not None and diag.nis is not None else math.nan,
                true[0], true[1], true[2], plant.period_slip[0], plant.period_slip[1],
            ))
        if k < steps:
            applied = plant.advance(tau)
    out.cost = math.inf if out.diverged else out.partial_cost
    out.mujoco_seconds = plant.mujoco_seconds
    out.controller_seconds = tc
    out.slip_peak, out.slip_time, out.slip_first = plant.slip_peak, plant.slip_time, plant.slip_first
    if record:
        cols = list(zip(*rows)) if rows else [[] for _ in COLUMNS]
        for name, c in zip(COLUMNS, cols):
            out.columns[name] = np.array(c, dtype=object if name == "update" else float)
    return out


def summarize(name: str, r: LoopResult, period: float, event_time: float, steady_window: float) -> Dict[str, Any]:
    """The CLI's ``Summary`` (``dualctl_sim::experiment::summarize``) of a run."""
    c = r.columns
    t = c["t"].astype(float)
    err = c["pose_error"].astype(float)
    t_end = t[-1] if len(t) else 0.0
    after = t >= event_time - 1e-9 * period
    win = t > t_end - steady_window + 1e-9 * period
    steady = float(np.mean(err[win])) if np.any(win) else math.nan
    ta, ea = t[after], err[after]
    if len(ea):
        i = int(np.argmax(ea))
        peak, peak_t = float(ea[i]), float(ta[i])
        below = np.nonzero(ea[i:] <= 2 * steady)[0]
        recovery = float(ta[i + below[0]] - event_time) if len(below) else None
    else:
        peak, peak_t, recovery = 0.0, math.nan, None
    tau = np.hypot(c["tau_r"].astype(float), c["tau_l"].astype(float))[after]
    req = np.hypot(c["tau_req_r"].astype(float), c["tau_req_l"].astype(float))[after]
    return {
        "controller": name,
        "event_time": event_time,
        "peak_error": peak,
        "peak_error_time": peak_t,
        "steady_state_error": steady,
        "steady_window": steady_window,
        "recovery_time": recovery,
        "peak_applied_torque": float(tau.max()) if len(tau) else 0.0,
        "peak_requested_torque": float(req.max()) if len(req) else 0.0,
        "time_saturated": float(c["plant_saturated"].astype(float)[after].sum() * period),
        "cost": math.inf if r.diverged else float(np.sum(ea * ea)),
        "diverged": r.diverged,
        # Wheel slip over the whole run (1 ms samples; plant.py).
        "peak_slip_speed": r.slip_peak,
        "time_slipping": r.slip_time,
        "first_slip_time": r.slip_first,
    }


#: A run is "lost" when it diverged or its steady error exceeds this (m, rad)
#: — the CLI's LOST_ERROR.
LOST_ERROR = 0.01


def aggregate(per_seed: List[List[Dict[str, Any]]]) -> List[Dict[str, Any]]:
    """Medians over seeds per controller (the CLI's ``aggregate``)."""
    out = []
    if not per_seed:
        return out
    for s0 in per_seed[0]:
        name = s0["controller"]
        mine = [s for p in per_seed for s in p if s["controller"] == name]
        med = lambda k: float(np.median([s[k] for s in mine]))  # noqa: E731
        out.append({
            "controller": name,
            "runs": len(mine),
            "median_peak_error": med("peak_error"),
            "median_steady_state_error": med("steady_state_error"),
            "median_cost": med("cost"),
            "median_peak_applied_torque": med("peak_applied_torque"),
            "median_time_saturated": med("time_saturated"),
            "median_peak_slip_speed": med("peak_slip_speed"),
            "median_time_slipping": med("time_slipping"),
            "lost": sum(
                1 for s in mine
                if s["diverged"] or not (s["steady_state_error"] <= LOST_ERROR)
            ),
        })
    return out


def experiment_plant(scenario: "dualctl.Scenario", setup: Dict[str, Any], *, seed: int) -> MujocoPlant:
    """The MuJoCo plant of a Section IV-B test: the realistic plant's true
    robot, motor limit and Coulomb friction; its encoder when
    ``[mujoco] encoder`` is on; starting at rest at ``p_r(0) - initial_error``."""
    mj = scenario.mujoco
    cs = setup["scenario"]
    ie = cs.to_dict()["simulation"]["initial_error"]
    r0 = cs.reference(0.0)
    pose0 = (r0[0] - ie[0], r0[1] - ie[1], _wrap(r0[2] - ie[2]))
    return MujocoPlant(
        setup["true_robot"], mj, period=setup["period"], pose=pose0,
        torque_limit=setup["torque_limit"], coulomb=setup["coulomb"],
        counts_per_rev=setup["counts_per_rev"] if mj["encoder"] else None,
        speed_noise_std=setup["speed_noise_std"], seed=seed,
    )


def experiment_runs(scenario: "dualctl.Scenario", which: str, seed: int, *, record: bool = True,
                    controllers: Optional[Sequence[str]] = None, duration: Optional[float] = None,
                    own: Optional[Mapping[str, Callable[[], Any]]] = None):
    """One seed of test ``which``: ``(setup, {kind: LoopResult}, [summary])``.

    ``own``: ``{name: factory}`` of ``dualctl.PythonController``s run after
    the built-ins on the same plant (``reset`` gets the test's scenario and
    ``seed``; the line test's estimator reset calls the controller's
    ``reset_estimate(z)`` if it has one); keyed and labelled by their names.
    One that raises fails its run only (marked diverged at ``t = 0``, no
    time series); then ``dualctl.ControllerError`` names the test and seed
    and the message, ``.result`` the ``(setup, runs, summaries)``."""
    setup = scenario.experiment_setup(which, seed)
    cs = setup["scenario"]
    dur = setup["duration"] if duration is None else duration
    kinds = list(controllers) if controllers else setup["controllers"]
    check_names(list(own or {}))
    runs, sums = {}, []
    k_reset, z = setup["reset_step"], setup["reset_estimate"]
    failures: List[Tuple[str, str, BaseException]] = []

    def hook(k, c):
        if k_reset is not None and k == k_reset:
            c.reset_estimate(z)

    jobs: List[Tuple[str, Any]] = [(k, None) for k in kinds] + list((own or {}).items())
    for kind, factory in jobs:
        plant = experiment_plant(scenario, setup, seed=seed)
        if factory is None:
            label = dualctl.Controller(kind, cs).label
            r = run_loop(kind, cs, plant, seed=seed, duration=dur, hook=hook, record=True)
        else:
            label = kind
            try:
                c = factory()
                c.reset(cs, seed)
                r = run_loop("ut-dua", cs, plant, seed=seed, duration=dur, hook=hook, record=True,
                             controller=c)
            except Exception as e:  # the run fails; the test goes on
                failures.append((kind, f"{type(e).__name__}: {e}", e))
                r = LoopResult()
                r.cost, r.diverged, r.diverged_at = math.inf, True, 0.0
                r.columns = {c: np.array([], dtype=float) for c in COLUMNS}
        runs[kind] = r
        sums.append(summarize(label, r, setup["period"], setup["event_time"], setup["steady_window"]))
    if failures:
        name, msg, cause = failures[0]
        err = dualctl.ControllerError(f'controller "{name}" failed in {which}, seed {seed}: {msg}')
        err.controller, err.trial, err.point = name, seed, None
        err.failures = [(n, seed, m) for n, m, _ in failures]
        err.result = (setup, runs, sums)
        raise err from cause
    return setup, runs, sums


def montecarlo_trial(scenario: "dualctl.Scenario", index: int,
                     controllers: Optional[Mapping[str, Callable[[], Any]]] = None) -> List[Dict[str, Any]]:
    """Trial ``index``: the eight controllers, then the scenario's baselines
    (``montecarlo.baselines``, as ``dualctl montecarlo`` runs them), on the
    trial's robot (payload and friction as ``dualctl montecarlo`` draws
    them) in MuJoCo, from the start ``dualctl.Plant.for_scenario`` gives;
    rows of costs.csv.

    ``controllers``: ``{name: factory}`` of ``dualctl.PythonController``s
    (docs/own-controller.md), each run after the eight and the baselines on
    the same plant draw, noise seed and start (``reset`` gets the trial's
    scenario and seed); their rows follow. If one raises, the trial still
    finishes (that run marked diverged), then ``dualctl.ControllerError``
    names the trial and the message (``.result``: the trial's rows). The
    names are checked as ``dualctl.montecarlo`` checks them (``check_names``)."""
    check_names(list(controllers or {}))
    tr = scenario.trial(index)
    s = scenario.with_values({
        "robot.load_mass": tr["load_mass"], "robot.load_offset": tr["load_offset"],
        "robot.friction": [tr["friction_r"], tr["friction_l"]],
    })
    base = scenario.with_values({"robot.load_mass": 0.0, "robot.load_offset": 0.0,
                                 "robot.friction": [tr["friction_r"], tr["friction_l"]]}).robot()
    pose0, nu0 = dualctl.Plant.for_scenario(s).state
    sim = s.to_dict()["simulation"]
    rows = []
    kinds = tuple(dualctl.KINDS) + tuple(scenario.to_dict()["montecarlo"].get("baselines", ()))
    runs: List[Tuple[str, Any]] = [(k, None) for k in kinds]
    runs += [(name, factory) for name, factory in (controllers or {}).items()]
    failures: List[Tuple[str, int, str, BaseException]] = []
    for kind, factory in runs:
        plant = MujocoPlant(base, s.mujoco, period=s.period, pose=pose0, nu=nu0,
                            payload=(tr["load_mass"], tr["load_offset"]),
                            speed_noise_std=sim["noise_std"], seed=tr["seed"] % 2**63)
        if factory is None:
            label = dualctl.Controller(kind, s).label
            r = run_loop(kind, s, plant, seed=0, duration=s.duration, record=False,
                         divergence_speed=sim["divergence_speed"], z0=tr["z0"])
        else:
            label = kind
            try:
                own = factory()
                own.reset(s, tr["seed"])
                r = run_loop("ut-dua", s, plant, seed=0, duration=s.duration, record=False,
                             divergence_speed=sim["divergence_speed"], controller=own)
            except Exception as e:  # the run fails; the trial goes on
                failures.append((kind, index, f"{type(e).__name__}: {e}", e))
                r = LoopResult()
                r.cost, r.diverged, r.diverged_at = math.inf, True, 0.0
        rows.append({
            "trial": index, "controller": label, "cost": r.cost,
            "load_mass": tr["load_mass"], "load_offset": tr["load_offset"],
            "friction_r": tr["friction_r"], "friction_l": tr["friction_l"],
            "max_torque": r.max_torque, "diverged": r.diverged,
            "diverged_at": r.diverged_at, "partial_cost": r.partial_cost,
            "mujoco_seconds": r.mujoco_seconds, "controller_seconds": r.controller_seconds,
            "slip_peak": r.slip_peak, "slip_time": r.slip_time, "slip_first": r.slip_first,
        })
    if failures:
        name, trial, msg, cause = failures[0]
        err = dualctl.ControllerError(f'controller "{name}" failed in trial {trial}: {msg}')
        err.controller, err.trial, err.point = name, trial, None
        err.failures = [f[:3] for f in failures]
        err.result = rows
        raise err from cause
    return rows
