"""Labyrinth gas flow through the ring pack [thesis ch. 4.4, eq. 4-19; Fig. 6].

What it models
    The gas that leaks from the combustion chamber past the sealing rings to
    the crankcase (blow-by) and back (blow-back), and the pressures of the
    volumes in between. For a pack of ``n_gas`` sealing rings the state is the
    pressure of ``2 n_gas - 1`` volumes, ordered top to bottom::

        volume 2k     behind ring k (groove back volume)
        volume 2k+1   the land below ring k (k < n_gas - 1)

    The top-land crevice is at cylinder pressure and the land below the last
    sealing ring at crankcase pressure (thesis ch. 4.4: the oil control ring
    seals poorly, so the pack's gas model ends above it).

Flow paths of ring k (signed, positive downwards, kg/s)
    * ring gap: isentropic orifice from the land above to the land below
      [eq. 7-15]: m = C_d A p_u f_m sqrt(2 / (R T_u)) with the *specific* gas
      constant R = R_u / M (eq. 9 as printed uses R_u: wrong),
      C_d = 0.85 - 0.25 (p_d/p_u)^2 [eq. 10], A = gap (D - d)/2 with d the
      land above the ring [eq. 11], Nusselt function f_m [eq. 12] held at
      f_m,max below the Laval ratio [eq. 14-15].
    * groove flanks: isothermal compressible Poiseuille flow per unit
      circumference m' = (p_u^2 - p_d^2) h^3 / (24 eta R T L) [eq. 16] with
      eta = 3.3e-7 T^0.7 [eq. 17], L the radial flank length, T the groove
      temperature; upper flank from the land above to the back volume, lower
      flank from the back volume to the land below.

Axial ring motion (RingSIM seats the rings quasi-statically; here they move)
    Each ring's lift and axial velocity in its groove are state, integrated
    with the pressures (:mod:`ring_axial`: gas on the side faces, inertia,
    liner friction, Greenwood-Tripp flank contact with damping). The flank
    flows see the gaps the ring's position leaves plus the flanks' finish
    (piston.flank_seal_gap). Liner friction: the films' friction in the coupled
    ring pack (RG_FRICTION_AXIAL, set per crank step); in the gas flow alone a
    stated model, a friction coefficient (rings.*.gas_model_friction) times
    the radial load, turning with the sliding direction over
    FRICTION_SPEED_BAND.

Integration
    Volumes are isothermal at the piston temperature [thesis ch. 4.4]:
    dp_i/dt = (R T_i / V_i) sum(mdot into i) [eq. 4-6 with m0/p0 = V/(R T)].
    Classic RK4 [eq. 18-19] with sub-steps per crank step chosen from an
    estimate of the largest eigenvalue of the flow Jacobian (groove flanks
    into small back volumes are stiff: time constants down to ~1 us at peak
    pressure). Each sub-step moves every ring by a backward-Euler step under
    the pressures predicted for the sub-step's end (ring_axial.implicit_step:
    its flank contacts are far stiffer than the flows and need no sub-steps);
    the RK4 stages then see the lift move linearly over the sub-step. The
    rings' leaks (gap and lower flank) are state rows too, so each cycle's
    leak per path carries the RK4 weights and sums to the pack's flow. The boundary fluxes
    (chamber in, crankcase out) are integrated with the same RK weights, so
    gas mass is conserved to rounding.

Regularisation
    The Nusselt function has infinite slope at p_d = p_u; below a relative
    pressure difference of ``EPS_LINEAR`` the orifice flow is continued
    linearly to zero (a laminar limit), which keeps explicit sub-steps bounded.
"""
import taichi as ti

from . import ring_axial as ax
from .kinematics import piston_motion

# the input arrays' column layout lives in a Taichi-free module (ringsim_ti.batch uses it)
from .gas_layout import (  # noqa: F401
    RG_GAP_AREA, RG_FLANK_LENGTH, RG_SIDE_CLEARANCE, RG_RESIDUAL, RG_CIRCUMFERENCE,
    RG_SIDE_AREA, RG_MASS, RG_GROOVE_T, RG_FRICTION_AXIAL, RG_FLANK_SIGMA, RG_FLANK_CONTACT,
    RG_FLANK_DAMPING, RG_FRICTION_COEFF, RG_TENSION_LOAD, RG_FACE_AREA, RG_FLANK_VISCOSITY,
    ST_LIFT, ST_VELOCITY,
    ST_MASS_GAP, ST_MASS_FLANK, N_RING_STATE, N_RING_COLUMNS, VOL_VOLUME,
    VOL_TEMPERATURE, N_VOLUME_COLUMNS, CS_OMEGA, CS_CRANK_RADIUS, CS_CONROD, CS_PIN_OFFSET,
    CS_P_CRANKCASE, CS_T_TOP_LAND, CS_T_BOTTOM_LAND, CS_R_GAS, CS_KAPPA, N_SCALAR_COLUMNS,
)

