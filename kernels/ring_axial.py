"""Axial motion of a sealing ring in its groove (ring lift and flutter; issue 15).

RingSIM (thesis ch. 4.4) seats each ring quasi-statically on one flank; here
the ring's axial position in its groove is state, integrated with the
labyrinth gas flow (:mod:`gasflow`), as the MIT and commercial ring-pack
models do.

State of ring k
    lift z [m]: the distance of the ring's lower side face from the groove's
    lower flank (mean planes), so the lower flank gap is z and the upper one
    s - z with s the side clearance; axial velocity w = dz/dt [m/s]. Both are
    positive towards the combustion chamber.

Equation of motion (piston frame)
    m dw/dt = F_c(z) - F_c(s - z) - (c(z) + c(s - z)) w - F_down

    F_down  = A (pbar(p_above, p_back) - pbar(p_back, p_below))     gas on the side faces
              - m a                                                 inertia, a the piston
                                                                    acceleration (+ to the crank)
              + F_friction                                          liner friction (+ down)

    A is the ring's side-face area. The gas crosses each flank as isothermal
    compressible Poiseuille flow (gasflow, eq. 16), so p^2 falls linearly
    across the flank and the face carries the mean
    pbar(p1, p2) = (2/3) (p1^2 + p1 p2 + p2^2) / (p1 + p2).
    (The incompressible mean (p1 + p2)/2 makes the gas force independent of
    the back pressure; the compressible one is up to 1/3 larger on the
    high-pressure side.)

Flank contact: dry flank, Greenwood-Tripp asperity contact (stated model)
    The land and groove oil are not modelled, so the flank is taken dry: the
    ring side face and the groove flank touch through their asperities,
    F_c(g) = A K E' F_5/2(g / sigma_f) with K = (16 sqrt 2 pi / 15)
    (eta beta sigma_f)^2 sqrt(sigma_f / beta) (:mod:`contact`), sigma_f the
    composite summit roughness of the flank pair; for g < 0 (mean planes
    crossed, loads above ~F_c(0), tens of kN) continued linearly with the
    slope at 0 so the force stays C^1. The contact is damped by
    c(g) = 2 zeta sqrt(k_t(g) m), k_t = dF_c/dg the contact's tangent
    stiffness: zeta = 1 makes each landing critically damped (the oil-wetted
    flank absorbs the impact; a stated choice, not a measured one), and the
    damping vanishes with the contact as the ring lifts off. The gas in the
    flank gap is given no squeeze force (eq. 17: ~2.5e-5 Pa s at 500 K, about
    1/200 of the hot oil's viscosity, and compressible).

What the flank flows see
    h = h_finish + max(g, 0): the gap the ring's position leaves plus the
    flanks' finish (piston.flank_seal_gap: flatness and roughness, the
    smallest gap the gas still finds between touching faces).

Integration
    :func:`implicit_step`, backward Euler per gas-flow sub-step
    (kernels/gasflow.py): the contact's eigenvalues reach ~1e7 1/s on
    landing, which explicit RK4 would follow only with sub-steps of ~0.3 us.

Limits
    s <= 0: the ring is held (z = w = 0) and both flanks keep h_finish.
"""
import taichi as ti

from .contact import f52_with_slope
from .contact_constants import contact_force_scale  # noqa: F401  (A K E', batch assembly)

STAGE_ITERATIONS = 60       # Newton steps of an implicit stage (free flight needs 1)
STAGE_APPROACH = 3.0        # Newton moves freely to this gap from a flank, in sigma_f ...
STAGE_CLAMP = 2.0           # ... and at most this much further per step, in sigma_f
STAGE_TOLERANCE = 1.0e-9    # Newton stops below this change of the lift, in sigma_f


@ti.func
def flank_mean_pressure(p_1: ti.f64, p_2: ti.f64) -> ti.f64:
    """Mean pressure [Pa] over a flank whose p^2 falls linearly from p_1 to p_2."""
    return 2.0 / 3.0 * (p_1 * p_1 + p_1 * p_2 + p_2 * p_2) / (p_1 + p_2)


@ti.func
def flank_contact(gap: ti.f64, sigma_f: ti.f64, force_scale: ti.f64,
                  tab: ti.template()) -> ti.math.vec2:
    """(contact force [N], tangent stiffness -dF/dgap [N/m]) of one flank at gap [m]."""
    lam = gap / sigma_f
    fs = f52_with_slope(ti.max(lam, 0.0), tab)
    force = force_scale * fs[0]
    stiffness = -force_scale * fs[1] / sigma_f
    if lam < 0.0:
        force = force_scale * (fs[0] + fs[1] * lam)
    return ti.math.vec2(force, stiffness)


@ti.func
def axial_acceleration(lift: ti.f64, velocity: ti.f64, force_down: ti.f64, clearance: ti.f64,
                       mass: ti.f64, sigma_f: ti.f64, force_scale: ti.f64, zeta: ti.f64,
                       tab: ti.template()) -> ti.f64:
    """dw/dt [m/s^2] of a ring at lift [m] and velocity [m/s] under force_down [N]."""
    acc = 0.0
    if clearance > 0.0:
        lower = flank_contact(lift, sigma_f, force_scale, tab)
        upper = flank_contact(clearance - lift, sigma_f, force_scale, tab)
        damping = 2.0 * zeta * (ti.sqrt(lower[1] * mass) + ti.sqrt(upper[1] * mass))
        acc = (lower[0] - upper[0] - damping * velocity - force_down) / mass
    return acc


