"""wmrsim.env: the dm_env contract, equivalence with ``wmrsim run``, rewards, divergence, Gymnasium.

Durations are cut (``duration=...`` overrides) so that episodes end within the tests; one full
parking case checks that result() equals run_case on a passing case.
"""

from __future__ import annotations

import math

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

import wmrsim
from wmrsim.env import make, register_gymnasium
from wmrsim.env import rewards
from wmrsim.runner import ClosedLoop, run_case, score_case, simulate
from wmrsim.scenario import bundled_scenarios

ARRAYS = ("t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd", "lateral_velocity", "inputs",
          "joint_rates", "saturated", "qpos")
#: the columns the command at a sample writes; the env's final sample (t = duration) holds the last
#: action where wmrsim run records one more controller command (one that acts on nothing)
COMMANDED = ("v_cmd", "omega_cmd", "inputs", "saturated")
#: metrics of the state alone, which the final sample's command cannot change
STATE_METRICS = ("final_position_error", "final_heading_error", "settling_time", "path_length",
                 "max_lateral_slip", "kinematic_deviation", "rms_position_error", "max_position_error",
                 "rms_cross_track_error", "max_cross_track_error")


def short(name: str, duration: float = 0.1, *extra: str) -> wmrsim.Scenario:
    """Bundled scenario ``name`` cut to ``duration`` [s] (no transient left out of the metrics)."""
    return wmrsim.load_scenario(name, overrides=[f"duration={duration}", "task.transient=0.0", *extra])


def drive_with_scenario_controller(env):
    """Step the env with the scenario's own controller until LAST; the time steps."""
    steps = [env.reset()]
    while not steps[-1].last():
        steps.append(env.step(env.scenario_action()))
    return steps


def run_holding_the_last_command(scenario, case):
    """The runner's own loop driven as the env drives it: the scenario's controller at every control
    instant before t = duration, its last command held for the final sample; the scored case."""
    start = scenario.starts[case]
    loop = ClosedLoop(scenario, start, case=case)
    twist = None
    while not loop.done:
        obs = loop.observe()
        if obs is None:
            break
        if twist is None or loop.step < loop.n_steps:
            twist = loop.controller.command(obs, obs.t)
        loop.apply(twist)
    traj, diverged = loop.finish()
    return score_case(scenario, start, traj, diverged, case=case)


# ----- the dm_env contract (dm_env.test_utils) -------------------------------------------------
class _Contract(test_utils.EnvironmentTestMixin):
    scenario = ""
    action = "twist"

    def make_object_under_test(self):
        return make(short(self.scenario), case=None, action=self.action, seed=0)

    def make_action_sequence(self):
        """Random actions inside the action spec: 30 steps, so two 10-step episodes (and their resets) end."""
        spec = self.environment.action_spec()
        rng = np.random.default_rng(1)
        for _ in range(30):
            yield rng.uniform(spec.minimum, spec.maximum)


class PoseContractTest(_Contract, absltest.TestCase):
    scenario = "parking"


class PoseInputsContractTest(_Contract, absltest.TestCase):
    scenario = "parking"
    action = "inputs"


class TrackingContractTest(_Contract, absltest.TestCase):
    scenario = "line_tracking"


class WallContractTest(_Contract, absltest.TestCase):
    scenario = "wall_following"


class CarContractTest(_Contract, absltest.TestCase):
    scenario = "car_line_tracking"


class CarInputsContractTest(_Contract, absltest.TestCase):
    scenario = "car_line_tracking"
    action = "inputs"


@pytest.mark.parametrize("name", bundled_scenarios())
def test_every_bundled_scenario_observes_inside_its_specs(name):
    env = make(short(name, 0.05), case=0)
    steps = drive_with_scenario_controller(env)
    scenario = env.scenario
    # reset's FIRST, then one step per control period (a shorter last one counts), the LAST at t = duration
    assert len(steps) == env.episode_steps + 1 == math.ceil(round(0.05 / scenario.timestep)
                                                            / scenario.steps_per_control) + 1
    assert steps[-1].observation["time"][0] == pytest.approx(0.05, abs=scenario.timestep / 2)
    specs = env.observation_spec()
    for ts in steps:
        assert list(ts.observation) == list(specs)
        for key, spec in specs.items():
            spec.validate(ts.observation[key])
    assert steps[-1].discount == 1.0  # reached the duration: a truncation, not a termination


