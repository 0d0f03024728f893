r"""High-precision verification of a solved spline, and a certificate of its solution.

A spline's unknowns ``u = (ρ_0 … ρ_K, Δs_0 … Δs_{n−1}, θ_0 … θ_n)`` (Kuroda, Kuragano, Kubo 1998,
eq. (11)) solve ``f(u) = 0``: per span the interpolation residuals (eq. (9), divided by the chord
length) and the tangent-continuity residual (eq. (10)), then one row per constraint — the system
that :class:`symspiral.core.system.System` assembles in double precision.  :func:`verify` rebuilds that
system from the spline (its points, multiplicities, families and the constraint rows recorded in its
JSON) and evaluates the *same* sympy-derived residuals and Jacobians in mpmath:

1. **Newton in mpmath** (eq. (13)) from the double-precision solution at ``dps`` digits (plus guard
   digits): ``δ = −J⁻¹ f`` (dense LU) for a square system; for fewer equations than unknowns the
   minimum-norm step ``δ = −D (JD)ᵀ ((JD)(JD)ᵀ)⁻¹ f`` with the solver's column scaling D.  The
   residual ``‖f‖∞`` before every step is reported: near a regular solution the number of correct
   digits roughly doubles per step (quadratic convergence).
2. **Agreement**: per unknown, the number of decimal digits to which the double-precision value
   agrees with the high-precision one, ``−log10(|u_j − û_j| / w_j)`` with ``w_j = |û_j|`` for radii
   and arclengths and ``w_j = max(1, |û_j|)`` for angles (radians).
3. **Certificate** (square systems, ``certify=True``): the Krawczyk operator

   .. math:: K(X) = c − Y f(c) + (I − Y J(X))(X − c),

   with ``c = û``, ``Y ≈ J(c)^{-1}`` and ``J(X)`` the derived Jacobian evaluated in interval
   arithmetic (mpmath's ``iv`` context) over a box ``X`` around ``c``.  If ``K(X) ⊂ int X`` then
   ``f`` has exactly one zero in ``X`` and it lies in ``K(X)`` (Krawczyk 1969; Moore 1977).  The
   report's ``box_radius`` is the radius of ``K(X)`` relative to ``w``; ``certified`` is True only
   when that inclusion holds *and* the stored double-precision values are then provably within
   ``10^-min_digits`` (relative to ``w``) of that exact zero.  Minimum-norm solutions lie on a
   manifold of solutions, not at an isolated zero, and are never certified.

By default (``method="banded"``) the Newton steps use a banded LU on a band ordering of the
Jacobian and the minimum-norm step goes through the banded augmented system
(:mod:`symspiral.numeric.band_mp`), and the certificate is the norm-wise Krawczyk test of
:func:`symspiral.interval.krawczyk_banded` (the preconditioner's norm bounded through a banded
Cholesky factor), in Arb balls when python-flint is installed: cost linear in the number of spans.
``method="dense"`` is the dense LU and the entrywise Krawczyk operator above (cubic; the reference).

Interval enclosures of the stable special functions: ``log1p_x(x) = log(1+x)/x`` is decreasing and
``dlog1p_x`` increasing on (−1, ∞) (``log1p_x(x) = ∫_0^1 dt/(1+xt)``), so an interval maps to the
values at its endpoints; near 0 these are the Taylor series with a rigorous bound of the tail,
elsewhere the formula in interval arithmetic.  Chords that are integrals — an unevaluated
``Integral`` in the derivation (log-aesthetic and quadrature families) or the clothoid moments — are
enclosed with Arb's ``acb.integral`` when python-flint is installed (:mod:`symspiral.certify_quad`),
in the Newton iteration too (``quadrature_error``: the largest residual ball radius); without it they
are evaluated with ``mpmath.quad`` and its error estimate, which is no enclosure, and such splines
are reported as not certified, as are families using functions without a rigorous interval version.

Examples
--------
>>> import numpy as np, symspiral as ss
>>> a = np.linspace(0.0, 2.0, 5)
>>> sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None])
>>> rep = ss.verify(sp, dps=30, certify=True)
>>> rep.verified, rep.certified, rep.digits >= 12
(True, True, True)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np

from .errors import InputError, VerificationError

__all__ = ["VerifyReport", "verify"]

#: guard digits carried above ``dps`` by the mpmath Newton iteration and the interval evaluation
GUARD_DIGITS = 10


# ---------------------------------------------------------------- the report
@dataclass(frozen=True)
class VerifyReport:
    """Outcome of :func:`verify` (plain attributes; :meth:`to_dict` is the CLI's JSON).

    Attributes
    ----------
    dps : int
        Decimal digits of the high-precision solution (mpmath runs with ``GUARD_DIGITS`` more).
    iterations : int
        mpmath Newton steps taken.
    residual_history : tuple of float
        ``‖f‖∞`` of the scaled system before each step (the first entry at the double solution) and
        at the final iterate.
    residual : float
        ``‖f‖∞`` at the high-precision solution.
    converged : bool
        Whether the mpmath Newton iteration reached ``10^-dps`` (or its round-off floor).
    digits : float or None
        Minimum over unknowns of ``digits_per_unknown`` (None when Newton did not converge).
    digits_per_unknown : dict
        Unknown name (``rho_0``, ``ds_2``, ``theta_5``) -> decimal digits of agreement, capped at dps.
    certified : bool
        A Krawczyk inclusion proved a unique exact zero near the high-precision solution and the
        stored values agree with it to at least ``min_digits`` digits.
    box_radius : float or None
        Relative radius (in units of ``w_j``, rounded up) of the box ``K(X)`` around ``solution``
        that provably contains the exact zero; None when no inclusion was proved.
    uniqueness_radius : float or None
        Relative radius of the box ``X`` in which that zero is the only one.
    certified_digits : float or None
        Rigorous lower bound of the stored values' digits of agreement with the exact zero.
    verified : bool
        ``converged``, ``digits ≥ min_digits``, and ``certified`` when a certificate was requested.
    message : str
        What was established, or what failed and why.
    square : bool
        Equations == unknowns (else the minimum-norm step was used).
    n_equations, n_unknowns : int
    min_digits : float
    quadrature_error : float
        Largest error of the chord integrals in the Newton iteration: Arb's ball radius (a bound) with
        python-flint, else ``mpmath.quad``'s error estimate (0 for elementary closed-form families).
    failures : tuple of str
        The reasons ``verified`` is False (empty when it is True).
    unknowns : tuple of str
        Names of the unknowns, in the order of ``solution``.
    solution : tuple of mpmath.mpf
        The high-precision solution û.
    """

    dps: int
    iterations: int
    residual_history: tuple
    residual: float
    converged: bool
    digits: Optional[float]
    digits_per_unknown: dict
    certified: bool
    box_radius: Optional[float]
    uniqueness_radius: Optional[float]
    certified_digits: Optional[float]
    verified: bool
    message: str
    square: bool
    n_equations: int
    n_unknowns: int
    min_digits: float
    quadrature_error: float = 0.0
    failures: tuple = ()
    unknowns: tuple = ()
    solution: tuple = field(default=(), repr=False)
    stage: str = "done"

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): floats, strings, the solution as decimal strings of ``dps`` digits."""
        from mpmath import mp

        return {
            "dps": self.dps,
            "verified": self.verified,
            "converged": self.converged,
            "iterations": self.iterations,
            "residual_history": list(self.residual_history),
            "residual": self.residual,
            "digits": self.digits,
            "digits_per_unknown": dict(self.digits_per_unknown),
            "certified": self.certified,
            "box_radius": self.box_radius,
            "uniqueness_radius": self.uniqueness_radius,
            "certified_digits": self.certified_digits,
            "min_digits": self.min_digits,
            "square": self.square,
            "n_equations": self.n_equations,
            "n_unknowns": self.n_unknowns,
            "quadrature_error": self.quadrature_error,
            "message": self.message,
            "failures": list(self.failures),
            "stage": self.stage,
            "solution": {k: mp.nstr(v, self.dps, strip_zeros=False) for k, v in zip(self.unknowns, self.solution)},
        }


# ---------------------------------------------------------------- interval special functions
# (declared with their records in symspiral.special; re-exported here by name)
from .special.log1p import iv_dlog1p_x, iv_log1p_x  # noqa: E402,F401
from .special.logdiv import iv_dlogdiv_a, iv_dlogdiv_b, iv_logdiv  # noqa: E402,F401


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
    from .special import registry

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
    from .symbolic.functions import special_functions

    return special_functions()


class _QuadTracker:
    """``mpmath.quad`` to the working precision where its error estimate allows
    (:func:`symspiral.certify_quad.mp_quad`); keeps the largest error estimate since the last reset."""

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

    from .symbolic import derive

    d = derive(family)
    exprs = list(d.residuals) + list(d.jacobian)
    has_integral = any(e.has(sp.Integral) for e in exprs)
    if context == "mp":
        if not has_integral:
            from .codegen.kernels import family_kernels

            span = family_kernels(family, "mpmath").span

            def func(*args):
                out = span(*args)
                return list(out["residual"].ravel()) + list(out["jacobian"].ravel())

            return _SpanEvaluator(func)
        from .certify_quad import mp_span_evaluator, with_fallback
        from .special import registry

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
    """The rows of :class:`~symspiral.core.system.System` for one spline, evaluated in "mp" or "iv".

    The structure (which unknowns each span and constraint touches, the row order, the labels)
    is taken from the double-precision ``System`` itself; the interpolation rows are divided by the
    chord length computed in mpmath (a fixed positive factor per row, so the zeros are the same).
    """

    def __init__(self, system):
        from mpmath import mp

        self.system = system
        self.n = system.layout.n
        self.shape = system.shape
        self.families = tuple(system.families)
        self.dx = [mp.mpf(float(v)) for v in system.dp[:, 0]]
        self.dy = [mp.mpf(float(v)) for v in system.dp[:, 1]]
        self.inv_chord = [1 / mp.sqrt(x * x + y * y) for x, y in zip(self.dx, self.dy)]
        self.span_cols = [tuple(int(c) for c in row) for row in system.span_cols]
        self.rows = list(system.rows)
        # spans whose start / end value is the reciprocal of the knot unknown (a radius-declared span
        # next to a curvature knot), as System does: argument 1/u, Jacobian column times −(1/u)²
        n = self.n
        self.inv = list(zip(system.inv_a.tolist(), system.inv_b.tolist()))
        # free points (inner knots of multi-segment spans), as System: the point's unknowns x, y move
        # the end of span p − 1 and the start of span p; the chord's x/y rows gain ∓1/chord there
        self.free = {}  # span -> [(x column, y column, x stored, y stored, sign)]
        for _, pnt, g, xc, yc in system._free:
            px, py = (float(v) for v in system.points[pnt])
            for span, sgn in ((g - 1, 1), (g, -1)):
                if 0 <= span < n:
                    self.free.setdefault(span, []).append((xc, yc, px, py, sgn))

    def evaluate(self, u: Sequence, context: str = "mp", jacobian: bool = True):
        """``f`` (list, length m) and the Jacobian as ``{(row, col): value}`` in ``context``."""
        from mpmath import iv, mp

        if context == "arb":  # Arb balls (python-flint): the same derived expressions
            from .interval import arb_span_evaluator, mpf_to_arb

            conv = mpf_to_arb
        else:
            conv = mp.mpf if context == "mp" else iv.mpf  # exact: every datum is a double
        f: list = [None] * self.shape[0]
        J: dict = {}
        for i, cols in enumerate(self.span_cols):
            ev = _span_evaluator(self.families[i], context) if context != "arb" else \
                _SpanEvaluator(*arb_span_evaluator(self.families[i]))
            if ev.func is None:
                raise _NoEnclosure(f"family {self.families[i]!r} (span {i}): {ev.obstacle}")
            args = [u[c] for c in cols]
            chain = [1] * 5
            for k in (0, 1):
                if self.inv[i][k]:
                    args[k] = 1 / args[k]
                    chain[k] = -args[k] ** 2
            dx, dy = conv(self.dx[i]), conv(self.dy[i])
            for xc, yc, px, py, sgn in self.free.get(i, ()):
                dx = dx + sgn * (u[xc] - conv(px))
                dy = dy + sgn * (u[yc] - conv(py))
            vals = ev.func(*args, dx, dy)
            scale = [conv(self.inv_chord[i])] * 2 + [1]
            for r in range(3):
                f[3 * i + r] = vals[r] * scale[r]
                if jacobian:
                    for k, c in enumerate(cols):
                        g = vals[3 + 5 * r + k]
                        if not (type(g) is int and g == 0):  # structural zeros of the generated code
                            J[3 * i + r, c] = J.get((3 * i + r, c), 0) + g * chain[k] * scale[r]
            if jacobian:  # the chord rows are (curve − chord)/|chord|: −sign/|chord| on the point's x, y
                for xc, yc, px, py, sgn in self.free.get(i, ()):
                    J[3 * i, xc] = J.get((3 * i, xc), 0) - sgn * scale[0]
                    J[3 * i + 1, yc] = J.get((3 * i + 1, yc), 0) - sgn * scale[1]
        for j, row in enumerate(self.rows):
            r = 3 * self.n + j
            args = [u[c] for c in row.cols] + [conv(p) for p in row.params]
            if context == "mp":
                out = row.kind.kernel_for("mpmath")(*args)
                value = np.asarray(out["value"]).ravel()[0]
                grad = list(np.asarray(out["grad"]).ravel())
            elif context == "arb":
                from .interval import arb_constraint

                fn = arb_constraint(row.kind)
                if fn is None:
                    raise _NoEnclosure(f"{row.kind.name}: no rigorous ball enclosure")
                value, *grad = fn(*args)
            else:
                value, *grad = _iv_constraint(row.kind)(*args)
            f[r] = value
            if jacobian:
                for c, g in zip(row.cols, grad):
                    J[r, c] = J.get((r, c), 0) + g
        return f, J


def _dense(J: dict, shape):
    from mpmath import mp

    A = mp.zeros(*shape)
    for (r, c), v in J.items():
        A[r, c] = v
    return A


def _norm_inf(f) -> Any:
    from mpmath import mp

    return max((abs(v) for v in f), default=mp.mpf(0))


def _linear_step(J: dict, f, shape, col_scale, method: str):
    """Newton step ``J δ = −f`` (square) or its scaled minimum-norm solution (fewer equations)."""
    from mpmath import mp

    m, N = shape
    if method == "banded":
        from .numeric.band_mp import BandLU, min_norm_step

        if m == N:
            return BandLU(J, N).solve([-v for v in f])
        return min_norm_step(J, f, shape, [mp.mpf(float(s)) for s in col_scale])
    A = _dense(J, shape)
    rhs = mp.matrix([-v for v in f])
    if m == N:
        return mp.lu_solve(A, rhs)
    D = mp.diag([mp.mpf(float(s)) for s in col_scale])
    AD = A * D
    return D * (AD.T * mp.lu_solve(AD * AD.T, rhs))


def _newton_mp(hp: _HighPrecisionSystem, u0, dps: int, maxiter: int, col_scale, method: str = "banded",
               first: Optional[tuple] = None, callback: Optional[Callable] = None):
    """Newton in mpmath from ``u0``: LU for square systems, the scaled minimum-norm step otherwise.

    The one Newton of :func:`symspiral.numeric.newton.newton` on numpy arrays of mpmath numbers, with
    an mpmath linear step: ``method="banded"``: LU with partial pivoting on the band-ordered
    Jacobian, and the minimum-norm step through the augmented system
    (:mod:`symspiral.numeric.band_mp`), ``O(n b²)`` per step; ``"dense"``: mpmath's dense LU and
    normal equations, ``O(n³)`` (the reference).  ``first``: ``(f, J)`` already evaluated at ``u0``.

    Stops when ``‖f‖∞ ≤ max(10^-dps, 16 ε max_i (|J| |u|)_i)`` (ε of the working precision: the
    change in f that rounding u alone causes), when no step passes the line search, or after
    ``maxiter`` steps.  No polish: the target is already below the double-precision level.
    """
    from mpmath import mp

    from .numeric.newton import newton

    m, N = hp.shape
    cache = {}
    if first is not None:
        cache[tuple(u0)] = first

    def fun(x):
        key = tuple(x)
        f, J = cache.pop(key) if key in cache else hp.evaluate(list(x))
        return np.array(f, dtype=object), J

    res = newton(fun, np.array(list(u0), dtype=object), tol=mp.mpf(10) ** (-dps), maxiter=maxiter,
                 solver=_MpStep((m, N), col_scale, method), eps=mp.eps, sqrt=mp.sqrt, lm=False, max_polish=0,
                 callback=None if callback is None else (lambda it, x, r: callback(it, r)))
    u = list(res.x)
    f, J = hp.evaluate(u)
    message = "" if res.converged else (
        f"mpmath Newton did not reach 1e-{dps} in {maxiter} steps" if "cap" in res.message
        else f"Newton stalled at residual {mp.nstr(res.residual, 3)}: no step reduces it")
    return u, f, J, list(res.history), int(res.iterations), bool(res.converged), message


class _MpStep:
    """The mpmath linear step of :func:`symspiral.numeric.newton.newton` on the sparse dict Jacobian."""

    def __init__(self, shape, col_scale, method):
        self.shape, self.col_scale, self.method = shape, col_scale, method

    def step(self, J, f):
        from .numeric.newton import SingularJacobian

        try:
            d = _linear_step(J, list(f), self.shape, self.col_scale, self.method)
        except ZeroDivisionError as exc:
            raise SingularJacobian(J, None) from exc
        return np.array([d[k] for k in range(self.shape[1])], dtype=object)

    def abs_matvec(self, J, x):
        from mpmath import mp

        out = [mp.mpf(0)] * self.shape[0]
        for (r, c), v in J.items():
            out[r] += abs(v * x[c])
        return np.array(out, dtype=object)


def _weights(names: Sequence[str], u, length: float = 1.0) -> list:
    """Scale of each unknown: |û| for radii and arclengths, max(1, |û|) for angles (radians),
    max(1/length, |û|) for curvatures (which may pass through 0 on a clothoid span)."""
    from mpmath import mp

    floor = {"theta": mp.mpf(1), "kappa": 1 / mp.mpf(length), "x": mp.mpf(length), "y": mp.mpf(length)}
    return [max(abs(v), floor.get(nm.split("_")[0], mp.mpf(10) ** (-300))) for nm, v in zip(names, u)]


def _round_up(x) -> float:
    v = float(x)
    return math.nextafter(v, math.inf) if v < math.inf else v


def _krawczyk(hp: _HighPrecisionSystem, c, w, radii: Sequence[float], refine: int = 8, method: str = "banded",
              engine: str = "auto"):
    """Krawczyk inclusion test over boxes ``c ± r w`` for each r in ``radii`` (largest first).

    ``method="banded"``: the norm-wise Krawczyk test of :func:`symspiral.interval.krawczyk_banded`
    (preconditioner ``J(c)⁻¹`` bounded through a banded Cholesky factor; ``O(n b²)``) in the
    interval ``engine`` ("auto", "arb", "mpmath").  ``method="dense"``, the reference, described next
    (``O(n³)``, mpmath intervals):

    On the first box X with ``K(X) ⊂ int X`` the zero of f in X is unique and lies in K(X); the
    enclosure is then tightened by ``X ← hull(K(X) ∩ X, c)`` (a zero in X stays in K(X)) for at
    most ``refine`` rounds while its width keeps halving.  Returns ``(r, K)`` — K the final
    enclosure, a list of intervals — or ``(None, reason)``.
    """
    from mpmath import iv, mp

    if method == "banded":
        from .interval import krawczyk_banded

        return krawczyk_banded(hp, c, w, radii, engine)
    m, N = hp.shape
    Jc = _dense(hp.evaluate(c)[1], (m, N))
    try:
        Y = mp.inverse(Jc)
    except ZeroDivisionError:
        return None, "the Jacobian is singular at the high-precision solution"
    Yiv = [[iv.mpf(Y[i, k]) for k in range(N)] for i in range(N)]
    ci = [iv.mpf(v) for v in c]
    fc = hp.evaluate(ci, "iv", jacobian=False)[0]
    Yf = [sum((Yiv[i][k] * fc[k] for k in range(N)), iv.mpf(0)) for i in range(N)]

    def K_of(X):
        JX = hp.evaluate(X, "iv")[1]
        cols: dict = {}
        for (row, col), v in JX.items():
            cols.setdefault(col, []).append((row, v))
        dX = [X[j] - ci[j] for j in range(N)]
        K = []
        for i in range(N):
            acc = ci[i] - Yf[i]
            for j in range(N):
                mij = iv.mpf(1 if i == j else 0) - sum((Yiv[i][k] * v for k, v in cols.get(j, ())), iv.mpf(0))
                acc += mij * dX[j]
            K.append(acc)
        return K

    def width(K):
        return max(mp.make_mpf((Kj.delta)._mpi_[1]) / wj for Kj, wj in zip(K, w))

    reason = ""
    for r in radii:
        rad = [mp.mpf(r) * wj for wj in w]
        X = [iv.mpf([cj - rj, cj + rj]) for cj, rj in zip(c, rad)]
        K = K_of(X)
        bad = [j for j in range(N) if not (K[j].a > X[j].a and K[j].b < X[j].b)]
        if bad:
            reason = f"K(X) ⊄ int X for the box of relative radius {r:.0e} ({len(bad)} of {N} unknowns)"
            continue
        for _ in range(refine):
            X = [iv.mpf([min(Kj.a, cj).a, max(Kj.b, cj).b]) for Kj, cj in zip(K, ci)]
            K2 = K_of(X)
            K2 = [iv.mpf([max(a.a, b.a).a, min(a.b, b.b).b]) for a, b in zip(K2, X)]  # K(X) ∩ X
            shrunk = width(K2) < width(K) / 2
            K = K2
            if not shrunk:
                break
        return r, K
    return None, reason


#: default digits the stored values must agree to (see :func:`verify`)
DEFAULT_MIN_DIGITS = 12.0
#: highest working precision accepted (decimal digits)
MAX_DPS = 2000

# ---------------------------------------------------------------- the public function
def _unknown_vector(spline) -> np.ndarray:
    """u of eq. (11): the knot unknowns (radii; curvatures where the layout says so), Δs, θ."""
    knots = getattr(spline, "knot_values", spline.rho)
    free = list(getattr(spline, "free_points", ()))
    xy = np.asarray(spline.points, float)[free].ravel()  # inner knots of multi-segment spans: x, y
    return np.concatenate([np.asarray(knots, float), np.asarray(spline.ds, float),
                           np.asarray(spline.theta, float), xy])


def _system_of(spline):
    """The double-precision System of ``spline``, rebuilt from its recorded constraint rows
    (:meth:`Problem.from_spline <symspiral.core.problem.Problem.from_spline>`)."""

    lay = spline.layout
    if len(spline.families) != lay.n or len(spline.ds) != lay.n or len(spline.theta) != lay.T + 1 \
            or len(spline.rho) != lay.K + 1 or len(spline.points) != lay.n + 1:
        raise InputError(
            f"the spline's arrays do not fit its multiplicities: {len(spline.points)} points, "
            f"{len(spline.rho)} radii, {len(spline.ds)} arclengths, {len(spline.theta)} angles, "
            f"{len(spline.families)} families for multiplicities {list(spline.multiplicity)}"
        )
    from .core.problem import Problem

    system = Problem.from_spline(spline).system()
    if system.n_equations > system.n_unknowns:
        raise InputError(f"the recorded constraints give {system.n_equations} equations for "
                         f"{system.n_unknowns} unknowns")
    return system


def verify(
    spline,
    dps: int = 50,
    certify: bool = False,
    maxiter: int = 20,
    *,
    min_digits: float | None = None,
    raise_on_failure: bool = False,
    method: str = "banded",
    engine: str = "auto",
    progress: Optional[Callable[[str], None]] = None,
    timeout: Optional[float] = None,
) -> VerifyReport:
    """Check a double-precision spline solution in mpmath, and optionally certify it.

    Parameters
    ----------
    spline : Spline
        A solved spline (from :func:`symspiral.interpolate` or :meth:`Spline.from_json`).  Its
        ``constraints`` (rows recorded by ``interpolate``) complete the system of eqs. (9)–(12); a
        spline without them is checked as the unconstrained (minimum-norm) system.
    dps : int
        Decimal digits of the high-precision solution (≥ 20).
    certify : bool
        Also run the Krawczyk interval test (square systems only).
    maxiter : int
        Cap on mpmath Newton steps.
    min_digits : float, optional
        Digits of agreement with the high-precision (and, when certifying, the exact) solution that
        the double-precision values must reach to count as verified.  Default
        :data:`DEFAULT_MIN_DIGITS` (12): what stored doubles of a well-conditioned solve carry (16
        digits less a margin for the conditioning), so an edit of one value by 1e-9 fails.
    raise_on_failure : bool
        Raise :class:`~symspiral.errors.VerificationError` (its ``.report`` attached) when the
        spline does not verify, instead of returning the report.
    method : {"banded", "dense"}
        Linear algebra of the Newton steps and the certificate: banded LU / augmented system and
        the norm-wise banded Krawczyk test (cost linear in the number of spans), or dense mpmath
        LU and the entrywise Krawczyk operator (cubic; the reference).
    engine : {"auto", "arb", "mpmath"}
        Interval arithmetic of the banded certificate: Arb balls through python-flint
        (``symspiral[certify]``), mpmath ``iv``, or Arb when installed.
    progress : callable, optional
        ``progress(text)`` at each stage: the evaluation of the system, every Newton step (its
        residual), the certificate.
    timeout : float, optional
        Seconds (wall clock) after which verification stops at the next stage boundary or Newton
        step; the report then says the stage reached (``report.stage``) and is not verified.

    Returns
    -------
    VerifyReport

    Raises
    ------
    InputError
        ``dps`` below 20, or a spline whose arrays or recorded constraints do not fit together.
    """
    from .core.system import System  # noqa: F401  (import errors surface here, not mid-run)

    from .validate import check_spline, integer, real

    dps = integer(dps, "dps", 20, MAX_DPS)
    maxiter = integer(maxiter, "maxiter", 1, 1000)
    min_digits = DEFAULT_MIN_DIGITS if min_digits is None else real(min_digits, "min_digits")
    if not 0 < min_digits <= dps:
        raise InputError(f"min_digits must be in (0, dps={dps}], not {min_digits:g}")
    if not isinstance(certify, (bool, np.bool_)):
        raise InputError(f"certify must be True or False, not {certify!r}")
    check_spline(spline)
    if method not in ("banded", "dense"):
        raise InputError(f"method must be 'banded' or 'dense', not {method!r}")
    from .interval import resolve_engine

    engine = resolve_engine(engine)
    dps = int(dps)
    if timeout is not None:
        timeout = real(timeout, "timeout")
        if not timeout > 0:
            raise InputError(f"timeout must be a positive number of seconds, not {timeout:g}")
    clock = _Clock(progress, timeout)
    try:
        return _verify(spline, dps, certify, maxiter, min_digits, raise_on_failure, method, engine, clock)
    except _Stopped as stop:
        report = VerifyReport(
            dps=dps, iterations=clock.steps, residual_history=tuple(clock.history),
            residual=clock.history[-1] if clock.history else float("nan"), converged=False, digits=None,
            digits_per_unknown={}, certified=False, box_radius=None, uniqueness_radius=None, certified_digits=None,
            verified=False, message=str(stop), failures=(str(stop),), square=clock.square,
            n_equations=clock.shape[0], n_unknowns=clock.shape[1], min_digits=float(min_digits), stage=clock.stage)
        if raise_on_failure:
            raise VerificationError(str(stop), report=report) from None
        return report


class _Stopped(Exception):
    """Verification stopped by its time limit."""


class _Clock:
    """Stages, progress reports and the time limit of one verification."""

    def __init__(self, progress, timeout):
        import time

        self.progress, self.timeout = progress, timeout
        self.t0 = time.monotonic()
        self.stage, self.steps, self.history = "start", 0, []
        self.square, self.shape = True, (0, 0)

    def enter(self, stage: str, text: str = "") -> None:
        self.stage = stage
        self.check()
        if self.progress is not None:
            self.progress(text or stage)

    def step(self, it, residual) -> None:
        self.steps = int(it)
        self.history.append(float(residual))
        if self.progress is not None:
            self.progress(f"Newton step {it}: residual {float(residual):.2e}")
        self.check()

    def check(self) -> None:
        import time

        if self.timeout is not None and time.monotonic() - self.t0 > self.timeout:
            raise _Stopped(f"stopped by the time limit of {self.timeout:g} s during {self.stage} "
                           f"(after {self.steps} Newton step(s))")


def _verify(spline, dps, certify, maxiter, min_digits, raise_on_failure, method, engine, clock):
    from mpmath import iv, mp

    clock.enter("set-up", "building the high-precision system")
    system = _system_of(spline)
    names = system.layout.names
    m, N = system.shape
    square = m == N
    ud = _unknown_vector(spline)
    hp = _HighPrecisionSystem(system)
    scale = float(np.mean(system.chord))
    col_scale = system.column_scale(scale)

    base = dict(dps=dps, square=square, n_equations=m, n_unknowns=N, min_digits=float(min_digits), unknowns=tuple(names))
    with mp.workdps(dps + GUARD_DIGITS):
        u0 = [mp.mpf(float(v)) for v in ud]
        _QUAD.error = 0.0
        try:
            f0, J0 = hp.evaluate(u0)  # reused as the Newton iteration's first evaluation
        except _NoEnclosure as exc:  # pragma: no cover - mp evaluators always exist
            raise InputError(str(exc)) from None
        # the mpmath rows must be the double-precision system's rows (same model, same scaling)
        fd = system.evaluate(ud)[0]
        mismatch = max(abs(float(a) - b) for a, b in zip(f0, fd)) if m else 0.0
        if not mismatch <= 1e-9 * (1.0 + float(np.max(np.abs(fd), initial=0.0))):
            raise InputError(f"the mpmath system disagrees with the double-precision one by {mismatch:.2e} "
                             f"at the stored solution: the derived kernels are out of step")
        clock.square, clock.shape = square, (m, N)
        clock.enter("Newton", f"mpmath Newton at {dps} digits ({m} equations, {N} unknowns)")
        u, f, J, hist, iterations, converged, message = _newton_mp(hp, u0, dps, maxiter, col_scale, method,
                                                                   first=(f0, J0), callback=clock.step)
        quad_err = _QUAD.error
        quad_bad = converged and quad_err > 10.0 ** (-dps)
        converged = converged and not quad_bad
        residual = float(hist[-1])
        history = tuple(float(h) for h in hist)
        w = _weights(names, u, scale)
        err = [abs(mp.mpf(float(a)) - b) / wj for a, b, wj in zip(ud, u, w)]
        per = {nm: (float(min(dps, -mp.log10(e))) if e > 0 else float(dps)) for nm, e in zip(names, err)}
        digits = min(per.values()) if converged and per else None
        if not converged:
            per = {}

        certified, box_radius, uniq, cdigits = False, None, None, None
        notes: list = []  # what was established
        failures: list = []  # what failed (the CLI's error line)
        if quad_bad:
            failures.append(f"the quadrature error estimate {quad_err:.1e} exceeds 1e-{dps}: the chord integrals "
                            f"are not resolved to the working precision")
        elif converged:
            notes.append(f"mpmath Newton converged in {iterations} step(s) to residual {residual:.1e} at {dps} digits; "
                         f"the double-precision values agree to {digits:.1f} digits (worst: {min(per, key=per.get)})")
        else:
            failures.append(message or "mpmath Newton did not converge")
        if certify:
            cert_note = ""
            if not square:
                cert_note = (f"not certified: {m} equations for {N} unknowns — the solutions form a "
                             f"{N - m}-dimensional family and this is one point of it (minimum-norm step); "
                             "an interval Newton test proves only isolated solutions")
            elif not converged:
                cert_note = "not certified: no high-precision solution to centre a box on"
            else:
                iv_prec = mp.prec
                old = iv.prec
                iv.prec = iv_prec
                clock.enter("certificate", f"certificate ({method}, {engine} intervals)")
                try:
                    radii = [r for r in (1e-8, 10.0 ** (-(dps // 2)), 10.0 ** (-(dps - 8))) if r > 10.0 ** (-dps)]
                    r, K = _krawczyk(hp, u, w, radii, method=method, engine=engine)
                except _NoEnclosure as exc:
                    r, K = None, str(exc)
                except (TypeError, ValueError, ArithmeticError) as exc:  # an evaluation the engine cannot do
                    r, K = None, f"the interval evaluation failed ({type(exc).__name__}: {exc})"
                finally:
                    iv.prec = old
                if r is None:
                    cert_note = f"not certified: {K}"
                else:
                    iv.prec = iv_prec
                    try:
                        rel = [max(abs((Kj - iv.mpf(cj)).a), abs((Kj - iv.mpf(cj)).b)) / iv.mpf(wj)
                               for Kj, cj, wj in zip(K, u, w)]
                        box = max(x.b for x in rel)
                        gap = max(((abs(iv.mpf(float(a)) - Kj)) / iv.mpf(wj)).b
                                  for a, Kj, wj in zip(ud, K, w))
                    finally:
                        iv.prec = old
                    box_radius = _round_up(mp.make_mpf(box._mpi_[1]))
                    uniq = float(r)
                    gap = mp.make_mpf(gap._mpi_[1])
                    cdigits = float(mp.floor(-mp.log10(gap) * 100) / 100) if gap > 0 else float(dps)
                    if cdigits >= min_digits:
                        certified = True
                        cert_note = (f"certified: a unique exact solution lies within relative {box_radius:.1e} of the "
                                     f"{dps}-digit solution (unique within {uniq:.0e}); the stored values agree with it "
                                     f"to at least {cdigits:.1f} digits")
                    else:
                        cert_note = (f"not certified: an exact solution is proved within relative {box_radius:.1e} of the "
                                     f"{dps}-digit solution, but the stored values agree with it to only {cdigits:.1f} "
                                     f"digits (min_digits={min_digits:g}): they are not that solution")
            (notes if certified else failures).append(cert_note)
        verified = bool(converged and digits is not None and digits >= min_digits and (certified or not certify))
        if converged and digits is not None and digits < min_digits:
            failures.append(f"the stored values agree with the {dps}-digit solution to only "
                         f"{digits:.1f} digits (min_digits={min_digits:g}), worst {min(per, key=per.get)}")
        if converged and not square and not getattr(spline, "constraints", ()):
            notes.append("no constraints recorded: checked as the unconstrained system (minimum-norm Newton)")
        report = VerifyReport(
            iterations=iterations, residual_history=history, residual=residual, converged=converged,
            digits=digits, digits_per_unknown=per, certified=certified, box_radius=box_radius,
            uniqueness_radius=uniq, certified_digits=cdigits, verified=verified, message="; ".join(notes + failures),
            failures=tuple(failures),
            quadrature_error=quad_err, solution=tuple(u), **base,
        )
    if raise_on_failure and not verified:
        raise VerificationError("; ".join(report.failures), report=report)
    return report
