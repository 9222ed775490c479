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
from ringsim_ti import ring_motion as rm  # noqa: E402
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


def validation_cases(case_path: Path, sets=(), loads=(0.5, 0.75, 1.0)) -> list:
    """The case file's operating points at the measured speeds and the given loads."""
    return [c for c in resolve_cases(case_path, list(sets))
            if any(abs(c.operating.load - ld) < 1e-9 for ld in loads)
            and int(c.operating.speed) in SPEEDS]


def run_checked(cases: list):
    """The gas result of the cases in one batch; exits naming every case that failed."""
    result = run_model(cases).gas
    bad = [f"{c.name}: {s}" for c, s, ok in zip(cases, result.status, result.converged) if not ok]
    if bad:
        raise SystemExit("validate_blowby: failed cases:\n  " + "\n  ".join(bad))
    return result


def computed_blowby(case_path: Path, sets=(), loads=(0.5, 0.75, 1.0)):
    """({load: blow-by [l/min] per speed of SPEEDS}, the cases, their gas result)."""
    picked = validation_cases(case_path, sets, loads)
    result = run_checked(picked)
    out = {ld: [np.nan] * len(SPEEDS) for ld in loads}
    for c, bb in zip(picked, result.blowby):
        ld = min(loads, key=lambda x: abs(x - c.operating.load))
        out[ld][SPEEDS.index(int(c.operating.speed))] = bb
    return out, picked, result


def ring_motion_report(cases, gas) -> None:
    """Which path carries each ring's leak, per load, and where the rings flutter."""
    loads = np.array([c.operating.load for c in cases])
    share = gas.leak_end_gap / (gas.leak_end_gap + gas.leak_flank)
    print("\nshare of each ring's leak through its end gap (the rest passes its lower flank), "
          "mean over the speeds [%]:")
    for ld in np.unique(loads):
        sel = np.isclose(loads, ld)
        print(f"{int(ld * 100):>4}% " + "  ".join(
            f"{name} {100 * share[sel, k].mean():5.1f}" for k, name in
            enumerate(gas.gas_ring_names)))
    cross = rm.crossings_per_stroke(gas.ring_lift, gas.side_clearance, gas.crank_angle)
    print(f"\nflutter ({rm.FLUTTER_CROSSINGS} or more crossings of the groove's middle in a "
          "stroke):")
    hits = np.argwhere(cross >= rm.FLUTTER_CROSSINGS)
    for i, k, j in hits:
        print(f"  {cases[i].name:13s} {gas.gas_ring_names[k]:4s} {rm.STROKES[j]:11s} "
              f"{int(cross[i, k, j])} crossings")
    if hits.size == 0:
        print("  none")


def wot_bias(case_path: Path, gaps) -> np.ndarray:
    """mean(computed - measured) blow-by [l/min] over the 100 % load points for each
    piston.flank_seal_gap in gaps [m]: every gap's cases in one batch (batch-independent)."""
    measured = np.mean(MEASURED[1.00])
    picked = []
    for gap in gaps:
        picked += validation_cases(case_path, [f"piston.flank_seal_gap={float(gap)!r}"]
                                   + EXTRA_SETS, loads=(1.0,))
    result = run_checked(picked)
    return result.blowby.reshape(len(gaps), len(SPEEDS)).mean(axis=1) - measured


def calibrate(case_path: Path, lo=0.5e-6, hi=6.0e-6, n_scan=56) -> float:
    """piston.flank_seal_gap [m] with zero mean error at 100 % load: scan [lo, hi] on
    n_scan points (the response must be smooth and cross zero once), then refine the
    bracketing interval by Brent's method."""
    gaps = np.linspace(lo, hi, n_scan)
    bias = wot_bias(case_path, gaps)
    steps = np.abs(np.diff(bias))
    print(f"scan of piston.flank_seal_gap over {lo:.2e} ... {hi:.2e} m ({n_scan} points): "
          f"mean(computed - measured) at 100 % from {bias[0]:+.3f} to {bias[-1]:+.3f} l/min; "
          f"largest step between neighbours {steps.max():.4f} l/min = "
          f"{steps.max() / np.median(steps):.2f} x the median step")
    crossing = np.flatnonzero(np.sign(bias[:-1]) != np.sign(bias[1:]))
    if crossing.size != 1:
        raise SystemExit(f"validate_blowby: the 100 % bias crosses zero {crossing.size} times "
                         f"on the scan (gaps {gaps[crossing]} m): no unique calibration")
    i = int(crossing[0])
    gap = optimize.brentq(lambda g: float(wot_bias(case_path, [g])[0]), gaps[i], gaps[i + 1],
                          xtol=1e-11)
    print(f"  refined in [{gaps[i]:.4e}, {gaps[i + 1]:.4e}] m by Brent's method")
    return gap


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
    table, cases, gas = computed_blowby(args.case, EXTRA_SETS)
    ok = report(table)
    ring_motion_report(cases, gas)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
