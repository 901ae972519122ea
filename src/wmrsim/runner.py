"""The closed loop (DESIGN.md "The loop"): Robot readout -> Controller -> InnerLoop -> MuJoCo.

Each physics step the plant senses the state and advances; the kinematic controller runs every
``control_period``; at the inner loop's rate (``inner_loop.rate``) the shaper limits the command,
the robot maps it (a car's steering angle) and the plant actuates, and the inputs are held between
those updates (DESIGN.md "Rates and numerics"), so refining the physics step leaves both
controllers as they were. The MuJoCo plant and the kinematic plant (q_dot = S(q) nu_c,
integrated exactly) sit behind one interface (``wmrsim.plants``), so the loop is the same for both
and for every robot. A case that produces NaN, flips the robot or runs away is
marked ``diverged`` with the time and reason; the other cases still run.
"""

from __future__ import annotations

import math
import time
from array import array
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wmrsim import compute_time
from wmrsim import metrics as metric_fns
from wmrsim.actuators import MotorModel
from wmrsim.compiled import plan as plan_kernel
from wmrsim.compiled import plan_twin, scenario_steps, worth_loading
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.disturbances import FrictionPatches, Pushes, decorate_patches
from wmrsim.dynamics import INNER_LOOPS, InnerLoop
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandShaper
from wmrsim.robots import ROBOTS
from wmrsim.robots.base import WHEEL_TORQUE, Robot
from wmrsim.scenario import Plant, Scenario
from wmrsim.sensing import DelayLine, Odometer
from wmrsim.tasks import TASKS, Task
from wmrsim.trajectory import STEP, Trajectory, accumulate
from wmrsim.tyres import TyreLayer
from wmrsim.plants import RUNAWAY_FACTOR, KinematicPlant, MuJoCoPlant, PlantDiverged, SimPlant  # noqa: F401
from wmrsim.world import WorldView, build_world


