"""A study's warm start: its nominal cases' converged states, their provenance in the store.

With ``[design] warm_start = true`` (the default) and the coupled ring pack, the
study's base case at each operating point (no ``--set``: the nominal case) is
run alone to convergence before the first chunk, and every sample starts from
that point's end state (:mod:`ringsim_ti.warm_start`; a sample whose liner grid
or face layout is not the nominal's starts cold, per case ``warm_started``).
The nominal run is a batch of its own, so every chunk gets the same start, and
``--resume`` recomputes it and refuses to continue when its SHA-256 is not the
one the store recorded (``warm_start`` root attribute), the store's chunks
would otherwise mix two starts.
"""
from __future__ import annotations

import json
from pathlib import Path

from .errors import InputError

SOURCE = ("the study's base case (no --set) at the same operating point, run alone to "
          "convergence; its end state (liner film, face pools, gaps and films, interring "
          "pressures) is each sample's start where the sample's liner grid and face layout "
          "equal the nominal's (else the sample starts cold: warm_started = 0); the "
          "convergence tests are unchanged and use the sample's own cycles only")


class StudyWarmStart:
    """The warm states of a study by operating point (empty when off) and their record."""

    def __init__(self, enabled: bool, reason: str, states: dict | None = None,
                 nominal=None, result=None):
        self.enabled = enabled
        self.reason = reason
        self.states = states or {}
        self.nominal = nominal or {}
        self.result = result          # the nominal run's ModelResult (None: not run)

    def for_cases(self, cases) -> list | None:
        """The start state of each case (None: cold), None when warm start is off."""
        if not self.enabled:
            return None
        return [self.states.get(c.name) for c in cases]

    def record(self) -> dict:
        from .warm_start import states_sha256

        out = {"enabled": self.enabled, "reason": self.reason}
        if self.enabled:
            names = sorted(self.states)
            out.update(source=SOURCE, nominal=self.nominal,
                       sha256=states_sha256([self.states[n] for n in names]))
        return out

    def attrs(self) -> dict[str, str]:
        return {"warm_start": json.dumps(self.record(), sort_keys=True)}

    def check_stored(self, stored_attrs, store_path: Path) -> None:
        """InputError unless the store was started from this same warm start."""
        stored = stored_attrs.get("warm_start")
        now = self.attrs()["warm_start"]
        if stored != now:
            then = "none recorded" if stored is None else _sha(stored)
            raise InputError(str(store_path), "--resume", "warm_start",
                             f"the nominal start differs from the store's ({then} then, "
                             f"{_sha(now)} now)", "the inputs and settings of the "
                             "interrupted run; --force starts the study again in this file")


def _sha(text: str) -> str:
    rec = json.loads(text)
    if not rec.get("enabled"):
        return "warm start off"
    return f"SHA-256 {rec['sha256'][:12]}..."


def nominal_warm_start(study, base_cases, arch: str = "cpu") -> StudyWarmStart:
    """Run the study's nominal cases (coupled ring pack, warm_start on) and keep their
    converged end states; otherwise a disabled warm start saying why."""
    if not study.warm_start:
        return StudyWarmStart(False, "[design] warm_start = false")
    by_name = {c.name: c for c in base_cases}
    cases = [by_name[p] for p in study.operating_points]
    if any(c.numerics.physics != "ring_pack" for c in cases):
        return StudyWarmStart(False, "gas flow alone: converges in a few cycles, cold start")
    from .warm_start import nominal_states

    states, res = nominal_states(cases, arch=arch)
    nominal = {c.name: {"cycles": int(res.cycles[i]), "status": res.status[i],
                        "used": states[i] is not None} for i, c in enumerate(cases)}
    return StudyWarmStart(True, "[design] warm_start = true",
                          {c.name: s for c, s in zip(cases, states) if s is not None}, nominal,
                          res)


def nominal_result(study, base_cases, warm: StudyWarmStart, arch: str = "cpu"):
    """The nominal cases' ModelResult for the store's ``nominal`` group: the warm start's
    run, or (gas flow alone: a few cycles) a run of its own; None for a coupled study
    without warm start (its nominal run would cost as much as a sample per point)."""
    if warm.result is not None:
        return warm.result
    by_name = {c.name: c for c in base_cases}
    cases = [by_name[p] for p in study.operating_points]
    if any(c.numerics.physics != "gas_flow" for c in cases):
        return None
    from .model import run_model

    return run_model(cases, arch=arch)
