"""Starting values of the spline's Newton iteration (Kuroda et al. 1998, sec. 3.2).

Newton starts from the tangent angles, radii of curvature and span arclengths of the cubic C²
interpolant of the data (not-a-knot, or clamped to given end tangents), repaired where a span that
cannot inflect would start with the wrong turning; a single span starts from the circular arc its
given end tangents or radii describe (the Baumgarten–Farin case).  Clothoid spans then start from
the minimal G1 Hermite clothoid between their points and start tangents (:func:`clothoid_g1_start`,
Bertolazzi–Frego), so Newton starts next to the fair, non-looping branch.  The end-tangent rule of
``end_tangents="cubic"`` lives here too: where the cubic inflects in an end span, the tangent of the
circle through the three end points replaces the cubic's.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..numeric.cubic import cubic_interpolant

__all__ = ["cubic_start", "two_point_start", "end_sides_ok", "circle_end_tangents", "end_tangent_side_check",
           "circumradius", "wrap_angle", "clothoid_g1_start", "circle_tangents"]

TWO_PI = 2.0 * np.pi


def wrap_angle(a):
    return (a + np.pi) % TWO_PI - np.pi


def circumradius(p0, p1, p2):
    """Signed radius (positive turning left) of the circles through rows of p0, p1, p2 ((m, 2) each)."""
    d1, d2, d3 = p1 - p0, p2 - p1, p2 - p0
    a, b, c = (np.hypot(d[..., 0], d[..., 1]) for d in (d1, d2, d3))
    cross = d1[..., 0] * d3[..., 1] - d1[..., 1] * d3[..., 0]
    with np.errstate(divide="ignore"):
        return a * b * c / (2.0 * cross)


def end_sides_ok(p, span_sign, a0, a1):
    """Whether the end tangents leave p_0 to the outer side of the first chord and reach p_n from
    the inner side of the last, as a span without inflection does (turning below π)."""
    s_first, s_last = float(span_sign[0]), float(span_sign[-1])
    d0, d1 = p[1] - p[0], p[-1] - p[-2]
    s0 = wrap_angle(a0 - np.arctan2(d0[1], d0[0]))
    s1 = wrap_angle(a1 - np.arctan2(d1[1], d1[0]))
    ok0 = s_first == 0 or not (s0 * s_first >= 0 and abs(s0) < np.pi / 2)
    ok1 = s_last == 0 or not (s1 * s_last <= 0 and abs(s1) < np.pi / 2)
    return ok0, ok1


def _circumcentre(q0, q1, q2):
    d = 2.0 * ((q1 - q0)[0] * (q2 - q0)[1] - (q1 - q0)[1] * (q2 - q0)[0])
    a2, b2 = (q1 - q0) @ (q1 - q0), (q2 - q0) @ (q2 - q0)
    return q0 + np.array([(q2 - q0)[1] * a2 - (q1 - q0)[1] * b2, (q1 - q0)[0] * b2 - (q2 - q0)[0] * a2]) / d


def circle_end_tangents(p, sigma0, sigma1):
    """Tangent angles at p_0 and p_n of the circles through the first and the last three points."""
    out = []
    for q, (q0, q1, q2), sigma in ((p[0], p[:3], sigma0), (p[-1], p[-3:], sigma1)):
        r = q - _circumcentre(q0, q1, q2)
        out.append(float(np.arctan2(sigma * r[0], -sigma * r[1])))  # r rotated by σ·90°
    return out


def end_tangent_side_check(p, span_sign, a0, a1):
    """User-given end tangents must not force an inflection into an end span."""
    ok0, ok1 = end_sides_ok(p, span_sign, a0, a1)
    n = len(p) - 1
    if not ok0:
        raise InputError(
            "the end tangent at point 0 points to the inner side of the first chord: with this turning "
            "direction span 0 would need an inflection (a clothoid span)"
        )
    if not ok1:
        raise InputError(
            f"the end tangent at point {n} points to the outer side of the last chord: span {n - 1} "
            "would need an inflection (a clothoid span)"
        )


def two_point_start(p, rows, lay, scale: float = 1.0):
    """Initial values for one span from whatever two end values are given (Baumgarten–Farin case).

    ``p`` is in the solve frame, ``rows`` in the data's units (``scale``: the frame's length unit)."""
    chord = p[1] - p[0]
    c = float(np.hypot(*chord))
    phi = float(np.arctan2(chord[1], chord[0]))
    given_t = {r.cols[0]: r.params[0] for r in rows if r.kind.name == "tangent"}
    given_r = {}
    for r in rows:
        if r.kind.name == "radius":
            given_r[r.cols[0]] = r.params[0] / scale
        elif r.kind.name == "curvature":
            given_r[r.cols[0]] = 1.0 / (r.params[0] * scale)
    th0, th1 = lay.theta(0), lay.theta(1)
    if th0 in given_t or th1 in given_t:
        a0 = given_t.get(th0)
        a1 = given_t.get(th1)
        dev0 = wrap_angle(a0 - phi) if a0 is not None else None
        dev1 = wrap_angle(a1 - phi) if a1 is not None else None
        if dev0 is not None and dev1 is not None:
            if dev0 * dev1 >= 0:
                raise InputError(
                    "the two end tangents lie on the same side of the chord: the span needs an inflection "
                    "(a clothoid span), a log spiral cannot have one"
                )
            sigma = 1 if dev1 > 0 else -1
            half = 0.5 * (abs(dev0) + abs(dev1))
        else:
            dev = dev0 if dev0 is not None else -dev1
            if dev == 0:
                raise InputError("the end tangent points along the chord: no spiral turns from it to the other point")
            sigma = -1 if dev > 0 else 1
            half = abs(dev)
        radius = sigma * c / (2.0 * np.sin(min(half, 0.49 * TWO_PI / 2)))
    elif given_r:
        vals = list(given_r.values())
        if len({np.sign(v) for v in vals}) > 1:
            raise InputError("the two radii have opposite signs: that is an inflection, not a log spiral")
        radius = float(np.mean(vals))
        sigma = int(np.sign(radius))
        if c > 2 * abs(radius):
            radius = sigma * 0.51 * c
        half = float(np.arcsin(min(1.0, c / (2 * abs(radius)))))
    else:
        raise InputError(
            "a single span needs two of its end tangents and radii: pass end_tangents=(a0, a1), "
            "or tangents={...} / radii={...} for the two end points"
        )
    u = np.empty(lay.size)
    u[: lay.K + 1] = radius
    u[lay.ds(0)] = 2.0 * abs(radius) * half
    u[th0] = phi - sigma * half
    u[th1] = phi + sigma * half
    return u, sigma


def cubic_start(p, lay, span_sign, clamp, cub=None, u_knots=None):
    """Initial values measured on the cubic C² interpolant (Kuroda et al. sec. 3.2).

    A knot next to a span that cannot inflect must have that span's turning sign and a finite
    radius: where the cubic's curvature disagrees (or is nearly zero) the circle through the three
    nearest points gives the start instead.  Returns the start and whether that repair was needed
    at the first and the last point.
    """
    if cub is None:
        cub = cubic_interpolant(p, end_tangents=clamp)
        u_knots = cub.u
    theta = cub.tangent_angles(u_knots)
    kap_pts = cub.curvature(u_knots)
    ds = cub.span_lengths(u_knots)
    n = lay.n
    ia, ib = lay.span_radii()
    kap = np.empty(lay.K + 1)
    kap[ia] = kap_pts[:-1]
    kap[ib] = kap_pts[1:]
    need = np.zeros(lay.K + 1)
    need[ia] = np.where(span_sign != 0, span_sign, need[ia])
    need[ib] = np.where(span_sign != 0, span_sign, need[ib])
    bad = np.zeros(lay.K + 1, bool)
    if np.any(need != 0):
        pt = np.empty(lay.K + 1, int)
        pt[ia], pt[ib] = np.arange(n), np.arange(1, n + 1)
        lo = np.clip(pt - 1, 0, n - 2)
        circ = np.abs(circumradius(p[lo], p[lo + 1], p[lo + 2]))
        bad = (need != 0) & (~np.isfinite(kap) | (kap * need <= 0) | (np.abs(kap) * 1e3 * circ < 1))
        kap = np.where(bad, need / circ, kap)
    u = np.empty(lay.size)
    is_k = lay.is_kappa
    with np.errstate(divide="ignore"):
        u[: lay.K + 1] = np.where(is_k, kap, 1.0 / kap)
    u[lay.ds(np.arange(n))] = ds
    u[lay.theta(np.arange(n + 1))] = theta
    if lay.free_points:
        x, y = lay.point_xy(np.arange(len(lay.free_points)))
        u[x], u[y] = p[list(lay.free_points)].T
    return u, (bool(bad[0]), bool(bad[-1]))




def circle_tangents(p: np.ndarray) -> np.ndarray:
    """Tangent angles at the interior points p_i (shape (n − 1,)), near those of the circles through
    p_{i−1}, p_i, p_{i+1}: on a circle the tangent at p_i is h_{i−1} + τ_i φ_{i−1} / (φ_{i−1} + φ_i),
    h the chords' headings, τ the turn between them and φ the arcs' central angles; the chord lengths
    stand for the arcs here (exact for equal chords).  At a near-reversal this is a hairpin's tangent,
    across the chords, where a cubic's tangent can send the next span round a loop."""
    d1, d2 = p[1:-1] - p[:-2], p[2:] - p[1:-1]
    h1 = np.arctan2(d1[:, 1], d1[:, 0])
    turn = wrap_angle(np.arctan2(d2[:, 1], d2[:, 0]) - h1)
    l1, l2 = np.hypot(*d1.T), np.hypot(*d2.T)
    return h1 + turn * l1 / (l1 + l2)


