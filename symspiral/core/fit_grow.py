"""The constructive fit behind :func:`symspiral.fit`: interpolants of a growing subset of the data.

A G2 spline through data points is a valid fit of the data within ``tol`` once the points it passes
through are dense enough: each data point is then near the curve between its two neighbouring knots.
:func:`grow` starts from a few points evenly spaced along the data and, while some interval between
two knots holds a point farther than ``tol`` from the interpolant, adds the worst point of that
interval (kept in its middle half) as a knot and interpolates again (:func:`symspiral.interpolate`,
one compiled O(n) solve).  Every interval over ``tol`` is split in each round, so the rounds are
logarithmic in the data count; an interval holding no inner point has a distance of zero on
exact data, so the growth ends, at worst with every point a knot.  :func:`prune` then removes
knots in batches (those whose neighbouring intervals fit best first, a batch halved when the fit
without it leaves ``tol``) as long as the fit stays within ``tol``.

On noisy data the interpolant of raw points follows the noise.  The knots are then taken from
smoothed data (:func:`smooth`): the discrete smoother (Whittaker 1923, with third differences)

.. math::  z = \\arg\\min_z \\sum_j w_j \\lVert z_j - q_j \\rVert^2 + \\lambda \\sum_j \\lVert \\Delta^3 z_j \\rVert^2,

with the largest λ whose z stays within a fraction of ``tol`` of the data, the weights w_j raised
(Lawson-like) at points that leave it.  The distances are always those of the raw data to the
interpolant, so the fit is within ``tol`` by the same argument: z is within tol of every point.
Where the noise is near ``tol`` (:func:`noisy_for`) the smoothed data's growth is the first one
:func:`symspiral.fit` runs, the raw points' only when it stays over ``tol``.

Distances are measured, never estimated: each data point's foot point by Newton on its span and
the neighbouring spans (:func:`symspiral.core.fit_points._project`), its distance the length of
q − c(t) (an upper bound of the distance to the curve, equal to it at the foot point).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import ConvergenceError, InputError

__all__ = ["grow", "prune", "smooth", "noisy_for", "Grown", "EndConditions"]

_STALL_KNOTS = 24  # knots a growth with ``stall`` has at least before it stops for stalling
# a round stalls only while the largest distance is above this many tol: samples of a smooth curve near
# the end of their growth (1-2 tol, a few intervals left) can take two rounds to halve it; noise stays at 1.5-6 tol
_STALL_TOL = 1.5
_LARGE = 20_000  # data counts above which a fit takes the cheaper paths (no knot moving, no retries of large subsets)


@dataclass(frozen=True)
class EndConditions:
    """Conditions at an open curve's ends where it joins a straight piece: ``(angle, kappa)`` or None
    at each end, ``kappa`` None for a tangent (G1) join, 0.0 for a G2 one; the other end free."""

    start: Optional[tuple] = None
    end: Optional[tuple] = None


@dataclass
class Grown:
    """One interpolant of a subset of the (possibly smoothed) data, and the raw data's distances to it."""

    idx: np.ndarray  # indices of the knots in the data (increasing; a closed contour's first is 0)
    state: object  # :class:`symspiral.core.fit._State` of the interpolant (fit frame)
    spline: object  # the interpolant (fit frame)
    spans: np.ndarray  # each data point's foot span and fraction on it
    t: np.ndarray
    d: np.ndarray  # each data point's distance to the curve
    loops: bool = False
    failed: bool = False  # the growth stopped: a denser subset had no interpolant
    mixed: bool = False  # interpolated by the growth's mixed fallback (clothoid spans the family's own lacked)
    clothoid_at: Optional[np.ndarray] = None  # points whose spans are clothoids in a radius family (chase's bumps)

    @property
    def max_distance(self) -> float:
        return float(self.d.max())


def _intervals(idx, m: int, closed: bool):
    """Knot indices with the closing one (m ≡ 0) and each data point's interval between knots."""
    kn = np.append(idx, m) if closed else np.asarray(idx)
    iv = np.clip(np.searchsorted(kn, np.arange(m), side="right") - 1, 0, len(kn) - 2)
    return kn, iv


