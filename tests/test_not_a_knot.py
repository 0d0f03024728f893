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


# ---------------------------------------------------------------- merged clothoid ends, compiled
def _general_path(p, **kw):
    """``interpolate`` with the compiled route switched off (the general Newton from its own start)."""
    import symspiral.core.fast as F

    orig = F.interpolate_compiled
    F.interpolate_compiled = lambda *a, **k: (None, None)
    try:
        return symspiral.interpolate(p, **kw)
    finally:
        F.interpolate_compiled = orig


def test_the_clothoid_merge_row_is_one_clothoid():
    """The merge row on knot curvatures, (κ_m − κ_a)/L_1 − (κ_b − κ_m)/L_2, vanishes identically on the
    knots of one clothoid κ(s) = k_0 + c s, and only there: with G2 at the middle knot, a zero row
    makes the slopes of the two spans' linear curvatures equal, so they are one linear κ(s)."""
    import sympy as sp

    from symspiral.symbolic.constraint_kinds import expression

    expr, (ka, km, kb, L1, L2), _ = expression("merge")
    k0, c, c2 = sp.symbols("k0 c c2", real=True)
    one = expr.subs({ka: k0, km: k0 + c * L1, kb: k0 + c * (L1 + L2)})
    assert sp.simplify(one) == 0
    # a second slope c2 on the second span: the row is (c - c2), zero only when the slopes agree
    two = expr.subs({ka: k0, km: k0 + c * L1, kb: k0 + c * L1 + c2 * L2})
    assert sp.simplify(two - (c - c2)) == 0


def _even_clothoid_samples(rng, npts):
    """Points of one clothoid at nearly even arclengths (mpmath at 30 digits; the curvature's recovery
    from the points is then conditioned like the spans, about 1e-13 here)."""
    mp.mp.dps = 30
    k0, c, th0 = rng.uniform(-1.5, 1.5), rng.uniform(-0.8, 0.8), rng.uniform(-3, 3)
    L = rng.uniform(2.0, 5.0)
    s = np.linspace(0.0, L, npts) + np.r_[0.0, rng.uniform(-0.2, 0.2, npts - 2), 0.0] * L / npts

    def theta(t):
        return th0 + k0 * t + c * t * t / 2

    pts = [(0.0, 0.0)]
    x = y = mp.mpf(0)
    for a, b in zip(s[:-1], s[1:]):
        x += mp.quad(lambda t: mp.cos(theta(t)), [a, b])
        y += mp.quad(lambda t: mp.sin(theta(t)), [a, b])
        pts.append((float(x), float(y)))  # summed at 30 digits, rounded once
    return np.array(pts), k0 + c * s, s


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_clothoid_solve_recovers_one_clothoid(seed):
    from symspiral.core.fast import interpolate_compiled

    rng = np.random.default_rng(300 + seed)
    p, kappa, s = _even_clothoid_samples(rng, int(rng.integers(5, 40)))
    fast, _ = interpolate_compiled(p, {"kind": "clothoid"}, 1e-12, 50)
    assert fast is not None, "the default clothoid solve did not take the compiled route"
    assert [c["kind"] for c in fast.constraints] == ["merge", "merge"]
    scale = max(np.max(np.abs(kappa)), 1.0 / s[-1])
    assert np.max(np.abs(fast.kappa - kappa)) <= 1e-12 * scale, np.max(np.abs(fast.kappa - kappa)) / scale
    assert np.max(np.abs(fast.s - s)) <= 1e-13 * s[-1]
    g = _general_path(p, kind="clothoid")
    assert np.max(np.abs(fast.kappa - g.kappa)) <= 1e-13 * scale
    assert fast.constraints == g.constraints


def _rough_sets():
    """Seeded sets: noisy sine samples at uneven x, a spiral's samples, random walks (rough data on which
    the merged clothoid ends may not converge at all)."""
    for seed in range(18):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(4, 50))
        kind = seed % 3
        if kind == 0:
            yield np.cumsum(rng.normal(size=(n, 2)), 0)
        elif kind == 1:
            x = np.sort(rng.uniform(0, 10, n))
            yield np.c_[x, np.sin(x) + 0.05 * rng.normal(size=n)]
        else:
            t = np.sort(rng.uniform(0, 5, n))
            yield np.c_[t * np.cos(t), t * np.sin(t)]


def test_the_default_clothoid_equals_the_general_path_on_random_sets():
    """Where the compiled solve converges its spline is the general path's to rounding; where it does
    not, the general path solves from its own start (under the whole cap: another start), so the
    spline (or the error) is the general path's to the bit, and its figures count the compiled steps."""
    import warnings

    from symspiral.core.fast import interpolate_compiled
    from symspiral.core.solver import _looping_spans
    from symspiral.errors import ConvergenceError

    compiled = 0
    for p in _rough_sets():
        fast, it = interpolate_compiled(p, {"kind": "clothoid"}, 1e-12, 50)
        # merged clothoid ends never hand the compiled iterate on, only its steps (reported)
        assert (fast is None) == (it is not None) and (it is None or it.restart)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                g = _general_path(p, kind="clothoid")
            except ConvergenceError:
                g = None
            try:
                s = symspiral.interpolate(p, kind="clothoid")
            except ConvergenceError:
                s = None
        if fast is None:
            if s is not None and s.constraints[0]["kind"] == "tangent":
                # the general not-a-knot solve failed: the cubic's end tangents, as interpolate says
                g = symspiral.interpolate(p, kind="clothoid", end_tangents="cubic")
            assert (s is None) == (g is None)
            if s is not None:
                assert np.array_equal(s.kappa, g.kappa) and np.array_equal(s.theta, g.theta)
                assert s.constraints == g.constraints
                if s.constraints[0]["kind"] == "merge":  # (the cubic ends' solve reports its own figures)
                    assert s.routes[0] == ("compiled", it.iterations) and s.iterations == it.iterations + \
                        g.iterations and s.residual_history == it.history + g.residual_history
            continue
        assert g is not None
        if _looping_spans(fast):  # interpolate solves a looping clothoid spline again from the G1 start
            ref, fast = fast, s
            assert _looping_spans(s) <= _looping_spans(ref)
        else:
            compiled += 1
            assert np.array_equal(s.kappa, fast.kappa)
        scale = float(np.mean(g.ds))
        assert np.max(np.abs(fast.kappa - g.kappa)) * scale <= 1e-13
        assert np.max(np.abs(fast.theta - g.theta)) <= 1e-13
        assert np.max(np.abs(fast.ds - g.ds)) <= 1e-13 * scale
        assert fast.constraints == g.constraints
    assert compiled >= 6  # the smooth sets (the spiral's samples, short sines)


