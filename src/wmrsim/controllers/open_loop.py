"""Open-loop control: a precomputed sequence of motion segments.

Open-loop (trajectory-following) control as in Siegwart and Nourbakhsh, "Introduction to
Autonomous Mobile Robots", ch. 3 ("Open loop control"): a motion is decomposed into elementary
segments, straight lines and circle arcs, that any robot with degree of maneuverability 2 can
execute; a piecewise constant wheel-speed profile is one more kind of segment here. The command
ignores the observation, which is the point: nothing corrects a modelling error.
"""

from __future__ import annotations

import bisect
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Twist, wheels_to_twist

#: a time within this many seconds of a segment boundary counts as the next segment's start
BOUNDARY_TOL = 1e-9


class _Segment(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
    duration: float = Field(gt=0, description="segment duration [s]")


class WheelsSegment(_Segment):
    """Constant wheel rates: converted with the robot's r and b."""

    kind: Literal["wheels"]
    left: float = Field(description="left wheel rate [rad/s], positive rolls forward")
    right: float = Field(description="right wheel rate [rad/s], positive rolls forward")


class LineSegment(_Segment):
    """A straight line of signed length (negative: backward)."""

    kind: Literal["line"]
    length: float = Field(description="signed length [m], negative drives backward")


class ArcSegment(_Segment):
    """A circle arc about an ICR at signed distance ``radius`` to the left, turning by ``angle``."""

    kind: Literal["arc"]
    radius: float = Field(description="signed radius [m]: ICR on the robot's left when > 0")
    angle: float = Field(description="heading change [rad], counter-clockwise positive")

    @model_validator(mode="after")
    def _not_degenerate(self) -> "ArcSegment":
        if self.radius == 0.0:
            raise ValueError("an arc of radius 0 is a turn in place: use kind: turn")
        return self


class TurnSegment(_Segment):
    """A rotation in place (v = 0)."""

    kind: Literal["turn"]
    angle: float = Field(description="heading change [rad], counter-clockwise positive")


Segment = Annotated[Union[WheelsSegment, LineSegment, ArcSegment, TurnSegment], Field(discriminator="kind")]


class OpenLoopParams(ControllerParams):
    segments: tuple[Segment, ...] = Field(description="the motion, in order (at least one segment)")
    ramp: float = Field(
        0.0, ge=0,
        description="[s] rest-to-rest linear ramps at both ends of every segment (0: piecewise constant)",
    )

    @model_validator(mode="after")
    def _ramps_fit(self) -> "OpenLoopParams":
        if not self.segments:
            raise ValueError("segments: expected at least one segment (kind: wheels, line, arc or turn)")
        for i, seg in enumerate(self.segments):
            if 2.0 * self.ramp > seg.duration + BOUNDARY_TOL:
                raise ValueError(
                    f"segments[{i}]: duration {seg.duration} s is shorter than two ramps of {self.ramp} s"
                )
        return self

    def needs(self) -> frozenset[str]:
        """A ``turn`` segment needs turning in place; a ``wheels`` segment a differential wheel pair."""
        kinds = {seg.kind for seg in self.segments}
        return frozenset(({"turn_in_place"} if "turn" in kinds else set())
                         | ({"turn_in_place", "wheel_pair"} if "wheels" in kinds else set()))


def segment_twist(seg: _Segment, *, wheel_radius: float | None, half_track: float | None) -> Twist:
    """The mean twist (v [m/s], omega [rad/s]) that covers a segment in its duration.

    line: v = length / T; arc: omega = angle / T, v = radius omega (ICR at y_R = radius); turn: v = 0;
    wheels: the differential drive's v = r (wR + wL) / 2,
    omega = r (wR - wL) / d with d = 2 b.
    """
    T = seg.duration
    if isinstance(seg, WheelsSegment):
        if wheel_radius is None or half_track is None:
            raise ValueError("open_loop: a 'wheels' segment needs a robot with wheel radius and half track")
        return wheels_to_twist(seg.left, seg.right, r=wheel_radius, b=half_track)
    if isinstance(seg, LineSegment):
        return Twist(seg.length / T, 0.0)
    if isinstance(seg, ArcSegment):
        return Twist(seg.radius * seg.angle / T, seg.angle / T)
    if isinstance(seg, TurnSegment):
        return Twist(0.0, seg.angle / T)
    raise TypeError(f"unknown segment {seg!r}")


@CONTROLLERS.register("open_loop")
class OpenLoop(Controller):
    """Replays a sequence of segments; the twist depends on time only.

    Each segment has a constant curvature, so its end pose depends only on the distance and the
    turn it covers, not on how the speed varies along it. With ``ramp = 0`` the twist is the
    segment's mean twist, piecewise constant (a step at every boundary).
    With ``ramp = tau > 0`` each segment is driven rest-to-rest: the twist rises linearly from 0
    over tau, holds a peak, falls back to 0 over tau, at the same curvature; the peak is the mean
    times T / (T - tau) so that the segment still covers its distance and turn in its duration T.
    Every boundary pose is then the same as with steps, and the command is feasible for a robot
    with bounded acceleration (peak / tau must be within the limits' a_max, alpha_max).

    Exactness on the kinematic plant. The runner holds each command for one control period h.
    Steps are exact when the boundaries fall on multiples of h. A held linear ramp integrates to
    its area minus (rise) h / 2, so a segment's rising and falling ramps cancel exactly when T and
    tau are whole multiples of h. Both need the rate limits never to act: a step needs a_max and
    alpha_max above (jump) / timestep; a ramp changes the command by (peak / tau) h per control
    period, which the limiter (applied every physics step) passes unchanged when the limits
    exceed (peak / tau) h / timestep: with control_period = timestep, when they exceed peak / tau.

    Sign convention: wheel rates positive forward (DESIGN.md); arc radius positive with the ICR
    on the robot's left; angles counter-clockwise positive; negative lengths drive backward. After
    the last segment the command is zero.
    """

    Params = OpenLoopParams
    description = "open-loop replay of wheel-speed, line, arc and turn segments"
    reference = "open-loop (trajectory-following) control: Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, ch. 3"

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        segments = self.params.segments
        self.twists = [segment_twist(s, wheel_radius=context.wheel_radius, half_track=context.half_track)
                       for s in segments]
        self.ends = []
        t = 0.0
        for seg in segments:
            t += seg.duration
            self.ends.append(t)

    def command(self, obs: Observation, t: float) -> Twist:
        k = bisect.bisect_right(self.ends, t + BOUNDARY_TOL)
        if k >= len(self.ends):
            return Twist(0.0, 0.0)
        seg = self.params.segments[k]
        start = self.ends[k] - seg.duration
        tau, T, ramp = max(t - start, 0.0), seg.duration, self.params.ramp
        mean = self.twists[k]
        if ramp == 0.0:
            return mean
        shape = (T / (T - ramp)) * min(tau / ramp, 1.0, max(T - tau, 0.0) / ramp)
        return Twist(mean.v * shape, mean.omega * shape)
