"""The ``wmrsim`` command. Thin: parse arguments, call the API, print.

Exit codes (DESIGN.md): 0 ran and passed, 1 ran and failed its score, 2 bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from wmrsim import cli_media

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2
#: exit status after Ctrl-C, as a shell reports a process ended by SIGINT (128 + 2)
EXIT_INTERRUPTED = 130

#: metrics shown in the default table after the scored ones (all of them go to --json and result.json)
TABLE_METRICS = (
    "final_position_error",
    "final_heading_error",
    "settling_time",
    "rms_position_error",
    "rms_cross_track_error",
    "time_to_track",
    "mean_path_speed",
    "rms_v_tracking_error",
    "rms_omega_tracking_error",
    "kinematic_deviation",
    "max_lateral_slip",
    "peak_torque",
    "saturation_fraction",
)
#: the width [characters] the run and bench tables and their notes fit, unless --wide (= wmrsim.tables.WIDTH;
#: not imported from there, so that ``wmrsim --help`` loads only the CLI)
TABLE_WIDTH = 120
#: which of the run table's columns are kept first when they do not all fit (--wide shows every one)
TABLE_PRIORITY = ("case", "scored", "verdict", "status", "label", "flag", "start", "metric", "ctrl", "misses")


class UsageError(Exception):
    """Bad command-line input that is not a scenario problem (exit 2)."""


def _check_output(option: str, path: str | Path | None, *, folder: bool, in_existing_folder: bool = False) -> None:
    """Refuse (exit 2), before anything runs, an output path that cannot be written: its folder must
    be one or be creatable, and take a new file (``wmrsim.io.output_problem``). With
    ``in_existing_folder``, a file's folder must exist already (the files that bench, converge and
    leaderboard write are not given a folder of their own)."""
    from wmrsim.io import output_problem

    if path is None:
        return
    path = Path(path)
    problem = output_problem(path, folder=folder)
    if problem is None and in_existing_folder and not folder and not path.parent.is_dir():
        problem = f"folder {path.parent} does not exist; create it first (mkdir -p {path.parent})"
    if problem is not None:
        raise UsageError(f"{option} {path}: {problem}")


def _fmt(value: float | None) -> str:
    if value is None:
        return "never"
    if isinstance(value, bool):
        return str(value)
    if value == 0 or (1e-3 <= abs(value) < 1e5):
        return f"{value:.4f}"
    return f"{value:.3e}"


def _unit(name: str) -> str:
    from wmrsim.metrics import METRICS

    unit = METRICS.get(name).unit if name in METRICS else ""
    return "" if unit == "-" else unit


#: per-case 0/1 metrics shown as yes/no columns after the verdict, when the result has them
CASE_FLAGS = ("reachable", "saved")


def _bound(threshold: Any) -> str:
    """A score bound as text: ``<= 0.01``, ``>= 0.38`` or ``in [a, b]``."""
    if threshold.min is not None and threshold.max is not None:
        return f"in [{_fmt(threshold.min)}, {_fmt(threshold.max)}]"
    return f"<= {_fmt(threshold.max)}" if threshold.max is not None else f">= {_fmt(threshold.min)}"


def _flag(value: float | None) -> str:
    return "-" if value is None else ("yes" if value else "no")


def format_table(result: dict, score: dict[str, Any] | None = None, *, scenario: Any = None,
                 controller_times: Sequence[dict[str, Any] | None] | None = None,
                 width: int | None = TABLE_WIDTH) -> str:
    """A readable table: one row per case, then the worst case, then the scenario's aggregates.

    Columns: the case (and its label, the goalkeeper's shot), start, status, the case's verdict
    (``wmrsim.verdicts``: DIVERGED, FAIL, the task's outcome such as SAVED or GOAL, pass, or ``-``
    when no bound applies to one case), the per-case flags (``reachable``, ``saved``: yes/no), the
    metrics scored per case (marked ``*``) and the main ones the result has, each with its unit.
    A bound on an aggregate over the cases (``reachable_save_rate``) is the scenario's, never a
    case's: it is printed below the table, one line each, with its value and PASS/FAIL.
    ``scenario`` (optional) gives the case labels and outcomes; ``score`` defaults to its score.
    Where the result has the controller's compute time (``controller_time``), two last columns show
    it: ``ctrl ms`` (mean/max of the ``command()`` calls [ms]) and ``misses`` (calls longer than the
    control period); each case's from ``controller_times`` (its ``wmrsim.compute_time.summary``; the
    case JSON holds no timings, so without it the case rows show ``-``), the ``worst`` row the
    scenario's (the mean over every call, the longest call, the misses summed). Reported, never scored.

    ``width`` [characters] (default 120; None: no limit, ``--wide``): the table and its notes fit it.
    The columns are kept in the order of :data:`TABLE_PRIORITY` (the case, the metrics scored per
    case, the verdict and status, ...) for as long as they fit (``wmrsim.tables``), and a line
    ``N more columns: --wide (...)`` names the ones left out.
    """
    from wmrsim import tables, verdicts

    if score is None and scenario is not None:
        score = scenario.score
    score = score or {}
    per_case = [m for m in score if verdicts.scored_per_case(m)]
    flags = [m for m in CASE_FLAGS if m in result["metrics"]]
    names = [m for m in per_case if m in result["metrics"] and m not in flags]
    names += [m for m in TABLE_METRICS if m in result["metrics"] and m not in names and m not in flags]
    timed = result.get("controller_time") is not None
    per_case_times = list(controller_times or [])
    labels = verdicts.case_labels(scenario) if scenario is not None else None
    outcomes = ([None] * len(result["cases"]) if scenario is None
                else verdicts.case_outcomes(scenario, result["cases"]))
    cases = result["cases"]
    # each column's cells: one per case, then the worst row
    worst_verdict = (verdicts.PASS if all(c["passed"] for c in cases) else verdicts.FAIL) if per_case else ""
    cols: list[tuple[str, str, list[str], bool]] = [  # (kind, title, cells, right-aligned)
        ("case", "case", [*map(str, range(len(cases))), "worst"], False)]
    if labels:
        cols.append(("label", labels[0], [*(labels[1][i] if i < len(labels[1]) else "" for i in range(len(cases))), ""],
                     False))
    cols.append(("start", "start (x, y, theta)",
                 ["(" + ", ".join(f"{v:.2f}" for v in c["start"]) + ")" for c in cases] + [""], False))
    cols.append(("status", "status", [c["status"] if c["status"] == "ok" else f"{c['status']} @ {c['time']:.3f}s"
                                      for c in cases] + [""], False))
    cols.append(("verdict", "verdict", [verdicts.case_verdict(c, score, outcomes[i]) for i, c in enumerate(cases)]
                 + [worst_verdict], False))
    for m in flags:
        cols.append(("flag", f"{m}{'*' if m in score else ''}", [_flag(c["metrics"].get(m)) for c in cases]
                     + ["" if verdicts.has_own_aggregate(m) else _flag(result["metrics"].get(m))], True))
    for m in names:
        cols.append(("scored" if m in per_case else "metric", f"{m}{'*' if m in score else ''} [{_unit(m) or '-'}]",
                     [_fmt(c["metrics"].get(m)) for c in cases] + [_fmt(result["metrics"].get(m))], True))
    if timed:
        cells = [_compute_cells(per_case_times[i] if i < len(per_case_times) else None) for i in range(len(cases))]
        cells.append(_compute_cells(result["controller_time"]))
        cols.append(("ctrl", "ctrl ms mean/max", [c[0] for c in cells], True))
        cols.append(("misses", "misses", [c[1] for c in cells], True))
    columns = [tables.Column(title, cells, right=right, priority=TABLE_PRIORITY.index(kind),
                             essential=TABLE_PRIORITY.index(kind) < TABLE_PRIORITY.index("start"),
                             name=title.split(" [")[0].rstrip("*") if kind in ("scored", "metric") else title)
               for kind, title, cells, right in cols]
    out, hidden = tables.render(columns, width=width)
    shown = {c.title for c in columns} - {c.title for c in hidden}
    more = tables.more_note(hidden, width=width)
    if more:
        out.append(more)
    if per_case:
        out.append("* scored per case: "
                   + ", ".join(tables.keep(f"{m} {_bound(score[m])} {_unit(m)}".rstrip()) for m in per_case))
    if timed and "ctrl ms mean/max" in shown:
        period = f" ({scenario.control_period * 1e3:g} ms)" if scenario is not None else ""
        out.append(f"ctrl ms: wall time of the controller's command() calls on this machine, mean/max [ms]; misses: "
                   f"calls longer than the control period{period}; reported, never scored")
    aggregates = verdicts.aggregate_lines(result, score)
    if aggregates:
        out.append(verdicts.aggregate_heading(result, aggregates))
        out += [f"  {a.text()}" for a in aggregates]
    return tables.wrap("\n".join(out), width=width)


def _compute_cells(figures: dict[str, Any] | None) -> list[str]:
    """The ``ctrl ms mean/max`` and ``misses`` cells of a ``wmrsim.compute_time`` summary (``-``: none)."""
    from wmrsim.compute_time import milliseconds

    if figures is None:
        return ["-", "-"]
    return [f"{milliseconds(figures['controller_time_mean'])}/{milliseconds(figures['controller_time_max'])}",
            str(figures["deadline_misses"])]


def _failure(name: str, value: float | None, threshold: Any | None) -> str:
    """``metric = value unit (bound <= X unit)`` for one failed metric."""
    unit = _unit(name)
    shown = "never" if value is None else f"{_fmt(value)} {unit}".rstrip()
    bound = f" (bound {_bound(threshold)} {unit})".replace(" )", ")") if threshold is not None else ""
    return f"{name} = {shown}{bound}"


def _summary(result: dict, score: dict[str, Any] | None = None, *, width: int | None = TABLE_WIDTH) -> str:
    """The run's one-line summary, each failed case with its failed metrics (value and bound), each
    failed aggregate bound (the scenario's, not a case's), then PASSED/FAILED; each line wrapped to
    ``width`` (None: not wrapped), never inside one metric's value and bound."""
    from wmrsim import tables, verdicts

    score = score or {}
    steps = "integration steps (kinematic plant)" if result["plant"] == "kinematic" else "physics steps"
    twin = result.get("twin_wall_time_s") or 0.0
    twin_note = " " + tables.keep(f"(kinematic twin: {twin:.2f} s more)") if twin else ""
    timing = f"{result['wall_time_s']:.2f} s{twin_note}"
    lines = [
        f"{result['scenario']}: robot {result['robot']}, plant {result['plant']}, controller {result['controller']}, "
        f"{len(result['cases'])} case(s), {result['sim_steps']} {steps} in {timing}",
    ]
    errors = result.get("numerical_error")
    if errors:  # from the shipped study of this very scenario (docs/numerics.md)
        lines.append("numerical error at this step (wmrsim converge): "
                     + ", ".join(tables.keep(f"{m} ±{errors[m]:.2g} {_unit(m)}".rstrip()) for m in errors))
    for i, case in enumerate(result["cases"]):
        failures = "; ".join(tables.keep(_failure(m, case["metrics"].get(m), score.get(m))) for m in case["failed"])
        if case["status"] != "ok":
            lines.append(f"case {i}: {case['status']} at t={case['time']:.3f} s: {case['reason']}")
            if failures:
                lines.append(f"case {i}: failed {failures}")
        elif case["failed"]:
            lines.append(f"case {i}: failed {failures}")
    for aggregate in verdicts.aggregate_lines(result, score):
        if aggregate.passed is False:
            unit = _unit(aggregate.name)
            shown = "none" if aggregate.value is None else f"{_fmt(aggregate.value)} {unit}".rstrip()
            lines.append(f"scenario: failed {aggregate.name} = {shown} ({aggregate.counted}; "
                         f"bound {_bound(score[aggregate.name])} {unit})".replace(" )", ")"))
    lines.append("PASSED" if result["passed"] else "FAILED")
    return tables.wrap("\n".join(lines), width=width)


