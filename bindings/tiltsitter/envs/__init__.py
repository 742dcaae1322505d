"""Gymnasium environments of the tailsitter (C++ tasks, single and batched envs).

Importing ``tiltsitter`` registers ``tiltsitter/<Task>-v0`` for every task in
``TASKS``; ``gymnasium.make`` gives a :class:`TiltsitterEnv`,
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` a
:class:`TiltsitterVectorEnv`. See docs/envs.md.
"""
from __future__ import annotations

from .. import _core
from .env import TiltsitterEnv
from .vector import TiltsitterVectorEnv

TASKS = tuple(_core.ENV_TASKS)
ACTION_MODES = tuple(_core.ACTION_MODES)
TERMINATION_NAMES = tuple(_core.TERMINATION_NAMES)  # info["termination"] codes of the vector env
DIVERGENCE_NAMES = tuple(_core.DIVERGENCE_NAMES)  # info["divergence"] codes of the vector env

__all__ = ["TASKS", "ACTION_MODES", "TERMINATION_NAMES", "DIVERGENCE_NAMES", "TiltsitterEnv",
           "TiltsitterVectorEnv", "register_envs", "env_id"]


def env_id(task: str) -> str:
    return f"tiltsitter/{task}-v0"


def register_envs() -> None:
    """Register every task with gymnasium (idempotent)."""
    import gymnasium

    for task in TASKS:
        if env_id(task) in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id(task),
            entry_point="tiltsitter.envs.env:TiltsitterEnv",
            vector_entry_point="tiltsitter.envs.vector:TiltsitterVectorEnv",
            kwargs={"task": task},
        )


register_envs()
