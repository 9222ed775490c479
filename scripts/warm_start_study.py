"""Cold vs warm start of coupled study samples: cycles to converge and result differences.

Runs the first N samples of a coupled study (default the EA111 ring-pack tolerance
study) at its first operating point from the clean start and from the nominal case's
converged state (ringsim_ti.warm_start), and again both ways at tight tolerances
(cycle_tolerance 1e-5, oil_tolerance 1e-3) as the reference limit cycle. Prints the
cycles of each run and, per output, the largest relative distance of each run to the
tight cold reference and warm vs cold at the case's own tolerances.

    python scripts/warm_start_study.py [cases/ea111/tolerance_study.toml] [-n 8]
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from ringsim_ti.case import resolve_cases
from ringsim_ti.model import run_model
from ringsim_ti.study_file import load_study
from ringsim_ti.warm_start import nominal_states

OUTPUTS = ("fmep", "moft", "blowby", "loc_total", "loc_evaporation", "loc_blowback")


def tight(case):
    return dataclasses.replace(case, numerics=dataclasses.replace(
        case.numerics, cycle_tolerance=1e-5, oil_tolerance=1e-3, max_cycles=400))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", default="cases/ea111/tolerance_study.toml")
    ap.add_argument("-n", type=int, default=8, help="samples (the design's first n)")
    args = ap.parse_args()
    study = load_study(args.study)
    point = study.operating_points[0]
    nominal = [c for c in resolve_cases(study.base) if c.name == point]
    states, res = nominal_states(nominal)
    print(f"nominal {point}: {res.cycles[0]} cycles, {res.status[0]}")
    cases = [resolve_cases(study.base, study.sets_for(i), only={point})[0]
             for i in range(args.n)]
    runs = {}
    tight_cases = [tight(c) for c in cases]
    for label, cs, warm in (("cold", cases, None), ("warm", cases, states * args.n),
                            ("cold_tight", tight_cases, None),
                            ("warm_tight", tight_cases, states * args.n)):
        t0 = time.perf_counter()
        r = runs[label] = run_model(cs, warm=warm)
        print(f"{label:10s} {time.perf_counter() - t0:6.1f} s  cycles {r.cycles.tolist()} "
              f"(mean {r.cycles.mean():.2f})  warm_started {r.gas.warm_started.tolist()}  "
              f"status {sorted(set(r.status))}")
    sc = {k: r.scalars() for k, r in runs.items()}
    ref = sc["cold_tight"]
    print("largest relative difference to cold_tight (and warm vs cold):")
    for name in (n for n in ref if n.startswith(OUTPUTS)):
        r = np.maximum(np.abs(ref[name][0]), 1e-300)
        d = {k: np.max(np.abs(sc[k][name][0] - ref[name][0]) / r)
             for k in ("cold", "warm", "warm_tight")}
        d["warm_vs_cold"] = np.max(np.abs(sc["warm"][name][0] - sc["cold"][name][0]) / r)
        print(f"  {name:16s} " + "  ".join(f"{k} {v:.2e}" for k, v in d.items()))


if __name__ == "__main__":
    main()
