"""One crank step of the whole ring pack: gas flow, radial equilibrium of every
ring face, oil transport along the liner, oil consumption, friction [thesis ch.
4.1, 4.5-4.11].

What it models
    Per case and crank step, in this order:

    1. at the TDC where the down-stroke starts, the liner below the oil
       control ring is reset to the case's supply film (the crankcase
       splash, ch. 6.5: supplied from or drained to the sump);
    2. every ring face at the piston position of the step start, in the
       order the faces pass a liner point (down-stroke: lowest first, so each
       meets the film the face before it left): the oil its leading edge
       swept since the last step joins the pool ahead of it and limits what
       its film can take in (:func:`face_supply`); load per unit
       circumference W = F_t / r (pretension, eq. 24) + p_back h_back (gas
       behind the ring, eq. 27-28), balanced by the gas on the face, the
       mass-conserving oil film (:mod:`reynolds`, with the step's time term)
       and asperity contact (:mod:`contact`), solved for the minimum gap by
       the damped secant-Newton of :mod:`equilibrium` (its first step with
       the slope d ln W / d ln h the face's search ended with at the last
       step); viscosity from the liner
       temperature under the face (Vogel, eq. 133, tabulated on the liner
       nodes); then :func:`face_oil_balance`;
    3. evaporation from the free liner above the top ring, node by node
       (eq. 71-99, :mod:`consumption`), taken off the film;
    4. the labyrinth gas flow over the step (:mod:`gasflow`), the rings
       seating with the liner friction of step 2 in their axial force;
    5. blow-back entrainment (eq. 105, with the density ratio): the reverse
       gas flow through the top ring takes oil off the liner between the
       first two rings (the second land's film).

Oil balance at a face (thesis eq. 55-70, with signed accumulation)
    Leading edge: pool' = pool + picked - q_in dt, with q_in <= (pool +
    picked)/dt enforced by the film solve (a face cannot take more than it
    meets: it starves; what a flooded face cannot take stays in its pool).
    Film: its content changes by (q_in - q_out) dt (exactly, by
    construction of the film solve). Trailing edge: q_out dt is laid on the
    liner its edge uncovered, at most as thick as the gap it leaves
    through; the rest joins the trailing pool. At a reversal the pool that
    led trails and is left on the liner as a puddle over one face height.
    Nothing is created or deleted, so per case and cycle

        supplied = drained + thrown off + left above the top ring
                   + evaporated + blown back + change of the oil held,

    the oil held being the liner film, the pools and the films' content.
    The terms are lube_totals[c, LT_OIL_*]; the kernels keep them to
    round-off (the Python layer stores the residual).

Where oil leaves or enters the pack
    * the TDC reset below the oil ring (supplied / drained, ch. 6.5);
    * a three-piece oil ring: the expander-spacer between its rails holds
      oil that drains through the piston's drain holes, so a rail edge facing
      the space between the rails runs flooded from it (its film takes what it
      needs, supplied) and everything that collects there drains;
    * the oil control ring's upper face (the upper rail of a three-piece
      ring): what it scraped up into its top pool over the up-stroke drains
      into its groove at TDC (the land above the oil ring drains into the
      oil ring's groove, which its drain holes empty). Left on the liner as
      a puddle instead, that oil shuttles between the ring above and the
      oil ring (picked up by the one, left at the next dead centre, picked
      up by the other) and grows without bound: measured on the EA111 at
      5000 rpm WOT, the upper rail's pool grew by 0.25 nm m every cycle for
      60 cycles with no periodic state. Likewise the oil ring's lower face
      scrapes the splash film down to BDC, where its pool falls back to the
      sump;
    * the top ring: its leading-edge pool on a decelerating up-stroke is
      partly thrown off into the chamber (eq. 100-103, integrated over the
      step); what the pool still holds at TDC is left on the liner above the
      ring's TDC position, where no ring passes again and the flame reaches:
      counted as consumed there ("top land" oil, LT_OIL_TOP_LAND; an upper
      bound of what burns, since none of it can return to the rings);
    * evaporation and blow-back as above.

Conventions
    z [m] downwards from the top ring's centre at TDC; a face's local x axis
    points the same way (x = -b/2 is its top edge); the liner moves relative
    to the ring at U = -v (v the piston velocity, positive towards the
    crank). Face rows r = c * n_faces + f of the :mod:`reynolds` arrays. A
    three-piece oil ring is two faces (rails) sharing its load. Every case's
    liner grid (lube[c, LS_Z0/DZ/NZ]) is its own.
"""
import taichi as ti

from . import consumption as cs
from . import equilibrium as eq
from . import gasflow as gf
from . import oil_transport as ot
from . import reynolds as rs

# columns of face_geom[c, f, :]
FG_RING = 0          # index of the ring the face belongs to
FG_Z = 1             # axial position of the face centre below the top ring's centre [m]
FG_TENSION = 2       # pretension load per unit circumference F_t / r (share of the ring) [N/m]
FG_BACK = 3          # back height h d_b / D over which the back pressure acts [m]
FG_UP = 4            # pressure above: labyrinth volume index, -1 cylinder, -2 crankcase
FG_DOWN = 5          # pressure below: same coding
FG_BEHIND = 6        # pressure behind the ring: same coding
FG_CIRCUMFERENCE = 7  # pi D [m]: per unit circumference -> per ring
FG_RAIL = 8          # rail of a three-piece oil ring: -1 top, +1 bottom; 0 single face
FG_DRAIN_TOP = 9     # 1: the oil ring's upper face: its top pool drains into the groove at TDC
FG_DRAIN_BOTTOM = 10  # 1: the oil ring's lower face: its bottom pool drains to the sump at BDC
N_FACE_GEOM = 11

# columns of face_state[c, f, :]
FS_H = 0             # minimum gap of the last step [m]
FS_POOL_TOP = 1      # oil pool at the top edge [m^2]
FS_POOL_BOTTOM = 2   # oil pool at the bottom edge [m^2]
FS_Z_PREV = 3        # face centre position at the last step [m]
FS_SGN = 4           # direction of the liner relative to the face at the last step (+1, -1)
FS_HSUM = 5          # sum of ln(minimum gap / 1 m) over the cycle's steps
FS_HMEAN_PREV = 6    # cycle mean of ln(minimum gap / 1 m) of the previous cycle
FS_H_PREV = 7        # minimum gap of the step before the last [m] (the Newton start's trend)
FS_SLOPE = 8         # d ln W / d ln h_min the last step's search ended with (its first Newton
                     # step; 0: none, a difference quotient instead)
