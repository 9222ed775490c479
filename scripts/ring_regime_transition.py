"""The top ring's regime change behind the blow-by step of a fine flank-finish scan.

Along a fine scan of piston.flank_seal_gap at 4500 rpm WOT the blow-by steps by ~20 %
between neighbouring points (scripts/continuity_scan.py). This script resolves the step:
in one regime the top ring drops back to its lower flank during the exhaust stroke and
lifts again (2-4 crossings of its groove's middle), in the other it stays on its upper
flank; the change happens within ~0.001 um of flank finish, with a narrow band where
the cycle is not periodic within 200 cycles and the answer depends on the state the run
starts from (a grazing-type bifurcation of the ring's impacts, not a switch in the
model). Each gap runs three times: from the cold start and from the converged end states
of the lowest and the highest blow-by of the cold runs; (!) marks a case that did not
become periodic.

    python scripts/ring_regime_transition.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from continuity_scan import scan_cases  # noqa: E402  (this script's folder)
from ringsim_ti import ring_motion as rm  # noqa: E402
from ringsim_ti.solver import run_gas  # noqa: E402

SETS = ["numerics.physics=gas_flow", "numerics.cycle_tolerance=1e-6",
        "numerics.max_cycles=200"]
POINT = "4500rpm_100%"
GAPS = np.linspace(3.058e-6, 3.066e-6, 17)  # m, across the step of the 50-point scan


def main() -> int:
    cases = scan_cases("piston.flank_seal_gap", GAPS, POINT, sets=SETS)
    cold = run_gas(cases)
    low, high = int(np.argmin(cold.blowby)), int(np.argmax(cold.blowby))
    n = len(cases)
    from_low = run_gas(cases, start=np.repeat(cold.state_end[low:low + 1], n, axis=0))
    from_high = run_gas(cases, start=np.repeat(cold.state_end[high:high + 1], n, axis=0))
    print(f"{POINT}, gas flow alone, cycle tolerance 1e-6: blow-by [l/min] and the top "
          "ring's groove crossings in the exhaust stroke")
    print(f"{'flank_seal_gap [um]':>20} {'cold start':>12} {'from low':>12} {'from high':>12}")
    for i, g in enumerate(GAPS):
        row = [f"{g * 1e6:20.4f}"]
        for r in (cold, from_low, from_high):
            x = rm.crossings_per_stroke(r.ring_lift[i:i + 1], r.side_clearance[i:i + 1],
                                        r.crank_angle)[0, 0, 3]
            ok = "" if r.status[i] == "ok" else " (!)"
            row.append(f"{r.blowby[i]:8.3f} ({int(x)}){ok}")
        print(" ".join(f"{c:>12}" for c in row))
    spread = np.abs(from_low.blowby - from_high.blowby) > 0.02 * from_low.blowby
    irregular = ~(np.array(cold.converged, bool) & np.array(from_low.converged, bool)
                  & np.array(from_high.converged, bool))
    lo_side = cold.blowby < 0.5 * (cold.blowby.min() + cold.blowby.max())
    print(f"periodic and the same from every start at {int((~irregular & ~spread).sum())} of "
          f"{n} gaps; not periodic or start-dependent at {int((irregular | spread).sum())}; "
          f"blow-by {cold.blowby[lo_side].mean():.3f} l/min in the low regime, "
          f"{cold.blowby[~lo_side].mean():.3f} l/min in the high one")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
