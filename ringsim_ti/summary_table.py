"""The text summary ``ringsim run`` prints, and tables wrapped to a terminal width.

A table wider than MAX_WIDTH columns is printed as several blocks, each repeating the
key column (the case or output name) with as many of the other columns as fit. The
run summary has one titled block per topic: gas (blow-by, peak pressures, cycles,
status), friction (fmep per ring and of the pack) and oil consumption by source; every
column header carries its unit. A failed case's reason is listed below the tables
(wrapped), not in a column.
"""
from __future__ import annotations

import textwrap
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # annotations only
    from .case import Case
    from .solver import GasResult

MAX_WIDTH = 120     # columns of every printed line (a terminal, a CI log)
GAP = "  "


def _line(cells, widths, left) -> str:
    return GAP.join(c.ljust(w) if j in left else c.rjust(w)
                    for j, (c, w) in enumerate(zip(cells, widths))).rstrip()


def _column_groups(widths: list[int], n_keys: int, width: int) -> list[list[int]]:
    """Indices of the non-key columns, split so that keys + group fit ``width``."""
    key_width = sum(widths[:n_keys]) + len(GAP) * n_keys
    groups, current, used = [], [], key_width
    for j in range(n_keys, len(widths)):
        if current and used + widths[j] > width:
            groups.append(current)
            current, used = [], key_width
        current.append(j)
        used += widths[j] + len(GAP)
    return groups + [current] if current else groups


def wrapped_table(heads: list[str], rows: list[list[str]], n_keys: int = 1,
                  left: frozenset = frozenset({0}), width: int = MAX_WIDTH) -> list[str]:
    """Lines of a table of at most ``width`` columns: blocks of the columns after the
    ``n_keys`` key columns, each with the keys, separated by a blank line. ``left``:
    left-aligned columns (the others are right-aligned)."""
    widths = [max(len(h), *(len(r[j]) for r in rows)) if rows else len(h)
              for j, h in enumerate(heads)]
    out = []
    for group in _column_groups(widths, n_keys, width) or [[]]:
        cols = list(range(n_keys)) + group
        w = [widths[j] for j in cols]
        lf = {i for i, j in enumerate(cols) if j in left}
        head = _line([heads[j] for j in cols], w, lf)
        out += ([""] if out else []) + [head, "-" * len(head)]
        out += [_line([r[j] for j in cols], w, lf) for r in rows]
    return out


def _period(gas: GasResult):
    import numpy as np

    if gas.period is None:
        return gas.converged.astype(np.int32)
    return gas.period.astype(np.int32)


def gas_block(cases: list[Case], gas: GasResult) -> tuple[list[str], list[list[str]]]:
    """Heads and rows: speed, load, blow-by, peak interring pressures, cycles, status."""
    heads = ["case", "speed [rpm]", "load [%]", "blow-by [l/min]",
             *[f"max {v} [bar]" for v in gas.volume_names], "cycles [1]", "period [1]",
             "status"]
    peak = gas.p_interring.max(axis=2) / 1e5
    period = _period(gas)
    rows = [[c.name, f"{c.operating.speed:.0f}", f"{100 * c.operating.load:.0f}",
             f"{gas.blowby[i]:.3f}", *[f"{p:.2f}" for p in peak[i]], f"{gas.cycles[i]}",
             f"{period[i]}", "ok" if gas.status[i] == "ok" else "failed*"]
            for i, c in enumerate(cases)]
    return heads, rows


def friction_block(cases: list[Case], lube) -> tuple[list[str], list[list[str]]]:
    """Heads and rows: fmep HD / CT / total of each ring, the pack's total, HD and CT."""
    heads = ["case", *[f"{r} HD/CT/tot [kPa]" for r in lube.ring_names],
             "pack [kPa]", "pack HD [kPa]", "pack CT [kPa]"]
    hd, ct, tot = lube.fmep_hd / 1e3, lube.fmep_ct / 1e3, lube.fmep / 1e3
    rows = [[c.name, *[f"{hd[i, j]:.2f}/{ct[i, j]:.2f}/{tot[i, j]:.2f}"
                       for j in range(len(lube.ring_names))],
             f"{tot[i].sum():.2f}", f"{hd[i].sum():.2f}", f"{ct[i].sum():.2f}"]
            for i, c in enumerate(cases)]
    return heads, rows


def oil_block(cases: list[Case], oil) -> tuple[list[str], list[list[str]]]:
    """Heads and rows: oil consumption by source and in total."""
    heads = ["case", "LOC evaporation [g/h]", "blow-back [g/h]", "throw-off [g/h]",
             "top land [g/h]", "LOC total [g/h]"]
    rows = [[c.name, f"{oil.loc_evaporation[i]:.3g}", f"{oil.loc_blowback[i]:.3g}",
             f"{oil.loc_throwoff[i]:.3g}", f"{oil.loc_top_land[i]:.3g}",
             f"{oil.loc_total[i]:.3g}"] for i, c in enumerate(cases)]
    return heads, rows


def failure_lines(cases: list[Case], gas: GasResult, width: int = MAX_WIDTH) -> list[str]:
    """``* NAME: reason`` of every failed case, wrapped to ``width``."""
    out = []
    for c, status in zip(cases, gas.status):
        if status != "ok":
            out += textwrap.wrap(f"* {c.name}: {status}", width, subsequent_indent="    ")
    return out


def summary_table(cases: list[Case], gas: GasResult, lube=None, oil=None,
                  width: int = MAX_WIDTH) -> str:
    """Per-case summary in blocks of at most ``width`` columns: gas (speed, load,
    blow-by, peak interring pressures, cycles, status), friction (per-ring fmep HD / CT /
    total, the pack's), oil consumption by source; the reasons of failed cases."""
    blocks = [("gas flow (max: peak pressure of a volume)", *gas_block(cases, gas))]
    if lube is not None:
        blocks.append(("friction, fmep (HD hydrodynamic, CT asperity contact, tot total)",
                       *friction_block(cases, lube)))
    if oil is not None:
        blocks.append(("oil consumption", *oil_block(cases, oil)))
    out = []
    for title, heads, rows in blocks:
        left = frozenset({0, len(heads) - 1}) if heads[-1] == "status" else frozenset({0})
        out += ([""] if out else []) + [f"{title}:"]
        out += wrapped_table(heads, rows, left=left, width=width)
    failures = failure_lines(cases, gas, width)
    if failures:
        out += ["", "failed cases:"] + failures
    return "\n".join(out)
