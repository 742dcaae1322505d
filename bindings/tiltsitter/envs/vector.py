"""gymnasium.vector.VectorEnv over the C++ batched env (tiltsitter._core.VectorEnv)."""
from __future__ import annotations

import os

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _core
from ._config import make_config

# Info keys (arrays with num_envs rows) copied from the C++ buffers.
INFO_KEYS = ("action_clipped", "is_success", "termination", "divergence", "t", "p_W", "v_W", "w_B", "wind_W", "target_W",
             "q_WB", "actuator_state", "contact")


class TiltsitterVectorEnv(VectorEnv):
    """N tailsitter envs stepped in C++ by a fixed thread pool, GIL released.

    Made by ``gymnasium.make_vec("tiltsitter/<Task>-v0", num_envs=N,
    vectorization_mode="vector_entry_point", num_threads=T, ...)``; every
    other keyword is the single env's (TiltsitterEnv).

    Autoreset: Gymnasium's next-step mode (``metadata["autoreset_mode"]``):
    the step after env i terminated or truncated returns its reset
    observation, reward 0, terminated = truncated = False, and ignores its
    action. ``reset(options={"reset_mask": mask})`` resets only the masked envs.

    Every call returns fresh arrays (``copy=True``, the default, as
    gymnasium's own vector envs): they are the caller's to keep, store and
    edit. ``copy=False`` returns read-only numpy views of the C++ buffers
    instead (no copies): two buffer sets alternate, so what one call returned
    stays valid and unchanged through the next call and is overwritten by
    the one after (a replay buffer must copy them, and so must a torch
    tensor made from one); gymnasium's vector wrappers that edit the
    arrays in place (FlattenObservation, ClipReward, ...) need copies.
    Results are bitwise the same for any num_threads and equal those of N
    single envs seeded seed, seed + 1, ...

    The worker threads belong to the process that made the env: after
    ``os.fork()`` (multiprocessing's fork start method) the child gets a
    RuntimeError from a step or reset when the pool has workers
    (min(num_threads, num_envs) > 1); make the env in the child.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, task: str = "Hover", *, num_threads: int | None = None, copy: bool = True,
                 render_mode: str | None = None, **env_kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: must be an int >= 1")
        if num_threads is None:
            num_threads = min(int(num_envs), os.cpu_count() or 1)
        if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) or num_threads < 1:
            raise ValueError(f"num_threads = {num_threads!r}: must be an int >= 1")
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}: the vector env does not render; "
                             "use a single env (gymnasium.make) for frames")
        if not isinstance(copy, bool):
            raise TypeError("copy must be a bool")
        if "max_episode_steps" in env_kwargs:
            raise ValueError("max_episode_steps is not used: set task_options={'episode_time': seconds}")
        cfg = make_config(task, **env_kwargs)
        self._venv = _core.VectorEnv(cfg, int(num_envs), int(num_threads))
        self.task = task
        self.num_envs = int(num_envs)
        self.num_threads = int(self._venv.num_threads)  # at most num_envs: idle threads are not started
        self.copy = copy
        self.render_mode = None
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self._venv.control_dt)))
        self.single_observation_space = spaces.Box(self._venv.observation_low, self._venv.observation_high,
                                                   dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self._venv.action_dim,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._views = [self._venv.buffers(0), self._venv.buffers(1)]
        # Read-only views (copy=False): the buffers also carry the rows a masked reset keeps, so an
        # in-place edit of a returned array would come back in a later call.
        for views in self._views:
            for a in views.values():
                a.flags.writeable = False
        self._all = np.ones(self.num_envs, dtype=bool)
        self._masks = {"_" + k: self._all for k in INFO_KEYS}
        self._seeded = False
        self._was_reset = np.zeros(self.num_envs, dtype=bool)  # envs reset at least once

    @property
    def control_dt(self) -> float:
        """s, duration of one env step."""
        return self._venv.control_dt

    def _out(self):
        v = self._views[self._venv.current]
        info = {k: v[k].copy() for k in INFO_KEYS} if self.copy else {k: v[k] for k in INFO_KEYS}
        # Fresh masks each call: they are the caller's to keep or edit (a shared array edited once
        # used to change every later mask).
        info.update({k: m.copy() for k, m in self._masks.items()})
        if self.copy:
            return v["obs"].copy(), v["reward"].copy(), v["terminated"].copy(), v["truncated"].copy(), info
        return v["obs"], v["reward"], v["terminated"], v["truncated"], info

    def _check_open(self):
        if self._venv is None:
            raise RuntimeError("the vector env is closed")

    def reset(self, *, seed=None, options=None):
        """seed: None, an int (env i gets seed + i) or a sequence of num_envs ints, all in [0, 2^64)."""
        self._check_open()
        if isinstance(seed, bool):
            raise TypeError(f"seed = {seed!r}: must be None, an int or a sequence of ints")
        if isinstance(seed, np.integer):
            seed = int(seed)
        if isinstance(seed, int) and not isinstance(seed, bool) and not 0 <= seed <= 2**64 - self.num_envs:
            raise ValueError(f"seed = {seed}: must be in [0, 2^64 - num_envs] (env i gets seed + i; "
                             f"num_envs = {self.num_envs})")
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise ValueError(f"reset options {sorted(options)}: only 'reset_mask' is supported")
        if mask is not None:
            mask = np.asarray(mask)
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},); "
                                 f"got {mask.dtype} {mask.shape}")
            never = np.flatnonzero(~mask & ~self._was_reset)
            if never.size:
                raise ValueError(f"reset_mask leaves env(s) {never.tolist()} never reset: the first reset "
                                 "of every env must be a full reset (or a mask that includes it)")
        seeds = None
        if seed is None:
            if not self._seeded:
                base = int(self.np_random.integers(0, 2**62))
                seeds = base + np.arange(self.num_envs, dtype=np.uint64)
        elif isinstance(seed, int) and not isinstance(seed, bool):
            seeds = np.uint64(seed) + np.arange(self.num_envs, dtype=np.uint64)
        else:
            seeds = self._seed_array(seed)
        if seeds is not None:
            self._seeded = True
        self._venv.reset(seeds, mask)
        self._was_reset |= self._all if mask is None else mask
        if mask is not None:  # the info keys' masks mark the envs this reset touched
            self._masks = {"_" + k: mask.copy() for k in INFO_KEYS}
        obs, _, _, _, info = self._out()
        self._masks = {"_" + k: self._all for k in INFO_KEYS}
        return obs, info

    def _seed_array(self, seed):
        """A sequence of num_envs seeds in [0, 2^64) as uint64 (element by element: numpy turns a
        list mixing ints >= 2^63 with small ones into floats)."""
        def bad():
            return ValueError(f"seed must be None, an int or {self.num_envs} ints in [0, 2^64); got {seed!r}")
        if isinstance(seed, np.ndarray) and np.issubdtype(seed.dtype, np.integer):
            if seed.shape != (self.num_envs,) or (seed < 0).any():
                raise bad()
            return seed.astype(np.uint64)
        if isinstance(seed, np.ndarray) and seed.dtype == object and seed.ndim == 1:
            items = list(seed)  # numpy's array of a list mixing ints >= 2^63 with small ones
        elif isinstance(seed, (list, tuple, range)):
            items = list(seed)
        elif isinstance(seed, np.ndarray):
            raise bad()
        else:  # bytes, str, dict, set, generators: not a sequence of seeds
            raise TypeError(f"seed = {seed!r}: must be None, an int or a list, tuple, range or integer array of ints")
        if len(items) != self.num_envs:
            raise bad()
        out = np.empty(self.num_envs, dtype=np.uint64)
        for i, s in enumerate(items):
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 0 <= int(s) < 2**64:
                raise bad()
            out[i] = int(s)
        return out

    def step(self, actions):
        self._check_open()
        if not self._was_reset.all():
            raise RuntimeError("call reset() before step(): the envs have not been reset")
        a = np.asarray(actions)  # the C++ side reads it as float64 and clamps what float32 cannot hold
        if a.dtype.kind not in "fiu":
            raise TypeError(f"actions must hold real numbers (float or int); got dtype {a.dtype}")
        if a.shape != (self.num_envs, self.single_action_space.shape[0]):
            raise ValueError(f"actions must have shape {(self.num_envs, self.single_action_space.shape[0])}; "
                             f"got {a.shape}")
        self._venv.step(a)
        return self._out()

    def close_extras(self, **kwargs):
        self._venv = None
        self._views = None
