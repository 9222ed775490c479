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
    ring_seat: np.ndarray            # (B, n_gas, n_steps) +1 lower flank, -1 upper flank
    mass_blowby_cycle: np.ndarray    # (B,) kg per cycle and cylinder into the crankcase
    mass_from_chamber_cycle: np.ndarray  # (B,) kg per cycle and cylinder out of the chamber
    p_state_start: np.ndarray        # (B, n_vol) Pa at 0 deg of the last cycle
    p_state_end: np.ndarray          # (B, n_vol) Pa at 720 deg of the last cycle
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
            arch: str = "cpu") -> GasResult:
    """Run the labyrinth model alone for all cases to cycle convergence.

    ``progress``, if given, is called after each cycle with
    (cycle, n_active, n_converged, n_failed).
    """
    return run_cycles(cases, batch=batch, progress=progress, arch=arch, coupled=False)[0]


def run_cycles(cases: list[Case], batch: GasBatch | None = None, progress=None,
               arch: str = "cpu", coupled: bool = True, lube_batch=None, warm=None):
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
    from .kernels.gasflow import (CS_P_CRANKCASE, CT_CHANGE, CT_FAIL_STEP, CT_MASS_IN,
                                  CT_MASS_OUT, CT_SUBSTEPS, N_TOTALS, STATUS_NONFINITE,
                                  STATUS_OK, STATUS_SUBSTEP_LIMIT, run_gas_cycle)

    batch = batch or build_gas_batch(cases)
    B = batch.n_cases
    crank_step = _shared(cases, lambda c: c.numerics.crank_step, "numerics.crank_step")
    n_steps = int(round(720.0 / crank_step))
    n_vol = batch.volumes.shape[1]
    n_gas = batch.ring_gas.shape[1]
    max_substeps = _shared(cases, lambda c: c.numerics.max_substeps, "numerics.max_substeps")
    stability = _shared(cases, lambda c: c.numerics.stability_factor, "numerics.stability_factor")
    tol = np.array([c.numerics.cycle_tolerance for c in cases])
    min_cycles = np.array([c.numerics.min_cycles for c in cases])
    max_cycles = np.array([c.numerics.max_cycles for c in cases])
    # limit cycles of several cycles come from the ring pack's film jumps; the gas flow
    # alone (a smooth ODE) is checked over one cycle, which keeps its batches lean
    max_period = np.array([c.numerics.max_period if coupled else 1 for c in cases])

    p_state = np.repeat(batch.scalars[:, CS_P_CRANKCASE:CS_P_CRANKCASE + 1], n_vol, axis=1)
    p_start = p_state.copy()
    work = np.zeros((B, n_vol, 4))
    p_trace = np.zeros((B, n_vol, n_steps))
    mdot_bb = np.zeros((B, n_steps))
    mdot_back = np.zeros((B, n_steps))
    seat = np.zeros((B, n_gas, n_steps))
    totals = np.zeros((B, N_TOTALS))
    status = np.zeros(B, dtype=np.int32)
    active = np.ones(B, dtype=np.int32)
    cycles = np.zeros(B, dtype=np.int64)
    converged = np.zeros(B, dtype=np.int64)
    reason = np.array(["ok"] * B, dtype=object)
    history = []
    n_lanes, lane_block = lanes(B)
    # the kernel evaporates nothing where the charge temperature is unknown (<= 0)
    t_gas_table = np.where(np.isfinite(batch.t_gas_table), batch.t_gas_table, -1.0)
    lube = None
    if coupled:
        from .kernels import contact, equilibrium, reynolds
        from .kernels import ring_pack as rp
        from .lubrication import build_lube_batch

        lube = lube_batch if lube_batch is not None else build_lube_batch(cases)
        if lube.par.shape[1] < reynolds.N_PAR_TABLE:
            # once per run, with Taichi up: each face's Patir-Cheng factors tabulated in
            # H = h/sigma (kernels/flow_tables.py), interpolated at every film node
            lube.par = reynolds.with_flow_tables(lube.par)
        F = lube.face_geom.shape[1]
        n = lube.n_nodes
        tab = contact.f52_table()
        fwk = np.zeros((B * F, reynolds.N_WK, n))
        fout = np.zeros((B * F, reynolds.N_OUT))
        fres = np.zeros((B * F, equilibrium.N_RES))
        face_trace = np.zeros((B, F, rp.N_TRACE, n_steps))
        oil_trace = np.zeros((B, rp.N_OIL_TRACE, n_steps))
        lube_totals = np.zeros((B, rp.N_LUBE_TOTALS))
        interface, diffusion = evaporation_switches(cases)
        from . import warm_start

        warm_started = warm_start.apply(warm, lube, batch, p_state)
    else:
        warm_started = np.zeros(B, dtype=np.int32)
    # limit cycles of k > 1 cycles (ringsim_ti.periodic): what is averaged over the period
    averaged = [(mdot_bb, None), (mdot_back, None), (totals, [CT_MASS_IN, CT_MASS_OUT])]
    h_log = None
    minima = []
    if coupled:
        # the held columns too: over a period of k cycles mean(end - start) is the
        # period's change / k, so the averaged balance closes like each cycle's
        oil_totals = [rp.LT_OIL_SUPPLIED, rp.LT_OIL_DRAINED, rp.LT_OIL_THROWN,
                      rp.LT_OIL_TOP_LAND, rp.LT_OIL_EVAPORATED, rp.LT_OIL_BLOWBACK,
                      rp.LT_OIL_HELD_START, rp.LT_OIL_HELD_END, rp.LT_OIL_THROUGH]
        # the lowest film of a limit cycle's k cycles, step by step (the mean hides it)
        h_lowest = np.zeros((B, F, n_steps))
        minima = [(len(averaged), rp.TR_HMIN, h_lowest)]
        averaged += [(face_trace, None), (oil_trace, None), (lube_totals, oil_totals)]

        def h_log():
            return lube.face_state[:, :, rp.FS_HMEAN_PREV]
        oil = OilWindow(int(max_period.max()), B)
        oil_tol = np.array([c.numerics.oil_tolerance for c in cases])
        from .acceleration import OilAitken

        aitken = OilAitken(np.array([c.numerics.oil_acceleration == "aitken" for c in cases]),
                           lube)
    window = CycleWindow(int(max_period.max()), p_trace, h_log, averaged)
    period = np.zeros(B, dtype=np.int64)
    for cycle in range(1, int(max_cycles.max()) + 1):
        run_now = active == 1
        p_start[run_now] = p_state[run_now]
        if coupled:
            rp.run_ring_pack_cycle(active, n_steps, int(max_substeps), float(stability),
                                   batch.ring_gas, batch.volumes, batch.scalars,
                                   batch.p_cyl_table, t_gas_table, p_state, work, p_trace,
                                   mdot_bb, mdot_back, seat, totals, status, lube.face_geom,
                                   lube.face_state, lube.lube, lube.liner_film, lube.liner_eta,
                                   lube.liner_temp, lube.par, lube.prof, tab, lube.film, fwk,
                                   fout, fres, face_trace, oil_trace, lube_totals, n_lanes,
                                   lane_block, interface, diffusion)
            change = np.maximum(totals[:, CT_CHANGE], lube_totals[:, rp.LT_CHANGE])
        else:
            run_gas_cycle(active, n_steps, int(max_substeps), float(stability), batch.ring_gas,
                          batch.volumes, batch.scalars, batch.p_cyl_table, p_state, work, p_trace,
                          mdot_bb, mdot_back, seat, totals, status, n_lanes, lane_block)
            change = totals[:, CT_CHANGE]
        cycles[run_now] += 1
        history.append(np.where(run_now, change, np.nan))
        failed = run_now & (status != STATUS_OK)
        window.push(run_now & ~failed, cycles, change, tol, every_k=coupled)
        accept = None
        if coupled:
            oil.push(run_now, cycles, lube_totals)

            def accept(k):
                return oil.settled(np.full(B, k), cycles, oil_tol)
        k_found = window.period(tol, cycles, min_cycles, max_period, accept)
        done = run_now & ~failed & (k_found > 0)
        exhausted = run_now & ~failed & ~done & (cycles >= max_cycles)
        converged[done] = 1
        period[done] = k_found[done]
        window.average(done, period, cycles, minima)
        for code, text in ((STATUS_NONFINITE, "diverged: non-finite or non-positive interring "
                            "pressure at crank angle {:.1f} deg"),
                           (STATUS_SUBSTEP_LIMIT, "RK4 sub-step limit numerics.max_substeps "
                            "reached at crank angle {:.1f} deg (gas flow too stiff)")):
            sel = failed & (status == code)
            if sel.any():
                reason[sel] = [text.format(totals[i, CT_FAIL_STEP] * crank_step)
                               for i in np.flatnonzero(sel)]
        if coupled:
            for code, text in FACE_FAILURES.items():
                sel = failed & (status == getattr(rp, code))
                if sel.any():
                    reason[sel] = [
                        f"{text} for ring face "
                        f"{lube.face_names[int(lube_totals[i, rp.LT_FAIL_FACE])]} at crank "
                        f"angle {lube_totals[i, rp.LT_FAIL_STEP] * crank_step:.1f} deg"
                        for i in np.flatnonzero(sel)]
        if exhausted.any():
            reason[exhausted] = [f"not periodic after {cycles[i]} cycles (change "
                                 f"{change[i]:.2e} > cycle_tolerance {tol[i]:.1e}"
                                 + (f", oil held changing by {oil.drift(i, cycles[i]):.1%} of "
                                    f"the oil consumed > oil_tolerance {oil_tol[i]:.1e}"
                                    if coupled else "")
                                 + (f"; no limit cycle of up to {max_period[i]} cycles)"
                                    if max_period[i] > 1 else ")")
                                 for i in np.flatnonzero(exhausted)]
        active[done | failed | exhausted] = 0
        if coupled:
            aitken.push(active == 1, lube_totals)
        if progress is not None:
            progress(cycle, int(active.sum()), int(converged.sum()),
                     int(((status != STATUS_OK) | exhausted).sum()))
        if not active.any():
            break
    speed = np.array([c.operating.speed for c in cases])
    cylinders = np.array([c.engine.cylinders for c in cases])
    crank = np.arange(n_steps) * crank_step
    p_cyl = _table_at(batch.p_cyl_table, crank)
    gas = GasResult(
        crank_angle=crank, volume_names=batch.volume_names, gas_ring_names=batch.gas_ring_names,
        p_cyl=p_cyl, p_interring=p_trace, mdot_blowby=mdot_bb, mdot_blowback=mdot_back,
        ring_seat=seat, mass_blowby_cycle=totals[:, CT_MASS_OUT].copy(),
        mass_from_chamber_cycle=totals[:, CT_MASS_IN].copy(), p_state_start=p_start,
        p_state_end=p_state, blowby=blowby_l_per_min(totals[:, CT_MASS_OUT], speed, cylinders),
        cycles=cycles, converged=converged, cycle_change=totals[:, CT_CHANGE].copy(),
        substeps=totals[:, CT_SUBSTEPS].copy(), status=list(reason),
        t_gas=_table_at(batch.t_gas_table, crank), change_history=np.array(history),
        period=period, warm_started=warm_started)
    lube_result = None
    if coupled:
        from .friction import lube_result_from_traces

        one = period <= 1
        h_lowest[one] = face_trace[one][:, :, rp.TR_HMIN]
        lube_result = lube_result_from_traces(cases, lube, face_trace, oil_trace, lube_totals,
                                              crank, h_lowest, period)
    return gas, lube_result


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

    def drift(self, i, cycles_i):
        """|change of the oil held| / oil consumed of case i over its last cycle."""
        cyc = np.zeros(self._held.shape[1], dtype=np.int64)
        cyc[i] = cycles_i
        change, used = self._over(np.ones_like(cyc), cyc)
        return abs(change[i]) / used[i] if used[i] > 0 else float("inf")


def evaporation_switches(cases: list[Case]) -> tuple[int, int]:
    """The evaporation model's compile-time switches (interface, diffusion) of the batch."""
    from .batch import shared_value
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


def _table_at(table: np.ndarray, phi_deg: np.ndarray) -> np.ndarray:
    """Same linear interpolation as the kernel's cylinder_pressure, for all cases."""
    n = table.shape[1]
    x = np.mod(phi_deg, 720.0) * n / 720.0
    i = np.floor(x).astype(int)
    f = x - i
    return (1 - f) * table[:, i % n] + f * table[:, (i + 1) % n]

