"""Car pose regulation that reverses: a geometric parallel-parking plan with a cusp, tracked forward
and backward.

The plan (:func:`plan_parallel_parking`) is the classic two-arc manoeuvre (e.g. Paromtchik &
Laugier 1996, "Motion generation and control for parking an autonomous vehicle", ICRA): from a
start parallel to the goal heading, drive straight (forward or backward) to the point (l, d) ahead
of and beside the goal, then reverse along two tangent arcs of radius R with opposite curvature,
each turning by alpha, where d = 2 R (1 - cos alpha) and l = 2 R sin alpha. It is not the shortest
(Reeds-Shepp) path; it needs the start heading equal to the goal heading (within 0.05 rad) and
|d| < 2 R. The plan is part of the controller's state, made at ``reset`` and again only on
request (:meth:`CarParking.replan`).

The plan is timed rest to rest per segment (trapezoidal speed, stopping at each cusp) and tracked
with Kanayama's law with |v_r| in the heading term, omega = omega_r + k2 v_r e2 + k3 |v_r| sin e3,
which keeps the linearized error dynamics s^2 + k3 |v_r| s + k2 v_r^2 stable driving backward too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Pose, Twist, integrate_unicycle, pose_error_in_robot_frame, pose_in_frame
from wmrsim.references import ReferenceSample


@dataclass(frozen=True)
class Segment:
    """A piece of a plan: travel ``length`` [m] (>= 0) in ``direction`` (+1 forward, -1 backward)
    at curvature ``curvature`` [1/m] (omega / v, + turning left when driving forward)."""

    direction: int
    length: float
    curvature: float


class PlanError(ValueError):
    """The geometric plan does not apply to this start and goal."""


def plan_parallel_parking(start: Pose, goal: Pose, *, radius: float) -> list[Segment]:
    """The two-arc parallel-parking plan from ``start`` to ``goal`` (P of the car, headings equal).

    Raises :class:`PlanError` when the start heading differs from the goal's by more than 0.05 rad
    or the lateral offset is 2 R or more.
    """
    local = pose_in_frame(start, goal)
    if abs(local.theta) > 0.05:
        raise PlanError(f"start heading differs from the goal's by {local.theta:.3f} rad (at most 0.05)")
    d = local.y
    if abs(d) >= 2.0 * radius:
        raise PlanError(f"lateral offset {d:.3f} m is not below 2 R = {2 * radius} m")
    alpha = math.acos(1.0 - abs(d) / (2.0 * radius))
    l = 2.0 * radius * math.sin(alpha)
    side = 1.0 if d >= 0.0 else -1.0  # goal to the right of the start (d > 0): arcs right then left
    segments = []
    run_up = l - local.x
    if abs(run_up) > 1e-6:
        segments.append(Segment(1 if run_up > 0 else -1, abs(run_up), 0.0))
    arc = radius * alpha
    segments.append(Segment(-1, arc, -side / radius))
    segments.append(Segment(-1, arc, side / radius))
    return segments


class TimedPlan:
    """A plan timed rest to rest per segment: trapezoidal speed (cruise ``speed`` [m/s], ``accel``
    [m/s^2]) on each segment, stopping at every segment end (so at every cusp)."""

    def __init__(self, start: Pose, segments: list[Segment], *, speed: float, accel: float) -> None:
        self.segments, self.speed, self.accel = segments, speed, accel
        self.starts: list[Pose] = []
        self.times: list[float] = []
        pose, t = start, 0.0
        for seg in segments:
            self.starts.append(pose)
            self.times.append(t)
            t += self._duration(seg.length)
            pose = integrate_unicycle(pose, seg.direction, seg.direction * seg.curvature, seg.length)
        self.end, self.duration = pose, t

    def _duration(self, length: float) -> float:
        V, a = self.speed, self.accel
        return length / V + V / a if length >= V * V / a else 2.0 * math.sqrt(length / a)

    def _progress(self, tau: float, length: float) -> tuple[float, float, float]:
        """(s, s', s'') at time tau into a segment of ``length``."""
        a = self.accel
        V = min(self.speed, math.sqrt(a * length))
        T = self._duration(length)
        tau = min(max(tau, 0.0), T)
        t_b = V / a
        if tau < t_b:
            return 0.5 * a * tau * tau, a * tau, a
        if tau > T - t_b:
            r = T - tau
            return length - 0.5 * a * r * r, a * r, -a
        return 0.5 * a * t_b * t_b + V * (tau - t_b), V, 0.0

    def sample(self, t: float) -> ReferenceSample:
        if not self.segments or t >= self.duration:
            p = self.end
            return ReferenceSample(t, p.x, p.y, p.theta, 0.0, 0.0, 0.0, 0.0)
        k = max(i for i, t0 in enumerate(self.times) if t0 <= t) if t >= 0 else 0
        seg = self.segments[k]
        s, ds, dds = self._progress(t - self.times[k], seg.length)
        p = integrate_unicycle(self.starts[k], seg.direction, seg.direction * seg.curvature, s)
        v, dv = seg.direction * ds, seg.direction * dds
        return ReferenceSample(t, p.x, p.y, p.theta, v, seg.curvature * v, dv, seg.curvature * dv)


class CarParkingParams(ControllerParams):
    radius: float = Field(1.0, description="arc radius R [m] of P in the plan (at least the minimum turning radius)")
    speed: float = Field(0.4, description="cruise speed [m/s] on each segment")
    accel: float = Field(0.5, description="acceleration [m/s^2] at each segment's start and end")
    k1: float = Field(1.5, description="along-track gain [1/s]")
    k2: float = Field(14.0, description="cross-track gain [1/m^2]")
    k3: float = Field(7.5, description="heading gain [1/m] (omega gets k3 |v_r| sin e3)")

    def violated_conditions(self) -> list[str]:
        """radius, speed, accel, k1, k2, k3 > 0: a plan that exists and tracking error dynamics
        s^2 + k3 |v_r| s + k2 v_r^2 that are stable both ways (Kanayama et al. 1990 with |v_r|)."""
        return self.not_positive("radius", "speed", "accel", "k1", "k2", "k3")


@CONTROLLERS.register("car_parking")
class CarParking(Controller):
    """Parallel parking with a cusp: :func:`plan_parallel_parking`, timed by :class:`TimedPlan` and
    tracked forward and backward with Kanayama's law (|v_r| in the heading term)."""

    Params = CarParkingParams
    description = "two-arc parallel-parking plan with a cusp, tracked forward and backward"
    reference = "Paromtchik & Laugier 1996 (two-arc parking); Kanayama et al. 1990 (tracking)"
    task_types = ("pose", "parallel_parking")

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        if context.goal is None:
            raise TypeError("car_parking needs a goal pose")
        caps = context.geometry
        if caps is not None and self.params.radius < caps.min_turning_radius:
            raise ValueError(f"car_parking: radius {self.params.radius} m is below the robot's minimum "
                             f"turning radius {caps.min_turning_radius:.3f} m")
        self.replan(context.start, t0=0.0)

    def replan(self, start: Pose, *, t0: float) -> None:
        """Plan again from ``start`` at time ``t0`` [s] (the plan is kept until this is called)."""
        p = self.params
        self.segments = plan_parallel_parking(start, self.context.goal, radius=p.radius)
        self.plan = TimedPlan(start, self.segments, speed=p.speed, accel=p.accel)
        self.t0 = t0

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        ref = self.plan.sample(t - self.t0)
        e1, e2, e3 = pose_error_in_robot_frame(obs.pose, ref.pose)
        return Twist(ref.v * math.cos(e3) + p.k1 * e1,
                     ref.omega + p.k2 * ref.v * e2 + p.k3 * abs(ref.v) * math.sin(e3))


__all__ = ["CarParking", "PlanError", "Segment", "TimedPlan", "plan_parallel_parking"]
