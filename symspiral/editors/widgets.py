"""Editors as browser widgets (anywidget): the Python model holds the curve and solves; a small
JavaScript view (``static/editor.js``) draws the model's ``scene`` in SVG and turns drags into edits.

Each editor's state is in traitlets, so a script or a test drives it as a mouse does:

* inputs: ``points`` / ``handles`` (what the mouse drags), ``action`` (a radius-graph or evolute
  drag of :class:`SplineWidget`), ``released`` (mouse-up, :class:`PHQuinticWidget`);
* outputs: ``scene`` (plain data the view draws: sampled curves, control polygons, LCG points),
  ``status``, ``error`` and ``revision`` (incremented once per edit handled, answered or refused).

An edit is applied whole or not at all: when it has no curve (``InputError``, ``ConvergenceError``)
the input traits go back to the last good configuration, ``error`` says why, and the curve and scene
stay as they were.  Drawing is the browser's; per edit the kernel only solves and samples.  The PH
quintic's sympy certificate of monotone curvature runs on mouse-up only (``released``).
"""

from __future__ import annotations

import math
import pathlib
import time
from typing import Optional, Sequence

import numpy as np

try:
    import anywidget
    import traitlets as t
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError("the browser editors need anywidget: pip install \"symspiral[notebooks]\" "
                      "(or pip install anywidget)") from exc

from symspiral.core.spline import Spline
from symspiral.errors import ConvergenceError, InputError

__all__ = ["PHCubicWidget", "SplineWidget", "PHQuinticWidget"]

_STATIC = pathlib.Path(__file__).resolve().parent / "static"
_FAILURES = (InputError, ConvergenceError)


def _pts(a) -> bytes:
    """An (m, 2) array of points as little-endian float64 bytes, x0 y0 x1 y1 …; NaN (any non-finite
    value) breaks a polyline.  Sent as a binary buffer: ipywidgets scans nested lists element by
    element, which for a thousand points costs more than the solve."""
    a = np.array(np.asarray(a, float).reshape(-1, 2), dtype="<f8")
    a[~np.all(np.isfinite(a), axis=1)] = np.nan
    return a.tobytes()


def points_of(buf) -> np.ndarray:
    """The (m, 2) array of a scene entry made by :func:`_pts` (NaN rows are breaks)."""
    return np.frombuffer(bytes(buf), dtype="<f8").reshape(-1, 2)


def _xy(x, y) -> bytes:
    return _pts(np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1))


