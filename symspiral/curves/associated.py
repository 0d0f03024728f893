r"""Associated curves of a spiral spline: evolute, involute, offset (Kuroda et al. 1998, sec. 5).

Notation: the spline r(s) has unit tangent T = (cos θ, sin θ), unit normal N = (−sin θ, cos θ)
(to the left), signed radius of curvature ρ (positive turning left) and dθ/ds = 1/ρ; on span i of a
log-spiral spline ρ is linear, with rate k_i = Δρ_i / Δs_i.

Evolute, eq. (14)
    r_E(s) = r(s) + ρ(s) N(s).  Differentiating, r_E' = ρ' N: the evolute moves along ±N with
    speed |ρ'|, so its arclength is σ = ∫|ρ'| ds (Σ|Δρ_i| over a log-spiral spline).  Its
    tangent angle is θ + sgn(k) π/2 and its signed radius of curvature is
    ρ_E = ρ |k|, hence dρ_E/dσ = k: each segment's evolute is again a log spiral (a rotated and
    scaled copy), with the **same radius change rate** as the original segment.  It is built
    exactly by :func:`evolute`.

Involute, eq. (15)
    r_I(s) = r(s) + (c − s) T(s),   r_I' = ((c − s)/ρ) N,
    so the speed is |c − s|/|ρ|, the tangent angle θ + sgn((c − s)/ρ) π/2 and the signed radius
    ρ_I = sgn(ρ) |c − s|.  The involute has a cusp where c = s (the string is fully unwound).
    On a log-spiral span (c − s)/ρ is constant iff c = −ρ_0 Δs_0/Δρ_0 (for the first span): then
    the involute's first segment is an exact log spiral with rate Δρ_0/Δs_0 (see ``c="eq18"``).

Offset, eq. (16)
    r_O(s) = r(s) + w N(s),   r_O' = (1 − w/ρ) T,
    so the speed is |1 − w/ρ|, the tangent flips where ρ = w (a cusp: the offset passed the centre
    of curvature) and the signed radius is ρ_O = sgn(ρ) |ρ − w|.  Its arclength is
    Σ(Δs_i − w Δθ_i) while it stays regular.

The involute and the offset of a log-spiral spline are not log-spiral splines (their radius is
linear in the *original's* arclength, not in their own), so :class:`Involute` and :class:`Offset`
evaluate eqs. (15), (16) exactly, and ``.approximate(tol)`` fits a curvature-continuous log-spiral
spline through points of the exact curve (as the paper's Fig. 4 does), refining until the densely
measured distance is within ``tol``.

What a :class:`~symspiral.core.spline.Spline` can represent, and the choice made for the evolute
------------------------------------------------------------------------------------------------
A ``Spline`` is connected, and every span starts at ``points[i]`` with heading ``theta[i]``.  The
evolute of a G2 log-spiral spline is connected and exact as such a spline, with two kinds of
singular knot where its tangent direction jumps:

* **cusp** — the radius has an extremum at a knot (k changes sign): the evolute reverses
  (heading jump ±π, the paper's "cusp of the first kind", Fig. 3);
* **corner** — a span is a circular arc (Δρ = 0): its evolute is a single point, the span is
  dropped and the evolute turns there by the arc's turning angle.

:func:`evolute` returns an :class:`Evolute`, a ``Spline`` subclass: its knots are double (G1, the
radius jumps) where the rate k jumps, ``theta[i]`` is the heading *leaving* knot i (at a cusp
or corner the arriving heading differs, by ±π at a cusp), and ``evolute.singularities`` lists the
cusps and corners; ``evolute.branches`` gives the G1 pieces between them as ordinary splines.
Where the *original* radius jumps (a double knot of a G1 spline) the centre of curvature jumps and
the evolute is disconnected: :func:`evolute` then raises, naming the knot, and
:func:`evolute_components` returns one :class:`Evolute` per connected component.
"""

from __future__ import annotations

from .approximation import SpiralApproximation
from .evolute import Evolute, evolute, evolute_components
from .involute import Involute, eq18_constant, involute
from .offset import Offset, offset, offset_via_evolute
from .pieces import Singularity, join_splines, sub_spline

__all__ = [
    "Singularity",
    "Evolute",
    "evolute",
    "evolute_components",
    "Involute",
    "Offset",
    "SpiralApproximation",
    "involute",
    "offset",
    "offset_via_evolute",
    "eq18_constant",
    "sub_spline",
    "join_splines",
]
