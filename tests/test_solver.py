"""The spline solver: exact-curve recovery, constraints, minimum norm, invariances, errors."""

import numpy as np
import pytest
import scipy.sparse as sps
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import symspiral as ss
from symspiral.core.constraints import Layout, resolve
from symspiral.core.system import System
from conftest import log_spiral


# ---------------------------------------------------------------- exact curves come back
@pytest.mark.parametrize("b,span,n", [(0.2, 3 * np.pi, 10), (0.05, np.pi, 6), (0.6, 2.0, 5), (-0.3, 4.0, 12)])
def test_log_spiral_recovered(b, span, n):
    lam = np.linspace(0.3, 0.3 + span, n)
    pts, theta, rho, s = log_spiral(b, lam, scale=1.3, rotate=0.7, shift=(2.0, -1.0))
    sp = ss.interpolate(pts, end_tangents=(theta[0], theta[-1]))
    assert sp.converged
    assert np.allclose(sp.rho, rho, rtol=1e-10, atol=0)
    assert np.allclose(sp.ds, np.diff(s), rtol=1e-10, atol=0)
    assert np.allclose(sp.theta, theta, atol=1e-10)


def test_clockwise_spiral_recovered():
    lam = np.linspace(0, 2 * np.pi, 8)
    pts, theta, rho, s = log_spiral(0.15, lam)
    mirrored = pts * [1, -1]
    sp = ss.interpolate(mirrored, end_tangents=(-theta[0], -theta[-1]))
    assert np.allclose(sp.rho, -rho, rtol=1e-10)
    assert np.allclose(sp.ds, np.diff(s), rtol=1e-10)


@pytest.mark.parametrize("R,n", [(2.0, 6), (0.01, 5), (350.0, 9)])
def test_circle_recovered(R, n):
    a = np.linspace(0.4, 0.4 + 1.7 * np.pi, n)
    pts = R * np.c_[np.cos(a), np.sin(a)]
    sp = ss.interpolate(pts, end_tangents=(a[0] + np.pi / 2, a[-1] + np.pi / 2))
    assert np.max(np.abs(sp.rho - R)) <= 1e-10 * R
    assert np.allclose(sp.ds, R * np.diff(a), rtol=1e-10)


def test_coarse_spiral_from_the_cubic_avoids_the_false_root():
    """3π of spiral at 10 points: the multiplied-out eq. (9) has the false root Δs = Δρ = 0 here."""
    lam = np.linspace(0, 3 * np.pi, 10)
    pts, *_ = log_spiral(0.2, lam)
    sp = ss.interpolate(pts)
    assert sp.converged and sp.residual <= 1e-12
    assert np.all(sp.ds > 0.1)


# ---------------------------------------------------------------- the assembled Jacobian
def test_system_jacobian_against_finite_differences():
    rng = np.random.default_rng(3)
    lam = np.linspace(0, 2.5, 6)
    pts, *_ = log_spiral(0.3, lam)
    m = (1, 1, 2, 1, 1, 1)
    lay = Layout(m)
    rows = resolve([ss.Tangent(0, 1.0), ss.Radius(2, 1.5, "after"), ss.Merge(3), ss.Equation("ds_0*theta_1 - rho_3**2")], lay)
    system = System(pts, lay, ("logspiral",) * 5, rows)
    u = np.abs(rng.uniform(0.5, 2.0, lay.size))
    f, J = system.evaluate(u)
    J = J.toarray()
    for j in range(lay.size):
        h = 1e-6 * max(1.0, abs(u[j]))
        up, dn = u.copy(), u.copy()
        up[j] += h
        dn[j] -= h
        fd = (system.evaluate(up)[0] - system.evaluate(dn)[0]) / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-7), system.labels()


# ---------------------------------------------------------------- multiplicities and constraints
def _pts():
    """Seven irregularly spaced points on an ellipse arc (smooth data of Fig. 2's size)."""
    a = np.array([0.0, 0.45, 1.1, 1.6, 2.3, 2.75, 3.3])
    return np.c_[3.0 * np.cos(a), 1.8 * np.sin(a)]


def test_g1_with_cubic_tangents_at_every_point():
    """Fig. 2(b): all interior multiplicities 2 and the cubic's tangent at every point."""
    p = _pts()
    n = len(p) - 1
    cub = ss.cubic_interpolant(p)
    th = cub.tangent_angles()
    sp = ss.interpolate(p, end_tangents="free", multiplicity=[1] + [2] * (n - 1) + [1],
                        tangents={i: th[i] for i in range(n + 1)})
    assert np.allclose(sp.theta, th, atol=1e-12)
    ra, rb = sp.span_radii()
    jumps = np.abs(rb[:-1] - ra[1:])
    assert np.all(jumps > 1e-6)  # the radius jumps at double knots
    assert np.allclose(sp.position(sp.s), p, atol=1e-10)


