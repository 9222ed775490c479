"""Running a study: chunked model batches into a study store, and ``--resume``.

Each sample is run at every listed operating point (case = sample x point,
``case = sample * n_points + point``); a sample's cases are resolved by
:func:`ringsim_ti.case.resolve_cases` with its ``--set`` strings, so a study
case is the case ``ringsim run BASE --set ...`` runs. All cases of a chunk run
as one :func:`ringsim_ti.model.run_model` batch; chunks are sized to a memory
budget. A coupled study first runs its nominal cases and starts every sample
from their converged state (:mod:`ringsim_ti.study_warm`). One writer per store
(:mod:`ringsim_ti.study_lock`); a resumed study checks its inputs against the
store's (:mod:`ringsim_ti.study_identity`) and its nominal start, re-verifies
every finished chunk and recomputes damaged ones.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .case import Case, resolve_cases
from .errors import InputError
from .store import Variable
from .study_file import Study
from .study_identity import check_same_inputs, study_inputs
from .study_lock import StoreLock
from .study_memory import case_bytes, chunk_samples_for, default_max_memory
from .study_store import StudyStore
from .study_summary import output_names, sensitivity_tables
from .study_warm import nominal_warm_start


@dataclass
class StudyOutcome:
    path: Path
    n_cases: int
    n_failed: int
    n_chunks: int
    chunks_run: int
    chunk_samples: int
    elapsed_s: float
    chunks_damaged: int = 0        # finished chunks found damaged on --resume and recomputed


def warn_stderr(line: str) -> None:
    print(f"ringsim study: {line}", file=sys.stderr, flush=True)


def run_study(study: Study, out: Path, *, resume: bool = False, force: bool = False,
              max_memory: int | None = None, chunk_samples: int | None = None,
              traces: bool = False, arch: str = "cpu", quiet: bool = True, log=None,
              warn=warn_stderr) -> StudyOutcome:
    """Run (or continue) a study into the store ``out``; returns counts and timing.

    ``force`` replaces an existing file; ``log`` (a line -> None) gets a line per chunk;
    ``warn`` gets the damaged-chunk reports of a resume (default: stderr)."""
    from .archprobe import resolve_arch
    from .batch import check_study
    from .model import run_model

    t0 = time.perf_counter()
    resolve_arch(arch)            # an arch this machine lacks: InputError before the store
    check_study(study)            # what `ringsim check` refuses, refused before the store too
    out = Path(out)
    base_cases = resolve_cases(study.base)
    inputs = study_inputs(study, base_cases)     # reads every trace file: errors before output
    with StoreLock(out):
        if not resume:
            _refuse_existing(out, force)
        def nominal():
            return nominal_warm_start(study, base_cases, arch)
        if resume:   # the nominal run only once the store's cheap identity checks passed
            store, chunk_samples, traces, damaged, warm = _reopen(out, study, inputs, traces,
                                                                  warn, nominal)
        else:
            warm = nominal()
            store = _create(out, study, {**inputs, **warm.attrs()}, base_cases, max_memory,
                            chunk_samples, traces)
            damaged = []
            chunk_samples = int(store.f.attrs["chunk_samples"])   # as chosen for the memory
        try:
            n_chunks = store.n_chunks
            n_failed, chunks_run = _run_chunks(store, study, traces, arch, quiet, log, run_model,
                                               warm)
            _finish(store, study)
        finally:
            store.close()
    return StudyOutcome(out, study.n_cases, n_failed, n_chunks, chunks_run, chunk_samples,
                        time.perf_counter() - t0, len(damaged))


# ------------------------------------------------------------------ new store
def _refuse_existing(out: Path, force: bool) -> None:
    if out.exists() and not force:
        raise InputError("-o", "output", str(out), "exists", "a new file, --resume to continue "
                         "that study, or --force to replace it")


def _create(out: Path, study: Study, inputs: dict, base_cases: list[Case], max_memory,
            chunk_samples, traces: bool) -> StudyStore:
    from .results import resolved_toml
    import scipy

    by_name = {c.name: c for c in base_cases}
    P = len(study.operating_points)
    if chunk_samples is None:
        per_case = max(case_bytes(by_name[o]) for o in study.operating_points)
        chunk_samples = chunk_samples_for(max_memory or default_max_memory(), per_case, P,
                                          study.n_samples)
    attrs = {"title": "ringsim-ti study", **inputs,
             "resolved_base_cases_toml": resolved_toml(base_cases),
             "chunk_samples": int(chunk_samples), "traces": int(traces),
             "scipy_version": scipy.__version__,
             "conventions": "SI units; crank angle 0 = gas-exchange TDC, firing TDC at 360 deg; "
                            "case = sample * n_operating_points + point"}
    coords = {"parameter": Variable(("parameter",), np.array(study.paths, dtype=object), "1",
                                    "varied case field (the path --set takes)")}
    variables = {"parameter_units": Variable(("parameter",), np.array(
        [p.unit for p in study.parameters], dtype=object), "1", "SI unit of each varied parameter"),
        **_sample_rows(study, 0, study.n_samples), **_case_status(study.n_cases)}
    starts = np.arange(0, study.n_samples, chunk_samples) * P
    return StudyStore.create(out, study.n_cases, starts, coords, variables, attrs)


def _sample_rows(study: Study, s0: int, s1: int) -> dict[str, Variable]:
    """The design's per-case variables for samples s0:s1 (cases s0 P : s1 P)."""
    P = len(study.operating_points)
    return {
        "sample_value": Variable(("case", "parameter"), np.repeat(study.values[s0:s1], P, axis=0),
                                 ", ".join(f"{p.path}: {p.unit}" for p in study.parameters),
                                 "value of each varied parameter (SI, units per parameter in "
                                 "parameter_units)"),
        "sample": Variable(("case",), np.repeat(np.arange(s0, s1), P), "1",
                           "sample index (row of the design)"),
        "case_name": Variable(("case",), np.array(study.operating_points * (s1 - s0),
                                                  dtype=object), "1", "operating-point name"),
    }


