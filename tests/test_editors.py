"""Headless tests of the editors: synthetic mouse events on the Agg canvas, then the curve the editor holds."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.backend_bases import MouseEvent

from symspiral.editors import PHEditor, SplineEditor
from symspiral.errors import ConvergenceError, InputError
from symspiral.curves.ph import PHCubic


def send(fig, name: str, ax, xy, button=1):
    """Deliver a synthetic mouse event at data point ``xy`` of ``ax`` through the canvas callbacks.

    The editors redraw on every change (on Agg ``draw_idle`` draws at once), so ``transData`` is current.
    """
    x, y = ax.transData.transform(np.asarray(xy, float))
    ev = MouseEvent(name, fig.canvas, x, y, button=button)
    fig.canvas.callbacks.process(name, ev)
    return ev


def drag(fig, ax, start, path, button=1):
    send(fig, "button_press_event", ax, start, button)
    for p in path:
        send(fig, "motion_notify_event", ax, p, button)
    send(fig, "button_release_event", ax, path[-1] if path else start, button)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_ph_editor_drag_V_updates_the_curve():
    ed = PHEditor((0, 0), (0.4, -0.5), (1, 0))
    drag(ed.fig, ed.ax, (0.4, -0.5), [(0.45, -0.45), (0.5, -0.4)])
    assert np.allclose(ed.points[1], (0.5, -0.4), atol=1e-9)
    want = PHCubic.from_points((0, 0), (0.5, -0.4), (1, 0))
    assert np.allclose(ed.curve.control_points, want.control_points, atol=1e-9)
    # what is drawn is that curve, its polygon, its offset and its LCG
    x, y = ed._line.get_data()
    assert np.allclose(np.c_[x, y], want.sample(ed.samples), atol=1e-9)
    assert np.allclose(np.c_[ed._poly.get_data()], want.control_points, atol=1e-9)
    ox, oy = ed._off.get_data()
    assert np.allclose(np.c_[ox, oy], want.offset(ed.offset_distance).sample(ed.samples), atol=1e-9)
    assert f"{ed.lcg.fitted_slope:.3f}" in ed.ax_lcg.get_title()
    assert ed.error is None and ed._drag is None


def test_ph_editor_drag_end_points_both_sides():
    ed = PHEditor((0, 0), (0.4, -0.5), (1, 0))
    drag(ed.fig, ed.ax, (1, 0), [(1.1, 0.1)])
    drag(ed.fig, ed.ax, (0.4, -0.5), [(0.4, 0.3)])     # V to the other side: the curve turns the other way
    assert np.allclose(ed.points, [(0, 0), (0.4, 0.3), (1.1, 0.1)], atol=1e-9)
    assert np.all(ed.curve.curvature(np.linspace(0, 1, 5)) < 0)
    assert np.allclose(ed.curve.tangent_intersection, (0.4, 0.3), atol=1e-9)


def test_ph_editor_invalid_position_keeps_last_good_curve():
    ed = PHEditor((0, 0), (0.4, -0.5), (1, 0))
    drag(ed.fig, ed.ax, (0.4, -0.5), [(0.5, -0.3)])
    good = ed.curve
    send(ed.fig, "button_press_event", ed.ax, (0.5, -0.3))
    send(ed.fig, "motion_notify_event", ed.ax, (0.5, 0.0))    # collinear with P0, P3
    assert ed.error is not None and "collinear" in ed.error
    assert ed.curve is good
    assert "last good" in ed._status.get_text()
    send(ed.fig, "motion_notify_event", ed.ax, (0.5, -0.2))
    send(ed.fig, "button_release_event", ed.ax, (0.5, -0.2))
    assert ed.error is None
    assert np.allclose(ed.curve.tangent_intersection, (0.5, -0.2), atol=1e-9)


def test_ph_editor_press_away_from_handles_does_nothing():
    ed = PHEditor((0, 0), (0.4, -0.5), (1, 0))
    before = ed.points.copy()
    drag(ed.fig, ed.ax, (0.7, 0.2), [(0.8, 0.3)])
    assert np.array_equal(ed.points, before)


# ----------------------------------------------------------------------------- spline editor

class FakeSpline:
    """A stand-in with the Spline interface: the polygon through the points, arclength-parametrized."""

    def __init__(self, points):
        P = np.asarray(points, float)
        self.points = P
        self.s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
        self.length = float(self.s[-1])
        self.converged = True
        self.residual = 1e-14

    def position(self, s):
        s = np.asarray(s, float)
        return np.stack([np.interp(s, self.s, self.points[:, 0]), np.interp(s, self.s, self.points[:, 1])], -1)

    def radius(self, s):
        return 1.0 + np.asarray(s, float)


def fake_interpolate(points):
    P = np.asarray(points, float)
    if len(P) < 3:
        raise InputError("need at least 3 points")
    if np.any(np.hypot(*np.diff(P, axis=0).T) == 0):
        raise InputError("two points coincide")
    if P[:, 1].max() > 10:
        raise ConvergenceError("Newton did not converge")
    return FakeSpline(P)


def test_spline_editor_drag_add_delete_with_stand_in_solver():
    pts = [[0, 0], [1, 0.6], [2, 0.8], [3, 0.5]]
    ed = SplineEditor(pts, interpolate=fake_interpolate)
    assert "converged" in ed.status and ed.spline is not None
    drag(ed.fig, ed.ax, (1, 0.6), [(1.1, 0.7), (1.2, 0.9)])
    assert np.allclose(ed.points[1], (1.2, 0.9), atol=1e-9)
    assert np.allclose(ed.spline.points, ed.points)
    # add a point near the leg between points 2 and 3
    send(ed.fig, "button_press_event", ed.ax, (2.5, 0.75))
    send(ed.fig, "button_release_event", ed.ax, (2.5, 0.75))
    assert len(ed.points) == 5 and np.allclose(ed.points[3], (2.5, 0.75), atol=1e-9)
    assert np.allclose(ed.spline.points, ed.points)
    # delete it again with a right click
    send(ed.fig, "button_press_event", ed.ax, (2.5, 0.75), button=3)
    assert len(ed.points) == 4 and np.allclose(ed.spline.points, ed.points)
    # the drawing is the spline, its radius graph and its evolute
    x, y = ed._line.get_data()
    s = np.linspace(0, ed.spline.length, ed.samples)
    assert np.allclose(np.c_[x, y], ed.spline.position(s))
    assert np.allclose(ed._rho.get_data()[1], ed.spline.radius(s))
    assert np.all(np.isfinite(np.c_[ed._evolute.get_data()]))


def test_spline_editor_failure_keeps_last_good_curve():
    ed = SplineEditor([[0, 0], [1, 0.6], [2, 0.8]], interpolate=fake_interpolate)
    good = ed.spline
    send(ed.fig, "button_press_event", ed.ax, (1, 0.6), button=3)   # 2 points left: solver refuses
    assert ed.spline is good and "need at least 3 points" in ed.status and "last good" in ed.status
    send(ed.fig, "button_press_event", ed.ax, (1.0, 0.5))           # add one back
    assert ed.error is None and len(ed.points) == 3 and ed.spline is not good
    ed.move_point(1, (1.0, 20.0))
    assert "did not converge" in ed.status


def _core_interpolate():
    try:
        from symspiral import interpolate
    except Exception:  # pragma: no cover - depends on the core solver being present
        return None
    return interpolate


@pytest.mark.skipif(_core_interpolate() is None, reason="needs the core solver")
def test_spline_editor_with_the_core_solver():
    pts = [[0, 0], [1, 0.5], [2, 0.6], [3, 0.3]]
    ed = SplineEditor(pts)
    assert ed.error is None and ed.spline.converged, ed.status
    assert "converged" in ed.status
    drag(ed.fig, ed.ax, (2, 0.6), [(2.0, 0.65), (2.05, 0.7)])
    assert np.allclose(ed.points[2], (2.05, 0.7), atol=1e-9)
    assert np.allclose(ed.spline.position(ed.spline.s), ed.points, atol=1e-8)
    # an inflection in the data: the log spiral spline refuses, the last good curve stays
    good = ed.spline
    ed.move_point(2, (2.0, 0.0))
    if ed.error is not None:
        assert ed.spline is good and "last good" in ed.status


# ----------------------------------------------------------------------------- PH quintic Hermite editor

def test_ph_quintic_editor_drag_a_tangent_handle():
    from symspiral.editors import PHQuinticEditor
    from symspiral.curves.ph import PHQuintic

    ed = PHQuinticEditor((0, 0), (1, 0), (1, 1), (1, -1))
    assert np.allclose(ed.handles, [(0, 0), (0.2, 0.2), (0.8, 0.2), (1, 0)])
    drag(ed.fig, ed.ax, (0.2, 0.2), [(0.25, 0.3), (0.3, 0.35)])
    p0, p1, d0, d1 = (0, 0), (1, 0), (1.5, 1.75), (1, -1)
    assert np.allclose(ed.data[2], d0, atol=1e-12)
    want = PHQuintic.hermite(p0, p1, d0, d1)
    assert np.allclose(ed.curve.control_points, want.control_points, atol=1e-12)
    # drawn: the chosen curve bold, the four Hermite solutions faint
    x, y = ed._line.get_data()
    assert np.allclose(np.c_[x, y], want.sample(ed.samples), atol=1e-12)
    assert ed._line.get_linewidth() > ed._faint[0].get_linewidth()
    faint = {tuple(np.round(np.c_[ln.get_data()][ed.samples // 2], 9)) for ln in ed._faint}
    tm = np.linspace(0, 1, ed.samples)[ed.samples // 2]
    sols = {tuple(np.round(s.curve.position(tm), 9)) for s in PHQuintic.hermite_all(p0, p1, d0, d1)}
    assert faint == sols
    assert f"{ed.lcg.fitted_slope:.3f}" in ed.ax_lcg.get_title()
    assert "rotation index" in ed._status.get_text() and ed.error is None


def test_ph_quintic_editor_end_point_carries_its_handle_and_bad_data_keeps_the_curve():
    from symspiral.editors import PHQuinticEditor

    ed = PHQuinticEditor((0, 0), (1, 0), (1, 1), (1, -1))
    drag(ed.fig, ed.ax, (1, 0), [(1.1, 0.1)])                   # inside the axes (x up to 1.15)
    assert np.allclose(ed.handles[3], (1.1, 0.1)) and np.allclose(ed.handles[2], (0.9, 0.3))
    assert np.allclose(ed.data[3], (1, -1))                     # the end derivative is kept
    assert np.allclose(ed.curve.position(1.0), (1.1, 0.1), atol=1e-13)
    good = ed.curve
    ed.set_handles(H0=ed.handles[0])                              # handle onto P0: zero end derivative
    assert ed.error is not None and "non-zero" in ed.error
    assert ed.curve is good and "last good" in ed._status.get_text()
    drag(ed.fig, ed.ax, (0.0, 0.0), [(0.2, 0.1)])                  # P0 and H0 coincide: the nearest is P0 (first)
    assert ed.error is not None                                    # P0 carried H0 along: still zero derivative
    ed.set_handles(H0=(0.4, 0.2))
    assert ed.error is None and np.allclose(ed.data[2], 5 * (np.array([0.4, 0.2]) - ed.handles[0]))


def test_editors_warn_once_on_a_static_back_end(monkeypatch):
    import symspiral.editors.mpl as editors

    monkeypatch.setattr(editors, "_warned_static", False)
    with pytest.warns(UserWarning, match=r"not interactive.*%matplotlib widget.*MPLBACKEND"):
        PHEditor()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the second editor stays quiet
        SplineEditor([[0, 0], [1, 0.5], [2, 0.6]], interpolate=_Line)


class _Line:
    """A stand-in spline: the data polygon's first leg as a straight line (radius infinite)."""

    def __init__(self, p):
        self.p = np.asarray(p, float)
        self.length = float(np.hypot(*(self.p[1] - self.p[0])))
        self.s = np.array([0.0, self.length])
        self.converged, self.residual = True, 0.0

    def position(self, s):
        u = np.asarray(s, float)[:, None] / self.length
        return self.p[0] + u * (self.p[1] - self.p[0])

    def radius(self, s):
        return np.full(np.shape(s), np.inf)


