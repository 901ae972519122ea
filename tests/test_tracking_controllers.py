"""Control-theoretic properties of the tracking and path-following controllers.

Kinematic plant (exact unicycle integration, command limits out of the way): Lyapunov functions
do not increase, path following drives b and e_theta to zero, and the input-output linearized
error obeys the chosen PD dynamics. MuJoCo plant through computed torque: the accuracy the
benchmark scenarios promise, and the physical cause of the steady offset on the circle.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import wmrsim
from wmrsim import metrics
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.kinematics import Pose, Twist, pose_error_in_robot_frame
from wmrsim.limits import CommandLimits
from wmrsim.references import PathSample
from wmrsim.runner import simulate
from wmrsim.scenario import Plant
from wmrsim.tasks import TASKS

#: limits far outside anything these runs ask for, so the command is the control law itself
FREE = {"v_max": 100.0, "omega_max": 100.0, "a_max": 1e6, "alpha_max": 1e6}
LINE_45 = {"type": "line", "start": [0.0, 0.0], "heading": math.pi / 4}
CIRCLE = {"type": "circle", "center": [0.0, 0.0], "radius": 1.0, "direction": "ccw", "start_angle": -math.pi / 2}


def _kinematic(task: dict, controller: dict, *, duration: float, start: list[float], dt: float = 0.001):
    scenario = wmrsim.load_scenario({
        "name": "test", "plant": "kinematic", "duration": duration, "timestep": dt, "control_period": dt,
        "start": start, "task": task, "controller": controller, "limits": FREE,
    })
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None
    return scenario, traj, TASKS.get(scenario.task.type)(scenario.task.params)


def _pose_errors(traj, task) -> np.ndarray:
    refs = [task.trajectory.sample(t) for t in traj.t]
    return np.array([pose_error_in_robot_frame(Pose(x, y, th), r.pose)
                     for x, y, th, r in zip(traj.x, traj.y, traj.theta, refs)])


# ----------------------------------------------------------------------------------------------
# Lyapunov functions on the kinematic plant
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("reference, start", [
    ({**LINE_45, "timing": {"type": "constant", "speed": 0.3, "s0": 2.0 * math.sqrt(2.0)}}, [3.0, 1.0, 0.0]),
    ({**CIRCLE, "timing": {"type": "constant", "speed": 0.3}}, [0.0, -1.5, 0.0]),
    ({**CIRCLE, "timing": {"type": "constant", "speed": 0.3}}, [0.4, -0.2, 2.5]),
    ({"type": "figure_eight", "size": 1.5, "period": 30.0}, [0.0, -0.3, 0.0]),
])
@pytest.mark.parametrize("controller", ["kanayama", "lyapunov_tracking"])
def test_lyapunov_function_never_increases(reference: dict, start: list[float], controller: str) -> None:
    """Kanayama's Lyapunov function and the V of Canudas de Wit et al. (lyapunov_tracking) along closed-loop runs."""
    scenario, traj, task = _kinematic({"type": "tracking", "reference": reference}, {"type": controller},
                                      duration=12.0, start=start)
    params = scenario.controller.params
    V = np.array([params.lyapunov(*e) for e in _pose_errors(traj, task)])
    # exact in continuous time; the sampled (1 ms zero-order-hold) loop may add O(dt^2) per step
    assert np.max(np.diff(V)) <= 1e-7 * V[0]
    assert V[-1] < 1e-3 * V[0]


def test_kanayama_lyapunov_rate_matches_the_closed_form() -> None:
    """dV/dt = -2 k1 (k1 e1^2 + (k3/k2) v_r sin^2 e3) (Kanayama's Lyapunov function along his control rule)."""
    scenario, traj, task = _kinematic(
        {"type": "tracking", "reference": {**CIRCLE, "timing": {"type": "constant", "speed": 0.3}}},
        {"type": "kanayama"}, duration=4.0, start=[0.0, -1.5, 0.0])
    p = scenario.controller.params
    e = _pose_errors(traj, task)
    V = np.array([p.lyapunov(*row) for row in e])
    rate = np.gradient(V, traj.t)
    predicted = -2.0 * p.k1 * (p.k1 * e[:, 0] ** 2 + p.k3 / p.k2 * 0.3 * np.sin(e[:, 2]) ** 2)
    np.testing.assert_allclose(rate[5:-5], predicted[5:-5], atol=2e-3 * np.max(np.abs(predicted)))


