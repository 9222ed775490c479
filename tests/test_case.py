"""Case files: layering, library lookups, validation of bad input."""
import dataclasses
import math

import pytest

from ringsim_ti.case import field_reference, resolve_cases
from ringsim_ti.errors import InputError

from helpers import EA111, ea111_sections, write_case


def test_ea111_map_resolves_to_24_points():
    cases = resolve_cases(EA111)
    assert len(cases) == 24
    # the full model is the default job; the gas flow alone is asked for (GAS_FLOW_SETS)
    assert {(c.numerics.physics, c.numerics.cycle_tolerance, c.numerics.max_cycles)
            for c in cases} == {("ring_pack", 1e-3, 100)}
    speeds = sorted({c.operating.speed for c in cases})
    loads = sorted({c.operating.load for c in cases})
    assert speeds == [2500, 3000, 3500, 4000, 4500, 5000]
    assert loads == [0.25, 0.5, 0.75, 1.0]
    # hot lands derived from the cold references and each point's piston temperatures:
    # Table 12 per speed at WOT, to the fit residual of cases/ea111/README.md (7 um)
    by_name = {c.name: c for c in cases}
    assert by_name["2500rpm_100%"].piston.land_diameter[0] == pytest.approx(76.37e-3, abs=7e-6)
    assert by_name["5000rpm_100%"].piston.land_diameter[1] == pytest.approx(75.91e-3, abs=7e-6)
    assert by_name["2500rpm_100%"].oil.name == "5W40"
    assert by_name["2500rpm_100%"].oil.vogel_b == pytest.approx(723.9)


def test_set_overrides_apply_last_and_select_library_entries():
    cases = resolve_cases(EA111, ["rings.CR.end_gap=0.3e-3", "oil=0W20", "operating.speed=3100"])
    for c in cases:
        assert c.rings["CR"].end_gap == 0.3e-3
        assert c.oil.name == "0W20"
        assert c.oil.vogel_a == pytest.approx(1.125e-4)   # Table 24
        assert c.operating.speed == 3100.0
    # refining one field of a named oil keeps the rest of the table
    (c,) = resolve_cases(EA111, ["oil=0W30", "oil.density=860"])[:1]
    assert c.oil.density == 860.0 and c.oil.vogel_b == pytest.approx(1041.0)


def test_defaults_fill_missing_optional_fields(tmp_path):
    sections, ops = ea111_sections()
    del sections["numerics"]
    cases = resolve_cases(write_case(tmp_path, sections, ops[:1]))
    assert cases[0].numerics.crank_step == 1.0
    assert cases[0].engine.pin_offset == 0.0


def _expect_error(path, sets=(), field=None, contains=None):
    with pytest.raises(InputError) as exc:
        resolve_cases(path, list(sets))
    msg = exc.value.message()
    assert "\n" not in msg
    if field:
        assert exc.value.field == field, msg
    if contains:
        assert contains in msg, msg
    return exc.value


def test_missing_file(tmp_path):
    e = _expect_error(tmp_path / "nope.toml", contains="file not found")
    assert e.file.endswith("nope.toml")


