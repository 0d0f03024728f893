r"""Everyday geometry on curves: projection, bounding box, split, reverse, similarity transforms,
derivatives and intersections.

Every function takes a *curve*: anything that follows the :class:`Curve` protocol — a
:class:`~symspiral.core.spline.Spline` (its evolute included), an exact involute or offset
(:mod:`symspiral.curves.associated`, parametrized by the original's arclength), a
:class:`~symspiral.curves.ph.PHCubic` or a PH quintic (parameter t in [0, 1]).  Points are arrays of
shape (m, 2), parameters arrays of shape (m,).

Accuracy
--------
The searches (``project``, ``bounding_box``, ``intersections``) start from samples of the
curve, at least ``samples`` per span and one for every ``max_turn`` radians of tangent turning,
and polish every candidate with Newton's method (bisection for the bounding box).  A feature
is found when the samples see it: a local minimum of the distance, a sign change of a velocity
component or a box overlap of two sample chords.  Two features closer together than a sample
spacing may be reported as one.  The polished values are exact to round-off.

``split``, ``reverse`` and ``transformed`` are exact: a span of a log spiral, clothoid or
log-aesthetic curve cut at any point is two spans of the same family, the same curve run
backwards is a span of the same family with end values (−b, −a), and a similarity maps each
family onto itself.  Families declared elsewhere are checked numerically for these properties
before use; one that lacks them raises :class:`~symspiral.errors.InputError`.  A family with span
parameters (``spiro``) maps onto itself with new span parameters: it declares how
(:class:`~symspiral.families.base.SpanMaps`), the maps are checked against its profile, and one it does
not declare is refused.

Frenet relations used for the derivatives of a unit-speed curve r(s) (tangent T, left normal N,
signed curvature κ):

.. math::  r' = T, \qquad r'' = \kappa N, \qquad r''' = \kappa' N - \kappa^2 T,

with κ' = dκ/ds derived in sympy from each family's declared profile.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from symspiral.numeric.projection import project as _newton_project
from symspiral.numeric.projection import safe_curvature
from symspiral.errors import InputError

__all__ = [
    "Curve",
    "Line",
    "Intersections",
    "as_curve",
    "project",
    "bounding_box",
    "axis_extrema",
    "split",
    "reverse",
    "transformed",
    "derivative",
    "intersections",
]

_BLOCK = 2_000_000  # entries of a (queries × samples) distance block


# ------------------------------------------------------------------------------------------ curves
@runtime_checkable
class Curve(Protocol):
    """The one curve protocol: what every curve answers, and all that the searches and exports use.

    The parameter ``u`` is the curve's own (arclength of a spline, the original's arclength for an
    associated curve, t ∈ [0, 1] of a PH cubic); ``knots`` are its break points, increasing, and each
    interval between two is a *span* (evaluated from its own formula, so a query at a knot belongs to
    the span that starts there).  Angles are radians, curvature is signed (positive turning left).
    :class:`~symspiral.curves.queries.GeometryQueries` gives the shared defaults.  A curve whose
    parameter wraps around has ``closed`` true; a curve without that attribute is open.
    """

    @property
    def knots(self) -> np.ndarray: ...

    @property
    def length(self) -> float: ...

    def position(self, u) -> np.ndarray: ...

    def tangent_angle(self, u) -> np.ndarray: ...

    def curvature(self, u) -> np.ndarray: ...

    def speed(self, u) -> np.ndarray: ...

    def curve_state(self, u) -> tuple: ...

    def draw(self, pen, tol: float, *, extrema: bool = False, pieces=None): ...


@dataclass(frozen=True)
class _Curve:
    """A curve as the searches see it: ``evaluate(u) -> (points, heading, curvature, speed)``
    and the increasing break points (knots) of its parameter."""

    evaluate: Callable
    breaks: np.ndarray
    period: float | None = None  # a closed curve: the parameter wraps around by this much

    @property
    def domain(self) -> tuple:
        return float(self.breaks[0]), float(self.breaks[-1])


def as_curve(curve) -> _Curve:
    """The evaluator (``curve_state``) and break points (``knots``) of any :class:`Curve`."""
    if isinstance(curve, _Curve):
        return curve
    state = getattr(curve, "curve_state", None)
    knots = getattr(curve, "knots", None)
    if state is None or knots is None:
        raise InputError(
            f"geometry and export need a curve (a Spline, an evolute, an involute or offset, a PHCubic or a PH "
            f"quintic: anything with curve_state and knots); got {type(curve).__name__}"
        )
    knots = np.asarray(knots, float)
    period = float(knots[-1] - knots[0]) if bool(getattr(curve, "closed", False)) else None
    return _Curve(state, knots, period)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _sample_params(c: _Curve, samples: int, max_turn: float) -> np.ndarray:
    """Increasing parameters covering the domain: per break interval at least ``samples`` pieces
    and one per ``max_turn`` radians of turning (measured on 9 points per interval)."""
    if samples < 2:
        raise InputError(f"samples must be at least 2, not {samples}")
    if not max_turn > 0:
        raise InputError(f"max_turn must be positive, not {max_turn}")
    b = c.breaks
    lo, w = b[:-1], np.diff(b)
    coarse = lo[:, None] + w[:, None] * (np.arange(9) / 8.0)
    coarse[:, -1] = np.where(w > 0, np.nextafter(b[1:], b[:-1]), b[1:])  # stay on the interval
    th = c.evaluate(coarse.ravel())[1].reshape(coarse.shape)
    turn = np.sum(np.abs(_wrap(np.diff(th, axis=1))), axis=1)
    count = np.clip(np.maximum(samples, np.ceil(turn / max_turn)), samples, 4096).astype(int)
    idx = np.repeat(np.arange(len(lo)), count)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    frac = (np.arange(idx.size) - np.repeat(start, count)) / np.repeat(count, count)
    return np.concatenate([lo[idx] + frac * w[idx], b[-1:]])


# ------------------------------------------------------------------------------------ projection
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
_GOLDEN_STEPS = 40  # shrinks a bracket by 0.618**40 ≈ 4e-9; Newton finishes from there


def _is_local_minimum(evaluate, q: np.ndarray, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each ``u`` is a minimum of the distance to ``q`` over [lo, hi] to first and second
    order: inside, the foot-point condition met to rounding and the distance convex there
    (1 − κ·dn > 0); at an end, the distance growing into the bracket."""
    p, th, k, v = evaluate(u)
    d = q - p
    c, s = np.cos(th), np.sin(th)
    dt = d[:, 0] * c + d[:, 1] * s  # (q − c)·T: the distance falls along +u where positive
    dn = -d[:, 0] * s + d[:, 1] * c
    scale = np.hypot(*d.T) + 1e-300
    at_lo, at_hi = u <= lo, u >= hi
    inside = ~at_lo & ~at_hi & (np.abs(dt) <= 1e-8 * scale + 1e-14 * np.abs(q).max(axis=1)) & (1.0 - k * dn > 0)
    return inside | (at_lo & (dt <= 0)) | (at_hi & (dt >= 0))


