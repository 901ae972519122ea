"""Inner loops: turn a commanded twist into actuator inputs every physics step."""

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop
from wmrsim.dynamics import computed_torque, friction_torque, ideal, pid, robust  # noqa: F401  (registration)

__all__ = ["INNER_LOOPS", "InnerLoop"]