def _case_status(n: int, converged=None, cycles=None, status=None,
                 warm=None) -> dict[str, Variable]:
    """converged / cycles / status / warm_started of n cases (default: a chunk not run
    yet)."""
    return {
        "warm_started": Variable(("case",), np.zeros(n, np.int32) if warm is None else warm,
                                 "1", "1 if the case started from its nominal case's converged "
                                 "state ([design] warm_start, ringsim_ti.warm_start), 0 if from "
                                 "the clean start"),
        "converged": Variable(("case",), np.zeros(n, np.int32) if converged is None else converged,
                              "1", "1 if the cycle converged, else 0 (also 0 for a chunk not "
                              "run yet)"),
        "cycles": Variable(("case",), np.zeros(n, np.int32) if cycles is None else cycles, "1",
                           "cycles computed until periodic"),
        "status": Variable(("case",), np.full(n, "", dtype=object) if status is None else status,
                           "1", "'ok' or the failure reason ('' while the chunk has not run)"),
    }


# ------------------------------------------------------------------ resume
def _reopen(out: Path, study: Study, inputs: dict, traces: bool, warn, nominal):
    """Open a store to continue: same inputs (the study's warm start ``nominal()`` run
    only after the inputs match), finished chunks verified (damaged ones are marked to be
    recomputed). Nothing is written unless every check passes. Returns (store, chunk
    samples, traces, damaged chunks, warm start)."""
    store = StudyStore.open(out)
    try:
        check_same_inputs(store.f.attrs, inputs, out)
        warm = nominal()
        warm.check_stored(store.f.attrs, out)
        stored_traces = bool(int(store.f.attrs["traces"]))
        if traces and not stored_traces:
            raise InputError(str(out), "--traces", True, "the store was started without "
                             "traces", "resume without --traces")
        damaged = store.damaged_chunks()
        _check_samples(store, study, damaged)
        for k in damaged:
            a, b = store.rows(k)
            warn(f"chunk {k + 1}/{store.n_chunks} (cases {a}-{b - 1}) was marked done but its "
                 "data no longer match its SHA-256 checksum (damaged): recomputing it")
        if damaged:
            store.forget_chunks(damaged)
    except BaseException:
        store.close()
        raise
    return store, int(store.f.attrs["chunk_samples"]), stored_traces, damaged, warm


