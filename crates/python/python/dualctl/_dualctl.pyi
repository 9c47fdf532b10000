"""Type stubs of dualctl's compiled core (``dualctl._dualctl``).

This file is the API contract of the Python package: every public name of
``dualctl`` is declared here (``dualctl/__init__.py`` re-exports them; its own
``montecarlo`` and ``study`` wrap the ones here, turning ``progress=True``
into a tqdm bar). CI checks it against the compiled module
(``python -m mypy.stubtest dualctl``, in scripts/test.sh).

Units are SI throughout: metres, radians, seconds, newton metres, rad/s for
wheel speeds, kilograms. Poses are ``(x, y, phi)``; wheel pairs are
``(right, left)``. Arrays returned are ``float64`` numpy arrays, always
copies. Array arguments take any array-like of real numbers: a numpy array
of any layout (a strided view such as ``a[::2]``, reversed, Fortran-ordered
or misaligned) and any real dtype (float32, int, bool), a list, a tuple, or
numpy scalars; what needs it is copied, the caller's array is never
written.

Every misuse raises a Python exception carrying the Rust core's message
(``ConfigError`` -- a ``ValueError`` -- for a bad setting; ``ValueError`` for a
wrong shape or a non-finite number where one is not allowed; ``TypeError`` for
a wrong type or dtype). A Rust panic never crosses into Python.
"""

from __future__ import annotations

import os
from typing import Any, Callable, List, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import deprecated

_Path = Union[str, "os.PathLike[str]"]
_Vec = Union[npt.ArrayLike, Sequence[float]]

#: The public names (those of ``dualctl.__all__``, and the journals of
#: ``dualctl.distributed``); not the helpers ``_run_trials``, ``_time_steps``.
__all__ = [
    "__version__",
    "BASELINES",
    "KINDS",
    "SAFETY_PRESETS",
    "TIMESERIES_COLUMNS",
    "COSTS_COLUMNS",
    "ConfigError",
    "ControllerError",
    "Scenario",
    "Robot",
    "Diagnostics",
    "Controller",
    "Estimator",
    "Plant",
    "Run",
    "MonteCarloResult",
    "StudyResult",
    "FaultBenchResult",
    "ProbingResult",
    "MonteCarloJournal",
    "StudyJournal",
    "Figure",
    "Analysis",
    "simulate",
    "montecarlo",
    "study",
    "faultbench",
    "probing",
    "calibrate",
    "analyse",
    "write_montecarlo",
]
# dualctl experiment (Section IV-B).
__all__ += ["experiment"]

__version__: str

#: The eight controller kinds, by their command-line / file names:
#: ``("ekf-hce", "ekf-cau", "ekf-dua", "ut-hce", "ut-cau", "ut-dua", "ntna", "ptna")``.
KINDS: Tuple[str, ...]
#: The baselines beyond the paper (issue 29), also accepted as a kind: ``("pi", "ce-rls")``.
BASELINES: Tuple[str, ...]
#: The protection presets of the adaptive controllers: ``("paper", "robust")``.
SAFETY_PRESETS: Tuple[str, ...]
#: The column names of ``timeseries.csv`` (and of ``Run.timeseries``), in order;
#: the health columns by the core's names: a ``Diagnostics`` field's name for
#: a per-step value or flag (``gain_condition``, ``saturated``),
#: ``counters.<name>`` for a key of ``Diagnostics.counters``
#: (``counters.bad_measurement``).
TIMESERIES_COLUMNS: Tuple[str, ...]
#: The column names of ``costs.csv`` (and of ``MonteCarloResult.costs``), in order.
COSTS_COLUMNS: Tuple[str, ...]

class ControllerError(RuntimeError):
    """A Python controller of ``montecarlo(..., controllers=...)`` raised:
    ``str(e)`` names the controller, the first failed trial and the
    message; the exception is its ``__cause__``."""

    #: The controller's name (of the first failure).
    controller: str
    #: The trial of the first failure (the lowest index).
    trial: int
    #: The what-if study's point of the first failure (``None`` in ``montecarlo``).
    point: Optional[int]
    #: Every failure: ``(controller, trial, message)`` (``(controller, point,
    #: trial, message)`` in ``study``), by point and trial.
    failures: List[Tuple[Any, ...]]
    #: The whole result (``MonteCarloResult`` or ``StudyResult``), the failed
    #: runs marked diverged.
    result: Any

class ConfigError(ValueError):
    """A rejected setting, with the study layer's message.

    ``str(e)`` is the message the CLI prints, e.g.
    ``"scenario.toml:12:1: controller.k_d = 3: must be in (-1, 1)"``.
    """

    #: The key path (``"controller.k_d"``, ``"robot.friction[1]"``), or ``None``.
    key: Optional[str]
    #: The rejected value as written, or ``None``.
    value: Optional[str]
    #: The allowed range, or ``None``.
    allowed: Optional[str]
    #: The scenario file the setting came from (``None`` for a dict or overrides).
    file: Optional[str]