def test_toml_syntax_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[engine\nbore = 1\n")
    _expect_error(p, contains="TOML syntax error")


def test_missing_required_field(tmp_path):
    sections, ops = ea111_sections()
    del sections["engine"]["bore"]
    _expect_error(write_case(tmp_path, sections, ops[:1]), field="engine.bore",
                  contains="required field is missing")


def test_unknown_field_is_an_error(tmp_path):
    sections, ops = ea111_sections()
    sections["rings"]["CR"]["end_gapp"] = 0.3e-3
    e = _expect_error(write_case(tmp_path, sections, ops[:1]), field="rings.CR.end_gapp",
                      contains="unknown field")
    assert "end_gap" in e.allowed


def test_unknown_field_from_set_names_set():
    e = _expect_error(EA111, ["rings.CR.endgap=1e-3"], field="rings.CR.endgap")
    assert e.file == "--set"


def test_wrong_type(tmp_path):
    sections, ops = ea111_sections()
    sections["engine"]["stroke"] = "long"
    _expect_error(write_case(tmp_path, sections, ops[:1]), field="engine.stroke",
                  contains="expected a number")
    _expect_error(EA111, ["engine.cylinders=2.5"], field="engine.cylinders",
                  contains="expected an integer")


@pytest.mark.parametrize("path,value", [("rings.SR.height", -1e-3), ("engine.bore", 0.0),
                                         ("rings.CR.end_gap", 0.0), ("piston.land_volume", [1e-7, -1e-7, 1e-7])])
def test_non_positive_lengths(path, value):
    text = repr(value) if not isinstance(value, list) else "[" + ", ".join(map(repr, value)) + "]"
    e = _expect_error(EA111, [f"{path}={text}"], contains="out of range")
    assert e.field.startswith(path)


def test_nan_is_rejected():
    _expect_error(EA111, ["rings.CR.tangential_force=nan"], field="rings.CR.tangential_force",
                  contains="not a finite number")


def test_land_diameter_not_below_bore():
    e = _expect_error(EA111, ["piston.land_diameter=[76.6e-3, 75.9e-3, 75.9e-3]"],
                      field="piston.land_diameter[0]", contains="below the bore")
    assert "0.0765" in e.allowed


def test_list_length_must_match_ring_count():
    _expect_error(EA111, ["piston.land_temperature=[500.0, 480.0]"],
                  field="piston.land_temperature", contains="one value per ring")


def test_unknown_oil_name():
    e = _expect_error(EA111, ["oil=10W60"], field="oil", contains="unknown oil name")
    assert "0W20" in e.allowed


def test_field_reference_covers_every_field():
    rows = field_reference()
    paths = {r[0] for r in rows}
    assert "rings.<name>.end_gap" in paths and "operating.p_cyl" in paths
    assert all(r[4] for r in rows)       # every field documented
    assert all(r[1] is not None for r in rows)


def test_resolved_case_round_trips_through_toml(tmp_path):
    import tomllib

    from ringsim_ti.results import resolved_toml

    cases = resolve_cases(EA111)[:3]
    data = tomllib.loads(resolved_toml(cases))
    assert set(data["case"]) == {c.name for c in cases}
    c0 = data["case"][cases[0].name]
    assert c0["rings"]["CR"]["tangential_force"] == cases[0].rings["CR"].tangential_force
    assert math.isclose(c0["engine"]["bore"], 76.5e-3)
    assert dataclasses.is_dataclass(cases[0])


def test_only_builds_the_named_points_identically():
    full = {c.name: c for c in resolve_cases(EA111, ["rings.SR.end_gap=0.5e-3"])}
    some = resolve_cases(EA111, ["rings.SR.end_gap=0.5e-3"], only={"3000rpm_75%", "5000rpm_25%"})
    assert [c.name for c in some] == ["3000rpm_75%", "5000rpm_25%"]
    for c in some:
        assert c == full[c.name]


def test_cached_reads_see_edits_and_are_not_shared(tmp_path):
    sections, ops = ea111_sections()
    p = write_case(tmp_path, sections, ops[-1:])
    a = resolve_cases(p)[0]
    text = p.read_text().replace("tangential_force = 11.2", "tangential_force = 12.5")
    p.write_text(text + "\n")           # size changes, so the cache sees the edit
    b = resolve_cases(p)[0]
    assert a.rings["CR"].tangential_force == 11.2 and b.rings["CR"].tangential_force == 12.5
    c = resolve_cases(p, ["rings.CR.tangential_force=13.0"])[0]
    assert resolve_cases(p)[0].rings["CR"].tangential_force == 12.5
    assert c.rings["CR"].tangential_force == 13.0
