"""``ringsim study``: the command line of studies (also ``python -m ringsim_ti.studies``).

Exit codes: 0 all cases ok, 1 some cases failed, 2 bad input (one line
``ringsim: error: ...``, nothing written), 130 interrupted (the store keeps
every finished chunk; ``--resume`` continues it).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .archprobe import ARCH_CHOICES, ARCH_HELP, resolve_arch
from .compile_notice import mark_compiled
from .errors import InputError


def add_study_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``ringsim study`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "study", help="run a tolerance study or parameter scan of a case file",
        description="Run a study file (design x varied case fields) as chunked model batches "
                    "into a resumable HDF5 study store.")
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="study store (HDF5); default <study>.h5 in the working directory")
    p.add_argument("--samples", type=int, default=None, help="number of samples N (overrides "
                   "[design] samples; for saltelli the base N)")
    p.add_argument("--seed", type=int, default=None, help="random seed (overrides [design] seed)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted store: its finished chunks are verified "
                        "(checksums) and kept, damaged and missing ones computed")
    p.add_argument("--force", action="store_true",
                   help="replace an existing file at -o with a new study")
    p.add_argument("--max-memory", default=None, metavar="BYTES",
                   help="memory budget of one model batch and of the design, e.g. 2GB or "
                        "512MiB (default 25 %% of the physical memory)")
    p.add_argument("--chunk-samples", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--traces", action="store_true",
                   help="also store the crank-resolved traces of every case (large)")
    p.add_argument("--arch", default="cpu", choices=ARCH_CHOICES, help=ARCH_HELP)
    p.add_argument("--allow-unused", action="store_true",
                   help="accept a parameter the base case's numerics.physics does not read, "
                        "with a warning (default: an error)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="run the chunks as shards on a local Dask cluster of N worker "
                        "processes (needs the distributed extra)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the chunks as shards on the workers of a running Dask "
                        "scheduler, e.g. tcp://host:8786 (workers with --nthreads 1)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or chunk log")
    p.set_defaults(func=run_study_cli)
    return p


def run_study_cli(args) -> int:
    """``ringsim study``: 0 all cases ok, 1 some failed, 130 interrupted (InputError -> caller)."""
    # imported here, not at module level: `ringsim --help` and `ringsim run` build this
    # parser too, and need none of the study machinery (case loader, h5py, samplers)
    from .outpath import check_output_path
    from .study_file import load_study
    from .study_memory import parse_bytes
    from .study_runner import stored_design
    from .study_summary import summary

    out = args.output or Path(args.study.stem + ".h5")
    if args.resume and args.force:
        raise InputError("--force", "--force", True, "not together with --resume",
                         "--resume to continue the store, or --force to start it again")
    runner, cluster = select_runner(args.workers, args.scheduler)   # refused before any work
    # an existing store is what --resume continues; otherwise it is replaced only by --force
    check_output_path(out, "-o", force=args.force or args.resume, replace_store=False)
    max_memory = parse_bytes(args.max_memory) if args.max_memory is not None else None
    if args.chunk_samples is not None and args.chunk_samples < 1:
        raise InputError("--chunk-samples", "chunk_samples", args.chunk_samples, "out of range",
                         ">= 1")
    samples, seed = args.samples, args.seed
    if args.resume and (samples is None or seed is None):
        stored = stored_design(out)       # resume with the interrupted run's --samples/--seed
        if stored is not None:
            if samples is None and stored.get("kind") != "grid":
                samples = stored.get("samples")
            seed = stored.get("seed") if seed is None else seed
    study = load_study(args.study, samples=samples, seed=seed, max_memory=max_memory,
                       allow_unused=args.allow_unused)
    from .cli import warn

    warn(study.warnings)
    _refuse_inputs_as_output(out, study)
    stamp = _announce_if_cold(study, resolve_arch(args.arch))   # before the store exists
    def chunk_log(line):
        print(f"ringsim study: {line}", file=sys.stderr, flush=True)
    log = chunk_log if not args.quiet and not sys.stderr.isatty() else None
    from .schema import command_line

    try:
        res = runner(study, out, resume=args.resume, force=args.force, max_memory=max_memory,
                     chunk_samples=args.chunk_samples, traces=args.traces, arch=args.arch,
                     quiet=args.quiet, log=log, command=command_line(getattr(args, "argv", None)),
                     **cluster)
    except KeyboardInterrupt:
        print(f"ringsim study: interrupted; {out} holds every finished chunk; continue with "
              f"--resume", file=sys.stderr)
        return 130
    print(summary(out))
    print(f"\nwrote {out} ({res.n_cases} cases = {study.n_samples} samples x "
          f"{len(study.operating_points)} operating point(s), {res.n_failed} failed; "
          f"{res.chunks_run} of {res.n_chunks} chunks of {res.chunk_samples} samples run now"
          + (f", {res.chunks_damaged} of them found damaged" if res.chunks_damaged else "")
          + f"; {res.elapsed_s:.1f} s)")
    if res.chunks_run:             # kernels were compiled (a finished store runs none)
        mark_compiled(stamp)
    return 0 if res.n_failed == 0 else 1


def select_runner(workers: int | None, scheduler: str | None):
    """(run function, its cluster arguments): run_study here, or on a Dask cluster with
    --workers / --scheduler (ringsim_ti.study_dask); the CLI and ringsim_ti.study()."""
    if workers is None and scheduler is None:
        from .study_runner import run_study

        return run_study, {}
    if workers is not None and scheduler is not None:
        raise InputError("--workers", "--workers", workers, "not together with "
                         "--scheduler", "--workers N for a local cluster, or --scheduler "
                         "ADDRESS for a running one")
    if workers is not None and workers < 1:
        raise InputError("--workers", "workers", workers, "out of range", ">= 1")
    from .study_dask import _import_distributed, run_study_dask

    if workers is not None:
        _import_distributed("--workers", workers)
    else:
        _import_distributed("--scheduler", scheduler)
    return run_study_dask, {"workers": workers, "scheduler": scheduler}


def _announce_if_cold(study, taichi_arch: str):
    """The compile notice (ringsim_ti.compile_notice) for the study's base cases."""
    from .case import resolve_cases
    from .compile_notice import announce_if_cold

    return announce_if_cold(resolve_cases(study.base), taichi_arch)


def _refuse_inputs_as_output(out: Path, study) -> None:
    """-o must not name an input of the study (even with --force)."""
    if not os.path.lexists(out):
        return
    from .case import resolve_cases
    from .outpath import refuse_inputs_as_output

    inputs = [study.file, study.base] + [c.trace_path() for c in resolve_cases(study.base)]
    refuse_inputs_as_output(out, inputs, "this study", "a new file, or the study's own store")


def main(argv=None) -> int:
    """``python -m ringsim_ti.studies STUDY.toml ...`` (same as ``ringsim study``)."""
    from .cli import main as cli_main

    return cli_main(["study", *(sys.argv[1:] if argv is None else argv)])
