"""The paper's reduced formulation: tangent angles θ_1 … θ_n eliminated through eq. (10).

Kuroda et al. (1998, end of sec. 3.1) note that θ_{i+1} = θ_i + φ_i(ρ, Δs) can be substituted
span by span, leaving unknowns (ρ_0…ρ_{k_n}, Δs_0…Δs_{n−1}, θ_0) and the interpolation equations
alone — fewer equations, but θ_i depends on every span before it, so the Jacobian is dense and
"the remaining equations are complicated", which made their program about 9× slower.  This module
builds that system from the same derived kernels, so the comparison is like for like: the full
system is evaluated at u = T(v), its tangent rows (identically zero) dropped, and the chain rule
J_red = J_full[rows] · ∂T/∂v applied with ∂θ_i/∂v = e_θ0 + Σ_{j<i} ∂φ_j/∂v.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from .system import System

__all__ = ["ReducedSystem"]


class ReducedSystem:
    """θ-eliminated view of a :class:`~symspiral.core.system.System` (dense Jacobian, O(n²))."""

    def __init__(self, system: System):
        self.full = system
        lay = system.layout
        self.layout = lay
        self.n_shape = lay.K + 1 + lay.n  # radii/curvatures and arclengths
        n = lay.n
        self._keep = np.array([r for r in range(system.shape[0]) if r >= 3 * n or r % 3 != 2])
        self._tangent_rows = 3 * np.arange(n) + 2
        self._theta_cols = lay.theta(np.arange(n + 1))
        self.shape = (len(self._keep), self.n_shape + 1)

    def expand(self, v: np.ndarray) -> np.ndarray:
        """u = T(v): the full unknowns, with θ_{i+1} = θ_i + φ_i."""
        u = np.empty(self.full.layout.size)
        u[: self.n_shape] = v[: self.n_shape]
        u[self._theta_cols] = v[-1]
        for _ in range(2):  # φ_i does not depend on θ: one pass gives the headings exactly
            f, _ = self.full.evaluate(u)
            phi = f[self._tangent_rows] + u[self._theta_cols[1:]] - u[self._theta_cols[:-1]]
            u[self._theta_cols] = v[-1] + np.concatenate([[0.0], np.cumsum(phi)])
            break
        return u

    def reduce(self, u: np.ndarray) -> np.ndarray:
        """v from full unknowns (θ_0 kept, the other angles dropped)."""
        return np.concatenate([u[: self.n_shape], [u[self._theta_cols[0]]]])

    def evaluate(self, v: np.ndarray):
        u = self.expand(v)
        f, J = self.full.evaluate(u)
        J = J.toarray()
        G = J[self._tangent_rows, : self.n_shape]  # ∂φ_i/∂(shape unknowns)
        dtheta = np.vstack([np.zeros((1, self.n_shape)), np.cumsum(G, axis=0)])
        dT = np.hstack([dtheta, np.ones((self.layout.n + 1, 1))])
        Jk = J[self._keep]
        Jr = np.hstack([Jk[:, : self.n_shape], np.zeros((len(self._keep), 1))]) + Jk[:, self._theta_cols] @ dT
        return f[self._keep], sps.csc_matrix(Jr)

    def column_scale(self, length_scale: float) -> np.ndarray:
        return np.concatenate([self.full.column_scale(length_scale)[: self.n_shape], [1.0]])

    def sign_locked(self) -> np.ndarray:
        return np.concatenate([self.full.sign_locked()[: self.n_shape], [False]])
