"""The car through the shared pipeline: load-time refusals, per-kind limits, the curvature bound,
the kinematic car plant, and the car path-tracking laws (pure pursuit, Stanley, rear-wheel feedback)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmrsim
from wmrsim.controllers.base import ControllerContext, Observation
from wmrsim.controllers.car import PurePursuit, RearWheelFeedback, Stanley
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.references import LinePath, PathSample
from wmrsim.robots.base import Capabilities
from wmrsim.runner import simulate
from wmrsim.scenario import Plant, ScenarioError

L = 0.33
PHI_MAX = 0.419


def _open_loop(v: float, omega: float, *, duration: float = 4.0, plant: str = "kinematic", **extra):
    raw = {
        "name": "car-open-loop",
        "robot": "carlike",
        "plant": plant,
        "duration": duration,
        "timestep": 0.001,
        "control_period": 0.01,
        "start": [0.0, 0.0, 0.0],
        "task": {"type": "pose", "goal": [5.0, 5.0, 0.0]},
        "controller": {"type": "open_loop", "segments": [{"kind": "arc", "duration": duration,
                                                           "radius": v / omega, "angle": omega * duration}]},
        "limits": {"v_max": 3.0, "omega_max": 5.0, "a_max": 100.0, "alpha_max": 100.0},
    }
    raw.update(extra)
    return wmrsim.load_scenario(raw)


def _fit_radius(x: np.ndarray, y: np.ndarray) -> float:
    A = np.column_stack([x, y, np.ones_like(x)])
    D, E, F = np.linalg.lstsq(A, -(x**2 + y**2), rcond=None)[0]
    return math.sqrt(D * D / 4 + E * E / 4 - F)


def test_kinematic_car_drives_the_commanded_arc_within_its_curvature_bound():
    traj, diverged = simulate(_open_loop(1.0, 1.0 / 1.5), Pose(0, 0, 0))
    assert diverged is None
    settled = traj.t > 1.0  # after the steering has turned in (rate limit)
    assert _fit_radius(traj.x[settled], traj.y[settled]) == pytest.approx(1.5, rel=1e-3)
    phi = traj.qpos[-1, 9]  # the steering joint follows the kinematic plant's angle
    assert phi == pytest.approx(math.atan(L / 1.5), rel=1e-6)
    assert not traj.saturated[settled].any()


def test_a_curvature_beyond_the_bound_is_clipped_and_counted_as_saturation():
    scenario = _open_loop(1.0, 1.0 / 0.4)  # radius 0.4 m < the minimum turning radius 0.74 m
    traj, _ = simulate(scenario, Pose(0, 0, 0))
    settled = (traj.t > 1.0) & (traj.t < traj.t[-1] - 0.05)  # the segment ends at the last sample
    assert _fit_radius(traj.x[settled], traj.y[settled]) == pytest.approx(L / math.tan(PHI_MAX), rel=1e-3)
    assert traj.saturated[settled].all()
    assert np.abs(traj.omega_cmd).max() <= math.tan(PHI_MAX) / L * 1.0 + 1e-9
    result = wmrsim.run(scenario)
    assert result.metrics["saturation_fraction"] > 0.9


def test_steering_rate_and_angle_stay_within_limits_on_mujoco():
    traj, diverged = simulate(_open_loop(1.0, 1.0 / 0.4, duration=1.5, plant="mujoco"), Pose(0, 0, 0))
    assert diverged is None
    phi = traj.qpos[:, 9]
    assert np.abs(phi).max() <= PHI_MAX + 1e-3  # the soft joint stop yields by at most 0.6 mrad
    assert np.abs(np.diff(phi) / traj.dt).max() <= 3.2 * 1.03  # 2.2% over on the slip tyres, in the first turn-in


def test_wheel_torque_limit_does_not_clip_the_steering_input():
    scenario = _open_loop(1.0, 0.5, duration=0.2, plant="mujoco", limits={"v_max": 3.0, "wheel_torque": 0.2})
    traj, _ = simulate(scenario, Pose(0, 0, 0))
    np.testing.assert_allclose(traj.input_limits, [[-0.2, 0.2], [-0.5, 0.5]])
    assert np.abs(traj.inputs[:, 0]).max() <= 0.2 + 1e-12


@pytest.mark.parametrize("controller", [
    {"type": "polar_pose"},
    {"type": "go_to_point"},
    {"type": "open_loop", "segments": [{"kind": "turn", "duration": 1.0, "angle": 1.0}]},
    {"type": "open_loop", "segments": [{"kind": "wheels", "duration": 1.0, "left": 1.0, "right": 2.0}]},
])
def test_controllers_that_turn_in_place_are_refused_for_the_car(controller):
    raw = {"name": "x", "robot": "carlike", "duration": 1.0, "start": [0, 0, 0],
           "task": {"type": "pose", "goal": [1, 1, 0]}, "controller": controller}
    with pytest.raises(ScenarioError) as err:
        wmrsim.load_scenario(raw)
    assert "controller.type" in str(err.value) and "turn in place" in str(err.value)
    assert "carlike" in str(err.value)


def test_stanley_is_refused_for_a_robot_without_a_front_axle():
    raw = {"name": "x", "robot": "diffdrive", "duration": 1.0, "start": [0, 0, 0],
           "task": {"type": "path_following", "path": {"type": "line"}}, "controller": {"type": "stanley"}}
    with pytest.raises(ScenarioError, match="front axle"):
        wmrsim.load_scenario(raw)


def test_bad_car_scenario_exits_2_naming_the_key(tmp_path, capsys):
    from wmrsim.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nrobot: carlike\nduration: 1\nstart: [0, 0, 0]\n"
                    "task: {type: pose, goal: [1, 0, 0]}\ncontroller: {type: polar_pose}\n")
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "controller.type" in err and "Traceback" not in err


# ----- the car path-tracking laws -------------------------------------------------------------
def _context(path) -> ControllerContext:
    caps = Capabilities(can_turn_in_place=False, min_turning_radius=L / math.tan(PHI_MAX), wheelbase=L)
    return ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0), geometry=caps, path=path)


def _obs(path, pose: Pose) -> Observation:
    point, b = path.project(pose.x, pose.y)
    sample = PathSample(point.s, point.x, point.y, point.heading, point.curvature, b,
                        math.remainder(pose.theta - point.heading, 2 * math.pi))
    return Observation(t=0.0, pose=pose, twist=Twist(1.0, 0.0), reference=sample)


def test_pure_pursuit_steers_on_the_arc_through_the_look_ahead_point():
    path = LinePath((0.0, 0.0), 0.0)
    ctrl = PurePursuit(PurePursuit.Params(v_L=1.0, k=0.5, L_min=0.5))
    ctrl.reset(_context(path))
    pose = Pose(2.0, -0.3, 0.0)  # 0.3 m right of the x axis, heading along it
    cmd = ctrl.command(_obs(path, pose), 0.0)
    # goal point at s + L_d = 2 + 1.0 on the line: alpha = atan2(0.3, 1.0), kappa = 2 sin(alpha) / d
    d = math.hypot(1.0, 0.3)
    assert cmd.v == 1.0
    assert cmd.omega == pytest.approx(2.0 * (0.3 / d) / d)


def test_stanley_is_zero_on_the_path_and_steers_by_atan_of_the_front_error():
    path = LinePath((0.0, 0.0), 0.0)
    ctrl = Stanley(Stanley.Params(v_L=1.0, k=2.0, k_soft=0.5))
    ctrl.reset(_context(path))
    assert ctrl.command(_obs(path, Pose(1.0, 0.0, 0.0)), 0.0).omega == pytest.approx(0.0, abs=1e-15)
    cmd = ctrl.command(_obs(path, Pose(1.0, -0.2, 0.0)), 0.0)
    delta = math.atan(2.0 * 0.2 / (0.5 + 1.0))
    assert cmd.omega == pytest.approx(math.tan(delta) / L)
    # a heading error alone is steered out one to one at the front axle
    cmd = ctrl.command(_obs(path, Pose(1.0, -L * math.sin(0.1), 0.1)), 0.0)
    assert math.atan(cmd.omega * L / 1.0) == pytest.approx(-0.1, abs=1e-9)


def test_rear_wheel_feedback_is_finite_at_zero_heading_error_and_matches_its_law():
    path = LinePath((0.0, 0.0), 0.0)
    ctrl = RearWheelFeedback(RearWheelFeedback.Params(v_L=1.5, k_e=4.0, k_theta=3.0))
    ctrl.reset(_context(path))
    cmd = ctrl.command(_obs(path, Pose(0.0, 0.1, 0.0)), 0.0)  # e_theta = 0 exactly
    assert math.isfinite(cmd.omega)
    assert cmd.omega == pytest.approx(-4.0 * 1.5 * 0.1)
    cmd = ctrl.command(_obs(path, Pose(0.0, 0.1, 0.2)), 0.0)
    assert cmd.omega == pytest.approx(-3.0 * 1.5 * 0.2 - 4.0 * 1.5 * math.sin(0.2) / 0.2 * 0.1)


@pytest.mark.parametrize("controller", ["pure_pursuit", "stanley", "rear_wheel_feedback", "path_following"])
def test_path_laws_converge_to_the_line_on_the_kinematic_car(controller):
    params = {"type": controller}
    if controller == "path_following":
        params.update(v_L=1.5, k1=2.0, k2=3.0)
    raw = {
        "name": "car-line", "robot": "carlike", "plant": "kinematic", "duration": 8.0,
        "start": [0.0, -0.5, 0.3],
        "task": {"type": "path_following", "transient": 5.0, "path": {"type": "line"}},
        "controller": params,
        "limits": {"v_max": 2.0, "omega_max": 3.0, "a_max": 2.0, "alpha_max": 6.0},
    }
    result = wmrsim.run(wmrsim.load_scenario(raw))
    assert result.metrics["max_cross_track_error"] < 0.005
    assert result.plant == Plant.kinematic.value


def test_servo_steered_car_drives_the_arc_and_records_servo_torques():
    """carlike_servo: the steering set point goes straight to the position servo; computed torque
    solves the drive alone; the recorded steer input is the servo's torque [N m], within its range."""
    scenario = _open_loop(0.5, 0.5 / 1.5, duration=5.0, plant="mujoco", robot="carlike_servo")
    traj, diverged = simulate(scenario, Pose(0, 0, 0))
    assert diverged is None
    settled = (traj.t > 2.0) & (traj.t < 4.9)
    assert _fit_radius(traj.x[settled], traj.y[settled]) == pytest.approx(1.5, rel=0.02)
    assert np.abs(traj.qpos[settled, 9] - math.atan(L / 1.5)).max() < 2e-3
    np.testing.assert_allclose(traj.input_limits[1], [-0.5, 0.5])
    assert np.abs(traj.inputs[:, 1]).max() <= 0.5
    assert np.abs(traj.inputs[:, 1]).max() > 1e-3  # the servo really works (it turns the wheels in)


