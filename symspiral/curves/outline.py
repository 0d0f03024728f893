r"""Any curve as cubic Béziers within a tolerance (a deterministic number per span), drawn into a fontTools pen.

Also importable as :mod:`symspiral.export.pens`.

:func:`draw` takes any curve of the protocol (:class:`~symspiral.curves.geometry.Curve`: a spline, an
evolute, an involute or offset, a PH cubic or quintic) and calls the segment-pen protocol of fontTools
(``moveTo``, ``curveTo``, ``lineTo``, then ``closePath`` for a closed contour or ``endPath``).  Nothing
of fontTools is imported: any object with those methods is a pen (``RecordingPen``, a ``ufoLib2``
glyph's ``getPen()``, ``TTGlyphPen`` behind fontTools' own ``Cu2QuPen`` for TrueType quadratics, …).
A pen that raises passes its exception through unchanged; the outline is computed before the first
pen call, so a bad curve never leaves a half-drawn contour.

Pieces
------
The on-curve points are the curve's knots (data points and inner knots of a spline, span ends of a PH
spline) and, with ``extrema=True``, the points inside spans where the tangent is horizontal or vertical
(:func:`~symspiral.curves.geometry.axis_extrema`), as font tools expect.  Between two on-curve points
of span i the curve is cut into ``m_i`` pieces of equal parameter length, ``m_i`` a power of two: the
smallest one (at least one per π/3 of turning) whose pieces all stay within ``tol``.  The count
depends only on the span's geometry and ``tol``; masters that must stay interpolatable are drawn with
one common count per span, ``pieces=piece_counts(masters, tol)`` (the largest over the masters).

Each piece is the polynomial G2 Hermite cubic of :mod:`symspiral.export.rational` (end points,
tangents and curvatures of the curve; arms α, β from κ_0 α² = ⅔ (T_0 × D − β sin Δ),
κ_3 β² = ⅔ (D × T_3 − α sin Δ), solved by Newton from the circle's arms for all pieces at once),
falling back to the circle's G1 arms where the two equations have no admissible root.  A straight
span is a ``lineTo``.

Accuracy
--------
The distance between each cubic and its piece of the curve is measured both ways at ``samples``
points (each sample projected onto the other curve by Newton's method) and kept below ``tol / 2``,
so that the largest distance between samples stays below ``tol`` (the G2 Hermite error falls like
h⁶ with the piece length h, so a halving of h divides it by 64).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symspiral.errors import InputError

__all__ = ["CubicOutline", "cubic_outline", "draw", "piece_counts"]


@dataclass(frozen=True)
class CubicOutline:
    """A curve as cubic Bézier pieces, ready for a pen.

    Attributes
    ----------
    control_points : ndarray, shape (m, 4, 2)
        Each piece's control points; piece k ends exactly where piece k+1 starts (and the last
        where the first starts, for a closed curve).
    line : ndarray of bool, shape (m,)
        Straight pieces (drawn with ``lineTo``).
    span : ndarray of int, shape (m,)
        The curve span each piece lies in.
    u : ndarray, shape (m, 2)
        The curve's parameter at each piece's ends.
    counts : tuple of int
        Pieces between two on-curve points, per span.
    closed : bool
    tol, max_deviation : float
        The distance asked for and the largest one measured.
    """

    control_points: np.ndarray
    line: np.ndarray
    span: np.ndarray
    u: np.ndarray
    counts: tuple
    closed: bool
    tol: float
    max_deviation: float

    def draw(self, pen) -> None:
        """Call ``pen``: ``moveTo``, one ``curveTo`` / ``lineTo`` per piece, ``closePath`` or ``endPath``."""
        cp = self.control_points
        pen.moveTo(_pt(cp[0, 0]))
        for P, straight in zip(cp, self.line):
            if straight:
                pen.lineTo(_pt(P[3]))
            else:
                pen.curveTo(_pt(P[1]), _pt(P[2]), _pt(P[3]))
        if self.closed:
            pen.closePath()
        else:
            pen.endPath()


def _pt(p) -> tuple:
    return (float(p[0]), float(p[1]))


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _hermite_arms(D, th0, th3, k0, k3):
    """Arms (α, β) of the polynomial G2 Hermite cubics of many pieces at once (see the module note)."""
    L = np.hypot(D[:, 0], D[:, 1])
    delta = _wrap(th3 - th0)
    half = 0.5 * delta
    small = np.abs(half) < 1e-8
    with np.errstate(divide="ignore", invalid="ignore"):
        circ = np.where(small, L / 3.0, (2.0 / 3.0) * L * np.tan(0.5 * half) / np.where(small, 1.0, np.sin(half)))
    q = 2.0 / 3.0
    sd = np.sin(delta)
    c0 = np.cos(th0) * D[:, 1] - np.sin(th0) * D[:, 0]
    c1 = D[:, 0] * np.sin(th3) - D[:, 1] * np.cos(th3)
    x, y = circ.copy(), circ.copy()
    with np.errstate(all="ignore"):
        for _ in range(40):
            f1 = k0 * x * x - q * (c0 - y * sd)
            f2 = k3 * y * y - q * (c1 - x * sd)
            j11, j12, j22 = 2 * k0 * x, q * sd, 2 * k3 * y
            det = j11 * j22 - j12 * j12
            dx = (f1 * j22 - f2 * j12) / det
            dy = (j11 * f2 - j12 * f1) / det
            x, y = x - dx, y - dy
            if np.all(np.abs(dx) + np.abs(dy) <= 1e-15 * L):
                break
        f1 = k0 * x * x - q * (c0 - y * sd)
        f2 = k3 * y * y - q * (c1 - x * sd)
        ok = (np.isfinite(x) & np.isfinite(y) & (np.abs(f1) + np.abs(f2) <= 1e-12 * np.maximum(L, 1e-300))
              & (x > 0) & (x < 1.5 * L) & (y > 0) & (y < 1.5 * L))
    straight = (np.abs(k0) * L < 1e-13) & (np.abs(k3) * L < 1e-13) & (np.abs(delta) < 1e-13)
    a = np.where(straight, L / 3.0, np.where(ok, x, circ))
    b = np.where(straight, L / 3.0, np.where(ok, y, circ))
    return a, b


def _bezier(P, t):
    """Points, first and second derivatives of cubics ``P`` (m, 4, 2) at ``t`` (m, k)."""
    t = t[..., None]
    u = 1.0 - t
    B = [u**3, 3 * u * u * t, 3 * u * t * t, t**3]
    dB = [-3 * u * u, 3 * u * (u - 2 * t), 3 * t * (2 * u - t), 3 * t * t]
    ddB = [6 * u, 6 * (3 * t - 2), 6 * (1 - 3 * t), 6 * t]
    Pk = [P[:, None, i, :] for i in range(4)]
    return (sum(B[i] * Pk[i] for i in range(4)), sum(dB[i] * Pk[i] for i in range(4)),
            sum(ddB[i] * Pk[i] for i in range(4)))


def _deviation(c, P, u0, u1, samples: int) -> np.ndarray:
    """Largest distance, both ways, between each cubic ``P`` (m, 4, 2) and the curve on [u0, u1] (m,)."""
    from symspiral.numeric.projection import project

    m = len(P)
    t = (np.arange(samples) + 0.5) / samples
    T = np.broadcast_to(t, (m, samples))
    hi = np.nextafter(u1, u0)
    # cubic -> curve (Newton on the curve's foot-point condition)
    Bq = _bezier(P, T)[0].reshape(-1, 2)
    lo_r, hi_r = np.repeat(u0, samples), np.repeat(hi, samples)
    _, d1 = project(c.evaluate, Bq, lo_r + T.ravel() * (hi_r - lo_r), lo_r, hi_r, iterations=12)
    # curve -> cubic (Newton on the cubic's foot-point condition)
    Q = c.evaluate((u0[:, None] + T * (hi - u0)[:, None]).ravel())[0].reshape(m, samples, 2)
    tt = T.copy()
    for _ in range(12):
        B, dB, ddB = _bezier(P, tt)
        r = Q - B
        f = np.sum(r * dB, axis=-1)
        fp = -np.sum(dB * dB, axis=-1) + np.sum(r * ddB, axis=-1)
        fp = np.where(np.abs(fp) < 1e-300, -1e-300, fp)
        step = -f / fp
        tt = np.clip(tt + step, 0.0, 1.0)
        if np.all(np.abs(step) < 1e-14):
            break
    d2 = np.hypot(*(Q - _bezier(P, tt)[0]).reshape(-1, 2).T).reshape(m, samples)
    return np.maximum(d1.reshape(m, samples).max(axis=1), d2.max(axis=1))


def _segments(c, extrema: bool):
    """On-curve break points (knots, and extrema inside spans) and the span of each segment between them."""
    knots = np.asarray(c.breaks, float)
    n = len(knots) - 1
    cuts = [knots]
    if extrema:
        from symspiral.curves.geometry import axis_extrema

        for axis in (0, 1):
            cuts.append(axis_extrema(c, axis))
    b = np.unique(np.concatenate(cuts))
    if extrema:  # an extremum at (or a rounding away from) a knot is that knot
        span = np.clip(np.searchsorted(knots, b, side="right") - 1, 0, n - 1)
        w = knots[span + 1] - knots[span]
        near = (np.abs(b - knots[span]) <= 1e-9 * w) | (np.abs(knots[span + 1] - b) <= 1e-9 * w)
        b = np.unique(np.concatenate([knots, b[~near]]))
    span = np.clip(np.searchsorted(knots, b[:-1], side="right") - 1, 0, n - 1)
    return b, span, n


def _turning(c, a, b):
    """Turning of the tangent on each segment [a, b], from 17 samples each."""
    t = np.linspace(0.0, 1.0, 17)
    u = a[:, None] + (np.nextafter(b, a) - a)[:, None] * t
    th = c.evaluate(u.ravel())[1].reshape(u.shape)
    return np.sum(np.abs(_wrap(np.diff(th, axis=1))), axis=1)


def _build(c, b, seg_span, counts, lines, closed, samples):
    """Cubic pieces for per-span counts: control points, straight flags, spans, ends, deviations."""
    k = counts[seg_span]
    seg = np.repeat(np.arange(len(seg_span)), k)
    first = np.concatenate([[0], np.cumsum(k)[:-1]])
    j = np.arange(seg.size) - np.repeat(first, k)
    a, w = b[:-1][seg], np.diff(b)[seg]
    u0 = a + w * (j / k[seg])
    u1 = np.where(j + 1 == k[seg], b[1:][seg], a + w * ((j + 1) / k[seg]))
    P0, th0, k0, _ = c.evaluate(u0)
    P3e, th3, k3, _ = c.evaluate(np.nextafter(u1, u0))
    P3 = np.concatenate([P0[1:], (P0[:1] if closed else P3e[-1:])])
    D = P3 - P0
    al, be = _hermite_arms(D, th0, th3, k0, k3)
    T0 = np.stack([np.cos(th0), np.sin(th0)], -1)
    T3 = np.stack([np.cos(th3), np.sin(th3)], -1)
    P = np.stack([P0, P0 + al[:, None] * T0, P3 - be[:, None] * T3, P3], axis=1)
    span = seg_span[seg]
    straight = np.isin(span, lines) | ((k0 == 0) & (k3 == 0) & (_wrap(th3 - th0) == 0))
    thirds = np.stack([P0, P0 + D / 3.0, P3 - D / 3.0, P3], axis=1)
    P = np.where(straight[:, None, None], thirds, P)
    dev = _deviation(c, P, u0, u1, samples)
    return P, straight, span, np.stack([u0, u1], -1), dev


def cubic_outline(curve, tol: float, *, extrema: bool = False, pieces=None, samples: int = 24,
                  max_pieces: int = 100_000) -> CubicOutline:
    """The cubic Bézier pieces :func:`draw` gives to the pen (see the module notes).

    Parameters
    ----------
    curve : Curve
        Any curve of the protocol (a Spline, an evolute, an involute or offset, a PH cubic or quintic).
    tol : float
        Largest distance allowed between the cubics and the curve, in the curve's units.
    extrema : bool
        Also put on-curve points where the tangent is horizontal or vertical.
    pieces : int or sequence of int, optional
        Pieces between two on-curve points, per span (one number for all spans); by default the
        smallest power of two within ``tol``.  Given counts must keep the pieces within ``tol``.
    samples : int
        Points per piece at which the distance is measured, each way.
    max_pieces : int
        Give up beyond this many pieces.

    Raises
    ------
    InputError
        ``tol`` not positive, given ``pieces`` of the wrong length or too few for ``tol``, more than
        ``max_pieces`` needed, or an associated curve with a cusp (see its ``singularities``).
    """
    from symspiral.curves.geometry import as_curve
    from symspiral.validate import real

    if not 0 < real(tol, "tol") < np.inf:
        raise InputError(f"tol must be a positive distance, not {tol!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 4:
        raise InputError(f"samples must be an integer of at least 4, not {samples!r}")
    check = getattr(curve, "check", None)
    if check is not None:  # an associated curve: refuse cusps and self-intersections (reported)
        check()
    c = as_curve(curve)
    closed = c.period is not None
    b, seg_span, n = _segments(c, extrema)
    lines = np.asarray(tuple(getattr(curve, "lines", ()) or ()), int)
    if pieces is not None:
        counts = np.broadcast_to(np.asarray(pieces), (n,)) if np.ndim(pieces) == 0 else np.asarray(pieces)
        if counts.shape != (n,) or counts.dtype.kind not in "iu" or np.any(counts < 1):
            raise InputError(f"pieces must be a positive integer or {n} positive integers (one per span), "
                             f"not {pieces!r}")
        counts = counts.astype(int)
        fixed = True
    else:
        turn = _turning(c, b[:-1], b[1:])
        need = np.maximum(1, np.ceil(turn / (np.pi / 3) - 1e-9)).astype(int)
        per_span = np.ones(n, int)
        np.maximum.at(per_span, seg_span, need)
        counts = (2 ** np.ceil(np.log2(per_span))).astype(int)
        fixed = False
    while True:
        if int(np.sum(counts[seg_span])) > max_pieces:
            raise InputError(f"more than {max_pieces} cubic pieces needed for tol = {tol:g}: raise tol or max_pieces")
        P, straight, span, u, dev = _build(c, b, seg_span, counts, lines, closed, samples)
        bad = dev > 0.5 * tol
        if not np.any(bad):
            break
        if fixed:
            i = int(span[np.argmax(dev)])
            raise InputError(f"pieces={counts[i]} on span {i} leave a distance of {float(dev.max()):.3g} from "
                             f"the curve, above tol/2 = {0.5 * tol:g}: give more pieces there (piece_counts)")
        grow = np.zeros(n, bool)
        grow[span[bad]] = True
        counts = np.where(grow, 2 * counts, counts)
    return CubicOutline(P, straight, span, u, tuple(int(x) for x in counts), closed, float(tol),
                        float(dev.max()) if len(dev) else 0.0)


def draw(curve, pen, tol: float, *, extrema: bool = False, pieces=None) -> CubicOutline:
    """Draw ``curve`` into ``pen`` (fontTools' segment-pen protocol) as cubic Béziers within ``tol``.

    On-curve points at the knots (and at x and y extrema with ``extrema=True``); a deterministic number
    of pieces per span (``pieces`` fixes it: see :func:`piece_counts`); ``closePath`` for a closed curve,
    ``endPath`` otherwise.  Returns the :class:`CubicOutline` drawn.  Exceptions raised by the pen pass
    through unchanged.

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> from fontTools.pens.recordingPen import RecordingPen
    >>> a = np.linspace(0.0, np.pi, 5)
    >>> sp = ss.interpolate(100 * np.c_[np.cos(a), np.sin(a)], end_tangents=(np.pi / 2, 3 * np.pi / 2))
    >>> pen = RecordingPen()
    >>> out = sp.draw(pen, tol=0.01)
    >>> [op for op, _ in pen.value][:2], pen.value[-1][0], out.max_deviation < 0.005
    (['moveTo', 'curveTo'], 'endPath', True)
    """
    outline = cubic_outline(curve, tol, extrema=extrema, pieces=pieces)
    outline.draw(pen)
    return outline


def piece_counts(curves, tol: float, *, extrema: bool = False) -> tuple:
    """One count of pieces per span that keeps every curve of ``curves`` within ``tol`` (the largest of
    their own counts): draw each master with ``pieces=`` it, and their outlines have the same structure.

    The curves must have the same number of spans."""
    curves = list(curves)
    if not curves:
        raise InputError("piece_counts needs at least one curve")
    counts = [cubic_outline(cv, tol, extrema=extrema).counts for cv in curves]
    if len({len(x) for x in counts}) != 1:
        raise InputError(f"the masters have different numbers of spans ({sorted({len(x) for x in counts})}): "
                         f"they cannot share one outline structure")
    return tuple(int(x) for x in np.max(np.array(counts), axis=0))
