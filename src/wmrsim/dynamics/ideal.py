"""The ideal inner loop: perfect velocity tracking, used by ``plant: kinematic``.

Fierro & Lewis 1997 call u = v_c "perfect velocity tracking" and warn it cannot be assured on
a real cart; with this loop the runner integrates q_dot = S(q) v_c exactly instead of stepping MuJoCo.
"""

from __future__ import annotations

import numpy as np

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop
from wmrsim.kinematics import Pose, Twist


@INNER_LOOPS.register("ideal")
class Ideal(InnerLoop):
    """v = v_c exactly (the kinematic plant); applies no actuator input."""

    description = "perfect velocity tracking (kinematic plant only)"
    needs_dynamics = False

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        return np.zeros(0)
