"""Oil-consumption kernels [thesis ch. 4.11, 6.6; eq. 71-105, 122-132] against
hand-checked values and independent NumPy formulas.

Expected values come from the property sources themselves (Tables 19-22,
handbook tables cited at each test) or from NumPy re-statements of the thesis
equations written here; none is produced by the module under test. Module
constants are not imported for expected values either: the numbers are
written out from the thesis tables.
"""
import math

import numpy as np
import pytest

from ringsim_ti.kernels import consumption as cs
from ringsim_ti.kernels.kinematics import piston_motion_batch

# thesis data (Tables 18-22) and constants, written out independently
R_U = 8.3144598                  # J/(mol K)
K_B = 1.380649e-23               # J/K
N_A = 6.02214076e23              # 1/mol
M_OIL = 0.35018                  # kg/mol, Table 18 weighted average
M_GAS = 0.02896                  # kg/mol, Table 19
RHO_EFF = 619.0                  # kg/m^3, Table 19
A, B, C = 6.65073, 4317.287, -14.252   # Table 21, log10(p/bar) = A - B/(T/K + C)
BORE = 0.0765                    # m, eq. 128
CP = 1121.0                      # J/(kg K), Table 22


def case_row(speed=3000.0, bore=BORE, swirl=2.0, m=M_OIL, a=A, b=B, c=C, rho_eff=RHO_EFF):
    return [speed, bore, swirl, m, a, b, c, rho_eff]


def properties(t, p=1.0e5, row=None):
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    p = np.broadcast_to(np.asarray(p, dtype=np.float64), t.shape)
    out = np.zeros((1, t.size, cs.N_PROPERTY_OUT))
    cs.properties_batch(t.reshape(1, -1).copy(), p.reshape(1, -1).copy(),
                        np.array([row or case_row()]), out)
    return out[0]


def evaporation(steps, rows, interface=cs.INTERFACE_SURFACE,
                diffusion=cs.DIFFUSION_STOKES_EINSTEIN):
    steps = np.ascontiguousarray(steps, dtype=np.float64)
    out = np.zeros(steps.shape[:2] + (cs.N_EVAP_OUT,))
    cs.evaporation_batch(steps, np.ascontiguousarray(rows, dtype=np.float64), out, interface,
                         diffusion)
    return out


def evap_step(p=20.0e5, t_gas=1500.0, t_liner=453.0, h=1.0e-6, length=0.05, v=-10.0):
    return [p, t_gas, t_liner, h, length, v]


# --- properties ---------------------------------------------------------------
def test_antoine_at_tabulated_constants_by_hand():
    # T = 500 K: T + C = 485.748; B/485.748 = 8.887922; log10 p = -2.237192
    # p = 10^-2.237192 bar = 5.79182e-3 bar = 579.18 Pa
    p = properties([500.0])[0, cs.PR_P_VAPOR]
    assert p == pytest.approx(579.18, rel=2e-5)
    temps = np.array([400.0, 450.0, 473.15, 550.0, 650.0])
    ref = 1.0e5 * 10.0 ** (A - B / (temps + C))
    np.testing.assert_allclose(properties(temps)[:, cs.PR_P_VAPOR], ref, rtol=1e-12)


def test_antoine_normal_boiling_point_of_pentacosane():
    """Normal boiling point from the kernel's vapour pressure curve.

    By hand: T_b = B / (A - log10 1.01325) - C = 4317.287 / 6.645013 + 14.252
    = 663.955 K. The handbook value is 675.1 K (NIST WebBook, n-pentacosane,
    Weast and Grasselli 1989): Table 21's constants, extrapolated to 1 atm,
    land 11 K low (p = 1.31 bar at 675.1 K). That is the thesis data, so the
    check is against the hand value tightly and the handbook within 12 K
    (not "a few kelvin": documented in kernels/consumption.py, note 9)."""
    temps = np.linspace(655.0, 685.0, 3001)
    p = properties(temps)[:, cs.PR_P_VAPOR]
    t_b = np.interp(101325.0, p, temps)
    assert t_b == pytest.approx(663.955, abs=0.01)
    assert abs(t_b - 675.1) < 12.0


def test_oil_vapour_gas_constant_eq122():
    r = properties([400.0])[0, cs.PR_R_VAPOR]
    assert r == pytest.approx(8.3144598 / 0.35018, rel=1e-14)
    # eq. 122 prints 23.75e-3 J/(g K); 8.314/350.18 = 23.742, so rounding
    assert r == pytest.approx(23.75, rel=5e-4)


def test_sutherland_air_viscosity():
    out = properties([273.0, 300.0, 373.15])
    assert out[0, cs.PR_ETA_AIR] == pytest.approx(1.716e-5, rel=1e-14)   # Table 20
    # CRC Handbook of Chemistry and Physics, "Viscosity of gases": air 18.5 uPa s at 300 K
    assert out[1, cs.PR_ETA_AIR] == pytest.approx(18.5e-6, rel=0.01)
    # air at 100 degC, 1 bar: 2.17e-5 Pa s (handbook tables; CRC 300/400 K values
    # 18.5/23.1 uPa s interpolate to 21.9 uPa s, Fishenden & Saunders 93/149 degC
    # 2.15/2.40e-5 to 2.18e-5)
    assert out[2, cs.PR_ETA_AIR] == pytest.approx(2.17e-5, rel=0.01)


