"""Mass-conserving film of one piston-ring face: average Reynolds equation with
JFO / Elrod-Adams cavitation, starved inlet and film content carried in time.

What it models
    The oil film between a ring running face and the liner, per unit
    circumference (infinitely long slider, thesis ch. 4.9.1-4.9.2, 4.10), in
    the Patir-Cheng average form with the Jakobsson-Floberg-Olsson (JFO)
    mass-conserving cavitation conditions in the complementarity form of
    Giacopini et al. (2010) [J. Tribol. 132, 041702]: at every point either a
    full film (film fraction theta = 1, p >= p_gas) or a partial film
    (0 <= theta < 1, p = p_gas), i.e.

        p >= p_gas,   theta <= 1,   (p - p_gas)(1 - theta) = 0,
        d/ds( q ) + d(theta hT)/dt = 0,
        q = -theta_up phi_x h^3/(12 eta) dp/ds + (|U|/2) theta (hT + sigma phi_s),

    with s the coordinate along the flow (from the leading edge), h(x) =
    h_min + y(x) the nominal gap [m] (offset parabola eq. 23 or a tabulated
    profile), hT the mean gap (eq. 38), the liner (surface 1) sliding at U
    relative to the ring (U > 0: along +x, leading edge at x = -b/2). The
    time term of eq. 40 has no factor 12 (formulas.md). In a partial film
    the oil runs as streamers that span the gap: they carry the fraction
    theta of the full film's Couette flux and, where a pressure gradient
    acts on them, of its Poiseuille flux (the upwind node's theta, so a
    streamer zone cannot be drained below theta = 0). Smooth surfaces:
    phi_x = 1, phi_s = 0, hT = h.

Gas pressures
    The partial film holds gas at the pressure of the side it is open to. A
    barrel face seals at its crest, so the gas pressure p_gas is the upper
    edge's pressure (par P_PLEFT, x = -b/2) on the nodes above the profile
    minimum x_crest and the lower edge's (P_PRIGHT) from x_crest down:
    a starved inlet is vented to the leading side, a ruptured film to the
    trailing side (whichever way the ring moves). The split is a fixed
    property of the face (not of the solution), which keeps the
    complementarity problem well posed; where a film does not reach the
    crest, the gas pressure difference drives the streamers through the
    crest cell (weighted by their theta). The face load is
    W = int p dx = W_gas + W_hd with W_gas = int p_gas dx (exact split at
    x_crest) and the hydrodynamic load W_hd = sum_i V_i (p_i - p_gas,i) >= 0
    (trapezoid weights V_i). With par P_CAVITY = 1 every interior node has
    the one cavitation pressure P_PCAV instead (the classical JFO problem of
    the published benchmarks, edges at their own pressures).

Edges and the oil supply (thesis eq. 55-61, with signed accumulation)
    Both edge nodes sit at their edge's gas pressure. The leading edge is
    fed at most the supply flux Q_s = par P_SUPPLY [m^2/s] (what the liner
    film and the pool ahead of the face hold per unit time; the full-cycle
    solver sets it): either flooded (theta_0 = 1, the film takes
    q_in <= Q_s and the rest stays in the pool) or starved (q_in = Q_s,
    theta_0 < 1). The trailing edge either passes a full film
    (theta = 1, q_out >= the full Couette flux there) or a partial one
    (q_out = Couette flux of theta). Nothing else enters or leaves, so the
    film content changes by exactly (q_in - q_out) dt.

Time
    Implicit Euler over the crank step: d(theta hT)/dt ~ (theta hT -
    m_old) / dt, m_old the content the face held at the same node at the
    previous step (state ``film[r, FILM_M0, :]``, carried in the face's own x
    order so that a reversal of the sliding direction keeps it). The squeeze
    of a rigid ring is part of it (hT follows h_min). par P_RDT = 1/dt [1/s];
    0 gives the steady film (the ``ringsim film`` calculator).

Numerics
    Finite volumes on n uniform nodes over the whole face (node i at
    s_i = -b/2 + i ds, half cells at the edges), conductance and Couette
    flux at the cell faces, theta of the upwind node. For a given set of
    full and partial nodes the balances are a tridiagonal system in the
    mixed unknowns (p at full nodes, theta at partial nodes) whose matrix
    is an M-matrix (its transpose is column-diagonally dominant); it is
    solved exactly by the Thomas algorithm. The sets are found by the
    primal-dual active-set method (a full node whose p falls below p_gas
    turns partial, a partial node whose theta exceeds 1 turns full; the
    edges likewise); the few faces where a partial node's theta multiplies
    an unknown pressure (streamers pushed through the crest cell) are
    linearised by Newton at the current iterate. A pass that changes no set
    and no linearisation ends the solve (then the discrete complementarity
    problem is solved to round-off). Every face flux enters the two cells
    it separates with the same coefficients, so the film content balance
    holds to round-off whether or not the sets have settled. One pass is
    three sweeps over the nodes: face fluxes, balance rows and the Thomas
    forward elimination along the flow; the back substitution, which also
    stores the new iterate and measures the linearisation error against the
    old one; the complementarity check with the set update (each of these
    was a sweep of its own: the fused pass costs 0.55 of it, in-run).

Array conventions (float64, leading axis = row r; the full-cycle solver uses
one row per (case, ring face)):

- ``par[r, P_*]`` row parameters (SI), columns below; P_NODES <= the arrays' width;
  with P_FTAB = 1 also ``par[r, N_PAR:]``, the row's Patir-Cheng factors tabulated
  in H = h/sigma (:mod:`flow_tables`, built by :func:`with_flow_tables` from the closed
  forms of :mod:`flow_factors`; interpolated at every node where it covers H, the closed
  forms elsewhere; within 2e-8 of them, so that a film differs by round-off level only);
- ``prof[r, k]`` tabulated profile heights y [m] over x in [-b/2, b/2]
  (read when P_PROFILE = 1; a (R, 2) dummy otherwise);
- ``film[r, FILM_*, j]`` film state at the face's nodes in x order
  (x_j = -b/2 + j b/(n-1)): pressure [Pa], theta [-], full flag, and the
  content theta hT [m] of the previous step; the pressure, theta and flags
  are the warm start and are overwritten by every solve;
- ``wk[r, W_*, i]`` work rows along the flow;
- ``out[r, O_*]`` results, columns below.
"""
import numpy as np
import taichi as ti

