"""The post-processing scripts (scripts/study_*.py): one plot kind of a study store each,
over the same functions as ``ringsim plot``; bad input: one line ``PROG: error: ...``,
exit 2."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import InputError

KINDS = ("histograms", "scatter", "sobol_bars", "heatmap")


def _parser(prog: str, kind: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description=f"{kind} of a study store (the "
                                 "same plots as ringsim plot)")
    ap.add_argument("store", type=Path)
    ap.add_argument("-o", "--outdir", type=Path, default=Path("plots"))
    ap.add_argument("--output", action="append", default=None,
                    help="output label, e.g. blowby or fmep[CR] (repeatable; default all)")
    ap.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    if kind == "heatmap":
        ap.add_argument("--x", default=None, help="parameter on the x axis")
        ap.add_argument("--y", default=None, help="parameter on the y axis")
    return ap


def _plot(kind: str, view, out, args) -> None:
    from . import plots_sens, plots_study

    if kind == "histograms":
        plots_study.histograms(view, out, args.output)
    elif kind == "scatter":
        plots_study.scatter(view, out, args.output)
    elif kind == "sobol_bars":
        plots_sens.sobol_bars(view, out, args.output, strict=True)
    else:
        plots_sens.heatmaps(view, out, args.x, args.y, args.output)


def run_script(prog: str, kind: str, argv=None) -> int:
    """Parse ``argv``, write the ``kind`` plots, print one line per plot; exit code."""
    from .plots_data import open_plot_store
    from .plots_study import StudyView
    from .plots_style import Output

    args = _parser(prog, kind).parse_args(argv)
    out = Output(args.outdir, args.format)
    try:
        with open_plot_store(args.store) as (ds, store_kind):
            if store_kind != "study":
                raise InputError(str(args.store), "store_kind", store_kind, "not a study "
                                 "store", "a store written by ringsim study")
            _plot(kind, StudyView(ds, str(args.store)), out, args)
    except InputError as exc:
        print(f"{prog}: error: {exc.message()}", file=sys.stderr)
        return 2
    for line in out.notes:
        print(line)
    return 0
