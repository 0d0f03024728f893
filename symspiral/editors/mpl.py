"""Interactive matplotlib editors for PH cubics, PH quintic Hermite interpolants and spiral splines.

The editors use only ``Figure.canvas.mpl_connect`` and ``draw_idle``, so they work in any interactive
matplotlib back end (Qt, Tk, macOS, ...) and in Jupyter with ipympl (``%matplotlib widget``)::

    from symspiral.editors import PHEditor, PHQuinticEditor, SplineEditor
    ed = PHEditor((0, 0), (0.4, -0.5), (1, 0))      # drag P0, V, P3
    sp = SplineEditor([[0, 0], [1, 0.6], [2, 0.8], [3, 0.5]])
    pq = PHQuinticEditor((0, 0), (1, 0), (1, 1), (1, -1))   # P0, P1, d0, d1: drag ends and tangent handles

They also run headless (Agg): every edit goes through the same methods as a mouse event, and the tests drive
them with synthetic ``MouseEvent`` objects.

Mouse bindings
--------------
``PHEditor``: left-drag a handle (P0, V, P3).
``PHQuinticEditor``: left-drag an end point (its tangent handle follows) or a tangent handle.
``SplineEditor``: left-drag a data point; left-click on empty space adds a point (inserted next to the nearest
polygon leg); right-click on a point deletes it.  Keys: ``c`` closes the curve (the last point joins the first)
or opens it again; ``t`` over a point cycles its type g2 → g1 → corner → g2 (:mod:`symspiral.core.topology`;
the ends of an open curve stay g2).  Corners are drawn as squares, G1 points as diamonds.

When a configuration has no curve (``InputError`` or ``ConvergenceError``), the editor keeps showing the last
good curve and puts the reason in its status line.
"""

from __future__ import annotations

import math
import warnings
from typing import Callable, Optional, Sequence

import numpy as np

from symspiral.errors import ConvergenceError, InputError
from symspiral.curves.ph import PHCubic

__all__ = ["PHEditor", "SplineEditor", "PHQuinticEditor"]


#: back ends that draw static images (a figure from them cannot be dragged)
_STATIC_BACKENDS = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}
_warned_static = False


def _static_backend() -> Optional[str]:
    """The name of the current matplotlib back end if it draws static images, else None."""
    import matplotlib

    name = str(matplotlib.get_backend())
    low = name.lower()
    return name if (low in _STATIC_BACKENDS or "inline" in low) else None


def _warn_if_static() -> None:
    """Warn once per process that dragging does nothing on a static back end, and how to get another."""
    global _warned_static
    name = _static_backend()
    if name is None or _warned_static:
        return
    _warned_static = True
    warnings.warn(
        f"matplotlib back end {name!r} is not interactive: the editor shows a static image and dragging does "
        "nothing. In Jupyter, run `%matplotlib widget` first (ipympl: pip install \"symspiral[notebooks]\"); "
        "in a script, choose an interactive back end, e.g. MPLBACKEND=QtAgg or TkAgg (needs PyQt/PySide or Tk). "
        "The editing methods (move_point, add_point, set_points) work either way.",
        UserWarning, stacklevel=4)  # the line that made the editor


def _new_figure(fig, layout):
    import matplotlib.pyplot as plt

    _warn_if_static()

    if fig is None:
        fig = plt.figure(figsize=(11, 5))
    axes = fig.subplots(1, 2, gridspec_kw={"width_ratios": layout})
    return fig, axes


