"""Quick start: your own control loop on dualctl's plant.

A UT-DUA controller tracks the paper's demanding trajectory on the ideal
plant (1)+(5); the loop (clock, measurement noise, torque limit) is yours.

    python examples/python/quickstart.py
"""

import numpy as np

import dualctl

scenario = dualctl.Scenario.default().with_values({"trajectory.duration": 20.0})
plant = dualctl.Plant.for_scenario(scenario)      # Table I robot, RK4, at rest
ctrl = dualctl.Controller("ut-dua", scenario)     # the paper's dual controller
rng = np.random.default_rng(0)                    # your own sensor noise
T = ctrl.period                                   # 0.05 s

cost = 0.0
for k in range(scenario.k_end + 1):
    t = k * T
    pose, nu = plant.state                        # m, m, rad; rad/s
    nu_measured = nu + rng.normal(0.0, 0.01, 2)   # sigma = 0.01 rad/s
    tau, diag = ctrl.step(t, pose, nu_measured)   # N m, held over [t, t + T)
    tau = np.clip(tau, -20.0, 20.0)               # your actuator limit
    plant.advance(tau, T)
    err = scenario.reference(t)[:3] - pose
    cost += float(err @ err) if k else 0.0

print(f"UT-DUA, own loop: cost C = {cost:.6f} m^2, last update: {diag.update}, "
      f"trace P = {diag.trace_p:.3g}")
print("estimate z (first 5 of", ctrl.estimate.size, "):", np.round(ctrl.estimate[:5], 4))
