"""Metrics over a recorded trajectory (names are a contract, DESIGN.md "Metrics").

Each metric is a function of (Trajectory, Task) registered with its unit and its direction:
``lower`` or ``higher`` is better, or ``none`` (a value that is neither better nor worse when it
changes, e.g. ``path_length``: the benchmark flags a change on either side). A task lists the
metrics it reports; ``score`` thresholds decide pass/fail.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from wmrsim.kinematics import Pose
from wmrsim.registry import Registry
from wmrsim.tasks import Task
from wmrsim.trajectory import (ABS_POWER, AFTER, LATERAL, LATERAL_AFTER, PEAK_INPUT, SATURATED_STEPS,
                               SQUARED_INPUTS, STEP, STEPS, Trajectory)

MetricFn = Callable[[Trajectory, Task], "float | None"]
#: which way a metric improves; ``none``: neither (compared on both sides)
Direction = Literal["lower", "higher", "none"]


@dataclass(frozen=True)
class Metric:
    """A named metric: ``fn`` returns a float, or None when it has no value (never settled)."""

    name: str
    unit: str
    direction: Direction
    fn: MetricFn
    description: str
    #: how the scenario combines the cases' values: None = the worst case (the default), or a
    #: function of the list of case values (``mean_present``); a metric with its own aggregate is
    #: scored on the scenario's aggregate, not per case
    aggregate: "Callable[[list[float | None]], float | None] | None" = None

    @property
    def lower_is_better(self) -> bool:
        """False only for direction ``higher``. ``none`` has no better side (the benchmark reads
        ``direction``), but code that must rank values ranks it as lower."""
        return self.direction != "higher"


METRICS: Registry[Metric] = Registry("metric")


def metric(
    name: str, unit: str, *, direction: Direction = "lower",
    aggregate: "Callable[[list[float | None]], float | None] | None" = None,
) -> Callable[[MetricFn], MetricFn]:
    if direction not in ("lower", "higher", "none"):
        raise ValueError(f"metric {name!r}: direction must be lower, higher or none, got {direction!r}")

    def decorator(fn: MetricFn) -> MetricFn:
        doc = (fn.__doc__ or "").strip().splitlines()[0]
        METRICS.register(name)(Metric(name, unit, direction, fn, doc, aggregate))
        return fn

    return decorator


def _after_transient(traj: Trajectory, task: Task) -> np.ndarray:
    mask = traj.t >= traj.t[0] + task.params.transient
    return mask if mask.any() else np.ones_like(mask)


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else 0.0


def entered_for_good(t: np.ndarray, inside: np.ndarray) -> float | None:
    """The first time t [s] from which ``inside`` holds at every later sample (the band is entered
    for good); None when the last sample is outside."""
    if not len(inside) or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[outside[-1] + 1] if len(outside) else t[0])


def position_errors(traj: Trajectory, task: Task) -> np.ndarray:
    """Distance [m] from P to where the task wants it: the goal, or the reference at the same time."""
    return task.position_errors(traj)


def heading_errors(traj: Trajectory, task: Task) -> np.ndarray:
    goal = task.goal
    return np.abs(np.remainder(goal.theta - traj.theta + np.pi, 2.0 * np.pi) - np.pi)


@metric("final_position_error", "m")
def final_position_error(traj: Trajectory, task: Task) -> float:
    """Distance from P to the goal at the end of the run (tracking: to the reference position p_r(t_end))."""
    return float(position_errors(traj, task)[-1])


@metric("final_heading_error", "rad")
def final_heading_error(traj: Trajectory, task: Task) -> float:
    """|wrap(theta_goal - theta)| at the end of the run."""
    return float(heading_errors(traj, task)[-1])


@metric("settling_time", "s")
def settling_time(traj: Trajectory, task: Task) -> float | None:
    """First time after which position and heading errors stay inside the task's settling bands.

    None (JSON null, counted as worst) when the last sample is still outside them.
    """
    inside = (position_errors(traj, task) <= task.params.settle_position_tol) & (
        heading_errors(traj, task) <= task.params.settle_heading_tol
    )
    return entered_for_good(traj.t, inside)


@metric("rms_cross_track_error", "m")
def rms_cross_track_error(traj: Trajectory, task: Task) -> float:
    """RMS of the signed distance from the task's path, after the transient (path/tracking tasks)."""
    mask = _after_transient(traj, task)
    return _rms(task.cross_track_errors(traj)[mask])


