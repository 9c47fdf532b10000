"""Gymnasium environments of dualctl (issue 29), and the paper's controllers
as policies.

``import dualctl.gym`` registers two environments (``pip install
'dualctl[gym]'``)::

    import gymnasium as gym
    import dualctl.gym

    env = gym.make("dualctl/DiffDrive-v0")          # the ideal plant (1)+(5)
    env = gym.make("dualctl/DiffDriveMujoco-v0")    # dualctl.mujoco's model

Episode: one run of the scenario (``k_end + 1`` control instants, period
``T``). ``reset(seed=i)`` draws the robot of Monte Carlo trial ``i`` (the
paper's randomisation: load mass, offset and wheel friction from
``[randomisation]``, the trial's own noise seed and prior draw ``z0``,
zero initial error), the same draw as row ``i`` of ``dualctl.montecarlo``;
``reset()`` without a seed goes on with the next trial (the first is trial
0). With ``robot="scenario"`` the robot, start and initial error are the
scenario's and ``reset(seed=s)`` is ``dualctl.simulate(kind, scenario,
seed=s)``'s run (``reset()``: ``simulation.seed``, then the next seed).

- action: the wheel torques ``(tau_r, tau_l)`` N m held over one period,
  ``Box(-L, L, (2,), float64)`` with ``L = controller.torque_limit`` (an
  unbounded box when the scenario sets no limit, ``torque_limit = 0``);
  an action outside the box is clipped to it.
- observation: ``Box((10,), float64)``, entries :data:`OBSERVATION`:
  the pose error ``p_r - p`` of the pose the controller sees (m, m, rad,
  world frame, heading wrapped to (-pi, pi]), the measured wheel speeds
  ``(nu_r, nu_l)`` rad/s (with the run's measurement noise) and the
  reference ``(x_r, y_r, phi_r, v_r, omega_r)`` at the instant.
- reward: ``-||p_r - p||^2`` of the instant the step reaches (true pose,
  heading wrapped): the sum of an episode's rewards is minus the paper's
  cost ``C = sum_{k=1}^{k_end} ||p_r,k - p_k||^2``, bit for bit ``-cost``
  of ``dualctl.simulate`` when the actions are its controller's.
- ``terminated``: the run diverged (the simulator's rule: the state not
  finite, a wheel faster than ``simulation.divergence_speed``, ``|x|`` or
  ``|y|`` beyond 1e4 m; MuJoCo: also a tipped chassis); that step's reward
  is ``-divergence_penalty`` (default 0: the cost of a diverged run is its
  partial sum) and its observation the diverged state's (non-finite
  entries replaced by 0 or the largest float).
- ``truncated``: the step reached the last instant ``k_end`` (an episode
  has ``k_end`` steps).
- ``info``: what the controller needs and the run's diagnostics, see
  :data:`INFO_KEYS`.

``policy(kind, env)`` is one of ``dualctl.KINDS`` or ``dualctl.BASELINES`` as a policy: a
``dualctl.Controller`` of the episode's scenario (the trial's robot for
PTNA, the trial's ``z0``), rebuilt at each new episode, mapping
``(observation, info)`` to the action; with it, an episode's
``-sum(rewards)`` equals ``dualctl.simulate``'s (or ``montecarlo``'s)
cost bit for bit.
"""

from __future__ import annotations

try:
    import gymnasium as _gym
    from gymnasium import spaces as _spaces
except ImportError as _e:  # pragma: no cover - depends on the install
    raise ImportError(
        "dualctl.gym needs Gymnasium, which dualctl does not install by default: "
        "pip install 'dualctl[gym]'"
    ) from _e

import math
import os
from typing import Any, Dict, Optional, Tuple

import numpy as np

import dualctl

from . import _dualctl

__all__ = [
    "ENV_IDS",
    "INFO_KEYS",
    "OBSERVATION",
    "ROBOTS",
    "ControllerPolicy",
    "DiffDriveEnv",
    "DiffDriveMujocoEnv",
    "policy",
]

#: The registered environment ids.
ENV_IDS = ("dualctl/DiffDrive-v0", "dualctl/DiffDriveMujoco-v0")

