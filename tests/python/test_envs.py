"""Gymnasium contract of the tiltsitter envs: check_env, make_vec, next-step
autoreset, determinism across thread counts, validation of actions and kwargs."""
import subprocess
import sys
import textwrap
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tiltsitter
from tiltsitter.envs import ACTION_MODES, TASKS, TiltsitterEnv, TiltsitterVectorEnv

IDS = [f"tiltsitter/{t}-v0" for t in TASKS]
MODE_DIMS = {"actuators": 6, "rates": 4, "attitude": 4, "velocity": 3, "velocity_heading": 4, "residual": 6}


def test_every_task_is_registered():
    assert set(TASKS) == {"Hover", "PivotTakeoff", "Transition", "Waypoints", "PivotLanding"}
    for env_id in IDS:
        assert env_id in gym.registry


def test_every_action_mode_is_available():
    assert set(ACTION_MODES) == set(MODE_DIMS)


@pytest.mark.parametrize("mode", list(MODE_DIMS))
@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_warnings(env_id, mode):
    env = gym.make(env_id, action_mode=mode)
    assert env.action_space.shape == (MODE_DIMS[mode],)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    assert isinstance(env.unwrapped, TiltsitterEnv)
    env.close()


@pytest.mark.parametrize("mode", [m for m in MODE_DIMS if m != "actuators"])
def test_controller_modes_vector_matches_single_envs_for_any_thread_count(mode):
    n, steps, dim = 3, 200, MODE_DIMS[mode]
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.6, 0.6, size=(steps, n, dim)).astype(np.float32)
    for task in ("Hover", "PivotTakeoff"):
        runs = []
        for threads in (1, 2):
            venv = gym.make_vec(f"tiltsitter/{task}-v0", num_envs=n, vectorization_mode="vector_entry_point",
                                num_threads=threads, action_mode=mode, wind="paper_outdoor")
            obs, _ = venv.reset(seed=3)
            out, rewards = [obs.copy()], []
            for k in range(steps):
                obs, r, _, _, _ = venv.step(actions[k])
                assert venv.observation_space.contains(obs)
                out.append(obs.copy())
                rewards.append(r.copy())
            runs.append((np.array(out), np.array(rewards)))
        envs = [gym.make(f"tiltsitter/{task}-v0", action_mode=mode, wind="paper_outdoor") for _ in range(n)]
        out, rewards, pending = [np.array([e.reset(seed=3 + i)[0] for i, e in enumerate(envs)])], [], [False] * n
        for k in range(steps):
            row_o, row_r = [], []
            for i, e in enumerate(envs):
                if pending[i]:
                    o, _ = e.reset()
                    r, pending[i] = 0.0, False
                else:
                    o, r, te, tr, _ = e.step(actions[k, i])
                    pending[i] = te or tr
                row_o.append(o)
                row_r.append(r)
            out.append(np.array(row_o))
            rewards.append(np.array(row_r))
        (o1, r1), (o2, r2) = runs
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2), task
        assert np.array_equal(o1, np.array(out)) and np.array_equal(r1, np.array(rewards)), task


