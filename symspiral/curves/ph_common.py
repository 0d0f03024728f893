"""What the PH cubics (``ph.py``) and quintics (``ph_quintic.py``) share: the rational offset, the check of a
2-vector argument, and exact rational arithmetic on the curves' floating-point coefficients."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from symspiral.curves.bernstein import bernstein_eval
from symspiral.curves.queries import GeometryQueries
from symspiral.errors import InputError

__all__ = ["PHOffset", "as_point", "exact_rational", "is_zero"]


def is_zero(expr) -> bool:
    """Exact zero test of a rational expression: expand the numerator of its normal form."""
    import sympy as sp

    num, _ = sp.fraction(sp.together(expr))
    syms = sorted(num.free_symbols, key=str)
    return sp.Poly(num, *syms).is_zero if syms else sp.simplify(num) == 0


def exact_rational(q: float):
    """The float ``q`` as the exact binary rational it is (a sympy ``Rational``)."""
    import sympy as sp

    f = Fraction(float(q))
    return sp.Rational(f.numerator, f.denominator)


def as_point(p, name: str) -> np.ndarray:
    """``p`` as a finite float 2-vector; an :class:`~symspiral.errors.InputError` naming ``name`` otherwise."""
    a = np.asarray(p, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be a finite 2-vector, got {p!r}")
    return a


@dataclass(frozen=True, eq=False)
class PHOffset:
    r"""The offset of a PH curve (:class:`~symspiral.curves.ph.PHCubic`: degree 5; a PH quintic: degree 9), a
    rational Bezier curve.

    .. math::  Q_d(t) = \frac{\sum_i w_i P_i B_i^m(t)}{\sum_i w_i B_i^m(t)}

    Attributes
    ----------
    base : PHCubic or PHQuintic
    distance : float
        Signed offset distance ``d``; positive to the left.
    weights : ndarray, shape (m + 1,)
        :math:`w_i`, the degree-m Bernstein coefficients of :math:`\sigma`.
    weighted_points : ndarray, shape (m + 1, 2)
        :math:`w_i P_i` (homogeneous coordinates; finite even where a weight vanishes).
    """

    base: GeometryQueries
    distance: float
    weights: np.ndarray
    weighted_points: np.ndarray

    @property
    def control_points(self) -> np.ndarray:
        """:math:`P_i`, shape (m + 1, 2); ``inf``/``nan`` where a weight is zero."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.weighted_points / self.weights[:, None]

    def position(self, t) -> np.ndarray:
        """Points of the offset, shape ``t.shape + (2,)``."""
        num = bernstein_eval(self.weighted_points, t)
        den = bernstein_eval(self.weights, t)
        return num / np.asarray(den)[..., None]

    def sample(self, n: int = 101) -> np.ndarray:
        return self.position(np.linspace(0.0, 1.0, n))
