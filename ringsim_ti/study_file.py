"""Study files: read and validate a study (TOML) into a :class:`Study` with its sample table.

Every problem is an :class:`~ringsim_ti.errors.InputError` naming the study
file, the field, the value and what is allowed; a sampled value is checked on
the base case exactly as ``--set`` would apply it. A design too large for the
memory budget is refused before it is sampled (:mod:`ringsim_ti.study_memory`).
"""
from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .case import Case, read_toml, resolve_cases
from .field_physics import selected_physics, unused_error, unused_message
from .errors import InputError
from .sampling import DESIGNS, Distribution, design_rows, parse_distribution, sample_table
from .study_memory import check_design_fits

STUDY_KEYS = ("base", "operating_points", "design", "parameters", "meta")
DESIGN_KEYS = ("kind", "samples", "seed", "levels", "warm_start")
DEFAULT_SEED = 0
# coupled ring pack: start each sample from its nominal case's converged state
# (ringsim_ti.warm_start); measured on the EA111 tolerance study (docs/studies.md, Warm start)
DEFAULT_WARM_START = True


@dataclass(frozen=True)
class Parameter:
    """A varied case field: its dotted path, SI unit, and distribution or grid values."""

    path: str
    unit: str
    integer: bool
    distribution: Distribution | None      # None: grid values given explicitly
    grid_values: np.ndarray | None = None

    def describe(self) -> dict:
        out = {"unit": self.unit}
        if self.distribution is not None:
            out.update(distribution=self.distribution.kind, **self.distribution.spec)
        if self.grid_values is not None:
            out["grid_values"] = [float(v) for v in self.grid_values]
        return out

    def set_text(self, value: float) -> str:
        """``PATH=VALUE`` for resolve_cases / --set (repr: read back exactly)."""
        return f"{self.path}={int(value) if self.integer else float(value)!r}"


@dataclass
class Study:
    """A validated study: its files, operating points, design and sample table."""

    file: Path
    text: str
    base: Path
    operating_points: list[str]
    kind: str
    samples: int          # N (saltelli: base samples)
    seed: int
    levels: int | None
    parameters: list[Parameter]
    meta: dict = field(default_factory=dict)
    values: np.ndarray = None        # (n_samples, n_parameters) SI
    warm_start: bool = DEFAULT_WARM_START   # [design] warm_start (coupled ring pack only)
    warnings: list[str] = field(default_factory=list)   # unused parameters (allow_unused)

    @property
    def n_samples(self) -> int:
        return int(self.values.shape[0])

    @property
    def n_cases(self) -> int:
        return self.n_samples * len(self.operating_points)

    @property
    def paths(self) -> list[str]:
        return [p.path for p in self.parameters]

    def design_attrs(self) -> dict:
        d = {"kind": self.kind, "samples": self.samples, "seed": self.seed,
             "n_samples": self.n_samples, "n_operating_points": len(self.operating_points),
             "n_cases": self.n_cases, "case_order": "case = sample * n_operating_points + point",
             "warm_start": self.warm_start}
        if self.kind == "saltelli":
            d["saltelli"] = "SALib.sample.sobol, calc_second_order = false, scrambled; " \
                            "rows = samples x (n_parameters + 2)"
        if self.kind == "grid":
            d["levels"] = [len(p.grid_values) for p in self.parameters]
        return d

    def sets_for(self, i: int) -> list[str]:
        """The ``--set`` strings of sample ``i``."""
        return [p.set_text(v) for p, v in zip(self.parameters, self.values[i])]


# ------------------------------------------------------------------ case fields
def _field_info(path: str, base: Case) -> tuple[str, bool] | None:
    """(unit, is_integer) of a numeric case field at a dotted path, None if there is none."""
    parts = path.split(".")
    tp = Case
    for i, part in enumerate(parts):
        if not dataclasses.is_dataclass(tp):
            return None
        hints = typing.get_type_hints(tp)
        fields = {f.name: f for f in dataclasses.fields(tp) if not f.metadata.get("internal")}
        if part not in fields:
            return None
        ftype = hints[part]
        if typing.get_origin(ftype) is dict:           # rings.<name>
            if i + 1 >= len(parts) or parts[i + 1] not in base.rings:
                return None
            return _leaf(typing.get_args(ftype)[1], parts[i + 2:])
        if i == len(parts) - 1:
            return _numeric(fields[part], ftype)
        tp = ftype
    return None


def _leaf(tp, rest: list[str]):
    for j, part in enumerate(rest):
        if not dataclasses.is_dataclass(tp):
            return None
        hints = typing.get_type_hints(tp)
        fields = {f.name: f for f in dataclasses.fields(tp)}
        if part not in fields:
            return None
        if j == len(rest) - 1:
            return _numeric(fields[part], hints[part])
        tp = hints[part]
    return None


def _numeric(fld, ftype):
    if ftype in (int, float):
        return fld.metadata.get("unit", ""), ftype is int
    return None


def _int_field(file, field_name, value, lo=None):
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InputError(file, field_name, value, "expected an integer",
                             f">= {lo}" if lo is not None else None)
    if lo is not None and value < lo:
        raise InputError(file, field_name, value, "out of range", f">= {lo}")
    return value


