"""1D average Reynolds equation on one piston-ring face, with cavitation.

Models the hydrodynamic film between a ring running face and the liner per
unit circumference (infinitely long slider, thesis ch. 4.9.1-4.9.2 and 4.10),
in the Patir-Cheng average form (thesis eq. 40, with the time term as in
formulas.md: no factor 12):

    d/dx( phi_x h^3/(12 eta) dp/dx ) = (U/2) d(hT)/dx + (U/2) sigma d(phi_s)/dx + d(hT)/dt

with the ring at rest and the liner (surface 1) sliding at U [m/s] along +x
(U < 0: along -x), h(x) = h_min + y(x) the nominal gap [m], y the face
profile (offset parabola eq. 23, y = C/(b/2 + o)^2 (x - o)^2 with x from the
ring centre, or a tabulated profile), d(hT)/dt = (dhT/dh) dh_min/dt the
squeeze term of a rigid ring. Smooth surfaces: phi_x = 1, phi_s = 0, hT = h
(the classic d/dx(h^3 dp/dx) = 6 eta U dh/dx + 12 eta dh/dt).

Numerics (thesis eq. 51-54 / Appendix A, written as a finite volume):
uniform nodes along the flow from the wetted inlet to the trailing edge,
conductance and Couette flux evaluated at the cell faces (second order),
the complementarity problem p >= p_cav (Christopherson) whose solution
gives the Reynolds exit condition p = dp/dx = 0 at film rupture. It is
solved first by a primal-dual active-set method (a node is cavitated when
its Gauss-Seidel value lies below p_cav; the others solve the tridiagonal
balance exactly by the Thomas algorithm; the matrix is an M-matrix, so the
sets settle in a few passes), then polished by projected SOR where a
residual is left. The stop is a residual stop on the complementarity
function min(p - p_cav, p - p_GS), relative to the largest |p - p_cav|,
checked every ``check_every`` sweeps; an active-set pass counts as a sweep.
On the EA111 ring pack the active set takes the mean sweeps per solve from
~650 (PSOR alone) to ~15 and makes the coupled cycle 6.9x faster
(scripts/bench_ring_pack.py, before and after this change on one machine),
with the same fmep at the periodic points.
The pressure array is the warm start and is overwritten by the solution; a
warm start that already meets the stop costs no sweep.

Wetted region (thesis 4.10): the inlet is where the gap equals the oil film
h_oil carried on the liner ahead of the ring (the film fills the gap where
h <= h_oil; fully flooded when h_oil exceeds the gap at the leading edge),
found by bisection between the leading edge and the profile minimum. Oil
accumulated ahead of the face (par P_POOL, set by the full-cycle solver from
the leading-edge balance eq. 59-60) fills the converging wedge ahead of that
point and moves the inlet towards the leading edge (eq. 61). The outlet is the film separation point from the
cavitation (Reynolds) condition, refined between nodes with the local
p - p_cav ~ (x_out - x)^2 shape. Load, friction and outflow are integrated
over [x_in, x_out] (eq. 41, 43-44); the gas-pressure force on the unwetted
parts of the face belongs to the gas-force module (eq. 25-29). With the
cavity at the trailing-side gas pressure (ventilated cavity) pass
p_cav = p_trailing.

Friction: the shear stress on the ring (force on the ring along +x per unit
area) is tau = eta U/h (phi_f + phi_fs) - phi_fp (h/2) dp/dx (eq. 43 with
the stationary-surface sign choice; smooth: eta U/h - (h/2) dp/dx, the exact
Couette-Poiseuille wall stress), phi_fs the two-surface combination with the
liner as surface 1. It is integrated by :func:`film_shear` from the solved
film, apart from the pressure solve: the shear stress factors cost about as
much as the rest of a solve, and a Newton search needs them only at its
converged gap (the coupled cycle runs ~1.35x faster for it, same results).

Array conventions (all float64, leading axis = case/row ``c``; a full-cycle
solver uses one row per (case, ring)):

- ``par[c, P_*]`` case parameters, columns below (SI);
- ``prof[c, k]`` tabulated profile heights y [m] on k = 0..m-1 uniformly
  spaced over x in [-b/2, b/2] (only read when par[c, P_PROFILE] = 1; pass a
  (B, 2) dummy otherwise);
- ``p[c, i]`` pressure nodes [Pa], i = 0..n-1 from inlet to trailing edge
  along the flow; n = p.shape[1];
- ``wk[c, N_WK, n]`` work array (face conductance, Couette flux, node squeeze
  term; Thomas coefficients and the cavitated-node flags of the active-set
  solve);
- ``out[c, O_*]`` results, columns below.
"""
import taichi as ti

