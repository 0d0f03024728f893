"""Curvature extrema removed from a fit while it stays within ``tol`` (:func:`fair_extrema`, :func:`fair_fit`).

A clothoid spline's curvature is linear along each span, so its curvature extrema are the knots where
the differences Δκ_i = κ_{i+1} − κ_i change sign (so are those of every family whose curvature is
monotone on a span: the log spiral, ρ linear; the log-aesthetic curves, ρ^α linear; a declared blend
of the end values).  Fixing a sign σ_i for every span and asking
σ_i (Δκ_i + Δδκ_i) ≥ 0 is a set of linear inequalities on the knot curvatures: the extrema of any
curve meeting them are at most the sign changes of σ.  Two hierarchies of simpler patterns are tried
(:func:`patterns`): the signs of the differences of the knot curvatures smoothed by Gaussians of growing
width in arclength (scale space: fewer extrema at each width), then, below the fewest found, the fit's
own Δκ simplified by persistence (:func:`persistence_patterns`: the monotone run of least net curvature
change merged into its neighbours).  Along each the simplest pattern whose curve can be brought within
``tol`` is looked for by bisection, the smoothed hierarchy's simplest pattern tried first (feasibility
is not monotone along a hierarchy, so this finds a simple pattern, not always the simplest).  Last, the
simpler patterns that failed within 30 % of tol are resumed from the nearest curve reached, the spans
holding the points over tol divided in two where the steps stall (:func:`_split`; the knots fixed had
left the pattern too little freedom where it binds).  Last of all, from the fairest curve found, every
span divided in two, the nearest simpler pattern of each of its own hierarchies is tried by steps that
hold every residual (:func:`_polish`: no point comes up unseen between steps, each step measured and
shortened when the whole one is no nearer), again from each curve found while the stage's own programs
last; a pattern costs one small program when a relaxation of its first step (a few residuals per span)
is over tol already.  Then the knots that division put in are removed again wherever the curve stays
within tol with its pattern (:func:`_merge_back`: in one program the removed knots' curvatures held on
the interpolant of their neighbours', so that removing them, :func:`_merge`, leaves a clothoid spline
as it is; greedy, the knots nearest that interpolant first).  Every knot already on that interpolant (or
inside an arc) is removed at the end (:func:`_redundant`: the same curve, fewer spans).

For one pattern the curve is moved by sequential linear programming: the knot curvatures κ_i, a
rigid motion (δp_0, δθ_0) and a uniform scale ε (lengths L_i(1+ε), curvatures κ_i/(1+ε)) are the
unknowns, the span lengths otherwise fixed.  To first order a data point's distance is
r_j − e_j · δc(s_j), e_j the unit normal at its foot point (where the foot is an open curve's end,
also the tangent: the distance is the length of both components, bounded in the program along eight
directions and along the residual's own, where the bound is exact to first order), and

.. math::  δc(s) = δp_0 + δθ_0\\,R(c(s) − p_0) + ε\\,(c(s) − p_0) + \\sum_i δκ_i \\int_0^s H_i(σ)\\,R\\,T(σ)\\,dσ,

R the quarter turn, T the unit tangent, H_i(σ) = ∫_0^σ h_i the integral of knot i's hat function h_i
(κ is linear between knots).  Beyond the hat's support H_i is its area A_i = (L_{i−1} + L_i)/2, so
the integral there is its value at s_{i+1} plus A_i R (c(s) − c(s_{i+1})): only the two spans next to
a knot need quadrature (Gauss–Legendre; the clothoid's heading is the quadratic
θ_k + κ_k τ + Δκ_k τ²/(2 L_k)); the rows are checked against finite differences of the chain in
tests/test_fit_fair.py.  Each linear program minimises the largest linearised distance over a few
residuals per span (the largest of each sign, those near tol) within a trust region on δκ and the rigid
motion; the step is kept when the measured largest distance (foot points by Newton,
:func:`symspiral.core.fit_points._project`) decreases.  The programs are tall and dense (a row per
residual, a column per knot), so each is solved as its dual (:mod:`symspiral.core.lp`: HiGHS's dual
simplex on a basis of the columns' size), a residual well on one side entering with that side's row
alone, the other sides checked at the solution and added where violated (to the model solved, HiGHS
going on from its optimal basis).  A pattern is given up when
the linear model's own optimum stays over tol (the knots leave it no way within tol to first order),
after three stalled steps, or when dividing spans did not lower that optimum; the whole step's budget
counts programs by their size (rows × columns), never by the clock, so its result does not depend on
the machine.  A closed contour
keeps its closure as linear equalities (end point, turning, curvature), restored to round-off by
minimum-norm Newton steps after every step, on the chain (:func:`_close`; a faster restoration of a closed
contour of other families than the clothoid on the spans' chords, :func:`_close_chords`, is kept behind
:data:`_CHORD_NEWTON`, off: see :func:`_restored_from`); so does an open curve its held end conditions
(:class:`Hold`: given end tangents, end curvatures of a G2 join, end points pinned at corners).

Spans of another family are chained with their own kernels (:func:`chain`) and linearised by
:func:`family_rows` (the kernel's derivatives on a knot's two spans, the rest of the curve moved
rigidly; the clothoid's closed forms above are its special case, and both are checked against finite
differences in the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import lp

__all__ = ["fair_extrema", "fair_fit", "chain", "sensitivity_rows", "patterns", "Hold"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
# a knot curvature difference this small relative to the largest is no sign (the linear programs meet
# σ Δκ ≥ 0 to HiGHS's feasibility tolerance, 1e-7 of the scaled columns; fairness() ignores far more)
_ZERO = 1e-7
_SPLIT_AT, _SPLIT_RADIUS = 1.0, 0.01  # spans of the points over tol halved; the trust region after it
_FLAT = 0.005  # a linear model's optimum over tol that fell less than this fraction: the pattern stuck
_STALLS = 3  # steps in a row that gained under 0.3 % of tol: a pattern given up (its divisions done)
_ONE_SIDED = 0.25  # a residual beyond this fraction of the largest keeps only its own side's row
_PROGRAM = 60_000  # rows × columns of the linear programs a fair step's budget counts as one
_WARM_CUTS = True  # cutting-plane rounds on the program solved (False: each a fresh program)
_REPLAY = True  # an attempt made again from the same start taken as it was (fair_extrema; False: solved again)
_FAR = 3.0  # a last-stage relaxation this many times tol: the next pattern from that curve not tried
_ROUND = 1e-12  # a knot curvature within this fraction of the largest of its neighbours' line or arc: removable


@dataclass(frozen=True)
class Hold:
    """End conditions an open curve keeps while it is faired (None: free): the start and end tangent
    angles, curvatures and points, in the fit frame."""

    start_angle: Optional[float] = None
    end_angle: Optional[float] = None
    start_kappa: Optional[float] = None
    end_kappa: Optional[float] = None
    start_point: Optional[np.ndarray] = None
    end_point: Optional[np.ndarray] = None

    @property
    def any(self) -> bool:
        return any(v is not None for v in (self.end_angle, self.start_kappa, self.end_kappa, self.end_point))


def chain(kappa, L, theta0: float, p0, families=None):
    """Knot angles and positions of the spline with knot curvatures ``kappa`` and span lengths ``L``
    from angle ``theta0`` at point ``p0``: clothoid spans (``families`` None; the heading exact, the
    chords by the clothoid kernel) or spans of the given families (each span's heading change and chord
    by its family's kernel, its end values in the family's terms: radii for the log spiral)."""
    from .fit_points import _make_state, span_points

    kappa, L = np.asarray(kappa, float), np.asarray(L, float)
    n = len(L)
    if families is None or all(f == "clothoid" for f in families):
        out = span_points("clothoid", np.ones(n), kappa[:-1], kappa[1:], L)
        turn = L * 0.5 * (kappa[:-1] + kappa[1:])
    else:
        st = _make_state(tuple(families), kappa, L, np.zeros(n + 1), np.zeros((n + 1, 2)), False)
        a, b, _, _ = st.end_values()
        out = {k: np.empty(n) for k in ("x", "y", "heading")}
        for fam, mask in st.groups:
            # (the spans numbered as given, as :func:`symspiral.core.fit_points._evaluate` gives them: a
            # quadrature family's one table of these spans then serves the chain, the rows and the foot
            # points alike; by value, a table of the distinct spans in sorted order, built again for those)
            cnt = int(mask.sum())
            o = span_points(fam, np.ones(cnt), a[mask], b[mask], L[mask], index=np.arange(cnt))
            for k in out:
                out[k][mask] = o[k]
        turn = out["heading"]
    theta = theta0 + np.concatenate([[0.0], np.cumsum(turn)])
    c, s = np.cos(theta[:-1]), np.sin(theta[:-1])
    steps = np.stack([c * out["x"] - s * out["y"], s * out["x"] + c * out["y"]], axis=1)
    P = np.asarray(p0, float) + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    return theta, P


def _local_integrals(kappa, L, theta, k, x):
    """a_k(x) = ∫_0^x τ²/(2L_k) R T dτ and b_k(x) = ∫_0^x (A_k − (L_k − τ)²/(2L_k)) R T dτ on span k
    (the knots' hat integrals on their two spans), each (m, 2), by Gauss–Legendre."""
    Lk = L[k]
    A = 0.5 * (np.concatenate([[0.0], L]) + np.concatenate([L, [0.0]]))  # hat areas, knots 0..n
    tau = 0.5 * x[:, None] * (1.0 + _GL_X[None, :])  # (m, g)
    w = 0.5 * x[:, None] * _GL_W[None, :]
    phi = theta[k][:, None] + kappa[k][:, None] * tau + (kappa[k + 1] - kappa[k])[:, None] * tau**2 / (2 * Lk[:, None])
    rt = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)  # R T, (m, g, 2)
    ha = tau**2 / (2 * Lk[:, None])
    hb = A[k][:, None] - (Lk[:, None] - tau) ** 2 / (2 * Lk[:, None])
    a = np.einsum("mg,mgc->mc", w * ha, rt)
    b = np.einsum("mg,mgc->mc", w * hb, rt)
    return a, b


