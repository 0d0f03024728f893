r"""``log1p_x(x) = log(1 + x)/x`` and its derivative ``dlog1p_x``, continued by 1 and −1/2 at x = 0.

``log1p_x`` turns the log-spiral heading ``(L/Δρ) log(ρ_b/ρ_a)`` into a form finite on the circle
Δρ → 0 (Kuroda et al. 1998, eqs. (6), (10) as printed divide by Δρ).  Both are monotone on (−1, ∞)
(``log1p_x(x) = ∫_0^1 dt/(1 + xt)`` decreases, ``dlog1p_x`` increases), which gives their interval
enclosures from the values at an interval's ends.

Series (coefficients from :func:`log1p_coefficients`, checked against sympy's series of the
definition): ``log1p_x = Σ_k (−x)^k/(k+1)``, ``dlog1p_x = Σ_{k≥1} (−1)^k k/(k+1) x^{k−1}``.
Switches in double precision: ``log1p_x`` has no cancellation in ``log1p(x)/x`` (three series terms
below |x| = 1e-8 only avoid the division by zero); ``dlog1p_x``'s formula loses about 2 eps/|x|, so
below |x| = 1/2 the 64-term series is summed (truncation below 2⁻⁶⁴).
"""

from __future__ import annotations

import numpy as np

from ._forms import (SERIES_TERMS, arb_monotone, arb_series_terms, guarded_dps, iv_monotone, iv_point,
                     iv_series_terms, log_samples, se_horner, se_switch, sympy_function)
from .record import SpecialFunction, c_array

__all__ = ["log1p_x", "dlog1p_x", "mp_log1p_x", "mp_dlog1p_x", "iv_log1p_x", "iv_dlog1p_x", "arb_log1p_x",
           "arb_dlog1p_x", "log1p_coefficients", "dlog1p_coefficients", "LOG1P_X", "DLOG1P_X"]

SMALL = 1e-8  # log1p_x: the three-term series below
CUT = 0.5  # dlog1p_x: the 64-term series below


def log1p_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of x^0 … x^{n−1} of log1p_x: (−1)^k/(k+1)."""
    k = np.arange(n)
    return (-1.0) ** k / (k + 1.0)


def dlog1p_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of x^0 … x^{n−1} of dlog1p_x: (−1)^{k+1} (k+1)/(k+2)."""
    k = np.arange(1, n + 1)
    return (-1.0) ** k * k / (k + 1.0)


_D_HIGH = dlog1p_coefficients()[::-1]  # highest power first (np.polyval, Horner)


# ---------------------------------------------------------------- numpy
def log1p_x(x):
    """``log(1 + x)/x`` with the value 1 at x = 0; arrays in, arrays out."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < SMALL
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - 0.5 * x + x * x / 3.0, np.log1p(safe) / safe)


def dlog1p_x(x):
    """Derivative of :func:`log1p_x`, ``(1/(1+x) − log1p(x)/x)/x``, −1/2 at x = 0."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < CUT
    safe = np.where(small, 1.0, x)
    direct = (1.0 / (1.0 + safe) - np.log1p(safe) / safe) / safe
    return np.where(small, np.polyval(_D_HIGH, x), direct)


# ---------------------------------------------------------------- mpmath
def mp_log1p_x(x):
    """mpmath form of :func:`log1p_x` at the working precision."""
    import mpmath as mp

    x = mp.mpmathify(x)
    return mp.mpf(1) if x == 0 else mp.log1p(x) / x


def mp_dlog1p_x(x):
    """mpmath form of :func:`dlog1p_x`: the formula with guard digits (exact at 0)."""
    import mpmath as mp

    x = mp.mpmathify(x)
    if x == 0:
        return mp.mpf(-1) / 2
    with mp.workdps(guarded_dps(x)):
        return +((1 / (1 + x) - mp.log1p(x) / x) / x)


