"""Performance benchmark of ringsim-ti: batch throughput, counters, memory, projections.

Everything below is measured in ONE run on ONE machine, so the speeds are
reported as ratios of numbers measured side by side (shared machines are noisy).

    python scripts/bench.py                 # full default (see "Duration")
    python scripts/bench.py --quick         # ~2-3 min once the kernels are cached
    python scripts/bench.py --json bench.json --coupled-batches 1 16 64 --cycles 2

What is measured, and how (the choices this script makes):

* Cases. A batch of B cases is the EA111 2500rpm_100% point perturbed like a
  real tolerance study: the samples of the study file's own design and
  parameters (cases/ea111/tolerance_study.toml on engine_map.toml; the gas
  flow with --set numerics.physics=gas_flow), ``--pool`` distinct samples (default 256, the
  same pool for every B: the B = 1 case is sample 0 of it), repeated
  cyclically beyond that. Every case runs a FIXED number of cycles
  (numerics.max_cycles = min_cycles = n, cycle_tolerance = 1e-12), so the work
  per case is known; case-cycles = sum of the cycles the cases ran (a case that
  fails stops early and is counted with the cycles it ran).
* One subprocess per (physics, B): it resolves the cases, warms up (a one-case
  run of the same physics: compiles or loads the kernels from the offline
  cache), then times ``ringsim_ti.model.run_model(cases)`` (the whole model:
  batch building, kernels, oil consumption, result assembly) with wall time
  (perf_counter) and process CPU time (all threads). Small batches are run
  ``repeats`` times (so that at least ``--min-cases`` cases are timed), each
  repeat on the next B samples of the pool, and the mean per run is reported
  (the samples' work differs: the gas flow's RK4 sub-steps per cycle vary ~4x
  across the tolerance study's samples, so one fixed sample would bias B = 1). Its peak RSS (getrusage ru_maxrss) is read after
  the timed runs; the memory per case b is the slope of MB = a + b B between
  the physics' two largest batches (a B = 1 worker that compiled the kernels
  peaks at the compiler's memory). Pages of np.zeros count only once written,
  and the coupled limit-cycle window fills one slot per cycle over
  numerics.max_period cycles, so the fixed-cycle batches show part of it;
  ``--steady-memory`` (default on) also measures B = 16 and 64 over 8 cycles,
  a converging case's real holding.
* Drift check: B = 1 runs once more after the physics' largest batch; the
  B = 1 reference of every ratio (batch_gain, "vs B=1") pools both B = 1 runs,
  and the table shows the rerun as "1*" so the drift of a shared machine is
  visible. Every ratio is also given from process CPU time (batch_gain_cpu),
  which other load on the machine disturbs less than wall time.
* Counters (coupled; from the face traces the model returns, i.e. the LAST
  cycle run, extrapolated to all timed cycles):
  - Newton iterations per face-step: ``res.lube.newton_iterations_mean``;
  - film solves per face-step: ``res.lube.film_solves_mean`` (counted by the
    secant equilibrium search); on older code without that counter, 2 x Newton
    iterations + 1, exact from its finite-difference loop (every Newton
    iteration solved the film at u and at u + du_fd, plus the last base
    evaluation);
  - Thomas sweeps per face-step = active-set passes summed over the face-step's
    film solves (``res.lube.film_passes_mean``: equilibrium's R_PASSES adds
    every solve's O_PASSES; each pass assembles the tridiagonal rows and runs
    one Thomas forward/backward sweep over the face's nodes);
  - node updates = sum over cases of (film nodes of the case, numerics.
    profile_nodes) x (Thomas sweeps per face-step) x faces x crank steps x
    cycles, i.e. one node of one active-set pass (assemble + Thomas + iterate
    + set update). Node-update rate = node updates / wall time of run_model
    (the "kernel time" includes the rest of the crank step: gas flow, oil
    transport, consumption, contact, flow factors; it is a rate of the whole
    model expressed per film node update).
* NumPy reference, same run: one pass of the same discrete film problem (the
  finite-volume Reynolds rows of kernels/reynolds.py for a full smooth steady
  film; the incline slider of tests/kernels/test_reynolds.py with the coupled
  case's node count), assembled with NumPy and solved (a) by a hand Thomas loop
  over the nodes (one case), (b) by scipy.linalg.solve_banded (one case), (c)
  a hand Thomas loop vectorised over 1024 cases; plus the Taichi kernel
  ``reynolds.solve_reynolds`` on the same problem for 1 and 1024 rows (one
  active-set pass each: the film is full, asserted). Node-updates/s of each
  are in the table next to the coupled model's rate.
* Convergence cycles: the nominal EA111 2500rpm_100% case run once to
  convergence with its own numerics, coupled and gas flow alone.
* Store overhead: two small studies (``--study-samples`` samples and 16 times
  (gas) or twice (coupled) as many, of the same study files, their numerics
  fixed to 2 cycles) run end to end by ringsim_ti.studies.run_study into a
  temporary HDF5 store; overhead = study wall time - wall time inside
  run_model (resolving the samples, writing chunks, summary), split into a
  fixed part and a part per case by the two sizes.
* Warm-started cycles (where the code has ringsim_ti.warm_start, a study's
  default): the nominal case run to convergence, then ``--warm-samples`` samples
  of the coupled study started from its end state and run to convergence.
* Projection of a 10,000-sample study (one operating point):
      projected_10k_s = (10000 x cycles_to_converge + nominal_cycles_once)
                        / (case-cycles/s at the best measured B)
                        + 10000 x store overhead per case + fixed overhead
  and the same for the gas flow. cycles_to_converge is the warm-started
  samples' mean (coupled, with warm start; nominal_cycles_once = the nominal's
  own run) or the nominal case's cold cycle count (gas flow; coupled without
  warm start; nominal_cycles_once = 0). It assumes the study's chunks are as
  large as the best B (study_memory may choose smaller chunks).

Duration (kernels cached): the coupled model costs 0.1-0.25 s per case-cycle
and core (0.24 s measured at B = 1), so the default coupled B = 1024 x 2
cycles alone is 4-11 min. Measured on the 2-core development machine shared
with other sessions (load average 4-8): full default 737-1012 s (12-17 min;
coupled B = 1024: 418-658 s, B = 256: 154-215 s, gas B = 4096: 57-63 s);
``--quick`` (gas 1, 16, 256; coupled 1, 4, 16; 4 study samples) 63-118 s.
On such a machine the same B = 1 run drifts by up to 1.7x within one run
(the "1*" row): read the CPU-time ratios next to the wall-time ones. The first coupled run of a
fresh cache compiles the ring-pack kernel (80-200 s; RINGSIM_TI_CACHE).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

EA111 = ROOT / "cases" / "ea111"
POINT = "2500rpm_100%"
PHYSICS = {
    # the map and the study run the coupled pack; the gas benchmark selects the gas flow
    "gas": {"study": EA111 / "tolerance_study.toml", "case": EA111 / "engine_map.toml",
            "sets": ["numerics.physics=gas_flow"]},
    "coupled": {"study": EA111 / "tolerance_study.toml",
                "case": EA111 / "full_load_ring_pack_5W40.toml", "sets": []},
}
RESULT_TAG = "BENCH_RESULT "


def fixed_cycles(n: int) -> list[str]:
    return [f"numerics.max_cycles={n}", f"numerics.min_cycles={n}",
            "numerics.cycle_tolerance=1e-12"]


def maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: KiB


# ------------------------------------------------------------------ batch worker
def study_cases(physics: str, B: int, cycles: int, pool: int, seed: int | None = None):
    """B cases: samples of the physics' tolerance study (pool distinct, repeated), fixed
    cycle count."""
    from ringsim_ti.case import resolve_cases
    from ringsim_ti.studies import load_study

    n = min(B, pool)
    study = load_study(PHYSICS[physics]["study"], samples=pool, seed=seed)
    distinct = []
    for i in range(n):
        distinct += resolve_cases(study.base, study.sets_for(i) + PHYSICS[physics]["sets"]
                                  + fixed_cycles(cycles),
                                  only={POINT})
    return [distinct[i % n] for i in range(B)]


def worker(spec: dict) -> dict:
    """Time run_model on `repeats` batches of B cases: batch r holds pool samples r B ..
    (r + 1) B - 1 (cyclic), so a small batch's mean is over repeats x B different samples
    (their work differs: the gas flow's RK4 sub-steps per cycle vary ~4x across samples)."""
    from ringsim_ti.model import run_model

    physics, B, cycles, repeats = spec["physics"], spec["B"], spec["cycles"], spec["repeats"]
    t0 = time.perf_counter()
    cases_all = study_cases(physics, B * repeats, cycles, spec["pool"])
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_model(cases_all[:1])                   # compile / load the kernels, warm up
    t_warm = time.perf_counter() - t0
    rss_warm = maxrss_mb()
    wall = cpu = 0.0
    per = {k: [] for k in ("cycles", "substeps", "passes", "newton", "solves", "nodes")}
    status, F, n_steps = [], 0, 0
    for r in range(repeats):
        cases = cases_all[r * B:(r + 1) * B]
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_model(cases)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        per["cycles"].append(np.asarray(res.cycles, dtype=float))
        per["substeps"].append(np.asarray(res.gas.substeps, dtype=float))
        status += list(res.status)
        n_steps = int(res.gas.crank_angle.size)
        if res.lube is not None:
            F = len(res.lube.face_names)
            per["passes"].append(np.asarray(res.lube.film_passes_mean, dtype=float))
            per["newton"].append(np.asarray(res.lube.newton_iterations_mean, dtype=float))
            solves = getattr(res.lube, "film_solves_mean", None)   # counted since the secant
            per["solves"].append(np.asarray(solves if solves is not None else
                                            2.0 * np.asarray(res.lube.newton_iterations_mean)
                                            + 1.0, dtype=float))
            per["nodes"].append(np.array([c.numerics.profile_nodes for c in cases], float))
    per = {k: np.concatenate(v) if v else None for k, v in per.items()}
    out = {"physics": physics, "B": B, "cycles": cycles, "repeats": repeats,
           "distinct_samples": min(B * repeats, spec["pool"]),
           "wall_s": wall / repeats, "cpu_s": cpu / repeats,
           "case_cycles": int(round(per["cycles"].sum() / repeats)),
           "failed": int(sum(s != "ok" and not s.startswith("not periodic") for s in status)),
           "build_s": t_build, "warmup_s": t_warm, "rss_after_warmup_MB": rss_warm,
           "peak_rss_MB": maxrss_mb(), "threads": len(os.sched_getaffinity(0)),
           "n_steps": n_steps,
           "rk4_substeps_per_case_cycle": float(per["substeps"].mean()),
           "rk4_substeps_per_case_cycle_max_case": float(per["substeps"].max())}
    if F:
        passes, newton, nodes = per["passes"], per["newton"], per["nodes"]
        out.update(faces=F, film_nodes=float(nodes.mean()),
                   newton_per_face_step=float(newton.mean()),
                   film_solves_per_face_step=float(per["solves"].mean()),
                   sweeps_per_face_step=float(passes.mean()),
                   sweeps_per_face_step_max_case=float(passes.max()),
                   node_updates=float(np.sum(nodes * passes * per["cycles"]) * F * n_steps
                                      / repeats))
    return out


def run_worker(physics: str, B: int, cycles: int, pool: int, min_cases: int) -> dict:
    spec = {"physics": physics, "B": B, "cycles": cycles, "pool": pool,
            "repeats": max(1, math.ceil(min_cases / B))}
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, __file__, "--worker", json.dumps(spec)],
                       capture_output=True, text=True, env=os.environ.copy())
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith(RESULT_TAG)]
    if p.returncode != 0 or not lines:
        raise RuntimeError(f"worker {physics} B={B} failed (rc {p.returncode}):\n"
                           f"{p.stderr[-3000:]}")
    out = json.loads(lines[-1][len(RESULT_TAG):])
    out["process_s"] = time.perf_counter() - t0
    return out


