"""Labyrinth gas flow [thesis ch. 4.4, eq. 4-19]: orifice, mass balance, steady
state, batching and failure isolation.

Reference values are computed here from the thesis equations (eq. 10, 12,
14-17) and formulas.md ("Gas flow pieces": kappa = 1.4 -> Laval ratio 0.52828,
f_m,max 0.48418, C_d at the Laval ratio 0.7802), never from the code under test.
"""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize

from ringsim_ti import solver
from ringsim_ti.batch import build_gas_batch
from ringsim_ti.case import resolve_cases
from ringsim_ti.constants import R_UNIVERSAL
from ringsim_ti.kernels import contact
from ringsim_ti.kernels import gasflow as gf

from helpers import GAS_FLOW_SETS

ROOT = Path(__file__).resolve().parents[2]
EA111 = ROOT / "cases" / "ea111" / "engine_map.toml"

R_GAS = R_UNIVERSAL / 0.028607  # specific gas constant of the blow-by gas (eq. 119)
KAPPA = 1.4
F52_AT_ZERO = 2.0 ** 0.75 * math.gamma(1.75) / math.sqrt(2.0 * math.pi)  # GT F_5/2(0)


# ------------------------------------------------------------------ helpers
def orifice(p_up, p_down, t_up=500.0, area=2.0e-8, r_gas=R_GAS, kappa=KAPPA):
    p_up, p_down, t_up, area = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64)
                                                     for x in (p_up, p_down, t_up, area)))
    p_up, p_down, t_up, area = (np.ascontiguousarray(x) for x in (p_up, p_down, t_up, area))
    out = np.zeros(p_up.shape)
    gf.orifice_batch(p_up, p_down, t_up, area, float(r_gas), float(kappa), out)
    return out


def cd_eq10(pr):
    return 0.85 - 0.25 * pr ** 2


def laval_ratio(kappa):  # eq. 14
    return (2 / (kappa + 1)) ** (kappa / (kappa - 1))


def fm_max_eq15(kappa):  # eq. 15
    return (2 / (kappa + 1)) ** (1 / (kappa - 1)) * math.sqrt(kappa / (kappa + 1))


def nusselt_eq12(pr, kappa):
    return math.sqrt(kappa / (kappa - 1) * (pr ** (2 / kappa) - pr ** ((kappa + 1) / kappa)))


@pytest.fixture(scope="module")
def ea111_cases():
    return resolve_cases(EA111, GAS_FLOW_SETS)   # the map's default is the coupled pack


def with_numerics(case, **kw):
    return dataclasses.replace(case, numerics=dataclasses.replace(case.numerics, **kw))


def by_name(cases, name):
    return next(c for c in cases if c.name == name)


# ------------------------------------------------------------------ orifice
def test_laval_constants_of_formulas_md():
    # guards the test's own reference formulas against formulas.md (5 digits printed)
    assert laval_ratio(1.4) == pytest.approx(0.52828, abs=5e-6)
    assert fm_max_eq15(1.4) == pytest.approx(0.48418, abs=5e-6)
    assert cd_eq10(laval_ratio(1.4)) == pytest.approx(0.7802, abs=5e-5)
    # f_m,max is the maximum of eq. 12, reached at the Laval ratio
    assert nusselt_eq12(laval_ratio(1.4), 1.4) == pytest.approx(fm_max_eq15(1.4), rel=1e-14)


def test_orifice_zero_at_equal_pressure_and_antisymmetric():
    p = np.array([1.0e5, 5.0e5, 3.0e6, 1.2e7])
    assert np.all(orifice(p, p) == 0.0)
    rng = np.random.default_rng(1)
    pu = rng.uniform(1e5, 1e7, 200)
    pd = pu * rng.uniform(0.05, 1.5, 200)
    fwd, back = orifice(pu, pd), orifice(pd, pu)
    assert np.all(np.sign(fwd) == np.sign(pu - pd))
    # same temperature both sides -> exactly the same magnitude (same arithmetic)
    np.testing.assert_array_equal(fwd, -back)


