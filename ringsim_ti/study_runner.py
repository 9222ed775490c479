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
every finished chunk and recomputes damaged ones. A chunk's computation
(:func:`compute_chunk`) is apart from its write: with ``shards``
(:mod:`ringsim_ti.study_dask`) the chunks run elsewhere, and this process writes each
as it finishes.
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
from .results import case_coordinates, outcome_variables
from .schema import REJECTED_PREFIX
from .store import Variable
from .study_file import Study
from .study_identity import check_same_inputs, study_inputs
from .study_lock import StoreLock
from .study_memory import case_bytes, chunk_samples_for, default_max_memory
from .study_store import StudyStore
from .study_summary import output_columns, scalar_outputs, sensitivity_tables
from .study_warm import nominal_result, nominal_warm_start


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
              warn=warn_stderr, command: str | None = None, shards=None,
              chunk_cap: int | None = None) -> StudyOutcome:
    """Run (or continue) a study into the store ``out``; returns counts and timing.

    ``force`` replaces an existing file; ``log`` (a line -> None) gets a line per chunk;
    ``warn`` gets the damaged-chunk reports of a resume (default: stderr); ``command``:
    the command line the store records (default: this process's). ``shards``: where the
    chunks are computed, a callable ``shards(jobs, progress)`` yielding ``(k, (coords,
    variables))`` per finished chunk in any order (ringsim_ti.study_dask); None: here, in
    order. ``chunk_cap``: at most this many samples per chunk when the memory budget
    chooses the chunk size (a new store without ``chunk_samples``)."""
    from .archprobe import resolve_arch
    from .batch import check_study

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
                            chunk_samples, traces, _provenance(arch, command), chunk_cap,
                            nominal_result(study, base_cases, warm, arch))
            damaged = []
            chunk_samples = int(store.f.attrs["chunk_samples"])   # as chosen for the memory
        try:
            n_chunks = store.n_chunks
            jobs = ChunkJobs(study, traces, arch, warm, {c.name: c for c in base_cases})
            n_failed, chunks_run = _run_chunks(store, jobs, quiet, log, shards or _here)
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


def _provenance(arch: str, command: str | None) -> dict:
    from .schema import command_line, provenance

    return provenance("study", arch, command or command_line())


def _create(out: Path, study: Study, inputs: dict, base_cases: list[Case], max_memory,
            chunk_samples, traces: bool, provenance: dict, chunk_cap=None,
            nominal=None) -> StudyStore:
    from .results import resolved_toml
    import scipy

    by_name = {c.name: c for c in base_cases}
    P = len(study.operating_points)
    if chunk_samples is None:
        per_case = max(case_bytes(by_name[o]) for o in study.operating_points)
        chunk_samples = chunk_samples_for(max_memory or default_max_memory(), per_case, P,
                                          study.n_samples)
        chunk_samples = min(chunk_samples, chunk_cap or chunk_samples)
    attrs = {**provenance, "title": "ringsim-ti study", **inputs,
             "resolved_base_cases_toml": resolved_toml(base_cases),
             "chunk_samples": int(chunk_samples), "traces": int(traces),
             "scipy_version": scipy.__version__,
             "comment": "SI units; crank angle 0 = gas-exchange TDC, firing TDC at 360 deg; "
                        "case = sample * n_operating_points + point"}
    coords = {"parameter": Variable(("parameter",), np.array(study.paths, dtype=object), "",
                                    "varied case field (the path --set takes), design order")}
    variables = {**_sample_rows(study, 0, study.n_samples, by_name),
                 **_case_status(study.n_cases)}
    starts = np.arange(0, study.n_samples, chunk_samples) * P
    attrs["nominal"] = ("group 'nominal': the base case at each operating point, run alone"
                        if nominal is not None else "not run (a coupled study without warm "
                        "start runs no nominal case)")
    return StudyStore.create(out, study.n_cases, starts, coords, variables, attrs,
                             None if nominal is None else nominal.store_contents())


STUDY_COORDS = "case_name engine_speed load sample operating_point"