#: The observation's entries, in order (float64): the pose error of the
#: pose the controller sees (m, m, rad), the measured wheel speeds (rad/s),
#: the reference at the instant (m, m, rad, m/s, rad/s).
OBSERVATION = ("e_x", "e_y", "e_phi", "nu_r", "nu_l", "x_r", "y_r", "phi_r", "v_r", "omega_r")

#: ``robot=`` of the environments: ``"trial"`` (a Monte Carlo trial's robot
#: per reset, the paper's randomisation) or ``"scenario"`` (the scenario's).
ROBOTS = ("trial", "scenario")

#: The keys of ``info`` (reset and every step), each a fresh object:
#:
#: - ``k``, ``t``: the instant and its time (s); ``k_end``: the last one.
#: - ``pose`` (3,), ``nu_measured`` (2,), ``reference`` (2, 5): rows ``t``
#:   and ``t + T``, ``applied_torque`` (2,): what ``Controller.step`` takes,
#:   exactly as the simulator gives it (the simulator gives no applied
#:   torque at k = 0: zeros there); with ``simulation.noise_mode =
#:   "output"`` also ``y`` (2,), the output measurement (zeros at k = 0,
#:   where the simulator gives none).
#: - ``true_pose`` (3,), ``nu`` (2,): the plant's state; ``pose_error``:
#:   ``||p_r - p||`` of the true pose at ``k``.
#: - the run's diagnostics: ``cost`` (``C`` so far, inf once diverged),
#:   ``partial_cost`` (the finite sum), ``diverged``, ``diverged_at`` (s,
#:   ``inf`` while the run has not diverged), ``max_pose_error``,
#:   ``max_torque`` (N m, the largest torque norm applied so far).
#: - the episode: ``seed`` (the noise seed, a ``numpy.uint64``: a trial's
#:   seed may exceed 2^63), ``trial`` (the trial index; None with
#:   ``robot="scenario"``), ``trial_params`` (``load_mass``, ``load_offset``,
#:   ``friction_r``, ``friction_l``; None with ``robot="scenario"``).
#:
#: A key's type is the same at every step of an environment (no value is
#: None at one step and an array at another), so that Gymnasium's vector
#: environments can batch ``info``.
INFO_KEYS = (
    "k", "t", "k_end", "pose", "nu_measured", "reference", "applied_torque",
    "true_pose", "nu", "pose_error", "cost", "partial_cost", "diverged", "diverged_at",
    "max_pose_error", "max_torque", "seed", "trial", "trial_params",
)

_TRIAL_KEYS = ("load_mass", "load_offset", "friction_r", "friction_l")
_BIG = np.finfo(np.float64).max


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _copy(a: Any) -> Any:
    return None if a is None else np.array(a, dtype=np.float64)


def _zeros_if_none(a: Any) -> np.ndarray:
    return np.zeros(2) if a is None else np.array(a, dtype=np.float64)


def _inf_if_none(t: Optional[float]) -> float:
    return math.inf if t is None else float(t)