def write_output(result, directory: Path, *, scenario=None, overwrite: bool = False) -> None:
    """``DIR/result.json`` and one trajectory CSV per case (``DIR/case_<i>.csv``).

    With the ``scenario``, also ``DIR/scenario.yaml`` and ``DIR/case_<i>.npz`` (``recorded.py``),
    from which ``wmrsim render``, ``plot`` and ``report`` work later. Each file is written
    atomically, ``result.json`` last; ``overwrite`` first removes a previous run's files.
    """
    from wmrsim.io import atomic_path, atomic_write_text
    from wmrsim.recorded import RESULT_FILE, clear_run, result_json, write_replay

    directory.mkdir(parents=True, exist_ok=True)
    if overwrite:
        clear_run(directory)
    for i, case in enumerate(result.cases):
        if case.trajectory is not None:
            with atomic_path(directory / f"case_{i}.csv") as temp:
                case.trajectory.write_csv(temp)
    if scenario is not None:
        write_replay(scenario, result, directory)
    atomic_write_text(directory / RESULT_FILE, result_json(result))


def cmd_run(args: argparse.Namespace) -> int:
    import wmrsim

    from wmrsim.recorded import check_output_dir, json_safe, output_lock

    if args.overwrite and not args.output:
        raise UsageError("--overwrite replaces the run in --output DIR: give --output DIR too")
    scenario = wmrsim.load_scenario(args.scenario, overrides=args.set, force=args.force)
    if args.output:  # refused before the run, so a bad path costs no run and mixes no runs
        check_output_dir(Path(args.output), overwrite=args.overwrite)
    media = cli_media.check_run_options(args, scenario)
    # held until the last file (plots, video, report) is written; a second run there is refused
    with output_lock(args.output) if args.output else contextlib.nullcontext():
        if args.output:  # again under the lock: a run that finished meanwhile left its files there
            check_output_dir(Path(args.output), overwrite=args.overwrite)
        finished: list[Any] = []
        try:
            result = wmrsim.run(scenario, on_case=lambda i, case: finished.append((i, case)))
        except KeyboardInterrupt:  # the cases that finished, then main's exit 130
            verdicts = ", ".join(f"case {i} {'pass' if case.passed else 'FAIL'}" for i, case in finished)
            print(f"{scenario.name}: interrupted after {len(finished)} of {len(scenario.starts)} case(s)"
                  + (f": {verdicts}" if verdicts else "") + "; nothing written", file=sys.stderr)
            raise
        data = json_safe(result.to_dict())
        if args.output:
            write_output(result, Path(args.output), scenario=scenario, overwrite=args.overwrite)
        if args.json:
            print(json.dumps(data, indent=2, allow_nan=False))
        else:
            width = None if args.wide else TABLE_WIDTH
            print(format_table(data, scenario=scenario, controller_times=[c.controller_time for c in result.cases],
                               width=width))
            print(_summary(data, scenario.score, width=width))
            if args.output:
                print(f"wrote {Path(args.output) / 'result.json'}")
        if media:
            sys.stdout.flush()
            cli_media.after_run(args, scenario, result)
    return EXIT_PASS if result.passed else EXIT_FAIL


