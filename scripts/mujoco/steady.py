"""Issue 16 diagnosis: the tracking test's steady error on MuJoCo under
[mujoco] variants (docs/mujoco.md, "The steady-error gap").

    .venv/bin/python scripts/mujoco/steady.py VARIANTS [SEEDS] [KINDS]
    e.g. scripts/mujoco/steady.py tc02,tc002,noenc,noslip,imp 3 ut-dua,ntna

prints, per variant, the median (and per-seed) steady error of each kind
over seeds 0..SEEDS-1."""
import sys
import time

import numpy as np

import dualctl
from dualctl.mujoco.run import experiment_runs

VARIANTS = dict(
    tc02="contact_timeconst = 0.02", tc01="contact_timeconst = 0.01",
    tc005="contact_timeconst = 0.005", tc002="contact_timeconst = 0.002",
    noenc="contact_timeconst = 0.02\nencoder = false",
    noslip="contact_timeconst = 0.02\nnoslip_iterations = 20",
    imp="contact_timeconst = 0.02\nimpratio = 10.0",
    onecaster="contact_timeconst = 0.002\ncasters = 1",
    sprung="contact_timeconst = 0.002\ncaster_stiffness = 10000.0",
)
sel = sys.argv[1].split(",") if len(sys.argv) > 1 else list(VARIANTS)
seeds = range(int(sys.argv[2]) if len(sys.argv) > 2 else 3)
kinds = (sys.argv[3] if len(sys.argv) > 3 else "ut-dua,ntna").split(",")
for v in sel:
    s = dualctl.Scenario.from_toml_str("[mujoco]\n" + VARIANTS[v] + "\n")
    t0 = time.time()
    res = {k: [] for k in kinds}
    for sd in seeds:
        _, _, sums = experiment_runs(s, "tracking", sd, controllers=kinds)
        for k, sm in zip(kinds, sums):
            res[k].append(sm["steady_state_error"])
    print(v, {k: f"{np.median(x):.3e} ({', '.join(f'{y:.2e}' for y in x)})" for k, x in res.items()},
          f"{time.time() - t0:.0f} s", flush=True)
