r"""Associated curves of a spiral spline: evolute, involute, offset (Kuroda et al. 1998, sec. 5).

Notation: the spline r(s) has unit tangent T = (cos θ, sin θ), unit normal N = (−sin θ, cos θ)
(to the left), signed radius of curvature ρ (positive turning left) and dθ/ds = 1/ρ; on span i of a
log-spiral spline ρ is linear, with rate k_i = Δρ_i / Δs_i.

Evolute, eq. (14)
    r_E(s) = r(s) + ρ(s) N(s).  Differentiating, r_E' = ρ' N: the evolute moves along ±N with
    speed |ρ'|, so its arclength is σ = ∫|ρ'| ds (Σ|Δρ_i| over a log-spiral spline).  Its
    tangent angle is θ + sgn(k) π/2 and its signed radius of curvature is
    ρ_E = ρ |k|, hence dρ_E/dσ = k: each segment's evolute is again a log spiral (a rotated and
    scaled copy), with the **same radius change rate** as the original segment.  It is built
    exactly by :func:`evolute`.

Involute, eq. (15)
    r_I(s) = r(s) + (c − s) T(s),   r_I' = ((c − s)/ρ) N,
    so the speed is |c − s|/|ρ|, the tangent angle θ + sgn((c − s)/ρ) π/2 and the signed radius
    ρ_I = sgn(ρ) |c − s|.  The involute has a cusp where c = s (the string is fully unwound).
    On a log-spiral span (c − s)/ρ is constant iff c = −ρ_0 Δs_0/Δρ_0 (for the first span): then
    the involute's first segment is an exact log spiral with rate Δρ_0/Δs_0 (see ``c="eq18"``).

Offset, eq. (16)
    r_O(s) = r(s) + w N(s),   r_O' = (1 − w/ρ) T,
    so the speed is |1 − w/ρ|, the tangent flips where ρ = w (a cusp: the offset passed the centre
    of curvature) and the signed radius is ρ_O = sgn(ρ) |ρ − w|.  Its arclength is
    Σ(Δs_i − w Δθ_i) while it stays regular.

The involute and the offset of a log-spiral spline are not log-spiral splines (their radius is
linear in the *original's* arclength, not in their own), so :class:`Involute` and :class:`Offset`
evaluate eqs. (15), (16) exactly, and ``.approximate(tol)`` fits a curvature-continuous log-spiral
spline through points of the exact curve (as the paper's Fig. 4 does), refining until the densely
measured distance is within ``tol``.

What a :class:`~symspiral.spline.Spline` can represent, and the choice made for the evolute
--------------------------------------------------------------------------------------------
A ``Spline`` is connected, and every span starts at ``points[i]`` with heading ``theta[i]``.  The
evolute of a G2 log-spiral spline is connected and exact as such a spline, with two kinds of
singular knot where its tangent direction jumps:

* **cusp** — the radius has an extremum at a knot (k changes sign): the evolute reverses
  (heading jump ±π, the paper's "cusp of the first kind", Fig. 3);
* **corner** — a span is a circular arc (Δρ = 0): its evolute is a single point, the span is
  dropped and the evolute turns there by the arc's turning angle.

:func:`evolute` returns an :class:`Evolute`, a ``Spline`` subclass: its knots are double (G1, the
radius jumps) where the rate k jumps, ``theta[i]`` is the heading *leaving* knot i (at a cusp
or corner the arriving heading differs, by ±π at a cusp), and ``evolute.singularities`` lists the
cusps and corners; ``evolute.branches`` gives the G1 pieces between them as ordinary splines.
Where the *original* radius jumps (a double knot of a G1 spline) the centre of curvature jumps and
the evolute is disconnected: :func:`evolute` then raises, naming the knot, and
:func:`evolute_components` returns one :class:`Evolute` per connected component.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Sequence, Union

import numpy as np

from ._projection import project, safe_curvature, spline_evaluator
from .errors import ConvergenceError, InputError
from .spline import Spline

__all__ = [
    "Singularity",
    "Evolute",
    "evolute",
    "evolute_components",
    "Involute",
    "Offset",
    "SpiralApproximation",
    "involute",
    "offset",
    "offset_via_evolute",
    "eq18_constant",
]

_HALF_PI = 0.5 * np.pi


# ---------------------------------------------------------------------------------- helpers
def _inside(spline: Spline, i: int, t) -> np.ndarray:
    """Arclengths at fractions ``t`` of span ``i`` that evaluate on span i itself (t = 1 included)."""
    s0, s1 = spline.s[i], spline.s[i + 1]
    s = s0 + np.asarray(t, float) * spline.ds[i]
    return np.minimum(s, np.nextafter(s1, s0))


def _span_ends(spline: Spline):
    """Start and end state of every span, each (points (n, 2), heading (n,), radius (n,))."""
    s0 = spline.s[:-1].copy()
    s1 = np.array([_inside(spline, i, 1.0) for i in range(spline.n_spans)], float)
    out = []
    for s in (s0, s1):
        out.append((spline.position(s), spline.tangent_angle(s), spline.radius(s)))
    return out


def _normal(theta) -> np.ndarray:
    theta = np.asarray(theta, float)
    return np.stack([-np.sin(theta), np.cos(theta)], axis=-1)


def _tangent(theta) -> np.ndarray:
    theta = np.asarray(theta, float)
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def _scale(spline: Spline) -> float:
    return float(max(np.max(np.abs(spline.points)), np.max(np.abs(spline.rho)), spline.length, 1e-300))


def sub_spline(spline: Spline, i0: int, i1: int) -> Spline:
    """Spans ``i0 … i1−1`` of ``spline`` as a spline of their own (end heading re-evaluated)."""
    if not 0 <= i0 < i1 <= spline.n_spans:
        raise InputError(f"no spans {i0}..{i1 - 1}: the spline has spans 0..{spline.n_spans - 1}")
    k = spline.layout.k
    theta = spline.theta[i0 : i1 + 1].copy()
    theta[-1] = float(spline.tangent_angle(_inside(spline, i1 - 1, 1.0)))
    pts = spline.points[i0 : i1 + 1].copy()
    pts[-1] = spline.position(_inside(spline, i1 - 1, 1.0))
    mult = (1,) + tuple(spline.multiplicity[i0 + 1 : i1]) + (1,)
    return Spline(
        points=pts,
        rho=spline.rho[k[i0] : k[i1 - 1] + 2].copy(),
        ds=spline.ds[i0:i1].copy(),
        theta=theta,
        multiplicity=mult,
        families=tuple(spline.families[i0:i1]),
    )


def join_splines(parts: Sequence[Spline]) -> Spline:
    """Concatenate splines end to start into one, with a double knot (G1) at each join.

    Each part's headings are shifted by a multiple of 2π to continue the previous part's.
    """
    parts = list(parts)
    if len(parts) == 1:
        return parts[0]
    pts, rho, ds, theta, mult, fams = [], [], [], [], [], []
    for j, p in enumerate(parts):
        th = np.asarray(p.theta, float)
        if j:
            th = th + 2 * np.pi * np.round((theta[-1] - th[0]) / (2 * np.pi))
            pts.append(p.points[1:])
            theta.extend(th[1:])
            mult[-1] = 2
            mult.extend(p.multiplicity[1:])
        else:
            pts.append(p.points)
            theta.extend(th)
            mult.extend(p.multiplicity)
        rho.append(p.rho)
        ds.append(p.ds)
        fams.extend(p.families)
    return Spline(
        points=np.concatenate(pts),
        rho=np.concatenate(rho),
        ds=np.concatenate(ds),
        theta=np.asarray(theta),
        multiplicity=tuple(int(m) for m in mult),
        families=tuple(fams),
    )


def _require_logspiral(spline: Spline, what: str) -> None:
    bad = [i for i, f in enumerate(spline.families) if f != "logspiral"]
    if bad:
        raise InputError(
            f"the {what} is built exactly only from log-spiral spans; span {bad[0]} is "
            f"{spline.families[bad[0]]!r} (its {what} is not a log spiral)"
        )


@dataclass(frozen=True)
class Singularity:
    """A point where an associated curve is not regular.

    Attributes
    ----------
    kind : str
        ``"cusp"`` (the tangent reverses), ``"corner"`` (the evolute of a circular arc: the tangent
        turns by the arc's angle at one point), ``"gap"`` (the evolute jumps: the original radius
        jumps at a double knot) or ``"self-intersection"``.
    s : float
        Arclength on the original spline (for a self-intersection: the first of the two).
    point : tuple of float
        Where it is.
    knot : int
        Index of the original's point when the singularity sits at a knot, else −1.
    detail : str
        A sentence a person can act on.
    s2 : float
        Second arclength of a self-intersection (NaN otherwise).
    """

    kind: str
    s: float
    point: tuple
    knot: int = -1
    detail: str = ""
    s2: float = float("nan")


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
        """Original arclength at evolute arclength σ (the start of a circular span at a corner)."""
        return np.interp(np.asarray(sigma, float), self.s, self.source_s)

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
    with a radius jump, eqs. (4)–(5)); elsewhere see :func:`evolute`.
    """
    _require_logspiral(spline, "evolute")
    gaps = _gaps(spline, rtol)[0]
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
        A :class:`Spline` with its :attr:`~Evolute.singularities` (cusps, corners).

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
            f"jumps at that double knot); use evolute_components(spline) for its pieces"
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
            f"every span is a circular arc: the evolute is the single point ({c[0]:.6g}, {c[1]:.6g})"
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

    sigma_knots = np.concatenate([[0.0], np.cumsum(np.where(flat, 0.0, np.abs(drho)))])
    source_s = np.concatenate([orig_s[keep], [orig_s[keep[-1] + 1]]])
    return Evolute(
        points=pts,
        rho=np.asarray(rho, float),
        ds=length_e,
        theta=theta,
        multiplicity=tuple(mult),
        families=("logspiral",) * len(keep),
        singularities=tuple(sing),
        source_s=source_s,
        source_sigma=sigma_knots,
        original_s=orig_s.copy(),
    )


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


