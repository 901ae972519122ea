"""Robot adapters over MJCF models: named readout, velocity and input maps, physical parameters."""

from wmrsim.robots.base import ROBOTS, Robot
from wmrsim.robots.diffdrive import DiffDrive, DiffDriveParams

__all__ = ["ROBOTS", "Robot", "DiffDrive", "DiffDriveParams"]
