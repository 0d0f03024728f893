"""Tests of symspiral.curves.ph against independent evaluations (Katayama, Yoshida, Saito, eqs. (1)-(13))."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import comb

from symspiral.curves import ph
from symspiral.errors import InputError
from symspiral.curves.ph import PHCubic

FAST = settings(max_examples=40, deadline=None)


def tri(k: float, h: float, theta: float, heading: float = 0.3, p0=(0.5, -1.0)):
    """P0, V, P3 with |P0V| = k, |VP3| = h and signed turning angle theta."""
    p0 = np.asarray(p0, float)
    T = np.array([math.cos(heading), math.sin(heading)])
    E = np.array([math.cos(heading + theta), math.sin(heading + theta)])
    V = p0 + k * T
    return p0, V, V + h * E


triangles = st.tuples(
    st.floats(0.05, 20.0), st.floats(0.05, 20.0),
    st.one_of(st.floats(0.02, 3.1), st.floats(-3.1, -0.02)),
    st.floats(-math.pi, math.pi),
)


def bernstein(P: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Plain Bernstein-basis evaluation, independent of the module's de Casteljau."""
    n = len(P) - 1
    t = np.asarray(t, float)[:, None]
    return sum(comb(n, i) * t**i * (1 - t) ** (n - i) * P[i] for i in range(n + 1))


SAMPLE = [tri(1.0, 1.0, 1.2), tri(2.0, 0.5, -2.5), tri(0.3, 3.0, 0.4, heading=-2.0), tri(1.0, 4.0, 2.9)]


# ----------------------------------------------------------------------------- derivation vs the paper

def test_derived_tangent_lengths_match_eq9():
    D = ph.derivation()
    u0, u1, tau = D.u0, D.u1, D.tau
    c = 1 + tau**2
    paper_k = u0 * (2 * u0 + u1 * c) / 6
    paper_h = u1 * (u0 + 2 * u1) * c / 6
    assert sp.expand(D.k_len - paper_k) == 0
    assert sp.expand(D.h_len - paper_h) == 0


def test_derived_control_points_match_eqs5to7_with_M_for_minus_N():
    D = ph.derivation()
    u0, v0, u1, v1 = D.u0, D.v0, D.u1, D.v1
    third = sp.Rational(1, 3)
    legs = [(third * (u0**2 - v0**2), 2 * third * u0 * v0),
            (third * (u0 * u1 - v0 * v1), third * (u0 * v1 + u1 * v0)),
            (third * (u1**2 - v1**2), 2 * third * u1 * v1)]
    for i, (dx, dy) in enumerate(legs):
        assert sp.expand(D.ctrl[i + 1][0] - D.ctrl[i][0] - dx) == 0
        assert sp.expand(D.ctrl[i + 1][1] - D.ctrl[i][1] - dy) == 0


def test_quadratic_root_signs_make_the_choice_unique():
    a, b, c = ph.derivation().quadratic
    tau, k, h = ph.derivation().tau, ph.derivation().k, ph.derivation().h
    # a > 0 and c < 0 for k, h > 0: product of roots negative.
    assert sp.simplify(a - k * (1 + tau**2) / 3) == 0
    assert sp.simplify(c + h / 3) == 0


def test_other_root_satisfies_eq9_but_loops_the_other_way():
    P0, V, P3 = tri(1.0, 1.5, 1.0)   # c < 4, both roots satisfy eq. (9)
    k, h, theta = 1.0, 1.5, 1.0
    tau = math.tan(theta / 2)
    D = ph.derivation()  # the derived quadratic and k̂, evaluated exactly by substitution
    a, b, c = (float(q.subs({D.tau: tau, D.k: k, D.h: h})) for q in D.quadratic)
    roots = np.roots([a, b, c])
    neg = float(roots[roots < 0][0])
    u0 = math.sqrt(k / float(D.k_hat.subs({D.r: neg, D.tau: tau})))
    other = PHCubic(tuple(P0), 0.3, u0, neg * u0, neg * u0 * tau)
    assert np.allclose(other.position(1.0), P3, atol=1e-12)      # also interpolates the end
    assert abs(other.turning_angle - (theta - 2 * math.pi)) < 1e-12
    good = PHCubic.from_points(P0, V, P3)
    assert abs(good.turning_angle - theta) < 1e-12