class _Associated:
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

    # -- geometry (symspiral.geometry)
    def derivative(self, s, order: int = 1) -> np.ndarray:
        """d^order position / ds^order (orders 1–3): :func:`symspiral.geometry.derivative`."""
        from .geometry import derivative

        return derivative(self, s, order)

    def project(self, q, **options):
        """Global nearest point(s) to ``q``: ``(s, distance)``, :func:`symspiral.geometry.project`."""
        from .geometry import project

        return project(self, q, **options)

    def bounding_box(self, **options) -> tuple:
        """``(xmin, ymin, xmax, ymax)``, exact: :func:`symspiral.geometry.bounding_box`."""
        from .geometry import bounding_box

        return bounding_box(self, **options)

    def intersections(self, other, **options):
        """Meetings with another curve or a line: :func:`symspiral.geometry.intersections`."""
        from .geometry import intersections

        return intersections(self, other, **options)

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
        return tuple(cusps) + tuple(self._self_intersections())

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
        apart and joined with a double knot (G1).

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
        edges = [lo] + self._breaks() + [hi]
        parts, src, dmax, rmax = [], [], 0.0, 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            sp, S, d, r = _fit_piece(self, a, b, tol, max_spans, samples, coarsen)
            parts.append(sp)
            src.append(S if not src else S[1:])
            dmax, rmax = max(dmax, d), max(rmax, r)
        whole = join_splines(parts)
        return SpiralApproximation(
            points=whole.points, rho=whole.rho, ds=whole.ds, theta=whole.theta,
            multiplicity=whole.multiplicity, families=whole.families,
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


def _solve_through(curve: _Associated, S: np.ndarray):
    """The G2 log-spiral spline through the exact curve's points at S, exact end tangents; or None."""
    from .core.solve import interpolate

    pts = curve.position(S)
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
               coarsen: bool):
    """Adaptive G2 fit on [a, b]: refine until within tol, then re-space the nodes for fewer spans."""
    fixed = [x for x in curve._rate_breaks() if a < x < b]

    def solve(S):
        sp = _solve_through(curve, S)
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


