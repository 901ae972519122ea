"""Pose regulation: reach and hold a goal pose (point stabilization, Siciliano et al. 2009, ch. 11)."""

from __future__ import annotations

from typing import Any

from pydantic import Field, field_validator

from wmrsim.kinematics import Pose
from wmrsim.tasks.base import COMMON_METRICS, TASKS, Task, TaskParams, parse_pose


class PoseTaskParams(TaskParams):
    goal: Pose = Field(Pose(0.0, 0.0, 0.0), description="goal pose [x, y, theta] (m, m, rad)")
    settle_position_tol: float = Field(0.02, gt=0, description="settling band on position [m]")
    settle_heading_tol: float = Field(0.05, gt=0, description="settling band on heading [rad]")

    @field_validator("goal", mode="before")
    @classmethod
    def _pose(cls, value: Any) -> Pose:
        return parse_pose(value)




@TASKS.register("pose")
class PoseTask(Task):
    """Reach a goal pose and stay there (point stabilization, Siciliano et al. 2009, ch. 11)."""

    Params = PoseTaskParams
    description = "reach and hold a goal pose"
    metrics = ("final_position_error", "final_heading_error", "settling_time", *COMMON_METRICS)

    @property
    def goal(self) -> Pose:
        return self.params.goal

    def observe(self, t: float, pose: Pose) -> dict[str, Any]:
        return {"goal": self.params.goal}

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import add_goal_marker

        add_goal_marker(arena, self.params.goal)
