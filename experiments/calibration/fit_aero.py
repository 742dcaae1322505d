"""Superseded by `tiltsitter calibrate experiments/calibration/modeling_targets.toml`.

The free aero parameters (aero.flap_efficiency, aero.jet_turning,
aero.wash_span_factor) used to be fitted here by an exhaustive grid; the fit
is now NLopt least squares in C++ (`tiltsitter calibrate`, docs/tuning.md)
over the same targets (tiltsitter.targets: the hover targets and the 16 m/s,
pitch -83 deg elevon targets), the same ranges and the same equal-weight cost
(sum of squared log(model / target)). This script checks that
modeling_targets.toml is the one generated from tiltsitter.targets and runs
the command on it; extra arguments are passed on (e.g. --out DIR).

Run:  python experiments/calibration/fit_aero.py [--out DIR]
"""
import sys
from pathlib import Path

from tiltsitter import cli, targets

TARGETS = Path(__file__).with_name("modeling_targets.toml")


def main(argv):
    if TARGETS.read_text() != targets.calibration_toml():
        print(f"{TARGETS} differs from tiltsitter.targets; regenerate it with "
              f"`python -m tiltsitter.targets > {TARGETS}`", file=sys.stderr)
        return 1
    return cli.main(["calibrate", str(TARGETS), *argv])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
