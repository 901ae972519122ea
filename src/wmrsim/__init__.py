"""wmrsim: textbook kinematic controllers for wheeled mobile robots against MuJoCo dynamics.

Public API: :func:`load_scenario`, :func:`run`, :class:`Result`, :class:`Scenario`,
:class:`ScenarioError` and ``__version__``. Everything else lives in the submodules
(``wmrsim.controllers``, ``wmrsim.tasks``, ``wmrsim.plots``, ...).
"""

import os as _os

# Offscreen rendering needs a GL backend chosen before mujoco or dm_control is imported; EGL works
# on headless machines and keeps dm_control from printing a GLFW warning.
_os.environ.setdefault("MUJOCO_GL", "egl")


def _import_mjcf_without_gl() -> None:
    """Import dm_control (used here only to compose MJCF) with its own rendering switched off.

    Imported under MUJOCO_GL=egl, dm_control opens an EGL display at once, and its import fails
    where EGL is missing, taking every wmrsim command down with it. wmrsim renders through
    ``mujoco.Renderer`` (render.py), whose backend mujoco picks from MUJOCO_GL when it is imported,
    before this.
    """
    import mujoco  # noqa: F401  (picks its GL backend from MUJOCO_GL now)

    chosen = _os.environ["MUJOCO_GL"]
    _os.environ["MUJOCO_GL"] = "disable"
    try:
        import dm_control.mjcf  # noqa: F401
    finally:
        _os.environ["MUJOCO_GL"] = chosen


_import_mjcf_without_gl()
del _import_mjcf_without_gl

#: the package version (the same as the installed distribution's metadata)
__version__ = "0.2.0"

from wmrsim.runner import Result, run  # noqa: E402
from wmrsim.scenario import Scenario, ScenarioError, load_scenario  # noqa: E402

__all__ = ["__version__", "load_scenario", "run", "Result", "Scenario", "ScenarioError"]
