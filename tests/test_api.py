"""The Python API (ringsim_ti.load_cases / run / study / open_store) and the one store
schema: the API gives the CLI's numbers and errors; run and study stores read alike."""
import dataclasses

import h5py
import numpy as np
import pytest

import ringsim_ti as rs
from ringsim_ti.cli import main
from ringsim_ti.errors import InputError

from helpers import ea111_sections, write_case

PROVENANCE = {"created", "history", "command_line", "case_file", "case_file_toml",
              "set_overrides"}


@pytest.fixture(scope="module")
def two_points(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("api")
    sections, ops = ea111_sections()
    sections["numerics"]["physics"] = "gas_flow"
    return write_case(tmp, sections, ops[-2:])


def _cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_numpy_overrides_give_the_cases_of_the_cli_sets(two_points):
    typed = rs.load_cases(two_points, overrides={"rings.CR.end_gap": np.float64(0.35e-3),
                                                 "numerics.max_cycles": np.int64(7),
                                                 "numerics.physics": "gas_flow"})
    from ringsim_ti.case import resolve_cases
    texts = resolve_cases(two_points, ["rings.CR.end_gap=0.35e-3", "numerics.max_cycles=7",
                                       "numerics.physics=gas_flow"])
    assert typed == texts
    assert typed[0].rings["CR"].end_gap == 0.35e-3 and typed[0].numerics.max_cycles == 7


def test_invalid_override_raises_the_cli_message(capsys, two_points, tmp_path):
    with pytest.raises(InputError) as exc:
        rs.load_cases(two_points, overrides={"rings.CR.end_gap": np.float64(-1e-3)})
    code, _, err = _cli(capsys, ["run", str(two_points), "--set", "rings.CR.end_gap=-0.001",
                                 "-o", str(tmp_path / "x.h5")])
    assert code == 2
    assert err.strip() == f"ringsim: error: {exc.value.message()}"
    assert "rings.CR.end_gap" in err and "-0.001" in err


def test_a_case_changed_in_python_is_validated(two_points):
    c = rs.load_cases(two_points)[0]
    bad = dataclasses.replace(c, rings={**c.rings, "CR": dataclasses.replace(
        c.rings["CR"], end_gap=-1.0)})
    with pytest.raises(InputError, match="rings.CR.end_gap = -1.0: out of range"):
        rs.run([bad])
    with pytest.raises(InputError, match="expected a non-empty list of cases"):
        rs.run([])


def test_run_returns_the_numbers_and_schema_of_the_cli_store(capsys, two_points, tmp_path):
    out = tmp_path / "cli.h5"
    code, _, err = _cli(capsys, ["run", str(two_points), "-o", str(out), "-q"])
    assert code == 0, err
    api = rs.run(rs.load_cases(two_points))
    with rs.open_store(out) as cli:
        assert set(api.variables) == set(cli.variables)
        for name in cli.variables:
            assert api[name].dims == cli[name].dims, name
            assert api[name].attrs.keys() == cli[name].attrs.keys(), name
            for key, value in cli[name].attrs.items():
                np.testing.assert_array_equal(api[name].attrs[key], value, err_msg=name)
            np.testing.assert_array_equal(api[name].values, cli[name].values, err_msg=name)
        assert {k for k in cli.attrs if cli.attrs[k] != api.attrs.get(k)} <= PROVENANCE
    assert api.attrs["command_line"] == "python: ringsim_ti.run()"


def test_run_store_is_cf_with_case_coordinates_and_flags(two_points):
    ds = rs.run(two_points)          # a path: load_cases inside
    assert ds.attrs["Conventions"] == "CF-1.8" and ds.attrs["store_version"] == 3
    assert ds.attrs["store_kind"] == "run" and ds.attrs["arch"] == "cpu"
    assert ds.attrs["taichi_version"].count(".") == 2
    # case indexed by (engine_speed, load): a speed x load table in one call
    table = ds["blowby"].unstack("case")
    assert table.dims == ("engine_speed", "load") and table.shape == (1, 2)
    assert ds.status.attrs["flag_meanings"].split()[0] == "ok"
    assert list(ds.status.values) == [0, 0] and list(ds.status_reason.values) == ["ok", "ok"]
    flank = ds.ring_flank.values
    assert flank.dtype == np.float64 and np.isnan(flank[:, -1]).all()       # the oil ring
    assert np.all(np.abs(flank[:, :-1]) <= 1.0)
    # blended values are kept (an int8 store read them as 0)
    assert np.any((np.abs(flank[:, :-1]) > 0.01) & (np.abs(flank[:, :-1]) < 0.99))
    s = ds["piston_position"].values
    stroke = rs.load_cases(two_points)[0].engine.stroke
    assert s.min() == pytest.approx(0.0, abs=1e-12) and s.max() == pytest.approx(stroke, rel=1e-9)


def test_raw_file_decodes_coordinates_and_keeps_bookkeeping_out(tmp_path):
    import xarray as xr

    sections, ops = ea111_sections()
    sections["numerics"]["physics"] = "gas_flow"
    write_case(tmp_path, sections, ops[-2:], name="base.toml")
    study = tmp_path / "s.toml"
    study.write_text('base = "base.toml"\noperating_points = ["5000rpm_75%", "5000rpm_100%"]\n'
                     '[design]\nkind = "latin_hypercube"\nsamples = 3\nseed = 1\n'
                     '[parameters."rings.CR.end_gap"]\ndistribution = "uniform"\n'
                     'lower = 0.2e-3\nupper = 0.4e-3\n')
    ds = rs.study(study, output=tmp_path / "s.h5")
    raw = xr.open_dataset(tmp_path / "s.h5", engine="h5netcdf")
    assert {"case_name", "engine_speed", "load", "sample", "operating_point"} <= set(raw.coords)
    assert not any(n.startswith("chunk") for n in raw.variables)
    with h5py.File(tmp_path / "s.h5", "r") as f:
        assert f["bookkeeping/chunk_done"][()].all()
    raw.close()
    # sample x operating point: sel by point name, unstack to a table
    one = ds.sel(operating_point="5000rpm_100%")
    assert one.sizes["sample"] == 3
    assert ds["blowby"].unstack("case").dims == ("sample", "operating_point")
    p = ds["rings.CR.end_gap"]
    assert p.attrs["units"] == "m" and p.attrs["study_parameter"] == 1
    assert np.all((p.values >= 0.2e-3) & (p.values <= 0.4e-3))
    assert ds["spearman"].dims == ("point", "output", "parameter")
    # the study's outputs are the run store's, same names and dims
    run = rs.run(tmp_path / "base.toml", overrides={"rings.CR.end_gap": float(p.values[0])})
    for name in ("blowby", "p_interring_max", "converged", "status", "cycles"):
        assert ds[name].dims == run[name].dims, name
        assert ds[name].attrs["units"] == run[name].attrs["units"], name
    # sample 0 is the case `run` gives with its parameter value (gas flow: no warm start)
    first = ds.sel(sample=0)
    assert list(first["operating_point"].values) == list(run["case_name"].values)
    np.testing.assert_array_equal(first["blowby"].values, run["blowby"].values)
    # the nominal group is the base case run alone, value for value
    nominal = rs.open_store(tmp_path / "s.h5", group="nominal")
    base = rs.run(tmp_path / "base.toml")
    assert list(nominal["case_name"].values) == ["5000rpm_75%", "5000rpm_100%"]
    for name in ("blowby", "p_interring", "p_interring_max", "mdot_blowby"):
        np.testing.assert_array_equal(nominal[name].values, base[name].values, err_msg=name)
    with pytest.raises(InputError, match="group = 'nope': not in the store"):
        rs.open_store(tmp_path / "s.h5", group="nope")
    # ringsim plot reads the real study store (its tests use synthetic ones)
    assert main(["plot", str(tmp_path / "s.h5"), "-o", str(tmp_path / "plots")]) == 0
    for name in ("hist_blowby.png", "scatter_blowby.png", "hist_parameters.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 5000, name
    from ringsim_ti.plots_study import StudyView
    with rs.open_store(tmp_path / "s.h5") as st:
        view = StudyView(st.reset_index("case"), str(tmp_path / "s.h5"))
        y, _ = view.output("blowby")
        value, what = view.nominal("blowby", y, "5000rpm_100%")
    assert what == "nominal case" and value == float(base["blowby"].values[1])


def test_open_store_refuses_other_versions_and_foreign_files(tmp_path, two_points):
    ds = rs.run(two_points)
    assert ds.attrs["store_version"] == 3
    newer = tmp_path / "newer.h5"
    with h5py.File(newer, "w") as f:
        f.attrs["store_version"] = 4
    with pytest.raises(InputError, match="store_version = 4: written by a newer ringsim-ti"):
        rs.open_store(newer)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(InputError, match="store_version = '<missing>'"):
        rs.open_store(foreign)
    text = tmp_path / "t.h5"
    text.write_text("hello")
    with pytest.raises(InputError, match="not an HDF5 file"):
        rs.open_store(text)


def test_an_unused_override_is_the_cli_error_or_a_warning(capsys, two_points, tmp_path):
    over = {"rings.CR.crown_height": np.float64(2.0e-6)}    # the gas flow does not read it
    with pytest.raises(InputError) as exc:
        rs.load_cases(two_points, overrides=over)
    code, _, err = _cli(capsys, ["run", str(two_points), "--set",
                                 "rings.CR.crown_height=2e-06", "-o", str(tmp_path / "x.h5")])
    assert code == 2 and err.strip() == f"ringsim: error: {exc.value.message()}"
    assert 'not read by numerics.physics = "gas_flow" (used by "ring_pack")' in err
    with pytest.warns(UserWarning, match="accepted"):
        cases = rs.load_cases(two_points, overrides=over, allow_unused=True)
    assert cases[0].rings["CR"].crown_height == 2.0e-6