def _interpolant(z, idx, key, closed, end_tangents, backend, polish=False, mixed=False, clothoid_at=None):
    """The interpolant of z[idx] (kind ``key``) and its fit state; LoopWarning recorded, not raised.

    ``mixed``: a radius family's interpolant with clothoid spans wherever the clothoid interpolant of the
    same knots has a curvature of zero or of the wrong sign at a span's ends
    (:func:`~symspiral.core.fit_families.mixed_interpolant`), for subsets whose own interpolant failed.
    ``clothoid_at``: a boolean mask over z's points; in a radius family every span with a masked point
    (its ends included) is a clothoid span (:func:`chase`'s bumps)."""
    from ..errors import LoopWarning
    from .fit_points import _make_state
    from .solver import interpolate

    opts = dict(kind=key, backend=backend, polish=polish)
    if closed:
        opts["closed"] = True
    elif isinstance(end_tangents, EndConditions):
        opts["end_tangents"] = "free"
        last = len(idx) - 1
        tangents, curvatures = {}, {}
        for j, cond in ((0, end_tangents.start), (last, end_tangents.end)):
            if cond is not None:
                tangents[j] = float(cond[0])
                if cond[1] is not None:
                    curvatures[j] = float(cond[1])
        opts["tangents"], opts["curvatures"] = tangents, curvatures
    elif isinstance(end_tangents, str):
        opts["end_tangents"] = end_tangents
    elif end_tangents is not None:
        opts["end_tangents"] = tuple(end_tangents)
    from .fit_families import inflection_spans  # (the family hook: a log spiral's inflections in clothoid spans)

    opts.update(inflection_spans(key, z[idx], closed))
    if clothoid_at is not None and _radius_family(key):
        kinds = dict(opts.get("span_kinds") or {})
        kinds.update({int(i): "clothoid" for i in _masked_spans(clothoid_at, idx, closed)})
        if kinds:
            opts["span_kinds"] = kinds
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoopWarning)
        sp = None
        if mixed:
            from .fit_families import mixed_interpolant

            sp = mixed_interpolant(z[idx], key, dict(opts, span_kinds=dict(opts.get("span_kinds") or {})), backend)
            if sp is None:
                raise ConvergenceError(f"no {key} interpolant of {len(idx)} points with clothoid spans where the "
                                       f"clothoid interpolant's curvature passes zero")
        elif opts.get("span_kinds") and (not closed or clothoid_at is not None):
            # clothoid spans in a radius family: from the clothoid's interpolant (the compiled solve takes one
            # family; a closed contour's bumps: from the periodic one, whose bump spans are then exact)
            from .fit_families import mixed_interpolant

            sp = mixed_interpolant(z[idx], key, opts, backend)
            if sp is None and polish is False:
                # (a growth's subset: the general path from its own start failed too wherever measured, after
                # 1-4 s of continuation; the growth takes a denser subset as after any failure)
                raise ConvergenceError(f"no {key} interpolant of {len(idx)} points with clothoid spans from the "
                                       f"clothoid interpolant's start")
        if sp is None:
            sp = interpolate(z[idx], **opts)
    loops = any(issubclass(w.category, LoopWarning) for w in caught)
    if any(int(k) != 1 for k in sp.multiplicity):
        # (kind="auto" on collinear knots: straight spans joined at corners, which a fit's G2 state cannot
        # hold; the caller goes on with the clothoid interpolant, straight and G2)
        raise ConvergenceError(f"the {key} interpolant of {len(idx)} points has corners at its knots")
    kappa = sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho, float)
    state = _make_state(tuple(sp.families), np.asarray(kappa, float), np.asarray(sp.ds, float),
                        np.asarray(sp.theta, float), np.asarray(sp.points, float), closed)
    return sp, state, loops


def distances(state, q, idx, backend, sweeps: int = 8):
    """Foot points of every data point (starting on its knot interval) and their distances |q − c(t)|
    (an open curve's end points: to the nearest point of the curve, :func:`~symspiral.core.fit_points.end_distances`)."""
    from .fit_points import _evaluate, _project, end_distances

    m = len(q)
    kn, iv = _intervals(idx, m, state.closed)
    t = (np.arange(m) - kn[iv]) / np.diff(kn)[iv]
    spans, t = _project(state, state.u, q, iv, t, backend, sweeps=sweeps)
    p = _evaluate(state, state.u, spans, t, backend=backend)["p"]
    return spans, t, end_distances(state, q, np.hypot(*(q - p).T), backend)


def nearest(state, q, spans, t, d, which, backend, reach: int = 3):
    """Distances of the points ``which`` (indices) measured again from more starts: Newton from the
    fractions 0.1, 0.5, 0.9 of their foot span and of the ``reach`` spans on either side; the least
    distance is kept (every one is |q − c(t)| at a point c(t) of the curve, so still an upper bound;
    the foot point from one start may be a local minimum where the curve bends back on itself)."""
    from .fit_points import _evaluate, _project

    which = np.asarray(which, int)
    n = state.n
    d = d.copy()
    if not len(which):
        return d
    off = np.arange(-reach, reach + 1)
    frac = np.array([0.1, 0.5, 0.9])
    sp = np.repeat(spans[which][:, None] + off[None, :], len(frac), axis=1)  # (points, starts)
    sp = sp % n if state.closed else np.clip(sp, 0, n - 1)
    tt = np.tile(frac, (len(which), len(off)))
    k = sp.shape[1]
    qq = np.repeat(q[which], k, axis=0)
    # the data's end points first and last: an open curve's projection holds those two at its ends
    qq = np.vstack([q[:1], qq, q[-1:]])
    sp = np.concatenate([[0], sp.ravel(), [n - 1]])
    tt = np.concatenate([[0.0], tt.ravel(), [1.0]])
    sp, tt = _project(state, state.u, qq, sp, tt, backend, sweeps=8)
    e = np.hypot(*(qq - _evaluate(state, state.u, sp, tt, backend=backend)["p"]).T)[1:-1]
    d[which] = np.minimum(d[which], e.reshape(len(which), k).min(axis=1))
    return d


