"""Fairness measured, not assumed: curvature extrema, ∫κ² ds, ∫κ'² ds and curvature jumps.

The same measures for every curve compared — a symspiral spline, a parametric polynomial spline
(``scipy.interpolate.splprep``), an exact curve — from dense samples of arclength and curvature
(:func:`fairness_of_samples`), so that the numbers are comparable:

* **curvature extrema**: sign changes of dκ/ds along the samples, ignoring changes of κ smaller than
  ``rel`` times the curvature's range (round-off on a circular arc is no extremum);
* **∫κ² ds** (bending energy) and **∫κ'² ds** (the energy of the curvature's variation), by the
  trapezoidal rule on the samples (κ' by differences between samples);
* **curvature jump**: the largest difference of κ on the two sides of a knot (zero to round-off for a
  G2 spline).

:func:`splprep_at_distance` tunes splprep's smoothing ``s`` by bisection until its largest distance to
the data equals a given one, the comparison the fitting issue asks for.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fairness", "fairness_of_samples", "splprep_at_distance", "distances_to_bspline", "bspline_samples"]


def fairness_of_samples(s, kappa, knot_jumps=None, rel: float = 1e-6, closed: bool = False) -> dict:
    """Fairness measures of a curve sampled at increasing arclengths ``s`` with curvatures ``kappa``.

    Parameters
    ----------
    s, kappa : array_like, shape (M,)
    knot_jumps : array_like, optional
        |κ⁺ − κ⁻| at the curve's knots; their largest is reported.
    rel : float
        Curvature changes below ``rel`` × (max κ − min κ) between samples are taken as none.
    closed : bool
        The samples go once round a closed curve: the extrema are counted cyclically.

    Returns
    -------
    dict with ``extrema`` (int), ``bending`` (∫κ² ds), ``variation`` (∫κ'² ds), ``max_jump``.
    """
    s = np.asarray(s, float)
    k = np.asarray(kappa, float)
    ds = np.diff(s)
    dk = np.diff(k)
    span = float(np.max(k) - np.min(k)) if k.size else 0.0
    sig = np.sign(np.where(np.abs(dk) <= rel * max(span, 1e-300), 0.0, dk))
    sig = sig[sig != 0]
    extrema = int(np.count_nonzero(sig[1:] != sig[:-1]))
    if closed and sig.size > 1 and sig[0] != sig[-1]:
        extrema += 1
    bending = float(np.sum(0.5 * (k[1:] ** 2 + k[:-1] ** 2) * ds))
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(ds > 0, dk / ds, 0.0)
    variation = float(np.sum(slope**2 * ds))
    jump = float(np.max(np.abs(knot_jumps))) if knot_jumps is not None and len(knot_jumps) else 0.0
    return {"extrema": extrema, "bending": bending, "variation": variation, "max_jump": jump}


def fairness(spline, num: int = 20000, closed: bool = False) -> dict:
    """:func:`fairness_of_samples` of a :class:`~symspiral.core.spline.Spline` on ``num`` samples.

    The jump at each inner knot is measured between the curvature at the end of the span before it
    and at the start of the span after it, each evaluated by its own span's kernel.
    """
    from ..codegen.kernels import kernel_groups

    L = spline.length
    s = np.linspace(0.0, L, int(num))
    s = np.union1d(s, spline.s)  # the knots themselves, where the extrema of monotone spans are
    k = spline.curvature(s)
    a, b = spline.span_end_values()
    ends = np.empty((2, spline.n_spans))
    groups, group = kernel_groups(spline.families)
    for g, (kern, values) in enumerate(groups):
        sel = np.flatnonzero(group == g)
        sv = () if values is None else values[:, sel]
        ends[0, sel] = kern.curve(np.zeros(len(sel)), a[sel], b[sel], spline.ds[sel], *sv, positions=False)["curvature"]
        ends[1, sel] = kern.curve(np.ones(len(sel)), a[sel], b[sel], spline.ds[sel], *sv, positions=False)["curvature"]
    jumps = ends[0, 1:] - ends[1, :-1]
    if closed:
        jumps = np.append(jumps, ends[0, 0] - ends[1, -1])
    return fairness_of_samples(s, k, jumps, closed=closed)


def distances_to_bspline(tck, q, u0, iterations: int = 8):
    """Distances of points ``q`` (m, 2) to a parametric B-spline ``tck`` (splprep's), by Newton on
    the foot-point condition from parameters ``u0``; vectorised."""
    from scipy.interpolate import splev

    q = np.asarray(q, float)
    u = np.asarray(u0, float).copy()
    best = np.hypot(*(np.array(splev(u, tck)).T - q).T)  # the data's own parameters: an upper bound
    for _ in range(iterations):
        p = np.array(splev(u, tck)).T
        d1 = np.array(splev(u, tck, der=1)).T
        d2 = np.array(splev(u, tck, der=2)).T
        e = p - q
        f = np.sum(e * d1, axis=1)
        fp = np.sum(d1 * d1, axis=1) + np.sum(e * d2, axis=1)
        fp = np.where(fp > 0, fp, np.sum(d1 * d1, axis=1))  # a Gauss–Newton step where Newton's would climb
        un = np.clip(u - f / np.maximum(fp, 1e-300), 0.0, 1.0)
        dn = np.hypot(*(np.array(splev(un, tck)).T - q).T)
        better = dn < best  # a step is kept only where it brings the point nearer
        u = np.where(better, un, u)
        best = np.where(better, dn, best)
    return best


def splprep_at_distance(q, target: float, closed: bool = False, k: int = 3, iterations: int = 40):
    """splprep's smoothing spline whose largest distance to the data ``q`` is ``target`` (bisection on
    ``s`` in log scale).  Returns ``(tck, u, max_distance, s)``."""
    from scipy.interpolate import splprep

    q = np.asarray(q, float)
    m = len(q)
    data = np.vstack([q, q[:1]]) if closed else q  # splprep's periodic data repeat the first point
    hi = m * target**2 * 4.0  # s bounds a sum of squared distances
    lo = hi * 1e-10
    best = None
    for _ in range(iterations):
        s = float(np.sqrt(lo * hi))
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tck, u = splprep([data[:, 0], data[:, 1]], s=s, k=k, per=int(closed), quiet=2)
        dmax = float(distances_to_bspline(tck, data, u).max())
        if dmax <= target:
            best = (tck, u, dmax, s)
            lo = s
        else:
            hi = s
        if best is not None and abs(best[2] - target) <= 0.01 * target:
            break
    if best is None:
        tck, u = splprep([data[:, 0], data[:, 1]], s=0.0, k=k, per=int(closed), quiet=2)
        best = (tck, u, float(distances_to_bspline(tck, data, u).max()), 0.0)
    return best


def bspline_samples(tck, num: int = 20000):
    """Arclength and signed curvature of a parametric B-spline on ``num`` parameter samples."""
    from scipy.interpolate import splev

    u = np.linspace(0.0, 1.0, int(num))
    d1 = np.array(splev(u, tck, der=1))
    d2 = np.array(splev(u, tck, der=2))
    speed = np.hypot(d1[0], d1[1])
    kappa = (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3
    p = np.array(splev(u, tck)).T
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    return s, kappa
