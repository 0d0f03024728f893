r"""The one high-precision assembly: the spline's System evaluated in mpmath numbers, mpmath
intervals or Arb balls.

:meth:`System.evaluate_in <symspiral.core.system.System.evaluate_in>` is the double-precision
System's own assembly (which unknowns each span and constraint touches, reciprocal knots, moved
inner points, the division of the chord rows by the chord) written once for any number type; this
module gives it the number contexts: the span residual and Jacobian of each family and the rows
of each constraint kind, generated from the same sympy derivation (:func:`symspiral.symbolic.derive`)
— the family's mpmath kernel bundle, the expressions over interval functions, or over Arb balls
(chord integrals through :mod:`symspiral.verify.certify_quad`).  Imports run one way:
interval ← certify_quad ← assembly ← verdict, polish (interval's ball namespace takes
certify_quad's printer helpers at call time).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence

import numpy as np

__all__ = ["arb_constraint", "arb_span_evaluator", "system_of", "unknown_vector"]


# ---------------------------------------------------------------- interval special functions
# (declared with their records in symspiral.special; re-exported here by name)
from ..special.log1p import iv_dlog1p_x, iv_log1p_x  # noqa: E402,F401
from ..special.logdiv import iv_dlogdiv_a, iv_dlogdiv_b, iv_logdiv  # noqa: E402,F401


def _iv_sign(x):
    from mpmath import iv

    x = iv.mpf(x)
    if x.a > 0:
        return 1
    if x.b < 0:
        return -1
    return iv.mpf([-1, 1])


#: elementary sympy functions with a rigorous interval version, by the name the mpmath printer uses
_IV_ELEMENTARY: dict[str, Callable[[], Any]] = {
    "sin": lambda: __import__("mpmath").iv.sin,
    "cos": lambda: __import__("mpmath").iv.cos,
    "tan": lambda: __import__("mpmath").iv.tan,
    "exp": lambda: __import__("mpmath").iv.exp,
    "log": lambda: __import__("mpmath").iv.ln,
    "sqrt": lambda: __import__("mpmath").iv.sqrt,
    "sign": lambda: _iv_sign,
}


def _iv_functions() -> dict:
    """Every function with a rigorous ``iv`` enclosure: the elementary ones and each special-function
    record's ``iv`` form."""
    from ..special import registry

    out = {name: make() for name, make in _IV_ELEMENTARY.items()}
    out.update({r.name: r.iv for r in registry.records() if r.iv is not None})
    return out


def _iv_sympy() -> dict:
    import sympy as sp  # this module imports sympy only when an expression is handled

    return {sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.exp: "exp", sp.log: "log", sp.sign: "sign"}


def _iv_namespace() -> dict:
    from mpmath import iv, mp

    ns = _iv_functions()
    ns["mpf"] = lambda v: iv.mpf(mp.mpf(v)) if isinstance(v, tuple) else iv.mpf(v)
    ns["pi"] = iv.pi
    ns["abs"] = abs
    return ns


def _interval_obstacle(exprs: Sequence, extra: Sequence[str] = ()) -> str:
    """Why the expressions cannot be enclosed in interval arithmetic here ('' when they can);
    ``extra``: names of further functions the interval engine encloses."""
    import sympy as sp

    allowed = set(_iv_sympy()) | {sp.Abs}
    known = set(_iv_functions())
    bad: set = set()
    for e in exprs:
        if e.has(sp.Integral):
            return ("its chord is a quadrature, and mpmath.quad's error estimate is not a rigorous bound: "
                    + _ARB_HINT)
        for f in e.atoms(sp.Function):
            if f.func not in allowed and f.func.__name__ not in known and f.func.__name__ not in extra:
                bad.add(str(f.func))
        if e.has(sp.Derivative):
            bad.add("Derivative")
        if e.has(sp.Piecewise):  # an undecided condition on intervals would pick a branch silently
            return "not certifiable in mpmath intervals: a Piecewise; " + _ARB_HINT
    if bad:
        hint = "; " + _ARB_HINT if any(b.startswith("clothoid_") for b in bad) else ""
        return "not certifiable: " + ", ".join(sorted(bad)) + " (no rigorous interval enclosure)" + hint
    return ""


#: what certifying a chord integral needs (:mod:`symspiral.certify_quad`)
_ARB_HINT = ("Arb's enclosures of the chord integrals need python-flint (pip install 'symspiral[certify]') "
             "and the 'arb' engine with method='banded'")