@metric("max_cross_track_error", "m")
def max_cross_track_error(traj: Trajectory, task: Task) -> float:
    """Largest |distance from the task's path| after the transient (path/tracking tasks)."""
    mask = _after_transient(traj, task)
    return float(np.max(np.abs(task.cross_track_errors(traj)[mask])))


@metric("time_to_track", "s")
def time_to_track(traj: Trajectory, task: Task) -> float | None:
    """First time after which |cross-track error| stays within the task's track_tolerance (2 cm default).

    Path and tracking tasks. None (JSON null, counted as worst) when the last sample is outside the band.
    """
    return entered_for_good(traj.t, np.abs(task.cross_track_errors(traj)) <= task.params.track_tolerance)


@metric("rms_position_error", "m")
def rms_position_error(traj: Trajectory, task: Task) -> float:
    """RMS of |p - p_r(t)| after the transient: distance from the reference at the same time (tracking)."""
    return _rms(position_errors(traj, task)[_after_transient(traj, task)])


@metric("max_position_error", "m")
def max_position_error(traj: Trajectory, task: Task) -> float:
    """Largest |p - p_r(t)| after the transient (tracking tasks)."""
    return float(np.max(position_errors(traj, task)[_after_transient(traj, task)]))


@metric("rms_along_track_error", "m")
def rms_along_track_error(traj: Trajectory, task: Task) -> float:
    """RMS of e1, the reference's lead along the robot's heading (Kanayama et al. 1990), after the transient."""
    return _rms(task.reference_errors(traj)[0][_after_transient(traj, task)])


@metric("rms_heading_error", "rad")
def rms_heading_error(traj: Trajectory, task: Task) -> float:
    """RMS of e3 = wrap(theta_r - theta) against the reference at the same time, after the transient."""
    return _rms(task.reference_errors(traj)[2][_after_transient(traj, task)])


@metric("mean_path_speed", "m/s", direction="higher")
def mean_path_speed(traj: Trajectory, task: Task) -> float:
    """Mean speed along the path after the transient: arc length gained / time (path and wall tasks).

    The arc length is that of the path point closest to P (unwrapped on a circle), so driving on
    the path at v_L gives v_L, standing still 0 and driving backwards a negative value.
    """
    mask = _after_transient(traj, task)
    s, t = task.path_arc_lengths(traj)[mask], traj.t[mask]
    return float((s[-1] - s[0]) / (t[-1] - t[0])) if len(t) > 1 and t[-1] > t[0] else 0.0


def _path_length(task: Task) -> float:
    length = getattr(getattr(task, "path", None), "length", None)
    if length is None:
        raise ValueError(f"task {type(task).__name__} has no path with a length")
    return float(length)


@metric("path_progress", "m", direction="higher")
def path_progress(traj: Trajectory, task: Task) -> float:
    """Arc length gained along the path over the whole run, from the tracked closest point of P
    (laps included on a loop; on an open path, none beyond its ends): a robot that stands still
    scores 0, one that drives backwards a negative value."""
    s = task.path_arc_lengths(traj)
    return float(s[-1] - s[0]) if len(s) else 0.0


@metric("path_completion", "-", direction="higher")
def path_completion(traj: Trajectory, task: Task) -> float | None:
    """path_progress over the path's length: laps on a loop (1.0 = one lap), the fraction covered of an
    open path. None on an unbounded line (it has no length: score path_progress)."""
    length = _path_length(task)
    return path_progress(traj, task) / length if math.isfinite(length) else None