def sensitivity_rows(kappa, L, theta, P, k, x, c, e):
    """Rows e_j · ∂c(s_j)/∂(δp_0x, δp_0y, δθ_0, ε, δκ_0 … δκ_n) of points c_j on spans k_j at
    arclength x_j into their span, projected on the unit vectors e_j: an (m, n + 5) array."""
    kappa, L, theta, P = (np.asarray(v, float) for v in (kappa, L, theta, P))
    n = len(L)
    m = len(k)
    A = 0.5 * (np.concatenate([[0.0], L]) + np.concatenate([L, [0.0]]))
    span = np.arange(n)
    aL, bL = _local_integrals(kappa, L, theta, span, L.copy())  # whole spans
    a, b = _local_integrals(kappa, L, theta, k, x)
    # G_i(s_{i+1}) = a_{i-1}(L_{i-1}) + b_i(L_i) for knots i = 0..n-1
    Gend = bL + np.vstack([np.zeros(2), aL[:-1]])
    rot = lambda v: np.stack([-v[..., 1], v[..., 0]], axis=-1)  # noqa: E731 (quarter turn R)
    W = Gend - A[:n, None] * rot(P[1:])  # (n, 2): G_i(s) = W_i + A_i R c(s) beyond the hat
    rows = np.zeros((m, n + 5))
    p0 = P[0]
    rows[:, 0:2] = e
    rows[:, 2] = np.einsum("mc,mc->m", e, rot(c - p0))
    rows[:, 3] = np.einsum("mc,mc->m", e, c - p0)
    far = e @ W.T + np.einsum("mc,mc->m", e, rot(c))[:, None] * A[None, :n]  # (m, n)
    far = np.where(np.arange(n)[None, :] < k[:, None], far, 0.0)
    rows[:, 4:4 + n] = far
    jj = np.arange(m)
    g_k = b + np.where((k > 0)[:, None], aL[np.maximum(k - 1, 0)], 0.0)
    rows[jj, 4 + k] = np.einsum("mc,mc->m", e, g_k)
    rows[jj, 5 + k] = np.einsum("mc,mc->m", e, a)
    return rows


def _is_clothoid(families) -> bool:
    return all(f == "clothoid" for f in families)


def family_rows(families, kappa, L, theta, P, k, t, c, e):
    """:func:`sensitivity_rows` for spans of any family (points at fractions ``t`` of spans ``k``), and
    the turning's derivatives ∂(θ_n − θ_0)/∂κ_i: ((m, n + 5), (n + 1,)).

    A knot curvature κ_i is an end value of its two spans (in the family's terms: ρ = 1/κ for the log
    spiral, ∂ρ/∂κ = −ρ²).  On those spans a point moves by the kernel's own ∂c/∂(a, b)
    (:func:`symspiral.core.fit_points._evaluate`); the ends of the spans move by the same at t = 1, and
    their heading changes dT by central differences of the kernel's heading; beyond them the curve moves
    rigidly: δc = δP_end + dT R (c − P_end), span i − 1's end first, then span i's.  For the clothoid
    this is :func:`sensitivity_rows` (dT = (L_{i−1} + L_i)/2, tested)."""
    from .fit_points import _evaluate, _make_state

    kappa, L, theta, P = (np.asarray(v, float) for v in (kappa, L, theta, P))
    n = len(L)
    st = _make_state(tuple(families), kappa, L, theta, P, False)
    a, b, inv_a, inv_b = st.end_values()
    # ∂(end value)/∂κ of each span's two knots: a radius span's end value is ρ = 1/κ whatever its knot's
    # unknown, ∂ρ/∂κ = −ρ²; a curvature span's is κ.  The kernel's heading is differenced in the end value
    # itself, so it takes this factor on every radius span; _evaluate's ∂c/∂(a, b) are in the knot's
    # unknown (already in κ at a curvature knot, the factor applied there), so it takes the factor only
    # where that unknown is ρ.
    dadk = np.where(st.radius_span, -a * a, 1.0)
    dbdk = np.where(st.radius_span, -b * b, 1.0)
    cda = np.where(inv_a, 1.0, dadk)  # ∂(knot unknown)/∂κ, for _evaluate's derivatives
    cdb = np.where(inv_b, 1.0, dbdk)
    span = np.arange(n)
    De = _evaluate(st, st.u, span, np.ones(n), derivatives=True)["D"]
    dPa, dPb = De[:, :, 3] * cda[:, None], De[:, :, 4] * cdb[:, None]  # ∂P_{k+1}/∂κ_k, ∂κ_{k+1}
    dTa, dTb = np.empty(n), np.empty(n)
    for fam, mask in st.groups:  # heading at the span's end: central differences in a and b
        da, db = _heading_differences(fam, a[mask], b[mask], L[mask])  # (the heading alone: no chord quadrature)
        dTa[mask] = da * dadk[mask]
        dTb[mask] = db * dbdk[mask]
    rot = lambda v: np.stack([-v[..., 1], v[..., 0]], axis=-1)  # noqa: E731 (quarter turn R)
    zero = np.zeros((1, 2))
    dPb_up = np.vstack([zero, dPb])  # knot i: span i − 1's end (as its b), none before knot 0
    dTb_up = np.concatenate([[0.0], dTb])
    dPa_own = np.vstack([dPa, zero])  # knot i: span i's end (as its a), none after knot n
    dTa_own = np.concatenate([dTa, [0.0]])
    V = dTb_up + dTa_own  # the turning's derivatives
    Pn = np.vstack([P, P[-1:]])
    U = dPb_up - dTb_up[:, None] * rot(P) + dPa_own - dTa_own[:, None] * rot(Pn[1:])
    m = len(k)
    rows = np.zeros((m, n + 5))
    p0 = P[0]
    rows[:, 0:2] = e
    rows[:, 2] = np.einsum("mc,mc->m", e, rot(c - p0))
    rows[:, 3] = np.einsum("mc,mc->m", e, c - p0)
    far = e @ U.T + np.einsum("mc,mc->m", e, rot(c))[:, None] * V[None, :]  # (m, n + 1)
    rows[:, 4:] = np.where(np.arange(n + 1)[None, :] < k[:, None], far, 0.0)
    t = np.asarray(t, float)
    if m and np.all(t == 1.0):  # points at their spans' ends (the closure's, the end conditions'): those rows
        Dp = De[k]  # of De (each point's evaluation is its own: the same numbers)
    else:
        Dp = _evaluate(st, st.u, k, t, derivatives=True)["D"]
    jj = np.arange(m)
    own = Dp[:, :, 3] * cda[k][:, None] + dPb_up[k] + dTb_up[k][:, None] * rot(c - P[k])
    rows[jj, 4 + k] = np.einsum("mc,mc->m", e, own)
    rows[jj, 5 + k] = np.einsum("mc,mc->m", e, Dp[:, :, 4] * cdb[k][:, None])
    return rows, V


def _rows(g, P, k, t, c, e):
    """Rows of points at fractions t of spans k of the spline ``g`` (knots P): the clothoid's
    closed forms, or :func:`family_rows`; and the turning's derivatives."""
    if _is_clothoid(g.families):
        A = 0.5 * (np.concatenate([[0.0], g.L]) + np.concatenate([g.L, [0.0]]))
        return sensitivity_rows(g.kappa, g.L, g.theta, P, k, t * g.L[k], c, e), A
    return family_rows(g.families, g.kappa, g.L, g.theta, P, k, t, c, e)


def persistence_patterns(dk, closed: bool, floor: int):
    """Sign patterns from the fit's Δκ simplified by persistence: each the previous one with its monotone
    run of least |net Δκ| merged into its neighbours (two extrema fewer, one at an open end), down to
    ``floor`` extrema.  Returns a list of (σ, extrema), the fit's own pattern first."""
    sig = np.sign(np.where(np.abs(dk) <= _ZERO * np.max(np.abs(dk), initial=0.0), 0.0, dk))
    if not np.any(sig):
        return [(np.ones(len(dk)), 0)]
    nz = np.flatnonzero(sig)
    idx = np.maximum.accumulate(np.where(sig != 0, np.arange(len(sig)), -1))
    idx = np.where(idx < 0, nz[-1] if closed else nz[0], idx)
    sig = sig[idx]
    runs = []  # [sign, net Δκ, spans]
    for i, sg in enumerate(sig.tolist()):  # a short loop over spans, not data points
        if runs and runs[-1][0] == sg:
            runs[-1][1] += dk[i]
            runs[-1][2].append(i)
        else:
            runs.append([sg, dk[i], [i]])
    if closed and len(runs) > 1 and runs[0][0] == runs[-1][0]:
        last = runs.pop()
        runs[0][1] += last[1]
        runs[0][2] = last[2] + runs[0][2]

    def count(rr):
        return len(rr) if closed else len(rr) - 1

    def sigma(rr):
        out = np.empty(len(dk))
        for sg, _, spans in rr:
            out[spans] = sg
        return out

    result = [(sigma(runs), count(runs))]
    while count(runs) > floor and len(runs) > (2 if closed else 1):
        j = min(range(len(runs)), key=lambda i: abs(runs[i][1]))
        r = len(runs)
        if closed:
            rr = runs[(j - 1) % r:] + runs[:(j - 1) % r]  # run j second: its neighbours first and third
            runs = [[rr[0][0], rr[0][1] + rr[1][1] + rr[2][1], rr[0][2] + rr[1][2] + rr[2][2]]] + rr[3:]
        else:
            nb = [i for i in (j - 1, j + 1) if 0 <= i < r]
            lo, hi = min(nb + [j]), max(nb + [j])
            merged = [runs[nb[0]][0], sum(runs[i][1] for i in range(lo, hi + 1)),
                      [sp for i in range(lo, hi + 1) for sp in runs[i][2]]]
            runs = runs[:lo] + [merged] + runs[hi + 1:]
        if count(runs) >= floor:
            result.append((sigma(runs), count(runs)))
    return result


