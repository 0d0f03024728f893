r"""``atan_sqrt_x(z) = atan(√z)/√z`` continued through z = 0 (1 there) to ``atanh(√−z)/√−z`` for −1 < z < 0.

One analytic function, Σ_k (−z)^k/(2k + 1) = ∫_0^1 ds/(1 + z s²), covers both signs of the
discriminant of a quadratic denominator: for Q(τ) = α + βτ + γτ² without a zero on [0, t],

    ∫_0^t dτ/Q(τ) = (2t/(2α + βt)) · atan_sqrt_x(−D t²/(2α + βt)²),   D = β² − 4αγ,

(the arctan difference formula for D < 0, the artanh one for D > 0; 1 + z = 4αQ(t)/(2α + βt)²), so a
heading like that of a radius quadratic in arclength, ρ = a + (b − a)t², is finite on the circle
(z → 0, where the arctan and the artanh forms meet) with no switch between forms there.
``datan_sqrt_x(z) = (1/(1 + z) − atan_sqrt_x(z))/(2z)`` is its derivative (−1/3 at z = 0).
Series (64 terms for |z| < 1/2, truncation below 2⁻⁶⁴), the formulas beyond.  Enclosures: Arb complex
balls (series with a tail bound near 0, the arctan form for Re z > 0 and the artanh form for
−1 < Re z ≤ 0, each away from its branch cut), and real balls from the values at the ends (on (−1, ∞)
atan_sqrt_x = ∫_0^1 ds/(1 + zs²) decreases and its derivative increases); no mpmath ``iv`` form.
"""

from __future__ import annotations

import numpy as np

from ._forms import (SERIES_TERMS, acb_nan, acb_near_zero, acb_series, acb_terms, arb_monotone, guarded_dps,
                     log_samples, series_or_formula, sympy_function)
from .record import SpecialFunction, c_array

__all__ = ["atan_sqrt_x", "datan_sqrt_x", "mp_atan_sqrt_x", "mp_datan_sqrt_x", "ATAN_SQRT_X", "DATAN_SQRT_X"]

CUT = 0.5


def atan_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of z^0 … z^{n−1} of atan_sqrt_x: (−1)^k/(2k + 1)."""
    k = np.arange(n)
    return (-1.0) ** k / (2 * k + 1.0)


def datan_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of z^0 … z^{n−1} of datan_sqrt_x: (−1)^(k+1) (k + 1)/(2k + 3)."""
    k = np.arange(n)
    return (-1.0) ** (k + 1) * (k + 1.0) / (2 * k + 3.0)


_HIGH = atan_coefficients()[::-1]
_D_HIGH = datan_coefficients()[::-1]


def _formula(z):
    s = np.sqrt(np.abs(z))
    return np.where(z > 0, np.arctan(s) / s, np.arctanh(np.minimum(s, 1.0)) / s)


def atan_sqrt_x(z):
    """``atan(√z)/√z`` (z > 0), ``atanh(√−z)/√−z`` (−1 < z < 0), 1 at z = 0."""
    return series_or_formula(z, CUT, lambda x: np.polyval(_HIGH, x), _formula)


def datan_sqrt_x(z):
    """Derivative of :func:`atan_sqrt_x`: ``(1/(1 + z) − atan_sqrt_x(z))/(2z)``."""
    return series_or_formula(z, CUT, lambda x: np.polyval(_D_HIGH, x),
                             lambda x: (1.0 / (1.0 + x) - _formula(x)) / (2.0 * x))


def _mp_f(z):
    import mpmath as mp

    if z == 0:
        return mp.mpf(1)
    s = mp.sqrt(abs(z))
    return mp.atan(s) / s if z > 0 else mp.atanh(s) / s


def mp_atan_sqrt_x(z):
    import mpmath as mp

    return _mp_f(mp.mpmathify(z))


def mp_datan_sqrt_x(z):
    import mpmath as mp

    z = mp.mpmathify(z)
    if z == 0:
        return -mp.mpf(1) / 3
    with mp.workdps(guarded_dps(z)):
        return +((1 / (1 + z) - _mp_f(z)) / (2 * z))