@pytest.mark.parametrize("mode", list(MODE_DIMS))
def test_every_mode_rejects_bad_actions(mode):
    dim = MODE_DIMS[mode]
    env = gym.make("tiltsitter/Waypoints-v0", action_mode=mode)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"shape \({dim},\)"):
        env.step(np.zeros(dim + 1, dtype=np.float32))
    bad = np.zeros(dim)
    bad[dim - 1] = np.nan
    with pytest.raises(ValueError, match=rf"action\[{dim - 1}\] = nan"):
        env.step(bad)
    _, _, _, _, info = env.step(np.full(dim, 1.5))
    assert info["action_clipped"]
    venv = gym.make_vec("tiltsitter/Waypoints-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        action_mode=mode)
    venv.reset(seed=0)
    a = np.zeros((2, dim), dtype=np.float32)
    a[1, 0] = -np.inf
    with pytest.raises(ValueError, match="env 1"):
        venv.step(a)
    with pytest.raises(ValueError, match=rf"shape \(2, {dim}\)"):
        venv.step(np.zeros((2, 6 if dim != 6 else 4)))


def test_rates_mode_holds_a_still_hover_upright():
    """Zero body rates at the plant's hover thrust: upright and nearly in place for 5 s."""
    opts = {"reset_tilt_deg": 0, "reset_rate": 0, "reset_speed": 0, "reset_radius": 0}
    env = gym.make("tiltsitter/Hover-v0", action_mode="rates", task_options=opts)
    _, info = env.reset(seed=1)
    # Specific thrust is for the controller's mass model; the plant is heavier.
    thrust = info["mass"] / env.unwrapped._env.controller_mass - 1.0
    assert 0.03 < thrust < 0.12
    z0 = info["p_W"][2]
    for _ in range(500):
        _, _, term, trunc, info = env.step(np.array([0, 0, 0, thrust], dtype=np.float32))
        assert not term
        w, x, y, z = info["q_WB"]
        cos_tilt = 1 - 2 * (x * x + y * y)  # (R_WB e_z).z
        assert cos_tilt > np.cos(np.radians(3))
    assert abs(info["p_W"][2] - z0) < 1.5


def test_velocity_mode_moves_north_and_residual_zero_holds_the_hover():
    opts = {"reset_tilt_deg": 0, "reset_rate": 0, "reset_speed": 0, "reset_radius": 0}
    env = gym.make("tiltsitter/Hover-v0", action_mode="velocity", task_options=opts)
    _, info = env.reset(seed=2)
    p0 = info["p_W"].copy()
    for _ in range(500):
        _, _, term, _, info = env.step(np.array([1.0 / 16.0, 0, 0], dtype=np.float32))  # 1 m/s north
        assert not term
    assert info["p_W"][0] - p0[0] > 3.0 and abs(info["v_W"][0] - 1.0) < 0.3
    env = gym.make("tiltsitter/Hover-v0", action_mode="residual", wind="north_4")
    env.reset(seed=3)
    for _ in range(500):
        _, _, term, _, info = env.step(np.zeros(6, dtype=np.float32))
        assert not term
    assert np.linalg.norm(info["p_W"] - info["target_W"]) < 1.0


def test_divergence_reason_is_in_info():
    env = gym.make("tiltsitter/Hover-v0")
    _, info = env.reset(seed=0)
    assert info["divergence"] == "none"
    venv = TiltsitterVectorEnv(num_envs=2)
    _, info = venv.reset(seed=0)
    assert (info["divergence"] == 0).all() and tiltsitter.envs.DIVERGENCE_NAMES[0] == "none"


def test_render_returns_an_rgb_frame():
    env = gym.make("tiltsitter/Hover-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(30):
        env.step(np.zeros(6, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert not np.array_equal(first, frame)  # the aircraft moved
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_make_vec_matches_single_envs_for_any_thread_count(task):
    n, steps = 3, 300
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.1, 1.1, size=(steps, n, 6)).astype(np.float32)

    def run_vec(threads):
        venv = gym.make_vec(f"tiltsitter/{task}-v0", num_envs=n, vectorization_mode="vector_entry_point",
                            num_threads=threads)
        assert isinstance(venv, TiltsitterVectorEnv)
        assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
        obs, _ = venv.reset(seed=11)
        out = [obs.copy()]
        rewards = []
        for k in range(steps):
            obs, r, term, trunc, info = venv.step(actions[k])
            assert venv.single_observation_space.contains(obs[0])
            assert venv.observation_space.contains(obs)
            out.append(obs.copy())
            rewards.append(r.copy())
        venv.close()
        return np.array(out), np.array(rewards)

    def run_singles():
        envs = [gym.make(f"tiltsitter/{task}-v0") for _ in range(n)]
        obs = [e.reset(seed=11 + i)[0] for i, e in enumerate(envs)]
        out, rewards, pending = [np.array(obs)], [], [False] * n
        for k in range(steps):
            row_o, row_r = [], []
            for i, e in enumerate(envs):
                if pending[i]:
                    o, _ = e.reset()
                    r, pending[i] = 0.0, False
                else:
                    o, r, te, tr, _ = e.step(actions[k, i])
                    pending[i] = te or tr
                row_o.append(o)
                row_r.append(r)
            out.append(np.array(row_o))
            rewards.append(np.array(row_r))
        return np.array(out), np.array(rewards)

    o1, r1 = run_vec(1)
    o2, r2 = run_vec(2)
    os_, rs = run_singles()
    assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    assert np.array_equal(o1, os_) and np.array_equal(r1, rs)


def test_next_step_autoreset():
    venv = TiltsitterVectorEnv(num_envs=2, task="Hover", num_threads=2, task_options={"episode_time": 0.05})
    venv.reset(seed=5)
    act = np.zeros((2, 6), dtype=np.float32)
    for _ in range(4):
        _, _, term, trunc, _ = venv.step(act)
        assert not trunc.any() and not term.any()
    obs, r, term, trunc, info = venv.step(act)
    assert trunc.all() and not term.any()
    assert [tiltsitter.envs.TERMINATION_NAMES[c] for c in info["termination"]] == ["time_limit"] * 2
    # The reset step: reset observation, reward 0, not done, action ignored.
    obs, r, term, trunc, info = venv.step(np.full((2, 6), 0.9, dtype=np.float32))
    assert (r == 0).all() and not term.any() and not trunc.any()
    assert (info["t"] == 0).all()
    single = gym.make("tiltsitter/Hover-v0", task_options={"episode_time": 0.05})
    single.reset(seed=5)
    second, _ = single.reset()
    assert np.array_equal(obs[0], second)


def test_returned_views_stay_valid_for_one_more_call():
    venv = TiltsitterVectorEnv(num_envs=2, task="Hover", num_threads=1, copy=False)
    obs0, _ = venv.reset(seed=0)
    kept = obs0.copy()
    obs1, *_ = venv.step(np.zeros((2, 6), dtype=np.float32))
    assert np.array_equal(obs0, kept)  # still the reset observation
    assert not np.shares_memory(obs0, obs1)
    copied = TiltsitterVectorEnv(num_envs=2, task="Hover", copy=True)
    a, _ = copied.reset(seed=0)
    b, *_ = copied.step(np.zeros((2, 6), dtype=np.float32))
    c, *_ = copied.step(np.zeros((2, 6), dtype=np.float32))
    assert not np.shares_memory(a, c)


def test_reset_mask_resets_only_the_masked_envs():
    venv = TiltsitterVectorEnv(num_envs=3, task="Hover")
    venv.reset(seed=1)
    stepped, *_ = venv.step(np.zeros((3, 6), dtype=np.float32))
    stepped = stepped.copy()
    obs, info = venv.reset(options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(obs[0], stepped[0]) and np.array_equal(obs[2], stepped[2])
    assert not np.array_equal(obs[1], stepped[1])
    assert info["t"][1] == 0 and info["t"][0] > 0


def test_reset_mask_info_masks_mark_the_reset_rows():
    venv = TiltsitterVectorEnv(num_envs=3, task="Hover")
    _, info = venv.reset(seed=1)
    assert info["_t"].all()
    venv.step(np.zeros((3, 6), dtype=np.float32))
    mask = np.array([False, True, False])
    _, info = venv.reset(options={"reset_mask": mask})
    assert np.array_equal(info["_t"], mask) and np.array_equal(info["_p_W"], mask)
    _, _, _, _, info = venv.step(np.zeros((3, 6), dtype=np.float32))
    assert info["_t"].all()


def test_vector_env_must_be_reset_before_it_steps():
    venv = TiltsitterVectorEnv(num_envs=2, task="Hover")
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 6), dtype=np.float32))
    with pytest.raises(ValueError, match=r"env\(s\) \[0\] never reset"):
        venv.reset(options={"reset_mask": np.array([False, True])})
    venv.reset(options={"reset_mask": np.array([True, True])})  # a full mask is a full reset
    venv.step(np.zeros((2, 6), dtype=np.float32))
    venv.close()
    with pytest.raises(RuntimeError, match="closed"):
        venv.step(np.zeros((2, 6), dtype=np.float32))
    with pytest.raises(RuntimeError, match="closed"):
        venv.reset()
    env = TiltsitterEnv("Hover")  # built directly, without gymnasium's order-enforcing wrapper
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(6, dtype=np.float32))