def test_static_back_end_detection(monkeypatch):
    import matplotlib as mpl

    import symspiral.editors.mpl as editors

    for name, static in (("agg", True), ("module://matplotlib_inline.backend_inline", True),
                         ("QtAgg", False), ("module://ipympl.backend_nbagg", False)):
        monkeypatch.setattr(mpl, "get_backend", lambda n=name: n)
        assert (editors._static_backend() is not None) == static, name


@pytest.mark.skipif(_core_interpolate() is None, reason="needs the core solver")
def test_spline_editor_takes_inflections_and_keeps_the_evolute_in_view():
    pts = [[0, 0], [1, 0.6], [2, 0.8], [3, 0.5], [4, -0.2], [5, -0.5], [6, -0.4]]  # an S-bend
    ed = SplineEditor(pts)
    assert ed.error is None, ed.status
    assert "clothoid" in ed.spline.families  # kind="auto": the inflection is a clothoid span
    ev = ed._evolute.get_xydata()
    ev = ev[np.all(np.isfinite(ev), axis=1)]
    (x0, x1), (y0, y1) = ed.ax.get_xlim(), ed.ax.get_ylim()
    P = np.asarray(pts, float)
    near = ev[np.all(np.abs(ev - P.mean(axis=0)) <= 3 * np.ptp(P, axis=0).max(), axis=1)]
    assert len(near) and np.all((near[:, 0] >= x0) & (near[:, 0] <= x1) & (near[:, 1] >= y0) & (near[:, 1] <= y1))
    drag(ed.fig, ed.ax, (3, 0.5), [(3.0, 1.5), (3.0, 2.5)])  # after a drag the limits follow
    assert ed.ax.get_ylim()[1] >= 2.5


