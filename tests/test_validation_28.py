"""Issue 28's validation rows: `--set` errors name the argument, goalkeeper shots are checked (the
ball outside the goal, off the robot, named by its shot), a step too coarse for the robot is refused
with the reason, and the preflight is bounded (no simulation step; a drawn path of bounded size)."""

from __future__ import annotations

import copy
import time

import mujoco
import numpy as np
import pytest
import yaml

from wmrsim import preflight
from wmrsim.cli import main
from wmrsim.field import GoalSpec, ball_start_problem
from wmrsim.kinematics import Pose
from wmrsim.resources import scenario_dir
from wmrsim.robots import ROBOTS
from wmrsim.scenario import ScenarioError, load_scenario
from wmrsim.tasks import TASKS
from wmrsim.tasks.base import MAX_DRAWN_POINTS
from wmrsim.world import build_world


def _raw(name: str) -> dict:
    return yaml.safe_load((scenario_dir() / f"{name}.yaml").read_text())


def _error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    return err.removeprefix("wmrsim: error: ")  # `run` prefixes its errors, `validate` lists them bare


# ----- --set errors name the argument -----------------------------------------------------------

@pytest.mark.parametrize("item, message", [
    ("start.9=[1, 2, 3]", "start.9: cannot set this path in {file}: start is a list of 8 item(s): index 9 is past "
                          "its end"),
    ("start.x=1", "start.x: cannot set this path in {file}: start is a list: expected an item index (0 to 7), "
                  "got 'x'"),
    ("duration.x=1", "duration.x: cannot set this path in {file}: duration is 12.0, not a mapping or a list, "
                     "so it has no key 'x'"),
    ("duration=[1", "duration: the value '[1' is not valid YAML"),
    ("nokey", "expected key.path=value (a key path, '=', a YAML value)"),
])
def test_a_set_that_cannot_apply_names_the_argument_and_why(item, message, capsys):
    err = _error(capsys, ["validate", "parking", "--set", item])
    file = scenario_dir() / "parking.yaml"
    prefix = f"--set {item}" if " " not in item else f"--set {item!r}"
    assert err.startswith(f"{prefix}: {message.format(file=file)}"), err


def test_the_set_argument_is_blamed_line_by_line_beside_the_file(tmp_path, capsys):
    """A file's own problem names the file; the override's names the override, in one message."""
    raw = _raw("parking")
    raw["controler"] = {"type": "polar_pose"}
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(raw))
    err = _error(capsys, ["validate", str(path), "--set", "duration=ten"])
    lines = sorted(err.splitlines(), key=lambda line: line.startswith("--set"))
    assert len(lines) == 2, err
    assert lines[0].startswith(f"{path}: controler: unknown key (did you mean 'controller'?)")
    assert lines[1].startswith("--set duration=ten: duration: got 'ten'")
    # the Python API carries the same blame
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path), overrides=["duration=ten"])
    assert info.value.source == str(path)
    assert dict(zip((key for key, _ in info.value.problems), info.value.blame)) == {"controler": None,
                                                                                     "duration": "duration=ten"}


def test_the_last_of_two_sets_of_one_key_is_blamed(capsys):
    err = _error(capsys, ["validate", "parking", "--set", "duration=1", "--set", "duration=ten"])
    assert "--set duration=ten: duration: got 'ten'" in err and "duration=1:" not in err


def test_a_problem_the_set_caused_elsewhere_says_which_set(capsys):
    """`--set timestep=0.5`: the step is refused with the reason (first), and the control period it
    breaks is the file's key, with the override named."""
    err = _error(capsys, ["run", "parking", "--set", "timestep=0.5"])
    lines = err.splitlines()
    assert lines[0].startswith("--set timestep=0.5: timestep: got 0.5 s: the robot's contact of geom "
                               "'diffdrive/wheel_left' has a time constant of 0.005 s")
    assert lines[0].endswith(f"use a timestep of at most 0.0025 s (scenario {scenario_dir() / 'parking.yaml'})")
    assert lines[1] == (f"{scenario_dir() / 'parking.yaml'}: control_period: got 0.01: must be a whole multiple of "
                        "timestep (0.5); it is shorter than one physics step (timestep from --set timestep=0.5)")


