"""``fit``: a fair G2 spline of declared-family spans within a distance ``tol`` of dense or noisy data.

The fit is grown from fits that are always valid (:mod:`symspiral.core.fit_grow`): interpolants of a
growing subset of the data, or of smoothed data, until every point is within ``tol``, knots then removed
while it stays so (beyond 20,000 points on every k-th point first, about 10,000, the full set then only
adding knots where its distances exceed ``tol``).  When a few points (the tails of the noise) stay over
``tol``, knots are added near them on a least-squares base (:func:`symspiral.core.fit_grow.chase`;
``FitResult.local_knots``).  The Levenberg–Marquardt optimisation below then moves the knots of that fit (and, on
up to 1,000 points, of a coarse interpolant) within an iteration budget; a moved fit is kept when it is
within ``tol`` and fairer or shorter.  With curvature bounds the optimisation runs alone, as follows.

The fit is the interpolation problem with other residuals.  Its unknowns are those of eq. (11) of
Kuroda et al. (1998) — knot radii or curvatures, span arclengths, tangent angles — together with the
positions of all knots.  The span rows come from :class:`~symspiral.core.system.System` built on the knots
at their positions when a pass starts; the rows are linear in the knot positions, so moving the knots
adds ∓1/chord columns (:class:`_SpanRows`).  The equations are split in two:

* **constraints** (kept to round-off on every accepted iterate): the span rows of
  :class:`~symspiral.core.system.System` (chord − Δp, θ(1) − θ_b, with their derived Jacobian), the end
  tangents when given, the closure of a closed contour, and the active curvature bounds;
* **data residuals** (least squares): the signed distance r_j = N_j · (q_j − c(t_j)) of each data point
  q_j to its foot point c(t_j) on its span, N_j the unit normal there.  At a foot point the tangent is
  orthogonal to q_j − c, so ∂r_j/∂u = −N_j · ∂c/∂u at fixed t_j; the point's derivatives with respect
  to the span's end values and length, ∂z(t)/∂(a, b, L), are derived by sympy from the family's chord
  (quadrature families: Gauss–Legendre of the derived integrand's derivatives, as for the span rows).

Each iteration solves the equality-constrained Levenberg–Marquardt step

.. math::  \\begin{pmatrix} J_r^T J_r + \\mu\\,(\\mathrm{diag}(J_r^T J_r) + \\bar h D) & A^T \\\\ A & 0 \\end{pmatrix}
           \\begin{pmatrix} \\delta u \\\\ \\lambda \\end{pmatrix} = -\\begin{pmatrix} J_r^T r \\\\ c \\end{pmatrix}

(sparse, scipy's SuperLU; every data row touches the six unknowns of its span, so J_r^T J_r is
banded and forming it is O(m) in the data count), then restores the constraints to round-off by
minimum-norm Newton steps, moves every foot point by Newton on its own span (a point that leaves its
span moves to the neighbour; no Python loop over points), and accepts the step when the sum of
squared distances decreased (μ from the gain ratio, Nielsen's rule).  D is the unknowns' own scale
(lengths, inverse lengths, angles), h̄ the mean of diag(J_r^T J_r)/D: directions the data do not see
are damped too.

Two more residual groups join the distances: a weak prior on the span lengths (a knot sliding along the
curve changes the distances little, and unchecked it slides onto its neighbour; a span may not shrink
below a third of its length within a pass), and, in the last passes, a fairness term
w Σ (κ_{i+1} − κ_i)²/Δs_i (∫κ'² ds of clothoid spans) whose weight is raised while the fit stays within
``tol`` ("fairing").  A pass stops once its largest distance is under tol/2 and the sum of squares gains
less than 5 % an iteration.

Around that optimisation, **refinement passes**: a span whose largest distance exceeds ``tol`` is
split at its worst point (exactly: a sub-span of these families is a span of the same family);
knots are removed (those whose spans fit best first, in batches halved on failure) when the fit without them stays
within ``tol``.  **Curvature bounds** are inequality constraints handled by an active set: a knot whose
curvature would leave [κ_min, κ_max] is pinned to the bound (one more linear row) for the rest of the
refinement pass and released at the start of the next.  With ``kind="auto"`` the passes run with
clothoid spans; a last pass makes log spirals of the spans whose curvature neither changes sign nor comes
near zero, kept when that fit is within ``tol`` too.  With the built-in families the curvature is
monotone along each span, so bounds at the knots bound the whole curve.

A closed contour's unknowns close on themselves: the closure rows x_n = x_0, y_n = y_0,
θ_n = θ_0 ± 2π and equal curvature there; the result is a closed :class:`Spline` whose recorded
seam rows (:class:`~symspiral.core.constraints.Seam`) are those of an interpolating closed spline
(:func:`_closed_spline`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..errors import ConvergenceError, InputError
from .fit_result import MIN_POINTS as _MIN_POINTS, FitResult
from .fit_points import _State, _chord_params, _closed_point_bundle, _evaluate, _make_state, _project, end_distances, span_points  # noqa: F401

__all__ = ["fit", "FitResult"]

_SPAN_CAP = 100_000
_CHASE_EARLY = 5_000  # data counts above which that is tried before the raw points' interpolants
_CHASE_SHARE = 0.02  # the share of points over tol up to which knots are added around them (noise's tails)
_EXTREMUM_PAIRS = True  # knots at spurious curvature extremum pairs removed or moved (core/fit_extrema.py)
# False: the pass also where the route's interpolant of the clothoid fit's knots has fewer extrema than the fit
_NO_PAIRS_BEHIND_ROUTE = True
_PAIRS_ON_FAIR = True  # the extremum pairs' pass on the fair step's result too (at the data points nearest its knots)
_LESS_SMOOTHED = (0.8, 0.65, 0.5)  # smoothing targets (of tol) tried before "tol below the noise" is said
_FAIR_STEP = True  # curvature extrema removed within tol (core/fit_fair.py); off only to measure it side by side


def _system(state, backend):
    """The span rows of ``state``: :class:`~symspiral.core.system.System` of the knots at their present
    positions, with the knot positions' columns added by :class:`_SpanRows` (built once per state)."""
    if getattr(state, "_system", None) is None:
        state._system = _SpanRows(state, backend)
    return state._system


def _residuals(state: _State, u, q, spans, t, jacobian: bool, backend):
    """Residuals r, the distance of each data point to the curve (m,), and with ``jacobian`` the
    sparse ∂r/∂u.

    r holds the signed normal distance N · (q − c) of every point and, for a point whose foot is an
    end of an open curve (there the curve does not reach orthogonally), also its tangential offset
    T · (q − c): the distance is then the length of both."""
    ev = _evaluate(state, u, spans, t, derivatives=jacobian, backend=backend)
    c_, s_ = np.cos(ev["phi"]), np.sin(ev["phi"])
    d = q - ev["p"]
    rn = -d[:, 0] * s_ + d[:, 1] * c_
    if state.closed:
        ends = np.zeros(0, int)
    else:
        ends = np.flatnonzero(((spans == 0) & (t <= 0.0)) | ((spans == state.n - 1) & (t >= 1.0)))
    rt = d[ends, 0] * c_[ends] + d[ends, 1] * s_[ends]
    r = np.concatenate([rn, rt])
    dist = np.abs(rn)
    dist[ends] = np.hypot(rn[ends], rt)
    if not jacobian:
        return r, None, dist
    import scipy.sparse as sps

    D = ev["D"]
    g = np.concatenate([-(-s_[:, None] * D[:, 0] + c_[:, None] * D[:, 1]),
                        -(c_[ends, None] * D[ends, 0] + s_[ends, None] * D[ends, 1])])  # (m + k, 6)
    cols = np.concatenate([state.columns(spans).T, state.columns(spans[ends]).T])
    mm = len(r)
    J = sps.csr_matrix((g.ravel(), cols.ravel(), np.arange(0, 6 * mm + 1, 6)), shape=(mm, state.u.size))
    return r, J, dist


# ----------------------------------------------------------------------------- linear rows
@dataclass
class _Linear:
    """Linear equality rows E u = e (end tangents, closure, active curvature bounds)."""

    rows: list = field(default_factory=list)  # (cols, coefficients, value, label)

    def add(self, cols, coef, value, label):
        self.rows.append((np.asarray(cols, int), np.asarray(coef, float), float(value), label))

    def matrix(self, N):
        import scipy.sparse as sps

        if not self.rows:
            return sps.csr_matrix((0, N)), np.zeros(0)
        r = np.concatenate([np.full(len(c), i) for i, (c, _, _, _) in enumerate(self.rows)])
        c = np.concatenate([c for c, _, _, _ in self.rows])
        v = np.concatenate([k for _, k, _, _ in self.rows])
        e = np.array([val for _, _, val, _ in self.rows])
        return sps.csr_matrix((v, (r, c)), shape=(len(self.rows), N)), e


def _linear_rows(state: _State, end_tangents, active: dict, turns: float, end_points=None) -> _Linear:
    n = state.n
    lin = _Linear()
    th0, thn = 2 * n + 1, 3 * n + 1
    for k, p in enumerate(end_points or ()):  # an end held at a given point (a corner shared with a piece)
        if p is not None:
            x = 3 * n + 2 + 2 * n * k
            lin.add([x], [1.0], p[0], f"end point {k} x")
            lin.add([x + 1], [1.0], p[1], f"end point {k} y")
    if end_tangents is not None and not state.closed:
        lin.add([th0], [1.0], end_tangents[0], "end tangent at the start")
        lin.add([thn], [1.0], end_tangents[1], "end tangent at the end")
    if state.closed:
        x0, xn = 3 * n + 2, 3 * n + 2 + 2 * n
        lin.add([xn, x0], [1.0, -1.0], 0.0, "closure x")
        lin.add([xn + 1, x0 + 1], [1.0, -1.0], 0.0, "closure y")
        lin.add([thn, th0], [1.0, -1.0], turns, "closure of the tangent")
        lin.add([n, 0], [1.0, -1.0], 0.0, "closure of the curvature")
    for j, value in active.items():
        lin.add([j], [1.0], value, f"curvature bound at knot {j}")
    return lin


# ----------------------------------------------------------------------------- linear algebra
_DENSE = 400  # unknowns up to which the constraint rows and the KKT system are dense arrays


def _kkt_solve(H, A, g, c):
    """Solve [[H, Aᵀ], [A, 0]] [x; λ] = −[g; c] (sparse LU, SuperLU); None when singular.

    H and A may be arrays (small structures): the system is then assembled densely and factorised
    sparse, which costs less than a sparse assembly, and unlike a dense LAPACK solve it does not
    start BLAS threads for a matrix of a few hundred rows."""
    import scipy.sparse as sps
    from scipy.sparse.linalg import splu

    N = H.shape[0]
    if isinstance(H, np.ndarray):
        k = A.shape[0]
        K = np.zeros((N + k, N + k))
        K[:N, :N] = H
        K[:N, N:] = A.T
        K[N:, :N] = A
        K = sps.csc_matrix(K)
    else:
        K = sps.bmat([[H, A.T], [A, None]], format="csc")
    try:
        lu = splu(K, permc_spec="COLAMD")
        x = lu.solve(-np.concatenate([g, c]))
    except RuntimeError:  # exactly singular
        return None
    if not np.all(np.isfinite(x)):
        return None
    return x[:N]