def test_lyapunov_tracking_sinc_is_continuous_at_zero_heading_error() -> None:
    ctrl = CONTROLLERS.get("lyapunov_tracking")()
    ctrl.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0)))
    from wmrsim.references import ReferenceSample

    def omega(e3: float) -> float:
        ref = ReferenceSample(0.0, 0.1, 0.2, e3, 0.3, 0.1, 0.0, 0.0)
        return ctrl.command(Observation(0.0, Pose(0, 0, 0), Twist(0, 0), reference=ref), 0.0).omega

    assert math.isfinite(omega(0.0))
    assert omega(1e-9) == pytest.approx(omega(0.0), abs=1e-8)
    assert omega(-1e-5) == pytest.approx(omega(0.0), abs=1e-4)


# ----------------------------------------------------------------------------------------------
# path following
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("path, start", [
    (LINE_45, [3.0, 1.0, 0.0]),          # the 45-degree line: b = -1.41 m, e_theta = -45 degrees
    (CIRCLE, [0.0, -0.6, 0.3]),          # inside the circle, 1 - mu b = 0.6
    (CIRCLE, [1.6, 0.0, 3.0]),           # outside, heading the wrong way round
])
def test_path_following_drives_b_and_heading_error_to_zero(path: dict, start: list[float]) -> None:
    scenario, traj, task = _kinematic({"type": "path_following", "path": path}, {"type": "path_following"},
                                      duration=25.0, start=start, dt=0.002)
    samples = [task.observe(t, Pose(x, y, th))["reference"] for t, x, y, th in zip(traj.t, traj.x, traj.y, traj.theta)]
    b = np.array([s.b for s in samples])
    e = np.array([s.heading_error for s in samples])
    assert abs(b[0]) > 0.3
    assert abs(b[-1]) < 1e-4 and abs(e[-1]) < 1e-4
    if path["type"] == "line":  # mu = 0: V = b^2/2 + v_L e^2/(2 k1) is a Lyapunov function
        V = np.array([scenario.controller.params.lyapunov(bi, ei) for bi, ei in zip(b, e)])
        assert np.max(np.diff(V)) <= 1e-7 * V[0]


def test_curvature_feedforward_keeps_the_robot_on_the_corner_arcs() -> None:
    """Once on a polyline, the mu / (1 - mu b) term turns the robot with the arcs: b stays ~0 through them."""
    path = {"type": "polyline", "waypoints": [[0, 0], [3, 0], [3, 3], [0, 3]], "radius": 0.8}
    _, traj, task = _kinematic({"type": "path_following", "path": path}, {"type": "path_following"},
                               duration=22.0, start=[0.3, -0.3, 0.0], dt=0.002)
    b, s = task.path.signed_distances(traj.x, traj.y)
    late = traj.t > 8.0
    assert {task.path.at(si).curvature for si in s[late][::50]} == {0.0, 1.25}  # both arcs and lines
    assert np.max(np.abs(b[late])) < 1e-4


def test_path_following_clamps_the_curvature_singularity() -> None:
    """At or beyond the centre of curvature (1 - mu b <= 0) the denominator is clamped, not inverted."""
    ctrl = CONTROLLERS.get("path_following")()
    p = ctrl.params
    for b in (1.0, 1.3):  # mu b = 1 (the centre) and past it
        sample = PathSample(0.0, 0.0, 0.0, 0.0, curvature=1.0, b=b, heading_error=0.2)
        omega = ctrl.command(Observation(0.0, Pose(0, 0, 0), Twist(0, 0), reference=sample), 0.0).omega
        expected = p.v_L * math.cos(0.2) / p.min_denominator - p.k1 * b * math.sin(0.2) / 0.2 - p.k2 * 0.2
        assert omega == pytest.approx(expected)


def test_path_sample_signs() -> None:
    task = TASKS.get("path_following")(TASKS.get("path_following").Params(path=LINE_45))
    sample = task.observe(0.0, Pose(0.0, 1.0, math.pi / 2))["reference"]  # left of the line, turned left
    assert sample.b == pytest.approx(math.sqrt(0.5))
    assert sample.heading_error == pytest.approx(math.pi / 4)
    assert (sample.x, sample.y) == pytest.approx((0.5, 0.5))


