"""Kinematic controllers, one registry (``CONTROLLERS``); third parties use entry points."""

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.controllers import path_following, pose, tracking  # noqa: F401  (registration)

__all__ = ["CONTROLLERS", "Controller", "ControllerContext", "ControllerParams", "Observation"]
