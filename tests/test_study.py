"""Studies end to end: a study case equals the same case run alone, store contract,
bad study files, grid designs, chunking, post-processing scripts."""
from __future__ import annotations

import dataclasses
import json
import re
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

from helpers import ea111_sections, write_case
from ringsim_ti import cli
from ringsim_ti.errors import InputError
from ringsim_ti.studies import (case_bytes, chunk_samples_for, load_study, main as study_main,
                              parse_bytes, run_study)
from study_helpers import sample_values

ROOT = Path(__file__).resolve().parents[1]
POINT = "2500rpm_100%"


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    """A one-point EA111 case file (2500 rpm, full load) in a temporary directory."""
    tmp = tmp_path_factory.mktemp("study_base")
    _, ops = ea111_sections()
    return write_case(tmp, ops=[o for o in ops if o["name"] == POINT])


def write_study(dir: Path, base: Path, body: str, name: str = "study.toml") -> Path:
    path = dir / name
    path.write_text(f'base = "{base}"\noperating_points = ["{POINT}"]\n'
                    + textwrap.dedent(body))
    return path


LHS = """
[design]
kind = "latin_hypercube"
samples = 5
seed = 42
[parameters."rings.CR.end_gap"]
distribution = "tolerance"
nominal = 0.30e-3
tolerance = 0.10e-3
sigma_fraction = 0.3333333333333333
[parameters."rings.SR.end_gap"]
distribution = "uniform"
lower = 0.35e-3
upper = 0.55e-3
[parameters."rings.CR.side_clearance"]
distribution = "normal"
mean = 50e-6
sigma = 8e-6
lower = 35e-6
upper = 65e-6
"""