class _SpanRows:
    """Span rows of :class:`~symspiral.core.system.System` with every knot position an unknown.

    The System is built on the knots at reference positions P⁰ (its x, y rows are chord − Δp over
    the reference chord |Δp⁰|); the rows are linear in the knots, so at positions P they are the
    System's value minus (Δp − Δp⁰)/|Δp⁰|, and the knots' columns are ∓1/|Δp⁰|."""

    def __init__(self, state, backend):
        import scipy.sparse as sps

        from .constraints import Layout
        from .system import System

        n = state.n
        self.n = n
        self.P0 = state.xy().copy()
        lay = Layout.for_families((1,) * (n + 1), state.families)
        self.system = System(self.P0, lay, state.families, (), backend)
        chord = np.hypot(*np.diff(self.P0, axis=0).T)
        self.inv_chord = 1.0 / chord
        # the System divides each span's x, y rows by its chord; here they are in one length unit
        # (the mean chord), so that a short span's round-off is not magnified
        self.w = np.ones(3 * n)
        self.w[0::3] = self.w[1::3] = chord / np.mean(chord)
        i = np.arange(n)
        rows = np.concatenate([3 * i, 3 * i, 3 * i + 1, 3 * i + 1])
        cols = np.concatenate([2 * i, 2 * i + 2, 2 * i + 1, 2 * i + 3])
        vals = np.concatenate([self.inv_chord, -self.inv_chord, self.inv_chord, -self.inv_chord])
        self.Cp = sps.csr_matrix((vals, (rows, cols)), shape=(3 * n, 2 * (n + 1)))
        self.dense = 5 * n + 4 <= _DENSE  # a small structure: its Jacobian as one array
        if self.dense:
            self.Cp_w = self.Cp.toarray() * self.w[:, None]

    def column_scale(self, length):
        cs = self.system.column_scale(length)
        return np.concatenate([cs, np.full(2 * (self.n + 1), length)])

    def evaluate(self, u):
        import scipy.sparse as sps

        n = self.n
        f, C = self.system.evaluate(u[: 3 * n + 2])
        P = u[3 * n + 2 :].reshape(n + 1, 2)
        shift = np.diff(P - self.P0, axis=0) * self.inv_chord[:, None]
        f = f.copy()
        f[0::3] -= shift[:, 0]
        f[1::3] -= shift[:, 1]
        if self.dense:
            return f * self.w, np.hstack([C.toarray() * self.w[:, None], self.Cp_w])
        W = sps.diags(self.w)
        return f * self.w, W @ sps.hstack([C, self.Cp], format="csr")


class _Constraints:
    """The constraint rows at u: span rows (System) and the linear rows, value and Jacobian."""

    def __init__(self, state, lin, backend):
        self.state, self.backend = state, backend
        self.E, self.e = lin.matrix(state.u.size)
        self.system = _system(state, backend)
        self.dense = self.system.dense
        if self.dense:
            self.E = self.E.toarray()

    def __call__(self, u):
        import scipy.sparse as sps

        f, C = self.system.evaluate(u)
        val = np.concatenate([f, self.E @ u - self.e])
        if self.dense:
            return val, np.vstack([C, self.E])
        return val, sps.vstack([C, self.E], format="csr")


def _restore(cons: _Constraints, u, D, iters: int = 12, target: float = 1e-12):
    """Minimum-norm (weights D) Newton on the constraints from u; (u, max |c|) or (None, inf)."""
    import scipy.sparse as sps

    H = np.diag(D) if cons.dense else sps.diags(D)
    c, A = cons(u)
    best = np.max(np.abs(c)) if np.all(np.isfinite(c)) else np.inf
    for _ in range(iters):
        if best <= target:
            break
        du = _kkt_solve(H, A, np.zeros(len(u)), c)
        if du is None:
            return None, np.inf
        lam, ok = 1.0, False
        for _ in range(8):
            un = u + lam * du
            cn, An = cons(un)
            v = np.max(np.abs(cn)) if np.all(np.isfinite(cn)) else np.inf
            if v < best:
                u, c, A, best, ok = un, cn, An, v, True
                break
            lam *= 0.5
        if not ok:
            break
    return u, best


# ----------------------------------------------------------------------------- one structure
def _valid(state: _State, u, bounds) -> bool:
    kv = state.kv(u)
    if not np.all(np.isfinite(u)) or np.any(state.L(u) <= 0):
        return False
    sign0 = np.sign(state.kv())
    lock = ~state.is_kappa  # radius knots keep their sign (a radius through zero is a cusp)
    if np.any(np.sign(kv[lock]) != sign0[lock]):
        return False
    if bounds is not None:
        k = state.curvature(u)
        slack = 1e-9 * max(abs(bounds[0]), abs(bounds[1]), 1.0)
        if np.any(k < bounds[0] - slack) or np.any(k > bounds[1] + slack):
            return False
    return True


def _bound_violations(state: _State, u, bounds) -> dict:
    """Knot unknown index -> the bound value (in the unknown's own terms) for each knot outside the bounds."""
    k = state.curvature(u)
    out = {}
    for j in np.flatnonzero((k < bounds[0]) | (k > bounds[1])):
        kb = bounds[0] if k[j] < bounds[0] else bounds[1]
        out[int(j)] = kb if state.is_kappa[j] else 1.0 / kb
    return out


def _optimise(state: _State, q, spans, t, *, tol, end_tangents, bounds, backend, maxiter, turns,
              fair: float = 0.0, weights=None, end_points=None):
    """Levenberg–Marquardt on one structure; returns (u, spans, t, iterations)."""
    import scipy.sparse as sps

    active: dict = {}
    u = state.u
    lin = _linear_rows(state, end_tangents, active, turns, end_points)
    cons = _Constraints(state, lin, backend)
    colscale = cons.system.column_scale(float(np.mean(state.L())))
    D = 1.0 / colscale**2
    if bounds is not None:  # a start outside the bounds is pinned to them first
        active.update(_bound_violations(state, u, bounds))
        lin = _linear_rows(state, end_tangents, active, turns, end_points)
        cons = _Constraints(state, lin, backend)
    u, viol = _restore(cons, u, D)
    if u is None or viol > 1e-9:
        raise ConvergenceError("the fit could not make its start spline curvature-continuous "
                               f"(constraint residual {viol:.2e}): try fewer spans or a larger tol")
    spans, t = _project(state, u, q, spans, t, backend)
    # a weak prior keeps knots where the pass started unless the data say otherwise: a knot sliding
    # along the curve changes the distances little, and unchecked it slides onto its neighbour.
    # A span length changed by 10 % costs as much as all the span's points off by tol / 10; within
    # a pass no span shrinks below a third of its length (a trust region: steps that do are refused).
    L0 = state.L(u).copy()
    w_len = math.sqrt(max(len(q) / state.n, 1.0)) * tol / L0
    Lcol = state.n + 1 + np.arange(state.n)

    n = state.n
    ii = np.arange(n)
    sq = math.sqrt(fair)

    sw = None if weights is None else np.sqrt(weights)

    def residuals(uu, sp, tt, jac):
        r_, J_, _ = _residuals(state, uu, q, sp, tt, jac, backend)
        if sw is not None:  # the points' weights on their normal distances
            scale = np.concatenate([sw, np.ones(len(r_) - len(sw))])
            r_ = r_ * scale
            if jac:
                J_ = sps.diags(scale) @ J_
        rp = w_len * (state.L(uu) - L0)
        blocks = [J_, sps.csr_matrix((w_len, (ii, Lcol)), shape=(n, uu.size))] if jac else None
        parts = [r_, rp]
        if fair > 0:
            # fairness: √fair · (κ_{i+1} − κ_i)/√L_i, whose square is ∫κ'² ds of a clothoid span
            k = state.curvature(uu)
            L = state.L(uu)
            dk = k[1:] - k[:-1]
            parts.append(sq * dk / np.sqrt(L))
            if jac:
                dkdv = np.where(state.is_kappa, 1.0, -(k**2))  # κ = 1/ρ at a radius knot
                rows = np.concatenate([ii, ii, ii])
                cols = np.concatenate([ii + 1, ii, Lcol])
                vals = np.concatenate([sq / np.sqrt(L) * dkdv[1:], -sq / np.sqrt(L) * dkdv[:-1],
                                       -0.5 * sq * dk / L**1.5])
                blocks.append(sps.csr_matrix((vals, (rows, cols)), shape=(n, uu.size)))
        r_ = np.concatenate(parts)
        if jac:
            J_ = sps.vstack(blocks, format="csr")
        return r_, J_

    r, J = residuals(u, spans, t, True)
    cost = float(r @ r)
    cost_prev = cost
    mu, it = 1e-4, 0
    floor_cost = (1e-14) ** 2 * len(r)  # round-off of distances in the fit frame (extent about 1)
    for it in range(1, maxiter + 1):
        if cost <= floor_cost:
            break
        H = (J.T @ J).toarray() if cons.dense else (J.T @ J).tocsc()
        g = J.T @ r
        # Marquardt's diag(H) plus a Levenberg term in the unknowns' own scales: directions the data
        # do not see (a knot sliding along the curve) are damped too
        dH = H.diagonal()
        lev = float(np.mean(dH / D)) * D
        c, A = cons(u)
        improved = False
        for _ in range(12):
            Hm = H + (np.diag if cons.dense else sps.diags)(mu * (dH + lev))
            du = _kkt_solve(Hm, A, g, c)
            if du is None:
                mu *= 10
                continue
            un, viol = _restore(cons, u + du, D)
            if un is None or viol > 1e-9 or not _valid(state, un, None) or np.any(state.L(un) < L0 / 3):
                mu *= 4
                continue
            if bounds is not None:
                new = {j: v for j, v in _bound_violations(state, un, bounds).items() if j not in active}
                if new:  # pin them to the bound, move there, and go on from that point
                    active.update(new)
                    lin = _linear_rows(state, end_tangents, active, turns, end_points)
                    cons = _Constraints(state, lin, backend)
                    up, viol = _restore(cons, u, D)
                    if up is None or viol > 1e-9:
                        raise ConvergenceError("the fit cannot meet the curvature bounds at knots "
                                               f"{sorted(new)}: widen curvature_bounds or allow more spans")
                    u = up
                    spans, t = _project(state, u, q, spans, t, backend)
                    r, J = residuals(u, spans, t, True)
                    cost = float(r @ r)
                    H = (J.T @ J).toarray() if cons.dense else (J.T @ J).tocsc()
                    g = J.T @ r
                    dH = H.diagonal()
                    lev = float(np.mean(dH / D)) * D
                    c, A = cons(u)
                    continue
            sn, tn = _project(state, un, q, spans, t, backend)
            rn, _ = residuals(un, sn, tn, False)
            cn = float(rn @ rn)
            # gain ratio: actual over predicted decrease of the sum of squares (Nielsen's μ update)
            pred = -(2.0 * float(g @ du) + float(du @ (H @ du)))
            gain = (cost - cn) / pred if pred > 0 else -1.0
            if cn <= cost and gain > 0:
                small = cost - cn <= 1e-6 * cost + 1e-30
                u, spans, t, cost = un, sn, tn, cn
                r, J = residuals(u, spans, t, True)
                # within tol and the sum of squares improving by less than 5 %: the rest would be knots
                # sliding along the curve at the weak prior's pace (the fit is within tol, not a race)
                dmax = float(np.max(np.abs(r[: len(q)] if sw is None else r[: len(q)] / sw)))
                small = small or (dmax <= 0.5 * tol and (cost_prev - cost) < 0.05 * cost_prev)
                cost_prev = cost
                mu = max(mu * max(1 / 3, 1 - (2 * gain - 1) ** 3), 1e-12)
                improved = not small
                break
            mu *= 4
        if not improved:
            break
    return u, spans, t, it


