"""`wmrsim leaderboard`: entries from the loader's own compatibility check, fair tuning, the numbers
are the runner's, the composite rule, and the README block generated from the committed JSON."""

from __future__ import annotations

import copy
import json
import math
from dataclasses import replace
from pathlib import Path

import pytest

import wmrsim
from wmrsim import leaderboard as lb
from wmrsim.cli import main
from wmrsim.controllers import CONTROLLERS
from wmrsim.controllers.tracking import Kanayama
from wmrsim.runner import run_case

ROOT = Path(__file__).parents[1]
FAMILIES = lb.load_families(ROOT / "benchmarks" / "families.yaml")
#: short cases: one second of parking at 2 ms physics steps
FAST = ["duration=1.0", "timestep=0.002"]


def _builtin(controller: str) -> bool:
    """Shipped with wmrsim (other tests register controllers of their own in the same process)."""
    return CONTROLLERS.get(controller).__module__.startswith("wmrsim.")


def _entries(rows: list[lb.Row], *, keep: str | None = None) -> dict[str, dict[str, lb.Entry]]:
    return {row.name: {e.controller: e for e in row.entries if _builtin(e.controller) or e.controller == keep}
            for row in rows}


def test_entries_are_what_the_scenario_loader_accepts() -> None:
    rows = _entries(lb.plan(["circle_tracking", "circle_path_following", "car_lap_kanayama", "car_lap_pure_pursuit",
                             "parking"], families=FAMILIES))
    # the diffdrive circle: the tracking laws (LQR and MPC included; not mpc_dynamic, which needs a car)
    # on the tracking variant, the path laws (not
    # stanley, which needs a front axle) on the path variant
    assert {c: e.scenario for c, e in rows["circle"].items()} == {
        "kanayama": "circle_tracking", "lyapunov_tracking": "circle_tracking", "io_linearization": "circle_tracking",
        "lqr_tracking": "circle_tracking", "mpc_tracking": "circle_tracking",
        "path_following": "circle_path_following", "pure_pursuit": "circle_path_following",
        "rear_wheel_feedback": "circle_path_following"}
    assert "stanley" in rows["car_lap"] and rows["car_lap"]["stanley"].scenario == "car_lap_pure_pursuit"
    # the pose laws that turn in place park the diffdrive; none of them enters a car row
    assert {"polar_pose", "go_to_point", "samson_time_varying", "chained_form"} <= set(rows["parking"])
    assert not {"polar_pose", "go_to_point", "chained_form"} & set(rows["car_lap"])
    for row in rows.values():
        for name, entry in row.items():
            for plant, scenario in entry.runs.items():
                assert scenario.controller.type == name and scenario.plant.value == plant
                cls = CONTROLLERS.get(name)
                assert cls.task_types is None or scenario.task.type in cls.task_types


def test_a_newly_registered_controller_enters_without_any_list() -> None:
    name = "leaderboard_test_kanayama"
    CONTROLLERS.register(name)(type(name, (Kanayama,), {}))
    try:
        rows = _entries(lb.plan(["circle_tracking", "parking"], families=FAMILIES), keep=name)
        assert rows["circle"][name].tuning == "default" and name not in rows["parking"]
    finally:
        CONTROLLERS._items.pop(name)


def test_tuning_is_default_or_declared_by_the_family() -> None:
    rows = _entries(lb.plan(["line_tracking", "line_tracking_path_following", "wall_following"], families=FAMILIES))
    line = rows["line"]
    # `scenario`: the gains written in the family's scenario that names the controller, even one
    # left out of this run (line_tracking_io_linearization)
    assert line["kanayama"].tuning == "family" and line["kanayama"].params == {"k1": 1.5, "k2": 10.0, "k3": 6.0}
    assert line["io_linearization"].params == {"x_m": 0.15, "y_m": 0.0, "k_p": 1.0, "k_v": 2.0}
    assert line["pure_pursuit"].params == {"v_L": 0.4} and line["pure_pursuit"].runs["mujoco"].controller.params.v_L == 0.4
    assert line["lyapunov_tracking"].tuning == "default" and line["lyapunov_tracking"].params == {}
    # a row no family declares keeps its scenario's own controller as written
    assert rows["wall_following"]["wall_follower"].tuning == "scenario"