def patterns(kappa, L, closed: bool, floor: int, levels: int = 28):
    """Sign patterns σ (one per span) with fewer and fewer extrema: the signs of the differences of the
    knot curvatures smoothed by a Gaussian in arclength (a kernel average over the knots, periodic on
    a closed contour) of widths from the shortest span to the curve's length; the fit's own pattern
    first, then one pattern per extrema count (decreasing) down to ``floor``.

    Returns a list of (σ, extrema)."""
    kappa, L = np.asarray(kappa, float), np.asarray(L, float)
    s = np.concatenate([[0.0], np.cumsum(L)])
    total = s[-1]

    def pattern(k):
        dk = np.diff(k)
        sig = np.sign(np.where(np.abs(dk) <= _ZERO * np.max(np.abs(dk), initial=0.0), 0.0, dk))
        if not np.any(sig):
            return np.ones(len(dk)), 0
        nz = np.flatnonzero(sig)
        # a span with Δκ = 0 (an arc) takes the sign of the span before it
        idx = np.maximum.accumulate(np.where(sig != 0, np.arange(len(sig)), -1))
        idx = np.where(idx < 0, nz[-1] if closed else nz[0], idx)
        sig = sig[idx]
        ext = int(np.count_nonzero(sig[1:] != sig[:-1]))
        if closed and sig[0] != sig[-1]:
            ext += 1
        return sig, ext

    out = [pattern(kappa)]
    ds = s[:, None] - s[None, :]
    if closed:
        ds = (ds + 0.5 * total) % total - 0.5 * total
    w_knot = 0.5 * (np.concatenate([[0.0], L]) + np.concatenate([L, [0.0]]))  # arclength each knot stands for
    if closed:
        w_knot[0] = w_knot[-1] = 0.5 * (L[0] + L[-1])
    for h in np.geomspace(max(float(L.min()), 1e-3 * total), total, levels):
        W = np.exp(-0.5 * (ds / h) ** 2) * w_knot[None, :]
        if closed:
            W[:, -1] = 0.0  # knot n is knot 0
        k = (W @ kappa) / W.sum(axis=1)
        sig, ext = pattern(k)
        if ext < out[-1][1] and ext >= floor:
            out.append((sig, ext))
    return out


class _Geom:
    """A clothoid spline by (κ, L, θ_0, p_0): its knots' angles and points, and the end conditions held."""

    def __init__(self, kappa, L, theta0, p0, closed, hold: Optional["Hold"] = None, families=None,
                 chained: Optional["_Geom"] = None):
        self.kappa, self.L = np.asarray(kappa, float), np.asarray(L, float)
        self.closed = closed
        self.hold = hold if hold is not None else Hold()
        self.families = tuple(families) if families is not None else ("clothoid",) * len(self.L)
        if chained is not None:  # a curve of these spans from the same start: its chain, not made again
            self.theta, self.P, self._open = chained.theta, chained.P, chained._open
            return
        self.theta, self.P = chain(self.kappa, self.L, theta0, p0, self.families)
        if not (np.all(np.isfinite(self.theta)) and np.all(np.isfinite(self.P))):
            raise ValueError("the spans' end values leave their family (a log spiral's curvature through zero)")
        self._open = None
        if closed:
            self._open = self.P.copy()  # the chain's own end, kept for closure() (a chain of a quadrature
            # family costs a span evaluation each; the closure is asked for at every Newton step)
            self.P[-1] = self.P[0]

    def closure(self):
        """Closure residuals (x, y, turning − 2πw, κ_n − κ_0) of a closed contour (its chain unclosed)."""
        if self._open is None:
            theta, P = chain(self.kappa, self.L, self.theta[0], self.P[0], self.families)
        else:  # the same chain, from the same start, as __init__ computed
            theta, P = self.theta, self._open.copy()
        w = 2 * math.pi * round((theta[-1] - theta[0]) / (2 * math.pi))
        return np.array([P[-1, 0] - P[0, 0], P[-1, 1] - P[0, 1], theta[-1] - theta[0] - w,
                         self.kappa[-1] - self.kappa[0]]), P


class _Curve(_Geom):
    """A :class:`_Geom`, its state and its data points' foot points and distances."""

    def __init__(self, kappa, L, theta0, p0, closed, q, spans, t, backend, hold: Optional["Hold"] = None,
                 families=None, chained: Optional[_Geom] = None):
        from .fit_points import _evaluate, _make_state, _project

        super().__init__(kappa, L, theta0, p0, closed, hold, families, chained)
        n = len(self.L)
        self.state = _make_state(self.families, self.kappa, self.L, self.theta, self.P, closed)
        # (a foot point short of converged gives |q − c(t)| above the distance: a bound, and the fit
        # measures its result again with more sweeps)
        self.spans, self.t = _project(self.state, self.state.u, q, spans, t, backend, sweeps=4)
        ev = _evaluate(self.state, self.state.u, self.spans, self.t, backend=backend)
        self.c = ev["p"]
        dv = q - self.c
        self.d = np.hypot(*dv.T)
        # residual directions: the unit normal at each foot point; a point whose foot is an open curve's
        # end (the data's end points, and any beyond the ends) also along the tangent, its distance the
        # length of both
        nrm = np.stack([-np.sin(ev["phi"]), np.cos(ev["phi"])], axis=1)
        if closed:
            self.ends = np.zeros(0, int)
        else:  # every point whose foot is an end of the curve (the data's end points among them)
            at_end = ((self.spans == 0) & (self.t <= 0.0)) | ((self.spans == n - 1) & (self.t >= 1.0))
            self.ends = np.flatnonzero(at_end)
        tng = np.stack([np.cos(ev["phi"][self.ends]), np.sin(ev["phi"][self.ends])], axis=1)
        self.rows = np.concatenate([np.arange(len(q)), self.ends])  # the data point of each residual
        self.e = np.vstack([nrm, tng])
        self.r = np.einsum("mc,mc->m", self.e, dv[self.rows])

    @property
    def dmax(self) -> float:
        return float(self.d.max())


def _closure_rows(cur: _Geom) -> np.ndarray:
    """∂(closure residuals)/∂x, (4, n + 5) (x as in :func:`sensitivity_rows`)."""
    n = len(cur.L)
    _, P = cur.closure()
    end = P[-1:].copy()
    k = np.array([n - 1, n - 1])
    rows, A = _rows(cur, P, k, np.ones(2), np.vstack([end, end]), np.eye(2))
    rows[:, 0:2] -= np.eye(2)  # the residual is c(L) − p_0
    turn = np.zeros(n + 5)
    turn[4:] = A
    kap = np.zeros(n + 5)
    kap[4 + n], kap[4] = 1.0, -1.0
    return np.vstack([rows, turn, kap])


def _held(cur: _Geom, rows: bool = True):
    """The equality constraints of ``cur`` (its closure, the held end angle, end curvatures and end
    point): residuals g (k,) and their rows ∂g/∂x (k, n + 5) (``rows`` False: the residuals alone,
    rows None).  The turning θ_n − θ_0 = Σ A_i κ_i is
    linear in δκ and unchanged by the scale; a held end curvature κ/(1 + ε) is linearised as
    δκ − κ ε; the end point's rows are those of :func:`sensitivity_rows` along the axes."""
    n = len(cur.L)
    h = cur.hold
    if not rows:
        res = [cur.closure()[0]] if cur.closed else []
        if h.end_angle is not None:
            res.append([cur.theta[-1] - h.end_angle])
        for j, target in ((0, h.start_kappa), (n, h.end_kappa)):
            if target is not None:
                res.append([cur.kappa[j] - target])
        if h.end_point is not None:
            res.append(cur.P[-1] - h.end_point)
        return (np.concatenate(res) if res else np.zeros(0)), None
    res, rows = [], []
    if cur.closed:
        r, _ = cur.closure()
        res.append(r)
        rows.append(_closure_rows(cur))
    A = None
    if h.end_angle is not None or h.end_point is not None:
        end = np.vstack([cur.P[-1], cur.P[-1]])
        end_rows, A = _rows(cur, cur.P, np.array([n - 1, n - 1]), np.ones(2), end, np.eye(2))
    if h.end_angle is not None:
        row = np.zeros(n + 5)
        row[2], row[4:] = 1.0, A
        res.append([cur.theta[-1] - h.end_angle])
        rows.append(row[None])
    for j, target in ((0, h.start_kappa), (n, h.end_kappa)):
        if target is not None:
            row = np.zeros(n + 5)
            row[3], row[4 + j] = -cur.kappa[j], 1.0
            res.append([cur.kappa[j] - target])
            rows.append(row[None])
    if h.end_point is not None:
        rows.append(end_rows)
        res.append(cur.P[-1] - h.end_point)
    if not res:
        return np.zeros(0), np.zeros((0, n + 5))
    return np.concatenate(res), np.vstack(rows)


def _apply(cur: _Curve, x, q, backend) -> _Curve:
    eps = float(x[3])
    geom = _restored_from((cur.kappa + x[4:]) / (1.0 + eps), cur.L * (1.0 + eps), cur.theta[0] + x[2],
                          cur.P[0] + x[0:2], cur.closed, cur.hold, cur.families)
    # (geom's own chain: the chain from its first angle and knot, the same arithmetic, is the one it holds)
    return _Curve(geom.kappa, geom.L, geom.theta[0], geom.P[0], cur.closed, q, cur.spans, cur.t, backend, cur.hold,
                  cur.families, chained=geom)


def _restored(geom: _Geom, length: Optional[float] = None) -> _Geom:
    """``geom`` with a closed contour's closure and its held end conditions restored (:func:`_close`);
    ValueError where they are not, to 1e-12, or where the restored curve collapsed: a span's length not
    positive, or the whole length not within a factor 2 of ``length`` (default ``geom``'s own; the
    closure's equations are also met by a contour shrunk to a point, every |κ| ~ 1e19, where a Newton
    step's scale drives 1 + ε to 0)."""
    if geom.closed or geom.hold.any:
        if length is None:
            length = float(np.sum(geom.L))
        geom = _close(geom)
        res, _ = _held(geom, rows=False)
        if len(res) and not np.max(np.abs(res)) < 1e-12:
            raise ValueError("the closure or the held end conditions were not restored")
        total = float(np.sum(geom.L))
        if not (np.all(geom.L > 0.0) and 0.5 * length <= total <= 2.0 * length):
            raise ValueError(f"the restoration collapsed the curve (its length {total:.3g}, given {length:.3g})")
    return geom


