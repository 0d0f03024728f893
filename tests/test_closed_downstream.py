"""Closed contours, corners, G1 points and straight spans downstream of the solver: geometry, evolute,
offsets, export, plots, LCG, verify and the spline editor.

Exact truths: a closed contour through points of a circle is that circle (its offset at w is the
circle of radius r − w, its evolute the centre); a square of corners is four straight lines; a
stadium is two half circles and two straight lines; every span of a log-spiral spline has LCG
slope 1 and every clothoid span slope −1.
"""

from __future__ import annotations

import functools
import io
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import symspiral
from symspiral.errors import InputError

R = 2.0


@functools.lru_cache(maxsize=None)
def circle():
    a = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    return symspiral.interpolate(np.c_[R * np.cos(a), R * np.sin(a)], closed=True)


def _ellipse_points():
    t = np.linspace(0.0, 2 * np.pi, 13)[:-1]
    return np.c_[2 * np.cos(t), np.sin(t)]


@functools.lru_cache(maxsize=None)
def ellipse():
    return symspiral.interpolate(_ellipse_points(), closed=True)


@functools.lru_cache(maxsize=None)
def ellipse_corners():
    return symspiral.interpolate(_ellipse_points(), closed=True, point_types={0: "corner", 6: "corner"})


@functools.lru_cache(maxsize=None)
def square():
    return symspiral.interpolate([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True, point_types=["corner"] * 4,
                                 lines=[0, 1, 2, 3])


def _stadium_points():
    a = np.linspace(-np.pi / 2, np.pi / 2, 5)
    return np.vstack([np.c_[1 + np.cos(a), np.sin(a)], np.c_[-1 - np.cos(a), -np.sin(a)]])


@functools.lru_cache(maxsize=None)
def stadium():
    """Half circles joined G2 (curvature 0) to the straight spans: clothoid spans, split neighbours."""
    return symspiral.interpolate(_stadium_points(), closed=True, lines=[4, 9])


@functools.lru_cache(maxsize=None)
def stadium_g1():
    """Half circles joined G1 to the straight spans: the exact stadium."""
    return symspiral.interpolate(_stadium_points(), closed=True, lines=[4, 9],
                                 point_types={0: "g1", 4: "g1", 5: "g1", 9: "g1"})


CURVES = {"circle": circle, "ellipse": ellipse, "ellipse_corners": ellipse_corners, "square": square,
          "stadium": stadium, "stadium_g1": stadium_g1}


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


# ----------------------------------------------------------------------------------- the test curves
def test_the_test_curves_are_what_they_claim():
    c = circle()
    s = np.linspace(0, c.length, 97)
    assert np.allclose(np.hypot(*c.position(s).T), R, rtol=0, atol=1e-13)
    assert c.seam == "g2" and c.corners == ()
    sq = square()
    assert sq.corners == (0, 1, 2, 3) and sq.lines == (0, 1, 2, 3) and sq.seam == "corner"
    st = stadium_g1()
    s = np.linspace(0, st.length, 400, endpoint=False)
    p = st.position(s)
    d = np.where(np.abs(p[:, 0]) <= 1, np.abs(np.abs(p[:, 1]) - 1),  # the straight parts: y = ±1
                 np.abs(np.hypot(np.abs(p[:, 0]) - 1, p[:, 1]) - 1))  # the half circles about (±1, 0)
    assert d.max() < 1e-12


# ----------------------------------------------------------------------------------------- geometry
@pytest.mark.parametrize("name", sorted(CURVES))
def test_reverse_keeps_closed_corners_and_lines(name):
    sp = CURVES[name]()
    rv = sp.reverse()
    L = sp.length
    s = np.linspace(0, L, 61)
    assert rv.closed and rv.seam == sp.seam
    n = sp.n_spans
    assert sorted(rv.corners) == sorted((n - c) % n for c in sp.corners)
    assert sorted(rv.lines) == sorted(n - 1 - i for i in sp.lines)
    assert np.abs(rv.position(L - s) - sp.position(s)).max() < 1e-12
    back = symspiral.Spline.from_json(rv.to_json())
    assert back.closed and back.corners == rv.corners and back.lines == rv.lines


@pytest.mark.parametrize("name", sorted(CURVES))
def test_split_of_a_closed_curve_is_one_open_curve_starting_there(name):
    sp = CURVES[name]()
    L = sp.length
    u = np.linspace(0, L, 83)
    for cut in (0.0, 0.3 * L, float(sp.s[2])):
        op = sp.split(cut)
        assert not op.closed and abs(op.length - L) < 1e-12 * L
        assert np.abs(op.position(u) - sp.position(cut + u)).max() < 1e-12
        assert np.allclose(op.points[0], sp.position(cut), atol=1e-13)
    # the old seam is an inner point of the seam's type
    op = sp.split(0.3 * L)
    j = int(np.argmin(np.abs(op.s - (L - 0.3 * L))))
    assert (j in op.corners) == (sp.seam == "corner")
    with pytest.raises(InputError, match=r"\[0, "):
        sp.split(L)


def test_split_of_the_square_keeps_its_corners_and_straight_spans():
    op = square().split(1.5)  # inside span 1
    assert np.allclose(op.points[0], (1.0, 0.5))
    assert op.corners == (1, 2, 3, 4) and op.lines == (0, 1, 2, 3, 4)
    a, b = op.split(2.0)  # an open curve still splits in two
    assert a.corners == (1, 2) and b.corners == (1, 2)
    assert np.allclose(a.position(a.length), b.position(0.0))


def test_transformed_keeps_closed_and_corners():
    sq = square()
    M = np.array([[0.0, -2.0, 1.0], [2.0, 0.0, 3.0]])  # rotation by π/2, scale 2, shift
    T = sq.transformed(M)
    s = np.linspace(0, sq.length, 41)
    assert T.closed and T.corners == sq.corners and T.lines == sq.lines
    assert np.abs(T.position(2 * s) - (sq.position(s) @ M[:, :2].T + M[:, 2])).max() < 1e-12
    F = circle().transformed([[-1, 0, 0], [0, 1, 0]])  # a reflection: still the closed circle
    assert F.closed and F.seam == "g2"
    assert np.abs(np.hypot(*F.position(s).T) - R).max() < 1e-13


def test_project_finds_the_nearest_point_across_the_seam():
    c = circle()
    L = c.length
    for ang, s_true in ((-0.01, L - 0.02), (0.01, 0.02), (0.0, 0.0)):
        s, d = c.project(1.5 * R * np.array([np.cos(ang), np.sin(ang)]))
        assert 0 <= s < L
        assert min(abs(s - s_true), L - abs(s - s_true)) < 1e-12 and abs(d - 0.5 * R) < 1e-12


def test_intersections_of_closed_curves():
    c = circle()
    hit = c.intersections([[0, 0], [1, 0]])  # through the seam point (2, 0): reported once
    assert len(hit) == 2 and np.allclose(sorted(hit.points[:, 0]), [-R, R], atol=1e-12)
    assert np.all((hit.s >= 0) & (hit.s < c.length))
    other = c.transformed([[1, 0, 1], [0, 1, 0]])  # the circle moved by 1 along x
    hit = c.intersections(other)
    y = np.sqrt(R**2 - 0.25)
    assert len(hit) == 2
    assert np.allclose(hit.points[np.argsort(hit.points[:, 1])], [[0.5, -y], [0.5, y]], atol=1e-12)


# ------------------------------------------------------------------------------- evolute and offsets
def test_the_evolute_of_a_closed_circle_collapses_to_the_centre():
    c = circle()
    s = np.linspace(0, c.length, 50)
    assert np.abs(c.centres_of_curvature(s)).max() < 1e-12
    with pytest.raises(InputError, match="collapses to the single point"):
        c.evolute()


def test_the_evolute_of_a_closed_contour_is_closed():
    el = ellipse()
    ev = el.evolute()
    assert ev.closed and np.array_equal(ev.points[0], ev.points[-1])
    s = np.linspace(0, el.length, 241)
    assert np.abs(ev.position(ev.sigma(s)) - el.centres_of_curvature(s)).max() < 1e-12
    assert len(ev.cusps) == 4  # the four vertices of the ellipse-like contour
    assert abs(ev.length - np.sum(np.abs(np.diff(el.span_radii(), axis=0)))) < 1e-12
    assert symspiral.Spline.from_json(ev.to_json()).closed


def test_the_evolute_of_a_contour_with_corners_comes_in_components():
    from symspiral.curves.associated import evolute_components

    el = ellipse_corners()
    with pytest.raises(InputError, match="disconnected at point 6"):
        el.evolute()
    parts = evolute_components(el)
    assert len(parts) == 2 and not any(p.closed for p in parts)
    for p in parts:  # each is the centres of curvature of its piece
        sig = np.linspace(0, p.length, 30)[:-1]  # (the end is the corner: the next span's centre there)
        s = p.s_of_sigma(sig)
        assert np.abs(p.position(sig) - el.centres_of_curvature(s)).max() < 1e-9


@pytest.mark.parametrize("w", [0.5, -0.5])
def test_offset_of_a_closed_circle_is_the_closed_circle_of_radius_r_minus_w(w):
    o = circle().offset(w)
    s = np.linspace(0, circle().length, 101)
    assert o.closed and o.regular
    assert np.abs(np.hypot(*o.position(s).T) - (R - w)).max() < 1e-13
    assert np.abs(o.radius(s) - (R - w)).max() < 1e-13
    ap = o.approximate(1e-8)
    assert ap.closed and np.array_equal(ap.points[0], ap.points[-1]) and ap.seam == "g2"
    assert np.abs(ap.rho - (R - w)).max() < 1e-12 and ap.max_distance <= 1e-8
    assert abs(ap.length - 2 * np.pi * (R - w)) < 1e-11


def test_offset_of_the_square_is_its_sides_moved_inward_and_gaps_at_corners():
    o = square().offset(0.1)  # a left turn: the left normal points inside
    s = np.array([0.2, 0.7, 1.3, 2.5, 3.9])
    want = np.array([[0.2, 0.1], [0.7, 0.1], [0.9, 0.3], [0.5, 0.9], [0.1, 0.1]])
    assert np.abs(o.position(s) - want).max() < 1e-14
    assert not o.closed and [x.knot for x in o.singularities if x.kind == "gap"] == [0, 1, 2, 3]
    with pytest.raises(InputError, match="gap at the corner point 0"):
        o.approximate(1e-6)


# ------------------------------------------------------------------------------------------- export
def _path_d(svg: str) -> str:
    paths = re.findall(r'<path d="([^"]*)"', svg)
    assert len(paths) == 1
    return paths[0]


def test_svg_of_a_closed_circle_is_one_closed_path():
    from symspiral.export.formats import to_svg

    svg, approx = to_svg(circle(), 1e-9)
    d = _path_d(svg)
    assert d.count("M") == 1 and d.rstrip().endswith("Z") and d.count("Z") == 1
    assert approx.closed and len(approx.joins) == len(approx.pieces) and set(approx.joins) == {"G2"}
    assert np.array_equal(approx.pieces[-1].control_points[3], approx.pieces[0].control_points[0])
    assert np.abs(np.hypot(*approx.evaluate(16).T) - R).max() < 1e-9


def test_svg_of_the_square_is_four_line_segments():
    from symspiral.export.formats import to_svg

    svg, approx = to_svg(square(), 1e-9)
    d = _path_d(svg)
    assert "C" not in d and d.count("L") == 4 and d.endswith("Z")
    nums = np.array([float(v) for v in re.findall(r"-?\d[\d.e+-]*", d)]).reshape(-1, 2)
    assert np.allclose(nums, [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], atol=1e-14)
    assert approx.joins == ("corner",) * 4


def test_svg_of_the_stadium_draws_its_straight_spans_as_lines():
    from symspiral.export.formats import to_svg

    st = stadium_g1()
    svg, approx = to_svg(st, 1e-7)
    d = _path_d(svg)
    segs = re.findall(r"L (\S+) (\S+)", d)
    assert len(segs) == 2 and d.endswith("Z") and approx.max_deviation <= 1e-7
    ends = np.array(segs, float)
    assert np.allclose(ends[np.argsort(ends[:, 1])], [[1, -1], [-1, 1]], atol=1e-12)
    # its offset outwards (to the right of a left-turning contour): closed, sides at y = ±1.25
    o = st.offset(-0.25)
    svg, approx = to_svg(o, 1e-7)
    d = _path_d(svg)
    ends = np.array(re.findall(r"L (\S+) (\S+)", d), float)
    assert o.closed and approx.closed and d.endswith("Z") and len(ends) == 2
    assert np.allclose(ends[np.argsort(ends[:, 1])], [[1, -1.25], [-1, 1.25]], atol=1e-12)


def test_dxf_of_a_closed_contour_is_one_closed_spline_entity():
    ezdxf = pytest.importorskip("ezdxf")
    from symspiral.export.formats import to_dxf

    for sp in (circle(), square()):
        text, approx = to_dxf(sp, 1e-9)
        ents = list(ezdxf.read(io.StringIO(text)).modelspace())
        assert len(ents) == 1 and ents[0].dxftype() == "SPLINE" and ents[0].closed
        cp = np.asarray(ents[0].control_points)[:, :2]
        assert np.array_equal(cp[0], cp[-1])
    # the square: every piece's control points lie on its side, weights 1 (straight)
    for p in approx.pieces:
        a, b = p.control_points[0], p.control_points[3]
        cross = (p.control_points[:, 0] - a[0]) * (b[1] - a[1]) - (p.control_points[:, 1] - a[1]) * (b[0] - a[0])
        assert p.line and np.abs(cross).max() < 1e-15 and np.all(p.weights == 1)


# -------------------------------------------------------------------------------------------- plots
def _gids(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_radius_graph_marks_corners_and_straight_spans():
    from symspiral.plot import radius_axis

    sq = square()
    fig, ax = plt.subplots()
    radius_axis(ax, sq)
    bands = _gids(ax, "straight")
    assert len(bands) == 4
    got = sorted((round(b.get_x(), 12), round(b.get_x() + b.get_width(), 12)) for b in bands)
    assert got == [(round(a, 12), round(b, 12)) for a, b in zip(sq.s[:-1], sq.s[1:])]
    dashed = [a for a in _gids(ax, "corner") if a.get_linestyle() == "--"]
    marks = [a for a in _gids(ax, "corner") if a.get_marker() == "v"]
    want = sorted(list(sq.s[list(sq.corners)]) + [sq.length])  # the seam's corner at both ends
    assert sorted(float(a.get_xdata()[0]) for a in dashed) == pytest.approx(want)
    assert sorted(float(a.get_xdata()[0]) for a in marks) == pytest.approx(want)
    # the radius is not drawn over the straight spans
    assert not np.any(np.isfinite(ax.lines[0].get_ydata()))


def test_radius_graph_of_a_smooth_closed_curve_has_no_marks():
    from symspiral.plot import radius_axis

    fig, ax = plt.subplots()
    radius_axis(ax, ellipse())
    assert not _gids(ax, "corner") and not _gids(ax, "straight")
    fig, ax = plt.subplots()
    el = ellipse_corners()
    radius_axis(ax, el)
    dashed = [a for a in _gids(ax, "corner") if a.get_linestyle() == "--"]
    assert sorted(float(a.get_xdata()[0]) for a in dashed) == pytest.approx([0.0, el.s[6], el.length])
    fig = stadium().plot()  # the whole figure: no warnings, the straight spans shaded
    assert len(_gids(fig.axes[1], "straight")) == 2


# ---------------------------------------------------------------------------------------------- LCG
def test_lcg_of_closed_and_typed_splines():
    from symspiral.curves import lcg

    res = lcg.analyze(ellipse_corners())  # log-spiral spans: slope 1 on every branch
    assert res.kind == "curve" and abs(res.fitted_slope - 1) < 1e-12
    assert np.allclose(res.branch_slopes, 1.0, atol=1e-12)
    st = stadium()  # clothoid spans: slope −1; the straight spans' samples are in no branch
    res = lcg.analyze(st)
    assert abs(res.fitted_slope + 1) < 1e-12 and np.allclose(res.branch_slopes, -1.0, atol=1e-12)
    span = np.clip(np.searchsorted(st.s, res.s, side="right") - 1, 0, st.n_spans - 1)
    on_line = np.isin(span, st.lines)
    assert on_line.any() and np.all(res.kappa[on_line] == 0)
    used = np.concatenate(res.branches)
    assert not np.any(on_line[used])
    assert lcg.analyze(square()).kind == "line"


# ------------------------------------------------------------------------------------------- verify
@pytest.mark.parametrize("name", ["circle", "ellipse", "ellipse_corners"])
def test_verify_and_certify_closed_log_spiral_splines(name):
    rep = symspiral.verify(CURVES[name](), certify=True)
    assert rep.square and rep.verified and rep.certified, rep.message
    assert rep.digits >= 12 and rep.certified_digits >= 12


@pytest.mark.parametrize("name", ["square", "stadium", "stadium_g1"])
def test_verify_and_certify_splines_with_straight_spans(name):
    """Straight spans are clothoid spans: certified with Arb's enclosure of the clothoid moments."""
    from symspiral.interval import have_arb

    sp = CURVES[name]()
    rep = symspiral.verify(sp, certify=have_arb())
    assert rep.square and rep.verified and rep.digits >= 12, rep.message
    if have_arb():
        assert rep.certified and rep.certified_digits >= 12
    if name == "stadium":  # the G2 joins split the curved neighbours: free points in the system
        assert sp.free_points and any(n.startswith("x_") for n in rep.unknowns)


def test_verify_fails_on_an_edited_closed_spline():
    import dataclasses

    c = circle()
    rho = c.rho.copy()
    rho[3] *= 1 + 1e-9
    rep = symspiral.verify(dataclasses.replace(c, rho=rho))
    assert not rep.verified and rep.digits < 12


def test_mpmath_logdiv_keeps_its_digits_near_a_circle():
    from mpmath import mp

    from symspiral.numeric.special import mp_logdiv

    with mp.workdps(50):
        for a, b in ((mp.mpf(2.0000000000000009), mp.mpf(1.9999999999999999)),  # radii of the closed circle
                     (mp.mpf(2.0000000000000009), mp.mpf(2.0000000000000009) + mp.mpf("1e-40"))):
            with mp.workdps(200):
                ref = mp.log1p((b - a) / a) / (b - a)
            assert abs(mp_logdiv(a, b) - ref) < mp.mpf(10) ** -49  # ten units in the 50th digit


# ------------------------------------------------------------------------------------------- editor
def _key(fig, ax, key, xy):
    from matplotlib.backend_bases import KeyEvent

    x, y = ax.transData.transform(np.asarray(xy, float))
    fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", fig.canvas, key, x, y))


@pytest.mark.filterwarnings("ignore:matplotlib back end")
def test_spline_editor_toggles_closed_and_cycles_point_types():
    from symspiral.editors import SplineEditor

    P = _ellipse_points()[::2]
    ed = SplineEditor(P)
    assert not ed.spline.closed and ed.error is None
    _key(ed.fig, ed.ax, "c", (9, 9))
    assert ed.closed and ed.spline.closed and ed.spline.n_spans == len(P) and "closed" in ed.status
    s = np.linspace(0, ed.spline.length, 5)
    assert np.allclose(ed.spline.position(s[0]), ed.spline.position(s[-1]))
    _key(ed.fig, ed.ax, "t", P[2])
    assert ed.point_types[2] == "g1" and ed.spline.multiplicity[2] == 2
    _key(ed.fig, ed.ax, "t", P[2])
    assert ed.point_types[2] == "corner" and ed.spline.corners == (2,)
    assert np.allclose(np.c_[ed._corner_pts.get_data()], P[[2]])
    _key(ed.fig, ed.ax, "t", P[2])
    assert ed.point_types[2] == "g2" and ed.spline.corners == ()
    _key(ed.fig, ed.ax, "t", P[0])
    _key(ed.fig, ed.ax, "t", P[0])
    assert ed.spline.corners == (0,) and ed.spline.seam == "corner"
    # opening again: an open end has no type
    _key(ed.fig, ed.ax, "c", (9, 9))
    assert not ed.spline.closed and ed.point_types[0] == "g2" and ed.error is None
    _key(ed.fig, ed.ax, "t", P[0])
    assert ed.point_types[0] == "g2" and "open end" in ed.status


@pytest.mark.filterwarnings("ignore:matplotlib back end")
def test_spline_editor_passes_closed_and_types_only_when_used():
    from symspiral.editors import SplineEditor

    calls = []

    def interp(points, **options):
        calls.append(options)
        return symspiral.interpolate(points, **options)

    P = _ellipse_points()[::2]
    ed = SplineEditor(P, interpolate=interp)
    assert calls[-1] == {}
    ed.toggle_closed()
    assert calls[-1] == {"closed": True}
    ed.set_point_type(1, "corner")
    assert calls[-1] == {"closed": True, "point_types": ["g2", "corner", "g2", "g2", "g2", "g2"]}
    i = ed.add_point((2.1, -0.3))  # nearest to the closing leg (last point to the first)
    assert i == len(ed.points) - 1 and len(ed.point_types) == len(ed.points) and ed.spline.closed


def test_command_line_exports_and_verifies_a_closed_cornered_spline(tmp_path, capsys):
    from symspiral.cli import main

    p = tmp_path / "square.json"
    square().to_json(p)
    out = tmp_path / "square.svg"
    assert main(["export", str(p), "--format", "svg", "-o", str(out)]) == 0
    d = _path_d(out.read_text())
    assert d.count("L") == 4 and d.endswith("Z")
    assert main(["verify", str(p)]) == 0
    assert '"verified": true' in capsys.readouterr().out


def test_arclength_wraps_at_the_knots_own_end():
    """``length`` (a pairwise sum) and the last knot (a cumulative sum) may differ by ulps: evaluation
    up to the last knot stays on the last span, so no span of a fair closed spline looks like a loop."""
    import warnings

    from symspiral.diagnostics import span_turning

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a LoopWarning would be an error here
        sp = symspiral.interpolate(_ellipse_points(), closed=True, point_types={3: "g1"})
    assert np.all(span_turning(sp) < np.pi / 2)
    end = float(sp.s[-1])
    assert abs(float(sp.tangent_angle(np.nextafter(end, 0.0))) - sp.theta[-1]) < 1e-9
    assert np.allclose(sp.position(end), sp.points[0], atol=1e-13)


def test_offset_of_a_closed_contour_with_a_g1_point_is_closed_and_g1_there():
    el = symspiral.interpolate(_ellipse_points(), closed=True, point_types={3: "g1"})
    o = el.offset(0.1)
    ap = o.approximate(1e-6)
    assert ap.closed and ap.seam == "g1"  # the fit starts at the radius jump, which is its seam
    assert np.allclose(ap.points[0], o.position(el.s[3]), atol=1e-12)
    s = np.linspace(0, el.length, 200)
    assert ap.project(o.position(s))[1].max() <= 1e-6
