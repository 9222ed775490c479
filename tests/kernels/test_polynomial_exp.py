"""kernels/polynomial_exp.py against libm's exp (numpy): within 2 ulp over the whole normal
range, exact at 0, exactly 0 below its lower bound."""
import numpy as np

from ringsim_ti.kernels import polynomial_exp as pe


def exp_poly(x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.zeros_like(x)
    pe.exp_poly_batch(x, out)
    return out


def test_within_two_ulp_of_libm():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-707.9, 709.0, 300000), rng.uniform(-30.0, 5.0, 300000),
                        np.linspace(-1.0, 1.0, 20001),
                        np.log(2.0) * (np.arange(-1000, 1000) + 0.5)])   # rounding edges of k
    ref = np.exp(x)
    out = exp_poly(x)
    # ulps where the spacing is itself a normal number (Taichi's runtime flushes
    # subnormals in this process), the relative error below
    normal = x > -670.0
    err_ulp = np.abs(out[normal] - ref[normal]) / np.spacing(ref[normal])
    assert err_ulp.max() <= 2.0, err_ulp.max()
    assert err_ulp.mean() <= 0.5
    assert np.abs(out[~normal] / ref[~normal] - 1.0).max() <= 4.5e-16


def test_exact_values_and_bounds():
    out = exp_poly([0.0, -708.5, -1000.0, 1.0])
    assert out[0] == 1.0 and out[1] == 0.0 and out[2] == 0.0
    assert abs(out[3] - np.e) <= np.spacing(np.e)
