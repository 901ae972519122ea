"""A thin ``gymnasium.Env`` over :class:`wmrsim.env.WmrEnv` (needs ``pip install 'wmrsim[gym]'``).

shimmy's dm_control wrapper expects a dm_control suite or composer environment (it seeds their
task's random state), so this adapter is wmrsim's own: Dict observation space of Boxes from the
dm_env specs, a Box action space, ``terminated`` on divergence (discount 0) and ``truncated`` at
the scenario's duration. ``reset(seed=...)`` seeds the draw of the case (when ``case=None``);
``options={"case": k}`` picks one. ``render_mode="rgb_array"`` renders the arena's ``top_down``
camera through ``env.physics``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised without the extra
    raise ImportError("wmrsim.env.gym needs gymnasium: pip install 'wmrsim[gym]'") from exc
import numpy as np
from dm_env import specs

from wmrsim.env.core import Action, WmrEnv, make
from wmrsim.scenario import Scenario


def space_of(spec: specs.Array) -> spaces.Box:
    """A Box with the spec's shape, dtype and bounds (unbounded Arrays: -inf..inf)."""
    if isinstance(spec, specs.BoundedArray):
        low = np.broadcast_to(spec.minimum, spec.shape).astype(spec.dtype)
        high = np.broadcast_to(spec.maximum, spec.shape).astype(spec.dtype)
        return spaces.Box(low, high, shape=spec.shape, dtype=spec.dtype)
    return spaces.Box(-np.inf, np.inf, shape=spec.shape, dtype=spec.dtype)


class GymEnv(gymnasium.Env):
    """``gymnasium.make("wmrsim/<scenario>-v0", case=..., action=..., render_mode=...)``."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(self, scenario: str | Path | Scenario, *, case: int | None = 0,
                 action: Action | str = Action.twist, render_mode: str | None = None,
                 width: int = 320, height: int = 240, camera: str | int = "top_down") -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: expected one of {self.metadata['render_modes']} or None")
        if render_mode == "human":
            from wmrsim.viewer import display_problem

            problem = display_problem()
            if problem:  # refused at once, before anything is built
                reason = problem.split(";")[0]
                raise RuntimeError(f"render_mode='human': {reason}; headless, use render_mode='rgb_array'")
        self._window: Any = None
        self.env: WmrEnv = make(scenario, case=case, action=action)
        self.case = case
        self.render_mode = render_mode
        self.width, self.height, self.camera = width, height, camera
        self.observation_space = spaces.Dict({k: space_of(s) for k, s in self.env.observation_spec().items()})
        self.action_space = space_of(self.env.action_spec())
        from wmrsim.viewer import display_problem

        modes = [m for m in self.metadata["render_modes"] if m != "human" or display_problem() is None]
        self.metadata = {**self.metadata, "render_modes": modes,  # "human" only where a window can open
                         "render_fps": round(1.0 / self.env.control_timestep())}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        case = (options or {}).get("case", self.case)
        if case is None:
            case = int(self.np_random.integers(self.env.n_cases))
        ts = self.env.reset(case=case)
        return dict(ts.observation), {"case": case}

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        ts = self.env.step(action)
        terminated = ts.last() and ts.discount == 0.0
        truncated = ts.last() and not terminated
        info: dict[str, Any] = {"t": self.env.loop.t}
        if terminated:
            info["diverged"] = self.env.loop.diverged.reason
        return dict(ts.observation), float(ts.reward), bool(terminated), bool(truncated), info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "human":  # MuJoCo's passive viewer on the loop's data
            if self._window is None:
                from wmrsim.viewer import open_passive

                self._window = open_passive(self.env.loop.model, self.env.loop.data)
            self._window.sync()
            return None
        if self.render_mode != "rgb_array":
            return None
        return self.env.physics.render(self.height, self.width, camera_id=self.camera)

    def result(self) -> Any:
        """The finished episode's :class:`wmrsim.runner.CaseResult` (see :meth:`WmrEnv.result`)."""
        return self.env.result()

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self.env.close()
