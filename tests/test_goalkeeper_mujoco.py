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


def test_the_run_table_calls_each_real_shot_what_it_did_and_prints_the_rate_apart(tmp_path, capsys):
    """Seven real shots (3 s each): five reachable saves, a reachable goal (wide-angle) and an
    unreachable one (hard-left). The scenario passes on its rate (5 of 6), and no goal is a pass."""
    import json
    import re

    from wmrsim.cli import main
    from wmrsim.recorded import read_run
    from wmrsim.render import case_caption

    picked = ["centre-slow", "centre-fast", "cross-left", "wide-angle", "mid-left", "hard-left", "rocket"]  # in order
    shots = [s.model_dump(by_alias=True, exclude_none=True)
             for s in wmrsim.load_scenario("goalkeeper_shots").task.params.shots if s.label in picked]
    out = tmp_path / "run"
    code = main(["run", "goalkeeper_shots", "--set", "duration=3.0", "--set", f"task.shots={json.dumps(shots)}",
                 "--output", str(out)])
    table = capsys.readouterr().out
    assert code == 0
    lines = table.splitlines()
    header = re.split(r"\s{2,}", lines[0].strip())
    rows = {r[1]: dict(zip(header, r)) for r in (re.split(r"\s{2,}", line.strip()) for line in lines[2:9])}
    assert list(rows) == picked
    run = read_run(out)
    for label, case in zip(picked, run.result["cases"]):
        saved, reachable = case["metrics"]["saved"], case["metrics"]["reachable"]
        assert rows[label]["saved"] == ("yes" if saved else "no")
        assert rows[label]["reachable"] == ("yes" if reachable else "no")
        assert rows[label]["verdict"] == ("SAVED" if saved else "GOAL")
    assert (rows["wide-angle"]["verdict"], rows["wide-angle"]["reachable"]) == ("GOAL", "yes")
    assert (rows["hard-left"]["verdict"], rows["hard-left"]["reachable"]) == ("GOAL", "no")
    assert not any("pass" in " ".join(row.values()).lower() for row in rows.values())
    assert "  reachable_save_rate = 0.8333 (5 of 6 cases), bound >= 0.8: PASS" in lines
    assert lines[-2:] == ["PASSED", f"wrote {out / 'result.json'}"]
    caption = case_caption(run.scenario, run.result["cases"][3], index=3, result=run.result)
    assert caption.splitlines() == ["shot wide-angle: GOAL",
                                    "scenario: reachable_save_rate = 0.8333 (5 of 6 cases), bound >= 0.8: PASS"]
    assert case_caption(run.scenario, run.result["cases"][5], index=5) == "shot hard-left: GOAL (unreachable)"


def test_the_kinematic_twin_faces_the_shot_of_the_mujoco_run():
    """The twin of a shot (score_case) replays the MuJoCo run's ball (Task.replay): it steps no ball of
    its own (the lean pose-only twin), and its controller sees the ball where the run's keeper saw it,
    at every control instant."""
    from wmrsim.runner import ClosedLoop
    from wmrsim.scenario import Plant

    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["duration=2.0"])
    loop = ClosedLoop(scenario, scenario.starts[3], case=3)
    traj, _ = loop.run()
    twin = ClosedLoop(scenario, scenario.starts[3], case=3, plant=Plant.kinematic, pose_only=True, replay=traj)
    assert twin._twin and not len(twin.sim.world_v)  # no ball physics in the twin
    seen = []
    while not twin.done:
        obs = twin.observe()
        seen.append((obs.t, twin.task.ball_position_at(obs.t)))
        twin.apply(twin.controller.command(obs, obs.t))
    every = scenario.steps_per_control
    for k, (t, ball) in enumerate(seen):
        row = k * every
        assert t == pytest.approx(row * scenario.timestep)
        np.testing.assert_array_equal(ball, [traj.extra["ball_x"][row], traj.extra["ball_y"][row]])
    # the ball moved: the twin did not see a ball at rest
    assert np.hypot(*(seen[-1][1] - seen[0][1])) > 1.0
