"""Trajectory tracking: follow a time-parametrized reference unicycle (seed 003 eq. 27, seed 004).

The controller observes the reference sample q_r(t), v_r(t) and its derivatives
(:class:`wmrsim.references.ReferenceSample`) in ``Observation.reference``. The cross-track error
is the signed distance of P from the reference's geometric trace (+ left of it).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from pydantic import Field, field_validator

from wmrsim.kinematics import Pose
from wmrsim.overlays import REFERENCE_RGBA, Arrow, Polyline, Shape
from wmrsim.references import TRAJECTORIES, TrajectorySpec, parse_spec
from wmrsim.tasks.base import PATH_METRICS, TASKS, PathTaskParams, Task


class TrackingTaskParams(PathTaskParams):
    reference: TrajectorySpec = Field(
        description="reference trajectory {type: line|circle|polyline|figure_eight, ...} (wmrsim.references)"
    )

    @field_validator("reference", mode="before")
    @classmethod
    def _reference(cls, value: Any) -> TrajectorySpec:
        return parse_spec(TRAJECTORIES, value)


@TASKS.register("tracking")
class TrackingTask(Task):
    """Track a reference trajectory q_r(t) (seed 003 eq. 27): the pose error (eq. 28) should vanish."""

    Params = TrackingTaskParams
    description = "track a time-parametrized reference (line, circle, polyline, figure eight)"
    metrics = PATH_METRICS

    def __init__(self, params: TrackingTaskParams) -> None:
        super().__init__(params)
        self.trajectory = params.reference.build()
        self.path = self.trajectory.trace()

    @functools.cached_property
    def drawn_path(self) -> np.ndarray:
        """(n, 2) points of the trace for markers and plots; an unbounded line from 2 m behind the
        reference's start to 10 m ahead of it."""
        if math.isfinite(self.path.length):
            return self.path.polyline(spacing=0.05)
        start = self.trajectory.sample(0.0)
        s0 = self.path.project(start.x, start.y)[0].s
        return self.path.polyline(spacing=0.05, s_range=(s0 - 2.0, s0 + 10.0))

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        return {"reference": self.trajectory.sample(t)}

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import add_path_marker

        add_path_marker(arena, self.drawn_path)

    def overlays(self, t: float) -> list[Shape]:
        """The trace, and an arrow at the reference pose of time t."""
        return [Polyline(self.drawn_path), Arrow(self.trajectory.sample(t).pose, length=0.25, label="reference pose",
                                                   rgba=REFERENCE_RGBA)]

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        return self.path.signed_distances(traj.x, traj.y)[0]
