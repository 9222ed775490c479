"""The one-screen text ``ringsim check`` prints: of a case file (cases, rings, oil,
surfaces, numerics) or of a study file (parameters, design, chunking, memory).

Every number carries its unit; a field that differs between the cases shows its range.
``--full`` (the resolved TOML) and ``--case NAME`` are the CLI's (ringsim_ti.cli).
"""
from __future__ import annotations

import textwrap

import numpy as np

from .case import Case
from .field_physics import field_physics
from .summary_table import MAX_WIDTH

PHYSICS_TEXT = {"ring_pack": "the coupled ring pack: gas flow, lubrication, friction, fmep, "
                             "oil consumption",
                "gas_flow": "the labyrinth gas flow alone: blow-by, interring pressures"}
# numerics shown by default: (field, unit, scale to the shown unit)
NUMERICS_SHOWN = (("crank_step", "deg", 1.0), ("cycle_tolerance", "", 1.0),
                  ("min_cycles", "", 1.0), ("max_cycles", "", 1.0),
                  ("profile_nodes", "", 1.0), ("liner_node_spacing", "mm", 1e3),
                  ("oil_tolerance", "", 1.0), ("max_period", "", 1.0))


def spread(values, scale: float = 1.0, unit: str = "", fmt: str = ".4g") -> str:
    """One value, or ``lo-hi`` where the cases differ, scaled and with its unit."""
    v = np.asarray(values, dtype=float) * scale
    lo, hi = v.min(), v.max()
    text = format(lo, fmt) if lo == hi else f"{lo:{fmt}}-{hi:{fmt}}"
    return f"{text} {unit}".rstrip()


def _words(values) -> str:
    return "/".join(dict.fromkeys(str(v) for v in values))


def case_table(cases: list[Case]) -> list[str]:
    """One line per case: name, speed [rpm], load [%], trace file."""
    w = max(len("case"), *(len(c.name) for c in cases))
    out = [f"{'case':<{w}}  {'speed [rpm]':>11}  {'load [%]':>8}  trace file"]
    out += [f"{c.name:<{w}}  {c.operating.speed:>11.0f}  {100 * c.operating.load:>8.0f}  "
            f"{c.operating.p_cyl}" for c in cases]
    return out


def ring_lines(cases: list[Case]) -> list[str]:
    """Each ring: kind, height and end gap [mm], its running-face roughness."""
    out = ["rings, top to bottom:"]
    for r in cases[0].ring_names:
        rings = [c.rings[r] for c in cases]
        out.append(f"  {r}: {_words(x.kind for x in rings)}, height "
                   f"{spread([x.height for x in rings], 1e3, 'mm')}, end gap "
                   f"{spread([x.end_gap for x in rings], 1e3, 'mm')}, face Sq "
                   f"{spread([x.surface.sigma for x in rings], 1e6, 'um')}")
    return out


def material_lines(cases: list[Case]) -> list[str]:
    oils = [c.oil for c in cases]
    liner = [c.liner.surface for c in cases]
    return [f"oil: {_words(o.name or '(table)' for o in oils)} (Vogel b "
            f"{spread([o.vogel_b for o in oils], unit='degC')}, density "
            f"{spread([o.density for o in oils], unit='kg/m^3')})",
            f"liner surface: Sq {spread([s.sigma for s in liner], 1e6, 'um')}, Peklenik "
            f"{spread([s.peklenik for s in liner])}"]


def numerics_lines(cases: list[Case], width: int = MAX_WIDTH) -> list[str]:
    """The numerics the selected physics reads, wrapped to ``width``."""
    physics = {c.numerics.physics for c in cases}
    parts = [f"{name} {spread([getattr(c.numerics, name) for c in cases], scale, unit)}"
             for name, unit, scale in NUMERICS_SHOWN
             if field_physics(f"numerics.{name}") & physics]
    return textwrap.wrap("numerics: " + ", ".join(parts), width, subsequent_indent="  ")


def case_file_summary(path, cases: list[Case]) -> str:
    """The compact ``ringsim check`` text of a case file."""
    physics = _words(c.numerics.physics for c in cases)
    lines = [f"# {path}: {len(cases)} case(s), all valid",
             f"physics: {physics} ({PHYSICS_TEXT.get(physics, 'mixed')})", ""]
    lines += case_table(cases) + [""] + ring_lines(cases) + material_lines(cases)
    lines += numerics_lines(cases) + ["", "(--full: every resolved field as TOML; "
                                          "--case NAME: one case)"]
    return "\n".join(lines)


def _distribution_text(prm) -> str:
    if prm.distribution is None:
        return f"grid of {len(prm.grid_values)} values"
    kind, spec = prm.distribution.kind, dict(prm.distribution.spec)
    if kind == "tolerance":
        return (f"tolerance +/- {spec['tolerance']:.4g}, sigma {spec['sigma_fraction']:.3g} "
                "x tolerance")
    spec.pop("nominal", None)
    return f"{kind} (" + ", ".join(f"{k} {v:.4g}" for k, v in spec.items()) + ")"


def parameter_table(study) -> list[str]:
    """One line per parameter: path, unit, distribution, nominal and sampled band."""
    rows = []
    for j, prm in enumerate(study.parameters):
        col = study.values[:, j]
        nominal = (f"{prm.distribution.nominal:.4g}" if prm.distribution is not None
                   else "-")
        rows.append([prm.path, prm.unit or "1", nominal,
                     f"{col.min():.4g} .. {col.max():.4g}", _distribution_text(prm)])
    heads = ["parameter", "unit", "nominal", "sampled band", "distribution"]
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(heads[:-1])]
    fmt = lambda r: "  ".join(v.ljust(w) for v, w in zip(r, widths)) + "  " + r[-1]  # noqa: E731
    return [fmt(heads)] + [fmt(r) for r in rows]


def study_summary(study, base_cases: list[Case], chunk_samples: int, per_case_bytes: int,
                  budget_bytes: int) -> str:
    """The compact ``ringsim check`` text of a study file."""
    from .study_memory import format_bytes

    physics = _words(c.numerics.physics for c in base_cases)
    n_chunks = -(-study.n_samples // chunk_samples)
    lines = [f"# {study.file}: study of {study.n_samples} sample(s) x "
             f"{len(study.operating_points)} point(s) of {study.base.name}, all valid",
             f"physics: {physics} ({PHYSICS_TEXT.get(physics, 'mixed')})",
             f"design: {study.kind}, "
             + ("full factorial" if study.kind == "grid"
                else f"samples {study.samples}, seed {study.seed}")
             + (f", warm start {'on' if study.warm_start else 'off'}"
                if physics == "ring_pack" else ""),
             f"operating points: {', '.join(study.operating_points)}",
             f"cases: {study.n_cases} = {study.n_samples} sample(s) x "
             f"{len(study.operating_points)} point(s)", ""]
    lines += parameter_table(study) + [""]
    lines += [f"chunking: {n_chunks} chunk(s) of up to {chunk_samples} sample(s); about "
              f"{format_bytes(per_case_bytes)} per case, {format_bytes(budget_bytes)} "
              "budget per batch (--max-memory)",
              "", "(--full: also the resolved base cases of the study's points as TOML)"]
    return "\n".join(lines)
