"""A case's result never depends on the other cases of its batch or chunk: a sample alone,
in chunks of 1, 2 and 64 samples, next to samples with other geometry, grids and
tolerances and next to samples that fail, gives the same numbers bit for bit, for both
physics."""
import dataclasses

import numpy as np
import pytest

from ringsim_ti.case import resolve_cases
from ringsim_ti.model import run_model

from helpers import GAS_FLOW_SETS, ROOT


def vary(case, k, physics, **numerics):
    """Sample k: its own ring geometry and, for the coupled pack, its own grids."""
    rings = dict(case.rings)
    cr = rings["CR"]
    rings["CR"] = dataclasses.replace(cr, end_gap=cr.end_gap * (0.7 + 0.05 * k),
                                      height=cr.height * (0.8 + 0.03 * (k % 7)),
                                      side_clearance=cr.side_clearance * (0.9 + 0.02 * (k % 5)))
    num = dataclasses.replace(case.numerics, physics=physics, **numerics)
    if physics == "ring_pack":
        num = dataclasses.replace(num, profile_nodes=(51, 101, 75)[k % 3],
                                  liner_node_spacing=(25e-6, 40e-6)[k % 2])
    return dataclasses.replace(case, rings=rings, numerics=num,
                               operating=dataclasses.replace(case.operating, name=f"s{k}"))


def per_case(result, i):
    """Every store variable of case i (arrays along the case axis)."""
    _, variables = result.store_contents()
    return {name: np.asarray(v.data)[i] for name, v in variables.items()
            if v.dims and v.dims[0] == "case"}


def assert_same(a, b, label):
    assert a.keys() == b.keys()
    for name in a:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        if x.dtype.kind in "fc":   # NaN (a documented missing input) equals NaN
            np.testing.assert_array_equal(x, y, err_msg=f"{label}: {name}")
        else:
            assert x.shape == y.shape and np.array_equal(x, y), f"{label}: {name}"


def chunked(cases, size):
    """Results of each case when the cases run in chunks of ``size`` (like a study)."""
    out = []
    for start in range(0, len(cases), size):
        res = run_model(cases[start:start + size])
        out += [per_case(res, i) for i in range(len(res.cases))]
    return out


@pytest.fixture(scope="module")
def base():
    return resolve_cases(ROOT / "cases" / "ea111" / "engine_map.toml", GAS_FLOW_SETS,
                         only=["3500rpm_100%"])[0]


def test_gas_flow_samples_are_independent_of_their_chunk(base):
    cases = [vary(base, k, "gas_flow") for k in range(64)]
    # a sample that fails (it cannot become periodic to its tolerance) among the others
    cases[5] = dataclasses.replace(cases[5], numerics=dataclasses.replace(
        cases[5].numerics, cycle_tolerance=1e-12, max_cycles=3))
    runs = {size: chunked(cases, size) for size in (64, 2, 1)}
    assert "not periodic" in str(runs[1][5]["status_reason"])
    assert all(str(runs[1][k]["status_reason"]) == "ok" for k in range(64) if k != 5)
    for size in (2, 1):
        for k in range(64):
            assert_same(runs[64][k], runs[size][k], f"gas sample {k}, chunk {size}")


def test_ring_pack_samples_are_independent_of_their_chunk(base):
    """64 coupled samples in one chunk; a subset again in chunks of 2 and alone (the
    whole study in chunks of 1 and 2 would triple the cost of the suite's largest test
    for no more evidence: every sample of the subset has neighbours of other geometry,
    grids and a failing one)."""
    cases = [vary(base, k, "ring_pack", max_cycles=2, min_cycles=2) for k in range(64)]
    # a sample whose top-ring face fails at its first step (an infinite oil viscosity,
    # which validation refuses in a case file, makes its film load non-finite)
    cases[2] = dataclasses.replace(cases[2], oil=dataclasses.replace(
        cases[2].oil, vogel_a=float("inf")))
    whole = chunked(cases, 64)
    pairs = chunked(cases[:6], 2)
    alone = {k: chunked([cases[k]], 1)[0] for k in (1, 2, 3, 63)}
    assert "non-finite" in str(alone[2]["status_reason"]), alone[2]["status_reason"]
    assert all("not periodic after 2 cycles" in str(whole[k]["status_reason"])
               for k in range(64) if k != 2)
    for k in range(6):
        assert_same(whole[k], pairs[k], f"coupled sample {k}, chunk 2")
    for k, res in alone.items():
        assert_same(whole[k], res, f"coupled sample {k}, alone")