FS_H_PREV2 = 9       # minimum gap two steps before the last [m] (the Newton start's curvature)
N_FACE_STATE = 10

# columns of lube[c, :] (per-case settings)
LS_Z0 = 0            # position of liner node 0 [m]
LS_DZ = 1            # liner node spacing [m]
LS_NZ = 2            # liner nodes of this case [-]
LS_OIL_SUPPLY = 3    # film below the oil ring after the TDC reset [m]
LS_H_LO = 4          # Newton search interval [m]
LS_H_HI = 5
LS_NEWTON_TOL = 6    # relative force tolerance [-]
LS_NEWTON_MAXIT = 7  # Newton iteration limit
LS_DAMPING = 8       # initial damping factor [-]
LS_DU_FD = 9         # finite-difference step in ln h [-]
LS_MAX_PASSES = 10   # active-set pass limit of a film solve
LS_RHO_OIL = 11      # oil density [kg/m^3]
LS_THROW_LAYERS = 12  # layers of the throw-off balance (eq. 100-102)
LS_SWIRL = 13        # charge swirl ratio (eq. 129-130) [-]
LS_OIL_MOLAR_MASS = 14  # oil volatility: mean molar mass [kg/mol]
LS_ANTOINE_A = 15    # Antoine A [-], log10(p/bar) = A - B/(T/K + C)
LS_ANTOINE_B = 16    # Antoine B [K]
LS_ANTOINE_C = 17    # Antoine C [K]
LS_EFFECTIVE_DENSITY = 18  # effective molecular density (eq. 123) [kg/m^3]
LS_VOGEL_A = 19      # Vogel a [Pa s], eta = a exp(b/(T - c)), T in degC
LS_VOGEL_B = 20      # Vogel b [degC]
LS_VOGEL_C = 21      # Vogel c [degC]
LS_T_LAND = 22       # second-land temperature [K] (blow-back)
LS_LAND_CLEARANCE = 23  # radial clearance of the second land [m]
LS_GAS_MOLAR_MASS = 24  # molar mass of the blow-by gas [kg/mol]
N_LUBE = 25

# columns of face_trace[c, f, :, step]
TR_HMIN = 0          # minimum oil film thickness [m]
TR_WHD = 1           # hydrodynamic load [N/m]
TR_WCT = 2           # asperity load [N/m]
TR_WGAS_FACE = 3     # gas load on the face [N/m]
TR_WBACK = 4         # gas load behind the ring [N/m]
TR_FHD = 5           # viscous friction on the ring along +z [N/m]
TR_FCT = 6           # asperity friction on the ring along +z [N/m]
TR_XIN = 7           # start of the full film from the face centre [m]
TR_XOUT = 8          # end of the full film from the face centre [m]
TR_FILM = 9          # film left on the liner behind the face [m]
TR_ITER = 10         # Newton iterations
TR_PASSES = 11       # active-set passes of the film solves
TR_WTENSION = 12     # pretension load [N/m]
TR_QIN = 13          # oil flux into the film at the leading edge [m^2/s]
TR_QOUT = 14         # oil flux out of the film at the trailing edge [m^2/s]
TR_CONTENT = 15      # oil held in the film [m^2]
TR_POOL = 16         # pool ahead of the leading edge after the step [m^2]
TR_SOLVES = 17       # film solves of the equilibrium search
N_TRACE = 18

# columns of oil_trace[c, :, step] (per case)
OT_THROW = 0         # oil thrown off the top face's leading edge into the chamber [kg/s]
OT_TOP_LAND = 1      # oil the top face leaves above its TDC position [kg/s]
OT_EVAPORATION = 2   # oil evaporated from the free liner above the top ring [kg/s]
OT_BLOWBACK = 3      # oil entrained by the blow-back gas from the second land [kg/s]
OT_LAND_FILM = 4     # mean film on the liner between the first two rings [m]
OT_FREE_FILM = 5     # mean film on the free liner above the top ring [m]
N_OIL_TRACE = 6

# columns of lube_totals[c, :] (one cycle)
LT_CHANGE = 0        # max over faces of the relative change of the geometric-mean h (eq. 106)
LT_FAIL_STEP = 1     # crank step of a failed equilibrium
LT_FAIL_FACE = 2     # face of a failed equilibrium
LT_OIL_SUPPLIED = 3  # oil from the sump: TDC reset below the oil ring, the rails' reservoir [m^2]
LT_OIL_DRAINED = 4   # oil to the sump: TDC reset, what collects between the rails [m^2]
LT_OIL_THROWN = 5    # oil thrown off the top face's leading edge into the chamber [m^2]
LT_OIL_TOP_LAND = 6  # oil the top face leaves above its TDC position [m^2]
LT_OIL_EVAPORATED = 7  # oil evaporated from the free liner [m^2]
LT_OIL_BLOWBACK = 8  # oil entrained by the blow-back gas [m^2]
LT_OIL_HELD_START = 9  # oil on the liner, in the pools and films at the cycle start [m^2]
LT_OIL_HELD_END = 10   # the same at the cycle end [m^2]
LT_OIL_THROUGH = 11  # oil the ring films took in over the cycle, sum of q_in dt > 0 [m^2]
LT_FILM_RESIDUAL = 12  # largest complementarity violation of an accepted film [-]
LT_THETA_MIN = 13    # smallest film fraction of an accepted film [-]
N_LUBE_TOTALS = 14

STATUS_NEWTON = 3          # a face's radial equilibrium did not converge
STATUS_FILM = 4            # a face's film solve did not settle (active-set passes exhausted)
STATUS_FILM_NONFINITE = 5  # a face's gap, loads or fluxes are not finite
U_REVERSAL = 1.0e-3  # m/s: sliding speeds below this take the coming direction
EVAP_LANES = 8  # liner nodes evaporated as one SIMD block (8 float64: one AVX-512 register)
LN_START_FACTOR = 0.4054651081081644  # ln 1.5: the Newton start stays within a factor 1.5
                                      # of the last gap