@metric("lap_time", "s")
def lap_time(traj: Trajectory, task: Task) -> float | None:
    """First time [s] at which path_progress reaches the path's length: one lap of a loop, the whole of
    an open path. None when it never does (always on an unbounded line)."""
    length = _path_length(task)
    s = task.path_arc_lengths(traj)
    if not math.isfinite(length) or not len(s):
        return None
    done = np.flatnonzero(s - s[0] >= length * (1.0 - 1e-12))
    return float(traj.t[done[0]] - traj.t[0]) if len(done) else None


@metric("rms_v_tracking_error", "m/s")
def rms_v_tracking_error(traj: Trajectory, task: Task) -> float:
    """RMS of v_cmd - v after the task's transient: how well the inner loop tracks speed."""
    mask = _after_transient(traj, task)
    return _rms(traj.v_cmd[mask] - traj.v[mask])


@metric("rms_omega_tracking_error", "rad/s")
def rms_omega_tracking_error(traj: Trajectory, task: Task) -> float:
    """RMS of omega_cmd - omega after the task's transient."""
    mask = _after_transient(traj, task)
    return _rms(traj.omega_cmd[mask] - traj.omega[mask])


@metric("kinematic_deviation", "m")
def kinematic_deviation(traj: Trajectory, task: Task) -> float:
    """Largest distance, at equal times, between this path and the same case on the kinematic plant.

    0 on the kinematic plant itself.
    """
    if traj.kinematic is None:
        return 0.0
    n = min(len(traj), len(traj.kinematic))
    return float(np.max(np.hypot(traj.x[:n] - traj.kinematic[:n, 0], traj.y[:n] - traj.kinematic[:n, 1])))


@metric("max_lateral_slip", "m/s")
def max_lateral_slip(traj: Trajectory, task: Task) -> float:
    """Largest |sideways velocity of P| after the transient: violation of the rolling constraint."""
    if traj.totals is not None:  # a decimated recording: counted at every physics step
        return float(traj.totals[LATERAL_AFTER] if traj.totals[AFTER] else traj.totals[LATERAL])
    mask = _after_transient(traj, task)
    return float(np.max(np.abs(traj.lateral_velocity[mask])))


@metric("effort", "N^2 m^2 s")
def effort(traj: Trajectory, task: Task) -> float:
    """Integral of the sum of squared actuator inputs, sum(tau^2) dt."""
    if traj.totals is not None:
        return float(traj.totals[SQUARED_INPUTS] * traj.totals[STEP])
    return float(np.sum(np.square(traj.inputs)) * traj.dt)


@metric("peak_torque", "N m")
def peak_torque(traj: Trajectory, task: Task) -> float:
    """Largest |actuator input| over the run."""
    if traj.totals is not None:
        return float(traj.totals[PEAK_INPUT])
    return float(np.max(np.abs(traj.inputs))) if traj.inputs.size else 0.0


@metric("energy", "J")
def energy(traj: Trajectory, task: Task) -> float:
    """Integral of sum |tau * joint rate| dt: mechanical work the motors deliver or absorb."""
    if traj.totals is not None:
        return float(traj.totals[ABS_POWER] * traj.totals[STEP])
    return float(np.sum(np.abs(traj.inputs * traj.joint_rates)) * traj.dt)


@metric("path_length", "m", direction="none")
def path_length(traj: Trajectory, task: Task) -> float:
    """Length of the path of P (neither better nor worse: a change is flagged on either side)."""
    return float(np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y))))


@metric("saturation_fraction", "-")
def saturation_fraction(traj: Trajectory, task: Task) -> float:
    """Fraction of physics steps at which any actuator input was clipped to its limit."""
    if traj.totals is not None:
        return float(traj.totals[SATURATED_STEPS] / traj.totals[STEPS]) if traj.totals[STEPS] else 0.0
    return float(np.mean(traj.saturated)) if len(traj) else 0.0


