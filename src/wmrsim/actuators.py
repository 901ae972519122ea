"""Motor dynamics between the inner loop's torque and the wheel (``actuators``; off by default).

The inner loop asks for wheel torques tau_c; an ideal torque motor delivers them at once. Two
effects of a real drive, each optional, apply to the robot's wheel-torque inputs (the inputs of
kind ``WHEEL_TORQUE``: both wheels of the differential drive, the car's drive; the car's steering
is left alone):

- ``time_constant`` T [s]: a first-order lag (the current loop's bandwidth),
  T dtau/dt = tau_c - tau, discretized exactly: tau <- tau + (1 - exp(-dt / T)) (tau_c - tau).
- ``no_load_speed`` w0 [rad/s]: a DC motor with back-EMF at a fixed supply voltage. Its torque is
  k_t (V - k_e w) / R, so at wheel rate w the deliverable torque lies in
  [-tau_s (1 + w / w0), tau_s (1 - w / w0)], tau_s the stall torque (the input's limit), clipped to
  +-tau_s (the current limit): the torque falls linearly to zero at w0 (Siciliano et al. 2009,
  sec. 5.2 "Electric drives"). The commanded torque is clipped to that band.

The order is: the input limits, the lag, the back-EMF band.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class ActuatorSpec(BaseModel):
    """``actuators``: motor dynamics of the wheel-torque inputs (both fields off by default)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    time_constant: float | None = Field(None, gt=0, description="first-order lag of the wheel torque [s]")
    no_load_speed: float | None = Field(None, gt=0, description="DC-motor no-load wheel speed [rad/s] "
                                        "(torque falls to zero there)")

    @property
    def enabled(self) -> bool:
        return self.time_constant is not None or self.no_load_speed is not None


class MotorModel:
    """The motors of one case: :meth:`apply` maps clipped commanded inputs to delivered ones.

    ``wheels``: boolean mask (nu,) of the wheel-torque inputs; ``stall``: (nu,) torque limits [N m]
    (the upper input limits); ``dt``: the physics step [s].
    """

    def __init__(self, spec: ActuatorSpec, *, wheels: np.ndarray, stall: np.ndarray, dt: float) -> None:
        self.spec, self.wheels, self.stall = spec, wheels, stall
        self.alpha = None if spec.time_constant is None else 1.0 - math.exp(-dt / spec.time_constant)
        self.torque = np.zeros(len(wheels))

    def apply(self, inputs: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, bool]:
        """(delivered inputs, whether the back-EMF band clipped any); ``rates``: actuator rates [rad/s]."""
        out = inputs.copy()
        w = self.wheels
        if self.alpha is not None:
            self.torque[w] += self.alpha * (inputs[w] - self.torque[w])
            out[w] = self.torque[w]
        clipped = False
        if self.spec.no_load_speed is not None:
            stall, speed = self.stall[w], rates[w] / self.spec.no_load_speed
            low = np.maximum(-stall, -stall * (1.0 + speed))
            high = np.minimum(stall, stall * (1.0 - speed))
            band = np.clip(out[w], low, high)
            clipped = not np.array_equal(band, out[w])
            out[w] = band
        return out, clipped
