"""Assembly of the spline's nonlinear system f(u) = 0 (Kuroda et al. 1998, eqs. (9)–(12)).

Rows: for each span i three rows (interpolation x, y divided by the chord length |Δp_i|, so
dimensionless; tangent continuity, an angle), then one row per constraint.  Each span touches only
its own five unknowns (ρ_a, ρ_b, Δs, θ_a, θ_b), so the Jacobian is block-banded; its sparsity
pattern is fixed and built once, and each evaluation calls one generated kernel per family for all
of its spans and one per constraint kind.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import scipy.sparse as sps

from .codegen.kernels import family_kernels
from .constraints import ConstraintRow, Layout
from .numeric.newton import FixedPattern

__all__ = ["System"]


@dataclass
class System:
    """The equations of one spline problem.

    Parameters
    ----------
    points : ndarray, shape (n+1, 2)
    layout : Layout
    families : sequence of str, length n
        Segment family of each span.
    rows : list of ConstraintRow
    backend : str
        Kernel back end.
    """

    points: np.ndarray
    layout: Layout
    families: tuple
    rows: list
    backend: str = "numpy"
    _groups: list = field(init=False, repr=False)
    _pattern: Optional[FixedPattern] = field(init=False, repr=False, default=None)

    def __post_init__(self):
        lay, n = self.layout, self.layout.n
        dp = np.diff(self.points, axis=0)
        self.dp = dp
        self.chord = np.hypot(dp[:, 0], dp[:, 1])
        ia, ib = lay.span_radii()
        spans = np.arange(n)
        self.span_cols = np.stack([ia, ib, lay.ds(spans), lay.theta(spans), lay.theta(spans + 1)], axis=1)
        fam = np.array(self.families)
        # radius-family spans next to a curvature knot take 1/κ there (chain rule −ρ² on the column)
        from .families import get_family

        is_radius = {f: get_family(f).end_values == "radius" for f in set(self.families)}
        radius_span = np.array([is_radius[f] for f in self.families], bool)
        kinds = np.where(lay.is_kappa, "kappa", "rho")
        self._inv_a = radius_span & (kinds[ia] == "kappa")
        self._inv_b = radius_span & (kinds[ib] == "kappa")
        self._any_inv = bool(self._inv_a.any() or self._inv_b.any())
        locked = kinds == "rho"
        locked[ia[radius_span]] = True
        locked[ib[radius_span]] = True
        self._locked_knots = locked
        self._span_groups = [(f, np.flatnonzero(fam == f)) for f in dict.fromkeys(self.families)]
        self._kernels = {f: family_kernels(f, self.backend) for f, _ in self._span_groups}
        # constraint rows grouped by kind
        groups: dict = {}
        for r_idx, row in enumerate(self.rows):
            groups.setdefault(row.kind, []).append(r_idx)
        self._groups = []
        for kind, idx in groups.items():
            cols = np.array([self.rows[i].cols for i in idx], dtype=int)
            params = np.array([self.rows[i].params for i in idx], dtype=float).reshape(len(idx), -1)
            self._groups.append((kind, np.asarray(idx), cols, params))
        # fixed sparsity pattern: span blocks then constraint rows; the span entries are stored in the
        # kernels' (3, 5, n) order (equation, unknown, span), so their output is copied without a transpose
        r_sp = (3 * spans[None, None, :] + np.arange(3)[:, None, None]) * np.ones((1, 5, 1), int)
        c_sp = np.broadcast_to(self.span_cols.T[None, :, :], (3, 5, n))
        rr, cc = [r_sp.ravel()], [c_sp.ravel()]
        for kind, idx, cols, _ in self._groups:
            rr.append(np.repeat(3 * n + idx, cols.shape[1]))
            cc.append(cols.ravel())
        # free points (inner knots of multi-segment spans): ∂(chord − Δp)/∂p = ±1 on x, y rows
        self._free = np.asarray(lay.free_points, int)
        fdata = []
        if len(self._free):
            xc, yc = lay.point_xy(np.arange(len(self._free)))
            for k, pnt in enumerate(self._free):
                for span, sgn in ((pnt - 1, -1.0), (pnt, 1.0)):  # p is the end of span pnt-1, start of span pnt
                    if 0 <= span < n:
                        rr.append(np.array([3 * span, 3 * span + 1]))
                        cc.append(np.array([xc[k], yc[k]]))
                        fdata.append(np.full(2, sgn / self.chord[span]))
            self._free_x, self._free_y = xc, yc
        self._free_data = np.concatenate(fdata) if fdata else np.empty(0)
        self._rows_idx = np.concatenate(rr)
        self._cols_idx = np.concatenate(cc)
        self.shape = (3 * n + len(self.rows), lay.size)
        self.row_scale = np.ones(3 * n)
        self.row_scale[0::3] = 1.0 / self.chord
        self.row_scale[1::3] = 1.0 / self.chord
        self._inv_chord = (1.0 / self.chord)[None, None, :]
        self._span_cols_t = np.ascontiguousarray(self.span_cols.T)

    @property
    def n_equations(self) -> int:
        return self.shape[0]

    @property
    def n_unknowns(self) -> int:
        return self.shape[1]

    def labels(self) -> list[str]:
        """A label for every equation row."""
        out = []
        for i in range(self.layout.n):
            out += [f"interpolation x of span {i}", f"interpolation y of span {i}", f"tangent continuity of span {i}"]
        return out + [r.label for r in self.rows]

    def span_values(self, u):
        """Per-span unknowns (ρ_a, ρ_b, Δs, θ_a, θ_b) as a (5, n) array."""
        return u[self.span_cols.T]

    def evaluate(self, u: np.ndarray):
        """Scaled residual f(u), shape (m,), and sparse Jacobian (CSC), shape (m, N).

        The Jacobian shares one fixed sparsity pattern (:class:`~symspiral.numeric.newton.FixedPattern`,
        built at the first call) between calls; the solver reuses its band layout.
        """
        n = self.layout.n
        f = np.empty(self.shape[0])
        data = np.empty(len(self._rows_idx))
        X = np.empty((7, n))  # kernel arguments (a, b, L, θ_a, θ_b, dx, dy) per span, one block
        V = X[:5]
        np.take(u, self._span_cols_t, out=V)
        dp = self.dp
        if len(self._free):
            P = self.points.copy()
            P[self._free, 0] = u[self._free_x]
            P[self._free, 1] = u[self._free_y]
            dp = np.diff(P, axis=0)
        X[5:] = dp.T
        if self._any_inv:
            V[0, self._inv_a] = 1.0 / V[0, self._inv_a]
            V[1, self._inv_b] = 1.0 / V[1, self._inv_b]
        jac = data[: 15 * n].reshape(3, 5, n)  # written in place: the pattern's span entries
        if len(self._span_groups) == 1:
            fam = self._span_groups[0][0]
            out = self._kernels[fam].span_stacked(X)
            res = out["residual"]
            jac[...] = out["jacobian"]
        else:
            res = np.empty((3, n))
            for fam, idx in self._span_groups:
                out = self._kernels[fam].span(*X[:, idx])
                res[:, idx] = out["residual"]
                jac[:, :, idx] = out["jacobian"]
        if self._any_inv:
            jac[:, 0, self._inv_a] *= -(V[0, self._inv_a] ** 2)
            jac[:, 1, self._inv_b] *= -(V[1, self._inv_b] ** 2)
        f[: 3 * n].reshape(n, 3)[...] = res.T
        f[: 3 * n] *= self.row_scale
        jac[0:2] *= self._inv_chord
        k = 15 * n
        for kind, idx, cols, params in self._groups:
            args = [u[cols[:, j]] for j in range(cols.shape[1])] + [params[:, j] for j in range(params.shape[1])]
            out = kind.kernel(*args)
            f[3 * n + idx] = out["value"]
            g = out["grad"].T  # (g, nu)
            data[k : k + g.size] = g.ravel()
            k += g.size
        data[k:] = self._free_data
        if self._pattern is None:  # built once: CSC order and band layout of the fixed pattern
            self._pattern = FixedPattern.cached(self._rows_idx, self._cols_idx, self.shape)
        return f, self._pattern.matrix(data)

    def column_scale(self, length_scale: float) -> np.ndarray:
        """Characteristic size of each unknown: ``length_scale`` for radii and arclengths, its inverse
        for curvatures, 1 for angles."""
        s = np.ones(self.n_unknowns)
        s[: self.layout.K + 1 + self.layout.n] = length_scale
        s[self.layout.K + 1 + 2 * self.layout.n + 1 :] = length_scale  # free point coordinates
        kappa = self.layout.is_kappa
        s[: self.layout.K + 1][kappa] = 1.0 / length_scale
        return s

    def sign_locked(self) -> np.ndarray:
        """Radii, curvatures next to radius-family spans, and arclengths must keep their sign."""
        m = np.zeros(self.n_unknowns, bool)
        m[: self.layout.K + 1] = self._locked_knots
        m[self.layout.K + 1 : self.layout.K + 1 + self.layout.n] = True
        return m
