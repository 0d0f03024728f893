"""The declaration of a segment family: its curvature profile on a span, nothing more.

A span of arclength ``L`` is parametrized by ``t ∈ [0, 1]`` (arclength ``s = L t`` from the span's
start) and carries two shape values at its ends, ``a`` and ``b``: for the log spiral these are the
signed radii of curvature ρ_a, ρ_b.  A family declares ``radius(t, a, b)`` (or ``curvature``);
:mod:`symspiral.symbolic` derives the heading, the chord, the span residuals and their Jacobian.

Optional closed forms (``heading``, ``chord``) are *checked* against the derivation in mpmath
before they are used, never trusted (see :func:`symspiral.symbolic.derive`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import sympy as sp

__all__ = ["Family"]

Expr = sp.Expr
Profile = Callable[[Expr, Expr, Expr], Expr]
Form = Callable[[Expr, Expr, Expr, Expr], Expr]
ChordForm = Callable[[Expr, Expr, Expr, Expr], "tuple[Expr, Expr]"]


@dataclass(frozen=True)
class Family:
    """A segment family declared by its curvature profile.

    Parameters
    ----------
    name : str
        Registry name (``"logspiral"``).
    radius : callable ``(t, a, b) -> sympy.Expr``, optional
        Signed radius of curvature on the span, ``t`` in [0, 1], ``a``/``b`` the end values.
    curvature : callable ``(t, a, b) -> sympy.Expr``, optional
        Alternatively the signed curvature.  Exactly one of ``radius``/``curvature`` is given.
    heading : callable ``(t, a, b, L) -> sympy.Expr``, optional
        A numerically stable closed form of ``θ(t) - θ_a`` (checked against ``L ∫ κ dt``).
    chord : callable ``(t, a, b, L) -> (X, Y)``, optional
        A numerically stable closed form of the canonical chord (start at the origin, heading 0),
        checked against the integral of ``(cos θ, sin θ) L dt``.
    end_values : str
        What ``a``, ``b`` are: ``"radius"`` (shared with neighbouring spans as radii).
    citation : str
        Where the family comes from.
    """

    name: str
    radius: Optional[Profile] = None
    curvature: Optional[Profile] = None
    heading: Optional[Form] = None
    chord: Optional[ChordForm] = None
    end_values: str = "radius"
    citation: str = ""
    description: str = ""

    def __post_init__(self):
        if (self.radius is None) == (self.curvature is None):
            raise ValueError(f"family {self.name!r}: declare exactly one of radius= or curvature=")