def cmd_validate(args: argparse.Namespace) -> int:
    from wmrsim.scenario import ScenarioError, load_scenario

    bad = 0
    for path in args.files:
        try:
            scenario = load_scenario(path, overrides=args.set, force=args.force)
        except ScenarioError as exc:
            print(str(exc), file=sys.stderr)
            bad += 1
        else:
            print(f"{scenario.source}: ok ({scenario.name}, {len(scenario.starts)} case(s))")
    return EXIT_BAD_INPUT if bad else EXIT_PASS


def format_controller(name: str) -> str:
    """``wmrsim describe NAME``: the law, its source, its conditions and every parameter.

    Generated from the controller's typed parameters (Field description, unit in [...], bounds,
    default), so it cannot drift from the code. The law's reference is printed once, at the top; a
    parameter names a source only where it has one of its own (``json_schema_extra["source"]``), and
    one shared by several parameters is printed in full at the first of them only (``source: as u_law``).
    """
    from wmrsim.controllers import CONTROLLERS
    from wmrsim.controllers.base import describe_parameters, stability_conditions
    from wmrsim.registry import UnknownNameError

    try:
        cls = CONTROLLERS.get(name)
    except UnknownNameError as exc:
        raise UsageError(str(exc)) from None
    lines = [f"{name}: {cls.description}", f"  reference: {cls.reference or '-'}"]
    conditions = stability_conditions(cls)
    if conditions:
        lines.append(f"  stability conditions (refused unless --force): {conditions}")
    if cls.task_types:
        lines.append(f"  tasks: {', '.join(cls.task_types)}")
    lines.append("  parameters (controller.<name> in a scenario):")
    first: dict[str, str] = {}  # each parameter source -> the first parameter that names it
    for row in describe_parameters(cls):
        lines.append(f"    {row.name} = {row.default}  [{row.unit or '-'}]  constraint: {row.constraint}")
        lines.append(f"        {row.description}")
        if row.source and row.source != cls.reference:  # the law's own reference is printed once, above
            lines.append(f"        source: {'as ' + first[row.source] if row.source in first else row.source}")
            first.setdefault(row.source, row.name)
    return "\n".join(lines)