# ----------------------------------------------------------------------------------------------
# input-output linearization
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("k_p, k_v", [(1.0, 2.5), (4.0, 2.0)])  # real poles -0.5, -2; complex -1 +- 1.73i
def test_io_linearization_error_obeys_the_pd_dynamics(k_p: float, k_v: float) -> None:
    """e = y - y_d satisfies e'' + K_v e' + K_p e = 0 (input/output linearization with PD)."""
    reference = {"type": "circle", "radius": 1.5, "timing": {"type": "constant", "speed": 0.3}}
    scenario, traj, task = _kinematic({"type": "tracking", "reference": reference},
                                      {"type": "io_linearization", "k_p": k_p, "k_v": k_v, "x_m": 0.2},
                                      duration=6.0, start=[0.3, -1.8, 0.4])
    ctrl = CONTROLLERS.get("io_linearization")(scenario.controller.params)
    e = np.array([ctrl.point(x, y, th) - ctrl.desired(task.trajectory.sample(t))[0]
                  for t, x, y, th in zip(traj.t, traj.x, traj.y, traj.theta)])
    de0 = -ctrl.desired(task.trajectory.sample(0.0))[1]  # the robot starts at rest: y' = 0
    A = np.array([[0.0, 1.0], [-k_p, -k_v]])
    lam, vecs = np.linalg.eig(A)
    expected = np.empty_like(e)
    for axis in range(2):
        coeff = np.linalg.solve(vecs, np.array([e[0, axis], de0[axis]]))
        expected[:, axis] = np.real((vecs[0] * coeff) @ np.exp(np.outer(lam, traj.t)))
    scale = np.max(np.abs(expected))
    assert scale > 0.2
    np.testing.assert_allclose(e, expected, atol=5e-3 * scale)


def test_io_linearization_refuses_a_point_on_the_wheel_axis() -> None:
    raw = wmrsim.scenario.read_yaml(wmrsim.scenario.resolve_path("line_tracking_io_linearization"))
    raw["controller"]["x_m"] = 0.0
    with pytest.raises(wmrsim.ScenarioError, match=r"controller.x_m: .*wheel axis.*singular"):
        wmrsim.load_scenario(raw)
    raw["controller"]["x_m"] = -0.1  # off the axis but behind it: breaks a condition (needs --force)
    with pytest.raises(wmrsim.ScenarioError, match=r"x_m > 0"):
        wmrsim.load_scenario(raw)
    assert wmrsim.load_scenario(raw, force=True).controller.params.x_m == -0.1


def test_gain_conditions_are_enforced() -> None:
    raw = wmrsim.scenario.read_yaml(wmrsim.scenario.resolve_path("line_tracking"))
    raw["controller"]["k2"] = -1.0
    with pytest.raises(wmrsim.ScenarioError, match=r"k2 > 0 \(got k2=-1.0\)"):
        wmrsim.load_scenario(raw)


# ----------------------------------------------------------------------------------------------
# MuJoCo plant through computed torque
# ----------------------------------------------------------------------------------------------
@functools.cache
def _bundled(name: str, plant: str = "mujoco"):
    scenario = wmrsim.load_scenario(name, overrides=[f"plant={plant}"])
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None
    return scenario, traj, TASKS.get(scenario.task.type)(scenario.task.params)


def _rms_after_transient(name: str) -> float:
    _, traj, task = _bundled(name)
    return metrics.compute(("rms_cross_track_error",), traj, task)["rms_cross_track_error"]


@pytest.mark.parametrize("name", ["line_tracking", "line_tracking_path_following"])
def test_line_tracking_reaches_2mm_after_10s(name: str) -> None:
    scenario, _, _ = _bundled(name)
    assert scenario.plant is Plant.mujoco and scenario.task.params.transient == 10.0
    assert tuple(scenario.starts[0]) == (3.0, 1.0, 0.0)
    assert _rms_after_transient(name) <= 0.002


@pytest.mark.parametrize("name", ["circle_tracking", "circle_tracking_lyapunov",
                                  "figure8_tracking", "figure8_tracking_lyapunov"])
