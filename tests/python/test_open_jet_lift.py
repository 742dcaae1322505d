"""experiments/calibration/open_jet_lift.py, whose numbers docs/model.md quotes against the
slipstream's momentum-turning factor: checked against its two analytic limits."""
import importlib.util
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[2] / "experiments" / "calibration" / "open_jet_lift.py"
_spec = importlib.util.spec_from_file_location("open_jet_lift", _PATH)
jet = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(jet)


def test_unbounded_stream_is_the_flat_plate():
    assert jet.lift_ratio(None) == pytest.approx(1.0, abs=1e-9)


def test_thin_jet_limit_and_wide_jet_limit():
    # A jet much thinner than the chord: the lift is that of turning its momentum, 2 h / (pi c).
    assert jet.lift_ratio(0.05) == pytest.approx(2 * 0.05 / 3.141592653589793, rel=0.02)
    # A jet much wider than the chord: the unbounded plate, less a curvature term ~ (c / h)^2.
    gap = [1.0 - jet.lift_ratio(h) for h in (5.0, 10.0)]
    assert gap[0] > 0 and gap[1] > 0
    assert gap[0] / gap[1] == pytest.approx(4.0, rel=0.1)


def test_the_values_docs_model_quotes():
    assert jet.lift_ratio(1.0) == pytest.approx(0.58, abs=0.005)
    assert jet.lift_ratio(0.5) == pytest.approx(0.32, abs=0.005)
    assert jet.lift_ratio(2.0) == pytest.approx(0.83, abs=0.005)
    ratios = [jet.lift_ratio(h) for h in (0.25, 0.5, 1.0, 2.0, 4.0)]
    assert ratios == sorted(ratios)  # a wider jet carries more lift