EPS_LINEAR = 1.0e-3        # relative pressure difference of the laminar continuation
RK4_STABILITY = 2.785      # real-axis stability limit of classic RK4 (|lambda dt|)
CD_MAX = 0.85              # upper bound of eq. 10
# the stated liner friction of the gas-flow-only model turns with the sliding direction
# over this speed (a hydrodynamic friction force passes through zero at a dead centre)
FRICTION_SPEED_BAND = 0.1  # m/s

# status codes (ringsim_ti.solver maps them to text)
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_SUBSTEP_LIMIT = 2


@ti.func
def laval_constants(kappa: ti.f64) -> ti.math.vec2:
    """(Laval pressure ratio (2/(kappa+1))^(kappa/(kappa-1)), choked f_m (eq. 15)) [-] of
    a gas: computed once per rates evaluation instead of at every orifice."""
    return ti.math.vec2((2.0 / (kappa + 1.0)) ** (kappa / (kappa - 1.0)),
                        (2.0 / (kappa + 1.0)) ** (1.0 / (kappa - 1.0))
                        * ti.sqrt(kappa / (kappa + 1.0)))


@ti.func
def nusselt_flow_function(pr: ti.f64, kappa: ti.f64, laval: ti.math.vec2) -> ti.f64:
    """Nusselt compressibility factor f_m(p_d/p_u) [eq. 12, 14-15], 0 <= pr <= 1;
    laval: :func:`laval_constants` of kappa."""
    fm = 0.0
    if pr <= laval[0]:
        fm = laval[1]
    else:
        pr_eff = ti.min(pr, 1.0 - EPS_LINEAR)
        # pr^(2/kappa) - pr^((kappa+1)/kappa) = a (a - pr), a = pr^(1/kappa): one pow instead
        # of two (pow was a quarter of the gas flow's time)
        a = pr_eff ** (1.0 / kappa)
        fm = ti.sqrt(kappa / (kappa - 1.0) * (a * (a - pr_eff)))
        if pr > 1.0 - EPS_LINEAR:
            fm = fm * (1.0 - pr) / EPS_LINEAR
    return fm


@ti.func
def orifice_mass_flow(p_1: ti.f64, t_1: ti.f64, p_2: ti.f64, t_2: ti.f64, area: ti.f64,
                      r_gas: ti.f64, kappa: ti.f64, laval: ti.math.vec2) -> ti.f64:
    """Signed ring-gap mass flow from side 1 to side 2 [kg/s] (eq. 9-15).

    The upstream side is whichever pressure is higher; its temperature sets
    the density. laval: :func:`laval_constants` of kappa."""
    sign = 1.0
    p_u, t_u, p_d = p_1, t_1, p_2
    if p_2 > p_1:
        sign = -1.0
        p_u, t_u, p_d = p_2, t_2, p_1
    pr = p_d / p_u
    cd = 0.85 - 0.25 * pr * pr
    fm = nusselt_flow_function(pr, kappa, laval)
    return sign * cd * area * p_u * fm * ti.sqrt(2.0 / (r_gas * t_u))


@ti.func
def gas_viscosity(t: ti.f64) -> ti.f64:
    """Blow-by gas dynamic viscosity [Pa s] at temperature t [K] (eq. 17)."""
    return 3.3e-7 * t ** 0.7


@ti.func
def flank_mass_flow(p_1: ti.f64, p_2: ti.f64, t: ti.f64, eta: ti.f64, gap: ti.f64,
                    length: ti.f64, circumference: ti.f64, r_gas: ti.f64) -> ti.f64:
    """Signed Poiseuille mass flow through a groove flank, side 1 to 2 [kg/s] (eq. 16), of
    gas at t [K] with viscosity eta = gas_viscosity(t) [Pa s]."""
    return (p_1 * p_1 - p_2 * p_2) * gap * gap * gap * circumference / (
        24.0 * eta * r_gas * t * length)


