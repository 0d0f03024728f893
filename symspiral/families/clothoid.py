"""Clothoid (Cornu spiral): curvature linear in arclength (Kuroda et al. 1998, sec. 6.1, eq. (19)).

End values are the curvatures κ_a, κ_b, finite through an inflection inside the span (where the
radius passes through infinity).  Heading θ(t) − θ_a = L (κ_a t + (κ_b − κ_a) t²/2), eq. (19).
The chord is left to Gauss–Legendre quadrature (eq. (21)): its Fresnel closed form divides by
√|κ_b − κ_a| and is singular on the circle and the straight line, both exact limits here.

Note: the OCR text of eq. (22) reads Δs(ρ_k + ρ_{k+1}) − 2Δθ Δρ_{k+1} Δρ_k = 0; integrating eq. (19)
gives Δs(ρ_k + ρ_{k+1}) − 2Δθ ρ_k ρ_{k+1} = 0 (radii, not differences), which is 2ρ_kρ_{k+1} times the
tangent residual derived here (tests/test_families.py checks it).
"""

from __future__ import annotations

from .base import Family


def _curvature(t, ka, kb):
    return ka + (kb - ka) * t


FAMILY = Family(
    name="clothoid",
    curvature=_curvature,
    chord_method="quadrature",
    citation="Kuroda, Kuragano, Kubo (1998), sec. 6.1, eqs. (19)-(22)",
    description="curvature linear in arclength",
)
