"""Error signals over time for one recorded case: what the video's text and the error plot show.

The metrics of ``metrics.py`` reduce these signals to numbers (final value, RMS, max); here they
stay arrays, one value per recorded sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wmrsim.metrics import heading_errors, position_errors
from wmrsim.tasks import Task
from wmrsim.trajectory import Trajectory


@dataclass(frozen=True)
class Signal:
    """A named error signal: ``values[i]`` [unit] at ``traj.t[i]``; ``metric`` is the metric whose
    score bound applies to it (drawn on the error plot)."""

    name: str
    unit: str
    values: np.ndarray
    metric: str | None = None


def error_signals(traj: Trajectory, task: Task) -> list[Signal]:
    """The task's error signals, the main one first.

    Tasks with a goal: distance to the goal position [m] and |heading error| [rad]. Tracking tasks:
    the distance from the reference at the same time [m]. Tasks with a path: the signed cross-track
    error [m]. Empty for a task that has none of these.
    """
    signals = []
    try:
        task.reference_errors(traj)
    except NotImplementedError:
        pass
    else:
        signals.append(Signal("position error", "m", position_errors(traj, task), "max_position_error"))
    try:
        signals.append(Signal("cross-track error", "m", np.asarray(task.cross_track_errors(traj)),
                              "max_cross_track_error"))
    except NotImplementedError:
        pass
    if task.goal is not None:
        signals.append(Signal("position error", "m", position_errors(traj, task), "final_position_error"))
        signals.append(Signal("heading error", "rad", heading_errors(traj, task), "final_heading_error"))
    return signals