def _check_samples(store: StudyStore, study: Study, damaged: list[int]) -> None:
    """The sample values of the intact finished chunks are the study's (same sampler)."""
    expected = np.repeat(study.values, len(study.operating_points), axis=0)
    stored = store.f["sample_value"][()]
    intact = store.chunk_done()
    intact[damaged] = False
    rows = store.case_mask(intact)
    if stored.shape != expected.shape or not np.array_equal(stored[rows], expected[rows]):
        raise InputError(str(store.path), "--resume", "sample_value", "the store's samples "
                         "differ from the study's (another sampler version?)",
                         "the same study, seed and sample count")


# ------------------------------------------------------------------ chunks
def _run_chunks(store: StudyStore, study: Study, traces, arch, quiet, log, run_model, warm):
    """Run every chunk not done; returns (failed cases in the store, chunks run now)."""
    done = store.chunk_done()
    rows = store.case_mask(done)
    progress = _Progress(study.n_cases, store.n_chunks, quiet)
    progress.add(int(rows.sum()), store.read("converged")[rows], store.read("status")[rows])
    todo = np.flatnonzero(~done)
    try:
        for k in todo:
            _run_chunk(store, study, int(k), traces, arch, progress, run_model, warm)
            if log is not None:
                a, b = store.rows(int(k))
                log(f"chunk {k + 1}/{store.n_chunks} written (cases {a}-{b - 1}; "
                    f"{progress.done}/{study.n_cases} cases done, {progress.failed} failed)")
    finally:
        progress.close()
    return progress.failed, len(todo)


