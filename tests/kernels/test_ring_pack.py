"""The coupled ring-pack cycle: force balance, the oil balance closed by construction,
batch = single, the oil ring's reservoir and drains, trends.

One- to three-cycle runs of EA111 points keep the cost down (the kernel compiles once per
session); what is checked holds in every cycle, converged or not."""
import dataclasses

import numpy as np
import pytest

from ringsim_ti.case import resolve_cases
from ringsim_ti.kernels import equilibrium as eq
from ringsim_ti.kernels import reynolds as rs
from ringsim_ti.kernels import ring_pack as rp
from ringsim_ti.lubrication import build_lube_batch
from ringsim_ti.solver import run_cycles

from helpers import EA111


def fixed_cycles(cases, n=1):
    return [dataclasses.replace(c, numerics=dataclasses.replace(c.numerics, max_cycles=n,
                                                                min_cycles=n)) for c in cases]


@pytest.fixture(scope="module")
def ea111():
    return {c.name: c for c in resolve_cases(EA111)}


@pytest.fixture(scope="module")
def two_points(ea111):
    cases = fixed_cycles([ea111["2500rpm_100%"], ea111["5000rpm_50%"]])
    lube0 = build_lube_batch(cases)
    start = dict(liner=lube0.liner_film.copy(), pools=lube0.face_state[:, :, 1:3].copy(),
                 film=lube0.film.copy())
    gas, lube = run_cycles(cases, lube_batch=lube0)
    return cases, gas, lube, lube0, start


def held(lube_batch, liner, pools, film):
    """Oil held per case [m^2]: liner film, pools, ring films (trapezoid over each face's
    nodes), computed here from the arrays."""
    B, F = pools.shape[:2]
    dz = lube_batch.lube[:, rp.LS_DZ]
    total = liner.sum(axis=1) * dz + pools.sum(axis=(1, 2))
    par = lube_batch.par.reshape(B, F, -1)
    for f in range(F):
        n = par[:, f, rs.P_NODES].astype(int)
        m = film.reshape(B, F, rs.N_FILM, -1)[:, f, rs.FILM_M0]
        for c in range(B):
            w = np.ones(n[c])
            w[[0, -1]] = 0.5
            total[c] += (w * m[c, :n[c]]).sum() * par[c, f, rs.P_B] / (n[c] - 1)
    return total


def test_every_step_balances_the_radial_forces(two_points):
    _, gas, lube, _, _ = two_points
    assert all("radial equilibrium" not in s for s in gas.status), gas.status
    from ringsim_ti.friction import force_residual

    rel = force_residual(lube.face_trace)
    # Newton stops at the force tolerance (1e-5) or with h bracketed to 1e-5 relative;
    # the bracket stop leaves a larger residual only where the film load jumps (a set of
    # the film solve changing between two trial gaps), few steps, counted in the store
    assert np.median(rel) < 1e-4
    assert (rel > eq.FORCE_SANITY).mean() < 0.01
    np.testing.assert_allclose(lube.unbalanced_fraction, (rel > eq.FORCE_SANITY).mean(axis=(1, 2)))
    assert (lube.face_trace[:, :, rp.TR_ITER] < 100).all()
    # every film solve of every accepted step found its sets
    assert (lube.oil_totals[:, rp.LT_FILM_RESIDUAL] == 0.0).all()
    assert (lube.oil_totals[:, rp.LT_THETA_MIN] >= 0.0).all()


def test_the_run_starts_on_the_supply_below_the_oil_ring_and_a_clean_liner_above(two_points):
    """Start film: the supply below the oil ring's lower edge at TDC (what the TDC reset
    restores), nothing above it (only the rings bring oil there)."""
    cases, _, lube, _, _ = two_points
    for c, start, z in zip(cases, lube.liner_film_start, lube.liner_z):
        own = np.isfinite(z)
        dz = z[1] - z[0]
        h = [r.height for r in c.rings.values()]
        z_edge = h[0] / 2 + sum(c.piston.land_height[k] + h[k] for k in range(1, len(h)))
        below, above = own & (z > z_edge + dz), own & (z < z_edge - dz)
        assert below.sum() > 0.8 * c.engine.stroke / dz and above.sum() > 10.0e-3 / dz
        np.testing.assert_array_equal(start[below], c.liner.oil_supply)
        np.testing.assert_array_equal(start[above], 0.0)
        # each case's grid covers its own travel: top ring's top edge at TDC to one face
        # height below the oil ring at BDC
        assert z[own][0] < -h[0] / 2 and z[own][-1] > z_edge + c.engine.stroke
        np.testing.assert_array_equal(start[~own], 0.0)


