"""Hot land diameters and end gaps from a cold reference and the case's temperatures.

A case may give the piston's land diameters and the rings' end gaps hot (as they run,
``piston.land_diameter``, ``rings.<name>.end_gap``) or cold (at
``piston.reference_temperature``, ``piston.cold_land_diameter``,
``rings.<name>.cold_end_gap``); from cold values the hot ones are derived per case
(linear thermal expansion with the mean coefficients of the case):

- d_land,hot = d_cold (1 + alpha_piston (T_land - T_ref)), T_land the land's
  ``piston.land_temperature``;
- end_gap,hot = cold_end_gap + pi bore (alpha_liner (T_liner - T_ref)
  - alpha_ring (T_ring - T_ref)): the liner's circumference grows, the ring's
  closes the gap. The ring runs at its groove's temperature
  (``piston.groove_temperature``); T_liner is the liner temperature profile at the
  ring's centre at TDC, because the blow-by flows around firing TDC. The bore itself
  is taken at ``engine.bore`` (its own expansion, 0.1-0.2 %, is not applied).

Ring positions on the liner (:func:`ring_centres`) are the ones the lubrication
assembly places the faces at (``ringsim_ti.lubrication``). Taichi-free: ``ringsim
check`` resolves cases without importing kernels.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import InputError

# (section path of the hot value, its cold counterpart) of every thermal pair; the
# ring pair is per ring (rings.<name>.)
PISTON_PAIR = ("land_diameter", "cold_land_diameter")
RING_PAIR = ("end_gap", "cold_end_gap")


def _column(cases, getter) -> np.ndarray:
    return np.array([getter(c) for c in cases], dtype=np.float64)


def ring_centres(cases) -> np.ndarray:
    """Axial position [m] of every ring's centre below the top ring's centre, (B, rings):
    ring k lies h_(k-1)/2 + land_height[k] + h_k/2 below ring k-1 (the liner origin of
    ``liner.temperature_position`` is the top ring's centre at TDC)."""
    names = cases[0].ring_names
    heights = np.array([[c.rings[r].height for r in names] for c in cases], dtype=np.float64)
    lands = np.array([c.piston.land_height for c in cases], dtype=np.float64)
    steps = 0.5 * heights[:, :-1] + lands[:, 1:] + 0.5 * heights[:, 1:]
    return np.concatenate([np.zeros((len(cases), 1)), np.cumsum(steps, axis=1)], axis=1)


def liner_temperature(cases, z: np.ndarray) -> np.ndarray:
    """Liner surface temperature [K] of every case at its own liner positions z [m]
    (B, NZ): linear in the case's temperature profile, constant beyond its ends."""
    return np.array([np.interp(zc, c.liner.temperature_position, c.liner.temperature)
                     for zc, c in zip(z, cases)])


def hot_land_diameter(d_cold, alpha_piston, t_land, t_ref):
    """Hot land diameter [m] of a cold diameter d_cold [m] at t_land [K]."""
    return d_cold * (1.0 + alpha_piston * (t_land - t_ref))


def hot_end_gap(gap_cold, bore, alpha_liner, t_liner, alpha_ring, t_ring, t_ref):
    """Hot end gap [m] of a ring closed in the bore [m] with gap_cold [m] at t_ref [K]."""
    return gap_cold + math.pi * bore * (alpha_liner * (t_liner - t_ref)
                                        - alpha_ring * (t_ring - t_ref))


def expansion_terms(cases) -> tuple[np.ndarray, np.ndarray, dict]:
    """(land factor 1 + alpha_p (T_land - T_ref) (B, rings) [1], gap growth pi bore
    (alpha_l (T_liner - T_ref) - alpha_r (T_ring - T_ref)) (B, rings) [m], the
    temperatures used [K]) of every case: hot = cold x factor, hot = cold + growth."""
    names = cases[0].ring_names
    t_ref = _column(cases, lambda c: c.piston.reference_temperature)[:, None]
    alpha_p = _column(cases, lambda c: c.piston.thermal_expansion)[:, None]
    t_land = np.array([c.piston.land_temperature for c in cases], dtype=np.float64)
    t_ring = np.array([c.piston.groove_temperature for c in cases], dtype=np.float64)
    alpha_r = np.array([[c.rings[r].material.thermal_expansion for r in names]
                        for c in cases], dtype=np.float64)
    alpha_l = _column(cases, lambda c: c.liner.material.thermal_expansion)[:, None]
    bore = _column(cases, lambda c: c.engine.bore)[:, None]
    t_liner = liner_temperature(cases, ring_centres(cases))
    factor = hot_land_diameter(1.0, alpha_p, t_land, t_ref)
    growth = hot_end_gap(0.0, bore, alpha_l, t_liner, alpha_r, t_ring, t_ref)
    return factor, growth, dict(t_ref=t_ref[:, 0], t_land=t_land, t_ring=t_ring,
                                t_liner=t_liner)


def derive_hot_geometry(cases: list, set_paths=()) -> list:
    """The cases with their hot land diameters and end gaps derived from the cold values
    where a case gives them (cases giving hot values are returned as they are).
    InputError where a derived end gap is not positive (the ring butts) or a derived land
    reaches the bore; set_paths: the field paths --set gave (the error names --set)."""
    if not cases:
        return cases
    names = cases[0].ring_names
    cold_land = np.array([c.piston.cold_land_diameter or [np.nan] * len(names)
                          for c in cases], dtype=np.float64)
    cold_gap = np.array([[c.rings[r].cold_end_gap or np.nan for r in names]
                         for c in cases], dtype=np.float64)
    if np.isnan(cold_land).all() and np.isnan(cold_gap).all():
        return cases
    factor, growth, temps = expansion_terms(cases)
    land, gap = cold_land * factor, cold_gap + growth
    _check_derived(cases, land, gap, temps, set(set_paths))
    return [_with_hot(c, land[i], gap[i]) for i, c in enumerate(cases)]


def _check_derived(cases, land, gap, temps, set_paths) -> None:
    """InputError for the first butting ring (at its tightest point: the cold gap it
    needs there) or land at the bore (NaN: not derived)."""
    names = cases[0].ring_names
    bad = np.argwhere(gap <= 0.0)
    if len(bad):
        k = bad[0][1]
        i = int(np.nanargmin(gap[:, k]))
        c, r = cases[i], names[k]
        path = f"rings.{r}.cold_end_gap"
        raise InputError("--set" if path in set_paths else c.source, path,
                         c.rings[r].cold_end_gap,
                         f"ring {r} butts at operating point {c.name}: hot end gap "
                         f"{gap[i, k] * 1e3:.4g} mm with the ring at {temps['t_ring'][i, k]:g} K "
                         f"(groove), the liner at {temps['t_liner'][i, k]:.5g} K (ring at "
                         f"TDC), reference {temps['t_ref'][i]:g} K",
                         f"> {(c.rings[r].cold_end_gap - gap[i, k]) * 1e3:.4g} mm cold")
    bore = np.array([c.engine.bore for c in cases])[:, None]
    over = np.argwhere(land >= bore)
    if len(over):
        i, k = over[0]
        c = cases[i]
        src = "--set" if "piston.cold_land_diameter" in set_paths else c.source
        raise InputError(src, f"piston.cold_land_diameter[{k}]",
                         c.piston.cold_land_diameter[k], f"the hot land reaches the bore at "
                         f"operating point {c.name} ({land[i, k] * 1e3:.5g} mm at "
                         f"{temps['t_land'][i, k]:g} K)", f"< {bore[i, 0]:g} m hot")


def _with_hot(case, land, gap):
    """case with the derived hot values (NaN: the case's own hot value kept)."""
    piston = case.piston
    if not np.isnan(land).any():
        piston = dataclasses.replace(piston, land_diameter=[float(x) for x in land])
    rings = {r: (ring if np.isnan(g) else dataclasses.replace(ring, end_gap=float(g)))
             for (r, ring), g in zip(case.rings.items(), gap)}
    return dataclasses.replace(case, piston=piston, rings=rings)


# ---------------------------------------------------------------- layering of the input
def check_pairs(file: str, sections: dict, where: str = "") -> None:
    """InputError where one layer of the input (the case file's sections, one operating
    point's tables, the --set list) gives both the hot and the cold value of one thing."""
    pis = sections.get("piston")
    if isinstance(pis, dict) and all(k in pis for k in PISTON_PAIR):
        _both(file, f"{where}piston", PISTON_PAIR, pis[PISTON_PAIR[1]])
    rings = sections.get("rings")
    for name, ring in (rings.items() if isinstance(rings, dict) else ()):
        if isinstance(ring, dict) and all(k in ring for k in RING_PAIR):
            _both(file, f"{where}rings.{name}", RING_PAIR, ring[RING_PAIR[1]])


def _both(file, prefix, pair, value):
    raise InputError(file, f"{prefix}.{pair[1]}", value, f"given together with "
                     f"{prefix}.{pair[0]}: the hot value is derived from the cold one",
                     f"either {pair[0]} (hot) or {pair[1]} (cold), not both")


def drop_shadowed(base: dict, upper: dict) -> None:
    """Remove from ``base`` (in place: the lower layer, or the lower layer already merged
    with ``upper``) the member of each thermal pair whose partner the upper layer
    ``upper`` gives: a hot end gap set for an operating point or by --set replaces the
    case file's cold one, and the other way round."""
    pis_u, pis_b = upper.get("piston"), base.get("piston")
    if isinstance(pis_u, dict) and isinstance(pis_b, dict):
        _drop(pis_b, pis_u, PISTON_PAIR)
    rings_u, rings_b = upper.get("rings"), base.get("rings")
    if isinstance(rings_u, dict) and isinstance(rings_b, dict):
        for name, ring in rings_u.items():
            if isinstance(ring, dict) and isinstance(rings_b.get(name), dict):
                _drop(rings_b[name], ring, RING_PAIR)


def _drop(lower: dict, upper: dict, pair) -> None:
    for given, other in (pair, pair[::-1]):
        if given in upper:
            lower.pop(other, None)


def drop_unset(data: dict) -> None:
    """Remove (in place) from a case's plain data the members of the thermal pairs that
    the case does not give ([] lands, 0.0 end gaps: the defaults meaning "not given"),
    so that the data reads back as a case file (case_to_dict)."""
    pis = data.get("piston", {})
    for key in PISTON_PAIR:
        if pis.get(key) == []:
            pis.pop(key)
    for ring in data.get("rings", {}).values():
        for key in RING_PAIR:
            if ring.get(key) == 0.0:
                ring.pop(key)


def set_layer(parsed_sets) -> dict:
    """The thermal-pair fields that a list of --set (path, value) writes, as nested
    sections ({"rings": {"CR": {"end_gap": v}}}), for :func:`check_pairs` and
    :func:`drop_shadowed`."""
    out: dict = {}
    for path, value in parsed_sets:
        parts = path.split(".")
        if parts[:1] == ["piston"] and len(parts) == 2 and parts[1] in PISTON_PAIR:
            out.setdefault("piston", {})[parts[1]] = value
        elif parts[:1] == ["rings"] and len(parts) == 3 and parts[2] in RING_PAIR:
            out.setdefault("rings", {}).setdefault(parts[1], {})[parts[2]] = value
    return out
