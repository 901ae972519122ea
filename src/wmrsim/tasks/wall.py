"""Wall following: drive along a real wall at a set distance (a PD law on the lateral error).

The wall is a box geom in the world (it collides: a robot that hits it is stopped by contact).
The controller does not see the wall's pose: it observes the relative measurement a range sensor
pair would give, the distance from P to the wall face and the heading relative to the wall.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Any, NamedTuple

import numpy as np
from pydantic import Field, field_validator

from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.overlays import Polyline, Shape
from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams

WALL_RGBA = (0.45, 0.4, 0.35, 1.0)


class WallSide(str, Enum):
    """The side of the robot the wall is on, while it drives along the wall's direction."""

    left = "left"
    right = "right"


class WallReading(NamedTuple):
    """What the wall task puts in ``Observation.reference``.

    distance [m]: from P to the wall face (positive on the robot's side of the face);
    angle [rad]: heading minus the wall direction, wrapped (counter-clockwise positive);
    side: the side of the robot the wall is on; desired_distance [m]: the set distance.
    """

    distance: float
    angle: float
    side: WallSide
    desired_distance: float


class WallTaskParams(TaskParams):
    origin: tuple[float, float] = Field((0.0, 0.0), description="a point [x, y] (m) of the wall face")
    direction: float = Field(0.0, description="direction [rad] along the wall face, the way the robot drives")
    length: float = Field(8.0, gt=0, description="wall length [m], starting at origin")
    thickness: float = Field(0.05, gt=0, description="wall thickness [m], behind the face")
    height: float = Field(0.3, gt=0, description="wall height [m]")
    side: WallSide = Field(WallSide.right, description="side of the robot the wall is on (default: right)")
    desired_distance: float = Field(0.5, gt=0, description="set distance r [m] from P to the wall face")

    @field_validator("origin", mode="before")
    @classmethod
    def _point(cls, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ValueError(f"expected a point [x, y] (m), got {value!r}")
        return value


@TASKS.register("wall")
class WallTask(Task):
    """Follow a wall at a set distance; cross-track error = distance - desired distance.

    Like path following it has no timing: ``mean_path_speed`` (the speed along the wall's direction)
    scores the progress, so a robot that stops at the set distance fails.
    """

    Params = WallTaskParams
    description = "follow a wall (a box geom) at a set distance, from a relative measurement"
    metrics = ("rms_cross_track_error", "max_cross_track_error", "mean_path_speed", *COMMON_METRICS)

    def __init__(self, params: WallTaskParams) -> None:
        super().__init__(params)
        h = params.direction
        self._along = np.array([math.cos(h), math.sin(h)])
        # normal of the face pointing to the robot's side: left of the direction for a wall on the right
        sign = 1.0 if params.side is WallSide.right else -1.0
        self._normal = sign * np.array([-math.sin(h), math.cos(h)])
        self._origin = np.asarray(params.origin, dtype=float)

    def distances(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance [m] from points (x, y) to the wall face line, positive on the robot's side."""
        return (np.asarray(x) - self._origin[0]) * self._normal[0] + (np.asarray(y) - self._origin[1]) * self._normal[1]

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        p = self.params
        reading = WallReading(
            distance=float(self.distances(pose.x, pose.y)),
            angle=wrap_angle(pose.theta - p.direction),
            side=p.side,
            desired_distance=p.desired_distance,
        )
        return {"reference": reading}

    def overlays(self, t: float) -> list[Shape]:
        """The wall face, for plots and videos."""
        face = np.array([self._origin, self._origin + self.params.length * self._along])
        return [Polyline(face, label="wall face", rgba=WALL_RGBA)]

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        return self.distances(traj.x, traj.y) - self.params.desired_distance

    def path_arc_lengths(self, traj: Any) -> np.ndarray:
        """Distance [m] travelled along the wall's direction from its origin, at every sample."""
        dx, dy = np.asarray(traj.x) - self._origin[0], np.asarray(traj.y) - self._origin[1]
        return dx * self._along[0] + dy * self._along[1]

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import BOX

        p = self.params
        centre = self._origin + 0.5 * p.length * self._along - 0.5 * p.thickness * self._normal
        arena.worldbody.add_geom(
            name="wall", type=BOX, size=[0.5 * p.length, 0.5 * p.thickness, 0.5 * p.height],
            pos=[centre[0], centre[1], 0.5 * p.height],
            quat=[math.cos(p.direction / 2.0), 0.0, 0.0, math.sin(p.direction / 2.0)],
            rgba=[0.55, 0.5, 0.45, 1.0],
        )
