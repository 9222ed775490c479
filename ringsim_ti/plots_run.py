"""Run-store plots of the gas flow: pressures and flows per case, blow-by vs speed with
the measurement, operating points overlaid (one load, a few speeds)."""
from __future__ import annotations

import numpy as np
from matplotlib import colormaps

from .plots_data import missing, ok_mask, run_cases, strings
from .plots_style import (CYLINDER, VOLUME_COLOURS, crank_axis, figure, pct_label, plain_log,
                          side_legend)

GAS = ("crank_angle", "volume", "p_cyl", "p_interring", "mdot_blowby", "mdot_blowback")
OVERLAY_MAX = 4        # speeds drawn in one overlay figure


def _pressures(ax, ds, i) -> None:
    """The cylinder as a wide grey band, the interring volumes as thin lines above it,
    log axis [bar]."""
    phi = ds["crank_angle"].values
    ax.plot(phi, ds["p_cyl"].values[i] / 1e5, label="cylinder", **CYLINDER)
    for v, name in enumerate(strings(ds, "volume")):
        ax.plot(phi, ds["p_interring"].values[i, v] / 1e5, lw=1.2, zorder=3,
                color=VOLUME_COLOURS[v % len(VOLUME_COLOURS)], label=name)
    ax.set_ylabel("pressure [bar] (absolute)")
    plain_log(ax)
    side_legend(ax)


def pressures_flows(ds, out) -> None:
    """One figure per case: pressures (log) above the blow-by and blow-back mass flows."""
    gone = missing(ds, GAS)
    if gone:
        out.skip("pressures_flows_*", f"{', '.join(gone)} not in the store")
        return
    cases = run_cases(ds)
    phi = ds["crank_angle"].values
    for i, name in enumerate(cases.names):
        fig = figure(8, 7)
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        _pressures(ax1, ds, i)
        ax1.set_title(f"{name}: cylinder and interring pressures")
        ax2.plot(phi, ds["mdot_blowby"].values[i] * 1e3, lw=1.0, color="#1f77b4",
                 label="blow-by (+ to crankcase)")
        ax2.plot(phi, ds["mdot_blowback"].values[i] * 1e3, lw=1.0, color="#d62728",
                 label="blow-back (+ into chamber)")
        ax2.set_ylabel("mass flow [g/s]")
        crank_axis(ax2, phi)
        side_legend(ax2)
        ax2.grid(alpha=0.3)
        out.save(fig, f"pressures_flows_{name}", series="pressures_flows")


def blowby_vs_speed(ds, out, measured=None) -> None:
    """Computed blow-by per load against speed; measured points with error bars."""
    if missing(ds, ("blowby", "engine_speed")):
        out.skip("blowby_vs_speed", "blowby or engine_speed not in the store")
        return
    cases = run_cases(ds)
    bb = ds["blowby"].values
    ok = ok_mask(ds)
    fig = figure(7.5, 4.8)
    ax = fig.subplots()
    for k, (ld, sel) in enumerate(cases.by_load()):
        c = f"C{k}"
        good = sel[ok[sel]]
        ax.plot(cases.speed[good], bb[good], "o-", color=c, label=f"computed, {pct_label(ld)}")
        if measured is not None and (m := measured.at_load(ld)).size:
            err = None if np.all(np.isnan(measured.accuracy[m])) else measured.accuracy[m]
            ax.errorbar(measured.speed[m], measured.blowby[m], yerr=err, fmt="s", mfc="none",
                        color=c, capsize=3, ls="none", label=f"measured, {pct_label(ld)}")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("blow-by [l/min]")
    src = f"; measured: {measured.path.name}" if measured is not None else ""
    ax.set_title(f"blow-by vs speed (engine total, meter conditions{src})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    out.save(fig, "blowby_vs_speed")


def overlay_selection(cases) -> tuple[float, np.ndarray] | None:
    """(load, up to OVERLAY_MAX case indices spread over the speeds) at the load with the
    most distinct speeds; None when no load has two."""
    best = max(cases.by_load(), key=lambda t: np.unique(cases.speed[t[1]]).size,
               default=None)
    if best is None or np.unique(cases.speed[best[1]]).size < 2:
        return None
    ld, sel = best
    pick = np.unique(np.linspace(0, sel.size - 1, min(OVERLAY_MAX, sel.size)).round().astype(int))
    return ld, sel[pick]


def _overlay_panels(ds) -> list[tuple[str, str, callable]]:
    """(variable, axis label, case -> trace) of the overlay figure, those the store has."""
    panels = [("p_cyl", "cylinder pressure [bar]", lambda i: ds["p_cyl"].values[i] / 1e5),
              ("mdot_blowby", "blow-by [g/s]", lambda i: ds["mdot_blowby"].values[i] * 1e3)]
    if "moft" in ds:
        panels.append(("moft", "MOFT of the top ring [um]",
                       lambda i: ds["moft"].values[i, 0] * 1e6))
    if not missing(ds, ("f_friction_hd", "f_friction_ct")):
        panels.append(("f_friction_hd", "pack friction force [N]", lambda i: (
            ds["f_friction_hd"].values[i] + ds["f_friction_ct"].values[i]).sum(axis=0)))
    return panels


def overlay(ds, out) -> None:
    """Crank-angle traces of a few speeds at one load in one figure."""
    if missing(ds, ("crank_angle", "p_cyl", "mdot_blowby")):
        out.skip("overlay_*", "p_cyl or mdot_blowby not in the store")
        return
    cases = run_cases(ds)
    chosen = overlay_selection(cases)
    if chosen is None:
        out.skip("overlay_*", "no load with two or more engine speeds")
        return
    ld, sel = chosen
    panels = _overlay_panels(ds)
    phi = ds["crank_angle"].values
    fig = figure(8, 2.4 * len(panels) + 0.6)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    cmap = colormaps["viridis"]
    for k, i in enumerate(sel):
        col = cmap(k / max(1, sel.size - 1) * 0.9)
        for ax, (_, label, trace) in zip(axes, panels):
            ax.plot(phi, trace(i), color=col, lw=1.0, label=f"{cases.speed[i]:.0f} rpm")
            ax.set_ylabel(label, fontsize=8)
            ax.grid(alpha=0.3)
    plain_log(axes[0])
    side_legend(axes[0])
    axes[0].set_title(f"operating points overlaid, {pct_label(ld)}")
    crank_axis(axes[-1], phi)
    out.save(fig, f"overlay_{100 * ld:.0f}pct")
