r"""Rational (and polynomial) cubic Bézier approximation of spiral splines within a tolerance.

CAD systems take rational Béziers / NURBS of degree ≤ 3, not spirals (Kuroda et al. 1998,
abstract, feature (3); sec. 5: "approximated within tolerance by rational polynomials").

Method (our own, not the Baumgarten–Farin 1997 construction): **G2 Hermite interpolation by a
rational cubic with circle weights**, subdivided adaptively.  A piece of the curve from arclength
a to b has end points P_0, P_3, unit tangents T_0, T_3 (turning Δ = θ_3 − θ_0) and signed
curvatures κ_0, κ_3.  The cubic has control points

    b_0 = P_0,  b_1 = P_0 + α T_0,  b_2 = P_3 − β T_3,  b_3 = P_3,   weights (1, ω, ω, 1),

with ω = (1 + 2 cos(Δ/2))/3, the weight of the degree-elevated rational quadratic circle arc
(ω = 1 for the polynomial variant used for SVG).  The end curvature of a rational Bézier curve of
degree n is κ(0) = ((n−1)/n) (w_0 w_2 / w_1²) (Δb_0 × Δb_1)/|Δb_0|³, so with D = P_3 − P_0 and
q = 2/(3ω) the two curvature conditions are

    κ_0 α² = q (T_0 × D − β sin Δ),   κ_3 β² = q (D × T_3 − α sin Δ),

solved by Newton from the circle's α = β = |D|/(1 + 2 cos(Δ/2)).  For a circular arc that start
is already the exact solution, so circles, and nearly circular spirals (Δρ → 0), are reproduced
to rounding; for a spiral the error of this G2 Hermite scheme falls like h^6 with the piece
length h.  A piece whose densely measured distance exceeds the tolerance is split at its middle
(in the source parameter).  Where the two curvature equations have no admissible solution the
piece falls back to G1 (circle arms α = β) and is split further.  Joins inside a source span are
G2 (position, tangent and curvature are the curve's); at a double knot G1; at a corner and at an
evolute's cusp the tangent jumps or reverses, as the curve's does.  A straight span is one line
piece (control points at thirds of the chord, weights 1).  A closed curve (a closed
:class:`~symspiral.core.spline.Spline`, or the offset of one) ends exactly at its start
(``closed=True`` on the result, the seam's join listed last).

The curve may be any curve of the protocol (:class:`~symspiral.curves.geometry.Curve`: only its
``curve_state`` and ``knots`` are used): a :class:`~symspiral.core.spline.Spline` of any family, an
evolute, an exact involute or offset of :mod:`symspiral.curves.associated` (evaluated as functions of
the original's s), a PH cubic or quintic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from symspiral.numeric.projection import project
from symspiral.errors import InputError

__all__ = ["RationalCubic", "BezierApproximation", "bezier_approximation", "rational_approximation",
           "cubic_approximation"]


@dataclass(frozen=True)
class RationalCubic:
    """One rational cubic Bézier piece.

    Attributes
    ----------
    control_points : ndarray, shape (4, 2)
    weights : ndarray, shape (4,)
        (1, ω, ω, 1); all ones for a polynomial cubic.
    s0, s1 : float
        The source curve's parameter (arclength for a spline) at the piece's ends.
    span : int
        The source span the piece lies in.
    g2 : bool
        Whether the end curvatures were matched (False: a G1 fallback).
    """

    control_points: np.ndarray
    weights: np.ndarray
    s0: float
    s1: float
    span: int
    g2: bool = True
    line: bool = False  # a straight piece (its control points collinear): drawn as a line segment

    def _parts(self, t):
        t = np.asarray(t, float)[..., None]
        u = 1.0 - t
        B = [u**3, 3 * u * u * t, 3 * u * t * t, t**3]
        dB = [-3 * u * u, 3 * u * (u - 2 * t), 3 * t * (2 * u - t), 3 * t * t]
        ddB = [6 * u, 6 * (3 * t - 2), 6 * (1 - 3 * t), 6 * t]
        w, P = self.weights, self.control_points
        wp = w[:, None] * P
        N = sum(B[i] * wp[i] for i in range(4))
        dN = sum(dB[i] * wp[i] for i in range(4))
        ddN = sum(ddB[i] * wp[i] for i in range(4))
        W = sum(B[i] * w[i] for i in range(4))
        dW = sum(dB[i] * w[i] for i in range(4))
        ddW = sum(ddB[i] * w[i] for i in range(4))
        return N, dN, ddN, W, dW, ddW

    def derivatives(self, t):
        """Point, first and second derivative at ``t`` in [0, 1], each shape t.shape + (2,)."""
        N, dN, ddN, W, dW, ddW = self._parts(t)
        C = N / W
        dC = (dN - dW * C) / W
        ddC = (ddN - 2 * dW * dC - ddW * C) / W
        return C, dC, ddC

    def evaluate(self, t) -> np.ndarray:
        """Points at parameters ``t`` in [0, 1]."""
        N, _, _, W, _, _ = self._parts(t)
        return N / W

    def curvature(self, t) -> np.ndarray:
        """Signed curvature (B' × B'')/|B'|³."""
        _, d1, d2 = self.derivatives(t)
        return (d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.hypot(d1[..., 0], d1[..., 1]) ** 3


@dataclass(frozen=True)
class BezierApproximation:
    """Cubic Bézier pieces approximating a curve, and how well they do.

    Attributes
    ----------
    pieces : tuple of RationalCubic
    tol : float
        The distance asked for.
    rational : bool
        Rational (circle weights) or polynomial cubics.
    max_deviation : float
        Largest distance between the pieces and the curve, measured densely both ways.
    max_radius_deviation : float
        Largest |ρ_Bézier − ρ_curve| at the foot points of those samples.
    max_radius_deviation_rel : float
        The same relative to |ρ_curve| (|κ_Bézier/κ_curve − 1| where the curve is straight).
    joins : tuple of str
        Continuity at each interior join: ``"G2"``, ``"G1"``, ``"cusp"`` (tangent reversal) or
        ``"corner"``; for a closed curve the seam's join (last piece to first) is the last entry.
    closed : bool
        The curve is a closed contour: the last piece ends exactly at the first piece's start.
    """

    pieces: tuple
    tol: float
    rational: bool
    max_deviation: float
    max_radius_deviation: float
    max_radius_deviation_rel: float
    joins: tuple
    closed: bool = False

    @property
    def control_points(self) -> np.ndarray:
        """All control points, shape (3M + 1, 2): consecutive pieces share their end point."""
        P = [self.pieces[0].control_points[:1]] + [p.control_points[1:] for p in self.pieces]
        return np.concatenate(P)

    @property
    def weights(self) -> np.ndarray:
        """All weights, shape (3M + 1,)."""
        return np.concatenate([self.pieces[0].weights[:1]] + [p.weights[1:] for p in self.pieces])

    @property
    def breaks(self) -> np.ndarray:
        """Source parameters of the piece ends, shape (M + 1,)."""
        return np.array([self.pieces[0].s0] + [p.s1 for p in self.pieces])

    def evaluate(self, num: int = 32) -> np.ndarray:
        """``num`` points per piece plus the end, shape (M num + 1, 2)."""
        t = np.arange(num) / num
        pts = [p.evaluate(t) for p in self.pieces] + [self.pieces[-1].evaluate(np.array([1.0]))]
        return np.concatenate(pts)


# ------------------------------------------------------------------------------ fitting one piece
def _hermite(P0, P3, th0, th3, k0, k3, rational: bool):
    """Control points (4, 2), weights (4,) and G2 flag of the cubic matching the end data."""
    D = (P3[0] - P0[0], P3[1] - P0[1])
    L = math.hypot(*D)
    T0 = (math.cos(th0), math.sin(th0))
    T3 = (math.cos(th3), math.sin(th3))
    delta = th3 - th0
    half = 0.5 * delta
    ch = math.cos(half)
    if rational:
        w = (1.0 + 2.0 * ch) / 3.0
        a = b = L / (1.0 + 2.0 * ch)
    else:
        w = 1.0
        a = b = L / 3.0 if abs(half) < 1e-8 else (2.0 / 3.0) * L * math.tan(0.5 * half) / math.sin(half)
    q = 2.0 / (3.0 * w)
    sd = math.sin(delta)
    c0 = T0[0] * D[1] - T0[1] * D[0]
    c1 = D[0] * T3[1] - D[1] * T3[0]
    g2 = False
    if abs(k0) * L < 1e-13 and abs(k3) * L < 1e-13 and abs(delta) < 1e-13:
        g2 = True  # a straight piece
    else:
        x, y = a, b
        ok = False
        for _ in range(40):
            f1 = k0 * x * x - q * (c0 - y * sd)
            f2 = k3 * y * y - q * (c1 - x * sd)
            j11, j12, j21, j22 = 2 * k0 * x, q * sd, q * sd, 2 * k3 * y
            det = j11 * j22 - j12 * j21
            if det == 0 or not math.isfinite(det):
                break
            dx = (f1 * j22 - f2 * j12) / det
            dy = (j11 * f2 - j21 * f1) / det
            x, y = x - dx, y - dy
            if not (math.isfinite(x) and math.isfinite(y)):
                break
            if abs(dx) + abs(dy) <= 1e-15 * L:
                ok = True
                break
        if not ok:  # the last step may have stalled at round-off: accept a tiny residual
            f1 = k0 * x * x - q * (c0 - y * sd)
            f2 = k3 * y * y - q * (c1 - x * sd)
            ok = math.isfinite(x) and math.isfinite(y) and abs(f1) + abs(f2) <= 1e-12 * max(L, 1e-300)
        if ok and 0.0 < x < 1.5 * L and 0.0 < y < 1.5 * L:
            a, b, g2 = x, y, True
    P = np.array([P0, (P0[0] + a * T0[0], P0[1] + a * T0[1]), (P3[0] - b * T3[0], P3[1] - b * T3[1]), P3], float)
    return P, np.array([1.0, w, w, 1.0]), g2


# ------------------------------------------------------------------------------ measuring
def _project_bezier(piece: RationalCubic, q: np.ndarray, t0: np.ndarray, iterations: int = 8):
    t = np.clip(np.asarray(t0, float).copy(), 0.0, 1.0)
    for _ in range(iterations):
        C, d1, d2 = piece.derivatives(t)
        r = q - C
        f = np.sum(r * d1, axis=-1)
        fp = -np.sum(d1 * d1, axis=-1) + np.sum(r * d2, axis=-1)
        fp = np.where(np.abs(fp) < 1e-300, -1e-300, fp)
        step = -f / fp
        t = np.clip(t + step, 0.0, 1.0)
        if np.all(np.abs(step) < 1e-14):
            break
    return t, np.hypot(*(q - piece.evaluate(t)).T)


def _measure(curve, ev, piece: RationalCubic, samples: int, domain):
    """Distance (both ways), absolute and relative radius deviation of one piece."""
    a, b = piece.s0, piece.s1
    u = np.linspace(0.0, 1.0, samples + 1)
    s = a + (b - a) * u
    s[-1] = np.nextafter(b, a)
    q = ev(s)[0]
    _, d1 = _project_bezier(piece, q, u)
    tb = u
    qb = piece.evaluate(tb)
    pad = 0.25 * (b - a)
    sf, d2 = project(ev, qb, s, max(domain[0], a - pad), min(domain[1], np.nextafter(b + pad, a)))
    kb = piece.curvature(tb)
    kc = ev(sf)[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        rb = np.where(kb == 0, np.inf, 1.0 / kb)
        rc = np.where(kc == 0, np.inf, 1.0 / kc)
        dr = np.where(np.isfinite(rb) & np.isfinite(rc), np.abs(rb - rc), np.where(rb == rc, 0.0, np.inf))
        rel = np.where(kc != 0, np.abs(kb / kc - 1.0), np.abs(kb))
    return float(max(d1.max(), d2.max())), float(dr.max()), float(rel.max())


# ------------------------------------------------------------------------------ driver
def _source(curve):
    """Evaluator, break points (knots) and domain of any curve of the protocol
    (:class:`~symspiral.curves.geometry.Curve`)."""
    from symspiral.curves.geometry import as_curve

    c = as_curve(curve)
    return c.evaluate, c.breaks, c.domain


def bezier_approximation(curve, tol: float = 1e-6, *, rational: bool = True, samples: int = 32,
                         max_pieces: int = 20000) -> BezierApproximation:
    """Cubic Bézier pieces within ``tol`` of ``curve`` (G2 Hermite, adaptive; see the module notes).

    Parameters
    ----------
    curve : Curve
        Any curve of the protocol (:class:`~symspiral.curves.geometry.Curve`), parameter arclength
        for a spline; the pieces never straddle a knot.
    tol : float
        Largest distance allowed, in the curve's length unit.
    rational : bool
        Rational cubics with circle weights (True) or polynomial cubics (False, e.g. for SVG).
    samples : int
        Points per piece at which the distance is measured, each way.
    max_pieces : int
        Give up beyond this many pieces.

    Returns
    -------
    BezierApproximation

    Raises
    ------
    InputError
        ``tol`` not positive, ``max_pieces`` would be exceeded, or an associated curve has a cusp
        or crosses itself (see its ``singularities``).  A spline's own cusps (an evolute's) sit at
        knots and are kept as cusp joins.

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> a = np.linspace(0.0, np.pi, 5)
    >>> sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)], end_tangents=(np.pi / 2, 3 * np.pi / 2))
    >>> approx = bezier_approximation(sp, 1e-9)          # a half circle: exact rational cubics
    >>> len(approx.pieces), bool(approx.max_deviation < 1e-12)
    (4, True)
    """
    if not (tol > 0 and np.isfinite(tol)):
        raise InputError(f"tol must be a positive number, not {tol!r}")
    check = getattr(curve, "check", None)
    if check is not None:  # an associated curve: refuse cusps and self-intersections (reported)
        check()
    ev, knots, domain = _source(curve)

    # initial pieces: each span cut so that no piece turns more than π/2
    work = []
    for i in range(len(knots) - 1):
        a, b = float(knots[i]), float(knots[i + 1])
        if not b > a:
            continue
        u = np.linspace(a, b, 65)
        u[-1] = np.nextafter(b, a)
        th = ev(u)[1]
        turn = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(th)))])
        m = max(1, int(math.ceil(turn[-1] / (0.5 * math.pi) - 1e-9)))
        cuts = np.interp(np.linspace(0.0, turn[-1], m + 1), turn, u) if m > 1 else np.array([a, b])
        cuts[0], cuts[-1] = a, b
        work.extend((float(x), float(y), i) for x, y in zip(cuts[:-1], cuts[1:]))

    def end_data(a, b):
        s = np.array([a, np.nextafter(b, a)])
        P, th, k, _ = ev(s)
        return P, th, k

    done = {}
    while work:
        if len(done) + len(work) > max_pieces:
            raise InputError(
                f"more than {max_pieces} cubic pieces needed for tol = {tol:g}: raise tol or max_pieces"
            )
        nxt = []
        for a, b, i in work:
            P, th, k = end_data(a, b)
            cp, w, g2 = _hermite(tuple(P[0]), tuple(P[1]), float(th[0]), float(th[1]), float(k[0]),
                                 float(k[1]), rational)
            piece = RationalCubic(cp, w, a, b, i, g2)
            d, dr, rel = _measure(curve, ev, piece, samples, domain)
            if d > tol and (b - a) > 1e-12 * max(1.0, abs(b)):
                m = 0.5 * (a + b)
                nxt.extend([(a, m, i), (m, b, i)])
            else:
                done[(a, b)] = (piece, d, dr, rel)
        work = nxt
    keys = sorted(done)
    closed = bool(getattr(curve, "closed", False))
    straight = {int(i) for i in (getattr(curve, "lines", ()) or ())}
    pieces = []
    dmax = rmax = relmax = 0.0
    for key in keys:
        piece, d, dr, rel = done[key]
        if pieces:  # share the join point exactly (C0 even where the source's spans meet to round-off)
            cp = piece.control_points.copy()
            cp[0] = pieces[-1].control_points[3]
            piece = RationalCubic(cp, piece.weights, piece.s0, piece.s1, piece.span, piece.g2)
        if piece.span in straight:  # a straight span: its cubic is a line segment (thirds of the chord)
            a_, b_ = piece.control_points[0], piece.control_points[3]
            cp = np.array([a_, a_ + (b_ - a_) / 3.0, b_ - (b_ - a_) / 3.0, b_])
            piece = RationalCubic(cp, np.ones(4), piece.s0, piece.s1, piece.span, True, True)
        pieces.append(piece)
        dmax, rmax, relmax = max(dmax, d), max(rmax, dr), max(relmax, rel)
    if closed and len(pieces) > 1:  # the contour ends exactly where it starts
        last = pieces[-1]
        cp = last.control_points.copy()
        shift = pieces[0].control_points[0] - cp[3]
        cp[3] = pieces[0].control_points[0]
        if last.line:
            cp[2] = cp[2] + shift * (2.0 / 3.0)
        pieces[-1] = RationalCubic(cp, last.weights, last.s0, last.s1, last.span, last.g2, last.line)
    pairs = list(zip(pieces[:-1], pieces[1:])) + ([(pieces[-1], pieces[0])] if closed else [])
    joins = tuple(_join_kind(p, q) for p, q in pairs)
    return BezierApproximation(tuple(pieces), float(tol), bool(rational), dmax, rmax, relmax, joins, closed)


def _join_kind(p: RationalCubic, q: RationalCubic) -> str:
    t1 = p.control_points[3] - p.control_points[2]
    t2 = q.control_points[1] - q.control_points[0]
    ang = math.atan2(t1[0] * t2[1] - t1[1] * t2[0], float(t1 @ t2))
    if abs(ang) > math.pi - 1e-7:
        return "cusp"
    if abs(ang) > 1e-7:
        return "corner"
    k1 = float(p.curvature(np.array([1.0]))[0])
    k2 = float(q.curvature(np.array([0.0]))[0])
    return "G2" if abs(k1 - k2) <= 1e-7 * max(abs(k1), abs(k2), 1e-300) else "G1"


def rational_approximation(curve, tol: float = 1e-6, **kw) -> BezierApproximation:
    """Rational cubic Bézier pieces (circle weights) within ``tol``: :func:`bezier_approximation`."""
    return bezier_approximation(curve, tol, rational=True, **kw)


def cubic_approximation(curve, tol: float = 1e-6, **kw) -> BezierApproximation:
    """Polynomial cubic Bézier pieces within ``tol`` (for SVG): :func:`bezier_approximation`."""
    return bezier_approximation(curve, tol, rational=False, **kw)
