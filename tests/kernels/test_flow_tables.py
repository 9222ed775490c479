"""Per-row flow-factor tables (kernels/flow_tables.py) against the closed forms they
replace (kernels/flow_factors.py), over the whole H range a film can meet.

Reference: the same factors with the table switched off (par P_FTAB = 0: the closed
forms at every node), evaluated by the same kernel function. Measured largest errors
over 400 000 log-spaced H in [0.45, 6000] and the segment ends, for roughness pairs
spanning the Peklenik table (1/9 .. 9, the phi_x clamp H0 from 0.5 to 1): phi_x 1.1e-9
relative, phi_s 4e-11 of the Couette term hT/sigma + phi_s it enters, phi_f + phi_fs
8.0e-9 relative (just above H = 3, phi_f's logarithmic term), phi_fp 4e-10 absolute
(it crosses zero near H = 0.5, so relative error is no measure there). The bounds
below leave a margin of about 2.5x.
"""
import numpy as np
import pytest

from ringsim_ti.kernels import flow_tables as ft
from ringsim_ti.kernels import reynolds as rs

# (sigma1, sigma2, gamma1, gamma2): EA111 worn pair, unworn liner, the table's ends,
# isotropic, a transverse/longitudinal mix whose phi_x clamp lies above 0.5
PAIRS = [(0.31e-6, 0.44e-6, 1.21, 2.70), (0.46e-6, 0.44e-6, 0.83, 2.70),
         (0.3e-6, 0.3e-6, 1 / 9, 1 / 9), (0.2e-6, 0.5e-6, 9.0, 9.0),
         (0.4e-6, 0.1e-6, 1.0, 1.0), (0.4e-6, 0.3e-6, 0.2, 5.0), (0.3e-6, 0.4e-6, 1 / 3, 0.5)]
BOUNDS = {ft.F_PHIX: 3e-9, ft.F_PHIS: 1e-10, ft.F_FC: 2e-8, ft.F_FP: 1e-9}


def rough_par(pairs=PAIRS):
    par = np.zeros((len(pairs), rs.N_PAR))
    par[:, rs.P_ROUGH] = 1.0
    par[:, [rs.P_SIG1, rs.P_SIG2, rs.P_GAM1, rs.P_GAM2]] = pairs
    return par


def samples(par, H):
    vals = np.zeros((par.shape[0], H.size, ft.N_F))
    rs.flow_factor_samples(np.ascontiguousarray(par), np.ascontiguousarray(H), vals)
    return vals


@pytest.fixture(scope="module")
def factors():
    par = rough_par()
    tab = rs.with_flow_tables(par)
    H = np.exp(np.linspace(np.log(0.45), np.log(6000.0), 400001))
    ends = [s * (1 + e) for s in ft.H_SPLIT + (ft.H_MAX,) for e in (-2.0 ** -52, 0.0, 2.0 ** -52)]
    H = np.concatenate([H, ends, [0.5, 0.6, 1.0]])
    return H, tab, samples(tab, H), samples(par, H)


def test_tables_match_the_closed_forms(factors):
    H, tab, vt, vc = factors
    z = H / 3.0
    mean_gap = np.where(z < 1, 3 / 256 * (35 + z * (128 + z * (140 + z * z * (-70 + z * z * (
        28 - 5 * z * z))))), H)   # hT / sigma (eq. 38)
    err = {ft.F_PHIX: np.abs(vt[..., 0] / vc[..., 0] - 1),
           ft.F_PHIS: np.abs(vt[..., 1] - vc[..., 1]) / (mean_gap + vc[..., 1]),
           ft.F_FC: np.abs(vt[..., 2] / vc[..., 2] - 1),
           ft.F_FP: np.abs(vt[..., 3] - vc[..., 3])}
    for f, e in err.items():
        assert e.max() < BOUNDS[f], (f, e.max(), H[np.argmax(e.max(axis=0))])


def test_outside_the_table_the_closed_forms_are_used(factors):
    H, tab, vt, vc = factors
    h0 = tab[:, rs.N_PAR + ft.T_H0]
    outside = (H[None, :] < h0[:, None]) | (H[None, :] >= ft.H_MAX)
    assert outside.any(axis=1).all()
    np.testing.assert_array_equal(vt[outside], vc[outside])
    # the table starts at each pair's phi_x clamp: 0.5, or above it for transverse pairs
    assert h0.min() == pytest.approx(0.5, rel=1e-15) and h0.max() > 0.51


def test_smooth_rows_get_no_table():
    par = rough_par(PAIRS[:2])
    par[1, rs.P_ROUGH] = 0.0
    tab = rs.with_flow_tables(par)
    assert tab.shape == (2, rs.N_PAR_TABLE)
    assert list(tab[:, rs.P_FTAB]) == [1.0, 0.0]
    np.testing.assert_array_equal(tab[:, :rs.P_FTAB], par[:, :rs.P_FTAB])


@pytest.mark.parametrize("hmin", [0.2e-6, 0.5e-6, 2e-6, 20e-6])
def test_film_with_tables_matches_the_closed_forms(hmin):
    """A rough EA111 top-ring film (mixed to thick) solved with and without its table."""
    n = 101
    par = rough_par(PAIRS[:1])
    par[:, rs.P_B] = 1.2e-3
    par[:, rs.P_CROWN] = 1.8e-6
    par[:, rs.P_U] = 10.0
    par[:, rs.P_ETA] = 0.01
    par[:, rs.P_NODES] = n
    par[:, rs.P_SUPPLY] = 10.0 * 5e-6
    par[:, rs.P_PLEFT] = 2e5
    par[:, rs.P_PRIGHT] = 1e5
    outs = []
    for p in (par, rs.with_flow_tables(par)):
        film = np.zeros((1, rs.N_FILM, n))
        film[:, rs.FILM_FULL] = 1.0
        out = np.zeros((1, rs.N_OUT))
        rs.solve_reynolds(np.array([hmin]), p, np.zeros((1, 2)), film,
                          np.zeros((1, rs.N_WK, n)), out, 2 * n + 20)
        outs.append(out[0])
    closed, tabled = outs
    for col in (rs.O_WHD, rs.O_FHD, rs.O_QIN, rs.O_QOUT, rs.O_XIN, rs.O_XOUT):
        assert tabled[col] == pytest.approx(closed[col], rel=1e-7, abs=1e-12), col