def _restored_from(kappa, L, theta0: float, p0, closed: bool, hold: "Hold", families) -> _Geom:
    """:func:`_restored` of the curve (κ, L, θ_0, p_0).  With :data:`_CHORD_NEWTON` set, a closed contour
    with spans of another family than the clothoid (and no held end conditions) is first restored on its
    spans' chords alone (:func:`_close_chords`, no point table: 0.72 × the CPU of the noisy 600-point
    ``lac:2`` superellipse's fit), then chained once and finished by :func:`_restored` (to round-off in the
    chain's own arithmetic, most often with no iteration left).

    It is off: the two Newtons take the same steps to rounding (the same rows, the chains' central
    differences for the turning), but the chains' Newton is itself reproducible only to ~1e-11 relative
    (its start moved by one ulp moves its result by 2e-12 to 7e-12 in a 9-span contour: those differences'
    rounding), and the fair step's linear programs choose between near-equal steps on such differences.
    In 36 noisy closed superellipse fits (seeds 21–32 of ``tests/test_fit_heldout.noisy_held_out``;
    ``lac:2`` 500 points, ``logspiral`` 400, ``profile`` 300) the extrema were the same in all, but two
    ``lac:2`` fits had more spans (28 → 42, 31 → 44) and none fewer: 1032 spans against 1005, while the
    chains' Newton with a data point moved by one ulp kept all 36 fits' spans."""
    families = tuple(families)
    if not (_CHORD_NEWTON and closed and not hold.any and any(f != "clothoid" for f in families)):
        return _restored(_Geom(kappa, L, theta0, p0, closed, hold, families))
    kappa, L = np.asarray(kappa, float), np.asarray(L, float)
    p0 = np.asarray(p0, float)
    key = ("chords", kappa.tobytes(), L.tobytes(), float(theta0), p0.tobytes(), families)
    hit = _CLOSED.get(key)
    if hit is not None:
        return hit
    length = float(np.sum(L))
    kappa, L = _close_chords(kappa, L, float(theta0), p0, families)
    geom = _restored(_Geom(kappa, L, theta0, p0, closed, hold, families), length)
    _keep_closed(key, geom)
    return geom


def _close_chords(kappa, L, theta0: float, p0, families, iters: int = 24):
    """The knot curvatures and span lengths of a closed contour restored to its closure (x, y, turning − 2πw,
    κ_n − κ_0) by the minimum-norm Newton of :func:`_close`, in δκ and the scale, its chain and rows from
    one evaluation of the spans' kernels an iteration: each span's chord z and turning φ with their
    derivatives in its end values (:meth:`~symspiral.codegen.evaluation.FamilyKernels.span`, a quadrature
    family's chord by its compiled adaptive Gauss–Legendre sums), no point table.  With the spans' headings
    θ_i = θ_0 + Σ_{j<i} φ_j and knots P_{i+1} = P_i + R(θ_i) z_i, knot curvature κ_i moves the chain's end
    P_n by R(θ_{i−1}) ∂z_{i−1}/∂b + ∂φ_{i−1}/∂b R⊥(P_n − P_i) through span i − 1 and by
    R(θ_i) ∂z_i/∂a + ∂φ_i/∂a R⊥(P_n − P_{i+1}) through span i (the rest of the curve turned about that span's
    end; ∂a/∂κ = −a² for a radius), the turning by ∂φ_{i−1}/∂b + ∂φ_i/∂a: the closure rows of
    :func:`family_rows`, the chords' derivatives the kernel's own (the point table's to rounding), the
    turning's the chains' central differences (:func:`_heading_differences`: the kernel's exact ones differ
    from those by ~1e-10 relative, and moved the converged point by up to 9e-10).  Returns (κ, L)
    (converged or not: the caller finishes on the chain); ValueError where a span leaves its family."""
    from ..codegen.kernels import family_kernels
    from ..families import curvature_mask

    n = len(L)
    fam = np.asarray(families, object)
    groups = [(family_kernels(f, "auto"), np.flatnonzero(fam == f)) for f in dict.fromkeys(families)]
    radius = ~np.asarray(curvature_mask(tuple(families)), bool)
    zero = {len(i): np.zeros(len(i)) for _, i in groups}
    z, dz, phi, dphi = np.empty((2, n)), np.empty((2, 2, n)), np.empty(n), np.empty((2, n))
    rot = lambda v: np.stack([-v[..., 1], v[..., 0]], axis=-1)  # noqa: E731 (quarter turn R⊥)
    for _ in range(iters):
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(radius, 1.0 / kappa[:-1], kappa[:-1])
            b = np.where(radius, 1.0 / kappa[1:], kappa[1:])
            for fk, idx in groups:
                o = zero[len(idx)]
                out = fk.span(a[idx], b[idx], L[idx], o, o, o, o)
                res_, jac = out["residual"], out["jacobian"]
                z[:, idx], phi[idx] = res_[:2], res_[2]
                dz[:, :, idx], dphi[:, idx] = jac[:2, :2], jac[2, :2]
            for f, (_, idx) in zip(dict.fromkeys(families), groups):  # (the chains' rows: see below)
                dphi[0, idx], dphi[1, idx] = _heading_differences(f, a[idx], b[idx], L[idx])
        theta = theta0 + np.concatenate([[0.0], np.cumsum(phi)])
        c, s = np.cos(theta[:-1]), np.sin(theta[:-1])
        steps = np.stack([c * z[0] - s * z[1], s * z[0] + c * z[1]], axis=1)
        P = p0 + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(dz)) and np.all(np.isfinite(dphi))):
            raise ValueError("the spans' end values leave their family (a log spiral's curvature through zero)")
        turn = theta[-1] - theta[0]
        res = np.array([P[-1, 0] - P[0, 0], P[-1, 1] - P[0, 1], turn - 2 * math.pi * round(turn / (2 * math.pi)),
                        kappa[-1] - kappa[0]])
        if np.max(np.abs(res)) < 1e-14:
            break
        da = np.where(radius, -a * a, 1.0)  # ∂(end value)/∂κ of each span's two knots
        db = np.where(radius, -b * b, 1.0)
        end = P[-1]
        own_a = (np.stack([c * dz[0, 0] - s * dz[1, 0], s * dz[0, 0] + c * dz[1, 0]], axis=1)
                 + dphi[0][:, None] * rot(end - P[1:])) * da[:, None]  # (n, 2): span i as its a (knot i)
        own_b = (np.stack([c * dz[0, 1] - s * dz[1, 1], s * dz[0, 1] + c * dz[1, 1]], axis=1)
                 + dphi[1][:, None] * rot(end - P[1:])) * db[:, None]  # span i as its b (knot i + 1)
        C = np.zeros((4, n + 2))
        C[0:2, 0] = end - P[0]  # the scale ε: the chain scaled about p_0 (the turning unchanged)
        C[0:2, 1:n + 1] = own_a.T
        C[0:2, 2:n + 2] += own_b.T
        C[2, 1:n + 1] = dphi[0] * da
        C[2, 2:n + 2] += dphi[1] * db
        C[3, n + 1], C[3, 1] = 1.0, -1.0
        dx = -np.linalg.lstsq(C, res, rcond=None)[0]
        eps = float(dx[0])
        kappa, L = (kappa + dx[1:]) / (1.0 + eps), L * (1.0 + eps)
    return kappa, L


def _heading_differences(fam: str, a, b, L):
    """∂φ/∂a and ∂φ/∂b of spans of family ``fam`` (heading change φ, end values a, b, lengths L) by central
    differences: the turning rows of :func:`family_rows` and of :func:`_close_chords`, one rule, so the
    closure rows of the chords' Newton are those of the chains' Newton (:func:`_close`) to rounding."""
    from .fit_points import span_headings

    a, b, L = (np.asarray(v, float) for v in (a, b, L))
    n = len(L)
    ha, hb = 1e-6 * np.maximum(np.abs(a), 1e-8), 1e-6 * np.maximum(np.abs(b), 1e-8)
    # the four headings of each span in one kernel call (each span's heading its own: the same numbers as
    # four calls)
    h = span_headings(fam, np.ones(4 * n), np.concatenate([a + ha, a - ha, a, a]),
                      np.concatenate([b, b, b + hb, b - hb]), np.tile(L, 4)).reshape(4, n)
    da = (h[0] - h[1]) / (2 * ha)
    db = (h[2] - h[3]) / (2 * hb)
    return da, db


def _keep_closed(key, geom) -> None:
    """A restoration kept in :data:`_CLOSED` (the oldest of the kept ones dropped beyond 8)."""
    if len(_CLOSED) >= 8:
        try:  # (the oldest: another thread may have evicted it, or the dict changed, meanwhile)
            _CLOSED.pop(next(iter(_CLOSED)), None)
        except (StopIteration, RuntimeError):
            pass
    _CLOSED[key] = geom


def _close(geom: _Geom, iters: int = 6) -> _Geom:
    """Minimum-norm Newton on the equality constraints (:func:`_held`: a closed contour's closure, held
    end conditions; in δκ and the scale only): restored to round-off, on the chain alone (the data's foot
    points are found once, after).  The rows are the clothoid's closed forms, or for other families
    :func:`family_rows` (every span's kernel derivatives), given more iterations.  A restoration of a
    curve of another family asked for again (the steps of two patterns can meet) is taken from the few
    kept: the same curve, without its chains and rows again.
    (Rows updated by Broyden's rule instead, one chain an iteration, cost as much there, 10-15 iterations
    against 6-8, and the points of the closure they end on were less fair: 14 and 10 curvature extrema
    against 8 and 8 in two noisy 300-point superellipses.)"""
    quasi = any(f != "clothoid" for f in geom.families)
    key = None
    if quasi:
        iters = 4 * iters
        h = geom.hold
        key = (geom.kappa.tobytes(), geom.L.tobytes(), float(geom.theta[0]), geom.P[0].tobytes(), geom.families,
               geom.closed, iters, tuple(None if v is None else np.asarray(v, float).tobytes() for v in
                                         (h.start_angle, h.end_angle, h.start_kappa, h.end_kappa, h.start_point,
                                          h.end_point)))
        hit = _CLOSED.get(key)  # (one lookup: another thread may evict the key between a test and a read)
        if hit is not None:
            return hit
    for _ in range(iters):
        res, _ = _held(geom, rows=False)
        if not len(res) or np.max(np.abs(res)) < 1e-14:
            break
        res, C = _held(geom)  # (the same residuals, with their rows)
        dx = -np.linalg.lstsq(C[:, 3:], res, rcond=None)[0]
        eps = float(dx[0])
        geom = _Geom((geom.kappa + dx[1:]) / (1.0 + eps), geom.L * (1.0 + eps), geom.theta[0], geom.P[0],
                     geom.closed, geom.hold, geom.families)
    if key is not None:
        _keep_closed(key, geom)
    return geom


