"""Distributions and designs of a study: what values the varied case fields take.

A distribution is given by its inverse CDF (``ppf``) and draws in the field's
SI unit. A design gives the unit-cube samples (Monte-Carlo, Latin hypercube,
scrambled Sobol, the SALib Saltelli matrix) or the full-factorial grid; the
same seed always gives the same samples.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import InputError

DESIGNS = ("monte_carlo", "latin_hypercube", "sobol", "saltelli", "grid")
DISTRIBUTIONS = {
    # name: (required keys, optional keys)
    "normal": (("mean", "sigma"), ("lower", "upper")),
    "uniform": (("lower", "upper"), ()),
    "lognormal": (("sigma",), ("median", "mean")),
    "tolerance": (("nominal", "tolerance", "sigma_fraction"), ()),
}
U_EPS = 2.0 ** -53          # uniform samples are kept inside (0, 1): finite ppf


@dataclass(frozen=True)
class Distribution:
    """A one-dimensional distribution given by its inverse CDF (SI values)."""

    kind: str
    spec: dict

    def frozen(self):
        """The scipy.stats frozen distribution."""
        from scipy import stats

        s = self.spec
        if self.kind == "normal":
            lo = s.get("lower", -math.inf)
            hi = s.get("upper", math.inf)
            return stats.truncnorm((lo - s["mean"]) / s["sigma"], (hi - s["mean"]) / s["sigma"],
                                   loc=s["mean"], scale=s["sigma"])
        if self.kind == "uniform":
            return stats.uniform(loc=s["lower"], scale=s["upper"] - s["lower"])
        if self.kind == "lognormal":
            return stats.lognorm(s=s["sigma"], scale=self.median)
        if self.kind == "tolerance":
            k = 1.0 / s["sigma_fraction"]
            return stats.truncnorm(-k, k, loc=s["nominal"], scale=s["tolerance"] * s["sigma_fraction"])
        raise AssertionError(self.kind)

    @property
    def median(self) -> float:
        s = self.spec
        if self.kind == "lognormal":
            return s["median"] if "median" in s else s["mean"] * math.exp(-0.5 * s["sigma"] ** 2)
        return float(self.frozen().ppf(0.5))

    @property
    def nominal(self) -> float:
        """The value a study is built around (used to check the path on the base case)."""
        s = self.spec
        return {"normal": s.get("mean"), "tolerance": s.get("nominal")}.get(self.kind, self.median)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values at the probabilities ``u`` (kept inside (0, 1) so that every value is finite)."""
        return np.asarray(self.frozen().ppf(np.clip(u, U_EPS, 1.0 - U_EPS)), dtype=np.float64)


# ------------------------------------------------------------------ parsing
def parse_distribution(table, file: str, where: str) -> Distribution:
    """A distribution table of a study file -> Distribution (InputError on bad input)."""
    if not isinstance(table, dict):
        raise InputError(file, where, table, "expected a table", "distribution = ... with its fields")
    kind = table.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise InputError(file, f"{where}.distribution", kind, "unknown distribution",
                         "one of " + ", ".join(DISTRIBUTIONS))
    spec = _numbers(table, kind, file, where)
    _CHECKS[kind](spec, table, file, where)
    return Distribution(kind, spec)


def _numbers(table: dict, kind: str, file: str, where: str) -> dict:
    """The distribution's fields as floats: known, required ones present, finite numbers."""
    required, optional = DISTRIBUTIONS[kind]
    allowed = ("distribution",) + required + optional
    for key in table:
        if key not in allowed:
            raise InputError(file, f"{where}.{key}", table[key], f"unknown field for a {kind} "
                             "distribution", "fields: " + ", ".join(allowed))
    spec = {}
    for key in required + optional:
        if key not in table:
            if key in required:
                raise InputError(file, f"{where}.{key}", "<missing>", f"required for a {kind} "
                                 "distribution", "fields: " + ", ".join(allowed))
            continue
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(file, f"{where}.{key}", v, "expected a finite number")
        spec[key] = float(v)
    return spec


