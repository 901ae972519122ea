"""Reference trajectories and geometric paths for tracking and path following.

Two kinds, each with its own registry of typed specifications picked by ``type`` in a scenario:

- :data:`PATHS` -- geometric paths for path following (Samson 1995): ``line``, ``circle`` and
  ``polyline`` (waypoints joined by tangent arcs). A path answers, for any point, the closest point
  D, the signed distance b, the path heading and the curvature mu(s).
- :data:`TRAJECTORIES` -- time-parametrized references (the reference unicycle of
  Kanayama et al. 1990): the same three paths
  travelled under a timing law s(t) (constant speed, a cubic polynomial or LSPB; Siciliano et al., ch. 4,
  "Trajectory planning"), and ``figure_eight`` (a lemniscate of Gerono). A trajectory gives
  x_r, y_r, theta_r, v_r, omega_r and their time derivatives analytically.

Conventions (DESIGN.md): SI units, angles in rad from +x counter-clockwise. Arc length s [m]
increases along the path's direction. The signed distance b [m] of a point is positive when the
point lies to the LEFT of the path (seen along its direction); the curvature mu [1/m] is positive
where the path turns left (counter-clockwise). With these signs the Frenet-frame path-following error
model (Samson 1995) reads b' = v sin(e_theta), e_theta' = omega - v cos(e_theta) mu / (1 - mu b), with
e_theta = theta - path heading.
"""

from __future__ import annotations

import difflib
import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Annotated, Any, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator

from wmrsim.kinematics import Pose, wrap_angle
from wmrsim.registry import Registry, UnknownNameError

__all__ = [
    "PATHS",
    "TRAJECTORIES",
    "CirclePath",
    "FigureEightPath",
    "FigureEightTrajectory",
    "LinePath",
    "Path",
    "PathPoint",
    "PathSample",
    "PathSpec",
    "PathTrajectory",
    "PolylinePath",
    "ReferenceSample",
    "ReferenceTrajectory",
    "TimingLaw",
    "TrajectorySpec",
    "parse_spec",
]

Point = tuple[float, float]


# ----------------------------------------------------------------------------------------------
# samples
# ----------------------------------------------------------------------------------------------
class PathPoint(NamedTuple):
    """A point of a geometric path: arc length s [m], position (x, y) [m], heading [rad], curvature [1/m]."""

    s: float
    x: float
    y: float
    heading: float
    curvature: float


class ReferenceSample(NamedTuple):
    """The reference unicycle (Kanayama et al. 1990) at time t [s].

    Pose (x, y, theta) [m, m, rad], velocities v [m/s], omega [rad/s] and their time derivatives
    dv [m/s^2], domega [rad/s^2]. The position derivatives follow from x' = v cos(theta),
    y' = v sin(theta) (see :meth:`velocity` and :meth:`acceleration`). Immutable, like
    :class:`~wmrsim.kinematics.Pose` (a NamedTuple: one is made every control period).
    """

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    dv: float
    domega: float

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.theta)

    def velocity(self) -> np.ndarray:
        """(x_r', y_r') [m/s]."""
        return self.v * np.array([math.cos(self.theta), math.sin(self.theta)])

    def acceleration(self) -> np.ndarray:
        """(x_r'', y_r'') [m/s^2] = v' (cos, sin) + v omega (-sin, cos)."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return self.dv * np.array([c, s]) + self.v * self.omega * np.array([-s, c])


@dataclass(frozen=True)
class PathSample:
    """The closest point D of the path to P and the Frenet-frame errors (Samson 1995).

    s [m] arc length of D; (x, y) [m] position of D; heading [rad] of the path at D; curvature
    mu [1/m] at D (+ turning left); b [m] signed distance of P (+ left of the path);
    heading_error e_theta [rad] = wrap(theta - heading).
    """

    s: float
    x: float
    y: float
    heading: float
    curvature: float
    b: float
    heading_error: float


# ----------------------------------------------------------------------------------------------
# geometric paths
# ----------------------------------------------------------------------------------------------
class Path(ABC):
    """A planar path parametrized by arc length s [m]."""

    #: total arc length [m] (math.inf for an unbounded line)
    length: float
    #: True when s wraps around (a circle)
    closed: bool = False

    @abstractmethod
    def at(self, s: float) -> PathPoint:
        """The path point at arc length s. Open paths continue straight beyond their ends."""

    @abstractmethod
    def signed_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(b, s) for arrays of points: signed distance b [m] (+ left) and arc length s of D."""

    def poses_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, heading) [m, m, rad] at an array of arc lengths s [m]; the values of :meth:`at`."""
        points = [self.at(float(si)) for si in np.asarray(s, dtype=float)]
        return (np.array([p.x for p in points]), np.array([p.y for p in points]),
                np.array([p.heading for p in points]))

    def project(self, x: float, y: float) -> tuple[PathPoint, float]:
        """Closest path point D of (x, y) and the signed distance b [m] (+ when (x, y) is left of the path)."""
        b, s = self.signed_distances(np.array([x], dtype=float), np.array([y], dtype=float))
        return self.at(float(s[0])), float(b[0])

    def signed_distances_near(self, x: np.ndarray, y: np.ndarray, s_near: np.ndarray,
                              window: float) -> tuple[np.ndarray, np.ndarray]:
        """(b, s) of the closest point whose arc length lies within ``window`` [m] of ``s_near`` (per point;
        modulo the length on a closed path). The default is the global closest point: right for paths
        that never come back near themselves (a line, a circle); paths that do (a polyline, the figure
        eight) restrict the search."""
        return self.signed_distances(x, y)

    def project_near(self, x: float, y: float, s_near: float, window: float) -> tuple[PathPoint, float]:
        """:meth:`project` within ``window`` [m] of arc length ``s_near``: the point D that a robot which
        was at ``s_near`` one control period ago can have reached, never one on another leg or branch."""
        b, s = self.near_one(x, y, s_near, window)
        return self.at(s), b

    def near_one(self, x: float, y: float, s_near: float, window: float) -> tuple[float, float]:
        """(b, s) of one point, :meth:`signed_distances_near`'s rule: what a controller asks every control period
        (paths may answer it in plain floats)."""
        b, s = self.signed_distances_near(np.array([x], dtype=float), np.array([y], dtype=float),
                                          np.array([s_near], dtype=float), window)
        return float(b[0]), float(s[0])

    def track(self, x: np.ndarray, y: np.ndarray, window: float, *, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(b, s) along a recorded run: s is kept continuous, each sample projected within ``window`` [m]
        of the arc length reached before it, and unwrapped on a closed path (one lap adds ``length``).

        The first sample is projected globally. Every ``stride``-th sample is tracked in turn (the window
        is the rule for how far s may move between two of them); the samples between are projected
        within ``window`` of the arc length interpolated between their neighbours.
        """
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if len(x) == 0:
            return np.zeros(0), np.zeros(0)
        length = self.length if self.closed else math.inf
        if type(self).signed_distances_near is Path.signed_distances_near:  # the global projection: all at once
            b, s = self.signed_distances(x, y)
            return b, np.unwrap(s, period=length) if math.isfinite(length) else s
        keys = np.arange(0, len(x), max(int(stride), 1))
        if keys[-1] != len(x) - 1:
            keys = np.append(keys, len(x) - 1)
        tracked = np.empty(len(keys))
        s_prev = float(self.signed_distances(x[:1], y[:1])[1][0])
        for n, k in enumerate(keys):
            s = self.near_one(float(x[k]), float(y[k]), s_prev, window)[1]
            if math.isfinite(length):  # the unwrapped value nearest the previous one
                s += length * round((s_prev - s) / length)
            tracked[n] = s_prev = s
        s_near = np.interp(np.arange(len(x)), keys, tracked)
        b, s = self.signed_distances_near(x, y, s_near, window)
        if math.isfinite(length):
            s = s + length * np.round((s_near - s) / length)
        return b, s

    def polyline(self, *, spacing: float = 0.05, s_range: tuple[float, float] | None = None) -> np.ndarray:
        """(n, 2) points along the path, at most ``spacing`` [m] apart, for drawing.

        ``s_range`` (default: the whole path) bounds the arc length; an unbounded line needs it.
        """
        lo, hi = s_range if s_range is not None else (0.0, self.length)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"an unbounded path needs a finite s_range to be drawn, got {(lo, hi)}")
        n = max(2, math.ceil((hi - lo) / spacing) + 1)
        return np.array([[p.x, p.y] for p in (self.at(s) for s in np.linspace(lo, hi, n))])


