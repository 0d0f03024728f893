"""Derive everything about a segment family from its declared curvature profile (sympy only).

For a span of arclength ``L`` with end values ``a``, ``b`` (radii for the log spiral) and
``t ∈ [0, 1]``:

* heading   θ(t) − θ_a = L ∫_0^t κ(τ) dτ                             (Kuroda et al. 1998, eq. (6))
* chord     z(t) = L ∫_0^t (cos θ, sin θ) dτ, canonical: start at the origin, heading 0   (eqs. (1), (7))
* residuals r = ( R(θ_a) z(1) − Δp ,  θ_a + θ(1) − θ_a − θ_b )                         (eqs. (9), (10))
* Jacobian  ∂r / ∂(a, b, L, θ_a, θ_b)

The residuals are in units of length (interpolation) and of angle (tangent continuity), not the
multiplied-out eq. (9) and (10) of the paper: eq. (9) as printed is (Δs² + Δρ²)/(ρ Δs) times the
interpolation residual, so it also vanishes at the false root Δs = Δρ = 0, and eq. (10) is Δρ
times the tangent residual, which vanishes on the false branch Δρ = 0 for any Δθ.  The chord is
taken from the span's own turning θ(1) (a function of a, b, L), so θ_b enters only the tangent
residual; at a solution this is eq. (9) with g evaluated at θ_{i+1}.

Declared closed forms (``Family.heading``, ``Family.chord``) are checked here, in mpmath at 30
digits against the derived integral and, for the chord, against mpmath quadrature of the derived
heading; a form that disagrees raises, it is never used silently.
"""

from __future__ import annotations

import functools
import random
from dataclasses import dataclass

import sympy as sp

from ..families import Family, get_family
from .functions import dlog1p_x, log1p_x

__all__ = ["SegmentDerivation", "derive", "SYMBOLS"]

t, tau, u = sp.symbols("t tau u", positive=True)
a, b, L = sp.symbols("rho_a rho_b L", positive=True)
theta_a, theta_b, dx, dy = sp.symbols("theta_a theta_b dx dy", real=True)

#: canonical symbols shared by all derivations, by name
SYMBOLS = dict(t=t, a=a, b=b, L=L, theta_a=theta_a, theta_b=theta_b, dx=dx, dy=dy)
#: the span's unknowns, in the Jacobian's column order
UNKNOWNS = (a, b, L, theta_a, theta_b)
#: kernel argument order
ARGS = (a, b, L, theta_a, theta_b, dx, dy)