@ti.func
def cylinder_pressure(c: ti.i32, phi_deg: ti.f64, p_cyl_table: ti.template()) -> ti.f64:
    """Linear interpolation of the uniform periodic trace p_cyl_table[c, :] over [0, 720) deg."""
    n = p_cyl_table.shape[1]
    x = (phi_deg - 720.0 * ti.floor(phi_deg / 720.0)) * n / 720.0
    i = ti.cast(ti.floor(x), ti.i32)
    f = x - i
    i0 = i % n
    i1 = (i + 1) % n
    return (1.0 - f) * p_cyl_table[c, i0] + f * p_cyl_table[c, i1]


@ti.func
def ring_row(n_vol: ti.i32, k: ti.i32, j: ti.i32) -> ti.i32:
    """Row of ring k's state j (ST_*) in the state vector."""
    return n_vol + N_RING_STATE * k + j


@ti.func
def stated_friction(c: ti.i32, k: ti.i32, p_up: ti.f64, p_back: ti.f64, p_dn: ti.f64,
                    piston_velocity: ti.f64, ring_gas: ti.template()) -> ti.f64:
    """Liner friction on ring k [N, + down] of the gas-flow-only model: a friction
    coefficient times the ring's radial load (pretension plus back pressure less the
    mean gas pressure on the running face), against the sliding direction."""
    load = ti.max(ring_gas[c, k, RG_TENSION_LOAD]
                  + ring_gas[c, k, RG_FACE_AREA] * (p_back - 0.5 * (p_up + p_dn)), 0.0)
    return -ring_gas[c, k, RG_FRICTION_COEFF] * load * ti.tanh(piston_velocity
                                                               / FRICTION_SPEED_BAND)


@ti.func
def ring_force_down(c: ti.i32, k: ti.i32, p_up: ti.f64, p_back: ti.f64, p_dn: ti.f64,
                    motion: ti.math.vec3, ring_gas: ti.template()) -> ti.f64:
    """Net axial force on ring k [N, + towards the crank] but the flank contacts:
    gas on the side faces, inertia in the piston frame, liner friction (ring_axial)."""
    gas = ring_gas[c, k, RG_SIDE_AREA] * (ax.flank_mean_pressure(p_up, p_back)
                                          - ax.flank_mean_pressure(p_back, p_dn))
    return (gas - ring_gas[c, k, RG_MASS] * motion[2] + ring_gas[c, k, RG_FRICTION_AXIAL]
            + stated_friction(c, k, p_up, p_back, p_dn, motion[1], ring_gas))


@ti.func
def ring_lift_at(c: ti.i32, k: ti.i32, n_vol: ti.i32, theta: ti.f64,
                 work: ti.template()) -> ti.f64:
    """Ring k's lift [m] at the fraction theta of the sub-step: linear between the start
    (work column 0) and the end the implicit ring step found (column RING_END)."""
    row = ring_row(n_vol, k, ST_LIFT)
    lift = work[c, row, 0]
    if theta > 0.0:
        lift = (1.0 - theta) * lift + theta * work[c, row, RING_END]
    return lift


@ti.func
def _predicted_pressures(c: ti.i32, k: ti.i32, n_gas: ti.i32, phi: ti.f64, lead: ti.f64,
                         dt_lead: ti.f64, scalars: ti.template(), p_cyl_table: ti.template(),
                         work: ti.template()) -> ti.math.vec3:
    """(above, behind, below) ring k [Pa] dt_lead [s] (phi + lead [deg]) after the sub-step's
    start: the chamber's from its trace, the volumes' moved on by their rate at the start
    (work column 2)."""
    p_up = cylinder_pressure(c, phi + lead, p_cyl_table)
    if k > 0:
        p_up = work[c, 2 * k - 1, 0] + dt_lead * work[c, 2 * k - 1, 2]
    p_dn = scalars[c, CS_P_CRANKCASE]
    if k < n_gas - 1:
        p_dn = work[c, 2 * k + 1, 0] + dt_lead * work[c, 2 * k + 1, 2]
    return ti.math.vec3(p_up, work[c, 2 * k, 0] + dt_lead * work[c, 2 * k, 2], p_dn)