@pytest.mark.parametrize("name", wmrsim.robots.ROBOTS.names())
def test_every_robot_has_a_tracking_camera_and_its_capabilities(name):
    from wmrsim.world import build_world

    robot = wmrsim.robots.ROBOTS.get(name)()
    world = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001)
    world.model.camera(robot.prefix + "tracking")  # raises KeyError if missing
    caps = robot.capabilities
    assert caps.can_turn_in_place == ("turn_in_place" in robot.abilities)
    assert (caps.min_turning_radius == 0.0) == caps.can_turn_in_place
    assert len(robot.input_kinds) == world.model.nu


@pytest.mark.parametrize("name", ["car_lap_stanley", "car_lap_pure_pursuit", "car_lap_kanayama"])
def test_the_car_laps_go_round(name):
    """On MuJoCo each lap scenario's car reaches all four sides of the rounded rectangle (x = +-3 m,
    y = +-2 m) and comes back to the bottom side; none leaves the lap along a straight line."""
    scenario = wmrsim.load_scenario(name)
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None
    x, y = np.asarray(traj.x), np.asarray(traj.y)
    near = 0.25  # [m] within this of a side's line, between its corners
    sides = {"bottom": (np.abs(y + 2) < near) & (np.abs(x) < 2), "right": (np.abs(x - 3) < near) & (np.abs(y) < 1),
             "top": (np.abs(y - 2) < near) & (np.abs(x) < 2), "left": (np.abs(x + 3) < near) & (np.abs(y) < 1)}
    first = {side: int(np.argmax(hit)) for side, hit in sides.items() if hit.any()}
    assert set(first) == set(sides), f"{name}: sides reached {sorted(first)}"
    assert first["bottom"] < first["right"] < first["top"] < first["left"]  # counter-clockwise, in order
    back = np.flatnonzero(sides["bottom"])
    assert back[-1] > first["left"]  # back on the bottom side after the left one: a lap
    assert np.hypot(x, y).max() < 4.0  # never beyond the lap's corners
