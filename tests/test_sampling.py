"""Sampling and sensitivity analysis of studies (ringsim_ti.studies), against closed forms.

Expected values are computed here from textbook formulas (truncated-normal and
lognormal moments, Ishigami variances), never from the code under test."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ringsim_ti.errors import InputError
from ringsim_ti.studies import parse_distribution, sample_table, sensitivity, unit_samples

N = 40000


def phi(x):
    return math.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)


def Phi(x):
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


def truncnorm_moments(mu, s, lo, hi):
    a, b = (lo - mu) / s, (hi - mu) / s
    z = Phi(b) - Phi(a)
    mean = mu + s * (phi(a) - phi(b)) / z
    var = s * s * (1 + (a * phi(a) - b * phi(b)) / z - ((phi(a) - phi(b)) / z) ** 2)
    return mean, math.sqrt(var)


def dist(**table):
    return parse_distribution(table, "test.toml", "parameters.x")


def draw(d, kind="monte_carlo", n=N, seed=7):
    return sample_table(kind, [d], n, seed)[:, 0]


def check_mean_std(x, mean, std, rel_std_tol=0.03):
    se = std / math.sqrt(len(x))
    assert abs(x.mean() - mean) < 4.5 * se, (x.mean(), mean, se)
    assert abs(x.std(ddof=1) - std) < rel_std_tol * std, (x.std(ddof=1), std)


@pytest.mark.parametrize("kind", ["monte_carlo", "latin_hypercube", "sobol"])
def test_normal_moments(kind):
    x = draw(dist(distribution="normal", mean=2.0, sigma=0.5), kind)
    check_mean_std(x, 2.0, 0.5)


def test_truncated_normal_moments_and_bounds():
    x = draw(dist(distribution="normal", mean=2.0, sigma=0.5, lower=1.5, upper=3.0))
    mean, std = truncnorm_moments(2.0, 0.5, 1.5, 3.0)
    check_mean_std(x, mean, std)
    assert x.min() >= 1.5 and x.max() <= 3.0


def test_uniform_moments():
    x = draw(dist(distribution="uniform", lower=1.0, upper=3.0))
    check_mean_std(x, 2.0, 2.0 / math.sqrt(12))
    assert x.min() >= 1.0 and x.max() <= 3.0


@pytest.mark.parametrize("given", ["median", "mean"])
def test_lognormal_moments(given):
    s, median = 0.3, 1.0e-3
    mean = median * math.exp(0.5 * s * s)
    d = dist(distribution="lognormal", sigma=s, **{given: median if given == "median" else mean})
    x = draw(d)
    check_mean_std(np.log(x), math.log(median), s)
    std = mean * math.sqrt(math.exp(s * s) - 1)
    check_mean_std(x, mean, std, rel_std_tol=0.05)


def test_tolerance_band_moments():
    x = draw(dist(distribution="tolerance", nominal=5.0, tolerance=1.0, sigma_fraction=1 / 3))
    mean, std = truncnorm_moments(5.0, 1 / 3, 4.0, 6.0)
    assert abs(std - 0.98658 / 3) < 1e-4           # +/- 3 sigma truncation: 0.98658 sigma
    check_mean_std(x, mean, std)
    assert x.min() >= 4.0 and x.max() <= 6.0


def test_latin_hypercube_one_sample_per_stratum():
    n = 50
    u = unit_samples("latin_hypercube", n, 3, seed=11)
    for j in range(3):
        assert sorted(np.floor(u[:, j] * n).astype(int)) == list(range(n))


def test_same_seed_same_samples_other_seed_other_samples():
    ds = [dist(distribution="uniform", lower=0.0, upper=1.0),
          dist(distribution="normal", mean=0.0, sigma=1.0)]
    for kind in ("monte_carlo", "latin_hypercube", "sobol", "saltelli"):
        a = sample_table(kind, ds, 64, seed=3)
        b = sample_table(kind, ds, 64, seed=3)
        c = sample_table(kind, ds, 64, seed=4)
        assert np.array_equal(a, b), kind
        assert not np.array_equal(a, c), kind
    assert sample_table("saltelli", ds, 64, seed=3).shape == (64 * (2 + 2), 2)


def test_ishigami_sobol_indices():
    """Known Sobol indices of the Ishigami function (a = 7, b = 0.1) through the
    study's sampling and analysis code (Saltelli design, SALib analysis)."""
    a, b = 7.0, 0.1
    ds = [dist(distribution="uniform", lower=-math.pi, upper=math.pi) for _ in range(3)]
    x = sample_table("saltelli", ds, 4096, seed=5)
    y = np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])
    res = sensitivity("saltelli", x, {"ishigami": y}, seed=5)
    pi4, pi8 = math.pi ** 4, math.pi ** 8
    v1 = 0.5 * (1 + b * pi4 / 5) ** 2
    v2 = a * a / 8
    v13 = b * b * pi8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    s1 = np.array([v1, v2, 0.0]) / v
    st = np.array([v1 + v13, v2, v13]) / v
    np.testing.assert_allclose(s1, [0.314, 0.442, 0.0], atol=1e-3)   # the literature values
    np.testing.assert_allclose(st, [0.558, 0.442, 0.244], atol=1e-3)
    np.testing.assert_allclose(res["sobol_first"][0], s1, atol=0.03)
    np.testing.assert_allclose(res["sobol_total"][0], st, atol=0.03)


def test_spearman_of_monotone_and_independent_outputs():
    ds = [dist(distribution="uniform", lower=0.0, upper=1.0) for _ in range(2)]
    x = sample_table("monte_carlo", ds, 4000, seed=2)
    res = sensitivity("monte_carlo", x, {"mono": np.exp(3 * x[:, 0]), "anti": -x[:, 1] ** 3},
                      seed=2)
    rho = res["spearman"]
    assert rho[0, 0] == pytest.approx(1.0, abs=1e-12)
    assert rho[1, 1] == pytest.approx(-1.0, abs=1e-12)
    assert abs(rho[0, 1]) < 4 / math.sqrt(4000) and abs(rho[1, 0]) < 4 / math.sqrt(4000)
    assert "sobol_first" not in res


@pytest.mark.parametrize("table, field, words", [
    (dict(distribution="normal", mean=1.0, sigma=-0.1), "sigma", "negative sigma"),
    (dict(distribution="normal", mean=1.0, sigma=0.1, lower=1.2, upper=2.0), "lower",
     "exclude the mean"),
    (dict(distribution="normal", mean=3.0, sigma=0.1, lower=1.2, upper=2.0), "upper",
     "exclude the mean"),
    (dict(distribution="lognormal", median=1.0, sigma=-1.0), "sigma", "negative sigma"),
    (dict(distribution="tolerance", nominal=1.0, tolerance=0.1, sigma_fraction=-0.3),
     "sigma_fraction", "negative sigma"),
    (dict(distribution="uniform", lower=2.0, upper=1.0), "upper", "not above"),
    (dict(distribution="gauss", mean=1.0, sigma=1.0), "distribution", "unknown distribution"),
    (dict(distribution="normal", mean=1.0, sigma=1.0, sd=1.0), "sd", "unknown field"),
    (dict(distribution="normal", mean=1.0), "mean", None),
])
def test_bad_distributions(table, field, words):
    with pytest.raises(InputError) as exc:
        dist(**table)
    msg = exc.value.message()
    assert "\n" not in msg and msg.startswith("test.toml: parameters.x")
    if field == "mean" and words is None:
        assert "sigma" in msg and "required" in msg
    else:
        assert f"parameters.x.{field}" in msg and words in msg
