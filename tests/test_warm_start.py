"""Warm start of coupled study samples from the nominal case (ringsim_ti.warm_start).

- the warm-started converged outputs of samples at the edges of the EA111 tolerance
  bands equal the cold-started ones within WARM_TOL (below), in fewer cycles;
- a warm sample is bit-identical alone, in chunks of 1 and all together, and a sample
  whose liner grid is not the nominal's starts cold and equals its cold run bit for bit;
- the nominal itself, warm-started, still runs min_cycles cycles of its own;
- a study records the setting and the nominal start (SHA-256), and the store is the
  same whatever its chunking.

Tolerance. A case is converged when its films and pressures change by less than
cycle_tolerance (1e-3) per cycle and its oil held by less than oil_tolerance (2 %)
of the oil consumed. Along the slow oil mode (lambda ~ 0.95 per cycle,
ringsim_ti/acceleration.py) a change of tol per cycle leaves up to tol lambda /
(1 - lambda) ~ 20 tol to go, so each run is within ~2 % (films, fmep) of the limit
cycle and its LOC within ~oil_tolerance: two runs from different starts may differ
by twice that. WARM_TOL = 2 % (fmep per ring HD / CT, minimum films, blow-by) and
4 % (LOC) are those bounds; the measured differences are far below (docs/studies.md, Warm start).
"""
import dataclasses
import json

import h5py
import numpy as np
import pytest

from ringsim_ti.case import resolve_cases
from ringsim_ti.model import run_model
from ringsim_ti.studies import load_study, run_study
from ringsim_ti.warm_start import nominal_states

from helpers import ROOT
from test_batch_independence import assert_same, per_case

POINT = "2500rpm_100%"
BASE = ROOT / "cases" / "ea111" / "full_load_ring_pack_5W40.toml"
WARM_TOL = {"fmep": 0.02, "moft": 0.02, "blowby": 0.02, "loc": 0.04}
OUTPUTS = {"fmep_hd_": "fmep", "fmep_ct_": "fmep", "fmep_": "fmep", "moft_min_": "moft",
           "blowby": "blowby", "loc_total": "loc", "loc_blowback": "loc",
           "loc_throwoff": "loc", "loc_top_land": "loc"}
# edges of the study's bands (cases/ea111/tolerance_study.toml)
SAMPLES = [["rings.CR.end_gap=0.20e-3", "rings.CR.tangential_force=12.88"],
           ["rings.CR.end_gap=0.40e-3", "rings.CR.crown_height=1.0e-6"],
           ["rings.OCR.tangential_force=31.875", "rings.CR.crown_height=2.6e-6"]]


def point_case(sets=()):
    return resolve_cases(BASE, list(sets), only={POINT})[0]


@pytest.fixture(scope="module")
def nominal():
    states, res = nominal_states([point_case()])
    assert res.status == ["ok"] and states[0] is not None
    return states[0], res


@pytest.fixture(scope="module")
def cold_warm(nominal):
    cases = [point_case(s) for s in SAMPLES]
    return cases, run_model(cases), run_model(cases, warm=[nominal[0]] * len(cases))


def tolerance_of(name):
    for prefix, kind in OUTPUTS.items():
        if name.startswith(prefix):
            return WARM_TOL[kind]
    return None


def test_warm_equals_cold_within_the_convergence_bound(cold_warm):
    cases, cold, warm = cold_warm
    assert list(warm.gas.warm_started) == [1] * len(cases)
    assert list(cold.gas.warm_started) == [0] * len(cases)
    assert cold.status == ["ok"] * len(cases) and warm.status == ["ok"] * len(cases)
    assert (warm.cycles < cold.cycles).all(), (warm.cycles, cold.cycles)
    sc, sw = cold.scalars(), warm.scalars()
    checked = 0
    for name, (a, _, _) in sc.items():
        tol = tolerance_of(name)
        if tol is None:
            continue
        b = sw[name][0]
        # the LOC terms: relative to the total (a source of ~0 g/h has no relative error)
        ref = sc["loc_total"][0] if name.startswith("loc") else np.abs(a)
        np.testing.assert_array_less(np.abs(b - a), tol * ref, err_msg=name)
        checked += 1
    assert checked >= 4 * 3 + 5


