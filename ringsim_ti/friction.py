"""Ring-face traces -> per-ring results: films, forces, friction and fmep [thesis ch. 7.1].

Faces are summed into their ring (an oil ring's two rails): forces add
(per unit circumference x pi D), the minimum film is the smaller of the
rails', inlet/outlet positions are the first face's, and the film a ring
leaves is that of its face that passes last (the upper rail on the
down-stroke).

Friction mean effective pressure of ring i over the cycle (eq. 134-137
applied to the friction work): fmep_i = -(1/V_d) sum_steps F_i ds, with
F_i the friction force on the ring along the piston axis at a crank step and
ds the piston's travel (positive towards the crank) since the step before,
over which that step's films run at the mean sliding speed ds/dt (kernels/
ring_pack.py); V_d the displacement of one cylinder.
The HD / CT split uses the viscous and the asperity friction separately.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .batch import case_column
from .case import Case
from .kernels import ring_pack as rp
from .kernels.equilibrium import FORCE_SANITY


@dataclass
class LubeResult:
    ring_names: list[str]
    face_names: list[str]
    moft: np.ndarray              # (B, R, n) m
    moft_min: np.ndarray          # (B, R) m, smallest film of the cycle (of any cycle of a limit cycle)
    f_friction_hd: np.ndarray     # (B, R, n) N, along the piston axis (+ towards the crank)
    f_friction_ct: np.ndarray     # (B, R, n) N
    f_hd: np.ndarray              # (B, R, n) N radial
    f_ct: np.ndarray              # (B, R, n) N radial
    f_gas: np.ndarray             # (B, R, n) N radial, net towards the liner
    f_tension: np.ndarray         # (B, R, n) N radial pretension
    x_inlet: np.ndarray           # (B, R, n) m from the face centre (+ towards the crank)
    x_outlet: np.ndarray          # (B, R, n) m
    oil_film_left: np.ndarray     # (B, R, n) m
    fmep_hd: np.ndarray           # (B, R) Pa
    fmep_ct: np.ndarray           # (B, R) Pa
    fmep: np.ndarray              # (B, R) Pa
    newton_iterations_mean: np.ndarray   # (B,) per face and step
    newton_iterations_max: np.ndarray    # (B,)
    film_passes_mean: np.ndarray  # (B,) active-set passes per face and step
    film_passes_max: np.ndarray   # (B,)
    film_solves_mean: np.ndarray  # (B,) film solves of the equilibrium search per face and step
    moft_change: np.ndarray       # (B,) last cycle's relative change of the minimum films
    liner_film: np.ndarray        # (B, NZ) m at the end of the last cycle
    liner_film_start: np.ndarray  # (B, NZ) m the run started from
    liner_z: np.ndarray           # (B, NZ) m, NaN beyond a case's own grid
    face_trace: np.ndarray        # (B, F, N_TRACE, n) raw face traces
    oil_trace: np.ndarray         # (B, N_OIL_TRACE, n) raw per-case oil traces
    oil_totals: np.ndarray        # (B, N_LUBE_TOTALS), the oil terms per cycle (period mean)
    pools: np.ndarray             # (B, F, 2) oil pools at the faces' top and bottom edges [m^2]
    unbalanced_fraction: np.ndarray  # (B,) share of face-steps whose radial force residual > 1 %
    period: np.ndarray            # (B,) cycles of the limit cycle the totals are the mean of


def piston_velocity(cases: list[Case], crank_deg: np.ndarray) -> np.ndarray:
    """Piston velocity [m/s] (B, n) from the kinematics kernel (eq. 1, exact derivative)."""
    return piston_motion(cases, crank_deg)[:, :, 1]


def piston_motion(cases: list[Case], crank_deg: np.ndarray) -> np.ndarray:
    """Piston displacement from TDC [m], velocity [m/s] and acceleration [m/s^2], all
    positive towards the crank, as (B, n, 3) from the kinematics kernel (eq. 1)."""
    from .kernels.kinematics import piston_motion_batch

    B = len(cases)
    out = np.zeros((B, crank_deg.size, 3))
    def col(f):
        return case_column(cases, f)

    piston_motion_batch(np.ascontiguousarray(crank_deg, dtype=np.float64),
                        col(lambda c: c.engine.stroke / 2), col(lambda c: c.engine.conrod_length),
                        col(lambda c: c.engine.pin_offset),
                        col(lambda c: c.operating.speed * 2 * math.pi / 60), out)
    return out


def lube_result_from_traces(cases, lube, face_trace, oil_trace, lube_totals, crank,
                            h_lowest, period) -> LubeResult:
    """Per-ring results from the face traces; h_lowest (B, F, n): each face's lowest film
    over a limit cycle's cycles; period (B,) its cycles (0: not periodic)."""
    names = cases[0].ring_names
    R = len(names)
    B, F, _, n = face_trace.shape
    circ = lube.face_geom[:, :, rp.FG_CIRCUMFERENCE][:, :, None]       # (B, F, 1)
    ring_of = np.array(lube.face_ring)
    # face -> ring summation matrix
    S = np.zeros((R, F))
    S[ring_of, np.arange(F)] = 1.0

    def ring_sum(col):
        return np.einsum("rf,bfn->brn", S, face_trace[:, :, col, :] * circ)

    moft = np.full((B, R, n), np.inf)
    moft_min = np.full((B, R), np.inf)
    for f in range(F):     # a ring's film is the smaller of its faces' (rails)
        r = ring_of[f]
        moft[:, r] = np.minimum(moft[:, r], face_trace[:, f, rp.TR_HMIN])
        moft_min[:, r] = np.minimum(moft_min[:, r], h_lowest[:, f].min(axis=1))
    first = np.array([int(np.flatnonzero(ring_of == r)[0]) for r in range(R)])
    last = np.array([int(np.flatnonzero(ring_of == r)[-1]) for r in range(R)])
    motion = piston_motion(cases, crank)
    v = motion[:, :, 1]                                                  # (B, n)
    down = (v > 0)[:, None, :]
    film_first = face_trace[:, first, rp.TR_FILM]
    film_last = face_trace[:, last, rp.TR_FILM]
    # down-stroke: the upper face passes a liner point last
    film_left = np.where(down, film_first, film_last)
    f_fr_hd = ring_sum(rp.TR_FHD)
    f_fr_ct = ring_sum(rp.TR_FCT)
    # the friction of a step acts over the piston's travel since the last step (the films
    # see the step's mean sliding speed): work = -sum F ds
    s = motion[:, :, 0]
    ds = s - np.roll(s, 1, axis=1)                                       # (B, n) [m]
    v_d = np.array([math.pi / 4 * c.engine.bore ** 2 * c.engine.stroke for c in cases])
    work_hd = -np.einsum("brn,bn->br", f_fr_hd, ds)
    work_ct = -np.einsum("brn,bn->br", f_fr_ct, ds)
    iters = face_trace[:, :, rp.TR_ITER]
    passes = face_trace[:, :, rp.TR_PASSES]
    return LubeResult(
        ring_names=names, face_names=lube.face_names, moft=moft, moft_min=moft_min,
        f_friction_hd=f_fr_hd, f_friction_ct=f_fr_ct,
        f_hd=ring_sum(rp.TR_WHD), f_ct=ring_sum(rp.TR_WCT),
        f_gas=ring_sum(rp.TR_WBACK) - ring_sum(rp.TR_WGAS_FACE),
        f_tension=ring_sum(rp.TR_WTENSION),
        x_inlet=face_trace[:, first, rp.TR_XIN], x_outlet=face_trace[:, first, rp.TR_XOUT],
        oil_film_left=film_left,
        fmep_hd=work_hd / v_d[:, None], fmep_ct=work_ct / v_d[:, None],
        fmep=(work_hd + work_ct) / v_d[:, None],
        newton_iterations_mean=iters.mean(axis=(1, 2)), newton_iterations_max=iters.max(axis=(1, 2)),
        film_passes_mean=passes.mean(axis=(1, 2)), film_passes_max=passes.max(axis=(1, 2)),
        film_solves_mean=face_trace[:, :, rp.TR_SOLVES].mean(axis=(1, 2)),
        moft_change=lube_totals[:, rp.LT_CHANGE].copy(), liner_film=lube.liner_film.copy(),
        liner_film_start=lube.liner_film_start,
        liner_z=lube.liner_z, face_trace=face_trace, oil_trace=oil_trace,
        oil_totals=lube_totals.copy(),
        pools=lube.face_state[:, :, [rp.FS_POOL_TOP, rp.FS_POOL_BOTTOM]].copy(),
        unbalanced_fraction=(force_residual(face_trace) > FORCE_SANITY).mean(axis=(1, 2)),
        period=np.maximum(period, 1))


def force_residual(face_trace: np.ndarray) -> np.ndarray:
    """|carried - applied| / applied radial load of every face and step (B, F, n) [-]."""
    load = face_trace[:, :, rp.TR_WTENSION] + face_trace[:, :, rp.TR_WBACK]
    carried = (face_trace[:, :, rp.TR_WHD] + face_trace[:, :, rp.TR_WCT]
               + face_trace[:, :, rp.TR_WGAS_FACE])
    # a case that failed early has unset (zero) steps: no residual there
    return np.divide(np.abs(carried - load), load, out=np.zeros_like(load), where=load > 0)
