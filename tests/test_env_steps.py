"""wmrsim.env episodes step once per control period (issue 28: 5 periods gave 6 steps, the last two at one time).

dm_env's contract: ``reset()`` returns the FIRST time step, each ``step()`` a MID one until the LAST.
A scenario of ``duration`` seconds and control period ``T`` gives, after reset, ``ceil(duration / T)``
steps (a shorter last period counts as a step), observed at strictly increasing times, the LAST one
at t = duration. The Gymnasium adapter reports ``truncated`` at that step and not before.
"""

from __future__ import annotations

import math

import dm_env
import numpy as np
import pytest

import wmrsim
from wmrsim.env import make


def scenario(name: str, duration: float, *extra: str) -> wmrsim.Scenario:
    return wmrsim.load_scenario(name, overrides=[f"duration={duration}", "task.transient=0.0", *extra])


def run_episode(env, action):
    steps = [env.reset()]
    while not steps[-1].last():
        steps.append(env.step(action(env)))
        assert len(steps) < 1000, "the episode does not end"
    return steps


ZERO = lambda env: np.zeros(env.action_spec().shape)  # noqa: E731
OWN = lambda env: env.scenario_action()  # noqa: E731

# duration [s] -> (steps after reset, the observation times [s] of those steps) at T = 10 ms, h = 1 ms
CASES = {
    0.05: (5, [0.01, 0.02, 0.03, 0.04, 0.05]),            # a whole number of periods: the case
    0.055: (6, [0.01, 0.02, 0.03, 0.04, 0.05, 0.055]),    # a half period at the end
    0.01: (1, [0.01]),                                     # one period
    0.021: (3, [0.01, 0.02, 0.021]),                       # one physics step at the end
}


@pytest.mark.parametrize("duration", list(CASES))
@pytest.mark.parametrize("name, extra, action, drive", [
    ("parking", (), "twist", ZERO),
    ("parking", (), "inputs", ZERO),
    ("parking", ("plant=kinematic",), "twist", OWN),
    ("car_line_tracking", (), "twist", OWN),
])
def test_one_step_per_control_period_the_last_at_the_duration(name, extra, action, drive, duration):
    env = make(scenario(name, duration, *extra), case=0, action=action)
    assert env.control_timestep() == 0.01 and env.scenario.timestep == 0.001
    n, times = CASES[duration]
    steps = run_episode(env, drive)
    assert env.episode_steps == n
    assert [ts.step_type for ts in steps] == [dm_env.StepType.FIRST] + [dm_env.StepType.MID] * (n - 1) + [
        dm_env.StepType.LAST]
    observed = [float(ts.observation["time"][0]) for ts in steps]
    assert observed[0] == 0.0
    np.testing.assert_allclose(observed[1:], times, rtol=0, atol=1e-12)
    assert all(b > a for a, b in zip(observed, observed[1:]))  # strictly increasing: no repeated last one
    assert steps[-1].discount == 1.0 and steps[-1].reward is not None and all(ts.discount == 1.0 for ts in steps[1:])
    for ts in steps:
        for key, spec in env.observation_spec().items():
            spec.validate(ts.observation[key])
    # the whole case was recorded, t = 0 .. duration, and the LAST observation is its final sample
    traj = env.result().trajectory
    assert len(traj) == round(duration / 0.001) + 1 and traj.t[-1] == pytest.approx(duration, abs=1e-12)
    if "pose" in steps[-1].observation:
        np.testing.assert_array_equal(steps[-1].observation["pose"], [traj.x[-1], traj.y[-1], traj.theta[-1]])
    if env.scenario.plant.value == "mujoco":  # (the kinematic plant records the twist it then applies)
        np.testing.assert_array_equal(steps[-1].observation["twist"], [traj.v[-1], traj.omega[-1]])
    assert env.step(drive(env)).first()  # and a step after LAST starts the next episode