def test_nominal_warm_started_still_runs_its_own_cycles(nominal):
    state, res = nominal
    again = run_model([point_case()], warm=[state])
    assert again.gas.warm_started[0] == 1 and again.status == ["ok"]
    assert again.cycles[0] >= max(2, point_case().numerics.min_cycles)
    assert again.cycles[0] < res.cycles[0]
    for name, (a, _, _) in res.scalars().items():
        tol = tolerance_of(name)
        if tol is not None:
            ref = res.scalars()["loc_total"][0] if name.startswith("loc") else np.abs(a)
            np.testing.assert_array_less(np.abs(again.scalars()[name][0] - a), tol * ref,
                                         err_msg=name)


def test_warm_samples_independent_of_their_chunk(nominal):
    """Four warm samples and one on another liner grid (cold) with few cycles: alone, in
    chunks of 1 and together, bit for bit; the other grid equals its cold run."""
    state = nominal[0]
    cases = [point_case(s) for s in SAMPLES] + [point_case(["numerics.liner_node_spacing=40e-6"])]
    cases = [dataclasses.replace(c, numerics=dataclasses.replace(c.numerics, max_cycles=4))
             for c in cases]
    warm = [state] * len(cases)
    together = run_model(cases, warm=warm)
    assert list(together.gas.warm_started) == [1, 1, 1, 0]
    for i, c in enumerate(cases):
        alone = run_model([c], warm=[state])
        assert_same(per_case(together, i), per_case(alone, 0), f"sample {i}")
    cold_other = run_model([cases[-1]])
    assert_same(per_case(together, 3), per_case(cold_other, 0), "other grid: cold")


STUDY = f"""
base = "{BASE}"
operating_points = ["{POINT}"]
[design]
kind = "latin_hypercube"
samples = 2
seed = 20170102
{{warm}}
[parameters."rings.CR.end_gap"]
distribution = "tolerance"
nominal = 0.30e-3
tolerance = 0.10e-3
sigma_fraction = 0.3333333333333333
"""


def test_study_records_warm_start_and_is_chunk_independent(tmp_path):
    from ringsim_ti.errors import InputError

    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(warm=""))
    study = load_study(path)
    assert study.warm_start is True
    one = run_study(study, tmp_path / "one.h5", chunk_samples=1)
    two = run_study(study, tmp_path / "two.h5", chunk_samples=2)
    assert one.n_failed == two.n_failed == 0
    with h5py.File(tmp_path / "one.h5") as a, h5py.File(tmp_path / "two.h5") as b:
        rec = json.loads(a.attrs["warm_start"])
        assert rec["enabled"] and rec["nominal"][POINT]["used"] and len(rec["sha256"]) == 64
        assert a.attrs["warm_start"] == b.attrs["warm_start"]
        assert json.loads(a.attrs["design"])["warm_start"] is True
        assert list(a["warm_started"][()]) == [1, 1]
        for name in ("fmep", "fmep_ct", "fmep_pack", "moft_min", "blowby", "loc_total", "cycles"):
            assert np.array_equal(a[name][()], b[name][()]), name
    # --resume recomputes the nominal start: the same, so the finished store is kept
    assert run_study(study, tmp_path / "one.h5", resume=True).chunks_run == 0
    # a store started from another nominal start is not resumed
    with h5py.File(tmp_path / "one.h5", "r+") as f:
        f.attrs["warm_start"] = json.dumps({"enabled": False, "reason": "x"})
    with pytest.raises(InputError, match="nominal start differs"):
        run_study(study, tmp_path / "one.h5", resume=True)


def test_warm_start_setting_is_validated(tmp_path):
    from ringsim_ti.errors import InputError

    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(warm="warm_start = false"))
    assert load_study(path).warm_start is False
    path.write_text(STUDY.format(warm='warm_start = "yes"'))
    with pytest.raises(InputError, match="warm_start"):
        load_study(path)


def test_a_nominal_that_does_not_converge_gives_no_state():
    """Its samples then start cold (the study records used = false)."""
    c = point_case(["numerics.max_cycles=2"])
    states, res = nominal_states([c])
    assert res.converged[0] == 0 and states == [None]
    again = run_model([c], warm=states)
    assert again.gas.warm_started[0] == 0
