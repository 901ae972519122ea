"""The kinematic-controller interface: Observation in, Twist out. Controllers never see MjData."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict

from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.registry import Registry

CONTROLLERS: Registry[type["Controller"]] = Registry("controller", entry_point_group="wmrsim.controllers")


@dataclass(frozen=True)
class Observation:
    """What a controller may know at time t [s]: its pose and velocity estimate and the task's targets.

    ``goal`` is set by pose tasks; ``reference`` by tracking and path tasks (a task-specific sample).
    """

    t: float
    pose: Pose
    twist: Twist
    goal: Pose | None = None
    reference: Any = None


@dataclass(frozen=True)
class ControllerContext:
    """Fixed facts for one case: the command limits, the task's goal (if any), the wheel geometry.

    ``wheel_radius`` r [m] and ``half_track`` b [m] are the robot's (None for robots without a
    differential wheel pair); controllers that speak in wheel rates (``open_loop``) need them.
    """

    limits: CommandLimits
    start: Pose
    goal: Pose | None = None
    wheel_radius: float | None = None
    half_track: float | None = None
    #: the case's index in the scenario (controllers with per-case parameters pick theirs)
    case: int = 0


class ControllerParams(BaseModel):
    """Base of every controller's typed parameters (frozen, unknown keys refused)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    def violated_conditions(self) -> list[str]:
        """Conditions (stability, singularity) these gains break; empty when fine. ``--force`` skips."""
        return []

    def not_positive(self, *names: str) -> list[str]:
        """The condition ``name > 0`` for each of ``names`` that is not positive (for violated_conditions)."""
        return [f"{name} > 0 (got {name}={getattr(self, name)})" for name in names if not getattr(self, name) > 0]


class Controller(ABC):
    """A kinematic controller. Subclasses set ``Params``, ``description`` and ``seed_reference``."""

    Params: ClassVar[type[ControllerParams]] = ControllerParams
    description: ClassVar[str] = ""
    seed_reference: ClassVar[str] = ""
    #: the task types whose observations this controller reads (None: any task); checked on load
    task_types: ClassVar[tuple[str, ...] | None] = None

    def __init__(self, params: ControllerParams | None = None) -> None:
        self.params = params if params is not None else self.Params()

    def reset(self, context: ControllerContext) -> None:
        """Called once at the start of each case."""
        self.context = context

    @abstractmethod
    def command(self, obs: Observation, t: float) -> Twist:
        """The commanded twist (v [m/s], omega [rad/s]) before limits are applied."""
