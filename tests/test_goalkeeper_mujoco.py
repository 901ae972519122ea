"""The goalkeeper on MuJoCo: the notes' two simulations reach the arc, and real shots are saved or not."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmrsim
from wmrsim import metrics
from wmrsim.controllers.goalkeeper import lyapunov
from wmrsim.runner import make_task, simulate


@pytest.mark.parametrize("case", [0, 1])
def test_the_notes_simulations_reach_the_arc_on_mujoco(case):
    """Case 1: u = 0.5 sin(0.2 t), h = 2.17 m^-2; case 2: u = 0.35 m/s, h = 1.2 m^-2 (gamma = 1/2)."""
    scenario = wmrsim.load_scenario("goalkeeper_arc")
    traj, diverged = simulate(scenario, scenario.starts[case], case=case)
    assert diverged is None
    task = make_task(scenario, case)
    m = metrics.compute(task.metrics, traj, task)
    assert m["radial_error_rms"] <= 0.02  # after the 25 s transient
    assert m["final_radial_error"] <= 0.005
    assert m["alpha_error_rms"] <= 0.01  # alpha -> pi/2
    params = scenario.controller.params.for_case(case)
    r, alpha = task.ranges(traj), task.alphas(traj)
    V = np.array([lyapunov(ri, ai, d=1.5, h=params.h) for ri, ai in zip(r, alpha)])
    assert V[-1] < 1e-3 * V[0]
    start = scenario.starts[case]
    assert math.hypot(start.x, start.y) == pytest.approx(3.5 if case == 0 else 0.5)


def test_a_reachable_shot_is_saved_and_an_unreachable_one_is_a_goal():
    scenario = wmrsim.load_scenario("goalkeeper_shots")
    labels = [s.label for s in scenario.task.params.shots]
    outcome = {}
    for label in ("centre-fast", "hard-left"):
        case = labels.index(label)
        traj, diverged = simulate(scenario, scenario.starts[case], case=case)
        assert diverged is None
        task = make_task(scenario, case)
        outcome[label] = (metrics.METRICS.get("saved").fn(traj, task), metrics.METRICS.get("reachable").fn(traj, task),
                          task.intercept_error(traj), traj)
    saved, reachable, intercept, traj = outcome["centre-fast"]
    assert (saved, reachable) == (1.0, 1.0) and intercept < 0.3
    # the ball came back off the robot: it moved away from the goal after the save
    assert np.max(np.diff(traj.extra["ball_x"])[2000:]) > 0
    saved, reachable, intercept, _ = outcome["hard-left"]
    assert (saved, reachable, intercept) == (0.0, 0.0, None)
