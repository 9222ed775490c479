"""The CLI's compile notice: once on a cold kernel cache, never on a warm one, never
from library calls (ringsim_ti.compile_notice)."""
import os
import subprocess
import sys

from ringsim_ti import compile_notice
from ringsim_ti.case import resolve_cases

from helpers import ROOT, ea111_sections, write_case

NOTICE = "ringsim: compiling kernels (first run on this machine, about "


def _run(case, out, cache):
    env = dict(os.environ, RINGSIM_TI_CACHE=str(cache))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "ringsim_ti.cli", "run", str(case), "-o",
                           str(out), "-q", "--force", "--set", "numerics.max_cycles=2",
                           "--set", "numerics.cycle_tolerance=0.1"],
                          capture_output=True, text=True, env=env, timeout=600)


def test_notice_once_on_a_cold_cache_and_not_on_a_warm_one(tmp_path):
    sections, ops = ea111_sections()
    case = write_case(tmp_path, sections, ops[-1:])
    cache = tmp_path / "cache"                  # empty: nothing compiled yet
    cold = _run(case, tmp_path / "a.h5", cache)
    assert cold.returncode in (0, 1), cold.stderr   # 1: not periodic within 2 cycles
    lines = [ln for ln in cold.stderr.splitlines() if ln.startswith(NOTICE)]
    assert len(lines) == 1, cold.stderr
    assert lines[0] == (f"{NOTICE}{compile_notice.COMPILE_S['gas']} s; cached in {cache})")
    assert any(cache.rglob("*.tic")), "Taichi's offline cache holds the compiled kernels"
    warm = _run(case, tmp_path / "b.h5", cache)
    assert warm.returncode == cold.returncode, warm.stderr
    assert NOTICE not in warm.stderr


def test_stamp_follows_arch_and_kernel_set(tmp_path, monkeypatch):
    monkeypatch.setenv("RINGSIM_TI_CACHE", str(tmp_path))
    cases = resolve_cases(write_case(tmp_path))
    gas = compile_notice.stamp_path(*compile_notice.kernel_set(cases), "cpu")
    assert compile_notice.kernel_set(cases) == ("gas", "")
    assert gas.parent == tmp_path
    assert gas != compile_notice.stamp_path("gas", "", "cuda")
    assert gas != compile_notice.stamp_path("ring_pack", "i0d0", "cpu")
    compile_notice.mark_compiled(gas)
    assert compile_notice.announce_if_cold(cases, "cpu") is None     # warm: silent


def test_film_says_once_that_it_compiles(tmp_path, monkeypatch, capsys):
    """`ringsim film` has its own kernel set: the notice until its stamp exists."""
    from ringsim_ti.cli import main

    stamp = tmp_path / "film-stamp"
    monkeypatch.setattr(compile_notice, "stamp_path", lambda kind, sw, arch: stamp)
    argv = ["film", "--ring-height", "1.2e-3", "--crown-height", "1.8e-6", "--speed", "10",
            "--load", "300", "--viscosity", "0.008"]
    assert main(argv) == 0
    first = capsys.readouterr().err
    assert first.startswith(f"{NOTICE}{compile_notice.COMPILE_S['film']} s; cached in ")
    assert stamp.exists()
    assert main(argv) == 0
    assert NOTICE not in capsys.readouterr().err