@pytest.mark.parametrize("kappa", [1.4, 1.3])
def test_orifice_choked_formula(kappa):
    pu, t, area = 4.0e6, 520.0, 3.0e-8
    pr = np.array([0.05, 0.1, 0.3, 0.45, 0.999 * laval_ratio(kappa)])
    m = orifice(pu, pu * pr, t, area, kappa=kappa)
    expected = cd_eq10(pr) * area * pu * fm_max_eq15(kappa) * np.sqrt(2 / (R_GAS * t))
    # same formula in float64, different operation order -> a few ulp
    np.testing.assert_allclose(m, expected, rtol=1e-13)
    # with f_m held at its maximum, 0.3 vs 0.1 differs only through C_d
    assert m[2] / m[1] == pytest.approx(cd_eq10(0.3) / cd_eq10(0.1), rel=1e-13)
    if kappa == 1.4:  # formulas.md's printed f_m,max (5 digits)
        ref = cd_eq10(pr[1]) * area * pu * 0.48418 * math.sqrt(2 / (R_GAS * t))
        assert m[1] == pytest.approx(ref, rel=2e-5)


def test_orifice_continuous_at_laval_ratio():
    pu = 2.0e6
    prl = laval_ratio(KAPPA)
    d = 1e-9
    lo, at, hi = orifice(pu, pu * np.array([prl * (1 - d), prl, prl * (1 + d)]))
    # f_m has zero slope at its maximum and C_d is smooth: a jump would show at
    # the 1e-6 level or above; the smooth change over 2e-9 in pr is ~4e-10
    assert abs(hi - lo) / at < 1e-8
    assert abs(at - lo) / at < 1e-8


@pytest.mark.parametrize("pr", [0.8, 0.6, 0.95])
def test_orifice_subsonic_nusselt(pr):
    pu, t, area = 1.5e6, 480.0, 2.5e-8
    m = orifice(pu, pu * pr, t, area)[()]
    expected = cd_eq10(pr) * area * pu * nusselt_eq12(pr, KAPPA) * math.sqrt(2 / (R_GAS * t))
    assert m == pytest.approx(expected, rel=1e-13)


def test_orifice_linear_band_continuous_and_to_zero():
    """The EPS_LINEAR continuation (docstring 'Regularisation') joins eq. 12 at
    1 - EPS_LINEAR and goes linearly to zero at pr = 1."""
    pu = 1.0e6
    eps = gf.EPS_LINEAR
    pr_j = 1 - eps
    f = lambda pr: cd_eq10(pr) * pu * nusselt_eq12(pr, KAPPA) * math.sqrt(2 / (R_GAS * 500.0))  # noqa
    pr_out, pr_in = pr_j * (1 - 1e-12), pr_j * (1 + 1e-12)
    m = orifice(pu, pu * np.array([pr_out, 1 - eps / 2, 1 - eps / 4, pr_in]), area=1.0)
    # just outside the band: eq. 12 (f_m is steep here, d ln f / d pr ~ 1/(2 (1 - pr))
    # ~ 500, so evaluate the reference at the same pr and allow ~1e-12)
    assert m[0] == pytest.approx(f(pr_out), rel=1e-11)
    # joint: the values just either side of 1 - EPS_LINEAR agree to ~500 x 2e-12
    assert m[3] == pytest.approx(m[0], rel=1e-8)
    # linear in (1 - pr) inside the band, times C_d(pr)
    scale = f(pr_j) / cd_eq10(pr_j)
    assert m[1] == pytest.approx(cd_eq10(1 - eps / 2) * scale * 0.5, rel=1e-12)
    assert m[2] == pytest.approx(cd_eq10(1 - eps / 4) * scale * 0.25, rel=1e-12)