def test_the_oil_balance_closes_to_round_off(two_points):
    """Per cycle: held at the start + supplied = held at the end + drained + thrown off
    + top land + evaporated + blown back, every term recomputed from the arrays where it
    can be; nothing is created or deleted."""
    cases, _, lube, lube0, start = two_points
    t = lube.oil_totals
    held_start = held(lube0, start["liner"], start["pools"], start["film"])
    held_end = held(lube0, lube.liner_film, lube.pools, lube0.film)
    np.testing.assert_allclose(t[:, rp.LT_OIL_HELD_START], held_start, rtol=1e-13)
    np.testing.assert_allclose(t[:, rp.LT_OIL_HELD_END], held_end, rtol=1e-13)
    sinks = t[:, [rp.LT_OIL_DRAINED, rp.LT_OIL_THROWN, rp.LT_OIL_TOP_LAND,
                  rp.LT_OIL_EVAPORATED, rp.LT_OIL_BLOWBACK]].sum(axis=1)
    residual = held_start + t[:, rp.LT_OIL_SUPPLIED] - sinks - held_end
    assert np.all(np.abs(residual) <= 1e-12 * t[:, rp.LT_OIL_THROUGH])
    assert np.all(t[:, [rp.LT_OIL_SUPPLIED, rp.LT_OIL_DRAINED, rp.LT_OIL_EVAPORATED,
                        rp.LT_OIL_THROUGH]] > 0)
    # the per-step traces are the totals
    oil = lube.oil_trace
    rho = np.array([c.oil.density for c in cases])
    circ = np.pi * np.array([c.engine.bore for c in cases])
    dt = np.pi / 180.0 / (np.array([c.operating.speed for c in cases]) * np.pi / 30.0)
    for col, tcol in ((rp.OT_EVAPORATION, rp.LT_OIL_EVAPORATED), (rp.OT_BLOWBACK,
                      rp.LT_OIL_BLOWBACK), (rp.OT_THROW, rp.LT_OIL_THROWN),
                      (rp.OT_TOP_LAND, rp.LT_OIL_TOP_LAND)):
        np.testing.assert_allclose(oil[:, col].sum(axis=1) * dt / (rho * circ), t[:, tcol],
                                   rtol=1e-12, atol=1e-30)


def test_the_balance_closes_over_consecutive_cycles_from_any_start(ea111):
    """Three consecutive cycles from a liner that holds a finite film between the rings
    and no splash supply below the oil ring: after each cycle the oil held is what the
    last held plus what came in minus what went out, to round-off."""
    base = ea111["2500rpm_100%"]
    case = dataclasses.replace(base, liner=dataclasses.replace(base.liner, oil_supply=0.0))
    cases = fixed_cycles([case], 1)
    lube0 = build_lube_batch(cases)
    own = np.isfinite(lube0.liner_z[0])
    patch = own & (lube0.liner_z[0] > 2e-3) & (lube0.liner_z[0] < 60e-3)
    lube0.liner_film[0, patch] = 0.5e-6
    before = held(lube0, lube0.liner_film, lube0.face_state[:, :, 1:3], lube0.film)[0]
    for _ in range(3):                       # the batch state carries on between the calls
        _, lube = run_cycles(cases, lube_batch=lube0)
        t = lube.oil_totals[0]
        after = held(lube0, lube.liner_film, lube.pools, lube0.film)[0]
        assert t[rp.LT_OIL_HELD_START] == pytest.approx(before, rel=1e-13)
        net = t[rp.LT_OIL_SUPPLIED] - (t[rp.LT_OIL_DRAINED] + t[rp.LT_OIL_THROWN]
                                       + t[rp.LT_OIL_TOP_LAND] + t[rp.LT_OIL_EVAPORATED]
                                       + t[rp.LT_OIL_BLOWBACK])
        assert abs(before + net - after) <= 1e-12 * t[rp.LT_OIL_THROUGH]
        before = after
    # no splash film: the reset below the oil ring only ever drains
    assert t[rp.LT_OIL_DRAINED] > 0.0


def test_friction_dissipates_and_films_are_physical(two_points):
    cases, _, lube, _, _ = two_points
    assert (lube.fmep > 0).all()
    assert (lube.fmep_hd >= 0).all() and (lube.fmep_ct >= 0).all()
    # a ring whose face gas load exceeds tension + back pressure collapses
    # radially: its film grows towards the search limit numerics.film_max
    film_max = np.array([c.numerics.film_max for c in cases])[:, None, None]
    assert (lube.moft > 0).all() and (lube.moft <= film_max).all()
    assert np.median(lube.moft) < 1e-5
    # friction opposes the ring's motion relative to the liner (v > 0 down-stroke)
    from ringsim_ti.friction import piston_velocity

    v = piston_velocity(cases, np.arange(lube.moft.shape[2]) * 1.0)
    f = lube.f_friction_hd + lube.f_friction_ct
    moving = np.abs(v) > 1.0
    assert (np.sign(f[:, 0][moving]) == -np.sign(v[moving])).mean() > 0.99