# ---------------------------------------------------------------------------------- browser widgets: the models
# The widgets' Python side, driven through its traitlets exactly as the view's messages do.
FIG3 = [[7.52, 1.37], [5.66, 2.83], [2.74, 3.76], [-0.7, 3.98], [-4.0, 3.46], [-6.55, 2.29], [-7.88, 0.69],
        [-7.73, -1.04]]


def _widgets():
    pytest.importorskip("anywidget")
    from symspiral.editors import widgets

    return widgets


def test_ph_cubic_widget_follows_its_points():
    from symspiral.curves import lcg

    w = _widgets().PHCubicWidget()
    rev = w.revision
    w.points = [[0, 0], [0.4, -0.8], [1, 0]]
    assert w.revision == rev + 1 and not w.error
    truth = PHCubic.from_points((0, 0), (0.4, -0.8), (1, 0))
    assert np.allclose(_widgets().points_of(w.scene["control"]), truth.control_points, rtol=0, atol=1e-15)
    assert w.scene["slope"] == pytest.approx(lcg.analyze(truth, samples=128).fitted_slope, rel=1e-12)
    # a configuration without a curve: the message, the inputs back, the curve and scene as they were
    scene = dict(w.scene)
    w.points = [[0, 0], [2, 0], [1, 0]]
    assert w.revision == rev + 2 and "no PH cubic" in w.error and "last good" in w.error
    assert w.points == [[0, 0], [0.4, -0.8], [1, 0]] and w.scene == scene
    assert np.allclose(w.curve.control_points, truth.control_points)
    w.set_points(V=(0.5, -0.3))
    assert not w.error and np.allclose(w.points[1], [0.5, -0.3])


