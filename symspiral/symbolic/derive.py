"""Derive everything about a segment family from its declared curvature profile (sympy only).

For a span of arclength ``L`` with end values ``a``, ``b`` (radii or curvatures) and ``t ∈ [0, 1]``:

* heading   θ(t) − θ_a = L ∫_0^t κ(τ) dτ                             (Kuroda et al. 1998, eq. (6))
* chord     z(t) = L ∫_0^t (cos θ, sin θ) dτ, canonical: start at the origin, heading 0   (eqs. (1), (7))
* residuals r = ( R(θ_a) z(1) − Δp ,  θ_a + (θ(1) − θ_a) − θ_b )                       (eqs. (9), (10))
* Jacobian  ∂r / ∂(a, b, L, θ_a, θ_b)

The heading is, in this order: the family's declared form; for a curvature rational in t, partial
fractions integrated term by term into forms finite at the removable singularities (:mod:`.rational`:
``logdiv`` for linear factors, ``atan_sqrt_x`` for quadratic ones of either discriminant sign); for
sums of exponentials and powers of linear functions, ``expm1_x`` and ``powm1_x`` forms;
sympy's antiderivative for other profiles; else the unevaluated ``L ∫_0^t κ dτ`` (method
``"quadrature-heading"``: the kernels integrate it by Gauss–Legendre inside the chord's quadrature).
A closed form is used only when it passes :func:`check_heading`: at 24 or more end values the family
allows (both signs, the circle a = b exactly and 1e-9, 1e-5 away from it, opposite signs and zeros
for curvature families), its value at 50 digits equals L times mpmath's quadrature of the profile to
1e-40 and its double-precision value to 1e-11, both relative to L t max|κ|.  The chord is in closed
form when the family declares one or sympy finds one (substituting ds = ρ dθ, the route from eq. (6)
to eqs. (7)–(8)) and it passes the same kind of check against quadrature of the heading; otherwise it
stays an unevaluated ``Integral`` here, and the kernels evaluate it and its derivatives
(differentiated under the integral sign) by Gauss–Legendre quadrature (eq. (21)).  Nothing falls back
to zero: a profile that cannot be checked (too few end values without a pole) is an
:class:`~symspiral.errors.InputError` naming it.

The residuals are in units of length (interpolation) and of angle (tangent continuity), not the
multiplied-out eq. (9) and (10) of the paper: eq. (9) as printed is (Δs² + Δρ²)/(ρ Δs) times the
interpolation residual, so it also vanishes at the false root Δs = Δρ = 0, and eq. (10) is Δρ
times the tangent residual, which vanishes on the false branch Δρ = 0 for any Δθ.  The chord is
taken from the span's own turning θ(1) (a function of a, b, L), so θ_b enters only the tangent
residual; at a solution this is eq. (9) with g evaluated at θ_{i+1}.

The package's own declared forms are checked by the test suite (:meth:`SegmentDerivation.verify`);
every other family's forms are checked when it is derived.
"""

from __future__ import annotations

import functools
import random
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..errors import InputError
from ..families import Family, get_family
from .functions import plain

__all__ = ["SegmentDerivation", "derive", "SYMBOLS", "check_heading", "check_chord", "QUADRATURE_HEADING",
           "profile_text"]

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

#: ``SegmentDerivation.method`` of a family whose heading has no checked closed form
QUADRATURE_HEADING = "quadrature-heading"