@final
class Scenario:
    """A scenario: every setting of a study (the TOML schema of ``dualctl scenario
    default``), validated with the same ranges and messages as the CLI.

    Immutable: ``with_values`` returns a new scenario.
    """

    @staticmethod
    def default() -> Scenario:
        """The built-in defaults (Section IV-A of the paper)."""
    @staticmethod
    def paper_calibrated() -> Scenario:
        """The calibrated reading of the paper's simulation
        (``examples/scenarios/paper-calibrated.toml``)."""
    @staticmethod
    def from_toml(path: _Path) -> Scenario:
        """Reads and validates a scenario file.

        Raises ``ConfigError`` naming the file, line, column, key and the
        allowed range (the CLI's message), ``OSError`` if unreadable.
        """
    @staticmethod
    def from_toml_str(text: str, name: str = "<string>") -> Scenario:
        """Parses and validates TOML text; errors name ``name`` as the file."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Scenario:
        """A scenario from a nested dict shaped like the TOML file
        (``{"trajectory": {"v0": 2.0}, "controller": {"k_d": 0.1}}``);
        missing keys take their defaults, unknown keys are errors."""
    def with_values(self, values: Mapping[str, Any]) -> Scenario:
        """This scenario with keys set by path (``{"trajectory.v0": 1.0,
        "controller.q1": [1.0, 1.0]}``), validated. Unknown keys and values
        out of range raise ``ConfigError`` naming the key and range."""
    def to_toml(self) -> str:
        """The scenario as a TOML document (``from_toml_str`` reads it back equal)."""
    def to_dict(self) -> dict[str, Any]:
        """The scenario as a nested dict (``from_dict`` reads it back equal)."""
    def robot(self) -> Robot:
        """The simulated robot (``[robot]``: Table I with its load and friction)."""
    def nominal(self) -> Robot:
        """NTNA's nominal model (``[nominal]``)."""
    def reference(self, t: float) -> np.ndarray:
        """The reference trajectory at time ``t`` (s):
        ``[x_r m, y_r m, phi_r rad, v_r m/s, omega_r rad/s]``, shape ``(5,)``."""
    def references(self, times: _Vec) -> np.ndarray:
        """The reference at each of ``times`` (s, shape ``(n,)``), shape ``(n, 5)``
        (the trajectory built once)."""
    @property
    def mujoco(self) -> dict[str, Any]:
        """The ``[mujoco]`` section with every key, defaults filled in (issue 16)."""
    def check_mujoco_period(self) -> None:
        """Raises ``ConfigError`` unless ``controller.period`` is a whole number of
        ``[mujoco] timestep``s and the scenario has no ``faults`` (the MuJoCo loop injects
        none) (the MuJoCo Monte Carlo's check; the CLI ignores ``[mujoco]``)."""
    def experiment_setup(self, which: str, seed: Optional[int] = None) -> dict[str, Any]:
        """Section IV-B test ``which`` (``"tracking"``/``"line-reset"``) as the MuJoCo plant
        needs it: ``scenario`` (the controllers' settings and reference), ``controllers``,
        ``true_robot``, ``torque_limit``, ``coulomb``, ``counts_per_rev``, ``duration``,
        ``period``, ``event_time``, ``reset_step``, ``reset_estimate``, ``steady_window``,
        ``speed_noise_std``."""
    def trial(self, index: int) -> dict[str, Any]:
        """Monte Carlo trial ``index``: ``trial``, ``seed``, ``load_mass``, ``load_offset``,
        ``friction_r``, ``friction_l`` and its prior draw ``z0``, as ``dualctl montecarlo``."""
    def prior_draw(self, seed: int) -> np.ndarray:
        """The prior draw ``z0`` (shape ``(N,)``) of a run seeded ``seed``,
        any 64-bit seed (a Monte Carlo trial's, as a Python controller's
        ``reset(scenario, seed)`` gets it): the adaptive controllers'
        initial estimate. ``Controller(kind, scenario)`` then
        ``reset_estimate(scenario.prior_draw(seed))`` is the built-in as
        that run builds it."""
    @property
    def period(self) -> float:
        """The control period ``T`` (s), ``controller.period``."""
    @property
    def duration(self) -> float:
        """The run's duration (s): ``trajectory.duration`` or the trajectory's own."""
    @property
    def k_end(self) -> int:
        """The last step's index: a run has ``k_end + 1`` control instants
        (``for k in range(s.k_end + 1)``)."""
    @property
    def instants(self) -> int:
        """The control instants of a run, ``k_end + 1``: run.json's
        ``settings.steps``."""
    @property
    @deprecated("Scenario.steps is k_end, one less than run.json's steps: use .k_end or .instants")
    def steps(self) -> int:
        """Deprecated (``DeprecationWarning``): ``k_end``; use ``k_end`` or
        ``instants``."""
    @property
    def seed(self) -> int:
        """``simulation.seed``."""
    @property
    def neurons(self) -> int:
        """Hidden neurons ``L`` (``controller.neurons``); ``N = 5 L + 2`` parameters."""
    def __eq__(self, value: object, /) -> bool: ...

@final
class Robot:
    """A differential-drive robot: the parameters of Table I (SI units) and
    viscous wheel friction. Immutable."""

    def __new__(
        cls,
        r: Optional[float] = None,
        b: Optional[float] = None,
        d: Optional[float] = None,
        m_c: Optional[float] = None,
        m_w: Optional[float] = None,
        I_c: Optional[float] = None,
        I_w: Optional[float] = None,
        I_m: Optional[float] = None,
        friction: Optional[_Vec] = None,
    ) -> Robot:
        """r, b, d in m; m_c, m_w in kg; I_c, I_w, I_m in kg m^2; friction
        (right, left) in N m s/rad. A parameter left out is Neurobot's
        (``Robot.neurobot()``, Table I). Validated by the core
        (``ConfigError`` naming the field and range)."""
    @staticmethod
    def neurobot() -> Robot:
        """Neurobot without load (Table I), friction ``(0.25, 0.25)`` N m s/rad."""
    @staticmethod
    def nominal() -> Robot:
        """The nominal model of the NTNA controller (Section IV-A)."""
    def with_point_load(self, mass: float, offset: float) -> Robot:
        """This robot with a point mass ``mass`` kg at ``offset`` m ahead of the axle midpoint."""
    #: Wheel radius (m).
    r: float
    #: Half axle length (m).
    b: float
    #: Axle midpoint to centre of mass, forward positive (m).
    d: float
    #: Platform mass (kg).
    m_c: float
    #: Mass of each wheel (kg).
    m_w: float
    #: Platform inertia about its centre of mass (kg m^2).
    I_c: float
    #: Wheel inertia about the axle (kg m^2).
    I_w: float
    #: Wheel inertia about a diameter (kg m^2).
    I_m: float
    #: Viscous friction ``(F_r, F_l)`` (N m s/rad).
    friction: Tuple[float, float]
    def to_dict(self) -> dict[str, Any]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class Diagnostics:
    """What one control step did (read-only; fields from the core's
    ``StepDiagnostics``)."""

    #: Estimator update status: ``"not-adaptive"``, ``"first-step"``, ``"ran"``,
    #: ``"bad-measurement"``, ``"numerical"``, ``"dropped"``, ``"frozen"``,
    #: ``"gated"``, ``"timing"``, ``"gate-reopened"``, ``"reanchored"``, ``"clipped"``
    #: (the ``update`` column of timeseries.csv).
    update: str
    #: Normalised innovation squared of this step's update attempt, or ``None``.
    nis: Optional[float]
    #: The NIS gate in force, or ``None``.
    nis_gate: Optional[float]
    #: ``trace(P_{k+1})`` of an adaptive controller, or ``None``.
    trace_p: Optional[float]
    #: The innovation ``y_k - yhat_k`` (rad/s), shape ``(2,)``, or ``None``.
    innovation: Optional[np.ndarray]
    #: Smallest Cholesky pivot of ``P`` (UKF), or ``None``.
    p_min_pivot: Optional[float]
    #: Condition number of the law's 2x2 matrix, or ``None``.
    gain_condition: Optional[float]
    #: Flags of this step.
    measurement_fault: bool
    law_singular: bool
    torque_fault: bool
    gain_suspect: bool
    covariance_bounded: bool
    saturated: bool
    timing_fault: bool
    resynced: bool
    hold_expired: bool
    blind_stop: bool
    plant_change: bool
    pose_rejected: bool
    estimate_reset: bool
    #: The cumulative fault counters, by the field names of the core's
    #: ``FaultCounters`` (``bad_measurement``, ``dropped``, ``frozen``, ``gated``,
    #: ``gate_reopened``, ``numerical``, ``timing``, ``saturated``, ...): the
    #: ``counters.<name>`` columns of timeseries.csv.
    counters: dict[str, int]
    def to_dict(self) -> dict[str, Any]: ...

@final
class Controller:
    """One of the paper's eight controllers, for a loop you write yourself
    (your plant, your clock). Not thread-safe to share; one per thread.

    ``Controller(kind, scenario=None, safety=None, seed=None)``:
    ``kind`` one of ``KINDS``; the settings (gains, estimator, neurons,
    period, torque limit, NTNA's nominal model, the reference trajectory)
    come from ``scenario`` (default: ``Scenario.default()``); ``safety``
    (``"paper"`` or ``"robust"``) overrides ``controller.safety`` (whose
    default is ``"paper"``); the initial estimate is the prior draw of
    ``seed`` (default ``simulation.seed``, 0), as in ``simulate``.
    """

    def __new__(
        cls,
        kind: str,
        scenario: Optional[Scenario] = None,
        safety: Optional[str] = None,
        seed: Optional[int] = None,
    ) -> Controller: ...
    def step(
        self,
        t: float,
        pose: _Vec,
        nu_measured: _Vec,
        reference: Optional[_Vec] = None,
        *,
        applied_torque: Optional[_Vec] = None,
        y: Optional[_Vec] = None,
    ) -> Tuple[np.ndarray, Diagnostics]:
        """One control step at time ``t`` (s).

        ``pose``: measured ``(x m, y m, phi rad)``; ``nu_measured``: measured
        wheel speeds ``(right, left)`` rad/s (NaN = no sample: the controller
        handles it). ``reference``: ``None`` samples the scenario's trajectory
        at ``t`` and ``t + T``; otherwise shape ``(2, 5)``: rows ``t`` and
        ``t + T``, columns ``x_r, y_r, phi_r, v_r, omega_r``.
        ``applied_torque``: the torque your plant really applied over the last
        period (N m; default: the last torque this controller returned).
        ``y``: a direct output measurement ``nu_k - nu_{k-1}`` (rad/s) if your
        sensor gives it (default: formed from consecutive readings).

        Returns the torque ``(tau_r, tau_l)`` N m to hold until the next step
        (shape ``(2,)``, always finite) and the step's ``Diagnostics``.
        """
    def reset_estimate(
        self, z: Optional[_Vec] = None, P: Optional[npt.ArrayLike] = None
    ) -> bool:
        """Resets the estimate of an adaptive controller to ``(z, P)``
        (default: its initial ``z_0`` and ``P_0``); ``False`` for NTNA/PTNA."""
    def reset(self) -> None:
        """Forgets all history (back to the state before the first step)."""
    @property
    def estimate(self) -> Optional[np.ndarray]:
        """The parameter estimate ``z`` (shape ``(N,)``, a copy), ``None`` for NTNA/PTNA."""
    @property
    def covariance(self) -> Optional[np.ndarray]:
        """The covariance ``P`` (shape ``(N, N)``, a copy), ``None`` for NTNA/PTNA."""
    @property
    def x(self) -> Optional[np.ndarray]:
        """``estimate`` under filterpy's name (read-only; a copy, ``None`` for NTNA/PTNA)."""
    @property
    def P(self) -> Optional[np.ndarray]:
        """``covariance`` under filterpy's name (read-only; a copy, ``None`` for NTNA/PTNA)."""
    @property
    def kind(self) -> str: ...
    @property
    def label(self) -> str:
        """The paper's name (``"UT-DUA"``)."""
    @property
    def period(self) -> float:
        """The control period ``T`` (s)."""
    @property
    def neurons(self) -> int: ...
    @property
    def counters(self) -> dict[str, int]: ...
    @property
    def scenario(self) -> Scenario: ...