@metric("min_clearance", "m", direction="higher")
def min_clearance(traj: Trajectory, task: Task) -> float:
    """Smallest distance between the robot's footprint and the task's obstacles (negative: contact)."""
    return float(np.min(task.clearances(traj)))


# ----- state estimation (sensing: wmrsim.sensing) ----------------------------------------------
#: trajectory columns of the controller's pose estimate (recorded when ``sensing`` is on)
ESTIMATE_COLUMNS = ("est_x", "est_y", "est_theta")


def estimated(traj: Trajectory) -> Trajectory:
    """The trajectory as the controller believed it: x, y, theta replaced by the pose estimate.

    The trajectory itself when it records no estimate (the controller saw the true pose).
    """
    if "est_x" not in traj.extra:
        return traj
    return dataclasses.replace(traj, x=traj.extra["est_x"], y=traj.extra["est_y"], theta=traj.extra["est_theta"])


def estimation_errors(traj: Trajectory) -> np.ndarray:
    """|p_hat - p| [m] at every sample: distance between the pose estimate and the true position."""
    if "est_x" not in traj.extra:
        return np.zeros(len(traj))
    return np.hypot(traj.extra["est_x"] - traj.x, traj.extra["est_y"] - traj.y)


@metric("rms_estimation_error", "m")
def rms_estimation_error(traj: Trajectory, task: Task) -> float:
    """RMS over the run of |p_hat - p|, the distance between the pose estimate and the true position."""
    return _rms(estimation_errors(traj))


@metric("final_estimation_error", "m")
def final_estimation_error(traj: Trajectory, task: Task) -> float:
    """|p_hat - p| at the end of the run: how far the estimate has drifted (odometry drift, slip)."""
    return float(estimation_errors(traj)[-1])


@metric("final_heading_estimation_error", "rad")
def final_heading_estimation_error(traj: Trajectory, task: Task) -> float:
    """|wrap(theta_hat - theta)| at the end of the run."""
    if "est_theta" not in traj.extra:
        return 0.0
    return float(abs(np.remainder(traj.extra["est_theta"][-1] - traj.theta[-1] + np.pi, 2.0 * np.pi) - np.pi))


@metric("estimated_final_position_error", "m")
def estimated_final_position_error(traj: Trajectory, task: Task) -> float:
    """final_position_error as the controller sees it: from the pose estimate instead of the true pose.

    Beside final_position_error it separates the two failures: a controller that fails its job
    (both large) from an estimate that fails it (this one small, the true one large).
    """
    return float(position_errors(estimated(traj), task)[-1])


def estimation_metrics(task_metrics: tuple[str, ...]) -> tuple[str, ...]:
    """The estimation metrics a run with ``sensing`` adds to a task's metrics."""
    names = ("rms_estimation_error", "final_estimation_error", "final_heading_estimation_error")
    if "final_position_error" in task_metrics:
        names = (*names, "estimated_final_position_error")
    return names


def compute(names: tuple[str, ...], traj: Trajectory, task: Task) -> dict[str, float | None]:
    """The named metrics for one trajectory."""
    return {name: METRICS.get(name).fn(traj, task) for name in names}


def combine(name: str, values: list[float | None]) -> float | None:
    """One metric over a scenario's cases: its own aggregate if it has one, else the worst case."""
    m = METRICS.get(name)
    return m.aggregate(values) if m.aggregate is not None else worst(name, values)


def scored_per_case(name: str) -> bool:
    """Whether a score bound on this metric applies to each case (True) or to the aggregate."""
    return METRICS.get(name).aggregate is None


def mean_present(values: list[float | None]) -> float | None:
    """Mean of the values that are not None (a rate over the cases it applies to); None if none."""
    present = [v for v in values if v is not None]
    return float(np.mean(present)) if present else None


