"""Derive everything about a segment family from its declared curvature profile (sympy only).

For a span of arclength ``L`` with end values ``a``, ``b`` (radii or curvatures) and ``t ∈ [0, 1]``:

* heading   θ(t) − θ_a = L ∫_0^t κ(τ) dτ                             (Kuroda et al. 1998, eq. (6))
* chord     z(t) = L ∫_0^t (cos θ, sin θ) dτ, canonical: start at the origin, heading 0   (eqs. (1), (7))
* residuals r = ( R(θ_a) z(1) − Δp ,  θ_a + (θ(1) − θ_a) − θ_b )                       (eqs. (9), (10))
* Jacobian  ∂r / ∂(a, b, L, θ_a, θ_b)

The chord is in closed form when the family declares one or sympy finds one (substituting ds = ρ dθ,
the route from eq. (6) to eqs. (7)–(8)); otherwise it stays an unevaluated ``Integral`` here, and
the kernels evaluate it and its derivatives (differentiated under the integral sign) by
Gauss–Legendre quadrature (eq. (21)).

The residuals are in units of length (interpolation) and of angle (tangent continuity), not the
multiplied-out eq. (9) and (10) of the paper: eq. (9) as printed is (Δs² + Δρ²)/(ρ Δs) times the
interpolation residual, so it also vanishes at the false root Δs = Δρ = 0, and eq. (10) is Δρ
times the tangent residual, which vanishes on the false branch Δρ = 0 for any Δθ.  The chord is
taken from the span's own turning θ(1) (a function of a, b, L), so θ_b enters only the tangent
residual; at a solution this is eq. (9) with g evaluated at θ_{i+1}.

Declared closed forms (``Family.heading``, ``Family.chord``) are checked by
:meth:`SegmentDerivation.verify` in mpmath at 30 digits against the derived integral and, for the
chord, against mpmath quadrature of the heading.
"""

from __future__ import annotations

import functools
import random
from dataclasses import dataclass

import sympy as sp

from ..families import Family, get_family
from .functions import plain

__all__ = ["SegmentDerivation", "derive", "SYMBOLS"]

t, tau, u = sp.symbols("t tau u", positive=True)
L = sp.Symbol("L", positive=True)
theta_a, theta_b, dx, dy = sp.symbols("theta_a theta_b dx dy", real=True)
_ap, _bp = sp.symbols("a_p b_p", positive=True)  # positive stand-ins for integration

_END_SYMBOLS = {
    "radius": sp.symbols("rho_a rho_b", real=True),
    "curvature": sp.symbols("kappa_a kappa_b", real=True),
}

#: the log spiral's symbols by name (other families: ``derive(f).symbols``)
SYMBOLS = dict(t=t, a=_END_SYMBOLS["radius"][0], b=_END_SYMBOLS["radius"][1], L=L,
               theta_a=theta_a, theta_b=theta_b, dx=dx, dy=dy)


