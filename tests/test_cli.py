"""The ringsim command: bad input gives one line and exit 2 with no output file;
a run writes a store that xarray and h5py read."""
import subprocess
import sys

import h5py
import numpy as np

from ringsim_ti.cli import main

from helpers import EA111, ea111_sections, write_case


def _run_cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _assert_input_error(capsys, argv, *fragments, out_file=None):
    code, out, err = _run_cli(capsys, argv)
    assert code == 2, (out, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("ringsim: error: ")
    assert "Traceback" not in err
    for frag in fragments:
        assert frag in lines[0], lines[0]
    if out_file is not None:
        assert not out_file.exists()
        assert not list(out_file.parent.glob(f".{out_file.name}.tmp-*"))
    return lines[0]


def test_check_prints_a_one_screen_summary(capsys):
    code, out, err = _run_cli(capsys, ["check", str(EA111), "--set", "oil=0W30"])
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == f"# {EA111}: 24 case(s), all valid"
    assert len(lines) <= 45 and max(map(len, lines)) <= 120
    assert lines[1].startswith("physics: ring_pack (")
    assert "5000rpm_75%          5000        75  traces/p_cyl_5000_75.csv" in lines
    # the hot end gaps follow each point's temperatures (tests/test_thermal_geometry.py)
    assert "  CR: compression, height 1.2 mm, end gap 0.281-0.4249 mm, face Sq 0.44 um" in lines
    assert any(ln.startswith("oil: 0W30 (") for ln in lines)
    assert any(ln.startswith("numerics: crank_step 1 deg, cycle_tolerance 0.001") for ln in lines)


def test_check_full_and_one_case_print_resolved_toml(capsys):
    code, out, _ = _run_cli(capsys, ["check", str(EA111), "--set", "oil=0W30", "--full"])
    assert code == 0 and "24 case(s), all valid" in out
    assert out.count('name = "0W30"') == 24 and out.count("[case.") > 24
    code, out, _ = _run_cli(capsys, ["check", str(EA111), "--case", "3000rpm_50%"])
    assert code == 0 and out.startswith('[case."3000rpm_50%".engine]')
    assert "speed = 3000.0" in out and "2500rpm" not in out
    line = _assert_input_error(capsys, ["check", str(EA111), "--case", "3000rpm"],
                               "--case = '3000rpm': no such case", "3000rpm_50%")
    assert "one of 2500rpm_25%, 2500rpm_50%" in line


def test_check_validates_a_study_file_and_its_base(capsys, tmp_path):
    study = EA111.parent / "tolerance_study.toml"
    code, out, err = _run_cli(capsys, ["check", str(study)])
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == f"# {study}: study of 32 sample(s) x 1 point(s) of engine_map.toml, all valid"
    assert max(map(len, lines)) <= 120 and len(lines) <= 30
    row = next(ln for ln in lines if ln.startswith("rings.CR.end_gap "))
    assert row.split()[1:4] == ["m", "0.0003", "0.0002075"]      # unit, nominal, band low
    assert "tolerance +/- 0.0001" in row
    assert any(ln.startswith("chunking: 1 chunk(s) of up to 32 sample(s); about ") for ln in lines)
    code, full, _ = _run_cli(capsys, ["check", str(study), "--full"])
    assert code == 0 and full.startswith(out) and '[case."2500rpm_100%".engine]' in full
    # a typo in the study file, and --set or --case (which a study does not take), are
    # input errors
    bad = tmp_path / "bad_study.toml"
    bad.write_text(study.read_text().replace("[design]", "[desing]"), encoding="utf-8")
    (tmp_path / "engine_map.toml").write_text(EA111.read_text(), encoding="utf-8")
    (tmp_path / "traces").symlink_to(EA111.parent / "traces")
    _assert_input_error(capsys, ["check", str(bad)], "bad_study.toml", "desing", "unknown key")
    _assert_input_error(capsys, ["check", str(study), "--set", "oil=0W20"], "--set",
                        "not for a study file")
    _assert_input_error(capsys, ["check", str(study), "--case", "x"], "--case",
                        "not for a study file")


def test_missing_case_file(capsys, tmp_path):
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(tmp_path / "none.toml"), "-o", str(out)],
                        "none.toml", "file not found", out_file=out)


def test_toml_syntax_error(capsys, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("engine = {bore = }\n")
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(p), "-o", str(out)], "bad.toml", "TOML syntax",
                        out_file=out)


