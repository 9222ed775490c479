"""Lubricating oil consumption and the oil balance of the converged cycle
[thesis ch. 4.11, 6.6].

The ring-pack cycle (:mod:`ringsim_ti.kernels.ring_pack`) computes, per case
and crank step, the oil that leaves the pack into the combustion chamber and
takes it off the films it comes from, so the oil balance closes:

* evaporation from the free liner surface above the top ring (eq. 71-99):
  the surface runs from the top ring's top edge at TDC to its current top
  edge, node by node at the liner temperature and film there;
* blow-back entrainment (eq. 105 with the density ratio): the reverse gas
  flow through the top ring carries oil off the liner between the first two
  rings (the second land's film; the thesis assumed ~1 um, ch. 6.6.2); the
  gas layer is the land's radial clearance minus that film on liner and
  piston; gas and oil properties at the second land's temperature and
  pressure;
* throw-off (eq. 100-104) of the oil the top ring accumulates at its leading
  edge on the decelerating up-stroke;
* the top land: what the top ring's leading-edge pool still holds at TDC is
  left on the liner above the ring's TDC position. No ring passes there
  again, and the flame reaches it: it is counted as consumed (``loc_top_land``,
  part of ``loc_total``). This is an upper bound of that source (the thesis
  leaves it out, ch. 6.6.3; it lists throw-off from the top land among the
  sources, ch. 4.11).

LOC is the cycle-mean mass flow of one cylinder times the number of
cylinders, in g/h. A case whose pressure trace has no T_gas_K column
evaporates nothing in the cycle and reports NaN evaporation (and NaN total).

The oil balance per cycle, as engine mass rates [g/h] (``oil_balance_*``):
supplied (the TDC reset below the oil ring and the oil ring's inter-rail
reservoir) = drained (back to the sump) + thrown off + top land + evaporated
+ blown back + held_change (liner film, pools and ring films, end minus
start of the cycle) + residual. The residual is round-off (the kernels move
oil only between accounted places); ``oil_balance_residual_relative`` is it
over ``oil_balance_through``, the oil the ring films took in.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .batch import case_column
from .case import Case
from .friction import LubeResult
from .kernels import ring_pack as rp
from .solver import GasResult

KG_PER_S_TO_G_PER_H = 3.6e6


@dataclass
class ConsumptionResult:
    mdot_evaporation: np.ndarray   # (B, n) kg/s, one cylinder
    mdot_blowback_oil: np.ndarray  # (B, n) kg/s
    mdot_throwoff: np.ndarray      # (B, n) kg/s
    mdot_top_land: np.ndarray      # (B, n) kg/s, oil the top ring leaves above its TDC position
    loc_evaporation: np.ndarray    # (B,) g/h, engine
    loc_blowback: np.ndarray       # (B,) g/h
    loc_throwoff: np.ndarray       # (B,) g/h
    loc_top_land: np.ndarray       # (B,) g/h
    loc_total: np.ndarray          # (B,) g/h, the sum of the four
    loc_fuel_ratio: np.ndarray     # (B,) 1, LOC / fuel flow (NaN: fuel flow not given)
    land_oil_film: np.ndarray      # (B,) m, cycle mean of the second land's film
    oil_balance: dict              # name -> (B,) g/h of the engine (BALANCE_TERMS), and the
    #                                relative residual [1]


BALANCE_TERMS = {   # name: (lube_totals column or None, long name)
    "supplied": (rp.LT_OIL_SUPPLIED, "oil supplied from the sump (TDC reset below the oil "
                 "ring, the oil ring's inter-rail reservoir)"),
    "drained": (rp.LT_OIL_DRAINED, "oil drained back to the sump (TDC reset, the oil ring's "
                "inter-rail space)"),
    "thrown_off": (rp.LT_OIL_THROWN, "oil thrown off the top ring into the chamber"),
    "top_land": (rp.LT_OIL_TOP_LAND, "oil left above the top ring's TDC position (consumed)"),
    "evaporated": (rp.LT_OIL_EVAPORATED, "oil evaporated from the free liner"),
    "blown_back": (rp.LT_OIL_BLOWBACK, "oil entrained by the blow-back gas"),
    "held_change": (None, "change of the oil held on the liner, in the pools and ring films "
                    "over the cycle"),
    "residual": (None, "supplied - drained - thrown_off - top_land - evaporated - blown_back "
                 "- held_change (round-off)"),
    "through": (rp.LT_OIL_THROUGH, "oil the ring films took in"),
}


def oil_balance(cases: list[Case], lube: LubeResult) -> dict:
    """The cycle's oil balance terms [g/h of the engine] and the relative residual [1]."""
    bore = case_column(cases, lambda c: c.engine.bore)
    rho = case_column(cases, lambda c: c.oil.density)
    speed = case_column(cases, lambda c: c.operating.speed)
    cylinders = case_column(cases, lambda c: c.engine.cylinders)
    per_cycle = np.pi * bore * rho * speed / 120.0 * cylinders * KG_PER_S_TO_G_PER_H  # m^2 -> g/h
    t = lube.oil_totals
    out = {name: t[:, col] * per_cycle for name, (col, _) in BALANCE_TERMS.items()
           if col is not None}
    out["held_change"] = (t[:, rp.LT_OIL_HELD_END] - t[:, rp.LT_OIL_HELD_START]) * per_cycle
    out["residual"] = (out["supplied"] - out["drained"] - out["thrown_off"] - out["top_land"]
                       - out["evaporated"] - out["blown_back"] - out["held_change"])
    out["residual_relative"] = np.divide(np.abs(out["residual"]), out["through"],
                                         out=np.zeros_like(out["through"]),
                                         where=out["through"] > 0)
    return out


def oil_consumption(cases: list[Case], gas: GasResult, lube: LubeResult) -> ConsumptionResult:
    """Oil mass flows, LOC and the oil balance of every case from its converged cycle."""
    ot = lube.oil_trace
    cylinders = case_column(cases, lambda c: c.engine.cylinders)
    has_t_gas = np.all(np.isfinite(gas.t_gas), axis=1) if gas.t_gas is not None \
        else np.zeros(len(cases), dtype=bool)
    m_evap = np.where(has_t_gas[:, None], ot[:, rp.OT_EVAPORATION], np.nan)
    m_blow = ot[:, rp.OT_BLOWBACK].copy()
    m_throw = ot[:, rp.OT_THROW].copy()
    m_top = ot[:, rp.OT_TOP_LAND].copy()

    def loc(m):
        return m.mean(axis=1) * cylinders * KG_PER_S_TO_G_PER_H

    loc_evap, loc_blow, loc_throw, loc_top = loc(m_evap), loc(m_blow), loc(m_throw), loc(m_top)
    total = loc_evap + loc_blow + loc_throw + loc_top
    fuel = case_column(cases, lambda c: c.operating.fuel_flow) * KG_PER_S_TO_G_PER_H
    ratio = np.divide(total, fuel, out=np.full(len(cases), np.nan), where=fuel > 0)
    return ConsumptionResult(m_evap, m_blow, m_throw, m_top, loc_evap, loc_blow,
                             loc_throw, loc_top, total, ratio,
                             ot[:, rp.OT_LAND_FILM].mean(axis=1), oil_balance(cases, lube))
