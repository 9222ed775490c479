"""Grid convergence of the coupled ring pack: film nodes, liner spacing and crank step.

The same problem (two cycles of 2500 rpm WOT from the same start) on grids that halve one
spacing at a time: the pack fmep approaches the finest grid's, with the errors measured
(scripts/grid_study.py does the converged cycles and the orders, table in
cases/ea111/README.md), and the oil balance closes to round-off on every grid. The film
nodes and the liner spacing are per-case settings: each sequence is one batch."""
import dataclasses

import numpy as np
import pytest

from ringsim_ti.consumption import oil_balance
from ringsim_ti.case import resolve_cases
from ringsim_ti.solver import run_cycles

from helpers import ROOT


@pytest.fixture(scope="module")
def base():
    c = resolve_cases(ROOT / "cases" / "ea111" / "full_load_ring_pack_5W40.toml",
                      only=["2500rpm_100%"])[0]
    return dataclasses.replace(c, numerics=dataclasses.replace(c.numerics, max_cycles=2,
                                                               min_cycles=2))


def grid(base, **kw):
    return dataclasses.replace(base, numerics=dataclasses.replace(base.numerics, **kw))


def pack_fmep(lube):
    return lube.fmep.sum(axis=1)


def test_film_nodes(base):
    cases = [grid(base, profile_nodes=n) for n in (51, 101, 201, 401)]
    _, lube = run_cycles(cases)
    f = pack_fmep(lube)
    # measured: 62.92 / 63.57 / 63.82 / 64.14 kPa, differences 1.00 / 0.39 / 0.50 %: they
    # shrink slowly (the hydrodynamic part converges at order < 1), on top of ~0.1-0.2 %
    # that the rings' axial motion adds (its friction-driven lift moves the land pressures
    # the faces see; before it: 0.94 / 0.46 / 0.43 %)
    d = np.abs(np.diff(f)) / f[-1]
    assert np.all(np.diff(f) > 0) and d[1] < 0.6 * d[0] and d[2] < 0.6 * d[0]
    assert abs(f[1] / f[3] - 1) < 0.012      # the default 101 nodes: measured 0.89 %
    assert np.all(oil_balance(cases, lube)["residual_relative"] < 1e-12)


def test_liner_spacing(base):
    cases = [grid(base, liner_node_spacing=dz) for dz in (100e-6, 50e-6, 25e-6, 12.5e-6)]
    _, lube = run_cycles(cases)
    f = pack_fmep(lube)
    # measured: 63.99 / 63.37 / 63.57 / 63.54 kPa: every spacing within 0.71 % of 12.5 um,
    # the default 25 um within 0.05 % (before the rings' axial motion: 0.2 % / 0.1 %)
    assert np.all(np.abs(f / f[-1] - 1) < 0.009)
    assert abs(f[2] / f[3] - 1) < 0.002
    assert np.all(oil_balance(cases, lube)["residual_relative"] < 1e-12)


def test_crank_step(base):
    values = []
    for step in (2.0, 1.0, 0.5):
        case = grid(base, crank_step=step)
        _, lube = run_cycles([case])
        assert oil_balance([case], lube)["residual_relative"][0] < 1e-12
        values.append(pack_fmep(lube)[0])
    assert abs(values[1] / values[2] - 1) < 0.01
    assert abs(values[0] / values[2] - 1) < 0.02
