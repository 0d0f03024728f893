"""Log-spiral splines through points of an exact associated curve (involute, offset), refined until
the densely measured distance is within a tolerance (as the paper's Fig. 4 does)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import ConvergenceError, InputError
from symspiral.numeric.projection import project, safe_curvature, spline_evaluator

from .pieces import Singularity, _inside, join_splines
from .queries import GeometryQueries

# ---------------------------------------------------------------------------------- involute / offset
@dataclass(frozen=True, eq=False)
class SpiralApproximation(Spline):
    """A log-spiral spline approximating an associated curve, with how well it does.

    Attributes
    ----------
    tol : float
        The distance asked for.
    max_distance : float
        Largest distance between the approximation and the exact curve, measured densely both
        ways (each curve's samples projected onto the other).
    max_radius_deviation : float
        Largest |ρ_approx − ρ_exact| at the same samples (at the foot points).
    source_s : ndarray
        Arclength on the original spline at each knot of the approximation.
    """

    tol: float = 0.0
    max_distance: float = 0.0
    max_radius_deviation: float = 0.0
    source_s: np.ndarray = None


class _Associated(GeometryQueries):
    """Shared machinery of the exact curves of eqs. (15), (16), parametrized by the original's s."""

    spline: Spline
    what = "curve"

    # -- to be provided: _terms(s) -> (position, tangent angle, signed radius, speed)
    def _terms(self, s):  # pragma: no cover - abstract
        raise NotImplementedError

    def _base(self, s):
        s = np.asarray(s, float)
        sp = self.spline
        if hasattr(sp, "_eval"):  # one kernel pass for position, heading and radius
            x, y, th, rho = sp._eval(s)
            return np.stack([x, y], axis=-1), th, rho
        return sp.position(s), sp.tangent_angle(s), sp.radius(s)

    def state(self, s):
        """Position, tangent angle, signed radius and speed dσ/ds at ``s``, in one evaluation."""
        return self._terms(np.asarray(s, float))

    def curve_state(self, s):
        """Points, tangent angle, curvature and speed at original arclengths ``s``, in one evaluation."""
        p, th, r, v = self._terms(np.asarray(s, float))
        return p, th, safe_curvature(r), v

    def position(self, s) -> np.ndarray:
        """Points at original arclengths ``s``, shape ``s.shape + (2,)``."""
        return self._terms(s)[0]

    def tangent_angle(self, s) -> np.ndarray:
        """Tangent angle of the curve in its direction of motion as s increases."""
        return self._terms(s)[1]

    def radius(self, s) -> np.ndarray:
        """Signed radius of curvature (positive turning left)."""
        return self._terms(s)[2]

    def curvature(self, s) -> np.ndarray:
        return safe_curvature(self.radius(s))

    def speed(self, s) -> np.ndarray:
        """dσ/ds: the curve's own arclength per unit arclength of the original."""
        return self._terms(s)[3]

    @property
    def knots(self) -> np.ndarray:
        """Break points in s (the original's knots)."""
        return self.spline.s

    @property
    def domain(self) -> tuple:
        return 0.0, self.spline.length

    @functools.cached_property
    def length(self) -> float:
        """Arclength of the curve, ∫ speed ds by 24-point Gauss–Legendre on 8 pieces per span."""
        x, wts = np.polynomial.legendre.leggauss(24)
        total = 0.0
        for i in range(self.spline.n_spans):
            a, b = self.spline.s[i], self.spline.s[i + 1]
            edges = np.linspace(a, b, 9)
            mid = 0.5 * (edges[1:] + edges[:-1])[:, None]
            half = 0.5 * np.diff(edges)[:, None]
            u = np.minimum(mid + half * x, np.nextafter(b, a))
            total += float(np.sum(self.speed(u.ravel()).reshape(u.shape) * wts * half))
        return total

    # -- singularities
    def _sign_function(self, s):  # pragma: no cover - abstract
        raise NotImplementedError

    def _zeros(self):
        """Parameters s where ``_sign_function`` changes sign: within spans (bisection) and at knots."""
        sp = self.spline
        out = []
        t = np.linspace(0.0, 1.0, 65)
        prev_end = None
        for i in range(sp.n_spans):
            s = _inside(sp, i, t)
            f = self._sign_function(s)
            if prev_end is not None and np.sign(prev_end) * np.sign(f[0]) < 0:
                out.append((float(sp.s[i]), i))
            for j in np.flatnonzero(f == 0.0):
                out.append((float(s[j]), -1 if 0 < j < len(s) - 1 else (i if j == 0 else i + 1)))
            for j in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
                lo, hi = s[j], s[j + 1]
                flo = f[j]
                for _ in range(80):
                    mid = 0.5 * (lo + hi)
                    fm = float(self._sign_function(np.array([mid]))[0])
                    if np.sign(fm) == np.sign(flo):
                        lo, flo = mid, fm
                    else:
                        hi = mid
                    if hi - lo <= 4e-16 * max(1.0, abs(hi)):
                        break
                out.append((0.5 * (lo + hi), -1))
            prev_end = f[-1]
        uniq = []
        for s, kn in sorted(out):
            if not uniq or s - uniq[-1][0] > 1e-12 * max(1.0, sp.length):
                uniq.append((s, kn))
        return uniq

    @functools.cached_property
    def singularities(self) -> tuple:
        """Cusps (speed zero / tangent reversal) and self-intersections, in order of s."""
        cusps = [
            Singularity("cusp", s, tuple(map(float, self.position(np.array([s]))[0])), kn,
                        self._cusp_detail(s))
            for s, kn in self._zeros()
        ]
        return tuple(cusps) + tuple(self._gaps()) + tuple(self._self_intersections())

    def _gaps(self) -> list:
        """Where the curve jumps: none by default (an offset jumps at the original's corners)."""
        return []

    def _cusp_detail(self, s: float) -> str:  # pragma: no cover - overridden
        return f"the {self.what} has a cusp at s = {s:.6g}"

    def _self_intersections(self, per_span: int = 96):
        sp = self.spline
        t = np.arange(per_span) / per_span
        s = np.concatenate([sp.s[i] + t * sp.ds[i] for i in range(sp.n_spans)] + [[sp.length]])
        p = self.position(s)
        a, d = p[:-1], np.diff(p, axis=0)
        m = len(d)
        hits = []
        span = np.max(np.abs(p)) + 1.0
        for lo in range(0, m, 512):
            hi = min(m, lo + 512)
            A, D = a[lo:hi, None, :], d[lo:hi, None, :]
            B, E = a[None, :, :], d[None, :, :]
            den = D[..., 0] * E[..., 1] - D[..., 1] * E[..., 0]
            w = B - A
            with np.errstate(divide="ignore", invalid="ignore"):
                u = (w[..., 0] * E[..., 1] - w[..., 1] * E[..., 0]) / den
                v = (w[..., 0] * D[..., 1] - w[..., 1] * D[..., 0]) / den
            idx_i = np.arange(lo, hi)[:, None]
            idx_j = np.arange(m)[None, :]
            ok = (np.abs(den) > 1e-300) & (u >= 0) & (u < 1) & (v >= 0) & (v < 1) & (idx_j > idx_i + 1)
            if getattr(self, "closed", False):  # the last chord meets the first at the seam
                ok &= ~((idx_i == 0) & (idx_j == m - 1))
            for i, j in zip(*np.nonzero(ok)):
                gi = lo + i
                hits.append((gi, j, u[i, j]))
        out = []
        for gi, j, u in hits:
            s1 = float(s[gi] + u * (s[gi + 1] - s[gi]))
            s2 = float(s[j])
            if any(abs(s1 - x.s) < 1e-9 * span and abs(s2 - x.s2) < 1e-9 * span for x in out):
                continue
            pt = tuple(map(float, a[gi] + u * d[gi]))
            out.append(Singularity(
                "self-intersection", s1, pt, -1,
                f"the {self.what} crosses itself at ({pt[0]:.6g}, {pt[1]:.6g}), between s = {s1:.6g} "
                f"and s = {s2:.6g} of the original", s2,
            ))
        return out

    @property
    def cusps(self) -> tuple:
        return tuple(x for x in self.singularities if x.kind == "cusp")

    @property
    def regular(self) -> bool:
        """True when the curve has no cusp and does not cross itself."""
        return not self.singularities

    def check(self) -> None:
        """Raise :class:`InputError` describing the first singularity, if any."""
        if self.singularities:
            x = self.singularities[0]
            more = len(self.singularities) - 1
            raise InputError(x.detail + (f" (and {more} more singularities)" if more else ""))

    # -- approximation
    def _breaks(self) -> list:
        """Original knots where the curve's radius jumps (the approximation is G1 there)."""
        sp = self.spline
        out = []
        for i in range(1, sp.n_spans):
            before = float(self.radius(np.array([_inside(sp, i - 1, 1.0)]))[0])
            after = float(self.radius(np.array([sp.s[i]]))[0])
            if abs(before - after) > 1e-10 * max(abs(before), abs(after), 1e-300):
                out.append(float(sp.s[i]))
        return out

    def _rate_breaks(self) -> list:
        """Original knots where the curve's radius rate dρ/dσ may jump (kept as nodes of the fit)."""
        return []

    def approximate(self, tol: float = 1e-6, *, max_spans: int = 400, samples: int = 48,
                    coarsen: bool = True) -> SpiralApproximation:
        """A log-spiral spline within ``tol`` of this exact curve, with as few spans as found needed.

        Method: points of the exact curve at original arclengths S_0 < … < S_m, the exact tangents
        at both ends, solved as a G2 log-spiral spline (:func:`~symspiral.interpolate`, Kuroda et
        al. sec. 3); the distance to the exact curve is measured on ``samples`` points per span,
        both ways, by foot-point projection.  Spans over ``tol`` are split (at an original knot
        inside them if there is one, else at the middle) until all are within; then each inserted
        point is removed again if the spline stays within ``tol`` without it.  Where the exact
        curve's radius jumps (a double knot of the original, for offsets) the pieces are fitted
        apart and joined with a double knot (G1).  A closed curve gives a closed spline: one
        periodic G2 fit, or, with radius jumps, the pieces from the first jump round to it again
        (the spline then starts there; ``source_s`` runs past the length, modulo which it is the
        original's arclength).

        Parameters
        ----------
        tol : float
            Largest distance allowed, in the curve's length unit.
        max_spans : int
            Give up (InputError) beyond this many spans.
        samples : int
            Measurement points per span (each way).
        coarsen : bool
            Try to remove points after refining (fewer spans, more solves).

        Raises
        ------
        InputError
            The curve has a cusp or crosses itself (see :attr:`singularities`), ``tol`` is not
            positive, or ``max_spans`` would be exceeded.
        """
        if not (tol > 0 and np.isfinite(tol)):
            raise InputError(f"tol must be a positive number, not {tol!r}")
        self.check()
        lo, hi = self.domain
        breaks = self._breaks()
        closed = bool(getattr(self, "closed", False))
        edges = [lo] + breaks + [hi]
        if closed and breaks:  # a closed curve is fitted from its first break round to it again
            edges = breaks + [breaks[0] + (hi - lo)]
        parts, src, dmax, rmax = [], [], 0.0, 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            sp, S, d, r = _fit_piece(self, a, b, tol, max_spans, samples, coarsen, closed and not breaks)
            parts.append(sp)
            src.append(S if not src else S[1:])
            dmax, rmax = max(dmax, d), max(rmax, r)
        whole = join_splines(parts)
        points = whole.points
        if closed:  # a closed curve's approximation is a closed spline (G1 at the seam when it is a break)
            points = points.copy()
            points[-1] = points[0]
        return SpiralApproximation(
            points=points, rho=whole.rho, ds=whole.ds, theta=whole.theta,
            multiplicity=whole.multiplicity, families=whole.families, closed=closed,
            tol=float(tol), max_distance=float(dmax), max_radius_deviation=float(rmax),
            source_s=np.concatenate(src),
        )


def _measure(curve: _Associated, sp: Spline, S: np.ndarray, samples: int):
    """Per-span distances (n,) between ``sp`` and the exact curve on [S_j, S_j+1], and the radius
    deviation (n,), both measured on ``samples`` points per span each way."""
    n = sp.n_spans
    m = samples
    t = (np.arange(m + 1) / m)[None, :]
    # exact -> approximation
    s = S[:-1, None] + t * np.diff(S)[:, None]
    v = curve.speed(s.ravel()).reshape(s.shape)
    cum = np.concatenate([np.zeros((n, 1)), np.cumsum(0.5 * (v[:, 1:] + v[:, :-1]), axis=1)], axis=1)
    frac = cum / np.where(cum[:, -1:] > 0, cum[:, -1:], 1.0)
    tau0 = sp.s[:-1, None] + frac * sp.ds[:, None]
    pad = 0.25 * sp.ds[:, None] * np.ones_like(t)
    lo = np.clip(sp.s[:-1, None] - pad, 0.0, sp.length)
    hi = np.clip(sp.s[1:, None] + pad, 0.0, sp.length)
    q = curve.position(s.ravel())
    ev = spline_evaluator(sp)
    _, d1 = project(ev, q, tau0.ravel(), lo.ravel(), hi.ravel())
    d1 = d1.reshape(s.shape).max(axis=1)
    # approximation -> exact
    tau = sp.s[:-1, None] + t * sp.ds[:, None]
    s0 = np.empty_like(tau)
    for j in range(n):
        s0[j] = np.interp(t[0], frac[j], s[j])
    spad = 0.25 * np.diff(S)[:, None] * np.ones_like(t)
    slo = np.clip(S[:-1, None] - spad, S[0], S[-1])
    shi = np.clip(S[1:, None] + spad, S[0], S[-1])
    qa = sp.position(tau.ravel())
    sfoot, d2 = project(spline_evaluator(curve), qa, s0.ravel(), slo.ravel(), shi.ravel())
    d2 = d2.reshape(s.shape).max(axis=1)
    rdev = np.abs(sp.radius(tau.ravel()) - curve.radius(sfoot)).reshape(s.shape).max(axis=1)
    return np.maximum(d1, d2), rdev


def _solve_through(curve: _Associated, S: np.ndarray, periodic: bool = False):
    """The G2 log-spiral spline through the exact curve's points at S, exact end tangents (``periodic``:
    the closed G2 spline through them, S spanning the whole closed curve); or None."""
    from symspiral.core.solver import interpolate

    pts = curve.position(S)
    if periodic:
        try:
            return interpolate(pts[:-1], closed=True)
        except (InputError, ConvergenceError):
            return None
    a0 = float(curve.tangent_angle(np.array([S[0]]))[0])
    a1 = float(curve.tangent_angle(np.array([np.nextafter(S[-1], S[0])]))[0])
    try:
        return interpolate(pts, end_tangents=(a0, a1))
    except (InputError, ConvergenceError):
        return None


def _seed(curve: _Associated, a: float, b: float, fixed: Sequence[float]) -> np.ndarray:
    """Initial nodes on [a, b]: the fixed nodes, and more so that no span turns more than π/2."""
    nodes = [a]
    edges = [a] + [x for x in fixed if a < x < b] + [b]
    for lo, hi in zip(edges[:-1], edges[1:]):
        u = np.linspace(lo, hi, 129)
        u[-1] = np.nextafter(hi, lo)
        turn = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(np.unwrap(curve.tangent_angle(u)))))])
        m = max(1, int(np.ceil(turn[-1] / (0.5 * np.pi))))
        inner = np.interp(np.linspace(0.0, turn[-1], m + 1)[1:-1], turn, u) if m > 1 else []
        nodes.extend(inner)
        nodes.append(hi)
    return np.asarray(nodes, float)


