r"""Rigorous Arb enclosures of span expressions and chord integrals: clothoid, quadrature and declared families.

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
* functions with a branch cut (``log``, ``sqrt``, non-integer powers, ``|x|``, ``sign``, the
  inverse trigonometric and hyperbolic functions) get the integrator's ``analytic`` flag and
  return a non-finite ball on a ball touching their cut, and the stable special functions use
  their records' ``acb`` forms (:mod:`symspiral.special`: a Taylor series with a rigorous tail
  bound on balls near the removable singularity), so the integrator subdivides there;
* constants (π, e) are made at the precision of each call; a ``Piecewise`` (the arctan / artanh
  branches of a rational profile's heading, sympy's case splits) is decided on balls in
  three-valued logic (:func:`_pw`): an undecided condition joins the branches, and no complex
  numbers are ever compared;
* a heading left as an unevaluated integral (no closed form) is enclosed inside the integrand by
  a nested ``acb.integral`` on each call;
* a function with no ball version here (Γ, Bessel functions, ...) is named, never evaluated:
  ``chord_obstacle`` returns "not certifiable: gamma (no interval version)".

Without python-flint, :func:`mp_quad` takes mpmath's quadrature to the working precision where its
error estimate allows (an estimate: such splines verify but are not certified).

Residual integrals are computed to the working precision; Jacobian integrals to ``2^-JAC_BITS``
(a Jacobian enclosure needs only to be narrow enough for the contraction test), and no integral
to better than the widths its arguments already have.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Optional

__all__ = ["span_evaluator", "acb_functions", "JAC_BITS", "chord_obstacle", "not_certifiable", "obstacle_text",
           "mp_quad", "with_fallback"]

#: accuracy goal (bits) of the Jacobian's integrals
JAC_BITS = 96


# ---------------------------------------------------------------- sympy -> Arb: the function table
#: sympy function class name -> (Arb method, has a branch cut): the functions the printed code calls.
#: A branch-cut function gets the integrator's ``analytic`` flag: on a ball touching its cut it
#: returns a non-finite value, and ``acb.integral`` subdivides (or gives up) rather than integrate
#: across the cut.
_ELEMENTARY = {
    "sin": ("sin", False), "cos": ("cos", False), "tan": ("tan", False), "cot": ("cot", False),
    "sec": ("sec", False), "csc": ("csc", False), "sinh": ("sinh", False), "cosh": ("cosh", False),
    "tanh": ("tanh", False), "coth": ("coth", False), "sech": ("sech", False), "csch": ("csch", False),
    "exp": ("exp", False), "log": ("log", True), "atan": ("atan", True), "asin": ("asin", True),
    "acos": ("acos", True), "atanh": ("atanh", True), "asinh": ("asinh", True), "acosh": ("acosh", True),
    "Abs": ("real_abs", True), "sign": ("real_sgn", True),
}
#: where the inverse functions' (principal) branch cuts lie: on the real axis outside (−1, 1)
#: ("real"), on the imaginary axis outside (−i, i) ("imag"), on the real axis left of 1 ("left1")
_CUTS = {"atanh": "real", "asin": "real", "acos": "real", "atan": "imag", "asinh": "imag", "acosh": "left1"}


def _cut_free(z, where: str) -> bool:
    """The complex ball z keeps away from the branch cut ``where`` (:data:`_CUTS`)."""
    if where == "imag":
        z = z * _acb()(0, 1)  # rotates the imaginary axis onto the real one
    re, im = z.real, z.imag
    if not (im.contains(0)):  # off the real axis
        return True
    if where == "left1":
        return bool(re > 1)
    return bool(abs(re) < 1)


def _acb():
    import flint

    return flint.acb


def _method(name: str, cut: bool):
    """``f(x, analytic)`` on complex balls: Arb's method, with the analytic check where there is a cut."""
    A = _acb()
    if name in ("log", "real_abs", "real_sgn"):
        return lambda x, an=False: getattr(A(x), name)(analytic=bool(an))
    if cut:
        where = _CUTS[name]

        def f(x, an=False):
            x = A(x)
            if an and not _cut_free(x, where):
                return A("nan")
            return getattr(x, name)()

        return f
    return lambda x, an=False: getattr(A(x), name)()