_CLOSED: dict = {}  # restorations of curves of other families than the clothoid (:func:`_close`), recent ones
_CHORD_NEWTON = False  # True: a closed contour of other families restored on its chords first (see _restored_from)


def _step(cur: _Curve, sel, sigma, centre, radius: float, scale: float, work=None, eq=None):
    """One linearised step: a linear program, min t over x = (δp, δθ, ε, δκ) with |r_k − J_k x| ≤ t on
    the residuals ``sel``, the pattern σ_i (Δκ_i + Δδκ_i) ≥ 0, the closure of a closed contour
    linearised, and a trust region: |δκ − centre| ≤ radius · scale (centre: a change that has the
    pattern), the rotation and scale within 0.05 · min(radius, 1), the shift within the curve's length
    times that.  Returns (x, predicted largest distance on ``sel``), None
    when the program is infeasible; ``work`` (a one-element list), when given, is increased by the
    programs' sizes (rows × columns, summed over the cutting-plane rounds); ``eq``, when given, adds
    linear equalities (residuals g, rows ∂g/∂x) held as g + (∂g/∂x) x = 0."""
    n = len(cur.L)
    j = cur.rows[sel]
    J = _rows(cur, cur.P, cur.spans[j], cur.t[j], cur.c[j], cur.e[sel])[0]
    r = cur.r[sel]
    if len(cur.ends):  # a point measured to an end: its distance, the length of both components, bounded
        # by its components along eight directions (an octagon round the circle, within 2 %)
        pos = np.full(len(cur.r), -1)  # each residual's place in ``sel`` (−1: not in it)
        pos[sel] = np.arange(len(sel))
        m = len(cur.d)
        pa, pb = pos[cur.ends], pos[m + np.arange(len(cur.ends))]
        both = (pa >= 0) & (pb >= 0)
        if both.any():
            a, b = pa[both], pb[both]
            ang = np.arange(1, 8) * np.pi / 8
            ang = ang[ang != np.pi / 2]
            ca, sa = np.cos(ang)[:, None], np.sin(ang)[:, None]
            # and along the residual's own direction: |v + δv| = |v| + v·δv/|v| to first order, so the
            # model is exact at the current curve, where the octagon alone underestimates by up to 2 %
            # (enough to stall the steps just over tol at an end point)
            nv = np.maximum(np.hypot(r[a], r[b]), 1e-300)
            ua, ub = (r[a] / nv)[:, None], (r[b] / nv)[:, None]
            J = np.vstack([J] + [c_ * J[a] + s_ * J[b] for c_, s_ in zip(ca[:, 0], sa[:, 0])] + [ua * J[a] + ub * J[b]])
            r = np.concatenate([r] + [c_ * r[a] + s_ * r[b] for c_, s_ in zip(ca[:, 0], sa[:, 0])] + [nv])
    Lt = float(cur.L.sum())
    turn = 0.05 * min(1.0, radius)  # radians: 0.05 at radius 1, shrinking with it
    rigid = np.array([min(0.05, turn * Lt)] * 2 + [turn, turn])
    if cur.hold.start_point is not None:
        rigid[0:2] = 0.0  # the start point held: no shift
    if cur.hold.start_angle is not None:
        rigid[2] = 0.0  # the start angle held: no rotation
    lo = np.concatenate([-rigid, centre - radius * scale])
    hi = np.concatenate([rigid, centre + radius * scale])
    cn = np.max(np.abs(J), axis=0)  # columns scaled (their units differ); one no residual on ``sel``
    cn[cn == 0.0] = 1.0  # depends on unscaled (1/1e-300 put 1e300 in its pattern rows: a model refused)
    A = J / cn
    one = np.ones((len(r), 1))
    D = np.zeros((n, n + 6))  # −σ_i (δκ_{i+1} − δκ_i) ≤ σ_i Δκ_i
    i = np.arange(n)
    D[i, 5 + i] = -sigma / cn[5 + i]
    D[i, 4 + i] = sigma / cn[4 + i]
    # r − Jx ≤ t and −(r − Jx) ≤ t.  A residual well on one side enters with that side's row alone (to
    # cross to the other it would move by more than the largest distance), which halves the program; the
    # rows left out are checked at its solution and the violated ones added (cutting planes), so the step
    # solves the whole program on ``sel``
    big = max(float(np.max(np.abs(r), initial=0.0)), 1e-300)
    up = r >= -_ONE_SIDED * big
    dn = r <= _ONE_SIDED * big
    up[len(sel):] = dn[len(sel):] = True  # the end points' components: both
    A_eq = b_eq = None
    res, C = _held(cur)
    if eq is not None:
        res, C = np.concatenate([res, eq[0]]), np.vstack([C, eq[1]])
    if len(res):
        A_eq, b_eq = np.hstack([C / cn, np.zeros((len(res), 1))]), -res
    cost = np.zeros(n + 6)
    cost[-1] = 1.0
    bounds = np.column_stack([np.append(lo * cn, 0.0), np.append(hi * cn, np.inf)])
    # one program for the cutting-plane rounds, the violated rows added to it in place and HiGHS going on
    # from the optimal basis kept (:class:`symspiral.core.lp.Dual`; _WARM_CUTS False: a fresh program
    # each round)
    prog = None
    rows = 0
    add_up = add_dn = np.zeros(len(r), bool)  # (the rows each round adds to the program solved)
    for _ in range(4):
        if prog is None or not _WARM_CUTS:
            A_ub = np.vstack([np.hstack([-A[up], -one[up]]), np.hstack([A[dn], -one[dn]]), D])
            b_ub = np.concatenate([-r[up], r[dn], sigma * np.diff(cur.kappa)])
            prog = lp.Dual(cost, A_ub, b_ub, A_eq, b_eq, bounds)
            rows = A_ub.shape[0]
        else:
            prog.add_rows(np.vstack([np.hstack([-A[add_up], -one[add_up]]), np.hstack([A[add_dn], -one[add_dn]])]),
                          np.concatenate([-r[add_up], r[add_dn]]))
            rows += int(add_up.sum() + add_dn.sum())
        if work is not None:
            work[0] += rows * (n + 6)
        z = prog.solve()
        if z is None:
            return None
        x, t = z[:-1], z[-1]
        v = r - A @ x
        over = abs(t) * 1e-6 + 1e-15
        add_up, add_dn = ~up & (v > t + over), ~dn & (-v > t + over)
        if not (add_up.any() or add_dn.any()):
            break
        up, dn = up | add_up, dn | add_dn
    # the predicted largest distance of the step found, from its rows (not the solver's t, which its
    # tolerances leave a little above or below)
    return x / cn, float(np.max(np.abs(v), initial=0.0))


def _solve_lp(cost, A_ub, b_ub, A_eq, b_eq, bounds):
    """min cost·z subject to A_ub z ≤ b_ub, A_eq z = b_eq, bounds[:, 0] ≤ z ≤ bounds[:, 1], solved as its
    dual (:func:`symspiral.core.lp.solve_dual`: HiGHS's dual simplex on it, the primal's z its equality
    rows' multipliers); None when the program is infeasible.

    The fair step's programs are tall and dense (some 1,000 rows of residuals, 80 columns of unknowns):
    the dual has a basis of the columns' size, and its dual simplex took 1.5–3.5 times less CPU time
    (up to 4.5 times fewer iterations) than the primal's on the programs of a 1,826-point fit (seed 31's
    sine of benchmarks/bench_fit_fair.py); checked against the primal in tests/test_fit_fair.py."""
    return lp.solve_dual(cost, A_ub, b_ub, A_eq, b_eq, bounds)


def _select(cur: _Curve, tol: float, forced, per_span: int = 2):
    """Residuals the linear program holds: on each span the ``per_span`` largest of each sign, those over
    0.7 tol, the open ends' and the forced ones (crossed tol outside the program); the minimax is fixed by
    a few active points, the rest are checked on the curve measured after each step."""
    k = len(cur.r)
    span = cur.spans[cur.rows]
    keep = (np.abs(cur.r) > 0.7 * tol) | forced[cur.rows]
    keep[len(cur.d):] = True  # both components of the points measured to an end
    keep[cur.ends] = True
    for sgn in (1.0, -1.0):
        v = sgn * cur.r
        order = np.lexsort((-v, span))  # by span, largest first
        first = np.searchsorted(span[order], np.arange(len(cur.L)))
        rank = np.arange(k) - first[span[order]]
        keep[order[rank < per_span]] = True
    return np.flatnonzero(keep)


def _projection(cur: _Curve, sigma):
    """The least change Σ|δκ_i| that gives the knot curvatures the pattern σ (an LP; closure of κ kept)."""

    n = len(cur.L)
    kap = cur.kappa
    # unknowns δκ (n+1) and u (n+1) ≥ |δκ|
    N = 2 * (n + 1)
    rows, b = [], []
    I = np.eye(n + 1)
    rows.append(np.hstack([I, -I]))
    b.append(np.zeros(n + 1))
    rows.append(np.hstack([-I, -I]))
    b.append(np.zeros(n + 1))
    D = np.zeros((n, N))
    D[np.arange(n), np.arange(n) + 1] = -sigma
    D[np.arange(n), np.arange(n)] = sigma
    rows.append(D)
    b.append(sigma * np.diff(kap))
    A_eq = b_eq = None
    if cur.closed:
        A_eq = np.zeros((1, N))
        A_eq[0, n], A_eq[0, 0] = 1.0, -1.0
        b_eq = np.array([kap[0] - kap[-1]])
    cost = np.concatenate([np.zeros(n + 1), np.ones(n + 1)])
    bounds = [(-np.inf, np.inf)] * (n + 1) + [(0.0, np.inf)] * (n + 1)
    if cur.hold.start_kappa is not None:
        bounds[0] = (0.0, 0.0)  # a held end curvature: unchanged
    if cur.hold.end_kappa is not None:
        bounds[n] = (0.0, 0.0)
    out = lp.solve_primal(cost, np.vstack(rows), np.concatenate(b), A_eq, b_eq, np.array(bounds, float))
    return None if out is None else out[: n + 1]


