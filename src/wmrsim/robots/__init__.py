"""Robot adapters over MJCF models: named readout, velocity and input maps, physical parameters."""

from wmrsim.robots.base import ROBOTS, Capabilities, Robot
from wmrsim.robots.carlike import CarLike, CarLikeServo, CarParams
from wmrsim.robots.diffdrive import DiffDrive, DiffDriveParams
from wmrsim.robots.skidsteer import SkidSteer, SkidSteerDiffDriveModel, SkidSteerParams

__all__ = ["ROBOTS", "Capabilities", "CarLike", "CarLikeServo", "CarParams", "DiffDrive", "DiffDriveParams", "Robot", "SkidSteer",
           "SkidSteerDiffDriveModel", "SkidSteerParams"]