from . import flow_factors as ff
from . import flow_tables as ft

# ---- row parameter columns of par[r, :] ---------------------------------------
P_B = 0          # ring (face) height b [m]
P_CROWN = 1      # crown height C of the offset parabola [m]
P_OFFSET = 2     # offset o of the parabola vertex from the ring centre [m]
P_PROFILE = 3    # 0: offset parabola (eq. 23); 1: tabulated profile prof[r, :]
P_U = 4          # sliding speed of the liner relative to the ring, along +x [m/s]
P_ETA = 5        # dynamic viscosity [Pa s]
P_PLEFT = 6      # gas pressure at the x = -b/2 edge and above the crest [Pa]
P_PRIGHT = 7     # gas pressure at the x = +b/2 edge and from the crest on [Pa]
P_SUPPLY = 8     # oil flux the leading edge can take at most [m^2/s] (huge: flooded)
P_RDT = 9        # 1/dt of the time term [1/s]; 0: steady film
P_NODES = 10     # film nodes n of this row [-]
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
P_CAVITY = 21    # 0: partial film vented to the side's gas (the ring pack); 1: one cavitation
                 # pressure P_PCAV at every interior node (the classical JFO benchmarks)
P_PCAV = 22      # cavitation pressure of P_CAVITY = 1 [Pa]
P_FTAB = 23      # 1: par[r, N_PAR:] holds the row's flow-factor table (with_flow_tables);
                 # 0: the closed forms at every node
N_PAR = 24
N_PAR_TABLE = N_PAR + ft.WIDTH   # width of par with the flow-factor tables

# ---- film state rows of film[r, :, j] (x order) -------------------------------
FILM_P = 0       # pressure [Pa]
FILM_THETA = 1   # film fraction [-]
FILM_FULL = 2    # 1.0 full film, 0.0 partial
FILM_M0 = 3      # content theta hT at the previous crank step [m]
N_FILM = 4

# ---- result columns of out[r, :] ----------------------------------------------
O_WHD = 0        # hydrodynamic load sum V_i (p_i - p_gas,i) [N/m]
O_FHD = 1        # viscous friction on the ring along +x [N/m] (film_shear)
O_QIN = 2        # oil flux entering at the leading edge, along the flow [m^2/s]
O_QOUT = 3       # oil flux leaving at the trailing edge, along the flow [m^2/s]
O_FILM = 4       # film left on the liner behind the ring, q_out/|U| [m]
O_XIN = 5        # start of the full film from the ring centre [m] (x_crest: none; film_ends)
O_XOUT = 6       # end of the full film from the ring centre [m] (x_crest: none; film_ends)
O_RES = 7        # complementarity violation left when the passes ran out [-] (0: solved)
O_PASSES = 8     # active-set passes of the last solve [-]
O_PMAX = 9       # peak pressure [Pa]
O_WGAS = 10      # gas load int p_gas dx on the face [N/m]
O_CONTENT = 11   # oil held in the film, sum V_i theta_i hT_i [m^2]
O_CONTENT_OLD = 12  # oil the film held at the previous step, sum V_i m_old,i [m^2]
O_THETA_MIN = 13  # smallest film fraction [-]
N_OUT = 14

# ---- work rows of wk[r, :, i] (flow order) --------------------------------------
W_G = 0          # face conductance phi_x h^3/(12 eta ds) [m^3/(Pa s) / m]
W_C = 1          # face Couette flux of a full film (|U|/2)(hT + sigma phi_s) [m^2/s]
W_HT = 2         # node mean gap hT [m]
W_CN = 3         # full-film Couette flux [m^2/s]; at i = n - 1: the trailing edge's (scratch elsewhere)
W_PG = 4         # node gas pressure p_gas [Pa]
W_FA = 5         # face flux F = FA x_i + FB x_(i+1) + FC (x: p at full, theta at partial nodes)
W_FB = 6
W_FC = 7
W_LO = 8         # tridiagonal rows; Thomas c' overwrites W_UP, d' W_RHS
W_DI = 9
W_UP = 10
W_RHS = 11
W_P = 12         # current iterate: pressure (p_gas at partial nodes) [Pa]
W_TH = 13        # current iterate: theta [-]
W_KIND = 14      # KIND_*
N_WK = 15

KIND_FULL = 0      # interior full node: unknown p
KIND_PARTIAL = 1   # partial node: unknown theta
KIND_EDGE = 2      # full edge node: p = its gas pressure, unknown boundary flux

LIN_TOL = 1.0e-13  # relative flux change that ends the Newton linearisation [-]


@ti.func
def profile_coefs(r, par: ti.template()):
    """Vector(b [m], offset [m], crown / (b/2 + offset)^2 [1/m], tabulated flag) of row r's
    face: what :func:`profile_at` needs, read once before a node loop (a loop that also
    writes arrays would otherwise reload and divide them at every node)."""
    b = par[r, P_B]
    o = par[r, P_OFFSET]
    k = 0.0
    if par[r, P_PROFILE] < 0.5:
        d = 0.5 * b + o
        k = par[r, P_CROWN] / (d * d)
    return ti.Vector([b, o, k, par[r, P_PROFILE]])


@ti.func
def profile_at(pc, r, x, prof: ti.template()):
    """Profile height y(x) [m] of row r's face at axial position x [m] from the ring centre,
    from its :func:`profile_coefs` ``pc``."""
    y = 0.0
    if pc[3] < 0.5:
        y = pc[2] * (x - pc[1]) * (x - pc[1])
    else:
        b = pc[0]
        m = prof.shape[1]
        u = ti.min(ti.max((x + 0.5 * b) / b * (m - 1), 0.0), m - 1.0)
        i = ti.min(ti.cast(ti.floor(u), ti.i32), m - 2)
        t = u - i
        y = prof[r, i] * (1.0 - t) + prof[r, i + 1] * t
    return y