def test_air_conductivity_sutherland_type():
    out = properties([273.0, 300.0, 366.15])
    assert out[0, cs.PR_LAMBDA_AIR] == pytest.approx(0.0241, rel=1e-14)   # White Table 1-3
    # Incropera & DeWitt, Table A.4: air at 300 K, 26.3e-3 W/(m K)
    assert out[1, cs.PR_LAMBDA_AIR] == pytest.approx(26.3e-3, rel=0.01)
    # Fishenden & Saunders (An Introduction to Heat Transfer): air at 93 degC 0.031 W/(m K)
    assert out[2, cs.PR_LAMBDA_AIR] == pytest.approx(0.031, rel=0.02)


def test_density_kinematic_viscosity_prandtl_by_hand():
    t, p = 600.0, 40.0e5
    out = properties([t], p=p)[0]
    rho = p * M_GAS / (R_U * t)                                    # eq. 127: 23.2206 kg/m^3
    assert rho == pytest.approx(23.2206, rel=1e-5)
    eta = 1.716e-5 * (t / 273.0) ** 1.5 * (273.0 + 111.0) / (t + 111.0)  # Sutherland, eq. 126
    lam = 0.0241 * (t / 273.0) ** 1.5 * (273.0 + 194.0) / (t + 194.0)
    assert out[cs.PR_RHO_AIR] == pytest.approx(rho, rel=1e-13)
    assert out[cs.PR_NU_AIR] == pytest.approx(eta / rho, rel=1e-13)   # eq. 125
    assert out[cs.PR_PR_AIR] == pytest.approx(eta * CP / lam, rel=1e-13)  # eq. 132


def test_oil_conductivity_eq97_corrected():
    # 4.184e-4 (333 - 0.19 * 100) = 4.184e-4 * 314 = 0.1313776 W/(m K) at 100 degC; engine oil handbook
    # value ~0.137 W/(m K) at 373 K (Incropera & DeWitt, Table A.5). Eq. 97 as printed
    # (418.4e-4) would give 13.1 W/(m K).
    lam = properties([373.15])[0, cs.PR_LAMBDA_OIL]
    assert lam == pytest.approx(0.1313776, rel=1e-12)
    assert lam == pytest.approx(0.137, rel=0.10)


def test_charge_velocity_swirl_plus_piston():
    # eq. 129: 2 pi 0.0765 3000/60 = 24.0332 m/s; eq. 85 with v_piston = 10 m/s
    out = properties([400.0], p=10.0, row=case_row(speed=3000.0))[0]
    assert out[cs.PR_V_CHARGE] == pytest.approx(math.hypot(24.0332, 10.0), rel=2e-6)
    out = properties([400.0], p=0.0, row=case_row(speed=3000.0, swirl=0.0))[0]
    assert out[cs.PR_V_CHARGE] == 0.0


def diffusivity(t, eta, m_oil, rho_eff, m_gas):
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), t.shape)
    out = np.zeros((1, t.size))
    cs.diffusivity_batch(t.reshape(1, -1).copy(), eta.reshape(1, -1).copy(),
                         np.array([m_oil]), np.array([rho_eff]), np.array([m_gas]), out)
    return out[0]


def stokes_einstein_ref(t, eta, m_oil, rho_eff, m_gas):
    alpha = (m_gas / m_oil) ** (1.0 / 3.0)                               # eq. 124
    r = (3.0 * m_oil / (4.0 * math.pi * rho_eff * N_A)) ** (1.0 / 3.0)
    return K_B * t * (1.5 * alpha + 1.0 / (1.0 + alpha)) / (6.0 * math.pi * eta * r)


def test_diffusion_coefficient_thesis_values_and_limits():
    eta = 2.5e-5
    d = diffusivity([450.0], eta, M_OIL, RHO_EFF, M_GAS)[0]
    # by hand (calculator): alpha = (28.96/350.18)^(1/3) = 0.435681, bracket = 1.350056,
    # r = (3 * 0.35018 / (4 pi 619 N_A))^(1/3) = 6.07557e-10 m
    # D = 1.380649e-23 * 450 * 1.350056 / (6 pi 2.5e-5 * 6.07557e-10) = 2.92967e-8 m^2/s
    assert d == pytest.approx(2.92967e-8, rel=1e-5)
    assert d == pytest.approx(stokes_einstein_ref(450.0, eta, M_OIL, RHO_EFF, M_GAS), rel=1e-13)
    # alpha -> 1 (equal molar masses): bracket 3/2 + 1/2 = 2
    d1 = diffusivity([450.0], eta, M_GAS, RHO_EFF, M_GAS)[0]
    r1 = (3.0 * M_GAS / (4.0 * math.pi * RHO_EFF * N_A)) ** (1.0 / 3.0)
    assert d1 == pytest.approx(K_B * 450.0 * 2.0 / (6.0 * math.pi * eta * r1), rel=1e-13)
    # alpha -> 0 (solvent much lighter): bracket -> 1, classic Stokes-Einstein
    d0 = diffusivity([450.0], eta, M_OIL, RHO_EFF, M_OIL * 1e-15)[0]
    r0 = (3.0 * M_OIL / (4.0 * math.pi * RHO_EFF * N_A)) ** (1.0 / 3.0)
    assert d0 == pytest.approx(K_B * 450.0 / (6.0 * math.pi * eta * r0), rel=2e-5)
    # scaling with T / eta
    ds = diffusivity([300.0, 600.0, 600.0], [eta, eta, 2.0 * eta], M_OIL, RHO_EFF, M_GAS)
    assert ds[1] / ds[0] == pytest.approx(2.0, rel=1e-14)
    assert ds[2] / ds[1] == pytest.approx(0.5, rel=1e-14)


