"""Checks of a solved spline that Newton's residual cannot see: loops.

A solution can meet every equation and still be unfair: a span that winds round (its arclength many
times its chord, or its heading turning more than a full turn) interpolates the points as well as
the fair curve does.  :func:`loop_warnings` names such spans; ``Spline.warnings`` is its result.
"""

from __future__ import annotations

import numpy as np

__all__ = ["loop_warnings", "reversals", "span_turning", "LENGTH_RATIO", "MAX_TURNING"]

LENGTH_RATIO = 2.5  # a span longer than this times its chord is reported (a half circle is π/2 ≈ 1.57)
MAX_TURNING = 2 * np.pi  # a span whose heading varies by more than this (radians) is reported
_SAMPLES = 64  # heading samples per span for the turning


def reversals(points, closed: bool = False, rel_tol: float = 1e-10) -> list[int]:
    """Data points where the data turn back by 180°: the chords into and out of the point are
    opposite (their cross product within ``rel_tol`` of zero relative to their lengths, their dot
    product negative).  A G1 or G2 curve through such a point must double back in a hairpin, a
    corner there is a cusp."""
    p = np.asarray(points, float)
    if closed:
        p = np.vstack([p[-1:], p, p[:1]])
    d = np.diff(p, axis=0)
    a, b = d[:-1], d[1:]
    # the turn's cosine first: only the points it finds turning by more than 90 degrees (few on fair data)
    # take the cross product and the lengths, the same numbers as at every point
    back = np.flatnonzero(np.einsum("ij,ij->i", a, b) < 0)
    a, b = a[back], b[back]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    size = np.hypot(*a.T) * np.hypot(*b.T)
    hit = back[np.abs(cross) <= rel_tol * size]
    idx = hit if closed else hit + 1
    return [int(i) % len(points) for i in idx]


def span_turning(spline, samples: int = _SAMPLES) -> np.ndarray:
    r"""Total turning ∫|κ| ds of each span (radians, shape (n,)), from the heading at ``samples + 1``
    points per span (exact for spans of monotone heading; a lower bound otherwise, to the sampling)."""
    n = len(spline.ds)
    t = np.linspace(0.0, 1.0, samples + 1)
    s = spline.s[:-1, None] + spline.ds[:, None] * t[None, :]
    # the last sample of a span is the next span's start: evaluate just inside the span
    s[:, -1] = np.nextafter(spline.s[1:], spline.s[:-1])
    head = spline.tangent_angle(s.ravel()).reshape(n, samples + 1)
    return np.abs(np.diff(head, axis=1)).sum(axis=1)


def loop_warnings(spline, length_ratio: float = LENGTH_RATIO, max_turning: float = MAX_TURNING) -> list[str]:
    """Messages naming the spans of ``spline`` that loop: arclength over ``length_ratio`` times the
    chord, or turning by more than ``max_turning`` radians.

    Parameters
    ----------
    spline : Spline
        A solved spline.
    length_ratio : float
        Largest accepted ratio of a span's arclength to its chord |p_{i+1} − p_i|.
    max_turning : float
        Largest accepted total turning ∫|κ| ds of one span, radians.

    Returns
    -------
    list of str
        One message per offending span (empty for a fair spline), each saying which span, what was
        measured and what to change.
    """
    pts = np.asarray(spline.points, float)
    corners = set(spline.corners)
    out = [f"the data turn back by 180 degrees at point {i} {tuple(pts[i].tolist())}: the chords into and out "
           f"of it are opposite, so the curve " + ("has a cusp at the corner there" if i in corners else
                                                  "must double back there in a hairpin")
           + " - move the point if that is not meant" for i in reversals(pts, spline.closed)]
    chord = np.hypot(*np.diff(pts, axis=0).T)
    ds = np.asarray(spline.ds, float)
    ratio = np.divide(ds, chord, out=np.full(ds.shape, np.inf), where=chord > 0)
    turn = span_turning(spline)
    for i in np.flatnonzero((ratio > length_ratio) | (turn > max_turning)):
        what = []
        if ratio[i] > length_ratio:
            what.append(f"its length {ds[i]:.6g} is {ratio[i]:.3g} times its chord {chord[i]:.6g}")
        if turn[i] > max_turning:
            what.append(f"it turns {turn[i]:.3g} rad ({turn[i] / (2 * np.pi):.2f} turns)")
        out.append(f"span {i} (points {i}-{i + 1}) loops: {' and '.join(what)}; the solution is unlikely to be "
                   "the fair curve - try free end tangents, another segment kind, or more points there")
    return out
