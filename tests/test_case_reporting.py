"""Reporting tells the truth per case: the run table, the video caption, the plots' legends and the
HTML report call each case only what its own metrics say, and a bound on an aggregate over the cases
(the goalkeeper's ``reachable_save_rate``) is reported on a line of its own, never as a case's pass.

The results are built from real ``CaseResult`` objects and aggregated by ``runner.aggregate`` (no
simulation), so each test takes milliseconds; ``test_goalkeeper_mujoco.py`` checks a real run.
"""

from __future__ import annotations

import re

import pytest

import wmrsim
from wmrsim import verdicts
from wmrsim.cli import _summary, format_table
from wmrsim.render import case_caption
from wmrsim.runner import CaseResult, aggregate
from wmrsim.tables import columns_of
from wmrsim.tasks import TASKS

#: goalkeeper_shots outcomes as they stood before the ball had drag (4 goals: 6 reachable, 7, 11, 12 not);
#: fixed here so the reporting tests do not follow the physics (today near-post, 7, is reachable)
GOALS, UNREACHABLE = {6, 7, 11, 12}, {7, 11, 12}
COMMON = {"rms_v_tracking_error": 0.01, "rms_omega_tracking_error": 0.1, "kinematic_deviation": 0.1,
          "max_lateral_slip": 0.005, "effort": 0.2, "peak_torque": 0.5, "energy": 0.3, "path_length": 1.0,
          "saturation_fraction": 0.1}


def _shot_case(scenario, saved: bool, reachable: bool) -> CaseResult:
    metrics = {"saved": float(saved), "save_rate": float(saved), "reachable": float(reachable),
               "reachable_save_rate": float(saved) if reachable else None,
               "intercept_error": 0.1 if saved else None, "radial_error_rms": 0.05, "alpha_error_rms": 0.2,
               **COMMON}
    failed = [n for n, b in scenario.score.items() if verdicts.scored_per_case(n) and not b.passes(metrics.get(n))]
    return CaseResult(scenario.starts[0], "ok", not failed, failed, metrics)


def _shots(goals=GOALS, unreachable=UNREACHABLE, overrides=()):
    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=list(overrides))
    cases = [_shot_case(scenario, i not in goals, i not in unreachable) for i in range(len(scenario.starts))]
    return scenario, aggregate(scenario, cases, wall_time_s=0.0)


def _rows(table: str) -> tuple[list[str], list[list[str]]]:
    """(column titles, case rows) of the run table, read by the columns of its rule of dashes (the
    titles may wrap over lines: ``wmrsim.tables.columns_of``); the ``worst`` row is not a case's."""
    rows = columns_of(table.splitlines())
    assert rows, table
    return list(rows[0]), [list(r.values()) for r in rows if r["case"] != "worst"]


def test_the_goalkeeper_table_has_shot_reachable_saved_and_a_goal_is_never_a_pass():
    scenario, result = _shots()
    data = result.to_dict()
    assert result.passed  # 12 of 13 reachable shots saved: the scenario passes, and yet 4 shots are goals
    table = format_table(data, scenario=scenario)
    header, rows = _rows(table)
    assert header[:7] == ["case", "shot", "start (x, y, theta)", "status", "verdict", "reachable", "saved"]
    assert len(rows) == 16
    labels = [s.label for s in scenario.task.params.shots]
    for i, row in enumerate(rows):
        cells = dict(zip(header, row))
        assert cells["shot"] == labels[i]
        assert cells["saved"] == ("no" if i in GOALS else "yes")
        assert cells["reachable"] == ("no" if i in UNREACHABLE else "yes")
        assert cells["verdict"] == ("GOAL" if i in GOALS else "SAVED"), cells
        assert "pass" not in " ".join(row).lower()
    # the aggregate is no case's column, not in the worst row, and has a line of its own
    assert not any(h.startswith("reachable_save_rate") for h in header)
    worst = next(line for line in table.splitlines() if line.startswith("worst"))
    assert "0.9231" not in worst and "pass" not in worst.lower()
    lines = table.splitlines()
    assert "  reachable_save_rate = 0.9231 (12 of 13 cases), bound >= 0.8: PASS" in lines
    assert "  save_rate = 0.75 (12 of 16 cases)" in lines
    assert "  reachable = 0.8125 (13 of 16 cases)" in lines
    heading = lines.index("scenario aggregate over the 16 case(s) (scored on the scenario, not per case):")
    assert heading > lines.index(worst)
    assert _summary(data, scenario.score).splitlines()[-1] == "PASSED"


