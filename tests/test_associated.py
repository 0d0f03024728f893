"""Evolute, involute and offset of log-spiral splines (Kuroda et al. 1998, sec. 5, eqs. (14)-(18))."""

import json

import numpy as np
import pytest

import symspiral as ss
from symspiral.numeric.projection import project, spline_evaluator
from symspiral.curves.associated import (
    Evolute,
    SpiralApproximation,
    eq18_constant,
    evolute,
    evolute_components,
    involute,
    offset,
    offset_via_evolute,
)

from symspiral.export.rational import rational_approximation

from _spiral_builders import build

EXAMPLE = np.array([
    [1, 0], [0.61649339489, 1.06779788248], [-0.760128211885, 1.31658068325], [-1.87445608759, 0.0],
    [-1.15558979701, -2.00154024112], [1.42482695411, -2.46787267652], [3.51358562429, 0.0],
    [2.16610232975, 3.75179928952], [-2.67077555789, 4.62591896188], [-6.58606196269, 0.0],
])


@pytest.fixture(scope="module")
def example():
    # the paper's end condition: EXAMPLE samples a log spiral, which the default (not-a-knot) gives back
    # exactly; the cubic's end tangents give the spline with a radius maximum these tests are about
    return ss.interpolate(EXAMPLE, end_tangents="cubic")


def dense(sp, num=20001):
    return np.linspace(0.0, sp.length, num)


def rates(sp):
    ra, rb = sp.span_radii()
    return (rb - ra) / sp.ds


# ------------------------------------------------------------------ evolute
@pytest.mark.parametrize("mirror", [False, True])
def test_evolute_is_eq14_to_1e12(example, mirror):
    sp = example if not mirror else ss.interpolate(EXAMPLE * [1, -1], end_tangents="cubic")
    ev = sp.evolute()
    assert isinstance(ev, Evolute) and isinstance(ev, ss.Spline)
    s = dense(sp)
    x, y = sp.position(s).T
    th, rho = sp.tangent_angle(s), sp.radius(s)
    eq14 = np.c_[x - rho * np.sin(th), y + rho * np.cos(th)]
    assert np.max(np.abs(ev.position(ev.sigma(s)) - eq14)) < 1e-12
    # parametrized by its own arclength from the first centre, length Σ|Δρ|
    assert np.allclose(ev.points[0], eq14[0], atol=1e-14)
    ra, rb = sp.span_radii()
    assert ev.length == pytest.approx(np.sum(np.abs(rb - ra)), rel=1e-14)
    # the radius of curvature of the evolute at σ(s) is ρ(s)·|ρ'(s)|, the same sign as ρ
    k = rates(sp)[np.clip(np.searchsorted(sp.s, s, side="right") - 1, 0, sp.n_spans - 1)]
    inner = (s > 0) & (s < sp.length) & ~np.isin(s, sp.s)
    assert np.allclose(ev.radius(ev.sigma(s))[inner], (rho * np.abs(k))[inner], rtol=1e-12)


def test_evolute_radius_rate_equals_the_original(example):
    ev = example.evolute()
    assert ev.n_spans == example.n_spans
    assert np.allclose(rates(ev), rates(example), rtol=1e-12, atol=1e-15)
    # the rate jumps at every knot of this spline: all interior knots of the evolute are double (G1)
    assert ev.multiplicity == (1,) + (2,) * (example.n_spans - 1) + (1,)
    # each segment turns as much as the original's (a rotated, scaled log spiral)
    dth = np.array([ev.tangent_angle(np.nextafter(ev.s[i + 1], 0)) - ev.theta[i] for i in range(ev.n_spans)])
    assert np.allclose(dth, np.diff(example.theta), atol=1e-12)


def test_evolute_cusp_at_the_radius_maximum(example):
    ev = example.evolute()
    ra, rb = example.span_radii()
    top = int(np.argmax(example.rho))  # the radius grows to point 8, then falls: an extremum
    assert [(c.kind, c.knot) for c in ev.singularities] == [("cusp", top)]
    assert ev.cusps[0].s == pytest.approx(example.s[top])
    assert np.allclose(ev.cusps[0].point, example.centres_of_curvature()[top], atol=1e-12)
    # the tangent reverses there; the branches are ordinary G1 splines meeting at the cusp
    j = int(np.argmin(np.abs(ev.s - ev.sigma(example.s[top]))))
    arrive = ev.tangent_angle(np.nextafter(ev.s[j], 0))
    assert abs(abs(ev.theta[j] - arrive) - np.pi) < 1e-12
    b1, b2 = ev.branches
    assert b1.n_spans + b2.n_spans == ev.n_spans
    assert np.allclose(b1.position(b1.length), b2.points[0], atol=1e-12)


