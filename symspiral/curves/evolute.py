"""The evolute of a log-spiral spline, exact (Kuroda et al. 1998, eq. (14)), see :mod:`.associated`;
where a curve crosses itself (:func:`self_crossings`, on a sampled polyline: :func:`polyline_crossings`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import InputError

from .pieces import _HALF_PI, Singularity, _normal, _require_logspiral, _scale, _span_ends, sub_spline

# ---------------------------------------------------------------------------------- evolute
@dataclass(frozen=True, eq=False)
class Evolute(Spline):
    """The evolute of a log-spiral spline, exact, as a log-spiral :class:`Spline` (eq. (14)).

    Parametrized by its own arclength σ from the centre of curvature at the original's first point;
    its length is Σ|Δρ_i|.  Besides the ``Spline`` fields:

    Attributes
    ----------
    singularities : tuple of Singularity
        Cusps (the original radius has an extremum at that knot) and corners (circular spans).
        At such a knot ``theta`` holds the heading *leaving* it.
    source_s : ndarray
        Original arclength at each knot of the evolute.
    source_sigma : ndarray
        Evolute arclength σ at every knot of the *original* (constant over circular spans).

    Notes
    -----
    ``to_json`` writes the plain spline (the extra attributes are recomputed by calling
    :func:`evolute` again).
    """

    singularities: tuple = ()
    source_s: np.ndarray = None
    source_sigma: np.ndarray = None
    original_s: np.ndarray = None

    @property
    def cusps(self) -> tuple:
        """The singularities of kind ``"cusp"``."""
        return tuple(x for x in self.singularities if x.kind == "cusp")

    def sigma(self, s) -> np.ndarray:
        """Evolute arclength σ(s) at original arclength s (piecewise linear: dσ = |Δρ/Δs| ds)."""
        return np.interp(np.asarray(s, float), self.original_s, self.source_sigma)

    def s_of_sigma(self, sigma) -> np.ndarray:
        """Original arclength at evolute arclength σ (the start of a circular span at a corner).

        Linear on each evolute span (dσ = |dρ/ds| ds, constant on a log-spiral span), from the start
        to the end of the original span it comes from: across a corner the original's circular spans
        lie between two evolute spans, so one interpolation over the knots would stretch them in."""
        sig = np.asarray(sigma, float)
        s0 = np.asarray(self.source_s[:-1], float)  # start of the original span of each evolute span
        orig = np.asarray(self.original_s, float)
        s1 = orig[np.minimum(np.searchsorted(orig, s0) + 1, len(orig) - 1)]  # its end
        m = np.clip(np.searchsorted(self.s, sig, side="left") - 1, 0, self.n_spans - 1)
        frac = (sig - self.s[m]) / np.asarray(self.ds, float)[m]
        return s0[m] + frac * (s1[m] - s0[m])

    @property
    def branches(self) -> tuple:
        """The G1 pieces between cusps and corners, each an ordinary :class:`Spline`."""
        cuts = [0]
        sk = self.s
        for x in self.singularities:
            if x.kind in ("cusp", "corner"):
                j = int(np.argmin(np.abs(sk - float(self.sigma(x.s)))))
                if 0 < j < self.n_spans and j not in cuts:
                    cuts.append(j)
        cuts = sorted(cuts) + [self.n_spans]
        return tuple(sub_spline(self, a, b) for a, b in zip(cuts[:-1], cuts[1:]))


def _gaps(spline: Spline, rtol: float):
    """Knots where the centre of curvature jumps (a radius or heading jump of the original)."""
    (p0, th0, r0), (p1, th1, r1) = _span_ends(spline)
    e0 = p0 + r0[:, None] * _normal(th0)
    e1 = p1 + r1[:, None] * _normal(th1)
    jump = np.hypot(*(e0[1:] - e1[:-1]).T)
    return [int(i) + 1 for i in np.flatnonzero(jump > rtol * _scale(spline))], e0, e1, th0, th1


def evolute_components(spline: Spline, *, rtol: float = 1e-10) -> tuple:
    """The evolute as one :class:`Evolute` per connected component.

    The evolute is disconnected at the knots where the centre of curvature jumps (a double knot
    with a radius jump, eqs. (4)–(5), or a corner); elsewhere see :func:`evolute`.  A closed
    contour is opened at its first such knot, so the component across its seam is one piece.
    """
    _require_logspiral(spline, "evolute")
    gaps = _gaps(spline, rtol)[0]
    if getattr(spline, "closed", False) and gaps:  # a closed contour: open it at its first gap
        from .geometry import split

        g0 = gaps[0]
        opened = split(spline, float(spline.s[g0]))
        n = spline.n_spans
        gaps = _gaps(opened, rtol)[0]
        cuts = [0] + gaps + [n]
        return tuple(
            _evolute_connected(sub_spline(opened, a, b) if (a, b) != (0, n) else opened, rtol, (a + g0) % n,
                               float(spline.s[(a + g0) % n]))
            for a, b in zip(cuts[:-1], cuts[1:])
        )
    cuts = [0] + gaps + [spline.n_spans]
    return tuple(
        _evolute_connected(sub_spline(spline, a, b) if (a, b) != (0, spline.n_spans) else spline, rtol, a,
                           float(spline.s[a]))
        for a, b in zip(cuts[:-1], cuts[1:])
    )


def evolute(spline: Spline, *, rtol: float = 1e-10) -> Evolute:
    r"""The evolute of a log-spiral spline, exactly, as a log-spiral spline (Kuroda et al. sec. 5).

    Eq. (14): r_E(s) = r(s) + ρ(s) N(s).  Span i (radius ρ_a → ρ_b over Δs, rate k = Δρ/Δs)
    becomes an evolute span of arclength |Δρ|, radius |k|ρ_a → |k|ρ_b (so the same rate k), heading
    θ + sgn(k) π/2, starting at the centre of curvature r + ρ_a N.

    Parameters
    ----------
    spline : Spline
        All spans log spirals, the evolute connected (no radius jump at a double knot).
    rtol : float
        Relative tolerance deciding that two radii (or two centres) are the same: below it a knot of
        the evolute is simple (its rate does not jump), a span counts as circular when
        |Δρ| ≤ 1e-12 max|ρ|.

    Returns
    -------
    Evolute
        A :class:`Spline` with its :attr:`~Evolute.singularities` (cusps, corners); closed
        (``closed=True``, last point the first) when the spline is a closed contour whose centre of
        curvature is continuous across the seam (a G2 seam).

    Raises
    ------
    InputError
        A span is not a log spiral; the evolute is disconnected (use :func:`evolute_components`);
        every span is circular (the evolute is one point).

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> a = np.linspace(0.0, 2.0, 5); r = np.exp(0.3 * a)
    >>> sp = ss.interpolate(np.c_[r * np.cos(a), r * np.sin(a)])
    >>> ev = evolute(sp)
    >>> bool(np.isclose(ev.length, np.sum(np.abs(np.diff(sp.rho)))))
    True
    """
    _require_logspiral(spline, "evolute")
    gaps = _gaps(spline, rtol)[0]
    if gaps:
        i = gaps[0]
        raise InputError(
            f"the evolute is disconnected at point {i}: the centre of curvature jumps there (the radius "
            f"jumps at that double knot, or the tangent at a corner); use evolute_components(spline) for its pieces"
        )
    return _evolute_connected(spline, rtol, 0, 0.0)


def _evolute_connected(spline: Spline, rtol: float, knot_offset: int, s_offset: float) -> Evolute:
    """Evolute of a spline whose centre of curvature is continuous; knots and arclengths in the
    records are shifted by ``knot_offset`` / ``s_offset`` (a component of a larger spline)."""
    n = spline.n_spans
    ra, rb = spline.span_radii()
    drho = rb - ra
    k = drho / spline.ds
    (p0, th0, r0), (p1, th1, r1) = _span_ends(spline)
    e0 = p0 + r0[:, None] * _normal(th0)
    e1 = p1 + r1[:, None] * _normal(th1)
    flat = np.abs(drho) <= 1e-12 * float(np.max(np.abs(spline.rho)))
    keep = np.flatnonzero(~flat)
    if len(keep) == 0:
        c = e0[0]
        raise InputError(
            f"every span is a circular arc: the evolute collapses to the single point ({c[0]:.6g}, {c[1]:.6g}), "
            f"the centre of the circle"
        )
    sg = np.sign(k[keep])
    ak = np.abs(k[keep])
    length_e = np.abs(drho[keep])
    rho_a = ak * ra[keep]
    rho_b = ak * rb[keep]
    head0 = th0[keep] + sg * _HALF_PI
    head1 = th1[keep] + sg * _HALF_PI

    pts = np.vstack([e0[keep], e1[keep[-1]][None, :]])
    theta = np.concatenate([head0, [head1[-1]]])
    # a closed contour whose centre of curvature is continuous across the seam has a closed evolute
    closed = bool(getattr(spline, "closed", False)) and \
        float(np.hypot(*(e0[0] - e1[-1]))) <= rtol * _scale(spline)
    rho = [rho_a[0]]
    mult = [1]
    sing = []
    orig_s = spline.s + s_offset
    for j in range(len(keep) - 1):
        i, i2 = keep[j], keep[j + 1]
        knot = int(i + 1)
        same_rate = abs(rho_b[j] - rho_a[j + 1]) <= rtol * max(abs(rho_b[j]), abs(rho_a[j + 1]))
        if i2 > i + 1:
            turn = float(th0[i2] - th1[i])
            jump = float(head0[j + 1] - head1[j])
            sing.append(Singularity(
                "corner", float(orig_s[knot]), tuple(map(float, e1[i])), knot + knot_offset,
                f"spans {i + knot_offset + 1}..{i2 + knot_offset - 1} are circular arcs: their evolute is "
                f"one point, where the evolute's heading jumps by {jump:.6g} rad (the arcs turn "
                f"{turn:.6g} rad"
                + ("; the radius has an extremum over them, so the evolute also reverses)" if sg[j] != sg[j + 1]
                   else ")"),
            ))
        elif sg[j] != sg[j + 1]:
            sing.append(Singularity(
                "cusp", float(orig_s[knot]), tuple(map(float, e1[i])), knot + knot_offset,
                f"the radius of curvature has an extremum at point {knot + knot_offset} "
                f"(rho = {rb[i]:.6g}): the evolute has a cusp there",
            ))
        if same_rate and i2 == i + 1:
            rho.append(0.5 * (rho_b[j] + rho_a[j + 1]))
            mult.append(1)
        else:
            rho.extend([rho_b[j], rho_a[j + 1]])
            mult.append(2)
    rho.append(rho_b[-1])
    mult.append(1)
    if closed:
        pts[-1] = pts[0]
        i, i2 = keep[-1], keep[0]
        if i2 > 0 or i < n - 1:  # circular spans about the seam: the evolute turns at their centre
            sing.append(Singularity(
                "corner", float(orig_s[0]), tuple(map(float, pts[0])), knot_offset,
                "circular arcs about the seam of the closed contour: their evolute is one point, where "
                "the evolute's heading jumps"))
        elif sg[-1] != sg[0]:
            sing.append(Singularity(
                "cusp", float(orig_s[0]), tuple(map(float, pts[0])), knot_offset,
                f"the radius of curvature has an extremum at the seam (point 0, rho = {ra[0]:.6g}): the "
                f"evolute has a cusp there"))

    sigma_knots = np.concatenate([[0.0], np.cumsum(np.where(flat, 0.0, np.abs(drho)))])
    source_s = np.concatenate([orig_s[keep], [orig_s[keep[-1] + 1]]])
    return Evolute(
        points=pts,
        rho=np.asarray(rho, float),
        ds=length_e,
        theta=theta,
        multiplicity=tuple(mult),
        families=("logspiral",) * len(keep),
        closed=closed,
        singularities=tuple(sing),
        source_s=source_s,
        source_sigma=sigma_knots,
        original_s=orig_s.copy(),
    )


# ---------------------------------------------------------------------------------- crossings
_U = np.finfo(float).eps


def polyline_crossings(points) -> tuple:
    """Where a polyline crosses itself: the pairs of its segments that cross properly.

    Segments are binned on a uniform grid whose cell is the largest segment's bounding-box side, so
    each segment falls in at most 2 x 2 cells; only segments that share a cell are tested, after one
    sort of the cell keys, with no Python loop over segments.  That is O(m log m) for m segments of
    comparable length (a polyline sampled evenly in arclength); a few long segments among many short
    ones make the cells coarse and cost more.

    The test is the orientation one: segments ``p0 p1`` and ``q0 q1`` cross when q0, q1 lie strictly
    on opposite sides of the line ``p0 p1`` and p0, p1 strictly on opposite sides of ``q0 q1``.  An
    orientation within its rounding bound (8 eps |p1 − p0| |q − p0|) counts as zero, so segments that
    meet at an end point, touch or overlap collinearly, to rounding, do not cross; segments next to
    each other in the polyline (which share a point) are not tested.  Non-finite points break the
    polyline.

    Parameters
    ----------
    points : (m + 1, 2) array_like

    Returns
    -------
    i, j : ndarray of int
        Segment indices (segment k runs from point k to point k + 1), i < j, sorted.
    u, v : ndarray
        Where on them the crossing is: the point is ``P[i] + u (P[i+1] − P[i])`` = ``P[j] + v (P[j+1] − P[j])``.
    """
    P = np.asarray(points, float).reshape(-1, 2)
    empty = (np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0))
    if len(P) < 4:
        return empty
    a, b = P[:-1], P[1:]
    seg = np.flatnonzero(np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1))
    if len(seg) < 2:
        return empty
    a, b = a[seg], b[seg]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    h = float(np.max(hi - lo))
    if not h > 0:
        return empty
    origin = lo.min(axis=0)
    c0 = np.floor((lo - origin) / h).astype(np.int64)
    c1 = np.floor((hi - origin) / h).astype(np.int64)
    c1 = np.minimum(c1, c0 + 1)  # a side of exactly h, rounded up: its box still spans two cells
    ny = int(c1[:, 1].max()) + 2
    # every (segment, cell) entry: the 2 x 2 block at c0, less the cells beyond c1
    dx, dy = np.array([0, 1, 0, 1]), np.array([0, 0, 1, 1])
    cx, cy = c0[:, 0, None] + dx, c0[:, 1, None] + dy
    inside = (cx <= c1[:, 0, None]) & (cy <= c1[:, 1, None])
    owner = np.broadcast_to(np.arange(len(seg))[:, None], inside.shape)[inside]
    key = (cx * ny + cy)[inside]
    order = np.lexsort((owner, key))
    key, owner = key[order], owner[order]
    # the pairs within each cell: entry p with each later entry of its cell
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], len(key)]
    size = ends - starts
    after = np.repeat(ends, size) - np.arange(len(key)) - 1  # entries after p in its cell
    total = int(after.sum())
    if total == 0:
        return empty
    first = np.repeat(np.arange(len(key)), after)
    step = np.arange(total) - np.repeat(np.cumsum(after) - after, after) + 1
    I, J = owner[first], owner[first + step]
    I, J = np.minimum(I, J), np.maximum(I, J)
    pair = np.unique(I.astype(np.int64) * len(seg) + J)  # a pair sharing two cells, tested once
    I, J = pair // len(seg), pair % len(seg)
    keep = seg[J] > seg[I] + 1  # neighbours in the polyline share a point
    I, J = I[keep], J[keep]
    # the orientation test
    p0, p1, q0, q1 = a[I], b[I], a[J], b[J]
    ep, eq = p1 - p0, q1 - q0

    def orient(e, base, x):
        w = x - base
        d = e[:, 0] * w[:, 1] - e[:, 1] * w[:, 0]
        bound = 8 * _U * np.hypot(e[:, 0], e[:, 1]) * np.hypot(w[:, 0], w[:, 1])
        return np.where(np.abs(d) > bound, d, 0.0)

    d1, d2 = orient(ep, p0, q0), orient(ep, p0, q1)
    d3, d4 = orient(eq, q0, p0), orient(eq, q0, p1)
    hit = (d1 * d2 < 0) & (d3 * d4 < 0)
    I, J = I[hit], J[hit]
    u, v = d3[hit] / (d3[hit] - d4[hit]), d1[hit] / (d1[hit] - d2[hit])
    o = np.lexsort((seg[J], seg[I]))
    return seg[I][o], seg[J][o], u[o], v[o]


def self_crossings(E: Spline, *, samples: int = 0, per_span: int = 8) -> tuple:
    """Where the curve ``E`` (a spline, e.g. an evolute) crosses itself, from its sampled polyline.

    ``samples`` points evenly in arclength (by default 16 per span, at least 256), with ``per_span``
    more on every span (a short span between cusps, a swallowtail, is resolved too) and every knot,
    are joined by chords (:func:`polyline_crossings`).  A crossing of the curve nearer a tangency
    than the chords' sag (1/8 of a chord squared over the radius) may be missed or, at a cusp whose
    branches leave on the same side, seen where the chords cut each other: a crossing of two of the
    four chords next to one cusp of ``E`` (a knot where its heading reverses) is therefore not
    reported.

    Returns
    -------
    tuple of (sigma_1, sigma_2, (x, y))
        The arclengths along ``E`` (σ_1 < σ_2) and the point of each crossing, in order of σ_1.
    """
    if not isinstance(E, Spline):
        raise InputError(f"self_crossings needs a Spline, not {type(E).__name__}")
    m = int(samples) if samples else max(256, 16 * E.n_spans)
    if m < 4 or int(per_span) < 1:
        raise InputError(f"self_crossings: samples must be at least 4 and per_span at least 1, not "
                         f"{samples!r} and {per_span!r}")
    sk = np.asarray(E.s, float)
    frac = np.arange(int(per_span)) / int(per_span)
    own = (sk[:-1, None] + frac * np.asarray(E.ds, float)[:, None]).ravel()
    s = np.union1d(np.union1d(np.linspace(0.0, float(E.length), m), own), sk)
    P = E.position(s)
    i, j, u, v = polyline_crossings(P)
    # E's cusps: inner knots where the heading reverses (read just before and just after the knot)
    inner = sk[1:-1]
    eps = 1e-9 * float(E.length)
    th = E.tangent_angle(np.concatenate([inner - eps, inner + eps])) if inner.size else np.zeros(0)
    turn = np.angle(np.exp(1j * (th[inner.size:] - th[:inner.size])))
    cusp = np.searchsorted(s, inner[np.abs(np.abs(turn) - np.pi) <= 1e-6])  # their sample indices
    if cusp.size:  # segment k runs from sample k to k + 1: the four next to a cusp at c are c-2 … c+1
        near_i = (i[:, None] >= cusp - 2) & (i[:, None] <= cusp + 1)
        near_j = (j[:, None] >= cusp - 2) & (j[:, None] <= cusp + 1)
        ok = ~np.any(near_i & near_j, axis=1)
        i, j, u, v = i[ok], j[ok], u[ok], v[ok]
    s1 = s[i] + u * (s[i + 1] - s[i])
    s2 = s[j] + v * (s[j + 1] - s[j])
    pts = P[i] + u[:, None] * (P[i + 1] - P[i])
    return tuple((float(x), float(y), (float(p[0]), float(p[1]))) for x, y, p in zip(s1, s2, pts))
