"""Tyre forces from wheel slip: the ``tyres`` section of a scenario (docs/tyres.md).

MuJoCo's contact friction is a soft velocity constraint: below the friction cone it acts as a stiff
damper, so a car on it corners like a kinematic model until a tyre suddenly lets go. With a slip
model the tyre contacts carry no friction of their own (``condim 1``): MuJoCo keeps the normal
force F_z [N] (a contact sensor per tyre reads its floor contacts'), and :func:`tyre_step` supplies the longitudinal
and lateral forces at each contact point, applied to the wheel's body (``xfrc_applied``) before the
physics step, so the wheel's spin feels the reaction torque F_x r.

Slip (Pacejka, "Tyre and Vehicle Dynamics", 3rd ed. 2012, ch. 7, the transient single contact
point model): the contact point's deflections u (along the wheel) and v (across it) [m] follow

    du/dt + |V_cx| u / sigma_kappa = -V_sx,    dv/dt + |V_cx| v / sigma_alpha = -V_sy,

with V_cx the wheel centre's forward speed and (V_sx, V_sy) the slip velocity of the wheel's material
at the contact point [m/s]; the transient slips are kappa' = u / sigma_kappa and
alpha' = atan(v / sigma_alpha). In steady state they are the slip ratio kappa = -V_sx / |V_cx| and
the slip angle tan(alpha) = -V_sy / |V_cx|; at standstill they are a spring of stiffness
C F_z / sigma, so nothing divides by the speed, and a parked car does not creep. Below the speed
``low_speed`` a damping k F_z (1 + cos(pi |V_cx| / low_speed)) / 2 [N s/m] against the slip
velocity is blended in (the book's low-speed damping of the transient model), which the spring
alone lacks. The deflections are integrated exactly over the step with the velocities held.

Models (F_z per tyre, mu scaled by the floor's grip: the tyre geom's sliding friction, which
``surface`` and its patches set, 1 nominally):

- ``linear``: F_x = mu C_x F_z kappa', F_y = mu C_S F_z alpha', limited to the friction circle
  mu F_z (the single-track model's tyre: Althoff et al., "CommonRoad: Vehicle Models", 2020;
  f1tenth_gym). C_S [1/rad] and C_x [-] are normalised by the load (and by mu).
- ``pacejka``: the Magic Formula D sin(C atan(B s - E (B s - atan(B s)))) in each direction
  (Pacejka 2012, ch. 4), D = mu F_z (1 + p_D (F_z - F_z0) / F_z0) (load sensitivity), B from the
  same slope at zero slip as ``linear`` (B C D = mu C F_z at the nominal load F_z0), combined slip
  by the normalised slip vector (B_x kappa', B_y tan alpha').
- ``coulomb``: MuJoCo's own contact friction (no layer), the model before slip.

The step function works on plain arrays so that numba compiles it unchanged: the Python path and
the compiled kernel (``wmrsim.compiled``) call the same :func:`tyre_step`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

#: the arena's gravity [m/s^2]: the nominal load of a tyre is its share of m g
GRAVITY = 9.81


class TyreModel(str, Enum):
    coulomb = "coulomb"
    linear = "linear"
    pacejka = "pacejka"


_LINEAR, _PACEJKA = 1.0, 2.0


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Axles(_Spec):
    """A value per axle (the robot's ``tyre_axles`` say which tyre is on which); one left out is the robot's."""

    front: float | None = Field(None, gt=0)
    rear: float | None = Field(None, gt=0)


class TyreSpec(_Spec):
    """``tyres``: the tyre model and its parameters; every field left out is the robot's default."""

    model: TyreModel | None = Field(None, description="coulomb, linear or pacejka")
    mu: float | None = Field(None, gt=0, description="peak friction coefficient [-] on a grip-1 floor")
    cornering_stiffness: Axles | None = Field(
        None, description="C_S [1/rad], normalised by mu F_z: one value, or {front, rear}")
    longitudinal_stiffness: float | None = Field(None, gt=0, description="C_x [-], normalised by mu F_z")
    relaxation_length: float | None = Field(None, gt=0, description="lateral sigma_alpha [m]")
    longitudinal_relaxation_length: float | None = Field(None, gt=0, description="sigma_kappa [m]")
    low_speed: float | None = Field(None, gt=0, description="below it the low-speed damping acts [m/s]")
    low_speed_damping: float | None = Field(None, ge=0, description="k: the damping k F_z [N s/m] at rest [s/m]")
    shape: tuple[float, float] | None = Field(None, description="pacejka C_x, C_y [-]")
    curvature: tuple[float, float] | None = Field(None, description="pacejka E_x, E_y [-], each <= 1")
    load_sensitivity: float | None = Field(None, le=0.0, gt=-1.0, description="pacejka p_D [-]")

    @field_validator("cornering_stiffness", mode="before")
    @classmethod
    def _one_for_both(cls, value: Any) -> Any:
        """One number is both axles' value."""
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return {"front": value, "rear": value}
        return value


@dataclass(frozen=True)
class Tyres:
    """Resolved tyre parameters (every field set): see :class:`TyreSpec` for the units."""

    model: TyreModel
    mu: float
    cornering_stiffness: Axles
    longitudinal_stiffness: float
    relaxation_length: float
    longitudinal_relaxation_length: float
    low_speed: float
    low_speed_damping: float
    shape: tuple[float, float]
    curvature: tuple[float, float]
    load_sensitivity: float

    @property
    def slip(self) -> bool:
        """Whether a slip model replaces MuJoCo's contact friction."""
        return self.model is not TyreModel.coulomb

    def as_dict(self) -> dict[str, Any]:
        return {"model": self.model.value, "mu": self.mu,
                "cornering_stiffness": {"front": self.cornering_stiffness.front,
                                        "rear": self.cornering_stiffness.rear},
                "longitudinal_stiffness": self.longitudinal_stiffness,
                "relaxation_length": self.relaxation_length,
                "longitudinal_relaxation_length": self.longitudinal_relaxation_length,
                "low_speed": self.low_speed, "low_speed_damping": self.low_speed_damping,
                "shape": list(self.shape), "curvature": list(self.curvature),
                "load_sensitivity": self.load_sensitivity}


#: parameters every robot shares unless it says otherwise: Pacejka's typical shape factors
#: (C_x 1.65, C_y 1.3; 2012, ch. 4), curvature factors below 1, a load sensitivity of -0.1
COMMON = dict(model=TyreModel.coulomb, low_speed=0.5, low_speed_damping=2.0, shape=(1.65, 1.3),
              curvature=(0.0, -1.0), load_sensitivity=-0.1)


def resolve(spec: TyreSpec, defaults: dict[str, Any]) -> Tyres:
    """The scenario's ``tyres`` over the robot's defaults (``Robot.tyre_defaults``) over :data:`COMMON`."""
    values = {**COMMON, **defaults, **spec.model_dump(exclude_none=True)}

    def axles(value: Any) -> dict[str, float | None]:
        if isinstance(value, (int, float)):
            return {"front": float(value), "rear": float(value)}
        return dict(value)

    given = {k: v for k, v in axles(values["cornering_stiffness"]).items() if v is not None}
    values["cornering_stiffness"] = Axles(**{**axles(defaults.get("cornering_stiffness", given)), **given})
    values["model"] = TyreModel(values["model"])
    return Tyres(**{k: values[k] for k in Tyres.__dataclass_fields__})


def problems(tyres: Tyres) -> list[tuple[str, str]]:
    """What makes these parameters impossible, as (key, message)."""
    out = []
    for i, (axis, e) in enumerate(zip("xy", tyres.curvature)):
        if e > 1.0:
            out.append(("tyres.curvature", f"E_{axis} must be at most 1 (the Magic Formula loses its peak), got {e}"))
    for axis, c in zip("xy", tyres.shape):
        if not 1.0 <= c < 2.0:
            out.append(("tyres.shape", f"C_{axis} must be in [1, 2) for a force curve with one peak, got {c}"))
    return out


# ---- the per-step law, on plain arrays (numba compiles it as it stands) -----------------------------
# columns of the parameter table, one row per tyre
(P_BODY, P_AXIS_JOINT, P_LOAD_SENSOR, P_GEOM, P_RADIUS, P_MU, P_C_ALPHA, P_C_KAPPA, P_SIGMA_ALPHA, P_SIGMA_KAPPA,
 P_MODEL, P_SHAPE_X, P_SHAPE_Y, P_CURVE_X, P_CURVE_Y, P_LOAD_SENS, P_NOMINAL_LOAD, P_LOW_SPEED, P_LOW_DAMPING,
 P_ROOT) = range(20)
# columns of the state table: the deflections, the last step's forces, load and slips (read-only outside),
# and the normal load the floor contacts carried at the last step's start (:func:`tyre_loads`)
S_U, S_V, S_FX, S_FY, S_FZ, S_KAPPA, S_ALPHA, S_LOAD = range(8)


def tyre_loads(P, S, sensordata):
    """After a physics step: each tyre's normal load [N] from its floor-contact sensor (the force of the
    state the step started from), for the next step's :func:`tyre_step`. Read here because the next
    ``mj_step1`` clears the sensor before the constraint forces exist."""
    for i in range(P.shape[0]):
        S[i, S_LOAD] = -sensordata[int(P[i, P_LOAD_SENSOR])]


def _magic(b, c, d, e, s):
    """The Magic Formula D sin(C atan(B s - E (B s - atan(B s))))."""
    bs = b * s
    return d * math.sin(c * math.atan(bs - e * (bs - math.atan(bs))))


def _relax(x, rate, slip_velocity, dt):
    """x(t + dt) of dx/dt = -slip_velocity - rate x, the inputs held over the step (exact)."""
    lam = rate * dt
    if lam < 1e-9:
        return x - slip_velocity * dt
    decay = math.exp(-lam)
    return x * decay - slip_velocity * (1.0 - decay) / rate


def _make_step(_magic, _relax):
    """:func:`tyre_step` over its two helpers (plain, or compiled for the kernel)."""

    def tyre_step(P, S, xipos, xaxis, cvel, subtree_com, geom_friction, xfrc, dt):
        """One physics step of every tyre: update the deflections over [t, t + dt] from the state now,
        and write each wheel body's force and torque [N, N m] (world frame) into ``xfrc``.

        ``P``: the parameter table (``P_*`` columns), ``S``: the state table (``S_*``), updated; the rest
        are MjData's and MjModel's arrays: ``xipos``, ``xaxis``, ``cvel``, ``subtree_com`` (kinematics and
        velocities of the state now, after ``mj_step1``), ``geom_friction`` (the floor's grip), ``xfrc`` (xfrc_applied).
        The floor is horizontal (normal +z).
        """
        for i in range(P.shape[0]):
            b, j, root = int(P[i, P_BODY]), int(P[i, P_AXIS_JOINT]), int(P[i, P_ROOT])
            fz = S[i, S_LOAD]  # the floor's push on the tyre, up
            a0, a1, a2 = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
            flat = math.sqrt(a0 * a0 + a1 * a1)
            for k in range(6):
                xfrc[b, k] = 0.0
            if fz <= 0.0 or flat < 1e-6:  # off the floor (or the wheel lies flat): no force, the tread relaxes
                S[i, S_U] = S[i, S_V] = S[i, S_FX] = S[i, S_FY] = S[i, S_KAPPA] = S[i, S_ALPHA] = 0.0
                S[i, S_FZ] = 0.0 if fz < 0.0 else fz
                continue
            ex0, ex1 = a1 / flat, -a0 / flat  # forward: spin axis x floor normal
            ey0, ey1 = -ex1, ex0  # left: floor normal x forward
            r = P[i, P_RADIUS]
            # the contact point: the wheel's lowest point, p = centre + r d (d down, in the wheel plane)
            d0, d1, d2 = a2 * a0, a2 * a1, a2 * a2 - 1.0
            dn = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            d0, d1, d2 = r * d0 / dn, r * d1 / dn, r * d2 / dn
            w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
            c0, c1, c2 = xipos[b, 0] - subtree_com[root, 0], xipos[b, 1] - subtree_com[root, 1], xipos[b, 2] - subtree_com[root, 2]
            h0 = cvel[b, 3] + (w1 * c2 - w2 * c1)  # the wheel centre's velocity
            h1 = cvel[b, 4] + (w2 * c0 - w0 * c2)
            s0 = h0 + (w1 * d2 - w2 * d1)  # the wheel's material at the contact point
            s1 = h1 + (w2 * d0 - w0 * d2)
            v_cx = h0 * ex0 + h1 * ex1
            v_sx = s0 * ex0 + s1 * ex1
            v_sy = s0 * ey0 + s1 * ey1
            speed = abs(v_cx)
            sig_k, sig_a = P[i, P_SIGMA_KAPPA], P[i, P_SIGMA_ALPHA]
            u = _relax(S[i, S_U], speed / sig_k, v_sx, dt)
            v = _relax(S[i, S_V], speed / sig_a, v_sy, dt)
            mu = P[i, P_MU] * geom_friction[int(P[i, P_GEOM]), 0]
            limit = mu * fz
            ck, ca = P[i, P_C_KAPPA], P[i, P_C_ALPHA]
            if P[i, P_MODEL] == _LINEAR:
                kappa, alpha = u / sig_k, math.atan(v / sig_a)
                fx, fy = mu * ck * fz * kappa, mu * ca * fz * alpha
                elastic = math.sqrt(fx * fx + fy * fy)
                if elastic > limit:  # the patch slides: the force on the friction circle, the tread with it,
                    # along the steady slip's force (C_x kappa, C_S alpha) where the tread slips at all (the
                    # relaxed tread's own direction leans toward the shorter relaxation length)
                    kt, at = -v_sx / max(speed, 1e-9), math.atan2(-v_sy, speed)
                    steady = mu * fz * math.sqrt((ck * kt) ** 2 + (ca * at) ** 2)
                    if steady > 0.0:
                        kappa, alpha = kt, at
                        elastic = steady
                    scale = limit / elastic
                    kappa, alpha = kappa * scale, alpha * scale
                    fx, fy = mu * ck * fz * kappa, mu * ca * fz * alpha
                    u, v = sig_k * kappa, sig_a * math.tan(alpha)
            else:  # Magic Formula, combined by the normalised slip vector
                u = min(max(u, -sig_k), sig_k)  # |kappa'| <= 1 and |tan alpha'| <= 1.5: well past the peaks
                v = min(max(v, -1.5 * sig_a), 1.5 * sig_a)
                kappa, tan_a = u / sig_k, v / sig_a
                alpha = math.atan(tan_a)
                f0 = P[i, P_NOMINAL_LOAD]
                peak = mu * fz * (1.0 + P[i, P_LOAD_SENS] * (fz - f0) / f0)
                cx, cy = P[i, P_SHAPE_X], P[i, P_SHAPE_Y]
                bx, by = ck / cx, ca / cy  # B C D = mu C F_z at the nominal load
                sx, sy = bx * kappa, by * tan_a
                s = math.sqrt(sx * sx + sy * sy)
                if s < 1e-12:
                    fx = fy = 0.0
                else:
                    fx = _magic(1.0, cx, peak, P[i, P_CURVE_X], s) * sx / s
                    fy = _magic(1.0, cy, peak, P[i, P_CURVE_Y], s) * sy / s
            if speed < P[i, P_LOW_SPEED]:  # low-speed damping, blended out at low_speed
                k = P[i, P_LOW_DAMPING] * fz * 0.5 * (1.0 + math.cos(math.pi * speed / P[i, P_LOW_SPEED]))
                fx -= k * v_sx
                fy -= k * v_sy
                total = math.sqrt(fx * fx + fy * fy)
                if total > limit:
                    fx, fy = fx * limit / total, fy * limit / total
            S[i, S_U], S[i, S_V] = u, v
            S[i, S_FX], S[i, S_FY], S[i, S_FZ], S[i, S_KAPPA], S[i, S_ALPHA] = fx, fy, fz, kappa, alpha
            f0, f1 = fx * ex0 + fy * ey0, fx * ex1 + fy * ey1  # horizontal, at the contact point
            xfrc[b, 0], xfrc[b, 1] = f0, f1
            xfrc[b, 3], xfrc[b, 4], xfrc[b, 5] = -d2 * f1, d2 * f0, d0 * f1 - d1 * f0  # (p - centre) x F

    return tyre_step


tyre_step = _make_step(_magic, _relax)


def compiled_step():
    """:func:`tyre_step` compiled by numba where the kernel may be used (``wmrsim.compiled.available``),
    else the Python function itself: the same law either way."""
    from wmrsim import compiled

    return _jitted_step() if compiled.available() else tyre_step


def compiled_loads():
    """:func:`tyre_loads`, compiled as :func:`compiled_step` is."""
    from wmrsim import compiled

    return _jitted_loads() if compiled.available() else tyre_loads


@functools.cache
def _jitted_loads():
    import numba

    return numba.njit(cache=True)(tyre_loads)


@functools.cache
def _jitted_step():
    import numba

    jit = numba.njit(cache=True)
    return jit(_make_step(jit(_magic), jit(_relax)))


# ---- the world's side: what the MJCF needs, and the layer a plant steps ------------------------------
def load_sensor(name: str) -> str:
    return f"tyre_load_{name}"


def prepare_spec(spec: mujoco.MjSpec, robot: Any, tyres: Tyres) -> None:
    """Edit the robot's MJCF for a slip model: its tyres lose their contact friction (``condim 1``:
    MuJoCo keeps the normal force)."""
    for name in robot.tyres:
        spec.geom(name).condim = 1


#: MuJoCo's contact sensor fields: the force, summed over the pair's contacts in the world frame
_FORCE, _NET_FORCE = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE), 3


