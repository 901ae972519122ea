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
    assert set(data["environment"]) == {"wmrsim", "mujoco", "numpy", "python", "platform"}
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


# ---------------------------------------------------------------------------------------------
# the committed baseline and tolerances (issue 8: the bench must fail a real regression and pass
# round-off; issue 9: they are installed with the package)

REPO = Path(__file__).parents[1]
INSTALLED_BASELINE = json.loads(bench.installed_baseline().read_text())
INSTALLED_TOLERANCES = bench.load_tolerances()


def _entries() -> list[tuple[str, int, str, object]]:
    """Every (scenario, case, metric, value) of the installed baseline."""
    return [(name, i, metric, value)
            for name, entry in INSTALLED_BASELINE["scenarios"].items()
            for i, case in enumerate(entry["cases"])
            for metric, value in case["metrics"].items()]


NOISE = json.loads((REPO / "benchmarks" / "noise.json").read_text())
_CHAOS = json.loads((REPO / "benchmarks" / "chaos.json").read_text())
_RELEASE = json.loads((REPO / "benchmarks" / "cross_version.json").read_text())
#: (scenario, case, metric) whose value a measurement saw move by 0.1 % or more: round-off. The
#: measurements: the noise of reruns and workers (noise.json), another MuJoCo release
#: (cross_version.json), and a 1e-9 perturbation of the start (chaos.json, which keeps each
#: (scenario, metric)'s worst case: every case of the pair counts, where its value lies under the
#: floor, see _worse_step). Within one environment RK4 reruns are bit-identical, so the sub-floor
#: values (1e-16..1e-10 of a parked robot's omega error, a turn in place's slip) show only there.
ROUND_OFF = ({(e["scenario"], e["case"], e["metric"]) for e in NOISE["entries"] if e["max_rel"] >= 1e-3}
             | {(b["scenario"], b["case"], b["metric"]) for b in _RELEASE["beyond"] if b["rel"] >= 1e-3})
ROUND_OFF_PAIRS = {(e["scenario"], e["metric"]) for e in _CHAOS["entries"] if e["max_rel"] >= 1e-3}


def _round_off(scenario: str, case: int, metric: str) -> bool:
    return (scenario, case, metric) in ROUND_OFF or (scenario, metric) in ROUND_OFF_PAIRS


def _worse_step(scenario: str, metric: str, value: float, case: int) -> float:
    """How much worse "1.5x worse" is: 50 % of the value. Only where that 50 % lies under the metric's
    floor and is not physical (measured to be round-off, or under a stated physical resolution or
    quantum, e.g. a parked robot's final error of 1e-13 m, or a saturation fraction of 0), it is
    twice the floor instead: 1.5 x 1e-13 m is still round-off."""
    tol = INSTALLED_TOLERANCES.get(scenario, metric)
    # under the floor, or so close above it that half the value is under it (a skid-steer parked to
    # 1.8 um: 1.5x worse is 0.9 um more, under the 1 um resolution)
    below = 0.5 * abs(value) < tol.abs
    # a value measured to be round-off counts as under its floor up to 10x above it (1.4e-12 m of a turn
    # in place's deviation against a 1e-12 m floor moves by 80 % under a 1e-9 perturbation)
    if (_round_off(scenario, case, metric) and abs(value) < 10 * tol.abs) or (
            below and INSTALLED_TOLERANCES.basis(scenario, metric) in ("resolution", "quantum")):
        return max(0.5 * abs(value), 2.0 * tol.abs)
    return 0.5 * abs(value)


def _worsened(scenario: str, metric: str, value: float, case: int, side: int = 1) -> float:
    direction = bench.metric_direction(metric)
    step = _worse_step(scenario, metric, value, case)
    if direction == "none":
        return value + side * step
    return value + step if direction == "lower" else value - step


def test_installed_baseline_is_the_clones_file() -> None:
    # the package data is the committed file (an editable install maps it; a wheel copies it)
    assert INSTALLED_BASELINE == json.loads((REPO / "benchmarks" / "baseline.json").read_text())
    assert bench.installed_tolerances().read_text() == (REPO / "benchmarks" / "tolerances.yaml").read_text()


