"""Memory budget of a study: the batch size of one chunk, and the largest design that fits.

Two things grow with a study: one model batch (the chunk, sized here so that
its cases fit ``--max-memory``) and what is held for the whole study at once
(the design table while it is sampled, the per-case variables of the store
when it is created and when the sensitivity tables are computed). A design
whose whole-study arrays do not fit the same budget is refused before
anything is sampled, with the largest sample count that fits.
"""
from __future__ import annotations

import re

from .case import Case
from .errors import InputError

DEFAULT_MEMORY_FRACTION = 0.25
BYTES_SAFETY = 4.0          # result arrays + kernel work arrays + store copies per case
# sampling a design holds the unit samples, one column's ppf and its clipped input, and
# the stacked table: 4 float64 per row and parameter
DESIGN_COPIES = 4
# per case, besides its sample row (float64 per parameter): index, name and status
# references and their texts, the converged / cycles flags, and the scalar outputs read
# back together for the sensitivity tables (room for 48 float64 outputs)
STORE_CASE_BYTES = 8 * 64


def parse_bytes(text) -> int:
    """``2GB``, ``512MB``, ``1.5GiB``, ``1e9`` -> bytes (kB/MB/GB decimal, KiB/MiB/GiB binary)."""
    units = {"": 1, "b": 1, "kb": 1e3, "mb": 1e6, "gb": 1e9, "tb": 1e12,
             "kib": 2 ** 10, "mib": 2 ** 20, "gib": 2 ** 30, "tib": 2 ** 40}
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    if not m or m.group(2).lower() not in units:
        raise InputError("--max-memory", "max_memory", text, "not a memory size",
                         "bytes or e.g. 512MB, 2GB, 1.5GiB")
    value = float(m.group(1)) * units[m.group(2).lower()]
    if value < 1:
        raise InputError("--max-memory", "max_memory", text, "out of range", ">= 1 byte")
    return int(value)


def format_bytes(n: float) -> str:
    """Bytes as a short decimal text (``3.2 GB``)."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def default_max_memory() -> int:
    """A safe fraction (25 %) of the physical memory [bytes]."""
    from .batch import physical_memory_bytes

    return int(DEFAULT_MEMORY_FRACTION * physical_memory_bytes())


def case_bytes(case: Case) -> int:
    """Estimated memory of one case in a batch [bytes], float64 times a safety factor:
    the crank-resolved arrays (volumes + rings + 4 traces) and the trace tables; for the
    coupled ring pack also the face traces, the per-case oil traces, the per-ring result
    traces and the limit-cycle window (ringsim_ti.periodic: max_period + 1 pressure
    traces, max_period copies of the two flows and of the face and oil traces), the liner
    grid (film, viscosity, temperature and the start and returned films over the piston's
    travel, the ring pack and one face height below it) and the face film arrays (state
    and work rows over the face nodes)."""
    from .batch import LINER_ARRAYS, case_sizes

    crank, liner_nodes, face_rows = case_sizes(case)
    other = LINER_ARRAYS * liner_nodes + face_rows * case.numerics.profile_nodes
    return int(BYTES_SAFETY * 8 * (crank + other))


def chunk_samples_for(max_memory: int, per_case: int, n_points: int, n_samples: int) -> int:
    """Samples per chunk: as many as fit ``max_memory`` [bytes] at ``per_case`` bytes per
    case and ``n_points`` cases per sample (at least one, at most all)."""
    return int(max(1, min(n_samples, max_memory // max(1, per_case * n_points))))


def study_bytes(rows: int, n_parameters: int, n_points: int) -> int:
    """Memory [bytes] a study holds at once for its whole design: the design table while
    it is sampled and the store's per-case arrays (``rows`` samples x ``n_points`` cases)."""
    design = DESIGN_COPIES * 8 * n_parameters
    store = n_points * (8 * n_parameters + STORE_CASE_BYTES)
    return rows * (design + store)


def check_design_fits(file: str, field: str, value, rows: int, rows_per_sample: int,
                      n_parameters: int, n_points: int, max_memory: int | None) -> None:
    """InputError when a design of ``rows`` samples does not fit the memory budget; the
    message names the largest sample count (``value``'s unit: rows / rows_per_sample) that does."""
    budget = max_memory if max_memory is not None else default_max_memory()
    need = study_bytes(rows, n_parameters, n_points)
    if need <= budget:
        return
    per_sample = study_bytes(rows_per_sample, n_parameters, n_points)
    limit = budget // per_sample
    source = "--max-memory" if max_memory is not None else \
        f"{int(DEFAULT_MEMORY_FRACTION * 100)} % of the physical memory; raise it with --max-memory"
    raise InputError(file, field, value, f"the design ({rows} samples x {n_parameters} "
                     f"parameters x {n_points} point(s)) and its store need {format_bytes(need)} "
                     f"of memory, more than the budget of {format_bytes(budget)} ({source})",
                     f"at most {limit} for this study")