RESERVOIR_DEPTH = 1.0e-3  # m: oil layer standing for the rails' reservoir (floods any rail)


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
def _inter_rail(rail: ti.f64, pool_col: ti.i32) -> ti.i32:
    """1 when the pool column of a rail faces the space between the rails."""
    r = 0
    if (rail < -0.5 and pool_col == FS_POOL_BOTTOM) or (rail > 0.5 and pool_col == FS_POOL_TOP):
        r = 1
    return r


@ti.func
def oil_held(c: ti.i32, face_geom: ti.template(), face_state: ti.template(),
             lube: ti.template(), liner_film: ti.template(), par: ti.template(),
             film: ti.template()) -> ti.f64:
    """Oil case c holds on its liner, in its pools and in its ring films [m^2]."""
    n_faces = face_geom.shape[1]
    total = ot.volume(c, lube[c, LS_DZ], ti.cast(lube[c, LS_NZ], ti.i32), liner_film)
    for f in range(n_faces):
        r = c * n_faces + f
        total = total + face_state[c, f, FS_POOL_TOP] + face_state[c, f, FS_POOL_BOTTOM]
        n = rs.node_count(r, par)
        ds = par[r, rs.P_B] / (n - 1)
        content = 0.0
        for j in range(n):
            w = 1.0
            if j == 0 or j == n - 1:
                w = 0.5
            content = content + w * film[r, rs.FILM_M0, j]
        total = total + content * ds
    return total


@ti.func
def _tdc_reset(c: ti.i32, s: ti.f64, face_geom: ti.template(), lube: ti.template(),
               liner_film: ti.template(), par: ti.template(), lube_totals: ti.template()):
    """Reset the liner below the oil ring's lowest edge to the supply film (ch. 6.5)."""
    n_faces = face_geom.shape[1]
    z_lowest = 0.0
    for f in range(n_faces):
        z_lowest = ti.max(z_lowest, face_geom[c, f, FG_Z] + 0.5 * par[c * n_faces + f, rs.P_B])
    moved = ot.reset_below(c, s + z_lowest, lube[c, LS_OIL_SUPPLY], lube[c, LS_Z0],
                           lube[c, LS_DZ], ti.cast(lube[c, LS_NZ], ti.i32), liner_film)
    lube_totals[c, LT_OIL_SUPPLIED] = lube_totals[c, LT_OIL_SUPPLIED] + moved[0]
    lube_totals[c, LT_OIL_DRAINED] = lube_totals[c, LT_OIL_DRAINED] + moved[1]


@ti.func
def _face_reversal(c: ti.i32, f: ti.i32, r: ti.i32, sgn: ti.f64, dt: ti.f64, step: ti.i32,
                   face_geom: ti.template(), face_state: ti.template(), lube: ti.template(),
                   liner_film: ti.template(), par: ti.template(), oil_trace: ti.template(),
                   lube_totals: ti.template()):
    """When the sliding direction reverses, the pool that led trails: left on the liner as
    a puddle over one face height behind the new trailing edge, drained when it faces the
    space between the rails, consumed above the top ring's TDC position."""
    trail_col = FS_POOL_BOTTOM
    if sgn < 0.0:
        trail_col = FS_POOL_TOP
    pool = face_state[c, f, trail_col]
    b = par[r, rs.P_B]
    if f == 0 and sgn < 0.0:
        lube_totals[c, LT_OIL_TOP_LAND] = lube_totals[c, LT_OIL_TOP_LAND] + pool
        oil_trace[c, OT_TOP_LAND, step] = lube[c, LS_RHO_OIL] * face_geom[c, f, FG_CIRCUMFERENCE] \
            * pool / dt
        pool = 0.0
    elif _inter_rail(face_geom[c, f, FG_RAIL], trail_col) == 1 or (
            sgn < 0.0 and face_geom[c, f, FG_DRAIN_TOP] > 0.5) or (
            sgn > 0.0 and face_geom[c, f, FG_DRAIN_BOTTOM] > 0.5):
        lube_totals[c, LT_OIL_DRAINED] = lube_totals[c, LT_OIL_DRAINED] + pool
        pool = 0.0
    else:
        # over one face height, at least one node
        z_te0 = face_state[c, f, FS_Z_PREV] + sgn * 0.5 * b
        z_far = z_te0 + sgn * ti.max(b, lube[c, LS_DZ])
        pool = ot.deposit(c, ti.min(z_te0, z_far), ti.max(z_te0, z_far), pool, 1.0,
                          lube[c, LS_Z0], lube[c, LS_DZ], ti.cast(lube[c, LS_NZ], ti.i32),
                          liner_film)
    face_state[c, f, trail_col] = pool
    face_state[c, f, FS_SGN] = sgn


@ti.func
def _face_supply(c: ti.i32, f: ti.i32, r: ti.i32, zc: ti.f64, sgn: ti.f64, dt: ti.f64,
                 face_geom: ti.template(), face_state: ti.template(), lube: ti.template(),
                 liner_film: ti.template(), par: ti.template()) -> ti.f64:
    """Pick up the film the leading edge swept since the last step; returns the volume
    [m^2] and sets the film's supply flux par P_SUPPLY (what the pool and the swept film
    hold per unit time, or the rails' reservoir)."""
    b = par[r, rs.P_B]
    z_le = zc - sgn * 0.5 * b
    z_le_prev = face_state[c, f, FS_Z_PREV] - sgn * 0.5 * b
    picked = ot.pick_up(c, ti.min(z_le, z_le_prev), ti.max(z_le, z_le_prev), lube[c, LS_Z0],
                        lube[c, LS_DZ], ti.cast(lube[c, LS_NZ], ti.i32), liner_film)
    pool_col = FS_POOL_TOP
    if sgn < 0.0:
        pool_col = FS_POOL_BOTTOM
    supply = (face_state[c, f, pool_col] + picked) / dt
    if _inter_rail(face_geom[c, f, FG_RAIL], pool_col) == 1:
        supply = RESERVOIR_DEPTH * (ti.abs(par[r, rs.P_U]) + b / dt)
    par[r, rs.P_SUPPLY] = supply
    return picked


