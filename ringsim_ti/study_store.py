"""Crash-safe, resumable HDF5 study stores (the single-run store contract, filled by chunks).

Same schema as the run store (:mod:`ringsim_ti.schema`, docs/store.md): the data
at the file's root, netCDF-style dimension scales (``xarray.open_dataset(path,
engine="h5netcdf")`` opens it), ``units`` and ``long_name`` on every
variable, flags as integers, texts as UTF-8 strings (per-case texts fixed-width,
marked ``_Encoding = "utf-8"``). ``case`` is the sample dimension; every
per-case variable has its full length from its creation.

Crash safety (a study runs for hours; a kill, an out-of-memory or a power cut
must leave every finished chunk intact, ../shared/reference/hdf5-notes.md):

- **A finished chunk's bytes are never written again.** Every per-case
  dataset is chunked along ``case`` with HDF5 chunks that tile the study
  chunks (their row count divides the study chunk's), and all its HDF5 chunks
  are allocated, filled, at creation (early allocation, no compression filter).
  A study chunk's write is then an in-place write of HDF5 chunks that belong
  to it alone: no chunk is shared with a finished one (a shared compressed
  chunk is rewritten, and damaged by a kill), none moves, and the chunk index
  is never updated (a compressed chunk changes size on every write and is
  re-allocated, which rewrites index nodes that finished chunks share).
- **Done is recorded last.** A chunk's rows are written and flushed; then
  its SHA-256 over its rows of every per-case dataset goes to
  ``bookkeeping/chunk_sha256[k]`` and is flushed; then
  ``bookkeeping/chunk_done[k] = 1`` is flushed and the file fsync'ed (the
  ``bookkeeping`` group keeps these records apart from the data). A set flag
  therefore means the chunk's data and checksum are on disk. Both are fixed-size
  datasets written in place.
- **Resume verifies, not trusts.** :meth:`StudyStore.damaged_chunks` re-reads
  every chunk marked done and compares its checksum; a chunk that differs or
  cannot be read is recomputed.
- A new store is written under ``.<name>.creating`` and renamed once its
  layout is flushed, so a store at the output path is always readable.

Variables whose names the model decides (scalar outputs, traces) are created
by the first chunk that writes them, so a resumed study ends with exactly the
contents of an uninterrupted run. ``RINGSIM_TI_KILL_AT=<moment>`` makes the
process SIGKILL itself at a named moment of a write (the crash tests use it;
moments ``create:written`` (not yet renamed), ``create:done``,
``chunk:K:<stage>`` for the stages of
:meth:`StudyStore.write_chunk`, ``finish:<stage>``).
"""
from __future__ import annotations

import hashlib
import os
import signal
from pathlib import Path

import h5py
import numpy as np

from .errors import InputError
from .outpath import HDF5_SIGNATURE
from .schema import STORE_VERSION
from .store import Variable, describe, write_variables

STR = h5py.string_dtype("utf-8")
DIGEST = h5py.string_dtype("ascii", 64)        # SHA-256, hex
TEXT_BYTES = 256               # width of a per-case text written later (failure reasons)
CHUNK_BYTES = 1 << 20          # ~1 MiB per HDF5 chunk at most (hdf5-notes)
MAX_CHUNK_ROWS = 65536
LIBVER = ("earliest", "v110")  # readable by older HDF5 (not the HDF5 2.0 format)
BOOK = "bookkeeping"           # HDF5 group of the chunk records (not among the data)
NOMINAL = "nominal"            # HDF5 group: the nominal cases as a run store
KILL_ENV = "RINGSIM_TI_KILL_AT"
RESTART = "--force starts the study again in this file, or give another -o"


def kill_point(moment: str) -> None:
    """Crash-test hook: SIGKILL this process if ``RINGSIM_TI_KILL_AT`` names this moment."""
    if os.environ.get(KILL_ENV) == moment:
        os.kill(os.getpid(), signal.SIGKILL)


def _is_text(data: np.ndarray) -> bool:
    return data.dtype.kind in "UOS"


