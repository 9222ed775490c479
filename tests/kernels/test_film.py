"""Ring-face equilibrium (kernels/equilibrium.py) and the film calculator (ringsim_ti/film.py).

References: the independent scipy free-boundary films of _film_reference.py
(flooded, closed-form integrals, brentq) and _starved_reference.py (flooded
or starved, mass conserving: inflow = the liner film's flux) and the classic
rigid-cylinder result with the Reynolds exit condition, W = 2.448 eta U R / h0 (one surface sliding at U;
the literature's 4.896 eta u R / h0 with the mean speed u = U/2). Tolerances:
the film's load carries ~3e-5 discretisation error at 201 nodes (measured in
test_reynolds), which moves h_min by about as much; 1e-4 is used.
"""
import argparse
import json
import math

import numpy as np
import pytest
from scipy import optimize

from ringsim_ti import film
from ringsim_ti.kernels import contact, equilibrium as eq, reynolds as rs

from _film_reference import martin_constant, reynolds_exit_film
from _starved_reference import equilibrium as starved_equilibrium

B_RING, CROWN, U, ETA = 1.2e-3, 1.8e-6, 10.0, 0.01


def test_martin_constant_of_the_reference():
    # classic: 4.896 eta u R / h0 with u = U/2 (Martin 1916; e.g. Hamrock's textbook)
    assert martin_constant() == pytest.approx(2.448, abs=1e-3)


def test_smooth_equilibrium_against_scipy_root():
    load = 4000.0
    h_ref = optimize.brentq(lambda h: reynolds_exit_film(B_RING, CROWN, h, U, ETA)["W"] - load,
                            1e-7, 1e-5, xtol=1e-18, rtol=1e-14)
    r = film.solve_film(B_RING, CROWN, U, load, ETA, smooth=True, force_tol=1e-10)
    assert bool(r["converged"])
    assert abs(float(r["residual"])) <= 1e-10
    assert float(r["load_hd"]) + float(r["load_ct"]) == pytest.approx(load, rel=1e-10)
    assert float(r["load_ct"]) == 0.0
    assert float(r["moft"]) == pytest.approx(h_ref, rel=1e-4)
    ref = reynolds_exit_film(B_RING, CROWN, float(r["moft"]), U, ETA)
    assert float(r["x_outlet"]) == pytest.approx(ref["x_c"], abs=1e-8)
    assert float(r["film_left"]) == pytest.approx(0.5 * ref["h_c"], rel=1e-5)
    # friction: the full film (the Reynolds-exit reference) and the ruptured film's
    # streamers behind it (theta eta U / h, the mass-conserving reference)
    jfo = starved_equilibrium(B_RING, CROWN, U, ETA, load, math.inf)
    assert jfo["F_full"] == pytest.approx(ref["F"], rel=1e-4)
    assert float(r["friction"]) == pytest.approx(jfo["F_full"] + jfo["F_partial_out"], rel=1e-4)


def test_film_calculator_against_classic_parabolic_slider():
    # C/h0 ~ 400: the finite inlet costs ~0.6 % of the infinite-inlet load
    b, C = 1.2e-3, 1.8e-6
    R = (0.5 * b) ** 2 / (2.0 * C)
    h0 = C / 400.0
    load = 2.448 * ETA * U * R / h0
    r = film.solve_film(b, C, U, load, ETA, smooth=True, nodes=801)
    assert bool(r["converged"])
    assert float(r["moft"]) / h0 == pytest.approx(1.0, abs=1e-2)
    h_ref = optimize.brentq(lambda h: reynolds_exit_film(b, C, h, U, ETA)["W"] - load,
                            0.5 * h0, 2.0 * h0, xtol=1e-20, rtol=1e-14)
    assert float(r["moft"]) == pytest.approx(h_ref, rel=1e-3)


def _eq_arrays(B, n):
    film_state = np.zeros((B, rs.N_FILM, n))
    film_state[:, rs.FILM_FULL] = 1.0
    return (np.zeros((B, 2)), film_state, np.zeros((B, rs.N_WK, n)),
            np.zeros((B, rs.N_OUT)), np.zeros((B, eq.N_RES)))


