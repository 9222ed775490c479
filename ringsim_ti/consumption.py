"""Lubricating oil consumption of the converged cycle [thesis ch. 4.11, 6.6].

From the ring pack's converged cycle (films, pools, gas flows) the kernels of
:mod:`ringsim_ti.kernels.consumption` give, per case and crank step, the oil
mass flows into the combustion chamber from three sources:

* evaporation from the free liner surface above the top ring: the surface
  runs from the top ring's top edge at TDC to its current top edge, node by
  node at the liner temperature there, with the mean film the ring left on it
  (``TR_FREE_FILM`` of the top face);
* blow-back entrainment (eq. 105): the reverse gas flow through the top ring
  carries oil from the second land, whose film is taken from the model: the
  cycle mean of the film the top ring leaves below it on the up-strokes and
  the second ring leaves above it on the down-strokes (the thesis assumed
  ~1 um, ch. 6.6.2); the gas layer is the second land's radial clearance
  minus that film on liner and piston; gas and oil properties at the second
  land's temperature and pressure;
* throw-off (eq. 100-104) of the oil the top ring accumulates at its leading
  edge on the up-stroke: computed inside the ring-pack step
  (:func:`ringsim_ti.kernels.ring_pack.lube_step`, trace ``TR_THROW``), which
  takes the thrown oil off the pool, so the cap of eq. 103 holds over the
  whole cycle and a pool is not thrown again in the next one.

Not a source of the thesis, reported next to them and not in ``loc_total``: the
oil the top ring carries above its TDC position (``loc_top_land``). What the top
ring's leading-edge pool holds when the up-stroke ends stays on the liner above
the ring's TDC position, where no ring passes again; there it is exposed to the
chamber, and the piston's top land may throw it off. The thesis leaves that out
(ch. 6.6.3, "outside the scope of this thesis"). The number tells how much oil the
ring pack delivers towards the chamber beyond the three modelled sources.

A diagnostic, not a source: ``loc_oil_deficit`` is the oil the ring films took in a
cycle beyond what their leading edges held and their outflow could give back (the
ring-pack total ``LT_OIL_DEFICIT``, as an engine mass rate). The leading-edge balance
is explicit over a crank step: a film can draw more in a step than its pool plus the
oil on the liner its edge travelled since the last step. That shortfall is withheld
from the film's outflow; what the outflow cannot cover is created, and this number
measures it (EA111 full load: 0-2 g/h).

Evaporation and blow-back are one-way: the oil they take (nanometres of film
per cycle) is not taken off the films of the next cycle, as in the thesis. LOC is the cycle-mean mass flow of
one cylinder times the number of cylinders, in g/h.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .batch import case_column, shared_value
from .case import Case
from .friction import LubeResult, piston_motion
from .kernels import consumption as cs
from .kernels import ring_pack as rp
from .lubrication import liner_temperature, vogel_viscosity
from .solver import GasResult
from .constants import R_UNIVERSAL

KG_PER_S_TO_G_PER_H = 3.6e6
INTERFACE = {"oil_surface": cs.INTERFACE_SURFACE, "thesis_mean": cs.INTERFACE_THESIS}
DIFFUSION = {"kinetic": cs.DIFFUSION_KINETIC, "stokes_einstein": cs.DIFFUSION_STOKES_EINSTEIN}


@dataclass
class ConsumptionResult:
    mdot_evaporation: np.ndarray   # (B, n) kg/s, one cylinder
    mdot_blowback_oil: np.ndarray  # (B, n) kg/s
    mdot_throwoff: np.ndarray      # (B, n) kg/s
    loc_evaporation: np.ndarray    # (B,) g/h, engine
    loc_blowback: np.ndarray       # (B,) g/h
    loc_throwoff: np.ndarray       # (B,) g/h
    loc_total: np.ndarray          # (B,) g/h
    loc_fuel_ratio: np.ndarray     # (B,) 1, LOC / fuel flow (NaN: fuel flow not given)
    land_oil_film: np.ndarray      # (B,) m, second-land film used for the blow-back
    mdot_top_land: np.ndarray      # (B, n) kg/s, oil the top ring leaves above its TDC position
    loc_top_land: np.ndarray       # (B,) g/h, engine; not in loc_total (module docstring)
    loc_oil_deficit: np.ndarray    # (B,) g/h, engine; oil the films created (module docstring)


def oil_consumption(cases: list[Case], gas: GasResult, lube: LubeResult) -> ConsumptionResult:
    """Oil mass flows and LOC of every case from its converged ring-pack cycle.

    Evaporation needs the charge temperature: a case whose pressure trace has no
    T_gas_K column gets NaN evaporation (and NaN total LOC)."""
    def col(f):
        return case_column(cases, f)

    B = len(cases)
    crank = gas.crank_angle
    n = crank.size
    motion = piston_motion(cases, crank)                       # (B, n, 3)
    s, v = motion[:, :, 0], motion[:, :, 1]
    bore = col(lambda c: c.engine.bore)
    speed = col(lambda c: c.operating.speed)
    cylinders = col(lambda c: c.engine.cylinders)
    top = cases[0].ring_names[0]
    h_top = col(lambda c: c.rings[top].height)
    rho_oil = col(lambda c: c.oil.density)
    interface = INTERFACE[shared_value(cases, lambda c: c.consumption.vapour_interface,
                                       "consumption.vapour_interface", "compiled in")]
    diffusion = DIFFUSION[shared_value(cases, lambda c: c.consumption.diffusion,
                                       "consumption.diffusion", "compiled in")]
    oil = np.zeros((B, cs.N_CASE_COLUMNS))
    oil[:, cs.CS_SPEED_RPM] = speed
    oil[:, cs.CS_BORE] = bore
    oil[:, cs.CS_SWIRL_RATIO] = col(lambda c: c.consumption.swirl_ratio)
    oil[:, cs.CS_MOLAR_MASS] = col(lambda c: c.oil.volatility.molar_mass)
    oil[:, cs.CS_ANTOINE_A] = col(lambda c: c.oil.volatility.antoine_a)
    oil[:, cs.CS_ANTOINE_B] = col(lambda c: c.oil.volatility.antoine_b)
    oil[:, cs.CS_ANTOINE_C] = col(lambda c: c.oil.volatility.antoine_c)
    oil[:, cs.CS_EFFECTIVE_DENSITY] = col(lambda c: c.oil.volatility.effective_density)
    ft = lube.face_trace

    # evaporation from the free liner above the top ring
    z = lube.liner_z
    t_liner = liner_temperature(cases, z)
    ev = np.zeros((B, n, cs.N_EVAP_LINER_INPUTS))
    ev[:, :, cs.EL_P_GAS] = gas.p_cyl
    ev[:, :, cs.EL_T_GAS] = gas.t_gas if gas.t_gas is not None else np.nan
    ev[:, :, cs.EL_H_FILM] = ft[:, 0, rp.TR_FREE_FILM]
    ev[:, :, cs.EL_Z_FREE] = s - h_top[:, None] / 2
    ev[:, :, cs.EL_V_PISTON] = v
    grid = np.column_stack([np.full(B, z[0]), np.full(B, z[1] - z[0])])
    m_evap = np.zeros((B, n))
    cs.evaporation_liner_batch(ev, t_liner, grid, np.ascontiguousarray(-h_top / 2), oil, m_evap,
                               interface, diffusion)

    # blow-back entrainment from the second land
    film_left = lube.oil_film_left
    h_land = np.where(v < 0, film_left[:, 0], film_left[:, 1]).mean(axis=1)     # (B,)
    t_land = col(lambda c: c.piston.land_temperature[1])
    clearance = (bore - col(lambda c: c.piston.land_diameter[1])) / 2
    p_land = gas.p_interring[:, gas.volume_names.index("second_land")]
    props = np.zeros((B, n, cs.N_PROPERTY_OUT))
    cs.properties_batch(np.repeat(t_land[:, None], n, axis=1), np.ascontiguousarray(p_land),
                        oil, props)
    bb = np.zeros((B, n, cs.N_BLOWBACK_INPUTS))
    bb[:, :, cs.BI_MDOT] = gas.mdot_blowback
    bb[:, :, cs.BI_ETA_GAS] = props[:, :, cs.PR_ETA_AIR]
    bb[:, :, cs.BI_ETA_OIL] = vogel_viscosity(
        t_land, col(lambda c: c.oil.vogel_a), col(lambda c: c.oil.vogel_b),
        col(lambda c: c.oil.vogel_c))[:, None]
    bb[:, :, cs.BI_H_OIL] = h_land[:, None]
    bb[:, :, cs.BI_H_GAS] = (clearance - 2 * h_land)[:, None]
    bb[:, :, cs.BI_RHO_GAS] = p_land * col(lambda c: c.gas.molar_mass)[:, None] / (
        R_UNIVERSAL * t_land[:, None])
    bb[:, :, cs.BI_RHO_OIL] = rho_oil[:, None]
    m_blow = np.zeros((B, n))
    cs.blowback_batch(bb, m_blow)

    # throw-off from the top ring's leading edge, computed in the ring-pack step (the
    # thrown oil leaves the pool there)
    m_throw = ft[:, 0, rp.TR_THROW].copy()
    dt = (crank[1] - crank[0]) * np.pi / 180.0 / (speed * np.pi / 30.0)          # (B,) s
    m_top_land = ft[:, 0, rp.TR_TOP_LAND] * (np.pi * bore * rho_oil / dt)[:, None]

    def loc(m):
        return m.mean(axis=1) * cylinders * KG_PER_S_TO_G_PER_H

    total = loc(m_evap) + loc(m_blow) + loc(m_throw)
    cycle_time = 4.0 * np.pi / (speed * np.pi / 30.0)                              # (B,) s
    deficit = (lube.oil_totals[:, rp.LT_OIL_DEFICIT] * np.pi * bore * rho_oil / cycle_time
               * cylinders * KG_PER_S_TO_G_PER_H)
    fuel = col(lambda c: c.operating.fuel_flow) * KG_PER_S_TO_G_PER_H
    ratio = np.divide(total, fuel, out=np.full(B, np.nan), where=fuel > 0)
    return ConsumptionResult(m_evap, m_blow, m_throw, loc(m_evap), loc(m_blow), loc(m_throw),
                             total, ratio, h_land, m_top_land, loc(m_top_land), deficit)
