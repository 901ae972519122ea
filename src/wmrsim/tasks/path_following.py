"""Path following: stay on a geometric path at a speed of the controller's choosing (Samson 1995; Canudas de Wit et al. 1993).

At each control step the task projects P orthogonally onto the path (the point D of Canudas de Wit et al. 1993) and
puts a :class:`wmrsim.references.PathSample` in ``Observation.reference``: the signed distance b
(+ when P is left of the path), the heading error e_theta = theta - path heading, the curvature
mu(s) at D and s.

Progress is tracked, not re-found: the first projection is global, and each later one searches only
within ``progress_window`` (0.5 m) of the arc length s of the one before, one control period earlier.
That is far more than a robot at its speed limit covers in a control period (2 cm at 2 m/s and 10 ms)
and far less than separates two branches of a bundled path (the figure eight's crossing, the lap's
parallel sides), so s never jumps to another leg or branch.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from pydantic import Field, field_validator

from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.references import PATHS, PathSample, PathSpec, parse_spec
from wmrsim.tasks.base import PATH_METRICS, TASKS, PathTask, PathTaskParams


class PathFollowingTaskParams(PathTaskParams):
    path: PathSpec = Field(description="geometric path {type: line|circle|polyline|figure_eight, ...} "
                                       "(wmrsim.references)")
    progress_window: float = Field(
        0.5, gt=0, description="how far [m] the arc length s of P's closest point may move between two "
                               "projections (one control period; every 0.1 s when scoring a run)")

    @field_validator("path", mode="before")
    @classmethod
    def _path(cls, value: Any) -> PathSpec:
        return parse_spec(PATHS, value)


@TASKS.register("path_following")
class PathFollowingTask(PathTask):
    """Converge to and stay on a geometric path: b -> 0 and e_theta -> 0 (Siciliano et al. 2009, ch. 11).

    The path has no timing, so the distance from it alone would pass a robot that stops on it: the
    progress along it is scored too, as ``path_progress`` [m], ``path_completion`` (laps on a loop,
    the fraction of an open path), ``lap_time`` and ``mean_path_speed`` (all from the tracked arc
    length; on an open path none counts beyond its ends).
    """

    Params = PathFollowingTaskParams
    description = "follow a geometric path (line, circle, polyline with arcs, figure eight); observes b, e_theta, mu"
    metrics = (*PATH_METRICS, "mean_path_speed", "path_progress", "path_completion", "lap_time")

    #: [s] how often a recorded run is projected in turn onto the path (the tracking rule's period)
    TRACK_PERIOD: ClassVar[float] = 0.1
    _tracked: tuple[Any, tuple[np.ndarray, np.ndarray]] | None = None

    def __init__(self, params: PathFollowingTaskParams) -> None:
        super().__init__(params)
        self.path = params.path.build_path()
        self._s: float | None = None  # the arc length of the last projection (None: none yet)

    def tracked(self, traj: Any) -> tuple[np.ndarray, np.ndarray]:
        """(b, s) of P at every sample, s kept continuous (``Path.track``: within ``progress_window`` of
        the arc length 0.1 s before, unwrapped on a loop), so a crossing (the figure eight) or a
        nearby leg never moves s. Cached for the last trajectory asked about."""
        if self._tracked is not None and self._tracked[0] is traj:
            return self._tracked[1]
        dt = float(traj.t[1] - traj.t[0]) if len(traj.t) > 1 else self.TRACK_PERIOD
        stride = max(1, round(self.TRACK_PERIOD / dt)) if dt > 0 else 1
        result = self.path.track(traj.x, traj.y, self.params.progress_window, stride=stride)
        self._tracked = (traj, result)
        return result

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        """b [m] of the tracked projection (:meth:`tracked`), the one the controller saw."""
        return self.tracked(traj)[0]

    def path_arc_lengths(self, traj: Any) -> np.ndarray:
        """The tracked arc length s [m] of P's closest point, unwrapped on a loop (a lap adds the path's
        length); on an open path held to [0, length], so progress on the straight extensions beyond
        its ends does not count."""
        s = self.tracked(traj)[1]
        length = self.path.length
        return s if self.path.closed or not math.isfinite(length) else np.clip(s, 0.0, length)

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        if self._s is None:
            point, b = self.path.project(pose.x, pose.y)
        else:
            point, b = self.path.project_near(pose.x, pose.y, self._s, self.params.progress_window)
        self._s = point.s
        sample = PathSample(point.s, point.x, point.y, point.heading, point.curvature, b,
                            wrap_angle(pose.theta - point.heading))
        return {"reference": sample}
