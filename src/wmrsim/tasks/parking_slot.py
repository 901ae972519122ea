"""Parallel parking into a slot whose boundaries are physical geoms (parked-car boxes and a kerb).

The goal is a pose task's; the slot's boxes collide with the robot (contype 1), and the task scores
``min_clearance``: the smallest distance [m] over the run between the robot's footprint (a
rectangle about P, ``footprint``) and any slot box, negative when they overlap. A score
``min_clearance: {min: 0.0}`` fails any contact with the slot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from wmrsim.overlays import Polyline, Shape
from wmrsim.tasks.base import TASKS
from wmrsim.tasks.pose import PoseTask, PoseTaskParams

SLOT_RGBA = (0.55, 0.5, 0.45, 1.0)


class SlotBox(BaseModel):
    """An axis-aligned box of the slot: centre [x, y] [m], size [length along x, width along y] [m], height [m]."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    center: tuple[float, float]
    size: tuple[float, float]
    height: float = Field(0.1, gt=0)


class Footprint(BaseModel):
    """The robot's footprint about P: ``rear`` [m] behind P, ``front`` [m] ahead, ``half_width`` [m]
    (defaults: the bundled car, chassis and tyres)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    rear: float = 0.075
    front: float = 0.405
    half_width: float = 0.1625


class ParallelParkingParams(PoseTaskParams):
    boxes: tuple[SlotBox, ...] = Field(description="the slot's boundaries: parked cars and the kerb (collide)")
    footprint: Footprint = Field(default_factory=Footprint, description="robot footprint for min_clearance")


def _outline(footprint: Footprint, n: int = 12) -> np.ndarray:
    """(4 n, 2) points along the footprint rectangle's boundary, in the robot frame."""
    r, f, w = footprint.rear, footprint.front, footprint.half_width
    u = np.linspace(0.0, 1.0, n, endpoint=False)
    sides = [
        np.column_stack([-r + (f + r) * u, np.full(n, -w)]),
        np.column_stack([np.full(n, f), -w + 2 * w * u]),
        np.column_stack([f - (f + r) * u, np.full(n, w)]),
        np.column_stack([np.full(n, -r), w - 2 * w * u]),
    ]
    return np.vstack(sides)


@TASKS.register("parallel_parking")
class ParallelParkingTask(PoseTask):
    """Reach the goal pose inside a slot bounded by physical boxes, without touching them."""

    Params = ParallelParkingParams
    description = "park in a slot between physical boxes (parked cars, kerb); scores min_clearance"
    metrics = ("final_position_error", "final_heading_error", "min_clearance", *PoseTask.metrics[3:])

    def decorate(self, arena: Any) -> None:
        from wmrsim.world import BOX

        super().decorate(arena)
        for i, box in enumerate(self.params.boxes):
            arena.worldbody.add_geom(name=f"slot_{i}", type=BOX,
                                     size=[0.5 * box.size[0], 0.5 * box.size[1], 0.5 * box.height],
                                     pos=[box.center[0], box.center[1], 0.5 * box.height], rgba=list(SLOT_RGBA))

    def overlays(self, t: float) -> list[Shape]:
        """The goal arrow and each slot box's outline (one legend entry; "_" labels stay out of legends)."""
        shapes = super().overlays(t)
        for i, box in enumerate(self.params.boxes):
            (cx, cy), (lx, ly) = box.center, box.size
            corners = np.array([[cx - lx / 2, cy - ly / 2], [cx + lx / 2, cy - ly / 2], [cx + lx / 2, cy + ly / 2],
                                [cx - lx / 2, cy + ly / 2], [cx - lx / 2, cy - ly / 2]])
            shapes.append(Polyline(corners, label="slot" if i == 0 else "_slot", rgba=SLOT_RGBA))
        return shapes

    def clearances(self, traj: Any) -> np.ndarray:
        """Per sample, the smallest signed distance [m] between the footprint and the slot boxes.

        Distance of the footprint's boundary points (3-4 cm apart) to each box, and of each box's
        corners to the footprint rectangle; negative inside (an overlap).
        """
        outline = _outline(self.params.footprint)
        c, s = np.cos(traj.theta)[:, None], np.sin(traj.theta)[:, None]
        px = traj.x[:, None] + c * outline[:, 0] - s * outline[:, 1]
        py = traj.y[:, None] + s * outline[:, 0] + c * outline[:, 1]
        best = np.full(len(traj.x), np.inf)
        fp = self.params.footprint
        for box in self.params.boxes:
            (cx, cy), (lx, ly) = box.center, box.size
            dx, dy = np.abs(px - cx) - lx / 2, np.abs(py - cy) - ly / 2
            outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
            inside = np.minimum(np.maximum(dx, dy), 0.0)
            best = np.minimum(best, np.min(outside + inside, axis=1))
            for kx in (-1, 1):  # box corners against the footprint rectangle (robot frame)
                for ky in (-1, 1):
                    qx, qy = cx + kx * lx / 2 - traj.x, cy + ky * ly / 2 - traj.y
                    u = c[:, 0] * qx + s[:, 0] * qy
                    w = -s[:, 0] * qx + c[:, 0] * qy
                    ex = np.abs(u - (fp.front - fp.rear) / 2) - (fp.front + fp.rear) / 2
                    ey = np.abs(w) - fp.half_width
                    d = np.hypot(np.maximum(ex, 0.0), np.maximum(ey, 0.0)) + np.minimum(np.maximum(ex, ey), 0.0)
                    best = np.minimum(best, d)
        return best