# ----- a step too coarse for the robot ----------------------------------------------------------

def _wheel_contact_stiffness(timestep: float, timeconst: float | None = None) -> np.ndarray:
    """(K, B) of the left wheel's floor contact row as MuJoCo forms it (efc_KBIP)."""
    model = build_world(ROBOTS.get("diffdrive")(), Pose(0.0, 0.0, 0.0), timestep=timestep).model
    wheel = model.geom("diffdrive/wheel_left").id
    if timeconst is not None:
        model.geom_solref[wheel, 0] = timeconst
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    row = next(c.efc_address for c in data.contact[: data.ncon] if wheel in (c.geom1, c.geom2))
    return data.efc_KBIP[row, :2].copy()


def test_mujoco_stiffens_a_contact_whose_time_constant_is_under_two_steps():
    """The premise of the refusal: above half the time constant (5 ms tyres: 2.5 ms) MuJoCo replaces
    the contact's spring by one of time constant 2 h (refsafe), so the robot is another robot."""
    assert preflight.stiffest_constraint("diffdrive") == (0.005, "contact of geom 'diffdrive/wheel_left'")
    at_1ms = _wheel_contact_stiffness(0.001)
    np.testing.assert_allclose(_wheel_contact_stiffness(0.0025), at_1ms)  # the limit: unchanged
    coarse = _wheel_contact_stiffness(0.004)
    assert not np.allclose(coarse, at_1ms)
    np.testing.assert_allclose(coarse, _wheel_contact_stiffness(0.004, timeconst=0.008))  # 2 h


@pytest.mark.parametrize("robot", ["diffdrive", "carlike", "skidsteer"])
def test_the_step_limit_is_half_the_robot_s_stiffest_time_constant(robot):
    timeconst, what = preflight.stiffest_constraint(robot)
    assert 0.0 < timeconst <= 0.02 and what
    assert preflight.step_problems(robot=robot, timestep=timeconst / 2.0, mujoco_plant=True) == []
    [(key, message)] = preflight.step_problems(robot=robot, timestep=timeconst / 2.0 * 1.01, mujoco_plant=True)
    assert key == "timestep" and f"use a timestep of at most {timeconst / 2:g} s" in message
    assert preflight.step_problems(robot=robot, timestep=0.5, mujoco_plant=False) == []


# ----- goalkeeper shots -------------------------------------------------------------------------

@pytest.mark.parametrize("xy, expected", [
    ((0.11 + 1e-9, 0.0), None),
    ((0.11, 0.0), "only 0.11 m in front of the goal line (the ball overlaps it, in the mouth)"),
    ((-0.2, 0.99), "inside the goal, 0.2 m behind the goal line between the posts (it would count as a goal)"),
    ((-0.2, 1.01), "0.2 m behind the goal line, beside the goal (out of play)"),
    ((-0.7, 0.0), "0.7 m behind the goal line, behind the goal's net (at 0.5 m)"),
])
def test_ball_start_problem_follows_the_goal_frame(xy, expected):
    """The goal line and the mouth in the goal's own frame: here a goal facing -y at (2, 3)."""
    goal = GoalSpec(center=(2.0, 3.0), direction=-np.pi / 2.0, width=2.0, depth=0.5)
    # the goal frame's (depth, lateral) -> world: depth along (0, -1), lateral along (1, 0)
    world = (2.0 + xy[1], 3.0 - xy[0])
    assert ball_start_problem(goal, world, 0.11) == expected


def test_a_ball_inside_the_goal_would_count_as_a_goal_before_the_kick():
    """Why it is refused: the goal test counts a ball that starts inside at the first sample."""
    params = _raw("goalkeeper_shots")["task"]
    task_cls = TASKS.get("goalkeeper_shots")
    task = task_cls(task_cls.Params.model_validate({k: v for k, v in params.items() if k != "type"}))

    class Traj:
        extra = {"ball_x": np.array([-0.3, -0.3]), "ball_y": np.array([0.0, 0.0]), "ball_z": np.array([0.11, 0.11])}

    assert task.goal_index(Traj()) == 0


