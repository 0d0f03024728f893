r"""Banded linear algebra on mpmath numbers, mpmath intervals and Arb balls (no sympy).

The Jacobian of a spline system couples each span only to its two knots, its arclength and its
two end angles, so after a band ordering of rows and columns every row lives in a narrow band and
Gaussian elimination with partial pivoting costs ``O(n (kl + ku) kl)`` operations instead of
``O(n³)`` (the fill of partial pivoting stays within ``kl + ku`` above the diagonal; Golub & Van
Loan, *Matrix Computations*, sec. 4.3).  Matrices are passed as ``{(row, col): value}``; entries
may be ``mpf``, ``iv.mpf`` or ``flint.arb`` — the code only adds, multiplies and divides them.

* :func:`band_order` — columns in reverse Cuthill–McKee order of the pattern of ``AᵀA``, rows by
  their first column in that order (square matrices); :func:`symmetric_band_order` — one RCM
  permutation for a symmetric pattern (the augmented system, ``AᵀA``).
* :class:`BandLU` — LU with partial pivoting within the band, and its solve.
* :func:`min_norm_step` — ``δ = D y`` with ``y`` the minimum-norm solution of ``(J D) y = −f``, through the
  augmented system ``[[I, (JD)ᵀ], [JD, 0]] [y; λ] = [0; −f]`` (a symmetric band matrix after one
  RCM ordering of its pattern; no normal equations).
* :func:`band_cholesky` — ``RᵀR = B`` for a symmetric positive definite band matrix.
"""

from __future__ import annotations

from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np

__all__ = ["band_order", "symmetric_band_order", "bandwidths", "BandLU", "min_norm_step", "band_cholesky"]


def _pattern(keys: Iterable, shape) -> "Any":
    import scipy.sparse as sps

    rc = np.array(list(keys), dtype=np.int64).reshape(-1, 2)
    return sps.csr_matrix((np.ones(len(rc)), (rc[:, 0], rc[:, 1])), shape=shape), rc


def band_order(keys: Iterable, shape) -> tuple[np.ndarray, np.ndarray]:
    """Row and column permutations putting the pattern ``keys`` into a narrow band.

    Returns ``(rows, cols)``: position ``k`` of the permuted matrix holds original row ``rows[k]``
    and column ``cols[k]``.
    """
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    m, n = shape
    pat, rc = _pattern(keys, shape)
    g = (pat.T @ pat).tocsr()
    pc = np.asarray(reverse_cuthill_mckee(g, symmetric_mode=True), np.int64)
    inv_c = np.empty(n, np.int64)
    inv_c[pc] = np.arange(n)
    first = np.full(m, n, np.int64)
    if len(rc):
        np.minimum.at(first, rc[:, 0], inv_c[rc[:, 1]])
    pr = np.argsort(first, kind="stable")
    return pr, pc