def test_a_failed_aggregate_fails_the_scenario_on_its_own_line_and_saved_shots_stay_saved():
    scenario, result = _shots(goals=GOALS | {0, 1, 2})  # 9 of 13 reachable saved: 0.69 < 0.8
    data = result.to_dict()
    assert not result.passed and all(c.passed for c in result.cases)  # no case failed on its own
    table = format_table(data, scenario=scenario)
    header, rows = _rows(table)
    verdict = header.index("verdict")
    assert [r[verdict] for r in rows] == ["GOAL" if i in GOALS | {0, 1, 2} else "SAVED" for i in range(16)]
    assert "  reachable_save_rate = 0.6923 (9 of 13 cases), bound >= 0.8: FAIL" in table.splitlines()
    summary = _summary(data, scenario.score).splitlines()
    assert "scenario: failed reachable_save_rate = 0.6923 (9 of 13 cases; bound >= 0.8000)" in summary
    assert not any(line.startswith("case ") for line in summary)  # no case is blamed for the aggregate
    assert summary[-1] == "FAILED"


def test_a_per_case_bound_beside_the_aggregate_keeps_a_goal_a_goal():
    # a per-case bound that every case meets: a goal is still a GOAL, not a pass
    scenario, result = _shots(overrides=["score={reachable_save_rate: {min: 0.8}, radial_error_rms: {max: 0.1}}"])
    table = format_table(result.to_dict(), scenario=scenario)
    header, rows = _rows(table)
    verdict = header.index("verdict")
    assert {rows[i][verdict] for i in GOALS} == {"GOAL"}
    assert "* scored per case: radial_error_rms <= 0.1000 m" in table
    # and one that fails: FAIL, whatever the outcome
    scenario, result = _shots(overrides=["score={reachable_save_rate: {min: 0.8}, radial_error_rms: {max: 0.01}}"])
    header, rows = _rows(format_table(result.to_dict(), scenario=scenario))
    assert {r[header.index("verdict")] for r in rows} == {"FAIL"}
    assert not result.passed


def test_the_caption_names_the_shot_and_its_outcome_and_puts_the_aggregate_apart():
    scenario, result = _shots()
    data = result.to_dict()
    for i, case in enumerate(data["cases"]):
        caption = case_caption(scenario, case, index=i, result=data)
        first, *rest = caption.splitlines()
        label = scenario.task.params.shots[i].label
        outcome = ("GOAL" if i in GOALS else "SAVED") + (" (unreachable)" if i in UNREACHABLE else "")
        assert first == f"shot {label}: {outcome}"
        assert "pass" not in first.lower() and "reachable_save_rate" not in first
        assert rest == ["scenario: reachable_save_rate = 0.9231 (12 of 13 cases), bound >= 0.8: PASS"]
    # without the run's result, the caption is the case's alone
    assert case_caption(scenario, data["cases"][6], index=6) == "shot wide-angle: GOAL"
    # a saved shot that no perfect keeper could have reached
    saved_unreachable = dict(data["cases"][7], metrics=dict(data["cases"][7]["metrics"], saved=1.0))
    assert case_caption(scenario, saved_unreachable, index=7) == "shot near-post: SAVED (unreachable)"


