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

Quasi-static flank seating (RingSIM ignores axial ring motion)
    The ring sits on the flank its net axial force pushes it to: gas force
    (p_above - p_below) A_side / 2 (the pressure falls linearly across each
    seated flank, so each face carries the mean of its two edge pressures;
    the difference of those means is half the land-to-land difference),
    inertia -m a (a the piston acceleration, positive towards the crank)
    and, when the lubrication model supplies it, liner friction. The
    seated flank keeps only the residual clearance (piston.flank_seal_gap);
    the other opens to side clearance minus residual. The two positions are
    blended by tanh(F / SEAT_FORCE_BAND) with a 2 N band, small against the
    gas forces of hundreds of newtons but wide enough that the switch is a
    continuous function of the state: a hard switch chatters between the
    flanks step by step wherever gas and inertia forces balance, and makes
    results discontinuous in the inputs.

Integration
    Volumes are isothermal at the piston temperature [thesis ch. 4.4]:
    dp_i/dt = (R T_i / V_i) sum(mdot into i) [eq. 4-6 with m0/p0 = V/(R T)].
    Classic RK4 [eq. 18-19] with sub-steps per crank step chosen from an
    estimate of the largest eigenvalue of the flow Jacobian (groove flanks
    into small back volumes are stiff: time constants down to ~1 us at peak
    pressure). The boundary fluxes (chamber in, crankcase out) are integrated
    with the same RK weights, so gas mass is conserved to rounding.

Regularisation
    The Nusselt function has infinite slope at p_d = p_u; below a relative
    pressure difference of ``EPS_LINEAR`` the orifice flow is continued
    linearly to zero (a laminar limit), which keeps explicit sub-steps bounded.
