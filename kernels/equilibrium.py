"""Steady radial force equilibrium of one ring face on its oil film and asperities.

Finds the minimum gap h_min [m] of a rigid ring face such that

    W_hd(h_min) + W_ct(h_min) + W_gas = W_load        [N/m, per unit circumference]

with W_hd the film's hydrodynamic load and W_gas the gas pressure on the face
(:mod:`reynolds`, thesis eq. 41 and 25-26) and W_ct the
Greenwood-Tripp asperity load integrated over the whole face (eq. 50 per unit
circumference, :mod:`contact`). Thesis ch. 4.5.3: Newton-Raphson with a
one-sided difference derivative (eq. 20-21), a bisection safeguard and a
per-case damping factor. We iterate on u = ln h_min (the loads vary like
powers of h, so Newton is far better behaved in ln h), keep a bracket
[u_lo, u_hi] from the signs of the residual seen so far (the total force
decreases with the gap), bisect whenever the Newton step leaves the bracket
or the derivative is not negative, and halve the case's damping factor when
a step does not reduce |residual| (restored gradually after good steps).
The Newton residual is f(u) = ln(W/W_load) with W = W_hd + W_ct + W_gas,
nearly linear in ln h for the power-law-like loads (3-6 iterations from a
guess off by a factor 4); convergence: |W - W_load| <= tol_f W_load.

The derivative (our change to the thesis's scheme, which pays a second film
solve per iteration for the difference quotient): from the second iteration
on the secant through the last two iterates,

    f'(u_k) ~ (f(u_k) - f(u_(k-1))) / (u_k - u_(k-1)),

and for the first the slope the last search of the same face ended with
(the full-cycle solver carries it from the previous crank step: the film
changes little over a step), or, where none is at hand (slope0 not
negative: the first step of a run), the one-sided difference
(f(u + du_fd) - f(u)) / du_fd. Each iteration then costs one film solve
instead of two; the secant converges superlinearly (order 1.6) where the
residual is smooth, and the bracket, bisection and damping safeguards and
the convergence criteria are those of the Newton, so the converged gap
differs from the difference-Newton's only within the tolerance.

Full-cycle use: the film of :mod:`reynolds` carries its own time term
(par P_RDT, the content of the previous crank step), so every trial gap gets
the squeeze of the step; the gas pressure on the face, int p_gas dx (par
P_PLEFT / P_PRIGHT split at the crest), joins the carried load (zero for the
steady problem at ambient pressure). Convergence: the force tolerance, or
(thesis eq. 22) a Newton update of ln h below tol_f with a force residual
below FORCE_SANITY, or the bracket narrowed below tol_f (where the film load
is steep or jumps: a starved face floating at the height of the film it
meets, or a face whose gas load exceeds the applied load, which rises to the
search bound h_hi: radial collapse). After max_iter Newton iterations up to
BISECTION_TAIL bisections finish the search.

The friction per unit circumference is the viscous film friction (eq. 43-44)
plus Coulomb asperity friction mu_ct W_ct (eq. 49), along the liner's
direction of motion.

Arrays as in :mod:`reynolds` (``par``, ``prof``, ``film``, ``wk``, ``out``),
plus ``tab`` = :func:`contact.f52_table` and ``res[c, R_*]`` results. The
force function :func:`face_forces` and the solver :func:`equilibrium_face`
are one-case ``@ti.func`` s for reuse by the full-cycle solver (which adds
gas forces and ring tension to W_load, per ring and crank step).
"""
import taichi as ti

from . import contact as ct
from .reynolds import (O_FHD, O_PASSES, O_WGAS, O_WHD, P_B, P_BETA, P_DENS, P_EPRIME, P_MUCT,
                       P_SIGS, P_U, film_shear, film_solve, node_count, profile_at,
                       profile_coefs)