def _scenario_of(scenario: Any) -> "dualctl.Scenario":
    """``scenario=``: None (the defaults), a Scenario or a scenario file."""
    if scenario is None:
        return dualctl.Scenario.default()
    if isinstance(scenario, dualctl.Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return dualctl.Scenario.from_toml(scenario)
    raise ValueError(
        f"scenario = {scenario!r}: must be a dualctl.Scenario, the path of a scenario "
        "file (str or os.PathLike) or None (the defaults)"
    )


def _choice(name: str, value: Any, allowed: Tuple[str, ...]) -> str:
    if not (isinstance(value, str) and value in allowed):
        raise ValueError(
            f"{name} = {value!r}: must be one of {', '.join(repr(a) for a in allowed)}"
        )
    return value


def _penalty(value: Any) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not (math.isfinite(float(value)) and float(value) >= 0.0):
        raise ValueError(
            f"divergence_penalty = {value!r}: must be a finite number >= 0 "
            "(the reward of the step that diverges is -divergence_penalty)"
        )
    return float(value)


def _render_mode(value: Any) -> None:
    if value is not None:
        raise ValueError(f"render_mode = {value!r}: must be None (these environments do not render)")


class _Base(_gym.Env):
    """What both environments share: the spaces, the kwargs, the episode
    counter and seeds, the step's bookkeeping around ``_advance``."""

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: Any = None, robot: str = "trial",
                 divergence_penalty: float = 0.0, render_mode: Optional[str] = None) -> None:
        super().__init__()
        self.scenario = _scenario_of(scenario)
        self.robot = _choice("robot", robot, ROBOTS)
        self.divergence_penalty = _penalty(divergence_penalty)
        _render_mode(render_mode)
        self.render_mode = None
        if self.scenario.to_dict()["faults"]:
            raise ValueError(
                f"scenario: faults = {self.scenario.to_dict()['faults']!r}: must be empty "
                "(the environments inject no faults; use dualctl.simulate or dualctl.montecarlo)"
            )
        # info["y"]: the output measurement, with noise_mode = "output" only.
        self._output = self.scenario.to_dict()["simulation"]["noise_mode"] == "output"
        limit = float(self.scenario.to_dict()["controller"]["torque_limit"])
        #: The torque limit (N m), None when the scenario sets none.
        self.torque_limit: Optional[float] = limit if limit > 0 else None
        bound = limit if limit > 0 else np.inf
        self.action_space: _spaces.Box = _spaces.Box(-bound, bound, shape=(2,), dtype=np.float64)
        inf, pi = np.inf, np.pi
        low = np.array([-inf, -inf, -pi, -inf, -inf, -inf, -inf, -pi, -inf, -inf])
        self.observation_space = _spaces.Box(low, -low, dtype=np.float64)
        self._episode = -1
        self._next: Optional[int] = None
        self._done = True

    # ----------------------------------------------------------- episodes
    def _seed_of(self, seed: Optional[int]) -> int:
        if seed is None:
            if self._next is not None:
                return self._next
            return 0 if self.robot == "trial" else int(self.scenario.seed)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
            raise ValueError(f"seed = {seed!r}: must be an integer in [0, 2^64 - 1] or None")
        return int(seed)

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        if options:
            raise ValueError(
                f"options = {options!r}: must be None or empty (the episode is chosen by seed=)"
            )
        s = self._seed_of(seed)
        super().reset(seed=seed)
        self._done = True  # until the new episode has begun (a bad seed leaves none)
        self._begin(s)
        self._episode += 1
        self._next = (s + 1) % 2**64
        self._done = False
        return self._observation(), self._info()

    def step(self, action: Any):
        if self._done:
            raise RuntimeError("the episode is over (or was never started): call reset()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action: expected shape (2,) (tau_r, tau_l) N m, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action = {a.tolist()}: must be finite (N m)")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        added = self._advance(a)
        terminated = self._diverged()
        truncated = not terminated and self._k() >= self._k_end()
        self._done = terminated or truncated
        reward = -self.divergence_penalty if terminated else -added
        return self._observation(), float(reward), terminated, truncated, self._info()

    # ------------------------------------- what each plant's env provides
    #: ``(scenario, seed, z0)`` of the episode's controllers (set by ``_begin``).
    _setup: Tuple["dualctl.Scenario", Optional[int], Optional[np.ndarray]]

    def _begin(self, s: int) -> None:
        """Starts the episode of seed ``s`` (instant 0 measured)."""
        raise NotImplementedError

    def _advance(self, a: np.ndarray) -> float:
        """Applies torque ``a`` over one period; the cost term it adds."""
        raise NotImplementedError

    def _diverged(self) -> bool:
        raise NotImplementedError

    def _k(self) -> int:
        raise NotImplementedError

    def _k_end(self) -> int:
        raise NotImplementedError

    def _observation(self) -> np.ndarray:
        raise NotImplementedError

    def _info(self) -> Dict[str, Any]:
        raise NotImplementedError

    # ----------------------------------------------------------- for policies
    def controller_setup(self) -> Tuple["dualctl.Scenario", Optional[int], Optional[np.ndarray]]:
        """``(scenario, seed, z0)`` of the episode's controllers:
        ``dualctl.Controller(kind, scenario, seed=seed)``, then
        ``reset_estimate(z0)`` when ``z0`` is not None (a trial's prior draw)."""
        if self._episode < 0:
            raise RuntimeError("no episode yet: call reset()")
        sc, seed, z0 = self._setup
        return sc, seed, _copy(z0)

    @property
    def episode(self) -> int:
        """The episode counter (0 for the first reset)."""
        return self._episode