@ti.func
def face_profile(r, x, par: ti.template(), prof: ti.template()):
    """Profile height y(x) [m] of row r's face at axial position x [m] from the ring centre."""
    return profile_at(profile_coefs(r, par), r, x, prof)


@ti.func
def profile_min_x(r, par: ti.template(), prof: ti.template()):
    """Axial position x [m] of the profile minimum (the crest, where h = h_min), inside the face."""
    b = par[r, P_B]
    xm = 0.0
    if par[r, P_PROFILE] < 0.5:
        xm = ti.min(ti.max(par[r, P_OFFSET], -0.5 * b), 0.5 * b)
    else:
        m = prof.shape[1]
        best = prof[r, 0]
        ib = 0
        for k in range(1, m):
            if prof[r, k] < best:
                best = prof[r, k]
                ib = k
        xm = -0.5 * b + b * ib / (m - 1.0)
    return xm


@ti.func
def flow_sign(r, par: ti.template()):
    """+1 when the liner moves along +x (leading edge at x = -b/2), else -1; U = 0 counts as +1."""
    sgn = 1.0
    if par[r, P_U] < 0.0:
        sgn = -1.0
    return sgn


@ti.func
def node_count(r, par: ti.template()):
    """Film nodes n of row r [-]."""
    return ti.cast(par[r, P_NODES] + 0.5, ti.i32)


@ti.func
def x_index(i, n, sgn):
    """x-order index of flow-order node i (the state arrays are kept in x order)."""
    j = i
    if sgn < 0.0:
        j = n - 1 - i
    return j


@ti.func
def roughness(r, par: ti.template()):
    """Vector(sigma1, sigma2, gamma1, gamma2) of row r: rms roughness [m] and Peklenik
    number [-] of liner and ring; ones for a smooth row (which may leave them zero)."""
    s1 = 1.0
    s2 = 1.0
    g1 = 1.0
    g2 = 1.0
    if par[r, P_ROUGH] > 0.5:
        s1 = par[r, P_SIG1]
        s2 = par[r, P_SIG2]
        g1 = par[r, P_GAM1]
        g2 = par[r, P_GAM2]
    return ti.Vector([s1, s2, g1, g2])


@ti.func
def gamma_x(s1, s2, g1, g2):
    """Effective Peklenik number of the pair for phi_x and phi_fp [-].

    Patir-Cheng's pressure factors are for two surfaces of one gamma; for
    different surfaces we take the roughness-variance weighted geometric
    mean exp((s1^2 ln g1 + s2^2 ln g2)/(s1^2 + s2^2)) (our choice).
    """
    return ti.exp((s1 * s1 * ti.log(g1) + s2 * s2 * ti.log(g2)) / (s1 * s1 + s2 * s2))


@ti.func
def gas_load(r, xc, par: ti.template()):
    """Gas load int p_gas dx on row r's face [N/m]: the upper edge's pressure above the
    crest at xc [m] (:func:`profile_min_x`), the lower edge's below it."""
    b = par[r, P_B]
    return par[r, P_PLEFT] * (xc + 0.5 * b) + par[r, P_PRIGHT] * (0.5 * b - xc)


@ti.func
def _table_stencil(r, H, par: ti.template()):
    """Stencil of row r's flow-factor table at H [-] (:func:`flow_tables.stencil`); column
    -1 without a table (P_FTAB = 0) or outside it: then the closed forms."""
    st = ti.Vector([0.0, 0.0, 0.0, 0.0, -1.0])
    if par[r, P_FTAB] > 0.5:
        st = ft.stencil(r, H, par, N_PAR)
    return st


@ti.func
def _flow_closed(H, s1, s2, kx, ks1, ks2):
    """Vector(phi_x, phi_s) [-] of the pair at H [-] from the closed forms (flow_factors)."""
    return ti.Vector([ff.phi_x_c(H, kx), ff.phi_s_pair(H, s1, s2, ks1, ks2)])


@ti.func
def _shear_closed(H, s1, s2, kf1, kf2, kfx):
    """Vector(phi_f + phi_fs, phi_fp) [-] of the pair at H [-] from the closed forms."""
    return ti.Vector([ff.phi_f(H) + ff.phi_fs_pair(H, s1, s2, kf1, kf2), ff.phi_fp_c(H, kfx)])


@ti.func
def _flow_factors(r, H, s1, s2, kx, ks1, ks2, par: ti.template()):
    """Vector(phi_x, phi_s) [-] of row r at H [-]: its table where it covers H, else the
    closed forms (kx, ks1, ks2: their coefficients)."""
    st = _table_stencil(r, H, par)
    v = ti.Vector([0.0, 0.0])
    if st[4] >= 0.0:
        v = ti.Vector([ft.value(r, st, ft.F_PHIX, par), ft.value(r, st, ft.F_PHIS, par)])
    else:
        v = _flow_closed(H, s1, s2, kx, ks1, ks2)
    return v


@ti.func
def _shear_factors(r, H, s1, s2, kf1, kf2, kfx, par: ti.template()):
    """Vector(phi_f + phi_fs, phi_fp) [-] of row r at H [-]: table or closed forms."""
    st = _table_stencil(r, H, par)
    v = ti.Vector([0.0, 0.0])
    if st[4] >= 0.0:
        v = ti.Vector([ft.value(r, st, ft.F_FC, par), ft.value(r, st, ft.F_FP, par)])
    else:
        v = _shear_closed(H, s1, s2, kf1, kf2, kfx)
    return v