# ----------------------------------------------------------------------------- structure changes
def _split(state: _State, spans_to_split, where, backend) -> tuple:
    """New state with each span in ``spans_to_split`` cut at its fraction ``where`` (exact)."""
    u = state.u
    n = state.n
    a, b, _, _ = state.end_values()
    L, th, P, kap = state.L(), state.theta(), state.xy(), state.curvature()
    cut = dict(zip((int(i) for i in spans_to_split), (float(w) for w in where)))
    ev_sp = np.array(sorted(cut), int)
    ev = _evaluate(state, u, ev_sp, np.array([cut[i] for i in ev_sp]), backend=backend)
    new_fam, new_k, new_L, new_th, new_P = [], [kap[0]], [], [th[0]], [P[0]]
    k = 0
    for i in range(n):
        if i in cut:
            w = cut[i]
            new_fam += [state.families[i]] * 2
            new_k += [ev["kappa"][k], kap[i + 1]]
            new_L += [w * L[i], (1 - w) * L[i]]
            new_th += [ev["phi"][k], th[i + 1]]
            new_P += [ev["p"][k], P[i + 1]]
            k += 1
        else:
            new_fam.append(state.families[i])
            new_k.append(kap[i + 1])
            new_L.append(L[i])
            new_th.append(th[i + 1])
            new_P.append(P[i + 1])
    return _make_state(tuple(new_fam), np.array(new_k), np.array(new_L), np.array(new_th), np.array(new_P),
                       state.closed)


def _merge(state: _State, knots) -> _State:
    """New state without the inner knots ``knots`` (their spans merged; a clothoid wins)."""
    from ..families import get_family

    drop = set(int(j) for j in knots)
    n = state.n
    kap, L, th, P = state.curvature(), state.L(), state.theta(), state.xy()
    keep = [j for j in range(n + 1) if j not in drop]
    fam, Ls = [], []
    for a, b in zip(keep[:-1], keep[1:]):
        fs = state.families[a:b]
        curv = [f for f in fs if get_family(f).end_values == "curvature"]
        fam.append(curv[0] if curv else fs[0])
        Ls.append(float(np.sum(L[a:b])))
    keep = np.array(keep)
    return _make_state(tuple(fam), kap[keep], np.array(Ls), th[keep], P[keep], state.closed)


def _reassign(old: _State, new: _State, spans, t):
    """Data (span, t) on ``old`` as (span, t) on ``new`` through arclength."""
    s_old = np.concatenate([[0.0], np.cumsum(old.L())])
    s = s_old[spans] + t * old.L()[spans]
    s_new = np.concatenate([[0.0], np.cumsum(new.L())])
    # the same curve (split) or nearly (merge): map total arclength proportionally
    s = s * (s_new[-1] / s_old[-1])
    sp = np.clip(np.searchsorted(s_new, s, side="right") - 1, 0, new.n - 1)
    return sp, np.clip((s - s_new[sp]) / new.L()[sp], 0.0, 1.0)


# ----------------------------------------------------------------------------- start
def _start(q, kind, closed, end_tangents, n0, backend: str = "auto"):
    """A first spline: interpolation (:func:`symspiral.interpolate`) through ``n0`` + 1 data points
    spaced evenly by chord length, and each point's span and fraction on it."""
    from .solver import interpolate

    s = _chord_params(q, closed)
    total = s[-1]
    m = len(q)
    if closed:
        idx = np.unique(np.searchsorted(s[:-1], np.linspace(0, total, n0 + 1)[:-1]))
        idx = idx[idx < m]
        knots = np.vstack([q[idx], q[idx[:1]]])
    else:
        idx = np.unique(np.clip(np.searchsorted(s, np.linspace(0, total, n0 + 1)), 0, m - 1))
        idx[-1] = m - 1
        knots = q[idx]
    options = dict(kind=kind, end_tangents="cubic")  # the start fit has always taken (not interpolate's default)
    if closed:
        d = knots[1] - knots[-2]
        a0 = math.atan2(d[1], d[0])
        k_turn = _winding(q)
        options["end_tangents"] = (a0, a0 + 2 * math.pi * k_turn)
    elif end_tangents is not None:
        options["end_tangents"] = tuple(end_tangents)
    with np.errstate(all="ignore"):
        import warnings

        from ..errors import LoopWarning

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", LoopWarning)
            from .fit_families import start_backend  # (lac: its compiled kernels, no sympy derivation)

            sp = interpolate(knots, backend=start_backend(kind, backend), **options)
    kappa = sp.kappa if sp.kappa is not None else 1.0 / sp.rho
    state = _make_state(tuple(sp.families), np.asarray(kappa, float), np.asarray(sp.ds, float),
                        np.asarray(sp.theta, float), np.asarray(sp.points, float), closed)
    if closed:  # the interpolant's curvatures at the closing knot differ a little; start from their mean
        kv = state.u[: state.n + 1]
        kv[0] = kv[-1] = 0.5 * (kv[0] + kv[-1])
    # data between knots idx[k] and idx[k+1] -> span k, fraction by chord length
    kn_s = np.concatenate([s[idx], [total]]) if closed else s[idx]
    ss = s[:m]
    sp_i = np.clip(np.searchsorted(kn_s, ss, side="right") - 1, 0, state.n - 1)
    if closed:  # points before the first knot belong to the last span
        before = ss < kn_s[0]
        ss = np.where(before, ss + total, ss)
        sp_i = np.where(before, state.n - 1, sp_i)
    t = np.clip((ss - kn_s[sp_i]) / (kn_s[sp_i + 1] - kn_s[sp_i]), 0.0, 1.0)
    return state, sp_i, t


