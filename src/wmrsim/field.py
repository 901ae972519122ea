"""A field, a goal and a ball, added to an arena's ``mujoco.MjSpec`` (the goalkeeper's world).

The goal's frame: its centre C on the goal line, and ``direction`` [rad], the unit normal n that
points from the goal line into the field. The goal mouth runs along the line, from -width/2 to
+width/2 on the lateral axis l = (-n_y, n_x). Posts and crossbar are collision geoms, so a ball
bounces off them; the net (a back and two side panels behind the line) stops a ball that went in.
Field lines are painted on the floor (visual only, shown in videos). The ball is a free body: a size-5 football, a thin shell
(shell inertia, I = 2/3 m R^2), with condim 6 so that MuJoCo's rolling and spinning friction
act on it (with condim 3 a rolling ball never slows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from wmrsim.world import BOX, CAPSULE, CYLINDER, MARKER_GROUP, SPHERE

LINE_RGBA = [1.0, 1.0, 1.0, 0.9]
POST_RGBA = [0.95, 0.95, 0.95, 1.0]
NET_RGBA = [0.6, 0.6, 0.65, 0.35]
BALL_RGBA = [1.0, 0.55, 0.05, 1.0]
#: damping ratio of the ball-post contact (MuJoCo solref); restitution ~ exp(-pi z / sqrt(1 - z^2))
POST_DAMPING_RATIO = 0.12


class GoalSpec(BaseModel):
    """The goal (RoboCup middle-size: a 2 m by 1 m mouth)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    center: tuple[float, float] = Field((0.0, 0.0), description="centre C [x, y] (m) of the goal line between the posts")
    direction: float = Field(0.0, description="direction [rad] of the normal from the goal line into the field")
    width: float = Field(2.0, gt=0, description="mouth width [m] between the posts' inner faces")
    height: float = Field(1.0, gt=0, description="height [m] of the crossbar's underside")
    depth: float = Field(0.5, gt=0, description="depth [m] of the net behind the goal line")
    post_radius: float = Field(0.06, gt=0, description="radius [m] of the posts and the crossbar")
    physical: bool = Field(True, description="posts, crossbar and net as collision geoms (false: lines only)")


class FieldSpec(BaseModel):
    """The field's lines in front of the goal (visual only)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    length: float = Field(9.0, gt=0, description="field depth [m] drawn from the goal line (half of an 18 m field)")
    width: float = Field(12.0, gt=0, description="field width [m] along the goal line")
    goal_area_depth: float = Field(0.75, ge=0, description="depth [m] of the goal-area box (0: none)")
    goal_area_width: float = Field(3.5, ge=0, description="width [m] of the goal-area box")


class BallSpec(BaseModel):
    """A size-5 football on a carpet-like floor.

    ``rolling_friction`` is MuJoCo's rolling coefficient [m] (a resisting torque of coefficient x
    normal force). For a shell rolling without slip it decelerates the ball by
    a = g mu_r / (R (1 + 2/3)); the default 0.0095 m predicts 0.508 m/s^2 and MuJoCo gives 0.51 m/s^2
    (tests/test_goalkeeper_ball.py):
    a 3 m/s ball rolls for 5.9 s and 8.9 m, where the regulation-grass value (a 3 m/s ball
    stops in 1.7 s, 1.8 m/s^2) would be too much for an indoor floor.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")
    radius: float = Field(0.11, gt=0, description="radius R [m] (size 5: 0.11 m)")
    mass: float = Field(0.43, gt=0, description="mass [kg] (size 5: 0.41-0.45 kg)")
    sliding_friction: float = Field(0.6, ge=0, description="sliding friction coefficient [-] with the floor")
    spinning_friction: float = Field(0.005, ge=0, description="torsional (spinning) friction [m]")
    rolling_friction: float = Field(0.0095, ge=0, description="rolling friction [m]")
    contact_time_constant: float = Field(
        0.02, gt=0, description="contact time constant [s] of MuJoCo's solref (softer = less bouncy); 0.02 default"
    )


