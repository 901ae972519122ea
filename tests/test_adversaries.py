"""No bundled scenario can be passed by a controller that does not do its task.

Five adversaries replace the scenario's controller (the rest of the loop is the scenario's: its limits,
its inner loop, its task and its score):

- still: (0, 0);
- straight: straight ahead at the task's speed, never turning;
- circle: the task's speed on a circle of the task's mean curvature;
- reverse: straight back at the task's speed;
- random: a seeded random twist inside the limits, a new one every 0.5 s.

The task's speed is the reference's mean speed (tracking), the controller's v_L (path following), else
0.6 v_max; its curvature the reference's or the path's mean |curvature|, else 1/m. Each adversary runs
from the scenario's first start and from a start on the reference at t = 0 (tracking) or at the path's
s = 0 (path following) on the kinematic plant, for every scenario (its physics step set to the control
period: the kinematic plant integrates exactly, so that changes only how often the run is sampled), and
from the first start on MuJoCo, for one scenario per family. Each must fail the scenario's score on a metric of the task itself (not only on the
side metrics every task reports, such as kinematic_deviation or effort), unless it is listed in
:data:`RIGHT_ANSWERS` with the reason it does the job.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import wmrsim
from wmrsim import metrics as metric_fns
from wmrsim.kinematics import Pose, Twist
from wmrsim.runner import ClosedLoop, aggregate, make_task, score_case
from wmrsim.scenario import Plant, bundled_scenarios
from wmrsim.tasks.base import COMMON_METRICS

ADVERSARIES = ("still", "straight", "circle", "reverse", "random")
#: one scenario per family is also run on MuJoCo
MUJOCO = ("parking", "line_tracking", "circle_path_following", "car_lap_pure_pursuit", "car_parking",
          "skid_circle_tracking", "wall_following", "goalkeeper_arc", "figure8_path_following")
#: (scenario, start, adversary) that do the task, with why. "reference": the start on the reference
#: or at the path's start
RIGHT_ANSWERS = {
    ("circle_path_following", "reference", "circle"):
        "started on the circle at the path's speed and curvature, the constant circle is the path",
    ("line_tracking_path_following", "reference", "straight"):
        "started on the line at v_L, straight ahead is the path (a path task has no timing to fall behind)",
    ("line_tracking_path_following", "reference", "circle"):
        "a line's mean curvature is 0: the circle adversary drives straight ahead",
}


def _scenarios() -> list[str]:
    return sorted(bundled_scenarios())


def _task_motion(scenario) -> tuple[float, float]:  # noqa: ANN001
    """(speed [m/s], mean |curvature| [1/m]) of what the task asks for."""
    task = make_task(scenario)
    limits = scenario.limits
    trajectory = getattr(task, "trajectory", None)
    if trajectory is not None:
        samples = [trajectory.sample(t) for t in np.linspace(0.0, scenario.duration, 200)]
        speed = float(np.mean([abs(r.v) for r in samples]))
        curvature = float(np.mean([abs(r.omega) / max(abs(r.v), 1e-9) for r in samples]))
        return speed, curvature
    path = getattr(task, "path", None)
    speed = float(getattr(scenario.controller.params, "v_L", 0.0) or 0.6 * limits.v_max)
    if path is not None:
        length = path.length if math.isfinite(path.length) else 10.0
        curvature = float(np.mean([abs(path.at(s).curvature) for s in np.linspace(0.0, length, 400)]))
        return speed, curvature
    return 0.6 * limits.v_max, 1.0


def _reference_start(scenario) -> Pose | None:  # noqa: ANN001
    task = make_task(scenario)
    trajectory = getattr(task, "trajectory", None)
    if trajectory is not None:
        return trajectory.sample(0.0).pose
    path = getattr(task, "path", None)
    if path is not None and scenario.task.type == "path_following":
        p = path.at(0.0)
        return Pose(p.x, p.y, p.heading)
    return None


def _adversary(name: str, speed: float, curvature: float, limits):  # noqa: ANN001, ANN202
    rng = np.random.default_rng(20261218)
    state = {"until": -1.0, "twist": Twist(0.0, 0.0)}

    def command(t: float) -> Twist:
        if name == "still":
            return Twist(0.0, 0.0)
        if name == "straight":
            return Twist(speed, 0.0)
        if name == "reverse":
            return Twist(-speed, 0.0)
        if name == "circle":
            return Twist(speed, speed * curvature)
        if t >= state["until"]:  # random: a new twist every 0.5 s
            state["until"] = t + 0.5
            state["twist"] = Twist(float(rng.uniform(-limits.v_max, limits.v_max)),
                                   float(rng.uniform(-limits.omega_max, limits.omega_max)))
        return state["twist"]
    return command


def _run(scenario, start: Pose, case: int, command):  # noqa: ANN001, ANN202
    loop = ClosedLoop(scenario, start, case=case)
    while not loop.done:
        obs = loop.observe()
        if obs is not None:
            loop.apply(command(obs.t))
    traj, diverged = loop.finish()
    # scored as the scenario scores it, without the kinematic twin (it would run the scenario's controller)
    return score_case(dataclasses.replace(scenario, plant=Plant.kinematic), start, traj, diverged, case=case)


def _fails(scenario, start_label: str, adversary: str) -> tuple[bool, str]:  # noqa: ANN001
    """(failed the task, what it failed on) for one adversary from one start."""
    speed, curvature = _task_motion(scenario)
    job = [m for m in scenario.score if m not in COMMON_METRICS]
    n_cases = len(scenario.starts)
    if start_label == "own":
        cases = list(range(n_cases)) if not all(metric_fns.scored_per_case(m) for m in scenario.score) else [0]
        starts = [scenario.starts[i] for i in cases]
    else:
        cases, starts = [0], [_reference_start(scenario)]
    results = [_run(scenario, start, i, _adversary(adversary, speed, curvature, scenario.limits))
               for i, start in zip(cases, starts)]
    result = aggregate(scenario, results, wall_time_s=0.0)
    failed = sorted({m for c in results for m in c.failed if m in job})
    failed += [m for m in job if not metric_fns.scored_per_case(m) and not scenario.score[m].passes(result.metrics[m])]
    diverged = [c.status for c in results if c.status != "ok"]
    return bool(failed) or bool(diverged), ", ".join(failed) + (" (diverged)" if diverged else "")


def _cases() -> list[tuple[str, str, str, str]]:
    out = []
    for name in _scenarios():
        scenario = wmrsim.load_scenario(name)
        starts = ["own"] + (["reference"] if _reference_start(scenario) is not None else [])
        out += [(name, "kinematic", start, adversary) for start in starts for adversary in ADVERSARIES]
        if name in MUJOCO:
            out += [(name, "mujoco", "own", adversary) for adversary in ADVERSARIES]
    return out


@pytest.mark.parametrize("name, plant, start, adversary", _cases())
def test_an_adversary_fails_the_scenario(name: str, plant: str, start: str, adversary: str) -> None:
    scenario = wmrsim.load_scenario(name)
    if plant == "kinematic":
        scenario = wmrsim.load_scenario(name, overrides=["plant=kinematic", f"timestep={scenario.control_period}"])
    failed, on = _fails(scenario, start, adversary)
    reason = RIGHT_ANSWERS.get((name, start, adversary))
    if reason is not None:
        assert not failed, f"{name}: listed as a right answer ({reason}) but it fails on {on}"
    else:
        assert failed, f"{name} ({plant}, {start} start): the {adversary} adversary passes the score"
