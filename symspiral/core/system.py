"""Assembly of the spline's nonlinear system f(u) = 0 (Kuroda et al. 1998, eqs. (9)–(12)): one
assembly for one spline and for stacked batches of independent splines.

Rows: for each span three rows (interpolation x, y divided by the chord length |Δp_i|, so
dimensionless; tangent continuity, an angle), then one row per constraint.  Each span touches only
its own five unknowns (ρ_a, ρ_b, Δs, θ_a, θ_b), so the Jacobian is block-banded; its sparsity
pattern is fixed by the structure (layouts and row kinds) and shared by every system of the same
structure.  An evaluation calls one generated kernel per family for all spans of all blocks and one
per constraint kind.

Constraint rows are evaluated in the data's units: a problem solved in a scaled frame
(:class:`~symspiral.core.problem.Frame`) hands each row its unknowns times their unit, so a row
declared on radii and lengths (``"rho_0 - 2*rho_3"``, ``Radius``) means what the user wrote.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..numeric.band import FixedPattern

_COMPILED_SPANS = True  # a quadrature family's spans by the compiled span kernel (False: the general kernel)

__all__ = ["System", "Block"]


@dataclass(frozen=True, eq=False)
class Block:
    """One spline's part of a system: its points (solve frame), layout, span families, rows, and
    the unit of each unknown (the factor to the data's units; ones without a frame)."""

    points: np.ndarray
    layout: object
    families: tuple
    rows: tuple
    units: np.ndarray | None = None


def _units(layout, scale: float) -> np.ndarray:
    """Unit of every unknown of ``layout`` in a frame of length ``scale``: lengths scale, curvatures
    scale inversely, angles not at all."""
    u = np.ones(layout.size)
    K1, n = layout.K + 1, layout.n
    u[:K1] = np.where(layout.is_kappa, 1.0 / scale, scale)
    u[K1 : K1 + n] = scale
    u[K1 + n + layout.T + 1 :] = scale
    return u


class System:
    """The equations of one spline problem, or of several stacked block-diagonally.

    Parameters
    ----------
    points : ndarray, shape (n+1, 2)
    layout : Layout
    families : sequence of str, length n
        Segment family of each span.
    rows : list of ConstraintRow
    backend : str
        Kernel back end.

    :meth:`stacked` builds one system of several blocks; ``block_of_rows`` and ``block_of_cols``
    then give each row's and unknown's block (the ``blocks`` argument of
    :func:`symspiral.numeric.newton.newton`).
    """

    def __init__(self, points, layout, families, rows, backend: str = "numpy", *, units=None):
        self._build([Block(np.asarray(points, float), layout, tuple(families), tuple(rows), units)], backend)

    @classmethod
    def stacked(cls, blocks: Sequence[Block], backend: str = "numpy") -> "System":
        self = cls.__new__(cls)
        self._build(list(blocks), backend)
        return self

    # ------------------------------------------------------------------ structure
    def _build(self, blocks: list, backend: str):
        from ..codegen.kernels import family_kernels
        from ..families import get_family

        self.blocks = blocks
        self.backend = backend
        nu = np.array([b.layout.size for b in blocks])
        ne = np.array([3 * b.layout.n + len(b.rows) for b in blocks])
        self.u_off = np.concatenate([[0], np.cumsum(nu)]).astype(int)
        self.r_off = np.concatenate([[0], np.cumsum(ne)]).astype(int)
        self.shape = (int(self.r_off[-1]), int(self.u_off[-1]))
        single = len(blocks) == 1
        cols, dps, inv_a, inv_b, fam, span_row0, locked = [], [], [], [], [], [], []
        is_radius: dict = {}
        for k, b in enumerate(blocks):
            lay, n = b.layout, b.layout.n
            ia, ib = lay.span_radii()
            spans = np.arange(n)
            ta, tb = lay.span_thetas()
            sc = np.stack([ia, ib, lay.ds(spans), ta, tb], axis=1)
            cols.append(sc + self.u_off[k])
            dps.append(np.diff(b.points, axis=0))
            for f in set(b.families) - set(is_radius):
                is_radius[f] = get_family(f).end_values == "radius"
            rs = np.fromiter((is_radius[f] for f in b.families), bool, n) if len(is_radius) > 1 else \
                np.full(n, is_radius[b.families[0]] if n else True)
            kap = lay.is_kappa
            inv_a.append(rs & kap[ia])
            inv_b.append(rs & kap[ib])
            lk = ~kap.copy()
            lk[ia[rs]] = True
            lk[ib[rs]] = True
            locked.append(lk)
            fam.append(b.families)
            span_row0.append(self.r_off[k] + 3 * spans)
        self.span_cols = np.concatenate(cols) if not single else cols[0]
        self.dp = np.concatenate(dps) if not single else dps[0]
        self.chord = np.hypot(self.dp[:, 0], self.dp[:, 1])
        self.inv_a = np.concatenate(inv_a) if not single else inv_a[0]
        self.inv_b = np.concatenate(inv_b) if not single else inv_b[0]
        self._any_inv = bool(self.inv_a.any() or self.inv_b.any())
        self._locked_knots = locked
        families = tuple(f for fs in fam for f in fs) if not single else fam[0]
        self.families = families
        self.S = len(families)
        distinct = list(dict.fromkeys(families))
        if len(distinct) == 1:
            self._span_groups = [(distinct[0], slice(None))]
        else:
            fa = np.array(families)
            self._span_groups = [(f, np.flatnonzero(fa == f)) for f in distinct]
        self._kernels = {f: family_kernels(f, backend) for f in distinct}
        self._compiled: dict = {}  # per family: its compiled span kernel, or None (:meth:`_compiled_span`)
        self.span_rows = (np.concatenate(span_row0) if not single else span_row0[0])[None, :] + np.arange(3)[:, None]
        # constraint rows of one kind across all blocks, in data units
        groups: dict = {}
        self.rows = [r for b in blocks for r in b.rows]
        for k, b in enumerate(blocks):
            base = self.r_off[k] + 3 * b.layout.n
            units = b.units
            for j, row in enumerate(b.rows):
                g = groups.setdefault(row.kind, ([], [], [], []))
                g[0].append(base + j)
                c = np.asarray(row.cols, int)
                g[1].append(c + self.u_off[k])
                g[2].append(row.params)
                g[3].append(units[c] if units is not None else np.ones(len(c)))
        self._groups = []
        for kind, (ridx, ccols, params, units) in groups.items():
            cc = np.array(ccols, dtype=int)
            un = np.array(units, dtype=float)
            pp = np.array(params, dtype=float).reshape(len(ridx), -1)
            self._groups.append((kind, np.asarray(ridx), cc, pp, None if np.all(un == 1.0) else un))
        self._ckernels = {kind: kind.solver_kernel(backend) for kind, *_ in self._groups}
        # free points (inner knots of multi-segment spans): ∂(chord − Δp)/∂p = ±1 on x, y rows
        fr, fc, fd, fpts = [], [], [], []
        span0 = 0
        for k, b in enumerate(blocks):
            lay, n = b.layout, b.layout.n
            if lay.free_points:
                xc, yc = lay.point_xy(np.arange(len(lay.free_points)))
                for q, pnt in enumerate(lay.free_points):
                    fpts.append((k, pnt, span0 + pnt, int(xc[q] + self.u_off[k]), int(yc[q] + self.u_off[k])))
                    for span, sgn in ((pnt - 1, -1.0), (pnt, 1.0)):  # end of span pnt-1, start of span pnt
                        if 0 <= span < n:
                            r0 = self.r_off[k] + 3 * span
                            fr.append(np.array([r0, r0 + 1]))
                            fc.append(np.array([xc[q], yc[q]]) + self.u_off[k])
                            fd.append(np.full(2, sgn / self.chord[span0 + span]))
            span0 += n
        self._free = fpts
        self._free_rows = fr
        self._free_cols = fc
        self._free_data = np.concatenate(fd) if fd else np.empty(0)
        self._span_point = np.concatenate([[0], np.cumsum([b.layout.n + 1 for b in blocks])])
        self._inv_chord = 1.0 / self.chord
        self.row_scale = np.ones(3 * self.S)  # per span row, spans in order: 1/chord on x and y
        self.row_scale[0::3] = self._inv_chord
        self.row_scale[1::3] = self._inv_chord
        self._span_cols_t = np.ascontiguousarray(self.span_cols.T)
        self._nnz = 15 * self.S + sum(c.size for _, _, c, _, _ in self._groups) + len(self._free_data)
        self._pattern = None
        self.block_of_rows = np.repeat(np.arange(len(blocks)), ne)
        self.block_of_cols = np.repeat(np.arange(len(blocks)), nu)

    def _entries(self):
        """(rows, cols) of every Jacobian entry, in the order :meth:`evaluate` writes them."""
        S = self.S
        rr = [np.broadcast_to(self.span_rows[:, None, :], (3, 5, S)).ravel()]
        cc = [np.broadcast_to(self._span_cols_t[None], (3, 5, S)).ravel()]
        for _, ridx, ccols, _, _ in self._groups:
            rr.append(np.repeat(ridx, ccols.shape[1]))
            cc.append(ccols.ravel())
        rr += self._free_rows
        cc += self._free_cols
        return np.concatenate(rr), np.concatenate(cc)

    def _col_order(self) -> np.ndarray:
        """Position of every unknown along the curve: the unknowns interleaved per knot (radii at
        their point, then the tangent angle, the free point, the span's arclength half-way to the
        next point), blocks one after the other, so the band is as narrow as the spans make it."""
        out = []
        base = 0.0
        for b in self.blocks:
            lay, n = b.layout, b.layout.n
            pos = np.empty(lay.size)
            k = lay.k
            m = np.asarray(lay.multiplicity)
            pt = np.repeat(np.arange(n + 1), m)  # the point each knot value belongs to
            within = np.arange(lay.K + 1) - np.repeat(k - m + 1, m)
            pos[: lay.K + 1] = pt + 0.05 * within
            pos[lay.ds(np.arange(n))] = np.arange(n) + 0.5
            tm = np.asarray(lay.tangent_multiplicity or (1,) * (n + 1))
            tpt = np.repeat(np.arange(n + 1), tm)
            pos[lay.theta_knot(np.arange(lay.T + 1))] = tpt + 0.2 + 0.05 * (np.arange(lay.T + 1) - np.repeat(lay.h - tm + 1, tm))
            if lay.free_points:
                x, y = lay.point_xy(np.arange(len(lay.free_points)))
                pos[x] = np.asarray(lay.free_points) + 0.3
                pos[y] = np.asarray(lay.free_points) + 0.31
            if lay.closed:
                # the seam couples point n to point 0: fold the contour (0, n, 1, n−1, …) so that every
                # span, the seam's rows included, stays within a band about twice as wide
                pos = np.where(pos < n / 2, 2 * pos, 2 * (n - pos) + 1.0)
            out.append(base + pos)
            base += n + 2.0
        return out[0] if len(out) == 1 else np.concatenate(out)

    def structure_key(self):
        """A hashable description fixing the sparsity pattern: layouts and row kinds/columns."""
        return tuple((b.layout.multiplicity, b.layout.knot_kinds, b.layout.free_points,
                      b.layout.tangent_multiplicity, b.layout.closed,
                      tuple((r.kind.name, r.cols) for r in b.rows)) for b in self.blocks)

    @property
    def pattern(self) -> FixedPattern:
        if self._pattern is None:  # built once per structure: CSC order and band layout
            e = None

            def entries():
                nonlocal e
                e = e if e is not None else self._entries()
                return e

            self._pattern = FixedPattern.cached(lambda: entries()[0], lambda: entries()[1], self.shape,
                                                key=self.structure_key(), col_order=self._col_order)
        return self._pattern

    # ------------------------------------------------------------------ properties
    @property
    def layout(self):
        return self.blocks[0].layout

    @property
    def points(self):
        return self.blocks[0].points

    @property
    def n_equations(self) -> int:
        return self.shape[0]

    @property
    def n_unknowns(self) -> int:
        return self.shape[1]

    def labels(self) -> list[str]:
        """A label for every equation row (of the first block, for a single system)."""
        out = []
        for b in self.blocks:
            for i in range(b.layout.n):
                out += [f"interpolation x of span {i}", f"interpolation y of span {i}",
                        f"tangent continuity of span {i}"]
            out += [r.label for r in b.rows]
        return out

    def span_values(self, u):
        """Per-span unknowns (ρ_a, ρ_b, Δs, θ_a, θ_b) as a (5, n) array."""
        return u[self._span_cols_t]

    # ------------------------------------------------------------------ evaluation
    def _compiled_span(self, fam: str, X: np.ndarray):
        """Residuals (3, m) and Jacobian (3, 5, m) of the spans of family ``fam`` on the rows ``X`` (7, m)
        by the compiled whole solve's span kernel, for a quadrature family whose module is available
        (loaded, or built once and cached as for the compiled solve; :func:`symspiral.codegen.whole_solve.
        compiled_span`: its adaptive Gauss–Legendre panels in C, one
        call for all the spans, where the general kernel takes a few kernel calls and a Python loop per
        panel doubling; the same chord to an ulp or two of the span length, tests/test_system_compiled_spans.py); None
        where it does not apply or gives a value that is not finite (the general kernel then evaluates
        those spans, and names a span past its panel cap as before)."""
        if not _COMPILED_SPANS:
            return None
        kern = self._compiled.get(fam, False)
        if kern is False:
            fk = self._kernels[fam]
            kern = None
            if fk.method == "quadrature" and fk.backend == "c" and not fk.n_span:
                from ..codegen.whole_solve import compiled_span

                kern = compiled_span(fam)
            self._compiled[fam] = kern
        if kern is None or not X.shape[1]:
            return None
        res, jac = kern(np.ascontiguousarray(X))
        if not (np.isfinite(res).all() and np.isfinite(jac).all()):
            return None
        return res, jac

    def evaluate(self, u: np.ndarray):
        """Scaled residual f(u), shape (m,), and sparse Jacobian (CSC), shape (m, N)."""
        S = self.S
        data = np.empty(self._nnz)
        X = np.empty((7, S))  # kernel arguments (a, b, L, θ_a, θ_b, dx, dy) per span, one block
        V = X[:5]
        np.take(u, self._span_cols_t, out=V)
        if self._free:
            dp = self.dp.copy()
            for k, pnt, g, xc, yc in self._free:  # a free point ends span g-1 and starts span g (global)
                P = self.blocks[k].points
                ox, oy = u[xc] - P[pnt, 0], u[yc] - P[pnt, 1]
                dp[g - 1] += (ox, oy)
                dp[g] -= (ox, oy)
            X[5:] = dp.T
        else:
            X[5:] = self.dp.T
        if self._any_inv:
            V[0, self.inv_a] = 1.0 / V[0, self.inv_a]
            V[1, self.inv_b] = 1.0 / V[1, self.inv_b]
        jac = data[: 15 * S].reshape(3, 5, S)  # written in place: the pattern's span entries
        if len(self._span_groups) == 1:
            fam = self._span_groups[0][0]
            out = self._compiled_span(fam, X)
            if out is None:
                out = self._kernels[fam].span_stacked(X)
                out = out["residual"], out["jacobian"]
            res = out[0]
            jac[...] = out[1]
        else:
            res = np.empty((3, S))
            for fam, idx in self._span_groups:
                out = self._compiled_span(fam, X[:, idx])
                if out is None:
                    out = self._kernels[fam].span(*X[:, idx])
                    out = out["residual"], out["jacobian"]
                res[:, idx] = out[0]
                jac[:, :, idx] = out[1]
        if self._any_inv:
            jac[:, 0, self.inv_a] *= -(V[0, self.inv_a] ** 2)
            jac[:, 1, self.inv_b] *= -(V[1, self.inv_b] ** 2)
        f = np.empty(self.shape[0])
        rs = np.empty((3, S))
        rs[0:2] = res[0:2] * self._inv_chord
        rs[2] = res[2]
        f[self.span_rows] = rs
        jac[0:2] *= self._inv_chord
        k = 15 * S
        for kind, ridx, cols, params, units in self._groups:
            if units is None:
                args = [u[cols[:, j]] for j in range(cols.shape[1])]
            else:
                args = [u[cols[:, j]] * units[:, j] for j in range(cols.shape[1])]
            args += [params[:, j] for j in range(params.shape[1])]
            out = self._ckernels[kind](*args)
            f[ridx] = out["value"]
            g = out["grad"].T  # (rows, nu)
            if units is not None:
                g = g * units
            data[k : k + g.size] = g.ravel()
            k += g.size
        data[k:] = self._free_data
        return f, self.pattern.matrix(data)

    def evaluate_in(self, u, context, jacobian: bool = True):
        """f(u) and its Jacobian in another number context: the assembly of :meth:`evaluate`, entry
        by entry, for mpmath numbers, intervals or balls (:mod:`symspiral.verify`).

        ``context`` provides ``number(x)`` (a double, exactly), ``sqrt(x)``, ``span(family)`` — a
        function ``(a, b, L, θa, θb, dx, dy) -> [r0, r1, r2, J00 … J24]`` (row-major 3 × 5; an int 0
        for a structural zero) — and ``constraint(kind)`` — ``(*unknowns, *params) -> [value,
        *grad]``.  The chord rows are divided by the chord ``|Δp|`` computed in the context from the
        points' exact differences.  Returns ``(f, J)``: a list of length m and ``{(row, col): value}``.
        """
        num = context.number
        f: list = [None] * self.shape[0]
        J: dict = {}
        moved: dict = {}  # global span -> [(x column, y column, stored x, stored y, sign of the shift)]
        for k, pnt, g, xc, yc in self._free:
            px, py = (float(v) for v in self.blocks[k].points[pnt])
            moved.setdefault(g - 1, []).append((xc, yc, px, py, 1))  # the end of span g − 1
            moved.setdefault(g, []).append((xc, yc, px, py, -1))  # the start of span g
        cols_all = self.span_cols.tolist()
        inv_a, inv_b = self.inv_a.tolist(), self.inv_b.tolist()
        rows_all = self.span_rows.T.tolist()
        funcs = {}
        g = 0
        for b in self.blocks:
            P = np.asarray(b.points, float).tolist()
            for i, fam in enumerate(b.families):
                func = funcs.get(fam) or funcs.setdefault(fam, context.span(fam))
                cols = cols_all[g]
                args = [u[c] for c in cols]
                chain = [1] * 5
                for j, inv in ((0, inv_a[g]), (1, inv_b[g])):
                    if inv:
                        args[j] = 1 / args[j]
                        chain[j] = -args[j] ** 2
                (xa, ya), (xb, yb) = P[i], P[i + 1]
                dx, dy = num(xb) - num(xa), num(yb) - num(ya)
                inv_chord = 1 / context.sqrt(dx * dx + dy * dy)
                for xc, yc, px, py, sgn in moved.get(g, ()):
                    dx = dx + sgn * (u[xc] - num(px))
                    dy = dy + sgn * (u[yc] - num(py))
                vals = func(*args, dx, dy)
                scale = (inv_chord, inv_chord, 1)
                rows = rows_all[g]
                for r in range(3):
                    f[rows[r]] = vals[r] * scale[r]
                    if jacobian:
                        for j, c in enumerate(cols):
                            d = vals[3 + 5 * r + j]
                            if not (type(d) is int and d == 0):
                                J[rows[r], c] = J.get((rows[r], c), 0) + d * chain[j] * scale[r]
                if jacobian:  # (curve − chord)/|chord|: ∓1/|chord| on the moved point's x, y
                    for xc, yc, px, py, sgn in moved.get(g, ()):
                        J[rows[0], xc] = J.get((rows[0], xc), 0) - sgn * inv_chord
                        J[rows[1], yc] = J.get((rows[1], yc), 0) - sgn * inv_chord
                g += 1
        for kind, ridx, ccols, params, units in self._groups:
            func = context.constraint(kind)
            for q, r in enumerate(ridx.tolist()):
                cols = ccols[q].tolist()
                args = [u[c] if units is None else u[c] * num(float(units[q, j])) for j, c in enumerate(cols)]
                value, *grad = func(*args, *(num(float(p)) for p in params[q]))
                f[r] = value
                if jacobian:
                    for j, (c, d) in enumerate(zip(cols, grad)):
                        d = d if units is None else d * num(float(units[q, j]))
                        J[r, c] = J.get((r, c), 0) + d
        return f, J

    # ------------------------------------------------------------------ scaling
    def column_scale(self, length_scale=None) -> np.ndarray:
        """Characteristic size of each unknown: a length for radii, arclengths and free points (the
        block's mean chord, or ``length_scale``), its inverse for curvatures, 1 for angles."""
        out = []
        for k, b in enumerate(self.blocks):
            lay = b.layout
            L = float(length_scale) if length_scale is not None else \
                float(np.mean(self.chord[self._span_point[k] - k: self._span_point[k] - k + lay.n]))
            out.append(_units(lay, L))
        return out[0] if len(out) == 1 else np.concatenate(out)

    def sign_locked(self) -> np.ndarray:
        """Radii, curvatures next to radius-family spans, and arclengths must keep their sign."""
        out = []
        for b, lk in zip(self.blocks, self._locked_knots):
            lay = b.layout
            m = np.zeros(lay.size, bool)
            m[: lay.K + 1] = lk
            m[lay.K + 1 : lay.K + 1 + lay.n] = True
            out.append(m)
        return out[0] if len(out) == 1 else np.concatenate(out)