@pytest.mark.parametrize("ending, options", [("truncated", {"episode_time": 0.05}), ("terminated", {})])
def test_single_env_refuses_to_step_an_ended_episode(ending, options):
    """After terminated / truncated the single env asks for reset() (it used to go on stepping the
    crashed or timed-out plant); reset() starts a new episode that steps again."""
    env = TiltsitterEnv("Hover", task_options=options)
    env.reset(seed=0)
    off = np.full(6, -1.0, dtype=np.float32)  # no thrust: the hover ends on the ground
    for _ in range(5000):
        _, _, terminated, truncated, _ = env.step(off)
        if terminated or truncated:
            break
    assert (terminated, truncated) == (ending == "terminated", ending == "truncated")
    with pytest.raises(gym.error.ResetNeeded, match=f"ended \\({ending}\\)"):
        env.step(off)
    env.reset(seed=1)
    env.step(off)


def test_seeds_are_checked_and_numpy_ints_accepted():
    venv = TiltsitterVectorEnv(num_envs=3, task="Hover")
    a, _ = venv.reset(seed=np.int64(5))
    a = a.copy()
    b, _ = venv.reset(seed=5)
    assert np.array_equal(a, b)
    for bad in (-1, 2**64 - 2, 2**64):  # env i gets seed + i: 2^64 - 2 + 2 wraps
        with pytest.raises(ValueError, match="seed"):
            venv.reset(seed=bad)
    venv.reset(seed=2**64 - 3)  # the largest that fits three envs
    with pytest.raises(TypeError, match="seed"):
        venv.reset(seed=True)
    env = TiltsitterEnv("Hover")
    o1, _ = env.reset(seed=np.uint64(7))
    o2, _ = env.reset(seed=7)
    assert np.array_equal(o1, o2)
    for bad, err in ((-1, ValueError), (2**64, ValueError), (1.5, TypeError), (True, TypeError)):
        with pytest.raises(err, match="seed"):
            env.reset(seed=bad)
    env.reset(seed=2**64 - 1)


