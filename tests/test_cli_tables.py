"""Issue 28: tables that fit 120 columns (``--wide`` for all), progress on stderr as the work finishes
(bench, leaderboard, sweep), and ``describe`` printing each source once and choices as their values."""

from __future__ import annotations

import dataclasses
import io
import json
import re
import sys
from pathlib import Path

import pytest
import yaml

import wmrsim
from wmrsim import bench, tables, verdicts
from wmrsim import leaderboard as lb
from wmrsim.cli import TABLE_WIDTH, format_controller, format_table, main
from wmrsim.controllers import CONTROLLERS
from wmrsim.controllers.base import Controller, ControllerParams, describe_parameters
from wmrsim.resources import scenario_dir
from wmrsim.runner import CaseResult, aggregate
from wmrsim.scenario import bundled_scenarios
from wmrsim.tasks import TASKS

#: a short parking run with two starts (about a second of simulation)
SHORT = ["--set=duration=2", "--set=timestep=0.002", "--set=start=[[1.8, 0, 0], [-1.8, 0, 0]]"]
TIMES = {"controller_time_mean": 1.23e-5, "controller_time_max": 4.56e-3, "deadline_misses": 0, "calls": 10}


def _wide_titles(text: str) -> list[str]:
    """The titles of a --wide table: its first line, cells two or more spaces apart."""
    return re.split(r"\s{2,}", text.splitlines()[0].strip())


def _table(text: str) -> tuple[list[str], list[dict[str, str]], str | None]:
    """(titles, rows, the 'N more columns' line or None) of a printed table."""
    lines = text.splitlines()
    rows = tables.columns_of(lines)
    more = next((line for line in lines if re.match(r"\d+ more columns?: --wide", line)), None)
    return list(rows[0]), rows, more


def _name(title: str) -> str:
    """A metric column's name as the 'more columns' note gives it: no '*', no unit."""
    return title.split(" [")[0].rstrip("*")


# ---------------------------------------------------------------------------------------------
# the run table, from real runs