def clothoid_g1_start(u: np.ndarray, p: np.ndarray, lay, families, lines=()) -> np.ndarray:
    """``u`` with the arclength and end curvatures of every clothoid span taken from the minimal G1
    Hermite clothoid between its two points with the start's tangent angles there
    (:func:`symspiral.numeric.g1_clothoid.g1_clothoid`).

    A curvature knot between two clothoid spans takes the mean of their two fits.  Where the start's
    turning over a span differs from the minimal clothoid's by whole turns (the cubic loops there),
    the tangent angles from that span on move by those turns, so the start has the fit's turning.  On
    a closed contour the winding is kept: a span whose shift would change it keeps its values.
    ``p`` is in the solve frame, as ``u``; straight spans (``lines``) and their knots keep their values.
    """
    from ..numeric.g1_clothoid import g1_clothoid

    fam = np.asarray(families, dtype=object).astype(str)
    use = fam == "clothoid"
    if len(lines):
        use[np.asarray(list(lines), int)] = False
    if not use.any():
        return u
    idx = np.flatnonzero(use)
    ta, tb = lay.span_thetas()
    ia, ib = lay.span_radii()
    u = np.array(u, float)
    th_a, th_b = u[ta[idx]], u[tb[idx]]
    with np.errstate(all="ignore"):
        k0, k1, L, turn = g1_clothoid(p[idx], th_a, p[idx + 1], th_b)
    ok = np.isfinite(k0) & np.isfinite(k1) & np.isfinite(L) & (L > 0)
    turns = np.zeros(lay.n)
    turns[idx] = np.where(ok, np.round((turn - (th_b - th_a)) / TWO_PI), 0.0)
    if lay.closed and turns.sum() != 0:
        ok &= turns[idx] == 0  # keep the contour's winding: a span that would change it keeps its start
        turns[:] = 0.0
    if turns.any():
        shift = TWO_PI * np.cumsum(turns)  # span i's end angle (and all after it) moves by shift[i]
        before = np.r_[0.0, shift[:-1]]
        tha, thb = u[ta].copy(), u[tb].copy()
        u[ta], u[tb] = tha + before, thb + shift
    idx, k0, k1, L = idx[ok], k0[ok], k1[ok], L[ok]
    u[lay.ds(idx)] = L
    kap = np.zeros(lay.K + 1)
    cnt = np.zeros(lay.K + 1)
    np.add.at(kap, ia[idx], k0)
    np.add.at(kap, ib[idx], k1)
    np.add.at(cnt, ia[idx], 1.0)
    np.add.at(cnt, ib[idx], 1.0)
    keep = np.zeros(lay.K + 1, bool)  # a knot of a straight span keeps its κ = 0 (the seam: both of its knots)
    if len(lines):
        li = np.asarray(list(lines), int)
        keep[ia[li]] = keep[ib[li]] = True
        if lay.closed and (keep[0] or keep[-1]):
            keep[0] = keep[-1] = True
    # a curvature knot shared with a radius-family span (a log spiral beside a clothoid span, kind="auto")
    # keeps the start's value where the fit has the other sign: that span's radius cannot pass through
    # zero (its rows are not finite there; seen on a 10,000-point random walk)
    from ..families import get_family

    radial = {f for f in set(fam.tolist()) if f != "clothoid" and get_family(f).end_values == "radius"}
    radius_span = np.isin(fam, list(radial)) if radial else np.zeros(len(fam), bool)
    if len(lines):
        radius_span[np.asarray(list(lines), int)] = False
    near = np.zeros(lay.K + 1, bool)
    near[ia[radius_span]] = near[ib[radius_span]] = True
    fit = np.divide(kap, cnt, out=np.zeros_like(kap), where=cnt > 0)
    keep |= near & (np.sign(fit) != np.sign(u[: lay.K + 1]))
    j = np.flatnonzero((cnt > 0) & lay.is_kappa & ~keep)
    u[j] = fit[j]
    return u