def _check_on_base(file: str, study_base: Path, path: str, where: str, value: float,
                   integer: bool, what: str) -> None:
    """The base case must accept PATH=VALUE exactly as --set would."""
    text = f"{path}={int(value) if integer else float(value)!r}"
    try:
        resolve_cases(study_base, [text])
    except InputError as exc:
        raise InputError(file, where, value, f"{what} rejected by the base case "
                         f"({exc.field}: {exc.reason})", exc.allowed) from None


# ------------------------------------------------------------------ the file
def load_study(path, samples: int | None = None, seed: int | None = None,
               max_memory: int | None = None, allow_unused: bool = False) -> Study:
    """Read and validate a study file; ``samples``/``seed`` override the file's;
    ``max_memory`` [bytes] caps the design's size (default 25 % of the physical memory).
    A parameter the base case's numerics.physics does not read is an InputError
    (allow_unused: a message in ``Study.warnings``)."""
    path = Path(path)
    data = read_toml(path)
    file = str(path)
    for key in data:
        if key not in STUDY_KEYS:
            raise InputError(file, key, data[key], "unknown key", "keys: " + ", ".join(STUDY_KEYS))
    base, base_cases = _base_file(data, path)
    ops = _operating_points(data, file, [c.name for c in base_cases])
    base_case = next(c for c in base_cases if c.name == ops[0])
    kind, n, seed, levels = _design(data, file, samples, seed)
    warm = _warm_start(data["design"], file)
    parameters = _parameters(data, file, kind, levels, base, base_case)
    points = [c for c in base_cases if c.name in ops]
    warnings = unused_parameters(file, parameters, points, allow_unused)
    rows = design_rows(kind, n, len(parameters), [len(p.grid_values) for p in parameters]
                       if kind == "grid" else None)
    field_n = "design (grid size)" if kind == "grid" else \
        ("--samples" if samples is not None else "design.samples")
    check_design_fits(file, field_n, rows if kind == "grid" else n, rows,
                      1 if kind == "grid" else rows // n, len(parameters), len(ops), max_memory)
    grid = [p.grid_values for p in parameters] if kind == "grid" else None
    values = sample_table(kind, [p.distribution for p in parameters], n, seed, grid)
    _check_extremes(file, base, parameters, values)
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise InputError(file, "meta", meta, "expected a table")
    return Study(file=path, text=path.read_text(encoding="utf-8"), base=base,
                 operating_points=list(ops), kind=kind, samples=n, seed=seed, levels=levels,
                 parameters=parameters, meta=meta, values=values, warm_start=warm,
                 warnings=warnings)


def unused_parameters(file: str, parameters: list[Parameter], cases: list[Case],
                      allow_unused: bool = False) -> list[str]:
    """InputError for the first parameter the cases' numerics.physics does not read
    (ringsim_ti.field_physics.FIELD_PHYSICS); allow_unused: the messages instead."""
    physics = selected_physics(cases)
    out = []
    for prm in parameters:
        reason = unused_message(prm.path, physics)
        if reason is None:
            continue
        value = (prm.distribution.nominal if prm.grid_values is None
                 else [float(v) for v in prm.grid_values])
        out.append(unused_error(file, f'parameters."{prm.path}"', value, reason, allow_unused))
    return out


def _base_file(data: dict, path: Path) -> tuple[Path, list[Case]]:
    file = str(path)
    if "base" not in data:
        raise InputError(file, "base", "<missing>", "the study names no base case file",
                         'base = "engine_map.toml" (relative to the study file)')
    if not isinstance(data["base"], str):
        raise InputError(file, "base", data["base"], "expected a file name (string)")
    base = path.parent / data["base"]
    if not base.is_file():
        raise InputError(file, "base", data["base"], f"base case file not found ({base})")
    return base, resolve_cases(base)


def _operating_points(data: dict, file: str, names: list[str]) -> list[str]:
    ops = data.get("operating_points", names)
    if isinstance(ops, str):
        ops = [ops]
    if not isinstance(ops, list) or not ops or not all(isinstance(o, str) for o in ops):
        raise InputError(file, "operating_points", ops, "expected a non-empty list of names",
                         "names of the base file's points: " + ", ".join(names))
    for o in ops:
        if o not in names:
            raise InputError(file, "operating_points", o, "no such operating point in "
                             f"{data['base']}", "one of " + ", ".join(names))
    if len(set(ops)) != len(ops):
        raise InputError(file, "operating_points", ops, "a point is listed twice", "unique names")
    return ops


def _design(data: dict, file: str, samples, seed) -> tuple[str, int, int, int | None]:
    """(kind, samples N, seed, levels) of the [design] table and the command-line overrides."""
    design = data.get("design")
    if not isinstance(design, dict):
        raise InputError(file, "design", design if design is not None else "<missing>",
                         "expected a [design] table", "kind = " + " | ".join(DESIGNS))
    for key in design:
        if key not in DESIGN_KEYS:
            raise InputError(file, f"design.{key}", design[key], "unknown key",
                             "keys: " + ", ".join(DESIGN_KEYS))
    kind = design.get("kind")
    if kind not in DESIGNS:
        raise InputError(file, "design.kind", kind if kind is not None else "<missing>",
                         "unknown design", "one of " + ", ".join(DESIGNS))
    where_n = "--samples" if samples is not None else "design.samples"
    n = samples if samples is not None else design.get("samples")
    if kind == "grid":
        if n is not None:
            raise InputError(file, where_n, n, "a grid's size is set by its levels",
                             "leave samples out; give values or levels per parameter")
        n = 0
    elif n is None:
        raise InputError(file, "design.samples", "<missing>", f"required for a {kind} design",
                         ">= 1")
    else:
        n = _int_field(file, where_n, n, 1)
    seed_where = "--seed" if seed is not None else "design.seed"
    seed = _int_field(file, seed_where, seed if seed is not None else
                      design.get("seed", DEFAULT_SEED), 0)
    levels = design.get("levels")
    if levels is not None:
        if kind != "grid":
            raise InputError(file, "design.levels", levels, "levels apply to a grid design only")
        levels = _int_field(file, "design.levels", levels, 2)
    return kind, n, seed, levels


def _warm_start(design: dict, file: str) -> bool:
    """[design] warm_start: a boolean (default DEFAULT_WARM_START)."""
    value = design.get("warm_start", DEFAULT_WARM_START)
    if not isinstance(value, bool):
        raise InputError(file, "design.warm_start", value, "expected true or false",
                         "true: start each coupled sample from its nominal case's converged "
                         "state; false: from the clean start")
    return value


def _parameters(data, file, kind, levels, base: Path, base_case: Case) -> list[Parameter]:
    params_raw = data.get("parameters")
    if not isinstance(params_raw, dict) or not params_raw:
        raise InputError(file, "parameters", params_raw if params_raw is not None else "<missing>",
                         "the study varies no parameter",
                         '[parameters."rings.CR.end_gap"] tables')
    return [_parameter(file, p, table, kind, levels, base, base_case)
            for p, table in params_raw.items()]


def _parameter(file, p, table, kind, levels, base: Path, base_case: Case) -> Parameter:
    where = f'parameters."{p}"'
    info = _field_info(p, base_case)
    if info is None:
        raise InputError(file, where, p, "unknown parameter path (not a numeric field of "
                         f"the base case {base.name})", "numeric case fields as --set "
                         "takes them, e.g. rings.CR.end_gap, liner.surface.sigma, oil.vogel_b")
    unit, integer = info
    if not isinstance(table, dict):
        raise InputError(file, where, table, "expected a table", "distribution = ...")
    if kind == "grid":
        dist, grid_values = _grid_axis(file, where, dict(table), levels)
        if integer and any(not float(v).is_integer() for v in grid_values):
            raise InputError(file, f"{where}.values", list(grid_values), "integer field",
                             "integer values")
        return Parameter(p, unit, integer, dist, grid_values)
    dist = parse_distribution(table, file, where)
    if integer:
        raise InputError(file, where, p, "integer field: a continuous distribution "
                         "cannot sample it", "a grid design with integer values")
    _check_on_base(file, base, p, where, dist.nominal, integer, "nominal value")
    return Parameter(p, unit, integer, dist)


def _grid_axis(file, where, table: dict, levels) -> tuple[Distribution | None, np.ndarray]:
    """A grid parameter: explicit ``values`` or a uniform range with ``levels``."""
    p_levels = table.pop("levels", None)
    if "values" in table:
        vals = table.pop("values")
        if table.keys() - {"distribution"} or table.get("distribution", "values") != "values":
            raise InputError(file, where, sorted(table), "give either values or a uniform "
                             "range with levels", "values = [...]")
        if (not isinstance(vals, list) or not vals or
                any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in vals)):
            raise InputError(file, f"{where}.values", vals, "expected a list of numbers")
        return None, np.array(vals, dtype=np.float64)
    dist = parse_distribution(table, file, where)
    if dist.kind != "uniform":
        raise InputError(file, f"{where}.distribution", dist.kind, "a grid takes explicit "
                         "values or a uniform range", "values = [...] or distribution = "
                         "\"uniform\" with lower, upper, levels")
    nl = p_levels if p_levels is not None else levels
    if nl is None:
        raise InputError(file, f"{where}.levels", "<missing>", "a uniform grid range needs "
                         "levels (here or in [design])", ">= 2")
    nl = _int_field(file, f"{where}.levels", nl, 2)
    return dist, np.linspace(dist.spec["lower"], dist.spec["upper"], nl)


def _check_extremes(file, base: Path, parameters: list[Parameter], values: np.ndarray) -> None:
    """Every sampled value must be a legal value of its field: check the extremes."""
    lo, hi = values.min(axis=0), values.max(axis=0)
    for j, prm in enumerate(parameters):
        for v in (lo[j], hi[j]):
            _check_on_base(file, base, prm.path, f'parameters."{prm.path}"', float(v),
                           prm.integer, "sampled value")
