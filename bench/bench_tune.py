#!/usr/bin/env python3
"""Tuner throughput (not a test): evaluations per second of the pivot sweep.

Runs `tiltsitter tune` on experiments/sweeps/pivot_gains.toml with its
scenario (pivot take-off, 15 s limit, paper_outdoor wind) but --seeds tuning
seeds per evaluation and --evals evaluations, --threads threads, and reports
the median over --repeats runs of: flights per second, evaluations per second
and the projected time of the issue's budget case, 200 evaluations x 8 seeds
(target: at most 3 minutes on 2 cores). The time counted is the sweep's own
(history.csv wall_time_s summed: flights of the evaluations), plus the whole
command's wall time for reference (start-up, baseline and held-out flights).

    python bench/bench_tune.py [--evals 40] [--seeds 8] [--threads 2] [--repeats 3]
"""
from __future__ import annotations

import argparse
import csv
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def sweep_text(evals: int, seeds: int) -> str:
    text = (ROOT / "experiments" / "sweeps" / "pivot_gains.toml").read_text()
    text = re.sub(r"(?m)^maxeval = .*$", f"maxeval = {evals}", text)
    text = re.sub(r"(?m)^tuning_seeds = .*$", f"tuning_seeds = {list(range(1, seeds + 1))}", text)
    # The base file stays next to the original sweep: name it by its absolute path.
    sweeps = (ROOT / "experiments" / "sweeps").as_posix()
    text = re.sub(r'(?m)^base = "([^"/]+)"', lambda m: f'base = "{sweeps}/{m.group(1)}"', text)
    return re.sub(r"(?m)^heldout_seeds = .*$", "heldout_seeds = [1001]", text)


def run_once(evals: int, seeds: int, threads: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench.toml"
        sweep.write_text(sweep_text(evals, seeds))
        out = Path(tmp) / "out"
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "tiltsitter", "tune", str(sweep), "--out", str(out),
                            "--threads", str(threads)], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"bench_tune: tune failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
        with open(out / "history.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    eval_time = sum(float(row["wall_time_s"]) for row in rows)
    return dict(evaluations=len(rows), eval_time=eval_time, wall=wall)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--evals", type=int, default=40)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    if min(a.evals, a.seeds, a.threads, a.repeats) < 1:
        p.error("--evals, --seeds, --threads and --repeats must be >= 1")
    runs = [run_once(a.evals, a.seeds, a.threads) for _ in range(a.repeats)]
    eps = statistics.median(r["evaluations"] / r["eval_time"] for r in runs)
    fps = eps * a.seeds
    budget = 200 * 8 / fps
    print(f"pivot sweep, {a.seeds} seeds per evaluation, {a.threads} threads, load average "
          f"{os.getloadavg()[0]:.1f}, median of {a.repeats} runs of {a.evals} evaluations:")
    print(f"  {eps:.2f} evaluations/s, {fps:.1f} flights/s (whole command: median "
          f"{statistics.median(r['wall'] for r in runs):.1f} s)")
    print(f"  projected 200 evaluations x 8 seeds: {budget:.0f} s (target <= 180 s)")


if __name__ == "__main__":
    main()