@ti.func
def ring_step(c: ti.i32, phi: ti.f64, dphi_sub: ti.f64, h: ti.f64, ring_gas: ti.template(),
              volumes: ti.template(), scalars: ti.template(), p_cyl_table: ti.template(),
              work: ti.template(), tab: ti.template()):
    """Every ring's lift and velocity over one sub-step (ring_axial.implicit_step) into
    work column RING_END. The ring's force at the sub-step's end takes the pressures
    predicted from their rates at its start (RK4 stage 1, work column 2):
    a ring under the start pressures alone lags the gas by a sub-step, which drove a
    spurious flutter at the default sub-step. The RK4 stages after stage 1 then see
    the lift move linearly over the sub-step."""
    n_gas = ring_gas.shape[1]
    n_vol = volumes.shape[1]
    motion = case_motion(c, phi + dphi_sub, scalars)
    for k in range(n_gas):
        p = _predicted_pressures(c, k, n_gas, phi, dphi_sub, h, scalars, p_cyl_table, work)
        f_down = ring_force_down(c, k, p[0], p[1], p[2], motion, ring_gas)
        lift = ring_row(n_vol, k, ST_LIFT)
        vel = ring_row(n_vol, k, ST_VELOCITY)
        y = ax.implicit_step(work[c, lift, 0], work[c, vel, 0], h, f_down,
                             ring_gas[c, k, RG_SIDE_CLEARANCE], ring_gas[c, k, RG_MASS],
                             ring_gas[c, k, RG_FLANK_SIGMA], ring_gas[c, k, RG_FLANK_CONTACT],
                             ring_gas[c, k, RG_FLANK_DAMPING], tab)
        work[c, lift, RING_END] = y[0]
        work[c, vel, RING_END] = y[1]


@ti.func
def case_motion(c: ti.i32, phi_deg: ti.f64, scalars: ti.template()) -> ti.math.vec3:
    """Piston (position [m], velocity [m/s], acceleration [m/s^2]) of case c at phi_deg,
    all + towards the crank (kinematics.piston_motion with the case's crank train)."""
    return piston_motion(phi_deg * ti.math.pi / 180.0, scalars[c, CS_CRANK_RADIUS],
                         scalars[c, CS_CONROD], scalars[c, CS_PIN_OFFSET], scalars[c, CS_OMEGA])


@ti.func
def gas_rates(c: ti.i32, phi_deg: ti.f64, col_in: ti.i32, col_out: ti.i32, record: ti.i32,
              theta: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
              scalars: ti.template(), p_cyl_table: ti.template(), work: ti.template(),
              flank_trace: ti.template()) -> ti.math.vec2:
    """Rates of every state row of case c for the pressures in work[c, :, col_in] and
    the rings' lifts at the fraction theta of the sub-step (ring_lift_at).

    Writes dp/dt [Pa/s] of the volumes and the rates of the rings' leak rows to
    work[c, :, col_out] (lift and velocity rows: 0, the ring step moves them);
    returns (mass flow from the chamber into the pack, mass flow from the pack
    into the crankcase) [kg/s]. With record >= 0 each ring's lift [m] is written
    to flank_trace[c, k, record].
    """
    n_gas = ring_gas.shape[1]
    n_vol = volumes.shape[1]
    r_gas = scalars[c, CS_R_GAS]
    kappa = scalars[c, CS_KAPPA]
    p_chamber = cylinder_pressure(c, phi_deg, p_cyl_table)
    laval = laval_constants(kappa)
    for v in range(work.shape[1]):
        work[c, v, col_out] = 0.0
    m_in = 0.0
    m_out = 0.0
    for k in range(n_gas):
        p_up = p_chamber
        t_up = scalars[c, CS_T_TOP_LAND]
        if k > 0:
            p_up = work[c, 2 * k - 1, col_in]
            t_up = volumes[c, 2 * k - 1, VOL_TEMPERATURE]
        p_back = work[c, 2 * k, col_in]
        p_dn = scalars[c, CS_P_CRANKCASE]
        t_dn = scalars[c, CS_T_BOTTOM_LAND]
        if k < n_gas - 1:
            p_dn = work[c, 2 * k + 1, col_in]
            t_dn = volumes[c, 2 * k + 1, VOL_TEMPERATURE]
        m_gap = orifice_mass_flow(p_up, t_up, p_dn, t_dn, ring_gas[c, k, RG_GAP_AREA], r_gas, kappa,
                                  laval)
        lift = ring_lift_at(c, k, n_vol, theta, work)
        gaps = ax.flank_flow_gaps(lift, ring_gas[c, k, RG_SIDE_CLEARANCE],
                                  ring_gas[c, k, RG_RESIDUAL])
        t_groove = ring_gas[c, k, RG_GROOVE_T]
        length = ring_gas[c, k, RG_FLANK_LENGTH]
        circ = ring_gas[c, k, RG_CIRCUMFERENCE]
        eta = ring_gas[c, k, RG_FLANK_VISCOSITY]
        m_upper = flank_mass_flow(p_up, p_back, t_groove, eta, gaps[0], length, circ, r_gas)
        m_lower = flank_mass_flow(p_back, p_dn, t_groove, eta, gaps[1], length, circ, r_gas)
        work[c, ring_row(n_vol, k, ST_MASS_GAP), col_out] = m_gap
        work[c, ring_row(n_vol, k, ST_MASS_FLANK), col_out] = m_lower
        work[c, 2 * k, col_out] = work[c, 2 * k, col_out] + m_upper - m_lower
        if k > 0:
            work[c, 2 * k - 1, col_out] = work[c, 2 * k - 1, col_out] - m_gap - m_upper
        else:
            m_in = m_gap + m_upper
        if k < n_gas - 1:
            work[c, 2 * k + 1, col_out] = work[c, 2 * k + 1, col_out] + m_gap + m_lower
        else:
            m_out = m_gap + m_lower
        if record >= 0:
            flank_trace[c, k, record] = lift
    for v in range(n_vol):
        work[c, v, col_out] = work[c, v, col_out] * r_gas * volumes[c, v, VOL_TEMPERATURE] / \
            volumes[c, v, VOL_VOLUME]
    return ti.math.vec2(m_in, m_out)