def _same(a, b, tol=1e-9):
    return (np.allclose(a.rho, b.rho, rtol=tol) and np.allclose(a.ds, b.ds, rtol=tol)
            and np.allclose(a.theta, b.theta, atol=tol))


def test_tangent_radius_curvature_constraints():
    """Pinning values of a known solution (the cubic-end-tangent spline) in other places gives it back."""
    p = _pts()
    ref = ss.interpolate(p)
    sp = ss.interpolate(p, end_tangents="free", tangents={3: ref.theta[3]}, radii={0: ref.rho[0]})
    assert _same(sp, ref) and sp.residual <= 1e-12
    sp = ss.interpolate(p, end_tangents="free", curvatures={6: 1 / ref.rho[6], 2: 1 / ref.rho[2]})
    assert _same(sp, ref)
    # and a value off the reference moves the curve so that the constraint holds exactly
    sp = ss.interpolate(p, end_tangents="free", radii={0: 1.5})
    assert abs(sp.rho[0] - 1.5) < 1e-12
    sp = ss.interpolate(p, end_tangents="free", curvatures={2: 0.25})
    assert abs(1 / sp.rho[2] - 0.25) < 1e-12


def test_user_equation_constraint():
    p = _pts()
    ref = ss.interpolate(p, end_tangents="cubic")  # its end tangent, pinned below, is the cubic's
    c = float(ref.rho[0] + 2 * ref.rho[1])
    sp = ss.interpolate(p, end_tangents="free", tangents={6: ref.theta[6]}, constraints=[f"rho_0 + 2*rho_1 - {c!r}"])
    assert _same(sp, ref)
    # a mild arclength ratio, from the reference itself: the constraint holds exactly
    c = float(1.05 * ref.ds[0] / ref.ds[1])
    sp = ss.interpolate(p, end_tangents="free", constraints=[f"ds_0 - {c!r}*ds_1"])
    assert abs(sp.ds[0] - c * sp.ds[1]) < 1e-10 and sp.residual <= 1e-12
    sp = ss.interpolate(p, end_tangents="free", constraints=["rho_6 - 0.9*rho_0"])
    assert abs(sp.rho[6] - 0.9 * sp.rho[0]) < 1e-10 and sp.residual <= 1e-12


def test_merge_makes_one_arc():
    """Fig. 2(d): the first two spans share one radius slope, i.e. form a single spiral arc."""
    p = _pts()
    sp = ss.interpolate(p, merge=[0], end_tangents="free")
    slope = np.diff(sp.rho) / sp.ds
    assert abs(slope[0] - slope[1]) < 1e-10
    # one arc: a spiral through p0..p2 with these end values matches the spline in the middle
    single = ss.interpolate(p[[0, 2]], end_tangents=(sp.theta[0], sp.theta[2]))
    assert np.allclose(single.rho, sp.rho[[0, 2]], rtol=1e-9)


def test_double_knot_radius_side():
    p = _pts()
    sp = ss.interpolate(p, multiplicity=[1, 1, 1, 2, 1, 1, 1], radii={3: (5.0, "before")})
    ia, ib = sp.layout.span_radii()
    assert abs(sp.rho[ib[2]] - 5.0) < 1e-12
    with pytest.raises(ss.InputError, match="double knot"):
        ss.interpolate(p, multiplicity=[1, 1, 1, 2, 1, 1, 1], radii={3: 1.9})


def test_minimum_norm_solution_satisfies_every_equation():
    p = _pts()
    sp = ss.interpolate(p, end_tangents="free")
    assert sp.residual <= 1e-12
    # evaluate the curve independently: it passes through every point with the solved tangents
    assert np.allclose(sp.position(sp.s), p, atol=1e-11)
    assert np.allclose(sp.tangent_angle(sp.s), sp.theta, atol=1e-11)


def test_single_span_baumgarten_farin():
    lam = np.array([0.2, 1.9])
    pts, theta, rho, s = log_spiral(0.25, lam)
    two_tangents = ss.interpolate(pts, end_tangents=(theta[0], theta[1]))
    assert np.allclose(two_tangents.rho, rho, rtol=1e-10)
    tangent_radius = ss.interpolate(pts, end_tangents="free", tangents={0: theta[0]}, radii={1: rho[1]})
    assert np.allclose(tangent_radius.rho, rho, rtol=1e-10) and np.allclose(tangent_radius.theta, theta, atol=1e-10)
    two_radii = ss.interpolate(pts, end_tangents="free", radii={0: rho[0], 1: rho[1]})
    assert np.allclose(two_radii.theta, theta, atol=1e-9)


