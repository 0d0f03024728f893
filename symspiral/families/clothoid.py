"""Clothoid (Cornu spiral): curvature linear in arclength (Kuroda et al. 1998, sec. 6.1, eq. (19)).

End values are the curvatures κ_a, κ_b, finite through an inflection inside the span (where the
radius passes through infinity).  Heading θ(t) − θ_a = L (κ_a t + (κ_b − κ_a) t²/2), eq. (19).

The chord (eq. (21)) is declared in closed form: over a fraction t of the span,

    z(t) = L ∫_0^t e^{iθ(τ)} dτ = L t M_0(κ_a L t, (κ_b − κ_a) L t²),   M_0(b, c) = ∫_0^1 e^{i(bs + cs²/2)} ds,

whose stable forms (a series in c near the circle and the line, Fresnel auxiliary functions
elsewhere) are in :mod:`symspiral.special.fresnel`; the Jacobian follows from ∂M_0/∂b = i M_1,
∂M_0/∂c = (i/2) M_2.  ``QUADRATURE`` is the same family with the chord left to Gauss–Legendre
quadrature (kept for comparison; not registered).

Note: the OCR text of eq. (22) reads Δs(ρ_k + ρ_{k+1}) − 2Δθ Δρ_{k+1} Δρ_k = 0; integrating eq. (19)
gives Δs(ρ_k + ρ_{k+1}) − 2Δθ ρ_k ρ_{k+1} = 0 (radii, not differences), which is 2ρ_kρ_{k+1} times the
tangent residual derived here (tests/test_families.py checks it).
"""

from __future__ import annotations

import dataclasses

from .base import Family


def _curvature(t, ka, kb):
    return ka + (kb - ka) * t


def _chord(t, ka, kb, L):
    from ..symbolic.functions import clothoid_moment  # sympy on demand: the declaration loads without it

    b, c = ka * L * t, (kb - ka) * L * t**2
    return L * t * clothoid_moment(0, "cos")(b, c), L * t * clothoid_moment(0, "sin")(b, c)


FAMILY = Family(
    name="clothoid",
    curvature=_curvature,
    chord=_chord,
    citation="Kuroda, Kuragano, Kubo (1998), sec. 6.1, eqs. (19)-(22)",
    description="curvature linear in arclength",
)

QUADRATURE = dataclasses.replace(FAMILY, chord=None, chord_method="quadrature")