def _run_chunk(store: StudyStore, study: Study, k: int, traces: bool, arch, progress,
               run_model, warm) -> None:
    a, b = store.rows(k)
    n = b - a
    P = len(study.operating_points)
    cases, rows, status = _chunk_cases(study, a, b)
    converged = np.zeros(n, np.int32)
    cycles = np.zeros(n, np.int32)
    started = np.zeros(n, np.int32)
    coords, variables, attrs = {}, {}, {}
    if cases:
        res = run_model(cases, progress=progress.batch(k, n - len(rows)), arch=arch,
                        warm=warm.for_cases(cases))
        status[rows] = np.array(res.status, dtype=object)
        converged[rows] = np.asarray(res.converged).astype(np.int32)
        cycles[rows] = np.asarray(res.cycles).astype(np.int32)
        started[rows] = np.asarray(res.gas.warm_started).astype(np.int32)
        coords, variables, attrs = _batch_variables(res, rows, n, traces)
    variables.update(_case_status(n, converged, cycles, status, started))
    variables.update(_sample_rows(study, a // P, b // P))
    store.write_chunk(k, coords, variables, attrs)
    progress.add(n, converged, status)


def _chunk_cases(study: Study, a: int, b: int) -> tuple[list[Case], np.ndarray, np.ndarray]:
    """The valid cases of chunk rows a:b, their rows in the chunk, and the chunk's status
    (invalid samples marked; the model runs all valid cases once, afterwards)."""
    P = len(study.operating_points)
    cases: list[Case] = []
    rows: list[int] = []
    status = np.full(b - a, "", dtype=object)
    for i in range(a // P, b // P):
        try:
            resolved = {c.name: c for c in resolve_cases(study.base, study.sets_for(i),
                                                         only=set(study.operating_points))}
        except InputError as exc:
            status[(i * P - a):(i * P - a + P)] = f"invalid input: {exc.message()}"
            continue
        cases += [resolved[name] for name in study.operating_points]
        rows += range(i * P - a, i * P - a + P)
    return cases, np.array(rows, dtype=np.int64), status


def _batch_variables(res, rows: np.ndarray, n: int, traces: bool):
    """(coords, variables, attrs) of a model result placed at its chunk rows: the scalar
    outputs (flagged study_output) and, with ``traces``, the crank-resolved variables."""
    coords, variables, attrs = {}, {}, {}
    rcoords, rvars = res.store_contents()
    scal = res.scalars()
    for name, var in rvars.items():
        if name in ("converged", "cycles", "status", "case_name", "warm_started") \
                or var.dims[0] != "case":
            continue
        if name in scal or (len(var.dims) > 1 and not traces):
            continue
        variables[name] = _scatter(var, rows, n)
        for dim in var.dims[1:]:
            coords[dim] = rcoords[dim]
    for name, (vals, units, long_name) in scal.items():
        variables[name] = _scatter(Variable(("case",), np.asarray(vals, np.float64), units,
                                            long_name), rows, n)
        attrs[name] = {"study_output": 1}
    return coords, variables, attrs


def _scatter(var: Variable, rows: np.ndarray, n: int) -> Variable:
    """The batch's rows placed at their chunk rows (invalid samples keep fill values)."""
    data = np.asarray(var.data)
    if data.dtype.kind in "UO":
        full = np.full((n,) + data.shape[1:], "", dtype=object)
    elif data.dtype.kind == "f":
        full = np.full((n,) + data.shape[1:], np.nan, dtype=data.dtype)
    else:
        full = np.zeros((n,) + data.shape[1:], dtype=data.dtype)
    full[rows] = data
    return Variable(var.dims, full, var.units, var.long_name)


def _finish(store: StudyStore, study: Study) -> None:
    """Sensitivity tables from the stored results (the same for resumed and whole runs)."""
    P = len(study.operating_points)
    converged = store.read("converged").astype(bool)
    outputs = {}
    for name in sorted(store.names_with_attr("study_output")):
        y = np.where(converged, store.read(name).astype(np.float64), np.nan)
        keys = output_names([name], study.operating_points)
        outputs.update({key: y[j::P] for j, key in enumerate(keys)})
    if not outputs:
        store.finish({}, {}, {})
        return
    coords, variables = sensitivity_tables(study.kind, study.values, outputs, study.seed)
    store.finish(coords, variables, {})


# ------------------------------------------------------------------ progress
class _Progress:
    """Counts of finished cases, and their progress on stderr (ringsim_ti.progress)."""

    def __init__(self, total: int, n_chunks: int, quiet: bool):
        self.done = self.converged = self.failed = 0
        self.n_chunks = n_chunks
        from .progress import Progress   # a bar on a terminal, else plain lines

        self.shown = Progress(total, "ringsim study", quiet=quiet)

    def add(self, n: int, converged: np.ndarray, status: np.ndarray) -> None:
        """n more cases finished (their converged flags and status texts)."""
        self.done += n
        self.converged += int(np.count_nonzero(converged))
        self.failed += int(np.count_nonzero(np.asarray(status, dtype=object) != "ok"))
        self._show(self.done, f"converged {self.converged}, failed {self.failed}")

    def batch(self, k: int, n_invalid: int):
        """The run_model progress callback of chunk k (n_invalid cases did not run)."""
        def progress(cycle, n_active, n_conv, n_failed):
            self._show(self.done + n_invalid + n_conv + n_failed,
                       f"converged {self.converged + n_conv}, failed "
                       f"{self.failed + n_invalid + n_failed}, chunk {k + 1}/{self.n_chunks}, "
                       f"cycle {cycle}")
        return progress

    def _show(self, n: int, text: str) -> None:
        self.shown.update(n, text)

    def close(self) -> None:
        self.shown.close()


def stored_design(path: Path) -> dict | None:
    """The design a store was started with (its --samples / --seed), None if unreadable.
    A lock-free snapshot read: the design attribute is written once, at creation."""
    import h5py

    try:
        with h5py.File(path, "r", locking=False) as f:
            return json.loads(f.attrs["design"])
    except (OSError, KeyError, ValueError, TypeError):
        return None
