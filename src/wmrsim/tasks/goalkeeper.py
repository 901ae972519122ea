"""The goalkeeper (Indiveri 2002, RoboCamp notes, "Example: goal keeper motion control").

A robot keeps to an arc of radius d centred on its own goal's centre and stops in front of the
ball. The world has a goal (posts, crossbar and net as collision geoms), field lines and, for
``goalkeeper_shots``, a real ball (``wmrsim.field``): each shot is one case, and after the kick
the ball is MuJoCo physics only. The controller sees only an omnidirectional camera's
measurements (:class:`GoalkeeperReading`), never the robot's global pose.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wmrsim.field import (BallSpec, FieldSpec, GoalFrame, GoalSpec, add_ball, add_field_lines, add_goal,
                          ball_start_problem)
from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.overlays import Arc, Polyline, Shape
from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams

GRAVITY = 9.81
#: k = I / (m R^2) of a thin spherical shell (MuJoCo's ``shellinertia``)
SHELL_K = 2.0 / 3.0
BALL_PATH_RGBA = (1.0, 0.55, 0.05, 1.0)
GOAL_LINE_RGBA = (0.3, 0.3, 0.3, 1.0)


#: [s] how long reachable() follows a ball that never stops (no rolling friction)
HORIZON = 60.0


class GoalkeeperReading(NamedTuple):
    """What the goalkeeper tasks put in ``Observation.reference``: camera measurements only.

    r [m], alpha [rad]: range to the goal centre and the angle from the ray goal -> robot to the
    robot's heading (Indiveri 2002; the goal's bearing in the robot frame is pi - alpha).
    ball_bearing [rad], ball_range [m]: the ball in the robot frame (None: no ball, or not seen).
    arc_radius [m]: the task's d.
    """

    r: float
    alpha: float
    ball_bearing: float | None
    ball_range: float | None
    arc_radius: float

    def ball_angle_at_goal(self) -> float | None:
        """delta [rad]: the angle at the goal centre from the ray to the robot to the ray to the ball.

        From the goal at (r, pi - alpha) and the ball at (ball_range, ball_bearing), both in the
        robot frame; None without a ball range.
        """
        if self.ball_bearing is None or self.ball_range is None:
            return None
        beta_goal = math.pi - self.alpha
        gx, gy = self.r * math.cos(beta_goal), self.r * math.sin(beta_goal)
        bx, by = self.ball_range * math.cos(self.ball_bearing), self.ball_range * math.sin(self.ball_bearing)
        return wrap_angle(math.atan2(by - gy, bx - gx) - math.atan2(-gy, -gx))


def reading_from_poses(pose: Pose, goal_center: np.ndarray, ball: np.ndarray | None, arc_radius: float) -> GoalkeeperReading:
    """The exact camera reading of a robot at ``pose`` (world frame), goal centre and ball [x, y] (m)."""
    dx, dy = pose.x - goal_center[0], pose.y - goal_center[1]
    r = math.hypot(dx, dy)
    alpha = wrap_angle(pose.theta - math.atan2(dy, dx))
    bearing = rng = None
    if ball is not None:
        bx, by = ball[0] - pose.x, ball[1] - pose.y
        rng = math.hypot(bx, by)
        bearing = wrap_angle(math.atan2(by, bx) - pose.theta)
    return GoalkeeperReading(r, alpha, bearing, rng, arc_radius)


class SensorNoise(BaseModel):
    """Optional camera noise: Gaussian on ranges and bearings, and ball dropouts, from one seeded generator."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    range_std: float = Field(0.0, ge=0, description="standard deviation [m] added to both ranges")
    bearing_std: float = Field(0.0, ge=0, description="standard deviation [rad] added to alpha and the ball bearing")
    ball_dropout: float = Field(0.0, ge=0, le=1, description="probability [-] that a frame misses the ball")
    seed: int = Field(0, description="seed of the numpy Generator (one per case: seed + case index)")


class GoalkeeperTaskParams(TaskParams):
    transient: float = Field(8.0, ge=0, description="time [s] excluded from the arc metrics")
    arc_radius: float = Field(1.2, gt=0, description="arc radius d [m] around the goal centre")
    arc_tolerance: float = Field(0.02, gt=0, description="band [m] on |r - d| for time_to_arc")
    goal: GoalSpec = Field(GoalSpec(), description="the goal (centre, direction into the field, mouth)")
    field: FieldSpec | None = Field(FieldSpec(), description="field lines (null: none)")
    noise: SensorNoise = Field(SensorNoise(), description="camera noise (none by default)")


