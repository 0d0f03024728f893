"""Dense distance measurement between two nearby planar curves (private helpers).

Both :mod:`symspiral.curves.associated` (log-spiral approximations of involutes and offsets) and
:mod:`symspiral.export.rational` (Bézier approximations) report the largest distance between a curve and
its approximant, measured densely.  Each sample point ``q`` of one curve is projected onto the
other curve ``c(u)`` by Newton's method on the foot-point condition

.. math::  f(u) = (q - c(u)) \\cdot c'(u) = 0,

written with the tangent angle θ, the signed curvature κ and the speed v = |c'| of the target:
``Δu = (q − c)·T / (v (1 − κ (q − c)·N))``.  The curves are close (within the tolerance asked), so
a start from the proportional parameter converges in a few steps.
"""

from __future__ import annotations

from typing import Callable, Tuple

import numpy as np

__all__ = ["project", "spline_evaluator", "safe_curvature"]

#: an evaluator maps parameters u (m,) to (points (m, 2), tangent angle (m,), curvature (m,), speed (m,))
Evaluator = Callable[[np.ndarray], Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def safe_curvature(radius: np.ndarray) -> np.ndarray:
    """Curvature 1/ρ with ρ = ±∞ (a straight line) giving 0."""
    radius = np.asarray(radius, float)
    with np.errstate(divide="ignore"):
        return np.where(np.isinf(radius), 0.0, 1.0 / radius)


def spline_evaluator(spline) -> Evaluator:
    """Evaluator of a :class:`~symspiral.core.spline.Spline` (unit speed), of an associated curve (its
    ``state(u)``: position, tangent angle, radius, speed), or of anything with ``position``,
    ``tangent_angle``, ``radius`` (unit speed assumed)."""
    state = getattr(spline, "state", None)
    if state is not None:  # associated curves: everything from one evaluation
        def ev_state(u):
            p, th, r, v = state(np.asarray(u, float))
            return p, th, safe_curvature(r), v

        return ev_state
    fast = getattr(spline, "_eval", None)  # Spline: position, heading, radius in one kernel pass
    if fast is not None:
        def ev_spline(u):
            x, y, th, r = fast(np.asarray(u, float))
            return np.stack([x, y], axis=-1), th, safe_curvature(r), np.ones_like(th)

        return ev_spline

    def ev(u):
        u = np.asarray(u, float)
        return spline.position(u), spline.tangent_angle(u), safe_curvature(spline.radius(u)), np.ones_like(u)

    return ev


def project(evaluate: Evaluator, q: np.ndarray, u0: np.ndarray, lo, hi, iterations: int = 6):
    """Foot points of ``q`` (m, 2) on a curve: parameters (m,) and distances (m,).

    ``lo``/``hi`` (scalars or (m,) arrays) bound the parameter, so a sample near an end of one curve
    is not projected onto a far part of the other.
    """
    q = np.asarray(q, float)
    u = np.clip(np.asarray(u0, float).copy(), lo, hi)
    for _ in range(iterations):
        p, th, k, v = evaluate(u)
        d = q - p
        c, s = np.cos(th), np.sin(th)
        dt = d[:, 0] * c + d[:, 1] * s
        dn = -d[:, 0] * s + d[:, 1] * c
        den = v * (1.0 - k * dn)
        den = np.where(np.abs(den) < 1e-300, 1e-300, den)
        step = dt / den
        u = np.clip(u + step, lo, hi)
        if np.all(np.abs(step) <= 1e-13 * (1.0 + np.abs(u))):
            break
    p = evaluate(u)[0]
    return u, np.hypot(*(q - p).T)