def test_evolute_json_round_trip(example):
    ev = example.evolute()
    back = ss.Spline.from_json(ev.to_json())
    s = np.linspace(0, ev.length, 777)
    assert np.array_equal(back.position(s), ev.position(s))
    assert json.loads(ev.to_json())["format"] == "symspiral.spline/1"


def test_merged_spans_keep_a_simple_knot():
    sp = ss.interpolate(EXAMPLE, merge=[0, 3], end_tangents="free")
    ev = evolute(sp)
    assert ev.multiplicity[1] == 1 and ev.multiplicity[4] == 1
    assert ev.multiplicity[2] == 2
    s = dense(sp)
    assert np.max(np.abs(ev.position(ev.sigma(s)) - sp.centres_of_curvature(s))) < 1e-12


def test_circular_span_is_a_corner():
    sp = build([1.0, 1.5, 2.0, 2.0, 1.2, 1.0], [1.0, 1.2, 1.5, 1.0, 0.8])
    ev = evolute(sp)
    assert ev.n_spans == 4  # the circular span collapses to its centre
    assert [(c.kind, c.knot) for c in ev.singularities] == [("corner", 2)]
    assert len(ev.branches) == 2
    s = dense(sp)
    assert np.max(np.abs(ev.position(ev.sigma(s)) - sp.centres_of_curvature(s))) < 1e-12


def test_disconnected_evolute_raises_and_splits():
    sp = build([1.0, 1.4, 2.0, 1.8, 2.5], [1.0, 1.3, 1.1], mult=(1, 1, 2, 1))
    with pytest.raises(ss.InputError, match="point 2"):
        evolute(sp)
    comps = evolute_components(sp)
    assert [c.n_spans for c in comps] == [2, 1]
    for c in comps:
        s = np.linspace(c.original_s[0], c.original_s[-1], 3001)[:-1]
        assert np.max(np.abs(c.position(c.sigma(s)) - sp.centres_of_curvature(s))) < 1e-12


def test_evolute_errors():
    a = np.linspace(0, 3, 6)
    circle = ss.interpolate(np.c_[2 * np.cos(a), 2 * np.sin(a)], end_tangents=(np.pi / 2, 3 + np.pi / 2))
    with pytest.raises(ss.InputError, match="single point"):
        circle.evolute()


# ------------------------------------------------------------------ involute
def _finite_difference_check(curve, s, h=1e-4):
    p0, p1, p2 = curve.position(s - h), curve.position(s), curve.position(s + h)
    v = (p2 - p0) / (2 * h)
    acc = (p2 - 2 * p1 + p0) / h**2
    speed = np.hypot(*v.T)
    assert np.allclose(speed, curve.speed(s), rtol=1e-6)
    th = curve.tangent_angle(s)
    assert np.allclose(v / speed[:, None], np.c_[np.cos(th), np.sin(th)], atol=1e-6)
    kappa = (v[:, 0] * acc[:, 1] - v[:, 1] * acc[:, 0]) / speed**3
    assert np.allclose(1 / kappa, curve.radius(s), rtol=1e-5)


def test_involute_and_offset_formulas_by_differences(example):
    s = np.linspace(0.1, example.length - 0.1, 50)
    s = s[np.min(np.abs(s[:, None] - example.s[None, :]), axis=1) > 1e-3]
    _finite_difference_check(example.involute(-3.0), s)
    _finite_difference_check(example.involute("eq18"), s)
    _finite_difference_check(example.offset(0.4), s)
    _finite_difference_check(example.offset(-2.0), s)


def test_eq18_makes_the_first_involute_segment_a_spiral(example):
    inv = example.involute("eq18")
    ra, rb = example.span_radii()
    assert inv.c == pytest.approx(-example.ds[0] * ra[0] / (rb[0] - ra[0]))
    assert abs(inv.c) == pytest.approx(example.ds[0] * ra[0] / (rb[0] - ra[0]))  # ρ*_0 of eq. (18)
    s = np.linspace(0, np.nextafter(example.s[1], 0), 101)
    speed, rad = inv.speed(s), inv.radius(s)
    assert np.allclose(speed, speed[0], rtol=1e-13)  # σ linear in s ...
    sigma = speed[0] * s
    slope = np.polyfit(sigma, rad, 1)[0]  # ... and ρ_I linear in σ, at the original's rate
    assert np.allclose(rad, rad[0] + slope * sigma, rtol=1e-12, atol=1e-12)
    assert slope == pytest.approx((rb[0] - ra[0]) / example.ds[0], rel=1e-12)
    # so its approximation needs a single span there
    one = ss.Spline(points=example.points[:2], rho=example.rho[:2], ds=example.ds[:1], theta=example.theta[:2],
                    multiplicity=(1, 1), families=("logspiral",))
    fit = involute(one, "eq18").approximate(1e-10)
    assert fit.n_spans == 1 and fit.max_distance < 1e-10
    with pytest.raises(ss.InputError, match="circular"):
        eq18_constant(build([1.0, 1.0, 2.0], [1.0, 1.0]))