# ---- result columns of res[c, :] ----------------------------------------------
R_HMIN = 0       # minimum oil film thickness h_min [m]
R_WHD = 1        # hydrodynamic load [N/m]
R_WCT = 2        # asperity contact load [N/m]
R_FHD = 3        # viscous friction on the ring along +x [N/m]
R_FCT = 4        # asperity friction on the ring along +x [N/m]
R_FRIC = 5       # total friction on the ring along +x [N/m]
R_ITER = 6       # Newton iterations [-]
R_CONV = 7       # 1.0 when converged, else 0.0
R_PASSES = 8     # active-set passes over all film solves [-]
R_FRES = 9       # relative force residual (W_hd + W_ct - W_load)/W_load [-]
R_DAMP = 10      # final damping factor [-]
R_WGAS = 11      # gas load int p_gas dx on the face [N/m]
R_SLOPE = 12     # last slope estimate d ln W / d ln h_min [-] (carried to the next search)
R_SOLVES = 13    # film solves of the search [-]
N_RES = 14

FORCE_SANITY = 1.0e-2  # largest force residual accepted with the step criterion [-]
BISECTION_TAIL = 64    # bisections allowed after max_iter Newton iterations (halve the
                       # widest bracket, 14 in ln h, below 1e-15)


@ti.func
def contact_load(c, hmin, n, par: ti.template(), prof: ti.template(), tab: ti.template()):
    """Greenwood-Tripp load W_ct [N/m] of row c's face at minimum gap hmin [m].

    Trapezoid rule on n uniform points over the whole face [-b/2, b/2]
    (asperities touch wherever the gap is small, wetted or not).
    """
    b = par[c, P_B]
    w = 0.0
    if par[c, P_DENS] > 0.0 and par[c, P_EPRIME] > 0.0:
        dx = b / (n - 1)
        prc = profile_coefs(c, par)
        for i in range(n):
            x = -0.5 * b + i * dx
            pc = ct.gt_pressure(hmin + profile_at(prc, c, x, prof), par[c, P_SIGS], par[c, P_DENS],
                                par[c, P_BETA], par[c, P_EPRIME], tab)
            wt = 1.0
            if i == 0 or i == n - 1:
                wt = 0.5
            w = w + wt * pc * dx
    return w


@ti.func
def face_forces(c, hmin, par: ti.template(), prof: ti.template(), tab: ti.template(),
                film: ti.template(), wk: ti.template(), out: ti.template(), max_passes):
    """Radial load carried by row c's face at minimum gap hmin [m]: W_hd + W_ct + W_gas [N/m].

    Solves the film (warm start from film[c]) with its friction and writes out[c, O_*].
    """
    w_hd = film_solve(c, hmin, par, prof, film, wk, out, max_passes)
    film_shear(c, hmin, par, prof, wk, out)
    return w_hd + out[c, O_WGAS] + contact_load(c, hmin, node_count(c, par), par, prof, tab)


@ti.func
def _newton_update(u, f, slope, damp, lo, hi, since, width_ref, bisect_only):
    """Next iterate of the safeguarded Newton step u - damp f / slope: Vector(u_new, since,
    width_ref). Bisection of [lo, hi] when the slope is not negative (the total force
    falls with the gap, so a rising chord means a kinked or jumping load), when the step
    leaves the bracket, when three Newton steps did not halve the bracket (a noisy or
    kinked load curve) or in the bisection tail (bisect_only = 1)."""
    n_since = since   # local copies: the arguments stay untouched
    width = width_ref
    u_new = 0.5 * (lo + hi)
    newton_ok = 0
    if slope < 0.0 and bisect_only == 0:
        cand = u - damp * f / slope
        if cand > lo and cand < hi:
            u_new = cand
            newton_ok = 1
    if newton_ok == 1:
        n_since = n_since + 1
        if n_since >= 3 and hi - lo > 0.5 * width:
            u_new = 0.5 * (lo + hi)
            newton_ok = 0
    if newton_ok == 0:
        n_since = 0
        width = hi - lo
    return ti.Vector([u_new, 1.0 * n_since, width])


