"""Wall following: the wall task's geometry and the critically damped PD law."""

import math

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.controllers.wall import WallFollowerParams
from wmrsim.kinematics import Pose
from wmrsim.metrics import METRICS
from wmrsim.robots import ROBOTS
from wmrsim.runner import simulate
from wmrsim.scenario import Plant
from wmrsim.tasks import TASKS
from wmrsim.tasks.wall import WallSide, WallTask, WallTaskParams
from wmrsim.world import build_world

#: no rate limits to speak of, so that v = v0 from the first step as the derivation assumes
FAST = ["plant=kinematic", "timestep=0.01", "limits.a_max=100", "limits.alpha_max=100"]


def wall_run(start, *overrides):
    scenario = wmrsim.load_scenario("wall_following", overrides=[*FAST, f"start={start}", *overrides])
    traj, diverged = simulate(scenario, scenario.starts[0], plant=Plant.kinematic)
    assert diverged is None
    task = TASKS.get("wall")(scenario.task.params)
    return traj, task.cross_track_errors(traj), task


def test_critically_damped_response_matches_the_design_ode():
    """e'' + k1 e' + k2 e = 0 with k1 = sqrt(4 k2): e = e0 (1 + w t) exp(-w t), w = sqrt(k2)."""
    e0 = 0.05
    traj, e, _ = wall_run([0.3, 0.5 + e0, 0.0], "controller.k2=1.0")
    w = 1.0
    expected = e0 * (1.0 + w * traj.t) * np.exp(-w * traj.t)
    assert np.max(np.abs(e - expected)) < 0.005 * e0
    assert np.min(e) > 0.0, "critically damped: no overshoot"


def test_underdamped_gains_overshoot_as_predicted():
    """The same check can fail: zeta = 0.3 overshoots by exp(-pi zeta / sqrt(1 - zeta^2)) ~ 37%."""
    e0, k2, zeta = 0.05, 1.0, 0.3
    traj, e, _ = wall_run([0.3, 0.5 + e0, 0.0], f"controller.k2={k2}", f"controller.k1={2 * zeta * math.sqrt(k2)}")
    wn = math.sqrt(k2)
    wd = wn * math.sqrt(1 - zeta**2)
    expected = e0 * np.exp(-zeta * wn * traj.t) * (np.cos(wd * traj.t) + zeta * wn / wd * np.sin(wd * traj.t))
    assert np.max(np.abs(e - expected)) < 0.01 * e0
    assert -np.min(e) == pytest.approx(e0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=0.02)


def test_wall_on_the_left_mirrors_the_wall_on_the_right():
    right, e_right, _ = wall_run([0.3, 0.8, 0.1])
    left, e_left, _ = wall_run([0.3, -0.8, -0.1], "task.side=left")
    assert np.allclose(left.y, -right.y, atol=1e-12)
    assert np.allclose(left.theta, -right.theta, atol=1e-12)
    assert np.allclose(e_left, e_right, atol=1e-12)


def test_measurement_and_cross_track_error_on_a_slanted_wall():
    task = WallTask(WallTaskParams(origin=(1.0, 1.0), direction=math.pi / 6, side=WallSide.left, desired_distance=0.4))
    # a point 0.7 m to the right of the wall line (the wall is on the robot's left)
    normal_right = np.array([math.sin(math.pi / 6), -math.cos(math.pi / 6)])
    x, y = np.array([1.0, 1.0]) + 2.0 * np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)]) + 0.7 * normal_right
    reading = task.observe(0.0, Pose(x, y, math.pi / 6 + 0.2))["reference"]
    assert reading.distance == pytest.approx(0.7, abs=1e-12)
    assert reading.angle == pytest.approx(0.2, abs=1e-12)
    assert reading.side is WallSide.left and reading.desired_distance == 0.4


def test_the_wall_is_a_colliding_box_beside_the_path():
    params = WallTaskParams(origin=(0.0, 0.0), direction=0.0, length=6.0, thickness=0.05, height=0.3)
    robot = ROBOTS.get("diffdrive")()
    world = build_world(robot, Pose(0.3, 0.5, 0.0), timestep=0.001, decorate=WallTask(params).decorate)
    geom = world.model.geom("wall")
    assert world.model.geom_type[geom.id] == mujoco.mjtGeom.mjGEOM_BOX
    assert np.allclose(world.model.geom_size[geom.id], [3.0, 0.025, 0.15])
    assert np.allclose(world.data.geom_xpos[geom.id], [3.0, -0.025, 0.15])
    assert world.model.geom_contype[geom.id] and world.model.geom_conaffinity[geom.id]


def test_rms_cross_track_metric_is_the_distance_error():
    traj, e, task = wall_run([0.3, 0.8, 0.0])
    mask = traj.t >= task.params.transient
    assert METRICS.get("rms_cross_track_error").fn(traj, task) == pytest.approx(np.sqrt(np.mean(e[mask] ** 2)))
    assert METRICS.get("max_cross_track_error").fn(traj, task) == pytest.approx(np.max(np.abs(e[mask])))


def test_critical_damping_is_the_default_and_conditions_are_checked():
    assert WallFollowerParams(k2=2.25).k1 == pytest.approx(3.0)
    assert WallFollowerParams(k2=2.25).damping_ratio == pytest.approx(1.0)
    assert WallFollowerParams(k1=1.0, k2=4.0).k1 == 1.0
    assert WallFollowerParams().violated_conditions() == []
    assert any("k2 > 0" in c for c in WallFollowerParams(k2=-1.0).violated_conditions())
    with pytest.raises(wmrsim.ScenarioError, match="k1 > 0"):
        wmrsim.load_scenario("wall_following", overrides=["controller.k1=-1"])


def test_plots_and_videos_draw_the_wall_face():
    task = WallTask(WallTaskParams(origin=(1.0, -2.0), direction=math.pi / 2, length=3.0))
    (face,) = task.overlays(0.0)
    np.testing.assert_allclose(face.xy(), [[1.0, -2.0], [1.0, 1.0]], atol=1e-12)
    # every point of the drawn face is at distance 0 from the wall face
    np.testing.assert_allclose(task.distances(face.xy()[:, 0], face.xy()[:, 1]), 0.0, atol=1e-12)