def test_equilibrium_kernel_balance_conservation_and_bookkeeping():
    B, n = 3, 201
    par = np.zeros((B, rs.N_PAR))
    par[:, rs.P_B], par[:, rs.P_CROWN], par[:, rs.P_ETA] = B_RING, CROWN, ETA
    par[:, rs.P_U] = [10.0, 2.0, -4.0]
    par[:, rs.P_SUPPLY] = np.abs(par[:, rs.P_U])       # flooded
    par[:, rs.P_NODES] = n
    pair = film.PAIRS["CR"]
    film.set_pair_columns(par, pair)
    w_load = np.array([3000.0, 6000.0, 2000.0])
    prof, film_state, wk, out, res = _eq_arrays(B, n)
    tol_f = 1e-9
    eq.solve_equilibrium(w_load, np.full(B, 2e-6), par, prof, contact.f52_table(), film_state, wk,
                         out, res, tol_f, 60, 1.0, 1e-10, 1e-3, 1e-5, 2 * n + 20, np.zeros(B))
    assert np.all(res[:, eq.R_CONV] == 1.0)
    assert np.all(np.abs(res[:, eq.R_FRES]) <= tol_f)
    assert np.all(np.abs(res[:, eq.R_WHD] + res[:, eq.R_WCT] - w_load) <= tol_f * w_load)
    assert np.all(res[:, eq.R_WGAS] == 0.0)           # ambient gas on both sides
    assert np.all(res[:, eq.R_ITER] >= 1) and np.all(res[:, eq.R_ITER] < 60)
    assert res[1, eq.R_WCT] > 0.0  # the slow, heavily loaded case runs in mixed lubrication
    # steady oil volume conservation over the ring passage (no squeeze)
    np.testing.assert_allclose(out[:, rs.O_QOUT], out[:, rs.O_QIN], rtol=1e-12)
    # friction along the liner's motion: viscous + mu W_ct
    np.testing.assert_allclose(res[:, eq.R_FCT], np.sign(par[:, rs.P_U]) * 0.2 * res[:, eq.R_WCT], rtol=1e-14)
    assert np.all(np.sign(res[:, eq.R_FRIC]) == np.sign(par[:, rs.P_U]))
    # the contact load is the face integral of the Greenwood-Tripp pressure at h_min
    from scipy import integrate
    h = res[1, eq.R_HMIN]
    x = np.linspace(-0.5 * B_RING, 0.5 * B_RING, 4001)
    lam = (h + CROWN * (x / (0.5 * B_RING)) ** 2) / pair["sigma_s"]
    nbs = pair["density"] * pair["beta"] * pair["sigma_s"]
    k = 16 * math.sqrt(2) * math.pi / 15 * nbs**2 * math.sqrt(pair["sigma_s"] / pair["beta"]) * pair["e_prime"]
    w_ct = integrate.simpson(k * contact.f52_exact(lam), x=x)
    assert res[1, eq.R_WCT] == pytest.approx(w_ct, rel=1e-4)


@pytest.mark.parametrize("load", [100.0, 293.0, 1000.0, 3000.0])
@pytest.mark.parametrize("h_oil", [math.inf, 1e-6, 0.5e-6, 0.25e-6])
def test_starved_and_flooded_equilibrium_against_the_mass_conserving_reference(load, h_oil):
    # the independent scipy solution of the starved parabolic ring (load balance, rupture at
    # p = dp/dx = 0, inflow = outflow) for the thesis CR geometry
    ref = starved_equilibrium(B_RING, CROWN, U, ETA, load, h_oil)
    r = film.solve_film(B_RING, CROWN, U, load, ETA, smooth=True,
                        oil_film=None if math.isinf(h_oil) else h_oil)
    assert bool(r["converged"])
    # measured at 201 nodes: moft within 1e-4, the full film's start within 0.3 %
    # of its distance from the centre, the film left 1e-12 (starved: exact) or 2e-4
    assert float(r["moft"]) == pytest.approx(ref["h0"], rel=5e-3 / 5)
    assert float(r["x_inlet"]) == pytest.approx(ref["x_a"], rel=5e-3)
    assert float(r["film_left"]) == pytest.approx(ref["film_left"], rel=5e-3)
    assert float(r["flux_out"]) == pytest.approx(float(r["flux_in"]), rel=1e-12)
    if ref["regime"] == "starved":
        assert float(r["film_left"]) == pytest.approx(h_oil, rel=1e-12)
    # friction: the full film and the ruptured film's streamers behind it (the liner's
    # film ahead of the full film does not touch the ring)
    f_ref = ref["F_full"] + ref["F_partial_out"]
    assert float(r["friction"]) == pytest.approx(f_ref, rel=1e-2)


