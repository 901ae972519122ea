"""PNG plots of a scenario's recorded cases (matplotlib, the ``plots`` extra; imported lazily).

Four figures, all cases of one scenario on each (case i has the i-th colour everywhere; its legend
entry names it with its own verdict, ``wmrsim.verdicts``: the goalkeeper's SAVED or GOAL, never a
pass for a goal; a score on an aggregate over the cases goes into the XY plot's title, apart):

- ``xy.png``: the path of P against the task's shapes (goal arrow, reference, arc) from
  ``Task.overlays(0)``. Layers, bottom to top: the reference (wide, faint), the kinematic plant's
  path of each case (a wider, light band in the case's colour, so it shows as a halo where it lies
  under the MuJoCo path and as its own band where the two part), the MuJoCo path (thin, solid),
  and markers every ~9 % of the axes along each path, a different marker per case and staggered
  between cases, so that cases whose paths coincide can still be told apart;
- ``errors.png``: the task's error signals over time (``signals.error_signals``);
- ``velocities.png``: commanded (dashed) against measured (solid) v and omega: the inner loop;
- ``torques.png``: the actuator torques (wheels, steering) with their limits.

Figures are built with ``matplotlib.figure.Figure`` (no pyplot, no global state, any backend) and
saved at ``FIGSIZE`` x ``DPI`` = 800 x 600 pixels.
"""

from __future__ import annotations

import math

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wmrsim.kinematics import Pose
from wmrsim.overlays import Arc, Arrow, Polyline
from wmrsim.scenario import Plant, Scenario
from wmrsim.signals import error_signals
from wmrsim.tasks import TASKS
from wmrsim.trajectory import Trajectory

FIGSIZE = (8.0, 6.0)  # inches
DPI = 100
PLOT_FILES = ("xy.png", "errors.png", "velocities.png", "torques.png")


class PlotError(Exception):
    """Plots that cannot be made (matplotlib missing, nothing recorded). CLI exit 2."""


def _figure(rows: int = 1) -> tuple[Any, list[Any]]:
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise PlotError("plots need matplotlib: pip install 'wmrsim[plots]'") from None
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _color(i: int) -> Any:
    from matplotlib import colormaps

    return colormaps["tab10"](i % 10)


#: one marker per case (cycled), drawn along the path and in the legend
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
#: the kinematic plant's band: width [pt] and how far its colour is mixed towards white
KINEMATIC_WIDTH, KINEMATIC_LIGHTEN = 5.0, 0.55
PATH_WIDTH = 1.4


def _lighten(color: Any, amount: float) -> tuple[float, float, float, float]:
    """``color`` mixed with white: amount 0 keeps it, 1 gives white (opaque, so z-order decides)."""
    r, g, b = color[:3]
    return (r + (1 - r) * amount, g + (1 - g) * amount, b + (1 - b) * amount, 1.0)


def case_legend_labels(scenario: Scenario,
                       cases: Sequence[tuple[int, Pose, Trajectory | None, dict | None]]) -> dict[int, str]:
    """Each plotted case's legend label: ``case 6 wide-angle GOAL``, ``case 0 pass``, ``case 2 FAIL``.

    The word is the case's own verdict (``wmrsim.verdicts``): a case of a scenario scored only on an
    aggregate (the goalkeeper's save rate) shows its outcome (SAVED or GOAL), never ``pass``; with
    no per-case bound and no outcome it shows none.
    """
    from wmrsim import verdicts

    labels = verdicts.case_labels(scenario)
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    out = {}
    for i, _, _, case in cases:
        text = f"case {i}"
        if labels and i < len(labels[1]):
            text += f" {labels[1][i]}"
        if case is not None:
            verdict = verdicts.case_verdict(case, scenario.score, task.for_case(i).outcome(case.get("metrics", {})))
            if verdict != verdicts.NOT_SCORED:
                text += f" {verdict}"
        out[i] = text
    return out


def aggregate_title(scenario: Scenario, cases: Sequence[dict | None] | None) -> str:
    """The scored aggregates over all the scenario's cases, one per line (``scenario:
    reachable_save_rate = 0.9231 (12 of 13 cases), bound >= 0.8: PASS``); empty unless every case
    is there and the score bounds an aggregate."""
    from wmrsim import verdicts
    from wmrsim.metrics import combine

    if not cases or len(cases) != len(scenario.starts) or any(c is None for c in cases):
        return ""
    scored = [n for n in scenario.score if not verdicts.scored_per_case(n)]
    if not scored:
        return ""
    metrics = {n: combine(n, [c["metrics"].get(n) for c in cases]) for n in scored}
    result = {"metrics": metrics, "cases": list(cases)}
    return "\n".join(f"scenario: {a.text()}" for a in verdicts.aggregate_lines(result, scenario.score) if a.scored)


