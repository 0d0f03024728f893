"""Any curve into a fontTools pen, UFO glyphs and TrueType through Cu2QuPen: the cubics checked against
the curve by dense sampling, on-curve points at knots and extrema, deterministic piece counts, pens that
raise, and glyph lib entries that are not splines."""

import functools
import json

import numpy as np
import pytest

import symspiral as ss
from symspiral.curves.ph import PHCubic
from symspiral.curves.ph_quintic import PHQuintic, ph_quintic_spline
from symspiral.errors import InputError
from symspiral.export.pens import cubic_outline, piece_counts


class Recorder:
    """A minimal segment pen (so the core tests need no fontTools)."""

    def __init__(self):
        self.ops = []

    def moveTo(self, p):
        self.ops.append(("moveTo", (p,)))

    def lineTo(self, p):
        self.ops.append(("lineTo", (p,)))

    def curveTo(self, *pts):
        self.ops.append(("curveTo", pts))

    def closePath(self):
        self.ops.append(("closePath", ()))

    def endPath(self):
        self.ops.append(("endPath", ()))


def segments(ops):
    """Cubic control points (k, 4, 2) of the recorded contour (lines as cubics at thirds)."""
    out, cur = [], None
    for op, pts in ops:
        if op == "moveTo":
            cur = np.array(pts[0])
        elif op == "lineTo":
            p = np.array(pts[0])
            out.append([cur, cur + (p - cur) / 3, p - (p - cur) / 3, p])
            cur = p
        elif op == "curveTo":
            c = [cur] + [np.array(q) for q in pts]
            out.append(c)
            cur = c[-1]
    return np.array(out, float)


def bez(P, t):
    t = t[..., None]
    u = 1 - t
    return u**3 * P[..., 0, :] + 3 * u * u * t * P[..., 1, :] + 3 * u * t * t * P[..., 2, :] + t**3 * P[..., 3, :]


