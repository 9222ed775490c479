"""Which fields each physics reads (ringsim_ti.field_physics.FIELD_PHYSICS), held to the code.

Every field the table declares unused by the gas flow is changed, one case each, in one
two-cycle gas-flow batch of the EA111 full-load point: the gas-flow results stay
bit-identical to the unchanged case. A sample of the fields it declares read changes them.
The same for the coupled ring pack with a sample of its own fields. Then the command
line: an unused --set or study parameter is one error line (exit 2), or with
--allow-unused one warning line."""
from __future__ import annotations

import dataclasses
import re
import textwrap
import typing

import numpy as np
import pytest

from ringsim_ti import cli
from ringsim_ti.case import Case, field_reference, resolve_cases
from ringsim_ti.field_physics import FIELD_PHYSICS, check_unused, field_physics
from ringsim_ti.errors import InputError
from ringsim_ti.model import run_model

from helpers import ea111_sections, write_case

POINT = "2500rpm_100%"
RING = "CR"
TWO_CYCLES = ["numerics.max_cycles=2", "numerics.min_cycles=2"]
# a sample of the fields each physics reads (changing one must change its results)
GAS_READS = ["rings.CR.end_gap", "rings.CR.side_clearance", "rings.CR.width",
             "rings.CR.height", "rings.CR.back_volume", "rings.CR.material.density",
             "piston.flank_seal_gap", "piston.land_volume", "piston.groove_temperature",
             "gas.kappa", "operating.crankcase_pressure", "engine.cylinders",
             # the EA111 end gaps are derived from cold ones (ringsim_ti/thermal_geometry.py)
             "rings.CR.cold_end_gap", "liner.temperature", "piston.land_height",
             "liner.material.thermal_expansion", "rings.SR.material.thermal_expansion",
             # the rings' axial motion (kernels/ring_axial.py): pretension and stated friction,
             # the flank contact's modulus and roughness
             "rings.CR.tangential_force", "rings.CR.gas_model_friction",
             "rings.CR.material.youngs_modulus", "piston.flank_roughness",
             "piston.flank_damping_ratio"]
PACK_READS = ["rings.CR.crown_height", "rings.SR.offset", "liner.material.youngs_modulus",
              "rings.CR.surface.sigma", "rings.SR.surface.summit_radius",
              "liner.surface.peklenik", "liner.oil_supply", "oil.vogel_b",
              "rings.CR.contact_friction", "consumption.swirl_ratio", "numerics.profile_nodes"]


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    _, ops = ea111_sections()
    return write_case(tmp_path_factory.mktemp("physics"),
                      ops=[o for o in ops if o["name"] == POINT])


def leaf_paths() -> list[str]:
    return [row[0].replace("<name>", RING) for row in field_reference()]


def value_at(case, path: str):
    node = case
    for part in path.split("."):
        node = node[part] if isinstance(node, dict) else getattr(node, part)
    return node


def changed(case, path: str) -> str:
    """``PATH=VALUE`` with a valid value different from the case's."""
    meta = _field_meta(re.sub(r"^rings\.[^.]+\.", "rings.<name>.", path))
    v = value_at(case, path)
    if isinstance(v, str):
        other = [c for c in meta["choices"] or ("other_name",) if c != v]
        return f'{path}="{other[0]}"'
    if isinstance(v, list):
        return f"{path}={[x * 1.02 for x in v]!r}"
    if isinstance(v, int):
        return f"{path}={v + 2}"
    if v == 0.0:
        return f"{path}={meta['hi'] / 10!r}"
    up = v * 1.1
    return f"{path}={up if meta['hi'] is None or up <= meta['hi'] else v * 0.9!r}"


def _field_meta(generic: str) -> dict:
    """The q() metadata (unit, range, choices) of a field path (rings as <name>)."""
    tp, parts = Case, generic.split(".")
    for i, part in enumerate(parts):
        if part == "<name>":
            continue
        f = {x.name: x for x in dataclasses.fields(tp)}[part]
        hint = typing.get_type_hints(tp)[part]
        if typing.get_origin(hint) is dict:
            hint = typing.get_args(hint)[1]
        if i == len(parts) - 1:
            return dict(f.metadata)
        tp = hint
    raise AssertionError(generic)


def results(res, i: int) -> dict:
    """Every array and status of case i of a model result (gas; lube and oil if run)."""
    out = {"status": res.gas.status[i]}
    for part in (res.gas, res.lube, res.oil):
        if part is None:
            continue
        for name, value in vars(part).items():
            if isinstance(value, np.ndarray) and value.ndim and value.shape[0] == len(res.cases):
                out[f"{type(part).__name__}.{name}"] = value[i]
    return out


def same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] if isinstance(a[k], str) else np.array_equal(a[k], b[k], equal_nan=True)
        for k in a)


def run_variants(case_file, physics: str, paths: list[str]):
    base_sets = [f"numerics.physics={physics}"] + TWO_CYCLES
    (base,) = resolve_cases(case_file, base_sets)
    cases = [base] + [resolve_cases(case_file, base_sets + [changed(base, p)])[0]
                      for p in paths]
    res = run_model(cases)
    return [results(res, i) for i in range(len(cases))]