def test_missing_field_unknown_field_and_type(capsys, tmp_path):
    sections, ops = ea111_sections()
    del sections["rings"]["SR"]["tangential_force"]
    p = write_case(tmp_path, sections, ops[-1:])
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(p), "-o", str(out)],
                        "rings.SR.tangential_force", "required field is missing", out_file=out)
    _assert_input_error(capsys, ["check", str(EA111), "--set", "liner.colour=1"],
                        "--set", "liner.colour", "unknown field")
    _assert_input_error(capsys, ["check", str(EA111), "--set", "engine.bore=\"wide\""],
                        "engine.bore = 'wide'", "expected a number")


def test_non_positive_length_and_land_diameter(capsys):
    _assert_input_error(capsys, ["check", str(EA111), "--set", "rings.CR.height=-1e-3"],
                        "rings.CR.height = -0.001", "out of range", "allowed [0.0001, 0.01] m")
    _assert_input_error(capsys, ["check", str(EA111), "--set",
                                 "piston.land_diameter=[0.0770, 0.0759, 0.0759]"],
                        "piston.land_diameter[0]", "below the bore")


def _trace_case(tmp_path, trace_text):
    sections, ops = ea111_sections()
    op = dict(ops[-1])
    op["p_cyl"] = "trace.csv"
    p = write_case(tmp_path, sections, [op], copy_traces=False)
    (tmp_path / "trace.csv").write_text(trace_text)
    return p


def _good_trace_rows():
    phi = np.arange(0, 720, 1.0)
    p = 1e5 + 40e5 * np.exp(-((phi - 370) / 25) ** 2)
    return phi, p


def test_trace_with_nan(capsys, tmp_path):
    phi, p = _good_trace_rows()
    rows = [f"{a},{b}" for a, b in zip(phi, p)]
    rows[100] = "100.0,nan"
    case = _trace_case(tmp_path, "crank_angle_deg,p_cyl_Pa\n" + "\n".join(rows))
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(case), "-o", str(out)], "trace.csv",
                        "p_cyl_Pa[row 101]", "not a finite number", out_file=out)


def test_trace_non_monotonic(capsys, tmp_path):
    phi, p = _good_trace_rows()
    phi[50] = phi[48]
    rows = [f"{a},{b}" for a, b in zip(phi, p)]
    case = _trace_case(tmp_path, "crank_angle_deg,p_cyl_Pa\n" + "\n".join(rows))
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(case), "-o", str(out)], "trace.csv",
                        "crank_angle_deg[row 51]", "not increasing", out_file=out)


def test_trace_unreadable(capsys, tmp_path):
    case = _trace_case(tmp_path, "")
    (tmp_path / "trace.csv").write_bytes(b"\xff\xfe\x00garbage\x81")
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(case), "-o", str(out)], "trace.csv", "unreadable",
                        out_file=out)


def test_trace_missing(capsys, tmp_path):
    case = _trace_case(tmp_path, "")
    (tmp_path / "trace.csv").unlink()
    out = tmp_path / "o.h5"
    _assert_input_error(capsys, ["run", str(case), "-o", str(out)], "operating.p_cyl",
                        "trace file not found", out_file=out)


def test_run_writes_store_that_xarray_opens(capsys, tmp_path):
    import xarray as xr  # in the [test] extra
    sections, ops = ea111_sections()
    p = write_case(tmp_path, sections, ops[-2:])
    out = tmp_path / "res.h5"
    code, stdout, err = _run_cli(capsys, ["run", str(p), "-o", str(out), "-q"])
    assert code == 0, err
    assert "blow-by [l/min]" in stdout and "5000rpm_100%" in stdout
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.sizes["case"] == 2 and ds.sizes["crank_angle"] == 720
    assert list(ds["volume"].values) == ["behind_CR", "second_land", "behind_SR"]
    for name in ("engine_speed", "load", "p_cyl", "p_interring", "mdot_blowby",
                 "mdot_blowback", "blowby", "cycles", "converged", "status", "piston_position"):
        assert "units" in ds[name].attrs, name
    assert ds["p_interring"].dims == ("case", "volume", "crank_angle")
    assert ds["blowby"].attrs["units"] == "l/min"
    assert list(ds["status"].values) == [0, 0] and list(ds["status_reason"].values) == ["ok"] * 2
    assert "resolved_cases_toml" in ds.attrs and "[engine]" in ds.attrs["case_file_toml"]
    ds.close()
    with h5py.File(out, "r") as f:
        assert f["converged"].dtype.kind == "i"
        assert f["p_cyl"].attrs["units"] == "Pa"
    plots = tmp_path / "plots"
    code, stdout, err = _run_cli(capsys, ["plot", str(out), "-o", str(plots)])
    assert code == 0, err
    assert (plots / "blowby_vs_speed.png").stat().st_size > 1000