def eq18_constant(spline: Spline) -> float:
    r"""The involute constant for which the first involute segment is an exact log spiral.

    With ρ = ρ_0 + k s on the first span (k = Δρ_0/Δs_0), eq. (15) gives r_I' = ((c − s)/ρ) N, and
    (c − s)/ρ is constant iff c = −ρ_0/k = −Δs_0 ρ_0/Δρ_0.  Its magnitude is the involute's radius
    at s = 0, ρ*_0 = Δs_0 ρ_0/Δρ_0 of eq. (18).  The paper prints c = +Δs_0 ρ_0/Δρ_0, which
    belongs to the involute written r − (c + s) T (eq. (15) with c → −c; the offsets of eq. (17)
    also read that way); we keep eq. (15) as printed and return the sign that makes the
    segment a spiral.

    Raises
    ------
    InputError
        The first span is a circular arc (Δρ_0 = 0): no involute of it is a log spiral.
    """
    ra, rb = spline.span_radii()
    d = float(rb[0] - ra[0])
    if abs(d) <= 1e-14 * max(abs(float(ra[0])), 1e-300):
        raise InputError("the first span is a circular arc (Δρ_0 = 0): eq. (18) has no finite c")
    return -float(spline.ds[0]) * float(ra[0]) / d


@dataclass(frozen=True, eq=False)
class Involute(_Associated):
    r"""The involute of eq. (15), exact: r_I(s) = r(s) + (c − s) T(s).

    Position, tangent angle θ + sgn((c − s)/ρ) π/2, signed radius sgn(ρ)|c − s| and speed
    |c − s|/|ρ| as functions of the original's arclength s.  Works on any spline (any family);
    ``c="eq18"`` picks :func:`eq18_constant`.

    Attributes
    ----------
    spline : Spline
    c : float
        The constant of eq. (15) (the length of string unwound at s = 0).
    """

    spline: Spline
    c: float
    what = "involute"

    def _terms(self, s):
        s = np.asarray(s, float)
        p, th, rho = self._base(s)
        arm = self.c - s
        g = arm / rho
        pos = p + arm[..., None] * _tangent(th)
        head = th + np.where(g >= 0, _HALF_PI, -_HALF_PI)
        rad = np.sign(rho) * np.abs(arm)
        return pos, head, rad, np.abs(g)

    def _sign_function(self, s):
        _, _, rho = self._base(s)
        return (self.c - np.asarray(s, float)) * np.sign(rho)

    def _cusp_detail(self, s: float) -> str:
        if abs(s - self.c) <= 1e-9 * max(1.0, abs(self.c)):
            return (f"the involute has a cusp at s = {s:.6g} where the unwound string c - s vanishes "
                    f"(c = {self.c:.6g} lies on the curve, 0 <= c <= {self.spline.length:.6g}); choose c "
                    f"outside [0, length]")
        return f"the involute has a cusp at s = {s:.6g} (the curve inflects there)"


