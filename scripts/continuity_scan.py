"""Blow-by along fine scans of one tolerance at a time: is the response smooth?

With the rings' axial motion integrated (kernels/ring_axial.py) blow-by is a continuous
function of the geometry; with the old quasi-static seating switch it jumped (issue 15:
4500 rpm WOT 6.05 -> 7.38 l/min between flank_seal_gap 3.48 and 3.50 um). For each
scan this prints the largest step between neighbouring points over the median step
(the acceptance is <= 3) and the blow-by range. Every scan runs in one batch of the gas
flow alone at the validation's settings (cycle tolerance 1e-4); the results do not depend
on the batch.

    python scripts/continuity_scan.py [--points 50]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import resolve_cases  # noqa: E402
from ringsim_ti.solver import run_gas  # noqa: E402

EA111 = ROOT / "cases" / "ea111" / "engine_map.toml"
GAS_FLOW_SETS = ["numerics.physics=gas_flow", "numerics.cycle_tolerance=1e-4",
                 "numerics.max_cycles=60"]
# (field, low, high [SI]): about +-15 % around the EA111 values for the calibrated finish
# (the flank flow goes with its cube), the usual tolerance bands for the others
SCANS = (("piston.flank_seal_gap", 2.4e-6, 3.2e-6),
         ("rings.CR.side_clearance", 30e-6, 80e-6),
         ("rings.CR.end_gap", 0.20e-3, 0.40e-3))
POINTS = ("3500rpm_100%", "4500rpm_100%", "3500rpm_50%")


def scan_cases(field: str, values, point: str, sets=GAS_FLOW_SETS) -> list:
    """The EA111 operating point with field set to each value (default: the gas flow
    alone at the validation's settings)."""
    out = []
    for v in values:
        out += resolve_cases(EA111, list(sets) + [f"{field}={float(v)!r}"], only=[point])
    return out


def run_scans(n_points: int, scans=SCANS, points=POINTS) -> dict:
    """{(field, point): (values, blow-by [l/min], status list)} of every scan, one batch."""
    keys, values, cases = [], [], []
    for field, lo, hi in scans:
        for point in points:
            v = np.linspace(lo, hi, n_points)
            keys.append((field, point))
            values.append(v)
            cases += scan_cases(field, v, point)
    res = run_gas(cases)
    out = {}
    for i, key in enumerate(keys):
        sl = slice(i * n_points, (i + 1) * n_points)
        out[key] = (values[i], res.blowby[sl], res.status[sl])
    return out


def step_ratio(blowby: np.ndarray) -> float:
    """Largest step between neighbours over the median step [1]."""
    steps = np.abs(np.diff(blowby))
    return float(steps.max() / np.median(steps))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=50)
    args = ap.parse_args()
    ok = True
    for (field, point), (v, bb, status) in run_scans(args.points).items():
        bad = [s for s in status if s != "ok"]
        r = step_ratio(bb)
        ok &= not bad and r <= 3.0
        print(f"{field:24s} {point:13s} {v[0]:.3g}..{v[-1]:.3g}: blow-by {bb.min():6.3f}..."
              f"{bb.max():6.3f} l/min, largest step / median step = {r:5.2f}"
              + (f", {len(bad)} cases failed: {bad[0]}" if bad else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