"""
import taichi as ti

from .kinematics import piston_motion

# the input arrays' column layout lives in a Taichi-free module (ringsim_ti.batch uses it)
from .gas_layout import (  # noqa: F401
    RG_GAP_AREA, RG_FLANK_LENGTH, RG_SIDE_CLEARANCE, RG_RESIDUAL, RG_CIRCUMFERENCE,
    RG_SIDE_AREA, RG_MASS, RG_GROOVE_T, RG_FRICTION_AXIAL, N_RING_COLUMNS, VOL_VOLUME,
    VOL_TEMPERATURE, N_VOLUME_COLUMNS, CS_OMEGA, CS_CRANK_RADIUS, CS_CONROD, CS_PIN_OFFSET,
    CS_P_CRANKCASE, CS_T_TOP_LAND, CS_T_BOTTOM_LAND, CS_R_GAS, CS_KAPPA, N_SCALAR_COLUMNS,
)

EPS_LINEAR = 1.0e-3        # relative pressure difference of the laminar continuation
RK4_STABILITY = 2.785      # real-axis stability limit of classic RK4 (|lambda dt|)
CD_MAX = 0.85              # upper bound of eq. 10
SEAT_FORCE_BAND = 2.0      # N

# status codes (ringsim_ti.solver maps them to text)
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_SUBSTEP_LIMIT = 2


@ti.func
def nusselt_flow_function(pr: ti.f64, kappa: ti.f64) -> ti.f64:
    """Nusselt compressibility factor f_m(p_d/p_u) [eq. 12, 14-15], 0 <= pr <= 1."""
    pr_laval = (2.0 / (kappa + 1.0)) ** (kappa / (kappa - 1.0))
    fm = 0.0
    if pr <= pr_laval:
        fm = (2.0 / (kappa + 1.0)) ** (1.0 / (kappa - 1.0)) * ti.sqrt(kappa / (kappa + 1.0))
    else:
        pr_eff = ti.min(pr, 1.0 - EPS_LINEAR)
        fm = ti.sqrt(kappa / (kappa - 1.0)
                     * (pr_eff ** (2.0 / kappa) - pr_eff ** ((kappa + 1.0) / kappa)))
        if pr > 1.0 - EPS_LINEAR:
            fm = fm * (1.0 - pr) / EPS_LINEAR
    return fm


@ti.func
def orifice_mass_flow(p_1: ti.f64, t_1: ti.f64, p_2: ti.f64, t_2: ti.f64, area: ti.f64,
                      r_gas: ti.f64, kappa: ti.f64) -> ti.f64:
    """Signed ring-gap mass flow from side 1 to side 2 [kg/s] (eq. 9-15).

    The upstream side is whichever pressure is higher; its temperature sets
    the density."""
    sign = 1.0
    p_u, t_u, p_d = p_1, t_1, p_2
    if p_2 > p_1:
        sign = -1.0
        p_u, t_u, p_d = p_2, t_2, p_1
    pr = p_d / p_u
    cd = 0.85 - 0.25 * pr * pr
    fm = nusselt_flow_function(pr, kappa)
    return sign * cd * area * p_u * fm * ti.sqrt(2.0 / (r_gas * t_u))


@ti.func
def gas_viscosity(t: ti.f64) -> ti.f64:
    """Blow-by gas dynamic viscosity [Pa s] at temperature t [K] (eq. 17)."""
    return 3.3e-7 * t ** 0.7


@ti.func
def flank_mass_flow(p_1: ti.f64, p_2: ti.f64, t: ti.f64, gap: ti.f64, length: ti.f64,
                    circumference: ti.f64, r_gas: ti.f64) -> ti.f64:
    """Signed Poiseuille mass flow through a groove flank, side 1 to 2 [kg/s] (eq. 16)."""
    return (p_1 * p_1 - p_2 * p_2) * gap * gap * gap * circumference / (
        24.0 * gas_viscosity(t) * r_gas * t * length)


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
def gas_rates(c: ti.i32, phi_deg: ti.f64, col_in: ti.i32, col_out: ti.i32, record: ti.i32,
              ring_gas: ti.template(), volumes: ti.template(), scalars: ti.template(),
              p_cyl_table: ti.template(), work: ti.template(),
              flank_trace: ti.template()) -> ti.math.vec2:
    """dp/dt of every volume of case c for the pressures in work[c, :, col_in].

    Writes dp/dt [Pa/s] to work[c, :, col_out]; returns (mass flow from the
    chamber into the pack, mass flow from the pack into the crankcase) [kg/s].
    With record >= 0 the seated flank of each ring (+1 lower, -1 upper) is
    written to flank_trace[c, k, record].
    """
    n_gas = ring_gas.shape[1]
    n_vol = 2 * n_gas - 1
    r_gas = scalars[c, CS_R_GAS]
    kappa = scalars[c, CS_KAPPA]
    motion = piston_motion(phi_deg * ti.math.pi / 180.0, scalars[c, CS_CRANK_RADIUS],
                           scalars[c, CS_CONROD], scalars[c, CS_PIN_OFFSET], scalars[c, CS_OMEGA])
    p_chamber = cylinder_pressure(c, phi_deg, p_cyl_table)
    for v in range(n_vol):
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
        m_gap = orifice_mass_flow(p_up, t_up, p_dn, t_dn, ring_gas[c, k, RG_GAP_AREA], r_gas, kappa)
        f_axial = (0.5 * (p_up - p_dn) * ring_gas[c, k, RG_SIDE_AREA]
                   - ring_gas[c, k, RG_MASS] * motion[2] + ring_gas[c, k, RG_FRICTION_AXIAL])
        residual = ring_gas[c, k, RG_RESIDUAL]
        opened = ring_gas[c, k, RG_SIDE_CLEARANCE] - residual
        # seat = +1 on the lower flank, -1 on the upper; blended over a force
        # band so the switch is continuous (a hard switch chatters numerically
        # where gas and inertia forces balance)
        seat = ti.tanh(f_axial / SEAT_FORCE_BAND)
        h_upper = residual + 0.5 * (1.0 + seat) * (opened - residual)
        h_lower = residual + 0.5 * (1.0 - seat) * (opened - residual)
        t_groove = ring_gas[c, k, RG_GROOVE_T]
        length = ring_gas[c, k, RG_FLANK_LENGTH]
        circ = ring_gas[c, k, RG_CIRCUMFERENCE]
        m_upper = flank_mass_flow(p_up, p_back, t_groove, h_upper, length, circ, r_gas)
        m_lower = flank_mass_flow(p_back, p_dn, t_groove, h_lower, length, circ, r_gas)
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
            flank_trace[c, k, record] = seat
    for v in range(n_vol):
        work[c, v, col_out] = work[c, v, col_out] * r_gas * volumes[c, v, VOL_TEMPERATURE] / \
            volumes[c, v, VOL_VOLUME]
    return ti.math.vec2(m_in, m_out)


@ti.func
def stiffness_estimate(c: ti.i32, p_ref: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
                       scalars: ti.template()) -> ti.f64:
    """Upper estimate of the largest eigenvalue of the flow Jacobian [1/s].

    Each volume's rate is (R T / V) times the sum of the conductances
    d(mdot)/dp of its paths: flanks at the open clearance and pressure p_ref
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
                h = ring_gas[c, k, RG_SIDE_CLEARANCE] - ring_gas[c, k, RG_RESIDUAL]
                t_g = ring_gas[c, k, RG_GROOVE_T]
                g = g + flanks * 2.0 * p_ref * h * h * h * ring_gas[c, k, RG_CIRCUMFERENCE] / (
                    24.0 * gas_viscosity(t_g) * r_gas * t_g * ring_gas[c, k, RG_FLANK_LENGTH])
        lam = ti.max(lam, g * r_gas * t_v / volumes[c, v, VOL_VOLUME])
    return lam


