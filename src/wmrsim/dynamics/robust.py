"""Robust computed torque: computed torque plus a sliding-mode term sized by the model-error bound.

Velocity tracking of the reduced dynamics (Fierro & Lewis 1997): with the velocity error
e_c = v_c - v and the robot function f = Mbar v_c' + Vbar v_c + Fbar, the control

    tau_bar = f_hat + K_c e_c - gamma

gives the closed loop Mbar e_c' = -(K_c + Vbar) e_c + f_tilde + tau_d + gamma, f_tilde = f - f_hat
the estimation error of the model. With a bound |f_tilde_i| <= rho_i, the robust term
gamma = -rho sgn(e_c) makes e_c^T (f_tilde + gamma) <= 0, so the model error cannot hold the
velocity error up (the sliding-mode design of Slotine & Li 1991, "Applied Nonlinear Control",
ch. 7; Canudas de Wit, Siciliano & Bastin 1996, part II). The bound is built from a relative
uncertainty delta on every term of the model (masses, inertias, friction: each true term within
a factor 1 +- delta of the model's):

    rho_i = delta (|Mbar_hat u|_i + |Vbar_hat v + Fbar_hat|_i) + eta_i,   u = v_c' + K (v_c - v),

with a margin eta for what is not modelled. The discontinuous sgn makes the torque chatter at the
physics rate; ``switching: saturated`` (the default) replaces it by sat(e_c / phi), a boundary
layer of width phi around e_c = 0 (Slotine & Li 1991, sec. 7.3): inside it the term is a high-gain
linear feedback rho / phi, and the error stays within about phi, with no chattering.
"""

from __future__ import annotations

from enum import Enum

import numpy as np
from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS
from wmrsim.dynamics.computed_torque import ComputedTorque, ComputedTorqueParams


class Switching(str, Enum):
    saturated = "saturated"
    sign = "sign"


class RobustComputedTorqueParams(ComputedTorqueParams):
    uncertainty: float = Field(0.3, ge=0, le=1.0, description="relative bound delta on each term of the model "
                               "[-] (0.3: the true masses, inertias and friction within +-30% of the model's)")
    margin: tuple[float, float] = Field((0.2, 0.02), description="eta, added to the bound on each pseudo-"
                                        "velocity's row [N, N m] (what the model leaves out)")
    boundary_layer: tuple[float, float] = Field((0.005, 0.02), description="phi, the boundary layer's width on each "
                                                "pseudo-velocity's error [m/s, rad/s] (switching: saturated)")
    switching: Switching = Field(Switching.saturated, description="saturated: sat(e / phi), no chattering; "
                                 "sign: the discontinuous sgn(e) of the ideal sliding mode (chatters)")


@INNER_LOOPS.register("robust_computed_torque")
class RobustComputedTorque(ComputedTorque):
    """Computed torque plus gamma = -rho sat(e_c / phi) (Fierro & Lewis 1997; Slotine & Li 1991)."""

    Params = RobustComputedTorqueParams
    description = ("robust computed torque: tau = Bbar^-1 (Mbar u + Vbar v + Fbar - gamma), gamma = -rho sat(e/phi) "
                   "(Slotine & Li 1991)")

    def _robust(self) -> tuple[float, float, float, float, float, bool]:
        """(delta, eta, phi, sign) for the sparse path and the compiled kernel (``robust_force``)."""
        p = self.params
        return (float(p.uncertainty), float(p.margin[0]), float(p.margin[1]), float(p.boundary_layer[0]),
                float(p.boundary_layer[1]), p.switching is Switching.sign)

    def _force(self, inertial: np.ndarray, bias: np.ndarray, error: np.ndarray) -> np.ndarray:
        p = self.params
        rho = p.uncertainty * (np.abs(inertial) + np.abs(bias)) + np.asarray(p.margin)
        if p.switching is Switching.sign:
            switch = np.sign(error)
        else:
            switch = np.clip(error / np.asarray(p.boundary_layer), -1.0, 1.0)
        return inertial + bias + rho * switch