@dataclass(frozen=True)
class SegmentDerivation:
    """The derived equations of one segment family, as inspectable sympy objects.

    Attributes
    ----------
    family : Family
    symbols : dict
        Symbols by role: ``t, a, b, L, theta_a, theta_b, dx, dy`` (a, b named ρ or κ).
    radius, curvature : sympy.Expr
        ρ(t) and κ(t) = 1/ρ(t) on the span (t ∈ [0, 1]).
    heading : sympy.Expr
        θ(t) − θ_a in the form the kernels use (the declared stable form, else the integral).
        ``heading_integral`` (lazy) is the integral as sympy finds it.
    chord : tuple of sympy.Expr or None
        Closed-form canonical chord (X(t), Y(t)), or None when it is left to quadrature.
    integrand : sympy.Matrix, shape (2, 1)
        ``L (cos θ(t), sin θ(t))``: the chord is its integral over t ∈ [0, 1].
    residuals : sympy.Matrix, shape (3, 1)
        Interpolation (x, y; length) and tangent continuity (angle) residuals of the span.
    jacobian : sympy.Matrix, shape (3, 5)
        ∂ residuals / ∂ (a, b, L, θ_a, θ_b); with quadrature, integrals of the differentiated integrand.
    method : str
        ``"closed"`` or ``"quadrature"``.
    """

    family: Family
    symbols: dict
    radius: sp.Expr
    curvature: sp.Expr
    heading: sp.Expr
    chord: tuple | None
    integrand: sp.Matrix
    residuals: sp.Matrix
    jacobian: sp.Matrix
    method: str

    @property
    def unknowns(self) -> tuple:
        S = self.symbols
        return (S["a"], S["b"], S["L"], S["theta_a"], S["theta_b"])

    @property
    def args(self) -> tuple:
        S = self.symbols
        return self.unknowns + (S["dx"], S["dy"])

    @functools.cached_property
    def heading_integral(self) -> sp.Expr | None:
        """θ(t) − θ_a = L ∫_0^t κ dτ as sympy integrates it (None if it cannot)."""
        return _integrate_heading(self.curvature, self.symbols)

    @functools.cached_property
    def chord_integral(self) -> tuple | None:
        """Canonical chord (X(t), Y(t)) as sympy integrates it (ds = ρ dθ), or None."""
        if self.heading_integral is None:
            return None
        return _chord_by_substitution(self.heading_integral, self.radius)

    @functools.cached_property
    def checks(self) -> dict:
        """Largest relative discrepancy of each declared form against the derivation (30 digits).

        ``heading``: the heading used against L∫κ dt; ``chord_quadrature``: a closed-form chord
        against mpmath quadrature of the heading; ``chord_closed_form``: against sympy's integral.
        """
        points = _sample_points(random.Random(12345), self)
        out: dict[str, float] = {}
        if self.family.chord_method == "quadrature" or self.heading_integral is None:
            out["heading_quadrature"] = _check_heading_quadrature(self, points)
        else:
            out["heading"] = _check_same(self.heading, self.heading_integral, points)
        if self.chord is not None:
            out["chord_quadrature"] = _check_chord(self, points)
            if self.family.chord is not None and self.chord_integral is not None:
                out["chord_closed_form"] = max(
                    _check_same(c1, c2, points) for c1, c2 in zip(self.chord, self.chord_integral)
                )
        return out

    def verify(self, tol: float = 1e-20) -> dict:
        """Raise ``ValueError`` if a declared form disagrees with the derivation; return the checks."""
        bad = {k: v for k, v in self.checks.items() if not v <= tol}
        if bad:
            raise ValueError(f"family {self.family.key!r}: declared forms disagree with the derivation: {bad}")
        return self.checks

    def latex(self) -> dict[str, str]:
        """LaTeX of the main expressions, by name."""
        out = {"radius": sp.latex(self.radius), "curvature": sp.latex(self.curvature), "heading": sp.latex(self.heading)}
        if self.chord is not None:
            out["chord_x"], out["chord_y"] = (sp.latex(c) for c in self.chord)
        for k in range(3):
            out[f"residual_{k}"] = sp.latex(self.residuals[k])
        return out

    def evaluate(self, expr, **values):
        """Substitute numbers given by role (``a=1.0, b=2.0, L=1.5, t=1``) and evaluate."""
        subs = {self.symbols[k]: sp.Float(v, 30) if isinstance(v, float) else v for k, v in values.items()}
        # substitute first: the stable functions take their limits at removable singularities
        # (logdiv(a, a) = 1/a) before anything is rewritten into 0/0
        return plain(sp.sympify(expr, strict=True).subs(subs)).evalf(30)  # strict: a string is refused, never run


def _sample_points(rng: random.Random, d: SegmentDerivation, k: int = 5):
    """Random span shapes for checking (positive end values; a nearly circular one first)."""
    S = d.symbols
    pts = []
    for i in range(k):
        ra = rng.uniform(0.5, 3.0)
        rb = ra * (1 + 1e-7) if i == 0 else ra * rng.choice([rng.uniform(0.3, 0.9), rng.uniform(1.1, 4.0)])
        pts.append({S["a"]: ra, S["b"]: rb, S["L"]: rng.uniform(0.2, 4.0), t: rng.uniform(0.1, 1.0)})
    return pts


def _rel(x, y):
    x, y = sp.Float(sp.re(x), 40), sp.Float(sp.re(y), 40)
    return float(abs(x - y) / max(abs(y), sp.Float(1e-30)))


def _check_same(e1, e2, points, dps=30):
    return max(_rel(plain(e1).evalf(dps, subs=p), plain(e2).evalf(dps, subs=p)) for p in points)


def _check_heading_quadrature(d: SegmentDerivation, points, dps=30):
    import mpmath as mp

    S = d.symbols
    args = (t, S["a"], S["b"], S["L"])
    k = sp.lambdify(args, plain(d.curvature), "mpmath")
    h = sp.lambdify(args, plain(d.heading), "mpmath")
    worst = 0.0
    with mp.workdps(dps):
        for p in points:
            ra, rb, LL, tt = (mp.mpf(p[s]) for s in (S["a"], S["b"], S["L"], t))
            ref = LL * mp.quad(lambda q: k(q, ra, rb, LL), [0, tt])
            worst = max(worst, float(abs(h(tt, ra, rb, LL) - ref) / abs(ref)))
    return worst