def _split(cur: _Curve, sigma, q, mask, backend):
    """``cur`` with the spans of ``mask`` divided at their middles (the curve itself unchanged: the new
    knot's curvature is the span's own there, exact for every family whose curvature, radius or ρ^α is
    linear on a span; a declared profile is measured again like any step), and the pattern σ extended
    (both halves keep their span's sign).  Returns (curve, σ)."""
    from .fit_points import _evaluate

    k = np.flatnonzero(mask)
    mid = _evaluate(cur.state, cur.state.u, k, np.full(len(k), 0.5))["kappa"]
    cnt = 1 + mask.astype(int)
    first = np.concatenate([[0], np.cumsum(cnt)])  # each old span's first new span
    n2 = int(first[-1])
    kap, L, sig = np.empty(n2 + 1), np.empty(n2), np.empty(n2)
    kap[first[:-1]], kap[-1] = cur.kappa[:-1], cur.kappa[-1]
    kap[first[k] + 1] = mid
    L[first[:-1]] = cur.L * np.where(mask, 0.5, 1.0)
    L[first[k] + 1] = 0.5 * cur.L[k]
    sig[first[:-1]], sig[first[k] + 1] = sigma, sigma[k]
    families = tuple(np.repeat(np.array(cur.families, object), cnt))
    inside = mask[cur.spans]
    upper = inside & (cur.t > 0.5)
    spans = first[cur.spans] + upper
    t = np.where(inside, np.where(upper, 2.0 * cur.t - 1.0, 2.0 * cur.t), cur.t)
    new = _Curve(kap, L, cur.theta[0], cur.P[0], cur.closed, q, spans, t, backend, cur.hold, families)
    return new, sig


def _merge(cur: _Curve, sigma, q, drop, backend):
    """``cur`` with the interior knots of ``drop`` (a mask over knots 0 … n) removed, the spans either
    side of each joined: the curve is unchanged where a removed knot's curvature is the linear
    interpolant in arclength of its kept neighbours' (exact for clothoid spans; other families are
    measured like any step).  A joined span takes its first span's sign of σ and family (the callers
    join only spans of one sign and family).  The inverse of :func:`_split`.  Returns (curve, σ)."""
    keep = ~np.asarray(drop, bool)
    keep[0] = keep[-1] = True
    kn = np.flatnonzero(keep)
    starts = kn[:-1]
    L = np.add.reduceat(cur.L, starts)
    s = np.concatenate([[0.0], np.cumsum(cur.L)])
    new_of = np.cumsum(keep[:-1]) - 1  # each old span's joined span
    spans = new_of[cur.spans]
    t = np.clip((s[cur.spans] + cur.t * cur.L[cur.spans] - s[kn[spans]]) / L[spans], 0.0, 1.0)
    families = tuple(np.array(cur.families, object)[starts])
    geom = _restored_from(cur.kappa[keep], L, cur.theta[0], cur.P[0], cur.closed, cur.hold, families)
    new = _Curve(geom.kappa, geom.L, geom.theta[0], geom.P[0], cur.closed, q, spans, t, backend, cur.hold, families,
                 chained=geom)
    return new, np.asarray(sigma)[starts]


def _removal_rows(cur: _Geom, drop):
    """The equalities that make the knots of ``drop`` removable: each one's curvature the joined span's at
    its place w_j in arclength between the nearest kept knots either side, g_j = κ_j − κ*(w_j; κ_a, κ_b):
    the linear interpolant (1 − w_j) κ_a + w_j κ_b for clothoid spans, the joined span's own profile for
    other families (radius or ρ^α linear, a declared profile; its rows by central differences).
    Returns (g, ∂g/∂x) in the unknowns of :func:`sensitivity_rows` (the uniform scale leaves g/(1 + ε)
    zero where g is)."""
    n = len(cur.L)
    keep = ~np.asarray(drop, bool)
    keep[0] = keep[-1] = True
    idx = np.arange(n + 1)
    a = np.maximum.accumulate(np.where(keep, idx, -1))
    b = np.minimum.accumulate(np.where(keep, idx, n + 1)[::-1])[::-1]
    j = np.flatnonzero(~keep)
    s = np.concatenate([[0.0], np.cumsum(cur.L)])
    w = (s[j] - s[a[j]]) / (s[b[j]] - s[a[j]])
    ca, cb = 1.0 - w, w  # ∂κ*/∂κ_a, ∂κ*/∂κ_b of the joined span's curvature κ* at w
    target = (1.0 - w) * cur.kappa[a[j]] + w * cur.kappa[b[j]]
    fam = np.array(cur.families, object)[a[j]] if len(j) else np.zeros(0, object)
    other = np.flatnonzero(fam != "clothoid")
    if other.size:  # the joined span's own profile (radius or ρ^α linear, a declared one): κ* and its rows
        from .fit_points import _evaluate, _make_state

        def at(ka, kb):
            m = len(ka)
            st = _make_state(tuple(np.repeat(fam[other], 2)[:-1]), np.ravel(np.c_[ka, kb]), np.ones(2 * m - 1),
                             np.zeros(2 * m), np.zeros((2 * m, 2)), False)
            return _evaluate(st, st.u, 2 * np.arange(m), w[other])["kappa"]

        ka, kb = cur.kappa[a[j]][other], cur.kappa[b[j]][other]
        ha, hb = 1e-7 * np.maximum(np.abs(ka), 1e-8), 1e-7 * np.maximum(np.abs(kb), 1e-8)
        with np.errstate(all="ignore"):
            k0, da = at(ka, kb), (at(ka + ha, kb) - at(ka - ha, kb)) / (2 * ha)
            db = (at(ka, kb + hb) - at(ka, kb - hb)) / (2 * hb)
        fine = np.isfinite(k0) & np.isfinite(da) & np.isfinite(db)  # (else the curvature's interpolant)
        other = other[fine]
        target[other], ca[other], cb[other] = k0[fine], da[fine], db[fine]
    g = cur.kappa[j] - (1.0 - w) * cur.kappa[a[j]] - w * cur.kappa[b[j]]  # (clothoid: as before, to the bit)
    g[other] = cur.kappa[j][other] - target[other]
    C = np.zeros((len(j), n + 5))
    r = np.arange(len(j))
    C[r, 4 + j] = 1.0
    C[r, 4 + a[j]] -= ca
    C[r, 4 + b[j]] -= cb
    return g, C


def _merge_back(cur: _Curve, sigma, added, q, tol: float, backend, budget):
    """The knots ``added`` (a mask over knots 0 … n: those the last stage's division put in) removed
    again wherever the curve stays within ``tol`` with no more extrema.  Greedy and deterministic: the
    candidates (interior, between spans of one sign of σ and one family) ordered by how far each knot's
    curvature is from the interpolant of its neighbours' (the cheapest first); the first k of them tried
    together, k halved after a failure; a trial is one linear program (:func:`_step` on the selected
    residuals, the pattern held, the removed knots' curvatures made interpolants, :func:`_removal_rows`),
    the knots removed (:func:`_merge`) and the curve measured, then one more step of the pattern from
    the joined curve where that is over tol.  ``budget``: programs counted by size as in :func:`_try`.
    Returns (curve, σ)."""
    closed = cur.closed
    ext0 = patterns(cur.kappa, cur.L, closed, 0)[0][1]
    scale = max(float(np.ptp(cur.kappa)), 1.0 / max(float(cur.L.sum()), 1e-300))
    fam = np.array(cur.families, object)

    def program(c, sel, sig, radius, eq=None):
        work = [0]
        sol = _step(c, sel, sig, np.zeros(len(c.kappa)), radius, scale, work, eq=eq)
        budget[0] -= max(1.0, work[0] / _PROGRAM)
        return sol

    def candidates(c, sig, add, fam):
        ok = np.asarray(add, bool).copy()
        ok[0] = ok[-1] = False
        ok[1:-1] &= (sig[:-1] == sig[1:]) & (fam[:-1] == fam[1:])
        w = c.L[:-1] / (c.L[:-1] + c.L[1:])  # knot i's place between knots i − 1 and i + 1
        dev = np.zeros(len(c.kappa))
        dev[1:-1] = np.abs(c.kappa[1:-1] - (1.0 - w) * c.kappa[:-2] - w * c.kappa[2:])
        j = np.flatnonzero(ok)
        return j[np.argsort(dev[j], kind="stable")]

    def trial(c, sig, drop):
        g, C = _removal_rows(c, drop)
        sol = program(c, _select(c, tol, np.zeros(len(q), bool)), sig, max(2.0 * float(np.max(np.abs(g))) / scale, 0.01),
                      eq=(g, C))
        if sol is None or sol[1] > tol:
            return None
        try:
            new, nsig = _merge(_apply(c, sol[0], q, backend), sig, q, drop, backend)
            if new.dmax > tol and budget[0] > 0:  # one step of the pattern from the joined curve
                sol = program(new, _select(new, tol, np.zeros(len(q), bool)), nsig, 0.01)
                if sol is None or sol[1] > tol:
                    return None
                new = _apply(new, sol[0], q, backend)
        except ValueError:  # the closure not restored, or a span leaving its family
            return None
        if new.dmax > tol or patterns(new.kappa, new.L, closed, 0)[0][1] > ext0:
            return None
        return new, nsig

    size = None
    while budget[0] > 0:
        cand = candidates(cur, sigma, added, fam)
        if not len(cand):
            break
        size = len(cand) if size is None else min(size, len(cand))
        drop = np.zeros(len(cur.kappa), bool)
        drop[cand[:size]] = True
        out = trial(cur, sigma, drop)
        if out is not None:
            keep = ~drop
            cur, sigma = out
            added, fam = np.asarray(added, bool)[keep], fam[keep[:-1]]
        elif size == 1:
            break
        else:
            size = (size + 1) // 2
    return cur, sigma


