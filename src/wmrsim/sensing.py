"""What the controller senses: wheel-encoder odometry, an optional absolute pose fix, delays.

With ``sensing`` absent the controller sees the true pose and twist (the default). With
``sensing.odometry`` it sees an estimate dead-reckoned from the robot's encoders:

- each encoder wheel's angle is read as a whole number of ticks (``ticks_per_rev`` per
  revolution: quantization 2 pi / ticks_per_rev [rad]), plus Gaussian noise of ``noise`` [rad] on
  each increment (a random walk: odometry drift grows with distance);
- the robot adapter turns the increments of one control period into the distance ds [m] and the
  heading change dtheta [rad] of its reference point P (:meth:`wmrsim.robots.base.Robot.odometry_increment`:
  the differential drive from its two wheels, the car from its rear wheels and its steering angle);
- the pose is advanced along the exact arc of length ds and turn dtheta (the unicycle at constant
  twist over the period; Siciliano et al. 2009, sec. 11.4 "Odometric localization"), and the twist
  estimate is (ds, dtheta) / T.

Odometry cannot see slip: a wheel that spins on ice counts distance the robot never travels.
``sensing.pose_fix`` adds an absolute pose measurement (a localization system: motion capture,
beacons, a camera) at ``rate`` [Hz] with Gaussian noise, fused by a constant-gain correction
x <- x + gain (z - x) per fix (a fixed-gain, steady-state form of the Kalman update; the heading
difference is wrapped). Noise draws come from one ``numpy.random.Generator(seed + case)``.

``delay`` holds measurements and commands back by whole control periods (:class:`DelayLine`).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Generic, TypeVar

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wmrsim.kinematics import Pose, Twist, integrate_unicycle, wrap_angle


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class OdometrySpec(_Spec):
    """Wheel-encoder odometry (``sensing.odometry``)."""

    ticks_per_rev: int = Field(4096, ge=1, description="encoder ticks per wheel revolution [-]")
    noise: float = Field(0.0, ge=0, description="standard deviation [rad] of the noise on each wheel's "
                         "angle increment per control period")
    steering_noise: float = Field(0.0, ge=0, description="standard deviation [rad] of the noise on the "
                                  "measured steering angle (steered robots)")


class PoseFixSpec(_Spec):
    """A noisy absolute pose measurement at a rate (``sensing.pose_fix``)."""

    rate: float = Field(gt=0, description="fixes per second [Hz]")
    position_std: float = Field(0.0, ge=0, description="standard deviation [m] of x and y")
    heading_std: float = Field(0.0, ge=0, description="standard deviation [rad] of theta")
    gain: float = Field(1.0, gt=0, le=1, description="correction gain in (0, 1] [-]: 1 takes the fix as it is")


class SensingSpec(_Spec):
    """``sensing``: off (the true state) unless ``odometry`` is given."""

    odometry: OdometrySpec | None = None
    pose_fix: PoseFixSpec | None = None
    seed: int = Field(0, description="seed of the noise generator (one per case: seed + case index)")

    @model_validator(mode="after")
    def _fix_needs_odometry(self) -> "SensingSpec":
        if self.pose_fix is not None and self.odometry is None:
            raise ValueError("pose_fix corrects an odometry estimate: give sensing.odometry too")
        return self

    @property
    def enabled(self) -> bool:
        return self.odometry is not None


class DelaySpec(_Spec):
    """``delay``: latencies in whole control periods (0: none)."""

    measurement: int = Field(0, ge=0, le=1000, description="control periods [-] between measuring the "
                             "state and the controller seeing it")
    command: int = Field(0, ge=0, le=1000, description="control periods [-] between the controller's "
                         "output and the inner loop receiving it")


T = TypeVar("T")


class DelayLine(Generic[T]):
    """A FIFO of ``periods`` + 1 items: :meth:`push` returns the item pushed ``periods`` calls ago.

    Before that many pushes it returns ``initial`` (the first measurement; a zero command).
    """

    def __init__(self, periods: int, initial: T | None = None) -> None:
        self.periods = periods
        self._items: deque[T] = deque(maxlen=periods + 1)
        if initial is not None:
            self._items.extend([initial] * periods)

    def push(self, item: T) -> T:
        if not self._items:  # no initial value: the first item stands for the ones before it
            self._items.extend([item] * self.periods)
        self._items.append(item)
        return self._items[0]


class Odometer:
    """The pose and twist estimate of one case, from the robot's encoders (and pose fixes).

    :meth:`update` is called at every control instant, after the plant sensed the state (so
    ``data.qpos`` holds the current wheel angles), with the control period ``period`` [s].
    """

    def __init__(self, spec: SensingSpec, robot, data: mujoco.MjData, start: Pose, *, period: float,
                 case: int = 0) -> None:
        odo = spec.odometry
        assert odo is not None
        self.spec, self.robot, self.period = spec, robot, period
        self.tick = 2.0 * math.pi / odo.ticks_per_rev
        self.rng = np.random.default_rng(spec.seed + case)
        self.pose, self.twist = start, Twist(0.0, 0.0)
        self._counts = self._read_counts(data)
        self._angles = self._counts * self.tick
        self._steering = self._read_steering(data)
        fix = spec.pose_fix
        self._fix_every = None if fix is None else max(1, round(1.0 / (fix.rate * period)))
        self._updates = 0

    def _read_counts(self, data: mujoco.MjData) -> np.ndarray:
        return np.floor(self.robot.encoder_angles(data) / self.tick)

    def _read_steering(self, data: mujoco.MjData) -> float | None:
        phi = self.robot.steering_reading(data)
        if phi is not None and self.spec.odometry.steering_noise:
            phi += float(self.rng.normal(0.0, self.spec.odometry.steering_noise))
        return phi

    def update(self, data: mujoco.MjData) -> tuple[Pose, Twist]:
        """Read the encoders (and a fix when one is due); the new (pose, twist) estimate."""
        odo = self.spec.odometry
        counts = self._read_counts(data)
        increments = (counts - self._counts) * self.tick
        if odo.noise:
            increments = increments + self.rng.normal(0.0, odo.noise, size=increments.shape)
        self._counts = counts
        steering = self._read_steering(data)
        mean_steering = None if steering is None else 0.5 * (steering + self._steering)
        self._steering = steering
        ds, dtheta = self.robot.odometry_increment(increments, mean_steering)
        self.pose = integrate_unicycle(self.pose, ds, dtheta, 1.0)  # the exact arc (ds, dtheta)
        self.twist = Twist(ds / self.period, dtheta / self.period)
        self._updates += 1
        if self._fix_every is not None and self._updates % self._fix_every == 0:
            self.pose = self._fuse(self.robot.pose(data))
        return self.pose, self.twist

    def _fuse(self, truth: Pose) -> Pose:
        """The estimate corrected toward one noisy fix of the true pose ``truth``."""
        fix = self.spec.pose_fix
        zx = truth.x + float(self.rng.normal(0.0, fix.position_std)) if fix.position_std else truth.x
        zy = truth.y + float(self.rng.normal(0.0, fix.position_std)) if fix.position_std else truth.y
        zt = truth.theta + float(self.rng.normal(0.0, fix.heading_std)) if fix.heading_std else truth.theta
        g, p = fix.gain, self.pose
        return Pose(p.x + g * (zx - p.x), p.y + g * (zy - p.y), wrap_angle(p.theta + g * wrap_angle(zt - p.theta)))
