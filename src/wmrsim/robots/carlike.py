"""The car-like robot (``models/carlike.xml``): rear drive through an open differential, Ackermann steering.

Pseudo-velocities nu = (v, phi_dot): the forward speed of P (the rear-axle midpoint) and the rate of
the bicycle-equivalent steering angle phi. The universal command (v, omega) maps to the steering
angle phi = atan(L omega / v) (De Luca, Oriolo & Samson 1998; Rajamani, "Vehicle Dynamics and
Control", 2012, ch. 2), saturated at the steering limit and rate, with phi held near v = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

from wmrsim.dynamics.single_track import SingleTrack
from wmrsim.kinematics import Pose, Twist, steering_for_twist
from wmrsim.limits import CommandLimits
from wmrsim.tyres import TyreSpec
from wmrsim.tyres import resolve as resolve_tyres


def steering_command(L: float, limit: float, rate_limit: float, accel: float, hold: float, v: float, omega: float,
                     dt: float, phi_c: float, rate_c: float) -> tuple[float, float, float, bool]:
    """One step dt [s] of the car's command map (``CarLike.update_command``) in plain floats: the wanted
    angle atan(L omega / v) (``steering_for_twist``: held below ``hold`` [m/s]) clipped to +-``limit``
    [rad], approached from phi_c at a rate within ``rate_limit`` [rad/s] whose change is within ``accel``
    dt, braking in time. Returns (phi_c, its rate, its acceleration, limited). Comparisons stand for
    Python's min and max, which pick the same; the compiled kernel (``wmrsim.compiled``) compiles it."""
    wanted = phi_c if abs(v) < hold else math.atan(L * omega / v)  # steering_for_twist
    x = -limit if -limit > wanted else wanted  # min(max(wanted, -limit), limit)
    target = limit if limit < x else x
    error = target - phi_c
    # the fastest rate from which steps of accel * dt still stop on the target: k accel dt with
    # accel dt^2 k (k + 1) / 2 = |error| (the discrete form of sqrt(2 accel |error|))
    step = accel * dt * dt
    braking = accel * dt * 0.5 * (math.sqrt(1.0 + 8.0 * abs(error) / step) - 1.0)
    if abs(error) <= step and abs(rate_c) <= accel * dt:
        new = target  # on the target (within one step of the acceleration limit): land
    else:
        rate_wanted = math.copysign(braking if braking < rate_limit else rate_limit, error)
        change, lo, hi = rate_wanted - rate_c, -accel * dt, accel * dt
        change = lo if lo > change else change
        change = hi if hi < change else change
        x = phi_c + (rate_c + change) * dt
        x = -limit if -limit > x else x
        new = limit if limit < x else x
    rate = (new - phi_c) / dt
    return new, rate, (rate - rate_c) / dt, target != wanted or rate_limit < braking


def servo_torque(kp: float, kv: float, limit: float, set_point: float, phi: float, phi_dot: float) -> float:
    """The steering position servo's torque [N m]: kp (set point - phi) - kv phi_dot within +-``limit``
    (``CarLikeServo.input_torques``; plain floats, compiled by the kernel)."""
    torque = kp * (set_point - phi) - kv * phi_dot
    torque = -limit if -limit > torque else torque
    return limit if limit < torque else torque

from wmrsim.robots.base import (
    COULOMB_EPS,
    FRONT_AXLE,
    ROBOTS,
    SINGLE_TRACK,
    STEERING_ANGLE,
    STEERING_TORQUE,
    WHEEL_TORQUE,
    Capabilities,
    Robot,
)

#: f1tenth_gym's steering limits
STEERING_LIMIT = 0.419  # [rad]
STEERING_RATE_LIMIT = 3.2  # [rad/s]


@dataclass(frozen=True)
class CarParams:
    """Physical parameters of the car, read from the compiled MJCF.

    m total mass [kg]; I_P yaw inertia of the whole car about the vertical through P [kg m^2];
    l_r distance of the centre of mass ahead of P [m]; L wheelbase [m]; b half track [m]; r wheel
    radius [m]; I_w wheel inertia about its axle [kg m^2]; I_k yaw inertia of one front knuckle with
    its wheel about the kingpin [kg m^2]; I_s yaw inertia of the steering rack (virtual joint)
    [kg m^2]; knuckle_armature, steering_armature the joints' rotor inertias [kg m^2] (they add to
    the joint's own inertia only); wheel_damping [N m s/rad] per wheel; knuckle_damping,
    steering_damping [N m s/rad]; poly_left, poly_right the Ackermann polynomials
    delta = sum_k c_k phi^k (k = 0..4) of the equality constraints; drive_damping [N m s/rad] on the
    differential's tendon (at the mean rear rate); rear_armature [kg m^2] what each rear joint's
    armature adds to I_w (its share of the drive train's reflected rotor inertia); drive_friction [N m]
    the differential's Coulomb friction (the drive train's ``frictionloss``).
    """

    m: float
    I_P: float
    l_r: float
    L: float
    b: float
    r: float
    I_w: float
    I_k: float
    I_s: float
    knuckle_armature: float
    steering_armature: float
    wheel_damping: float
    knuckle_damping: float
    steering_damping: float
    poly_left: tuple[float, ...]
    poly_right: tuple[float, ...]
    drive_damping: float = 0.0
    rear_armature: float = 0.0
    drive_friction: float = 0.0


