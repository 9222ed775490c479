"""Per-row tables of the Patir-Cheng factors in H = h/sigma, interpolated per node.

Why: the closed forms of :mod:`flow_factors` cost several exp/pow/log per
node and per film solve (most of a solve's time). For one row (ring face) the
roughnesses sigma1, sigma2 and the Peklenik numbers gamma1, gamma2 are fixed,
so every factor the film needs is a function of H alone; :mod:`reynolds`
tabulates them once per row (``build_flow_tables``, from the same closed
forms, so no formula is written twice) and interpolates per node.

Tabulated functions, N_F values per grid node, interleaved (node-major, so
that one stencil reads 4 N_F neighbouring doubles):

- F_PHIX  phi_x(H, gamma_x)                pressure flow factor (eq. 36)
- F_PHIS  phi_s(H, sig1, sig2, gam1, gam2) two-surface shear flow factor (eq. 37)
- F_FC    phi_f(H) + phi_fs(H, ...)        Couette shear stress factor (eq. 43)
- F_FP    phi_fp(H, gamma_x)               Poiseuille shear stress factor (eq. 44)

Grid: four segments whose ends are the closed forms' breakpoints, each with
its own nodes (both ends included), so that no stencil straddles a kink or a
jump: [H0, 3] (H0 = the row's phi_x validity bound, >= 0.5, below which all
factors but phi_f are clamped), [3, 5] (phi_f changes form at z = H/3 = 1,
with a (z-1)^3 ln(z-1) term just above), [5, 7] (phi_s changes form at 5),
all three uniform in H, and [7, H_MAX] uniform in ln H (phi_fs is 0 from 7
on, the rest tends to its limit like exp(-r H) or H^-1.5). A segment's end
node holds the limit of its own branch (evaluated one ulp inside). Values
between nodes: 4-point Lagrange (cubic) interpolation, the stencil shifted
inside the segment at its ends (as :func:`contact.f52`).

Outside [H0, H_MAX) the caller uses the closed forms (nothing is
extrapolated); H < H0 means heavy asperity contact, H >= H_MAX a face lifted
far off the liner.

Error against the closed forms (tests/kernels/test_flow_tables.py: 4e5
log-spaced H in [0.45, 6000] and the segment ends, seven roughness pairs over
gamma = 1/9 .. 9): phi_x 1.1e-9 relative; phi_s 4e-11 of the Couette term
hT/sigma + phi_s it enters; phi_f + phi_fs 8e-9 relative, largest just above
H = 3 (phi_f's (z-1)^3 ln(z-1)), elsewhere below 2e-9; phi_fp 4e-10 absolute
(it crosses zero near H = 0.5). On the EA111 full-load points the results move
by under 1e-10 relative (fmep, films, blow-by, LOC; README).

Layout of a row's table, from its first column c0 (a row of ``par`` in
:mod:`reynolds`): c0 + T_H0: H0 [-]; c0 + T_RD0: 1/step of segment 0 [-];
c0 + T_DATA + N_F k + f: factor f at node k (segment s's nodes from
SEG_OFFSET[s]). WIDTH columns in all.
"""
import math

import taichi as ti

F_PHIX = 0
F_PHIS = 1
F_FC = 2
F_FP = 3
N_F = 4

H_SPLIT = (3.0, 5.0, 7.0)   # segment ends: phi_f's branch, phi_s's branch, phi_fs's cut-off
# H exactly at a segment end takes the branch the closed forms take there (phi_f: z <= 1,
# phi_s: H <= 5, phi_fs: 0 from H = 7 on), so that the table jumps where they jump
SPLIT_LEFT = (True, True, False)
H_MAX = 5000.0              # table end [-]; beyond it the closed forms
SEG_STEPS = (1000, 400, 200, 660)  # intervals per segment: steps ~0.0025, 0.005, 0.01 in H
                                   # (the first from H0 = 0.5), 0.00995 in ln H
SEG_OFFSET = (0, SEG_STEPS[0] + 1, SEG_STEPS[0] + SEG_STEPS[1] + 2,
              SEG_STEPS[0] + SEG_STEPS[1] + SEG_STEPS[2] + 3)
N_NODES = sum(SEG_STEPS) + len(SEG_STEPS)
LN_H3 = math.log(H_SPLIT[2])
RD_LOG = SEG_STEPS[3] / math.log(H_MAX / H_SPLIT[2])   # 1/step of the ln H segment