def aligned_rows(study_rows: int, row_shape: tuple[int, ...], itemsize: int) -> int:
    """HDF5 chunk rows of a per-case dataset: the largest divisor of the study chunk's rows
    whose chunk stays within CHUNK_BYTES (so HDF5 chunks tile the study chunks exactly)."""
    row_bytes = max(1, int(np.prod(row_shape, dtype=np.int64)) * itemsize)
    cap = int(max(1, min(study_rows, MAX_CHUNK_ROWS, CHUNK_BYTES // row_bytes)))
    d = np.arange(1, cap + 1)
    return int(d[study_rows % d == 0].max())


def _text_width(data: np.ndarray) -> int:
    """Bytes of a per-case text dataset: its longest text, TEXT_BYTES if all are empty yet."""
    longest = int(np.char.str_len(np.char.encode(data.astype(str), "utf-8")).max(initial=0))
    return longest if longest > 0 else TEXT_BYTES


def fixed_texts(values: np.ndarray, width: int) -> np.ndarray:
    """Texts as fixed-width UTF-8 bytes; a longer text is cut at a character boundary
    and ends in '...'."""
    values = np.asarray(values).astype(str)
    raw = np.char.encode(values, "utf-8")
    out = raw.astype(f"S{width}")
    for i in np.flatnonzero(np.char.str_len(raw) > width):   # rare: long failure reasons
        out[i] = raw[i][: width - 3].decode("utf-8", "ignore").encode() + b"..."
    return out.astype(h5py.string_dtype("utf-8", width))


def _early_allocation() -> h5py.h5p.PropDCID:
    """Dataset creation properties: every chunk allocated and filled when it is created."""
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    dcpl.set_fill_time(h5py.h5d.FILL_TIME_ALLOC)
    return dcpl


def _fsync(path: Path) -> None:
    """fsync: written data survive a power loss, not only a killed process."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def creating_path(path: Path) -> Path:
    """Where a new store is written before it is renamed to ``path``."""
    return path.with_name(f".{path.name}.creating")


class StudyStore:
    """An open study store (h5py file in append mode) with its chunk bounds."""

    def __init__(self, f: h5py.File, path: Path):
        self.f = f
        self.path = Path(path)
        self._case_names: list[str] | None = None

    # ------------------------------------------------------------ open/create
    @classmethod
    def create(cls, path: Path, n_cases: int, chunk_start: np.ndarray, coords: dict[str, Variable],
               variables: dict[str, Variable], attrs: dict,
               nominal: tuple[dict, dict] | None = None) -> "StudyStore":
        """New store: coordinates, the given variables (per-case ones at full length),
        root attributes and ``chunk_done`` all zero, and the nominal cases' run-store
        (coords, variables) in the group ``nominal``; flushed, synced and renamed to
        ``path`` before any case runs."""
        path = Path(path)
        tmp = creating_path(path)
        with h5py.File(tmp, "w", libver=LIBVER) as f:
            store = cls(f, tmp)
            store._layout(n_cases, np.asarray(chunk_start, np.int64), coords, variables)
            if nominal is not None:
                group = f.create_group(NOMINAL)
                group.attrs["long_name"] = ("the study's base case at each operating point "
                                            "(no --set), run alone: a run store")
                write_variables(group, *nominal, compression=None)
            for key, value in attrs.items():
                f.attrs[key] = value
            f.attrs["complete"] = 0
        _fsync(tmp)
        kill_point("create:written")
        os.replace(tmp, path)
        _fsync(path.parent)
        kill_point("create:done")
        return cls.open(path)

    def _layout(self, n_cases, chunk_start, coords, variables) -> None:
        self._bounds = np.append(chunk_start, n_cases)
        n_chunks = len(chunk_start)
        self._case_dataset("case", Variable(("case",), np.arange(n_cases, dtype=np.int64), "1",
                                            "case index (sample x operating point)"), scale=True)
        for name, var in coords.items():
            self._coord(name, var)
        book = self.f.create_group(BOOK)
        book.attrs["long_name"] = "study chunks: one model batch each, written in place"
        book.create_dataset("chunk_start", data=chunk_start).attrs["long_name"] = \
            "first case index of each chunk"
        book.create_dataset("chunk_sha256", data=np.zeros(n_chunks, "S64"), dtype=DIGEST) \
            .attrs["long_name"] = ("SHA-256 of the chunk's rows of every per-case variable, "
                                   "written before chunk_done")
        book.create_dataset("chunk_done", data=np.zeros(n_chunks, np.int8)).attrs["long_name"] \
            = "1 once the chunk's results and checksum are on disk, else 0"
        for name, var in variables.items():
            if var.dims[0] == "case":
                self._case_dataset(name, var)
            else:
                self._dataset(name, var)

    @classmethod
    def open(cls, path: Path) -> "StudyStore":
        """Reopen a store for ``--resume``; one-line InputError if it cannot be resumed."""
        path = Path(path)
        if not path.exists():
            raise InputError(str(path), "--resume", path.name, "no study store to resume",
                             "an existing store written by ringsim study")
        with open(path, "rb") as fh:
            if fh.read(8) != HDF5_SIGNATURE:
                raise InputError(str(path), "--resume", path.name, "not an HDF5 file, so not a "
                                 "study store (no HDF5 signature)", RESTART)
        try:
            f = h5py.File(path, "a")
        except OSError as exc:
            raise _open_error(path, exc) from None
        try:
            version = f.attrs.get("store_version")
            is_study = f.attrs.get("store_kind") == "study"
            usable = (is_study and version == STORE_VERSION
                      and f"{BOOK}/chunk_done" in f and f"{BOOK}/chunk_sha256" in f)
        except OSError as exc:                  # the root group itself is damaged
            f.close()
            raise _open_error(path, exc) from None
        if not usable:
            f.close()
            reason = (f"a study store of another schema (store_version {version}, this "
                      f"ringsim-ti resumes {STORE_VERSION})" if version is not None and is_study
                      else "an HDF5 file but not a ringsim study store of this schema")
            raise InputError(str(path), "--resume", path.name, reason, RESTART)
        return cls(f, path)

    def close(self) -> None:
        if self.f.id.valid:
            self.f.close()

    # ------------------------------------------------------------ low level
    def _coord(self, name: str, var: Variable) -> None:
        data = np.asarray(var.data)
        ds = self.f.create_dataset(name, data=data.astype(object) if _is_text(data) else data,
                                   dtype=STR if _is_text(data) else None)
        self._describe(ds, name, var, scale=True)

    def _dataset(self, name: str, var: Variable, dtype=None):
        """A fixed-size variable written whole (contiguous: later writes stay in place)."""
        data = np.asarray(var.data)
        text = _is_text(data) and dtype is None
        ds = self.f.create_dataset(name, data=data.astype(object) if text else data,
                                   dtype=STR if text else dtype)
        self._describe(ds, name, var)
        return ds

    def _case_dataset(self, name: str, var: Variable, scale: bool = False):
        """A per-case variable at full length, HDF5 chunks aligned to the study chunks and
        allocated now; ``var.data`` is either every case's rows or (chunk writes) one chunk's."""
        data = np.asarray(var.data)
        row = data.shape[1:]
        # texts fixed-width, stored in the chunk itself: variable-length texts live in
        # heap blocks that later chunks append to (and a kill leaves unreadable rows)
        dtype = h5py.string_dtype("utf-8", _text_width(data)) if _is_text(data) else data.dtype
        rows = aligned_rows(int(self.bounds[1] - self.bounds[0]), row, dtype.itemsize)
        ds = self.f.create_dataset(
            name, shape=(self.n_cases,) + row, dtype=dtype, maxshape=(None,) + row,
            chunks=(rows,) + row, dcpl=_early_allocation(),
            fillvalue=np.nan if data.dtype.kind == "f" else None)
        if len(data) == self.n_cases:
            ds[...] = fixed_texts(data, dtype.itemsize) if _is_text(data) else data
        self._describe(ds, name, var, scale)
        if _is_text(data):
            ds.attrs["_Encoding"] = "utf-8"      # xarray decodes the bytes to str
        self._case_names = None
        return ds

    def _describe(self, ds, name: str, var: Variable, scale: bool = False) -> None:
        if scale:
            ds.make_scale(name)
        else:
            for i, dim in enumerate(var.dims):
                ds.dims[i].attach_scale(self.f[dim])
        describe(ds, var)

    # ------------------------------------------------------------ chunks
    @property
    def n_cases(self) -> int:
        return int(self.bounds[-1])

    @property
    def n_chunks(self) -> int:
        return len(self.bounds) - 1

    @property
    def bounds(self) -> np.ndarray:
        """Chunk boundaries: chunk k is cases ``bounds[k]:bounds[k + 1]``."""
        if not hasattr(self, "_bounds"):
            self._bounds = np.append(self.f[f"{BOOK}/chunk_start"][()],
                                     self.f["case"].shape[0])
        return self._bounds

    def rows(self, k: int) -> tuple[int, int]:
        return int(self.bounds[k]), int(self.bounds[k + 1])

    def case_mask(self, chunks: np.ndarray) -> np.ndarray:
        """(case,) True for the cases of the chunks where ``chunks`` (per chunk) is True."""
        return np.repeat(np.asarray(chunks, bool), np.diff(self.bounds))

    def chunk_done(self) -> np.ndarray:
        return self.f[f"{BOOK}/chunk_done"][()].astype(bool)

    def case_names(self) -> list[str]:
        """Names of the per-case datasets (first axis the ``case`` dimension), sorted."""
        if self._case_names is None:
            self._case_names = sorted(
                n for n, o in self.f.items() if isinstance(o, h5py.Dataset)
                and (n == "case" or (o.ndim > 0 and "case" in o.dims[0].keys())))
        return self._case_names

    def chunk_digest(self, k: int) -> str:
        """SHA-256 (hex) over chunk k's rows of every per-case dataset, with names and types."""
        a, b = self.rows(k)
        h = hashlib.sha256()
        for name in self.case_names():
            ds = self.f[name]
            block = np.asarray(ds[a:b])
            h.update(f"{name}\0{ds.dtype.str}\0{ds.shape[1:]}\0".encode())
            h.update(np.ascontiguousarray(block).tobytes())
        return h.hexdigest()

    def write_chunk(self, k: int, coords: dict[str, Variable],
                    variables: dict[str, Variable]) -> None:
        """Write chunk k's rows of ``variables``; flush; checksum; flush; flag; flush + fsync."""
        kill_point(f"chunk:{k}:begin")
        restamp = self._create_new(coords, variables)
        kill_point(f"chunk:{k}:created")
        names = sorted(variables)
        for i, name in enumerate(names):
            self._write_rows(k, name, variables[name])
            if i == len(names) // 2:
                kill_point(f"chunk:{k}:half_data")
        kill_point(f"chunk:{k}:data")
        self.f.flush()
        kill_point(f"chunk:{k}:flushed")
        for j in [*restamp, k]:
            self.f[f"{BOOK}/chunk_sha256"][j] = self.chunk_digest(j).encode()
        self.f.flush()
        kill_point(f"chunk:{k}:stamped")
        self.f[f"{BOOK}/chunk_done"][k] = 1
        kill_point(f"chunk:{k}:flagged")
        self.f.flush()
        _fsync(self.path)
        kill_point(f"chunk:{k}:done")

    def _create_new(self, coords, variables) -> list[int]:
        """Create the coordinates and per-case variables a chunk writes first; returns the
        finished chunks whose checksums now cover more variables (their fill values)."""
        for name, var in coords.items():
            if name not in self.f:
                self._coord(name, var)
        new = [n for n in variables if n not in self.f]
        for name in new:
            self._case_dataset(name, variables[name])
        return [int(j) for j in np.flatnonzero(self.chunk_done())] if new else []

    def _write_rows(self, k: int, name: str, var: Variable) -> None:
        a, b = self.rows(k)
        ds = self.f[name]
        data = np.asarray(var.data)
        if ds.shape[1:] != data.shape[1:] or len(data) != b - a:
            raise RuntimeError(f"{self.path}: variable {name} has shape {ds.shape[1:]} per case "
                               f"and chunk {k} {b - a} rows in the store, but {data.shape} given")
        ds[a:b] = fixed_texts(data, ds.dtype.itemsize) if _is_text(data) else data

    def damaged_chunks(self) -> list[int]:
        """Chunks marked done whose rows no longer match their checksum or cannot be read."""
        stored = self.f[f"{BOOK}/chunk_sha256"][()]
        bad = []
        for k in np.flatnonzero(self.chunk_done()):
            try:
                ok = self.chunk_digest(int(k)).encode() == stored[k]
            except (OSError, KeyError, ValueError, TypeError, RuntimeError):
                ok = False                      # unreadable rows: damaged as well
            if not ok:
                bad.append(int(k))
        return bad

    def forget_chunks(self, chunks: list[int]) -> None:
        """Clear the done flags of ``chunks`` (to be recomputed), flushed and synced."""
        done = self.f[f"{BOOK}/chunk_done"][()]
        done[chunks] = 0
        self.f[f"{BOOK}/chunk_done"][...] = done
        self.f.flush()
        _fsync(self.path)

    def finish(self, coords: dict[str, Variable], variables: dict[str, Variable],
               attrs: dict) -> None:
        """The end-of-study results (sensitivity indices), flushed, then ``complete = 1``."""
        kill_point("finish:begin")
        for name, var in coords.items():
            if name in self.f:
                del self.f[name]
            self._coord(name, var)
        for name, var in variables.items():
            if name in self.f:
                del self.f[name]
            self._dataset(name, var)
        for key, value in attrs.items():
            self.f.attrs[key] = value
        kill_point("finish:tables")
        self.f.flush()
        kill_point("finish:flushed")
        self.f.attrs["complete"] = 1
        self.f.flush()
        _fsync(self.path)
        kill_point("finish:done")

    def read(self, name: str) -> np.ndarray:
        ds = self.f[name]
        if h5py.check_string_dtype(ds.dtype):
            return np.array(ds.asstr()[()], dtype=object)
        return ds[()]



def _open_error(path: Path, exc: OSError) -> InputError:
    """The one line for an HDF5 file that h5py cannot open for writing."""
    text = str(exc)
    if "unable to lock file" in text.lower():
        return InputError(str(path), "--resume", path.name, "the file is open in another "
                          "program (HDF5 file lock); a reader such as xarray or h5py, or "
                          "another writer, holds it", "close it there, then resume")
    return InputError(str(path), "--resume", path.name, f"the HDF5 file is unreadable ({text}); "
                      "it holds no chunk that can be recovered", RESTART)