@ti.func
def _throw_off(c: ti.i32, r: ti.i32, pool: ti.f64, h: ti.f64, sgn: ti.f64, phi: ti.f64,
               dphi: ti.f64, dt: ti.f64, scalars: ti.template(), face_geom: ti.template(),
               lube: ti.template(), par: ti.template(), prof: ti.template()) -> ti.f64:
    """Oil [m^2] thrown off the top face's leading-edge pool into the chamber over the
    step (eq. 100-103, :func:`consumption.throw_off_volume_step`): zero unless an
    up-stroke decelerates. The layers span the gap at the leading edge (the Couette
    profile of eq. 101 needs the liner and the ring face as its walls, ch. 6.6.3)."""
    b = par[r, rs.P_B]
    h_edge = h + rs.face_profile(r, -sgn * 0.5 * b, par, prof)
    circ = face_geom[c, 0, FG_CIRCUMFERENCE]
    m0 = gf.case_motion(c, phi, scalars)
    v_end = gf.case_motion(c, phi + dphi, scalars)[1]
    vol = cs.throw_off_volume_step(pool * circ, h_edge, m0[2], m0[1], v_end, par[r, rs.P_ETA],
                                   lube[c, LS_RHO_OIL], circ / ti.math.pi, dt,
                                   ti.cast(lube[c, LS_THROW_LAYERS], ti.i32))
    return ti.max(ti.min(pool, vol / circ), 0.0)   # a pool at round-off below zero throws nothing


@ti.func
def _face_oil_balance(c: ti.i32, f: ti.i32, r: ti.i32, zc: ti.f64, sgn: ti.f64, h: ti.f64,
                      picked: ti.f64, phi: ti.f64, dphi: ti.f64, dt: ti.f64, step: ti.i32,
                      scalars: ti.template(), face_geom: ti.template(),
                      face_state: ti.template(), lube: ti.template(), liner_film: ti.template(),
                      par: ti.template(), prof: ti.template(), film: ti.template(),
                      wk: ti.template(), fout: ti.template(), oil_trace: ti.template(),
                      lube_totals: ti.template()):
    """Pools, throw-off and the film left behind after face f's film is solved; the film
    becomes the face's content for the next step."""
    b = par[r, rs.P_B]
    pool_col = FS_POOL_TOP
    trail_col = FS_POOL_BOTTOM
    if sgn < 0.0:
        pool_col = FS_POOL_BOTTOM
        trail_col = FS_POOL_TOP
    rail = face_geom[c, f, FG_RAIL]
    q_in_dt = fout[r, rs.O_QIN] * dt
    pool = face_state[c, f, pool_col] + picked - q_in_dt
    if _inter_rail(rail, pool_col) == 1:
        # the reservoir between the rails gave what the film took beyond what it swept,
        # and takes what the film left in it
        if pool > 0.0:
            lube_totals[c, LT_OIL_DRAINED] = lube_totals[c, LT_OIL_DRAINED] + pool
        else:
            lube_totals[c, LT_OIL_SUPPLIED] = lube_totals[c, LT_OIL_SUPPLIED] - pool
        pool = 0.0
    if f == 0:
        thrown = _throw_off(c, r, pool, h, sgn, phi, dphi, dt, scalars, face_geom, lube, par,
                            prof)
        pool = pool - thrown
        lube_totals[c, LT_OIL_THROWN] = lube_totals[c, LT_OIL_THROWN] + thrown
        oil_trace[c, OT_THROW, step] = lube[c, LS_RHO_OIL] * face_geom[c, f, FG_CIRCUMFERENCE] \
            * thrown / dt
    face_state[c, f, pool_col] = pool
    lube_totals[c, LT_OIL_THROUGH] = lube_totals[c, LT_OIL_THROUGH] + ti.max(q_in_dt, 0.0)
    # trailing edge: the outflow covers the nodes the trailing edge uncovered, at most as
    # thick as the gap it leaves through
    z_te = zc + sgn * 0.5 * b
    z_te_prev = face_state[c, f, FS_Z_PREV] + sgn * 0.5 * b
    h_cap = h + rs.face_profile(r, sgn * 0.5 * b, par, prof)
    rest = ot.deposit(c, ti.min(z_te, z_te_prev), ti.max(z_te, z_te_prev),
                      fout[r, rs.O_QOUT] * dt, h_cap, lube[c, LS_Z0], lube[c, LS_DZ],
                      ti.cast(lube[c, LS_NZ], ti.i32), liner_film)
    trail = face_state[c, f, trail_col] + rest
    if _inter_rail(rail, trail_col) == 1:
        lube_totals[c, LT_OIL_DRAINED] = lube_totals[c, LT_OIL_DRAINED] + trail
        trail = 0.0
    face_state[c, f, trail_col] = trail
    rs.film_accept(r, par, film, wk)
    lube_totals[c, LT_FILM_RESIDUAL] = ti.max(lube_totals[c, LT_FILM_RESIDUAL],
                                              fout[r, rs.O_RES])
    lube_totals[c, LT_THETA_MIN] = ti.min(lube_totals[c, LT_THETA_MIN], fout[r, rs.O_THETA_MIN])


@ti.func
def _face_failure(r: ti.i32, fres: ti.template(), fout: ti.template()) -> ti.i32:
    """STATUS_* of face row r's accepted step: 0 when its gap is finite and positive, its
    loads, friction and fluxes finite, its film solved and its equilibrium converged."""
    code = 0
    total = fres[r, eq.R_HMIN] + fres[r, eq.R_WHD] + fres[r, eq.R_WCT] + fres[r, eq.R_FRIC] \
        + fout[r, rs.O_QIN] + fout[r, rs.O_QOUT] + fout[r, rs.O_CONTENT]
    if not (fres[r, eq.R_HMIN] > 0.0 and ti.abs(total) < 1.0e300):   # also catches NaN
        code = STATUS_FILM_NONFINITE
    elif fres[r, eq.R_CONV] < 0.5:
        code = STATUS_NEWTON
    elif fout[r, rs.O_RES] > 0.0:
        code = STATUS_FILM
    return code