from . import flow_factors as ff

# ---- case parameter columns of par[c, :] -------------------------------------
P_B = 0          # ring (face) height b [m]
P_CROWN = 1      # crown height C of the offset parabola [m]
P_OFFSET = 2     # offset o of the parabola vertex from the ring centre [m]
P_PROFILE = 3    # 0: offset parabola (eq. 23); 1: tabulated profile prof[c, :]
P_U = 4          # sliding speed of the liner relative to the ring, along +x [m/s]
P_DHDT = 5       # squeeze velocity dh_min/dt (> 0: ring moves away) [m/s]
P_ETA = 6        # dynamic viscosity [Pa s]
P_PLEFT = 7      # pressure at the x = -b/2 edge [Pa]
P_PRIGHT = 8     # pressure at the x = +b/2 edge [Pa]
P_PCAV = 9       # cavitation pressure [Pa]
P_HOIL = 10      # oil film on the liner ahead of the leading edge [m] (large: flooded)
P_ROUGH = 11     # 1: Patir-Cheng flow and shear factors; 0: smooth surfaces
P_SIG1 = 12      # rms roughness of the liner (moving surface 1) [m]
P_SIG2 = 13      # rms roughness of the ring (surface 2) [m]
P_GAM1 = 14      # Peklenik number of the liner [-]
P_GAM2 = 15      # Peklenik number of the ring [-]
P_SIGS = 16      # Greenwood-Tripp composite summit height std sigma_s [m]
P_DENS = 17      # asperity (summit) density eta_s [m^-2] (0: no contact)
P_BETA = 18      # asperity summit radius beta [m]
P_EPRIME = 19    # composite elastic modulus E' [Pa]
P_MUCT = 20      # asperity friction coefficient [-]
# full-cycle columns (zero: the steady single-face problem)
P_POOL = 21      # oil accumulated at the leading edge, per unit circumference [m^2] (eq. 60-61)
P_HPREV = 22     # minimum gap of the previous crank step [m] (squeeze term)
P_DT = 23        # time since the previous crank step [s]; > 0: dh/dt = (h - h_prev)/dt
P_GASFACE = 24   # 1: the equilibrium adds the gas pressure on the unwetted face (eq. 25-26)
N_PAR = 25

# ---- result columns of out[c, :] ----------------------------------------------
O_WHD = 0        # hydrodynamic load per unit circumference, int p dx over [x_in, x_out] [N/m]
O_FHD = 1        # viscous friction force on the ring along +x per unit circumference [N/m]
O_QIN = 2        # oil flux entering the film at the inlet, along the flow [m^2/s]
O_QOUT = 3       # oil flux leaving the film at the outlet, along the flow [m^2/s]
O_FILM = 4       # oil film left on the liner behind the ring, q_out/|U| [m]
O_XIN = 5        # wetted inlet position from the ring centre [m]
O_XOUT = 6       # film separation (outlet) position from the ring centre [m]
O_RES = 7        # final relative complementarity residual [-]
O_SWEEPS = 8     # PSOR sweeps done in the last solve [-]
O_PMAX = 9       # peak film pressure [Pa]
O_RUPTURE_NODE = 10  # first cavitated node k (n - 1: no rupture; -1: empty film) [-]
O_RUPTURE_CELL = 11  # length of the partial cell [s_(k-1), x_out] at rupture [m]
N_OUT = 12