# ------------------------------------------------------------------ NumPy reference
def incline_problem(n: int, L=1.0e-3, h_in=3.0e-6, h_out=1.0e-6, U=5.0, eta=0.02):
    """Parameters of the full-film incline slider (linear gap from h_in to h_out over L,
    edges at zero pressure, steady, smooth) of tests/kernels/test_reynolds.py."""
    return {"n": n, "L": L, "h_in": h_in, "h_out": h_out, "U": U, "eta": eta}


def numpy_rows(pb: dict):
    """Tridiagonal rows (lo, di, up, rhs) of kernels/reynolds.py's finite-volume balance for
    an all-full film: face flux F(i+1/2) = g_i (p_i - p_(i+1)) + C_i, g = h^3/(12 eta ds),
    C = U h / 2 at the faces; row i: F(i+1/2) - F(i-1/2) = 0; edge rows p = 0."""
    n, L = pb["n"], pb["L"]
    ds = L / (n - 1)
    s = (np.arange(n - 1) + 0.5) * ds                      # cell faces from the leading edge
    h = pb["h_in"] + (pb["h_out"] - pb["h_in"]) * s / L
    g = h ** 3 / (12.0 * pb["eta"] * ds)
    c = 0.5 * pb["U"] * h
    lo = np.zeros(n)
    di = np.ones(n)
    up = np.zeros(n)
    rhs = np.zeros(n)
    lo[1:-1] = -g[:-1]
    di[1:-1] = g[:-1] + g[1:]
    up[1:-1] = -g[1:]
    rhs[1:-1] = c[:-1] - c[1:]
    return lo, di, up, rhs