def _try(base: _Curve, sigma, q, tol: float, backend, steps: int = 12, budget=None, splits: int = 0,
         max_spans: int = 400, near=None, checked=None) -> Optional[_Curve]:
    """A curve of pattern σ within ``tol``, by linearised steps from ``base`` (:func:`_step`), each kept
    when the measured largest distance decreased; the trust region doubled after a step the linear model
    predicted well, quartered after a refused one.  When the steps stall just over tol (within 10 %: the
    pattern nearly fits, but the knots fixed leave too little freedom where it binds), the spans holding
    the points over tol are divided in two (:func:`_split`, at most ``splits`` times, up to
    ``max_spans``) and the steps go on.  None when no step brings it within ``tol``, or when ``budget``
    (a one-element list: linear programs left to the whole fair step) runs out; ``near`` (a list), when
    given, receives the least largest distance the steps measured and the curve (of pattern σ) there;
    ``checked`` (a list), when given, the programs left at the last test of the budget (the least it read:
    at or below 0, the steps ended by the budget)."""
    if near is not None:
        near[:] = [float("inf"), None]
    if budget is not None and checked is not None:
        checked[:] = [budget[0]]
    if budget is not None and budget[0] <= 0:
        return None
    p = _projection(base, sigma)
    if p is None:
        return None
    scale = max(float(np.ptp(base.kappa)), 1.0 / max(float(base.L.sum()), 1e-300))
    cur, first = base, True
    radius = max(2.0 * float(np.max(np.abs(np.diff(p)), initial=0.0)) / scale, 1e-3)
    forced = np.zeros(len(q), bool)
    history: list = []
    stall, done, it = 0, 0, 0
    while it < steps + 4 * done:
        it += 1
        if budget is not None and checked is not None:
            checked[:] = [budget[0]]
        if budget is not None and budget[0] <= 0:
            return None
        sel = _select(cur, tol, forced)
        work = [0]
        sol = _step(cur, sel, sigma, p if first else np.zeros(len(cur.kappa)), radius, scale, work)
        if budget is not None:
            # a deterministic measure of the cost (no clock): a program of _PROGRAM rows × columns counts
            # one, a larger one (divided spans, more points near tol, cutting-plane rounds) as its size
            budget[0] -= max(1.0, work[0] / _PROGRAM)
        if sol is None:
            if not first:
                return None
            radius *= 2.0
            if radius > 4:
                return None
            continue
        x, t_lin = sol
        history.append(t_lin)
        if len(history) == 1 and t_lin > 1.5 * tol:
            return None  # the linear model of the first step, centred on the pattern, is far over tol
        if len(history) >= 3 and min(history[-2:]) > max(2.0 * tol, 0.9 * history[-3]):
            return None  # the linear model itself stays far over tol: the pattern does not fit the data
        # the linear model's own optimum over tol and no lower than at the step before, the trust region
        # not binding it: with these knots the pattern does not come within tol to first order (the
        # steps that followed this in the past only crept to the model's value); spans divided if allowed
        boxed = bool(np.any(np.abs(x[4:] - (p if first else 0.0)) >= 0.999 * radius * scale))
        flat = (len(history) >= 2 and min(history[-2:]) > tol and history[-1] >= (1.0 - _FLAT) * history[-2]
                and not boxed)
        try:
            new = _apply(cur, x, q, backend)
        except ValueError:  # the closure not restored, or a span leaving its family: a refused step
            radius *= 0.25
            first, stall = False, stall + 1
            continue
        if first or new.dmax < cur.dmax:
            good = new.dmax <= 1.1 * t_lin + 0.02 * tol
            forced |= new.d > max(t_lin, 0.7 * tol)  # points the program did not see that came up
            stall = 0 if first or cur.dmax - new.dmax > 0.003 * tol else stall + 1
            cur, first = new, False
            if near is not None and cur.dmax < near[0]:
                near[:] = [cur.dmax, cur]
            if cur.dmax <= tol:
                return cur
            radius = radius * 2.0 if good else radius
        else:
            forced |= new.d > max(t_lin, 0.7 * tol)
            radius *= 0.25
            stall += 1
        if (done >= splits and (flat or stall >= _STALLS)) or (flat and done > 0):
            return None  # the steps stuck over tol and no division left, or a division that did not help
        if (stall >= 2 or radius < 1e-4 or flat) and done < splits and cur.dmax < 1.1 * tol:
            mask = np.zeros(len(cur.L), bool)
            mask[cur.spans[cur.d > _SPLIT_AT * tol]] = True
            if len(cur.L) + int(mask.sum()) > max_spans:
                break
            try:
                cur, sigma = _split(cur, sigma, q, mask, backend)
            except ValueError:
                break
            done, stall, radius = done + 1, 0, max(radius, _SPLIT_RADIUS)
            if cur.dmax <= tol:
                return cur
            continue
        if radius < 1e-7:
            break
    return None


def _polish(base: _Curve, sigma, q, tol: float, backend, budget, steps: int = 8, gate: float = 1.0,
            largest: float = np.inf, seen=None):
    """A curve of pattern σ within ``tol`` by linearised steps from ``base`` that hold every residual (no
    selection, so no point comes up unseen between steps), each step measured and halved, then quartered,
    when the whole one is no nearer; the trust region ×1.5 after a kept step, ×0.3 after a refused one.
    The first step, centred on the pattern (:func:`_projection`), is tried first on the selected residuals
    alone (:func:`_select`): a relaxation of the whole program, so when its optimum is over ``gate`` × tol
    the whole one is too and the pattern is given up for one small program.  Given up as well when the
    linear model's own optimum stays over tol and falls by under 0.5 % (:data:`_FLAT`) from one step to the
    next, after ``steps`` steps, or when ``budget`` (a one-element list, programs counted by size as in
    :func:`_try`) runs out; not tried when a program of every residual would count more than ``largest``
    (thousands of points on hundreds of spans: each such step would cost seconds).  Returns the curve
    within tol, or None; ``seen`` (a list), when given, receives the relaxation's optimum."""
    if len(base.r) * (len(base.kappa) + 5) > largest * _PROGRAM:
        return None
    p = _projection(base, sigma)
    if p is None:
        return None
    scale = max(float(np.ptp(base.kappa)), 1.0 / max(float(base.L.sum()), 1e-300))
    wide = max(2.0 * float(np.max(np.abs(np.diff(p)), initial=0.0)) / scale, 0.01)  # the first step's region

    def program(cur, sel, centre, rad):
        work = [0]
        sol = _step(cur, sel, sigma, centre, rad, scale, work)
        budget[0] -= max(1.0, work[0] / _PROGRAM)
        return sol

    if budget[0] <= 0:
        return None
    sol = program(base, _select(base, tol, np.zeros(len(q), bool), per_span=1), p, wide)
    if seen is not None:
        seen[:] = [float("inf") if sol is None else sol[1]]
    if sol is None or sol[1] > gate * tol:
        return None
    cur, lin, first, radius = base, None, True, 0.01
    for _ in range(steps):
        if budget[0] <= 0:
            return None
        sol = program(cur, np.arange(len(cur.r)), p if first else np.zeros(len(cur.kappa)), wide if first else radius)
        if sol is None:
            if first:
                return None
            radius *= 2.0
            continue
        if lin is not None and sol[1] > tol and lin > tol and sol[1] >= (1.0 - _FLAT) * lin:
            return None  # the linear model itself stays over tol: the pattern does not come within it here
        lin, kept = sol[1], None
        for a in (1.0,) if first else (1.0, 0.5, 0.25):
            try:
                new = _apply(cur, a * sol[0], q, backend)
            except ValueError:  # the closure not restored, or a span leaving its family
                continue
            if first or new.dmax < cur.dmax:
                kept = new
                break
        first = False
        if kept is None:
            radius *= 0.3
            continue
        cur, radius = kept, radius * 1.5
        if cur.dmax <= tol:
            return cur
    return None