@final
class Estimator:
    """A controller's estimator of the unknown dynamics alone (Section III,
    prediction mode), for system identification from a recorded run; the
    core's own filter, so it steps bit for bit as a ``Controller``'s. Not
    thread-safe to share; one per thread.

    ``Estimator(kind, scenario=None, z0=None, *, seed=None)``: ``kind``
    ``"ekf"`` (Algorithm III.1, the EKF-* controllers' estimator) or
    ``"ukf"`` (Algorithm III.2, the UT-* controllers'); the settings
    (``controller.neurons``, ``p0``, ``q_rho``, ``r_eps``, ``alpha``,
    ``beta``, ``kappa``) from ``scenario`` (default ``Scenario.default()``);
    ``z0`` (shape ``(N,)``, ``N = 5 neurons + 2``) default the scenario's
    prior draw for ``seed`` (default ``simulation.seed``), as a
    ``Controller``'s.

    The network input is ``x = (nu_r, nu_l, 1)`` (rad/s), the output
    ``y_k = nu_k - nu_{k-1}``. Update statuses are the names of
    ``Run.timeseries``' ``update`` column: ``"ran"``, ``"numerical"`` (the
    update was refused for numerical reasons: ``z`` kept, ``P += Q_rho``),
    and ``"first-step"`` for the first row of ``fit``.
    """

    def __new__(
        cls,
        kind: str,
        scenario: Optional[Scenario] = None,
        z0: Optional[_Vec] = None,
        *,
        seed: Optional[int] = None,
    ) -> Estimator: ...
    def predict(self) -> None:
        """A step without measurement: ``z`` kept, ``P += Q_rho``."""
    def update(
        self, x_prev: _Vec, tau_prev: _Vec, y: _Vec
    ) -> Tuple[str, Optional[np.ndarray]]:
        """One step of a controller's estimator: the measurement update with
        ``y`` (``y_k``, shape ``(2,)``, rad/s), the input ``x_prev``
        (``x_{k-1}``, shape ``(3,)``) and ``tau_prev`` (``tau_{k-1}``, the
        torque applied over the last period, N m), then the time update.
        Returns ``(status, innovation)``: ``("ran", y - y_hat)`` or
        ``("numerical", None)``."""
    def update_from(
        self, nu_prev: _Vec, nu: _Vec, tau_prev: _Vec
    ) -> Tuple[str, Optional[np.ndarray]]:
        """``update((nu_prev, 1), tau_prev, nu - nu_prev)``, formed as a
        controller forms them."""
    def moments(self, x: _Vec, q4: _Vec) -> dict[str, Any]:
        """The moments of the prediction of ``y_{k+1}`` at ``x`` (shape
        ``(3,)``) for ``Q4 = diag(q4)``: ``f_hat`` (2,), ``g_hat`` (2, 2)
        (``E{y} = f_hat + g_hat tau``), ``n_gg`` (2, 2), ``n_gf`` (2,)
        (``tr(Q4 Cov{y}) = tau' n_gg tau + 2 n_gf' tau + const``), ``exact``."""
    def fit(self, nu: npt.ArrayLike, tau: npt.ArrayLike) -> dict[str, np.ndarray]:
        """Runs over a recorded run: ``nu`` the measured wheel speeds
        (rad/s), ``tau`` the torque applied from each instant to the next
        (N m), shape ``(K, 2)`` each (e.g. ``Run.timeseries``' ``nu_r_meas``,
        ``nu_l_meas``, ``tau_r``, ``tau_l``); row ``k >= 1`` is
        ``update_from(nu[k-1], nu[k], tau[k-1])``. Returns arrays aligned
        with the rows (row 0 NaN, ``"first-step"``): ``innovation`` (K, 2),
        ``nis`` (K,), ``trace_p`` (K,), ``update`` (K,, str): the run's own
        ``innov_r``/``innov_l``, ``nis``, ``trace_p``, ``update`` columns.
        The GIL is released; Ctrl-C leaves the estimator unchanged."""
    def reset(self, z: Optional[_Vec] = None, P: Optional[npt.ArrayLike] = None) -> None:
        """Replaces ``(z, P)`` (default: ``z_0`` and ``P_0 = p0 I``)."""
    @property
    def estimate(self) -> np.ndarray:
        """``z_hat`` (shape ``(N,)``, a copy)."""
    @property
    def covariance(self) -> np.ndarray:
        """``P`` (shape ``(N, N)``, a copy)."""
    @property
    def x(self) -> np.ndarray:
        """``estimate`` under filterpy's name (read-only; a copy)."""
    @property
    def P(self) -> np.ndarray:
        """``covariance`` under filterpy's name (read-only; a copy)."""
    @property
    def Q(self) -> np.ndarray:
        """``Q_rho = q_rho I`` (shape ``(N, N)``, filterpy's ``Q``; a copy)."""
    @property
    def R(self) -> np.ndarray:
        """``R_eps = r_eps I`` (shape ``(2, 2)``, filterpy's ``R``; a copy)."""
    @property
    def nis(self) -> Optional[float]:
        """The normalised innovation squared of the last update, or ``None``."""
    @property
    def kind(self) -> str: ...
    @property
    def neurons(self) -> int: ...
    @property
    def dim(self) -> int:
        """``N = 5 neurons + 2``."""
    @property
    def scenario(self) -> Scenario: ...

