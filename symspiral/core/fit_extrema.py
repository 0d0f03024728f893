"""Curvature extremum pairs a grown fit has and its data do not need: knots removed or moved there.

A grown fit (:func:`symspiral.core.fit_grow.grow`, then :func:`~symspiral.core.fit_grow.prune`) interpolates
a subset of the data points.  Where the curve's curvature is nearly constant (an arc, the flat top of an
epitrochoid's lobe) or turns slowly, the interpolant of that subset may overshoot between knots and leave
a maximum and a minimum of curvature next to each other that the sampled curve has not.  Such a pair is
spurious when the knots at it can go (or move to a neighbouring data point) with the fit still within tol:
:func:`drop_extremum_pairs` tries exactly that, pair by pair, the shallowest pair (least curvature change
between its two extrema) first, and keeps a trial only where it has fewer curvature extrema (counted as
:func:`symspiral.core.fairness.fairness` counts them), is within tol and makes no loop the fit had not.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import ConvergenceError, InputError

__all__ = ["extremum_knots", "drop_extremum_pairs"]


def extremum_knots(spline, closed: bool, num: int = 20000) -> tuple:
    """The curvature extrema of ``spline`` as (knot index nearest each, curvature there), in arclength order.

    The extrema are the sign changes of dκ/ds on ``num`` samples and the knots (the samples
    :func:`symspiral.core.fairness.fairness` takes, so that the same extrema are found; as
    :func:`symspiral.core.fairness.fairness_of_samples` counts them, with its threshold ``1e-6`` of the
    curvature's range); each is named by the knot nearest to it in arclength.  A closed spline's knot
    ``n`` is its knot 0.
    """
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
    j = j[order]
    return j.astype(int), np.asarray(spline.curvature(knots[j]), float)


def _candidates(idx: np.ndarray, ext: np.ndarray, kap: np.ndarray, closed: bool) -> list:
    """Knot sets (positions in ``idx``) to remove or move, one round of each pair of neighbouring extrema
    after another (the shallowest pairs first in each round): the knots between the two extrema, both
    extrema's knots, either's, then the knots just outside the pair."""
    n = len(idx)
    lo, hi = (1, n) if closed else (1, n - 1)  # a closed contour's knot 0 and an open curve's ends stay
    pairs = []
    E = len(ext)
    for a in range(E if closed else E - 1):
        b = (a + 1) % E
        ja, jb = int(ext[a]), int(ext[b])
        gap = (jb - ja) % n if closed else jb - ja
        if gap > 4 or gap < 0:
            continue  # (a pair far apart is the curve's own shape more often than a wiggle)
        pairs.append((abs(float(kap[a] - kap[b])), ja, gap))
    pairs.sort(key=lambda p: p[0])
    per = []
    for _, ja, gap in pairs:
        run = [(ja + i) % n if closed else ja + i for i in range(-1, gap + 2)]
        inner = run[1:-1]  # the pair's knots and those between
        sets = [inner[1:-1], [inner[0], inner[-1]] if gap else [], [inner[0]], [inner[-1]], [run[-1]], [run[0]]]
        per.append([tuple(sorted(set(st))) for st in sets if st])
    out, seen = [], set()
    for r in range(max((len(p) for p in per), default=0)):
        for p in per:
            if r < len(p) and p[r] not in seen and all(lo <= j < hi for j in p[r]):
                seen.add(p[r])
                out.append(p[r])
    return out


def drop_extremum_pairs(q, g, tol: float, key: str, closed: bool, end_tangents, backend: str,
                        budget: int = 24) -> Optional[object]:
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
        Interpolants tried at most (each costs one interpolant and one O(m) measure of the distances).

    Returns
    -------
    Grown or None
        The last accepted trial (its ``extrema`` and ``z`` set), None where no trial removed an extremum.
    """
    from . import fit_grow as G
    from .fairness import fairness

    best, tried = None, 0
    cur = g
    while tried < budget:
        ext, kap = extremum_knots(cur.spline, closed)
        found = None
        cands = _candidates(np.asarray(cur.idx), ext, kap, closed)
        for moved, st in [(False, c) for c in cands] + [(True, c) for c in cands]:
            if tried >= budget:
                break
            keep = _moved(cur.idx, st, len(q), closed) if moved else np.delete(cur.idx, list(st))
            if keep is None or len(keep) < (3 if closed else 2):
                continue
            tried += 1
            try:
                trial = G._measure(q, cur.z, keep, key, closed, end_tangents, backend,
                                   mixed=bool(getattr(cur, "mixed", False)))
            except (ConvergenceError, InputError, np.linalg.LinAlgError):
                continue
            if trial.max_distance > tol or (trial.loops and not g.loops):
                continue
            e = fairness(trial.spline, closed=closed)["extrema"]
            if e < cur.extrema:
                trial.extrema, trial.z = e, cur.z
                found = trial
                break
        if found is None:
            break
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
