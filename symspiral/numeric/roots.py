"""Root finding on arrays: the inverse of an increasing function on [0, 1] (no sympy)."""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["invert_increasing"]


def invert_increasing(f: Callable, df: Callable, y, t0, *, tol: float = 1e-14, max_iter: int = 60) -> np.ndarray:
    """``t`` in [0, 1] with ``f(t) = y``, elementwise, for ``f`` increasing with derivative ``df``.

    Safeguarded Newton: a step leaving the bracket [lo, hi] that the signs of ``f(t) − y`` keep (or a
    non-finite one, where ``df`` vanishes) is replaced by bisection; stops at ``max |Δt| <= tol``.
    """
    y = np.asarray(y, dtype=float)
    lo, hi = np.zeros_like(y), np.ones_like(y)
    t = np.asarray(t0, dtype=float)
    for _ in range(max_iter):
        r = f(t) - y
        lo = np.where(r < 0, t, lo)
        hi = np.where(r >= 0, t, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - r / df(t)
        tn = np.where((tn > lo) & (tn < hi), tn, 0.5 * (lo + hi))
        done = np.max(np.abs(tn - t)) <= tol
        t = tn
        if done:
            break
    return t