def test_open_loop_without_defaults_enters_only_where_declared() -> None:
    rows = _entries(lb.plan(["open_loop_exercise", "parking"], families=FAMILIES))
    assert rows["open_loop_exercise"]["open_loop"].tuning == "family"
    assert "open_loop" not in rows["parking"]


@pytest.fixture(scope="module")
def small() -> dict:
    rows = lb.plan(["parking", "wall_following"], families=FAMILIES,
                   overrides=[*FAST, "task.transient=0.5"])
    return lb.run(_builtin_rows(rows), workers=2)


def _builtin_rows(rows: list[lb.Row]) -> list[lb.Row]:
    return [replace(r, entries=tuple(e for e in r.entries if _builtin(e.controller))) for r in rows]


def test_numbers_are_the_runners_on_both_plants(small: dict) -> None:
    (parking,) = [r for r in small["rows"] if r["name"] == "parking"]
    entry = next(e for e in parking["entries"] if e["controller"] == "go_to_point")
    for plant in ("mujoco", "kinematic"):
        scenario = wmrsim.load_scenario("parking", overrides=[*FAST, "task.transient=0.5", f"plant={plant}",
                                                              "controller={type: go_to_point}"])
        case = run_case(scenario, scenario.starts[0])
        assert entry[plant]["main"] == case.metrics["final_position_error"]
        assert entry[plant]["effort"] == case.metrics["effort"]
        assert entry[plant]["passed"] == case.passed
    # a second of parking from 1.8 m away: nobody is there yet, and the table says so
    assert all(not e["mujoco"]["passed"] for e in parking["entries"])
    assert parking["main_metric"] == "final_position_error" and parking["unit"] == "m"
    # the dynamics cost something: the MuJoCo number is not the kinematic one
    assert entry["mujoco"]["main"] != entry["kinematic"]["main"]
    assert entry["kinematic"]["effort"] in (0.0, None) and entry["mujoco"]["effort"] > 0


def _has_compute_time(plant: dict) -> bool:
    """The three compute-time figures, as a worker measured them (wmrsim.compute_time)."""
    return (0 < plant["controller_time_mean"] <= plant["controller_time_max"]
            and isinstance(plant["deadline_misses"], int) and plant["deadline_misses"] >= 0)


def test_entries_record_the_compute_time_from_the_pool(small: dict) -> None:
    """Each entry, on each plant, carries the controller's compute time back from its pool worker;
    the Markdown shows it beside the scores."""
    entries = [e for row in small["rows"] for e in row["entries"]]
    assert entries and all(_has_compute_time(e[plant]) for e in entries for plant in lb.PLANTS)
    assert "ctrl ms MuJoCo (mean / max)" in lb.markdown(small)


def _row(values: list[float | None], direction: str = "lower", status: str = "ok") -> dict:
    def plant(v):
        return {"main": v, "status": status if v is None else "ok", "passed": v is not None}
    return {"name": "r", "direction": direction, "unit": "m", "main_metric": "m", "entries": [
        {"controller": f"c{i}", "task": "pose", "robot": "diffdrive", "scenario": "s", "kinematic": plant(v),
         "mujoco": plant(v)}
        for i, v in enumerate(values)]}


def test_ratios_clip_and_charge_a_diverged_case_the_cap() -> None:
    assert lb.ratios(_row([0.002, 0.004, None], status="diverged"), "mujoco") == {0: 1.0, 1: 2.0, 2: lb.RATIO_CAP}
    assert lb.ratios(_row([0.001, 1.0]), "mujoco")[1] == lb.RATIO_CAP  # 1000x worse is clipped
    assert lb.ratios(_row([0.8, 0.4], direction="higher"), "mujoco") == {0: 1.0, 1: 2.0}
    assert lb.ratios(_row([None, None]), "mujoco") is None  # nobody to compare with