def test_the_last_step_is_observed_after_the_previous_state_moved():
    """The issue's symptom: the last two observations were the same state. Now the robot moves between them."""
    env = make(scenario("parking", 0.05), case=0, action="inputs")
    steps = run_episode(env, lambda env: np.array([0.4, 0.4]))
    assert steps[-1].observation["twist"][0] > steps[-2].observation["twist"][0] > 0.0


def test_the_final_sample_holds_the_last_action():
    """The final sample (t = duration) records the action of the last step, held (zero-order hold)."""
    env = make(scenario("parking", 0.05), case=0, action="inputs")
    env.reset()
    for k in range(5):
        env.step(np.array([0.1 * (k + 1), -0.1 * (k + 1)]))
    traj = env.result().trajectory
    np.testing.assert_array_equal(traj.inputs[-11:], np.tile([0.5, -0.5], (11, 1)))
    np.testing.assert_array_equal(traj.inputs[-12], [0.4, -0.4])


def test_rewards_cover_every_sample_once():
    """Step k's reward averages the task's error over the samples it recorded: its period, and for the
    last step the final sample too; together they cover the trajectory exactly once."""
    from wmrsim.env import rewards

    env = make(scenario("parking", 0.055), case=2)
    steps = run_episode(env, OWN)
    errors = rewards.error_signal(env._task, env.result().trajectory)
    bounds = [0, 10, 20, 30, 40, 50, 56]  # a half period and the final sample at the end
    assert len(errors) == bounds[-1]
    for ts, a, b in zip(steps[1:], bounds, bounds[1:]):
        assert ts.reward == pytest.approx(-np.mean(errors[a:b]), rel=1e-12)


def test_a_non_finite_action_on_the_last_step_terminates_it():
    env = make(scenario("parking", 0.05), case=0)
    env.reset()
    for _ in range(4):
        assert env.step(np.zeros(2)).mid()
    ts = env.step(np.array([math.nan, 0.0]))
    assert ts.last() and ts.discount == 0.0
    assert env.result().status == "diverged"


def test_the_last_observation_of_a_shorter_period_is_the_odometry_estimate_over_that_period():
    """With odometry the controller sees the encoders' estimate; over a half period at the end its
    twist is the increments divided by the half period (not by a whole one), so it tracks the truth."""
    env = make(scenario("line_tracking_odometry", 3.005), case=0)  # cruising at 0.6 m/s by t = 3 s
    steps = run_episode(env, OWN)
    assert env.episode_steps == 301
    assert steps[-1].observation["time"][0] == pytest.approx(3.005, abs=1e-12)
    traj = env.result().trajectory
    v_estimate, v_true = steps[-1].observation["twist"][0], traj.v[-1]
    assert v_true == pytest.approx(0.6, abs=0.01)
    # within the encoders' quantization (0.6 mm per tick over 5 ms); a whole period's divisor would halve it
    assert v_estimate == pytest.approx(v_true, rel=0.25)


