#!/usr/bin/env python3
"""Brute-force cost landscape of a two-parameter sweep on its held-out seeds.

Evaluates the sweep's cost on an N x N grid over the two parameters' bounds
(log-spaced for log-scale parameters) with the held-out seeds, normalised by
the baseline's held-out flights exactly as `tiltsitter tune`'s report does, and
writes DIR/landscape.csv, DIR/landscape.png (heat map, baseline and tuned
points marked) and DIR/landscape.md (the best grid points). It answers "is
there anything better inside the bounds than what the optimiser found?"
independently of the optimiser. Cost: N^2 x 2 x (held-out seeds) flights.

    python experiments/sweeps/landscape.py experiments/sweeps/pivot_torque_gains.toml \
        --n 9 --threads 2 --out runs/landscape/pivot_torque_gains [--mark best.toml]
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from tiltsitter._core import Tuner, load_sweep


def grid_axis(p, n):
    lo, hi = float(p["lower"]), float(p["upper"])
    if p["scale"] == "log":
        return np.exp(np.linspace(math.log(lo), math.log(hi), n))
    return np.linspace(lo, hi, n)


def read_best(path, names):
    import tomllib
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    out = []
    for name, p in names:
        node = doc
        for part in p.split("."):
            node = node[part]
        out.append(float(node))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--n", type=int, default=9, help="grid points per parameter (>= 2)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--mark", type=Path, help="a best.toml of the sweep: marked on the map and evaluated too")
    a = ap.parse_args(argv)
    if a.n < 2 or a.threads < 1:
        ap.error("--n must be >= 2 and --threads >= 1")
    try:
        sweep = load_sweep(str(a.sweep))
    except Exception as e:  # noqa: BLE001  the loader's message names file, key and rule
        sys.exit(f"landscape: {e}")
    if len(sweep.params) != 2:
        sys.exit(f"landscape: {a.sweep}: {len(sweep.params)} parameters; a landscape needs exactly 2")
    tuner = Tuner(sweep, a.threads)
    px, py_ = sweep.params
    xs, ys = grid_axis(px, a.n), grid_axis(py_, a.n)
    rows = []
    total = a.n * a.n
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            c = tuner.held_out([float(x), float(y)])
            rows.append((float(x), float(y), c["tuned_cost"], c["tuned_failures"]))
            print(f"[landscape] {len(rows)}/{total}  {px['name']} = {x:.4g}  {py_['name']} = {y:.4g}  "
                  f"cost {c['tuned_cost']:.4f}", file=sys.stderr, flush=True)
    marked = None
    if a.mark:
        mx = read_best(a.mark, [(p["name"], p["path"]) for p in sweep.params])
        marked = (mx, tuner.held_out(mx)["tuned_cost"])
    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "landscape.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([px["name"], py_["name"], "heldout_cost", "failures"])
        w.writerows(rows)
    base = [float(v) for v in tuner.start_point(0)]
    best = sorted(rows, key=lambda r: r[2])[:5]
    lines = [f"# Held-out cost landscape: {sweep.name}", "",
             f"{a.n} x {a.n} grid over {px['name']} [{px['lower']:g}, {px['upper']:g}] ({px['scale']}) and "
             f"{py_['name']} [{py_['lower']:g}, {py_['upper']:g}] ({py_['scale']}); held-out seeds "
             f"{list(sweep.heldout_seeds)}; cost normalised by the baseline's held-out flights (baseline = 1).", "",
             "| rank | " + px["name"] + " | " + py_["name"] + " | held-out cost | failed flights |",
             "|---|---|---|---|---|"]
    for k, r in enumerate(best, 1):
        lines.append(f"| {k} | {r[0]:.4g} | {r[1]:.4g} | {r[2]:.4f} | {r[3]} |")
    if marked:
        lines += ["", f"Marked point ({a.mark}): {px['name']} = {marked[0][0]:.4g}, {py_['name']} = "
                      f"{marked[0][1]:.4g}: held-out cost {marked[1]:.4f}."]
    (a.out / "landscape.md").write_text("\n".join(lines) + "\n")

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(6, 4.8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    z = np.array([r[2] for r in rows]).reshape(a.n, a.n).T
    m = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis", vmin=min(0.6, z.min()), vmax=min(1.6, z.max()))
    fig.colorbar(m, ax=ax, label="held-out cost (baseline = 1)")
    ax.plot(*base, "w+", ms=12, mew=2, label="baseline")
    if marked:
        ax.plot(*marked[0], "rx", ms=10, mew=2, label="tuned")
    for axis, p in ((ax.xaxis, px), (ax.yaxis, py_)):
        if p["scale"] == "log":
            (ax.set_xscale if axis is ax.xaxis else ax.set_yscale)("log")
    ax.set_xlabel(px["name"])
    ax.set_ylabel(py_["name"])
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(a.out / "landscape.png", dpi=100)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
