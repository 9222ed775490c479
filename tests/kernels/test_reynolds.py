"""1D Reynolds film solver against closed forms and independent scipy solutions.

References (tests/kernels/_film_reference.py) use no ringsim code. Tolerances:
the squeeze film's quadratic pressure is reproduced exactly by the
finite-volume scheme, so only the solver tolerance is left (1e-9); the incline
slider and the parabolic face carry the O(dx^2) discretisation error, whose
size at the grids used was measured and bounded with a margin of ~3x; the
convergence order is asserted by the fitted slope of log error vs log dx.
"""
import math

import numpy as np
import pytest

from ringsim_ti.kernels import reynolds as rs

from _film_reference import incline_slider, reynolds_exit_film

TOL = 1e-13


def omega_opt(n):
    return 2.0 / (1.0 + math.sin(math.pi / (n - 1)))


def base_par(B=1, b=1.2e-3, crown=1.8e-6, U=10.0, eta=0.01):
    par = np.zeros((B, rs.N_PAR))
    par[:, rs.P_B] = b
    par[:, rs.P_CROWN] = crown
    par[:, rs.P_U] = U
    par[:, rs.P_ETA] = eta
    par[:, rs.P_HOIL] = 1.0  # flooded
    return par


def solve(par, hmin, n=201, prof=None, tol=TOL, p0=None, max_sweeps=400000):
    B = par.shape[0]
    prof = np.zeros((B, 2)) if prof is None else np.ascontiguousarray(prof)
    p = np.zeros((B, n)) if p0 is None else p0
    wk = np.zeros((B, rs.N_WK, n))
    out = np.zeros((B, rs.N_OUT))
    rs.solve_reynolds(np.ascontiguousarray(np.broadcast_to(hmin, (B,)), dtype=np.float64), par, prof,
                      p, wk, out, tol, max_sweeps, omega_opt(n), 10)
    return p, out


def incline_case(n, m=3):
    L, h_in, h_out = 1.0e-3, 3.0e-6, 1.0e-6
    par = base_par(b=L, U=5.0, eta=0.02)
    par[:, rs.P_PROFILE] = 1.0
    prof = np.linspace(h_in - h_out, 0.0, m)[None, :]  # linear: exact under linear interpolation
    p, out = solve(par, h_out, n=n, prof=prof)
    pref, Wref = incline_slider(L, h_in, h_out, 5.0, 0.02)
    xi = np.linspace(0.0, L, n)
    return p[0], out[0], pref(xi), Wref


def test_incline_slider_full_film():
    p, out, pref, Wref = incline_case(201)
    assert np.all(p[1:-1] > 0.0)  # converging wedge: no cavitation
    assert out[rs.O_XOUT] == pytest.approx(0.5e-3, abs=1e-15)
    # measured at n = 201: 3.4e-5 (pressure), 7.5e-5 (load); order: see the convergence test
    assert np.max(np.abs(p - pref)) / pref.max() < 1e-4
    assert out[rs.O_WHD] / Wref - 1.0 == pytest.approx(0.0, abs=2.5e-4)


def test_grid_convergence_second_order():
    ns = [26, 51, 101, 201]
    errs_w, errs_p = [], []
    for n in ns:
        p, out, pref, Wref = incline_case(n)
        errs_w.append(abs(out[rs.O_WHD] / Wref - 1.0))
        errs_p.append(np.max(np.abs(p - pref)) / pref.max())
    dx = 1.0 / (np.array(ns) - 1.0)
    slope_w = np.polyfit(np.log(dx), np.log(errs_w), 1)[0]
    slope_p = np.polyfit(np.log(dx), np.log(errs_p), 1)[0]
    assert 1.9 < slope_w < 2.1 and 1.9 < slope_p < 2.1, (slope_w, slope_p)


def test_squeeze_film_parallel_plates():
    L, h, V, eta = 1.5e-3, 2.0e-6, 1.0e-3, 0.015  # V = -dh/dt (approaching)
    par = base_par(b=L, crown=0.0, U=0.0, eta=eta)
    par[:, rs.P_DHDT] = -V
    n = 101
    p, out = solve(par, h, n=n)
    x = np.linspace(-0.5 * L, 0.5 * L, n)
    pref = 6.0 * eta * V / h**3 * (0.25 * L * L - x * x)
    # the scheme is exact for the quadratic pressure at the nodes; the load
    # keeps the trapezoid rule's error, exactly -A L dx^2 / 6 for p = A (L^2/4 - x^2)
    np.testing.assert_allclose(p[0], pref, rtol=0, atol=1e-9 * pref.max())
    A, dx = 6.0 * eta * V / h**3, L / (n - 1)
    assert out[0, rs.O_WHD] == pytest.approx(eta * V * L**3 / h**3 - A * L * dx * dx / 6.0, rel=1e-9)
    # mass balance: what leaves both edges is the squeezed volume rate V L
    assert out[0, rs.O_QIN] == pytest.approx(-0.5 * V * L, rel=1e-9)
    assert out[0, rs.O_QOUT] == pytest.approx(0.5 * V * L, rel=1e-9)
    assert out[0, rs.O_FILM] == 0.0  # no sliding: nothing is carried away on the liner