def add_load_sensors(arena: mujoco.MjSpec, robot: Any, floor: str = "floor") -> None:
    """A contact sensor per tyre on the composed world: the net force between the tyre and the floor
    geom ``floor`` (world frame; its -z component is the tyre's normal load). Contacts with anything
    else (a ball, an obstacle) are not the tyre's load."""
    for name in robot.tyres:
        arena.add_sensor(name=robot.prefix + load_sensor(name), type=mujoco.mjtSensor.mjSENS_CONTACT,
                         objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=robot.prefix + name,
                         reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=floor, intprm=[_FORCE, _NET_FORCE, 1])


class TyreLayer:
    """The tyres of one robot in one world: the parameter and state tables, stepped by :meth:`step`.

    ``compiled``: step them with the numba-compiled law where the kernel may be used
    (:func:`compiled_step`); False: the Python function (a run too short to pay for numba's load)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Any, tyres: Tyres, *,
                 compiled: bool = True) -> None:
        self.tyres = tyres
        rows = []
        mass = float(sum(model.body_mass[b] for b in robot._robot_bodies(model)))
        nominal = mass * GRAVITY / len(robot.tyres)
        for name, axle in zip(robot.tyres, robot.tyre_axles):
            geom = model.geom(robot.prefix + name)
            body = int(geom.bodyid[0])
            joint = int(model.body_jntadr[body])
            if joint < 0 or model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_HINGE:
                raise ValueError(f"tyre {name!r}: its body has no wheel hinge first")
            sensor = model.sensor(robot.prefix + load_sensor(name))  # the net force's z: its third value
            radius = float(geom.size[0])
            rows.append([body, joint, int(sensor.adr[0]) + 2, geom.id, radius, tyres.mu,
                         getattr(tyres.cornering_stiffness, axle), tyres.longitudinal_stiffness,
                         tyres.relaxation_length, tyres.longitudinal_relaxation_length,
                         _LINEAR if tyres.model is TyreModel.linear else _PACEJKA,
                         tyres.shape[0], tyres.shape[1], tyres.curvature[0], tyres.curvature[1],
                         tyres.load_sensitivity, nominal, tyres.low_speed, tyres.low_speed_damping,
                         int(model.body_rootid[body])])
        self.P = np.array(rows, dtype=float)
        self.S = np.zeros((len(rows), 8))
        self.names = tuple(robot.tyres)
        self._data, self._model = data, model
        self.views = (data.xipos, data.xaxis, data.cvel, data.subtree_com, model.geom_friction, data.xfrc_applied)
        self._sensordata = data.sensordata
        self._step, self._loads = (compiled_step(), compiled_loads()) if compiled else (tyre_step, tyre_loads)
        self.read_loads()  # the loads of the initial state (build_world's mj_forward)

    def step(self, dt: float) -> None:
        """Forces for the physics step from the state now (after ``mj_step1``): see :func:`tyre_step`."""
        self._step(self.P, self.S, *self.views, dt)

    def read_loads(self) -> None:
        """After a physics step: the loads its start carried, for the next :meth:`step`."""
        self._loads(self.P, self.S, self._sensordata)

    @property
    def forces(self) -> np.ndarray:
        """(n_tyres, 3): the last step's F_x, F_y (wheel frame) and F_z [N]."""
        return self.S[:, [S_FX, S_FY, S_FZ]].copy()

    @property
    def slips(self) -> np.ndarray:
        """(n_tyres, 2): the last step's transient slip ratio kappa' [-] and slip angle alpha' [rad]."""
        return self.S[:, [S_KAPPA, S_ALPHA]].copy()

