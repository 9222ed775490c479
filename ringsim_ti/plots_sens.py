"""Study sensitivity plots: Sobol indices with confidence intervals, heat maps of grids."""
from __future__ import annotations

import numpy as np

from .errors import InputError
from .plots_data import strings
from .plots_style import display_unit, figure

# SALib's Sobol confidence intervals (bootstrap, 95 %) shrink like 1/sqrt(N): at the
# N ~ 100 of a quick study they are typically +/- 0.1-0.3, as wide as the indices
# themselves; only from N of several hundred (SALib's documentation suggests 500-1000
# base samples) are they narrow enough (about +/- 0.05) to rank parameters.
SMALL_N = 500
MAX_LEVELS = 200       # more distinct values than this: not a grid parameter


def _sobol_tables(view):
    """{name: (point, output, parameter) array} of the Sobol tables; None without them.
    Stores before schema 3 have (output, parameter): one point is added in front."""
    ds = view.ds
    if "sobol_first" not in ds or "sobol_total" not in ds:
        return None
    tabs = {}
    for name in ("sobol_first", "sobol_total", "sobol_first_conf", "sobol_total_conf"):
        if name in ds:
            v = ds[name].values.astype(float)
            tabs[name] = v[None] if v.ndim == 2 else v
    return tabs


def _table_points(view) -> list[str]:
    return list(strings(view.ds, "point")) if "point" in view.ds.variables else view.points[:1]


def sobol_bars(view, out, labels=None, strict: bool = False) -> None:
    """One figure per output: S1 and ST per parameter with their confidence intervals,
    a panel per operating point; a caution on the figure when N < SMALL_N. ``strict``:
    a store without Sobol tables is an InputError (else the plot is skipped)."""
    tabs = _sobol_tables(view)
    if tabs is None:
        if strict:
            raise InputError(view.path, "sobol_first", "<missing>", "not in the store: Sobol "
                             "indices are written for a saltelli design", "a saltelli study")
        out.skip("sobol_*", f"no Sobol indices in the store (design {view.kind or 'unknown'}; "
                            "they are written for a saltelli design)")
        return
    outputs = list(strings(view.ds, "output"))
    points = _table_points(view)
    names = [p.name for p in view.params]
    x = np.arange(len(names))
    for label in labels or outputs:
        if label not in outputs:
            raise InputError(view.path, "output", label, "not in the Sobol tables",
                             ", ".join(outputs))
        i = outputs.index(label)
        fig = figure(max(5.0, 1.3 * len(names) + 2) * len(points) * 0.8 + 1, 4.4)
        axes = fig.subplots(1, len(points), squeeze=False, sharey=True)[0]
        for ax, (k, point) in zip(axes, enumerate(points)):
            conf = {n: tabs[n][k, i] if n in tabs else None
                    for n in ("sobol_first_conf", "sobol_total_conf")}
            ax.bar(x - 0.2, tabs["sobol_first"][k, i], 0.4, yerr=conf["sobol_first_conf"],
                   capsize=3, color="C0", label="first order S1")
            ax.bar(x + 0.2, tabs["sobol_total"][k, i], 0.4, yerr=conf["sobol_total_conf"],
                   capsize=3, color="C1", label="total ST")
            ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
            ax.set_title(point, fontsize=9)
            ax.axhline(0, color="0.3", lw=0.8)
            ax.grid(alpha=0.3, axis="y")
        axes[0].set_ylabel("Sobol index [1] (bars: 95 % confidence)")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Sobol indices of {label} (N = {view.n_samples} base samples)",
                     fontsize=10)
        if view.n_samples < SMALL_N:     # below the plot, where it hides no bar
            fig.supxlabel(f"caution: N = {view.n_samples} < {SMALL_N} base samples: the "
                          "confidence intervals are wide, the ranking uncertain",
                          color="C3", fontsize=10)
        out.save(fig, f"sobol_{label}", f"{label}: Sobol indices [1] of {len(names)} parameters")