@ti.func
def _face_record(c: ti.i32, f: ti.i32, r: ti.i32, step: ti.i32, n_steps: ti.i32, h: ti.f64,
                 w_tension: ti.f64, w_back: ti.f64, face_state: ti.template(),
                 fout: ti.template(), fres: ti.template(), face_trace: ti.template(),
                 lube_totals: ti.template()):
    """Face f's traces of the step and its cycle-convergence measure (eq. 106 on the
    cycle's geometric-mean minimum film: the 720-deg value itself can alternate between
    the two equilibria of a starved ring at a dead centre from cycle to cycle, and an
    arithmetic mean is dominated by a few steps of radial collapse)."""
    face_state[c, f, FS_HSUM] = face_state[c, f, FS_HSUM] + ti.log(h)
    if step == n_steps - 1:
        ln_mean = face_state[c, f, FS_HSUM] / n_steps
        lube_totals[c, LT_CHANGE] = ti.max(
            lube_totals[c, LT_CHANGE],
            ti.abs(ti.exp(ln_mean - face_state[c, f, FS_HMEAN_PREV]) - 1.0))
        face_state[c, f, FS_HMEAN_PREV] = ln_mean
        face_state[c, f, FS_HSUM] = 0.0
    pool_col = FS_POOL_TOP
    if face_state[c, f, FS_SGN] < 0.0:
        pool_col = FS_POOL_BOTTOM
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
    face_trace[c, f, TR_FILM, step] = fout[r, rs.O_FILM]
    face_trace[c, f, TR_ITER, step] = fres[r, eq.R_ITER]
    face_trace[c, f, TR_PASSES, step] = fres[r, eq.R_PASSES]
    face_trace[c, f, TR_SOLVES, step] = fres[r, eq.R_SOLVES]
    face_trace[c, f, TR_QIN, step] = fout[r, rs.O_QIN]
    face_trace[c, f, TR_QOUT, step] = fout[r, rs.O_QOUT]
    face_trace[c, f, TR_CONTENT, step] = fout[r, rs.O_CONTENT]
    face_trace[c, f, TR_POOL, step] = face_state[c, f, pool_col]


@ti.func
def _newton_start(c: ti.i32, f: ti.i32, face_state: ti.template()) -> ti.f64:
    """Start of face f's equilibrium search [m]: the parabola in ln h_min through the last
    three steps' gaps, one step on, its curvature term limited to the slope term, within a
    factor 1.5 of the last gap (at a reversal the trend breaks). On the smooth parts of the
    cycle the start is then within a few 1e-6 of the root in ln h, where the first film
    solve often meets the force tolerance (a third of the oil-ring steps on the EA111 map
    at 2500 rpm WOT, none with the straight-line start)."""
    u1 = ti.log(face_state[c, f, FS_H])
    u2 = ti.log(ti.max(face_state[c, f, FS_H_PREV], 1.0e-300))
    u3 = ti.log(ti.max(face_state[c, f, FS_H_PREV2], 1.0e-300))
    d1 = u1 - u2
    # the curvature term at most the slope term: where the gap chatters (the scraper in
    # mixed lubrication) a full parabola overshoots
    curve = ti.min(ti.max(d1 - (u2 - u3), -ti.abs(d1)), ti.abs(d1))
    u = ti.min(ti.max(u1 + d1 + curve, u1 - LN_START_FACTOR), u1 + LN_START_FACTOR)
    return ti.exp(u)


