"""Issue 16: the robot creeping (a 0.1 m/s speed loop, +-6.24 N m) at a
1 cm step 0.4 m ahead, rigid or sprung casters: every 0.5 s its x, chassis
height and the normal forces on the wheels and on the casters
(docs/mujoco.md, "The bump").

    .venv/bin/python scripts/mujoco/step.py
"""
import numpy as np, dualctl, mujoco, sys
from dualctl.mujoco import MujocoPlant
for tc, k in ((0.02, 0.0), (0.002, 0.0), (0.002, 1e4)):
    s = dualctl.Scenario.from_toml_str(f"[mujoco]\nbump_x = 0.4\nbump_length = 0.5\nbump_height = 0.01\ncaster_stiffness = {k}\ncontact_timeconst = {tc}\n")
    mj = MujocoPlant(s.robot(), s.mujoco, period=0.005, torque_limit=6.24)
    m = mj.model
    d = mj.data
    wheels = [i for i in range(m.ngeom) if m.geom_bodyid[i] in (m.body("wheel_r").id, m.body("wheel_l").id)]
    out = []
    for n in range(1600):
        mj.advance(5.0 * (1.6 - mj.nu))
        if n % 100 == 99:
            fw = fc = 0.0
            f6 = np.zeros(6)
            for j in range(d.ncon):
                c = d.contact[j]
                mujoco.mj_contactForce(m, d, j, f6)
                if c.geom1 in wheels or c.geom2 in wheels: fw += f6[0]
                else: fc += f6[0]
            out.append(f"t={d.time:.1f} x={mj.true_pose[0]:.3f} z={d.qpos[2]:.4f} Nwheels={fw:.0f} Ncasters={fc:.0f} tau={mj.applied[0]:.2f}")
    print(tc, k); print("\n".join(out[:10]))