@ti.func
def _coefficients(r, hmin, n, par: ti.template(), prof: ti.template(), film: ti.template(),
                  wk: ti.template()):
    """Face conductances and Couette fluxes, node mean gaps and gas pressures of row r at
    minimum gap hmin [m] (work rows W_G, W_C, W_HT, W_CN, W_PG), and the warm start of the
    sets and iterate from the film state (W_KIND, W_P, W_TH). Returns the crest position
    x_crest [m] (:func:`profile_min_x`)."""
    b = par[r, P_B]
    sgn = flow_sign(r, par)
    u = 0.5 * ti.abs(par[r, P_U])
    eta = par[r, P_ETA]
    rough = par[r, P_ROUGH] > 0.5
    rg = roughness(r, par)
    s1 = rg[0]
    s2 = rg[1]
    sig = ti.sqrt(s1 * s1 + s2 * s2)
    kx = ff.pressure_flow_coefs(gamma_x(s1, s2, rg[2], rg[3]))
    ks1 = ff.shear_flow_coefs(rg[2])
    ks2 = ff.shear_flow_coefs(rg[3])
    ds = b / (n - 1)
    x_crest = profile_min_x(r, par, prof)
    pc = profile_coefs(r, par)
    # the faces i+1/2 (i = 0..n-2) and the trailing edge node (k = n - 1) need the flow
    # factors; one loop so that they are inlined once
    for k in range(n):
        s = -0.5 * b + (k + 0.5) * ds
        if k == n - 1:
            s = 0.5 * b
        h = hmin + profile_at(pc, r, sgn * s, prof)
        phx = 1.0
        cou = h
        if rough:
            fl = _flow_factors(r, h / sig, s1, s2, kx, ks1, ks2, par)
            phx = fl[0]
            cou = ff.mean_gap(h, sig) + sig * fl[1]
        if k < n - 1:
            wk[r, W_G, k] = phx * h * h * h / (12.0 * eta * ds)
            wk[r, W_C, k] = u * cou
        wk[r, W_CN, k] = u * cou
    # nodes: mean gap and gas pressure, then the sets and iterate of the last solve
    p_left = par[r, P_PLEFT]
    p_right = par[r, P_PRIGHT]
    cavity = par[r, P_CAVITY] > 0.5
    p_cav = par[r, P_PCAV]
    for i in range(n):
        s = -0.5 * b + i * ds
        h = hmin + profile_at(pc, r, sgn * s, prof)
        ht = h
        if rough:
            ht = ff.mean_gap(h, sig)
        wk[r, W_HT, i] = ht
        pg = p_left
        if sgn * s >= x_crest:
            pg = p_right
        if cavity and i > 0 and i < n - 1:
            pg = p_cav
        wk[r, W_PG, i] = pg
        _warm_start_node(r, i, n, sgn, pg, film, wk)
    return x_crest


@ti.func
def _p_lin(r, i, wk: ti.template()):
    """Pressure of node i at the linearisation point [Pa]: the iterate at a full node, the
    gas pressure at a partial or edge node (whatever set it had when the iterate was made)."""
    p = wk[r, W_PG, i]
    if ti.cast(wk[r, W_KIND, i], ti.i32) == KIND_FULL:
        p = wk[r, W_P, i]
    return p


@ti.func
def _face_flux(r, i, wk: ti.template()):
    """Linearised flux of face i+1/2 at the current iterate: Vector(FA, FB, FC) with
    F = FA x_i + FB x_(i+1) + FC [m^2/s] (x: p at full nodes, theta at partial ones;
    the coefficient of an edge node's known pressure is folded into FC)."""
    ki = ti.cast(wk[r, W_KIND, i], ti.i32)
    kj = ti.cast(wk[r, W_KIND, i + 1], ti.i32)
    g = wk[r, W_G, i]
    a = 0.0
    bb = 0.0
    cc = 0.0
    # Couette flux, theta of the upwind node i
    if ki == KIND_PARTIAL:
        a = a + wk[r, W_C, i]
    else:
        cc = cc + wk[r, W_C, i]
    # Poiseuille flux -g w (p_j - p_i), w = theta of the node the pressure pushes from
    pi = _p_lin(r, i, wk)
    pj = _p_lin(r, i + 1, wk)
    dk = pj - pi
    up_partial = 0
    th_k = 1.0
    # streamers are pushed by a gas pressure difference only across the crest cell; on one
    # side of the crest a partial node next to a full one whose pressure lies below the gas
    # is an iterate on its way to a new set, for which the plain conductance keeps the
    # active-set iteration monotone
    crest = wk[r, W_PG, i] != wk[r, W_PG, i + 1]
    if not crest:
        pass
    elif dk <= 0.0 and ki == KIND_PARTIAL:
        up_partial = 1
        th_k = ti.min(ti.max(wk[r, W_TH, i], 0.0), 1.0)
        a = a - g * dk           # d F / d theta_i
    elif dk > 0.0 and kj == KIND_PARTIAL:
        up_partial = 1
        th_k = ti.min(ti.max(wk[r, W_TH, i + 1], 0.0), 1.0)
        bb = bb - g * dk         # d F / d theta_j
    if up_partial == 1:
        # Newton: -g [th_k (p_j - p_i) + (theta - th_k) dk]; exact when both are partial
        cc = cc + g * th_k * dk
    gw = g * th_k
    if ki == KIND_FULL:
        a = a + gw
    else:
        cc = cc + gw * pi
    if kj == KIND_FULL:
        bb = bb - gw
    else:
        cc = cc - gw * pj
    return ti.Vector([a, bb, cc])


@ti.func
def _unknown(r, i, wk: ti.template()):
    """Current value of node i's unknown: p (full), theta (partial), p (edge, unused)."""
    v = wk[r, W_P, i]
    if ti.cast(wk[r, W_KIND, i], ti.i32) == KIND_PARTIAL:
        v = wk[r, W_TH, i]
    return v


@ti.func
def _first_full(r, n, wk: ti.template()):
    """First node that is not partial (n: none): the partial nodes before it hold the
    liner's film, not yet in touch with the ring."""
    first = n
    for k in range(n):
        i = n - 1 - k
        if ti.cast(wk[r, W_KIND, i], ti.i32) != KIND_PARTIAL:
            first = i
    return first


