"""One crank step of the whole ring pack: gas flow, radial equilibrium of every
ring face, oil transport along the liner, friction [thesis ch. 4.1, 4.5-4.10].

What it models
    Per case and crank step, in this order:

    1. every ring face at the piston position of the step start: load per
       unit circumference W = F_t / r (pretension, eq. 24) + p_back h_back
       (gas behind the ring, eq. 27-28) balanced by the oil film (average
       Reynolds, :mod:`reynolds`), asperity contact (:mod:`contact`) and the
       gas on the unwetted face (eq. 25-26), solved for the minimum gap by
       the damped Newton of :mod:`equilibrium` with the squeeze velocity
       (h - h_previous)/dt (quasi-static, eq. 20-22); viscosity from the liner
       temperature under the face (Vogel, eq. 133, tabulated on the liner
       nodes); the film met ahead of the face and the film left behind from
       :mod:`oil_transport`; on a decelerating upstroke the top ring's
       leading-edge pool is partly thrown off into the chamber
       (:func:`consumption.throw_off_volume_step`, eq. 100-103) and leaves the
       pool (trace TR_THROW, total LT_OIL_THROWN);
    2. the labyrinth gas flow over the step (:mod:`gasflow`), the rings
       seating with the liner friction of step 1 in their axial force.

    Faces are visited in the order they pass a liner point (down-stroke:
    lowest first), so each meets the film the face before it left.

Oil supply
    * below the oil ring: at every TDC the liner below the lowest face is
      refilled to the case's supply film (``liner.oil_supply``, ch. 6.5), so
      the bottom rail meets it on the down-stroke;
    * between the rails of a three-piece oil ring: the expander-spacer holds
      the oil the rails scrape until it drains through the piston's drain
      holes, so the rail edge facing the inter-rail space runs in oil (the
      top rail's bottom edge on the down-stroke, the bottom rail's top edge
      on the up-stroke). The nodes that edge sweeps are raised to the supply
      film before it picks them up, and what its film takes beyond that
      comes from the reservoir too (not a pool deficit). Without it each of
      these passages would meet the sub-micron film the other rail just left
      (a rail running in boundary lubrication all cycle).
    Both count in lube_totals[c, LT_OIL_SUPPLIED]; the oil ring's pools drain
    (LT_OIL_DRAINED), so the reservoir's content is not tracked as a volume.

Oil balance at a face (eq. 59-63), explicit over the crank step
    The leading-edge pool gains the oil the edge swept since the last step and
    loses the film's inflow q_in dt; the film's outflow q_out dt is laid on the
    liner the trailing edge uncovered (what does not fit joins the trailing
    pool). A film may draw more in a step than its pool and the oil met hold
    (a starved face, a film widening with the squeeze): the pool then stops at
    zero and the shortfall is withheld from the outflow, so the starved film
    leaves less behind instead of creating oil. What the outflow cannot cover
    is counted in LT_OIL_DEFICIT (reported as ``loc_oil_deficit``, g/h).

Conventions
    z [m] downwards from the top ring's centre at TDC; a face's local x axis
    points the same way (x = -b/2 is its top edge); the liner moves relative
    to the ring at U = -v (v the piston velocity, positive towards the
    crank). Face rows r = c * n_faces + f of the :mod:`reynolds` arrays. A
    three-piece oil ring is two faces (rails) sharing its load.
"""
import taichi as ti

from . import consumption as cs
from . import equilibrium as eq
from . import gasflow as gf
from . import oil_transport as ot
from . import reynolds as rs
from .kinematics import piston_motion

# columns of face_geom[c, f, :]
FG_RING = 0          # index of the ring the face belongs to
FG_Z = 1             # axial position of the face centre below the top ring's centre [m]
FG_TENSION = 2       # pretension load per unit circumference F_t / r (share of the ring) [N/m]
FG_BACK = 3          # back height h d_b / D over which the back pressure acts [m]
FG_UP = 4            # pressure above: labyrinth volume index, -1 cylinder, -2 crankcase
FG_DOWN = 5          # pressure below: same coding
FG_BEHIND = 6        # pressure behind the ring: same coding
FG_DRAIN = 7         # 1: oil control ring (its pools drain to the sump)
FG_CIRCUMFERENCE = 8  # pi D [m]: per unit circumference -> per ring
FG_RAIL = 9          # rail of a three-piece oil ring: -1 top, +1 bottom; 0 single face
N_FACE_GEOM = 10

