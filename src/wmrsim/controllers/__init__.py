"""Kinematic controllers, one registry (``CONTROLLERS``); third parties use entry points.

Each built-in controller's module is imported when a scenario first names it (``Registry.declare``).
"""

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation

CONTROLLERS.declare("wmrsim.controllers.car", "pure_pursuit", "stanley", "rear_wheel_feedback")
CONTROLLERS.declare("wmrsim.controllers.goalkeeper", "goalkeeper")
CONTROLLERS.declare("wmrsim.controllers.lqr", "lqr_tracking")
CONTROLLERS.declare("wmrsim.controllers.mpc", "mpc_tracking", "mpc_dynamic")
CONTROLLERS.declare("wmrsim.controllers.open_loop", "open_loop")
CONTROLLERS.declare("wmrsim.controllers.parking_car", "car_parking")
CONTROLLERS.declare("wmrsim.controllers.path_following", "path_following")
CONTROLLERS.declare("wmrsim.controllers.pose", "polar_pose", "go_to_point")
CONTROLLERS.declare("wmrsim.controllers.stabilization", "samson_time_varying", "chained_form")
CONTROLLERS.declare("wmrsim.controllers.tracking", "kanayama", "lyapunov_tracking", "io_linearization")
CONTROLLERS.declare("wmrsim.controllers.wall", "wall_follower")

__all__ = ["CONTROLLERS", "Controller", "ControllerContext", "ControllerParams", "Observation"]
