"""PNG plots of a result store (reads only the HDF5 file)."""
from __future__ import annotations

import re
from pathlib import Path

import h5py
import numpy as np

from .errors import InputError

REQUIRED = ("crank_angle", "volume", "case_name", "engine_speed", "load", "p_cyl",
            "p_interring", "mdot_blowby", "mdot_blowback", "blowby")
LUBE = ("ring", "moft", "f_friction_hd", "f_friction_ct", "x_inlet", "x_outlet", "fmep_hd",
        "fmep_ct", "fmep")
OIL = ("mdot_evaporation", "mdot_blowback_oil", "mdot_throwoff", "loc_evaporation",
       "loc_blowback", "loc_throwoff", "loc_total")
SOURCES = (("evaporation", "mdot_evaporation", "loc_evaporation"),
           ("blow-back", "mdot_blowback_oil", "loc_blowback"),
           ("throw-off", "mdot_throwoff", "loc_throwoff"))


def _load(path: Path) -> dict:
    try:
        f = h5py.File(path, "r")
    except FileNotFoundError:
        raise InputError(str(path), "", str(path), "store not found") from None
    except OSError as exc:
        raise InputError(str(path), "", str(path), f"not a readable HDF5 file ({exc})") from None
    with f:
        for name in REQUIRED:
            if name not in f:
                raise InputError(str(path), name, "<missing>", "variable needed for the plots "
                                 "is not in the store", "a store written by ringsim run")
        data = {}
        for name in REQUIRED + LUBE + OIL:
            if name not in f:
                continue   # a gas-flow-only store has no lubrication or oil results
            ds = f[name]
            data[name] = ds.asstr()[()] if h5py.check_string_dtype(ds.dtype) else ds[()]
    return data


def _save(fig, path: Path, plt) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _loads_by_speed(d: dict):
    """(load, case indices of that load in speed order) for every load in the store."""
    for ld in np.unique(d["load"]):
        sel = np.flatnonzero(d["load"] == ld)
        yield ld, sel[np.argsort(d["engine_speed"][sel])]


