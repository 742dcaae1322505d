"""Determinism through the python package: the batched Gymnasium env gives
bitwise the same trajectories for 1 and 2 threads, and `tiltsitter fly` the
same log file, run after run; another seed gives another result. (The C++
determinism suite, tests/determinism, covers 8 threads, single envs, the
flight log's every value and the tuner.)"""
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import tiltsitter  # noqa: F401  (registers the envs)
from tiltsitter.envs import TASKS
from tiltsitter.envs.vector import INFO_KEYS  # every info array of the vector env

N_ENVS, STEPS = 4, 300


def trajectory(env_id, num_threads, seed, actions):
    """Every array the vector env returns, step by step, as raw bytes."""
    venv = gym.make_vec(env_id, num_envs=N_ENVS, vectorization_mode="vector_entry_point", num_threads=num_threads,
                        domain_randomization=True, wind="paper_outdoor")
    obs, info = venv.reset(seed=seed)
    out = [obs.tobytes()] + [np.asarray(info[k]).tobytes() for k in INFO_KEYS]
    episodes = 0
    for a in actions:
        obs, reward, terminated, truncated, info = venv.step(a)
        out += [obs.tobytes(), reward.tobytes(), terminated.tobytes(), truncated.tobytes()]
        out += [np.asarray(info[k]).tobytes() for k in INFO_KEYS]
        episodes += int(np.sum(terminated | truncated))
    venv.close()
    return out, episodes


@pytest.mark.parametrize("task", TASKS)
def test_make_vec_is_bitwise_identical_for_one_and_two_threads(task):
    env_id = f"tiltsitter/{task}-v0"
    actions = np.random.default_rng(5).uniform(-1.2, 1.2, size=(STEPS, N_ENVS, 6)).astype(np.float32)
    one, episodes = trajectory(env_id, 1, 21, actions)
    two, _ = trajectory(env_id, 2, 21, actions)
    assert len(one) == len(two)
    for k, (a, b) in enumerate(zip(one, two)):
        assert a == b, f"array {k} differs"
    assert episodes > N_ENVS, "the test should cover autoresets"
    other, _ = trajectory(env_id, 2, 22, actions)
    assert other != one


def fly(out, scenario, seed):
    args = [sys.executable, "-m", "tiltsitter", "fly", scenario, "--out", str(out)]
    r = subprocess.run(args + ([] if seed is None else ["--seed", str(seed)]), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return (out / "log.csv").read_bytes()


@pytest.mark.parametrize("scenario, seed, other", [("pivot_takeoff", 3, 4), ("hover", None, 1)])
def test_fly_same_seed_gives_a_byte_identical_log(tmp_path, scenario, seed, other):
    first = fly(tmp_path / "a", scenario, seed)
    assert len(first.splitlines()) > 300
    assert fly(tmp_path / "b", scenario, seed) == first
    assert fly(tmp_path / "c", scenario, other) != first
