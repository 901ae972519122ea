"""The controller's compute time: measured per ``command()`` call, summarized, carried to the result JSON,
the run table, the bench and the leaderboard, and never scored (a ``score:`` bound on it is refused).

Wall times are not reproducible, so the real runs assert what is exact (how many calls, which calls
overran a period made to be overrun, what is and is not in the JSON) and only the sign of the times.
"""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path

import pytest
import yaml

import wmrsim
from wmrsim import bench
from wmrsim import compute_time as ct
from wmrsim import leaderboard as lb
from wmrsim.cli import main
from wmrsim.controllers import CONTROLLERS
from wmrsim.resources import scenario_dir
from wmrsim.runner import aggregate

ROOT = Path(__file__).parents[1]
#: half a second of parking: 50 control periods of 10 ms, so 51 control instants (t = 0 and the end)
SHORT = ["duration=0.5"]


def _instants(scenario: wmrsim.Scenario) -> int:
    return round(scenario.duration / scenario.control_period) + 1


# ---------------------------------------------------------------------------------------------
# the arithmetic


def test_summary_counts_the_calls_longer_than_the_period() -> None:
    times = [0.001, 0.012, 0.010, 0.0101, 0.002, 0.25]  # 0.010 is exactly the period: no miss
    s = ct.summary(times, 0.010)
    assert list(s) == list(ct.NAMES)
    assert s["calls"] == 6 and s["deadline_misses"] == 3  # 0.012, 0.0101, 0.25
    assert math.isclose(s["controller_time_mean"], sum(times) / 6) and s["controller_time_max"] == 0.25
    assert ct.summary(times, 0.3)["deadline_misses"] == 0
    assert ct.summary(times, 0.0005)["deadline_misses"] == 6
    assert ct.summary([], 0.01) == {"controller_time_mean": None, "controller_time_max": None,
                                    "deadline_misses": 0, "calls": 0}
    with pytest.raises(ValueError, match="control period must be positive"):
        ct.summary(times, 0.0)


def test_combine_weights_the_means_by_calls() -> None:
    a = {"controller_time_mean": 1e-3, "controller_time_max": 2e-3, "deadline_misses": 1, "calls": 10}
    b = {"controller_time_mean": 4e-3, "controller_time_max": 5e-3, "deadline_misses": 2, "calls": 30}
    c = ct.combine([a, b])
    # (10 * 1 ms + 30 * 4 ms) / 40, not the plain mean of the two means (2.5 ms)
    assert math.isclose(c["controller_time_mean"], 3.25e-3)
    assert c["controller_time_max"] == 5e-3 and c["deadline_misses"] == 3 and c["calls"] == 40
    # combining the cases' summaries is summarizing all their calls at once
    x, y = [0.004, 0.02, 0.001], [0.003, 0.0005, 0.011, 0.002, 0.009, 0.0001]
    whole, parts = ct.summary(x + y, 0.01), ct.combine([ct.summary(x, 0.01), ct.summary(y, 0.01)])
    assert parts["calls"] == whole["calls"] == 9 and parts["deadline_misses"] == whole["deadline_misses"] == 2
    assert math.isclose(parts["controller_time_mean"], whole["controller_time_mean"])
    assert parts["controller_time_max"] == whole["controller_time_max"] == 0.02
    # a case scored without a controller loop (None) is left out; a case with no call weighs nothing
    assert ct.combine([None, a, ct.summary([], 0.01)]) == a
    assert ct.combine([None, None]) is None and ct.combine([]) is None
    assert ct.combine([ct.summary([], 0.01)]) == ct.summary([], 0.01)


# ---------------------------------------------------------------------------------------------
# a real run


@pytest.fixture(scope="module")
def parking() -> tuple[wmrsim.Scenario, wmrsim.Result]:
    scenario = wmrsim.load_scenario("parking", overrides=SHORT)
    return scenario, wmrsim.run(scenario)


def test_every_control_instant_is_timed(parking: tuple[wmrsim.Scenario, wmrsim.Result]) -> None:
    scenario, result = parking
    n = _instants(scenario)
    assert n == 51
    for case in result.cases:
        s = case.controller_time
        assert s["calls"] == n == len(case.trajectory.t[::scenario.steps_per_control])
        assert 0 < s["controller_time_mean"] <= s["controller_time_max"] < case.loop_wall_time_s
        assert s["deadline_misses"] <= s["calls"]
    assert result.controller_time == ct.combine(c.controller_time for c in result.cases)
    assert result.controller_time["calls"] == n * len(result.cases) == 8 * 51


def test_the_block_is_beside_wall_time_and_no_case_holds_timings(parking) -> None:  # noqa: ANN001
    _, result = parking
    data = result.to_dict()
    keys = list(data)
    assert keys.index("controller_time") == keys.index("twin_wall_time_s") + 1 < keys.index("metrics")
    assert data["controller_time"] == result.controller_time and set(data["controller_time"]) == set(ct.NAMES)
    assert not set(ct.NAMES) & set(data["metrics"])  # reported, not a metric
    for case in data["cases"]:
        assert set(case) == {"start", "status", "passed", "failed", "metrics"}  # the baseline stores these
    json.dumps(data, allow_nan=False)


