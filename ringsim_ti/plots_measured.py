"""Measured blow-by (CSV): reading it and finding it next to a store's case file.

Format (cases/ea111/measured_blowby.csv): ``#`` comment lines naming the source, then
the header ``speed_rpm,load_percent,blowby_l_per_min[,accuracy_l_per_min]``; one row
per measured point: engine speed [rpm], load [% of full-load power], blow-by [l/min],
the meter's accuracy [l/min] (optional: error bars).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError

FILE_NAME = "measured_blowby.csv"
COLUMNS = ("speed_rpm", "load_percent", "blowby_l_per_min")
OPTIONAL = "accuracy_l_per_min"


@dataclass
class Measured:
    """Measured blow-by points: speed [rpm], load [1, fraction], blow-by and accuracy
    [l/min] (accuracy NaN where the file gives none)."""
    path: Path
    speed: np.ndarray
    load: np.ndarray
    blowby: np.ndarray
    accuracy: np.ndarray

    def at_load(self, load: float) -> np.ndarray:
        """Row indices at ``load`` [1] (to 0.1 %), in speed order."""
        sel = np.flatnonzero(np.abs(self.load - load) < 1e-3)
        return sel[np.argsort(self.speed[sel], kind="stable")]


def _lines(path: Path) -> list[str]:
    """The header and data lines (no comments, no blank lines)."""
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(str(path), "header", "<missing>", "no header line",
                         ",".join(COLUMNS) + f"[,{OPTIONAL}]")
    return lines


def read_measured(path) -> Measured:
    """Read a measured blow-by CSV; a missing column or a bad value is an InputError."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "--measured", str(path), "file not found",
                         "a CSV file " + ",".join(COLUMNS))
    lines = _lines(path)
    head = [c.strip() for c in lines[0].split(",")]
    for col in COLUMNS:
        if col not in head:
            raise InputError(str(path), col, "<missing>", "column not in the header",
                             ",".join(COLUMNS) + f"[,{OPTIONAL}]")
    try:
        rows = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError as exc:
        raise InputError(str(path), "row", str(exc).splitlines()[0], "not a number",
                         "numbers in every column") from None
    if rows.shape[1] != len(head):
        raise InputError(str(path), "row", f"{rows.shape[1]} columns", "rows and header "
                         "differ in length", f"{len(head)} columns")
    col = {name: rows[:, head.index(name)] for name in head}
    speed, load, bb = (col[c] for c in COLUMNS)
    for name, v, ok in (("speed_rpm", speed, speed > 0), ("load_percent", load, load > 0),
                        ("blowby_l_per_min", bb, bb >= 0)):
        if not np.all(ok & np.isfinite(v)):
            raise InputError(str(path), name, float(v[~(ok & np.isfinite(v))][0]),
                             "out of range", "> 0 (blow-by >= 0)")
    acc = col.get(OPTIONAL, np.full(speed.size, np.nan))
    return Measured(path, speed, load / 100.0, bb, acc)


def case_file_dirs(ds, store: Path) -> list[Path]:
    """Directories where the case file the store records (root attribute case_file) may
    lie: itself if absolute, else from the working directory, then from the store's."""
    recorded = ds.attrs.get("case_file")
    if not recorded:
        return []
    p = Path(str(recorded))
    return [p.parent] if p.is_absolute() else [(Path.cwd() / p).parent,
                                                 (Path(store).parent / p).parent]


def find_measured(ds, store: Path, given: Path | None) -> Measured | None:
    """The measured blow-by to overlay: ``given`` (--measured), else FILE_NAME next to the
    store's case file, else None."""
    if given is not None:
        return read_measured(given)
    for where in case_file_dirs(ds, store):
        if (where / FILE_NAME).is_file():
            return read_measured(where / FILE_NAME)
    return None