def test_circle_and_figure_eight_reach_2cm_after_the_transient(name: str) -> None:
    assert _rms_after_transient(name) <= 0.02


def test_circle_offset_is_the_contact_solvers_side_slip() -> None:
    """The steady offset on the MuJoCo circle comes from a numerical side slip of the turning wheels.

    MuJoCo drives each contact's tangential velocity J qvel toward zero through the reference
    acceleration -b J qvel, b = 2 / (dmax timeconst), but its constraint acceleration J qacc omits
    Jdot qvel, which for a wheel rolling at v while yawing at omega is v omega sideways. The steady
    state therefore slides outward at v omega / b = v omega dmax timeconst / 2 (models/diffdrive.xml).

    Kanayama's law then settles where e1 = omega_r e2 / k1, k2 e2 = -k3 sin e3 and
    v_r sin e3 = v_s + omega_r e1, i.e. e2 (1 + k3 omega_r^2 / (k1 k2 v_r)) = -(k3 / k2) v_s / v_r,
    with v_s the sideways velocity of P along the recorded path: qvel's under RK4 (the default); a
    semi-implicit step (implicitfast) would move the pose with the end-of-step velocity and add
    v omega dt / 2. The kinematic plant has no slip and no offset.
    """
    scenario, traj, task = _bundled("circle_tracking")
    p = scenario.controller.params
    v_r, omega_r = 0.3, 0.3
    late = traj.t > traj.t[-1] - 4.0
    from wmrsim.robots import ROBOTS
    from wmrsim.world import build_world

    model = build_world(ROBOTS.get("diffdrive")(), scenario.starts[0], timestep=scenario.timestep).model
    wheel = model.geom("diffdrive/wheel_left")
    timeconst, dmax = float(wheel.solref[0]), float(wheel.solimp[1])
    qvel_slip = float(np.mean(traj.lateral_velocity[late]))
    assert qvel_slip == pytest.approx(-v_r * omega_r * dmax * timeconst / 2.0, rel=0.03)

    lateral = -np.sin(traj.theta) * np.gradient(traj.x, traj.t) + np.cos(traj.theta) * np.gradient(traj.y, traj.t)
    v_s = float(np.mean(lateral[late]))
    assert v_s == pytest.approx(qvel_slip, rel=0.03)
    e2 = float(np.mean(_pose_errors(traj, task)[late, 1]))
    predicted = -(p.k3 / p.k2) * v_s / v_r / (1.0 + p.k3 * omega_r**2 / (p.k1 * p.k2 * v_r))
    assert predicted > 1e-4  # outside the circle (e2 > 0: the reference is to the robot's left)
    assert e2 == pytest.approx(predicted, rel=0.05)
    _, kin_traj, kin_task = _bundled("circle_tracking", "kinematic")
    assert abs(np.mean(_pose_errors(kin_traj, kin_task)[kin_traj.t > kin_traj.t[-1] - 4.0, 1])) < 0.1 * abs(e2)


def test_time_to_track_is_when_the_band_is_entered_for_good() -> None:
    _, traj, task = _bundled("line_tracking")
    t_in = metrics.compute(("time_to_track",), traj, task)["time_to_track"]
    ct = np.abs(task.cross_track_errors(traj))
    assert ct[traj.t >= t_in].max() <= 0.02 < ct[traj.t < t_in][-1]


def test_reference_path_is_drawn_without_collision() -> None:
    from wmrsim.robots import ROBOTS
    from wmrsim.world import build_world

    scenario = wmrsim.load_scenario("figure8_tracking")
    task = TASKS.get("tracking")(scenario.task.params)
    world = build_world(ROBOTS.get("diffdrive")(), scenario.starts[0], timestep=0.001, decorate=task.decorate)
    model = world.model
    marks = [i for i in range(model.ngeom) if model.geom(i).name.startswith("reference_")]
    assert len(marks) >= 180  # a 9.1 m eight drawn in pieces of at most 5 cm
    assert all(model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0 for i in marks)
    mid = np.array([model.geom_pos[i][:2] for i in marks])  # chord midpoints, sagitta <= 0.05^2 mu_max / 8
    sagitta = 0.05**2 * (4.79 / 1.5) / 8.0
    assert np.max(np.abs(task.path.signed_distances(mid[:, 0], mid[:, 1])[0])) <= sagitta
