"""Cubic-curvature spans: libspiro's four-coefficient segment (Levien 2009, *From Spiral to Spline*, ch. 8).

On t ∈ [0, 1] along a span of arclength L with end curvatures a = κ(0), b = κ(1), every cubic
curvature with those ends is

    κ(t) = a(1 − t) + bt + t(1 − t)(p + qt),

p and q the span's own two curvatures (the cubic part vanishes at both ends).  A spline's end values
are per knot and shared; p and q are the family's *span parameters* (:class:`~symspiral.families.base.Family`):
the family ``spiro`` is derived, and its kernels generated, once, with p and q as kernel arguments, and a
span is the member ``"spiro:p,q"``.  The heading is declared in closed form,

    θ(t) − θ_a = L (a t + (b − a) t²/2 + p (t²/2 − t³/3) + q (t³/3 − t⁴/4)),

(checked against L ∫ κ dt by the test suite) and the chord is by quadrature.  p = q = 0 is the clothoid.
Keys of the earlier form ``"spiro:P,Q,lam"`` (p = P e^{−λ}, q = Q e^{−λ}) are read as the same members.
"""

from __future__ import annotations

import math

from .base import Family

__all__ = ["FAMILY", "spiro_family", "spiro_key"]


def spiro_key(p: float, q: float) -> str:
    """The registry key of the cubic-curvature span with cubic part ``t(1 − t)(p + qt)``."""
    return FAMILY.member(p, q).key


def _curvature(t, a, b, p, q):
    return a * (1 - t) + b * t + t * (1 - t) * (p + q * t)


def _heading(t, a, b, L, p, q):
    return L * (a * t + (b - a) * t**2 / 2 + p * (t**2 / 2 - t**3 / 3) + q * (t**3 / 3 - t**4 / 4))


FAMILY = Family(
    name="spiro",
    curvature=_curvature,
    heading=_heading,
    chord_method="quadrature",
    span_params=("p", "q"),
    citation="Levien (2009), From Spiral to Spline, ch. 8: libspiro's cubic-curvature segment",
    description="curvature cubic in arclength: a(1 - t) + b t + t(1 - t)(p + q t)",
)


def spiro_family(P, Q, lam) -> Family:
    """The member of a key of the earlier form ``"spiro:P,Q,lam"``: p = P e^{−λ}, q = Q e^{−λ}."""
    s = math.exp(-float(lam))
    return FAMILY.member(float(P) * s, float(Q) * s)
