r"""Rigorous Arb enclosures of chord integrals, for certifying clothoid and quadrature families.

A span whose chord is an integral — an unevaluated ``Integral`` of the derived integrand
``L (cos θ(t), sin θ(t))`` (log-aesthetic and user-declared quadrature families) or a clothoid
moment ``M_n(b, c) = ∫_0^1 tⁿ e^{i(bt + ct²/2)} dt`` (:mod:`symspiral.families.clothoid`) — has no
interval form through elementary functions.  Here each such integral is enclosed by Arb's
rigorous integrator ``acb.integral`` (Gauss–Legendre with error bounds from the integrand's
magnitude on ellipses around each subinterval; F. Johansson, *Numerical integration in arbitrary-
precision ball arithmetic*, ICMS 2018) through python-flint (``pip install 'symspiral[certify]'``):

* the integrands are the sympy-derived expressions of :func:`symspiral.symbolic.derive`, printed
  into functions of Arb complex balls — never hand-written formulas.  The chord and its
  derivatives are paired into complex integrals, ``∫ ∂_p (L e^{iθ}) dt`` for p ∈ {∅, a, b, L}
  (``sympy.diff`` of the complex integrand; its real and imaginary parts are exactly the
  integrands sympy's Leibniz rule gives the residuals and Jacobian), so one integration serves
  an x and a y entry; a clothoid moment is its defining integral ``∫ tⁿ e^{iφ} dt``;
* the span's unknowns enter as balls, so the result encloses the integral for *every* value in
  the ball: on the Krawczyk box this is the interval Jacobian ``J(X)``, not its value at the
  centre;
* functions with a branch cut (``log``, ``sqrt``, non-integer powers, ``|x|``, ``sign``) use
  Arb's analytic-checked versions, and the stable special functions their records' ``acb`` forms
  (:mod:`symspiral.special`: a Taylor series with a rigorous tail bound on balls near the
  removable singularity), so a ball touching a singularity or a cut gives a non-finite value and
  the integrator subdivides.

Residual integrals are computed to the working precision; Jacobian integrals to ``2^-JAC_BITS``
(a Jacobian enclosure needs only to be narrow enough for the contraction test), and no integral
to better than the widths its arguments already have.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Optional

__all__ = ["span_evaluator", "acb_functions", "JAC_BITS", "chord_obstacle"]

#: accuracy goal (bits) of the Jacobian's integrals
JAC_BITS = 96


# ---------------------------------------------------------------- stable functions on acb balls
def acb_functions() -> dict:
    """Name -> function on Arb complex balls, for every function the printed expressions call."""
    import flint

    A = flint.acb

    def mpf(v):
        if isinstance(v, tuple):  # mpmath's raw (sign, man, exp, bc): exact
            sign, man, exp, _ = v
            return A(flint.arb(flint.arf(((-1) ** sign * int(man), int(exp)))))
        return A(v)

    def power(x, y):
        x = A(x)
        if isinstance(y, int):
            return x**y
        return x.pow(A(y), analytic=True)

    ns = {
        "sin": lambda x: A(x).sin(), "cos": lambda x: A(x).cos(), "tan": lambda x: A(x).tan(),
        "exp": lambda x: A(x).exp(), "log": lambda x: A(x).log(analytic=True),
        "sqrt": lambda x: A(x).sqrt(analytic=True), "_pow": power,
        "_abs": lambda x: A(x).real_abs(analytic=True), "_sign": lambda x: A(x).real_sgn(analytic=True),
        "mpf": mpf, "pi": A.pi(), "_I": A(0, 1),
    }
    ns.update(_record_forms())
    return ns


def _record_forms() -> dict:
    """The special-function records' complex-ball forms, by name (:mod:`symspiral.special`)."""
    from ..special import registry

    return {r.name: r.acb for r in registry.records() if r.acb is not None}


# ---------------------------------------------------------------- printing sympy into acb code
_ELEMENTARY = ("sin", "cos", "tan", "exp", "log", "sqrt")


def _known() -> tuple:
    """Functions the printed code may call: the elementary ones and every record with an acb form."""
    return _ELEMENTARY + tuple(sorted(_record_forms()))