@pytest.fixture(scope="module")
def parabola_ref():
    return reynolds_exit_film(1.2e-3, 1.8e-6, 1.0e-6, 10.0, 0.01)


def test_parabola_reynolds_exit_against_scipy(parabola_ref):
    ref = parabola_ref
    p, out = solve(base_par(), 1.0e-6, n=201)
    o = out[0]
    # measured at n = 201: load 2.8e-5, friction 4.7e-6, outflow 2.4e-6, rupture 1.6e-9 m
    assert o[rs.O_WHD] / ref["W"] - 1.0 == pytest.approx(0.0, abs=1e-4)
    assert o[rs.O_FHD] / ref["F"] - 1.0 == pytest.approx(0.0, abs=2e-5)
    assert o[rs.O_XOUT] == pytest.approx(ref["x_c"], abs=1e-8)
    assert o[rs.O_FILM] == pytest.approx(0.5 * ref["h_c"], rel=1e-5)  # film left = h_c / 2
    assert o[rs.O_XIN] == -0.6e-3
    # cavitated zone holds p_cav = 0 and the pressure never goes below it
    x = np.linspace(-0.6e-3, 0.6e-3, 201)
    assert np.all(p[0] >= 0.0) and np.all(p[0][x > ref["x_c"] + 1.2e-5] == 0.0)
    # steady oil volume conservation over the ring passage
    assert o[rs.O_QOUT] / o[rs.O_QIN] - 1.0 == pytest.approx(0.0, abs=1e-9)


def test_parabola_grid_convergence(parabola_ref):
    ns = [51, 101, 201, 401]
    errs = []
    for n in ns:
        _, out = solve(base_par(), 1.0e-6, n=n)
        errs.append(abs(out[0, rs.O_QOUT] / parabola_ref["q"] - 1.0))
    slope = np.polyfit(np.log(1.0 / (np.array(ns) - 1.0)), np.log(errs), 1)[0]
    # the free boundary cuts cells at varying fractions, so the error is not
    # smooth in dx; measured slope of the outflow error: ~2.5
    assert slope > 1.8, slope


def test_squeeze_mass_balance_with_cavitation():
    # sliding plus approach: outflow - inflow = squeezed volume rate of the film
    par = base_par()
    V = 2e-4
    par[:, rs.P_DHDT] = -V
    n = 401
    p, out = solve(par, 1.0e-6, n=n)
    o = out[0]
    # outflow - inflow = V (x_out - x_in): the fluxes are taken at the film ends.
    # 1e-7 of the squeeze rate is 3e-9 of the through-flow (solver tolerance)
    length = o[rs.O_XOUT] - o[rs.O_XIN]
    assert (o[rs.O_QOUT] - o[rs.O_QIN]) / (V * length) == pytest.approx(1.0, abs=1e-7)
    # the film still ruptures where the reference puts it within a few cells
    assert p[0, -1] == 0.0 and 0.0 < o[rs.O_XOUT] < 0.6e-3


def test_smooth_limit_of_rough_model():
    smooth = base_par()
    rough = base_par()
    rough[:, rs.P_ROUGH] = 1.0
    rough[:, [rs.P_SIG1, rs.P_SIG2]] = 1e-13  # H ~ 1e7: every factor at its smooth limit
    rough[:, [rs.P_GAM1, rs.P_GAM2]] = 1.0
    _, o_s = solve(smooth, 1e-6)
    _, o_r = solve(rough, 1e-6)
    for col in (rs.O_WHD, rs.O_FHD, rs.O_QOUT, rs.O_XOUT):
        assert o_r[0, col] == pytest.approx(o_s[0, col], rel=1e-10)
    # and roughness matters at H ~ 2
    rough[:, [rs.P_SIG1, rs.P_SIG2]] = [0.31e-6, 0.44e-6]
    _, o_r2 = solve(rough, 1e-6)
    assert abs(o_r2[0, rs.O_WHD] / o_s[0, rs.O_WHD] - 1.0) > 0.02


def test_reversed_sliding_mirrors_the_film():
    # an asymmetric tabulated face, and its mirror image sliding the other way
    par = base_par(B=2)
    par[:, rs.P_PROFILE] = 1.0
    par[:, rs.P_U] = [7.0, -7.0]
    xs = np.linspace(-0.6e-3, 0.6e-3, 61)
    y = 1.5e-6 * ((xs - 1e-4) / 0.7e-3) ** 2
    prof = np.stack([y, y[::-1]])
    _, out = solve(par, 0.8e-6, prof=prof)
    a, b = out
    for col in (rs.O_WHD, rs.O_QIN, rs.O_QOUT, rs.O_FILM):
        assert b[col] == pytest.approx(a[col], rel=1e-12)
    assert b[rs.O_FHD] == pytest.approx(-a[rs.O_FHD], rel=1e-12)
    assert b[rs.O_XIN] == pytest.approx(-a[rs.O_XIN], rel=1e-12)
    assert b[rs.O_XOUT] == pytest.approx(-a[rs.O_XOUT], rel=1e-12)


