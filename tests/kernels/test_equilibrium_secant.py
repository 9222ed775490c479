"""The secant-Newton of kernels/equilibrium.py against an independent root of the same
face problem.

The reference is scipy's brentq on ln h of the total load W(h) = W_hd + W_ct + W_gas
evaluated by the existing eval_face_forces kernel (the same film and contact
discretisation, so only the root finding differs). A converged search has
|W - W_load| <= tol_f W_load, hence |ln h - ln h*| <= tol_f / |d ln W / d ln h| to first
order: that bound (with 5 % for the curvature) is asserted, for every start the search
can have: no slope (difference quotient first), the slope of the face's last search,
and a slope too small or too large by a factor 20 (the safeguards must cope).
"""
import math

import numpy as np
import pytest
from scipy import optimize

from ringsim_ti import film
from ringsim_ti.kernels import contact, equilibrium as eq, reynolds as rs

N = 201
TOL_F = 1e-7
# rows: (U [m/s], load [N/m], supply [m^2/s] (inf: flooded), 1/dt [1/s])
ROWS = [(10.0, 3000.0, math.inf, 0.0),     # hydrodynamic
        (2.0, 6000.0, math.inf, 0.0),      # mixed: asperities carry part of it
        (-4.0, 2000.0, math.inf, 0.0),     # reversed sliding
        (10.0, 300.0, 2.5e-6, 0.0),        # starved
        (0.5, 20000.0, math.inf, 2.0e4)]   # slow, heavy, with the time term (squeeze)


def _par():
    B = len(ROWS)
    par = np.zeros((B, rs.N_PAR))
    par[:, rs.P_B], par[:, rs.P_CROWN], par[:, rs.P_ETA] = 1.2e-3, 1.8e-6, 0.01
    par[:, rs.P_NODES] = N
    film.set_pair_columns(par, film.PAIRS["CR"])
    for r, (u, _, q, rdt) in enumerate(ROWS):
        par[r, rs.P_U] = u
        par[r, rs.P_SUPPLY] = abs(u) * 1e3 if math.isinf(q) else q
        par[r, rs.P_RDT] = rdt
    return par


def _film_state(B):
    state = np.zeros((B, rs.N_FILM, N))
    state[:, rs.FILM_FULL] = 1.0
    state[:, rs.FILM_M0] = 0.5e-6     # the content of a previous step (read with 1/dt > 0)
    return state


def _solve(slope0):
    par = _par()
    B = len(ROWS)
    w_load = np.array([row[1] for row in ROWS])
    out, res = np.zeros((B, rs.N_OUT)), np.zeros((B, eq.N_RES))
    eq.solve_equilibrium(w_load, np.full(B, 2e-6), par, np.zeros((B, 2)), contact.f52_table(),
                         _film_state(B), np.zeros((B, rs.N_WK, N)), out, res, TOL_F, 100, 1.0,
                         1e-10, 1e-3, 1e-3, 2 * N + 20, np.ascontiguousarray(slope0, dtype=float))
    return res


def _load(r, h):
    """Total load W(h) [N/m] of row r by eval_face_forces (a cold film start each time)."""
    par = np.ascontiguousarray(_par()[r:r + 1])
    w = np.zeros(1)
    eq.eval_face_forces(np.array([h]), par, np.zeros((1, 2)), contact.f52_table(), _film_state(1),
                        np.zeros((1, rs.N_WK, N)), np.zeros((1, rs.N_OUT)), w, 2 * N + 20)
    return float(w[0])


@pytest.fixture(scope="module")
def reference():
    """Per row: the root h* (brentq in ln h to 1e-14) and d ln W / d ln h there."""
    refs = []
    for r, (_, load, _, _) in enumerate(ROWS):
        # the kernel's residual, floored where the film does not reach the face
        g = lambda v: math.log(max(_load(r, math.exp(v)), 1e-300 * load) / load)  # noqa: E731
        v = optimize.brentq(g, math.log(1e-9), math.log(1e-4), xtol=1e-14, rtol=1e-15)
        d = 1e-4
        refs.append((math.exp(v), (g(v + d) - g(v - d)) / (2 * d)))
    return refs


@pytest.fixture(scope="module")
def carried():
    """The slopes the searches end with from a difference-quotient start."""
    return _solve(np.zeros(len(ROWS)))[:, eq.R_SLOPE]


@pytest.mark.parametrize("start", ["difference", "carried", "carried/20", "carried*20"])
def test_secant_search_meets_the_force_balance_and_the_reference_root(start, reference, carried):
    slope0 = {"difference": np.zeros(len(ROWS)), "carried": carried,
              "carried/20": carried / 20.0, "carried*20": carried * 20.0}[start]
    res = _solve(slope0)
    assert np.all(res[:, eq.R_CONV] == 1.0)
    assert np.all(np.abs(res[:, eq.R_FRES]) <= TOL_F)
    for r, (h_ref, slope) in enumerate(reference):
        h = res[r, eq.R_HMIN]
        # the balance holds at the returned gap, evaluated afresh (cold film start)
        assert abs(_load(r, h) / ROWS[r][1] - 1.0) <= TOL_F * (1 + 1e-6)
        # and the gap is the root to the tolerance the force residual allows
        assert slope < 0.0
        assert abs(math.log(h / h_ref)) <= 1.05 * TOL_F / abs(slope) + 1e-13
        # the slope it ends with estimates the load's (carried to the next search)
        assert res[r, eq.R_SLOPE] == pytest.approx(slope, rel=0.2)
    # one film solve per iteration, plus the last evaluation, plus the difference point
    # of the first iteration when no slope was at hand
    extra = 1 if start == "difference" else 0
    assert np.all(res[:, eq.R_SOLVES] <= res[:, eq.R_ITER] + 1 + extra)


def test_carried_slope_saves_the_difference_solves(carried):
    # the warm start of a crank step: the right slope saves the difference point, and the
    # secant converges in no more iterations than the difference start
    cold = _solve(np.zeros(len(ROWS)))
    warm = _solve(carried)
    assert np.all(warm[:, eq.R_SOLVES] < cold[:, eq.R_SOLVES])
    assert np.all(warm[:, eq.R_ITER] <= cold[:, eq.R_ITER])
