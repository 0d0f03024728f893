r"""Planar quintic Pythagorean-hodograph (PH) curves: Hermite interpolants, C² splines, spiral pairs.

A planar PH quintic is the integral of the square of a complex quadratic, the *preimage*

.. math::

    r'(t) = w(t)^2, \qquad w(t) = w_0 (1-t)^2 + w_1\, 2t(1-t) + w_2 t^2, \qquad w_k = u_k + i v_k,

so that :math:`|r'| = \sigma = u^2 + v^2` is a quartic polynomial, the arclength a quintic polynomial and every
offset a rational curve of degree 9 (Farouki and Neff, "Hermite interpolation by Pythagorean hodograph quintics",
Math. Comp. 64 (1995); Farouki, *Pythagorean-Hodograph Curves*, Springer 2008, chs. 17, 25).  This is the next
step named at the end of Katayama, Yoshida and Saito: the cubic (``symspiral.curves.ph.PHCubic``) has a constrained control
polygon (their eq. (13)); the quintic matches first-order Hermite data and C² splines through any points.

Everything is derived once in sympy (:func:`quintic_derivation`) from ``w`` in Bernstein form and turned into numpy
functions; no formula is typed in.  Curvature is signed, positive when turning left; ``offset(d)`` with ``d > 0``
moves to the left of the direction of travel.  Points are complex numbers internally and (..., 2) arrays outside.

Contents
--------
:class:`PHQuintic`
    the curve; :meth:`PHQuintic.hermite_all` (the four first-order Hermite interpolants) and
    :meth:`PHQuintic.hermite` (the designer's choice among them).
:class:`PHQuinticSpline`, :func:`ph_quintic_spline`
    C² PH quintic splines through points, open or closed (Newton on the derived nonlinear system).
:func:`spiral_segment`, :class:`SpiralPair`, :func:`spiral_pair`
    PH quintic spirals with zero curvature at one end (the kind of segment Walton and Meek pair) and G2 Hermite
    pairs of them.
:func:`certify_monotone`
    exact (rational Bernstein, subdivision) proof that the curvature of a PH curve is monotone, or the interval
    where :math:`d\kappa/dt` changes sign.

Examples
--------
>>> from symspiral.curves.ph import PHQuintic
>>> c = PHQuintic.hermite((0, 0), (1, 0), (1, 1), (1, -1))
>>> bool(abs(c.position(1.0)[0] - 1.0) < 1e-13)
True
>>> len(PHQuintic.hermite_all((0, 0), (1, 0), (1, 1), (1, -1)))
4
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from fractions import Fraction
from types import SimpleNamespace
from typing import Optional, Sequence

import numpy as np

from symspiral.errors import ConvergenceError, InputError
from symspiral.curves.bernstein import bernstein_coefficients, bernstein_eval as _bernstein_eval
from symspiral.curves.ph_common import PHOffset, as_point as _point, exact_rational as _exact, is_zero as _is_zero
from symspiral.curves.queries import GeometryQueries

__all__ = [
    "PHQuintic", "HermiteSolution", "PHQuinticSpline", "ph_quintic_spline", "SpiralPair", "spiral_segment",
    "spiral_pair", "certify_monotone", "monotone_numerator", "quintic_derivation",
]


# --------------------------------------------------------------------------------------------------------------
# Symbolic derivation
# --------------------------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def quintic_derivation() -> SimpleNamespace:
    r"""Derive, with sympy, every formula of this module.

    Real symbols ``t, u0, u1, u2, v0, v1, v2`` (preimage ``w_k = u_k + i v_k``), complex symbols
    ``W0, W1, W2, dp`` for the complex forms.  The namespace holds:

    ``u, v, xp, yp``
        :math:`w = u + iv` in Bernstein form, :math:`r' = w^2 = (u^2 - v^2) + i\,2uv`.
    ``ctrl``
        the six Bezier control points relative to :math:`p_0` (Bernstein coefficients of :math:`\int_0^t r'`);
        their legs are :math:`w_0^2/5,\ w_0w_1/5,\ (2w_1^2 + w_0w_2)/15,\ w_1w_2/5,\ w_2^2/5`.
    ``sigma, sigma_b, arclength, arclength_b``
        parametric speed (checked: :math:`x'^2 + y'^2 = \sigma^2`, the PH property), degree-4 Bernstein form,
        :math:`s(t)` and its degree-5 Bernstein form.
    ``N, N_b, kappa``
        :math:`N = uv' - u'v` (degree 2; the cubic term cancels) and :math:`\kappa = 2N/\sigma^2`, checked against
        :math:`\det(r', r'')/|r'|^3`.
    ``k_s, k_ss``
        :math:`d\kappa/ds, d^2\kappa/ds^2` (for the logarithmic curvature graph).
    ``M, M_b``
        the numerator of :math:`d\kappa/dt = 2M/\sigma^3`, :math:`M = N'\sigma - 2N\sigma'` (degree 5), in Bernstein
        form.
    ``offset_num, offset_den``
        degree-9 Bernstein coefficients of the homogeneous offset :math:`(\sigma\,(r - p_0) + d\,J r', \sigma)`.
    ``hermite``
        coefficients ``(a, b, c)`` of :math:`a w_1^2 + b w_1 + c = 0` from :math:`\int_0^1 w^2 = \Delta p`.
    ``chord``
        :math:`\int_0^1 w^2` in the complex symbols.
    ``spline_f, spline_df``
        the C² spline equation :math:`f(z_{k-1}, z_k, z_{k+1}) = 0` from :math:`w = ((z_{k-1}+z_k)/2, z_k,
        (z_k+z_{k+1})/2)` and its three partial derivatives.
    ``spiral_chord, spiral_kappa1``
        for :math:`w = (1, 1, \rho e^{i\varphi})` (zero curvature at ``t = 0``): :math:`\int_0^1 w^2` and
        :math:`\kappa(1)`.
    """
    import sympy as sp

    t = sp.Symbol("t", real=True)
    U = sp.symbols("u0:3", real=True)
    V = sp.symbols("v0:3", real=True)
    B = [(1 - t) ** 2, 2 * t * (1 - t), t**2]
    u = sum(a * b for a, b in zip(U, B))
    v = sum(a * b for a, b in zip(V, B))
    xp, yp = sp.expand(u**2 - v**2), sp.expand(2 * u * v)
    x = sp.integrate(xp, (t, 0, t))
    y = sp.integrate(yp, (t, 0, t))
    ctrl = list(zip(bernstein_coefficients(x, t, 5), bernstein_coefficients(y, t, 5)))

    sigma = sp.expand(u**2 + v**2)
    assert sp.expand(xp**2 + yp**2 - sigma**2) == 0          # Pythagorean hodograph
    sigma_b = bernstein_coefficients(sigma, t, 4)
    arclength = sp.expand(sp.integrate(sigma, (t, 0, t)))
    arclength_b = bernstein_coefficients(arclength, t, 5)

    N = sp.expand(u * sp.diff(v, t) - sp.diff(u, t) * v)
    assert sp.Poly(N, t).degree() <= 2
    N_b = bernstein_coefficients(N, t, 2)
    kappa = 2 * N / sigma**2
    kappa_generic = (xp * sp.diff(yp, t) - yp * sp.diff(xp, t)) / sigma**3
    assert _is_zero(kappa_generic - kappa)
    k_s = sp.diff(kappa, t) / sigma
    k_ss = sp.diff(k_s, t) / sigma
    M = sp.expand(sp.diff(N, t) * sigma - 2 * N * sp.diff(sigma, t))
    assert _is_zero(sp.diff(kappa, t) - 2 * M / sigma**3)
    M_b = bernstein_coefficients(M, t, 5)

    d = sp.Symbol("d", real=True)
    offset_num = list(zip(bernstein_coefficients(sp.expand(sigma * x - d * yp), t, 9),
                          bernstein_coefficients(sp.expand(sigma * y + d * xp), t, 9)))
    offset_den = bernstein_coefficients(sigma, t, 9)

    # Complex forms.
    W = sp.symbols("W0:3")
    dp = sp.Symbol("dp")
    w = sum(a * b for a, b in zip(W, B))
    chord = sp.factor(sp.integrate(sp.expand(w**2), (t, 0, 1)))
    # The complex chord is the real one: x(1) + i y(1) with W_k = u_k + i v_k.
    re = {W[k]: U[k] + sp.I * V[k] for k in range(3)}
    assert sp.expand(chord.subs(re) - (x + sp.I * y).subs(t, 1)) == 0
    hq = sp.Poly(sp.expand(15 * (chord - dp)), W[1])
    hermite = tuple(hq.coeff_monomial(W[1] ** j) for j in (2, 1, 0))

    zm, z, zp = sp.symbols("zm z zp")
    spline_f = sp.expand(4 * 15 * (chord - dp).subs({W[0]: (zm + z) / 2, W[1]: z, W[2]: (z + zp) / 2},
                                                     simultaneous=True))
    spline_df = tuple(sp.diff(spline_f, q) for q in (zm, z, zp))

    rho, phi = sp.symbols("rho phi", positive=True)
    wsp = {W[0]: 1, W[1]: 1, W[2]: rho * sp.exp(sp.I * phi)}
    spiral_chord = sp.expand(chord.subs(wsp))
    real_sp = {U[0]: 1, U[1]: 1, U[2]: rho * sp.cos(phi), V[0]: 0, V[1]: 0, V[2]: rho * sp.sin(phi)}
    spiral_kappa1 = sp.simplify(kappa.subs(real_sp).subs(t, 1))
    assert sp.simplify(kappa.subs(real_sp).subs(t, 0)) == 0

    return SimpleNamespace(
        t=t, U=U, V=V, u=u, v=v, xp=xp, yp=yp, x=x, y=y, ctrl=ctrl, sigma=sigma, sigma_b=sigma_b,
        arclength=arclength, arclength_b=arclength_b, N=N, N_b=N_b, kappa=kappa, k_s=k_s, k_ss=k_ss,
        M=M, M_b=M_b, d=d, offset_num=offset_num, offset_den=offset_den, W=W, dp=dp, chord=chord,
        hermite=hermite, zm=zm, z=z, zp=zp, spline_f=spline_f, spline_df=spline_df, rho=rho, phi=phi,
        spiral_chord=spiral_chord, spiral_kappa1=spiral_kappa1,
    )


@functools.lru_cache(maxsize=None)
def _kernels() -> SimpleNamespace:
    """Numpy functions lambdified from :func:`quintic_derivation` (vectorized over the six coefficients)."""
    import sympy as sp

    D = quintic_derivation()
    args = (*D.U, *D.V)

    def lam(expr, extra=()):
        return sp.lambdify(args + tuple(extra), expr, modules="numpy", cse=True)

    return SimpleNamespace(
        ctrl=lam([[X for X, _ in D.ctrl], [Y for _, Y in D.ctrl]]),
        sigma_b=lam(D.sigma_b),
        arclength_b=lam(D.arclength_b),
        N_b=lam(D.N_b),
        lcg=lam([D.kappa, D.k_s, D.k_ss, D.sigma], (D.t,)),
        offset_num=lam([[X for X, _ in D.offset_num], [Y for _, Y in D.offset_num]], (D.d,)),
        offset_den=lam(D.offset_den),
        hermite=sp.lambdify((*D.W, D.dp), list(D.hermite), modules="numpy"),
        spline_f=sp.lambdify((D.zm, D.z, D.zp, D.dp), D.spline_f, modules="numpy"),
        spline_df=sp.lambdify((D.zm, D.z, D.zp), list(D.spline_df), modules="numpy"),
        spiral_chord=sp.lambdify((D.rho, D.phi), D.spiral_chord, modules="numpy"),
        spiral_chord_drho=sp.lambdify((D.rho, D.phi), sp.diff(D.spiral_chord, D.rho), modules="numpy"),
        spiral_kappa1=sp.lambdify((D.rho, D.phi), D.spiral_kappa1, modules="numpy"),
    )


def _stack(vals, like) -> np.ndarray:
    """Stack lambdified outputs (scalars or arrays) along the first axis, broadcast to ``like``."""
    like = np.asarray(like)
    return np.stack([np.broadcast_to(np.asarray(q, dtype=float), like.shape) for q in vals])


def _casteljau(coef: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate Bernstein coefficients ``coef`` of shape (m, n+1, ...) at per-row parameters ``t`` (m,)."""
    b = np.asarray(coef)
    tt = np.asarray(t, dtype=float).reshape((-1,) + (1,) * (b.ndim - 2))
    while b.shape[1] > 1:
        b = (1 - tt[:, None]) * b[:, :-1] + tt[:, None] * b[:, 1:]
    return b[:, 0]