def test_composite_is_the_geometric_mean_of_ratios_over_contested_rows() -> None:
    data = {"rows": [_row([1.0, 2.0]), _row([8.0, 1.0]), _row([5.0])]}  # the single-entry row is left out
    scores = {s["controller"]: s for s in lb.composite(data)}
    assert scores["c0"]["rows"] == 2 and math.isclose(scores["c0"]["mujoco"]["score"], math.sqrt(1.0 * 8.0))
    assert math.isclose(scores["c1"]["mujoco"]["score"], math.sqrt(2.0 * 1.0))
    assert scores["c0"]["mujoco"]["wins"] == 1 and scores["c1"]["mujoco"]["wins"] == 1
    # a controller that does not do the job scores worst: diverging everywhere costs the cap
    data["rows"].append(_row([1.0, None], status="diverged"))
    scores = {s["controller"]: s for s in lb.composite(data)}
    assert scores["c1"]["mujoco"]["score"] > scores["c0"]["mujoco"]["score"]
    assert scores["c1"]["mujoco"]["failed"] == 1


def test_findings_need_a_real_flip_between_plants() -> None:
    row = _row([1.0, 1.5])
    row["entries"][0]["mujoco"]["main"], row["entries"][1]["mujoco"]["main"] = 3.0, 1.6
    (flip, *_) = lb.findings({"rows": [row]})
    assert "`c0` wins on the kinematic plant" in flip and "loses on MuJoCo" in flip
    row["entries"][0]["mujoco"]["main"] = 1.65  # 3% apart is a tie, no finding
    assert lb.findings({"rows": [row]})[0].startswith("No row's winner on the kinematic plant loses on MuJoCo")