@TASKS.register("goalkeeper")
class GoalkeeperTask(Task):
    """Hold the arc of radius d around the goal centre (Indiveri 2002): no ball, arc metrics only."""

    reads_robot_state = False  # it reads the ball, a free body, and the pose it is given

    Params = GoalkeeperTaskParams
    description = "keep to an arc of radius d around the own goal's centre, from range and bearing only"
    metrics = ("radial_error_rms", "final_radial_error", "alpha_error_rms", "time_to_arc", *COMMON_METRICS)

    def __init__(self, params: GoalkeeperTaskParams) -> None:
        super().__init__(params)
        self.frame = GoalFrame.of(params.goal)
        self.case_index = 0
        self._ball_view: Any = None

    # ----- world ----------------------------------------------------------------------------------
    def decorate(self, arena: Any) -> None:
        add_goal(arena, self.params.goal)
        if self.params.field is not None:
            add_field_lines(arena, self.params.goal, self.params.field)

    def bind(self, world: Any) -> None:
        self._rng = np.random.default_rng(self.params.noise.seed + self.case_index)

    # ----- sensing --------------------------------------------------------------------------------
    def ball_position(self) -> np.ndarray | None:
        return None

    def ball_position_at(self, t: float) -> np.ndarray | None:
        """The ball's centre (x, y) [m] the camera sees at time t [s]: the world's now."""
        return self.ball_position()

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        reading = reading_from_poses(pose, self.frame.center, self.ball_position_at(t), self.params.arc_radius)
        noise = self.params.noise
        if noise.range_std or noise.bearing_std or noise.ball_dropout:
            rng = self._rng
            r = max(1e-3, reading.r + rng.normal(0.0, noise.range_std))
            alpha = wrap_angle(reading.alpha + rng.normal(0.0, noise.bearing_std))
            bearing, brange = reading.ball_bearing, reading.ball_range
            if bearing is not None:
                if rng.random() < noise.ball_dropout:
                    bearing = brange = None
                else:
                    bearing = wrap_angle(bearing + rng.normal(0.0, noise.bearing_std))
                    brange = max(1e-3, brange + rng.normal(0.0, noise.range_std))
            reading = GoalkeeperReading(r, alpha, bearing, brange, reading.arc_radius)
        return {"reference": reading}

    # ----- scoring helpers ------------------------------------------------------------------------
    def ranges(self, traj: Any) -> np.ndarray:
        """r [m] at every sample: distance from P to the goal centre."""
        return np.hypot(traj.x - self.frame.center[0], traj.y - self.frame.center[1])

    def alphas(self, traj: Any) -> np.ndarray:
        """alpha [rad] at every sample (heading minus the polar angle of P around the goal centre)."""
        polar = np.arctan2(traj.y - self.frame.center[1], traj.x - self.frame.center[0])
        return np.remainder(traj.theta - polar + np.pi, 2.0 * np.pi) - np.pi

    def overlays(self, t: float) -> list[Shape]:
        """The arc (the half in front of the goal), and the goal line between the posts."""
        g = self.params.goal
        mouth = self.frame.to_world(np.zeros(2), np.array([-g.width / 2.0, g.width / 2.0]))
        return [
            Arc(tuple(self.frame.center), self.params.arc_radius, g.direction - math.pi / 2.0, g.direction + math.pi / 2.0),
            Polyline(mouth, label="goal mouth", rgba=GOAL_LINE_RGBA),
        ]