@final
class Plant:
    """The ideal Lagrangian plant (1)+(5) of the paper, integrated with RK4 and
    the torque held (zero-order hold), for a controller you write yourself.

    ``Plant(robot, pose=None, nu=None, substeps=10)``: ``pose`` (m, m, rad)
    default the origin ``(0, 0, 0)``, ``nu`` (rad/s) default at rest ``(0, 0)``.
    """

    def __new__(
        cls,
        robot: Robot,
        pose: Optional[_Vec] = None,
        nu: Optional[_Vec] = None,
        substeps: int = 10,
    ) -> Plant: ...
    @staticmethod
    def for_scenario(scenario: Optional[Scenario] = None) -> Plant:
        """The plant ``simulate`` runs: the scenario's robot, substeps, and the
        start (``p_r(0) - initial_error``, at rest or at the reference's speed)."""
    def advance(self, torque: _Vec, dt: float) -> None:
        """Advances the plant by ``dt`` s (> 0) with ``torque`` (N m, finite) held."""
    @property
    def state(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(pose (3,), nu (2,))``: pose (m, m, rad) and true wheel speeds (rad/s)."""
    @property
    def pose(self) -> np.ndarray: ...
    @property
    def nu(self) -> np.ndarray: ...
    @property
    def robot(self) -> Robot: ...
    def reset(self, pose: _Vec, nu: Optional[_Vec] = None) -> None:
        """Puts the robot at ``pose`` with wheel speeds ``nu`` (default: at rest)."""
    def is_sane(self) -> bool:
        """Whether the state is finite and plausible (``simulate``'s divergence test)."""

@final
class Run:
    """One closed-loop run (``dualctl simulate``), as ``simulate`` kept it:
    the outcome always, the time series as asked (``keep``, ``every``)."""

    kind: str
    label: str
    #: ``C(k_end)``, ``inf`` if the run diverged.
    cost: float
    #: The cost summed up to the divergence (the cost itself otherwise).
    partial_cost: float
    diverged: bool
    #: When it diverged (s), or ``None``.
    diverged_at: Optional[float]
    #: Largest pose error norm (m, rad).
    max_pose_error: float
    #: Largest torque norm (N m).
    max_torque: float
    #: The last step's index (the run has ``k_end + 1`` instants).
    k_end: int
    #: The control instants taken, ``k_end + 1``: run.json's ``steps``.
    instants: int
    @property
    @deprecated("Run.steps is k_end, one less than run.json's steps: use .k_end or .instants")
    def steps(self) -> int:
        """Deprecated (``DeprecationWarning``): ``k_end``; use ``k_end`` or
        ``instants``."""
    #: The simulated robot.
    robot: Robot
    #: The last step's cumulative fault counters (``run.json``'s
    #: ``counters``; the ``counters.*`` columns of the last row).
    counters: dict[str, int]
    #: Column name (as timeseries.csv) -> numpy array, one entry every
    #: ``every`` steps (rows ``0, every, 2 every, ...``: ``full[::every]``):
    #: float64 (NaN for an empty cell), bool for flags, int64 for counters,
    #: str for ``update``. ``None`` for ``keep="summary"``.
    timeseries: Optional[dict[str, np.ndarray]]
    #: The timeseries.csv written (``out=``), or ``None``.
    out: Optional[str]
    def to_pandas(self) -> Any:
        """``timeseries`` as a ``pandas.DataFrame`` (pandas imported only here);
        ``ValueError`` for a run kept as a summary (read ``out`` with
        ``pandas.read_csv``)."""

    def plot(self, kind: Optional[str] = None) -> Figure:
        """One of the figures ``dualctl simulate`` writes for this run:
        ``"trajectory"`` (``None``: this one; the x-y path against the reference),
        ``"errors"`` (position, orientation and pose errors and the
        control input over time) or ``"health"`` (NIS against its gate,
        trace P, the update status of every step, each wheel's torque and
        speed against ``controller.torque_limit`` and the safety preset's
        ``max_wheel_speed``), drawn by the CLI's own code from the same
        records: ``.png`` equals the CLI's ``KIND.png`` byte for byte.
        Releases the GIL while drawing. Another kind: ``ConfigError`` (key
        ``kind``) naming it and the kinds allowed."""
    def _repr_png_(self) -> bytes:
        """The trajectory figure's PNG (a notebook shows a run by evaluating it)."""

@final
class MonteCarloResult:
    """A Monte Carlo study (``dualctl montecarlo``)."""

    trials: int
    #: Column name (as costs.csv) -> numpy array.
    costs: dict[str, np.ndarray]
    #: The contents of stats.json.
    stats: dict[str, Any]
    #: Table II as the CLI prints it.
    table: str
    wall_seconds: float
    def to_pandas(self) -> Any:
        """``costs`` as a ``pandas.DataFrame``."""
    def plot(self, kind: Optional[str] = None) -> Figure:
        """One of the figures ``dualctl montecarlo`` writes: ``"boxplot"``
        (Fig. 6; ``None``: this one), ``"means"`` (Fig. 7) or ``"normality"``, drawn by the
        CLI's own code: ``.png`` equals the CLI's ``KIND.png`` byte for
        byte. Releases the GIL while drawing. Another kind:
        ``ConfigError`` (key ``kind``)."""
    def _repr_png_(self) -> bytes:
        """The boxplot's PNG (Fig. 6)."""

@final
class FaultBenchResult:
    """The fault bench (``dualctl faultbench``)."""

    #: The controllers in column order (kind names, registered names).
    controllers: list[str]
    seeds: int
    #: The blind stop every run had (s), or None.
    blind_stop: Optional[float]
    #: Column name (as faultbench.csv) -> numpy array, one row per cell.
    cells: dict[str, np.ndarray]
    #: Column name (as faultbench-runs.csv) -> numpy array, one row per run.
    runs: dict[str, np.ndarray]
    #: The Markdown table the CLI prints.
    table: str
    #: The output folder, or None.
    out: Optional[str]
    wall_seconds: float
    def to_pandas(self, which: str = "cells") -> Any:
        """``cells`` (``"cells"``) or ``runs`` (``"runs"``) as a
        ``pandas.DataFrame``."""

@final
class ProbingResult:
    """How much the dual laws probe, and when (``dualctl probing``)."""

    trials: int
    seed: int
    #: The bin width (s).
    bin: float
    #: Q3 / Q1 of the dual mode (``controller.q3_ratio``).
    q3_ratio: float
    #: Per dual controller, as probing.json's ``"summaries"``.
    summaries: list[dict[str, Any]]
    #: Column name (as probing.csv) -> numpy array, one row per controller and bin.
    bins: dict[str, np.ndarray]
    #: Column name (as probing-trials.csv) -> numpy array, one row per trial and controller.
    per_trial: dict[str, np.ndarray]
    #: The Markdown table the CLI prints.
    table: str
    #: The output folder, or None.
    out: Optional[str]
    wall_seconds: float
    def to_pandas(self, which: str = "bins") -> Any:
        """``bins`` (``"bins"``) or ``per_trial`` (``"trials"``) as a
        ``pandas.DataFrame``."""

@final
class Figure:
    """A figure drawn by dualctl's own renderer (pure Rust, embedded font),
    the one the CLI writes its figures with. A notebook shows it
    (``_repr_png_``); no matplotlib is involved."""

    #: The kind (the CLI's file stem: ``trajectory``, ``errors``,
    #: ``health``, ``boxplot``, ``means``, ``normality``).
    kind: str
    #: The figure's title.
    title: str
    #: ``(width, height)`` in pixels.
    size: Tuple[int, int]
    #: The PNG file's bytes.
    png: bytes
    #: The SVG document.
    svg: str
    def _repr_png_(self) -> bytes: ...
    def save(self, path: _Path) -> List[str]:
        """Writes the figure atomically (a temporary file renamed into
        place): a path ending in ``.png`` gets the PNG, in ``.svg`` the SVG,
        any other path both, as ``path.svg`` and ``path.png`` (the CLI's
        names). Returns the paths written."""

@final
class Analysis:
    """Table II's statistics of a costs table (``analyse``), by the CLI's
    own analysis."""

    #: The number of trials in the table.
    trials: int
    #: Table II as ``dualctl montecarlo`` prints it.
    table: str
    #: ``summary.csv``'s text.
    summary_csv: str
    #: ``report.md``'s text.
    report: str
    def to_dict(self) -> dict[str, Any]:
        """``stats.json`` as a dict (the CLI's schema: a diverged run's cost
        is +inf, ``null`` in JSON)."""
    def to_json(self) -> str:
        """``stats.json``'s text, byte for byte as ``dualctl montecarlo``
        writes it."""
    def plot(self, kind: Optional[str] = None) -> Figure:
        """As ``MonteCarloResult.plot`` (``None``: ``"boxplot"``)."""
    def _repr_png_(self) -> bytes: ...

def analyse(
    costs: Any, scenario: Optional[Scenario] = None, *, controllers: Optional[Sequence[str]] = None
) -> Analysis:
    """Table II's statistics of ``costs``: the path of a ``costs.csv`` file
    (str or path-like; more columns than the CLI's are allowed), a
    ``pandas.DataFrame`` or a dict of columns (``MonteCarloResult.costs``)
    with at least ``trial``, ``controller`` (the paper's names, e.g.
    ``UT-DUA``, or the kinds), ``cost`` (``inf`` for a diverged run) and
    ``diverged``; the other columns of costs.csv are read when present.
    Computed by the CLI's analysis (the same Rust code): ``to_dict()`` of
    a ``dualctl montecarlo``'s costs.csv equals its ``stats.json``.
    ``controllers``: names of registered controllers (docs/own-controller.md)
    the table may hold besides the built-ins; each is an extra row.
    ``scenario`` (default: the default one) gives the faults stats.json
    names and the settings the figures and report name. A bad table (a
    missing column, a NaN cost, a cell of the wrong type, no rows):
    ``ValueError``, one line naming the column, row and value."""

def write_montecarlo(
    costs: Any,
    out: _Path,
    scenario: Optional[Scenario] = None,
    *,
    controllers: Optional[Sequence[str]] = None,
) -> Analysis:
    """Writes ``dualctl montecarlo``'s outputs of ``costs`` (as ``analyse``)
    into folder ``out`` (created if missing): ``summary.csv``,
    ``stats.json``, the ``boxplot``, ``means`` and ``normality`` figures
    (SVG and PNG) and ``report.md``, each atomically, by the CLI's code
    (``costs.csv`` itself is the caller's). Returns the ``Analysis``.
    ``python -m dualctl.mujoco montecarlo`` writes its outputs with it."""

@final
class StudyResult:
    """A what-if study (``dualctl study``)."""

    #: Per point: ``{"values": {factor: level}, "stats": {...}, "costs": {...}}``.
    points: list[dict[str, Any]]
    #: The summary the CLI prints.
    text: str
    #: The output folder.
    out: str

def simulate(
    kind: str,
    scenario: Optional[Scenario] = None,
    seed: Optional[int] = None,
    faults: Sequence[str] = (),
    *,
    out: Optional[_Path] = None,
    every: Optional[int] = None,
    keep: Optional[str] = None,
    force: bool = False,
) -> Run:
    """One run of controller ``kind`` on ``scenario`` (default: the defaults),
    bit-identical to ``dualctl simulate``. ``seed`` overrides ``simulation.seed``;
    ``faults`` are added to the scenario's (``"spike@10,magnitude=40"``, as
    ``--fault``). Releases the GIL.

    What is kept of the time series (a run may have up to 10**7 steps):

    - ``out``: a file to stream every step to, as it is computed: the CLI's
      ``timeseries.csv``, byte for byte, written by the CLI's code
      (atomically: under a temporary name, renamed into place when the run
      is complete; on an error nothing is left). An existing file is
      replaced only with ``force=True``; a folder or a non-regular file
      (``/dev/null``) is refused. Its disk space is checked first, as the
      CLI's.
    - ``every``: keep every ``every``-th step in ``Run.timeseries`` (rows
      ``0, every, 2 every, ...``, what ``full[::every]`` would be).
    - ``keep``: ``"all"`` (the time series in ``Run.timeseries``, decimated
      by ``every``) or ``"summary"`` (no time series: ``Run.timeseries`` is
      ``None``; the cost, divergence, maxima and ``counters`` are the whole
      run's). Default: ``"summary"`` when ``out`` is given without
      ``every``, else ``"all"``.

    A kept step takes about 450 bytes (47 numeric columns of 8 bytes, 5
    one-byte flags and the status); memory does not otherwise grow with the run. A kept time series
    that would not fit in the memory available (``MemAvailable``, the
    cgroup's and ``ulimit -v``'s room, less 64 MB) is refused before the
    run with a ``ConfigError`` on ``every`` naming the bytes needed and
    available and the smallest ``every`` that fits.

    ``simulate(kind, sc, out="run.csv")`` runs a 10**7-step run in about
    60 MB; ``pandas.read_csv("run.csv")`` reads it back.
    """

def montecarlo(
    scenario: Optional[Scenario] = None,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int], Any]] = None,
    controllers: Optional[Mapping[str, Callable[[], Any]]] = None,
) -> MonteCarloResult:
    """The Monte Carlo study of Section IV-A2 (every trial runs the eight
    controllers on one random robot, the scenario's ``faults`` injected in
    every one), equal to ``dualctl montecarlo``.
    ``trials`` overrides ``montecarlo.trials``, ``seed``
    ``simulation.seed``; ``threads`` workers (default: all cores; results do
    not depend on it). Releases the GIL; Ctrl-C stops between trials with
    ``KeyboardInterrupt`` (nothing kept); ``progress(done)``, if given, is
    called with the number of finished trials (``dualctl.montecarlo``'s
    ``progress=True`` passes a tqdm bar). ``controllers``: ``{name:
    factory}`` of ``dualctl.PythonController``s, each run after the eight in
    every trial; a failure raises ``ControllerError`` when the study is
    done."""