N_WK = 6         # rows of the work array wk[c, N_WK, n]
ACTIVE_SET_PASSES = 50   # limit of the active-set passes before PSOR takes over

_TINY_P = 1.0e-30  # pressure scale floor [Pa]: a fully cavitated film has residual 0


@ti.func
def face_profile(c, x, par: ti.template(), prof: ti.template()):
    """Profile height y(x) [m] of row c's face at axial position x [m] from the ring centre."""
    b = par[c, P_B]
    y = 0.0
    if par[c, P_PROFILE] < 0.5:
        o = par[c, P_OFFSET]
        d = 0.5 * b + o
        y = par[c, P_CROWN] / (d * d) * (x - o) * (x - o)
    else:
        m = prof.shape[1]
        u = ti.min(ti.max((x + 0.5 * b) / b * (m - 1), 0.0), m - 1.0)
        i = ti.min(ti.cast(ti.floor(u), ti.i32), m - 2)
        t = u - i
        y = prof[c, i] * (1.0 - t) + prof[c, i + 1] * t
    return y


@ti.func
def profile_min_x(c, par: ti.template(), prof: ti.template()):
    """Axial position x [m] of the profile minimum (where h = h_min), inside the face."""
    b = par[c, P_B]
    xm = 0.0
    if par[c, P_PROFILE] < 0.5:
        xm = ti.min(ti.max(par[c, P_OFFSET], -0.5 * b), 0.5 * b)
    else:
        m = prof.shape[1]
        best = prof[c, 0]
        ib = 0
        for k in range(1, m):
            if prof[c, k] < best:
                best = prof[c, k]
                ib = k
        xm = -0.5 * b + b * ib / (m - 1.0)
    return xm


@ti.func
def _flow_sign(c, par: ti.template()):
    """+1 when the liner moves along +x (leading edge at x = -b/2), else -1. U = 0 counts as +1."""
    sgn = 1.0
    if par[c, P_U] < 0.0:
        sgn = -1.0
    return sgn


@ti.func
def wetted_inlet(c, hmin, par: ti.template(), prof: ti.template()):
    """Wetted inlet position x_in [m] (from the ring centre) for minimum gap hmin [m].

    Flooded (gap at the leading edge <= h_oil): the leading edge. Starved:
    the point between the leading edge and the profile minimum where
    h(x) = h_oil (bisection, full double precision). No oil reaching the
    minimum gap (h_oil <= hmin): the position of the minimum (empty film).
    """
    b = par[c, P_B]
    h_oil = par[c, P_HOIL]
    sgn = _flow_sign(c, par)
    s_le = -0.5 * b
    s_min = sgn * profile_min_x(c, par, prof)
    s_in = s_le
    if hmin + face_profile(c, sgn * s_le, par, prof) > h_oil:
        if h_oil <= hmin + face_profile(c, sgn * s_min, par, prof):
            s_in = s_min
        else:
            lo = s_le   # gap > h_oil here
            hi = s_min  # gap < h_oil here
            for _ in range(64):
                mid = 0.5 * (lo + hi)
                if hmin + face_profile(c, sgn * mid, par, prof) > h_oil:
                    lo = mid
                else:
                    hi = mid
            s_in = 0.5 * (lo + hi)
        pool = par[c, P_POOL]
        if pool > 0.0:
            # oil accumulated at the leading edge fills the converging wedge
            # ahead of the geometric inlet (thesis eq. 60-61): the inlet moves
            # to where the wedge volume above the liner film equals the pool
            if _wedge_volume(c, hmin, s_le, s_in, h_oil, sgn, par, prof) <= pool:
                s_in = s_le
            else:
                lo = s_le
                hi = s_in
                for _ in range(48):
                    mid = 0.5 * (lo + hi)
                    if _wedge_volume(c, hmin, mid, s_in, h_oil, sgn, par, prof) > pool:
                        lo = mid
                    else:
                        hi = mid
                s_in = 0.5 * (lo + hi)
    return sgn * s_in


