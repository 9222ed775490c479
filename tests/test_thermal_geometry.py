"""Thermal part-load geometry (ringsim_ti/thermal_geometry.py): hot land diameters and end
gaps derived from cold references, the input rules of the hot / cold pairs, and the
EA111 map's cold references against the hot WOT geometry they were fitted to."""
import dataclasses
import math

import numpy as np
import pytest

from ringsim_ti.batch import build_gas_batch
from ringsim_ti.case import resolve_cases, validate_case
from ringsim_ti.cli import main
from ringsim_ti.errors import InputError
from ringsim_ti.kernels import gas_layout as gf
from ringsim_ti.thermal_geometry import (derive_hot_geometry, hot_end_gap, hot_land_diameter,
                                         ring_centres)

from helpers import EA111, ea111_sections, write_case

# thesis Table 12: hot land diameters at WOT [m] (top, second; the map's third = second)
TABLE_12 = {2500: (76.37e-3, 75.86e-3), 3000: (76.38e-3, 75.88e-3), 3500: (76.39e-3, 75.88e-3),
            4000: (76.40e-3, 75.89e-3), 4500: (76.41e-3, 75.90e-3), 5000: (76.41e-3, 75.91e-3)}
# the hot end gaps the map gave at every point before the cold references [m]
OLD_HOT_GAP = {"CR": 0.30e-3, "SR": 0.45e-3, "OCR": 0.30e-3}
# residuals stated in cases/ea111/README.md (largest over the six WOT speeds)
LAND_RESIDUAL = 7e-6
GAP_RESIDUAL = 22e-6


def _cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(capsys, argv, *fragments):
    code, out, err = _cli(capsys, argv)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, (out, err)
    for frag in fragments:
        assert frag in lines[0], lines[0]
    return lines[0]


def test_closed_forms_against_hand_computed_numbers():
    # 76 mm at 20 degC, alpha 21e-6, 220 degC: 76 (1 + 21e-6 x 200) = 76.3192 mm
    assert hot_land_diameter(76e-3, 21e-6, 493.15, 293.15) == pytest.approx(76.3192e-3, rel=1e-12)
    # 0.4 mm cold in an 80 mm bore, liner 12e-6 at +100 K, ring 11e-6 at +180 K:
    # 0.4 + pi 80 (1.2e-3 - 1.98e-3) = 0.4 - 0.196035 mm
    gap = hot_end_gap(0.4e-3, 0.08, 12e-6, 393.15, 11e-6, 473.15, 293.15)
    assert gap == pytest.approx(0.203965e-3, rel=1e-5)
    # at the reference temperature the cold values are the hot ones
    assert hot_land_diameter(76e-3, 21e-6, 293.15, 293.15) == 76e-3
    assert hot_end_gap(0.4e-3, 0.08, 12e-6, 293.15, 11e-6, 293.15, 293.15) == 0.4e-3


def test_ring_centres_and_a_derived_ea111_point():
    case = next(c for c in resolve_cases(EA111) if c.name == "2500rpm_100%")
    # CR 1.2 mm, land 3.5 mm, SR 1.5 mm, land 3.0 mm, OCR 2.5 mm (the case file)
    np.testing.assert_allclose(ring_centres([case])[0], [0.0, 4.85e-3, 9.85e-3], atol=1e-15)
    # SR: groove 463.15 K, liner 433.15 - 15 x 4.85/20 K at its TDC position, both grey
    # cast iron 11.7e-6 1/K, cold 0.5657 mm at 293.15 K
    t_liner = 433.15 - 15.0 * 4.85 / 20.0
    expected = 0.5657e-3 + math.pi * 76.5e-3 * 11.7e-6 * ((t_liner - 293.15) - (463.15 - 293.15))
    assert case.rings["SR"].end_gap == pytest.approx(expected, rel=1e-12)
    # top land: 76.0063 mm cold, 523.15 K, piston alloy 21e-6 1/K
    assert case.piston.land_diameter[0] == pytest.approx(76.0063e-3 * (1 + 21e-6 * 230.0),
                                                         rel=1e-12)
    # the gas batch reads the derived values: gap area = end gap x (bore - land)/2
    area = build_gas_batch([case]).ring_gas[0, 1, gf.RG_GAP_AREA]
    assert area == pytest.approx(expected * (76.5e-3 - case.piston.land_diameter[1]) / 2,
                                 rel=1e-12)


