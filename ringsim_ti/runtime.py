"""The one place that starts Taichi.

Taichi's runtime is process-global: ``ti.init`` resets it and invalidates every
field created before. The package therefore calls :func:`init_taichi` lazily,
once, right before the first kernel launch, and never at import time. Tests
share one initialisation per session (tests/conftest.py).

Options, and why:

- ``default_fp=ti.f64``: the solvers are float64 end to end (an f32 default
  would silently truncate literals and kernel arguments).
- ``offline_cache=True`` with the cache under the user's cache directory
  (override with ``RINGSIM_TI_CACHE`` or Taichi's own
  ``TI_OFFLINE_CACHE_FILE_PATH``): compiled kernels survive between runs, so
  a second ``ringsim run`` or CI test session does not recompile.
- ``log_level=ti.WARN`` and ``TI_SKIP_VERSION_CHECK``: clean CLI output, no
  network access at import.
- ``arch``: ``"cpu"`` by default; ``"gpu"``/``"cuda"``/``"vulkan"`` run the same
  kernels on an accelerator. Any other arch than cpu is first probed in a child
  process (:mod:`ringsim_ti.archprobe`): an arch this machine lacks raises
  InputError here instead of crashing ``ti.init`` or falling back to the CPU,
  and ``gpu`` starts the concrete arch the probe found (cuda, else vulkan).
"""
from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("TI_ENABLE_TORCH", "0")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

_state: dict = {"arch": None, "taichi_arch": None}

from .archprobe import ARCH_CHOICES as ARCHS  # noqa: E402 (after the environment above)


def cache_dir() -> Path:
    """Directory of Taichi's offline kernel cache."""
    env = os.environ.get("RINGSIM_TI_CACHE") or os.environ.get("TI_OFFLINE_CACHE_FILE_PATH")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ringsim-ti" / "taichi"


def init_taichi(arch: str = "cpu", cpu_threads: int | None = None) -> str:
    """Initialise Taichi once for this process and return the arch requested.

    A second call with the same arch is a no-op. A call with another arch
    raises, because re-initialising would invalidate live fields. An arch this
    machine cannot run raises InputError before Taichi starts (archprobe).
    """
    if arch not in ARCHS:
        raise ValueError(f"unknown arch {arch!r} (allowed: {', '.join(ARCHS)})")
    if _state["arch"] == arch:
        return arch
    from .archprobe import resolve_arch

    # probed before the "already initialised" check: an unavailable arch is the
    # user's input error whatever this process ran before
    taichi_arch = resolve_arch(arch)
    if _state["taichi_arch"] == taichi_arch:     # e.g. "gpu" after "cuda": same backend
        return arch
    if _state["arch"] is not None:
        raise RuntimeError(
            f"Taichi already initialised for arch {_state['arch']!r}; "
            f"cannot switch to {arch!r} in the same process"
        )
    _start_taichi(taichi_arch, cpu_threads)
    _state["arch"], _state["taichi_arch"] = arch, taichi_arch
    return arch


def _start_taichi(taichi_arch: str, cpu_threads: int | None) -> None:
    """ti.init with the package's options (see the module docstring)."""
    import taichi as ti

    path = cache_dir()
    path.mkdir(parents=True, exist_ok=True)
    kwargs = dict(
        arch=getattr(ti, taichi_arch),
        default_fp=ti.f64,
        default_ip=ti.i32,
        offline_cache=True,
        offline_cache_file_path=str(path),
        log_level=ti.WARN,
    )
    if cpu_threads:
        kwargs["cpu_max_num_threads"] = int(cpu_threads)
    # ti.init prints "[Taichi] Starting on arch=..." unconditionally; keep the
    # CLI's stdout for results only.
    with contextlib.redirect_stdout(io.StringIO()):
        ti.init(**kwargs)
    if taichi_arch != "cpu":
        _check_started_on(taichi_arch)


def _check_started_on(taichi_arch: str) -> None:
    """InputError if Taichi fell back after all (the device went away, or filled up,
    between the probe and this start): the run must not go on on the CPU unasked."""
    import taichi as ti
    from taichi._lib import core

    actual = core.arch_name(ti.lang.impl.current_cfg().arch)
    if actual != taichi_arch:
        from .errors import InputError

        ti.reset()
        raise InputError("--arch", "arch", taichi_arch, f"Taichi started on {actual} instead",
                         "cpu")


def current_arch() -> str | None:
    """The arch Taichi was initialised with, or None before the first init.

    The concrete one: "cuda" or "vulkan" after a request for "gpu"."""
    return _state["taichi_arch"]