@pytest.fixture(scope="module")
def lhs_store(base, tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("lhs")
    study = load_study(write_study(tmp, base, LHS))
    out = tmp / "study.h5"
    res = run_study(study, out, chunk_samples=2, traces=True)
    assert res.n_chunks == 3 and res.n_failed == 0
    return out


def test_sample_equals_the_case_run_alone(lhs_store, base, tmp_path, capsys):
    with h5py.File(lhs_store) as f:
        params, values = sample_values(f)
        k = 3                                   # second chunk, not its first case
        study = {n: f[n][k] for n in ("blowby", "p_interring", "mdot_blowby", "p_cyl",
                                      "mdot_blowback")}
        assert f["status_reason"].asstr()[k] == "ok" and f["status"][k] == 0
    args = ["run", str(base), "-o", str(tmp_path / "single.h5"), "-q"]
    for p, v in zip(params, values[k]):
        args += ["--set", f"{p}={float(v)!r}"]
    assert cli.main(args) == 0
    capsys.readouterr()
    with h5py.File(tmp_path / "single.h5") as f:
        for name, s in study.items():
            alone = f[name][0]
            np.testing.assert_allclose(s, alone, rtol=1e-12, atol=0, err_msg=name)
    # and it is not the base case: the sampled values made a difference
    with h5py.File(lhs_store) as f:
        assert np.ptp(f["blowby"][()]) > 1e-3 * f["blowby"][0]


def test_store_contract(lhs_store):
    ds = xr.open_dataset(lhs_store, engine="h5netcdf")
    assert ds.sizes["case"] == 5 and ds.sizes["parameter"] == 3
    assert list(ds["parameter"].values) == ["rings.CR.end_gap", "rings.SR.end_gap",
                                            "rings.CR.side_clearance"]
    assert [ds[p].attrs["units"] for p in ds["parameter"].values] == ["m", "m", "m"]
    assert all(ds[p].dims == ("case",) for p in ds["parameter"].values)
    assert ds["p_interring"].dims == ("case", "volume", "crank_angle")
    assert ds["spearman"].dims == ("point", "output", "parameter")
    assert "blowby" in list(ds["output"].values)
    assert "sobol_first" not in ds                      # not a saltelli design
    for name, var in ds.variables.items():       # every number has a unit; texts none
        assert ("units" in var.attrs) == (var.dtype.kind not in "OUS"), name
    assert ds["blowby"].attrs["units"] == "l/min"
    assert not any(n.startswith("chunk") for n in ds.variables)    # bookkeeping apart
    assert ds.attrs["complete"] == 1
    design = json.loads(ds.attrs["design"])
    assert design["kind"] == "latin_hypercube" and design["seed"] == 42
    dist = json.loads(ds.attrs["distributions"])
    assert dist["rings.CR.end_gap"]["distribution"] == "tolerance"
    assert set(ds["status"].values) == {0} and (ds["converged"].values == 1).all()
    assert set(ds["status_reason"].values) == {"ok"}
    assert ds["status"].attrs["flag_meanings"] == "ok not_periodic failed rejected not_run"
    assert ds.attrs["Conventions"] == "CF-1.8" and ds.attrs["store_kind"] == "study"
    assert list(ds["case_name"].values) == [POINT] * 5           # texts decode to str
    with h5py.File(lhs_store) as f:
        # crash safety: HDF5 chunks inside one study chunk (2 samples), uncompressed
        for name in ("blowby", "p_interring", "status", "rings.CR.end_gap", "converged"):
            assert f[name].maxshape[0] is None and f[name].compression is None, name
            assert 2 % f[name].chunks[0] == 0, name
        assert h5py.check_string_dtype(f["status_reason"].dtype).encoding == "utf-8"
        assert len(f["bookkeeping/chunk_sha256"][()]) == 3
    # the tolerance band holds: every CR gap within 0.3 +/- 0.1 mm
    v = ds["rings.CR.end_gap"].values
    assert ds["rings.CR.end_gap"].attrs["valid_min"] == pytest.approx(0.2e-3)
    assert (v >= 0.2e-3).all() and (v <= 0.4e-3).all()
    ds.close()


def test_stored_rank_correlations_match_scipy(lhs_store):
    from scipy.stats import spearmanr

    with h5py.File(lhs_store) as f:
        outputs = list(f["output"].asstr()[()])
        _, values = sample_values(f)
        for name, y in (("blowby", f["blowby"][()]),
                        ("p_interring_max[second_land]", f["p_interring_max"][:, 1])):
            for j in range(values.shape[1]):
                expected = spearmanr(values[:, j], y).statistic
                assert f["spearman"][0, outputs.index(name), j] == \
                    pytest.approx(expected, abs=1e-14)


def test_same_seed_bit_identical_other_chunking(lhs_store, base, tmp_path):
    study = load_study(write_study(tmp_path, base, LHS))
    out = tmp_path / "again.h5"
    run_study(study, out, chunk_samples=5)              # one batch instead of three
    with h5py.File(lhs_store) as a, h5py.File(out) as b:
        for name in ("rings.CR.end_gap", "blowby", "p_interring_max", "cycles", "spearman"):
            # NaN where an output is not modelled (the oil ring's leak paths: spearman NaN)
            assert np.array_equal(a[name][()], b[name][()], equal_nan=True), name


def test_grid_design_full_factorial(base, tmp_path):
    body = """
    [design]
    kind = "grid"
    levels = 3
    [parameters."liner.surface.sigma"]
    values = [0.2e-6, 0.5e-6]
    [parameters."rings.SR.end_gap"]
    distribution = "uniform"
    lower = 0.35e-3
    upper = 0.55e-3
    """
    # roughness is not read by the gas flow: refused unless allowed (then a warning)
    with pytest.raises(InputError, match="liner.surface.sigma.*--allow-unused"):
        load_study(write_study(tmp_path, base, body))
    study = load_study(write_study(tmp_path, base, body), allow_unused=True)
    assert len(study.warnings) == 1 and "liner.surface.sigma" in study.warnings[0]
    expected = [(s, g) for s in (0.2e-6, 0.5e-6) for g in (0.35e-3, 0.45e-3, 0.55e-3)]
    np.testing.assert_allclose(study.values, expected, rtol=1e-15)
    out = tmp_path / "grid.h5"
    run_study(study, out)
    with h5py.File(out) as f:
        bb = f["blowby"][()]
    # roughness does not enter the gas flow: equal rows for equal SR gaps
    assert np.array_equal(bb[:3], bb[3:])
    assert len(set(bb[:3])) == 3


def test_saltelli_study_writes_sobol_indices(base, tmp_path):
    body = """
    [design]
    kind = "saltelli"
    samples = 4
    seed = 1
    [parameters."rings.SR.end_gap"]
    distribution = "uniform"
    lower = 0.35e-3
    upper = 0.55e-3
    [parameters."rings.CR.crown_height"]
    distribution = "uniform"
    lower = 1.5e-6
    upper = 2.1e-6
    """
    study = load_study(write_study(tmp_path, base, body), allow_unused=True)
    assert study.n_samples == 4 * (2 + 2)
    out = tmp_path / "salt.h5"
    run_study(study, out)
    with h5py.File(out) as f:
        assert f["sobol_first"].shape == f["sobol_total"].shape == (1, len(f["output"]), 2)
        outputs = list(f["output"].asstr()[()])
        st = f["sobol_total"][0, outputs.index("blowby")]
    # the crown height does not enter the gas flow: its total index is zero
    assert st[1] == pytest.approx(0.0, abs=1e-12)
    assert st[0] > 0.5


def test_chunk_size_from_memory_budget(base):
    case = load_study(write_study(base.parent, base, LHS, "chunks.toml"))
    from ringsim_ti.case import resolve_cases

    c = resolve_cases(base)[0]
    per = case_bytes(c)
    # gas flow alone: (3 volumes + 4 x 3 ring traces (lift; the store's two flank gaps and
    # position) + 4 traces + the limit-cycle window of max_period = 6: 7 x 3 pressures and
    # 6 x 2 flows) x 720 steps + 2 tables x 1440, float64, x 4
    assert per == 4 * 8 * ((3 + 12 + 4 + 21 + 12) * 720 + 2 * 1440)
    # the coupled ring pack adds 4 faces x 18 traces and 6 oil traces and their window (6
    # more of each), 10 x 3 ring traces; 5 liner arrays over stroke + lands + twice the
    # rings (86.9 + 11.0 + 10.4 mm) at 25 um; the film state (4 rows) and work (15 rows) of
    # 4 faces x 101 nodes; the parameter row with its flow-factor table of the 4 faces
    from ringsim_ti.kernels.reynolds import N_PAR_TABLE

    coupled = dataclasses.replace(c, numerics=dataclasses.replace(c.numerics,
                                                                  physics="ring_pack"))
    liner_nodes = int((86.9e-3 * 1.002 + 11.0e-3 + 10.4e-3) / 25e-6) + 6
    assert case_bytes(coupled) == 4 * 8 * ((52 + 7 * (4 * 18 + 6) + 30) * 720
                                           + 2 * 1440 + 4 * N_PAR_TABLE + 5 * liner_nodes
                                           + 4 * 19 * 101)
    assert chunk_samples_for(10 * per, per, 1, 100) == 10
    assert chunk_samples_for(10 * per, per, 2, 100) == 5
    assert chunk_samples_for(1, per, 1, 100) == 1
    assert chunk_samples_for(10 ** 15, per, 1, 100) == 100
    assert parse_bytes("2GB") == 2 * 10 ** 9 and parse_bytes("1.5GiB") == 3 * 2 ** 29
    assert parse_bytes("4096") == 4096
    with pytest.raises(InputError):
        parse_bytes("lots")
    assert case.n_cases == 5


BAD = [
    ('[parameters."rings.XR.end_gap"]', "rings.XR.end_gap", "unknown parameter path"),
    ('[parameters."oil.vogel.b"]', "oil.vogel.b", "unknown parameter path"),
    ('[parameters."rings.CR.kind"]', "rings.CR.kind", "unknown parameter path"),
]


@pytest.mark.parametrize("header, field, words", BAD)
def test_bad_parameter_paths(base, tmp_path, capsys, header, field, words):
    body = f"""
    [design]
    kind = "monte_carlo"
    samples = 4
    {header}
    distribution = "uniform"
    lower = 1.0
    upper = 2.0
    """
    check_bad(base, tmp_path, capsys, body, field, words)


@pytest.mark.parametrize("body, field, words", [
    ("""[design]
kind = "monte_carlo"
samples = 4
[parameters."rings.CR.end_gap"]
distribution = "normal"
mean = 0.3e-3
sigma = -0.02e-3
""", "sigma", "negative sigma"),
    ("""[design]
kind = "monte_carlo"
samples = 4
[parameters."rings.CR.end_gap"]
distribution = "normal"
mean = 0.3e-3
sigma = 0.02e-3
lower = 0.32e-3
upper = 0.4e-3
""", "lower", "exclude the mean"),
    ("""[design]
kind = "monte_carlo"
samples = 0
[parameters."rings.CR.end_gap"]
distribution = "uniform"
lower = 0.2e-3
upper = 0.4e-3
""", "design.samples", "out of range"),
    ("""[design]
kind = "monte_carlo"
samples = 4
sample = 3
""", "design.sample", "unknown key"),
    ("""[design]
kind = "random"
samples = 4
""", "design.kind", "unknown design"),
    ("""[design]
kind = "monte_carlo"
samples = 64
[parameters."rings.CR.end_gap"]
distribution = "normal"
mean = 0.3e-3
sigma = 0.3e-3
""", "rings.CR.end_gap", "sampled value rejected by the base case"),
    ("""[design]
kind = "monte_carlo"
samples = 4
[parameters."rings.CR.end_gap"]
distribution = "uniform"
lower = 0.2e-3
upper = 0.4e-3
[parameters."engine.bore"]
distribution = "uniform"
lower = 2.0
upper = 3.0
""", "engine.bore", "rejected by the base case"),
])
def test_bad_study_files(base, tmp_path, capsys, body, field, words):
    check_bad(base, tmp_path, capsys, body, field, words)


def test_unknown_operating_point_and_top_key(base, tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(f'base = "{base}"\noperating_points = ["9000rpm_100%"]\n' + LHS)
    rc = study_main([str(path), "-o", str(tmp_path / "o.h5"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and "operating_points" in err and "9000rpm_100%" in err
    path.write_text(f'base = "{base}"\nsample = 3\n' + LHS)
    assert study_main([str(path), "-o", str(tmp_path / "o.h5"), "-q"]) == 2
    assert "sample" in capsys.readouterr().err


def test_cli_samples_override_and_n_below_one(base, tmp_path, capsys):
    path = write_study(tmp_path, base, LHS)
    assert load_study(path, samples=3, seed=1).n_samples == 3
    rc = study_main([str(path), "-o", str(tmp_path / "o.h5"), "--samples", "0", "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--samples = 0" in err
    assert not (tmp_path / "o.h5").exists()


def check_bad(base, tmp_path, capsys, body, field, words):
    path = write_study(tmp_path, base, body)
    out = tmp_path / "out.h5"
    rc = study_main([str(path), "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("ringsim: error: ")
    assert str(path) in err and field in err and words in err, err
    assert "Traceback" not in err and not out.exists()


def test_example_study_files_load():
    from ringsim_ti.case import resolve_cases

    tol = load_study(ROOT / "cases" / "ea111" / "tolerance_study.toml")
    assert tol.operating_points == [POINT] and tol.n_samples == 32 and tol.warm_start
    assert len(tol.parameters) == 9
    assert resolve_cases(tol.base)[0].numerics.physics == "ring_pack"
    scan = load_study(ROOT / "cases" / "ea111" / "roughness_scan.toml")
    assert scan.kind == "grid" and scan.n_samples == 5 * 5 * 3 * 2
    assert resolve_cases(scan.base)[0].numerics.physics == "ring_pack"


def test_failed_and_invalid_cases_are_marked_and_isolated(base, tmp_path, capsys):
    """max_cycles = 2 cannot reach periodicity; a cold SR end gap of 0.15 mm in a ring of
    expansion coefficient 20e-6 1/K butts hot (the case-file rule hot end gap > 0; each
    value alone is valid). Those cases are marked, the others equal the case run alone."""
    body = """
    [design]
    kind = "grid"
    [parameters."numerics.max_cycles"]
    values = [2, 30]
    [parameters."rings.SR.cold_end_gap"]
    values = [0.15e-3, 0.5657e-3]
    [parameters."rings.SR.material.thermal_expansion"]
    values = [11.7e-6, 20e-6]
    """
    path = write_study(tmp_path, base, body)
    out = tmp_path / "fail.h5"
    assert study_main([str(path), "-o", str(out), "-q"]) == 1
    capsys.readouterr()
    with h5py.File(out) as f:
        _, values = sample_values(f)
        status = list(f["status_reason"].asstr()[()])
        codes = f["status"][()]
        conv = f["converged"][()]
        bb = f["blowby"][()]
    for i, (mc, gap, alpha) in enumerate(values):
        if gap < 0.2e-3 and alpha > 15e-6:
            assert status[i].startswith("invalid input:") and "cold_end_gap" in status[i]
            assert conv[i] == 0 and np.isnan(bb[i]) and codes[i] == 3       # rejected
        elif mc == 2:
            assert status[i].startswith("not periodic after 2 cycles") and conv[i] == 0
            assert codes[i] == 1                                             # not_periodic
        else:
            assert status[i] == "ok" and conv[i] == 1 and codes[i] == 0
    assert sum(s == "ok" for s in status) == 3
    # an ok case equals the same case run alone
    i = next(i for i, (mc, gap, alpha) in enumerate(values)
             if mc == 30 and gap > 0.2e-3 and alpha > 15e-6)
    args = ["run", str(base), "-o", str(tmp_path / "one.h5"), "-q",
            "--set", f"numerics.max_cycles={int(values[i, 0])}",
            "--set", f"rings.SR.cold_end_gap={float(values[i, 1])!r}",
            "--set", f"rings.SR.material.thermal_expansion={float(values[i, 2])!r}"]
    assert cli.main(args) == 0
    capsys.readouterr()
    with h5py.File(tmp_path / "one.h5") as f:
        assert bb[i] == pytest.approx(f["blowby"][0], rel=1e-12)


def test_max_memory_sets_the_chunk_size(base, tmp_path, capsys):
    from ringsim_ti.case import resolve_cases

    path = write_study(tmp_path, base, LHS)
    out = tmp_path / "mem.h5"
    assert study_main([str(path), "-o", str(out), "-q", "--max-memory", "4MB"]) == 0
    capsys.readouterr()
    per = case_bytes(resolve_cases(base)[0])
    with h5py.File(out) as f:
        assert f.attrs["chunk_samples"] == 4 * 10 ** 6 // per == 3
        assert len(f["bookkeeping/chunk_done"]) == 2


def test_several_operating_points(tmp_path):
    """Each sample runs at every listed point: case = sample x n_points + point."""
    _, ops = ea111_sections()
    points = ["2500rpm_100%", "4000rpm_50%"]
    base = write_case(tmp_path, ops=[o for o in ops if o["name"] in points])
    path = tmp_path / "multi.toml"
    path.write_text(f'base = "{base.name}"\noperating_points = {points!r}\n'.replace("'", '"')
                    + textwrap.dedent(LHS).replace("samples = 5", "samples = 3"))
    study = load_study(path)
    out = tmp_path / "multi.h5"
    run_study(study, out, chunk_samples=2)
    with h5py.File(out) as f:
        assert list(f["case_name"].asstr()[()]) == points * 3
        assert list(f["sample"][()]) == [0, 0, 1, 1, 2, 2]
        assert list(f["operating_point"].asstr()[()]) == points * 3
        _, v = sample_values(f)
        assert np.array_equal(v[0::2], v[1::2]) and np.array_equal(v[0::2], study.values)
        outputs = list(f["output"].asstr()[()])
        assert list(f["point"].asstr()[()]) == points and "blowby" in outputs
        bb = f["blowby"][()]
        assert f["spearman"].shape == (2, len(outputs), 3)
        from scipy.stats import spearmanr
        j = outputs.index("blowby")
        assert f["spearman"][1, j, 0] == pytest.approx(
            spearmanr(study.values[:, 0], bb[1::2]).statistic, abs=1e-14)
    assert not np.array_equal(bb[0::2], bb[1::2])       # the points differ


def test_ringsim_study_subcommand(base, tmp_path, capsys):
    path = write_study(tmp_path, base, LHS)
    assert cli.main(["study", str(path), "-o", str(tmp_path / "o.h5"), "-q"]) == 0
    out = capsys.readouterr().out
    # 5 samples of a gas-flow case fit one chunk of the default memory budget
    assert "wrote" in out and "1 of 1 chunks of 5 samples run now" in out, out
    assert cli.main(["study", str(path), "-o", str(tmp_path / "x.h5"), "--samples", "0"]) == 2


def test_huge_design_is_refused_with_its_limit(base, tmp_path, capsys):
    """A design whose table and store do not fit the memory budget is one line naming
    the largest sample count that fits; nothing is sampled or written."""
    path = write_study(tmp_path, base, LHS.replace("samples = 5", "samples = 1000000000000"))
    out = tmp_path / "huge.h5"
    rc = study_main([str(path), "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "design.samples = 1000000000000" in err and "of memory, more than the budget" in err
    assert not out.exists()
    # with --max-memory the limit is that budget's, and exactly its boundary
    rc = study_main([str(path), "-o", str(out), "-q", "--max-memory", "1MB"])
    err = capsys.readouterr().err
    assert rc == 2 and "1 MB (--max-memory)" in err
    limit = int(re.search(r"at most (\d+) for this study", err).group(1))
    assert 10 < limit and limit * 3 * 8 < 10 ** 6       # the sample table alone fits
    assert load_study(path, samples=limit, max_memory=10 ** 6).n_samples == limit
    with pytest.raises(InputError, match=f"--samples = {limit + 1}: .*at most {limit} "):
        load_study(path, samples=limit + 1, max_memory=10 ** 6)
    # a Saltelli design runs N (d + 2) rows, a grid the product of its levels
    salt = write_study(tmp_path, base, LHS.replace("latin_hypercube", "saltelli"), "salt.toml")
    with pytest.raises(InputError, match=f"at most {limit // 5} "):
        load_study(salt, samples=limit // 5 + 1, max_memory=10 ** 6)
    grid = write_study(tmp_path, base, """
    [design]
    kind = "grid"
    levels = 100000
    [parameters."rings.CR.end_gap"]
    distribution = "uniform"
    lower = 0.2e-3
    upper = 0.4e-3
    [parameters."rings.SR.end_gap"]
    distribution = "uniform"
    lower = 0.35e-3
    upper = 0.55e-3
    """, "grid.toml")
    with pytest.raises(InputError, match=r"design \(grid size\) = 10000000000: "):
        load_study(grid)


def test_study_refuses_a_varied_shared_setting_before_its_store(base, tmp_path):
    """A parameter the cases of one chunk must share (numerics.crank_step) is refused by
    run_study as by ringsim check, before anything is written."""
    path = write_study(tmp_path, base, """
    [design]
    kind = "grid"
    levels = 2
    [parameters."numerics.crank_step"]
    distribution = "uniform"
    lower = 0.5
    upper = 1.0
    """, "shared.toml")
    out = tmp_path / "shared.h5"
    with pytest.raises(InputError, match="numerics.crank_step"):
        run_study(load_study(path), out)
    assert not out.exists() and not list(tmp_path.glob(".shared.h5*"))
    assert cli.main(["check", str(path)]) == 2