C_ATAN = c_array("SYMSPIRAL_ATANSQ_COEF", _HIGH) + f"""static inline double atan_sqrt_x(double z) {{
    if (fabs(z) < {CUT!r}) return symspiral_poly(SYMSPIRAL_ATANSQ_COEF, {SERIES_TERMS}, z);
    if (z > 0.0) {{ double s = sqrt(z); return atan(s) / s; }}
    {{ double s = sqrt(-z); return atanh(s) / s; }}
}}
"""
C_DATAN = c_array("SYMSPIRAL_DATANSQ_COEF", _D_HIGH) + f"""static inline double datan_sqrt_x(double z) {{
    if (fabs(z) < {CUT!r}) return symspiral_poly(SYMSPIRAL_DATANSQ_COEF, {SERIES_TERMS}, z);
    return (1.0 / (1.0 + z) - atan_sqrt_x(z)) / (2.0 * z);
}}
"""


def _def_atan(z):
    import sympy as sp

    return sp.Piecewise((sp.atan(sp.sqrt(z)) / sp.sqrt(z), z > 0), (sp.atanh(sp.sqrt(-z)) / sp.sqrt(-z), True))


def _def_datan(z):
    import sympy as sp

    return (1 / (1 + z) - _def_atan(z)) / (2 * z)


def _samples():
    z = log_samples(-15, np.log10(0.95), 40, negative=True)
    return (np.concatenate([z, [0.4999, 0.5001, -0.4999, -0.5001, 3.0, 40.0, 1e6]]),)


def _acb_f(z):
    """atan(√z)/√z on a ball away from 0 (Re(1 + z) > 0), else NaN."""
    if not (1 + z).real > 0 or z.abs_lower() == 0:
        return acb_nan()
    if z.real > 0:
        r = z.sqrt()
        return r.atan() / r
    w = (-z).sqrt()
    return w.atanh() / w


def acb_atan_sqrt_x(z):
    """atan(√z)/√z (1 at 0): Σ (−z)^j/(2j + 1), |c_j| ≤ 1 near 0."""
    import flint

    z = flint.acb(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        return acb_series(z, lambda j: flint.arb((-1) ** j) / (2 * j + 1), N, 1, 1)
    return _acb_f(z)


def acb_datan_sqrt_x(z):
    """(1/(1 + z) − atan_sqrt_x(z))/(2z) (−1/3 at 0): Σ (−1)^(j+1) (j + 1)/(2j + 3) z^j, |c_j| ≤ 1."""
    import flint

    z = flint.acb(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        return acb_series(z, lambda j: flint.arb((-1) ** (j + 1) * (j + 1)) / (2 * j + 3), N, 1, 1)
    f = _acb_f(z)
    return (1 / (1 + z) - f) / (2 * z)


def arb_atan_sqrt_x(x):
    return arb_monotone(x, lambda p: acb_atan_sqrt_x(p).real)


def arb_datan_sqrt_x(x):
    return arb_monotone(x, lambda p: acb_datan_sqrt_x(p).real)


ATAN_SQRT_X = SpecialFunction(
    name="atan_sqrt_x", nargs=1, definition=_def_atan, numpy=atan_sqrt_x, mpmath=mp_atan_sqrt_x, c=C_ATAN,
    limit=lambda z: 1 if z.is_zero else None, derivatives=(lambda z: sympy_function("datan_sqrt_x")(z),),
    series_limit=CUT, arb=arb_atan_sqrt_x, acb=acb_atan_sqrt_x, samples=_samples,
    doc="atan(√z)/√z, atanh(√−z)/√−z for z < 0, 1 at z = 0")

DATAN_SQRT_X = SpecialFunction(
    name="datan_sqrt_x", nargs=1, definition=_def_datan, numpy=datan_sqrt_x, mpmath=mp_datan_sqrt_x, c=C_DATAN,
    c_needs=("atan_sqrt_x",),
    limit=lambda z: -__import__("sympy").Rational(1, 3) if z.is_zero else None,
    # d/dz [(1/(1+z) − f)/(2z)] = (−1/(1+z)² − 3 f')/(2z), f' = datan_sqrt_x
    derivatives=(lambda z: (-1 / (1 + z) ** 2 - 3 * sympy_function("datan_sqrt_x")(z)) / (2 * z),),
    series_limit=CUT, arb=arb_datan_sqrt_x, acb=acb_datan_sqrt_x, samples=_samples, real=True,
    doc="d/dz atan_sqrt_x, −1/3 at z = 0")

#: registered by :mod:`.registry`, in this order
RECORDS = (ATAN_SQRT_X, DATAN_SQRT_X)