# --- evaporation ----------------------------------------------------------------
def evaporation_ref(p, t_gas, t_liner, h, length, v_p, speed, bore, swirl, m, a, b, c, rho_eff,
                    thesis_interface=False):
    """NumPy restatement of eq. 77-99, 122-132 with the corrections of the module notes."""
    L = math.pi * bore
    eta = 1.716e-5 * (t_gas / 273.0) ** 1.5 * 384.0 / (t_gas + 111.0)
    lam = 0.0241 * (t_gas / 273.0) ** 1.5 * 467.0 / (t_gas + 194.0)
    rho = p * M_GAS / (R_U * t_gas)
    nu = eta / rho
    vel = math.hypot(swirl * math.pi * bore * speed / 60.0, v_p)
    re = L * vel / nu
    alpha = 0.664 * re ** 0.5 * (eta * CP / lam) ** (1.0 / 3.0) * lam / L
    lam_oil = 4.184e-4 * (333.0 - 0.19 * (t_liner - 273.15))
    g = lam_oil / h                                     # heat balance lambda/h (T_o - T_c) =
    t_oil = (g * t_liner + alpha * t_gas) / (g + alpha)  # alpha (T_g - T_o)
    t_vap = 0.5 * (t_oil + t_gas)
    d = stokes_einstein_ref(t_oil, eta, m, rho_eff, M_GAS)
    k_c = 0.664 * re ** 0.5 * (nu / d) ** (1.0 / 3.0) * d / L
    t_i = t_vap if thesis_interface else t_oil
    p_v = 1.0e5 * 10.0 ** (a - b / (t_i + c))
    flux = k_c * p_v / (R_U / m * t_i)
    return math.pi * bore * length * flux, t_oil


@pytest.mark.parametrize("interface", [cs.INTERFACE_SURFACE, cs.INTERFACE_THESIS])
def test_evaporation_matches_numpy_restatement(interface):
    cases = [evap_step(), evap_step(p=4e5, t_gas=1100.0, t_liner=470.0, h=3e-6, length=0.07),
             evap_step(p=1e5, t_gas=400.0, t_liner=430.0, h=0.5e-6, length=0.01, v=15.0)]
    rows = [case_row(speed=2500.0), case_row(speed=5000.0), case_row(speed=4000.0, swirl=1.5)]
    out = evaporation([[s] for s in cases], rows, interface)
    for k, (s, r) in enumerate(zip(cases, rows)):
        mdot, t_oil = evaporation_ref(*s, *r, thesis_interface=interface == cs.INTERFACE_THESIS)
        assert out[k, 0, cs.EV_MDOT] == pytest.approx(mdot, rel=1e-11)
        assert out[k, 0, cs.EV_T_OIL] == pytest.approx(t_oil, rel=1e-13)


def random_node_steps(seed, n, h_max):
    """Two cases' inputs at n liner nodes: charge states over a cycle's range, liner
    temperatures, films from none (negative) to h_max [m]."""
    rng = np.random.default_rng(seed)
    steps = np.empty((2, n, cs.N_EVAP_INPUTS))
    steps[..., cs.EI_P_GAS] = rng.uniform(0.8e5, 60e5, (2, n))
    steps[..., cs.EI_T_GAS] = rng.uniform(350.0, 2200.0, (2, n))
    steps[..., cs.EI_T_LINER] = rng.uniform(380.0, 500.0, (2, n))
    steps[..., cs.EI_H_FILM] = rng.uniform(-0.5e-6, h_max, (2, n))
    steps[..., cs.EI_LENGTH] = 1.0
    steps[..., cs.EI_V_PISTON] = rng.uniform(-20.0, 20.0, (2, n))
    rows = np.array([case_row(speed=2500.0), case_row(speed=5000.0, swirl=1.5)])
    return steps, rows


@pytest.mark.parametrize("interface", [cs.INTERFACE_SURFACE, cs.INTERFACE_THESIS])
@pytest.mark.parametrize("diffusion", [cs.DIFFUSION_KINETIC, cs.DIFFUSION_STOKES_EINSTEIN])
def test_split_evaporation_equals_the_one_point_flux(interface, diffusion):
    """The ring pack evaporates node by node with the gas-side work done once per step
    (evaporation_gas_side + evaporation_node_flux): the same flux as evaporation_state."""
    n = 40
    steps, rows = random_node_steps(9, n, 3e-6)
    ref = evaporation(steps, rows, interface, diffusion)[..., cs.EV_FLUX]
    split = np.zeros((2, n))
    cs.evaporation_split_batch(steps, rows, split, interface, diffusion)
    np.testing.assert_allclose(split, ref, rtol=1e-13, atol=0.0)
    assert (split > 0).any() and (split[steps[..., cs.EI_H_FILM] <= 0] == 0).all()


