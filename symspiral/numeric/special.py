"""Numeric twins of :mod:`symspiral.symbolic.functions` (numpy, vectorized; mpmath for verification).

Near x = 0 both use the Taylor series; elsewhere the defining formula.  The switch points are
chosen so that the formula's cancellation error stays below ~1e-16 relative where it is used:
``log1p(x)/x`` has no cancellation (log1p is accurate for small x); ``dlog1p_x`` loses about
2·eps/|x| to cancellation in its formula, so below |x| = 0.5 it sums 64 series terms instead
(truncation < 0.5**64).
"""

from __future__ import annotations

import numpy as np

__all__ = ["log1p_x", "dlog1p_x", "mp_log1p_x", "mp_dlog1p_x"]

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
