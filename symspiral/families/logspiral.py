"""Logarithmic spiral: the radius of curvature is linear in arclength (Kuroda et al. 1998, eq. (6)).

With Δρ = ρ_b − ρ_a and ρ(t) = ρ_a + Δρ t, integrating κ = 1/ρ gives the heading

    θ(t) − θ_a = (L/Δρ) log(ρ(t)/ρ_a) = L t · logdiv(ρ_a, ρ(t)),   logdiv(a, b) = log(b/a)/(b − a),

the second form finite on the circle (Δρ → 0) and accurate near a corner (ρ_b/ρ_a → 0).  Substituting ds = ρ dθ and ρ = ρ_a e^{cθ},
c = Δρ/L, the chord is ρ_a (e^{(c+i)φ} − 1)/(c + i) (eqs. (7)–(8) in complex form); with
ρ(t) e^{iφ} − ρ_a = Δρ t e^{iφ} + 2iρ_a sin(φ/2) e^{iφ/2} it has no cancellation for short or
nearly circular spans.  Both forms are checked against the derivation by symspiral.symbolic.
"""

from __future__ import annotations

from .base import Family


def _radius(t, ra, rb):
    return ra + (rb - ra) * t


def _heading(t, ra, rb, L):
    from ..symbolic.functions import logdiv

    return L * t * logdiv(ra, ra + (rb - ra) * t)


def _chord(t, ra, rb, L):
    import sympy as sp

    d = rb - ra
    phi = _heading(t, ra, rb, L)
    A = d * t * sp.cos(phi) - 2 * ra * sp.sin(phi / 2) ** 2  # Re(ρ(t) e^{iφ} − ρ_a)
    B = (ra + d * t) * sp.sin(phi)  # Im(ρ(t) e^{iφ} − ρ_a)
    den = d**2 + L**2
    return L * (d * A + L * B) / den, L * (d * B - L * A) / den


FAMILY = Family(
    name="logspiral",
    radius=_radius,
    heading=_heading,
    chord=_chord,
    citation="Kuroda, Kuragano, Kubo (1998), eqs. (6)-(8)",
    description="radius of curvature linear in arclength",
)
