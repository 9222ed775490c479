"""The coupled ring-pack cycle: force balance, oil bookkeeping, batch = single, trends.

One-cycle runs of EA111 points keep the cost down (the kernel compiles once per
session); what is checked holds in every cycle, converged or not."""
import dataclasses

import numpy as np
import pytest

from ringsim_ti.case import resolve_cases
from ringsim_ti.kernels import equilibrium as eq
from ringsim_ti.kernels import ring_pack as rp
from ringsim_ti.solver import run_cycles

from helpers import EA111


def one_cycle(cases):
    return [dataclasses.replace(c, numerics=dataclasses.replace(c.numerics, max_cycles=1,
                                                                min_cycles=1)) for c in cases]


@pytest.fixture(scope="module")
def ea111():
    return {c.name: c for c in resolve_cases(EA111)}


@pytest.fixture(scope="module")
def two_points(ea111):
    cases = one_cycle([ea111["2500rpm_100%"], ea111["5000rpm_50%"]])
    gas, lube = run_cycles(cases)
    return cases, gas, lube


def test_every_step_balances_the_radial_forces(two_points):
    _, gas, lube = two_points
    assert all("radial equilibrium" not in s for s in gas.status), gas.status
    from ringsim_ti.friction import force_residual

    rel = force_residual(lube.face_trace)
    # Newton stops at the force tolerance (1e-5) or with h bracketed to 1e-5
    # relative. The bracket stop leaves a larger residual only where the film
    # load jumps: a starved face whose minimum gap equals the film it meets
    # (film present with its squeeze load just below, none just above). Those
    # steps are few and are counted in the store.
    assert np.median(rel) < 1e-4
    assert (rel > eq.FORCE_SANITY).mean() < 0.01
    np.testing.assert_allclose(lube.unbalanced_fraction, (rel > eq.FORCE_SANITY).mean(axis=(1, 2)))
    assert (lube.face_trace[:, :, rp.TR_ITER] < 100).all()


def test_the_run_starts_on_the_supply_below_the_oil_ring_and_a_clean_liner_above(two_points):
    """Start film: the supply below the oil ring's lower edge at TDC (what the TDC refill
    restores), nothing above it (only the rings bring oil there)."""
    cases, _, lube = two_points
    dz = lube.liner_z[1] - lube.liner_z[0]
    for c, start in zip(cases, lube.liner_film_start):
        # lower edge of the oil ring at TDC, from the top ring's centre (z down)
        h = [r.height for r in c.rings.values()]
        z_edge = h[0] / 2 + sum(c.piston.land_height[k] + h[k] for k in range(1, len(h)))
        below, above = lube.liner_z > z_edge + dz, lube.liner_z < z_edge - dz
        assert below.sum() > 0.8 * c.engine.stroke / dz and above.sum() > 10.0e-3 / dz
        np.testing.assert_array_equal(start[below], c.liner.oil_supply)
        np.testing.assert_array_equal(start[above], 0.0)


def test_oil_bookkeeping_is_exact(two_points, ea111):
    cases, _, lube = two_points
    dz = lube.liner_z[1] - lube.liner_z[0]
    initial = lube.liner_film_start.sum(axis=1) * dz      # no pools at the start
    final = lube.liner_film.sum(axis=1) * dz + lube.pools.sum(axis=(1, 2))
    tot = lube.oil_totals
    expected = (tot[:, rp.LT_OIL_SUPPLIED] - tot[:, rp.LT_OIL_DRAINED]
                + tot[:, rp.LT_OIL_SQUEEZE] + tot[:, rp.LT_OIL_DEFICIT]
                - tot[:, rp.LT_OIL_THROWN])
    throughput = tot[:, rp.LT_OIL_SUPPLIED] + initial
    np.testing.assert_allclose(final - initial, expected, rtol=0, atol=1e-9 * throughput.max())
    assert (tot[:, rp.LT_OIL_SUPPLIED] > 0).all() and (tot[:, rp.LT_OIL_DRAINED] > 0).all()


def test_friction_dissipates_and_films_are_physical(two_points):
    _, _, lube = two_points
    assert (lube.fmep > 0).all()
    assert (lube.fmep_hd >= 0).all() and (lube.fmep_ct >= 0).all()
    # a ring whose face gas load exceeds tension + back pressure collapses
    # radially: its film grows towards the search limit numerics.film_max
    cases = two_points[0]
    film_max = np.array([c.numerics.film_max for c in cases])[:, None, None]
    assert (lube.moft > 0).all() and (lube.moft <= film_max).all()
    assert np.median(lube.moft) < 1e-5
    # friction opposes the ring's motion relative to the liner (v > 0 down-stroke)
    from ringsim_ti.friction import piston_velocity

    v = piston_velocity(cases, np.arange(lube.moft.shape[2]) * 1.0)
    f = lube.f_friction_hd + lube.f_friction_ct
    moving = np.abs(v) > 1.0
    assert (np.sign(f[:, 0][moving]) == -np.sign(v[moving])).mean() > 0.99


