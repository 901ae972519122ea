"""Trajectory tracking: follow a time-parametrized reference unicycle (Kanayama et al. 1990; Canudas de Wit et al. 1993).

The controller observes the reference sample q_r(t), v_r(t) and its derivatives
(:class:`wmrsim.references.ReferenceSample`) in ``Observation.reference``. The cross-track error
is the signed distance of P from the reference's geometric trace (+ left of it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field, field_validator

from wmrsim.kinematics import Pose
from wmrsim.overlays import REFERENCE_RGBA, Arrow, Shape
from wmrsim.references import TRAJECTORIES, TrajectorySpec, parse_spec
from wmrsim.tasks.base import PATH_METRICS, TASKS, PathTask, PathTaskParams

#: metrics of the error against the reference at the same time (Kanayama et al. 1990)
TIMED_METRICS = ("rms_position_error", "max_position_error", "final_position_error", "rms_along_track_error",
                 "rms_heading_error")


class TrackingTaskParams(PathTaskParams):
    reference: TrajectorySpec = Field(
        description="reference trajectory {type: line|circle|polyline|figure_eight, ...} (wmrsim.references)"
    )

    @field_validator("reference", mode="before")
    @classmethod
    def _reference(cls, value: Any) -> TrajectorySpec:
        return parse_spec(TRAJECTORIES, value)


@TASKS.register("tracking")
class TrackingTask(PathTask):
    """Track a reference trajectory q_r(t) (Kanayama et al. 1990): the error posture should vanish.

    Scored against the reference at the same time (:meth:`reference_errors`, Kanayama et al. 1990),
    so a robot that stays on the reference's path but falls behind it fails; and against its path
    (cross-track error), which is what the transient converges to first.
    """

    Params = TrackingTaskParams
    description = "track a time-parametrized reference (line, circle, polyline, figure eight)"
    metrics = (*TIMED_METRICS, *PATH_METRICS)
    path_label = "reference"

    def __init__(self, params: TrackingTaskParams) -> None:
        super().__init__(params)
        self.trajectory = params.reference.build()
        self.path = self.trajectory.trace()
        self._errors: tuple[Any, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None

    def unbounded_s_range(self) -> tuple[float, float]:
        """From 2 m behind the reference's start to 10 m ahead of it [m]."""
        start = self.trajectory.sample(0.0)
        s0 = self.path.project(start.x, start.y)[0].s
        return (s0 - 2.0, s0 + 10.0)

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        return {"reference": self.trajectory.sample(t)}

    def overlays(self, t: float) -> list[Shape]:
        """The trace, and an arrow at the reference pose of time t."""
        return [*super().overlays(t), Arrow(self.trajectory.sample(t).pose, length=0.25, label="reference pose",
                                            rgba=REFERENCE_RGBA)]

    def reference_errors(self, traj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tracking error of Kanayama et al. (1990) at every sample, p_r taken at the sample's time:

        e1 = cos(theta) dx + sin(theta) dy  (along the robot's heading) [m],
        e2 = -sin(theta) dx + cos(theta) dy  (across it, + left) [m],
        e3 = wrap(theta_r - theta) [rad], with (dx, dy) = p_r(t) - p(t).
        Cached for the last trajectory asked about (the metrics ask several times).
        """
        if self._errors is not None and self._errors[0] is traj:
            return self._errors[1]
        x_r, y_r, theta_r = self.trajectory.poses(traj.t)
        dx, dy = x_r - traj.x, y_r - traj.y
        c, s = np.cos(traj.theta), np.sin(traj.theta)
        e3 = np.remainder(theta_r - traj.theta + np.pi, 2.0 * np.pi) - np.pi
        errors = (c * dx + s * dy, -s * dx + c * dy, e3)
        self._errors = (traj, errors)
        return errors

    def position_errors(self, traj: Any) -> np.ndarray:
        """|p(t) - p_r(t)| [m]: distance from the reference position at the same time."""
        e1, e2, _ = self.reference_errors(traj)
        return np.hypot(e1, e2)
