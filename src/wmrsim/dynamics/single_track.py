"""The car's dynamic single-track (bicycle) model with linear tyres, written at the rear axle P.

States (in the body frame, at P, the point the car's pose names): the forward speed v [m/s], the
lateral velocity s of P [m/s, + left] and the yaw rate r [rad/s]; input the steering angle delta
[rad]. With the centre of mass a distance l_r ahead of P (l_f = L - l_r behind the front axle),
the slip angles and the lateral tyre forces of the axles are

    alpha_f = delta - (s + L r) / v,   alpha_r = -s / v,   F_f = C_f alpha_f,   F_r = C_r alpha_r,

and the lateral equations (small delta; Rajamani, "Vehicle Dynamics and Control", 2nd ed. 2012,
sec. 2.3, moved from the centre of mass to P, where v_y = s + l_r r):

    I_z r' = l_f F_f - l_r F_r,   m (s' + l_r r' + v r) = F_f + F_r.

C_f, C_r [N/rad] are the axles' cornering stiffnesses mu C_S F_z from the scenario's ``tyres``
(C_S normalised by mu F_z, as ``wmrsim.tyres`` takes it; F_z the static axle loads), so this is
the linearisation at zero slip of the tyre model the plant runs (``linear``: exact below the
friction circle; ``pacejka``: its slope at zero slip; ``coulomb``: the robot's default linear
tyres, since MuJoCo's friction has no slip angle). Not modelled: the tyres' relaxation (a lag of
sigma / v, 14 ms at 3.5 m/s), load transfer, the friction circle and the steering servo.

In a steady turn at speed v and yaw rate r the rear axle slides outward and the front needs more
steering than the kinematic L r / v (the understeer gradient K [rad s^2/m]):

    s_ss = -m l_f v^2 r / (L C_r),   delta_ss = L r / v + K v r,   K = m (l_r / C_f - l_f / C_r) / L.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wmrsim.tyres import GRAVITY


@dataclass(frozen=True)
class SingleTrack:
    """The single-track model's parameters: m [kg], I_z yaw inertia about the centre of mass
    [kg m^2], L wheelbase [m], l_r centre of mass ahead of P (the rear axle) [m], C_f, C_r the
    front and rear axles' cornering stiffness [N/rad]."""

    m: float
    I_z: float
    L: float
    l_r: float
    C_f: float
    C_r: float

    @property
    def l_f(self) -> float:
        """Distance of the front axle ahead of the centre of mass [m]."""
        return self.L - self.l_r

    @classmethod
    def from_car(cls, m: float, I_P: float, L: float, l_r: float, mu: float, C_S_front: float,
                 C_S_rear: float) -> SingleTrack:
        """From the car's mass, its yaw inertia about P [kg m^2] and the tyres' mu C_S [1/rad]:
        static axle loads F_zf = m g l_r / L, F_zr = m g (L - l_r) / L."""
        load_front, load_rear = m * GRAVITY * l_r / L, m * GRAVITY * (L - l_r) / L
        return cls(m=m, I_z=I_P - m * l_r * l_r, L=L, l_r=l_r,
                   C_f=mu * C_S_front * load_front, C_r=mu * C_S_rear * load_rear)

    @property
    def understeer_gradient(self) -> float:
        """K [rad s^2/m]: delta_ss = L r / v + K v r (K > 0: understeer)."""
        return self.m * (self.l_r / self.C_f - self.l_f / self.C_r) / self.L

    def steady_turn(self, v: float, r: float) -> tuple[float, float]:
        """(s_ss [m/s], delta_ss [rad]) of the steady turn at speed v [m/s] and yaw rate r [rad/s]."""
        return (-self.m * self.l_f * v * v * r / (self.L * self.C_r),
                self.L * r / v + self.understeer_gradient * v * r)

    def accelerations(self, v: float, s: float, r: float, delta: float) -> tuple[float, float]:
        """(s' [m/s^2], r' [rad/s^2]) at speed v [m/s] (|v| > 0)."""
        F_f = self.C_f * (delta - (s + self.L * r) / v)
        F_r = -self.C_r * s / v
        r_dot = (self.l_f * F_f - self.l_r * F_r) / self.I_z
        return (F_f + F_r) / self.m - v * r - self.l_r * r_dot, r_dot

    def jacobians(self, v: float, s: float, r: float, delta: float) -> tuple[np.ndarray, np.ndarray]:
        """(d(s', r')/d(s, r), d(s', r')/d(v, delta)): 2x2 each, at speed v [m/s]."""
        C_f, C_r, L, l_f, l_r, I_z, m = self.C_f, self.C_r, self.L, self.l_f, self.l_r, self.I_z, self.m
        # the derivatives of F_f and F_r in (s, r, v, delta)
        dF_f = C_f * np.array([-1.0 / v, -L / v, (s + L * r) / (v * v), 1.0])
        dF_r = -C_r * np.array([1.0 / v, 0.0, -s / (v * v), 0.0])
        dr_dot = (l_f * dF_f - l_r * dF_r) / I_z
        ds_dot = (dF_f + dF_r) / m - l_r * dr_dot + np.array([0.0, -v, -r, 0.0])
        rows = np.vstack([ds_dot, dr_dot])
        return rows[:, :2], rows[:, 2:]
