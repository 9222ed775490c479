"""The CLI's one-time notice that Taichi is about to compile kernels.

A first run on a machine (or after a kernel or Taichi change) spends its first
seconds compiling, silently: it looks hung. ``ringsim run`` and ``ringsim
study`` therefore print, once, on stderr, before the first kernel launch::

    ringsim: compiling kernels (first run on this machine, about N s; cached in DIR)

when the offline cache (:func:`ringsim_ti.runtime.cache_dir`) holds none of the
kernels the run uses. Taichi's cache files are keyed by hashes it does not
expose, so the package keeps its own stamp beside them, one per kernel set:
its name holds the arch, the kernel set's compile-time switches and a digest of
the kernel sources and the Taichi version, so any change that makes Taichi
recompile also shows the notice again. The stamp is written after the run
compiled the kernels. Library calls (``run_model``) print nothing.

The notice is printed with ``-q`` as well: ``-q`` hides the progress bar, but
a minute of silence on a first run is exactly what the notice explains, and
it appears once per machine.
"""
from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from .runtime import cache_dir

# Cold compile times [s] of the kernel sets: a one-point `ringsim run -q` (max_cycles
# 2) with an empty RINGSIM_TI_CACHE minus the same run with the cache warm, on the
# 2-core x64 development machine (Taichi 1.7.4, shared, load average ~4), 2026-12-15:
#   gas flow:  cold 3.52 / 3.51 / 3.68 s, warm 1.55 / 1.64 / 2.38 s -> ~2 s
#   ring pack: cold 100.5 s, warm 6.1 s -> ~94 s (213.7 s cold while tests ran beside it)
#   film (`ringsim film`, the steady film solve): cold 32.5 s, warm 1.9 s -> ~30 s
# GPU backends compile differently (CUDA: LLVM -> PTX, slower for the big ring-pack
# kernel); not measured here (no GPU), so the CPU figures are shown for every arch.
COMPILE_S = {"gas": 2, "ring_pack": 95, "film": 30}

# the kernel modules whose kernels (and the functions they inline) each set compiles
KERNEL_FILES = {
    "gas": ("gasflow.py", "gas_layout.py", "kinematics.py"),
    "ring_pack": ("ring_pack.py", "gasflow.py", "gas_layout.py", "kinematics.py", "consumption.py",
                  "equilibrium.py", "contact.py", "reynolds.py", "flow_factors.py",
                  "oil_transport.py"),
    "film": ("equilibrium.py", "contact.py", "reynolds.py", "flow_factors.py"),
}


def kernel_set(cases) -> tuple[str, str]:
    """(set, compile-time switches) of the kernels a batch of cases runs."""
    from .batch import shared_value

    physics = shared_value(cases, lambda c: c.numerics.physics, "numerics.physics")
    if physics != "ring_pack":
        return "gas", ""
    from .solver import evaporation_switches

    interface, diffusion = evaporation_switches(cases)
    return "ring_pack", f"i{interface}d{diffusion}"


def stamp_path(kind: str, switches: str, taichi_arch: str) -> Path:
    """The stamp that says this kernel set was compiled into the cache for this arch."""
    import taichi as ti

    from . import kernels     # installed from kernels/ (pyproject package-dir): find it so

    folder = Path(kernels.__file__).parent
    digest = hashlib.sha256(str(ti.__version__).encode())
    for name in KERNEL_FILES[kind]:
        digest.update(name.encode())
        digest.update((folder / name).read_bytes())
    tag = f"{kind}-{switches}-{taichi_arch}".replace("--", "-")
    return cache_dir() / f"ringsim-compiled-{tag}-{digest.hexdigest()[:16]}"


def announce_if_cold(cases, taichi_arch: str, stream=None) -> Path | None:
    """Print the notice if the cache lacks this run's kernels; returns the stamp to
    write after the run (None: the cache is warm, nothing to write)."""
    kind, switches = kernel_set(cases)
    stamp = stamp_path(kind, switches, taichi_arch)
    if stamp.exists():
        return None
    print(f"ringsim: compiling kernels (first run on this machine, about "
          f"{COMPILE_S[kind]} s; cached in {cache_dir()})", file=stream or sys.stderr,
          flush=True)
    return stamp


def announce_film_if_cold(stream=None) -> Path | None:
    """The notice for ``ringsim film`` (its own kernel set, on the CPU)."""
    from .archprobe import resolve_arch

    stamp = stamp_path("film", "", resolve_arch("cpu"))
    if stamp.exists():
        return None
    print(f"ringsim: compiling kernels (first run on this machine, about {COMPILE_S['film']} "
          f"s; cached in {cache_dir()})", file=stream or sys.stderr, flush=True)
    return stamp


def mark_compiled(stamp: Path | None) -> None:
    """Write the stamp once the run has compiled its kernels (a failed write only
    means the notice shows again next time)."""
    if stamp is None:
        return
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.touch()
    except OSError:
        pass
