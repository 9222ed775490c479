"""Benchmark: one gas-flow study in one process vs on a 2-worker local Dask cluster.

    python scripts/bench_dask.py                  # 2048 samples (a few minutes on 2 cores)
    python scripts/bench_dask.py --samples 256 --workers 2 --json dask.json

Measured in ONE run on ONE machine (ratios of numbers measured side by side):

* The study: a Latin-hypercube study (CR end gap, SR end gap, CR side clearance) of
  the EA111 2500rpm_100% point of cases/ea111/engine_map.toml with the gas flow alone
  (numerics.physics = "gas_flow"), ``--samples`` samples, seed 1.
* Single process: ``run_study`` into a temporary store (the memory-based chunk size),
  after a 4-sample warm-up study in the same process (ti.init, kernel cache load).
* Cluster: a LocalCluster of ``--workers`` spawned processes of one Dask thread each
  (start time reported), a warm-up study of 2 samples per worker, then the same study
  through ``run_study_dask`` (shards: the chunk size capped at 2 shards per worker;
  Taichi's own CPU thread count per worker, as ``--workers`` leaves it).
  ratio = single-process wall time / cluster wall time (> 1: the cluster is faster).
* Scheduling overhead per shard = (cluster wall time x workers - the shards'
  compute time in the workers, from Dask's task stream) / shards: worker time not
  spent computing (submission, transfers, store writes the workers wait on, the
  idle tail). Also the round trip of one trivial task (submit -> result, 50 in a row).
* Check: both stores hold the same blow-by, bit for bit.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
EA111 = ROOT / "cases" / "ea111"
POINT = "2500rpm_100%"


def write_study(tmp: Path) -> Path:
    """The gas-flow study file (and its base case, engine_map.toml with the gas flow)."""
    text = (EA111 / "engine_map.toml").read_text()
    assert text.count('physics = "ring_pack"') == 1
    (tmp / "case.toml").write_text(text.replace('physics = "ring_pack"', 'physics = "gas_flow"'))
    if (EA111 / "traces").exists():
        (tmp / "traces").symlink_to(EA111 / "traces")
    path = tmp / "study.toml"
    path.write_text(textwrap.dedent(f"""\
        base = "case.toml"
        operating_points = ["{POINT}"]
        [design]
        kind = "latin_hypercube"
        samples = 4
        seed = 1
        [parameters."rings.CR.end_gap"]
        distribution = "uniform"
        lower = 0.20e-3
        upper = 0.40e-3
        [parameters."rings.SR.end_gap"]
        distribution = "uniform"
        lower = 0.35e-3
        upper = 0.55e-3
        [parameters."rings.CR.side_clearance"]
        distribution = "uniform"
        lower = 30e-6
        upper = 70e-6
        """))
    return path


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def round_trip_ms(client, n: int = 50) -> float:
    """Mean submit -> result time of a trivial task [ms], n in a row."""
    t0 = time.perf_counter()
    for i in range(n):
        client.submit(abs, -i, pure=False).result()
    return (time.perf_counter() - t0) / n * 1e3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2048)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = ap.parse_args()

    import distributed
    import h5py

    from ringsim_ti.studies import load_study, run_study
    from ringsim_ti.study_dask import local_cluster, run_study_dask

    tmp = Path(tempfile.mkdtemp(prefix="bench_dask_"))
    try:
        path = write_study(tmp)
        run_study(load_study(path), tmp / "warm1.h5")
        one, t_one = timed(run_study, load_study(path, samples=args.samples), tmp / "one.h5")
        cluster, t_start = timed(local_cluster, args.workers)
        try:
            addr = cluster.scheduler_address
            threads = None          # as --workers does: Taichi's own thread count
            _, t_warm = timed(run_study_dask, load_study(path, samples=2 * args.workers),
                              tmp / "warm2.h5", scheduler=addr, cpu_threads=threads)
            with distributed.Client(addr) as client:
                rtt = round_trip_ms(client)
                with distributed.get_task_stream(client) as ts:
                    many, t_many = timed(run_study_dask, load_study(path, samples=args.samples),
                                         tmp / "many.h5", scheduler=addr,
                                         cpu_threads=threads)
            compute = sum(s["stop"] - s["start"] for t in ts.data if
                          str(t["key"]).startswith("ringsim-shard")
                          for s in t["startstops"] if s["action"] == "compute")
        finally:
            cluster.close()
        with h5py.File(tmp / "one.h5") as a, h5py.File(tmp / "many.h5") as b:
            same = bool(np.array_equal(a["blowby"][()], b["blowby"][()], equal_nan=True))
    finally:
        shutil.rmtree(tmp)
    shards = many.n_chunks
    report = {
        "samples": args.samples, "workers": args.workers,
        "single_process": {"wall_s": t_one, "chunks": one.n_chunks,
                           "chunk_samples": one.chunk_samples},
        "cluster": {"start_s": t_start, "warmup_study_s": t_warm, "wall_s": t_many,
                    "shards": shards, "shard_samples": many.chunk_samples,
                    "shard_compute_s": compute,
                    "overhead_per_shard_s": (t_many * args.workers - compute) / shards,
                    "trivial_task_round_trip_ms": rtt},
        "ratio_single_over_cluster": t_one / t_many, "same_blowby": same,
    }
    c = report["cluster"]
    print(f"gas-flow study, {args.samples} samples at {POINT}")
    print(f"  1 process           : {t_one:8.2f} s  ({one.n_chunks} chunk(s) of "
          f"{one.chunk_samples} samples)")
    print(f"  {args.workers}-worker LocalCluster: {t_many:8.2f} s  ({shards} shards of "
          f"{many.chunk_samples} samples; cluster start {t_start:.2f} s, warm-up study "
          f"{t_warm:.2f} s, not counted)")
    print(f"  wall-clock ratio 1 process / cluster: {report['ratio_single_over_cluster']:.2f}")
    print(f"  shard compute in the workers: {compute:.2f} s; scheduling overhead per shard "
          f"{c['overhead_per_shard_s'] * 1e3:.0f} ms; trivial task round trip {rtt:.1f} ms")
    print(f"  blow-by of both stores bit-identical: {same}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