_DPS = 50
_TOL_50 = 1e-40  # closed form against quadrature at 50 digits, relative to L t max|κ|
_TOL_DOUBLE = 1e-11  # the same form in double precision (a form losing more than ~5 digits is refused)
_N_POINTS = 24  # end values a closed form is checked at (at least 20)
_GRID = np.linspace(0.0, 1.0, 129)  # where the profile is sampled for poles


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
        θ(t) − θ_a in the form the kernels use: a checked closed form, or (method
        ``"quadrature-heading"``) ``L * Integral(κ(τ), (τ, 0, t))``.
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
        ``"closed"`` (closed heading and chord), ``"quadrature"`` (closed heading, chord by
        quadrature) or ``"quadrature-heading"`` (heading and chord by quadrature).
    heading_method : str
        Where the heading came from: ``"declared"``, ``"rational"`` (partial fractions),
        ``"elementary"`` (exponentials and powers of linear functions, :func:`.rational.elementary_heading`),
        ``"sympy"`` or ``"quadrature"``.
    derivation_checks : dict
        The checks run when the family was derived (empty for the package's own declarations,
        which the test suite checks): worst relative errors by name, see :attr:`checks`.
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
    heading_method: str = "declared"
    derivation_checks: dict | None = None

    @property
    def unknowns(self) -> tuple:
        S = self.symbols
        return (S["a"], S["b"], S["L"], S["theta_a"], S["theta_b"])

    @property
    def args(self) -> tuple:
        """The span kernel's arguments: the unknowns, dx, dy and the family's span parameters."""
        S = self.symbols
        return self.unknowns + (S["dx"], S["dy"]) + tuple(S.get("span", ()))

    @property
    def heading_is_quadrature(self) -> bool:
        return self.method == QUADRATURE_HEADING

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
        """Largest relative discrepancy of each closed form against quadrature of the profile.

        ``heading`` (50 digits) and ``heading_double`` (double precision): the heading used against
        L ∫κ dt by mpmath quadrature; ``chord_quadrature`` / ``chord_double``: a closed-form chord
        against L ∫(cos θ, sin θ) dt; ``chord_closed_form``: a declared chord against sympy's
        integral, where sympy finds one.  A quadrature heading has no entry of its own (it is the
        integral); its chord is quadrature too.
        """
        if self.derivation_checks:
            out = dict(self.derivation_checks)
        else:
            out = {}
            pts = check_points(self)
            if not self.heading_is_quadrature:
                out.update(check_heading(self, self.heading, pts))
            if self.chord is not None:
                out.update(check_chord(self, self.heading, self.chord, pts[:20]))
        if self.chord is not None and self.family.chord is not None and "chord_closed_form" not in out:
            ci = self.chord_integral
            if ci is not None:
                pts = _legacy_points(random.Random(12345), self)
                out["chord_closed_form"] = max(_check_same(c1, c2, pts) for c1, c2 in zip(self.chord, ci))
        return out

    def verify(self, tol: float = 1e-20) -> dict:
        """Raise ``ValueError`` if a closed form disagrees with the derivation; return the checks.

        ``tol`` bounds the 50-digit checks; the double-precision ones (``*_double``) are bounded by
        1e-11 (cancellation of at most ~5 digits)."""
        bad = {k: v for k, v in self.checks.items() if not v <= (_TOL_DOUBLE if k.endswith("_double") else tol)}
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

    # ------------------------------------------------------------------ poles
    @functools.cached_property
    def _pole_functions(self):
        S = self.symbols
        args = (t, S["a"], S["b"], *S.get("span", ()))
        kappa = _numeric(args, self.curvature, "numpy")
        den = sp.denom(sp.together(self.curvature)) if self.family.curvature is not None else self.radius
        den = _numeric(args, den, "numpy") if den.has(t) else None
        return kappa, den

    def pole_mask(self, a, b, *span) -> np.ndarray:
        """Which spans (end values ``a``, ``b``, arrays) have a pole of κ, a zero radius or a complex
        profile inside [0, 1] (a radius family or one declared for positive values also where a, b
        differ in sign or vanish); vectorized over
        spans on a grid of 129 values of t, so a pole between two grid values that the profile's
        denominator does not change sign across (a double zero) is found only when the denominator
        comes within 1e-12 of zero relative to its largest value there.  ``span``: the spans' span
        parameter values (one array each) for a family that has them."""
        return ~_admissible(self, np.asarray(a, float), np.asarray(b, float), margin=1e-12, span=span)