def _c(p) -> complex:
    return complex(p[0], p[1])


def _xy(z) -> np.ndarray:
    z = np.asarray(z)
    return np.stack([z.real, z.imag], axis=-1)


# --------------------------------------------------------------------------------------------------------------
# The curve
# --------------------------------------------------------------------------------------------------------------


def _quadratic_roots(a, b, c, mp: bool = False) -> list:
    """Roots of a t² + b t + c (complex; one root when a = 0), by the cancellation-free quadratic formula."""
    if mp:
        import mpmath

        sqrt, zero = mpmath.sqrt, mpmath.mpf(0)
    else:
        sqrt, zero = (lambda z: complex(np.sqrt(complex(z)))), 0.0
    if a == zero:
        return [] if b == zero else [-c / b]
    d = sqrt(b * b - 4 * a * c)
    if (b.conjugate() * d).real < 0:  # pick the sign that adds |b| and |d|
        d = -d
    q = -(b + d) / 2
    if q == zero:
        return [zero * a, zero * a]
    return [q / a, c / q]


def _power_N_exact(w) -> list:
    """Power-form coefficients (ascending) of N = Im(conj(w) w') from the preimage (derivation: w = c + b t + a t²,
    conj(w) w' = (c̄ + b̄ t + ā t²)(b + 2 a t))."""
    import mpmath

    w0, w1, w2 = (mpmath.mpc(z.real, z.imag) for z in w)
    a, b, c = w0 - 2 * w1 + w2, 2 * (w1 - w0), w0
    prod = [mpmath.conj(c) * b, 2 * mpmath.conj(c) * a + mpmath.conj(b) * b,
            2 * mpmath.conj(b) * a + mpmath.conj(a) * b, 2 * mpmath.conj(a) * a]
    return [mpmath.im(q) for q in prod[:3]]  # the cubic term 2|a|² is real


def _rational_energy(N, lead, roots, real) -> tuple:
    r"""``(E, bound)``: :math:`\int_0^1 4N^2/\sigma^3 dt` for :math:`\sigma = lead \prod_r (t - r)` over the roots of
    w and their conjugates (triple poles), by partial fractions; ``bound`` bounds its rounding error.

    ``N`` ascending power coefficients; ``real`` is ``float`` or ``mpmath.mpf`` (the number type of the sum)."""
    import cmath

    if real is float:
        log, conj, eps = cmath.log, (lambda z: z.conjugate()), 2.0 ** -52
    else:
        import mpmath

        log, conj, eps = mpmath.log, mpmath.conj, mpmath.mpf(2) ** (-mpmath.mp.prec)
    poles = list(roots) + [conj(z) for z in roots]
    # P = 4 N², ascending coefficients, and its derivatives at a point
    n0, n1, n2 = N
    P = [4 * n0 * n0, 8 * n0 * n1, 4 * (n1 * n1 + 2 * n0 * n2), 8 * n1 * n2, 4 * n2 * n2]

    def pval(t, k):  # k-th derivative of P at t (Horner on the differentiated coefficients)
        coefs = P
        for _ in range(k):
            coefs = [j * coefs[j] for j in range(1, len(coefs))]
        out = 0
        for q in reversed(coefs):
            out = out * t + q
        return out

    total, mag = 0, 0
    for i, r in enumerate(poles):
        others = [q for j, q in enumerate(poles) if j != i]
        h = 1 / lead ** 3
        for q in others:
            h = h / (r - q) ** 3
        L1 = sum(-3 / (r - q) for q in others)
        L2 = sum(3 / (r - q) ** 2 for q in others)
        p0, p1, p2 = pval(r, 0), pval(r, 1), pval(r, 2)
        c3 = h * p0
        c2 = h * (p1 + p0 * L1)
        c1 = h * (p2 + 2 * p1 * L1 + p0 * (L1 * L1 + L2)) / 2
        terms = (c1 * log(1 - r), -c1 * log(-r), -c2 / (1 - r), c2 / (-r), -c3 / (2 * (1 - r) ** 2),
                 c3 / (2 * r * r))
        for tm in terms:
            total += tm
            mag += abs(tm)
    E = total.real
    return (float(E) if real is float else E), float(64 * eps * mag)


