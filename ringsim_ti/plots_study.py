"""Study-store plots: the study view (parameters, outputs, points), histograms, scatter.

The view reads store schema 3 (one variable per parameter flagged study_parameter, the
``output`` coordinate of the sensitivity tables, ``operating_point`` per case) and the
stores written before it (``sample_value`` (case, parameter), ``case_name`` per point,
outputs flagged ``study_output``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from matplotlib.ticker import MaxNLocator

from .errors import InputError
from .plots_data import ok_mask, parameter_names, strings, units
from .plots_style import display_unit, figure, safe_name, tidy_axis

KNOWN_OUTPUTS = ("blowby", "fmep_pack", "fmep", "moft_min", "loc_total", "p_interring_max")
BINS = 20


@dataclass
class Param:
    """A varied parameter: per-case values [units], nominal and tolerance band (NaN: none)."""
    name: str
    values: np.ndarray
    units: str
    nominal: float
    lower: float
    upper: float
    distribution: str


def _attr(var, key) -> float:
    v = var.attrs.get(key)
    try:
        return float(v)
    except (TypeError, ValueError):
        return np.nan


def _params(ds) -> list[Param]:
    names = parameter_names(ds)
    if names:
        return [Param(n, ds[n].values.astype(float), units(ds, n), _attr(ds[n], "nominal"),
                      _attr(ds[n], "lower"), _attr(ds[n], "upper"),
                      str(ds[n].attrs.get("distribution", ""))) for n in names]
    table = ds["sample_value"].values            # stores before schema 3
    pn = strings(ds, "parameter")
    pu = strings(ds, "parameter_units") if "parameter_units" in ds else ["1"] * len(pn)
    return [Param(n, table[:, j].astype(float), u, np.nan, np.nan, np.nan, "")
            for j, (n, u) in enumerate(zip(pn, pu))]


def design_kind(ds) -> str:
    """The design's kind from the root attributes ('' when not recorded)."""
    raw = ds.attrs.get("design_kind", ds.attrs.get("design", ""))
    try:
        raw = json.loads(raw).get("kind", "")
    except (TypeError, ValueError, AttributeError):
        pass
    return str(raw)


class StudyView:
    """What the study plots need, as arrays over the flat ``case`` dimension."""

    def __init__(self, ds, path: str = "<store>"):
        self.ds, self.path = ds, path
        self.params = _params(ds)
        name = "operating_point" if "operating_point" in ds.variables else "case_name"
        self.point = strings(ds, name) if name in ds.variables else \
            np.array([""] * ds.sizes["case"], dtype=object)
        self.points = list(dict.fromkeys(self.point))
        self.ok = ok_mask(ds)
        self.kind = design_kind(ds)
        self.n_samples = int(ds.attrs.get("samples", len(self.params[0].values) //
                                          max(1, len(self.points)))) if self.params else 0
        self.nominal_run = _nominal_run(path)

    def outputs(self) -> list[str]:
        """Scalar output labels: the ``output`` coordinate, else the flagged variables."""
        if "output" in self.ds.variables:
            return [str(o) for o in strings(self.ds, "output")]
        flagged = [n for n in self.ds.data_vars
                   if int(self.ds[n].attrs.get("study_output", 0)) == 1]
        return flagged or [n for n in KNOWN_OUTPUTS if n in self.ds and self.ds[n].ndim == 1]

    def output(self, label: str) -> tuple[np.ndarray, str]:
        """(values per case, units) of ``label`` ("blowby", "fmep[CR]", ...)."""
        name, _, sub = label.partition("[")
        if name not in self.ds:
            raise InputError(self.path, "output", label, "not in the store",
                             ", ".join(self.outputs()))
        var = self.ds[name]
        if not sub:
            return var.values.astype(float), units(self.ds, name)
        dim = [d for d in var.dims if d != "case"][0]
        idx = list(strings(self.ds, dim)).index(sub.rstrip("]"))
        return var.values[:, idx].astype(float), units(self.ds, name)

    def nominal(self, label: str, y: np.ndarray, point: str) -> tuple[float, str]:
        """The nominal case's value (the store's ``nominal`` group), else the value at the
        sample nearest the parameters' nominal values (distance in units of each
        parameter's sampled spread), and its label; NaN when neither is recorded."""
        value = self._nominal_value(label, point)
        if value is not None:
            return value, "nominal case"
        use = [p for p in self.params if np.isfinite(p.nominal)]
        m = np.flatnonzero((self.point == point) & self.ok & np.isfinite(y))
        if not use or m.size == 0:
            return np.nan, ""
        z = np.stack([(p.values[m] - p.nominal) / (np.std(p.values[m]) or 1.0) for p in use])
        k = m[np.argmin((z ** 2).sum(axis=0))]
        return float(y[k]), "sample nearest the nominal"


    def _nominal_value(self, label: str, point: str) -> float | None:
        run = self.nominal_run
        name, _, sub = label.partition("[")
        if run is None or name not in run or point not in list(strings(run, "case_name")):
            return None
        row = list(strings(run, "case_name")).index(point)
        var = run[name]
        if not sub:
            return float(var.values[row])
        dim = [d for d in var.dims if d != "case"][0]
        return float(var.values[row, list(strings(run, dim)).index(sub.rstrip("]"))])