# ----- equivalence with wmrsim run ------------------------------------------------------------
@pytest.mark.parametrize("name, case", [("parking", 3), ("line_tracking", 0), ("wall_following", 1),
                                        ("car_line_tracking", 0), ("goalkeeper_shots", 2)])
def test_env_with_the_scenario_controller_is_wmrsim_run(name, case):
    """Same trajectory as simulate() to 1e-12 (bit-identical, in fact), but for the final sample's
    command (held by the env); result() equals the runner's loop scored with that command held, and
    run_case on every metric of the state."""
    scenario = short(name, 1.5)
    env = make(scenario, case=case)
    drive_with_scenario_controller(env)
    result = env.result()
    reference, _ = simulate(scenario, scenario.starts[case], case=case)
    for column in ARRAYS:
        ours, theirs = getattr(result.trajectory, column), getattr(reference, column)
        assert ours.shape == theirs.shape
        rows = slice(0, -1) if column in COMMANDED else slice(None)
        assert np.max(np.abs(ours[rows].astype(float) - theirs[rows].astype(float)), initial=0.0) <= 1e-12, column
    assert result.to_dict() == run_holding_the_last_command(scenario, case).to_dict()
    expected = run_case(scenario, scenario.starts[case], case=case)
    assert result.status == expected.status and result.failed == expected.failed
    for metric in STATE_METRICS:
        if metric in expected.metrics:
            assert result.metrics[metric] == expected.metrics[metric], metric


def test_result_on_a_full_parking_case_passes_as_wmrsim_run_does():
    scenario = wmrsim.load_scenario("parking")
    env = make(scenario, case=0)
    steps = drive_with_scenario_controller(env)
    assert len(steps) - 1 == env.episode_steps == 1200  # 12 s / 10 ms after reset's FIRST
    result = env.result()
    assert result.passed and result.failed == []
    assert result.to_dict() == run_holding_the_last_command(scenario, 0).to_dict()
    expected = run_case(scenario, scenario.starts[0], case=0)
    for metric, value in expected.metrics.items():  # settled: the final sample's command barely differs
        assert result.metrics[metric] == (value if metric in STATE_METRICS else pytest.approx(value, rel=1e-6))


def test_result_fails_when_the_agent_does_not_do_the_job():
    """Standing still on parking: the same scoring fails final_position_error."""
    env = make(short("parking", 2.0), case=0)
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.zeros(2))
    result = env.result()
    assert not result.passed and "final_position_error" in result.failed
    assert result.metrics["final_position_error"] == pytest.approx(1.8, abs=1e-3)


def test_result_needs_a_finished_episode():
    env = make(short("parking"), case=0)
    env.reset()
    env.step(np.zeros(2))
    with pytest.raises(RuntimeError, match="finished episode"):
        env.result()


# ----- observations and rewards -----------------------------------------------------------------
def test_observations_are_the_recorded_state_at_each_control_instant():
    scenario = short("line_tracking", 0.5)
    env = make(scenario, case=0)
    steps = drive_with_scenario_controller(env)
    traj = env.result().trajectory
    every = scenario.steps_per_control
    for k, ts in enumerate(steps[:-1]):
        i = k * every
        np.testing.assert_array_equal(ts.observation["time"], [traj.t[i]])
        np.testing.assert_array_equal(ts.observation["pose"], [traj.x[i], traj.y[i], traj.theta[i]])
        np.testing.assert_array_equal(ts.observation["twist"], [traj.v[i], traj.omega[i]])
        sample = env._task.trajectory.sample(traj.t[i])
        np.testing.assert_array_equal(ts.observation["reference"][:3], [sample.x, sample.y, sample.theta])


def test_wall_and_goalkeeper_observe_relative_measurements_only():
    for name in ("wall_following", "goalkeeper_arc"):
        env = make(short(name), case=0)
        assert "pose" not in env.observation_spec()
        assert "reference" in env.observation_spec()
    # wall_following: the wall face is y = 0 on the robot's right, set distance 0.5 m; case 2 starts
    # at (0.3, 0.5) heading 0.3 rad
    distance, angle, desired, side = make(short("wall_following"), case=2).reset().observation["reference"]
    assert (distance, angle, desired, side) == (pytest.approx(0.5), pytest.approx(0.3), 0.5, 1.0)