def thomas(lo, di, up, rhs):
    """Hand Thomas algorithm, a Python loop over the nodes (the last axis); works on one
    case (1-D arrays) or vectorised over leading case axes."""
    n = di.shape[-1]
    cp = np.empty_like(di)
    dp = np.empty_like(di)
    cp[..., 0] = up[..., 0] / di[..., 0]
    dp[..., 0] = rhs[..., 0] / di[..., 0]
    for i in range(1, n):
        den = di[..., i] - lo[..., i] * cp[..., i - 1]
        cp[..., i] = up[..., i] / den
        dp[..., i] = (rhs[..., i] - lo[..., i] * dp[..., i - 1]) / den
    for i in range(n - 2, -1, -1):
        dp[..., i] = dp[..., i] - cp[..., i] * dp[..., i + 1]
    return dp


def banded(lo, di, up, rhs):
    from scipy.linalg import solve_banded

    ab = np.zeros((3, di.size))
    ab[0, 1:] = up[:-1]
    ab[1] = di
    ab[2, :-1] = lo[1:]
    return solve_banded((1, 1), ab, rhs)


def taichi_incline(pb: dict, rows: int):
    """kernels/reynolds.py::solve_reynolds on the same problem for `rows` identical rows;
    returns (film (rows, N_FILM, n), out (rows, N_OUT), callable that re-solves)."""
    from ringsim_ti.kernels import reynolds as rs
    from ringsim_ti.runtime import init_taichi

    init_taichi("cpu")
    n = pb["n"]
    par = np.zeros((rows, rs.N_PAR))
    par[:, rs.P_B] = pb["L"]
    par[:, rs.P_U] = pb["U"]
    par[:, rs.P_ETA] = pb["eta"]
    par[:, rs.P_NODES] = n
    par[:, rs.P_SUPPLY] = abs(pb["U"]) * 1.0           # flooded
    par[:, rs.P_PROFILE] = 1.0
    prof = np.repeat(np.linspace(pb["h_in"] - pb["h_out"], 0.0, 3)[None, :], rows, axis=0)
    hmin = np.full(rows, pb["h_out"])
    film = np.zeros((rows, rs.N_FILM, n))
    wk = np.zeros((rows, rs.N_WK, n))
    out = np.zeros((rows, rs.N_OUT))

    def solve():
        film[:] = 0.0
        film[:, rs.FILM_FULL] = 1.0
        rs.solve_reynolds(hmin, par, prof, film, wk, out, 4 * n)

    solve()
    return film, out, solve


