"""Command line: ``ringsim run | check | plot`` (and ``film``, ``study``).

Every input error prints one line ``ringsim: error: FILE: FIELD = VALUE:
REASON (allowed ...)`` on stderr and exits with code 2, writing nothing. So do
the errors no input check names (a nested value past Python's recursion limit,
memory exhausted, an unreadable or unwritable file, bad text encoding, a value
the numerics refuse): one line naming what failed, exit 2, no traceback.

``run`` does everything it can check before it simulates (the cases, every
trace file, the settings the batch shares, its memory, the output path);
``check`` does exactly the same and stops there. ``run`` then probes ``--arch``
(ringsim_ti.archprobe: an arch this machine lacks is an input error too) and,
on a cold kernel cache, says once that it compiles (ringsim_ti.compile_notice).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import __version__
from .archprobe import ARCH_CHOICES, ARCH_HELP
from .errors import InputError, one_line

EXIT_INPUT = 2


def _add_case_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", type=Path, help="case file (TOML)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="PATH=VALUE",
                   help="override a case field, e.g. rings.CR.end_gap=0.3e-3 or oil=0W20 "
                        "(repeatable; applied after the case file and operating point)")
    _add_allow_unused_arg(p)


def _add_allow_unused_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-unused", action="store_true",
                   help="accept a --set (or study parameter) of a field the selected "
                        "numerics.physics does not read, with a warning (default: an error)")


def warn(lines: list[str]) -> None:
    """One ``ringsim: warning: ...`` line on stderr per message."""
    for line in lines:
        print(one_line(f"ringsim: warning: {line}"), file=sys.stderr)


def _add_force_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--force", action="store_true",
                   help="replace an existing -o file even if it is not a ringsim store")


def _probe_writable(out: Path) -> None:
    """Create and remove a file beside ``out``: permissions alone do not tell (root
    passes every access check, /proc and read-only mounts refuse the write), and a run
    that cannot write its store would lose its results."""
    probe = out.with_name(f".{out.name}.probe-{os.getpid()}")
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise InputError("-o", "output", str(out), f"cannot create a file in its directory "
                         f"({exc.strerror})", "a path in a writable directory") from None
    os.close(fd)
    os.unlink(probe)


def prepare_run(case: Path, sets: list[str], output: Path | None, force: bool,
                allow_unused: bool = False):
    """Everything ``run`` checks before it simulates: (cases, gas batch, output path).

    output None: not checked (``check`` without ``-o``). A --set of a field the
    selected physics does not read is an InputError (allow_unused: a warning)."""
    from .batch import check_batch
    from .case import resolve_cases
    from .field_physics import check_unused
    from .outpath import check_output_path, refuse_inputs_as_output

    cases = resolve_cases(case, sets)
    warn(check_unused(cases, sets, allow_unused=allow_unused))
    batch = check_batch(cases)           # shared settings, memory, every trace file
    if output is not None:
        output = check_output_path(output, "-o", force=force)
        refuse_inputs_as_output(output, [case] + [c.trace_path() for c in cases])
        _probe_writable(output)
    return cases, batch, output


def _check_study(args) -> int:
    """``check`` of a study file: the study, its base case file, traces, shared settings."""
    from .batch import check_study
    from .case import resolve_cases
    from .check_summary import study_summary
    from .outpath import check_output_path
    from .results import resolved_toml
    from .studies import load_study
    from .study_memory import case_bytes, chunk_samples_for, default_max_memory

    for given, flag in ((args.sets, "--set"), (args.case_name, "--case")):
        if given:
            raise InputError(flag, flag, given[0] if flag == "--set" else given,
                             "not for a study file", "vary fields in the study's "
                             "[parameters] or set them in its base case file")
    study = load_study(args.case, allow_unused=args.allow_unused)
    warn(study.warnings)
    check_study(study)
    if args.output is not None:
        _probe_writable(check_output_path(args.output, "-o", force=args.force,
                                          replace_store=False))
    points = resolve_cases(study.base, only=set(study.operating_points))
    per_case, budget = max(case_bytes(c) for c in points), default_max_memory()
    chunk = chunk_samples_for(budget, per_case, len(points), study.n_samples)
    print(study_summary(study, points, chunk, per_case, budget))
    if args.full:
        print("\n" + resolved_toml(points))
    return 0


def _one_case(path: Path, cases, name: str):
    """The case called ``name`` (``--case``), else the InputError listing the names."""
    for c in cases:
        if c.name == name:
            return c
    raise InputError(str(path), "--case", name, "no such case",
                     "one of " + ", ".join(c.name for c in cases))


def cmd_check(args) -> int:
    from .case import read_toml
    from .check_summary import case_file_summary
    from .results import resolved_toml

    if "base" in read_toml(args.case):
        return _check_study(args)        # a study file names its base case file
    cases, _, _ = prepare_run(args.case, args.sets, args.output, args.force,
                              args.allow_unused)
    if args.case_name is not None:
        print(resolved_toml([_one_case(args.case, cases, args.case_name)]))
    elif args.full:
        print(f"# {args.case}: {len(cases)} case(s), all valid")
        print(resolved_toml(cases))
    else:
        print(case_file_summary(args.case, cases))
    return 0


def cmd_run(args) -> int:
    from .archprobe import resolve_arch
    from .compile_notice import announce_if_cold, mark_compiled
    from .model import run_model
    from .api import write_run_store
    from .schema import command_line
    from .summary_table import summary_table

    out = args.output or Path(args.case.stem + ".h5")
    cases, batch, out = prepare_run(args.case, args.sets, out, args.force, args.allow_unused)
    # an arch this machine lacks is an input error before anything runs or is written
    stamp = announce_if_cold(cases, resolve_arch(args.arch))
    from .progress import Progress

    max_cycles = max(c.numerics.max_cycles for c in cases)
    shown = Progress(len(cases), "ringsim run", quiet=args.quiet)

    def progress(cycle, n_active, n_conv, n_failed):
        shown.update(n_conv + n_failed, f"cycle {cycle}/{max_cycles}, converged {n_conv}, "
                                        f"failed {n_failed}")

    try:
        result = run_model(cases, batch=batch, progress=progress, arch=args.arch)
    finally:
        shown.close()
    mark_compiled(stamp)
    gas = result.gas
    write_run_store(out, cases, result, arch=args.arch, command=command_line(args.argv),
                    case_file=args.case, sets=args.sets)
    print(summary_table(cases, gas, result.lube, result.oil))
    n_bad = sum(1 for s in gas.status if s != "ok")
    print(f"\nwrote {out} ({len(cases)} cases, {n_bad} failed)")
    return 0 if n_bad == 0 else 1


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ringsim", description="ringsim-ti: piston-ring-pack "
                                 "simulator (blow-by, friction, oil consumption)")
    ap.add_argument("--version", action="version", version=f"ringsim-ti {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run all operating points of a case file as one batch")
    _add_case_args(p)
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="result store (HDF5); default <case>.h5 in the working directory; "
                        "an existing file is replaced only if it is a ringsim store")
    _add_force_arg(p)
    p.add_argument("--arch", default="cpu", choices=ARCH_CHOICES, help=ARCH_HELP)
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar (on a terminal) or progress lines (elsewhere)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a case file (its traces, the settings the "
                                     "batch shares, its memory) and print a summary of its "
                                     "cases, or validate a study file and its base case file")
    _add_case_args(p)
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="also check this output path as run (or study) would")
    _add_force_arg(p)
    p.add_argument("--full", action="store_true",
                   help="print every resolved field of every case as TOML (default: a "
                        "one-screen summary)")
    p.add_argument("--case", dest="case_name", default=None, metavar="NAME",
                   help="print the resolved TOML of the one case NAME")
    p.set_defaults(func=cmd_check)

    from .film import add_film_parser
    from .plots import add_plot_parser
    from .study_cli import add_study_parser    # not .study: that imports every study module

    add_plot_parser(sub)
    add_film_parser(sub)
    add_study_parser(sub)
    return ap


def _error(text: str) -> int:
    """Print ``ringsim: error: TEXT`` as one line (any character the terminal cannot
    show escaped); returns the input-error exit code."""
    line = one_line(f"ringsim: error: {text}")
    enc = getattr(sys.stderr, "encoding", None) or "utf-8"
    print(line.encode(enc, "backslashreplace").decode(enc, "replace"), file=sys.stderr)
    return EXIT_INPUT


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else exc.__class__.__name__


def _os_error(exc: OSError) -> str:
    what = f" {exc.filename}" if exc.filename else ""
    return f"cannot read or write{what}: {exc.strerror or _first_line(exc)}"


def _safe_output() -> None:
    """Characters the terminal's encoding lacks (a ring name in another script) are
    printed escaped instead of failing the run after its store is written."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else list(argv)
    _safe_output()
    try:
        return args.func(args)
    except InputError as exc:
        return _error(exc.message())
    except KeyboardInterrupt:
        print("ringsim: interrupted; no output written", file=sys.stderr)
        return 130
    except BrokenPipeError:   # e.g. `ringsim check ... | head`
        return 0
    except RecursionError:
        return _error("input nested too deeply to process (Python's recursion limit)")
    except MemoryError:
        return _error("out of memory: the batch does not fit this machine; use a coarser "
                      "numerics.crank_step or liner_node_spacing, fewer profile_nodes or "
                      "fewer operating points per run")
    except OSError as exc:
        return _error(_os_error(exc))
    except UnicodeError as exc:
        return _error(f"text encoding: {_first_line(exc)}")
    except ValueError as exc:
        if args.command == "film":   # the film calculator validates its options by ValueError
            return _error(f"film: {_first_line(exc)}")
        return _error(f"invalid value: {_first_line(exc)}")


if __name__ == "__main__":
    raise SystemExit(main())
