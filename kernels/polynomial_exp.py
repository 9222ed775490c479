"""exp(x) as straight-line arithmetic, so that node loops which call it can be
SIMD-vectorised by the compiler (a call into libm cannot).

Method (Cody-Waite): x = k ln 2 + r with k = round(x / ln 2) and ln 2 split
into a high part with trailing zero bits and a low part, so k ln2_hi and
r = x - k ln2_hi are exact; |r| <= ln 2 / 2 (plus 2e-7); exp(r) by its Taylor
polynomial to r^13 (truncation 0.347^14 / 14! = 4e-18 relative), Horner;
exp(-k ln2_lo) = 1 - d + d^2/2 (|d| < 1.4e-7, next term < 5e-22); 2^k by
building the float's exponent bits. Arguments below MIN_ARG give exactly 0
(exp(-708) ~ 3e-308 is the last normal), above MAX_ARG they are clamped.
Within 2 ulp of libm over [-708, 709] (tests/kernels/test_polynomial_exp.py).
"""
import taichi as ti

LN2_HI = 6.93147180369123816490e-01    # ln 2, 32 significant bits (k ln2_hi exact for |k| < 2^20)
LN2_LO = 1.90821492927058770002e-10    # ln 2 - LN2_HI
INV_LN2 = 1.44269504088896338700e+00   # 1 / ln 2
MIN_ARG = -708.0                       # below: 0 (the result would be subnormal)
MAX_ARG = 709.0                        # above: clamped (exp(709.78) overflows)
_TAYLOR = [1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0,
           1.0 / 362880.0, 1.0 / 40320.0, 1.0 / 5040.0, 1.0 / 720.0, 1.0 / 120.0,
           1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0]   # 1/13! ... 1/0!, highest first


@ti.func
def exp_poly(x: ti.f64) -> ti.f64:
    """exp(x) [-] of a float64, branch-free (see the module docstring)."""
    xc = ti.min(ti.max(x, MIN_ARG), MAX_ARG)
    k = ti.floor(xc * INV_LN2 + 0.5)
    r = xc - k * LN2_HI            # exact: k LN2_HI has <= 43 bits, and r is a small difference
    p = _TAYLOR[0]
    for i in ti.static(range(1, len(_TAYLOR))):
        p = p * r + _TAYLOR[i]
    # exp(-k LN2_LO) as a factor of its own: folded into r, the compiler's fast-math
    # reassociation merged LN2_HI and LN2_LO back into one rounded ln 2 (360 ulp at |x| = 700)
    d = k * LN2_LO
    p = p * (1.0 - d * (1.0 - 0.5 * d))
    scale = ti.bit_cast((ti.cast(k, ti.i64) + 1023) << 52, ti.f64)
    out = p * scale
    if x < MIN_ARG:
        out = 0.0
    return out


@ti.kernel
def exp_poly_batch(x: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """exp_poly of every x[i] into out[i] (for the tests)."""
    for i in range(x.shape[0]):
        out[i] = exp_poly(x[i])