# ---------------------------------------------------------------- evaluation of the result
def test_spline_evaluation_is_consistent():
    p = _pts()
    sp = ss.interpolate(p)
    s = np.linspace(0, sp.length, 2001)
    xy = sp.position(s)
    th = sp.tangent_angle(s)
    # the curve's own derivative is the tangent, dθ/ds the curvature
    d = np.gradient(xy, s, axis=0)
    assert np.allclose(np.arctan2(d[1:-1, 1], d[1:-1, 0]), np.angle(np.exp(1j * th[1:-1])), atol=1e-4)
    inner = (sp.s[:-1] + np.outer([0.1, 0.5, 0.9], sp.ds)).ravel()
    h = 1e-5
    dth = (sp.tangent_angle(inner + h) - sp.tangent_angle(inner - h)) / (2 * h)
    assert np.allclose(dth, sp.curvature(inner), rtol=1e-7)
    # radius linear within each span
    ra, rb = sp.span_radii()
    mid = sp.s[:-1] + 0.3 * sp.ds
    assert np.allclose(sp.radius(mid), 0.7 * ra + 0.3 * rb, rtol=1e-13)
    # continuity at knots from both sides
    e = 1e-9
    for k in sp.s[1:-1]:
        assert np.allclose(sp.position(k - e), sp.position(k + e), atol=1e-8)
        assert abs(sp.radius(k - e) - sp.radius(k + e)) < 1e-6


def test_json_round_trip_is_exact(tmp_path):
    sp = ss.interpolate(_pts(), multiplicity=[1, 1, 2, 1, 1, 1, 1], tangents={2: 2.85})
    path = tmp_path / "s.json"
    sp.to_json(path)
    back = ss.Spline.from_json(path)
    for name in ("points", "rho", "ds", "theta"):
        assert np.array_equal(getattr(back, name), getattr(sp, name))
    assert back.multiplicity == sp.multiplicity and back.families == sp.families
    assert back.iterations == sp.iterations and back.residual == sp.residual


def test_plot_has_the_paper_layout():
    sp = ss.interpolate(_pts())
    fig = sp.plot()
    ax0, ax1 = fig.axes
    labels = [t.get_text() for t in ax1.get_xticklabels()]
    assert labels[-1] == f"{sp.length:.2f}"
    assert ax1.get_ylabel().startswith("radius")


# ---------------------------------------------------------------- invariances and random data
def test_rigid_motion_scaling_and_reversal():
    p = _pts()
    sp = ss.interpolate(p)
    c, s_ = np.cos(0.8), np.sin(0.8)
    q = 3.5 * p @ np.array([[c, s_], [-s_, c]]) + [10.0, -4.0]
    sq = ss.interpolate(q)
    assert np.allclose(sq.rho, 3.5 * sp.rho, rtol=1e-9)
    assert np.allclose(sq.ds, 3.5 * sp.ds, rtol=1e-9)
    assert np.allclose(sq.theta - sp.theta, 0.8, atol=1e-9)
    rev = ss.interpolate(p[::-1])
    assert np.allclose(rev.rho, -sp.rho[::-1], rtol=1e-8)
    assert np.allclose(rev.ds, sp.ds[::-1], rtol=1e-8)


@st.composite
def convex_points(draw):
    """Points on an ellipse or a log spiral, irregularly spaced, total turning up to ~1.8π."""
    n = draw(st.integers(4, 30))
    gaps = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=n - 1, max_size=n - 1)))
    sweep = draw(st.floats(0.5, 1.8 * np.pi))
    t = draw(st.floats(0, 2 * np.pi)) + sweep * np.concatenate([[0], np.cumsum(gaps)]) / gaps.sum()
    if draw(st.booleans()):
        a = draw(st.floats(0.3, 3.0))
        # axis ratios up to 1.7 (curvature varying ~5x): G2 log-spiral splines are rigid, and on
        # sparse samples of more eccentric ellipses no spline with positive radii may exist (a
        # homotopy from the circle shows an end radius shrinking to zero on such data)
        b = a * draw(st.floats(1 / 1.7, 1.7))
        pts = np.c_[a * np.cos(t), b * np.sin(t)]
    else:
        pts, *_ = log_spiral(draw(st.floats(0.05, 0.5)), t)
    if draw(st.booleans()):
        pts = pts * [1, -1]
    d = np.diff(pts, axis=0)
    turn = np.abs(np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0], (d[:-1] * d[1:]).sum(axis=1)))
    # sampled finely enough for the polygon to show the curve: at most 60° of turning per point
    assume(turn.max() < np.radians(60))
    return pts


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(convex_points(), st.sampled_from(["cubic", "free"]))
def test_random_convex_point_sets_converge(pts, ends):
    sp = ss.interpolate(pts, end_tangents=ends)
    assert sp.converged and sp.residual <= 1e-10
    assert sp.iterations <= 15  # typically 3-6 (test_typical_iteration_counts); rough samples take more
    assert np.allclose(sp.position(sp.s), pts, atol=1e-9 * np.abs(pts).max())


