"""The closed loop (DESIGN.md "The loop"): Robot readout -> Controller -> InnerLoop -> MuJoCo.

Each physics step: ``mj_step1`` (positions, velocities, M, bias for the current state), read the
robot, run the kinematic controller every ``control_period``, limit the command, run the inner
loop, clip the inputs to their limits, ``mj_step2``. ``plant: kinematic`` integrates
q_dot = S(q) v_c exactly instead. A case that produces NaN, flips the robot or runs away is
marked ``diverged`` with the time and reason; the other cases still run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from wmrsim import metrics as metric_fns
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.dynamics import INNER_LOOPS
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits, CommandShaper
from wmrsim.robots import ROBOTS, Robot
from wmrsim.scenario import Plant, Scenario
from wmrsim.tasks import TASKS, Task
from wmrsim.trajectory import Trajectory
from wmrsim.world import WorldView, build_world

#: a case diverges when |v| or |omega| exceed this multiple of their command limits
RUNAWAY_FACTOR = 5.0
#: MuJoCo warnings that mean it reset an unstable simulation
_BAD_STATE_WARNINGS = [
    ("bad qacc", mujoco.mjtWarning.mjWARN_BADQACC),
    ("bad qvel", mujoco.mjtWarning.mjWARN_BADQVEL),
    ("bad qpos", mujoco.mjtWarning.mjWARN_BADQPOS),
]


@dataclass
class CaseResult:
    """One start pose: status ``ok`` or ``diverged`` (with ``reason`` and ``time``), metrics, pass/fail.

    ``wall_time_s`` [s] is the simulation of the scenario's plant and the scoring;
    ``twin_wall_time_s`` [s] the kinematic twin's run (0 on the kinematic plant). Neither is in
    ``to_dict()`` (the case JSON, which the baseline stores, holds no timings).
    """

    start: Pose
    status: str
    passed: bool
    failed: list[str]
    metrics: dict[str, float | None]
    reason: str | None = None
    time: float | None = None
    trajectory: Trajectory | None = field(default=None, repr=False)
    sim_steps: int = 0
    wall_time_s: float = 0.0
    twin_wall_time_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "start": list(self.start),
            "status": self.status,
            "passed": self.passed,
            "failed": self.failed,
            "metrics": self.metrics,
        }
        if self.status != "ok":
            out["reason"] = self.reason
            out["time"] = self.time
        return out


@dataclass
class Result:
    """A scenario's result; ``to_dict()`` is the result JSON of DESIGN.md.

    ``wall_time_s`` [s] is the run on the scenario's plant (with scoring); the kinematic twin
    that ``kinematic_deviation`` needs on the MuJoCo plant is timed apart, ``twin_wall_time_s``.
    ``sim_steps`` counts the plant's steps (physics steps on MuJoCo, integration steps on the
    kinematic plant).
    """

    scenario: str
    robot: str
    plant: str
    controller: str
    passed: bool
    sim_steps: int
    wall_time_s: float
    metrics: dict[str, float | None]
    cases: list[CaseResult]
    twin_wall_time_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "robot": self.robot,
            "plant": self.plant,
            "controller": self.controller,
            "passed": self.passed,
            "sim_steps": self.sim_steps,
            "wall_time_s": self.wall_time_s,
            "twin_wall_time_s": self.twin_wall_time_s,
            "metrics": self.metrics,
            "cases": [case.to_dict() for case in self.cases],
        }


class Diverged(Exception):
    def __init__(self, reason: str, t: float, steps: int) -> None:
        super().__init__(reason)
        self.reason, self.t, self.steps = reason, t, steps


def _state_problem(robot: Robot, data: mujoco.MjData, pose: Pose, twist: Twist, limits: CommandLimits) -> str | None:
    """Why the MuJoCo state counts as diverged (NaN, tipped over, runaway), or None."""
    if not math.isfinite(twist.v + twist.omega + pose.x + pose.y + pose.theta):
        return "state is not finite (NaN or inf)"
    if not robot.is_upright(data):
        return "robot tipped over (base tilted more than 60 degrees)"
    if abs(twist.v) > RUNAWAY_FACTOR * limits.v_max or abs(twist.omega) > RUNAWAY_FACTOR * limits.omega_max:
        return (f"runaway state (v={twist.v:.3g} m/s, omega={twist.omega:.3g} rad/s beyond "
                f"{RUNAWAY_FACTOR:g}x the limits)")
    return None


def _free_body_addresses(model: mujoco.MjModel, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel indices of the free joints of the named bodies (the task's ball)."""
    q, v = [], []
    for name in names:
        joint = model.body_jntadr[model.body(name).id]
        q.extend(range(model.jnt_qposadr[joint], model.jnt_qposadr[joint] + 7))
        v.extend(range(model.jnt_dofadr[joint], model.jnt_dofadr[joint] + 6))
    return np.array(q, dtype=int), np.array(v, dtype=int)


