"""The full model for a batch of cases: one entry point for runs and studies.

``run_model(cases)`` runs every physics slice that exists (kinematics,
labyrinth gas flow, ring lubrication and friction, and the oil consumption of
the converged ring-pack cycle), fails the cases whose outputs cannot be right
(:mod:`ringsim_ti.sanity`) and returns a :class:`ModelResult`. Studies use
``ModelResult.scalars()`` for the per-case scalar outputs (sensitivity
indices, histograms) and ``store_contents()`` for the crank-resolved traces.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .batch import shared_value
from .case import Case
from .consumption import ConsumptionResult, oil_consumption
from .friction import LubeResult
from .sanity import fail_cases, output_failures
from .solver import GasResult, run_cycles


@dataclass
class ModelResult:
    cases: list[Case]
    gas: GasResult
    lube: LubeResult | None = None
    oil: ConsumptionResult | None = None

    @property
    def status(self) -> list[str]:
        return self.gas.status

    @property
    def converged(self) -> np.ndarray:
        return self.gas.converged

    @property
    def cycles(self) -> np.ndarray:
        return self.gas.cycles

    def scalars(self) -> dict[str, tuple[np.ndarray, str, str]]:
        """Per-case scalar outputs: name -> (values (B,), units, long name)."""
        g = self.gas
        out = {
            "blowby": (g.blowby, "l/min", "engine blow-by at meter conditions"),
        }
        for v, name in enumerate(g.volume_names):
            out[f"p_max_{name}"] = (g.p_interring[:, v].max(axis=1), "Pa",
                                    f"peak pressure {name}")
        lu = self.lube
        if lu is not None:
            for i, ring in enumerate(lu.ring_names):
                out[f"fmep_hd_{ring}"] = (lu.fmep_hd[:, i], "Pa", f"{ring} hydrodynamic fmep")
                out[f"fmep_ct_{ring}"] = (lu.fmep_ct[:, i], "Pa", f"{ring} asperity fmep")
                out[f"fmep_{ring}"] = (lu.fmep[:, i], "Pa", f"{ring} fmep")
                out[f"moft_min_{ring}"] = (lu.moft_min[:, i], "m",
                                           f"{ring} smallest minimum film (of any cycle of "
                                           f"a limit cycle)")
            out["fmep_hd"] = (lu.fmep_hd.sum(axis=1), "Pa", "ring pack hydrodynamic fmep")
            out["fmep_ct"] = (lu.fmep_ct.sum(axis=1), "Pa", "ring pack asperity fmep")
            out["fmep"] = (lu.fmep.sum(axis=1), "Pa", "ring pack fmep")
        oc = self.oil
        if oc is not None:
            out["loc_evaporation"] = (oc.loc_evaporation, "g/h", "oil consumption by evaporation")
            out["loc_blowback"] = (oc.loc_blowback, "g/h", "oil consumption by blow-back")
            out["loc_throwoff"] = (oc.loc_throwoff, "g/h", "oil consumption by throw-off")
            out["loc_top_land"] = (oc.loc_top_land, "g/h", "oil consumption from the liner "
                                   "above the top ring's TDC position")
            out["loc_total"] = (oc.loc_total, "g/h", "total oil consumption")
            out["oil_balance_residual_relative"] = (oc.oil_balance["residual_relative"], "1",
                                                    "relative residual of the oil balance")
        return out

    def store_contents(self):
        from .results import store_contents

        return store_contents(self.cases, self.gas, self.lube, self.oil)


def run_model(cases: list[Case], progress=None, arch: str = "cpu", batch=None,
              lube_batch=None, warm=None) -> ModelResult:
    """Run all cases in lock-step to cycle convergence (see ringsim_ti.solver).

    numerics.physics (shared by the batch) selects the coupled ring pack or the
    gas flow alone. lube_batch, warm: the coupled pack's start (run_cycles)."""
    coupled = shared_value(cases, lambda c: c.numerics.physics, "numerics.physics") == "ring_pack"
    gas, lube = run_cycles(cases, batch=batch, progress=progress, arch=arch, coupled=coupled,
                           lube_batch=lube_batch, warm=warm)
    oil = oil_consumption(cases, gas, lube) if coupled else None
    fail_cases(gas, output_failures(gas, lube, oil))
    return ModelResult(cases, gas, lube, oil)
