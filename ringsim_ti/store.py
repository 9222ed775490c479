"""HDF5 result stores: a netCDF-style contract that xarray and plain h5py read.

The layout is the one schema of :mod:`ringsim_ti.schema` (docs/store.md), all at the
file's root so ``xarray.open_dataset(path, engine="h5netcdf")`` needs no group
argument: HDF5 dimension scales (``case``, ``crank_angle`` [deg], ``volume``, ``ring``)
attached to every variable's axes; ``units``, ``long_name`` and the CF attributes
(``coordinates``, ``flag_values`` / ``flag_meanings``) on every variable; flags as
integers (netCDF readers drop booleans), texts as UTF-8 strings; the provenance
attributes of :func:`ringsim_ti.schema.provenance` at the root.

Why a hand-written writer rather than ``Dataset.to_netcdf(engine="h5netcdf")``: the
study store (:mod:`ringsim_ti.study_store`) fills early-allocated, chunk-aligned
datasets in place chunk by chunk and checksums them for a crash-safe resume, which
``to_netcdf`` cannot do; the run store shares its variable description
(:func:`describe`) so both read alike.

Writes are atomic: the file is written under a temporary name in the target
directory and renamed when complete, so an interrupted run leaves no
half-written store.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

STR = h5py.string_dtype("utf-8")


@dataclass
class Variable:
    dims: tuple[str, ...]
    data: np.ndarray
    units: str
    long_name: str
    attrs: dict = field(default_factory=dict)   # further CF attributes (flag_values, ...)


def describe(ds, var: Variable) -> None:
    """The CF attributes of a dataset: units, long_name and the variable's own."""
    if var.units:                       # texts carry no unit
        ds.attrs["units"] = var.units
    ds.attrs["long_name"] = var.long_name
    for key, value in var.attrs.items():
        ds.attrs[key] = value


def _chunks(shape: tuple[int, ...], itemsize: int) -> tuple[int, ...] | None:
    """Chunk along the leading (case) axis, about 1 MiB per chunk at most."""
    if not shape or 0 in shape:
        return None
    per_case = int(np.prod(shape[1:])) * itemsize if len(shape) > 1 else itemsize
    n = max(1, min(shape[0], 128, (1 << 20) // max(per_case, 1)))
    return (n,) + tuple(shape[1:])


def write_variables(group: h5py.Group, coords: dict[str, Variable],
                    variables: dict[str, Variable], compression: str | None = "gzip") -> None:
    """Coordinates (dimension scales) and variables into an HDF5 group (a file's root, or
    a study store's ``nominal`` group), each described by :func:`describe`."""
    for name, var in coords.items():
        data = np.asarray(var.data)
        ds = group.create_dataset(name, data=data.astype(object) if data.dtype.kind in "UO"
                                  else data, dtype=STR if data.dtype.kind in "UO" else None)
        ds.make_scale(name)
        describe(ds, var)
    for name, var in variables.items():
        data = np.asarray(var.data)
        is_text = data.dtype.kind in "UO"
        kwargs = {}
        if data.ndim >= 1 and data.size > 0 and not is_text:
            kwargs = dict(chunks=_chunks(data.shape, data.dtype.itemsize),
                          maxshape=(None,) + data.shape[1:])
            if compression:
                kwargs.update(compression=compression, shuffle=True)
        ds = group.create_dataset(name, data=data.astype(object) if is_text else data,
                                  dtype=STR if is_text else None, **kwargs)
        for i, dim in enumerate(var.dims):
            ds.dims[i].attach_scale(group[dim])
        describe(ds, var)


def write_store(path: Path, coords: dict[str, Variable], variables: dict[str, Variable],
                attrs: dict[str, str], compression: str | None = "gzip") -> Path:
    """Write coordinates, variables and root attributes atomically to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with h5py.File(tmp, "w", libver=("earliest", "v110")) as f:
            write_variables(f, coords, variables, compression)
            for key, value in attrs.items():
                f.attrs[key] = value
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path

