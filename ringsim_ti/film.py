"""Steady film of one ring face: the ``ringsim film`` calculator.

:func:`solve_film` finds the minimum oil film thickness (moft) of a rigid
barrel-faced ring (offset parabola, thesis eq. 23) sliding on the liner under
a radial load per unit circumference, from the film (average Reynolds
equation with mass-conserving JFO cavitation, the film solve of the coupled
ring pack without its time term: :mod:`ringsim_ti.kernels.reynolds`) and
Greenwood-Tripp asperity contact, for one case or many at once (NumPy
broadcasting; one kernel launch for the whole batch). All quantities SI.

The oil film on the liner ahead of the ring (``oil_film``) arrives at the
liner's speed, so the ring can take at most U h_oil: a starved ring takes
all of it and leaves exactly that film behind (inflow = outflow), a flooded
one takes what its full film carries and the rest stays ahead of it.

Conventions: x is measured from the ring centre; the liner slides at
``speed`` along +x relative to the ring (negative: along -x), so the leading
edge is at x = -b/2 for positive speed. Friction is the force on the ring
along +x (same sign as the speed). The gas pressures at the face edges
(``p_left`` at x = -b/2, ``p_right`` at +b/2; they also fill the partial
film on their side of the crest) are 0 (gauge) unless given.
"""
from __future__ import annotations

import json
import math

import numpy as np

# Thesis Tables 16-17 (worn cylinder liner against the worn EA111 ring pack):
# composite Greenwood-Tripp inputs from Table 17 with the asperity density's
# exponent corrected (printed 37.50e-9 m^-2; the areal summit density Sds of
# Tables 6 and 8 is ~0.036-0.039 per um^2 = 3.6e10-3.9e10 m^-2), rms
# roughness from Table 16 (liner 0.31 um, rings 0.44 um), Peklenik numbers of
# the worn liner (Table 6, 1.21) and worn compression ring (Table 8, 2.70;
# all three rings scanned alike), E' from Table 17 (= eq. 47 of Table 16's
# E, nu), friction coefficient c_f = 0.2 (Table 17). Surface 1 is the liner.
PAIRS = {
    "CR": dict(sigma1=0.31e-6, sigma2=0.44e-6, gamma1=1.21, gamma2=2.70, sigma_s=0.54e-6,
               density=37.50e9, beta=5.38e-7, e_prime=77e9, mu_ct=0.2),
    "SR": dict(sigma1=0.31e-6, sigma2=0.44e-6, gamma1=1.21, gamma2=2.70, sigma_s=0.54e-6,
               density=37.50e9, beta=5.38e-7, e_prime=55e9, mu_ct=0.2),
    "OCR": dict(sigma1=0.31e-6, sigma2=0.44e-6, gamma1=1.21, gamma2=2.70, sigma_s=0.54e-6,
                density=37.50e9, beta=5.38e-7, e_prime=77e9, mu_ct=0.2),
}
DEFAULT_PAIR = "CR"
PAIR_KEYS = ("sigma1", "sigma2", "gamma1", "gamma2", "sigma_s", "density", "beta", "e_prime", "mu_ct")

RESULT_KEYS = ("moft", "x_inlet", "x_outlet", "load_hd", "load_ct", "load_gas", "friction",
               "flux_in", "flux_out", "film_left")
UNITS = {"moft": "m", "x_inlet": "m", "x_outlet": "m", "load_hd": "N/m", "load_ct": "N/m",
         "load_gas": "N/m", "friction": "N/m", "flux_in": "m^2/s", "flux_out": "m^2/s",
         "film_left": "m", "iterations": "-", "passes": "-", "converged": "-", "residual": "-"}

_FLOODED = 1.0  # oil film [m] standing for "flooded": far above any gap at the leading edge


def _check(name, value, *, positive=True, allow_zero=False, finite=True):
    """Validate an array of inputs; raise ValueError naming the option, value and range."""
    arr = np.asarray(value, dtype=np.float64)
    bad = ~np.isfinite(arr) if finite else np.isnan(arr)
    if positive:
        bad |= (arr < 0.0) if allow_zero else (arr <= 0.0)
    if np.any(bad):
        v = arr[bad].flat[0] if arr.ndim else float(arr)
        rng = "finite and >= 0" if allow_zero else "finite and > 0"
        if not positive:
            rng = "finite"
        raise ValueError(f"{name} = {v!r} is out of range (allowed: {rng})")
    return arr