def test_spline_widget_edits():
    import symspiral as ss

    w = _widgets().SplineWidget(FIG3)
    sp0 = w.spline
    assert set(w.scene) >= {"curve", "evolute", "radius", "knots", "evolute_knots", "span_slopes"}
    assert w.scene["span_slopes"] == ["α=1"] * 7
    # a data point dragged: the spline through the new points
    w.move_point(3, [-0.6, 4.1])
    truth = ss.interpolate(np.array(w.points), kind="auto")
    assert np.allclose(w.spline.points[3], [-0.6, 4.1]) and np.allclose(w.spline.rho, truth.rho, rtol=1e-12)
    # a knot of the radius graph dragged: what with_radius gives, the ends held
    sp1 = w.spline
    w.drag_radius(3, 1.1 * sp1.rho[3])
    want = sp1.with_radius(3, 1.1 * sp1.rho[3])
    assert np.allclose(w.spline.points, want.points, rtol=0, atol=1e-12) and np.allclose(w.points, want.points)
    assert np.array_equal(w.spline.points[[0, -1]], sp1.points[[0, -1]])
    # a span boundary dragged: with_length of the span before it
    sp2 = w.spline
    w.drag_boundary(2, sp2.s[2] + 0.2)
    assert w.spline.ds[1] == pytest.approx(sp2.s[2] + 0.2 - sp2.s[1], rel=1e-14)
    assert np.allclose(w.spline.points, sp2.with_length(1, sp2.s[2] + 0.2 - sp2.s[1]).points, atol=1e-12)
    # an evolute knot dragged: a new fair curve, the start kept, the end where the involute of the edited
    # evolute ends (from_evolute's curve, through its points at the knots)
    sp3 = w.spline
    E = sp3.evolute()
    held = {x.knot for x in E.singularities}
    j = next(k for k in (4, 5, 2, 1) if k not in held)
    w.drag_evolute(j, E.points[j] + [0.05, 0.05])
    assert not w.error, w.error
    from symspiral.curves.design import edit_evolute, from_evolute
    C = from_evolute(edit_evolute(E, j, E.points[j] + [0.05, 0.05]), float(sp3.rho[0]), start=sp3.points[0])
    assert np.allclose(w.spline.points[0], sp3.points[0], atol=1e-12)
    assert np.allclose(w.spline.points[-1], C.position(np.array([C.domain[1]], float))[0], atol=1e-12)
    assert not np.allclose(w.spline.points, sp3.points) and ss.verify(w.spline).verified
    del sp0


