"""gymnasium.Env over one C++ env (tiltsitter._core.Env)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _core
from ._config import make_config


class TiltsitterEnv(gym.Env):
    """One tailsitter env. Made by ``gymnasium.make("tiltsitter/<Task>-v0", ...)``.

    Keyword arguments (all validated; see docs/envs.md):
      action_mode: "actuators" (six actuators), "rates", "attitude", "velocity",
        "velocity_heading" or "residual" (docs/envs.md: entries and scalings).
      control_rate: Hz, env steps per second (default 100 = 10 physics steps).
      wind: wind preset name ("calm", "north_4", "paper_outdoor", "fan") or None to keep ``config``'s.
      config: SimConfig or TOML path of the plant (default: the embedded airframe).
      domain_randomization: None/False, True (defaults) or a dict of spreads (+ "wind_presets").
      task_options: dict of task parameters (tiltsitter._core.task_option_keys(task)).
      observation_source: "state" (truth) or "sensors" (simulated measurements).
      render_mode: None or "rgb_array".
      residual_scale: residual mode only: a full action moves an actuator by this x half its range.

    Observation: float32 vector (docs/envs.md), inside ``observation_space``.
    Action: float32 (action_dim,) in [-1, 1] (6, 4, 4, 3, 4, 6 by mode); entries outside are clipped and
    ``info["action_clipped"]`` is True; NaN/inf raise ValueError.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, task: str = "Hover", *, action_mode: str = "actuators", control_rate: float = 100.0,
                 wind: str | None = "calm", config=None, domain_randomization=None, task_options=None,
                 observation_source: str = "state", render_mode: str | None = None,
                 residual_scale: float = 0.25):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        cfg = make_config(task, action_mode=action_mode, control_rate=control_rate, wind=wind, config=config,
                          domain_randomization=domain_randomization, task_options=task_options,
                          observation_source=observation_source, residual_scale=residual_scale)
        self._env = _core.Env(cfg)
        self.task = task
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self._env.control_dt)))
        self.observation_space = spaces.Box(self._env.observation_low, self._env.observation_high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._env.action_dim,), dtype=np.float32)
        self._seeded = False
        self._info = None
        self._ended = None  # "terminated" / "truncated" once the episode has ended, until reset()
        self._track = []
        self._renderer = None

    @property
    def control_dt(self) -> float:
        """s, duration of one env step."""
        return self._env.control_dt

    @property
    def controller_mass(self) -> float:
        """kg, the controller's mass model (specific-thrust actions are for this mass)."""
        return self._env.controller_mass

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise TypeError(f"seed = {seed!r}: must be None or an int")
            seed = int(seed)
            if not 0 <= seed < 2**64:
                raise ValueError(f"seed = {seed}: must be in [0, 2^64)")
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options {sorted(options)}: this env takes no reset options")
        if seed is not None:
            self._env.seed(int(seed))
            self._seeded = True
        elif not self._seeded:
            # Unseeded first reset: seed the C++ stream from gymnasium's (entropy-seeded) generator.
            self._env.seed(int(self.np_random.integers(0, 2**63)))
            self._seeded = True
        obs = self._env.reset()
        self._info = self._env.info()
        self._ended = None
        if self.render_mode is not None:
            self._track = [self._info["p_W"]]
        return obs, self._info

    def step(self, action):
        if self._info is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._ended:  # the plant after a crash or the time limit is no episode any more
            raise gym.error.ResetNeeded(f"the episode has ended ({self._ended}): call reset() before step()")
        obs, reward, terminated, truncated = self._env.step(action)
        self._info = self._env.info()
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
        if self.render_mode is not None:
            self._track.append(self._info["p_W"])
        return obs, float(reward), bool(terminated), bool(truncated), self._info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._info is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from .render import Renderer
            self._renderer = Renderer()
        return self._renderer.frame(np.array(self._track), self._info["q_WB"], self._info["target_W"])

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