def in_data_numbers(message: str, idx, m: int, closed: bool) -> str:
    """An interpolation error's ``message`` about the knots ``idx`` (indices into the m data points)
    told in the data's numbers: each "point k" (also "points i, j and k") becomes the data point idx[k],
    and each "span i" gets the data points it joins, "span i (data points a to b)"."""
    import re

    kn = np.append(idx, m) if closed else np.asarray(idx)

    def point(k: int) -> int:
        return int(kn[k] % m) if 0 <= k < len(kn) else k

    def points(mt):
        return re.sub(r"\d+", lambda d: str(point(int(d.group()))), mt.group())

    def span(mt):
        i = int(mt.group(1))
        if not 0 <= i < len(kn) - 1:
            return mt.group()
        return f"span {i} (data points {point(i)} to {point(i + 1)})"

    out = re.sub(r"\bpoints? \d+(?:(?:, | and )\d+)*", points, message)
    return re.sub(r"\bspan (\d+)", span, out)


def _radius_family(key: str) -> bool:
    """Whether the spans of kind ``key`` have radii for end values (they cannot inflect or straighten)."""
    if key in ("auto", "clothoid"):
        return False
    from ..families import get_family

    try:
        return get_family(key).end_values != "curvature"
    except Exception:  # noqa: BLE001 (an unknown key is the interpolant's error to raise, not this test's)
        return False


def _masked_spans(mask, idx, closed: bool) -> np.ndarray:
    """The spans between the knots ``idx`` (indices into the m points of ``mask``) that hold a masked
    point, their end knots included (a closed contour's last span ends at point 0)."""
    mask = np.asarray(mask, bool)
    m = len(mask)
    kn, _ = _intervals(np.asarray(idx, int), m, closed)
    mm = np.append(mask, mask[0]) if closed else mask  # (point m of a closed contour is point 0)
    c = np.concatenate([[0], np.cumsum(mm)])
    return np.flatnonzero(c[kn[1:] + 1] - c[kn[:-1]] > 0)


def _measure(q, z, idx, key, closed, end_tangents, backend, mixed=False, clothoid_at=None) -> Grown:
    sp, state, loops = _interpolant(z, idx, key, closed, end_tangents, backend, mixed=mixed, clothoid_at=clothoid_at)
    spans, t, d = distances(state, q, idx, backend)
    return Grown(np.asarray(idx), state, sp, spans, t, d, loops, mixed=bool(mixed), clothoid_at=clothoid_at)


def _even(m: int, n: int, closed: bool) -> np.ndarray:
    """n knot intervals' indices evenly spaced over the m data points (ends included when open)."""
    if closed:
        n = max(3, min(n, m))
        return np.unique(np.round(np.linspace(0, m, n + 1)[:-1]).astype(int))
    n = max(1, min(n, m - 1))
    return np.unique(np.round(np.linspace(0, m - 1, n + 1)).astype(int))