def fair_extrema(state, spans, t, q, tol: float, backend: str, report=None, floor: Optional[int] = None,
                 hold: Optional[Hold] = None, descent: int = 2, max_programs: int = 48, refine_programs: int = 24,
                 near_miss: float = 1.3, polish_programs: int = 24, merge_programs: int = 12,
                 below: Optional[int] = None):
    """The clothoid fit ``state`` (within ``tol`` of q) with as few curvature extrema as the bisections over
    two hierarchies of simpler patterns find within ``tol`` (:func:`patterns`, then
    :func:`persistence_patterns` below the best so far); (state, spans, t, distances), or None when none
    is fairer.

    Parameters
    ----------
    state : _State
        A clothoid spline in the fit frame (every span ``"clothoid"``).
    spans, t : ndarray
        The data's foot points on it.
    floor : int, optional
        Fewest extrema tried (4 on a closed contour: the four-vertex theorem; 0 on an open curve).
    hold : Hold, optional
        End conditions kept (an open curve's end tangents, end curvatures, end points).
    descent : int
        Rounds of the descent from the fairest curve found (its own least persistent extrema removed).
    max_programs : int
        Linear programs the whole step may solve (a bound on its cost; the search stops with the
        fairest curve found by then), each counted as max(1, its rows × columns / ``_PROGRAM``).
    refine_programs : int
        Linear programs more for the stage before the last: the simpler patterns that failed within
        ``near_miss`` times tol, tried again with their spans divided where the steps stall (:func:`_try`).
    polish_programs : int
        Linear programs more for the last stage: from the fairest curve found, every span divided in two,
        steps holding every residual towards its own simpler patterns (:func:`_polish`).
    merge_programs : int
        Linear programs more to remove the knots the last stage added wherever the curve stays within
        tol with its pattern (:func:`_merge_back`; 0: the last stage's curve as it is).
    below : int, optional
        Only patterns of fewer extrema than this are tried (a curve as fair is known already).
    """
    closed = state.closed
    kappa = state.curvature().copy()
    L = state.L().copy()
    th, P = state.theta(), state.xy()
    base = _Curve(kappa, L, float(th[0]), P[0], closed, q, spans, t, backend, hold, state.families)
    if base.dmax > tol:
        return None
    floor = 4 if closed and floor is None else (floor or 0)
    budget = [int(max_programs)]
    best, best_ext = None, patterns(kappa, L, closed, floor)[0][1]
    if below is not None:
        best_ext = min(best_ext, int(below))
    # two hierarchies of simpler patterns (curvature smoothed in arclength; persistence of Δκ), each
    # searched by bisection below the fewest extrema found so far
    misses = []  # patterns that failed just over tol: (extrema, least distance, start, σ)

    # the attempts made, by start and pattern: (the start, programs used before the last test of the
    # budget, programs used, outcome, nearest curve).  The two hierarchies often share a pattern, tried
    # from the same curve; _try is deterministic and reads its budget only as "none left", so an attempt
    # not ended by the budget has the same outcome again wherever every test of the budget it made would
    # find programs left: taken as it was, its programs counted again (the stages after see the same budget)
    tried: dict = {}

    def attempt(start, sig, ext, programs=None):
        pool = budget if programs is None else programs
        sig_a = np.asarray(sig)
        key = (id(start), sig_a.dtype.str, sig_a.shape, sig_a.tobytes())
        hit = tried.get(key)
        if hit is not None and pool[0] - hit[1] > 0 and _REPLAY:
            _, _, used, out, d = hit
            pool[0] -= used
        else:
            d, last, before = [], [], pool[0]
            out = _try(start, sig, q, tol, backend, budget=pool, near=d, checked=last)
            if last[0] > 0:  # (not ended by the budget)
                tried[key] = (start, before - last[0], before - pool[0], out, d)
        if out is None and d and d[1] is not None and d[0] < near_miss * tol:
            misses.append((ext, d[0], d[1], sig))  # resumed from the nearest curve reached
        return out

    for pats in (patterns(kappa, L, closed, floor), persistence_patterns(np.diff(kappa), closed, floor)):
        pats = [pt for pt in pats[1:] if pt[1] < best_ext]
        lo, hi = -1, len(pats) - 1  # pats[lo] within tol (lo = −1: the fit itself), the rest untried
        if len(pats) > 1:  # the simplest first (the smoothed curvature's trend is often the curve's own),
            # with six programs of its own (a near miss is tried again in the last stage)
            cur = attempt(base, pats[-1][0], pats[-1][1], programs=[6])
            if report is not None:
                report(hi, pats[-1][1], cur)
            if cur is not None:
                best, best_ext = cur, pats[-1][1]
                break
            hi -= 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            cur = attempt(base, pats[mid][0], pats[mid][1])
            if report is not None:
                report(mid, pats[mid][1], cur)
            if cur is not None:
                lo, best, best_ext = mid, cur, pats[mid][1]
            else:
                hi = mid - 1
    # then from the fairest curve found, its own least persistent extrema removed while within tol
    # (each a small change from a curve within tol, where the linear model holds)
    cur = best if best is not None else base
    for _ in range(descent):
        pats = [pt for pt in persistence_patterns(np.diff(cur.kappa), closed, floor)[1:3] if pt[1] < best_ext]
        nxt = None
        for sig, ext in pats:
            nxt = attempt(cur, sig, ext)
            if report is not None:
                report(-1, ext, nxt)
            if nxt is not None:
                break
        if nxt is None:
            break
        cur, best, best_ext = nxt, nxt, patterns(nxt.kappa, nxt.L, closed, 0)[0][1]
    # last, the patterns simpler than the best that came within near_miss (30 %) of tol: again, their spans divided
    # where the steps stall over tol (:func:`_try`'s splits); the fewest extrema first, then the nearest
    budget[0] = max(budget[0], 0) + int(refine_programs)
    n0 = len(base.L)
    for ext, _, start, sig in sorted((m for m in misses if m[0] < best_ext), key=lambda m: (m[0], m[1]))[:2]:
        if ext >= best_ext:
            continue
        nxt = _try(start, sig, q, tol, backend, budget=budget, splits=3, max_spans=min(400, max(100, 2 * n0)))
        if report is not None:
            report(-2, ext, nxt)
        if nxt is not None:
            best, best_ext = nxt, ext
    # last, from the fairest curve found (the fit itself when none is fairer), every span divided in two
    # (the curve unchanged: freedom where the pattern binds), steps holding every residual (:func:`_polish`)
    # towards the nearest simpler pattern of each of its own two hierarchies; again from each curve found
    # while the stage's programs last
    budget[0] = int(polish_programs)  # its own programs (none left over from the stages before)
    cur = best if best is not None else base
    added = polished = None  # the knots the division put in (a mask over the knots); the pattern met
    while budget[0] > 0 and best_ext > floor:
        if len(cur.L) < 2 * n0 and 2 * len(cur.L) <= 400:
            try:
                half, _ = _split(cur, np.ones(len(cur.L)), q, np.ones(len(cur.L), bool), backend)
            except ValueError:
                break
            twice = True
            div = np.zeros(2 * len(cur.L) + 1, bool)
            div[1::2] = True
        else:
            half, twice, div = cur, False, added
        cands = {}  # the nearest simpler pattern of each hierarchy, the smoothed curvature's first
        smoothed = patterns(cur.kappa, cur.L, closed, floor)
        for pats in (smoothed, persistence_patterns(np.diff(cur.kappa), closed, floor)):
            for sig, ext in [pt for pt in pats[1:] if pt[1] < best_ext][:1]:
                cands.setdefault((sig > 0).tobytes(), (sig, ext))  # (one entry per pattern)
        nxt = None
        for sig, ext in cands.values():
            gate = []
            nxt = _polish(half, np.repeat(sig, 2) if twice else sig, q, tol, backend, budget,
                          largest=0.25 * polish_programs, seen=gate)
            if report is not None:
                report(-3, ext, nxt)
            if nxt is not None or (gate and gate[0] > _FAR * tol):
                break  # (a relaxation far over tol: this curve's simpler patterns are far from it)
        if nxt is None:
            break
        # (the pattern met bounds its extrema; its own signs may count differences at round-off as more)
        cur, best, best_ext = nxt, nxt, ext
        added, polished = div, np.repeat(sig, 2) if twice else sig
    # the knots the last stage added removed again where the curve stays within tol with its pattern
    if added is not None and merge_programs > 0:
        budget[0] = float(merge_programs)
        best, _ = _merge_back(best, polished, added, q, tol, backend, budget)
    if best is None:
        return None
    best = _without_redundant(best, q, tol, backend)
    return best.state, best.spans, best.t, best.d


def _redundant(cur: _Geom) -> np.ndarray:
    """The interior knots a curve does not need (a mask over knots 0 … n): between two spans of one
    family, a knot whose curvature is the linear interpolant in arclength of its neighbours' (clothoid
    spans: its two spans are one clothoid) or equals both (an arc, in every family), to :data:`_ROUND` of
    the largest curvature.  The linear programs leave many such knots: a pattern's σ_i Δκ_i ≥ 0 met with
    equality makes arcs of several spans."""
    n = len(cur.L)
    out = np.zeros(n + 1, bool)
    if n < 2:
        return out
    k = cur.kappa
    eps = _ROUND * max(float(np.max(np.abs(k))), 1e-300)
    fam = np.array(cur.families, object)
    w = cur.L[:-1] / (cur.L[:-1] + cur.L[1:])  # knot i's place between knots i − 1 and i + 1
    line = np.abs(k[1:-1] - (1.0 - w) * k[:-2] - w * k[2:]) <= eps
    arc = (np.abs(k[1:-1] - k[:-2]) <= eps) & (np.abs(k[2:] - k[1:-1]) <= eps)
    out[1:-1] = (fam[:-1] == fam[1:]) & ((line & (fam[:-1] == "clothoid")) | arc)
    return out


def _without_redundant(cur: _Curve, q, tol: float, backend) -> _Curve:
    """``cur`` without the knots it does not need (:func:`_redundant`, removed by :func:`_merge`: the same
    curve to round-off, fewer spans), kept where measured within ``tol``; else ``cur``."""
    drop = _redundant(cur)
    if not drop.any():
        return cur
    try:
        new, _ = _merge(cur, np.ones(len(cur.L)), q, drop, backend)
    except ValueError:  # (the closure or held ends not restored)
        return cur
    return new if new.dmax <= tol else cur


def hold_of(state, end_tangents, ends) -> Hold:
    """The end conditions a fit keeps (:class:`Hold`), their values the fit ``state``'s own: the end
    angles when ``end_tangents`` are given (two angles, or :class:`~symspiral.core.fit_grow.EndConditions`
    with their curvatures), the end points where ``ends`` pins them."""
    from .fit_grow import EndConditions

    if state.closed:
        return Hold()
    th, P, kap = state.theta(), state.xy(), state.curvature()
    kw = {}
    if isinstance(end_tangents, EndConditions):
        for side, cond, j in (("start", end_tangents.start, 0), ("end", end_tangents.end, -1)):
            if cond is not None:
                kw[f"{side}_angle"] = float(th[j])
                if cond[1] is not None:
                    kw[f"{side}_kappa"] = float(kap[j])
    elif end_tangents is not None and not isinstance(end_tangents, str):
        kw["start_angle"], kw["end_angle"] = float(th[0]), float(th[-1])
    if ends is not None:
        if ends[0] is not None:
            kw["start_point"] = P[0].copy()
        if ends[1] is not None:
            kw["end_point"] = P[-1].copy()
    return Hold(**kw)


def fair_fit(g, q, tol: float, key: str, gkey: str, closed: bool, end_tangents, backend: str, ends=None,
             below: Optional[int] = None):
    """The grown fit ``g`` (:class:`~symspiral.core.fit_grow.Grown`, spans of family ``gkey``: the
    requested one, or clothoids for ``kind="auto"``) with fewer curvature extrema, within ``tol``, its
    end conditions held (:func:`hold_of`): (state, spans, t, distances) in the fit frame, or None.

    Every family alike: the knot curvatures, rigid motion and scale are the unknowns whatever the
    spans' family (the spline is chained span by span with its family's kernels, :func:`chain`, and its
    distances measured on it); the linear programs' rows are the clothoid's closed forms
    (:func:`sensitivity_rows`), for another family :func:`family_rows` (its kernels' derivatives, the
    heading's by central differences; against finite differences of the chain in the tests).  The sign
    pattern bounds the extrema of every family whose curvature is monotone on a span (clothoid, log spiral,
    log-aesthetic; a declared profile such as a cubic blend of the end values), and the fit keeps the
    result only when its measured extrema are fewer.  ``below``: only patterns of fewer extrema than
    that are tried (:func:`fair_extrema`).
    """
    if g.d.max() > tol:
        return None
    from ..codegen.kernels import family_kernels

    hold = hold_of(g.state, end_tangents, ends)
    # families whose chord is a quadrature (log-aesthetic, most declared ones) evaluate some ten times
    # slower than the closed forms: fewer linear programs keep the step's cost near theirs, in every
    # stage (the near misses' divided spans too: with the rows exact, patterns come within near_miss
    # of tol more often and that stage's steps, each measured on the family's chain, are taken)
    quad = any(family_kernels(f, backend).method != "closed" for f in dict.fromkeys(g.state.families))
    return fair_extrema(g.state, g.spans, g.t, q, tol, backend, hold=hold, max_programs=12 if quad else 48,
                        refine_programs=6 if quad else 24, polish_programs=6 if quad else 24, below=below)