# columns of face_state[c, f, :]
FS_H = 0             # minimum gap of the last step [m]
FS_POOL_TOP = 1      # oil pool at the top edge [m^2]
FS_POOL_BOTTOM = 2   # oil pool at the bottom edge [m^2]
FS_Z_PREV = 3        # face centre position at the last step [m]
FS_SGN = 4           # direction of the liner relative to the face at the last step (+1, -1)
FS_HSUM = 5          # sum of ln(minimum gap / 1 m) over the cycle's steps
FS_HMEAN_PREV = 6    # cycle mean of ln(minimum gap / 1 m) of the previous cycle
N_FACE_STATE = 7

# columns of lube[c, :] (per-case settings)
LS_Z0 = 0            # position of liner node 0 [m]
LS_DZ = 1            # liner node spacing [m]
LS_OIL_SUPPLY = 2    # film below the oil ring after the TDC refill [m]
LS_H_LO = 3          # Newton search interval [m]
LS_H_HI = 4
LS_NEWTON_TOL = 5    # relative force tolerance [-]
LS_NEWTON_MAXIT = 6  # Newton iteration limit
LS_DAMPING = 7       # initial damping factor [-]
LS_DU_FD = 8         # finite-difference step in ln h [-]
LS_RE_TOL = 9        # Reynolds residual tolerance [-]
LS_RE_MAXSW = 10     # Reynolds sweep limit
LS_OMEGA = 11        # SOR relaxation [-]
LS_CHECK = 12        # sweeps between residual checks
LS_RHO_OIL = 13      # oil density [kg/m^3] (throw-off)
LS_THROW_LAYERS = 14  # layers of the throw-off balance (eq. 100-102)
N_LUBE = 15

# columns of face_trace[c, f, :, step]
TR_HMIN = 0          # minimum oil film thickness [m]
TR_WHD = 1           # hydrodynamic load [N/m]
TR_WCT = 2           # asperity load [N/m]
TR_WGAS_FACE = 3     # gas load on the unwetted face [N/m]
TR_WBACK = 4         # gas load behind the ring [N/m]
TR_FHD = 5           # viscous friction on the ring along +z [N/m]
TR_FCT = 6           # asperity friction on the ring along +z [N/m]
TR_XIN = 7           # wetted inlet from the face centre [m]
TR_XOUT = 8          # film separation from the face centre [m]
TR_FILM = 9          # film left on the liner behind the face [m]
TR_ITER = 10         # Newton iterations
TR_SWEEPS = 11       # Reynolds sweeps
TR_WTENSION = 12     # pretension load [N/m]
TR_FREE_FILM = 13    # top face only: mean film on the liner it uncovered above it since TDC [m]
TR_THROW = 14        # top face only: oil thrown off its leading edge into the chamber [kg/s]
TR_TOP_LAND = 15     # top face only: its TDC pool left above its TDC position [m^2 per step]
N_TRACE = 16

# columns of lube_totals[c, :]
LT_CHANGE = 0        # max over faces of the relative change of the geometric-mean h (eq. 106)
LT_FAIL_STEP = 1     # crank step of a failed equilibrium
LT_FAIL_FACE = 2     # face of a failed equilibrium
LT_OIL_SUPPLIED = 3  # oil added by the supplies (TDC refill, inter-rail reservoir) [m^2]
LT_OIL_DRAINED = 4   # oil drained by the oil ring [m^2]
LT_OIL_SQUEEZE = 5   # sum of (q_out - q_in) dt: oil released by the films' squeeze [m^2]
LT_OIL_DEFICIT = 6   # oil a film took beyond what its inlet had and its outflow could give back [m^2]
LT_OIL_THROWN = 7    # oil thrown off the top face's leading edge into the chamber [m^2]
LT_OIL_TOP_LAND = 8  # oil the top face leaves above its TDC position (its TDC pool) [m^2]
N_LUBE_TOTALS = 9

STATUS_NEWTON = 3
U_REVERSAL = 1.0e-3  # m/s: sliding speeds below this take the coming direction


@ti.func
def _pressure(c: ti.i32, code: ti.f64, p_chamber: ti.f64, scalars: ti.template(),
              work: ti.template()) -> ti.f64:
    p = scalars[c, gf.CS_P_CRANKCASE]
    if code > -0.5:
        p = work[c, ti.cast(code, ti.i32), 0]
    elif code > -1.5:
        p = p_chamber
    return p


