"""Every wmrsim scenario as a ``dm_env`` environment, and (with ``wmrsim[gym]``) a Gymnasium one.

``wmrsim.env.make("parking")`` returns a :class:`WmrEnv`; see docs/env.md for the observations,
actions, rewards and episodes. When gymnasium is installed, importing this package registers every
bundled scenario as ``wmrsim/<scenario>-v0`` (``gymnasium.make("wmrsim/parking-v0")``).
"""

from __future__ import annotations

from wmrsim.env.core import Action, WmrEnv, make

__all__ = ["Action", "WmrEnv", "make", "register_gymnasium"]


def register_gymnasium() -> list[str]:
    """Register every bundled scenario with gymnasium as ``wmrsim/<name>-v0``; the ids registered.

    Idempotent; an empty list when gymnasium is not installed.
    """
    try:
        import gymnasium
    except ImportError:
        return []
    from wmrsim.scenario import bundled_scenarios

    ids = []
    for name in bundled_scenarios():
        env_id = f"wmrsim/{name}-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="wmrsim.env.gym:GymEnv", kwargs={"scenario": name})
        ids.append(env_id)
    return ids


register_gymnasium()