@pytest.mark.parametrize("interface", [cs.INTERFACE_SURFACE, cs.INTERFACE_THESIS])
def test_kinetic_evaporated_thickness_equals_the_node_flux(interface):
    """The ring pack's per-node form of the default (kinetic) model, two divisions instead
    of six: the node flux times dt / rho_oil within a few ulp, zero without a film."""
    n = 400
    steps, rows = random_node_steps(10, n, 20e-6)
    dt, rho = 6.7e-5, 850.0
    flux = np.zeros((2, n))
    cs.evaporation_split_batch(steps, rows, flux, interface, cs.DIFFUSION_KINETIC)
    dh = np.zeros((2, n))
    cs.kinetic_thickness_batch(steps, rows, dt, rho, dh, interface)
    np.testing.assert_allclose(dh, flux * dt / rho, rtol=1.6e-14, atol=0.0)   # ~70 ulp
    assert (dh > 0).any() and (dh[steps[..., cs.EI_H_FILM] <= 0] == 0).all()


def test_oil_surface_temperature_heat_balance():
    steps = [[evap_step(h=h)] for h in (0.0, 0.5e-6, 2e-6, 20e-6)]
    out = evaporation(steps, [case_row()] * 4)[:, 0]
    t_liner, t_gas = 453.0, 1500.0
    assert out[0, cs.EV_T_OIL] == t_liner                    # no film: the liner surface
    for k, h in enumerate((0.5e-6, 2e-6, 20e-6), start=1):
        t_o = out[k, cs.EV_T_OIL]
        assert t_liner < t_o < t_gas                         # eq. 98 as printed gives < t_liner
        q_cond = out[k, cs.EV_LAMBDA_OIL] / h * (t_o - t_liner)
        q_conv = out[k, cs.EV_ALPHA] * (t_gas - t_o)         # eq. 90 = eq. 91
        assert q_cond == pytest.approx(q_conv, rel=1e-10)
    assert np.all(np.diff(out[1:, cs.EV_T_OIL]) > 0)         # thicker film insulates more


def test_evaporation_exact_zeros():
    rows = [case_row()] * 5
    steps = [[evap_step(h=0.0)], [evap_step(h=-1e-6)], [evap_step(length=0.0)],
             [evap_step(length=-0.01)], [evap_step()]]
    out = evaporation(steps, rows)
    for k in range(4):
        assert out[k, 0, cs.EV_MDOT] == 0.0
    assert out[0, 0, cs.EV_FLUX] == 0.0 and out[1, 0, cs.EV_FLUX] == 0.0
    assert out[4, 0, cs.EV_MDOT] > 0.0
    # an oil without vapour pressure evaporates nothing, in both interface models
    for interface in (cs.INTERFACE_SURFACE, cs.INTERFACE_THESIS):
        out = evaporation([[evap_step()]], [case_row(a=-1.0e3)], interface)
        assert out[0, 0, cs.EV_P_VAPOR] == 0.0
        assert out[0, 0, cs.EV_MDOT] == 0.0


@pytest.mark.parametrize("interface", [cs.INTERFACE_SURFACE, cs.INTERFACE_THESIS])
def test_evaporation_rises_with_liner_temperature(interface):
    temps = np.linspace(380.0, 540.0, 33)
    steps = [[evap_step(t_liner=t) for t in temps]]
    out = evaporation(steps, [case_row()], interface)[0]
    assert np.all(np.diff(out[:, cs.EV_MDOT]) > 0.0)


def test_evaporation_batch_equals_single():
    rng = np.random.default_rng(4)
    n_case, n_step = 6, 9
    steps = np.empty((n_case, n_step, cs.N_EVAP_INPUTS))
    steps[..., cs.EI_P_GAS] = rng.uniform(0.8e5, 60e5, (n_case, n_step))
    steps[..., cs.EI_T_GAS] = rng.uniform(350.0, 2200.0, (n_case, n_step))
    steps[..., cs.EI_T_LINER] = rng.uniform(380.0, 500.0, (n_case, n_step))
    steps[..., cs.EI_H_FILM] = rng.uniform(-0.5e-6, 3e-6, (n_case, n_step))
    steps[..., cs.EI_LENGTH] = rng.uniform(0.0, 0.08, (n_case, n_step))
    steps[..., cs.EI_V_PISTON] = rng.uniform(-20.0, 20.0, (n_case, n_step))
    rows = np.array([case_row(speed=s, swirl=w) for s, w in
                     zip(rng.uniform(1000, 6000, n_case), rng.uniform(0.5, 3.0, n_case))])
    batch = evaporation(steps, rows)
    for k in range(n_case):
        single = evaporation(steps[k:k + 1], rows[k:k + 1])
        np.testing.assert_allclose(batch[k], single[0], rtol=1e-12, atol=0.0)


# --- blow-back --------------------------------------------------------------------
def blowback(steps):
    steps = np.ascontiguousarray(steps, dtype=np.float64)
    out = np.zeros(steps.shape[:2])
    cs.blowback_batch(steps, out)
    return out


