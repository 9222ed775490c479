"""Oil consumption of the converged cycle (ringsim_ti.consumption): limits that must
hold exactly, monotonic physics, batch = single, and the LOC bookkeeping.

One-cycle ring-pack runs of two EA111 points supply the films, pools and gas
flows; what is checked holds for any cycle, converged or not."""
import dataclasses

import numpy as np
import pytest

from ringsim_ti.case import resolve_cases
from ringsim_ti.consumption import oil_consumption
from ringsim_ti.kernels import ring_pack as rp
from ringsim_ti.solver import run_cycles

from helpers import EA111


def fixed_cycles(cases, n):
    return [dataclasses.replace(c, numerics=dataclasses.replace(c.numerics, max_cycles=n,
                                                                min_cycles=n)) for c in cases]


@pytest.fixture(scope="module")
def pack():
    by_name = {c.name: c for c in resolve_cases(EA111)}
    # three cycles: the run starts on a clean liner above the oil ring, so the top ring
    # carries oil to its TDC position only from the second cycle on
    cases = fixed_cycles([by_name["2500rpm_100%"], by_name["5000rpm_75%"]], 3)
    gas, lube = run_cycles(cases, coupled=True)
    return cases, gas, lube


def test_loc_is_the_cycle_mean_of_the_sources_for_the_engine(pack):
    cases, gas, lube = pack
    oc = oil_consumption(cases, gas, lube)
    for m, loc in ((oc.mdot_evaporation, oc.loc_evaporation), (oc.mdot_blowback_oil,
                                                                oc.loc_blowback),
                   (oc.mdot_throwoff, oc.loc_throwoff)):
        assert np.all(m >= 0.0)
        # kg/s of one cylinder, cycle mean, times 3 cylinders, in g/h
        np.testing.assert_allclose(loc, m.mean(axis=1) * 3 * 3600.0 * 1000.0, rtol=1e-12)
    np.testing.assert_allclose(oc.loc_total, oc.loc_evaporation + oc.loc_blowback
                               + oc.loc_throwoff, rtol=1e-14)
    assert np.all(oc.loc_evaporation > 0.0) and np.all(oc.loc_blowback > 0.0)
    # fuel ratio: Table C.1 gives the WOT fuel flow only
    assert oc.loc_fuel_ratio[0] == pytest.approx(oc.loc_total[0] / 7840.0, rel=1e-6)
    assert np.isnan(oc.loc_fuel_ratio[1])
    # evaporation happens only while the top ring has uncovered oil-wetted liner
    free = lube.face_trace[:, 0, rp.TR_FREE_FILM]
    assert np.all(oc.mdot_evaporation[free == 0.0] == 0.0)


def test_throw_off_leaves_the_pool_only_on_the_upstroke(pack):
    """The ring pack throws the top ring's leading-edge pool off inside its step: the
    thrown mass is what left the pool (LT_OIL_THROWN, which closes the oil balance of
    tests/kernels/test_ring_pack.py), and only a decelerating upstroke throws."""
    cases, gas, lube = pack
    from ringsim_ti.friction import piston_motion

    motion = piston_motion(cases, gas.crank_angle)
    throw = lube.face_trace[:, 0, rp.TR_THROW]
    assert np.all(throw >= 0.0)
    assert np.all(throw[(motion[:, :, 1] >= 0) | (motion[:, :, 2] <= 0)] == 0.0)
    np.testing.assert_allclose(oil_area_per_cycle(cases, throw),
                               lube.oil_totals[:, rp.LT_OIL_THROWN], rtol=1e-9, atol=1e-30)


def oil_area_per_cycle(cases, mdot):
    """(B, n) kg/s of one cylinder, 1-deg steps -> oil per unit circumference and
    cycle [m^2], the unit of the ring pack's oil totals."""
    speed = np.array([c.operating.speed for c in cases])
    dt = np.pi / 180.0 / (speed * np.pi / 30.0)
    rho = np.array([c.oil.density for c in cases])
    circ = np.pi * np.array([c.engine.bore for c in cases])
    return mdot.sum(axis=1) * dt / (rho * circ)