def test_every_declared_path_names_fields():
    leaves = {row[0] for row in field_reference()}
    for key in FIELD_PHYSICS:
        assert any(p == key or p.startswith(key + ".") for p in leaves), key


def test_fields_unused_by_the_gas_flow_leave_it_bit_identical(case_file):
    unused = [p for p in leaf_paths() if "gas_flow" not in field_physics(p)]
    assert len(unused) > 30 and "rings.CR.crown_height" in unused
    out = run_variants(case_file, "gas_flow", unused + GAS_READS)
    base, rest = out[0], out[1:]
    for path, got in zip(unused, rest):
        assert same(got, base), f"{path} changes the gas flow but is declared unused"
    for path, got in zip(GAS_READS, rest[len(unused):]):
        assert "gas_flow" in field_physics(path)
        assert not same(got, base), f"{path} is declared read but changes nothing"


def test_ring_pack_fields_change_the_coupled_results(case_file):
    nothing = [p for p in leaf_paths() if not field_physics(p)]
    assert nothing == ["engine.compression_ratio", "liner.material.density"]
    out = run_variants(case_file, "ring_pack", PACK_READS + nothing)
    base, rest = out[0], out[1:]
    for path, got in zip(PACK_READS, rest):
        assert field_physics(path) == {"ring_pack"}
        assert not same(got, base), f"{path} is declared read but changes nothing"
    for path, got in zip(nothing, rest[len(PACK_READS):]):
        assert same(got, base), f"{path} changes the ring pack but is declared unused"


def test_table_paths_take_the_physics_of_their_fields():
    assert field_physics("oil") == {"ring_pack"}
    assert field_physics("rings.SR.surface") == {"ring_pack"}
    assert field_physics("rings.SR.material") == {"gas_flow", "ring_pack"}   # density
    assert field_physics("rings") == {"gas_flow", "ring_pack"}


def test_check_unused_takes_cases_or_case_file_data(case_file):
    data, _ = ea111_sections()                      # gas flow
    with pytest.raises(InputError) as exc:
        check_unused(data, {"rings.CR.crown_height": 2.0e-6})
    assert exc.value.field == "rings.CR.crown_height"
    assert 'numerics.physics = "gas_flow" (used by "ring_pack")' in exc.value.reason
    cases = resolve_cases(case_file, ["numerics.physics=ring_pack"])
    assert check_unused(cases, ["rings.CR.crown_height=2e-6"]) == []
    warned = check_unused(data, ["oil=0W20", "rings.CR.end_gap=3e-4"], allow_unused=True)
    assert len(warned) == 1 and warned[0].startswith("--set: oil = '0W20': not read by")
    # an override of the physics itself selects it, in the data or among the overrides
    assert check_unused(data, {"numerics.physics": "ring_pack", "oil": "0W20"}) == []
    data["numerics"]["physics"] = "ring_pack"
    assert check_unused(data, ["oil=0W20"]) == []


def _cli(capsys, argv):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_refuses_an_unused_set_in_one_line(case_file, capsys):
    argv = ["check", str(case_file), "--set", "rings.CR.crown_height=2e-06"]
    code, out, err = _cli(capsys, argv)
    assert code == 2 and out == ""
    assert err == ('ringsim: error: --set: rings.CR.crown_height = 2e-06: not read by '
                   'numerics.physics = "gas_flow" (used by "ring_pack"); --allow-unused '
                   'accepts it\n')
    code, out, err = _cli(capsys, argv + ["--allow-unused"])
    assert code == 0 and "1 case(s)" in out
    assert err.count("\n") == 1 and err.startswith("ringsim: warning: --set: rings.CR."
                                                   "crown_height = 2e-06: not read by")
    # the same field is read once the --set selects the coupled pack
    code, _, err = _cli(capsys, argv + ["--set", "numerics.physics=ring_pack"])
    assert code == 0 and err == ""


def test_study_refuses_an_unused_parameter(case_file, capsys):
    study = case_file.parent / "unused_study.toml"
    study.write_text(textwrap.dedent(f"""\
        base = "{case_file.name}"
        operating_points = ["{POINT}"]
        [design]
        kind = "grid"
        [parameters."rings.CR.end_gap"]
        values = [0.25e-3, 0.35e-3]
        [parameters."oil.vogel_b"]
        values = [700.0, 750.0]
        """))
    code, out, err = _cli(capsys, ["check", str(study)])
    assert code == 2 and out == ""
    assert err == (f'ringsim: error: {study}: parameters."oil.vogel_b" = [700.0, 750.0]: '
                   'not read by numerics.physics = "gas_flow" (used by "ring_pack"); '
                   '--allow-unused accepts it\n')
    code, _, err = _cli(capsys, ["study", str(study), "-o", str(study.parent / "s.h5"),
                                 "-q"])
    assert code == 2 and "oil.vogel_b" in err and not (study.parent / "s.h5").exists()
    code, out, err = _cli(capsys, ["check", str(study), "--allow-unused"])
    assert code == 0 and err.startswith("ringsim: warning: ") and err.count("\n") == 1