def dense_distance(curve, segs, *, u, num=200):
    """Largest distance, both ways, between the cubics and the curve, sampled densely.

    Cubic points -> curve: the curve's global projection, and Newton from the proportional parameter
    inside the piece (``u``: the pieces' parameter ends); each finds a point of the curve, so the
    smaller of the two is still an upper bound of the distance (the global search can miss the foot
    point next to an evolute's cusp).  Curve points -> cubics likewise: the nearest dense cubic sample,
    Newton from it, and Newton on the piece's own cubic."""
    from symspiral.curves.geometry import as_curve
    from symspiral.numeric.projection import project

    t = np.linspace(0, 1, num)
    Q = bez(segs[:, None], t[None]).reshape(-1, 2)
    _, d1 = curve.project(Q)
    lo, hi = np.repeat(u[:, 0], num), np.repeat(np.nextafter(u[:, 1], u[:, 0]), num)
    _, dl = project(as_curve(curve).evaluate, Q, lo + np.tile(t, len(u)) * (hi - lo), lo, hi, iterations=40)
    d1 = np.minimum(d1, dl)
    # curve points -> cubics
    from scipy.spatial import cKDTree

    lo, hi = u[:, 0], np.nextafter(u[:, 1], u[:, 0])
    C = curve.position((lo[:, None] + (hi - lo)[:, None] * t[None]).ravel())
    dn, j = cKDTree(Q).query(C)
    d2 = np.minimum(dn, foot(C, segs[j // num], t[j % num]))
    d2 = np.minimum(d2, foot(C, np.repeat(segs, num, axis=0), np.tile(t, len(segs))))
    return max(d1.max(), d2.max())


def foot(C, P, tt, steps=30):
    """Distance from points C (m, 2) to cubics P (m, 4, 2) by Newton on t from ``tt`` (clipped to [0, 1])."""
    for _ in range(steps):
        u_ = 1 - tt
        B = bez(P, tt)
        d1b = 3 * (u_**2)[:, None] * (P[:, 1] - P[:, 0]) + 6 * (u_ * tt)[:, None] * (P[:, 2] - P[:, 1]) \
            + 3 * (tt**2)[:, None] * (P[:, 3] - P[:, 2])
        d2b = 6 * u_[:, None] * (P[:, 2] - 2 * P[:, 1] + P[:, 0]) + 6 * tt[:, None] * (P[:, 3] - 2 * P[:, 2] + P[:, 1])
        r = C - B
        f = np.sum(r * d1b, 1)
        fp = -np.sum(d1b * d1b, 1) + np.sum(r * d2b, 1)
        tt = np.clip(tt - f / np.where(np.abs(fp) > 1e-300, fp, -1e-300), 0, 1)
    return np.hypot(*(C - bez(P, tt)).T)


class _Curves(dict):
    """The curves by name, each built at its first use (not at import: the PH curves' first construction
    takes seconds, which every process that imports this module would pay), then kept."""

    def __init__(self, makers):
        super().__init__()
        self.makers = makers

    def __iter__(self):
        return iter(self.makers)

    def __len__(self):
        return len(self.makers)

    def __missing__(self, name):
        self[name] = curve = self.makers[name]()
        return curve


_A = np.linspace(0, 2 * np.pi, 7)[:-1]
_PTS = np.array([[0.0, 0.0], [100.0, 40.0], [200.0, 20.0], [300.0, 90.0], [380.0, 200.0]])


@functools.lru_cache(maxsize=None)
def _bow():
    b = np.linspace(0.3, 2.4, 5)
    return ss.interpolate(np.c_[np.cos(b), np.sin(b)] * (200 + 60 * b)[:, None], kind="logspiral")


CURVES = _Curves({
    "spline": lambda: ss.interpolate(_PTS),  # log spirals with a clothoid span at the inflection
    "clothoid": lambda: ss.interpolate(_PTS, kind="clothoid"),
    "closed": lambda: ss.interpolate(np.c_[300 * np.cos(_A), 200 * np.sin(_A)] + 400, closed=True),
    "offset": lambda: CURVES["closed"].offset(20.0),
    "evolute": lambda: _bow().evolute(),
    "involute": lambda: _bow().involute(),
    "ph-cubic": lambda: PHCubic.from_points((0, 0), (100, 150), (300, 0)),
    "ph-quintic": lambda: PHQuintic.hermite((0, 0), (300, 0), (300, 300), (300, -300)),
    "ph-quintic-spline": lambda: ph_quintic_spline(_PTS),
    "ph-quintic-closed": lambda: ph_quintic_spline(np.c_[300 * np.cos(_A), 180 * np.sin(_A)], closed=True),
})


@pytest.mark.parametrize("name", list(CURVES))
@pytest.mark.parametrize("tol", [0.5, 1e-4])
def test_every_curve_draws_within_tol(name, tol):
    curve = CURVES[name]
    pen = Recorder()
    out = curve.draw(pen, tol=tol)
    ops = [op for op, _ in pen.ops]
    assert ops[0] == "moveTo" and ops[-1] == ("closePath" if getattr(curve, "closed", False) else "endPath")
    assert set(ops[1:-1]) <= {"curveTo", "lineTo"}
    segs = segments(pen.ops)
    assert len(segs) == len(out.span) == sum(out.counts)  # count pieces per span
    assert dense_distance(curve, segs, u=out.u) <= tol
    assert out.max_deviation <= 0.5 * tol
    # knots are on-curve points, exactly where the curve is (to rounding)
    knots = np.asarray(curve.knots, float)
    on = np.vstack([segs[:, 0], segs[-1:, 3]])
    kp = curve.position(np.r_[knots[:-1], np.nextafter(knots[-1], knots[-2])])
    scale = float(np.max(np.abs(on)))
    assert np.max(np.min(np.hypot(kp[:, None, 0] - on[None, :, 0], kp[:, None, 1] - on[None, :, 1]), 1)) \
        <= 1e-9 * scale
    if getattr(curve, "closed", False):
        assert tuple(segs[-1, 3]) == tuple(segs[0, 0])
    # deterministic: powers of two per span, the same again
    assert all(c & (c - 1) == 0 for c in out.counts)
    again = Recorder()
    curve.draw(again, tol=tol)
    assert again.ops == pen.ops


def test_counts_grow_as_tol_shrinks_and_error_follows():
    sp = CURVES["spline"]
    prev = None
    for tol in (1.0, 1e-2, 1e-4, 1e-6):
        out = cubic_outline(sp, tol)
        assert out.max_deviation <= 0.5 * tol
        if prev is not None:
            assert all(a >= b for a, b in zip(out.counts, prev)) and out.counts != prev
        prev = out.counts


@pytest.mark.parametrize("name", ["closed", "spline", "ph-quintic", "offset"])
def test_extrema_are_on_curve_points(name):
    curve = CURVES[name]
    pen = Recorder()
    out = curve.draw(pen, tol=0.01, extrema=True)
    segs = segments(pen.ops)
    on = np.vstack([segs[:, 0], segs[-1:, 3]])
    x0, y0, x1, y1 = curve.bounding_box()
    # the bounding box of the on-curve points is the curve's (its extrema are among them)
    assert on[:, 0].min() == pytest.approx(x0, abs=1e-9 * 400) and on[:, 0].max() == pytest.approx(x1, abs=1e-9 * 400)
    assert on[:, 1].min() == pytest.approx(y0, abs=1e-9 * 400) and on[:, 1].max() == pytest.approx(y1, abs=1e-9 * 400)
    # every local extremum of x or y, found by dense sampling, is an on-curve point, with axis-parallel handles
    k = np.asarray(curve.knots, float)
    for a, b in zip(k[:-1], k[1:]):
        u = np.linspace(a, np.nextafter(b, a), 20001)
        P = curve.position(u)
        for axis in (0, 1):
            v = P[:, axis]
            j = np.flatnonzero((v[1:-1] - v[:-2]) * (v[2:] - v[1:-1]) < 0) + 1
            for jj in j:
                gap = np.hypot(*(on - P[jj]).T)
                i = int(np.argmin(gap))
                assert gap[i] <= 2 * np.hypot(*(P[jj + 1] - P[jj]))
                if 0 < i < len(segs):
                    h1, h2 = segs[i - 1, 3] - segs[i - 1, 2], segs[i, 1] - segs[i, 0]
                    assert abs(h1[axis]) <= 1e-7 * np.hypot(*h1) and abs(h2[axis]) <= 1e-7 * np.hypot(*h2)
    assert dense_distance(curve, segs, u=out.u) <= 0.01


def test_masters_with_common_counts_are_interpolatable():
    pts = np.array([[0.0, 0.0], [100.0, 40.0], [200.0, 20.0], [300.0, 90.0]])
    light = ss.interpolate(pts)
    bold = ss.interpolate(pts * [1.0, 2.5] + [[0, 0], [10, 0], [0, 30], [0, 0]])
    own = [cubic_outline(m, 1e-3).counts for m in (light, bold)]
    common = piece_counts([light, bold], 1e-3)
    assert common == tuple(max(a, b) for a, b in zip(*own))
    structures = []
    for m in (light, bold):
        pen = Recorder()
        out = m.draw(pen, tol=1e-3, pieces=common)
        structures.append([(op, len(p)) for op, p in pen.ops])
        assert dense_distance(m, segments(pen.ops), u=out.u) <= 1e-3
    assert structures[0] == structures[1]
    with pytest.raises(InputError, match="pieces=1 on span"):
        light.draw(Recorder(), tol=1e-9, pieces=1)
    with pytest.raises(InputError, match="3 positive integers"):
        light.draw(Recorder(), tol=1e-3, pieces=[1, 2])


def test_a_pen_that_raises_passes_its_exception_through_unchanged():
    class Refused(Exception):
        pass

    err = Refused("the pen says no")

    class Bad(Recorder):
        def curveTo(self, *pts):
            raise err

    with pytest.raises(Refused) as info:
        CURVES["spline"].draw(Bad(), tol=0.1)
    assert info.value is err


def test_a_curve_that_cannot_be_drawn_draws_nothing():
    pen = Recorder()
    cusped = CURVES["closed"].offset(250.0)  # inwards past the centres of curvature (radii from 133): cusps
    with pytest.raises(InputError, match="cusp"):
        cusped.draw(pen, tol=0.1)
    assert pen.ops == []
    with pytest.raises(InputError, match="tol"):
        CURVES["spline"].draw(pen, tol=0.0)
    with pytest.raises(InputError, match="curve"):
        ss.export.draw("not a curve", pen, 0.1)


# ------------------------------------------------------------------------------------ fontTools
def test_fonttools_recording_pen_and_truetype_through_cu2qu():
    pytest.importorskip("fontTools")
    from fontTools.pens.cu2quPen import Cu2QuPen
    from fontTools.pens.recordingPen import RecordingPen
    from fontTools.pens.ttGlyphPen import TTGlyphPen

    ring = CURVES["closed"]
    rec = RecordingPen()
    ring.draw(rec, tol=0.1)
    assert rec.value[0][0] == "moveTo" and rec.value[-1][0] == "closePath"
    tt = TTGlyphPen(None)
    ring.draw(Cu2QuPen(tt, 0.1), tol=0.1)
    assert tt.glyph().numberOfContours == 1  # (a TrueType glyph rounds its coordinates to integers)
    # the quadratics, sampled densely, stay within tol (cubics) + max_err (cu2qu) of the ring
    back = RecordingPen()
    ring.draw(Cu2QuPen(back, 0.1), tol=0.1)
    assert {op for op, _ in back.value} == {"moveTo", "qCurveTo", "closePath"}
    quads = []
    cur = None
    for op, pts in back.value:
        if op == "moveTo":
            cur = np.array(pts[0])
        elif op == "qCurveTo":
            pts = [np.array(p) for p in pts]
            if pts[-1] is None:
                pts = pts[:-1]
            offs, end = pts[:-1], pts[-1]
            ons = [cur] + [(offs[i] + offs[i + 1]) / 2 for i in range(len(offs) - 1)] + [end]
            for i, off in enumerate(offs):
                quads.append((ons[i], off, ons[i + 1]))
            cur = end
        elif op == "lineTo":
            cur = np.array(pts[0])
    t = np.linspace(0, 1, 200)[:, None]
    Q = np.vstack([(1 - t) ** 2 * a + 2 * t * (1 - t) * b + t**2 * c for a, b, c in quads])
    _, d = ring.project(Q)
    assert d.max() <= 0.2 + 1e-9


def test_ufo_glyph_round_trip_and_glif():
    pytest.importorskip("ufoLib2")
    from fontTools.ufoLib.glifLib import readGlyphFromString
    from ufoLib2.objects import Glyph

    ring, wave = CURVES["closed"], CURVES["spline"]
    g = Glyph("o")
    outs = ss.export.to_glyph([ring, CURVES["offset"], wave], g, tol=0.5)
    assert len(g.contours) == 3 and len(outs) == 3
    back = ss.from_glyph(g)  # the splines among the curves, exactly
    assert [b.to_dict() for b in back] == [ring.to_dict(), wave.to_dict()]
    # the contour's on-curve points are the outline's (ufoLib2's point pen kept them)
    on = [(p.x, p.y) for p in g.contours[0].points if p.type is not None]
    assert len(on) == len(outs[0].span)
    text, _ = ss.export.to_glif(ring, 0.5, name="o")
    g2 = Glyph("o")
    readGlyphFromString(text, g2, g2.getPointPen())
    assert [b.to_dict() for b in ss.from_glyph(g2)] == [ring.to_dict()]


BAD_LIB = {
    "not a list": ("{}", r"must be a list of spline JSON texts"),
    "not text": ([3], r"\[0\] must be the JSON text of a spline"),
    "not json": (["__import__('os').system('echo hacked')"], r"\[0\]: not valid JSON"),
    "not a spline": (['{"format": "symspiral.spline/1", "points": [[0, 0]]}'], r"\[0\]: spline JSON: the field"),
    "other format": (['{"format": "other"}'], r"not a symspiral spline"),
}


@pytest.mark.parametrize("case", list(BAD_LIB))
def test_bad_glyph_lib_entries_are_refused_and_never_run(case, tmp_path, monkeypatch):
    pytest.importorskip("ufoLib2")
    from ufoLib2.objects import Glyph

    entry, pattern = BAD_LIB[case]
    g = Glyph("a")
    g.lib["org.symspiral.splines"] = json.loads(entry) if isinstance(entry, str) else entry
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=pattern):
        ss.from_glyph(g)
    assert list(tmp_path.iterdir()) == []  # nothing ran


def test_cli_glif(tmp_path, cli):
    pytest.importorskip("ufoLib2")
    from fontTools.ufoLib.glifLib import readGlyphFromString
    from ufoLib2.objects import Glyph

    ring = CURVES["closed"]
    src = tmp_path / "ring.json"
    ring.to_json(src)
    out = tmp_path / "o.glif"
    r = cli("export", str(src), "--format", "glif", "--name", "o", "--tol", "0.5", "-o", str(out), "--report")
    assert r.returncode == 0, r.stderr
    assert "glif:" in r.stderr and "max deviation" in r.stderr
    g = Glyph("o")
    readGlyphFromString(out.read_text(), g, g.getPointPen())
    assert ss.from_glyph(g)[0].to_dict() == ring.to_dict()
    r = cli("export", str(src), "--format", "glif", "--name", "<bad>")
    assert r.returncode == 2 and r.stderr.startswith("error: the glyph name")


# ------------------------------------------------------------------------------------ the curve protocol
@pytest.mark.parametrize("name", list(CURVES))
def test_every_curve_answers_the_one_protocol(name):
    from symspiral.curves.geometry import Curve, as_curve

    curve = CURVES[name]
    assert isinstance(curve, Curve)
    k = np.asarray(curve.knots, float)
    u = np.linspace(k[0], np.nextafter(k[-1], k[0]), 2001)
    P, th, kap, v = curve.curve_state(u)
    assert np.array_equal(P, curve.position(u)) and np.allclose(kap, curve.curvature(u), rtol=1e-12, atol=0)
    # tangent angle and speed against finite differences of the position
    h = 1e-6 * (k[-1] - k[0])
    inner = np.min(np.abs(u[:, None] - k[None, :]), axis=1) > 4 * h  # (no difference across a knot)
    um = u[inner]
    dP = (curve.position(um + h) - curve.position(um - h)) / (2 * h)
    assert np.allclose(np.hypot(*dP.T), v[inner], rtol=1e-6, atol=1e-9 * np.max(v))
    turn = np.angle(np.exp(1j * (np.arctan2(dP[:, 1], dP[:, 0]) - th[inner])))
    assert np.max(np.abs(turn)) <= 1e-6
    # the box of the geometry queries holds the dense samples and touches them
    box = curve.bounding_box()
    assert box[0] <= P[:, 0].min() + 1e-9 and box[2] >= P[:, 0].max() - 1e-9
    assert P[:, 0].min() - box[0] <= 1e-3 and box[2] - P[:, 0].max() <= 1e-3
    assert as_curve(curve).breaks.tolist() == k.tolist()


def test_ph_quintic_derivatives_are_the_bezier_ones():
    q = CURVES["ph-quintic"]
    t = np.linspace(0.05, 0.95, 7)
    assert np.allclose(q.derivative(t, 1), q.hodograph(t), rtol=1e-12, atol=1e-9)
    h = 1e-5
    fd2 = (q.hodograph(t + h) - q.hodograph(t - h)) / (2 * h)
    assert np.allclose(q.derivative(t, 2), fd2, rtol=1e-6, atol=1e-4)