def _poly(c: tuple[float, ...], x: float, order: int = 0) -> float:
    """The ``order``-th derivative of sum_k c_k x^k at x."""
    total = 0.0
    for power, coefficient in _poly_terms(c, order):
        total += coefficient * x**power
    return total


def _poly_terms(c: tuple[float, ...], order: int) -> tuple[tuple[int, float], ...]:
    """The terms (power, coefficient) of the ``order``-th derivative of sum_k c_k x^k, ascending."""
    return tuple((k - order, c[k] * math.prod(range(k - order + 1, k + 1))) for k in range(order, len(c)))


@ROBOTS.register("carlike")
class CarLike(Robot):
    """F1TENTH-scale car: rear wheels on one motor through an open differential, Ackermann front axle.

    Inputs, in actuator order: ``drive`` (torque on the differential [N m]; each rear wheel gets
    half) and ``steer`` (torque on the virtual steering joint [N m]).
    """

    name = "carlike"
    model_file = "carlike.xml"
    description = "F1TENTH-scale car, 3.74 kg, L=0.33 m, track 0.28 m, r=0.05 m, open-differential rear drive"
    default_limits: ClassVar[CommandLimits] = CommandLimits(
        v_max=3.0, omega_max=3.0, a_max=2.0, alpha_max=6.0,
        max_curvature=math.tan(STEERING_LIMIT) / 0.33,
    )
    abilities = frozenset({FRONT_AXLE, SINGLE_TRACK})
    input_kinds = (WHEEL_TORQUE, STEERING_TORQUE)
    tyres = ("rear_left", "rear_right", "front_left", "front_right")
    tyre_axles = ("rear", "rear", "front", "front")
    #: f1tenth_gym's identified single-track tyres (mu, C_S per axle); C_x puts the peak at a slip ratio
    #: of 0.1, where rubber tyres peak; relaxation lengths of the order of the radius (docs/tyres.md).
    tyre_defaults = dict(model="linear", mu=1.0489, cornering_stiffness={"front": 4.718, "rear": 5.4562},
                         longitudinal_stiffness=10.0, relaxation_length=0.05, longitudinal_relaxation_length=0.025)
    #: F1TENTH class: a Velineon 3500 kV brushless motor (k_t = 60 / (2 pi 3500) N m/A) on a 7.4 V 2S pack;
    #: N, R and the current limit put f1tenth_gym's identified longitudinal limits on the DC line:
    #: no-load speed at v_max 20 m/s (N = V r / (k_t v_max)), the corner of the current limit at v_switch
    #: 7.319 m/s (R), and a_max 9.51 m/s^2 on the 3.74 kg car (current limit: 1.78 N m at the differential);
    #: a 540-size rotor (1e-6 kg m^2) and 1.5 A no-load current as friction (docs/drivetrain.md)
    drive_defaults = dict(gear_ratio=6.781, rotor_inertia=1.0e-6, torque_constant=0.0027284, resistance=0.04875,
                          voltage=7.4, current_limit=96.2, friction=0.0278, damping=0.0)
    steering_limit: ClassVar[float] = STEERING_LIMIT
    steering_rate_limit: ClassVar[float] = STEERING_RATE_LIMIT
    #: how fast the steering target's rate may change [rad/s^2]: 0.08 s from rest to full rate
    steering_accel_limit: ClassVar[float] = 40.0
    #: below this speed [m/s] the commanded curvature is undefined and the steering angle is held
    hold_speed: ClassVar[float] = 1e-3

    def __init__(self) -> None:
        super().__init__()
        self.reset_command()

    @property
    def base_height(self) -> float:
        return self.params.r

    @property
    def capabilities(self) -> Capabilities:
        p = self.params
        return Capabilities(
            can_turn_in_place=False, min_turning_radius=p.L / math.tan(self.steering_limit),
            wheelbase=p.L, steering_limit=self.steering_limit, steering_rate_limit=self.steering_rate_limit,
        )

    def single_track(self, tyres: Any) -> SingleTrack:
        """The single-track model of this car on ``tyres`` (None or ``coulomb``: the default linear tyres)."""
        if tyres is None or not tyres.slip:
            tyres = resolve_tyres(TyreSpec(), self.tyre_defaults)
        p = self.params
        return SingleTrack.from_car(p.m, p.I_P, p.L, p.l_r, tyres.mu, tyres.cornering_stiffness.front,
                                    tyres.cornering_stiffness.rear)

    # ----- binding ----------------------------------------------------------------------------
    def _bind_robot(self, model: mujoco.MjModel) -> None:
        p = self.prefix

        def dof(name: str) -> int:
            return int(model.joint(p + name).dofadr[0])

        self.rear_dofs = np.array([dof("rear_left"), dof("rear_right")])
        self.front_dofs = np.array([dof("front_left"), dof("front_right")])
        self.knuckle_dofs = np.array([dof("steer_left"), dof("steer_right")])
        self.steer_dof = dof("steering")
        self.steer_qpos = int(model.joint(p + "steering").qposadr[0])
        self.knuckle_qpos = np.array([model.joint(p + n).qposadr[0] for n in ("steer_left", "steer_right")])
        self.wheel_qpos = np.array([model.joint(p + n).qposadr[0]
                                    for n in ("rear_left", "rear_right", "front_left", "front_right")])
        drive, steer = model.actuator(p + "drive").id, model.actuator(p + "steer").id
        self.actuator_ids = np.array([drive, steer])
        self._B = np.zeros((model.nv, model.nu))
        self._B[self.rear_dofs, drive] = 0.5 * model.actuator_gear[drive, 0]  # the open differential's split
        self._B[self.steer_dof, steer] = model.actuator_gear[steer, 0]  # a torque motor's (not a servo's)
        self._limits = np.array(model.actuator_ctrlrange[self.actuator_ids])
        self.params = self._extract_params(model)
        self._bind_sparse()

    def _extract_params(self, model: mujoco.MjModel) -> CarParams:
        data = self._at_identity(model)
        mujoco.mj_comPos(model, data)
        p = self.prefix
        origin = data.xpos[self.base_body_id]
        bodies = [b for b in range(model.nbody) if self._in_subtree(model, b)]
        m = float(sum(model.body_mass[b] for b in bodies))
        com = sum(model.body_mass[b] * data.xipos[b] for b in bodies) / m - origin

        def yaw_inertia(b: int, about: np.ndarray) -> float:
            rot = data.ximat[b].reshape(3, 3)
            offset = data.xipos[b] - about
            return float((rot @ np.diag(model.body_inertia[b]) @ rot.T)[2, 2]
                         + model.body_mass[b] * (offset[0] ** 2 + offset[1] ** 2))

        I_P = sum(yaw_inertia(b, origin) for b in bodies)
        knuckle = model.body(p + "knuckle_left").id
        front = model.body(p + "front_left").id
        kingpin = data.xpos[knuckle]
        rack = model.body(p + "steering_rack").id
        rear_left = model.body(p + "rear_left").id
        rear_right = model.body(p + "rear_right").id
        wheel_axis = np.array([0.0, 1.0, 0.0])
        wheel_rot = data.ximat[rear_left].reshape(3, 3)
        I_w = float(wheel_axis @ wheel_rot @ np.diag(model.body_inertia[rear_left]) @ wheel_rot.T @ wheel_axis
                    + model.dof_armature[self.front_dofs[0]])
        I_k = yaw_inertia(knuckle, kingpin) + yaw_inertia(front, kingpin)
        I_s = yaw_inertia(rack, data.xpos[rack])
        polys = []
        for side in ("left", "right"):
            eq = model.equality(p + f"ackermann_{side}").id
            polys.append(tuple(float(c) for c in model.eq_data[eq, :5]))
        return CarParams(
            m=m, I_P=float(I_P), l_r=float(com[0]),
            L=float(kingpin[0] - origin[0]),
            b=float(abs(data.xpos[rear_left][1] - data.xpos[rear_right][1]) / 2.0),
            r=float(model.geom(p + "rear_left").size[0]),
            I_w=I_w, I_k=float(I_k), I_s=float(I_s),
            knuckle_armature=float(model.dof_armature[self.knuckle_dofs[0]]),
            steering_armature=float(model.dof_armature[self.steer_dof]),
            wheel_damping=float(model.dof_damping[self.rear_dofs[0]]),
            knuckle_damping=float(model.dof_damping[self.knuckle_dofs[0]]),
            steering_damping=float(model.dof_damping[self.steer_dof]),
            poly_left=polys[0], poly_right=polys[1],
            drive_damping=float(model.tendon_damping[model.actuator_trnid[self.actuator_ids[0], 0]]),
            rear_armature=float(model.dof_armature[self.rear_dofs[0]] - model.dof_armature[self.front_dofs[0]]),
            drive_friction=float(model.tendon_frictionloss[model.actuator_trnid[self.actuator_ids[0], 0]]),
        )

    # ----- model error ------------------------------------------------------------------------
    def model_parameters(self) -> dict[str, float]:
        p = self.params
        return {"mass": p.m, "yaw_inertia": p.I_P, "com_offset": p.l_r, "wheel_radius": p.r, "track": 2.0 * p.b,
                "wheelbase": p.L, "friction": p.wheel_damping}

    def _wheel_geoms(self, model: mujoco.MjModel) -> list[int]:
        return [model.geom(self.prefix + w).id for w in ("rear_left", "rear_right", "front_left", "front_right")]

    def _track_bodies(self, model: mujoco.MjModel) -> list[int]:
        return [model.body(self.prefix + b).id for b in ("rear_left", "rear_right", "knuckle_left", "knuckle_right")]

    def _wheelbase_bodies(self, model: mujoco.MjModel) -> list[int]:
        return [model.body(self.prefix + b).id for b in ("steering_rack", "knuckle_left", "knuckle_right")]

    # ----- readout ----------------------------------------------------------------------------
    def steering_angle(self, data: mujoco.MjData) -> float:
        """The virtual (bicycle) steering angle phi [rad]."""
        return float(data.qpos[self.steer_qpos])

    def knuckle_angles(self, data: mujoco.MjData) -> tuple[float, float]:
        """The front wheels' steering angles (left, right) [rad]."""
        left, right = data.qpos[self.knuckle_qpos]
        return float(left), float(right)

    def encoder_angles(self, data: mujoco.MjData) -> np.ndarray:
        """Rear wheel angles (left, right) [rad]: the encoders sit on the driven axle."""
        return data.qpos[self.wheel_qpos[:2]].copy()

    def steering_reading(self, data: mujoco.MjData) -> float:
        """The bicycle steering angle phi [rad] (a potentiometer on the steering)."""
        return self.steering_angle(data)

    def odometry_increment(self, wheel_increments: np.ndarray, steering: float | None) -> tuple[float, float]:
        """ds = r (dL + dR) / 2 of the rear-axle midpoint P, dtheta = ds tan(phi) / L (the bicycle)."""
        ds = 0.5 * self.params.r * float(wheel_increments[0] + wheel_increments[1])
        return ds, ds * math.tan(steering or 0.0) / self.params.L

    def actuator_rates(self, qvel: np.ndarray) -> np.ndarray:
        """(differential rate = mean rear-wheel rate [rad/s], steering rate [rad/s])."""
        return np.array([0.5 * (qvel[self.rear_dofs[0]] + qvel[self.rear_dofs[1]]), qvel[self.steer_dof]])

    @property
    def actuator_dofs(self) -> np.ndarray:
        """The dof of each input: rear-left for the drive (the differential drives both), the steering joint."""
        return np.array([self.rear_dofs[0], self.steer_dof])

    @property
    def input_limits(self) -> np.ndarray:
        return self._limits

    def input_map(self) -> np.ndarray:
        return self._B

    # ----- the maps S(q), S_dot nu ----------------------------------------------------------------
    def _front_factors(self, phi: float) -> tuple[np.ndarray, np.ndarray]:
        """Per front wheel (left, right): its rolling rate per unit v times r, and d/dphi of it.

        A front wheel at (L, +-b) moves at v (1 -+ c tan phi, tan phi) (c = b / L); its rolling rate
        is the component along its heading delta: v ((1 -+ c t) cos delta + t sin delta) / r.
        """
        left, right, dleft, dright = self._front_factors_flat(phi)
        return np.array([left, right]), np.array([dleft, dright])

    def _front_factors_flat(self, phi: float, polys: tuple[float, ...] | None = None) -> tuple[float, float, float, float]:
        """:meth:`_front_factors` as (left, right, d left/dphi, d right/dphi); ``polys``:
        :meth:`_knuckle_polys` at phi if already evaluated."""
        p = self.params
        t, dt = math.tan(phi), 1.0 + math.tan(phi) ** 2
        c = p.b / p.L
        left0, left1, _, right0, right1, _ = polys or self._knuckle_polys(phi)
        out = []
        for sign, delta, ddelta in ((-1.0, left0, left1), (1.0, right0, right1)):
            along = 1.0 + sign * c * t
            out.append((along * math.cos(delta) + t * math.sin(delta),
                        (sign * c * math.cos(delta) + math.sin(delta)) * dt
                        + (-along * math.sin(delta) + t * math.cos(delta)) * ddelta))
        return out[0][0], out[1][0], out[0][1], out[1][1]

    def velocity_map(self, data: mujoco.MjData, pose: Pose | None = None) -> np.ndarray:
        """S over qvel for nu = (v, phi_dot), the kinematic car's g1, g2 extended by every joint.

        Base: (v cos theta, v sin theta) and yaw rate v tan(phi) / L; rear wheels (v -+ b omega) / r;
        front wheels as :meth:`_front_factors`; steering joint phi_dot; knuckles delta_i'(phi) phi_dot
        (the derivative of the equality constraints' polynomials, so S nu satisfies them exactly).
        """
        p = self.params
        theta = (pose or self.pose(data)).theta
        phi = self.steering_angle(data)
        t = math.tan(phi)
        S = np.zeros((self.nv, 2))
        d = self.free_dof
        S[d, 0], S[d + 1, 0], S[d + 5, 0] = math.cos(theta), math.sin(theta), t / p.L
        S[self.rear_dofs, 0] = (1.0 - p.b * t / p.L) / p.r, (1.0 + p.b * t / p.L) / p.r
        front, _ = self._front_factors(phi)
        S[self.front_dofs, 0] = front / p.r
        S[self.steer_dof, 1] = 1.0
        S[self.knuckle_dofs, 1] = _poly(p.poly_left, phi, 1), _poly(p.poly_right, phi, 1)
        return S

    def velocity_map_rate(self, data: mujoco.MjData, nu: np.ndarray, pose: Pose | None = None) -> np.ndarray:
        """S_dot nu: theta' = v tan(phi) / L turns the base velocity; phi' changes every phi-dependent row."""
        p = self.params
        theta = (pose or self.pose(data)).theta
        phi = self.steering_angle(data)
        v, phi_dot = nu[0], nu[1]
        t, sec2 = math.tan(phi), 1.0 + math.tan(phi) ** 2
        omega = v * t / p.L
        rate = np.zeros(self.nv)
        d = self.free_dof
        rate[d], rate[d + 1] = -v * omega * math.sin(theta), v * omega * math.cos(theta)
        rate[d + 5] = v * sec2 * phi_dot / p.L
        rate[self.rear_dofs] = -p.b * sec2 * phi_dot * v / (p.L * p.r), p.b * sec2 * phi_dot * v / (p.L * p.r)
        _, dfront = self._front_factors(phi)
        rate[self.front_dofs] = v * phi_dot * dfront / p.r
        rate[self.knuckle_dofs] = (_poly(p.poly_left, phi, 2) * phi_dot**2, _poly(p.poly_right, phi, 2) * phi_dot**2)
        return rate

    def _knuckle_polys(self, phi: float) -> tuple[float, float, float, float, float, float]:
        """The Ackermann polynomials at phi: (left, left', left'', right, right', right''), each as
        :func:`_poly` computes it (same terms, same order), with the powers of phi formed once."""
        powers = [phi**k for k in range(self._poly_degree + 1)]
        out = []
        for terms in self._poly_terms:
            total = 0.0
            for power, coefficient in terms:
                total += coefficient * powers[power]
            out.append(total)
        return tuple(out)

    # ----- the maps as plain floats (the closed loop's hot path; same arithmetic as above) ----
    def _bind_sparse(self) -> None:
        """Positions of each joint's dof in :attr:`map_dofs` (ascending dofs)."""
        d = self.free_dof
        named = {"x": d, "y": d + 1, "yaw": d + 5, "rear_left": self.rear_dofs[0], "rear_right": self.rear_dofs[1],
                 "front_left": self.front_dofs[0], "front_right": self.front_dofs[1], "steer": self.steer_dof,
                 "knuckle_left": self.knuckle_dofs[0], "knuckle_right": self.knuckle_dofs[1]}
        self._map_dofs = tuple(sorted(int(k) for k in named.values()))
        p = self.params
        self._poly_terms = [_poly_terms(poly, order) for poly in (p.poly_left, p.poly_right) for order in (0, 1, 2)]
        self._poly_degree = max(len(p.poly_left), len(p.poly_right)) - 1
        self._rear_dof_ints = (int(self.rear_dofs[0]), int(self.rear_dofs[1]))
        #: each named dof's position in map_dofs, in the order of ``named``
        self._positions = tuple(self._map_dofs.index(int(dof)) for dof in named.values())

    @property
    def map_dofs(self) -> tuple[int, ...]:
        return self._map_dofs

    def sparse_maps(self, data: mujoco.MjData, q: list[float], theta: float, nu: tuple[float, float]
                    ) -> tuple[list[float], list[float], list[float]]:
        p = self.params
        L, b, r = p.L, p.b, p.r
        x, y, yaw, rear_left, rear_right, front_left, front_right, steer, knuckle_left, knuckle_right = self._positions
        phi = q[self.steer_qpos]
        t = math.tan(phi)
        sec2 = 1.0 + math.tan(phi) ** 2
        c, s = math.cos(theta), math.sin(theta)
        polys = self._knuckle_polys(phi)
        front_l, front_r, dfront_l, dfront_r = self._front_factors_flat(phi, polys)
        n = len(self._map_dofs)
        col0, col1, rate = [0.0] * n, [0.0] * n, [0.0] * n
        col0[x], col0[y], col0[yaw] = c, s, t / L
        col0[rear_left], col0[rear_right] = (1.0 - b * t / L) / r, (1.0 + b * t / L) / r
        col0[front_left], col0[front_right] = front_l / r, front_r / r
        col1[steer] = 1.0
        col1[knuckle_left], col1[knuckle_right] = polys[1], polys[4]
        v, phi_dot = nu
        omega = v * t / L
        rate[x], rate[y] = -v * omega * s, v * omega * c
        rate[yaw] = v * sec2 * phi_dot / L
        rear = b * sec2 * phi_dot * v / (L * r)
        rate[rear_left], rate[rear_right] = -rear, rear
        rate[front_left] = v * phi_dot * dfront_l / r
        rate[front_right] = v * phi_dot * dfront_r / r
        rate[knuckle_left] = polys[2] * phi_dot**2
        rate[knuckle_right] = polys[5] * phi_dot**2
        return col0, col1, rate

    def measured_nu(self, data: mujoco.MjData, qd: list[float], v: float, omega: float) -> tuple[float, float]:
        return v, qd[self.steer_dof]

    def nu_target(self, v: float, omega: float, dv: float, domega: float) -> tuple[float, float, float, float]:
        return v, self._phi_rate_c, dv, self._phi_accel_c

    def angle_target(self, data: mujoco.MjData, q: list[float]) -> tuple[int, float, float]:
        return 1, self._phi_c, q[self.steer_qpos]

    def rates(self, qd: list[float]) -> list[float]:
        rear_left, rear_right = self._rear_dof_ints
        return [0.5 * (qd[rear_left] + qd[rear_right]), qd[self.steer_dof]]

    def steering_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[tuple[int, ...], ...]]:
        """:meth:`update_command`, :meth:`sparse_maps`, :meth:`rates` (and a servo's
        :meth:`input_torques`) as tables for the compiled kernel's steering branch (``wmrsim.compiled``).

        (F, P, I, rate_dofs): F the floats L, b, r [m], steering_limit [rad], steering_rate_limit
        [rad/s], steering_accel_limit [rad/s^2], hold_speed [m/s], servo_kp [N m/rad], servo_kv
        [N m s/rad], servo_torque [N m] (zeros without a servo); P (6, n) the coefficients of the
        Ackermann polynomials (left, left', left'', right, right', right'') by ascending power of phi,
        the terms of :meth:`_knuckle_polys`; I the ints: the positions in :attr:`map_dofs` of x, y,
        yaw, rear_left, rear_right, front_left, front_right, steer, knuckle_left, knuckle_right, then
        steer_qpos, steer_dof, the number of terms of each polynomial (6), and 1 where input 1 is a
        position servo's set point (else 0); rate_dofs as :meth:`Robot.sparse_coefficients`. The
        kernel checks them against these methods before use.
        """
        p = self.params
        F = np.array([p.L, p.b, p.r, self.steering_limit, self.steering_rate_limit, self.steering_accel_limit,
                      self.hold_speed, 0.0, 0.0, 0.0])
        P = np.zeros((6, self._poly_degree + 1))
        counts = []
        for j, terms in enumerate(self._poly_terms):
            for e, (power, coefficient) in enumerate(terms):
                if power != e:  # the kernel sums the terms by ascending power from phi^0
                    raise ValueError(f"polynomial {j}: term {e} has power {power}")
                P[j, e] = coefficient
            counts.append(len(terms))
        I = np.array([*self._positions, self.steer_qpos, self.steer_dof, *counts, 0], dtype=np.int64)
        rear_left, rear_right = self._rear_dof_ints
        return F, P, I, ((rear_left, rear_right), (int(self.steer_dof),))

    def command_state(self) -> tuple[float, float, float]:
        """The command map's state: phi_c [rad], its rate [rad/s] and acceleration [rad/s^2]."""
        return self._phi_c, self._phi_rate_c, self._phi_accel_c

    def set_command_state(self, phi_c: float, rate: float, accel: float) -> None:
        """Set :meth:`command_state` (the compiled kernel hands it back after each control period)."""
        self._phi_c, self._phi_rate_c, self._phi_accel_c = phi_c, rate, accel

    def reduced_model(self, data: mujoco.MjData, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closed-form longitudinal/steering model (Mbar, Vbar nu + Fbar, Bbar) at steering angle phi.

        Kinetic energy with nu = (v, phi_dot), t = tan(phi), omega = v t / L:
          the rigid car (m, I_P about P, centre of mass l_r ahead): 1/2 (m v^2 + I_P omega^2)
          (the centre of mass moves at (v, l_r omega): m (v^2 + l_r^2 omega^2) / 2 + I_com omega^2 / 2);
          wheel spin: 1/2 I_w sum_i rate_i^2 with the rates of S(q);
          knuckles and rack turning relative to the chassis: 1/2 I_k sum_i (delta_i' phi_dot)^2
          + I_k omega sum_i delta_i' phi_dot + 1/2 I_s phi_dot^2 + I_s omega phi_dot, plus the
          joints' armatures on their own rates only: 1/2 a_k sum_i (delta_i' phi_dot)^2 + 1/2 a_s phi_dot^2
          (I_w includes the front joints'; the rear ones add rear_armature, the drive train's rotor).
        Fbar: the viscous friction of every joint (and of the differential) projected with S. Bbar = [[1/r, 0], [0, 1]].
        It leaves out the Coriolis and centripetal terms (those of Mbar changing with phi and of the
        base turning): zero when the steering is still and the car drives straight, but not small
        elsewhere: over |v| <= 2 m/s, |phi_dot| <= 2 rad/s, |phi| <= 0.4 rad they reach 2.3 N on the
        v row (about 0.6 m/s^2) and 0.003 N m on the steering row (measured against MuJoCo).
        """
        p = self.params
        phi = self.steering_angle(data)
        v, phi_dot = float(nu[0]), float(nu[1])
        t = math.tan(phi)
        k_omega = t / p.L  # omega per unit v
        rear = np.array([(1.0 - p.b * t / p.L) / p.r, (1.0 + p.b * t / p.L) / p.r])
        front, _ = self._front_factors(phi)
        front = front / p.r
        dk = np.array([_poly(p.poly_left, phi, 1), _poly(p.poly_right, phi, 1)])
        wheel_sq = float(np.sum(rear**2) + np.sum(front**2))
        m_vv = p.m + p.I_P * k_omega**2 + p.I_w * wheel_sq + p.rear_armature * float(np.sum(rear**2))
        m_vp = (p.I_k * float(np.sum(dk)) + p.I_s) * k_omega
        m_pp = (p.I_k + p.knuckle_armature) * float(np.sum(dk**2)) + p.I_s + p.steering_armature
        Mbar = np.array([[m_vv, m_vp], [m_vp, m_pp]])
        friction = np.array([
            p.wheel_damping * wheel_sq * v + p.drive_damping * v / p.r**2,
            (p.knuckle_damping * float(np.sum(dk**2)) + p.steering_damping) * phi_dot,
        ])
        Bbar = np.array([[1.0 / p.r, 0.0], [0.0, 1.0]])
        return Mbar, friction, Bbar

    # ----- identification: the longitudinal model --------------------------------------------
    regressor_names_units = (("mass", "kg"), ("friction_v", "N s/m"), ("coulomb_friction", "N m"))

    def _wheel_sq(self, phi: float) -> float:
        """Sum of the squared wheel rates per unit v [1/m^2] at steering angle phi."""
        p = self.params
        t = math.tan(phi)
        rear = np.array([(1.0 - p.b * t / p.L) / p.r, (1.0 + p.b * t / p.L) / p.r])
        front = self._front_factors(phi)[0] / p.r
        return float(np.sum(rear**2) + np.sum(front**2))

    def regressor(self, data: mujoco.MjData, nu: np.ndarray, nu_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The longitudinal model, linear in theta = (M_v, c_v): the effective mass m_vv(0) [kg]
        and the wheels' viscous friction c w(0) [N s/m] at phi = 0 (w(phi): :meth:`_wheel_sq`):
          row v:   v_dot theta_1 + v (w(phi) / w(0)) theta_2 + s / r theta_3 + rest_v
        with the differential's Coulomb friction theta_3 [N m] at its measured rate v / r
        (s = (v / r) / sqrt((v / r)^2 + eps^2)),
        with rest_v = (m_vv(phi) - m_vv(0)) v_dot + m_vp phi_ddot from the closed form
        (:meth:`reduced_model`), and the steering row taken whole from the closed form. Driving
        straight (phi = 0) rest_v vanishes, which is where ``wmrsim identify`` excites the car.
        """
        Mbar, friction, _ = self.reduced_model(data, nu)
        phi = self.steering_angle(data)
        w0, w = self._wheel_sq(0.0), self._wheel_sq(phi)
        m_vv0 = self._mass_straight()
        v = float(nu[0])
        rate = v / self.params.r
        Y = np.array([[float(nu_dot[0]), v * w / w0, rate / math.sqrt(rate * rate + COULOMB_EPS**2) / self.params.r],
                      [0.0, 0.0, 0.0]])
        rest = np.array([(Mbar[0, 0] - m_vv0) * nu_dot[0] + Mbar[0, 1] * nu_dot[1],
                         Mbar[1, 0] * nu_dot[0] + Mbar[1, 1] * nu_dot[1] + friction[1]])
        return Y, rest

    def regressor_truth(self) -> dict[str, float]:
        w0 = self._wheel_sq(0.0)
        return {"mass": self._mass_straight(), "friction_v": self.params.wheel_damping * w0,
                "coulomb_friction": self.params.drive_friction}

    def _mass_straight(self) -> float:
        """The effective mass m_vv at phi = 0 [kg]: m + I_w w(0) + the rear armature's 2 / r^2."""
        p = self.params
        return p.m + p.I_w * self._wheel_sq(0.0) + 2.0 * p.rear_armature / p.r**2

    # ----- the command: (v, omega) -> (v, phi) -----------------------------------------------
    def reset_command(self) -> None:
        self._phi_c = 0.0
        self._phi_rate_c = 0.0
        self._phi_accel_c = 0.0

    def update_command(self, command: Twist, dt: float) -> bool:
        """Map (v_c, omega_c) to the steering target phi_c, limited in angle and in rate; True if limited.

        phi = atan(L omega / v) (:func:`wmrsim.kinematics.steering_for_twist`, held near v = 0),
        clipped to +-steering_limit. phi_c moves toward it at most at steering_rate_limit, with its
        rate changing by at most steering_accel_limit * dt per step and braking in time (the
        discrete form of rate <= sqrt(2 a |error|)), so it stops on the target: a target the steering
        servo can follow, with a bounded feed-forward phi_c''. Saturated: the angle or the rate
        limit acted.
        """
        L = self.params.L if self._bound else 0.33
        self._phi_c, self._phi_rate_c, self._phi_accel_c, limited = steering_command(
            L, self.steering_limit, self.steering_rate_limit, self.steering_accel_limit, self.hold_speed,
            command.v, command.omega, dt, self._phi_c, self._phi_rate_c)
        return limited

    @property
    def steering_target(self) -> float:
        """The current steering target phi_c [rad] of the command mapping."""
        return self._phi_c

    def velocity_target(self, command: Twist, command_rate: Twist) -> tuple[np.ndarray, np.ndarray]:
        """nu_c = (v_c, phi_dot_c) and its rate (v_c', phi_ddot_c) (bounded by steering_accel_limit)."""
        return np.array([command.v, self._phi_rate_c]), np.array([command_rate.v, self._phi_accel_c])

    def position_target(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([1]), np.array([self._phi_c])

    def positions(self, data: mujoco.MjData) -> np.ndarray:
        return np.array([self.steering_angle(data)])

    def pseudo_velocity(self, data: mujoco.MjData, twist: Twist) -> np.ndarray:
        return np.array([twist.v, data.qvel[self.steer_dof]])

    def kinematic_pseudo_velocity(self, command: Twist) -> np.ndarray:
        return np.array([command.v, self._phi_rate_c])

    def kinematic_twist(self, command: Twist) -> Twist:
        """The kinematic car at the mapped steering angle: omega = v tan(phi_c) / L."""
        return Twist(command.v, command.v * math.tan(self._phi_c) / self.params.L)

    # ----- state setting ------------------------------------------------------------------------
    def set_steering(self, data: mujoco.MjData, phi: float) -> None:
        """Put the steering joint at phi [rad] and the knuckles where the Ackermann polynomials put them."""
        p = self.params
        data.qpos[self.steer_qpos] = phi
        data.qpos[self.knuckle_qpos] = _poly(p.poly_left, phi), _poly(p.poly_right, phi)

    def set_twist(self, data: mujoco.MjData, twist: Twist) -> None:
        """Roll at speed v with the steering that realises omega (held still): qvel = S (v, 0)."""
        if abs(twist.v) >= self.hold_speed:
            self.set_steering(data, steering_for_twist(twist.v, twist.omega, wheelbase=self.params.L, previous=0.0))
        data.qvel[:] = self.velocity_map(data) @ np.array([twist.v, 0.0])

    def set_kinematic_state(self, data: mujoco.MjData, pose: Pose, twist: Twist, dt: float) -> None:
        """As the base class, with the steering at the mapped angle phi_c and the wheels rolling."""
        nu = np.array([twist.v, self._phi_rate_c])
        qvel = self.velocity_map(data) @ nu
        mujoco.mj_integratePos(self._model, data.qpos, qvel, dt)
        self.set_steering(data, self._phi_c)
        a = self.free_qpos
        data.qpos[a : a + 3] = (pose.x, pose.y, self.base_height)
        half = 0.5 * pose.theta
        data.qpos[a + 3 : a + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        data.qvel[:] = qvel


@ROBOTS.register("carlike_servo")
class CarLikeServo(CarLike):
    """The same car with the steering on a position servo (what an RC car has) instead of a motor.

    The ``steer`` input is the servo's set point phi_c [rad] (ctrlrange +-0.419); the servo applies
    kp (phi_c - phi) - kv phi_dot, at most 0.5 N m (MuJoCo's ``position`` actuator). Inner loops pass
    the set point through (``servo_inputs``) and compute the drive torque alone; the trajectory
    records the servo's torque, so effort, peak_torque and energy stay in N m.
    """

    name = "carlike_servo"
    description = "the F1TENTH-scale car with a position servo on the steering (kp 2 N m/rad, kv 0.08 N m s/rad)"
    input_kinds = (WHEEL_TORQUE, STEERING_ANGLE)
    servo_kp: ClassVar[float] = 2.0  # [N m/rad]: natural frequency about 46 rad/s on the steering's inertia
    servo_kv: ClassVar[float] = 0.08  # [N m s/rad]: about critically damped
    servo_torque: ClassVar[float] = 0.5  # [N m]

    def mjcf_model(self) -> mujoco.MjSpec:
        spec = super().mjcf_model()
        spec.delete(spec.actuator("steer"))
        servo = spec.add_actuator(name="steer", target="steering", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                                  ctrlrange=[-self.steering_limit, self.steering_limit],
                                  forcerange=[-self.servo_torque, self.servo_torque])
        servo.set_to_position(kp=self.servo_kp, kv=self.servo_kv)
        return spec

    def servo_inputs(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([1]), np.array([self._phi_c])

    def steering_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[tuple[int, ...], ...]]:
        """As :meth:`CarLike.steering_coefficients`, with the servo's kp, kv and torque limit and input 1 its set point."""
        F, P, I, rate_dofs = super().steering_coefficients()
        F[7:10] = self.servo_kp, self.servo_kv, self.servo_torque
        I[-1] = 1
        return F, P, I, rate_dofs

    def input_torques(self, data: mujoco.MjData, inputs: np.ndarray) -> np.ndarray:
        out = inputs.copy()
        out[1] = servo_torque(self.servo_kp, self.servo_kv, self.servo_torque, float(inputs[1]),
                              float(self.steering_angle(data)), float(data.qvel[self.steer_dof]))
        return out

    def torque_limits(self, input_limits: np.ndarray) -> np.ndarray:
        out = input_limits.copy()
        out[1] = (-self.servo_torque, self.servo_torque)
        return out


__all__ = ["CarLike", "CarLikeServo", "CarParams", "STEERING_LIMIT", "STEERING_RATE_LIMIT", "servo_torque",
           "steering_command"]