def set_pair_columns(par: np.ndarray, pair: dict) -> None:
    """Rough-face columns of the film kernels' ``par`` rows from a surface pair (keys as
    PAIRS: roughnesses [m], Peklenik gammas, summit sigma [m], density [1/m^2], summit
    radius beta [m], composite modulus [Pa], asperity friction coefficient)."""
    from .kernels import reynolds as rs

    par[:, rs.P_ROUGH] = 1.0
    for col, key in ((rs.P_SIG1, "sigma1"), (rs.P_SIG2, "sigma2"), (rs.P_GAM1, "gamma1"),
                     (rs.P_GAM2, "gamma2"), (rs.P_SIGS, "sigma_s"), (rs.P_DENS, "density"),
                     (rs.P_BETA, "beta"), (rs.P_EPRIME, "e_prime"), (rs.P_MUCT, "mu_ct")):
        par[:, col] = pair[key]


def _pair_params(pair):
    if isinstance(pair, str):
        if pair not in PAIRS:
            raise ValueError(f"pair = {pair!r} is unknown (allowed: {', '.join(sorted(PAIRS))})")
        pair = PAIRS[pair]
    missing = [k for k in PAIR_KEYS if k not in pair]
    if missing:
        raise ValueError(f"pair is missing {', '.join(missing)} (needs {', '.join(PAIR_KEYS)})")
    out = {}
    for k in PAIR_KEYS:
        out[k] = _check(f"pair[{k!r}]", pair[k], allow_zero=(k in ("density", "mu_ct")))
    return out


