"""Validate computed blow-by against the measured blow-by of thesis Table 5.

The measurement is read from cases/ea111/measured_blowby.csv. Runs the EA111 engine
map (the 50/75/100 % load points: 18 cases in one batch; the labyrinth gas flow alone
unless --physics ring_pack) and prints, per point, measured vs computed blow-by [l/min], then per
load the mean absolute error and a paired two-tailed t-test (scipy), as the
thesis does in ch. 6.2 (alpha = 0.05, 5 degrees of freedom, t_crit = 2.571).

    python scripts/validate_blowby.py [--case cases/ea111/engine_map.toml]
    python scripts/validate_blowby.py --calibrate   # refit the one parameter

``--calibrate`` refits piston.flank_seal_gap on the 100 % load points only
(zero mean paired difference, brentq) and prints the value; write it into the
case file with ``python scripts/make_ea111_case.py --seal-gap VALUE``. The
50 % and 75 % points are then predictions.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy import optimize, stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import resolve_cases  # noqa: E402
from ringsim_ti.model import run_model  # noqa: E402
from ringsim_ti.plots_measured import read_measured  # noqa: E402

MEASURED_CSV = ROOT / "cases" / "ea111" / "measured_blowby.csv"   # thesis Table 5


def measured_table(path: Path = MEASURED_CSV) -> tuple[list[int], dict, float]:
    """(speeds [rpm], {load [1]: blow-by [l/min] per speed}, meter accuracy [l/min])."""
    m = read_measured(path)
    speeds = sorted({int(v) for v in m.speed})
    table = {float(ld): [float(m.blowby[i]) for i in m.at_load(ld)] for ld in np.unique(m.load)}
    return speeds, table, float(np.nanmax(m.accuracy))


SPEEDS, MEASURED, METER_ACCURACY = measured_table()
T_CRIT = stats.t.ppf(1 - 0.05 / 2, df=5)
# AVL Blow By Meter measuring range (thesis appendix, meter specification: "Measurement
# Range 3 - 150 l/min"); three of the six 50 % points lie below it
METER_RANGE_L_MIN = (3.0, 150.0)
# the validated model: the labyrinth gas flow alone, periodic to 1e-4 (the settings of
# the calibration; the engine map's own default is the coupled ring pack)
GAS_FLOW_SETS = ["numerics.physics=gas_flow", "numerics.cycle_tolerance=1e-4",
                 "numerics.max_cycles=30"]
EXTRA_SETS: list[str] = []


def computed_blowby(case_path: Path, sets=(), loads=(0.5, 0.75, 1.0)) -> dict:
    cases = resolve_cases(case_path, list(sets))
    picked = [c for c in cases if any(abs(c.operating.load - ld) < 1e-9 for ld in loads)
              and int(c.operating.speed) in SPEEDS]
    result = run_model(picked).gas
    bad = [f"{c.name}: {s}" for c, s, ok in zip(picked, result.status, result.converged) if not ok]
    if bad:
        raise SystemExit("validate_blowby: failed cases:\n  " + "\n  ".join(bad))
    out = {ld: [np.nan] * len(SPEEDS) for ld in loads}
    for c, bb in zip(picked, result.blowby):
        ld = min(loads, key=lambda x: abs(x - c.operating.load))
        out[ld][SPEEDS.index(int(c.operating.speed))] = bb
    return out


def calibrate(case_path: Path, lo=3.0e-6, hi=4.2e-6) -> float:
    measured = np.mean(MEASURED[1.00])

    def bias(gap):
        bb = computed_blowby(case_path, [f"piston.flank_seal_gap={gap!r}"] + EXTRA_SETS,
                             loads=(1.0,))[1.0]
        b = float(np.mean(bb) - measured)
        print(f"  flank_seal_gap = {gap:.4e} m: mean(computed - measured) at 100 % = {b:+.3f} l/min")
        return b

    return optimize.brentq(bias, lo, hi, xtol=1e-9)


def report(computed: dict) -> bool:
    print(f"{'speed':>6} {'load':>5} {'measured':>9} {'computed':>9} {'diff':>7}   [l/min]")
    all_err = []
    ok = True
    for ld in (0.50, 0.75, 1.00):
        for i, n in enumerate(SPEEDS):
            m, c = MEASURED[ld][i], computed[ld][i]
            all_err.append(abs(c - m))
            print(f"{n:>6} {int(ld * 100):>4}% {m:9.3f} {c:9.3f} {c - m:+7.3f}")
    print()
    print(f"{'load':>5} {'MAE l/min':>10} {'t':>7} {'|t|<t_crit':>11} {'p':>7}")
    for ld in (0.50, 0.75, 1.00):
        m, c = np.array(MEASURED[ld]), np.array(computed[ld])
        t = stats.ttest_rel(c, m)
        passed = abs(t.statistic) < T_CRIT
        ok &= passed
        print(f"{int(ld * 100):>4}% {np.mean(np.abs(c - m)):10.3f} {t.statistic:7.3f} "
              f"{'yes' if passed else 'NO':>11} {t.pvalue:7.3f}")
    _in_range_row(computed, 0.50)
    mae = float(np.mean(all_err))
    print(f"\nt_crit (alpha 0.05, two-tailed, 5 dof) = {T_CRIT:.3f}")
    print(f"mean absolute error over the 18 points = {mae:.3f} l/min "
          f"(meter accuracy {METER_ACCURACY} l/min): {'within' if mae <= METER_ACCURACY else 'OUTSIDE'}")
    return ok and mae <= METER_ACCURACY


def _in_range_row(computed: dict, ld: float) -> None:
    """The load's comparison again without the measurements below the meter's range."""
    m, c = np.array(MEASURED[ld]), np.array(computed[ld])
    keep = (m >= METER_RANGE_L_MIN[0]) & (m <= METER_RANGE_L_MIN[1])
    if keep.all() or keep.sum() < 2:
        return
    t = stats.ttest_rel(c[keep], m[keep])
    t_crit = stats.t.ppf(1 - 0.05 / 2, df=int(keep.sum()) - 1)
    print(f"{int(ld * 100):>4}% {np.mean(np.abs(c[keep] - m[keep])):10.3f} {t.statistic:7.3f} "
          f"{'yes' if abs(t.statistic) < t_crit else 'NO':>11} {t.pvalue:7.3f}   only the "
          f"{int(keep.sum())} points within the meter's range {METER_RANGE_L_MIN[0]:g}-"
          f"{METER_RANGE_L_MIN[1]:g} l/min (t_crit {t_crit:.3f}, {int(keep.sum()) - 1} dof)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", type=Path, default=ROOT / "cases" / "ea111" / "engine_map.toml")
    ap.add_argument("--calibrate", action="store_true",
                    help="refit piston.flank_seal_gap on the 100 %% load points")
    ap.add_argument("--physics", choices=("ring_pack", "gas_flow"), default="gas_flow",
                    help="gas_flow (default: the validated labyrinth model, cycle tolerance "
                         "1e-4) or ring_pack (the case file's coupled settings)")
    args = ap.parse_args()
    EXTRA_SETS.extend(GAS_FLOW_SETS if args.physics == "gas_flow"
                      else ["numerics.physics=ring_pack"])
    if args.calibrate:
        gap = calibrate(args.case)
        print(f"calibrated piston.flank_seal_gap = {gap:.4e} m")
        return 0
    return 0 if report(computed_blowby(args.case, EXTRA_SETS)) else 1


if __name__ == "__main__":
    raise SystemExit(main())