def _printer():
    from sympy.printing.pycode import MpmathPrinter

    class _AcbPrinter(MpmathPrinter):
        def _print_ImaginaryUnit(self, e):
            return "_I"

        def _print_Abs(self, e):
            return f"_abs({self._print(e.args[0])})"

        def _print_sign(self, e):
            return f"_sign({self._print(e.args[0])})"

        def _print_Pow(self, e, rational=False):
            base, ex = e.args
            if ex.is_Integer:
                return f"({self._print(base)})**({int(ex)})"
            if ex == 1 / 2:
                return f"sqrt({self._print(base)})"
            return f"_pow({self._print(base)}, {self._print(ex)})"

        def _print_Integral(self, e):
            raise ValueError("an integral left in an Arb expression")

    return _AcbPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                        "user_functions": {n: n for n in _known()}})


def _lambdify(args, exprs):
    import sympy as sp

    return sp.lambdify(list(args), exprs, modules=[acb_functions()], printer=_printer(), cse=True,
                       docstring_limit=0)


# ---------------------------------------------------------------- the span evaluator
def _drop_delta(e):
    import sympy as sp

    return e.replace(sp.DiracDelta, lambda *a: sp.Integer(0))


def _moment_classes() -> tuple:
    from ..symbolic import functions

    return tuple(getattr(functions, "_MOMENT_CLASSES", {}).values())


def _moment_integrand(f, t):
    """``(G, part)``: the complex integrand tⁿ e^{iφ} of a clothoid moment call, from its definition."""
    import sympy as sp

    integral = f.func(*f.args)._eval_rewrite_as_log(*f.args)  # ∫_0^1 τⁿ cos|sin φ(τ) dτ
    (var, lo, hi), = integral.limits
    if (lo, hi) != (0, 1):
        raise ValueError(f"{f.func.__name__}: integral over ({lo}, {hi})")
    g = integral.function.subs(var, t)
    trig = [a for a in g.atoms(sp.cos, sp.sin)]
    if len(trig) != 1:
        raise ValueError(f"{f.func.__name__}: no single phase in its defining integrand")
    phase = trig[0].args[0]
    G = g.subs(trig[0], sp.exp(sp.I * phase))
    return G, ("re" if trig[0].func is sp.cos else "im")


class _Atoms:
    """The integrals of a span's expressions: complex integrands ``G_k(t, args)`` and, per atom,
    which integrand and which part (real / imaginary) it is."""

    def __init__(self, d):
        self.t = d.symbols["t"]
        self.G: list = []
        self.index: dict = {}
        self.atoms: dict = {}  # sympy node -> (k, part)

    def integrand(self, G) -> int:
        if G not in self.index:
            self.index[G] = len(self.G)
            self.G.append(G)
        return self.index[G]


def chord_obstacle(family) -> str:
    """Why the family's chord integrals cannot be enclosed here ('' when they can)."""
    import sympy as sp

    try:
        import flint  # noqa: F401
    except ImportError:
        return "rigorous enclosures of the chord integrals need python-flint (pip install 'symspiral[certify]')"
    from ..symbolic import derive

    d = derive(family)
    exprs = list(d.residuals) + list(d.jacobian)
    if any(e.has(sp.Derivative) for e in exprs):
        return "an unevaluated Derivative in the derived expressions"
    return ""


