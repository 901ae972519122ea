"""A scenario as a ``dm_env.Environment``, stepped one control period at a time.

The environment drives the runner's own :class:`~wmrsim.runner.ClosedLoop` (the loop ``wmrsim run``
drives with the scenario's controller), so an agent runs in exactly the benchmark's world, limits
and command shaping, and :meth:`WmrEnv.result` scores the episode with the runner's
:func:`~wmrsim.runner.score_case`.
"""

from __future__ import annotations

from collections import OrderedDict
from enum import Enum
from pathlib import Path
from typing import Any

import dm_env
import numpy as np
from dm_env import specs

from wmrsim.controllers import ControllerContext, Observation
from wmrsim.dynamics.held import HeldInputs
from wmrsim.env import rewards
from wmrsim.env.observations import Component, Flattener
from wmrsim.kinematics import Twist
from wmrsim.runner import CaseResult, ClosedLoop, make_task, score_case
from wmrsim.scenario import Plant, Scenario, load_scenario


class Action(str, Enum):
    """What one action is: the twist (v [m/s], omega [rad/s]) or the raw actuator inputs."""

    twist = "twist"
    inputs = "inputs"


def _scenario(source: str | Path | Scenario) -> Scenario:
    return source if isinstance(source, Scenario) else load_scenario(source)


