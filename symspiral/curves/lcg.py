r"""The logarithmic curvature graph (LCG) of a planar curve.

The LCG plots

.. math::  X = \log|\rho|, \qquad Y = \log\Big|\rho\,\frac{ds}{d\rho}\Big|,

with :math:`\rho = 1/\kappa` the signed radius of curvature and ``s`` the arclength (Katayama, Yoshida, Saito,
"Interactive Generation of Cubic Pythagorean Hodograph Curves", sec. 4, eqs. (10)-(11)).  With
:math:`\kappa_s = d\kappa/ds` (eq. (10)) and :math:`d\rho/ds = -\kappa_s/\kappa^2` (eq. (11)),

.. math::  X = -\log|\kappa|, \qquad Y = \log\Big|\frac{\kappa}{\kappa_s}\Big|, \qquad
           \frac{dY}{dX} = \frac{\kappa\,\kappa_{ss}}{\kappa_s^2} - 1 .

A curve whose LCG is a straight line of slope :math:`\alpha` is a log-aesthetic curve; the paper's Table 1:
Nielsen's spiral 0, logarithmic spiral 1, circle involute 2, clothoid -1, circle :math:`\pm\infty`
(:func:`table1_curves`).

The graph is defined only where the curvature is monotone and non-zero: curvature extrema
(:math:`d\rho/ds = 0`, ``Y`` infinite) and inflections (:math:`\kappa = 0`, ``X`` infinite) split it into
branches, which :func:`analyze` reports; for splines the knots, where :math:`d\rho/ds` may jump, split it
too.

Sampling.  The paper does not say how its fitted slopes were sampled.  Here the default is ``samples`` points
uniform in **arclength** (ends included), and ``fitted_slope`` is the least-squares slope of ``Y`` on ``X``
over all finite samples -- for a graph in several branches, one slope shared by the branches and one intercept
each (branches of a spline are parallel lines with different intercepts); ``sampling="parameter"`` samples
uniformly in the curve's parameter instead.  Each branch's own fit is in ``branch_slopes``.

Examples
--------
>>> import sympy as sp
>>> from symspiral.curves import lcg
>>> t = sp.Symbol("t")
>>> r = lcg.analyze((sp.cos(t) + t * sp.sin(t), sp.sin(t) - t * sp.cos(t), t), t_range=(1, 5))
>>> round(r.fitted_slope, 9), r.slope_expr
(2.0, 2)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence

import numpy as np

from symspiral.errors import InputError

__all__ = ["LCGResult", "analyze", "table1_curves", "generic_kernel"]


# --------------------------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LCGResult:
    r"""The sampled logarithmic curvature graph of a curve.

    Attributes
    ----------
    t, s : ndarray, shape (n,)
        Parameter and arclength of the samples (for arclength-parametrized curves ``t == s``).
    kappa, rho, drho_ds : ndarray, shape (n,)
        Signed curvature (positive turning left), signed radius, :math:`d\rho/ds`.
    x, y : ndarray, shape (n,)
        :math:`\log|\rho|` and :math:`\log|\rho\,ds/d\rho|`; ``inf`` where undefined (circle, inflection,
        curvature extremum).
    slope : ndarray, shape (n,)
        Pointwise :math:`dY/dX`; ``inf`` for a circle.
    fitted_slope : float
        Least-squares slope through all finite samples, one slope shared by all branches with one intercept per
        branch (for a one-branch graph: the ordinary least-squares line ``Y = fitted_slope * X + intercept``);
        ``inf`` for a circle (the slope is :math:`\pm\infty`: the graph degenerates to the vertical line
        :math:`X = \log|\rho|`), ``nan`` for a straight line or fewer than two finite samples.
    intercept : float
        Intercept of the first branch's line; ``branch_intercepts`` has them all.
    branches : tuple of ndarray
        Index arrays of the maximal runs of samples between extrema/inflections.
    branch_slopes : tuple of float
        Least-squares slope of each branch on its own (``nan`` for a branch of fewer than two points).
    branch_intercepts : tuple of float
        Intercepts of the pooled fit, one per branch.
    extrema_t, extrema_s : ndarray
        Parameter and arclength of the curvature extrema (:math:`d\rho/ds = 0`) inside the range.
    inflections_t : ndarray
        Parameters of the inflections (:math:`\kappa = 0`).
    kind : str
        ``"circle"``, ``"line"`` or ``"curve"``.
    sampling : str
        ``"arclength"`` or ``"parameter"``.
    slope_expr : sympy expression or None
        The pointwise slope in closed form when known (PH cubic, or a sympy input that simplifies).
    """

    t: np.ndarray
    s: np.ndarray
    kappa: np.ndarray
    rho: np.ndarray
    drho_ds: np.ndarray
    x: np.ndarray
    y: np.ndarray
    slope: np.ndarray
    fitted_slope: float
    intercept: float
    branches: tuple
    branch_slopes: tuple
    branch_intercepts: tuple
    extrema_t: np.ndarray
    extrema_s: np.ndarray
    inflections_t: np.ndarray
    kind: str
    sampling: str
    slope_expr: Any = None

    @property
    def is_circle(self) -> bool:
        return self.kind == "circle"

    def plot(self, ax=None, *, fit: bool = True, label: Optional[str] = None):
        """Draw the graph, one line per branch, and the fitted line; returns the matplotlib axes."""
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots()
        ax.set_xlabel(r"$\log\,|\rho|$")
        ax.set_ylabel(r"$\log\,|\rho\, ds/d\rho|$")
        if self.kind == "circle":
            x0 = float(np.log(np.abs(np.nanmedian(self.rho))))
            ax.axvline(x0, color="C0", label=label)
            ax.set_title("LCG slope: ±∞ (circle)")
            return ax
        if self.kind == "line":
            ax.set_title("LCG undefined (straight line)")
            return ax
        for i, idx in enumerate(self.branches):
            ax.plot(self.x[idx], self.y[idx], color="C0", lw=1.5, label=label if i == 0 else None)
        ok = np.isfinite(self.x) & np.isfinite(self.y)
        if fit and np.count_nonzero(ok) >= 2 and math.isfinite(self.fitted_slope):
            for idx, c in zip(self.branches, self.branch_intercepts):
                if len(idx) >= 2 and math.isfinite(c):
                    xs = np.array([np.min(self.x[idx]), np.max(self.x[idx])])
                    ax.plot(xs, self.fitted_slope * xs + c, "--", color="C3", lw=1)
        extra = f", {len(self.extrema_t)} curvature extrema" if len(self.extrema_t) else ""
        ax.set_title(f"LCG slope {self.fitted_slope:.3g}{extra}")
        return ax


# --------------------------------------------------------------------------------------------------------------
# Generic kernel: curvature and its derivatives from the derivatives of (x(t), y(t)), derived by sympy
# --------------------------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def generic_kernel() -> Callable:
    r"""Numpy function ``(x1, y1, ..., x4, y4) -> (kappa, kappa_s, kappa_ss)`` for any regular curve.

    ``xk, yk`` are the k-th parameter derivatives.  Derived with sympy from
    :math:`\kappa = \det(Q', Q'')/|Q'|^3` and :math:`d/ds = |Q'|^{-1} d/dt`; the expression for
    :math:`\kappa_s` is the paper's eq. (10).
    """
    import sympy as sp

    t = sp.Symbol("t")
    X, Y = sp.Function("X")(t), sp.Function("Y")(t)
    speed = sp.sqrt(sp.diff(X, t) ** 2 + sp.diff(Y, t) ** 2)
    kappa = (sp.diff(X, t) * sp.diff(Y, t, 2) - sp.diff(Y, t) * sp.diff(X, t, 2)) / speed**3
    k_s = sp.diff(kappa, t) / speed
    k_ss = sp.diff(k_s, t) / speed
    syms = sp.symbols("x1:5 y1:5")
    rep = {sp.diff(X, t, k): syms[k - 1] for k in range(4, 0, -1)}
    rep.update({sp.diff(Y, t, k): syms[3 + k] for k in range(4, 0, -1)})
    exprs = [sp.sympify(e, strict=True).subs(rep) for e in (kappa, k_s, k_ss)]
    # eq. (10) as printed, for the record: (det(Q',Q''') Q'.Q' - 3 det(Q',Q'') Q'.Q'') / |Q'|^6
    x1, x2, x3, x4, y1, y2, y3, y4 = syms
    eq10 = ((x1 * y3 - y1 * x3) * (x1**2 + y1**2) - 3 * (x1 * y2 - y1 * x2) * (x1 * x2 + y1 * y2)) / (
        x1**2 + y1**2) ** 3
    assert sp.simplify(exprs[1] - eq10) == 0
    order = (x1, y1, x2, y2, x3, y3, x4, y4)
    return sp.lambdify(order, exprs, modules="numpy", cse=True)


# --------------------------------------------------------------------------------------------------------------
# Adapters: each gives kappa, kappa_s, kappa_ss and the speed at parameter values
# --------------------------------------------------------------------------------------------------------------


@dataclass
class _Adapter:
    t_range: tuple[float, float]
    derivs: Callable[[np.ndarray], tuple]        # t -> (kappa, kappa_s, kappa_ss, speed)
    arclength: Optional[Callable] = None          # exact s(t), or None -> quadrature table
    inverse_arclength: Optional[Callable] = None  # exact t(s), or None
    slope: Optional[Callable] = None              # closed-form pointwise slope
    slope_expr: Any = None
    knots: Optional[np.ndarray] = None            # parameter values where derivatives may jump
    continuous_kappa_s: bool = True               # brentq refinement of extrema allowed


def _ph_adapter(curve, t_range) -> _Adapter:
    import sympy as sp

    from symspiral.curves import ph

    K = _ph_lambdas()
    par = (curve.u0, curve.u1, curve.v1)

    def derivs(t):
        k, ks, kss, speed = K(*par, t)
        return (np.asarray(k, float) + 0 * t, np.asarray(ks, float) + 0 * t,
                np.asarray(kss, float) + 0 * t, np.asarray(speed, float) + 0 * t)

    D = ph.derivation()
    expr = D.lcg_slope.subs({D.v0: 0, D.u0: sp.Float(curve.u0), D.u1: sp.Float(curve.u1), D.v1: sp.Float(curve.v1)})
    return _Adapter(
        t_range=t_range or (0.0, 1.0), derivs=derivs, arclength=curve.arclength,
        inverse_arclength=curve.parameter_at_arclength, slope=curve.lcg_slope, slope_expr=expr,
    )


@functools.lru_cache(maxsize=None)
def _ph_lambdas():
    import sympy as sp

    from symspiral.curves import ph

    D = ph.derivation()
    z = {D.v0: 0}
    kappa = D.kappa.subs(z)
    sigma = D.sigma.subs(z)
    k_s = sp.diff(kappa, D.t) / sigma
    k_ss = sp.diff(k_s, D.t) / sigma
    return sp.lambdify((D.u0, D.u1, D.v1, D.t), [kappa, k_s, k_ss, sigma], modules="numpy", cse=True)


def _bezier_adapter(P: np.ndarray, t_range) -> _Adapter:
    from numpy.polynomial import polynomial as npoly
    from scipy.special import comb

    n = len(P) - 1
    # Power-basis coefficients of the Bernstein form (exact conversion).
    coef = np.zeros((n + 1, 2))
    for i in range(n + 1):
        for j in range(i, n + 1):
            coef[j] += comb(n, i) * comb(n - i, j - i) * (-1) ** (j - i) * P[i]
    ders = [coef]
    for _ in range(4):
        ders.append(npoly.polyder(ders[-1], axis=0) if len(ders[-1]) > 1 else np.zeros((1, 2)))
    kern = generic_kernel()

    def derivs(t):
        vals = [npoly.polyval(t, d[:, c]) + 0 * t for d in ders[1:] for c in (0, 1)]
        with np.errstate(all="ignore"):
            k, ks, kss = kern(*vals)
        speed = np.hypot(vals[0], vals[1])
        return np.asarray(k, float) + 0 * t, np.asarray(ks, float) + 0 * t, np.asarray(kss, float) + 0 * t, speed

    return _Adapter(t_range=t_range or (0.0, 1.0), derivs=derivs)


def _sympy_adapter(triple, t_range, symbolic: bool) -> _Adapter:
    import sympy as sp

    try:  # strict: sympy objects and numbers only, never a string (that would be evaluated)
        xe, ye, t = (sp.sympify(q, strict=True) for q in triple)
    except sp.SympifyError:
        raise InputError("a sympy curve is given as (x(t), y(t), t) of sympy expressions; strings are not "
                         "parsed here (build the expressions with sympy)") from None
    if not isinstance(t, sp.Symbol):
        raise InputError("a sympy curve is given as (x(t), y(t), t) with t a Symbol")
    if t_range is None:
        raise InputError("a sympy curve needs t_range=(t0, t1)")
    t0, t1 = (float(q) for q in t_range)
    # A positive (or negative) parameter lets sympy simplify sqrt(t**2) and the like.
    if t0 >= 0:
        tt = sp.Dummy("t", positive=True)
    elif t1 <= 0:
        tt = sp.Dummy("t", negative=True)
    else:
        tt = sp.Dummy("t", real=True)
    xe, ye = xe.subs(t, tt), ye.subs(t, tt)
    ders = []
    for k in range(1, 5):
        ders += [sp.diff(xe, tt, k), sp.diff(ye, tt, k)]
    f = sp.lambdify(tt, ders, modules=["scipy", "numpy"])
    kern = generic_kernel()

    def derivs(tv):
        vals = [np.asarray(v, float) + 0 * tv for v in f(tv)]
        with np.errstate(all="ignore"):
            k, ks, kss = kern(*vals)
        return (np.asarray(k, float) + 0 * tv, np.asarray(ks, float) + 0 * tv, np.asarray(kss, float) + 0 * tv,
                np.hypot(vals[0], vals[1]))

    expr = None
    if symbolic:
        expr = _symbolic_slope(ders[0], ders[1], ders[2], ders[3], tt)
        if expr is not None:
            expr = expr.subs(tt, t)
    return _Adapter(t_range=(t0, t1), derivs=derivs, slope_expr=expr)


def _symbolic_slope(x1, y1, x2, y2, t, max_ops: int = 400):
    """Closed-form ``kappa kappa_ss / kappa_s**2 - 1``, or ``oo`` for constant curvature, or None if it will
    not simplify cheaply (expressions above ``max_ops`` operations are not attempted)."""
    import sympy as sp

    speed = sp.sqrt(sp.simplify(x1**2 + y1**2))
    kappa = sp.simplify((x1 * y2 - y1 * x2) / speed**3)
    if sp.count_ops(kappa) > max_ops:
        return None
    k_s = sp.simplify(sp.diff(kappa, t) / speed)
    if k_s == 0:
        return sp.oo if kappa != 0 else sp.nan
    k_ss = sp.diff(k_s, t) / speed
    expr = kappa * k_ss / k_s**2 - 1
    if sp.count_ops(expr) > max_ops:
        return None
    return sp.simplify(expr)


def _spline_adapter(curve, t_range, fd_step: float) -> _Adapter:
    length = curve.length() if callable(curve.length) else curve.length
    length = float(length)
    knots = np.asarray(getattr(curve, "s", [0.0, length]), dtype=float).ravel()
    if knots.size < 2:
        knots = np.array([0.0, length])
    a, b = t_range or (0.0, length)
    straight = np.asarray([int(i) for i in (getattr(curve, "lines", ()) or ())], int)

    def radius(s):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(curve.radius(np.asarray(s, float)), dtype=float)

    from symspiral.core.spline import Spline

    exact = isinstance(curve, Spline)

    def derivs(s):
        with np.errstate(all="ignore"):
            kappa, k_s, k_ss, v = _exact(s) if exact else _derivs(s)
        if straight.size:  # a straight span: κ = κ_s = κ_ss = 0 exactly (its radius is infinite)
            j = np.clip(np.searchsorted(knots, np.asarray(s, float), side="right") - 1, 0, knots.size - 2)
            on = np.isin(j, straight)
            kappa, k_s, k_ss = (np.where(on, 0.0, q) for q in (kappa, k_s, k_ss))
        return kappa, k_s, k_ss, v

    def _exact(s):
        # a Spline: κ from its kernels, κ_s and κ_ss from sympy's derivatives of each family's profile
        from symspiral.curves.geometry import _curvature_rate_kernel

        s = np.asarray(s, float)
        flat = s.ravel()
        kappa = curve.curvature(flat)
        i, t = curve._locate(flat)
        ea, eb = curve.span_end_values()
        fams = np.asarray(curve.families, dtype=object)[i]
        k_s, k_ss = np.empty(flat.size), np.empty(flat.size)
        for name in dict.fromkeys(fams.tolist()):
            sel = fams == name
            j = i[sel]
            res = _curvature_rate_kernel(name)(t[sel], ea[j], eb[j], curve.ds[j])
            k_s[sel] = np.broadcast_to(res["dk"], j.shape)
            k_ss[sel] = np.broadcast_to(res["ddk"], j.shape)
        return (np.asarray(kappa).reshape(s.shape), k_s.reshape(s.shape), k_ss.reshape(s.shape),
                np.ones_like(s))

    def _derivs(s):
        s = np.asarray(s, float)
        j = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, knots.size - 2)
        lo, hi = knots[j], knots[j + 1]
        h = fd_step * (hi - lo)
        # 5-point central stencils inside the span; one-sided 5-point stencils near the span ends.
        c = np.clip(s, lo + 2 * h, hi - 2 * h)
        fwd = s < lo + 2 * h
        bwd = s > hi - 2 * h
        base = np.where(fwd, s, np.where(bwd, s - 4 * h, c - 2 * h))
        R = [radius(base + i * h) for i in range(5)]
        off = np.where(fwd, 0.0, np.where(bwd, 4.0, 2.0))   # where s sits in the stencil, in units of h
        # Derivatives of the quartic through the 5 values, at position `off` (exact for polynomials <= 4).
        d1, d2 = _stencil_derivs(R, off, h)
        rho = radius(s)
        with np.errstate(all="ignore"):
            kappa = 1.0 / rho
            k_s = -d1 / rho**2
            k_ss = -d2 / rho**2 + 2 * d1**2 / rho**3
        return kappa, k_s, k_ss, np.ones_like(s)

    return _Adapter(t_range=(float(a), float(b)), derivs=derivs, arclength=lambda s: np.asarray(s, float),
                    inverse_arclength=lambda s: np.asarray(s, float), knots=knots, continuous_kappa_s=False)


def _stencil_derivs(R, off, h):
    """First and second derivatives at ``off*h`` of the quartic interpolating ``R[i]`` at ``i*h``."""
    # Lagrange basis derivatives on nodes 0..4, evaluated at p = off (vectorized).
    p = np.asarray(off, float)
    nodes = np.arange(5.0)
    d1 = np.zeros_like(R[0])
    d2 = np.zeros_like(R[0])
    for i in range(5):
        others = [m for m in nodes if m != i]
        den = np.prod([i - m for m in others])
        # l_i(p) = prod(p - m)/den; derivatives by the product rule
        l1 = np.zeros_like(p)
        l2 = np.zeros_like(p)
        for a in others:
            rest = [m for m in others if m != a]
            l1 = l1 + np.prod([p - m for m in rest], axis=0)
            for b in rest:
                rest2 = [m for m in rest if m != b]
                l2 = l2 + np.prod([p - m for m in rest2], axis=0)
        d1 = d1 + R[i] * l1 / den
        d2 = d2 + R[i] * l2 / den
    return d1 / h, d2 / h**2


# --------------------------------------------------------------------------------------------------------------
# Arclength table for curves without an exact arclength
# --------------------------------------------------------------------------------------------------------------


def _arclength_table(speed: Callable, t0: float, t1: float, cells: int, order: int = 8):
    """Cumulative arclength at ``cells + 1`` uniform nodes by Gauss-Legendre of ``order`` points per cell."""
    nodes, w = np.polynomial.legendre.leggauss(order)
    tn = np.linspace(t0, t1, cells + 1)
    half = 0.5 * np.diff(tn)
    mid = 0.5 * (tn[1:] + tn[:-1])
    pts = mid[:, None] + half[:, None] * nodes[None, :]
    seg = np.sum(speed(pts.ravel()).reshape(pts.shape) * w, axis=1) * half
    return tn, np.concatenate([[0.0], np.cumsum(seg)])


# --------------------------------------------------------------------------------------------------------------
# analyze
# --------------------------------------------------------------------------------------------------------------


def _quintic_adapter(curve, t_range) -> _Adapter:
    """A :class:`symspiral.curves.ph_quintic.PHQuintic`: derived kappa, kappa_s, kappa_ss; exact arclength."""
    return _Adapter(t_range=t_range or (0.0, 1.0), derivs=curve.curvature_derivatives,
                    arclength=curve.arclength, inverse_arclength=curve.parameter_at_arclength)


def _adapter_for(curve, t_range, symbolic: bool, fd_step: float) -> _Adapter:
    from symspiral.curves.ph import PHCubic
    from symspiral.curves.ph_quintic import PHQuintic

    if isinstance(curve, PHCubic):
        return _ph_adapter(curve, t_range)
    if isinstance(curve, PHQuintic):
        return _quintic_adapter(curve, t_range)
    if isinstance(curve, (tuple, list)) and len(curve) == 3 and not np.isscalar(curve[0]) and _is_sympy(curve):
        return _sympy_adapter(curve, t_range, symbolic)
    if all(hasattr(curve, a) for a in ("radius", "length", "position")):
        return _spline_adapter(curve, t_range, fd_step)
    try:
        P = np.asarray(curve, dtype=float)
    except (TypeError, ValueError):
        P = np.zeros((0,))
    if P.ndim == 2 and P.shape[1] == 2 and P.shape[0] >= 2:
        if not np.all(np.isfinite(P)):
            raise InputError("Bezier control points must be finite")
        return _bezier_adapter(P, t_range)
    raise InputError(
        "analyze() takes a PHCubic, a PHQuintic, an (m, 2) array of Bezier control points, a sympy triple "
        "(x(t), y(t), t), "
        f"or an object with length, radius(s) and position(s); got {type(curve).__name__}")


def _is_sympy(triple) -> bool:
    try:
        import sympy as sp
    except ImportError:  # pragma: no cover
        return False
    return isinstance(triple[2], sp.Symbol) and any(isinstance(q, sp.Basic) for q in triple[:2])


def analyze(curve, t_range: Optional[Sequence[float]] = None, samples: int = 256, *,
            sampling: str = "arclength", rtol: float = 1e-9, arclength_cells: int = 1024,
            fd_step: float = 1e-3, symbolic: bool = True) -> LCGResult:
    r"""Sample the logarithmic curvature graph of ``curve``.

    Parameters
    ----------
    curve
        A :class:`symspiral.curves.ph.PHCubic` or :class:`symspiral.curves.ph.PHQuintic`; an (m, 2) array of Bezier control points; a sympy triple
        ``(x(t), y(t), t)``; or a spline-like object with ``length``, ``radius(s)`` (signed radius of
        curvature, vectorized over arclength ``s``) and ``position(s)``, and optionally ``s`` (knot
        arclengths, where the radius may have kinks) and ``lines`` (straight spans).  A closed
        :class:`~symspiral.core.spline.Spline` is sampled once around, from point 0 to point 0;
        corners and double knots (G1 points) break the graph, as every knot does.  Straight spans
        have curvature 0, so no point of the graph (log|ρ| is infinite): their samples are skipped
        (kept in the arrays with ``x = inf``, in no branch); a spline of straight spans only is
        ``kind="line"``.
    t_range : (float, float), optional
        Parameter interval; default (0, 1) for PH and Bezier curves, (0, length) (arclength) for splines;
        required for a sympy curve.
    samples : int
        Number of sample points, ends included.
    sampling : {"arclength", "parameter"}
        Uniform in arclength (default) or in the parameter.
    rtol : float
        The curve counts as a circle when :math:`\max|\kappa_s|\,L \le \mathrm{rtol}\,\max|\kappa|`, and as a
        straight line when :math:`\max|\kappa|\,L \le \mathrm{rtol}`.
    arclength_cells : int
        Cells of the Gauss-Legendre arclength table (8 points each) used to sample uniformly in arclength when
        the curve has no exact arclength; the table is inverted by cubic Hermite interpolation.
    fd_step : float
        Spline-like inputs other than a :class:`~symspiral.core.spline.Spline`: finite-difference step,
        relative to the span, for :math:`d\rho/ds`, :math:`d^2\rho/ds^2` (5-point stencils, kept inside
        each span).  A ``Spline`` takes :math:`\kappa_s`, :math:`\kappa_{ss}` from sympy's derivatives
        of its families' profiles (exact, also through :math:`\kappa = 0`).
    symbolic : bool
        For sympy input, also derive the pointwise slope in closed form (``slope_expr``).

    Returns
    -------
    LCGResult
    """
    if samples < 2:
        raise InputError("samples must be at least 2")
    if sampling not in ("arclength", "parameter"):
        raise InputError(f"sampling must be 'arclength' or 'parameter', not {sampling!r}")
    ad = _adapter_for(curve, t_range, symbolic, fd_step)
    t0, t1 = ad.t_range
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise InputError(f"t_range must be an increasing finite interval, got {ad.t_range}")

    # --- sample positions
    if ad.arclength is not None:
        s_start = float(ad.arclength(t0))
        s_total = float(ad.arclength(t1)) - s_start
    else:
        tn, sn = _arclength_table(lambda tv: ad.derivs(tv)[3], t0, t1, arclength_cells)
        s_start, s_total = 0.0, float(sn[-1])
    if sampling == "parameter":
        t = np.linspace(t0, t1, samples)
        if ad.arclength is not None:
            s = np.asarray(ad.arclength(t), float) - s_start
        else:
            s = np.interp(t, tn, sn)
    else:
        s = np.linspace(0.0, s_total, samples)
        if ad.inverse_arclength is not None:
            t = np.asarray(ad.inverse_arclength(s + s_start), float)
        else:
            from scipy.interpolate import CubicHermiteSpline

            spd = ad.derivs(tn)[3]
            inv = CubicHermiteSpline(sn, tn, 1.0 / np.maximum(spd, 1e-300))
            t = np.clip(inv(s), t0, t1)
        t[0], t[-1] = t0, t1

    kappa, k_s, k_ss, _ = ad.derivs(t)
    kmax = float(np.nanmax(np.abs(kappa)))
    empty = np.array([])

    def result(**kw):
        base = dict(t=t, s=s, kappa=kappa, extrema_t=empty, extrema_s=empty, inflections_t=empty,
                    sampling=sampling, slope_expr=ad.slope_expr, branches=(), branch_slopes=(),
                    branch_intercepts=())
        base.update(kw)
        return LCGResult(**base)

    with np.errstate(all="ignore"):
        rho = 1.0 / kappa
        drho = -k_s / kappa**2
    if kmax * s_total <= rtol:
        inf = np.full_like(t, np.inf)
        return result(rho=rho, drho_ds=drho, x=inf, y=np.full_like(t, np.nan), slope=np.full_like(t, np.nan),
                      fitted_slope=math.nan, intercept=math.nan, kind="line")
    if float(np.nanmax(np.abs(k_s))) * s_total <= rtol * kmax:
        inf = np.full_like(t, np.inf)
        with np.errstate(divide="ignore"):  # a straight span of a circle-and-line contour: x = inf
            x_circle = -np.log(np.abs(kappa))
        return result(rho=rho, drho_ds=drho, x=x_circle, y=inf, slope=inf,
                      fitted_slope=math.inf, intercept=math.nan, kind="circle",
                      branches=(np.arange(len(t)),), branch_slopes=(math.inf,))

    with np.errstate(all="ignore"):
        x = -np.log(np.abs(kappa))
        y = np.log(np.abs(kappa / k_s))
        slope = ad.slope(t) if ad.slope is not None else kappa * k_ss / k_s**2 - 1.0
    x = np.where(np.isfinite(x), x, np.inf)
    y = np.where(np.isfinite(y), y, np.inf)

    # --- split at extrema (k_s changes sign) and inflections (kappa changes sign)
    sgn_s = np.sign(k_s)
    sgn_k = np.sign(kappa)
    extrema, inflections = [], []
    cut = np.zeros(len(t), dtype=bool)   # cut[i]: break between i-1 and i
    for i in range(1, len(t)):
        if sgn_s[i] * sgn_s[i - 1] < 0:
            extrema.append(_locate(lambda tv: ad.derivs(np.asarray(tv, float))[1], t[i - 1], t[i], ad))
            cut[i] = True
        if sgn_k[i] * sgn_k[i - 1] < 0:
            inflections.append(_locate(lambda tv: ad.derivs(np.asarray(tv, float))[0], t[i - 1], t[i], ad))
            cut[i] = True
        if ad.knots is not None and np.any((ad.knots[1:-1] > t[i - 1]) & (ad.knots[1:-1] <= t[i])):
            cut[i] = True   # d(rho)/ds may jump at a knot: the graph is discontinuous there
    finite = np.isfinite(x) & np.isfinite(y)
    branches = []
    cur: list[int] = []
    for i in range(len(t)):
        if (cut[i] or not finite[i]) and cur:
            branches.append(np.array(cur))
            cur = []
        if finite[i]:
            cur.append(i)
    if cur:
        branches.append(np.array(cur))
    branch_fits = [_fit(x[b], y[b]) for b in branches]
    fitted, intercepts = _pooled_fit([x[b] for b in branches], [y[b] for b in branches])
    ext_t = np.array(extrema, float)
    if ad.arclength is not None:
        ext_s = np.asarray(ad.arclength(ext_t), float) - s_start if ext_t.size else empty
    else:
        ext_s = np.interp(ext_t, tn, sn) if ext_t.size else empty
    return result(rho=rho, drho_ds=drho, x=x, y=y, slope=np.asarray(slope, float) + 0 * t,
                  fitted_slope=fitted, intercept=intercepts[0] if intercepts else math.nan,
                  branch_intercepts=tuple(intercepts), branches=tuple(branches),
                  branch_slopes=tuple(f[0] for f in branch_fits),
                  extrema_t=ext_t, extrema_s=ext_s, inflections_t=np.array(inflections, float), kind="curve")


def _pooled_fit(xs: list, ys: list) -> tuple[float, list]:
    r"""Least squares with one slope shared by all branches and one intercept per branch.

    :math:`a = \sum_b \sum_i (x_i - \bar x_b)(y_i - \bar y_b) / \sum_b \sum_i (x_i - \bar x_b)^2`,
    :math:`c_b = \bar y_b - a \bar x_b`; for a single branch this is the ordinary least-squares line.
    """
    num = den = 0.0
    for x, y in zip(xs, ys):
        if x.size:
            dx = x - x.mean()
            num += float(dx @ (y - y.mean()))
            den += float(dx @ dx)
    if den == 0.0:
        return (math.inf if sum(x.size for x in xs) >= 2 else math.nan), [math.nan] * len(xs)
    a = num / den
    return a, [float(y.mean() - a * x.mean()) if x.size else math.nan for x, y in zip(xs, ys)]


def _fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    if x.size < 2 or np.ptp(x) == 0:
        return (math.inf if x.size >= 2 else math.nan), math.nan
    a, b = np.polyfit(x, y, 1)
    return float(a), float(b)


def _locate(f: Callable, a: float, b: float, ad: _Adapter) -> float:
    """Zero of ``f`` in ``[a, b]`` (sign change given); a knot in between is taken as the location for splines."""
    if ad.knots is not None:
        inside = ad.knots[(ad.knots > a) & (ad.knots <= b)]
        if inside.size:
            return float(inside[0])
    if not ad.continuous_kappa_s:
        return 0.5 * (a + b)
    from scipy.optimize import brentq

    g = lambda tv: float(np.asarray(f(np.array([tv])))[0])
    try:
        return float(brentq(g, a, b, xtol=1e-14 * max(1.0, abs(b)), maxiter=200))
    except ValueError:
        return 0.5 * (a + b)


# --------------------------------------------------------------------------------------------------------------
# Table 1
# --------------------------------------------------------------------------------------------------------------


def table1_curves() -> dict:
    r"""The curves of the paper's Table 1 in their own parametric forms, with their LCG slopes.

    Returns
    -------
    dict
        name -> ``((x(t), y(t), t), t_range, slope)``:

        - ``"nielsen"``: :math:`(\mathrm{Ci}\,t, \mathrm{Si}\,t)`, :math:`\kappa = t`, slope 0;
        - ``"log_spiral"``: :math:`e^{t/5}(\cos t, \sin t)`, slope 1;
        - ``"circle_involute"``: :math:`(\cos t + t\sin t, \sin t - t\cos t)`, :math:`\rho = t`, slope 2;
        - ``"clothoid"``: :math:`(C(t), S(t))` (Fresnel integrals), :math:`\kappa = \pi t`, slope -1;
        - ``"circle"``: :math:`(\cos t, \sin t)`, slope :math:`\pm\infty` (reported as ``inf``).
    """
    import sympy as sp

    t = sp.Symbol("t")
    a = sp.Rational(1, 5)
    return {
        "nielsen": ((sp.Ci(t), sp.Si(t), t), (0.5, 3.0), 0.0),
        "log_spiral": ((sp.exp(a * t) * sp.cos(t), sp.exp(a * t) * sp.sin(t), t), (0.0, 6.0), 1.0),
        "circle_involute": ((sp.cos(t) + t * sp.sin(t), sp.sin(t) - t * sp.cos(t), t), (0.5, 6.0), 2.0),
        "clothoid": ((sp.fresnelc(t), sp.fresnels(t), t), (0.2, 1.5), -1.0),
        "circle": ((sp.cos(t), sp.sin(t), t), (0.0, 3.0), math.inf),
    }
