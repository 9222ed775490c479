"""Resume: a study killed with SIGKILL leaves a readable store holding every finished
chunk, and --resume ends with the contents of an uninterrupted run; --resume refuses
(one line, store untouched) a store of other inputs, a store another study writes, and
a file that is no study store."""
from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

import ringsim_ti
from ringsim_ti import case as case_module
from ringsim_ti.errors import InputError
from ringsim_ti.studies import load_study, main as study_main, run_study
from study_helpers import assert_same, study_file, study_process

N_SAMPLES, CHUNK = 10, 2          # 5 chunks of 2 samples
TRACE = "traces/p_cyl_2500_100.csv"


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    path = study_file(tmp_path, N_SAMPLES)
    killed = tmp_path / "killed.h5"
    proc = study_process(path, killed, "--chunk-samples", str(CHUNK), "--traces",
                         stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    deadline = time.monotonic() + 120
    seen = []
    try:
        for line in proc.stderr:               # the chunk log is printed after the flush
            seen.append(line)
            if "chunk 1/5 written" in line:
                os.kill(proc.pid, signal.SIGKILL)
                break
            assert time.monotonic() < deadline, "no chunk written in 120 s"
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "".join(seen)

    # the killed store is readable and holds every finished chunk
    with h5py.File(killed) as f:
        done = f["bookkeeping/chunk_done"][()]
        assert done[0] == 1 and 1 <= done.sum() < 5 and f.attrs["complete"] == 0
        n_done = int(done.sum())
        rows = slice(0, CHUNK * n_done)
        assert np.isfinite(f["blowby"][rows]).all()
        assert (f["converged"][rows] == 1).all()
        assert list(f["status_reason"].asstr()[rows]) == ["ok"] * (CHUNK * n_done)
        assert np.isfinite(f["p_interring"][rows]).all()
        assert "spearman" not in f
        finished_blowby = f["blowby"][rows].copy()
    with xr.open_dataset(killed, engine="h5netcdf") as ds:
        assert ds.sizes["case"] == N_SAMPLES
        assert list(ds["status"].values[rows]) == [0] * (CHUNK * n_done)

    # resume (flags taken from the store), then the uninterrupted reference
    assert study_main([str(path), "-o", str(killed), "--resume", "-q"]) == 0
    with h5py.File(killed) as f:
        assert f["bookkeeping/chunk_done"][()].sum() == 5 and f.attrs["complete"] == 1
        assert np.array_equal(f["blowby"][rows], finished_blowby)   # not recomputed away
    assert not (tmp_path / "killed.h5.lock").exists()
    ref = tmp_path / "ref.h5"
    res = run_study(load_study(path), ref, chunk_samples=CHUNK, traces=True)
    assert res.chunks_run == 5
    assert_same(killed, ref)


def test_resume_skips_finished_chunks_and_rejects_another_study(tmp_path):
    path = study_file(tmp_path, N_SAMPLES)
    out = tmp_path / "s.h5"
    run_study(load_study(path), out, chunk_samples=5)
    again = run_study(load_study(path), out, resume=True)
    assert again.chunks_run == 0 and again.n_chunks == 2
    with pytest.raises(InputError, match="design differs"):
        run_study(load_study(path, seed=8), out, resume=True)
    with pytest.raises(InputError, match="--resume"):
        run_study(load_study(path), out)              # refuses to overwrite a store
    assert run_study(load_study(path), out, force=True).chunks_run == 1


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A directory with a study, its base case, trace and finished store."""
    tmp = tmp_path_factory.mktemp("finished")
    path = study_file(tmp, 4)
    run_study(load_study(path), tmp / "s.h5", chunk_samples=2)
    return tmp


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def resume_error(capsys, directory: Path) -> str:
    """--resume of the store in directory: exit 2 with one line, store untouched."""
    out = directory / "s.h5"
    before = digest(out)
    rc = study_main([str(directory / "study.toml"), "-o", str(out), "--resume", "-q"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("ringsim: error: ") and "Traceback" not in err
    assert digest(out) == before
    return err


def edit_trace(d: Path) -> None:
    """Scale the cylinder pressure of one trace file by 1.3 (same format)."""
    trace = d / TRACE
    lines = trace.read_text().splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("crank_angle_deg"))
    col = lines[head].split(",").index("p_cyl_Pa")
    for i in range(head + 1, len(lines)):
        parts = lines[i].split(",")
        parts[col] = repr(float(parts[col]) * 1.3)
        lines[i] = ",".join(parts)
    trace.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("what", ["study file", "base case file", "trace", "library", "version"])
def test_resume_refuses_changed_inputs(finished, tmp_path, capsys, monkeypatch, what):
    d = tmp_path / "copy"
    shutil.copytree(finished, d)
    if what == "study file":
        n_lines = len((d / "study.toml").read_text().splitlines())
        with open(d / "study.toml", "a") as fh:
            fh.write("# a later edit\n")
        words = ["'study.toml'", "the study file", "changed since the store was started",
                 f"first difference in line {n_lines + 1}"]
    elif what == "base case file":
        (d / "case.toml").write_text((d / "case.toml").read_text().replace(
            "physics = \"gas_flow\"", "physics = \"gas_flow\"  # same physics"))
        words = ["'case.toml'", "the base case file", "changed since the store was started"]
    elif what == "trace":
        edit_trace(d)
        words = [f"'{TRACE}'", "trace file changed since the store was started"]
        # the edit matters: the same case with the edited trace gives another blow-by
        changed = run_study(load_study(d / "study.toml"), d / "other.h5")
        with h5py.File(d / "s.h5") as a, h5py.File(d / "other.h5") as b:
            assert not np.allclose(a["blowby"][()], b["blowby"][()], rtol=0.05)
        assert changed.n_failed == 0
    elif what == "library":
        lib = tmp_path / "library.toml"
        lib.write_text(case_module.LIBRARY_PATH.read_text() + "\n# a later edit\n")
        monkeypatch.setattr(case_module, "LIBRARY_PATH", lib)
        words = ["'library.toml'", "built-in oil/material library", "changed since"]
    else:
        words = ["ringsim_ti_version", f"started by ringsim-ti {ringsim_ti.__version__}, "
                 "this is 99.0"]
        monkeypatch.setattr(ringsim_ti, "__version__", "99.0")
    err = resume_error(capsys, d)
    assert all(w in err for w in words), err


def test_resume_refuses_a_store_another_study_writes(finished, tmp_path, capsys, monkeypatch):
    """Our own lock file, so that HDF5 file locking switched off does not matter."""
    d = tmp_path / "copy"
    shutil.copytree(finished, d)
    monkeypatch.setenv("HDF5_USE_FILE_LOCKING", "FALSE")
    with open(d / "s.h5.lock", "w") as fh:            # what a running study holds
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        err = resume_error(capsys, d)
        assert "another ringsim study is writing this store" in err and "s.h5.lock" in err
        rc = study_main([str(d / "study.toml"), "-o", str(d / "s.h5"), "--force", "-q"])
        assert rc == 2 and "another ringsim study" in capsys.readouterr().err
    assert study_main([str(d / "study.toml"), "-o", str(d / "s.h5"), "--resume", "-q"]) == 0
    assert not (d / "s.h5.lock").exists()


def test_resume_of_a_store_open_in_a_reader(finished, tmp_path, capsys):
    d = tmp_path / "copy"
    shutil.copytree(finished, d)
    env = {k: v for k, v in os.environ.items() if k != "HDF5_USE_FILE_LOCKING"}
    reader = subprocess.Popen([sys.executable, "-c", "import h5py, sys, time; "
                               "f = h5py.File(sys.argv[1], 'r'); print('open', flush=True); "
                               "time.sleep(60)", str(d / "s.h5")],
                              stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert reader.stdout.readline().strip() == "open"
        err = resume_error(capsys, d)
        assert "open in another program (HDF5 file lock)" in err and "delete" not in err
    finally:
        reader.kill()
        reader.wait()


def test_files_that_are_no_resumable_store(finished, tmp_path, capsys):
    d = tmp_path / "copy"
    shutil.copytree(finished, d)
    store = d / "s.h5"
    good = store.read_bytes()
    cases = [(b"not hdf5 at all", "not an HDF5 file"),
             (good[:2048], "the HDF5 file is unreadable"),    # killed before its first flush
             (None, "a study store of another schema (store_version 2")]
    for content, words in cases:
        if content is None:
            with h5py.File(store, "w") as f:
                f.attrs["store_kind"] = "study"
                f.attrs["store_version"] = 2
                f["chunk_done"] = np.ones(2, np.int8)
        else:
            store.write_bytes(content)
        err = resume_error(capsys, d)
        assert words in err and "delete" not in err and "--force" in err, err
    # --force starts the study again in that file
    assert study_main([str(d / "study.toml"), "-o", str(store), "--force", "-q"]) == 0
    capsys.readouterr()
    with h5py.File(store) as f:
        assert f.attrs["complete"] == 1 and f["bookkeeping/chunk_done"][()].all()


def test_output_options(finished, tmp_path, capsys):
    d = tmp_path / "copy"
    shutil.copytree(finished, d)
    study = str(d / "study.toml")
    for args, words in (([study, "-o", str(d / "s.h5"), "-q"], "exists"),
                        ([study, "-o", str(d / "s.h5"), "--resume", "--force"], "--resume"),
                        ([study, "-o", study, "--force", "-q"], "is an input of this study"),
                        ([study, "-o", str(d / TRACE), "--force", "-q"], "is an input"),
                        ([study, "-o", str(d / "none.h5"), "--resume", "-q"], "no study store")):
        before = [digest(d / name) for name in ("s.h5", "study.toml", TRACE)]
        assert study_main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, (args, err)
        assert [digest(d / name) for name in ("s.h5", "study.toml", TRACE)] == before
    assert not (d / "none.h5").exists()
