"""Greenwood-Tripp asperity contact of two rough surfaces [Greenwood & Tripp 1970].

Models the nominal pressure carried by elastically deformed asperity summits
and the contact area fraction as functions of the nominal gap h between the
mean planes (thesis ch. 4.9.3, eq. 45-50, with the exact statistical functions
instead of the thesis's polynomial fit of eq. 48):

    p_c(h)   = (16 sqrt(2) pi / 15) (eta_s beta sigma_s)^2 sqrt(sigma_s / beta) E' F_5/2(h / sigma_s)   [Pa]
    A_c / A  = pi^2 (eta_s beta sigma_s)^2 F_2(h / sigma_s)                                           [-]
    1/E'     = (1 - nu1^2)/E1 + (1 - nu2^2)/E2        (eq. 47; Table 17's E' = 77 GPa confirms it)
    F_n(l)   = (1/sqrt(2 pi)) int_l^inf (s - l)^n exp(-s^2/2) ds

with eta_s the asperity (summit) density [m^-2] (~1e10, the thesis tables
print the exponent as -9), beta the summit radius [m], sigma_s the composite
summit height standard deviation [m]. Eq. 45-46 multiply to the same
constant. Contact friction is Coulomb, eq. 49: F = mu_ct W_ct.

F_2 has the closed form (1/2)(l^2 + 1) erfc(l/sqrt 2) - (l/sqrt(2 pi)) exp(-l^2/2);
Taichi has no erf, so :func:`erfc` is implemented here (series / continued
fraction, ~1e-13 relative). F_5/2 needs modified Bessel functions, so the
kernels interpolate a dense table of ln F_5/2 built once on the Python side by
:func:`f52_table` from the exact closed form

    F_5/2(l) = exp(-l^2/4) l^(3/2) / (8 sqrt pi) [(2 l^2 + 3) K_3/4(l^2/4) - (2 l^2 + 5) K_1/4(l^2/4)],

(F_5/2(0) = 2^(3/4) Gamma(7/4) / sqrt(2 pi)) with 4-point Lagrange (cubic)
interpolation of ln F on a uniform grid of step ``F52_DLAM`` on
[0, ``F52_LAM_MAX``]: about 1e-10 relative error, and F_5/2 = 0 beyond
``F52_LAM_MAX`` (there F_5/2 < 1e-15). Negative gaps (l < 0) are clamped to
l = 0 (the model's h > 0 always; heavier overlap needs a plasticity model).
"""
import math
from functools import lru_cache

import numpy as np
import taichi as ti

F52_LAM_MAX = 8.0   # table end and contact cutoff, l = h / sigma_s [-]
F52_DLAM = 0.01     # table step [-]
F52_N = int(round(F52_LAM_MAX / F52_DLAM)) + 1  # 801 entries

from . import polynomial_exp as pe
from .contact_constants import GT_PRESSURE_CONST, composite_modulus  # noqa: F401
_SQRT_PI = math.sqrt(math.pi)
_SQRT_2PI = math.sqrt(2.0 * math.pi)
_ERFC_SERIES_TERMS = 60
_ERFC_CF_TERMS = 60


def f52_exact(lam):
    """Exact F_5/2 [-] of lam >= 0 (NumPy, via scipy.special.kve). Python side only."""
    from scipy.special import gamma, kve

    lam = np.asarray(lam, dtype=np.float64)
    out = np.empty_like(lam)
    zero = lam <= 0.0
    out[zero] = 2.0**0.75 * gamma(1.75) / _SQRT_2PI
    l = lam[~zero]
    z = 0.25 * l * l
    # exp(-l^2/4) K_nu(l^2/4) = exp(-l^2/2) kve(nu, l^2/4): no underflow at large l
    br = (2.0 * l * l + 3.0) * kve(0.75, z) - (2.0 * l * l + 5.0) * kve(0.25, z)
    out[~zero] = np.exp(-0.5 * l * l) * l**1.5 / (8.0 * _SQRT_PI) * br
    return out


@lru_cache(maxsize=1)
def _f52_table_cached():
    lam = np.linspace(0.0, F52_LAM_MAX, F52_N)
    tab = np.log(f52_exact(lam))
    tab.setflags(write=False)
    return tab


def f52_table() -> np.ndarray:
    """Table of ln F_5/2 on lam = 0, F52_DLAM, ..., F52_LAM_MAX, shape (F52_N,), float64.

    Pass it (C-contiguous, as returned) to every kernel that evaluates contact.
    """
    return np.array(_f52_table_cached())