def cmd_describe(args: argparse.Namespace) -> int:
    print(format_controller(args.controller))
    return EXIT_PASS


def cmd_list(args: argparse.Namespace) -> int:
    if args.params:
        print(format_controller(args.params))
        return EXIT_PASS
    from wmrsim.controllers import CONTROLLERS
    from wmrsim.dynamics import INNER_LOOPS
    from wmrsim.robots import ROBOTS
    from wmrsim.scenario import bundled_scenarios, load_scenario
    from wmrsim.tasks import TASKS

    sections: dict[str, list[tuple[str, str]]] = {"scenarios": [], "controllers": []}
    for name in bundled_scenarios():
        s = load_scenario(name, check_world=False)  # only its tags, controller and robot are shown
        tags = f"[{', '.join(s.tags)}] " if s.tags else ""
        sections["scenarios"].append((name, f"{tags}{s.controller.type} on {s.robot}"))
    for name in CONTROLLERS.names():
        cls = CONTROLLERS.get(name)
        sections["controllers"].append((name, f"{cls.description} ({cls.reference})"))
    for title, registry in (("inner loops", INNER_LOOPS), ("robots", ROBOTS), ("tasks", TASKS)):
        sections[title] = [(name, registry.get(name).description) for name in registry.names()]
    import textwrap

    width = max(len(name) for rows in sections.values() for name, _ in rows) + 2
    for title, rows in sections.items():  # each text wrapped beside its name, to TABLE_WIDTH
        print(f"{title}:")
        for name, text in rows:
            lines = textwrap.wrap(text, TABLE_WIDTH - width - 2, break_long_words=False, break_on_hyphens=False)
            print(f"  {name:<{width}}" + f"\n{' ' * (width + 2)}".join(lines or [""]))
    return EXIT_PASS


def _batch() -> None:
    """A command that runs many cases (bench, converge, leaderboard, sweep) uses the compiled kernel on
    all of them (``WMRSIM_JIT=1`` unless set): numba's load, paid once, is small beside the batch
    (``wmrsim.compiled.worth_loading``). The workers it starts inherit it."""
    os.environ.setdefault("WMRSIM_JIT", "1")


def cmd_bench(args: argparse.Namespace) -> int:
    _batch()
    from wmrsim import bench
    from wmrsim.io import atomic_write_text
    from wmrsim.parallel import default_workers

    workers = args.workers or default_workers()
    baseline = Path(args.baseline) if args.baseline else None
    if args.update_baseline:
        if args.quick:
            raise UsageError("--update-baseline runs the full suite; drop --quick")
        if args.set:
            raise UsageError("--update-baseline records the scenarios as they are; drop --set")
        if baseline is None:
            raise UsageError("--update-baseline writes only the file that --baseline names; to refresh the "
                             f"committed baseline, run from the clone's root: {bench.UPDATE_COMMAND}")
        _check_output("--baseline", baseline, folder=False, in_existing_folder=True)
        data = bench.update_baseline(args.scenarios, baseline_path=baseline, workers=workers,
                                     progress=None if args.no_progress else bench.Progress("bench"))
        n_cases = sum(len(entry["cases"]) for entry in data["scenarios"].values())
        print(f"wrote {baseline}: {len(data['scenarios'])} scenario(s), {n_cases} case(s)")
        return EXIT_PASS
    # everything that can be refused is refused before the run
    _check_output("--markdown", args.markdown, folder=False, in_existing_folder=True)
    _check_output("--report", args.report, folder=True)
    tolerances = bench.load_tolerances(Path(args.tolerances) if args.tolerances else None)
    report = bench.bench(args.scenarios, baseline_path=baseline, tolerances=tolerances, overrides=args.set,
                         quick=args.quick, workers=workers, keep_trajectories=bool(args.report),
                         strict=args.strict, progress=None if args.no_progress else bench.Progress("bench"))
    for difference in report.environment_differences:
        print(f"wmrsim: warning: baseline made on another environment: {difference}", file=sys.stderr)
    if report.comparison == "cross-version":
        print(f"wmrsim: compared across {report.numerics_change} with the cross-version band (tolerances.yaml: "
              "cross_version, floors); --strict compares with the same-environment tolerances", file=sys.stderr)
    slow = bench.throughput_warning(report.throughput)
    if slow:  # a warning, never a failure: timings on a shared machine are noisy
        print(f"wmrsim: {slow}", file=sys.stderr)
    if args.markdown:
        atomic_write_text(Path(args.markdown), bench.format_markdown(report))
    if args.json:
        print(json.dumps(report.to_dict(), indent=2, allow_nan=False))
    else:
        print(bench.format_report(report, width=None if args.wide else TABLE_WIDTH))
    if args.report:
        page = bench.write_html(report, Path(args.report))
        print(f"wrote {page}", file=sys.stderr if args.json else sys.stdout)
    return EXIT_PASS if report.ok else EXIT_FAIL


