"""Floor shapes a task asks to be drawn over a run: its goal, its reference, the goalkeeper's arc.

Pure data in the world frame (x, y on the floor, metres, radians); no GL and no matplotlib here.
``render.py`` turns them into MuJoCo scene geoms for the video and ``plots.py`` draws the same
shapes on the XY plot, so the video and the plot show one picture. A task returns them from
``Task.overlays(t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wmrsim.kinematics import Pose

RGBA = tuple[float, float, float, float]

GOAL_RGBA: RGBA = (0.1, 0.65, 0.2, 1.0)
REFERENCE_RGBA: RGBA = (0.85, 0.45, 0.0, 1.0)
ARC_RGBA: RGBA = (0.55, 0.2, 0.75, 1.0)


@dataclass(frozen=True)
class Polyline:
    """An open path through ``points`` ((n, 2) array of x, y [m]), e.g. a reference path."""

    points: np.ndarray
    label: str = "reference"
    rgba: RGBA = REFERENCE_RGBA

    def xy(self) -> np.ndarray:
        return np.asarray(self.points, dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class Arc:
    """A circular arc: centre (x, y) [m], radius [m], from angle ``start`` to ``end`` [rad] (CCW).

    The goalkeeper law (Indiveri 2002, RoboCamp notes) keeps the robot on such an arc of radius d around the goal.
    """

    center: tuple[float, float]
    radius: float
    start: float = -math.pi
    end: float = math.pi
    label: str = "arc"
    rgba: RGBA = ARC_RGBA

    def xy(self, *, segment_length: float = 0.02, max_points: int = 400) -> np.ndarray:
        """Points along the arc, about ``segment_length`` [m] apart (at least 8, at most max_points)."""
        sweep = self.end - self.start
        n = int(min(max_points, max(8, math.ceil(abs(sweep) * self.radius / segment_length)))) + 1
        angles = np.linspace(self.start, self.end, n)
        return np.column_stack([self.center[0] + self.radius * np.cos(angles),
                                self.center[1] + self.radius * np.sin(angles)])


@dataclass(frozen=True)
class Arrow:
    """An arrow of ``length`` [m] standing at a pose and pointing along its heading (a goal pose)."""

    pose: Pose
    length: float = 0.3
    label: str = "goal"
    rgba: RGBA = GOAL_RGBA

    def tip(self) -> tuple[float, float]:
        x, y, theta = self.pose
        return (x + self.length * math.cos(theta), y + self.length * math.sin(theta))


Shape = Polyline | Arc | Arrow
