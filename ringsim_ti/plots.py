"""``ringsim plot``: every plot that applies to a run or a study store (reads only the store).

| module          | plots                                                             |
|-----------------|-------------------------------------------------------------------|
| plots_run       | pressures and gas flows, blow-by vs speed (+ measured), overlays  |
| plots_lube      | film, friction, ring position, fmep bars, oil consumption         |
| plots_compare   | baseline vs variant (``--compare``)                               |
| plots_study     | study: histograms, scatter                                        |
| plots_sens      | study: Sobol bars, heat maps of grid designs                      |
| plots_style     | palette, display units, figure output                             |
| plots_data      | opening a store, run vs study, flat case view                     |
| plots_measured  | the measured blow-by CSV                                          |

A plot the store lacks the variables for is skipped with one stderr line saying why.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from typing import TYPE_CHECKING

from .errors import InputError

if TYPE_CHECKING:
    from .plots_style import Output

FORMATS = ("png", "svg", "pdf")

HELP = ("write every plot that applies to a run or study store into the directory -o, one "
        "file per plot in --format (png, svg or pdf); plots the store has no data for are "
        "skipped with one line on stderr")


def plot_store(store, outdir, fmt: str = "png", compare=None, measured=None) -> Output:
    """Write the plots of ``store`` (and, with ``compare``, baseline vs variant) into
    ``outdir`` as ``fmt`` files; returns the Output (files written, notes)."""
    from . import plots_lube, plots_run, plots_study
    from .plots_data import open_plot_store
    from .plots_measured import find_measured
    from .plots_style import Output

    if fmt not in FORMATS:
        raise InputError("--format", "format", fmt, "unknown file format", ", ".join(FORMATS))
    out = Output(Path(outdir), fmt)
    with open_plot_store(store) as (ds, kind):
        if kind == "study":
            if compare is not None:
                raise InputError(str(store), "--compare", str(compare), "compares two run "
                                 "stores; this is a study store", "a run store")
            plots_study.plot_study(ds, out, str(store))
            return out
        if compare is not None:      # the comparison only: the baseline's own plots are
            _compare(ds, store, compare, out)   # a plain `ringsim plot` of it
            return out
        meas = find_measured(ds, Path(store), measured)
        plots_run.pressures_flows(ds, out)
        plots_run.blowby_vs_speed(ds, out, meas)
        plots_run.overlay(ds, out)
        for plot in (plots_lube.lubrication, plots_lube.ring_state, plots_lube.fmep_bars,
                     plots_lube.oil_consumption):
            plot(ds, out)
    return out


def _compare(ds, store, compare, out) -> None:
    """Baseline (``store``) vs variant (``compare``): scalars side by side, traces
    overlaid (ringsim_ti.plots_compare)."""
    from . import plots_compare
    from .plots_data import open_plot_store

    with open_plot_store(compare) as (other, other_kind):
        if other_kind != "run":
            raise InputError(str(compare), "--compare", str(compare), "is a study store",
                             "a run store")
        plots_compare.compare(ds, other, out, f"{Path(store).stem} (baseline)",
                              f"{Path(compare).stem} (variant)")


def add_plot_parser(sub) -> None:
    """The ``plot`` subcommand."""
    p = sub.add_parser("plot", help="write the plots of a run or study store", description=HELP)
    p.add_argument("store", type=Path, help="store (HDF5) written by ringsim run or ringsim study")
    p.add_argument("-o", "--output", type=Path, default=Path("plots"),
                   help="output directory (created; default plots/)")
    p.add_argument("--format", choices=FORMATS, default="png",
                   help="file format of every plot (default png; pdf and svg are vector)")
    p.add_argument("--compare", type=Path, default=None, metavar="OTHER.h5",
                   help="a second run store (the variant): scalar outputs per operating point "
                        "side by side with the difference in %%, traces overlaid for the case "
                        "names both have (only these: the baseline's own plots are a plain "
                        "ringsim plot of it)")
    p.add_argument("--measured", type=Path, default=None, metavar="CSV",
                   help="measured blow-by (speed_rpm,load_percent,blowby_l_per_min"
                        "[,accuracy_l_per_min]) drawn on blow-by vs speed; default "
                        "measured_blowby.csv next to the case file the store records")
    p.set_defaults(func=cmd_plot)


def cmd_plot(args: argparse.Namespace) -> int:
    out = plot_store(args.store, args.output, args.format, args.compare, args.measured)
    for f in out.files:
        print(f)
    return 0
