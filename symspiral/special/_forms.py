"""Shared building blocks of the records' forms: series/formula switches in numpy and symengine,
the enclosure of a monotone function in mpmath ``iv`` and Arb from its values at the ends, and
Taylor series with a rigorous tail bound on Arb complex balls (the ``acb`` forms)."""

from __future__ import annotations

import math
from typing import Any, Callable, Optional

import numpy as np

#: terms of the double-precision series (|x| < 1/2: truncation below 2⁻⁶⁴)
SERIES_TERMS = 64


# ---------------------------------------------------------------- sympy
def sympy_function(name: str):
    """The sympy class of the registered function ``name`` (imports sympy): a record's derivatives and limits
    name other records' classes through it."""
    from ._sympy_classes import function_named

    return function_named(name)


# ---------------------------------------------------------------- numpy
def series_or_formula(x, cut: float, series: Callable, formula: Callable):
    """``series(x)`` where ``|x| < cut``, else ``formula(x)`` (each evaluated where it is safe)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < cut
    safe = np.where(small, cut * 2.0, x)
    with np.errstate(all="ignore"):
        direct = formula(safe)
    return np.where(small, series(np.where(small, x, 0.0)), direct)


# ---------------------------------------------------------------- symengine
def se_horner(coeffs_high_first, x):
    import symengine as se

    acc = se.RealDouble(0.0)
    for c in coeffs_high_first:
        acc = acc * x + se.RealDouble(float(c))
    return acc


def se_switch(series, x, formula, cut=0.5):
    """symengine ``Piecewise``: the series for |x| < cut (1/2: the formulas use only log/exp)."""
    import symengine as se

    return se.Piecewise((series, se.Abs(x) < se.Rational(1, 2) if cut == 0.5 else se.Abs(x) < cut),
                        (formula, True))


# ---------------------------------------------------------------- mpmath iv
def iv_series_terms(tm) -> int:
    """Taylor terms N making |t|^N below 2^-(prec+10) (at least 1)."""
    from mpmath import iv, mp

    if tm == 0:
        return 1
    return max(1, int(math.ceil((iv.prec + 10) / -float(mp.log(abs(tm), 2)))) + 1)


def iv_point(t, series: Callable, formula: Callable, cut=0.125):
    """Enclosure at the point interval ``t``: ``series(t, t_mid)`` (with its tail bound) for |t| < cut."""
    from mpmath import mp

    tm = mp.make_mpf(t._mpi_[0])
    if abs(tm) < mp.mpf(cut):
        return series(t, tm)
    return formula(t)


def iv_monotone(x, point: Callable, increasing: bool, lower=-1):
    """Enclosure of a function monotone on (lower, ∞) over the interval ``x`` from its ends."""
    from mpmath import iv

    x = iv.mpf(x)
    if not x.a > lower:
        return iv.mpf(["-inf", "inf"])  # the interval reaches the singularity
    lo, hi = point(x.a), point(x.b)
    return iv.mpf([lo.a, hi.b]) if increasing else iv.mpf([hi.a, lo.b])


# ---------------------------------------------------------------- Arb (python-flint)
def arb_series_terms(t_abs, prec: int) -> int:
    if t_abs == 0:
        return 1
    return max(1, int(math.ceil((prec + 10) / -math.log2(float(t_abs)))) + 1)


def arb_monotone(x, point: Callable, lower=-1):
    """Ball enclosure of a function monotone on (lower, ∞) from its values at the ball's ends."""
    import flint

    x = flint.arb(x)
    if not x.lower() > lower:
        return flint.arb("nan")  # the ball reaches the singularity: no bound
    lo, hi = flint.arb(x.lower()), flint.arb(x.upper())
    return point(lo).union(point(hi))


def guarded_dps(x) -> int:
    """Working digits for a formula that loses about log10(1/|x|) digits to cancellation."""
    import mpmath as mp

    return mp.mp.dps + 20 + int(max(0, -mp.log10(abs(x)))) if x else mp.mp.dps


def log_samples(lo: float, hi: float, n: int = 40, negative: bool = True, zero: bool = True):
    """Points ±logspace(lo, hi) (and 0): a range's both sides down to the singularity at 0."""
    pos = np.logspace(lo, hi, n)
    parts = [pos] + ([-pos] if negative else []) + ([np.zeros(1)] if zero else [])
    return np.concatenate(parts)


# ----------------------------------------------------------------- complex Arb balls (acb)
def acb_terms(u: float, prec: int) -> int:
    """Taylor terms N with u^N below 2^-(prec+10) (u = bound of |z| < 1/2)."""
    if u <= 0:
        return 1
    return max(1, min(8 * prec, int(math.ceil((prec + 10) / -math.log2(u))) + 1))


def acb_series(z, coef: Callable[[int], Any], N: int, tail_head, ratio):
    """Σ_{j<N} c_j z^j ± tail_head·|z|^N / (1 − ratio·|z|) (ratio·|z| < 1 required)."""
    import flint

    s, p = flint.acb(0), flint.acb(1)
    for j in range(N):
        s += coef(j) * p
        p *= z
    u = flint.arb(z.abs_upper())
    den = 1 - ratio * u
    if not den > 0:
        return flint.acb("nan")
    tail = flint.arb(tail_head) * u**N / den
    r = tail.abs_upper()
    return s + flint.acb(flint.arb(0, r), flint.arb(0, r))


def acb_near_zero(z) -> Optional[float]:
    """|z| bound when the series branch applies (|z| < 1/8, or a ball through 0 within |z| < 1/2)."""
    u = float(z.abs_upper())
    if u < 0.125 or (z.abs_lower() == 0 and u < 0.5):
        return u
    return None


def acb_nan():
    import flint

    return flint.acb("nan")


def acb_right_half(z) -> bool:
    """Re(1 + z) > 0 on the whole ball: log1p is analytic there."""
    return bool((1 + z).real > 0)