def _bracketed_foot(evaluate, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, iterations: int):
    """Nearest point of the curve to each ``q`` (m, 2) over its bracket [lo, hi]: ``(u, distance)``.

    Newton on the foot-point condition alone is not enough: where the point lies beyond the centre of
    curvature (1 − κ·dn < 0) its step runs away from the minimum, and clipped to the bracket it stops
    at an end.  Golden-section search on the squared distance first (no derivative, safe for any
    unimodal distance over the bracket, the ends included), then Newton's steps from there, each kept
    only where it brings the point nearer."""
    a, b = np.asarray(lo, float).copy(), np.asarray(hi, float).copy()

    def dist2(u):
        p = evaluate(u)[0]
        return np.einsum("ij,ij->i", q - p, q - p)

    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = dist2(x1), dist2(x2)
    for _ in range(_GOLDEN_STEPS):
        left = f1 <= f2  # the minimum is in [a, x2]
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        new = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
        fn = dist2(new)
        x2, f2, x1, f1 = (np.where(left, x1, new), np.where(left, f1, fn),
                          np.where(left, new, x2), np.where(left, fn, f2))
    ends = np.stack([lo, hi])
    fe = np.stack([dist2(ends[0]), dist2(ends[1])])
    u = np.where(f1 <= f2, x1, x2)
    f = np.minimum(f1, f2)
    e = np.argmin(fe, axis=0)  # an end of the bracket nearer than the search's point: the end
    take = fe[e, np.arange(len(e))] < f
    u = np.where(take, ends[e, np.arange(len(e))], u)
    f = np.where(take, fe[e, np.arange(len(e))], f)
    un, _ = _newton_project(evaluate, q, u, lo, hi, iterations=iterations)
    fn = dist2(un)
    # at the minimum the distance is flat to rounding: Newton's root, more accurate than the search's
    # point, may be no nearer in doubles; kept when it stays by the search's final bracket
    # (the search resolves u to about √ε of the bracket: Newton may move that far)
    flat = f * (1 + 1e-10) + 4 * np.finfo(float).eps * np.einsum("ij,ij->i", q, q)
    near = (np.abs(un - u) <= 1e-5 * (np.asarray(hi) - np.asarray(lo))) & (fn <= flat)
    better = (fn < f) | near
    return np.where(better, un, u), np.sqrt(np.where(better, fn, f))


