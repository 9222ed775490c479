"""Benchmark of the coupled ring-pack cycle: case-cycles per second.

Runs a fixed number of cycles (no convergence stop) of the EA111 full-load
points (coupled ring pack, 5W40) as one batch, after a warm-up run that
compiles the kernels, and prints wall and CPU time (all threads: the steadier
measure on a shared machine), case-cycles per second and the
mean active-set passes, Newton iterations and film solves per face and crank step.

    python scripts/bench_ring_pack.py [--cycles 3] [--points 2500rpm_100% ...]   (default: all six)
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import resolve_cases  # noqa: E402
from ringsim_ti.model import run_model  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=3)
    ap.add_argument("--points", nargs="+",
                    default=[f"{n}rpm_100%" for n in range(2500, 5001, 500)])
    args = ap.parse_args()
    n = args.cycles
    cases = resolve_cases(ROOT / "cases" / "ea111" / "full_load_ring_pack_5W40.toml",
                          [f"numerics.max_cycles={n}", f"numerics.min_cycles={n}",
                           "numerics.cycle_tolerance=1e-12"], only=args.points)
    run_model(cases[:1])                          # compile (offline cache) and warm up
    t0 = time.perf_counter()
    c0 = time.process_time()
    res = run_model(cases)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    lu = res.lube
    print(f"{len(cases)} cases x {n} cycles: {wall:.2f} s ({cpu:.2f} s CPU), "
          f"{len(cases) * n / wall:.2f} case-cycles/s; film active-set passes per face-step "
          f"{lu.film_passes_mean.mean():.1f}, Newton iterations {lu.newton_iterations_mean.mean():.2f}, "
          f"film solves {lu.film_solves_mean.mean():.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