# ----------------------------------------------------------------------------- construction

@pytest.mark.parametrize("P0,V,P3", SAMPLE)
def test_bernstein_form_equals_hodograph_integral(P0, V, P3):
    c = PHCubic.from_points(P0, V, P3)
    P = c.control_points
    assert np.allclose(P[0], P0) and np.allclose(P[3], P3, atol=1e-12)
    for t in np.linspace(0, 1, 7):
        integral = np.array([quad(lambda s, i=i: c.hodograph(s)[i], 0, t, epsabs=1e-14)[0] for i in (0, 1)])
        assert np.allclose(P0 + integral, bernstein(P, np.array([t]))[0], atol=1e-11)
        assert np.allclose(c.position(t), bernstein(P, np.array([t]))[0], atol=1e-12)
    # The hodograph is the derivative of the Bernstein form: 3 * sum (P_{i+1} - P_i) B_i^2.
    ts = np.linspace(0, 1, 9)
    assert np.allclose(c.hodograph(ts), bernstein(3 * np.diff(P, axis=0), ts), atol=1e-12)


@pytest.mark.parametrize("P0,V,P3", SAMPLE)
def test_tangent_intersection_is_V(P0, V, P3):
    c = PHCubic.from_points(P0, V, P3)
    assert np.allclose(c.tangent_intersection, V, atol=1e-11)


@given(triangles)
@FAST
def test_eq13_holds_for_every_constructed_curve(args):
    k, h, theta, heading = args
    P0, V, P3 = tri(k, h, theta, heading)
    c = PHCubic.from_points(P0, V, P3)
    d = np.diff(c.control_points, axis=0)
    L = np.hypot(d[:, 0], d[:, 1])
    # rounding of the legs (differences of world points) is about eps * max(k, h) per component
    noise = 1e-14 * max(k, h)
    assert math.isclose(L[1] ** 2, L[0] * L[2], rel_tol=1e-10, abs_tol=noise * L.sum())
    turn = [math.atan2(d[i, 0] * d[i + 1, 1] - d[i, 1] * d[i + 1, 0], d[i] @ d[i + 1]) for i in (0, 1)]
    assert math.isclose(turn[0], turn[1], rel_tol=1e-10, abs_tol=noise * (1 / L).sum())
    # unsigned interior angles at P1 and P2 (the paper's form)
    ang = lambda a, b: math.acos(np.clip(a @ b / np.hypot(*a) / np.hypot(*b), -1, 1))
    assert math.isclose(ang(-d[0], d[1]), ang(-d[1], d[2]), rel_tol=1e-8, abs_tol=1e-7 + noise * (1 / L).sum())  # acos: ~sqrt(eps)
    # round trip and V
    back = PHCubic.from_control_points(c.control_points)
    assert np.allclose(back.control_points, c.control_points, atol=1e-9 * max(k, h))
    assert np.allclose(c.tangent_intersection, V, atol=1e-8 * max(k, h))
    # monotone turning by theta, curvature of one sign matching the turn
    assert math.isclose(c.turning_angle, theta, abs_tol=1e-9)
    kap = c.curvature(np.linspace(0, 1, 11))
    assert np.all(np.sign(kap) == np.sign(theta))


