"""Numeric twins of :mod:`symspiral.symbolic.functions` (numpy, vectorized; mpmath for verification).

Near x = 0 both use the Taylor series; elsewhere the defining formula.  The switch points are
chosen so that the formula's cancellation error stays below ~1e-16 relative where it is used:
``log1p(x)/x`` has no cancellation (log1p is accurate for small x); ``dlog1p_x`` loses about
2·eps/|x| to cancellation in its formula, so below |x| = 0.5 it sums 64 series terms instead
(truncation < 0.5**64).
"""

from __future__ import annotations

import numpy as np

__all__ = ["log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x", "expm1_x", "dexpm1_x", "mp_log1p_x", "mp_dlog1p_x", "mp_powm1_x", "mp_dpowm1_x", "mp_expm1_x", "mp_dexpm1_x"]

_N = 64
_K = np.arange(1, _N + 1)
# dlog1p_x(x) = sum_{k>=1} (-1)^k k/(k+1) x^(k-1); coefficients highest power first for np.polyval
_D_COEF = ((-1.0) ** _K * _K / (_K + 1.0))[::-1]


def log1p_x(x):
    """``log(1 + x) / x`` with the value 1 at x = 0; arrays in, arrays out."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-8
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - 0.5 * x + x * x / 3.0, np.log1p(safe) / safe)


def dlog1p_x(x):
    """Derivative of :func:`log1p_x`, ``(1/(1+x) - log1p(x)/x)/x``, -1/2 at x = 0."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 0.5
    safe = np.where(small, 1.0, x)
    direct = (1.0 / (1.0 + safe) - np.log1p(safe) / safe) / safe
    return np.where(small, np.polyval(_D_COEF, x), direct)


def mp_log1p_x(x):
    """mpmath version of :func:`log1p_x` at the working precision."""
    import mpmath as mp

    x = mp.mpmathify(x)
    if x == 0:
        return mp.mpf(1)
    return mp.log1p(x) / x


def mp_dlog1p_x(x):
    """mpmath version of :func:`dlog1p_x`: the formula with guard digits (exact series at 0)."""
    import mpmath as mp

    x = mp.mpmathify(x)
    if x == 0:
        return mp.mpf(-1) / 2
    with mp.workdps(mp.mp.dps + 20 + int(max(0, -mp.log10(abs(x))))):
        return +((1 / (1 + x) - mp.log1p(x) / x) / x)


def _series_or_formula(x, cut, series, formula):
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < cut
    safe = np.where(small, cut * 2.0, x)
    with np.errstate(all="ignore"):
        direct = formula(safe)
    return np.where(small, series(np.where(small, x, 0.0)), direct)


def _pow_coeffs(q: float, n: int = _N + 1):
    """c_j = binom(q, j)/q for j = 1..n (c_1 = 1): powm1_x(x, q) = Σ c_j x^(j−1)."""
    c = np.empty(n)
    c[0] = 1.0
    for j in range(1, n):
        c[j] = c[j - 1] * (q - j) / (j + 1)
    return c


def powm1_x(x, q):
    """``((1+x)**q − 1)/(q x)``: 1 at x = 0, ``log1p(x)/x`` at q = 0; 64-term series for |x| < 0.5."""
    q = float(q)
    if q == 0.0:
        return log1p_x(x)
    c = _pow_coeffs(q)
    return _series_or_formula(
        x, 0.5, lambda z: np.polyval(c[::-1], z), lambda z: np.expm1(q * np.log1p(z)) / (q * z)
    )


def dpowm1_x(x, q):
    """∂/∂x of :func:`powm1_x`: ``((1+x)**(q−1) − powm1_x(x, q))/x``; series for |x| < 0.5."""
    q = float(q)
    if q == 0.0:
        return dlog1p_x(x)
    c = _pow_coeffs(q)
    d = (np.arange(1, len(c)) * c[1:])  # coefficients of x^(j-2), j = 2..n
    return _series_or_formula(
        x, 0.5, lambda z: np.polyval(d[::-1], z),
        lambda z: (np.exp((q - 1) * np.log1p(z)) - np.expm1(q * np.log1p(z)) / (q * z)) / z,
    )


_FACT = np.cumprod(np.arange(1, _N + 3, dtype=float))  # 1!, 2!, ...


def expm1_x(y):
    """``expm1(y)/y``, 1 at y = 0 (no cancellation: expm1 is accurate for small y)."""
    return _series_or_formula(y, 1e-8, lambda z: 1.0 + z / 2.0 + z * z / 6.0, lambda z: np.expm1(z) / z)


