"""A field, a goal and a ball, added to an arena's ``mujoco.MjSpec`` (the goalkeeper's world).

The goal's frame: its centre C on the goal line, and ``direction`` [rad], the unit normal n that
points from the goal line into the field. The goal mouth runs along the line, from -width/2 to
+width/2 on the lateral axis l = (-n_y, n_x). Posts and crossbar are collision geoms, so a ball
bounces off them; the net (a back and two side panels behind the line) stops a ball that went in.
Field lines are painted on the floor (visual only, shown in videos). The ball is a free body: a size-5 football, a thin shell
(shell inertia, I = 2/3 m R^2), with condim 6 so that MuJoCo's rolling and spinning friction
act on it (with condim 3 a rolling ball never slows). It bounces (underdamped contacts: one
restitution on the floor, one on robots) and feels air drag (MuJoCo's ellipsoid fluid model on the
ball's geom). The ball model, its values and their sources: docs/ball.md.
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
#: damping ratio of the ball-post contact (MuJoCo solref): restitution 0.70 (:func:`restitution_of`)
POST_DAMPING_RATIO = 0.12
#: the goal's priority: its contact parameters win over the ball's (2) and the tyres' (1)
GOAL_PRIORITY = 3
#: the ball's priority: its contact parameters win over the robots' geoms (tyres: 1)
BALL_PRIORITY = 2
#: dynamic viscosity of air [Pa s] at 20 C (it adds a linear drag, ~1e-3 of the quadratic one)
AIR_VISCOSITY = 1.8e-5
#: MuJoCo's angular-drag coefficient of the ball (fluidcoef[2]): torque = c rho (16 pi / 30) R^5 |w| w,
#: c = 0.01 matches a smooth sphere spinning in still air at 50 rad/s (torque 8e-4 N m)
ANGULAR_DRAG = 0.01
#: MuJoCo's Magnus coefficient (fluidcoef[4]): 0.5 cancels the lift rho V w x v / 2 that its
#: added-mass term puts on a spinning sphere, so the ball gets no lift (a rolling ball none upward)
MAGNUS_CANCELS_ADDED_MASS = 0.5
#: restitution of a critically damped contact (damping ratio 1): e^-2; a smaller one needs z > 1
MIN_RESTITUTION = math.exp(-2.0)


def restitution_of(damping_ratio: float) -> float:
    """Restitution e [-] of a linear spring-damper contact with damping ratio z that lets go when its force
    reaches zero (a contact cannot pull), as MuJoCo's soft contact with solref (timeconst, z) does:

    e = exp(-z / sqrt(1 - z^2) (pi - atan2(2 z sqrt(1 - z^2), 1 - 2 z^2)))  (Schwager & Poeschel 2007,
    Granular Matter 9, 465; 0 < z < 1, and e^-2 at z = 1). The plain exp(-pi z / sqrt(1 - z^2)) is lower
    (it lets the damper pull).
    """
    z = float(damping_ratio)
    if z <= 0.0:
        return 1.0
    if z >= 1.0:
        return MIN_RESTITUTION
    s = math.sqrt(1.0 - z * z)
    return math.exp(-z / s * (math.pi - math.atan2(2.0 * z * s, 1.0 - 2.0 * z * z)))


def damping_ratio_for(restitution: float) -> float:
    """The solref damping ratio z [-] (0 < z < 1) whose contact returns ``restitution`` of the normal speed
    (:func:`restitution_of` inverted by bisection)."""
    if not MIN_RESTITUTION < restitution < 1.0:
        raise ValueError(f"restitution must lie in ({MIN_RESTITUTION:.4f}, 1) (critically damped to elastic), got {restitution}")
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if restitution_of(mid) > restitution else (lo, mid)
    return 0.5 * (lo + hi)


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
    (tests/test_goalkeeper_ball.py), where the regulation-grass value (a 3 m/s ball stops in
    1.7 s, 1.8 m/s^2) would be too much for an indoor floor. Air drag adds
    rho C_d pi R^2 v^2 / (2 m) in flight, that over (1 + 2/3) rolling: at 3 m/s 0.13 m/s^2 rolling,
    at 8 m/s 0.92 m/s^2 (:meth:`drag_per_speed_squared`). Values and sources: docs/ball.md.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")
    radius: float = Field(0.11, gt=0, description="radius R [m] (size 5: 0.11 m)")
    mass: float = Field(0.43, gt=0, description="mass [kg] (size 5: 0.41-0.45 kg)")
    sliding_friction: float = Field(0.6, ge=0, description="sliding friction coefficient [-] with the floor")
    spinning_friction: float = Field(0.005, ge=0, description="torsional (spinning) friction [m]")
    rolling_friction: float = Field(0.0095, ge=0, description="rolling friction [m]")
    contact_time_constant: float = Field(
        0.02, gt=0, description="contact time constant [s] of MuJoCo's solref (a bounce lasts about pi z timeconst)"
    )
    restitution_floor: float = Field(
        0.63, gt=MIN_RESTITUTION, lt=1, description="coefficient of restitution [-] on the floor (FIFA turf: 0.6-1.0 m from 2 m, e 0.55-0.71)"
    )
    restitution_robot: float = Field(
        0.77, gt=MIN_RESTITUTION, lt=1, description="coefficient of restitution [-] on a robot (and other objects without their own)"
    )
    drag_coefficient: float = Field(
        0.45, ge=0, description="air drag coefficient C_d [-] on the area pi R^2 (a football below ~12 m/s: 0.45)"
    )
    air_density: float = Field(
        1.2, ge=0, description="air density [kg/m^3] (MuJoCo's option density: world-wide; 0: no fluid forces)"
    )

    def drag_per_speed_squared(self, *, rolling: bool = False) -> float:
        """c [1/m] in the drag deceleration a = c v^2 of the ball in flight (``rolling``: rolling without slip,
        where drag and the angular drag on omega = v / R act on m (1 + 2/3))."""
        area = math.pi * self.radius**2
        c = 0.5 * self.air_density * self.drag_coefficient * area / self.mass
        if not rolling:
            return c
        spin = ANGULAR_DRAG * self.air_density * (16.0 * math.pi / 30.0) * self.radius**2 / self.mass
        return (c + spin) / (1.0 + 2.0 / 3.0)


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


def ball_start_problem(goal: GoalSpec, xy: tuple[float, float], radius: float) -> str | None:
    """Why a ball of ``radius`` [m] cannot start at ``xy`` [m] (world): inside the goal, on the goal
    line or behind it; None in the field, its centre more than ``radius`` in front of the line.

    A ball inside the goal would count as a goal before it is kicked (``goal_index``: the whole ball
    behind the line, between the posts); one behind the line beside the goal is out of play. The
    posts stand behind the line, so a ball in the field clears them too.
    """
    frame = GoalFrame.of(goal)
    depth, lateral = (float(v) for v in frame.to_goal(np.asarray(xy, dtype=float)))
    if depth > radius:
        return None
    mouth = abs(lateral) < goal.width / 2.0
    if depth >= 0.0:
        return f"only {depth:.3g} m in front of the goal line (the ball overlaps it{', in the mouth' if mouth else ''})"
    if not mouth:
        return f"{-depth:.3g} m behind the goal line, beside the goal (out of play)"
    if -depth <= goal.depth:
        return f"inside the goal, {-depth:.3g} m behind the goal line between the posts (it would count as a goal)"
    return f"{-depth:.3g} m behind the goal line, behind the goal's net (at {goal.depth:g} m)"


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
    # aluminium posts: priority 3, so their contact parameters win over the ball's; an underdamped
    # contact (damping ratio 0.12) returns about 0.7 of the normal speed, a football off a post
    solid = dict(condim=3, friction=[0.5, 0.005, 0.0001], rgba=POST_RGBA, priority=GOAL_PRIORITY,
                 solref=[0.01, POST_DAMPING_RATIO])
    # posts stand just behind the line so that their inner faces bound the mouth at +-width/2
    for side, name in ((-1.0, "goal_post_right"), (1.0, "goal_post_left")):
        body.add_geom(name=name, type=CYLINDER, fromto=[-pr, side * (half + pr), 0.0, -pr, side * (half + pr), top + 2 * pr],
                      size=[pr], **solid)
    body.add_geom(name="goal_crossbar", type=CYLINDER, fromto=[-pr, -(half + pr), top + pr, -pr, half + pr, top + pr],
                  size=[pr], **solid)
    # the net: soft and critically damped (priority 3: not the bouncy ball's contact), it catches the ball
    net = dict(type=BOX, rgba=NET_RGBA, condim=3, friction=[0.5, 0.005, 0.0001], solref=[0.05, 1.0],
               priority=GOAL_PRIORITY)
    d, t = goal.depth, 0.01
    body.add_geom(name="goal_net_back", size=[t, half + 2 * pr, top / 2.0], pos=[-d - t, 0.0, top / 2.0], **net)
    for side, name in ((-1.0, "goal_net_right"), (1.0, "goal_net_left")):
        body.add_geom(name=name, size=[d / 2.0, t, top / 2.0], pos=[-d / 2.0, side * (half + 2 * pr + t), top / 2.0], **net)


def add_ball(arena: mujoco.MjSpec, spec: BallSpec, position: tuple[float, float], *, name: str = "ball") -> None:
    """A free ball resting on the floor at ``position`` [x, y] (m); its geom has condim 6 and priority 2.

    Priority 2 makes the ball's friction and solref the contact's with a robot (its tyres have
    priority 1), at the damping ratio of ``restitution_robot``. The floor (and any other collision
    geom of the world body added before the ball) touches the ball through an explicit contact pair
    at the damping ratio of ``restitution_floor`` (plane) or ``restitution_robot``; the world body's
    dynamic contacts with the ball are excluded. Air drag: ``air_density`` becomes MuJoCo's
    option density (world-wide: robots feel the inertia-box drag, 0.035 N on the diffdrive at
    1 m/s) and the ball's geom gets the ellipsoid fluid model.
    """
    tc, mu = spec.contact_time_constant, spec.sliding_friction
    friction5 = [mu, mu, spec.spinning_friction, spec.rolling_friction, spec.rolling_friction]
    floor_z, hard_z = damping_ratio_for(spec.restitution_floor), damping_ratio_for(spec.restitution_robot)
    world_geoms = [g for g in arena.worldbody.geoms if g.contype or g.conaffinity]
    body = arena.worldbody.add_body(name=name, pos=[position[0], position[1], spec.radius])
    body.add_freejoint(name=name)
    geom = body.add_geom(name=name, type=SPHERE, size=[spec.radius], mass=spec.mass,
                         typeinertia=mujoco.mjtGeomInertia.mjINERTIA_SHELL, condim=6, priority=BALL_PRIORITY,
                         friction=[spec.sliding_friction, spec.spinning_friction, spec.rolling_friction],
                         solref=[tc, hard_z], rgba=BALL_RGBA)
    arena.add_exclude(bodyname1="world", bodyname2=name)
    for i, other in enumerate(world_geoms):
        if not other.name:
            other.name = f"{name}_world_geom_{i}"
        z = floor_z if other.type == mujoco.mjtGeom.mjGEOM_PLANE else hard_z
        arena.add_pair(name=f"{name}_{other.name}", geomname1=other.name, geomname2=name, condim=6,
                       friction=friction5, solref=[tc, z])
    if spec.air_density > 0.0:
        arena.option.density = spec.air_density
        arena.option.viscosity = AIR_VISCOSITY
        geom.fluid_ellipsoid = 1
        # MuJoCo's blunt drag is coef * rho * A * |v| v: coef = C_d / 2 gives rho C_d A v^2 / 2
        geom.fluid_coefs = [spec.drag_coefficient / 2.0, 0.0, ANGULAR_DRAG, 0.0, MAGNUS_CANCELS_ADDED_MASS]
