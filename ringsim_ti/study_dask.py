"""Studies on a Dask cluster (``ringsim study --workers N`` / ``--scheduler ADDRESS``).

A shard is one study chunk: one Dask task that runs the chunk's cases as one model
batch in its worker (:func:`ringsim_ti.study_runner.compute_chunk`) and returns the
chunk's variables (NumPy arrays). The driver, this process, owns the store: it
writes every shard's rows with ``StudyStore.write_chunk`` as the shard finishes
(the chunks are independent, so any order is crash-safe and ``--resume`` skips the
finished ones as on one machine); workers never open the store.

- One Taichi runtime per worker process: workers run one thread
  (``threads_per_worker=1``; a worker of an existing cluster with more threads is
  refused), ``ti.init`` runs lazily inside the first task, in the thread that
  launches the kernels, and local workers are started with ``spawn`` (never a
  fork after ``ti.init``). Tasks get Cases and NumPy arrays, never Taichi fields.
- The study (design, base cases, warm start) is scattered once to every worker;
  a coupled study's nominal run stays in the driver (ringsim_ti.study_warm) and
  its end state ships with it.
- A shard that raises, or whose worker dies, is retried by Dask (``retries`` =
  RETRIES, and ``distributed.scheduler.allowed-failures`` worker deaths); one that
  still fails is written with every case ``failed`` and the reason in
  ``status_reason``, and the study goes on. Such a chunk counts as done:
  ``--resume`` keeps it (``--force`` runs the study again).
- Shard size: the memory-based chunk size, capped so that there are at least
  SHARDS_PER_WORKER shards per worker, and with ``--traces`` so that a shard's
  result stays under RESULT_BYTES (the model memory of its cases bounds it): results
  travel back through Dask, there are no shard files.
"""
from __future__ import annotations

import math
import os
import threading
from dataclasses import replace
from pathlib import Path

from .errors import InputError

RETRIES = 2                   # Dask retries of a shard that raises (3 tries in all)
SHARDS_PER_WORKER = 2         # chunk size cap: at least this many shards per worker
RESULT_BYTES = 256 << 20      # [B] largest shard result with --traces (memory-based bound)
CONNECT_TIMEOUT_S = 30        # [s] to reach a scheduler and see its first worker
HEARTBEAT_S = 5.0             # [s] progress refresh while no shard finishes
INSTALL = 'pip install "dask[distributed]" (the distributed extra)'


def run_study_dask(study, out: Path, *, scheduler: str | None = None,
                   workers: int | None = None, retries: int = RETRIES, task=None,
                   cpu_threads: int | None = None, **run_args):
    """``run_study`` with its chunks computed as shards on a Dask cluster: the scheduler
    at ``scheduler`` or a local cluster of ``workers`` processes. ``task``: the
    worker-side function (default :func:`compute_shard`, tests wrap it); ``cpu_threads``:
    Taichi's CPU threads per worker (default: Taichi's own, every core of its host, so
    the workers reuse the kernels a single-process run cached); other
    arguments as :func:`ringsim_ti.study_runner.run_study`."""
    from .study_runner import run_study

    with _connect(scheduler, workers) as (client, local_threads):
        cpu_threads = cpu_threads or local_threads
        n_workers = _check_workers(client, scheduler)
        cap = shard_cap(study, n_workers, run_args.get("traces", False))
        shards = DaskShards(client, retries, cpu_threads, task or compute_shard)
        return run_study(study, out, shards=shards, chunk_cap=cap, **run_args)


