"""Command line: ``ringsim run | check | plot``.

Every input error prints one line ``ringsim: error: FILE: FIELD = VALUE:
REASON (allowed ...)`` on stderr and exits with code 2, writing nothing.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .errors import InputError

EXIT_INPUT = 2


def _add_case_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", type=Path, help="case file (TOML)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="PATH=VALUE",
                   help="override a case field, e.g. rings.CR.end_gap=0.3e-3 or oil=0W20 "
                        "(repeatable; applied after the case file and operating point)")


def cmd_check(args) -> int:
    from .case import read_toml, resolve_cases
    from .errors import InputError
    from .results import resolved_toml

    if "base" in read_toml(args.case):
        # a study file (it names its base case file): validate it and its base
        from .study import load_study

        if args.sets:
            raise InputError("--set", "--set", args.sets[0], "not for a study file",
                             "vary fields in the study's [parameters] or set them in its "
                             "base case file")
        study = load_study(args.case)
        print(f"# {args.case}: study of {study.n_samples} sample(s) x "
              f"{len(study.operating_points)} point(s) of {study.base.name} "
              f"({study.kind}), all valid; parameters: {', '.join(study.paths)}")
        return 0
    cases = resolve_cases(args.case, args.sets)
    print(f"# {args.case}: {len(cases)} case(s), all valid")
    print(resolved_toml(cases))
    return 0


def cmd_run(args) -> int:
    from .batch import build_gas_batch
    from .case import resolve_cases
    from .model import run_model
    from .results import resolved_toml, summary_table
    from .store import write_store

    cases = resolve_cases(args.case, args.sets)
    batch = build_gas_batch(cases)          # reads and validates every trace file
    out = args.output or Path(args.case.stem + ".h5")
    if out.exists() and out.is_dir():
        raise InputError("-o", "output", str(out), "is a directory", "a file path")
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        max_cycles = max(c.numerics.max_cycles for c in cases)
        bar = tqdm(total=len(cases), desc="cases converged", unit="case", file=sys.stderr,
                   leave=False, dynamic_ncols=True, disable=None)

    def progress(cycle, n_active, n_conv, n_failed):
        if bar is not None:
            bar.n = n_conv + n_failed
            bar.set_postfix_str(f"cycle {cycle}/{max_cycles}, active {n_active}, "
                                f"failed {n_failed}")
            bar.refresh()

    result = run_model(cases, batch=batch, progress=progress, arch=args.arch)
    gas = result.gas
    if bar is not None:
        bar.close()
    coords, variables = result.store_contents()
    attrs = {
        "title": "ringsim-ti results",
        "case_file": str(args.case),
        "case_file_toml": args.case.read_text(encoding="utf-8"),
        "resolved_cases_toml": resolved_toml(cases),
        "set_overrides": "\n".join(args.sets),
        "conventions": "SI units; crank angle 0 = gas-exchange TDC, firing TDC at 360 deg",
    }
    write_store(out, coords, variables, attrs)
    print(summary_table(cases, gas, result.lube, result.oil))
    n_bad = sum(1 for s in gas.status if s != "ok")
    print(f"\nwrote {out} ({len(cases)} cases, {n_bad} failed)")
    return 0 if n_bad == 0 else 1


def cmd_plot(args) -> int:
    from .plots import plot_store

    files = plot_store(args.store, args.output)
    for f in files:
        print(f)
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ringsim", description="ringsim-ti: piston-ring-pack "
                                 "simulator (blow-by, friction, oil consumption)")
    ap.add_argument("--version", action="version", version=f"ringsim-ti {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run all operating points of a case file as one batch")
    _add_case_args(p)
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="result store (HDF5); default <case>.h5 in the working directory")
    p.add_argument("--arch", default="cpu", choices=("cpu", "gpu", "cuda", "vulkan", "metal"),
                   help="Taichi backend (default cpu)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a case file and print the resolved cases "
                                     "(or validate a study file and its base case file)")
    _add_case_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("plot", help="write PNG plots of a result store")
    p.add_argument("store", type=Path, help="result store (HDF5) written by ringsim run")
    p.add_argument("-o", "--output", type=Path, default=Path("plots"), help="output directory")
    p.set_defaults(func=cmd_plot)

    from .film import add_film_parser
    from .study import add_study_parser

    add_film_parser(sub)
    add_study_parser(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"ringsim: error: {exc.message()}", file=sys.stderr)
        return EXIT_INPUT
    except ValueError as exc:
        if args.command != "film":   # the film calculator validates its options by ValueError
            raise
        print(f"ringsim: error: film: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("ringsim: interrupted; no output written", file=sys.stderr)
        return 130
    except BrokenPipeError:   # e.g. `ringsim check ... | head`
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