# ----- examples/tune_gains.py ----------------------------------------------------------------------
def tune_gains():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "examples" / "tune_gains.py"
    spec = importlib.util.spec_from_file_location("tune_gains", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: parking cut to 3 s from its two slowest starts (the ones facing away from the goal), about 3 s a sweep
SHORT_PARKING = ("duration=3", "start=[[0.0, 1.8, 3.1416], [1.2728, -1.2728, -2.3562]]")


def test_tune_gains_beats_the_scenario_gains_on_its_own_score():
    """docs/env.md: on parking (and this shortened parking) one compass sweep already finds better gains."""
    from wmrsim.controllers.pose import PolarPoseParams

    module = tune_gains()
    problem = wmrsim.load_scenario("parking", overrides=list(SHORT_PARKING))
    found = module.search(module.Episodes(problem, workers=1), module.scenario_gains(problem), sweeps=1)
    assert found.seed == (3.0, 8.0, -1.5) and found.episodes == 7 * 2 and found.evaluations == 7
    # the score is the env's mean return: the scenario's own controller driving the env gives the seed's
    own = [sum(ts.reward for ts in run_episode(make(problem, case=c), OWN)[1:]) for c in range(2)]
    assert found.seed_return == pytest.approx(np.mean(own), rel=1e-12)
    assert found.best_return >= found.seed_return  # never worse, by construction
    assert found.improved and found.best_return > found.seed_return and not found.flat  # strictly better here
    assert found.improvement > 0.05 and found.best != found.seed
    k_rho, k_alpha, k_beta = found.best
    assert PolarPoseParams(k_rho=k_rho, k_alpha=k_alpha, k_beta=k_beta).violated_conditions() == []


def test_tune_gains_prints_the_improvement(capsys):
    module = tune_gains()
    argv = [arg for pair in SHORT_PARKING for arg in ("--set", pair)] + ["--sweeps", "1", "--workers", "1"]
    assert module.main(argv) == 0
    out = capsys.readouterr().out
    seed_row = next(line for line in out.splitlines() if line.strip().startswith("seed"))
    tuned_row = next(line for line in out.splitlines() if line.strip().startswith("tuned"))
    assert "3.000   8.000  -1.500" in seed_row and "3.000   8.000  -1.500" not in tuned_row
    # the mean return column (after the three gains): the tuned gains' is higher, as env.result() re-scored them
    assert float(tuned_row.split()[4]) > float(seed_row.split()[4])
    assert "the tuned gains beat the scenario's gains by" in out and "% less time-summed pose error" in out


def test_tune_gains_says_so_when_the_score_cannot_see_the_gains(capsys):
    """Starting at the goal on the kinematic plant, every gain set scores 0: nothing to tune, and it says so."""
    module = tune_gains()
    argv = ["--set", "plant=kinematic", "--set", "start=[[0.0, 0.0, 0.0]]", "--set", "duration=0.1",
            "--sweeps", "2", "--workers", "1"]
    assert module.main(argv) == 0
    out = capsys.readouterr().out
    assert "it does not depend on the gains here (all 13 gain sets returned 0)" in out
    assert "beat the scenario's gains by" not in out


@pytest.mark.parametrize("argv, message", [
    (["--scenario", "line_tracking"], "tune_gains.py: scenario 'line_tracking': controller.type is 'kanayama'"),
    (["--set", "duration=ten"], "tune_gains.py: --set duration=ten: duration: got 'ten'"),
    (["--step", "1"], "tune_gains.py: --step: got 1.0: expected a factor > 1"),
    (["--scenario", "nope.yaml"], "tune_gains.py: nope.yaml: file not found"),
])
def test_tune_gains_refuses_bad_input_with_exit_2(capsys, argv, message):
    assert tune_gains().main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(message) and "Traceback" not in captured.err and captured.out == ""


# ----- Gymnasium ---------------------------------------------------------------------------------
gymnasium = pytest.importorskip("gymnasium", reason="the Gymnasium adapter needs wmrsim[gym]")


@pytest.mark.parametrize("duration", [0.05, 0.055])
def test_gymnasium_truncates_at_the_last_control_period_and_not_before(duration):
    env = gymnasium.make("wmrsim/parking-v0", scenario=scenario("parking", duration))
    n, times = CASES[duration]
    obs, info = env.reset(seed=0)
    assert obs["time"][0] == 0.0
    flags = []
    for _ in range(n):
        obs, reward, terminated, truncated, info = env.step(np.zeros(2))
        flags.append((terminated, truncated, float(obs["time"][0]), info["t"]))
    assert [f[:2] for f in flags] == [(False, False)] * (n - 1) + [(False, True)]
    np.testing.assert_allclose([f[2] for f in flags], times, atol=1e-12)
    np.testing.assert_allclose([f[3] for f in flags], times, atol=1e-12)
    assert env.unwrapped.result().status == "ok"


def test_gymnasium_terminates_on_divergence_at_the_last_step():
    env = gymnasium.make("wmrsim/parking-v0", scenario=scenario("parking", 0.05))
    env.reset(seed=0)
    for _ in range(4):
        assert env.step(np.zeros(2))[2:4] == (False, False)
    _, _, terminated, truncated, info = env.step(np.array([math.nan, 0.0]))
    assert terminated and not truncated and "non-finite" in info["diverged"]
