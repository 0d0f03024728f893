"""The default end condition, not-a-knot: samples of one log spiral, or of one clothoid with
``kind="clothoid"``, interpolated with the defaults give that curve back to rounding.

The exact curves are sampled from their own closed forms (the log spiral r = a·e^{bφ}: radius of
curvature ρ = r·√(1 + b²), arclength √(1 + b²)/b · (r − r_0), heading φ + arccot b), the clothoid's
points by mpmath quadrature of its heading at 30 digits; nothing here comes from the solver."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

import symspiral
from symspiral.errors import InputError


def log_spiral_samples(rng, npts):
    a, b = rng.uniform(0.2, 5.0), rng.choice([-1, 1]) * rng.uniform(0.05, 0.6)
    phi0 = rng.uniform(-3, 3)
    dphi = rng.uniform(0.15, 0.6) * np.sign(rng.standard_normal())
    phi = phi0 + dphi * np.sort(np.r_[0.0, rng.uniform(0.2, 1.0, npts - 1).cumsum()])  # uneven spacing
    r = a * np.exp(b * phi)
    p = np.c_[r * np.cos(phi), r * np.sin(phi)] + rng.uniform(-10, 10, 2)
    k = math.sqrt(1 + b * b)
    rho = r * k * np.sign(dphi)  # turning left when φ increases
    s = k / b * (r - r[0]) * np.sign(dphi)
    return p, rho, s


def clothoid_samples(rng, npts):
    mp.mp.dps = 30
    k0, c, th0 = rng.uniform(-1.5, 1.5), rng.uniform(-0.8, 0.8), rng.uniform(-3, 3)
    L = rng.uniform(2.0, 5.0)
    s = np.sort(np.r_[0.0, rng.uniform(0.05, L, npts - 2), L])
    s = np.unique(s)

    def theta(t):
        return th0 + k0 * t + c * t * t / 2

    pts = [(0.0, 0.0)]
    for a, b in zip(s[:-1], s[1:]):
        x = mp.quad(lambda t: mp.cos(theta(t)), [a, b])
        y = mp.quad(lambda t: mp.sin(theta(t)), [a, b])
        pts.append((pts[-1][0] + float(x), pts[-1][1] + float(y)))  # chained in doubles: ~1e-16 per step
    return np.array(pts), k0 + c * s, s


@pytest.mark.parametrize("seed", range(8))
def test_log_spiral_samples_give_the_spiral_back(seed):
    rng = np.random.default_rng(100 + seed)
    npts = int(rng.integers(4, 14))
    p, rho, s = log_spiral_samples(rng, npts)
    sp = symspiral.interpolate(p)  # the defaults
    scale = np.max(np.abs(rho))
    assert np.max(np.abs(sp.rho - rho)) <= 2e-12 * scale, np.max(np.abs(sp.rho - rho)) / scale
    assert np.max(np.abs(sp.s - s)) <= 2e-12 * abs(s[-1])
    # the paper's cubic end tangents do not give it back (the complaint)
    cubic = symspiral.interpolate(p, end_tangents="cubic")
    if npts >= 5:
        assert np.max(np.abs(cubic.rho - rho)) > 1e3 * max(np.max(np.abs(sp.rho - rho)), 1e-16 * scale)


@pytest.mark.parametrize("seed", range(6))
def test_clothoid_samples_give_the_clothoid_back(seed):
    rng = np.random.default_rng(200 + seed)
    npts = int(rng.integers(5, 12))
    p, kappa, s = clothoid_samples(rng, npts)
    sp = symspiral.interpolate(p, kind="clothoid")
    scale = max(np.max(np.abs(kappa)), 1.0 / s[-1])
    assert np.max(np.abs(sp.kappa - kappa)) <= 1e-11 * scale, np.max(np.abs(sp.kappa - kappa)) / scale
    assert np.max(np.abs(sp.s - s)) <= 1e-12 * s[-1]


def test_the_example_spiral_comes_back():
    """``examples/spiral.csv`` (points of r = e^{0.2φ}): the knot radii of the defaults are the spiral's."""
    p = symspiral.examples.points("spiral")
    r = np.hypot(*p.T)
    rho = r * math.sqrt(1 + 0.2**2)
    sp = symspiral.interpolate(p)
    assert np.max(np.abs(sp.rho - rho) / rho) < 1e-6  # the file's coordinates carry their own rounding
    cubic = symspiral.interpolate(p, end_tangents="cubic")
    assert np.max(np.abs(cubic.rho - rho) / rho) > 1e-3


def test_four_points_are_one_arc_and_three_keep_the_cubic():
    rng = np.random.default_rng(7)
    p, rho, _ = log_spiral_samples(rng, 4)
    sp = symspiral.interpolate(p)
    assert np.max(np.abs(sp.rho - rho)) <= 1e-11 * np.max(np.abs(rho))
    assert [c["kind"] for c in sp.constraints] == ["merge", "merge"]
    three = np.array([[0.0, 0.0], [1.0, 0.4], [1.8, 1.3]])
    a, b = symspiral.interpolate(three), symspiral.interpolate(three, end_tangents="cubic")
    assert np.array_equal(a.rho, b.rho) and np.array_equal(a.theta, b.theta)
    assert [c["kind"] for c in a.constraints] == ["tangent", "tangent"]
    with pytest.raises(InputError, match="single span needs two of its end tangents"):
        symspiral.interpolate(three[:2])