def test_spline_widget_bad_input_changes_nothing():
    w = _widgets().SplineWidget(FIG3)
    sp, pts, scene, rev = w.spline, list(w.points), dict(w.scene), w.revision
    w.drag_radius(3, -2.0)  # a log spiral cannot pass through zero curvature
    assert "wrong sign" in w.error and "last good" in w.error
    assert w.spline is sp and w.points == pts and w.scene == scene and w.revision == rev + 1
    w.drag_boundary(0, 1.0)  # the first point's arclength is 0 for ever
    assert "does not exist" in w.error and w.spline is sp
    w.action = {"op": "bend", "index": 1, "value": 0.0, "seq": 99}
    assert "unknown edit" in w.error
    w.points = [[0, 0], [0, 0], [1, 1]]  # two equal points: no spline
    assert w.error.startswith("no spline") and w.points == pts and w.spline is sp
    w.move_point(2, [2.7, 3.8])
    assert not w.error  # the next good edit clears the message


def test_ph_quintic_widget():
    from symspiral.curves.ph_quintic import PHQuintic

    w = _widgets().PHQuinticWidget()
    assert len(w.scene["curves"]) == 4 and w.monotone is None
    w.set_handles(H0=(0.3, 0.25))
    P0, H0, H1, P1 = np.array(w.handles)
    best = PHQuintic.hermite(P0, P1, 5 * (H0 - P0), 5 * (P1 - H1))
    assert np.allclose(w.solutions[w.scene["best"]].curve.control_points, best.control_points)
    assert w.monotone is None  # no certificate while dragging
    w.released += 1
    assert w.monotone is not None and "curvature" in w.status
    good = list(w.handles)
    w.set_handles(H0=tuple(P0))  # zero end derivative: no interpolant
    assert "no PH quintic" in w.error and w.handles == good


