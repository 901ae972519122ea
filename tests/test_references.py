"""References: analytic derivatives against finite differences, curvature, projections, timing laws."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmrsim
from wmrsim.references import (
    PATHS,
    TRAJECTORIES,
    CirclePath,
    ConstantSpeed,
    CubicTiming,
    FigureEightPath,
    FigureEightTrajectory,
    LinePath,
    LSPBTiming,
    PathTrajectory,
    PolylinePath,
    parse_spec,
)

H = 1e-5  # finite-difference step [s]


def _trajectories() -> dict[str, object]:
    polyline = PolylinePath([(0, 0), (2, 0), (2, 2), (0, 3)], radius=0.5)
    return {
        "line": PathTrajectory(LinePath((1.0, -2.0), 0.7), ConstantSpeed(0.4, s0=0.3)),
        "circle_ccw": PathTrajectory(CirclePath((0.5, 0.2), 1.3, direction=1, start_angle=0.4), ConstantSpeed(0.3)),
        "circle_cw_cubic": PathTrajectory(CirclePath((0, 0), 0.8, direction=-1), CubicTiming(3.0, 12.0)),
        "line_lspb": PathTrajectory(LinePath((0, 0), -2.0), LSPBTiming(4.0, 12.0, 0.45)),
        "polyline": PathTrajectory(polyline, ConstantSpeed(0.25)),
        "figure_eight": FigureEightTrajectory((0.3, -0.1), 1.5, 30.0, phase=0.2),
    }


def _times(name: str) -> np.ndarray:
    # stay clear of the polyline's joints (the curvature steps there) and the LSPB blend switches
    if name == "polyline":
        return np.array([1.0, 7.3, 10.0, 14.5])
    if name == "line_lspb":
        return np.array([1.0, 2.5, 6.0, 10.0, 11.5])
    return np.array([0.5, 3.7, 9.1, 17.2, 23.3])


@pytest.mark.parametrize("name", list(_trajectories()))
def test_analytic_derivatives_match_finite_differences(name: str) -> None:
    traj = _trajectories()[name]
    for t in _times(name):
        r, lo, hi = traj.sample(t), traj.sample(t - H), traj.sample(t + H)
        fd = lambda a, b: (b - a) / (2 * H)
        assert fd(lo.x, hi.x) == pytest.approx(r.v * math.cos(r.theta), abs=1e-7)
        assert fd(lo.y, hi.y) == pytest.approx(r.v * math.sin(r.theta), abs=1e-7)
        assert math.remainder(hi.theta - lo.theta, 2 * math.pi) / (2 * H) == pytest.approx(r.omega, abs=1e-7)
        assert fd(lo.v, hi.v) == pytest.approx(r.dv, abs=1e-6)
        assert fd(lo.omega, hi.omega) == pytest.approx(r.domega, abs=1e-6)
        # the world-frame acceleration the io_linearization controller feeds forward
        vel_lo, vel_hi = lo.velocity(), hi.velocity()
        np.testing.assert_allclose((vel_hi - vel_lo) / (2 * H), r.acceleration(), atol=1e-6)


@pytest.mark.parametrize("radius, direction", [(0.5, 1), (1.0, -1), (2.5, 1)])
def test_circle_curvature_is_one_over_radius(radius: float, direction: int) -> None:
    path = CirclePath((1.0, 2.0), radius, direction=direction, start_angle=0.3)
    for s in np.linspace(0.0, path.length, 7):
        p = path.at(s)
        assert p.curvature == pytest.approx(direction / radius, rel=1e-12)
        assert math.hypot(p.x - 1.0, p.y - 2.0) == pytest.approx(radius, rel=1e-12)
        # numerically: d(heading)/ds and the osculating circle through three nearby points
        lo, hi = path.at(s - 1e-4), path.at(s + 1e-4)
        dtheta = math.remainder(hi.heading - lo.heading, 2 * math.pi)
        assert dtheta / 2e-4 == pytest.approx(direction / radius, rel=1e-6)
    traj = PathTrajectory(path, ConstantSpeed(0.3))
    assert traj.sample(2.0).omega / traj.sample(2.0).v == pytest.approx(direction / radius)


def test_figure_eight_curvature_matches_heading_rate_along_the_path() -> None:
    path = FigureEightPath((0, 0), 1.5)
    for s in np.linspace(0.1, path.length - 0.1, 23):
        lo, hi = path.at(s - 1e-4), path.at(s + 1e-4)
        assert math.remainder(hi.heading - lo.heading, 2 * math.pi) / 2e-4 == pytest.approx(
            path.at(s).curvature, rel=2e-3, abs=1e-3)
    # tightest turn radius 0.209 A, as documented
    ks = np.abs([path.at(s).curvature for s in np.linspace(0, path.length, 4001)])
    assert 1.0 / ks.max() == pytest.approx(0.209 * 1.5, rel=5e-3)


def test_signed_distance_convention_left_is_positive() -> None:
    line = LinePath((0, 0), math.pi / 4)
    point, b = line.project(3.0, 1.0)  # q0 = (3, 1) lies right of the 45-degree line
    assert b == pytest.approx(-math.sqrt(2))
    assert (point.x, point.y) == pytest.approx((2.0, 2.0))
    ccw = CirclePath((0, 0), 1.0, direction=1)
    cw = CirclePath((0, 0), 1.0, direction=-1)
    assert ccw.project(0.0, -0.8)[1] == pytest.approx(0.2)  # inside a left turn: left
    assert cw.project(0.0, -0.8)[1] == pytest.approx(-0.2)
    # 1 - mu b is the distance to the centre over the radius
    for c in (ccw, cw):
        p, b = c.project(0.3, 0.4)
        assert 1.0 - p.curvature * b == pytest.approx(0.5)


def test_polyline_arcs_are_tangent_and_project_exactly() -> None:
    path = PolylinePath([(0, 0), (2, 0), (2, 2)], radius=0.5)
    assert path.length == pytest.approx(1.5 + math.pi / 4 + 1.5)
    arc = path.at(1.5 + math.pi / 8)  # middle of the corner arc, centre (1.5, 0.5)
    assert arc.curvature == pytest.approx(2.0)
    assert math.hypot(arc.x - 1.5, arc.y - 0.5) == pytest.approx(0.5)
    assert arc.heading == pytest.approx(math.pi / 4)
    p, b = path.project(1.5 + 0.7 * math.sqrt(0.5), 0.5 - 0.7 * math.sqrt(0.5))  # 0.2 m outside the arc
    assert b == pytest.approx(-0.2)
    assert p.s == pytest.approx(1.5 + math.pi / 8)
    # beyond the last waypoint the path continues straight
    p, b = path.project(2.1, 3.0)
    assert (b, p.s) == pytest.approx((-0.1, path.length + 1.0))
    with pytest.raises(ValueError, match="too short"):
        PolylinePath([(0, 0), (1, 0), (1, 1)], radius=2.0)


def test_figure_eight_distances_match_a_dense_search() -> None:
    path = FigureEightPath((0, 0), 1.5)
    rng = np.random.default_rng(1)
    # near the crossing, where both branches compete, and over the whole figure
    pts = np.vstack([rng.uniform(-0.05, 0.05, (60, 2)), rng.uniform((-2, -1), (2, 1), (60, 2))])
    b, _ = path.signed_distances(pts[:, 0], pts[:, 1])
    phi = np.linspace(0, 2 * math.pi, 200001)
    curve = np.column_stack(path.p(phi))
    spacing = 2 * math.pi / 200000 * 1.5 * math.sqrt(2)  # largest gap between dense samples
    for (x, y), bi in zip(pts, b):
        dense = np.min(np.hypot(curve[:, 0] - x, curve[:, 1] - y))
        assert dense - spacing <= abs(bi) <= dense + 1e-12


def test_timing_laws_hit_their_boundary_values() -> None:
    cubic = CubicTiming(3.0, 10.0, s0=1.0)
    assert cubic(0.0) == (1.0, 0.0, 0.0)
    assert cubic(10.0)[:2] == pytest.approx((4.0, 0.0))
    assert cubic(5.0)[1] == pytest.approx(1.5 * 3.0 / 10.0)  # peak speed 3D/(2T)
    lspb = LSPBTiming(4.0, 10.0, 0.5)
    tb = lspb.blend
    assert tb == pytest.approx(2.0)
    assert lspb(tb)[0] == pytest.approx(0.5 * 0.25 * tb**2)
    assert lspb(5.0)[1] == pytest.approx(0.5)
    assert lspb(10.0)[:2] == pytest.approx((4.0, 0.0))
    for t in (tb, 10.0 - tb):  # position and speed continuous across the blends
        a, b = lspb(t - 1e-9), lspb(t + 1e-9)
        assert a[:2] == pytest.approx(b[:2], abs=1e-8)
    with pytest.raises(ValueError, match="allowed"):
        LSPBTiming(4.0, 10.0, 0.3)  # slower than D/T cannot arrive in time


def test_specs_name_the_bad_key() -> None:
    spec = parse_spec(TRAJECTORIES, {"type": "circle", "radius": 2.0, "timing": {"type": "cubic", "distance": 1,
                                                                              "duration": 5}})
    assert spec.build().sample(5.0).v == 0.0
    with pytest.raises(ValueError, match=r"did you mean 'figure_eight'"):
        parse_spec(TRAJECTORIES, {"type": "figure_eigth"})
    with pytest.raises(ValueError, match=r"circle: radius: Input should be greater than 0"):
        parse_spec(PATHS, {"type": "circle", "radius": -1})
    with pytest.raises(ValueError, match=r"line: timing.*allowed"):
        parse_spec(TRAJECTORIES, {"type": "line", "timing": {"type": "lspb", "distance": 4, "duration": 10,
                                                             "cruise_speed": 0.1}})


def test_scenario_error_names_file_key_and_value(tmp_path) -> None:
    raw = wmrsim.scenario.read_yaml(wmrsim.scenario.resolve_path("circle_tracking"))
    raw["task"]["reference"]["radius"] = 0
    with pytest.raises(wmrsim.ScenarioError, match=r"task.reference: .*circle: radius: Input should be greater than 0"):
        wmrsim.load_scenario(raw)


# ---------------------------------------------------------------------------------------------
# topology and tracked progress


LAP = [(0.0, -2.0), (3.0, -2.0), (3.0, 2.0), (-3.0, 2.0), (-3.0, -2.0), (0.0, -2.0)]


def test_a_polyline_whose_ends_meet_is_a_loop_without_extensions() -> None:
    lap = PolylinePath(LAP, radius=1.0)
    assert lap.closed and lap.length == pytest.approx(2 * (6 + 4) - 8 * 1.0 + 2 * math.pi * 1.0)
    # the same loop said with closed: true and the last waypoint left out
    same = PolylinePath(LAP[:-1], radius=1.0, closed=True)
    assert same.closed and same.length == pytest.approx(lap.length)
    # s wraps: one lap on is the same point
    a, b = lap.at(1.0), lap.at(1.0 + lap.length)
    assert (b.x, b.y, b.s) == pytest.approx((a.x, a.y, 1.0))
    # the point straight ahead of the lap's end, on the first leg's line far beyond its corner, is as far
    # from the loop as from the corner arc about (2, -1); an open last leg's extension would put it on the path
    b_far, _ = lap.signed_distances(np.array([19.0]), np.array([-2.0]))
    assert b_far[0] == pytest.approx(-(math.hypot(17.0, 1.0) - 1.0))
    last_leg = PolylinePath(LAP[-2:])
    assert not last_leg.closed and last_leg.signed_distances(np.array([19.0]), np.array([-2.0]))[0][0] == 0.0


def test_a_closed_polyline_rounds_its_first_corner_too() -> None:
    square = PolylinePath([(0, 0), (2, 0), (2, 2), (0, 2)], radius=0.5, closed=True)
    assert square.closed and square.length == pytest.approx(4 * (2 - 2 * 0.5) + 2 * math.pi * 0.5)
    curvatures = [seg.curvature for seg in square.segments]
    assert curvatures.count(2.0) == 4  # four corner arcs, the one at the first waypoint last
    # the heading is continuous across s = 0 (the corner at the first waypoint ends the lap)
    before, after = square.at(square.length - 1e-9), square.at(1e-9)
    assert math.remainder(before.heading - after.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def test_window_projection_keeps_the_branch_at_the_figure_eight_crossing() -> None:
    eight = FigureEightPath((0.0, 0.0), 1.5)
    # a point just right of the crossing, coming along the branch through s = 0 (heading 45 degrees):
    # globally it is as near the other branch; within 0.5 m of s = 0.1 it stays on the first one
    point, b = eight.project_near(0.02, 0.0, 0.1, 0.5)
    assert abs(point.s) < 0.1 or abs(point.s - eight.length) < 0.1
    other, _ = eight.project_near(0.02, 0.0, 0.5 * eight.length, 0.5)
    assert abs(other.s - 0.5 * eight.length) < 0.1  # the other branch, from the other side


def test_tracked_progress_counts_laps_and_never_jumps_branches() -> None:
    eight = FigureEightPath((0.0, 0.0), 1.5)
    phi = np.linspace(0.0, 4.0 * math.pi, 8001)  # two loops, 1 cm outside the path at the crossings
    x, y = eight.p(phi)
    b, s = eight.track(x + 0.01 * np.cos(phi), y, 0.5, stride=20)
    assert s[-1] - s[0] == pytest.approx(2.0 * eight.length, rel=1e-6)
    assert np.all(np.diff(s) > 0) and np.abs(b).max() < 0.011
    # the global projection loses the branch at the crossing and counts jumps
    _, s_global = eight.signed_distances(x + 0.01 * np.cos(phi), y)
    assert np.abs(np.diff(np.unwrap(s_global, period=eight.length))).max() > 1.0
    # a loop polyline: two laps of the lap
    lap = PolylinePath(LAP, radius=1.0)
    u = np.linspace(0.0, 2.0 * lap.length, 6001)
    xs, ys, _ = lap.poses_at(np.mod(u, lap.length))
    _, s_lap = lap.track(xs, ys, 0.5, stride=10)
    assert s_lap[-1] - s_lap[0] == pytest.approx(2.0 * lap.length, rel=1e-9)


def test_an_open_path_projects_onto_its_extensions() -> None:
    path = PolylinePath([(0, 0), (2, 0), (2, 2)], radius=0.5)
    b, s = path.signed_distances(np.array([-1.0, 2.0]), np.array([0.1, 3.0]))
    assert s[0] == pytest.approx(-1.0) and b[0] == pytest.approx(0.1)  # behind the start
    assert s[1] == pytest.approx(path.length + 1.0)  # beyond the end
    b_near, s_near = path.signed_distances_near(np.array([2.0]), np.array([3.0]), np.array([path.length]), 2.0)
    assert s_near[0] == pytest.approx(path.length + 1.0)


@pytest.mark.parametrize("path", [
    FigureEightPath((0.5, -0.2), 2.0),
    PolylinePath([(0, 0), (4, 0), (4, 3), (0, 3)], radius=0.8, closed=True),
    PolylinePath([(0, 0), (2, 0), (2, 2), (0, 3)], radius=0.5),
], ids=["figure8", "closed_polyline", "open_polyline"])
def test_the_one_point_projections_equal_the_array_forms(path) -> None:
    """project() and near_one(), which a controller calls every period in plain floats, give the
    array forms' answer (signed_distances, signed_distances_near): to rounding on the figure eight
    (its Newton steps in math rather than numpy), exactly on a polyline."""
    from wmrsim.references import Path

    rng = np.random.default_rng(3)
    exact = isinstance(path, PolylinePath)
    for _ in range(400):
        s0 = float(rng.uniform(-1.0, path.length + 1.0))
        p = path.at(s0)
        x, y = p.x + float(rng.normal()) * 0.3, p.y + float(rng.normal()) * 0.3
        window = float(rng.uniform(0.05, 0.8))
        b_array, s_array = Path.near_one(path, x, y, s0, window)
        b, s = path.near_one(x, y, s0, window)
        assert b == pytest.approx(b_array, abs=0 if exact else 1e-12)
        assert s == pytest.approx(s_array, abs=0 if exact else 1e-9)
        if exact:
            point_array, b_array = Path.project(path, x, y)
            point, b = path.project(x, y)
            assert (point, b) == (point_array, b_array)