def test_rewards_add_up_to_the_task_error_over_the_recorded_samples():
    """sum over steps of reward * samples recorded == -sum of the task's error over the trajectory."""
    scenario = short("line_tracking", 1.0)
    env = make(scenario, case=0)
    steps = drive_with_scenario_controller(env)
    traj = env.result().trajectory
    every = scenario.steps_per_control
    counts = [every] * (len(steps) - 2) + [every + 1]  # the last step records its period and the final sample
    total = sum(ts.reward * n for ts, n in zip(steps[1:], counts))
    errors = rewards.error_signal(env._task, traj)
    assert sum(counts) == len(traj)
    assert total == pytest.approx(-np.sum(errors), rel=1e-12)
    # the error is the distance from the reference position at the same time (Kanayama et al. 1990)
    x_r, y_r, _ = env._task.trajectory.poses(traj.t)
    np.testing.assert_allclose(errors, np.hypot(traj.x - x_r, traj.y - y_r), atol=1e-12)


def test_pose_reward_weighs_heading_by_the_settling_bands():
    env = make(short("parking", 0.3), case=1)
    steps = drive_with_scenario_controller(env)
    m = env.result().metrics
    errors = rewards.error_signal(env._task, env.result().trajectory)
    assert errors[-1] == pytest.approx(m["final_position_error"] + 0.02 / 0.05 * m["final_heading_error"])
    last = env.scenario.steps_per_control + 1  # the last step's period and the final sample
    assert steps[-1].reward == pytest.approx(-np.mean(errors[-last:]), rel=1e-12)


# ----- episodes ---------------------------------------------------------------------------------
def test_seeded_random_cases_are_reproducible_and_start_at_their_pose():
    scenario = short("parking")
    draws = []
    for seed in (7, 7, 8):
        env = make(scenario, case=None, seed=seed)
        cases = []
        for _ in range(6):
            pose = env.reset().observation["pose"]
            cases.append(env.loop.case)
            start = scenario.starts[env.loop.case]
            np.testing.assert_allclose(pose[:2], [start.x, start.y], atol=1e-9)
        draws.append(cases)
    assert draws[0] == draws[1] and draws[0] != draws[2]
    env = make(scenario, case=5)
    env.reset()
    assert env.loop.case == 5
    with pytest.raises(ValueError, match="cases 0..7"):
        make(scenario, case=8)


def test_a_non_finite_action_diverges_with_discount_zero():
    env = make(short("parking", 1.0), case=0)
    env.reset()
    env.step(np.zeros(2))
    ts = env.step(np.array([math.nan, 0.0]))
    assert ts.last() and ts.discount == 0.0
    result = env.result()
    assert result.status == "diverged" and "non-finite" in result.reason
    assert env.step(np.zeros(2)).first()  # the next step starts a new episode


def test_full_torque_runs_away_and_ends_with_discount_zero_and_the_rest_charged():
    """Held full wheel torque on parking with v_max = 0.05 m/s: v passes 5 v_max, the case diverges."""
    scenario = short("parking", 3.0, "limits.v_max=0.05")
    env = make(scenario, case=0, action="inputs")
    high = env.action_spec().maximum
    ts = env.reset()
    rewards_seen = []
    while not ts.last():
        ts = env.step(high)
        rewards_seen.append(ts.reward)
    assert ts.discount == 0.0
    result = env.result()
    assert result.status == "diverged" and "runaway" in result.reason
    assert env.steps_done < env.episode_steps
    remaining = env.episode_steps - env.steps_done
    assert remaining > 0 and env._last_error > 0.0
    assert ts.reward <= -remaining * env._last_error  # the rest of the episode charged at the last error
    assert ts.reward < 50 * min(rewards_seen[:-1])


# ----- raw actuator inputs ----------------------------------------------------------------------
def test_held_inputs_are_what_the_wheels_get_clipped_to_their_limits():
    scenario = short("parking", 0.5)
    env = make(scenario, case=0, action="inputs")
    spec = env.action_spec()
    limit = scenario.drive.torque_limit  # the diff drive's current limit, its ctrlrange [N m]
    np.testing.assert_array_equal(spec.maximum, [limit, limit])
    ts = env.reset()
    held = np.array([0.2, 1.5])  # the right wheel beyond its 0.88 N m limit
    while not ts.last():
        ts = env.step(held)
    traj = env.result().trajectory
    np.testing.assert_array_equal(traj.inputs, np.tile([0.2, limit], (len(traj), 1)))
    assert traj.saturated.all()
    assert traj.v[-1] > 0.05 and traj.omega[-1] > 0.05  # more torque on the right: forward, turning left