def _rate(fn, node_updates: float, min_s: float = 0.5) -> dict:
    """Time fn() repeatedly for at least min_s; node updates per call -> rate."""
    fn()
    k, t0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        fn()
        k += 1
        dt = time.perf_counter() - t0
        if dt >= min_s:
            break
    cpu = time.process_time() - c0
    return {"calls": k, "s_per_call": dt / k, "cpu_s_per_call": cpu / k,
            "node_updates_per_s": node_updates * k / dt}


def numpy_reference(n: int) -> dict:
    from ringsim_ti.kernels import reynolds as rs

    pb = incline_problem(n)
    rows = numpy_rows(pb)
    p_thomas = thomas(*rows)
    p_banded = banded(*rows)
    out = {"film_nodes": n}
    out["numpy_thomas_1case"] = _rate(lambda: thomas(*numpy_rows(pb)), n)
    out["scipy_solve_banded_1case"] = _rate(lambda: banded(*numpy_rows(pb)), n)
    Bv = 1024
    rows_b = [np.repeat(r[None, :], Bv, axis=0) for r in rows]
    out[f"numpy_thomas_vectorised_{Bv}cases"] = _rate(lambda: thomas(*rows_b), n * Bv)
    for R in (1, 1024):
        film_r, res, solve = taichi_incline(pb, R)
        passes = int(res[:, rs.O_PASSES].max())
        assert passes == 1, passes                      # full film: one active-set pass
        out[f"taichi_solve_reynolds_{R}rows"] = _rate(solve, n * R * passes)
        if R == 1:
            film = film_r
    scale = np.abs(p_banded).max()
    out["max_rel_diff_thomas_vs_banded"] = float(np.abs(p_thomas - p_banded).max() / scale)
    out["max_rel_diff_taichi_vs_numpy"] = float(np.abs(film[0, rs.FILM_P] - p_banded).max()
                                                / scale)
    return out


# ------------------------------------------------------------------ convergence, store
def convergence_cycles(physics: str) -> dict:
    from ringsim_ti.case import resolve_cases
    from ringsim_ti.model import run_model

    cases = resolve_cases(PHYSICS[physics]["case"], PHYSICS[physics]["sets"],
                          only={POINT})   # its own numerics
    t0 = time.perf_counter()
    res = run_model(cases)
    return {"cycles": int(res.cycles[0]), "converged": bool(res.converged[0]),
            "period": int(res.gas.period[0]), "wall_s": time.perf_counter() - t0,
            "status": res.status[0]}


def warm_cycles(samples: int) -> dict | None:
    """Cycles to converge of the coupled study's first ``samples`` samples started from
    the nominal case's converged state, as a study does by default ([design]
    warm_start); None where the code has no warm start."""
    try:
        from ringsim_ti import warm_start
    except ImportError:
        return None
    if ROOT not in Path(warm_start.__file__).resolve().parents:
        return None   # an editable install of newer code answered for a checkout without it
    nominal_states = warm_start.nominal_states
    from ringsim_ti.case import resolve_cases
    from ringsim_ti.model import run_model
    from ringsim_ti.studies import load_study

    study = load_study(PHYSICS["coupled"]["study"])
    nominal = resolve_cases(study.base, only={POINT})
    t0 = time.perf_counter()
    states, res0 = nominal_states(nominal)
    cases = [resolve_cases(study.base, study.sets_for(i), only={POINT})[0]
             for i in range(samples)]
    res = run_model(cases, warm=states * samples)
    return {"nominal_cycles": int(res0.cycles[0]), "samples": samples,
            "cycles": [int(c) for c in res.cycles], "mean_cycles": float(res.cycles.mean()),
            "warm_started": int(np.sum(res.gas.warm_started)),
            "converged": int(np.sum(res.converged)), "wall_s": time.perf_counter() - t0}


