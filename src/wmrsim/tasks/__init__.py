"""Tasks, one registry (``TASKS``): pose regulation, trajectory tracking, path following.

Each task's module is imported when a scenario first names it (``Registry.declare``).
"""

from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams, parse_pose

TASKS.declare("wmrsim.tasks.goalkeeper", "goalkeeper", "goalkeeper_shots")
TASKS.declare("wmrsim.tasks.parking_slot", "parallel_parking")
TASKS.declare("wmrsim.tasks.path_following", "path_following")
TASKS.declare("wmrsim.tasks.pose", "pose")
TASKS.declare("wmrsim.tasks.tracking", "tracking")
TASKS.declare("wmrsim.tasks.wall", "wall")

__all__ = ["COMMON_METRICS", "TASKS", "Task", "TaskParams", "parse_pose"]
