"""Cycle driver: runs a batch of cases in lock-step until each cycle repeats.

Each call of the cycle kernel advances every still-active case over one
720-deg cycle. After each cycle the Python layer (vectorised over cases, no
per-case loop) freezes the cases whose interring pressures repeat to their
tolerance, and the cases that failed; the others go on. A failing case never
changes another case's numbers: every case's arithmetic is its own.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from .batch import GasBatch, build_gas_batch, shared_value
from .case import Case
from .constants import METER_MOLAR_MASS, METER_PRESSURE, METER_TEMPERATURE, R_UNIVERSAL
from .periodic import CycleWindow
from .runtime import init_taichi


@dataclass
class GasResult:
    """Converged-cycle results of the labyrinth model for B cases (SI)."""

    crank_angle: np.ndarray          # (n_steps,) deg
    volume_names: list[str]
    gas_ring_names: list[str]
    p_cyl: np.ndarray                # (B, n_steps) Pa
    p_interring: np.ndarray          # (B, n_vol, n_steps) Pa
    mdot_blowby: np.ndarray          # (B, n_steps) kg/s, + into the crankcase
    mdot_blowback: np.ndarray        # (B, n_steps) kg/s, + into the chamber
    ring_lift: np.ndarray            # (B, n_gas, n_steps) m above the groove's lower flank
    flank_gap_upper: np.ndarray      # (B, n_gas, n_steps) m, as the upper flank flow sees it
    flank_gap_lower: np.ndarray      # (B, n_gas, n_steps) m, as the lower flank flow sees it
    side_clearance: np.ndarray       # (B, n_gas) m
    leak_end_gap: np.ndarray         # (B, n_gas) kg per cycle through the ring gap (+ down)
    leak_flank: np.ndarray           # (B, n_gas) kg per cycle past the lower flank (+ down)
    mass_blowby_cycle: np.ndarray    # (B,) kg per cycle and cylinder into the crankcase
    mass_from_chamber_cycle: np.ndarray  # (B,) kg per cycle and cylinder out of the chamber
    p_state_start: np.ndarray        # (B, n_vol) Pa at 0 deg of the last cycle
    p_state_end: np.ndarray          # (B, n_vol) Pa at 720 deg of the last cycle
    state_end: np.ndarray            # (B, n_state) the whole state at 720 deg (gas_layout)
    blowby: np.ndarray               # (B,) l/min at meter conditions, engine total
    cycles: np.ndarray               # (B,) int
    converged: np.ndarray            # (B,) int 0/1
    cycle_change: np.ndarray         # (B,) last cycle's relative pressure change
    substeps: np.ndarray             # (B,) RK4 sub-steps in the last cycle
    status: list[str] = field(default_factory=list)
    t_gas: np.ndarray | None = None  # (B, n_steps) K charge temperature from the trace (NaN: none)
    change_history: np.ndarray | None = None   # (cycles, B) relative change per cycle
    period: np.ndarray | None = None # (B,) cycles of the limit cycle (0: not periodic);
    #                                  traces and totals are its mean (ringsim_ti.periodic)
    warm_started: np.ndarray | None = None  # (B,) 1: started from a warm state
    #                                  (ringsim_ti.warm_start), 0: cold


def blowby_l_per_min(mass_per_cycle, speed_rpm, cylinders):
    """Engine blow-by [l/min] at the meter's conditions (thesis eq. 112-119).

    mass_per_cycle [kg] of one cylinder over one four-stroke cycle."""
    cycles_per_s = np.asarray(speed_rpm) / 120.0
    mdot = np.asarray(mass_per_cycle) * cycles_per_s * np.asarray(cylinders)
    volume_flow = mdot * R_UNIVERSAL * METER_TEMPERATURE / (METER_MOLAR_MASS * METER_PRESSURE)
    return volume_flow * 60.0e3


def _shared(cases: list[Case], getter, name: str):
    return shared_value(cases, getter, name, "they share the crank-angle grid")


FACE_FAILURES = {   # ring_pack status code: what the case's status says
    "STATUS_NEWTON": "radial equilibrium not converged (numerics.newton_max_iterations)",
    "STATUS_FILM": "film solve did not settle (its active-set pass limit, 2 x "
                   "numerics.profile_nodes + 20)",
    "STATUS_FILM_NONFINITE": "non-finite or non-positive film, load or oil flux",
}


def run_gas(cases: list[Case], batch: GasBatch | None = None, progress=None,
            arch: str = "cpu", start: np.ndarray | None = None) -> GasResult:
    """Run the labyrinth model alone for all cases to cycle convergence.

    ``progress``, if given, is called after each cycle with
    (cycle, n_active, n_converged, n_failed). ``start``: the (B, n_state) state at
    0 deg to begin from (another run's GasResult.state_end; default: the cold start).
    """
    return run_cycles(cases, batch=batch, progress=progress, arch=arch, coupled=False,
                      start=start)[0]


def run_cycles(cases: list[Case], batch: GasBatch | None = None, progress=None,
               arch: str = "cpu", coupled: bool = True, lube_batch=None, warm=None,
               start: np.ndarray | None = None):
    """Run cycles until each case is periodic; returns (GasResult, LubeResult or None).

    coupled=False: gas flow alone; True: the whole ring pack (gas flow,
    radial equilibrium of every ring face, oil transport, friction), with
    convergence of the interring pressures, the minimum films (thesis eq. 106)
    and the oil balance (OilWindow). lube_batch: the ring pack's start state
    (ringsim_ti.lubrication.build_lube_batch of the same cases, possibly
    changed; advanced in place), default built from the cases. warm: per case a
    ringsim_ti.warm_start.WarmState to start from (None: cold; used only where its grid
    is the case's own; GasResult.warm_started says where).
    """
    init_taichi(arch)
    batch = batch or build_gas_batch(cases)
    crank_step = _shared(cases, lambda c: c.numerics.crank_step, "numerics.crank_step")
    n_steps = int(round(720.0 / crank_step))
    g = _gas_arrays(cases, batch, n_steps)
    if start is not None:
        g.p_state[:] = start
    lu = _lube_arrays(cases, batch, lube_batch, warm, g, n_steps) if coupled else None
    conv = _Convergence(cases, g, lu)
    for cycle in range(1, int(conv.max_cycles.max()) + 1):
        run_now = conv.active == 1
        g.p_start[run_now] = g.p_state[run_now]
        change = _run_one_cycle(g, lu, batch, conv.active, n_steps)
        conv.cycles[run_now] += 1
        done, failed, exhausted = conv.after_cycle(run_now, change)
        _name_failures(conv.reason, failed, g, lu, crank_step)
        conv.name_exhausted(exhausted, change)
        conv.active[done | failed | exhausted] = 0
        if lu is not None:
            lu.aitken.push(conv.active == 1, lu.lube_totals)
        if progress is not None:
            progress(cycle, int(conv.active.sum()), int(conv.converged.sum()),
                     int(((g.status != g.kernel.STATUS_OK) | exhausted).sum()))
        if not conv.active.any():
            break
    return _results(cases, batch, g, lu, conv, n_steps, crank_step)


def _gas_arrays(cases: list[Case], batch: GasBatch, n_steps: int):
    """The gas flow's state, traces and totals of a batch (start: crankcase pressure)."""
    from .kernels import contact, gasflow

    B, n_vol, n_gas = batch.n_cases, batch.volumes.shape[1], batch.ring_gas.shape[1]
    state = start_state(batch)
    n_lanes, lane_block = lanes(B)
    return SimpleNamespace(
        kernel=gasflow, p_state=state, p_start=state.copy(), n_vol=n_vol,
        ring_gas=batch.ring_gas.copy(), tab=contact.f52_table(),
        work=np.zeros((B, state.shape[1], gasflow.N_WORK_COLUMNS)),
        p_trace=np.zeros((B, n_vol, n_steps)),
        mdot_bb=np.zeros((B, n_steps)), mdot_back=np.zeros((B, n_steps)),
        seat=np.zeros((B, n_gas, n_steps)), totals=np.zeros((B, gasflow.n_totals(n_gas))),
        status=np.zeros(B, dtype=np.int32), n_lanes=n_lanes, lane_block=lane_block,
        max_substeps=int(_shared(cases, lambda c: c.numerics.max_substeps,
                                 "numerics.max_substeps")),
        stability=float(_shared(cases, lambda c: c.numerics.stability_factor,
                                "numerics.stability_factor")),
        # the kernel evaporates nothing where the charge temperature is unknown (<= 0)
        t_gas_table=np.where(np.isfinite(batch.t_gas_table), batch.t_gas_table, -1.0),
        warm_started=np.zeros(B, dtype=np.int32))


def start_state(batch: GasBatch) -> np.ndarray:
    """(B, n_state) cold start: every volume at crankcase pressure, every ring at rest in
    the middle of its groove (kernels/gas_layout.py: the state rows)."""
    from .kernels import gas_layout as gl

    B, n_vol, n_gas = batch.n_cases, batch.volumes.shape[1], batch.ring_gas.shape[1]
    state = np.zeros((B, gl.n_state(n_vol, n_gas)))
    state[:, :n_vol] = batch.scalars[:, gl.CS_P_CRANKCASE, None]
    rows = n_vol + gl.N_RING_STATE * np.arange(n_gas) + gl.ST_LIFT
    state[:, rows] = 0.5 * np.maximum(batch.ring_gas[:, :, gl.RG_SIDE_CLEARANCE], 0.0)
    return state


def _lube_arrays(cases: list[Case], batch: GasBatch, lube_batch, warm, g, n_steps: int):
    """The ring pack's state (warm-started where a state fits), work rows and traces."""
    from . import warm_start
    from .acceleration import OilAitken
    from .kernels import equilibrium, reynolds
    from .kernels import gas_layout as gf
    from .kernels import ring_pack as rp
    from .lubrication import build_lube_batch

    B = batch.n_cases
    lube = lube_batch if lube_batch is not None else build_lube_batch(cases)
    if lube.par.shape[1] < reynolds.N_PAR_TABLE:
        # once per run, with Taichi up: each face's Patir-Cheng factors tabulated in
        # H = h/sigma (kernels/flow_tables.py), interpolated at every film node
        lube.par = reynolds.with_flow_tables(lube.par)
    F, n = lube.face_geom.shape[1], lube.n_nodes
    interface, diffusion = evaporation_switches(cases)
    g.warm_started = warm_start.apply(warm, lube, batch, g.p_state)
    # the films' friction drives the rings' axial motion, not the gas flow's stated model
    g.ring_gas[:, :, gf.RG_FRICTION_COEFF] = 0.0
    return SimpleNamespace(
        kernel=rp, lube=lube, tab=g.tab,
        fwk=np.zeros((B * F, reynolds.N_WK, n)), fout=np.zeros((B * F, reynolds.N_OUT)),
        fres=np.zeros((B * F, equilibrium.N_RES)),
        face_trace=np.zeros((B, F, rp.N_TRACE, n_steps)),
        oil_trace=np.zeros((B, rp.N_OIL_TRACE, n_steps)),
        lube_totals=np.zeros((B, rp.N_LUBE_TOTALS)), interface=interface,
        diffusion=diffusion, h_lowest=np.zeros((B, F, n_steps)),
        aitken=OilAitken(np.array([c.numerics.oil_acceleration == "aitken" for c in cases]),
                         lube))


def _run_one_cycle(g, lu, batch: GasBatch, active: np.ndarray, n_steps: int) -> np.ndarray:
    """One 720-deg cycle of every active case; returns each case's relative change."""
    if lu is None:
        g.kernel.run_gas_cycle(active, n_steps, g.max_substeps, g.stability, g.ring_gas,
                               batch.volumes, batch.scalars, batch.p_cyl_table, g.p_state,
                               g.work, g.p_trace, g.mdot_bb, g.mdot_back, g.seat, g.totals,
                               g.status, g.n_lanes, g.lane_block, g.tab)
        return g.totals[:, g.kernel.CT_CHANGE]
    L, rp = lu.lube, lu.kernel
    rp.run_ring_pack_cycle(active, n_steps, g.max_substeps, g.stability, g.ring_gas,
                           batch.volumes, batch.scalars, batch.p_cyl_table, g.t_gas_table,
                           g.p_state, g.work, g.p_trace, g.mdot_bb, g.mdot_back, g.seat,
                           g.totals, g.status, L.face_geom, L.face_state, L.lube,
                           L.liner_film, L.liner_eta, L.liner_temp, L.par, L.prof, lu.tab,
                           L.film, lu.fwk, lu.fout, lu.fres, lu.face_trace, lu.oil_trace,
                           lu.lube_totals, g.n_lanes, g.lane_block, lu.interface,
                           lu.diffusion)
    return np.maximum(g.totals[:, g.kernel.CT_CHANGE], lu.lube_totals[:, rp.LT_CHANGE])


class _Convergence:
    """Which cases are still running, converged (with their period) or given up, and
    why: the periodicity window of the pressures (and films), the oil balance window."""

    def __init__(self, cases: list[Case], g, lu):
        B = len(cases)
        self.g, self.lu = g, lu
        self.tol = np.array([c.numerics.cycle_tolerance for c in cases])
        self.min_cycles = np.array([c.numerics.min_cycles for c in cases])
        self.max_cycles = np.array([c.numerics.max_cycles for c in cases])
        # limit cycles of several cycles come from the ring pack's film jumps and from
        # the rings' flutter in their grooves (the gas flow alone has it too)
        self.max_period = np.array([c.numerics.max_period for c in cases])
        self.active = np.ones(B, dtype=np.int32)
        self.cycles = np.zeros(B, dtype=np.int64)
        self.converged = np.zeros(B, dtype=np.int64)
        self.period = np.zeros(B, dtype=np.int64)
        self.reason = np.array(["ok"] * B, dtype=object)
        self.history = []
        self.minima = []
        self.window = CycleWindow(int(self.max_period.max()), g.p_trace, self._h_log(),
                                  self._averaged())
        if lu is not None:
            self.oil = OilWindow(int(self.max_period.max()), B)
            self.oil_tol = np.array([c.numerics.oil_tolerance for c in cases])

    def _h_log(self):
        if self.lu is None:
            return None
        lube, rp = self.lu.lube, self.lu.kernel
        return lambda: lube.face_state[:, :, rp.FS_HMEAN_PREV]

    def _averaged(self) -> list:
        """What a limit cycle of k > 1 cycles reports as its mean (ringsim_ti.periodic)."""
        g, lu, gk = self.g, self.lu, self.g.kernel
        averaged = [(g.mdot_bb, None), (g.mdot_back, None),
                    (g.totals, [gk.CT_MASS_IN, gk.CT_MASS_OUT]
                     + list(range(gk.CT_RING_LEAK, g.totals.shape[1])))]
        if lu is None:
            return averaged
        rp = lu.kernel
        # the held columns too: over a period of k cycles mean(end - start) is the
        # period's change / k, so the averaged balance closes like each cycle's
        oil_totals = [rp.LT_OIL_SUPPLIED, rp.LT_OIL_DRAINED, rp.LT_OIL_THROWN,
                      rp.LT_OIL_TOP_LAND, rp.LT_OIL_EVAPORATED, rp.LT_OIL_BLOWBACK,
                      rp.LT_OIL_HELD_START, rp.LT_OIL_HELD_END, rp.LT_OIL_THROUGH]
        # the lowest film of a limit cycle's k cycles, step by step (the mean hides it)
        self.minima = [(len(averaged), rp.TR_HMIN, lu.h_lowest)]
        return averaged + [(lu.face_trace, None), (lu.oil_trace, None),
                           (lu.lube_totals, oil_totals)]

    def after_cycle(self, run_now: np.ndarray, change: np.ndarray):
        """Push the cycle into the windows; returns (done, failed, exhausted) masks."""
        g, lu = self.g, self.lu
        self.history.append(np.where(run_now, change, np.nan))
        failed = run_now & (g.status != g.kernel.STATUS_OK)
        self.window.push(run_now & ~failed, self.cycles, change, self.tol,
                         every_k=lu is not None)
        accept = None
        if lu is not None:
            self.oil.push(run_now, self.cycles, lu.lube_totals)
            accept = lambda k: self.oil.settled(k, self.cycles, self.oil_tol)  # noqa: E731
        k_found = self.window.period(self.tol, self.cycles, self.min_cycles, self.max_period,
                                     accept)
        done = run_now & ~failed & (k_found > 0)
        exhausted = run_now & ~failed & ~done & (self.cycles >= self.max_cycles)
        self.converged[done] = 1
        self.period[done] = k_found[done]
        self.window.average(done, self.period, self.cycles, self.minima)
        return done, failed, exhausted

    def name_exhausted(self, exhausted: np.ndarray, change: np.ndarray) -> None:
        """The status of the cases that ran out of cycles: what did not settle."""
        coupled = self.lu is not None
        drift = self.oil.drift(self.cycles) if coupled and exhausted.any() else None
        self.reason[exhausted] = [
            f"not periodic after {self.cycles[i]} cycles (change {change[i]:.2e} > "
            f"cycle_tolerance {self.tol[i]:.1e}"
            + (f", oil held changing by {drift[i]:.1%} of the oil "
               f"consumed > oil_tolerance {self.oil_tol[i]:.1e}" if coupled else "")
            + (f"; no limit cycle of up to {self.max_period[i]} cycles)"
               if self.max_period[i] > 1 else ")")
            for i in np.flatnonzero(exhausted)]


def _name_failures(reason: np.ndarray, failed: np.ndarray, g, lu, crank_step: float) -> None:
    """The status of the cases that failed this cycle: what failed, where, at which angle."""
    gk = g.kernel
    for code, text in ((gk.STATUS_NONFINITE, "diverged: non-finite or non-positive "
                        "interring pressure at crank angle {:.1f} deg"),
                       (gk.STATUS_SUBSTEP_LIMIT, "RK4 sub-step limit numerics.max_substeps "
                        "reached at crank angle {:.1f} deg (gas flow too stiff)")):
        sel = failed & (g.status == code)
        reason[sel] = [text.format(g.totals[i, gk.CT_FAIL_STEP] * crank_step)
                       for i in np.flatnonzero(sel)]
    if lu is None:
        return
    rp, t = lu.kernel, lu.lube_totals
    for code, text in FACE_FAILURES.items():
        sel = failed & (g.status == getattr(rp, code))
        reason[sel] = [f"{text} for ring face {lu.lube.face_names[int(t[i, rp.LT_FAIL_FACE])]} "
                       f"at crank angle {t[i, rp.LT_FAIL_STEP] * crank_step:.1f} deg"
                       for i in np.flatnonzero(sel)]


def _results(cases: list[Case], batch: GasBatch, g, lu, conv, n_steps: int,
             crank_step: float):
    """(GasResult, LubeResult or None) of the last cycle (or limit cycle) of every case."""
    gk = g.kernel
    speed = np.array([c.operating.speed for c in cases])
    cylinders = np.array([c.engine.cylinders for c in cases])
    crank = np.arange(n_steps) * crank_step
    gas = GasResult(
        crank_angle=crank, volume_names=batch.volume_names, gas_ring_names=batch.gas_ring_names,
        p_cyl=_table_at(batch.p_cyl_table, crank), p_interring=g.p_trace,
        mdot_blowby=g.mdot_bb, mdot_blowback=g.mdot_back, ring_lift=g.seat,
        **flank_gaps(g.seat, g.ring_gas), side_clearance=g.ring_gas[:, :, gk.RG_SIDE_CLEARANCE],
        leak_end_gap=g.totals[:, gk.CT_RING_LEAK::2].copy(),
        leak_flank=g.totals[:, gk.CT_RING_LEAK + 1::2].copy(),
        mass_blowby_cycle=g.totals[:, gk.CT_MASS_OUT].copy(),
        mass_from_chamber_cycle=g.totals[:, gk.CT_MASS_IN].copy(),
        p_state_start=g.p_start[:, :g.n_vol], p_state_end=g.p_state[:, :g.n_vol],
        state_end=g.p_state,
        blowby=blowby_l_per_min(g.totals[:, gk.CT_MASS_OUT], speed, cylinders),
        cycles=conv.cycles, converged=conv.converged,
        cycle_change=g.totals[:, gk.CT_CHANGE].copy(),
        substeps=g.totals[:, gk.CT_SUBSTEPS].copy(), status=list(conv.reason),
        t_gas=_table_at(batch.t_gas_table, crank), change_history=np.array(conv.history),
        period=conv.period, warm_started=g.warm_started)
    if lu is None:
        return gas, None
    from .friction import lube_result_from_traces

    one = conv.period <= 1
    lu.h_lowest[one] = lu.face_trace[one][:, :, lu.kernel.TR_HMIN]
    return gas, lube_result_from_traces(cases, lu.lube, lu.face_trace, lu.oil_trace,
                                        lu.lube_totals, crank, lu.h_lowest, conv.period)


class OilWindow:
    """The oil held and consumed of the last cycles of every case, for the oil balance's
    part of cycle convergence: a coupled case is settled when the oil it holds (liner,
    pools, films) changes over its period by at most ``oil_tolerance`` times the oil it
    consumed in it. A slow drift of the oil between the rings changes the films little
    from cycle to cycle (eq. 106 passes early) but goes on for tens of cycles and ends
    as oil consumption; its rate bounds the LOC error left by the cycles not run."""

    def __init__(self, k_max: int, n_cases: int):
        from .kernels import ring_pack as rp

        self._rp = rp
        self._depth = k_max + 1
        self._held = np.zeros((self._depth, n_cases))   # oil held at the cycle end [m^2]
        self._used = np.zeros((self._depth, n_cases))   # cumulative oil consumed [m^2]
        self._start = np.zeros(n_cases)                 # oil held at the first cycle's start

    def push(self, run_now, cycles, lube_totals):
        rp = self._rp
        slot = (cycles - 1) % self._depth
        prev = (cycles - 2) % self._depth
        used = lube_totals[:, [rp.LT_OIL_THROWN, rp.LT_OIL_TOP_LAND, rp.LT_OIL_EVAPORATED,
                               rp.LT_OIL_BLOWBACK]].sum(axis=1)
        first = cycles == 1
        cols = np.flatnonzero(run_now)
        self._start[cols[first[cols]]] = lube_totals[cols[first[cols]], rp.LT_OIL_HELD_START]
        base = np.where(first, 0.0, self._used[prev, np.arange(len(cycles))])
        self._held[slot[cols], cols] = lube_totals[cols, rp.LT_OIL_HELD_END]
        self._used[slot[cols], cols] = base[cols] + used[cols]

    def _over(self, k, cycles):
        """(change of the oil held, oil consumed) over the last k cycles of each case."""
        idx = np.arange(len(cycles))
        now = (cycles - 1) % self._depth
        back = (cycles - 1 - k) % self._depth
        held_back = np.where(cycles > k, self._held[back, idx], self._start)
        used_back = np.where(cycles > k, self._used[back, idx], 0.0)
        return self._held[now, idx] - held_back, self._used[now, idx] - used_back

    def settled(self, k, cycles, oil_tol):
        """Cases whose oil held changed by at most oil_tol x the oil consumed over their
        period k (k = 0: not periodic, False)."""
        kk = np.maximum(k, 1)
        change, used = self._over(kk, cycles)
        return (k > 0) & (np.abs(change) <= oil_tol * used)

    def drift(self, cycles):
        """|change of the oil held| / oil consumed of every case over its last cycle."""
        change, used = self._over(np.ones_like(cycles), cycles)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(used > 0, np.abs(change) / used, np.inf)


def evaporation_switches(cases: list[Case]) -> tuple[int, int]:
    """The evaporation model's compile-time switches (interface, diffusion) of the batch."""
    from .kernels import consumption as cs

    interface = {"oil_surface": cs.INTERFACE_SURFACE, "thesis_mean": cs.INTERFACE_THESIS}
    diffusion = {"kinetic": cs.DIFFUSION_KINETIC, "stokes_einstein": cs.DIFFUSION_STOKES_EINSTEIN}
    return (interface[shared_value(cases, lambda c: c.consumption.vapour_interface,
                                   "consumption.vapour_interface", "compiled in")],
            diffusion[shared_value(cases, lambda c: c.consumption.diffusion,
                                   "consumption.diffusion", "compiled in")])


def lanes(n_cases: int) -> tuple[int, int]:
    """(n_lanes, lane_block) of the batch kernels' case loop (see gasflow.run_gas_cycle)."""
    from .runtime import current_arch

    if current_arch() == "cpu":
        threads = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        return max(1, min(int(threads or 1), n_cases)), 512
    return max(1, n_cases), 1


def flank_gaps(lift: np.ndarray, ring_gas: np.ndarray) -> dict:
    """The flank gaps [m] the flows see at ring lift (B, n_gas, n_steps): the gap the
    ring leaves plus the flanks' finish, as kernels/ring_axial.flank_flow_gaps."""
    from .kernels import gas_layout as gl

    s = ring_gas[:, :, gl.RG_SIDE_CLEARANCE, None]
    finish = ring_gas[:, :, gl.RG_RESIDUAL, None]
    held = s <= 0.0
    return {"flank_gap_upper": finish + np.where(held, 0.0, np.maximum(s - lift, 0.0)),
            "flank_gap_lower": finish + np.where(held, 0.0, np.maximum(lift, 0.0))}


def _table_at(table: np.ndarray, phi_deg: np.ndarray) -> np.ndarray:
    """Same linear interpolation as the kernel's cylinder_pressure, for all cases."""
    n = table.shape[1]
    x = np.mod(phi_deg, 720.0) * n / 720.0
    i = np.floor(x).astype(int)
    f = x - i
    return (1 - f) * table[:, i % n] + f * table[:, (i + 1) % n]