@ti.func
def _wedge_volume(c, hmin, s_a, s_b, h_oil, sgn, par: ti.template(), prof: ti.template()):
    """Volume per unit circumference [m^2] between face and liner film over [s_a, s_b]
    (flow coordinates): int (h(s) - h_oil)^+ ds, 32-interval Simpson rule."""
    m = 32
    ds = (s_b - s_a) / m
    v = 0.0
    for i in range(m + 1):
        wt = 2.0
        if i == 0 or i == m:
            wt = 1.0
        elif i % 2 == 1:
            wt = 4.0
        gap = hmin + face_profile(c, sgn * (s_a + i * ds), par, prof) - h_oil
        v = v + wt * ti.max(gap, 0.0)
    return v * ds / 3.0


@ti.func
def _node_gs(c, i, ds, p: ti.template(), wk: ti.template()):
    """Gauss-Seidel value of node i from the finite-volume balance F(i+1/2) - F(i-1/2) + ds*sq = 0."""
    gm = wk[c, 0, i - 1]
    gp = wk[c, 0, i]
    return (gp * p[c, i + 1] + gm * p[c, i - 1] - ds * (wk[c, 1, i] - wk[c, 1, i - 1])
            - ds * ds * wk[c, 2, i]) / (gp + gm)


@ti.func
def _residual(c, n, ds, pc, p: ti.template(), wk: ti.template()):
    """max_i |min(p_i - p_cav, p_i - p_GS,i)| / max_i |p_i - p_cav| (complementarity residual) [-]."""
    rmax = 0.0
    pscale = _TINY_P
    for i in range(n):
        pscale = ti.max(pscale, ti.abs(p[c, i] - pc))
    for i in range(1, n - 1):
        e = ti.min(p[c, i] - pc, p[c, i] - _node_gs(c, i, ds, p, wk))
        rmax = ti.max(rmax, ti.abs(e))
    return rmax / pscale


@ti.func
def _flux(c, i, ds, p: ti.template(), wk: ti.template()):
    """Oil flux through cell face i+1/2 along the flow [m^2/s]."""
    return -wk[c, 0, i] * (p[c, i + 1] - p[c, i]) / ds + wk[c, 1, i]


@ti.func
def _couette_flux(c, hmin, x, ks1, ks2, par: ti.template(), prof: ti.template()):
    """Couette (shear-driven) flux (|U|/2)(hT + sigma phi_s) at axial position x [m^2/s].

    ks1, ks2: shear flow coefficient vectors of the two surfaces.
    """
    h = hmin + face_profile(c, x, par, prof)
    cou = h
    if par[c, P_ROUGH] > 0.5:
        s1 = par[c, P_SIG1]
        s2 = par[c, P_SIG2]
        sig = ti.sqrt(s1 * s1 + s2 * s2)
        cou = ff.mean_gap(h, sig) + sig * ff.phi_s_pair(h / sig, s1, s2, ks1, ks2)
    return 0.5 * ti.abs(par[c, P_U]) * cou


@ti.func
def _gamma_x(s1, s2, g1, g2):
    """Effective Peklenik number of the pair for phi_x and phi_fp [-].

    Patir-Cheng's pressure factors are for two surfaces of one gamma; for
    different surfaces we take the roughness-variance weighted geometric
    mean exp((s1^2 ln g1 + s2^2 ln g2)/(s1^2 + s2^2)) (our choice).
    """
    return ti.exp((s1 * s1 * ti.log(g1) + s2 * s2 * ti.log(g2)) / (s1 * s1 + s2 * s2))


