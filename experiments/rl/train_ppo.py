#!/usr/bin/env python3
"""Train Stable-Baselines3 PPO on tiltsitter/Hover-v0 with the C++ vector env.

    python experiments/rl/train_ppo.py --smoke           # a few thousand steps, no files needed
    python experiments/rl/train_ppo.py                   # default budget (see --timesteps)
    python experiments/rl/train_ppo.py --timesteps 3e6 --num-envs 32 --out runs/ppo_hover

Needs the optional extra: pip install .[rl]  (stable-baselines3, torch CPU).

Hyperparameters (defaults below): 16 envs x 256 steps per rollout (4096
samples), 10 epochs of minibatches of 1024, lr 3e-4, gamma 0.998, GAE 0.95,
clip 0.2, entropy 0, a 2 x 128 tanh MLP for policy and value, observations
and rewards normalised by VecNormalize. The policy commands body rates and
specific thrust ("rates" mode, flown by the INDI inner loop at 500 Hz; no
baseline position loop helps it); --action-mode actuators trains on the six
actuators instead. The episode is the Hover task's 10 s in calm air,
started within 1 m of the target.

Expected result (rates mode): gamma 0.998 and 6.8 M steps (the defaults; 26
min on the idle 2-core machine): the mean training-episode return rises from
the random policy's -467 (it leaves the 10 m arena after about 3 s) to about
+725 (from 2 M steps on it stays at 540-790, mean 690); the final evaluation (deterministic
policy, 10 calm episodes of 10 s started exactly 1 m from the target, task
option reset_distance) gives a position RMS of 0.41 m on average (0.29-0.63 m
per episode, all 10 survive), against 3.85 m for random actions (no episode
survives). Shorter horizons did worse in 25 min on a shared machine (measured
on the force model before its slipstream deflection): gamma 0.995, 3.7 M
steps: 0.53 m (0.32-1.08); gamma 0.99, 2.15 M steps: 0.80 m (0.28-2.24; slow
episodes converge, then drift off). The budget is 30 min; --max-minutes stops
a run early. The smoke mode only checks the pipeline.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tiltsitter  # noqa: F401  registers the envs


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--smoke", action="store_true", help="tiny run (4096 steps) for tests")
    p.add_argument("--timesteps", type=float, default=6.8e6, help="total env steps (default 6.8e6: the documented run)")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--num-threads", type=int, default=2)
    p.add_argument("--n-steps", type=int, default=256, help="rollout length per env")
    p.add_argument("--batch-size", type=int, default=1024)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.998, help="discount per 10 ms env step")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--wind", default="calm")
    p.add_argument("--action-mode", default="rates", help="action mode (default rates: body rates + thrust)")
    p.add_argument("--max-minutes", type=float, default=0.0, help="stop after this wall time (0: no limit)")
    p.add_argument("--out", type=Path, default=Path("runs/ppo_hover"), help="policy, curve and summary go here")
    return p.parse_args(argv)


def random_policy_return(args, episodes=8):
    env = gym.make("tiltsitter/Hover-v0", action_mode=args.action_mode, wind=args.wind)
    rng = np.random.default_rng(args.seed)
    returns = []
    for k in range(episodes):
        env.reset(seed=10_000 + k)
        total, done = 0.0, False
        while not done:
            _, r, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            total += r
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def evaluate(act, args, episodes=10, seed0=20_000):
    """Position RMS error over full Hover episodes (10 s, the run's wind) started
    exactly 1 m from the target (task option reset_distance), for a policy
    act(obs) -> action. An episode that ends early (crash, arena) counts as not
    held; its RMS is over the steps it flew."""
    env = gym.make("tiltsitter/Hover-v0", action_mode=args.action_mode, wind=args.wind,
                   task_options={"reset_distance": 1.0})
    rms, held = [], []
    for k in range(episodes):
        obs, info = env.reset(seed=seed0 + k)
        err2, done, trunc = [], False, False
        while not done:
            obs, _, term, trunc, info = env.step(act(obs))
            err2.append(float(np.sum((np.asarray(info["p_W"]) - np.asarray(info["target_W"])) ** 2)))
            done = term or trunc
        rms.append(float(np.sqrt(np.mean(err2))))
        held.append(bool(trunc and not term))
    env.close()
    return dict(episodes=episodes, start_distance_m=1.0, pos_rms_m=rms, pos_rms_mean_m=float(np.mean(rms)),
                full_episodes=int(sum(held)))


def main(argv=None):
    args = parse_args(argv)
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure as configure_logger
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    import torch

    from tiltsitter.envs.sb3 import SB3VecEnv

    if args.smoke:
        args.timesteps, args.num_envs, args.n_steps, args.batch_size = 4096, 4, 256, 256
    # One torch thread: the 2 x 128 MLP gains nothing from more, and spinning
    # OpenMP workers would compete with the env's C++ threads.
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)

    venv = gym.make_vec("tiltsitter/Hover-v0", num_envs=args.num_envs, vectorization_mode="vector_entry_point",
                        num_threads=args.num_threads, action_mode=args.action_mode, wind=args.wind)
    env = VecNormalize(VecMonitor(SB3VecEnv(venv, seed=args.seed)), norm_obs=True, norm_reward=True, gamma=args.gamma)

    baseline = random_policy_return(args)
    print(f"random policy: mean episode return {baseline:.1f}", flush=True)

    curve = []

    class Progress(BaseCallback):
        def _on_rollout_end(self):
            eps = [e["r"] for e in self.model.ep_info_buffer]
            lens = [e["l"] for e in self.model.ep_info_buffer]
            if eps:
                curve.append((self.num_timesteps, float(np.mean(eps)), float(np.mean(lens))))
                print(f"steps {self.num_timesteps:>9d}  return {np.mean(eps):8.1f}  length {np.mean(lens):6.1f}  "
                      f"({time.time() - t0:.0f} s)", flush=True)

        def _on_step(self):
            return not (args.max_minutes > 0 and time.time() - t0 > 60.0 * args.max_minutes)

    model = PPO("MlpPolicy", env, n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=10,
                learning_rate=args.lr, gamma=args.gamma, gae_lambda=0.95, clip_range=0.2, ent_coef=0.0,
                policy_kwargs=dict(net_arch=[128, 128], activation_fn=torch.nn.Tanh), seed=args.seed,
                device="cpu", verbose=0)
    # SB3's own log (losses, KL, explained variance per update) goes to OUT/progress.csv;
    # without a logger set it would create an empty SB3-<date> directory in the system temp dir.
    model.set_logger(configure_logger(str(args.out), ["csv"]))
    t0 = time.time()
    model.learn(total_timesteps=int(args.timesteps), callback=Progress())
    elapsed = time.time() - t0

    model.save(args.out / "policy")
    env.save(str(args.out / "vecnormalize.pkl"))

    # Evaluation: the deterministic policy (observations normalised with the
    # training statistics, frozen) against uniformly random actions.
    env.training = False
    space = gym.make("tiltsitter/Hover-v0", action_mode=args.action_mode).action_space
    rng = np.random.default_rng(args.seed + 1)
    ev_policy = evaluate(lambda o: model.predict(env.normalize_obs(o[None, :]), deterministic=True)[0][0], args)
    ev_random = evaluate(lambda o: rng.uniform(space.low, space.high).astype(np.float32), args)
    print(f"evaluation, started 1 m from the target, {ev_policy['episodes']} episodes: position RMS "
          f"{ev_policy['pos_rms_mean_m']:.2f} m ({ev_policy['full_episodes']} held the full episode); "
          f"random policy {ev_random['pos_rms_mean_m']:.2f} m ({ev_random['full_episodes']})", flush=True)
    summary = dict(timesteps=int(model.num_timesteps), seconds=elapsed, random_return=baseline,
                   final_return=curve[-1][1] if curve else None, curve=curve,
                   eval=dict(policy=ev_policy, random=ev_random),
                   args={k: str(v) for k, v in vars(args).items()})
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    if curve:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        fig = Figure(figsize=(6, 3.5))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        c = np.array(curve)
        ax.plot(c[:, 0], c[:, 1], label="PPO")
        ax.axhline(baseline, color="0.5", ls="--", label="random policy")
        ax.set_xlabel("env steps")
        ax.set_ylabel("mean episode return")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.out / "learning_curve.png", dpi=100)
    print(f"done: {model.num_timesteps} steps in {elapsed:.0f} s; saved to {args.out}", flush=True)
    return summary


if __name__ == "__main__":
    main()