@ti.func
def _assemble_eliminate(r, n, ds, rdt, q_supply, film: ti.template(), wk: ti.template(), sgn):
    """Face fluxes (W_FA..W_FC), the tridiagonal balance rows of the current sets and their
    Thomas forward elimination, in one sweep along the flow (c' into W_UP, d' into W_RHS).

    Row i: F(i+1/2) - F(i-1/2) + V_i rdt (theta_i hT_i - m_old,i) = 0 with F(-1/2) =
    q_supply at a partial leading edge and F(n-1/2) = Couette outflow at a partial
    trailing edge; an edge node in the full state gets the row p = p_gas."""
    fa_prev = 0.0
    fb_prev = 0.0
    fc_prev = 0.0
    cp_prev = 0.0
    dp_prev = 0.0
    for i in range(n):
        fa = 0.0
        fb = 0.0
        fc = 0.0
        if i < n - 1:
            f = _face_flux(r, i, wk)
            fa = f[0]
            fb = f[1]
            fc = f[2]
            wk[r, W_FA, i] = fa
            wk[r, W_FB, i] = fb
            wk[r, W_FC, i] = fc
        kind = ti.cast(wk[r, W_KIND, i], ti.i32)
        lo = 0.0
        di = 0.0
        up = 0.0
        rhs = 0.0
        if kind == KIND_EDGE:
            di = 1.0
            rhs = wk[r, W_PG, i]
        else:
            if i < n - 1:
                di = di + fa
                up = fb
                rhs = rhs - fc
            else:
                di = di + wk[r, W_CN, i]
            if i > 0:
                lo = -fa_prev
                di = di - fb_prev
                rhs = rhs + fc_prev
            else:
                rhs = rhs + q_supply
            vol = ds
            if i == 0 or i == n - 1:
                vol = 0.5 * ds
            tr = vol * rdt
            m_old = film[r, FILM_M0, x_index(i, n, sgn)]
            if kind == KIND_PARTIAL:
                di = di + tr * wk[r, W_HT, i]
                rhs = rhs + tr * m_old
            else:
                rhs = rhs - tr * (wk[r, W_HT, i] - m_old)
        den = di - lo * cp_prev
        cp_prev = up / den
        dp_prev = (rhs - lo * dp_prev) / den
        wk[r, W_UP, i] = cp_prev
        wk[r, W_RHS, i] = dp_prev
        fa_prev = fa
        fb_prev = fb
        fc_prev = fc


@ti.func
def _face_linearisation_error(r, i, ki, kj, pg_i, pg_j, p_i, p_j, th_i, th_j, x_i, x_j,
                              wk: ti.template()):
    """Flux change of face i+1/2 [m^2/s] that its Newton linearisation missed, from the
    iterate (kinds ki, kj; p, theta) and the new solution x of nodes i, i+1: where the
    upwind partial node multiplies an unknown pressure, -g (theta - theta_k)(dp - dp_k)."""
    err = 0.0
    crest = pg_i != pg_j
    if crest and ((ki == KIND_PARTIAL and kj == KIND_FULL)
                  or (ki == KIND_FULL and kj == KIND_PARTIAL)):
        pi_new = pg_i
        pj_new = pg_j
        thi_new = th_i
        thj_new = th_j
        if ki == KIND_FULL:
            pi_new = x_i
        else:
            thi_new = x_i
        if kj == KIND_FULL:
            pj_new = x_j
        else:
            thj_new = x_j
        pli = pg_i
        if ki == KIND_FULL:
            pli = p_i
        plj = pg_j
        if kj == KIND_FULL:
            plj = p_j
        dk = plj - pli
        dn = pj_new - pi_new
        dth = 0.0
        if dk <= 0.0 and ki == KIND_PARTIAL:
            dth = thi_new - th_i
        elif dk > 0.0 and kj == KIND_PARTIAL:
            dth = thj_new - th_j
        err = ti.abs(wk[r, W_G, i] * dth * (dn - dk))
        if (dk <= 0.0) != (dn <= 0.0):
            err = ti.abs(wk[r, W_G, i] * dn)   # the upwind node changed
        err = err / (wk[r, W_C, i] + wk[r, W_G, i] * ti.abs(dn) + 1.0e-300)
    return err


@ti.func
def _substitute_store(r, n, wk: ti.template()):
    """Thomas back substitution against the flow, and the solution -> iterate (W_P, W_TH)
    node by node. Returns Vector(largest linearisation error of a face relative to its
    Couette flux [-] (measured before the iterate moves), pressure scale max |p - p_gas|
    [Pa] of the new iterate)."""
    lin = 0.0
    pscale = 1.0e-30
    x_j = 0.0     # node i+1: solution, kind, gas pressure and iterate before this pass
    k_j = 0
    pg_j = 0.0
    p_j = 0.0
    th_j = 0.0
    for k in range(n):
        i = n - 1 - k
        x = wk[r, W_RHS, i]
        if k > 0:
            x = x - wk[r, W_UP, i] * x_j
        kind = ti.cast(wk[r, W_KIND, i], ti.i32)
        pg = wk[r, W_PG, i]
        p_old = wk[r, W_P, i]
        th_old = wk[r, W_TH, i]
        if k > 0:
            lin = ti.max(lin, _face_linearisation_error(r, i, kind, k_j, pg, pg_j, p_old, p_j,
                                                        th_old, th_j, x, x_j, wk))
        p_new = pg
        th_new = 1.0
        if kind == KIND_FULL:
            p_new = x
        elif kind == KIND_PARTIAL:
            th_new = x
        wk[r, W_P, i] = p_new
        wk[r, W_TH, i] = th_new
        pscale = ti.max(pscale, ti.abs(p_new - pg))
        x_j = x
        k_j = kind
        pg_j = pg
        p_j = p_old
        th_j = th_old
    return ti.Vector([lin, pscale])