def _legend(ax: Any) -> None:
    """The legend outside the axes, on the right, so that it never hides data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)


def _save(fig: Any, path: Path) -> Path:
    from wmrsim.io import atomic_path

    with atomic_path(path) as temp:  # a reader never sees half a PNG
        fig.savefig(temp, dpi=DPI)
    return path


def plot_xy(scenario: Scenario, cases: Sequence[tuple[int, Pose, Trajectory, dict | None]], path: Path, *,
            aggregate: str = "") -> Path:
    """Paths of P (solid), kinematic plant (dashed), starts (circle + heading), ends, task shapes.

    ``aggregate``: lines for the title under its first, the scenario's aggregates (:func:`aggregate_title`),
    apart from the cases' legend.
    """
    fig, (ax,) = _figure()
    names = case_legend_labels(scenario, cases)
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    for shape in task.overlays(0.0):
        if isinstance(shape, Arrow):
            x, y, _ = shape.pose
            tx, ty = shape.tip()
            ax.annotate("", xy=(tx, ty), xytext=(x, y), arrowprops=dict(arrowstyle="-|>", lw=2.5, color=shape.rgba))
            ax.plot([x], [y], "o", ms=9, color=shape.rgba, label=shape.label, zorder=4)
        elif isinstance(shape, (Polyline, Arc)):
            xy = shape.xy()
            ax.plot(xy[:, 0], xy[:, 1], "-", lw=1.8 * KINEMATIC_WIDTH, color=shape.rgba, alpha=0.45,
                    solid_capstyle="butt", label=shape.label, zorder=1)
    step = 0.09  # marker spacing, a fraction of the axes diagonal
    for k, (i, start, traj, case) in enumerate(cases):
        color = _color(i)
        marker = MARKERS[i % len(MARKERS)]
        ax.plot(traj.x, traj.y, "-", lw=PATH_WIDTH, color=color, zorder=3)
        ax.plot(traj.x, traj.y, ls="none", marker=marker, ms=5, mfc=color, mec="white", mew=0.6, zorder=4,
                markevery=(step * (0.15 + 0.85 * k / max(len(cases), 1)), step))
        ax.plot([], [], "-", lw=PATH_WIDTH, color=color, marker=marker, ms=5, mec="white", mew=0.6,
                label=names[i])
        for shape in task.for_case(i).run_overlays(traj, None):  # e.g. the ball's path, dotted
            xy = shape.xy()
            ax.plot(xy[:, 0], xy[:, 1], ":", lw=1.4, color=color, zorder=2)
            ax.plot(xy[-1:, 0], xy[-1:, 1], "o", ms=4, color=color, zorder=2)
        if traj.kinematic is not None:
            ax.plot(traj.kinematic[:, 0], traj.kinematic[:, 1], "-", lw=KINEMATIC_WIDTH,
                    color=_lighten(color, KINEMATIC_LIGHTEN), solid_capstyle="round", zorder=2)
        ax.plot([start.x], [start.y], "o", ms=6, mfc="white", mec=color, mew=1.5, zorder=5)
        ax.annotate("", xy=(start.x + 0.2 * np.cos(start.theta), start.y + 0.2 * np.sin(start.theta)),
                    xytext=(start.x, start.y), arrowprops=dict(arrowstyle="->", lw=1.2, color=color))
        diverged = case is not None and case["status"] != "ok"
        ax.plot([traj.x[-1]], [traj.y[-1]], "X" if diverged else "s", ms=8 if diverged else 5,
                color="red" if diverged else color, zorder=5)
    if any(traj.kinematic is not None for _, _, traj, _ in cases):
        ax.plot([], [], "-", lw=KINEMATIC_WIDTH, color=_lighten((0.3, 0.3, 0.3), KINEMATIC_LIGHTEN),
                label="kinematic plant (light band)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.4)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    title = f"{scenario.name}: path of P ({len(cases)} case(s); o start, square end)"
    if aggregate:
        ax.set_title(f"{title}\n{aggregate}", fontsize="medium")
    else:
        ax.set_title(title)
    _legend(ax)
    return _save(fig, path)


def plot_errors(scenario: Scenario, cases: Sequence[tuple[int, Pose, Trajectory, dict | None]], path: Path) -> Path | None:
    """One panel per error signal of the task, all cases; None when the task has no error signal."""
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    signals = [error_signals(traj, task) for _, _, traj, _ in cases]
    if not signals or not signals[0]:
        return None
    fig, axes = _figure(len(signals[0]))
    names = case_legend_labels(scenario, cases)
    for (i, start, traj, case), case_signals in zip(cases, signals):
        for ax, signal in zip(axes, case_signals):
            ax.plot(traj.t, signal.values, lw=1.3, color=_color(i), label=names[i])
    for ax, signal in zip(axes, signals[0]):
        bound = scenario.score.get(signal.metric)
        for value in (bound.max, bound.min) if bound is not None else ():
            if value is not None:
                for sign in (1.0, -1.0) if np.any(signal.values < 0) else (1.0,):
                    ax.axhline(sign * value, color="black", ls="--", lw=1.0)
                ax.plot([], [], "k--", lw=1.0, label="score bound")
        # symlog: linear near zero, logarithmic beyond, so both the approach and the final mm show
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_ylabel(f"{signal.name} [{signal.unit}]")
        ax.grid(True, alpha=0.4)
    axes[0].set_title(f"{scenario.name}: errors over time (symlog)")
    labelled = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            labelled.setdefault(label, handle)
    fig.legend(list(labelled.values()), list(labelled), loc="outside right upper", fontsize="small", frameon=False)
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def plot_velocities(scenario: Scenario, cases: Sequence[tuple[int, Pose, Trajectory, dict | None]], path: Path) -> Path:
    """Left: v and omega, commanded (dashed) against measured (solid). Right: commanded - measured."""
    fig, _ = _figure()
    fig.clear()
    axes = fig.subplots(2, 2, sharex=True)
    (ax_v, ax_ev), (ax_w, ax_ew) = axes
    names = case_legend_labels(scenario, cases)
    for i, start, traj, case in cases:
        color = _color(i)
        ax_v.plot(traj.t, traj.v_cmd, "--", lw=1.0, color=color)
        ax_v.plot(traj.t, traj.v, "-", lw=1.3, color=color, label=names[i])
        ax_w.plot(traj.t, traj.omega_cmd, "--", lw=1.0, color=color)
        ax_w.plot(traj.t, traj.omega, "-", lw=1.3, color=color)
        ax_ev.plot(traj.t, traj.v_cmd - traj.v, "-", lw=1.0, color=color)
        ax_ew.plot(traj.t, traj.omega_cmd - traj.omega, "-", lw=1.0, color=color)
    ax_v.plot([], [], "k--", lw=1.0, label="commanded")
    ax_v.plot([], [], "k-", lw=1.3, label="measured")
    ax_v.set_ylabel("v [m/s]")
    ax_w.set_ylabel("omega [rad/s]")
    ax_ev.set_ylabel("v_cmd - v [m/s]")
    ax_ew.set_ylabel("omega_cmd - omega [rad/s]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.4)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    ax_v.set_title("commanded (dashed), measured (solid)", fontsize="medium")
    ax_ev.set_title("commanded - measured", fontsize="medium")
    fig.suptitle(f"{scenario.name}: velocity tracking of the {scenario.inner_loop.type} inner loop")
    fig.legend(*ax_v.get_legend_handles_labels(), loc="outside right upper", fontsize="small", frameon=False)
    return _save(fig, path)


def plot_torques(scenario: Scenario, cases: Sequence[tuple[int, Pose, Trajectory, dict | None]], path: Path) -> Path:
    """One panel per actuator input (a torque [N m]: wheel, drive or steering), all cases, the limits dashed."""
    names = cases[0][2].input_names
    limits = cases[0][2].input_limits
    fig, axes = _figure(len(names))
    labels = case_legend_labels(scenario, cases)
    for i, start, traj, case in cases:
        for j, ax in enumerate(axes):
            ax.plot(traj.t, traj.inputs[:, j], lw=0.8, color=_color(i), label=labels[i])
    for j, (ax, name) in enumerate(zip(axes, names)):
        low, high = limits[j]
        ax.axhline(high, color="black", ls="--", lw=1.0, label="limit" if j == 0 else None)
        ax.axhline(low, color="black", ls="--", lw=1.0)
        ax.set_ylim(1.15 * low, 1.15 * high)
        ax.set_ylabel(f"{name} [N m]")
        ax.grid(True, alpha=0.4)
    title = f"{scenario.name}: actuator inputs and their limits"
    if scenario.plant is Plant.kinematic:
        title += " (kinematic plant: no torques)"
    axes[0].set_title(title)
    _legend(axes[0])
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


#: from this many cases of a task with run overlays (the goalkeeper's ball), the XY plot is small multiples
MULTIPLES_FROM = 5
#: [m] how far past the goal and the robot's paths the small multiples show the ball's path
BALL_VIEW = 2.5


def _shape_xy(shape: Any) -> np.ndarray:
    if isinstance(shape, Arrow):
        return np.array([shape.pose[:2], shape.tip()])
    return shape.xy()


def plot_xy_multiples(scenario: Scenario, cases: Sequence[tuple[int, Pose, Trajectory, dict | None]], path: Path, *,
                      aggregate: str = "") -> Path:
    """One small panel per case, on shared axes around the task's shapes (the goal mouth, the arc)
    and the robot's paths: the robot's path (solid), the ball's (dotted, cut where it leaves the
    view), start and end, and the case's verdict in the panel's title (a GOAL in red)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    task = TASKS.get(scenario.task.type)(scenario.task.params)
    names = case_legend_labels(scenario, cases)
    columns = int(math.ceil(math.sqrt(len(cases))))
    rows = int(math.ceil(len(cases) / columns))
    fig = Figure(figsize=(2.6 * columns + 1.2, 2.4 * rows + 0.9), dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, columns, sharex=True, sharey=True, squeeze=False).ravel()
    fixed = [_shape_xy(shape) for shape in task.overlays(0.0)]
    near = np.vstack(fixed + [np.column_stack([traj.x, traj.y]) for _, _, traj, _ in cases])
    (x0, y0), (x1, y1) = near.min(axis=0) - 0.3, near.max(axis=0) + 0.3
    view = (x0 - BALL_VIEW if x0 < -BALL_VIEW else x0, x1 + BALL_VIEW, y0 - 0.5 * BALL_VIEW, y1 + 0.5 * BALL_VIEW)
    for ax, (i, start, traj, case) in zip(axes, cases):
        for shape in task.overlays(0.0):
            xy = _shape_xy(shape)
            ax.plot(xy[:, 0], xy[:, 1], "-", lw=4, color=shape.rgba, alpha=0.5, solid_capstyle="butt", zorder=1)
        for shape in task.for_case(i).run_overlays(traj, None):
            xy = shape.xy()
            ax.plot(xy[:, 0], xy[:, 1], ":", lw=1.6, color="black", zorder=2)
            ax.plot(xy[-1:, 0], xy[-1:, 1], "o", ms=4, color="black", zorder=2)
        ax.plot(traj.x, traj.y, "-", lw=PATH_WIDTH + 0.4, color=_color(0), zorder=3)
        ax.plot([start.x], [start.y], "o", ms=5, mfc="white", mec=_color(0), mew=1.4, zorder=4)
        ax.plot([traj.x[-1]], [traj.y[-1]], "s", ms=4, color=_color(0), zorder=4)
        label = names[i]
        ax.set_title(label, fontsize="small", color="tab:red" if "GOAL" in label else "black")
        ax.set_xlim(view[0], view[1])
        ax.set_ylim(view[2], view[3])
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(cases):]:
        ax.set_visible(False)
    handles = [Line2D([], [], color=_color(0), lw=PATH_WIDTH + 0.4, marker="o", mfc="white", label="robot (P): o start, square end"),
               Line2D([], [], color="black", ls=":", lw=1.6, marker="o", ms=4, label="ball (cut at the view's edge)")]
    handles += [Line2D([], [], color=shape.rgba, lw=4, alpha=0.5, label=shape.label) for shape in task.overlays(0.0)
                if getattr(shape, "label", None)]
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 4), fontsize="small", frameon=False)
    title = f"{scenario.name}: one panel per case (x, y [m])"
    fig.suptitle(f"{title}\n{aggregate}" if aggregate else title, fontsize="medium")
    return _save(fig, path)