def test_a_config_passed_in_is_not_changed():
    cfg = tiltsitter.SimConfig()
    cfg.set_wind_preset("fan")
    before = cfg.to_toml()
    gym.make("tiltsitter/Hover-v0", config=cfg)  # wind="calm" by default: the env's copy gets it
    assert cfg.to_toml() == before
    env = gym.make("tiltsitter/Hover-v0", config=cfg, wind=None)  # keeps the config's wind
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert np.linalg.norm(info["wind_W"]) > 1.0  # the fan blows at every height


@pytest.mark.parametrize("task", ["Hover", "Transition"])
def test_sensors_observation_before_the_first_gps_fix_is_the_start(task):
    state = gym.make(f"tiltsitter/{task}-v0")
    sensed = gym.make(f"tiltsitter/{task}-v0", observation_source="sensors")
    o_state, info = state.reset(seed=3)
    o_sensed, _ = sensed.reset(seed=3)
    # height (entry 18) and velocity (12..14) at the reset: the start, not the origin
    assert o_sensed[18] == pytest.approx(o_state[18], abs=1e-6) and o_state[18] > 0.5
    assert np.allclose(o_sensed[12:15], o_state[12:15], atol=1e-6)
    heights = []
    for _ in range(20):  # 0.2 s: the first fix (0.1 s latency) arrives inside
        o_sensed, *_ = sensed.step(np.zeros(sensed.action_space.shape, dtype=np.float32))
        o_state, *_ = state.step(np.zeros(state.action_space.shape, dtype=np.float32))
        heights.append((o_sensed[18], o_state[18]))
    h = np.array(heights) * 5.0  # the position scale, m
    assert np.abs(h[:, 0] - h[:, 1]).max() < 1.0  # within GPS noise and latency of the truth throughout


def test_invalid_actions_raise_clear_errors():
    env = gym.make("tiltsitter/Hover-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        env.step(np.zeros(5, dtype=np.float32))
    with pytest.raises(ValueError, match=r"action\[2\] = nan"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0]))
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0, 2.0]))
    assert info["action_clipped"]
    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=4, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    a = np.zeros((4, 6), dtype=np.float32)
    a[3, 1] = np.inf
    with pytest.raises(ValueError, match="env 3"):
        venv.step(a)
    with pytest.raises(ValueError, match=r"shape \(4, 6\)"):
        venv.step(np.zeros((3, 6)))
    _, _, _, _, info = venv.step(np.full((4, 6), -1.5))
    assert info["action_clipped"].all()


@pytest.mark.parametrize("kwargs, error, match", [
    ({"action_mode": "joystick"}, ValueError, "unknown; available modes: 'actuators', 'rates', 'attitude'"),
    ({"action_mode": 3}, TypeError, "action_mode"),
    ({"residual_scale": 0}, ValueError, "residual_scale"),
    ({"residual_scale": float("nan")}, ValueError, "residual_scale"),
    ({"residual_scale": "big"}, ValueError, "residual_scale"),
    ({"control_rate": 300}, ValueError, "whole number"),
    ({"control_rate": -1}, ValueError, "positive"),
    ({"wind": "hurricane"}, ValueError, "hurricane"),
    ({"task_options": {"altitud": 3}}, ValueError, "valid keys"),
    ({"task_options": {"altitude": -3}}, ValueError, "altitude = -3"),
    ({"domain_randomization": {"mass": 2.0}}, ValueError, "mass = 2"),
    ({"domain_randomization": {"wind_presets": ["nope"]}}, ValueError, "nope"),
    ({"domain_randomization": "yes"}, TypeError, "domain_randomization"),
    ({"observation_source": "camera"}, ValueError, "observation_source"),
    ({"no_such_kwarg": 1}, TypeError, "no_such_kwarg"),
])
def test_bad_kwargs_raise(kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make("tiltsitter/Hover-v0", **kwargs)


def test_bad_render_mode_raises():
    with pytest.raises(ValueError, match="render_mode"):
        TiltsitterEnv("Hover", render_mode="ansi")
    with pytest.raises(ValueError, match="does not render"):
        TiltsitterVectorEnv(num_envs=2, render_mode="rgb_array")


def test_bad_vector_kwargs_raise():
    with pytest.raises(ValueError, match="num_threads"):
        gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point", num_threads=0)
    with pytest.raises(ValueError, match="num_envs"):
        TiltsitterVectorEnv(num_envs=0)
    assert TiltsitterVectorEnv(num_envs=2, num_threads=64).num_threads == 2  # threads beyond the envs: not started
    venv = TiltsitterVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": [1, 0]})
    with pytest.raises(ValueError, match="only 'reset_mask'"):
        venv.reset(options={"target": 1})


def test_control_rate_sets_the_step_length():
    env = gym.make("tiltsitter/Hover-v0", control_rate=50)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert info["t"] == pytest.approx(0.02)
    assert env.unwrapped.metadata["render_fps"] == 50


def test_domain_randomization_changes_the_plant_per_episode():
    env = gym.make("tiltsitter/Hover-v0", domain_randomization={"wind_presets": ["calm", "north_4"]})
    masses = {env.reset(seed=s)[1]["mass"] for s in range(5)}
    assert len(masses) == 5


def test_actions_that_are_not_real_numbers_are_refused():
    env = gym.make("tiltsitter/Hover-v0")
    env.reset(seed=0)
    venv = TiltsitterVectorEnv(num_envs=2, task="Hover")
    venv.reset(seed=0)
    for bad, dtype in [(np.full(6, "0.5"), "<U3"), (np.full(6, 0.5 + 0.5j), "complex128"),
                       (np.ones(6, dtype=bool), "bool"), ([0.0] * 5 + [None], "object"), (None, "object")]:
        with pytest.raises(TypeError, match=f"action must hold real numbers.*got dtype {dtype}"):
            env.step(bad)
        rows = bad if bad is None else np.array([bad, bad])
        with pytest.raises(TypeError, match=f"actions must hold real numbers.*got dtype {dtype}"):
            venv.step(rows)
    # Integers are numbers: accepted (and clipped to the box).
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0, 2]))
    assert info["action_clipped"]


