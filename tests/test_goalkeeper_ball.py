"""The goalkeeper's world: the ball's rolling deceleration, a bounce off a post, goals and saves,
the perfect keeper's reachability, and save_rate scored over the scenario's cases."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim import metrics
from wmrsim.field import BallSpec, GoalSpec, add_ball, add_goal
from wmrsim.kinematics import Pose
from wmrsim.resources import model_path
from wmrsim.runner import CaseResult, aggregate, make_task, simulate
from wmrsim.scenario import ScenarioError
from wmrsim.tasks.goalkeeper import SHELL_K


def _world(ball: BallSpec, at: tuple[float, float], *, goal: GoalSpec | None = None):
    arena = mujoco.MjSpec.from_file(str(model_path("arena.xml")))
    if goal is not None:
        add_goal(arena, goal)
    add_ball(arena, ball, at)
    model = arena.compile()
    return model, mujoco.MjData(model)


def _roll(model, data, velocity: tuple[float, float], radius: float, seconds: float) -> np.ndarray:
    """Kick the ball rolling without slip; returns (t, x, y, vx, vy) per step."""
    adr = model.joint("ball").dofadr[0]
    data.qvel[adr : adr + 3] = (*velocity, 0.0)
    data.qvel[adr + 3 : adr + 6] = (-velocity[1] / radius, velocity[0] / radius, 0.0)
    qadr = model.joint("ball").qposadr[0]
    rows = []
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        rows.append((data.time, data.qpos[qadr], data.qpos[qadr + 1], data.qvel[adr], data.qvel[adr + 1]))
    return np.array(rows)


def test_the_ball_is_a_size_5_shell():
    model, _ = _world(BallSpec(), (0.0, 0.0))
    ball = model.body("ball")
    assert ball.mass[0] == pytest.approx(0.43)
    assert ball.inertia[0] == pytest.approx(SHELL_K * 0.43 * 0.11**2, rel=1e-6)  # I = 2/3 m R^2
    assert model.geom("ball").condim[0] == 6


def test_a_rolling_ball_decelerates_at_the_chosen_carpet_like_rate():
    spec = BallSpec()
    predicted = 9.81 * spec.rolling_friction / (spec.radius * (1.0 + SHELL_K))
    model, data = _world(spec, (0.0, 0.0))
    rows = _roll(model, data, (3.0, 0.0), spec.radius, 4.0)
    window = (rows[:, 0] > 0.2) & (rows[:, 0] < 4.0)
    slope = np.polyfit(rows[window, 0], rows[window, 3], 1)[0]
    assert -slope == pytest.approx(predicted, rel=0.03)  # 0.508 m/s^2 predicted, 0.509 measured
    assert 0.3 < -slope < 0.8  # carpet; regulation grass is ~1.8 m/s^2 (3 m/s stops in 1.7 s)
    assert abs(rows[-1, 4]) < 1e-3  # it rolls straight


def test_with_condim_3_the_ball_never_slows():
    spec = BallSpec()
    model, data = _world(spec, (0.0, 0.0))
    model.geom("ball").condim = 3
    rows = _roll(model, data, (3.0, 0.0), spec.radius, 3.0)
    assert rows[-1, 3] > 0.99 * 3.0


def test_the_ball_bounces_off_a_post():
    goal = GoalSpec()
    spec = BallSpec()
    post_x, post_y = -goal.post_radius, goal.width / 2.0 + goal.post_radius  # the left post's axis
    model, data = _world(spec, (1.5, post_y), goal=goal)
    rows = _roll(model, data, (-2.0, 0.0), spec.radius, 2.0)
    contact = post_x + goal.post_radius + spec.radius
    assert rows[:, 1].min() > contact - 0.01  # it never went through the post (1 cm of soft contact)
    hit = int(np.argmin(rows[:, 1]))
    v_in, v_out = -rows[hit - 20, 3], rows[hit + 20 : hit + 100, 3].max()
    # a football off a post: the normal speed comes back reduced (damping ratio 0.12: e ~ 0.7)
    assert 0.5 < v_out / v_in < 0.9
    assert abs(rows[-1, 4]) < 1e-6  # a head-on hit: no sideways velocity
    assert rows[-1, 1] > contact  # it ends in front of the post; its old topspin, now backspin, stops it


def _shots_scenario(**task) -> wmrsim.Scenario:
    raw = wmrsim.load_scenario("goalkeeper_shots").raw
    raw = {**raw, "task": {**raw["task"], **task}}
    return wmrsim.load_scenario(raw)


def test_an_undefended_shot_is_a_goal_and_ends_in_the_net():
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["start=[3.0, 5.5, 0.0]", "duration=4.0"])
    case = 1  # centre-fast: 5 m/s from 6.5 m at the goal centre; the keeper starts 5 m away
    traj, diverged = simulate(scenario, scenario.starts[case], case=case)
    assert diverged is None
    task = make_task(scenario, case)
    assert metrics.METRICS.get("saved").fn(traj, task) == 0.0
    assert metrics.METRICS.get("intercept_error").fn(traj, task) is None
    goal = scenario.task.params.goal
    assert traj.extra["ball_x"][-1] > -goal.depth - 0.02  # the net stopped it


def test_a_ball_that_stops_short_is_saved_and_reachable():
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["task.shot_speed=1.5", "duration=3.0"])
    task = make_task(scenario, 0)  # 1.5 m/s rolls 2.2 m: it stops 4.3 m in front of the goal
    assert task.reachable(scenario.starts[0], v_max=1.2, a_max=0.8)
    traj, _ = simulate(scenario, scenario.starts[0], case=0)
    assert metrics.METRICS.get("saved").fn(traj, task) == 1.0


def test_reachability_matches_the_time_optimal_point_keeper():
    """A ball rolling parallel to the goal normal at lateral distance L from a keeper at the goal line.

    The keeper must cover L - (block_radius + R) before the ball reaches the line; a point starting
    at rest with |a| <= a_max, |v| <= v_max covers a t^2/2 up to v_max/a_max, then v_max per second.
    """
    scenario = wmrsim.load_scenario("goalkeeper_shots")
    p = scenario.task.params
    v_max, a_max, start_x = 1.2, 0.8, 6.0
    keeper = Pose(0.2, 0.0, 0.0)
    block = p.block_radius + p.ball.radius

    def reach(t: float) -> float:
        return 0.5 * a_max * t * t if t <= v_max / a_max else v_max**2 / (2 * a_max) + v_max * (t - v_max / a_max)

    for lateral, speed in [(0.9, 4.0), (0.9, 8.0), (0.6, 6.0), (0.6, 12.0)]:
        sc = _shots_scenario(shots=[{"from": [start_x, lateral], "to": [0.0, lateral], "speed": speed}])
        task = make_task(sc, 0)
        a = task.rolling_deceleration()
        # closest approach: the ball passes the keeper's x at distance lateral; it gets there at t_x
        s = start_x - keeper.x
        t_x = (speed - math.sqrt(speed**2 - 2 * a * s)) / a
        expected = reach(t_x) >= lateral - block - 1e-9
        assert task.reachable(keeper, v_max=v_max, a_max=a_max) is expected
        assert expected is (speed < 7.0)  # the chosen cases lie clearly on either side


def test_save_rate_is_scored_on_the_scenario_not_per_case():
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["score={save_rate: {min: 0.5}}"])
    start = scenario.starts[0]

    def case(saved: float, reachable: float) -> CaseResult:
        values = {"saved": saved, "save_rate": saved, "reachable": reachable,
                  "reachable_save_rate": saved if reachable else None, "intercept_error": 0.1 if saved else None}
        return CaseResult(start, "ok", True, [], values)

    result = aggregate(scenario, [case(1.0, 1.0), case(0.0, 1.0), case(0.0, 0.0)], wall_time_s=0.0)
    assert result.metrics["save_rate"] == pytest.approx(1 / 3)
    assert result.metrics["reachable"] == pytest.approx(2 / 3)
    assert result.metrics["reachable_save_rate"] == pytest.approx(0.5)
    assert result.metrics["intercept_error"] == pytest.approx(0.1)  # the worst save
    assert result.metrics["saved"] == 0.0  # worst case
    assert not result.passed  # 1/3 < 0.5, though every case passed
    result = aggregate(scenario, [case(1.0, 1.0), case(0.0, 1.0)], wall_time_s=0.0)
    assert result.passed


def test_one_start_serves_every_shot_and_a_wrong_count_is_refused():
    scenario = wmrsim.load_scenario("goalkeeper_shots")
    assert len(scenario.starts) == len(scenario.task.params.shots) >= 12
    with pytest.raises(ScenarioError, match=r"start: got 2 start poses.*16 cases"):
        wmrsim.load_scenario("goalkeeper_shots", overrides=["start=[[1, 0, 0], [1, 1, 0]]"])
    with pytest.raises(ScenarioError, match=r"task.shots.0.*exactly one of 'aim'"):
        wmrsim.load_scenario("goalkeeper_shots", overrides=["task.shots=[{from: [5, 0], speed: 3}]"])


def test_a_speed_sweep_runs_every_shot_of_each_start():
    from wmrsim.sweep import cases, load_sweep

    sweep = load_sweep(Path(__file__).parents[1] / "sweeps" / "goalkeeper_speed.yaml")
    todo = cases(sweep)
    n_shots = len(wmrsim.load_scenario("goalkeeper_shots").task.params.shots)
    assert len(todo) == 8 * n_shots
    assert [c.task_case for c in todo[:n_shots]] == list(range(n_shots))
    assert {c.params["task.shot_speed"] for c in todo[:n_shots]} == {2.0}
    task = make_task(todo[3].scenario, todo[3].task_case)
    assert np.linalg.norm(task.shot_velocity()) == pytest.approx(2.0)
    assert task.shot.label == "right-corner"


def test_the_ball_path_is_drawn_and_the_caption_names_the_outcome():
    from wmrsim.render import case_caption

    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["start=[3.0, 5.5, 0.0]", "duration=2.0"])
    traj, _ = simulate(scenario, scenario.starts[1], case=1)
    task = make_task(scenario, 1)
    (path,) = task.run_overlays(traj, 500)
    assert path.label == "ball"
    np.testing.assert_allclose(path.xy()[-1], [traj.extra["ball_x"][500], traj.extra["ball_y"][500]])
    np.testing.assert_allclose(path.xy()[0], task.shot.start, atol=1e-9)
    metrics_ = {"saved": 0.0, "reachable": 1.0, "reachable_save_rate": 0.0}
    caption = case_caption(scenario, {"metrics": metrics_, "passed": True, "status": "ok"})
    assert caption.endswith("GOAL")
    assert task.outcome({"saved": 1.0, "reachable": 0.0}) == "SAVED (unreachable)"


class _FixedBall:
    def __init__(self, xy):
        self.position = np.array([xy[0], xy[1], 0.11])


class _World:
    def __init__(self, xy):
        self.ball = _FixedBall(xy)

    def body(self, name):
        assert name == "ball"
        return self.ball


def _readings(noise: dict, n: int = 4000):
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=[f"task.noise={noise}"])
    task = make_task(scenario, 2)
    task.bind(_World((3.0, 1.0)))
    pose = Pose(1.0, 0.0, math.pi / 2)
    return [task.observe(0.01 * k, pose)["reference"] for k in range(n)]


def test_camera_noise_is_seeded_and_has_the_stated_spread_and_dropout_rate():
    exact = _readings({"seed": 0}, n=1)[0]
    noisy = _readings({"range_std": 0.02, "bearing_std": 0.01, "ball_dropout": 0.25, "seed": 7})
    again = _readings({"range_std": 0.02, "bearing_std": 0.01, "ball_dropout": 0.25, "seed": 7})
    assert noisy == again  # one seeded numpy Generator per case
    other = _readings({"range_std": 0.02, "bearing_std": 0.01, "ball_dropout": 0.25, "seed": 8})
    assert noisy != other
    r = np.array([rd.r for rd in noisy])
    alpha = np.array([rd.alpha for rd in noisy])
    assert np.mean(r) == pytest.approx(exact.r, abs=0.002) and np.std(r) == pytest.approx(0.02, rel=0.1)
    assert np.std(alpha - exact.alpha) == pytest.approx(0.01, rel=0.1)
    missed = np.mean([rd.ball_bearing is None for rd in noisy])
    assert missed == pytest.approx(0.25, abs=0.03)
    assert all((rd.ball_bearing is None) == (rd.ball_range is None) for rd in noisy)


def test_the_ball_is_physics_on_the_kinematic_plant_too():
    """The kinematic plant puts the robot where the kinematics say; the ball still rolls and bounces."""
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["plant=kinematic", "duration=3.0"])
    labels = [s.label for s in scenario.task.params.shots]
    case = labels.index("centre-fast")
    traj, _ = simulate(scenario, scenario.starts[case], case=case)
    task = make_task(scenario, case)
    assert metrics.METRICS.get("saved").fn(traj, task) == 1.0
    assert np.min(traj.extra["ball_x"]) > 1.0  # it bounced off the robot on the arc
    assert np.max(np.diff(traj.extra["ball_x"])[1500:]) > 0  # and came back out
    far = wmrsim.load_scenario("goalkeeper_shots", overrides=["plant=kinematic", "duration=3.0", "start=[3.0, 5.5, 0.0]"])
    traj, _ = simulate(far, far.starts[case], case=case)
    assert metrics.METRICS.get("saved").fn(traj, make_task(far, case)) == 0.0
