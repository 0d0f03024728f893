"""Log-aesthetic curves (Miura; Yoshida & Saito): the logarithmic curvature graph is a line of slope α.

log(ρ ds/dρ) = α log ρ + c means ds/dρ ∝ ρ^(α−1), so ρ^α is linear in arclength (α ≠ 0) and
log ρ is linear for α = 0 (Nielsen's spiral).  α = 1 is the log spiral, α = −1 the clothoid
(as long as no inflection: end values are radii), α = 2 the circle involute.  The profile is
declared for positive radii; spans turning right are mirror images.  The chord is by quadrature.
"""

from __future__ import annotations

import sympy as sp

from ..symbolic.functions import expm1_x, powm1_x
from .base import Family


def lac_family(alpha) -> Family:
    """The log-aesthetic family of LCG slope ``alpha`` (a number; kept exact when rational)."""
    al = sp.nsimplify(alpha) if float(alpha) == round(float(alpha) * 8) / 8 else sp.Float(alpha)

    if al == 0:
        def radius(t, a, b):
            return a * (b / a) ** t

        def heading(t, a, b, L):  # (L/ρ_a) ∫_0^t (ρ_a/ρ_b)^τ dτ
            return L * t / a * expm1_x(-t * sp.log(b / a))
    else:
        def radius(t, a, b):
            return (a**al + (b**al - a**al) * t) ** (1 / al)

        def heading(t, a, b, L):  # (L/ρ_a) ∫_0^t (1 + xτ)^(−1/α) dτ, x = (ρ_b^α − ρ_a^α)/ρ_a^α
            return L * t / a * powm1_x(t * (b**al - a**al) / a**al, 1 - 1 / al)

    return Family(
        name="lac",
        radius=radius,
        heading=heading,
        chord_method="quadrature",
        positive_only=True,
        params=(("alpha", al),),
        citation="Yoshida & Saito (2006); Miura (2006): rho**alpha linear in arclength",
        description=f"log-aesthetic curve, LCG slope {alpha}",
    )
