"""Fit the free aero parameters of the force model to the effectiveness targets.

The data pin down neither the realised flap effectiveness nor how much of the
slipstream the wing turns or how wide it washes the wing; these three are
fitted, all others are physical (paper, airframe file or estimate).

Procedure: exhaustive grid over
    aero.flap_efficiency  in [0.1, 1.2]   (step 0.05)
    aero.jet_turning      in [0.1, 1.0]   (step 0.05)
    aero.wash_span_factor in [0.5, 2.5]   (step 0.1)
minimising the sum of squared log errors log(model / target) over the hover
targets and the 16 m/s forward-flight elevon targets of tiltsitter.targets
(trim pitch -83 deg, the angle of attack at which the wing carries the weight).
Every target counts the same; the result and the residual table are printed.

Run:  python experiments/calibration/fit_aero.py
"""
import itertools
import math

import numpy as np

import tiltsitter
from tiltsitter import targets as tg

ROWS = {"p": 0, "q": 1, "r": 2}
FORWARD = (16.0, math.radians(-83.0))


def residuals(flap, jet, span):
    cfg = tiltsitter.SimConfig()
    cfg.load_string(f"[aero]\nflap_efficiency = {flap}\njet_turning = {jet}\nwash_span_factor = {span}\n", "fit")
    out = []
    for (v, pitch) in ((0.0, 0.0), FORWARD):
        G, _ = tiltsitter.effectiveness(cfg, v, pitch)
        for act, row, target, desc in tg.targets_at(v, pitch):
            model = G[ROWS[row], tiltsitter.ACTUATOR_NAMES.index(act)]
            out.append((f"{act}->{row} @ {v:g} m/s", target, model))
    return out


def cost(res):
    return sum(math.log(max(m * math.copysign(1, t), 1e-6) / abs(t)) ** 2 for _, t, m in res)


def main():
    grid = itertools.product(np.arange(0.1, 1.2001, 0.05), np.arange(0.1, 1.0001, 0.05), np.arange(0.5, 2.5001, 0.1))
    best = min(grid, key=lambda p: cost(residuals(*p)))
    flap, jet, span = (round(float(x), 3) for x in best)
    print(f"best: flap_efficiency = {flap}, jet_turning = {jet}, wash_span_factor = {span}")
    for name, t, m in residuals(flap, jet, span):
        print(f"  {name:<24} target {t:8.2f}  model {m:8.2f}  error {100 * (m - t) / abs(t):7.1f} %")


if __name__ == "__main__":
    main()