def bb_step(mdot=2.0e-5, eta_gas=2.5e-5, eta_oil=5.0e-3, h_oil=1.0e-6, h_gas=30.0e-6,
            rho_gas=2.3, rho_oil=850.0):
    return [mdot, eta_gas, eta_oil, h_oil, h_gas, rho_gas, rho_oil]


def test_blowback_by_hand_and_eq105_literal():
    out = blowback([[bb_step(), bb_step(rho_gas=850.0)]])[0]
    # volume ratio 3 * 2.5e-5 * 1e-12 / (5e-3 * 9e-10) = 1.66667e-5;
    # mass: 2e-5 kg/s * (850 / 2.3) * 1.66667e-5 = 1.231884e-7 kg/s
    assert out[0] == pytest.approx(1.231884e-7, rel=1e-6)
    # rho_oil = rho_gas reproduces eq. 105 as printed: 2e-5 * 1.66667e-5
    assert out[1] == pytest.approx(2.0e-5 * 3 * 2.5e-5 * 1e-12 / (5e-3 * 900e-12), rel=1e-13)


def test_blowback_zero_without_reverse_flow():
    out = blowback([[bb_step(mdot=0.0), bb_step(mdot=-3.0e-4), bb_step(mdot=-1e-300),
                     bb_step(h_oil=0.0), bb_step()]])[0]
    assert np.all(out[:4] == 0.0)
    assert out[4] > 0.0


def test_blowback_batch_equals_single():
    rng = np.random.default_rng(7)
    steps = np.array([[bb_step(mdot=m, h_oil=h, eta_oil=e) for m, h, e in
                       zip(rng.uniform(-1e-4, 1e-4, 8), rng.uniform(0, 2e-6, 8),
                           rng.uniform(2e-3, 2e-2, 8))] for _ in range(5)])
    batch = blowback(steps)
    for k in range(steps.shape[0]):
        np.testing.assert_allclose(batch[k], blowback(steps[k:k + 1])[0], rtol=1e-12, atol=0.0)


# --- throw-off ----------------------------------------------------------------------
def throw_off(steps, n_layers=20):
    steps = np.ascontiguousarray(steps, dtype=np.float64)
    out = np.zeros(steps.shape[:2])
    cs.throw_off_batch(steps, n_layers, out)
    return out


def to_step(v_acc=1.0e-9, h_pool=20.0e-6, accel=2.0e4, v=-0.17, eta=5.0e-3, rho=850.0,
            bore=BORE, dt=1.0e-4):
    return [v_acc, h_pool, accel, v, eta, rho, bore, dt]


def test_throw_off_layers_by_hand():
    # n = 4, xi = 1/8, 3/8, 5/8, 7/8; dh = 5 um. viscous eta u / H = 5e-3 * 0.17 / 2e-5
    # = 42.5 Pa; inertia rho a xi dh = 850 * 2e4 * 5e-6 xi = 85 xi Pa -> layers with
    # xi > 0.5 leave: mdot = pi D rho dh u (5/8 + 7/8)
    expected = math.pi * BORE * 850.0 * 5.0e-6 * 0.17 * 1.5     # 2.60460e-4 kg/s
    out = throw_off([[to_step()]], n_layers=4)[0, 0]
    assert out == pytest.approx(expected, rel=1e-13)
    assert out == pytest.approx(2.60460e-4, rel=1e-5)


def test_throw_off_never_exceeds_accumulated_volume():
    rng = np.random.default_rng(11)
    n = 200
    steps = np.array([[to_step(v_acc=va, h_pool=h, accel=a, v=v, dt=dt) for va, h, a, v, dt in
                       zip(rng.uniform(0.0, 1e-10, n), rng.uniform(1e-6, 50e-6, n),
                           rng.uniform(-3e4, 3e4, n), rng.uniform(-1.0, 0.2, n),
                           rng.uniform(1e-5, 1e-3, n))]])
    out = throw_off(steps)[0]
    v_acc, rho, dt = steps[0, :, cs.TI_V_ACC], steps[0, :, cs.TI_RHO_OIL], steps[0, :, cs.TI_DT]
    assert np.all(out >= 0.0)
    assert np.all(out * dt / rho <= v_acc * (1.0 + 1e-15))
    # a tiny accumulation is thrown off completely in one step, and no more
    tiny = throw_off([[to_step(v_acc=1e-15)]])[0, 0]
    assert tiny * 1.0e-4 / 850.0 == pytest.approx(1e-15, rel=1e-14)
    # no accumulation, no deceleration towards the chamber, or a downstroke: nothing
    none = throw_off([[to_step(v_acc=0.0), to_step(accel=0.0), to_step(accel=-2e4),
                       to_step(v=0.17), to_step(v=0.0), to_step(h_pool=0.0)]])[0]
    assert np.all(none == 0.0)