def circle_start(problem, u0: np.ndarray) -> np.ndarray:
    """``u0`` with every curvature knot's value replaced by the signed curvature of the circle through
    its point and the two next to it (one-sided at open ends and at corners), pins kept.  ``problem`` is a
    :class:`~symspiral.core.problem.Problem` (its layout, points, rows and units are read)."""
    lay = problem.layout
    P = problem.points
    Q = len(P) - 1
    ia, ib = lay.span_radii()
    pt = np.empty(lay.K + 1, int)
    pt[ia], pt[ib] = np.arange(Q), np.arange(1, Q + 1)
    side = np.zeros(lay.K + 1, int)  # -1: the knot ends a span (before its point), +1: starts one
    side[ib], side[ia] = -1, 1
    corner = np.zeros(Q + 1, bool)
    corner[list(lay.corners)] = True
    if lay.closed and not any(r.kind.name == "seam_tangent" for r in problem.rows):
        corner[[0, Q]] = True  # a corner at the seam
    one_sided = corner[pt] | (~lay.closed & ((pt == 0) | (pt == Q)))
    step = np.where(one_sided, side, 0)  # one-sided: the knot's own span's points j, j±1, j±2
    if lay.closed:
        a = np.where(one_sided, pt + 2 * np.minimum(step, 0), pt - 1) % Q
        b = np.where(one_sided, pt + step, pt) % Q
        c = np.where(one_sided, pt + 2 * np.maximum(step, 0), pt + 1) % Q
    else:
        mid = np.clip(pt, 1, Q - 1)
        a = np.clip(np.where(one_sided, pt + 2 * np.minimum(step, 0), mid - 1), 0, Q)
        b = np.clip(np.where(one_sided, pt + step, mid), 0, Q)
        c = np.clip(np.where(one_sided, pt + 2 * np.maximum(step, 0), mid + 1), 0, Q)
    with np.errstate(divide="ignore", invalid="ignore"):
        kap = 1.0 / circumradius(P[a], P[b], P[c])
    kap = np.where(np.isfinite(kap), kap, 0.0)
    u = np.array(u0, float)
    k = lay.is_kappa
    u[: lay.K + 1][k] = kap[k]
    units = problem.units
    for r in problem.rows:  # pinned curvatures keep their values
        if r.kind.name == "curvature_k":
            u[r.cols[0]] = r.params[0] / units[r.cols[0]]
    return u