def worst(name: str, values: list[float | None]) -> float | None:
    """The worst of one metric over cases (None = never reached, the worst of all).

    The largest value for direction ``lower``, the smallest for ``higher``; for ``none`` the largest.
    """
    if any(v is None or (isinstance(v, float) and math.isnan(v)) for v in values):
        return None
    return min(values) if METRICS.get(name).direction == "higher" else max(values)


# ----- goalkeeper (tasks/goalkeeper.py; Indiveri 2002) ------------------------------------------------


def _radial_errors(traj: Trajectory, task: Task) -> np.ndarray:
    return task.ranges(traj) - task.params.arc_radius


def _alpha_errors(traj: Trajectory, task: Task) -> np.ndarray:
    return np.remainder(np.pi / 2.0 - task.alphas(traj) + np.pi, 2.0 * np.pi) - np.pi


@metric("radial_error_rms", "m")
def radial_error_rms(traj: Trajectory, task: Task) -> float:
    """RMS of r - d (distance from the goal centre minus the arc radius) after the transient."""
    return _rms(_radial_errors(traj, task)[_after_transient(traj, task)])


@metric("final_radial_error", "m")
def final_radial_error(traj: Trajectory, task: Task) -> float:
    """|r - d| [m] at the end of the run."""
    return float(abs(_radial_errors(traj, task)[-1]))


@metric("alpha_error_rms", "rad")
def alpha_error_rms(traj: Trajectory, task: Task) -> float:
    """RMS of wrap(pi/2 - alpha) after the transient (alpha = pi/2: heading along the arc)."""
    return _rms(_alpha_errors(traj, task)[_after_transient(traj, task)])


@metric("time_to_arc", "s")
def time_to_arc(traj: Trajectory, task: Task) -> float | None:
    """First time after which |r - d| stays within the task's arc_tolerance; None if it ends outside."""
    inside = np.abs(_radial_errors(traj, task)) <= task.params.arc_tolerance
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(traj.t[outside[-1] + 1] if len(outside) else traj.t[0])


@metric("saved", "-", direction="higher")
def saved(traj: Trajectory, task: Task) -> float:
    """1 if the whole ball never crossed the goal line between the posts and under the bar, else 0."""
    return 1.0 if task.saved(traj) else 0.0


@metric("save_rate", "-", direction="higher", aggregate=mean_present)
def save_rate(traj: Trajectory, task: Task) -> float:
    """Fraction of the scenario's shots saved (per case: 1 or 0; the scenario: the mean)."""
    return 1.0 if task.saved(traj) else 0.0


@metric("reachable", "-", direction="none", aggregate=mean_present)
def reachable(traj: Trajectory, task: Task) -> float:
    """1 if a perfect keeper within v_max, a_max could block the shot (geometry; the scenario: the fraction)."""
    limits = task.limits
    if limits is None:
        raise ValueError("reachable needs the scenario's command limits on the task (runner.make_task sets them)")
    start = Pose(float(traj.x[0]), float(traj.y[0]), float(traj.theta[0]))
    return 1.0 if task.reachable(start, v_max=limits.v_max, a_max=limits.a_max) else 0.0


@metric("reachable_save_rate", "-", direction="higher", aggregate=mean_present)
def reachable_save_rate(traj: Trajectory, task: Task) -> float | None:
    """Fraction of the reachable shots saved (per case: 1 or 0, None for an unreachable shot)."""
    if reachable(traj, task) == 0.0:
        return None
    return 1.0 if task.saved(traj) else 0.0


def _worst_present(values: list[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return max(present) if present else None


@metric("intercept_error", "m", aggregate=_worst_present)
def intercept_error(traj: Trajectory, task: Task) -> float | None:
    """For a save, |P - T| when the ball reaches the arc, T the arc point in front of the ball (worst save)."""
    return task.intercept_error(traj)
