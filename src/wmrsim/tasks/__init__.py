"""Tasks, one registry (``TASKS``): pose regulation now; tracking, path following and more later."""

from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams, parse_pose
from wmrsim.tasks import pose, wall  # noqa: F401  (registration)

__all__ = ["COMMON_METRICS", "TASKS", "Task", "TaskParams", "parse_pose"]