def _check_chord(d: SegmentDerivation, points, dps=30):
    import mpmath as mp

    S = d.symbols
    args = (t, S["a"], S["b"], S["L"])
    f_theta = sp.lambdify(args, plain(d.heading), "mpmath")
    chord = [sp.lambdify(args, plain(c), "mpmath") for c in d.chord]
    worst = 0.0
    with mp.workdps(dps):
        for p in points:
            ra, rb, LL, tt = (mp.mpf(p[s]) for s in (S["a"], S["b"], S["L"], t))
            X = LL * mp.quad(lambda q: mp.cos(f_theta(q, ra, rb, LL)), [0, tt])
            Y = LL * mp.quad(lambda q: mp.sin(f_theta(q, ra, rb, LL)), [0, tt])
            for c, ref in zip(chord, (X, Y)):
                worst = max(worst, float(abs(c(tt, ra, rb, LL) - ref) / max(abs(X), abs(Y))))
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


def _integrate_heading(curvature, symbols):
    """θ(t) − θ_a = L ∫_0^t κ dτ for positive end values, or None when sympy finds no antiderivative.

    ``manualintegrate`` is tried first: it keeps the real branch of the logarithm, where
    ``integrate`` returns log(−ρ) terms whose imaginary parts only cancel.
    """
    from sympy.integrals.manualintegrate import manualintegrate

    A, B = symbols["a"], symbols["b"]
    k = curvature.subs({t: tau, A: _ap, B: _bp})
    F = manualintegrate(k, tau)
    if F.has(sp.Integral) or F.has(sp.I):
        F = sp.integrate(k, tau)
    if F.has(sp.Integral):
        return None
    return (L * (F.subs(tau, t) - F.subs(tau, 0))).subs({_ap: A, _bp: B})


@functools.lru_cache(maxsize=None)
def derive(family: Family | str) -> SegmentDerivation:
    """Derive heading, chord, span residuals and Jacobian of a segment family (cached per process).

    Declared closed forms are used when the family gives them; :meth:`SegmentDerivation.verify`
    checks them against the integrals (in mpmath) and the test suite runs it for every family.

    Parameters
    ----------
    family : Family or str
        The declaration, or its registry key (``"logspiral"``, ``"clothoid"``, ``"lac:2"``).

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
    A, B = _END_SYMBOLS[fam.end_values]
    S = dict(t=t, a=A, b=B, L=L, theta_a=theta_a, theta_b=theta_b, dx=dx, dy=dy)
    sa, sb = (_ap, _bp) if fam.positive_only else (A, B)
    if fam.radius is not None:
        radius = sp.sympify(fam.radius(t, sa, sb), strict=True)
        curvature = 1 / radius
    else:
        curvature = sp.sympify(fam.curvature(t, sa, sb), strict=True)
        radius = 1 / curvature

    if fam.heading is not None:
        heading = sp.sympify(fam.heading(t, sa, sb, L), strict=True)
    else:
        heading = _integrate_heading(curvature.subs({sa: A, sb: B}), S)
        if heading is None:
            raise NotImplementedError(f"family {fam.key!r}: no closed-form heading and none declared")
        heading = heading.subs({A: sa, B: sb})

    chord = None
    if fam.chord is not None:
        chord = tuple(sp.sympify(c) for c in fam.chord(t, sa, sb, L))
    elif fam.chord_method == "auto":
        chord = _chord_by_substitution(heading, radius)

    if fam.positive_only:
        # declared for positive end values: a span turning right is the mirror image (y -> -y)
        sg = sp.sign(A)
        to_abs = {sa: sp.Abs(A), sb: sp.Abs(B)}
        radius, curvature, heading = (sg * e.subs(to_abs) for e in (radius, curvature, heading))
        if chord is not None:
            chord = (chord[0].subs(to_abs), sg * chord[1].subs(to_abs))

    integrand = sp.Matrix([L * sp.cos(heading), L * sp.sin(heading)])
    if chord is not None:
        X1, Y1 = (c.subs(t, 1) for c in chord)
        method = "closed"
    else:
        X1, Y1 = (sp.Integral(g, (t, 0, 1)) for g in integrand)
        method = "quadrature"
    phi1 = heading.subs(t, 1)
    c, s = sp.cos(theta_a), sp.sin(theta_a)
    residuals = sp.Matrix([c * X1 - s * Y1 - dx, s * X1 + c * Y1 - dy, theta_a + phi1 - theta_b])
    jac = residuals.jacobian(sp.Matrix([A, B, L, theta_a, theta_b]))
    if fam.positive_only:
        # sign(a) of the mirror image is locally constant on valid spans (a ≠ 0): drop its DiracDelta
        jac = jac.replace(sp.DiracDelta, lambda *args: sp.Integer(0))
    return SegmentDerivation(
        family=fam,
        symbols=S,
        radius=radius,
        curvature=curvature,
        heading=heading,
        chord=chord,
        integrand=integrand,
        residuals=residuals,
        jacobian=jac,
        method=method,
    )
