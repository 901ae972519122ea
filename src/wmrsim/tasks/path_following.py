"""Path following: stay on a geometric path at a speed of the controller's choosing (Samson 1995; Canudas de Wit et al. 1993).

At each control step the task projects P orthogonally onto the path (the point D of Canudas de Wit et al. 1993) and
puts a :class:`wmrsim.references.PathSample` in ``Observation.reference``: the signed distance b
(+ when P is left of the path), the heading error e_theta = theta - path heading, the curvature
mu(s) at D and s.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, field_validator

from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.references import PATHS, PathSample, PathSpec, parse_spec
from wmrsim.tasks.base import PATH_METRICS, TASKS, PathTask, PathTaskParams


class PathFollowingTaskParams(PathTaskParams):
    path: PathSpec = Field(description="geometric path {type: line|circle|polyline, ...} (wmrsim.references)")

    @field_validator("path", mode="before")
    @classmethod
    def _path(cls, value: Any) -> PathSpec:
        return parse_spec(PATHS, value)


@TASKS.register("path_following")
class PathFollowingTask(PathTask):
    """Converge to and stay on a geometric path: b -> 0 and e_theta -> 0 (Siciliano et al. 2009, ch. 11).

    The path has no timing, so the distance from it alone would pass a robot that stops on it:
    ``mean_path_speed`` (higher is better) scores the progress along it.
    """

    Params = PathFollowingTaskParams
    description = "follow a geometric path (line, circle, polyline with arcs); observes b, e_theta, mu"
    metrics = (*PATH_METRICS, "mean_path_speed")

    def __init__(self, params: PathFollowingTaskParams) -> None:
        super().__init__(params)
        self.path = params.path.build_path()

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        point, b = self.path.project(pose.x, pose.y)
        sample = PathSample(point.s, point.x, point.y, point.heading, point.curvature, b,
                            wrap_angle(pose.theta - point.heading))
        return {"reference": sample}
