"""Rewards: the negative of each task's main error signal, from the task's own scoring functions.

:func:`error_signal` gives the error e [m] at every recorded sample, computed by the same task
methods and metric helpers the metrics use (so the reward cannot drift from the score):

- pose tasks (``pose``, ``parallel_parking``): e = |p - p_goal| + (position band / heading band)
  * |wrap(theta - theta_goal)|, the bands being the task's settling tolerances
  (``settle_position_tol`` / ``settle_heading_tol``, 0.02 m / 0.05 rad by default: a heading error
  at the edge of its band weighs as much as a position error at the edge of its band);
- ``tracking``: e = |p(t) - p_r(t)|, the distance from the reference position at the same time
  (Kanayama et al. 1990);
- ``path_following`` and ``wall``: e = |cross-track error| (distance from the path; the wall
  distance minus the set distance);
- ``goalkeeper`` and ``goalkeeper_shots``: e = |r - d|, the distance from the arc (Indiveri 2002).

A step's reward is -mean(e) over the physics samples that step recorded, so that
``sum(rewards) * control_period`` approximates -integral(e dt) over the episode.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from wmrsim import metrics as metric_fns
from wmrsim.tasks.base import PathTask, Task
from wmrsim.tasks.goalkeeper import GoalkeeperTask
from wmrsim.tasks.pose import PoseTask
from wmrsim.tasks.tracking import TrackingTask
from wmrsim.tasks.wall import WallTask

#: what the reward of each task type is, for docs and ``wmrsim.env.WmrEnv.reward_description``
DESCRIPTIONS = {
    PoseTask: "-( |p - p_goal| + (settle_position_tol / settle_heading_tol) |wrap(theta - theta_goal)| ) [m]",
    TrackingTask: "-|p(t) - p_r(t)| [m] (distance from the reference position at the same time)",
    PathTask: "-|cross-track error| [m] (distance from the path)",
    WallTask: "-|distance to the wall - desired distance| [m]",
    GoalkeeperTask: "-|r - d| [m] (distance from the arc)",
}


def _kind(task: Task) -> type:
    for kind in (GoalkeeperTask, TrackingTask, PoseTask, WallTask, PathTask):  # subclasses first
        if isinstance(task, kind):
            return kind
    raise TypeError(f"wmrsim.env has no reward for task {type(task).__name__}: give the task an "
                    "`env_error(traj) -> np.ndarray` method (the error [m] at every sample, >= 0)")


def describe(task: Task) -> str:
    """The reward of ``task`` in words (with its unit)."""
    if hasattr(task, "env_error"):
        return f"-{type(task).__name__}.env_error"
    return DESCRIPTIONS[_kind(task)]


def samples(t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> Any:
    """A trajectory-like view (the fields the tasks' error methods read) over arrays of samples."""
    return SimpleNamespace(t=t, x=x, y=y, theta=theta)


def error_signal(task: Task, traj: Any) -> np.ndarray:
    """The task's main error e >= 0 [m] at every sample of ``traj`` (a Trajectory or :func:`samples`)."""
    if hasattr(task, "env_error"):
        return np.asarray(task.env_error(traj), dtype=float)
    kind = _kind(task)
    if kind is GoalkeeperTask:
        return np.abs(task.ranges(traj) - task.params.arc_radius)
    if kind is TrackingTask:
        return task.position_errors(traj)
    if kind is PoseTask:
        p = task.params
        weight = p.settle_position_tol / p.settle_heading_tol  # [m/rad]
        return metric_fns.position_errors(traj, task) + weight * metric_fns.heading_errors(traj, task)
    return np.abs(task.cross_track_errors(traj))


__all__ = ["DESCRIPTIONS", "describe", "error_signal", "samples"]