def dexpm1_x(y):
    """Derivative of :func:`expm1_x`, ``(exp(y) − expm1(y)/y)/y``; series Σ k y^(k−1)/(k+1)! for |y| < 0.5."""
    k = np.arange(1, _N + 1)
    coef = k / _FACT[k]  # k/(k+1)!
    return _series_or_formula(
        y, 0.5, lambda z: np.polyval(coef[::-1], z), lambda z: (np.exp(z) - np.expm1(z) / z) / z
    )


def mp_powm1_x(x, q):
    import mpmath as mp

    x, q = mp.mpmathify(x), mp.mpmathify(q)
    if x == 0:
        return mp.mpf(1)
    if q == 0:
        return mp_log1p_x(x)
    return mp.expm1(q * mp.log1p(x)) / (q * x)


def mp_dpowm1_x(x, q):
    import mpmath as mp

    x, q = mp.mpmathify(x), mp.mpmathify(q)
    if x == 0:
        return (q - 1) / 2
    if q == 0:
        return mp_dlog1p_x(x)
    with mp.workdps(mp.mp.dps + 20 + int(max(0, -mp.log10(abs(x))))):
        return +((mp.power(1 + x, q - 1) - mp.expm1(q * mp.log1p(x)) / (q * x)) / x)


def mp_expm1_x(y):
    import mpmath as mp

    y = mp.mpmathify(y)
    return mp.mpf(1) if y == 0 else mp.expm1(y) / y


def mp_dexpm1_x(y):
    import mpmath as mp

    y = mp.mpmathify(y)
    if y == 0:
        return mp.mpf(1) / 2
    with mp.workdps(mp.mp.dps + 20 + int(max(0, -mp.log10(abs(y))))):
        return +((mp.exp(y) - mp.expm1(y) / y) / y)


def logdiv(a, b):
    """``log(b/a)/(b − a)`` (1/a at b = a); near b = a through log1p_x of the exact difference."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    r = b / a
    near = np.abs(r - 1.0) < 0.5
    with np.errstate(all="ignore"):
        far = np.log(r) / (b - a)
    return np.where(near, log1p_x(np.where(near, (b - a) / a, 0.0)) / a, far)


def dlogdiv_a(a, b):
    """∂/∂a of :func:`logdiv`: −log1p_x(x)/a² − dlog1p_x(x) b/a³ near b = a (x = (b−a)/a)."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    r = b / a
    near = np.abs(r - 1.0) < 0.5
    x = np.where(near, (b - a) / a, 0.0)
    with np.errstate(all="ignore"):
        far = (np.log(r) / (b - a) - 1.0 / a) / (b - a)
    return np.where(near, -log1p_x(x) / a**2 - dlog1p_x(x) * r / a**2, far)


def dlogdiv_b(a, b):
    """∂/∂b of :func:`logdiv`: dlog1p_x(x)/a² near b = a."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    r = b / a
    near = np.abs(r - 1.0) < 0.5
    x = np.where(near, (b - a) / a, 0.0)
    with np.errstate(all="ignore"):
        far = (1.0 / b - np.log(r) / (b - a)) / (b - a)
    return np.where(near, dlog1p_x(x) / a**2, far)


def mp_logdiv(a, b):
    import mpmath as mp

    a, b = mp.mpmathify(a), mp.mpmathify(b)
    # log1p of the exact difference: log(b/a) would round b/a first and lose the digits of b − a
    return 1 / a if a == b else mp.log1p((b - a) / a) / (b - a)


def _mp_guarded(f, a, b):
    import mpmath as mp

    a, b = mp.mpmathify(a), mp.mpmathify(b)
    gap = abs((b - a) / a)
    with mp.workdps(mp.mp.dps + 20 + int(max(0, -mp.log10(gap))) if gap else mp.mp.dps):
        return +f(a, b)


def mp_dlogdiv_a(a, b):
    import mpmath as mp

    if mp.mpmathify(a) == mp.mpmathify(b):
        return -1 / (2 * mp.mpmathify(a) ** 2)
    return _mp_guarded(lambda a, b: (mp.log(b / a) / (b - a) - 1 / a) / (b - a), a, b)


def mp_dlogdiv_b(a, b):
    import mpmath as mp

    if mp.mpmathify(a) == mp.mpmathify(b):
        return -1 / (2 * mp.mpmathify(a) ** 2)
    return _mp_guarded(lambda a, b: (1 / b - mp.log(b / a) / (b - a)) / (b - a), a, b)