@ti.func
def _edge_fluxes(r, n, ds, rdt, q_supply, film: ti.template(), wk: ti.template(), sgn):
    """Vector(q_in, q_out) [m^2/s] of the solved iterate: the leading edge's inflow and the
    trailing edge's outflow from their half-cell balances (the face coefficients as solved)."""
    tr = 0.5 * ds * rdt
    q_in = q_supply
    if ti.cast(wk[r, W_KIND, 0], ti.i32) == KIND_EDGE:
        f0 = wk[r, W_FA, 0] * _unknown(r, 0, wk) + wk[r, W_FB, 0] * _unknown(r, 1, wk) \
            + wk[r, W_FC, 0]
        q_in = f0 + tr * (wk[r, W_HT, 0] - film[r, FILM_M0, x_index(0, n, sgn)])
    q_out = wk[r, W_CN, n - 1] * wk[r, W_TH, n - 1]
    if ti.cast(wk[r, W_KIND, n - 1], ti.i32) == KIND_EDGE:
        fe = wk[r, W_FA, n - 2] * _unknown(r, n - 2, wk) \
            + wk[r, W_FB, n - 2] * _unknown(r, n - 1, wk) + wk[r, W_FC, n - 2]
        q_out = fe - tr * (wk[r, W_HT, n - 1] - film[r, FILM_M0, x_index(n - 1, n, sgn)])
    return ti.Vector([q_in, q_out])


@ti.func
def _warm_start_node(r, i, n, sgn, pg, film: ti.template(), wk: ti.template()):
    """Set and iterate of flow-order node i (gas pressure pg [Pa]) from the film state (x
    order) of the last solve."""
    j = x_index(i, n, sgn)
    full = film[r, FILM_FULL, j] > 0.5
    kind = KIND_PARTIAL
    if full:
        kind = KIND_FULL
        if i == 0 or i == n - 1:
            kind = KIND_EDGE
    wk[r, W_KIND, i] = 1.0 * kind
    wk[r, W_TH, i] = 1.0
    wk[r, W_P, i] = pg
    if kind == KIND_FULL:
        wk[r, W_P, i] = ti.max(film[r, FILM_P, j], pg)
    elif kind == KIND_PARTIAL:
        wk[r, W_TH, i] = ti.min(ti.max(film[r, FILM_THETA, j], 0.0), 1.0)


@ti.func
def _violation_update_sets(r, n, q_in, q_out, q_supply, pscale, wk: ti.template()):
    """Largest complementarity violation of the iterate [-] (theta - 1 at partial nodes,
    (p_gas - p)/pscale at full ones, the edges' flux conditions relative to the Couette
    flux), measured on the sets just solved, and the primal-dual active-set update of
    those sets. Returns Vector(violation, number of nodes that changed set)."""
    v = 0.0
    changed = 0
    qs = ti.max(wk[r, W_CN, n - 1], 1.0e-300)
    for i in range(n):
        kind = ti.cast(wk[r, W_KIND, i], ti.i32)
        new = kind
        if kind == KIND_PARTIAL:
            v = ti.max(v, wk[r, W_TH, i] - 1.0)
            if wk[r, W_TH, i] > 1.0:
                new = KIND_FULL
                if i == 0 or i == n - 1:
                    new = KIND_EDGE
        elif kind == KIND_FULL:
            v = ti.max(v, (wk[r, W_PG, i] - wk[r, W_P, i]) / pscale)
            if wk[r, W_P, i] < wk[r, W_PG, i]:
                new = KIND_PARTIAL
        elif i == 0:
            v = ti.max(v, (q_in - q_supply) / qs)
            if q_in > q_supply:
                new = KIND_PARTIAL
        else:
            v = ti.max(v, (wk[r, W_CN, n - 1] - q_out) / qs)
            if q_out < wk[r, W_CN, n - 1]:
                new = KIND_PARTIAL
        if new != kind:
            changed = changed + 1
            wk[r, W_KIND, i] = 1.0 * new
    return ti.Vector([v, 1.0 * changed])


@ti.func
def film_ends(r, hmin, par: ti.template(), prof: ti.template(), wk: ti.template(),
              out: ti.template()):
    """Where the full film of the last solve starts and ends [m from the ring centre], into
    out[r, O_XIN], O_XOUT (x_crest when there is none). Within the cell to the partial
    neighbour: the start from a quadratic through the first three full nodes' p - p_gas
    (a reformation front has a finite slope), the end where the full film's Couette flux
    equals the flux through that cell (at a rupture dp/dx = 0; bisection on the profile,
    within two cells: the discrete front lies within a cell of it)."""
    n = node_count(r, par)
    b = par[r, P_B]
    sgn = flow_sign(r, par)
    ds = b / (n - 1)
    first = -1
    last = -1
    for i in range(n):
        if ti.cast(wk[r, W_KIND, i], ti.i32) != KIND_PARTIAL:
            if first < 0:
                first = i
            last = i
    s_in = sgn * profile_min_x(r, par, prof)
    s_out = s_in
    if first >= 0:
        s_in = -0.5 * b + first * ds
        if first > 0 and first < n - 2:
            e0 = wk[r, W_P, first] - wk[r, W_PG, first]
            e1 = wk[r, W_P, first + 1] - wk[r, W_PG, first]
            e2 = wk[r, W_P, first + 2] - wk[r, W_PG, first]
            bq = (-3.0 * e0 + 4.0 * e1 - e2) / (2.0 * ds)
            cq = (e0 - 2.0 * e1 + e2) / (2.0 * ds * ds)
            t = -ds
            if bq > 0.0:
                t = ti.max(-e0 / bq, -ds)
                for _ in range(3):   # Newton on e0 + bq t + cq t^2 from the linear root
                    d = bq + 2.0 * cq * t
                    if d > 0.0:
                        t = ti.min(ti.max(t - (e0 + bq * t + cq * t * t) / d, -ds), 0.0)
            s_in = s_in + t
        s_out = -0.5 * b + last * ds
        if last < n - 1 and last > 0:
            rough = par[r, P_ROUGH] > 0.5
            rg = roughness(r, par)
            sig = ti.sqrt(rg[0] * rg[0] + rg[1] * rg[1])
            kx = ff.pressure_flow_coefs(gamma_x(rg[0], rg[1], rg[2], rg[3]))
            ks1 = ff.shear_flow_coefs(rg[2])
            ks2 = ff.shear_flow_coefs(rg[3])
            u = 0.5 * ti.abs(par[r, P_U])
            q_t = wk[r, W_FA, last] * wk[r, W_P, last] + wk[r, W_FB, last] * wk[r, W_TH, last + 1] \
                + wk[r, W_FC, last]
            lo = s_out
            hi = ti.min(s_out + 2.0 * ds, 0.5 * b)
            pc = profile_coefs(r, par)
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                h = hmin + profile_at(pc, r, sgn * mid, prof)
                cou = h
                if rough:
                    fl = _flow_factors(r, h / sig, rg[0], rg[1], kx, ks1, ks2, par)
                    cou = ff.mean_gap(h, sig) + sig * fl[1]
                if u * cou < q_t:
                    lo = mid
                else:
                    hi = mid
            s_out = 0.5 * (lo + hi)
    out[r, O_XIN] = sgn * s_in
    out[r, O_XOUT] = sgn * s_out