def _printer(quad_name: str | None = None):
    from sympy.printing.pycode import MpmathPrinter

    class _Printer(MpmathPrinter):
        def _print_Integral(self, e):  # mpmath.quad with its error estimate, recorded by ``quad_name``
            if quad_name is None:
                raise ValueError("integral in an interval expression")
            (var, lo, hi), = e.limits
            return "{}(lambda {}: {}, {}, {})".format(
                quad_name, self._print(var), self._print(e.function), self._print(lo), self._print(hi)
            )

    names = {f.__name__: f.__name__ for f in _special_functions()}
    return _Printer({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                     "user_functions": names})


def _special_functions() -> tuple:
    """The sympy classes of every registered special function."""
    from ..symbolic.functions import special_functions

    return special_functions()


class _QuadTracker:
    """``mpmath.quad`` to the working precision where its error estimate allows
    (:func:`symspiral.verify.certify_quad.mp_quad`); keeps the largest error estimate since the last reset."""

    def __init__(self):
        self.error = 0.0

    def __call__(self, f, lo, hi):
        from .certify_quad import mp_quad

        value, err = mp_quad(f, lo, hi)
        self.error = max(self.error, float(err))
        return value


_QUAD = _QuadTracker()


# ---------------------------------------------------------------- generated evaluators
@dataclass(frozen=True)
class _SpanEvaluator:
    """``func(a, b, L, θa, θb, dx, dy) -> [r0, r1, r2, J00 … J24]`` (row-major 3 x 5) in one context."""

    func: Optional[Callable]
    obstacle: str = ""
    quadrature: bool = False


@functools.lru_cache(maxsize=None)
def _span_evaluator(family: str, context: str) -> _SpanEvaluator:
    """The span residual and Jacobian of ``family`` for ``context`` "mp" or "iv" (generated once).

    "mp": the family's mpmath kernel bundle (:func:`symspiral.codegen.family_kernels`) when its chord
    is in closed form, else the derived expressions lambdified with ``mpmath.quad`` (error estimate
    tracked) for the chord integrals.  "iv": the same expressions over interval functions, or an
    obstacle saying why there is no rigorous enclosure.
    """
    import sympy as sp

    from ..symbolic import derive

    d = derive(family)
    exprs = list(d.residuals) + list(d.jacobian)
    has_integral = any(e.has(sp.Integral) for e in exprs)
    if context == "mp":
        from .nested_quad import nested_span_evaluator

        nested = nested_span_evaluator(family, _QUAD, _deadline_check) if has_integral else None
        if nested is not None:  # a heading without closed form: cumulative spectral quadrature
            return _SpanEvaluator(nested, quadrature=True)
        if not has_integral:
            from ..codegen.kernels import family_kernels

            span = family_kernels(family, "mpmath").span

            def func(*args):
                out = span(*args)
                return list(out["residual"].ravel()) + list(out["jacobian"].ravel())

            return _SpanEvaluator(func)
        from ..special import registry
        from .certify_quad import mp_span_evaluator, with_fallback

        def quad_func():  # the derived expressions with mpmath.quad (error estimate tracked)
            mp_funcs = {r.name: r.mpmath for r in registry.records()}
            mp_funcs["_quad"] = _QUAD
            return sp.lambdify(list(d.args), exprs, modules=[mp_funcs, "mpmath"], printer=_printer("_quad"),
                               docstring_limit=0)

        arb = mp_span_evaluator(family, _QUAD)  # Arb's acb.integral (python-flint), when installed
        if arb is not None:  # where Arb gives no finite enclosure, mpmath.quad
            return _SpanEvaluator(with_fallback(arb, quad_func), quadrature=True)
        return _SpanEvaluator(quad_func(), quadrature=True)
    obstacle = _interval_obstacle(exprs)
    if obstacle:
        return _SpanEvaluator(None, obstacle, has_integral)
    f = sp.lambdify(list(d.args), exprs, modules=[_iv_namespace()], printer=_printer(), cse=True, docstring_limit=0)
    return _SpanEvaluator(f)


@functools.lru_cache(maxsize=256)
def _iv_constraint(kind) -> Callable:
    """Interval evaluator of a constraint kind: ``(*unknowns, *params) -> [value, *grad]``."""
    import sympy as sp

    grad = [sp.diff(kind.expr, v) for v in kind.unknowns]
    obstacle = _interval_obstacle([kind.expr] + grad)
    if obstacle:
        raise _NoEnclosure(f"{kind.name}: {obstacle}")
    return sp.lambdify(list(kind.unknowns + kind.params), [kind.expr] + grad, modules=[_iv_namespace()],
                       printer=_printer(), docstring_limit=0)


