"""Bad input: exit code 2, a message naming the file and the key, no traceback, nothing run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from wmrsim.cli import main
from wmrsim.resources import scenario_dir

VALID = {
    "name": "tiny",
    "duration": 0.05,
    "start": [0.5, 0.0, 0.0],
    "task": {"type": "pose", "goal": [0.0, 0.0, 0.0]},
    "controller": {"type": "polar_pose"},
    "score": {"final_position_error": {"max": 10.0}},
}


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def _with(**changes):
    data = yaml.safe_load(yaml.safe_dump(VALID))
    for key, value in changes.items():
        node = data
        parts = key.split("__")
        for part in parts[:-1]:
            node = node[part]
        if value is ...:
            del node[parts[-1]]
        else:
            node[parts[-1]] = value
    return yaml.safe_dump(data)


CASES = {
    "wrong type": (_with(duration="long"), "duration", "valid number"),
    "negative duration": (_with(duration=-1.0), "duration", "greater than 0"),
    "unknown top-level key": (_with(controler={"type": "polar_pose"}), "controler", "did you mean 'controller'"),
    "unknown controller": (_with(controller={"type": "polar_poze"}), "controller.type", "did you mean 'polar_pose'"),
    "unknown controller parameter": (_with(controller={"type": "polar_pose", "k_roh": 2}), "controller.k_roh", "did you mean 'k_rho'"),
    "non-multiple control period": (_with(control_period=0.0025), "control_period", "whole multiple of timestep"),
    "duration shorter than a control period": (_with(duration=0.005), "duration", "at least one control_period"),
    "missing required key": (_with(duration=...), "duration", "required key is missing"),
    "bad start pose": (_with(start=[1.0, 2.0]), "start", "[x, y, theta]"),
    "unknown metric in score": (_with(score={"final_position_eror": {"max": 1}}), "score.final_position_eror", "did you mean 'final_position_error'"),
    "bad score bound": (_with(score={"final_position_error": {"below": 1}}), "score.final_position_error.below", "unknown key"),
    "unstable gains": (_with(controller={"type": "polar_pose", "k_beta": 1.0}), "controller", "k_beta < 0"),
    "unknown robot": (_with(robot="difdrive"), "robot", "did you mean 'diffdrive'"),
    "unknown inner loop": (_with(inner_loop={"type": "pdi"}), "inner_loop.type", "did you mean 'pid'"),
    "ideal loop on the mujoco plant": (_with(inner_loop={"type": "ideal"}), "inner_loop.type", "plant: kinematic"),
    "negative limit": (_with(limits={"v_max": -1}), "limits.v_max", "greater than 0"),
    "controller for another task": (_with(controller={"type": "wall_follower"}), "controller.type", "works with task type 'wall'"),
    "NaN in a start pose": (_with(start=[float("nan"), 0.0, 0.0]), "start.0", "got nan: expected a finite number"),
    "infinite gain": (_with(controller={"type": "polar_pose", "k_rho": float("inf")}), "controller.k_rho", "finite number"),
    "infinite limit": (_with(limits={"v_max": float("-inf")}), "limits.v_max", "finite number"),
    "NaN in a goal": (_with(task={"type": "pose", "goal": [0.0, float("nan"), 0.0]}), "task.goal.1", "finite number"),
    "NaN score bound": (_with(score={"final_position_error": {"max": float("nan")}}), "score.final_position_error.max",
                        "finite number"),
    "integer beyond the float range": (_with(duration=10**400), "duration", "integer of 401 digits"),
    "deep nesting": (_with(task={"type": "pose", "goal": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[0]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]}),
                     "task.goal." + ".".join(["0"] * 31), "nested more than 32 levels deep"),
    "non-string key in a score bound": (_with(score={"path_length": {1: 2}}), "score.path_length", "expected {max: X} or {min: X}, got {1: 2}"),
    "recording too large for memory": (_with(duration=1.0e9), "duration", "would need 322 TiB of memory"),
    "transient not shorter than duration": (_with(task={"type": "pose", "goal": [0, 0, 0], "transient": 0.05}),
                                            "task.transient", "shorter than duration (0.05 s)"),
    "denormal timestep": (_with(timestep=5e-324), "control_period", "whole multiple of timestep"),
    "YAML syntax error": ("name: x\nduration: [1, 2\n", "", "invalid YAML at line"),
    "not a mapping": ("- just\n- a list\n", "", "expected a mapping"),
}


@pytest.mark.parametrize("label", list(CASES))
def test_malformed_scenario_exits_2_naming_file_and_key(label, tmp_path, capsys):
    text, key, expected = CASES[label]
    path = _write(tmp_path, text)
    code = main(["run", str(path), "--output", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert str(path) in err
    assert f": {key}:" in err if key else True
    assert expected in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing written


def test_missing_file_and_unknown_bundled_name(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml: file not found" in capsys.readouterr().err
    assert main(["run", "parkin"]) == 2
    assert "did you mean 'parking'" in capsys.readouterr().err


def test_bad_override_value_names_the_key(capsys):
    assert main(["run", "parking", "--set", "controller.k_rho=[1"]) == 2
    assert "controller.k_rho" in capsys.readouterr().err


def test_force_runs_gains_that_break_a_condition(tmp_path):
    path = _write(tmp_path, _with(controller={"type": "polar_pose", "k_beta": 1.0}))
    assert main(["validate", str(path)]) == 2
    assert main(["validate", str(path), "--force"]) == 0


def test_no_traceback_from_the_installed_command(tmp_path):
    path = _write(tmp_path, _with(duration="long"))
    proc = subprocess.run(
        [sys.executable, "-m", "wmrsim.cli", "run", str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "duration" in proc.stderr
    assert proc.stdout == ""


def test_every_bundled_scenario_validates():
    assert main(["validate", *[str(p) for p in sorted(Path(__file__).parents[1].glob("scenarios/*.yaml"))]]) == 0


def test_yaml_1_2_floats_are_numbers_in_files_and_overrides(tmp_path, capsys):
    """PyYAML alone reads ``1e6`` as the string '1e6' (YAML 1.1); wmrsim's loader reads YAML 1.2 floats."""
    import wmrsim

    path = _write(tmp_path, _with(duration="DURATION").replace("DURATION", "5e-2"))
    assert yaml.safe_load(path.read_text())["duration"] == "5e-2"  # what plain PyYAML does
    scenario = wmrsim.load_scenario(path, overrides=["start=[1e6, -2E-3, .5e1]"])
    assert scenario.duration == 0.05
    assert tuple(scenario.starts[0]) == (1e6, -2e-3, 5.0)
    assert main(["validate", "parking", "--set", "start=[1e6, 0, 0]"]) == 0
    assert "ok" in capsys.readouterr().out