def test_every_baseline_value_made_1_5x_worse_is_flagged() -> None:
    """A property over the whole installed baseline: no (scenario, case, metric) can get 1.5x worse unflagged."""
    checked = 0
    for scenario, case, metric, value in _entries():
        tol = INSTALLED_TOLERANCES.get(scenario, metric)
        if value is None:  # never reached: nothing is worse; a value now is news, never a silent pass
            finding = bench.compare_metric(scenario, case, metric, None, 1.0, tol)
            assert finding is not None, (scenario, case, metric)
            continue
        sides = (1, -1) if bench.metric_direction(metric) == "none" else (1,)
        for side in sides:
            now = _worsened(scenario, metric, value, case, side)
            finding = bench.compare_metric(scenario, case, metric, value, now, tol)
            assert finding is not None and finding.kind == "regression", (
                f"{scenario} case {case} {metric}: {value!r} -> {now!r} not flagged with {tol}")
            text = finding.describe()
            assert text.startswith(f"REGRESSION: {scenario} case {case}: {metric}: baseline ")
            assert bench._fmt(value) in text and bench._fmt(now) in text
            checked += 1
    assert checked >= len(_entries()) - 5  # the property really ran over the file


@pytest.mark.parametrize("side", [1, -1])
def test_whole_baseline_worsened_exits_1_naming_each_entry(side: int, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Through the CLI, with no simulation: every case comes back 1.5x worse on every metric at once;
    bench exits 1 and lists each (scenario, case, metric) with baseline and now. side -1 moves the
    metrics without a direction the other way."""
    from wmrsim.runner import CaseResult

    def fake_run_cases(jobs, *, workers, keep_trajectories=False, measure_raw=frozenset(), progress=None,  # noqa: ANN001, ANN202
                       on_case=None):
        out = {}
        for s, i in jobs:
            base = INSTALLED_BASELINE["scenarios"][s.name]["cases"][i]
            metrics = {m: (None if v is None else _worsened(s.name, m, v, i, side)) for m, v in base["metrics"].items()}
            out[(s.name, i)] = CaseResult(tuple(base["start"]), base["status"], base["passed"], base["failed"],
                                          metrics, sim_steps=1)
        return out

    monkeypatch.setattr(bench, "run_cases", fake_run_cases)
    # the baseline's own environment, whichever MuJoCo runs the tests: the same-environment comparison
    monkeypatch.setattr(bench, "environment", lambda: dict(INSTALLED_BASELINE["environment"]))
    assert main(["bench", "--json", "--workers", "1"]) == 1
    report = json.loads(capsys.readouterr().out)
    flagged = {(s["name"], r["case"], r["metric"]): r for s in report["scenarios"] for r in s["regressions"]}
    expected = [(s, c, m, v) for s, c, m, v in _entries() if v is not None]
    assert {(s, c, m) for s, c, m, _ in expected} <= set(flagged)
    for s, c, m, v in expected:
        assert flagged[(s, c, m)]["baseline"] == v and flagged[(s, c, m)]["now"] == _worsened(s, m, v, c, side)


def test_tolerances_cover_the_measured_noise_tenfold() -> None:
    """Round-off must pass: every difference measured by scripts/bench_noise.py (reruns, 1 vs 2
    workers, editable vs non-editable, another Python) stays under a tenth of its tolerance."""
    from wmrsim.metrics import METRICS

    checked = 0
    for e in NOISE["entries"]:
        if e["metric"] in ("passed", "status"):
            assert not e["outcome_changed"], e
            continue
        if e["metric"] not in METRICS or e["value"] is None:
            assert not e["outcome_changed"], e
            continue
        allowed = INSTALLED_TOLERANCES.get(e["scenario"], e["metric"]).allowed(e["value"])
        assert 10 * e["max_abs"] <= allowed, e
        checked += 1
    assert checked > 200


def test_round_off_floors_sit_below_every_physical_value() -> None:
    """The bug of issue 8: floors far above the baseline let metrics grow 10x unflagged. A floor sized
    to round-off may lie above a baseline value only where that value is round-off itself: the noise
    measurement saw it move by 0.1 % or more. (A floor that is a stated physical resolution or the
    metric's quantum is explained in tolerances.yaml and bounded by the 1.5x property above.)"""
    below = []  # today: omega and slip of parking's straight drives (cases 0 and 4), turns in place
    for scenario, case, metric, value in _entries():
        if value is None or INSTALLED_TOLERANCES.basis(scenario, metric) != "round-off":
            continue
        if abs(value) < INSTALLED_TOLERANCES.get(scenario, metric).abs:
            assert _round_off(scenario, case, metric), (
                f"{scenario} case {case} {metric}: baseline {value!r} is under its round-off floor "
                f"{INSTALLED_TOLERANCES.get(scenario, metric).abs:g} but was not measured to be round-off "
                "(lower the floor, or measure the noise again: python scripts/bench_noise.py)")
            below.append((scenario, case, metric))


def test_computed_torque_gains_25_to_5_regress_line_tracking(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 8's reproduction: a five times weaker inner loop on line_tracking (K_c 25 -> 5 1/s).
    The RMS speed error grows ~7x (4.4e-10 -> 3.3e-9 m/s) and the omega error ~6x; bench must exit 1
    naming both, from a folder outside the clone (the installed baseline). ``--strict``: the
    same-environment comparison on any MuJoCo (these sub-nanometre-per-second errors lie under the
    cross-version floors, which another release's run would use)."""
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "line_tracking", "--workers", "1", "--strict",
                 "--set", "inner_loop.k_v=5", "--set", "inner_loop.k_omega=5"]) == 1
    out = capsys.readouterr().out
    base = INSTALLED_BASELINE["scenarios"]["line_tracking"]["cases"][0]["metrics"]
    for metric in ("rms_v_tracking_error", "rms_omega_tracking_error"):
        prefix = f"REGRESSION: line_tracking case 0: {metric}: baseline {bench._fmt(base[metric])}, now "
        line = next((l for l in out.splitlines() if l.startswith(prefix)), None)
        assert line is not None, out
        assert float(line[len(prefix):].split()[0]) > 4 * base[metric]
    assert "FAILED: regressions against the baseline" in out and "with --set inner_loop.k_v=5" in out


def test_unchanged_line_tracking_passes_from_outside_the_clone(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    # the counterpart of the gains test: the same scenario as committed passes (CI runs the quick suite)
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "line_tracking", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "PASSED: no regressions" in out and "REGRESSION" not in out


def test_direction_none_regresses_on_both_sides() -> None:
    tol = bench.Tolerance(rel=0.01, abs=1e-9)
    assert bench.metric_direction("path_length") == "none"
    for now in (5.0, 7.0):
        finding = bench.compare_metric("s", 0, "path_length", 6.0, now, tol)
        assert finding.kind == "regression" and "both sides" in finding.detail
    assert bench.compare_metric("s", 0, "path_length", 6.0, 6.05, tol) is None
    assert bench.compare_metric("s", 0, "path_length", None, 6.0, tol).kind == "regression"
    assert bench.metric_direction("not_a_metric") == "none"


# ---------------------------------------------------------------------------------------------
# bad input is refused before the run (issue 9)


@pytest.fixture
def no_run(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the suite ran before the bad input was refused")

    monkeypatch.setattr(bench, "run_cases", refuse)


def test_markdown_into_missing_folder_exits_2_before_the_run(no_run: None, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "missing" / "summary.md"
    assert main(["bench", "parking", "--markdown", str(target)]) == 2
    err = capsys.readouterr().err
    assert str(target) in err and "does not exist" in err and "mkdir -p" in err and "Traceback" not in err


@pytest.mark.parametrize("content", [b"\xff\xfe\x00\x01binary\x80", b"\x89PNG\r\n\x1a\n\x00\x00"])
def test_binary_baseline_exits_2_before_the_run(content: bytes, no_run: None, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "baseline.json"
    path.write_bytes(content)
    assert main(["bench", "parking", "--baseline", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "UTF-8" in err and "Traceback" not in err


def test_binary_tolerances_exit_2(no_run: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "tol.yaml"
    path.write_bytes(b"\xff\x00\xfe")
    assert main(["bench", "parking", "--tolerances", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "UTF-8" in err


def test_update_baseline_needs_an_explicit_path(no_run: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--update-baseline"]) == 2
    err = capsys.readouterr().err
    assert "--baseline benchmarks/baseline.json --update-baseline" in err
    assert list(tmp_path.iterdir()) == []  # nothing was created to compare against later
    assert main(["bench", "--update-baseline", "--baseline", str(tmp_path / "no" / "b.json")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["bench", "--update-baseline", "--baseline", str(tmp_path / "b.json"), "--set", "duration=1"]) == 2
    assert "--set" in capsys.readouterr().err


def test_bad_set_exits_2(no_run: None, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "line_tracking", "--set", "inner_loop.k_v=-5"]) == 2
    err = capsys.readouterr().err
    assert "k_v" in err and "Traceback" not in err


# ---------------------------------------------------------------------------------------------
# atomic writes (wmrsim.io)


def test_atomic_write_replaces_whole_or_not_at_all(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    from wmrsim.io import atomic_write_bytes, atomic_write_text

    path = tmp_path / "out.json"
    atomic_write_text(path, "old\n")
    assert path.read_text() == "old\n" and oct(path.stat().st_mode & 0o777) != oct(0o600)

    def broken_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write_bytes(path, b"new, longer content\n")
    assert path.read_text() == "old\n"  # the old file is intact
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # and no temporary file is left
    monkeypatch.undo()
    atomic_write_bytes(path, b"new\n")
    assert path.read_bytes() == b"new\n"


def test_output_paths_of_the_wrong_kind_exit_2_before_the_run(no_run: None, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    a_file = tmp_path / "report"
    a_file.write_text("not a folder")
    assert main(["bench", "parking", "--report", str(a_file)]) == 2
    assert "expected a folder" in capsys.readouterr().err
    assert main(["bench", "parking", "--markdown", str(tmp_path)]) == 2
    assert "is a folder; expected a file name" in capsys.readouterr().err
    assert main(["bench", "parking", "--baseline", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_throughput_is_measured_and_a_slow_loop_only_warns(tree: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """The bench measures the loop against raw mj_step on the same model; below the bound it warns
    on stderr and in the JSON, and the exit code stays the comparison's (0)."""
    from wmrsim import throughput

    monkeypatch.setattr(throughput, "WARN_RATIO", 1e9)  # any real loop is "slow" against this bound
    monkeypatch.setattr(bench, "throughput_warning", lambda rows: throughput.warning(rows, bound=1e9))
    assert _bench(tree, tree / "parking_short.yaml", "--json") == 0
    out, err = capsys.readouterr()
    report = json.loads(out)
    (row,) = report["throughput"]
    assert row["scenario"] == "parking" and row["loop_steps_per_s"] > 0 and row["raw_steps_per_s"] > 0
    assert row["ratio"] == pytest.approx(row["loop_steps_per_s"] / row["raw_steps_per_s"])
    assert "parking" in report["throughput_warning"]
    assert "wmrsim: warning: throughput" in err and "not a failure" in err


def test_throughput_warning_names_only_the_slow_scenarios() -> None:
    from wmrsim.throughput import Throughput, warning

    rows = [Throughput("fast", loop=80.0, raw=100.0), Throughput("slow", loop=20.0, raw=100.0)]
    text = warning(rows)
    assert text is not None and "slow 0.20x" in text and "fast" not in text and "1 of 2" in text
    assert warning([Throughput("fast", loop=80.0, raw=100.0)]) is None


# ---------------------------------------------------------------------------------------------
# across MuJoCo releases (issue 22): the pinned set, the cross-version band, the floors, chaos

CROSS = json.loads((REPO / "benchmarks" / "cross_version.json").read_text())
CHAOS = json.loads((REPO / "benchmarks" / "chaos.json").read_text())


def test_ci_installs_the_pinned_set_the_baseline_was_made_with() -> None:
    pins = dict(line.split("==") for line in (REPO / "constraints.txt").read_text().splitlines()
                if line and not line.startswith("#"))
    assert pins["mujoco"] == INSTALLED_BASELINE["environment"]["mujoco"]
    assert pins["numpy"] == INSTALLED_BASELINE["environment"]["numpy"]
    ci = (REPO / ".ci" / "run").read_text()
    assert 'export PIP_CONSTRAINT="$ROOT/constraints.txt"' in ci  # the quickstart's plain install too
    # users are not pinned: the package keeps a range, open below the next major release
    import tomllib

    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    assert "mujoco>=4.0.1,<5" in deps and not any("==" in d for d in deps)


def _across_baseline(tmp_path: Path, mujoco: str | None = None) -> Path:
    """The installed baseline, as if it had been made with another MuJoCo (by default the other
    release of benchmarks/cross_version.json)."""
    data = json.loads(json.dumps(INSTALLED_BASELINE))
    other = "old" if CROSS["new_environment"]["mujoco"] == INSTALLED_BASELINE["environment"]["mujoco"] else "new"
    data["environment"]["mujoco"] = mujoco or CROSS[f"{other}_environment"]["mujoco"]
    path = tmp_path / "baseline.json"
    path.write_text(json.dumps(data))
    return path


def _replay(monkeypatch: pytest.MonkeyPatch, change) -> None:  # noqa: ANN001
    """bench's runs replaced by the installed baseline's cases, each metric passed through
    ``change(scenario, case, metric, value)`` (no simulation), on the installed baseline's environment
    (whichever MuJoCo runs the tests)."""
    monkeypatch.setattr(bench, "environment", lambda: dict(INSTALLED_BASELINE["environment"]))
    from wmrsim.runner import CaseResult

    def fake_run_cases(jobs, *, workers, keep_trajectories=False, measure_raw=frozenset(), progress=None,  # noqa: ANN001, ANN202
                       on_case=None):
        out = {}
        for s, i in jobs:
            base = INSTALLED_BASELINE["scenarios"][s.name]["cases"][i]
            metrics = {m: change(s.name, i, m, v) for m, v in base["metrics"].items()}
            out[(s.name, i)] = CaseResult(tuple(base["start"]), base["status"], base["passed"], base["failed"],
                                          metrics, sim_steps=1)
        return out

    monkeypatch.setattr(bench, "run_cases", fake_run_cases)


def _measured_other_release():  # noqa: ANN202
    """The values the other MuJoCo release of benchmarks/cross_version.json gave, where they differ."""
    other = "old" if CROSS["new_environment"]["mujoco"] == INSTALLED_BASELINE["environment"]["mujoco"] else "new"
    moved = {(e["scenario"], e["case"], e["metric"]): e[other] for e in CROSS["beyond"]}
    return other, moved


def test_the_measured_release_change_passes_and_is_reported_apart(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """The real MuJoCo 4.0.1 <-> 4.1.0 differences, replayed against the baseline: no regression, and
    the moved values are listed under "changed with mujoco ..."."""
    other, moved = _measured_other_release()
    version = CROSS[f"{other}_environment"]["mujoco"]
    assert len(moved) > 20 and version != INSTALLED_BASELINE["environment"]["mujoco"]
    _replay(monkeypatch, lambda s, i, m, v: moved.get((s, i, m), v))
    baseline = _across_baseline(tmp_path, version)
    assert main(["bench", "--baseline", str(baseline), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    change = f"mujoco {version} -> {INSTALLED_BASELINE['environment']['mujoco']}"
    assert f"changed with {change}" in out and "REGRESSION" not in out and "IMPROVEMENT" not in out
    assert f"cross-version comparison: {change}" in out
    # a sub-micron one is named as within the band (the goalkeeper's twin, facing the MuJoCo run's ball,
    # no longer moves its kinematic_deviation beyond the default band: 7.7e-4 at most)
    assert "CHANGED: skid_turn_in_place case 0: path_length" in out and "within the cross-version band" in out
    assert "goalkeeper" not in out.split(f"changed with {change}")[1]
    # --strict keeps the exact comparison: the same replay regresses
    assert main(["bench", "--baseline", str(baseline), "--workers", "1", "--strict"]) == 1
    assert "REGRESSION: skid_turn_in_place case 0: path_length" in capsys.readouterr().out  # 1.04e-10 m on 4.0.1


def _across_worsened(scenario: str, case: int, metric: str, value, side: int = 1):  # noqa: ANN001, ANN202
    """1.5x worse, or twice the metric's cross-version floor worse where that is more (a change
    smaller than the physical resolution is no change)."""
    if value is None:
        return None
    tol = INSTALLED_TOLERANCES.across(scenario, metric) or INSTALLED_TOLERANCES.get(scenario, metric)
    step = max(0.5 * abs(value), 2.0 * tol.abs)
    direction = bench.metric_direction(metric)
    if direction == "none":
        return value + side * step
    return value + step if direction == "lower" else value - step


def test_a_1_5x_regression_still_fails_across_releases(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """Across releases every metric but the chaotic ones compared on pass/fail only, made 1.5x worse
    on top of the measured release change, is a regression naming the metric."""
    _, moved = _measured_other_release()
    _replay(monkeypatch, lambda s, i, m, v: _across_worsened(s, i, m, moved.get((s, i, m), v)))
    assert main(["bench", "--baseline", str(_across_baseline(tmp_path)), "--workers", "1", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["comparison"] == "cross-version" and report["numerics_change"].startswith("mujoco ")
    flagged = {(s["name"], r["case"], r["metric"]) for s in report["scenarios"] for r in s["regressions"]}
    expected = {(s, c, m) for s, c, m, v in _entries()
                if v is not None and INSTALLED_TOLERANCES.across(s, m) is not None}
    outcome_only = {(s, c, m) for s, c, m, v in _entries() if INSTALLED_TOLERANCES.across(s, m) is None}
    assert expected <= flagged and len(outcome_only) < 40
    assert not flagged & outcome_only


def test_physical_floors_across_releases() -> None:
    tol = INSTALLED_TOLERANCES
    # a path length of 1e-9 m moving by 100 % is zero both times: reported as changed, never a regression
    assert bench.compare_across("skid_turn_in_place", 0, "path_length", 1e-9, 2e-9, tol).kind == "changed"
    assert bench.compare_across("skid_turn_in_place", 0, "path_length", 1e-9, 0.0, tol).kind == "changed"
    # (a heading error of 1e-9 rad lies under even the same-environment resolution, 1e-7 rad)
    assert bench.compare_across("parking", 0, "final_heading_error", 1e-9, 2e-9, tol) is None
    # one at 1 mm moving by 1 % regresses: the band is 0.1 %
    finding = bench.compare_across("line_tracking", 0, "rms_cross_track_error", 1e-3, 1.01e-3, tol)
    assert finding.kind == "regression" and "beyond the cross-version band" in finding.detail
    assert bench.compare_across("line_tracking", 0, "rms_cross_track_error", 1e-3, 1.0005e-3, tol) is None
    # and within one environment the same 100 % move of 1e-9 m is a regression (round-off floors)
    assert bench.compare_metric("skid_turn_in_place", 0, "path_length", 1e-9, 2e-9,
                                tol.get("skid_turn_in_place", "path_length")).kind == "regression"


def test_the_cross_version_band_covers_the_measured_release_change_tenfold() -> None:
    assert not CROSS["status_changes"]
    checked = 0
    for e in CROSS["beyond"]:
        wide = INSTALLED_TOLERANCES.across(e["scenario"], e["metric"])
        if wide is None:  # compared on pass/fail only: it must be one the chaos measurement found
            assert any(c["chaotic"] and (c["scenario"], c["metric"]) == (e["scenario"], e["metric"])
                       for c in CHAOS["entries"]), e
            continue
        assert 10 * e["abs"] <= wide.allowed(e["old"]) or (
            (e["scenario"], e["metric"]) in {(c["scenario"], c["metric"]) for c in CHAOS["entries"] if c["chaotic"]}
            and e["abs"] <= wide.allowed(e["old"])), e  # a chaotic band is 4x its spread, not 10x
        checked += 1
    assert checked > 30


def test_every_measured_chaotic_metric_has_its_band() -> None:
    """What scripts/bench_chaos.py found chaotic is declared in tolerances.yaml with a band of at least
    3x its spread, or compared on pass/fail only; what it found regular moved less than a tenth of
    the cross-version band (a value under its floor: within the floor)."""
    assert CHAOS["delta"] == 1e-9 and CHAOS["mujoco"] == INSTALLED_BASELINE["environment"]["mujoco"]
    chaotic = [e for e in CHAOS["entries"] if e["chaotic"]]
    assert {e["scenario"] for e in chaotic} == {"goalkeeper_noisy_bearings", "goalkeeper_shots"}
    for e in chaotic:
        spec = INSTALLED_TOLERANCES.chaotic.get(e["scenario"], {}).get(e["metric"])
        assert spec is not None, e
        assert spec.compare == "outcome" or spec.rel >= 3 * e["max_rel"], (e, spec)
        assert spec.compare == "band" or 4 * e["max_rel"] >= 0.5, (e, spec)  # outcome only where it must be
        assert not e["outcome_changed"], e
    for e in CHAOS["entries"]:
        if not e["chaotic"] and e["value"] is not None:
            allowed = INSTALLED_TOLERANCES.across(e["scenario"], e["metric"]).allowed(e["value"])
            # a value under its floor (a parked skid-steer's 1e-12 rad/s) may move within the floor itself
            margin = 1 if abs(e["value"]) < INSTALLED_TOLERANCES.across(e["scenario"], e["metric"]).abs else 10
            assert margin * e["max_abs"] <= allowed, e


def test_bench_reports_its_progress_on_stderr(tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A log (CI, a pipe) sees the suite move: one line per scenario on stderr as its last case comes
    back, 'bench: N/M NAME: pass, R regression(s) (C case(s), T s); E s'; --no-progress silences it.
    The cases counted are the ones run (the short scenario's two)."""
    assert _bench(tree, tree / "parking_short.yaml", "--workers", "2") == 0
    err = capsys.readouterr().err
    lines = [l for l in err.splitlines() if l.startswith("bench: ")]
    assert len(lines) == 1 and lines[0].startswith("bench: 1/1 parking: pass, 0 regression(s) (2 case(s), ")
    assert _bench(tree, tree / "parking_short.yaml", "--workers", "1", "--no-progress") == 0
    assert "bench: " not in capsys.readouterr().err