def test_batch_equals_single_whatever_the_neighbours(ea111, two_points):
    cases, gas, lube, _, _ = two_points
    for i, case in enumerate(cases):
        g1, l1 = run_cycles([case])
        np.testing.assert_array_equal(l1.moft[0], lube.moft[i])
        np.testing.assert_array_equal(l1.fmep[0], lube.fmep[i])
        np.testing.assert_array_equal(l1.oil_totals[0], lube.oil_totals[i])
        np.testing.assert_array_equal(g1.p_interring[0], gas.p_interring[i])
    # a neighbour with a taller top ring, fewer film nodes and a coarser liner grid
    # changes nothing of a case (each case's liner grid and node count are its own)
    a = cases[0]
    other = dataclasses.replace(
        a, rings={**a.rings, "CR": dataclasses.replace(a.rings["CR"], height=2.0e-3)},
        numerics=dataclasses.replace(a.numerics, profile_nodes=51, liner_node_spacing=50e-6))
    g2, l2 = run_cycles([other, a])
    np.testing.assert_array_equal(l2.moft[1], lube.moft[0])
    np.testing.assert_array_equal(l2.oil_totals[1], lube.oil_totals[0])
    np.testing.assert_array_equal(g2.blowby[1], gas.blowby[0])
    assert not np.array_equal(l2.moft[0], lube.moft[0])


def test_the_rails_facing_the_expander_run_flooded_and_the_upper_pool_drains(ea111):
    """Three-piece oil ring: the rail edge facing the oil held between the rails (top rail
    on the down-stroke, bottom rail on the up-stroke) runs flooded from it: its full film
    starts at that edge; what the upper rail scraped up drains into the groove at TDC."""
    from ringsim_ti.friction import piston_velocity

    cases = fixed_cycles([ea111["2500rpm_100%"]])
    _, lube = run_cycles(cases)
    tr = lube.face_trace[0]
    half = cases[0].rings["OCR"].blade_height / 2
    v = piston_velocity(cases, np.arange(tr.shape[-1]) * 720.0 / tr.shape[-1])[0]
    top = lube.face_names.index("OCR_top_rail")
    bottom = lube.face_names.index("OCR_bottom_rail")
    down, up = v > 1.0, v < -1.0
    # the inlet is at the edge facing the expander: x = +b/2 (bottom) for the top rail
    # moving down, x = -b/2 (top) for the bottom rail moving up
    np.testing.assert_allclose(tr[top, rp.TR_XIN][down], half, rtol=1e-12)
    np.testing.assert_allclose(tr[bottom, rp.TR_XIN][up], -half, rtol=1e-12)
    # the pools facing the expander hold nothing after any step
    assert np.all(tr[top, rp.TR_POOL][down] == 0.0) and np.all(tr[bottom, rp.TR_POOL][up] == 0.0)
    # the upper rail's top pool, built on the up-stroke, is gone after TDC
    assert tr[top, rp.TR_POOL][up].max() > 0.0
    assert lube.pools[0, top, 0] == tr[top, rp.TR_POOL][-1]


def test_the_top_ring_leaves_its_tdc_pool_to_the_chamber(ea111):
    """What the top ring's leading-edge pool holds when its up-stroke ends is consumed
    there (LT_OIL_TOP_LAND): once per firing and gas-exchange TDC, exactly that pool.
    A pool at the top ring's upper edge at the start (it leads from the first BDC on)
    gives it oil to carry up in the first cycle (from a clean liner the pack takes some
    15 cycles to bring oil there)."""
    cases = fixed_cycles([ea111["2500rpm_100%"]])
    lube0 = build_lube_batch(cases)
    lube0.face_state[0, 0, rp.FS_POOL_TOP] = 1.0e-6   # more than the ring takes up
    _, lube = run_cycles(cases, lube_batch=lube0)
    c = cases[0]
    dt = np.pi / 180.0 / (c.operating.speed * np.pi / 30.0)
    tl = lube.oil_trace[0, rp.OT_TOP_LAND]
    steps = np.flatnonzero(tl)
    assert steps.size >= 1 and set(steps) <= {0, 360}
    for s in steps:   # the pool after the step before, the last of the up-stroke
        assert tr_pool(lube, s - 1) == pytest.approx(
            tl[s] * dt / (c.oil.density * np.pi * c.engine.bore), rel=1e-12)


def tr_pool(lube, step):
    return lube.face_trace[0, 0, rp.TR_POOL, step]


def test_lower_viscosity_lowers_hd_and_raises_asperity_friction(ea111):
    """Thesis ch. 7.1: a thinner oil carries less (more asperity contact) but shears less."""
    base = ea111["2500rpm_100%"]
    thin_oil = {c.name: c for c in resolve_cases(EA111, ["oil=0W20"])}
    cases = fixed_cycles([base, thin_oil[base.name]])
    assert cases[1].name == base.name and cases[1].oil.name == "0W20"
    _, lube = run_cycles(cases)
    hd, ct = lube.fmep_hd.sum(axis=1), lube.fmep_ct.sum(axis=1)
    assert hd[1] < hd[0]
    assert ct[1] > ct[0]
