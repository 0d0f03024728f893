"""Geometry on curves (symspiral.curves.geometry): against dense sampling and exact curves."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.curves import geometry
from symspiral.errors import InputError
from symspiral.io import read_svg_path
from symspiral.curves.ph import PHCubic

from _spiral_builders import build

SPIRAL = np.array([[1, 0], [0.61649339489, 1.06779788248], [-0.760128211885, 1.31658068325],
                   [-1.87445608759, 0.0], [-1.15558979701, -2.00154024112], [1.42482695411, -2.46787267652],
                   [3.51358562429, 0.0], [2.16610232975, 3.75179928952], [-2.67077555789, 4.62591896188]])
WAVE = np.array([[10.0, 9.0], [4.9, 5.6], [5.1, 4.6], [6.0, 2.8], [7.5, 0.9], [8.6, -1.0], [9.1, -3.6],
                 [8.7, -6.3]])  # inflects between points 3 and 4


def circle(R=2.0, a0=0.0, a1=np.pi, n=7, centre=(0.0, 0.0)):
    a = np.linspace(a0, a1, n)
    pts = np.c_[R * np.cos(a), R * np.sin(a)] + centre
    return ss.interpolate(pts, end_tangents=(a0 + np.pi / 2, a1 + np.pi / 2))


@pytest.fixture(scope="module")
def splines():
    return {
        "logspiral": ss.interpolate(SPIRAL),
        "auto": ss.interpolate(WAVE, kind="auto"),
        "clothoid": ss.interpolate(WAVE, kind="clothoid"),
        "lac:2": ss.interpolate(SPIRAL[:6], kind="lac", alpha=2),
    }


def dense(sp, n=200_001):
    """Samples (knots included); fewer for quadrature families, whose evaluation costs more."""
    if any(f != "logspiral" for f in sp.families):
        n = 5_001
    u = np.union1d(np.linspace(0.0, sp.length, n), sp.s)
    return u, sp.position(u)


def nearest(q, P, rows=16):
    """Distance from each of ``q`` to the nearest of the points ``P`` (in blocks of rows)."""
    return np.concatenate([np.min(np.hypot(q[i:i + rows, None, 0] - P[None, :, 0],
                                           q[i:i + rows, None, 1] - P[None, :, 1]), axis=1)
                           for i in range(0, len(q), rows)])


# ------------------------------------------------------------------------------------ projection
@pytest.mark.parametrize("name", ["logspiral", "auto", "lac:2"])
def test_project_is_the_global_nearest_point(splines, name):
    sp = splines[name]
    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = sp.bounding_box()
    q = np.c_[rng.uniform(x0 - 2, x1 + 2, 300), rng.uniform(y0 - 2, y1 + 2, 300)]
    s, d = sp.project(q)
    u, P = dense(sp, 50_001)
    brute = nearest(q, P)
    h = np.max(np.hypot(*np.diff(P, axis=0).T))
    # a foot point between samples h apart is nearer than the nearest sample by at most
    # brute - sqrt(brute² - (h/2)²) (Pythagoras; the curve's bending adds O(h²) more)
    assert np.all(d <= brute + 1e-12)
    assert np.all(d >= np.sqrt(np.maximum(brute**2 - (h / 2) ** 2, 0)) - h * h)
    assert np.allclose(np.hypot(*(sp.position(s) - q).T), d, rtol=0, atol=1e-12)


def test_project_exact_circle_and_centre():
    sp = circle(R=2.0)
    q = np.array([[0.0, 5.0], [3.0, 0.5], [-0.3, 0.2], [0.0, 0.0]])
    s, d = sp.project(q)
    assert np.allclose(d, np.abs(np.hypot(*q.T) - 2.0), rtol=0, atol=1e-12)
    assert np.allclose(s[:3], 2.0 * np.arctan2(q[:3, 1], q[:3, 0]), rtol=0, atol=1e-10)
    s1, d1 = sp.project([0.0, -3.0])  # below the half circle: nearest are its two ends
    assert isinstance(s1, float) and d1 == pytest.approx(np.hypot(2.0, 3.0), abs=1e-12)


def test_project_straight_line():
    x = np.linspace(0.0, 3.0, 5)
    sp = ss.interpolate(np.c_[x, 0.5 * x], kind="clothoid")
    s, d = sp.project([[1.0, 2.0], [-1.0, 0.0]])
    n = np.array([-0.5, 1.0]) / np.hypot(0.5, 1.0)
    assert d[0] == pytest.approx(abs(np.dot([1.0, 2.0], n)), abs=1e-12)
    assert s[0] == pytest.approx(np.dot([1.0, 2.0], [1.0, 0.5]) / np.hypot(1.0, 0.5), abs=1e-12)
    assert s[1] == 0.0 and d[1] == pytest.approx(1.0, abs=1e-14)


def test_project_on_associated_and_ph_curves(splines):
    sp = splines["logspiral"]
    ph = PHCubic.from_points((0, 0), (0.4, -0.5), (1, 0))
    ev = sp.evolute()
    for curve, knots in ((ev, ev.s), (sp.offset(-0.3), sp.s), (ph, [0.0, 1.0])):
        rng = np.random.default_rng(5)
        P = curve.position(np.union1d(np.linspace(knots[0], knots[-1], 100_001), knots))  # cusps at knots
        lo, hi = P.min(0) - 1, P.max(0) + 1
        q = rng.uniform(lo, hi, (100, 2))
        u, d = geometry.project(curve, q)
        brute = nearest(q, P)
        h = np.max(np.hypot(*np.diff(P, axis=0).T))
        assert np.all(d <= brute + 1e-12)
        assert np.all(d >= np.sqrt(np.maximum(brute**2 - (h / 2) ** 2, 0)) - h * h)  # as above


# ---------------------------------------------------------------------------------- bounding box
@pytest.mark.parametrize("name", ["logspiral", "auto", "clothoid", "lac:2"])
def test_bounding_box_against_dense_sampling(splines, name):
    sp = splines[name]
    box = np.array(sp.bounding_box())
    u, P = dense(sp)
    ref = np.r_[P.min(0), P.max(0)]
    # samples lie inside the box; the box exceeds the samples' spread by at most the sagitta
    # h²/(8 min|ρ|) of an extremum between two samples h apart
    assert np.all(box[:2] <= ref[:2] + 1e-13) and np.all(box[2:] >= ref[2:] - 1e-13)
    h = np.max(np.diff(u))
    assert np.allclose(box, ref, rtol=0, atol=h * h / (8 * np.min(np.abs(sp.radius(u)))) + 1e-13)


def test_bounding_box_exact_circle_and_evolute_cusps(splines):
    assert np.allclose(circle(R=2.0, a0=-0.3, a1=2.0).bounding_box(),
                       [2 * np.cos(2.0), 2 * np.sin(-0.3), 2.0, 2.0], rtol=0, atol=1e-12)
    ev = splines["logspiral"].evolute()
    box = np.array(geometry.bounding_box(ev))
    P = ev.position(np.union1d(np.linspace(0, ev.length, 400_001), ev.s))  # the cusps are at knots
    assert np.allclose(box, np.r_[P.min(0), P.max(0)], rtol=0, atol=1e-8)
    ph = PHCubic.from_points((0, 0), (0.4, -0.5), (1, 0))
    P = ph.position(np.linspace(0, 1, 400_001))
    assert np.allclose(geometry.bounding_box(ph), np.r_[P.min(0), P.max(0)], rtol=0, atol=1e-10)


# ------------------------------------------------------------------------------ split and reverse
@pytest.mark.parametrize("name", ["logspiral", "auto", "clothoid", "lac:2"])
def test_split_is_exact(splines, name):
    sp = splines[name]
    L = sp.length
    for s in (0.37 * L, sp.s[3], sp.s[2] + 1e-9):
        a, b = sp.split(s)
        assert a.length + b.length == pytest.approx(L, rel=1e-15)
        assert a.families + b.families[1 if s not in sp.s else 0:] == sp.families or s in sp.s
        u = np.linspace(0, a.length, 301)
        assert np.max(np.abs(a.position(u) - sp.position(u))) < 1e-12 * L
        assert np.max(np.abs(a.curvature(u) - sp.curvature(u))) < 1e-10
        v = np.linspace(0, b.length, 301)
        assert np.max(np.abs(b.position(v) - sp.position(s + v))) < 1e-12 * L
        assert np.max(np.abs(b.tangent_angle(v) - sp.tangent_angle(s + v))) < 1e-12
        assert np.max(np.abs(b.curvature(v) - sp.curvature(s + v))) < 1e-10
    with pytest.raises(InputError, match="strictly between"):
        sp.split(L)


def test_split_a_log_spiral_span_is_two_log_spiral_spans(spiral):
    pts, th, rho, s = spiral(0.2, np.linspace(0, 3, 4))
    sp = ss.interpolate(pts, end_tangents=(th[0], th[-1]))
    a, b = sp.split(0.5 * (s[1] + s[2]))
    mid = np.interp(0.5 * (s[1] + s[2]), s, rho)  # ρ is linear in arclength on the exact spiral
    assert a.families == ("logspiral",) * 2 and b.families == ("logspiral",) * 2
    assert a.rho[-1] == pytest.approx(mid, rel=1e-12) and b.rho[0] == pytest.approx(mid, rel=1e-12)


def test_split_keeps_double_knots():
    sp = build([1.0, 1.5, 3.0, 2.0, 2.5, 2.2], [1.0, 1.2, 0.8, 1.0], mult=(1, 1, 2, 1, 1))
    a, b = sp.split(sp.s[1] + 0.5 * sp.ds[1])
    assert a.multiplicity == (1, 1, 1) and b.multiplicity == (1, 2, 1, 1)
    assert b.rho[1:].tolist() == sp.rho[2:].tolist()  # the double knot's two radii, then the rest
    v = np.linspace(0, b.length, 200)
    assert np.max(np.abs(b.radius(v) - sp.radius(a.length + v))) < 1e-12


@pytest.mark.parametrize("name", ["logspiral", "auto", "clothoid", "lac:2"])
def test_reverse_is_the_same_curve_backwards(splines, name):
    sp = splines[name]
    r = sp.reverse()
    L = sp.length
    s = np.linspace(0, L, 1001)[1:-1]
    assert r.length == pytest.approx(L, rel=1e-15)
    assert np.max(np.abs(r.position(L - s) - sp.position(s))) < 1e-12 * L
    assert np.max(np.abs(r.curvature(L - s) + sp.curvature(s))) < 1e-10
    assert np.max(np.abs(np.cos(r.tangent_angle(L - s) - sp.tangent_angle(s)) + 1)) < 1e-12
    assert np.allclose(r.reverse().position(s), sp.position(s), rtol=0, atol=1e-12 * L)


def test_reverse_of_double_knots_and_evolute(splines):
    sp = build([1.0, 1.5, 3.0, 2.0, 2.5, 2.2], [1.0, 1.2, 0.8, 1.0], mult=(1, 1, 2, 1, 1))
    r = sp.reverse()
    assert r.multiplicity == (1, 1, 2, 1, 1)
    s = np.linspace(0, sp.length, 500)[1:-1]
    assert np.max(np.abs(r.radius(sp.length - s) + sp.radius(s))) < 1e-12
    ev = splines["logspiral"].evolute()  # cusps: the heading leaving a knot is not the arriving one
    re = ev.reverse()
    u = np.linspace(0, ev.length, 700)[1:-1]
    assert np.max(np.abs(re.position(ev.length - u) - ev.position(u))) < 1e-11


# ---------------------------------------------------------------------------------- transformed
def _similarity(angle, scale, shift, mirror=False):
    c, s = np.cos(angle), np.sin(angle)
    A = scale * np.array([[c, -s], [s, c]]) @ (np.diag([1.0, -1.0]) if mirror else np.eye(2))
    return np.c_[A, shift]


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("name", ["logspiral", "auto", "lac:2"])
def test_transformed_by_similarities(splines, name, mirror):
    sp = splines[name]
    M = _similarity(0.7, 1.9, (3.0, -2.0), mirror)
    t = sp.transformed(M)
    s = np.linspace(0, sp.length, 500)
    assert t.length == pytest.approx(1.9 * sp.length, rel=1e-14)
    assert np.max(np.abs(t.position(1.9 * s) - (sp.position(s) @ M[:, :2].T + M[:, 2]))) < 1e-12 * t.length
    sign = -1.0 if mirror else 1.0
    assert np.max(np.abs(t.curvature(1.9 * s) - sign * sp.curvature(s) / 1.9)) < 1e-10
    M3 = np.vstack([M, [0, 0, 1]])
    assert np.allclose(sp.transformed(M3).points, t.points, rtol=0, atol=0)


def test_log_spiral_maps_onto_itself_under_its_similarity(spiral):
    b = 0.15
    pts, th, _, _ = spiral(b, np.linspace(0, 4, 9))
    sp = ss.interpolate(pts, end_tangents=(th[0], th[-1]))
    phi0 = 1.3  # z -> e^{(b+i)φ0} z moves the spiral r = e^{bφ} along itself
    M = _similarity(phi0, np.exp(b * phi0), (0.0, 0.0))
    t = sp.transformed(M)
    P = t.position(np.linspace(0, t.length, 400))
    r = np.hypot(*P.T)
    on = np.exp(1j * np.log(r) / b) - (P[:, 0] + 1j * P[:, 1]) / r  # polar equation φ = log(r)/b
    assert np.max(np.abs(on)) < 1e-12
    assert np.allclose(t.rho, np.exp(b * phi0) * sp.rho, rtol=1e-14, atol=0)


def test_transformed_refuses_other_affine_maps(splines):
    sp = splines["logspiral"]
    with pytest.raises(InputError, match="similarity"):
        sp.transformed([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(InputError, match="similarity"):
        sp.transformed([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(InputError, match="last row"):
        sp.transformed([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.1, 0.0, 1.0]])
    with pytest.raises(InputError, match="2x3 or 3x3"):
        sp.transformed(np.eye(2))
    with pytest.raises(InputError, match="singular"):
        sp.transformed(np.zeros((2, 3)))


def test_family_without_subdivision_property_is_refused():
    fam = ss.register_family(ss.Family(name="quadratic-curvature-geom", curvature=lambda t, a, b: a + (b - a) * t**2,
                                       chord_method="quadrature"))
    x = np.linspace(0, 3, 5)
    sp = ss.interpolate(np.c_[x, 0.2 * x * x], kind=fam.key)
    with pytest.raises(InputError, match="closed under subdivision"):
        sp.split(0.3 * sp.length)
    with pytest.raises(InputError, match="symmetric under reversal"):
        sp.reverse()
    t = sp.transformed(_similarity(0.4, 2.0, (1.0, 1.0)))  # κ(t) = a + (b−a)t² is homogeneous and odd
    assert np.allclose(t.position(2 * np.array([0.3, 1.1])), sp.position([0.3, 1.1]) @ (
        _similarity(0.4, 2.0, (1.0, 1.0))[:, :2].T) + [1.0, 1.0], atol=1e-12)


# ------------------------------------------------------------------------------------ derivatives
@pytest.mark.parametrize("name", ["logspiral", "auto", "clothoid", "lac:2"])
def test_derivatives_against_finite_differences(splines, name):
    sp = splines[name]
    inside = [sp.s[i] + f * sp.ds[i] for i in range(sp.n_spans) for f in (0.3, 0.7)]
    s = np.array(inside)
    h = 1e-4 * sp.length
    for order in (1, 2, 3):
        lower = sp.position if order == 1 else (lambda u, o=order: sp.derivative(u, o - 1))
        fd = (lower(s + h) - lower(s - h)) / (2 * h)
        scale = np.max(np.abs(sp.derivative(s, order))) + 1
        assert np.max(np.abs(sp.derivative(s, order) - fd)) < 1e-6 * scale, order
    assert sp.derivative(np.zeros((2, 3)), 3).shape == (2, 3, 2)
    with pytest.raises(InputError, match="order"):
        sp.derivative(s, 4)


def test_derivatives_exact_circle():
    sp = circle(R=2.0)
    s = np.linspace(0, sp.length, 9)
    a = s / 2.0
    assert np.allclose(sp.derivative(s, 2), -0.5 * np.c_[np.cos(a), np.sin(a)], atol=1e-12)
    assert np.allclose(sp.derivative(s, 3), -0.25 * np.c_[-np.sin(a), np.cos(a)], atol=1e-12)


# ---------------------------------------------------------------------------------- intersections
def _brute_crossings(P, Q):
    """Crossings of two polylines (proper segment intersections), as points."""
    a0, a1 = P[:-1, None], P[1:, None]
    b0, b1 = Q[None, :-1], Q[None, 1:]

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d1, d2 = cross(a1 - a0, b0 - a0), cross(a1 - a0, b1 - a0)
    d3, d4 = cross(b1 - b0, a0 - b0), cross(b1 - b0, a1 - b0)
    hit = (d1 * d2 < 0) & (d3 * d4 < 0)
    i, j = np.nonzero(hit)
    t = d3[i, j] / (d3[i, j] - d4[i, j])
    return P[i] + t[:, None] * (P[i + 1] - P[i])


def test_intersections_of_two_splines_against_polylines(splines):
    sp = splines["logspiral"]
    a = np.radians(np.linspace(-170, 170, 15))
    other = ss.interpolate(np.c_[5 * np.cos(a), 2.5 * np.sin(a)])  # an ellipse's arc
    X = sp.intersections(other)
    ref = _brute_crossings(sp.sample(100)[1], other.sample(100)[1])
    assert len(X) == len(ref) >= 3
    d = np.hypot(X.points[:, None, 0] - ref[None, :, 0], X.points[:, None, 1] - ref[None, :, 1])
    assert np.max(np.min(d, axis=1)) < 1e-3  # chords of 100 samples per span are up to 2e-4 off the curves
    assert np.allclose(sp.position(X.s), other.position(X.t), rtol=0, atol=1e-12)
    assert not np.any(X.tangent) and np.all(np.diff(X.s) > 0)


def test_intersections_with_lines_exact_circle():
    sp = circle(R=2.0)
    X = sp.intersections(ss.Line((0.0, 1.0), (1.0, 0.0)))
    assert np.allclose(np.sort(X.points[:, 0]), [-np.sqrt(3), np.sqrt(3)], atol=1e-13)
    assert np.allclose(X.angle, np.pi / 3, atol=1e-12) and not np.any(X.tangent)
    top = sp.intersections([[-1.0, 2.0], [1.0, 2.0]])  # tangent at the top
    assert len(top) == 1 and top.tangent[0] and top.points[0] == pytest.approx([0.0, 2.0], abs=1e-10)
    assert top.t[0] == pytest.approx(0.5, abs=1e-10)
    assert len(sp.intersections(ss.Line((0.0, 2.1), (1.0, 0.0)))) == 0
    ends = sp.intersections(ss.Line((0.0, 0.0), (1.0, 0.0)))  # through both end points
    assert np.allclose(ends.s, [0.0, sp.length], atol=1e-12)


def test_intersections_with_lines_against_sign_changes(splines):
    for name in ("logspiral", "auto"):
        sp = splines[name]
        u, P = dense(sp, 100_001)
        for p, d in (((0.3, 0.1), (1.0, 0.4)), ((6.0, 0.0), (0.0, 1.0))):
            g = d[0] * (P[:, 1] - p[1]) - d[1] * (P[:, 0] - p[0])
            changes = int(np.sum(np.sign(g[:-1]) * np.sign(g[1:]) < 0) + np.sum(g[1:-1] == 0))  # a knot on the line
            X = sp.intersections(ss.Line(p, d))
            assert len(X) == changes
            assert np.allclose(X.points, np.asarray(p) + X.t[:, None] * np.asarray(d), atol=1e-12)


def test_tangent_circles_touch_once():
    a = circle(R=1.0, a0=0.0, a1=np.pi)                           # upper half, touching at (0, 1)
    b = circle(R=1.0, a0=np.pi, a1=2 * np.pi, centre=(0.0, 2.0))  # lower half of a circle above
    X = a.intersections(b)
    assert len(X) == 1 and X.tangent[0]
    assert X.points[0] == pytest.approx([0.0, 1.0], abs=1e-6)
    c = circle(R=1.0, a0=np.pi, a1=2 * np.pi, centre=(0.0, 2.001))  # a gap of 0.001: no meeting
    assert len(a.intersections(c)) == 0


def test_intersections_input_errors(splines):
    sp = splines["logspiral"]
    with pytest.raises(InputError, match="itself"):
        sp.intersections(sp)
    with pytest.raises(InputError, match="two points"):
        sp.intersections(np.zeros((3, 2)))
    with pytest.raises(InputError, match="nonzero"):
        ss.Line((0, 0), (0, 0))
    with pytest.raises(InputError, match="PHCubic"):
        geometry.project("not a curve", [0, 0])


# ------------------------------------------------------------------------------------------ SVG
def test_read_svg_path_nodes_and_closedness():
    pts, closed = read_svg_path("M10,10 h5 v5 l-5-5 z")
    assert pts.tolist() == [[10, 10], [15, 10], [15, 15]] and closed
    pts, closed = read_svg_path("m1 1 2 2 3 3")  # relative line-to after m
    assert pts.tolist() == [[1, 1], [3, 3], [6, 6]] and not closed
    pts, _ = read_svg_path("M0 0C1 1 2 1 3 0s3-1 3 0Q7 1 8 0t2 0A1 1 0 0110 0 a1 1 0 1 0 2 2 V5 H-1e1 L0 0")
    assert pts.tolist() == [[0, 0], [3, 0], [6, 0], [8, 0], [10, 0], [12, 2], [12, 5], [-10, 5], [0, 0]]
    pts, _ = read_svg_path("M0 0 L1 1 L1 1 L2 0", subpath=0)  # a zero-length segment is dropped
    assert len(pts) == 3


def test_read_svg_path_feeds_interpolate():
    d = "M 1 0 " + " ".join(f"L {np.cos(a):.12f} {np.sin(a):.12f}" for a in np.linspace(0, 2, 9)[1:])
    pts, _ = read_svg_path(d)
    sp = ss.interpolate(pts, end_tangents=(np.pi / 2, 2 + np.pi / 2))
    assert np.allclose(sp.rho, 1.0, atol=1e-9)  # the path's 12 decimals


@pytest.mark.parametrize("d, match", [
    ("10 10", "begin with a command"), ("M0 0 L1", "needs 2 numbers"), ("M0 0 Z M1 1 L2 2", "subpaths"),
    ("M0 0 a1 1 0 2 1 3 3", "arc flag"), ("M0 0 L1 __import__", "cannot read"), ("", "no path"),
    ("M0 0 L 1e999 0", "finite"),
])
def test_read_svg_path_errors(d, match):
    with pytest.raises(InputError, match=match):
        read_svg_path(d)


def test_derivatives_of_offsets_involutes_and_ph_cubics(splines):
    sp = splines["logspiral"]
    ph = PHCubic.from_points((0, 0), (0.4, -0.5), (1, 0))
    ev = sp.evolute()  # its length depends on the end condition: sampled inside it
    for curve, u, h in ((sp.offset(-0.3), np.array([1.3, 7.7, 15.1]), 1e-4), (sp.involute("eq18"), np.array([1.3, 7.7, 15.1]), 1e-4),
                        (ev, np.array([0.0713, 0.3917, 0.7231]) * ev.length, 1e-4), (ph, np.array([0.1, 0.5, 0.9]), 1e-5)):
        for order in (1, 2, 3):
            lower = curve.position if order == 1 else (lambda x, o=order, c=curve: c.derivative(x, o - 1))
            fd = (lower(u + h) - lower(u - h)) / (2 * h)
            got = curve.derivative(u, order)
            assert np.max(np.abs(got - fd)) < 1e-6 * (1 + np.max(np.abs(got))), (type(curve).__name__, order)
    assert np.allclose(ph.derivative(0.3, 1), ph.hodograph(0.3), rtol=1e-14, atol=1e-15)


def test_properties_under_random_similarities_and_cuts(splines):
    hyp = pytest.importorskip("hypothesis")
    st = pytest.importorskip("hypothesis.strategies")
    sp = splines["logspiral"]
    s = np.linspace(0, sp.length, 97)

    @hyp.settings(max_examples=30, deadline=None)
    @hyp.given(angle=st.floats(-7, 7), scale=st.floats(0.01, 100), dx=st.floats(-50, 50), dy=st.floats(-50, 50),
               mirror=st.booleans(), cut=st.floats(0.001, 0.999))
    def check(angle, scale, dx, dy, mirror, cut):
        M = _similarity(angle, scale, (dx, dy), mirror)
        t = sp.transformed(M)
        want = sp.position(s) @ M[:, :2].T + M[:, 2]
        assert np.max(np.abs(t.position(scale * s) - want)) < 1e-12 * (scale * sp.length + abs(dx) + abs(dy))
        a, b = t.split(cut * t.length)
        r = b.reverse()  # the tail, run backwards, ends where the cut was
        assert np.allclose(r.position(r.length), a.position(a.length), rtol=0, atol=1e-11 * t.length)
        box = np.array(t.bounding_box())
        assert np.all(box[:2] <= want.min(0) + 1e-12 * scale) and np.all(box[2:] >= want.max(0) - 1e-12 * scale)

    check()