def test_at_the_reference_temperature_the_hot_values_are_the_cold_ones():
    t = 350.0
    sets = [f"piston.reference_temperature={t}", f"piston.land_temperature=[{t}, {t}, {t}]",
            f"piston.groove_temperature=[{t}, {t}, {t}]", f"liner.temperature={[t] * 6}"]
    for case in resolve_cases(EA111, sets, only={"3000rpm_25%", "5000rpm_100%"}):
        assert case.piston.land_diameter == case.piston.cold_land_diameter
        for ring in case.rings.values():
            assert ring.end_gap == ring.cold_end_gap


def test_hot_and_cold_of_one_thing_is_an_input_error(capsys, tmp_path):
    _one_line_error(capsys, ["check", str(EA111), "--set", "rings.CR.end_gap=0.3e-3", "--set",
                             "rings.CR.cold_end_gap=0.4e-3"],
                    "rings.CR.cold_end_gap", "given together with rings.CR.end_gap",
                    "either end_gap (hot) or cold_end_gap (cold), not both")
    sections, ops = ea111_sections()
    sections["piston"]["land_diameter"] = [76.37e-3, 75.86e-3, 75.86e-3]
    _one_line_error(capsys, ["check", str(write_case(tmp_path, sections, ops[:1]))],
                    "case.toml", "piston.cold_land_diameter", "given together with "
                    "piston.land_diameter")


def test_a_hot_value_of_a_higher_layer_replaces_the_cold_one():
    cases = resolve_cases(EA111, ["rings.CR.end_gap=0.35e-3"])
    assert {c.rings["CR"].end_gap for c in cases} == {0.35e-3}
    assert len({c.rings["SR"].end_gap for c in cases}) == len(cases)   # still derived


def test_a_butting_ring_is_an_input_error(capsys):
    # 0.1 mm cold: the CR closes by 0.15-0.2 mm at its running temperatures
    line = _one_line_error(capsys, ["check", str(EA111), "--set", "rings.CR.cold_end_gap=0.1e-3"],
                           "--set: rings.CR.cold_end_gap = 0.0001", "ring CR butts",
                           "hot end gap -",
                           "(groove)", "(ring at TDC)", "reference 293.15 K")
    assert "K" in line and "mm" in line


def test_ea111_wot_points_reproduce_table_12_and_the_old_hot_gaps():
    wot = [c for c in resolve_cases(EA111) if c.operating.load == 1.0]
    assert len(wot) == 6
    for c in wot:
        top, second = TABLE_12[int(c.operating.speed)]
        land = np.array(c.piston.land_diameter)
        assert np.abs(land - [top, second, second]).max() < LAND_RESIDUAL, c.name
        for r, gap in OLD_HOT_GAP.items():
            assert abs(c.rings[r].end_gap - gap) < GAP_RESIDUAL, (c.name, r)


def test_part_load_has_larger_gaps_and_smaller_lands_than_wot():
    cases = {c.name: c for c in resolve_cases(EA111)}
    for speed in TABLE_12:
        part, wot = cases[f"{speed}rpm_25%"], cases[f"{speed}rpm_100%"]
        assert all(np.array(part.piston.land_diameter) < wot.piston.land_diameter)
        for r in OLD_HOT_GAP:
            assert part.rings[r].end_gap > wot.rings[r].end_gap, (speed, r)


def test_a_resolved_case_validates_again_and_a_python_case_needs_its_hot_values():
    case = resolve_cases(EA111, only={"2500rpm_25%"})[0]
    assert validate_case(case) is case           # hot and cold given: derived, not an error
    bare_cr = dataclasses.replace(case.rings["CR"], end_gap=0.0)
    bare = dataclasses.replace(case, rings={**case.rings, "CR": bare_cr})
    with pytest.raises(InputError, match="rings.CR.end_gap = '<missing>': a case built in "
                                         "Python needs its hot end gap"):
        validate_case(bare)
    assert derive_hot_geometry([bare])[0].rings["CR"].end_gap == case.rings["CR"].end_gap