def test_sensors_observation_takes_every_position_from_the_gps():
    """With observation_source="sensors" no entry carries the true position: the waypoint after
    the current one and the current one are both relative to the GPS fix, and Transition's error
    is the height error of the fix (the horizontal target follows the aircraft)."""
    env = gym.make("tiltsitter/Waypoints-v0", observation_source="sensors", task_options={"num_waypoints": 1})
    obs, info = env.reset(seed=3)
    gps_off = []
    for _ in range(60):
        obs, _, term, trunc, info = env.step(np.zeros(6, np.float32))
        # One waypoint: the "next" is the current one, through the same position.
        np.testing.assert_array_equal(obs[32:35], obs[15:18])
        true_error = (info["target_W"] - info["p_W"]) / 5.0
        gps_off.append(np.abs(obs[15:18] - true_error).max())
        if term or trunc:
            break
    assert max(gps_off) > 1e-3  # the GPS error shows: the entries are not the true position's
    env = gym.make("tiltsitter/Transition-v0", observation_source="sensors")
    env.reset(seed=1)
    for _ in range(100):
        obs, _, term, trunc, info = env.step(np.zeros(6, np.float32))
        assert obs[15] == 0 and obs[16] == 0
        # The height error and the height come from one (GPS) height: error = start - (-height).
        assert obs[17] == pytest.approx(-20.0 / 5.0 + obs[18], abs=1e-6)
        if term or trunc:
            break


def test_randomised_thrust_gain_is_hidden_in_the_actuator_state():
    """thrust_scale scales the propeller's force, not the motor: the observed actuator state is
    the nominal plant's for the same actions, while the flight differs."""
    only_thrust = {k: 0.0 for k in ("mass", "cg_offset", "inertia", "actuator_tau", "flap_efficiency")}
    nominal = gym.make("tiltsitter/Hover-v0", domain_randomization={**only_thrust, "thrust_scale": 0.0})
    spread = gym.make("tiltsitter/Hover-v0", domain_randomization={**only_thrust, "thrust_scale": 0.1})
    a_obs, a_info = nominal.reset(seed=4)
    b_obs, b_info = spread.reset(seed=4)
    assert a_info["thrust_scale"] == 1.0 and abs(b_info["thrust_scale"] - 1.0) > 1e-3
    rng = np.random.default_rng(0)
    for _ in range(20):
        act = rng.uniform(-1, 1, 6).astype(np.float32)
        a_obs, _, _, _, a_info = nominal.step(act)
        b_obs, _, _, _, b_info = spread.step(act)
        np.testing.assert_array_equal(a_obs[20:26], b_obs[20:26])
        np.testing.assert_array_equal(a_info["actuator_state"], b_info["actuator_state"])
    assert np.abs(a_info["v_W"] - b_info["v_W"]).max() > 1e-3  # the force differs


