"""What a study store was computed from, and the check that ``--resume`` continues the same study.

A store records, as root attributes, every input that decides its numbers: the
study file's text, the base case file's text, the SHA-256 of each cylinder
pressure trace file the study's operating points read, the SHA-256 of the
built-in oil / material / surface library, the package version, and the design
(samples, seed, distributions, operating points). ``--resume`` recomputes them
and refuses, with one line naming what changed, when any differs: chunks
computed from other inputs would silently mix two studies in one store.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from . import case as case_module
from .case import Case
from .errors import InputError

ALLOWED = "the inputs of the interrupted run; --force starts the study again in this file"


def file_sha256(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def trace_hashes(cases: list[Case]) -> dict[str, str]:
    """{trace file as the case file names it: SHA-256} of the cases' pressure traces."""
    out = {}
    for c in cases:
        path = c.trace_path()
        if c.operating.p_cyl in out:
            continue
        if not path.is_file():
            raise InputError(c.source, "operating.p_cyl", c.operating.p_cyl,
                             f"trace file not found ({path})")
        out[c.operating.p_cyl] = file_sha256(path)
    return out


def package_version() -> str:
    import ringsim_ti

    return ringsim_ti.__version__


def study_inputs(study, base_cases: list[Case]) -> dict[str, str]:
    """The root attributes that identify a study's inputs (see the module docstring)."""
    points = [c for c in base_cases if c.name in study.operating_points]
    return {
        "study_file": str(study.file),
        "study_file_toml": study.text,
        "base_case_file": str(study.base),
        "base_case_toml": study.base.read_text(encoding="utf-8"),
        "trace_files_sha256": json.dumps(trace_hashes(points), sort_keys=True),
        "library_file": str(case_module.LIBRARY_PATH),
        "library_sha256": file_sha256(case_module.LIBRARY_PATH),
        "ringsim_ti_version": package_version(),
        "operating_points": json.dumps(study.operating_points),
        "design": json.dumps(study.design_attrs()),
        "distributions": json.dumps({p.path: p.describe() for p in study.parameters}),
    }


def check_same_inputs(stored, now: dict[str, str], store_path: Path) -> None:
    """InputError naming the first input of ``now`` that differs from the store's ``stored``."""
    def changed(value, reason):
        raise InputError(str(store_path), "--resume", value, reason, ALLOWED)

    if stored.get("ringsim_ti_version") != now["ringsim_ti_version"]:
        changed("ringsim_ti_version", f"the store was started by ringsim-ti "
                f"{stored.get('ringsim_ti_version')}, this is {now['ringsim_ti_version']}")
    if stored.get("library_sha256") != now["library_sha256"]:
        changed(Path(now["library_file"]).name, "the built-in oil/material library "
                f"{now['library_file']} changed since the store was started (SHA-256 differs)")
    for key, what, file_key in (("study_file_toml", "study file", "study_file"),
                                ("base_case_toml", "base case file", "base_case_file")):
        if stored.get(key) != now[key]:
            changed(Path(now[file_key]).name, f"the {what} {now[file_key]} changed since the "
                    f"store was started ({_first_difference(stored.get(key) or '', now[key])})")
    _check_traces(json.loads(stored.get("trace_files_sha256", "{}")),
                  json.loads(now["trace_files_sha256"]), changed)
    for key in ("operating_points", "design", "distributions"):
        if stored.get(key) != now[key]:
            changed(key, "the design differs from the interrupted run's (--samples or --seed "
                    f"given differently): store {_short(stored.get(key))}, now {_short(now[key])}")


def _check_traces(then: dict, now: dict, changed) -> None:
    for name in sorted(set(then) | set(now)):
        if name not in then or name not in now:
            changed(name, "the study reads other trace files than when the store was started")
        if then[name] != now[name]:
            changed(name, "trace file changed since the store was started (SHA-256 "
                    f"{then[name][:12]}... then, {now[name][:12]}... now)")


def _first_difference(a: str, b: str) -> str:
    la, lb = a.splitlines(), b.splitlines()
    for i, (x, y) in enumerate(zip(la, lb), start=1):
        if x != y:
            return f"first difference in line {i}"
    return f"first difference in line {min(len(la), len(lb)) + 1}"


def _short(text, limit: int = 80) -> str:
    text = str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."