@functools.lru_cache(maxsize=None)
def span_evaluator(family) -> Optional[tuple]:
    """``(func, obstacle)`` over Arb balls for a family whose chord is an integral, else None.

    ``func(a, b, L, θa, θb, dx, dy)`` (arb balls) returns the 3 residuals and the 3 × 5 Jacobian
    (row-major) as arb balls, or the int 0 for structural zeros: the layout of
    :func:`symspiral.interval.arb_span_evaluator`.
    """
    import sympy as sp

    from ..symbolic import derive

    d = derive(family)
    res, jac = list(d.residuals), list(d.jacobian)
    exprs = res + jac
    moments = _moment_classes()
    has_int = any(e.has(sp.Integral) for e in exprs)
    calls = set()
    for e in exprs:
        calls |= {f for f in e.atoms(sp.Function) if isinstance(f, moments)}
    if not has_int and not calls:
        return None
    why = chord_obstacle(family)
    if why:
        return None, why
    t = d.symbols["t"]
    A = _Atoms(d)
    if has_int:
        a, b, L = d.unknowns[:3]
        for p in (None, a, b, L):  # the chord and its derivatives, paired into complex integrals
            gx, gy = (_drop_delta(sp.diff(g, p)) if p is not None else g for g in d.integrand)
            k = A.integrand(gx + sp.I * gy)
            A.atoms[sp.Integral(gx, (t, 0, 1))] = (k, "re")
            A.atoms[sp.Integral(gy, (t, 0, 1))] = (k, "im")
        for e in exprs:
            for node in e.atoms(sp.Integral):
                if node in A.atoms:
                    continue
                (var, lo, hi), = node.limits
                if (lo, hi) != (0, 1):
                    return None, f"an integral over ({lo}, {hi}) in the derived expressions"
                A.atoms[node] = (A.integrand(node.function.subs(var, t)), "re")
    for f in calls:
        try:
            G, part = _moment_integrand(f, t)
        except ValueError as exc:
            return None, str(exc)
        A.atoms[f] = (A.integrand(G), part)
    used = [node for node in A.atoms if any(e.has(node) for e in exprs)]
    syms = sp.symbols(f"_q0:{len(used)}", real=True)
    sub = dict(zip(used, syms))
    res_s = [e.xreplace(sub) for e in res]
    jac_s = [e.xreplace(sub) for e in jac]
    in_res = {A.atoms[node][0] for node in used if any(e.has(node) for e in res)}
    args = tuple(d.args)
    outer = _lambdify(args + syms, res_s + jac_s)
    integrands = [_lambdify((t,) + args, G) for G in A.G]
    parts = [A.atoms[node] for node in used]
    return _SpanFunc(outer, integrands, parts, in_res), ""


class _SpanFunc:
    """The span's residuals and Jacobian over Arb balls (see :func:`span_evaluator`)."""

    def __init__(self, outer, integrands, parts, in_res):
        self.outer, self.integrands, self.parts, self.in_res = outer, integrands, parts, in_res

    def __call__(self, *vals):
        import flint

        A = flint.acb
        z = [A(v) for v in vals]
        prec = flint.ctx.prec
        width = 0.0  # widest relative radius of the span's unknowns
        for v in vals[:5]:
            v = flint.arb(v)
            if v.is_finite():
                width = max(width, float(v.rad()) / max(1.0, abs(float(v.mid()))))
            else:
                width = math.inf
        if not math.isfinite(width):
            return [flint.arb("nan")] * 18
        values = []
        for k, g in enumerate(self.integrands):
            goal = prec if k in self.in_res else min(prec, JAC_BITS)
            tol = max(2.0 ** -goal, width * 2.0 ** -10)
            values.append(A.integral(lambda x, _an, g=g: g(x, *z), 0, 1, rel_tol=tol, abs_tol=tol))
        q = [values[k].real if part == "re" else values[k].imag for k, part in self.parts]
        out = self.outer(*z, *q)
        return [o if (type(o) is int and o == 0) else A(o).real for o in out]


def mp_span_evaluator(family, tracker) -> Optional[Callable]:
    """The span evaluator of :func:`span_evaluator` on mpmath numbers (None without python-flint or
    when the family's chord is no integral): balls at ``mp.prec``, their midpoints returned as mpf,
    the largest ball radius recorded in ``tracker.error`` (a rigorous bound where ``mpmath.quad``
    gives an estimate).  For the high-precision Newton iteration of :func:`symspiral.verify`."""
    try:
        import flint
    except ImportError:
        return None
    got = span_evaluator(family)
    if got is None or got[0] is None:
        return None
    func = got[0]

    def evaluate(*args):
        from mpmath import mp

        from .interval import _arf_to_mpf, mpf_to_arb

        old, flint.ctx.prec = flint.ctx.prec, mp.prec
        try:
            out = func(*(mpf_to_arb(v) for v in args))
            vals = []
            for i, o in enumerate(out):  # the residuals' radii are the quadrature error (the Jacobian's
                # integrals stop at 2^-JAC_BITS: enough for Newton's steps)
                if type(o) is int:
                    vals.append(mp.mpf(o))
                    continue
                if not o.is_finite():
                    vals.append(mp.nan)
                    tracker.error = math.inf if i < 3 else tracker.error
                    continue
                vals.append(_arf_to_mpf(o.mid(), math.nan))
                if i < 3:
                    tracker.error = max(tracker.error, float(o.rad()))
            return vals
        finally:
            flint.ctx.prec = old

    return evaluate