# columns of cycle_totals[c, :]
CT_MASS_IN = 0        # kg from the chamber into the pack over the cycle
CT_MASS_OUT = 1       # kg from the pack into the crankcase over the cycle
CT_CHANGE = 2         # max |p - p_previous_cycle| [Pa]; relative to CT_PMAX after the cycle
CT_SUBSTEPS = 3       # RK4 sub-steps in the cycle
CT_FAIL_STEP = 4      # crank step of a failure
CT_PMAX = 5           # peak labyrinth pressure of the cycle [Pa]
N_TOTALS = 6


@ti.func
def gas_cycle_begin(c: ti.i32, p_state: ti.template(), work: ti.template(),
                    cycle_totals: ti.template()):
    """Load the state at 0 deg into the RK4 work array and clear the cycle totals."""
    for v in range(p_state.shape[1]):
        work[c, v, 0] = p_state[c, v]
    for k in range(cycle_totals.shape[1]):
        cycle_totals[c, k] = 0.0


@ti.func
def gas_cycle_end(c: ti.i32, p_state: ti.template(), work: ti.template(),
                  cycle_totals: ti.template()):
    """Store the state at 720 deg and make the cycle change relative to the peak."""
    for v in range(p_state.shape[1]):
        p_state[c, v] = work[c, v, 0]
    cycle_totals[c, CT_CHANGE] = cycle_totals[c, CT_CHANGE] / ti.max(cycle_totals[c, CT_PMAX], 1.0)


