"""Keyword arguments of the tiltsitter envs -> the C++ EnvConfig, validated here
so that a bad value fails at construction with a message naming it."""
from __future__ import annotations

import math
import numbers
import os

from .. import _core

DEFAULT_CONTROL_RATE = 100.0  # Hz
DEFAULT_RESIDUAL_SCALE = 0.25  # residual mode: a full action moves an actuator by 0.25 x half its range


def _check_str(name, value, choices=None):
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a str, got {type(value).__name__}")
    if choices is not None and value not in choices:
        raise ValueError(f"{name} = {value!r}: must be one of {', '.join(map(repr, choices))}")
    return value


def _option_map(name, options):
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise TypeError(f"{name} must be a dict of name -> number, got {type(options).__name__}")
    out = {}
    for key, value in options.items():
        if not isinstance(key, str):
            raise TypeError(f"{name}: keys must be str, got {key!r}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"{name}[{key!r}] = {value!r}: must be a number")
        out[key] = float(value)
    return out


def make_config(task: str, action_mode: str = "actuators", control_rate: float = DEFAULT_CONTROL_RATE,
                wind: str | None = "calm", config=None, domain_randomization=None, task_options=None,
                observation_source: str = "state", residual_scale: float = DEFAULT_RESIDUAL_SCALE
                ) -> "_core.EnvConfig":
    """Build and validate the C++ EnvConfig (see docs/envs.md for every argument)."""
    _check_str("task", task, list(_core.ENV_TASKS))
    _check_str("action_mode", action_mode)
    if action_mode not in _core.ACTION_MODES:
        available = ", ".join(repr(m) for m in _core.ACTION_MODES)
        raise ValueError(f"action_mode = {action_mode!r}: unknown; available modes: {available}")
    _check_str("observation_source", observation_source, ["state", "sensors"])

    if config is None:
        sim = _core.SimConfig()
    elif isinstance(config, _core.SimConfig):
        sim = config.copy()  # the env owns its plant: the caller's object stays as it was
    elif isinstance(config, (str, os.PathLike)):
        sim = _core.SimConfig()
        sim.load_file(os.fspath(config))
    else:
        raise TypeError(f"config must be a SimConfig, a TOML path or None, got {type(config).__name__}")
    if wind is not None:
        sim.set_wind_preset(_check_str("wind", wind))

    if isinstance(control_rate, bool) or not isinstance(control_rate, numbers.Real) or not math.isfinite(control_rate) \
            or control_rate <= 0:
        raise ValueError(f"control_rate = {control_rate!r}: must be a positive number of Hz")
    physics_rate = 1.0 / sim.physics_dt
    steps = physics_rate / control_rate
    if steps < 1 - 1e-9 or abs(steps - round(steps)) > 1e-6 * steps:
        raise ValueError(f"control_rate = {control_rate} Hz: must divide the physics rate {physics_rate:g} Hz "
                         f"into a whole number of physics steps (got {steps:g})")

    cfg = _core.EnvConfig()
    cfg.task = task
    cfg.action_mode = action_mode
    cfg.sim = sim
    cfg.physics_steps_per_action = int(round(steps))
    cfg.observation_source = observation_source
    cfg.task_options = _option_map("task_options", task_options)
    if isinstance(residual_scale, bool) or not isinstance(residual_scale, numbers.Real) \
            or not math.isfinite(residual_scale) or not 0 < residual_scale <= 2:
        raise ValueError(f"residual_scale = {residual_scale!r}: must be a number in (0, 2]")
    cfg.residual_scale = float(residual_scale)

    if domain_randomization is None or domain_randomization is False:
        pass
    elif domain_randomization is True:
        cfg.set_randomization(True, {}, [])
    elif isinstance(domain_randomization, dict):
        dr = dict(domain_randomization)
        presets = dr.pop("wind_presets", [])
        if isinstance(presets, str) or not all(isinstance(p, str) for p in presets):
            raise TypeError("domain_randomization['wind_presets'] must be a list of preset names")
        cfg.set_randomization(True, _option_map("domain_randomization", dr), list(presets))
    else:
        raise TypeError("domain_randomization must be None, a bool or a dict, "
                        f"got {type(domain_randomization).__name__}")
    # Building one C++ env validates everything else (task options, plant).
    return cfg
