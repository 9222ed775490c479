"""Write cases/ea111/engine_map.toml: the Skoda EA111 1.2 HTP engine of the thesis.

Reproducible: the case file is generated from the values below, each with its
source (thesis table) or the reason for the assumed value; the same list is
documented in cases/ea111/README.md. Run from the repository root:

    python scripts/make_ea111_case.py [--seal-gap METRES]

``--seal-gap`` is the one calibrated parameter (piston.flank_seal_gap, the
flanks' finish added to the gap the ring's position leaves, fitted on the 100 %
load blow-by only; see scripts/validate_blowby.py --calibrate).

The case files give cold land diameters and cold end gaps (at 20 degC); the hot
ones follow each point's piston and liner temperatures (ringsim_ti/thermal_geometry.py).
The cold values are back-computed from the hot WOT geometry (Table 12's land
diameters, the assumed hot end gaps): per land and ring, the mean over the six WOT
points of the cold value that reproduces that point's hot value. The script prints
the residual per speed (derived minus Table 12).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import resolve_cases  # noqa: E402
from ringsim_ti.thermal_geometry import expansion_terms  # noqa: E402

OUT = ROOT / "cases" / "ea111" / "engine_map.toml"

SPEEDS = [2500, 3000, 3500, 4000, 4500, 5000]
LOADS = [0.25, 0.50, 0.75, 1.00]
# Table 12: hot land diameters at WOT [m]; the third land is not given and is
# taken equal to the second (same machining, similar temperature).
TOP_LAND = {2500: 76.37e-3, 3000: 76.38e-3, 3500: 76.39e-3, 4000: 76.40e-3, 4500: 76.41e-3,
            5000: 76.41e-3}
SECOND_LAND = {2500: 75.86e-3, 3000: 75.88e-3, 3500: 75.88e-3, 4000: 75.89e-3, 4500: 75.90e-3,
               5000: 75.91e-3}
# assumed hot end gaps at WOT [m] (README: usual run-in hot gaps for a 76.5 mm bore)
HOT_END_GAP = {"CR": 0.30e-3, "SR": 0.45e-3, "OCR": 0.30e-3}
# cold values are written to 0.1 um
COLD_DECIMALS = 7
# Appendix C, Table C.1: measured fuel flow on the WOT power curve [kg/h] (for the
# oil consumption to fuel ratio; not measured at part load)
FUEL_FLOW_WOT = {2500: 7.84, 3000: 9.77, 3500: 10.70, 4000: 11.69, 4500: 12.21, 5000: 12.70}
# Effective groove-flank seal gap: the one calibrated parameter (fitted on the
# 100 % load blow-by only, scripts/validate_blowby.py --calibrate).
SEAL_GAP_DEFAULT = 2.788e-6   # value of the last calibration (axial ring motion), in the case files


def piston_temperatures(speed: float, load: float) -> tuple[list[float], list[float]]:
    """Land and groove temperatures [K] (assumed; the thesis gives none).

    WOT 2500 rpm: top land 250 degC, second land 205 degC, third land 180 degC;
    grooves CR 225, SR 190, OCR 170 degC (typical gasoline aluminium piston,
    top groove below the ~250 degC oil-coking limit). +1 K per 100 rpm
    (heat flux grows with speed) and -80 K x (1 - load) at part load (less fuel
    burnt per cycle)."""
    base_land = [523.15, 478.15, 453.15]
    base_groove = [498.15, 463.15, 443.15]
    shift = (speed - 2500.0) / 100.0 - 80.0 * (1.0 - load)
    return [round(t + shift, 2) for t in base_land], [round(t + shift, 2) for t in base_groove]


def liner_temperatures(speed: float, load: float) -> list[float]:
    """Liner surface temperature [K] at LINER_POSITIONS (assumed after thesis Fig. 37 / App. F:
    hottest at the top-ring TDC position, falling along the stroke)."""
    base = [433.15, 418.15, 408.15, 401.15, 396.15, 393.15]
    shift = 0.4 * (speed - 2500.0) / 100.0 - 25.0 * (1.0 - load)
    return [round(t + shift, 2) for t in base]


LINER_POSITIONS = [0.0, 0.02, 0.04, 0.06, 0.08, 0.10]


def _mm(x: float) -> str:
    """A length [m] written in mm notation to 0.1 um: 7.60063e-2 -> '76.0063e-3'."""
    return f"{x * 1e3:.4f}e-3"


def geometry_lines(cold: dict | None) -> dict:
    """The case-file lines of the land diameters and end gaps: hot (Table 12 per speed,
    the assumed hot gaps; cold=None) or cold (cold = {"land": [m] x 3, "gap": {ring: m}})."""
    if cold is None:
        return dict(piston="# hot land diameters (Table 12 at WOT; overridden per speed below)\n"
                    "land_diameter = [76.37e-3, 75.86e-3, 75.86e-3]",
                    **{r: f"end_gap = {g!r}" for r, g in HOT_END_GAP.items()})
    return dict(piston="# cold land diameters at 20 degC, back-computed from Table 12's hot WOT "
                "diameters;\n# the hot ones follow land_temperature (cases/ea111/README.md)\n"
                "cold_land_diameter = [" + ", ".join(_mm(x) for x in cold["land"]) + "]",
                **{r: f"cold_end_gap = {_mm(cold['gap'][r])}       # at 20 degC, back-computed from "
                   f"{HOT_END_GAP[r] * 1e3:.2f} mm hot at WOT (README)" for r in HOT_END_GAP})


def case_text(seal_gap: float, oil: str = "5W40", physics: str = "ring_pack",
              loads=tuple(LOADS), tolerance: float = 1.0e-3, max_cycles: int = 100,
              cr_surface: str = "worn_ring", liner_surface: str = "worn_liner",
              cold: dict | None = None) -> str:
    """The case file; cold: the cold geometry (geometry_lines), None: the hot one."""
    geo = geometry_lines(cold)
    ops = []
    for speed in SPEEDS:
        for load in loads:
            lands, grooves = piston_temperatures(speed, load)
            op_lands = ("" if cold else f"land_diameter = [{TOP_LAND[speed]!r}, "
                        f"{SECOND_LAND[speed]!r}, {SECOND_LAND[speed]!r}]\n")
            fuel = (f"fuel_flow = {FUEL_FLOW_WOT[speed] / 3600:.6e}      # kg/s "
                    f"({FUEL_FLOW_WOT[speed]} kg/h, Table C.1, WOT)\n" if load == 1.0 else "")
            ops.append(f"""