# ------------------------------------------------------------------ mass balance
def gas_mass(batch, p):
    """Gas in the labyrinth volumes, m = sum p V / (R T) [kg]."""
    v = batch.volumes[:, :, gf.VOL_VOLUME]
    t = batch.volumes[:, :, gf.VOL_TEMPERATURE]
    return (p * v / (batch.scalars[:, gf.CS_R_GAS][:, None] * t)).sum(axis=1)


def test_mass_conservation_over_last_cycle(ea111_cases):
    cases = [with_numerics(by_name(ea111_cases, n), max_cycles=3, min_cycles=2)
             for n in ("2500rpm_100%", "5000rpm_25%")]
    batch = build_gas_batch(cases)
    res = solver.run_gas(cases, batch=batch)
    assert res.status == ["ok", "ok"]
    stored = gas_mass(batch, res.p_state_end) - gas_mass(batch, res.p_state_start)
    net = res.mass_from_chamber_cycle - res.mass_blowby_cycle
    # the boundary fluxes use the same RK4 weights as the states, so the balance
    # holds to rounding: ~1e-15 of the throughput per step over ~1e4 sub-steps
    assert np.all(res.mass_from_chamber_cycle > 0)
    np.testing.assert_array_less(np.abs(stored - net), 1e-9 * res.mass_from_chamber_cycle)


def test_mass_conservation_while_filling(ea111_cases):
    """Same balance in a cycle where the stored mass changes a lot: the pack,
    at crankcase pressure, is filled from a chamber held at 20 bar (one cycle
    of the kernel directly), so the check is not 0 = 0. The rings' leak rows
    close it too: the last ring's gap and lower flank carry all that leaves."""
    case = by_name(ea111_cases, "3000rpm_50%")
    b = build_gas_batch([case])
    b.p_cyl_table[:] = 20.0e5
    n_steps, n_vol, n_gas = 720, b.volumes.shape[1], b.ring_gas.shape[1]
    state = solver.start_state(b)
    p0 = state[:, :n_vol].copy()
    totals = np.zeros((1, gf.n_totals(n_gas)))
    status = np.zeros(1, dtype=np.int32)
    gf.run_gas_cycle(np.ones(1, dtype=np.int32), n_steps, 20000, 0.5, b.ring_gas, b.volumes,
                     b.scalars, b.p_cyl_table, state,
                     np.zeros((1, state.shape[1], gf.N_WORK_COLUMNS)),
                     np.zeros((1, n_vol, n_steps)), np.zeros((1, n_steps)),
                     np.zeros((1, n_steps)), np.zeros((1, n_gas, n_steps)), totals, status,
                     1, 1, contact.f52_table())
    assert status[0] == gf.STATUS_OK
    stored = gas_mass(b, state[:, :n_vol]) - gas_mass(b, p0)
    net = totals[0, gf.CT_MASS_IN] - totals[0, gf.CT_MASS_OUT]
    assert stored[0] > 1e-3 * totals[0, gf.CT_MASS_IN]  # the fill is a visible part of the throughput
    assert abs(stored[0] - net) < 1e-9 * totals[0, gf.CT_MASS_IN]
    last = gf.CT_RING_LEAK + 2 * (n_gas - 1)
    leak_out = totals[0, last] + totals[0, last + 1]
    assert abs(leak_out - totals[0, gf.CT_MASS_OUT]) < 1e-12 * totals[0, gf.CT_MASS_IN]
    assert totals[0, last] > 0 and totals[0, last + 1] > 0


# ------------------------------------------------------------------ steady state
def static_lift(force_down, clearance, sigma, scale):
    """Lift [m] at which the flank contacts carry force_down [N]: Greenwood-Tripp with the
    exact F_5/2 (scipy), continued linearly with the slope at 0 below a zero gap
    (kernels/ring_axial.py)."""
    def contact_force(gap):
        lam = gap / sigma
        if lam >= 0:
            return scale * float(contact.f52_exact(np.array([lam]))[0])
        slope = -2.5 * 2.0 ** 0.25 * math.gamma(1.25) / math.sqrt(2.0 * math.pi)  # -5/2 F_3/2(0)
        return scale * (F52_AT_ZERO + slope * lam)

    def net(z):
        return contact_force(z) - contact_force(clearance - z) - force_down
    return optimize.brentq(net, -5 * sigma, clearance + 5 * sigma, xtol=1e-16, rtol=1e-15)