def test_plot_of_foreign_store_names_missing_variable(capsys, tmp_path):
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f["crank_angle"] = np.arange(3.0)
    _assert_input_error(capsys, ["plot", str(p), "-o", str(tmp_path / "pl")], "other.h5",
                        "volume", "not in the store")


def test_console_script_exit_code_without_traceback(tmp_path):
    r = subprocess.run([sys.executable, "-m", "ringsim_ti.cli", "check", str(tmp_path / "x.toml")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("ringsim: error:") and "Traceback" not in r.stderr


def test_ring_pack_run_stores_lubrication_results(capsys, tmp_path):
    import xarray as xr  # in the [test] extra

    sections, ops = ea111_sections()
    p = write_case(tmp_path, sections, ops[-1:])
    out = tmp_path / "rp.h5"
    code, stdout, err = _run_cli(capsys, ["run", str(p), "-o", str(out), "-q",
                                          "--set", "numerics.physics=ring_pack",
                                          "--set", "numerics.max_cycles=2",
                                          "--set", "numerics.cycle_tolerance=0.1"])
    assert code in (0, 1), err          # 1: the case may not be periodic in 2 cycles
    assert "CR HD/CT/tot [kPa]" in stdout and "pack [kPa]" in stdout
    assert max(map(len, stdout.splitlines())) <= 120
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert list(ds["ring"].values) == ["CR", "SR", "OCR"]
    for name, unit in (("moft", "m"), ("f_friction_hd", "N"), ("f_friction_ct", "N"),
                       ("f_hd", "N"), ("f_ct", "N"), ("f_gas", "N"), ("x_inlet", "m"),
                       ("x_outlet", "m"), ("oil_film_left", "m"), ("fmep_hd", "Pa"),
                       ("fmep_ct", "Pa"), ("fmep", "Pa")):
        assert ds[name].attrs["units"] == unit, name
    assert ds["moft"].dims == ("case", "ring", "crank_angle")
    assert ds["fmep"].dims == ("case", "ring")
    np.testing.assert_allclose(ds["fmep"].values, ds["fmep_hd"].values + ds["fmep_ct"].values)
    assert "LOC evaporation [g/h]" in stdout and "LOC total [g/h]" in stdout
    for name, unit in (("mdot_evaporation", "kg/s"), ("mdot_blowback_oil", "kg/s"),
                       ("mdot_throwoff", "kg/s"), ("mdot_top_land", "kg/s")):
        assert ds[name].attrs["units"] == unit and ds[name].dims == ("case", "crank_angle")
    for name in ("loc_evaporation", "loc_blowback", "loc_throwoff", "loc_top_land",
                 "loc_total"):
        assert ds[name].attrs["units"] == "g/h" and ds[name].dims == ("case",)
    np.testing.assert_allclose(ds["loc_total"].values, ds["loc_evaporation"].values
                               + ds["loc_blowback"].values + ds["loc_throwoff"].values
                               + ds["loc_top_land"].values)
    # the oil balance of the cycle closes to round-off
    terms = ("supplied", "drained", "thrown_off", "top_land", "evaporated", "blown_back",
             "held_change", "residual", "through")
    for name in terms:
        assert ds[f"oil_balance_{name}"].attrs["units"] == "g/h"
    b = {name: ds[f"oil_balance_{name}"].values for name in terms}
    np.testing.assert_allclose(b["supplied"] - b["drained"] - b["thrown_off"] - b["top_land"]
                               - b["evaporated"] - b["blown_back"] - b["held_change"],
                               b["residual"], rtol=0, atol=1e-9 * b["through"].max())
    assert ds["oil_balance_residual_relative"].values.max() < 1e-12
    assert "loc_oil_deficit" not in ds
    ds.close()
    plots = tmp_path / "plots"
    assert _run_cli(capsys, ["plot", str(out), "-o", str(plots)])[0] == 0
    assert list(plots.glob("lubrication_*.png")) and (plots / "fmep_100pct.png").exists()
    assert list(plots.glob("oil_consumption_*.png")) and (plots / "loc_100pct.png").exists()