# ---------------------------------------------------------------- three-valued logic on balls
# A condition of a Piecewise evaluated on balls is True, False or undecided (None): a ball may hold
# points on both sides.  Comparisons never call Python's ordering of complex balls (which raises).
def _real_part(x):
    """The real ball of x when x is real (an acb's imaginary part exactly 0), else None."""
    import flint

    if isinstance(x, flint.acb):
        return x.real if x.imag.is_zero() else None
    if isinstance(x, flint.arb):
        return x
    if isinstance(x, (bool, int, float)):
        return flint.arb(x)
    return None


def _cmp(op: str, x, y):
    """``x op y`` on balls: True / False where decided for every point of the balls, else None."""
    d = _real_part(x - y)
    if op in ("==", "!="):
        import flint

        z = flint.acb(x - y)
        if z.is_exact() and z.is_zero():
            same = True
        elif not z.contains(0):
            same = False
        else:
            return None
        return same if op == "==" else not same
    if d is None:  # an ordering of complex numbers: no decision (the formula is not analytic there)
        return None
    if op in ("<", "<="):
        d, op = -d, op.replace("<", ">")
    if op == ">":
        return True if d > 0 else (False if d <= 0 else None)
    return True if d >= 0 else (False if d < 0 else None)


def _and(*xs):
    if any(x is False for x in xs):
        return False
    return True if all(x is True for x in xs) else None


def _or(*xs):
    if any(x is True for x in xs):
        return True
    return False if all(x is False for x in xs) else None


def _not(x):
    return None if x is None else not x


def _pw(*pairs):
    """Piecewise on balls: the first branch certainly taken, joined with every undecided branch before it.

    Each branch's formula evaluated on the whole ball encloses its values on the part where its
    condition holds, so the union of the possible branches encloses the Piecewise; a branch that
    cannot be bounded there makes the result non-finite.
    """
    out = None
    for value, cond in pairs:
        if cond is False:
            continue
        out = value if out is None else _union(out, value)
        if cond is True:
            return out
    return out if out is not None else _acb()("nan")


def _union(x, y):
    import flint

    if not (isinstance(x, flint.acb) or isinstance(y, flint.acb)):
        return flint.arb(x).union(flint.arb(y))
    return flint.acb(x).union(flint.acb(y))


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

    def power(x, y, an=False):
        x = A(x)
        if isinstance(y, int):
            return x**y
        return x.pow(A(y), analytic=bool(an))

    ns = {name: _method(meth, cut) for name, (meth, cut) in _ELEMENTARY.items()}
    ns.update(_pow=power, mpf=mpf, _I=A(0, 1), _an=False, _cmp=_cmp, _and=_and, _or=_or, _not=_not, _pw=_pw,
              _sqrt=lambda x, an=False: A(x).sqrt(analytic=bool(an)),
              _rsqrt=lambda x, an=False: A(x).rsqrt(analytic=bool(an)),
              # constants at the precision of the call, not of the moment the code was made
              _pi=lambda: A.pi(), _e=lambda: A(1).exp(), _euler=lambda: A(flint.arb.const_euler()),
              _catalan=lambda: A(flint.arb.const_catalan()), _phi=lambda: (1 + A(5).sqrt()) / 2)
    ns.update(_record_forms())
    return ns


def _record_forms() -> dict:
    """The special-function records' complex-ball forms, by name (:mod:`symspiral.special`)."""
    from ..special import registry

    return {r.name: r.acb for r in registry.records() if r.acb is not None}


# ---------------------------------------------------------------- printing sympy into Arb code
_CONSTANTS = {"Pi": "_pi()", "Exp1": "_e()", "EulerGamma": "_euler()", "Catalan": "_catalan()",
              "GoldenRatio": "_phi()"}
_RELATIONS = {"StrictLessThan": "<", "LessThan": "<=", "StrictGreaterThan": ">", "GreaterThan": ">=",
              "Equality": "==", "Unequality": "!="}