def test_the_python_api_names_the_shot_by_its_key():
    raw = _raw("goalkeeper_shots")
    raw["task"]["shots"][3]["from"] = [-0.2, 0.0]
    raw["task"]["shots"][15]["to"] = raw["task"]["shots"][15]["from"]
    with pytest.raises(ScenarioError) as info:
        load_scenario(raw)
    problems = dict(info.value.problems)
    assert set(problems) == {"task.shots.3.from", "task.shots.15.to"}
    assert problems["task.shots.3.from"].startswith("shot 3 ('right-corner'): the ball starts at [-0.2, 0.0], inside "
                                                    "the goal")
    assert problems["task.shots.15.to"].startswith("shot 15 ('rolling-by'): the ball would roll towards [4.0, -3.0], "
                                                   "its own start")


def test_a_ball_too_far_out_is_refused_naming_its_shot(capsys):
    err = _error(capsys, ["validate", "goalkeeper_shots", "--set", "task.shots.2.from=[1e300, 0.0]"])
    assert "task.shots.2.from: shot 2 ('left-corner'): the ball starts at [1e+300, 0.0]: x and y must be within " \
           "1e+06 m of the origin" in err


def test_one_start_for_every_shot_is_blamed_once(capsys):
    err = _error(capsys, ["validate", "goalkeeper_shots", "--set", "start=[1e7, 0.0, 0.0]"])
    assert err.count("\n") == 1 and "start: every case starts at [10000000.0, 0.0, 0.0]" in err


# ----- the preflight is bounded -----------------------------------------------------------------

@pytest.mark.parametrize("name", ["parking", "goalkeeper_shots", "car_lap_stanley", "skid_parking"])
def test_the_preflight_never_steps_and_runs_one_forward_per_start_and_shot(name, monkeypatch):
    """The documented bound: compiles (one mj_forward each) and one mj_forward per start pose and per
    shot; never an mj_step."""
    preflight._worlds.clear()
    preflight.stiffest_constraint.cache_clear()
    calls = []
    forward = mujoco.mj_forward

    def counted(model, data):
        calls.append(1)
        forward(model, data)

    def refuse(*args, **kwargs):
        raise AssertionError("the preflight stepped the simulation")

    monkeypatch.setattr(mujoco, "mj_forward", counted)
    for step in ("mj_step", "mj_step1", "mj_step2"):
        monkeypatch.setattr(mujoco, step, refuse)
    scenario = load_scenario(name)
    shots = TASKS.get(scenario.task.type).case_count(scenario.task.params) or 0
    distinct = len(set(scenario.starts))
    assert len(calls) == 2 + distinct + shots  # the robot's and the task's compiles, starts, shots


def test_a_path_a_billion_metres_long_is_drawn_with_a_bounded_number_of_points(capsys):
    """The fuzz's car preflight hang: a circle of radius 1e9 m was drawn 5 cm apart (1.3e11 marker
    capsules). Now at most MAX_DRAWN_POINTS; a bundled path keeps its 5 cm spacing."""
    raw = _raw("car_circle_tracking")
    bundled = TASKS.get("tracking")(load_scenario(copy.deepcopy(raw), check_world=False).task.params)
    assert len(bundled.drawn_path) == int(np.ceil(2 * np.pi * 2.0 / 0.05)) + 1  # unchanged: 253 points
    raw["task"]["reference"]["radius"] = 1e9
    task = TASKS.get("tracking")(load_scenario(copy.deepcopy(raw), check_world=False).task.params)
    assert len(task.drawn_path) <= MAX_DRAWN_POINTS
    np.testing.assert_allclose(np.hypot(*task.drawn_path.T), 1e9, rtol=1e-12)  # still on the circle
    began = time.perf_counter()
    assert main(["validate", "car_circle_tracking", "--set", "task.reference.radius=1e9"]) in (0, 2)
    assert time.perf_counter() - began < 20.0  # it hung here (or ran out of memory)
    assert "Traceback" not in capsys.readouterr().err
