"""Grid convergence of the coupled ring pack: fmep and the oil balance against the film
nodes, the liner node spacing and the crank step.

Runs one EA111 full-load point (default 2500 rpm WOT, 5W40) to its converged cycle on a
sequence of grids, each halving one spacing (the other two at their defaults), and
prints the pack fmep (HD / CT / total), the CR fmep, LOC and the oil balance's relative
residual per grid, the observed order p = log2((f1 - f2)/(f2 - f3)) from the three
finest grids and the error of the default grid against the Richardson extrapolation
f3 + (f3 - f2)/(2^p - 1). The film nodes and the liner spacing are per-case settings, so
each of those sequences runs as one batch; the crank step is shared by a batch, so each
crank step runs alone.

    python scripts/grid_study.py [--point 2500rpm_100%] [--oil 5W40] [--tolerance 1e-4]
                                 [--oil-tolerance 0.005]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import resolve_cases  # noqa: E402
from ringsim_ti.model import run_model  # noqa: E402

SEQUENCES = {   # setting: values from coarse to fine; the default is the second finest
    "profile_nodes": [51, 101, 201, 401],
    "liner_node_spacing": [100e-6, 50e-6, 25e-6, 12.5e-6],
    "crank_step": [2.0, 1.0, 0.5, 0.25],
}
DEFAULT = {"profile_nodes": 101, "liner_node_spacing": 25e-6, "crank_step": 1.0}


def outputs(res, i):
    """name -> value of case i."""
    lu, oc = res.lube, res.oil
    return {"pack fmep [kPa]": lu.fmep[i].sum() / 1e3, "pack HD [kPa]": lu.fmep_hd[i].sum() / 1e3,
            "pack CT [kPa]": lu.fmep_ct[i].sum() / 1e3, "CR fmep [kPa]": lu.fmep[i, 0] / 1e3,
            "LOC [g/h]": oc.loc_total[i], "top land [g/h]": oc.loc_top_land[i],
            "balance residual [-]": oc.oil_balance["residual_relative"][i]}


def order_and_error(values, default_index):
    """Observed order from the three finest values, and the default's error against the
    Richardson extrapolation (NaN where the differences do not shrink monotonically)."""
    f1, f2, f3 = values[-3:]
    if (f1 - f2) * (f2 - f3) <= 0 or f2 == f3:
        return math.nan, math.nan
    p = math.log2(abs((f1 - f2) / (f2 - f3)))
    extrapolated = f3 + (f3 - f2) / (2.0 ** p - 1.0)
    return p, (values[default_index] - extrapolated) / extrapolated


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--point", default="2500rpm_100%")
    ap.add_argument("--oil", default="5W40")
    ap.add_argument("--tolerance", type=float, default=1e-4)
    ap.add_argument("--oil-tolerance", type=float, default=0.005)
    ap.add_argument("--only", nargs="+", choices=list(SEQUENCES), default=list(SEQUENCES),
                    help="the grid sequences to run (default: all three)")
    args = ap.parse_args()
    base = resolve_cases(ROOT / "cases" / "ea111" / f"full_load_ring_pack_{args.oil}.toml",
                         [f"numerics.cycle_tolerance={args.tolerance}",
                          f"numerics.oil_tolerance={args.oil_tolerance}",
                          "numerics.max_cycles=300"], only=[args.point])[0]
    for setting in args.only:
        values = SEQUENCES[setting]
        cases = [dataclasses.replace(base, numerics=dataclasses.replace(
            base.numerics, **{setting: v})) for v in values]
        if setting == "crank_step":
            results = [(run_model([c]), 0) for c in cases]
        else:
            res = run_model(cases)
            results = [(res, i) for i in range(len(cases))]
        table = [outputs(r, i) for r, i in results]
        status = [r.gas.status[i] + f" ({r.gas.cycles[i]} cycles)" for r, i in results]
        print(f"\n{setting} (default {DEFAULT[setting]}):")
        names = list(table[0])
        print(f"{'value':>10} " + " ".join(f"{n:>20}" for n in names) + "  status")
        for v, row, s in zip(values, table, status):
            print(f"{v:>10g} " + " ".join(f"{row[n]:20.6g}" for n in names) + f"  {s}")
        k = values.index(DEFAULT[setting])
        line = []
        for n in names[:-1]:
            p, err = order_and_error([row[n] for row in table], k)
            line.append(f"{n}: order {p:.2f}, default off by {err:+.2%}")
        print("  " + "\n  ".join(line))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
