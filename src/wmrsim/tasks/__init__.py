"""Tasks, one registry (``TASKS``): pose regulation, trajectory tracking, path following."""

from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams, parse_pose
from wmrsim.tasks import goalkeeper, parking_slot, path_following, pose, tracking, wall  # noqa: F401  (registration)

__all__ = ["COMMON_METRICS", "TASKS", "Task", "TaskParams", "parse_pose"]