def test_throw_off_rises_with_engine_speed():
    """Same accumulation, same crank angle late in the upstroke, EA111 crank train
    (stroke 86.9 mm, con-rod 138 mm); velocity and acceleration from the kinematics
    kernel. Higher speed: more layers pass the inertia criterion and they move faster."""
    speeds = np.array([1500.0, 2500.0, 3500.0, 4500.0, 5500.0, 6500.0])
    omega = speeds * math.pi / 30.0
    motion = np.zeros((speeds.size, 1, 3))
    n = speeds.size
    piston_motion_batch(np.array([359.999]), np.full(n, 86.9e-3 / 2), np.full(n, 138e-3),
                        np.zeros(n), omega, motion)
    v, a = motion[:, 0, 1], motion[:, 0, 2]
    assert np.all(v < 0.0) and np.all(a > 0.0)
    steps = np.array([[to_step(v_acc=1e-9, h_pool=30e-6, accel=a[k], v=v[k], dt=1e-3)]
                      for k in range(n)])
    out = throw_off(steps)[:, 0]
    assert out[0] > 0.0
    assert np.all(np.diff(out) > 0.0)
    assert np.all(out * 1e-3 / 850.0 < 1e-9)             # below the cap: the physics, not it


def test_throw_off_batch_equals_single():
    rng = np.random.default_rng(5)
    steps = np.array([[to_step(v_acc=va, accel=a, v=v) for va, a, v in
                       zip(rng.uniform(0, 1e-9, 7), rng.uniform(0, 3e4, 7),
                           rng.uniform(-0.5, 0.0, 7))] for _ in range(4)])
    batch = throw_off(steps)
    for k in range(steps.shape[0]):
        np.testing.assert_allclose(batch[k], throw_off(steps[k:k + 1])[0], rtol=1e-12, atol=0.0)



def throw_off_step(rows, n_layers=20):
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    out = np.zeros(rows.shape[:2])
    cs.throw_off_step_batch(rows, n_layers, out)
    return out


def approach_to_tdc(rpm, step_deg, phi_from=700.0, h_pool=80e-6, v_acc=1.0):
    """Per-step inputs of the last phi_from..720 deg of an up-stroke (EA111 crank train)."""
    omega = rpm * math.pi / 30.0
    phi = np.arange(phi_from, 720.0 + 0.5 * step_deg, step_deg)
    motion = np.zeros((1, phi.size, 3))
    piston_motion_batch(phi, np.array([86.9e-3 / 2]), np.array([138e-3]), np.zeros(1),
                        np.array([omega]), motion)
    dt = step_deg * math.pi / 180.0 / omega
    m = motion[0]
    return np.array([[to_step(v_acc=v_acc, h_pool=h_pool, accel=m[j, 2], v=m[j, 1], eta=6e-3,
                              dt=dt) + [m[j + 1, 1]] for j in range(phi.size - 1)]])


def test_throw_off_over_a_step_is_eq_102_integrated_in_time():
    """One step with the speed falling linearly to zero: the exact integral equals a
    fine midpoint sum of the instantaneous eq. 102 over sub-steps (independent
    quadrature of the same law)."""
    u0, a, dt = 0.5, 1.5e4, 3.3e-5
    exact = throw_off_step([[to_step(v_acc=1.0, h_pool=80e-6, accel=a, v=-u0, eta=6e-3, dt=dt)
                             + [0.0]]])[0, 0]
    n = 20000
    t = (np.arange(n) + 0.5) * dt / n
    sub = [to_step(v_acc=1.0, h_pool=80e-6, accel=a, v=-u0 * (1 - tt / dt), eta=6e-3, dt=dt / n)
           for tt in t]
    rate = throw_off([sub])[0]
    quadrature = rate.sum() * dt / n / 850.0
    assert exact > 0.0
    assert exact == pytest.approx(quadrature, rel=2e-4)


def test_throw_off_near_tdc_does_not_depend_on_the_crank_step():
    totals = [throw_off_step(approach_to_tdc(5000.0, step)).sum() for step in (2.0, 1.0, 0.5, 0.1)]
    assert max(totals) / min(totals) - 1 < 2e-3
    # the same law evaluated at the step-start speed misses what falls below the
    # criterion within a coarse step (2 deg: nothing at all)
    coarse = approach_to_tdc(5000.0, 2.0)
    assert throw_off(coarse[:, :, :8]).sum() * coarse[0, 0, cs.TI_DT] / 850.0 < 0.5 * totals[0]


def test_throw_off_over_the_approach_to_tdc_rises_with_engine_speed():
    """Same pool (60 um layers, below the cap), last 20 deg of the up-stroke: the
    deceleration a grows with the square of the speed; a layer leaves below the speed
    u_i ~ a, over the travel u_i^2 / (2 a) ~ a, so the volume grows ~ a."""
    speeds = [1500.0, 2500.0, 3500.0, 4500.0, 5500.0, 6500.0]
    thrown = np.array([throw_off_step(approach_to_tdc(n, 1.0, h_pool=60e-6, v_acc=1e-6)).sum()
                       for n in speeds])
    assert thrown[0] > 0.0 and np.all(np.diff(thrown) > 0.0)
    assert thrown[-1] < 1e-6                                  # the physics, not the cap


def test_throw_off_over_a_step_batch_equals_single():
    rows = np.concatenate([approach_to_tdc(n, 1.0, h_pool=h) for n, h in
                           ((2500.0, 40e-6), (4000.0, 70e-6), (5000.0, 90e-6))])
    batch = throw_off_step(rows)
    for k in range(rows.shape[0]):
        np.testing.assert_allclose(batch[k], throw_off_step(rows[k:k + 1])[0], rtol=1e-12,
                                   atol=0.0)