def solve_film(ring_height, crown_height, speed, load, viscosity, offset=0.0, oil_film=None,
               smooth=False, pair=None, nodes=201, *, p_left=0.0, p_right=0.0,
               max_passes=None, force_tol=1e-9, max_iter=60, damping=1.0,
               h_bounds=(1e-10, 1e-3), h_guess=None):
    """Equilibrium film of a barrel-faced ring face, one case or a broadcast batch.

    ring_height b [m] > 0, crown_height C [m] > 0, offset o [m] with |o| < b/2,
    speed U [m/s] != 0 (liner relative to ring, along +x), load W [N/m] > 0
    (radial load per unit circumference), viscosity [Pa s] > 0, oil_film
    [m] > 0 on the liner ahead of the ring (None: flooded). smooth=True:
    smooth surfaces (no flow factors, no contact); otherwise ``pair`` (a name
    in PAIRS or a dict with PAIR_KEYS; None: the thesis's liner + CR) gives
    Patir-Cheng flow factors and Greenwood-Tripp contact. nodes: film grid
    points. p_left, p_right [Pa]: gas pressures at the edges x = -b/2, +b/2.
    Solver settings: max_passes (active-set passes per film solve; default
    2 nodes + 20, enough for any cold start), force_tol (relative force
    balance), max_iter, damping, h_bounds [m] (search interval of the moft),
    h_guess [m] (default: rigid-cylinder estimate 2.45 eta U R / W,
    R = (b/2 + |o|)^2 / (2 C)).

    Returns a dict of arrays (0-d for scalar input): moft, x_inlet, x_outlet
    (where the full film starts and ends), load_hd, load_ct, load_gas,
    friction, flux_in, flux_out (oil flux through the leading and trailing
    edge [m^2/s]), film_left [SI], iterations, passes, converged (bool),
    residual (relative force residual).
    """
    from .kernels import contact, equilibrium, reynolds as rs
    from .runtime import init_taichi

    b = _check("ring_height", ring_height)
    C = _check("crown_height", crown_height)
    o = _check("offset", offset, positive=False)
    U = _check("speed", speed, positive=False)
    if np.any(U == 0.0):
        raise ValueError("speed = 0.0 is out of range (allowed: finite and non-zero; "
                         "a steady film needs sliding)")
    W = _check("load", load)
    eta = _check("viscosity", viscosity)
    h_oil = _FLOODED if oil_film is None else _check("oil_film", oil_film)
    pl = _check("p_left", p_left, positive=False)
    pr = _check("p_right", p_right, positive=False)
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or not 11 <= nodes <= 100001:
        raise ValueError(f"nodes = {nodes!r} is out of range (allowed: integer 11..100001)")
    nodes = int(nodes)
    b, C, o, U, W, eta, h_oil, pl, pr = np.broadcast_arrays(b, C, o, U, W, eta, h_oil, pl, pr)
    shape = b.shape
    if np.any(np.abs(o) >= 0.5 * b):
        v = o[np.abs(o) >= 0.5 * b].flat[0]
        raise ValueError(f"offset = {v!r} is out of range (allowed: |offset| < ring_height/2)")
    h_lo, h_hi = (float(h_bounds[0]), float(h_bounds[1]))
    if not (0.0 < h_lo < h_hi and math.isfinite(h_hi)):
        raise ValueError(f"h_bounds = {h_bounds!r} is out of range (allowed: 0 < lo < hi, finite)")

    B = int(np.prod(shape)) if shape else 1
    par = np.zeros((B, rs.N_PAR))
    par[:, rs.P_B] = b.ravel()
    par[:, rs.P_CROWN] = C.ravel()
    par[:, rs.P_OFFSET] = o.ravel()
    par[:, rs.P_PROFILE] = 0.0
    par[:, rs.P_U] = U.ravel()
    par[:, rs.P_ETA] = eta.ravel()
    par[:, rs.P_PLEFT] = pl.ravel()
    par[:, rs.P_PRIGHT] = pr.ravel()
    par[:, rs.P_SUPPLY] = np.abs(U.ravel()) * h_oil.ravel()   # the liner film arrives at U
    par[:, rs.P_RDT] = 0.0                                    # steady
    par[:, rs.P_NODES] = nodes
    if smooth:
        if pair is not None:
            raise ValueError("smooth=True and pair are exclusive (smooth surfaces have no roughness)")
        # flow factors off, no contact; roughness entries kept finite and unused
        par[:, [rs.P_SIG1, rs.P_SIG2, rs.P_GAM1, rs.P_GAM2, rs.P_SIGS, rs.P_BETA]] = 1.0
    else:
        set_pair_columns(par, _pair_params(DEFAULT_PAIR if pair is None else pair))
    if h_guess is None:
        R = (0.5 * b + np.abs(o)) ** 2 / (2.0 * C)
        hg = 2.45 * eta * np.abs(U) * R / W
    else:
        hg = _check("h_guess", h_guess) * np.ones(shape)
    hg = np.clip(hg.ravel(), h_lo, h_hi).astype(np.float64)
    if max_passes is None:
        max_passes = rs.max_passes(nodes)
    if isinstance(max_passes, bool) or not isinstance(max_passes, (int, np.integer)) \
            or max_passes < 1:
        raise ValueError(f"max_passes = {max_passes!r} is out of range (allowed: integer >= 1)")

    init_taichi()
    prof = np.zeros((B, 2))
    film_state = np.zeros((B, rs.N_FILM, nodes))
    film_state[:, rs.FILM_FULL] = 1.0     # cold start from a flooded film: few passes
    wk = np.zeros((B, rs.N_WK, nodes))
    out = np.zeros((B, rs.N_OUT))
    res = np.zeros((B, equilibrium.N_RES))
    equilibrium.solve_equilibrium(np.ascontiguousarray(W.ravel(), dtype=np.float64), hg, par, prof,
                                  contact.f52_table(), film_state, wk, out, res, float(force_tol),
                                  int(max_iter), float(damping), h_lo, h_hi, 1e-5, int(max_passes),
                                  np.zeros(B))   # no carried slope: a difference quotient first
    E = equilibrium
    result = {
        "moft": res[:, E.R_HMIN], "x_inlet": out[:, rs.O_XIN], "x_outlet": out[:, rs.O_XOUT],
        "load_hd": res[:, E.R_WHD], "load_ct": res[:, E.R_WCT], "load_gas": res[:, E.R_WGAS],
        "friction": res[:, E.R_FRIC], "flux_in": out[:, rs.O_QIN], "flux_out": out[:, rs.O_QOUT],
        "film_left": out[:, rs.O_FILM], "iterations": res[:, E.R_ITER].astype(np.int64),
        "passes": res[:, E.R_PASSES].astype(np.int64), "converged": res[:, E.R_CONV] > 0.5,
        "residual": res[:, E.R_FRES],
    }
    return {k: v.reshape(shape).copy() for k, v in result.items()}