@ti.func
def _roughness(c, par: ti.template()):
    """Vector(sigma1, sigma2, gamma1, gamma2) of row c: rms roughness [m] and Peklenik
    number [-] of liner and ring; ones for a smooth row (which may leave them zero)."""
    s1 = 1.0
    s2 = 1.0
    g1 = 1.0
    g2 = 1.0
    if par[c, P_ROUGH] > 0.5:
        s1 = par[c, P_SIG1]
        s2 = par[c, P_SIG2]
        g1 = par[c, P_GAM1]
        g2 = par[c, P_GAM2]
    return ti.Vector([s1, s2, g1, g2])


@ti.func
def reynolds_face(c, hmin, x_in, par: ti.template(), prof: ti.template(), p: ti.template(),
                  wk: ti.template(), out: ti.template(), tol, max_sweeps, omega, check_every):
    """Solve the film of row c for minimum gap hmin [m] with the wetted inlet at x_in [m].

    Writes p[c, :] (nodes from x_in to the trailing edge along the flow),
    wk[c, :, :] and out[c, O_*]. tol: relative residual stop [-];
    max_sweeps: sweep limit; omega: SOR relaxation (1 = Gauss-Seidel,
    ~2/(1 + sin(pi/(n-1))) near optimal); check_every: sweeps between residual
    checks. Returns the number of sweeps.
    """
    n = p.shape[1]
    b = par[c, P_B]
    U = par[c, P_U]
    sgn = _flow_sign(c, par)
    au = ti.abs(U)
    eta = par[c, P_ETA]
    dhdt = par[c, P_DHDT]
    pc = par[c, P_PCAV]
    p_lead = par[c, P_PLEFT]
    p_trail = par[c, P_PRIGHT]
    if sgn < 0.0:
        p_lead = par[c, P_PRIGHT]
        p_trail = par[c, P_PLEFT]
    rough = par[c, P_ROUGH] > 0.5
    rg = _roughness(c, par)
    s1 = rg[0]
    s2 = rg[1]
    g1 = rg[2]
    g2 = rg[3]
    sig = ti.sqrt(s1 * s1 + s2 * s2)
    # gamma-dependent flow factor coefficients once per solve (not per node)
    gx = _gamma_x(s1, s2, g1, g2)
    kx = ff.pressure_flow_coefs(gx)
    ks1 = ff.shear_flow_coefs(g1)
    ks2 = ff.shear_flow_coefs(g2)
    # s: coordinate along the flow, x = sgn * s; the film spans [s_in, b/2]
    s_in = sgn * x_in
    s_te = 0.5 * b
    ds = (s_te - s_in) / (n - 1)

    # coefficients once per solve: face conductance and Couette flux (rows 0,
    # 1), node squeeze term (row 2); the shear stress factors only the
    # friction needs (film_shear)
    for i in range(n - 1):
        h = hmin + face_profile(c, sgn * (s_in + (i + 0.5) * ds), par, prof)
        phx = 1.0
        if rough:
            phx = ff.phi_x_c(h / sig, kx)
        wk[c, 0, i] = phx * h * h * h / (12.0 * eta)
        wk[c, 1, i] = _couette_flux(c, hmin, sgn * (s_in + (i + 0.5) * ds), ks1, ks2, par, prof)
    for i in range(n):
        h = hmin + face_profile(c, sgn * (s_in + i * ds), par, prof)
        dT = 1.0
        if rough:
            dT = ff.mean_gap_dh(h, sig)
        wk[c, 2, i] = dT * dhdt

    p[c, 0] = p_lead
    p[c, n - 1] = p_trail
    for i in range(1, n - 1):
        p[c, i] = ti.max(p[c, i], pc)

    # primal-dual active set (Hintermueller, Ito, Kunisch 2002) on the discrete
    # complementarity problem p >= p_cav, w >= 0, (p - p_cav) w = 0: a node is
    # cavitated when its Gauss-Seidel value lies below p_cav, the others solve
    # the tridiagonal balance exactly (Thomas). The matrix is an M-matrix, so
    # the sets settle in a few passes (the cavitated zone is one interval);
    # each pass counts as one sweep. PSOR below polishes what is left, or takes
    # over when the passes run out.
    sweeps = 0
    passes = 0
    if _residual(c, n, ds, pc, p, wk) > tol:
        passes = ACTIVE_SET_PASSES     # a converged warm start needs none
    for i in range(n):
        wk[c, 5, i] = 0.0
    for i in range(1, n - 1):
        if _node_gs(c, i, ds, p, wk) < pc:
            wk[c, 5, i] = 1.0
    for _ in range(passes):
        # Thomas forward sweep: rows -gm p[i-1] + (gm + gp) p[i] - gp p[i+1] = -rhs,
        # cavitated rows p[i] = p_cav; coefficients c' in wk row 3, d' in row 4
        for i in range(1, n - 1):
            a = 0.0
            bb = 1.0
            cc = 0.0
            d = pc
            if wk[c, 5, i] < 0.5:
                gm = wk[c, 0, i - 1]
                gp = wk[c, 0, i]
                a = -gm
                bb = gm + gp
                cc = -gp
                d = -(ds * (wk[c, 1, i] - wk[c, 1, i - 1]) + ds * ds * wk[c, 2, i])
            if i == 1:
                d = d - a * p[c, 0]
                a = 0.0
            if i == n - 2:
                d = d - cc * p[c, n - 1]
                cc = 0.0
            cp_prev = 0.0
            dp_prev = 0.0
            if i > 1:
                cp_prev = wk[c, 3, i - 1]
                dp_prev = wk[c, 4, i - 1]
            den = bb - a * cp_prev
            wk[c, 3, i] = cc / den
            wk[c, 4, i] = (d - a * dp_prev) / den
        for j in range(n - 2):
            i = n - 2 - j
            nxt = 0.0
            if i < n - 2:
                nxt = p[c, i + 1]
            p[c, i] = wk[c, 4, i] - wk[c, 3, i] * nxt
        sweeps = sweeps + 1
        changed = 0
        for i in range(1, n - 1):
            flag = 0.0
            if wk[c, 5, i] > 0.5:
                if _node_gs(c, i, ds, p, wk) < pc:
                    flag = 1.0
            elif p[c, i] < pc:
                flag = 1.0
            if flag != wk[c, 5, i]:
                changed = 1
            wk[c, 5, i] = flag
        if changed == 0:
            break
    for i in range(1, n - 1):
        p[c, i] = ti.max(p[c, i], pc)

    # projected SOR with a residual stop
    res = _residual(c, n, ds, pc, p, wk)
    while res > tol and sweeps < max_sweeps:
        for _ in range(check_every):
            for i in range(1, n - 1):
                pold = p[c, i]
                p[c, i] = ti.max(pold + omega * (_node_gs(c, i, ds, p, wk) - pold), pc)
        sweeps = sweeps + check_every
        res = _residual(c, n, ds, pc, p, wk)

    # film separation: first cavitated node k after the inlet (none: trailing edge)
    k = n - 1
    found = 0
    for i in range(1, n - 1):
        if found == 0 and p[c, i] <= pc:
            k = i
            found = 1
    d = 0.0  # length of the partial cell [s_(k-1), s_out] when the film ruptures
    if found == 1:
        d = 0.5 * ds
        if k >= 2:
            a1 = p[c, k - 1] - pc
            a2 = p[c, k - 2] - pc
            if a1 > 0.0 and a2 > a1:
                # p - p_cav ~ a (s_out - s)^2 through nodes k-2, k-1. The discrete
                # free boundary may lie past node k (projected there, but within
                # a cell of the rupture), hence the bound 2 ds.
                r = ti.sqrt(a2 / a1)
                d = ti.min(ds / (r - 1.0), 2.0 * ds)
        else:
            d = 0.0
        if k >= 2 and au > 0.0:
            # Sharper: at the rupture dp/dx = 0, so the through-flux equals the
            # Couette flux there, (U/2)(hT + sigma phi_s) = q_out; the discrete
            # outflow is accurate to O(ds^2) while the node pattern only
            # locates the free boundary to O(ds). Bisection on [s_(k-1), s_(k-1) + 2 ds];
            # one call site of the flux (iterations 0 and 1 test the bracket) to
            # keep the inlined code small.
            q_t = _flux(c, k - 1, ds, p, wk)
            lo = s_in + (k - 1) * ds
            hi = ti.min(lo + 2.0 * ds, s_te)
            ok = 1
            for it in range(62):
                sx = 0.5 * (lo + hi)
                if it == 0:
                    sx = lo
                elif it == 1:
                    sx = hi
                below = _couette_flux(c, hmin, sgn * sx, ks1, ks2, par, prof) < q_t
                if it == 0:
                    if not below:
                        ok = 0
                elif it == 1:
                    if below:
                        ok = 0
                elif ok == 1:
                    if below:
                        lo = sx
                    else:
                        hi = sx
            if ok == 1:
                d = 0.5 * (lo + hi) - (s_in + (k - 1) * ds)

    # load over [s_in, s_out]: trapezoid on full cells plus the partial cell
    w = 0.0
    pmax = p[c, 0]
    for i in range(k):
        if i < k - 1 or found == 0:
            if i < n - 1:
                w = w + 0.5 * (p[c, i] + p[c, i + 1]) * ds
        pmax = ti.max(pmax, p[c, i])
    if found == 1 and k >= 2:
        a1 = p[c, k - 1] - pc
        w = w + pc * d + a1 * d / 3.0  # exact for the quadratic approach to p_cav
    s_out = ti.min(s_in + (k - 1) * ds + d, s_te)
    if found == 0:
        s_out = s_te

    # fluxes at the film ends: the face fluxes carried to the inlet and to the
    # rupture point with the squeeze term (dq/ds = -dhT/dt), so that
    # q_out - q_in = -int dhT/dt ds over the wetted film
    q_in = _flux(c, 0, ds, p, wk) + 0.5 * ds * wk[c, 2, 0]
    q_out = _flux(c, k - 1, ds, p, wk) - (s_out - (s_in + (k - 0.5) * ds)) * wk[c, 2, k - 1]
    film = 0.0
    if au > 0.0:
        film = q_out / au
    out[c, O_WHD] = w
    out[c, O_FHD] = 0.0    # film_shear
    out[c, O_QIN] = q_in
    out[c, O_QOUT] = q_out
    out[c, O_FILM] = film
    out[c, O_XIN] = sgn * s_in
    out[c, O_XOUT] = sgn * s_out
    out[c, O_RES] = res
    out[c, O_SWEEPS] = 1.0 * sweeps
    out[c, O_PMAX] = pmax
    out[c, O_RUPTURE_NODE] = 1.0 * k
    out[c, O_RUPTURE_CELL] = d
    return sweeps