@ti.func
def gas_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, max_substeps: ti.i32,
             stability_factor: ti.f64, ring_gas: ti.template(), volumes: ti.template(),
             scalars: ti.template(), p_cyl_table: ti.template(), work: ti.template(),
             p_trace: ti.template(), mdot_blowby: ti.template(), mdot_blowback: ti.template(),
             flank_trace: ti.template(), cycle_totals: ti.template(),
             status: ti.template()) -> ti.i32:
    """Advance case c over crank step ``step`` (of n_steps per 720 deg) by RK4.

    The state is work[c, :, 0] [Pa]. Records pressures, flows and seating at
    the start of the step, accumulates cycle_totals[c, CT_*] and returns 1 on
    success, 0 when the case failed (status[c] says why).
    """
    n_vol = work.shape[1]
    omega = scalars[c, CS_OMEGA]
    dphi = 720.0 / n_steps
    dt_step = dphi * ti.math.pi / 180.0 / omega
    phi0 = step * dphi
    ok = 1
    p_ref = ti.max(cylinder_pressure(c, phi0, p_cyl_table),
                   cylinder_pressure(c, phi0 + dphi, p_cyl_table))
    for v in range(n_vol):
        new = work[c, v, 0]
        cycle_totals[c, CT_CHANGE] = ti.max(cycle_totals[c, CT_CHANGE],
                                            ti.abs(new - p_trace[c, v, step]))
        cycle_totals[c, CT_PMAX] = ti.max(cycle_totals[c, CT_PMAX], new)
        p_ref = ti.max(p_ref, new)
        p_trace[c, v, step] = new
    lam = stiffness_estimate(c, p_ref, ring_gas, volumes, scalars)
    n_sub_f = ti.ceil(lam * dt_step / (RK4_STABILITY * stability_factor))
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
            phi = phi0 + sub * dphi_sub
            record = -1
            if sub == 0:
                record = step
            b1 = gas_rates(c, phi, 0, 2, record, ring_gas, volumes, scalars, p_cyl_table, work,
                           flank_trace)
            if sub == 0:
                mdot_blowback[c, step] = -b1[0]
                mdot_blowby[c, step] = b1[1]
            for v in range(n_vol):
                work[c, v, 3] = work[c, v, 2]
                work[c, v, 1] = work[c, v, 0] + 0.5 * h * work[c, v, 2]
            b2 = gas_rates(c, phi + 0.5 * dphi_sub, 1, 2, -1, ring_gas, volumes, scalars,
                           p_cyl_table, work, flank_trace)
            for v in range(n_vol):
                work[c, v, 3] = work[c, v, 3] + 2.0 * work[c, v, 2]
                work[c, v, 1] = work[c, v, 0] + 0.5 * h * work[c, v, 2]
            b3 = gas_rates(c, phi + 0.5 * dphi_sub, 1, 2, -1, ring_gas, volumes, scalars,
                           p_cyl_table, work, flank_trace)
            for v in range(n_vol):
                work[c, v, 3] = work[c, v, 3] + 2.0 * work[c, v, 2]
                work[c, v, 1] = work[c, v, 0] + h * work[c, v, 2]
            b4 = gas_rates(c, phi + dphi_sub, 1, 2, -1, ring_gas, volumes, scalars,
                           p_cyl_table, work, flank_trace)
            for v in range(n_vol):
                work[c, v, 0] = work[c, v, 0] + h / 6.0 * (work[c, v, 3] + work[c, v, 2])
            boundary = b1 + 2.0 * b2 + 2.0 * b3 + b4
            cycle_totals[c, CT_MASS_IN] = cycle_totals[c, CT_MASS_IN] + h / 6.0 * boundary[0]
            cycle_totals[c, CT_MASS_OUT] = cycle_totals[c, CT_MASS_OUT] + h / 6.0 * boundary[1]
        cycle_totals[c, CT_SUBSTEPS] = cycle_totals[c, CT_SUBSTEPS] + n_sub
        for v in range(n_vol):
            p = work[c, v, 0]
            if not (p > 0.0 and p < 1.0e9):  # also catches NaN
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
                      cycle_totals: ti.template(), status: ti.template()):
    """Advance case c over one 720-deg cycle of n_steps crank steps (gas flow alone).

    p_state[c, :] [Pa] is the state at 0 deg on entry and at 720 deg on exit;
    cycle_totals[c, CT_*] as documented at the columns.
    """
    gas_cycle_begin(c, p_state, work, cycle_totals)
    for step in range(n_steps):
        if gas_step(c, step, n_steps, max_substeps, stability_factor, ring_gas, volumes, scalars,
                    p_cyl_table, work, p_trace, mdot_blowby, mdot_blowback, flank_trace,
                    cycle_totals, status) == 0:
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
                  n_lanes: ti.i32, lane_block: ti.i32):
    """One cycle of the labyrinth for every case with active[c] != 0 (see advance_gas_cycle).

    Cases are dealt round-robin to n_lanes workers: the outer loop has
    n_lanes * lane_block iterations of which only every lane_block-th works.
    On the CPU the backend gives each thread at least 512 consecutive
    iterations, so a plain loop over fewer than ~1024 cases runs on one
    thread; lane_block = 512 and n_lanes = threads spreads even a small batch
    over all cores (taichi-notes item 1). On a GPU use lane_block = 1 and
    n_lanes = the number of cases. Each case's arithmetic is unchanged, so
    results do not depend on the lane layout."""
    for it in range(n_lanes * lane_block):
        if it % lane_block == 0:
            c = it // lane_block
            while c < active.shape[0]:
                if active[c] != 0:
                    advance_gas_cycle(c, n_steps, max_substeps, stability_factor, ring_gas,
                                      volumes, scalars, p_cyl_table, p_state, work, p_trace,
                                      mdot_blowby, mdot_blowback, flank_trace, cycle_totals,
                                      status)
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
        out[i] = orifice_mass_flow(p_up[i], t_up[i], p_down[i], t_up[i], area[i], r_gas, kappa)