def grid_params(view) -> list[int]:
    """Indices of the parameters that take repeated levels (grid axes), design order."""
    first = view.point == view.points[0]
    return [j for j, p in enumerate(view.params)
            if 1 < np.unique(p.values[first]).size <= min(MAX_LEVELS, first.sum() // 2)]


def _cells(view, y, point, ix, iy):
    """(x levels, y levels, mean of y per cell) at ``point``, converged cases only."""
    xs, xi = np.unique(view.params[ix].values, return_inverse=True)
    ys, yi = np.unique(view.params[iy].values, return_inverse=True)
    m = (view.point == point) & view.ok & np.isfinite(y)
    total = np.zeros((ys.size, xs.size))
    count = np.zeros((ys.size, xs.size))
    np.add.at(total, (yi[m], xi[m]), y[m])
    np.add.at(count, (yi[m], xi[m]), 1)
    return xs, ys, np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _heat_axes(view, x, y) -> tuple[int, int] | str:
    """(ix, iy) of the heat map, or why there is none; x, y given: checked (InputError)."""
    names = [p.name for p in view.params]
    for given in (x, y):
        if given is not None and given not in names:
            raise InputError(view.path, "parameter", given, "not a varied parameter",
                             ", ".join(names))
    if x is not None and y is not None:
        return names.index(x), names.index(y)
    if view.kind not in ("grid", ""):
        return f"design {view.kind} is not a grid (heat maps are for kind = grid)"
    axes = grid_params(view)
    if len(axes) < 2:
        return f"{len(axes)} grid parameter(s); a heat map needs two"
    return axes[0], axes[1]


def _level_ticks(ax, which, p, levels) -> str:
    f, shown = display_unit(p.units, levels)
    set_ticks = ax.set_xticks if which == "x" else ax.set_yticks
    set_ticks(range(levels.size), [f"{v * f:.3g}" for v in levels], fontsize=8)
    return f"{p.name} [{shown}]"


def heatmaps(view, out, x=None, y=None, labels=None) -> None:
    """Grid designs: one figure per output, the mean over the other parameters per cell of
    the first two grid parameters (or x, y), a panel per operating point."""
    axes_ = _heat_axes(view, x, y)
    if isinstance(axes_, str):
        out.skip("heatmap_*", axes_)
        return
    ix, iy = axes_
    px, py = view.params[ix], view.params[iy]
    others = [p.name for j, p in enumerate(view.params) if j not in (ix, iy)
              and np.unique(p.values).size > 1]
    for label in labels or view.outputs():
        yv, unit = view.output(label)
        f, shown = display_unit(unit, yv[view.ok])
        fig = figure(5.2 * len(view.points) + 1.0, 4.6)
        axs = fig.subplots(1, len(view.points), squeeze=False)[0]
        lo, hi = [], []
        for ax, point in zip(axs, view.points):
            xs, ys, grid = _cells(view, yv, point, ix, iy)
            mesh = ax.pcolormesh(np.arange(xs.size + 1) - 0.5, np.arange(ys.size + 1) - 0.5,
                                 grid * f, shading="flat", cmap="viridis")
            ax.set_xlabel(_level_ticks(ax, "x", px, xs), fontsize=8)
            ax.set_ylabel(_level_ticks(ax, "y", py, ys), fontsize=8)
            ax.set_title(point, fontsize=9)
            fig.colorbar(mesh, ax=ax, label=f"{label} [{shown}]")
            lo.append(np.nanmin(grid * f))
            hi.append(np.nanmax(grid * f))
        how = f"mean over {', '.join(others)}" if others else "no other parameter varied"
        fig.suptitle(f"{label} over {px.name} x {py.name} ({how})", fontsize=9)
        out.save(fig, f"heatmap_{label}_{px.name}_{py.name}",
                 f"{label}: {min(lo):.6g} to {max(hi):.6g} {shown} over {xs.size} x {ys.size} "
                 f"cells")