@ti.func
def lube_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, scalars: ti.template(),
              p_cyl_table: ti.template(), work: ti.template(), ring_gas: ti.template(),
              face_geom: ti.template(), face_state: ti.template(), lube: ti.template(),
              liner_film: ti.template(), liner_eta: ti.template(), par: ti.template(),
              prof: ti.template(), tab: ti.template(), fp: ti.template(), fwk: ti.template(),
              fout: ti.template(), fres: ti.template(), face_trace: ti.template(),
              lube_totals: ti.template(), status: ti.template()) -> ti.i32:
    """Radial equilibrium and oil transport of every face of case c at the start of ``step``.

    Returns 1 on success, 0 when a face's Newton iteration failed (status[c]
    = STATUS_NEWTON; lube_totals[c, LT_FAIL_*] say where)."""
    n_faces = face_geom.shape[1]
    n_rings_gas = ring_gas.shape[1]
    omega = scalars[c, gf.CS_OMEGA]
    dphi = 720.0 / n_steps
    phi = step * dphi
    dt = dphi * ti.math.pi / 180.0 / omega
    motion = piston_motion(phi * ti.math.pi / 180.0, scalars[c, gf.CS_CRANK_RADIUS],
                           scalars[c, gf.CS_CONROD], scalars[c, gf.CS_PIN_OFFSET], omega)
    s = motion[0]
    v = motion[1]
    u_liner = -v
    if ti.abs(u_liner) < U_REVERSAL:
        # at a dead centre the sliding speed passes through zero: take the
        # direction the piston is about to move in (the film problem has no
        # leading edge at U = 0)
        v_next = piston_motion((phi + 0.5 * dphi) * ti.math.pi / 180.0,
                               scalars[c, gf.CS_CRANK_RADIUS], scalars[c, gf.CS_CONROD],
                               scalars[c, gf.CS_PIN_OFFSET], omega)[1]
        u_liner = -U_REVERSAL
        if v_next < 0.0:
            u_liner = U_REVERSAL
    p_chamber = gf.cylinder_pressure(c, phi, p_cyl_table)
    z0 = lube[c, LS_Z0]
    dz = lube[c, LS_DZ]
    ok = 1
    for k in range(n_rings_gas):
        ring_gas[c, k, gf.RG_FRICTION_AXIAL] = 0.0
    # TDC refill of the oil supply below the oil ring, once per TDC (down-stroke starts)
    v_prev = piston_motion((phi - dphi) * ti.math.pi / 180.0, scalars[c, gf.CS_CRANK_RADIUS],
                           scalars[c, gf.CS_CONROD], scalars[c, gf.CS_PIN_OFFSET], omega)[1]
    if v_prev < 0.0 and v >= 0.0:
        z_lowest = 0.0
        for f in range(n_faces):
            z_lowest = ti.max(z_lowest, face_geom[c, f, FG_Z] + 0.5 * par[c * n_faces + f, rs.P_B])
        lube_totals[c, LT_OIL_SUPPLIED] = lube_totals[c, LT_OIL_SUPPLIED] + ot.refill_below(
            c, s + z_lowest, lube[c, LS_OIL_SUPPLY], z0, dz, liner_film)
    for ff in range(n_faces):
        f = ff
        if v > 0.0:
            f = n_faces - 1 - ff   # down-stroke: the lowest face meets the liner film first
        r = c * n_faces + f
        b = par[r, rs.P_B]
        zc = s + face_geom[c, f, FG_Z]
        zc_prev = face_state[c, f, FS_Z_PREV]
        sgn = 1.0
        if u_liner < 0.0:
            sgn = -1.0     # ring moving down: leading edge at the bottom (x = +b/2)
        p_up = _pressure(c, face_geom[c, f, FG_UP], p_chamber, scalars, work)
        p_dn = _pressure(c, face_geom[c, f, FG_DOWN], p_chamber, scalars, work)
        p_back = _pressure(c, face_geom[c, f, FG_BEHIND], p_chamber, scalars, work)
        # film met ahead: the nodes the leading edge swept since the last step
        z_le = zc - sgn * 0.5 * b
        z_le_prev = zc_prev - sgn * 0.5 * b
        swept = ti.abs(z_le - z_le_prev)
        # a rail whose leading edge faces the space between the rails (top rail
        # on the down-stroke, bottom rail on the up-stroke) meets the liner
        # wetted by the oil the expander-spacer holds: the swept nodes are
        # raised to the supply film first
        reservoir = face_geom[c, f, FG_RAIL] * sgn > 0.5
        added = 0.0
        if reservoir:
            added = ot.refill(c, ti.min(z_le, z_le_prev), ti.max(z_le, z_le_prev),
                              lube[c, LS_OIL_SUPPLY], z0, dz, liner_film)
            lube_totals[c, LT_OIL_SUPPLIED] = lube_totals[c, LT_OIL_SUPPLIED] + added
        picked = ot.pick_up(c, ti.min(z_le, z_le_prev), ti.max(z_le, z_le_prev), z0, dz,
                            liner_film)
        h_oil = ot.film_at(c, z_le, z0, dz, liner_film)
        if swept > 0.25 * dz:
            h_oil = (picked - added) / swept
        if reservoir:
            h_oil = ti.max(h_oil, lube[c, LS_OIL_SUPPLY])
        pool_col = FS_POOL_TOP
        trail_col = FS_POOL_BOTTOM
        if sgn < 0.0:
            pool_col = FS_POOL_BOTTOM
            trail_col = FS_POOL_TOP
        top_land = 0.0
        if sgn != face_state[c, f, FS_SGN]:
            # reversal: the pool that led now trails and stays on the liner as a
            # puddle over one face height behind the trailing edge
            z_te0 = zc_prev + sgn * 0.5 * b
            if f == 0 and sgn < 0.0:
                # the top ring's pool left above its TDC position: no ring sweeps
                # there again (the piston's top land runs clear of the liner)
                top_land = face_state[c, f, trail_col]
                lube_totals[c, LT_OIL_TOP_LAND] = lube_totals[c, LT_OIL_TOP_LAND] + top_land
            rest0 = ot.deposit(c, ti.min(z_te0, z_te0 + sgn * b), ti.max(z_te0, z_te0 + sgn * b),
                               face_state[c, f, trail_col], 1.0, z0, dz, liner_film)
            face_state[c, f, trail_col] = rest0
            face_state[c, f, FS_SGN] = sgn
        par[r, rs.P_U] = u_liner
        par[r, rs.P_ETA] = ot.film_at(c, zc, z0, dz, liner_eta)
        par[r, rs.P_PLEFT] = p_up
        par[r, rs.P_PRIGHT] = p_dn
        par[r, rs.P_PCAV] = ti.min(p_up, p_dn)
        par[r, rs.P_HOIL] = h_oil
        par[r, rs.P_POOL] = face_state[c, f, pool_col]
        par[r, rs.P_HPREV] = face_state[c, f, FS_H]
        par[r, rs.P_DT] = dt
        par[r, rs.P_GASFACE] = 1.0
        w_tension = face_geom[c, f, FG_TENSION]
        w_back = p_back * face_geom[c, f, FG_BACK]
        eq.equilibrium_face(r, w_tension + w_back, face_state[c, f, FS_H], par, prof, tab, fp,
                            fwk, fout, fres, lube[c, LS_NEWTON_TOL],
                            ti.cast(lube[c, LS_NEWTON_MAXIT], ti.i32), lube[c, LS_DAMPING],
                            lube[c, LS_H_LO], lube[c, LS_H_HI], lube[c, LS_DU_FD],
                            lube[c, LS_RE_TOL], ti.cast(lube[c, LS_RE_MAXSW], ti.i32),
                            lube[c, LS_OMEGA], ti.cast(lube[c, LS_CHECK], ti.i32))
        h = fres[r, eq.R_HMIN]
        if fres[r, eq.R_CONV] < 0.5 and ok == 1:
            ok = 0
            status[c] = STATUS_NEWTON
            lube_totals[c, LT_FAIL_STEP] = 1.0 * step
            lube_totals[c, LT_FAIL_FACE] = 1.0 * f
        # leading edge: what was met minus what entered the film accumulates (eq. 59-60)
        q_in = fout[r, rs.O_QIN]
        q_out = fout[r, rs.O_QOUT]
        pool = face_state[c, f, pool_col] + picked - q_in * dt
        q_out_dt = q_out * dt
        if pool < 0.0:
            if reservoir:
                # what the swept film lacked the reservoir behind the edge gives
                lube_totals[c, LT_OIL_SUPPLIED] = lube_totals[c, LT_OIL_SUPPLIED] - pool
            else:
                # the film drew more than its pool and the oil met held: it cannot
                # leave that behind, so the outflow goes without it (what the outflow
                # cannot cover stays a deficit)
                withheld = ti.min(-pool, ti.max(q_out_dt, 0.0))
                q_out_dt = q_out_dt - withheld
                lube_totals[c, LT_OIL_DEFICIT] = lube_totals[c, LT_OIL_DEFICIT] - pool - withheld
            pool = 0.0
        throw = 0.0
        free_film = 0.0
        if f == 0:
            # throw-off of the top ring's leading-edge pool into the chamber on a
            # decelerating upstroke (eq. 100-103), integrated over the step (the
            # sliding speed falls to zero within the last step before TDC); the oil
            # leaves the pool, so a pool is not thrown again next cycle. The layers
            # span the gap at the leading edge: the Couette profile of eq. 101 needs
            # the liner and the ring face as its two no-slip walls, so only the oil
            # under the converging edge is exposed (thesis ch. 6.6.3); oil piled up
            # beyond the edge stays in the pool
            h_edge = h + rs.face_profile(r, -sgn * 0.5 * b, par, prof)
            circ = face_geom[c, f, FG_CIRCUMFERENCE]
            rho = lube[c, LS_RHO_OIL]
            v_end = piston_motion((phi + dphi) * ti.math.pi / 180.0,
                                  scalars[c, gf.CS_CRANK_RADIUS], scalars[c, gf.CS_CONROD],
                                  scalars[c, gf.CS_PIN_OFFSET], omega)[1]
            thrown = ti.min(pool, cs.throw_off_volume_step(
                pool * circ, h_edge, motion[2], v, v_end,
                par[r, rs.P_ETA], rho, circ / ti.math.pi, dt,
                ti.cast(lube[c, LS_THROW_LAYERS], ti.i32)) / circ)
            throw = rho * circ * thrown / dt
            pool = pool - thrown
            lube_totals[c, LT_OIL_THROWN] = lube_totals[c, LT_OIL_THROWN] + thrown
        face_state[c, f, pool_col] = pool
        lube_totals[c, LT_OIL_SQUEEZE] = lube_totals[c, LT_OIL_SQUEEZE] + (q_out - q_in) * dt
        # trailing edge: the outflow covers the nodes the trailing edge uncovered
        z_te = zc + sgn * 0.5 * b
        z_te_prev = zc_prev + sgn * 0.5 * b
        h_cap = h + rs.face_profile(r, fout[r, rs.O_XOUT], par, prof)
        rest = ot.deposit(c, ti.min(z_te, z_te_prev), ti.max(z_te, z_te_prev), q_out_dt, h_cap,
                          z0, dz, liner_film)
        face_state[c, f, trail_col] = face_state[c, f, trail_col] + rest
        if f == 0:
            # the free liner surface above the top ring (evaporation, eq. 77-78)
            free_film = ot.mean_film(c, face_geom[c, f, FG_Z] - 0.5 * b, zc - 0.5 * b, z0, dz,
                                     liner_film)
        face_trace[c, f, TR_THROW, step] = throw
        face_trace[c, f, TR_TOP_LAND, step] = top_land
        face_trace[c, f, TR_FREE_FILM, step] = free_film
        if face_geom[c, f, FG_DRAIN] > 0.5:
            lube_totals[c, LT_OIL_DRAINED] = lube_totals[c, LT_OIL_DRAINED] + \
                face_state[c, f, FS_POOL_TOP] + face_state[c, f, FS_POOL_BOTTOM]
            face_state[c, f, FS_POOL_TOP] = 0.0
            face_state[c, f, FS_POOL_BOTTOM] = 0.0
        face_state[c, f, FS_H] = h
        face_state[c, f, FS_Z_PREV] = zc
        # friction on the ring feeds its axial seating in the gas step
        k = ti.cast(face_geom[c, f, FG_RING], ti.i32)
        if k < n_rings_gas:
            ring_gas[c, k, gf.RG_FRICTION_AXIAL] = ring_gas[c, k, gf.RG_FRICTION_AXIAL] + \
                fres[r, eq.R_FRIC] * face_geom[c, f, FG_CIRCUMFERENCE]
        # cycle convergence (eq. 106 on the cycle's geometric-mean minimum film
        # of every face: the 720-deg value itself can alternate between the two
        # equilibria of a starved ring at a dead centre from cycle to cycle, and
        # an arithmetic mean is dominated by a few steps of radial collapse)
        face_state[c, f, FS_HSUM] = face_state[c, f, FS_HSUM] + ti.log(h)
        if step == n_steps - 1:
            ln_mean = face_state[c, f, FS_HSUM] / n_steps
            lube_totals[c, LT_CHANGE] = ti.max(
                lube_totals[c, LT_CHANGE],
                ti.abs(ti.exp(ln_mean - face_state[c, f, FS_HMEAN_PREV]) - 1.0))
            face_state[c, f, FS_HMEAN_PREV] = ln_mean
            face_state[c, f, FS_HSUM] = 0.0
        face_trace[c, f, TR_HMIN, step] = h
        face_trace[c, f, TR_WHD, step] = fres[r, eq.R_WHD]
        face_trace[c, f, TR_WCT, step] = fres[r, eq.R_WCT]
        face_trace[c, f, TR_WGAS_FACE, step] = fres[r, eq.R_WGAS]
        face_trace[c, f, TR_WBACK, step] = w_back
        face_trace[c, f, TR_WTENSION, step] = w_tension
        face_trace[c, f, TR_FHD, step] = fres[r, eq.R_FHD]
        face_trace[c, f, TR_FCT, step] = fres[r, eq.R_FCT]
        face_trace[c, f, TR_XIN, step] = fout[r, rs.O_XIN]
        face_trace[c, f, TR_XOUT, step] = fout[r, rs.O_XOUT]
        face_trace[c, f, TR_FILM, step] = ti.max(ti.min(fout[r, rs.O_FILM], h_cap), 0.0)
        face_trace[c, f, TR_ITER, step] = fres[r, eq.R_ITER]
        face_trace[c, f, TR_SWEEPS, step] = fres[r, eq.R_SWEEPS]
    return ok


