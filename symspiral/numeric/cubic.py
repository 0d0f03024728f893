"""The parametric cubic C² interpolant with chord-length parameter, and initial values from it.

Kuroda et al. (1998, sec. 3.2) start Newton from the tangent angles, radii of curvature and span
arclengths of the conventional cubic C² interpolant (their Fig. 2(a)).  End conditions here:

* no end tangents given: *not-a-knot* (the third derivative is continuous at the second and the
  last-but-one point), so the end curvature is that of the data near the ends and finite — the
  natural end condition would force zero curvature, an infinite end radius, which a log spiral
  cannot take; with three points not-a-knot gives the parabola through them;
* end tangents given: *clamped*, the first derivative at each end the unit tangent (the
  chord-length parameter is close to arclength, so unit speed matches it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["CubicInterpolant", "cubic_interpolant"]



@lru_cache(maxsize=1)
def _gauss_legendre_10() -> tuple:
    """numpy's 10-point Gauss–Legendre rule, made at first use (``np.polynomial`` costs ~4 ms to import,
    which every fresh process's first solve paid although the compiled solve never calls this)."""
    return np.polynomial.legendre.leggauss(10)


@dataclass(frozen=True)
class CubicInterpolant:
    """Parametric cubic C² spline through ``points`` (``(n+1, 2)``), chord-length parameter ``u``.

    Attributes
    ----------
    u : ndarray, shape (n+1,)
        Knot parameters (cumulative chord length).
    spline : scipy.interpolate.CubicSpline
        Vector-valued spline ``u -> (x, y)``.
    """

    u: np.ndarray
    spline: object  # scipy.interpolate.CubicSpline

    def position(self, u):
        """Points at parameters ``u``, shape ``u.shape + (2,)``."""
        return self.spline(u)

    def curvature(self, u):
        """Signed curvature (x'y'' − y'x'')/|r'|³, positive turning left."""
        d1, d2 = self.spline(u, 1), self.spline(u, 2)
        cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        return cross / np.hypot(d1[..., 0], d1[..., 1]) ** 3

    def radius(self, u):
        """Signed radius of curvature 1/κ (inf where κ = 0)."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.curvature(u)

    def span_lengths(self, u=None):
        """Arclength between consecutive parameters ``u`` (default: the knots), 10-point Gauss–Legendre."""
        u = self.u if u is None else np.asarray(u, float)
        a, b = u[:-1, None], u[1:, None]
        gl_x, gl_w = _gauss_legendre_10()
        q = 0.5 * (b - a) * gl_x + 0.5 * (a + b)
        d1 = self.spline(q, 1)
        return 0.5 * (b[:, 0] - a[:, 0]) * (np.hypot(d1[..., 0], d1[..., 1]) @ gl_w)

    def tangent_angles(self, u=None, samples_per_span: int = 16):
        """Tangent angle at parameters ``u`` (default: the knots), unwrapped by dense sampling."""
        u = self.u if u is None else np.asarray(u, float)
        n = len(u) - 1
        frac = np.arange(samples_per_span) / samples_per_span
        uu = np.concatenate([(u[:-1, None] + frac * np.diff(u)[:, None]).ravel(), u[-1:]])
        d1 = self.spline(uu, 1)
        ang = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
        return ang[:: samples_per_span][: n + 1]

    @property
    def length(self) -> float:
        return float(self.span_lengths().sum())


def cubic_interpolant(points, end_tangents=None) -> CubicInterpolant:
    """The cubic C² interpolant of ``points`` (not-a-knot, or clamped to two end tangent angles).

    Parameters
    ----------
    points : array_like, shape (n+1, 2)
    end_tangents : (float, float), optional
        Tangent angles (radians) at the first and last point.

    Examples
    --------
    >>> c = cubic_interpolant([[1, 0], [0, 1], [-1, 0]])   # y = 1 - x², curvature 2 at its vertex
    >>> round(float(c.curvature(c.u[1])), 6)
    2.0
    """
    from scipy.interpolate import CubicSpline  # imported here: the compiled solve never needs it

    p = np.asarray(points, dtype=float)
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    if end_tangents is not None:
        a0, a1 = end_tangents
        bc = ((1, np.array([np.cos(a0), np.sin(a0)])), (1, np.array([np.cos(a1), np.sin(a1)])))
    elif len(p) >= 3:
        bc = "not-a-knot"
    else:
        bc = "not-a-knot"  # two points: the straight line
    return CubicInterpolant(u=u, spline=CubicSpline(u, p, bc_type=bc, axis=0))