def _remesh(S: np.ndarray, d: np.ndarray, fixed: Sequence[float], target: float, order: float = 4.0):
    """New nodes equidistributing the predicted error d_j (h'/h_j)^order = target between fixed nodes.

    A log-spiral G2 fit's distance error behaves like h^4 on smooth stretches (measured here: 1000×
    smaller tol takes about 5.6× more spans), so span j wants (d_j/target)^(1/4) spans.
    """
    need = np.maximum(d / target, 1e-300) ** (1.0 / order)
    out = [S[0]]
    edges = [S[0]] + [x for x in fixed if S[0] < x < S[-1]] + [S[-1]]
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (S[:-1] >= lo) & (S[1:] <= hi)
        xs = np.concatenate([[lo], S[1:][sel]])
        cum = np.concatenate([[0.0], np.cumsum(need[sel])])
        m = max(1, int(np.ceil(cum[-1] - 1e-9)))
        out.extend(np.interp(np.linspace(0.0, cum[-1], m + 1)[1:-1], cum, xs))
        out.append(hi)
    return np.asarray(out, float)


def _fit_piece(curve: _Associated, a: float, b: float, tol: float, max_spans: int, samples: int,
               coarsen: bool, periodic: bool = False):
    """Adaptive G2 fit on [a, b]: refine until within tol, then re-space the nodes for fewer spans
    (``periodic``: [a, b] is the whole of a closed curve, fitted by a closed spline)."""
    fixed = [x for x in curve._rate_breaks() if a < x < b]

    def solve(S):
        if periodic and len(S) < 4:  # a closed spline takes three points at least
            return None
        sp = _solve_through(curve, S, periodic)
        if sp is None:
            return None
        d, r = _measure(curve, sp, S, samples)
        return sp, d, r

    def too_many(S, d):
        if len(S) - 1 > max_spans:
            worst = float(np.max(d)) if d is not None else float("nan")
            raise InputError(
                f"the {curve.what} needs more than {max_spans} spans for tol = {tol:g} (reached "
                f"{worst:.3g} with fewer); raise tol or max_spans"
            )

    S = _seed(curve, a, b, fixed)
    best = None
    for _ in range(60):
        got = solve(S)
        if got is None:  # no spiral through these points: split every span
            S = np.sort(np.concatenate([S, 0.5 * (S[1:] + S[:-1])]))
            too_many(S, None)
            continue
        sp, d, r = got
        bad = d > tol
        if not bad.any():
            best = (sp, S, d, r)
            break
        new = []
        for j in np.flatnonzero(bad):
            m = max(2, int(np.ceil((d[j] / (0.5 * tol)) ** 0.25)))
            new.extend(S[j] + (S[j + 1] - S[j]) * np.arange(1, m) / m)
        S = np.sort(np.concatenate([S, new]))
        too_many(S, d)
    if best is None:
        raise InputError(f"the {curve.what} could not be fitted within tol = {tol:g}")
    if coarsen and len(best[1]) > 2:
        sp, S, d, r = best
        for target in (0.8, 0.6, 0.4):
            T = _remesh(S, d, fixed, target * tol)
            if len(T) >= len(best[1]):
                continue
            got = solve(T)
            if got is not None and np.all(got[1] <= tol):
                best = (got[0], T, got[1], got[2])
                break
    sp, S, d, r = best
    return sp, S, float(np.max(d)), float(np.max(r))
