"""The declaration of a segment family: its curvature profile on a span, nothing more.

A span of arclength ``L`` is parametrized by ``t ∈ [0, 1]`` (arclength ``s = L t`` from the span's
start) and carries two shape values at its ends, ``a`` and ``b``: the signed radii of curvature when
the family declares ``radius(t, a, b)`` (log spiral, log-aesthetic), the signed curvatures when it
declares ``curvature(t, a, b)`` (clothoid: finite through an inflection).  :mod:`symspiral.symbolic`
derives the heading, the chord (closed form where sympy finds one, else Gauss–Legendre quadrature
of the derived integrand), the span residuals and their Jacobian.

Optional closed forms (``heading``, ``chord``) are *checked* against the derivation in mpmath, never
trusted (:meth:`symspiral.symbolic.SegmentDerivation.verify`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Optional

__all__ = ["Family", "SpanMaps"]

# declarations are sympy callables, but this module does not import sympy: the solver reads a
# family's name, key and end values without a derivation
Expr = Any
Profile = Callable[[Expr, Expr, Expr], Expr]
Form = Callable[[Expr, Expr, Expr, Expr], Expr]
ChordForm = Callable[[Expr, Expr, Expr, Expr], "tuple[Expr, Expr]"]


@dataclass(frozen=True)
class SpanMaps:
    """How a family with span parameters maps onto itself: the span parameters of a member's span
    run backwards, restricted to a sub-interval, or scaled.  The end values and the arclength are
    mapped by the geometry itself (reversed: ``(a, b) → (−b, −a)``; restricted to ``[t0, t1]``: the
    profile's values there and ``(t1 − t0) L``; scaled by ``c``: curvatures ``/ c``, radii ``· c``, length
    ``· |c|``); a map gives the new span parameters, one array per name in ``span_params``, each
    function vectorized over spans.  An operation whose map is None is refused for the family; the
    maps are checked numerically against the family's profile before use
    (:func:`symspiral.curves.geometry.split`, ``reverse``, ``transformed``).

    Parameters
    ----------
    reverse : callable ``(values) -> values``, optional
        The span run backwards (s → L − s, the signed curvature flipped: κ'(t) = −κ(1 − t)).
    restrict : callable ``(t0, t1, values) -> values``, optional
        The span restricted to ``t ∈ [t0, t1]``, reparametrized to [0, 1].
    scale : callable ``(c, values) -> values``, optional
        The span under lengths multiplied by ``|c|``, mirrored where ``c < 0`` (the curvature's sign flips).
    """

    reverse: Optional[Callable] = None
    restrict: Optional[Callable] = None
    scale: Optional[Callable] = None


@dataclass(frozen=True)
class Family:
    """A segment family declared by its curvature profile.

    Parameters
    ----------
    name : str
        Registry name (``"logspiral"``, ``"clothoid"``, ``"lac"``).
    radius : callable ``(t, a, b) -> sympy.Expr``, optional
        Signed radius of curvature on the span, ``t`` in [0, 1], ``a``/``b`` the end radii.
    curvature : callable ``(t, a, b) -> sympy.Expr``, optional
        Alternatively the signed curvature, ``a``/``b`` the end curvatures.  Exactly one is given.
    heading : callable ``(t, a, b, L) -> sympy.Expr``, optional
        A numerically stable closed form of ``θ(t) − θ_a`` (checked against ``L ∫ κ dt``).
    chord : callable ``(t, a, b, L) -> (X, Y)``, optional
        A numerically stable closed form of the canonical chord (start at the origin, heading 0),
        checked against quadrature.
    chord_method : {"auto", "quadrature"}
        ``"auto"``: the declared chord, else sympy's closed form (via ds = ρ dθ), else quadrature;
        ``"quadrature"``: always Gauss–Legendre (e.g. the log-aesthetic families, whose chords have
        no closed form; ``symspiral.families.clothoid.QUADRATURE`` for comparison).
    positive_only : bool
        The profile is declared for positive end values only (e.g. ``ρ**α`` with fractional α); a
        span turning right is the mirror image of the one turning left with |a|, |b|.
    params : tuple of (str, value)
        Family parameters (``(("alpha", 2),)``); part of the family's key.
    profile : str
        The profile as text in t, a, b, when the family was declared from text
        (:func:`symspiral.families.declare_family`): what a spline file records to rebuild it.
    span_params : tuple of str
        Names of shape parameters that vary from span to span.  The declared callables take their
        values as further positional arguments (``curvature(t, a, b, p, q)``, ``heading(t, a, b, L,
        p, q)``); the family is derived and its kernels generated once, with these parameters as
        kernel arguments, and every member (``"name:p,q"``, :meth:`member`) evaluates through them.
    span_values : tuple of float, optional
        A member's values of ``span_params`` (None: the declaration itself).
    span_maps : SpanMaps, optional
        How the span parameters map under reversal, restriction and scaling (:class:`SpanMaps`); a
        family with span parameters and no map for an operation is refused by it.
    """

    name: str
    radius: Optional[Profile] = None
    curvature: Optional[Profile] = None
    heading: Optional[Form] = None
    chord: Optional[ChordForm] = None
    chord_method: str = "auto"
    positive_only: bool = False
    params: tuple = ()
    citation: str = ""
    description: str = ""
    profile: str = ""
    span_params: tuple = ()
    span_values: Optional[tuple] = None
    span_maps: Optional[SpanMaps] = None

    def __post_init__(self):
        if (self.radius is None) == (self.curvature is None):
            raise ValueError(f"family {self.name!r}: declare exactly one of radius= or curvature=")
        if self.chord_method not in ("auto", "quadrature"):
            raise ValueError(f"family {self.name!r}: chord_method is 'auto' or 'quadrature'")

    @property
    def end_values(self) -> str:
        """``"radius"`` or ``"curvature"``: what the span's end values a, b are."""
        return "radius" if self.radius is not None else "curvature"

    @property
    def kernel_key(self) -> str:
        """Key of the declaration whose kernels evaluate this family: the name with the (fixed)
        parameter values (``"lac:2"``); for a member of a family with span parameters, its family's."""
        if not self.params:
            return self.name
        return self.name + ":" + ",".join(_fmt(v) for _, v in self.params)

    @property
    def key(self) -> str:
        """Registry key: the name, with parameter values (``"lac:2"``); a member of a family with
        span parameters adds their values (``"spiro:0.5,-1.25"``)."""
        if self.span_values is None:
            return self.kernel_key
        return self.kernel_key + ":" + ",".join(repr(float(v)) for v in self.span_values)

    @property
    def base(self) -> "Family":
        """The declaration a member belongs to (itself for a family without span values)."""
        return self if self.span_values is None else replace(self, span_values=None)

    def member(self, *values) -> "Family":
        """The member with span parameter values ``values`` (one per name in ``span_params``)."""
        if len(values) != len(self.span_params):
            raise ValueError(f"family {self.name!r}: {len(self.span_params)} span parameter values "
                             f"({', '.join(self.span_params)}) expected, got {len(values)}")
        return replace(self, span_values=tuple(float(v) for v in values))

    def member_keys(self, values) -> list:
        """Registry keys of the members with span values ``values`` (shape (len(span_params), k)): one
        key per column, formatted as :attr:`key` formats a member's."""
        import numpy as np

        v = np.asarray(values, float).reshape(len(self.span_params), -1)
        head = self.kernel_key + ":"
        return [head + ",".join(map(repr, col)) for col in v.T.tolist()]

    @property
    def param_dict(self) -> dict:
        out = {}
        for k, v in self.params:
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                out[k] = v
        if self.span_values is not None:
            out.update(zip(self.span_params, self.span_values))
        return out


def _fmt(v) -> str:
    f = float(v)
    return str(int(f)) if f == int(f) else repr(f)