@dataclass(frozen=True)
class GoalFrame:
    """The goal's frame in the world: centre C [m], normal n into the field, lateral axis l."""

    center: np.ndarray
    normal: np.ndarray
    lateral: np.ndarray

    @classmethod
    def of(cls, goal: GoalSpec) -> "GoalFrame":
        n = np.array([math.cos(goal.direction), math.sin(goal.direction)])
        return cls(np.asarray(goal.center, dtype=float), n, np.array([-n[1], n[0]]))

    def to_world(self, depth: float | np.ndarray, lateral: float | np.ndarray) -> np.ndarray:
        """World (x, y) [m] of the point ``depth`` in front of the line and ``lateral`` along it."""
        depth, lateral = np.asarray(depth, dtype=float), np.asarray(lateral, dtype=float)
        return self.center + depth[..., None] * self.normal + lateral[..., None] * self.lateral

    def to_goal(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(depth in front of the line, lateral offset along it) [m] of world points ``xy`` (..., 2)."""
        rel = np.asarray(xy, dtype=float) - self.center
        return rel @ self.normal, rel @ self.lateral


def _line(body: mujoco.MjsBody, name: str, a: np.ndarray, b: np.ndarray, *, width: float = 0.05) -> None:
    """A painted line: no collision, in geom group 0, so videos show it like the floor (not an overlay)."""
    body.add_geom(name=name, type=BOX, pos=[(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, 0.0005],
                  size=[float(np.hypot(*(b - a))) / 2.0, width / 2.0, 0.0005],
                  quat=[math.cos(math.atan2(b[1] - a[1], b[0] - a[0]) / 2), 0, 0, math.sin(math.atan2(b[1] - a[1], b[0] - a[0]) / 2)],
                  rgba=LINE_RGBA, contype=0, conaffinity=0, group=0)


def add_field_lines(arena: mujoco.MjSpec, goal: GoalSpec, spec: FieldSpec) -> None:
    """Goal line, side lines, the far line and the goal-area box, as flat markers."""
    frame = GoalFrame.of(goal)
    body = arena.worldbody.add_body(name="field_lines")
    w = spec.width / 2.0
    corners = [frame.to_world(0.0, -w), frame.to_world(0.0, w), frame.to_world(spec.length, w), frame.to_world(spec.length, -w)]
    for i in range(4):
        _line(body, f"field_line_{i}", corners[i], corners[(i + 1) % 4])
    if spec.goal_area_depth > 0 and spec.goal_area_width > 0:
        a, dd = spec.goal_area_width / 2.0, spec.goal_area_depth
        box = [frame.to_world(0.0, -a), frame.to_world(dd, -a), frame.to_world(dd, a), frame.to_world(0.0, a)]
        for i in range(3):
            _line(body, f"goal_area_{i}", box[i], box[i + 1])


def add_goal(arena: mujoco.MjSpec, goal: GoalSpec) -> None:
    """Two posts and a crossbar (collision geoms), and a net behind the line (collides, half see-through).

    With ``physical: false`` only the goal line between the posts is drawn.
    """
    frame = GoalFrame.of(goal)
    quat = [math.cos(goal.direction / 2.0), 0.0, 0.0, math.sin(goal.direction / 2.0)]
    body = arena.worldbody.add_body(name="goal", pos=[*frame.center, 0.0], quat=quat)
    # in the goal body's frame: x = n (into the field), y = l (along the line)
    half, pr, top = goal.width / 2.0, goal.post_radius, goal.height
    if not goal.physical:
        body.add_geom(name="goal_mouth", type=CAPSULE, fromto=[0, -half, 0.002, 0, half, 0.002], size=[0.03],
                      rgba=POST_RGBA, contype=0, conaffinity=0, group=MARKER_GROUP)
        return
    # aluminium posts: priority 2, so their contact parameters win over the ball's; an underdamped
    # contact (damping ratio 0.12) returns about 0.7 of the normal speed, a football off a post
    solid = dict(condim=3, friction=[0.5, 0.005, 0.0001], rgba=POST_RGBA, priority=2,
                 solref=[0.01, POST_DAMPING_RATIO])
    # posts stand just behind the line so that their inner faces bound the mouth at +-width/2
    for side, name in ((-1.0, "goal_post_right"), (1.0, "goal_post_left")):
        body.add_geom(name=name, type=CYLINDER, fromto=[-pr, side * (half + pr), 0.0, -pr, side * (half + pr), top + 2 * pr],
                      size=[pr], **solid)
    body.add_geom(name="goal_crossbar", type=CYLINDER, fromto=[-pr, -(half + pr), top + pr, -pr, half + pr, top + pr],
                  size=[pr], **solid)
    net = dict(type=BOX, rgba=NET_RGBA, condim=3, friction=[0.5, 0.005, 0.0001], solref=[0.05, 1.0])
    d, t = goal.depth, 0.01
    body.add_geom(name="goal_net_back", size=[t, half + 2 * pr, top / 2.0], pos=[-d - t, 0.0, top / 2.0], **net)
    for side, name in ((-1.0, "goal_net_right"), (1.0, "goal_net_left")):
        body.add_geom(name=name, size=[d / 2.0, t, top / 2.0], pos=[-d / 2.0, side * (half + 2 * pr + t), top / 2.0], **net)


def add_ball(arena: mujoco.MjSpec, spec: BallSpec, position: tuple[float, float], *, name: str = "ball") -> None:
    """A free ball resting on the floor at ``position`` [x, y] (m); its geom has condim 6 and priority 1.

    Priority 1 makes the ball's friction the contact's (not the max of the ball's and the floor's).
    """
    body = arena.worldbody.add_body(name=name, pos=[position[0], position[1], spec.radius])
    body.add_freejoint(name=name)
    body.add_geom(name=name, type=SPHERE, size=[spec.radius], mass=spec.mass,
                  typeinertia=mujoco.mjtGeomInertia.mjINERTIA_SHELL, condim=6, priority=1,
                  friction=[spec.sliding_friction, spec.spinning_friction, spec.rolling_friction],
                  solref=[spec.contact_time_constant, 1.0], rgba=BALL_RGBA)
