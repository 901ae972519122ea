"""Locate the MJCF models and YAML scenarios shipped inside the package (importlib.resources)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def model_path(filename: str) -> Path:
    """Path of a bundled MJCF file, e.g. ``model_path("diffdrive.xml")``."""
    return Path(str(resources.files("wmrsim.models").joinpath(filename)))


def scenario_dir() -> Path:
    """Directory of the bundled scenarios."""
    return Path(str(resources.files("wmrsim.scenarios")))