class _NoEnclosure(Exception):
    pass


# ---------------------------------------------------------------- the system in mpmath / intervals
class _HighPrecisionSystem:
    """The rows of :class:`~symspiral.core.system.System` for one spline in "mp", "iv" or "arb":
    :meth:`System.evaluate_in <symspiral.core.system.System.evaluate_in>`, the System's own
    assembly, in that number context (its span and constraint evaluators below)."""

    def __init__(self, system):
        self.system = system
        self.n = system.layout.n
        self.shape = system.shape
        self.families = tuple(system.families)
        self.points = [(float(x), float(y)) for x, y in np.asarray(system.points, float)]

    def evaluate(self, u: Sequence, context: str = "mp", jacobian: bool = True):
        """``f`` (list, length m) and the Jacobian as ``{(row, col): value}`` in ``context``."""
        return self.system.evaluate_in(u, _context(context), jacobian)


class _MpContext:
    """mpmath numbers: the family's mpmath kernels (or the lambdified expressions with quadrature)."""

    def __init__(self):
        from mpmath import mp

        self.number, self.sqrt = mp.mpf, mp.sqrt

    @staticmethod
    def span(family):
        ev = _span_evaluator(family, "mp")
        if ev.func is None:  # pragma: no cover - mp evaluators always exist
            raise _NoEnclosure(f"family {family!r}: {ev.obstacle}")
        return ev.func

    @staticmethod
    def constraint(kind):
        kern = kind.kernel_for("mpmath")

        def func(*args):
            out = kern(*args)
            return [np.asarray(out["value"]).ravel()[0], *np.asarray(out["grad"]).ravel()]

        return func


@functools.lru_cache(maxsize=None)
def _residual_evaluator(family: str) -> Optional[Callable]:
    """The span's three residuals alone in mpmath (no Jacobian: a fifth of the work), lambdified
    from the derived expressions with common subexpressions shared; None for chords that are
    integrals (the full evaluator then serves)."""
    import sympy as sp

    from ..special import registry
    from ..symbolic import derive

    d = derive(family)
    res = list(d.residuals)
    if any(e.has(sp.Integral) for e in res):
        return None
    mp_funcs = {r.name: r.mpmath for r in registry.records()}
    return sp.lambdify(list(d.args), res, modules=[mp_funcs, "mpmath"], printer=_printer(), cse=True,
                       docstring_limit=0)


class _MpResidualContext(_MpContext):
    """mpmath numbers, residual rows only (``evaluate_in(..., jacobian=False)``)."""

    @staticmethod
    def span(family):
        return _residual_evaluator(family) or _MpContext.span(family)


class _IvContext:
    """mpmath intervals: the derived expressions over interval functions."""

    def __init__(self):
        from mpmath import iv

        self.number, self.sqrt = iv.mpf, iv.sqrt

    @staticmethod
    def span(family):
        ev = _span_evaluator(family, "iv")
        if ev.func is None:
            raise _NoEnclosure(f"family {family!r}: {ev.obstacle}")
        return ev.func

    @staticmethod
    def constraint(kind):
        return _iv_constraint(kind)


class _ArbContext:
    """Arb balls (python-flint): the same derived expressions."""

    def __init__(self):
        from .interval import mpf_to_arb

        self.number = mpf_to_arb

    @staticmethod
    def sqrt(x):
        return x.sqrt()

    @staticmethod
    def span(family):
        func, obstacle = arb_span_evaluator(family)
        if func is None:
            raise _NoEnclosure(f"family {family!r}: {obstacle}")
        return func

    @staticmethod
    def constraint(kind):
        fn = arb_constraint(kind)
        if fn is None:
            raise _NoEnclosure(f"{kind.name}: no rigorous ball enclosure")
        return fn


def _deadline_check() -> None:
    from .deadline import check

    check()


class _Timed:
    """A number context whose span evaluators check the active time limit (:mod:`symspiral.verify.deadline`)
    before each span."""

    def __init__(self, ctx):
        self._ctx = ctx
        self.number, self.sqrt = ctx.number, ctx.sqrt

    def span(self, family):
        from ..families import get_family
        from .deadline import check

        fam = get_family(family)
        if fam.span_values is not None:  # a member: its declaration's evaluator (made once), its values appended
            base = self._ctx.span(fam.base.key)
            extra = tuple(self.number(v) for v in fam.span_values)

            def func(*args):
                return base(*args, *extra)
        else:
            func = self._ctx.span(family)

        def timed(*args):
            check()
            return func(*args)

        return timed

    def constraint(self, kind):
        return self._ctx.constraint(kind)