@ti.func
def erfc(x):
    """Complementary error function erfc(x) [-] of a float64 x.

    |x| < 2: erf from the everywhere-positive series
    erf(x) = (2/sqrt pi) exp(-x^2) sum_n 2^n x^(2n+1) / (1*3*...*(2n+1)) (no
    cancellation); |x| >= 2: Laplace's continued fraction evaluated bottom-up
    with a fixed number of terms. Relative error ~1e-13 or better.
    """
    ax = ti.abs(x)
    val = 0.0
    if ax < 2.0:
        term = ax
        acc = ax
        for n in range(1, _ERFC_SERIES_TERMS):
            term = term * 2.0 * ax * ax / (2.0 * n + 1.0)
            acc = acc + term
        val = 1.0 - 2.0 / _SQRT_PI * ti.exp(-ax * ax) * acc
    else:
        t = ax
        for j in range(_ERFC_CF_TERMS):
            k = _ERFC_CF_TERMS - j
            t = ax + (0.5 * k) / t
        val = ti.exp(-ax * ax) / _SQRT_PI / t
    if x < 0.0:
        val = 2.0 - val
    return val


@ti.func
def f2(lam):
    """Greenwood-Tripp F_2(lam) [-], exact closed form; lam = h/sigma_s clamped at 0."""
    l = ti.max(lam, 0.0)
    return 0.5 * (l * l + 1.0) * erfc(l / ti.sqrt(2.0)) - l / _SQRT_2PI * ti.exp(-0.5 * l * l)


@ti.func
def f52(lam, tab: ti.template()):
    """Greenwood-Tripp F_5/2(lam) [-] from the ln-table ``tab`` of :func:`f52_table`.

    Cubic (4-point Lagrange) interpolation of ln F_5/2, its exp as straight-line
    arithmetic (:mod:`polynomial_exp`, within 2 ulp of libm; no libm call in the contact
    sweeps: 4 % of the coupled pack's time); lam clamped at 0;
    0 for lam >= F52_LAM_MAX (the value of :func:`f52_with_slope`).
    """
    return f52_with_slope(lam, tab)[0]


@ti.func
def f52_with_slope(lam, tab: ti.template()) -> ti.math.vec2:
    """(F_5/2(lam), dF_5/2/dlam) [-] from the same interpolant as :func:`f52`.

    The slope is the derivative of the cubic in ln F_5/2 (exact for the
    interpolant, so force and stiffness stay consistent); both 0 for
    lam >= F52_LAM_MAX; lam clamped at 0 (slope of the interpolant there).
    """
    l = ti.max(lam, 0.0)
    val = 0.0
    slope = 0.0
    if l < F52_LAM_MAX:
        u = l / F52_DLAM
        i0 = ti.cast(ti.floor(u), ti.i32)
        j = ti.min(ti.max(i0 - 1, 0), F52_N - 4)
        t = u - j
        y0 = tab[j]
        y1 = tab[j + 1]
        y2 = tab[j + 2]
        y3 = tab[j + 3]
        lg = (-y0 * (t - 1.0) * (t - 2.0) * (t - 3.0) / 6.0
              + y1 * t * (t - 2.0) * (t - 3.0) / 2.0
              - y2 * t * (t - 1.0) * (t - 3.0) / 2.0
              + y3 * t * (t - 1.0) * (t - 2.0) / 6.0)
        dlg = (-y0 * (3.0 * t * t - 12.0 * t + 11.0) / 6.0
               + y1 * (3.0 * t * t - 10.0 * t + 6.0) / 2.0
               - y2 * (3.0 * t * t - 8.0 * t + 3.0) / 2.0
               + y3 * (3.0 * t * t - 6.0 * t + 2.0) / 6.0)
        val = pe.exp_poly(lg)
        slope = val * dlg / F52_DLAM
    return ti.math.vec2(val, slope)


@ti.func
def gt_pressure(h, sigma_s, density, beta, e_prime, tab: ti.template()):
    """Greenwood-Tripp asperity pressure p_c [Pa] at nominal gap h [m].

    sigma_s: composite summit height std [m]; density: asperity density eta_s
    [m^-2]; beta: summit radius [m]; e_prime: composite modulus E' [Pa]
    (1/E' = (1-nu1^2)/E1 + (1-nu2^2)/E2); tab: :func:`f52_table`.
    Returns 0 when density or e_prime is 0 (contact off).
    """
    nbs = density * beta * sigma_s
    k = GT_PRESSURE_CONST * nbs * nbs * ti.sqrt(sigma_s / beta) * e_prime
    return k * f52(h / sigma_s, tab)


@ti.func
def gt_area_ratio(h, sigma_s, density, beta):
    """Greenwood-Tripp real contact area fraction A_c/A [-] at nominal gap h [m]."""
    nbs = density * beta * sigma_s
    return math.pi * math.pi * nbs * nbs * f2(h / sigma_s)
