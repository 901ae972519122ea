"""wmrsim: textbook kinematic controllers for wheeled mobile robots against MuJoCo dynamics.

Public API: :func:`load_scenario`, :func:`run`, :class:`Result`.
"""

from __future__ import annotations

import os

# Offscreen rendering needs a GL backend chosen before mujoco or dm_control is imported; EGL works
# on headless machines and keeps dm_control from printing a GLFW warning.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

from wmrsim.runner import Result, run  # noqa: E402
from wmrsim.scenario import Scenario, ScenarioError, load_scenario  # noqa: E402

__all__ = ["__version__", "load_scenario", "run", "Result", "Scenario", "ScenarioError"]