def test_equal_torques_drive_straight():
    env = make(short("parking", 0.5), case=0, action="inputs")
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.array([0.3, 0.3]))  # above the gearboxes' 0.132 N m Coulomb friction
    traj = env.result().trajectory
    assert traj.x[-1] - traj.x[0] > 0.01
    assert abs(traj.y[-1] - traj.y[0]) < 1e-4 and abs(traj.theta[-1]) < 1e-3
    assert not traj.saturated.any()


def test_inputs_need_the_mujoco_plant():
    with pytest.raises(ValueError, match="needs the MuJoCo plant"):
        make(short("parking", 0.1, "plant=kinematic"), action="inputs")


# ----- physics and rendering --------------------------------------------------------------------
def test_physics_shares_the_loops_data_and_renders_without_changing_the_run():
    scenario = short("parking", 0.3)
    env = make(scenario, case=2)
    ts = env.reset()
    frames = []
    while not ts.last():
        ts = env.step(env.scenario_action())
        if env.steps_done % 10 == 0:
            physics = env.physics
            assert physics.data.ptr is env.loop.data
            frames.append(physics.render(48, 64, camera_id="top_down"))
    assert len(frames) == 3
    for frame in frames:
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
        assert frame.std() > 5.0  # not blank: floor, robot and goal marker
    reference, _ = simulate(scenario, scenario.starts[2], case=2)
    np.testing.assert_array_equal(env.result().trajectory.qpos, reference.qpos)


# ----- Gymnasium --------------------------------------------------------------------------------
gymnasium = pytest.importorskip("gymnasium", reason="the Gymnasium adapter needs wmrsim[gym]")


def test_every_bundled_scenario_is_registered():
    ids = register_gymnasium()
    assert ids == [f"wmrsim/{name}-v0" for name in bundled_scenarios()]
    assert all(env_id in gymnasium.registry for env_id in ids)


@pytest.mark.parametrize("action", ["twist", "inputs"])
def test_gymnasium_check_env_passes(action):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("wmrsim/parking-v0", scenario=short("parking", 0.2), case=None, action=action,
                         render_mode="rgb_array", width=64, height=48)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    first_case = info["case"]
    assert env.reset(seed=3)[1]["case"] == first_case
    terminated = truncated = False
    n = 0
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        n += 1
    assert truncated and not terminated and n == 20  # 0.2 s / 10 ms
    assert info["t"] == pytest.approx(0.2) and obs["time"][0] == pytest.approx(0.2)
    assert env.unwrapped.result().status == "ok"
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.std() > 5.0


def test_gymnasium_reports_divergence_as_terminated():
    env = gymnasium.make("wmrsim/parking-v0", scenario=short("parking", 1.0))
    env.reset(seed=0)
    _, _, terminated, truncated, info = env.step(np.array([math.nan, 0.0]))
    assert terminated and not truncated and "non-finite" in info["diverged"]


def test_gymnasium_make_by_name_builds_the_bundled_scenario():
    env = gymnasium.make("wmrsim/wall_following-v0")
    assert env.unwrapped.env.scenario.name == "wall_following"
    assert set(env.observation_space.spaces) == {"time", "twist", "reference"}
    assert isinstance(env.unwrapped.env, dm_env.Environment)


# ----- bad input and the tuning example -----------------------------------------------------------
def test_a_wrong_sized_action_is_refused_with_the_expected_size():
    env = make(short("parking"), case=0, action="inputs")
    env.reset()
    with pytest.raises(ValueError, match="expected an action of 2 values"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"action 'torques': expected one of \['twist', 'inputs'\]"):
        make(short("parking"), action="torques")


def test_tune_gains_parametrization_keeps_the_polar_law_stable():
    """Every point of the search space satisfies k_rho > 0, k_beta < 0, k_alpha > k_rho."""
    import importlib.util
    from pathlib import Path

    from wmrsim.controllers.pose import PolarPoseParams

    path = Path(__file__).parents[1] / "examples" / "tune_gains.py"
    spec = importlib.util.spec_from_file_location("tune_gains", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    np.testing.assert_allclose(module.to_gains(module.to_u(module.SEED_GAINS)), module.SEED_GAINS, rtol=1e-12)
    for u in np.random.default_rng(0).normal(0.0, 3.0, size=(200, 3)):
        k_rho, k_alpha, k_beta = module.to_gains(u)
        assert PolarPoseParams(k_rho=k_rho, k_alpha=k_alpha, k_beta=k_beta).violated_conditions() == []