def cmd_converge(args: argparse.Namespace) -> int:
    _batch()
    from wmrsim import bench, convergence
    from wmrsim.io import atomic_write_text
    from wmrsim.parallel import default_workers

    if args.levels < 2:
        raise UsageError(f"--levels: got {args.levels}: at least 2 (3 or more to measure the order)")
    _check_output("--output", args.output, folder=False, in_existing_folder=True)
    record = None
    if args.compare:  # read before the run: a bad file loses nothing
        try:
            record = json.loads(Path(args.compare).read_text(encoding="utf-8"))
            if not isinstance(record, dict) or not isinstance(record.get("scenarios"), dict):
                raise ValueError("no 'scenarios' mapping")
        except (OSError, ValueError) as exc:
            raise UsageError(f"--compare {args.compare}: not a convergence study ({exc})") from None
    scenarios = bench.suite(args.scenarios, overrides=args.set)
    floors = bench.load_tolerances(None).floors
    studies = convergence.converge(scenarios, levels=args.levels, overrides=args.set,
                                   workers=args.workers or default_workers(), floors=floors,
                                   progress=None if args.no_progress else bench.ProgressLines(sys.stderr,
                                                                                              label="converge"))
    data = convergence.to_json(studies, levels=args.levels, overrides=args.set)
    changes = convergence.compare(studies, record) if record is not None else []
    if args.output:
        atomic_write_text(Path(args.output), json.dumps(data, indent=1, allow_nan=False) + "\n")
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print("\n\n".join(convergence.format_study(s) for s in studies))
        unclear = [s.scenario for s in studies if not s.clear]
        print(f"\n{len(studies) - len(unclear)}/{len(studies)} scenario(s) with every scored threshold at least "
              f"{convergence.CLEAR_FACTOR:g}x its numerical error from the value"
              + (f"; not: {', '.join(unclear)}" if unclear else ""))
        if args.compare:
            print("\n".join(changes) if changes else f"no verdict changed against {args.compare}")
        if args.output:
            print(f"wrote {args.output}")
    regressed = any(c.startswith("REGRESSION") for c in changes)
    return EXIT_PASS if all(s.clear for s in studies) and not regressed else EXIT_FAIL


def cmd_leaderboard(args: argparse.Namespace) -> int:
    _batch()
    from wmrsim import bench
    from wmrsim import leaderboard as lb
    from wmrsim.bench import default_baseline, read_baseline
    from wmrsim.parallel import default_workers

    families = lb.load_families(Path(args.families) if args.families else None)
    _check_output("--html", args.html, folder=True)
    if args.markdown:  # render the committed files; nothing runs
        if args.scenarios or args.output or args.set or args.all_cases or args.backend != "local":
            raise UsageError("--markdown renders --leaderboard FILE and --baseline FILE without running: drop "
                             "the scenarios and the run options (--output, --set, --all-cases, --backend)")
        _check_output("--readme", args.readme, folder=False, in_existing_folder=True)
        data = lb.read_json(Path(args.leaderboard) if args.leaderboard else None)
        baseline = read_baseline(Path(args.baseline) if args.baseline else default_baseline())
        block = lb.readme_block(data, baseline, families)
        if args.readme:
            path = Path(args.readme)
            text = path.read_text(encoding="utf-8") if path.is_file() else ""
            new = lb.replace_block(text, block, source=str(path))
            if new != text:
                from wmrsim.io import atomic_write_text

                atomic_write_text(path, new)
            print(f"{path}: leaderboard block {'updated' if new != text else 'already up to date'}")
        else:
            print(block)
        if args.html:
            print(f"wrote {lb.write_html(data, Path(args.html), families=families)}")
        return EXIT_PASS
    if args.readme or args.leaderboard:
        raise UsageError("--readme and --leaderboard go with --markdown (which renders the committed files)")
    _check_output("--output", args.output, folder=False, in_existing_folder=True)
    workers = args.workers or default_workers()
    rows = lb.plan(args.scenarios, families=families, overrides=args.set, all_cases=args.all_cases)
    command = "wmrsim leaderboard " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["leaderboard"] else ""
    data = lb.run(rows, workers=workers, backend=args.backend, address=args.address, all_cases=args.all_cases,
                  command=command.strip(), progress=None if args.no_progress else bench.Progress("leaderboard",
                                                                                                   unit="entry"))
    if args.output:
        lb.write_json(data, Path(args.output))
    print(lb.markdown(data))
    if args.output:
        print(f"wrote {args.output}")
    if args.html:
        print(f"wrote {lb.write_html(data, Path(args.html), families=families, overrides=args.set)}")
    return EXIT_PASS


def _axes(items: list[str]) -> dict:
    import yaml

    from wmrsim.scenario import load_yaml

    axes = {}
    for item in items:
        path, sep, text = item.partition("=")
        if not sep:
            raise UsageError(f"--axis: expected key.path=VALUES, got {item!r}")
        try:
            axes[path] = load_yaml(text)
        except (yaml.YAMLError, RecursionError) as exc:
            raise UsageError(f"--axis {path}: {text!r} is not valid YAML: {exc}") from None
    return axes


def cmd_sweep(args: argparse.Namespace) -> int:
    _batch()
    from wmrsim import sweep

    axes = _axes(args.axis)
    if args.spec and args.scenario:
        raise UsageError("sweep: give a sweep file or --scenario, not both (the file names its scenario)")
    _check_output("--output", args.output, folder=False)
    if args.spec:
        spec = sweep.load_sweep(args.spec, axes=axes, overrides=args.set, samples=args.samples, seed=args.seed,
                                force=args.force)
    elif args.scenario:
        spec = sweep.make_sweep(args.scenario, axes=axes, overrides=args.set, samples=args.samples or 1,
                                seed=args.seed or 0, force=args.force, source="--axis")
    else:
        raise UsageError("sweep: give a sweep file, or --scenario with --axis flags")
    outcome = sweep.run_sweep(spec, args.output, backend=args.backend, workers=args.workers, address=args.address,
                              resume=args.resume, progress=not args.no_progress)
    counts = ", ".join(f"{n} {status}" for status, n in outcome.counts.items() if n) or "nothing to run"
    skipped = f", {outcome.skipped} already done" if outcome.skipped else ""
    print(f"{args.output}: {outcome.total} case(s){skipped}; this run: {counts}")
    return EXIT_PASS