def _context(name: str):
    return _Timed({"mp": _MpContext, "mp-residual": _MpResidualContext, "iv": _IvContext, "arb": _ArbContext}[name]())



# ---------------------------------------------------------------- Arb balls
@functools.lru_cache(maxsize=None)
def arb_span_evaluator(family: str):
    """``(func, obstacle)``: the family's residuals and Jacobian over Arb balls (None and why not).

    Chords that are integrals (and clothoid moments) are enclosed by :mod:`symspiral.verify.certify_quad`
    (``acb.integral``); a closed-form chord in real balls when every function in it has a real-ball
    form and no imaginary unit appears, else on complex balls (:mod:`symspiral.verify.certify_quad`,
    its real parts).  A function with no ball version at all is named in ``obstacle``
    ("not certifiable: gamma (no interval version)").
    """
    import sympy as sp

    from ..symbolic import derive
    from .certify_quad import _lambdify, not_certifiable, obstacle_text
    from .certify_quad import span_evaluator as chord_integral_evaluator
    from .interval import arb_namespace

    quad = chord_integral_evaluator(family)  # chords that are integrals: acb.integral enclosures
    if quad is not None:
        return quad
    d = derive(family)
    exprs = list(d.residuals) + list(d.jacobian)
    bad = not_certifiable(exprs)
    if bad:
        return None, obstacle_text(bad)
    if any(e.has(sp.I) for e in exprs) or not _real_ball_functions(exprs):
        return chord_integral_evaluator(family, closed=True)
    return _lambdify(d.args, exprs, arb_namespace()), ""


def _real_ball_functions(exprs) -> bool:
    """Every function called in ``exprs`` has a real-ball form (:func:`symspiral.verify.interval.arb_namespace`)."""
    import sympy as sp

    from .certify_quad import _ELEMENTARY
    from .interval import _arb_functions

    real_ok = set(_ELEMENTARY) | set(_arb_functions()) | {"Piecewise"}
    return all(type(f).__name__ in real_ok for e in exprs for f in e.atoms(sp.Function))


@functools.lru_cache(maxsize=256)
def arb_constraint(kind) -> Optional[Callable]:
    """Ball evaluator ``(*unknowns, *params) -> [value, *grad]`` of a constraint kind (None: no enclosure)."""
    import sympy as sp

    from .certify_quad import _lambdify, not_certifiable
    from .interval import arb_namespace

    grad = [sp.diff(kind.expr, v) for v in kind.unknowns]
    exprs = [kind.expr] + grad
    if not_certifiable(exprs) or any(e.has(sp.I) or e.has(sp.Integral) for e in exprs) \
            or not _real_ball_functions(exprs):
        return None
    return _lambdify(list(kind.unknowns + kind.params), exprs, arb_namespace())


# ---------------------------------------------------------------- the spline's system
def unknown_vector(spline) -> np.ndarray:
    """u of eq. (11): the knot unknowns (radii; curvatures where the layout says so), Δs, θ."""
    knots = getattr(spline, "knot_values", spline.rho)
    free = list(getattr(spline, "free_points", ()))
    xy = np.asarray(spline.points, float)[free].ravel()  # inner knots of multi-segment spans: x, y
    return np.concatenate([np.asarray(knots, float), np.asarray(spline.ds, float),
                           np.asarray(spline.theta, float), xy])


def system_of(spline, backend: str = "numpy"):
    """The double-precision System of ``spline``, rebuilt from its recorded constraint rows
    (:meth:`Problem.from_spline <symspiral.core.problem.Problem.from_spline>`)."""

    from ..errors import InputError

    lay = spline.layout
    if len(spline.families) != lay.n or len(spline.ds) != lay.n or len(spline.theta) != lay.T + 1 \
            or len(spline.rho) != lay.K + 1 or len(spline.points) != lay.n + 1:
        raise InputError(
            f"the spline's arrays do not fit its multiplicities: {len(spline.points)} points, "
            f"{len(spline.rho)} radii, {len(spline.ds)} arclengths, {len(spline.theta)} angles, "
            f"{len(spline.families)} families for multiplicities {list(spline.multiplicity)}"
        )
    from ..core.problem import Problem

    system = Problem.from_spline(spline).system(backend)
    if system.n_equations > system.n_unknowns:
        raise InputError(f"the recorded constraints give {system.n_equations} equations for "
                         f"{system.n_unknowns} unknowns")
    return system