class _DragMixin:
    """Shared press/motion/release handling over a set of draggable points in ``self.ax``."""

    pick_radius: float
    ax = None
    fig = None

    def _connect(self) -> None:
        c = self.fig.canvas
        self._cids = [
            c.mpl_connect("button_press_event", self._on_press),
            c.mpl_connect("motion_notify_event", self._on_motion),
            c.mpl_connect("button_release_event", self._on_release),
        ]
        self._drag: Optional[int] = None

    def disconnect(self) -> None:
        """Stop listening to the mouse."""
        for cid in self._cids:
            self.fig.canvas.mpl_disconnect(cid)
        self._cids = []

    def _handle_points(self) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def _nearest(self, event) -> Optional[int]:
        pts = self._handle_points()
        if len(pts) == 0:
            return None
        disp = self.ax.transData.transform(pts)
        d = np.hypot(disp[:, 0] - event.x, disp[:, 1] - event.y)
        i = int(np.argmin(d))
        return i if d[i] <= self.pick_radius else None

    def _on_press(self, event) -> None:
        if event.inaxes is not self.ax or event.xdata is None:
            return
        i = self._nearest(event)
        if event.button == 1:
            if i is not None:
                self._drag = i
            else:
                self._click_empty(event)
        elif event.button == 3 and i is not None:
            self._right_click(i)

    def _on_motion(self, event) -> None:
        if self._drag is None or event.inaxes is not self.ax or event.xdata is None:
            return
        self._move(self._drag, (event.xdata, event.ydata))

    def _on_release(self, event) -> None:
        if self._drag is not None:
            self._drag = None
            self._released()

    # hooks
    def _click_empty(self, event) -> None:
        pass

    def _right_click(self, i: int) -> None:
        pass

    def _released(self) -> None:
        pass

    def _move(self, i: int, xy) -> None:  # pragma: no cover - overridden
        raise NotImplementedError


# --------------------------------------------------------------------------------------------------------------
# PH cubic editor
# --------------------------------------------------------------------------------------------------------------


