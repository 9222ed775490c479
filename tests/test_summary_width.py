"""The summaries ``ringsim run`` and ``ringsim study`` print fit 120 columns.

The run summary of a 3-ring coupled result (the 24 EA111 cases, results built from
arrays with the widest plausible numbers, one failed case with a long reason), and the
study summary of a real 8-parameter Saltelli study of the gas flow (two cycles a case)."""
from __future__ import annotations

import re
import textwrap
from types import SimpleNamespace

import numpy as np

from ringsim_ti.case import resolve_cases
from ringsim_ti.studies import load_study, run_study
from ringsim_ti.study_summary import summary
from ringsim_ti.summary_table import MAX_WIDTH, summary_table, wrapped_table

from helpers import EA111, ea111_sections, write_case

RINGS = ["CR", "SR", "OCR"]
VOLUMES = ["behind_CR", "second_land", "behind_SR"]


def coupled_result(n: int):
    """(gas, lube, oil) of n cases as the summary reads them, wide values."""
    rng = np.random.default_rng(3)
    fmep_hd = rng.uniform(100.0, 99999.0, (n, 3))          # Pa: up to 99.99 kPa
    fmep_ct = rng.uniform(0.0, 99999.0, (n, 3))
    status = ["ok"] * n
    status[5] = ("not periodic after 100 cycles (change 3.14e-03 > cycle_tolerance 1.0e-03; "
                 "oil held changed by 2.5e-01 of the oil consumed > oil_tolerance 2.0e-02)")
    gas = SimpleNamespace(volume_names=VOLUMES, p_interring=rng.uniform(1e5, 1.5e7, (n, 3, 8)),
                          blowby=rng.uniform(0.0, 999.0, n), cycles=np.full(n, 100),
                          period=np.ones(n, dtype=int), converged=np.ones(n), status=status)
    lube = SimpleNamespace(ring_names=RINGS, fmep_hd=fmep_hd, fmep_ct=fmep_ct,
                           fmep=fmep_hd + fmep_ct)
    loc = {k: rng.uniform(1e-19, 999.0, n) for k in ("evaporation", "blowback", "throwoff",
                                                       "top_land", "total")}
    oil = SimpleNamespace(**{f"loc_{k}": v for k, v in loc.items()})
    return gas, lube, oil


def test_coupled_run_summary_fits_120_columns():
    cases = resolve_cases(EA111)
    gas, lube, oil = coupled_result(len(cases))
    text = summary_table(cases, gas, lube, oil)
    lines = text.splitlines()
    assert max(map(len, lines)) <= MAX_WIDTH
    for title in ("gas flow (", "friction, fmep (", "oil consumption:", "failed cases:"):
        assert any(ln.startswith(title) for ln in lines), title
    # every column of every block names its unit; each block lists every case
    heads = [lines[i - 1] for i, ln in enumerate(lines) if ln and set(ln) == {"-"}]
    assert any("blow-by [l/min]" in h and "max behind_CR [bar]" in h for h in heads)
    assert any("pack [kPa]" in h for h in heads) and any("LOC total [g/h]" in h
                                                        for h in heads)
    assert text.count(f"{cases[7].name} ") == len(heads)
    head = next(h for h in heads if "pack [kPa]" in h)
    row = lines[lines.index(head) + 2]                            # the first case
    cells = dict(zip(re.split(r"\s{2,}", head.strip()), row.split()))
    assert cells["case"] == cases[0].name
    assert abs(float(cells["pack [kPa]"]) - lube.fmep[0].sum() / 1e3) < 0.006   # 0.01 kPa
    assert "failed*" in text and f"* {cases[5].name}: not periodic after 100" in text


def test_wrapped_table_repeats_the_key_and_keeps_every_column():
    heads = ["output"] + [f"parameter_{j:02d} [unit]" for j in range(12)]
    rows = [["x" * 30] + [f"{j:+.3f}" for j in range(12)], ["y"] + ["-"] * 12]
    lines = wrapped_table(heads, rows, width=80)
    assert max(map(len, lines)) <= 80
    assert sum(ln.startswith("output ") for ln in lines) > 1
    assert all(h in "\n".join(lines) for h in heads)


def test_study_summary_with_8_parameters_fits_120_columns(tmp_path):
    sections, ops = ea111_sections()
    sections["numerics"].update(max_cycles=2, min_cycles=2)
    base = write_case(tmp_path, sections, [o for o in ops if o["name"] == "2500rpm_100%"])
    paths = [f"rings.{r}.{f}" for r in ("CR", "SR") for f in
             ("end_gap", "side_clearance", "back_volume", "width")]
    body = "".join(f'[parameters."{p}"]\ndistribution = "uniform"\nlower = {lo!r}\n'
                   f"upper = {1.2 * lo!r}\n"
                   for p, lo in zip(paths, [2.5e-4, 3e-5, 1e-7, 2.9e-3, 4e-4, 3e-5, 1.2e-7,
                                            3.0e-3]))
    study_file = tmp_path / "wide.toml"
    study_file.write_text(f'base = "{base.name}"\noperating_points = ["2500rpm_100%"]\n'
                          + textwrap.dedent("""\
                          [design]
                          kind = "saltelli"
                          samples = 2
                          seed = 1
                          """) + body)
    study = load_study(study_file)
    assert len(study.parameters) == 8
    run_study(study, tmp_path / "wide.h5")
    lines = summary(tmp_path / "wide.h5").splitlines()
    assert max(map(len, lines)) <= MAX_WIDTH
    text = "\n".join(lines)
    assert all(p in text for p in paths) and "Sobol total index [1]" in text
    assert sum(ln.startswith("output ") for ln in lines) > 3     # blocks of parameters
    # percentile rows for what is modelled only: the sealing rings' leak paths, not the
    # oil ring's (NaN in the store)
    first = next(i for i, ln in enumerate(lines) if ln.startswith("Spearman"))
    rows = [ln.split()[0] for ln in lines[:first] if ln[:1].strip()]
    assert "leak_end_gap[CR]" in rows and "leak_end_gap[SR]" in rows
    assert "leak_end_gap[OCR]" not in rows and "leak_flank[OCR]" not in rows