@dataclass(frozen=True)
class SegmentDerivation:
    """The derived equations of one segment family, as inspectable sympy objects.

    Attributes
    ----------
    family : Family
    radius, curvature : sympy.Expr
        ρ(t) and κ(t) = 1/ρ(t) on the span (t ∈ [0, 1]).
    heading : sympy.Expr
        θ(t) − θ_a in the form the kernels use (the declared stable form, else the integral).
        ``heading_integral`` (lazy) is the integral as sympy finds it.
    chord : tuple of sympy.Expr
        The form used by the kernels.
    residuals : sympy.Matrix, shape (3, 1)
        Interpolation (x, y; length) and tangent continuity (angle) residuals of the span.
    jacobian : sympy.Matrix, shape (3, 5)
        ∂ residuals / ∂ (ρ_a, ρ_b, L, θ_a, θ_b).
    """

    family: Family
    radius: sp.Expr
    curvature: sp.Expr
    heading: sp.Expr
    chord: tuple
    residuals: sp.Matrix
    jacobian: sp.Matrix

    symbols = SYMBOLS
    unknowns = UNKNOWNS
    args = ARGS

    @functools.cached_property
    def heading_integral(self) -> sp.Expr | None:
        """θ(t) − θ_a = L ∫_0^t κ dτ as sympy integrates it (None if it cannot)."""
        return _integrate_heading(self.curvature)

    @functools.cached_property
    def chord_integral(self) -> tuple | None:
        """Canonical chord (X(t), Y(t)) as sympy integrates it (ds = ρ dθ), or None."""
        if self.heading_integral is None:
            return None
        return _chord_by_substitution(self.heading_integral, self.radius)

    @functools.cached_property
    def checks(self) -> dict:
        """Largest relative discrepancy of each declared form against the derivation (30 digits).

        ``heading``: declared θ(t) against L∫κ dt; ``chord_quadrature``: declared chord against
        mpmath quadrature of the heading; ``chord_closed_form``: against sympy's integral.
        """
        points = _sample_points(random.Random(12345))
        out: dict[str, float] = {}
        if self.heading_integral is not None:
            out["heading"] = _check_heading(self.heading, self.heading_integral, points)
        out["chord_quadrature"] = _check_chord(self.chord, self.heading, points)
        if self.chord_integral is not None:
            out["chord_closed_form"] = max(
                _check_heading(c1, c2, points) for c1, c2 in zip(self.chord, self.chord_integral)
            )
        return out

    def verify(self, tol: float = 1e-20) -> dict:
        """Raise ``ValueError`` if a declared form disagrees with the derivation; return the checks."""
        bad = {k: v for k, v in self.checks.items() if not v <= tol}
        if bad:
            raise ValueError(f"family {self.family.name!r}: declared forms disagree with the derivation: {bad}")
        return self.checks

    def latex(self) -> dict[str, str]:
        """LaTeX of the main expressions, by name."""
        out = {
            "radius": sp.latex(self.radius),
            "heading": sp.latex(self.heading),
            "chord_x": sp.latex(self.chord[0]),
            "chord_y": sp.latex(self.chord[1]),
        }
        for k in range(3):
            out[f"residual_{k}"] = sp.latex(self.residuals[k])
        return out

    def evaluate(self, expr, **values):
        """Substitute numbers given by symbol name (``a=1.0, b=2.0, L=1.5, t=1``) and evaluate."""
        subs = {SYMBOLS[k]: v for k, v in values.items()}
        return sp.sympify(expr).subs(subs).rewrite(sp.log).evalf()


def _plain(expr):
    """Replace the stable special functions by their defining formulas (for checking)."""
    return expr.replace(log1p_x, lambda x: sp.log(1 + x) / x).replace(
        dlog1p_x, lambda x: (1 / (1 + x) - sp.log(1 + x) / x) / x
    )


def _sample_points(rng: random.Random, k: int = 5):
    """Random span shapes for checking, with a nearly circular one among them."""
    pts = []
    for i in range(k):
        ra = rng.uniform(0.5, 3.0)
        rb = ra * (1 + 1e-7) if i == 0 else ra * rng.choice([rng.uniform(0.3, 0.9), rng.uniform(1.1, 4.0)])
        pts.append({a: ra, b: rb, L: rng.uniform(0.2, 4.0), t: rng.uniform(0.1, 1.0)})
    return pts


def _rel(x, y):
    x, y = sp.Float(sp.re(x), 40), sp.Float(sp.re(y), 40)
    return float(abs(x - y) / max(abs(y), sp.Float(1e-30)))


def _check_heading(declared, derived, points, dps=30):
    worst = 0.0
    for p in points:
        v1 = _plain(declared).evalf(dps, subs=p)
        v2 = derived.evalf(dps, subs=p)
        worst = max(worst, _rel(v1, v2))
    return worst


def _check_chord(declared, heading, points, dps=30):
    import mpmath as mp

    f_theta = sp.lambdify((tau, a, b, L), _plain(heading.subs(t, tau)), "mpmath")
    worst = 0.0
    with mp.workdps(dps):
        for p in points:
            ra, rb, LL, tt = (mp.mpf(p[s]) for s in (a, b, L, t))
            X = LL * mp.quad(lambda q: mp.cos(f_theta(q, ra, rb, LL)), [0, tt])
            Y = LL * mp.quad(lambda q: mp.sin(f_theta(q, ra, rb, LL)), [0, tt])
            for expr, ref in zip(declared, (X, Y)):
                v = _plain(expr).evalf(dps, subs=p)
                worst = max(worst, float(abs(mp.mpf(str(v)) - ref) / max(abs(X), abs(Y))))
    return worst