@ti.func
def stiffness_estimate(c: ti.i32, p_ref: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
                       scalars: ti.template()) -> ti.f64:
    """Upper estimate of the largest eigenvalue of the flow Jacobian [1/s].

    Each volume's rate is (R T / V) times the sum of the conductances
    d(mdot)/dp of its paths: flanks at the widest gap (side clearance plus
    finish) and pressure p_ref
    (the highest pressure of the step), gaps at the laminar-continuation
    slope C_d,max A sqrt(2/(R T)) / sqrt(EPS_LINEAR), the orifice's steepest.
    """
    n_gas = ring_gas.shape[1]
    n_vol = 2 * n_gas - 1
    r_gas = scalars[c, CS_R_GAS]
    lam = 0.0
    for v in range(n_vol):
        g = 0.0
        t_v = volumes[c, v, VOL_TEMPERATURE]
        # rings touching volume v: a back volume 2k touches ring k's flanks;
        # a land 2k+1 touches ring k (gap, lower flank) and ring k+1 (gap, upper flank)
        for k in range(n_gas):
            touches_gap = (v == 2 * k - 1) or (v == 2 * k + 1)
            flanks = 0.0
            if v == 2 * k:
                flanks = 2.0
            elif touches_gap:
                flanks = 1.0
            if touches_gap:
                g = g + CD_MAX * ring_gas[c, k, RG_GAP_AREA] * ti.sqrt(2.0 / (r_gas * t_v)) \
                    / ti.sqrt(EPS_LINEAR)
            if flanks > 0.0:
                h = ring_gas[c, k, RG_SIDE_CLEARANCE] + ring_gas[c, k, RG_RESIDUAL]
                t_g = ring_gas[c, k, RG_GROOVE_T]
                g = g + flanks * 2.0 * p_ref * h * h * h * ring_gas[c, k, RG_CIRCUMFERENCE] / (
                    24.0 * ring_gas[c, k, RG_FLANK_VISCOSITY] * r_gas * t_g
                    * ring_gas[c, k, RG_FLANK_LENGTH])
        lam = ti.max(lam, g * r_gas * t_v / volumes[c, v, VOL_VOLUME])
    return lam


RING_END = 4          # work column of the rings' lift and velocity at the sub-step's end
N_WORK_COLUMNS = 5    # work[c, row, :]: state, RK4 stage, rate, RK4 sum, ring end