def test_throw_off_over_a_step_is_capped_and_one_sided():
    rows = approach_to_tdc(5000.0, 1.0, v_acc=1e-13)
    out = throw_off_step(rows)[0]
    assert np.all(out >= 0.0) and np.all(out <= 1e-13 * (1 + 1e-15))
    assert out.max() == pytest.approx(1e-13, rel=1e-12)     # a tiny pool goes at once
    base = to_step(v_acc=1e-9, h_pool=80e-6, accel=1.5e4, v=-0.5, eta=6e-3, dt=3e-5)
    none = throw_off_step([[base[:2] + [0.0] + base[3:] + [0.0],        # no deceleration
                            base[:2] + [-1.5e4] + base[3:] + [0.0],     # accelerating
                            base[:3] + [0.5] + base[4:] + [0.6],        # down-stroke
                            [0.0] + base[1:] + [0.0]]])[0]              # no pool
    assert np.all(none == 0.0)


def test_oil_under_a_converging_edge_is_not_thrown_off():
    """Thesis ch. 6.6.3: only the oil under the top ring's converging edge is exposed,
    and it stays. Layers spanning a 3 um gap need u < rho a xi dh h / eta, about
    1 mm/s at 5000 rpm, so they leave only over the last ~0.03 nm of travel before TDC:
    less than 1e-7 of a 1e-9 m^3 pool; a 60 um pile of oil would lose a visible part."""
    thin = throw_off_step(approach_to_tdc(5000.0, 1.0, h_pool=3e-6, v_acc=1e-9)).sum()
    thick = throw_off_step(approach_to_tdc(5000.0, 1.0, h_pool=60e-6, v_acc=1e-9)).sum()
    assert 0.0 < thin < 1e-16
    assert thick > 1e-11

# --- kinetic-theory diffusion (Fuller-Schettler-Giddings) -------------------------
def test_fuller_diffusivity_against_measured_water_in_air():
    """Measured D(H2O-air) = 0.260 cm^2/s at 298.2 K, 1 atm (Cussler, Diffusion, 3rd ed.,
    Table 5.1-1); the correlation's stated accuracy is ~5 % (Poling et al., ch. 11).
    Hand value with V(H2O) = 13.1, V(air) = 19.7: 0.2503 cm^2/s."""
    steps = np.array([[evap_step(p=101325.0, t_gas=298.2)]])
    out = evaporation(steps, [case_row(m=0.018015)], diffusion=cs.DIFFUSION_KINETIC)
    # the evaporation path gives the oil's (alkane) volume; check the scaling law instead
    # and the water value through the same formula written out by hand below
    m_ab = 2.0 / (1.0 / 18.015 + 1.0 / 28.96)
    d_hand = 1.43e-3 * 298.2 ** 1.75 / (1.01325 * m_ab ** 0.5
                                        * (13.1 ** (1 / 3) + 19.7 ** (1 / 3)) ** 2) * 1e-4
    assert d_hand == pytest.approx(0.260e-4, rel=0.05)
    # the kernel's alkane volume for M = 18.015 g/mol is that of "CnH2n+2" with n = 1.14,
    # 15.9 n + 2.31 (2 n + 2) = 27.0; the kernel must equal the same formula with it
    n_c = (18.015 - 2.016) / 14.027
    v_a = 15.9 * n_c + 2.31 * (2 * n_c + 2)
    d_kernel = 1.43e-3 * 298.2 ** 1.75 / (1.01325 * m_ab ** 0.5
                                          * (v_a ** (1 / 3) + 19.7 ** (1 / 3)) ** 2) * 1e-4
    assert out[0, 0, cs.EV_D_AB] == pytest.approx(d_kernel, rel=1e-12)


def test_fuller_diffusivity_scales_as_kinetic_theory():
    """D ~ T^1.75 / p at fixed composition; n-octane (M = 114.23 g/mol, C8H18) in air at
    1 atm and 300 K against the correlation written out by hand (0.0663 cm^2/s)."""
    steps = np.array([[evap_step(p=p, t_gas=t) for p, t in
                       ((101325.0, 300.0), (20 * 101325.0, 300.0), (101325.0, 1500.0))]])
    d = evaporation(steps, [case_row(m=0.11423)], diffusion=cs.DIFFUSION_KINETIC)[0, :,
                                                                                  cs.EV_D_AB]
    assert d[0] / d[1] == pytest.approx(20.0, rel=1e-13)
    assert d[2] / d[0] == pytest.approx(5.0 ** 1.75, rel=1e-13)
    v_octane = 15.9 * 8 + 2.31 * 18                      # C8H18: 168.78
    m_ab = 2.0 / (1.0 / 114.23 + 1.0 / 28.96)
    d_hand = 1.43e-3 * 300.0 ** 1.75 / (1.01325 * m_ab ** 0.5
                                        * (v_octane ** (1 / 3) + 19.7 ** (1 / 3)) ** 2) * 1e-4
    assert d[0] == pytest.approx(d_hand, rel=1e-4)       # n from M: 7.9999..., not 8