# ---------------------------------------------------------------- kind="auto": a merged end at a pole
def _noisy_ellipse(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 40))
    t = np.sort(rng.uniform(0, 2 * np.pi * 0.8, n))
    a = rng.uniform(1.5, 8)
    return np.c_[a * np.cos(t), np.sin(t)] + 0.003 * rng.normal(size=(n, 2))


def _noisy_sine(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 60))
    x = np.linspace(0, 4 * np.pi, n)
    return np.c_[x, np.sin(x) + 0.01 * rng.standard_normal(n)]


@pytest.mark.parametrize("seed", [548, 551])
def test_a_merged_end_at_its_pole_goes_to_the_fallback_at_once(seed):
    """Convex noisy samples whose merged log-spiral end arc heads for its spiral's pole (its radius at
    the end point shrinking towards zero while Newton makes no progress): the compiled solve says so
    (a Pole, no general Newton from there), and the spline is kind="auto"'s fallback, the clothoid
    spline with the same not-a-knot ends, as the general path alone finds it."""
    from symspiral.core.fast import Pole, interpolate_compiled
    from symspiral.core.solver import POLE_RADIUS, STALL_STEPS, solve

    p = _noisy_ellipse(seed)
    _, start = interpolate_compiled(p, {}, 1e-12, 50)
    assert isinstance(start, Pole)
    n = len(p) - 1
    mean = float(np.mean(np.hypot(*np.diff(p, axis=0).T)))
    scale = symspiral.build_problem(p).frame.scale
    assert abs(start.u[start.knot]) * scale < POLE_RADIUS * mean and start.knot in (0, n)
    # the general path's watch ends the same solve early with that message
    sol = solve(symspiral.build_problem(p), backend="c")
    assert not sol.converged and "pole" in sol.message and sol.iterations < STALL_STEPS
    sp = symspiral.interpolate(p)
    assert set(sp.families) == {"clothoid"} and [c["kind"] for c in sp.constraints] == ["merge", "merge"]
    ref = _general_path(p)
    assert ref.families == sp.families and ref.constraints == sp.constraints
    c = symspiral.interpolate(p, kind="clothoid")
    for other in (ref, c):
        assert np.max(np.abs(sp.theta - other.theta)) <= 1e-12
        assert np.max(np.abs(sp.ds - other.ds)) <= 1e-12 * mean


@pytest.mark.parametrize("seed", [3, 124])
def test_mixed_auto_ends_at_a_pole_take_no_continuation(seed):
    """Noisy sine samples (kind="auto": log spirals and clothoid spans): the merged log-spiral end heads
    for its pole; the watch ends that solve within a few steps and no pin continuation follows; the
    spline is the clothoid fallback's."""
    import symspiral.core.solver as S

    p = _noisy_sine(seed)
    calls = []
    orig = S._continuation
    S._continuation = lambda *a, **k: calls.append(1) or orig(*a, **k)
    newton_on, runs = S._newton_on, []
    S._newton_on = lambda *a, **k: runs.append(newton_on(*a, **k)) or runs[-1]
    try:
        S.solve(symspiral.build_problem(p), backend="c")
        sp = symspiral.interpolate(p)
    finally:
        S._continuation, S._newton_on = orig, newton_on
    # the log-spiral spans' Newton (from the problem's start, or the circles' where that one is not finite)
    assert any(not r.converged and "pole" in r.message and r.iterations < S.STALL_STEPS for r in runs)
    assert not calls
    assert set(sp.families) == {"clothoid"}
    c = symspiral.interpolate(p, kind="clothoid")
    assert np.max(np.abs(sp.theta - c.theta)) <= 1e-12 and sp.constraints == c.constraints


@pytest.mark.parametrize("kind", ["clothoid", "logspiral"])
def test_two_end_angles_as_an_array_are_two_angles(kind):
    """``end_tangents`` as a numpy array of two angles records its rows as the tuple does (the compiled
    route once compared the array with "free" and raised)."""
    a = np.linspace(0.0, 1.2, 9)
    p = np.c_[3 * np.cos(a), 2 * np.sin(a)]
    ends = (float(np.arctan2(2.0, 0.0)), float(np.arctan2(2 * np.cos(1.2), -3 * np.sin(1.2))))
    s = symspiral.interpolate(p, kind=kind, end_tangents=np.array(ends))
    t = symspiral.interpolate(p, kind=kind, end_tangents=ends)
    assert np.array_equal(s.theta, t.theta) and s.constraints == t.constraints