def store_overhead(physics: str, samples: int, factor: int) -> dict:
    """Study overhead outside run_model: a fixed part (loading, sampling, creating the
    store, the summary) and a part per case, from end-to-end studies of ``samples`` and
    ``factor`` x ``samples`` samples (a small study alone would charge the fixed part to
    its few cases)."""
    small, large = (study_overhead(physics, n) for n in (samples, factor * samples))
    per_case = ((large["overhead_s"] - small["overhead_s"])
                / max(1, large["samples"] - small["samples"]))
    return {"runs": [small, large], "overhead_per_case_s": max(0.0, per_case),
            "overhead_fixed_s": small["overhead_s"] - per_case * small["samples"],
            "store_bytes_per_case": large["store_bytes_per_case"]}


def study_overhead(physics: str, samples: int, cycles: int = 2) -> dict:
    """End-to-end run_study of `samples` samples (fixed cycles); overhead outside run_model."""
    import ringsim_ti.model as model
    from ringsim_ti.studies import load_study, run_study

    study = load_study(PHYSICS[physics]["study"], samples=samples)
    base_sets = study.sets_for
    study.sets_for = lambda i: base_sets(i) + PHYSICS[physics]["sets"] + fixed_cycles(cycles)
    real = model.run_model
    inside = [0.0]

    def timed(*a, **k):
        t0 = time.perf_counter()
        try:
            return real(*a, **k)
        finally:
            inside[0] += time.perf_counter() - t0

    model.run_model = timed
    try:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            outcome = run_study(study, Path(tmp) / "bench_store.h5", quiet=True)
            wall = time.perf_counter() - t0
            size = (Path(tmp) / "bench_store.h5").stat().st_size
    finally:
        model.run_model = real
    n = outcome.n_cases
    return {"samples": n, "chunks": outcome.n_chunks, "study_wall_s": wall,
            "run_model_s": inside[0], "overhead_s": wall - inside[0],
            "store_bytes_per_case": size / n}


# ------------------------------------------------------------------ report
def fit_memory(rows: list[dict]) -> dict:
    B = np.array([r["B"] for r in rows], dtype=float)
    mb = np.array([r["peak_rss_MB"] for r in rows])
    if len(set(B)) < 2:
        return {"MB_per_case": float("nan"), "MB_intercept": float(mb[0]),
                "between_B": [int(B[0]), int(B[0])]}
    # the slope between the two largest batches: a B = 1 worker that compiled the kernels
    # (a cold cache: ~1.7 GB for the coupled kernel) has a peak RSS of the compiler's
    i, j = np.argsort(B)[-2:]
    b = (mb[j] - mb[i]) / (B[j] - B[i])
    return {"MB_per_case": float(b), "MB_intercept": float(mb[j] - b * B[j]),
            "between_B": [int(B[i]), int(B[j])]}


def b1_rate(rows: list[dict], again: dict | None) -> tuple[float, float]:
    """(case-cycles/s wall, per CPU s) at B = 1: the first and the repeated B = 1 runs
    pooled (total case-cycles / total time), or the smallest batch if B = 1 was not run."""
    ones = [r for r in rows if r["B"] == 1] + ([again] if again else [])
    ones = ones or [min(rows, key=lambda r: r["B"])]
    cc = sum(r["case_cycles"] for r in ones)
    return (cc / sum(r["wall_s"] for r in ones), cc / sum(r["cpu_s"] for r in ones))


def summarize(rows: list[dict], again: dict | None = None) -> None:
    for r in rows + ([again] if again else []):
        r["case_cycles_per_s"] = r["case_cycles"] / r["wall_s"]
        r["case_cycles_per_cpu_s"] = r["case_cycles"] / r["cpu_s"]
        r["ms_per_case_cycle"] = 1e3 * r["wall_s"] / r["case_cycles"]
    w1, c1 = b1_rate(rows, again)
    for r in rows + ([again] if again else []):
        r["speedup_vs_B1"] = r["case_cycles_per_s"] / w1
        r["cpu_speedup_vs_B1"] = r["case_cycles_per_cpu_s"] / c1
        if "node_updates" in r:
            r["node_updates_per_s"] = r["node_updates"] / r["wall_s"]