@dataclass
class CaseResult:
    """One start pose: status ``ok`` or ``diverged`` (with ``reason`` and ``time``), metrics, pass/fail.

    ``wall_time_s`` [s] is the simulation of the scenario's plant and the scoring;
    ``twin_wall_time_s`` [s] the kinematic twin's run (0 on the kinematic plant);
    ``controller_time`` the controller's compute time (``wmrsim.compute_time.summary``; None where
    no controller loop ran, as in ``wmrsim.env``). No timing is in ``to_dict()`` (the case JSON,
    which the baseline stores, holds no timings).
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
    #: [s] the closed loop's steps alone (``ClosedLoop.run``): without building its world (and a
    #: compiled kernel's one-time load), the twin and the scoring
    loop_wall_time_s: float = 0.0
    #: [physics steps/s] bare mj_step on this case's model, where ``wmrsim bench`` measured it
    raw_steps_per_second: float | None = None
    #: the wall time of the controller's ``command()`` calls (``wmrsim.compute_time.summary``: mean
    #: and max [s], deadline misses, calls); wall-clock figures of this machine, reported, never scored
    controller_time: dict[str, Any] | None = None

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
    kinematic plant). ``controller_time`` is the cases' compute time combined
    (``wmrsim.compute_time.combine``; None when no case measured it): wall-clock, like
    ``wall_time_s``, so it sits beside it in the JSON, outside ``metrics``, and is never scored.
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
    #: per metric, its numerical error [metric unit] at this step, from the shipped ``wmrsim
    #: converge`` study where it studied this very scenario (``wmrsim.convergence``); else None
    numerical_error: dict[str, float] | None = None
    #: the controller's compute time over the cases (``wmrsim.compute_time.combine``)
    controller_time: dict[str, Any] | None = None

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
            "controller_time": self.controller_time,
            "metrics": self.metrics,
            "numerical_error": self.numerical_error,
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
    scenario: Scenario, start: Pose, *, plant: Plant | None = None, case: int = 0, pose_only: bool = False,
    compiled: mujoco.MjModel | None = None, replay: Trajectory | None = None,
) -> tuple[Trajectory, Diverged | None]:
    """Run one case (``start``, and the task's case ``case``); returns its trajectory and the divergence.

    ``pose_only`` (kinematic plant only): record the pose, not the joints (the kinematic twin).
    ``compiled``: the case's world compiled before (copied; see :func:`wmrsim.world.build_world`).
    ``replay``: the MuJoCo run this is the twin of (``Task.replay``: its ball, replayed).
    """
    return ClosedLoop(scenario, start, plant=plant, case=case, pose_only=pose_only, compiled=compiled,
                      replay=replay).run()


class ClosedLoop:
    """One case's closed loop, stepped one control period at a time.

    :meth:`observe` senses the state at a control instant and returns the controller's
    :class:`Observation`; :meth:`apply` takes the controller's twist [m/s, rad/s] and runs the physics
    steps up to the next control instant (command shaping, the robot's command map, the inner loop
    and the plant at every step, each step recorded). :func:`simulate` drives it with the scenario's
    controller; an environment drives it with its own commands. ``done`` is set at the end of the
    case or when it diverges (``diverged``).

    The scenario's realism fields (docs/robustness.md) act here: with ``sensing`` the Observation
    holds the odometry estimate (``wmrsim.sensing.Odometer``), recorded as the columns ``est_x``,
    ``est_y``, ``est_theta``; ``delay`` holds measurements (in :meth:`observe`) and commands (in
    :meth:`apply`) back by whole control periods; the MuJoCo plant applies ``actuators``,
    ``surface`` and ``disturbances``.

    ``inner`` replaces the scenario's inner loop on the MuJoCo plant (an environment's
    :class:`wmrsim.dynamics.held.HeldInputs`, whose inputs it sets itself); None: the scenario's.
    ``replay``: the finished MuJoCo run this loop is the kinematic twin of (``Task.replay``).
    """

    def __init__(self, scenario: Scenario, start: Pose, *, plant: Plant | None = None, case: int = 0,
                 inner: InnerLoop | None = None, pose_only: bool = False,
                 compiled: mujoco.MjModel | None = None, replay: Trajectory | None = None) -> None:
        plant = plant or scenario.plant
        self.scenario, self.start, self.plant, self.case = scenario, start, plant, case
        self.task = task = make_task(scenario, case)
        if replay is not None:  # the kinematic twin of the MuJoCo run ``replay``
            task.replay(replay)
        self.robot = robot = ROBOTS.get(scenario.robot)()
        decorate = task.decorate
        if scenario.surface.patches:
            def decorate(arena: Any) -> None:
                task.decorate(arena)
                decorate_patches(arena, scenario.surface)
        world = build_world(robot, start, timestep=scenario.timestep, decorate=decorate,
                            initialize=task.initialize, surface=scenario.surface, compiled=compiled,
                            integrator=scenario.integrator.mujoco,
                            tyres=None if plant is Plant.kinematic else scenario.tyres,
                            drive=scenario.drive)  # on the kinematic plant too: a ball meets the same robot
        self.model, self.data = model, data = world.model, world.data
        task.bind(WorldView(model, data))
        self.controller = CONTROLLERS.get(scenario.controller.type)(scenario.controller.params)
        limits = scenario.limits
        self.controller.reset(ControllerContext(limits=limits, start=start, goal=task.goal,
                                                geometry=robot.capabilities, path=getattr(task, "path", None),
                                                trajectory=getattr(task, "trajectory", None),
                                                single_track=robot.single_track(scenario.tyres),
                                                control_period=scenario.control_period, case=case))
        robot.reset_command()

        kinematic = plant is Plant.kinematic
        if inner is not None and kinematic:
            raise ValueError("an inner-loop override needs the MuJoCo plant (the kinematic plant has no inputs)")
        if inner is None:
            inner = INNER_LOOPS.get("ideal" if kinematic else scenario.inner_loop.type)(
                None if kinematic else scenario.inner_loop.params
            )
        inner.period = scenario.inner_period
        input_limits = robot.input_limits.copy()
        if scenario.wheel_torque is not None:  # limits.wheel_torque bounds the wheel torques only
            wheels = np.array([kind == WHEEL_TORQUE for kind in robot.input_kinds])
            input_limits[wheels] = np.clip(input_limits[wheels], -scenario.wheel_torque, scenario.wheel_torque)
        inner.reset(model, data, robot, input_limits=input_limits)
        self.inner = inner
        input_names = tuple(model.actuator(i).name.removeprefix(robot.prefix) for i in range(model.nu))
        self.sim: SimPlant = (
            KinematicPlant(model, data, robot, start, pose_only=pose_only and self._pose_only_suffices()) if kinematic else
            MuJoCoPlant(model, data, robot, start, inner=inner, input_limits=input_limits, limits=limits,
                        **self._realism(scenario, model, data, robot, input_limits)))
        if kinematic:
            self.sim.world_q, self.sim.world_v = _free_body_addresses(model, task.free_bodies)

        self.dt = dt = scenario.timestep
        self.n_steps = round(scenario.duration / dt)
        self.every = scenario.steps_per_control
        #: physics steps per inner-loop update, and its period [s]: the shaper, the robot's command
        #: map and the inner loop run once per update and hold their outputs in between
        self.inner_every, self.inner_dt = scenario.steps_per_inner, scenario.inner_period
        #: physics steps per recorded row (``record_period``): rows at steps 0, k, 2k, ... and the last step
        self.record_every = rec = scenario.steps_per_record
        self.n_rows = self.n_steps // rec + 1 + (1 if self.n_steps % rec else 0)
        self._trajectory = Trajectory.allocate(self.n_rows, nq=model.nq, input_names=input_names,
                                               input_limits=robot.torque_limits(input_limits), dt=dt * rec)
        if rec > 1:  # what the every-step metrics need, counted at every step (trajectory.accumulate)
            self._trajectory.totals = np.zeros(9)
            self._trajectory.totals[STEP] = dt
        #: [s] from when the task scores (max_lateral_slip's transient, counted in ``totals``)
        self.transient = float(getattr(task.params, "transient", 0.0) or 0.0)
        # each step appends its row here (cheaper than writing a dozen arrays); flushed on reading
        self._rows: list[tuple] = []
        self._inputs: list[list[float]] = []
        self._rates: list[list[float]] = []
        self._flushed = 0
        self._record_qpos = not (kinematic and self.sim.pose_only) or len(self.sim.world_v) > 0
        self._map_command = robot.update_command if type(robot).update_command is not Robot.update_command else None
        #: the pose-only kinematic twin with nothing physical in its world takes a lean loop
        self._twin = kinematic and self.sim.pose_only and not len(self.sim.world_v)
        #: ... and with odometry its wheels advance once a period, for the encoders observe() reads
        self._twin_encoders = self._twin and scenario.sensing.enabled
        self.shaper = CommandShaper(limits, steps_per_update=self.every // self.inner_every, dt=self.inner_dt)
        # what the controller senses (docs/robustness.md): the odometry estimate, the delays
        self.odometer = (Odometer(scenario.sensing, robot, data, start, period=scenario.control_period, case=case)
                         if scenario.sensing.enabled else None)
        self._estimate = np.zeros((self.n_rows, 3)) if self.odometer is not None else None
        delay = scenario.delay
        self.measurement_delay = DelayLine(delay.measurement) if delay.measurement else None
        self.command_delay = DelayLine(delay.command, Twist(0.0, 0.0)) if delay.command else None
        #: [s] the wall time of each controller ``command()`` call (:meth:`run` fills it; 8 bytes a call)
        self.controller_times: array[float] = array("d")
        #: index of the physics step the loop is at; its time is ``step * dt`` [s]
        self.step = 0
        self.done = False
        self.diverged: Diverged | None = None
        #: the optional compiled period (wmrsim.compiled; None: the Python path below)
        self._kernel = plan_kernel(self)
        self._twin_kernel = plan_twin(self) if self._twin else None

    def _pose_only_suffices(self) -> bool:
        """Whether the twin may integrate the pose alone: a task that reads only the pose it is given
        (``Task.reads_robot_state``), and either no odometry or a robot whose encoders it can set
        once a period (:meth:`_wheels_per_period`)."""
        reads = self.task.reads_robot_state
        if reads is None:
            reads = type(self.task).bind is not Task.bind
        return not reads and (not self.scenario.sensing.enabled or self._wheels_per_period())

    def _wheels_per_period(self) -> bool:
        """Whether the twin's wheels (the odometry's encoders) can be advanced once a control period,
        by S times the integral of nu over it: S's wheel rows do not depend on the state (no steering
        angle, no command map)."""
        robot = self.robot
        return (type(robot).update_command is Robot.update_command
                and type(robot).kinematic_twist is Robot.kinematic_twist)

    @staticmethod
    def _realism(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData, robot: Any, input_limits: np.ndarray) -> dict[str, Any]:
        """The MuJoCo plant's optional motor model, friction patches, pushes and tyre layer (None where off)."""
        wheels = np.array([kind == WHEEL_TORQUE for kind in robot.input_kinds])
        motor = None if scenario.drive is None else MotorModel(scenario.drive, wheels=wheels, limits=input_limits[:, 1],
                                                               dt=scenario.timestep)
        return {
            "motor": motor if motor is not None and (motor.lagged or motor.band) else None,
            "friction": FrictionPatches(scenario.surface, model, robot) if scenario.surface.patches else None,
            "pushes": Pushes(scenario.disturbances, robot.base_body_id) if scenario.disturbances.enabled else None,
            "tyres": TyreLayer(model, data, robot, scenario.tyres, compiled=worth_loading(scenario_steps(scenario)))
            if scenario.tyres is not None and scenario.tyres.slip else None,
        }

    @property
    def t(self) -> float:
        """Simulated time of the current step [s]."""
        return self.step * self.dt

    @property
    def trajectory(self) -> Trajectory:
        """The recorded trajectory so far (rows up to the current step)."""
        self._flush()
        return self._trajectory

    def _flush(self) -> None:
        """Write the rows recorded since the last flush into the trajectory's arrays."""
        rows = self._rows
        if not rows:
            return
        traj, a = self._trajectory, self._flushed
        b = a + len(rows)
        table = np.array(rows, dtype=float)
        for k, name in enumerate(("t", "x", "y", "theta", "v", "omega", "lateral_velocity", "v_cmd", "omega_cmd")):
            getattr(traj, name)[a:b] = table[:, k]
        traj.saturated[a:b] = table[:, 9] != 0.0
        traj.inputs[a:b] = self._inputs
        traj.joint_rates[a:b] = self._rates
        self._flushed = b
        rows.clear()
        self._inputs.clear()
        self._rates.clear()

    def row_of(self, step: int) -> int:
        """The row that records physics step ``step``, or -1 (a step between rows, ``record_period``)."""
        rec = self.record_every
        if step % rec == 0:
            return step // rec
        return self.n_rows - 1 if step == self.n_steps else -1

    def rows_through(self, first: int, last: int) -> slice:
        """The rows that record the steps ``first`` to ``last`` [inclusive]."""
        rec = self.record_every
        end = last // rec + 1 if last < self.n_steps else self.n_rows
        return slice(-(-first // rec), end)

    def _diverge(self, reason: str, t: float, steps: int) -> None:
        self.trajectory.truncate(-(-steps // self.record_every))  # the rows of the steps before ``steps``
        self.diverged, self.done = Diverged(reason, t, steps), True

    def observe(self) -> Observation | None:
        """Sense the state at the current control instant; the controller's Observation (the
        estimate with ``sensing``, as of ``delay.measurement`` periods ago), or None when the state
        diverged (``done`` is then set). Under the compiled kernel (``wmrsim.compiled``) the period
        that reached this instant already sensed it (the same ``mj_step1`` and readout), so a write
        to ``data.qpos`` or ``data.qvel`` between :meth:`apply` and this call is not seen here
        (applied forces are: they act in the next step)."""
        if self.done:
            raise RuntimeError("the case is over: observe() after done")
        if self.step % self.every:
            raise RuntimeError(f"observe() at step {self.step}, not a control instant (every {self.every} steps)")
        sim, t = self.sim, self.t
        problem = sim.sense()
        if problem is not None:
            self._diverge(problem, t, self.step)
            return None
        pose, twist, lateral = sim.pose, sim.twist, sim.lateral
        if self.odometer is not None:  # the controller sees the estimate, not the truth
            (pose, twist), lateral = self.odometer.update(self.data), 0.0  # wheels cannot see sideslip
        if self.measurement_delay is not None:  # ... as it was measurement-delay periods ago
            pose, twist, lateral = self.measurement_delay.push((pose, twist, lateral))
        return Observation(t=t, pose=pose, twist=twist, lateral_velocity=lateral, **self.task.observe(t, pose))

    def apply(self, raw_command: Twist) -> None:
        """Follow the controller's twist ``raw_command`` from this control instant to the next one
        (or to the end of the case), recording every physics step."""
        i, t = self.step, self.t
        if not (math.isfinite(raw_command[0]) and math.isfinite(raw_command[1])):
            self._diverge(f"controller returned a non-finite command {tuple(raw_command)}", t, i)
            return
        if self.command_delay is not None:  # the inner loop gets the command of delay periods ago
            raw_command = self.command_delay.push(raw_command)
        self.shaper.set_target(raw_command)
        if self._kernel is not None:
            self._kernel.apply(self)
            return
        if self._twin_kernel is not None:
            self._twin_kernel.apply(self)
            return
        if self._twin:
            self._twin_period(i, t)
            return
        sim, shaper, dt, n_steps = self.sim, self.shaper, self.dt, self.n_steps
        sense, actuate, hold, advance, shape = sim.sense, sim.actuate, sim.hold, sim.advance, shaper.advance
        map_command, inner_every, inner_dt = self._map_command, self.inner_every, self.inner_dt
        record, record_inputs, record_rates = self._rows.append, self._inputs.append, self._rates.append
        qpos_rows, qpos = (self._trajectory.qpos, self.data.qpos) if self._record_qpos else (None, None)
        estimate, odometer = self._estimate, self.odometer
        rec, totals, transient = self.record_every, self._trajectory.totals, self.transient
        for j in range(self.every):
            if i != self.step:  # the first step was sensed by observe()
                problem = sense()
                if problem is not None:
                    self._diverge(problem, t, i)
                    return
            if j % inner_every == 0:  # an inner-loop update (every control instant is one)
                dv_c, domega_c = shape()
                v_c, omega_c = shaper.v, shaper.omega
                limited = shaper.curvature_saturated
                if map_command is not None:  # the robot's command map (a car's steering angle)
                    limited = map_command(Twist(v_c, omega_c), inner_dt) or limited
                try:
                    torques, saturated, rates = actuate(v_c, omega_c, dv_c, domega_c, limited)
                except PlantDiverged as exc:
                    self._diverge(exc.reason, t, i)
                    return
            else:  # the inputs held (zero-order hold) between updates
                torques, saturated, rates = hold()
            if totals is not None:
                accumulate(totals, t, transient, saturated, torques, rates, sim.lateral)
            row = i if rec == 1 else self.row_of(i)
            if row >= 0:
                record((t, sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.lateral, v_c, omega_c, saturated))
                record_inputs(torques)
                record_rates(rates)
                if qpos_rows is not None:
                    qpos_rows[row] = qpos
                if estimate is not None:
                    estimate[row] = odometer.pose
            if i == n_steps:
                self.step, self.done = i, True
                return
            try:
                advance(dt)
            except PlantDiverged as exc:
                self._diverge(exc.reason, t + dt, i + 1)
                return
            i += 1
            t = i * dt
        self.step = i

    def _twin_period(self, i: int, t: float) -> None:
        """:meth:`apply`'s steps for the pose-only kinematic twin: the same operations as the
        kinematic plant's sense, actuate and advance, inlined (nothing diverges, no joints)."""
        sim, shaper, robot, dt, n_steps = self.sim, self.shaper, self.robot, self.dt, self.n_steps
        shape, map_command, integrate = shaper.advance, self._map_command, robot.integrate
        inner_every, inner_dt = self.inner_every, self.inner_dt
        kinematic_twist = robot.kinematic_twist if sim._maps_twist else None
        record, record_inputs, record_rates, zeros = self._rows.append, self._inputs.append, self._rates.append, sim._zeros
        pose, twist = sim._pose, sim._twist
        moved_v = moved_omega = 0.0  # the integral of the twist over the period [m, rad]
        rec = self.record_every
        for j in range(self.every):
            if j % inner_every == 0:  # an inner-loop update; the twist is held in between
                shape()
                v_c, omega_c = shaper.v, shaper.omega
                limited = shaper.curvature_saturated
                if map_command is not None:
                    limited = map_command(Twist(v_c, omega_c), inner_dt) or limited
                twist = kinematic_twist(Twist(v_c, omega_c)) if kinematic_twist is not None else Twist(v_c, omega_c)
            if rec == 1 or self.row_of(i) >= 0:
                record((t, pose.x, pose.y, pose.theta, twist.v, twist.omega, 0.0, v_c, omega_c, limited))
                record_inputs(zeros)
                record_rates(zeros)
            if i == n_steps:
                self.step, self.done = i, True
                break
            pose = integrate(pose, twist, dt)
            moved_v += twist.v * dt
            moved_omega += twist.omega * dt
            i += 1
            t = i * dt
        else:
            self.step = i
        if self._twin_encoders:
            self.move_wheels(pose, moved_v, moved_omega)
        sim._pose, sim._twist = pose, twist
        sim.x, sim.y, sim.theta = pose
        sim.v, sim.omega = twist

    def move_wheels(self, pose: Pose, moved_v: float, moved_omega: float) -> None:
        """The twin's joints at the end of a period: the base at ``pose``, the wheels advanced by S times
        the twist's integral over the period (``moved_v`` [m], ``moved_omega`` [rad]), S's wheel rows
        being constant (:meth:`_wheels_per_period`): what the odometry's encoders read."""
        self.robot.set_kinematic_state(self.data, pose, Twist(moved_v, moved_omega), 1.0)

    def run(self) -> tuple[Trajectory, Diverged | None]:
        """Drive the loop with the scenario's controller to the end; :meth:`finish`'s result.

        Each ``command()`` call's wall time [s] is kept in ``controller_times`` (the compute-time
        figures of ``wmrsim.compute_time``).
        """
        clock, times, command = time.perf_counter, self.controller_times, self.controller.command
        while not self.done:
            obs = self.observe()
            if obs is not None:
                began = clock()
                twist = command(obs, obs.t)
                times.append(clock() - began)
                self.apply(twist)
        return self.finish()

    def finish(self) -> tuple[Trajectory, Diverged | None]:
        """The recorded trajectory (with the task's extra columns) and the divergence, if any."""
        traj = self.trajectory
        traj.extra.update(self.task.extra_columns(traj))
        if self._estimate is not None:
            estimate = self._estimate[: len(traj)]
            traj.extra.update(zip(metric_fns.ESTIMATE_COLUMNS, estimate.T.copy()))
        return traj, self.diverged


def run_case(scenario: Scenario, start: Pose, *, case: int = 0) -> CaseResult:
    """Simulate one case (a start pose; ``case``: its index), add the kinematic twin's path, score it.

    Bounds on metrics with their own aggregate (``save_rate``) are scored by :func:`aggregate`.
    """
    began = time.perf_counter()
    loop = ClosedLoop(scenario, start, case=case)
    stepping = time.perf_counter()
    traj, diverged = loop.run()
    loop_time = time.perf_counter() - stepping
    # the twin reuses the compiled world, unless friction patches changed it during the run
    compiled = None if scenario.surface.patches else loop.model
    result = score_case(scenario, start, traj, diverged, case=case, began=began, compiled=compiled)
    result.loop_wall_time_s = loop_time
    result.controller_time = compute_time.summary(loop.controller_times, scenario.control_period)
    return result


def score_case(scenario: Scenario, start: Pose, traj: Trajectory, diverged: Diverged | None, *,
               case: int = 0, began: float | None = None, compiled: mujoco.MjModel | None = None) -> CaseResult:
    """Score one simulated case (``traj`` and its divergence, from :meth:`ClosedLoop.finish`).

    On the MuJoCo plant it first runs the kinematic twin (the scenario's controller from ``start``
    on the kinematic plant) for ``kinematic_deviation``. ``began`` [s, ``time.perf_counter``] is
    when the simulation started (``wall_time_s`` counts from it); None: now. ``compiled``: the
    case's compiled world, for the twin to reuse (None: it compiles its own). :func:`run_case` and
    ``wmrsim.env`` both score with this function.
    """
    began = time.perf_counter() if began is None else began
    task = make_task(scenario, case)
    twin_time = 0.0
    if scenario.plant is Plant.mujoco:
        twin_began = time.perf_counter()
        twin, _ = simulate(scenario, start, plant=Plant.kinematic, case=case, pose_only=True, compiled=compiled,
                           replay=traj)
        traj.kinematic = np.column_stack([twin.x, twin.y])
        twin_time = time.perf_counter() - twin_began
    # physics steps (a decimated recording's rows are fewer): the last row is the last step
    steps = (round(float(traj.t[-1]) / scenario.timestep) if len(traj) else 0) if diverged is None else diverged.steps
    names = task.metrics
    if scenario.sensing.enabled:
        names = (*names, *metric_fns.estimation_metrics(names))
    values = metric_fns.compute(names, traj, task) if len(traj) > 1 else {m: None for m in names}
    failed = [name for name, bound in scenario.score.items()
              if metric_fns.scored_per_case(name) and not bound.passes(values.get(name))]
    timing = {"sim_steps": steps, "wall_time_s": time.perf_counter() - began - twin_time, "twin_wall_time_s": twin_time}
    if diverged is not None:
        return CaseResult(start, "diverged", False, failed, values, diverged.reason, diverged.t, traj, **timing)
    return CaseResult(start, "ok", not failed, failed, values, trajectory=traj, **timing)


def run(scenario: Scenario, *, on_case: Any = None) -> Result:
    """Run every start pose of a scenario and aggregate: metrics are the worst case over cases.

    ``on_case(index, case)`` is called as each case finishes (a partial summary after Ctrl-C)."""
    began = time.perf_counter()
    cases = []
    for i, start in enumerate(scenario.starts):
        cases.append(run_case(scenario, start, case=i))
        if on_case is not None:
            on_case(i, cases[-1])
    twin = sum(c.twin_wall_time_s for c in cases)
    return aggregate(scenario, cases, wall_time_s=time.perf_counter() - began - twin)


def aggregate(scenario: Scenario, cases: list[CaseResult], *, wall_time_s: float) -> Result:
    """The scenario's Result from its cases: each metric the worst over cases, or its own aggregate.

    Passes if every case passes and the bounds on aggregate-scored metrics (``save_rate``) hold.
    ``wall_time_s`` [s] is the plant's run; the twins' time is summed from the cases, and the
    controller's compute time combined from theirs (``wmrsim.compute_time.combine``; never scored).
    """
    names = list(cases[0].metrics)
    worst = {name: metric_fns.combine(name, [c.metrics.get(name) for c in cases]) for name in names}
    scenario_level = all(bound.passes(worst.get(name)) for name, bound in scenario.score.items()
                         if not metric_fns.scored_per_case(name))
    from wmrsim.convergence import recorded_errors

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
        numerical_error=recorded_errors(scenario),
        controller_time=compute_time.combine(c.controller_time for c in cases),
    )
