"""ringsim plot on run and study stores (synthetic schema-3 stores, tests/plot_helpers.py):
files written per format, --compare, the measured CSV, skipped plots, display units,
bad stores."""
from __future__ import annotations

import h5py
import numpy as np
import pytest
import xarray as xr

from plot_helpers import ROOT, write_run_store, write_study_store
from ringsim_ti import cli
from ringsim_ti.plots_style import display_unit

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}
RUN_FILES = ["pressures_flows_2500rpm_100", "pressures_flows_3500rpm_50", "blowby_vs_speed",
             "overlay_100pct", "lubrication_5000rpm_100", "ring_state_2500rpm_100",
             "fmep_100pct", "fmep_50pct", "oil_consumption_3500rpm_100", "loc_100pct"]
STUDY_FILES = ["hist_blowby", "hist_fmep_CR", "hist_parameters", "scatter_blowby",
               "scatter_moft_min_CR"]


def _plot(capsys, argv):
    code = cli.main(["plot", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _assert_files(d, stems, fmt):
    for stem in stems:
        path = d / f"{stem}.{fmt}"
        assert path.is_file(), path
        head = path.read_bytes()[:5]
        assert head.startswith(MAGIC[fmt]) and path.stat().st_size > 2000, path


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_run_store_writes_every_plot(capsys, tmp_path, fmt):
    store = write_run_store(tmp_path / "run.h5")
    code, out, err = _plot(capsys, [str(store), "-o", str(tmp_path / "p"), "--format", fmt])
    assert code == 0, err
    _assert_files(tmp_path / "p", RUN_FILES, fmt)
    assert err == ""          # a ring-pack store: nothing skipped
    assert len(out.split()) == len(list((tmp_path / "p").iterdir()))


@pytest.mark.parametrize("fmt", ["png", "pdf"])
def test_study_stores_write_their_plots(capsys, tmp_path, fmt):
    designs = (("saltelli", ["sobol_blowby", "sobol_fmep_CR"]),
               ("latin_hypercube", []),
               ("grid", ["heatmap_blowby_rings.CR.end_gap_rings.CR.tangential_force"]))
    # every design in png; the vector format on one design (the run-store test covers
    # svg and pdf of every run plot; a pdf of each design cost 16 s of the suite)
    for design, extra in designs if fmt == "png" else designs[:1]:
        store = write_study_store(tmp_path / f"{design}.h5", design)
        d = tmp_path / design
        code, out, err = _plot(capsys, [str(store), "-o", str(d), "--format", fmt])
        assert code == 0, err
        _assert_files(d, STUDY_FILES + extra, fmt)
        if design != "saltelli":
            assert "skipped sobol_*" in err and not list(d.glob("sobol_*"))
        if design != "grid":
            assert "skipped heatmap_*" in err and not list(d.glob("heatmap_*"))


def test_compare_writes_scalars_and_traces(capsys, tmp_path):
    a = write_run_store(tmp_path / "base.h5")
    b = write_run_store(tmp_path / "variant.h5", scale=1.1)
    code, out, err = _plot(capsys, [str(a), "--compare", str(b), "-o", str(tmp_path / "p")])
    assert code == 0, err
    _assert_files(tmp_path / "p", ["compare_scalars", "compare_traces_2500rpm_100",
                                   "compare_traces_3500rpm_50"], "png")
    # the comparison only (the baseline's own plots come from a plain `ringsim plot`)
    assert all(f.name.startswith("compare_") for f in (tmp_path / "p").iterdir())


def test_compare_against_a_study_store_is_an_input_error(capsys, tmp_path):
    a = write_run_store(tmp_path / "base.h5")
    s = write_study_store(tmp_path / "s.h5")
    code, out, err = _plot(capsys, [str(a), "--compare", str(s), "-o", str(tmp_path / "p")])
    assert code == 2 and len(err.strip().splitlines()) == 1 and "s.h5" in err


def test_measured_csv_holds_thesis_table_5():
    from ringsim_ti.plots_measured import read_measured

    m = read_measured(ROOT / "cases" / "ea111" / "measured_blowby.csv")
    table5 = {0.50: [4.414, 3.918, 2.583, 2.729, 3.207, 2.106],      # l/min, thesis Table 5
              0.75: [8.089, 6.241, 6.102, 5.993, 5.256, 3.484],
              1.00: [12.204, 9.763, 10.548, 10.166, 8.287, 5.593]}
    for load, values in table5.items():
        rows = m.at_load(load)
        assert list(m.speed[rows]) == [2500, 3000, 3500, 4000, 4500, 5000]
        assert list(m.blowby[rows]) == values
    assert np.all(m.accuracy == 2.25) and m.speed.size == 18


def test_measured_csv_is_found_next_to_the_case_file(tmp_path):
    from ringsim_ti.plots_measured import find_measured

    store = write_run_store(tmp_path / "run.h5")     # case_file: cases/ea111/engine_map.toml
    with xr.open_dataset(store, engine="h5netcdf") as ds:
        m = find_measured(ds, store, None)
    assert m is not None and m.path == ROOT / "cases" / "ea111" / "measured_blowby.csv"


def test_bad_measured_csv_is_one_line_error(capsys, tmp_path):
    store = write_run_store(tmp_path / "run.h5")
    csv = tmp_path / "m.csv"
    csv.write_text("# test\nspeed_rpm,blowby_l_per_min\n2500,4.4\n")
    code, out, err = _plot(capsys, [str(store), "--measured", str(csv), "-o", str(tmp_path / "p")])
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "m.csv" in err and "load_percent" in err


def test_gas_flow_store_skips_ring_pack_plots_and_says_why(capsys, tmp_path):
    store = write_run_store(tmp_path / "gas.h5", ring_pack=False)
    code, out, err = _plot(capsys, [str(store), "-o", str(tmp_path / "p")])
    assert code == 0, err
    d = tmp_path / "p"
    _assert_files(d, ["pressures_flows_2500rpm_100", "blowby_vs_speed", "ring_state_2500rpm_100"],
                  "png")
    for stem in ("lubrication_", "fmep_", "loc_", "oil_consumption_"):
        assert not list(d.glob(f"{stem}*")), stem
    lines = err.strip().splitlines()
    for plot in ("lubrication_*", "fmep_*pct", "oil_consumption_*"):
        line = [ln for ln in lines if f"skipped {plot}" in ln]
        assert len(line) == 1 and "not in the store" in line[0], (plot, err)


def test_cylinder_band_lies_under_the_thin_volume_lines(tmp_path):
    from ringsim_ti.plots_run import _pressures
    from ringsim_ti.plots_style import figure

    store = write_run_store(tmp_path / "run.h5")
    with xr.open_dataset(store, engine="h5netcdf") as ds:
        ax = figure(4, 3).subplots()
        _pressures(ax, ds, 0)
    cyl, *volumes = ax.get_lines()
    assert cyl.get_label() == "cylinder" and ax.get_yscale() == "log" and volumes
    # both visible where behind_CR equals the cylinder: a wide band under thin lines
    assert cyl.get_zorder() < min(ln.get_zorder() for ln in volumes)
    assert cyl.get_linewidth() >= 3 * max(ln.get_linewidth() for ln in volumes)


def test_plots_accept_the_multiindex_view(tmp_path):
    from ringsim_ti.plots_data import flat, run_cases

    store = write_run_store(tmp_path / "run.h5")
    with xr.open_dataset(store, engine="h5netcdf") as ds:
        multi = ds.set_index(case=["engine_speed", "load"])
        cases = run_cases(flat(multi))
    assert list(cases.speed) == [2500, 3500, 5000, 3500] and list(cases.load) == [1, 1, 1, 0.5]


def test_histogram_median_is_the_store_median(tmp_path):
    import subprocess
    import sys

    store = write_study_store(tmp_path / "s.h5", "latin_hypercube")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "study_histograms.py"), str(store),
                        "--output", "blowby", "-o", str(tmp_path / "p")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with h5py.File(store) as f:
        y = f["blowby"][()][f["operating_point"].asstr()[()] == "5000rpm_100%"]
    p50 = float(r.stdout.split("(5000rpm_100%): ")[1].split("P50 = ")[1].split()[0])
    assert p50 == pytest.approx(np.median(y), rel=1e-5)


@pytest.mark.parametrize("unit, value, factor, shown", [
    ("m", 1.2e-3, 1e3, "mm"), ("m", 0.3e-3, 1e3, "mm"), ("m", 3e-6, 1e6, "um"),
    ("m", 0.6e-6, 1e6, "um"), ("m", 5e-9, 1e9, "nm"), ("Pa", 65e3, 1e-3, "kPa"),
    ("Pa", 2.5e5, 1e-5, "bar"), ("N", 12.0, 1.0, "N"), ("N", 0.5, 1e3, "mN"),
    ("kg/s", 2e-4, 1e3, "g/s"), ("l/min", 4.4, 1.0, "l/min")])
def test_display_unit(unit, value, factor, shown):
    assert display_unit(unit, [value, -0.5 * value, np.nan]) == (factor, shown)


def test_foreign_and_unreadable_stores_are_one_line_errors(capsys, tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3.0)
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5\n")
    for path, frag in ((other, "not a ringsim store"), (text, "not a readable HDF5 file"),
                       (tmp_path / "none.h5", "store not found")):
        code, out, err = _plot(capsys, [str(path), "-o", str(tmp_path / "p")])
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and "Traceback" not in err
        assert lines[0].startswith("ringsim: error: ") and path.name in lines[0] and frag in lines[0]
    assert not (tmp_path / "p").exists()