@dataclass(frozen=True)
class PHQuintic(GeometryQueries):
    r"""A planar PH quintic :math:`r(t) = p_0 + \int_0^t w(\tau)^2\,d\tau`, :math:`t \in [0, 1]`.

    Parameters
    ----------
    p0 : (float, float)
        Start point.
    w : (complex, complex, complex)
        Bernstein coefficients :math:`w_0, w_1, w_2` of the complex preimage :math:`w(t)`; ``w`` and ``-w`` give
        the same curve.  :math:`w_0 \ne 0 \ne w_2` keeps the ends regular.

    Notes
    -----
    The control points (derived, :func:`quintic_derivation`) are

    .. math::  p_1 = p_0 + \tfrac15 w_0^2,\ p_2 = p_1 + \tfrac15 w_0w_1,\
               p_3 = p_2 + \tfrac1{15}(2w_1^2 + w_0w_2),\ p_4 = p_3 + \tfrac15 w_1w_2,\ p_5 = p_4 + \tfrac15 w_2^2.
    """

    p0: tuple
    w: tuple

    def __post_init__(self) -> None:
        p = tuple(float(q) for q in self.p0)
        w = tuple(complex(q) for q in self.w)
        if len(p) != 2 or len(w) != 3:
            raise InputError(f"PHQuintic needs p0 = (x, y) and three complex w, got p0={self.p0!r}, w={self.w!r}")
        if not all(math.isfinite(q) for q in p) or not all(math.isfinite(q.real) and math.isfinite(q.imag)
                                                           for q in w):
            raise InputError(f"PHQuintic parameters must be finite, got p0={p}, w={w}")
        if w[0] == 0 or w[2] == 0:
            raise InputError("w0 = 0 or w2 = 0 gives a cusp at an end (zero end derivative): choose non-zero w")
        object.__setattr__(self, "p0", p)
        object.__setattr__(self, "w", w)

    # ---------------------------------------------------------------------------- coefficients

    @property
    def _uv(self) -> tuple:
        w = self.w
        return (w[0].real, w[1].real, w[2].real, w[0].imag, w[1].imag, w[2].imag)

    @functools.cached_property
    def _coef(self) -> SimpleNamespace:
        K = _kernels()
        uv = self._uv
        ctrl = np.asarray(K.ctrl(*uv), dtype=float).T + np.asarray(self.p0)
        return SimpleNamespace(
            ctrl=ctrl,
            sigma=np.asarray(K.sigma_b(*uv), dtype=float),
            arclength=np.asarray(K.arclength_b(*uv), dtype=float),
            N=np.asarray(K.N_b(*uv), dtype=float),
        )

    @property
    def control_points(self) -> np.ndarray:
        """The (6, 2) Bezier control points."""
        return self._coef.ctrl.copy()

    @property
    def hodograph_control_points(self) -> np.ndarray:
        """The (5, 2) Bernstein coefficients of the quartic hodograph, ``5 (p_{i+1} - p_i)``."""
        return 5 * np.diff(self._coef.ctrl, axis=0)

    # ---------------------------------------------------------------------------- evaluation

    def preimage(self, t) -> np.ndarray:
        """The complex preimage :math:`w(t)`, shape ``t.shape``."""
        t = np.asarray(t, dtype=float)
        w0, w1, w2 = self.w
        return w0 * (1 - t) ** 2 + w1 * 2 * t * (1 - t) + w2 * t**2

    def position(self, t) -> np.ndarray:
        """Points :math:`r(t)`, shape ``t.shape + (2,)`` (de Casteljau on the control points)."""
        return _bernstein_eval(self._coef.ctrl, t)

    def hodograph(self, t) -> np.ndarray:
        r""":math:`r'(t) = w(t)^2`, shape ``t.shape + (2,)``."""
        return _xy(self.preimage(t) ** 2)

    def speed(self, t) -> np.ndarray:
        r""":math:`|r'(t)| = \sigma(t)`, a quartic polynomial (the Pythagorean property)."""
        return np.asarray(_bernstein_eval(self._coef.sigma, t), dtype=float)

    def tangent_angle(self, t) -> np.ndarray:
        """Tangent angle :math:`2\\arg w(t)`, in (−π, π] (the curve protocol)."""
        h = self.hodograph(t)
        return np.arctan2(h[..., 1], h[..., 0])

    def tangent(self, t) -> np.ndarray:
        """Unit tangent :math:`r'/\\sigma`, shape ``t.shape + (2,)``."""
        return self.hodograph(t) / self.speed(t)[..., None]

    def normal(self, t) -> np.ndarray:
        """Unit left normal (the tangent turned by +90 degrees), shape ``t.shape + (2,)``."""
        T = self.tangent(t)
        return np.stack([-T[..., 1], T[..., 0]], axis=-1)

    def arclength(self, t=1.0) -> np.ndarray:
        r"""Exact arclength :math:`s(t) = \int_0^t \sigma`, a quintic polynomial."""
        return np.asarray(_bernstein_eval(self._coef.arclength, t), dtype=float)

    @property
    def length(self) -> float:
        """Total arclength ``s(1)``."""
        return float(self._coef.arclength[-1])

    def curvature(self, t) -> np.ndarray:
        r"""Signed curvature :math:`\kappa = 2(uv' - u'v)/\sigma^2`, positive turning left."""
        N = _bernstein_eval(self._coef.N, t)
        s = self.speed(t)
        return 2 * np.asarray(N, dtype=float) / s**2

    def curvature_derivatives(self, t) -> tuple:
        r"""``(kappa, dkappa/ds, d2kappa/ds2, sigma)`` at ``t`` (derived, for the logarithmic curvature graph)."""
        t = np.asarray(t, dtype=float)
        return tuple(np.asarray(q, dtype=float) + 0 * t for q in _kernels().lcg(*self._uv, t))

    def parameter_at_arclength(self, s, *, tol: float = 1e-14, max_iter: int = 60) -> np.ndarray:
        """Invert the increasing arclength polynomial (safeguarded Newton with bisection fallback)."""
        s = np.asarray(s, dtype=float)
        L = self.length
        if np.any((s < -tol * L) | (s > L * (1 + tol))):
            raise InputError(f"arclength outside [0, {L}]")
        from symspiral.numeric.roots import invert_increasing

        return invert_increasing(self.arclength, self.speed, s, np.clip(s / L, 0, 1), tol=tol, max_iter=max_iter)

    def sample(self, n: int = 101) -> np.ndarray:
        """``n`` points at uniform parameter values, shape (n, 2)."""
        return self.position(np.linspace(0.0, 1.0, n))

    # ---------------------------------------------------------------------------- integral quantities

    def _inflections(self) -> np.ndarray:
        """Parameters in (0, 1) where :math:`N = uv' - u'v` (degree 2) vanishes, sorted."""
        b0, b1, b2 = self._coef.N
        roots = np.roots([b0 - 2 * b1 + b2, 2 * (b1 - b0), b0])   # power form of the Bernstein quadratic
        roots = roots[np.abs(roots.imag) <= 1e-12 * (1 + np.abs(roots.real))].real
        return np.sort(roots[(roots > 0) & (roots < 1)])

    def _turn(self, a: float, b: float) -> float:
        r"""Signed tangent turn on [a, b]: :math:`2\,\Delta\arg w`, exactly, from the roots of ``w``.

        With :math:`w = c\,(t - z_1)(t - z_2)`, :math:`\Delta\arg w = \sum_k \mathrm{Arg}\,\frac{b - z_k}{a - z_k}`:
        as ``t`` runs along the real segment, :math:`t - z_k` sweeps less than pi, so each principal value is the
        true change (no unwrapping, no quadrature).
        """
        w0, w1, w2 = self.w
        roots = np.roots([w0 - 2 * w1 + w2, 2 * (w1 - w0), w0])   # power form of the Bernstein quadratic
        return float(2 * sum(np.angle((b - z) / (a - z)) for z in roots))

    @property
    def turning_angle(self) -> float:
        """Total signed turn of the tangent, :math:`\\int \\kappa\\,ds`."""
        cuts = [0.0, *self._inflections().tolist(), 1.0]
        return float(sum(self._turn(a, b) for a, b in zip(cuts[:-1], cuts[1:])))

    @property
    def absolute_rotation_index(self) -> float:
        r""":math:`R_{abs} = \frac1{2\pi}\int_0^L |\kappa|\,ds`, split at the inflections (Farouki and Neff)."""
        cuts = [0.0, *self._inflections().tolist(), 1.0]
        return float(sum(abs(self._turn(a, b)) for a, b in zip(cuts[:-1], cuts[1:])) / (2 * math.pi))

    def bending_energy(self, accuracy: float = 1e-12, max_panels: int = 256) -> float:
        r"""Elastic bending energy :math:`E = \int_0^L \kappa^2 ds = \int_0^1 4N^2/\sigma^3\,dt`, in closed form.

        With :math:`w(t) = a(t - z_1)(t - z_2)` the speed is :math:`\sigma = |a|^2\prod_k (t - z_k)(t - \bar z_k)`,
        so the integrand is rational with triple poles at :math:`z_k, \bar z_k`, none on [0, 1] for a regular
        curve.  Partial fractions give :math:`E = \mathrm{Re}\sum_r [c_1 \log(t - r) - c_2/(t - r)
        - c_3/(2(t - r)^2)]_0^1` with :math:`c_3 = g(r), c_2 = g'(r), c_1 = g''(r)/2` for
        :math:`g = 4N^2 (t - r)^3/\sigma^3` (principal logarithms: ``t - r`` keeps the sign of its imaginary part
        along the real segment, so no branch cut is crossed).  The terms are summed in floating point with a
        bound on their rounding (:math:`4\epsilon \sum |{\rm terms}|`); where that bound exceeds ``accuracy``
        times the sum (a near-cusp: a root of ``w`` close to [0, 1] makes the terms cancel), the same sum is taken
        again in mpmath with enough digits for it.  A double root of ``w`` (rare, far from a cusp) takes graded
        Gauss-Legendre quadrature (:meth:`_energy_quadrature`).

        ``max_panels`` bounds that quadrature.  Returns ``inf`` for a curve with a cusp (``w`` = 0 on [0, 1]).
        """
        w0, w1, w2 = self.w
        a, b, c = w0 - 2 * w1 + w2, 2 * (w1 - w0), w0  # power form of w
        scale = max(abs(w0), abs(w1), abs(w2))
        if abs(a) <= 1e-14 * scale and abs(b) <= 1e-14 * scale:
            return 0.0  # w constant: a straight line
        roots = _quadratic_roots(a, b, c)
        if any(abs(z.imag) == 0 and 0 <= z.real <= 1 for z in roots):
            return math.inf
        if len(roots) == 2 and abs(roots[0] - roots[1]) <= 1e-6 * max(1.0, abs(roots[0])):
            return self._energy_quadrature(accuracy, max_panels)
        n0, n1, n2 = (float(q) for q in self._coef.N)
        N = [n0, 2 * (n1 - n0), n0 - 2 * n1 + n2]  # power form of N (ascending)
        lead = abs(a) ** 2 if len(roots) == 2 else abs(b) ** 2  # leading coefficient of sigma
        E, bound = _rational_energy(N, lead, roots, float)
        # rounding of the roots themselves: E ~ |Im z|^-3 near a cusp, so a relative error 3 δz/|Im z|
        cond = sum(3 * 2.0**-50 * max(1.0, abs(z)) / abs(z.imag) for z in roots) * abs(E)
        if bound + cond <= accuracy * abs(E):
            return E
        import mpmath

        digits = 20 + int(max(0.0, math.log10(max(bound + cond, 1e-300) / max(abs(E), 1e-300))))
        with mpmath.workdps(digits + 15):  # the same sum from the exact preimage, with digits to spare
            mw = [mpmath.mpc(z.real, z.imag) for z in self.w]
            ma, mb, mc = mw[0] - 2 * mw[1] + mw[2], 2 * (mw[1] - mw[0]), mw[0]
            mroots = _quadratic_roots(ma, mb, mc, mp=True) if ma != 0 else [-mc / mb]
            E_mp, _ = _rational_energy(_power_N_exact(self.w), abs(ma if ma != 0 else mb) ** 2, mroots, mpmath.mpf)
            return float(E_mp)

    def _energy_quadrature(self, accuracy: float, max_panels: int) -> float:
        """The energy by composite 16-point Gauss-Legendre on ``2^k`` panels, doubled until two estimates agree
        to ``accuracy`` (for a double root of ``w``, where the partial fractions merge)."""
        x, wq = np.polynomial.legendre.leggauss(16)

        def estimate(panels):
            edges = np.linspace(0.0, 1.0, panels + 1)
            h = np.diff(edges)[:, None]
            tq = (0.5 * (edges[:-1, None] + edges[1:, None]) + 0.5 * h * x).ravel()
            f = 4 * _bernstein_eval(self._coef.N, tq) ** 2 / self.speed(tq) ** 3
            return float(np.sum((0.5 * h * wq).ravel() * f))

        panels, prev = 2, estimate(1)
        while panels <= max_panels:
            cur = estimate(panels)
            if abs(cur - prev) <= accuracy * abs(cur):
                return cur
            panels, prev = 2 * panels, cur
        raise ConvergenceError(f"bending energy did not reach relative accuracy {accuracy:g} on {max_panels} panels "
                               f"(estimates {prev:.6g})")

    def cusp_distance(self) -> float:
        """Distance from the roots of ``w`` (where the hodograph vanishes) to the parameter segment [0, 1]: 0 for a
        cusp, small for a near-cusp (``inf`` for a straight line)."""
        w0, w1, w2 = self.w
        roots = _quadratic_roots(w0 - 2 * w1 + w2, 2 * (w1 - w0), w0)
        return min((abs(z - min(max(z.real, 0.0), 1.0)) for z in roots), default=math.inf)

    def offset(self, d: float) -> PHOffset:
        r"""The offset at signed distance ``d`` (positive to the left): an exact rational curve of degree 9.

        :math:`r_d = r + d\,J r'/\sigma = (\sigma r + d\,J r')/\sigma`, numerator of degree 9 over the quartic
        :math:`\sigma`, both in degree-9 Bernstein form (``weights`` has 10 entries).
        """
        K = _kernels()
        num = np.asarray(K.offset_num(*self._uv, float(d)), dtype=float).T
        den = np.asarray(K.offset_den(*self._uv), dtype=float)
        hom = num + den[:, None] * np.asarray(self.p0)
        return PHOffset(base=self, distance=float(d), weights=den, weighted_points=hom)

    def reversed(self) -> "PHQuintic":
        r"""The same curve traversed backwards: :math:`\tilde w = i\,(w_2, w_1, w_0)` from the end point."""
        end = self._coef.ctrl[-1]
        w0, w1, w2 = self.w
        return PHQuintic((end[0], end[1]), (1j * w2, 1j * w1, 1j * w0))

    # ---------------------------------------------------------------------------- Hermite interpolation

    @classmethod
    def hermite_all(cls, p0: Sequence[float], p1: Sequence[float], d0: Sequence[float],
                    d1: Sequence[float], *, energy_accuracy: float = 1e-12, cusp_tol: float = 1e-6) -> list:
        r"""The four PH quintics with :math:`r(0) = p_0, r(1) = p_1, r'(0) = d_0, r'(1) = d_1`.

        From :math:`w_0^2 = d_0`, :math:`w_2^2 = d_1` and :math:`\int_0^1 w^2 = p_1 - p_0`, a quadratic in
        :math:`w_1` (derived in :func:`quintic_derivation`):

        .. math::  w_1 = -\tfrac34(w_0 + w_2) \pm \tfrac14\sqrt{120\,\Delta p - 15(d_0 + d_1) + 10\,w_0w_2},

        with :math:`w_0 = \sqrt{d_0}` (the overall sign of ``w`` does not matter) and :math:`w_2 = \pm\sqrt{d_1}`:
        four solutions (Farouki and Neff 1995).

        Parameters
        ----------
        energy_accuracy : float
            Relative accuracy of the bending energies (:meth:`bending_energy`, in closed form).
        cusp_tol : float
            A candidate whose preimage has a root within ``cusp_tol`` of the parameter segment [0, 1]
            (:meth:`cusp_distance`; its hodograph nearly vanishes there) is flagged ``near_cusp`` and gets
            energy ``inf``.

        Returns
        -------
        list of HermiteSolution
            In the order (w2 sign, w1 sign) = (+, +), (+, -), (-, +), (-, -); each with its curve, absolute rotation
            index, bending energy and near-cusp flag.  Never raises on regular data (non-zero d0, d1).

        Raises
        ------
        InputError
            A zero end derivative (the preimage would vanish at an end).
        """
        P0, P1 = _c(_point(p0, "p0")), _c(_point(p1, "p1"))
        D0, D1 = _c(_point(d0, "d0")), _c(_point(d1, "d1"))
        if D0 == 0 or D1 == 0:
            raise InputError("end derivatives d0, d1 must be non-zero: give the tangent with its speed")
        dp = P1 - P0
        w0 = np.sqrt(D0 + 0j)
        out = []
        for s2 in (1, -1):
            w2 = s2 * np.sqrt(D1 + 0j)
            a, b, c = (complex(q) for q in _kernels().hermite(w0, 0, w2, dp))
            disc = np.sqrt(b * b - 4 * a * c + 0j)
            for s1 in (1, -1):
                w1 = (-b + s1 * disc) / (2 * a)
                q = cls((P0.real, P0.imag), (w0, w1, w2))
                cusp = q.cusp_distance() <= cusp_tol
                out.append(HermiteSolution(curve=q, signs=(s2, s1),
                                           rotation_index=q.absolute_rotation_index,
                                           energy=math.inf if cusp else q.bending_energy(energy_accuracy),
                                           near_cusp=cusp))
        return out

    @classmethod
    def hermite(cls, p0: Sequence[float], p1: Sequence[float], d0: Sequence[float], d1: Sequence[float], *,
                rtol: float = 1e-9) -> "PHQuintic":
        """The designer's first-order Hermite PH quintic: of :meth:`hermite_all`, the one with the smallest
        absolute rotation index; rotation indices within ``rtol`` (relative, at least ``rtol``) count as a tie,
        broken by the smaller bending energy.

        This is Farouki and Neff's criterion for the "good" interpolant: the other three have loops or extra
        turning and a much larger energy; on well-behaved data the chosen one is close to the ordinary cubic
        Hermite interpolant.  Candidates flagged ``near_cusp`` are passed over while a regular one exists.
        """
        return _choose(cls.hermite_all(p0, p1, d0, d1), rtol).curve


