"""Cases -> structure-of-arrays inputs of the kernels (leading axis = case).

Derived geometry, and why:

- ring-gap orifice area = end gap x (bore - d_land)/2 with d_land the hot
  land *above* the ring, the narrow annulus the leaking gas must pass to
  reach the gap [thesis eq. 11, Fig. 7];
- groove-flank path length = radial ring width, circumference = pi (bore -
  width) (the ring's mean diameter), axial face area = pi (bore - width) width;
- ring mass = material density x face area x height (a rectangular section;
  real sections with chamfers are a few per cent lighter);
- the lowest ring (the oil control ring) does not seal gas [thesis ch. 4.4];
  the land above it is at crankcase pressure.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .case import Case
from .constants import R_UNIVERSAL
from .errors import InputError
from .kernels import gasflow as gf
from .traces import TABLE_POINTS, read_trace, resample_periodic


def case_column(cases: list[Case], getter) -> np.ndarray:
    """One float64 value per case, getter(case): the single pass over the case
    objects that input assembly needs (everything after it is array work)."""
    return np.array([getter(c) for c in cases], dtype=np.float64)


def shared_value(cases: list[Case], getter, name: str, why: str = ""):
    """The one value getter(case) that every case of the batch must share (a setting the
    kernels compile in or the batch shares), else the InputError naming ``name``."""
    values = {getter(c) for c in cases}
    if len(values) != 1:
        raise InputError(cases[0].source, name, sorted(values),
                         "must be equal for all cases of one batch" + (f" ({why})" if why else ""))
    return values.pop()


@dataclass
class GasBatch:
    """Kernel inputs of the labyrinth model for B cases."""

    ring_gas: np.ndarray        # (B, n_gas, N_RING_COLUMNS)
    volumes: np.ndarray         # (B, n_vol, N_VOLUME_COLUMNS)
    scalars: np.ndarray         # (B, N_SCALAR_COLUMNS)
    p_cyl_table: np.ndarray     # (B, TABLE_POINTS) [Pa] on 0, 0.5, ... 719.5 deg
    t_gas_table: np.ndarray     # (B, TABLE_POINTS) [K]; NaN where the trace has none
    volume_names: list[str]
    gas_ring_names: list[str]

    @property
    def n_cases(self) -> int:
        return self.scalars.shape[0]


def volume_names(ring_names: list[str]) -> list[str]:
    """Names of the labyrinth volumes, top to bottom (see kernels.gasflow)."""
    gas_rings = ring_names[:-1]
    names = []
    land_names = ["top_land", "second_land", "third_land", "fourth_land", "fifth_land"]
    for k, r in enumerate(gas_rings):
        names.append(f"behind_{r}")
        if k < len(gas_rings) - 1:
            names.append(land_names[k + 1] if k + 1 < len(land_names) else f"land_{k + 2}")
    return names


def load_traces(cases: list[Case]) -> tuple[np.ndarray, np.ndarray]:
    """Read every case's trace file once (files shared by cases are read once)."""
    cache: dict = {}
    p_tab = np.empty((len(cases), TABLE_POINTS))
    t_tab = np.full((len(cases), TABLE_POINTS), np.nan)
    for i, case in enumerate(cases):
        path = case.trace_path()
        if path not in cache:
            if not path.exists():
                raise InputError(case.source, "operating.p_cyl", case.operating.p_cyl,
                                 f"trace file not found ({path})")
            tr = read_trace(path)
            p = resample_periodic(tr["crank_angle_deg"], tr["p_cyl_Pa"])
            t = resample_periodic(tr["crank_angle_deg"], tr["T_gas_K"]) if "T_gas_K" in tr else None
            cache[path] = (p, t)
        p, t = cache[path]
        p_tab[i] = p
        if t is not None:
            t_tab[i] = t
    return p_tab, t_tab


def build_gas_batch(cases: list[Case]) -> GasBatch:
    """Assemble the labyrinth inputs of all cases (one list pass, then arrays)."""
    names = cases[0].ring_names
    n_rings = len(names)
    n_gas = n_rings - 1
    n_vol = 2 * n_gas - 1
    B = len(cases)

    def col(f):
        return case_column(cases, f)

    bore = col(lambda c: c.engine.bore)
    ring_gas = np.zeros((B, n_gas, gf.N_RING_COLUMNS))
    volumes = np.zeros((B, n_vol, gf.N_VOLUME_COLUMNS))
    for k, rname in enumerate(names[:-1]):
        width = col(lambda c: c.rings[rname].width)
        height = col(lambda c: c.rings[rname].height)
        land = col(lambda c: c.piston.land_diameter[k])
        mean_circ = math.pi * (bore - width)
        ring_gas[:, k, gf.RG_GAP_AREA] = col(lambda c: c.rings[rname].end_gap) * (bore - land) / 2
        ring_gas[:, k, gf.RG_FLANK_LENGTH] = width
        ring_gas[:, k, gf.RG_SIDE_CLEARANCE] = col(lambda c: c.rings[rname].side_clearance)
        ring_gas[:, k, gf.RG_RESIDUAL] = col(lambda c: c.piston.flank_seal_gap)
        ring_gas[:, k, gf.RG_CIRCUMFERENCE] = mean_circ
        ring_gas[:, k, gf.RG_SIDE_AREA] = mean_circ * width
        ring_gas[:, k, gf.RG_MASS] = col(lambda c: c.rings[rname].material.density) * \
            mean_circ * width * height
        ring_gas[:, k, gf.RG_GROOVE_T] = col(lambda c: c.piston.groove_temperature[k])
        volumes[:, 2 * k, gf.VOL_VOLUME] = col(lambda c: c.rings[rname].back_volume)
        volumes[:, 2 * k, gf.VOL_TEMPERATURE] = ring_gas[:, k, gf.RG_GROOVE_T]
        if k < n_gas - 1:
            volumes[:, 2 * k + 1, gf.VOL_VOLUME] = col(lambda c: c.piston.land_volume[k + 1])
            volumes[:, 2 * k + 1, gf.VOL_TEMPERATURE] = col(
                lambda c: c.piston.land_temperature[k + 1])
    scalars = np.zeros((B, gf.N_SCALAR_COLUMNS))
    scalars[:, gf.CS_OMEGA] = col(lambda c: c.operating.speed) * 2 * math.pi / 60
    scalars[:, gf.CS_CRANK_RADIUS] = col(lambda c: c.engine.stroke) / 2
    scalars[:, gf.CS_CONROD] = col(lambda c: c.engine.conrod_length)
    scalars[:, gf.CS_PIN_OFFSET] = col(lambda c: c.engine.pin_offset)
    scalars[:, gf.CS_P_CRANKCASE] = col(lambda c: c.operating.crankcase_pressure)
    scalars[:, gf.CS_T_TOP_LAND] = col(lambda c: c.piston.land_temperature[0])
    scalars[:, gf.CS_T_BOTTOM_LAND] = col(lambda c: c.piston.land_temperature[n_gas])
    scalars[:, gf.CS_R_GAS] = R_UNIVERSAL / col(lambda c: c.gas.molar_mass)
    scalars[:, gf.CS_KAPPA] = col(lambda c: c.gas.kappa)
    p_tab, t_tab = load_traces(cases)
    return GasBatch(ring_gas, volumes, scalars, p_tab, t_tab, volume_names(names), names[:-1])
