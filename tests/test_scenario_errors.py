"""Bad input: exit code 2, a message naming the file and the key, no traceback, nothing run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from wmrsim.cli import main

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