def _points_arg(value, m: Optional[int], what: str) -> np.ndarray:
    try:
        a = np.asarray(value, float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be numbers, not {value!r}") from None
    if a.ndim != 2 or a.shape[1] != 2 or (m is not None and a.shape[0] != m):
        raise InputError(f"{what}: expected {m if m else 'an (n, 2) list of'} points (x, y), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be finite")
    return a


def _lcg_scene(r) -> dict:
    """The LCG's branches as one polyline (None between branches) and the fitted line on the longest."""
    pts = []
    for idx in r.branches:
        pts.append(np.c_[r.x[idx], r.y[idx]])
        pts.append(np.full((1, 2), np.nan))
    fit = None
    if r.branches and math.isfinite(r.fitted_slope):
        j = int(np.argmax([len(idx) for idx in r.branches]))
        b = r.branches[j]
        x2 = np.array([np.min(r.x[b]), np.max(r.x[b])])
        fit = _xy(x2, r.fitted_slope * x2 + r.branch_intercepts[j])
    slope = float(r.fitted_slope) if math.isfinite(r.fitted_slope) else None
    return {"lcg": _pts(np.vstack(pts) if pts else np.zeros((0, 2))), "lcg_fit": fit or _pts(np.zeros((0, 2))),
            "slope": slope}


def _comb(base, normal, kappa, length) -> tuple:
    scale = 0.25 * max(length, 1e-12) / max(float(np.max(np.abs(kappa))), 1e-12)
    tips = base - scale * kappa[:, None] * normal
    teeth = np.full((3 * len(base), 2), np.nan)
    teeth[0::3], teeth[1::3] = base, tips
    return _pts(teeth), _pts(tips)


class _Editor(anywidget.AnyWidget):
    _esm = _STATIC / "editor.js"
    _css = _STATIC / "editor.css"
    _editor = t.Unicode("").tag(sync=True)
    scene = t.Dict().tag(sync=True)
    status = t.Unicode("").tag(sync=True)
    error = t.Unicode("").tag(sync=True)
    revision = t.Int(0).tag(sync=True)
    answered = t.Int(0).tag(sync=True)

    _quiet = False  # set while the model itself writes an input trait (no edit)
    _inputs = ()  # the input traits a view may edit

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self.on_msg(self._on_message)

    def _on_message(self, _widget, content, _buffers) -> None:
        """An edit from the view: ``{"type": "edit", "seq": n, "values": {trait: value}}``.  The traits
        are set as a script would set them (their observers solve) and the answer, with ``answered = n``,
        goes in one message; an edit that changes nothing is answered too."""
        if not isinstance(content, dict) or content.get("type") != "edit":
            return
        seq, values = content.get("seq"), content.get("values")
        if not isinstance(seq, int) or isinstance(seq, bool) or not isinstance(values, dict):
            return
        rev = self.revision
        with self.hold_sync():
            try:
                for k, v in values.items():
                    if k in self._inputs:
                        setattr(self, k, v)
            except t.TraitError as exc:  # a value of the wrong type: refused, the view still answered
                self._answer(error=f"edit refused: {exc} (the last good curve stays)")
            self.answered = seq
            if self.revision == rev:
                self._answer()

    def _set_inputs(self, **values) -> None:
        self._quiet = True
        try:
            with self.hold_trait_notifications():
                for k, v in values.items():
                    setattr(self, k, v)
        finally:
            self._quiet = False

    def _answer(self, scene: Optional[dict] = None, status: str = "", error: str = "",
                inputs: Optional[dict] = None) -> None:
        """Publish one edit's outcome in one message: the inputs the model set itself (``inputs``), the
        scene (when it changed), status, error, revision."""
        with self.hold_sync():
            if inputs:
                self._set_inputs(**inputs)
            if scene is not None:
                self.scene = scene
            if status:
                self.status = status
            self.error = error
            self.revision = self.revision + 1

    def _timed(self, t0: float, c0: float, scene: Optional[dict]) -> None:
        """Record one edit's kernel wall and CPU time (ms) and its scene's binary size (bytes)."""
        wall, cpu = 1e3 * (time.perf_counter() - t0), 1e3 * (time.process_time() - c0)
        size = sum(len(v) for v in (scene or {}).values() if isinstance(v, (bytes, bytearray)))
        self.last_edit_ms = wall
        log = self.__dict__.setdefault("edit_log", [])
        if len(log) >= 2000:
            del log[:1000]
        log.append({"wall_ms": wall, "cpu_ms": cpu, "scene_bytes": size})


# ---------------------------------------------------------------------------------- PH cubic
class PHCubicWidget(_Editor):
    """The PH cubic editor of Katayama, Yoshida and Saito: drag ``P0``, ``V``, ``P3``.

    The view draws the cubic from its Bézier control points (SVG's own cubic), the control polygon,
    the tangent triangle, an offset, the curvature comb and the logarithmic curvature graph with its
    fitted slope (:func:`symspiral.curves.lcg.analyze`).

    Attributes
    ----------
    points : list
        ``[P0, V, P3]`` (trait).
    curve : PHCubic
        The last good curve.
    lcg : LCGResult
        Its logarithmic curvature graph.
    """

    _editor = t.Unicode("ph_cubic").tag(sync=True)
    points = t.List().tag(sync=True)
    _inputs = ("points",)

    def __init__(self, P0: Sequence[float] = (0.0, 0.0), V: Sequence[float] = (0.4, -0.5),
                 P3: Sequence[float] = (1.0, 0.0), *, offset: float = 0.08, lcg_samples: int = 128, **kw) -> None:
        from symspiral.curves.ph import PHCubic

        pts = _points_arg([P0, V, P3], 3, "P0, V, P3")
        self.offset_distance = float(offset)
        self.lcg_samples = int(lcg_samples)
        self.curve = PHCubic.from_points(*pts)  # the first configuration must be valid (InputError)
        super().__init__(points=pts.tolist(), **kw)
        self._good = pts
        self.scene, self.status = self._scene()
        self.observe(self._on_points, "points")

    def _scene(self):
        from symspiral.curves import lcg

        c = self.curve
        self.lcg = r = lcg.analyze(c, samples=self.lcg_samples)
        tt = np.linspace(0.0, 1.0, 41)
        pc, h = c.position(tt), c.hodograph(tt)
        nrm = np.stack([-h[:, 1], h[:, 0]], axis=-1) / np.hypot(h[:, 0], h[:, 1])[:, None]
        comb, tip = _comb(pc, nrm, c.curvature(tt), c.length)
        off = c.offset(self.offset_distance).position(np.linspace(0.0, 1.0, 120))
        sc = {"control": _pts(c.control_points), "offset": _pts(off), "comb": comb, "comb_tip": tip, **_lcg_scene(r)}
        ext = f", curvature extremum at t = {r.extrema_t[0]:.3f}" if r.extrema_t.size else ""
        sc["slope_text"] = (f"LCG slope {r.fitted_slope:.3f}" if sc["slope"] is not None else "LCG") + ext
        status = f"turning {math.degrees(c.turning_angle):.1f} deg, length {c.length:.4g}"
        return sc, status

    def _on_points(self, change) -> None:
        if self._quiet:
            return
        from symspiral.curves.ph import PHCubic

        try:
            pts = _points_arg(change["new"], 3, "P0, V, P3")
            curve = PHCubic.from_points(*pts)
            old, self.curve = self.curve, curve
            try:
                sc, status = self._scene()
            except _FAILURES:
                self.curve = old
                raise
        except _FAILURES as exc:
            self._set_inputs(points=self._good.tolist())
            self._answer(error=f"no PH cubic: {exc} (the last good curve stays)")
            return
        self._good = pts
        self._answer(sc, status)

    def set_points(self, P0=None, V=None, P3=None) -> None:
        """Move any of the three points (as a drag does)."""
        pts = np.array(self.points, float)
        for i, p in enumerate((P0, V, P3)):
            if p is not None:
                pts[i] = np.asarray(p, float)
        self.points = pts.tolist()


# ---------------------------------------------------------------------------------- spline
class SplineWidget(_Editor):
    """The spline editor: drag the data points; the radius graph and the evolute are linked panels.

    * drag a data point: :func:`symspiral.interpolate` through the new points (``kind``);
    * drag a knot of the radius graph up or down: :meth:`Spline.with_radius` (the ends held);
    * drag a span boundary of the radius graph sideways: :meth:`Spline.with_length` of the span before it;
    * drag a knot of the evolute (all spans log spirals): :func:`symspiral.curves.design.edit_evolute`,
      then :func:`symspiral.from_evolute` with the curve's first radius, and the spline through the
      involute's points at the knots (its end tangents kept); a drag that makes the evolute cross
      itself is refused.

    Each span's LCG slope (the family's: 1 for a log spiral, −1 for a clothoid, α for a log-aesthetic
    span) is written on the radius graph.

    Attributes
    ----------
    points : list
        The data points (trait); after a radius-graph or evolute edit, the new curve's points.
    action : dict
        ``{"op": "move" | "radius" | "boundary" | "evolute", "index": int, "value": number or [x, y],
        "seq": int, "phase": "move" | "end", "drag": int}`` (``"move"``: a data point; ``phase`` "move"
        while the mouse is down, which draws a lighter scene, "end" or absent on mouse-up; the moves
        of one ``drag`` all edit the spline it started from).
    spline : Spline
        The last good spline.
    """

    _editor = t.Unicode("spline").tag(sync=True)
    points = t.List().tag(sync=True)
    action = t.Dict().tag(sync=True)
    kind = t.Unicode("auto").tag(sync=True)
    _inputs = ("points", "action")
    _drag = (None, None)  # (drag number, the spline it started from)

    def __init__(self, points, *, kind: str = "auto", samples: int = 24, **kw) -> None:
        pts = _points_arg(points, None, "points")
        self.samples = int(samples)
        self.spline = self._interpolate(pts, kind)
        super().__init__(points=pts.tolist(), kind=kind, **kw)
        self._good = pts
        self.scene, self.status = self._scene(self.spline)
        self.observe(self._on_points, "points")
        self.observe(self._on_action, "action")

    @classmethod
    def from_spline(cls, spline, *, kind: str = "auto", samples: int = 24, **kw) -> "SplineWidget":
        """An editor that starts from a given spline (its points are the data points; the first drag
        of a point solves again through them with ``kind``)."""
        if not isinstance(spline, Spline):
            raise InputError(f"from_spline needs a Spline, not {type(spline).__name__}")
        w = cls.__new__(cls)
        w.samples = int(samples)
        w.spline = spline
        _Editor.__init__(w, points=np.asarray(spline.points, float).tolist(), kind=kind, **kw)
        w._good = np.asarray(spline.points, float)
        w.scene, w.status = w._scene(spline)
        w.observe(w._on_points, "points")
        w.observe(w._on_action, "action")
        return w

    @staticmethod
    def _interpolate(pts, kind):
        from symspiral import interpolate

        return interpolate(pts, kind=kind)

    # -- the scene
    def _scene(self, sp, light: bool = False):
        from symspiral.families import get_family

        most = 400 if light else 960  # points sampled: fewer while the mouse is down
        s, q = sp.sample(max(4, min(self.samples, most // max(sp.n_spans, 1))))
        _, _, th, rho = sp._eval(s)
        g = sp.radius_graph()
        knots_rho = g.rho
        finite = np.abs(knots_rho[np.isfinite(knots_rho)])
        size = float(max(np.ptp(q[:, 0]), np.ptp(q[:, 1]), 1e-12))
        cap = 3.0 * max(float(np.max(finite)) if finite.size else size, 1e-12)
        # the evolute: centres of curvature, cut where the radius is far beyond the knots' (inflections)
        far = ~np.isfinite(rho) | (np.abs(rho) > cap)
        ev = q + np.where(far, np.nan, rho)[:, None] * np.stack([-np.sin(th), np.cos(th)], axis=-1)
        rview = np.where(far, np.nan, rho)
        centre = 0.5 * (q.min(axis=0) + q.max(axis=0))
        near = np.all(np.abs(ev - centre) <= 1.5 * size, axis=1)  # the evolute's view: within 3 sizes
        ks = g.knot_s
        kr = np.where(np.isfinite(g.rho) & (np.abs(g.rho) <= cap), g.rho, np.nan)
        allspiral = set(sp.families) == {"logspiral"}
        ek = np.zeros((0, 2))  # the evolute's knots (the handles of an evolute drag)
        if allspiral:
            try:
                ek = sp.evolute().points
            except InputError:  # disconnected (a radius jump) or one point (all circular): not editable
                allspiral = False
        slopes = []
        for f in sp.families:
            fam = get_family(f)
            a = {"logspiral": 1.0, "clothoid": -1.0}.get(fam.name, fam.param_dict.get("alpha"))
            slopes.append(f"α={a:g}" if a is not None else "")
        mids = np.c_[0.5 * (sp.s[:-1] + sp.s[1:]), np.zeros(sp.n_spans)]
        rfin = rview[np.isfinite(rview)]
        top = float(np.max(rfin)) if rfin.size else 1.0
        bot = float(np.min(rfin)) if rfin.size else 0.0
        mids[:, 1] = bot - 0.06 * max(top - bot, 1e-12)
        sc = {
            "curve": _pts(q), "evolute": _pts(ev), "radius": _xy(s, rview),
            "knots": _xy(ks, kr), "bounds": _xy(sp.s[1:-1], np.full(sp.n_spans - 1, bot)),
            "evolute_knots": _pts(ek), "evolute_view": _pts(ev[near]), "evolute_editable": bool(allspiral and sp.n_spans > 1),
            "span_slopes": slopes, "span_mid": _pts(mids), "length_range": [0.0, float(sp.length)],
            "families": list(sp.families),
        }
        it = f"{sp.iterations} Newton steps, " if sp.iterations else ""
        status = f"{sp.n_spans} spans, length {sp.length:.4g}, {it}residual {sp.residual:.1e}"
        return sc, status

    # -- edits
    def _edit(self, make, failure: str) -> None:
        """Apply one edit whole or not at all: ``make()`` gives ``(spline, points, final)``; the scene
        is light (fewer samples) unless ``final`` (mouse-up, or an edit from a script)."""
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            sp, pts, final = make()
            sc, status = self._scene(sp, light=not final)
        except _FAILURES as exc:
            self._timed(t0, c0, None)
            self._answer(error=f"{failure}{exc} (the last good curve stays)", inputs={"points": self._good.tolist()})
            return
        self._timed(t0, c0, sc)
        self.spline, self._good = sp, np.asarray(pts, float)
        self._answer(sc, status, inputs={"points": self._good.tolist()})

    def _on_points(self, change) -> None:
        if self._quiet:
            return

        def make():
            pts = _points_arg(change["new"], None, "points")
            return self._interpolate(pts, self.kind), pts, True

        self._edit(make, "no spline: ")

    def _on_action(self, change) -> None:
        a = change["new"]
        if not a:
            return

        def make():
            sp, pts = self._act(dict(a))
            return sp, pts, a.get("phase", "end") != "move"

        self._edit(make, "no spline: " if a.get("op") == "move" else "")

    def _act(self, a: dict):
        sp = self.spline
        op, i = a.get("op"), a.get("index")
        if not isinstance(i, int) or isinstance(i, bool):
            raise InputError(f"the edit's index must be an integer, not {i!r}")
        if op == "move":  # one data point dragged: the spline through the points with it moved
            pts = np.array(self._good, float)
            if not 0 <= i < len(pts):
                raise InputError(f"point {i} does not exist (points 0..{len(pts) - 1})")
            pts[i] = _points_arg([a.get("value")], 1, f"point {i}")[0]
            return self._interpolate(pts, self.kind), pts
        # every move of one drag edits the spline the drag started from: the drop does not depend on the
        # path the mouse took (a drag from a script, without "drag", starts from the current spline)
        drag = a.get("drag")
        if drag is None or self._drag[0] != drag:
            self._drag = (drag, sp)
        sp2 = self._act_graph(self._drag[1], op, i, a)
        return sp2, sp2.points

    def _act_graph(self, sp, op, i, a: dict):
        from symspiral.curves.design import edit_evolute, from_evolute

        if op == "radius":
            return sp.with_radius(i, float(a["value"]))
        if op == "boundary":  # knot i's arclength: the span before it changes length
            if not 0 < i < sp.n_spans:
                raise InputError(f"span boundary {i} does not exist (inner knots 1..{sp.n_spans - 1})")
            return sp.with_length(i - 1, float(a["value"]) - float(sp.s[i - 1]))
        if op == "evolute":
            from symspiral.curves.design import CorneredInvolute

            E = sp.evolute()
            E2 = edit_evolute(E, i, a["value"])
            C = from_evolute(E2, float(sp.rho[0]), start=sp.points[0])  # the string on the curve's side
            if isinstance(C, Spline):
                return C
            from symspiral import interpolate

            # the spline through the exact involute's points at its knots (and mid-arc, at E's corners)
            u = np.asarray(C.knots, float)
            if isinstance(C, CorneredInvolute):
                u = np.union1d(u, C._at + 0.5 * C._len)
            pts = C.position(u)  # the involute's own end: its length follows E's (an end held would move
            # the curve off the edited evolute: 0.03 for a 0.01 drag of a spiral's, enough to fold its evolute)
            pts[0] = sp.points[0]
            head = C.tangent_angle(np.array(C.domain, float))
            # polish="double": the log-spiral solve with given end tangents stops on its global residual
            # rule, which was seen to leave a tangent row at 30x its rounding level, so the spline failed
            # ss.verify (6 of 10 drags of a corner evolute, 3 of 18 of Fig. 3's); Newton steps in double
            # precision until every row is at its rounding level (about 2.5 ms)
            return interpolate(pts, end_tangents=(float(head[0]), float(head[1])), polish="double")
        raise InputError(f"unknown edit {op!r}: 'move', 'radius', 'boundary' or 'evolute'")

    # -- the same edits from a script
    def move_point(self, i: int, xy) -> None:
        pts = np.array(self.points, float)
        pts[int(i)] = np.asarray(xy, float)
        self.points = pts.tolist()

    def drag_point(self, i: int, xy, phase: str = "end") -> None:
        """Move data point ``i`` as the mouse does: ``phase`` "move" while dragging (a lighter scene),
        "end" on mouse-up."""
        self.action = {"op": "move", "index": int(i), "value": [float(v) for v in xy], "phase": str(phase),
                       "seq": self.revision + 1}

    def drag_radius(self, knot: int, rho: float) -> None:
        self.action = {"op": "radius", "index": int(knot), "value": float(rho), "seq": self.revision + 1}

    def drag_boundary(self, knot: int, s: float) -> None:
        self.action = {"op": "boundary", "index": int(knot), "value": float(s), "seq": self.revision + 1}

    def drag_evolute(self, knot: int, xy) -> None:
        self.action = {"op": "evolute", "index": int(knot), "value": [float(v) for v in xy],
                       "seq": self.revision + 1}


# ---------------------------------------------------------------------------------- PH quintic
class PHQuinticWidget(_Editor):
    """Hermite PH quintics: drag ``P0``, ``P1`` and the tangent handles ``H0 = P0 + d0/5``,
    ``H1 = P1 − d1/5``.  All four interpolants are drawn (:meth:`PHQuintic.hermite_all`), the best
    (:meth:`PHQuintic.hermite`: smallest absolute rotation index, then least bending energy) bold with
    its curvature comb and LCG.  The certificate of monotone curvature
    (:func:`~symspiral.curves.ph_quintic.certify_monotone`, sympy) is computed on mouse-up only.

    Attributes
    ----------
    handles : list
        ``[P0, H0, H1, P1]`` (trait).
    solutions : list of HermiteSolution
    curve : PHQuintic
        The best.
    best : int
        Its index in ``solutions``.
    monotone : True, (Fraction, Fraction) or None
        The certificate of the last released configuration (None while dragging).
    """

    _editor = t.Unicode("ph_quintic").tag(sync=True)
    handles = t.List().tag(sync=True)
    released = t.Int(0).tag(sync=True)
    _inputs = ("handles", "released")

    def __init__(self, P0: Sequence[float] = (0.0, 0.0), P1: Sequence[float] = (1.0, 0.0),
                 d0: Sequence[float] = (1.0, 1.0), d1: Sequence[float] = (1.0, -1.0), *,
                 lcg_samples: int = 128, **kw) -> None:
        P0, P1 = np.asarray(P0, float), np.asarray(P1, float)
        H = np.array([P0, P0 + np.asarray(d0, float) / 5, P1 - np.asarray(d1, float) / 5, P1])
        H = _points_arg(H, 4, "P0, H0, H1, P1")
        self.lcg_samples = int(lcg_samples)
        self.monotone = None
        self._solve(H)  # the first configuration must be valid
        super().__init__(handles=H.tolist(), **kw)
        self._good = H
        self.scene, self.status = self._scene()
        self.observe(self._on_handles, "handles")
        self.observe(self._on_release, "released")

    @staticmethod
    def _data(H):
        P0, H0, H1, P1 = H
        return P0, P1, 5 * (H0 - P0), 5 * (P1 - H1)

    def _solve(self, H) -> None:
        from symspiral.curves.ph_quintic import PHQuintic

        data = self._data(H)
        sols = PHQuintic.hermite_all(*data)
        best = PHQuintic.hermite(*data)
        idx = [k for k, s in enumerate(sols) if np.allclose(s.curve.control_points, best.control_points,
                                                            rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(H))))]
        self.solutions, self.curve, self.best = sols, best, (idx[0] if idx else 0)

    def _scene(self):
        from symspiral.curves import lcg

        c = self.curve
        self.lcg = r = lcg.analyze(c, samples=self.lcg_samples)
        tt = np.linspace(0.0, 1.0, 41)
        comb, tip = _comb(c.position(tt), c.normal(tt), c.curvature(tt), c.length)
        curves = [_pts(s.curve.position(np.linspace(0.0, 1.0, 120))) for s in self.solutions]
        sc = {"curves": curves, "best": int(self.best), "comb": comb, "comb_tip": tip, **_lcg_scene(r),
              "solutions": [{"rotation_index": float(s.rotation_index), "energy": float(s.energy)}
                            for s in self.solutions]}
        sc["slope_text"] = f"LCG slope {r.fitted_slope:.3f}, {len(r.branches)} branch(es)"
        s = self.solutions[self.best]
        mono = "" if self.monotone is None else (", curvature monotone (certified)" if self.monotone is True else
                                                 f", curvature turns back near t = {float(self.monotone[0]):.4f}")
        return sc, f"best of 4: rotation index {s.rotation_index:.3f}, energy {s.energy:.4g}{mono}"

    def _on_handles(self, change) -> None:
        if self._quiet:
            return
        old = (self.solutions, self.curve, self.best, self.monotone)
        try:
            H = _points_arg(change["new"], 4, "P0, H0, H1, P1")
            self.monotone = None
            self._solve(H)
            sc, status = self._scene()
        except _FAILURES as exc:
            self.solutions, self.curve, self.best, self.monotone = old
            self._set_inputs(handles=self._good.tolist())
            self._answer(error=f"no PH quintic: {exc} (the last good curve stays)")
            return
        self._good = H
        self._answer(sc, status)

    def _on_release(self, change) -> None:
        from symspiral.curves.ph_quintic import certify_monotone

        self.monotone = certify_monotone(self.curve)
        sc, status = self._scene()
        self._answer(sc, status)

    def set_handles(self, P0=None, H0=None, H1=None, P1=None) -> None:
        H = np.array(self.handles, float)
        for i, p in enumerate((P0, H0, H1, P1)):
            if p is not None:
                H[i] = np.asarray(p, float)
        self.handles = H.tolist()
