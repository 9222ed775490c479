"""Warm start of coupled ring-pack cases from a converged nominal case.

From a clean liner the oil on the liner and in the ring pools builds up over
tens of cycles (a slow mode, lambda ~ 0.95 per cycle; :mod:`acceleration`), so a
study sample run cold needs 20-60 cycles. Its nominal case at the same
operating point has already been through that transient: its converged end
state (liner film, every face's pools, gap and film content, the interring gas
pressures) is a much closer start for a sample whose tolerances move the
result by a few per cent.

Only the *start* changes. The cycle-change memory (each face's previous cycle
mean film, the previous cycle's pressure trace, the oil window, Aitken) starts
empty as in a cold start, so a warm case passes the same convergence tests
(cycle_tolerance, oil_tolerance, min_cycles, the period search) over cycles
of its own only.

The state is taken over only where it means the same thing: the sample's
liner grid (origin, spacing, nodes), its face layout, positions, heights and
film nodes, its crank kinematics and labyrinth volumes equal the nominal's
bit for bit (:func:`grid_key`). Otherwise (a study varying a ring height or
the liner node spacing) the case starts cold, and ``GasResult.warm_started``
says so per case. Mapping a film across different grids is not done.

Determinism: the nominal state comes from a batch of the nominal cases alone,
so it is the same numbers for every chunk of a study and on every ``--resume``
(checked there against the SHA-256 the store recorded, :func:`states_sha256`).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WarmState:
    """The converged end state of one case (its own rows of the batch arrays)."""

    key: np.ndarray          # grid_key of the case it came from
    p_state: np.ndarray      # (n_state,) gas state at the cycle end: interring pressures
    #                          [Pa], then the rings' axial rows (kernels/gas_layout.py)
    liner_film: np.ndarray   # (NZ,) liner film on the case's own nodes [m]
    face_state: np.ndarray   # (F, N_FACE_STATE)
    film: np.ndarray         # (F, N_FILM, n) film state of the faces (n own nodes at most)

    def digest(self) -> bytes:
        h = hashlib.sha256()
        for a in (self.key, self.p_state, self.liner_film, self.face_state, self.film):
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        return h.digest()


def grid_key(lube, gas_batch, c: int) -> np.ndarray:
    """What must be equal for a state to carry over to case c: liner grid, face positions,
    heights and film nodes, crank kinematics, labyrinth volume count."""
    from .kernels import gasflow as gf
    from .kernels import reynolds as rs
    from .kernels import ring_pack as rp

    F = lube.face_geom.shape[1]
    rows = slice(c * F, (c + 1) * F)
    return np.concatenate([
        lube.lube[c, [rp.LS_Z0, rp.LS_DZ, rp.LS_NZ]], lube.face_geom[c, :, rp.FG_Z],
        lube.par[rows, rs.P_B], lube.par[rows, rs.P_NODES],
        gas_batch.scalars[c, [gf.CS_CRANK_RADIUS, gf.CS_CONROD, gf.CS_PIN_OFFSET]],
        [float(gas_batch.volumes.shape[1]), float(F)]])


def end_state(lube, gas_batch, p_state: np.ndarray, c: int) -> WarmState:
    """Case c's state after its last cycle (copies)."""
    from .kernels import reynolds as rs

    F = lube.face_geom.shape[1]
    nz = int(lube.liner_nodes[c])
    n = int(lube.par[c * F:(c + 1) * F, rs.P_NODES].max())
    return WarmState(grid_key(lube, gas_batch, c), p_state[c].copy(),
                     lube.liner_film[c, :nz].copy(), lube.face_state[c].copy(),
                     lube.film[c * F:(c + 1) * F, :, :n].copy())


def apply(states, lube, gas_batch, p_state: np.ndarray) -> np.ndarray:
    """Start every case c with states[c] (None: cold) whose grid_key is its own; the
    cycle-change memory stays cold. Returns the (B,) 0/1 array of the cases started warm."""
    from .kernels import ring_pack as rp

    B = p_state.shape[0]
    F = lube.face_geom.shape[1]
    used = np.zeros(B, dtype=np.int32)
    for c, s in enumerate(states or [None] * B):
        if s is None or not np.array_equal(s.key, grid_key(lube, gas_batch, c)):
            continue
        p_state[c] = s.p_state
        nz = s.liner_film.shape[0]
        lube.liner_film[c, :nz] = s.liner_film
        lube.liner_film_start[c, :nz] = s.liner_film
        lube.face_state[c] = s.face_state
        # no memory of the nominal's cycles: eq. 106's change needs cycles of its own
        lube.face_state[c, :, rp.FS_HSUM] = 0.0
        lube.face_state[c, :, rp.FS_HMEAN_PREV] = 0.0
        lube.film[c * F:(c + 1) * F, :, :s.film.shape[2]] = s.film
        used[c] = 1
    return used


def states_sha256(states) -> str:
    """SHA-256 (hex) of a list of warm states (None: no state), for the store."""
    h = hashlib.sha256()
    for s in states:
        h.update(b"none" if s is None else s.digest())
    return h.hexdigest()


def nominal_states(cases, arch: str = "cpu", progress=None):
    """(states, result): the end state of each case run alone to convergence in one batch
    (None where it failed or did not converge: its samples start cold) and its
    ModelResult."""
    from .batch import build_gas_batch
    from .lubrication import build_lube_batch
    from .model import run_model

    gas_batch = build_gas_batch(cases)
    lube = build_lube_batch(cases)
    res = run_model(cases, progress=progress, arch=arch, batch=gas_batch, lube_batch=lube)
    ok = [bool(res.converged[c]) and res.status[c] == "ok" for c in range(len(cases))]
    return [end_state(lube, gas_batch, res.gas.state_end, c) if ok[c] else None
            for c in range(len(cases))], res
