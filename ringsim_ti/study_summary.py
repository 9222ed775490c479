"""Sensitivity of a study's outputs, and the text summary of a study store.

Per scalar output and operating point: Spearman rank correlations always (over
the converged cases); Sobol first-order and total indices (SALib, Saltelli
design without second-order terms) when the design is ``saltelli``. A Sobol
index needs every row, so an output with a failed case gets NaN indices.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .store import Variable
from .summary_table import wrapped_table

SOBOL_TABLES = (("S1", "sobol_first", "first-order Sobol index"),
                ("ST", "sobol_total", "total Sobol index"),
                ("S1_conf", "sobol_first_conf", "95 % bootstrap half-width of sobol_first"),
                ("ST_conf", "sobol_total_conf", "95 % bootstrap half-width of sobol_total"))


def spearman(values: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman rank correlation of y with each column of values (finite y only)."""
    from scipy import stats

    ok = np.isfinite(y)
    out = np.full(values.shape[1], np.nan)
    if ok.sum() < 3:
        return out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for j in range(values.shape[1]):
            x = values[ok, j]
            if np.ptp(x) > 0 and np.ptp(y[ok]) > 0:
                out[j] = stats.spearmanr(x, y[ok]).statistic
    return out


def sobol_indices(y: np.ndarray, d: int, seed: int) -> dict[str, np.ndarray]:
    """First-order and total Sobol indices (with 95 % bootstrap half-widths) from the
    outputs of a Saltelli design in sample order (SALib.analyze.sobol)."""
    from SALib.analyze import sobol as salib_sobol

    nan = np.full(d, np.nan)
    if not np.all(np.isfinite(y)) or np.ptp(y) == 0:
        return {"S1": nan, "ST": nan, "S1_conf": nan, "ST_conf": nan}
    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = salib_sobol.analyze(problem, np.asarray(y, dtype=np.float64), calc_second_order=False,
                                seed=seed)
    return {k: np.asarray(r[k], dtype=np.float64) for k in ("S1", "ST", "S1_conf", "ST_conf")}


def sensitivity(kind: str, values: np.ndarray, outputs: dict[str, np.ndarray],
                seed: int) -> dict[str, np.ndarray]:
    """(output, parameter) tables: spearman always; sobol_* for a Saltelli design.

    ``values`` (rows, d) is the sample table, ``outputs`` name -> (rows,) with
    NaN where a case failed."""
    d = values.shape[1]
    names = list(outputs)
    res = {"spearman": np.stack([spearman(values, outputs[n]) for n in names])}
    if kind == "saltelli":
        idx = [sobol_indices(outputs[n], d, seed) for n in names]
        for key, var, _ in SOBOL_TABLES:
            res[var] = np.stack([i[key] for i in idx])
    return res


def sensitivity_tables(kind: str, values: np.ndarray, outputs: dict[str, np.ndarray],
                       points: list[str], seed: int) -> tuple[dict, dict]:
    """The store's ``point`` and ``output`` coordinates and the (point, output, parameter)
    sensitivity variables; ``outputs``: label -> (samples, points) values."""
    per_point = [sensitivity(kind, values, {k: y[:, j] for k, y in outputs.items()}, seed)
                 for j in range(len(points))]
    coords = {"point": Variable(("point",), np.array(points, dtype=object), "",
                                "operating point of the sensitivity tables"),
              "output": Variable(("output",), np.array(list(outputs), dtype=object), "",
                                 "scalar output (name[ring or volume] for per-ring and "
                                 "per-volume outputs)")}
    dims = ("point", "output", "parameter")
    variables = {"spearman": Variable(dims, np.stack([r["spearman"] for r in per_point]), "1",
                                      "Spearman rank correlation of output and parameter "
                                      "(converged cases)")}
    for _, var, text in SOBOL_TABLES:
        if var in per_point[0]:
            variables[var] = Variable(dims, np.stack([r[var] for r in per_point]), "1",
                                      text + " (SALib, Saltelli design; NaN if a case failed)")
    return coords, variables


# ------------------------------------------------------------------ text summary
def summary(path: Path) -> str:
    """P5/P50/P95 of every scalar output (converged cases) and the rank correlations per
    operating point (tables wrapped into blocks of at most summary_table.MAX_WIDTH
    columns)."""
    import h5py

    with h5py.File(path, "r") as f:
        lines = _percentile_table(f)
        if "spearman" not in f:
            return "\n".join(lines)
        params = list(f["parameter"].asstr()[()])
        names = list(f["output"].asstr()[()])
        for j, point in enumerate(f["point"].asstr()[()]):
            lines += ["", f"Spearman rank correlation [1] at {point} (rows: outputs, columns: "
                      "parameters; -: output or parameter constant)"]
            lines += wrapped_table(["output", *params],
                                   _index_rows(names, f["spearman"][j], "+.3f"))
            if "sobol_total" in f:
                lines += ["", f"Sobol total index [1] at {point}"]
                lines += wrapped_table(["output", *params],
                                       _index_rows(names, f["sobol_total"][j], ".3f"))
    return "\n".join(lines)


def scalar_outputs(f) -> list[str]:
    """Names of a store's scalar outputs (``scalar_output = 1``), in file order."""
    import h5py

    return [n for n, o in f.items()
            if isinstance(o, h5py.Dataset) and int(o.attrs.get("scalar_output", 0)) == 1]


def output_columns(f, name: str, y: np.ndarray) -> dict[str, np.ndarray]:
    """A scalar output of store ``f`` as (case,) columns: ``name``, or ``name[label]``
    along its second dimension (ring, volume): the labels of the sensitivity tables."""
    if y.ndim == 1:
        return {name: y}
    labels = f[f[name].dims[1].keys()[0]].asstr()[()]
    return {f"{name}[{label}]": y[:, j] for j, label in enumerate(labels)}


def _percentile_table(f) -> list[str]:
    conv = f["converged"][()].astype(bool)
    point = np.array(f["operating_point"].asstr()[()], dtype=object)
    points = list(dict.fromkeys(point))
    rows = []
    for n in scalar_outputs(f):
        for label, data in output_columns(f, n, f[n][()]).items():
            if not np.isfinite(data).any():
                continue      # not modelled for this label (the oil ring's gas leak paths)
            for p in points:
                y = data[conv & (point == p)]
                y = y[np.isfinite(y)]
                q = np.percentile(y, [5, 50, 95]) if y.size else [np.nan] * 3
                where = f" @{p}" if len(points) > 1 else ""
                rows.append([label + where, f[n].attrs["units"], *(f"{v:.5g}" for v in q),
                             str(y.size)])
    return wrapped_table(["output", "unit", "P5", "P50", "P95", "converged cases"], rows)


def _index_rows(names, table: np.ndarray, fmt: str) -> list[list[str]]:
    return [[o, *(format(v, fmt) if np.isfinite(v) else "-" for v in r)]
            for o, r in zip(names, table)]
