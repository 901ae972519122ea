"""`wmrsim bench`: a regressed scenario fails naming the metric, an unchanged one passes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from wmrsim import bench
from wmrsim.cli import main
from wmrsim.resources import scenario_dir

#: a short copy of parking: two starts (facing the goal and facing away), 6 s, 2 ms physics steps;
#: with k_rho = 3 both park within ~4.1 s
SHORT = {"duration": 6.0, "timestep": 0.002, "start": [[1.8, 0.0, 0.0], [-1.8, 0.0, 0.0]]}


def _scenario_copy(directory: Path, **changes: object) -> Path:
    raw = yaml.safe_load((scenario_dir() / "parking.yaml").read_text())
    raw.update(SHORT)
    for key, value in changes.items():
        section, name = key.split("__")
        raw[section][name] = value
    path = directory / "parking_short.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny tree: one short scenario and the baseline made from it."""
    root = tmp_path_factory.mktemp("bench")
    scenario = _scenario_copy(root)
    assert main(["bench", str(scenario), "--update-baseline", "--baseline", str(root / "baseline.json"),
                 "--workers", "1"]) == 0
    return root


def _bench(tree: Path, scenario: Path, *extra: str) -> int:
    return main(["bench", str(scenario), "--baseline", str(tree / "baseline.json"),
                 "--tolerances", str(Path(__file__).parents[1] / "benchmarks" / "tolerances.yaml"), *extra])


