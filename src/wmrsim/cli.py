"""The ``wmrsim`` command. Thin: parse arguments, call the API, print.

Exit codes (DESIGN.md): 0 ran and passed, 1 ran and failed its score, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from wmrsim.scenario import ScenarioError

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2

#: metrics shown in the default table (all of them go to --json and result.json)
TABLE_METRICS = (
    "final_position_error",
    "final_heading_error",
    "settling_time",
    "rms_cross_track_error",
    "time_to_track",
    "rms_v_tracking_error",
    "rms_omega_tracking_error",
    "kinematic_deviation",
    "max_lateral_slip",
    "peak_torque",
    "saturation_fraction",
)


class UsageError(Exception):
    """Bad command-line input that is not a scenario problem (exit 2)."""


def _fmt(value: float | None) -> str:
    if value is None:
        return "never"
    if isinstance(value, bool):
        return str(value)
    if value == 0 or (1e-3 <= abs(value) < 1e5):
        return f"{value:.4f}"
    return f"{value:.3e}"


def format_table(result: dict) -> str:
    """A readable table: one row per case, the scored and main metrics as columns."""
    names = [m for m in TABLE_METRICS if m in result["metrics"]]
    header = ["case", "start (x, y, theta)", "status", "pass", *names]
    rows = []
    for i, case in enumerate(result["cases"]):
        start = "(" + ", ".join(f"{v:.2f}" for v in case["start"]) + ")"
        status = case["status"] if case["status"] == "ok" else f"{case['status']} @ {case['time']:.3f}s"
        rows.append([str(i), start, status, "yes" if case["passed"] else "NO",
                     *[_fmt(case["metrics"].get(m)) for m in names]])
    rows.append(["worst", "", "", "yes" if result["passed"] else "NO", *[_fmt(result["metrics"].get(m)) for m in names]])
    widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(header)]
    line = lambda cells: "  ".join(c.rjust(w) if j >= 3 else c.ljust(w) for j, (c, w) in enumerate(zip(cells, widths)))  # noqa: E731
    out = [line(header), line(["-" * w for w in widths])] + [line(r) for r in rows]
    return "\n".join(out)


def _summary(result: dict) -> str:
    lines = [
        f"{result['scenario']}: robot {result['robot']}, plant {result['plant']}, controller {result['controller']}, "
        f"{len(result['cases'])} case(s), {result['sim_steps']} physics steps in {result['wall_time_s']:.2f} s",
    ]
    for i, case in enumerate(result["cases"]):
        if case["status"] != "ok":
            lines.append(f"case {i}: {case['status']} at t={case['time']:.3f} s: {case['reason']}")
        elif case["failed"]:
            lines.append(f"case {i}: failed " + ", ".join(case["failed"]))
    lines.append("PASSED" if result["passed"] else "FAILED")
    return "\n".join(lines)


def write_output(result, directory: Path) -> None:
    """``DIR/result.json`` and one trajectory CSV per case (``DIR/case_<i>.csv``)."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "result.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    for i, case in enumerate(result.cases):
        if case.trajectory is not None:
            case.trajectory.write_csv(directory / f"case_{i}.csv")


def cmd_run(args: argparse.Namespace) -> int:
    import wmrsim

    scenario = wmrsim.load_scenario(args.scenario, overrides=args.set, force=args.force)
    result = wmrsim.run(scenario)
    data = result.to_dict()
    if args.output:
        write_output(result, Path(args.output))
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(format_table(data))
        print(_summary(data))
        if args.output:
            print(f"wrote {Path(args.output) / 'result.json'}")
    return EXIT_PASS if result.passed else EXIT_FAIL


def cmd_validate(args: argparse.Namespace) -> int:
    from wmrsim.scenario import load_scenario

    bad = 0
    for path in args.files:
        try:
            scenario = load_scenario(path, force=args.force)
        except ScenarioError as exc:
            print(str(exc), file=sys.stderr)
            bad += 1
        else:
            print(f"{scenario.source}: ok ({scenario.name}, {len(scenario.starts)} case(s))")
    return EXIT_BAD_INPUT if bad else EXIT_PASS


def cmd_list(args: argparse.Namespace) -> int:
    from wmrsim.controllers import CONTROLLERS
    from wmrsim.dynamics import INNER_LOOPS
    from wmrsim.robots import ROBOTS
    from wmrsim.scenario import bundled_scenarios, load_scenario
    from wmrsim.tasks import TASKS

    print("scenarios:")
    for name in bundled_scenarios():
        s = load_scenario(name)
        tags = f" [{', '.join(s.tags)}]" if s.tags else ""
        print(f"  {name:<28}{tags} {s.controller.type} on {s.robot}")
    print("controllers:")
    for name in CONTROLLERS.names():
        cls = CONTROLLERS.get(name)
        print(f"  {name:<28} {cls.description} ({cls.seed_reference})")
    print("inner loops:")
    for name in INNER_LOOPS.names():
        print(f"  {name:<28} {INNER_LOOPS.get(name).description}")
    print("robots:")
    for name in ROBOTS.names():
        print(f"  {name:<28} {ROBOTS.get(name).description}")
    print("tasks:")
    for name in TASKS.names():
        print(f"  {name:<28} {TASKS.get(name).description}")
    return EXIT_PASS


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors exit 2 too
        self.print_usage(sys.stderr)
        print(f"wmrsim: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="wmrsim", description="Kinematic controllers for wheeled robots against MuJoCo dynamics.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario (a YAML path or a bundled name) and score it")
    run.add_argument("scenario", help="scenario file, or the name of a bundled scenario (e.g. parking)")
    run.add_argument("--json", action="store_true", help="print the result JSON alone on stdout")
    run.add_argument("--output", metavar="DIR", help="write DIR/result.json and DIR/case_<i>.csv")
    run.add_argument("--set", metavar="KEY.PATH=VALUE", action="append", default=[],
                     help="override a scenario field; VALUE is parsed as YAML (repeatable)")
    run.add_argument("--force", action="store_true", help="run gains that break the controller's conditions")
    run.set_defaults(func=cmd_run)

    validate = sub.add_parser("validate", help="check scenario files without running them")
    validate.add_argument("files", nargs="+")
    validate.add_argument("--force", action="store_true", help="accept gains that break the conditions")
    validate.set_defaults(func=cmd_validate)

    lister = sub.add_parser("list", help="bundled scenarios, controllers, inner loops, robots, tasks")
    lister.set_defaults(func=cmd_list)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = args.func
    try:
        return handler(args)
    except (ScenarioError, UsageError) as exc:
        print(f"wmrsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