def test_kinetic_diffusion_is_far_above_stokes_einstein_in_the_gas():
    """The liquid-phase Stokes-Einstein law (eq. 123) gives ~3e-8 m^2/s for the oil
    vapour in air at 1 bar; kinetic theory ~1e-5 (module notes item 3)."""
    steps = np.array([[evap_step(p=1.0e5, t_gas=450.0)]])
    se = evaporation(steps, [case_row()], diffusion=cs.DIFFUSION_STOKES_EINSTEIN)[0, 0]
    kin = evaporation(steps, [case_row()], diffusion=cs.DIFFUSION_KINETIC)[0, 0]
    assert 1e-8 < se[cs.EV_D_AB] < 1e-7
    assert 3e-6 < kin[cs.EV_D_AB] < 3e-5
    assert kin[cs.EV_MDOT] > se[cs.EV_MDOT]


# --- evaporation from the free liner, node by node ---------------------------------
def liner_evaporation(steps, t_liner, z0, dz, z_top, rows, diffusion=cs.DIFFUSION_KINETIC):
    steps = np.ascontiguousarray(steps, dtype=np.float64)
    B = steps.shape[0]
    out = np.zeros(steps.shape[:2])
    cs.evaporation_liner_batch(steps, np.ascontiguousarray(t_liner, dtype=np.float64),
                               np.array([[z0, dz]] * B), np.full(B, z_top),
                               np.ascontiguousarray(rows, dtype=np.float64), out,
                               cs.INTERFACE_SURFACE, diffusion)
    return out


def liner_step(p=20e5, t_gas=1500.0, h=1e-6, z_free=0.05, v=-10.0):
    return [p, t_gas, h, z_free, v]


def test_liner_evaporation_uniform_temperature_equals_free_area_formula():
    """At a uniform liner temperature the node sum equals pi D s_free flux (eq. 77-78,
    evaporation_batch with the exposed length s_free), for free lengths that end
    inside a cell."""
    nz, z0, dz = 200, -0.6e-3, 0.5e-3
    t_liner = np.full((1, nz), 453.0)
    z_top = -0.6e-3
    lengths = np.array([0.0123, 0.05, 0.0801])
    steps = [[liner_step(z_free=z_top + s) for s in lengths]]
    got = liner_evaporation(steps, t_liner, z0, dz, z_top, [case_row()])[0]
    ref = evaporation([[evap_step(length=s) for s in lengths]], [case_row()],
                      diffusion=cs.DIFFUSION_KINETIC)[0, :, cs.EV_MDOT]
    np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_liner_evaporation_limits_and_temperature_profile():
    nz, z0, dz = 200, -0.6e-3, 0.5e-3
    z = z0 + dz * np.arange(nz)
    hot_top = 453.0 - 400.0 * np.clip(z, 0, None)          # the liner cools downwards
    steps = [[liner_step(h=0.0), liner_step(z_free=-0.6e-3), liner_step(z_free=-1e-3),
              liner_step(), liner_step(z_free=0.08)]]
    out = liner_evaporation(steps, hot_top[None, :], z0, dz, -0.6e-3, [case_row()])[0]
    assert out[0] == 0.0 and out[1] == 0.0 and out[2] == 0.0   # no film / no free surface
    assert 0.0 < out[3] < out[4]
    # a cooler strip adds less than the same length at the top temperature
    uniform = liner_evaporation([[liner_step(z_free=0.08)]], np.full((1, nz), 453.0), z0, dz,
                                -0.6e-3, [case_row()])[0, 0]
    assert out[4] < uniform
    # an oil without vapour pressure evaporates nothing
    none = liner_evaporation([[liner_step()]], hot_top[None, :], z0, dz, -0.6e-3,
                             [case_row(a=-1.0e3)])[0, 0]
    assert none == 0.0


def test_liner_evaporation_batch_equals_single():
    rng = np.random.default_rng(8)
    nz, z0, dz = 150, -0.6e-3, 0.5e-3
    B, n = 5, 7
    steps = np.empty((B, n, cs.N_EVAP_LINER_INPUTS))
    steps[..., cs.EL_P_GAS] = rng.uniform(1e5, 60e5, (B, n))
    steps[..., cs.EL_T_GAS] = rng.uniform(400.0, 2200.0, (B, n))
    steps[..., cs.EL_H_FILM] = rng.uniform(0.0, 2e-6, (B, n))
    steps[..., cs.EL_Z_FREE] = rng.uniform(-1e-3, 0.07, (B, n))
    steps[..., cs.EL_V_PISTON] = rng.uniform(-20.0, 20.0, (B, n))
    t_liner = rng.uniform(400.0, 480.0, (B, nz))
    rows = np.array([case_row(speed=s) for s in rng.uniform(1000, 6000, B)])
    batch = liner_evaporation(steps, t_liner, z0, dz, -0.6e-3, rows)
    for k in range(B):
        single = liner_evaporation(steps[k:k + 1], t_liner[k:k + 1], z0, dz, -0.6e-3,
                                   rows[k:k + 1])
        np.testing.assert_allclose(batch[k], single[0], rtol=1e-12, atol=0.0)