def project(curve, q, *, samples: int = 16, max_turn: float = np.pi / 16, iterations: int = 12):
    """Nearest points of a curve to points ``q``: the global nearest, every span checked.

    Parameters
    ----------
    curve : Spline, Evolute, Involute, Offset or PHCubic
    q : array_like, shape (2,) or (m, 2)
    samples, max_turn : int, float
        Sampling of the candidate search (see the module's *Accuracy*).
    iterations : int
        Newton steps on the foot-point condition (q − r(u))·r'(u) = 0 after the golden-section search
        of each candidate's bracket (between the samples either side of it; the curve's ends included).

    Returns
    -------
    u : ndarray, shape (m,) (or a float for one point)
        Parameter of the nearest point (arclength for a spline; in [0, length) on a closed
        spline, whose seam the search crosses).
    distance : ndarray, shape (m,) (or a float)

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> a = np.linspace(0, np.pi, 7)
    >>> sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)], end_tangents=(np.pi / 2, 3 * np.pi / 2))  # half circle
    >>> s, d = sp.project([0.0, 3.0])
    >>> round(float(d), 12), round(float(s), 6)
    (2.0, 1.570796)
    """
    c = as_curve(curve)
    q = np.asarray(q, float)
    single = q.ndim == 1
    q = np.atleast_2d(q)
    if q.shape[-1] != 2 or q.ndim != 2 or not np.all(np.isfinite(q)):
        raise InputError(f"project takes finite points of shape (2,) or (m, 2), got shape {np.shape(q)}")
    u = _sample_params(c, samples, max_turn)
    P = c.evaluate(u)[0]
    gap = np.hypot(*np.diff(P, axis=0).T)
    reach = 1.5 * np.maximum(np.r_[0.0, gap], np.r_[gap, 0.0])  # arc to a neighbour ≤ this
    N = len(u)
    best_u = np.empty(len(q))
    best_d = np.empty(len(q))
    rows = max(1, _BLOCK // N)
    for r0 in range(0, len(q), rows):
        qb = q[r0 : r0 + rows]
        D = np.hypot(qb[:, None, 0] - P[None, :, 0], qb[:, None, 1] - P[None, :, 1])
        # a closed curve: the samples at 0 and at its length are one point, neighbours across the seam
        edge_l = D[:, N - 2 : N - 1] if c.period else np.full((len(qb), 1), np.inf)
        edge_r = D[:, 1:2] if c.period else np.full((len(qb), 1), np.inf)
        left = np.concatenate([edge_l, D[:, :-1]], axis=1)
        right = np.concatenate([D[:, 1:], edge_r], axis=1)
        dmin = D.min(axis=1, keepdims=True)
        cand = (D <= left) & (D <= right) & (D - reach[None] <= dmin)
        qi, j = np.nonzero(cand)
        lo = u[np.maximum(j - 1, 0)]
        hi = u[np.minimum(j + 1, N - 1)]
        if c.period:  # the search brackets reach across the seam (the evaluation wraps)
            lo = np.where(j == 0, u[N - 2] - c.period, lo)
            hi = np.where(j == N - 1, c.period + u[1], hi)
        uu, dd = _newton_project(c.evaluate, qb[qi], u[j], lo, hi, iterations=iterations)
        odd = ~_is_local_minimum(c.evaluate, qb[qi], uu, lo, hi)
        if odd.any():  # Newton ran off (beyond a centre of curvature, or to a bracket end): search instead
            uu[odd], dd[odd] = _bracketed_foot(c.evaluate, qb[qi][odd], lo[odd], hi[odd], iterations)
        worse = ~(dd <= D[qi, j])  # never worse than the sample it started from
        uu = np.where(worse, u[j], uu)
        dd = np.where(worse, D[qi, j], dd)
        order = np.lexsort((dd, qi))
        first = order[np.r_[True, qi[order][1:] != qi[order][:-1]]]
        best_u[r0 + qi[first]] = uu[first]
        best_d[r0 + qi[first]] = dd[first]
    if c.period:  # one parameter per point of a closed curve: [0, length)
        best_u = np.mod(best_u, c.period)
        best_u = np.where(best_u >= c.period, 0.0, best_u)
    if single:
        return float(best_u[0]), float(best_d[0])
    return best_u, best_d


# ---------------------------------------------------------------------------------- bounding box
def _bisect_sign(fun, lo, hi, flo, steps: int = 52):
    """Vectorized bisection for a sign change of ``fun`` on [lo, hi] (``flo`` = fun(lo))."""
    lo, hi, flo = lo.copy(), hi.copy(), flo.copy()
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        fm = fun(mid)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
        if np.all(hi - lo <= 4e-16 * np.maximum(1.0, np.abs(hi))):
            break
    return 0.5 * (lo + hi)


def _velocity(c: _Curve, u):
    _, th, _, v = c.evaluate(u)
    return np.stack([v * np.cos(th), v * np.sin(th)], axis=-1)


def bounding_box(curve, *, samples: int = 16, max_turn: float = np.pi / 16) -> tuple:
    """``(xmin, ymin, xmax, ymax)`` of a curve, exact: the extrema of x and y on each span.

    The extrema are the ends and the points where a velocity component changes sign (the tangent
    is vertical or horizontal; a cusp counts), bracketed by the samples and bisected to round-off.

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> a = np.linspace(0, np.pi, 7)
    >>> box = ss.interpolate(np.c_[np.cos(a), np.sin(a)], end_tangents=(np.pi / 2, 3 * np.pi / 2)).bounding_box()
    >>> [round(float(v), 9) for v in box]
    [-1.0, 0.0, 1.0, 1.0]
    """
    c = as_curve(curve)
    u = _sample_params(c, samples, max_turn)
    P = c.evaluate(u)[0]
    xs, ys = [P[:, 0]], [P[:, 1]]
    for axis, out in ((0, xs), (1, ys)):
        r = axis_extrema(c, axis, samples=samples, max_turn=max_turn, _u=u)
        if len(r):
            out.append(c.evaluate(r)[0][:, axis])
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    return float(x.min()), float(y.min()), float(x.max()), float(y.max())


def axis_extrema(curve, axis: int, *, samples: int = 16, max_turn: float = np.pi / 16, _u=None) -> np.ndarray:
    """Parameters, increasing, where the velocity's component ``axis`` (0: x, 1: y) changes sign: the
    extrema of that coordinate inside the curve (a vertical or horizontal tangent), bisected to round-off
    from the samples of the module's *Accuracy* note."""
    c = as_curve(curve)
    u = _sample_params(c, samples, max_turn) if _u is None else _u
    f = _velocity(c, u)[:, axis]
    j = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if not len(j):
        return np.zeros(0)
    return _bisect_sign(lambda t: _velocity(c, t)[:, axis], u[j], u[j + 1], f[j])


# --------------------------------------------------------------------------- span-wise operations
def _require_spline(curve, what: str):
    from symspiral.core.spline import Spline

    if not isinstance(curve, Spline):
        raise InputError(f"{what} works on a Spline (or an evolute); got {type(curve).__name__}")


def _span_states(sp, i, t):
    """Canonical kernel outputs of spans ``i`` at fractions ``t`` (arrays), grouped per family."""
    from symspiral.codegen.kernels import kernel_groups

    i = np.asarray(i, int)
    t = np.broadcast_to(np.asarray(t, float), i.shape)
    a, b = sp.span_end_values()
    groups, group = kernel_groups(sp.families)  # the kernels the spline evaluates with (compiled where built)
    gi = group[i]
    out = {k: np.empty(i.shape) for k in ("x", "y", "heading", "radius", "curvature")}
    for g, (kern, values) in enumerate(groups):
        sel = gi == g
        if not np.any(sel):
            continue
        j = i[sel]
        res = kern.curve(t[sel], a[j], b[j], sp.ds[j], *(() if values is None else values[:, j]))
        for k in out:
            out[k][sel] = res[k]
    return out


def _end_values(sp):
    """Per-span end radii and curvatures ``(rho_a, rho_b, kappa_a, kappa_b)``."""
    ia, ib = sp.layout.span_radii()
    rho = np.asarray(sp.rho, float)
    with np.errstate(divide="ignore"):
        kap = np.asarray(sp.kappa, float) if sp.kappa is not None else safe_curvature(rho)
    return rho[ia], rho[ib], kap[ia], kap[ib]


class _Spans:
    """A spline as per-span data, for exact cutting, reordering and mapping: start points, start
    and end headings, arclengths, families, end radii and curvatures, and per point the radius
    multiplicity, tangent multiplicity (2 at a corner) and whether it is a free point."""

    def __init__(self, p, ta, te, ds, fam, ra, rb, ka, kb, mult, tm, free, line, closed=False):
        self.p, self.ta, self.te, self.ds = np.asarray(p, float), np.asarray(ta, float), np.asarray(te, float), \
            np.asarray(ds, float)
        self.fam = tuple(fam)
        self.ra, self.rb, self.ka, self.kb = (np.asarray(v, float) for v in (ra, rb, ka, kb))
        self.mult, self.tm = np.asarray(mult, int), np.asarray(tm, int)
        self.free, self.line = np.asarray(free, bool), np.asarray(line, bool)
        self.closed = bool(closed)

    @property
    def n(self) -> int:
        return len(self.ds)

    @classmethod
    def of(cls, sp) -> "_Spans":
        n = sp.n_spans
        ra, rb, ka, kb = _end_values(sp)
        ta = np.asarray(sp.span_thetas()[0], float)
        te = ta + _span_states(sp, np.arange(n), np.ones(n))["heading"]  # heading arriving at each span's end
        tm = np.asarray(sp.tangent_multiplicity or (1,) * (n + 1), int)
        free = np.zeros(n + 1, bool)
        free[list(sp.free_points)] = True
        line = np.zeros(n, bool)
        line[list(sp.lines)] = True
        out = cls(sp.points, ta, te, sp.ds, sp.families, ra, rb, ka, kb, sp.multiplicity, tm, free, line,
                  sp.closed)
        out.seam = sp.seam if sp.closed else None
        return out

    def cut(self, sp, i: int, t: float) -> "_Spans":
        """Span ``i`` cut at fraction ``t`` (0 < t < 1) into two spans of its family (a simple knot)."""
        st = _span_states(sp, np.array([i]), np.array([t]))
        c, sn = np.cos(self.ta[i]), np.sin(self.ta[i])
        pt = self.p[i] + np.array([c * st["x"][0] - sn * st["y"][0], sn * st["x"][0] + c * st["y"][0]])
        th = self.ta[i] + st["heading"][0]
        rc, kc = st["radius"][0], st["curvature"][0]
        L = self.ds[i]
        out = _Spans(np.insert(self.p, i + 1, pt, axis=0), np.insert(self.ta, i + 1, th), np.insert(self.te, i, th),
                     np.r_[self.ds[:i], t * L, (1 - t) * L, self.ds[i + 1:]],
                     self.fam[:i] + _mapped((self.fam[i],) * 2, "restrict", np.array([0.0, t]), np.array([t, 1.0]))
                     + self.fam[i + 1:], np.insert(self.ra, i + 1, rc), np.insert(self.rb, i, rc),
                     np.insert(self.ka, i + 1, kc), np.insert(self.kb, i, kc), np.insert(self.mult, i + 1, 1),
                     np.insert(self.tm, i + 1, 1), np.insert(self.free, i + 1, False),
                     np.insert(self.line, i, self.line[i]), self.closed)
        out.seam = getattr(self, "seam", None)
        return out

    def take(self, a: int, b: int) -> "_Spans":
        """Spans a … b−1 as an open curve."""
        mult, tm = self.mult[a : b + 1].copy(), self.tm[a : b + 1].copy()
        mult[[0, -1]] = tm[[0, -1]] = 1
        free = self.free[a : b + 1].copy()
        free[[0, -1]] = False
        return _Spans(self.p[a : b + 1], self.ta[a:b], self.te[a:b], self.ds[a:b], self.fam[a:b], self.ra[a:b],
                      self.rb[a:b], self.ka[a:b], self.kb[a:b], mult, tm, free, self.line[a:b])

    def rotated(self, k: int) -> "_Spans":
        """A closed curve opened at point ``k``: spans k … n−1, then 0 … k−1 (headings continued
        by the turning of the contour), joined at the seam as the seam was."""
        n = self.n
        if k % n == 0:
            return self.take(0, n)
        order = np.r_[np.arange(k, n), np.arange(k)]
        turn = 2 * np.pi * np.round((self.te[n - 1] - self.ta[0]) / (2 * np.pi))
        shift = np.where(order < k, turn, 0.0)
        seam = getattr(self, "seam", "g2")
        mult = np.r_[1, self.mult[k + 1 : n], 2 if seam in ("g1", "corner") else 1, self.mult[1:k], 1]
        tm = np.r_[1, self.tm[k + 1 : n], 2 if seam == "corner" else 1, self.tm[1:k], 1]
        free = np.r_[False, self.free[k + 1 : n], False, self.free[1:k], False]
        p = np.vstack([self.p[k:n], self.p[:k], self.p[k : k + 1]])
        return _Spans(p, self.ta[order] + shift, self.te[order] + shift, self.ds[order],
                      tuple(self.fam[j] for j in order), self.ra[order], self.rb[order], self.ka[order],
                      self.kb[order], mult, tm, free, self.line[order])

    def reversed(self) -> "_Spans":
        out = _Spans(self.p[::-1], self.te[::-1] + np.pi, self.ta[::-1] + np.pi, self.ds[::-1],
                     _mapped(self.fam[::-1], "reverse"),
                     -self.rb[::-1], -self.ra[::-1], -self.kb[::-1], -self.ka[::-1], self.mult[::-1], self.tm[::-1],
                     self.free[::-1], self.line[::-1], self.closed)
        out.seam = getattr(self, "seam", None)
        return out

    def theta(self) -> np.ndarray:
        """The Spline's tangent angles: one per point, two (arriving, leaving) at a corner."""
        n = self.n
        corner = self.tm[1:n] == 2  # inner points with two angles
        at = np.arange(n) + np.concatenate([[0], np.cumsum(corner)])  # where each span's start angle goes
        out = np.empty(n + 1 + int(corner.sum()))
        out[at] = self.ta
        out[at[1:][corner] - 1] = self.te[:-1][corner]  # the angle arriving at a corner
        out[-1] = self.te[-1]
        return out

    def spline(self, template):
        """A plain :class:`Spline` (no solve record: it was not solved)."""
        from symspiral.core.constraints import Layout
        from symspiral.core.spline import Spline
        from symspiral.families import curvature_mask

        mult = tuple(int(m) for m in self.mult)
        lay = Layout(mult)
        ia, ib = lay.span_radii()
        rho = np.empty(lay.K + 1)
        kap = np.empty(lay.K + 1)
        rho[ib], kap[ib] = self.rb, self.kb
        rho[ia], kap[ia] = self.ra, self.ka  # at a single knot the span leaving it wins (equal to round-off)
        keep_kappa = template.kappa is not None or bool(np.any(curvature_mask(self.fam)))
        tm = tuple(int(t) for t in self.tm)
        p = self.p.copy()
        if self.closed:
            p[-1] = p[0]
        return Spline(points=p, rho=rho, ds=self.ds.copy(), theta=self.theta(), multiplicity=mult,
                      families=self.fam, kappa=kap if keep_kappa else None,
                      free_points=tuple(int(i) for i in np.flatnonzero(self.free)),
                      tangent_multiplicity=tm if any(t == 2 for t in tm) else (), closed=self.closed,
                      lines=tuple(int(i) for i in np.flatnonzero(self.line)))


@functools.lru_cache(maxsize=None)
def _family_properties(key: str) -> dict:
    """Whether family ``key`` is closed under subdivision, reversal, mirroring and scaling,
    checked on its profile at a few spans (relative 1e-9)."""
    from symspiral.codegen.kernels import family_kernels
    from symspiral.families import get_family

    fam = get_family(key)
    kern = family_kernels(key)
    pick = "radius" if fam.end_values == "radius" else "curvature"

    def prof(t, a, b):
        return kern.curve(np.asarray(t, float), np.asarray(a, float), np.asarray(b, float), np.ones_like(t))[pick]

    t = np.array([0.13, 0.37, 0.61, 0.88])
    spans = [(1.0, 2.7), (3.1, 1.4), (-1.2, -2.2)]
    if pick == "curvature":
        spans.append((0.8, -1.3))

    def close(x, y):
        return bool(np.all(np.abs(x - y) <= 1e-9 * (np.abs(x) + np.abs(y) + 1e-300)))

    ok = dict(split=True, reverse=True, mirror=True, scale=True)
    for a, b in spans:
        a_ = np.full_like(t, a)
        b_ = np.full_like(t, b)
        tau = 0.4
        c = prof(np.full_like(t, tau), a_, b_)
        ok["split"] &= close(prof(tau * t, a_, b_), prof(t, a_, c)) and close(
            prof(tau + (1 - tau) * t, a_, b_), prof(t, c, b_))
        ok["reverse"] &= close(prof(1 - t, a_, b_), prof(t, b_, a_))
        ok["mirror"] &= close(prof(t, -a_, -b_), -prof(t, a_, b_))
        lam = 2.5 if pick == "radius" else 0.4
        ok["scale"] &= close(prof(t, lam * a_, lam * b_), lam * prof(t, a_, b_))
    return ok


_PROPERTY = {"split": "closed under subdivision", "reverse": "symmetric under reversal",
             "mirror": "odd in its end values", "scale": "homogeneous in its end values"}


_MAP_OF = {"split": "restrict", "reverse": "reverse", "mirror": "scale", "scale": "scale"}


def _span_declaration(base: str):
    """The registered declaration named ``base`` if it has span parameters, else None."""
    from symspiral.families import get_family

    try:
        fam = get_family(base)
    except InputError:  # e.g. "lac" without its parameter: not a declaration with span parameters
        return None
    return fam if fam.span_params and fam.span_values is None else None


@functools.lru_cache(maxsize=None)
def _map_properties(fam) -> dict:
    """Whether the span-parameter family ``fam`` (a declaration) declares each map of
    :class:`~symspiral.families.base.SpanMaps` and the map holds: the mapped member's profile equals the
    transformed profile (relative 1e-9) at a few spans and span values."""
    from symspiral.codegen.kernels import family_kernels

    maps = fam.span_maps
    kern = family_kernels(fam, "auto")
    curv = fam.end_values == "curvature"
    pick = "curvature" if curv else "radius"
    spans = [(1.0, 2.7), (3.1, 1.4), (-1.2, -2.2)] + ([(0.8, -1.3)] if curv else [])
    t = np.tile([0.13, 0.37, 0.61, 0.88], len(spans))
    a = np.repeat([x for x, _ in spans], 4)
    b = np.repeat([y for _, y in spans], 4)
    m = len(fam.span_params)
    # span values in no relation to one another (a map right only on some relation must fail)
    vals = tuple(np.repeat(np.random.default_rng(8 + k).uniform(-1.5, 1.5, len(spans)), 4) for k in range(m))

    def prof(tt, aa, bb, vv):
        return kern.curve(np.asarray(tt, float), aa, bb, np.ones_like(t), *vv)[pick]

    def close(x, y):
        return bool(np.all(np.abs(x - y) <= 1e-9 * (np.abs(x) + np.abs(y) + 1e-300)))

    def holds(check):
        try:
            with np.errstate(all="ignore"):
                return check()
        except (ArithmeticError, ValueError, TypeError):
            return False

    ok = dict(split=False, reverse=False, mirror=False, scale=False)
    if maps is None:
        return ok
    if maps.reverse is not None:
        ok["reverse"] = holds(lambda: close(prof(t, -b, -a, maps.reverse(vals)), -prof(1 - t, a, b, vals)))
    if maps.restrict is not None:
        t0, t1 = 0.25, 0.7
        ka, kb = prof(np.full_like(t, t0), a, b, vals), prof(np.full_like(t, t1), a, b, vals)
        ok["split"] = holds(lambda: close(prof(t, ka, kb, maps.restrict(t0, t1, vals)),
                                          prof(t0 + (t1 - t0) * t, a, b, vals)))
    if maps.scale is not None:
        for prop, c in (("scale", 2.5), ("mirror", -0.4)):
            aa, bb = (a / c, b / c) if curv else (c * a, c * b)
            want = prof(t, a, b, vals)
            ok[prop] = holds(lambda: close(prof(t, aa, bb, maps.scale(c, vals)), want / c if curv else c * want))
    return ok


def _require(sp, prop: str, what: str, members: bool = True):
    """Refuse ``what`` unless every family of ``sp`` has property ``prop`` (members of a family with span
    parameters: its declared map for it; ``members=False`` skips them)."""
    plain = []
    bases = {}
    for key in dict.fromkeys(sp.families):
        base, colon, _ = key.partition(":")
        if colon and base not in bases:
            bases[base] = _span_declaration(base)
        if colon and bases[base] is not None:
            continue
        plain.append(key)
    for base, decl in bases.items():
        if decl is None or not members or _map_properties(decl)[prop]:
            continue
        op = _MAP_OF[prop]
        have = decl.span_maps is not None and getattr(decl.span_maps, op) is not None
        raise InputError(f"{what} is not exact for family {base!r}: "
                         + (f"its declared {op} map of the span parameters ({', '.join(decl.span_params)}) does "
                            f"not reproduce its profile" if have else
                            f"it declares no {op} map of its span parameters ({', '.join(decl.span_params)}; "
                            f"SpanMaps, docs/families.md)")
                         + "; sample the curve (spline.sample()) instead")
    for key in plain:
        if not _family_properties(key)[prop]:
            raise InputError(f"{what} is not exact for family {key!r}: its curvature profile is not "
                             f"{_PROPERTY[prop]}; sample the curve (spline.sample()) instead")


def _mapped(keys, op: str, *args) -> tuple:
    """``keys`` (one family key per span) with each span-parameter member's values mapped by its
    declaration's ``op`` map (:class:`~symspiral.families.base.SpanMaps`), ``args`` before the values
    (numbers, or arrays with one entry per span); other keys unchanged."""
    from symspiral.codegen.kernels import kernel_groups

    keys = tuple(keys)
    groups, group = kernel_groups(keys)
    if all(v is None for _, v in groups):
        return keys
    out = np.array(keys, dtype=object)
    for g, (kern, values) in enumerate(groups):
        if values is None:
            continue
        j = np.flatnonzero(group == g)
        # the registered declaration, the one _require checked (a same-profile declaration again may have
        # replaced the maps of the one these kernels were built for)
        decl = _span_declaration(kern.family.base.key) or kern.family.base
        fn = getattr(decl.span_maps, op)
        sub = tuple(np.asarray(x, float)[j] if np.ndim(x) else x for x in args)
        new = np.vstack([np.broadcast_to(np.asarray(v, float), j.shape) for v in fn(*sub, tuple(values[:, j]))])
        out[j] = decl.member_keys(new)
    return tuple(out.tolist())


def _spans_at(sp, s):
    """The span index and fraction of arclength ``s`` (a knot counts as the start of its span)."""
    i, t = sp._locate(np.asarray([s], float))
    return int(i[0]), float(t[0])


def split(spline, s: float):
    """The spline cut at arclength ``s``, exactly.

    The span holding ``s`` becomes two spans of its family, with the end value there given by the
    family's profile (log spiral: ρ linear; clothoid: κ linear; log-aesthetic: ρ^α linear).  At a
    knot the cut is at that knot.  Corners, double knots and straight spans keep their type.  The
    pieces carry no solve record.

    An open spline is cut into two; a **closed** spline is opened at ``s`` into one open spline
    that starts and ends there, its old seam (point 0) an inner point of the seam's type.

    Returns
    -------
    (Spline, Spline) or Spline
        Open: ``first.position(u) == spline.position(u)`` and ``second.position(u) == spline.position(s + u)``.
        Closed (``0 <= s < length``): ``opened.position(u) == spline.position(s + u)`` for u in [0, length].
    """
    _require_spline(spline, "split")
    s = float(s)
    L = spline.length
    sp = spline
    if sp.closed:
        if not (0.0 <= s < L):
            raise InputError(f"split of a closed spline at s = {s!r}: give an arclength in [0, {L:.6g})")
    elif not (0.0 < s < L):
        raise InputError(f"split at s = {s!r}: give an arclength strictly between 0 and the length {L:.6g}")
    knots = sp.s
    spans = _Spans.of(sp)
    j = int(np.argmin(np.abs(knots - s)))
    n = sp.n_spans
    if abs(knots[j] - s) <= 1e-13 * L and (0 < j < n or (sp.closed and j == 0)):  # at a knot: no new span
        k = j
    else:
        _require(sp, "split", "split")
        i, t = _spans_at(sp, s)
        spans = spans.cut(sp, i, t)
        k = i + 1
    if sp.closed:
        return spans.rotated(k).spline(sp)
    return spans.take(0, k).spline(sp), spans.take(k, spans.n).spline(sp)


def reverse(spline):
    """The same curve run backwards, exactly: ``r.position(L - s) == spline.position(s)``.

    Span i becomes span n−1−i of the same family with end values (−b, −a): the radius (curvature)
    changes sign because a left turn becomes a right turn.  Headings are θ + π.  Corners, double
    knots, straight spans and ``closed`` are kept (a closed contour keeps its seam at point 0).
    """
    _require_spline(spline, "reverse")
    sp = spline
    _require(sp, "reverse", "reverse")
    _require(sp, "mirror", "reverse", members=False)  # a declared reverse map flips the curvature itself
    return _Spans.of(sp).reversed().spline(sp)



def _similarity(matrix):
    M = np.asarray(matrix, float)
    if M.shape not in ((2, 3), (3, 3)):
        raise InputError(f"transformed takes a 2x3 or 3x3 affine matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise InputError("the transformation matrix has a non-finite entry")
    if M.shape == (3, 3) and not np.allclose(M[2], [0.0, 0.0, 1.0], rtol=0, atol=1e-12):
        raise InputError(f"the 3x3 matrix is not affine: its last row is {M[2].tolist()}, not [0, 0, 1]")
    A, t = M[:2, :2], M[:2, 2]
    G = A.T @ A
    lam2 = 0.5 * np.trace(G)
    if not lam2 > 0:
        raise InputError("the transformation matrix is singular (it maps the plane to a line or a point)")
    if np.max(np.abs(G - lam2 * np.eye(2))) > 1e-9 * lam2:
        raise InputError(
            "transformed is exact only for similarity transforms (rotation, reflection, uniform scaling, "
            "translation): this matrix shears or scales unevenly, which maps no spiral family onto itself; "
            "sample the curve (spline.sample()) and transform the points instead")
    det = float(np.linalg.det(A))
    return A, t, float(np.sqrt(lam2)), det < 0


def transformed(spline, matrix):
    """The spline mapped by a similarity (a 2×3 or 3×3 affine matrix), exactly.

    A similarity scales lengths by λ and maps log spirals, clothoids and log-aesthetic curves onto
    themselves: arclengths and radii scale by λ, curvatures by 1/λ; a reflection reverses the sign of
    the curvature and maps headings θ to φ − θ.  Any other affine map raises :class:`InputError`.
    Corners, straight spans and ``closed`` are kept.
    """
    _require_spline(spline, "transformed")
    sp = spline
    A, t, lam, mirror = _similarity(matrix)
    _require(sp, "scale", "transformed")
    if mirror:
        _require(sp, "mirror", "a reflection")
    g = _Spans.of(sp)
    sign = -1.0 if mirror else 1.0
    if mirror:
        phi = np.arctan2(A[1, 0], A[0, 0])  # A = λ R(φ) diag(1, −1)
        ta, te = phi - g.ta, phi - g.te
    else:
        rot = np.arctan2(A[1, 0], A[0, 0])
        ta, te = g.ta + rot, g.te + rot
    out = _Spans(sp.points @ A.T + t, ta, te, lam * g.ds, _mapped(g.fam, "scale", sign * lam),
                 sign * lam * g.ra, sign * lam * g.rb,
                 sign * g.ka / lam, sign * g.kb / lam, g.mult, g.tm, g.free, g.line, g.closed)
    return out.spline(sp)



# ------------------------------------------------------------------------------------ derivatives
@functools.lru_cache(maxsize=None)
def _curvature_rate_kernel(key: str):
    """dκ/ds and d²κ/ds² on a canonical span, ``(t, a, b, L) -> {"dk", "ddk"}``: sympy's derivatives of the
    declared profile (s = L t)."""
    import sympy

    from symspiral.codegen.bundle import make_bundle
    from symspiral.symbolic import derive

    d = derive(key)
    S = d.symbols
    t, L = S["t"], S["L"]
    dk = sympy.diff(d.curvature, t) / L
    ddk = sympy.diff(d.curvature, t, 2) / L**2
    return make_bundle((t, S["a"], S["b"], L), {"dk": dk, "ddk": ddk}, "numpy", name="dkappa")


def _spline_jet(spline, s: np.ndarray, kmax: int) -> list:
    """[r', r'', ...] up to order ``kmax`` (at most 4) of a spline at arclengths ``s`` (flat), each (m, 2)."""
    _, _, th, _, k = spline._eval(s, with_curvature=True)
    T = np.stack([np.cos(th), np.sin(th)], axis=-1)
    N = np.stack([-np.sin(th), np.cos(th)], axis=-1)
    out = [T, k[:, None] * N]
    if kmax >= 3:
        i, t = spline._locate(s)
        a, b = spline.span_end_values()
        fams = np.asarray(spline.families, dtype=object)[i]
        dk = np.empty(len(s))
        ddk = np.empty(len(s))
        for name in dict.fromkeys(fams.tolist()):
            sel = fams == name
            j = i[sel]
            res = _curvature_rate_kernel(name)(t[sel], a[j], b[j], spline.ds[j])
            dk[sel] = np.broadcast_to(res["dk"], j.shape)
            ddk[sel] = np.broadcast_to(res["ddk"], j.shape)
        out.append(dk[:, None] * N - (k * k)[:, None] * T)  # r(3) = κ'N − κ²T
        out.append((ddk - k**3)[:, None] * N - (3 * k * dk)[:, None] * T)  # r(4) = (κ'' − κ³)N − 3κκ'T
    return out[:kmax]


def derivative(curve, s, order: int = 1) -> np.ndarray:
    """Derivative of order 1, 2 or 3 of a curve's position with respect to its parameter, shape ``s.shape + (2,)``.

    Spline (arclength s): r' = T, r'' = κN, r(3) = κ'N − κ²T (Frenet), κ' from sympy's derivative of the
    family's profile.  Offset r + wN (parameter: the original's s): r(k) + w J r(k+1), J the quarter turn;
    involute r + (c − s)T: (1 − k) r(k) + (c − s) r(k+1).  PHCubic (parameter t): the derivatives of its
    Bézier form.
    """
    from symspiral.core.spline import Spline

    if order not in (1, 2, 3) or isinstance(order, bool):
        raise InputError(f"derivative order must be 1, 2 or 3, not {order!r}")
    s = np.asarray(s, float)
    shape = s.shape
    u = s.ravel()
    if isinstance(curve, Spline):
        out = _spline_jet(curve, u, order)[order - 1]
    elif hasattr(curve, "spline") and hasattr(curve, "w"):  # Offset
        jet = _spline_jet(curve.spline, u, order + 1)
        nxt = jet[order]
        out = jet[order - 1] + curve.w * np.stack([-nxt[:, 1], nxt[:, 0]], axis=-1)
    elif hasattr(curve, "spline") and hasattr(curve, "c"):  # Involute
        jet = _spline_jet(curve.spline, u, order + 1)
        out = (1 - order) * jet[order - 1] + (curve.c - u)[:, None] * jet[order]
    elif hasattr(curve, "control_points") and hasattr(curve, "hodograph") and \
            np.ndim(curve.control_points) == 2:  # a PH cubic or quintic: one Bézier curve of degree d
        from math import factorial

        from symspiral.curves.bernstein import bernstein_eval

        P = np.asarray(curve.control_points, float)
        deg = len(P) - 1
        D = np.diff(P, n=order, axis=0) * (factorial(deg) / factorial(max(deg - order, 0)))  # d!/(d − k)!
        out = np.asarray(bernstein_eval(D, u), float).reshape(-1, 2)
    else:
        raise InputError(f"derivative needs a Spline, an involute or offset, or a PHCubic; got {type(curve).__name__}")
    return out.reshape(shape + (2,))


# ---------------------------------------------------------------------------------- intersections
@dataclass(frozen=True)
class Line:
    """The infinite straight line ``point + t · direction``."""

    point: tuple
    direction: tuple

    def __post_init__(self):
        p = np.asarray(self.point, float)
        d = np.asarray(self.direction, float)
        if p.shape != (2,) or d.shape != (2,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(d))):
            raise InputError("Line takes a point (x, y) and a direction (dx, dy) of finite numbers")
        if not np.hypot(*d) > 0:
            raise InputError("Line direction is zero: give a nonzero (dx, dy)")

    @classmethod
    def through(cls, p0, p1) -> "Line":
        """The line through two points (t = 0 at ``p0``, t = 1 at ``p1``)."""
        p0 = np.asarray(p0, float)
        return cls(tuple(p0), tuple(np.asarray(p1, float) - p0))


@dataclass(frozen=True)
class Intersections:
    """Where two curves (or a curve and a line) meet, sorted along the first curve.

    Attributes
    ----------
    s : ndarray, shape (k,)
        Parameter on the first curve (arclength for a spline).
    t : ndarray, shape (k,)
        Parameter on the other curve, or along the line (``point + t · direction``).
    points : ndarray, shape (k, 2)
    angle : ndarray, shape (k,)
        Angle between the tangents, in [0, π/2].
    tangent : ndarray of bool, shape (k,)
        The curves touch there (angle below ``angle_tol``): a tangency, crossing or not.
    """

    s: np.ndarray
    t: np.ndarray
    points: np.ndarray
    angle: np.ndarray
    tangent: np.ndarray

    def __len__(self) -> int:
        return len(self.s)


def _pack(s, t, pts, ang, angle_tol, dedupe, ds_tol=np.inf, dt_tol=np.inf):
    """Sorted along the first curve, with the copies of one meeting (found from neighbouring pieces:
    close in both parameters and in space) kept once."""
    order = np.lexsort((t, s))
    s, t, pts, ang = s[order], t[order], pts[order], ang[order]
    same = ((np.abs(np.diff(s)) <= ds_tol) & (np.abs(np.diff(t)) <= dt_tol)
            & (np.hypot(*np.diff(pts, axis=0).T) <= dedupe))
    keep = np.r_[True, ~same]
    s, t, pts, ang = s[keep], t[keep], pts[keep], ang[keep]
    return Intersections(s, t, pts.reshape(-1, 2), ang, ang <= angle_tol)


def _tangent_angle_between(th1, th2):
    d = np.abs(_wrap(np.asarray(th1) - np.asarray(th2)))
    return np.minimum(d, np.pi - d)


def _scale_of(P):
    return float(max(np.ptp(P[:, 0]), np.ptp(P[:, 1]), np.max(np.abs(P)), 1e-300))


def _line_intersections(c: _Curve, line: Line, samples, max_turn, tol, angle_tol):
    p = np.asarray(line.point, float)
    d = np.asarray(line.direction, float)
    dh = d / np.hypot(*d)
    u = _sample_params(c, samples, max_turn)
    P, th, _, v = c.evaluate(u)
    scale = _scale_of(np.vstack([P, p]))

    def g(uu):
        Q = c.evaluate(uu)[0]
        return dh[0] * (Q[:, 1] - p[1]) - dh[1] * (Q[:, 0] - p[0])

    def gp(uu):
        _, t_, _, v_ = c.evaluate(uu)
        return v_ * (dh[0] * np.sin(t_) - dh[1] * np.cos(t_))

    f = dh[0] * (P[:, 1] - p[1]) - dh[1] * (P[:, 0] - p[0])
    fp = v * (dh[0] * np.sin(th) - dh[1] * np.cos(th))
    ends = np.array([u[0], u[-1]])
    roots = [u[f == 0.0], ends[np.abs(f[[0, -1]]) <= tol * scale]]  # on the line at an end
    j = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if len(j):
        roots.append(_bisect_sign(g, u[j], u[j + 1], f[j]))
    # touching points: extrema of the signed distance that reach zero
    j = np.flatnonzero(np.sign(fp[:-1]) * np.sign(fp[1:]) < 0)
    if len(j):
        r = _bisect_sign(gp, u[j], u[j + 1], fp[j])
        roots.append(r[np.abs(g(r)) <= tol * scale])
    r = np.concatenate(roots)
    if len(r) == 0:
        e = np.zeros(0)
        return Intersections(e, e, np.zeros((0, 2)), e, np.zeros(0, bool))
    Q, th_r, _, _ = c.evaluate(r)
    tl = (Q - p) @ d / (d @ d)
    ang = _tangent_angle_between(th_r, np.arctan2(d[1], d[0]))
    return _pack(r, tl, Q, ang, angle_tol, 1e-9 * scale, 1e-9 * (c.domain[1] - c.domain[0]))


def _pieces(c: _Curve, samples, max_turn):
    u = _sample_params(c, samples, max_turn)
    P, th, _, _ = c.evaluate(u)
    chord = np.hypot(*np.diff(P, axis=0).T)
    turn = np.abs(_wrap(np.diff(th)))
    pad = chord * (0.5 * np.minimum(turn, np.pi) + 0.1)
    lo = np.minimum(P[:-1], P[1:]) - pad[:, None]
    hi = np.maximum(P[:-1], P[1:]) + pad[:, None]
    return u, P, lo, hi


def _overlaps(lo1, hi1, lo2, hi2, g: int = 16):
    """Index pairs of overlapping boxes, through groups of ``g`` boxes first (two-level subdivision)."""
    def groups(lo, hi):
        starts = np.arange(0, len(lo), g)
        return starts, np.minimum.reduceat(lo, starts, axis=0), np.maximum.reduceat(hi, starts, axis=0)

    s1, glo1, ghi1 = groups(lo1, hi1)
    s2, glo2, ghi2 = groups(lo2, hi2)
    A, B = np.nonzero(np.all((glo1[:, None] <= ghi2[None]) & (glo2[None] <= ghi1[:, None]), axis=-1))
    ar = np.arange(g)
    i = np.minimum(s1[A][:, None, None] + ar[None, :, None], len(lo1) - 1)  # (hits, g, 1)
    j = np.minimum(s2[B][:, None, None] + ar[None, None, :], len(lo2) - 1)  # (hits, 1, g)
    valid = (s1[A][:, None, None] + ar[None, :, None] < len(lo1)) & (s2[B][:, None, None] + ar[None, None, :] < len(lo2))
    ok = valid & np.all((lo1[i] <= hi2[j]) & (lo2[j] <= hi1[i]), axis=-1)
    h, a, b = np.nonzero(ok)
    return i[h, a, 0], j[h, 0, b]


def _curve_intersections(c1: _Curve, c2: _Curve, samples, max_turn, tol, angle_tol, iterations=40):
    u1, P1, lo1, hi1 = _pieces(c1, samples, max_turn)
    u2, P2, lo2, hi2 = _pieces(c2, samples, max_turn)
    scale = _scale_of(np.vstack([P1, P2]))
    I, J = _overlaps(lo1, hi1, lo2, hi2)
    e = np.zeros(0)
    empty = Intersections(e, e, np.zeros((0, 2)), e, np.zeros(0, bool))
    if len(I) == 0:
        return empty
    # start: where the two chords' lines cross, clipped to the chords
    a0, a1 = P1[I], P1[I + 1]
    b0, b1 = P2[J], P2[J + 1]
    da, db, w = a1 - a0, b1 - b0, b0 - a0
    den = da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]
    safe = np.where(np.abs(den) > 1e-300, den, 1.0)
    alpha = np.where(np.abs(den) > 1e-300, (w[:, 0] * db[:, 1] - w[:, 1] * db[:, 0]) / safe, 0.5)
    beta = np.where(np.abs(den) > 1e-300, (w[:, 0] * da[:, 1] - w[:, 1] * da[:, 0]) / safe, 0.5)
    alpha, beta = np.clip(alpha, 0, 1), np.clip(beta, 0, 1)
    # Newton on a(u) - b(v) = 0 (Levenberg–Marquardt damping: tangencies make J singular)
    lo_u, hi_u = u1[np.maximum(I - 1, 0)], u1[np.minimum(I + 2, len(u1) - 1)]
    lo_v, hi_v = u2[np.maximum(J - 1, 0)], u2[np.minimum(J + 2, len(u2) - 1)]
    uu = u1[I] + alpha * (u1[I + 1] - u1[I])
    vv = u2[J] + beta * (u2[J + 1] - u2[J])
    for _ in range(iterations):
        pa, tha, _, va = c1.evaluate(uu)
        pb, thb, _, vb = c2.evaluate(vv)
        F = pa - pb
        ja = va[:, None] * np.stack([np.cos(tha), np.sin(tha)], -1)
        jb = -vb[:, None] * np.stack([np.cos(thb), np.sin(thb)], -1)
        g11, g12, g22 = np.sum(ja * ja, 1), np.sum(ja * jb, 1), np.sum(jb * jb, 1)
        r1, r2 = -np.sum(ja * F, 1), -np.sum(jb * F, 1)
        mu = 1e-14 * (g11 + g22) + 1e-300
        det = (g11 + mu) * (g22 + mu) - g12 * g12
        du = ((g22 + mu) * r1 - g12 * r2) / det
        dv = ((g11 + mu) * r2 - g12 * r1) / det
        uu = np.clip(uu + du, lo_u, hi_u)
        vv = np.clip(vv + dv, lo_v, hi_v)
        if np.all(np.abs(du) <= 1e-15 * (1 + np.abs(uu))) and np.all(np.abs(dv) <= 1e-15 * (1 + np.abs(vv))):
            break
    pa, tha, _, _ = c1.evaluate(uu)
    pb, thb, _, _ = c2.evaluate(vv)
    ok = np.hypot(*(pa - pb).T) <= tol * scale
    if not np.any(ok):
        return empty
    ang = _tangent_angle_between(tha[ok], thb[ok])
    w1 = c1.domain[1] - c1.domain[0]
    w2 = c2.domain[1] - c2.domain[0]
    # a tangency is polished only to about sqrt(tol) in the parameters: copies lie that close
    return _pack(uu[ok], vv[ok], 0.5 * (pa[ok] + pb[ok]), ang, angle_tol, max(1e-7 * scale, 10 * tol * scale),
                 1e-4 * w1, 1e-4 * w2)


