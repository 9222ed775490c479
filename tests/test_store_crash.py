"""Crash safety of the study store: a study SIGKILLed at 20 moments (inside chunk writes,
between them, while creating and finishing the store) resumes to exactly the
uninterrupted result, and no kill touches the bytes of a finished chunk.

The kill moments are deterministic: RINGSIM_TI_KILL_AT names a point of the store's
write sequence (ringsim_ti.study_store) at which the study process SIGKILLs itself.
A gas-flow study of 7 samples in chunks of 2 (4 chunks, the last one partial), with
traces, so that every kind of per-case dataset (1-D, 3-D, texts) is covered."""
from __future__ import annotations

import signal
import subprocess
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import h5py
import numpy as np
import pytest

from study_helpers import assert_same, contents, study_file, study_process
from ringsim_ti.studies import load_study, main as study_main, run_study

N_SAMPLES, CHUNK = 7, 2
CHUNK_ARGS = ("--chunk-samples", str(CHUNK), "--traces", "-q")
STAGES = ("begin", "created", "half_data", "data", "flushed", "stamped", "flagged", "done")
MOMENTS = (["create:done"]
           + [f"chunk:0:{s}" for s in STAGES]                                  # creates outputs
           + ["chunk:1:half_data", "chunk:1:stamped"]
           + [f"chunk:2:{s}" for s in ("half_data", "data", "flushed", "flagged")]
           + ["chunk:3:data", "chunk:3:done"]                                  # the partial one
           + ["finish:tables", "finish:flushed", "finish:done"])


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> tuple[Path, Path]:
    """(study file, uninterrupted reference store)."""
    tmp = tmp_path_factory.mktemp("crash")
    path = study_file(tmp, N_SAMPLES)
    ref = tmp / "reference.h5"
    res = run_study(load_study(path), ref, chunk_samples=CHUNK, traces=True)
    assert res.n_chunks == 4 and res.n_failed == 0
    return path, ref