class PHEditor(_DragMixin):
    """Drag ``P0``, ``V``, ``P3`` and watch the cubic PH curve (Katayama, Yoshida, Saito, sec. 3).

    Shown live: the curve, its Bezier control polygon, the tangent triangle, the offset at ``offset``
    (positive to the left), the curvature comb (teeth of length ``comb_scale * kappa`` along the outward normal)
    and, on the right, the logarithmic curvature graph with its fitted slope (:func:`symspiral.curves.lcg.analyze`).

    Attributes
    ----------
    points : ndarray, shape (3, 2)
        The current ``P0, V, P3``.
    curve : PHCubic
        The last good curve.
    error : str or None
        Why the current points give no curve, or None.
    """

    names = ("P0", "V", "P3")

    def __init__(self, P0: Sequence[float] = (0.0, 0.0), V: Sequence[float] = (0.4, -0.5),
                 P3: Sequence[float] = (1.0, 0.0), *, offset: float = 0.08, comb_scale: Optional[float] = None,
                 samples: int = 200, lcg_samples: int = 128, pick_radius: float = 10.0, fig=None) -> None:
        self.points = np.array([P0, V, P3], dtype=float)
        self.offset_distance = float(offset)
        self.comb_scale = comb_scale
        self.samples = int(samples)
        self.lcg_samples = int(lcg_samples)
        self.pick_radius = float(pick_radius)
        self.curve: Optional[PHCubic] = None
        self.error: Optional[str] = None
        self.lcg = None
        self.curve = PHCubic.from_points(*self.points)  # the first configuration must be valid (InputError)
        self.fig, (self.ax, self.ax_lcg) = _new_figure(fig, (3, 2))
        ax = self.ax
        ax.set_aspect("equal", adjustable="box")
        ax.set_title("cubic PH curve: drag P0, V, P3")
        (self._comb,) = ax.plot([], [], color="0.75", lw=0.8, label="curvature comb")
        (self._comb_tip,) = ax.plot([], [], color="0.55", lw=0.8)
        (self._tri,) = ax.plot([], [], ":", color="C1", lw=1, label="tangent triangle")
        (self._poly,) = ax.plot([], [], "o--", color="0.4", ms=4, lw=0.8, label="control polygon")
        (self._off,) = ax.plot([], [], color="C2", lw=1, label=f"offset d = {self.offset_distance:g}")
        (self._line,) = ax.plot([], [], color="C0", lw=2, label="PH cubic")
        (self._handles,) = ax.plot([], [], "s", color="C1", ms=9, picker=True)
        self._labels = [ax.annotate(n, (0, 0), xytext=(6, 6), textcoords="offset points") for n in self.names]
        self._status = ax.text(0.01, 0.01, "", transform=ax.transAxes, fontsize=9, va="bottom")
        ax.legend(loc="upper right", fontsize=8)
        (self._lcg_line,) = self.ax_lcg.plot([], [], color="C0")
        (self._lcg_fit,) = self.ax_lcg.plot([], [], "--", color="C3", lw=1)
        self.ax_lcg.set_xlabel(r"$\log\,|\rho|$")
        self.ax_lcg.set_ylabel(r"$\log\,|\rho\, ds/d\rho|$")
        self._connect()
        self._redraw()
        self._set_limits()

    # -- editing API (what the mouse calls)

    def set_points(self, P0=None, V=None, P3=None) -> None:
        """Move any of the three points and update."""
        for i, p in enumerate((P0, V, P3)):
            if p is not None:
                self.points[i] = np.asarray(p, float)
        self._rebuild()

    def _handle_points(self) -> np.ndarray:
        return self.points

    def _move(self, i: int, xy) -> None:
        self.points[i] = xy
        self._rebuild()

    def _rebuild(self) -> None:
        try:
            self.curve = PHCubic.from_points(*self.points)
            self.error = None
        except InputError as exc:
            self.error = str(exc)
        self._redraw()

    # -- drawing

    def _set_limits(self) -> None:
        pts = np.vstack([self.points, self.curve.control_points])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.35 * max(float(np.max(hi - lo)), 1e-9)
        self.ax.set_xlim(lo[0] - pad, hi[0] + pad)
        self.ax.set_ylim(lo[1] - pad, hi[1] + pad)

    def _redraw(self) -> None:
        from symspiral.curves import lcg

        c = self.curve
        t = np.linspace(0.0, 1.0, self.samples)
        q = c.position(t)
        self._line.set_data(q[:, 0], q[:, 1])
        cp = c.control_points
        self._poly.set_data(cp[:, 0], cp[:, 1])
        tri = self.points
        self._tri.set_data(tri[:, 0], tri[:, 1])
        self._handles.set_data(tri[:, 0], tri[:, 1])
        for lab, p in zip(self._labels, tri):
            lab.xy = (float(p[0]), float(p[1]))
        off = c.offset(self.offset_distance).position(t)
        self._off.set_data(off[:, 0], off[:, 1])
        # curvature comb: teeth along -kappa * left normal (outward), every few samples
        tc = np.linspace(0.0, 1.0, 41)
        pc = c.position(tc)
        h = c.hodograph(tc)
        n = np.stack([-h[:, 1], h[:, 0]], axis=-1) / np.hypot(h[:, 0], h[:, 1])[:, None]
        kap = c.curvature(tc)
        scale = self.comb_scale
        if scale is None:
            chord = float(np.hypot(*(cp[3] - cp[0]))) or 1.0
            scale = 0.25 * chord / max(float(np.max(np.abs(kap))), 1e-12)
        _draw_comb(self._comb, self._comb_tip, pc, pc - scale * kap[:, None] * n)
        # LCG
        self.lcg = r = lcg.analyze(c, samples=self.lcg_samples)
        self._lcg_line.set_data(*_lcg_polyline(r))
        if r.branches and math.isfinite(r.fitted_slope):
            j = int(np.argmax([len(idx) for idx in r.branches]))   # the fit line on the longest branch
            b = r.branches[j]
            x2 = np.array([np.min(r.x[b]), np.max(r.x[b])])
            self._lcg_fit.set_data(x2, r.fitted_slope * x2 + r.branch_intercepts[j])
        else:
            self._lcg_fit.set_data([], [])
        ext = f", curvature extremum at t = {r.extrema_t[0]:.3f}" if r.extrema_t.size else ""
        self.ax_lcg.set_title(f"LCG slope {r.fitted_slope:.3f}{ext}", fontsize=10)
        self.ax_lcg.relim()
        self.ax_lcg.autoscale_view()
        turn = math.degrees(c.turning_angle)
        msg = f"turning {turn:.1f} deg, length {c.length:.4g}"
        if self.error:
            msg = f"no PH cubic: {self.error} (showing the last good curve)"
        self._status.set_text(msg)
        self._status.set_color("C3" if self.error else "0.2")
        self.fig.canvas.draw_idle()