@given(triangles, st.floats(-math.pi, math.pi), st.floats(0.1, 10.0), st.tuples(st.floats(-5, 5), st.floats(-5, 5)))
@FAST
def test_rigid_motion_scaling_and_reversal(args, rot, scale, shift):
    k, h, theta, heading = args
    P0, V, P3 = tri(k, h, theta, heading)
    c = PHCubic.from_points(P0, V, P3)
    R = np.array([[math.cos(rot), -math.sin(rot)], [math.sin(rot), math.cos(rot)]])
    f = lambda p: scale * (R @ p) + np.asarray(shift)
    moved = PHCubic.from_points(f(P0), f(V), f(P3))
    tol = 1e-9 * scale * max(k, h, 1)
    assert np.allclose(moved.control_points, [f(p) for p in c.control_points], atol=tol)
    rev = PHCubic.from_points(P3, V, P0)
    assert np.allclose(rev.control_points, c.control_points[::-1], atol=1e-9 * max(k, h, 1))


def test_both_turning_directions_and_sides():
    left = PHCubic.from_points((0, 0), (1, -1), (2, 0))    # V right of the chord: turns left
    right = PHCubic.from_points((0, 0), (1, 1), (2, 0))    # V left of the chord: turns right
    assert np.all(left.curvature(np.linspace(0, 1, 5)) > 0)
    assert np.all(right.curvature(np.linspace(0, 1, 5)) < 0)
    assert np.allclose(left.control_points * [1, -1], right.control_points, atol=1e-14)
    assert left.position(0.5)[1] < 0 < right.position(0.5)[1]


# ----------------------------------------------------------------------------- errors

@pytest.mark.parametrize("P0,V,P3,words", [
    ((0, 0), (1, 0), (2, 0), "collinear"),
    ((0, 0), (-1, 0), (2, 0), "behind P0"),
    ((0, 0), (3, 0), (2, 0), "beyond P3"),
    ((0, 0), (0, 0), (2, 0), "coincides with P0"),
    ((0, 0), (2, 0), (2, 0), "coincides with P3"),
    ((0, 0), (1, 1), (0, 0), "pi"),
    ((0, 0), (1, np.nan), (2, 0), "finite"),
])
def test_no_ph_cubic_errors(P0, V, P3, words):
    with pytest.raises(InputError, match=words):
        PHCubic.from_points(P0, V, P3)


def test_from_tangents_behind_end_points():
    c = PHCubic.from_tangents((0, 0), (1, 1), (2, 0), (1, -1))
    assert np.allclose(c.tangent_intersection, (1, 1))
    with pytest.raises(InputError, match="behind P0"):
        PHCubic.from_tangents((0, 0), (-1, -1), (2, 0), (1, -1))
    with pytest.raises(InputError, match="behind P3"):
        PHCubic.from_tangents((0, 0), (1, 1), (2, 0), (-1, 1))
    with pytest.raises(InputError, match="parallel"):
        PHCubic.from_tangents((0, 0), (1, 0), (2, 1), (-1, 0))


def test_from_control_points_names_the_failing_condition():
    good = PHCubic.from_points((0, 0), (1, 1.2), (3, 0)).control_points
    stretched = good.copy()
    stretched[3] = good[2] + 1.5 * (good[3] - good[2])
    with pytest.raises(InputError, match="length condition"):
        PHCubic.from_control_points(stretched)
    # zig-zag: lengths satisfy |dP1|^2 = |dP0||dP2| and the unsigned angles agree, turns do not
    zig = np.array([[0, 0], [1, 0], [2, 1], [4, 1]], float)
    with pytest.raises(InputError, match="angle condition"):
        PHCubic.from_control_points(zig)
    # same lengths, rotated last leg
    rot = good.copy()
    d2 = good[3] - good[2]
    a = 0.2
    rot[3] = good[2] + np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]) @ d2
    with pytest.raises(InputError, match="angle condition"):
        PHCubic.from_control_points(rot)
    # a loop: PH, but no tangent triangle
    loop = PHCubic((0.0, 0.0), 0.0, 1.0, -0.5, 1.0)
    assert abs(loop.turning_angle) > math.pi
    back = PHCubic.from_control_points(*loop.control_points)
    assert np.allclose(back.control_points, loop.control_points)
    with pytest.raises(InputError, match="pi or more"):
        loop.tangent_intersection