def not_certifiable(exprs, allowed=()) -> list:
    """Names of the functions in ``exprs`` that have no ball version here (sorted; [] when all have).

    ``allowed``: further sympy function classes handled elsewhere (the clothoid moments).  An
    unevaluated ``Derivative`` or ``Subs`` is reported by that name.
    """
    import sympy as sp

    known = set(_ELEMENTARY) | set(_record_forms()) | {"Piecewise"}  # Piecewise: decided on balls
    bad = set()
    for e in exprs:
        e = sp.sympify(e)
        for f in e.atoms(sp.Function):
            name = type(f).__name__
            if name not in known and not isinstance(f, tuple(allowed)):
                bad.add(name)
        for cls in (sp.Derivative, sp.Subs):
            if e.has(cls):
                bad.add(cls.__name__)
    return sorted(bad)


def obstacle_text(names) -> str:
    """The report's words for functions without a ball version."""
    return "not certifiable: " + ", ".join(names) + " (no interval version)"


def _printer():
    """A printer of sympy expressions into calls of :func:`acb_functions` (also valid on arb balls
    through :func:`symspiral.verify.interval.arb_namespace`): branch-cut functions take the integrator's
    ``analytic`` flag ``_an``, constants are made at the working precision, and a Piecewise is
    decided on balls (:func:`_pw`), never by comparing complex numbers."""
    from sympy.printing.pycode import MpmathPrinter

    class _ArbPrinter(MpmathPrinter):
        def _print_ImaginaryUnit(self, e):
            return "_I"

        def _print_Pow(self, e, rational=False):
            base, ex = e.args
            b = self._print(base)
            if ex.is_Integer:
                return f"({b})**({int(ex)})"
            if ex == _half():
                return f"_sqrt({b}, _an)"
            if ex == -_half():
                return f"_rsqrt({b}, _an)"
            return f"_pow({b}, {self._print(ex)}, _an)"

        def _print_Piecewise(self, e):
            return "_pw(" + ", ".join(f"({self._print(v)}, {self._print(c)})" for v, c in e.args) + ")"

        def _print_Relational(self, e):
            op = _RELATIONS[type(e).__name__]
            return f"_cmp({op!r}, {self._print(e.lhs)}, {self._print(e.rhs)})"

        def _print_And(self, e):
            return "_and(" + ", ".join(self._print(a) for a in e.args) + ")"

        def _print_Or(self, e):
            return "_or(" + ", ".join(self._print(a) for a in e.args) + ")"

        def _print_Not(self, e):
            return f"_not({self._print(e.args[0])})"

        def _print_BooleanTrue(self, e):
            return "True"

        def _print_BooleanFalse(self, e):
            return "False"

        def _print_Integral(self, e):
            raise ValueError("an integral left in an Arb expression")

    for name, code in _CONSTANTS.items():
        setattr(_ArbPrinter, f"_print_{name}", lambda self, e, code=code: code)
    for rel in _RELATIONS:
        setattr(_ArbPrinter, f"_print_{rel}", _ArbPrinter._print_Relational)
    for name, (_, cut) in _ELEMENTARY.items():
        def fn(self, e, name=name, cut=cut):
            args = ", ".join(self._print(a) for a in e.args)
            return f"{name}({args}, _an)" if cut else f"{name}({args})"

        setattr(_ArbPrinter, f"_print_{name}", fn)
    records = {n: n for n in _record_forms()}
    return _ArbPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                        "user_functions": records})


def _half():
    import sympy as sp

    return sp.Rational(1, 2)