# --------------------------------------------------------------------------------------------------------------
# Spline editor
# --------------------------------------------------------------------------------------------------------------


def _default_interpolate(points, **options):
    from symspiral import interpolate

    return interpolate(points, kind="auto", **options)  # a clothoid span where the data inflect


#: the order in which the ``t`` key cycles a point's type
POINT_TYPE_CYCLE = ("g2", "g1", "corner")


class SplineEditor(_DragMixin):
    """Edit the data points of a spiral spline and watch the solver's result live.

    Parameters
    ----------
    points : array_like, shape (n+1, 2)
        Initial data points.
    interpolate : callable, optional
        ``points -> spline``; default :func:`symspiral.interpolate` with ``kind="auto"`` (log spirals, a
        clothoid span where the data inflect).  A closed curve or typed points are passed on as the
        keywords ``closed=True`` and ``point_types=[...]`` (only when used), so a callable that should
        take them accepts those keywords.  The spline must offer ``position(s)``
        (shape (m, 2)), ``radius(s)`` (signed), ``s`` (knot arclengths), ``length``, ``converged`` and
        ``residual``; failures raise :class:`~symspiral.errors.InputError` or
        :class:`~symspiral.errors.ConvergenceError`.

    Attributes
    ----------
    points : ndarray
        The current data points.
    spline
        The last good spline (None until one succeeds).
    error : str or None
        The reason the current points have no spline.
    status : str
        The text of the status line.
    closed : bool
        Whether the curve is a closed contour (key ``c``).
    point_types : list of str
        The type of each data point, ``"g2"``, ``"g1"`` or ``"corner"`` (key ``t``).
    """

    def __init__(self, points, *, interpolate: Optional[Callable] = None, samples: int = 400,
                 pick_radius: float = 10.0, min_points: int = 2, closed: bool = False,
                 point_types: Optional[Sequence[str]] = None, fig=None) -> None:
        self.points = np.array(points, dtype=float).reshape(-1, 2)
        self.closed = bool(closed)
        self.point_types = list(point_types) if point_types is not None else ["g2"] * len(self.points)
        if len(self.point_types) != len(self.points) or any(t not in POINT_TYPE_CYCLE for t in self.point_types):
            raise InputError(f"point_types must give one of {', '.join(POINT_TYPE_CYCLE)} for each of the "
                             f"{len(self.points)} points")
        self.interpolate = interpolate or _default_interpolate
        self.samples = int(samples)
        self.pick_radius = float(pick_radius)
        self.min_points = int(min_points)
        self.spline = None
        self.error: Optional[str] = None
        self.status = ""
        self.fig, (self.ax, self.ax_rho) = _new_figure(fig, (3, 2))
        ax = self.ax
        ax.set_aspect("equal", adjustable="box")
        ax.set_title("spiral spline: drag points, click to add, right-click to delete", fontsize=10)
        (self._evolute,) = ax.plot([], [], color="C2", lw=0.8, label="evolute")
        (self._line,) = ax.plot([], [], color="C0", lw=2, label="spline")
        (self._pts,) = ax.plot([], [], "o", color="C1", ms=7, label="data points")
        (self._corner_pts,) = ax.plot([], [], "s", color="C3", ms=8, label="corners")
        (self._g1_pts,) = ax.plot([], [], "D", color="C4", ms=7, label="G1 points")
        ax.legend(loc="upper right", fontsize=8)
        self._status = ax.text(0.01, 0.01, "", transform=ax.transAxes, fontsize=9, va="bottom")
        (self._rho,) = self.ax_rho.plot([], [], color="C0")
        self._knots = self.ax_rho.plot([], [], "|", color="C1", ms=12)[0]
        self.ax_rho.set_xlabel("arclength s")
        self.ax_rho.set_ylabel(r"radius of curvature $\rho$")
        self._connect()
        self._cids.append(self.fig.canvas.mpl_connect("key_press_event", self._on_key))
        self._solve()
        self._set_limits()

    # -- editing API

    def toggle_closed(self) -> None:
        """Close the curve (the last point joins the first) or open it again; opening resets the types
        of the two end points to g2 (an open end has no type)."""
        self.closed = not self.closed
        if not self.closed and self.point_types:
            self.point_types[0] = self.point_types[-1] = "g2"
        self._solve()
        self._set_limits()

    def set_point_type(self, i: int, kind: str) -> None:
        """Give point ``i`` the type ``kind`` (``"g2"``, ``"g1"`` or ``"corner"``)."""
        if kind not in POINT_TYPE_CYCLE:
            raise InputError(f"point type must be one of {', '.join(POINT_TYPE_CYCLE)}, not {kind!r}")
        if not self.closed and i in (0, len(self.points) - 1) and kind != "g2":
            self.error = f"point {i} is an open end: close the curve (key c) to give it a type"
            self._redraw()
            return
        self.point_types[i] = kind
        self._solve()

    def cycle_point_type(self, i: int) -> str:
        """Next type of point ``i`` in the cycle g2 → g1 → corner → g2; returns the type it has now."""
        nxt = POINT_TYPE_CYCLE[(POINT_TYPE_CYCLE.index(self.point_types[i]) + 1) % len(POINT_TYPE_CYCLE)]
        self.set_point_type(i, nxt)
        return self.point_types[i]

    def _on_key(self, event) -> None:
        if event.key == "c":
            self.toggle_closed()
        elif event.key == "t" and event.inaxes is self.ax:
            i = self._nearest(event)
            if i is not None:
                self.cycle_point_type(i)

    def move_point(self, i: int, xy) -> None:
        self.points[i] = xy
        self._solve()

    def add_point(self, xy) -> int:
        """Insert ``xy`` next to the nearest leg of the data polygon (or at an end); returns its index."""
        p = np.asarray(xy, float)
        P = self.points
        if len(P) < 2:
            i = len(P)
        elif self.closed:  # the closing leg (last point to the first) is a leg too
            a, b = P, np.roll(P, -1, axis=0)
            d = b - a
            L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
            u = np.clip(np.einsum("ij,ij->i", p - a, d) / L2, 0.0, 1.0)
            i = int(np.argmin(np.hypot(*(a + u[:, None] * d - p).T))) + 1
        else:
            a, b = P[:-1], P[1:]
            d = b - a
            L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
            u = np.clip(np.einsum("ij,ij->i", p - a, d) / L2, 0.0, 1.0)
            dist = np.hypot(*(a + u[:, None] * d - p).T)
            j = int(np.argmin(dist))
            if j == 0 and u[0] == 0.0:
                i = 0
            elif j == len(d) - 1 and u[-1] == 1.0:
                i = len(P)
            else:
                i = j + 1
        self.points = np.insert(P, i, p, axis=0)
        self.point_types.insert(i, "g2")
        if not self.closed:  # a new end point has no type
            self.point_types[0] = self.point_types[-1] = "g2"
        self._solve()
        self._set_limits()
        return i

    def delete_point(self, i: int) -> None:
        if len(self.points) <= self.min_points:
            self.error = f"cannot delete: at least {self.min_points} points are needed"
            self._redraw()
            return
        self.points = np.delete(self.points, i, axis=0)
        del self.point_types[i]
        if not self.closed and self.point_types:
            self.point_types[0] = self.point_types[-1] = "g2"
        self._solve()
        self._set_limits()

    def _handle_points(self) -> np.ndarray:
        return self.points

    def _move(self, i: int, xy) -> None:
        self.move_point(i, xy)

    def _click_empty(self, event) -> None:
        self.add_point((event.xdata, event.ydata))

    def _right_click(self, i: int) -> None:
        self.delete_point(i)

    # -- solving and drawing

    def _solve(self) -> None:
        options = {}
        if self.closed:
            options["closed"] = True
        if any(t != "g2" for t in self.point_types):
            options["point_types"] = list(self.point_types)
        try:
            spl = self.interpolate(self.points.copy(), **options)
        except (InputError, ConvergenceError) as exc:
            self.error = str(exc)
        else:
            self.spline = spl
            self.error = None
        self._redraw()

    def _set_limits(self) -> None:
        """Axes around the points, the curve and its evolute (the evolute's far parts, where the curve is
        nearly straight, are cut at three times the curve's extent from its centre)."""
        pts = self.points
        if self.spline is not None:
            pts = np.vstack([pts, self.spline.position(np.linspace(0, float(self.spline.length), 50))])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        ev = np.asarray(self._evolute.get_xydata(), float).reshape(-1, 2)
        ev = ev[np.all(np.isfinite(ev), axis=1)]
        if len(ev):
            mid, half = 0.5 * (lo + hi), 1.5 * max(float(np.max(hi - lo)), 1e-9)
            ev = ev[np.all(np.abs(ev - mid) <= 2 * half, axis=1)]
            if len(ev):
                lo, hi = np.minimum(lo, ev.min(axis=0)), np.maximum(hi, ev.max(axis=0))
        pad = 0.1 * max(float(np.max(hi - lo)), 1e-9)
        self.ax.set_xlim(lo[0] - pad, hi[0] + pad)
        self.ax.set_ylim(lo[1] - pad, hi[1] + pad)

    def _released(self) -> None:
        self._set_limits()  # after a drag: the new curve and its evolute in view
        self.fig.canvas.draw_idle()

    def _evolute_points(self, spl, s: np.ndarray, q: np.ndarray, rho: np.ndarray) -> np.ndarray:
        """Centres of curvature ``q + rho * n``, ``n`` the left unit normal."""
        if hasattr(spl, "tangent_angle"):
            th = np.asarray(spl.tangent_angle(s), float)
            tan = np.stack([np.cos(th), np.sin(th)], axis=-1)
        else:
            tan = np.gradient(q, s, axis=0)
            tan = tan / np.hypot(tan[:, 0], tan[:, 1])[:, None]
        n = np.stack([-tan[:, 1], tan[:, 0]], axis=-1)
        with np.errstate(invalid="ignore"):
            e = q + rho[:, None] * n
        e[~np.isfinite(rho)] = np.nan
        return e

    def _redraw(self) -> None:
        P = self.points
        self._pts.set_data(P[:, 0], P[:, 1])
        ty = np.asarray(self.point_types, dtype=object)
        self._corner_pts.set_data(P[ty == "corner", 0], P[ty == "corner", 1])
        self._g1_pts.set_data(P[ty == "g1", 0], P[ty == "g1", 1])
        spl = self.spline
        if spl is not None:
            L = float(spl.length() if callable(spl.length) else spl.length)
            s = np.linspace(0.0, L, self.samples)
            q = np.asarray(spl.position(s), float)
            with np.errstate(divide="ignore", invalid="ignore"):  # ρ = ∞ on a straight span
                rho = np.asarray(spl.radius(s), float)
            self._line.set_data(q[:, 0], q[:, 1])
            e = self._evolute_points(spl, s, q, rho)
            self._evolute.set_data(e[:, 0], e[:, 1])
            self._rho.set_data(s, rho)
            knots = np.asarray(getattr(spl, "s", []), float)
            self._knots.set_data(knots, np.interp(knots, s, rho) if knots.size else knots)
            self.ax_rho.relim()
            self.ax_rho.autoscale_view()
        if self.error:
            self.status = f"error: {self.error}" + (" (showing the last good curve)" if spl is not None else "")
        elif spl is not None:
            conv = "converged" if getattr(spl, "converged", True) else "NOT converged"
            res = getattr(spl, "residual", float("nan"))
            self.status = f"{conv}, residual {res:.2e}, {len(P)} points" + (", closed" if self.closed else "")
        self._status.set_text(self.status)
        self._status.set_color("C3" if self.error else "0.2")
        self.fig.canvas.draw_idle()


