"""Issue 16 diagnosis: UT-DUA's steady tracking error on MuJoCo (seed 0)
split into along-track, cross-track and heading parts, and the ratio of
the chassis speed to r x the mean wheel speed (the rolling radius / r),
for each contact_timeconst given (docs/mujoco.md).

    .venv/bin/python scripts/mujoco/components.py 0.02,0.002"""
import sys

import numpy as np

import dualctl
from dualctl.mujoco.run import experiment_runs

for tc in sys.argv[1].split(","):
    s = dualctl.Scenario.from_toml_str(f"[mujoco]\ncontact_timeconst = {tc}\n")
    setup, runs, sums = experiment_runs(s, "tracking", 0, controllers=["ut-dua"])
    c = runs["ut-dua"].columns
    t = c["t"]
    w = t > t[-1] - setup["steady_window"]
    ex, ey = c["x_ref"] - c["x_true"], c["y_ref"] - c["y_true"]
    ph = c["phi_true"]
    ephi = np.arctan2(np.sin(c["phi_ref"] - ph), np.cos(c["phi_ref"] - ph))
    along = np.cos(ph) * ex + np.sin(ph) * ey
    cross = -np.sin(ph) * ex + np.cos(ph) * ey
    v = np.hypot(np.gradient(c["x_true"], t), np.gradient(c["y_true"], t))
    nu = (c["nu_r"] + c["nu_l"]) / 2
    r = setup["true_robot"].r
    print(f"contact_timeconst {tc}: steady {sums[0]['steady_state_error']:.3e}; mean (std) over the last "
          f"{setup['steady_window']} s: along {along[w].mean():.2e} ({along[w].std():.1e}) m, "
          f"cross {cross[w].mean():.2e} ({cross[w].std():.1e}) m, heading {ephi[w].mean():.2e} "
          f"({ephi[w].std():.1e}) rad; v / (r nu) = {np.mean(v[w]) / (r * np.mean(nu[w])):.5f}")
