"""The one store schema of run and study stores: version, flags, provenance.

Both ``ringsim run`` and ``ringsim study`` stores follow the same CF-style contract
(docs/store.md): a ``case`` dimension whose per-case coordinates are ``case_name``,
``engine_speed`` and ``load`` (a study adds ``sample`` and ``operating_point``), the same
output names with the same dimensions (per-ring outputs on ``ring``), integer flags
with ``flag_values`` / ``flag_meanings``, and the provenance below in the root
attributes. ``store_version`` is raised whenever a reader of the previous version
would misread a store; :func:`ringsim_ti.api.open_store` refuses a newer one.
"""
from __future__ import annotations

import datetime as _dt
import shlex
import sys

import numpy as np

STORE_VERSION = 3
CONVENTIONS = "CF-1.8"

# status codes: a case's outcome as an integer flag, with the text in status_reason
STATUS_MEANINGS = ("ok", "not_periodic", "failed", "rejected", "not_run")
STATUS_OK, STATUS_NOT_PERIODIC, STATUS_FAILED, STATUS_REJECTED, STATUS_NOT_RUN = range(5)
REJECTED_PREFIX = "invalid input: "

CONVERGED_FLAGS = {"flag_values": np.array([0, 1], np.int8),
                   "flag_meanings": "not_converged converged"}
STATUS_FLAGS = {"flag_values": np.arange(len(STATUS_MEANINGS), dtype=np.int8),
                "flag_meanings": " ".join(STATUS_MEANINGS)}


def status_codes(reasons) -> np.ndarray:
    """(n,) int8 status codes of the status texts ('ok', 'not periodic ...', 'invalid
    input: ...', '' for a case not run yet, any other text: failed)."""
    texts = np.asarray(reasons, dtype=object)
    codes = np.full(texts.shape, STATUS_FAILED, np.int8)
    codes[texts == "ok"] = STATUS_OK
    codes[texts == ""] = STATUS_NOT_RUN
    codes[np.char.startswith(texts.astype(str), "not periodic")] = STATUS_NOT_PERIODIC
    codes[np.char.startswith(texts.astype(str), REJECTED_PREFIX)] = STATUS_REJECTED
    return codes


def command_line(argv: list[str] | None = None, prog: str = "ringsim") -> str:
    """The command as a shell would take it back (``prog`` + argv, quoted)."""
    return shlex.join([prog, *(sys.argv[1:] if argv is None else argv)])


def provenance(kind: str, arch: str, command: str) -> dict:
    """Root attributes every store carries: schema, software versions, arch, command."""
    import taichi as ti

    from . import __version__

    created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    return {
        "Conventions": CONVENTIONS,
        "store_version": np.int32(STORE_VERSION),
        "store_kind": kind,
        "ringsim_ti_version": __version__,
        "taichi_version": ".".join(str(v) for v in ti.__version__),
        "python_version": sys.version.split()[0],
        "arch": arch,
        "command_line": command,
        "history": f"{created} {command}",
        "created": created,
    }