def shard_cap(study, n_workers: int, traces: bool) -> int:
    """Most samples per shard: SHARDS_PER_WORKER shards per worker at least, and with
    traces a result under RESULT_BYTES."""
    from .case import resolve_cases
    from .study_memory import case_bytes

    cap = max(1, math.ceil(study.n_samples / (SHARDS_PER_WORKER * n_workers)))
    if traces:
        by_name = {c.name: c for c in resolve_cases(study.base)}
        per_sample = sum(case_bytes(by_name[o]) for o in study.operating_points)
        cap = min(cap, max(1, RESULT_BYTES // max(per_sample, 1)))
    return cap


class _connect:
    """Context manager: (client, Taichi CPU threads per worker) of the cluster asked for."""

    def __init__(self, scheduler: str | None, workers: int | None):
        self.scheduler, self.workers = scheduler, workers
        self.cluster = self.client = None

    def __enter__(self):
        distributed = _import_distributed("--scheduler", self.scheduler) if self.scheduler \
            else _import_distributed("--workers", self.workers)
        if self.scheduler:
            self.client = _client(distributed, self.scheduler)
            return self.client, None           # each worker's Taichi uses its host's cores
        self.cluster = local_cluster(self.workers)
        self.client = distributed.Client(self.cluster)
        # Taichi's own thread count (every core) in each local worker too: the thread
        # count is part of Taichi's offline-cache key (measured: a 1-thread process
        # recompiles the kernels a default one cached; ~95 s for the ring pack), and the
        # workers' oversubscription of the cores costs less than that compile
        return self.client, None

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def local_cluster(n_workers: int):
    """A LocalCluster of n worker processes (spawned), one thread each, no dashboard."""
    import dask
    import distributed

    if n_workers < 1:
        raise InputError("--workers", "workers", n_workers, "out of range", ">= 1")
    with dask.config.set({"distributed.worker.multiprocessing-method": "spawn"}):
        return distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                        processes=True, dashboard_address=None)


def _import_distributed(flag: str, value):
    """The distributed module; InputError naming ``flag`` when it is not installed."""
    try:
        import distributed
    except ImportError:
        raise InputError(flag, flag.lstrip("-"), value, "needs Dask distributed, which is "
                         "not installed", INSTALL) from None
    return distributed


def _client(distributed, address: str):
    try:
        client = distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError("--scheduler", "scheduler", address, f"no Dask scheduler answers "
                         f"there ({type(exc).__name__}: {exc})", "the address a running "
                         "dask scheduler prints, e.g. tcp://host:8786") from None
    return client


def _check_workers(client, scheduler: str | None) -> int:
    """The number of workers (waiting for the first one); InputError for a worker with
    more than one thread (one Taichi runtime per process, one thread launching)."""
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
    except TimeoutError:
        raise InputError("--scheduler", "scheduler", scheduler, f"no worker joined within "
                         f"{CONNECT_TIMEOUT_S} s", "a scheduler with running workers") from None
    threads = client.nthreads()
    many = {w: n for w, n in threads.items() if n != 1}
    if many:
        w, n = next(iter(many.items()))
        raise InputError("--scheduler", "worker threads", n, f"worker {w} runs {n} threads "
                         "(one Taichi runtime per process cannot serve two)",
                         "workers started with --nthreads 1")
    return len(threads)


class DaskShards:
    """``shards(jobs, progress)`` for run_study: every chunk of ``jobs.todo`` submitted
    as a task, (k, (coords, variables)) yielded as each finishes (a failed one's
    samples marked failed)."""

    def __init__(self, client, retries: int, cpu_threads: int | None, task):
        self.client, self.retries, self.cpu_threads, self.task = client, retries, \
            cpu_threads, task

    def __call__(self, jobs, progress):
        import time

        import distributed

        if not jobs.todo:
            return
        t0 = time.perf_counter()
        shared = self.client.scatter(replace(jobs, todo=None), broadcast=True, hash=False)
        futures = {self.client.submit(self.task, shared, a, b, self.cpu_threads,
                                      retries=self.retries, pure=False,
                                      key=f"ringsim-shard-{k}-{os.getpid()}-{t0}"): (k, a, b)
                   for k, a, b in jobs.todo}
        pending, finished, cases = set(futures), 0, 0
        try:
            while pending:
                try:                       # wakes up every HEARTBEAT_S: elapsed time shown
                    done, pending = distributed.wait(pending, timeout=HEARTBEAT_S,
                                                     return_when="FIRST_COMPLETED")
                except distributed.TimeoutError:
                    done = set()
                for fut in done:
                    k, a, b = futures.pop(fut)
                    yield k, self._outcome(fut, jobs, k, a, b)
                    finished, cases = finished + 1, cases + b - a
                progress.shards(finished, len(jobs.todo), cases / (time.perf_counter() - t0))
        finally:
            self.client.cancel(list(futures))

    def _outcome(self, fut, jobs, k: int, a: int, b: int):
        from .study_runner import failed_chunk

        try:
            return fut.result()
        except Exception as exc:          # the shard failed every try: its samples fail
            reason = (f"failed: shard {k + 1} (cases {a}-{b - 1}) failed on the cluster, "
                      f"retries used up: {type(exc).__name__}: {exc}")
            return failed_chunk(jobs, a, b, reason)
        finally:
            fut.release()


# ------------------------------------------------------------------ worker side
_runtime = {"thread": None, "lock": threading.Lock()}


def compute_shard(jobs, a: int, b: int, cpu_threads: int | None = None):
    """In a worker: (coords, variables) of chunk rows a:b. Taichi starts here, lazily, in
    the thread that launches the kernels; a second thread of the process is refused."""
    from .runtime import init_taichi
    from .study_runner import compute_chunk

    if not _runtime["lock"].acquire(blocking=False):
        raise RuntimeError("two shards at once in one worker process: start workers with "
                           "--nthreads 1")
    try:
        me = threading.get_ident()
        if _runtime["thread"] not in (None, me):
            raise RuntimeError("Taichi was started by another thread of this worker: start "
                               "workers with --nthreads 1")
        init_taichi(jobs.arch, cpu_threads)
        _runtime["thread"] = me
        return compute_chunk(jobs, a, b)
    finally:
        _runtime["lock"].release()