@ti.func
def film_shear(c, hmin, par: ti.template(), prof: ti.template(), p: ti.template(),
               out: ti.template()):
    """Viscous friction (eq. 43-44) of the film last solved for row c at minimum gap hmin [m].

    Reads p[c, :] and the film ends out[c, O_XIN], O_RUPTURE_*; writes and
    returns out[c, O_FHD] [N/m]. Midpoint rule on the full cells, the partial
    cell at rupture with the shear factors of the last full cell (they vary
    slowly). Kept out of :func:`reynolds_face` because the shear stress
    factors cost about as much as the rest of a solve and a Newton search
    needs them only at its converged gap.
    """
    n = p.shape[1]
    k = ti.cast(out[c, O_RUPTURE_NODE], ti.i32)
    f = 0.0
    sgn = _flow_sign(c, par)
    if k >= 0:   # -1: empty film
        found = k < n - 1
        d = out[c, O_RUPTURE_CELL]
        au = ti.abs(par[c, P_U])
        eta = par[c, P_ETA]
        pc = par[c, P_PCAV]
        rough = par[c, P_ROUGH] > 0.5
        rg = _roughness(c, par)
        s1 = rg[0]
        s2 = rg[1]
        g1 = rg[2]
        g2 = rg[3]
        sig = ti.sqrt(s1 * s1 + s2 * s2)
        kf1 = ff.shear_stress_coefs(g1)
        kf2 = ff.shear_stress_coefs(g2)
        kfx = ff.shear_stress_coefs(_gamma_x(s1, s2, g1, g2))
        s_in = sgn * out[c, O_XIN]
        ds = (0.5 * par[c, P_B] - s_in) / (n - 1)
        fc = 1.0
        fp = 1.0
        for i in range(k):
            if i < k - 1 or not found:
                if i < n - 1:
                    hf = hmin + face_profile(c, sgn * (s_in + (i + 0.5) * ds), par, prof)
                    if rough:
                        H = hf / sig
                        fc = ff.phi_f(H) + ff.phi_fs_pair(H, s1, s2, kf1, kf2)
                        fp = ff.phi_fp_c(H, kfx)
                    f = f + (eta * au / hf * fc) * ds - fp * 0.5 * hf * (p[c, i + 1] - p[c, i])
        if found and k >= 2:
            a1 = p[c, k - 1] - pc
            hk = hmin + face_profile(c, sgn * (s_in + (k - 1) * ds + 0.5 * d), par, prof)
            f = f + (eta * au / hk * fc) * d + fp * 0.5 * hk * a1
    out[c, O_FHD] = sgn * f
    return out[c, O_FHD]


