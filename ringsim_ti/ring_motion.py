"""Where the sealing rings lift, flutter and collapse: events read off the converged cycle.

The kernels integrate each ring's axial position in its groove (kernels/ring_axial.py);
this module turns the traces into what a ring designer asks of them, vectorised over
cases (no loop over cases or crank steps):

- lift-off: the ring crosses the middle of its groove upwards (from its lower flank
  towards the upper one); the crank angle is interpolated linearly between the steps;
- flutter: FLUTTER_CROSSINGS or more crossings of the groove's middle within one stroke
  (the ring travels back and forth instead of changing flank once);
- radial collapse: the gas load on the running face exceeds the pretension plus the
  back pressure, h (p_above + p_below)/2 > h p_back + 2 F_t / bore per unit
  circumference (the pressure falls linearly across the face between the lands;
  F_t / r is the pretension's radial load, thesis eq. 24). The same criterion in both
  physics (the coupled films carry part of the face load; this is the gas balance).

Strokes: crank angle 0 is the gas-exchange TDC, firing TDC at 360 deg.
"""
from __future__ import annotations

import numpy as np

from .batch import case_column

N_EVENTS = 8                       # events kept per ring and kind (NaN-padded)
STROKES = ("intake", "compression", "expansion", "exhaust")   # 180 deg each from 0 deg
FLUTTER_CROSSINGS = 3


def groove_position(lift: np.ndarray, clearance: np.ndarray) -> np.ndarray:
    """lift / side clearance [1] of (B, n_gas, n_steps) lifts [m] and (B, n_gas) clearances
    (0: on the lower flank, 1: on the upper; a held ring, clearance 0, reads 0)."""
    s = clearance[:, :, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, lift / s, 0.0)


def _onsets(indicator_value: np.ndarray, crank: np.ndarray) -> np.ndarray:
    """Crank angles [deg] (B, n_gas, N_EVENTS) where indicator_value rises through 0
    between a step and the next (the cycle wraps), linearly interpolated; NaN-padded."""
    nxt = np.roll(indicator_value, -1, axis=2)
    rise = (indicator_value < 0) & (nxt >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(rise, -indicator_value / (nxt - indicator_value), 0.0)
    step = crank[1] - crank[0] if crank.size > 1 else 0.0
    angle = (crank[None, None, :] + frac * step) % 720.0
    order = np.cumsum(rise, axis=2)
    out = np.full(indicator_value.shape[:2] + (N_EVENTS,), np.nan)
    for e in range(N_EVENTS):
        hit = rise & (order == e + 1)
        any_hit = hit.any(axis=2)
        out[..., e] = np.where(any_hit, np.take_along_axis(
            angle, hit.argmax(axis=2)[..., None], axis=2)[..., 0], np.nan)
    return out


def lift_off_angles(lift, clearance, crank) -> np.ndarray:
    """(B, n_gas, N_EVENTS) crank angles [deg] where each ring lifts off its lower flank."""
    return _onsets(groove_position(lift, clearance) - 0.5, crank)


def crossings_per_stroke(lift, clearance, crank) -> np.ndarray:
    """(B, n_gas, 4) crossings of the groove's middle in each stroke [1]."""
    x = groove_position(lift, clearance) - 0.5
    cross = np.sign(x) != np.sign(np.roll(x, -1, axis=2))
    stroke = (np.asarray(crank) // 180.0).astype(int) % 4
    return np.stack([cross[:, :, stroke == j].sum(axis=2) for j in range(4)], axis=2)


def collapse_margin(gas, cases) -> np.ndarray:
    """(B, n_gas, n_steps) face gas load minus pretension and back load [N/m] per unit
    circumference (> 0: radial collapse)."""
    n_gas = gas.ring_lift.shape[1]
    p = gas.p_interring
    B = p.shape[0]
    p_cc = case_column(cases, lambda c: c.operating.crankcase_pressure)[:, None]
    out = np.empty((B, n_gas, p.shape[2]))
    for k, name in enumerate(gas.gas_ring_names):      # a few rings, not cases
        height = case_column(cases, lambda c: c.rings[name].height)[:, None]
        tension = case_column(
            cases, lambda c: 2.0 * c.rings[name].tangential_force / c.engine.bore)[:, None]
        above = gas.p_cyl if k == 0 else p[:, 2 * k - 1]
        below = p[:, 2 * k + 1] if k < n_gas - 1 else p_cc
        out[:, k] = height * (0.5 * (above + below) - p[:, 2 * k]) - tension
    return out


def collapse_angles(gas, cases) -> np.ndarray:
    """(B, n_gas, N_EVENTS) crank angles [deg] where a radial collapse begins."""
    return _onsets(collapse_margin(gas, cases), gas.crank_angle)