# ---------------------------------------------------------------- C
C_LOG1P = f"""static inline double log1p_x(double x) {{
    if (fabs(x) < {SMALL!r}) return 1.0 - 0.5 * x + x * x / 3.0;
    return log1p(x) / x;
}}
"""
C_DLOG1P = c_array("SYMSPIRAL_DLOG1P_COEF", _D_HIGH) + f"""static inline double dlog1p_x(double x) {{
    if (fabs(x) < {CUT!r}) return symspiral_poly(SYMSPIRAL_DLOG1P_COEF, {SERIES_TERMS}, x);
    return (1.0 / (1.0 + x) - log1p(x) / x) / x;
}}
"""


# ---------------------------------------------------------------- symengine (no log1p there)
def se_log1p_x(x):
    import symengine as se

    return se_switch(se_horner(log1p_coefficients()[::-1], x), x, se.log(1 + x) / x)


def se_dlog1p_x(x):
    import symengine as se

    return se_switch(se_horner(_D_HIGH, x), x, (1 / (1 + x) - se.log(1 + x) / x) / x)


# ---------------------------------------------------------------- mpmath iv
def _iv_log1p_series(t, tm):
    """Σ_{k<N} (−t)^k/(k+1) ± |t|^N/((N+1)(1−|t|)), |t| < 1/8."""
    from mpmath import iv

    N = iv_series_terms(tm)
    s, p = iv.mpf(0), iv.mpf(1)
    for k in range(N):
        s += p / (k + 1)
        p *= -t
    tail = (abs(t) ** N / ((N + 1) * (1 - abs(t)))).b
    return s + iv.mpf([-tail, tail])


def _iv_dlog1p_series(t, tm):
    """Σ_{1≤k≤N} (−1)^k k/(k+1) t^(k−1) ± |t|^N/(1−|t|), |t| < 1/8."""
    from mpmath import iv

    N = iv_series_terms(tm)
    s, p = iv.mpf(0), iv.mpf(1)
    for k in range(1, N + 1):
        s += (-1) ** k * iv.mpf(k) / (k + 1) * p
        p *= t
    tail = (abs(t) ** N / (1 - abs(t))).b
    return s + iv.mpf([-tail, tail])


def iv_log1p_x(x):
    """Interval enclosure of ``log(1+x)/x`` (decreasing on (−1, ∞); 1 at 0)."""
    from mpmath import iv

    return iv_monotone(x, lambda t: iv_point(t, _iv_log1p_series, lambda z: iv.log(1 + z) / z), False)


def iv_dlog1p_x(x):
    """Interval enclosure of ``(1/(1+x) − log(1+x)/x)/x`` (increasing on (−1, ∞); −1/2 at 0)."""
    from mpmath import iv

    return iv_monotone(x, lambda t: iv_point(t, _iv_dlog1p_series,
                                             lambda z: (1 / (1 + z) - iv.log(1 + z) / z) / z), True)


# ---------------------------------------------------------------- Arb
def _arb_log1p_point(t):
    """log(1+t)/t at an exact point t (series with tail bound for |t| < 1/8)."""
    import flint

    arb = flint.arb
    if t.is_zero():
        return arb(1)
    ta = abs(t)
    if ta < arb(1) / 8:
        N = arb_series_terms(float(ta.upper()), flint.ctx.prec)
        s, p = arb(0), arb(1)
        for k in range(N):
            s += p / (k + 1)
            p *= -t
        tail = ta**N / ((N + 1) * (1 - ta))
        return s + arb(0, tail.upper())
    return t.log1p() / t


def _arb_dlog1p_point(t):
    """(1/(1+t) − log(1+t)/t)/t at an exact point t (series with tail bound for |t| < 1/8)."""
    import flint

    arb = flint.arb
    ta = abs(t)
    if ta < arb(1) / 8:
        N = arb_series_terms(float(ta.upper()), flint.ctx.prec)
        s, p = arb(0), arb(1)
        for k in range(1, N + 1):
            s += (-1) ** k * arb(k) / (k + 1) * p
            p *= t
        tail = ta**N / (1 - ta)
        return s + arb(0, tail.upper())
    return (1 / (1 + t) - t.log1p() / t) / t


