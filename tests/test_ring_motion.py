"""Ring-motion events (ringsim_ti.ring_motion) on traces with known answers, and the
store's ring-motion variables against the gas flow's own balances."""
from types import SimpleNamespace

import numpy as np
import pytest

from ringsim_ti import ring_motion as rm
from ringsim_ti.case import resolve_cases
from ringsim_ti.results import store_contents
from ringsim_ti.solver import run_gas

from helpers import EA111, GAS_FLOW_SETS

CRANK = np.arange(720) * 1.0
S = 50e-6


def test_lift_off_angles_are_the_upward_mid_groove_crossings():
    # position 0 -> 1 over 100.3 ... 140.3 deg (crosses 0.5 at 120.3), back down over
    # 380 ... 400, up again over 600 ... 700 (crosses at 650); linear between the steps
    x = np.interp(CRANK, [0, 100.3, 140.3, 380, 400, 600, 700, 719],
                  [0, 0, 1, 1, 0, 0, 1, 1])
    lift = (x * S)[None, None, :]
    angles = rm.lift_off_angles(lift, np.array([[S]]), CRANK)
    np.testing.assert_allclose(angles[0, 0, :2], [120.3, 650.0], atol=1e-9)
    assert np.isnan(angles[0, 0, 2:]).all()


def test_flutter_counts_crossings_per_stroke():
    x = np.zeros(720)
    x[400:410] = 1.0       # four crossings inside the expansion stroke (360-540)
    x[420:430] = 1.0
    x[100:300] = 1.0       # one crossing in the intake, one in the compression stroke
    counts = rm.crossings_per_stroke((x * S)[None, None, :], np.array([[S]]), CRANK)
    assert counts[0, 0].tolist() == [1, 1, 4, 0]
    assert rm.STROKES[int(np.argmax(counts[0, 0]))] == "expansion"
    assert counts[0, 0, 2] >= rm.FLUTTER_CROSSINGS


def test_collapse_begins_where_face_load_passes_tension_plus_back_load():
    case = resolve_cases(EA111, GAS_FLOW_SETS, only=["2500rpm_100%"])[0]
    cr = case.rings["CR"]
    p0 = 1.0e5
    # chamber pressure rising linearly 1 -> 61 bar over the cycle; every volume at 1 bar
    p_cyl = (p0 + 6.0e6 * CRANK / 720.0)[None, :]
    p_vol = np.full((1, 3, 720), p0)
    gas = SimpleNamespace(p_cyl=p_cyl, p_interring=p_vol, crank_angle=CRANK,
                          gas_ring_names=["CR", "SR"], ring_lift=np.zeros((1, 2, 720)))
    # h ((p_cyl + p0)/2 - p0) = 2 F_t / bore  ->  p_cyl - p0 = 4 F_t / (bore h)
    dp = 4 * cr.tangential_force / (case.engine.bore * cr.height)
    expected = dp / 6.0e6 * 720.0
    angles = rm.collapse_angles(gas, [case])
    assert angles[0, 0, 0] == pytest.approx(expected, abs=1e-9)
    assert np.isnan(angles[0, 1]).all()      # the second ring sees no pressure difference


@pytest.fixture(scope="module")
def gas_run():
    cases = resolve_cases(EA111, GAS_FLOW_SETS, only=["2500rpm_100%", "4500rpm_50%"])
    return cases, run_gas(cases)


def test_store_ring_variables_follow_the_lift(gas_run):
    cases, gas = gas_run
    _, v = store_contents(cases, gas)
    lift = v["ring_lift"].data
    s = np.array([[c.rings[n].side_clearance for n in c.ring_names] for c in cases])
    fin = np.array([c.piston.flank_seal_gap for c in cases])[:, None, None]
    np.testing.assert_allclose(v["ring_flank"].data[:, :2], 1 - 2 * lift[:, :2] / s[:, :2, None],
                               rtol=1e-12)
    np.testing.assert_allclose(v["flank_gap_lower"].data[:, :2],
                               fin + np.maximum(lift[:, :2], 0), rtol=1e-12)
    np.testing.assert_allclose(v["flank_gap_upper"].data[:, :2],
                               fin + np.maximum(s[:, :2, None] - lift[:, :2], 0), rtol=1e-12)
    # the oil ring is not in the gas flow: NaN everywhere
    for name in ("ring_lift", "ring_flank", "leak_end_gap", "leak_flank", "lift_off_angle"):
        assert np.isnan(v[name].data[:, 2]).all()
    # the rings stay in their grooves (a few flank roughnesses into the asperities at most)
    sigma = cases[0].piston.flank_roughness
    assert lift[:, :2].min() > -3 * sigma and (lift[:, :2] - s[:, :2, None]).max() < 3 * sigma


def test_leak_paths_add_up_to_the_blowby(gas_run):
    """What passes the last sealing ring through its gap and lower flank is the blow-by
    (per cycle, the RK4-weighted integrals of the same flows)."""
    _, gas = gas_run
    total = gas.leak_end_gap[:, -1] + gas.leak_flank[:, -1]
    np.testing.assert_allclose(total, gas.mass_blowby_cycle, rtol=1e-9)
    assert (gas.leak_end_gap > 0).all() and (gas.leak_flank > 0).all()
