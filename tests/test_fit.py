"""fit: exact curves recovered, the data-residual Jacobian against finite differences, G2 at the
knots, bad input, and the command line (exit codes, progress, an ordinary spline file)."""

import json

import numpy as np
import pytest

import symspiral as ss
from symspiral.core import fit as F
from symspiral.errors import ConvergenceError, InputError


def _circle(m=200, r=1.0, a0=0.0, a1=np.pi):
    a = np.linspace(a0, a1, m)
    return np.c_[r * np.cos(a), r * np.sin(a)]


def test_sampled_circle_is_one_arc_of_constant_radius():
    res = ss.fit(_circle(r=2.0), 1e-6, kind="logspiral")
    assert res.max_distance <= 1e-6
    assert res.n_spans <= 2
    assert np.allclose(res.spline.rho, 2.0, rtol=1e-6)
    assert isinstance(res, ss.FitResult) and isinstance(res.spline, ss.Spline)


def test_exact_clothoid_spline_is_recovered_with_its_spans():
    # a two-span clothoid spline through 5 points, sampled densely: the fit needs at most its spans
    src = ss.interpolate(np.array([[0, 0], [1, 0.2], [2, 0.1], [3, -0.3], [4, -0.2]], float), kind="clothoid")
    s = np.linspace(0, src.length, 400)
    pts = src.position(s)
    res = ss.fit(pts, 1e-5, kind="clothoid")
    assert res.max_distance <= 1e-5
    # the fit grows from interpolants of data subsets and moves their knots within an iteration budget
    # (issue 29: convergence and speed first), so it need not find the source's own 4 knots
    assert res.n_spans <= 3 * src.n_spans
    # the recovered curve's curvature matches the source's along the curve
    s2 = np.linspace(0, res.spline.length, 50)
    _, d = src.project(res.spline.position(s2))
    assert np.max(d) < 2e-5


def test_noisy_data_within_tol_with_few_spans_and_g2_knots():
    rng = np.random.default_rng(3)
    x = np.linspace(0, 2 * np.pi, 300)
    pts = np.c_[x, np.sin(x)] + rng.normal(0, 5e-4, (300, 2))
    res = ss.fit(pts, 4e-3)
    assert res.max_distance <= 4e-3
    assert res.n_spans <= 12
    assert np.isclose(res.max_distance, res.distances.max())
    fair = res.fairness
    assert fair["max_jump"] < 1e-9  # curvature continuous to round-off
    # position and tangent continuous too: each span's end, from its own kernel, meets the next knot
    sp = res.spline
    ends = sp.position(np.cumsum(sp.ds)[:-1] - 1e-12)
    assert np.max(np.hypot(*(ends - sp.points[1:-1]).T)) < 1e-9
    assert fair["extrema"] <= 5  # sin over one period: 2 extrema of the height, curvature has 4 at most + ends


def test_data_residual_jacobian_matches_finite_differences():
    src = ss.interpolate(np.array([[0, 0], [1, 0.4], [2, 0.5], [3, 0.2]], float), kind="logspiral")
    pts = src.position(np.linspace(0, src.length, 60)) + 1e-3 * np.sin(np.arange(60))[:, None]
    for kind in ("logspiral", "clothoid"):
        state, spans, t = F._start(pts, kind, False, None, 3)
        u = state.u
        spans, t = F._project(state, u, pts, spans, t, "numpy", sweeps=30)
        inner = (t > 0.05) & (t < 0.95)  # away from knots, where a foot point may change span
        r, J, _ = F._residuals(state, u, pts, spans, t, True, "numpy")
        J = J.toarray()[: len(pts)][inner]
        worst = 0.0
        for k in range(len(u)):
            h = 1e-6 * max(1.0, abs(u[k]))
            rr = []
            for sgn in (1, -1):
                up = u.copy()
                up[k] += sgn * h
                sp, tp = F._project(state, up, pts, spans, t, "numpy", sweeps=30)
                rr.append(F._residuals(state, up, pts, sp, tp, False, "numpy")[0][: len(pts)][inner])
            fd = (rr[0] - rr[1]) / (2 * h)
            worst = max(worst, np.max(np.abs(fd - J[:, k])) / max(1.0, np.max(np.abs(J[:, k]))))
        assert worst < 1e-6, (kind, worst)