@ti.func
def film_solve(r, hmin, par: ti.template(), prof: ti.template(), film: ti.template(),
               wk: ti.template(), out: ti.template(), max_passes):
    """Solve the film of row r at minimum gap hmin [m] (see the module docstring).

    Warm-starts from and overwrites film[r, FILM_P/THETA/FULL, :]; reads FILM_M0; writes
    wk and out[r, O_*] (not O_FHD, O_XIN, O_XOUT: :func:`film_shear`). Returns W_hd [N/m]."""
    n = node_count(r, par)
    b = par[r, P_B]
    sgn = flow_sign(r, par)
    rdt = par[r, P_RDT]
    q_supply = par[r, P_SUPPLY]
    ds = b / (n - 1)
    x_crest = _coefficients(r, hmin, n, par, prof, film, wk)
    passes = 0
    res = 0.0
    q = ti.Vector([0.0, 0.0])
    for _ in range(max_passes):
        _assemble_eliminate(r, n, ds, rdt, q_supply, film, wk, sgn)
        ls = _substitute_store(r, n, wk)
        lin = ls[0]
        q = _edge_fluxes(r, n, ds, rdt, q_supply, film, wk, sgn)
        passes = passes + 1
        # the violation is measured on the sets just solved; the update only guesses the
        # next ones
        vu = _violation_update_sets(r, n, q[0], q[1], q_supply, ls[1], wk)
        res = ti.max(vu[0], lin)
        if vu[1] == 0.0 and lin <= LIN_TOL:
            res = 0.0
            break
    w_hd = 0.0
    w_gas_nodes = 0.0
    content = 0.0
    content_old = 0.0
    pmax = wk[r, W_P, 0]
    th_min = 1.0
    for i in range(n):
        vol = ds
        if i == 0 or i == n - 1:
            vol = 0.5 * ds
        j = x_index(i, n, sgn)
        w_hd = w_hd + vol * (wk[r, W_P, i] - wk[r, W_PG, i])
        w_gas_nodes = w_gas_nodes + vol * wk[r, W_PG, i]
        content = content + vol * wk[r, W_TH, i] * wk[r, W_HT, i]
        content_old = content_old + vol * film[r, FILM_M0, j]
        pmax = ti.max(pmax, wk[r, W_P, i])
        th_min = ti.min(th_min, wk[r, W_TH, i])
        film[r, FILM_P, j] = wk[r, W_P, i]
        film[r, FILM_THETA, j] = wk[r, W_TH, i]
        full = 0.0
        if ti.cast(wk[r, W_KIND, i], ti.i32) != KIND_PARTIAL:
            full = 1.0
        film[r, FILM_FULL, j] = full
    au = ti.abs(par[r, P_U])
    film_left = 0.0
    if au > 0.0:
        film_left = q[1] / au
    out[r, O_WHD] = w_hd
    out[r, O_FHD] = 0.0
    out[r, O_QIN] = q[0]
    out[r, O_QOUT] = q[1]
    out[r, O_FILM] = film_left
    out[r, O_RES] = res
    out[r, O_PASSES] = 1.0 * passes
    out[r, O_PMAX] = pmax
    out[r, O_WGAS] = gas_load(r, x_crest, par)
    if par[r, P_CAVITY] > 0.5:
        out[r, O_WGAS] = w_gas_nodes
    out[r, O_CONTENT] = content
    out[r, O_CONTENT_OLD] = content_old
    out[r, O_THETA_MIN] = th_min
    return w_hd


@ti.func
def film_accept(r, par: ti.template(), film: ti.template(), wk: ti.template()):
    """Make the film last solved for row r the content of its crank step: FILM_M0 =
    theta hT per node (the full-cycle solver calls it once the step's gap is found)."""
    n = node_count(r, par)
    sgn = flow_sign(r, par)
    for i in range(n):
        film[r, FILM_M0, x_index(i, n, sgn)] = wk[r, W_TH, i] * wk[r, W_HT, i]


