"""Fixed sparsity patterns and the band LU of the spline's Jacobian.

The pattern of a spline system is known before the first evaluation (each span touches its own
unknowns; each constraint row the unknowns it names), so it is built once per structure: the CSC
index arrays, and a band layout for LAPACK-style banded LU with partial pivoting (``dgbsv``, or the
compiled solver below where a C compiler exists).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

__all__ = ["FixedPattern", "SingularJacobian", "MAX_BAND", "pattern_of"]

#: widest band (kl + ku) solved by banded LU; wider patterns use sparse LU
MAX_BAND = 64


class SingularJacobian(RuntimeError):
    """The Jacobian (or JJᵀ) is singular at ``x``; ``J`` is kept for diagnosis."""

    def __init__(self, J, x):
        super().__init__("singular Jacobian")
        self.J, self.x = J, x


class FixedPattern:
    """A sparsity pattern fixed once, with a band layout for square matrices.

    Built from the (row, column) of every entry a caller writes in a fixed order; then
    :meth:`matrix` turns each new data vector into a CSC matrix sharing the pattern's index arrays
    (no COO sort per call), and :func:`newton_step` solves square systems by LAPACK's banded LU
    (``dgbsv``) on the band found here: columns in reverse Cuthill–McKee order of the pattern of
    AᵀA, rows by their first column in that order.  Partial pivoting within the band makes this
    Gaussian elimination with partial pivoting on the permuted matrix.  Patterns whose band is
    wider than :data:`MAX_BAND` (far-reaching constraints) keep sparse LU.

    Parameters
    ----------
    rows, cols : ndarray of int
        Position of each entry, in the order of the data vectors to come (duplicates are summed).
    shape : (int, int)
    col_order : ndarray of float, optional
        A position of each unknown along the curve (the spline's unknowns interleaved per knot);
        given, the band's columns follow it (a stable sort) instead of reverse Cuthill–McKee.
    """

    def __init__(self, rows, cols, shape, col_order=None):
        self._col_order = None if col_order is None else np.asarray(col_order, float)
        rows = np.asarray(rows, np.int64)
        cols = np.asarray(cols, np.int64)
        m, n = shape
        self.shape = (int(m), int(n))
        order = np.lexsort((rows, cols))
        key = cols[order] * max(m, 1) + rows[order]
        first = np.ones(len(key), bool)
        first[1:] = key[1:] != key[:-1]
        self._order = order
        self._dups = not bool(first.all())
        self._starts = np.flatnonzero(first)
        r_u, c_u = rows[order][first], cols[order][first]
        idx_dtype = np.int32 if max(m, n, len(r_u)) < 2**31 - 1 else np.int64
        self.indices = r_u.astype(idx_dtype)
        self.indptr = np.searchsorted(c_u, np.arange(n + 1)).astype(idx_dtype)
        self.entry_rows, self.entry_cols = r_u, c_u
        self.band = self._band_layout() if m == n and n > 0 else None
        self._template = None
        self._cloning = False

    @classmethod
    def cached(cls, rows, cols, shape, key=None, col_order=None) -> "FixedPattern":
        """The pattern of these entries, shared by every system of the same structure in this process
        (repeated solves of one size, an editor dragging points) so the band layout is found once.

        ``key`` is a hashable description of the structure that determines ``rows`` and ``cols``
        (the caller's layout and row kinds); without it the index arrays themselves are hashed.
        ``rows`` and ``cols`` may be callables, called only when the pattern is not cached yet.
        """
        if key is None:
            import hashlib

            rows = np.ascontiguousarray(rows() if callable(rows) else rows, np.int64)
            cols = np.ascontiguousarray(cols() if callable(cols) else cols, np.int64)
            h = hashlib.blake2b(rows.tobytes(), digest_size=16)
            h.update(cols.tobytes())
            key = (len(rows), h.hexdigest())
        key = (tuple(shape), key)
        pat = _PATTERNS.pop(key, None)
        if pat is None:
            pat = cls(rows() if callable(rows) else rows, cols() if callable(cols) else cols, shape,
                      col_order() if callable(col_order) else col_order)
        _PATTERNS[key] = pat  # most recent last
        while len(_PATTERNS) > 32:
            _PATTERNS.pop(next(iter(_PATTERNS)))
        return pat

    def _band_layout(self):
        import scipy.sparse as sps
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        m, n = self.shape
        if self._col_order is not None:
            pc = np.argsort(self._col_order, kind="stable").astype(np.int64)
        else:
            pat = sps.csc_matrix((np.ones(len(self.indices)), self.indices, self.indptr), shape=self.shape)
            g = sps.csr_matrix(pat.T @ pat)
            pc = np.asarray(reverse_cuthill_mckee(g, symmetric_mode=True), np.int64)
        inv_c = np.empty(n, np.int64)
        inv_c[pc] = np.arange(n)
        jn = inv_c[self.entry_cols]
        first_col = np.full(m, n, np.int64)
        np.minimum.at(first_col, self.entry_rows, jn)
        pr = np.argsort(first_col, kind="stable")
        inv_r = np.empty(m, np.int64)
        inv_r[pr] = np.arange(m)
        i_n = inv_r[self.entry_rows]
        kl = int(max(0, np.max(i_n - jn)))
        ku = int(max(0, np.max(jn - i_n)))
        if kl + ku > MAX_BAND and n > 2 * MAX_BAND:
            return None
        ldab = 2 * kl + ku + 1
        # LAPACK band storage, column-major: A[i, j] at ab[kl + ku + i - j, j], i.e. flat j*ldab + kl + ku + i - j
        flat = jn * ldab + (kl + ku + i_n - jn)
        return {"kl": kl, "ku": ku, "rows": pr, "cols": pc, "flat": flat, "ldab": ldab}

    def csc_data(self, data: np.ndarray) -> np.ndarray:
        """Entries in CSC order (duplicates summed)."""
        d = np.asarray(data, float)[self._order]
        return np.add.reduceat(d, self._starts) if self._dups else d

    def _make(self, data):
        import scipy.sparse as sps

        J = sps.csc_matrix((data, self.indices, self.indptr), shape=self.shape, copy=False)
        J._symspiral_pattern = self
        return J

    def matrix(self, data: np.ndarray):
        """The CSC matrix (``scipy.sparse.csc_matrix``) with these entries (in the order given at
        construction).

        scipy's constructor re-validates the index arrays on every call (tens of microseconds, more
        than a small spline's kernels); a matrix of this fixed pattern is instead cloned from a
        validated template with only its data replaced, when that clone is checked once to behave
        like a constructed matrix (otherwise the constructor is used).
        """
        d = self.csc_data(data)
        if self._template is None:
            self._template = self._make(np.zeros(len(self.indices)))
            probe = np.arange(1.0, len(self.indices) + 1.0)
            try:
                ok = _clone(self._template, probe).toarray().tolist() == self._make(probe).toarray().tolist() \
                    if max(self.shape) <= 200 else True
            except Exception:  # noqa: BLE001  (an unexpected scipy layout: use the constructor)
                ok = False
            self._cloning = bool(ok) and isinstance(getattr(self._template, "__dict__", None), dict)
        return _clone(self._template, d) if self._cloning else self._make(d)

    def solve(self, J, rhs: np.ndarray, engine: str = "auto") -> np.ndarray:
        """Solve J x = rhs by banded LU with partial pivoting (J built by :meth:`matrix`).

        The compiled band solver of :func:`_band_solver` when a C compiler is present (LAPACK's
        ``dgbsv`` spends most of its time in per-column BLAS calls on bands this narrow), else
        ``dgbsv``; ``engine="lapack"`` asks for ``dgbsv`` whatever is present.  Raises :class:`SingularJacobian` on a zero pivot.
        """
        b = self.band
        n = self.shape[1]
        buf = np.zeros(n * b["ldab"])
        buf[b["flat"]] = J.data
        y = np.ascontiguousarray(rhs[b["rows"]], dtype=float)
        cfun = _band_solver() if engine != "lapack" else None
        if cfun is not None:
            info = cfun(n, b["kl"], b["ku"], buf.ctypes.data, y.ctypes.data)
        else:
            from scipy.linalg.lapack import dgbsv

            ab = buf.reshape(n, b["ldab"]).T  # Fortran-ordered (ldab, n) view
            _, _, y, info = dgbsv(b["kl"], b["ku"], ab, y, overwrite_ab=1, overwrite_b=1)
        if info != 0:
            raise SingularJacobian(J, None)
        x = np.empty_like(y)
        x[b["cols"]] = y
        return x

    def abs_matvec(self, J, v: np.ndarray) -> np.ndarray:
        """|J| |v| without forming |J|."""
        return np.bincount(self.entry_rows, weights=np.abs(J.data) * np.abs(v)[self.entry_cols],
                           minlength=self.shape[0])


_PATTERNS: dict = {}

_BAND_LU_H = Path(__file__).resolve().parent / "band_lu.h"


def band_lu_source() -> str:
    """The C source of the band LU (``band_lu.h``, package data), shared with the whole-solve engine."""
    return _BAND_LU_H.read_text()


def _band_c() -> str:
    # exported (not static) for ctypes
    return "#define SYMSPIRAL_BAND_API\n" + band_lu_source()


@functools.lru_cache(maxsize=1)
def _band_solver():
    """The compiled band solver (ctypes), or None without a C compiler."""
    import ctypes

    from .cbuild import CompilerNotFound, compile_library

    try:
        lib = ctypes.CDLL(str(compile_library(_band_c(), stem="symspiral_band_solve")))
    except (CompilerNotFound, OSError):
        return None
    f = lib.symspiral_band_solve
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_void_p, ctypes.c_void_p]
    return f


def _clone(template, data):
    J = template.__class__.__new__(template.__class__)
    J.__dict__.update(template.__dict__)
    J.data = data
    return J


def pattern_of(J):
    p = getattr(J, "_symspiral_pattern", None)
    # attributes do not survive scipy operations, so a present one belongs to this very matrix;
    # the checks guard against in-place edits of its structure
    if p is not None and J.shape == p.shape and len(J.indices) == len(p.indices) and J.format == "csc":
        return p
    return None