def reduced(m: int, closed: bool, size: int = 10_000) -> np.ndarray:
    """Indices of about ``size`` of m data points, every k-th (an open curve's last point included):
    the reduced set a large fit grows on before its full set only adds knots where needed."""
    k = max(1, -(-m // size))
    sub = np.arange(0, m, k)
    if not closed and sub[-1] != m - 1:
        sub = np.append(sub, m - 1)
    return sub


def grow(q, z, tol: float, key: str, closed: bool, end_tangents, backend: str, *, n0: int = 8,
         cap: Optional[int] = None, report=None, start=None, local: bool = False, stall: int = 0,
         data_index=None, cornered: Optional[bool] = None, mixed: bool = False, clothoid_at=None) -> Grown:
    """Interpolants of z on a growing subset of its points until the data q are within ``tol``.

    Parameters
    ----------
    q, z : ndarray, shape (m, 2)
        The data and the points the knots are taken from (the data themselves, or smoothed data).
    tol : float
        Largest distance allowed (fit frame).
    cap : int, optional
        At most this many knots: the last interpolant is returned over tol when more would be needed.
    report : callable, optional
        ``report(grown, action)`` after every interpolant.
    start : ndarray, optional
        The first subset's indices (increasing; an open curve's ends and a closed one's 0 included),
        else ``n0`` intervals evenly spaced.
    local : bool
        A subset without an interpolant is made denser only next to the knots its round added (not
        everywhere), up to 8 times at any size: for knots added locally (:func:`chase`).
    stall : int
        When positive, the growth also stops (over ``tol``) once ``stall`` consecutive rounds have each
        failed to halve both the largest distance (while above :data:`_STALL_TOL` tol) and the number of
        points over tol, with at least :data:`_STALL_KNOTS` knots: interpolants of noisy points follow
        the noise, so their largest distance stays at a few noise levels and their points over tol many,
        however many knots are added; on samples of a smooth curve the distance falls by the knot
        spacing's square or faster once an interval is split, and the points over tol fall fast (near
        the end only the last intervals, at 1-2 tol, are left: never a stall).  For a first,
        capped try whose failure leads to other candidates (smoothed data), never for the last resort.

    data_index : (ndarray, int), optional
        Where q is a subset of the user's data: the data's index of each point of q and the data's
        count, so that an interpolation error names the data's points.
    cornered : bool, optional
        Whether the data turn sharply somewhere (:func:`symspiral.core.fit.corner_points`).  False
        allows a radius family's subsets that no density helps to be interpolated with clothoid spans
        (the mixed fallback); True or None (not known) does not: data with corners get the error that
        names them.
    mixed : bool
        The first subset (``start``) is one the mixed fallback interpolated (a reduced set's growth):
        its mixed interpolant is tried first, as after that fallback within this growth.
    clothoid_at : ndarray of bool, optional
        In a radius family, clothoid spans wherever they hold a masked point (:func:`_interpolant`).

    Returns
    -------
    Grown
        Within ``tol`` unless ``cap`` was reached (its distances say so).
    """
    m = len(q)
    idx = _even(m, n0, closed) if start is None else np.asarray(start, int)
    failures, last, refused, flat, prev = 0, None, None, 0, None
    streak = 0  # consecutive failures since the last subset that interpolated
    mixed_first = bool(mixed)  # a subset's own interpolant failed where the mixed one did not: the mixed one first
    while True:
        try:
            g = None
            if mixed_first:  # (its failure: the family's own interpolant, as below)
                try:
                    g = _measure(q, z, idx, key, closed, end_tangents, backend, mixed=True, clothoid_at=clothoid_at)
                except (ConvergenceError, InputError):
                    g = None
            if g is None:
                g = _measure(q, z, idx, key, closed, end_tangents, backend, clothoid_at=clothoid_at)
        except (ConvergenceError, InputError) as exc:
            # (an InputError of a radius family's Newton, "the Jacobian is singular", as of lac:2 on 9 knots
            # of a noisy arc: a denser subset is tried as after a ConvergenceError; raised if none interpolates)
            if isinstance(exc, InputError) and refused is None:
                at, total = (idx, m) if data_index is None else (np.asarray(data_index[0])[idx], data_index[1])
                refused = InputError(in_data_numbers(str(exc), at, total, closed))
            g = None
            if not closed and end_tangents is None:  # the cubic's end tangents may admit no spline
                try:
                    g = _measure(q, z, idx, key, closed, "free", backend, clothoid_at=clothoid_at)
                except (ConvergenceError, InputError):
                    g = None
            if g is None and cornered is False and _radius_family(key) and \
                    ((last is not None and streak >= 1) or failures >= (8 if local else 4)):
                # exact samples near a flat point (r = 1 + cos(t)/2 at t = π): the G2 interpolant overshoots
                # there to a curvature of the other sign, which no radius span takes, at every density; a
                # clothoid span there, as at an inflection, interpolates them.  Only where density does not
                # help: a denser subset failing again (twice in a row) after a coarser one interpolated, or
                # the last denser try (a first, coarse subset often fails where denser ones interpolate, in the
                # family alone; so does a single denser one: the epitrochoid 4 e^{it} - e^{4it}/2 in lac:-1)
                try:
                    g = _measure(q, z, idx, key, closed, end_tangents, backend, mixed=True, clothoid_at=clothoid_at)
                    mixed_first = True
                except (ConvergenceError, InputError):
                    g = None
        streak = streak + 1 if g is None else 0
        if g is None:
            # a subset without an interpolant of this family (an eccentric shape, log spirals, noise):
            # denser subsets interpolate more easily; after a few failures the last interpolant stands
            failures += 1
            kn, _ = _intervals(idx, m, closed)
            mid = (kn[:-1] + kn[1:]) // 2
            wide = np.diff(kn) >= 2
            if local and last is not None:  # the intervals beside the knots the failing round added
                added = np.isin(kn, np.setdiff1d(idx, last.idx))
                wide &= added[:-1] | added[1:]
            new = np.unique(np.concatenate([idx, mid[wide] % m]))
            # (on large data a failing subset of over 1,000 knots is not retried denser: each retry doubles
            # the knots and costs more than every earlier interpolant together, and the noise it fails on stays;
            # large by the user's data count, also on a reduced set of them)
            big = (m if data_index is None else int(data_index[1])) > _LARGE and len(idx) > 1000 and not local
            if (len(new) == len(idx) or failures > (8 if local else 4) or big
                    or (cap is not None and len(new) > cap)):
                if last is None:
                    if refused is not None:
                        raise refused
                    raise ConvergenceError(f"no {key} spline interpolates {len(idx)} of the points")
                last.failed = True
                return last
            idx = new
            continue
        last = g
        kn, iv = _intervals(idx, m, closed)
        per = np.zeros(len(kn) - 1)
        np.maximum.at(per, iv, g.d)
        bad = np.flatnonzero((per > tol) & (np.diff(kn) >= 2))
        if report is not None:
            report(g, f"interpolated {len(idx)} points")
        if not len(bad) or (cap is not None and len(idx) >= cap):
            return g
        over = int(np.count_nonzero(g.d > tol))
        if stall:  # neither the largest distance nor the points over tol halved by a round: noise followed
            flat = flat + 1 if (prev is not None and g.max_distance > max(0.5 * prev[0], _STALL_TOL * tol)
                                and over > 0.5 * prev[1]) else 0
            if flat >= stall and len(idx) >= _STALL_KNOTS:
                return g
        prev = (g.max_distance, over)
        # the worst point of each interval over tol, kept in the interval's middle half
        lo, hi = kn[bad], kn[bad + 1]
        order = np.lexsort((g.d, iv))  # points by interval, then distance: the last of each run is its worst
        ends = np.flatnonzero(np.diff(np.append(iv[order], len(kn))) != 0)
        worst_idx = np.zeros(len(kn) - 1, int)
        worst_idx[iv[order][ends]] = order[ends]
        pick = np.clip(worst_idx[bad], lo + (hi - lo) // 4, hi - (hi - lo) // 4)
        pick = np.clip(pick, lo + 1, hi - 1)
        if cap is not None:
            pick = pick[np.argsort(-per[bad])][: max(cap - len(idx), 0)]
        idx = np.unique(np.concatenate([idx, pick % m]))


def prune(q, z, g: Grown, tol: float, key: str, closed: bool, end_tangents, backend: str, report=None) -> Grown:
    """Remove knots of ``g`` while the fit stays within ``tol``: inner knots whose two intervals fit
    best first, non-adjacent, in batches halved when the fit without them leaves tol."""
    m = len(q)
    lo = 3 if closed else 2  # knots kept at least (a closed contour's knot 0 and an open curve's ends stay)
    batch = max(1, (len(g.idx) - lo) // 3)
    mixed = bool(getattr(g, "mixed", False))
    refused: set = set()  # knot subsets measured and refused: a halved batch may pick the same knots again
    while batch >= 1 and len(g.idx) > lo:
        kn, iv = _intervals(g.idx, m, closed)
        per = np.zeros(len(kn) - 1)
        np.maximum.at(per, iv, g.d)
        inner = np.arange(1, len(g.idx) if closed else len(g.idx) - 1)
        score = np.maximum(per[inner - 1], per[inner])
        inner = inner[np.argsort(score, kind="stable")]
        taken = np.zeros(len(g.idx) + 1, bool)
        picked = []
        for j in inner.tolist():  # non-adjacent knots (a short Python loop over knots, not points)
            if not (taken[j - 1] or taken[j + 1]):
                taken[j] = True
                picked.append(j)
                if len(picked) >= min(batch, len(g.idx) - lo):
                    break
        if not picked:
            break
        keep = np.delete(g.idx, picked)
        if keep.tobytes() in refused:  # (its interpolant, measured again, would be refused again)
            batch //= 2
            continue
        try:  # (clothoid spans in a radius family's fit, the growth's fallback: its subsets interpolated alike)
            trial = _measure(q, z, keep, key, closed, end_tangents, backend, mixed=mixed)
        except (ConvergenceError, InputError):
            trial = None
        if trial is not None and trial.max_distance <= tol and not (trial.loops and not g.loops):
            g = trial
            if report is not None:
                report(g, f"removed {len(picked)} knot(s)")
        else:
            refused.add(keep.tobytes())
            batch //= 2
    return g


# ----------------------------------------------------------------------------- smoothing
def _whittaker(q, w, lam: float, closed: bool) -> np.ndarray:
    """argmin Σ w_j |z_j − q_j|² + λ Σ |Δ³ z|² (banded solve; a closed contour padded periodically)."""
    from scipy.linalg import solveh_banded

    m = len(q)
    if closed:  # periodic: padded by half the contour on each side, the middle kept
        pad = min(m, 64 + int(4 * lam ** (1 / 6)))
        qq = np.vstack([q[-pad:], q, q[:pad]]) if pad <= m else np.vstack([q, q, q])
        ww = np.concatenate([w[-pad:], w, w[:pad]])
        z = _whittaker(qq, ww, lam, False)
        return z[pad:pad + m]
    # DᵀD of the third differences: a symmetric band of half-width 3
    c = np.array([-1.0, 3.0, -3.0, 1.0])
    n = m - 3
    ab = np.zeros((4, m))  # upper form: ab[3 - k, j] = A[j - k, j]
    for k in range(4):  # diagonal k of DᵀD: Σ_r D[r, i] D[r, i + k]
        for a in range(4 - k):
            # row r contributes c[a] c[a + k] at (r + a, r + a + k), r = 0..n-1
            ab[3 - k, a + k:a + k + n] += c[a] * c[a + k]
    ab *= lam
    ab[3] += w
    return solveh_banded(ab, q * w[:, None], check_finite=False)


def _normal_offsets(z, q, closed: bool) -> np.ndarray:
    """|(q − z) · N|, N the unit normal of the polyline z at each point (central differences): the
    offset that moves a point off the curve (a slip along it does not); |q − z| at an open curve's ends."""
    if closed:
        tan = np.roll(z, -1, axis=0) - np.roll(z, 1, axis=0)
    else:
        tan = np.gradient(z, axis=0)
    tan = tan / np.maximum(np.hypot(*tan.T), 1e-300)[:, None]
    d = q - z
    e = np.abs(d[:, 1] * tan[:, 0] - d[:, 0] * tan[:, 1])
    if not closed:  # an open curve ends at z's ends: the data's end points are that far from it
        e[[0, -1]] = np.hypot(*d[[0, -1]].T)
    return e


def _bins(m: int, size: int, closed: bool):
    """Edges of bins of about ``size`` consecutive points (an open curve's end points alone in theirs)."""
    if size <= 1:
        return np.arange(m + 1)
    if closed:
        return np.unique(np.round(np.linspace(0, m, max(m // size, 8) + 1)).astype(int))
    inner = np.round(np.linspace(1, m - 1, max((m - 2) // size, 8) + 1)).astype(int)
    return np.unique(np.concatenate([[0], inner, [m]]))


def _binned(q, closed: bool, bins: int):
    """The data in bins of consecutive points beyond ``bins`` points (each point its own bin below):
    the bins' edges, counts and means, and ``expand(zb)``, smoothed means at every point (a cubic spline
    through the bins' centres: C², not a polygon)."""
    m = len(q)
    edges = _bins(m, -(-m // bins), closed)
    cnt = np.diff(edges).astype(float)
    qb = np.add.reduceat(q, edges[:-1], axis=0) / cnt[:, None]
    centre = 0.5 * (edges[:-1] + edges[1:] - 1)
    j = np.arange(m)

    def expand(zb):
        if len(zb) == m:
            return zb
        from scipy.interpolate import CubicSpline

        if closed:
            return CubicSpline(np.append(centre, centre[0] + m), np.vstack([zb, zb[:1]]), bc_type="periodic")(j)
        return CubicSpline(centre, zb, bc_type="natural")(j)

    return edges, cnt, qb, expand


def smooth(q, target: float, closed: bool, rounds: int = 8, bins: int = 2000) -> np.ndarray:
    """Smoothed data within ``target`` of every point (normal offsets): the Whittaker smoother of the
    largest λ (bisection on log λ) whose result, after ``rounds`` of weights raised where a point is
    farther than ``target``, stays within it.

    Beyond ``bins`` points the smoother runs on the means of bins of consecutive points (weighted by
    their counts; linear between the bins' centres), the offsets on every point: O(m) per trial."""
    m = len(q)
    if m < 8:
        return q.copy()
    edges, cnt, qb, expand = _binned(q, closed, bins)

    def attempt(lam):
        w = cnt.copy()
        for _ in range(rounds + 1):
            try:
                z = expand(_whittaker(qb, w, lam, closed))
            except np.linalg.LinAlgError:  # too ill-conditioned at this λ: as if too smooth
                return None
            e = _normal_offsets(z, q, closed)
            if e.max() <= target:
                return z
            eb = np.maximum.reduceat(e, edges[:-1])
            w = w * np.maximum(1.0, (eb / (0.8 * target)) ** 2)
        return None

    lo, hi = -4.0, 11.0  # log10 λ (in bin steps; the fit frame's extent is about 1)
    z = attempt(10**lo)
    if z is None:
        if len(cnt) < m:  # the bins' means cannot come near every point: smooth every point
            return smooth(q, target, closed, rounds, bins=m)
        return q.copy()
    best = z
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        z = attempt(10**mid)
        if z is None:
            hi = mid
        else:
            lo, best = mid, z
    return best


_LAST_SMOOTHED: list = [None]  # (key, smoothed data) of the last :func:`smoothed` call


def smoothed(q, target: float, closed: bool) -> np.ndarray:
    """:func:`smooth` of ``q`` (a copy), the last result kept: a fit in a radius family runs a clothoid
    fit of the same data and tol (:func:`symspiral.core.fit_families.fairer_on_clothoid_knots`), whose
    smoothed data are the same numbers (0.03-0.05 s for 2,000 points)."""
    q = np.ascontiguousarray(q, dtype=float)
    key = (q.shape, q.tobytes(), float(target), bool(closed))
    last = _LAST_SMOOTHED[0]  # (one read: another thread may replace it meanwhile)
    if last is not None and last[0] == key:
        return last[1].copy()
    z = smooth(q, target, closed)
    _LAST_SMOOTHED[0] = (key, z.copy())
    return z


# ----------------------------------------------------------------------------- local refinement
def _bump_offsets(a, r, half, over, K0: int, closed: bool, period: float):
    """Normal offsets s (m,) of the base curve that bring every point within its tube: |r − s| ≤ half.

    Each point j in ``over`` (|r_j| > half_j) gets a bump of height h_j = sign(r_j)(|r_j| − half_j),
    shape (1 − x²)³ in the foot points' arclength ``a`` (sorted), over K_j points before j and K'_j after
    it; same-sign bumps combine by their largest value.  A side of a bump that pushes a point of its
    window out of that point's tube is halved in width, until none does: at width 0 on both sides a bump
    is its own point alone, every point then in its tube (the last resort after 2 log2 K0 + 6 rounds)."""
    m = len(a)
    over = np.asarray(over, int)
    h = np.sign(r[over]) * (np.abs(r[over]) - half[over])
    K = np.full((2, len(over)), int(K0))  # points on each side: before, after
    nb = len(over)

    def offsets(K):
        # the windows of every bump as one flat index array (bump b covers j_b − K_b .. j_b + K'_b)
        size = K[0] + K[1] + 1
        b = np.repeat(np.arange(nb), size)
        off = np.arange(size.sum()) - np.repeat(np.cumsum(size) - size, size) - np.repeat(K[0], size)
        i = over[b] + off
        if closed:
            i %= m
        else:
            keep = (i >= 0) & (i < m)
            b, off, i = b[keep], off[keep], i[keep]
        side = (off > 0).astype(int)
        da = a[i] - a[over[b]]
        ends = over[b] + np.where(side == 1, K[1][b], -K[0][b])
        ends = ends % m if closed else np.clip(ends, 0, m - 1)
        w = a[ends] - a[over[b]]
        if closed:
            da = (da + 0.5 * period) % period - 0.5 * period
            w = (w + 0.5 * period) % period - 0.5 * period
        w = np.abs(w)
        x = np.where(off == 0, 0.0, np.abs(da) / np.where(w > 0, w, 1.0))
        phi = np.where((x < 1.0) & ((off == 0) | (w > 0)), (1.0 - np.minimum(x, 1.0) ** 2) ** 3, 0.0)
        v = h[b] * phi
        up, down = np.zeros(m), np.zeros(m)
        np.maximum.at(up, i, np.where(v > 0, v, 0.0))
        np.minimum.at(down, i, np.where(v < 0, v, 0.0))
        return up + down, b, off, i, side, phi

    for _ in range(2 * int(np.log2(max(K0, 1))) + 6):
        s, b, off, i, side, phi = offsets(K)
        high, low = s > r + half, s < r - half
        flag = (phi > 0) & (off != 0) & (((h[b] > 0) & high[i]) | ((h[b] < 0) & low[i]))
        if not flag.any():
            return s
        hit = np.zeros((2, nb), bool)
        hit[side[flag], b[flag]] = True
        K[hit] //= 2
    return offsets(np.zeros_like(K))[0]  # every bump its own point alone: in every tube by construction


def chase(q, g: Grown, tol: float, key: str, closed: bool, end_tangents, backend: str, *, inner: float = 0.98,
          report=None, clothoid_bumps: Optional[bool] = None):
    """Knots added locally where the fit ``g`` leaves points farther than ``tol`` (noise a smooth curve
    cannot reach).  Returns ``(grown, order)``: the new fit, on the data taken in ``order``.
    ``clothoid_bumps``: in a radius family, the spans across the bumps are clothoid spans (default: above
    ``_LARGE`` points).

    Each data point q_j is c_j + r_j N_j, c_j its foot point on g's curve (extended along the end
    tangent beyond an open curve's ends), N_j the normal there.  The knots' targets are
    w_j = c_j + s_j N_j with normal offsets s from bumps around the points over ``inner`` · tol
    (:func:`_bump_offsets`), so that |q_j − w_j| = |r_j − s_j| ≤ ``inner`` · tol for every point; the
    targets lie on one curve, g's curve with the bumps, in the order of the feet's arclengths (noisy data
    are out of order along the curve by the noise), which is the ``order`` the data are taken in.
    :func:`grow` then adds knots from w, starting from g's knots and the bumps' peaks and ends, until the
    data are within tol.  Away from the bumps w lies on g's curve, so the fit keeps its shape there.
    Feasible by construction: were every point a knot, each would be within ``inner`` · tol."""
    from .fit_points import _evaluate

    m = len(q)
    state = g.state
    L = state.L()
    S = np.concatenate([[0.0], np.cumsum(L)])
    ev = _evaluate(state, state.u, g.spans, g.t, backend=backend)
    d = q - ev["p"]
    along = d[:, 0] * np.cos(ev["phi"]) + d[:, 1] * np.sin(ev["phi"])
    a = S[g.spans] + g.t * L[g.spans] + along  # arclength of each foot point (beyond an open curve's ends: negative
    if closed:                                 # or past the length, on the end tangent's line)
        a %= S[-1]
    order = np.argsort(a, kind="stable")
    q, a = q[order], a[order]
    # the curve's points, tangents and normals at those arclengths, evaluated there: targets of consecutive
    # points whose feet are close lie on one curve, not off it by the projections' round-off
    span = np.clip(np.searchsorted(S, a, side="right") - 1, 0, state.n - 1)
    tt = np.clip((a - S[span]) / L[span], 0.0, 1.0)
    ev = _evaluate(state, state.u, span, tt, backend=backend)
    T = np.c_[np.cos(ev["phi"]), np.sin(ev["phi"])]
    N = np.c_[-T[:, 1], T[:, 0]]
    c = ev["p"] + (a - S[span] - tt * L[span])[:, None] * T  # (on the end tangent's line beyond the ends)
    d = q - c
    r = d[:, 0] * N[:, 0] + d[:, 1] * N[:, 1]
    # q − c has a small tangential part where a foot had not converged: the tube's half-width takes it off
    tan = np.abs(d[:, 0] * T[:, 0] + d[:, 1] * T[:, 1])
    ti = inner * tol
    out_ = np.hypot(r, tan) > tol
    # the tube each point allows the curve's offset s in: within ti of an over-tol point (it is brought
    # there), no farther than the point is now from any other (s = 0 always allowed)
    lim = np.where(out_, ti, np.maximum(ti, np.hypot(r, tan)))
    half = np.sqrt(np.maximum(lim**2 - tan**2, 0.0))
    over = np.flatnonzero(out_)
    if np.any(np.abs(r[over]) <= half[over]):  # unreachable along the normal (a large tangential part)
        raise ConvergenceError("a point over tol is off its foot point along the curve: no bump reaches it")
    K0 = max(1, m // (2 * max(state.n, 1)))
    s = _bump_offsets(a, r, half, over, K0, closed, float(S[-1])) if len(over) else np.zeros(m)
    w = c + s[:, None] * N
    bumped = np.flatnonzero(s != 0)
    # knots from the start: g's, and each bump's run of points sampled at 9 places (its ends included),
    # enough for an interpolant to follow its shape (grow adds the rest where needed)
    lo = bumped[np.flatnonzero(np.diff(bumped, prepend=-2) > 1)] - 1
    hi = bumped[np.flatnonzero(np.diff(bumped, append=m + 2) > 1)] + 1
    lo, hi = np.clip(lo, 0, m - 1), np.clip(hi, 0, m - 1)
    # (evenly by the length along w, not by points: a bump's steep sides get knots too)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(w, axis=0).T))])
    frac = np.linspace(0.0, 1.0, 17)
    at = arc[lo][:, None] + (arc[hi] - arc[lo])[:, None] * frac[None, :]
    runs = np.clip(np.searchsorted(arc, at.ravel()), 0, m - 1)
    inv = np.empty(m, int)
    inv[order] = np.arange(m)
    start = np.concatenate([inv[g.idx], over, runs, [0] if closed else [0, m - 1]])
    start = np.unique(start % m if closed else np.clip(start, 0, m - 1))
    # large data in a radius family: the spans across a bump are clothoids.  A bump inflects twice, which no
    # radius span takes (the rule of kind="auto" at inflections), and the family's Newton on the bumped knots
    # (hundreds of bumps) fails, where measured, until almost every point is a knot (25,000 points: 12,093
    # spans; 30,000: refused after 30 s); from the clothoid interpolant, exact on the bumps' spans, it converges
    # (fit_families.mixed_interpolant).  The base curve between the bumps keeps the family's spans.  (Up to
    # _LARGE points the family's own bumps, as before: as many spans, curvature extrema within ±20 %.)
    out = grow(q, w, tol, key, closed, end_tangents, backend, start=start, report=report, local=True,
               clothoid_at=(s != 0) if (m > _LARGE if clothoid_bumps is None else clothoid_bumps) else None)
    if out.max_distance > tol:  # a foot point on a bump's far side: measured again from more starts
        out.d = nearest(out.state, q, out.spans, out.t, out.d, np.flatnonzero(out.d > tol), backend)
    out.z = w
    return out, order


def noise_level(q, closed: bool) -> float:
    """Standard deviation σ of isotropic Gaussian noise on densely sampled data, from their third
    differences: Δ³ of a smooth curve sampled densely is nearly zero, Δ³ of independent noise has
    variance 20σ² per coordinate; the median of the squares (0.4549 times the variance for a normal
    deviate) makes it robust to the curve's own bends."""
    d3 = np.diff(np.vstack([q, q[:3]]) if closed else q, n=3, axis=0)
    return float(np.sqrt(np.median(d3.ravel() ** 2) / (0.4549 * 20.0)))


def noisy_for(q, tol: float, free: int, closed: bool, sigma: Optional[float] = None) -> bool:
    """Whether noise makes the interpolants of raw data points over ``tol`` (the prediction
    :func:`symspiral.fit` orders its candidates by): ``tol`` below σ √(2 ln ``free``), σ the noise level
    (:func:`noise_level`), ``free`` the points that are not knots.  Such a point is off an interpolant of
    raw points by its own noise, independent of the knots', plus the interpolant's share of theirs; the
    largest of ``free`` independent normal offsets of variance σ² is near σ √(2 ln free) (the extreme of
    a normal sample), and with the interpolant's share added it exceeds that with high probability.  A
    prediction, not a bound: where it fails, the smoothed data's fit, within tol, stands.  ``sigma``: a
    noise level given (:func:`symspiral.core.fit.noise_sigma`, which tells the curve's own differences
    from noise), else :func:`noise_level`."""
    if free < 2:
        return False
    if sigma is None:
        sigma = noise_level(q, closed)
    return bool(sigma > 0 and tol < sigma * np.sqrt(2.0 * np.log(free)))


def smooth_lsq(q, sigma: float, closed: bool, bins: int = 2000) -> np.ndarray:
    """The Whittaker smoother (:func:`_whittaker`, on the means of bins of consecutive points beyond
    ``bins`` points) of the largest λ whose normal offsets' root mean square stays within 1.02 σ: a
    least-squares smooth curve through the noise (the discrepancy principle), not a minimax one."""
    _, cnt, qb, expand = _binned(q, closed, bins)

    def at(lam):
        return expand(_whittaker(qb, cnt, lam, closed))

    lo, hi, best = -4.0, 11.0, None
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        try:
            z = at(10**mid)
            ok = np.sqrt(np.mean(_normal_offsets(z, q, closed) ** 2)) <= 1.02 * sigma
        except np.linalg.LinAlgError:
            ok = False
        if ok:
            lo, best = mid, z
        else:
            hi = mid
    return best if best is not None else at(10**lo)


def lsq_base(q, tol: float, key: str, closed: bool, end_tangents, backend: str, report=None) -> Optional[Grown]:
    """A smooth fit near the least-squares curve through noisy data: an interpolant of the smoothed data
    (:func:`smooth_lsq`) grown within 0.1 ``tol`` of them (on a reduced set of about 10,000 of them), and
    the data's distances to it.  The base :func:`chase` adds its local knots to; None when σ cannot be
    estimated or no interpolant grows."""
    m = len(q)
    sigma = noise_level(q, closed)
    if not sigma > 0:
        return None
    z = smooth_lsq(q, sigma, closed)
    sub = reduced(m, closed)
    try:
        gs = grow(z[sub], z[sub], 0.1 * tol, key, closed, end_tangents, backend)
    except ConvergenceError:
        return None
    idx = sub[gs.idx]
    spans, t, d = distances(gs.state, q, idx, backend)
    g = Grown(idx, gs.state, gs.spline, spans, t, d, gs.loops)
    g.z = z
    if report is not None:
        report(g, f"interpolated {len(idx)} points")
    return g