def steady_reference(case, p_chamber, clearances):
    """Steady pressures (behind CR, second land, behind SR) and ring lifts for a constant
    chamber pressure and a piston at rest, solved with scipy from eq. 10-17 and the
    ring_axial docstring's statics, from the case's own geometry (not the batch arrays):
    gas on the side faces A (pbar(p_above, p_back) - pbar(p_back, p_below)) with
    pbar(p1, p2) = (2/3)(p1^2 + p1 p2 + p2^2)/(p1 + p2), A = pi (D - w) w; the lift
    where the Greenwood-Tripp flank contacts carry it; flank gaps = finish + lift
    (lower), finish + clearance - lift (upper); a ring with no clearance keeps the
    finish on both flanks."""
    bore = case.engine.bore
    r_gas = R_UNIVERSAL / case.gas.molar_mass
    kappa = case.gas.kappa
    p_cc = case.operating.crankcase_pressure
    pst = case.piston
    rings = [case.rings[n] for n in case.ring_names[:2]]
    prl = laval_ratio(kappa)
    fmax = fm_max_eq15(kappa)

    def gap_flow(k, p_u, p_d, t_u):  # eq. 9-15 with the specific R, p_u > p_d
        area = rings[k].end_gap * (bore - pst.land_diameter[k]) / 2  # eq. 11
        pr = p_d / p_u
        fm = fmax if pr <= prl else nusselt_eq12(pr, kappa)
        return cd_eq10(pr) * area * p_u * fm * math.sqrt(2 / (r_gas * t_u))

    def flank_flow(k, p_1, p_2, h):  # eq. 16-17, per unit circumference x circumference
        t = pst.groove_temperature[k]
        eta = 3.3e-7 * t ** 0.7
        circ = math.pi * (bore - rings[k].width)
        return (p_1 ** 2 - p_2 ** 2) * h ** 3 * circ / (24 * eta * r_gas * t * rings[k].width)

    def pbar(p1, p2):
        return 2.0 / 3.0 * (p1 * p1 + p1 * p2 + p2 * p2) / (p1 + p2)

    def e_prime(k):
        m = rings[k].material
        return 1.0 / ((1 - m.poisson_ratio ** 2) / m.youngs_modulus
                      + (1 - pst.poisson_ratio ** 2) / pst.youngs_modulus)

    def lift(k, p_above, p_back, p_below):
        s = clearances[k]
        if s <= 0:
            return 0.0
        area = math.pi * (bore - rings[k].width) * rings[k].width
        sig = pst.flank_roughness
        nbs = pst.flank_summit_density * pst.flank_summit_radius * sig
        scale = area * 16 * math.sqrt(2) * math.pi / 15 * nbs ** 2 * math.sqrt(
            sig / pst.flank_summit_radius) * e_prime(k)
        force = area * (pbar(p_above, p_back) - pbar(p_back, p_below))
        return static_lift(force, s, sig, scale)

    def flank_gaps(k, z):
        s = clearances[k]
        fin = pst.flank_seal_gap
        if s <= 0:
            return fin, fin
        return fin + max(s - z, 0.0), fin + max(z, 0.0)

    def residuals(x):
        p_b0, p_l1, p_b1 = x * 1e5
        z0 = lift(0, p_chamber, p_b0, p_l1)
        z1 = lift(1, p_l1, p_b1, p_cc)
        hu0, hl0 = flank_gaps(0, z0)
        hu1, hl1 = flank_gaps(1, z1)
        up0 = flank_flow(0, p_chamber, p_b0, hu0)
        lo0 = flank_flow(0, p_b0, p_l1, hl0)
        g0 = gap_flow(0, p_chamber, p_l1, pst.land_temperature[0])
        up1 = flank_flow(1, p_l1, p_b1, hu1)
        lo1 = flank_flow(1, p_b1, p_cc, hl1)
        g1 = gap_flow(1, p_l1, p_cc, pst.land_temperature[1])
        scale = g0  # kg/s, makes the residuals O(1)
        return np.array([up0 - lo0, g0 + lo0 - g1 - up1, up1 - lo1]) / scale

    x0 = np.array([p_chamber, math.sqrt(p_chamber * p_cc), math.sqrt(p_chamber * p_cc)]) / 1e5
    sol = optimize.root(residuals, x0, method="hybr", options=dict(xtol=1e-13))
    # hybr may stop with 'no further improvement' at this xtol; what matters is
    # that the mass balances are met to ~1e-12 of the top-gap flow
    assert np.abs(residuals(sol.x)).max() < 1e-11, sol.message
    p = sol.x * 1e5
    lifts = (lift(0, p_chamber, p[0], p[1]), lift(1, p[1], p[2], p_cc))
    # pressure ratios of the two gaps (which orifice branch each is on) and lifts
    return p, (p[1] / p_chamber, p_cc / p[1]), lifts


