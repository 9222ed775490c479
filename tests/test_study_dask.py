"""Studies on a Dask cluster (ringsim_ti.study_dask): a 2-worker store equals the
single-process store value for value; a worker killed mid-shard and a shard that
always raises still give a complete store. Needs the test extra's dask[distributed]."""
from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import cloudpickle
import h5py
import numpy as np
import pytest

from ringsim_ti.schema import STATUS_FAILED, STATUS_OK
from ringsim_ti.studies import load_study, main as study_main, run_study
from ringsim_ti.study_dask import compute_shard, local_cluster, run_study_dask
from helpers import ea111_sections, write_case
from study_helpers import assert_same, study_file

CHUNK = 3                        # 12 samples in 4 chunks (shards)

# the wrapped tasks below travel to the workers by value (the tests directory is not
# on their path)
cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """(study file, its single-process store) of the 12-sample gas-flow study."""
    tmp = tmp_path_factory.mktemp("dask_study")
    path = study_file(tmp, 12)
    ref = tmp / "single.h5"
    assert run_study(load_study(path), ref, chunk_samples=CHUNK).n_chunks == 4
    return path, ref


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 spawned worker processes, one thread each."""
    c = local_cluster(2)
    yield c
    c.close()


def test_two_workers_give_the_single_process_store(reference):
    path, ref = reference
    out = path.parent / "workers.h5"
    assert study_main([str(path), "-o", str(out), "--workers", "2", "--chunk-samples",
                       str(CHUNK), "-q"]) == 0
    assert_same(ref, out)


def kill_once(jobs, a, b, cpu_threads, marker):
    """The shard of chunk 1 SIGKILLs its worker process on its first try (marker file)."""
    if a == CHUNK and not os.path.exists(marker):
        Path(marker).write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return compute_shard(jobs, a, b, cpu_threads)


def test_a_killed_worker_still_gives_the_complete_store(reference, cluster):
    path, ref = reference
    out, marker = path.parent / "killed.h5", path.parent / "killed.pid"
    task = lambda jobs, a, b, threads: kill_once(jobs, a, b, threads, str(marker))  # noqa: E731
    res = run_study_dask(load_study(path), out, scheduler=cluster.scheduler_address,
                         chunk_samples=CHUNK, task=task)
    assert marker.exists() and int(marker.read_text()) not in [os.getpid()]
    assert (res.n_chunks, res.chunks_run, res.n_failed) == (4, 4, 0)
    assert_same(ref, out)


def raise_always(jobs, a, b, cpu_threads, tries):
    """The shard of chunk 2 raises on every try (each try appends a line to ``tries``)."""
    if a == 2 * CHUNK:
        with open(tries, "a") as fh:
            fh.write("try\n")
        raise RuntimeError("boom in this shard")
    return compute_shard(jobs, a, b, cpu_threads)


def test_a_failing_shard_marks_its_samples_failed(reference, cluster):
    path, ref = reference
    out, tries = path.parent / "failing.h5", path.parent / "tries.txt"
    task = lambda jobs, a, b, threads: raise_always(jobs, a, b, threads, str(tries))  # noqa: E731
    res = run_study_dask(load_study(path), out, scheduler=cluster.scheduler_address,
                         chunk_samples=CHUNK, task=task, retries=1)
    assert tries.read_text().count("try") == 2            # retried once by Dask
    assert (res.chunks_run, res.n_failed) == (4, CHUNK)
    bad = np.arange(12) // CHUNK == 2
    with h5py.File(out) as f, h5py.File(ref) as r:
        assert f.attrs["complete"] == 1 and f["bookkeeping/chunk_done"][()].all()
        reasons = f["status_reason"].asstr()[()]
        assert all(t.startswith("failed: shard 3 (cases 6-8)") and "boom in this shard" in t
                   for t in reasons[bad])
        assert (f["status"][()][bad] == STATUS_FAILED).all()
        assert (f["status"][()][~bad] == STATUS_OK).all()
        assert np.isnan(f["blowby"][()][bad]).all()
        assert np.array_equal(f["blowby"][()][~bad], r["blowby"][()][~bad])
        assert np.array_equal(f["rings.CR.end_gap"][()], r["rings.CR.end_gap"][()])


def test_cluster_options_are_checked(reference, monkeypatch, capsys):
    path, _ = reference
    out = path.parent / "refused.h5"
    assert study_main([str(path), "-o", str(out), "--workers", "0"]) == 2
    assert study_main([str(path), "-o", str(out), "--workers", "2", "--scheduler",
                       "tcp://127.0.0.1:8786"]) == 2
    monkeypatch.setitem(sys.modules, "distributed", None)      # as if not installed
    assert study_main([str(path), "-o", str(out), "--workers", "2"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["ringsim: error: --workers: workers = 0: out of range (allowed >= 1)",
                   "ringsim: error: --workers: --workers = 2: not together with --scheduler "
                   "(allowed --workers N for a local cluster, or --scheduler ADDRESS for a "
                   "running one)",
                   "ringsim: error: --workers: workers = 2: needs Dask distributed, "
                   "which is not installed (allowed pip install \"dask[distributed]\" (the "
                   "distributed extra))"]
    assert not out.exists()


def test_resume_on_the_cluster_computes_only_the_missing_chunks(reference, cluster):
    path, ref = reference
    out = path.parent / "resumed.h5"
    out.write_bytes(ref.read_bytes())
    from ringsim_ti.study_store import StudyStore

    store = StudyStore.open(out)
    try:                                 # chunks 1 and 3 lost: zeroed, not done
        for k in (1, 3):
            a, b = store.rows(k)
            store.f["blowby"][a:b] = 0.0
        store.forget_chunks([1, 3])
    finally:
        store.close()
    res = run_study_dask(load_study(path), out, scheduler=cluster.scheduler_address,
                         resume=True)
    assert (res.chunks_run, res.n_chunks, res.chunk_samples) == (2, 4, CHUNK)
    assert_same(ref, out)


def test_api_study_on_a_local_cluster_equals_the_single_process_study(tmp_path):
    """ringsim_ti.study(..., workers=2): the store equals the single-process one."""
    import ringsim_ti as rs

    sections, ops = ea111_sections()
    write_case(tmp_path, sections, ops[-1:], name="base.toml")
    study = tmp_path / "s.toml"
    study.write_text(f'base = "base.toml"\noperating_points = ["{ops[-1]["name"]}"]\n'
                     '[design]\nkind = "latin_hypercube"\nsamples = 4\nseed = 2\n'
                     '[parameters."rings.CR.end_gap"]\ndistribution = "uniform"\n'
                     'lower = 0.2e-3\nupper = 0.4e-3\n')
    one = rs.study(study, output=tmp_path / "one.h5")
    two = rs.study(study, output=tmp_path / "two.h5", workers=2)    # 4 shards of 1 sample
    assert set(one.variables) == set(two.variables)
    for name in one.variables:           # values equal (the HDF5 chunking differs)
        a, b = one[name].values, two[name].values
        assert a.shape == b.shape, name
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            assert (a == b).all(), name