def _chord_by_substitution(heading_int, radius):
    """Closed-form canonical chord via ds = ρ dθ, or None.

    Solves θ(t) = u for t, then integrates ρ(t(u)) (cos u, sin u) du from 0 to θ(t) — the route of
    Kuroda et al. (1998) from eq. (6) to eqs. (7)–(8).
    """
    try:
        sols = sp.solve(sp.Eq(heading_int, u), t)
    except NotImplementedError:
        return None
    if len(sols) != 1:
        return None
    rho_u = radius.subs(t, sols[0])
    Phi = sp.Symbol("Phi", positive=True)
    parts = [sp.integrate(rho_u * f(u), (u, 0, Phi), conds="none") for f in (sp.cos, sp.sin)]
    if any(p.has(sp.Integral) for p in parts):
        return None
    return tuple(p.subs(Phi, heading_int) for p in parts)


def _integrate_heading(curvature):
    """θ(t) − θ_a = L ∫_0^t κ dτ, or None when sympy finds no antiderivative.

    ``manualintegrate`` is tried first: it keeps the real branch of the logarithm for positive
    radii, where ``integrate`` returns log(−ρ) terms whose imaginary parts only cancel.
    """
    from sympy.integrals.manualintegrate import manualintegrate

    k = curvature.subs(t, tau)
    F = manualintegrate(k, tau)
    if F.has(sp.Integral) or F.has(sp.I):
        F = sp.integrate(k, tau)
    if F.has(sp.Integral):
        return None
    return L * (F.subs(tau, t) - F.subs(tau, 0))


@functools.lru_cache(maxsize=None)
def derive(family: Family | str) -> SegmentDerivation:
    """Derive heading, chord, span residuals and Jacobian of a segment family (cached per process).

    Declared closed forms are used when the family gives them; :meth:`SegmentDerivation.verify`
    checks them against the integrals (in mpmath) and the test suite runs it for every family.

    Parameters
    ----------
    family : Family or str
        The declaration, or its registry name (``"logspiral"``).

    Returns
    -------
    SegmentDerivation

    Examples
    --------
    >>> d = derive("logspiral")
    >>> float(d.evaluate(d.heading, a=1.0, b=2.0, L=1.0, t=1))  # (L/Δρ) log(ρ_b/ρ_a) = log 2
    0.6931471805599453
    """
    fam = get_family(family)
    if fam.radius is not None:
        radius = sp.sympify(fam.radius(t, a, b))
        curvature = 1 / radius
    else:
        curvature = sp.sympify(fam.curvature(t, a, b))
        radius = 1 / curvature

    if fam.heading is not None:
        heading = sp.sympify(fam.heading(t, a, b, L))
    else:
        heading = heading_int = _integrate_heading(curvature)
        if heading is None:
            raise NotImplementedError(f"family {fam.name!r}: no closed-form heading and none declared")

    if fam.chord is not None:
        chord = tuple(sp.sympify(c) for c in fam.chord(t, a, b, L))
    else:
        chord = _chord_by_substitution(heading, radius)
        if chord is None:
            raise NotImplementedError(
                f"family {fam.name!r}: sympy found no closed-form chord and the family declares none"
            )

    X1, Y1 = (c.subs(t, 1) for c in chord)
    phi1 = heading.subs(t, 1)
    c, s = sp.cos(theta_a), sp.sin(theta_a)
    residuals = sp.Matrix([c * X1 - s * Y1 - dx, s * X1 + c * Y1 - dy, theta_a + phi1 - theta_b])
    jac = residuals.jacobian(sp.Matrix(UNKNOWNS))
    return SegmentDerivation(
        family=fam,
        radius=radius,
        curvature=curvature,
        heading=heading,
        chord=chord,
        residuals=residuals,
        jacobian=jac,
    )