def test_load_scenario_leaves_the_callers_dict_unchanged():
    import copy

    import wmrsim

    data = copy.deepcopy(VALID)
    data["controller"] = {"type": "polar_pose", "k_rho": 2.0}
    before = copy.deepcopy(data)
    scenario = wmrsim.load_scenario(data, overrides=["controller.k_rho=3", "start=[1, 1, 0]"])
    assert scenario.controller.params.k_rho == 3.0 and scenario.starts[0].x == 1.0
    assert data == before


@pytest.mark.parametrize("command", [["run"], ["validate"], ["sweep", "--scenario"], ["render"]])
def test_a_binary_file_exits_2_naming_it(command, tmp_path, capsys):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00\x89PNG\r\n")
    if command == ["render"]:  # a run folder whose result.json is binary
        (tmp_path / "result.json").write_bytes(b"\xff\xfe")
        path = tmp_path
    argv = [*command, str(path)] + (["--axis", "controller.k_rho=[1]", "-o", str(tmp_path / "r.jsonl")]
                                    if command[0] == "sweep" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "not a UTF-8 text file (byte 0xff at offset 0)" in err and str(path) in err and "Traceback" not in err


def test_sweep_summarize_refuses_what_sweep_does_not_write(tmp_path, capsys):
    for text, expected in [(b"\xff\xfe\n", "not a UTF-8 text file"),
                           (b"[1, 2]\n", "line 1: expected a JSON object (a row), got list"),
                           (b'{"case": 0, "status": "ok", "passed": true, "final_position_error": NaN}\n',
                            "line 1 is not a JSON row"),
                           (b'{"case": 0, "status": "ok", "passed": true, "final_position_error": "x"}\n',
                            "metric 'final_position_error' must be a number or null")]:
        path = tmp_path / "rows.jsonl"
        path.write_bytes(text)
        assert main(["sweep", "summarize", str(path)]) == 2
        err = capsys.readouterr().err
        assert expected in err and "Traceback" not in err


def _depth_mm(err: str) -> float:
    import re

    return float(re.search(r"penetrates it by ([0-9.]+) mm", err).group(1))


def test_a_start_inside_the_wall_is_refused_with_the_depth_mujoco_measures(capsys):
    """The robot placed at the start, mj_forward's contacts: near the face the depth follows the pose 1:1."""
    assert main(["validate", "wall_following", "--set", "start=[[1.0, 0.5, 0.0], [1.0, -0.05, 0.0]]"]) == 2
    err = capsys.readouterr().err
    assert "start.1: case 1 starts at [1.0, -0.05, 0.0] with the robot inside 'wall'" in err
    assert "'diffdrive/chassis' penetrates it by 135.0 mm" in err  # chassis half width 0.135 m, wall face at y = 0
    assert "case 0" not in err
    # the right tyre (an ellipsoid 0.02 m half wide, 0.19 m right of P) reaches 0.21 m from P
    # towards the wall face at y = 0: a start at y < 0.21 puts it (0.21 - y) deep into the wall
    for y, depth in ((0.20, 10.0), (0.195, 15.0), (0.2085, 1.5)):
        assert main(["validate", "wall_following", "--set", f"start=[1.0, {y}, 0.0]"]) == 2
        err = capsys.readouterr().err
        assert "'diffdrive/wheel_right' penetrates it" in err
        assert _depth_mm(err) == pytest.approx(depth, abs=0.051)
    assert main(["validate", "wall_following", "--set", "start=[1.0, 0.2095, 0.0]"]) == 0  # 0.5 mm: tolerance
    assert main(["validate", "wall_following", "--set", "start=[1.0, 0.212, 0.0]"]) == 0  # clear of the wall


def test_a_start_inside_the_wall_is_an_error_row_and_the_sweep_carries_on(tmp_path):
    import json

    from wmrsim import sweep

    spec = sweep.make_sweep("wall_following", axes={"start": [[1.0, -0.05, 0.0], [0.3, 0.5, 0.0]]},
                            overrides=["duration=0.2", "task.transient=0"])
    results = tmp_path / "rows.jsonl"
    outcome = sweep.run_sweep(spec, results, workers=1, progress=False)
    assert outcome.counts["error"] == 1 and outcome.counts["ok"] == 1
    rows = [json.loads(line) for line in results.read_text().splitlines()]
    assert rows[0]["status"] == "error" and "robot inside 'wall'" in rows[0]["error"]
    assert rows[1]["status"] == "ok"


def test_a_nan_case_is_an_error_row_and_the_rows_are_strict_json(tmp_path):
    import json

    from wmrsim import sweep

    spec = sweep.make_sweep("parking", axes={"controller.k_rho": [float("nan"), 1.0]},
                            overrides=["duration=0.1", "start=[1, 0, 0]"])
    results = tmp_path / "rows.jsonl"
    outcome = sweep.run_sweep(spec, results, workers=1, progress=False)
    assert (outcome.counts["error"], outcome.counts["ok"]) == (1, 1)

    def strict(name):
        raise AssertionError(f"{name} in the results file")

    rows = [json.loads(line, parse_constant=strict) for line in results.read_text().splitlines()]
    assert rows[0]["controller.k_rho"] is None and "controller.k_rho: got nan" in rows[0]["error"]
    assert rows[1]["controller.k_rho"] == 1.0 and rows[1]["final_position_error"] > 0


@pytest.mark.parametrize("item", ["=3", "a..b=1", ".duration=1"])
def test_a_set_without_a_key_is_refused_naming_it(item, capsys):
    assert main(["run", "parking", "--set", item]) == 2
    err = capsys.readouterr().err
    assert err == f"wmrsim: error: --set {item}: expected key.path=value with a key before '=' and no empty part " \
                  "between dots (e.g. controller.k_rho=2)\n"
    assert "parking.yaml" not in err and "unknown key" not in err


def test_a_bad_set_value_blames_the_override_not_the_file(capsys):
    assert main(["run", "parking", "--set", "duration=ten"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wmrsim: error: --set duration=ten: duration: got 'ten': Input should be a valid number")
    assert err.endswith(f"(scenario {scenario_dir() / 'parking.yaml'})\n") and err.count("parking.yaml") == 1
    assert "Traceback" not in err
    # a problem under the overridden key, and one that the override did not cause, side by side
    assert main(["run", "parking", "--set", "controller.k_rhoo=1", "--set", "duration=5"]) == 2
    err = capsys.readouterr().err
    assert "wmrsim: error: --set controller.k_rhoo=1: controller.k_rhoo: unknown key" in err
    assert "duration=5" not in err


def test_a_folder_named_like_a_bundled_scenario_does_not_hide_it(tmp_path, monkeypatch, capsys):
    """`--output parking`, then `wmrsim run parking` in that folder: the bundled scenario runs (a folder
    is never a scenario); a folder with no bundled name is refused as a folder."""
    from wmrsim.scenario import load_scenario, resolve_path, scenario_dir

    monkeypatch.chdir(tmp_path)
    (tmp_path / "parking").mkdir()
    assert resolve_path("parking") == scenario_dir() / "parking.yaml"
    assert load_scenario("parking", overrides=["duration=1"]).name == "parking"
    (tmp_path / "my_runs").mkdir()
    assert main(["validate", "my_runs"]) == 2
    err = capsys.readouterr().err
    assert "my_runs: is a folder; expected a scenario YAML file or a bundled scenario name" in err
    (tmp_path / "odd.yaml").mkdir()
    assert main(["validate", "odd.yaml"]) == 2
    assert "odd.yaml: is a folder; expected a scenario YAML file" in capsys.readouterr().err


@pytest.mark.parametrize("start, where", [
    ("[-0.3, 0.0]", "inside the goal, 0.3 m behind the goal line between the posts (it would count as a goal)"),
    ("[0.05, 0.5]", "only 0.05 m in front of the goal line (the ball overlaps it, in the mouth)"),
    ("[-0.3, 4.0]", "0.3 m behind the goal line, beside the goal (out of play)"),
])
def test_a_ball_that_starts_in_the_goal_is_refused(start, where, capsys):
    """A shot whose ball starts behind or on the goal line would count as a goal before it is kicked:
    refused, naming the shot by its key, index and label (tests/test_validation_28.py: the Python API)."""
    assert main(["validate", "goalkeeper_shots", "--set",
                 f"task.shots=[{{from: [6.5, 0.0], speed: 3, aim: 0}}, "
                 f"{{label: in, from: {start}, speed: 3, aim: 0}}]"]) == 2
    err = capsys.readouterr().err
    assert f"task.shots.1.from: shot 1 ('in'): the ball starts at {start}, {where}" in err
    assert "its centre more than the ball's radius (0.11 m) in front of the goal line" in err and "Traceback" not in err
    assert "shots.0" not in err


def test_a_ball_that_starts_on_the_robot_blames_its_shot(capsys):
    """Each shot's ball is checked at that case's robot start, and the shot is named, not the start
    pose: before, only the first shot's ball was checked, and the message blamed every start."""
    shots = "task.shots=[{from: [6.5, 0.0], speed: 3, aim: 0}, {label: on-robot, from: [1.0, 0.1], speed: 3, aim: 0}]"
    assert main(["validate", "goalkeeper_shots", "--set", shots]) == 2
    err = capsys.readouterr().err
    assert "task.shots.1.from: shot 1 ('on-robot'): the ball starts at [1.0, 0.1], inside the robot at its start" in err
    assert "start" not in err.split("task.shots.1.from")[0].split(": ", 1)[1]  # no start pose blamed first
    assert "task.shots.0" not in err and "Traceback" not in err
    # the same shot from a start elsewhere on the arc is fine
    assert main(["validate", "goalkeeper_shots", "--set", shots, "--set", "start=[1.05, 0.58, 2.07]"]) == 0