def test_an_end_that_cannot_merge_keeps_the_cubic_tangent():
    rng = np.random.default_rng(9)
    p, _, _ = log_spiral_samples(rng, 8)
    prob = symspiral.build_problem(p, merge=[0], multiplicity=[1, 1, 1, 2, 1, 1, 1, 1])  # the user's merge there
    assert [r.label for r in prob.rows] == ["tangent at point 0", "merge of spans 5 and 6", "merge of spans 0 and 1"]
    with pytest.raises(InputError, match="too many constraints"):  # as with the cubic's two tangents
        symspiral.build_problem(p, merge=[0])
    prob = symspiral.build_problem(p, multiplicity=[1, 2, 1, 1, 1, 1, 1, 1])
    assert [r.label for r in prob.rows] == ["tangent at point 0", "merge of spans 5 and 6"]
    prob = symspiral.build_problem(p, kind="lac:0.5")  # a merge row is not this family's arc
    assert [r.label for r in prob.rows] == ["tangent at point 0", "tangent at point 7"]
    sp = symspiral.interpolate(p, multiplicity=[1, 2, 1, 1, 1, 1, 1, 1])  # mixed ends: the general path
    assert sp.converged and [c["kind"] for c in sp.constraints][:2] == ["tangent", "merge"]
    a = symspiral.interpolate(p, merge=[3], multiplicity=[1, 1, 1, 1, 1, 2, 1, 1])  # compiled: three merges
    b = symspiral.interpolate(p, merge=[3], multiplicity=[1, 1, 1, 1, 1, 2, 1, 1], backend="numpy")
    assert np.allclose(a.rho, b.rho, rtol=1e-10, atol=0)
    assert [c["label"] for c in a.constraints] == ["merge of spans 0 and 1", "merge of spans 5 and 6",
                                                   "merge of spans 3 and 4"]


def test_segments_per_span_merge_the_data_spans():
    rng = np.random.default_rng(11)
    p, rho, _ = log_spiral_samples(rng, 7)
    sp = symspiral.interpolate(p, segments_per_span=2)
    keep = np.ones(len(sp.points), bool)
    keep[list(sp.free_points)] = False
    assert np.max(np.abs(sp.rho[keep] - rho)) <= 1e-10 * np.max(np.abs(rho))


def test_closed_contours_and_the_reduced_system_keep_the_cubic():
    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    ell = np.c_[2 * np.cos(t), np.sin(t)]
    a = symspiral.interpolate(ell, closed=True)
    b = symspiral.interpolate(ell, closed=True, end_tangents="cubic")
    assert np.array_equal(a.rho, b.rho)
    a = symspiral.build_problem(ell, closed=True, point_types=["corner"] + ["g2"] * 7)
    b = symspiral.build_problem(ell, closed=True, point_types=["corner"] + ["g2"] * 7, end_tangents="cubic")
    assert np.array_equal(a.u0, b.u0) and [r.label for r in a.rows] == [r.label for r in b.rows]
    rng = np.random.default_rng(12)
    p, _, _ = log_spiral_samples(rng, 6)
    a = symspiral.interpolate(p, formulation="reduced", backend="numpy")
    b = symspiral.interpolate(p, formulation="reduced", backend="numpy", end_tangents="cubic")
    assert np.array_equal(a.rho, b.rho)


def test_compiled_and_general_paths_agree():
    rng = np.random.default_rng(13)
    for _ in range(4):
        p, rho, _ = log_spiral_samples(rng, int(rng.integers(4, 30)))
        c = symspiral.interpolate(p)
        g = symspiral.interpolate(p, backend="numpy")
        assert np.max(np.abs(c.rho - g.rho)) <= 1e-11 * np.max(np.abs(rho))
        assert [d["kind"] for d in c.constraints] == [d["kind"] for d in g.constraints] == ["merge", "merge"]
        assert c.constraints == g.constraints  # the compiled route's records are the general path's


def test_batch_default_is_not_a_knot():
    rng = np.random.default_rng(14)
    sets = [log_spiral_samples(rng, 9) for _ in range(5)]
    out = symspiral.interpolate_many([s[0] for s in sets])
    for sp, (p, rho, _) in zip(out, sets):
        assert np.max(np.abs(sp.rho - rho)) <= 2e-12 * np.max(np.abs(rho))
        ref = symspiral.interpolate(p)
        assert np.array_equal(sp.rho, ref.rho)


def test_cli_default_and_bad_value():
    from symspiral.validate import check_option_values

    check_option_values({"end_tangents": "not-a-knot"})
    with pytest.raises(InputError, match="'not-a-knot', 'cubic', 'free' or two angles"):
        symspiral.interpolate([[0, 0], [1, 1], [2, 1.5], [3, 1.6]], end_tangents="notaknot")
