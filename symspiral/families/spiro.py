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

The family maps onto itself (:class:`~symspiral.families.base.SpanMaps`): a cubic curvature reversed,
restricted to t ∈ [t0, t1] or scaled is again one.  The maps, derived in sympy by matching the
coefficients of t (:func:`derive_span_maps`, checked against these by the test suite), are, with h = t1 − t0,

    reversed (κ'(t) = −κ(1 − t)):   p' = −(p + q),                  q' = q,
    restricted to [t0, t1]:          p' = h² (p + q (2 t0 + t1 − 1)),  q' = h³ q,
    lengths × c (c < 0 mirrored):    p' = p / c,                     q' = q / c.
"""

from __future__ import annotations

import math

from .base import Family, SpanMaps

__all__ = ["FAMILY", "spiro_family", "spiro_key", "derive_span_maps"]


def spiro_key(p: float, q: float) -> str:
    """The registry key of the cubic-curvature span with cubic part ``t(1 − t)(p + qt)``."""
    return FAMILY.member(p, q).key


def _curvature(t, a, b, p, q):
    return a * (1 - t) + b * t + t * (1 - t) * (p + q * t)


def _heading(t, a, b, L, p, q):
    return L * (a * t + (b - a) * t**2 / 2 + p * (t**2 / 2 - t**3 / 3) + q * (t**3 / 3 - t**4 / 4))


# the maps of (p, q) (module docstring); plain arithmetic, so that they also take sympy symbols
def _reverse(values):
    p, q = values
    return -(p + q), q


def _restrict(t0, t1, values):
    p, q = values
    h = t1 - t0
    return h * h * (p + q * (2 * t0 + t1 - 1)), h * h * h * q


def _scale(c, values):
    p, q = values
    return p / c, q / c


FAMILY = Family(
    name="spiro",
    curvature=_curvature,
    heading=_heading,
    chord_method="quadrature",
    span_params=("p", "q"),
    span_maps=SpanMaps(reverse=_reverse, restrict=_restrict, scale=_scale),
    citation="Levien (2009), From Spiral to Spline, ch. 8: libspiro's cubic-curvature segment",
    description="curvature cubic in arclength: a(1 - t) + b t + t(1 - t)(p + q t)",
)


def spiro_family(P, Q, lam) -> Family:
    """The member of a key of the earlier form ``"spiro:P,Q,lam"``: p = P e^{−λ}, q = Q e^{−λ}."""
    s = math.exp(-float(lam))
    return FAMILY.member(float(P) * s, float(Q) * s)


def derive_span_maps(family: Family = FAMILY) -> dict:
    """The maps of a span-parameter family's end values and span parameters, derived in sympy.

    For each operation the profile of the new span, ``profile(u, A, B, *P)``, is set equal to the
    old span's transformed profile for all u and solved for the new end values A, B and span
    parameters P by matching the coefficients of u (the profile must be polynomial in u and the
    system linear in the unknowns, as for ``spiro``):

    * ``"reverse"``: ``−κ(1 − u)`` (curvature; a radius family likewise ``−ρ(1 − u)``);
    * ``"restrict"``: ``κ(t0 + (t1 − t0) u)``;
    * ``"scale"``: ``κ(u) / c`` (radius: ``c ρ(u)``).

    Returns
    -------
    dict
        ``{"symbols": {...}, op: {"a": A, "b": B, name: P, ...}}`` with sympy expressions in the
        symbols ``t0, t1, c, a, b`` and the span parameters' names.
    """
    import sympy as sp

    u, t0, t1, c, a, b = sp.symbols("u t0 t1 c a b", real=True)
    names = family.span_params
    old = tuple(sp.Symbol(n, real=True) for n in names)
    new = tuple(sp.Symbol(n + "_new", real=True) for n in ("a", "b", *names))
    prof = family.curvature or family.radius
    curv = family.curvature is not None
    targets = {"reverse": -prof(1 - u, a, b, *old),
               "restrict": prof(t0 + (t1 - t0) * u, a, b, *old),
               "scale": prof(u, a, b, *old) / c if curv else c * prof(u, a, b, *old)}
    out: dict = {"symbols": {"t0": t0, "t1": t1, "c": c, "a": a, "b": b, **dict(zip(names, old))}}
    for op, target in targets.items():
        eqs = sp.Poly(sp.expand(prof(u, *new) - target), u).all_coeffs()
        sol = sp.solve(eqs, new, dict=True)
        if len(sol) != 1:
            raise ValueError(f"family {family.name!r}: no unique {op} map of its span parameters")
        out[op] = {k: sp.factor(sol[0][s]) for k, s in zip(("a", "b", *names), new)}
    return out