@ti.func
def advance_ring_pack_cycle(c: ti.i32, n_steps: ti.i32, max_substeps: ti.i32,
                            stability_factor: ti.f64, ring_gas: ti.template(),
                            volumes: ti.template(), scalars: ti.template(),
                            p_cyl_table: ti.template(), p_state: ti.template(),
                            work: ti.template(), p_trace: ti.template(),
                            mdot_blowby: ti.template(), mdot_blowback: ti.template(),
                            flank_trace: ti.template(), cycle_totals: ti.template(),
                            status: ti.template(), face_geom: ti.template(),
                            face_state: ti.template(), lube: ti.template(),
                            liner_film: ti.template(), liner_eta: ti.template(),
                            par: ti.template(), prof: ti.template(), tab: ti.template(),
                            fp: ti.template(), fwk: ti.template(), fout: ti.template(),
                            fres: ti.template(), face_trace: ti.template(),
                            lube_totals: ti.template()):
    """Advance case c over one cycle: per crank step the ring faces, then the gas flow."""
    gf.gas_cycle_begin(c, p_state, work, cycle_totals)
    for kcol in range(lube_totals.shape[1]):
        lube_totals[c, kcol] = 0.0
    for step in range(n_steps):
        ok = lube_step(c, step, n_steps, scalars, p_cyl_table, work, ring_gas, face_geom,
                       face_state, lube, liner_film, liner_eta, par, prof, tab, fp, fwk, fout,
                       fres, face_trace, lube_totals, status)
        if ok == 1:
            ok = gf.gas_step(c, step, n_steps, max_substeps, stability_factor, ring_gas, volumes,
                             scalars, p_cyl_table, work, p_trace, mdot_blowby, mdot_blowback,
                             flank_trace, cycle_totals, status)
        if ok == 0:
            break
    gf.gas_cycle_end(c, p_state, work, cycle_totals)


