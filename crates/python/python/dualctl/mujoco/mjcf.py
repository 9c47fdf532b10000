"""``neurobot.xml``: the MJCF model of Neurobot, generated from a
``dualctl.Robot`` (Table I, or a trial's / the realistic plant's robot) and a
scenario's ``[mujoco]`` section. No number of the robot is written here.

Bodies (SI units; world z up, the chassis frame at the axle midpoint P_o at
wheel-centre height, x forward, y left):

* ``chassis`` (free joint): mass ``m_c``, centre of mass at ``(d, 0, 0)``,
  yaw inertia ``I_c`` about it (roll/pitch inertias of a box of the robot's
  footprint: they do not enter the planar model (1)+(5)). Its box geom does
  not collide.
* ``wheel_r`` / ``wheel_l`` at ``(0, -b, 0)`` / ``(0, b, 0)``: mass ``m_w``,
  inertia ``I_w`` about the axle (y) and ``I_m`` about a diameter; hinge
  joints ``right`` / ``left`` about +y (positive = forward) with ``damping`` =
  the viscous friction ``F_r`` / ``F_l`` and ``frictionloss`` = the Coulomb
  friction (experiments). The collision geom is a sphere of radius ``r``: one
  contact point under the axle, as the rolling model assumes (a cylinder would
  touch along its edge).
* casters: frictionless spheres of radius ``r/2`` on the chassis, ahead of
  (and behind) the axle by ``caster_offset``, with ``priority="1"`` so that
  their friction (``caster_friction``), not the floor's, is used (contact
  parameters of two geoms mix by maximum otherwise). Rigid on the chassis
  (``caster_stiffness = 0``), or each on a vertical slide joint with that
  spring (N/m) and damping ``0.005 s x caster_stiffness``.
* ``payload`` (a trial's point mass): ``mass`` kg at ``offset`` m ahead of P_o.
* the floor: a plane of friction ``floor_friction``; with a slip patch the
  floor is five boxes whose tops are at z = 0, the patch one of them with
  ``slip_friction``; a bump is a box of height ``bump_height``.
* contacts: ``solref = "contact_timeconst 1"`` on every geom (MuJoCo's
  soft contacts; default 0.002 s, the stiffest at the 1 ms step: the wheels
  sink 0.0015 mm and roll on ``r`` within 0.02 %; at MuJoCo's own 0.02 s they
  sink 0.15 mm and roll on a radius 0.1 % short of ``r``).
* actuators: ``motor`` on each hinge, ``ctrlrange = ±torque_limit`` (the
  motors' continuous wheel torque, 6.24 N m, from ``experiment_setup``).
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Mapping, Optional, Sequence, Tuple

import dualctl

_FAR = 100.0  # half size of the floor boxes (m): beyond any run of the scenarios' limits.


def _f(v: float) -> str:
    return repr(float(v))


def neurobot_xml(
    robot: "dualctl.Robot",
    mujoco: Optional[Mapping[str, Any]] = None,
    *,
    payload: Tuple[float, float] = (0.0, 0.0),
    torque_limit: Optional[float] = None,
    coulomb: Sequence[float] = (0.0, 0.0),
) -> str:
    """The MJCF text of ``robot`` on the floor of ``mujoco`` (a ``[mujoco]``
    section as ``Scenario.mujoco`` returns it; default: the defaults).

    ``payload`` ``(mass kg, offset m)``; ``torque_limit`` N m (``None`` =
    unlimited); ``coulomb`` ``(right, left)`` N m."""
    m = dict(dualctl.Scenario.default().mujoco)
    if mujoco is not None:
        m.update(mujoco)
    r, b, d = robot.r, robot.b, robot.d
    fr, fl = robot.friction
    rc = r / 2.0
    off = m["caster_offset"]
    # Roll/pitch inertia of a uniform box of the footprint (2 off x 2 b x r).
    lx, ly, lz = 2 * off, 2 * b, r
    ixx = robot.m_c * (ly**2 + lz**2) / 12.0
    iyy = robot.m_c * (lx**2 + lz**2) / 12.0
    casters = [off] if m["casters"] == 1 else [off, -off]
    lim = (
        f'ctrllimited="true" ctrlrange="{_f(-torque_limit)} {_f(torque_limit)}"'
        if torque_limit is not None
        else 'ctrllimited="false"'
    )
    floor = []
    mu = m["floor_friction"]
    patch = list(m["slip_patch"])
    if not patch:
        floor.append(
            f'<geom name="floor" type="plane" size="{_f(_FAR)} {_f(_FAR)} 0.1" '
            f'friction="{_f(mu)} 0 0" rgba="0.8 0.8 0.8 1"/>'
        )
    else:
        x0, y0, x1, y1 = patch
        F = _FAR

        def box(name, xa, xb, ya, yb, fric, rgba):
            return (
                f'<geom name="{name}" type="box" pos="{_f((xa + xb) / 2)} {_f((ya + yb) / 2)} -0.05" '
                f'size="{_f((xb - xa) / 2)} {_f((yb - ya) / 2)} 0.05" friction="{_f(fric)} 0 0" rgba="{rgba}"/>'
            )

        g = "0.8 0.8 0.8 1"
        floor += [
            box("floor_w", -F, x0, -F, F, mu, g),
            box("floor_e", x1, F, -F, F, mu, g),
            box("floor_s", x0, x1, -F, y0, mu, g),
            box("floor_n", x0, x1, y1, F, mu, g),
            box("slip_patch", x0, x1, y0, y1, m["slip_friction"], "0.3 0.5 0.9 1"),
        ]
    h = m["bump_height"]
    if h > 0:
        bx, bl = m["bump_x"], m["bump_length"]
        floor.append(
            f'<geom name="bump" type="box" pos="{_f(bx + bl / 2)} 0 {_f(h / 2)}" '
            f'size="{_f(bl / 2)} {_f(_FAR)} {_f(h / 2)}" friction="{_f(mu)} 0 0" rgba="0.6 0.4 0.2 1"/>'
        )
    pm, po = payload
    pay = (
        f'<body name="payload" pos="{_f(po)} 0 0"><inertial pos="0 0 0" mass="{_f(pm)}" '
        f'diaginertia="1e-9 1e-9 1e-9"/></body>'
        if pm > 0
        else ""
    )
    def caster_geom(i, x):
        return (f'<geom name="caster{i}" type="sphere" size="{_f(rc)}" pos="{_f(x)} 0 {_f(rc - r)}" '
                f'friction="{_f(m["caster_friction"])} 0 0" priority="1" condim="3" rgba="0.2 0.2 0.2 1"/>')

    k_c = m["caster_stiffness"]
    if k_c > 0:
        # A sprung caster: the ball on a vertical slide joint (spring
        # k_c, damping 0.005 s x k_c, +-r/2 of travel), a 50 g fork.
        cast = "\n      ".join(
            f'<body name="caster{i}_fork" pos="{_f(x)} 0 0">'
            f'<joint name="caster{i}_spring" type="slide" axis="0 0 1" stiffness="{_f(k_c)}" '
            f'damping="{_f(0.005 * k_c)}" limited="true" range="{_f(-rc)} {_f(rc)}"/>'
            f'<inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>'
            + caster_geom(i, 0.0) + "</body>"
            for i, x in enumerate(casters)
        )
    else:
        cast = "\n      ".join(caster_geom(i, x) for i, x in enumerate(casters))

    # I_w about the axle: up to I_m in the wheel body (a body's inertia must
    # satisfy A + B >= C), the rest as the hinge's armature (the reflected
    # rotor inertia is one: it only acts on the wheel's own rotation, as
    # I_w does in (1)).
    axle = min(robot.I_w, robot.I_m)
    arm = robot.I_w - axle

    def wheel(name, joint, y, damping, fric):
        # Wheel friction 0: the floor's (max) is the contact's.
        return f"""<body name="{name}" pos="0 {_f(y)} 0">
        <joint name="{joint}" type="hinge" axis="0 1 0" damping="{_f(damping)}" frictionloss="{_f(fric)}" armature="{_f(arm)}"/>
        <inertial pos="0 0 0" mass="{_f(robot.m_w)}" diaginertia="{_f(robot.I_m)} {_f(axle)} {_f(robot.I_m)}"/>
        <geom type="sphere" size="{_f(r)}" friction="0 0 0" condim="3" rgba="0.1 0.1 0.1 1"/>
      </body>"""

    return f"""<mujoco model="neurobot">
  <!-- generated by dualctl.mujoco.mjcf from dualctl.Robot: {robot!r} -->
  <compiler angle="radian"/>
  <option timestep="{_f(m["timestep"])}" solver="{m["solver"].upper() if m["solver"] != "newton" else "Newton"}"
          iterations="{int(m["iterations"])}" noslip_iterations="{int(m["noslip_iterations"])}"
          cone="{m["cone"]}" impratio="{_f(m["impratio"])}" integrator="implicitfast"/>
  <default>
    <!-- [mujoco] contact_timeconst: the soft contacts' time constant -->
    <geom solref="{_f(m["contact_timeconst"])} 1"/>
  </default>
  <worldbody>
    {chr(10).join("    " + g for g in floor).lstrip()}
    <body name="chassis" pos="0 0 {_f(r)}">
      <freejoint name="base"/>
      <inertial pos="{_f(d)} 0 0" mass="{_f(robot.m_c)}" diaginertia="{_f(ixx)} {_f(iyy)} {_f(robot.I_c)}"/>
      <geom type="box" size="{_f(off)} {_f(b - r / 2)} {_f(r / 2)}" pos="0 0 {_f(r / 2)}" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 0.6"/>
      {cast}
      {wheel("wheel_r", "right", -b, fr, coulomb[0])}
      {wheel("wheel_l", "left", b, fl, coulomb[1])}
      {pay}
    </body>
  </worldbody>
  <actuator>
    <motor name="tau_r" joint="right" gear="1" {lim}/>
    <motor name="tau_l" joint="left" gear="1" {lim}/>
  </actuator>
</mujoco>
"""


def write_atomic(path: "os.PathLike[str] | str", text: str) -> None:
    """Writes ``text`` to a temporary name beside ``path`` and renames it."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
