"""One writer per study store: an exclusive lock on ``<store>.lock`` for the whole run.

HDF5's own file locking stops a second writer only where it works; with
``HDF5_USE_FILE_LOCKING=FALSE`` (common on network file systems) nothing would,
and two studies appending to one store corrupt it. ``fcntl.flock`` on a file
beside the store is taken before the store is created or opened and held until
the run ends; a held lock is one clear line. The lock file names the holder's
process id and host, and is removed by the holder when it is done.
"""
from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path

from .errors import InputError


def lock_path(store: Path) -> Path:
    """The lock file of a store: ``<store>.lock`` beside it."""
    store = Path(store)
    return store.with_name(store.name + ".lock")


class StoreLock:
    """``with StoreLock(store, option):`` holds the store's lock (InputError if it is held)."""

    def __init__(self, store: Path, option: str = "-o"):
        self.store = Path(store)
        self.path = lock_path(self.store)
        self.option = option
        self.fd: int | None = None

    def __enter__(self) -> "StoreLock":
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise InputError(self.option, "output", str(self.store), "another ringsim study "
                                 f"is writing this store (lock {self.path} held{holder})",
                                 "one study per store: wait for it to finish, or another -o")
            # the holder before us may have removed the file after we opened it: lock the
            # file that is at the path now, or two writers would each hold a lock
            if _same_file(fd, self.path):
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)         # while still held: no one can lock the old file then
        except FileNotFoundError:  # pragma: no cover
            pass
        os.close(self.fd)
        self.fd = None


def _same_file(fd: int, path: Path) -> bool:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    fst = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (fst.st_dev, fst.st_ino)


def _read_holder(fd: int) -> str:
    try:
        text = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
    except OSError:  # pragma: no cover
        return ""
    return f" by {text}" if text else ""