@ti.func
def film_forces(c, hmin, par: ti.template(), prof: ti.template(), p: ti.template(),
                wk: ti.template(), out: ti.template(), tol, max_sweeps, omega, check_every,
                shear):
    """Film of row c at minimum gap hmin [m]: wetted inlet, PSOR solve, integrals.

    Writes out[c, O_*] and p[c, :]; returns the hydrodynamic load W_hd [N/m].
    shear = 1: with the viscous friction out[c, O_FHD] (else 0 there; call
    :func:`film_shear` for the film last solved).
    When no oil reaches the minimum gap (h_oil <= hmin) the film is empty:
    W_hd = 0, no friction, and the liner film passes unchanged
    (film left = h_oil, x_in = x_out = position of the minimum).
    """
    x_in = wetted_inlet(c, hmin, par, prof)
    xm = profile_min_x(c, par, prof)
    w = 0.0
    if par[c, P_HOIL] <= hmin + face_profile(c, xm, par, prof) and par[c, P_POOL] <= 0.0:
        n = p.shape[1]
        for i in range(n):
            p[c, i] = par[c, P_PCAV]
        au = ti.abs(par[c, P_U])
        out[c, O_WHD] = 0.0
        out[c, O_FHD] = 0.0
        out[c, O_QIN] = au * par[c, P_HOIL]
        out[c, O_QOUT] = au * par[c, P_HOIL]
        out[c, O_FILM] = par[c, P_HOIL]
        out[c, O_XIN] = xm
        out[c, O_XOUT] = xm
        out[c, O_RES] = 0.0
        out[c, O_SWEEPS] = 0.0
        out[c, O_PMAX] = par[c, P_PCAV]
        out[c, O_RUPTURE_NODE] = -1.0
        out[c, O_RUPTURE_CELL] = 0.0
    else:
        reynolds_face(c, hmin, x_in, par, prof, p, wk, out, tol, max_sweeps, omega, check_every)
        w = out[c, O_WHD]
        if shear == 1:
            film_shear(c, hmin, par, prof, p, out)
    return w


@ti.kernel
def solve_reynolds(hmin: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   p: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   wk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   tol: ti.f64, max_sweeps: ti.i32, omega: ti.f64, check_every: ti.i32):
    """Batch entry: film of every row c at its minimum gap hmin[c] [m] (see module docstring)."""
    for c in range(hmin.shape[0]):
        film_forces(c, hmin[c], par, prof, p, wk, out, tol, max_sweeps, omega, check_every, 1)
