"""The goalkeeper: Indiveri's Lyapunov law that holds a robot on an arc around its own goal.

Indiveri, G. (2002). RoboCamp lecture notes, "Example: goal keeper motion control" and
"Nonlinear control design". The robot measures only what an omnidirectional camera gives: the
range r [m] and the bearing of its own goal's centre, and the bearing (and range) of the ball. It
needs no global self-localization; this controller never reads ``obs.pose``.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Any

from pydantic import Field, ValidationError, field_validator

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Twist, wrap_angle

#: the source of the parameters that Indiveri 2002 leaves open (u, and how it is chosen)
OURS = {"source": "wmrsim's choice: the notes leave u open (Goalkeeper docstring)"}

#: below this |pi/2 - alpha| [rad], cos(alpha) / (pi/2 - alpha) is evaluated from its Taylor series
SERIES_BAND = 1e-3


def cos_over_offset(alpha: float) -> float:
    """cos(alpha) / (pi/2 - alpha) [-], finite at alpha = pi/2 where it tends to 1.

    With e = wrap(pi/2 - alpha), cos(alpha) = sin(e), so the ratio is sin(e) / e. Near e = 0 it is
    evaluated as the series 1 - e^2/6 + e^4/120 (error below e^6/5040 < 2e-22 for |e| < 1e-3),
    never dividing by zero; elsewhere as sin(e) / e.
    """
    e = wrap_angle(math.pi / 2.0 - alpha)
    if abs(e) < SERIES_BAND:
        e2 = e * e
        return 1.0 - e2 / 6.0 + e2 * e2 / 120.0
    return math.sin(e) / e


def lyapunov(r: float, alpha: float, *, d: float, h: float) -> float:
    """V = 1/2 (h (d - r)^2 + (pi/2 - alpha)^2) [-] (Indiveri 2002), with pi/2 - alpha wrapped."""
    e = wrap_angle(math.pi / 2.0 - alpha)
    return 0.5 * (h * (d - r) ** 2 + e * e)


def indiveri_omega(u: float, r: float, alpha: float, *, d: float, gamma: float, h: float) -> float:
    """omega [rad/s] = (u/r) sin(alpha) + gamma (pi/2 - alpha) - h u (d - r) cos(alpha) / (pi/2 - alpha).

    Gives dV/dt = -gamma (pi/2 - alpha)^2 for any forward speed u [m/s] (derivation in
    :class:`Goalkeeper`). r [m] > 0, alpha [rad], d [m], gamma [1/s], h [1/m^2].
    """
    e = wrap_angle(math.pi / 2.0 - alpha)
    return (u / r) * math.sin(alpha) + gamma * e - h * u * (d - r) * cos_over_offset(alpha)


class SpeedLaw(str, Enum):
    """How the forward speed u is chosen (Indiveri 2002 leaves u open)."""

    ball = "ball"  # drive along the arc to the point in front of the ball
    constant = "constant"  # u = u0 (the notes' second simulation)
    sine = "sine"  # u = u_max sin(f t) (the notes' first simulation)


class GoalkeeperParams(ControllerParams):
    gamma: float = Field(0.5, description="heading gain gamma [1/s] (Indiveri 2002 simulations: 1/2)")
    h: float = Field(
        2.17, description="radial weight h [1/m^2] of V; h [m^-2] = 1e4 h [cm^-2] (notes: 2.17e-4 cm^-2 = 2.17 m^-2)"
    )
    d: float | None = Field(
        None, description="arc radius d [m]; left out: the task's arc_radius (from the observation)"
    )
    u_law: SpeedLaw = Field(SpeedLaw.ball, description="choice of forward speed u: ball, constant or sine", json_schema_extra=OURS)
    u0: float = Field(0.35, description="constant speed u0 [m/s] (u_law: constant; notes: 35 cm/s)")
    u_max: float = Field(0.8, gt=0, description="largest |u| [m/s] (ball and sine laws)", json_schema_extra=OURS)
    f: float = Field(0.5, gt=0, description="angular frequency f [rad/s] of u = u_max sin(f t) (u_law: sine)", json_schema_extra=OURS)
    k_s: float = Field(2.0, gt=0, description="gain [1/s] of the ball law: u = k_s (d delta sin(alpha) + (d - r) cos(alpha))", json_schema_extra=OURS)
    u_floor: float = Field(
        0.1, ge=0, description="smallest |u| [m/s] of the ball law while |r - d| > band (the proof needs u != 0)", json_schema_extra=OURS)
    band: float = Field(0.03, gt=0, description="radial band [m] inside which the ball law's floor is released", json_schema_extra=OURS)
    lead: bool = Field(
        False, description="ball law: aim where the ball's path will cross the arc, not at the ray to the ball", json_schema_extra=OURS)
    lead_filter: float = Field(0.05, gt=0, description="time constant [s] of the ball-velocity filter (lead)", json_schema_extra=OURS)
    lead_min_speed: float = Field(0.2, ge=0, description="ball speed [m/s] below which lead aims at the ball itself", json_schema_extra=OURS)
    cases: tuple[dict[str, Any], ...] = Field(
        (), description="per-case parameter values: case i uses these keys of cases[i] over the others", json_schema_extra=OURS)

    @field_validator("cases")
    @classmethod
    def _valid_cases(cls, value: tuple[dict[str, Any], ...]) -> tuple[dict[str, Any], ...]:
        for i, entry in enumerate(value):
            if "cases" in entry:
                raise ValueError(f"cases[{i}] cannot itself have 'cases'")
            try:
                cls(**entry)
            except ValidationError as exc:
                first = exc.errors()[0]
                raise ValueError(f"cases[{i}].{'.'.join(map(str, first['loc']))}: {first['msg']}") from None
        return value

    def for_case(self, index: int) -> "GoalkeeperParams":
        """The parameters of case ``index``: ``cases[index]`` over the others (itself without ``cases``)."""
        if not self.cases:
            return self
        if index >= len(self.cases):
            raise ValueError(f"case {index} has no entry in the controller's cases (it has {len(self.cases)})")
        merged = {**self.model_dump(exclude={"cases"}), **self.cases[index]}
        return type(self)(**merged)

    def violated_conditions(self) -> list[str]:
        """The law needs gamma > 0 and h > 0 (Indiveri 2002), and d > 0 when given."""
        broken = []
        for i, params in enumerate([self] + [self.for_case(i) for i in range(len(self.cases))]):
            where = "" if i == 0 else f" in cases[{i - 1}]"
            broken += [c + where for c in params.not_positive("gamma", "h")]
            if params.d is not None and not params.d > 0:
                broken.append(f"d > 0 (got d={params.d}){where}")
        return list(dict.fromkeys(broken))


@CONTROLLERS.register("goalkeeper")
class Goalkeeper(Controller):
    """Indiveri's goalkeeper: omega from a Lyapunov function, u along the arc to the ball.

    Coordinates (Indiveri 2002). The goal centre G is the origin; the robot's reference point P
    is at range r and polar angle theta around G; phi is the robot's heading and
    alpha = phi - theta the angle between the heading and the ray G -> P. With x' = u cos phi,
    y' = u sin phi, phi' = omega:
        r' = u cos(alpha),   theta' = (u / r) sin(alpha),   alpha' = omega - (u / r) sin(alpha).
    alpha = pi/2 means P moves counter-clockwise along the circle of radius r. The camera gives
    alpha directly: the goal's bearing in the robot frame is beta_G = pi - alpha.

    omega. Take V = 1/2 (h (d - r)^2 + (pi/2 - alpha)^2), h > 0. Then
        V' = -h (d - r) r' - (pi/2 - alpha) alpha'
           = -h (d - r) u cos(alpha) - (pi/2 - alpha) (omega - (u / r) sin(alpha)).
    Choosing
        omega = + (u / r) sin(alpha) + gamma (pi/2 - alpha) - h u (d - r) cos(alpha) / (pi/2 - alpha)
    cancels the u sin(alpha) / r term and the h term and leaves V' = -gamma (pi/2 - alpha)^2 <= 0.
    The notes print this term with a + sign on one page and a - sign on the next; the polar
    kinematics above require +: with - the residual -2 (pi/2 - alpha) (u / r) sin(alpha) stays in
    V' (a test checks both). The notes' limit as alpha -> pi/2 starts with +u/r, as + gives, but
    prints + h u (d - r); the law above tends to u/r - h u (d - r). That sign is the right one: a
    robot inside the arc (r < d) on the tangent must turn outwards, alpha' = omega - u/r < 0.
    cos(alpha) / (pi/2 - alpha) tends to 1 at alpha = pi/2 and is evaluated there with a series
    (:func:`cos_over_offset`). pi/2 - alpha is wrapped to
    (-pi, pi], so V is continuous in alpha and the heading error is never larger than pi.
    By Barbalat's lemma alpha -> pi/2, then alpha' -> 0 gives omega -> u/r, so h u (d - r) -> 0:
    r -> d as long as u does not tend to zero.

    u (``u_law: ball``, this benchmark's choice). Let delta be the angle at G from the ray G -> P
    to the ray G -> ball, wrapped, computed from the camera's goal and ball range and bearing. The
    point in front of the ball is the point of the arc at polar angle theta + delta; along the
    arc it lies d delta away, counter-clockwise for delta > 0, which is where u > 0 takes a robot
    with alpha = pi/2; the arc itself is d - r away along the ray. The speed is the projection
    of the polar velocity k_s (d delta, d - r) (along the arc, along the ray) on the heading,
    whose polar components are (sin alpha, cos alpha):
        u = clip(k_s (d delta sin(alpha) + (d - r) cos(alpha)), -u_max, u_max).
    On the arc (alpha = pi/2) that is k_s d delta: P slows to a stop in front of the ball; a robot
    that still faces along the ray drives towards the arc, not past it. Near the target that
    speed goes to zero, but the proof needs u != 0 while r is not yet d: while |r - d| > band, |u| is kept at least u_floor, in the direction of the last speed that
    was above the floor (forward at first). That sign only flips once k_s d |delta| exceeds the
    floor the other way, so a robot off the arc in front of the ball sweeps slowly past it and
    back (by u_floor / k_s along the arc) instead of chattering between +-u_floor, while the law
    takes it to r = d. Inside the band the floor is released and u -> 0 in front of the ball,
    where the law turns P in place to alpha = pi/2 (omega = gamma (pi/2 - alpha)). Without a ball
    reading (none yet, or a dropout) the last delta is used. ``lead: true`` replaces the ray to
    the ball by the point where the ball's path will cross the arc (:meth:`_lead_angle`).

    Gains. Linearized about the arc (rho = r - d, e = pi/2 - alpha): rho' = u e,
    e' = -gamma e - h u rho, i.e. s^2 + gamma s + h u^2 = 0: natural frequency u sqrt(h) and
    damping gamma / (2 u sqrt(h)). The notes' gains (gamma = 1/2, h = 2.17 m^-2) suit their slow
    35 cm/s; against shots that arrive in 2 s the scenario uses larger ones (in its YAML).

    ``u_law: constant`` and ``sine`` are the notes' two simulations (u = 35 cm/s; u = u_max sin(f t)).
    Nothing here names a robot: a car-like robot receives the same (u, omega) and its adapter's
    feasible set (curvature bound) decides what it can do.
    """

    Params = GoalkeeperParams
    description = "Indiveri's Lyapunov goalkeeper on an arc around its own goal, from relative measurements"
    reference = "Indiveri 2002, RoboCamp notes: 'Example: goal keeper motion control', 'Nonlinear control design'"
    task_types = ("goalkeeper", "goalkeeper_shots")

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        self.case_params = self.params.for_case(context.case)
        self._last_delta: float | None = None
        self._floor_sign = 1.0
        self._q_prev: tuple[float, float] | None = None
        self._t_prev = -math.inf
        self._w = (0.0, 0.0)

    def arc_radius(self, obs: Observation) -> float:
        p = self.case_params
        return p.d if p.d is not None else obs.reference.arc_radius

    def speed(self, obs: Observation, t: float, d: float) -> float:
        """Forward speed u [m/s] of the chosen law."""
        p = self.case_params
        if p.u_law is SpeedLaw.constant:
            return p.u0
        if p.u_law is SpeedLaw.sine:
            return p.u_max * math.sin(p.f * t)
        reading = obs.reference
        delta = self._lead_angle(obs, t, d) if p.lead else reading.ball_angle_at_goal()
        if delta is None:
            delta = self._last_delta
        else:
            self._last_delta = delta
        radial = (d - reading.r) * math.cos(reading.alpha)
        along = 0.0 if delta is None else d * delta * math.sin(reading.alpha)
        u = max(-p.u_max, min(p.u_max, p.k_s * (along + radial)))
        if abs(u) >= p.u_floor:
            self._floor_sign = math.copysign(1.0, u)
        elif abs(reading.r - d) > p.band:
            u = self._floor_sign * p.u_floor
        return u

    def _lead_angle(self, obs: Observation, t: float, d: float) -> float | None:
        """delta [rad] to the point where the ball's path will cross the arc (``lead: true``).

        The ball's position relative to the goal, q = ball - goal, is known in the robot frame. Its
        velocity comes from successive readings: the previous q is turned by the robot's own yaw
        since then (-omega dt, the measured yaw rate in ``obs.twist``, no global heading) and
        differenced, then low-passed (time constant ``lead_filter``). The crossing of the line
        q + w tau with |q| = d (the first tau > 0) gives the target. A ball slower than
        ``lead_min_speed``, inside the arc, or not heading for it gives delta to the ball itself.
        """
        reading = obs.reference
        if reading.ball_bearing is None or reading.ball_range is None:
            return None
        beta_goal = math.pi - reading.alpha
        g = (reading.r * math.cos(beta_goal), reading.r * math.sin(beta_goal))
        q = (reading.ball_range * math.cos(reading.ball_bearing) - g[0],
             reading.ball_range * math.sin(reading.ball_bearing) - g[1])
        if self._q_prev is not None and t > self._t_prev:
            dt = t - self._t_prev
            turn = -obs.twist.omega * dt
            c, s = math.cos(turn), math.sin(turn)
            prev = (c * self._q_prev[0] - s * self._q_prev[1], s * self._q_prev[0] + c * self._q_prev[1])
            raw = ((q[0] - prev[0]) / dt, (q[1] - prev[1]) / dt)
            k = dt / (self.case_params.lead_filter + dt)
            w = self._w
            # the filtered velocity is kept in the current frame: turn it with the robot too
            w = (c * w[0] - s * w[1], s * w[0] + c * w[1])
            self._w = (w[0] + k * (raw[0] - w[0]), w[1] + k * (raw[1] - w[1]))
        self._q_prev, self._t_prev = q, t
        target = q
        wx, wy = self._w
        a = wx * wx + wy * wy
        c0 = q[0] * q[0] + q[1] * q[1] - d * d
        if a > self.case_params.lead_min_speed ** 2 and c0 > 0.0:
            b = 2.0 * (q[0] * wx + q[1] * wy)
            disc = b * b - 4.0 * a * c0
            if b < 0.0 and disc >= 0.0:
                tau = (-b - math.sqrt(disc)) / (2.0 * a)
                target = (q[0] + wx * tau, q[1] + wy * tau)
        return wrap_angle(math.atan2(target[1], target[0]) - math.atan2(-g[1], -g[0]))

    def command(self, obs: Observation, t: float) -> Twist:
        reading = obs.reference
        d = self.arc_radius(obs)
        u = self.speed(obs, t, d)
        r = max(reading.r, 1e-6)
        p = self.case_params
        return Twist(u, indiveri_omega(u, r, reading.alpha, d=d, gamma=p.gamma, h=p.h))