@ti.func
def lube_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, scalars: ti.template(),
              p_cyl_table: ti.template(), work: ti.template(), ring_gas: ti.template(),
              face_geom: ti.template(), face_state: ti.template(), lube: ti.template(),
              liner_film: ti.template(), liner_eta: ti.template(), par: ti.template(),
              prof: ti.template(), tab: ti.template(), film: ti.template(), fwk: ti.template(),
              fout: ti.template(), fres: ti.template(), face_trace: ti.template(),
              oil_trace: ti.template(), lube_totals: ti.template(),
              status: ti.template()) -> ti.i32:
    """Radial equilibrium and oil transport of every face of case c at the start of ``step``.

    Returns 1 on success, 0 when a face failed (status[c] = STATUS_NEWTON, STATUS_FILM
    or STATUS_FILM_NONFINITE; lube_totals[c, LT_FAIL_*] say where)."""
    n_faces = face_geom.shape[1]
    n_rings_gas = ring_gas.shape[1]
    dphi = 720.0 / n_steps
    phi = step * dphi
    dt = dphi * ti.math.pi / 180.0 / scalars[c, gf.CS_OMEGA]
    motion = gf.case_motion(c, phi, scalars)
    s = motion[0]
    v = motion[1]
    u_liner = -v
    if ti.abs(u_liner) < U_REVERSAL:
        # at a dead centre the sliding speed passes through zero: take the
        # direction the piston is about to move in (the film has no leading edge at U = 0)
        u_liner = -U_REVERSAL
        if gf.case_motion(c, phi + 0.5 * dphi, scalars)[1] < 0.0:
            u_liner = U_REVERSAL
    # the films see the mean sliding speed of the step, the travel since the last step
    # over dt: a film's inflow then takes what its leading edge swept in the same interval
    # and its outflow covers what its trailing edge uncovered. (With the speed at the
    # step's end a face gained or lost oil each step in proportion to the change of
    # speed, most at the dead centres: with 1 deg steps the top ring took some 4 g/h of
    # it to its TDC position at 2500 rpm WOT, 0.3 g/h with 0.5 deg, none with 0.25 deg.)
    u_step = -(s + face_geom[c, 0, FG_Z] - face_state[c, 0, FS_Z_PREV]) / dt
    if ti.abs(u_step) >= U_REVERSAL and u_step * u_liner > 0.0:
        u_liner = u_step
    p_chamber = gf.cylinder_pressure(c, phi, p_cyl_table)
    ok = 1
    for k in range(n_rings_gas):
        ring_gas[c, k, gf.RG_FRICTION_AXIAL] = 0.0
    if gf.case_motion(c, phi - dphi, scalars)[1] < 0.0 and v >= 0.0:
        _tdc_reset(c, s, face_geom, lube, liner_film, par, lube_totals)
    for ff in range(n_faces):
        f = ff
        if v > 0.0:
            f = n_faces - 1 - ff   # down-stroke: the lowest face meets the liner film first
        r = c * n_faces + f
        zc = s + face_geom[c, f, FG_Z]
        sgn = 1.0
        if u_liner < 0.0:
            sgn = -1.0     # ring moving down: leading edge at the bottom (x = +b/2)
        par[r, rs.P_U] = u_liner
        if sgn != face_state[c, f, FS_SGN]:
            _face_reversal(c, f, r, sgn, dt, step, face_geom, face_state, lube, liner_film, par,
                           oil_trace, lube_totals)
        picked = _face_supply(c, f, r, zc, sgn, dt, face_geom, face_state, lube, liner_film, par)
        par[r, rs.P_ETA] = ot.value_at(c, zc, lube[c, LS_Z0], lube[c, LS_DZ],
                                       ti.cast(lube[c, LS_NZ], ti.i32), liner_eta)
        par[r, rs.P_PLEFT] = _pressure(c, face_geom[c, f, FG_UP], p_chamber, scalars, work)
        par[r, rs.P_PRIGHT] = _pressure(c, face_geom[c, f, FG_DOWN], p_chamber, scalars, work)
        par[r, rs.P_RDT] = 1.0 / dt
        w_tension = face_geom[c, f, FG_TENSION]
        w_back = _pressure(c, face_geom[c, f, FG_BEHIND], p_chamber, scalars, work) \
            * face_geom[c, f, FG_BACK]
        h_guess = _newton_start(c, f, face_state)
        eq.equilibrium_face(r, w_tension + w_back, h_guess, par, prof, tab, film,
                            fwk, fout, fres, lube[c, LS_NEWTON_TOL],
                            ti.cast(lube[c, LS_NEWTON_MAXIT], ti.i32), lube[c, LS_DAMPING],
                            lube[c, LS_H_LO], lube[c, LS_H_HI], lube[c, LS_DU_FD],
                            ti.cast(lube[c, LS_MAX_PASSES], ti.i32), face_state[c, f, FS_SLOPE])
        h = fres[r, eq.R_HMIN]
        # the load's slope in ln h changes little from step to step: the next search's
        # first Newton step takes it instead of a second film solve
        face_state[c, f, FS_SLOPE] = fres[r, eq.R_SLOPE]
        code = _face_failure(r, fres, fout)
        if code != 0 and ok == 1:
            ok = 0
            status[c] = code
            lube_totals[c, LT_FAIL_STEP] = 1.0 * step
            lube_totals[c, LT_FAIL_FACE] = 1.0 * f
        _face_oil_balance(c, f, r, zc, sgn, h, picked, phi, dphi, dt, step, scalars, face_geom,
                          face_state, lube, liner_film, par, prof, film, fwk, fout, oil_trace,
                          lube_totals)
        face_state[c, f, FS_H_PREV2] = face_state[c, f, FS_H_PREV]
        face_state[c, f, FS_H_PREV] = face_state[c, f, FS_H]
        face_state[c, f, FS_H] = h
        face_state[c, f, FS_Z_PREV] = zc
        # friction on the ring feeds its axial seating in the gas step
        k = ti.cast(face_geom[c, f, FG_RING], ti.i32)
        if k < n_rings_gas:
            ring_gas[c, k, gf.RG_FRICTION_AXIAL] = ring_gas[c, k, gf.RG_FRICTION_AXIAL] + \
                fres[r, eq.R_FRIC] * face_geom[c, f, FG_CIRCUMFERENCE]
        _face_record(c, f, r, step, n_steps, h, w_tension, w_back, face_state, fout, fres,
                     face_trace, lube_totals)
    return ok


@ti.func
def _evaporate_lanes(c: ti.i32, j_begin: ti.i32, j_end: ti.i32, scale: ti.f64, alpha: ti.f64,
                     t_gas: ti.f64, dz: ti.f64, antoine_a: ti.f64, antoine_b: ti.f64,
                     antoine_c: ti.f64, liner_film: ti.template(), liner_temp: ti.template(),
                     interface: ti.template()) -> ti.math.vec2:
    """The kinetic model's evaporation over liner nodes j_begin.. of case c in groups of
    EVAP_LANES neighbours, loaded, evaporated and stored as one block so that the compiler
    runs a group in SIMD lanes (a node without film loses nothing). Returns Vector(oil
    taken [m^2], first node not done: the rest of the range, less than a group)."""
    n_groups = (j_end - j_begin) // EVAP_LANES
    taken = 0.0
    for g in range(n_groups):
        j0 = j_begin + g * EVAP_LANES
        h = ti.Vector([0.0] * EVAP_LANES)
        t_liner = ti.Vector([0.0] * EVAP_LANES)
        for lane in ti.static(range(EVAP_LANES)):
            h[lane] = liner_film[c, j0 + lane]
            t_liner[lane] = liner_temp[c, j0 + lane]
        dh = ti.Vector([0.0] * EVAP_LANES)
        for lane in ti.static(range(EVAP_LANES)):
            dh[lane] = ti.min(cs.kinetic_evaporated_thickness(
                scale, alpha, t_gas, t_liner[lane], h[lane], antoine_a, antoine_b, antoine_c,
                interface), ti.max(h[lane], 0.0))
        for lane in ti.static(range(EVAP_LANES)):
            liner_film[c, j0 + lane] = h[lane] - dh[lane]
            taken = taken + dh[lane] * dz
    return ti.math.vec2(taken, 1.0 * (j_begin + n_groups * EVAP_LANES))


