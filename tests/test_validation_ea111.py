"""Validation against the measured EA111 blow-by (thesis Table 5).

The flank seal gap is calibrated on the 100 % load points (docs/validation.md); these tests
hold the model to the measurement where the acceptance figures say it must agree,
and to the physical trends. The part-load paired t-tests are reported by
scripts/validate_blowby.py (they do not pass yet: see cases/ea111/README.md)."""
import numpy as np
import pytest
from scipy import stats

from ringsim_ti.case import resolve_cases
from ringsim_ti.solver import run_gas

from helpers import EA111, GAS_FLOW_SETS

SPEEDS = [2500, 3000, 3500, 4000, 4500, 5000]
MEASURED = {  # Table 5 [l/min]
    0.50: [4.414, 3.918, 2.583, 2.729, 3.207, 2.106],
    0.75: [8.089, 6.241, 6.102, 5.993, 5.256, 3.484],
    1.00: [12.204, 9.763, 10.548, 10.166, 8.287, 5.593],
}
METER_ACCURACY = 2.25  # l/min, 1.5 % of the 150 l/min full scale (ch. 5.1)


@pytest.fixture(scope="module")
def computed():
    cases = [c for c in resolve_cases(EA111, GAS_FLOW_SETS) if c.operating.load >= 0.5]
    res = run_gas(cases)
    assert all(s == "ok" for s in res.status), res.status
    out = {ld: np.zeros(6) for ld in MEASURED}
    for c, bb in zip(cases, res.blowby):
        out[c.operating.load][SPEEDS.index(int(c.operating.speed))] = bb
    return out


def test_mean_absolute_error_within_meter_accuracy(computed):
    err = np.concatenate([np.abs(computed[ld] - np.array(MEASURED[ld])) for ld in MEASURED])
    assert err.mean() <= METER_ACCURACY


def test_full_load_paired_t_test_passes(computed):
    t = stats.ttest_rel(computed[1.0], MEASURED[1.0]).statistic
    assert abs(t) < stats.t.ppf(0.975, df=5)


def test_blowby_falls_with_speed_and_rises_with_load(computed):
    # the trend with speed comes out of the physics, not the fit: compare
    # the low- and high-speed halves at every load
    for ld in MEASURED:
        assert computed[ld][:3].mean() > computed[ld][3:].mean()
    for i in range(6):
        assert computed[0.5][i] < computed[0.75][i] < computed[1.0][i]