T_H0 = 0
T_RD0 = 1
T_DATA = 2
WIDTH = T_DATA + N_F * N_NODES

_ULP = 2.0 ** -52   # relative nudge of a segment end node into its own segment


@ti.func
def _segment_node_h(s: ti.template(), j, h0):
    """H [-] of node j of segment s (static) for a row whose table starts at h0.

    A segment's end nodes hold its own branch's limit: the node at a split that the
    closed forms assign to the other side is evaluated one ulp inside this segment."""
    n = SEG_STEPS[s]
    H = 0.0
    if ti.static(s == 0):
        H = h0 + (H_SPLIT[0] - h0) * j / n
    elif ti.static(s < 3):
        H = H_SPLIT[s - 1] + (H_SPLIT[s] - H_SPLIT[s - 1]) * j / n
    else:
        H = H_SPLIT[2] * ti.exp(j / RD_LOG)
    if ti.static(s > 0):
        if j == 0:
            H = H_SPLIT[s - 1]
            if ti.static(SPLIT_LEFT[s - 1]):
                H = H_SPLIT[s - 1] * (1.0 + _ULP)
    if j == n:
        if ti.static(s < 3):
            H = H_SPLIT[s]
            if ti.static(not SPLIT_LEFT[s]):
                H = H_SPLIT[s] * (1.0 - _ULP)
        else:
            H = H_MAX * (1.0 - _ULP)
    return H


@ti.func
def node_h(k, h0):
    """H [-] of table node k (0 <= k < N_NODES, all segments) of a row starting at h0
    (a runtime index, so that a builder inlines its closed forms once)."""
    H = 0.0
    for s in ti.static(range(len(SEG_STEPS))):
        if k >= SEG_OFFSET[s] and k <= SEG_OFFSET[s] + SEG_STEPS[s]:
            H = _segment_node_h(s, k - SEG_OFFSET[s], h0)
    return H


@ti.func
def stencil(r, H, par: ti.template(), c0):
    """Interpolation stencil of row r's table (first column c0) at H [-]:
    Vector(w0, w1, w2, w3, col), col the column of factor 0 at the stencil's first node,
    -1 where H is outside [H0, H_MAX) (then the caller takes the closed forms)."""
    st = ti.Vector([0.0, 0.0, 0.0, 0.0, -1.0])
    h0 = par[r, c0 + T_H0]
    if H >= h0 and H < H_MAX:
        u = 0.0
        off = SEG_OFFSET[3]
        n = SEG_STEPS[3]
        # the splits' own sides (SPLIT_LEFT)
        if H <= H_SPLIT[0]:
            u = (H - h0) * par[r, c0 + T_RD0]
            off = SEG_OFFSET[0]
            n = SEG_STEPS[0]
        elif H <= H_SPLIT[1]:
            u = (H - H_SPLIT[0]) * (SEG_STEPS[1] / (H_SPLIT[1] - H_SPLIT[0]))
            off = SEG_OFFSET[1]
            n = SEG_STEPS[1]
        elif H < H_SPLIT[2]:
            u = (H - H_SPLIT[1]) * (SEG_STEPS[2] / (H_SPLIT[2] - H_SPLIT[1]))
            off = SEG_OFFSET[2]
            n = SEG_STEPS[2]
        else:
            u = (ti.log(H) - LN_H3) * RD_LOG   # the only log: H >= 7, off the crest
        # stencil nodes j .. j+3 around u, shifted inside the segment at its ends
        j = ti.min(ti.max(ti.cast(ti.floor(u), ti.i32) - 1, 0), n - 3)
        t = u - j
        st = ti.Vector([-(t - 1.0) * (t - 2.0) * (t - 3.0) / 6.0,
                        t * (t - 2.0) * (t - 3.0) / 2.0,
                        -t * (t - 1.0) * (t - 3.0) / 2.0,
                        t * (t - 1.0) * (t - 2.0) / 6.0,
                        1.0 * (c0 + T_DATA + N_F * (off + j))])
    return st


@ti.func
def value(r, st, f: ti.template(), par: ti.template()):
    """Factor f [-] of row r interpolated with the stencil ``st`` of :func:`stencil`
    (col >= 0)."""
    c = ti.cast(st[4], ti.i32) + f
    return (st[0] * par[r, c] + st[1] * par[r, c + N_F] + st[2] * par[r, c + 2 * N_F]
            + st[3] * par[r, c + 3 * N_F])