def test_typical_iteration_counts():
    """The paper reports 3-5 Newton iterations; on smooth data the median here is within 3-6."""
    rng = np.random.default_rng(11)
    its = []
    while len(its) < 40:  # only samples whose points are not crowded count; none is made up
        n = rng.integers(5, 25)
        t = np.sort(rng.uniform(0, 1, n)) * rng.uniform(0.5, 1.5 * np.pi)
        a, b = rng.uniform(0.5, 2.0, 2)
        if np.min(np.diff(t)) > 0.02:
            its.append(ss.interpolate(np.c_[a * np.cos(t), b * np.sin(t)]).iterations)
    assert 3 <= np.median(its) <= 6


def test_many_points_linear_structure():
    """A long spline is solved with a sparse Jacobian whose nonzeros grow linearly."""
    lam = np.linspace(0, 6 * np.pi, 3001)
    pts, theta, rho, s = log_spiral(0.05, lam)
    sp = ss.interpolate(pts, end_tangents=(theta[0], theta[-1]))
    assert sp.converged and np.allclose(sp.rho, rho, rtol=1e-9)
    lay = Layout((1,) * 3001)
    system = System(pts, lay, ("logspiral",) * 3000, resolve([ss.Tangent(0, 0.0), ss.Tangent(3000, 1.0)], lay))
    _, J = system.evaluate(np.ones(lay.size))
    assert sps.issparse(J) and J.nnz <= 15 * 3000 + 2


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "pts,kw,match",
    [
        ([[0, 0]], {}, "at least 2 points"),
        ([[0, 0], [1, np.nan], [2, 1]], {}, "point 1 is not finite"),
        ([[0, 0], [1, 1], [1, 1], [2, 0]], {}, "points 1 and 2 coincide"),
        ([[0, 0], [1, 1], [2, 2], [3, 3]], {"kind": "logspiral"}, "collinear"),
        ([[0, 0], [1, 1], [2, 1], [3, 1], [4, 0]], {"kind": "logspiral"}, "points 1, 2 and 3 are collinear"),
        ([[0, 0], [1, 1], [2, 1], [3, 2], [4, 2]], {"kind": "logspiral"}, "span 1 needs an inflection"),
        ([[0, 0], [1, 0]], {}, "single span needs two"),
        (_pts(), {"tangents": {3: 1.0}}, "too many constraints"),
        (_pts(), {"tangents": {0: 1.0}, "end_tangents": "cubic"}, "fix the same unknown"),  # the cubic's pin there
        (_pts(), {"end_tangents": "free", "radii": {2: -1.0}}, "turns left"),
        (_pts(), {"multiplicity": [1, 3, 1, 1, 1, 1, 1]}, "1 or 2"),
        (_pts(), {"multiplicity": [2, 1, 1, 1, 1, 1, 1]}, "end points"),
        (_pts(), {"kind": "bogus"}, "unknown segment family"),
        (_pts(), {"constraints": ["foo - 1"]}, "not one of the unknowns"),
        (_pts(), {"merge": [5]}, "must both exist"),
        (_pts(), {"end_tangents": "free", "constraints": ["theta_2 - 1", "2*theta_2 - 2"]}, "dependent"),
    ],
)
def test_bad_input_is_a_clear_error(pts, kw, match):
    with pytest.raises(ss.InputError, match=match):
        ss.interpolate(pts, **kw)


def test_non_convergence_is_reported():
    with pytest.raises(ss.ConvergenceError, match=r"after 1 iterations: residual") as exc:
        ss.interpolate(_pts(), maxiter=1)
    assert exc.value.result is not None and not exc.value.result.converged
    sp = ss.interpolate(_pts(), maxiter=1, raise_on_failure=False)
    assert not sp.converged and sp.iterations == 1


def test_singular_jacobian_explained_or_named_generically():
    """A singular Jacobian names the dependent rows from its null space; one with a non-finite entry (where
    LAPACK's SVD may not converge) gets the generic message instead of numpy's LinAlgError."""
    from symspiral.core.solver import _explain_singular

    class _Sys:
        def labels(self):
            return ["interpolation x 0", "pin rho_1", "pin rho_1 again"]

    dependent = sps.csr_matrix(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0], [0.0, 2.0, 4.0]]))
    msg = _explain_singular(_Sys(), dependent)
    assert "pin rho_1" in msg and "pin rho_1 again" in msg and "interpolation" not in msg
    bad = sps.csr_matrix(np.array([[1.0, 0.0, 0.0], [0.0, np.nan, 2.0], [0.0, 2.0, np.inf]]))
    msg = _explain_singular(_Sys(), bad)
    assert "non-finite" in msg and "pin" not in msg
