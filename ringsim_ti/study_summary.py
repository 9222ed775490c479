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


def output_names(names: list[str], points: list[str]) -> list[str]:
    """Output keys: the name alone for one operating point, ``name@point`` for several."""
    if len(points) == 1:
        return list(names)
    return [f"{n}@{p}" for n in names for p in points]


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
                       seed: int) -> tuple[dict[str, Variable], dict[str, Variable]]:
    """The store's ``output`` coordinate and (output, parameter) sensitivity variables."""
    res = sensitivity(kind, values, outputs, seed)
    coords = {"output": Variable(("output",), np.array(list(outputs), dtype=object), "1",
                                 "scalar output (name@operating point when a study has several)")}
    variables = {"spearman": Variable(("output", "parameter"), res["spearman"], "1",
                                      "Spearman rank correlation of output and parameter "
                                      "(converged cases)")}
    for _, var, text in SOBOL_TABLES:
        if var in res:
            variables[var] = Variable(("output", "parameter"), res[var], "1",
                                      text + " (SALib, Saltelli design; NaN if a case failed)")
    return coords, variables


# ------------------------------------------------------------------ text summary
def summary(path: Path) -> str:
    """P5/P50/P95 of every scalar output (converged cases) and the rank correlations
    (tables wrapped into blocks of at most summary_table.MAX_WIDTH columns)."""
    import h5py

    with h5py.File(path, "r") as f:
        lines = _percentile_table(f)
        if "spearman" in f:
            params = list(f["parameter"].asstr()[()])
            names = list(f["output"].asstr()[()])
            lines += ["", "Spearman rank correlation [1] (rows: outputs, columns: parameters; "
                      "-: output or parameter constant)"]
            lines += wrapped_table(["output", *params],
                                   _index_rows(names, f["spearman"][()], "+.3f"))
        if "sobol_total" in f:
            lines += ["", "Sobol total index [1]"]
            lines += wrapped_table(["output", *params],
                                   _index_rows(names, f["sobol_total"][()], ".3f"))
    return "\n".join(lines)


def _percentile_table(f) -> list[str]:
    import h5py

    conv = f["converged"][()].astype(bool)
    outs = [n for n, o in f.items() if isinstance(o, h5py.Dataset)
            and int(o.attrs.get("study_output", 0)) == 1]
    rows = []
    for n in outs:
        y = f[n][()][conv]
        y = y[np.isfinite(y)]
        q = np.percentile(y, [5, 50, 95]) if y.size else [np.nan] * 3
        rows.append([n, f[n].attrs["units"], *(f"{v:.5g}" for v in q), str(y.size)])
    return wrapped_table(["output", "unit", "P5", "P50", "P95", "converged cases"], rows)


def _index_rows(names, table: np.ndarray, fmt: str) -> list[list[str]]:
    return [[o, *(format(v, fmt) if np.isfinite(v) else "-" for v in r)]
            for o, r in zip(names, table)]
