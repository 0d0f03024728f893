"""Curvature extremum pairs a grown fit has and its data do not need: knots removed or moved there.

A grown fit (:func:`symspiral.core.fit_grow.grow`, then :func:`~symspiral.core.fit_grow.prune`) interpolates
a subset of the data points.  Where the curve's curvature is nearly constant (an arc, the flat top of an
epitrochoid's lobe) or turns slowly, the interpolant of that subset may overshoot between knots and leave
a maximum and a minimum of curvature next to each other that the sampled curve has not.  Such a pair is
spurious when the knots at it can go (or move to a neighbouring data point) with the fit still within tol:
:func:`drop_extremum_pairs` tries exactly that, pair by pair, the shallowest pair (least curvature change
between its two extrema) first, and keeps a trial only where it has fewer curvature extrema (counted as
:func:`symspiral.core.fairness.fairness` counts them), is within tol and makes no loop the fit had not.

Cost: pairs deeper than a wiggle within tol can be are not tried (:data:`_DEEP`); a trial is measured first
at the points near its changed knots (:func:`near_distances`, a lower bound of its largest distance) and its
extrema counted, and only a trial that passes both gets the O(m) measure of every point; a failed trial is
not tried again away from the knots changed since.  :func:`pairs_on` runs the pass from a fit that is not an
interpolant of data points (the fair step's), at the data points nearest its knots.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import ConvergenceError, InputError

__all__ = ["extremum_knots", "drop_extremum_pairs", "near_distances", "knots_as_data", "pairs_on"]

# A wiggle the fit makes about the curve is within 2 tol of it (the fit within tol of the data, the data
# within about tol of the curve: exact samples, or noise of σ = tol / 3).  Modelled as a ripple w(s) =
# A sin(πs/ℓ), A ≤ 2 tol, its curvature maximum and minimum ℓ apart differ by 2A(π/ℓ)² ≤ 4π² tol / ℓ²; a pair
# four times deeper than that (other ripple shapes, the curve's own slope of curvature) is the curve's own.
_DEEP = 16 * np.pi**2
_END_PAIRS = True  # an open curve's ends paired with the extremum next to each


def extremum_knots(spline, closed: bool, num: int = 20000) -> tuple:
    """The curvature extrema of ``spline`` as (knot index nearest each, curvature there), in arclength order.

    The extrema are the sign changes of dκ/ds on ``num`` samples and the knots (the samples
    :func:`symspiral.core.fairness.fairness` takes, so that the same extrema are found; as
    :func:`symspiral.core.fairness.fairness_of_samples` counts them, with its threshold ``1e-6`` of the
    curvature's range); each is named by the knot nearest to it in arclength.  A closed spline's knot
    ``n`` is its knot 0.
    """
    j, kap, _ = _extrema(spline, closed, num)
    return j, kap


def _extrema(spline, closed: bool, num: int = 20000) -> tuple:
    """:func:`extremum_knots`, and the extrema's arclengths (in the same order)."""
    knots = np.asarray(spline.s, float)
    s = np.union1d(np.linspace(0.0, spline.length, int(num)), knots)
    k = np.asarray(spline.curvature(s), float)
    dk = np.diff(k)
    span = float(np.max(k) - np.min(k)) if k.size else 0.0
    nz = np.flatnonzero(np.abs(dk) > 1e-6 * max(span, 1e-300))
    sig = np.sign(dk[nz])
    flip = np.flatnonzero(sig[1:] != sig[:-1])
    # the extremum between the last rise and the first fall: at the sample after the first difference
    at = s[nz[flip] + 1]
    if closed and sig.size > 1 and sig[0] != sig[-1]:
        at = np.append(at, s[nz[0]])  # (the cyclic one, at the seam)
    j = np.clip(np.searchsorted(knots, at), 1, len(knots) - 1)
    j = np.where(at - knots[j - 1] < knots[j] - at, j - 1, j)
    n = len(knots) - 1
    if closed:
        j = j % n
    order = np.argsort(at, kind="stable")
    j, at = j[order], at[order]
    return j.astype(int), np.asarray(spline.curvature(knots[j]), float), at


def _pairs(idx: np.ndarray, ext: np.ndarray, kap: np.ndarray, at: np.ndarray, length: float, tol: float,
           closed: bool, ends: Optional[tuple] = None) -> tuple:
    """Neighbouring extrema at most 4 knots apart that a wiggle within ``tol`` can make (their curvature
    change Δκ and arclength apart ℓ with Δκ ℓ² ≤ :data:`_DEEP` tol), shallowest first: (Δκ, the first's
    knot, knots from it to the second's, ℓ), and how many of them (the last) are an open curve's ends'."""
    n = len(idx)
    pairs = []
    if ends is not None and not closed and len(ext):  # an open curve's ends (their curvatures ``ends``) as
        # extrema: an extremum next to an end pairs with it (a turn of curvature the curve's end has not)
        ext = np.concatenate([[0], ext, [n - 1]])
        kap = np.concatenate([[ends[0]], kap, [ends[1]]])
        at = np.concatenate([[0.0], at, [length]])
    E = len(ext)
    for a in range(E if closed else E - 1):
        b = (a + 1) % E
        ja, jb = int(ext[a]), int(ext[b])
        gap = (jb - ja) % n if closed else jb - ja
        if gap > 4 or gap < 0:
            continue  # (a pair far apart is the curve's own shape more often than a wiggle)
        ell = float((at[b] - at[a]) % length if closed else at[b] - at[a])
        depth = abs(float(kap[a] - kap[b]))
        if depth * ell * ell > _DEEP * tol:
            continue  # (deeper than a wiggle within tol can be: the curve's own pair)
        pairs.append((ends is not None and (a == 0 or b == E - 1), depth, ja, gap, ell))
    pairs.sort(key=lambda p: p[:2])  # (the shallowest first, the ends' pairs after the others)
    return [p[1:] for p in pairs], sum(p[0] for p in pairs)


def _candidates(idx: np.ndarray, pairs: list, closed: bool, tail: int = 0) -> tuple:
    """Knot sets (positions in ``idx``) to remove or move, each with its pair's place in ``pairs``, one
    round of each pair after another (in the order of ``pairs``): the knots between the two extrema,
    both extrema's knots, either's, then the knots just outside the pair; the last ``tail`` pairs' (an
    open curve's ends with their extrema) in a second list."""
    n = len(idx)
    lo, hi = (1, n) if closed else (1, n - 1)  # a closed contour's knot 0 and an open curve's ends stay
    per = []
    for _, ja, gap, _ in pairs:
        run = [(ja + i) % n if closed else ja + i for i in range(-1, gap + 2)]
        inner = run[1:-1]  # the pair's knots and those between
        sets = [inner[1:-1], [inner[0], inner[-1]] if gap else [], [inner[0]], [inner[-1]], [run[-1]], [run[0]]]
        per.append([tuple(sorted(set(st))) for st in sets if st])
    out, seen = ([], []), set()
    for o, group in zip(out, (range(len(per) - tail), range(len(per) - tail, len(per)))):
        for r in range(max((len(per[k]) for k in group), default=0)):
            for k in group:
                p = per[k]
                if r < len(p) and p[r] not in seen and all(lo <= j < hi for j in p[r]):
                    seen.add(p[r])
                    o.append((p[r], k))
    return out


def _near(idx, st, m: int, closed: bool, reach: int = 2) -> np.ndarray:
    """The data points (indices) of the ``reach`` knot intervals either side of each of the knots ``st``
    (positions in ``idx``), without an open curve's first and last point."""
    n = len(idx)
    kn = np.append(idx, m) if closed else np.asarray(idx)
    mask = np.zeros(m, bool)
    for j in st:
        lo, hi = j - reach, j + reach
        if closed:
            a = int(kn[lo % n]) + m * (lo // n)
            b = int(kn[hi % n]) + m * (hi // n)
            mask[np.arange(a, b + 1) % m] = True
        else:
            mask[int(kn[max(lo, 0)]):int(kn[min(hi, n - 1)]) + 1] = True
    if not closed:
        mask[0] = mask[-1] = False
    return np.flatnonzero(mask)


def near_distances(state, q, idx, which, backend) -> np.ndarray:
    """The distances of the data points ``which`` (indices, not an open curve's ends) to the interpolant
    ``state`` of the knots ``idx``: each the same as :func:`symspiral.core.fit_grow.distances` gives it
    (the same start on its knot interval, the same Newton sweeps), so their largest is a lower bound of
    the largest distance of all the points."""
    from .fit_grow import _intervals
    from .fit_points import _evaluate, _project

    m = len(q)
    kn, iv = _intervals(idx, m, state.closed)
    iv = iv[which]
    t = (which - kn[iv]) / np.diff(kn)[iv]
    spans, t = _project(state, state.u, q[which], iv, t, backend, sweeps=8, pin_ends=False)
    return np.hypot(*(q[which] - _evaluate(state, state.u, spans, t, backend=backend)["p"]).T)


def drop_extremum_pairs(q, g, tol: float, key: str, closed: bool, end_tangents, backend: str,
                        budget: int = 24, trace=None) -> Optional[object]:
    """A grown fit with fewer curvature extrema than ``g``, within ``tol``, or None.

    Parameters
    ----------
    q : ndarray, shape (m, 2)
        The data (fit frame), as measured by ``g``.
    g : :class:`symspiral.core.fit_grow.Grown`
        The grown fit, within tol, with ``g.z`` the points it interpolates and ``g.extrema`` its count.
    tol : float
        The largest distance allowed (fit frame).
    key, closed, end_tangents, backend
        As for :func:`symspiral.core.fit_grow.grow`.
    budget : int
        Interpolants tried at most.
    trace : list, optional
        When given, one dict per trial is appended (its knots, the pair's Δκ and Δκ ℓ² / tol, the largest
        near distance over tol, and ``out``: why it was rejected, or ``"ok"``): for measuring the pass.

    Returns
    -------
    Grown or None
        The last accepted trial (its ``extrema`` and ``z`` set), None where no trial removed an extremum.
    """
    from . import fit_grow as G
    from .fairness import fairness

    best, tried = None, 0
    cur = g
    m = len(q)
    failed: dict = {}  # (moved, the knots' data indices) of each failed trial -> the data points it measured
    while tried < budget:
        ext, kap, at = _extrema(cur.spline, closed)
        L = float(cur.spline.length)
        ends = None if closed else tuple(np.asarray(cur.spline.curvature(np.array([0.0, L])), float))
        pairs, tail = _pairs(np.asarray(cur.idx), ext, kap, at, L, tol, closed, ends if _END_PAIRS else None)
        found = None
        inner, outer = _candidates(np.asarray(cur.idx), pairs, closed, tail)
        mixed = bool(getattr(cur, "mixed", False))
        order = [(mv, c) for mv in (False, True) for cands in (inner, outer) for c in cands]
        for moved, (st, k) in order:
            if tried >= budget:
                break
            keep = _moved(cur.idx, st, m, closed) if moved else np.delete(cur.idx, list(st))
            if keep is None or len(keep) < (3 if closed else 2):
                continue
            name = (moved, tuple(int(cur.idx[j]) for j in st))
            if name in failed:
                continue  # (failed in an earlier round, away from every knot changed since)
            which = _near(cur.idx, st, m, closed)
            failed[name] = which  # (until it is accepted, below)
            tried += 1
            rec = {"moved": moved, "st": st, "n": len(cur.idx), "r": pairs[k][0] * pairs[k][3] ** 2 / tol,
                   "depth": pairs[k][0]}
            if trace is not None:
                trace.append(rec)
            try:
                sp, state, loops = G._interpolant(cur.z, keep, key, closed, end_tangents, backend, mixed=mixed)
            except (ConvergenceError, InputError, np.linalg.LinAlgError):
                rec["out"] = "interp"
                continue
            if loops and not g.loops:
                rec["out"] = "loops"
                continue
            dn = near_distances(state, q, keep, which, backend)
            rec["near"] = float(dn.max() / tol) if dn.size else 0.0
            if dn.size and dn.max() > tol:  # (a lower bound of the largest distance, at a fraction of its cost)
                rec["out"] = "near"
                continue
            e = fairness(sp, closed=closed)["extrema"]
            if e >= cur.extrema:
                rec["out"] = "extrema"
                continue
            spans, t, d = G.distances(state, q, keep, backend)
            if d.max() > tol:
                rec["out"] = "full"
                continue
            rec["out"] = "ok"
            trial = G.Grown(np.asarray(keep), state, sp, spans, t, d, loops, mixed=mixed)
            trial.extrema, trial.z = e, cur.z
            found = trial
            break
        if found is None:
            break
        # a trial whose points are near the knots just changed is tried again in the next round; the others
        # would fail again (the interpolant changes little beyond two knots: their distances agree to 1e-8)
        failed = {f: w for f, w in failed.items() if not np.intersect1d(w, which).size}
        cur = best = found
    return best


def _moved(idx: np.ndarray, st: tuple, m: int, closed: bool) -> Optional[np.ndarray]:
    """The knots ``st`` (positions in ``idx``) each moved to the data point in the middle of its wider
    neighbouring interval, or None where none moves or the knots would not stay strictly increasing."""
    new = np.array(idx, copy=True)
    n = len(idx)
    changed = False
    for j in st:
        prev = idx[j - 1]
        nxt = idx[j + 1] if j + 1 < n else (m if closed else idx[j])
        left, right = idx[j] - prev, nxt - idx[j]
        step = (right // 2) if right >= left else -(left // 2)
        if step:
            new[j] = idx[j] + step
            changed = True
    if not changed or np.any(np.diff(new) <= 0):
        return None
    return new


def knots_as_data(q: np.ndarray, knots: np.ndarray, closed: bool) -> Optional[np.ndarray]:
    """The data points nearest the knots of a spline fitted to ``q`` (same units), as increasing indices
    (an open curve's ends and a closed contour's point 0 included), or None where they are not in order."""
    from scipy.spatial import cKDTree

    k = np.asarray(knots, float)
    if closed and len(k) > 1 and np.allclose(k[0], k[-1]):
        k = k[:-1]  # (a closed spline's last point is its first)
    idx = np.asarray(cKDTree(q).query(k)[1], int)
    m = len(q)
    if closed:
        r = int(np.argmin(idx))
        idx = np.roll(idx, -r)  # (the knots from the one nearest point 0)
        idx = np.unique(np.append(idx, 0)) if np.all(np.diff(idx) > 0) else None
        return idx if idx is not None and len(idx) >= 3 else None
    if np.any(np.diff(idx) <= 0):
        return None
    idx[0], idx[-1] = 0, m - 1
    return idx if np.all(np.diff(idx) > 0) else None


def pairs_on(q, z, idx, extrema: int, tol: float, key: str, closed: bool, end_tangents, backend: str,
             mixed: bool = False, budget: int = 24) -> Optional[object]:
    """:func:`drop_extremum_pairs` from a fit that is not an interpolant of the data (the fair step's):
    the interpolant of ``z`` at the data points ``idx`` (:func:`knots_as_data` of its knots) first, kept
    where within tol; the pass's result where it has fewer curvature extrema than ``extrema`` (the fit's),
    else None."""
    from . import fit_grow as G
    from .fairness import fairness

    try:
        h = G._measure(q, z, idx, key, closed, end_tangents, backend, mixed=mixed)
    except (ConvergenceError, InputError, np.linalg.LinAlgError):
        return None
    if h.max_distance > tol or h.loops:
        return None
    h.extrema, h.z = fairness(h.spline, closed=closed)["extrema"], z
    if h.extrema > extrema + 1:
        return None  # (more than one kept trial needed, each removing a pair at best: rarely found, measured)
    out = drop_extremum_pairs(q, h, tol, key, closed, end_tangents, backend, budget=budget)
    if out is None and h.extrema < extrema:
        out = h
    return out if out is not None and out.extrema < extrema else None