# --------------------------------------------------------------------------------------------------------------
# PH quintic Hermite editor
# --------------------------------------------------------------------------------------------------------------


class PHQuinticEditor(_DragMixin):
    """Drag the end points and tangent handles of a first-order Hermite PH quintic (:mod:`symspiral.curves.ph_quintic`).

    Handles: ``P0``, ``H0 = P0 + d0/5``, ``H1 = P1 - d1/5``, ``P1`` -- the handles are the quintic's second and
    fifth control points, so the end derivatives are ``d0 = 5 (H0 - P0)``, ``d1 = 5 (P1 - H1)``.  Dragging an end
    point carries its handle along.  Drawn: the four Hermite solutions faintly, the chosen one
    (:meth:`~symspiral.curves.ph_quintic.PHQuintic.hermite`: smallest absolute rotation index, then least bending energy)
    bold with its curvature comb, and its logarithmic curvature graph on the right; the status line gives the
    rotation index, the energy and whether the curvature is certified monotone.

    Attributes
    ----------
    handles : ndarray, shape (4, 2)
        ``P0, H0, H1, P1``.
    solutions : list of HermiteSolution
        The four interpolants of the last good configuration.
    curve : PHQuintic
        The chosen one.
    monotone : True or (Fraction, Fraction)
        :func:`~symspiral.curves.ph_quintic.certify_monotone` of the chosen curve.
    error : str or None
    """

    names = ("P0", "H0", "H1", "P1")

    def __init__(self, P0: Sequence[float] = (0.0, 0.0), P1: Sequence[float] = (1.0, 0.0),
                 d0: Sequence[float] = (1.0, 1.0), d1: Sequence[float] = (1.0, -1.0), *,
                 comb_scale: Optional[float] = None, samples: int = 200, lcg_samples: int = 128,
                 pick_radius: float = 10.0, fig=None) -> None:
        from symspiral.curves.ph_quintic import PHQuintic

        P0, P1 = np.asarray(P0, float), np.asarray(P1, float)
        self.handles = np.array([P0, P0 + np.asarray(d0, float) / 5, P1 - np.asarray(d1, float) / 5, P1])
        self.comb_scale = comb_scale
        self.samples = int(samples)
        self.lcg_samples = int(lcg_samples)
        self.pick_radius = float(pick_radius)
        self.error: Optional[str] = None
        self.lcg = None
        self.solutions = PHQuintic.hermite_all(*self.data)   # the first configuration must be valid
        self.curve = PHQuintic.hermite(*self.data)
        self.monotone = None
        self.fig, (self.ax, self.ax_lcg) = _new_figure(fig, (3, 2))
        ax = self.ax
        ax.set_aspect("equal", adjustable="box")
        ax.set_title("PH quintic Hermite interpolant: drag end points and tangent handles", fontsize=10)
        self._faint = [ax.plot([], [], color="0.55", lw=0.8, alpha=0.5)[0] for _ in range(4)]
        (self._comb,) = ax.plot([], [], color="0.75", lw=0.8, label="curvature comb")
        (self._comb_tip,) = ax.plot([], [], color="0.55", lw=0.8)
        (self._arms,) = ax.plot([], [], ":", color="C1", lw=1)
        (self._line,) = ax.plot([], [], color="C0", lw=2.2, label="chosen interpolant")
        (self._handles,) = ax.plot([], [], "s", color="C1", ms=8)
        self._labels = [ax.annotate(n, (0, 0), xytext=(6, 6), textcoords="offset points") for n in self.names]
        self._status = ax.text(0.01, 0.01, "", transform=ax.transAxes, fontsize=9, va="bottom")
        self._faint[0].set_label("the other Hermite solutions")
        ax.legend(loc="upper right", fontsize=8)
        (self._lcg_line,) = self.ax_lcg.plot([], [], color="C0")
        self.ax_lcg.set_xlabel(r"$\log\,|\rho|$")
        self.ax_lcg.set_ylabel(r"$\log\,|\rho\, ds/d\rho|$")
        self._connect()
        self._redraw()
        self._set_limits()

    @property
    def data(self) -> tuple:
        """``(P0, P1, d0, d1)`` of the current handles."""
        P0, H0, H1, P1 = self.handles
        return P0, P1, 5 * (H0 - P0), 5 * (P1 - H1)

    def set_handles(self, P0=None, H0=None, H1=None, P1=None) -> None:
        """Move any handle (end points do not carry their tangent handle here) and update."""
        for i, p in enumerate((P0, H0, H1, P1)):
            if p is not None:
                self.handles[i] = np.asarray(p, float)
        self._rebuild()

    def _handle_points(self) -> np.ndarray:
        return self.handles

    def _move(self, i: int, xy) -> None:
        xy = np.asarray(xy, float)
        if i in (0, 3):                      # an end point carries its handle
            j = 1 if i == 0 else 2
            self.handles[j] += xy - self.handles[i]
        self.handles[i] = xy
        self._rebuild()

    def _rebuild(self) -> None:
        from symspiral.curves.ph_quintic import PHQuintic, _choose

        try:
            sols = PHQuintic.hermite_all(*self.data)
        except (InputError, ConvergenceError) as exc:
            self.error = str(exc)
        else:
            self.solutions = sols
            self.curve = _choose(sols, 1e-9).curve
            self.error = None
        self._redraw()

    def _set_limits(self) -> None:
        pts = np.vstack([self.handles] + [s.curve.sample(50) for s in self.solutions])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.15 * max(float(np.max(hi - lo)), 1e-9)
        self.ax.set_xlim(lo[0] - pad, hi[0] + pad)
        self.ax.set_ylim(lo[1] - pad, hi[1] + pad)

    def _redraw(self) -> None:
        from symspiral.curves import lcg
        from symspiral.curves.ph_quintic import certify_monotone

        t = np.linspace(0.0, 1.0, self.samples)
        for line, s in zip(self._faint, self.solutions):
            q = s.curve.position(t)
            line.set_data(q[:, 0], q[:, 1])
        c = self.curve
        q = c.position(t)
        self._line.set_data(q[:, 0], q[:, 1])
        H = self.handles
        arms = np.array([H[0], H[1], [np.nan, np.nan], H[2], H[3]])
        self._arms.set_data(arms[:, 0], arms[:, 1])
        self._handles.set_data(H[:, 0], H[:, 1])
        for lab, p in zip(self._labels, H):
            lab.xy = (float(p[0]), float(p[1]))
        tc = np.linspace(0.0, 1.0, 41)
        pc, n, kap = c.position(tc), c.normal(tc), c.curvature(tc)
        scale = self.comb_scale
        if scale is None:
            scale = 0.25 * max(c.length, 1e-12) / max(float(np.max(np.abs(kap))), 1e-12)
        _draw_comb(self._comb, self._comb_tip, pc, pc - scale * kap[:, None] * n)
        self.lcg = r = lcg.analyze(c, samples=self.lcg_samples)
        self._lcg_line.set_data(*_lcg_polyline(r))
        self.ax_lcg.set_title(f"LCG slope {r.fitted_slope:.3f}, {len(r.branches)} branch(es)", fontsize=10)
        self.ax_lcg.relim()
        self.ax_lcg.autoscale_view()
        self.monotone = certify_monotone(c)
        chosen = next(s for s in self.solutions if s.curve == c)
        mono = "curvature monotone (certified)" if self.monotone is True else \
            f"curvature turns back near t = {float(self.monotone[0]):.4f}"
        msg = f"rotation index {chosen.rotation_index:.3f}, energy {chosen.energy:.4g}, {mono}"
        if self.error:
            msg = f"no PH quintic: {self.error} (showing the last good curve)"
        self._status.set_text(msg)
        self._status.set_color("C3" if self.error else "0.2")
        self.fig.canvas.draw_idle()


def _draw_comb(comb, comb_tip, base, tips) -> None:
    """A curvature comb: a tooth from each base point to its tip (NaN-separated), and the tips' line."""
    teeth = np.full((3 * len(base), 2), np.nan)
    teeth[0::3], teeth[1::3] = base, tips
    comb.set_data(teeth[:, 0], teeth[:, 1])
    comb_tip.set_data(tips[:, 0], tips[:, 1])


def _lcg_polyline(r):
    """The LCG's branches as one NaN-separated polyline (x, y)."""
    xs = np.full(len(r.x) + len(r.branches), np.nan)
    ys = np.full_like(xs, np.nan)
    k = 0
    for idx in r.branches:
        xs[k:k + len(idx)], ys[k:k + len(idx)] = r.x[idx], r.y[idx]
        k += len(idx) + 1
    return xs, ys
