"""The kinematic-controller interface: Observation in, Twist out. Controllers never see MjData."""

from __future__ import annotations

import inspect
import re
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import Enum
from typing import Any, ClassVar

import annotated_types
from pydantic import BaseModel, ConfigDict
from pydantic_core import PydanticUndefined

from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.registry import Registry

CONTROLLERS: Registry[type["Controller"]] = Registry("controller", entry_point_group="wmrsim.controllers")


@dataclass(frozen=True)
class Observation:
    """What a controller may know at time t [s]: its pose and velocity estimate and the task's targets.

    ``goal`` is set by pose tasks; ``reference`` by tracking and path tasks (a task-specific sample).
    ``lateral_velocity`` [m/s] is P's velocity across the heading (+ left): the sideslip a model of
    the tyres can use (0 on the kinematic plant, and under odometry, which cannot see it).
    """

    t: float
    pose: Pose
    twist: Twist
    goal: Pose | None = None
    reference: Any = None
    lateral_velocity: float = 0.0


@dataclass(frozen=True)
class ControllerContext:
    """Fixed facts for one case: the command limits, the task's goal (if any), the robot's geometry.

    ``geometry`` is the robot's :class:`wmrsim.robots.base.Capabilities` (turning radius, wheel
    pair, wheelbase). ``wheel_radius`` r [m] and ``half_track`` b [m] come from it (None for robots
    without a differential wheel pair); controllers that speak in wheel rates (``open_loop``) need them.
    """

    limits: CommandLimits
    start: Pose
    goal: Pose | None = None
    geometry: Any = None
    #: the task's geometric path (a :class:`wmrsim.references.Path`) where it has one
    path: Any = None
    #: a tracking task's reference (``sample(t)`` gives the :class:`wmrsim.references.ReferenceSample`
    #: at any t [s]: a predictive controller previews it), else None
    trajectory: Any = None
    #: the car's dynamic single-track model with the scenario's tyres
    #: (:class:`wmrsim.dynamics.single_track.SingleTrack`), else None
    single_track: Any = None
    #: [s] how often ``command()`` is called (the scenario's ``control_period``)
    control_period: float = 0.01
    #: the case's index in the scenario (controllers with per-case parameters pick theirs)
    case: int = 0

    @property
    def wheel_radius(self) -> float | None:
        return getattr(self.geometry, "wheel_radius", None)

    @property
    def half_track(self) -> float | None:
        return getattr(self.geometry, "half_track", None)

    @property
    def wheelbase(self) -> float | None:
        return getattr(self.geometry, "wheelbase", None)


class ControllerParams(BaseModel):
    """Base of every controller's typed parameters (frozen, unknown keys refused)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def violated_conditions(self) -> list[str]:
        """Conditions (stability, singularity) these gains break; empty when fine. ``--force`` skips."""
        return []

    def needs(self) -> frozenset[str]:
        """Robot abilities these parameters need beyond the controller's ``needs`` (e.g. a turn segment)."""
        return frozenset()

    def not_positive(self, *names: str) -> list[str]:
        """The condition ``name > 0`` for each of ``names`` that is not positive (for violated_conditions)."""
        return [f"{name} > 0 (got {name}={getattr(self, name)})" for name in names if not getattr(self, name) > 0]


class Controller(ABC):
    """A kinematic controller. Subclasses set ``Params``, ``description`` and ``reference``.

    ``reference`` names the law's source in the literature (authors, year, title or the law's
    name); ``wmrsim list`` and ``wmrsim describe`` show it.
    """

    Params: ClassVar[type[ControllerParams]] = ControllerParams
    description: ClassVar[str] = ""
    reference: ClassVar[str] = ""
    #: the task types whose observations this controller reads (None: any task); checked on load
    task_types: ClassVar[tuple[str, ...] | None] = None
    #: robot abilities the controller needs (``"turn_in_place"``, ``"wheel_pair"``); checked on load
    needs: ClassVar[frozenset[str]] = frozenset()

    @classmethod
    def unavailable(cls) -> str | None:
        """Why this controller cannot run here (an optional package missing, with the install line), or None."""
        return None

    def __init__(self, params: ControllerParams | None = None) -> None:
        self.params = params if params is not None else self.Params()

    def reset(self, context: ControllerContext) -> None:
        """Called once at the start of each case."""
        self.context = context

    @abstractmethod
    def command(self, obs: Observation, t: float) -> Twist:
        """The commanded twist (v [m/s], omega [rad/s]) before limits are applied."""


#: a unit: ``[...]`` after a space (or first); ``cases[i]`` (an index after a name) is not one
_UNIT = re.compile(r"(?:^|\s+)\[([^\]]+)\]")
_BOUNDS = ((annotated_types.Gt, "gt", ">"), (annotated_types.Ge, "ge", ">="),
           (annotated_types.Lt, "lt", "<"), (annotated_types.Le, "le", "<="))


@dataclass(frozen=True)
class ParameterInfo:
    """One controller parameter as ``wmrsim describe`` prints it, read from the typed ``Params``.

    ``unit`` is the first ``[...]`` of the Field description ("-" for dimensionless, "" when the
    parameter is structured, e.g. a list of segments); ``constraint`` the Field's bounds (refused
    on load); ``source`` the Field's ``json_schema_extra["source"]`` or else the controller's
    ``reference`` (which ``wmrsim describe`` prints once, at the top, and not again per parameter);
    ``default`` as YAML would write it: an Enum choice as its value (``'ball'``), ``(derived)`` for
    None (worked out from the task), ``(required)`` where there is none.
    """

    name: str
    default: str
    unit: str
    constraint: str
    description: str
    source: str


def _plain(value: Any) -> Any:
    """``value`` with every Enum in it (also inside lists, tuples and mappings) as its value."""
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_plain(v) for v in value)
    if isinstance(value, dict):
        return {_plain(k): _plain(v) for k, v in value.items()}
    return value


def describe_parameters(controller: type[Controller]) -> list[ParameterInfo]:
    """The parameters of ``controller`` with default, unit, constraint and source (cannot drift)."""
    rows = []
    for name, field in controller.Params.model_fields.items():
        text = field.description or ""
        match = _UNIT.search(text)
        unit = match.group(1) if match else ""
        description = (_UNIT.sub("", text, count=1) if match else text).strip()
        bounds = [f"{op} {getattr(item, attr)}" for item in field.metadata
                  for kind, attr, op in _BOUNDS if isinstance(item, kind)]
        if field.default is PydanticUndefined and field.default_factory is None:
            default = "(required)"
        else:
            value = _plain(field.get_default(call_default_factory=True))  # as YAML writes it
            default = "(derived)" if value is None else repr(value)
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        if re.search(rf"\b{re.escape(name)}\b", stability_conditions(controller)):
            bounds.append("stability condition")
        rows.append(ParameterInfo(name, default, unit, ", ".join(bounds) or "-", description,
                                  str(extra.get("source") or controller.reference)))
    return rows


def stability_conditions(controller: type[Controller]) -> str:
    """What ``violated_conditions`` checks (its docstring); refused unless ``--force``. "" if none."""
    method = controller.Params.violated_conditions
    if method is ControllerParams.violated_conditions:
        return ""
    return " ".join((inspect.getdoc(method) or "").split())
