r"""G1 Hermite clothoids: the clothoid from one point and tangent to another, on arrays (no sympy).

The method is Bertolazzi and Frego's ("G1 fitting with clothoids", Math. Methods Appl. Sci. 38,
2015): three equations in the arclength and the two curvature coefficients reduce to one scalar
equation in one unknown.  Derivation (the one used here):

Put the chord from p_0 to p_1 on the x-axis: length r, direction φ; the end tangents relative to it
are φ_0 = θ_0 − φ, φ_1 = θ_1 − φ, each reduced to (−π, π].  A clothoid of length L through both
points, parametrized by t ∈ [0, 1] (s = L t), has the heading

.. math::  \vartheta(t) = \varphi_0 + B t + A t^2, \qquad B = L\kappa_0, \quad A = L^2\kappa'/2 .

The end tangent gives A + B = δ := φ_1 − φ_0, so B = δ − A; the end point gives
L ∫_0^1 (cos ϑ, sin ϑ) dt = (r, 0).  With the generalized Fresnel integrals
X(a, b, c) + i Y(a, b, c) = ∫_0^1 exp(i(a t²/2 + b t + c)) dt, the y-equation is the scalar equation

.. math::  g(A) = Y(2A,\ \delta - A,\ \varphi_0) = \int_0^1 \sin\bigl(\varphi_0 + \delta t - A t(1-t)\bigr)\,dt = 0,

and then L = r / X(2A, δ − A, φ_0) (which must be positive), κ_0 = (δ − A)/L, κ_1 = (δ + A)/L.

g has infinitely many roots (the clothoid may wind any number of times); the minimal clothoid is the
root of least |A| with X > 0.  Its bracket, derived: g(0) = (cos φ_0 − cos φ_1)/δ
= 2 sin(σ/2) sin(δ/2)/δ with σ = φ_0 + φ_1, which has the sign of σ for |σ| < 2π, |δ| < 2π; and
replacing sin by its argument (small angles) gives g(A) ≈ σ/2 − A/6, whose root A = 3σ is
Bertolazzi–Frego's guess.  On a 118×118 grid of (φ_0, φ_1) over (−π, π)², 200 samples of g along
(0, 3σ] each (tests/test_clothoid_g1.py repeats a coarser check), g changes sign exactly once in
(0, 3σ] and never beyond the minimal root: so the minimal root is bracketed by 0 and 3σ, and a
safeguarded Newton (bisection where a Newton step leaves the bracket) in that bracket converges to
it from the guess 3σ.  σ = 0 is the circular arc (A = 0).

The integrals are Gauss–Legendre sums: on the bracket |A| ≤ 6π and |δ| < 2π, so the heading varies
by at most about 11 rad over [0, 1] and 40 nodes integrate it to rounding.
"""

from __future__ import annotations

import numpy as np

__all__ = ["g1_clothoid", "G1Clothoid"]

_X, _W = np.polynomial.legendre.leggauss(40)
_T = 0.5 * (_X + 1.0)
_WT = 0.5 * _W
_Q = _T * (_T - 1.0)  # ∂ϑ/∂A = t² − t


def _wrap(a):
    """Angles reduced to (−π, π]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


class G1Clothoid(tuple):
    """``(kappa0, kappa1, length, dtheta)`` arrays: end curvatures, arclength and turning θ_1 − θ_0
    (in (−2π, 2π)) of the minimal clothoids."""

    __slots__ = ()

    def __new__(cls, kappa0, kappa1, length, dtheta):
        return super().__new__(cls, (kappa0, kappa1, length, dtheta))

    kappa0 = property(lambda self: self[0])
    kappa1 = property(lambda self: self[1])
    length = property(lambda self: self[2])
    dtheta = property(lambda self: self[3])


def _g(A, d, p0):
    """g(A), g'(A) and X(2A, δ−A, φ_0), elementwise."""
    th = p0[:, None] + d[:, None] * _T + A[:, None] * _Q
    s, c = np.sin(th), np.cos(th)
    return s @ _WT, (c * _Q) @ _WT, c @ _WT


def g1_clothoid(p0, theta0, p1, theta1, *, tol: float = 1e-14, max_iter: int = 64) -> G1Clothoid:
    """The minimal clothoids from points ``p0`` with tangent angles ``theta0`` to ``p1`` with ``theta1``.

    Parameters
    ----------
    p0, p1 : array_like, shape (m, 2) or (2,)
        Start and end points (distinct).
    theta0, theta1 : array_like, shape (m,) or scalar
        Tangent angles in radians (any branch: only their directions count).
    tol : float
        Stop when every Newton step on A is below ``tol`` · max(1, |A|).
    max_iter : int
        Iteration cap (bisection halves the bracket each step: 60 reach rounding from |A| ≤ 6π).

    Returns
    -------
    G1Clothoid
        ``(kappa0, kappa1, length, dtheta)``: the end curvatures (positive turning left), the
        arclength and the turning θ_1 − θ_0 of the clothoid, which lies in (−2π, 2π).

    Examples
    --------
    >>> import numpy as np
    >>> k0, k1, L, dth = g1_clothoid([0, 0], np.pi / 4, [1, 0], -np.pi / 4)   # a circular arc
    >>> bool(abs(k0 - k1) < 1e-14 and abs(L - np.pi / (4 * np.sin(np.pi / 4))) < 1e-14)
    True
    """
    p0 = np.atleast_2d(np.asarray(p0, float))
    p1 = np.atleast_2d(np.asarray(p1, float))
    dx, dy = (p1 - p0).T
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    shape = np.broadcast(r, np.asarray(theta0, float), np.asarray(theta1, float)).shape
    r, phi = np.broadcast_to(r, shape).ravel(), np.broadcast_to(phi, shape).ravel()
    f0 = _wrap(np.broadcast_to(np.asarray(theta0, float), shape).ravel() - phi)
    f1 = _wrap(np.broadcast_to(np.asarray(theta1, float), shape).ravel() - phi)
    d, sig = f1 - f0, f1 + f0
    lo, hi = np.zeros_like(sig), 3.0 * sig  # the bracket of the minimal root (module docstring)
    g_lo = np.sign(sig)  # the sign of g(0)
    A = hi.copy()
    act = np.flatnonzero(sig != 0)  # σ = 0: the circular arc, A = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(max_iter):
            if not len(act):
                break
            a, dd, ff = A[act], d[act], f0[act]
            y, dy_, _ = _g(a, dd, ff)
            same = np.sign(y) == g_lo[act]
            l, h = np.where(same, a, lo[act]), np.where(same, hi[act], a)  # keep g(lo)·g(hi) <= 0
            an = a - y / dy_
            inside = np.isfinite(an) & ((an - l) * (an - h) <= 0)
            an = np.where(inside, an, 0.5 * (l + h))
            lo[act], hi[act], A[act] = l, h, an
            done = (np.abs(an - a) <= tol * np.maximum(1.0, np.abs(a))) | (y == 0)
            act = act[~done]
        A = np.where(sig == 0, 0.0, A)
        _, _, X = _g(A, d, f0)
        L = r / X
        k0, k1 = (d - A) / L, (d + A) / L
    return G1Clothoid(*(v.reshape(shape) for v in (k0, k1, L, d)))
