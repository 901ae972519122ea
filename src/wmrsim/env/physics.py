"""``env.physics``: a dm_control :class:`~dm_control.mujoco.Physics` over the loop's own MjModel/MjData.

The Physics wraps the very MjData the closed loop steps (no copy), so ``physics.render`` and
``dm_control.viewer`` show the current state; reading it or rendering does not change the run
(rendering reads the state only). This module is the only one in wmrsim that imports dm_control
(worlds are composed with ``mujoco.MjSpec`` and videos rendered through ``mujoco.Renderer``). It
imports dm_control with its rendering switched off: under ``MUJOCO_GL=egl`` dm_control opens an EGL
display at import and fails where EGL is missing. :func:`enable_rendering` switches dm_control's
rendering on, from ``MUJOCO_GL``, the first time a Physics is made.
"""

from __future__ import annotations

import os

import mujoco  # noqa: F401  (picks its own GL backend from MUJOCO_GL first)


def _import_dm_control_without_gl() -> None:
    chosen = os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import dm_control.mujoco  # noqa: F401
    finally:
        os.environ["MUJOCO_GL"] = chosen


_import_dm_control_without_gl()

from dm_control import _render  # noqa: E402
from dm_control import mujoco as dm_mujoco  # noqa: E402
from dm_control._render import constants  # noqa: E402
from dm_control.mujoco import wrapper  # noqa: E402


def enable_rendering() -> None:
    """Give dm_control the OpenGL backend ``MUJOCO_GL`` names (egl, osmesa or glfw), if it has none.

    Leaves it off when ``MUJOCO_GL`` names none of them (e.g. ``disable``).
    """
    if _render.BACKEND not in constants.NO_RENDERER:
        return
    wanted = os.environ.get(constants.MUJOCO_GL, "egl")
    for names, importer in _render._ALL_RENDERERS:
        if wanted in names:
            _render.Renderer = importer()
            _render.BACKEND = names[0]
            _render.USING_GPU = _render.BACKEND in constants.EGL + constants.GLFW
            return


def physics_of(data: mujoco.MjData) -> dm_mujoco.Physics:
    """A dm_control Physics sharing ``data`` (and its model) with the caller."""
    enable_rendering()
    return dm_mujoco.Physics(wrapper.MjData(data))