def test_issue_example_conserves_the_starved_film():
    # ringsim film --ring-height 1.2e-3 --crown-height 1.8e-6 --speed 10 --load 293
    # --viscosity 0.01 --smooth --oil-film 0.25e-6: the old inlet left 0.119 um of 0.25 um
    r = film.solve_film(1.2e-3, 1.8e-6, 10.0, 293.0, 0.01, smooth=True, oil_film=0.25e-6)
    assert float(r["film_left"]) == pytest.approx(0.25e-6, rel=1e-12)
    # a steady starved film ruptures at the gap 2 h_oil and floats just below it
    assert 0.9 * 0.5e-6 < float(r["moft"]) < 0.5e-6


def test_batch_equals_single():
    kw = dict(oil_film=np.array([1.0, 1.0, 3e-6, 1.0, 1.0, 1.0]))  # case 2 starved
    speeds = np.array([10.0, -5.0, 8.0, 1.0, 15.0, -12.0])
    loads = np.array([3000.0, 4000.0, 2500.0, 8000.0, 5000.0, 3500.0])
    offs = np.array([0.0, 1e-4, 0.0, -2e-4, 0.0, 5e-5])
    rb = film.solve_film(B_RING, CROWN, speeds, loads, ETA, offset=offs, pair="CR", nodes=101, **kw)
    for c in range(6):
        rs1 = film.solve_film(B_RING, CROWN, speeds[c], loads[c], ETA, offset=offs[c], pair="CR",
                              nodes=101, oil_film=kw["oil_film"][c])
        for key in film.RESULT_KEYS:
            np.testing.assert_allclose(rb[key][c], rs1[key], rtol=1e-12, atol=0)
    assert np.all(rb["converged"])


def test_starvation_lowers_the_film():
    flooded = film.solve_film(B_RING, CROWN, U, 4000.0, ETA, smooth=True)
    starved = film.solve_film(B_RING, CROWN, U, 4000.0, ETA, smooth=True, oil_film=0.5e-6)
    assert bool(starved["converged"])
    assert float(starved["moft"]) < 0.9 * float(flooded["moft"])
    assert float(starved["x_inlet"]) > -0.6e-3  # the full film starts inside the face
    assert float(starved["film_left"]) < float(flooded["film_left"])


@pytest.mark.parametrize("kwargs, name", [
    (dict(ring_height=-1e-3), "ring_height"), (dict(crown_height=0.0), "crown_height"),
    (dict(load=float("nan")), "load"), (dict(viscosity=0.0), "viscosity"),
    (dict(speed=0.0), "speed"), (dict(offset=0.7e-3), "offset"), (dict(oil_film=-1e-6), "oil_film"),
    (dict(nodes=5), "nodes"), (dict(pair="XX"), "pair"),
])
def test_bad_input_raises_with_option_name(kwargs, name):
    args = dict(ring_height=1.2e-3, crown_height=1.8e-6, speed=10.0, load=4000.0, viscosity=0.01)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        film.solve_film(**args)


def _parse(argv):
    ap = argparse.ArgumentParser(prog="ringsim")
    film.add_film_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(argv)


def test_cli_json_and_table(capsys):
    base = ["film", "--ring-height", "1.2e-3", "--crown-height", "1.8e-6", "--speed", "10",
            "--load", "4000", "--viscosity", "0.01"]
    args = _parse(base + ["--smooth", "--json"])
    assert args.func(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(film.RESULT_KEYS) <= set(doc)
    direct = film.solve_film(1.2e-3, 1.8e-6, 10.0, 4000.0, 0.01, smooth=True)
    assert doc["moft"] == pytest.approx(float(direct["moft"]), rel=1e-14)
    args = _parse(base + ["--pair", "SR", "--nodes", "101", "--oil-film", "5e-6"])
    assert film.run_film(args) == 0
    text = capsys.readouterr().out
    assert "moft" in text and "N/m" in text and "film_left" in text
    with pytest.raises(SystemExit):
        _parse(base + ["--smooth", "--pair", "CR"])