@dataclass(frozen=True)
class HermiteSolution:
    """One of the four Hermite PH quintics: ``curve``, its ``signs`` (w2 sign, w1 sign), ``rotation_index``
    (absolute rotation index), bending ``energy`` (``inf`` when ``near_cusp``) and ``near_cusp`` (a root of the
    preimage within ``cusp_tol`` of [0, 1])."""

    curve: PHQuintic
    signs: tuple
    rotation_index: float
    energy: float
    near_cusp: bool = False


def _choose(sols: list, rtol: float) -> HermiteSolution:
    sols = [s for s in sols if not s.near_cusp] or sols
    best = min(s.rotation_index for s in sols)
    tied = [s for s in sols if s.rotation_index <= best + rtol * max(1.0, best)]
    return min(tied, key=lambda s: s.energy)


# --------------------------------------------------------------------------------------------------------------
# C² PH quintic splines
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PHQuinticSpline(GeometryQueries):
    r"""A C² PH quintic spline: span ``k`` (``k = 0 .. n-1``) is the PH quintic with preimage
    :math:`((z_{k-1} + z_k)/2,\ z_k,\ (z_k + z_{k+1})/2)` through ``points[k]``, ``points[k+1]``.

    The preimage is then a C¹ quadratic spline, so :math:`r' = w^2` is C¹ and the curve C² in its global
    parameter ``T`` in ``[0, n]`` (span ``k`` on ``[k, k+1]``).

    Attributes
    ----------
    points : ndarray, shape (n+1, 2)
        The interpolated points (for a closed spline the first point repeated at the end).
    w : ndarray, shape (n, 3), complex
        Per span preimage coefficients.
    closed : bool
    iterations : int
        Newton iterations used.
    residual : float
        Largest equation residual reached, relative to the largest chord.
    """

    points: np.ndarray
    w: np.ndarray
    closed: bool
    iterations: int
    residual: float

    @property
    def n_spans(self) -> int:
        return int(self.w.shape[0])

    @functools.cached_property
    def _coef(self) -> SimpleNamespace:
        K = _kernels()
        uv = (*(self.w[:, k].real for k in range(3)), *(self.w[:, k].imag for k in range(3)))
        like = self.w[:, 0].real
        ctrl = np.moveaxis(np.stack([_stack(row, like) for row in K.ctrl(*uv)]), 2, 0)   # (n, 2, 6)
        ctrl = np.swapaxes(ctrl, 1, 2) + self.points[:-1, None, :]
        return SimpleNamespace(
            ctrl=ctrl, sigma=_stack(K.sigma_b(*uv), like).T, arclength=_stack(K.arclength_b(*uv), like).T,
            N=_stack(K.N_b(*uv), like).T,
        )

    @property
    def spans(self) -> list:
        """The spans as :class:`PHQuintic` objects."""
        return [PHQuintic((float(p[0]), float(p[1])), tuple(w)) for p, w in zip(self.points[:-1], self.w)]

    @property
    def control_points(self) -> np.ndarray:
        """Control points of every span, shape (n, 6, 2)."""
        return self._coef.ctrl.copy()

    def _locate(self, T) -> tuple:
        T = np.asarray(T, dtype=float)
        n = self.n_spans
        if np.any((T < 0) | (T > n)) or not np.all(np.isfinite(T)):
            raise InputError(f"spline parameter must lie in [0, {n}]")
        j = np.clip(np.floor(T).astype(int), 0, n - 1)
        return T.shape, j.ravel(), (T - j).ravel()

    def position(self, T) -> np.ndarray:
        """Points at global parameters ``T`` in ``[0, n]``, shape ``T.shape + (2,)``."""
        shape, j, t = self._locate(T)
        return _casteljau(self._coef.ctrl[j], t).reshape(shape + (2,))

    def hodograph(self, T) -> np.ndarray:
        """:math:`dr/dT`, shape ``T.shape + (2,)``."""
        shape, j, t = self._locate(T)
        w = self.w[j]
        z = w[:, 0] * (1 - t) ** 2 + w[:, 1] * 2 * t * (1 - t) + w[:, 2] * t**2
        return _xy(z**2).reshape(shape + (2,))

    @property
    def knots(self) -> np.ndarray:
        """The span boundaries 0, 1, …, n of the global parameter (the curve protocol)."""
        return np.arange(self.n_spans + 1, dtype=float)

    def tangent_angle(self, T) -> np.ndarray:
        """Tangent angle of :meth:`hodograph`, in (−π, π] (the curve protocol)."""
        h = self.hodograph(T)
        return np.arctan2(h[..., 1], h[..., 0])

    def curve_state(self, T):
        """The curve protocol's evaluation; a closed spline's parameter wraps around [0, n]."""
        T = np.asarray(T, dtype=float)
        if self.closed:
            n = self.n_spans
            T = np.where((T >= 0) & (T <= n), T, np.mod(T, n))
        return super().curve_state(T)

    def speed(self, T) -> np.ndarray:
        shape, j, t = self._locate(T)
        return _casteljau(self._coef.sigma[j], t).reshape(shape)

    def curvature(self, T) -> np.ndarray:
        """Signed curvature at global parameters ``T``."""
        shape, j, t = self._locate(T)
        N = _casteljau(self._coef.N[j], t)
        s = _casteljau(self._coef.sigma[j], t)
        return (2 * N / s**2).reshape(shape)

    @property
    def span_lengths(self) -> np.ndarray:
        return self._coef.arclength[:, -1].copy()

    @property
    def length(self) -> float:
        return float(np.sum(self._coef.arclength[:, -1]))

    def sample(self, per_span: int = 32) -> np.ndarray:
        """Points, ``per_span`` per span plus the end, shape (n * per_span + 1, 2)."""
        return self.position(np.linspace(0.0, self.n_spans, self.n_spans * per_span + 1))