def _nominal_run(path: str):
    """The store's nominal cases (group ``nominal``, a run store), None if it has none."""
    import h5py
    import xarray as xr

    try:
        with h5py.File(path, "r") as f:
            if "nominal" not in f:
                return None
        return xr.open_dataset(path, engine="h5netcdf", group="nominal").load()
    except (OSError, ValueError, TypeError):
        return None


def _bins(n: int) -> int:
    """Histogram bins: about 3 values per bin, 5 to BINS."""
    return int(np.clip(n // 3, 5, BINS))


def _mask(view: StudyView, y, point) -> np.ndarray:
    return (view.point == point) & view.ok & np.isfinite(y)


def histograms(view: StudyView, out, labels=None) -> None:
    """One figure per output: a histogram per operating point with P5/P50/P95 and the
    value at the nominal parameters."""
    for label in labels or view.outputs():
        y, unit = view.output(label)
        f, shown = display_unit(unit, y[view.ok])
        fig = figure(4.2 * len(view.points) + 0.5, 3.8)
        axes = fig.subplots(1, len(view.points), squeeze=False)[0]
        notes = []
        for ax, point in zip(axes, view.points):
            v = y[_mask(view, y, point)]
            if v.size == 0:
                ax.set_title(f"{point}: no converged case", fontsize=9)
                continue
            q = np.percentile(v, [5, 50, 95])
            ax.hist(v * f, bins=_bins(v.size), color="0.65")
            for val, ls, t in zip(q, ("--", "-", ":"), ("P5", "P50", "P95")):
                ax.axvline(val * f, color="C3", ls=ls, lw=1.2, label=t)
            nom, what = view.nominal(label, y, point)
            if np.isfinite(nom):
                ax.axvline(nom * f, color="black", lw=1.8, label=what)
            ax.legend(fontsize=7)
            ax.set_title(f"{point}\nP5 {q[0] * f:.4g}, P50 {q[1] * f:.4g}, "
                         f"P95 {q[2] * f:.4g} {shown}", fontsize=8)
            ax.set_xlabel(f"{label} [{shown}]")
            ax.set_ylabel("cases [1]")
            tidy_axis(ax)
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            notes.append(f"{label} ({point}): P5 = {q[0]:.6g} {unit}, P50 = {q[1]:.6g} {unit}, "
                         f"P95 = {q[2]:.6g} {unit} ({v.size} cases)")
        out.save(fig, f"hist_{label}", "; ".join(notes))


def parameter_histograms(view: StudyView, out) -> None:
    """Sampled values of each parameter with its nominal value and tolerance band."""
    first = view.point == view.points[0]
    fig = figure(4.0 * len(view.params) + 0.5, 3.8)
    axes = fig.subplots(1, len(view.params), squeeze=False)[0]
    for ax, p in zip(axes, view.params):
        x = p.values[first]
        f, shown = display_unit(p.units, np.concatenate([x, [p.lower, p.upper]]))
        if np.isfinite(p.lower) and np.isfinite(p.upper):
            ax.axvspan(p.lower * f, p.upper * f, color="C2", alpha=0.15, label="tolerance band")
            for edge in (p.lower, p.upper):
                ax.axvline(edge * f, color="C2", ls="--", lw=1)
            pad = 0.12 * (p.upper - p.lower) * f
            ax.set_xlim(p.lower * f - pad, p.upper * f + pad)
        ax.hist(x * f, bins=_bins(x.size), color="0.6")
        if np.isfinite(p.nominal):
            ax.axvline(p.nominal * f, color="black", lw=1.6, label="nominal")
        ax.set_xlabel(f"{p.name} [{shown}]", fontsize=8)
        ax.set_ylabel("samples [1]")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title(p.distribution or p.name, fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        tidy_axis(ax)
    out.save(fig, "hist_parameters")


def scatter(view: StudyView, out, labels=None) -> None:
    """One figure per output: a panel per parameter, a colour per operating point."""
    n = len(view.params)
    cols = min(n, 3)
    rows = -(-n // cols)
    for label in labels or view.outputs():
        y, unit = view.output(label)
        fy, uy = display_unit(unit, y[view.ok])
        fig = figure(4.0 * cols, 3.4 * rows + 0.4)
        axes = fig.subplots(rows, cols, squeeze=False).ravel()
        for ax, p in zip(axes, view.params):
            fx, ux = display_unit(p.units, p.values)
            for k, point in enumerate(view.points):
                m = _mask(view, y, point)
                ax.plot(p.values[m] * fx, y[m] * fy, ".", ms=4, color=f"C{k}", label=point)
            ax.set_xlabel(f"{p.name} [{ux}]", fontsize=8)
            ax.set_ylabel(f"{label} [{uy}]", fontsize=8)
            tidy_axis(ax, 4)
        for ax in axes[n:]:
            ax.axis("off")
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{label} vs the varied parameters ({int(view.ok.sum())} converged cases)",
                     fontsize=10)
        out.save(fig, f"scatter_{safe_name(label)}",
                 f"{label} [{unit}] vs {n} parameters ({int(view.ok.sum())} cases)")


def plot_study(ds, out, path: str = "<store>") -> None:
    """Every study plot the store supports."""
    from . import plots_sens

    view = StudyView(ds, path)
    if not view.params:
        out.skip("study plots", "no varied parameter in the store")
        return
    histograms(view, out)
    parameter_histograms(view, out)
    scatter(view, out)
    plots_sens.sobol_bars(view, out)
    plots_sens.heatmaps(view, out)
