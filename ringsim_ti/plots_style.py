"""Plot style: one palette (ring, volume, source colours), display units, figure output.

Figures are ``matplotlib.figure.Figure`` objects saved with their own canvas (Agg for
raster output): nothing goes through pyplot, so no figure or state outlives its plot.
"""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MaxNLocator, MultipleLocator

DPI = 110
RING_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
VOLUME_COLOURS = ("#17becf", "#bcbd22", "#e377c2", "#7f7f7f", "#8c564b", "#aec7e8")
# the cylinder as a wide grey band under the volumes: behind_CR follows it for most of
# the cycle, and a thin line on a wide band shows both (either line on top hid the other)
CYLINDER = dict(color="0.45", lw=5.0, alpha=0.45, zorder=1, solid_capstyle="butt")
SOURCE_COLOURS = {"evaporation": "#2ca02c", "blow-back": "#1f77b4", "throw-off": "#d62728",
                  "top land": "#ff7f0e"}
PACK = dict(color="black", lw=1.3)
BASELINE, VARIANT = "#4c72b0", "#dd8452"
CRANK_LABEL = "crank angle [deg] (firing TDC at 360)"

# (SI unit, display unit, factor, smallest magnitude shown in it), largest first
_UNITS = {
    "m": (("m", 1.0, 0.1), ("mm", 1e3, 1e-4), ("um", 1e6, 1e-7), ("nm", 1e9, 0.0)),
    "Pa": (("bar", 1e-5, 1e5), ("kPa", 1e-3, 1e3), ("Pa", 1.0, 0.0)),
    "N": (("kN", 1e-3, 1e3), ("N", 1.0, 1.0), ("mN", 1e3, 0.0)),
    "kg/s": (("kg/s", 1.0, 0.1), ("g/s", 1e3, 1e-4), ("mg/s", 1e6, 0.0)),
    "m^3": (("cm^3", 1e6, 1e-6), ("mm^3", 1e9, 0.0)),
    "1/m^2": (("1/mm^2", 1e-6, 1e6), ("1/m^2", 1.0, 0.0)),
}


def ring_colour(rings, name) -> str:
    """The colour of ring ``name`` (by its position in the store's ring list)."""
    return RING_COLOURS[list(rings).index(name) % len(RING_COLOURS)]


def shade(colour: str, lighter: float) -> tuple:
    """``colour`` mixed with white by the fraction ``lighter`` (0: unchanged)."""
    rgb = np.array(mcolors.to_rgb(colour))
    return tuple(rgb + (1.0 - rgb) * lighter)


def display_unit(unit: str, values) -> tuple[float, str]:
    """(factor, display unit) for SI ``unit``: the largest unit in which the largest finite
    |value| reads at least 0.1 for lengths and mass flows (0.3e-3 m -> 0.3 mm, 0.6e-6 m ->
    0.6 um) and at least 1 otherwise (65e3 Pa -> 65 kPa, 2.5e5 Pa -> 2.5 bar, 0.5 N ->
    500 mN); unknown units are shown unchanged (factor 1)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    table = _UNITS.get(unit)
    if table is None or v.size == 0:
        return 1.0, unit
    top = float(v.max())
    for name, factor, smallest in table:
        if top >= smallest:
            return factor, name
    return table[-1][1], table[-1][0]


def safe_name(text: str) -> str:
    """``text`` as a file name: runs of other characters than letters, digits, . and -
    become one underscore."""
    return re.sub(r"[^A-Za-z0-9.-]+", "_", str(text)).strip("_")


def figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def tidy_axis(ax, n_x: int = 5) -> None:
    """Grid, at most ``n_x`` x ticks, labels rotated so they never overlap."""
    ax.grid(alpha=0.3)
    ax.xaxis.set_major_locator(MaxNLocator(n_x))
    for t in ax.get_xticklabels():
        t.set_rotation(30)
        t.set_horizontalalignment("right")


def crank_axis(ax, phi) -> None:
    """x axis over the whole cycle, ticks every 90 deg."""
    ax.set_xlim(phi[0], phi[-1] + (phi[1] - phi[0]))
    ax.xaxis.set_major_locator(MultipleLocator(90))
    ax.set_xlabel(CRANK_LABEL)


def _minor_label(v: float, _pos) -> str:
    """Minor log ticks labelled at 2 and 5 x 10^k only (so a short range still has labels)."""
    if not (v > 0 and np.isfinite(v)):
        return ""
    lead = round(v / 10 ** np.floor(np.log10(v)))
    return f"{v:g}" if lead in (2, 5) else ""


def plain_log(ax) -> None:
    """Log y axis labelled in plain numbers (1, 10, 100; no 2 x 10^0 minor labels)."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(_minor_label))
    ax.grid(alpha=0.3, which="both")


def side_legend(ax, **kw) -> None:
    """Legend outside the axes on the right (never over the curves)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0, **kw)


def pct_label(load: float) -> str:
    return f"{100 * load:.0f} % load"


@dataclass
class Output:
    """Where plots go: directory, file format, files written, one stderr line per skip."""
    directory: Path
    fmt: str = "png"
    files: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    layouts: dict = field(default_factory=dict)    # series -> axes positions of its first

    def save(self, fig: Figure, stem: str, note: str | None = None,
             series: str | None = None) -> Path:
        """Write ``fig``. ``series``: one figure per case of the same make-up; the first
        is laid out (constrained layout, half of a figure's cost measured), the others
        take its axes positions."""
        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / f"{safe_name(stem)}.{self.fmt}"
        if series is not None:
            self._reuse_layout(fig, series)
        fig.savefig(path, dpi=DPI)
        if series is not None and series not in self.layouts:
            self.layouts[series] = [ax.get_position() for ax in fig.axes]
        self.files.append(path)
        if note:
            self.notes.append(f"{note} -> {path}")
        return path

    def _reuse_layout(self, fig: Figure, series: str) -> None:
        positions = self.layouts.get(series)
        if positions is None or len(positions) != len(fig.axes):
            return
        fig.set_layout_engine("none")
        for ax, pos in zip(fig.axes, positions):
            ax.set_position(pos)

    def skip(self, plot: str, why: str) -> None:
        print(f"ringsim plot: skipped {plot}: {why}", file=sys.stderr)