def _winding(q) -> int:
    """Turns of a closed polygon: +1 counter-clockwise, −1 clockwise."""
    x, y = q[:, 0], q[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return 1 if area >= 0 else -1


def _closed_spline(points, rho, kappa, ds, theta, families, **kw):
    """The closed :class:`Spline` of a closed fit: the last knot is the first, and the seam's rows
    (:class:`~symspiral.core.constraints.Seam`: tangent turning 2π·w, equal curvature) are its
    recorded constraints, so ``verify`` rebuilds the periodic system."""
    from .constraints import Layout, Seam, row_to_dict
    from .spline import Spline

    points = np.array(points, float)
    points[-1] = points[0]
    lay = Layout.for_families((1,) * len(points), tuple(families), closed=True)
    winding = 2 * np.pi * round(float(theta[-1] - theta[0]) / (2 * np.pi))
    scale = float(np.mean(np.hypot(*np.diff(points, axis=0).T)))
    kw["constraints"] = tuple(row_to_dict(r) for r in Seam("g2", winding, scale).rows(lay))
    return Spline(points=points, rho=rho, kappa=kappa, ds=ds, theta=theta, multiplicity=(1,) * len(points),
                  families=tuple(families), closed=True, **kw)


def _to_spline(state: _State, frame, iterations, residual):
    from .constraints import Tangent, resolve, row_to_dict
    from .spline import Spline

    n = state.n
    sc = frame.scale
    kap = state.curvature() / sc
    with np.errstate(divide="ignore"):
        rho = 1.0 / kap
    kappa = kap if state.is_kappa.any() else None
    th = state.theta().copy()
    from .constraints import Layout

    plain = Layout.for_families((1,) * (n + 1), state.families)
    rows = resolve([Tangent(0, float(th[0])), Tangent(n, float(th[-1]))], plain)
    kw = dict(iterations=iterations, residual=residual, converged=True, residual_history=(),
              constraints=tuple(row_to_dict(r) for r in rows))
    pts = frame.to_data(state.xy())
    if state.closed:
        return _closed_spline(pts, rho, kappa, state.L() * sc, th, state.families, **kw)
    return Spline(points=pts, rho=rho, kappa=kappa, ds=state.L() * sc, theta=th, multiplicity=(1,) * (n + 1),
                  families=state.families, **kw)


# ----------------------------------------------------------------------------- checks
def _check_tol(tol) -> float:
    from ..validate import real

    x = real(tol, "tol")
    if not x > 0:
        raise InputError(f"tol must be a positive distance (in the data's units), not {x:g}")
    return x


def _check_resolution(tol: float, q: np.ndarray) -> None:
    """tol far below what doubles resolve at the data's coordinates: no curve can be placed that finely."""
    big = float(np.max(np.abs(q)))
    extent = float(np.max(np.ptp(q, axis=0)))
    floor = 1e-13 * max(big, extent)
    if tol < floor:
        raise InputError(f"tol = {tol:g} is far below what doubles resolve at these coordinates (about "
                         f"{floor:.1g}): use a tol above {floor:.1g} (or move the data nearer the origin)")


def _far_origin(q: np.ndarray) -> Optional[np.ndarray]:
    """An offset near the data's centre when they lie far from the origin (beyond 4 powers of two of their
    extent), else None.  The offset is a multiple of that power of two: subtracting it is exact for points
    in its binade and rounds by at most ε of the extent otherwise, where the fit's frame (which never
    shifts: :class:`~symspiral.core.problem.Frame`) would carry the offset's magnitude through every
    distance and equation and lose as many digits of the curve."""
    lo, hi = q.min(axis=0), q.max(axis=0)
    centre = lo / 2 + hi / 2
    extent = float(np.max(hi / 2 - lo / 2))
    if not extent > 0:
        return None
    unit = math.ldexp(1.0, math.frexp(extent)[1] + 1)
    if float(np.max(np.abs(centre))) <= 4 * unit:
        return None
    return np.round(centre / unit) * unit


def _moved(res, shift: Optional[np.ndarray]):
    """The fit ``res`` (a :class:`FitResult`, or the bare spline an error may carry) of data less ``shift``,
    with its spline moved back by ``shift`` (distances unchanged); anything else as it is.

    The moved knots are rounded to the doubles at the shift's magnitude (a knot the fit moved off the data
    points has bits below them), so each span's end misses the next knot by up to that rounding, thousands of
    times its equations' rounding level (``verify`` refused such a spline): the moved spline is finished on
    its own equations (double-precision Newton steps, :func:`symspiral.verify.polish.finish`), which moves
    the curve by about that rounding only."""
    from .spline import Spline

    if shift is None or not isinstance(res, (FitResult, Spline)):
        return res
    from symspiral.hooks import provided

    sp = res.spline if isinstance(res, FitResult) else res  # (an error may carry a bare spline)
    sp = provided("finish")(sp.transformed(np.array([[1.0, 0.0, shift[0]], [0.0, 1.0, shift[1]]])))
    return dataclasses.replace(res, spline=sp) if isinstance(res, FitResult) else sp


def _check_duplicates(p: np.ndarray, closed: bool) -> None:
    """Runs of equal consecutive points, named with their length (the data must move along the curve)."""
    same = np.all(p[1:] == p[:-1], axis=1)
    if closed and len(p) > 2 and np.all(p[0] == p[-1]):
        same[-1] = False  # a contour given with its first point repeated at the end
    if same.any():
        i = int(np.flatnonzero(same)[0])
        j = i + 1
        while j < len(same) and same[j]:
            j += 1
        raise InputError(f"points {i}..{j} are {j - i + 1} copies of the same point {p[i].tolist()}: the data "
                         f"must move along the curve; remove the repeated points")


def corner_points(q: np.ndarray, closed: bool, min_turn: float = 25.0, ratio: float = 6.0):
    """Data points where the data turn sharply (a corner of the sampled curve): the chords' turn there is
    at least ``min_turn`` degrees and ``ratio`` times the median turn of the points 2-5 places away on
    each side (a smooth curve sampled densely turns by about κ h at every point, alike for neighbours).
    Returns the points' indices and their turns in degrees, for the messages of fits that fail there."""
    p = np.asarray(q, float)
    e = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    a = np.arctan2(e[:, 1], e[:, 0])
    # the turn at point j + 1 (closed: at every point, point 0 last)
    turn = np.abs((np.diff(np.r_[a, a[0]] if closed else a) + np.pi) % (2 * np.pi) - np.pi)
    n = len(turn)
    if n < 3:
        return np.zeros(0, int), np.zeros(0)
    off = np.r_[-5:-1, 2:6]
    near = np.arange(n)[:, None] + off[None, :]
    if closed:
        around = turn[near % n]
    else:  # (neighbours past the ends left out: an end turn is no neighbour of itself)
        inside = (near >= 0) & (near < n)
        around = np.where(inside, turn[np.clip(near, 0, n - 1)], np.nan)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(around, axis=1)
    med = np.where(np.isnan(med), 0.0, med)
    hit = np.flatnonzero((turn >= np.radians(min_turn)) & (turn > ratio * med))
    at, deg = (hit + 1) % len(p), np.degrees(turn[hit])
    order = np.argsort(at)
    at, deg = at[order], deg[order]
    keep = []  # a corner between two points turns at both: the sharper of neighbours kept
    for j in range(len(at)):
        if keep and at[j] - at[keep[-1]] == 1:
            if deg[j] > deg[keep[-1]]:
                keep[-1] = j
            continue
        keep.append(j)
    if closed and len(keep) > 1 and at[keep[0]] == 0 and at[keep[-1]] == len(p) - 1:
        keep.pop(0 if deg[keep[0]] < deg[keep[-1]] else -1)
    return at[keep], deg[keep]


def _why_not_within(qf: np.ndarray, tol_f: float, kind: str, closed: bool, free: int) -> str:
    """The likely cause of a fit that stays over tol, for its message: noise near tol
    (:func:`symspiral.core.fit_grow.noisy_for`), corners of the data (:func:`corner_points`) a G2 spline of
    a radius family cannot turn through, or neither."""
    from . import fit_grow as G

    sigma = noise_sigma(qf, closed)
    if G.noisy_for(qf, tol_f, free, closed, sigma=sigma):
        return "tol appears to be below the data's noise: raise it"
    chord = float(np.median(np.hypot(*np.diff(qf, axis=0).T)))
    noisy = sigma * np.sqrt(2.0 * np.log(max(len(qf), 2))) > 0.1 * chord  # (noise turns the chords too)
    at, deg = (np.zeros(0, int), np.zeros(0)) if noisy else corner_points(qf, closed)
    if len(at):
        shown = ", ".join(f"{int(i)} ({d:.0f}°)" for i, d in zip(at[:6], deg[:6]))
        more = f" and {len(at) - 6} more" if len(at) > 6 else ""
        other = "" if kind == "clothoid" else ", or kind='clothoid'"
        return (f"the data turn sharply at point{'s' if len(at) > 1 else ''} {shown}{more}: give "
                f"{'them' if len(at) > 1 else 'it'} as "
                f"corners=[{', '.join(str(int(i)) for i in at)}]{other}")
    return "raise tol" + ("" if kind == "clothoid" else ", or try kind='clothoid'")


def _progress_reporter(progress):
    """``progress``: None, a callable (called with each pass's dict) or True (a bar on stderr)."""
    if progress is None or progress is False:
        return None
    if progress is True:
        return ProgressBar()
    if not callable(progress):
        raise InputError(f"progress must be True, False or a callable, not {progress!r}")
    return progress


class ProgressBar:
    """A progress indication on stderr for fits of more than ``delay`` seconds: a tqdm bar when tqdm
    is installed and the stream is a terminal, else one line a second (pass, spans, largest distance)."""

    def __init__(self, stream=None, delay: float = 1.0, clock=None):
        import sys
        import time

        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.delay = delay
        self.bar, self.shown, self.last = None, False, None

    def __call__(self, info: dict) -> None:
        now = self.clock()
        if now - self.start < self.delay:
            return
        if not self.shown:
            self.shown = True
            isatty = getattr(self.stream, "isatty", None)
            if isatty and isatty():
                try:
                    from tqdm import tqdm

                    self.bar = tqdm(desc="fit", unit="pass", file=self.stream, leave=False)
                except ImportError:
                    self.bar = None
        text = (f"{info['spans']} spans, largest distance {info['max_distance']:.3g}"
                f"{'' if info['within_tol'] else ' (over tol)'}")
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(text, refresh=True)
        elif self.last is None or now - self.last >= 1.0:
            self.last = now
            print(f"fit: pass {info['pass']}, {text}, {now - self.start:.1f} s", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _check_bounds(b, scale):
    if b is None:
        return None
    from ..validate import real

    if isinstance(b, (tuple, list, np.ndarray)):
        if len(b) != 2:
            raise InputError("curvature_bounds must be K (|κ| ≤ K) or a pair (K_MIN, K_MAX)")
        lo, hi = real(b[0], "curvature_bounds[0]"), real(b[1], "curvature_bounds[1]")
    else:
        k = real(b, "curvature_bounds")
        if not k > 0:
            raise InputError(f"curvature_bounds K (|κ| ≤ K) must be positive, not {k:g}")
        lo, hi = -k, k
    if not lo < hi:
        raise InputError(f"curvature_bounds: the lower bound {lo:g} must be below the upper bound {hi:g}")
    return lo * scale, hi * scale  # the fit frame's curvatures are the data's times the scale


def _check_kind(kind, alpha):
    from ..families import get_family

    if not isinstance(kind, str):
        raise InputError(f"kind must be a family name such as 'logspiral', 'clothoid', 'lac:2' or 'auto', not {kind!r}")
    if kind != "auto":
        if kind == "lac":
            if alpha is None:
                raise InputError("kind='lac' needs its LCG slope: pass alpha=... (or kind='lac:ALPHA')")
            return get_family("lac", alpha=float(alpha)).key
        return get_family(kind).key
    return kind


# ----------------------------------------------------------------------------- the public function
def fit(points, tol: float, *, kind: str = "auto", closed: bool = False, max_spans: Optional[int] = None,
        curvature_bounds=None, end_tangents=None, alpha: Optional[float] = None, maxiter: int = 40,
        progress: Optional[Callable[[dict], None]] = None, backend: str = "auto", fairing: bool = True,
        corners=None, lines=(), _ends=None, _joins=None) -> FitResult:
    """A fair G2 spline of declared-family spans within distance ``tol`` of ordered data points.

    Parameters
    ----------
    points : array_like, shape (m, 2)
        Data points, ordered along the curve (dense or noisy: digitised drawings, scans, traces).
    tol : float
        Largest distance allowed from any data point to the curve, in the data's units.
    kind : str
        Span family: ``"auto"`` (log spirals, clothoid spans where the curve inflects or runs
        straight), ``"logspiral"`` (clothoid spans where its knots inflect; so for declared radius
        families), ``"clothoid"``, ``"lac"`` with ``alpha`` (or ``"lac:ALPHA"``).
    closed : bool
        The data are a closed contour (the last point is followed by the first).
    max_spans : int, optional
        At most this many spans; when ``tol`` cannot be reached with them, a
        :class:`~symspiral.errors.ConvergenceError` says the best distance reached (the fit is its
        ``result``).
    curvature_bounds : float or (float, float), optional
        ``K``: |κ| ≤ K everywhere; ``(K_MIN, K_MAX)``: K_MIN ≤ κ ≤ K_MAX (signed, positive turning
        left), in the data's units (1/length).
    end_tangents : (float, float), optional
        Tangent angles (radians) at the two ends of an open curve; free by default.
    maxiter : int
        Levenberg–Marquardt iterations per refinement pass.
    fairing : bool
        True (default): knots may also be taken from smoothed data (the fairer candidate wins), and with
        curvature bounds a fairness term (∫κ'² ds) is raised as long as the fit stays within ``tol``;
        False: knots on the data points only, the plain least-squares fit.
    corners : sequence of int, optional
        Data points where the tangent may jump (point type ``"corner"`` of
        :mod:`symspiral.core.topology`): the pieces between corners are fitted on their own, each
        held at the corner points, and joined there; on a closed contour the result starts at the
        first corner.
    lines : sequence of int, optional
        Pieces (numbered from 0 between consecutive corners and ends) that are straight: the chord
        between their end points, which must lie within ``tol`` of the piece's data.
    progress : True or callable, optional
        True: a progress bar on stderr once the fit has run a second (tqdm on a terminal when installed,
        else a line a second).  A callable is called after each pass with ``{"pass", "spans",
        "max_distance", "rms_distance", "action", "iterations", "within_tol"}`` (a trial over tol — a
        removal — is not kept).

    Returns
    -------
    FitResult

    Raises
    ------
    InputError
        ``tol`` ≤ 0, not finite or far below what doubles resolve at the data's coordinates; fewer than
        4 points; NaN or infinite points; runs of repeated points; bad options.
    ConvergenceError
        ``tol`` not reached within ``max_spans`` spans, or ``tol`` below the data's noise (more than 2 % of
        the points over ``tol`` of the smooth fit, or a spline within it would interpolate more than a third
        of the points and follow the noise: ``tol`` below σ √(2 ln m′), σ from :func:`noise_sigma`);
        where the data turn sharply (an airfoil's trailing edge) the message names those points as ``corners=`` to give.  A few points
        over ``tol`` get knots near them instead
        (``FitResult.local_knots``; the curve then bends towards them).  The message gives the
        best spline's measured largest distance; ``err.result`` is that fit (``err.result.spline``).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 200)
    >>> res = fit(np.c_[np.cos(a), np.sin(a)], 1e-6, kind="logspiral")
    >>> bool(res.max_distance <= 1e-6 and np.allclose(res.spline.rho, 1.0, rtol=1e-4))
    True
    """
    from ..validate import integer, real
    from .problem import Frame, check_points
    from .solver import resolve_backend

    backend = resolve_backend(backend)
    tol = _check_tol(tol)
    if not isinstance(closed, (bool, np.bool_)):
        raise InputError(f"closed must be True or False, not {closed!r}")
    closed = bool(closed)
    if corners is not None or (not isinstance(lines, (str, bytes)) and hasattr(lines, "__len__") and len(lines)):
        from .fit_pieces import fit_pieces

        return fit_pieces(points, tol, corners=corners, lines=lines, kind=kind, closed=closed, max_spans=max_spans,
                          curvature_bounds=curvature_bounds, end_tangents=end_tangents, alpha=alpha, maxiter=maxiter,
                          progress=progress, backend=backend, fairing=fairing, fit_piece=fit)
    key = _check_kind(kind, alpha)
    from ..validate import real_array

    raw = real_array(points, "points")
    if raw.ndim == 2 and raw.shape[1] == 2:
        bad = np.flatnonzero(~np.all(np.isfinite(raw), axis=1))
        if len(bad):
            raise InputError(f"point {bad[0]} is not finite ({raw[bad[0]].tolist()}): remove it or fill it in; "
                             f"{len(bad)} of the {len(raw)} points {'is' if len(bad) == 1 else 'are'} NaN or infinite")
        _check_duplicates(raw, closed)
    q = check_points(points)
    if closed and np.all(q[0] == q[-1]):
        q = q[:-1]  # a contour given with its first point repeated at the end
    need = _MIN_POINTS + (2 if closed else 0)
    if len(q) < need:
        raise InputError(f"fit needs at least {need} points{' for a closed contour' if closed else ''}, got "
                         f"{len(q)}: with fewer, interpolate them (symspiral.interpolate)")
    cap = integer(max_spans, "max_spans", 1, _SPAN_CAP) if max_spans is not None else None
    if closed and cap is not None and cap < 3:
        raise InputError(f"a closed contour needs at least 3 spans: max_spans = {cap} is too few")
    maxiter = integer(maxiter, "maxiter", 1, 1000)
    if end_tangents is not None:
        if closed:
            raise InputError("end_tangents is for open curves: a closed contour has no ends")
        try:
            a0, a1 = end_tangents
        except (TypeError, ValueError):
            raise InputError(f"end_tangents must be two angles (radians), not {end_tangents!r}") from None
        end_tangents = (real(a0, "end_tangents[0]"), real(a1, "end_tangents[1]"))
    if not isinstance(fairing, (bool, np.bool_)):
        raise InputError(f"fairing must be True or False, not {fairing!r}")
    if _joins is not None and curvature_bounds is None:
        end_tangents = _joins  # a piece's ends joined to straight pieces (fit_pieces)
    _check_resolution(tol, q)
    shift = _far_origin(q)
    if shift is not None:  # data far from the origin: fitted near it, the spline moved back (translation exact)
        q = q - shift
        if _ends is not None:
            _ends = tuple(None if p is None else np.asarray(p, float) - shift for p in _ends)
    frame = Frame.of(q)
    qf = frame.to_frame(q)
    # a tol above the data's diameter (under 4 in the frame) admits any curve near them: capped there,
    # so that squares of it stay finite (tol = 1e300 is still a request met)
    tol_f = min(tol / frame.scale, 4.0)
    tol = min(tol, 4.0 * frame.scale)
    bounds = _check_bounds(curvature_bounds, frame.scale)
    if cap == 1 and end_tangents is None and not closed:  # one span: its end tangents are not the data's to give
        raise InputError("a fit with a single span needs end_tangents=(a0, a1), or allow max_spans >= 2")
    bar = _progress_reporter(progress)
    try:
        if bounds is None:
            route = [] if cap is None and _ends is None and fairing else None  # (the clothoid fit's knots)
            res = _fit_grown(q, qf, frame, tol, key, closed, end_tangents, cap, backend, fairing, _ends, bar, route)
            if route is not None:
                from .fit_families import fairer_on_clothoid_knots  # (a radius family's clothoid spans placed fairly)

                res = fairer_on_clothoid_knots(res, q, tol, key, closed, end_tangents, backend, fit,
                                               knots=route[0] if route else None)
        else:
            res = _fit_bounded(q, qf, frame, tol, tol_f, key, closed, end_tangents, cap, bounds, backend, maxiter,
                               fairing, _ends, bar)
        return _moved(res, shift)
    except ConvergenceError as exc:
        if exc.result is not None:
            exc.result = _moved(exc.result, shift)  # the best spline, in the data's place
        raise
    finally:
        if bar is not None and hasattr(bar, "close"):
            bar.close()


def _lm_fit(start, qf, frame, tol_f, closed, end_tangents, backend, ends, passes, progress, key, budget, action):
    """Levenberg–Marquardt passes (:class:`_Run`: the distances least squares, knots free) from
    ``start`` = (state, spans, t), then knots removed while within tol, within ``budget`` iterations;
    the spline finished to its rounding level and its distances measured on it.  None when the first
    pass leaves tol or fails."""
    ends_f = None if ends is None else tuple(None if p is None else frame.to_frame(np.asarray(p, float)) for p in ends)
    state0, spans0, t0 = start
    turns = float(state0.theta()[-1] - state0.theta()[0]) if closed else 0.0
    run = _Run(qf, tol_f, frame, end_tangents, None, backend, 12, turns, progress, closed, ends_f)
    run.passes = list(passes)
    run.budget = budget
    try:
        state, ok = run.optimise(state0, spans0, t0, action)
        if not ok:
            return None
        state = run.remove(state)
        if key == "auto":
            state = run.to_logspirals(state)
    except (ConvergenceError, InputError, np.linalg.LinAlgError):
        return None
    res = run.result(state)
    try:  # the knots' equations to their rounding level (the LM restores them to 1e-12 of the frame)
        from .solver import _polished  # interpolate's double-precision finish

        sp = _polished(res.spline, "double")
    except (ConvergenceError, InputError):  # the unpolished spline stands; verify reports its residuals
        sp = res.spline
    # the distances of the spline returned, measured on it (foot points from the fit's own)
    kappa = sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho, float)
    st = _make_state(tuple(sp.families), np.asarray(kappa, float), np.asarray(sp.ds, float),
                     np.asarray(sp.theta, float), np.asarray(sp.points, float), closed)
    q = frame.to_data(qf)
    spans, t = _project(st, st.u, q, *state.fit[:2], backend, sweeps=8)
    d = np.hypot(*(q - _evaluate(st, st.u, spans, t, backend=backend)["p"]).T)
    d = end_distances(st, q, d, backend)  # (the end points: to the nearest point of the curve)
    return dataclasses.replace(res, spline=sp, distances=d, max_distance=float(d.max()),
                               rms_distance=float(np.sqrt(np.mean(d * d))))


def _fit_bounded(q, qf, frame, tol, tol_f, key, closed, end_tangents, cap, bounds, backend, maxiter, fairing, _ends,
                 progress):
    """The fit with curvature bounds: Levenberg–Marquardt passes from a coarse interpolant, the bounds
    an active set (the module's docstring); no convergence guarantee (a bound may make tol unreachable)."""
    m = len(qf)
    n0 = 6 if closed else 4
    n0 = max(3 if closed else 1, min(n0, (m - 1) // 3, cap if cap is not None else n0))
    if n0 == 1 and end_tangents is None:
        n0 = 2 if m >= 6 and (cap is None or cap >= 2) else 1
    fam_kind = "clothoid" if key == "auto" else key  # auto: clothoids first, log spirals where they fit
    try:
        if n0 == 1 and end_tangents is None:
            raise InputError("a fit with a single span needs end_tangents=(a0, a1), or allow max_spans >= 2")
        state, spans, t = _start(qf, fam_kind, closed, end_tangents, n0, backend)
    except InputError as exc:
        raise InputError(f"the fit's start (interpolating {n0 + 1} of the points) failed: {exc}") from None
    if end_tangents is not None:
        th = state.theta()
        e0 = end_tangents[0] + 2 * math.pi * round((th[0] - end_tangents[0]) / (2 * math.pi))
        e1 = end_tangents[1] + 2 * math.pi * round((th[-1] - end_tangents[1]) / (2 * math.pi))
        end_tangents = (e0, e1)
    turns = float(state.theta()[-1] - state.theta()[0]) if closed else 0.0

    ends_f = None if _ends is None else tuple(None if p is None else frame.to_frame(np.asarray(p, float))
                                              for p in _ends)
    run = _Run(qf, tol_f, frame, end_tangents, bounds, backend, maxiter, turns, progress, closed, ends_f)
    state = run.refine(state, spans, t, cap)
    state = run.remove(state)
    if fairing:
        state = run.fairing(state)
    if key == "auto":
        state = run.to_logspirals(state)
    return run.result(state)


# a radius family's fit whose interpolant of the clothoid fit's knots is as fair as that clothoid fit returns it,
# skipping its own fair step and knot moving (:func:`_fit_grown`); False: those run there too (the tests compare both)
_ROUTE_AS_FAIR = True


def _fit_grown(q, qf, frame, tol, key, closed, end_tangents, cap, backend, fairing, ends, progress,
               route=None) -> "FitResult":
    """The fit without curvature bounds: interpolants of growing subsets of the data (raw and smoothed),
    knots then removed while within tol (:mod:`symspiral.core.fit_grow`); the fairer of the two.

    ``route`` (a list), when given: where the grown fit is one the family's interpolant of the clothoid
    fit's knots may replace (:func:`symspiral.core.fit_families.fairer_on_clothoid_knots`), that
    interpolant is made before the fair step, which then looks only for patterns as simple as it (one
    with more curvature extrema would not be kept), and its :class:`~symspiral.core.fit_families.ClothoidKnots` is appended
    to ``route`` for the caller's choice between the two."""
    from .fairness import fairness
    from . import fit_grow as G

    m = len(qf)
    tol_f = tol / frame.scale
    passes: list = []

    def report(g, action, source):
        info = {"pass": len(passes) + 1, "spans": int(g.state.n), "max_distance": g.max_distance * frame.scale,
                "rms_distance": float(np.sqrt(np.mean(g.d**2))) * frame.scale, "action": f"{action} ({source})",
                "iterations": 1, "within_tol": bool(g.max_distance <= tol_f)}
        passes.append(info)
        if progress is not None:
            progress(dict(info))

    knot_cap = None if cap is None else (cap if closed else cap + 1)
    gkey = "clothoid" if key == "auto" else key  # the growth's interpolants (auto: log spirals at the end)

    refused: list = []

    cornered = bool(len(corner_points(qf, closed)[0]))  # (no clothoid spans of the growth's fallback at corners)

    def attempt(name, z, cap_, stall=0):
        rep = functools.partial(report, source=name)
        n0 = 8 if cap_ is None else min(8, cap_ - 1)
        start = None
        try:
            if m > G._LARGE:
                # large data: knots grown and removed on a reduced set (every k-th point, about 10,000),
                # then the full set only adds knots where its distances exceed tol (each measure is O(m))
                sub = G.reduced(m, closed)
                gs = G.grow(qf[sub], z[sub], tol_f, gkey, closed, end_tangents, backend, n0=n0, cap=cap_,
                            report=functools.partial(report, source=f"{name}, {len(sub)} of the points"),
                            data_index=(sub, m), cornered=cornered)
                if gs.max_distance <= tol_f:
                    gs = G.prune(qf[sub], z[sub], gs, tol_f, gkey, closed, end_tangents, backend,
                                 report=functools.partial(report, source=f"{name}, {len(sub)} of the points"))
                start = sub[gs.idx]
            g = G.grow(qf, z, tol_f, gkey, closed, end_tangents, backend, n0=n0, cap=cap_, report=rep, start=start,
                       stall=stall, cornered=cornered, mixed=start is not None and bool(getattr(gs, "mixed", False)))
        except ConvergenceError:
            return None
        except (InputError, np.linalg.LinAlgError) as exc:  # noisy data a family cannot follow (a log spiral
            refused.append(exc)  # across the noise's inflections): the smoothed data may; raised if none does
            return None
        if g.max_distance <= tol_f and start is None:
            g = G.prune(qf, z, g, tol_f, gkey, closed, end_tangents, backend, report=rep)
        g.extrema = fairness(g.spline, closed=closed)["extrema"]
        g.z = z
        return g

    def rank(g):  # within tol: the fairest; over it: the nearest (the best spline an error returns)
        if g.max_distance > tol_f:
            return (True, g.max_distance)
        # (a growth with the mixed fallback's clothoid spans after one of the family's own spans as fair)
        return (False, g.failed, g.loops, g.extrema, bool(getattr(g, "mixed", False)), len(g.idx))

    def chase(g, clothoid_bumps=None):
        """Knots added around the few points the smooth fit g leaves over tol (the tails of the noise),
        on a smooth fit near the least-squares curve (g itself when there is none): (grown, knots added,
        the data's order) or None.  ``clothoid_bumps``: as :func:`fit_grow.chase`'s."""
        if np.count_nonzero(g.d > tol_f) > _CHASE_SHARE * m or ends is not None:
            return None  # (a piece between corners keeps its end points: its targets would move them)
        rep = functools.partial(report, source="local knots near the points over tol")
        try:
            base = G.lsq_base(qf, tol_f, gkey, closed, end_tangents, backend, report=rep) or g
            h, order = G.chase(qf, base, tol_f, gkey, closed, end_tangents, backend, report=rep,
                               clothoid_bumps=clothoid_bumps)
        except (ConvergenceError, InputError, np.linalg.LinAlgError):
            return None
        if (h.max_distance > tol_f or (h.loops and not g.loops)
                or (knot_cap is not None and len(h.idx) > knot_cap)):
            return None
        h.extrema = fairness(h.spline, closed=closed)["extrema"]
        return h, max(len(h.idx) - len(base.idx), 1), order

    # clean data first: the data points themselves, with few knots; noisy data (more knots needed):
    # smoothed data; the data points without a knot limit last (at worst every point a knot)
    clean = max(16, min(m // 8, 200))
    # (stall=3: a growth whose largest distance and points over tol do not halve in three rounds follows
    # noise; it stops there)
    first = clean if knot_cap is None else min(clean, knot_cap)

    def smoothed():
        z = G.smoothed(qf, 0.95 * tol_f, closed)
        if ends is not None and not closed:  # a piece's ends stay at the corner points
            z[0], z[-1] = qf[0], qf[-1]
        return attempt("smoothed data", z, knot_cap)

    early, tried = None, None  # local knots on the smoothed data's fit: (grown, knots added, order)
    noisy = fairing and m >= 8 and G.noisy_for(qf, tol_f, m - first, closed)
    if noisy:
        # noise near tol: the capped interpolants of raw points are over tol (fit_grow.noisy_for), so the
        # smoothed data's growth comes first; the raw points' only where that one stays over tol, as before
        cands = [smoothed()]
        if cands[0] is None or cands[0].max_distance > tol_f:
            cands.insert(0, attempt("data points", qf, first, stall=3))
    else:
        cands = [attempt("data points", qf, first, stall=3)]
    lead = cands[0]  # the raw points' growth where it ran, else the smoothed data's
    if lead is None or lead.max_distance > tol_f or lead.extrema > 2:
        if fairing and m >= 8 and not noisy:
            cands.append(smoothed())
        # many points, a few of them over tol: knots added near those before the raw points are
        # interpolated (which follow the noise and cost time)
        if m > _CHASE_EARLY and cands[-1] is not None and cands[-1].max_distance > tol_f:
            tried = cands[-1]
            early = chase(tried)
        # (large noisy data: interpolants of raw points follow the noise and only cost time)
        if early is None and (cands[-1] is None or cands[-1].max_distance > tol_f) and (m <= G._LARGE or
                                                                                        len(cands) == 1):
            cands.append(attempt("data points", qf, knot_cap))
    cands = [c for c in cands if c is not None]
    if not cands and refused and isinstance(refused[0], InputError):
        raise refused[0]
    if not cands:
        at, deg = corner_points(qf, closed)
        hint = (_why_not_within(qf, tol_f, gkey, closed, m) if len(at) else
                "try kind='clothoid'" if gkey != "clothoid" else "check the points' order along the curve")
        raise ConvergenceError(f"no {gkey} spline interpolates the data or a subset of them: {hint}")
    local, order = 0, None
    if early is not None:
        g, local, order = early
    else:
        g = min(cands, key=rank)
        if g.max_distance > tol_f and g is not tried:
            late = chase(g)
            if late is not None:
                g, local, order = late
    q_data = q  # (the data's own order, for a later growth of its own)
    if order is not None:
        q = q[order]  # the data in the order of their feet along the curve (distances un-permuted below)
    below = None
    if route is not None and not local:
        from .fit_families import ClothoidKnots, clothoid_route

        if clothoid_route((g.spline, local, g.extrema), key, closed, end_tangents):
            route.append(ClothoidKnots(q, tol, key, end_tangents, backend, fit))
            found = route[0].found(g.extrema)
            if found is not None:  # (a fair step's result is kept over it only with as few extrema or fewer)
                below = found[2] + 1
                # the family's interpolant of the clothoid fit's knots as fair as that fit, on no more spans than
                # the family's own grown fit: the result, as a fair step's would be (the family's own fair step is
                # not run: its spans' radii keep their signs, the clothoid fit's search was free to change any;
                # where measured its best was a tie, on fewer spans only where the route had more than g)
                if (_ROUTE_AS_FAIR and found[2] <= route[0].clo.fairness["extrema"] and not found[0].warnings
                        and found[0].n_spans <= g.state.n):
                    from .fit_families import route_result

                    return route_result(route[0], found, passes, key, tol, closed)
    fair = None if local else _fair_step(g, q, qf, frame, tol, tol_f, key, gkey, closed, end_tangents, backend,
                                         passes, progress, ends, below)
    paired = False  # (g the extremum pairs' result already)
    if fair is not None:
        h = _pairs_on_fair(fair, g, q, qf, tol_f, gkey, closed, end_tangents, backend, order)
        if h is None:
            return fair
        report(h, f"{fair.fairness['extrema'] - h.extrema} curvature extrema removed with knots",
               "extremum pairs of the fair step's knots")
        g, paired = h, True
        fair = _fair_step(g, q, qf, frame, tol, tol_f, key, gkey, closed, end_tangents, backend, passes,
                          progress, ends, below)
        if fair is not None:
            return fair
    # the fair step found no fairer pattern (or did not run): knots at neighbouring extremum pairs removed
    # or moved, within tol (a wiggle of the interpolant the curve has not)
    # (not where the clothoid fit's knots already give the family's interpolant with fewer extrema than g, no
    # warnings: the caller returns that one unless this fit ends with as few, which the pass seldom reaches)
    behind = below is not None and not found[0].warnings
    if _EXTREMUM_PAIRS and not local and not paired and g.max_distance <= tol_f and g.extrema > (4 if closed else 0) \
            and m <= G._LARGE and not (behind and _NO_PAIRS_BEHIND_ROUTE) and not _follows_noise(g, qf, tol_f, closed):
        from .fit_extrema import drop_extremum_pairs  # (a wiggle's knots removed or moved within tol)

        h = drop_extremum_pairs(qf, g, tol_f, gkey, closed, end_tangents, backend)
        if h is not None:
            h.failed = g.failed
            report(h, f"{g.extrema - h.extrema} curvature extrema removed with knots", "extremum pairs")
            g = h
            fair = _fair_step(g, q, qf, frame, tol, tol_f, key, gkey, closed, end_tangents, backend, passes,
                              progress, ends, below)  # (from the new knots the fair step may find more)
            if fair is not None:
                return fair
    if g.max_distance > tol_f and not local and m > _CHASE_EARLY and m <= G._LARGE and G._radius_family(gkey):
        # every path above left tol (the fit would be refused): up to _LARGE points the chase's bumps are the
        # family's own, and where those fail (19,999 noisy road points at 3σ in lac:2: refused after 33 s of
        # CPU), its bumps' clothoid spans, as above _LARGE, are tried last
        again = chase(g, clothoid_bumps=True)
        if again is not None:
            g, local, order = again
            q = q[order]
    # the result in the data's units: the chosen knots interpolated there (with interpolate's own finish)
    def finish(g, q, order, local):
        """The grown fit g as a FitResult in the data's units: its knots interpolated there (with
        interpolate's own finish); q in the order of ``order`` (None: the data's), ``local`` its local knots."""
        zd = frame.to_data(g.z)
        sp = None
        for k in dict.fromkeys((key, gkey)):
            try:  # (a growth's mixed fallback, clothoid spans in a radius family: its knots interpolated so again)
                sp, state, loops = G._interpolant(zd, g.idx, k, closed, end_tangents, backend, polish=None,
                                                  mixed=bool(getattr(g, "mixed", False)) and k == gkey,
                                                  clothoid_at=getattr(g, "clothoid_at", None))
            except (ConvergenceError, InputError):
                continue
            spans, t, d = G.distances(state, q, g.idx, backend)
            if d.max() <= tol and not (loops and not g.loops) and (k == gkey or  # auto's log spirals: as fair
                                                                   fairness(sp, closed=closed)["extrema"] <= g.extrema):
                break
        if sp is None:  # the data's units do not interpolate where the fit frame did: the frame's spline, scaled
            sp = _to_spline(g.state, frame, 0, 0.0)
            d = g.d * frame.scale
            spans, t, state = g.spans, g.t, None
        if d.max() > tol and state is not None:  # the distances an error reports: from more starts, the least
            d = G.nearest(state, q, spans, t, d, np.flatnonzero(d > tol), backend)
        if order is not None:  # each distance back at its own point
            d = d[np.argsort(order)]
        res = FitResult(spline=sp, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                        n_spans=sp.n_spans, iterations=int(sp.iterations or 0), distances=d, passes=tuple(passes),
                        closed=closed, tol=tol, local_knots=local)
        return res

    res = finish(g, q, order, local)
    # Levenberg–Marquardt (knots free) from the grown fit and from a coarse interpolant: kept when
    # within tol and fairer or with fewer spans.  An iteration costs about O(m): the budget keeps the
    # whole fit near a second at 2,000 points; beyond 20,000 points the grown fit stands.
    lm_ok = (not local and cap is None and not isinstance(end_tangents, G.EndConditions) and m <= G._LARGE
             and res.max_distance <= tol)
    if lm_ok:
        budget = int(min(150, max(20, 30_000 / m)))
        starts = []
        if g.state.n <= 40 and not g.failed:
            starts.append(((g.state, g.spans, g.t), "knots moved"))
        if g.state.n >= 3 and m <= 1000:  # (a sampled arc is one arc: the grown fit's knots rarely say so)
            try:
                starts.append((_start(qf, gkey, closed, end_tangents, 6 if closed else 3, backend), "coarse start"))
            except (InputError, ConvergenceError):
                pass
        best, moved = (res.fairness["extrema"], res.n_spans), None
        from .fit_families import knot_moving  # (the family hook: quadrature families move knots as clothoids)

        for start, action in starts:
            trial = knot_moving(_lm_fit, start, qf, frame, tol_f, closed, end_tangents, backend, ends, passes,
                                progress, key, budget, action)
            if trial is None or trial.max_distance > tol or trial.spline.warnings:
                continue
            score = (trial.fairness["extrema"], trial.n_spans)
            if score < best:
                best, moved = score, trial
        if moved is not None:
            return moved
    if res.max_distance > tol:
        capped = cap is not None and len(g.idx) >= knot_cap
        why = f"with at most {cap} spans" if capped else f"with {res.n_spans} spans for {m} points"
        hint = ("allow more spans with max_spans, or a larger tol" if capped else
                _why_not_within(qf, tol_f, gkey, closed, m - len(g.idx)))
        raise ConvergenceError(
            f"cannot fit within tol = {tol:g} {why}: the best largest distance reached is {res.max_distance:.3g} "
            f"(measured; {hint})", result=res)
    if _follows_noise(g, qf, tol_f, closed):
        # the fit within tol follows the noise; the smoothed data's growth (within 0.95 tol of the points) may
        # have stalled just over tol, where data smoothed less leave the interpolants more room: a few
        # steps down, the first growth within tol that does not follow the noise, as fair as g or fairer.
        # Only where tol ≥ 2σ: below it a smooth curve has all its m points within tol of the noisy data with
        # probability (2Φ(tol/σ) − 1)^m, under 0.1 % at 150 points, so no growth there escapes the noise
        retry = fairing and m >= 8 and ends is None and tol_f >= 2.0 * noise_sigma(qf, closed)
        for frac in _LESS_SMOOTHED if retry else ():
            h = attempt(f"data smoothed within {frac:g} tol", G.smooth(qf, frac * tol_f, closed), knot_cap)
            if (h is not None and h.max_distance <= tol_f and not h.failed and not h.loops
                    and h.extrema <= g.extrema and not _follows_noise(h, qf, tol_f, closed)):
                alt = finish(h, q_data, None, 0)
                if alt.max_distance <= tol and not alt.spline.warnings:
                    return alt
        raise ConvergenceError(
            f"tol = {tol:g} is below the noise of the data: a spline within it interpolates {len(g.idx)} of the "
            f"{m} points and follows the noise ({g.extrema} curvature extrema); its largest distance is "
            f"{res.max_distance:.3g}: raise tol above the noise", result=res)
    return res


def _pairs_on_fair(fair, g, q, qf, tol_f, gkey, closed, end_tangents, backend, order):
    """The fair step's result ``fair`` with curvature extrema left (beyond a closed contour's 4): the
    extremum pairs' pass (:func:`symspiral.core.fit_extrema.pairs_on`) on the interpolant of ``g.z`` at the
    data points nearest its knots; the pass's grown fit where it has fewer extrema than ``fair``, else None."""
    from . import fit_grow as G
    from .fit_extrema import knots_as_data, pairs_on

    e = int(fair.fairness["extrema"])
    if not (_EXTREMUM_PAIRS and _PAIRS_ON_FAIR) or e <= (4 if closed else 0) or len(qf) > G._LARGE \
            or order is not None or g.failed:
        return None
    idx = knots_as_data(q, np.asarray(fair.spline.points, float), closed)
    if idx is None:
        return None
    h = pairs_on(qf, g.z, idx, e, tol_f, gkey, closed, end_tangents, backend, mixed=bool(getattr(g, "mixed", False)))
    if h is not None:
        h.failed = False
    return h


def _follows_noise(g, qf: np.ndarray, tol_f: float, closed: bool) -> bool:
    """Whether the grown fit g interpolates so many of the points (over a third, with curvature extrema on
    a third of its knots) because tol is below the data's noise (:func:`symspiral.core.fit_grow.noisy_for`
    on the points that are not knots): such a fit follows the noise and is refused.  Exact samples that
    need that many knots (few points, a tiny tol, corners) are a valid fit: their interpolant is returned."""
    from . import fit_grow as G

    m = len(qf)
    return bool(m >= 20 and len(g.idx) > m / 3 and g.extrema > len(g.idx) / 3
                and G.noisy_for(qf, tol_f, m - len(g.idx), closed, sigma=noise_sigma(qf, closed)))


def _third_differences(p: np.ndarray, step: int, closed: bool, normal: bool) -> Optional[float]:
    """Median over the data of the squared third difference of the points ``step`` apart
    (p[i], p[i+s], p[i+2s], p[i+3s]).  ``normal``: in the frame of the middle chord (x along it, y normal
    to it), the third divided difference of y over x, scaled to the uniform stencil (-1, 3, -3, 1): h̄³ y‴
    of the curve (h̄ a third of the stencil's x extent), however unevenly the points are spaced along it,
    and for noise of σ normal to the curve the variance 20 σ² (the weights renormalised to Σ w² = 20);
    None where fewer than half the stencils have x increasing (a curve sampled a few points a lobe, or
    noise larger than the spacing).  Else the squared length of p[i+3s] - 3 p[i+2s] + 3 p[i+s] - p[i]."""
    n = len(p)
    cnt = n if closed else n - 3 * step
    if cnt < 4:
        return None
    i = np.arange(cnt)
    a, b, c, e = (p[(i + k * step) % n] for k in range(4))
    if not normal:
        d3 = e - 3 * c + 3 * b - a
        return float(np.median(np.einsum("ij,ij->i", d3, d3)))
    o, t = 0.5 * (b + c), c - b
    ln = np.hypot(t[:, 0], t[:, 1])
    ok = ln > 0
    t = t / np.where(ok, ln, 1.0)[:, None]
    x = np.stack([np.einsum("ij,ij->i", P - o, t) for P in (a, b, c, e)], axis=1)
    y = np.stack([t[:, 0] * (P - o)[:, 1] - t[:, 1] * (P - o)[:, 0] for P in (a, b, c, e)], axis=1)
    hb = (x[:, 3] - x[:, 0]) / 3
    ok &= np.all(np.diff(x, axis=1) > 0.2 * hb[:, None], axis=1)  # (increasing, no two nearly equal)
    if ok.sum() < max(4, cnt / 2):
        return None
    x, y, hb = x[ok], y[ok], hb[ok]
    w = np.ones_like(x)
    for k in range(4):
        for j in range(4):
            if j != k:
                w[:, k] /= (x[:, k] - x[:, j]) / hb
    w *= 6.0  # (uniform spacing: -1, 3, -3, 1)
    d = np.einsum("ij,ij->i", w, y) * np.sqrt(20.0 / np.einsum("ij,ij->i", w, w))
    return float(np.median(d * d))


def _stride_noise(L: tuple, spread: float) -> Optional[float]:
    """The noise's share N of the medians L = (L1, L2, L4, L8) of |Δ³|² at strides 1, 2, 4, 8 (L8 None
    where not measured), or None where they follow neither model.  Δ³ of a curve sampled at a step h is
    h³ c‴ + O(h⁴) (its square grows 64× per doubled stride), Δ³ of independent noise has the same variance
    at every stride: L_s ≈ C_s + N.  The curve's growth is measured, not the ideal 64: a wave of ω per
    unit of the stride-1 step has Δ³ of (2 sin(ω s/2))³ at stride s, so its square grows by
    64 cos⁶(ω s/2) from stride s to 2s, less at 2 → 4 than at 1 → 2 (62× then 56× at 44 points a
    wave).  Growing (L1 < L2 < L4, L4 - L2 ≥ 8 (L2 - L1)): cos ω from (L4 - N)/(L2 - N), the growth
    1 → 2 from it, C_1 = (L2 - N)/g12 and N = L1 - C_1, to a fixed point from N = 0.  Flat (L2 within a
    factor ``spread`` of L1, no later stride's L below half the one before: medians of overlapping stencils
    of 150-600 points scatter by up to 45 %): noise to stride 2 at least, N = L1.  Neither (a curve sampled so sparsely that
    its differences do not grow: a few points a lobe): None, no noise claimed."""
    L1, L2, L4, L8 = L
    if L1 is None or L2 is None or L4 is None or not L1 > 0:
        return None
    if 1 / spread <= L2 / L1 <= spread and L4 >= L2 / 2 and (L8 is None or L8 >= L4 / 2):
        return L1
    if not (L1 < L2 < L4 and L4 - L2 >= 8 * (L2 - L1)):
        return None
    N = 0.0
    for _ in range(30):  # (a fixed point: the noise's share out of each stride's L, the growth re-read)
        c2 = min(1.0, ((L4 - N) / (L2 - N) / 64.0) ** (1 / 6))  # cos ωh at stride 2 (see above)
        g12 = 64.0 * ((1 + c2) / 2) ** 3  # (2 cos(ωh/2))⁶ from stride 1 to 2
        new = min(max(0.0, L1 - (L2 - N) / g12), 0.99 * L1)
        if abs(new - N) <= 1e-6 * L1:
            break
        N = new
    return new


def noise_sigma(q: np.ndarray, closed: bool) -> float:
    """The standard deviation σ of the data's noise (per coordinate), 0 where the data show none.

    From third differences at strides 1, 2, 4 and 8 (:func:`_stride_noise`), taken normal to the curve in
    each stencil's own frame (:func:`_third_differences`: exact samples of a curve, however unevenly spaced,
    are on it), whose squares' median is 0.4549 × 20 σ² for noise (Var Δ³ε = (1 + 9 + 9 + 1) σ², 0.4549
    the median of χ²₁).  Where those follow neither model (noise near the point spacing turns the
    stencils' chords, and the stencils left skew the medians), the lengths of the plain differences where
    they are flat (to stride 4, and a curve seen at stride 8 grows about 64× from 4: sparse samples whose
    differences happen to match at strides 1 and 2 do not): median 2 ln 2 × 20 σ² for isotropic noise
    (χ²₂).  Sparse samples whose differences follow neither model: 0.  Measured: 400 points of
    r = 1 + cos(9t)/3 with σ = 1e-4 give 1.2e-4, 800 points with σ = 2e-5 2.5e-5; exact samples (20-600
    points, evenly or 5-45 % unevenly spaced) 0 or below 1e-5 of the size; 191 of 192 noisy held-out
    curves of tests/test_fit_heldout.py (150 and 600 points, σ = 1e-4 and 1e-3 of the size) 0.85-1.35 σ."""
    p = np.asarray(q, float)
    strides = (1, 2, 4, 8)
    L = tuple(_third_differences(p, s, closed, True) for s in strides)
    n_ = _stride_noise(L, 2.0)
    if n_ is not None:
        return float(np.sqrt(n_ / (0.4549 * 20.0)))
    if L[0] is not None and L[1] is not None and L[1] > 2.0 * L[0]:
        return 0.0  # (the normal differences grow: a curve, its points' offsets along it not noise)
    L = tuple(_third_differences(p, s, closed, False) for s in strides)
    L1, L4, L8 = L[0], L[2], L[3]
    if (L1 is not None and L1 > 0 and _stride_noise(L, 1.25) == L1  # (flat; χ²₂: medians scatter less)
            and L4 - L1 <= max(0.2 * L1, 0.0 if L8 is None else (L8 - L1) / 32)):  # (a curve at stride 8 only)
        return float(np.sqrt(L[0] / (2 * np.log(2.0) * 20.0)))
    return 0.0


def _fair_step(g, q, qf, frame, tol, tol_f, key, gkey, closed, end_tangents, backend, passes, progress, ends=None,
               below=None):
    """The grown fit with fewer curvature extrema, still within tol, in the requested family
    (:func:`symspiral.core.fit_fair.fair_fit`), as a FitResult; None when it is already as fair as the
    patterns allow, or when no simpler pattern stays within tol (``below``: patterns of fewer extrema
    than that only)."""
    from .fit_fair import fair_fit

    if not _FAIR_STEP:
        return None
    floor = 4 if closed else 0
    m = len(qf)
    if (g.max_distance > tol_f or g.failed
            or g.extrema <= floor or g.state.n < 2 or g.state.n > 400 or (m >= 20 and len(g.idx) > m / 3)):
        return None  # (a fit through a third of the points: refused below where it follows the noise)
    try:
        out = fair_fit(g, qf, tol_f, key, gkey, closed, end_tangents, backend, ends, below=below)
    except (ConvergenceError, InputError, np.linalg.LinAlgError, ValueError):
        return None
    if out is None:
        return None
    state, spans, t, _ = out
    sp = _to_spline(state, frame, 0, 0.0)
    kappa = sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho, float)
    st = _make_state(tuple(sp.families), np.asarray(kappa, float), np.asarray(sp.ds, float),
                     np.asarray(sp.theta, float), np.asarray(sp.points, float), closed)
    spans, t = _project(st, st.u, q, spans, t, backend, sweeps=8)
    d = np.hypot(*(q - _evaluate(st, st.u, spans, t, backend=backend)["p"]).T)
    d = end_distances(st, q, d, backend)  # (the end points: to the nearest point of the curve)
    if d.max() > tol:
        return None
    info = {"pass": len(passes) + 1, "spans": int(st.n), "max_distance": float(d.max()),
            "rms_distance": float(np.sqrt(np.mean(d * d))), "action": "curvature extrema removed",
            "iterations": 0, "within_tol": True}
    passes.append(info)
    if progress is not None:
        progress(dict(info))
    res = FitResult(spline=sp, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                    n_spans=sp.n_spans, iterations=0, distances=d, passes=tuple(passes), closed=closed, tol=tol)
    return res if res.fairness["extrema"] < g.extrema else None


class _Run:
    """The refinement passes of one fit: insert knots until within tol, remove the ones not
    needed, and (``kind="auto"``) make log spirals of the spans that neither inflect nor run straight."""

    def __init__(self, q, tol, frame, end_tangents, bounds, backend, maxiter, turns, progress, closed,
                 end_points=None):
        self.q, self.tol, self.frame = q, tol, frame
        self.opts = dict(tol=tol, end_tangents=end_tangents, bounds=bounds, backend=backend, maxiter=maxiter,
                         turns=turns, end_points=end_points)
        self.backend, self.progress, self.closed = backend, progress, closed
        self.iterations, self.passes = 0, []
        self.fair = 0.0
        self.weights = None

    def optimise(self, state, spans, t, action, fair=None):
        u, spans, t, it = _optimise(state, self.q, spans, t, fair=self.fair if fair is None else fair,
                                    weights=self.weights, **self.opts)
        self.iterations += it
        state = _State(state.families, u, self.closed)
        _, _, d = _residuals(state, u, self.q, spans, t, False, self.backend)
        state.fit = (spans, t, d)
        info = {"pass": len(self.passes) + 1, "spans": state.n, "max_distance": float(d.max()) * self.frame.scale,
                "rms_distance": float(np.sqrt(np.mean(d * d))) * self.frame.scale, "action": action,
                "iterations": it, "within_tol": bool(float(d.max()) <= self.tol)}
        self.passes.append(info)
        if self.progress is not None:
            self.progress(dict(info))
        return state, float(d.max()) <= self.tol

    def refine(self, state, spans, t, cap):
        action = "start"
        m = len(self.q)
        while True:
            state, ok = self.optimise(state, spans, t, action)
            if not ok:
                state, ok = self.reweight(state)
            if ok:
                return state
            spans, t, d = state.fit
            per = np.full(state.n, -1.0)
            np.maximum.at(per, spans, d)
            over = np.flatnonzero(per > self.tol)
            room = len(over) if cap is None else cap - state.n
            if room <= 0 or 2 * state.n >= m:
                res = self.result(state)
                why = (f"with at most {cap} spans" if room <= 0 and cap is not None else
                       f"with {state.n} spans for {m} points: the points are too few or too noisy for this "
                       f"tol; exact points are interpolated (symspiral.interpolate)")
                raise ConvergenceError(
                    f"cannot fit within tol = {self.tol * self.frame.scale:g} {why}: the best largest distance "
                    f"reached is {res.max_distance:.3g} (allow more spans with max_spans, or a larger tol)", result=res)
            order = over[np.argsort(-per[over])][:room]
            where = []
            for i in order:
                sel = np.flatnonzero(spans == i)
                where.append(float(np.clip(t[sel[np.argmax(d[sel])]], 0.25, 0.75)))
            new = _split(state, order, where, self.backend)
            spans, t = _reassign(state, new, spans, t)
            state, action = new, f"split {len(order)} span(s)"

    def reweight(self, state, rounds: int = 3):
        """Lawson-like reweighting towards the smallest largest distance: a fit just over tol (at most
        1.5 tol) is tried again with the points over 0.7 tol weighted by (d / 0.7 tol)², cumulatively,
        before a span is split for a few outlying points (the weights stay for the later passes)."""
        best, ok = state, False
        for _ in range(rounds):
            d = best.fit[2]
            if d.max() > 1.5 * self.tol:
                break
            w = np.ones(len(d)) if self.weights is None else self.weights
            old = self.weights
            self.weights = w * np.maximum(1.0, d / (0.7 * self.tol)) ** 2
            try:
                trial, ok = self.optimise(best, *best.fit[:2], "reweighted towards the largest distances")
            except ConvergenceError:
                self.weights = old
                break
            if trial.fit[2].max() < best.fit[2].max():
                best = trial
            else:
                self.weights = old
            if ok:
                break
        return best, ok

    def remove(self, state):
        lo = 3 if self.closed else 1
        batch = max(1, state.n // 3)
        while batch >= 1 and state.n > lo and self.iterations < getattr(self, "budget", math.inf):
            spans, t, d = state.fit
            per = np.zeros(state.n)
            np.maximum.at(per, spans, d)
            # every inner knot is a candidate, those whose spans fit best first; a failed try halves the batch
            quiet = sorted(range(1, state.n), key=lambda j: max(per[j - 1], per[j]))
            picked: list = []
            for j in quiet:  # non-adjacent knots
                if all(abs(j - k) >= 2 for k in picked):
                    picked.append(j)
                if len(picked) >= min(batch, state.n - lo):
                    break
            if not picked:
                break
            new = _merge(state, picked)
            sp, tt = _reassign(state, new, spans, t)
            try:
                trial, ok = self.optimise(new, sp, tt, f"removed {len(picked)} knot(s)")
            except ConvergenceError:
                ok = False
            if ok:
                state = trial
            else:
                batch //= 2
        return state

    def fairing(self, state, steps=(1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)):
        """The fairest of a few fits within tol: a fairness term w Σ (κ_{i+1} − κ_i)²/L_i (∫κ'² ds of
        clothoid spans) joins the distances, its weight raised while the fit stays within tol."""
        m = len(self.q)
        for beta in steps:
            w = beta * m * self.tol**2
            try:
                trial, ok = self.optimise(state, *state.fit[:2], f"fairing, weight {beta:g}", fair=w)
            except ConvergenceError:
                break
            if not ok:
                break
            state, self.fair = trial, w
        return state

    def to_logspirals(self, state):
        from ..families import get_family

        k = state.curvature()
        ka, kb = k[:-1], k[1:]
        big = np.maximum(np.abs(ka), np.abs(kb))
        keep_sign = (ka * kb > 0) & (np.minimum(np.abs(ka), np.abs(kb)) > 0.05 * big)
        curv = ~state.radius_span
        change = keep_sign & curv
        if state.closed and change[0] != change[-1]:  # the closing knot's unknown is of one kind on both sides
            change[0] = change[-1] = False
        if not change.any():
            return state
        log = get_family("logspiral").key
        fams = tuple(log if c else f for c, f in zip(change, state.families))
        new = _make_state(fams, k, state.L().copy(), state.theta().copy(), state.xy().copy(), state.closed)
        spans, t, _ = state.fit
        try:
            trial, ok = self.optimise(new, spans, t, f"{int(change.sum())} span(s) made log spirals")
        except ConvergenceError:
            return state
        return trial if ok else state

    def result(self, state):
        spans, t, _ = state.fit
        return _result(state, self.frame, self.q, spans, t, self.iterations, self.passes, self.closed,
                       self.tol * self.frame.scale, self.backend)


def _result(state, frame, qf, spans, t, iterations, passes, closed, tol, backend):
    spans, t = _project(state, state.u, qf, spans, t, backend)
    _, _, r = _residuals(state, state.u, qf, spans, t, False, backend)
    cons_res = float(np.max(np.abs(_system(state, backend).evaluate(state.u)[0])))
    spline = _to_spline(state, frame, iterations, cons_res)
    d = np.abs(r) * frame.scale
    return FitResult(spline=spline, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                     n_spans=state.n, iterations=iterations, distances=d, passes=tuple(passes), closed=closed,
                     tol=tol)
