"""The Python API: load cases, run them, run studies, open stores; results as xarray.

    import ringsim_ti as rs
    cases = rs.load_cases("cases/ea111/engine_map.toml",
                          overrides={"rings.CR.end_gap": 0.35e-3, "oil": "0W20"})
    ds = rs.run(cases)                      # xarray.Dataset, the schema of a run store
    ds["blowby"].unstack("case")            # engine_speed x load table [l/min]

Every input goes through the CLI's own validation (an override is turned into the
``--set PATH=VALUE`` text the CLI parses), so a bad value raises the same
:class:`ringsim_ti.errors.InputError` with the same one-line message as
``ringsim run --set``. :func:`run` returns what :func:`open_store` returns for the store
``ringsim run`` writes: the model's variables are written to a temporary store with the
same writer and read back, so dims, attributes and flags are the store's by
construction.
"""
from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .errors import InputError

SUPPORTED_STORE_VERSION = 3


# ------------------------------------------------------------------ cases
def toml_literal(value) -> str:
    """A Python / NumPy value as the TOML text ``--set`` takes (floats exact by repr)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (np.ndarray, list, tuple)):
        items = np.asarray(value, dtype=object).tolist()
        return "[" + ", ".join(toml_literal(v) for v in items) + "]"
    raise InputError("overrides", "<value>", value, f"a {type(value).__name__} is not a case "
                     "value", "numbers, strings, booleans and lists of them")


def override_sets(overrides: Mapping | None) -> list[str]:
    """``{"rings.CR.end_gap": 3.5e-4}`` -> ``["rings.CR.end_gap=0.00035"]``."""
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise InputError("overrides", "<overrides>", overrides, "expected a mapping",
                         "{'rings.CR.end_gap': 0.35e-3, ...}")
    return [f"{path}={toml_literal(value)}" for path, value in overrides.items()]


def load_cases(path, overrides: Mapping | None = None, allow_unused: bool = False) -> list:
    """The validated cases (one per operating point) of a case file with ``overrides``
    (case-file path -> value, e.g. ``{"rings.CR.end_gap": 0.35e-3}``), checked exactly
    as ``ringsim run --set`` checks them; an override the selected physics does not read
    is an error unless ``allow_unused`` (then a warning)."""
    from .batch import check_batch
    from .case import resolve_cases

    sets = override_sets(overrides)
    cases = resolve_cases(Path(path), sets)
    check_batch(cases)
    _check_unused(cases, sets, allow_unused)
    return cases


def _check_unused(cases, sets: list[str], allow_unused: bool) -> None:
    """The CLI's rule for --set: an override the selected physics does not read is an
    InputError (the CLI's message), or with ``allow_unused`` a Python warning."""
    import warnings

    from .field_physics import check_unused

    for message in check_unused(cases, sets, "--set", allow_unused):
        warnings.warn(message, stacklevel=3)


# ------------------------------------------------------------------ runs
def run(cases, overrides: Mapping | None = None, arch: str = "cpu",
        progress: bool = False):
    """Run cases (a list from :func:`load_cases`, or a case-file path) as one batch;
    returns the run store's contents as an :class:`xarray.Dataset` (in memory)."""
    from .archprobe import resolve_arch

    if isinstance(cases, (str, Path)):
        cases = load_cases(cases, overrides)
    elif overrides:
        raise InputError("overrides", "<overrides>", dict(overrides), "given with a list of "
                         "cases", "overrides with a case-file path, or load_cases(path, "
                         "overrides)")
    cases = _validated(cases)
    resolve_arch(arch)
    from .model import run_model
    result = run_model(cases, progress=_progress_bar(len(cases)) if progress else None,
                       arch=arch)
    with tempfile.TemporaryDirectory(prefix="ringsim-api-") as tmp:
        out = write_run_store(Path(tmp) / "run.h5", cases, result, arch=arch,
                              command="python: ringsim_ti.run()")
        with open_store(out) as ds:
            return ds.load()


def _validated(cases) -> list:
    from .batch import check_batch
    from .case import Case, validate_case

    if not isinstance(cases, Sequence) or not cases or \
            not all(isinstance(c, Case) for c in cases):
        raise InputError("cases", "<cases>", cases, "expected a non-empty list of cases",
                         "ringsim_ti.load_cases(path)")
    for c in cases:
        validate_case(c)         # a dataclasses.replace(...) copy is checked like a file
    check_batch(list(cases))
    return list(cases)


def _progress_bar(n: int):
    from tqdm import tqdm

    bar = tqdm(total=n, desc="cases converged", unit="case", leave=False)

    def progress(cycle, n_active, n_conv, n_failed):
        bar.n = n_conv + n_failed
        bar.set_postfix_str(f"cycle {cycle}, active {n_active}")
        bar.refresh()
    return progress


def write_run_store(out: Path, cases: list, result, *, arch: str, command: str,
                    case_file: Path | None = None, sets: Sequence[str] = ()) -> Path:
    """The run store of a model result (the one writer of ``ringsim run`` and :func:`run`)."""
    from .case import read_text
    from .results import resolved_toml
    from .schema import provenance
    from .store import write_store

    coords, variables = result.store_contents()
    attrs = {
        **provenance("run", arch, command),
        "title": "ringsim-ti results",
        "source": "ringsim-ti piston-ring-pack simulation",
        "case_file": str(case_file or ""),
        "case_file_toml": read_text(case_file) if case_file is not None else "",
        "resolved_cases_toml": resolved_toml(cases),
        "set_overrides": "\n".join(sets),
        "comment": "SI units; crank angle 0 = gas-exchange TDC, firing TDC at 360 deg",
    }
    return write_store(out, coords, variables, attrs)


# ------------------------------------------------------------------ studies
def study(path, samples: int | None = None, seed: int | None = None, output=None,
          arch: str = "cpu", resume: bool = False, force: bool = False,
          allow_unused: bool = False, workers: int | None = None,
          scheduler: str | None = None):
    """Run a study file (into ``output``, or a temporary store); returns its contents as
    an in-memory :class:`xarray.Dataset` (see :func:`open_store`). A varied parameter
    the selected physics does not read is an InputError (``allow_unused``: a warning).
    ``workers`` / ``scheduler``: on a Dask cluster, as ``ringsim study --workers`` /
    ``--scheduler``."""
    import warnings

    from .studies import load_study
    from .study_cli import select_runner

    run_study, cluster = select_runner(workers, scheduler)
    st = load_study(Path(path), samples=samples, seed=seed, allow_unused=allow_unused)
    for message in st.warnings:
        warnings.warn(message, stacklevel=2)
    with tempfile.TemporaryDirectory(prefix="ringsim-api-") as tmp:
        out = Path(output) if output is not None else Path(tmp) / "study.h5"
        run_study(st, out, resume=resume, force=force, arch=arch, quiet=True,
                  command="python: ringsim_ti.study()", **cluster)
        with open_store(out) as ds:
            return ds.load()


# ------------------------------------------------------------------ stores
def open_store(path, group: str | None = None):
    """Open a run or study store as an :class:`xarray.Dataset` with ``case`` indexed by
    its natural keys: (sample, operating_point) in a study store, (engine_speed, load) in
    a run store whose points are unique in them (else case_name), so
    ``ds.sel(operating_point=...)`` / ``ds.unstack("case")`` work. ``group="nominal"``:
    a study's nominal cases (its base case at each point, a run store). Refuses a store
    of another schema version with a one-line :class:`InputError`."""
    import xarray as xr

    path = Path(path)
    _check_version(path)
    if group is not None:
        _check_group(path, group)
    ds = xr.open_dataset(path, engine="h5netcdf", group=group)
    keys = ["sample", "operating_point"] if ds.attrs.get("store_kind") == "study" \
        and group is None else ["engine_speed", "load"]
    if not _unique_rows(ds, keys):
        keys = ["case_name"]
    return ds.drop_vars("case").set_index(case=keys)


def _unique_rows(ds, keys: list[str]) -> bool:
    if not all(k in ds.coords for k in keys):
        return False
    rows = list(zip(*(ds[k].values.tolist() for k in keys)))
    return len(set(rows)) == len(rows)


def _check_group(path: Path, group: str) -> None:
    import h5py

    with h5py.File(path, "r") as f:
        groups = [k for k, v in f.items() if isinstance(v, h5py.Group) and k != "bookkeeping"]
    if group not in groups:
        raise InputError(str(path), "group", group, "not in the store",
                         ", ".join(groups) if groups else "none (the store has no groups)")


def _check_version(path: Path) -> None:
    import h5py

    from .outpath import HDF5_SIGNATURE

    allowed = f"a store written by ringsim-ti with store_version {SUPPORTED_STORE_VERSION}"
    if not path.is_file():
        raise InputError(str(path), "store", path.name, "no such file", allowed)
    with open(path, "rb") as fh:
        if fh.read(8) != HDF5_SIGNATURE:
            raise InputError(str(path), "store", path.name, "not an HDF5 file", allowed)
    try:
        with h5py.File(path, "r") as f:
            version = f.attrs.get("store_version")
    except OSError as exc:
        raise InputError(str(path), "store", path.name, f"unreadable HDF5 file ({exc})",
                         allowed) from None
    if version is None:
        raise InputError(str(path), "store_version", "<missing>", "not a ringsim-ti store of "
                         "this schema (an older ringsim-ti, or another program, wrote it); "
                         "run the case or study again", allowed)
    if int(version) > SUPPORTED_STORE_VERSION:
        raise InputError(str(path), "store_version", int(version), "written by a newer "
                         "ringsim-ti; upgrade ringsim-ti to read it", allowed)
    if int(version) < SUPPORTED_STORE_VERSION:
        raise InputError(str(path), "store_version", int(version), "written by an older "
                         "ringsim-ti whose layout this version does not read; run it again",
                         allowed)