@pytest.fixture
def slow_controller():  # noqa: ANN201
    """``polar_pose`` that takes 30 ms (three 10 ms control periods) on its first three calls."""
    name = "compute_time_test_slow"
    base = CONTROLLERS.get("polar_pose")

    def command(self, obs, t):  # noqa: ANN001, ANN202
        if t < 0.025:  # t = 0, 0.01, 0.02 s
            time.sleep(0.03)
        return base.command(self, obs, t)

    CONTROLLERS.register(name)(type(name, (base,), {"command": command}))
    try:
        yield name
    finally:
        CONTROLLERS._items.pop(name)


def test_overrunning_calls_are_counted_and_change_no_score(slow_controller: str,
                                                           parking: tuple[wmrsim.Scenario, wmrsim.Result]) -> None:
    fast_scenario, fast = parking
    scenario = wmrsim.load_scenario("parking", overrides=[*SHORT, "start=[1.8, 0, 0]",
                                                          f"controller.type={slow_controller}"])
    slow = wmrsim.run(scenario)
    figures = slow.cases[0].controller_time
    assert figures["deadline_misses"] == 3 and figures["calls"] == 51
    assert figures["controller_time_max"] >= 0.03 and figures["controller_time_mean"] >= 3 * 0.03 / 51
    # the same numbers and verdict as the prompt controller from the same start: never scored
    assert slow.cases[0].metrics == fast.cases[0].metrics and slow.passed == fast.passed
    assert fast.cases[0].controller_time["deadline_misses"] == 0


def test_an_environment_scores_without_figures() -> None:
    from wmrsim.env import make

    scenario = wmrsim.load_scenario("parking", overrides=["duration=0.2", "task.transient=0.0"])
    env = make(scenario, case=0)
    step = env.reset()
    while not step.last():
        step = env.step(env.scenario_action())
    case = env.result()
    assert case.controller_time is None and case.metrics
    data = aggregate(scenario, [case], wall_time_s=0.0).to_dict()
    assert data["controller_time"] is None
    json.dumps(data, allow_nan=False)


# ---------------------------------------------------------------------------------------------
# the CLI: the run table, --json, and refusing a score on the figures


def test_run_json_has_the_block_and_the_table_shows_it(capsys: pytest.CaptureFixture[str]) -> None:
    one = [*[f"--set={o}" for o in SHORT], "--set=start=[1.8, 0, 0]"]
    assert main(["run", "parking", *one, "--json"]) == 1  # half a second is too short to park
    data = json.loads(capsys.readouterr().out)
    assert data["controller_time"]["calls"] == 51 and data["controller_time"]["controller_time_mean"] > 0
    assert "controller_time" not in data["cases"][0]

    # the default table fits 120 columns: the compute time is left out, and named as left out
    assert main(["run", "parking", *one]) == 1
    narrow = capsys.readouterr().out.splitlines()
    more = next(line for line in narrow if " more columns: --wide (" in line)
    assert "ctrl ms mean/max" not in narrow[0] and not any(line.startswith("ctrl ms:") for line in narrow)
    assert "misses" in more or more.endswith(", ...)")
    # --wide shows every column, the compute time last
    assert main(["run", "parking", *one, "--wide"]) == 1
    lines = capsys.readouterr().out.splitlines()
    header = lines[0].split("  ")
    assert header[-1].strip() == "misses" and "ctrl ms mean/max" in lines[0]
    case_row, worst_row = lines[2].split(), lines[3].split()
    mean, peak = (float(v) for v in case_row[-2].split("/"))
    assert 0 < mean <= peak and case_row[-1] == "0"  # 10 us calls against a 10 ms period
    assert worst_row[0] == "worst" and worst_row[-2:] == case_row[-2:]  # one case: the scenario's figures are its
    assert any(line.startswith("ctrl ms:") and "never scored" in line and "(10 ms)" in line for line in lines)


