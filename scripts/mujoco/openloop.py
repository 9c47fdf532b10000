"""Issue 16: the model-vs-plant comparison of test_model_against_plant_open_loop
for any [mujoco] settings (one argument each, newlines as \\n): the worst
position, heading and wheel-speed differences over 10 s (docs/mujoco.md).

    .venv/bin/python scripts/mujoco/openloop.py "contact_timeconst = 0.02" "contact_timeconst = 0.002"
"""
import numpy as np, dualctl, math, sys
from dualctl.mujoco import MujocoPlant
for extra in sys.argv[1:]:
    s = dualctl.Scenario.from_toml_str("[trajectory]\nduration = 10.0\n[mujoco]\n" + extra.replace("\\n", "\n") + "\n")
    run = dualctl.simulate("ut-dua", s, seed=0)
    tau = np.stack([run.timeseries["tau_r"], run.timeseries["tau_l"]], 1)
    plant = dualctl.Plant.for_scenario(s); pose0, nu0 = plant.state
    mj = MujocoPlant(s.robot(), s.mujoco, period=s.period, pose=pose0, nu=nu0)
    worst = np.zeros(3)
    for k in range(len(tau) - 1):
        plant.advance(tau[k], s.period); mj.advance(tau[k])
        pp, pn = plant.state; mp, mn = mj.state
        worst = np.maximum(worst, [np.hypot(*(pp[:2] - mp[:2])), abs(math.remainder(pp[2] - mp[2], 2 * math.pi)), np.abs(pn - mn).max()])
    print(repr(extra), "pos %.4f m, phi %.4f rad, nu %.3f rad/s" % tuple(worst), "end x", pp[:2], mp[:2])
