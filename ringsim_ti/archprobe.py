"""Which Taichi arch a ``--arch`` request really gets, found in a child process.

Why a child process: on a machine without the accelerator, ``ti.init`` either
segfaults (``ti.gpu`` here: its OpenGL attempt crashes without a display) or
silently falls back to the CPU (``ti.cuda``, ``ti.vulkan``, ``ti.metal``). Neither
may happen in the process that runs the model: a segfault loses the run and may
leave a partial store, a silent fallback runs on the CPU while the user asked
for the GPU. The probe starts Taichi with the requested arch in ``python -c``,
runs one float64 kernel there (the solvers are float64 end to end; Taichi's
Metal backend and Vulkan devices without ``shaderFloat64`` have none) and
prints the arch Taichi chose. Its result is cached for the process.

``gpu`` means "cuda, else vulkan": the first of :data:`GPU_ARCHS` whose probe
passes. This is narrower than Taichi's own ``ti.gpu`` (which also tries Metal
and OpenGL, and crashes in OpenGL on a headless machine): those two either lack
float64 kernels or are not supported by this project. ``cpu`` is never probed.
"""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass

from .errors import InputError

ARCH_CHOICES = ("cpu", "gpu", "cuda", "vulkan", "metal")   # the CLI's --arch
ARCH_HELP = ("Taichi backend (default cpu); gpu = cuda, else vulkan; an arch this machine "
             "lacks is an error (exit 2) before anything runs")
PROBE_TIMEOUT_S = 120.0   # a first CUDA start can JIT the driver's PTX cache (tens of s)
GPU_ARCHS = ("cuda", "vulkan")        # what "gpu" may resolve to, in this order
CPU_ARCH_NAMES = ("x64", "arm64")     # Taichi's names of the CPU backend
ARCH_MARK = "RINGSIM_PROBE_ARCH="     # probe stdout: the arch Taichi chose
F64_MARK = "RINGSIM_PROBE_F64=ok"     # probe stdout: a float64 kernel gave the right value

# Runs in the child: start Taichi on sys.argv[1], report the arch chosen, then
# write and read back one f64 field element (Taichi's own accessor kernels run on
# the device; a kernel of our own cannot: Taichi needs a source file, and ``-c``
# has none). 1e300 * sqrt(2) overflows f32, so a silent f32 would show.
PROBE_SCRIPT = f"""
import math, os, sys
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")
import taichi as ti
from taichi._lib import core
ti.init(arch=getattr(ti, sys.argv[1]), default_fp=ti.f64, offline_cache=False,
        log_level=ti.WARN)
print({ARCH_MARK!r} + core.arch_name(ti.lang.impl.current_cfg().arch), flush=True)
x = ti.field(ti.f64, shape=())
x[None] = math.sqrt(2.0) * 1e300
if abs(x[None] / (math.sqrt(2.0) * 1e300) - 1.0) < 1e-12:
    print({F64_MARK!r}, flush=True)
"""


@dataclass(frozen=True)
class ProbeResult:
    """What one probe found: the arch Taichi chose (None: none) and why it is unusable."""

    requested: str
    actual: str | None
    problem: str | None = None    # None: usable

    @property
    def ok(self) -> bool:
        return self.problem is None


_cache: dict[str, ProbeResult] = {}


def run_probe(arch: str, timeout: float = PROBE_TIMEOUT_S) -> tuple[int | None, str, str]:
    """Run the probe script for ``arch``: (returncode or None on timeout, stdout, stderr).

    The one place that starts a process; tests replace it to simulate machines."""
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON", ENABLE_TAICHI_HEADER_PRINT="0")
    try:
        r = subprocess.run([sys.executable, "-c", PROBE_SCRIPT, arch], capture_output=True,
                           text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return None, "", ""
    return r.returncode, r.stdout, r.stderr


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else "no message"


def _arch_label(name: str) -> str:
    return f"cpu ({name})" if name in CPU_ARCH_NAMES else name


def parse_probe(arch: str, returncode: int | None, stdout: str, stderr: str) -> ProbeResult:
    """The probe's output as a ProbeResult: crash, error, fallback, no f64, or usable."""
    actual = None
    for line in stdout.splitlines():
        if line.startswith(ARCH_MARK):
            actual = line[len(ARCH_MARK):].strip()
    if returncode is None:
        return ProbeResult(arch, actual, f"Taichi did not start within {PROBE_TIMEOUT_S:.0f} s")
    if actual is None:
        if returncode < 0:
            return ProbeResult(arch, None, f"Taichi crashed starting it (signal {-returncode})")
        return ProbeResult(arch, None, f"Taichi could not start it ({_last_line(stderr)})")
    if actual != arch:
        return ProbeResult(arch, actual, f"not available on this machine (Taichi fell back "
                                         f"to {_arch_label(actual)})")
    if F64_MARK not in stdout:
        return ProbeResult(arch, actual, f"no float64 kernels on it ({_last_line(stderr)})")
    return ProbeResult(arch, actual)


def probe(arch: str) -> ProbeResult:
    """Probe ``arch`` (one of cuda, vulkan, metal) once per process."""
    if arch not in _cache:
        _cache[arch] = parse_probe(arch, *run_probe(arch))
    return _cache[arch]


def _found() -> list[str]:
    """The accelerators whose probe passes (probing those not probed yet)."""
    return [a for a in GPU_ARCHS if probe(a).ok]


def resolve_arch(arch: str) -> str:
    """The Taichi arch to start for the request ``arch`` (cpu, gpu, cuda, vulkan, metal).

    Raises InputError (``--arch: arch = 'cuda': REASON (allowed cpu[, found])``) when
    the request is unavailable, falls back to another arch, or has no float64 kernels."""
    if arch == "cpu":
        return "cpu"
    if arch == "gpu":
        for a in GPU_ARCHS:
            if probe(a).ok:
                return a
        reason = "no usable GPU: " + "; ".join(f"{a}: {probe(a).problem}" for a in GPU_ARCHS)
    elif arch in GPU_ARCHS or arch == "metal":
        result = probe(arch)
        if result.ok:
            return arch
        reason = result.problem
    else:
        raise InputError("--arch", "arch", arch, "unknown arch", ", ".join(ARCH_CHOICES))
    allowed = ["cpu"] + _found()
    if len(allowed) > 1:
        allowed.append("gpu")
    raise InputError("--arch", "arch", arch, reason, ", ".join(allowed))