@dataclass(frozen=True, eq=False)
class Offset(_Associated):
    r"""The offset of eq. (16), exact: r_O(s) = r(s) + w N(s) (w > 0 to the left).

    Tangent angle θ (θ + π where w/ρ > 1), signed radius sgn(ρ)|ρ − w|, speed |1 − w/ρ|.
    Where ρ(s) = w the offset passes the centre of curvature: a cusp, reported in
    :attr:`singularities` with any self-intersections; :meth:`approximate` refuses such offsets.

    Attributes
    ----------
    spline : Spline
    w : float
        Signed distance, positive towards the left normal N (the centre side of a left turn).
    """

    spline: Spline
    w: float
    what = "offset"

    def _terms(self, s):
        s = np.asarray(s, float)
        p, th, rho = self._base(s)
        h = 1.0 - self.w * safe_curvature(rho)
        pos = p + self.w * _normal(th)
        head = th + np.where(h >= 0, 0.0, np.pi)
        rad = np.sign(rho) * np.abs(rho - self.w)
        return pos, head, rad, np.abs(h)

    def _sign_function(self, s):
        _, _, rho = self._base(s)
        return 1.0 - self.w * safe_curvature(rho)

    def _rate_breaks(self) -> list:
        # dρ_O/dσ = ρ'/(1 − w/ρ) jumps with ρ' at every knot the original's rate jumps
        sp = self.spline
        if sp.n_spans < 2:
            return []
        ra, rb = sp.span_radii()
        k = (rb - ra) / sp.ds
        jump = np.abs(np.diff(k)) > 1e-10 + 1e-9 * np.maximum(np.abs(k[1:]), np.abs(k[:-1]))
        return [float(x) for x in sp.s[1:-1][jump]]

    def _cusp_detail(self, s: float) -> str:
        r = float(self.spline.radius(np.array([s]))[0])
        return (f"the offset w = {self.w:.6g} passes the centre of curvature at s = {s:.6g} (radius "
                f"{r:.6g} there): it has a cusp; use |w| below the smallest radius on that side")