@ti.func
def flank_flow_gaps(lift: ti.f64, clearance: ti.f64, finish: ti.f64) -> ti.math.vec2:
    """(upper, lower) flank gaps [m] the gas flows see."""
    upper = finish
    lower = finish
    if clearance > 0.0:
        upper = finish + ti.max(clearance - lift, 0.0)
        lower = finish + ti.max(lift, 0.0)
    return ti.math.vec2(upper, lower)


@ti.func
def _stage_solve(z_base: ti.f64, w_base: ti.f64, hg: ti.f64, force_down: ti.f64,
                 clearance: ti.f64, mass: ti.f64, sigma_f: ti.f64, force_scale: ti.f64,
                 zeta: ti.f64, tab: ti.template()) -> ti.math.vec2:
    """Solve the implicit stage z = z_base + hg w, w = w_base + hg a(z, w) for (z, w).

    Newton in z (w eliminated) with the contact stiffness and damping as the
    Jacobian. The residual grows monotonically in z; a change may cross the free
    part of the groove at once but goes at most STAGE_CLAMP sigma_f deeper than
    STAGE_APPROACH sigma_f towards a flank, so a step into the steep contact
    cannot overshoot; free flight (no stiffness) is linear: one step."""
    z = ti.min(ti.max(z_base + hg * w_base, ti.min(z_base, 0.0)), ti.max(z_base, clearance))
    for _ in range(STAGE_ITERATIONS):
        w = (z - z_base) / hg
        acc = axial_acceleration(z, w, force_down, clearance, mass, sigma_f, force_scale,
                                 zeta, tab)
        lower = flank_contact(z, sigma_f, force_scale, tab)
        upper = flank_contact(clearance - z, sigma_f, force_scale, tab)
        stiff = (lower[1] + upper[1]) / mass
        damp = 2.0 * zeta * (ti.sqrt(lower[1] * mass) + ti.sqrt(upper[1] * mass)) / mass
        residual = w - w_base - hg * acc
        slope = 1.0 / hg + hg * stiff + damp
        dz = -residual / slope
        up_room = ti.max(clearance - z - STAGE_APPROACH * sigma_f, 0.0) + STAGE_CLAMP * sigma_f
        down_room = ti.max(z - STAGE_APPROACH * sigma_f, 0.0) + STAGE_CLAMP * sigma_f
        dz = ti.min(ti.max(dz, -down_room), up_room)
        z = z + dz
        if ti.abs(dz) <= STAGE_TOLERANCE * sigma_f:
            break
    return ti.math.vec2(z, (z - z_base) / hg)


@ti.func
def implicit_step(lift: ti.f64, velocity: ti.f64, h: ti.f64, force_down: ti.f64,
                  clearance: ti.f64, mass: ti.f64, sigma_f: ti.f64, force_scale: ti.f64,
                  zeta: ti.f64, tab: ti.template()) -> ti.math.vec2:
    """(lift, velocity) after h [s] by backward Euler under force_down [N] at t + h.

    Backward Euler, because the flank contact is far stiffer than anything the gas
    flow resolves (eigenvalues up to ~1e7 1/s on landing, against sub-steps of
    1-30 us): it lands a ring without rebound at any step (a landing's energy goes
    into the contact's damping), where the second-order L-stable SDIRK extrapolated
    the impact velocity through the flank and threw the ring back at the speed it
    came. Its error in free flight is a lag of about h/2 (constant force: the lift
    after n steps is that of the exact motion at t - h/2 plus O(h^2)). A held ring
    (clearance <= 0) stays put."""
    out = ti.math.vec2(lift, 0.0)
    if clearance > 0.0:
        out = _stage_solve(lift, velocity, h, force_down, clearance, mass, sigma_f,
                           force_scale, zeta, tab)
    return out


@ti.kernel
def integrate_constant_force(force_down: ti.types.ndarray(dtype=ti.f64, ndim=1),
                             ring: ti.types.ndarray(dtype=ti.f64, ndim=2),
                             state: ti.types.ndarray(dtype=ti.f64, ndim=2),
                             dt: ti.f64, n_steps: ti.i32, tab: ti.types.ndarray(dtype=ti.f64, ndim=1),
                             trace: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """Rings under constant force_down[i] [N] by :func:`implicit_step` (tests, tools).

    ring[i, :] = (clearance [m], mass [kg], sigma_f [m], force_scale [N], zeta [1]);
    state[i, :] = (lift [m], velocity [m/s]) in and out; trace[i, n] the lift after
    step n."""
    for i in range(state.shape[0]):
        y = ti.math.vec2(state[i, 0], state[i, 1])
        f = force_down[i]
        for n in range(n_steps):
            y = implicit_step(y[0], y[1], dt, f, ring[i, 0], ring[i, 1], ring[i, 2],
                              ring[i, 3], ring[i, 4], tab)
            trace[i, n] = y[0]
        state[i, 0] = y[0]
        state[i, 1] = y[1]