# ----------------------------------------------------------------------------- arclength, curvature, offset

@pytest.mark.parametrize("P0,V,P3", SAMPLE)
def test_arclength_against_quadrature(P0, V, P3):
    c = PHCubic.from_points(P0, V, P3)
    for t in (0.0, 0.2, 0.5, 0.9, 1.0):
        num = quad(lambda s: float(np.hypot(*c.hodograph(s))), 0, t, epsabs=1e-13, epsrel=1e-13)[0]
        assert math.isclose(float(c.arclength(t)), num, rel_tol=1e-12, abs_tol=1e-13)
    s = np.linspace(0, c.length, 9)
    assert np.allclose(c.arclength(c.parameter_at_arclength(s)), s, atol=1e-12 * c.length)


@pytest.mark.parametrize("P0,V,P3", SAMPLE)
def test_curvature_against_generic_formula(P0, V, P3):
    c = PHCubic.from_points(P0, V, P3)
    P = c.control_points
    t = np.linspace(0, 1, 13)
    d1 = bernstein(3 * np.diff(P, axis=0), t)
    d2 = bernstein(6 * np.diff(P, n=2, axis=0), t)
    generic = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    assert np.allclose(c.curvature(t), generic, rtol=1e-10)


@pytest.mark.parametrize("P0,V,P3", SAMPLE)
@pytest.mark.parametrize("d", [0.05, -0.1, 0.3])
def test_offset_is_at_distance_d(P0, V, P3, d):
    c = PHCubic.from_points(P0, V, P3)
    off = c.offset(d)
    assert off.weights.shape == (6,) and off.control_points.shape == (6, 2)
    t = np.linspace(0, 1, 17)
    diff = off.position(t) - c.position(t)
    assert np.allclose(np.hypot(diff[:, 0], diff[:, 1]), abs(d), rtol=1e-12, atol=1e-13)
    H = c.hodograph(t)
    assert np.allclose(np.einsum("ij,ij->i", diff, H), 0, atol=1e-12 * np.max(np.abs(H)))
    # d > 0 is to the left
    cross = H[:, 0] * diff[:, 1] - H[:, 1] * diff[:, 0]
    assert np.all(np.sign(cross) == np.sign(d))
    # the rational form is the same curve as its control points and weights say
    P, w = off.control_points, off.weights
    num = bernstein(P * w[:, None], t)
    den = bernstein(w[:, None], t)
    assert np.allclose(num / den, off.position(t), atol=1e-12)


# ----------------------------------------------------------------------------- LCG in closed form

def test_closed_form_lcg_slope_against_finite_differences():
    c = PHCubic.from_points((0, 0), (1.5, 0.2), (2.2, 1.4))
    t = np.linspace(0.05, 0.95, 19)
    e = 1e-5

    def xy(tt):
        kap = c.curvature(tt)
        rho = 1 / kap
        # dρ/ds by central differences in t and the exact speed
        drho = (1 / c.curvature(tt + e) - 1 / c.curvature(tt - e)) / (2 * e) / c.speed(tt)
        return np.log(np.abs(rho)), np.log(np.abs(rho / drho))

    xp, yp = xy(t + e)
    xm, ym = xy(t - e)
    fd = (yp - ym) / (xp - xm)
    assert np.allclose(c.lcg_slope(t), fd, atol=1e-5)
    assert np.all(c.lcg_slope(t) <= 0.75)


def test_lcg_slope_ode_explains_the_075_remark():
    g, rate = ph.lcg_slope_derivative_in_slope()
    assert sp.solve(rate, g) == [sp.Rational(3, 4), 1]
    assert rate.subs(g, sp.Rational(3, 4)) == 0
    assert rate.subs(g, 0) > 0