class Shot(BaseModel):
    """One shot (one case): the ball starts at ``from`` and rolls at ``speed`` towards the goal mouth.

    ``aim``: the lateral offset [m] along the goal line from the goal centre that a kick aims at
    (positive on the goal's left, seen from the goal into the field); or ``to``: a point [x, y] (m)
    the ball already rolls towards, for a ball rolling along any line. ``spin: true`` (default):
    the ball rolls without slipping from the first instant; ``false``: a flat kick with no spin,
    that slides until friction has spun it up (a shell then keeps 3/5 of the speed).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)
    start: tuple[float, float] = Field(alias="from", description="ball start [x, y] (m)")
    speed: float = Field(gt=0, description="ball speed [m/s] at t = 0")
    aim: float | None = Field(None, description="lateral aim [m] along the goal line from its centre")
    to: tuple[float, float] | None = Field(None, description="a point [x, y] (m) the ball rolls towards")
    spin: bool = Field(True, description="rolling without slip at t = 0 (false: a flat kick that slides first)")
    label: str = Field("", description="a name for tables and plots")

    @model_validator(mode="after")
    def _one_target(self) -> "Shot":
        if (self.aim is None) == (self.to is None):
            raise ValueError("a shot needs exactly one of 'aim' (offset along the goal line [m]) or 'to' ([x, y] m)")
        return self


class GoalkeeperShotsParams(GoalkeeperTaskParams):
    transient: float = Field(0.0, ge=0, description="time [s] excluded from the arc metrics")
    ball: BallSpec = Field(BallSpec(), description="the ball and its friction with the floor")
    shots: tuple[Shot, ...] = Field(min_length=1, description="the shots, one case each")
    shot_speed: float | None = Field(None, gt=0, description="if set, every shot's speed [m/s] (for speed sweeps)")
    block_radius: float = Field(
        0.2, gt=0, description="half-extent [m] of the robot that blocks a ball (reachability; diffdrive: 0.2 m)"
    )

    def problems(self) -> list[tuple[str, str]]:
        """Each shot, named by its key (``shots.3.from``), its index and its label, whose ball starts
        inside the goal, on or behind the goal line (:func:`wmrsim.field.ball_start_problem`), or that
        rolls towards its own start (no direction). A ball on the robot is the preflight's to find
        (``preflight.py``), at each case's start pose."""
        found = []
        for i, shot in enumerate(self.shots):
            name = f"shot {i}" + (f" ({shot.label!r})" if shot.label else "")
            where = ball_start_problem(self.goal, shot.start, self.ball.radius)
            if where is not None:
                found.append((f"shots.{i}.from", f"{name}: the ball starts at {list(shot.start)}, {where}; a shot "
                              f"starts in the field, its centre more than the ball's radius ({self.ball.radius:g} m) "
                              "in front of the goal line"))
            if shot.to is not None and tuple(shot.to) == tuple(shot.start):
                found.append((f"shots.{i}.to", f"{name}: the ball would roll towards {list(shot.to)}, its own start "
                              "(no direction); expected a point other than 'from'"))
        return found