def _cubic_start(P: np.ndarray, closed: bool, d0, d1):
    """Derivatives of the C² cubic spline with uniform knots 0..n through ``P`` (the Newton start)."""
    from scipy.interpolate import CubicSpline

    n = len(P) - 1
    T = np.arange(n + 1, dtype=float)
    if closed:
        bc = "periodic"
    elif d0 is not None and d1 is not None:
        bc = ((1, np.asarray(d0, float)), (1, np.asarray(d1, float)))
    else:
        bc = "not-a-knot" if n >= 3 else "natural"
    cs = CubicSpline(T, P, axis=0, bc_type=bc)
    mid = cs(T[:-1] + 0.5, 1)
    ends = cs(np.array([0.0, float(n)]), 1)
    return mid[:, 0] + 1j * mid[:, 1], ends[:, 0] + 1j * ends[:, 1]


def _continuous_sqrt(h: np.ndarray) -> np.ndarray:
    """Square roots of ``h`` with signs chosen so that consecutive roots point the same way.

    ``Re(z_k conj z_{k-1}) >= 0``: the sign of each principal root relative to its predecessor, multiplied along
    the data (a cumulative product).
    """
    z = np.sqrt(h.astype(complex))
    rel = np.where((z[1:] * np.conj(z[:-1])).real >= 0, 1.0, -1.0)
    return z * np.concatenate([[1.0], np.cumprod(rel)])