def cmd_view(args: argparse.Namespace) -> int:
    from wmrsim import viewer

    problem = viewer.display_problem()  # before loading anything: headless, refuse at once
    if problem:
        raise viewer.ViewerError(f"wmrsim view: {problem}")
    import wmrsim

    scenario = wmrsim.load_scenario(args.scenario, overrides=args.set, force=args.force)
    viewer.view(scenario, case=args.case, speed=args.speed)
    return EXIT_PASS


def cmd_identify(args: argparse.Namespace) -> int:
    from wmrsim import identify
    from wmrsim.robots import ROBOTS

    if args.robot not in ROBOTS:
        raise UsageError(f"identify: robot: got {args.robot!r}, expected one of {', '.join(ROBOTS.names())}")
    if not ROBOTS.get(args.robot).regressor_names_units:
        raise UsageError(f"identify: robot {args.robot!r} has no identification model")
    for name in ("duration", "hold", "amplitude", "cutoff"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0) or (name == "amplitude" and value > 1):
            raise UsageError(f"identify: --{name}: got {value}, expected a positive number"
                             f"{' at most 1 (a fraction of the torque limit)' if name == 'amplitude' else ''}")
    _check_output("--output", args.output, folder=False)
    result = identify.identify(args.robot, duration=args.duration, signal=identify.Signal(args.signal),
                               hold=args.hold, seed=args.seed, amplitude=args.amplitude, cutoff=args.cutoff)
    identify.write_parameters(result, Path(args.output))
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(identify.format_report(result))
        print(f"wrote {args.output}")
    return EXIT_PASS


def cmd_sweep_summarize(args: argparse.Namespace) -> int:
    from wmrsim import sweep

    path = Path(args.results)
    if not path.exists():
        raise UsageError(f"{path}: results file not found")
    summary = sweep.summarize(sweep.read_rows(path), metric=args.metric, alpha=args.alpha, top=args.top)
    print(json.dumps(summary, indent=2) if args.json else sweep.format_summary(summary))
    return EXIT_PASS