def test_html_plots_the_best_and_worst_entry(small: dict, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    page = lb.write_html(small, tmp_path, families=FAMILIES, overrides=[*FAST, "task.transient=0.5"])
    text = page.read_text()
    (parking,) = [r for r in small["rows"] if r["name"] == "parking"]
    picks = lb.pick_best_worst(parking)
    assert [label for label, _ in picks] == ["best", "worst"]
    for label, entry in picks:
        xy = tmp_path / "parking" / f"{label}_{entry['controller']}" / "xy.png"
        assert xy.stat().st_size > 10_000 and f"{label}_{entry['controller']}/xy.png" in text


def test_ray_backend_gives_the_local_numbers(small: dict) -> None:
    pytest.importorskip("ray", reason="the Ray backend test needs ray: pip install 'wmrsim[ray]'")
    rows = lb.plan(["wall_following"], families=FAMILIES, overrides=[*FAST, "task.transient=0.5"])
    remote = lb.run(_builtin_rows(rows), workers=1, backend="ray")
    local = next(r for r in small["rows"] if r["name"] == "wall_following")
    assert remote["rows"][0]["entries"][0]["mujoco"]["metrics"] == local["entries"][0]["mujoco"]["metrics"]
    assert all(_has_compute_time(e[plant]) for e in remote["rows"][0]["entries"] for plant in lb.PLANTS)


# ---------------------------------------------------------------------------------------------
# the committed files and the README


def _committed() -> tuple[dict, dict]:
    data = lb.read_json(ROOT / "benchmarks" / "leaderboard.json")
    baseline = json.loads((ROOT / "benchmarks" / "baseline.json").read_text())
    return data, baseline


def test_readme_block_is_regenerated_from_the_committed_json() -> None:
    data, baseline = _committed()
    readme = (ROOT / "docs" / "leaderboard.md").read_text()
    expected = lb.readme_block(data, baseline, FAMILIES)
    assert lb.readme_current(readme) == expected, (
        f"docs/leaderboard.md's leaderboard block is stale or was edited by hand; regenerate it: {lb.README_COMMAND}")


def test_committed_leaderboard_has_the_entries_of_the_current_suite() -> None:
    """A new scenario, controller, robot or a changed gain makes the committed leaderboard stale."""
    data, _ = _committed()
    committed = {(r["name"], e["controller"], e["scenario"], e["tuning"], json.dumps(e["params"], sort_keys=True))
                 for r in data["rows"] for e in r["entries"]}
    planned = {(r.name, e.controller, e.scenario, e.tuning, json.dumps(e.params, sort_keys=True))
               for r in lb.plan(families=FAMILIES) for e in r.entries if _builtin(e.controller)}
    assert committed == planned, (f"benchmarks/leaderboard.json is stale: rerun `{lb.RUN_COMMAND}` and then "
                                  f"`{lb.README_COMMAND}`; new: {sorted(planned - committed)}, gone: "
                                  f"{sorted(committed - planned)}")


def test_readme_flag_rewrites_only_the_block(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n\n{lb.MARK_START}\n| stale | 1 |\n{lb.MARK_END}\n\nafter\n")
    args = ["leaderboard", "--markdown", "--leaderboard", str(ROOT / "benchmarks" / "leaderboard.json"),
            "--baseline", str(ROOT / "benchmarks" / "baseline.json"), "--readme", str(readme)]
    assert main(args) == 0
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n\n") and text.endswith("\n\nafter\n") and "| stale |" not in text
    data, baseline = _committed()
    assert lb.readme_current(text) == lb.readme_block(data, baseline, FAMILIES)
    assert main(args) == 0 and "already up to date" in capsys.readouterr().out


@pytest.mark.parametrize(("content", "expected"), [
    ("families: {x: {scenarios: [parking], params: {polar_posse: {}}}}", "families.x.params.polar_posse: unknown controller"),
    ("families: {x: {scenarios: [parking], main_metric: rms_eror}}", "families.x.main_metric: unknown metric 'rms_eror'"),
    ("families: {x: {scenarios: [parking], params: {polar_pose: defaults}}}", "got 'defaults': expected a mapping"),
    ("families: {x: {scenario: [parking]}}", "families.x.scenario: unknown key (did you mean 'scenarios'?)"),
    ("families: {x: {scenarios: [parking], main_metric: rms_cross_track_error}}",
     "main metric 'rms_cross_track_error' is not reported by the task of parking"),
    ("families: {x: {scenarios: [parking], params: {polar_pose: {k_rho: -1}}}}", "families.x): controller: gains break the condition k_rho > 0"),
])
def test_bad_families_file_exits_2_naming_file_and_key(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                       content: str, expected: str) -> None:
    path = tmp_path / "families.yaml"
    path.write_text(content)
    assert main(["leaderboard", "parking", "--families", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
    assert str(path) in err or "parking.yaml" in err


def test_markdown_refuses_run_options_and_a_readme_without_markers(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["leaderboard", "--markdown", "parking"]) == 2
    assert "--markdown renders" in capsys.readouterr().err
    readme = tmp_path / "README.md"
    readme.write_text("# no markers here\n")
    assert main(["leaderboard", "--markdown", "--leaderboard", str(ROOT / "benchmarks" / "leaderboard.json"),
                 "--baseline", str(ROOT / "benchmarks" / "baseline.json"), "--readme", str(readme)]) == 2
    assert f"{readme}: no leaderboard block" in capsys.readouterr().err
    assert readme.read_text() == "# no markers here\n"


def test_entries_within_the_resolution_are_marked_as_ties() -> None:
    def entry(value, status="ok"):  # noqa: ANN001, ANN202
        return {"mujoco": {"main": value, "status": status}}

    row = {"unit": "m", "entries": [entry(1.00e-3), entry(1.05e-3), entry(2.0e-3), entry(2.5e-5), entry(9e-6),
                                    entry(None, "diverged")]}
    ranked = [4, 3, 0, 1, 2, 5]  # ascending, the diverged entry last
    # 9e-6 and 2.5e-5 m both lie below the 0.1 mm resolution: a tie; 1.00 and 1.05 mm differ by less than it
    assert lb.ranks(row, ranked) == ["1", "=1", "3", "=3", "5", "6"]
    row["unit"] = "s"  # 0.01 s resolution: 1 ms apart is a tie, 1 s apart is not
    row["entries"] = [entry(4.0), entry(4.001), entry(5.0)]
    assert lb.ranks(row, [0, 1, 2]) == ["1", "=1", "3"]


def test_entries_within_their_numerical_error_are_ties() -> None:
    """2.0 and 2.3 mm are 0.3 mm apart, beyond the 0.1 mm resolution: ranked apart, unless either
    value's numerical error (from the entry's run at half the step) exceeds the gap."""
    def entry(value, error=None):  # noqa: ANN001, ANN202
        return {"mujoco": {"main": value, "status": "ok", "main_error": error}}

    row = {"unit": "m", "entries": [entry(2.0e-3), entry(2.3e-3)]}
    assert lb.ranks(row, [0, 1]) == ["1", "2"]
    row["entries"][1]["mujoco"]["main_error"] = 4e-4
    assert lb.ranks(row, [0, 1]) == ["1", "=1"]
    row["entries"][0]["mujoco"]["main_error"], row["entries"][1]["mujoco"]["main_error"] = 4e-4, None
    assert lb.ranks(row, [0, 1]) == ["1", "=1"]
    assert lb.numerical_error(2.0e-3, 2.1e-3) == pytest.approx(2e-4) and lb.numerical_error(None, 1.0) is None
    assert lb._cell({"status": "ok", "main": 2.0e-3, "main_error": 4e-4}, "m") == "0.002 m ± 0.0004"
    assert lb._cell({"status": "ok", "main": 2.0e-3, "main_error": 1e-8}, "m") == "0.002 m"


def test_each_mujoco_entry_carries_the_error_of_its_main_metric(small: dict) -> None:
    """The entry's main metric at half the step, through lb.numerical_error."""
    (parking,) = [r for r in small["rows"] if r["name"] == "parking"]
    entry = next(e for e in parking["entries"] if e["controller"] == "go_to_point")
    scenario = wmrsim.load_scenario("parking", overrides=[*FAST, "task.transient=0.5", "controller={type: go_to_point}",
                                                          "timestep=0.001", "inner_loop.rate=500"])
    half = run_case(scenario, scenario.starts[0]).metrics["final_position_error"]
    assert entry["mujoco"]["main_error"] == lb.numerical_error(entry["mujoco"]["main"], half)
    assert "main_error" not in entry["kinematic"]


def test_the_dynamic_model_finding_answers_either_way() -> None:
    """Finding 5 compares mpc_dynamic with every other entry on the rows tagged `tyres`."""
    data = lb.read_json(lb.installed_leaderboard())
    found = [f for f in lb.findings(data) if f.startswith("On the fast car scenarios")]
    assert len(found) == 1
    row = next(r for r in data["rows"] if r["name"] == "car_circle_fast")
    entries = {e["controller"]: e["mujoco"]["main"] for e in row["entries"]}
    best_other = min(v for c, v in entries.items() if c != "mpc_dynamic" and v is not None)
    assert ("beats every kinematic law" in found[0]) == (entries["mpc_dynamic"] < best_other)
    worse = copy.deepcopy(data)  # the same board with the dynamic MPC 10x worse than the best other
    for r in worse["rows"]:
        for e in r["entries"]:
            if r["name"] == "car_circle_fast" and e["controller"] == "mpc_dynamic":
                e["mujoco"]["main"] = 10 * best_other
    flipped = [f for f in lb.findings(worse) if f.startswith("On the fast car scenarios")]
    assert "does not beat the best kinematic entry" in flipped[0]