@TASKS.register("goalkeeper_shots")
class GoalkeeperShotsTask(GoalkeeperTask):
    """Stop real shots on goal: per case one shot, kicked at t = 0, rolling and bouncing in MuJoCo."""

    Params = GoalkeeperShotsParams
    description = "keep goal against real rolling shots (one case each), from camera measurements only"
    metrics = (
        "saved", "save_rate", "reachable", "reachable_save_rate", "intercept_error",
        "radial_error_rms", "alpha_error_rms", *COMMON_METRICS,
    )
    #: the ball is physics on both plants: on the kinematic one it rolls and bounces off a robot
    #: that is put where the kinematics say at every step
    free_bodies = ("ball",)

    @classmethod
    def case_count(cls, params: GoalkeeperShotsParams) -> int:
        return len(params.shots)

    def for_case(self, index: int) -> "GoalkeeperShotsTask":
        task = type(self)(self.params)
        task.case_index = index
        task.limits = self.limits
        return task

    @property
    def shot(self) -> Shot:
        return self.params.shots[self.case_index]

    case_noun = "shot"
    free_body_start_key = "task.shots.{case}.from"

    def free_body_starts(self) -> dict[str, tuple[float, float]]:
        return {"ball": (float(self.shot.start[0]), float(self.shot.start[1]))}

    @property
    def case_label(self) -> str:
        """This case's shot label (``shot <i>`` for a shot without one)."""
        return self.shot.label or f"shot {self.case_index}"

    def shot_velocity(self) -> np.ndarray:
        """Initial ball velocity [vx, vy] (m/s) of this case's shot."""
        shot = self.shot
        start = np.asarray(shot.start, dtype=float)
        target = self.frame.to_world(0.0, shot.aim) if shot.aim is not None else np.asarray(shot.to, dtype=float)
        direction = target - start
        speed = self.params.shot_speed or shot.speed
        return speed * direction / np.linalg.norm(direction)

    def rolling_deceleration(self) -> float:
        """a [m/s^2] of a shell rolling without slip against MuJoCo's rolling friction: g mu_r / (R (1 + k))."""
        b = self.params.ball
        return GRAVITY * b.rolling_friction / (b.radius * (1.0 + SHELL_K))

    def rolled(self, speed0: float, t: np.ndarray) -> tuple[np.ndarray, float]:
        """Distance s(t) [m] rolled without slip from ``speed0`` [m/s], and the stop time [s].

        dv/dt = -(a + c v^2): a the rolling friction's (:meth:`rolling_deceleration`), c v^2 the air
        drag's (``BallSpec.drag_per_speed_squared``). With k = sqrt(a c), theta0 = atan(speed0 sqrt(c / a)):
        v = sqrt(a / c) tan(theta0 - k t), s = ln(cos(theta0 - k t) / cos(theta0)) / c, stopping at theta0 / k.
        """
        a, c = self.rolling_deceleration(), self.params.ball.drag_per_speed_squared(rolling=True)
        if a <= 0.0:  # no rolling friction: drag alone (v = v0 / (1 + c v0 t)), or nothing, never stops
            s = speed0 * t if c <= 0.0 else np.log1p(c * speed0 * t) / c
            return s, math.inf
        if c <= 0.0:
            t_stop = speed0 / a
            t = np.minimum(t, t_stop)
            return speed0 * t - 0.5 * a * t**2, t_stop
        k, theta0 = math.sqrt(a * c), math.atan(speed0 * math.sqrt(c / a))
        t_stop = theta0 / k
        t = np.minimum(t, t_stop)
        return np.log(np.cos(theta0 - k * t) / math.cos(theta0)) / c, t_stop

    # ----- world ----------------------------------------------------------------------------------
    def decorate(self, arena: Any) -> None:
        super().decorate(arena)
        add_ball(arena, self.params.ball, self.shot.start)

    def initialize(self, model: Any, data: Any) -> None:
        """The kick: the ball's initial velocity, and its spin when it rolls without slip."""
        joint = model.joint("ball")
        adr = joint.dofadr[0]
        v = self.shot_velocity()
        data.qvel[adr : adr + 3] = (v[0], v[1], 0.0)
        if self.shot.spin:  # omega = z x v / R: the contact point is at rest
            data.qvel[adr + 3 : adr + 6] = (-v[1] / self.params.ball.radius, v[0] / self.params.ball.radius, 0.0)

    def bind(self, world: Any) -> None:
        super().bind(world)
        self._ball_view = world.body("ball")

    def ball_position(self) -> np.ndarray | None:
        return self._ball_view.position[:2] if self._ball_view is not None else None

    def replay(self, traj: Any) -> None:
        """The kinematic twin faces the shot as it went in the MuJoCo run ``traj``: the ball's recorded
        path (``ball_x``, ``ball_y``), seen at each control instant where that run's keeper saw it, rather
        than a ball of its own bouncing off the twin. The twin then asks what the kinematic keeper does
        in the very same situation, and steps no physics (docs/performance.md, "The kinematic twin")."""
        self._replayed = (np.asarray(traj.extra["ball_x"]), np.asarray(traj.extra["ball_y"]), float(traj.dt))
        self.free_bodies = ()

    def ball_position_at(self, t: float) -> np.ndarray | None:
        replayed = getattr(self, "_replayed", None)
        if replayed is None:
            return self.ball_position()
        x, y, dt = replayed
        k = min(int(round(t / dt)), len(x) - 1)  # the row recorded at t (the last one past a divergence)
        return np.array([x[k], y[k]])

    def extra_columns(self, traj: Any) -> dict[str, np.ndarray]:
        """``ball_x``, ``ball_y``, ``ball_z`` [m]: the ball's centre from the recorded qpos."""
        a = self._ball_view.qpos_address
        return {"ball_x": traj.qpos[:, a].copy(), "ball_y": traj.qpos[:, a + 1].copy(), "ball_z": traj.qpos[:, a + 2].copy()}

    # ----- outcome ----------------------------------------------------------------------------------
    def ball_path(self, traj: Any) -> np.ndarray:
        return np.column_stack([traj.extra["ball_x"], traj.extra["ball_y"]])

    def goal_index(self, traj: Any) -> int | None:
        """First sample at which the whole ball is behind the goal line, between the posts and under the bar."""
        g, radius = self.params.goal, self.params.ball.radius
        depth, lateral = self.frame.to_goal(self.ball_path(traj))
        inside = (depth < -radius) & (np.abs(lateral) < g.width / 2.0) & (traj.extra["ball_z"] < g.height)
        hits = np.flatnonzero(inside)
        return int(hits[0]) if len(hits) else None

    def saved(self, traj: Any) -> bool:
        return self.goal_index(traj) is None

    def arc_index(self, traj: Any) -> int | None:
        """First sample at which the ball reaches the keeper on the arc.

        That is when its centre comes within d + block_radius + R of the goal centre: a keeper on
        the arc stops the ball there, before its centre reaches the arc itself.
        """
        p = self.params
        dist = np.hypot(*(self.ball_path(traj) - self.frame.center).T)
        hits = np.flatnonzero(dist <= p.arc_radius + p.block_radius + p.ball.radius)
        return int(hits[0]) if len(hits) else None

    def intercept_error(self, traj: Any) -> float | None:
        """|P - T| [m] when the ball reaches the arc (:meth:`arc_index`), T the arc point on the ray
        goal -> ball; None for a goal, or a ball that never came that close."""
        i = self.arc_index(traj)
        if i is None or not self.saved(traj):
            return None
        ball = self.ball_path(traj)[i] - self.frame.center
        target = self.frame.center + self.params.arc_radius * ball / np.linalg.norm(ball)
        return float(math.hypot(traj.x[i] - target[0], traj.y[i] - target[1]))

    def reachable(self, start: Pose, *, v_max: float, a_max: float, dt: float = 0.005) -> bool:
        """Could a perfect keeper within the limits reach this shot before it crosses the goal line?

        The ball rolls along its line against rolling friction and air drag (:meth:`rolled`; a flat
        kick at 3/5 of its speed). The perfect keeper is a point at P, at rest at t = 0, that runs straight at
        any point with |v| <= v_max and |a| <= a_max and needs no time to turn: it covers
        a t^2 / 2 up to v_max, then v_max per second. It blocks the ball at time t if it can be within
        block_radius + R of the ball's centre by t. A shot that stops before the line is reachable.
        Optimistic for the keeper (no turning, no reaction time), so the save threshold is strict.
        """
        v0 = self.shot_velocity()
        speed0 = float(np.linalg.norm(v0)) * (1.0 if self.shot.spin else 1.0 / (1.0 + SHELL_K))
        unit = v0 / np.linalg.norm(v0)
        t_stop = min(self.rolled(speed0, np.zeros(1))[1], HORIZON)  # a ball with no rolling friction never stops
        ts = np.arange(0.0, t_stop + dt, dt)
        s, _ = self.rolled(speed0, ts)
        ts = np.minimum(ts, t_stop)
        ball = np.asarray(self.shot.start, dtype=float) + s[:, None] * unit
        depth, lateral = self.frame.to_goal(ball)
        crossed = np.flatnonzero(depth <= 0.0)
        if len(crossed) == 0:
            return True
        t_line = int(crossed[0])
        t = ts[: t_line + 1]
        reach = np.where(t <= v_max / a_max, 0.5 * a_max * t**2, v_max**2 / (2 * a_max) + v_max * (t - v_max / a_max))
        gap = np.hypot(ball[: t_line + 1, 0] - start.x, ball[: t_line + 1, 1] - start.y)
        gap = np.maximum(0.0, gap - (self.params.block_radius + self.params.ball.radius))
        return bool(np.any(reach >= gap))

    def run_overlays(self, traj: Any, i: int | None) -> list[Shape]:
        """The ball's path up to sample i (all of it for None)."""
        if "ball_x" not in traj.extra:
            return []
        end = len(traj) if i is None else i + 1
        step = max(1, end // 200)
        path = np.column_stack([traj.extra["ball_x"][:end:step], traj.extra["ball_y"][:end:step]])
        path = np.vstack([path, [traj.extra["ball_x"][end - 1], traj.extra["ball_y"][end - 1]]])
        return [Polyline(path, label="ball", rgba=BALL_PATH_RGBA)]

    def outcome(self, metrics: dict[str, Any]) -> str | None:
        saved = metrics.get("saved")
        if saved is None:
            return None
        reach = "" if metrics.get("reachable") != 0.0 else " (unreachable)"
        return ("SAVED" if saved == 1.0 else "GOAL") + reach