def _at_rest(case, p_chamber, clearances):
    """The case's batch with a constant chamber pressure and the piston at rest (a crank
    radius of 1e-15 m: no inertia, no sliding, the zero-speed limit)."""
    b = build_gas_batch([case])
    b.p_cyl_table[:] = p_chamber
    b.scalars[:, gf.CS_CRANK_RADIUS] = 1.0e-15
    b.ring_gas[0, :, gf.RG_SIDE_CLEARANCE] = clearances
    return b


@pytest.mark.parametrize("p_chamber, clearances, mass_factor", [
    (20.0e5, None, 1.0), (3.0e5, None, 1.0), (20.0e5, (0.0, 0.0), 1.0), (3.0e5, None, 1e3)])
def test_steady_state_vs_scipy_root(ea111_cases, p_chamber, clearances, mass_factor):
    """Zero-speed limit: the rings settle where their flank contacts carry the gas force
    and the flows balance (the quasi-static seated result), a 1000 x heavier ring too;
    with no side clearance the flank-sealed result (both flanks at the finish gap)."""
    case = with_numerics(by_name(ea111_cases, "2500rpm_25%"), max_cycles=40, min_cycles=2,
                         cycle_tolerance=1e-11)
    clearances = clearances or tuple(case.rings[n].side_clearance for n in case.ring_names[:2])
    b = _at_rest(case, p_chamber, clearances)
    b.ring_gas[..., gf.RG_MASS] *= mass_factor
    res = solver.run_gas([case], batch=b)
    assert res.status == ["ok"] and res.converged[0] == 1
    p_ref, (pr_gap0, pr_gap1), lifts = steady_reference(case, p_chamber, clearances)
    # both ring gaps outside the kernel's linear band, so the reference need not model it
    assert pr_gap0 < 1 - 10 * gf.EPS_LINEAR and pr_gap1 < 1 - 10 * gf.EPS_LINEAR
    if p_chamber < 5e5:  # the low-pressure point puts the second gap on the subsonic branch
        assert pr_gap0 < laval_ratio(KAPPA) < pr_gap1
    else:                # ... the high-pressure point chokes both gaps
        assert pr_gap0 < laval_ratio(KAPPA) and pr_gap1 < laval_ratio(KAPPA)
    # the rings sit on their lower flanks, in the asperities (a few sigma), all cycle
    sigma = case.piston.flank_roughness
    for k in range(2):
        np.testing.assert_allclose(res.ring_lift[0, k], lifts[k], rtol=0, atol=1e-6 * sigma)
        if clearances[k] > 0:
            assert 0 < lifts[k] < 6 * sigma
    # a fixed point of the ODE is a fixed point of the scheme; convergence to 1e-11 of
    # the peak per cycle leaves ~1e-10 relative; allow 1e-6
    np.testing.assert_allclose(res.p_state_end[0], p_ref, rtol=1e-6)
    np.testing.assert_allclose(res.p_interring[0], p_ref[:, None] * np.ones((1, 720)), rtol=1e-6)