class DiffDriveEnv(_Base):
    """``dualctl/DiffDrive-v0``: the ideal plant (1)+(5) in ``dualctl.simulate``'s
    closed loop (see the module docs).

    ``DiffDriveEnv(scenario=None, robot="trial", divergence_penalty=0.0,
    render_mode=None)``: ``scenario`` a ``dualctl.Scenario``, a scenario file
    or None (the defaults; no ``faults``); ``robot`` one of :data:`ROBOTS`.
    """

    def __init__(self, scenario: Any = None, robot: str = "trial",
                 divergence_penalty: float = 0.0, render_mode: Optional[str] = None) -> None:
        super().__init__(scenario, robot, divergence_penalty, render_mode)
        # The scenario's errors now, not at the first reset.
        self._loop = self._make(0)

    def _make(self, s: int) -> "_dualctl._IdealLoop":
        if self.robot == "trial":
            return _dualctl._IdealLoop(self.scenario, trial=s)
        return _dualctl._IdealLoop(self.scenario, seed=s)

    def _begin(self, s: int) -> None:
        self._loop = self._make(s)
        self._setup = (self._loop.scenario, None, _copy(self._loop.z0))

    def _advance(self, a: np.ndarray) -> float:
        added = self._loop.step(a)
        return 0.0 if added is None else added

    def _diverged(self) -> bool:
        return self._loop.diverged

    def _k(self) -> int:
        return self._loop.k

    def _k_end(self) -> int:
        return self._loop.k_end

    def _observation(self) -> np.ndarray:
        lp = self._loop
        obs = np.empty(10, dtype=np.float64)
        obs[0:3] = lp.error
        obs[3:5] = lp.nu if lp.diverged else lp.nu_measured
        obs[5:10] = lp.reference[0]
        return np.nan_to_num(obs, nan=0.0, posinf=_BIG, neginf=-_BIG)

    def _info(self) -> Dict[str, Any]:
        lp = self._loop
        tp = lp.trial_params
        info = {
            "k": lp.k, "t": lp.t, "k_end": lp.k_end,
            "pose": lp.pose, "nu_measured": lp.nu_measured,
            "reference": lp.reference, "applied_torque": _zeros_if_none(lp.applied_torque),
            "true_pose": lp.pose, "nu": lp.nu, "pose_error": lp.pose_error,
            "cost": lp.cost, "partial_cost": lp.partial_cost, "diverged": lp.diverged,
            "diverged_at": _inf_if_none(lp.diverged_at), "max_pose_error": lp.max_pose_error,
            "max_torque": lp.max_torque, "seed": np.uint64(lp.seed),
            "trial": lp.trial, "trial_params": None if tp is None else dict(zip(_TRIAL_KEYS, tp)),
        }
        if self._output:
            info["y"] = _zeros_if_none(lp.y)
        return info


