"""Output paths: checked before any simulation, so a bad ``-o`` costs nothing.

A result path must be a regular file path in an existing, writable directory. An
existing file there is replaced only when it is a ringsim store (an HDF5 file whose
root attribute ``ringsim_ti_version`` is set) or when the user says ``--force``;
anything else (the case file itself, a CSV, a directory, a link, a FIFO, a device) is
refused with one line naming the path and what is allowed.
"""
from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import InputError

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def is_ringsim_store(path: Path) -> bool:
    """True for a regular HDF5 file written by ringsim (its root names the package version)."""
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            return False
        with open(path, "rb") as fh:
            if fh.read(8) != HDF5_SIGNATURE:
                return False
        import h5py

        with h5py.File(path, "r", locking=False) as f:
            return "ringsim_ti_version" in f.attrs
    except (OSError, ValueError):
        return False


def check_output_path(path: Path, option: str = "-o", force: bool = False,
                      replace_store: bool = True) -> Path:
    """Validate a result path before anything runs; returns it.

    replace_store: an existing ringsim store may be replaced (``run``); False: any
    existing file is refused unless force (``study`` without ``--resume``)."""
    path = Path(path)
    text = str(path)
    if "\x00" in text:
        raise InputError(option, "output", text, "contains a NUL character", "a file path")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(option, "output", text, "its directory does not exist",
                         "a file in an existing directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(option, "output", text, "its directory is not writable",
                         "a file in a writable directory")
    if os.path.lexists(path):
        st = os.lstat(path)
        if stat.S_ISLNK(st.st_mode):
            raise InputError(option, "output", text, "is a symbolic link",
                             "a regular file path (ringsim does not write through links)")
        if stat.S_ISDIR(st.st_mode):
            raise InputError(option, "output", text, "is a directory", "a file path")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(option, "output", text, "is not a regular file (a FIFO, device "
                             "or socket)", "a regular file path")
        if not force:
            if not replace_store:
                raise InputError(option, "output", text, "exists", "a new file, --resume to "
                                 "continue that study, or --force to replace it")
            if not is_ringsim_store(path):
                raise InputError(option, "output", text, "exists and is not a ringsim result "
                                 "store", "a new file, a ringsim store to replace, or --force")
        if not os.access(path, os.W_OK):
            raise InputError(option, "output", text, "is not writable", "a writable file")
    return path


def refuse_inputs_as_output(out: Path, inputs: list[Path], what: str = "this run",
                            allowed: str = "a new file or a ringsim store") -> None:
    """InputError when ``out`` is one of ``inputs`` (the case or study file, a trace),
    even with --force: replacing it would destroy what the run is computed from."""
    if not os.path.lexists(out):
        return
    for path in inputs:
        try:
            same = os.path.samefile(out, path)
        except OSError:
            continue
        if same:
            raise InputError("-o", "output", str(out), f"is an input of {what} ({path})",
                             allowed)