@pytest.mark.parametrize("args", [["parking", *SHORT], ["line_tracking"]], ids=["parking", "line_tracking"])
def test_a_real_run_fits_120_columns_and_wide_brings_every_column_back(args: list[str],
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", *args])
    out = capsys.readouterr().out
    assert code in (0, 1)
    assert max(map(len, out.splitlines())) <= TABLE_WIDTH, out
    titles, rows, more = _table(out)
    assert main(["run", *args, "--wide"]) == code
    wide = capsys.readouterr().out
    every = _wide_titles(wide)
    assert max(map(len, wide.splitlines())) > TABLE_WIDTH  # the old, full table is there
    assert " more column" not in wide
    assert every[0] == "case" and "ctrl ms mean/max" in every and "misses" in every
    # the default shows every scored metric, the verdict and the status; the note counts the rest
    scenario = wmrsim.load_scenario(args[0], overrides=[a.removeprefix("--set=") for a in args[1:]])
    scored = [f"{m}* [{_unit_of(m)}]" for m in scenario.score if verdicts.scored_per_case(m)]
    assert set(scored) | {"case", "verdict", "status"} <= set(titles)
    hidden = [t for t in every if t not in titles]
    assert titles == [t for t in every if t in titles]  # same order as --wide
    assert more is not None and more.startswith(f"{len(hidden)} more column")
    assert f"--wide ({_name(hidden[0])}, " in more  # named in the order they would come back
    # the same cells in both, row by row
    wide_rows = tables.columns_of(wide.splitlines())
    assert [r["case"] for r in rows] == [r["case"] for r in wide_rows] == [*map(str, range(len(scenario.starts))),
                                                                           "worst"]
    for narrow, full in zip(rows, wide_rows):
        assert all(full[t] == cell for t, cell in narrow.items())


def _unit_of(metric: str) -> str:
    from wmrsim.cli import _unit

    return _unit(metric) or "-"


# ---------------------------------------------------------------------------------------------
# the run table of every bundled scenario, from made-up results as wide as values get


def _made_up(scenario) -> dict:  # noqa: ANN001
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    cases = []
    for i, start in enumerate(scenario.starts):
        # "-1.234e-05": the widest cell _fmt makes; the scored metrics include the sensing ones (odometry)
        metrics = {m: -1.234e-05 for m in [*task.metrics, *scenario.score]}
        status = "diverged" if i == 1 else "ok"
        cases.append(CaseResult(start, status, status == "ok", [] if status == "ok" else list(scenario.score)[:1],
                                metrics, reason="NaN" if status != "ok" else None, time=12.345 if status != "ok" else None,
                                controller_time=dict(TIMES)))
    return aggregate(scenario, cases, wall_time_s=0.0).to_dict()


@pytest.mark.parametrize("name", bundled_scenarios())
def test_every_bundled_scenario_s_table_fits_and_keeps_its_scored_metrics(name: str) -> None:
    scenario = wmrsim.load_scenario(name, check_world=False)
    data = _made_up(scenario)
    times = [dict(TIMES)] * len(scenario.starts)
    text = format_table(data, scenario=scenario, controller_times=times)
    assert max(map(len, text.splitlines())) <= TABLE_WIDTH, text
    titles, rows, more = _table(text)
    assert len(rows) == len(scenario.starts) + 1
    for m in scenario.score:
        if verdicts.scored_per_case(m) and m not in ("reachable", "saved"):
            assert f"{m}* [{_unit_of(m)}]" in titles, (m, titles)
    assert {"case", "verdict", "status"} <= set(titles)
    wide = format_table(data, scenario=scenario, controller_times=times, width=None)
    every = _wide_titles(wide)
    assert set(titles) <= set(every)
    assert (more is None) == (len(titles) == len(every))
    if more is not None:
        assert more.startswith(f"{len(every) - len(titles)} more column")


# ---------------------------------------------------------------------------------------------
# wmrsim.tables itself


def test_a_wrapped_title_reads_back_whole_and_the_lowest_titles_that_fit_are_taken() -> None:
    for title in ("final_position_error* [m]", "rms_omega_tracking_error [rad/s]", "ctrl ms mean/max",
                  "start (x, y, theta)", "peak_torque [N m]"):
        for width in range(1, len(title) + 1):
            lines = tables.wrap_title(title, width)
            joined = ""
            for part in lines:
                joined += part if not joined or joined.endswith("_") else " " + part
            assert joined == title
            assert "[N" not in lines or "[N m]" in lines  # a unit is never broken
    cells = ["1.234e-05"] * 2
    few = [tables.Column("case", ["0", "worst"], essential=True),
           tables.Column("final_position_error* [m]", cells, right=True, priority=1, essential=True)]
    lines, hidden = tables.render(few, width=40)
    assert not hidden and lines[0].split() == ["case", "final_position_error*", "[m]"]  # fits on one line
    many = few + [tables.Column(f"metric_number_{k}* [m]", cells, right=True, priority=2, essential=True)
                  for k in range(5)]
    lines, hidden = tables.render(many, width=80)
    assert not hidden and 1 < lines.index(next(line for line in lines if set(line) <= {"-", " "})) <= 4
    assert all(len(line) <= 80 for line in lines)
    assert list(tables.columns_of(lines)[0]) == [c.title for c in many]
    # the first column is kept however narrow the width; the others go in priority order
    lines, hidden = tables.render(many, width=5)
    assert [c.title for c in hidden] == [c.title for c in many[1:]]
    assert tables.more_note(hidden, width=60).startswith("6 more columns: --wide (final_position_error* [m], ")
    assert len(tables.more_note(hidden, width=60)) <= 60 and tables.more_note([], width=60) is None


def test_wrap_keeps_a_kept_group_whole_and_indents_its_continuation() -> None:
    text = "* scored per case: " + ", ".join(tables.keep(f"metric_{k} <= 0.0100 m") for k in range(12))
    wrapped = tables.wrap(text, width=60).splitlines()
    assert len(wrapped) > 1 and all(len(line) <= 60 for line in wrapped)
    assert all(line.startswith("  ") for line in wrapped[1:])
    for k in range(12):  # no bound is split over two lines
        assert sum(f"metric_{k} <= 0.0100 m" in line for line in wrapped) == 1
    assert " ".join(line.strip() for line in wrapped) == text.replace(tables.NBSP, " ")
    assert tables.wrap(text, width=None) == text.replace(tables.NBSP, " ")  # --wide: one line


# ---------------------------------------------------------------------------------------------
# bench: its table and its progress


def _bench_report(names: list[str]) -> bench.BenchReport:
    reports = [bench.ScenarioReport(n, [0, 1], 2, True, [], results=[]) for n in names]
    return bench.BenchReport(reports, {}, {}, False, 1.0, 100)


BENCH_COLUMNS = ["scenario", "cases", "score", "regressions", "improvements", "ctrl ms mean/max", "misses"]


def test_the_bench_table_fits_120_columns_and_wide_shows_every_column() -> None:
    long = ["parking", "a_scenario_named_at_length_" + "x" * 33]  # 60 characters: no room left for misses
    text = bench.format_report(_bench_report(long))
    assert max(map(len, text.splitlines())) <= 120
    titles, rows, more = _table(text)
    assert titles == BENCH_COLUMNS[:-1] and [r["scenario"] for r in rows] == long
    assert more == "1 more column: --wide (misses)"
    wide = bench.format_report(_bench_report(long), width=None)
    assert _wide_titles(wide) == BENCH_COLUMNS and " more column" not in wide
    assert max(map(len, wide.splitlines())) > 120
    short = bench.format_report(_bench_report(["parking"]))  # a short name leaves room for every column
    assert _wide_titles(short) == BENCH_COLUMNS and " more column" not in short


def test_progress_off_a_terminal_is_one_line_per_item_and_on_one_a_bar(monkeypatch: pytest.MonkeyPatch) -> None:
    stream = io.StringIO()
    progress = bench.Progress("bench", stream=stream).start(2)  # a StringIO is no terminal: lines
    progress.item("parking: pass, 0 regression(s) (8 case(s), 4.20 s)")
    progress.item("line_tracking: FAIL, 2 regression(s) (1 case(s), 2.00 s)", failed=True)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert re.fullmatch(r"bench: 1/2 parking: pass, 0 regression\(s\) \(8 case\(s\), 4\.20 s\); \d+ s", lines[0])
    assert lines[1].startswith("bench: 2/2 line_tracking: FAIL") and len(lines) == 2
    pytest.importorskip("tqdm")
    bar = io.StringIO()
    progress = bench.Progress("bench", stream=bar, bar=True).start(2)
    progress.item("parking: pass")
    progress.item("line_tracking: FAIL", failed=True)
    progress.close()
    assert "2/2 [" in bar.getvalue() and "\r" in bar.getvalue()  # tqdm's bar
    assert "bench: 2/2 line_tracking: FAIL" in bar.getvalue() and "bench: 1/2 parking" not in bar.getvalue()
    monkeypatch.setitem(sys.modules, "tqdm", None)  # a terminal without tqdm: lines again
    plain = io.StringIO()
    progress = bench.Progress("bench", stream=plain, bar=True).start(1)
    progress.item("parking: pass")
    assert plain.getvalue().startswith("bench: 1/1 parking: pass; ")


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("tables")
    raw = yaml.safe_load((scenario_dir() / "parking.yaml").read_text())
    raw.update({"duration": 2.0, "timestep": 0.002, "start": [[1.8, 0.0, 0.0], [-1.8, 0.0, 0.0]]})
    (root / "short.yaml").write_text(yaml.safe_dump(raw))
    raw.update({"name": "parking_two", "start": [[0.0, 1.8, 3.14]]})
    (root / "two.yaml").write_text(yaml.safe_dump(raw))
    assert main(["bench", str(root / "short.yaml"), str(root / "two.yaml"), "--update-baseline", "--baseline",
                 str(root / "baseline.json"), "--workers", "1", "--no-progress"]) == 0
    return root


def test_bench_prints_a_line_per_scenario_on_stderr_and_json_alone_on_stdout(
        tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", str(tree / "short.yaml"), str(tree / "two.yaml"), "--baseline", str(tree / "baseline.json"),
            "--workers", "2"]
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)  # stdout is the JSON alone
    assert [s["name"] for s in report["scenarios"]] == ["parking", "parking_two"]
    lines = [line for line in captured.err.splitlines() if line.startswith("bench: ")]
    assert len(lines) == 2
    found = {re.fullmatch(r"bench: [12]/2 (\w+): (pass|FAIL), 0 regression\(s\) \((\d) case\(s\), \d+\.\d\d s\); \d+ s",
                          line).groups() for line in lines}
    verdict = {s["name"]: "pass" if s["score_passed"] else "FAIL" for s in report["scenarios"]}
    assert found == {("parking", verdict["parking"], "2"), ("parking_two", verdict["parking_two"], "1")}
    assert main([*argv, "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "bench: " not in captured.err and max(map(len, captured.out.splitlines())) <= 120


# ---------------------------------------------------------------------------------------------
# leaderboard and sweep progress


def test_the_leaderboard_prints_a_line_per_entry_on_stderr(monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    def fake_case(scenario, index):  # noqa: ANN001, ANN202 - no simulation: every run passes in 0.5 s
        return {"status": "ok", "passed": scenario.plant.value == "kinematic", "failed": [], "metrics": {},
                "sim_time_s": 1.0, "wall_time_s": 0.5, "time": None, "controller_time": None}

    monkeypatch.setattr(lb, "run_entry_case", fake_case)
    rows = lb.plan(["parking"])
    stream = io.StringIO()
    lb.run(rows, workers=1, progress=bench.Progress("leaderboard", stream=stream, unit="entry"))
    lines = stream.getvalue().splitlines()
    entries = [(row.name, e.controller, e.scenario) for row in rows for e in row.entries]
    assert len(lines) == len(entries) >= 2
    for k, (line, (row, controller, scenario)) in enumerate(zip(lines, entries), 1):
        assert re.fullmatch(rf"leaderboard: {k}/{len(entries)} {row}: {controller} on {scenario}: kinematic pass, "
                            rf"mujoco FAIL \(3 run\(s\), 1\.50 s\); \d+ s", line), line
    assert main(["leaderboard", "parking", "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert len([line for line in captured.err.splitlines() if line.startswith("leaderboard: ")]) == len(entries)
    assert "leaderboard: " not in captured.out  # stdout is the Markdown alone
    assert main(["leaderboard", "parking", "--workers", "1", "--no-progress"]) == 0
    assert "leaderboard: " not in capsys.readouterr().err


def test_a_sweep_prints_a_line_per_case_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.jsonl"
    assert main(["sweep", "--scenario", "parking", "--axis", "controller.k_rho=[1, 3]", "--set", "duration=0.5",
                 "--set", "timestep=0.002", "--set", "start=[[1.8, 0, 0]]", "--workers", "1", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    lines = sorted(line for line in captured.err.splitlines() if line.startswith("sweep: "))
    assert len(lines) == 2 and len(out.read_text().splitlines()) == 2
    for line in lines:
        assert re.fullmatch(r"sweep: [12]/2 case [01] \(controller\.k_rho=[13], start=\(1\.80, 0\.00, 0\.00\)\): "
                            r"FAIL; \d+ s", line), line
    assert "sweep: " not in captured.out


# ---------------------------------------------------------------------------------------------
# describe


def test_describe_goalkeeper_prints_each_source_once_and_choices_as_values(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["describe", "goalkeeper"]) == 0
    out = capsys.readouterr().out
    cls = CONTROLLERS.get("goalkeeper")
    assert out.count(cls.reference) == 1 and out.splitlines()[1] == f"  reference: {cls.reference}"
    assert "<SpeedLaw" not in out and "SpeedLaw." not in out and "u_law = 'ball'  [-]" in out
    own = "wmrsim's choice: the notes leave u open (Goalkeeper docstring)"
    assert out.count(own) == 1  # the first parameter with it; the others point back to that one
    assert "    u_max = 0.8  [m/s]  constraint: > 0\n        largest |u| (ball and sine laws)\n        source: as u_law" in out
    assert "cases = ()  [-]" in out  # "cases[i]" in its description is an index, not a unit
    main(["list", "--params", "goalkeeper"])
    assert capsys.readouterr().out == out


@pytest.mark.parametrize("name", CONTROLLERS.names())
def test_no_controller_repeats_its_reference_or_prints_an_enum_repr(name: str) -> None:
    text = format_controller(name)
    cls = CONTROLLERS.get(name)
    if cls.reference:
        assert text.count(cls.reference) == 1
    assert not re.search(r"<\w+\.\w+: ", text)  # an Enum's repr
    sources = [line.strip() for line in text.splitlines() if line.strip().startswith("source: ")]
    full = [s for s in sources if not s.startswith("source: as ")]
    assert len(full) == len(set(full))  # each source printed in full once


def test_describe_parameters_gives_enums_as_values_anywhere_in_a_default() -> None:
    import enum

    from pydantic import Field

    class Mode(str, enum.Enum):
        fast = "fast"
        slow = "slow"

    class ModeParams(ControllerParams):
        mode: Mode = Field(Mode.fast, description="the mode")
        modes: tuple[Mode, ...] = Field((Mode.fast, Mode.slow), description="modes, in order")
        table: dict[str, Mode] = Field(default_factory=lambda: {"a": Mode.slow}, description="per key [-]")
        index: int = Field(0, description="which of cases[i] to use [-]")

    class Law(Controller):
        Params = ModeParams
        reference = "Someone 2000"

        def command(self, obs, t):  # noqa: ANN001, ANN201
            raise NotImplementedError

    rows = {r.name: r for r in describe_parameters(Law)}
    assert rows["mode"].default == "'fast'" and rows["modes"].default == "('fast', 'slow')"
    assert rows["table"].default == "{'a': 'slow'}"  # a default_factory is a default, not "(required)"
    assert rows["index"].unit == "-" and rows["index"].description == "which of cases[i] to use"
    assert dataclasses.asdict(rows["mode"])["source"] == "Someone 2000"  # the law's, printed once at the top


def test_list_wraps_each_text_beside_its_name_within_120_columns(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert max(map(len, out.splitlines())) <= TABLE_WIDTH
    flat = " ".join(out.split())
    for name in CONTROLLERS.names():  # every reference whole, once the wrapping is undone
        cls = CONTROLLERS.get(name)
        assert f"{name} {' '.join(f'{cls.description} ({cls.reference})'.split())}" in flat
    # a continuation line starts in the text column, never in the name column
    column = out.splitlines()[1].index("[")  # the first scenario's tags
    for line in out.splitlines():
        if line.startswith(" " * (column - 1)) and line.strip():
            assert len(line) - len(line.lstrip()) == column
