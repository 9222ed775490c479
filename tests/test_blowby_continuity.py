"""Blow-by is continuous in the ring tolerances once the rings move in their grooves.

Fine scans (50 points) of the EA111 map's gas flow (scripts/continuity_scan.py, its
SCANS ranges): no step between neighbouring points larger than 3 times the median step
(issue 15). Held here for the scans that meet it; the closing note of issue 15 gives
the scans that do not (flank_seal_gap at all three points, CR end gap at 4500 rpm WOT and
3500 rpm 50 %) and why: the top ring's exhaust-stroke motion changes regime within ~0.001 um of
flank finish (a grazing-type bifurcation of the ring dynamics, not a switch of the model:
scripts/ring_regime_transition.py), and flutter regimes begin and end along the scans
(kinks).
"""
import importlib.util

import numpy as np
import pytest

from helpers import ROOT

_spec = importlib.util.spec_from_file_location("continuity_scan",
                                               ROOT / "scripts" / "continuity_scan.py")
cs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cs)

HELD = [("rings.CR.side_clearance", "3500rpm_100%"), ("rings.CR.side_clearance", "4500rpm_100%"),
        ("rings.CR.side_clearance", "3500rpm_50%"), ("rings.CR.end_gap", "3500rpm_100%")]
N_POINTS = 50


@pytest.fixture(scope="module")
def scans():
    out = {}
    for field, lo, hi in cs.SCANS:
        points = [p for f, p in HELD if f == field]
        if points:
            out.update(cs.run_scans(N_POINTS, scans=((field, lo, hi),), points=points))
    return out


@pytest.mark.parametrize("field, point", HELD)
def test_blowby_changes_smoothly_along_the_scan(scans, field, point):
    values, blowby, status = scans[(field, point)]
    assert status == ["ok"] * N_POINTS
    assert values.size == N_POINTS
    assert cs.step_ratio(blowby) <= 3.0
    # the scan moves blow-by (a flat response would pass trivially)
    assert np.ptp(blowby) > 0.03 * blowby.mean()


def test_the_old_seating_jump_is_gone():
    """4500 rpm WOT, flank_seal_gap 3.48 -> 3.50 um jumped 6.05 -> 7.38 l/min (22 %) with
    the quasi-static seating; with the ring's motion the same 0.02 um changes blow-by by
    about what the flank flow's h^3 gives (3 x 0.02/3.5 ~ 2 %)."""
    res = cs.run_scans(2, scans=(("piston.flank_seal_gap", 3.48e-6, 3.50e-6),),
                       points=("4500rpm_100%",))
    _, bb, status = res[("piston.flank_seal_gap", "4500rpm_100%")]
    assert status == ["ok", "ok"]
    assert abs(bb[1] / bb[0] - 1) < 0.03