# columns of cycle_totals[c, :]
CT_MASS_IN = 0        # kg from the chamber into the pack over the cycle
CT_MASS_OUT = 1       # kg from the pack into the crankcase over the cycle
CT_CHANGE = 2         # max |p - p_previous_cycle| [Pa]; relative to CT_PMAX after the cycle
CT_SUBSTEPS = 3       # RK4 sub-steps in the cycle
CT_FAIL_STEP = 4      # crank step of a failure
CT_PMAX = 5           # peak labyrinth pressure of the cycle [Pa]
CT_RING_LEAK = 6      # + 2k: kg through ring k's gap over the cycle, + 2k + 1: its lower flank
N_TOTALS = 6          # columns before the rings' leaks


def n_totals(n_gas: int) -> int:
    """Columns of cycle_totals for n_gas sealing rings."""
    return N_TOTALS + 2 * n_gas


@ti.func
def gas_cycle_begin(c: ti.i32, ring_gas: ti.template(), p_state: ti.template(),
                    work: ti.template(), cycle_totals: ti.template()):
    """Load the state at 0 deg into the RK4 work array, restart the rings' leak
    integrals, clear the cycle totals and set the gas viscosity in each groove
    (RG_FLANK_VISCOSITY, from RG_GROOVE_T: once per cycle, not per flank flow)."""
    for k in range(ring_gas.shape[1]):
        ring_gas[c, k, RG_FLANK_VISCOSITY] = gas_viscosity(ring_gas[c, k, RG_GROOVE_T])
    for v in range(p_state.shape[1]):
        work[c, v, 0] = p_state[c, v]
    n_vol = p_state.shape[1] - N_RING_STATE * ((cycle_totals.shape[1] - N_TOTALS) // 2)
    for k in range((cycle_totals.shape[1] - N_TOTALS) // 2):
        work[c, ring_row(n_vol, k, ST_MASS_GAP), 0] = 0.0
        work[c, ring_row(n_vol, k, ST_MASS_FLANK), 0] = 0.0
    for k in range(cycle_totals.shape[1]):
        cycle_totals[c, k] = 0.0


@ti.func
def gas_cycle_end(c: ti.i32, p_state: ti.template(), work: ti.template(),
                  cycle_totals: ti.template()):
    """Store the state at 720 deg, the rings' leaks of the cycle, and make the cycle
    change relative to the peak."""
    for v in range(p_state.shape[1]):
        p_state[c, v] = work[c, v, 0]
    n_gas = (cycle_totals.shape[1] - N_TOTALS) // 2
    n_vol = p_state.shape[1] - N_RING_STATE * n_gas
    for k in range(n_gas):
        cycle_totals[c, CT_RING_LEAK + 2 * k] = work[c, ring_row(n_vol, k, ST_MASS_GAP), 0]
        cycle_totals[c, CT_RING_LEAK + 2 * k + 1] = work[c, ring_row(n_vol, k, ST_MASS_FLANK), 0]
    cycle_totals[c, CT_CHANGE] = cycle_totals[c, CT_CHANGE] / ti.max(cycle_totals[c, CT_PMAX], 1.0)


@ti.func
def rk4_substep(c: ti.i32, phi: ti.f64, dphi_sub: ti.f64, h: ti.f64, record: ti.i32,
                ring_gas: ti.template(), volumes: ti.template(), scalars: ti.template(),
                p_cyl_table: ti.template(), work: ti.template(), flank_trace: ti.template(),
                tab: ti.template()) -> ti.math.vec4:
    """One classic RK4 sub-step of h [s] of every state row of case c (work column 0);
    returns (b1[0], b1[1], RK4-weighted boundary flows [kg/s] in, out)."""
    n_state = work.shape[1]
    n_vol = volumes.shape[1]
    b1 = gas_rates(c, phi, 0, 2, record, 0.0, ring_gas, volumes, scalars, p_cyl_table, work,
                   flank_trace)
    ring_step(c, phi, dphi_sub, h, ring_gas, volumes, scalars, p_cyl_table, work, tab)
    for v in range(n_state):
        work[c, v, 3] = work[c, v, 2]
        work[c, v, 1] = work[c, v, 0] + 0.5 * h * work[c, v, 2]
    b2 = gas_rates(c, phi + 0.5 * dphi_sub, 1, 2, -1, 0.5, ring_gas, volumes, scalars,
                   p_cyl_table, work, flank_trace)
    for v in range(n_state):
        work[c, v, 3] = work[c, v, 3] + 2.0 * work[c, v, 2]
        work[c, v, 1] = work[c, v, 0] + 0.5 * h * work[c, v, 2]
    b3 = gas_rates(c, phi + 0.5 * dphi_sub, 1, 2, -1, 0.5, ring_gas, volumes, scalars,
                   p_cyl_table, work, flank_trace)
    for v in range(n_state):
        work[c, v, 3] = work[c, v, 3] + 2.0 * work[c, v, 2]
        work[c, v, 1] = work[c, v, 0] + h * work[c, v, 2]
    b4 = gas_rates(c, phi + dphi_sub, 1, 2, -1, 1.0, ring_gas, volumes, scalars,
                   p_cyl_table, work, flank_trace)
    for v in range(n_state):
        work[c, v, 0] = work[c, v, 0] + h / 6.0 * (work[c, v, 3] + work[c, v, 2])
    for k in range(ring_gas.shape[1]):
        for j in ti.static((ST_LIFT, ST_VELOCITY)):
            work[c, ring_row(n_vol, k, j), 0] = work[c, ring_row(n_vol, k, j), RING_END]
    boundary = b1 + 2.0 * b2 + 2.0 * b3 + b4
    return ti.math.vec4(b1[0], b1[1], boundary[0], boundary[1])


@ti.func
def substeps_needed(c: ti.i32, phi0: ti.f64, dphi: ti.f64, dt_step: ti.f64,
                    stability_factor: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
                    scalars: ti.template(), p_cyl_table: ti.template(),
                    work: ti.template()) -> ti.f64:
    """RK4 sub-steps the step needs for the flows' stability, as a float (the rings'
    stiff contacts are integrated implicitly: ring_step)."""
    p_ref = ti.max(cylinder_pressure(c, phi0, p_cyl_table),
                   cylinder_pressure(c, phi0 + dphi, p_cyl_table))
    for v in range(volumes.shape[1]):
        p_ref = ti.max(p_ref, work[c, v, 0])
    lam = stiffness_estimate(c, p_ref, ring_gas, volumes, scalars)
    return ti.ceil(lam * dt_step / (RK4_STABILITY * stability_factor))


@ti.func
def gas_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, max_substeps: ti.i32,
             stability_factor: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
             scalars: ti.template(), p_cyl_table: ti.template(), work: ti.template(),
             p_trace: ti.template(), mdot_blowby: ti.template(), mdot_blowback: ti.template(),
             flank_trace: ti.template(), cycle_totals: ti.template(),
             status: ti.template(), tab: ti.template()) -> ti.i32:
    """Advance case c over crank step ``step`` (of n_steps per 720 deg) by RK4.

    The state is work[c, :, 0] (pressures [Pa], then the rings' rows). Records
    pressures, flows and ring lifts at the start of the step, accumulates
    cycle_totals[c, CT_*] and returns 1 on success, 0 when the case failed
    (status[c] says why).
    """
    n_vol = volumes.shape[1]
    omega = scalars[c, CS_OMEGA]
    dphi = 720.0 / n_steps
    dt_step = dphi * ti.math.pi / 180.0 / omega
    phi0 = step * dphi
    ok = 1
    for v in range(n_vol):
        new = work[c, v, 0]
        cycle_totals[c, CT_CHANGE] = ti.max(cycle_totals[c, CT_CHANGE],
                                            ti.abs(new - p_trace[c, v, step]))
        cycle_totals[c, CT_PMAX] = ti.max(cycle_totals[c, CT_PMAX], new)
        p_trace[c, v, step] = new
    n_sub_f = substeps_needed(c, phi0, dphi, dt_step, stability_factor, ring_gas, volumes,
                              scalars, p_cyl_table, work)
    if n_sub_f > 1.0 * max_substeps:
        # integrating with fewer sub-steps would be unstable: stop this case
        status[c] = STATUS_SUBSTEP_LIMIT
        cycle_totals[c, CT_FAIL_STEP] = 1.0 * step
        ok = 0
    else:
        n_sub = 1
        if n_sub_f > 1.0:
            n_sub = ti.cast(n_sub_f, ti.i32)
        h = dt_step / n_sub
        dphi_sub = dphi / n_sub
        for sub in range(n_sub):
            record = -1
            if sub == 0:
                record = step
            b = rk4_substep(c, phi0 + sub * dphi_sub, dphi_sub, h, record, ring_gas, volumes,
                            scalars, p_cyl_table, work, flank_trace, tab)
            if sub == 0:
                mdot_blowback[c, step] = -b[0]
                mdot_blowby[c, step] = b[1]
            cycle_totals[c, CT_MASS_IN] = cycle_totals[c, CT_MASS_IN] + h / 6.0 * b[2]
            cycle_totals[c, CT_MASS_OUT] = cycle_totals[c, CT_MASS_OUT] + h / 6.0 * b[3]
        cycle_totals[c, CT_SUBSTEPS] = cycle_totals[c, CT_SUBSTEPS] + n_sub
        for v in range(n_vol):
            p = work[c, v, 0]
            if not (p > 0.0 and p < 1.0e9):  # also catches NaN
                ok = 0
        for v in range(n_vol, work.shape[1]):
            if not (ti.abs(work[c, v, 0]) < 1.0e30):  # NaN or runaway ring motion
                ok = 0
        if ok == 0:
            status[c] = STATUS_NONFINITE
            cycle_totals[c, CT_FAIL_STEP] = 1.0 * step
    return ok


@ti.func
def advance_gas_cycle(c: ti.i32, n_steps: ti.i32, max_substeps: ti.i32, stability_factor: ti.f64,
                      ring_gas: ti.template(), volumes: ti.template(), scalars: ti.template(),
                      p_cyl_table: ti.template(), p_state: ti.template(), work: ti.template(),
                      p_trace: ti.template(), mdot_blowby: ti.template(),
                      mdot_blowback: ti.template(), flank_trace: ti.template(),
                      cycle_totals: ti.template(), status: ti.template(), tab: ti.template()):
    """Advance case c over one 720-deg cycle of n_steps crank steps (gas flow alone).

    p_state[c, :] (gas_layout.n_state rows) is the state at 0 deg on entry and at
    720 deg on exit; cycle_totals[c, CT_*] as documented at the columns.
    """
    gas_cycle_begin(c, ring_gas, p_state, work, cycle_totals)
    for step in range(n_steps):
        if gas_step(c, step, n_steps, max_substeps, stability_factor, ring_gas, volumes, scalars,
                    p_cyl_table, work, p_trace, mdot_blowby, mdot_blowback, flank_trace,
                    cycle_totals, status, tab) == 0:
            break
    gas_cycle_end(c, p_state, work, cycle_totals)


@ti.kernel
def run_gas_cycle(active: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  n_steps: ti.i32, max_substeps: ti.i32, stability_factor: ti.f64,
                  ring_gas: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  volumes: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  p_cyl_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  p_state: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  work: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  p_trace: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  mdot_blowby: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  mdot_blowback: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  flank_trace: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  cycle_totals: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  status: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  n_lanes: ti.i32, lane_block: ti.i32,
                  tab: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """One cycle of the labyrinth for every case with active[c] != 0 (see advance_gas_cycle).

    Cases are dealt round-robin to n_lanes workers: the outer loop has
    n_lanes * lane_block iterations of which only every lane_block-th works.
    On the CPU the backend gives each thread at least 512 consecutive
    iterations, so a plain loop over fewer than ~1024 cases runs on one
    thread; lane_block = 512 and n_lanes = threads spreads even a small batch
    over all cores (taichi-notes item 1). On a GPU use lane_block = 1 and
    n_lanes = the number of cases. Each case's arithmetic is unchanged, so
    results do not depend on the lane layout. tab: contact.f52_table() (the
    flank contact of ring_axial)."""
    for it in range(n_lanes * lane_block):
        if it % lane_block == 0:
            c = it // lane_block
            while c < active.shape[0]:
                if active[c] != 0:
                    advance_gas_cycle(c, n_steps, max_substeps, stability_factor, ring_gas,
                                      volumes, scalars, p_cyl_table, p_state, work, p_trace,
                                      mdot_blowby, mdot_blowback, flank_trace, cycle_totals,
                                      status, tab)
                c = c + n_lanes


@ti.kernel
def orifice_batch(p_up: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  p_down: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  t_up: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  area: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  r_gas: ti.f64, kappa: ti.f64,
                  out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """Ring-gap orifice mass flow [kg/s] for arrays of conditions (tests, tools)."""
    for i in range(out.shape[0]):
        out[i] = orifice_mass_flow(p_up[i], t_up[i], p_down[i], t_up[i], area[i], r_gas, kappa,
                                   laval_constants(kappa))
