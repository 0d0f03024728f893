"""Log-aesthetic curves (Miura; Yoshida & Saito): the logarithmic curvature graph is a line of slope α.

log(ρ ds/dρ) = α log ρ + c means ds/dρ ∝ ρ^(α−1), so ρ^α is linear in arclength (α ≠ 0) and
log ρ is linear for α = 0 (Nielsen's spiral).  α = 1 is the log spiral, α = −1 the clothoid
(as long as no inflection: end values are radii), α = 2 the circle involute.  The profile is
declared for positive radii; spans turning right are mirror images.  The chord is by quadrature.
"""

from __future__ import annotations

from .base import Family


def _exact(alpha):
    """α as a sympy number: exact when it is a multiple of 1/8, else a float (sympy on demand)."""
    import sympy as sp

    return sp.nsimplify(alpha) if float(alpha) == round(float(alpha) * 8) / 8 else sp.Float(alpha)


def lac_family(alpha) -> Family:
    """The log-aesthetic family of LCG slope ``alpha`` (a number; kept exact when rational)."""
    alpha = float(alpha)

    if alpha == 0:
        def radius(t, a, b):
            return a * (b / a) ** t

        def heading(t, a, b, L):  # (L/ρ_a) ∫_0^t (ρ_a/ρ_b)^τ dτ
            import sympy as sp

            from ..symbolic.functions import expm1_x

            return L * t / a * expm1_x(-t * sp.log(b / a))
    else:
        def radius(t, a, b):
            al = _exact(alpha)
            return (a**al + (b**al - a**al) * t) ** (1 / al)

        def heading(t, a, b, L):  # (L/ρ_a) ∫_0^t (1 + xτ)^(−1/α) dτ, x = (ρ_b^α − ρ_a^α)/ρ_a^α
            from ..symbolic.functions import powm1_x

            al = _exact(alpha)
            return L * t / a * powm1_x(t * (b**al - a**al) / a**al, 1 - 1 / al)

    return Family(
        name="lac",
        radius=radius,
        heading=heading,
        chord_method="quadrature",
        positive_only=True,
        params=(("alpha", alpha),),
        citation="Yoshida & Saito (2006); Miura (2006): rho**alpha linear in arclength",
        description=f"log-aesthetic curve, LCG slope {alpha}",
    )