def study(
    file: _Path,
    out: _Path,
    threads: Optional[int] = None,
    resume: bool = False,
    force: bool = False,
    progress: Optional[Callable[[int], Any]] = None,
    controllers: Optional[Mapping[str, Callable[[], Any]]] = None,
) -> StudyResult:
    """A what-if study file (``examples/studies/*.toml``), run into folder
    ``out`` exactly as ``dualctl study FILE --out OUT``; ``progress(done)``,
    if given, is called with the number of finished points; ``controllers``
    as ``montecarlo``'s, run at every point."""

def faultbench(
    scenario: Optional[Scenario] = None,
    kinds: Optional[Sequence[str]] = None,
    seeds: Optional[int] = None,
    blind_stop: Optional[float] = None,
    threads: Optional[int] = None,
    out: Optional[_Path] = None,
    force: bool = False,
    progress: Optional[Callable[[int], Any]] = None,
    controllers: Optional[Mapping[str, Callable[[], Any]]] = None,
) -> FaultBenchResult:
    """The fault bench, equal to ``dualctl faultbench``: the faults x
    ``kinds`` (default the six adaptive ones) and ``controllers`` (``{name:
    factory}`` of ``dualctl.PythonController``s) under the robust layers,
    ``seeds`` per cell (``None``: the bench's 20); ``out`` writes the CLI's files; ``progress(done)``
    is called with the number of finished runs; a controller's failure
    raises ``ControllerError`` once the bench is done."""