def _independent_distance(curve, approx, num=3000, seed=1):
    """Distance from random points of the exact curve to the approximation (not the fit's own grid)."""
    s = np.sort(np.random.default_rng(seed).uniform(0, curve.spline.length, num))
    q = curve.position(s)
    sig = np.interp(s, approx.source_s, approx.s)
    _, d = project(spline_evaluator(approx), q, sig, 0.0, approx.length)
    return float(d.max())


@pytest.mark.parametrize("make", [lambda sp: sp.involute("eq18"), lambda sp: sp.offset(-0.6),
                                  lambda sp: sp.offset(0.5)], ids=["involute-eq18", "offset-out", "offset-in"])
def test_approximation_within_tol_and_tighter_is_finer(example, make):
    curve = make(example)
    coarse = curve.approximate(tol=1e-4)
    fine = curve.approximate(tol=1e-7)
    for fit, tol in ((coarse, 1e-4), (fine, 1e-7)):
        assert isinstance(fit, SpiralApproximation) and set(fit.families) == {"logspiral"}
        assert fit.max_distance <= tol
        assert _independent_distance(curve, fit) <= 1.05 * tol
        assert np.allclose(fit.points[[0, -1]], curve.position(np.array([0.0, example.length])), atol=1e-12)
    assert fine.n_spans > coarse.n_spans
    assert fine.max_distance < coarse.max_distance
    assert fine.max_radius_deviation < coarse.max_radius_deviation


def test_offset_of_a_g1_spline_keeps_the_radius_jump():
    sp = build([1.0, 1.4, 1.0, 1.8, 2.5], [1.0, 1.3, 1.1], mult=(1, 1, 2, 1))
    fit = sp.offset(-0.3).approximate(1e-6)
    assert fit.max_distance <= 1e-6
    j = int(np.argmin(np.abs(fit.source_s - sp.s[2])))
    assert fit.source_s[j] == pytest.approx(sp.s[2]) and fit.multiplicity[j] == 2


# ------------------------------------------------------------------ offset as involute of the evolute
@pytest.mark.parametrize("w", [0.3, -0.5, -2.0])
def test_offset_as_involute_of_the_evolute(example, w):
    s = dense(example, 5001)
    direct = example.offset(w).position(s)
    assert np.max(np.abs(offset_via_evolute(example, w, s) - direct)) < 1e-12
    # the involute of the evolute spline itself, c = w − ρ_0 on its first branch (eq. (15) on r_E)
    ev = example.evolute()
    branch = s < example.s[8]
    inv = involute(ev, w - example.rho[0])
    got = inv.position(ev.sigma(s[branch]))
    assert np.max(np.abs(got - direct[branch])) < 1e-12


def test_offset_via_evolute_over_a_circular_span():
    sp = build([1.0, 1.5, 2.0, 2.0, 1.2, 1.0], [1.0, 1.2, 1.5, 1.0, 0.8])
    s = dense(sp, 4001)
    assert np.max(np.abs(offset_via_evolute(sp, 0.4, s) - offset(sp, 0.4).position(s))) < 1e-12


# ------------------------------------------------------------------ singular offsets and involutes
def test_offset_past_the_radius_is_reported_not_drawn():
    sp = build([3.0, 1.0, 3.0], [2.0, 2.0])  # radius dips to 1 in the middle
    good = sp.offset(0.8)
    assert good.regular and good.approximate(1e-6).max_distance <= 1e-6
    bad = sp.offset(1.5)
    kinds = [x.kind for x in bad.singularities]
    assert kinds.count("cusp") == 2 and "self-intersection" in kinds  # a swallowtail
    cusps = sorted(x.s for x in bad.cusps)
    assert cusps == pytest.approx([1.5, 2.5], abs=1e-12)  # ρ = 3 − s = 1.5 and ρ = 1 + (s − 2) = 1.5
    with pytest.raises(ss.InputError, match="passes the centre of curvature"):
        bad.approximate(1e-6)
    with pytest.raises(ss.InputError):
        rational_approximation(bad, 1e-6)
    # on the other side (away from the centres) nothing happens
    assert sp.offset(-5.0).regular


def test_involute_cusp_where_the_string_is_unwound(example):
    inv = example.involute(3.0)
    assert [x.kind for x in inv.cusps] == ["cusp"] and inv.cusps[0].s == pytest.approx(3.0)
    with pytest.raises(ss.InputError, match="cusp"):
        inv.approximate(1e-6)
    with pytest.raises(ss.InputError):
        example.involute("eq17")
    with pytest.raises(ss.InputError):
        example.offset(0.3).approximate(tol=0)