def test_sensors_observe_the_autopilots_actuator_model_not_the_drawn_time_constants():
    """With observation_source="sensors" entries 20..25 are the autopilot's model of the actuators
    (the nominal dynamics driven by the commands): with the time constants randomised they are the
    nominal plant's actuator state for the same actions, while the plant's own state (info) is not;
    with "state" they are the plant's."""
    only_tau = {k: 0.0 for k in ("mass", "cg_offset", "inertia", "thrust_scale", "flap_efficiency")}
    nominal = gym.make("tiltsitter/Hover-v0", observation_source="state",
                       domain_randomization={**only_tau, "actuator_tau": 0.0})
    sensed = gym.make("tiltsitter/Hover-v0", observation_source="sensors",
                      domain_randomization={**only_tau, "actuator_tau": 0.3})
    state = gym.make("tiltsitter/Hover-v0", observation_source="state",
                     domain_randomization={**only_tau, "actuator_tau": 0.3})
    a_obs, _ = nominal.reset(seed=5)
    b_obs, _ = sensed.reset(seed=5)
    c_obs, _ = state.reset(seed=5)
    np.testing.assert_array_equal(a_obs[20:26], b_obs[20:26])
    rng = np.random.default_rng(1)
    differs = 0.0
    for _ in range(20):
        act = rng.uniform(-1, 1, 6).astype(np.float32)
        a_obs, _, _, _, a_info = nominal.step(act)
        b_obs, _, _, _, b_info = sensed.step(act)
        c_obs, _, _, _, c_info = state.step(act)
        np.testing.assert_array_equal(a_obs[20:26], b_obs[20:26])
        np.testing.assert_array_equal(b_info["actuator_state"], c_info["actuator_state"])  # the same plant
        differs = max(differs, float(np.abs(b_info["actuator_state"] - a_info["actuator_state"]).max()))
        # "state" observes the plant's own actuators (normalised like the action).
        lo = np.array([-1.0996, -1.0996, 0.0, 0.0, -1.0996, -1.0996])
        hi = np.array([1.0996, 1.0996, 7.6366, 7.6366, 1.0996, 1.0996])
        np.testing.assert_allclose(c_obs[20:26], 2 * (c_info["actuator_state"] - lo) / (hi - lo) - 1, atol=1e-4)
    assert differs > 1e-3  # the drawn time constants move the plant's actuators off the model


def test_pivot_takeoff_never_pays_for_a_crash():
    """Waiting on the ground returns more than ending the episode by a crash, and the baseline
    take-off more than waiting."""
    def episode(env, policy, seed=0):
        env.reset(seed=seed)
        total = 0.0
        while True:
            _, r, term, trunc, info = env.step(policy)
            total += r
            if term or trunc:
                return total, info["termination"]
    env = gym.make("tiltsitter/PivotTakeoff-v0")
    wait, end = episode(env, np.array([0, 0, -1, -1, 0, 0], np.float32))
    assert end == "time_limit"
    for crash in ([1, 1, 1, 1, 0, 0], [-1, -1, 1, 1, 0, 0], [0, 0, 1, 1, 1, 1]):
        ret, end = episode(env, np.array(crash, np.float32))
        assert end in ("crash", "attitude", "arena")
        assert ret < wait, (crash, ret, wait)
    baseline, _ = episode(gym.make("tiltsitter/PivotTakeoff-v0", action_mode="residual"), np.zeros(6, np.float32))
    assert baseline > wait


def test_divergence_bounds_are_the_configs():
    """A hover 12 km up is inside the simulator's bounds ([sim] max_distance 1e5 m): it flies;
    a tighter max_distance ends it as diverged, naming the bound."""
    env = gym.make("tiltsitter/Hover-v0", task_options={"altitude": 12000.0})
    env.reset(seed=0)
    _, _, term, _, info = env.step(np.zeros(6, np.float32))
    assert not term and info["termination"] == "none"
    cfg = tiltsitter.load_config(None)
    cfg.load_string("[sim]\nmax_distance = 5000\n", "tight.toml")
    env = gym.make("tiltsitter/Hover-v0", config=cfg, task_options={"altitude": 12000.0})
    env.reset(seed=0)
    _, _, term, _, info = env.step(np.zeros(6, np.float32))
    assert term and info["termination"] == "diverged"
    assert str(info["divergence"]).startswith("out_of_bounds"), info["divergence"]


def test_train_ppo_smoke_runs(tmp_path):
    """The PPO example end to end for a few thousand steps (needs the optional extra `rl`)."""
    pytest.importorskip("stable_baselines3")
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "experiments" / "rl" / "train_ppo.py"
    spec = importlib.util.spec_from_file_location("train_ppo", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    summary = mod.main(["--smoke", "--out", str(tmp_path)])
    assert summary["timesteps"] >= 4096
    assert (tmp_path / "policy.zip").exists() and (tmp_path / "learning_curve.png").exists()
    # SB3's per-update log lands next to the policy (and not in a stray temp directory).
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    assert "train/approx_kl" in header and "time/total_timesteps" in header
    # The evaluation the example documents ran on both policies, from 1 m.
    for who in ("policy", "random"):
        ev = summary["eval"][who]
        assert ev["episodes"] == len(ev["pos_rms_m"]) == 10
        assert all(np.isfinite(ev["pos_rms_m"])) and 0 <= ev["full_episodes"] <= 10
    # Random actions do not hold a hover: they leave the target by metres.
    assert summary["eval"]["random"]["pos_rms_mean_m"] > 1.0


def test_one_env_object_serves_one_thread_at_a_time():
    """The C++ env releases the GIL while it steps: a second thread entering the same object used
    to crash or hang the interpreter; now it gets a RuntimeError, and separate envs run freely."""
    import threading

    def hammer(envs, vector):
        errors = []

        def loop(env):
            a = np.zeros((2, 6) if vector else 6, np.float32)
            for k in range(1500):
                try:
                    env.step(a)
                    if k % 50 == 0:
                        env.reset()
                except RuntimeError as e:
                    errors.append(str(e))

        threads = [threading.Thread(target=loop, args=(e,)) for e in envs]
        [t.start() for t in threads]
        [t.join() for t in threads]
        return errors

    for vector in (False, True):
        make = (lambda: gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point",
                                     num_threads=2)) if vector else (lambda: gym.make("tiltsitter/Hover-v0").unwrapped)
        shared = make()
        shared.reset(seed=0)
        errors = hammer([shared, shared], vector)
        assert errors and all("in use by another thread" in e for e in errors)
        own = [make(), make()]
        for e in own:
            e.reset(seed=0)
        assert hammer(own, vector) == []