def _positive(spec, key, file, where, zero_reason, negative_reason, allowed="> 0"):
    if spec[key] <= 0:
        raise InputError(file, f"{where}.{key}", spec[key],
                         zero_reason if spec[key] == 0 else negative_reason, allowed)


def _check_normal(spec, table, file, where):
    _positive(spec, "sigma", file, where, "sigma must be positive", "negative sigma")
    lo, hi = spec.get("lower", -math.inf), spec.get("upper", math.inf)
    if not lo < hi:
        raise InputError(file, f"{where}.upper", spec["upper"], "upper truncation bound not "
                         "above the lower one", f"> {lo:g}")
    if not lo <= spec["mean"] <= hi:
        key = "lower" if spec["mean"] < lo else "upper"
        raise InputError(file, f"{where}.{key}", spec[key], f"truncation bounds [{lo:g}, {hi:g}] "
                         f"exclude the mean {spec['mean']:g}", "lower <= mean <= upper")


def _check_uniform(spec, table, file, where):
    if not spec["lower"] < spec["upper"]:
        raise InputError(file, f"{where}.upper", spec["upper"], "upper bound not above the "
                         "lower one", f"> {spec['lower']:g}")


def _check_lognormal(spec, table, file, where):
    _positive(spec, "sigma", file, where, "sigma of ln x must be positive", "negative sigma")
    given = [k for k in ("median", "mean") if k in spec]
    if len(given) != 1:
        raise InputError(file, where, table, "a lognormal distribution needs exactly one of "
                         "median or mean", "median = ... or mean = ...")
    _positive(spec, given[0], file, where, "must be positive for a lognormal distribution",
              "must be positive for a lognormal distribution")


def _check_tolerance(spec, table, file, where):
    _positive(spec, "tolerance", file, where, "tolerance must be positive", "negative tolerance",
              "> 0 (the band is nominal +/- tolerance)")
    _positive(spec, "sigma_fraction", file, where, "sigma fraction must be positive",
              "negative sigma", "> 0, e.g. 1/3: the band is +/- 3 sigma")


_CHECKS = {"normal": _check_normal, "uniform": _check_uniform, "lognormal": _check_lognormal,
           "tolerance": _check_tolerance}


# ------------------------------------------------------------------ designs
def design_rows(kind: str, n: int, d: int, grid_levels: list[int] | None = None) -> int:
    """Number of rows (samples run) of a design, computed without building it (exact integer).

    ``n`` is the sample count (saltelli: the base count N, N (d + 2) rows);
    a grid has the product of its levels."""
    if kind == "grid":
        return math.prod(grid_levels)
    if kind == "saltelli":
        return n * (d + 2)
    return n


def unit_samples(kind: str, n: int, d: int, seed: int) -> np.ndarray:
    """(rows, d) uniform samples in (0, 1) for a random design (same seed, same samples).

    ``n`` is the sample count; for ``saltelli`` the base count N and the rows are
    the SALib Saltelli matrix, N (d + 2) rows (no second-order terms)."""
    if kind == "monte_carlo":
        return np.random.default_rng(seed).random((n, d))
    if kind in ("latin_hypercube", "sobol"):
        from scipy.stats import qmc

        cls = qmc.LatinHypercube if kind == "latin_hypercube" else qmc.Sobol
        try:
            engine = cls(d=d, scramble=True, rng=seed)
        except TypeError:  # scipy < 1.15
            engine = cls(d=d, scramble=True, seed=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)   # Sobol balance needs 2^m samples
            return engine.random(n)
    if kind == "saltelli":
        from SALib.sample import sobol as salib_sobol

        problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return salib_sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
    raise AssertionError(kind)


def sample_table(kind: str, dists: list[Distribution], n: int, seed: int,
                 grid_values: list[np.ndarray] | None = None) -> np.ndarray:
    """(rows, d) parameter values of a design (SI, each column in its field's unit)."""
    if kind == "grid":
        mesh = np.meshgrid(*grid_values, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1).astype(np.float64)
    u = unit_samples(kind, n, len(dists), seed)
    return np.stack([dist.ppf(u[:, j]) for j, dist in enumerate(dists)], axis=1)
