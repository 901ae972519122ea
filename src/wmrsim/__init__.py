"""wmrsim: textbook kinematic controllers for wheeled mobile robots against MuJoCo dynamics.

Public API: :func:`load_scenario`, :func:`run`, :class:`Result`, :class:`Scenario`,
:class:`ScenarioError` and ``__version__``. Everything else lives in the submodules
(``wmrsim.controllers``, ``wmrsim.tasks``, ``wmrsim.plots``, ...).

Importing the package loads nothing heavy: the API names are resolved on first use (PEP 562), so
``wmrsim --help`` does not pay for mujoco or pydantic. Worlds are composed with ``mujoco.MjSpec``;
dm_control is imported only by the dm_env environment (``wmrsim.env``).
"""

import os as _os

# Offscreen rendering needs a GL backend chosen before mujoco or dm_control is imported; EGL works
# on headless machines and keeps dm_control from printing a GLFW warning.
_os.environ.setdefault("MUJOCO_GL", "egl")

#: the package version (the same as the installed distribution's metadata)
__version__ = "0.2.0"

__all__ = ["__version__", "load_scenario", "run", "Result", "Scenario", "ScenarioError"]

#: public name -> the submodule that defines it (imported on first access)
_LAZY = {"run": "runner", "Result": "runner", "load_scenario": "scenario", "Scenario": "scenario",
         "ScenarioError": "scenario"}


def __getattr__(name: str):
    """The API names of ``_LAZY``; and a submodule (``wmrsim.scenario``), imported on first access,
    as importing the package once did for all of them."""
    import importlib
    import importlib.util

    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f"wmrsim.{module}"), name)
        globals()[name] = value
        return value
    if not name.startswith("__") and importlib.util.find_spec(f"wmrsim.{name}") is not None:
        return importlib.import_module(f"wmrsim.{name}")
    raise AttributeError(f"module 'wmrsim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