@pytest.mark.parametrize("name", ct.NAMES_REFUSED_IN_SCORE)
def test_a_score_bound_on_a_figure_exits_2_naming_file_and_key(name: str, tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    raw = yaml.safe_load((scenario_dir() / "parking.yaml").read_text())
    raw["score"][name] = {"max": 0.001}
    path = tmp_path / "timed.yaml"
    path.write_text(yaml.safe_dump(raw))
    assert main(["run", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "Traceback" not in captured.err
    (line,) = [line for line in captured.err.splitlines() if f"score.{name}" in line]
    assert str(path) in line and "wall-clock" in line and "reported" in line and "never scored" in line
    # through --set too, blamed on the override
    assert main(["run", "parking", f"--set=score.{name}={{max: 1}}"]) == 2
    assert f"--set 'score.{name}={{max: 1}}': score.{name}:" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# the bench: recorded per scenario (process pool included), never compared, never failing


@pytest.fixture(scope="module")
def bench_tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("bench_ct")
    raw = yaml.safe_load((scenario_dir() / "parking.yaml").read_text())
    raw.update({"duration": 0.5, "start": [[1.8, 0.0, 0.0], [-1.8, 0.0, 0.0]]})
    (root / "short.yaml").write_text(yaml.safe_dump(raw))
    assert main(["bench", str(root / "short.yaml"), "--update-baseline", "--baseline", str(root / "baseline.json"),
                 "--workers", "1"]) == 0
    baseline = json.loads((root / "baseline.json").read_text())
    assert "controller_time" not in json.dumps(baseline)  # the baseline stores the case JSON only
    return root


def _bench(root: Path, *extra: str) -> int:
    return main(["bench", str(root / "short.yaml"), "--baseline", str(root / "baseline.json"), *extra])


def test_bench_records_the_figures_from_its_workers(bench_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _bench(bench_tree, "--workers", "2", "--json") == 0  # each case pickled back from a worker
    (entry,) = json.loads(capsys.readouterr().out)["scenarios"]
    figures = entry["controller_time"]
    assert figures["calls"] == 2 * 51 and 0 < figures["controller_time_mean"] <= figures["controller_time_max"]


def test_bench_never_fails_on_the_figures(bench_tree: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    real = bench.run_cases

    def overrun(jobs, **kwargs):  # noqa: ANN001, ANN003, ANN202
        done = real(jobs, **kwargs)
        for case in done.values():  # every call a full second: every one misses its 10 ms
            calls = case.controller_time["calls"]
            case.controller_time = {"controller_time_mean": 1.0, "controller_time_max": 1.0,
                                    "deadline_misses": calls, "calls": calls}
        return done

    monkeypatch.setattr(bench, "run_cases", overrun)
    markdown = bench_tree / "summary.md"
    assert _bench(bench_tree, "--workers", "1", "--markdown", str(markdown)) == 0
    out = capsys.readouterr().out
    assert "PASSED: no regressions" in out and "REGRESSION" not in out
    header, _, row = out.splitlines()[:3]
    assert header.split()[-4:] == ["ctrl", "ms", "mean/max", "misses"] and row.split()[-2:] == ["1000/1000", "102"]
    assert "| 1000/1000 | 102 |" in markdown.read_text()


# ---------------------------------------------------------------------------------------------
# the leaderboard's Markdown, with and without the figures


def _without_column(md: str, title: str) -> str:
    """``md`` with the table column headed ``title`` removed from every table that has it."""
    out, drop = [], None
    for line in md.split("\n"):
        if not line.startswith("|"):
            drop = None
            out.append(line)
            continue
        cells = line.split("|")
        if drop is None and f" {title} " in cells:
            drop = cells.index(f" {title} ")
        out.append("|".join(c for k, c in enumerate(cells) if k != drop) if drop is not None else line)
    return "\n".join(out)


def test_leaderboard_markdown_with_and_without_the_figures() -> None:
    old = lb.read_json(ROOT / "benchmarks" / "leaderboard.json")
    for row in old["rows"]:  # a board made before the figures existed
        for e in row["entries"]:
            for plant in lb.PLANTS:
                for key in ("controller_time_mean", "controller_time_max", "deadline_misses"):
                    e[plant].pop(key, None)
    assert "controller_time_mean" not in json.dumps(old)
    old_md = lb.markdown(old)
    assert "ctrl ms" not in old_md  # rendered as it always was (the README block stays current)

    new = copy.deepcopy(old)
    entries = [e for row in new["rows"] for e in row["entries"]]
    for k, e in enumerate(entries):
        for plant in lb.PLANTS:
            e[plant].update(controller_time_mean=(k + 1) * 1e-5, controller_time_max=(k + 1) * 1e-3,
                            deadline_misses=k)
    first = entries[0]["mujoco"]
    first.update(controller_time_mean=None, controller_time_max=None, deadline_misses=None)  # e.g. a crash
    new_md = lb.markdown(new)
    title = "ctrl ms MuJoCo (mean / max)"
    assert new_md.count(title) == len(new["rows"])
    # the column is all that changed: neither ranks nor any other cell moved
    assert _without_column(new_md, title) == old_md
    assert lb.composite(new) == lb.composite(old)
    cells = {}
    for line in new_md.splitlines():
        if line.startswith("| ") and "`" in line:
            parts = [c.strip() for c in line.strip("|").split("|")]
            if len(parts) == 11:  # a row table's entry line
                cells[(parts[1].strip("`"), parts[2])] = parts[7]
    assert cells[(entries[0]["controller"], entries[0]["scenario"])] == "-"
    second = entries[1]
    assert cells[(second["controller"], second["scenario"])] == "0.02 / 2"  # 2e-5 s / 2e-3 s in ms
