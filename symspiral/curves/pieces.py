"""Pieces of splines for the associated curves: span ends, frames, sub-splines and joins, and the
singular knots (cusps, corners) an evolute can have (Kuroda et al. 1998, sec. 5)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import InputError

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
    """Spans ``i0 … i1−1`` of ``spline`` as an open spline of their own (end heading re-evaluated;
    corners, double knots and straight spans inside kept)."""
    from .geometry import _Spans

    if not 0 <= i0 < i1 <= spline.n_spans:
        raise InputError(f"no spans {i0}..{i1 - 1}: the spline has spans 0..{spline.n_spans - 1}")
    out = _Spans.of(spline).take(i0, i1)
    out.p = out.p.copy()
    out.p[-1] = spline.position(_inside(spline, i1 - 1, 1.0))
    return out.spline(spline)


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
