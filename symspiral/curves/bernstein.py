"""Bernstein forms on [0, 1]: exact coefficients of a sympy polynomial, and de Casteljau evaluation
(shared by the PH cubics and quintics and the geometry queries)."""

from __future__ import annotations

import numpy as np

__all__ = ["bernstein_coefficients", "bernstein_eval"]


def bernstein_coefficients(poly, t, degree: int) -> list:
    r"""Bernstein coefficients :math:`b_i` of a polynomial ``poly`` in ``t`` on [0, 1].

    With monomial coefficients :math:`a_j`, :math:`b_i = \sum_{j \le i} \binom{i}{j} \binom{n}{j}^{-1} a_j`.
    """
    import sympy as sp

    p = sp.Poly(sp.expand(poly), t)
    if p.degree() > degree:
        raise ValueError(f"polynomial of degree {p.degree()} has no degree-{degree} Bernstein form")
    a = [p.coeff_monomial(t**j) for j in range(degree + 1)]
    return [
        sp.expand(sum(sp.binomial(i, j) / sp.binomial(degree, j) * a[j] for j in range(i + 1)))
        for i in range(degree + 1)
    ]


def bernstein_eval(coeffs: np.ndarray, t) -> np.ndarray:
    """De Casteljau evaluation of Bernstein coefficients ``coeffs`` (shape (n+1, ...)) at ``t``."""
    t = np.asarray(t, dtype=float)
    b = [np.asarray(c, dtype=float) for c in coeffs]
    tt = t[..., None] if b[0].ndim == 1 else t
    while len(b) > 1:
        b = [(1 - tt) * b[i] + tt * b[i + 1] for i in range(len(b) - 1)]
    return b[0] * np.ones_like(tt)
