"""Cycle convergence to a limit cycle of k engine cycles, and its period average.

The coupled ring pack does not always settle to a cycle that repeats itself.
A starved ring near a dead centre can land on one of two film equilibria, and
the oil it leaves there decides what it meets next time. The pack then repeats
every 2, 3 or more cycles, often to 1e-9 (measured on the EA111 full-load
points: periods 2 to 6). Eq. 106 on consecutive cycles never passes for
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
averaged too. The rings' lift traces and the end state of the run (films,
pools, pressures) are the last cycle's.

Vectorised over cases: one buffer row per case and cycle, no loop over cases.
"""
from __future__ import annotations

import numpy as np


class CycleWindow:
    """The last cycles of every case in ring buffers (one slot per case and cycle,
    written in place: no per-cycle shifting of the buffers).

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
        B = p_trace.shape[0]
        self._case = np.arange(B)
        self._depth = self.k_max + 1          # the change over k needs cycle n - k
        self._p = np.zeros((self._depth,) + p_trace.shape) if self.k_max > 1 else None
        self._h = None
        self._avg = [np.zeros((self.k_max,) + a.shape) if self.k_max > 1 else None
                     for a, _ in self.averaged]
        # change[slot, c, k]: change over k cycles of case c at the cycle in that slot
        self._change = np.full((self.k_max, B, self.k_max + 1), np.inf)

    def _slot(self, cycles, back, depth):
        return (cycles - 1 - back) % depth

    def push(self, run_now: np.ndarray, cycles: np.ndarray, change_1: np.ndarray,
             tol: np.ndarray, every_k: bool = False) -> None:
        """Record the cycle just computed by the cases run_now (their count ``cycles``
        already includes it); change_1: the kernels' cycle-to-cycle change. Changes over
        k > 1 cycles are computed only where change_1 >= tol (a case periodic over one
        cycle is done), or for all cases with every_k (when another test, such as the
        oil balance, may reject period 1)."""
        sel = np.flatnonzero(run_now)
        if sel.size == 0:
            return
        n = cycles[sel]
        cs = self._slot(n, 0, self.k_max)
        self._change[cs, sel] = np.inf
        self._change[cs, sel, 1] = change_1[sel]
        if self.k_max < 2:
            return
        ps = self._slot(n, 0, self._depth)
        self._p[ps, sel] = self.p_trace[sel]
        if self.h_log is not None:
            h = self.h_log()
            if self._h is None:
                self._h = np.zeros((self._depth,) + h.shape)
            self._h[ps, sel] = h[sel]
        avs = self._slot(n, 0, self.k_max)
        for buf, (live, _) in zip(self._avg, self.averaged):
            buf[avs, sel] = live[sel]
        open_ = sel if every_k else sel[change_1[sel] >= tol[sel]]
        if open_.size == 0:
            return
        n = cycles[open_]
        p_now = self._p[self._slot(n, 0, self._depth), open_]
        peak = np.maximum(np.abs(p_now).max(axis=(1, 2)), 1.0)
        h_now = None if self._h is None else self._h[self._slot(n, 0, self._depth), open_]
        for k in range(2, self.k_max + 1):
            ok = n > k
            if not ok.any():
                continue
            rows, nk = open_[ok], n[ok]
            back = self._slot(nk, k, self._depth)
            change = np.abs(p_now[ok] - self._p[back, rows]).max(axis=(1, 2)) / peak[ok]
            if h_now is not None:
                change = np.maximum(change, np.abs(np.expm1(h_now[ok] - self._h[back, rows]))
                                    .max(axis=1))
            self._change[self._slot(nk, 0, self.k_max), rows, k] = change

    def period(self, tol: np.ndarray, cycles: np.ndarray, min_cycles: np.ndarray,
               max_period: np.ndarray, accept=None) -> np.ndarray:
        """(B,) smallest period k <= max_period whose last k cycles each repeat the cycle
        k before to tol (after at least min_cycles and 2k cycles) and, if given, for
        which accept(k) (a (B,) bool array) holds; 0 where none."""
        B = cycles.shape[0]
        out = np.zeros(B, dtype=np.int64)
        for k in range(1, self.k_max + 1):
            need = np.maximum(min_cycles, 2 * k if k > 1 else 1)
            ok = np.ones(B, dtype=bool)
            for j in range(k):
                ok &= self._change[self._slot(cycles, j, self.k_max), self._case, k] < tol
            if accept is not None:
                ok &= accept(k)
            hit = (out == 0) & ok & (cycles >= need) & (k <= max_period)
            out[hit] = k
        return out

    def average(self, sel: np.ndarray, period: np.ndarray, cycles: np.ndarray,
                minima=()) -> None:
        """Replace the live pressure trace and averaged arrays of the cases sel by their
        mean over each case's last ``period`` cycles. minima: (position in ``averaged``,
        column on axis 2, out) triples; out[rows] gets that column's elementwise minimum
        over the period (the lowest film of any of its cycles, which the mean hides)."""
        for k in np.unique(period[sel]):
            if k <= 1:
                continue
            rows = np.flatnonzero(sel & (period == k))
            n = cycles[rows]
            slots_p = [self._slot(n, j, self._depth) for j in range(k)]
            self.p_trace[rows] = np.mean([self._p[s, rows] for s in slots_p], axis=0)
            slots = [self._slot(n, j, self.k_max) for j in range(k)]
            for which, col, out in minima:
                buf = self._avg[which]
                out[rows] = np.min([buf[s, rows][:, :, col] for s in slots], axis=0)
            for buf, (live, cols) in zip(self._avg, self.averaged):
                mean = np.mean([buf[s, rows] for s in slots], axis=0)
                if cols is None:
                    live[rows] = mean
                else:
                    live[np.ix_(rows, cols)] = mean[:, cols]
