"""Inner loops: turn a commanded twist into actuator inputs every physics step.

Each inner loop's module is imported when a scenario first names it (``INNER_LOOPS.get``).
"""

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop

INNER_LOOPS.declare("wmrsim.dynamics.computed_torque", "computed_torque")
INNER_LOOPS.declare("wmrsim.dynamics.friction_torque", "computed_torque_friction")
INNER_LOOPS.declare("wmrsim.dynamics.ideal", "ideal")
INNER_LOOPS.declare("wmrsim.dynamics.pid", "pid")
INNER_LOOPS.declare("wmrsim.dynamics.robust", "robust_computed_torque")

__all__ = ["INNER_LOOPS", "InnerLoop"]