def _lambdify(args, exprs, namespace=None):
    import sympy as sp

    return sp.lambdify(list(args), exprs, modules=[namespace or acb_functions()], printer=_printer(), cse=True,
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
    """Why the family's span expressions cannot be enclosed here ('' when they can): python-flint
    missing, or the functions without a ball version named ("not certifiable: gamma")."""
    try:
        import flint  # noqa: F401
    except ImportError:
        return "rigorous enclosures of the chord integrals need python-flint (pip install 'symspiral[certify]')"
    from ..symbolic import derive

    d = derive(family)
    bad = not_certifiable(list(d.residuals) + list(d.jacobian), _moment_classes())
    return obstacle_text(bad) if bad else ""


def _top_integrals(e) -> list:
    """The Integral nodes of e that are not inside another Integral."""
    import sympy as sp

    out: list = []

    def walk(x):
        if isinstance(x, sp.Integral):
            if x not in out:
                out.append(x)
            return
        for a in x.args:
            walk(a)

    walk(e)
    return out


def _integrals_ok(exprs) -> str:
    """'' when the integrals in ``exprs`` can be enclosed here, else why not: every outer one over
    [0, 1], and inside a chord's integrand only integrals of the heading kind (one variable, limits
    free of it, no integral further inside)."""
    import sympy as sp

    for e in exprs:
        for node in _top_integrals(e):
            (var, lo, hi), *more = node.limits
            if more or (lo, hi) != (0, 1):
                return f"not certifiable: an integral over {node.limits} in the derived expressions"
            for inner in _top_integrals(node.function):
                (v, lo, hi), *more = inner.limits
                if more or lo.has(v) or hi.has(v) or inner.function.has(sp.Integral):
                    return "not certifiable: integrals nested more than two deep in the chord's integrand"
    return ""


def _integrand(t, an, args, G) -> Callable:
    """``f(t, analytic, *args)`` on complex balls for the integrand G, whose own integrals (a heading
    without closed form, ``∫_lo^hi κ dτ``) are enclosed by ``acb.integral`` on each call, over
    u ∈ [0, 1] with τ = lo + (hi − lo) u: fixed endpoints, the ball argument inside the integrand
    (so the value encloses the integral for every t in the ball, and is analytic in t where the
    integrand is)."""
    import sympy as sp

    inner = _top_integrals(G)
    if not inner:
        return _lambdify((t, an) + args, G)
    u = sp.Dummy("u")
    syms = sp.symbols(f"_h0:{len(inner)}")
    bodies = []
    for node in inner:
        (v, lo, hi), = node.limits
        bodies.append(_lambdify((u, an, t) + args, (hi - lo) * node.function.subs(v, lo + (hi - lo) * u)))
    outer = _lambdify((t, an) + args + syms, G.xreplace(dict(zip(inner, syms))))

    def f(x, analytic, *z):
        import flint

        # no finer than the widths the arguments already have (the outer integrator's bound on a
        # wide ball, the certificate's box): past that, subdividing cannot narrow the result
        xw = float(flint.acb(x).rad())
        width = max([xw] + [float(flint.acb(v).rad()) for v in z])
        if xw > 2.0 ** -20:  # a bound on a wide ball (the integrator's error estimate): the mean
            # value ∫_0^1 g du lies in the convex hull of g's range, so g over the ball u ∈ [0, 1]
            # encloses it (one evaluation, analytic-checked when the outer integrator asks)
            unit = flint.acb(flint.arb(0.5, 0.5))
            h = [g(unit, analytic, x, *z) for g in bodies]
        else:
            tol = max(2.0 ** -flint.ctx.prec, width * 2.0 ** -8)
            h = [flint.acb.integral(lambda y, a, g=g: g(y, a, x, *z), 0, 1, rel_tol=tol, abs_tol=tol)
                 for g in bodies]
        return outer(x, analytic, *z, *h)

    return f


@functools.lru_cache(maxsize=None)
def span_evaluator(family, closed: bool = False) -> Optional[tuple]:
    """``(func, obstacle)`` over Arb balls for a family whose chord is an integral, else None.

    ``func(a, b, L, θa, θb, dx, dy)`` (arb balls) returns the 3 residuals and the 3 × 5 Jacobian
    (row-major) as arb balls, or the int 0 for structural zeros: the layout of
    :func:`symspiral.verify.assembly.arb_span_evaluator`.  ``closed=True``: also for a closed-form
    chord (its expressions evaluated on complex balls, the real parts returned), for expressions
    the real-ball engine cannot hold (the imaginary unit of a complex-logarithm branch).
    ``func`` is None when there is no enclosure, and ``obstacle`` says why.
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
    if not has_int and not calls and not closed:
        return None
    why = chord_obstacle(family) or _integrals_ok(exprs)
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
            for node in _top_integrals(e):
                if node in A.atoms:
                    continue
                (var, lo, hi), = node.limits
                A.atoms[node] = (A.integrand(node.function.subs(var, t)), "re")
    for f in calls:
        try:
            G, part = _moment_integrand(f, t)
        except ValueError as exc:
            return None, f"not certifiable: {exc}"
        A.atoms[f] = (A.integrand(G), part)
    used = [node for node in A.atoms if any(e.has(node) for e in exprs)]
    syms = sp.symbols(f"_q0:{len(used)}", real=True)
    sub = dict(zip(used, syms))
    res_s = [e.xreplace(sub) for e in res]
    jac_s = [e.xreplace(sub) for e in jac]
    in_res = {A.atoms[node][0] for node in used if any(e.has(node) for e in res)}
    args = tuple(d.args)
    an = sp.Symbol("_an")
    outer = _lambdify(args + syms, res_s + jac_s)
    integrands = [_integrand(t, an, args, G) for G in A.G]  # f(t, analytic, *args)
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
            # the integrand gets the integrator's analytic flag: branch-cut functions check it
            values.append(A.integral(lambda x, an, g=g: g(x, an, *z), 0, 1, rel_tol=tol, abs_tol=tol))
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

        from .balls import arf_to_mpf, mpf_to_arb

        old, flint.ctx.prec = flint.ctx.prec, mp.prec
        try:
            out = func(*(mpf_to_arb(v) for v in args))
            vals = []
            for i, o in enumerate(out):  # the residuals' radii are the quadrature error (the Jacobian's
                # integrals stop at 2^-JAC_BITS: enough for Newton's steps)
                if type(o) is int:
                    vals.append(mp.mpf(o))
                    continue
                if not o.is_finite():  # no bound here (a branch cut reached): the caller's fallback
                    raise ArithmeticError(f"no finite Arb enclosure of span output {i}")
                vals.append(arf_to_mpf(o.mid(), math.nan))
                if i < 3:
                    tracker.error = max(tracker.error, float(o.rad()))
            return vals
        finally:
            flint.ctx.prec = old

    return evaluate


def with_fallback(primary: Callable, make_fallback: Callable[[], Callable]) -> Callable:
    """``primary(*args)``, or where it raises an arithmetic, type or value error (an enclosure
    that is not finite, an expression the ball code cannot evaluate), the function
    ``make_fallback()`` returns (made once, when first needed): the high-precision Newton
    iteration goes on in mpmath instead of stopping with a traceback."""
    made: list = []

    def evaluate(*args):
        try:
            return primary(*args)
        except (ArithmeticError, TypeError, ValueError):
            if not made:
                made.append(make_fallback())
            return made[0](*args)

    return evaluate


# ---------------------------------------------------------------- without python-flint
def mp_quad(f: Callable, lo, hi) -> tuple:
    """``(value, error estimate)`` of ``∫_lo^hi f`` in mpmath, aiming at the working precision.

    Tanh–sinh at mpmath's default degree for ``mp.prec``; while its error estimate (the change
    between the last two levels: an estimate, not a bound) is above ``2^(24 − prec)·max(1, |value|)``
    (7 digits inside mpmath's guard digits), two more levels, then Gauss–Legendre, then the
    interval split in 4 and 16.  The best estimate is returned when none reaches the goal;
    :func:`symspiral.verify` then reports the chord integrals as unresolved instead of a stalled
    Newton iteration.
    """
    from mpmath import mp

    goal = mp.ldexp(1, 24 - mp.prec)
    best = None
    for pieces in (1, 4, 16):
        pts = mp.linspace(lo, hi, pieces + 1)
        for kw in ({}, {"maxdegree": _default_degree() + 2}, {"method": "gauss-legendre"}):
            value, err = mp.quad(f, pts, error=True, **kw)
            if best is None or err < best[1]:
                best = (value, err)
            if err <= goal * max(1, abs(value)):
                return value, err
    return best


def _default_degree() -> int:
    """mpmath's tanh–sinh degree for the working precision (its ``guess_degree``)."""
    from mpmath import mp
    from mpmath.calculus.quadrature import TanhSinh

    return int(TanhSinh(mp).guess_degree(mp.prec))