class DiffDriveMujocoEnv(_Base):
    """``dualctl/DiffDriveMujoco-v0``: the MuJoCo plant of ``dualctl.mujoco``
    (the ``mujoco`` extra), in the closed loop of ``dualctl.mujoco.run_loop``
    (see the module docs): a trial is ``dualctl.mujoco.montecarlo_trial``'s
    (its payload and friction, the start of ``dualctl.Plant.for_scenario``,
    speed noise ``simulation.noise_std`` seeded by the trial's seed); the pose
    and speeds the controller sees are ``MujocoPlant.measure()``'s (``[mujoco]
    pose``/``encoder``), the reward's pose error is the chassis' true pose.

    ``DiffDriveMujocoEnv(scenario=None, robot="trial", divergence_penalty=0.0,
    render_mode=None)``; ``controller.period`` a whole number of ``[mujoco]
    timestep``s.
    """

    def __init__(self, scenario: Any = None, robot: str = "trial",
                 divergence_penalty: float = 0.0, render_mode: Optional[str] = None) -> None:
        super().__init__(scenario, robot, divergence_penalty, render_mode)
        from . import mujoco  # noqa: F401  (the mujoco extra's ImportError, here)

        self.scenario.check_mujoco_period()
        self._T = self.scenario.period
        self._steps = self.scenario.k_end
        sim = self.scenario.to_dict()["simulation"]
        self._noise_std = float(sim["noise_std"])
        self._divergence_speed = float(sim["divergence_speed"])

    def _begin(self, s: int) -> None:
        sc = self.scenario
        if self.robot == "trial":
            tr = sc.trial(s)
            load = (tr["load_mass"], tr["load_offset"])
            friction = [tr["friction_r"], tr["friction_l"]]
            run = sc.with_values({"robot.load_mass": load[0], "robot.load_offset": load[1],
                                  "robot.friction": friction})
            noise_seed, z0, ctrl_seed = int(tr["seed"]), np.array(tr["z0"]), None
            self._trial: Optional[int] = s
            self._trial_params: Optional[Dict[str, float]] = {k: float(tr[k]) for k in _TRIAL_KEYS}
        else:
            rb = sc.to_dict()["robot"]
            load, friction = (rb["load_mass"], rb["load_offset"]), list(rb["friction"])
            run = sc.with_values({"simulation.seed": s})
            noise_seed, z0, ctrl_seed = s, None, s
            self._trial, self._trial_params = None, None
        base = run.with_values({"robot.load_mass": 0.0, "robot.load_offset": 0.0,
                                "robot.friction": friction}).robot()
        pose0, nu0 = dualctl.Plant.for_scenario(run).state
        from .mujoco import MujocoPlant

        self._plant = MujocoPlant(
            base, run.mujoco, period=self._T, pose=pose0, nu=nu0, payload=load,
            torque_limit=self.torque_limit, speed_noise_std=self._noise_std,
            seed=noise_seed % 2**63,
        )
        self._seed = noise_seed
        self._setup = (run, ctrl_seed, z0)
        T = self._T
        self._refs = run.references([k * T for k in range(self._steps + 2)])
        self._k_now = 0
        self._applied: Optional[np.ndarray] = None
        self._cost = 0.0
        self._max_pose_error = 0.0
        self._max_torque = 0.0
        self._diverged_at: Optional[float] = None
        self._measure()

    def _measure(self) -> None:
        """Instant k as run_loop sees it: the measurement (its noise draw),
        the true state, the sanity check, the pose error and the cost."""
        p = self._plant
        self._pose_m, self._nu_m = p.measure()
        self._true, self._nu = p.true_pose, p.nu
        nu = self._nu
        sane = p.is_sane() and abs(nu[0]) < self._divergence_speed and abs(nu[1]) < self._divergence_speed
        ref, true = self._refs[self._k_now], self._true
        e = (ref[0] - true[0], ref[1] - true[1], _wrap(ref[2] - true[2]))
        self._err = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)
        if not sane:
            self._diverged_at = self._k_now * self._T
            return
        self._max_pose_error = max(self._max_pose_error, self._err)
        if self._k_now >= 1:
            self._cost += self._err * self._err

    def _advance(self, a: np.ndarray) -> float:
        lim = self.torque_limit
        tau_c = np.clip(a, -lim, lim) if lim is not None else a
        self._max_torque = max(self._max_torque, float(np.hypot(*tau_c)))
        self._applied = self._plant.advance(a)
        self._k_now += 1
        self._measure()
        return 0.0 if self._diverged() else self._err * self._err

    def _diverged(self) -> bool:
        return self._diverged_at is not None

    def _k(self) -> int:
        return self._k_now

    def _k_end(self) -> int:
        return self._steps

    def _observation(self) -> np.ndarray:
        ref, pose = self._refs[self._k_now], self._pose_m
        obs = np.empty(10, dtype=np.float64)
        obs[0:3] = (ref[0] - pose[0], ref[1] - pose[1], _wrap(ref[2] - pose[2]))
        obs[3:5] = self._nu if self._diverged() else self._nu_m
        obs[5:10] = ref
        return np.nan_to_num(obs, nan=0.0, posinf=_BIG, neginf=-_BIG)

    def _info(self) -> Dict[str, Any]:
        k = self._k_now
        return {
            "k": k, "t": k * self._T, "k_end": self._steps,
            "pose": _copy(self._pose_m), "nu_measured": _copy(self._nu_m),
            "reference": np.array(self._refs[k:k + 2]), "applied_torque": _zeros_if_none(self._applied),
            "true_pose": _copy(self._true), "nu": _copy(self._nu), "pose_error": self._err,
            "cost": math.inf if self._diverged() else self._cost,
            "partial_cost": self._cost, "diverged": self._diverged(),
            "diverged_at": _inf_if_none(self._diverged_at), "max_pose_error": self._max_pose_error,
            "max_torque": self._max_torque, "seed": np.uint64(self._seed),
            "trial": self._trial,
            "trial_params": None if self._trial_params is None else dict(self._trial_params),
        }


