"""``dm_control.mjcf``, imported with dm_control's own rendering switched off.

Imported under ``MUJOCO_GL=egl``, dm_control opens an EGL display at once, and its import fails
where EGL is missing, taking every wmrsim command down with it. wmrsim uses dm_control only to
compose MJCF and renders through ``mujoco.Renderer`` (render.py), whose backend mujoco picks from
``MUJOCO_GL`` when it is imported, before this. Every wmrsim module that needs dm_control imports
it through here (``from wmrsim._mjcf import mjcf``), so it is loaded only when a world is built,
never for ``wmrsim --help`` or ``wmrsim list``.
"""

from __future__ import annotations

import os
import sys


def _import_mjcf_without_gl():
    if "dm_control.mjcf" in sys.modules:
        return sys.modules["dm_control.mjcf"]
    import mujoco  # noqa: F401  (picks its GL backend from MUJOCO_GL now)

    chosen = os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ["MUJOCO_GL"] = "disable"
    try:
        from dm_control import mjcf
    finally:
        os.environ["MUJOCO_GL"] = chosen
    return mjcf


mjcf = _import_mjcf_without_gl()

__all__ = ["mjcf"]