def symmetric_band_order(keys: Iterable, n: int) -> np.ndarray:
    """One reverse Cuthill–McKee permutation of a symmetric pattern (rows and columns alike)."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    pat, _ = _pattern(keys, (n, n))
    pat = (pat + pat.T).tocsr()
    return np.asarray(reverse_cuthill_mckee(pat, symmetric_mode=True), np.int64)


def bandwidths(keys: Iterable, rows: np.ndarray, cols: np.ndarray) -> tuple[int, int]:
    """Lower and upper bandwidth ``(kl, ku)`` of the pattern after the permutations."""
    rc = np.array(list(keys), dtype=np.int64).reshape(-1, 2)
    if not len(rc):
        return 0, 0
    inv_r = np.empty(len(rows), np.int64)
    inv_r[rows] = np.arange(len(rows))
    inv_c = np.empty(len(cols), np.int64)
    inv_c[cols] = np.arange(len(cols))
    d = inv_r[rc[:, 0]] - inv_c[rc[:, 1]]
    return int(max(0, d.max())), int(max(0, -d.min()))


class BandLU:
    """``P A Q = L U`` with partial pivoting inside the band (square ``A`` given as a dict).

    Parameters
    ----------
    entries : dict
        ``{(row, col): value}``; missing entries are zero.
    n : int
        Order of the matrix.
    order : (rows, cols), optional
        Permutations from :func:`band_order` (computed from ``entries`` when omitted).
    magnitude : callable
        Size of a candidate pivot used to choose it (``abs`` for numbers; for intervals and balls
        the size of the midpoint).  A pivot of size 0 raises ``ZeroDivisionError``.

    Notes
    -----
    Row ``k`` of the permuted matrix is stored as a dict of its entries; eliminating column ``k``
    touches rows ``k … k + kl`` only (no row below has an entry there, even after earlier swaps),
    and the pivot row reaches at most column ``k + kl + ku``.  The cost is ``O(n kl (kl + ku))``
    arithmetic operations and the storage ``O(n (2 kl + ku))``.
    """

    def __init__(self, entries: dict, n: int, order: Optional[tuple] = None, magnitude: Callable = abs):
        rows, cols = order if order is not None else band_order(entries.keys(), (n, n))
        self.n = n
        self.rows, self.cols = np.asarray(rows), np.asarray(cols)
        inv_r = np.empty(n, np.int64)
        inv_r[self.rows] = np.arange(n)
        inv_c = np.empty(n, np.int64)
        inv_c[self.cols] = np.arange(n)
        self._inv_r = inv_r
        self.kl, self.ku = bandwidths(entries.keys(), self.rows, self.cols)
        R: list[dict] = [dict() for _ in range(n)]
        ir, ic = inv_r.tolist(), inv_c.tolist()
        for (r, c), v in entries.items():
            R[ir[r]][ic[c]] = v
        kl = self.kl
        self.swaps: list[int] = []
        self.mults: list[list] = []
        for k in range(n):
            stop = min(n, k + kl + 1)
            best, p = None, -1
            for i in range(k, stop):
                v = R[i].get(k)
                if v is not None:
                    s = magnitude(v)
                    if best is None or s > best:
                        best, p = s, i
            if p < 0 or not best > 0:
                raise ZeroDivisionError(f"singular band matrix: no pivot in column {k}")
            if p != k:
                R[k], R[p] = R[p], R[k]
            self.swaps.append(p)
            prow = R[k]
            piv = prow[k]
            rest = [(j, v) for j, v in prow.items() if j > k]
            ms = []
            for i in range(k + 1, stop):
                Ri = R[i]
                v = Ri.pop(k, None)
                if v is None:
                    continue
                lik = v / piv
                ms.append((i, lik))
                for j, u in rest:
                    old = Ri.get(j)
                    Ri[j] = -(lik * u) if old is None else old - lik * u
            self.mults.append(ms)
        self.U = R

    def solve(self, b: Sequence) -> list:
        """``x`` with ``A x = b`` (``b`` and ``x`` in the original row / column order)."""
        n = self.n
        y = [None] * n
        for r, pos in enumerate(self._inv_r.tolist()):
            y[pos] = b[r]
        for k in range(n):
            p = self.swaps[k]
            if p != k:
                y[k], y[p] = y[p], y[k]
            yk = y[k]
            for i, lik in self.mults[k]:
                y[i] = y[i] - lik * yk
        x = [None] * n
        for k in range(n - 1, -1, -1):
            row = self.U[k]
            acc = y[k]
            for j, u in row.items():
                if j > k:
                    acc = acc - u * x[j]
            x[k] = acc / row[k]
        out = [None] * n
        for pos, c in enumerate(self.cols.tolist()):
            out[c] = x[pos]
        return out


def min_norm_step(J: dict, f: Sequence, shape, col_scale: Sequence, one: Any = 1) -> list:
    """Minimum-norm Newton step ``δ = D y``, ``y`` the least-norm solution of ``(J D) y = −f``.

    Solved through the augmented system ``[[I, (JD)ᵀ], [JD, 0]] [y; λ] = [0; −f]`` (its first
    block row gives ``y = −(JD)ᵀ λ``, a vector in the row space, and the second ``(JD) y = −f``),
    whose symmetric pattern is banded after one RCM ordering: ``O((N + m) b²)`` for bandwidth b.
    Equal to ``D (JD)ᵀ ((JD)(JD)ᵀ)⁻¹ (−f)`` without forming the normal equations.
    """
    m, N = shape
    A: dict = {(j, j): one for j in range(N)}
    for (r, c), v in J.items():
        a = v * col_scale[c]
        A[c, N + r] = a
        A[N + r, c] = a
    p = symmetric_band_order(A.keys(), N + m)
    lu = BandLU(A, N + m, order=(p, p))
    rhs = [0 * one] * N + [-v for v in f]
    sol = lu.solve(rhs)
    return [sol[j] * col_scale[j] for j in range(N)]


def band_cholesky(B: dict, n: int, order: np.ndarray, sqrt: Callable) -> list[dict]:
    """Upper factor ``R`` (rows as dicts, in the permuted order ``order``) with ``RᵀR = B``.

    ``B`` holds one triangle (or both, with equal values) of a symmetric matrix as ``{(i, j): value}``; a
    pivot that is not positive raises ``ValueError`` (the matrix is not numerically positive definite).
    """
    inv = np.empty(n, np.int64)
    inv[order] = np.arange(n)
    iv_ = inv.tolist()
    S: list[dict] = [dict() for _ in range(n)]
    for (i, j), v in B.items():
        a, b = iv_[i], iv_[j]
        S[min(a, b)][max(a, b)] = v
    R: list[dict] = []
    for k in range(n):
        row = S[k]
        d = row.get(k)
        if d is None or not d > 0:
            raise ValueError(f"non-positive pivot at position {k}")
        rkk = sqrt(d)
        rk = {j: (rkk if j == k else v / rkk) for j, v in row.items()}
        R.append(rk)
        off = sorted((j, v) for j, v in rk.items() if j > k)
        for a, (i, vi) in enumerate(off):
            Si = S[i]
            for j, vj in off[a:]:
                old = Si.get(j)
                Si[j] = -(vi * vj) if old is None else old - vi * vj
        S[k] = {}
    return R
