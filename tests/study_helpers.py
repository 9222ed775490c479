"""Shared helpers of the study-store tests: a small gas-flow study, killed runs, and a
value-for-value comparison of two stores."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np

from helpers import ea111_sections, write_case

ROOT = Path(__file__).resolve().parents[1]
POINT = "2500rpm_100%"


def study_file(tmp: Path, n_samples: int = 10, name: str = "study.toml") -> Path:
    """A two-parameter Monte-Carlo study of the one-point EA111 case (gas flow: fast)."""
    _, ops = ea111_sections()
    base = write_case(tmp, ops=[o for o in ops if o["name"] == POINT])
    assert 'physics = "gas_flow"' in base.read_text()
    path = tmp / name
    path.write_text(textwrap.dedent(f"""\
        base = "{base.name}"
        operating_points = ["{POINT}"]
        [design]
        kind = "monte_carlo"
        samples = {n_samples}
        seed = 7
        [parameters."rings.CR.end_gap"]
        distribution = "tolerance"
        nominal = 0.30e-3
        tolerance = 0.10e-3
        sigma_fraction = 0.3333333333333333
        [parameters."rings.SR.side_clearance"]
        distribution = "uniform"
        lower = 30e-6
        upper = 50e-6
        """))
    return path


def study_process(path: Path, out: Path, *args: str, env: dict | None = None,
                  **popen) -> subprocess.Popen:
    """``python -m ringsim_ti.studies PATH -o OUT ARGS`` in the study's directory."""
    full_env = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    return subprocess.Popen([sys.executable, "-m", "ringsim_ti.studies", str(path), "-o", str(out),
                             *args], env=full_env, cwd=path.parent, **popen)


def contents(path: Path) -> tuple[dict, dict]:
    """Every dataset, in groups too (values, dtype, attributes except dimension-scale
    bookkeeping) and every root attribute except the creation time and command line
    (the command names the output file)."""
    skip = {"DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME"}
    data = {}
    with h5py.File(path) as f:
        datasets = []
        f.visititems(lambda n, o: datasets.append((n, o)) if isinstance(o, h5py.Dataset)
                     else None)
        for name, ds in datasets:
            value = ds.asstr()[()] if h5py.check_string_dtype(ds.dtype) else ds[()]
            attrs = {k: v for k, v in ds.attrs.items() if k not in skip}
            dims = [[s.name for s in d.values()] for d in ds.dims]
            data[name] = (np.asarray(value), str(ds.dtype), attrs, dims, ds.maxshape, ds.chunks)
        root = {k: v for k, v in f.attrs.items()
                if k not in ("created", "history", "command_line")}
    return data, root


def assert_same(a: Path, b: Path) -> None:
    """Two stores hold the same datasets, value for value (NaN equal to NaN), with the
    same types, dimensions, chunking and attributes, and the same root attributes."""
    (da, ra), (db, rb) = contents(a), contents(b)
    assert sorted(da) == sorted(db)
    for name in da:
        va, ta, aa, dima, ma, ca = da[name]
        vb, tb, ab, dimb, mb, cb = db[name]
        assert ta == tb and ma == mb and dima == dimb and ca == cb, name
        assert aa.keys() == ab.keys() and all(str(aa[k]) == str(ab[k]) for k in aa), name
        assert va.shape == vb.shape, name
        if va.dtype.kind == "f":
            assert np.array_equal(va, vb, equal_nan=True), name
        else:
            assert np.array_equal(va, vb), name
    assert {k: str(v) for k, v in ra.items()} == {k: str(v) for k, v in rb.items()}


def sample_values(f) -> tuple[list[str], np.ndarray]:
    """(parameter paths, (case, parameter) values) of a study store's named parameter
    variables (an open h5py file)."""
    params = list(f["parameter"].asstr()[()])
    return params, np.stack([f[p][()] for p in params], axis=1)