@pytest.mark.parametrize("env_id, options, key", [
    ("tiltsitter/Hover-v0", {"altitude": 0.3}, "altitude - reset_radius = -0.7 m"),
    ("tiltsitter/Hover-v0", {"altitude": 2.0, "reset_radius": 5.0, "reset_distance": 1.9}, "altitude - reset_distance ="),
    ("tiltsitter/PivotLanding-v0", {"height_min": 0.01, "height_max": 0.05}, "height_min = 0.01 m"),
    ("tiltsitter/Waypoints-v0", {"altitude_min": 0.1, "altitude_max": 0.1}, "altitude_min = 0.1 m"),
])
def test_a_start_inside_the_ground_is_refused(env_id, options, key):
    with pytest.raises(ValueError, match="inside the ground") as e:
        gym.make(env_id, task_options=options)
    assert key in str(e.value)


def test_a_fixed_reset_distance_decides_the_lowest_start():
    # With reset_distance > 0 the offset has exactly that length, whatever reset_radius is.
    env = gym.make("tiltsitter/Hover-v0", task_options={"altitude": 2.0, "reset_radius": 5.0, "reset_distance": 1.0})
    env.reset(seed=0)


def test_transition_success_needs_the_forward_flight():
    """Hovering through the episode (velocity mode, zero action) met the back-phase criterion and
    counted as a success; success now also needs the forward phase flown."""
    def last_info(mode):  # one episode, seed 0, zero action; the info of its last step
        env = gym.make("tiltsitter/Transition-v0", action_mode=mode)
        env.reset(seed=0)
        while True:
            _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
            if term or trunc:
                return info

    info = last_info("velocity")
    assert info["termination"] == "time_limit" and not info["is_success"]
    # The baseline flies the transition: seed 0 ends at rest in the back phase, a success.
    assert last_info("residual")["is_success"]


def test_huge_finite_actions_are_clipped_not_called_infinite():
    env = gym.make("tiltsitter/Hover-v0").unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1e300, -1e300, 0, 0, 0, 0]))
    assert info["action_clipped"]
    with pytest.raises(ValueError, match=r"action\[0\] = inf: must be finite"):
        env.step(np.array([np.inf, 0, 0, 0, 0, 0]))
    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    _, _, _, _, info = venv.step(np.full((2, 6), 1e300))
    assert info["action_clipped"].all()


def test_vector_info_masks_are_fresh_arrays():
    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    _, _, _, _, info = venv.step(np.zeros((2, 6), np.float32))
    assert info["_t"] is not info["_p_W"]
    info["_t"][:] = False  # the caller's to edit
    venv.reset(seed=0)
    _, _, _, _, info = venv.step(np.zeros((2, 6), np.float32))
    assert info["_t"].all() and info["_p_W"].all()


def test_vector_views_are_read_only():
    """A masked reset keeps the other rows from the buffers the views show: an in-place edit of a
    returned array used to come back in a later call. The views are read-only; copy=True gives
    arrays of one's own."""
    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point", copy=False)
    obs, _ = venv.reset(seed=0)
    obs2, _, _, _, info = venv.step(np.zeros((3, 6), np.float32))
    for a in (obs, obs2, info["p_W"]):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 123
    own = gym.make_vec("tiltsitter/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point")  # copies
    o, _ = own.reset(seed=0)
    o[:] = 123  # the caller's array
    kept, _ = own.reset(options={"reset_mask": np.array([True, False, False])})
    assert not (kept[1:] == 123).any()


def test_by_default_every_call_returns_arrays_of_the_callers_own():
    """A replay buffer keeps what it is given, and gymnasium's in-place vector wrappers work."""
    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    kept = [obs]
    for _ in range(4):
        obs, reward, term, trunc, info = venv.step(np.zeros((2, 6), np.float32))
        kept.append(obs)
    assert all(not np.shares_memory(a, b) for i, a in enumerate(kept) for b in kept[i + 1:])
    assert all(a.flags.writeable for a in kept) and info["p_W"].flags.writeable
    # The stored observations are the ones each call returned: replaying the same seed gives them again.
    again = gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point", copy=False)
    o, _ = again.reset(seed=0)
    assert np.array_equal(o, kept[0])
    for k in range(1, 5):
        o, *_ = again.step(np.zeros((2, 6), np.float32))
        assert np.array_equal(o, kept[k])
    from gymnasium.wrappers import vector as vw
    wrapped = vw.ClipReward(vw.FlattenObservation(gym.make_vec("tiltsitter/Hover-v0", num_envs=2,
                                                               vectorization_mode="vector_entry_point")), 0.0, 1.0)
    wrapped.reset(seed=0)
    _, r, *_ = wrapped.step(np.zeros((2, 6), np.float32))
    assert ((0.0 <= r) & (r <= 1.0)).all()