def involute(spline: Spline, c: Union[float, str] = "eq18") -> Involute:
    """The exact involute of eq. (15) (``c="eq18"``: :func:`eq18_constant`)."""
    if isinstance(c, str):
        if c != "eq18":
            raise InputError(f"c must be a number or 'eq18', not {c!r}")
        c = eq18_constant(spline)
    c = float(c)
    if not np.isfinite(c):
        raise InputError(f"c must be finite, not {c!r}")
    return Involute(spline, c)


def offset(spline: Spline, w: float) -> Offset:
    """The exact offset of eq. (16) at signed distance ``w`` (positive to the left)."""
    w = float(w)
    if not np.isfinite(w):
        raise InputError(f"w must be finite, not {w!r}")
    return Offset(spline, w)


def offset_via_evolute(spline: Spline, w: float, s) -> np.ndarray:
    r"""The offset at distance ``w`` drawn as an involute of the evolute (the paper's Fig. 4).

    On each G1 branch b of the evolute (between cusps), whose tangent is sgn(k_b) N, eq. (15)
    applied to the evolute spline, r_E(σ) + (c_b − σ) T_E(σ), equals r + ((c_b − σ) sgn(k_b) + ρ) N;
    that is the offset r + w N for c_b = σ + sgn(k_b)(w − ρ), which is constant along the branch
    (dσ = |k| ds, dρ = k ds).  At a cusp the string switches branch (c_b changes), so the drawn
    involute stays the one offset.  Over a circular span the evolute is one point and the string
    pivots about it.

    Parameters
    ----------
    spline : Spline
        Log-spiral spline with a connected evolute.
    w : float
        Offset distance (positive to the left).
    s : array_like
        Original arclengths.

    Returns
    -------
    ndarray, shape s.shape + (2,)
    """
    ev = evolute(spline)
    s = np.asarray(s, float)
    sig = ev.sigma(s)
    th = spline.tangent_angle(s)
    rho = spline.radius(s)
    ra, rb = spline.span_radii()
    i = np.clip(np.searchsorted(spline.s, s, side="right") - 1, 0, spline.n_spans - 1)
    k = (rb - ra)[i] / spline.ds[i]
    flat = np.abs(rb - ra)[i] <= 1e-12 * float(np.max(np.abs(spline.rho)))
    sgn = np.where(k >= 0, 1.0, -1.0)
    c_b = sig + sgn * (w - rho)  # constant along each branch (checked by the tests)
    # evaluate on the evolute spline itself, inside the right span of it
    j = np.clip(np.searchsorted(ev.source_s, s, side="right") - 1, 0, ev.n_spans - 1)
    sig_eval = np.clip(sig, ev.s[j], np.nextafter(ev.s[j + 1], ev.s[j]))
    E = ev.position(sig_eval)
    TE = _tangent(ev.tangent_angle(sig_eval))
    out = E + (c_b - sig)[..., None] * TE
    if np.any(flat):
        out[flat] = E[flat] + (w - rho[flat])[:, None] * _normal(th[flat])
    return out