def test_widget_edits_by_message_and_drags_from_their_start():
    """The view's edits come as custom messages numbered by ``seq``: each is answered (``answered``),
    also one that changes nothing; the moves of one drag all edit the spline the drag started from."""
    W = _widgets()
    w = W.SplineWidget(FIG3)
    P = np.array(FIG3, float)

    def msg(seq, action):
        w._on_message(w, {"type": "edit", "seq": seq, "values": {"action": action}}, [])

    msg(5, {"op": "move", "index": 3, "value": [-0.6, 4.1], "phase": "move", "drag": 1, "seq": 1})
    assert w.answered == 5 and not w.error and np.array_equal(w.spline.points[3], [-0.6, 4.1])
    lighter = len(W.points_of(w.scene["curve"]))
    msg(6, {"op": "move", "index": 3, "value": [-0.6, 4.1], "phase": "end", "drag": 1, "seq": 2})
    assert w.answered == 6 and len(W.points_of(w.scene["curve"])) >= lighter
    P[3] = [-0.6, 4.1]
    assert np.abs(w.spline.points - ss_interpolate(P).points).max() <= 1e-12
    rev = w.revision
    msg(7, dict(w.action))  # the same edit again: no change, still answered
    assert w.answered == 7 and w.revision == rev + 1
    # a radius drag in three moves gives what one with_radius from the drag's start gives
    sp0 = w.spline
    for k, f in enumerate((1.05, 1.1, 1.08)):
        msg(8 + k, {"op": "radius", "index": 3, "value": f * sp0.rho[3], "phase": "move" if k < 2 else "end",
                    "drag": 2, "seq": 3 + k})
    assert not w.error and np.abs(w.spline.points - sp0.with_radius(3, 1.08 * sp0.rho[3]).points).max() <= 1e-12
    w._on_message(w, {"type": "other"}, [])  # not an edit: ignored
    assert w.answered == 10
    good = w.spline
    w._on_message(w, {"type": "edit", "seq": 11, "values": {"points": 5}}, [])  # not a list: refused, answered
    assert w.answered == 11 and "refused" in w.error and w.spline is good
    w._on_message(w, {"type": "edit", "seq": 12, "values": {"points": "xy"}}, [])  # a list of no points
    assert w.answered == 12 and "last good" in w.error and w.spline is good


def ss_interpolate(P):
    import symspiral as ss

    return ss.interpolate(P, kind="auto")


def _five_span_spline(radii):
    """Five log-spiral spans of lengths 1, 1, 1.2, 0.9, 0.8 from the origin at heading 0.1, knot radii ``radii``
    (the radius graph the evolute-drag tests edit)."""
    from symspiral.curves.design import RadiusGraph, from_radius_graph

    g = RadiusGraph(start=np.zeros(2), theta0=0.1, ds=np.array([1.0, 1.0, 1.2, 0.9, 0.8]), values=np.array(radii),
                    kinds=("rho",) * 6, multiplicity=(1,) * 6, families=("logspiral",) * 5)
    return from_radius_graph(g)


def test_spline_widget_evolute_drag_through_a_corner():
    """A spline with a circular arc between spirals: its evolute has a corner (held); dragging a knot
    of a branch gives a new curve through the exact involute with an arc about the corner."""
    W = _widgets()
    sp = _five_span_spline([2.0, 2.5, 3.0, 3.0, 2.7, 2.5])
    E = sp.evolute()
    w = W.SplineWidget.from_spline(sp)
    assert w.scene["evolute_editable"]
    assert np.allclose(W.points_of(w.scene["evolute_knots"]), E.points, rtol=0, atol=1e-15)  # E's knots, not 6
    w.drag_evolute(2, E.points[2] + [0.1, 0.0])  # the corner: held
    assert "corner" in w.error and "last good" in w.error and w.spline is sp
    w.drag_evolute(1, E.points[1] + [0.03, -0.02])
    assert not w.error, w.error
    assert np.abs(w.spline.points[0] - sp.points[0]).max() <= 1e-12 and w.spline.theta[0] == pytest.approx(sp.theta[0])
    assert not np.allclose(w.spline.points[1], sp.points[1])
    good, scene = w.spline, dict(w.scene)
    w.drag_evolute(1, np.asarray(E.points[1]) + [50.0, 50.0])  # far off: no curve holds both ends
    assert "last good" in w.error and w.spline is good and w.scene == scene
    with pytest.raises(InputError, match="needs a Spline"):
        W.SplineWidget.from_spline(FIG3)


def test_dragged_corner_evolute_verifies():
    """Drags of an evolute with a corner (the CorneredInvolute path): every spline the editor keeps
    satisfies ss.verify (6 of these 10 once failed it: the solve with end tangents left a tangent row
    at 30 times its rounding level); its ends are the exact involute's."""
    import symspiral as ss
    from symspiral.curves.design import edit_evolute, from_evolute

    W = _widgets()
    sp = _five_span_spline([2.0, 2.5, 3.0, 3.0, 2.7, 2.5])
    E = sp.evolute()
    kept = 0
    for j in (1, 3):
        for d in ([0.03, -0.02], [-0.02, 0.03], [0.02, 0.02], [-0.03, -0.01], [0.01, -0.03], [0.04, 0.0]):
            w = W.SplineWidget.from_spline(sp)
            w.drag_evolute(j, E.points[j] + d)
            if w.error:  # no curve keeps both ends: refused, the curve as it was
                assert "last good" in w.error and w.spline is sp
                continue
            kept += 1
            rep = ss.verify(w.spline)
            assert rep.verified, (j, d, rep.message)
            C = from_evolute(edit_evolute(E, j, E.points[j] + d), float(sp.rho[0]), start=sp.points[0])
            head = C.tangent_angle(np.array(C.domain, float))
            assert np.allclose(w.spline.theta[[0, -1]], head, rtol=0, atol=1e-12)
    assert kept >= 8


