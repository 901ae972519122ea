"""Path following: stay on a geometric path at a speed of the controller's choosing (seed 003 eqs. 42-45).

At each control step the task projects P orthogonally onto the path (the point D of seed 003) and
puts a :class:`wmrsim.references.PathSample` in ``Observation.reference``: the signed distance b
(+ when P is left of the path), the heading error e_theta = theta - path heading, the curvature
mu(s) at D and s.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from pydantic import Field, field_validator

from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.overlays import Polyline, Shape
from wmrsim.references import PATHS, PathSample, PathSpec, parse_spec
from wmrsim.tasks.base import PATH_METRICS, TASKS, PathTaskParams, Task


class PathFollowingTaskParams(PathTaskParams):
    path: PathSpec = Field(description="geometric path {type: line|circle|polyline, ...} (wmrsim.references)")

    @field_validator("path", mode="before")
    @classmethod
    def _path(cls, value: Any) -> PathSpec:
        return parse_spec(PATHS, value)


@TASKS.register("path_following")
class PathFollowingTask(Task):
    """Converge to and stay on a geometric path: b -> 0 and e_theta -> 0 (seed 003 Fig. 2)."""

    Params = PathFollowingTaskParams
    description = "follow a geometric path (line, circle, polyline with arcs); observes b, e_theta, mu"
    metrics = PATH_METRICS

    def __init__(self, params: PathFollowingTaskParams) -> None:
        super().__init__(params)
        self.path = params.path.build_path()

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        point, b = self.path.project(pose.x, pose.y)
        sample = PathSample(point.s, point.x, point.y, point.heading, point.curvature, b,
                            wrap_angle(pose.theta - point.heading))
        return {"reference": sample}

    @functools.cached_property
    def drawn_path(self) -> np.ndarray:
        """(n, 2) points of the path for markers and plots; an unbounded line from s = -2 m to 12 m."""
        s_range = None if math.isfinite(self.path.length) else (-2.0, 12.0)
        return self.path.polyline(spacing=0.05, s_range=s_range)

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import add_path_marker

        add_path_marker(arena, self.drawn_path)

    def overlays(self, t: float) -> list[Shape]:
        return [Polyline(self.drawn_path, label="path")]

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        return self.path.signed_distances(traj.x, traj.y)[0]
