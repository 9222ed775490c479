"""Baseline vs variant (``ringsim plot A.h5 --compare B.h5``): scalar outputs per
operating point side by side with the difference in %, traces of matching case names."""
from __future__ import annotations

import numpy as np

from .plots_data import run_cases, strings
from .plots_style import BASELINE, VARIANT, crank_axis, figure, plain_log, side_legend


def _metrics(ds) -> list[tuple[str, str, np.ndarray]]:
    """(label, unit, per-case values) of the compared scalars the store has."""
    m = [("blow-by", "l/min", ds["blowby"].values)] if "blowby" in ds else []
    if "fmep_pack" in ds:
        m.append(("fmep pack", "kPa", ds["fmep_pack"].values / 1e3))
    if "fmep" in ds and "ring" in ds.variables:
        m += [(f"fmep {r}", "kPa", ds["fmep"].values[:, j] / 1e3)
              for j, r in enumerate(strings(ds, "ring"))]
    if "loc_total" in ds:
        m.append(("LOC total", "g/h", ds["loc_total"].values))
    return m


def matched(a, b) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Case names both stores have (baseline order) and their indices in each."""
    na, nb = list(run_cases(a).names), list(run_cases(b).names)
    common = [n for n in na if n in nb]
    return common, np.array([na.index(n) for n in common], int), \
        np.array([nb.index(n) for n in common], int)


def scalars(a, b, out, name_a: str, name_b: str) -> None:
    """One panel per scalar: baseline and variant bars per operating point, the variant's
    difference in % written above."""
    names, ia, ib = matched(a, b)
    mb = {label: v for label, _, v in _metrics(b)}
    rows = [(label, unit, v[ia], mb[label][ib]) for label, unit, v in _metrics(a) if label in mb]
    if not names or not rows:
        out.skip("compare_scalars", "no case name or scalar output both stores have")
        return
    x = np.arange(len(names))
    cols = 1 if len(rows) <= 2 else 2
    n_rows = -(-len(rows) // cols)
    fig = figure(cols * max(5.0, 0.8 * len(names) + 2), 2.9 * n_rows + 0.8)
    axes = fig.subplots(n_rows, cols, squeeze=False).ravel()
    for ax, (label, unit, va, vb) in zip(axes, rows):
        _pair(ax, x, va, vb, name_a, name_b)
        ax.set_ylabel(f"{label} [{unit}]", fontsize=8)
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=7)
    for ax in axes[len(rows):]:
        ax.axis("off")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside upper right", fontsize=8)
    fig.suptitle(f"{name_b} vs {name_a}: the variant's difference in %", fontsize=10)
    out.save(fig, "compare_scalars")


def _pair(ax, x, va, vb, name_a, name_b) -> None:
    """Baseline and variant bars, the difference in % above each pair."""
    ax.bar(x - 0.2, va, 0.4, color=BASELINE, label=name_a)
    ax.bar(x + 0.2, vb, 0.4, color=VARIANT, label=name_b)
    with np.errstate(divide="ignore", invalid="ignore"):
        pct = 100.0 * (vb - va) / va
    for xi, p, top in zip(x, pct, np.maximum(va, vb)):
        ax.annotate(f"{p:+.1f} %" if np.isfinite(p) else "n/a", (xi, top), xytext=(0, 2),
                    textcoords="offset points", ha="center", fontsize=7)
    ax.set_ylim(0, 1.2 * float(np.nanmax(np.maximum(va, vb))) or 1)
    ax.grid(alpha=0.3, axis="y")


def _trace_panels(a, b) -> list[tuple[str, callable]]:
    panels = [("cylinder pressure [bar]", lambda d, i: d["p_cyl"].values[i] / 1e5),
              ("blow-by [g/s]", lambda d, i: d["mdot_blowby"].values[i] * 1e3)]
    if "moft" in a and "moft" in b:
        panels.append(("MOFT of the top ring [um]", lambda d, i: d["moft"].values[i, 0] * 1e6))
    return panels


def traces(a, b, out, name_a: str, name_b: str) -> None:
    """Per matching case name: baseline (solid) and variant (dashed) traces overlaid."""
    names, ia, ib = matched(a, b)
    if not names or "crank_angle" not in a.variables or "crank_angle" not in b.variables:
        out.skip("compare_traces_*", "no case name both stores have, or no traces")
        return
    panels = _trace_panels(a, b)
    for name, i, j in zip(names, ia, ib):
        fig = figure(8, 2.4 * len(panels) + 0.6)
        axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (label, trace) in zip(axes, panels):
            ax.plot(a["crank_angle"].values, trace(a, i), color=BASELINE, lw=1.2, label=name_a)
            ax.plot(b["crank_angle"].values, trace(b, j), color=VARIANT, lw=1.2, ls="--",
                    label=name_b)
            ax.set_ylabel(label, fontsize=8)
            ax.grid(alpha=0.3)
        plain_log(axes[0])
        side_legend(axes[0])
        axes[0].set_title(f"{name}: {name_b} vs {name_a}")
        crank_axis(axes[-1], a["crank_angle"].values)
        out.save(fig, f"compare_traces_{name}", series="compare_traces")


def compare(a, b, out, name_a: str, name_b: str) -> None:
    scalars(a, b, out, name_a, name_b)
    traces(a, b, out, name_a, name_b)