def _version() -> str:
    from wmrsim import __version__

    return __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors exit 2 too
        self.print_usage(sys.stderr)
        print(f"wmrsim: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="wmrsim", description="Kinematic controllers for wheeled robots against MuJoCo dynamics.")
    parser.add_argument("--version", action="version", version=f"wmrsim {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario (a YAML path or a bundled name) and score it")
    run.add_argument("scenario", help="scenario file, or the name of a bundled scenario (e.g. parking)")
    run.add_argument("--json", action="store_true", help="print the result JSON alone on stdout")
    run.add_argument("--wide", action="store_true",
                     help=f"print every column of the table (default: those that fit {TABLE_WIDTH} characters)")
    run.add_argument("--output", metavar="DIR",
                     help="write DIR/result.json, DIR/case_<i>.csv, and DIR/scenario.yaml + DIR/case_<i>.npz for replay")
    run.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                     help="override a scenario field; VALUE is parsed as YAML (repeatable)")
    run.add_argument("--overwrite", action="store_true",
                     help="--output DIR may hold another run: remove its files (only wmrsim's) and write this one")
    run.add_argument("--force", action="store_true", help="run gains that break the controller's conditions")
    cli_media.add_run_options(run)
    run.set_defaults(func=cmd_run)

    cli_media.add_commands(sub)

    validate = sub.add_parser("validate", help="check scenario files without running them")
    validate.add_argument("files", nargs="+")
    validate.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                          help="override a field of every file, as run --set does (repeatable)")
    validate.add_argument("--force", action="store_true", help="accept gains that break the conditions")
    validate.set_defaults(func=cmd_validate)

    lister = sub.add_parser("list", help="bundled scenarios, controllers, inner loops, robots, tasks")
    lister.add_argument("--params", metavar="CONTROLLER",
                        help="one controller's parameters: default, unit, constraint, source (= wmrsim describe)")
    lister.set_defaults(func=cmd_list)

    describe = sub.add_parser("describe", help="a controller's law, source, conditions and parameters")
    describe.add_argument("controller", help="controller name (see `wmrsim list`)")
    describe.set_defaults(func=cmd_describe)

    bench = sub.add_parser("bench", help="regression benchmark: run the benchmark suite, compare with the baseline")
    bench.add_argument("scenarios", nargs="*", help="scenario files or bundled names (default: all tagged benchmark)")
    bench.add_argument("--baseline", metavar="FILE",
                       help="baseline file (default: the one installed with this version of wmrsim)")
    bench.add_argument("--tolerances", metavar="FILE",
                       help="tolerance YAML (default: the one installed with this version of wmrsim)")
    bench.add_argument("--update-baseline", action="store_true",
                       help="run every case and write the file named by --baseline (required); from the clone's "
                            "root: --baseline benchmarks/baseline.json --update-baseline")
    bench.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                       help="override a field of every scenario in the suite, as `run --set` (repeatable)")
    bench.add_argument("--quick", action="store_true", help="run only the first and last case of each scenario")
    bench.add_argument("--no-progress", action="store_true",
                       help="no progress on stderr (a line per scenario as it finishes, or on a terminal with "
                            "tqdm a bar)")
    bench.add_argument("--strict", action="store_true",
                       help="compare with the same-environment tolerances even when the baseline was made with "
                            "another MuJoCo, numpy or platform (default there: the cross-version band)")
    bench.add_argument("--workers", type=_positive, help="worker processes (default: all cores)")
    bench.add_argument("--json", action="store_true", help="print the comparison as JSON")
    bench.add_argument("--wide", action="store_true",
                       help=f"print every column of the table (default: those that fit {TABLE_WIDTH} characters)")
    bench.add_argument("--markdown", metavar="FILE", help="also write a Markdown summary (for CI logs)")
    bench.add_argument("--report", metavar="DIR", help="also write DIR/report.html with tables and plots (plots extra)")
    bench.set_defaults(func=cmd_bench)

    conv = sub.add_parser("converge", help="refine the physics step (h, h/2, h/4) with the rates fixed: each "
                                           "score's numerical error, order and verdict")
    conv.add_argument("scenarios", nargs="*", help="scenario files or bundled names (default: all tagged benchmark)")
    conv.add_argument("--levels", type=int, default=3, help="number of steps, each half the last (default 3)")
    conv.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                      help="override a field of every scenario, as `run --set` (repeatable)")
    conv.add_argument("--workers", type=_positive, help="worker processes (default: all cores)")
    conv.add_argument("--json", action="store_true", help="print the studies as JSON")
    conv.add_argument("--output", metavar="FILE", help="also write the studies as JSON to FILE")
    conv.add_argument("--no-progress", action="store_true", help="no 'converge: N/M cases' lines on stderr")
    conv.add_argument("--compare", metavar="FILE", help="report each verdict that changed against a recorded study "
                                                        "(e.g. benchmarks/convergence.json)")
    conv.set_defaults(func=cmd_converge)

    board = sub.add_parser("leaderboard", help="every compatible controller on every scenario family, both plants")
    board.add_argument("scenarios", nargs="*", help="scenario files or bundled names (default: all tagged benchmark)")
    board.add_argument("--families", metavar="FILE", help="families YAML (default: the installed families.yaml)")
    board.add_argument("--all-cases", action="store_true", help="every start pose (default: the first of each scenario)")
    board.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                       help="override a field of every scenario, as `run --set` (repeatable)")
    board.add_argument("--workers", type=_positive, help="local: processes (default: all cores); ray: local CPUs")
    board.add_argument("--no-progress", action="store_true",
                       help="no progress on stderr (a line per entry as it finishes, or on a terminal with tqdm a bar)")
    board.add_argument("--backend", choices=("local", "ray"), default="local", help="where the cases run")
    board.add_argument("--address", help="ray: address of a running cluster (default: start one locally)")
    board.add_argument("--output", metavar="FILE", help="write the leaderboard JSON (the committed one: "
                       "benchmarks/leaderboard.json)")
    board.add_argument("--html", metavar="DIR", help="also write DIR/leaderboard.html with the plots of the best "
                       "and worst entry per row (plots extra)")
    board.add_argument("--markdown", action="store_true",
                       help="no run: print the README block made from --leaderboard and --baseline")
    board.add_argument("--leaderboard", metavar="FILE", help="with --markdown: leaderboard JSON (default: installed)")
    board.add_argument("--baseline", metavar="FILE", help="with --markdown: baseline JSON (default: installed)")
    board.add_argument("--readme", metavar="FILE", help="with --markdown: replace the block between the "
                       "leaderboard markers in FILE instead of printing it")
    board.set_defaults(func=cmd_leaderboard)

    sweep = sub.add_parser("sweep", help="run a parameter sweep (`wmrsim sweep summarize RESULTS` to summarize)")
    sweep_sub = sweep.add_subparsers(dest="sweep_command", required=True, parser_class=_Parser)
    sweep_run = sweep_sub.add_parser("run", help="run a sweep (the default: `wmrsim sweep SPEC.yaml ...`)")
    sweep_run.add_argument("spec", nargs="?", help="sweep YAML (scenario, set, axes, samples, seed)")
    sweep_run.add_argument("--scenario", help="base scenario, when there is no sweep file")
    sweep_run.add_argument("--axis", metavar="KEY.PATH=VALUES", action="append", default=[],
                           help="an axis: a YAML list (grid), {uniform: [a, b]} or {normal: [mu, sigma]} (repeatable)")
    sweep_run.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                           help="a fixed override of the base scenario (repeatable)")
    sweep_run.add_argument("--samples", type=_positive, help="random draws per grid point (default 1)")
    sweep_run.add_argument("--seed", type=int, help="seed of the random draws (default 0)")
    sweep_run.add_argument("--force", action="store_true", help="run gains that break the controller's conditions")
    sweep_run.add_argument("-o", "--output", required=True, metavar="RESULTS.jsonl",
                           help="results file, one JSON line per case (pandas.read_json(..., lines=True))")
    sweep_run.add_argument("--resume", action="store_true", help="skip the cases already in the results file")
    sweep_run.add_argument("--backend", choices=("local", "ray"), default="local", help="where cases run")
    sweep_run.add_argument("--workers", type=_positive, help="local: processes (default: all cores); ray: local CPUs")
    sweep_run.add_argument("--address", help="ray: address of a running cluster (default: start one locally)")
    sweep_run.add_argument("--no-progress", action="store_true",
                           help="no progress on stderr (a line per case as it finishes, or on a terminal with "
                                "tqdm a bar)")
    sweep_run.set_defaults(func=cmd_sweep)
    view = sub.add_parser("view", help="watch a case live in MuJoCo's viewer (needs a display)")
    view.add_argument("scenario", help="a YAML path or a bundled scenario name")
    view.add_argument("--case", type=int, default=0, help="which start pose (default 0)")
    view.add_argument("--speed", type=float, default=1.0, help="times real time (default 1)")
    view.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario key")
    view.add_argument("--force", action="store_true", help="run gains that break the stability conditions")
    view.set_defaults(func=cmd_view)
    ident = sub.add_parser("identify", help="excite a robot's plant, fit its reduced dynamics by least squares")
    ident.add_argument("robot", help="robot name (see `wmrsim list`): diffdrive, carlike")
    ident.add_argument("-o", "--output", required=True, metavar="FILE.yaml",
                       help="parameter file for inner_loop: {type: computed_torque, model: identified, parameters: FILE}")
    ident.add_argument("--signal", choices=("prbs", "chirp"), default="prbs", help="wheel-torque excitation")
    ident.add_argument("--duration", type=float, default=30.0, help="experiment length [s] (default 30)")
    ident.add_argument("--hold", type=float, default=0.25, help="PRBS shortest level [s] (default 0.25)")
    ident.add_argument("--amplitude", type=float, default=0.3,
                       help="excitation, fraction of the wheel-torque limit (default 0.3)")
    ident.add_argument("--cutoff", type=float, default=5.0, help="low-pass filter on both sides [Hz] (default 5)")
    ident.add_argument("--seed", type=int, default=0, help="seed of the PRBS (default 0)")
    ident.add_argument("--json", action="store_true", help="print the result as JSON")
    ident.set_defaults(func=cmd_identify)

    summarize = sweep_sub.add_parser("summarize", help="best/worst cases, per-axis aggregates, CVaR")
    summarize.add_argument("results", help="results file of a sweep")
    summarize.add_argument("--metric", help="error metric to rank by (default: the first tracking/position error)")
    summarize.add_argument("--alpha", type=float, default=0.5, help="CVaR fraction of worst cases (default 0.5)")
    summarize.add_argument("--top", type=_positive, default=5, help="best and worst cases to list (default 5)")
    summarize.add_argument("--json", action="store_true", help="print the summary as JSON")
    summarize.set_defaults(func=cmd_sweep_summarize)
    return parser


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _sweep_argv(argv: list[str]) -> list[str]:
    """``wmrsim sweep SPEC ...`` means ``wmrsim sweep run SPEC ...``; ``sweep summarize`` stays."""
    if argv[:1] == ["sweep"] and not (argv[1:2] and argv[1] in ("run", "summarize", "-h", "--help")):
        return ["sweep", "run", *argv[1:]]
    return argv


