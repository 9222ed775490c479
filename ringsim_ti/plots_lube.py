"""Run-store plots of the ring pack: film, friction, ring position, fmep and oil consumption.

One colour per ring everywhere (plots_style.ring_colour): HD solid or full colour, CT
dashed or a lighter shade of it.
"""
from __future__ import annotations

import numpy as np

from .plots_data import missing, run_cases, strings
from .plots_style import (PACK, SOURCE_COLOURS, crank_axis, figure, pct_label, plain_log,
                          ring_colour, shade, side_legend)

LUBE = ("ring", "moft", "f_friction_hd", "f_friction_ct")
SOURCES = (("evaporation", "mdot_evaporation", "loc_evaporation"),
           ("blow-back", "mdot_blowback_oil", "loc_blowback"),
           ("throw-off", "mdot_throwoff", "loc_throwoff"),
           ("top land", "mdot_top_land", "loc_top_land"))
CT_SHADE = 0.55        # CT bars: the ring's colour this much lighter


def _why(ds, names) -> str | None:
    gone = missing(ds, names)
    if not gone:
        return None
    return f"{', '.join(gone)} not in the store (a gas-flow store: numerics.physics = gas_flow)"


def lubrication(ds, out) -> None:
    """Per case: MOFT per ring (log) and the friction force HD (solid) / CT (dashed) per
    ring with the pack total."""
    if (why := _why(ds, LUBE)):
        out.skip("lubrication_*", why)
        return
    phi = ds["crank_angle"].values
    rings = list(strings(ds, "ring"))
    hd, ct = ds["f_friction_hd"].values, ds["f_friction_ct"].values
    for i, name in enumerate(run_cases(ds).names):
        fig = figure(8, 7)
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        for j, r in enumerate(rings):
            c = ring_colour(rings, r)
            ax1.plot(phi, ds["moft"].values[i, j] * 1e6, color=c, lw=1.0, label=r)
            ax2.plot(phi, hd[i, j], color=c, lw=1.0, label=f"{r} HD")
            ax2.plot(phi, ct[i, j], color=c, lw=1.0, ls="--", label=f"{r} CT")
        ax2.plot(phi, (hd[i] + ct[i]).sum(axis=0), label="pack total", **PACK)
        ax1.set_ylabel("minimum oil film [um]")
        ax1.set_title(f"{name}: minimum oil film and friction force per ring")
        ax2.set_ylabel("friction force [N]\n(+ towards the crank)")
        crank_axis(ax2, phi)
        plain_log(ax1)
        side_legend(ax1)
        side_legend(ax2)
        ax2.grid(alpha=0.3)
        out.save(fig, f"lubrication_{name}", series="lubrication")


def ring_state(ds, out) -> None:
    """Per case: each ring's position in its groove (ring_flank: +1 on the lower flank,
    -1 on the upper) and, with the ring pack, the oil film each ring leaves on the liner."""
    if missing(ds, ("ring", "ring_flank", "crank_angle")):
        out.skip("ring_state_*", "ring_flank not in the store")
        return
    film = "oil_film_left" in ds
    if not film:
        out.skip("ring_state_* oil-film panel", _why(ds, ("oil_film_left",)))
    phi = ds["crank_angle"].values
    rings = list(strings(ds, "ring"))
    for i, name in enumerate(run_cases(ds).names):
        fig = figure(8, 6.5 if film else 3.8)
        axes = fig.subplots(2 if film else 1, 1, sharex=True, squeeze=False)[:, 0]
        for j, r in enumerate(rings):
            c = ring_colour(rings, r)
            seat = ds["ring_flank"].values[i, j].astype(float)
            axes[0].plot(phi, seat + 3.0 * (len(rings) - 1 - j), color=c, lw=1.2, label=r)
            if film:
                axes[1].plot(phi, ds["oil_film_left"].values[i, j] * 1e6, color=c, lw=1.0,
                             label=r)
        offs = 3.0 * np.arange(len(rings))[::-1]
        axes[0].set_yticks(np.concatenate([offs - 1, offs + 1]),
                           [f"{r} upper" for r in rings] + [f"{r} lower" for r in rings],
                           fontsize=7)
        axes[0].set_title(f"{name}: ring position in its groove")
        if film:
            axes[1].set_ylabel("oil film left on the liner [um]")
            side_legend(axes[1])
        crank_axis(axes[-1], phi)
        for ax in axes:
            ax.grid(alpha=0.3)
        out.save(fig, f"ring_state_{name}", series="ring_state")


