"""Observations: a controller's :class:`~wmrsim.controllers.Observation`, flattened to named arrays.

Each key holds one float64 vector whose components, units and bounds are listed by
:func:`layout` (docs/env.md prints the same table). The keys, in order:

- ``time`` [s]: the control instant t.
- ``pose`` (x [m], y [m], theta [rad]): the pose estimate, for tasks that observe it; the wall and
  goalkeeper tasks observe relative measurements only, so their observation has no ``pose``.
- ``twist`` (v [m/s], omega [rad/s]): the velocity estimate.
- ``goal`` (x, y, theta) for pose tasks, or ``reference`` for the others: the task's sample
  (a tracking reference, a path's closest point, a wall or goalkeeper reading).
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
from dm_env import specs

from wmrsim.controllers import Observation
from wmrsim.kinematics import Pose
from wmrsim.limits import CommandLimits
from wmrsim.plants import RUNAWAY_FACTOR
from wmrsim.references import PathSample, ReferenceSample
from wmrsim.tasks.goalkeeper import GoalkeeperReading
from wmrsim.tasks.wall import WallReading, WallSide

INF = math.inf
PI = math.pi


@dataclass(frozen=True)
class Component:
    """One component of an observation vector: its name, unit and bounds (inclusive)."""

    name: str
    unit: str
    low: float = -INF
    high: float = INF
    description: str = ""


def _pose(what: str) -> list[Component]:
    return [Component("x", "m", description=f"{what} x"), Component("y", "m", description=f"{what} y"),
            Component("theta", "rad", description=f"{what} heading (not wrapped)")]


#: the components of each known ``reference`` type, in order (value readers beside them)
_REFERENCES: dict[type, tuple[list[Component], Any]] = {
    ReferenceSample: (
        [*_pose("reference position and"),
         Component("v", "m/s", description="reference speed v_r"),
         Component("omega", "rad/s", description="reference yaw rate omega_r"),
         Component("dv", "m/s^2", description="dv_r/dt"),
         Component("domega", "rad/s^2", description="domega_r/dt")],
        lambda r: (r.x, r.y, r.theta, r.v, r.omega, r.dv, r.domega),
    ),
    PathSample: (
        [Component("s", "m", description="arc length of the closest point D"),
         Component("x", "m", description="D x"), Component("y", "m", description="D y"),
         Component("heading", "rad", description="path heading at D"),
         Component("curvature", "1/m", description="path curvature at D (+ left)"),
         Component("b", "m", description="signed distance of P from the path (+ left)"),
         Component("heading_error", "rad", -PI, PI, "wrap(theta - heading)")],
        lambda r: (r.s, r.x, r.y, r.heading, r.curvature, r.b, r.heading_error),
    ),
    WallReading: (
        [Component("distance", "m", description="from P to the wall face (+ on the robot's side)"),
         Component("angle", "rad", -PI, PI, "heading minus the wall direction, wrapped"),
         Component("desired_distance", "m", 0.0, INF, "the set distance"),
         Component("side", "-", -1.0, 1.0, "+1: wall on the right, -1: on the left")],
        lambda r: (r.distance, r.angle, r.desired_distance, 1.0 if r.side is WallSide.right else -1.0),
    ),
    GoalkeeperReading: (
        [Component("r", "m", 0.0, INF, "range to the goal centre"),
         Component("alpha", "rad", -PI, PI, "angle from the ray goal -> robot to the heading"),
         Component("ball_seen", "-", 0.0, 1.0, "1 when the camera sees the ball, else 0"),
         Component("ball_bearing", "rad", -PI, PI, "ball bearing in the robot frame (0 when not seen)"),
         Component("ball_range", "m", 0.0, INF, "ball range (0 when not seen)"),
         Component("arc_radius", "m", 0.0, INF, "the task's arc radius d")],
        lambda r: (r.r, r.alpha, float(r.ball_bearing is not None and r.ball_range is not None),
                   r.ball_bearing if r.ball_range is not None and r.ball_bearing is not None else 0.0,
                   r.ball_range if r.ball_range is not None and r.ball_bearing is not None else 0.0,
                   r.arc_radius),
    ),
}
#: references that are relative measurements: their tasks' observations leave the pose out
RELATIVE = (WallReading, GoalkeeperReading)


def _generic(reference: Any) -> tuple[list[Component], Any]:
    """Components of a third-party task's reference: the numeric fields of a dataclass or NamedTuple."""
    if dataclasses.is_dataclass(reference):
        names = [f.name for f in dataclasses.fields(reference)]
    elif isinstance(reference, tuple) and hasattr(reference, "_fields"):
        names = list(reference._fields)
    else:
        raise TypeError(f"cannot flatten a task reference of type {type(reference).__name__}: expected a "
                        "dataclass or NamedTuple of numbers")
    names = [n for n in names if isinstance(getattr(reference, n), (int, float)) and not isinstance(getattr(reference, n), bool)]
    return [Component(n, "") for n in names], lambda r: tuple(float(getattr(r, n)) for n in names)


class Flattener:
    """Turns a task's Observations into the env's ordered dict of float64 arrays, with its specs.

    Built from the first observation of a case (the types of its goal and reference fix the layout).
    """

    def __init__(self, first: Observation, *, duration: float, limits: CommandLimits) -> None:
        reference = first.reference
        self.keys: OrderedDict[str, list[Component]] = OrderedDict()
        self.keys["time"] = [Component("t", "s", 0.0, duration, "time of the control instant (the last: t = duration)")]
        self._with_pose = not isinstance(reference, RELATIVE)
        if self._with_pose:
            self.keys["pose"] = [Component("x", "m", description="P x"), Component("y", "m", description="P y"),
                                 Component("theta", "rad", -PI, PI, "heading, wrapped")]
        vmax, wmax = RUNAWAY_FACTOR * limits.v_max, RUNAWAY_FACTOR * limits.omega_max
        self.keys["twist"] = [Component("v", "m/s", -vmax, vmax, "forward speed of P (a faster state diverges)"),
                              Component("omega", "rad/s", -wmax, wmax, "yaw rate (a faster state diverges)")]
        self._goal = first.goal is not None
        if self._goal:
            self.keys["goal"] = _pose("goal")
        self._read = None
        if reference is not None:
            components, self._read = _REFERENCES.get(type(reference)) or _generic(reference)
            self.keys["reference"] = components

    def __call__(self, obs: Observation) -> OrderedDict[str, np.ndarray]:
        out: OrderedDict[str, np.ndarray] = OrderedDict()
        out["time"] = np.array([obs.t])
        if self._with_pose:
            out["pose"] = np.array(obs.pose, dtype=float)
        out["twist"] = np.array(obs.twist, dtype=float)
        if self._goal:
            goal: Pose = obs.goal
            out["goal"] = np.array(goal, dtype=float)
        if self._read is not None:
            out["reference"] = np.array(self._read(obs.reference), dtype=float)
        return out

    def specs(self) -> OrderedDict[str, specs.Array]:
        """dm_env specs: a BoundedArray where any component is bounded, else an Array."""
        out: OrderedDict[str, specs.Array] = OrderedDict()
        for key, components in self.keys.items():
            low = np.array([c.low for c in components])
            high = np.array([c.high for c in components])
            if np.all(np.isinf(low)) and np.all(np.isinf(high)):
                out[key] = specs.Array((len(components),), np.float64, name=key)
            else:
                out[key] = specs.BoundedArray((len(components),), np.float64, low, high, name=key)
        return out
