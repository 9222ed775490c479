"""Test session setup: one Taichi runtime for the whole session (ti.init resets
the runtime and invalidates fields, so every test shares this one)."""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("RINGSIM_TI_CACHE", str(ROOT / ".taichi_cache"))

# Kernels compiled in this process reach Taichi's offline cache only when the process
# ends, so on a cold cache every subprocess a test starts (the documented commands, the
# CLI tests) would compile them again (~100 s each for the ring pack, measured on a fresh
# clone). A cold cache is therefore filled first by short CLI runs in a child process.
WARM_UP = [
    ["run", str(ROOT / "cases/ea111/full_load_ring_pack_5W40.toml"),
     "--set", "numerics.max_cycles=2"],
    ["run", str(ROOT / "cases/ea111/engine_map.toml"), "--set", "numerics.physics=gas_flow",
     "--set", "numerics.max_cycles=2"],
    ["film", "--ring-height", "1.2e-3", "--crown-height", "1.8e-6", "--speed", "10",
     "--load", "300", "--viscosity", "0.008"],
]


def _fill_a_cold_cache() -> None:
    """Nothing to do when the compile notice's stamps of today's kernels are there."""
    from ringsim_ti.archprobe import resolve_arch
    from ringsim_ti.case import resolve_cases
    from ringsim_ti.compile_notice import kernel_set, stamp_path

    arch = resolve_arch("cpu")
    pack = kernel_set(resolve_cases(WARM_UP[0][1]))
    stamps = [stamp_path(*pack, arch), stamp_path("gas", "", arch), stamp_path("film", "", arch)]
    if all(s.exists() for s in stamps):
        return
    with tempfile.TemporaryDirectory() as tmp:
        for args in WARM_UP:
            out = ["-o", str(Path(tmp) / "w.h5"), "-q", "--force"] if args[0] == "run" else []
            subprocess.run([sys.executable, "-m", "ringsim_ti.cli", *args, *out], cwd=tmp,
                           capture_output=True, timeout=900)


@pytest.fixture(scope="session", autouse=True)
def taichi_runtime():
    from ringsim_ti.runtime import init_taichi

    _fill_a_cold_cache()
    return init_taichi("cpu")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT
