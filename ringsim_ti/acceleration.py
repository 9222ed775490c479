"""Acceleration of the coupled ring pack's slow oil transient towards its periodic state.

From a clean liner above the oil ring the oil between the rings builds up over many
cycles: what a cycle adds to the oil held falls off like lambda^k with lambda ~ 0.95
per cycle on the EA111 (a time constant of ~20 cycles), while the films and pressures
settle in a few. Run as is, a coupled case needs 100-200 cycles to meet its oil
balance tolerance (``numerics.oil_tolerance``).

Aitken's extrapolation of that one geometric mode: once the cycle-to-cycle changes of
the oil held, d_k = H_k - H_(k-1), have decayed at a steady ratio lambda = d_k /
d_(k-1) for three cycles (within STEADY of each other, MIN_RATIO < lambda < MAX_RATIO),
the liner film and the pools are moved on to where the mode ends,

    x <- x_k + (x_k - x_(k-1)) lambda / (1 - lambda),

node by node and pool by pool (clipped at zero), the rest of the state (films, gaps,
pressures) left to adapt in the next cycles. It only changes where a cycle starts:
every cycle still conserves oil exactly, and a case is converged only by cycles run
after the last extrapolation that pass every convergence test. Per case, vectorised
over cases; ``numerics.oil_acceleration = "off"`` runs the plain cycles.
"""
from __future__ import annotations

import numpy as np

MIN_RATIO = 0.5     # slower modes than this only are worth extrapolating [-]
MAX_RATIO = 0.99    # beyond: the extrapolation factor lambda/(1 - lambda) exceeds 99
STEADY = 0.02       # largest change of lambda over the last two cycles [-]
REST = 4            # plain cycles after an extrapolation before the next one


class OilAitken:
    """Extrapolation of the liner film and the pools of the cases that opt in."""

    def __init__(self, enabled: np.ndarray, lube):
        from .kernels import ring_pack as rp

        self._rp = rp
        self.enabled = np.asarray(enabled, dtype=bool)
        self.lube = lube
        B = self.enabled.size
        self._held = np.full((3, B), np.nan)      # oil held after the last three cycles
        self._liner = lube.liner_film.copy()      # state after the previous cycle
        self._pools = self._pool_view().copy()
        self._since = np.zeros(B, dtype=np.int64)  # cycles since the last extrapolation
        self._lam = np.full(B, np.nan)            # ratio of the last two changes of oil held
        self.jumps = np.zeros(B, dtype=np.int64)

    def _pool_view(self):
        rp = self._rp
        return self.lube.face_state[:, :, [rp.FS_POOL_TOP, rp.FS_POOL_BOTTOM]]

    def push(self, run_now: np.ndarray, lube_totals: np.ndarray) -> np.ndarray:
        """After a cycle of the cases run_now: extrapolate where the oil mode is steady.
        Returns the (B,) mask of the cases moved."""
        rp = self._rp
        sel = np.asarray(run_now, dtype=bool)
        self._held[:, sel] = np.roll(self._held[:, sel], -1, axis=0)
        self._held[2, sel] = lube_totals[sel, rp.LT_OIL_HELD_END]
        self._since[sel] += 1
        d1 = self._held[2] - self._held[1]
        d0 = self._held[1] - self._held[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = d1 / d0
        lam_prev = self._lam
        steady = (np.abs(lam - lam_prev) < STEADY) & (lam > MIN_RATIO) & (lam < MAX_RATIO)
        move = sel & self.enabled & steady & (self._since >= REST) & np.isfinite(lam)
        self._lam = np.where(sel, lam, lam_prev)
        pools_now = self._pool_view()
        if move.any():
            factor = (lam / (1.0 - lam))[move]
            liner = self.lube.liner_film
            liner[move] = np.maximum(liner[move] + factor[:, None]
                                     * (liner[move] - self._liner[move]), 0.0)
            pools = np.maximum(pools_now[move] + factor[:, None, None]
                               * (pools_now[move] - self._pools[move]), 0.0)
            fs = self.lube.face_state
            fs[np.ix_(np.flatnonzero(move), np.arange(fs.shape[1]),
                      [rp.FS_POOL_TOP, rp.FS_POOL_BOTTOM])] = pools
            self._since[move] = 0
            self._held[:, move] = np.nan
            self.jumps[move] += 1
            pools_now = self._pool_view()
        self._liner[sel] = self.lube.liner_film[sel]
        self._pools[sel] = pools_now[sel]
        return move
