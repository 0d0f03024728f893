"""Closed contours and point types on the one spline system of eq. (11) (Kuroda et al. 1998).

Every point type is a choice of unknowns and rows of the same system:

=============  ==============================================================================
``"g2"``       the default: one tangent angle and one radius (or curvature) at the point
``"g1"``       a double knot, m_i = 2 in eq. (4): two radii, the curvature may jump
``"corner"``   G0: two tangent angles (tangent multiplicity 2) and two radii; the spans either
               side meet only in the point.  With ``end_tangents="cubic"`` each side takes the
               tangent of the cubic C² interpolant of its own piece, as an open end does
straight span  span i is a clothoid span with zero curvature at both ends, so θ_i = θ_{i+1} is the
               chord's direction and Δs_i the chord.  A curved neighbour of a curvature family
               (the clothoid) joins it G2 — one knot, κ = 0 there — and, since that is one row
               more than a G1 join, that neighbour span is split into two segments of equal
               arclength (the free inner knot of sec. 6.2 gives the missing freedom).  A log
               spiral or a log-aesthetic span never reaches κ = 0 (its knot unknown is a finite
               radius): it joins a straight span G1, through a double knot
=============  ==============================================================================

A **closed** contour of N points is solved as N spans over the points p_0 … p_{N−1}, p_N = p_0: the
seam adds two rows, θ_N − θ_0 = 2π·w (w the turning number) and equal knot values at point 0 and
point N (:class:`~symspiral.core.constraints.Seam`); a seam of type ``"g1"`` keeps the first, a
corner at point 0 neither.  The start is the periodic cubic C² interpolant, or, where the contour
has breaks (corners, straight spans), one cubic per piece between breaks.  Unknowns are ordered
so that the seam's rows stay inside a band (:meth:`System._col_order` folds the contour).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["POINT_TYPES", "parse_point_types", "parse_lines", "point_sines", "collinear_runs", "Pieces"]

POINT_TYPES = ("g2", "g1", "corner")
_COLLINEAR = 1e-10  # |sin| of the turn at a point below which its neighbours are collinear with it


def parse_point_types(point_types, N: int, closed: bool) -> list:
    """One type per data point from ``None``, a sequence of N names or a mapping ``{point: name}``."""
    out = ["g2"] * N
    if point_types is None:
        return out
    if isinstance(point_types, dict):
        items = list(point_types.items())
    elif isinstance(point_types, (str, bytes)) or not hasattr(point_types, "__iter__"):
        raise InputError(f"point_types must be a list of {', '.join(POINT_TYPES)} (one per point) or a "
                         f"mapping {{point: type}}, not {point_types!r}")
    else:
        items = list(enumerate(point_types))
        if len(items) != N:
            raise InputError(f"point_types has {len(items)} entries for {N} points: give one per point, "
                             f"or a mapping {{point: type}}")
    for i, t in items:
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
            raise InputError(f"point_types: {i!r} is not a point index")
        i = int(i)
        if not -N <= i < N:
            raise InputError(f"point_types: point {i} does not exist (points are 0..{N - 1})")
        i %= N
        name = t.lower() if isinstance(t, str) else t
        if name not in POINT_TYPES:
            raise InputError(f"point {i}: unknown point type {t!r} (known: {', '.join(POINT_TYPES)})")
        if not closed and i in (0, N - 1) and name != "g2":
            raise InputError(f"point {i} is an open end: it cannot be a {name} (only inner points, or any "
                             f"point of a closed contour, take a type)")
        out[i] = name
    return out


def parse_lines(lines, n_spans: int) -> set:
    if isinstance(lines, (str, bytes)) or not hasattr(lines, "__iter__"):
        raise InputError(f"lines must be a list of span indices, not {lines!r}")
    out = set()
    for i in lines:
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
            raise InputError(f"lines: {i!r} is not a span index")
        if not 0 <= int(i) < n_spans:
            raise InputError(f"lines: span {int(i)} does not exist (spans are 0..{n_spans - 1})")
        out.add(int(i))
    return out


def point_sines(p: np.ndarray, closed: bool) -> np.ndarray:
    """Sine of the turn at each of the N distinct points (nan at the two ends of an open curve)."""
    q = p[:-1] if closed else p
    d = np.diff(np.vstack([q, q[:1]]), axis=0) if closed else np.diff(q, axis=0)
    d_in = np.roll(d, 1, axis=0) if closed else d[:-1]
    d_out = d if closed else d[1:]
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    s = cross / (np.hypot(*d_in.T) * np.hypot(*d_out.T))
    return s if closed else np.concatenate([[np.nan], s, [np.nan]])


def collinear_runs(sine: np.ndarray, closed: bool, breaks: np.ndarray) -> set:
    """Spans of the straight parts of the data: every maximal run of collinear points (three or
    more in a line) whose neighbours turn the same way on both sides — a curve that does not
    inflect cannot pass through three collinear points unless it is straight there.  A run with
    turning of opposite signs on its two sides is an inflection and stays curved."""
    N = len(sine)
    zero = np.abs(np.nan_to_num(sine, nan=1.0)) <= _COLLINEAR
    zero &= ~breaks
    if not zero.any():
        return set()
    if closed and zero.all():
        raise InputError("the points of the closed contour are collinear: it encloses nothing")
    if closed:  # start the scan at a point that is not collinear, so no run wraps
        first = int(np.flatnonzero(~zero)[0])
        order = (np.arange(N) + first) % N
    else:
        order = np.arange(N)
    z = zero[order]
    edges = np.diff(np.concatenate([[0], z.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # run = order[starts:ends]
    spans = set()
    for a, b in zip(starts.tolist(), ends.tolist()):
        left, right = sine[order[a - 1]] if a > 0 or closed else np.nan, \
            sine[order[b % N]] if b < N or closed else np.nan
        if np.isfinite(left) and np.isfinite(right) and np.sign(left) != np.sign(right):
            continue  # an inflection through collinear points: a clothoid span passes it
        pts = [int(order[(a - 1) % N])] + [int(order[k % N]) for k in range(a, b + 1)]
        spans.update(pt for pt in pts[:-1])  # span j joins point j to point j + 1
    return spans


@dataclass
class Pieces:
    """The curved pieces between breaks, as runs of data spans (indices mod N for closed contours)."""

    runs: list  # each a list of data span indices, in order along the curve
    periodic: bool  # one piece around a closed contour without breaks


def curved_pieces(n_spans: int, closed: bool, breaks: np.ndarray, lines: set) -> Pieces:
    """Maximal runs of curved spans whose inner points are not breaks."""
    if closed and not breaks[:n_spans].any() and not lines:
        return Pieces([list(range(n_spans))], True)
    runs, cur = [], []
    start = 0
    if closed:  # begin at a break so that no run wraps past the scan's start
        start = int(np.flatnonzero(breaks[:n_spans])[0]) if breaks[:n_spans].any() else 0
    for k in range(n_spans):
        i = (start + k) % n_spans
        if i in lines:
            if cur:
                runs.append(cur)
            cur = []
            continue
        if cur and breaks[i % (n_spans if closed else n_spans + 1)]:
            runs.append(cur)
            cur = []
        cur.append(i)
    if cur:
        runs.append(cur)
    return Pieces(runs, False)


# ----------------------------------------------------------------------------- the typed problem
def _piece_cubic(q: np.ndarray, clamp0, clamp1, periodic: bool):
    """Cubic C² interpolant of a piece's points ``q`` (not-a-knot ends, clamped where a straight span
    gives the tangent, periodic around a closed contour without breaks)."""
    from scipy.interpolate import CubicSpline

    from ..numeric.cubic import CubicInterpolant

    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])
    if periodic:
        return CubicInterpolant(u=u, spline=CubicSpline(u, q, bc_type="periodic", axis=0))
    if len(q) == 2 and (clamp0 is None) != (clamp1 is None):
        # one span from a straight span's tangent: the circular arc (mirror that tangent in the chord)
        phi = float(np.arctan2(*(q[1] - q[0])[::-1]))
        if clamp0 is None:
            clamp0 = 2 * phi - clamp1
        else:
            clamp1 = 2 * phi - clamp0
    ends = []
    for c in (clamp0, clamp1):
        ends.append((1, np.array([np.cos(c), np.sin(c)])) if c is not None else "not-a-knot")
    if len(q) == 2 and ends[0] == "not-a-knot":
        ends = ["not-a-knot", "not-a-knot"]
    if len(q) == 3 and ends.count("not-a-knot") == 1:
        # not-a-knot at one end of three points is not enough conditions for scipy: natural there
        ends = [e if e != "not-a-knot" else (2, np.zeros(2)) for e in ends]
    return CubicInterpolant(u=u, spline=CubicSpline(u, q, bc_type=tuple(ends), axis=0))


def _end_tangent(p, j, direction, angle, span_sign, kappa, closed):
    """The cubic's tangent at a piece end (point j; the piece goes on in ``direction`` ±1), or, where the
    cubic inflects in the end span of a log-spiral-like span or leaves to the wrong side of its chord,
    the tangent of the circle through the three end points (as :func:`start.circle_end_tangents`)."""
    from .start import _circumcentre, wrap_angle

    n = len(p) - 1
    i = j if direction > 0 else j - 1  # the end span
    sg = float(span_sign[i % n])
    if sg == 0:
        return angle
    a, b = (j, j + 1) if direction > 0 else (j - 1, j)
    chord = p[b % (n + 1)] - p[a % (n + 1)]
    dev = float(wrap_angle(angle - np.arctan2(chord[1], chord[0])))
    ok = not (dev * sg >= 0 and abs(dev) < np.pi / 2) if direction > 0 else not (dev * sg <= 0 and abs(dev) < np.pi / 2)
    ok = ok and kappa * sg > 0
    k2 = j + 2 * direction
    if ok or (not closed and not 0 <= k2 <= n):
        return angle
    q = p[[j % (n + 1), (j + direction) % (n + 1) if closed else j + direction, k2 % n if closed else k2]]
    r = q[0] - _circumcentre(q[0], q[1], q[2])
    t = np.array([-r[1], r[0]]) * sg  # r turned by σ·90°: the direction of travel turning σ
    if direction < 0:
        pass  # travelling into point j along the piece: the same circle, the same direction of travel
    return float(angle + wrap_angle(np.arctan2(t[1], t[0]) - angle))


@dataclass
class _Topology:
    """The typed curve after the first phases of :func:`build_typed`: points (frame units, the first
    repeated at the end of a closed contour), the flags over its n + 1 points and n data spans."""

    p: np.ndarray  # (n + 1, 2)
    N: int  # distinct data points
    n: int  # data spans
    closed: bool
    tp: list  # point type of each of the n + 1 points
    sine: np.ndarray  # sine of the turn at each point
    line_span: np.ndarray  # straight spans
    before: np.ndarray  # the span ending at point j is straight
    after: np.ndarray  # the span starting at point j is straight
    corner: np.ndarray
    end: np.ndarray  # the open ends
    brk: np.ndarray  # breaks: pieces end there
    pieces: "Pieces"
    sig: np.ndarray  # the sine where it says the turning, NaN at breaks


def build_typed(data, frame, *, closed, point_types, lines, kind, alpha, span_kinds, end_tangents, clamp,
                multiplicity, user_rows_of, formulation, make_problem, span_families, segments=1,
                release=frozenset()):
    """The :class:`~symspiral.core.problem.Problem` of a closed contour or of data with point types or
    straight spans (see the module's docstring).  ``user_rows_of(layout, knot_of_point)`` returns the
    user's constraint objects mapped onto the knots.  ``make_problem`` is the
    :class:`~symspiral.core.problem.Problem` class and ``span_families`` :func:`symspiral.core.problem.span_families`
    (handed in by ``build_problem``, which calls this: this module sits below ``problem.py``).

    The phases, one function each: the point types and breaks (:func:`_topology`), the span families
    (:func:`_typed_families`), the joins of straight spans (:func:`_joins`), the turning signs and their
    checks (:func:`_span_signs`), the knots and start values from one cubic per piece
    (:func:`_piece_starts`), the layout and start vector (:func:`_typed_start`), the rows
    (:func:`_typed_rows`), the checks of signs and counts and the pins set in the start
    (:func:`_typed_checks`).
    """
    if formulation != "full":
        raise InputError("formulation='reduced' is for open curves without corners or straight spans: use 'full'")
    t = _topology(frame.to_frame(data), closed, point_types, multiplicity, lines, kind)
    fams, curv = _typed_families(t, kind, alpha, span_kinds, point_types, span_families)
    split, merged, dbl, g1 = _joins(t, curv, segments, release)
    span_sign, chord_dir = _span_signs(t, curv, fams)
    k = _piece_starts(t, split, merged, fams, chord_dir)
    lay, u0, knot_sign = _typed_start(t, k, dbl, span_sign, split, closed)
    units = _units_of(lay, frame.scale)
    rows = _typed_rows(t, k, lay, u0, dbl, span_sign, end_tangents, clamp, data, user_rows_of)
    fixed = _typed_checks(t, k, lay, u0, rows, knot_sign, units)
    P, qpt, Q, free, seg_fam, seg_line = k["P"], k["qpt"], k["Q"], k["free"], k["seg_fam"], k["seg_line"]
    data_pts = frame.to_data(P)
    data_pts[qpt[:t.N]] = data
    if closed:
        data_pts[Q] = data[0]
    prob = make_problem(P, data_pts, lay, tuple(seg_fam), fixed, u0, frame, knot_sign, tuple(free),
                   "cubic" if end_tangents == "cubic" else ("free" if end_tangents == "free" else "given"), "full",
                   lines=tuple(int(i) for i in np.flatnonzero(seg_line)))
    if t.pieces.periodic and lay.is_kappa.any():
        # curvature knots of a closed contour without breaks: a second start from the circles through
        # each knot and its neighbours, for the periodic cubic's curvature overshoots at the tips of
        # elongated contours; solve() takes the one with the smaller residual
        from .start import circle_start

        prob.alt_u0 = circle_start(prob, prob.u0)
    return prob


def _units_of(lay, scale):
    from .system import _units

    return _units(lay, scale)


def _topology(p0, closed, point_types, multiplicity, lines, kind) -> _Topology:
    """Phase 1: the point types, the straight spans (given, or inferred from collinear runs with
    ``kind="auto"``), corners, ends and breaks, and the curved pieces between breaks."""
    N = len(p0)  # distinct data points
    if closed and N < 3:
        raise InputError(f"a closed contour needs at least 3 points, got {N}")
    p = np.vstack([p0, p0[:1]]) if closed else p0
    n = len(p) - 1  # data spans
    types = parse_point_types(point_types, N, closed)
    if multiplicity is not None:
        m_in = np.asarray(multiplicity)
        if m_in.ndim != 1 or len(m_in) != N:
            raise InputError(f"multiplicity needs one entry per point ({N}), got {m_in.size}")
        for i, mi in enumerate(m_in.tolist()):
            if mi not in (1, 2):
                raise InputError(f"multiplicities must be 1 or 2: point {i} has {mi}")
            if mi == 2 and types[i] == "g2":
                types[i] = "g1"
        if not closed and (m_in[0] != 1 or m_in[-1] != 1):
            raise InputError("the end points have multiplicity 1 (eq. (4)): set m_0 = m_n = 1")
    line_set = parse_lines(lines, n)
    # point flags over the n + 1 points of the curve (point n is point 0 on a closed contour)
    tp = types + ([types[0]] if closed else [])
    corner = np.array([t == "corner" for t in tp])
    sine = point_sines(p, closed)
    if closed and np.all(np.abs(sine) <= _COLLINEAR):
        raise InputError("the points of the closed contour are collinear: it encloses nothing")
    if kind == "auto" and point_types is None and not line_set:
        # straight parts are inferred only where the topology is not given (point types or lines)
        line_set |= collinear_runs(sine, closed, corner[:N])
    line_span = np.zeros(n, bool)
    line_span[list(line_set)] = True
    # the point between two straight spans is a corner; a curved span between two breaks with no data
    # to bend it is straight (as in Spiro)
    before = np.r_[line_span[-1:] if closed else [False], line_span]  # span ending at point j is straight
    after = np.r_[line_span, line_span[:1] if closed else [False]]   # span starting at point j is straight
    corner |= before & after
    if closed:
        corner[0] = corner[n] = corner[0] | corner[n]
    end = np.zeros(n + 1, bool)
    if not closed:
        end[[0, n]] = True
    brk = corner | end | before | after
    joined = (before & ~corner)[:-1] | (after & ~corner)[1:]  # meets a straight span other than at a corner
    alone = ~line_span & brk[:-1] & brk[1:] & ~joined
    if alone.any() and not (n == 1 and not closed):
        line_span |= alone
        before = np.r_[line_span[-1:] if closed else [False], line_span]
        after = np.r_[line_span, line_span[:1] if closed else [False]]
        corner |= before & after
        brk = corner | end | before | after
    # the curved pieces between breaks (each gets its own cubic in _piece_starts)
    pieces = curved_pieces(n, closed, brk, set(np.flatnonzero(line_span).tolist()))
    sig = np.where(brk, np.nan, np.r_[sine, sine[:1]] if closed else sine)
    return _Topology(p, N, n, closed, tp, sine, line_span, before, after, corner, end, brk, pieces, sig)


def _typed_families(t: _Topology, kind, alpha, span_kinds, point_types, span_families):
    """Phase 2: the family of each data span: straight spans are clothoid spans; with ``kind="auto"``
    clothoids where the turning changes or vanishes and next to straight spans, log spirals elsewhere."""
    from ..families import curvature_mask, get_family

    p, n, sig, before, after, corner = t.p, t.n, t.sig, t.before, t.after, t.corner
    if kind == "auto":
        lo, hi = sig[:-1], sig[1:]
        zero = (lo == 0) | (hi == 0) | (np.abs(np.nan_to_num(lo, nan=1)) <= _COLLINEAR) | \
            (np.abs(np.nan_to_num(hi, nan=1)) <= _COLLINEAR)
        differ = np.isfinite(lo) & np.isfinite(hi) & (np.sign(lo) != np.sign(hi))
        # a piece that meets a straight span G2 must reach κ = 0: all its spans are clothoids
        near_line = np.zeros(n, bool)
        for run in t.pieces.runs:
            j0, j1 = run[0], (run[-1] + 1)
            if (before[j0] and not corner[j0]) or (after[j1] and not corner[j1]):
                near_line[run] = True
        clo = get_family("clothoid").key
        fams = np.where(zero | differ | near_line | t.line_span, clo, get_family("logspiral").key).tolist()
        overrides = span_families(p, "logspiral", span_kinds=span_kinds)  # checks the indices and names
        for i in (span_kinds or {}):
            fams[int(i)] = overrides[int(i)]
    else:
        fams = list(span_families(p, kind, alpha=alpha, span_kinds=span_kinds))
    for i in np.flatnonzero(t.line_span):
        fams[i] = get_family("clothoid").key
    return fams, curvature_mask(fams)


def _joins(t: _Topology, curv, segments, release):
    """Phase 3: segments per data span and their merges (sec. 6.2), and the double knots: a straight
    span meets a curved neighbour G2 through κ = 0 where the neighbour's family is a curvature family
    (and the point is not a corner or G1; that neighbour gets one segment more, unmerged: the freedom
    the G2 join needs), G1 (a double knot) otherwise."""
    n, N, closed, line_span, corner = t.n, t.N, t.closed, t.line_span, t.corner
    g1 = np.array([x == "g1" for x in t.tp])
    dbl = corner | g1
    bad = sorted(i for i in release if not 0 <= i < n)
    if bad:
        raise InputError(f"release: span {bad[0]} does not exist (spans are 0..{n - 1})")
    split = np.where(line_span, 1, segments)  # sec. 6.2: segments of equal arclength, merged unless released
    merged = np.array([segments > 1 and i not in release for i in range(n)])
    for j in np.flatnonzero((t.before | t.after)[: N if closed else n]).tolist():
        if corner[j] or (not closed and j == 0):
            continue
        c = (j - 1) % n if t.after[j] else j % n  # the curved span at point j
        if line_span[c]:
            continue
        if curv[c] and not g1[j]:
            split[c] += 1
            merged[c] = False  # the extra segment is the freedom the G2 join needs: not merged
        else:
            dbl[j] = True
    if closed:
        dbl[n] = dbl[0]
    return split, merged, dbl, g1


def _span_signs(t: _Topology, curv, fams):
    """Phase 4: the turning sign of every radius-family span (from the data where the points say
    it), with the checks that name a collinear triple, an inflection in a log-spiral span, or a log
    spiral that cannot leave a straight span to the side its turning allows; and each chord's
    direction."""
    p, n, N, closed, sig, line_span, corner = t.p, t.n, t.N, t.closed, t.sig, t.line_span, t.corner
    rad = ~curv
    lo, hi = sig[:-1], sig[1:]
    flat = rad & ((np.isfinite(lo) & (np.abs(lo) <= _COLLINEAR)) | (np.isfinite(hi) & (np.abs(hi) <= _COLLINEAR)))
    if flat.any():
        i = int(np.flatnonzero(flat)[0])
        jj = i if np.isfinite(lo[i]) and abs(lo[i]) <= _COLLINEAR else i + 1
        raise InputError(f"points {(jj - 1) % N}, {jj % N} and {(jj + 1) % N} are collinear: span {i} cannot "
                         f"pass through them without an inflection (make it a clothoid span)")
    differ = rad & np.isfinite(lo) & np.isfinite(hi) & (np.sign(lo) != np.sign(hi))
    if differ.any():
        i = int(np.flatnonzero(differ)[0])
        raise InputError(f"the data's turning direction changes between points {i} and {(i + 1) % N}: span {i} "
                         f"needs an inflection, which a log spiral cannot have (a clothoid span is needed there)")
    span_sign = np.where(rad, np.where(np.isfinite(lo), np.sign(np.nan_to_num(lo)), np.sign(np.nan_to_num(hi))), 0.0)
    # a log spiral meeting a straight span leaves (or reaches) it in the line's direction: that must lie
    # on the side of its chord its turning allows, or the span would need an inflection
    chord_dir = np.arctan2(*np.diff(p, axis=0).T[::-1])
    for j in np.flatnonzero((t.before | t.after)[: N if closed else n]).tolist():
        if not closed and j == 0:
            continue
        for c, line, start in (((j % n), (j - 1) % n, True), ((j - 1) % n, j % n, False)):
            if not line_span[line] or line_span[c] or curv[c] or span_sign[c] == 0 or corner[j]:
                continue
            dev = float(np.angle(np.exp(1j * (chord_dir[line] - chord_dir[c]))))
            sg = span_sign[c]
            bad = (dev * sg >= 0 and abs(dev) < np.pi / 2) if start else (dev * sg <= 0 and abs(dev) < np.pi / 2)
            if bad:
                raise InputError(
                    f"straight span {line} cannot be met by span {c} ({fams[c]}) at point {j % N}: from the line's "
                    f"direction the span would need an inflection; make span {c} a clothoid (kind='auto', or "
                    f"span_kinds={{{c}: 'clothoid'}}) or point {j % N} a corner")
    return span_sign, chord_dir


def _piece_starts(t: _Topology, split, merged, fams, chord_dir) -> dict:
    """Phase 5: the knots (data spans split into segments; data point j is knot point ``qpt[j]``) and
    their start values from one cubic per curved piece (clamped at straight spans), the straight
    spans' from their chords; tangent angles unwrapped along the whole curve (at a break the jump is
    the smallest turn)."""
    from .constraints import EqualLength, Merge

    p, n, line_span, before, after, corner = t.p, t.n, t.line_span, t.before, t.after, t.corner
    qpt = np.concatenate([[0], np.cumsum(split)])
    Q = int(qpt[-1])
    P = np.empty((Q + 1, 2))
    P[qpt] = p
    kappa_a = np.zeros(Q + 1)
    kappa_b = np.zeros(Q + 1)
    th_a = np.zeros(Q + 1)
    th_b = np.zeros(Q + 1)
    ds = np.zeros(Q)
    seg_fam = np.repeat(np.asarray(fams, dtype=object), split).tolist()
    seg_line = np.repeat(line_span, split)
    free, rows_len = [], []
    li = np.flatnonzero(line_span)
    ds[qpt[li]] = np.hypot(*(p[li + 1] - p[li]).T)
    th_a[qpt[li]] = chord_dir[li]
    th_b[qpt[li] + 1] = chord_dir[li]
    for run in t.pieces.runs:  # one cubic per piece, all its spans and segments at once
        run = np.asarray(run)
        pts_idx = np.r_[run[:1], run + 1]  # points along the run (on the n + 1 numbering)
        c0 = chord_dir[(run[0] - 1) % n] if before[run[0]] and not corner[run[0]] else None
        c1 = chord_dir[(run[-1] + 1) % n] if after[run[-1] + 1] and not corner[run[-1] + 1] else None
        cub = _piece_cubic(p[pts_idx], c0, c1, t.pieces.periodic)
        k = split[run]
        ua = np.repeat(cub.u[:-1], k)
        frac = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
        uu = np.r_[ua + np.repeat(np.diff(cub.u) / k, k) * frac, cub.u[-1]]  # segment boundaries
        g = (int(qpt[run[0]]) + np.arange(len(uu) - 1)) % Q  # global segment indices
        kap = cub.curvature(uu)
        th = cub.tangent_angles(uu)  # 2π offsets between pieces go in the unwrapping below
        kappa_a[g], kappa_b[g + 1] = kap[:-1], kap[1:]
        th_a[g], th_b[g + 1] = th[:-1], th[1:]
        ds[g] = cub.span_lengths(uu)
        inner = frac != 0
        if inner.any():
            P[g[inner]] = cub.position(uu[:-1][inner])
            free += g[inner].tolist()
        for i in run[k > 1].tolist():
            rows_len += [EqualLength(int(qpt[i]) + j) for j in range(int(split[i]) - 1)]
            if merged[i]:
                rows_len += [Merge(int(qpt[i]) + j) for j in range(int(split[i]) - 1)]
    free.sort()
    jump = np.zeros(Q + 1)
    jump[1:] = th_a[1:] - th_b[1:]
    want = np.angle(np.exp(1j * jump))
    corr = np.cumsum(want - jump)
    th_a = th_a + corr
    th_b[1:] = th_b[1:] + corr[:-1]
    return dict(qpt=qpt, Q=Q, P=P, kappa_a=kappa_a, kappa_b=kappa_b, th_a=th_a, th_b=th_b, ds=ds, seg_fam=seg_fam,
                seg_line=seg_line, free=free, rows_len=rows_len)


def _typed_start(t: _Topology, k: dict, dbl, span_sign, split, closed):
    """Phase 6: the layout over the knot points and the start vector (the pieces' cubics; a knot
    whose cubic curvature has the wrong sign or is near zero takes its circle's; clothoid spans the
    minimal G1 clothoid's values), and the sign each knot keeps."""
    from .constraints import Layout
    from .start import circumradius, clothoid_g1_start

    corner = t.corner
    qpt, Q, P, free, seg_fam, seg_line = k["qpt"], k["Q"], k["P"], k["free"], k["seg_fam"], k["seg_line"]
    m = np.ones(Q + 1, int)
    tm = np.ones(Q + 1, int)
    m[qpt] = np.where(dbl, 2, 1)
    tm[qpt] = np.where(corner, 2, 1)
    m[[0, Q]] = 1
    tm[[0, Q]] = 1
    lay = Layout.for_families(tuple(m.tolist()), tuple(seg_fam), tuple(free), tuple(tm.tolist()), closed)
    K = lay.K
    ka_idx, kb_idx = lay.span_radii()
    kap_knot = np.empty(K + 1)
    kap_knot[ka_idx] = k["kappa_a"][:-1]
    kap_knot[kb_idx] = k["kappa_b"][1:]
    kap_knot[ka_idx[seg_line]] = 0.0
    kap_knot[kb_idx[seg_line]] = 0.0
    if closed and not corner[0] and (seg_line[0] or seg_line[-1]):
        kap_knot[[0, K]] = 0.0  # the seam is one point: a straight span at either side sets both knots
    seg_sign = np.repeat(span_sign, split)
    need = np.zeros(K + 1)
    need[ka_idx] = np.where(seg_sign != 0, seg_sign, need[ka_idx])
    need[kb_idx] = np.where(seg_sign != 0, seg_sign, need[kb_idx])
    if np.any(need != 0):
        ptk = np.empty(K + 1, int)
        ptk[ka_idx], ptk[kb_idx] = np.arange(Q), np.arange(1, Q + 1)
        lo = np.clip(ptk - 1, 0, Q - 2) if not closed else ptk - 1
        i0, i1, i2 = lo % Q, (lo + 1) % Q, (lo + 2) % Q
        circ = np.abs(circumradius(P[i0], P[i1], P[i2]))
        circ = np.where(np.isfinite(circ), circ, 1.0)
        bad = (need != 0) & (~np.isfinite(kap_knot) | (kap_knot * need <= 0) | (np.abs(kap_knot) * 1e3 * circ < 1))
        kap_knot = np.where(bad, need / circ, kap_knot)
    u0 = np.empty(lay.size)
    with np.errstate(divide="ignore"):
        u0[: K + 1] = np.where(lay.is_kappa, kap_knot, 1.0 / kap_knot)
    u0[lay.ds(np.arange(Q))] = k["ds"]
    ta, tb = lay.span_thetas()
    u0[ta] = k["th_a"][:-1]
    u0[tb] = k["th_b"][1:]
    if free:
        x, y = lay.point_xy(np.arange(len(free)))
        u0[x], u0[y] = P[free].T
    u0 = clothoid_g1_start(u0, P, lay, seg_fam, np.flatnonzero(seg_line))  # clothoid spans: minimal G1 fits
    knot_sign = np.zeros(K + 1)
    knot_sign[ka_idx] = np.where(seg_sign != 0, seg_sign, knot_sign[ka_idx])
    knot_sign[kb_idx] = np.where(seg_sign != 0, seg_sign, knot_sign[kb_idx])
    return lay, u0, knot_sign


def _typed_rows(t: _Topology, k: dict, lay, u0, dbl, span_sign, end_tangents, clamp, data, user_rows_of) -> list:
    """Phase 7: the rows: straight spans (κ = 0 at both ends), the open ends and the sides of corners
    not taken by a straight span (the piece cubic's tangent, or the given ones), the seam, the user's
    and the segments' (equal lengths, merges)."""
    from .constraints import CURVATURE_K, TANGENT, ConstraintRow, Seam, resolve

    p, n, N, closed, corner, end, before, after = t.p, t.n, t.N, t.closed, t.corner, t.end, t.before, t.after
    qpt, Q, th_a, th_b, seg_line = k["qpt"], k["Q"], k["th_a"], k["th_b"], k["seg_line"]
    kappa_a, kappa_b = k["kappa_a"], k["kappa_b"]
    ka_idx, kb_idx = lay.span_radii()
    zero_k = sorted({int(j) for j in np.r_[ka_idx[seg_line], kb_idx[seg_line]]})
    rows = [ConstraintRow(CURVATURE_K, (j,), (0.0,), f"zero curvature of a straight span at knot {j}", "rho")
            for j in zero_k]
    ends = []
    if end_tangents != "free":
        # open ends and the sides of corners not taken by a straight span: the piece cubic's tangent
        for j in range(n + 1):
            jq = int(qpt[j])
            side = " (after)" if corner[j] else ""
            if j < n and (end[j] or corner[j]) and not after[j]:
                a = clamp[0] if clamp is not None and end[j] else _end_tangent(p, j, +1, float(th_a[jq]),
                                                                                 span_sign, kappa_a[jq], closed)
                ends.append(ConstraintRow(TANGENT, (int(lay.theta(jq)),), (a,), f"tangent at point {j % N}{side}",
                                          "theta"))
            side = " (before)" if corner[j] else ""
            if j > 0 and (end[j] or corner[j]) and not before[j]:
                a = clamp[1] if clamp is not None and end[j] else _end_tangent(p, j, -1, float(th_b[jq]),
                                                                                 span_sign, kappa_b[jq], closed)
                idx = int(lay.theta(jq)) - (1 if corner[j] and j < n else 0)
                ends.append(ConstraintRow(TANGENT, (idx,), (a,), f"tangent at point {j % N}{side}", "theta"))
    elif clamp is not None:
        raise InputError("end_tangents: give two angles or 'cubic' / 'free', not both")
    seam = []
    if closed and not corner[0]:
        W = float(u0[lay.theta(Q)] - u0[lay.theta(0)])
        W = 2 * np.pi * round(W / (2 * np.pi))
        scale = float(np.mean(np.hypot(*np.diff(data if not closed else np.vstack([data, data[:1]]), axis=0).T)))
        seam = Seam("g1" if dbl[0] else "g2", W, scale).rows(lay)
    user = user_rows_of(lay, qpt)
    return rows + ends + seam + resolve(list(user) + k["rows_len"], lay)


def _typed_checks(t: _Topology, k: dict, lay, u0, rows, knot_sign, units) -> list:
    """Phase 8: a pinned radius or curvature of the wrong sign is named before any count of equations;
    then the count; then the pins set in the start (tangents on the branch nearest it; ``u0`` is
    changed in place).  Returns the rows as solved."""
    for r in rows:
        if r.kind.name in ("radius", "curvature", "radius_k", "curvature_k"):
            j, value = r.cols[0], r.params[0]
            kap = 1.0 / value if r.kind.name.startswith("radius") else value
            if knot_sign[j] != 0 and kap != 0 and np.sign(kap) != knot_sign[j]:
                turn = "left (counter-clockwise)" if knot_sign[j] > 0 else "right (clockwise)"
                raise InputError(f"{r.label} is {value:g}, but the curve turns {turn} there: radii and curvatures "
                                 f"carry the turning's sign, use {-value:g}")
    n_eq, n_unk = 3 * k["Q"] + len(rows), lay.size
    if n_eq > n_unk:
        named = "; ".join(r.label for r in rows)
        hint = "make a point 'g1' or a corner" if t.closed else "use end_tangents='free', or make a point 'g1'"
        raise InputError(f"too many constraints: {n_eq} equations for {n_unk} unknowns ({named}); remove "
                         f"{n_eq - n_unk} constraint(s), or {hint}")
    fixed = []
    for r in rows:
        j = r.cols[0]
        if r.kind.name == "tangent":
            a = r.params[0]
            a += 2 * np.pi * np.round((u0[j] - a) / (2 * np.pi))
            r = type(r)(r.kind, r.cols, (a,), r.label, r.target)
            u0[j] = a
        elif r.kind.name in ("radius", "curvature", "radius_k", "curvature_k"):
            value = r.params[0]
            if r.kind.name == "curvature_k":
                u0[j] = value / units[j]
            else:
                kap = 1.0 / value if r.kind.name.startswith("radius") else value
                u0[j] = (kap if lay.kind(j) == "kappa" else 1.0 / kap) / units[j]
        fixed.append(r)
    return fixed
