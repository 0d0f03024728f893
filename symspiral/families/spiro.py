"""Cubic-curvature spans: libspiro's four-coefficient segment (Levien 2009, *From Spiral to Spline*, ch. 8).

On t ∈ [0, 1] along a span of arclength L with end curvatures a = κ(0), b = κ(1), every cubic
curvature with those ends is

    κ(t) = a(1 − t) + bt + t(1 − t)(p + qt),

p and q the span's own two curvatures (the cubic part vanishes at both ends).  A spline's end values
are per knot and shared, so p and q are the family's parameters: each such span is its own member of
the parametrized family ``spiro`` (key ``"spiro:P,Q,lam"``), with p = P e^{−λ}, q = Q e^{−λ}, the scale
e^{−λ} chosen so that |P|, |Q| ≤ 1 (the registry takes parameters of modulus at most 20; λ is clipped
to [−20, 20]).  The heading is declared in closed form,

    θ(t) − θ_a = L (a t + (b − a) t²/2 + p (t²/2 − t³/3) + q (t³/3 − t⁴/4)),

(checked against L ∫ κ dt by the derivation) and the chord is by quadrature.  p = q = 0 is the clothoid.
"""

from __future__ import annotations

import math

from .base import Family

__all__ = ["spiro_family", "spiro_key"]


def spiro_key(p: float, q: float) -> str:
    """The registry key of the cubic-curvature span with cubic part ``t(1 − t)(p + qt)``."""
    big = max(abs(p), abs(q))
    lam = 0.0 if big == 0 else min(20.0, max(-20.0, -math.log(big)))
    s = math.exp(lam)
    return f"spiro:{p * s!r},{q * s!r},{lam!r}"


def spiro_family(P, Q, lam) -> Family:
    """The cubic-curvature family member with p = P e^{−λ}, q = Q e^{−λ} (module docstring)."""
    P, Q, lam = float(P), float(Q), float(lam)

    def _pq():
        import sympy as sp

        e = sp.exp(-sp.Float(lam)) if lam else sp.Integer(1)
        return sp.Float(P) * e, sp.Float(Q) * e

    def curvature(t, a, b):
        p, q = _pq()
        return a * (1 - t) + b * t + t * (1 - t) * (p + q * t)

    def heading(t, a, b, L):
        p, q = _pq()
        return L * (a * t + (b - a) * t**2 / 2 + p * (t**2 / 2 - t**3 / 3) + q * (t**3 / 3 - t**4 / 4))

    return Family(
        name="spiro",
        curvature=curvature,
        heading=heading,
        chord_method="quadrature",
        params=(("P", P), ("Q", Q), ("lam", lam)),
        citation="Levien (2009), From Spiral to Spline, ch. 8: libspiro's cubic-curvature segment",
        description="curvature cubic in arclength: a(1 - t) + b t + t(1 - t)(p + q t)",
    )
