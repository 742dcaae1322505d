#!/usr/bin/env python3
"""Throughput of the tiltsitter envs (not a test): env-steps per second of the
C++ vector env at N = 1, 8, 64 with 1 and 2 threads, against a python loop
over N single gymnasium envs; Hover, "actuators" mode, random actions,
100 Hz control (10 physics steps per env step), next-step autoreset.
Prints the median of --repeats timed runs of --steps vector steps each.
--modes: instead, every action mode at N = 16 with 1 and 2 threads (the
controller-backed modes run the INDI loops at 500 Hz inside each env step).
The vector env returns fresh arrays (its default, copy=True); --views times
its read-only buffer views instead (copy=False).

    python bench/bench_envs.py [--steps 200] [--repeats 5] [--task Hover] [--modes] [--views]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import tiltsitter  # noqa: F401  registers the envs


def bench_vector(task, n, threads, steps, repeats, seed=0, action_mode="actuators", copy=True):
    venv = gym.make_vec(f"tiltsitter/{task}-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        num_threads=threads, action_mode=action_mode, copy=copy)
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    dim = venv.single_action_space.shape[0]
    actions = rng.uniform(-1, 1, size=(steps, n, dim)).astype(np.float32)
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            venv.step(actions[k])
        rates.append(n * steps / (time.perf_counter() - t0))
    venv.close()
    return statistics.median(rates)


def bench_python_loop(task, n, steps, repeats, seed=0):
    envs = [gym.make(f"tiltsitter/{task}-v0") for _ in range(n)]
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, n, 6)).astype(np.float32)
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            for i, e in enumerate(envs):
                _, _, term, trunc, _ = e.step(actions[k, i])
                if term or trunc:
                    e.reset()
        rates.append(n * steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="Hover")
    p.add_argument("--steps", type=int, default=200, help="vector steps per timed run")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--modes", action="store_true", help="every action mode at N = 16, 1 and 2 threads")
    p.add_argument("--views", action="store_true", help="the vector env's buffer views (copy=False)")
    args = p.parse_args()
    copy = not args.views
    if args.modes:
        print(f"task {args.task}, N = 16, random actions, {args.steps} steps x {args.repeats} repeats, "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'mode':>17} {'1 thread':>10} {'2 threads':>10} {'2/1':>6}")
        for mode in tiltsitter.envs.ACTION_MODES:
            v1 = bench_vector(args.task, 16, 1, args.steps, args.repeats, action_mode=mode, copy=copy)
            v2 = bench_vector(args.task, 16, 2, args.steps, args.repeats, action_mode=mode, copy=copy)
            print(f"{mode:>17} {v1:>10.0f} {v2:>10.0f} {v2 / v1:>6.2f}", flush=True)
        print("(env-steps per second, medians)")
        return
    print(f"task {args.task}, {args.steps} steps x {args.repeats} repeats, vector env "
          f"{'copy=True' if copy else 'copy=False (views)'}, load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores")
    print(f"{'N':>4} {'python loop':>12} {'vector 1 thr':>13} {'vector 2 thr':>13} {'2/1 thr':>8} {'2 thr/loop':>10}")
    for n in (1, 8, 64):
        loop = bench_python_loop(args.task, n, max(20, args.steps // max(1, n // 8)), args.repeats)
        v1 = bench_vector(args.task, n, 1, args.steps, args.repeats, copy=copy)
        v2 = bench_vector(args.task, n, 2, args.steps, args.repeats, copy=copy)
        print(f"{n:>4} {loop:>12.0f} {v1:>13.0f} {v2:>13.0f} {v2 / v1:>8.2f} {v2 / loop:>10.2f}", flush=True)
    print("(env-steps per second, medians)")


if __name__ == "__main__":
    main()