class LinePath(Path):
    """The unbounded straight line through ``start`` with direction ``heading`` [rad]; s = 0 at start."""

    closed = False
    length = math.inf

    def __init__(self, start: Point, heading: float) -> None:
        self.start = np.asarray(start, dtype=float)
        self.heading = wrap_angle(heading)
        self.direction = np.array([math.cos(heading), math.sin(heading)])
        self.normal = np.array([-self.direction[1], self.direction[0]])  # left
        self._scalars = (*self.start.tolist(), *self.direction.tolist())  # (x0, y0, cos, sin), for at()

    def at(self, s: float) -> PathPoint:
        x0, y0, c, sn = self._scalars  # the same float64 products and sums as start + s * direction
        return PathPoint(s, x0 + s * c, y0 + s * sn, self.heading, 0.0)

    def signed_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dx, dy = x - self.start[0], y - self.start[1]
        return dx * self.normal[0] + dy * self.normal[1], dx * self.direction[0] + dy * self.direction[1]

    def poses_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float)
        x, y = self.start[0] + s * self.direction[0], self.start[1] + s * self.direction[1]
        return x, y, np.full(s.shape, self.heading)

    def polyline(self, *, spacing: float = 0.05, s_range: tuple[float, float] | None = None) -> np.ndarray:
        """The two ends of the segment ``s_range`` (required: the line is unbounded)."""
        if s_range is None:
            raise ValueError("an unbounded line needs an s_range to be drawn")
        return np.array([[p.x, p.y] for p in (self.at(s_range[0]), self.at(s_range[1]))])


class CirclePath(Path):
    """A circle of ``radius`` [m] about ``center``, run counter-clockwise (direction +1) or clockwise (-1).

    s = 0 at the polar angle ``start_angle`` [rad] seen from the centre. Curvature mu = direction / R,
    b = direction (R - distance to the centre), so 1 - mu b = distance / R > 0 everywhere but the centre.
    """

    closed = True

    def __init__(self, center: Point, radius: float, *, direction: int = 1, start_angle: float = 0.0) -> None:
        if radius <= 0:
            raise ValueError(f"circle radius must be > 0 m, got {radius}")
        if direction not in (1, -1):
            raise ValueError(f"circle direction must be +1 (ccw) or -1 (cw), got {direction}")
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)
        self.direction = direction
        self.start_angle = float(start_angle)
        self.length = 2.0 * math.pi * self.radius

    def at(self, s: float) -> PathPoint:
        phi = self.start_angle + self.direction * s / self.radius
        x = self.center[0] + self.radius * math.cos(phi)
        y = self.center[1] + self.radius * math.sin(phi)
        heading = wrap_angle(phi + self.direction * 0.5 * math.pi)
        return PathPoint(s % self.length, float(x), float(y), heading, self.direction / self.radius)

    def poses_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi = self.start_angle + self.direction * np.asarray(s, dtype=float) / self.radius
        heading = np.remainder(phi + self.direction * 0.5 * math.pi + math.pi, 2.0 * math.pi) - math.pi
        return self.center[0] + self.radius * np.cos(phi), self.center[1] + self.radius * np.sin(phi), heading

    def signed_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dx, dy = x - self.center[0], y - self.center[1]
        rho = np.hypot(dx, dy)
        phi = np.arctan2(dy, dx)
        s = np.mod(self.direction * (phi - self.start_angle), 2.0 * math.pi) * self.radius
        return self.direction * (self.radius - rho), s


