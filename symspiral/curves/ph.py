r"""Planar cubic Pythagorean-hodograph (PH) curves controlled by three points.

A cubic PH curve has the hodograph of Katayama, Yoshida and Saito, "Interactive Generation of Cubic
Pythagorean Hodograph Curves", eqs. (1)-(3):

.. math::

    Q'(t) = x'(t)\,T + y'(t)\,M, \qquad x' = u^2 - v^2, \quad y' = 2uv,

    u(t) = u_0(1-t) + u_1 t, \qquad v(t) = v_0(1-t) + v_1 t, \qquad 0 \le t \le 1,

so that :math:`|Q'| = \sigma = u^2 + v^2` is a polynomial, the arclength is a polynomial and the offsets are
rational.  Here ``T`` is the unit tangent at the start and ``M`` is ``T`` turned by +90 degrees (the left
normal).  The paper writes :math:`Q = P_0 + x\,T - y\,N`; with ``N`` the left normal this is the same curve with
``M = -N`` -- the OCR text of eq. (1) shows :math:`x', y'` where the curve needs their integrals ``x, y``.

Throughout, :math:`v_0 = 0`, which makes ``T`` the start tangent (paper, sec. 3); every cubic PH curve can be
written this way by a rotation of the frame.

Sign conventions: curvature is positive when the curve turns left (counter-clockwise); the radius of
curvature carries the same sign; ``offset(d)`` with ``d > 0`` moves to the left of the direction of travel.

All formulas are derived once with sympy in :func:`derivation` (lazily, on first use) and turned into numpy
functions; nothing from the paper is typed in.  Where the derivation and the OCR text differ, the derivation
is used and the docstring says so.

Examples
--------
>>> from symspiral.curves.ph import PHCubic
>>> c = PHCubic.from_points((0, 0), (1, 1), (2, 0))
>>> bool(abs(c.position(0.5)[0] - 1.0) < 1e-12)        # symmetric configuration
True
>>> [round(float(a), 12) for a in c.tangent_intersection]
[1.0, 1.0]
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Sequence

import numpy as np

from symspiral.errors import InputError
from symspiral.curves.bernstein import bernstein_coefficients, bernstein_eval as _bernstein_eval
from symspiral.curves.ph_common import PHOffset, as_point as _point, exact_rational as _exact, is_zero as _is_zero
from symspiral.curves.queries import GeometryQueries

__all__ = [
    "PHCubic", "PHOffset", "derivation", "lcg_slope_expression", "lcg_slope_derivative_in_slope",
    "bernstein_coefficients",
]


# --------------------------------------------------------------------------------------------------------------
# Symbolic derivation (sympy, imported lazily)
# --------------------------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def derivation() -> SimpleNamespace:
    r"""Derive, with sympy, every formula this module uses.

    Returns a namespace of sympy expressions in ``t, u0, v0, u1, v1`` (and ``tau, k, h, r, d`` where
    noted), all in the local frame (``x`` along ``T``, ``y`` along the left normal ``M``):

    ``u, v, xp, yp``
        eqs. (2)-(3).
    ``x, y``
        :math:`\int_0^t x', \int_0^t y'` (the curve of eq. (1), corrected).
    ``ctrl``
        the four Bezier control points ``[(X_i, Y_i)]`` -- the Bernstein coefficients of ``x, y``
        (eqs. (5)-(7); they agree with the paper once ``-N`` is read as ``M``).
    ``sigma, arclength``
        the parametric speed :math:`\sigma = u^2+v^2` and :math:`s(t) = \int_0^t \sigma`.
    ``kappa``
        the signed curvature, from the generic :math:`\det(Q', Q'')/|Q'|^3` and simplified to
        :math:`2(u v' - u' v)/\sigma^2`.  The paper's eq. (12) has the opposite sign because its ``y`` is
        measured along ``-N``; with our left normal the derived sign is positive for left turns.
    ``k_len, h_len``
        with :math:`v_0 = 0`, :math:`v_1 = u_1\tau`, :math:`\tau = \tan(\theta/2)`: the distances
        :math:`|P_0V|` and :math:`|VP_3|` from the control points (eq. (9), which they reproduce).
    ``quadratic``
        coefficients ``(a, b, c)`` of :math:`a r^2 + b r + c = 0` for the ratio :math:`r = u_1/u_0`, obtained by
        eliminating the scale from :math:`h\,\hat k(r) = k\,\hat h(r)`, with :math:`\hat k = k/u_0^2`.
    ``offset_num, offset_den``
        degree-5 Bernstein coefficients of the homogeneous offset :math:`(\sigma Q + d\,J Q', \sigma)`,
        :math:`J` = rotation by +90 degrees (eq. (4), moved to the left normal).
    ``lcg_slope``
        the pointwise slope of the logarithmic curvature graph (see :func:`lcg_slope_expression`).
    """
    import sympy as sp

    t, u0, v0, u1, v1 = sp.symbols("t u0 v0 u1 v1", real=True)
    tau, k, h, r, d = sp.symbols("tau k h r d", real=True)
    u = u0 * (1 - t) + u1 * t
    v = v0 * (1 - t) + v1 * t
    xp = u**2 - v**2
    yp = 2 * u * v
    x = sp.integrate(xp, (t, 0, t))
    y = sp.integrate(yp, (t, 0, t))
    ctrl = list(zip(bernstein_coefficients(x, t, 3), bernstein_coefficients(y, t, 3)))

    # Pythagorean property: |Q'|^2 is the square of sigma.
    sigma = sp.expand(u**2 + v**2)
    assert sp.expand(xp**2 + yp**2 - sigma**2) == 0
    arclength = sp.expand(sp.integrate(sigma, (t, 0, t)))

    # Curvature from the generic formula, then simplified.
    xpp, ypp = sp.diff(xp, t), sp.diff(yp, t)
    kappa_generic = (xp * ypp - yp * xpp) / sigma**3
    kappa = 2 * (u * sp.diff(v, t) - sp.diff(u, t) * v) / sigma**2
    assert _is_zero(kappa_generic - kappa)

    # Tangent lengths of the control polygon with v0 = 0 and v1 = u1 tan(theta/2).
    sub = {v0: 0, v1: u1 * tau}
    P = [sp.Matrix([sp.expand(X.subs(sub)), sp.expand(Y.subs(sub))]) for X, Y in ctrl]
    # V lies on the x axis (line P0P1) and on the line P2P3.
    lam = sp.Symbol("lam")
    lam_v = sp.solve(sp.Eq((P[2] + lam * (P[3] - P[2]))[1], 0), lam)[0]
    Vx = sp.cancel((P[2] + lam_v * (P[3] - P[2]))[0])
    e_end = sp.Matrix([1 - tau**2, 2 * tau]) / (1 + tau**2)  # (cos theta, sin theta)
    k_len = sp.factor(Vx)
    h_len = sp.factor(sp.cancel(((P[3] - sp.Matrix([Vx, 0])).T * e_end)[0]))
    # The end point really is V + h e_end (no component across the end tangent):
    across = ((P[3] - sp.Matrix([Vx, 0])).T * sp.Matrix([-e_end[1], e_end[0]]))[0]
    assert _is_zero(across)

    # Eliminate the scale: k, h are quadratic forms in (u0, u1); set u1 = r u0 and divide by u0^2.
    k_hat = sp.expand(k_len.subs(u1, r * u0) / u0**2)
    h_hat = sp.expand(h_len.subs(u1, r * u0) / u0**2)
    quad = sp.Poly(sp.expand(k * h_hat - h * k_hat), r)
    quadratic = tuple(sp.factor(quad.coeff_monomial(r**j)) for j in (2, 1, 0))

    # Homogeneous offset in Bernstein form of degree 5.
    num_x = sp.expand(sigma * x - d * yp)
    num_y = sp.expand(sigma * y + d * xp)
    offset_num = list(zip(bernstein_coefficients(num_x, t, 5), bernstein_coefficients(num_y, t, 5)))
    offset_den = bernstein_coefficients(sigma, t, 5)

    return SimpleNamespace(
        t=t, u0=u0, v0=v0, u1=u1, v1=v1, tau=tau, k=k, h=h, r=r, d=d,
        u=u, v=v, xp=xp, yp=yp, x=x, y=y, ctrl=ctrl, sigma=sigma, arclength=arclength,
        kappa=kappa, k_len=k_len, h_len=h_len, k_hat=k_hat, h_hat=h_hat, quadratic=quadratic,
        offset_num=offset_num, offset_den=offset_den, lcg_slope=lcg_slope_expression(),
    )


@functools.lru_cache(maxsize=None)
def lcg_slope_expression():
    r"""Closed-form pointwise slope of the logarithmic curvature graph (LCG) of a cubic PH curve.

    The LCG plots :math:`X = \log|\rho|` against :math:`Y = \log|\rho\, ds/d\rho|` (paper, sec. 4, eqs.
    (10)-(11)).  For a curve with curvature :math:`\kappa(t)` and speed :math:`s'(t)`, its slope is

    .. math::  \frac{dY}{dX} = \frac{\kappa\,\kappa_{ss}}{\kappa_s^2} - 1,

    and for the PH cubic sympy reduces it to

    .. math::

        \frac{dY}{dX} = \frac34 - \frac{(u_0 v_1 - u_1 v_0)^2}{\sigma'(t)^2}, \qquad
        \sigma'(t) = 2\,(u u' + v v').

    So the slope never exceeds 3/4 and tends to 3/4 away from the curvature extremum
    (:math:`\sigma' = 0`, where it tends to :math:`-\infty`).  Writing ``g`` for the slope, sympy also gives

    .. math::  \frac{dg}{dX} = \frac{(3 - 4g)(1 - g)}{2},

    an equation in ``g`` alone: the slope changes quickly where it is far below 3/4 and its change vanishes as it
    approaches 3/4.  This is the paper's remark "the LCG is nearer a straight line as the slope nears 0.75": a
    straight LCG (a log-aesthetic curve) needs ``dg/dX = 0``, which a PH cubic reaches only in the limit
    ``g -> 3/4``.  (Every cubic PH curve is an arc of Tschirnhausen's cubic, so all their LCGs are pieces of one
    curve, shifted.)

    Returns
    -------
    sympy.Expr
        The slope in terms of ``t, u0, v0, u1, v1`` (the symbols of :func:`derivation`).
    """
    import sympy as sp

    t, u0, v0, u1, v1 = sp.symbols("t u0 v0 u1 v1", real=True)
    u = u0 * (1 - t) + u1 * t
    v = v0 * (1 - t) + v1 * t
    sigma = u**2 + v**2
    kappa = 2 * (u * sp.diff(v, t) - sp.diff(u, t) * v) / sigma**2
    # Derivatives with respect to arclength: d/ds = (1/sigma) d/dt.
    k_s = sp.diff(kappa, t) / sigma
    k_ss = sp.diff(k_s, t) / sigma
    generic = sp.together(kappa * k_ss / k_s**2 - 1)
    dsigma = sp.diff(sigma, t)
    closed = sp.Rational(3, 4) - (u0 * v1 - u1 * v0) ** 2 / dsigma**2
    assert _is_zero(generic - closed)
    return closed


def lcg_slope_derivative_in_slope():
    r"""Return ``(g, dg/dX)`` with ``dg/dX`` expressed through ``g`` alone (sympy), see :func:`lcg_slope_expression`."""
    import sympy as sp

    t, u0, v0, u1, v1 = sp.symbols("t u0 v0 u1 v1", real=True)
    g = lcg_slope_expression()
    sigma = (u0 * (1 - t) + u1 * t) ** 2 + (v0 * (1 - t) + v1 * t) ** 2
    kappa = 2 * (u0 * v1 - u1 * v0) / sigma**2
    X = sp.log(1 / kappa)  # for kappa > 0; the sign does not change d/dt of log|rho|
    dg_dX = sp.diff(g, t) / sp.diff(X, t)
    G = sp.Symbol("g")
    target = (3 - 4 * G) * (1 - G) / 2
    assert _is_zero(dg_dX - target.subs(G, g))
    return G, target


@functools.lru_cache(maxsize=None)
def _kernels() -> SimpleNamespace:
    """Numpy functions lambdified from :func:`derivation` with ``v0 = 0``."""
    import sympy as sp

    D = derivation()
    args = (D.u0, D.u1, D.v1)
    z = {D.v0: 0}

    def lam(expr, extra=()):
        return sp.lambdify(args + tuple(extra), sp.sympify(expr, strict=True).subs(z), modules="numpy")

    ctrl = [lam(sp.Matrix(D.ctrl).T)]
    a, b, c = D.quadratic
    return SimpleNamespace(
        ctrl=ctrl[0],
        arclength=lam(D.arclength, (D.t,)),
        sigma=lam(D.sigma, (D.t,)),
        kappa=lam(D.kappa, (D.t,)),
        lcg_slope=lam(D.lcg_slope, (D.t,)),
        k_hat=sp.lambdify((D.r, D.tau), D.k_hat, "numpy"),
        quadratic=sp.lambdify((D.tau, D.k, D.h), [a, b, c], "numpy"),
        offset_num=lam(sp.Matrix(D.offset_num).T, (D.d,)),
        offset_den=lam(sp.Matrix([D.offset_den]), ()),
    )


# --------------------------------------------------------------------------------------------------------------
# Small numeric helpers
# --------------------------------------------------------------------------------------------------------------


def _rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _solve_ratio(tau: float, k: float, h: float) -> float:
    r"""The admissible root :math:`r = u_1/u_0 > 0` of the quadratic of :func:`derivation` (see ``from_points``)."""
    a, b, c = (float(q) for q in _kernels().quadratic(tau, k, h))
    disc = b * b - 4 * a * c
    # a > 0 > c, so disc > b^2 >= 0 and the roots have opposite signs; take the positive one in the
    # cancellation-free form.
    sq = math.sqrt(disc)
    return (-b + sq) / (2 * a) if b <= 0 else (2 * c) / (-b - sq)


# --------------------------------------------------------------------------------------------------------------
# The curve
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PHCubic(GeometryQueries):
    r"""A planar cubic PH curve :math:`Q(t) = P_0 + x(t)\,T + y(t)\,M`, :math:`t \in [0, 1]`, with :math:`v_0 = 0`.

    Parameters
    ----------
    p0 : tuple of float
        The start point :math:`P_0`.
    heading0 : float
        Angle (radians) of the start tangent ``T``; ``M`` is ``T`` turned by +90 degrees.
    u0, u1, v1 : float
        Coefficients of eq. (3) with :math:`v_0 = 0`; ``u0 > 0``.  ``v1 > 0`` turns left, ``v1 < 0`` right.

    Notes
    -----
    Build one with :meth:`from_points` (the paper's three-point construction, sec. 3), :meth:`from_tangents` or
    :meth:`from_control_points`.  The control points are, derived in :func:`derivation` (eqs. (5)-(7)),

    .. math::

        P_1 = P_0 + \tfrac13 u_0^2 T,\quad
        P_2 = P_1 + \tfrac13 (u_0 u_1 T + u_0 v_1 M),\quad
        P_3 = P_2 + \tfrac13 \big((u_1^2 - v_1^2) T + 2 u_1 v_1 M\big).
    """

    p0: tuple[float, float]
    heading0: float
    u0: float
    u1: float
    v1: float

    def __post_init__(self) -> None:
        vals = (*self.p0, self.heading0, self.u0, self.u1, self.v1)
        if not all(math.isfinite(float(q)) for q in vals):
            raise InputError(f"PHCubic parameters must be finite, got {vals}")
        if not self.u0 > 0:
            raise InputError(f"u0 must be positive (u0 = 0 gives a cusp at P0), got {self.u0}")
        if self.u1 == 0 and self.v1 == 0:
            raise InputError("u1 = v1 = 0 gives a cusp at P3")

    # ---------------------------------------------------------------------------- constructors

    @classmethod
    def from_points(cls, P0: Sequence[float], V: Sequence[float], P3: Sequence[float],
                    *, angle_tol: float = 1e-12) -> "PHCubic":
        r"""The cubic PH curve from ``P0`` to ``P3`` whose end tangents meet at ``V`` (paper, sec. 3).

        With :math:`k = |P_0V|`, :math:`h = |VP_3|`, the signed turning angle :math:`\theta` from
        :math:`V - P_0` to :math:`P_3 - V`, :math:`\tau = \tan(\theta/2)`, :math:`c = 1 + \tau^2` and
        :math:`v_0 = 0`, :math:`v_1 = u_1\tau` (eq. (8)), eq. (9) reads (derived, :func:`derivation`)

        .. math::  6k = u_0 (2u_0 + c\,u_1), \qquad 6h = c\,u_1 (u_0 + 2u_1).

        Both sides are quadratic forms in :math:`(u_0, u_1)`; with :math:`r = u_1/u_0` their ratio gives one
        quadratic

        .. math::  2kc\,r^2 + c(k - h)\,r - 2h = 0,

        after which :math:`u_0 = \sqrt{6k/(2 + c r)}`, :math:`u_1 = r u_0`, :math:`v_1 = u_1\tau`.

        **Why the root is unique.**  The product of the roots is :math:`-h/(kc) < 0`, so there is exactly one
        positive root.  Only a positive ``r`` is admissible: with :math:`u_0 > 0` (the sign of ``(u, v)`` is
        free, the hodograph is quadratic in it), ``r > 0`` keeps :math:`u(t) > 0` on [0, 1], so
        :math:`w = u + iv` stays in the right half-plane and the tangent direction :math:`2\arg w` turns
        monotonically (curvature :math:`2u_0v_1/\sigma^2` of one sign) by exactly :math:`\theta`, as the tangent
        triangle :math:`P_0VP_3` demands.  The negative root also satisfies eq. (9) when :math:`c < 4`, but then
        ``u`` vanishes inside (0, 1), the tangent passes through the normal of ``T`` and turns by
        :math:`\theta \mp 2\pi`: the curve leaves the triangle and loops the other way round.

        Parameters
        ----------
        P0, V, P3 : array_like, shape (2,)
            Start point, tangent-intersection point, end point.  ``V`` on the left of the chord
            :math:`P_0P_3` gives a right turn, on the right a left turn; both are handled.
        angle_tol : float
            ``|sin(theta)|`` below this counts as collinear.

        Raises
        ------
        InputError
            ``V`` coinciding with an end point, ``V`` collinear with ``P0`` and ``P3`` (between them: no turning;
            outside: ``V`` behind an end point, turning angle pi), or a turning angle of pi or more.
        """
        P0 = _point(P0, "P0")
        V = _point(V, "V")
        P3 = _point(P3, "P3")
        k = float(np.hypot(*(V - P0)))
        h = float(np.hypot(*(P3 - V)))
        scale = max(k, h, float(np.hypot(*(P3 - P0))), 1e-300)
        if k <= 1e-15 * scale:
            raise InputError("V coincides with P0: move V away from P0 along the wanted start tangent")
        if h <= 1e-15 * scale:
            raise InputError("V coincides with P3: move V away from P3 along the wanted end tangent")
        T = (V - P0) / k
        e = (P3 - V) / h
        sin_t, cos_t = _cross(T, e), float(T @ e)
        if abs(sin_t) <= angle_tol:
            if cos_t > 0:
                raise InputError(
                    "V is collinear with P0 and P3 (on the segment P0P3): the tangents do not turn, so there is "
                    "no tangent intersection; move V off the line P0P3")
            where = "behind P0" if float((V - P0) @ (P3 - P0)) < 0 else "beyond P3"
            raise InputError(
                f"V is collinear with P0 and P3 and lies {where} (V behind an end point): the tangent would turn "
                "by pi, and a cubic PH curve in a tangent triangle turns by less than pi; move V off the line P0P3")
        theta = math.atan2(sin_t, cos_t)
        if abs(theta) >= math.pi:
            raise InputError("turning angle is pi or more: no cubic PH curve fits the tangent triangle")
        tau = math.tan(theta / 2)
        r = _solve_ratio(tau, k, h)
        u0 = math.sqrt(k / float(_kernels().k_hat(r, tau)))
        u1 = r * u0
        return cls((float(P0[0]), float(P0[1])), math.atan2(T[1], T[0]), u0, u1, u1 * tau)

    @classmethod
    def from_tangents(cls, P0: Sequence[float], d0: Sequence[float], P3: Sequence[float],
                      d3: Sequence[float], *, angle_tol: float = 1e-12) -> "PHCubic":
        """The cubic PH curve from ``P0`` (leaving along ``d0``) to ``P3`` (arriving along ``d3``).

        ``V`` is the intersection of the tangent lines; it must lie ahead of ``P0`` along ``d0`` and behind
        ``P3`` along ``d3``, and the turning angle from ``d0`` to ``d3`` must be below pi.  Then this is
        :meth:`from_points` ``(P0, V, P3)``.

        Raises
        ------
        InputError
            Parallel tangents (turning 0 or pi) or ``V`` behind an end point, with the end named.
        """
        P0 = _point(P0, "P0")
        P3 = _point(P3, "P3")
        a = _point(d0, "d0")
        b = _point(d3, "d3")
        if not (np.hypot(*a) > 0 and np.hypot(*b) > 0):
            raise InputError("tangent directions must be non-zero")
        a = a / np.hypot(*a)
        b = b / np.hypot(*b)
        det = _cross(a, b)
        if abs(det) <= angle_tol:
            raise InputError("the end tangents are parallel (turning angle 0 or pi): no tangent intersection")
        w = P3 - P0
        alpha = _cross(w, b) / det  # V = P0 + alpha a = P3 - beta b
        beta = _cross(a, w) / det
        if alpha <= 0:
            raise InputError(f"V lies behind P0 (at {alpha:.3g} along the start tangent): reverse d0 or move P3")
        if beta <= 0:
            raise InputError(f"V lies behind P3 (at {-beta:.3g} along the end tangent): reverse d3 or move P0")
        return cls.from_points(P0, P0 + alpha * a, P3, angle_tol=angle_tol)

    @classmethod
    def from_control_points(cls, *points, rtol: float = 1e-9) -> "PHCubic":
        r"""The PH cubic with the given Bezier control polygon, if the polygon is one (paper, eq. (13)).

        A cubic Bezier curve is PH exactly when its legs :math:`\Delta P_i = P_{i+1} - P_i` satisfy

        .. math::  |\Delta P_1|^2 = |\Delta P_0|\,|\Delta P_2|, \qquad
                   \angle(\Delta P_0, \Delta P_1) = \angle(\Delta P_1, \Delta P_2),

        the second read as *signed* turning angles: with :math:`\Delta P_0 = w_0^2/3`,
        :math:`\Delta P_1 = w_0 w_1/3`, :math:`\Delta P_2 = w_1^2/3` (complex :math:`w = u + iv`) both turns equal
        :math:`\arg(w_1/w_0)`.  The paper's unsigned angles at P1 and P2 would also accept a zig-zag polygon,
        which is not PH.

        Parameters
        ----------
        *points
            Either one (4, 2) array or four 2-vectors ``P0, P1, P2, P3``.
        rtol : float
            Relative tolerance of both tests (lengths relative to :math:`|\Delta P_1|^2`, angles in radians),
            on top of the rounding noise of the leg vectors (16 ulp of the polygon's extent).

        Raises
        ------
        InputError
            Naming the condition of eq. (13) that fails and by how much, or a degenerate first leg.
        """
        P = np.asarray(points[0] if len(points) == 1 else points, dtype=float)
        if P.shape != (4, 2) or not np.all(np.isfinite(P)):
            raise InputError(f"need four finite control points as a (4, 2) array, got shape {P.shape}")
        d = np.diff(P, axis=0)
        L = np.hypot(d[:, 0], d[:, 1])
        if L[0] == 0 or L[2] == 0:
            raise InputError("a PH cubic with v0 = 0 needs P1 != P0 and P3 != P2 (a zero end leg is a cusp)")
        # Rounding in the differences of world coordinates: eps * scale per leg component.
        noise = 16 * np.finfo(float).eps * float(np.max(np.abs(P - P[0])))
        lhs, rhs = L[1] ** 2, L[0] * L[2]
        if abs(lhs - rhs) > rtol * max(lhs, rhs) + noise * float(np.sum(L)):
            raise InputError(
                f"eq. (13), length condition |dP1|^2 = |dP0| |dP2| fails: {lhs:.6g} != {rhs:.6g}; "
                "this polygon is not the control polygon of a PH cubic")
        turn1 = math.atan2(_cross(d[0], d[1]), float(d[0] @ d[1]))
        turn2 = math.atan2(_cross(d[1], d[2]), float(d[1] @ d[2]))
        if abs(turn1 - turn2) > rtol * max(1.0, abs(turn1)) + noise * float(np.sum(1 / np.maximum(L, 1e-300))):
            raise InputError(
                f"eq. (13), angle condition fails: the polygon turns by {turn1:.6g} rad at P1 and {turn2:.6g} rad "
                "at P2 (they must be equal, in the same direction); this polygon is not the control polygon of a "
                "PH cubic")
        heading0 = math.atan2(d[0, 1], d[0, 0])
        u0 = math.sqrt(3 * L[0])
        # w1 = 3 dP1 / w0 in the local frame (w0 = u0 real).
        local = _rot(-heading0) @ d[1]
        u1, v1 = 3 * local[0] / u0, 3 * local[1] / u0
        return cls((float(P[0, 0]), float(P[0, 1])), heading0, u0, float(u1), float(v1))

    # ---------------------------------------------------------------------------- geometry

    @property
    def frame(self) -> np.ndarray:
        """The (2, 2) matrix with columns ``T`` (start tangent) and ``M`` (left normal)."""
        return _rot(self.heading0)

    def _to_world(self, local: np.ndarray) -> np.ndarray:
        return np.asarray(self.p0) + local @ self.frame.T

    @property
    def control_points(self) -> np.ndarray:
        """The (4, 2) Bezier control points (eqs. (5)-(7), derived)."""
        local = np.asarray(_kernels().ctrl(self.u0, self.u1, self.v1), dtype=float).reshape(2, 4).T
        return self._to_world(local)

    def hodograph(self, t) -> np.ndarray:
        r"""The derivative :math:`Q'(t) = (u^2 - v^2)\,T + 2uv\,M`, shape ``t.shape + (2,)`` (eq. (2))."""
        t = np.asarray(t, dtype=float)
        u = self.u0 * (1 - t) + self.u1 * t
        v = self.v1 * t
        local = np.stack([u * u - v * v, 2 * u * v], axis=-1)
        return local @ self.frame.T

    @property
    def hodograph_control_points(self) -> np.ndarray:
        """The (3, 2) Bernstein coefficients of the hodograph, ``3 (P_{i+1} - P_i)``."""
        return 3 * np.diff(self.control_points, axis=0)

    def position(self, t) -> np.ndarray:
        """Points :math:`Q(t)`, shape ``t.shape + (2,)``, by de Casteljau on :attr:`control_points`."""
        return _bernstein_eval(self.control_points, t)

    def tangent_angle(self, t) -> np.ndarray:
        r"""Tangent angle :math:`\theta_0 + 2\arg(u + iv)`, continuous on [0, 1] (v = v_1 t keeps one sign)."""
        t = np.asarray(t, dtype=float)
        return self.heading0 + 2.0 * np.arctan2(self.v1 * t, self.u0 * (1 - t) + self.u1 * t)

    def speed(self, t) -> np.ndarray:
        r""":math:`|Q'(t)| = \sigma(t) = u^2 + v^2` (a polynomial -- the Pythagorean property)."""
        return np.asarray(_kernels().sigma(self.u0, self.u1, self.v1, np.asarray(t, dtype=float)), dtype=float)

    def arclength(self, t=1.0) -> np.ndarray:
        r"""Exact arclength :math:`s(t) = \int_0^t \sigma`, a cubic polynomial in ``t`` (sec. 2.1)."""
        t = np.asarray(t, dtype=float)
        return np.asarray(_kernels().arclength(self.u0, self.u1, self.v1, t), dtype=float) + 0 * t

    @property
    def length(self) -> float:
        """Total arclength ``s(1)``."""
        return float(self.arclength(1.0))

    def parameter_at_arclength(self, s, *, tol: float = 1e-14, max_iter: int = 60) -> np.ndarray:
        """Invert the (strictly increasing) arclength polynomial: ``t`` with ``s(t) = s``.

        Safeguarded Newton (bisection fallback) to ``|dt| <= tol``.
        """
        s = np.asarray(s, dtype=float)
        L = self.length
        if np.any((s < -tol * L) | (s > L * (1 + tol))):
            raise InputError(f"arclength outside [0, {L}]")
        from symspiral.numeric.roots import invert_increasing

        return invert_increasing(self.arclength, self.speed, s, np.clip(s / L, 0, 1), tol=tol, max_iter=max_iter)

    def curvature(self, t) -> np.ndarray:
        r"""Signed curvature :math:`\kappa = 2(u v' - u' v)/\sigma^2 = 2u_0v_1/\sigma^2` (eq. (12), sign for ``M``).

        Positive when turning left.  With :math:`v_0 = 0` the numerator is the constant :math:`2u_0v_1`, so a PH
        cubic never inflects.
        """
        t = np.asarray(t, dtype=float)
        return np.asarray(_kernels().kappa(self.u0, self.u1, self.v1, t), dtype=float) + 0 * t

    def lcg_slope(self, t) -> np.ndarray:
        r"""Pointwise LCG slope :math:`3/4 - u_0^2 v_1^2/\sigma'(t)^2` (see :func:`lcg_slope_expression`)."""
        t = np.asarray(t, dtype=float)
        with np.errstate(divide="ignore"):
            return np.asarray(_kernels().lcg_slope(self.u0, self.u1, self.v1, t), dtype=float) + 0 * t

    @property
    def curvature_extremum(self) -> float:
        r"""The parameter :math:`t^*` where :math:`\sigma' = 0`, i.e. :math:`|\kappa|` is largest.

        :math:`t^* = u_0(u_0 - u_1)/((u_1 - u_0)^2 + v_1^2)`; it may lie outside [0, 1], in which case the
        curvature is monotone on the curve and its LCG is one branch.
        """
        a = (self.u1 - self.u0) ** 2 + self.v1**2
        return self.u0 * (self.u0 - self.u1) / a

    @property
    def turning_angle(self) -> float:
        r"""Total signed turn of the tangent, :math:`2\arg(u_1 + i v_1)`, in (-2 pi, 2 pi)."""
        return 2 * math.atan2(self.v1, self.u1)

    @property
    def tangent_intersection(self) -> np.ndarray:
        """The point ``V`` where the end tangents meet (the ``V`` of :meth:`from_points`), shape (2,).

        Raises
        ------
        InputError
            If the curve does not turn, turns by pi or more, or the tangents meet behind an end point -- then
            there is no tangent triangle.
        """
        P = self.control_points
        if abs(self.turning_angle) >= math.pi:
            raise InputError(f"the curve turns by {self.turning_angle:.6g} rad (pi or more): no tangent triangle")
        a, b = P[1] - P[0], P[3] - P[2]
        det = _cross(a, b)
        if det == 0:
            raise InputError("the end tangents are parallel: no tangent intersection")
        w = P[3] - P[0]
        alpha, beta = _cross(w, b) / det, _cross(a, w) / det
        if alpha <= 0 or beta <= 0:
            raise InputError("the end tangents meet behind an end point")
        return P[0] + alpha * a

    def offset(self, d: float) -> "PHOffset":
        r"""The offset at signed distance ``d`` (positive to the left) as an exact rational curve (eq. (4)).

        .. math::  Q_d(t) = Q(t) + d\,\frac{J\,Q'(t)}{\sigma(t)},

        ``J`` the rotation by +90 degrees.  Multiplying by :math:`\sigma` gives a degree-5 polynomial numerator
        over the quadratic :math:`\sigma`, both written in degree-5 Bernstein form.  (The paper's eq. (4)
        offsets to the right of its ``(x, y)`` frame; here the side is fixed by the sign of ``d``.)
        """
        K = _kernels()
        num = np.asarray(K.offset_num(self.u0, self.u1, self.v1, float(d)), dtype=float).reshape(2, 6).T
        den = np.asarray(K.offset_den(self.u0, self.u1, self.v1), dtype=float).reshape(6)
        # Place: homogeneous points (w X, w Y, w) with X = P0 + R local.
        hom_xy = num @ self.frame.T + den[:, None] * np.asarray(self.p0)
        return PHOffset(base=self, distance=float(d), weights=den, weighted_points=hom_xy)

    def sample(self, n: int = 101) -> np.ndarray:
        """``n`` points at uniform parameter values, shape (n, 2)."""
        return self.position(np.linspace(0.0, 1.0, n))

    def monotone_numerator(self) -> list:
        r"""Exact rational Bernstein coefficients on [0, 1] of the numerator :math:`M = N'\sigma - 2N\sigma'` of
        :math:`d\kappa/dt = 2M/\sigma^3` (degree 1 here; ``certify_monotone`` decides its sign)."""
        import sympy as sp

        D = derivation()
        sub = {D.u0: _exact(self.u0), D.u1: _exact(self.u1), D.v0: 0, D.v1: _exact(self.v1)}
        sigma = D.sigma.subs(sub)
        num = sp.expand(2 * (D.u * sp.diff(D.v, D.t) - sp.diff(D.u, D.t) * D.v).subs(sub))
        M = sp.expand(sp.diff(num, D.t) * sigma - 2 * num * sp.diff(sigma, D.t))
        deg = max(sp.Poly(M, D.t).degree(), 0)
        return bernstein_coefficients(M, D.t, deg)


# --------------------------------------------------------------------------------------------------------------
# PH quintics live in symspiral.curves.ph_quintic; their names are offered here too (loaded on first use).
# --------------------------------------------------------------------------------------------------------------

_QUINTIC_NAMES = (
    "PHQuintic", "HermiteSolution", "PHQuinticSpline", "ph_quintic_spline", "SpiralPair", "spiral_segment",
    "spiral_pair", "certify_monotone", "monotone_numerator", "quintic_derivation",
)


def __getattr__(name: str):
    if name in _QUINTIC_NAMES:
        from symspiral.curves import ph_quintic

        return getattr(ph_quintic, name)
    raise AttributeError(f"module 'symspiral.curves.ph' has no attribute {name!r}")
