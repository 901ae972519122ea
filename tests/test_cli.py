"""The wmrsim command: exit codes, --json, --output, --set, list."""

from __future__ import annotations

import csv
import json

from wmrsim.cli import main


def test_json_is_the_result_alone_on_stdout(capsys):
    code = main(["run", "parking", "--json", "--set", "duration=0.3", "--set", "start=[1.0, 0.0, 0.0]"])
    out = capsys.readouterr().out
    data = json.loads(out)
    assert code == 1  # 0.3 s is too short to park: ran, failed its score
    assert data["passed"] is False and data["cases"][0]["failed"] == ["final_position_error", "settling_time"]
    assert data["sim_steps"] == 300


def test_output_dir_and_set_override(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "parking", "--output", str(out), "--set", "duration=0.2",
                 "--set", "start=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]", "--set", "score={}"])
    assert code == 0  # nothing scored: passes
    data = json.loads((out / "result.json").read_text())
    assert len(data["cases"]) == 2
    with open(out / "case_1.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:8] == ["t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd"]
    assert "tau_wheel_left" in rows[0] and "rate_wheel_right" in rows[0]
    assert len(rows) == 201
    assert float(rows[-1]["t"]) == 0.2
    assert float(rows[0]["y"]) == 1.0
    table = capsys.readouterr().out
    assert "final_position_error" in table and "PASSED" in table


def test_list_shows_everything_registered(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("parking", "polar_pose", "go_to_point", "computed_torque", "pid", "ideal", "diffdrive", "pose"):
        assert name in out
    assert "Siegwart & Nourbakhsh" in out and "Kanayama" in out  # each controller's literature reference
    assert "seed" not in out.lower()