@ti.kernel
def run_ring_pack_cycle(active: ti.types.ndarray(dtype=ti.i32, ndim=1),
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
                        face_geom: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        face_state: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        lube: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        liner_film: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        liner_eta: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        tab: ti.types.ndarray(dtype=ti.f64, ndim=1),
                        fp: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        fwk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        fout: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        fres: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        face_trace: ti.types.ndarray(dtype=ti.f64, ndim=4),
                        lube_totals: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        n_lanes: ti.i32, lane_block: ti.i32):
    """One cycle of the coupled ring pack for every case with active[c] != 0.

    Cases are dealt round-robin to n_lanes workers of lane_block loop
    iterations each (gasflow.run_gas_cycle explains why)."""
    for it in range(n_lanes * lane_block):
        if it % lane_block == 0:
            c = it // lane_block
            while c < active.shape[0]:
                if active[c] != 0:
                    advance_ring_pack_cycle(
                        c, n_steps, max_substeps, stability_factor, ring_gas, volumes, scalars,
                        p_cyl_table, p_state, work, p_trace, mdot_blowby, mdot_blowback,
                        flank_trace, cycle_totals, status, face_geom, face_state, lube,
                        liner_film, liner_eta, par, prof, tab, fp, fwk, fout, fres, face_trace,
                        lube_totals)
                c = c + n_lanes