[[operating_point]]
name = "{speed}rpm_{int(load * 100)}%"
speed = {speed}.0
load = {load}
p_cyl = "traces/p_cyl_{speed}_{int(load * 100)}.csv"
{fuel}[operating_point.piston]
{op_lands}land_temperature = {lands}
groove_temperature = {grooves}
[operating_point.liner]
temperature = {liner_temperatures(speed, load)}
""")
    physics_note = (
        "# The labyrinth gas flow alone (blow-by, interring pressures): fast blow-by work.\n"
        if physics == "gas_flow" else
        "# The coupled ring pack: gas flow, lubrication, friction, fmep, oil consumption.\n"
        "# For fast blow-by work run the labyrinth gas flow alone:\n"
        "# --set numerics.physics=gas_flow (ringsim refuses --set of a field it does not\n"
        "# read, e.g. rings.CR.tangential_force or oil, unless --allow-unused).\n")
    tolerance_note = ("gas flow alone: periodic to 1e-4 in 2-3 cycles" if physics == "gas_flow"
                      else "interring pressures and minimum films periodic to 1e-3")
    cycles_note = ("" if physics == "gas_flow" else
                   "             # the oil between the rings builds up over ~40 cycles from the\n"
                   "                             # clean start (numerics.oil_tolerance)")
    return f'''# Skoda EA111 1.2 HTP (3 cylinders, 1198 cm^3): the engine of the thesis.
# Generated by scripts/make_ea111_case.py; every value and its source or
# reason is listed in cases/ea111/README.md. SI units.

oil = "{oil}"                 # baseline oil 5W40 (Table 15 / 24); also "0W30", "0W20"

[meta]
name = "EA111 1.2 HTP engine map"
description = "Thesis Tables 3, 4, 12, 14-17, 24; 24 operating points (2500-5000 rpm x 25-100 % load)"

[engine]
bore = 76.5e-3               # Table 3
stroke = 86.9e-3             # Table 3
compression_ratio = 10.3     # Table 3
conrod_length = 138.0e-3     # assumed (EA111 1.2 3-cyl. value, lambda = 0.315)
pin_offset = 0.0             # assumed (thesis formulates kinematics without offset)
cylinders = 3                # Table 3

[piston]
{geo["piston"]}
# gas volumes: top-land crevice, second land, third land (assumed, see README)
land_volume = [7.0e-8, 2.7e-7, 2.2e-7]
land_height = [4.5e-3, 3.5e-3, 3.0e-3]   # assumed (usual for a 76.5 mm gasoline piston)
land_temperature = [523.15, 478.15, 453.15]
groove_temperature = [498.15, 463.15, 443.15]
flank_seal_gap = {seal_gap!r}      # calibrated on the 100 % load blow-by (the one fitted value)

[rings.CR]                   # barrel-face compression ring (Table 14, 16)
kind = "compression"
height = 1.2e-3
width = 3.0e-3
{geo["CR"]}
side_clearance = 50.0e-6     # assumed (usual 40-70 um for a top ring)
back_volume = 1.1e-7         # assumed (0.4 mm radial back clearance x height x circumference)
tangential_force = 11.2
crown_height = 1.8e-6
offset = 0.0
material = "chromium_steel"
surface = "{cr_surface}"

[rings.SR]                   # taper-faced scraper ring (Table 14, 16)
kind = "scraper"
height = 1.5e-3
width = 3.2e-3
{geo["SR"]}
side_clearance = 40.0e-6     # assumed
back_volume = 1.3e-7         # assumed, as for the CR
tangential_force = 9.5
crown_height = 1.0e-6
offset = -0.5e-3
material = "grey_cast_iron_ring"
surface = "worn_ring"

[rings.OCR]                  # three-piece oil control ring (Table 14, 16)
kind = "oil_control"
height = 2.5e-3
width = 2.6e-3
{geo["OCR"]}
side_clearance = 40.0e-6     # assumed
back_volume = 2.2e-7         # assumed
tangential_force = 37.5
crown_height = 0.5e-6
offset = 0.0
blade_height = 0.25e-3
material = "chromium_steel"
surface = "worn_ring"

[liner]
temperature_position = {LINER_POSITIONS}
temperature = {liner_temperatures(2500, 1.0)}
oil_supply = 10.0e-6         # assumed: splash-fed film below the oil ring after each TDC refill
material = "grey_cast_iron"
surface = "{liner_surface}"

[gas]
molar_mass = 0.028607        # eq. 119
kappa = 1.4

[numerics]
{physics_note}physics = "{physics}"
crank_step = 1.0
profile_nodes = 101          # pack fmep within 1.3 % of 401 nodes (cases/ea111/README.md), ~4x faster
cycle_tolerance = {tolerance!r}      # {tolerance_note}
max_cycles = {max_cycles}{cycles_note}
''' + "".join(ops)


def wot_fit(seal_gap: float) -> tuple[dict, list[str]]:
    """(cold geometry, report lines): the cold land diameters and end gaps that reproduce
    the hot WOT geometry on average, from the expansion terms of the WOT cases."""
    with tempfile.TemporaryDirectory() as tmp:
        hot_file = Path(tmp) / "hot.toml"
        hot_file.write_text(case_text(seal_gap, loads=(1.0,)))
        wot = resolve_cases(hot_file)
    factor, growth, _ = expansion_terms(wot)
    hot_land = np.array([c.piston.land_diameter for c in wot])
    hot_gap = np.array([[c.rings[r].end_gap for r in HOT_END_GAP] for c in wot])
    land = np.round((hot_land / factor).mean(axis=0), COLD_DECIMALS)
    gap = np.round((hot_gap - growth).mean(axis=0), COLD_DECIMALS)
    cold = {"land": [float(x) for x in land],
            "gap": {r: float(g) for r, g in zip(HOT_END_GAP, gap)}}
    d_land, d_gap = (land * factor - hot_land) * 1e6, (gap + growth - hot_gap) * 1e6
    lines = ["cold land diameters [mm]: " + ", ".join(f"{x * 1e3:.4f}" for x in land)
             + "; cold end gaps [mm]: " + ", ".join(f"{r} {g * 1e3:.4f}" for r, g in
                                                   zip(HOT_END_GAP, gap)),
             "WOT residual, derived minus hot input [um]: speed [rpm], lands top / second / "
             "third, end gaps " + " / ".join(HOT_END_GAP)]
    lines += [f"  {c.operating.speed:5.0f} rpm  lands " + " ".join(f"{x:+6.2f}" for x in dl)
              + "  gaps " + " ".join(f"{x:+6.2f}" for x in dg)
              for c, dl, dg in zip(wot, d_land, d_gap)]
    return cold, lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seal-gap", type=float, default=SEAL_GAP_DEFAULT,
                    help="piston.flank_seal_gap [m]")
    ap.add_argument("-o", "--output", type=Path, default=OUT)
    args = ap.parse_args()
    cold, report = wot_fit(args.seal_gap)
    print("\n".join(report))
    args.output.write_text(case_text(args.seal_gap, cold=cold))
    print(f"wrote {args.output}")
    # the oil study of thesis ch. 7.1: full load, coupled ring pack, three oils
    for oil in ("5W40", "0W30", "0W20"):
        path = args.output.parent / f"full_load_ring_pack_{oil}.toml"
        path.write_text(case_text(args.seal_gap, oil=oil, loads=(1.0,), cold=cold))
        print(f"wrote {path}")
    # the surface study of thesis ch. 7.2: unworn liner against nitrided / CrN / DLC
    # compression rings (Tables 9-11, 31-32), 5W40, full load, coupled ring pack
    for coating in ("nitrided", "CrN", "DLC"):
        path = args.output.parent / f"full_load_ring_pack_{coating}.toml"
        path.write_text(case_text(args.seal_gap, loads=(1.0,), cr_surface=coating,
                                  liner_surface="unworn_liner", cold=cold))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