@ti.func
def film_shear(r, hmin, par: ti.template(), prof: ti.template(), wk: ti.template(),
               out: ti.template()):
    """Viscous friction (eq. 43-44) of the film last solved for row r at minimum gap hmin [m].

    Per cell (midpoint rule), from the first full node on: the Couette shear theta_up
    eta |U|/h (phi_f + phi_fs) (the streamers of a ruptured film carry the fraction
    theta) and the Poiseuille part -phi_fp (h/2) dp/ds weighted like its flux. The
    liner's film ahead of the full film does not touch the ring: no shear there. Writes and returns out[r, O_FHD]
    [N/m], the force on the ring along +x. Kept apart from the solve because the shear
    stress factors cost about as much as a solve and a Newton search needs them only at
    its converged gap. Also locates the full film's ends (:func:`film_ends`)."""
    n = node_count(r, par)
    b = par[r, P_B]
    sgn = flow_sign(r, par)
    ds = b / (n - 1)
    au = ti.abs(par[r, P_U])
    eta = par[r, P_ETA]
    rough = par[r, P_ROUGH] > 0.5
    rg = roughness(r, par)
    s1 = rg[0]
    s2 = rg[1]
    sig = ti.sqrt(s1 * s1 + s2 * s2)
    kf1 = ff.shear_stress_coefs(rg[2])
    kf2 = ff.shear_stress_coefs(rg[3])
    kfx = ff.shear_stress_coefs(gamma_x(s1, s2, rg[2], rg[3]))
    f = 0.0
    first = _first_full(r, n, wk)
    pc = profile_coefs(r, par)
    for i in range(first, n - 1):
        h = hmin + profile_at(pc, r, sgn * (-0.5 * b + (i + 0.5) * ds), prof)
        fc = 1.0
        fp = 1.0
        if rough:
            sh = _shear_factors(r, h / sig, s1, s2, kf1, kf2, kfx, par)
            fc = sh[0]
            fp = sh[1]
        dp = wk[r, W_P, i + 1] - wk[r, W_P, i]
        w = 1.0
        if dp <= 0.0:
            w = wk[r, W_TH, i]
        else:
            w = wk[r, W_TH, i + 1]
        f = f + wk[r, W_TH, i] * eta * au / h * fc * ds - fp * 0.5 * h * w * dp
    out[r, O_FHD] = sgn * f
    film_ends(r, hmin, par, prof, wk, out)
    return out[r, O_FHD]


@ti.kernel
def solve_reynolds(hmin: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   film: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   wk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   max_passes: ti.i32):
    """Batch entry: film of every row r at its minimum gap hmin[r] [m], with friction."""
    for r in range(hmin.shape[0]):
        film_solve(r, hmin[r], par, prof, film, wk, out, max_passes)
        film_shear(r, hmin[r], par, prof, wk, out)


@ti.kernel
def _fill_flow_tables(par: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """Flow-factor table of every rough row of par (width N_PAR_TABLE) from the closed
    forms at the grid nodes of :mod:`flow_tables`; sets P_FTAB (0 for smooth rows)."""
    for r in range(par.shape[0]):
        rg = roughness(r, par)
        # the table starts where phi_x's clamp ends (>= 0.5, that of all other fits)
        h0 = ff.pressure_flow_coefs(gamma_x(rg[0], rg[1], rg[2], rg[3]))[3]
        par[r, N_PAR + ft.T_H0] = h0
        par[r, N_PAR + ft.T_RD0] = ft.SEG_STEPS[0] / (ft.H_SPLIT[0] - h0)
        par[r, P_FTAB] = 0.0
        if par[r, P_ROUGH] > 0.5:
            par[r, P_FTAB] = 1.0
    for r, k in ti.ndrange(par.shape[0], ft.N_NODES):
        if par[r, P_FTAB] > 0.5:
            rg = roughness(r, par)
            kgx = gamma_x(rg[0], rg[1], rg[2], rg[3])
            H = ft.node_h(k, par[r, N_PAR + ft.T_H0])
            fl = _flow_closed(H, rg[0], rg[1], ff.pressure_flow_coefs(kgx),
                              ff.shear_flow_coefs(rg[2]), ff.shear_flow_coefs(rg[3]))
            sh = _shear_closed(H, rg[0], rg[1], ff.shear_stress_coefs(rg[2]),
                               ff.shear_stress_coefs(rg[3]), ff.shear_stress_coefs(kgx))
            c = N_PAR + ft.T_DATA + ft.N_F * k
            par[r, c + ft.F_PHIX] = fl[0]
            par[r, c + ft.F_PHIS] = fl[1]
            par[r, c + ft.F_FC] = sh[0]
            par[r, c + ft.F_FP] = sh[1]


def max_passes(nodes):
    """Active-set pass limit of one film solve [-] for ``nodes`` film nodes: the free
    boundaries move by any number of nodes per pass when they retreat, by about one when
    a meniscus advances, so 2 nodes + 20 bounds any warm start."""
    return 2 * nodes + 20


def with_flow_tables(par: np.ndarray) -> np.ndarray:
    """par (R, >= N_PAR) -> a new (R, N_PAR_TABLE) array with the same row parameters and
    every rough row's flow-factor table (P_FTAB = 1). Build it once the roughness columns
    P_SIG1..P_GAM2 and P_ROUGH are final: the table is not updated when they change."""
    out = np.zeros((par.shape[0], N_PAR_TABLE))
    out[:, :N_PAR] = par[:, :N_PAR]
    _fill_flow_tables(out)
    return out


@ti.kernel
def flow_factor_samples(par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                        H: ti.types.ndarray(dtype=ti.f64, ndim=1),
                        vals: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    """Factors of every row r at every H[m] as the film uses them (table where P_FTAB = 1):
    vals[r, m, flow_tables.F_*] (tests of the tables)."""
    for r, m in ti.ndrange(par.shape[0], H.shape[0]):
        rg = roughness(r, par)
        kgx = gamma_x(rg[0], rg[1], rg[2], rg[3])
        fl = _flow_factors(r, H[m], rg[0], rg[1], ff.pressure_flow_coefs(kgx),
                           ff.shear_flow_coefs(rg[2]), ff.shear_flow_coefs(rg[3]), par)
        sh = _shear_factors(r, H[m], rg[0], rg[1], ff.shear_stress_coefs(rg[2]),
                            ff.shear_stress_coefs(rg[3]), ff.shear_stress_coefs(kgx), par)
        vals[r, m, ft.F_PHIX] = fl[0]
        vals[r, m, ft.F_PHIS] = fl[1]
        vals[r, m, ft.F_FC] = sh[0]
        vals[r, m, ft.F_FP] = sh[1]