# ---------------------------------------------------------------------------------- numeric forms
def _numeric(args, expr, backend: str):
    """``expr`` as a numpy or mpmath function of ``args``, the special functions by their record forms."""
    from ..special import registry

    attr = "numpy" if backend == "numpy" else "mpmath"
    ns = {r.name: getattr(r, attr) for r in registry.records()}
    if backend != "numpy":
        return sp.lambdify(args, expr, modules=[ns, backend])
    # a function numpy does not have (besselj, an unevaluated Integral) is evaluated elementwise in
    # mpmath at double precision instead: the checks then still run, and name what the kernels lack later
    slow = None
    try:
        fast = sp.lambdify(args, expr, modules=[ns, backend])
    except Exception:  # noqa: BLE001  (sympy's printers raise their own error types)
        fast = None

    def f(*xs):
        nonlocal slow
        if fast is not None:
            try:
                return fast(*xs)
            except (NameError, AttributeError):
                pass
        if slow is None:
            g = _numeric(args, expr, "mpmath")
            slow = np.frompyfunc(lambda *v: complex(g(*(float(np.real(x)) for x in v))), len(args), 1)
        return np.asarray(slow(*xs), dtype=complex)

    return f


def _admissible(d: SegmentDerivation, a: np.ndarray, b: np.ndarray, margin: float, span=()) -> np.ndarray:
    """Spans whose profile is finite and real on [0, 1], its denominator bounded away from zero by
    ``margin`` times its largest value (radius families: the radius itself; radius families and those
    declared for positive end values: a·b > 0); ``span``: the spans' span parameter values, one array each."""
    kappa, den = d._pole_functions
    n_span = len(d.symbols.get("span", ()))
    if len(span) != n_span:
        raise ValueError(f"family {d.family.key!r}: {n_span} span parameter arrays expected, got {len(span)}")
    a, b, *span = np.broadcast_arrays(np.ravel(a), np.ravel(b), *(np.ravel(v) for v in span))
    extra = [v[None] for v in span]
    tg = _GRID[:, None]
    with np.errstate(all="ignore"):
        k = np.broadcast_to(np.asarray(kappa(tg, a[None], b[None], *extra), dtype=complex), (len(_GRID), len(a)))
        ok = np.isfinite(k).all(axis=0) & (np.abs(k.imag) <= 1e-12 * np.maximum(np.abs(k.real), 1e-300)).all(axis=0)
        if den is not None:
            q = np.broadcast_to(np.real(np.asarray(den(tg, a[None], b[None], *extra), dtype=complex)), k.shape)
            big = np.abs(q).max(axis=0)
            ok &= np.isfinite(q).all(axis=0) & ((q.min(axis=0) > 0) | (q.max(axis=0) < 0))
            ok &= np.abs(q).min(axis=0) > margin * big
    if d.family.end_values == "radius" or d.family.positive_only:  # one turning sense per span
        ok &= a * b > 0
    return ok