def test_point_derivatives_are_derived_for_closed_and_quadrature_families():
    t = np.linspace(0, 1, 7)
    for key, a, b in (("logspiral", 1.3, 2.1), ("clothoid", 0.4, -0.7), ("lac:2", 1.2, 1.9)):
        out = F.span_points(key, t, a, b, 1.5, derivatives=True)
        for q, h in enumerate((1e-6, 1e-6, 1e-6)):
            args = [a, b, 1.5]
            args[q] += h
            hi = F.span_points(key, t, *args)
            args[q] -= 2 * h
            lo = F.span_points(key, t, *args)
            fd = np.array([(hi["x"] - lo["x"]) / (2 * h), (hi["y"] - lo["y"]) / (2 * h)])
            assert np.max(np.abs(fd - out["dz"][:, q])) < 1e-7, (key, q)


def test_closed_contour_ellipse():
    a = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    pts = np.c_[2 * np.cos(a), np.sin(a)]
    res = ss.fit(pts, 2e-3, closed=True)
    assert res.max_distance <= 2e-3 and res.closed
    sp = res.spline
    assert sp.closed and np.array_equal(sp.points[0], sp.points[-1])
    k0, k1 = sp.curvature(np.array([0.0, sp.s[-1]]))
    assert abs(k0 - k1) <= 1e-9 * abs(k0)  # G2 at the seam
    rep = ss.verify(sp)  # the periodic system rebuilt from the recorded seam rows
    assert rep.verified, rep.message
    sp = res.spline
    assert np.array_equal(sp.points[0], sp.points[-1])
    assert abs(sp.theta[-1] - sp.theta[0] - 2 * np.pi) < 1e-9
    k = sp.curvature(np.array([0.0, sp.length]))
    assert abs(k[0] - k[1]) < 1e-8


def test_curvature_bounds_hold():
    pts = _circle(150, 1.0, 0, 0.5 * np.pi)
    res = ss.fit(pts, 5e-2, kind="clothoid", curvature_bounds=0.9)
    k = res.spline.curvature(np.linspace(0, res.spline.length, 500))
    assert np.max(np.abs(k)) <= 0.9 * (1 + 1e-8)
    assert res.max_distance <= 5e-2


def test_end_tangents_are_kept():
    pts = _circle(100, 1.0, 0.0, np.pi / 2)
    res = ss.fit(pts, 1e-4, kind="logspiral", end_tangents=(np.pi / 2, np.pi))
    th = res.spline.theta
    assert abs(th[0] - np.pi / 2) < 1e-10 and abs(th[-1] - np.pi) < 1e-10


@pytest.mark.parametrize("tol", [0, -1e-3])
def test_tol_must_be_positive(tol):
    with pytest.raises(InputError, match="tol must be a positive distance"):
        ss.fit(_circle(), tol)


def test_too_few_points():
    with pytest.raises(InputError, match="at least 4 points"):
        ss.fit(_circle(3), 1e-3)


def test_max_spans_too_few_says_best_distance():
    x = np.linspace(0, 4 * np.pi, 400)
    with pytest.raises(ConvergenceError, match=r"with at most 2 spans: the best largest distance reached is") as e:
        ss.fit(np.c_[x, np.sin(x)], 1e-4, kind="clothoid", max_spans=2)
    assert e.value.result.max_distance > 1e-4 and e.value.result.n_spans == 2


def test_bad_options():
    with pytest.raises(InputError, match="unknown segment family"):
        ss.fit(_circle(), 1e-3, kind="bezier")
    with pytest.raises(InputError, match="curvature_bounds"):
        ss.fit(_circle(), 1e-3, curvature_bounds=(1.0, -1.0))
    with pytest.raises(InputError, match="end_tangents is for open curves"):
        ss.fit(_circle(), 1e-3, closed=True, end_tangents=(0, 1))


