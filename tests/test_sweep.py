"""`wmrsim sweep`: case expansion, rows as cases finish, resume after a kill, Ray = local, summarize."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from wmrsim import sweep
from wmrsim.cli import main

#: short cases: half a second of parking at 2 ms physics steps
FAST = ["duration=0.5", "timestep=0.002"]


def _rows(path: Path) -> list[dict]:
    return sorted(sweep.read_rows(path), key=lambda r: r["case"])


def test_cases_are_grid_times_samples_times_starts_with_common_random_numbers() -> None:
    spec = sweep.make_sweep("parking", axes={
        "controller.k_rho": [2.0, 3.0],
        "limits.v_max": {"uniform": [0.3, 0.6]},
        "controller.k_alpha": {"normal": [8.0, 0.5]},
        "start": [[1.8, 0, 0], [0, 1.8, 3.14], [-1.8, 0, 0]],
    }, samples=4, seed=11)
    all_cases = sweep.cases(spec)
    assert len(all_cases) == 2 * 4 * 3 and [c.index for c in all_cases] == list(range(24))
    # starts vary fastest, then samples, then the grid
    assert [c.params["start"] for c in all_cases[:3]] == [[1.8, 0, 0], [0, 1.8, 3.14], [-1.8, 0, 0]]
    assert {c.params["controller.k_rho"] for c in all_cases[:12]} == {2.0}
    # the draws are those of numpy's Generator(seed), axis by axis, sample by sample
    rng = np.random.default_rng(11)
    expected = [(rng.uniform(0.3, 0.6), rng.normal(8.0, 0.5)) for _ in range(4)]
    drawn = [(c.params["limits.v_max"], c.params["controller.k_alpha"]) for c in all_cases[:12:3]]
    assert drawn == expected
    # common random numbers: the second grid point sees the same draws as the first
    assert [c.params["limits.v_max"] for c in all_cases[12:]] == [c.params["limits.v_max"] for c in all_cases[:12]]
    # the values reach the scenario
    case = all_cases[13]
    assert case.scenario.controller.params.k_rho == 3.0
    assert case.scenario.limits.v_max == case.params["limits.v_max"]
    assert case.scenario.controller.params.k_alpha == case.params["controller.k_alpha"]
    assert case.scenario.starts == (case.start,)


def test_start_axis_defaults_to_the_scenarios_starts() -> None:
    spec = sweep.make_sweep("parking", axes={"controller.k_rho": [3.0]})
    assert [tuple(c.params["start"]) for c in sweep.cases(spec)] == [tuple(s) for s in spec_starts()]


def spec_starts() -> tuple:
    import wmrsim

    return wmrsim.load_scenario("parking").starts


def test_same_seed_same_cases_other_seed_other_cases() -> None:
    axes = {"controller.k_rho": {"uniform": [1.0, 4.0]}}
    draws = lambda seed: [c.params["controller.k_rho"] for c in sweep.cases(sweep.make_sweep(  # noqa: E731
        "parking", axes=axes, samples=3, seed=seed, overrides=["start=[1.8, 0, 0]"]))]
    assert draws(5) == draws(5) and draws(5) != draws(6)
    assert all(1.0 <= v <= 4.0 for v in draws(5))


@pytest.mark.parametrize("value, expected", [
    ({"uniform": [2, 1]}, "a <= b"),
    ({"normal": [1]}, "two numbers"),
    ({"normal": [1, -1]}, "sigma >= 0"),
    ([], "non-empty list"),
    (3, "non-empty list"),
])
def test_bad_axis_names_the_axis(value: object, expected: str) -> None:
    with pytest.raises(sweep.SweepError, match=expected) as info:
        sweep.parse_axis("controller.k_rho", value, "s.yaml")
    assert "s.yaml: axes.controller.k_rho" in str(info.value)


def test_bad_sweep_file_exits_2_without_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump({"scenario": "parking", "axes": {"controller.k_rhoo": [1, 2]}}))
    assert main(["sweep", str(spec), "-o", str(tmp_path / "r.jsonl"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "k_rhoo" in err and "did you mean 'k_rho'" in err and "Traceback" not in err
    spec.write_text(yaml.safe_dump({"scenario": "parking", "axis": {}}))
    assert main(["sweep", str(spec), "-o", str(tmp_path / "r.jsonl")]) == 2
    assert "axis" in capsys.readouterr().err


def test_sweep_file_runs_and_an_invalid_case_is_a_row(tmp_path: Path) -> None:
    from wmrsim.resources import scenario_dir

    (tmp_path / "base.yaml").write_text((scenario_dir() / "parking.yaml").read_text())
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump({
        "scenario": "base.yaml",  # relative to the sweep file
        "set": {"duration": 0.5, "timestep": 0.002},
        "axes": {"controller.k_rho": [3.0, -1.0], "start": [[1.8, 0, 0], [0, 1.8, 3.14]]},
    }))
    out = tmp_path / "r.jsonl"
    assert main(["sweep", str(spec), "-o", str(out), "--workers", "2", "--no-progress"]) == 0
    rows = _rows(out)
    assert [r["case"] for r in rows] == [0, 1, 2, 3]
    assert [r["status"] for r in rows] == ["ok", "ok", "error", "error"]
    assert "k_rho > 0" in rows[2]["error"] and rows[2]["final_position_error"] is None
    # half a second at most 0.5 m/s with a_max 0.8 m/s^2: the robot has moved, but not far
    assert all(0.0 < r["path_length"] < 0.5 * 0.5 for r in rows[:2])
    assert rows[0]["controller.k_rho"] == 3.0 and rows[0]["start"] == [1.8, 0, 0]


def test_results_file_is_not_overwritten_nor_resumed_by_another_sweep(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    one = sweep.make_sweep("parking", axes={"start": [[1.8, 0, 0]]}, overrides=FAST)
    sweep.run_sweep(one, out, workers=1, progress=False)
    with pytest.raises(sweep.SweepError, match="--resume"):
        sweep.run_sweep(one, out, workers=1, progress=False)
    other = sweep.make_sweep("parking", axes={"start": [[1.8, 0, 0]]}, overrides=["duration=0.4", "timestep=0.002"])
    with pytest.raises(sweep.SweepError, match="another sweep"):
        sweep.run_sweep(other, out, workers=1, progress=False, resume=True)
    # resuming a finished sweep runs nothing
    assert sweep.run_sweep(one, out, workers=1, progress=False, resume=True).skipped == 1
    assert len(sweep.read_rows(out)) == 1


def test_resume_drops_a_row_cut_short_by_a_kill(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    spec = sweep.make_sweep("parking", axes={"start": [[1.8, 0, 0], [0, 1.8, 3.14]]}, overrides=FAST)
    sweep.run_sweep(spec, out, workers=1, progress=False)
    first, second = out.read_text().splitlines()
    out.write_text(first + "\n" + second[: len(second) // 2])  # killed while writing case 1
    assert sweep.run_sweep(spec, out, workers=1, progress=False, resume=True).skipped == 1
    assert out.read_text().splitlines() == [first, second]
    out.write_text(first + "\n" + second)  # killed after the row, before its newline: the row is redone
    assert sweep.run_sweep(spec, out, workers=1, progress=False, resume=True).skipped == 1
    assert out.read_text().splitlines() == [first, second]


def test_killed_sweep_resumes_with_every_case_exactly_once(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    command = [sys.executable, "-m", "wmrsim.cli", "sweep", "--scenario", "parking", "--set", "duration=1.0",
               "--set", "timestep=0.002", "--axis", "controller.k_rho=[2.0, 3.0]", "--workers", "1",
               "--no-progress", "-o", str(out)]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while len(sweep.read_rows(out)) < 3:
            assert process.poll() is None, process.stderr.read().decode()
            assert time.monotonic() < deadline, "the sweep wrote no rows"
            time.sleep(0.05)
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the CLI, its forkserver and its worker
        process.wait()
    before = _rows(out)
    assert 3 <= len(before) < 16
    assert main(command[3:] + ["--resume"]) == 0
    after = _rows(out)
    assert [r["case"] for r in after] == list(range(16))
    assert all(r in after for r in before)  # the rows written before the kill stay as they were
    assert all(r["status"] == "ok" for r in after)


def test_ray_backend_rows_equal_local_rows(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="the Ray backend test needs ray: pip install 'wmrsim[ray]'")
    spec = sweep.make_sweep("parking", axes={
        "controller.k_rho": [2.0, 3.0],
        "limits.v_max": {"uniform": [0.3, 0.6]},
        "start": [[1.8, 0, 0], [0, 1.8, 3.14]],
    }, overrides=FAST, seed=4)
    local, remote = tmp_path / "local.jsonl", tmp_path / "ray.jsonl"
    sweep.run_sweep(spec, local, backend="local", workers=2, progress=False)
    run = sweep.run_sweep(spec, remote, backend="ray", workers=2, progress=False)
    assert run.counts["ok"] == 4
    assert _rows(remote) == _rows(local)
    assert len(_rows(local)) == 4 and all(r["status"] == "ok" for r in _rows(local))


def test_ray_missing_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    spec = sweep.make_sweep("parking", axes={"start": [[1.8, 0, 0]]}, overrides=FAST)
    with pytest.raises(sweep.SweepError, match=r"pip install 'wmrsim\[ray\]'"):
        sweep.run_sweep(spec, tmp_path / "r.jsonl", backend="ray", progress=False)


def test_a_case_that_raises_is_an_error_row(monkeypatch: pytest.MonkeyPatch) -> None:
    import wmrsim.runner

    def explode(scenario, start):
        raise RuntimeError("boom")

    monkeypatch.setattr(wmrsim.runner, "run_case", explode)
    spec = sweep.make_sweep("parking", axes={"start": [[1.8, 0, 0]]}, overrides=FAST)
    (case,) = sweep.cases(spec)
    outcome = sweep.run_one(case.scenario, case.start)
    assert outcome["status"] == "error" and outcome["error"] == "RuntimeError: boom"


def _row(case: int, gain: float, error: float | None, status: str = "ok") -> dict:
    return {"case": case, "sweep": "x", "controller.k_rho": gain, "start": [0, 0, 0], "status": status,
            "passed": error is not None and error < 0.25, "failed": "", "error": None, "time": None,
            "final_position_error": error}


def test_cvar_is_the_mean_of_the_worst_fraction() -> None:
    values = [0.1, 0.4, 0.2, 0.3]
    assert sweep.cvar(values, alpha=0.5) == pytest.approx(0.35)
    assert sweep.cvar(values, alpha=0.25) == pytest.approx(0.4)
    assert sweep.cvar(values, alpha=1.0) == pytest.approx(0.25)
    assert sweep.cvar(values, alpha=0.5, lower_is_better=False) == pytest.approx(0.15)
    assert sweep.cvar([0.1, None, 0.2], alpha=0.5) == math.inf  # a never-settled case is the worst


def test_summarize_ranks_groups_and_reports_cvar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = [_row(0, 1.0, 0.1), _row(1, 1.0, 0.3), _row(2, 2.0, 0.2), _row(3, 2.0, 0.4),
            _row(4, 3.0, None, status="diverged")]
    summary = sweep.summarize(rows, top=2)
    assert summary["metric"] == "final_position_error"
    assert [r["case"] for r in summary["best"]] == [0, 2]
    assert [r["case"] for r in summary["worst"]] == [4, 3]
    assert summary["cvar"] == math.inf and summary["status"]["diverged"] == 1
    by_gain = {g["value"]: g for g in summary["axes"]["controller.k_rho"]}
    assert by_gain["1"]["mean"] == pytest.approx(0.2) and by_gain["1"]["cvar"] == pytest.approx(0.3)
    assert by_gain["2"]["worst"] == pytest.approx(0.4) and by_gain["3"]["ok"] == 0
    assert "start" not in summary["axes"]  # an axis that does not vary is not aggregated
    out = tmp_path / "r.jsonl"
    out.write_text("".join(json.dumps(r) + "\n" for r in rows[:4]))
    assert main(["sweep", "summarize", str(out)]) == 0
    text = capsys.readouterr().out
    assert "CVaR50 (mean of the worst 50%) 0.35" in text and "by controller.k_rho:" in text


def test_summarize_bins_a_random_axis() -> None:
    rows = [_row(i, float(i), float(i)) for i in range(20)]
    groups = sweep.summarize(rows, bins=4)["axes"]["controller.k_rho"]
    assert [g["n"] for g in groups] == [5, 5, 5, 5]
    assert groups[0]["mean"] == pytest.approx(2.0) and groups[-1]["mean"] == pytest.approx(17.0)


def test_a_worker_that_dies_is_a_crashed_row_and_the_sweep_carries_on(tmp_path: Path) -> None:
    import importlib

    from wmrsim.controllers import CONTROLLERS

    importlib.import_module("crash_controller")  # the workers import it again when they unpickle a case
    try:
        spec = sweep.make_sweep("parking", axes={"controller.crash": [False, True, False]},
                                overrides=FAST + ["controller={type: test_crash}", "start=[1.8, 0, 0]"])
        out = tmp_path / "r.jsonl"
        run = sweep.run_sweep(spec, out, workers=2, progress=False)
        rows = _rows(out)
        assert [r["status"] for r in rows] == ["ok", "crashed", "ok"]
        assert "worker process died" in rows[1]["error"]
        assert run.counts == {"ok": 2, "diverged": 0, "error": 0, "crashed": 1}
        # the robot was told to stand still: it only settles on its wheels (well under a millimetre)
        assert rows[0]["path_length"] < 1e-3
    finally:
        CONTROLLERS._items.pop("test_crash", None)
        sys.modules.pop("crash_controller", None)