def check_points(d: SegmentDerivation, n: int = _N_POINTS, seed: int = 20261220) -> list[dict]:
    """End values, lengths and fractions t to check closed forms at: ``n`` spans without a pole,
    with a, b of either sign (opposite signs and zeros for curvature families), the circle a = b
    exactly and 1e-9, 1e-5 from it, and t = 1 at every third.

    Raises
    ------
    InputError
        Fewer than 20 such spans were found: the profile cannot be checked.
    """
    rng = random.Random(seed)
    fam = d.family
    signs = [(1, 1), (-1, -1)]
    if fam.end_values == "curvature":
        signs += [(1, -1), (-1, 1), (0, 1), (1, 0), (0, 0)]
    ratios = [1.0, 1 + 1e-9, 1 - 1e-9, 1 + 1e-5, 1 - 1e-5]
    cand = []
    for i in range(12 * n):
        sa, sb = signs[i % len(signs)]
        ra = rng.uniform(0.3, 3.0)
        j = (i // len(signs)) % 8
        r = ratios[j] if j < len(ratios) else rng.choice([rng.uniform(0.25, 0.9), rng.uniform(1.1, 4.0)])
        a = sa * ra
        b = sb * (ra * r if sa else rng.uniform(0.3, 3.0))
        cand.append((float(a), float(b)))
    ca, cb = np.array(cand).T
    ok = _admissible(d, ca, cb, margin=0.02)
    picked = [c for c, good in zip(cand, ok) if good][: n]
    if len(picked) < 20:
        raise InputError(f"family {fam.key!r} ({profile_text(fam)}): cannot be checked — fewer than 20 of "
                         f"{len(cand)} trial end values give a span without a pole or zero radius; "
                         "declare a profile finite for end values near each other")
    out = []
    for k, (a, b) in enumerate(picked):
        out.append({"a": a, "b": b, "L": rng.uniform(0.2, 3.0), "t": 1.0 if k % 3 == 0 else rng.uniform(0.05, 1.0)})
    return out


def profile_text(fam: Family) -> str:
    """The family's profile for messages: its text, else the printed declaration."""
    text = getattr(fam, "profile", "")
    if text:
        return f"{fam.end_values} {text}"
    try:
        A, B = _END_SYMBOLS[fam.end_values]
        f = fam.radius or fam.curvature
        extra = [sp.Symbol(n) for n in fam.span_params]
        return f"{fam.end_values} {sp.sstr(sp.sympify(f(sp.Symbol('t'), sp.Symbol('a'), sp.Symbol('b'), *extra)))}"
    except Exception:  # noqa: BLE001  (only for a message)
        return f"{fam.end_values} profile"


def check_heading(d: SegmentDerivation, heading: sp.Expr, points: list[dict]) -> dict:
    """``heading`` against L ∫_0^t κ dτ (mpmath quadrature at 50 digits) at ``points``: worst
    relative errors ``{"heading": 50-digit form, "heading_double": numpy form}``, relative to
    L t max|κ| on [0, t]; also the value at t = 0 (which must vanish)."""
    import mpmath as mp

    S = d.symbols
    args = (t, S["a"], S["b"], L)
    with mp.workdps(_DPS):
        k = _numeric(args, d.curvature, "mpmath")
        h = _numeric(args, heading, "mpmath")
        worst, worst_d = 0.0, 0.0
        hn = _numeric(args, heading, "numpy")
        for p in points:
            a, b, LL, tt = (mp.mpf(p[x]) for x in ("a", "b", "L", "t"))

            def kk(q):
                return k(q, a, b, LL)

            ref = LL * mp.quad(kk, mp.linspace(0, tt, 5))
            scale = LL * tt * max(abs(mp.mpmathify(kk(mp.mpf(q) * tt))) for q in np.linspace(0, 1, 17))
            scale = max(scale, mp.mpf(10) ** -30)
            val, at0 = _mp_value(h, tt, a, b, LL), _mp_value(h, mp.mpf(0), a, b, LL)
            err = abs(val - ref) / scale if mp.isfinite(val) and mp.isfinite(at0) else mp.inf
            err = max(err, abs(at0) / scale) if mp.isfinite(at0) else err
            worst = max(worst, float(err))
            vd = _double(hn, p)
            ed = abs(vd - complex(ref)) / float(scale) if np.isfinite(vd) else float("inf")
            worst_d = max(worst_d, ed)
    return {"heading": worst, "heading_double": worst_d}


def _mp_value(f, *args):
    """``f(*args)`` in mpmath (NaN where it fails: a division by zero, a domain error)."""
    import mpmath as mp

    try:
        return mp.mpmathify(f(*args))
    except (ArithmeticError, ValueError, TypeError):
        return mp.nan


def _double(f, p) -> complex:
    """``f`` at point ``p`` in double precision (NaN where it fails: a division by zero, a domain error)."""
    try:
        with np.errstate(all="ignore"):
            return complex(np.asarray(f(*(np.float64(p[x]) for x in ("t", "a", "b", "L"))), dtype=complex))
    except (ArithmeticError, ValueError, TypeError):
        return complex("nan")


def check_chord(d: SegmentDerivation, heading: sp.Expr, chord: tuple, points: list[dict]) -> dict:
    """``chord`` against L ∫_0^t (cos θ, sin θ) dτ (mpmath, 50 digits; θ the checked ``heading``),
    relative to the chord's length scale L t: ``{"chord_quadrature", "chord_double"}``."""
    import mpmath as mp

    S = d.symbols
    args = (t, S["a"], S["b"], L)
    worst, worst_d = 0.0, 0.0
    with mp.workdps(_DPS):
        th = _numeric(args, heading, "mpmath")
        cm = [_numeric(args, c, "mpmath") for c in chord]
        cn = [_numeric(args, c, "numpy") for c in chord]
        for p in points:
            a, b, LL, tt = (mp.mpf(p[x]) for x in ("a", "b", "L", "t"))
            nodes = mp.linspace(0, tt, 5)
            ref = (LL * mp.quad(lambda q: mp.cos(th(q, a, b, LL)), nodes),
                   LL * mp.quad(lambda q: mp.sin(th(q, a, b, LL)), nodes))
            for f, fn, r in zip(cm, cn, ref):
                v = _mp_value(f, tt, a, b, LL)
                worst = max(worst, float(abs(v - r) / (LL * tt)) if mp.isfinite(v) else float("inf"))
                vd = _double(fn, p)
                worst_d = max(worst_d, abs(vd - complex(r)) / float(LL * tt) if np.isfinite(vd) else float("inf"))
    return {"chord_quadrature": worst, "chord_double": worst_d}


def _legacy_points(rng: random.Random, d: SegmentDerivation, k: int = 5):
    """Random positive span shapes for comparing two symbolic forms (a nearly circular one first)."""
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


# ---------------------------------------------------------------------------------- closed forms
def _chord_by_substitution(heading_int, radius):
    """Closed-form canonical chord via ds = ρ dθ, or None.

    Solves θ(t) = u for t, then integrates ρ(t(u)) (cos u, sin u) du from 0 to θ(t) — the route of
    Kuroda et al. (1998) from eq. (6) to eqs. (7)–(8).  Tried only where t occurs once in θ(t) and
    no stable special function does (θ = u then inverts by unwinding; elsewhere ``solve`` runs for
    minutes and rarely finds a closed chord).
    """
    from .functions import special_functions

    if sum(1 for e in sp.preorder_traversal(heading_int) if e == t) != 1 or heading_int.has(*special_functions()):
        return None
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
    ``integrate`` returns log(−ρ) terms whose imaginary parts only cancel.  Whatever it returns is
    checked (:func:`check_heading`) before it is used.
    """
    from sympy.integrals.manualintegrate import manualintegrate

    A, B = symbols["a"], symbols["b"]
    k = curvature.subs({t: tau, A: _ap, B: _bp})
    try:
        F = manualintegrate(k, tau)
        if (F.has(sp.Integral) or F.has(sp.I)) and not sp.denom(sp.together(k)).has(tau):
            # integrate() on a quotient by a transcendental function of τ runs for long and finds
            # nothing: tried only where the denominator is free of τ
            F = sp.integrate(k, tau)
    except (NotImplementedError, ValueError, TypeError, RecursionError):
        return None
    if F.has(sp.Integral) or F.has(sp.RootSum):
        return None
    return (L * (F.subs(tau, t) - F.subs(tau, 0))).subs({_ap: A, _bp: B})


def _mirror(fam: Family, A, B, sa, sb):
    """The map of a positive-only declaration onto both turning senses (identity otherwise)."""
    if not fam.positive_only:
        return lambda e: e, lambda c: c
    sg = sp.sign(A)
    to_abs = {sa: sp.Abs(A), sb: sp.Abs(B)}
    return (lambda e: sg * e.subs(to_abs)), (lambda c: (c[0].subs(to_abs), sg * c[1].subs(to_abs)))


def _quadrature_heading(curvature):
    """L ∫_0^t κ(τ) dτ, unevaluated."""
    return L * sp.Integral(curvature.subs(t, tau), (tau, 0, t))


def _profile(fam: Family):
    """A family's end symbols, span parameters, symbol table, the end symbols its profile reads (positive
    stand-ins for a family declared for positive end values) and its radius and curvature."""
    A, B = _END_SYMBOLS[fam.end_values]
    P = tuple(sp.Symbol(name, real=True) for name in fam.span_params)
    S = dict(t=t, a=A, b=B, L=L, theta_a=theta_a, theta_b=theta_b, dx=dx, dy=dy, span=P)
    sa, sb = (_ap, _bp) if fam.positive_only else (A, B)
    if fam.radius is not None:
        radius = sp.sympify(fam.radius(t, sa, sb, *P), strict=True)
        curvature = 1 / radius
    else:
        curvature = sp.sympify(fam.curvature(t, sa, sb, *P), strict=True)
        radius = 1 / curvature
    return A, B, P, S, sa, sb, radius, curvature


def _check_symbols(fam: Family, radius, curvature, sa, sb, P) -> None:
    """InputError where the profile uses names other than t, the end values and the span parameters."""
    extra = (radius if fam.radius is not None else curvature).free_symbols - {t, sa, sb, *P}
    if extra:
        raise InputError(f"family {fam.key!r} ({profile_text(fam)}): the profile uses "
                         f"{', '.join(sorted(map(str, extra)))}; a profile may use t, a, b only (give parameters "
                         "numbers, e.g. params= of declare_family)")


@functools.lru_cache(maxsize=None)
def profile_derivation(family: Family | str) -> SegmentDerivation:
    """The profile of a segment family alone: its radius and curvature as :func:`derive` states them
    (mirrored for a family declared for positive end values), no heading, chord or Jacobian, and none of
    their checks.  Enough for :meth:`SegmentDerivation.pole_mask`, which reads only the profile, at a
    small part of a derivation's cost (a declared family's first fit in a process spent about 5 s of CPU
    deriving it for the pole test alone, its kernels coming from the store).  Cached per process."""
    fam = get_family(family)
    if fam.span_values is not None:  # a member: its declaration's profile, the span values are arguments
        return profile_derivation(fam.base)
    A, B, P, S, sa, sb, radius, curvature = _profile(fam)
    _check_symbols(fam, radius, curvature, sa, sb, P)
    mirror, _ = _mirror(fam, A, B, sa, sb)
    return SegmentDerivation(fam, S, mirror(radius), mirror(curvature), sp.Integer(0), None, sp.Matrix([0, 0]),
                             sp.Matrix([0, 0, 0]), sp.zeros(3, 5), QUADRATURE_HEADING)


@functools.lru_cache(maxsize=None)
def derive(family: Family | str) -> SegmentDerivation:
    """Derive heading, chord, span residuals and Jacobian of a segment family (cached per process).

    Every closed form used is checked against quadrature of the profile (see the module docstring);
    the package's own declared forms are checked by the test suite instead (:meth:`SegmentDerivation.verify`).

    Parameters
    ----------
    family : Family or str
        The declaration, or its registry key (``"logspiral"``, ``"clothoid"``, ``"lac:2"``).

    Returns
    -------
    SegmentDerivation

    Raises
    ------
    InputError
        The profile cannot be checked, or a declared heading or chord disagrees with the profile
        (the message names the family, its profile and the worst error).

    Examples
    --------
    >>> d = derive("logspiral")
    >>> float(d.evaluate(d.heading, a=1.0, b=2.0, L=1.0, t=1))  # (L/Δρ) log(ρ_b/ρ_a) = log 2
    0.6931471805599453
    """
    from ..codegen.store import package_declared

    fam = get_family(family)
    if fam.span_values is not None:  # a member: its declaration's derivation, the span values are arguments
        return derive(fam.base)
    A, B, P, S, sa, sb, radius, curvature = _profile(fam)
    _check_symbols(fam, radius, curvature, sa, sb, P)
    mirror, mirror_chord = _mirror(fam, A, B, sa, sb)
    radius_m, curvature_m = mirror(radius), mirror(curvature)
    trusted = not getattr(fam, "profile", "") and package_declared(fam.radius or fam.curvature)
    # span parameters: the forms are checked with sample values substituted (two signs, two sizes)
    sub = {v: sp.Rational((-1) ** k * (37 + 29 * k), 100) for k, v in enumerate(P)}  # exact: 50-digit checks

    def fixed(e):
        return e.xreplace(sub) if sub else e

    # a provisional derivation: the checks need its symbols, profile and pole test
    probe = SegmentDerivation(fam, {**S, "span": ()}, fixed(radius_m), fixed(curvature_m), sp.Integer(0), None,
                              sp.Matrix([0, 0]), sp.Matrix([0, 0, 0]), sp.zeros(3, 5), QUADRATURE_HEADING)
    checks: dict = {}
    points = None if trusted else check_points(probe)

    def accept(h):
        nonlocal checks
        if trusted:
            return True
        c = check_heading(probe, fixed(mirror(h)), points)
        if c["heading"] <= _TOL_50 and c["heading_double"] <= _TOL_DOUBLE:
            checks = dict(c)
            return True
        return False

    heading, how = None, None
    if fam.heading is not None:
        h = sp.sympify(fam.heading(t, sa, sb, L, *P), strict=True)
        if not accept(h):
            c = check_heading(probe, fixed(mirror(h)), points)
            raise InputError(f"family {fam.key!r} ({profile_text(fam)}): the declared heading disagrees with "
                             f"L ∫κ dt (worst relative error {c['heading']:.3g} at 50 digits, "
                             f"{c['heading_double']:.3g} in double precision): correct or drop heading=")
        heading, how = h, "declared"
    if heading is None:
        from .rational import rational_heading

        k_int = curvature.subs({sa: A, sb: B}) if fam.positive_only else curvature
        rat = rational_heading(k_int, t, L)
        if rat is not None:
            rat = rat.subs({A: sa, B: sb}) if fam.positive_only else rat
            if accept(rat):
                heading, how = rat, "rational"
        if heading is None:
            from .rational import elementary_heading

            el = elementary_heading(k_int, t, L)
            if el is not None:
                el = el.subs({A: sa, B: sb}) if fam.positive_only else el
                if accept(el):
                    heading, how = el, "elementary"
        if heading is None and not sp.cancel(sp.together(curvature)).is_rational_function(t):
            h = _integrate_heading(curvature.subs({sa: A, sb: B}), S)
            if h is not None:
                h = h.subs({A: sa, B: sb})
                if accept(h):
                    heading, how = h, "sympy"
    if heading is None:
        if P:
            raise InputError(f"family {fam.key!r} ({profile_text(fam)}): no closed-form heading was found, and "
                             f"a family with span parameters ({', '.join(fam.span_params)}) needs one: declare "
                             "the heading, or make them fixed parameters")
        heading, how = _quadrature_heading(curvature), "quadrature"

    chord = None
    if how != "quadrature":
        if fam.chord is not None:
            chord = tuple(sp.sympify(c) for c in fam.chord(t, sa, sb, L, *P))
            if not trusted:
                c = check_chord(probe, fixed(mirror(heading)), tuple(map(fixed, mirror_chord(chord))), points[:20])
                if not (c["chord_quadrature"] <= _TOL_50 and c["chord_double"] <= _TOL_DOUBLE):
                    raise InputError(f"family {fam.key!r} ({profile_text(fam)}): the declared chord disagrees "
                                     f"with L ∫(cos θ, sin θ) dt (worst error {c['chord_quadrature']:.3g} at 50 "
                                     f"digits, {c['chord_double']:.3g} in double precision): correct or drop chord=")
                checks.update(c)
        elif fam.chord_method == "auto":
            chord = _chord_by_substitution(heading, radius)
            if chord is not None and not trusted:
                c = check_chord(probe, fixed(mirror(heading)), tuple(map(fixed, mirror_chord(chord))), points[:20])
                if c["chord_quadrature"] <= _TOL_50 and c["chord_double"] <= _TOL_DOUBLE:
                    checks.update(c)
                else:
                    chord = None  # sympy's chord is wrong or unstable somewhere: quadrature

    radius, curvature, heading = radius_m, curvature_m, mirror(heading)
    if chord is not None:
        chord = mirror_chord(chord)

    integrand = sp.Matrix([L * sp.cos(heading), L * sp.sin(heading)])
    if chord is not None:
        X1, Y1 = (c.subs(t, 1) for c in chord)
        method = "closed"
    else:
        X1, Y1 = (sp.Integral(g, (t, 0, 1)) for g in integrand)
        method = QUADRATURE_HEADING if how == "quadrature" else "quadrature"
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
        heading_method=how,
        derivation_checks=checks,
    )