def intersections(curve, other, *, samples: int = 16, max_turn: float = np.pi / 16, tol: float = 1e-10,
                  angle_tol: float = 1e-6) -> Intersections:
    """Every point where ``curve`` meets ``other`` (another curve, or a :class:`Line`).

    Sample chords are boxed (padded by their turning), overlapping boxes found through groups of
    boxes, and each overlapping pair polished by damped Newton on a(u) − b(v) = 0 from where the
    chords cross.  Against a line, the signed distance to the line is bracketed and bisected;
    its extrema that reach the line are the touching points.

    Parameters
    ----------
    curve, other : curves (see the module), ``other`` may be a :class:`Line` or a (2, 2) array of
        two points of a line.
    tol : float
        A meeting is accepted where the two points are within ``tol`` times the curves' size.
    angle_tol : float
        Meetings whose tangents differ by less (radians) are reported as tangencies.

    Returns
    -------
    Intersections
    """
    c1 = as_curve(curve)
    if isinstance(other, Line):
        return _periodic(_line_intersections(c1, other, samples, max_turn, tol, angle_tol), c1, None)
    arr = None
    if isinstance(other, (list, tuple, np.ndarray)):
        arr = np.asarray(other, float)
        if arr.shape != (2, 2):
            raise InputError(f"a line is given as a Line or two points [[x0, y0], [x1, y1]]; got shape {arr.shape}")
        return _periodic(_line_intersections(c1, Line.through(arr[0], arr[1]), samples, max_turn, tol, angle_tol),
                         c1, None)
    if other is curve:
        raise InputError("intersections of a curve with itself are not supported: give two different curves")
    c2 = as_curve(other)
    return _periodic(_curve_intersections(c1, c2, samples, max_turn, tol, angle_tol), c1, c2)


def _periodic(res: Intersections, c1: _Curve, c2) -> Intersections:
    """Parameters of a closed curve in [0, length), the meeting at its seam reported once."""
    if not (c1.period or (c2 is not None and c2.period)) or len(res) == 0:
        return res

    def wrap(u, per):
        if not per:
            return u
        u = np.mod(u, per)
        return np.where(u >= per * (1 - 1e-14), 0.0, u)

    s = wrap(res.s, c1.period)
    t = wrap(res.t, c2.period if c2 is not None else None)
    return _dedupe(s, t, res)


def _dedupe(s, t, res: Intersections) -> Intersections:
    """Sorted along the first curve; a meeting found at both ends of a closed curve's parameter kept once."""
    order = np.lexsort((t, s))
    s, t = s[order], t[order]
    pts, ang, tg = res.points[order], res.angle[order], res.tangent[order]
    same = np.r_[False, (np.abs(np.diff(s)) <= 1e-12 * max(1.0, float(np.max(np.abs(s)))))
                 & (np.hypot(*np.diff(pts, axis=0).T) <= 1e-9 * _scale_of(pts))]
    keep = ~same
    return Intersections(s[keep], t[keep], pts[keep], ang[keep], tg[keep])