@ti.func
def equilibrium_face(c, w_load, h_guess, par: ti.template(), prof: ti.template(), tab: ti.template(),
                     film: ti.template(), wk: ti.template(), out: ti.template(), res: ti.template(),
                     tol_f, max_iter, damping, h_lo, h_hi, du_fd, max_passes, slope0):
    """Damped, bracketed secant-Newton on ln h_min for W_hd + W_ct + W_gas = w_load [N/m] of row c.

    h_guess: start [m]; [h_lo, h_hi]: search interval [m]; tol_f: relative
    force tolerance [-]; max_iter: Newton iteration limit, after which up to
    BISECTION_TAIL bisections of the bracket finish the search; damping: initial
    (and largest) damping factor in (0, 1]; du_fd: step in ln h of the
    one-sided difference derivative of the first iteration when slope0 is not
    negative [-]; slope0: d ln W / d ln h_min carried from the last search of
    this face (the full-cycle solver's previous crank step), used for the first
    Newton step when negative; max_passes: active-set pass limit of a film
    solve. Writes res[c, R_*] (R_SLOPE: the last slope estimate, to carry) and
    leaves film, wk, out at the final h_min. Returns the iteration count.
    """
    lo = ti.log(h_lo)
    hi = ti.log(h_hi)
    u = ti.min(ti.max(ti.log(h_guess), lo), hi)
    damp = damping
    passes = 0.0
    solves = 0
    f = 0.0        # residual ln(W/W_load) at u
    w_rel = 0.0    # relative force residual (W - W_load)/W_load at u
    f_old = 0.0    # residual at the previous iterate
    u_old = u      # the previous iterate
    slope = slope0  # d f / d u for the next step (not negative: none yet)
    w_ct = 0.0
    w_ct_u = 0.0   # contact load at u (the fd evaluation overwrites w_ct)
    small_step = 0  # last Newton update of ln h below tol_f
    since = 0       # Newton steps since the last bisection
    bisect_only = 0
    width_ref = hi - lo
    it = 0
    conv = 0
    n = node_count(c, par)
    # One film solve per pass: "base at u" (stage 0) and, only where no slope is at
    # hand (first iteration without a carried slope), "difference point u + du_fd"
    # (stage 1); a single inlined call site keeps the compiled kernel small. Every
    # search ends on a base evaluation, so film, wk and out describe the returned h_min.
    stage = 0
    for k in range(2 * (max_iter + BISECTION_TAIL) + 1):
        x = u
        if stage == 1:
            x = u + du_fd
        # friction only at the converged gap, after the loop
        w_hd = film_solve(c, ti.exp(x), par, prof, film, wk, out, max_passes) + out[c, O_WGAS]
        w_ct = contact_load(c, ti.exp(x), n, par, prof, tab)
        passes = passes + out[c, O_PASSES]
        solves = solves + 1
        # residual ln(W/W_load): loads go like powers of h, so it is nearly
        # linear in u = ln h and Newton converges in a few steps from far away
        # (the floor keeps it finite for an empty film without contact)
        val = ti.log(ti.max(w_hd + w_ct, 1.0e-300 * w_load) / w_load)
        take_step = 0
        if stage == 0:
            f = val
            w_rel = (w_hd + w_ct - w_load) / w_load
            w_ct_u = w_ct
            if k > 0:
                if ti.abs(f) >= ti.abs(f_old):
                    damp = ti.max(0.5 * damp, 0.05)  # overshoot or oscillation: shorten this case's steps
                else:
                    damp = ti.min(2.0 * damp, damping)
            if ti.abs(w_rel) <= tol_f or (small_step == 1 and ti.abs(w_rel) <= FORCE_SANITY):
                # force balance met, or the thesis's criterion (eq. 22): the
                # Newton update of h_min below tol_f relative
                conv = 1
                break
            if hi - lo <= tol_f:
                # the root is bracketed to tol_f relative in h_min: where the film
                # load is steep (a starved face floating at the height of the
                # oil film it meets) or the gas load alone exceeds the applied
                # load (radial collapse to the search bound)
                conv = 1
                break
            if it >= max_iter + BISECTION_TAIL:
                break  # out of iterations without meeting the tolerance
            if it >= max_iter:
                bisect_only = 1  # Newton exhausted: finish by bisection of the bracket
            # the total force falls with the gap: f > 0 means the gap is too small
            if f > 0.0:
                lo = u
            else:
                hi = u
            if it > 0 and u != u_old:
                # secant through the last two iterates: the derivative without the
                # second film solve per iteration (superlinear, order 1.6, where the
                # residual is smooth; the safeguards catch the rest)
                slope = (f - f_old) / (u - u_old)
                take_step = 1
            elif slope < 0.0:
                take_step = 1   # first iteration: the slope carried from the last search
            else:
                stage = 1       # no slope at hand: one-sided difference (eq. 20-21)
        else:
            slope = (val - f) / du_fd
            take_step = 1
        if take_step == 1:
            nu = _newton_update(u, f, slope, damp, lo, hi, since, width_ref, bisect_only)
            since = ti.cast(nu[1], ti.i32)
            width_ref = nu[2]
            f_old = f
            u_old = u
            small_step = 0
            if ti.abs(nu[0] - u) <= tol_f:
                small_step = 1
            u = nu[0]
            it = it + 1
            stage = 0
    w_ct = w_ct_u
    hmin = ti.min(ti.max(ti.exp(u), h_lo), h_hi)   # exp(ln h) may round past a bound
    film_shear(c, hmin, par, prof, wk, out)
    sgn = 1.0
    if par[c, P_U] < 0.0:
        sgn = -1.0
    if par[c, P_U] == 0.0:
        sgn = 0.0
    f_ct = sgn * par[c, P_MUCT] * w_ct
    res[c, R_HMIN] = hmin
    res[c, R_WHD] = out[c, O_WHD]
    res[c, R_WCT] = w_ct
    res[c, R_FHD] = out[c, O_FHD]
    res[c, R_FCT] = f_ct
    res[c, R_FRIC] = out[c, O_FHD] + f_ct
    res[c, R_ITER] = 1.0 * it
    res[c, R_CONV] = 1.0 * conv
    res[c, R_PASSES] = passes
    res[c, R_FRES] = w_rel
    res[c, R_DAMP] = damp
    res[c, R_WGAS] = out[c, O_WGAS]
    res[c, R_SLOPE] = slope
    res[c, R_SOLVES] = 1.0 * solves
    return it


@ti.kernel
def solve_equilibrium(w_load: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      h_guess: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      tab: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      film: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      wk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      res: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      tol_f: ti.f64, max_iter: ti.i32, damping: ti.f64, h_lo: ti.f64, h_hi: ti.f64,
                      du_fd: ti.f64, max_passes: ti.i32,
                      slope0: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """Batch entry: equilibrium h_min of every row c for its load w_load[c] [N/m], the first
    Newton step from the slope slope0[c] (d ln W / d ln h_min) where negative, else from a
    one-sided difference."""
    for c in range(w_load.shape[0]):
        equilibrium_face(c, w_load[c], h_guess[c], par, prof, tab, film, wk, out, res,
                         tol_f, max_iter, damping, h_lo, h_hi, du_fd, max_passes, slope0[c])


@ti.kernel
def eval_face_forces(hmin: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     par: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     prof: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     tab: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     film: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     wk: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     w_total: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     max_passes: ti.i32):
    """Batch entry: total load W_hd + W_ct + W_gas [N/m] of every row at given hmin[c] [m]."""
    for c in range(hmin.shape[0]):
        w_total[c] = face_forces(c, hmin[c], par, prof, tab, film, wk, out, max_passes)