def _sample_rows(study: Study, s0: int, s1: int, base: dict[str, Case]) -> dict[str, Variable]:
    """The design's per-case variables for samples s0:s1 (cases s0 P : s1 P): the case
    coordinates and one variable per varied parameter (named by its path)."""
    P = len(study.operating_points)
    points = [base[o] for o in study.operating_points]
    n = s1 - s0
    out = case_coordinates(study.operating_points * n, [c.operating.speed for c in points] * n,
                           [c.operating.load for c in points] * n)
    out["sample"] = Variable(("case",), np.repeat(np.arange(s0, s1), P), "1",
                             "sample index (row of the design)")
    out["operating_point"] = Variable(("case",), np.array(study.operating_points * n,
                                                          dtype=object), "", "operating point")
    for j, p in enumerate(study.parameters):
        out[p.path] = Variable(("case",), np.repeat(study.values[s0:s1, j], P), p.unit,
                               f"sampled value of {p.path}", _parameter_attrs(p))
    return out


def _parameter_attrs(p) -> dict:
    """CF attributes of a varied parameter: its design description and tolerance band."""
    attrs = {"study_parameter": 1, "coordinates": STUDY_COORDS,
             "distribution": json.dumps(p.describe())}
    d = p.distribution
    if d is not None and d.kind == "tolerance":
        attrs.update(nominal=d.spec["nominal"], valid_min=d.spec["nominal"] - d.spec["tolerance"],
                     valid_max=d.spec["nominal"] + d.spec["tolerance"])
    elif d is not None:
        attrs["nominal"] = d.nominal
    return attrs


def _case_status(n: int, converged=None, cycles=None, period=None, reasons=None,
                 warm=None) -> dict[str, Variable]:
    """converged / cycles / period / status / warm_started of n cases (default: a chunk
    not run yet)."""
    zeros = np.zeros(n, np.int32)
    out = outcome_variables(zeros if converged is None else converged,
                            zeros if cycles is None else cycles,
                            zeros if period is None else period,
                            np.full(n, "", dtype=object) if reasons is None else reasons)
    out["warm_started"] = Variable(("case",), (zeros if warm is None else warm).astype(np.int8),
                                   "1", "1 if the case started from its nominal case's "
                                   "converged state ([design] warm_start, ringsim_ti.warm_start)"
                                   ", 0 if from the clean start",
                                   {"flag_values": np.array([0, 1], np.int8),
                                    "flag_meanings": "clean_start warm_start"})
    for var in out.values():
        var.attrs["coordinates"] = STUDY_COORDS
    return out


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
    intact = store.chunk_done()
    intact[damaged] = False
    rows = store.case_mask(intact)
    for j, path in enumerate(study.paths):
        stored = store.f[path][()] if path in store.f else None
        if stored is None or stored.shape != expected[:, j].shape or \
                not np.array_equal(stored[rows], expected[rows, j]):
            raise InputError(str(store.path), "--resume", path, "the store's samples differ "
                             "from the study's (another sampler version?)",
                             "the same study, seed and sample count")


# ------------------------------------------------------------------ chunks
@dataclass
class ChunkJobs:
    """What computing any chunk needs (picklable: a cluster ships it to its workers):
    the study, traces on/off, the arch, the warm start, the base cases by name, and
    the chunks to compute as (k, first case, end case)."""
    study: Study
    traces: bool
    arch: str
    warm: object                   # study_warm.StudyWarmStart
    base: dict
    todo: list | None = None


def _run_chunks(store: StudyStore, jobs: ChunkJobs, quiet, log, shards):
    """Run every chunk not done, writing each as it comes from ``shards``; returns
    (failed cases in the store, chunks run now)."""
    study = jobs.study
    done = store.chunk_done()
    rows = store.case_mask(done)
    progress = _Progress(study.n_cases, store.n_chunks, quiet)
    progress.add(int(rows.sum()), store.read("converged")[rows],
                 store.read("status_reason")[rows])
    jobs.todo = [(int(k), *store.rows(int(k))) for k in np.flatnonzero(~done)]
    try:
        for k, (coords, variables) in shards(jobs, progress):
            store.write_chunk(k, coords, variables)
            progress.add(len(variables["converged"].data), variables["converged"].data,
                         variables["status_reason"].data)
            if log is not None:
                a, b = store.rows(k)
                log(f"chunk {k + 1}/{store.n_chunks} written (cases {a}-{b - 1}; "
                    f"{progress.done}/{study.n_cases} cases done, {progress.failed} failed)")
    finally:
        progress.close()
    return progress.failed, len(jobs.todo)


def _here(jobs: ChunkJobs, progress):
    """The single-process path: every chunk computed in this process, in order."""
    for k, a, b in jobs.todo:
        yield k, compute_chunk(jobs, a, b, progress.batch(k))


