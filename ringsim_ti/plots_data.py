"""Reading a store for the plots: open it with xarray, tell run from study, flat case view.

Works on store schema 3 (``store_kind`` root attribute, /work/prompts/schema.md) and on
the stores written before it (kind told by the variables present). Every function takes
the flat view (``case`` a plain dimension; a MultiIndex from ``ringsim_ti.open_store``
is reset) and works on ``.values`` arrays.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from .errors import InputError

RUN_VARIABLES = ("crank_angle", "volume", "p_cyl", "blowby")
ALLOWED = "a store written by ringsim run or ringsim study"


def _check_hdf5(path: Path) -> None:
    if not path.is_file():
        raise InputError(str(path), "", str(path), "store not found", ALLOWED)
    try:
        h5py.File(path, "r").close()
    except OSError as exc:
        raise InputError(str(path), "", str(path), f"not a readable HDF5 file ({exc})",
                         ALLOWED) from None


def store_kind(ds, path: Path) -> str:
    """'run' or 'study': the root attribute store_kind, else told by the variables."""
    kind = ds.attrs.get("store_kind")
    if kind in ("run", "study"):
        return str(kind)
    if kind is not None:
        raise InputError(str(path), "store_kind", kind, "unknown store kind", "run, study")
    if "sample_value" in ds or parameter_names(ds):
        return "study"
    missing = [n for n in RUN_VARIABLES if n not in ds.variables]
    if missing:
        raise InputError(str(path), missing[0], "<missing>", "not a ringsim store: no "
                         f"store_kind attribute and {', '.join(missing)} not in the store",
                         ALLOWED)
    return "run"


def flat(ds):
    """``ds`` with ``case`` a plain dimension (a pandas MultiIndex on it is reset)."""
    import pandas as pd

    if "case" in ds.indexes and isinstance(ds.indexes["case"], pd.MultiIndex):
        ds = ds.reset_index("case")
    return ds


@contextmanager
def open_plot_store(path):
    """Yield (flat dataset, kind) of the store at ``path``; bad input is an InputError."""
    import xarray as xr

    path = Path(path)
    _check_hdf5(path)
    try:
        ds = xr.open_dataset(path, engine="h5netcdf", phony_dims="sort")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(str(path), "", str(path), f"not readable as a netCDF-style store "
                         f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})",
                         ALLOWED) from None
    with ds:
        ds = flat(ds)
        yield ds, store_kind(ds, path)


def parameter_names(ds) -> list[str]:
    """The study's varied parameters in design order (schema 3)."""
    if "parameter" in ds.variables and all(str(p) in ds for p in ds["parameter"].values):
        return [str(p) for p in ds["parameter"].values]
    return [n for n in ds.data_vars if int(ds[n].attrs.get("study_parameter", 0)) == 1]


def strings(ds, name) -> np.ndarray:
    return np.array([v.decode() if isinstance(v, bytes) else str(v)
                     for v in np.atleast_1d(ds[name].values)], dtype=object)


def units(ds, name) -> str:
    return str(ds[name].attrs.get("units", "1"))


def missing(ds, names) -> list[str]:
    return [n for n in names if n not in ds.variables]


def ok_mask(ds) -> np.ndarray:
    """Cases whose results count: converged == 1 (all cases when the store has no flag)."""
    n = ds.sizes["case"]
    if "converged" in ds:
        return ds["converged"].values.astype(int) == 1
    return np.ones(n, bool)


@dataclass
class Cases:
    """Per-case labels of a run store."""
    names: np.ndarray      # case_name
    speed: np.ndarray      # engine_speed [rpm]
    load: np.ndarray       # load [1]

    def by_load(self):
        """(load [1], case indices of that load in speed order), loads ascending."""
        for ld in np.unique(self.load):
            sel = np.flatnonzero(self.load == ld)
            yield float(ld), sel[np.argsort(self.speed[sel], kind="stable")]

    def tick_labels(self, sel) -> list[str]:
        """Speeds [rpm] as labels; the case names where one speed occurs twice."""
        sp = self.speed[sel]
        if np.unique(sp).size == sp.size:
            return [f"{v:.0f}" for v in sp]
        return [str(self.names[i]) for i in sel]


def run_cases(ds) -> Cases:
    n = ds.sizes["case"]
    names = strings(ds, "case_name") if "case_name" in ds.variables else \
        np.array([f"case{i}" for i in range(n)], dtype=object)
    speed = ds["engine_speed"].values.astype(float) if "engine_speed" in ds.variables \
        else np.full(n, np.nan)
    load = ds["load"].values.astype(float) if "load" in ds.variables else np.ones(n)
    return Cases(names, speed, load)
