"""Cylinder pressure traces: reading and validating the CSV data files.

Format: optional ``#`` comment lines, a header row naming the columns, then
one row per crank angle. Required columns ``crank_angle_deg`` [deg] and
``p_cyl_Pa`` [Pa]; optional ``T_gas_K`` [K]. UTF-8 text (a byte-order mark, as
spreadsheets write it, is accepted). Crank angles strictly increasing over one
four-stroke cycle, 0..720 deg with firing TDC at 360 deg; a point at 720 deg equal
to the one at 0 deg may be given. The trace must cover the whole cycle: no gap
between stated angles (nor across 720/0 deg) wider than ``MAX_ANGLE_GAP_DEG``.
Pressures absolute and finite, between ``P_MIN_PA`` and ``P_MAX_PA``; gas
temperatures between ``T_GAS_MIN_K`` and ``T_GAS_MAX_K``.

Only regular files are read (not devices, FIFOs or /dev/stdin), of at most
``TRACE_MAX_BYTES``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .case import decode_text, read_input_bytes
from .errors import InputError

TRACE_COLUMNS = ("crank_angle_deg", "p_cyl_Pa")
OPTIONAL_COLUMNS = ("T_gas_K",)
TABLE_POINTS = 1440   # uniform resampling of every trace: 0.5 deg

# Bounds of a trace, and why:
# 0.5 deg rows of a cycle take 45 kB; 16 MiB holds a 0.01 deg trace (72 000 rows)
# with room to spare, larger is no pressure trace
TRACE_MAX_BYTES = 16 * 2 ** 20
# widest gap between stated angles, also across the cycle end: linear interpolation
# over 10 deg of the compression or expansion stroke (p ~ V^-1.3) errs by a few per
# cent; a wider gap is a missing stretch of the cycle, not a coarse grid
MAX_ANGLE_GAP_DEG = 10.0
MIN_ROWS = int(720.0 / MAX_ANGLE_GAP_DEG)     # 72: what that gap needs at least
# absolute pressure floor: the lowest in-cylinder pressure of a running engine (a
# throttled intake at overrun) is ~10-20 kPa; below 1 kPa the trace is a gauge
# pressure or in other units (bar, MPa), and the labyrinth would pump gas out of
# the crankcase
P_MIN_PA = 1.0e3
# ceiling: peak firing pressures reach 25-30 MPa in heavy-duty diesels; 50 MPa is
# above any engine's structural limit (a kPa trace read as Pa x 1000 lands here)
P_MAX_PA = 50.0e6
# charge temperature: 200 K is below any intake air (-70 degC); the adiabatic flame
# temperature of hydrocarbon fuels is ~2300-2400 K, 4000 K is above any combustion
T_GAS_MIN_K = 200.0
T_GAS_MAX_K = 4000.0
UNITS_HINT = "absolute pressure in Pa"


def read_trace(path: Path, field: str = "operating.p_cyl") -> dict[str, np.ndarray]:
    """Read one trace file; every problem is an InputError naming file and field."""
    path = Path(path)
    src = str(path)
    data = read_input_bytes(path, field, "trace file", TRACE_MAX_BYTES)
    text = decode_text(data, path, field, "trace file")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(src, field, str(path), "trace file has no data")
    header = _header(src, lines[0])
    out = _columns(src, header, lines[1:])
    _check_angles(src, out["crank_angle_deg"])
    _check_range(src, "p_cyl_Pa", out["p_cyl_Pa"], P_MIN_PA, P_MAX_PA, "Pa",
                 f"the trace must be {UNITS_HINT}")
    if "T_gas_K" in out:
        _check_range(src, "T_gas_K", out["T_gas_K"], T_GAS_MIN_K, T_GAS_MAX_K, "K",
                     "outside the physical range of a charge temperature")
    return out


def _header(src: str, line: str) -> list[str]:
    """The column names of the header row (each known, none twice)."""
    allowed = "columns " + ", ".join(TRACE_COLUMNS + OPTIONAL_COLUMNS)
    header = [h.strip() for h in line.split(",")]
    for col in TRACE_COLUMNS:
        if col not in header:
            raise InputError(src, "header", line[:60], f"missing column {col!r}", allowed)
    for col in header:
        if col not in TRACE_COLUMNS + OPTIONAL_COLUMNS:
            raise InputError(src, "header", col, "unknown column", allowed)
        if header.count(col) > 1:
            raise InputError(src, "header", col, "column given twice", allowed)
    return header


def _columns(src: str, header: list[str], lines: list[str]) -> dict[str, np.ndarray]:
    """The data rows as one float array per column (finite numbers only)."""
    rows = []
    for n, ln in enumerate(lines, start=2):
        parts = ln.split(",")
        if len(parts) != len(header):
            raise InputError(src, f"row {n}", ln[:60], f"expected {len(header)} values")
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            raise InputError(src, f"row {n}", ln[:60], "not a number") from None
    if len(rows) < MIN_ROWS:
        raise InputError(src, "rows", len(rows), "too few rows to cover the cycle",
                         f">= {MIN_ROWS} rows, no gap over {MAX_ANGLE_GAP_DEG:g} deg")
    data = np.asarray(rows, dtype=float)
    out = {col: data[:, i] for i, col in enumerate(header)}
    for col, values in out.items():
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(src, f"{col}[row {i + 1}]", float(values[i]), "not a finite number")
    return out


def _check_angles(src: str, phi: np.ndarray) -> None:
    """Strictly increasing angles within 0..720 deg that leave no gap of the cycle open."""
    steps = np.diff(phi)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0))
        raise InputError(src, f"crank_angle_deg[row {i + 2}]", float(phi[i + 1]),
                         f"crank angle not increasing (previous {phi[i]:g})",
                         "strictly increasing angles")
    if phi[0] < 0.0 or phi[-1] > 720.0:
        raise InputError(src, "crank_angle_deg", f"{phi[0]:g}..{phi[-1]:g}",
                         "trace must lie within one cycle", "0..720 deg, firing TDC at 360 deg")
    gaps = np.append(steps, phi[0] + 720.0 - phi[-1])    # the last: across 720/0 deg
    i = int(np.argmax(gaps))
    if gaps[i] > MAX_ANGLE_GAP_DEG:
        start, end = (phi[i], phi[i + 1]) if i < steps.size else (phi[-1], phi[0] + 720.0)
        raise InputError(src, "crank_angle_deg", f"{start:g}..{end:g}",
                         f"the trace leaves {gaps[i]:g} deg of the cycle without a value",
                         f"angles over the whole cycle 0..720 deg, no gap over "
                         f"{MAX_ANGLE_GAP_DEG:g} deg")


def _check_range(src: str, col: str, values: np.ndarray, lo: float, hi: float, unit: str,
                 why: str) -> None:
    """Every value within [lo, hi]; the first outside is named with its row."""
    bad = (values < lo) | (values > hi)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(src, f"{col}[row {i + 1}]", float(values[i]), f"out of range ({why})",
                         f"[{lo:g}, {hi:g}] {unit}")


def resample_periodic(phi: np.ndarray, values: np.ndarray, n: int = TABLE_POINTS) -> np.ndarray:
    """Values on the uniform grid 0, 720/n, ... of one periodic cycle (linear)."""
    grid = np.arange(n) * (720.0 / n)
    if phi[-1] >= 720.0 - 1e-12:   # the closing point duplicates 0 deg
        phi, values = phi[:-1], values[:-1]
    return np.interp(grid, phi, values, period=720.0)