@dataclass(frozen=True)
class _Segment:
    """A straight piece (curvature 0) or a circular arc of a polyline, starting at arc length s0."""

    s0: float
    length: float
    start: tuple[float, float]
    heading: float
    curvature: float

    def at(self, u: float) -> tuple[float, float, float]:
        """Position and heading at local arc length u (straight pieces extrapolate)."""
        h, k = self.heading, self.curvature
        if k == 0.0:
            return self.start[0] + u * math.cos(h), self.start[1] + u * math.sin(h), h
        x = self.start[0] + (math.sin(h + k * u) - math.sin(h)) / k
        y = self.start[1] - (math.cos(h + k * u) - math.cos(h)) / k
        return x, y, h + k * u

    def closest(self, x: float, y: float, lo: float, hi: float) -> tuple[float, float, float]:
        """:meth:`arc_distances` (or a line's foot) for one point in plain floats, the local arc length
        searched within [lo, hi] [m]: (distance, signed b, local u)."""
        h, k = self.heading, self.curvature
        if k == 0.0:
            c, sn = math.cos(h), math.sin(h)
            dx, dy = x - self.start[0], y - self.start[1]
            u = min(max(dx * c + dy * sn, lo), hi)
            ex, ey = dx - u * c, dy - u * sn
            return math.hypot(ex, ey), -sn * ex + c * ey, u
        radius, sign = 1.0 / abs(k), math.copysign(1.0, k)
        cx = self.start[0] - sign * radius * math.sin(h)
        cy = self.start[1] + sign * radius * math.cos(h)
        phi0 = math.atan2(self.start[1] - cy, self.start[0] - cx)
        a, e = lo / radius, hi / radius
        middle = 0.5 * (a + e)
        rel = (sign * (math.atan2(y - cy, x - cx) - phi0) - middle + math.pi) % (2.0 * math.pi)
        rel = min(max(rel - math.pi + middle, a), e)
        ex = x - (cx + radius * math.cos(phi0 + sign * rel))
        ey = y - (cy + radius * math.sin(phi0 + sign * rel))
        tangent = h + sign * rel
        return math.hypot(ex, ey), -math.sin(tangent) * ex + math.cos(tangent) * ey, rel * radius

    def arc_distances(self, x: np.ndarray, y: np.ndarray, lo: Any = None,
                      hi: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distance to the closest point of this arc, signed b, local u) for point arrays; ``lo``, ``hi``
        [m] (scalars or per point, default the whole arc) bound the local arc length searched."""
        h, k = self.heading, self.curvature
        radius, sign = 1.0 / abs(k), math.copysign(1.0, k)
        # the centre lies to the left (k > 0) or right (k < 0) of the start tangent
        cx = self.start[0] - sign * radius * math.sin(h)
        cy = self.start[1] + sign * radius * math.cos(h)
        phi0 = math.atan2(self.start[1] - cy, self.start[0] - cx)
        a = 0.0 if lo is None else np.asarray(lo) / radius
        e = self.length / radius if hi is None else np.asarray(hi) / radius
        middle = 0.5 * (a + e)
        # angle travelled from the start, wrapped to within pi of the searched part's middle, then clamped
        rel = np.mod(sign * (np.arctan2(y - cy, x - cx) - phi0) - middle + math.pi, 2.0 * math.pi)
        rel = np.clip(rel - math.pi + middle, a, e)
        ex = x - (cx + radius * np.cos(phi0 + sign * rel))
        ey = y - (cy + radius * np.sin(phi0 + sign * rel))
        tangent = h + sign * rel
        return np.hypot(ex, ey), -np.sin(tangent) * ex + np.cos(tangent) * ey, rel * radius


class PolylinePath(Path):
    """Waypoints joined by straight lines, each corner rounded by a tangent arc of ``radius`` [m].

    ``radius = 0`` keeps sharp corners (the heading jumps there). The curvature is piecewise
    constant: 0 on the lines, +-1/radius on the arcs.

    Topology: a polyline whose last waypoint is its first (or built with ``closed=True``, which
    joins the last waypoint back to the first) is a loop: its arc length wraps at ``length``, the
    corner at the first waypoint is rounded too (its arc ends the lap, so s = 0 lies where the first
    leg's straight begins) and it has no ends. An open polyline continues straight beyond its first
    and last waypoints, so every point has a perpendicular foot and a sign; s < 0 and s > ``length``
    lie on those extensions, which are not part of the path (progress does not count there).
    """

    #: points per block in the vectorized distance computation (bounds memory to ~block x segments)
    _BLOCK = 2048
    #: first and last waypoints closer than this [m] close the polyline
    _CLOSING = 1e-9

    def __init__(self, waypoints: list[Point] | np.ndarray, radius: float = 0.0, *, closed: bool = False) -> None:
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("a polyline needs at least two waypoints [x, y]")
        ends_meet = len(pts) > 2 and bool(np.hypot(*(pts[-1] - pts[0])) <= self._CLOSING)
        if closed and not ends_meet:
            pts = np.vstack([pts, pts[:1]])
        self.closed = closed = closed or ends_meet
        if closed and len(pts) < 4:
            raise ValueError("a closed polyline needs at least three distinct waypoints")
        legs = np.diff(pts, axis=0)
        lengths = np.hypot(legs[:, 0], legs[:, 1])
        if np.any(lengths <= 0):
            raise ValueError("polyline waypoints must be distinct (a leg has zero length)")
        headings = np.arctan2(legs[:, 1], legs[:, 0])
        # tangent-arc set-back at each corner: t = radius tan(|turn| / 2); a loop's corner n - 1 is at
        # its first waypoint, between the last leg and the first
        n_corners = len(headings) if closed else len(headings) - 1
        turns = [wrap_angle(headings[(i + 1) % len(headings)] - headings[i]) for i in range(n_corners)]
        setback = [radius * math.tan(0.5 * abs(a)) for a in turns]
        first_in = setback[-1] if closed else 0.0
        for i, leg_len in enumerate(lengths):
            needed = (setback[i - 1] if i > 0 else first_in) + (setback[i] if i < len(setback) else 0.0)
            if needed > leg_len + 1e-12:
                raise ValueError(
                    f"polyline leg {i} ({leg_len:.3g} m) is too short for corner arcs of radius {radius} m "
                    f"(they need {needed:.3g} m); use a smaller radius"
                )
        segments: list[_Segment] = []
        s = 0.0
        for i, leg_len in enumerate(lengths):
            direction = np.array([math.cos(headings[i]), math.sin(headings[i])])
            back_in = setback[i - 1] if i > 0 else first_in
            back_out = setback[i] if i < len(setback) else 0.0
            straight = leg_len - back_in - back_out
            if straight > 0.0:
                start = pts[i] + back_in * direction
                segments.append(_Segment(s, straight, (float(start[0]), float(start[1])), float(headings[i]), 0.0))
                s += straight
            if back_out > 0.0:
                arc_start = pts[i + 1] - back_out * direction
                arc_len = abs(turns[i]) * radius
                segments.append(_Segment(s, arc_len, (float(arc_start[0]), float(arc_start[1])),
                                         float(headings[i]), math.copysign(1.0 / radius, turns[i])))
                s += arc_len
        self.waypoints, self.radius = pts, float(radius)
        self.segments = segments
        self.length = s
        self._starts_s = np.array([seg.s0 for seg in segments])
        lines = [seg for seg in segments if seg.curvature == 0.0]
        self._line_s0 = np.array([seg.s0 for seg in lines])
        self._line_len = np.array([seg.length for seg in lines])
        self._line_start = np.array([seg.start for seg in lines]).reshape(-1, 2)
        self._line_dir = np.array([[math.cos(seg.heading), math.sin(seg.heading)] for seg in lines]).reshape(-1, 2)
        self._arcs = [seg for seg in segments if seg.curvature != 0.0]
        # an open path's ends extrapolate: the first piece has no lower clamp, the last no upper clamp
        self._low = np.where((self._line_s0 == 0.0) & (not closed), -np.inf, 0.0)
        self._high = np.where(np.isclose(self._line_s0 + self._line_len, s) & (not closed), np.inf, self._line_len)

    def at(self, s: float) -> PathPoint:
        if self.closed:
            s = float(s % self.length)
        i = int(np.searchsorted(self._starts_s, s, side="right")) - 1
        seg = self.segments[min(max(i, 0), len(self.segments) - 1)]
        u = s - seg.s0
        if seg.curvature != 0.0:
            u = min(max(u, 0.0), seg.length)
        x, y, heading = seg.at(u)
        return PathPoint(s, float(x), float(y), wrap_angle(heading), seg.curvature)

    def signed_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        best = np.full(x.shape, np.inf)
        b = np.zeros(x.shape)
        s = np.zeros(x.shape)
        if len(self._line_s0):
            for lo in range(0, len(x), self._BLOCK):
                sl = slice(lo, lo + self._BLOCK)
                dx = x[sl, None] - self._line_start[None, :, 0]
                dy = y[sl, None] - self._line_start[None, :, 1]
                u = np.clip(dx * self._line_dir[:, 0] + dy * self._line_dir[:, 1], self._low, self._high)
                ex, ey = dx - u * self._line_dir[:, 0], dy - u * self._line_dir[:, 1]
                dist = np.hypot(ex, ey)
                j = np.argmin(dist, axis=1)
                rows = np.arange(len(j))
                best[sl] = dist[rows, j]
                b[sl] = -self._line_dir[j, 1] * ex[rows, j] + self._line_dir[j, 0] * ey[rows, j]
                s[sl] = self._line_s0[j] + u[rows, j]
        for arc in self._arcs:
            dist, signed, u = arc.arc_distances(x, y)
            closer = dist < best
            best = np.where(closer, dist, best)
            b = np.where(closer, signed, b)
            s = np.where(closer, arc.s0 + u, s)
        return b, s

    def signed_distances_near(self, x: np.ndarray, y: np.ndarray, s_near: np.ndarray,
                              window: float) -> tuple[np.ndarray, np.ndarray]:
        """Each piece clamped to the part of it within ``window`` of ``s_near`` (on a loop, of s_near and
        its copies one lap before and after); the extensions of an open path are searched too."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        s_near = np.broadcast_to(np.asarray(s_near, dtype=float), x.shape)
        if self.closed:  # within the lap, [0, length); the shifts below look one lap either side
            s_near = np.mod(s_near, self.length)
        best = np.full(x.shape, np.inf)
        b, s = np.zeros(x.shape), np.zeros(x.shape)
        first, last = float(np.min(s_near)) - window, float(np.max(s_near)) + window  # every window lies inside
        for shift in ((-self.length, 0.0, self.length) if self.closed else (0.0,)):
            centre = s_near + shift
            for seg, low, high in self._pieces:
                if seg.s0 + high < first + shift or seg.s0 + low > last + shift:
                    continue  # no point's window reaches this piece
                lo = np.maximum(low, centre - window - seg.s0)
                hi = np.minimum(high, centre + window - seg.s0)
                inside = lo <= hi
                if not inside.any():
                    continue
                lo, hi = np.where(inside, lo, 0.0), np.where(inside, hi, 0.0)
                if seg.curvature == 0.0:
                    c, sn = math.cos(seg.heading), math.sin(seg.heading)
                    dx, dy = x - seg.start[0], y - seg.start[1]
                    u = np.clip(dx * c + dy * sn, lo, hi)
                    ex, ey = dx - u * c, dy - u * sn
                    dist, signed = np.hypot(ex, ey), -sn * ex + c * ey
                else:
                    dist, signed, u = seg.arc_distances(x, y, lo, hi)
                closer = inside & (dist < best)
                best = np.where(closer, dist, best)
                b = np.where(closer, signed, b)
                s = np.where(closer, seg.s0 + u, s)
        return b, np.mod(s, self.length) if self.closed else s

    def project(self, x: float, y: float) -> tuple[PathPoint, float]:
        """:meth:`signed_distances` for one point in plain floats (a controller asks it every period):
        the lines first, then the arcs, the first closest piece kept."""
        best, b, s = math.inf, 0.0, 0.0
        for seg, low, high in self._global_pieces:
            dist, signed, u = seg.closest(x, y, low, high)
            if dist < best:
                best, b, s = dist, signed, seg.s0 + u
        return self.at(s), b

    def near_one(self, x: float, y: float, s_near: float, window: float) -> tuple[float, float]:
        """:meth:`signed_distances_near` for one point in plain floats."""
        if self.closed:
            s_near = s_near % self.length
        best, b, s = math.inf, 0.0, 0.0
        for shift in ((-self.length, 0.0, self.length) if self.closed else (0.0,)):
            centre = s_near + shift
            for seg, low, high in self._pieces:
                lo, hi = max(low, centre - window - seg.s0), min(high, centre + window - seg.s0)
                if lo > hi:
                    continue
                dist, signed, u = seg.closest(x, y, lo, hi)
                if dist < best:
                    best, b, s = dist, signed, seg.s0 + u
        return b, s % self.length if self.closed else s

    @functools.cached_property
    def _global_pieces(self) -> list[tuple[_Segment, float, float]]:
        """The lines with :meth:`signed_distances`' bounds, then the arcs whole: its search order."""
        lines = [seg for seg in self.segments if seg.curvature == 0.0]
        return [*((seg, float(lo), float(hi)) for seg, lo, hi in zip(lines, self._low, self._high)),
                *((arc, 0.0, arc.length) for arc in self._arcs)]

    @functools.cached_property
    def _pieces(self) -> list[tuple[_Segment, float, float]]:
        """Each segment with its local arc-length range (an open path's end lines extend to +-inf)."""
        last = len(self.segments) - 1
        return [(seg, -math.inf if i == 0 and not self.closed and seg.curvature == 0.0 else 0.0,
                 math.inf if i == last and not self.closed and seg.curvature == 0.0 else seg.length)
                for i, seg in enumerate(self.segments)]


# ----------------------------------------------------------------------------------------------
# timing laws s(t) (Siciliano et al., ch. 4 "Trajectory planning"; Spong et al., LSPB)
# ----------------------------------------------------------------------------------------------
class TimingLaw(ABC):
    """A scalar timing law s(t) [m]: returns (s, s', s'') at time t [s]."""

    @abstractmethod
    def __call__(self, t: float) -> tuple[float, float, float]: ...

    def positions(self, t: np.ndarray) -> np.ndarray:
        """s(t) [m] at an array of times t [s]."""
        return np.array([self(float(ti))[0] for ti in np.asarray(t, dtype=float)])


class ConstantSpeed(TimingLaw):
    """s = s0 + speed t."""

    def __init__(self, speed: float, s0: float = 0.0) -> None:
        self.speed, self.s0 = speed, s0

    def __call__(self, t: float) -> tuple[float, float, float]:
        return self.s0 + self.speed * t, self.speed, 0.0

    def positions(self, t: np.ndarray) -> np.ndarray:
        return self.s0 + self.speed * np.asarray(t, dtype=float)


class CubicTiming(TimingLaw):
    """Cubic polynomial from rest to rest: s = s0 + D (3 tau^2 - 2 tau^3), tau = t / T (Siciliano et al., ch. 4).

    The cubic with s(0) = s0, s(T) = s0 + D and s'(0) = s'(T) = 0. Holds s0 before 0 and s0 + D after T.
    """

    def __init__(self, distance: float, duration: float, s0: float = 0.0) -> None:
        self.distance, self.duration, self.s0 = distance, duration, s0

    def __call__(self, t: float) -> tuple[float, float, float]:
        D, T = self.distance, self.duration
        tau = min(max(t / T, 0.0), 1.0)
        inside = 0.0 < t < T
        s = self.s0 + D * (3.0 * tau**2 - 2.0 * tau**3)
        ds = D * (6.0 * tau - 6.0 * tau**2) / T if inside else 0.0
        dds = D * (6.0 - 12.0 * tau) / T**2 if inside else 0.0
        return s, ds, dds


class LSPBTiming(TimingLaw):
    """Linear segment with parabolic blends, rest to rest (LSPB; trapezoidal velocity profile).

    Accelerate at a = V / t_b for t_b = T - D / V, cruise at V, decelerate at -a. Needs
    D / T < V <= 2 D / T (V = 2 D / T is the bang-bang profile with no cruise).
    """

    def __init__(self, distance: float, duration: float, cruise_speed: float, s0: float = 0.0) -> None:
        D, T, V = distance, duration, cruise_speed
        if not (abs(D) / T < abs(V) <= 2.0 * abs(D) / T + 1e-12) or D * V < 0:
            raise ValueError(
                f"LSPB needs distance/duration < cruise_speed <= 2 distance/duration with the sign of the "
                f"distance: got distance={D} m, duration={T} s, cruise_speed={V} m/s "
                f"(allowed ({abs(D) / T:.4g}, {2 * abs(D) / T:.4g}] m/s)"
            )
        self.distance, self.duration, self.cruise_speed, self.s0 = D, T, V, s0
        self.blend = T - D / V
        self.accel = V / self.blend

    def __call__(self, t: float) -> tuple[float, float, float]:
        D, T, V, tb, a = self.distance, self.duration, self.cruise_speed, self.blend, self.accel
        if t <= 0.0:
            return self.s0, 0.0, 0.0
        if t < tb:
            return self.s0 + 0.5 * a * t * t, a * t, a
        if t <= T - tb:
            return self.s0 + 0.5 * a * tb * tb + V * (t - tb), V, 0.0
        if t < T:
            rest = T - t
            return self.s0 + D - 0.5 * a * rest * rest, a * rest, -a
        return self.s0 + D, 0.0, 0.0


# ----------------------------------------------------------------------------------------------
# time-parametrized references
# ----------------------------------------------------------------------------------------------
class ReferenceTrajectory(ABC):
    """A reference unicycle q_r(t), v_r(t) (Kanayama et al. 1990)."""

    @abstractmethod
    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""

    @abstractmethod
    def trace(self) -> Path:
        """The geometric path the reference runs along (for cross-track errors and drawing)."""

    def poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_r, y_r, theta_r) [m, m, rad] at an array of times t [s], for scoring a recorded run.

        The same values as :meth:`sample` at each time; subclasses may vectorise it.
        """
        samples = [self.sample(float(ti)) for ti in np.asarray(t, dtype=float)]
        return (np.array([r.x for r in samples]), np.array([r.y for r in samples]),
                np.array([r.theta for r in samples]))


class PathTrajectory(ReferenceTrajectory):
    """A geometric path run under a timing law: q_r(t) = path(s(t)).

    theta_r = path heading, v_r = s', omega_r = mu s', v_r' = s'', omega_r' = mu s''
    (the curvature is piecewise constant on lines and arcs, so mu' = 0 between joints).
    """

    def __init__(self, path: Path, timing: TimingLaw) -> None:
        self.path, self.timing = path, timing

    def sample(self, t: float) -> ReferenceSample:
        s, ds, dds = self.timing(t)
        p = self.path.at(s)
        return ReferenceSample(t, p.x, p.y, p.heading, ds, p.curvature * ds, dds, p.curvature * dds)

    def trace(self) -> Path:
        return self.path

    def poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.path.poses_at(self.timing.positions(t))


class FigureEightPath(Path):
    """Lemniscate of Gerono p(phi) = c + (A sin(phi), (A/2) sin(2 phi)), phi in [0, 2 pi), as a closed path.

    Arc length comes from a fine table of s(phi); the closest point of a query point q is found
    from the nearest of 256 samples on each lobe, refined by Newton's method on
    (p(phi) - q) . p'(phi) = 0; the nearer of the two results wins, so distances are exact to rounding. Curvature mu = (x' y'' - y' x'') / |p'|^3.
    """

    closed = True
    _TABLE = 4097
    _COARSE = 512

    def __init__(self, center: Point, size: float) -> None:
        self.center = np.asarray(center, dtype=float)
        self.size = float(size)
        phi = np.linspace(0.0, 2.0 * math.pi, self._TABLE)
        speed = np.hypot(*self.d1(phi))
        self._phi = phi
        self._s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(phi))])
        self.length = float(self._s[-1])
        # the table over three laps (-1, 0, 1), so one interp covers a window across the lap's ends
        self._s_unwrapped = np.concatenate([self._s[:-1] - self.length, self._s[:-1], self._s + self.length])
        self._phi_unwrapped = np.concatenate([phi[:-1] - 2.0 * math.pi, phi[:-1], phi + 2.0 * math.pi])
        coarse = np.linspace(0.0, 2.0 * math.pi, self._COARSE, endpoint=False)
        self._coarse_phi = coarse
        self._coarse_p = np.column_stack(self.p(coarse))

    def p(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A = self.size
        return self.center[0] + A * np.sin(phi), self.center[1] + 0.5 * A * np.sin(2.0 * phi)

    def d1(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A = self.size
        return A * np.cos(phi), A * np.cos(2.0 * phi)

    def d2(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A = self.size
        return -A * np.sin(phi), -2.0 * A * np.sin(2.0 * phi)

    def at(self, s: float) -> PathPoint:
        s = s % self.length
        phi = float(np.interp(s, self._s, self._phi))
        x, y = self.p(phi)
        dx, dy = self.d1(phi)
        ddx, ddy = self.d2(phi)
        curvature = (dx * ddy - dy * ddx) / math.hypot(dx, dy) ** 3
        return PathPoint(s, float(x), float(y), math.atan2(dy, dx), float(curvature))

    def _refine(self, phi: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Newton steps on (p(phi) - q) . p'(phi) = 0 from the starting parameters ``phi``."""
        for _ in range(6):
            px, py = self.p(phi)
            dx, dy = self.d1(phi)
            ddx, ddy = self.d2(phi)
            ex, ey = px - x, py - y
            hess = dx * dx + dy * dy + ex * ddx + ey * ddy
            phi = phi - (ex * dx + ey * dy) / np.where(hess > 1e-12, hess, 1e-12)
        return phi

    def signed_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        # one start per lobe (right: phi in [-pi/2, pi/2), left: the rest): both branches pass
        # through the crossing, and a single nearest sample there may lie on the wrong one
        lobe = np.cos(self._coarse_phi) >= 0.0
        best_phi, best_d2 = np.zeros(x.shape), np.full(x.shape, np.inf)
        for part in (lobe, ~lobe):
            phi0 = np.empty(x.shape)
            coarse_phi, coarse_p = self._coarse_phi[part], self._coarse_p[part]
            for lo in range(0, len(x), 2048):
                sl = slice(lo, lo + 2048)
                d2 = (x[sl, None] - coarse_p[:, 0]) ** 2 + (y[sl, None] - coarse_p[:, 1]) ** 2
                phi0[sl] = coarse_phi[np.argmin(d2, axis=1)]
            phi = self._refine(phi0, x, y)
            px, py = self.p(phi)
            d2 = (px - x) ** 2 + (py - y) ** 2
            closer = d2 < best_d2
            best_phi, best_d2 = np.where(closer, phi, best_phi), np.where(closer, d2, best_d2)
        return self._signed(best_phi, x, y)

    def _signed(self, phi: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(b, s) of the points (x, y) whose closest parameter is ``phi``."""
        px, py = self.p(phi)
        dx, dy = self.d1(phi)
        b = (dx * (y - py) - dy * (x - px)) / np.hypot(dx, dy)
        s = np.interp(np.mod(phi, 2.0 * math.pi), self._phi, self._s)
        return b, s

    def signed_distances_near(self, x: np.ndarray, y: np.ndarray, s_near: np.ndarray,
                              window: float) -> tuple[np.ndarray, np.ndarray]:
        """The nearest of 33 samples within ``window`` of ``s_near``, refined by Newton's method and kept
        inside the window: at the crossing the branch the point came along is kept."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        s_near = np.broadcast_to(np.asarray(s_near, dtype=float), x.shape)
        offsets = np.linspace(-window, window, 33)
        local = np.mod(s_near, self.length)  # in [0, length)
        # the parameter phi of every sample (unwrapped through the lap's ends)
        def phi_of(s: np.ndarray) -> np.ndarray:
            lap = np.floor(s / self.length)
            return np.interp(s - lap * self.length, self._s, self._phi) + 2.0 * math.pi * lap
        grid = phi_of(local[:, None] + offsets[None, :])
        px, py = self.p(grid)
        nearest = np.argmin((px - x[:, None]) ** 2 + (py - y[:, None]) ** 2, axis=1)
        rows = np.arange(len(x))
        lo, hi = grid[:, 0], grid[:, -1]
        phi = np.clip(self._refine(grid[rows, nearest], x, y), lo, hi)
        return self._signed(phi, x, y)

    def near_one(self, x: float, y: float, s_near: float, window: float) -> tuple[float, float]:
        """:meth:`signed_distances_near` for one point: the 33 samples in one numpy pass, Newton's
        steps and the signed distance in plain floats (a tenth of the array form's time: this runs every
        control period)."""
        grid = np.interp(np.mod(s_near, self.length) + np.linspace(-window, window, 33), self._s_unwrapped,
                         self._phi_unwrapped)
        px, py = self.p(grid)
        k = int(np.argmin((px - x) ** 2 + (py - y) ** 2))
        lo, hi, phi = float(grid[0]), float(grid[-1]), float(grid[k])
        A, cx, cy = self.size, float(self.center[0]), float(self.center[1])
        for _ in range(6):  # _refine
            s1, c1, s2, c2 = math.sin(phi), math.cos(phi), math.sin(2.0 * phi), math.cos(2.0 * phi)
            ex, ey = cx + A * s1 - x, cy + 0.5 * A * s2 - y
            dx, dy = A * c1, A * c2
            hess = dx * dx + dy * dy + ex * (-A * s1) + ey * (-2.0 * A * s2)
            phi = phi - (ex * dx + ey * dy) / (hess if hess > 1e-12 else 1e-12)
        phi = min(max(phi, lo), hi)
        px1, py1 = cx + A * math.sin(phi), cy + 0.5 * A * math.sin(2.0 * phi)
        dx, dy = A * math.cos(phi), A * math.cos(2.0 * phi)
        b = (dx * (y - py1) - dy * (x - px1)) / math.hypot(dx, dy)
        return b, float(np.interp(phi % (2.0 * math.pi), self._phi, self._s))


class FigureEightTrajectory(ReferenceTrajectory):
    """Lemniscate of Gerono: x = cx + A sin(phi), y = cy + (A/2) sin(2 phi), phi = 2 pi t / T + phase.

    It starts (phase 0) at the centre heading 45 degrees and runs the right lobe clockwise first.
    Its speed v = A Omega sqrt(cos^2 phi + cos^2 2phi) (Omega = 2 pi / T) never vanishes: it lies
    in [A Omega, sqrt(2) A Omega]. Its tightest turns have radius 0.209 A (curvature 4.79 / A).
    From the analytic derivatives of (x, y):
      theta = atan2(y', x'), v = |(x', y')|, omega = (x' y'' - y' x'') / v^2,
      v' = (x' x'' + y' y'') / v, omega' = (x' y''' - y' x''') / v^2 - 2 omega v' / v.
    """

    def __init__(self, center: Point, size: float, period: float, phase: float = 0.0) -> None:
        self.center = np.asarray(center, dtype=float)
        self.size, self.period, self.phase = float(size), float(period), float(phase)
        self.rate = 2.0 * math.pi / self.period

    def derivatives(self, t: float) -> tuple[np.ndarray, ...]:
        """(p, p', p'', p''') of the position [m, m/s, m/s^2, m/s^3]."""
        A, W = self.size, self.rate
        phi = W * t + self.phase
        s1, c1, s2, c2 = math.sin(phi), math.cos(phi), math.sin(2 * phi), math.cos(2 * phi)
        p = self.center + np.array([A * s1, 0.5 * A * s2])
        d1 = np.array([A * W * c1, A * W * c2])
        d2 = np.array([-A * W**2 * s1, -2.0 * A * W**2 * s2])
        d3 = np.array([-A * W**3 * c1, -4.0 * A * W**3 * c2])
        return p, d1, d2, d3

    def sample(self, t: float) -> ReferenceSample:
        p, d1, d2, d3 = self.derivatives(t)
        v = math.hypot(d1[0], d1[1])
        omega = (d1[0] * d2[1] - d1[1] * d2[0]) / v**2
        dv = (d1[0] * d2[0] + d1[1] * d2[1]) / v
        domega = (d1[0] * d3[1] - d1[1] * d3[0]) / v**2 - 2.0 * omega * dv / v
        return ReferenceSample(t, float(p[0]), float(p[1]), math.atan2(d1[1], d1[0]), v, omega, dv, domega)

    def trace(self) -> Path:
        return FigureEightPath(self.center, self.size)

    def poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_r, y_r, theta_r) at an array of times t [s], vectorised (theta_r = atan2(y', x'))."""
        A, W = self.size, self.rate
        phi = W * np.asarray(t, dtype=float) + self.phase
        x = self.center[0] + A * np.sin(phi)
        y = self.center[1] + 0.5 * A * np.sin(2.0 * phi)
        return x, y, np.arctan2(A * W * np.cos(2.0 * phi), A * W * np.cos(phi))


# ----------------------------------------------------------------------------------------------
# typed specifications (scenario YAML) and registries
# ----------------------------------------------------------------------------------------------
class _Spec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def _point(value: Any) -> Point:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise ValueError(f"expected a point [x, y] (m), got {value!r}")
    return float(value[0]), float(value[1])


#: a point [x, y] (m) as written in YAML, validated by :func:`_point`
YamlPoint = Annotated[Point, BeforeValidator(_point)]


class ConstantSpeedSpec(_Spec):
    type: Literal["constant"] = "constant"
    speed: float = Field(0.3, description="path speed v_r [m/s] (negative runs the path backward)")
    s0: float = Field(0.0, description="arc length [m] at t = 0")

    def build(self) -> TimingLaw:
        return ConstantSpeed(self.speed, self.s0)


class CubicSpec(_Spec):
    type: Literal["cubic"] = "cubic"
    distance: float = Field(description="arc length [m] travelled from rest to rest")
    duration: float = Field(gt=0, description="time [s] the move takes")
    s0: float = Field(0.0, description="arc length [m] at t = 0")

    def build(self) -> TimingLaw:
        return CubicTiming(self.distance, self.duration, self.s0)


class LSPBSpec(_Spec):
    type: Literal["lspb"] = "lspb"
    distance: float = Field(description="arc length [m] travelled from rest to rest")
    duration: float = Field(gt=0, description="time [s] the move takes")
    cruise_speed: float = Field(description="speed [m/s] of the linear segment, in (D/T, 2D/T]")
    s0: float = Field(0.0, description="arc length [m] at t = 0")

    @model_validator(mode="after")
    def _feasible(self) -> LSPBSpec:
        LSPBTiming(self.distance, self.duration, self.cruise_speed)  # raises with the allowed range
        return self

    def build(self) -> TimingLaw:
        return LSPBTiming(self.distance, self.duration, self.cruise_speed, self.s0)


TimingSpec = Annotated[ConstantSpeedSpec | CubicSpec | LSPBSpec, Field(discriminator="type")]


class PathSpec(_Spec):
    """Base of the geometric-path specifications (registry :data:`PATHS`)."""

    def build_path(self) -> Path:
        raise NotImplementedError


class TrajectorySpec(_Spec):
    """Base of the trajectory specifications (registry :data:`TRAJECTORIES`)."""

    def build(self) -> ReferenceTrajectory:
        raise NotImplementedError


PATHS: Registry[type[PathSpec]] = Registry("path")
TRAJECTORIES: Registry[type[TrajectorySpec]] = Registry("reference trajectory")


class LineSpec(PathSpec):
    start: YamlPoint = Field((0.0, 0.0), description="a point [x, y] on the line (s = 0) [m]")
    heading: float = Field(0.0, description="direction of the line [rad]")

    def build_path(self) -> Path:
        return LinePath(self.start, self.heading)


class CircleSpec(PathSpec):
    center: YamlPoint = Field((0.0, 0.0), description="centre [x, y] [m]")
    radius: float = Field(1.0, gt=0, description="radius [m]")
    direction: Literal["ccw", "cw"] = Field("ccw", description="counter-clockwise or clockwise")
    start_angle: float = Field(-0.5 * math.pi, description="polar angle [rad] of s = 0 seen from the centre")

    def build_path(self) -> Path:
        return CirclePath(self.center, self.radius, direction=1 if self.direction == "ccw" else -1,
                          start_angle=self.start_angle)


class PolylineSpec(PathSpec):
    waypoints: tuple[Point, ...] = Field(min_length=2, description="waypoints [[x, y], ...] [m]")
    radius: float = Field(0.0, ge=0, description="radius [m] of the tangent arcs at the corners")
    closed: bool = Field(False, description="a loop: the last waypoint joins the first (also when they coincide)")

    @field_validator("waypoints", mode="before")
    @classmethod
    def _points(cls, value: Any) -> tuple[Point, ...]:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"expected a list of points [[x, y], ...], got {value!r}")  # noqa: TRY004 (pydantic wants ValueError)
        return tuple(_point(v) for v in value)

    @model_validator(mode="after")
    def _buildable(self) -> PolylineSpec:
        self.build_path()  # raises on short legs / duplicate points
        return self

    def build_path(self) -> Path:
        return PolylinePath(list(self.waypoints), self.radius, closed=self.closed)


class _Timed(TrajectorySpec):
    timing: TimingSpec = Field(default_factory=ConstantSpeedSpec, description="timing law s(t)")

    def build(self) -> ReferenceTrajectory:
        return PathTrajectory(self.build_path(), self.timing.build())  # type: ignore[attr-defined]


class FigureEightPathSpec(PathSpec):
    center: YamlPoint = Field((0.0, 0.0), description="centre (crossing point) [x, y] [m]")
    size: float = Field(1.5, gt=0, description="half-width A [m]; the tightest turns have radius 0.209 A")

    def build_path(self) -> Path:
        return FigureEightPath(self.center, self.size)


PATHS.register("line")(LineSpec)
PATHS.register("circle")(CircleSpec)
PATHS.register("polyline")(PolylineSpec)
PATHS.register("figure_eight")(FigureEightPathSpec)


@TRAJECTORIES.register("line")
class LineTrajectorySpec(_Timed, LineSpec):
    """The line run under a timing law."""


@TRAJECTORIES.register("circle")
class CircleTrajectorySpec(_Timed, CircleSpec):
    """The circle run under a timing law."""


@TRAJECTORIES.register("polyline")
class PolylineTrajectorySpec(_Timed, PolylineSpec):
    """The polyline with arcs run under a timing law."""


@TRAJECTORIES.register("figure_eight")
class FigureEightSpec(TrajectorySpec):
    center: YamlPoint = Field((0.0, 0.0), description="centre (crossing point) [x, y] [m]")
    size: float = Field(1.5, gt=0, description="half-width A [m]; the tightest turns have radius 0.209 A")
    period: float = Field(40.0, gt=0, description="time [s] for one full figure eight")
    phase: float = Field(0.0, description="phase [rad] at t = 0")

    def build(self) -> ReferenceTrajectory:
        return FigureEightTrajectory(self.center, self.size, self.period, self.phase)


def parse_spec(registry: Registry[Any], value: Any) -> Any:
    """Validate ``{type: NAME, ...}`` against the spec registered as NAME.

    Raises ValueError with the nested key path of every problem (the scenario loader prefixes the
    outer key path and the file).
    """
    if isinstance(value, BaseModel):
        return value
    if not isinstance(value, dict) or "type" not in value:
        raise ValueError(f"expected a mapping with a 'type' (one of: {', '.join(registry.names())}), got {value!r}")
    try:
        cls = registry.get(value["type"])
    except UnknownNameError as exc:
        raise ValueError(str(exc)) from None
    try:
        return cls(**{k: v for k, v in value.items() if k != "type"})
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            parts = [str(p) for p in err["loc"] if p not in ("constant", "cubic", "lspb")]
            loc = ".".join(parts)
            msg = err["msg"].removeprefix("Value error, ")
            given = f" (got {err['input']!r})" if err["type"] not in ("missing", "value_error") and "input" in err else ""
            if err["type"] == "extra_forbidden":
                known = [k for k in (cls.model_fields if len(parts) == 1 else ()) if k != "type"]
                close = difflib.get_close_matches(parts[-1], known, n=1)
                msg = "unknown key" + (f" (did you mean {close[0]!r}?)" if close else "")
                msg += f"; expected one of: {', '.join(known)}" if known else ""
                given = ""
            problems.append(f"{loc + ': ' if loc else ''}{msg}{given}")
        raise ValueError(f"{value['type']}: " + "; ".join(problems)) from None
