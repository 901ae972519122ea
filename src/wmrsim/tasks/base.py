"""The task interface: what a scenario asks of the robot, what the controller observes, which metrics apply."""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from wmrsim.kinematics import Pose
from wmrsim.overlays import Arrow, Polyline, Shape
from wmrsim.registry import Registry

TASKS: Registry[type["Task"]] = Registry("task")


def parse_pose(value: Any) -> Pose:
    """A pose from YAML: ``[x, y, theta]`` or ``{x: .., y: .., theta: ..}`` (m, m, rad)."""
    if isinstance(value, Pose):
        return value
    if isinstance(value, dict):
        unknown = set(value) - {"x", "y", "theta"}
        if unknown:
            raise ValueError(f"a pose has keys x, y, theta; got unknown {sorted(map(str, unknown))}")
        value = [value.get("x", 0.0), value.get("y", 0.0), value.get("theta", 0.0)]
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ValueError(f"expected a pose [x, y, theta] (m, m, rad), got {value!r}")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise ValueError(f"expected three numbers [x, y, theta], got {value!r}")
    return Pose(float(value[0]), float(value[1]), float(value[2]))


class TaskParams(BaseModel):
    """Base of every task's typed parameters (frozen, unknown keys refused)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
    transient: float = Field(
        0.5, ge=0, description="time [s] excluded from tracking-error and slip metrics"
    )

    def problems(self) -> list[tuple[str, str]]:
        """(key path below ``task``, message) for each thing the parameters cannot be together, found
        after each one validated (e.g. a goalkeeper shot whose ball starts inside the goal). The
        scenario loader reports them with the file, beside any other problem; none by default."""
        return []


class Task(ABC):
    """A task: markers for the world, the goal/reference a controller sees, the metrics that apply."""

    Params: ClassVar[type[TaskParams]] = TaskParams
    description: ClassVar[str] = ""
    #: names of the metrics (metrics.py) that this task reports
    metrics: ClassVar[tuple[str, ...]] = ()
    #: free bodies the task adds to the world (a ball): physics moves them on the kinematic plant too
    free_bodies: ClassVar[tuple[str, ...]] = ()
    #: what one case is called where cases have names of their own (the goalkeeper's "shot"), else None
    case_noun: ClassVar[str | None] = None

    def __init__(self, params: TaskParams) -> None:
        self.params = params
        #: the scenario's command limits, set by the runner (tasks that score reachability read them)
        self.limits: Any = None

    # ----- cases and the world (tasks with objects of their own: the goalkeeper's ball) -----------
    @classmethod
    def case_count(cls, params: TaskParams) -> int | None:
        """How many cases the task defines itself (one per shot), or None: one per start pose.

        When not None, the scenario's ``start`` is one pose (used for every case) or that many.
        """
        return None

    def for_case(self, index: int) -> "Task":
        """The task of case ``index`` (tasks with their own cases pick theirs; default: itself)."""
        return self

    @property
    def case_label(self) -> str:
        """The name of this case (tasks with a ``case_noun``: the run table's label column)."""
        return ""

    def initialize(self, model: Any, data: Any) -> None:
        """Set the initial state of the task's own bodies (called once, at build time, before mj_forward)."""

    #: the scenario key of a case's free-body start (``{case}``: the case index), for messages that
    #: blame it; None where the free bodies start where the task's MJCF puts them
    free_body_start_key: ClassVar[str | None] = None

    def free_body_starts(self) -> dict[str, tuple[float, float]]:
        """Where this case's free bodies start, (x, y) [m] by body name (checked against the robot's
        start before any case runs); empty: where the task's MJCF puts them."""
        return {}

    #: whether ``observe`` reads the robot's own bodies or joints from the world (views kept by
    #: ``bind``); the kinematic twin then keeps them up to date, else it integrates the pose alone.
    #: None: whenever the task overrides ``bind``. A task's free bodies (a ball) always stay physical.
    reads_robot_state: bool | None = None

    def bind(self, world: Any) -> None:
        """Keep read-only views of named bodies (``world.body(name)``, a ``wmrsim.world.WorldView``).

        Called once per case after the world is compiled; ``observe`` may then read them.
        """

    def extra_columns(self, traj: Any) -> dict[str, np.ndarray]:
        """Task columns to add to a finished trajectory (e.g. the ball's path from ``traj.qpos``)."""
        return {}

    def replay(self, traj: Any) -> None:
        """For the kinematic twin of the MuJoCo run ``traj`` (finished, with its extra columns): a task
        with free bodies (a ball) may show the twin's controller those bodies as they moved in that
        run, so that they need no physics of their own (``free_bodies`` then empty). Nothing here."""

    @property
    def goal(self) -> Pose | None:
        """The goal pose, for tasks that have one."""
        return None

    @abstractmethod
    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        """Task fields of the Observation at time t [s] (``goal``, ``reference``).

        ``pose`` is the robot's pose estimate, for relative measurements (the wall task's distance
        to the wall, a path's closest point).
        """

    def decorate(self, arena: Any) -> None:
        """Add the task's markers and objects to the arena (a ``mujoco.MjSpec``: ``worldbody.add_body`` /
        ``add_geom``) before the world is compiled."""

    def overlays(self, t: float) -> list[Shape]:
        """Floor shapes to draw over the run at time t [s] (video and XY plot; ``wmrsim.overlays``).

        The default is the goal pose as an arrow, for tasks that have a goal. Tracking tasks add
        their reference (a ``Polyline``, and an ``Arrow`` at the reference pose of time t); the
        goalkeeper adds its ``Arc``. Plots draw ``overlays(0.0)``.
        """
        return [Arrow(self.goal)] if self.goal is not None else []

    def run_overlays(self, traj: Any, i: int | None) -> list[Shape]:
        """Shapes from the recorded run up to sample i (None: all of it), e.g. the ball's path."""
        return []

    def outcome(self, metrics: dict[str, Any]) -> str | None:
        """A word for a case's outcome in captions (the goalkeeper: SAVED or GOAL), or None."""
        return None

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        """Signed distance [m] of P from the task's path at every sample (path and tracking tasks)."""
        raise NotImplementedError(f"task {type(self).__name__} has no path")

    def position_errors(self, traj: Any) -> np.ndarray:
        """Distance [m] from P to where the task wants it at every sample: the goal position for pose
        tasks (tracking tasks: the reference position at the same time)."""
        if self.goal is None:
            raise NotImplementedError(f"task {type(self).__name__} has no goal")
        return np.hypot(traj.x - self.goal.x, traj.y - self.goal.y)

    def reference_errors(self, traj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose error (e1, e2, e3) [m, m, rad] against a time-parametrized reference (tracking tasks)."""
        raise NotImplementedError(f"task {type(self).__name__} has no time-parametrized reference")

    def path_arc_lengths(self, traj: Any) -> np.ndarray:
        """Arc length s [m] along the task's path of the point closest to P at every sample, unwrapped
        on closed paths so that it grows by the distance travelled along the path (path-like tasks)."""
        raise NotImplementedError(f"task {type(self).__name__} has no path to progress along")


#: metrics every task reports (metrics.py names)
COMMON_METRICS = (
    "rms_v_tracking_error",
    "rms_omega_tracking_error",
    "kinematic_deviation",
    "max_lateral_slip",
    "effort",
    "peak_torque",
    "energy",
    "path_length",
    "saturation_fraction",
)


class PathTaskParams(TaskParams):
    """Parameters shared by the tasks whose score is the distance from a path."""

    track_tolerance: float = Field(0.02, gt=0, description="band [m] on |cross-track error| for time_to_track")


#: metrics of the tasks that follow a path or a trajectory
PATH_METRICS = ("rms_cross_track_error", "max_cross_track_error", "time_to_track", *COMMON_METRICS)


#: most points of a drawn path (:attr:`PathTask.drawn_path`): 5 cm apart up to a 100 m path
MAX_DRAWN_POINTS = 2001


class PathTask(Task):
    """A task along a geometric path ``self.path`` (set by the subclass): draws it as a marker in the
    world and as a polyline overlay, and measures the cross-track error from it.

    An unbounded line is drawn over :meth:`unbounded_s_range`.
    """

    #: label of the path's overlay (legend of the XY plot)
    path_label: ClassVar[str] = "path"
    path: Any  # wmrsim.references.Path

    def unbounded_s_range(self) -> tuple[float, float]:
        """Arc-length range [m] drawn when the path is unbounded: s = -2 m to 12 m."""
        return (-2.0, 12.0)

    @functools.cached_property
    def drawn_path(self) -> np.ndarray:
        """(n, 2) points of the path for markers and plots, 5 cm apart, and at most
        :data:`MAX_DRAWN_POINTS` of them: a path longer than 100 m is drawn coarser. (Each point is
        a marker capsule in the compiled world, which the preflight builds: unbounded, a circle of
        radius 1e9 m would need 1e11 of them.)"""
        s_range = None if math.isfinite(self.path.length) else self.unbounded_s_range()
        lo, hi = s_range if s_range is not None else (0.0, self.path.length)
        # n = ceil(span / spacing) + 1 points: MAX_DRAWN_POINTS - 2 spans leave room for the round-off
        return self.path.polyline(spacing=max(0.05, (hi - lo) / (MAX_DRAWN_POINTS - 2)), s_range=s_range)

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import add_path_marker

        add_path_marker(arena, self.drawn_path)

    def overlays(self, t: float) -> list[Shape]:
        return [Polyline(self.drawn_path, label=self.path_label)]

    def cross_track_errors(self, traj: Any) -> np.ndarray:
        return self.path.signed_distances(traj.x, traj.y)[0]

    def path_arc_lengths(self, traj: Any) -> np.ndarray:
        s = self.path.signed_distances(traj.x, traj.y)[1]
        return np.unwrap(s, period=self.path.length) if self.path.closed else s
