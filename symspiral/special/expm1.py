r"""``expm1_x(y) = (e^y − 1)/y`` and its derivative ``dexpm1_x``, 1 and 1/2 at y = 0.

The heading of Nielsen's spiral (the log-aesthetic family at α = 0) is ``L t · expm1_x(y t)``-shaped.
Series: ``expm1_x = Σ_k y^k/(k+1)!``, ``dexpm1_x = Σ_{k≥1} k y^{k−1}/(k+1)!`` (coefficients from
:func:`expm1_coefficients`).  ``expm1(y)/y`` has no cancellation (three series terms below
|y| = 1e-8 only avoid 0/0); ``dexpm1_x``'s formula loses about 2 eps/|y|: the 64-term series
below |y| = 1/2.  No interval enclosures (no family that is certified uses them).
"""

from __future__ import annotations

import math

import numpy as np

from ._forms import SERIES_TERMS, guarded_dps, log_samples, se_horner, se_switch, series_or_formula, sympy_function
from .record import SpecialFunction, c_array

__all__ = ["expm1_x", "dexpm1_x", "mp_expm1_x", "mp_dexpm1_x", "expm1_coefficients", "dexpm1_coefficients"]

SMALL = 1e-8
CUT = 0.5
_FACT = np.array([float(math.factorial(k)) for k in range(SERIES_TERMS + 3)])  # 0!, 1!, ...


def expm1_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of y^0 … y^{n−1} of expm1_x: 1/(k+1)!."""
    return 1.0 / _FACT[1 : n + 1]


def dexpm1_coefficients(n: int = SERIES_TERMS) -> np.ndarray:
    """Coefficients of y^0 … y^{n−1} of dexpm1_x: (k+1)/(k+2)!."""
    k = np.arange(1, n + 1)
    return k / _FACT[k + 1]


_D_HIGH = dexpm1_coefficients()[::-1]


def expm1_x(y):
    """``expm1(y)/y``, 1 at y = 0."""
    return series_or_formula(y, SMALL, lambda z: 1.0 + z / 2.0 + z * z / 6.0, lambda z: np.expm1(z) / z)


def dexpm1_x(y):
    """Derivative of :func:`expm1_x`, ``(e^y − expm1(y)/y)/y``; the series for |y| < 1/2."""
    return series_or_formula(y, CUT, lambda z: np.polyval(_D_HIGH, z), lambda z: (np.exp(z) - np.expm1(z) / z) / z)


def mp_expm1_x(y):
    import mpmath as mp

    y = mp.mpmathify(y)
    return mp.mpf(1) if y == 0 else mp.expm1(y) / y


def mp_dexpm1_x(y):
    import mpmath as mp

    y = mp.mpmathify(y)
    if y == 0:
        return mp.mpf(1) / 2
    with mp.workdps(guarded_dps(y)):
        return +((mp.exp(y) - mp.expm1(y) / y) / y)


C_EXPM1 = f"""static inline double expm1_x(double y) {{
    if (fabs(y) < {SMALL!r}) return 1.0 + y / 2.0 + y * y / 6.0;
    return expm1(y) / y;
}}
"""
C_DEXPM1 = c_array("SYMSPIRAL_DEXPM1_COEF", _D_HIGH) + f"""static inline double dexpm1_x(double y) {{
    if (fabs(y) < {CUT!r}) return symspiral_poly(SYMSPIRAL_DEXPM1_COEF, {SERIES_TERMS}, y);
    return (exp(y) - expm1(y) / y) / y;
}}
"""


def se_expm1_x(y):
    import symengine as se

    return se_switch(se_horner(expm1_coefficients()[::-1], y), y, (se.exp(y) - 1) / y)


def se_dexpm1_x(y):
    import symengine as se

    return se_switch(se_horner(_D_HIGH, y), y, (se.exp(y) - (se.exp(y) - 1) / y) / y)


def _def_expm1(y):
    import sympy as sp

    return (sp.exp(y) - 1) / y


def _def_dexpm1(y):
    import sympy as sp

    return (sp.exp(y) - (sp.exp(y) - 1) / y) / y


def _samples():
    y = log_samples(-15, np.log10(30.0), 60)
    return (np.concatenate([y, [0.4999, 0.5001, -0.4999, -0.5001]]),)


def _half(y):
    import sympy as sp

    return sp.Rational(1, 2) if y.is_zero else None


from ._forms import acb_nan, acb_near_zero, acb_series, acb_terms  # noqa: E402


def acb_expm1_x(y):
    """(e^y − 1)/y (1 at 0): Σ y^j/(j+1)!, term ratio ≤ 1/(N+2) beyond N."""
    import flint

    y = flint.acb(y)
    u = acb_near_zero(y)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        head = flint.arb(1) / flint.arb(N + 1).gamma() / (N + 1)  # 1/(N+1)!
        return acb_series(y, lambda j: flint.arb(1) / flint.arb(j + 2).gamma(), N, head, flint.arb(1) / (N + 2))
    if y.abs_lower() == 0:
        return acb_nan()
    return y.expm1() / y


def acb_dexpm1_x(y):
    """(e^y − expm1_x(y))/y (1/2 at 0): Σ (j+1) y^j/(j+2)!, term ratio ≤ 1/(N+1) beyond N."""
    import flint

    y = flint.acb(y)
    u = acb_near_zero(y)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        head = flint.arb(N + 1) / flint.arb(N + 3).gamma()
        return acb_series(y, lambda j: flint.arb(j + 1) / flint.arb(j + 3).gamma(), N, head, flint.arb(1) / (N + 1))
    if y.abs_lower() == 0:
        return acb_nan()
    return (y.exp() - y.expm1() / y) / y


EXPM1_X = SpecialFunction(
    name="expm1_x", nargs=1, definition=_def_expm1, numpy=expm1_x, mpmath=mp_expm1_x, c=C_EXPM1,
    limit=lambda y: 1 if y.is_zero else None, derivatives=(lambda y: sympy_function("dexpm1_x")(y),),
    series_limit=SMALL, symengine=se_expm1_x, acb=acb_expm1_x, samples=_samples, doc="(e^y − 1)/y, 1 at y = 0")

DEXPM1_X = SpecialFunction(
    name="dexpm1_x", nargs=1, definition=_def_dexpm1, numpy=dexpm1_x, mpmath=mp_dexpm1_x, c=C_DEXPM1,
    limit=_half, series_limit=CUT, symengine=se_dexpm1_x, acb=acb_dexpm1_x, samples=_samples, real=False,
    doc="d/dy expm1_x, 1/2 at y = 0")

#: registered by :mod:`.registry`, in this order
RECORDS = (EXPM1_X, DEXPM1_X)