@ti.func
def evaporation_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, scalars: ti.template(),
                     p_cyl_table: ti.template(), t_gas_table: ti.template(),
                     face_geom: ti.template(), lube: ti.template(), liner_film: ti.template(),
                     liner_temp: ti.template(), par: ti.template(), oil_trace: ti.template(),
                     lube_totals: ti.template(), interface: ti.template(),
                     diffusion: ti.template()):
    """Evaporation over the step from the free liner above the top ring (its top edge's
    TDC position to its current top edge), node by node at the node's temperature and
    film (eq. 77-78 summed over nodes), taken off the film (a node cannot give more than
    it holds). Nothing without a charge temperature (a trace with no T_gas_K column)."""
    dphi = 720.0 / n_steps
    phi = step * dphi
    omega = scalars[c, gf.CS_OMEGA]
    dt = dphi * ti.math.pi / 180.0 / omega
    m = gf.case_motion(c, phi, scalars)
    z0 = lube[c, LS_Z0]
    dz = lube[c, LS_DZ]
    nz = ti.cast(lube[c, LS_NZ], ti.i32)
    z_a = face_geom[c, 0, FG_Z] - 0.5 * par[c * face_geom.shape[1], rs.P_B]
    rng = ot.node_range(z0, dz, nz, z_a, z_a + m[0])
    oil_trace[c, OT_FREE_FILM, step] = ot.mean_film(c, z_a, z_a + m[0], z0, dz, nz, liner_film)
    t_gas = gf.cylinder_pressure(c, phi, t_gas_table)
    taken = 0.0
    if t_gas > 0.0 and rng[1] > rng[0]:
        p_gas = gf.cylinder_pressure(c, phi, p_cyl_table)
        rpm = omega * 30.0 / ti.math.pi
        bore = face_geom[c, 0, FG_CIRCUMFERENCE] / ti.math.pi
        gas = cs.evaporation_gas_side(p_gas, t_gas, m[1], rpm, bore, lube[c, LS_SWIRL],
                                      lube[c, LS_OIL_MOLAR_MASS], diffusion)
        per_flux = dt / lube[c, LS_RHO_OIL]
        # the oil's settings read once: the loop writes the film, so they would be
        # reloaded at every node
        swirl = lube[c, LS_SWIRL]
        molar_mass = lube[c, LS_OIL_MOLAR_MASS]
        antoine_a = lube[c, LS_ANTOINE_A]
        antoine_b = lube[c, LS_ANTOINE_B]
        antoine_c = lube[c, LS_ANTOINE_C]
        effective_density = lube[c, LS_EFFECTIVE_DENSITY]
        scale = cs.kinetic_evaporation_scale(gas, molar_mass, dt, lube[c, LS_RHO_OIL])
        j_rest = rng[0]
        if ti.static(diffusion == cs.DIFFUSION_KINETIC):
            lanes = _evaporate_lanes(c, rng[0], rng[1], scale, gas[0], t_gas, dz, antoine_a,
                                     antoine_b, antoine_c, liner_film, liner_temp, interface)
            taken = lanes[0]
            j_rest = ti.cast(lanes[1], ti.i32)
        for j in range(j_rest, rng[1]):
            h = liner_film[c, j]
            if h > 0.0:
                dh = 0.0
                if ti.static(diffusion == cs.DIFFUSION_KINETIC):
                    # the per-node work of the default model, in its cheap form
                    dh = cs.kinetic_evaporated_thickness(
                        scale, gas[0], t_gas, liner_temp[c, j], h, antoine_a, antoine_b,
                        antoine_c, interface)
                else:
                    dh = per_flux * cs.evaporation_node_flux(
                        gas, p_gas, t_gas, liner_temp[c, j], h, m[1], rpm, bore, swirl,
                        molar_mass, antoine_a, antoine_b, antoine_c, effective_density,
                        interface, diffusion)
                dh = ti.min(dh, h)
                liner_film[c, j] = h - dh
                taken = taken + dh * dz
    lube_totals[c, LT_OIL_EVAPORATED] = lube_totals[c, LT_OIL_EVAPORATED] + taken
    oil_trace[c, OT_EVAPORATION, step] = lube[c, LS_RHO_OIL] * face_geom[c, 0, FG_CIRCUMFERENCE] \
        * taken / dt


@ti.func
def blowback_step(c: ti.i32, step: ti.i32, n_steps: ti.i32, scalars: ti.template(),
                  face_geom: ti.template(), lube: ti.template(), liner_film: ti.template(),
                  par: ti.template(), p_trace: ti.template(), mdot_blowback: ti.template(),
                  oil_trace: ti.template(), lube_totals: ti.template()):
    """Blow-back entrainment over the step (eq. 105 with the density ratio,
    :func:`consumption.blowback_oil_mass_flow`): the reverse gas flow through the top
    ring carries oil off the liner between the first two faces (the second land's film,
    taken there in proportion to the nodes' film), gas and oil at the second land's
    temperature and the land's gas pressure. The gas layer is the land clearance less
    the film on liner and piston (thesis ch. 6.6.2), at least half the clearance."""
    n_faces = face_geom.shape[1]
    dphi = 720.0 / n_steps
    dt = dphi * ti.math.pi / 180.0 / scalars[c, gf.CS_OMEGA]
    taken = 0.0
    h_land = 0.0
    if n_faces >= 2:
        s = gf.case_motion(c, step * dphi, scalars)[0]
        z0 = lube[c, LS_Z0]
        dz = lube[c, LS_DZ]
        nz = ti.cast(lube[c, LS_NZ], ti.i32)
        z_a = s + face_geom[c, 0, FG_Z] + 0.5 * par[c * n_faces, rs.P_B]
        z_b = s + face_geom[c, 1, FG_Z] - 0.5 * par[c * n_faces + 1, rs.P_B]
        h_land = ot.mean_film(c, z_a, z_b, z0, dz, nz, liner_film)
        mdot = mdot_blowback[c, step]
        if mdot > 0.0 and h_land > 0.0:
            t_land = lube[c, LS_T_LAND]
            code = ti.cast(face_geom[c, 0, FG_DOWN], ti.i32)
            p_land = scalars[c, gf.CS_P_CRANKCASE]
            if code >= 0:
                p_land = p_trace[c, code, step]
            clearance = lube[c, LS_LAND_CLEARANCE]
            h_gas = ti.max(clearance - 2.0 * h_land, 0.5 * clearance)
            eta_oil = lube[c, LS_VOGEL_A] * ti.exp(lube[c, LS_VOGEL_B]
                                                   / (t_land - 273.15 - lube[c, LS_VOGEL_C]))
            rho_gas = cs.ideal_gas_density(p_land, t_land, lube[c, LS_GAS_MOLAR_MASS])
            m_oil = cs.blowback_oil_mass_flow(mdot, cs.air_viscosity(t_land), eta_oil, h_land,
                                              h_gas, rho_gas, lube[c, LS_RHO_OIL])
            vol = m_oil * dt / (lube[c, LS_RHO_OIL] * face_geom[c, 0, FG_CIRCUMFERENCE])
            taken = ot.take_uniform(c, z_a, z_b, vol, z0, dz, nz, liner_film)
    lube_totals[c, LT_OIL_BLOWBACK] = lube_totals[c, LT_OIL_BLOWBACK] + taken
    oil_trace[c, OT_BLOWBACK, step] = lube[c, LS_RHO_OIL] * face_geom[c, 0, FG_CIRCUMFERENCE] \
        * taken / dt
    oil_trace[c, OT_LAND_FILM, step] = h_land