def test_batch_equals_single(ea111, two_points):
    cases, gas, lube = two_points
    for i, case in enumerate(cases):
        g1, l1 = run_cycles([case])
        np.testing.assert_array_equal(l1.moft[0], lube.moft[i])
        np.testing.assert_array_equal(l1.fmep[0], lube.fmep[i])
        np.testing.assert_array_equal(g1.p_interring[0], gas.p_interring[i])


def test_lower_viscosity_lowers_hd_and_raises_asperity_friction(ea111):
    """Thesis ch. 7.1: a thinner oil carries less (more asperity contact) but shears less."""
    base = ea111["2500rpm_100%"]
    thin_oil = {c.name: c for c in resolve_cases(EA111, ["oil=0W20"])}
    cases = one_cycle([base, thin_oil[base.name]])
    assert cases[1].name == base.name and cases[1].oil.name == "0W20"
    _, lube = run_cycles(cases)
    thick, thin = lube.fmep_hd.sum(axis=1), lube.fmep_ct.sum(axis=1)
    assert thick[1] < thick[0]
    assert thin[1] > thin[0]


def test_rail_edges_facing_the_expander_meet_the_supply_film(ea111):
    """Three-piece oil ring: the oil held between the rails (expander-spacer) wets the rail
    edge facing it, the top rail's on the down-stroke and the bottom rail's on the
    up-stroke; the top rail's up-stroke meets only the film the scraper left."""
    from ringsim_ti.friction import piston_velocity

    base = ea111["2500rpm_100%"]
    # a supply film thinner than a rail's leading-edge gap (h_min + crown ~ 1.1-1.4 um):
    # the wetted inlet then sits where the gap equals the film met, which shows that film
    supply = 1.0e-6
    case = dataclasses.replace(base, liner=dataclasses.replace(base.liner, oil_supply=supply))
    cases = one_cycle([case])
    _, lube = run_cycles(cases)
    tr = lube.face_trace[0]
    ocr = case.rings["OCR"]
    half, crown = ocr.blade_height / 2, ocr.crown_height
    v = piston_velocity(cases, np.arange(tr.shape[-1]) * 720.0 / tr.shape[-1])[0]
    top, bottom = lube.face_names.index("OCR_top_rail"), lube.face_names.index("OCR_bottom_rail")

    def inlet_gap(f):   # rails: centred parabola y = C (x / (b/2))^2
        return tr[f, rp.TR_HMIN] + crown * (tr[f, rp.TR_XIN] / half) ** 2

    down, up = v > 1.0, v < -1.0
    # in the first 2 mm of the first down-stroke the top rail still meets the liner's
    # initial fill (= supply, at the node resolution up to ~15 % more per step)
    settled = np.arange(v.size) * 720.0 / v.size > 40.0
    for f, stroke in ((top, down), (bottom, up)):
        gap_le = tr[f, rp.TR_HMIN] + crown
        starved = stroke & (gap_le > supply) & (tr[f, rp.TR_HMIN] < supply)
        assert (starved & settled).sum() > 100
        assert (inlet_gap(f)[starved] >= supply * (1 - 1e-9)).all()
        np.testing.assert_allclose(inlet_gap(f)[starved & settled], supply, rtol=1e-9)
        flooded = stroke & (gap_le <= supply)
        np.testing.assert_allclose(np.abs(tr[f, rp.TR_XIN][flooded]), half, rtol=1e-12)
    # the top rail's up-stroke edge faces the third land, not the reservoir
    assert np.median(inlet_gap(top)[up]) < 0.8 * supply
    # the reservoir's oil is counted: the liner and pool volume still closes
    dz = lube.liner_z[1] - lube.liner_z[0]
    initial = lube.liner_film_start[0].sum() * dz
    final = lube.liner_film[0].sum() * dz + lube.pools[0].sum()
    tot = lube.oil_totals[0]
    expected = (tot[rp.LT_OIL_SUPPLIED] - tot[rp.LT_OIL_DRAINED] + tot[rp.LT_OIL_SQUEEZE]
                + tot[rp.LT_OIL_DEFICIT] - tot[rp.LT_OIL_THROWN])
    assert abs(final - initial - expected) <= 1e-9 * (tot[rp.LT_OIL_SUPPLIED] + initial)