def killed_run(path: Path, out: Path, moment: str) -> tuple[int, str]:
    proc = study_process(path, out, *CHUNK_ARGS, env={"RINGSIM_TI_KILL_AT": moment},
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


def finished_chunk_bytes(path: Path) -> dict:
    """{(dataset, HDF5 chunk): (file offset, raw bytes)} of the HDF5 chunks of every
    per-case dataset that lie in a chunk marked done, read from the file as bytes."""
    out = {}
    with h5py.File(path, "r") as f:
        done = f["bookkeeping/chunk_done"][()].astype(bool)
        bounds = np.append(f["bookkeeping/chunk_start"][()], f["case"].shape[0])
        names = [n for n, o in f.items() if isinstance(o, h5py.Dataset) and o.ndim
                 and (n == "case" or "case" in o.dims[0].keys())]
        spans = {n: [f[n].id.get_chunk_info(i) for i in range(f[n].id.get_num_chunks())]
                 for n in names}
    with open(path, "rb") as fh:
        for name, infos in spans.items():
            for i, info in enumerate(infos):
                k = np.searchsorted(bounds, info.chunk_offset[0], side="right") - 1
                if done[k]:
                    fh.seek(info.byte_offset)
                    out[name, i] = (info.byte_offset, fh.read(info.size))
    return out


def assert_done_rows_match(killed: Path, ref: Path) -> int:
    """The killed store's finished chunks hold the reference values; returns their count."""
    with h5py.File(killed, "r") as k, h5py.File(ref, "r") as r:
        done = k["bookkeeping/chunk_done"][()].astype(bool)
        starts = k["bookkeeping/chunk_start"][()]
        rows = np.repeat(done, np.diff(np.append(starts, k["case"].shape[0])))
        for name in r:
            if isinstance(r[name], h5py.Dataset) and name in k and r[name].ndim \
                    and r[name].shape[0] == rows.size:
                if "case" in r[name].dims[0].keys():
                    a, b = k[name][()][rows], r[name][()][rows]
                    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
    return int(done.sum())


def test_sigkill_at_20_moments_resumes_to_the_uninterrupted_result(study, tmp_path, capsys):
    path, ref = study
    assert len(MOMENTS) == 20
    outs = {m: tmp_path / f"killed_{i:02d}.h5" for i, m in enumerate(MOMENTS)}
    n_done = {}
    with ThreadPoolExecutor(max_workers=2) as pool:
        jobs = {pool.submit(killed_run, path, outs[m], m): m for m in MOMENTS}
        for job in as_completed(jobs):
            moment = jobs[job]
            rc, err = job.result()
            assert rc == -signal.SIGKILL, (moment, rc, err)     # the moment was reached
            out = outs[moment]
            n_done[moment] = assert_done_rows_match(out, ref)
            before = finished_chunk_bytes(out)
            res = run_study(load_study(path), out, resume=True)
            assert res.chunks_damaged == 0, moment
            assert res.chunks_run == res.n_chunks - n_done[moment], moment
            assert_same(out, ref)
            after = finished_chunk_bytes(out)
            assert all(after[key] == value for key, value in before.items()), moment
    assert "damaged" not in capsys.readouterr().err
    # the moments lie where they are named: before, inside and after the chunk writes
    assert n_done["create:done"] == n_done["chunk:0:stamped"] == 0
    assert n_done["chunk:0:done"] == n_done["chunk:1:stamped"] == 1
    assert n_done["chunk:2:flushed"] == 2 and n_done["chunk:3:data"] == 3
    assert n_done["chunk:3:done"] == n_done["finish:tables"] == 4


def test_kill_while_creating_leaves_no_store(study, tmp_path, capsys):
    """Until its layout is on disk a new store exists only under a temporary name: a kill
    then leaves nothing at the output path, and the next run starts it afresh."""
    path, ref = study
    out = tmp_path / "new.h5"
    rc, err = killed_run(path, out, "create:written")
    assert rc == -signal.SIGKILL, err
    assert not out.exists() and (tmp_path / ".new.h5.creating").exists()
    assert study_main([str(path), "-o", str(out), "--resume", "-q"]) == 2
    assert "no study store to resume" in capsys.readouterr().err
    assert study_main([str(path), "-o", str(out), *CHUNK_ARGS]) == 0
    assert not (tmp_path / ".new.h5.creating").exists()
    assert_same(out, ref)


def test_a_damaged_finished_chunk_is_recomputed(study, tmp_path, capsys):
    """Bytes of a finished chunk changed behind the store's back (a disk error, a bad
    copy): --resume finds the checksum mismatch, says so, and recomputes that chunk."""
    path, ref = study
    out = tmp_path / "damaged.h5"
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r") as f:
        info = f["blowby"].id.get_chunk_info(1)          # the HDF5 chunk of study chunk 1
        assert info.chunk_offset == (CHUNK,) and info.size == CHUNK * 8
        original = f["blowby"][CHUNK:2 * CHUNK].copy()
    with open(out, "r+b") as fh:
        fh.seek(info.byte_offset)
        fh.write(np.array([5e-324, 1.0]).tobytes())
    with h5py.File(out, "r") as f:
        assert not np.array_equal(f["blowby"][CHUNK:2 * CHUNK], original)
    assert study_main([str(path), "-o", str(out), "--resume", "-q"]) == 0
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if "damaged" in ln]
    assert len(lines) == 1 and "chunk 2/4 (cases 2-3)" in lines[0], cap.err
    assert "1 of 4 chunks" in cap.out and "1 of them found damaged" in cap.out
    assert_same(out, ref)


def test_store_layout_tiles_the_study_chunks(study):
    """Every per-case dataset: HDF5 chunks inside one study chunk, all allocated at
    creation, no filter (a compressed chunk would be re-allocated when rewritten)."""
    path, ref = study
    data, root = contents(ref)
    per_case = [n for n, v in data.items() if v[3] and v[3][0] == ["/case"] or n == "case"]
    assert {"blowby", "status", "rings.CR.end_gap", "p_interring", "case"} <= set(per_case)
    with h5py.File(ref, "r") as f:
        bounds = np.append(f["bookkeeping/chunk_start"][()], f["case"].shape[0])
        assert list(bounds) == [0, 2, 4, 6, 7]
        for name in per_case:
            ds = f[name]
            rows = ds.chunks[0]
            assert CHUNK % rows == 0 and ds.compression is None, name
            assert ds.id.get_num_chunks() == -(-N_SAMPLES // rows), name
            assert ds.maxshape[0] is None, name
        assert len(set(f["bookkeeping/chunk_sha256"][()])) == 4
