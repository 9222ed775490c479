"""Cycle convergence to a limit cycle of k engine cycles, and its period average.

The coupled ring pack does not always settle to a cycle that repeats itself.
A starved ring near a dead centre can land on one of two film equilibria, and
the oil it leaves there decides what it meets next time. The pack then repeats
every 2, 3 or more cycles, often to 1e-9 (measured on the EA111 full-load
points: periods 2, 3, 4 and 5). Eq. 106 on consecutive cycles never passes for
such a case, yet its state is periodic.

A case is periodic with period k when each of its last k cycles repeats the
cycle k before it to the cycle tolerance. The test on each pair is the one
used for k = 1: the interring pressure traces differ by at most ``tol`` times
their peak, and every face's cycle geometric-mean minimum film by at most
``tol`` relative. It needs 2k cycles. The smallest such k is taken, up to
``numerics.max_period``.

The outputs of a periodic case are the mean over its k cycles. The crank-angle
traces are averaged step by step, like the 100-cycle mean of a measured
pressure trace, so cycle sums such as fmep, blow-by mass and oil consumption
are the exact means over the period. The per-cycle oil and gas totals are
averaged too. The flank-seating indicator and the end state of the run (films,
pools, pressures) are the last cycle's.

Vectorised over cases: one buffer row per case and cycle, no loop over cases.
"""
from __future__ import annotations

import numpy as np


class CycleWindow:
    """The last ``k_max`` cycles of every case (index 0 = the newest cycle).

    p_trace: the live (B, V, n) interring pressure trace the kernels write each
    cycle; h_log: a function returning the (B, F) log of each face's cycle
    geometric-mean film after a cycle (None: gas flow alone); averaged: live
    arrays (B, ...) averaged over the period, each with the columns of its last
    axis to average (None: all)."""

    def __init__(self, k_max: int, p_trace: np.ndarray, h_log=None, averaged=()):
        self.k_max = int(k_max)
        self.p_trace = p_trace
        self.h_log = h_log
        self.averaged = list(averaged)
        depth = self.k_max + 1          # the change over k needs cycle n - k
        B = p_trace.shape[0]
        self._p = np.zeros((depth,) + p_trace.shape)
        self._h = None
        self._avg = [np.zeros((self.k_max,) + a.shape) for a, _ in self.averaged]
        # change[j, c, k]: change over k cycles of case c at its (n - j)-th cycle
        self._change = np.full((self.k_max, B, self.k_max + 1), np.inf)

    def push(self, run_now: np.ndarray, cycles: np.ndarray, change_1: np.ndarray) -> None:
        """Record the cycle just computed by the cases run_now (their count ``cycles``
        already includes it); change_1: the kernels' cycle-to-cycle change."""
        sel = np.flatnonzero(run_now)
        if sel.size == 0:
            return
        self._p[1:, sel] = self._p[:-1, sel]
        self._p[0, sel] = self.p_trace[sel]
        if self.h_log is not None:
            h = self.h_log()
            if self._h is None:
                self._h = np.zeros((self._p.shape[0],) + h.shape)
            self._h[1:, sel] = self._h[:-1, sel]
            self._h[0, sel] = h[sel]
        for buf, (live, _) in zip(self._avg, self.averaged):
            buf[1:, sel] = buf[:-1, sel]
            buf[0, sel] = live[sel]
        self._change[1:, sel] = self._change[:-1, sel]
        self._change[0, sel] = np.inf
        self._change[0, sel, 1] = change_1[sel]
        peak = np.maximum(np.abs(self._p[0, sel]).max(axis=(1, 2)), 1.0)
        for k in range(2, self.k_max + 1):
            ok = cycles[sel] > k
            rows = sel[ok]
            if rows.size == 0:
                continue
            gas = np.abs(self._p[0, rows] - self._p[k, rows]).max(axis=(1, 2)) / peak[ok]
            if self._h is not None:
                film = np.abs(np.expm1(self._h[0, rows] - self._h[k, rows])).max(axis=1)
                gas = np.maximum(gas, film)
            self._change[0, rows, k] = gas

    def period(self, tol: np.ndarray, cycles: np.ndarray, min_cycles: np.ndarray,
               max_period: np.ndarray) -> np.ndarray:
        """(B,) smallest period k <= max_period whose last k cycles each repeat the cycle
        k before to tol (after at least min_cycles and 2k cycles); 0 where none."""
        B = cycles.shape[0]
        out = np.zeros(B, dtype=np.int64)
        for k in range(1, self.k_max + 1):
            need = np.maximum(min_cycles, 2 * k if k > 1 else 1)
            ok = (self._change[:k, :, k] < tol[None, :]).all(axis=0)
            hit = (out == 0) & ok & (cycles >= need) & (k <= max_period)
            out[hit] = k
        return out

    def change(self, k: int) -> np.ndarray:
        """(B,) change over k cycles at each case's newest cycle (inf: not enough cycles)."""
        return self._change[0, :, k].copy()

    def average(self, sel: np.ndarray, period: np.ndarray) -> None:
        """Replace the live pressure trace and averaged arrays of the cases sel by their
        mean over each case's last ``period`` cycles."""
        for k in np.unique(period[sel]):
            if k <= 1:
                continue
            rows = np.flatnonzero(sel & (period == k))
            self.p_trace[rows] = self._p[:k, rows].mean(axis=0)
            for buf, (live, cols) in zip(self._avg, self.averaged):
                mean = buf[:k, rows].mean(axis=0)
                if cols is None:
                    live[rows] = mean
                else:
                    live[np.ix_(rows, cols)] = mean[:, cols]