def probing(
    scenario: Optional[Scenario] = None,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    bin: Optional[float] = None,
    threads: Optional[int] = None,
    out: Optional[_Path] = None,
    force: bool = False,
    progress: Optional[Callable[[int], Any]] = None,
) -> ProbingResult:
    """How much the dual laws probe, and when, equal to ``dualctl
    probing``: each trial's EKF-DUA and UT-DUA run beside the cautious and
    HCE laws' torques from the same state, in time bins of ``bin`` s
    (``None``: 1 s);
    ``out`` writes the CLI's files; ``progress(done)`` is called with the
    number of finished trials."""

def calibrate(
    file: _Path,
    out: _Path,
    threads: Optional[int] = None,
    resume: bool = False,
    force: bool = False,
    progress: Optional[Callable[[int], Any]] = None,
) -> dict[str, Any]:
    """A calibration file run into folder ``out`` exactly as ``dualctl
    calibrate FILE --out OUT``; returns fit.json as a dict with
    ``"report"`` and ``"out"``; ``progress(done)``, if given, is called
    with the number of evaluations done."""

# ------------------------------------------------ dualctl experiment (Section IV-B)

def experiment(
    which: str,
    out: _Path,
    scenario: Optional[Scenario] = None,
    seed: Optional[int] = None,
    seeds: Optional[int] = None,
    resume: bool = False,
    force: bool = False,
    controllers: Optional[Mapping[str, Callable[[], Any]]] = None,
) -> dict[str, Any]:
    """Section IV-B in simulation on the realistic Neurobot plant, run into
    folder ``out`` exactly as ``dualctl experiment WHICH --out OUT``:
    ``which`` is ``"tracking"`` (Fig. 9 a, b: UT-DUA, EKF-DUA, NTNA),
    ``"line-reset"`` (Fig. 9 c, d: the six adaptive, estimate reset) or
    ``"all"``. The scenario's ``[experiment]`` section, ``simulation.seed``
    and ``faults`` apply (any other section set is a ``ConfigError``);
    ``seed`` and ``seeds`` override ``simulation.seed`` and
    ``experiment.seeds``; ``experiment.baselines`` (``["pi", "ce-rls"]``)
    adds the baselines. ``resume=True`` continues an interrupted multi-seed
    run, ``force=True`` writes into a non-empty folder. Releases the GIL.
    Returns ``summary.json`` as a dict (for ``"all"``: ``{"tracking": ...,
    "line_reset": ...}``; per test ``"summaries"``, one per controller,
    and with several seeds ``"seeds"["medians"]``).

    ``controllers``: ``{name: factory}`` of ``dualctl.PythonController``s,
    run in each test after the test's own and the baselines on the same
    plant, seed and streams (``reset`` gets the scenario and the seed); the
    line test's estimator reset does not reach them. If one raises, the
    experiment finishes, then ``ControllerError`` names the seed (as
    ``.trial``) and the message (``.result``: the summary dict)."""

