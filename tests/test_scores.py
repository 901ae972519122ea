"""Scores that mean what they say: the metrics against a known answer, and every bundled scenario's
score failing a robot that does not do its job (a controller that never moves)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmrsim
from wmrsim import bench
from wmrsim.cli import main
from wmrsim.controllers import CONTROLLERS, Controller, Observation
from wmrsim.kinematics import Twist
from wmrsim.metrics import METRICS, entered_for_good, scored_per_case
from wmrsim.metrics import compute as compute_metrics
from wmrsim.references import (CirclePath, ConstantSpeed, CubicTiming, FigureEightTrajectory, LinePath, LSPBTiming,
                               PathTrajectory, PolylinePath)
from wmrsim.scenario import bundled_scenarios
from wmrsim.tasks import TASKS
from wmrsim.trajectory import Trajectory

#: the metrics that measure whether the task was done (not how: effort, slip, saturation, ...)
JOB_METRICS = {
    "final_position_error", "final_heading_error", "settling_time", "rms_position_error", "max_position_error",
    "rms_along_track_error", "rms_heading_error", "mean_path_speed", "path_progress", "path_completion", "lap_time",
    "rms_cross_track_error",
    "max_cross_track_error", "time_to_track",
    "radial_error_rms", "final_radial_error", "alpha_error_rms", "time_to_arc",
    "saved", "save_rate", "reachable_save_rate", "intercept_error",
}


class NeverMoves(Controller):
    description = "commands (0, 0) whatever it observes (tests only)"

    def command(self, obs: Observation, t: float) -> Twist:
        return Twist(0.0, 0.0)


@pytest.fixture(scope="module")
def never_moves():
    """The name of a registered controller that always commands (0, 0), for any task."""
    CONTROLLERS.register("test_never_moves")(NeverMoves)
    yield "test_never_moves"
    CONTROLLERS._items.pop("test_never_moves", None)


def _recorded(t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> Trajectory:
    traj = Trajectory.allocate(len(t), nq=7, input_names=("left", "right"), input_limits=np.array([[-1.0, 1.0]] * 2),
                               dt=float(t[1] - t[0]))
    traj.t[:], traj.x[:], traj.y[:], traj.theta[:] = t, x, y, theta
    return traj


def _task(kind: str, **params):
    cls = TASKS.get(kind)
    return cls(cls.Params(**params))


LINE = {"type": "line", "start": [0.0, 0.0], "heading": math.pi / 4, "timing": {"type": "constant", "speed": 0.3}}


# ----------------------------------------------------------------------------------------------
# the metrics against known answers
# ----------------------------------------------------------------------------------------------
def test_a_robot_on_the_path_but_behind_the_reference_has_a_position_error_and_no_cross_track_error() -> None:
    task = _task("tracking", reference=LINE, transient=1.0)
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    lag = 0.5  # [s]: the robot is exactly where the reference was 0.5 s earlier, 0.15 m behind it
    s = 0.3 * (t - lag)
    traj = _recorded(t, s * math.cos(math.pi / 4), s * math.sin(math.pi / 4), np.full_like(t, math.pi / 4))
    m = compute_metrics(task.metrics, traj, task)
    assert m["rms_cross_track_error"] == pytest.approx(0.0, abs=1e-12)
    assert m["rms_position_error"] == pytest.approx(0.15, rel=1e-9)
    assert m["max_position_error"] == pytest.approx(0.15, rel=1e-9)
    assert m["final_position_error"] == pytest.approx(0.15, rel=1e-9)
    assert m["rms_along_track_error"] == pytest.approx(0.15, rel=1e-9)  # e1 > 0: the reference is ahead
    assert task.reference_errors(traj)[0][-1] == pytest.approx(0.15, rel=1e-9)
    assert m["rms_heading_error"] == pytest.approx(0.0, abs=1e-12)


def test_a_sideways_offset_is_e2_and_a_turned_robot_is_e3() -> None:
    task = _task("tracking", reference=LINE, transient=0.0)
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)
    h = math.pi / 4
    s, d = 0.3 * t, 0.05  # on time, 5 cm to the right of the line, heading 0.2 rad left of it
    theta = np.full_like(t, h + 0.2)
    traj = _recorded(t, s * math.cos(h) + d * math.sin(h), s * math.sin(h) - d * math.cos(h), theta)
    e1, e2, e3 = task.reference_errors(traj)
    # the reference is 5 cm to the robot's path-left: in the robot frame, turned by 0.2 rad
    np.testing.assert_allclose(e1, d * math.sin(0.2), atol=1e-12)
    np.testing.assert_allclose(e2, d * math.cos(0.2), atol=1e-12)
    np.testing.assert_allclose(e3, -0.2, atol=1e-12)
    m = compute_metrics(task.metrics, traj, task)
    assert m["rms_position_error"] == pytest.approx(d, rel=1e-9)
    assert m["rms_cross_track_error"] == pytest.approx(d, rel=1e-9)
    assert m["rms_heading_error"] == pytest.approx(0.2, rel=1e-9)


def test_vectorised_reference_poses_equal_the_samples() -> None:
    t = np.linspace(0.0, 40.0, 401)
    for trajectory in (FigureEightTrajectory((0.3, -0.2), 1.5, 30.0, phase=0.4),
                       PathTrajectory(LinePath((1.0, -2.0), 2.5), ConstantSpeed(-0.2, s0=0.5)),
                       PathTrajectory(CirclePath((0.0, 0.0), 1.0, direction=-1), ConstantSpeed(0.3, s0=0.5)),
                       PathTrajectory(CirclePath((1.0, 0.5), 0.7, start_angle=2.0), CubicTiming(6.0, 25.0)),
                       PathTrajectory(PolylinePath([(0, 0), (2, 0), (2, 2)], radius=0.5), LSPBTiming(3.0, 30.0, 0.15))):
        x, y, theta = trajectory.poses(t)
        samples = [trajectory.sample(float(ti)) for ti in t]
        np.testing.assert_allclose(x, [r.x for r in samples], atol=1e-12)
        np.testing.assert_allclose(y, [r.y for r in samples], atol=1e-12)
        np.testing.assert_allclose(np.cos(theta - np.array([r.theta for r in samples])), 1.0, atol=1e-12)


def test_mean_path_speed_counts_laps_on_a_circle_and_is_zero_at_rest() -> None:
    circle = {"type": "circle", "center": [0.0, 0.0], "radius": 1.0, "direction": "ccw"}
    task = _task("path_following", path=circle, transient=0.0)
    t = np.arange(0.0, 30.0 + 1e-9, 0.01)
    phi = 0.4 * t  # 0.4 m/s on the unit circle: almost two laps
    forward = _recorded(t, np.cos(phi), np.sin(phi), phi + math.pi / 2)
    assert compute_metrics(("mean_path_speed",), forward, task)["mean_path_speed"] == pytest.approx(0.4, rel=1e-6)
    backward = _recorded(t, np.cos(-phi), np.sin(-phi), -phi - math.pi / 2)
    assert compute_metrics(("mean_path_speed",), backward, task)["mean_path_speed"] == pytest.approx(-0.4, rel=1e-6)
    still = _recorded(t, np.ones_like(t), np.zeros_like(t), np.full_like(t, math.pi / 2))
    assert compute_metrics(("mean_path_speed",), still, task)["mean_path_speed"] == 0.0


def test_mean_path_speed_of_the_wall_is_the_speed_along_its_direction() -> None:
    task = _task("wall", origin=[1.0, 0.0], direction=math.pi / 2, transient=2.0)
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    # 0.25 m/s along +y (the wall's direction), drifting away from it at 0.01 m/s
    traj = _recorded(t, 0.5 - 0.01 * t, 0.25 * t, np.full_like(t, math.pi / 2))
    assert compute_metrics(("mean_path_speed",), traj, task)["mean_path_speed"] == pytest.approx(0.25, rel=1e-9)


def test_entered_for_good_is_the_last_entry_into_the_band() -> None:
    t = np.arange(6) * 0.5
    assert entered_for_good(t, np.array([1, 0, 1, 0, 1, 1], dtype=bool)) == 2.0
    assert entered_for_good(t, np.ones(6, dtype=bool)) == 0.0
    assert entered_for_good(t, np.array([1, 1, 1, 1, 1, 0], dtype=bool)) is None


def test_every_metric_has_a_unit_and_a_direction() -> None:
    for name in METRICS.names():
        m = METRICS.get(name)
        assert m.unit and m.direction in ("lower", "higher", "none"), name
    assert METRICS.get("path_length").direction == "none"
    assert METRICS.get("mean_path_speed").direction == "higher"
    assert METRICS.get("rms_position_error").lower_is_better


def test_a_metric_without_a_direction_is_compared_on_both_sides() -> None:
    tol = bench.Tolerance(rel=0.1, abs=0.0)
    assert bench.compare_metric("s", 0, "path_length", 5.0, 5.4, tol) is None
    for now in (4.0, 6.0):  # a robot that stops early, or one that wanders
        finding = bench.compare_metric("s", 0, "path_length", 5.0, now, tol)
        assert finding is not None and finding.kind == "regression", now
    # the worst case over cases of a higher-is-better metric is the lowest
    assert wmrsim.metrics.worst("mean_path_speed", [0.4, 0.1, 0.3]) == 0.1


# ----------------------------------------------------------------------------------------------
# every bundled score fails a robot that never moves
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", bundled_scenarios())
def test_a_robot_that_never_moves_fails_every_bundled_scenario(name: str, never_moves: str) -> None:
    """On the kinematic plant (a robot at rest is the same on both), one step per control period."""
    base = wmrsim.load_scenario(name)
    scenario = wmrsim.load_scenario(name, overrides=[
        f"controller={{type: {never_moves}}}", "plant=kinematic", f"timestep={base.control_period}",
    ])
    result = wmrsim.run(scenario)
    assert not result.passed
    on_aggregate = [m for m in scenario.score if not scored_per_case(m)]
    if on_aggregate:  # scored over the cases (save_rate): the aggregate fails, not each case
        failed = [m for m in on_aggregate if not scenario.score[m].passes(result.metrics[m])]
        assert set(failed) & JOB_METRICS, (name, failed)
        print(f"{name}: " + ", ".join(f"{m}={result.metrics[m]}" for m in failed))
    for case in result.cases if not on_aggregate else []:
        assert case.status == "ok" and not case.passed, (name, case.start)
        assert set(case.failed) & JOB_METRICS, (name, case.start, case.failed)
        for metric in case.failed:
            assert not scenario.score[metric].passes(case.metrics[metric])
        print(f"{name} {list(case.start)}: " + ", ".join(f"{m}={case.metrics[m]}" for m in case.failed))


def test_a_robot_that_stays_where_the_line_reference_starts_fails_line_tracking(never_moves: str) -> None:
    """The issue's reproduction: started on the line at the reference's start, (0, 0) for 20 s.

    The reference runs away at 0.3 m/s, so after the 10 s transient |p - p_r(t)| = 0.3 t:
    RMS over [10, 20] s = 0.3 sqrt((20^3 - 10^3) / 30) = 4.583 m, final 6 m.
    """
    scenario = wmrsim.load_scenario("line_tracking", overrides=[
        f"controller={{type: {never_moves}}}", "start=[2.0, 2.0, 0.7853981633974483]", "plant=kinematic",
    ])
    (case,) = wmrsim.run(scenario).cases
    assert case.metrics["rms_cross_track_error"] < 1e-12  # what used to pass it
    assert case.metrics["rms_position_error"] == pytest.approx(0.3 * math.sqrt(7000.0 / 30.0), rel=1e-3)
    assert case.metrics["final_position_error"] == pytest.approx(6.0, rel=1e-9)
    assert {"rms_position_error", "max_position_error"} <= set(case.failed)


# ----------------------------------------------------------------------------------------------
# what `wmrsim run` prints
# ----------------------------------------------------------------------------------------------
def test_run_prints_each_failed_metric_with_its_value_and_bound(never_moves: str, capsys) -> None:
    code = main(["run", "line_tracking", "--set", f"controller={{type: {never_moves}}}", "--set", "plant=kinematic",
                 "--set", "timestep=0.01", "--set", "start=[2.0, 2.0, 0.7853981633974483]", "--wide"])  # one line each
    out = capsys.readouterr().out
    assert code == 1
    line = next(row for row in out.splitlines() if row.startswith("case 0: failed"))
    assert "rms_position_error = 4.58" in line and "(bound <= 0.0020 m)" in line
    assert "max_position_error = 6.0000 m (bound <= 0.0050 m)" in line
    assert "integration steps (kinematic plant)" in out and "physics steps" not in out
    header = out.splitlines()[0]
    # every scored metric is a column, marked and with its unit, max_cross_track_error included
    for metric in ("rms_position_error*", "max_position_error*", "max_cross_track_error*", "saturation_fraction*"):
        assert metric in header
    assert "max_cross_track_error* [m]" in header and "rms_v_tracking_error [m/s]" in header


def test_the_kinematic_twin_is_timed_apart_from_the_mujoco_run() -> None:
    scenario = wmrsim.load_scenario("line_tracking", overrides=["duration=0.5", "task.transient=0.1"])
    result = wmrsim.run(scenario).to_dict()
    assert result["twin_wall_time_s"] > 0.0 and result["wall_time_s"] > 0.0
    kinematic = wmrsim.run(wmrsim.load_scenario("line_tracking", overrides=["duration=0.5", "task.transient=0.1",
                                                                          "plant=kinematic"]))
    assert kinematic.twin_wall_time_s == 0.0


def _path_task(path: dict, **params):
    return _task("path_following", path=path, **params)


def test_progress_on_a_loop_counts_laps_and_the_lap_time() -> None:
    task = _path_task({"type": "polyline", "waypoints": [[0, -2], [3, -2], [3, 2], [-3, 2], [-3, -2], [0, -2]],
                       "radius": 1.0})
    L = task.path.length
    t = np.arange(0.0, 30.0, 0.001)
    s = 1.5 * t  # 1.5 m/s along the lap, 2.46 laps
    x, y, theta = task.path.poses_at(np.mod(s, L))
    m = compute_metrics(["path_progress", "path_completion", "lap_time", "mean_path_speed"],
                        _recorded(t, x, y, theta), task)
    assert m["path_progress"] == pytest.approx(s[-1], rel=1e-6)
    assert m["path_completion"] == pytest.approx(s[-1] / L, rel=1e-6)
    assert m["lap_time"] == pytest.approx(L / 1.5, abs=2e-3)
    # a car that drives straight off the lap along its first leg's line: the lap is not done
    straight = compute_metrics(["path_progress", "path_completion", "lap_time", "rms_cross_track_error"],
                               _recorded(t, 1.5 * t, np.full_like(t, -2.0), np.zeros_like(t)), task)
    assert straight["path_completion"] < 0.4 and straight["lap_time"] is None
    assert straight["rms_cross_track_error"] > 5.0


def test_progress_on_an_open_path_stops_at_its_ends() -> None:
    task = _path_task({"type": "polyline", "waypoints": [[0, 0], [4, 0]]})
    t = np.arange(0.0, 10.0, 0.01)
    x = -1.0 + 0.8 * t  # from 1 m behind the start to 3 m beyond the end, on the line
    m = compute_metrics(["path_progress", "path_completion", "lap_time"],
                        _recorded(t, x, np.zeros_like(t), np.zeros_like(t)), task)
    assert m["path_progress"] == pytest.approx(4.0) and m["path_completion"] == pytest.approx(1.0)
    assert m["lap_time"] == pytest.approx(5.0 / 0.8, abs=0.011)  # when it reached x = 4
    back = compute_metrics(["path_progress"], _recorded(t, 4.0 - 0.3 * t, np.zeros_like(t), np.zeros_like(t)), task)
    assert back["path_progress"] == pytest.approx(-3.0, abs=0.01)


def test_an_unbounded_line_has_progress_but_no_completion() -> None:
    task = _path_task({"type": "line", "start": [0.0, 0.0], "heading": 0.0})
    t = np.arange(0.0, 10.0, 0.01)
    m = compute_metrics(["path_progress", "path_completion", "lap_time"],
                        _recorded(t, 0.4 * t, np.zeros_like(t), np.zeros_like(t)), task)
    assert m["path_progress"] == pytest.approx(0.4 * t[-1]) and m["path_completion"] is None and m["lap_time"] is None


def test_the_figure_eight_path_needs_the_tracked_projection() -> None:
    """figure8_path_following passes with progress tracked through the crossing, and fails when the
    window spans the whole path (a global projection jumps branches there)."""
    tracked = wmrsim.run(wmrsim.load_scenario("figure8_path_following", overrides=["plant=kinematic"]))
    assert tracked.passed and 1.05 < tracked.metrics["path_completion"] < 1.2
    assert tracked.metrics["path_progress"] == pytest.approx(tracked.metrics["path_length"], rel=0.02)
    jumping = wmrsim.run(wmrsim.load_scenario("figure8_path_following",
                                              overrides=["plant=kinematic", "task.progress_window=20"]))
    assert not jumping.passed and jumping.metrics["path_progress"] < 0.5 * tracked.metrics["path_progress"]
