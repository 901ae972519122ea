"""The ``wmrsim`` command's video, plot and report parts (``run --video/--plots/--report``,
``render``, ``plot``, ``report``). Thin like ``cli.py``: parse, call render.py / plots.py /
report.py (imported only when asked for), print. Errors are :class:`MediaError` (exit 2).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


class MediaError(Exception):
    """A video, plot or report request that cannot be done (exit 2, message on stderr)."""


# ----- options ---------------------------------------------------------------------------------
def _size(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels (e.g. 640x480), got {text!r}")
    return int(width), int(height)


def _xy(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres (e.g. 0.5,-1), got {text!r}") from None
    return x, y


def add_video_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("video (MP4 needs pip install 'wmrsim[video]')")
    group.add_argument("--case", type=int, default=0, help="which case to render (default 0)")
    group.add_argument("--camera", default="top_down", choices=["top_down", "top-down", "tracking", "free", "arena"],
                       help="straight down on the region the robot covers, the robot's tracking camera, a free "
                            "orbit camera, or the arena's fixed camera (the whole floor)")
    group.add_argument("--size", type=_size, default=(640, 480), metavar="WxH", help="resolution (default 640x480)")
    group.add_argument("--fps", type=float, default=30.0, help="frames per second, resampled from the run (default 30)")
    group.add_argument("--azimuth", type=float, default=90.0, help="free camera azimuth [deg] (default 90)")
    group.add_argument("--elevation", type=float, default=-50.0, help="free camera elevation [deg] (default -50)")
    group.add_argument("--distance", type=float, help="free camera distance [m] (default: fit the path)")
    group.add_argument("--lookat", type=_xy, metavar="X,Y", help="free camera target [m] (default: path centre)")
    group.add_argument("--no-trail", action="store_true", help="do not draw the robot's trail")
    group.add_argument("--no-text", action="store_true", help="do not draw the time and metric text")
    group.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    group.add_argument("--fast", action="store_true",
                       help="no multisampling either: about 1.3x quicker than the default on a CPU, jagged edges")
    group.add_argument("--full-quality", action="store_true",
                       help="MuJoCo's own quality (4096 shadow map, the floor's reflection): about 2x slower on a CPU")


def add_run_options(run: argparse.ArgumentParser) -> None:
    """``run --video PATH``, ``--plots DIR``, ``--report`` and the video options."""
    run.add_argument("--video", metavar="PATH", help="render one case to PATH (.mp4 or .gif) after the run")
    run.add_argument("--plots", metavar="DIR", help="write the PNG plots into DIR (pip install 'wmrsim[plots]')")
    run.add_argument("--report", action="store_true",
                     help="write DIR/report.html (needs --output DIR; the plots go to DIR unless --plots)")
    add_video_options(run)


def add_commands(sub: Any) -> None:
    """The ``render``, ``plot`` and ``report`` subcommands."""
    render = sub.add_parser("render", help="render a video of one case of a run written by run --output DIR")
    render.add_argument("result_dir", metavar="RESULT_DIR")
    render.add_argument("--video", metavar="PATH", help="output .mp4 or .gif (default RESULT_DIR/case_<i>.mp4)")
    add_video_options(render)
    render.set_defaults(func=cmd_render)

    plot = sub.add_parser("plot", help="write the PNG plots of a run written by run --output DIR")
    plot.add_argument("result_dir", metavar="RESULT_DIR")
    plot.add_argument("--plots", metavar="DIR", help="where to write them (default RESULT_DIR)")
    plot.set_defaults(func=cmd_plot)

    report = sub.add_parser("report", help="write an HTML report of runs written by run --output DIR")
    report.add_argument("result_dirs", metavar="RESULT_DIR", nargs="+")
    report.add_argument("--html", metavar="FILE", help="the page to write (default: the first RESULT_DIR/report.html)")
    report.set_defaults(func=cmd_report)


def _video_options(args: argparse.Namespace) -> Any:
    from wmrsim.render import RenderError, VideoOptions

    try:
        return VideoOptions(
            camera=args.camera.replace("-", "_"), width=args.size[0], height=args.size[1], fps=args.fps,
            azimuth=args.azimuth, elevation=args.elevation, distance=args.distance, lookat=args.lookat,
            trail=not args.no_trail, text=not args.no_text, progress=False if args.no_progress else None,
            fast=args.fast, full=args.full_quality)
    except RenderError as exc:
        raise MediaError(str(exc)) from None


def _video_argv(args: argparse.Namespace, directory: Path, video: Path) -> list[str]:
    """``wmrsim render`` arguments that redo this render from ``directory`` (for a GL fallback)."""
    argv = ["render", str(directory), "--video", str(video), "--case", str(args.case), "--camera", args.camera,
            "--size", f"{args.size[0]}x{args.size[1]}", "--fps", repr(args.fps),
            "--azimuth", repr(args.azimuth), "--elevation", repr(args.elevation)]
    if args.distance is not None:
        argv += ["--distance", repr(args.distance)]
    if args.lookat is not None:
        argv += ["--lookat", f"{args.lookat[0]!r},{args.lookat[1]!r}"]
    argv += [flag for flag, on in (("--no-trail", args.no_trail), ("--no-text", args.no_text),
                                   ("--no-progress", args.no_progress), ("--fast", args.fast),
                                   ("--full-quality", args.full_quality)) if on]
    return argv


def _check_case(args: argparse.Namespace, n_cases: int) -> None:
    if not 0 <= args.case < n_cases:
        raise MediaError(f"--case {args.case}: the scenario has {n_cases} case(s), 0 to {n_cases - 1}")


def _check_video_path(path: Path) -> None:
    from wmrsim.render import VIDEO_SUFFIXES

    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise MediaError(f"--video {str(path)!r}: expected a file name ending in {' or '.join(VIDEO_SUFFIXES)}")


# ----- doing it ----------------------------------------------------------------------------------
def _render(args: argparse.Namespace, scenario: Any, traj: Any, result: dict, video: Path,
            replay_dir: Callable[[], Path]) -> None:
    """Render case ``args.case`` of ``result`` (the result JSON) to ``video``; on a GL failure, redo it
    from ``replay_dir()`` elsewhere."""
    from wmrsim import render

    options = _video_options(args)
    if traj is None:
        raise MediaError(f"case {args.case} has no recorded trajectory")
    try:
        info = render.render_or_fallback(
            lambda: render.render_case(scenario, traj, video, start=scenario.starts[args.case], options=options,
                                       case=args.case,
                                       title=f"{scenario.name}  case {args.case}",
                                       caption=render.case_caption(scenario, result["cases"][args.case],
                                                                   index=args.case, result=result)),
            lambda: _video_argv(args, replay_dir(), video))
    except render.RenderError as exc:
        raise MediaError(str(exc)) from None
    if info is not None:
        print(f"wrote {video} ({info.frames} frames, {info.width}x{info.height} at {info.fps:g} fps, "
              f"{info.seconds:.1f} s)", file=sys.stderr)


def _plots(scenario: Any, trajectories: list, cases: list, directory: Path) -> list[Path]:
    from wmrsim.plots import PlotError, write_plots

    try:
        written = write_plots(scenario, trajectories, directory, cases=cases)
    except PlotError as exc:
        raise MediaError(str(exc)) from None
    print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    return written


def _check_writable(option: str, path: Path, *, folder: bool) -> None:
    """Refuse, before anything runs, a path that cannot be written: a folder where a file goes, a
    file where a folder goes, a parent that is a file, or a folder the system will not make or let
    a file be written in (``wmrsim.io.output_problem``)."""
    from wmrsim.io import output_problem

    problem = output_problem(path, folder=folder)
    if problem is not None:
        raise MediaError(f"{option} {path}: {problem}")


def check_run_options(args: argparse.Namespace, scenario: Any) -> bool:
    """Refuse bad video/plot/report options before the run; True if any was asked for."""
    if args.report and not args.output:
        raise MediaError("--report writes DIR/report.html: give --output DIR too")
    if args.plots:
        _check_writable("--plots", Path(args.plots), folder=True)
    if args.video:
        _check_writable("--video", Path(args.video), folder=False)
        _check_video_path(Path(args.video))
        _check_case(args, len(scenario.starts))
        _video_options(args)
    return bool(args.video or args.plots or args.report)


def after_run(args: argparse.Namespace, scenario: Any, result: Any) -> None:
    """``run --video``, ``--plots``, ``--report``, once the run is over (and ``--output`` written)."""
    data = result.to_dict()
    if args.video:
        scratch: list[str] = []

        def replay_dir() -> Path:
            if args.output:
                return Path(args.output)
            from wmrsim.recorded import write_run

            scratch.append(tempfile.mkdtemp(prefix="wmrsim-replay-"))
            write_run(scenario, result, Path(scratch[-1]))
            return Path(scratch[-1])

        try:
            _render(args, scenario, result.cases[args.case].trajectory, data, Path(args.video), replay_dir)
        finally:
            for path in scratch:
                shutil.rmtree(path, ignore_errors=True)
    plots_dir = args.plots or (args.output if args.report else None)
    if plots_dir:
        _plots(scenario, [c.trajectory for c in result.cases], data["cases"], Path(plots_dir))
    if args.report:
        from wmrsim.plots import PLOT_FILES
        from wmrsim.report import entry_from_dir, write_report

        entry = entry_from_dir(args.output)
        entry.plots = [Path(plots_dir) / name for name in PLOT_FILES if (Path(plots_dir) / name).is_file()]
        if args.video:
            entry.videos = {args.case: Path(args.video)}
        print(f"wrote {write_report([entry], Path(args.output), title=f'wmrsim: {scenario.name}')}", file=sys.stderr)


def cmd_render(args: argparse.Namespace) -> int:
    from wmrsim.recorded import case_file, read_run

    run = read_run(args.result_dir)
    _check_case(args, len(run.result["cases"]))
    video = Path(args.video) if args.video else Path(args.result_dir) / case_file(args.case, ".mp4")
    _check_writable("--video", video, folder=False)
    _check_video_path(video)
    _render(args, run.scenario, run.trajectories[args.case], run.result, video, lambda: Path(args.result_dir))
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from wmrsim.recorded import read_run

    run = read_run(args.result_dir)
    if args.plots:
        _check_writable("--plots", Path(args.plots), folder=True)
    _plots(run.scenario, run.trajectories, run.result["cases"], Path(args.plots or args.result_dir))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from wmrsim.report import REPORT_FILE, entry_from_dir, write_report

    entries = [entry_from_dir(d) for d in args.result_dirs]
    page = Path(args.html) if args.html else Path(args.result_dirs[0]) / REPORT_FILE
    _check_writable("--html", page, folder=False)
    title = f"wmrsim: {entries[0].result['scenario']}" if len(entries) == 1 else "wmrsim report"
    print(f"wrote {write_report(entries, page.parent, title=title, filename=page.name)}")
    return 0