def arb_log1p_x(x):
    """Ball enclosure of ``log(1+x)/x`` (monotone on (−1, ∞))."""
    return arb_monotone(x, _arb_log1p_point)


def arb_dlog1p_x(x):
    """Ball enclosure of ``(1/(1+x) − log(1+x)/x)/x`` (monotone on (−1, ∞))."""
    return arb_monotone(x, _arb_dlog1p_point)


# ---------------------------------------------------------------- sympy and the records
def _def_log1p(x):
    import sympy as sp

    return sp.log(1 + x) / x


def _def_dlog1p(x):
    import sympy as sp

    return (1 / (1 + x) - sp.log(1 + x) / x) / x


def _samples():
    x = log_samples(-15, np.log10(0.95), 60)
    return (np.concatenate([x[x > -0.99], [0.4999, 0.5001, -0.4999, -0.5001, 3.0, 20.0, 1e3]]),)


from ._forms import acb_near_zero, acb_nan, acb_right_half, acb_series, acb_terms  # noqa: E402


def acb_log1p_x(z):
    """log(1+z)/z on a ball (1 at 0): Σ (−z)^j/(j+1), |c_j| ≤ 1; else log1p(z)/z (Re(1+z) > 0)."""
    import flint

    z = flint.acb(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        return acb_series(z, lambda j: flint.arb((-1) ** j) / (j + 1), N, 1, 1)
    if not acb_right_half(z) or z.abs_lower() == 0:
        return acb_nan()
    return z.log1p() / z


def acb_dlog1p_x(z):
    """(1/(1+z) − log1p_x(z))/z (−1/2 at 0): Σ (−1)^(j+1) (j+1)/(j+2) z^j, |c_j| ≤ 1."""
    import flint

    z = flint.acb(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        return acb_series(z, lambda j: flint.arb((-1) ** (j + 1) * (j + 1)) / (j + 2), N, 1, 1)
    if not acb_right_half(z) or z.abs_lower() == 0:
        return acb_nan()
    return (1 / (1 + z) - z.log1p() / z) / z


LOG1P_X = SpecialFunction(
    name="log1p_x", nargs=1, definition=_def_log1p, numpy=log1p_x, mpmath=mp_log1p_x, c=C_LOG1P,
    limit=lambda x: 1 if x.is_zero else None,
    derivatives=(lambda x: sympy_function("dlog1p_x")(x),),
    series_limit=SMALL, symengine=se_log1p_x, iv=iv_log1p_x, arb=arb_log1p_x, acb=acb_log1p_x,
    samples=_samples,
    doc="log(1 + x)/x, 1 at x = 0")

DLOG1P_X = SpecialFunction(
    name="dlog1p_x", nargs=1, definition=_def_dlog1p, numpy=dlog1p_x, mpmath=mp_dlog1p_x, c=C_DLOG1P,
    limit=lambda x: -__import__("sympy").Rational(1, 2) if x.is_zero else None,
    # d/dx [(1/(1+x) − f)/x] = (−1/(1+x)² − f')/x − (1/(1+x) − f)/x², f' = dlog1p_x
    derivatives=(lambda x: (-1 / (1 + x) ** 2 - 2 * sympy_function("dlog1p_x")(x)) / x,),
    series_limit=CUT, symengine=se_dlog1p_x, iv=iv_dlog1p_x, arb=arb_dlog1p_x, acb=acb_dlog1p_x,
    samples=_samples,
    doc="d/dx log1p_x, −1/2 at x = 0")

#: registered by :mod:`.registry`, in this order
RECORDS = (LOG1P_X, DLOG1P_X)