def ph_quintic_spline(points, *, closed: bool = False, d0: Optional[Sequence[float]] = None,
                      d1: Optional[Sequence[float]] = None, tol: float = 1e-14, max_iter: int = 40
                      ) -> PHQuinticSpline:
    r"""The C² PH quintic spline through ``points`` (Albrecht and Farouki 1996; Farouki's book, ch. 25).

    With span preimages :math:`((z_{k-1}+z_k)/2, z_k, (z_k+z_{k+1})/2)`, interpolation of span ``k`` is the
    complex quadratic equation (derived in :func:`quintic_derivation`)

    .. math::  3z_{k-1}^2 + 27z_k^2 + 3z_{k+1}^2 + z_{k-1}z_{k+1} + 13z_{k-1}z_k + 13z_kz_{k+1} = 60\,(p_{k+1}-p_k).

    Open splines: :math:`z_0, z_{n+1}` follow from the end derivatives, :math:`(z_0 + z_1)/2 = \sqrt{d_0}`,
    :math:`(z_n + z_{n+1})/2 = \sqrt{d_1}`, ``d0, d1`` given or, by default, those of the "not-a-knot" C² cubic spline
    with knots 0..n.  Closed splines: :math:`z_{k+n} = s\,z_k` with :math:`s = \pm 1` -- the preimage changes sign
    around a loop whose tangent turns an odd number of times (``s`` is read off the start).

    Branch.  The system has :math:`2^{n+1}` solutions (:math:`2^n` closed), one per sign pattern of the square
    roots.  The one computed is the one Newton reaches from the C² cubic spline: :math:`z_k` starts as the square
    root of the cubic's derivative at the span middle, signs propagated continuously (Albrecht and Farouki's
    "good" interpolant, which follows the cubic's shape and has the least turning on smooth data).

    Newton's complex Jacobian is tridiagonal (cyclic for closed splines), derived from the equation, and each step
    is one banded (open) or sparse (closed) solve, O(n).

    Parameters
    ----------
    points : array_like, shape (n+1, 2)
        Data points, ``n >= 1`` (closed: ``n >= 3`` distinct points; do not repeat the first point).
    closed : bool
    d0, d1 : 2-vectors, optional
        End derivatives :math:`dr/dT` of an open spline (both or neither).
    tol : float
        Newton stops when the largest residual, relative to :math:`60\max|p_{k+1}-p_k|`, is at most ``tol``.
    max_iter : int

    Raises
    ------
    InputError
        Too few points, coincident consecutive points, one end derivative without the other.
    ConvergenceError
        Newton did not reach ``tol``.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or not np.all(np.isfinite(P)):
        raise InputError(f"points must be a finite (n+1, 2) array, got shape {P.shape}")
    if closed:
        if len(P) < 3:
            raise InputError("a closed spline needs at least 3 points")
        if np.allclose(P[0], P[-1]):
            raise InputError("for a closed spline do not repeat the first point at the end")
        P = np.vstack([P, P[:1]])
        if d0 is not None or d1 is not None:
            raise InputError("end derivatives d0, d1 only apply to open splines")
    elif len(P) < 2:
        raise InputError("an open spline needs at least 2 points")
    if (d0 is None) != (d1 is None):
        raise InputError("give both end derivatives d0 and d1, or neither (then the cubic spline's are used)")
    dP = np.diff(P, axis=0)
    chords = np.hypot(dP[:, 0], dP[:, 1])
    if np.any(chords == 0):
        i = int(np.argmax(chords == 0))
        raise InputError(f"points {i} and {i + 1} coincide: remove one")
    n = len(P) - 1
    dp = dP[:, 0] + 1j * dP[:, 1]
    mid, ends = _cubic_start(P, closed, d0, d1)
    z = _continuous_sqrt(mid)
    K = _kernels()
    scale = 60 * float(np.max(chords))
    if closed:
        s = 1.0 if (z[0] * np.conj(z[-1])).real >= 0 else -1.0
    else:
        D0 = ends[0] if d0 is None else _c(_point(d0, "d0"))
        D1 = ends[1] if d1 is None else _c(_point(d1, "d1"))
        if D0 == 0 or D1 == 0:
            raise InputError("end derivatives must be non-zero")
        a0 = np.sqrt(D0 + 0j)
        a0 = a0 if (a0 * np.conj(z[0])).real >= 0 else -a0
        a1 = np.sqrt(D1 + 0j)
        a1 = a1 if (a1 * np.conj(z[-1])).real >= 0 else -a1

    def neighbours(z):
        if closed:
            return np.concatenate([[s * z[-1]], z[:-1]]), np.concatenate([z[1:], [s * z[0]]])
        return (np.concatenate([[2 * a0 - z[0]], z[:-1]]), np.concatenate([z[1:], [2 * a1 - z[-1]]]))

    def residual(z):
        zm, zp = neighbours(z)
        return K.spline_f(zm, z, zp, dp)

    F = residual(z)
    it = 0
    res = float(np.max(np.abs(F))) / scale
    while res > tol and it < max_iter:
        zm, zp = neighbours(z)
        fm, f0, fp = (np.broadcast_to(np.asarray(q, complex), z.shape) for q in K.spline_df(zm, z, zp))
        if closed:
            step = _cyclic_solve(fm, f0, fp, s, -F)
        else:
            f0 = f0.copy()
            f0[0] -= fm[0]      # z_0 = 2 a0 - z_1
            f0[-1] -= fp[-1]    # z_{n+1} = 2 a1 - z_n
            from scipy.linalg import solve_banded

            ab = np.zeros((3, n), complex)
            ab[0, 1:] = fp[:-1]
            ab[1] = f0
            ab[2, :-1] = fm[1:]
            step = solve_banded((1, 1), ab, -F)
        lam = 1.0
        while True:   # backtracking on the residual norm
            zn = z + lam * step
            Fn = residual(zn)
            rn = float(np.max(np.abs(Fn))) / scale
            if rn < res or lam < 1e-4:
                break
            lam *= 0.5
        z, F, res, it = zn, Fn, rn, it + 1
    if not res <= tol:
        raise ConvergenceError(f"PH quintic spline: Newton reached relative residual {res:.3g} after {it} "
                               f"iterations (wanted {tol:g}); the data may be too far from the cubic's shape")
    zm, zp = neighbours(z)
    w = np.stack([(zm + z) / 2, z, (z + zp) / 2], axis=1)
    return PHQuinticSpline(points=P, w=w, closed=closed, iterations=it, residual=res)


def _cyclic_solve(fm, f0, fp, s, rhs):
    """Solve the cyclic tridiagonal complex system (corners ``s*fm[0]``, ``s*fp[-1]``) by sparse LU."""
    from scipy.sparse import csc_matrix
    from scipy.sparse.linalg import spsolve

    n = len(f0)
    idx = np.arange(n)
    rows = np.concatenate([idx, idx, idx])
    cols = np.concatenate([idx, (idx - 1) % n, (idx + 1) % n])
    vals = np.concatenate([f0, fm * np.where(idx == 0, s, 1.0), fp * np.where(idx == n - 1, s, 1.0)])
    A = csc_matrix((vals, (rows, cols)), shape=(n, n))   # duplicates (n = 2) are summed
    return spsolve(A, rhs)


# --------------------------------------------------------------------------------------------------------------
# Certificate of monotone curvature
# --------------------------------------------------------------------------------------------------------------


def monotone_numerator(curve) -> list:
    r"""Exact rational Bernstein coefficients on [0, 1] of the numerator :math:`M` of :math:`d\kappa/dt`.

    For a PH curve :math:`\kappa = 2N/\sigma^2` and :math:`d\kappa/dt = 2M/\sigma^3`, :math:`M = N'\sigma - 2N\sigma'`
    (degree 5 for a quintic, 1 for a cubic); :math:`\sigma > 0` on a regular curve, so the sign of :math:`M` is the
    sign of :math:`d\kappa/dt`.  The curve's floating-point coefficients are read as the exact binary rationals
    they are.

    Parameters
    ----------
    curve : PHQuintic or symspiral.curves.ph.PHCubic
    """
    import sympy as sp

    if isinstance(curve, PHQuintic):
        D = quintic_derivation()
        sub = dict(zip((*D.U, *D.V), (_exact(q) for q in curve._uv)))
        return [sp.expand(b.subs(sub)) for b in D.M_b]
    own = getattr(curve, "monotone_numerator", None)  # a PHCubic derives its own (ph.py; degree 1)
    if callable(own):
        return own()
    raise InputError(f"certify_monotone takes a PHQuintic or PHCubic, got {type(curve).__name__}")


def _split(b: list) -> tuple:
    """Exact de Casteljau subdivision at 1/2: Bernstein coefficients of both halves."""
    left, right = [b[0]], [b[-1]]
    cur = list(b)
    while len(cur) > 1:
        cur = [(cur[i] + cur[i + 1]) / 2 for i in range(len(cur) - 1)]
        left.append(cur[0])
        right.append(cur[-1])
    return left, right[::-1]


def certify_monotone(curve, *, max_depth: int = 40, width: float = 2.0 ** -30):
    r"""Decide in exact rational arithmetic whether the curvature of a PH curve is monotone on [0, 1].

    The sign of :math:`d\kappa/dt` is that of the polynomial :math:`M` (:func:`monotone_numerator`).  Its
    Bernstein coefficients on [0, 1] are subdivided at midpoints (exactly, sympy rationals): a sub-interval whose
    coefficients are all :math:`\ge 0` (or all :math:`\le 0`) has that sign throughout (convex hull property).
    The curvature is monotone when every piece has the same sign.  A piece whose end values have strictly opposite
    signs contains a sign change; it is bisected down to ``width``.

    Returns
    -------
    True or (Fraction, Fraction)
        ``True`` when the curvature is monotone (non-decreasing or non-increasing) on [0, 1]; otherwise a
        parameter interval ``(a, b)``, ``b - a <= width``, in which :math:`d\kappa/dt` changes sign.

    Notes
    -----
    A root of even multiplicity (``M`` touching zero) does not change the sign; near one the subdivision is
    undecided down to ``max_depth``, and the sign there is settled exactly by Sturm counting (sympy
    ``count_roots`` of the square-free part).
    """
    import sympy as sp

    b0 = monotone_numerator(curve)
    signs: set = set()
    change = None

    def sgn(b):
        if all(q >= 0 for q in b) and any(q > 0 for q in b):
            return 1
        if all(q <= 0 for q in b) and any(q < 0 for q in b):
            return -1
        if all(q == 0 for q in b):
            return 0
        return None

    stack = [(sp.Integer(0), sp.Integer(1), b0, 0)]
    undecided = []
    while stack and change is None:
        a, c, b, depth = stack.pop()
        s = sgn(b)
        if s is not None:
            if s:
                signs.add(s)
            if len(signs) > 1:
                change = "mixed"
            continue
        if b[0] * b[-1] < 0:
            change = (a, c, b)
            break
        if depth >= max_depth:
            undecided.append((a, c))
            continue
        left, right = _split(b)
        m = (a + c) / 2
        stack.append((m, c, right, depth + 1))
        stack.append((a, m, left, depth + 1))
    if change is None and undecided:
        # Exact decision near touching roots: odd-multiplicity roots of M inside the pieces change the sign.
        t = sp.Symbol("t")
        deg = len(b0) - 1
        M = sp.expand(sum(q * sp.binomial(deg, i) * t**i * (1 - t) ** (deg - i) for i, q in enumerate(b0)))
        odd = sp.Integer(1)
        for fac, mult in sp.sqf_list(sp.Poly(M, t))[1]:
            if mult % 2:
                odd *= fac.as_expr()
        P = sp.Poly(odd, t)
        for a, c in undecided:
            if P.degree() > 0 and P.count_roots(a, c) > 0:
                change = (a, c, None)
                break
    if change is None:
        return True
    if change == "mixed":
        return _locate_change(b0, width)
    a, c, b = change
    if b is None:
        return (Fraction(int(a.p), int(a.q)), Fraction(int(c.p), int(c.q)))
    while c - a > width:
        left, right = _split(b)
        m = (a + c) / 2
        if left[-1] == 0:          # M(m) = 0 exactly, between values of opposite sign
            return (Fraction(int(m.p), int(m.q)), Fraction(int(m.p), int(m.q)))
        if left[0] * left[-1] < 0:
            c, b = m, left
        else:
            a, b = m, right
    return (Fraction(int(a.p), int(a.q)), Fraction(int(c.p), int(c.q)))


def _locate_change(b0: list, width: float):
    """Pieces of opposite definite sign exist: find a sign change of the exact polynomial by bisection."""
    import sympy as sp

    t = sp.Symbol("t")
    deg = len(b0) - 1
    M = sp.Poly(sp.expand(sum(q * sp.binomial(deg, i) * t**i * (1 - t) ** (deg - i) for i, q in enumerate(b0))), t)
    # Values at a fine rational grid suffice to bracket, since both signs are attained on sets of positive length.
    grid = [sp.Rational(i, 1024) for i in range(1025)]
    vals = [M.eval(g) for g in grid]
    nz = [(g, v) for g, v in zip(grid, vals) if v != 0]
    for (g0, v0), (g1, v1) in zip(nz[:-1], nz[1:]):
        if v0 * v1 < 0:
            a, c = g0, g1
            while c - a > width:
                m = (a + c) / 2
                vm = M.eval(m)
                if vm == 0:
                    return (Fraction(int(m.p), int(m.q)), Fraction(int(m.p), int(m.q)))
                if vm * M.eval(a) < 0:
                    c = m
                else:
                    a = m
            return (Fraction(int(a.p), int(a.q)), Fraction(int(c.p), int(c.q)))
    raise AssertionError("sign change not bracketed")  # pragma: no cover - both signs were proven


# --------------------------------------------------------------------------------------------------------------
# PH quintic spirals and G2 spiral pairs
# --------------------------------------------------------------------------------------------------------------


def spiral_segment(p0: Sequence[float], heading: float, scale: float, rho: float, phi: float) -> PHQuintic:
    r"""The PH quintic spiral with preimage :math:`\sqrt{a}\,e^{i\theta/2}\,(1, 1, \rho e^{i\varphi})` from ``p0``.

    :math:`w_1 = w_0` makes the curvature vanish at ``t = 0``; then (derived)
    :math:`\kappa(t) = 4\rho\sin\varphi\,t/(a\,|(1-t^2) + \rho e^{i\varphi}t^2|^4)`, of one sign, with
    :math:`\kappa(1) = 4\sin\varphi/(a\rho^3)`, and the tangent turns from ``heading`` to ``heading + 2 phi``.  This
    is a PH quintic spiral with a zero-curvature end, the kind of segment Walton and Meek pair (the parametrization
    by ``rho, phi`` is this module's).  Its curvature is monotone only for
    small enough ``rho`` (at ``t = 1`` it needs :math:`\rho \le \tfrac87\cos\varphi`); :func:`certify_monotone`
    decides it exactly.

    Parameters
    ----------
    heading : float
        Start tangent angle (radians).
    scale : float
        :math:`a > 0` (:math:`|w_0|^2`, the start speed).
    rho, phi : float
        :math:`\rho > 0`, :math:`0 < |\varphi| < \pi/2`.
    """
    if not (scale > 0 and rho > 0 and 0 < abs(phi) < math.pi / 2):
        raise InputError(f"spiral_segment needs scale > 0, rho > 0, 0 < |phi| < pi/2; got {scale}, {rho}, {phi}")
    w0 = math.sqrt(scale) * complex(math.cos(heading / 2), math.sin(heading / 2))
    return PHQuintic(tuple(p0), (w0, w0, w0 * rho * complex(math.cos(phi), math.sin(phi))))


@dataclass(frozen=True, eq=False)
class SpiralPair:
    """Two PH quintic spirals ``first`` (from the start data to the join) and ``second`` (join to end data), meeting
    G2 at ``join`` with zero curvature and tangent angle ``theta_join``; ``energy`` is the total bending energy."""

    first: PHQuintic
    second: PHQuintic
    theta_join: float
    join: np.ndarray
    energy: float

    def position(self, t) -> np.ndarray:
        """Points at ``t`` in [0, 2] (``first`` on [0, 1], ``second`` on [1, 2])."""
        t = np.asarray(t, dtype=float)
        a = self.first.position(np.clip(t, 0, 1))
        b = self.second.position(np.clip(t - 1, 0, 1))
        return np.where((t <= 1)[..., None], a, b)

    def sample(self, n: int = 101) -> np.ndarray:
        return np.vstack([self.first.sample(n), self.second.sample(n)[1:]])


def _unit_angle(d, name) -> float:
    v = _point(d, name)
    if not np.hypot(*v) > 0:
        raise InputError(f"{name} must be a non-zero tangent direction")
    return math.atan2(v[1], v[0])


def _pair_members(P0, P1, th0, k0, th1, k1, thJ, rA, rB):
    """Both spirals for join angle ``thJ`` and shape ratios ``rA, rB`` (scales from the end curvatures)."""
    phiA = (th0 - thJ) / 2          # spiral from the join backwards to P0, heading thJ + pi
    phiB = (th1 - thJ) / 2
    aA = 4 * math.sin(phiA) / (-k0 * rA**3)
    aB = 4 * math.sin(phiB) / (k1 * rB**3)
    return phiA, phiB, aA, aB


def _pair_residual(x, P0, P1, th0, k0, th1, k1, thJ):
    """Closure residual (complex) and its derivatives in log rA, log rB for join angle ``thJ``."""
    K = _kernels()
    rA, rB = math.exp(x[0]), math.exp(x[1])
    phiA, phiB, aA, aB = _pair_members(P0, P1, th0, k0, th1, k1, thJ, rA, rB)
    rot = complex(math.cos(thJ), math.sin(thJ))
    CA, CB = complex(K.spiral_chord(rA, phiA)), complex(K.spiral_chord(rB, phiB))
    F = rot * (aA * CA + aB * CB) - (P1 - P0)
    # d/dlog r of a(r) C(r) with a ~ r^-3: r (a C' - 3 a C / r) = a (r C' - 3 C)
    dA = rot * aA * (rA * complex(K.spiral_chord_drho(rA, phiA)) - 3 * CA)
    dB = rot * aB * (rB * complex(K.spiral_chord_drho(rB, phiB)) - 3 * CB)
    return F, dA, dB


def _pair_newton(P0, P1, th0, k0, th1, k1, thJ, x, tol=1e-14, max_iter=60):
    scale = abs(P1 - P0)
    for _ in range(max_iter):
        F, dA, dB = _pair_residual(x, P0, P1, th0, k0, th1, k1, thJ)
        if abs(F) <= tol * scale:
            return x
        J = np.array([[dA.real, dB.real], [dA.imag, dB.imag]])
        try:
            step = np.linalg.solve(J, [-F.real, -F.imag])
        except np.linalg.LinAlgError:
            return None
        step = np.clip(step, -1.0, 1.0)
        x = x + step
        if not np.all(np.isfinite(x)) or np.any(np.abs(x) > 12):
            return None
    return None


def spiral_pair(p0: Sequence[float], t0: Sequence[float], k0: float, p1: Sequence[float], t1: Sequence[float],
                k1: float, *, theta_join: Optional[float] = None, candidates: int = 48) -> SpiralPair:
    r"""A G2 pair of PH quintic spirals from :math:`(p_0, t_0, \kappa_0)` to :math:`(p_1, t_1, \kappa_1)`.

    After Walton and Meek, "G2 curve design with a pair of Pythagorean hodograph quintic spiral segments", CAGD 24
    (2007): each segment is a PH quintic spiral of :func:`spiral_segment` form, and the two meet at a point of zero
    curvature with common tangent angle :math:`\theta_J`.  The formulation here is this module's own: the first
    segment is the reversal of a spiral leaving the join backwards, with end curvature :math:`\kappa_0`; the second
    leaves the join and ends with curvature :math:`\kappa_1`.  The end curvatures fix each scale,
    :math:`a = 4\sin\varphi/(\kappa\rho^3)`, and closure :math:`p_0 + \text{chord}_1 + \text{chord}_2 = p_1` is
    two real equations in the shape ratios :math:`\rho_1, \rho_2`, solved by Newton (derived Jacobian) for each
    :math:`\theta_J`.

    Existence conditions (checked, each with its own error): :math:`\kappa_0 \ne 0 \ne \kappa_1`; a join angle with
    :math:`0 < \mathrm{sign}(\kappa_0)(\theta_J - \theta_0) < \pi` and :math:`0 < \mathrm{sign}(\kappa_1)(\theta_1 -
    \theta_J) < \pi` (each spiral turns the way its curvature says, by less than pi); closure solvable with
    positive ratios; and both segments' curvature certified monotone (:func:`certify_monotone`).

    Designer's choice.  With ``theta_join`` given, the closure solution of least bending energy for that angle.
    Otherwise ``candidates`` join angles across the admissible interval are tried and the admissible pair of least
    total bending energy is returned.

    Raises
    ------
    InputError
        Naming the existence condition that fails.
    """
    P0, P1 = _c(_point(p0, "p0")), _c(_point(p1, "p1"))
    th0, th1r = _unit_angle(t0, "t0"), _unit_angle(t1, "t1")
    k0, k1 = float(k0), float(k1)
    if not (math.isfinite(k0) and math.isfinite(k1)):
        raise InputError("curvatures must be finite")
    if k0 == 0 or k1 == 0:
        raise InputError("the spiral pair joins at zero curvature, so both end curvatures must be non-zero "
                         "(for a zero end curvature use a single spiral_segment)")
    if P0 == P1:
        raise InputError("p0 and p1 coincide")
    s0, s1 = (1 if k0 > 0 else -1), (1 if k1 > 0 else -1)
    # Admissible join angles over the representatives th1 + 2 pi m.
    intervals = []
    for m in range(-2, 3):
        th1 = th1r + 2 * math.pi * m
        lo0, hi0 = (th0, th0 + math.pi) if s0 > 0 else (th0 - math.pi, th0)
        lo1, hi1 = (th1 - math.pi, th1) if s1 > 0 else (th1, th1 + math.pi)
        lo, hi = max(lo0, lo1), min(hi0, hi1)
        if hi - lo > 1e-9:
            intervals.append((lo, hi, th1))
    if not intervals:
        raise InputError("no join angle makes both segments spirals: the first must turn toward the side of k0 "
                         "and the second toward the side of k1, each by less than pi; change a tangent or the sign "
                         "of a curvature")
    if theta_join is not None:
        tj = float(theta_join)
        pick = [(lo, hi, th1) for lo, hi, th1 in intervals
                if lo < tj - 2 * math.pi * round((tj - 0.5 * (lo + hi)) / (2 * math.pi)) < hi]
        if not pick:
            raise InputError(f"theta_join = {tj:.6g} is outside the admissible join angles "
                             f"{[(round(lo, 6), round(hi, 6)) for lo, hi, _ in intervals]}")
        lo, hi, th1 = pick[0]
        tj -= 2 * math.pi * round((tj - 0.5 * (lo + hi)) / (2 * math.pi))
        tries = [(tj, th1)]
    else:
        tries = [(lo + (hi - lo) * (i + 0.5) / candidates, th1) for lo, hi, th1 in intervals
                 for i in range(candidates)]
    starts = [np.log([a, b]) for a in (0.3, 0.6, 0.9) for b in (0.3, 0.6, 0.9)]
    best = None
    reasons = {"closure": 0, "monotone": 0}
    for tj, th1 in tries:
        seen = []
        for x0 in starts:
            x = _pair_newton(P0, P1, th0, k0, th1, k1, tj, x0)
            if x is None:
                continue
            if any(np.allclose(x, y, atol=1e-8) for y in seen):
                continue
            seen.append(x)
            rA, rB = math.exp(x[0]), math.exp(x[1])
            phiA, phiB, aA, aB = _pair_members(P0, P1, th0, k0, th1, k1, tj, rA, rB)
            J = P0 + complex(math.cos(tj), math.sin(tj)) * aA * complex(_kernels().spiral_chord(rA, phiA))
            A = spiral_segment((J.real, J.imag), tj + math.pi, aA, rA, phiA).reversed()
            B = spiral_segment((J.real, J.imag), tj, aB, rB, phiB)
            # quick necessary test at t = 1 of each spiral, then the exact certificate
            if rA > 8 / 7 * math.cos(phiA) or rB > 8 / 7 * math.cos(phiB) or \
                    certify_monotone(A) is not True or certify_monotone(B) is not True:
                reasons["monotone"] += 1
                continue
            E = A.bending_energy() + B.bending_energy()
            if best is None or E < best.energy:
                best = SpiralPair(first=A, second=B, theta_join=tj, join=np.array([J.real, J.imag]), energy=E)
        if not seen:
            reasons["closure"] += 1
    if best is None:
        raise InputError(
            "no PH quintic spiral pair joins these G2 data: "
            + (f"closure has no solution with positive shape ratios for {reasons['closure']} of {len(tries)} "
               f"join angles, and {reasons['monotone']} solutions found have non-monotone curvature"
               if reasons["monotone"] else "the closure equations have no solution with positive shape ratios")
            + "; move the points apart or together, or change the tangents or curvatures")
    return best
