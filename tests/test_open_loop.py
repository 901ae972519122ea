"""Open-loop control: the worked exercise, segment geometry, both plants."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

import wmrsim
from wmrsim.controllers.base import ControllerContext, Observation
from wmrsim.controllers.open_loop import OpenLoop, OpenLoopParams
from wmrsim.kinematics import Pose, Twist, integrate_unicycle
from wmrsim.limits import CommandLimits
from wmrsim.robots.base import Capabilities
from wmrsim.runner import simulate
from wmrsim.scenario import Plant

PI = math.pi
#: the textbook open-loop exercise: r = 1, d = 0.5 (b = 0.25), poses at t = 0.5, 1, 2
SEED_PROFILE = [
    {"kind": "wheels", "duration": 0.5, "left": -PI / 2, "right": PI / 2},
    {"kind": "wheels", "duration": 0.5, "left": PI / 4, "right": PI / 4},
    {"kind": "wheels", "duration": 1.0, "left": 0.0, "right": -PI / 4},
]
SEED_POSES = {0.5: (0.0, 0.0, PI), 1.0: (-PI / 8, 0.0, PI), 2.0: (0.25 - PI / 8, -0.25, PI / 2)}
#: the bundled scenario: lengths x 0.76 (= b / b_seed), times x 4
SCALED_POSES = {4 * t: (0.76 * x, 0.76 * y, th) for t, (x, y, th) in SEED_POSES.items()}


def replay(params: OpenLoopParams, *, r: float, b: float, h: float, duration: float) -> dict[float, Pose]:
    """Hold the controller's command for h [s] on the exact unicycle; the pose at every multiple of h."""
    controller = OpenLoop(params)
    context = ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0),
                                geometry=Capabilities(can_turn_in_place=True, min_turning_radius=0.0, wheel_radius=r, half_track=b))
    controller.reset(context)
    pose, poses = Pose(0.0, 0.0, 0.0), {}
    for i in range(round(duration / h) + 1):
        t = i * h
        poses[round(t, 9)] = pose
        twist = controller.command(Observation(t=t, pose=pose, twist=Twist(0, 0)), t)
        pose = integrate_unicycle(pose, twist.v, twist.omega, h)
    return poses


def assert_pose(actual, expected, tol):
    assert np.hypot(actual[0] - expected[0], actual[1] - expected[1]) < tol, (actual, expected)
    assert abs(math.remainder(actual[2] - expected[2], 2 * PI)) < tol, (actual, expected)


@pytest.mark.parametrize("ramp", [0.0, 0.1])
def test_seed_001_exercise_poses(ramp):
    """The exercise's robot and profile: steps, or rest-to-rest ramps with the same boundary poses."""
    params = OpenLoopParams(segments=SEED_PROFILE, ramp=ramp)
    poses = replay(params, r=1.0, b=0.25, h=0.01, duration=2.0)
    for t, expected in SEED_POSES.items():
        assert_pose(poses[t], expected, 1e-12)


@pytest.mark.parametrize("overrides", [
    [],  # the scenario as bundled: 0.5 s ramps, control every physics step
    ["controller.ramp=0", "limits.a_max=1e6", "limits.alpha_max=1e6"],  # the exercise's steps
])
def test_kinematic_plant_hits_the_scaled_seed_poses(overrides):
    scenario = wmrsim.load_scenario("open_loop_exercise", overrides=["plant=kinematic", *overrides])
    traj, _ = simulate(scenario, scenario.starts[0], plant=Plant.kinematic)
    for t, expected in SCALED_POSES.items():
        i = round(t / scenario.timestep)
        assert traj.t[i] == pytest.approx(t)
        assert_pose((traj.x[i], traj.y[i], traj.theta[i]), expected, 1e-6)


def test_rate_limits_that_act_move_the_poses():
    """The check above can fail: steps through the scenario's own rate limits miss the poses."""
    scenario = wmrsim.load_scenario("open_loop_exercise", overrides=["plant=kinematic", "controller.ramp=0"])
    traj, _ = simulate(scenario, scenario.starts[0], plant=Plant.kinematic)
    error = math.hypot(traj.x[-1] - SCALED_POSES[8.0][0], traj.y[-1] - SCALED_POSES[8.0][1])
    assert error > 1e-3


def test_mujoco_plant_drifts_open_loop():
    """Nothing corrects the inner loop's tracking error: the MuJoCo run ends off the planned pose.

    Nonzero (the dynamics are not the kinematic model) and bounded (computed torque from the
    MJCF's own model tracks the feasible profile well): between 0.1 mm and 1 cm.
    """
    result = wmrsim.run(wmrsim.load_scenario("open_loop_exercise"))
    case = result.cases[0]
    assert case.status == "ok"
    assert 1e-4 < case.metrics["final_position_error"] < 1e-2
    assert 1e-4 < case.metrics["kinematic_deviation"] < 1e-2


def test_line_arc_turn_segments():
    segments = [
        {"kind": "line", "duration": 1.0, "length": 0.5},
        {"kind": "arc", "duration": 2.0, "radius": 0.3, "angle": PI / 2},  # left turn about (0.5, 0.3)
        {"kind": "turn", "duration": 1.0, "angle": PI},
        {"kind": "line", "duration": 1.0, "length": -0.2},  # backward: heading is -pi/2 -> moves +y
        {"kind": "arc", "duration": 1.0, "radius": 0.3, "angle": -PI / 2},  # backward arc, ICR on the left
    ]
    poses = replay(OpenLoopParams(segments=segments, ramp=0.2), r=0.1, b=0.2, h=0.01, duration=6.5)
    assert_pose(poses[1.0], (0.5, 0.0, 0.0), 1e-12)
    assert_pose(poses[3.0], (0.8, 0.3, PI / 2), 1e-12)
    assert_pose(poses[4.0], (0.8, 0.3, -PI / 2), 1e-12)
    assert_pose(poses[5.0], (0.8, 0.5, -PI / 2), 1e-12)
    # ICR 0.3 m to the left of heading -pi/2 is at (1.1, 0.5); rotating P about it by -pi/2
    assert_pose(poses[6.0], (1.1, 0.8, PI), 1e-12)
    assert poses[6.5] == poses[6.0]  # stopped after the last segment


def test_bad_segments_are_refused():
    with pytest.raises(ValidationError, match="segments.1.*shorter than two ramps"):
        OpenLoopParams(segments=[{"kind": "line", "duration": 2.0, "length": 1.0},
                                 {"kind": "turn", "duration": 0.5, "angle": 1.0}], ramp=0.3)
    with pytest.raises(ValidationError, match="radius 0"):
        OpenLoopParams(segments=[{"kind": "arc", "duration": 1.0, "radius": 0.0, "angle": 1.0}])
    with pytest.raises(wmrsim.ScenarioError, match="controller.segments.0"):
        wmrsim.load_scenario("open_loop_exercise", overrides=["controller.segments=[{kind: spin, duration: 1}]"])


def test_wheel_segments_need_the_wheel_geometry():
    controller = OpenLoop(OpenLoopParams(segments=SEED_PROFILE))
    with pytest.raises(ValueError, match="wheel radius"):
        controller.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0)))
