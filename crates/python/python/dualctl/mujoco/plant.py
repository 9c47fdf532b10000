"""``MujocoPlant``: Neurobot in MuJoCo for dualctl's controllers.

The MuJoCo step is ``[mujoco] timestep`` (1 ms); the controller's torque is
held over its period (zero-order hold: ``nstep = period / timestep`` MuJoCo
steps per control step, clipped to the actuators' range by MuJoCo). Measured
wheel speeds are the hinge joint velocities, or, with the realistic plant's
encoder model (``counts_per_rev``), the counts ``floor(theta C / 2 pi)``
differenced over the period times ``2 pi / (C T)`` (``c_{-1} = c_0``). The
pose is the chassis body's (ground truth) or dead reckoning from the wheel
angles (``pose = "odometry"``; exact arcs with the nominal ``r``, ``b``).

Wheel slip (issue 29): per wheel the longitudinal slip speed
``s = r omega - v_c`` (m/s), ``omega`` the hinge's speed, ``r`` the robot's
wheel radius and ``v_c`` the wheel centre's velocity along the chassis
heading (the free joint's linear velocity plus the yaw rate times the
wheel's lateral offset ``-/+ b``, right/left). Rolling without slip gives
``s = 0``; ``s > 0`` is a spinning wheel (traction), ``s < 0`` a skidding
one (braking). It is evaluated after every MuJoCo step (1 ms) of
``advance``: ``period_slip`` is the largest-magnitude ``s`` of each wheel
over the last period (signed), ``slip_peak`` the largest ``|s|`` since the
start, ``slip_time`` the seconds with ``|s| > SLIP_THRESHOLD`` on either
wheel and ``slip_first`` the first such time (s, ``None`` if never).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

import mujoco

import dualctl

from .mjcf import neurobot_xml


#: m/s: a wheel "slips" when ``|s|`` exceeds it. MuJoCo's soft contacts creep
#: on the default floor (friction 1): a few um/s rolling at constant speed,
#: about 1.4 mm/s when both motors start the robot from rest with their full
#: 6.24 N m (``test_slip_*``); 0.02 m/s is 2 % of the trajectories' 1 m/s
#: top speed and ten times that creep.
SLIP_THRESHOLD = 0.02


def _yaw(xmat: np.ndarray) -> float:
    return math.atan2(xmat[3], xmat[0])


class MujocoPlant:
    """Neurobot in MuJoCo (see the module docs).

    ``robot``: the simulated ``dualctl.Robot``; ``mujoco``: the scenario's
    ``[mujoco]`` dict; ``period``: the control period (s, a whole number of
    MuJoCo steps); ``pose``/``nu``: the start (m, m, rad; rad/s);
    ``payload`` ``(kg, m)``; ``torque_limit`` N m or ``None``; ``coulomb``
    N m; ``counts_per_rev``: encoder counts per wheel revolution (``None`` =
    exact joint velocities); ``speed_noise_std`` rad/s with ``seed``;
    ``settle``: seconds of settling on the floor before ``t = 0`` (the soft
    contacts compress under the weight; the planar pose and the speeds are
    then put back exactly).
    """

    def __init__(
        self,
        robot: "dualctl.Robot",
        mujoco_settings: Optional[Mapping[str, Any]] = None,
        *,
        period: float,
        pose: Union[Sequence[float], np.ndarray] = (0.0, 0.0, 0.0),
        nu: Union[Sequence[float], np.ndarray] = (0.0, 0.0),
        payload: Tuple[float, float] = (0.0, 0.0),
        torque_limit: Optional[float] = None,
        coulomb: Sequence[float] = (0.0, 0.0),
        counts_per_rev: Optional[float] = None,
        speed_noise_std: float = 0.0,
        seed: int = 0,
        settle: float = 0.3,
    ) -> None:
        m = dict(dualctl.Scenario.default().mujoco)
        if mujoco_settings is not None:
            m.update(mujoco_settings)
        self.settings = m
        self.robot = robot
        self.xml = neurobot_xml(
            robot, m, payload=payload, torque_limit=torque_limit, coulomb=coulomb
        )
        self.period = float(period)
        # The period must be a whole number of MuJoCo steps: the study
        # layer's rule and message (ConfigError, a ValueError), not a copy.
        dualctl.Scenario.from_dict({"mujoco": m}).with_values(
            {"controller.period": self.period}
        ).check_mujoco_period()
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.nstep = int(round(self.period / self.model.opt.timestep))
        self.torque_limit = torque_limit
        self.counts_per_rev = counts_per_rev
        self.odometry = m["pose"] == "odometry"
        self.noise = float(speed_noise_std)
        self.rng = np.random.default_rng(seed)
        mj = self.model
        self._chassis = mj.body("chassis").id
        self._qr = mj.jnt_qposadr[mj.joint("right").id]
        self._ql = mj.jnt_qposadr[mj.joint("left").id]
        self._vr = mj.jnt_dofadr[mj.joint("right").id]
        self._vl = mj.jnt_dofadr[mj.joint("left").id]
        # The free joint's velocity dofs (linear in the world frame, angular in the chassis frame).
        self._vf = mj.jnt_dofadr[mj.joint("base").id]
        self.mujoco_seconds = 0.0  # wall time of the MuJoCo steps and their slip evaluation (s)
        self.reset(pose, nu, settle=settle)

    # ------------------------------------------------------------ state
    def reset(self, pose: Sequence[float], nu: Sequence[float] = (0.0, 0.0), settle: float = 0.3) -> None:
        """Puts the robot at ``pose`` with wheel speeds ``nu``, on the floor."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        x, y, phi = (float(v) for v in pose)
        self._place(x, y, phi, d.qpos[2], (0.0, 0.0))
        if settle > 0:
            for _ in range(int(round(settle / m.opt.timestep))):
                d.qvel[:] = 0.0
                mujoco.mj_step(m, d)
            z = d.qpos[2]
            # Keep the settled height and tilt; put the planar pose back.
            q = d.qpos[3:7].copy()
            tilt_yaw = _yaw(d.xmat[self._chassis])
            self._place(x, y, phi, z, nu, tilt=(q, tilt_yaw))
        else:
            self._place(x, y, phi, d.qpos[2], nu)
        d.time = 0.0
        self._theta0 = np.array([d.qpos[self._qr], d.qpos[self._ql]])
        self._counts = self._count()
        self._counts_prev = self._counts.copy()
        self._odo = np.array([x, y, phi])
        self._theta_prev = self._theta0.copy()
        self.applied = np.zeros(2)
        self.period_slip = self.slip()
        self.slip_peak = float(np.max(np.abs(self.period_slip)))
        self.slip_time = 0.0
        self.slip_first: Optional[float] = 0.0 if self.slip_peak > SLIP_THRESHOLD else None

    def _place(self, x, y, phi, z, nu, tilt=None) -> None:
        m, d = self.model, self.data
        d.qpos[0:3] = (x, y, z)
        yaw_q = np.array([math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)])
        if tilt is not None:
            q, yaw0 = tilt
            undo = np.array([math.cos(-yaw0 / 2), 0.0, 0.0, math.sin(-yaw0 / 2)])
            t = np.empty(4)
            mujoco.mju_mulQuat(t, undo, q)  # the tilt alone
            mujoco.mju_mulQuat(yaw_q, yaw_q.copy(), t)
        d.qpos[3:7] = yaw_q
        r, b = self.robot.r, self.robot.b
        nr, nl = (float(v) for v in nu)
        v = r * (nr + nl) / 2.0
        w = r * (nr - nl) / (2.0 * b)
        d.qvel[:] = 0.0
        d.qvel[0:3] = (v * math.cos(phi), v * math.sin(phi), 0.0)
        d.qvel[3:6] = (0.0, 0.0, w)  # free joint: angular velocity in the local frame (z up)
        d.qvel[self._vr] = nr
        d.qvel[self._vl] = nl
        mujoco.mj_forward(m, d)

    def _count(self) -> np.ndarray:
        th = np.array([self.data.qpos[self._qr], self.data.qpos[self._ql]]) - self._theta0
        if self.counts_per_rev is None:
            return th
        return np.floor(th * self.counts_per_rev / (2 * math.pi))

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def true_pose(self) -> np.ndarray:
        """The chassis frame's (P_o's) pose ``(x, y, phi)``, phi in (-pi, pi]."""
        d = self.data
        p = d.xpos[self._chassis]
        return np.array([p[0], p[1], _yaw(d.xmat[self._chassis])])

    @property
    def nu(self) -> np.ndarray:
        """True wheel speeds (joint velocities, rad/s)."""
        return np.array([self.data.qvel[self._vr], self.data.qvel[self._vl]])

    @property
    def state(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.true_pose, self.nu

    def slip(self) -> np.ndarray:
        """The slip speeds ``(s_r, s_l)`` now (m/s; see the module docs)."""
        return np.array(self._slip())

    def _slip(self) -> Tuple[float, float]:
        d = self.data
        R = d.xmat[self._chassis]
        hx, hy, hz = R[0], R[3], R[6]  # the chassis x axis (heading) in the world
        n = math.sqrt(hx * hx + hy * hy + hz * hz)
        q = d.qvel
        f = self._vf
        v = (q[f] * hx + q[f + 1] * hy + q[f + 2] * hz) / n
        # omega x (0, y, 0) in the chassis frame is (-w_z y, 0, w_x y); its
        # component along the chassis x axis is -w_z y (y = -b right, +b left).
        wb = q[f + 5] * self.robot.b
        r = self.robot.r
        return r * q[self._vr] - (v + wb), r * q[self._vl] - (v - wb)

    def measure(self) -> Tuple[np.ndarray, np.ndarray]:
        """What the controller sees: ``(pose, nu_measured)``."""
        if self.counts_per_rev is None:
            nu = self.nu
        else:
            q = 2 * math.pi / (self.counts_per_rev * self.period)
            nu = (self._counts - self._counts_prev) * q
        if self.noise > 0:
            nu = nu + self.rng.normal(0.0, self.noise, 2)
        pose = self._odo.copy() if self.odometry else self.true_pose
        return pose, nu

    def advance(self, torque: Union[Sequence[float], np.ndarray]) -> np.ndarray:
        """Holds ``torque`` (N m) over one period; returns the torque applied
        (clipped to the actuators' range)."""
        import time

        d = self.data
        d.ctrl[0] = torque[0]
        d.ctrl[1] = torque[1]
        m, dt, lim = self.model, self.model.opt.timestep, SLIP_THRESHOLD
        pr = pl = 0.0
        peak = self.slip_peak
        t0 = time.perf_counter()
        for _ in range(self.nstep):
            mujoco.mj_step(m, d)
            sr, sl = self._slip()
            if abs(sr) > abs(pr):
                pr = sr
            if abs(sl) > abs(pl):
                pl = sl
            a = max(abs(sr), abs(sl))
            if a > lim:
                self.slip_time += dt
                if self.slip_first is None:
                    self.slip_first = float(d.time)
            if a > peak:
                peak = a
        self.mujoco_seconds += time.perf_counter() - t0
        self.slip_peak = peak
        self.period_slip = np.array([pr, pl])
        self.applied = np.array(d.actuator_force[:2])
        self._counts_prev = self._counts
        self._counts = self._count()
        th = np.array([d.qpos[self._qr], d.qpos[self._ql]])
        dr, dl = th - self._theta_prev
        self._theta_prev = th
        if self.odometry:
            r, b = self.robot.r, self.robot.b
            ds, dphi = r * (dr + dl) / 2.0, r * (dr - dl) / (2.0 * b)
            x, y, phi = self._odo
            x += ds * math.cos(phi + dphi / 2)
            y += ds * math.sin(phi + dphi / 2)
            phi = math.atan2(math.sin(phi + dphi), math.cos(phi + dphi))
            self._odo = np.array([x, y, phi])
        return self.applied.copy()

    def is_sane(self) -> bool:
        """Finite state, upright chassis (|roll|, |pitch| < 0.5 rad)."""
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return False
        return d.xmat[self._chassis][8] > math.cos(0.5)