def add_film_parser(subparsers):
    """Register the ``film`` subcommand on an argparse subparsers object; returns its parser."""
    ap = subparsers.add_parser(
        "film", help="steady oil film of one ring face (moft, loads, friction, film left)",
        description="Minimum oil film thickness of a barrel-faced ring face under a radial load "
                    "(average Reynolds equation with mass-conserving JFO cavitation, "
                    "Greenwood-Tripp contact). SI units.")
    ap.add_argument("--ring-height", type=float, required=True, metavar="M", help="axial ring height b [m]")
    ap.add_argument("--crown-height", type=float, required=True, metavar="M", help="crown height C [m]")
    ap.add_argument("--offset", type=float, default=0.0, metavar="M", help="parabola offset o [m] (default 0)")
    ap.add_argument("--speed", type=float, required=True, metavar="M_PER_S",
                    help="liner speed relative to the ring [m/s] (sign: direction along +x)")
    ap.add_argument("--load", type=float, required=True, metavar="N_PER_M",
                    help="radial load per unit circumference [N/m]")
    ap.add_argument("--viscosity", type=float, required=True, metavar="PA_S", help="dynamic viscosity [Pa s]")
    ap.add_argument("--oil-film", type=float, default=None, metavar="M",
                    help="oil film on the liner ahead of the ring [m] (default: flooded)")
    ap.add_argument("--p-left", type=float, default=0.0, metavar="PA",
                    help="gas pressure at the x = -b/2 edge [Pa] (default 0)")
    ap.add_argument("--p-right", type=float, default=0.0, metavar="PA",
                    help="gas pressure at the x = +b/2 edge [Pa] (default 0)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--smooth", action="store_true", help="smooth surfaces: no flow factors, no contact")
    g.add_argument("--pair", choices=sorted(PAIRS), default=None,
                   help=f"surface pair of thesis Tables 16-17 (default {DEFAULT_PAIR})")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--nodes", type=int, default=201, metavar="N", help="film grid points (default 201)")
    ap.set_defaults(func=run_film)
    return ap


def run_film(args) -> int:
    """Run the ``film`` subcommand: solve, print a table (or JSON); exit status 0, 1 if unconverged."""
    from .compile_notice import announce_film_if_cold, mark_compiled

    stamp = announce_film_if_cold()
    r = solve_film(args.ring_height, args.crown_height, args.speed, args.load, args.viscosity,
                   offset=args.offset, oil_film=args.oil_film, smooth=args.smooth,
                   pair=None if args.smooth else (args.pair or DEFAULT_PAIR), nodes=args.nodes,
                   p_left=args.p_left, p_right=args.p_right)
    mark_compiled(stamp)
    vals = {k: float(r[k]) for k in RESULT_KEYS}
    if args.json:
        doc = dict(vals)
        doc.update(iterations=int(r["iterations"]), passes=int(r["passes"]),
                   converged=bool(r["converged"]), residual=float(r["residual"]))
        print(json.dumps(doc))
    else:
        rows = [(k, f"{vals[k]:.6g}", UNITS[k]) for k in RESULT_KEYS]
        rows += [("iterations", str(int(r["iterations"])), "-"),
                 ("converged", "yes" if bool(r["converged"]) else "NO", "-")]
        w = max(len(k) for k, _, _ in rows)
        print(f"{'quantity':<{w}}  {'value':>12}  unit")
        for k, v, u in rows:
            print(f"{k:<{w}}  {v:>12}  {u}")
    return 0 if bool(r["converged"]) else 1
