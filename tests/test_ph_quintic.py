"""Tests of symspiral.curves.ph_quintic against independent evaluations: quadrature, finite differences, exact sympy
polynomials, mpmath at 50 digits."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad
from scipy.special import comb

from symspiral.curves import lcg
from symspiral.errors import InputError
from symspiral.curves.ph import PHCubic, PHQuintic, certify_monotone, ph_quintic_spline, spiral_pair, spiral_segment
from symspiral.curves import ph_quintic as q5

RNG = np.random.default_rng(20261215)


def bernstein(P: np.ndarray, t) -> np.ndarray:
    """Plain Bernstein-basis evaluation, independent of the module's de Casteljau."""
    n = len(P) - 1
    t = np.asarray(t, float)[:, None]
    return sum(comb(n, i) * t**i * (1 - t) ** (n - i) * P[i] for i in range(n + 1))


def random_quintic(rng=RNG) -> PHQuintic:
    w = rng.normal(size=3) + 1j * rng.normal(size=3)
    return PHQuintic(tuple(rng.normal(size=2)), tuple(w))


QUINTICS = [random_quintic() for _ in range(6)]


def w_of(c: PHQuintic, t):
    w0, w1, w2 = c.w
    return w0 * (1 - t) ** 2 + 2 * w1 * t * (1 - t) + w2 * t**2


# ----------------------------------------------------------------------------- derivation

def test_ph_property_symbolic_from_the_control_points():
    """With exact rational w, the hodograph of the Bezier curve on the module's control points has a norm that
    is a polynomial: x'^2 + y'^2 is the square of u^2 + v^2."""
    t = sp.Symbol("t", real=True)
    w = [sp.Rational(3, 2) + sp.I / 3, -sp.Rational(1, 2) + 2 * sp.I, sp.Rational(5, 7) - sp.I]
    D = q5.quintic_derivation()
    sub = {**{D.U[k]: sp.re(w[k]) for k in range(3)}, **{D.V[k]: sp.im(w[k]) for k in range(3)}}
    ctrl = [(X.subs(sub), Y.subs(sub)) for X, Y in D.ctrl]
    bez = [sum(sp.binomial(5, i) * t**i * (1 - t) ** (5 - i) * ctrl[i][j] for i in range(6)) for j in (0, 1)]
    xp, yp = sp.diff(bez[0], t), sp.diff(bez[1], t)
    wt = sp.expand(w[0] * (1 - t) ** 2 + 2 * w[1] * t * (1 - t) + w[2] * t**2)
    sigma = sp.expand(sp.re(wt) ** 2 + sp.im(wt) ** 2)
    assert sp.expand(xp**2 + yp**2 - sigma**2) == 0
    # and the hodograph is w^2
    assert sp.expand(xp + sp.I * yp - wt**2) == 0


def test_control_point_legs_are_the_complex_products():
    c = QUINTICS[0]
    w0, w1, w2 = c.w
    legs = np.array([w0**2 / 5, w0 * w1 / 5, (2 * w1**2 + w0 * w2) / 15, w1 * w2 / 5, w2**2 / 5])
    d = np.diff(c.control_points, axis=0)
    assert np.allclose(d[:, 0] + 1j * d[:, 1], legs, rtol=0, atol=1e-14)


@pytest.mark.parametrize("c", QUINTICS)
def test_position_is_the_integral_of_w_squared(c):
    t = np.linspace(0, 1, 7)
    ref = [c.p0[0] + 1j * c.p0[1] + complex(quad(lambda s: (w_of(c, s) ** 2).real, 0, x, epsabs=1e-14)[0],
                                            quad(lambda s: (w_of(c, s) ** 2).imag, 0, x, epsabs=1e-14)[0])
           for x in t]
    got = c.position(t)
    assert np.allclose(got[:, 0] + 1j * got[:, 1], ref, rtol=0, atol=1e-12)
    assert np.allclose(bernstein(c.control_points, t), got, atol=1e-13)