# ------------------------------------------------ for dualctl.distributed

def _run_trials(
    scenario: Optional[Scenario],
    trials: Optional[int],
    seed: Optional[int],
    indices: Sequence[int],
    threads: Optional[int] = 1,
) -> Tuple[str, str, str]:
    """One Ray task: trials ``indices`` of the Monte Carlo study; returns
    (dualctl version, settings hash, the trials' costs.csv rows)."""

def _time_steps(
    kind: str, inputs: npt.ArrayLike, repeats: int = 5, scenario: Optional[Scenario] = None
) -> float:
    """For crates/bench/python: the Rust-only time of ``Controller.step`` (s per
    call, the median of ``repeats`` passes) on ``inputs``, shape ``(n, 6)``: rows
    ``[t, x, y, phi, nu_r, nu_l]``."""

@final
class MonteCarloJournal:
    """The CLI's Monte Carlo journal in folder ``out`` for trials run by a
    front-end's own workers; ``finish()`` writes the CLI's outputs."""

    def __new__(
        cls,
        out: _Path,
        scenario: Optional[Scenario] = None,
        trials: Optional[int] = None,
        seed: Optional[int] = None,
        resume: bool = False,
        force: bool = False,
    ) -> MonteCarloJournal: ...
    @property
    def trials(self) -> int: ...
    @property
    def settings_hash(self) -> str: ...
    @property
    def out(self) -> str: ...
    def missing(self) -> List[int]: ...
    def warnings(self) -> List[str]: ...
    def append(self, settings_hash: str, rows: str) -> int:
        """Records whole trials (costs.csv rows from ``_run_trials``) in one
        synced write; returns the number of trials."""
    def finish(self, threads: int = 1) -> MonteCarloResult: ...
    def close(self) -> None: ...

@final
class StudyJournal:
    """A what-if study in folder ``out`` whose points a front-end runs
    (each ``open_point(i)`` a MonteCarloJournal); ``finish()`` writes the
    CLI's study outputs."""

    def __new__(cls, file: _Path, out: _Path, resume: bool = False, force: bool = False) -> StudyJournal: ...
    @property
    def points(self) -> int: ...
    def point_scenario(self, i: int) -> Scenario: ...
    def open_point(self, i: int) -> MonteCarloJournal: ...
    def finish(self) -> StudyResult: ...
    def close(self) -> None: ...

# ------------------------------------------------ for dualctl.gym

@final
class _IdealLoop:
    """``simulate``'s closed loop on the ideal plant, one control instant at a
    time, the torque chosen by the caller (``dualctl.gym.DiffDriveEnv``): the
    same start, measurement-noise stream, cost and divergence rule, so that a
    ``Controller`` of ``scenario`` driving it equals ``simulate`` (or a
    ``montecarlo`` trial's row) bit for bit.

    ``_IdealLoop(scenario=None, trial=None, seed=None)``: ``trial=None``: the
    run of ``simulate(kind, scenario, seed)``; ``trial=i``: Monte Carlo trial
    ``i`` of ``scenario`` (its robot, seed and ``z0``, zero initial error). A
    scenario with ``faults`` is refused (``ConfigError`` on ``faults``).
    """

    def __new__(
        cls, scenario: Optional[Scenario] = None, trial: Optional[int] = None, seed: Optional[int] = None
    ) -> "_IdealLoop": ...
    def step(self, torque: _Vec) -> Optional[float]:
        """Holds ``torque`` (N m) over instant k's period and begins instant
        k + 1: the squared pose error it adds to the cost, or ``None`` when
        the run ended instead (diverged, or k was ``k_end``)."""
    def is_sane(self) -> bool: ...
    #: The instant (0 ..= ``k_end``), its time ``k T`` (s), the last instant.
    k: int
    t: float
    k_end: int
    period: float
    finished: bool
    diverged: bool
    diverged_at: Optional[float]
    #: ``C(k)`` so far (``inf`` once diverged); the finite sum.
    cost: float
    partial_cost: float
    #: ``||p_r - p||`` at instant k; the largest so far; the largest torque norm (N m).
    pose_error: float
    max_pose_error: float
    max_torque: float
    #: The noise seed (a trial's own); the trial index and its draws, or ``None``.
    seed: int
    trial: Optional[int]
    trial_params: Optional[Tuple[float, float, float, float]]
    #: A trial's prior draw (``None`` otherwise: ``Controller(kind, scenario)``'s).
    z0: Optional[np.ndarray]
    #: The scenario of the run's controllers (a trial's robot, the seed set).
    scenario: Scenario
    robot: Robot
    #: At instant k: the true pose (3,) and wheel speeds (2,), the measured
    #: speeds (2,), ``y`` (2,) or ``None``, ``p_r - p`` (3,, heading wrapped),
    #: the reference rows ``t``, ``t + T`` (2, 5), the torque the plant reports
    #: for the last period (``None`` at k = 0).
    pose: np.ndarray
    nu: np.ndarray
    nu_measured: np.ndarray
    y: Optional[np.ndarray]
    error: np.ndarray
    reference: np.ndarray
    applied_torque: Optional[np.ndarray]