def test_unchanged_tree_passes(tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _bench(tree, tree / "parking_short.yaml", "--workers", "2") == 0
    out = capsys.readouterr().out
    assert "PASSED: no regressions" in out and "REGRESSION" not in out and "IMPROVEMENT" not in out


def test_regressed_gain_exits_1_and_names_the_metric(tree: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # a third of the distance gain: rho decays as exp(-t) once v leaves its limit, so at 6 s the robot
    # is still centimetres short of the goal, against < 1 mm in the baseline
    regressed = _scenario_copy(tmp_path, controller__k_rho=1.0)
    markdown = tmp_path / "summary.md"
    assert _bench(tree, regressed, "--workers", "1", "--markdown", str(markdown)) == 1
    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if l.startswith("REGRESSION: parking case 0: final_position_error:"))
    baseline = json.loads((tree / "baseline.json").read_text())["scenarios"]["parking"]["cases"][0]
    now = float(line.split("now ")[1].split()[0])
    assert baseline["metrics"]["final_position_error"] < 1e-3 and now > 0.01
    assert any(l.startswith("REGRESSION: parking case 0: passed") for l in out.splitlines())
    assert "final_position_error" in markdown.read_text() and "REGRESSED" in markdown.read_text()


def test_json_report_lists_regressions(tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    regressed = _scenario_copy(tmp_path, controller__k_rho=1.0)
    assert _bench(tree, regressed, "--workers", "1", "--json", "--quick") == 1
    report = json.loads(capsys.readouterr().out)
    assert report["passed"] is False and report["quick"] is True
    (entry,) = report["scenarios"]
    assert entry["cases"] == [0, 1]
    assert {"final_position_error"} <= {r["metric"] for r in entry["regressions"]}


def test_compare_metric_follows_direction_tolerance_and_none() -> None:
    tol = bench.Tolerance(rel=0.1, abs=0.01)  # allowed change at baseline 1.0: 0.11
    assert bench.compare_metric("s", 0, "final_position_error", 1.0, 1.1, tol) is None
    assert bench.compare_metric("s", 0, "final_position_error", 1.0, 1.12, tol).kind == "regression"
    assert bench.compare_metric("s", 0, "final_position_error", 1.0, 0.88, tol).kind == "improvement"
    # None (never settled) is the worst value of all
    assert bench.compare_metric("s", 0, "settling_time", 4.0, None, tol).kind == "regression"
    assert bench.compare_metric("s", 0, "settling_time", None, 9.0, tol).kind == "improvement"
    assert bench.compare_metric("s", 0, "settling_time", None, None, tol) is None


def test_compare_metric_higher_is_better(monkeypatch: pytest.MonkeyPatch) -> None:
    from wmrsim.metrics import METRICS, Metric

    monkeypatch.setitem(METRICS._items, "saves", Metric("saves", "-", "higher", lambda t, k: 0.0, "saves"))
    tol = bench.Tolerance(rel=0.0, abs=0.5)
    assert bench.compare_metric("s", 0, "saves", 5.0, 4.0, tol).kind == "regression"
    assert bench.compare_metric("s", 0, "saves", 5.0, 6.0, tol).kind == "improvement"


def test_passed_case_that_fails_now_regresses() -> None:
    base = {"start": [0, 0, 0], "status": "ok", "passed": True, "failed": [], "metrics": {}}
    now = {"start": [0, 0, 0], "status": "diverged", "passed": False, "failed": ["final_position_error"],
           "reason": "state is not finite", "metrics": {}}
    kinds = {(f.metric, f.kind) for f in bench.compare_case("s", 3, base, now, bench.Tolerances())}
    assert kinds == {("status", "regression"), ("passed", "regression")}


def test_tolerance_precedence(tmp_path: Path) -> None:
    path = tmp_path / "tol.yaml"
    path.write_text(yaml.safe_dump({
        "default": {"rel": 0.05},
        "metrics": {"settling_time": {"abs": 0.1}},
        "scenarios": {"parking": {"settling_time": {"rel": 0.0}}},
    }))
    tol = bench.Tolerances.load(path)
    assert tol.get("other", "energy") == bench.Tolerance(0.05, bench.DEFAULT_ABS)
    assert tol.get("other", "settling_time") == bench.Tolerance(0.05, 0.1)
    assert tol.get("parking", "settling_time") == bench.Tolerance(0.0, 0.1)


def test_bad_tolerance_file_exits_2(tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "tol.yaml"
    path.write_text("metrics:\n  final_positon_error: {abs: 0.1}\n")
    assert main(["bench", str(tree / "parking_short.yaml"), "--baseline", str(tree / "baseline.json"),
                 "--tolerances", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "final_positon_error" in err and "Traceback" not in err


def test_missing_baseline_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "parking", "--baseline", str(tmp_path / "none.json")]) == 2
    assert "--update-baseline" in capsys.readouterr().err


def test_environment_difference_warns(tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = json.loads((tree / "baseline.json").read_text())
    assert set(data["environment"]) == {"wmrsim", "mujoco", "python", "platform"}
    data["environment"]["mujoco"] = "0.0.1"
    other = tmp_path / "baseline.json"
    other.write_text(json.dumps(data))
    assert main(["bench", str(tree / "parking_short.yaml"), "--baseline", str(other), "--quick",
                 "--workers", "1"]) == 0
    assert "mujoco: baseline 0.0.1" in capsys.readouterr().err


def test_quick_cases_are_first_and_last() -> None:
    assert bench.quick_cases(8) == [0, 7]
    assert bench.quick_cases(1) == [0]
    assert bench.quick_cases(9, k=3) == [0, 4, 8]


def test_scenario_missing_from_baseline_fails(tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = json.loads((tree / "baseline.json").read_text())
    data["scenarios"]["parking-v0"] = data["scenarios"].pop("parking")
    other = tmp_path / "baseline.json"
    other.write_text(json.dumps(data))
    assert main(["bench", str(tree / "parking_short.yaml"), "--baseline", str(other), "--quick",
                 "--workers", "1"]) == 1
    assert "REGRESSION: parking: scenario is not in the baseline" in capsys.readouterr().out


def test_update_baseline_with_quick_is_refused(tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--update-baseline", "--quick", "--baseline", str(tree / "x.json")]) == 2
    assert "full suite" in capsys.readouterr().err and not (tree / "x.json").exists()


def test_html_report_shows_each_scenario_with_its_findings_and_plots(tree: Path, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    regressed = _scenario_copy(tmp_path, controller__k_rho=1.0)
    out = tmp_path / "report"
    assert _bench(tree, regressed, "--workers", "1", "--report", str(out)) == 1
    page = (out / "report.html").read_text()
    assert "wmrsim bench" in page and "final_position_error" in page
    assert "regression" in page.lower()  # the finding is on the page, not only on stdout
    for name in ("xy.png", "errors.png", "velocities.png", "torques.png"):
        assert (out / "parking" / name).stat().st_size > 1000
        assert f"parking/{name}" in page
