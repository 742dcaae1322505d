"""Lift of a thin flat plate centred in a 2D free jet of height h (still air outside),
relative to the same plate in an unbounded stream: linear thin-airfoil theory.

Lumped-vortex lattice (a vortex at 1/4 and the collocation point at 3/4 of each
panel, exact for a flat plate) plus the images the jet boundaries need: on a free
boundary the perturbation pressure, so the chordwise perturbation velocity, is
zero, which vortices of the same sign at y = +-n h give. docs/model.md compares
the ratio with the slipstream's momentum-turning factor kappa_jet of the force
model. Usage: python3 experiments/calibration/open_jet_lift.py
"""
import numpy as np


def lift_ratio(h_over_c, panels=200, images=2000):
    """Lift in the jet / lift in an unbounded stream, same angle of attack."""
    edges = np.linspace(0.0, 1.0, panels + 1)
    width = np.diff(edges)
    x_vortex = edges[:-1] + 0.25 * width
    x_colloc = edges[:-1] + 0.75 * width
    d = x_colloc[:, None] - x_vortex[None, :]
    influence = 1.0 / (2 * np.pi * d)  # upwash at the collocation points per unit circulation
    if h_over_c is not None:
        h2 = h_over_c ** 2
        for n in range(1, images + 1):
            influence += 2 * d / (2 * np.pi * (d ** 2 + n * n * h2))
        influence += 2 * d / (2 * np.pi * h2) / images  # the rest of the image sum, ~ sum 1/n^2
    gamma = np.linalg.solve(influence, np.ones(panels))  # unit upwash to cancel (V alpha = 1)
    return gamma.sum() / np.pi  # unbounded flat plate: pi c V alpha


if __name__ == "__main__":
    assert abs(lift_ratio(None) - 1.0) < 1e-9
    print("h/c   lift ratio   thin-jet limit 2h/(pi c)")
    for h in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0):
        print(f"{h:4.2f}  {lift_ratio(h):10.3f}   {2 * h / np.pi:10.3f}")
