"""Running the documented commands and Python examples (tests/test_docs.py).

Every ``sh`` line and ``python`` block of the README and docs/ runs, in page
order (README first, then docs/ by name), in one scratch directory holding
copies of ``cases/`` and ``scripts/``, so a later example may read what an
earlier one wrote and nothing is written into the checkout. ``ringsim`` runs
as ``python -m ringsim_ti.cli`` of this checkout (the installed console script
may point at another), ``python`` as the interpreter running the tests.

The only changes made to a documented command are the cheap limits of LIMITS,
appended where the command does not set that option itself; the pip install
and pytest steps are checked for what they name (they would install the
package or run this suite again), not run.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py

try:
    import tomllib
except ModuleNotFoundError:          # Python 3.10
    import tomli as tomllib

from helpers import ROOT

# Cheap limits, the one place they are stated (why each is needed):
# - run: a coupled ring-pack case needs 20-60 cycles from the clean start (~0.2 s per
#   case and cycle); 2 cycles run every stage of the cycle, the store and the summary.
#   Cases stopped by this limit are reported failed, so such a run may exit 1 (below).
# - study: the EA111 studies have 32 to 256 samples (the coupled one ~3.5 min cold);
#   2 samples run every stage of a study (nominal warm start, chunk, store, summary).
#   A grid study's size is set by its levels and takes no --samples.
CYCLE_LIMIT = 2
LIMITS = {
    "run": (("--set", f"numerics.max_cycles={CYCLE_LIMIT}"), "numerics.max_cycles="),
    "study": (("--samples", "2"), "--samples"),
}
# Documented commands whose documented outcome is not exit code 0.
EXPECTED_EXIT = {
    # the paired t-tests of the 50 % and 75 % load points reject (docs/limitations.md)
    "python scripts/validate_blowby.py": 1,
}
NOT_RUN = {"pip", "pytest"}       # checked by check_not_run, not executed
TIMEOUT_S = 300


def workdir(tmp: Path) -> Path:
    """A scratch directory with copies of cases/ and scripts/."""
    for name in ("cases", "scripts"):
        shutil.copytree(ROOT / name, tmp / name, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp


def env() -> dict:
    """The environment of every example: this checkout first on the path, no display."""
    e = dict(os.environ, MPLBACKEND="Agg")
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), e.get("PYTHONPATH")]))
    return e


def steps(tokens: list[str]) -> list[list[str]]:
    """A command line split at ``&&`` into its steps."""
    out = [[]]
    for t in tokens:
        if t == "&&":
            out.append([])
        else:
            out[-1].append(t)
    return out


def kind(step: list[str]) -> str | None:
    """'pip' or 'pytest' for a step that is checked instead of run, else None."""
    if step[0] == "pip" or step[:3] == ["python", "-m", "pip"]:
        return "pip"
    if step[:3] == ["python", "-m", "pytest"] or step[0] == "pytest":
        return "pytest"
    return None


def check_not_run(step: list[str]) -> str | None:
    """What is wrong with a pip install or pytest step (None: what it names exists)."""
    if kind(step) == "pytest":
        return None if (ROOT / "tests").is_dir() else "no tests/ directory"
    targets = [t for t in step[step.index("install") + 1:] if not t.startswith("-")]
    with open(ROOT / "pyproject.toml", "rb") as fh:
        extras = tomllib.load(fh)["project"].get("optional-dependencies", {})
    for t in targets:
        path, _, rest = t.partition("[")
        if not (ROOT / path / "pyproject.toml").is_file():
            return f"{t}: no pyproject.toml at {path}"
        missing = [x for x in rest.rstrip("]").split(",") if x and x not in extras]
        if missing:
            return f"{t}: no extra {missing} in pyproject.toml"
    return None


def limited(step: list[str], cwd: Path) -> list[str]:
    """The step with its cheap limit appended (ringsim run / study only)."""
    if step[0] != "ringsim" or len(step) < 2 or step[1] not in LIMITS:
        return step
    extra, present = LIMITS[step[1]]
    if any(t.startswith(present) for t in step):
        return step
    if step[1] == "study" and _design_kind(cwd / step[2]) == "grid":
        return step
    return step + list(extra)


def _design_kind(study: Path) -> str | None:
    with open(study, "rb") as fh:
        return tomllib.load(fh).get("design", {}).get("kind")


def argv(step: list[str]) -> list[str]:
    """``ringsim`` -> this checkout's CLI, ``python`` -> this interpreter."""
    if step[0] == "ringsim":
        return [sys.executable, "-m", "ringsim_ti.cli", *step[1:]]
    if step[0] == "python":
        return [sys.executable, *step[1:]]
    return step


def outputs(step: list[str]) -> list[str]:
    """The paths a step says it writes (``-o`` / ``--output``)."""
    return [step[i + 1] for i, t in enumerate(step[:-1]) if t in ("-o", "--output")]


def run(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env(), capture_output=True, text=True,
                          timeout=TIMEOUT_S)


def only_cycle_limit_failures(store: Path) -> str | None:
    """None if every failed case of a result store failed at the appended cycle limit."""
    with h5py.File(store, "r") as f:
        status = f["status_reason"].asstr()[()]
        bad = [s for s, ok in zip(status, f["converged"][()]) if not ok
               and not s.startswith(f"not periodic after {CYCLE_LIMIT} cycles")]
    return None if not bad else f"cases failed for other reasons than the cycle limit: {bad[:3]}"