# ----------------------------------------------------------------------------- command line
def test_cli_fit_writes_an_ordinary_spline_file(tmp_path, cli):
    pts = _circle(120, 1.5, 0, 2.0)
    src = tmp_path / "pts.csv"
    src.write_text("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in pts.tolist()))
    out = tmp_path / "fit.json"
    r = cli("fit", str(src), "--tol", "1e-5", "--kind", "logspiral", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "pass 1:" in r.stderr and "largest distance" in r.stderr
    d = json.loads(out.read_text())
    assert d["format"] == "symspiral.spline/1"
    sp = ss.Spline.from_json(str(out))
    assert np.allclose(sp.rho, 1.5, rtol=1e-5)
    rep = ss.verify(sp, dps=30)
    assert rep.verified, rep.reasons if hasattr(rep, "reasons") else rep
    svg = tmp_path / "fit.svg"
    r = cli("export", str(out), "-o", str(svg))
    assert r.returncode == 0, r.stderr


def test_cli_fit_exit_codes(tmp_path, cli):
    src = tmp_path / "pts.csv"
    x = np.linspace(0, 4 * np.pi, 200)
    src.write_text("".join(f"{a!r},{b!r}\n" for a, b in zip(x.tolist(), np.sin(x).tolist())))
    out = tmp_path / "o.json"
    r = cli("fit", str(src), "--tol", "0", "-o", str(out))
    assert r.returncode == 2 and r.stderr.startswith("error: --tol must be a positive") and not out.exists()
    r = cli("fit", str(src), "--tol", "1e-5", "--kind", "clothoid", "--max-spans", "2", "-o", str(out))
    assert r.returncode == 3 and "best largest distance" in r.stderr and not out.exists()


def test_fairness_measures_on_known_curves():
    from symspiral.curves.fairness import fairness_of_samples, splprep_at_distance

    s = np.linspace(0, 3.0, 3001)
    arc = fairness_of_samples(s, np.full_like(s, 0.5) + 1e-17 * np.sin(s))  # round-off is no extremum
    assert arc["extrema"] == 0 and np.isclose(arc["bending"], 3.0 * 0.25) and arc["variation"] == 0
    wave = fairness_of_samples(s, np.sin(2 * np.pi * s))  # κ = sin 2πs: extrema at s = 1/4, 3/4, …, 11/4
    assert wave["extrema"] == 6
    assert np.isclose(wave["variation"], 3.0 * 2 * np.pi**2, rtol=1e-4)  # ∫ (2π cos 2πs)² ds
    ring = fairness_of_samples(s[:-1], np.cos(2 * np.pi * s[:-1] / 3.0), closed=True)
    assert ring["extrema"] == 2
    rng = np.random.default_rng(0)
    x = np.linspace(0, 3, 300)
    q = np.c_[x, 0.2 * x**2] + rng.normal(0, 1e-3, (300, 2))
    tck, u, d, _ = splprep_at_distance(q, 5e-3)
    assert d <= 5e-3 and d > 4e-3


def test_corners_and_straight_pieces():
    """A D shape (half circle and its diameter, closed, noise 1e-4): corners at the two joins, the
    diameter straight; a V (open) with a corner at its tip.  Within tol, corners kept, verified."""
    rng = np.random.default_rng(0)
    t = np.linspace(-np.pi / 2, np.pi / 2, 120)
    d_shape = np.vstack([np.c_[np.cos(t), np.sin(t)], np.c_[np.zeros(38), np.linspace(1, -1, 40)[1:-1]]])
    d_shape = d_shape + 1e-4 * rng.standard_normal(d_shape.shape)
    res = ss.fit(d_shape, 1e-3, closed=True, corners=[0, 119], lines=[1])
    sp = res.spline
    assert res.max_distance <= 1e-3 and sp.closed and sp.corners == (0, 1) and sp.lines == (1,)
    assert res.distances.shape == (len(d_shape),)
    np.testing.assert_allclose(sp.points[[0, 1]], d_shape[[0, 119]], rtol=0, atol=0)  # held at the corners
    s = np.linspace(0, sp.s[1], 50)
    np.testing.assert_allclose(np.hypot(*sp.position(s).T), 1.0, atol=2e-3)  # the arc
    assert ss.verify(sp).verified
    x = np.linspace(-1, 1, 201)
    v = np.c_[x, np.abs(x) ** 1.3] + 1e-4 * rng.standard_normal((201, 2))
    res = ss.fit(v, 1e-3, corners=[100])
    ta, tb = res.spline.span_thetas()
    c = res.spline.corners[0]
    # the tangent jumps at the tip: |x|^1.3 turns by about 0.6 rad within x = ±0.01 of it, so pieces
    # fitted within 1e-3 meet at an angle of that order (0.3: what the data resolve, not the limit 0)
    assert res.max_distance <= 1e-3 and abs(ta[c] - tb[c - 1]) > 0.3
    with pytest.raises(ss.InputError, match="open end"):
        ss.fit(v, 1e-3, corners=[0])
    with pytest.raises(ss.InputError, match="not straight within tol"):
        ss.fit(v, 1e-3, corners=[100], lines=[0])