def write_plots(
    scenario: Scenario,
    trajectories: Sequence[Trajectory | None],
    directory: str | Path,
    *,
    cases: Sequence[dict[str, Any]] | None = None,
) -> list[Path]:
    """Write the plots of ``PLOT_FILES`` into ``directory``; returns the paths written.

    ``trajectories[i]`` is case i (None: not recorded, left out); ``cases`` are the result JSON's
    case entries, for the legend's verdicts (:func:`case_legend_labels`) and, when all are there,
    the scored aggregates in the XY plot's title (:func:`aggregate_title`).
    """
    directory = Path(directory)
    recorded = [
        (i, scenario.starts[i], traj, cases[i] if cases is not None else None)
        for i, traj in enumerate(trajectories) if traj is not None and len(traj) > 0
    ]
    if not recorded:
        raise PlotError("nothing to plot: no case has a recorded trajectory")
    directory.mkdir(parents=True, exist_ok=True)
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    multiples = len(recorded) >= MULTIPLES_FROM and any(
        task.for_case(i).run_overlays(traj, None) for i, _, traj, _ in recorded)
    plot = plot_xy_multiples if multiples else plot_xy
    written = [plot(scenario, recorded, directory / "xy.png", aggregate=aggregate_title(scenario, cases))]
    errors = plot_errors(scenario, recorded, directory / "errors.png")
    if errors is not None:
        written.append(errors)
    written.append(plot_velocities(scenario, recorded, directory / "velocities.png"))
    written.append(plot_torques(scenario, recorded, directory / "torques.png"))
    return written
