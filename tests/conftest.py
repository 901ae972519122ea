"""Shared fixtures: a compiled diff-drive world."""

from __future__ import annotations

import pytest

import wmrsim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from wmrsim.kinematics import Pose
from wmrsim.robots import DiffDrive
from wmrsim.world import World, build_world


@pytest.fixture
def world() -> World:
    return build_world(DiffDrive(), Pose(0.0, 0.0, 0.0), timestep=0.001)
