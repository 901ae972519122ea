"""The committed convergence study (benchmarks/convergence.json, `wmrsim converge --output ...`)
studied the bundled suite as it is now, and every scored threshold stands at least 3x its numerical
error from the value (docs/numerics.md). Reading the record is cheap; the study itself runs the
suite at h, h/2 and h/4 (about 6 min on 2 cores), so it is regenerated, not run, here."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import wmrsim
from wmrsim import bench, convergence
from wmrsim.cli import main

REPO = Path(__file__).parents[1]
RECORD = json.loads((REPO / "benchmarks" / "convergence.json").read_text())
SUITE = bench.suite()


def test_the_record_studied_every_benchmark_scenario_as_it_is_now():
    assert set(RECORD["scenarios"]) == {s.name for s in SUITE}
    stale = [s.name for s in SUITE if RECORD["scenarios"][s.name]["fingerprint"] != convergence.fingerprint(s)]
    assert not stale, f"scenarios changed since their study; run {convergence.UPDATE_COMMAND}: {stale}"
    for s in SUITE:
        study = RECORD["scenarios"][s.name]
        assert study["rates"] == s.rates
        assert study["timesteps"] == [s.timestep, s.timestep / 2, s.timestep / 4]
        assert set(study["metrics"]) >= set(s.score)


@pytest.mark.parametrize("name", sorted(RECORD["scenarios"]))
def test_every_scored_threshold_stands_3x_above_its_numerical_error(name):
    study = RECORD["scenarios"][name]
    assert not study["diverged"]
    for metric, entry in study["metrics"].items():
        if "bound" not in entry:
            continue
        assert entry["error"] is not None and math.isfinite(entry["error"]), metric
        assert entry["margin"] >= convergence.CLEAR_FACTOR * entry["error"], (metric, entry)
        assert entry["clear"], metric


def test_a_bundled_run_carries_its_numerical_errors_and_a_changed_one_none(capsys):
    assert main(["run", "open_loop_exercise", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    recorded = RECORD["scenarios"]["open_loop_exercise"]["metrics"]
    assert result["numerical_error"] == {m: e["error"] for m, e in recorded.items() if e["error"] is not None}
    assert "kinematic_deviation" in result["numerical_error"]
    changed = wmrsim.run(wmrsim.load_scenario("open_loop_exercise", overrides=["duration=2.0"]))
    assert changed.numerical_error is None  # the study ran another scenario


def test_the_bench_flags_changed_clocks_and_a_stale_study():
    scenario = wmrsim.load_scenario("open_loop_exercise")
    entry = {"rates": scenario.rates}
    assert bench.numerics_findings(scenario, entry) == []
    moved = wmrsim.load_scenario("open_loop_exercise", overrides=["integrator=implicitfast"])
    kinds = {f.metric: f.kind for f in bench.numerics_findings(moved, entry)}
    assert kinds == {"rates": "regression", "convergence": "regression"}
    kinds = {f.metric: f.kind for f in bench.numerics_findings(moved, entry, overridden=True)}
    assert kinds == {"rates": "changed"}  # under --set the clocks changed on purpose, and no study applies


def test_converge_compare_reports_a_verdict_that_changed(tmp_path, capsys):
    record = json.loads(json.dumps(RECORD))
    study = record["scenarios"]["open_loop_exercise"]
    metric = next(m for m, e in study["metrics"].items() if "bound" in e)
    study["metrics"][metric]["clear"] = False  # the record says it was not clear; now it is
    path = tmp_path / "old.json"
    path.write_text(json.dumps(record))
    assert main(["converge", "open_loop_exercise", "--workers", "1", "--no-progress", "--compare", str(path)]) == 0
    assert f"IMPROVEMENT: open_loop_exercise: {metric}" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    assert main(["converge", "open_loop_exercise", "--compare", str(bad)]) == 2
    assert "not a convergence study" in capsys.readouterr().err


def test_the_docs_suite_table_is_the_records():
    """docs/numerics.md's suite table is what scripts/convergence_table.py makes of the record."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("convergence_table", REPO / "scripts" / "convergence_table.py")
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    doc = (REPO / "docs" / "numerics.md").read_text()
    for row in table.rows(RECORD):
        assert row in doc, row