def make_task(scenario: Scenario, case: int = 0) -> Task:
    """The scenario's task for case ``case`` (tasks with their own cases, e.g. shots, pick theirs)."""
    task = TASKS.get(scenario.task.type)(scenario.task.params)
    task.limits = scenario.limits
    return task.for_case(case)


def simulate(
    scenario: Scenario, start: Pose, *, plant: Plant | None = None, case: int = 0
) -> tuple[Trajectory, Diverged | None]:
    """Run one case (``start``, and the task's case ``case``); returns its trajectory and the divergence."""
    plant = plant or scenario.plant
    task = make_task(scenario, case)
    robot = ROBOTS.get(scenario.robot)()
    world = build_world(robot, start, timestep=scenario.timestep, decorate=task.decorate, initialize=task.initialize)
    model, data = world.model, world.data
    task.bind(WorldView(model, data))
    traj, diverged = _loop(scenario, start, plant, task, robot, model, data, case)
    traj.extra.update(task.extra_columns(traj))
    return traj, diverged


def _loop(
    scenario: Scenario, start: Pose, plant: Plant, task: Task, robot: Robot, model: mujoco.MjModel,
    data: mujoco.MjData, case: int,
) -> tuple[Trajectory, Diverged | None]:
    controller = CONTROLLERS.get(scenario.controller.type)(scenario.controller.params)
    limits = scenario.limits
    geometry = getattr(robot, "params", None)
    controller.reset(ControllerContext(
        limits=limits, start=start, goal=task.goal,
        wheel_radius=getattr(geometry, "r", None), half_track=getattr(geometry, "b", None),
        case=case,
    ))

    kinematic = plant is Plant.kinematic
    inner = INNER_LOOPS.get("ideal" if kinematic else scenario.inner_loop.type)(
        None if kinematic else scenario.inner_loop.params
    )
    input_limits = robot.input_limits.copy()
    if scenario.wheel_torque is not None:
        input_limits = np.clip(input_limits, -scenario.wheel_torque, scenario.wheel_torque)
    inner.reset(model, data, robot, input_limits=input_limits)
    low, high = input_limits[:, 0], input_limits[:, 1]
    input_names = tuple(model.actuator(i).name.removeprefix(robot.prefix) for i in range(model.nu))

    dt = scenario.timestep
    n_steps = round(scenario.duration / dt)
    every = scenario.steps_per_control
    traj = Trajectory.allocate(n_steps + 1, nq=model.nq, input_names=input_names, input_limits=input_limits, dt=dt)

    pose, twist = start, Twist(0.0, 0.0)
    lateral = 0.0
    shaper = CommandShaper(limits, steps_per_update=every, dt=dt)
    world_q, world_v = _free_body_addresses(model, task.free_bodies)
    tau = np.zeros(model.nu)
    for i in range(n_steps + 1):
        t = i * dt
        if not kinematic:
            mujoco.mj_step1(model, data)
            pose = robot.pose(data)
            forward, lateral, yaw_rate = robot.body_velocity(data, pose)
            twist = Twist(forward, yaw_rate)
            problem = _state_problem(robot, data, pose, twist, limits)
            if problem is not None:
                traj.truncate(i)
                return traj, Diverged(problem, t, i)
        if i % every == 0:
            obs = Observation(t=t, pose=pose, twist=twist, **task.observe(t, pose))
            raw_command = controller.command(obs, t)
            if not (math.isfinite(raw_command[0]) and math.isfinite(raw_command[1])):
                traj.truncate(i)
                return traj, Diverged(f"controller returned a non-finite command {tuple(raw_command)}", t, i)
            shaper.set_target(raw_command)
        rate = shaper.step()
        command = shaper.command
        if not kinematic:
            raw = inner.inputs(command, rate, twist, pose)
            if not math.isfinite(float(np.sum(raw))):
                traj.truncate(i)
                return traj, Diverged(f"inner loop returned non-finite inputs {raw.tolist()}", t, i)
            tau = np.clip(raw, low, high)
            traj.saturated[i] = not np.array_equal(tau, raw)
            data.ctrl[:] = tau
            traj.joint_rates[i] = robot.joint_rates(data)
        else:
            twist = command  # perfect velocity tracking: the robot moves at v_c over [t, t + dt]
            traj.joint_rates[i] = (robot.velocity_map(data, pose) @ np.asarray(twist))[robot.actuator_dofs]
        traj.qpos[i] = data.qpos
        traj.t[i], traj.x[i], traj.y[i], traj.theta[i] = t, pose.x, pose.y, pose.theta
        traj.v[i], traj.omega[i], traj.lateral_velocity[i] = twist.v, twist.omega, lateral
        traj.v_cmd[i], traj.omega_cmd[i] = command
        traj.inputs[i] = tau
        if i == n_steps:
            break
        if kinematic:
            pose = robot.integrate(pose, command, dt)
            if len(world_v):  # the task's free bodies (a ball) stay physical: step, then put the robot back
                robot_q = data.qpos.copy()
                mujoco.mj_step(model, data)
                moved_q, moved_v = data.qpos[world_q], data.qvel[world_v]
                data.qpos[:] = robot_q
                robot.set_kinematic_state(data, pose, twist, dt)
                data.qpos[world_q], data.qvel[world_v] = moved_q, moved_v
            else:
                robot.set_kinematic_state(data, pose, twist, dt)
        else:
            mujoco.mj_step2(model, data)
            if data.time < t:  # MuJoCo resets the state (time included) when it goes unstable
                bad = ", ".join(name for name, w in _BAD_STATE_WARNINGS if data.warning[w].number > 0)
                traj.truncate(i + 1)
                return traj, Diverged(f"MuJoCo found an unstable state ({bad or 'unknown'}) and reset it", t + dt, i + 1)
    return traj, None