def fmep_bars(ds, out) -> None:
    """Per load: HD (ring colour) + CT (lighter) stacked bars per ring and operating point,
    pack totals annotated."""
    if (why := _why(ds, ("ring", "fmep_hd", "fmep_ct"))):
        out.skip("fmep_*pct", why)
        return
    rings = list(strings(ds, "ring"))
    cases = run_cases(ds)
    hd, ct = ds["fmep_hd"].values / 1e3, ds["fmep_ct"].values / 1e3
    width = 0.8 / len(rings)
    for ld, sel in cases.by_load():
        fig = figure(max(6.0, 1.1 * sel.size + 2.5), 4.8)
        ax = fig.subplots()
        x = np.arange(sel.size)
        for j, r in enumerate(rings):
            c = ring_colour(rings, r)
            xs = x - 0.4 + (j + 0.5) * width
            ax.bar(xs, hd[sel, j], width, color=c, label=f"{r} HD")
            ax.bar(xs, ct[sel, j], width, bottom=hd[sel, j], color=shade(c, CT_SHADE),
                   label=f"{r} CT")
        total = (hd[sel] + ct[sel]).sum(axis=1)
        top = (hd[sel] + ct[sel]).max(axis=1)
        for xi, t, h in zip(x, total, top):
            ax.annotate(f"pack {t:.1f} kPa", (xi, h), xytext=(0, 3), textcoords="offset points",
                        ha="center", fontsize=7)
        ax.set_ylim(0, 1.15 * float(top.max()))
        ax.set_xticks(x, cases.tick_labels(sel), rotation=30 if sel.size > 6 else 0)
        ax.set_xlabel("engine speed [rpm]")
        ax.set_ylabel("fmep [kPa]")
        ax.set_title(f"ring fmep, {pct_label(ld)} (HD hydrodynamic, CT asperity contact)",
                     fontsize=10)
        fig.legend(*ax.get_legend_handles_labels(), fontsize=7, loc="outside right upper")
        ax.grid(alpha=0.3, axis="y")
        out.save(fig, f"fmep_{100 * ld:.0f}pct")


def oil_consumption(ds, out) -> None:
    """Per case: oil mass flow into the chamber per source; per load: stacked LOC bars."""
    have = [s for s in SOURCES if s[1] in ds and s[2] in ds]
    if not have:
        out.skip("oil_consumption_*, loc_*pct", _why(ds, [SOURCES[0][1], SOURCES[0][2]]))
        return
    phi = ds["crank_angle"].values
    cases = run_cases(ds)
    for i, name in enumerate(cases.names):
        fig = figure(8, 1.9 * len(have) + 0.8)
        axes = fig.subplots(len(have), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (label, rate, _) in zip(axes, have):
            ax.plot(phi, ds[rate].values[i] * 1e6, lw=1.0, color=SOURCE_COLOURS[label])
            ax.set_ylabel(f"{label}\n[mg/s]", fontsize=8)
            ax.grid(alpha=0.3)
        axes[0].set_title(f"{name}: oil mass flow into the chamber, one cylinder")
        crank_axis(axes[-1], phi)
        out.save(fig, f"oil_consumption_{name}", series="oil_consumption")
    _loc_bars(ds, out, cases, have)


def _loc_bars(ds, out, cases, have) -> None:
    for ld, sel in cases.by_load():
        fig = figure(max(6.0, 0.8 * sel.size + 2.5), 4.6)
        ax = fig.subplots()
        x = np.arange(sel.size)
        bottom = np.zeros(sel.size)
        for label, _, loc in have:
            v = ds[loc].values[sel]
            ax.bar(x, v, 0.6, bottom=bottom, label=label, color=SOURCE_COLOURS[label])
            bottom = bottom + v
        for xi, t in zip(x, bottom):
            ax.annotate(f"{t:.2f}", (xi, t), xytext=(0, 3), textcoords="offset points",
                        ha="center", fontsize=7)
        ax.set_ylim(0, 1.15 * float(bottom.max()) if bottom.max() > 0 else 1)
        ax.set_xticks(x, cases.tick_labels(sel), rotation=30 if sel.size > 6 else 0)
        ax.set_xlabel("engine speed [rpm]")
        ax.set_ylabel("oil consumption [g/h]")
        ax.set_title(f"oil consumption by source, engine total [g/h], {pct_label(ld)}",
                     fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, axis="y")
        out.save(fig, f"loc_{100 * ld:.0f}pct")
