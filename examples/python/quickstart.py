"""Quick start: your own control loop on dualctl's plant.

A UT-DUA controller tracks the paper's demanding trajectory on the ideal
plant (1)+(5); the loop (clock, measurement noise, torque limit) is yours.
A loop to copy: the controller is told the torque the actuator really
applied (after your limit), and the heading error is wrapped to (-pi, pi].

    python examples/python/quickstart.py
"""

import math

import numpy as np

import dualctl


def wrap(angle: float) -> float:
    """``angle`` (rad) wrapped to (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


scenario = dualctl.Scenario.default().with_values({"trajectory.duration": 20.0})
plant = dualctl.Plant.for_scenario(scenario)      # Table I robot, RK4, at rest
ctrl = dualctl.Controller("ut-dua", scenario)     # the paper's dual controller
rng = np.random.default_rng(0)                    # your own sensor noise
T = ctrl.period                                   # 0.05 s
limit = 5.0                                       # your actuator limit (N m): clips the peaks

cost = 0.0
applied = None                                    # nothing applied before the first step
for k in range(scenario.k_end + 1):
    t = k * T
    pose, nu = plant.state                        # m, m, rad; rad/s
    nu_measured = nu + rng.normal(0.0, 0.01, 2)   # sigma = 0.01 rad/s
    # applied_torque: what the actuator delivered over the last period, so
    # that the estimator learns from the torque the robot really felt.
    tau, diag = ctrl.step(t, pose, nu_measured, applied_torque=applied)
    applied = np.clip(tau, -limit, limit)         # N m, held over [t, t + T)
    plant.advance(applied, T)
    err = scenario.reference(t)[:3] - pose        # x, y (m), heading (rad)
    err[2] = wrap(err[2])
    cost += float(err @ err) if k else 0.0

print(f"UT-DUA, own loop: cost C = {cost:.6f} m^2, last update: {diag.update}, "
      f"trace P = {diag.trace_p:.3g}")
print("estimate z (first 5 of", ctrl.estimate.size, "):", np.round(ctrl.estimate[:5], 4))