def compute_chunk(jobs: ChunkJobs, a: int, b: int, progress=None) -> tuple[dict, dict]:
    """(coords, variables) of chunk rows a:b, ready for StudyStore.write_chunk: its valid
    cases run as one model batch (``progress(n_invalid)``: its run_model callback)."""
    from .model import run_model

    study = jobs.study
    n = b - a
    P = len(study.operating_points)
    cases, rows, status = _chunk_cases(study, a, b)
    converged, cycles, period, started = (np.zeros(n, np.int32) for _ in range(4))
    coords, variables = {}, {}
    if cases:
        res = run_model(cases, progress=progress(n - len(rows)) if progress else None,
                        arch=jobs.arch, warm=jobs.warm.for_cases(cases))
        status[rows] = np.array(res.status, dtype=object)
        converged[rows] = np.asarray(res.converged).astype(np.int32)
        cycles[rows] = np.asarray(res.cycles).astype(np.int32)
        started[rows] = np.asarray(res.gas.warm_started).astype(np.int32)
        coords, variables = _batch_variables(res, rows, n, jobs.traces)
        period[rows] = variables.pop("period").data[rows]
    variables.update(_case_status(n, converged, cycles, period, status, started))
    variables.update(_sample_rows(study, a // P, b // P, jobs.base))
    return coords, variables


def failed_chunk(jobs: ChunkJobs, a: int, b: int, reason: str) -> tuple[dict, dict]:
    """(coords, variables) of chunk rows a:b whose computation failed: every case status
    failed with ``reason``, outputs left at their fill values."""
    P = len(jobs.study.operating_points)
    variables = _case_status(b - a, reasons=np.full(b - a, reason, dtype=object))
    variables.update(_sample_rows(jobs.study, a // P, b // P, jobs.base))
    return {}, variables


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
            status[(i * P - a):(i * P - a + P)] = f"{REJECTED_PREFIX}{exc.message()}"
            continue
        cases += [resolved[name] for name in study.operating_points]
        rows += range(i * P - a, i * P - a + P)
    return cases, np.array(rows, dtype=np.int64), status


SAMPLE_ROWS = {"case_name", "engine_speed", "load", "cycles", "converged", "status",
               "status_reason", "warm_started"}


def _batch_variables(res, rows: np.ndarray, n: int, traces: bool):
    """(coords, variables) of a model result placed at its chunk rows: every per-case
    variable of the run store but the crank-resolved ones (those too with ``traces``)."""
    coords, variables = {}, {}
    rcoords, rvars = res.store_contents()
    for name, var in rvars.items():
        if name in SAMPLE_ROWS or var.dims[0] != "case":
            continue
        if "crank_angle" in var.dims and not traces:
            continue
        var.attrs["coordinates"] = STUDY_COORDS
        variables[name] = _scatter(var, rows, n)
        for dim in var.dims[1:]:
            coords[dim] = rcoords[dim]
    return coords, variables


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
    return Variable(var.dims, full, var.units, var.long_name, var.attrs)


def _finish(store: StudyStore, study: Study) -> None:
    """Sensitivity tables from the stored results (the same for resumed and whole runs)."""
    P = len(study.operating_points)
    converged = store.read("converged").astype(bool)
    outputs = {}
    for name in sorted(scalar_outputs(store.f)):
        y = store.read(name).astype(np.float64)
        y[~converged] = np.nan
        outputs.update(output_columns(store.f, name, y))
    if not outputs:
        store.finish({}, {}, {})
        return
    per_point = {key: y.reshape(-1, P) for key, y in outputs.items()}
    coords, variables = sensitivity_tables(study.kind, study.values, per_point,
                                           study.operating_points, study.seed)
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

    def batch(self, k: int):
        """``f(n_invalid)``: the run_model progress callback of chunk k (n_invalid of its
        cases did not run)."""
        return lambda n_invalid: self._batch(k, n_invalid)

    def _batch(self, k: int, n_invalid: int):
        def progress(cycle, n_active, n_conv, n_failed):
            self._show(self.done + n_invalid + n_conv + n_failed,
                       f"converged {self.converged + n_conv}, failed "
                       f"{self.failed + n_invalid + n_failed}, chunk {k + 1}/{self.n_chunks}, "
                       f"cycle {cycle}")
        return progress

    def shards(self, finished: int, total: int, rate: float) -> None:
        """A cluster's progress: ``finished`` of ``total`` shards done, ``rate`` [cases/s]."""
        self._show(self.done, f"converged {self.converged}, failed {self.failed}, shards "
                              f"{finished}/{total}, {rate:.3g} cases/s")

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
