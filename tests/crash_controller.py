"""A controller that kills its process on its first command when ``crash`` is set (sweep crash tests).

Registered on import, which only the crash test (and, through unpickling, the workers) does.
"""

from __future__ import annotations

import os

from wmrsim.controllers import CONTROLLERS, Controller, ControllerParams, Observation
from wmrsim.kinematics import Twist


class CrashParams(ControllerParams):
    crash: bool = False


@CONTROLLERS.register("test_crash")
class Crash(Controller):
    Params = CrashParams
    description = "stands still, or kills the worker process (tests only)"

    def command(self, obs: Observation, t: float) -> Twist:
        if self.params.crash:
            os._exit(3)  # like a segfault: no exception, the process is gone
        return Twist(0.0, 0.0)