class WmrEnv(dm_env.Environment):
    """One wmrsim scenario as a dm_env environment (make one with :func:`make`).

    Each :meth:`step` is one control period (``scenario.control_period``). Actions:

    - ``action="twist"``: (v [m/s], omega [rad/s]), bounded by ``limits.v_max`` and
      ``limits.omega_max``; the scenario's command shaping (saturation, rate limits, a car's
      curvature and steering map) and inner loop run inside, as with its own controller.
    - ``action="inputs"``: the raw actuator inputs in actuator order (wheel torques [N m]; a car's
      drive [N m] and steering torque [N m] or servo set point [rad]) within their limits
      (``limits.wheel_torque`` included), held over the control period's physics steps.

    An episode is one case: :meth:`reset` returns the ``FIRST`` time step (t = 0), then
    ``ceil(duration / control_period)`` steps (:attr:`episode_steps`), each observed at the end of
    its period, so times strictly increase and the ``LAST`` one is observed at t = duration (a
    truncation, discount 1). A last period shorter than ``control_period`` (a duration that is not a
    whole number of periods) ends at t = duration. The final sample (t = duration) records the last
    action held. Divergence ends the episode early with discount 0. Reward:
    :mod:`wmrsim.env.rewards`; on divergence the rest of the episode is charged at the last error, so
    diverging never pays.
    """

    def __init__(self, scenario: Scenario, *, case: int | None = 0, action: Action | str = Action.twist,
                 seed: int | None = None) -> None:
        self.scenario = scenario
        try:
            self.action = Action(action)
        except ValueError:
            raise ValueError(f"action {action!r}: expected one of {[a.value for a in Action]}") from None
        if self.action is Action.inputs and scenario.plant is not Plant.mujoco:
            raise ValueError(f"scenario {scenario.name!r}: action='inputs' needs the MuJoCo plant "
                             f"(the {scenario.plant.value} plant has no actuator inputs)")
        self.n_cases = len(scenario.starts)
        if case is not None and not 0 <= case < self.n_cases:
            raise ValueError(f"scenario {scenario.name!r} has cases 0..{self.n_cases - 1}, got case={case}")
        #: the case each reset starts (None: a random one from ``rng``)
        self.case = case
        self.rng = np.random.default_rng(seed)
        self.loop: ClosedLoop | None = None
        self._physics: Any = None
        self._needs_reset = True
        self._result_for: ClosedLoop | None = None
        self._result: CaseResult | None = None
        #: control periods stepped in the current episode
        self.steps_done = 0
        probe = self._build(0 if case is None else case)
        first = probe.observe()
        if first is None:
            raise ValueError(f"scenario {scenario.name!r}: the start state is already diverged")
        # the last observation's time: the final physics step, round(duration / timestep) * timestep [s]
        self._flatten = Flattener(first, duration=probe.n_steps * probe.dt, limits=scenario.limits)
        self._observation_spec = self._flatten.specs()
        self._task = make_task(scenario, 0 if case is None else case)
        self._episode_steps = -(-probe.n_steps // probe.every)  # ceil: a shorter last period counts
        self.loop = None

    # ----- building ---------------------------------------------------------------------------
    def _build(self, case: int) -> ClosedLoop:
        inner = HeldInputs() if self.action is Action.inputs else None
        loop = ClosedLoop(self.scenario, self.scenario.starts[case], case=case, inner=inner)
        self._limits = loop.inner.input_limits.copy()
        return loop

    # ----- dm_env.Environment -------------------------------------------------------------------
    def reset(self, *, case: int | None = None) -> dm_env.TimeStep:
        """Start a case: ``case``, else the env's ``case``, else one drawn from ``rng``."""
        if case is None:
            case = self.case if self.case is not None else int(self.rng.integers(self.n_cases))
        if not 0 <= case < self.n_cases:
            raise ValueError(f"scenario {self.scenario.name!r} has cases 0..{self.n_cases - 1}, got case={case}")
        self.loop = self._build(case)
        self._task = self.loop.task
        obs = self.loop.observe()
        if obs is None:
            raise RuntimeError(f"scenario {self.scenario.name!r}, case {case}: the start state is diverged "
                               f"({self.loop.diverged.reason})")
        self._obs, self._flat = obs, self._flatten(obs)
        start = self.loop.start
        self._last_error = float(rewards.error_signal(self._task, rewards.samples(
            np.zeros(1), np.array([start.x]), np.array([start.y]), np.array([start.theta])))[0])
        self._needs_reset = False
        self.steps_done = 0
        return dm_env.restart(self._flat)

    def step(self, action: Any) -> dm_env.TimeStep:
        """Apply ``action`` for one control period (a fresh or finished env resets instead)."""
        if self._needs_reset:
            return self.reset()
        loop = self.loop
        values = np.asarray(action, dtype=float).reshape(-1)
        expected = 2 if self.action is Action.twist else loop.model.nu
        if values.size != expected:
            raise ValueError(f"expected an action of {expected} values ({self.action.value}), got {values.size}")
        first = loop.step
        self.steps_done += 1
        self._apply(values)
        end: Observation | None = None
        if not loop.done and loop.step == loop.n_steps:
            # the period reached t = duration, a control instant: sense it (as the runner does before its
            # final sample), then record the final sample with this action held (zero-order hold)
            end = loop.observe()
            if end is not None:
                self._apply(values)
        elif loop.done and loop.diverged is None:
            end = self._end_observation()  # a shorter last period ended at t = duration
        recorded = len(loop.trajectory) if loop.diverged is not None else loop.step + (1 if loop.done else 0)
        reward = self._reward(first, recorded)
        if loop.diverged is not None:
            self._needs_reset = True
            remaining = max(0, self.episode_steps - self.steps_done)
            return dm_env.termination(reward - remaining * self._last_error, self._copy())
        if loop.done:
            self._needs_reset = True
            self._obs, self._flat = end, self._flatten(end)
            return dm_env.truncation(reward, self._copy())
        obs = loop.observe()
        if obs is None:  # the state diverged at the new control instant
            self._needs_reset = True
            remaining = max(0, self.episode_steps - self.steps_done)
            return dm_env.termination(reward - remaining * self._last_error, self._copy())
        self._obs, self._flat = obs, self._flatten(obs)
        return dm_env.transition(reward, self._flat)

    def _apply(self, values: np.ndarray) -> None:
        """Run the loop to the next control instant (or to the end) under the action ``values``."""
        loop = self.loop
        if self.action is Action.twist:
            loop.apply(Twist(float(values[0]), float(values[1])))
        else:
            loop.inner.hold(values)
            loop.apply(Twist(0.0, 0.0))

    def _end_observation(self) -> Observation:
        """The Observation at t = duration when that is not a control instant (a shorter last period).

        What :meth:`ClosedLoop.observe` senses at a control instant, taken at the final physics step
        (``apply`` sensed and recorded it): the true state, or with ``sensing`` the odometry estimate
        over the shorter period, held back by ``delay.measurement`` as at every instant.
        """
        loop = self.loop
        sim, t = loop.sim, loop.t
        pose, twist, lateral = sim.pose, sim.twist, sim.lateral
        odometer = loop.odometer
        if odometer is not None:
            period = odometer.period
            odometer.period = (loop.step % loop.every) * loop.dt  # its twist: the increments over this period
            try:
                (pose, twist), lateral = odometer.update(loop.data), 0.0
            finally:
                odometer.period = period
        if loop.measurement_delay is not None:
            pose, twist, lateral = loop.measurement_delay.push((pose, twist, lateral))
        return Observation(t=t, pose=pose, twist=twist, lateral_velocity=lateral, **loop.task.observe(t, pose))

    def _copy(self) -> OrderedDict[str, np.ndarray]:
        """Fresh arrays of the current observation (callers may keep every step's)."""
        return OrderedDict((key, value.copy()) for key, value in self._flat.items())

    def _reward(self, first: int, end: int) -> float:
        """-mean of the task's error over samples [first, end) of the trajectory (the last error if none)."""
        if end > first:
            traj = self.loop.trajectory
            errors = rewards.error_signal(self._task, rewards.samples(
                traj.t[first:end], traj.x[first:end], traj.y[first:end], traj.theta[first:end]))
            self._last_error = float(errors[-1])
            return -float(np.mean(errors))
        return -self._last_error

    @property
    def episode_steps(self) -> int:
        """Steps in a full episode after reset(): one per control period, ``ceil(duration / control_period)``
        (the last observed at t = duration)."""
        return self._episode_steps

    def observation_spec(self) -> OrderedDict[str, specs.Array]:
        return self._observation_spec

    def action_spec(self) -> specs.BoundedArray:
        if self.action is Action.twist:
            lim = self.scenario.limits
            return specs.BoundedArray((2,), np.float64, [-lim.v_max, -lim.omega_max], [lim.v_max, lim.omega_max],
                                      name="twist")
        return specs.BoundedArray((len(self._limits),), np.float64, self._limits[:, 0], self._limits[:, 1],
                                  name="inputs")

    def reward_spec(self) -> specs.Array:
        return specs.Array((), np.float64, name="reward")

    def close(self) -> None:
        if self._physics is not None:
            self._physics.free()
            self._physics = None

    # ----- beyond dm_env ------------------------------------------------------------------------
    def control_timestep(self) -> float:
        """The control period [s] (one step), as dm_control's environments name it."""
        return self.scenario.control_period

    def observation_components(self) -> OrderedDict[str, list[Component]]:
        """Each observation key's components: name, unit and bounds."""
        return self._flatten.keys

    @property
    def reward_description(self) -> str:
        return rewards.describe(self._task)

    @property
    def controller_observation(self) -> Observation:
        """The current control instant's Observation, as a wmrsim controller receives it."""
        if self.loop is None:
            raise RuntimeError("reset() the environment first")
        return self._obs

    @property
    def controller_context(self) -> ControllerContext:
        """The case's ControllerContext (limits, start, goal, geometry, path), to reset a controller with."""
        if self.loop is None:
            raise RuntimeError("reset() the environment first")
        return self.loop.controller.context

    def scenario_action(self) -> np.ndarray:
        """The scenario's own controller's twist for the current observation (action="twist")."""
        obs = self.controller_observation
        return np.array(self.loop.controller.command(obs, obs.t), dtype=float)

    @property
    def physics(self) -> Any:
        """A dm_control ``Physics`` over the current case's MjModel/MjData (for rendering, the viewer)."""
        if self.loop is None:
            self.reset()
        if self._physics is None or self._physics.data.ptr is not self.loop.data:
            from wmrsim.env.physics import physics_of

            self._physics = physics_of(self.loop.data)
        return self._physics

    def result(self) -> CaseResult:
        """The finished episode's case result, scored as ``wmrsim run`` scores the case."""
        loop = self.loop
        if loop is None or not loop.done:
            raise RuntimeError("result() needs a finished episode (step until a LAST time step)")
        if self._result_for is not loop:
            traj, diverged = loop.finish()
            self._result, self._result_for = score_case(self.scenario, loop.start, traj, diverged, case=loop.case), loop
        return self._result


def make(scenario: str | Path | Scenario, case: int | None = 0, action: Action | str = Action.twist, *,
         seed: int | None = None) -> WmrEnv:
    """A scenario (a bundled name, a path or a :class:`~wmrsim.Scenario`) as a dm_env environment.

    ``case``: the case each episode starts (an index into the scenario's ``start`` list), or None
    for a case drawn at each reset from a ``numpy.random.Generator`` seeded with ``seed``.
    ``action``: ``"twist"`` or ``"inputs"`` (see :class:`WmrEnv`).
    """
    return WmrEnv(_scenario(scenario), case=case, action=action, seed=seed)