def test_plot_legends_and_report_rows_use_each_case_s_own_verdict(tmp_path):
    pytest.importorskip("matplotlib")
    from wmrsim import plots
    from wmrsim.report import ReportEntry, write_report

    scenario, result = _shots()
    data = result.to_dict()
    recorded = [(i, scenario.starts[i], None, case) for i, case in enumerate(data["cases"])]
    labels = plots.case_legend_labels(scenario, recorded)
    assert labels[6] == "case 6 wide-angle GOAL" and labels[0] == "case 0 centre-slow SAVED"
    assert not any("pass" in label.lower() for label in labels.values())
    assert plots.aggregate_title(scenario, data["cases"]) == (
        "scenario: reachable_save_rate = 0.9231 (12 of 13 cases), bound >= 0.8: PASS")
    assert plots.aggregate_title(scenario, data["cases"][:3]) == ""  # not every case: no aggregate

    score = {name: {"min": b.min} for name, b in scenario.score.items()}
    page = write_report([ReportEntry(result=data, score=score, scenario=scenario)], tmp_path).read_text()
    rows = re.findall(r"<tr>(.*?)</tr>", page)
    case_rows = [re.findall(r"<td[^>]*>(.*?)</td>", r) for r in rows if r.startswith("<td>") and
                 re.match(r"<td>\d+</td>", r)]
    assert [r[1] for r in case_rows] == [s.label for s in scenario.task.params.shots]
    assert [r[4] for r in case_rows] == ["GOAL" if i in GOALS else "SAVED" for i in range(16)]
    assert "PASS" not in " ".join(" ".join(r) for r in case_rows)
    aggregate_row = next(r for r in rows if r.startswith("<td>reachable_save_rate</td>"))
    assert "0.9231" in aggregate_row and "12 of 13 cases" in aggregate_row and "PASS" in aggregate_row
    assert "scored on the aggregate (below)" in page and "pass &ge; 0.8" not in page
    # without the scenario (the benchmark's entries) an unscored case is "-", still never a pass
    page = write_report([ReportEntry(result=data, score=score)], tmp_path / "bare").read_text()
    assert "<td class=outcome>-</td>" in page and "<td class=pass>PASS</td><td" not in page.split("aggregate")[0]


#: one bundled scenario per task type that is scored per case
PER_CASE = ["parking", "line_tracking", "circle_path_following", "wall_following", "goalkeeper_arc", "car_parking"]


@pytest.mark.parametrize("name", PER_CASE)
def test_every_per_case_task_calls_a_case_what_its_own_bounds_say(name):
    scenario = wmrsim.load_scenario(name, check_world=False)
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    assert all(verdicts.scored_per_case(m) for m in scenario.score)
    n = max(3, len(scenario.starts))
    scored = next(iter(scenario.score))
    cases = []
    for i in range(n):
        metrics = {m: 0.0 for m in task.metrics}
        failed = [scored] if i == 1 else []
        status = "diverged" if i == 2 else "ok"
        cases.append(CaseResult(scenario.starts[i % len(scenario.starts)], status, not failed and status == "ok",
                                failed, metrics, reason="NaN" if status != "ok" else None,
                                time=1.0 if status != "ok" else None))
    import dataclasses

    scenario = dataclasses.replace(scenario, starts=tuple(c.start for c in cases))
    data = aggregate(scenario, cases, wall_time_s=0.0).to_dict()
    expected = ["pass", "FAIL", "DIVERGED"] + ["pass"] * (n - 3)
    table = format_table(data, scenario=scenario)
    header, rows = _rows(table)
    assert [r[header.index("verdict")] for r in rows] == expected
    assert "scenario aggregate" not in table  # nothing is scored on an aggregate
    worst = next(line for line in table.splitlines() if line.startswith("worst"))
    assert " FAIL " in worst  # not every case passes its per-case bounds
    for i, case in enumerate(data["cases"]):
        caption = case_caption(scenario, case, index=i, result=data)
        assert caption.startswith(f"{scored} ") and caption.endswith(f": {expected[i]}")
        assert "\n" not in caption
    if len(scenario.score) > 1:  # a case failing its second bound is captioned with that one, not the first
        last = list(scenario.score)[-1]
        failing = dict(data["cases"][0], passed=False, failed=[last])
        assert case_caption(scenario, failing).startswith(f"{last} ")