def _plugin_warnings(show: Callable[..., None]) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints a plugin warning as one ``wmrsim: warning:`` line."""
    from wmrsim.registry import PluginWarning

    def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
        if issubclass(category, PluginWarning):
            print(f"wmrsim: warning: {message}", file=sys.stderr)
        else:
            show(message, category, filename, lineno, file, line)

    return show_warning


def _load_simulation_stack() -> None:
    """Import what every simulating command needs (mujoco, numpy, pydantic, the scenario schema and
    the runner) with CPython's cyclic garbage collector paused, then freeze what was loaded.

    The imports leave some 57 000 long-lived container objects (modules, classes, validation
    schemas) and little garbage, and the collector would walk them again and again as they are
    made (about 40 ms here: ``scripts/startup.py``). Frozen (``gc.freeze``), they are also left
    out of the collections during the run, for which the collector is back on.
    """
    gc.disable()
    try:
        import wmrsim.runner  # noqa: F401
        import wmrsim.scenario  # noqa: F401
    finally:
        gc.freeze()
        gc.enable()


#: the commands that load scenarios and run simulations (``list``, ``describe`` and ``--help`` load less)
_SIMULATING = (cmd_run, cmd_validate, cmd_bench, cmd_converge, cmd_leaderboard, cmd_sweep, cmd_identify)
# (cmd_view loads the simulator only once it knows a window can open)


def _name_notes(args: argparse.Namespace) -> None:
    """A ``wmrsim: note:`` line for each bare scenario name given that was taken as the bundled
    scenario although a local file of that name exists too (``wmrsim.scenario.shadow_note``)."""
    from wmrsim.scenario import shadow_note

    given = [getattr(args, "scenario", None), *getattr(args, "scenarios", ()), *getattr(args, "files", ())]
    for name in dict.fromkeys(g for g in given if g):
        note = shadow_note(name)
        if note is not None:
            print(f"wmrsim: note: {note}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(_sweep_argv(list(sys.argv[1:] if argv is None else argv)))
    handler: Callable[[argparse.Namespace], int] = args.func
    if "wmrsim.bench" in sys.modules:  # a Ctrl-C's summary counts this command's items only
        sys.modules["wmrsim.bench"].Progress.current = None
    if handler in _SIMULATING and "wmrsim.runner" not in sys.modules:  # once per process
        _load_simulation_stack()
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _plugin_warnings(warnings.showwarning)
            if handler in _SIMULATING:
                _name_notes(args)
            return handler(args)
    except KeyboardInterrupt:  # Ctrl-C (SIGINT): no traceback; what was written stays as it was
        progress = getattr(sys.modules.get("wmrsim.bench"), "Progress", None)
        summary = progress.current.interrupted() if progress is not None and progress.current is not None else None
        if summary:  # bench, leaderboard, sweep: what finished
            print(summary, file=sys.stderr)
        print("wmrsim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `wmrsim list | head`: the reader left, nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PASS
    except (UsageError, cli_media.MediaError, *_input_errors()) as exc:
        print(f"wmrsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _input_errors() -> tuple[type[Exception], ...]:
    """Bad-input errors of the scenario, bench and sweep modules (exit 2). Imported only when an
    error is raised, so that ``wmrsim --help`` loads none of them."""
    from wmrsim.bench import BenchError
    from wmrsim.leaderboard import LeaderboardError
    from wmrsim.recorded import OutputError
    from wmrsim.scenario import ScenarioError
    from wmrsim.sweep import SweepError
    from wmrsim.viewer import ViewerError

    return (ScenarioError, BenchError, LeaderboardError, OutputError, SweepError, ViewerError)


def console_main() -> None:
    """The ``wmrsim`` console script: :func:`main`, then exit with its code.

    Everything left is frozen first (``gc.freeze``): the interpreter's final collection at exit
    would walk every object of the run only to free memory the process returns anyway (about 60 ms
    after a run here). Files and pools are closed by then, by their ``with`` blocks and atexit hooks.
    """
    code = main()
    sys.stdout.flush()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    console_main()