def run_case(scenario: Scenario, start: Pose, *, case: int = 0) -> CaseResult:
    """Simulate one case (a start pose; ``case``: its index), add the kinematic twin's path, score it.

    Bounds on metrics with their own aggregate (``save_rate``) are scored by :func:`aggregate`.
    """
    began = time.perf_counter()
    task = make_task(scenario, case)
    traj, diverged = simulate(scenario, start, case=case)
    twin_time = 0.0
    if scenario.plant is Plant.mujoco:
        twin_began = time.perf_counter()
        twin, _ = simulate(scenario, start, plant=Plant.kinematic, case=case)
        traj.kinematic = np.column_stack([twin.x, twin.y])
        twin_time = time.perf_counter() - twin_began
    steps = len(traj) - 1 if diverged is None else diverged.steps
    values = metric_fns.compute(task.metrics, traj, task) if len(traj) > 1 else {m: None for m in task.metrics}
    failed = [name for name, bound in scenario.score.items()
              if metric_fns.scored_per_case(name) and not bound.passes(values.get(name))]
    timing = {"sim_steps": steps, "wall_time_s": time.perf_counter() - began - twin_time, "twin_wall_time_s": twin_time}
    if diverged is not None:
        return CaseResult(start, "diverged", False, failed, values, diverged.reason, diverged.t, traj, **timing)
    return CaseResult(start, "ok", not failed, failed, values, trajectory=traj, **timing)


def run(scenario: Scenario) -> Result:
    """Run every start pose of a scenario and aggregate: metrics are the worst case over cases."""
    began = time.perf_counter()
    cases = [run_case(scenario, start, case=i) for i, start in enumerate(scenario.starts)]
    twin = sum(c.twin_wall_time_s for c in cases)
    return aggregate(scenario, cases, wall_time_s=time.perf_counter() - began - twin)


def aggregate(scenario: Scenario, cases: list[CaseResult], *, wall_time_s: float) -> Result:
    """The scenario's Result from its cases: each metric the worst over cases, or its own aggregate.

    Passes if every case passes and the bounds on aggregate-scored metrics (``save_rate``) hold.
    ``wall_time_s`` [s] is the plant's run; the twins' time is summed from the cases.
    """
    names = list(cases[0].metrics)
    worst = {name: metric_fns.combine(name, [c.metrics.get(name) for c in cases]) for name in names}
    scenario_level = all(bound.passes(worst.get(name)) for name, bound in scenario.score.items()
                         if not metric_fns.scored_per_case(name))
    return Result(
        scenario=scenario.name,
        robot=scenario.robot,
        plant=scenario.plant.value,
        controller=scenario.controller.type,
        passed=all(c.passed for c in cases) and scenario_level,
        sim_steps=sum(c.sim_steps for c in cases),
        wall_time_s=wall_time_s,
        metrics=worst,
        cases=cases,
        twin_wall_time_s=sum(c.twin_wall_time_s for c in cases),
    )