def test_a_seed_list_may_mix_large_and_small_seeds():
    venv = TiltsitterVectorEnv(num_envs=2, task="Hover")
    a, _ = venv.reset(seed=[0, 2**64 - 1])
    single = gym.make("tiltsitter/Hover-v0")
    assert np.array_equal(a[0], single.reset(seed=0)[0]) and np.array_equal(a[1], single.reset(seed=2**64 - 1)[0])
    b, _ = venv.reset(seed=np.array([0, 2**64 - 1], dtype=object))  # numpy's array of such a list
    assert np.array_equal(a, b)
    assert np.array_equal(venv.reset(seed=(0, 2**64 - 1))[0], a)
    for bad in ([0, 2**64], [0, -1], [0, 1.0], [0, True], [0], np.array([0.0, 1.0])):
        with pytest.raises(ValueError, match=r"ints in \[0, 2\^64\)"):
            venv.reset(seed=bad)
    for bad in (object(), b"ab", "ab", {0: 1, 1: 2}, {0, 1}, (s for s in (0, 1))):
        with pytest.raises(TypeError):
            venv.reset(seed=bad)


def test_a_vector_env_in_a_child_of_fork_says_so_instead_of_hanging(tmp_path):
    """The pool's threads stay with the parent: a step in the child raises, and the child's exit
    (which drops the env) does not wait for them."""
    script = tmp_path / "fork_child.py"
    script.write_text(textwrap.dedent("""
        import os, sys
        import numpy as np
        import gymnasium as gym
        import tiltsitter  # noqa: F401
        for threads in (1, 2):
            venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point",
                                num_threads=threads)
            venv.reset(seed=0)
            venv.step(np.zeros((2, 6), np.float32))
            pid = os.fork()
            if pid == 0:
                try:
                    venv.step(np.zeros((2, 6), np.float32))
                    print(f"child {threads}: stepped", flush=True)
                except RuntimeError as e:
                    print(f"child {threads}: RuntimeError {e}", flush=True)
                sys.exit(0)  # interpreter shutdown drops the env
            _, status = os.waitpid(pid, 0)
            print(f"parent {threads}: child exit {os.waitstatus_to_exitcode(status)}", flush=True)
            venv.step(np.zeros((2, 6), np.float32))  # the parent's env still works
        print("parent done", flush=True)
    """))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "child 1: stepped" in out
    assert "child 2: RuntimeError" in out and "after fork()" in out and "num_threads = 1" in out
    assert "parent 1: child exit 0" in out and "parent 2: child exit 0" in out and "parent done" in out


def test_a_control_period_longer_than_the_episode_is_refused():
    with pytest.raises(ValueError, match=r"control period 100 s .* longer than the episode: .*episode_time = 10 s"):
        gym.make("tiltsitter/Hover-v0", control_rate=0.01)
    env = gym.make("tiltsitter/Hover-v0", control_rate=0.1)  # 10 s: one step per episode
    env.reset(seed=0)
    _, _, term, trunc, info = env.step(np.zeros(6, np.float32))
    assert (term or trunc) and info["t"] <= 10.0 + 1e-9


def test_a_refused_physics_dt_leaves_the_config_as_it_was():
    import pickle
    c = tiltsitter.SimConfig()
    before = c.physics_dt
    with pytest.raises(ValueError):
        c.physics_dt = -1.0
    assert c.physics_dt == before
    assert pickle.loads(pickle.dumps(c)).physics_dt == before


def test_sim_config_pickles_to_the_same_bits():
    import pickle
    c = tiltsitter.SimConfig()
    c.set_wind_preset("paper_outdoor")
    c.load_string("[aero]\nflap_efficiency = 0.123456789012345\n[controller]\nvariant = \"e\"\n", "x")
    back = pickle.loads(pickle.dumps(c))
    assert back.to_toml() == c.to_toml() and back.fields() == c.fields()
    a = gym.make("tiltsitter/Hover-v0", config=c, wind=None)
    b = gym.make("tiltsitter/Hover-v0", config=back, wind=None)
    oa, ob = a.reset(seed=3)[0], b.reset(seed=3)[0]
    for _ in range(20):
        assert np.array_equal(oa, ob)
        oa, ob = a.step(np.full(6, 0.1, np.float32))[0], b.step(np.full(6, 0.1, np.float32))[0]