@ti.func
def _cycle_begin(c: ti.i32, face_geom: ti.template(), face_state: ti.template(),
                 lube: ti.template(), liner_film: ti.template(), par: ti.template(),
                 film: ti.template(), oil_trace: ti.template(), lube_totals: ti.template()):
    for kcol in range(lube_totals.shape[1]):
        lube_totals[c, kcol] = 0.0
    lube_totals[c, LT_THETA_MIN] = 1.0
    for kcol in range(oil_trace.shape[1]):
        for step in range(oil_trace.shape[2]):
            oil_trace[c, kcol, step] = 0.0
    lube_totals[c, LT_OIL_HELD_START] = oil_held(c, face_geom, face_state, lube, liner_film,
                                                 par, film)


@ti.func
def advance_ring_pack_cycle(c: ti.i32, n_steps: ti.i32, max_substeps: ti.i32,
                            stability_factor: ti.f64, ring_gas: ti.template(),
                            volumes: ti.template(), scalars: ti.template(),
                            p_cyl_table: ti.template(), t_gas_table: ti.template(),
                            p_state: ti.template(), work: ti.template(), p_trace: ti.template(),
                            mdot_blowby: ti.template(), mdot_blowback: ti.template(),
                            flank_trace: ti.template(), cycle_totals: ti.template(),
                            status: ti.template(), face_geom: ti.template(),
                            face_state: ti.template(), lube: ti.template(),
                            liner_film: ti.template(), liner_eta: ti.template(),
                            liner_temp: ti.template(), par: ti.template(), prof: ti.template(),
                            tab: ti.template(), film: ti.template(), fwk: ti.template(),
                            fout: ti.template(), fres: ti.template(), face_trace: ti.template(),
                            oil_trace: ti.template(), lube_totals: ti.template(),
                            interface: ti.template(), diffusion: ti.template()):
    """Advance case c over one cycle: per crank step the ring faces, evaporation, the gas
    flow and blow-back."""
    gf.gas_cycle_begin(c, ring_gas, p_state, work, cycle_totals)
    _cycle_begin(c, face_geom, face_state, lube, liner_film, par, film, oil_trace, lube_totals)
    for step in range(n_steps):
        ok = lube_step(c, step, n_steps, scalars, p_cyl_table, work, ring_gas, face_geom,
                       face_state, lube, liner_film, liner_eta, par, prof, tab, film, fwk, fout,
                       fres, face_trace, oil_trace, lube_totals, status)
        evaporation_step(c, step, n_steps, scalars, p_cyl_table, t_gas_table, face_geom, lube,
                         liner_film, liner_temp, par, oil_trace, lube_totals, interface,
                         diffusion)
        if ok == 1:
            ok = gf.gas_step(c, step, n_steps, max_substeps, stability_factor, ring_gas, volumes,
                             scalars, p_cyl_table, work, p_trace, mdot_blowby, mdot_blowback,
                             flank_trace, cycle_totals, status, tab)
        if ok == 1:
            blowback_step(c, step, n_steps, scalars, face_geom, lube, liner_film, par, p_trace,
                          mdot_blowback, oil_trace, lube_totals)
        if ok == 0:
            break
    lube_totals[c, LT_OIL_HELD_END] = oil_held(c, face_geom, face_state, lube, liner_film, par,
                                               film)
    gf.gas_cycle_end(c, p_state, work, cycle_totals)


@ti.kernel
def run_ring_pack_cycle(active: ti.types.ndarray(dtype=ti.i32, ndim=1),
                        n_steps: ti.i32, max_substeps: ti.i32, stability_factor: ti.f64,
                        ring_gas: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        volumes: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        p_cyl_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        t_gas_table: ti.types.ndarray(dtype=ti.f64, ndim=2),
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
                        liner_temp: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        tab: ti.types.ndarray(dtype=ti.f64, ndim=1),
                        film: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        fwk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        fout: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        fres: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        face_trace: ti.types.ndarray(dtype=ti.f64, ndim=4),
                        oil_trace: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        lube_totals: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        n_lanes: ti.i32, lane_block: ti.i32, interface: ti.template(),
                        diffusion: ti.template()):
    """One cycle of the coupled ring pack for every case with active[c] != 0.

    Cases are dealt round-robin to n_lanes workers of lane_block loop
    iterations each (gasflow.run_gas_cycle explains why). interface and
    diffusion: the evaporation model's compile-time switches
    (consumption.INTERFACE_*, DIFFUSION_*)."""
    for it in range(n_lanes * lane_block):
        if it % lane_block == 0:
            c = it // lane_block
            while c < active.shape[0]:
                if active[c] != 0:
                    advance_ring_pack_cycle(
                        c, n_steps, max_substeps, stability_factor, ring_gas, volumes, scalars,
                        p_cyl_table, t_gas_table, p_state, work, p_trace, mdot_blowby,
                        mdot_blowback, flank_trace, cycle_totals, status, face_geom, face_state,
                        lube, liner_film, liner_eta, liner_temp, par, prof, tab, film, fwk, fout,
                        fres, face_trace, oil_trace, lube_totals, interface, diffusion)
                c = c + n_lanes
