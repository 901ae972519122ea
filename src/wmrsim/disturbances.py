"""The floor's friction per region (``surface.patches``) and pushes on the chassis (``disturbances``).

Both act on the MuJoCo plant only (the kinematic plant tracks velocity perfectly) and are off by
default.

Friction patches. MuJoCo takes a contact's friction from the geom with the higher ``priority``
(else the element-wise max of the two). The robots' tyres (``Robot.tyres``) carry priority 1 over
the floor, so the tyre-floor friction is the tyre geom's (``world.apply_surface`` sets it to
``surface.friction``). A :class:`FrictionPatches` therefore sets, before every physics step, the
sliding friction of each tyre to the friction of the patch its centre stands in, and back to its
own value (or ``surface.friction`` where that is given) outside: a region of the
floor with its own friction coefficient and no step or bump. The patch is drawn on the floor (a
flat, non-colliding box). A wheel's contact with anything else (a ball) uses the same value while
it stands on the patch.

Pushes. ``disturbances.pushes`` applies a constant world-frame force [N] (and optionally a yaw
torque [N m]) to the robot's base body over [time, time + duration) through ``xfrc_applied``:
an impulse of force x duration [N s].
"""

from __future__ import annotations

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class PatchSpec(_Spec):
    """A rectangular region of the floor, axis-aligned, with its own sliding friction."""

    center: tuple[float, float] = Field(description="centre (x, y) [m]")
    size: tuple[float, float] = Field(description="full lengths along x and y [m]")
    friction: float = Field(gt=0, description="sliding friction coefficient [-] on the patch")

    @model_validator(mode="after")
    def _positive_size(self) -> "PatchSpec":
        if min(self.size) <= 0:
            raise ValueError(f"size must be two positive lengths [m], got {list(self.size)}")
        return self


class Surface(_Spec):
    """``surface``: the floor's sliding friction and its low- (or high-) friction patches."""

    friction: float | None = Field(None, gt=0, description="sliding friction [-] of the floor (None: the arena's)")
    patches: tuple[PatchSpec, ...] = Field((), description="regions with their own friction")

    @property
    def enabled(self) -> bool:
        return self.friction is not None or bool(self.patches)


class PushSpec(_Spec):
    """One push on the chassis: a constant force over a short time."""

    time: float = Field(ge=0, description="start [s]")
    force: tuple[float, float] = Field(description="world-frame force (f_x, f_y) [N]")
    duration: float = Field(0.1, gt=0, description="how long it acts [s]")
    torque: float = Field(0.0, description="yaw torque [N m] about the vertical")


class Disturbances(_Spec):
    """``disturbances``: external pushes (none by default)."""

    pushes: tuple[PushSpec, ...] = ()

    @property
    def enabled(self) -> bool:
        return bool(self.pushes)


#: geom group in which patches are drawn (visible: not the marker group that videos hide)
PATCH_GROUP = 0
#: patch colour: a bluish, ice-like film
PATCH_RGBA = (0.55, 0.75, 0.95, 0.6)


def decorate_patches(arena, surface: Surface) -> None:
    """Draw the patches on the floor of an arena's ``mujoco.MjSpec``, visual only (they collide with nothing)."""
    for i, patch in enumerate(surface.patches):
        (cx, cy), (sx, sy) = patch.center, patch.size
        arena.worldbody.add_geom(name=f"friction_patch_{i}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[cx, cy, 0.0005],
                                 size=[sx / 2.0, sy / 2.0, 0.0005], rgba=list(PATCH_RGBA), contype=0,
                                 conaffinity=0, group=PATCH_GROUP)


class FrictionPatches:
    """Sets the robot's wheel friction from the region each wheel stands in (see the module)."""

    def __init__(self, surface: Surface, model: mujoco.MjModel, robot) -> None:
        self.model = model
        self.geoms = np.array([model.geom(robot.prefix + name).id for name in robot.tyres], dtype=int)
        self.base = model.geom_friction[self.geoms, 0].copy()  # the tyres' own, or surface.friction
        self.centers = np.array([p.center for p in surface.patches]).reshape(-1, 2)
        self.halves = np.array([p.size for p in surface.patches]).reshape(-1, 2) / 2.0
        self.mu = np.array([p.friction for p in surface.patches])
        self.update_from(None)

    def update_from(self, data: mujoco.MjData | None) -> None:
        """Set each wheel's sliding friction for where it stands in ``data`` (None: the base value)."""
        if data is None or not len(self.mu):
            self.model.geom_friction[self.geoms, 0] = self.base
            return
        patch_friction(self.geoms, self.base, self.centers, self.halves, self.mu, data.geom_xpos,
                       self.model.geom_friction)

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """:func:`patch_friction`'s tables: tyre geoms, their base friction, patch centres, half sizes, friction."""
        return self.geoms, self.base, self.centers, self.halves, self.mu


def patch_friction(geoms, base, centers, halves, mu, geom_xpos, geom_friction) -> None:
    """Each tyre geom's sliding friction (``geom_friction[g, 0]``) from the patch its centre stands in
    (``geom_xpos``; the last patch listed wins where they overlap), else its ``base`` value. Plain loops:
    the Python path calls it as it is, the compiled kernel (``wmrsim.compiled``) compiles it."""
    for k in range(geoms.shape[0]):
        g = geoms[k]
        x, y = geom_xpos[g, 0], geom_xpos[g, 1]
        friction = base[k]
        for p in range(mu.shape[0]):
            if abs(x - centers[p, 0]) <= halves[p, 0] and abs(y - centers[p, 1]) <= halves[p, 1]:
                friction = mu[p]
        geom_friction[g, 0] = friction


class Pushes:
    """Applies the scheduled pushes to the robot's base body (``xfrc_applied``)."""

    def __init__(self, spec: Disturbances, body: int) -> None:
        self.pushes, self.body = spec.pushes, body
        self._on = False

    def apply(self, data: mujoco.MjData, t: float) -> None:
        """Set the external wrench for the physics step starting at time t [s]."""
        force, torque = np.zeros(2), 0.0
        for p in self.pushes:
            if p.time <= t < p.time + p.duration - 1e-12:
                force += p.force
                torque += p.torque
        active = bool(force.any() or torque)
        if active or self._on:
            data.xfrc_applied[self.body, :2] = force
            data.xfrc_applied[self.body, 5] = torque
        self._on = active
