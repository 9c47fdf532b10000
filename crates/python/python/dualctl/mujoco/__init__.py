"""dualctl's controllers on a MuJoCo model of Neurobot (issue 16).

``neurobot_xml`` (mjcf.py) generates the MJCF from a ``dualctl.Robot`` and a
scenario's ``[mujoco]`` section; ``MujocoPlant`` (plant.py) steps it at 1 ms
with the controller's torque held over its period; run.py has the closed
loops, the Section IV-B tests and the Monte Carlo trials; ``python -m
dualctl.mujoco`` the commands (see docs/mujoco.md).
"""

try:
    import mujoco as _mujoco  # noqa: F401  (the extra's check; plant.py uses it)
except ImportError as _e:  # pragma: no cover - depends on the install
    raise ImportError(
        "dualctl.mujoco needs MuJoCo (and matplotlib for its figures), which dualctl "
        "does not install by default: pip install 'dualctl[mujoco]'"
    ) from _e

from .mjcf import neurobot_xml
from .plant import MujocoPlant
from .run import COLUMNS, LoopResult, experiment_runs, montecarlo_trial, run_loop, summarize

__all__ = ["neurobot_xml", "MujocoPlant", "COLUMNS", "LoopResult", "experiment_runs",
           "montecarlo_trial", "run_loop", "summarize"]