def test_evolute_drag_that_makes_it_cross_itself_is_refused():
    """An evolute knot dragged across the next turn of a spiral evolute: the message, and the curve, the
    points and the scene as they were; a smaller move is taken."""
    from symspiral.curves.design import RadiusGraph, edit_evolute, from_radius_graph
    from symspiral.curves.evolute import self_crossings

    W = _widgets()
    n = 12
    g = RadiusGraph(start=np.zeros(2), theta0=0.0, ds=np.full(n, 1.2), values=np.geomspace(3.0, 0.8, n + 1),
                    kinds=("rho",) * (n + 1), multiplicity=(1,) * (n + 1), families=("logspiral",) * n)
    sp = from_radius_graph(g)
    E = sp.evolute()
    w = W.SplineWidget.from_spline(sp)
    pts, scene, rev = list(w.points), dict(w.scene), w.revision
    w.drag_evolute(1, E.points[1] + [0.3, 0.0])  # the edited evolute itself crosses (edit_evolute refuses)
    assert "crosses itself" in w.error and "last good" in w.error, w.error
    assert w.spline is sp and w.points == pts and w.scene == scene and w.revision == rev + 1
    # mouse moves of one drag: a good move is kept, the folding one refused, the good curve stays
    for k, dx in enumerate((0.01, 0.3)):
        w.action = {"op": "evolute", "index": 1, "value": list(E.points[1] + [dx, 0.0]), "phase": "move",
                    "drag": 7, "seq": 50 + k}
    assert "crosses itself" in w.error
    kept = w.spline
    assert kept is not sp and self_crossings(edit_evolute(E, 1, E.points[1] + [0.01, 0.0])) == ()
    assert np.abs(kept.points[0] - sp.points[0]).max() <= 1e-12  # the start kept (the end is the involute's)
    assert np.allclose(w.points, kept.points, rtol=0, atol=0)
    w.drag_evolute(1, E.points[1] + [0.01, 0.0])
    assert not w.error


def test_evolute_drag_keeps_the_curve_of_the_edited_evolute():
    """The spline an evolute drag keeps follows the exact involute of the edited evolute (from_evolute)
    closely, and its own evolute does not cross itself where the edited one does not.  With the old end
    held instead, the kept curve was 1e-2 .. 1e-1 off for drags of 0.01 .. 0.1, and its evolute folded."""
    W = _widgets()
    from symspiral.curves.design import edit_evolute, from_evolute
    from symspiral.curves.evolute import self_crossings
    from symspiral import verify

    sp = _five_span_spline([2.0, 2.5, 3.0, 3.4, 3.9, 4.5])
    E = sp.evolute()
    for d in (0.01, 0.05, 0.1):
        w = W.SplineWidget.from_spline(sp)
        w.drag_evolute(2, E.points[2] + [d, d])
        assert not w.error, w.error
        E2 = edit_evolute(E, 2, E.points[2] + [d, d])
        assert self_crossings(E2) == ()
        C = from_evolute(E2, float(sp.rho[0]), start=sp.points[0])
        P = C.position(np.linspace(*C.domain, 400))
        Q = w.spline.position(np.linspace(0.0, w.spline.length, 3000))
        gap = np.min(np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2), axis=1).max()
        # the log-spiral spline through the involute's knot points is not the involute (whose radius is
        # linear in E's arclength, not its own): 8e-4 .. 1e-3 here; the bound is a third of the smallest
        # drag's displacement of the curve, which the held end exceeded tenfold
        assert gap < 3e-3, (d, gap)
        assert self_crossings(w.spline.evolute()) == ()
        assert verify(w.spline).verified
