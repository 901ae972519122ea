"""Watching a case live in MuJoCo's passive viewer (``wmrsim view``; Gymnasium's ``render_mode="human"``).

The viewer needs a display (an X11 or Wayland session); headless, both refuse at once with
:func:`display_problem`'s reason and the offscreen alternative. The closed loop is the one
``wmrsim run`` steps; the viewer shows its MjData after every control period, paced to real time
times ``speed``.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any

HEADLESS_HINT = "headless, render the run offscreen instead: wmrsim run SCENARIO --video out.mp4"


class ViewerError(Exception):
    """No display, or a viewer that cannot open (CLI exit 2)."""


def display_problem() -> str | None:
    """Why no window can open here (no display on Linux, a headless GL backend forced), or None."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return f"no display (neither DISPLAY nor WAYLAND_DISPLAY is set); {HEADLESS_HINT}"
    return None


def open_passive(model: Any, data: Any) -> Any:
    """MuJoCo's passive viewer on ``model``/``data``; ViewerError when there is no display."""
    problem = display_problem()
    if problem:
        raise ViewerError(problem)
    import mujoco.viewer

    try:
        return mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    except Exception as exc:  # noqa: BLE001 - GLFW's errors have no common type
        raise ViewerError(f"the viewer could not open ({type(exc).__name__}: {exc}); {HEADLESS_HINT}") from None


def view(scenario: Any, *, case: int = 0, speed: float = 1.0) -> Any:
    """Run case ``case`` of ``scenario`` in the viewer, paced to ``speed`` times real time; its
    (trajectory, divergence) when the case ends or the window closes."""
    from wmrsim.runner import ClosedLoop

    if not 0 <= case < len(scenario.starts):
        raise ViewerError(f"--case {case}: the scenario has cases 0..{len(scenario.starts) - 1}")
    problem = display_problem()  # before building anything
    if problem:
        raise ViewerError(problem)
    loop = ClosedLoop(scenario, scenario.starts[case], case=case)
    with open_passive(loop.model, loop.data) as window:
        began = time.perf_counter()
        while not loop.done and window.is_running():
            obs = loop.observe()
            if obs is not None:
                loop.apply(loop.controller.command(obs, obs.t))
            window.sync()
            ahead = loop.t / speed - (time.perf_counter() - began)
            if ahead > 0:
                time.sleep(ahead)
    return loop.finish()