@pytest.mark.parametrize("c", QUINTICS)
def test_arclength_against_quadrature_of_the_speed(c):
    for x in (0.3, 0.77, 1.0):
        ref = quad(lambda s: np.hypot(*c.hodograph(s)), 0, x, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
        assert abs(float(c.arclength(x)) - ref) <= 1e-12 * max(1.0, ref)
    s = np.linspace(0, c.length, 9)
    assert np.allclose(c.arclength(c.parameter_at_arclength(s)), s, atol=1e-12 * c.length)


@pytest.mark.parametrize("c", QUINTICS)
def test_curvature_against_finite_differences_of_the_position(c):
    t = np.linspace(0.1, 0.9, 9)
    h = 1e-4
    P = [c.position(t + k * h) for k in (-2, -1, 0, 1, 2)]
    d1 = (P[0] - 8 * P[1] + 8 * P[3] - P[4]) / (12 * h)
    d2 = (-P[0] + 16 * P[1] - 30 * P[2] + 16 * P[3] - P[4]) / (12 * h * h)
    kfd = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    k = c.curvature(t)
    # FD error ~ h^4 f^(5) + eps/h^2: about 1e-7 relative here
    assert np.allclose(k, kfd, rtol=1e-6, atol=1e-6 * np.max(np.abs(k)))
    T, Nrm = c.tangent(t), c.normal(t)
    assert np.allclose(T, d1 / np.hypot(d1[:, 0], d1[:, 1])[:, None], atol=1e-9)
    assert np.allclose(np.einsum("ij,ij->i", T, Nrm), 0, atol=1e-15)


@pytest.mark.parametrize("c", QUINTICS[:3])
def test_bending_energy_and_rotation_index_in_mpmath(c):
    mpmath.mp.dps = 30
    w = [mpmath.mpc(z.real, z.imag) for z in c.w]

    def hod(t):
        wt = w[0] * (1 - t) ** 2 + 2 * w[1] * t * (1 - t) + w[2] * t**2
        dw = 2 * (w[1] - w[0]) * (1 - t) + 2 * (w[2] - w[1]) * t
        return wt**2, 2 * wt * dw            # r', r''

    def kds(t):   # kappa |r'| from det(r', r'')/|r'|^3
        a, b = hod(t)
        return (a.real * b.imag - a.imag * b.real) / abs(a) ** 2

    def k2ds(t):
        a, b = hod(t)
        return (a.real * b.imag - a.imag * b.real) ** 2 / abs(a) ** 5

    E = mpmath.quad(k2ds, [0, 0.25, 0.5, 0.75, 1])
    R = mpmath.quad(lambda t: abs(kds(t)), [0, *sorted(c._inflections()), 1]) / (2 * mpmath.pi)
    Th = mpmath.quad(kds, [0, 0.5, 1])
    mpmath.mp.dps = 15
    assert abs(c.bending_energy() - float(E)) <= 1e-11 * float(E)
    assert abs(c.absolute_rotation_index - float(R)) <= 1e-11 * max(1.0, float(R))
    assert abs(c.turning_angle - float(Th)) <= 1e-11 * max(1.0, abs(float(Th)))


@pytest.mark.parametrize("c", QUINTICS[:3])
@pytest.mark.parametrize("d", [0.05, -0.2])
def test_offset_is_rational_of_degree_9_at_distance_d(c, d):
    off = c.offset(d)
    assert off.weights.shape == (10,) and off.weighted_points.shape == (10, 2)
    t = np.linspace(0, 1, 13)
    assert np.allclose(off.position(t) - c.position(t), d * c.normal(t), atol=1e-12)
    # independent: the rational Bezier formula with plain Bernstein polynomials
    num = bernstein(off.weighted_points, t)
    den = bernstein(off.weights[:, None], t)
    assert np.allclose(num / den, off.position(t), atol=1e-12)


def test_a_degree_elevated_cubic_is_the_ph_cubic():
    """w linear written as a quadratic, (a, (a+b)/2, b), is the PH cubic with u0 = a, w1 = b."""
    cub = PHCubic((0.3, -0.2), 0.0, 1.3, 0.8, 0.9)
    a, b = complex(cub.u0, 0), complex(cub.u1, cub.v1)
    qu = PHQuintic(cub.p0, (a, (a + b) / 2, b))
    t = np.linspace(0, 1, 11)
    assert np.allclose(qu.position(t), cub.position(t), atol=1e-14)
    assert np.allclose(qu.curvature(t), cub.curvature(t), rtol=1e-13)
    assert abs(qu.length - cub.length) <= 1e-14
    assert np.allclose(qu.offset(0.1).position(t), cub.offset(0.1).position(t), atol=1e-13)
    rq, rc = lcg.analyze(qu), lcg.analyze(cub)
    ok = np.isfinite(rc.slope)
    assert np.allclose(rq.slope[ok], rc.slope[ok], rtol=1e-7)
    assert abs(rq.fitted_slope - rc.fitted_slope) <= 1e-9


def test_reversal_is_the_same_curve_backwards():
    c = QUINTICS[1]
    r = c.reversed()
    t = np.linspace(0, 1, 9)
    assert np.allclose(r.position(t), c.position(1 - t), atol=1e-13)
    assert np.allclose(r.curvature(t), -c.curvature(1 - t), rtol=1e-12)


def test_bad_input():
    with pytest.raises(InputError, match="cusp"):
        PHQuintic((0, 0), (0, 1, 1))
    with pytest.raises(InputError, match="finite"):
        PHQuintic((0, math.nan), (1, 1, 1))
    with pytest.raises(InputError, match="non-zero"):
        PHQuintic.hermite((0, 0), (1, 0), (0, 0), (1, 0))


# ----------------------------------------------------------------------------- Hermite interpolation

HERMITE_DATA = [
    ((0, 0), (1, 0), (1, 1), (1, -1)),
    ((0.5, -1), (2.5, 0.3), (1.0, 2.0), (2.0, -0.5)),
    ((0, 0), (3, 1), (4, 0), (2, 2)),
    ((1, 1), (0, 2), (-1, 0), (0, 3)),
]


@pytest.mark.parametrize("data", HERMITE_DATA)
def test_hermite_end_conditions_for_all_four(data):
    p0, p1, d0, d1 = (np.asarray(x, float) for x in data)
    sols = PHQuintic.hermite_all(p0, p1, d0, d1)
    assert len(sols) == 4
    scale = max(1.0, float(np.max(np.abs([p0, p1, d0, d1]))))
    for s in sols:
        c = s.curve
        assert np.allclose(c.position(np.array([0.0, 1.0])), [p0, p1], rtol=0, atol=1e-13 * scale)
        assert np.allclose(c.hodograph(np.array([0.0, 1.0])), [d0, d1], rtol=0, atol=1e-13 * scale)
    # four different curves
    mids = np.array([s.curve.position(0.5) for s in sols])
    assert np.min([np.hypot(*(a - b)) for i, a in enumerate(mids) for b in mids[i + 1:]]) > 1e-6


def test_hermite_matches_an_exact_sympy_solution():
    """Solve the Hermite system exactly (sympy, algebraic numbers) and compare all four with 30-digit values."""
    W0, W1, W2 = sp.symbols("W0 W1 W2")
    p0, p1, d0, d1 = 0, 2 + sp.I, 1 + sp.I, 2 - sp.I
    t = sp.Symbol("t")
    exact = []
    for s2 in (1, -1):
        w0, w2 = sp.sqrt(d0), s2 * sp.sqrt(d1)
        w = w0 * (1 - t) ** 2 + 2 * W1 * t * (1 - t) + w2 * t**2
        eq = sp.integrate(sp.expand(w**2), (t, 0, 1)) - (p1 - p0)
        for r in sp.solve(eq, W1):
            exact.append(complex(sp.N(r, 30)))
    got = [s.curve.w[1] for s in PHQuintic.hermite_all((0, 0), (2, 1), (1, 1), (2, -1))]
    for g in got:
        assert min(abs(g - e) for e in exact) <= 1e-14 * max(1.0, abs(g))


def test_hermite_choice_is_smallest_rotation_index_then_energy():
    for data in HERMITE_DATA:
        sols = PHQuintic.hermite_all(*data)
        c = PHQuintic.hermite(*data)
        chosen = next(s for s in sols if s.curve == c)
        assert chosen.rotation_index <= min(s.rotation_index for s in sols) + 1e-9
        ties = [s for s in sols if s.rotation_index <= chosen.rotation_index + 1e-9]
        assert chosen.energy == min(s.energy for s in ties)


def test_hermite_good_solution_follows_the_cubic_hermite_interpolant():
    """On mild data the chosen quintic stays close to the ordinary cubic Hermite curve; the other three do not."""
    p0, p1, d0, d1 = np.array([0.0, 0]), np.array([3.0, 1]), np.array([3.0, 1.5]), np.array([3.0, -0.5])
    cubic = np.array([p0, p0 + d0 / 3, p1 - d1 / 3, p1])
    t = np.linspace(0, 1, 201)
    ref = bernstein(cubic, t)
    chord = float(np.hypot(*(p1 - p0)))
    good = PHQuintic.hermite(p0, p1, d0, d1)
    dev = lambda c: float(np.max(np.hypot(*(c.position(t) - ref).T)))   # noqa: E731
    assert dev(good) < 0.02 * chord
    others = [s.curve for s in PHQuintic.hermite_all(p0, p1, d0, d1) if s.curve != good]
    assert len(others) == 3 and min(dev(c) for c in others) > 0.2 * chord


def test_hermite_is_invariant_under_rigid_motion_and_scaling():
    p0, p1, d0, d1 = (np.asarray(x, float) for x in HERMITE_DATA[1])
    a, k, shift = 0.7, 2.5, np.array([1.0, -3.0])
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    c = PHQuintic.hermite(p0, p1, d0, d1)
    g = PHQuintic.hermite(k * R @ p0 + shift, k * R @ p1 + shift, k * R @ d0, k * R @ d1)
    t = np.linspace(0, 1, 9)
    assert np.allclose(g.position(t), k * c.position(t) @ R.T + shift, atol=1e-12)
    assert abs(g.absolute_rotation_index - c.absolute_rotation_index) <= 1e-12
    assert abs(g.bending_energy() * k - c.bending_energy()) <= 1e-10 * c.bending_energy()


def test_hermite_end_conditions_on_random_data():
    rng = np.random.default_rng(7)
    for _ in range(25):
        p0, p1, d0, d1 = rng.normal(size=(4, 2)) * [[1], [3], [2], [2]]
        for s in PHQuintic.hermite_all(p0, p1, d0, d1):
            c = s.curve
            scale = max(1.0, float(np.max(np.abs([p0, p1, d0, d1]))))
            assert np.allclose(c.position(np.array([0.0, 1.0])), [p0, p1], rtol=0, atol=1e-13 * scale)
            assert np.allclose(c.hodograph(np.array([0.0, 1.0])), [d0, d1], rtol=0, atol=1e-13 * scale)


def test_hermite_reversed_data_gives_the_reversed_curve():
    p0, p1, d0, d1 = (np.asarray(x, float) for x in HERMITE_DATA[1])
    c = PHQuintic.hermite(p0, p1, d0, d1)
    r = PHQuintic.hermite(p1, p0, -d1, -d0)
    t = np.linspace(0, 1, 11)
    assert np.allclose(r.position(t), c.position(1 - t), atol=1e-12)
    assert abs(r.absolute_rotation_index - c.absolute_rotation_index) <= 1e-12


# ----------------------------------------------------------------------------- C2 splines

def _second_derivatives(spl):
    cp = spl.control_points
    start = 20 * (cp[:, 2] - 2 * cp[:, 1] + cp[:, 0])
    end = 20 * (cp[:, 5] - 2 * cp[:, 4] + cp[:, 3])
    return start, end


def test_spline_equation_jacobian_against_finite_differences():
    K = q5._kernels()
    z = np.array([0.7 + 0.2j, 1.1 - 0.4j, 0.9 + 0.5j])
    dp = 0.3 + 1.2j
    J = K.spline_df(*z)
    h = 1e-7
    for k in range(3):
        for direction in (1, 1j):   # holomorphic: the same derivative along both directions
            e = np.zeros(3, complex)
            e[k] = h * direction
            fd = (K.spline_f(*(z + e), dp) - K.spline_f(*(z - e), dp)) / (2 * h * direction)
            assert abs(fd - J[k]) <= 1e-7 * max(1.0, abs(J[k]))


@pytest.mark.parametrize("n", [1, 2, 5, 40])
def test_open_spline_interpolates_and_is_c2(n):
    T = np.linspace(0, 2 * np.pi, n + 1)
    P = np.c_[T, np.sin(T) + 0.1 * np.cos(3 * T)]
    spl = ph_quintic_spline(P)
    assert np.allclose(spl.position(np.arange(n + 1.0)), P, rtol=0, atol=1e-13 * 7)
    h = spl.hodograph(np.arange(n + 1.0))
    ends = np.array([s.hodograph(np.array([0.0, 1.0])) for s in spl.spans])
    assert np.allclose(ends[1:, 0], ends[:-1, 1], atol=1e-13)          # C1
    a, b = _second_derivatives(spl)
    assert np.allclose(a[1:], b[:-1], atol=1e-11)                       # C2
    assert np.allclose(h[0], spl.spans[0].hodograph(0.0))
    assert spl.iterations <= 8 and spl.residual <= 1e-14


def test_open_spline_with_given_end_derivatives():
    P = np.array([[0, 0], [1, 0.6], [2, 0.8], [3, 0.5]])
    d0, d1 = np.array([1.0, 1.0]), np.array([1.0, -0.5])
    spl = ph_quintic_spline(P, d0=d0, d1=d1)
    assert np.allclose(spl.hodograph(np.array([0.0, 3.0])), [d0, d1], atol=1e-13)
    with pytest.raises(InputError, match="both end derivatives"):
        ph_quintic_spline(P, d0=d0)


def test_closed_spline_is_periodic_c2_and_has_the_good_branch():
    th = np.linspace(0, 2 * np.pi, 10)[:-1]
    P = np.c_[2 * np.cos(th), np.sin(th)]
    spl = ph_quintic_spline(P, closed=True)
    n = len(P)
    assert spl.points.shape == (n + 1, 2)
    assert np.allclose(spl.position(np.arange(n + 1.0)), np.vstack([P, P[:1]]), atol=1e-13)
    h = spl.hodograph(np.array([0.0, float(n)]))
    assert np.allclose(h[0], h[1], atol=1e-13)
    a, b = _second_derivatives(spl)
    assert np.allclose(a[0], b[-1], atol=1e-11) and np.allclose(a[1:], b[:-1], atol=1e-11)
    # one turn of the tangent: the preimage closes with the opposite sign, z_{k+n} = -z_k
    assert np.allclose(spl.w[0, 0], -spl.w[-1, 2], atol=1e-13)
    # the ellipse's spline is convex (curvature of one sign) and turns once
    k = spl.curvature(np.linspace(0, n, 50 * n))
    assert np.all(k > 0)
    assert abs(sum(s.turning_angle for s in spl.spans) - 2 * np.pi) < 1e-10
    # and it is close to the ellipse
    T = np.linspace(0, n, 400)
    Q = spl.position(T)
    assert np.max(np.abs((Q[:, 0] / 2) ** 2 + Q[:, 1] ** 2 - 1)) < 0.02


def test_closed_spline_with_even_turning_keeps_the_preimage_sign():
    """A figure-eight turns 0 times in total: the preimage closes with z_{k+n} = +z_k."""
    th = np.linspace(0, 2 * np.pi, 13)[:-1]
    P = np.c_[np.sin(th), np.sin(th) * np.cos(th)]
    spl = ph_quintic_spline(P, closed=True)
    assert np.allclose(spl.position(np.arange(13.0)), np.vstack([P, P[:1]]), atol=1e-13)
    assert abs(sum(s.turning_angle for s in spl.spans)) < 1e-9
    assert np.allclose(spl.w[0, 0], spl.w[-1, 2], atol=1e-13)


def test_spline_is_invariant_under_similarity():
    P = np.array([[0, 0], [1, 0.6], [2, 0.8], [3, 0.5], [4, 1.2]])
    a, k, shift = -1.1, 0.3, np.array([5.0, 2.0])
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    for closed in (False, True):
        s1 = ph_quintic_spline(P, closed=closed)
        s2 = ph_quintic_spline(k * P @ R.T + shift, closed=closed)
        T = np.linspace(0, s1.n_spans, 57)
        assert np.allclose(s2.position(T), k * s1.position(T) @ R.T + shift, atol=1e-12)
        assert np.allclose(s2.curvature(T), s1.curvature(T) / k, rtol=1e-10)


def test_spline_follows_the_cubic_and_scales_linearly():
    from scipy.interpolate import CubicSpline

    n = 2000
    T = np.linspace(0, 20, n + 1)
    P = np.c_[T, np.sin(T)]
    spl = ph_quintic_spline(P)
    cs = CubicSpline(np.arange(n + 1.0), P, axis=0, bc_type="not-a-knot")
    tt = np.linspace(0, n, 10 * n + 1)
    assert np.max(np.abs(spl.position(tt) - cs(tt))) < 1e-4
    assert spl.iterations <= 6


def test_spline_errors():
    with pytest.raises(InputError, match="coincide"):
        ph_quintic_spline([[0, 0], [1, 1], [1, 1], [2, 0]])
    with pytest.raises(InputError, match="do not repeat"):
        ph_quintic_spline([[0, 0], [1, 0], [0, 1], [0, 0]], closed=True)
    with pytest.raises(InputError, match="at least 3"):
        ph_quintic_spline([[0, 0], [1, 0]], closed=True)
    with pytest.raises(InputError, match="parameter"):
        ph_quintic_spline([[0, 0], [1, 0]]).position(1.5)


# ----------------------------------------------------------------------------- monotone curvature certificate

def _M_mpmath(c: PHQuintic, t):
    """dkappa/dt (numerator sign) in mpmath at 50 digits from the hodograph, independent of the module."""
    mpmath.mp.dps = 50
    w = [mpmath.mpc(z.real, z.imag) for z in c.w]
    t = mpmath.mpf(t)

    def kappa(x):
        wt = w[0] * (1 - x) ** 2 + 2 * w[1] * x * (1 - x) + w[2] * x**2
        dw = 2 * (w[1] - w[0]) * (1 - x) + 2 * (w[2] - w[1]) * x
        a, b = wt**2, 2 * wt * dw
        return (a.real * b.imag - a.imag * b.real) / abs(a) ** 3

    return mpmath.diff(kappa, t)


def test_certificate_agrees_with_exact_roots_on_random_quintics():
    for c in QUINTICS:
        res = certify_monotone(c)
        coeffs = q5.monotone_numerator(c)
        t = sp.Symbol("t")
        M = sp.Poly(sum(b * sp.binomial(5, i) * t**i * (1 - t) ** (5 - i) for i, b in enumerate(coeffs)), t)
        # exact real-root isolation (sympy): odd-multiplicity roots inside (0, 1) are the sign changes
        n_change = sum(1 for _, mult in M.intervals(inf=0, sup=1) if mult % 2 == 1)
        if res is True:
            assert n_change == 0
        else:
            a, b = res
            assert n_change >= 1 and 0 <= a <= b <= 1 and b - a <= 2.0**-30
            s0, s1 = _M_mpmath(c, float(a) - 1e-7), _M_mpmath(c, float(b) + 1e-7)
            assert s0 * s1 < 0


def test_certificate_catches_what_dense_sampling_misses():
    """A quintic whose curvature turns back on a stretch about 2e-4 long: 1001 uniform samples look monotone."""
    c = PHQuintic((0, 0), (1.0, 1.06056011 - 0.4984923j, 0.62616985 - 0.95345398j))
    k = c.curvature(np.linspace(0, 1, 1001))
    assert np.all(np.diff(k) > 0)                      # sampling says: increasing
    res = certify_monotone(c)
    assert res is not True
    a, b = (float(x) for x in res)
    # mpmath: dkappa/dt is positive at the ends and negative just inside the reported interval's neighbourhood
    assert _M_mpmath(c, 0.0) > 0 and _M_mpmath(c, 1.0) > 0
    grid = np.linspace(a - 5e-4, b + 5e-4, 2001)
    vals = [_M_mpmath(c, x) for x in grid]
    assert min(vals) < 0
    neg = grid[[v < 0 for v in vals]]
    assert neg.min() - 1e-6 <= a <= neg.max() + 1e-6 or neg.min() - 1e-6 <= b <= neg.max() + 1e-6
    assert neg.max() - neg.min() < 5e-4


def test_certificate_on_ph_cubics():
    c = PHCubic((0, 0), 0.0, 1.0, 0.9, 0.8)
    t_star = c.curvature_extremum
    res = certify_monotone(c)
    if 0 < t_star < 1:
        assert res is not True and float(res[0]) <= t_star <= float(res[1])
    else:
        assert res is True
    c2 = PHCubic((0, 0), 0.0, 1.0, 2.0, 0.3)   # t* < 0: monotone
    assert c2.curvature_extremum < 0 and certify_monotone(c2) is True
    with pytest.raises(InputError):
        certify_monotone(np.zeros((4, 2)))


@pytest.mark.parametrize("rho,phi", [(0.5, 0.6), (0.9, 0.3), (1.1, 0.6), (0.3, 1.2)])
def test_spiral_segment_curvature_and_certificate(rho, phi):
    c = spiral_segment((0, 0), 0.4, 1.7, rho, phi)
    assert abs(float(c.curvature(0.0))) < 1e-15
    assert abs(float(c.curvature(1.0)) - 4 * math.sin(phi) / (1.7 * rho**3)) < 1e-12
    assert abs(c.turning_angle - 2 * phi) < 1e-12
    res = certify_monotone(c)
    tt = np.linspace(0, 1, 2001)
    sampled = bool(np.all(np.diff(c.curvature(tt)) >= 0))
    if rho > 8 / 7 * math.cos(phi):
        assert res is not True and not sampled
    if res is True:
        assert sampled


# ----------------------------------------------------------------------------- spiral pairs

def constructed_pair(thJ, J, aA, rA, phA, aB, rB, phB):
    """A pair built from its parts (join angle and point, scale, shape ratio, half-turn of each spiral) and the
    G2 data at its ends, so that spiral_pair has a known solution to recover."""
    A = spiral_segment(J, thJ + math.pi, aA, rA, phA).reversed()
    B = spiral_segment(J, thJ, aB, rB, phB)
    data = (A.position(0.0), A.tangent(0.0), float(A.curvature(0.0)),
            B.position(1.0), B.tangent(1.0), float(B.curvature(1.0)))
    return A, B, data


PAIR_PARTS = [
    (0.5, (1, 1), 1.0, 0.6, 0.4, 1.5, 0.7, -0.5),     # C-shape, both curvatures negative
    (0.5, (1, 1), 1.0, 0.6, -0.4, 1.5, 0.7, 0.5),     # C-shape, both positive (the mirror image)
    (0.2, (0, 0), 2.0, 0.8, 0.7, 0.5, 0.5, 0.9),      # S-shape, k0 < 0 < k1
    (-1.0, (0, 0), 1.0, 0.5, -0.3, 1.0, 0.9, -0.2),   # S-shape, k0 > 0 > k1
]
PAIR_DATA = [constructed_pair(*p)[2] for p in PAIR_PARTS]


@pytest.mark.parametrize("parts", PAIR_PARTS)
def test_spiral_pair_recovers_a_constructed_pair(parts):
    A, B, data = constructed_pair(*parts)
    assert certify_monotone(A) is True and certify_monotone(B) is True
    pr = spiral_pair(*data, theta_join=parts[0])
    E = A.bending_energy() + B.bending_energy()
    assert pr.energy <= E * (1 + 1e-12)
    if abs(pr.energy - E) <= 1e-9 * E:      # the same closure solution: the same curves
        t = np.linspace(0, 1, 7)
        assert np.allclose(pr.first.position(t), A.position(t), atol=1e-11)
        assert np.allclose(pr.second.position(t), B.position(t), atol=1e-11)
    free = spiral_pair(*data)
    assert free.energy <= pr.energy * (1 + 1e-12) + 1e-3 * pr.energy   # the scan's grid is 1/48 of the interval


@pytest.mark.parametrize("data", PAIR_DATA)
def test_spiral_pair_meets_the_g2_data(data):
    p0, t0, k0, p1, t1, k1 = data
    pr = spiral_pair(*data)
    A, B = pr.first, pr.second
    u = lambda v: np.asarray(v, float) / np.hypot(*v)   # noqa: E731
    assert np.allclose(A.position(0.0), p0, atol=1e-13) and np.allclose(B.position(1.0), p1, atol=1e-12)
    assert np.allclose(A.tangent(0.0), u(t0), atol=1e-13) and np.allclose(B.tangent(1.0), u(t1), atol=1e-13)
    assert abs(float(A.curvature(0.0)) - k0) <= 1e-12 * abs(k0)
    assert abs(float(B.curvature(1.0)) - k1) <= 1e-12 * abs(k1)
    # G2 join at zero curvature
    assert np.allclose(A.position(1.0), B.position(0.0), atol=1e-13)
    assert np.allclose(A.tangent(1.0), B.tangent(0.0), atol=1e-13)
    assert abs(float(A.curvature(1.0))) < 1e-13 and abs(float(B.curvature(0.0))) < 1e-13
    # each segment a spiral: mpmath finds no sign change of dkappa/dt on a fine grid, and one sign of kappa
    for seg in (A, B):
        vals = [float(_M_mpmath(seg, x)) for x in np.linspace(1e-6, 1 - 1e-6, 101)]
        assert all(v >= 0 for v in vals) or all(v <= 0 for v in vals)
        k = seg.curvature(np.linspace(0.01, 0.99, 99))
        assert np.all(k > 0) or np.all(k < 0)
        assert certify_monotone(seg) is True


def test_spiral_pair_s_shape_exists_and_is_smooth():
    pr = spiral_pair(*PAIR_DATA[3])
    k = np.concatenate([pr.first.curvature(np.linspace(0, 1, 200)), pr.second.curvature(np.linspace(0, 1, 200))])
    assert np.all(np.diff(k) <= 1e-12)      # S-shape: curvature decreases from k0 through 0 to k1


def test_spiral_pair_with_a_given_join_angle():
    best = spiral_pair(*PAIR_DATA[0])
    again = spiral_pair(*PAIR_DATA[0], theta_join=best.theta_join)
    assert abs(again.energy - best.energy) <= 1e-9 * best.energy
    with pytest.raises(InputError, match="outside the admissible"):
        spiral_pair(*PAIR_DATA[0], theta_join=2.0)


def test_spiral_pair_existence_errors():
    with pytest.raises(InputError, match="non-zero"):
        spiral_pair((0, 0), (1, 0), 0.0, (3, 1), (1, 0), -1.0)
    with pytest.raises(InputError, match="coincide"):
        spiral_pair((0, 0), (1, 0), 1.0, (0, 0), (1, 0), -1.0)
    # both curvatures turn left but the end tangent is turned right by almost pi: no admissible join
    with pytest.raises(InputError):
        spiral_pair((0, 0), (1, 0), 1.0, (3, 0), (-1, -0.01), 1.0)
    # far too close for these curvatures: closure fails
    with pytest.raises(InputError, match="no PH quintic spiral pair"):
        spiral_pair((0, 0), (1, 0), 1.0, (1e-3, 0), (1, 0), -1.0)


@pytest.mark.parametrize("eps", [1e-3, 1e-7])
def test_bending_energy_near_a_cusp_in_mpmath(eps):
    """A tiny start derivative makes the integrand peak at t = 0; graded panels still reach 1e-12 (mpmath truth)."""
    c = PHQuintic.hermite((0, 0), (1, 0), (eps, eps), (1, -1))
    mpmath.mp.dps = 30
    w = [mpmath.mpc(z.real, z.imag) for z in c.w]

    def k2ds(t):
        wt = w[0] * (1 - t) ** 2 + 2 * w[1] * t * (1 - t) + w[2] * t**2
        dw = 2 * (w[1] - w[0]) * (1 - t) + 2 * (w[2] - w[1]) * t
        a, b = wt**2, 2 * wt * dw
        return (a.real * b.imag - a.imag * b.real) ** 2 / abs(a) ** 5

    ref = float(mpmath.quad(k2ds, [0, 1e-8, 1e-6, 1e-4, 1e-2, 0.1, 1]))
    mpmath.mp.dps = 15
    assert abs(c.bending_energy() - ref) <= 1e-12 * ref


# ----------------------------------------------------------------------------- Hermite: robust on random data


def _farouki_neff(p0, p1, d0, d1):
    """The four Hermite preimages, written out here independently of the module (Farouki & Neff 1995): w0² = d0,
    w2² = d1, and ∫_0^1 w² dt = (3w0² + 3w2² + 2w1² + 3w0w1 + 3w1w2 + w0w2)/15 = p1 − p0 (the Bernstein products
    ∫B0² = ∫B2² = 1/5, ∫B1² = 2/15, ∫B0B1 = ∫B1B2 = 1/10, ∫B0B2 = 1/30) is a quadratic in w1."""
    P0, P1, D0, D1 = (complex(*v) for v in (p0, p1, d0, d1))
    w0 = np.sqrt(D0)
    out = []
    for w2 in (np.sqrt(D1), -np.sqrt(D1)):
        for w1 in np.roots([2, 3 * (w0 + w2), 3 * w0**2 + 3 * w2**2 + w0 * w2 - 15 * (P1 - P0)]):
            out.append((w0, complex(w1), w2))
    return out


def _energy_by_quad(w):
    """∫ κ² ds = ∫_0^1 (x'y'' − y'x'')² / |r'|^5 dt, scipy's adaptive quadrature, split at the real parts of the
    roots of w (where a near-cusp makes the integrand peak)."""
    w0, w1, w2 = w

    def f(t):
        wt = w0 * (1 - t) ** 2 + 2 * w1 * t * (1 - t) + w2 * t**2
        dw = 2 * (w1 - w0) * (1 - t) + 2 * (w2 - w1) * t
        a, b = wt**2, 2 * wt * dw
        return (a.real * b.imag - a.imag * b.real) ** 2 / abs(a) ** 5

    roots = np.roots([w0 - 2 * w1 + w2, 2 * (w1 - w0), w0])
    pts = sorted({min(max(z.real, 0.0), 1.0) for z in roots} - {0.0, 1.0})
    return quad(f, 0, 1, points=pts or None, limit=400, epsabs=0, epsrel=1e-12)[0]


def test_hermite_never_raises_on_random_data_and_matches_farouki_neff():
    """1,000 random Hermite data: hermite_all returns the four interpolants of an independent Farouki–Neff
    construction (up to the sign of w), with closed-form energies that agree with adaptive quadrature; hermite
    returns a regular one.  (Before: 3 in 30 such inputs raised ConvergenceError.)"""
    rng = np.random.default_rng(1995)
    worst = 0.0
    for _ in range(1000):
        p0, p1 = rng.normal(size=2), rng.normal(size=2)
        d0, d1 = rng.normal(size=2) * 2, rng.normal(size=2) * 2
        sols = PHQuintic.hermite_all(p0, p1, d0, d1)
        ref = _farouki_neff(p0, p1, d0, d1)
        scale = max(abs(z) for w in ref for z in w)
        for s in sols:
            w = np.array(s.curve.w)
            dist = min(min(np.abs(w - np.array(r)).max(), np.abs(w + np.array(r)).max()) for r in ref)
            assert dist <= 1e-12 * scale
            if s.near_cusp:
                assert s.energy == math.inf and s.curve.cusp_distance() <= 1e-6
                continue
            E = _energy_by_quad(s.curve.w)
            worst = max(worst, abs(s.energy - E) / E)
        chosen = PHQuintic.hermite(p0, p1, d0, d1)
        best = next(s for s in sols if s.curve == chosen)
        assert not best.near_cusp
        assert best.rotation_index <= min(s.rotation_index for s in sols if not s.near_cusp) + 1e-9
    assert worst <= 1e-10  # scipy's quad at epsrel 1e-12 against the closed form: measured 5.0e-12


def test_hermite_issue_example_and_a_near_cusp_candidate():
    """The input that used to raise: four answers, the near-cusp one (a root of w 2.5e-4 from [0, 1]) with its
    large finite energy checked in mpmath; a candidate built with a root of w 1e-9 from t = 0.5 is flagged."""
    sols = PHQuintic.hermite_all((0, 0), (1, 0), (1.2429, 0.2835), (1.7735, -0.2650))
    assert len(sols) == 4 and not any(s.near_cusp for s in sols)
    peak = max(sols, key=lambda s: s.energy)
    mpmath.mp.dps = 40
    w = [mpmath.mpc(z.real, z.imag) for z in peak.curve.w]

    def k2ds(t):
        wt = w[0] * (1 - t) ** 2 + 2 * w[1] * t * (1 - t) + w[2] * t**2
        dw = 2 * (w[1] - w[0]) * (1 - t) + 2 * (w[2] - w[1]) * t
        a, b = wt**2, 2 * wt * dw
        return (a.real * b.imag - a.imag * b.real) ** 2 / abs(a) ** 5

    c0 = min(max(min(np.roots([peak.curve.w[0] - 2 * peak.curve.w[1] + peak.curve.w[2],
                               2 * (peak.curve.w[1] - peak.curve.w[0]), peak.curve.w[0]]),
                     key=lambda z: abs(z.imag)).real, 0), 1)
    cuts = sorted({0.0, 1.0, c0, *[c0 + s * 1e-4 * 2.0**k for k in range(-8, 12) for s in (-1, 1)
                                   if 0 < c0 + s * 1e-4 * 2.0**k < 1]})
    ref = float(mpmath.quad(k2ds, cuts))
    mpmath.mp.dps = 15
    assert ref > 1e9 and abs(peak.energy - ref) <= 1e-12 * ref
    assert PHQuintic.hermite((0, 0), (1, 0), (1.2429, 0.2835), (1.7735, -0.2650)).absolute_rotation_index < 0.1
    # a curve whose preimage vanishes 1e-9 off t = 0.5, fed back as Hermite data: that candidate is flagged
    z = 0.5 + 1e-9j
    w = (1.0 * (0 - z) * (0 - 1.3 - 0.2j), None, 1.0 * (1 - z) * (1 - 1.3 - 0.2j))
    mid = 1.0 * (0.5 - z) * (0.5 - 1.3 - 0.2j)  # w(1/2) = (w0 + 2w1 + w2)/4
    w = (w[0], (4 * mid - w[0] - w[2]) / 2, w[2])
    c = PHQuintic((0.0, 0.0), w)
    ends = c.position(np.array([0.0, 1.0]))
    hod = c.hodograph(np.array([0.0, 1.0]))
    sols = PHQuintic.hermite_all(ends[0], ends[1], hod[0], hod[1])
    flagged = [s for s in sols if s.near_cusp]
    assert len(flagged) >= 1 and all(s.energy == math.inf for s in flagged)
    assert any(np.allclose(s.curve.position(np.linspace(0, 1, 5)), c.position(np.linspace(0, 1, 5)), atol=1e-9)
               for s in flagged)
    assert not PHQuintic.hermite(ends[0], ends[1], hod[0], hod[1]).cusp_distance() <= 1e-6
