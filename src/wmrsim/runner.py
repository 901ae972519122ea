"""The closed loop (DESIGN.md "The loop"): Robot readout -> Controller -> InnerLoop -> MuJoCo.

Each physics step the plant senses the state, the kinematic controller runs every
``control_period``, the shaper limits the command, the robot maps it (a car's steering angle), the
plant actuates and advances. The MuJoCo plant and the kinematic plant (q_dot = S(q) nu_c,
integrated exactly) sit behind one interface (``wmrsim.plants``), so the loop is the same for both
and for every robot. A case that produces NaN, flips the robot or runs away is
marked ``diverged`` with the time and reason; the other cases still run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wmrsim import metrics as metric_fns
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.dynamics import INNER_LOOPS
from wmrsim.kinematics import Pose
from wmrsim.limits import CommandShaper
from wmrsim.robots import ROBOTS
from wmrsim.robots.base import WHEEL_TORQUE
from wmrsim.scenario import Plant, Scenario
from wmrsim.tasks import TASKS, Task
from wmrsim.trajectory import Trajectory
from wmrsim.plants import RUNAWAY_FACTOR, KinematicPlant, MuJoCoPlant, PlantDiverged, SimPlant  # noqa: F401
from wmrsim.world import WorldView, build_world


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
    world = build_world(robot, start, timestep=scenario.timestep, decorate=task.decorate, initialize=task.initialize,
                        surface=scenario.surface)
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
    controller.reset(ControllerContext(limits=limits, start=start, goal=task.goal, geometry=robot.capabilities,
                                       path=getattr(task, "path", None), case=case))
    robot.reset_command()

    kinematic = plant is Plant.kinematic
    inner = INNER_LOOPS.get("ideal" if kinematic else scenario.inner_loop.type)(
        None if kinematic else scenario.inner_loop.params
    )
    input_limits = robot.input_limits.copy()
    if scenario.wheel_torque is not None:  # limits.wheel_torque bounds the wheel torques only
        wheels = np.array([kind == WHEEL_TORQUE for kind in robot.input_kinds])
        input_limits[wheels] = np.clip(input_limits[wheels], -scenario.wheel_torque, scenario.wheel_torque)
    inner.reset(model, data, robot, input_limits=input_limits)
    input_names = tuple(model.actuator(i).name.removeprefix(robot.prefix) for i in range(model.nu))
    sim: SimPlant = (KinematicPlant(model, data, robot, start) if kinematic else
                     MuJoCoPlant(model, data, robot, start, inner=inner, input_limits=input_limits, limits=limits))
    if kinematic:
        sim.world_q, sim.world_v = _free_body_addresses(model, task.free_bodies)

    dt = scenario.timestep
    n_steps = round(scenario.duration / dt)
    every = scenario.steps_per_control
    traj = Trajectory.allocate(n_steps + 1, nq=model.nq, input_names=input_names,
                               input_limits=robot.torque_limits(input_limits), dt=dt)

    shaper = CommandShaper(limits, steps_per_update=every, dt=dt)
    for i in range(n_steps + 1):
        t = i * dt
        problem = sim.sense()
        if problem is not None:
            traj.truncate(i)
            return traj, Diverged(problem, t, i)
        if i % every == 0:
            obs = Observation(t=t, pose=sim.pose, twist=sim.twist, **task.observe(t, sim.pose))
            raw_command = controller.command(obs, t)
            if not (math.isfinite(raw_command[0]) and math.isfinite(raw_command[1])):
                traj.truncate(i)
                return traj, Diverged(f"controller returned a non-finite command {tuple(raw_command)}", t, i)
            shaper.set_target(raw_command)
        rate = shaper.step()
        command = shaper.command
        command_limited = robot.update_command(command, dt) or shaper.curvature_saturated
        try:
            applied = sim.actuate(command, rate, command_limited)
        except PlantDiverged as exc:
            traj.truncate(i)
            return traj, Diverged(exc.reason, t, i)
        pose, twist = sim.pose, sim.twist
        traj.saturated[i] = applied.saturated
        traj.joint_rates[i] = applied.joint_rates
        traj.qpos[i] = data.qpos
        traj.t[i], traj.x[i], traj.y[i], traj.theta[i] = t, pose.x, pose.y, pose.theta
        traj.v[i], traj.omega[i], traj.lateral_velocity[i] = twist.v, twist.omega, sim.lateral
        traj.v_cmd[i], traj.omega_cmd[i] = command
        traj.inputs[i] = applied.torques
        if i == n_steps:
            break
        try:
            sim.advance(command, dt)
        except PlantDiverged as exc:
            traj.truncate(i + 1)
            return traj, Diverged(exc.reason, t + dt, i + 1)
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