def test_oil_left_above_the_top_ring_is_its_pool_at_each_tdc(pack):
    """loc_top_land is what the top ring's leading-edge pool holds when its up-stroke
    ends (once per TDC, so at most two steps of a cycle), the same oil the ring pack
    counts in LT_OIL_TOP_LAND; it is reported beside the LOC sources, not in
    loc_total (checked above)."""
    cases, gas, lube = pack
    oc = oil_consumption(cases, gas, lube)
    m = oc.mdot_top_land
    assert np.all(m >= 0.0)
    assert m.any() and np.all((m > 0).sum(axis=1) <= 2)
    steps = np.flatnonzero(m.any(axis=0))
    assert np.all(np.min(np.abs(gas.crank_angle[steps][:, None] - [0.0, 360.0, 720.0]),
                         axis=1) <= 1.0)
    np.testing.assert_allclose(oil_area_per_cycle(cases, m),
                               lube.oil_totals[:, rp.LT_OIL_TOP_LAND], rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(oc.loc_top_land, m.mean(axis=1) * 3 * 3.6e6, rtol=1e-12)


def test_no_oil_no_reverse_flow_no_vapour_pressure_give_zero(pack):
    cases, gas, lube = pack
    dry = lube.face_trace.copy()
    dry[:, 0, rp.TR_FREE_FILM] = 0.0
    oc = oil_consumption(cases, gas, dataclasses.replace(lube, face_trace=dry))
    assert np.all(oc.loc_evaporation == 0.0)
    no_back = dataclasses.replace(gas, mdot_blowback=np.minimum(gas.mdot_blowback, 0.0))
    assert np.all(oil_consumption(cases, no_back, lube).loc_blowback == 0.0)
    inert = [dataclasses.replace(c, oil=dataclasses.replace(
        c.oil, volatility=dataclasses.replace(c.oil.volatility, antoine_a=-20.0,
                                              antoine_b=1e5))) for c in cases]
    # the least volatile oil the case file allows: p_vap ~ 1e-240 bar
    assert np.all(oil_consumption(inert, gas, lube).loc_evaporation < 1e-200)


def test_hotter_liner_evaporates_more(pack):
    cases, gas, lube = pack
    base = oil_consumption(cases, gas, lube).loc_evaporation
    hot = [dataclasses.replace(c, liner=dataclasses.replace(
        c.liner, temperature=[t + 15.0 for t in c.liner.temperature])) for c in cases]
    assert np.all(oil_consumption(hot, gas, lube).loc_evaporation > 1.2 * base)


def test_thesis_diffusion_law_evaporates_far_less(pack):
    """Stokes-Einstein (eq. 123) is a liquid-phase law: ~300x below kinetic theory."""
    cases, gas, lube = pack
    se = [dataclasses.replace(c, consumption=dataclasses.replace(
        c.consumption, diffusion="stokes_einstein")) for c in cases]
    kinetic = oil_consumption(cases, gas, lube).loc_evaporation
    thesis = oil_consumption(se, gas, lube).loc_evaporation
    assert np.all(thesis < kinetic / 10.0)


def test_batch_equals_single(pack):
    cases, gas, lube = pack
    batch = oil_consumption(cases, gas, lube)
    for i, case in enumerate(cases):
        g1, l1 = run_cycles([case], coupled=True)
        single = oil_consumption([case], g1, l1)
        for name in ("mdot_evaporation", "mdot_blowback_oil", "mdot_throwoff", "loc_total"):
            np.testing.assert_allclose(getattr(single, name)[0], getattr(batch, name)[i],
                                       rtol=1e-12, atol=0.0, err_msg=name)


def test_oil_deficit_is_the_ring_pack_total_as_an_engine_mass_rate(pack):
    """loc_oil_deficit: the oil the films created per cycle (LT_OIL_DEFICIT, m^2 per unit
    circumference) as g/h of the engine: x circumference x density / (two revolutions)
    x cylinders."""
    cases, gas, lube = pack
    oc = oil_consumption(cases, gas, lube)
    assert np.all(oc.loc_oil_deficit >= 0.0)
    rev_s = 60.0 / np.array([c.operating.speed for c in cases])
    kg_per_cycle = (oc.loc_oil_deficit / 3.6e6 / np.array([c.engine.cylinders for c in cases])
                    * 2.0 * rev_s)
    area = kg_per_cycle / (np.array([c.oil.density for c in cases])
                           * np.pi * np.array([c.engine.bore for c in cases]))
    np.testing.assert_allclose(area, lube.oil_totals[:, rp.LT_OIL_DEFICIT], rtol=1e-12)
    # a starved film's shortfall is withheld from its outflow, so hardly any oil is
    # created (measured 0.4 % and 0 % of LOC here; when the pool was only clipped at
    # zero the films created ~80 times the LOC)
    assert np.all(oc.loc_oil_deficit < 0.05 * oc.loc_total)