def _tick_labels(d: dict, sel: np.ndarray) -> list[str]:
    """Speeds as bar labels; the case names where one speed occurs more than once."""
    speeds = d["engine_speed"][sel]
    if np.unique(speeds).size == speeds.size:
        return [f"{v:.0f}" for v in speeds]
    return [str(d["case_name"][i]) for i in sel]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def plot_store(store: Path, outdir: Path) -> list[Path]:
    """Write the plots of ``store`` into ``outdir``; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = _load(Path(store))
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    phi = d["crank_angle"]
    files = []
    for i, name in enumerate(d["case_name"]):
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        ax1.plot(phi, d["p_cyl"][i] / 1e5, "k", lw=1.2, label="cylinder")
        for v, vname in enumerate(d["volume"]):
            ax1.plot(phi, d["p_interring"][i, v] / 1e5, lw=1.0, label=str(vname))
        ax1.set_ylabel("pressure [bar]")
        ax1.set_title(f"{name}: cylinder and interring pressures")
        ax1.legend(fontsize=8)
        ax1.grid(alpha=0.3)
        ax2.plot(phi, d["mdot_blowby"][i] * 1e3, lw=1.0, label="blow-by (+ to crankcase)")
        ax2.plot(phi, d["mdot_blowback"][i] * 1e3, lw=1.0, label="blow-back (+ into chamber)")
        ax2.set_ylabel("mass flow [g/s]")
        ax2.set_xlabel("crank angle [deg] (firing TDC at 360)")
        ax2.legend(fontsize=8)
        ax2.grid(alpha=0.3)
        ax2.set_xlim(phi[0], phi[-1] + (phi[1] - phi[0]))
        files.append(_save(fig, outdir / f"pressures_flows_{_safe(str(name))}.png", plt))
    if "moft" in d:
        files += _plot_lubrication(d, outdir, plt)
    if "loc_total" in d:
        files += _plot_oil_consumption(d, outdir, plt)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for ld, sel in _loads_by_speed(d):
        ax.plot(d["engine_speed"][sel], d["blowby"][sel], "o-", label=f"{100 * ld:.0f} % load")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("blow-by [l/min]")
    ax.set_title("blow-by vs speed (engine total, meter conditions)")
    ax.grid(alpha=0.3)
    ax.legend()
    files.append(_save(fig, outdir / "blowby_vs_speed.png", plt))
    return files


def _plot_lubrication(d: dict, outdir: Path, plt) -> list[Path]:
    """MOFT, friction force and wetted profile per case; fmep bars per ring and speed."""
    phi = d["crank_angle"]
    rings = [str(r) for r in d["ring"]]
    files = []
    for i, name in enumerate(d["case_name"]):
        fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        for j, r in enumerate(rings):
            axes[0].semilogy(phi, d["moft"][i, j] * 1e6, lw=1.0, label=r)
            axes[1].plot(phi, (d["f_friction_hd"][i, j] + d["f_friction_ct"][i, j]), lw=1.0,
                         label=r)
            axes[2].plot(phi, d["x_inlet"][i, j] * 1e3, lw=0.8, label=f"{r} inlet")
            axes[2].plot(phi, d["x_outlet"][i, j] * 1e3, lw=0.8, ls="--", label=f"{r} outlet")
        axes[0].set_ylabel("MOFT [um]")
        axes[0].set_title(f"{name}: minimum oil film, friction, wetted profile")
        axes[1].set_ylabel("friction force [N]\n(+ towards crank)")
        axes[2].set_ylabel("wetted ends [mm]\nfrom face centre")
        axes[2].set_xlabel("crank angle [deg] (firing TDC at 360)")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=3)
        files.append(_save(fig, outdir / f"lubrication_{_safe(str(name))}.png", plt))
    for ld, sel in _loads_by_speed(d):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        width = 0.8 / len(rings)
        x = np.arange(sel.size)
        for j, r in enumerate(rings):
            hd = d["fmep_hd"][sel, j] / 1e3
            ct = d["fmep_ct"][sel, j] / 1e3
            ax.bar(x + j * width, hd, width, label=f"{r} HD")
            ax.bar(x + j * width, ct, width, bottom=hd, label=f"{r} CT", alpha=0.6)
        ax.set_xticks(x + 0.4 - width / 2, _tick_labels(d, sel), rotation=90 if sel.size > 8
                      else 0, fontsize=7 if sel.size > 8 else None)
        ax.set_xlabel("engine speed [rpm]")
        ax.set_ylabel("fmep [kPa]")
        ax.set_title(f"ring fmep, {100 * ld:.0f} % load (HD hydrodynamic, CT asperity)")
        ax.legend(fontsize=7, ncol=3)
        ax.grid(alpha=0.3, axis="y")
        files.append(_save(fig, outdir / f"fmep_{100 * ld:.0f}pct.png", plt))
    return files


def _plot_oil_consumption(d: dict, outdir: Path, plt) -> list[Path]:
    """Oil mass flows into the chamber per case; stacked LOC bars per speed (thesis
    Fig. 85-88)."""
    phi = d["crank_angle"]
    files = []
    for i, name in enumerate(d["case_name"]):
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for ax, (label, rate, _) in zip(axes, SOURCES):
            ax.plot(phi, d[rate][i] * 1e6, lw=1.0)
            ax.set_ylabel(f"{label}\n[mg/s]")
            ax.grid(alpha=0.3)
        axes[0].set_title(f"{name}: oil mass flow into the chamber, one cylinder")
        axes[-1].set_xlabel("crank angle [deg] (firing TDC at 360)")
        files.append(_save(fig, outdir / f"oil_consumption_{_safe(str(name))}.png", plt))
    for ld, sel in _loads_by_speed(d):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        x = np.arange(sel.size)
        bottom = np.zeros(sel.size)
        for label, _, loc in SOURCES:
            ax.bar(x, d[loc][sel], 0.6, bottom=bottom, label=label)
            bottom = bottom + d[loc][sel]
        ax.set_xticks(x, _tick_labels(d, sel), rotation=90 if sel.size > 8 else 0,
                      fontsize=7 if sel.size > 8 else None)
        ax.set_xlabel("engine speed [rpm]")
        ax.set_ylabel("oil consumption [g/h]")
        ax.set_title(f"oil consumption by source, engine, {100 * ld:.0f} % load")
        ax.legend()
        ax.grid(alpha=0.3, axis="y")
        files.append(_save(fig, outdir / f"loc_{100 * ld:.0f}pct.png", plt))
    return files