def dask_row(samples: int, workers: int) -> dict:
    """scripts/bench_dask.py's measurement (its own process: a Dask cluster beside this
    process's Taichi runtime would share its cores), as a dict."""
    with tempfile.TemporaryDirectory(prefix="bench_dask_row_") as tmp:
        out = Path(tmp) / "dask.json"
        subprocess.run([sys.executable, str(ROOT / "scripts" / "bench_dask.py"), "--samples",
                        str(samples), "--workers", str(workers), "--json", str(out)],
                       check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


def print_tables(report: dict) -> None:
    print()
    hdr = (f"{'physics':8} {'B':>5} {'case-cyc':>8} {'wall[s]':>8} {'cpu[s]':>8} "
           f"{'cpu/wall':>8} {'cc/s[1/s]':>10} {'cc/cpu-s':>9} {'ms/cc':>8} {'vs B=1[-]':>9} "
           f"{'cpu vs B=1':>10} "
           f"{'peakRSS[MB]':>11} {'solves/fs':>9} {'sweeps/fs':>9} {'node-upd/s':>10}")
    print(hdr)
    print("-" * len(hdr))
    for phys in ("gas", "coupled"):
        rows = report["runs"].get(phys, [])
        if phys in report["b1_again"]:
            rows = rows + [dict(report["b1_again"][phys], B_label="1*")]
        for r in rows:
            extra = ""
            if "node_updates" in r:
                extra = (f" {r['film_solves_per_face_step']:9.2f} {r['sweeps_per_face_step']:9.2f}"
                         f" {r['node_updates_per_s']:10.3e}")
            print(f"{phys:8} {r.get('B_label', str(r['B'])):>5} {r['case_cycles']:8d} "
                  f"{r['wall_s']:8.3f} {r['cpu_s']:8.3f} {r['cpu_s'] / r['wall_s']:8.2f} "
                  f"{r['case_cycles_per_s']:10.3f} {r['case_cycles_per_cpu_s']:9.3f} "
                  f"{r['ms_per_case_cycle']:8.2f} {r['speedup_vs_B1']:9.2f} "
                  f"{r['cpu_speedup_vs_B1']:10.2f} {r['peak_rss_MB']:11.1f}{extra}")
    print("(1* = B = 1 rerun after the batches (drift check); 'vs B=1' divides by the pooled "
          "B = 1 runs; cc/cpu-s and 'cpu vs B=1' use process CPU time, less sensitive to other "
          "load on a shared machine)")
    print("(cc = case-cycle; fs = face-step; film solves/fs counted (older code: 2 x Newton iterations + 1); "
          "sweeps/fs = active-set passes = Thomas sweeps per face-step; node-upd/s = film "
          "nodes x sweeps x faces x steps x case-cycles / run_model wall time)")
    print()
    for r in report["runs"].get("gas", []):
        print(f"gas B={r['B']:<5d} RK4 sub-steps per case-cycle: mean {r['rk4_substeps_per_case_cycle']:.0f},"
              f" largest case {r['rk4_substeps_per_case_cycle_max_case']:.0f} "
              f"({r['distinct_samples']} samples timed)")
    for phys, m in report["memory"].items():
        print(f"memory {phys:16}: peak RSS = {m['MB_intercept']:.1f} MB + "
              f"{m['MB_per_case']:.4f} MB/case x B (slope between B = {m['between_B'][0]} and "
              f"{m['between_B'][1]})")
    ref = report.get("numpy_reference")
    if ref:
        print()
        print(f"film pass of the same discrete problem ({ref['film_nodes']} nodes, "
              f"full incline-slider film; one pass = assemble + tridiagonal solve):")
        print(f"  {'implementation':38} {'s/call':>10} {'node-upd/s':>11} {'vs numpy 1-case':>15}")
        r0 = ref["numpy_thomas_1case"]["node_updates_per_s"]
        for k, v in ref.items():
            if isinstance(v, dict):
                print(f"  {k:38} {v['s_per_call']:10.3e} {v['node_updates_per_s']:11.3e} "
                      f"{v['node_updates_per_s'] / r0:15.2f}")
        best = report.get("best_coupled")
        if best:
            print(f"  {'coupled model (best B), whole model':38} {'':>10} "
                  f"{best['node_updates_per_s']:11.3e} {best['node_updates_per_s'] / r0:15.2f}")
        print("  (solve_reynolds per call also computes the coefficients, warm start, shear and "
              "film ends once; the coupled model amortises them over its sweeps per solve)")
        print(f"  max |p_thomas - p_banded|/max p = {ref['max_rel_diff_thomas_vs_banded']:.1e}, "
              f"max |p_taichi - p_numpy|/max p = {ref['max_rel_diff_taichi_vs_numpy']:.1e}")
    print()
    for phys, c in report["convergence"].items():
        print(f"convergence {phys:8}: nominal {POINT} {c['cycles']} cycles "
              f"(converged {c['converged']}, period {c['period']}, {c['wall_s']:.1f} s)")
    w = report.get("warm_start")
    if w:
        print(f"warm start: nominal {w['nominal_cycles']} cycles once, then {w['samples']} "
              f"samples {w['mean_cycles']:.2f} cycles on average ({min(w['cycles'])}-"
              f"{max(w['cycles'])}; warm-started {w['warm_started']}, converged "
              f"{w['converged']}; {w['wall_s']:.1f} s)")
    for phys, s in report["store"].items():
        runs = ", ".join(f"{r['samples']} cases {r['study_wall_s']:.2f} s ({r['run_model_s']:.2f} s "
                         f"in run_model)" for r in s["runs"])
        print(f"store {phys:8}: run_study of {runs} -> overhead {s['overhead_fixed_s']:.2f} s + "
              f"{s['overhead_per_case_s']:.5f} s/case, "
              f"{s['store_bytes_per_case'] / 1e3:.1f} kB/case")
    print()
    if "batch_gain" in report:
        print(f"batch_gain (coupled)      = {report['batch_gain']:.2f}  "
              f"(per-case time at B=1 / at best B={report['best_B_coupled']})")
        print(f"batch_gain_cpu (coupled)  = {report['batch_gain_cpu']:.2f}  (same, process CPU "
              "time)")
    print(f"batch_gain_gas            = {report['batch_gain_gas']:.2f}  "
          f"(best B={report['best_B_gas']})")
    print(f"projected_10k_s           = {report['projected_10k_s']:.0f} s "
          f"({report['projected_10k_s'] / 3600:.2f} h)")
    print(f"projected_10k_gas_s       = {report['projected_10k_gas_s']:.0f} s")
    print(f"  formula: {report['formula']}")
    print(f"bench run time            = {report['bench_wall_s']:.0f} s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gas-batches", type=int, nargs="+", default=[1, 16, 256, 4096])
    ap.add_argument("--coupled-batches", type=int, nargs="*", default=[1, 16, 256, 1024],
                    help="coupled batch sizes; none (the flag alone): gas flow only, no coupled "
                         "rows, convergence, memory or store figures")
    ap.add_argument("--cycles", type=int, default=2, help="fixed cycles per coupled case (>= 2)")
    ap.add_argument("--gas-cycles", type=int, default=2, help="fixed cycles per gas case (>= 2)")
    ap.add_argument("--pool", type=int, default=256, help="distinct study samples per batch")
    ap.add_argument("--min-cases", type=int, default=16,
                    help="small batches are repeated until this many cases are timed")
    ap.add_argument("--study-samples", type=int, default=8,
                    help="samples of the end-to-end study that measures the store overhead")
    ap.add_argument("--warm-samples", type=int, default=8,
                    help="coupled study samples run warm-started to convergence for the "
                         "projection's cycle count (0: use the nominal's cold cycles)")
    ap.add_argument("--steady-memory", action=argparse.BooleanOptionalAction, default=True,
                    help="also measure a coupled case's memory over 8 cycles (its limit-cycle "
                         "window full; ~1 min)")
    ap.add_argument("--quick", action="store_true",
                    help="gas 1 16 256, coupled 1 4 16, study 4 samples (~2-3 min)")
    ap.add_argument("--dask-samples", type=int, default=0,
                    help="also time a gas-flow study of this many samples on 1 process vs a "
                         "local Dask cluster (scripts/bench_dask.py; the issue's row: 2048)")
    ap.add_argument("--dask-workers", type=int, default=2)
    ap.add_argument("--json", type=Path, help="write every number here")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(RESULT_TAG + json.dumps(worker(json.loads(args.worker))), flush=True)
        return 0
    if args.quick:
        args.gas_batches, args.coupled_batches, args.study_samples = [1, 16, 256], [1, 4, 16], 4
    if min(args.cycles, args.gas_cycles) < 2:
        ap.error("--cycles and --gas-cycles must be >= 2 (numerics.min_cycles >= 2)")
    t_start = time.perf_counter()

    def log(msg):
        print(f"[bench {time.perf_counter() - t_start:6.0f} s] {msg}", file=sys.stderr,
              flush=True)

    report = {"runs": {"gas": [], "coupled": []}, "b1_again": {}, "settings": {
        "gas_batches": args.gas_batches, "coupled_batches": args.coupled_batches,
        "coupled_cycles": args.cycles, "gas_cycles": args.gas_cycles, "pool": args.pool,
        "min_cases": args.min_cases, "operating_point": POINT,
        "gas_study": str(PHYSICS["gas"]["study"].relative_to(ROOT)),
        "coupled_study": str(PHYSICS["coupled"]["study"].relative_to(ROOT)),
        "cpus": len(os.sched_getaffinity(0))}}
    for phys, sizes, cyc in (("gas", args.gas_batches, args.gas_cycles),
                             ("coupled", args.coupled_batches, args.cycles)):
        if not sizes:
            continue
        for B in sorted(sizes):
            log(f"{phys} B={B} x {cyc} cycles ...")
            r = run_worker(phys, B, cyc, args.pool, args.min_cases)
            report["runs"][phys].append(r)
            log(f"  {r['wall_s']:.2f} s wall, {r['case_cycles'] / r['wall_s']:.2f} case-cycles/s")
        again = None
        if 1 in sizes and len(sizes) > 1:
            # B = 1 once more after the big batches: the drift of a shared machine over the
            # physics' measurements; the B = 1 reference pools both runs
            log(f"{phys} B=1 again (drift check) ...")
            again = run_worker(phys, 1, cyc, args.pool, args.min_cases)
            report["b1_again"][phys] = again
        summarize(report["runs"][phys], again)
    report["memory"] = {p: fit_memory(rows) for p, rows in report["runs"].items() if rows}
    physics = ["gas"] + (["coupled"] if args.coupled_batches else [])
    if args.steady_memory and "coupled" in physics:
        # the limit-cycle window (ringsim_ti.periodic) fills one slot per cycle over
        # numerics.max_period cycles; np.zeros pages count only once written, so the
        # 2-cycle batches above show part of it: a converging case holds all of it
        log("coupled memory once the limit-cycle window is full (B = 16, 64 x 8 cycles) ...")
        steady = [run_worker("coupled", B, 8, args.pool, 1) for B in (16, 64)]
        report["memory"]["coupled_8_cycles"] = fit_memory(steady)
    log("convergence cycles of the nominal cases ...")
    report["convergence"] = {p: convergence_cycles(p) for p in physics}
    if args.warm_samples and "coupled" in physics:
        log(f"warm-started cycles of {args.warm_samples} coupled study samples ...")
        report["warm_start"] = warm_cycles(args.warm_samples)
    log("store overhead (end-to-end studies) ...")
    report["store"] = {p: store_overhead(p, args.study_samples, f)
                       for p, f in (("gas", 16), ("coupled", 2)) if p in physics}
    log("NumPy / Taichi reference film pass ...")
    nodes = int(report["runs"]["coupled"][0].get("film_nodes", 101)) \
        if report["runs"]["coupled"] else 101
    report["numpy_reference"] = numpy_reference(nodes)

    def best(rows):
        return max(rows, key=lambda r: r["case_cycles_per_s"]) if rows else None

    proj = {}
    for phys in physics:
        b = best(report["runs"][phys])
        has1 = any(r["B"] == 1 for r in report["runs"][phys])
        report[f"best_{phys}"] = b
        report[f"best_B_{phys}"] = b["B"] if b else None
        gain = gain_cpu = float("nan")
        if b and has1:
            w1, c1 = b1_rate(report["runs"][phys], report["b1_again"].get(phys))
            gain, gain_cpu = b["case_cycles_per_s"] / w1, b["case_cycles_per_cpu_s"] / c1
        suffix = "" if phys == "coupled" else "_gas"
        report["batch_gain" + suffix] = gain
        report["batch_gain_cpu" + suffix] = gain_cpu
        cyc, once = report["convergence"][phys]["cycles"], 0
        warm = report.get("warm_start") if phys == "coupled" else None
        if warm:   # a study's samples start from its nominal case, run once to convergence
            cyc, once = warm["mean_cycles"], warm["nominal_cycles"]
        over = report["store"][phys]["overhead_per_case_s"]
        model_s = (10000 * cyc + once) / b["case_cycles_per_s"] if b else float("nan")
        fixed = report["store"][phys]["overhead_fixed_s"]
        proj[phys] = model_s + 10000 * over + fixed
        report[f"projected_10k_breakdown_{phys}"] = {
            "cycles_to_converge": cyc, "nominal_cycles_once": once,
            "best_case_cycles_per_s": b["case_cycles_per_s"] if b else None,
            "model_s": model_s, "store_overhead_s": 10000 * over + fixed}
        report[f"case_cycles_per_s_{phys}"] = {str(r["B"]): r["case_cycles_per_s"]
                                               for r in report["runs"][phys]}
    report["projected_10k_s"] = proj.get("coupled", float("nan"))
    report["projected_10k_gas_s"] = proj["gas"]
    report["formula"] = ("projected_10k = (10000 x cycles_to_converge + nominal_cycles_once)"
                         " / case_cycles_per_s(best B) + 10000 x store_overhead_per_case_s + "
                         "store_overhead_fixed_s; "
                         "coupled with warm start: cycles_to_converge = mean cycles of the "
                         "warm-started study samples, nominal_cycles_once = the nominal run; "
                         "else the nominal case's cold cycles and 0")
    if args.dask_samples:
        log(f"the same {args.dask_samples}-sample gas-flow study on 1 process vs a "
            f"{args.dask_workers}-worker Dask cluster (scripts/bench_dask.py) ...")
        report["dask"] = dask_row(args.dask_samples, args.dask_workers)
    report["bench_wall_s"] = time.perf_counter() - t_start
    report["units"] = {
        "wall_s": "s per timed run_model call", "cpu_s": "s process CPU (all threads)",
        "case_cycles_per_s": "1/s (wall)", "case_cycles_per_cpu_s": "1/s (CPU)",
        "ms_per_case_cycle": "ms (wall)", "peak_rss_MB": "MiB (ru_maxrss)",
        "MB_per_case": "MiB per case (slope between the two largest B)", "node_updates_per_s": "1/s (wall)",
        "film_solves_per_face_step": "1 (2 x Newton + 1, derived)",
        "sweeps_per_face_step": "1 (active-set passes = Thomas sweeps)",
        "batch_gain": "1 (wall)", "batch_gain_cpu": "1 (CPU)", "projected_10k_s": "s", "projected_10k_gas_s": "s",
        "overhead_per_case_s": "s", "overhead_fixed_s": "s", "store_bytes_per_case": "bytes"}
    print_tables(report)
    if "dask" in report:
        d = report["dask"]
        print(f"\ndask: {d['samples']}-sample gas-flow study, 1 process "
              f"{d['single_process']['wall_s']:.1f} s, {d['workers']}-worker local cluster "
              f"{d['cluster']['wall_s']:.1f} s: ratio {d['ratio_single_over_cluster']:.2f}; "
              f"scheduling overhead {d['cluster']['overhead_per_shard_s'] * 1e3:.0f} ms per "
              f"shard ({d['cluster']['shards']} shards)")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1, default=float) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