class ControllerPolicy:
    """Controller ``kind`` as a policy of ``env`` (made by :func:`policy`):
    ``policy(observation, info) -> action`` (``(tau_r, tau_l)`` N m, float64).
    It reads ``info`` (the exact measurement and reference the simulator
    gives its controller); given a reset's ``info`` (``info["k"] == 0``) it
    builds a fresh ``dualctl.Controller`` for the env's new episode
    (``env.unwrapped.controller_setup()``: the trial's robot and ``z0``).
    ``controller`` is the current one, ``diagnostics`` its last step's."""

    def __init__(self, kind: str, env: Any, safety: Optional[str] = None) -> None:
        kinds = tuple(dualctl.KINDS) + tuple(dualctl.BASELINES)
        if not (isinstance(kind, str) and kind in kinds):
            raise ValueError(
                f"kind = {kind!r}: must be one of {', '.join(kinds)} (dualctl.KINDS, dualctl.BASELINES)"
            )
        if safety is not None:
            _choice("safety", safety, tuple(dualctl.SAFETY_PRESETS))
        base = getattr(env, "unwrapped", env)
        if not isinstance(base, _Base):
            raise ValueError(
                f"env = {env!r}: must be a dualctl.gym environment "
                f"({', '.join(ENV_IDS)}, made with gymnasium.make or directly)"
            )
        self.kind = kind
        self.safety = safety
        self.env = base
        self.controller: Optional[dualctl.Controller] = None
        self.diagnostics: Optional[dualctl.Diagnostics] = None
        self._episode: Optional[int] = None
        self.label = dualctl.Controller(kind, base.scenario).label

    def reset(self) -> None:
        """A fresh controller for the env's current episode."""
        sc, seed, z0 = self.env.controller_setup()
        c = dualctl.Controller(self.kind, sc, safety=self.safety, seed=seed)
        if z0 is not None:
            c.reset_estimate(z0)
        self.controller = c
        self.diagnostics = None
        self._episode = self.env.episode

    def __call__(self, observation: Any, info: Optional[Dict[str, Any]] = None) -> np.ndarray:
        if not isinstance(info, dict):
            raise TypeError(
                "policy(observation, info): info must be the dict the env's reset/step returned "
                "(the policy reads the exact measurement and reference from it)"
            )
        if info.get("k") == 0 or self.controller is None:
            self.reset()
        assert self.controller is not None
        # At k = 0 the simulator gives its controller no applied torque and no y.
        first = info["k"] == 0
        tau, self.diagnostics = self.controller.step(
            info["t"], info["pose"], info["nu_measured"], info["reference"],
            applied_torque=None if first else info["applied_torque"],
            y=None if first else info.get("y"),
        )
        return tau

    def __repr__(self) -> str:
        return f"ControllerPolicy({self.kind!r}, episode={self._episode})"


def policy(kind: str, env: Any, safety: Optional[str] = None) -> ControllerPolicy:
    """Controller ``kind`` (one of ``dualctl.KINDS`` or ``dualctl.BASELINES``) as a policy of ``env``
    (a dualctl.gym environment, wrapped or not): see :class:`ControllerPolicy`.
    ``safety`` overrides ``controller.safety`` (one of ``dualctl.SAFETY_PRESETS``)."""
    return ControllerPolicy(kind, env, safety)


def _register() -> None:
    for env_id, cls in zip(ENV_IDS, ("DiffDriveEnv", "DiffDriveMujocoEnv")):
        if env_id not in _gym.registry:
            _gym.register(id=env_id, entry_point=f"dualctl.gym:{cls}", nondeterministic=False)


_register()