def test_starved_inlet():
    hmin, h_oil = 1.0e-6, 1.5e-6
    flooded = base_par()
    starved = base_par()
    starved[:, rs.P_HOIL] = h_oil
    _, of = solve(flooded, hmin)
    _, os_ = solve(starved, hmin)
    # inlet where the gap equals the oil film: h_min + C (x/(b/2))^2 = h_oil
    x_in = -0.6e-3 * math.sqrt((h_oil - hmin) / 1.8e-6)
    assert os_[0, rs.O_XIN] == pytest.approx(x_in, rel=1e-12)
    ref = reynolds_exit_film(1.2e-3, 1.8e-6, hmin, 10.0, 0.01, x_in=x_in)
    assert os_[0, rs.O_WHD] == pytest.approx(ref["W"], rel=2e-4)
    assert os_[0, rs.O_WHD] < 0.8 * of[0, rs.O_WHD]
    # no oil reaching the minimum gap: empty film, the liner film passes under the ring
    starved[:, rs.P_HOIL] = 0.5e-6
    _, od = solve(starved, hmin)
    assert od[0, rs.O_WHD] == 0.0 and od[0, rs.O_FILM] == 0.5e-6


def test_batch_equals_single_and_warm_start():
    B = 6
    par = base_par(B=B)
    par[:, rs.P_U] = [10.0, -3.0, 1.0, 20.0, 5.0, -8.0]
    par[:, rs.P_OFFSET] = [0.0, 1e-4, -2e-4, 0.0, 3e-4, 0.0]
    par[:, rs.P_DHDT] = [0.0, 0.0, -1e-4, 2e-5, 0.0, 0.0]
    par[:, rs.P_HOIL] = [1.0, 1.0, 1.0, 2.0e-6, 1.0, 1.0]
    par[:, rs.P_PLEFT] = [0.0, 1e5, 0.0, 0.0, 3e5, 0.0]
    par[:, rs.P_PCAV] = [0.0, 0.0, 0.0, 0.0, 0.0, -5e4]
    par[4:, rs.P_ROUGH] = 1.0
    par[4:, rs.P_SIG1], par[4:, rs.P_SIG2] = 0.31e-6, 0.44e-6
    par[4:, rs.P_GAM1], par[4:, rs.P_GAM2] = 1.21, 2.7
    par[2, rs.P_PROFILE] = 1.0
    prof = np.zeros((B, 41))
    xs = np.linspace(-0.6e-3, 0.6e-3, 41)
    prof[2] = 2.0e-6 * (np.abs(xs) / 0.6e-3) ** 1.7
    hmin = np.array([1e-6, 0.7e-6, 1.2e-6, 0.9e-6, 1.5e-6, 0.6e-6])
    pb, ob = solve(par, hmin, n=121, prof=prof)
    for c in range(B):
        ps, os_ = solve(par[c:c + 1].copy(), hmin[c:c + 1], n=121, prof=prof[c:c + 1].copy())
        np.testing.assert_allclose(ob[c], os_[0], rtol=1e-12, atol=0)
        np.testing.assert_allclose(pb[c], ps[0], rtol=1e-12, atol=0)
    assert np.all(ob[:, rs.O_RES] <= TOL)
    # warm start from the converged solution: no sweep needed
    _, ow = solve(par, hmin, n=121, prof=prof, p0=pb.copy())
    assert np.all(ow[:, rs.O_SWEEPS] == 0)


def test_active_set_settles_the_free_boundary_in_a_few_passes():
    """The primal-dual active set solves the discrete complementarity problem exactly:
    a cavitating parabolic face (film rupture inside the face) reaches the 1e-13
    residual within a few tens of sweeps from a cold start, where projected SOR alone
    needs thousands at n = 201 (the number of sweeps counts the active-set passes)."""
    par = base_par(B=3)
    par[:, rs.P_U] = [10.0, -4.0, 2.0]
    par[:, rs.P_OFFSET] = [0.0, 2e-4, -1e-4]
    hmin = np.array([1.0e-6, 0.6e-6, 2.0e-6])
    p, out = solve(par, hmin)
    assert np.all(out[:, rs.O_RES] <= TOL)
    assert np.all(out[:, rs.O_SWEEPS] <= 40), out[:, rs.O_SWEEPS]
    # the film ruptured inside the face: the Reynolds exit condition was active
    assert np.all(np.abs(out[:, rs.O_XOUT]) < 0.5 * 1.2e-3)
