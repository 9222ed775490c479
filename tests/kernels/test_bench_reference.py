"""The NumPy reference film pass of scripts/bench.py solves the kernel's own discrete problem.

scripts/bench.py compares the film kernel's node-update rate with a NumPy/SciPy pass
of "the same film solve"; that comparison is only meaningful if the NumPy rows are the
rows kernels/reynolds.py solves. Checked on the full incline slider: the hand Thomas
loop (one case and vectorised) against scipy's banded solver to round-off, against
reynolds.solve_reynolds to round-off (same discretisation, one active-set pass), and
against the closed form to the scheme's O(dx^2) error. Nothing here is timed.
"""
import importlib.util
from pathlib import Path

import numpy as np

from ringsim_ti.kernels import reynolds as rs

from _film_reference import incline_slider

_spec = importlib.util.spec_from_file_location(
    "ringsim_bench", Path(__file__).resolve().parents[2] / "scripts" / "bench.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def test_numpy_reference_is_the_kernels_film_pass():
    pb = bench.incline_problem(101)
    rows = bench.numpy_rows(pb)
    p_thomas = bench.thomas(*rows)
    p_banded = bench.banded(*rows)
    scale = np.abs(p_banded).max()
    assert np.abs(p_thomas - p_banded).max() <= 1e-12 * scale
    p_vec = bench.thomas(*[np.repeat(r[None, :], 3, axis=0) for r in rows])
    assert np.array_equal(p_vec, np.repeat(p_thomas[None, :], 3, axis=0))
    film, out, _ = bench.taichi_incline(pb, 2)
    assert np.all(out[:, rs.O_PASSES] == 1.0)          # full film: one pass
    assert np.abs(film[:, rs.FILM_P] - p_banded).max() <= 1e-10 * scale
    pref, _ = incline_slider(pb["L"], pb["h_in"], pb["h_out"], pb["U"], pb["eta"])
    assert np.abs(p_banded - pref(np.linspace(0.0, pb["L"], 101))).max() <= 5e-4 * scale
