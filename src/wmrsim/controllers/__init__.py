"""Kinematic controllers, one registry (``CONTROLLERS``); third parties use entry points."""

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.controllers import car, goalkeeper, open_loop, parking_car, path_following, pose, stabilization, tracking, wall  # noqa: F401  (registration)

__all__ = ["CONTROLLERS", "Controller", "ControllerContext", "ControllerParams", "Observation"]