# ------------------------------------------------------------------ batching
def _eight_cases(ea111_cases):
    names = ["2500rpm_25%", "2500rpm_100%", "3500rpm_50%", "4000rpm_75%", "5000rpm_25%",
             "5000rpm_100%"]
    cases = [with_numerics(by_name(ea111_cases, n), max_cycles=20, min_cycles=2)
             for n in names]
    base = cases[2]
    for i, (cr, sr) in enumerate(((0.15e-3, 0.45e-3), (0.30e-3, 0.90e-3))):
        rings = dict(base.rings)
        rings["CR"] = dataclasses.replace(rings["CR"], end_gap=cr)
        rings["SR"] = dataclasses.replace(rings["SR"], end_gap=sr)
        op = dataclasses.replace(base.operating, name=f"gaps_{i}")
        cases.append(dataclasses.replace(base, rings=rings, operating=op))
    return cases


def test_batch_equals_single(ea111_cases):
    cases = _eight_cases(ea111_cases)
    together = solver.run_gas(cases)
    assert together.status == ["ok"] * 8
    # the cases differ (otherwise the comparison says little)
    assert len(set(np.round(together.blowby, 6))) == 8
    for i, c in enumerate(cases):
        alone = solver.run_gas([c])
        assert alone.cycles[0] == together.cycles[i]
        # every case's arithmetic is its own: bitwise equal expected; 1e-12 allowed
        np.testing.assert_allclose(together.p_interring[i], alone.p_interring[0], rtol=1e-12)
        np.testing.assert_allclose(together.mdot_blowby[i], alone.mdot_blowby[0], rtol=1e-12,
                                   atol=0)
        np.testing.assert_allclose(together.blowby[i], alone.blowby[0], rtol=1e-12)
        np.testing.assert_allclose(together.ring_lift[i], alone.ring_lift[0], rtol=1e-12)
        np.testing.assert_allclose(together.leak_end_gap[i], alone.leak_end_gap[0], rtol=1e-12)
        np.testing.assert_allclose(together.leak_flank[i], alone.leak_flank[0], rtol=1e-12)


@pytest.mark.parametrize("failure", ["nan_trace", "tiny_back_volume"])
def test_failing_case_is_flagged_and_isolated(ea111_cases, failure):
    good = _eight_cases(ea111_cases)[:3]
    bad = dataclasses.replace(good[1], operating=dataclasses.replace(good[1].operating,
                                                                     name="bad"))
    cases = [good[0], bad, good[1], good[2]]
    b = build_gas_batch(cases)
    if failure == "nan_trace":
        b.p_cyl_table[1, 700:760] = np.nan  # 350-380 deg, around firing TDC
    else:
        b.volumes[1, 0, gf.VOL_VOLUME] *= 1e-7  # groove back volume 1.1e-14 m^3: stiff
    mixed = solver.run_gas(cases, batch=b)
    ref = solver.run_gas(good)
    assert mixed.status[1] != "ok" and mixed.converged[1] == 0
    expected_word = "diverged" if failure == "nan_trace" else "sub-step limit"
    assert expected_word in mixed.status[1], mixed.status[1]
    for i, j in ((0, 0), (2, 1), (3, 2)):
        assert mixed.status[i] == "ok"
        assert mixed.converged[i] == ref.converged[j] and mixed.cycles[i] == ref.cycles[j]
        np.testing.assert_array_equal(mixed.p_interring[i], ref.p_interring[j])
        np.testing.assert_array_equal(mixed.mdot_blowby[i], ref.mdot_blowby[j])
        np.testing.assert_array_equal(mixed.blowby[i], ref.blowby[j])
        np.testing.assert_array_equal(mixed.p_state_end[i], ref.p_state_end[j])
