"""Sparse Newton–Raphson with a minimum-norm step for underdetermined systems (Kuroda et al. eq. (13)).

Square systems: the Newton step solves J δ = −f by sparse LU.  Fewer equations than unknowns: the
minimum-norm step δ = −D (JD)ᵀ((JD)(JD)ᵀ)⁻¹ f, the Moore–Penrose inverse of the column-scaled
Jacobian JD applied to f, computed from the sparse augmented system [[I, (JD)ᵀ], [JD, 0]] (never
a dense pseudo-inverse, and without squaring the condition number as (JD)(JD)ᵀ would).  D scales
unknowns of length by a characteristic length, so the step's norm does not mix units.

Safeguards: a step never moves a sign-locked unknown (radii, arclengths) across zero, nor shrinks
it by more than a factor 10 at once (fraction to the boundary); Armijo backtracking on ‖f‖₂ down
to α = 2⁻¹², then Levenberg–Marquardt steps of growing damping when no Newton step passes; an
iteration cap.  Stopping: ‖f‖∞ ≤ max(tol, floor), where floor = 16 eps max_i (|J| |x|)_i is the change in
f that rounding x to double precision alone causes (it grows with |θ| on long spirals and with
ρ/Δs on nearly straight spans, where a fixed tolerance would never be met); or a step that no
longer reduces ‖f‖ (then ``converged`` tells whether that level is within the target).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

__all__ = ["FixedPattern", "NewtonResult", "SingularJacobian", "newton", "newton_step", "roundoff_floor"]

#: widest band (kl + ku) solved by LAPACK's banded LU; wider patterns use sparse LU
MAX_BAND = 64


class SingularJacobian(RuntimeError):
    """The Jacobian (or JJᵀ) is singular at ``x``; ``J`` is kept for diagnosis."""

    def __init__(self, J, x):
        super().__init__("singular Jacobian")
        self.J, self.x = J, x


@dataclass
class NewtonResult:
    """Outcome of :func:`newton`: the iterate, the history of ‖f‖∞, and why it stopped."""

    x: np.ndarray
    converged: bool
    iterations: int
    residual: float
    history: list = field(default_factory=list)
    message: str = ""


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
    """

    def __init__(self, rows, cols, shape):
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
    def cached(cls, rows, cols, shape) -> "FixedPattern":
        """The pattern of these entries, shared by every system of the same structure in this process
        (repeated solves of one size, an editor dragging points) so the band layout is found once."""
        import hashlib

        rows = np.ascontiguousarray(rows, np.int64)
        cols = np.ascontiguousarray(cols, np.int64)
        h = hashlib.blake2b(rows.tobytes(), digest_size=16)
        h.update(cols.tobytes())
        key = (tuple(shape), len(rows), h.hexdigest())
        pat = _PATTERNS.pop(key, None)
        if pat is None:
            pat = cls(rows, cols, shape)
        _PATTERNS[key] = pat  # most recent last
        while len(_PATTERNS) > 32:
            _PATTERNS.pop(next(iter(_PATTERNS)))
        return pat

    def _band_layout(self):
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        m, n = self.shape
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
        J = sps.csc_matrix((data, self.indices, self.indptr), shape=self.shape, copy=False)
        J._symspiral_pattern = self
        return J

    def matrix(self, data: np.ndarray) -> sps.csc_matrix:
        """The CSC matrix with these entries (in the order given at construction).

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

    def solve(self, J, rhs: np.ndarray) -> np.ndarray:
        """Solve J x = rhs by banded LU with partial pivoting (J built by :meth:`matrix`).

        The compiled band solver of :func:`_band_solver` when a C compiler is present (LAPACK's
        ``dgbsv`` spends most of its time in per-column BLAS calls on bands this narrow), else
        ``dgbsv``.  Raises :class:`SingularJacobian` on a zero pivot.
        """
        b = self.band
        n = self.shape[1]
        buf = np.zeros(n * b["ldab"])
        buf[b["flat"]] = J.data
        y = np.ascontiguousarray(rhs[b["rows"]], dtype=float)
        cfun = _band_solver()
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

_BAND_C = r"""
#include <math.h>
#include <stdint.h>
/* Banded LU with partial pivoting and the solve, in place (LAPACK dgbsv storage, column-major,
   ldab = 2 kl + ku + 1, A(i, j) at ab[kl + ku + i - j + j*ldab]; rows 0..kl-1 hold the fill-in).
   The right-hand side is eliminated along.  Returns 0, or j + 1 when pivot j is zero. */
#define A(i, j) ab[kv + (i) - (j) + (j) * ldab]
int symspiral_band_solve(int64_t n, int64_t kl, int64_t ku, double *ab, double *b)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1;
    int64_t ju = 0;
    for (int64_t j = 0; j < n; ++j) {
        int64_t km = kl < n - 1 - j ? kl : n - 1 - j;
        int64_t p = 0;
        double amax = fabs(A(j, j));
        for (int64_t r = 1; r <= km; ++r)
            if (fabs(A(j + r, j)) > amax) { amax = fabs(A(j + r, j)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        int64_t jl = j + ku + p < n - 1 ? j + ku + p : n - 1;
        if (jl > ju) ju = jl;
        if (p) {
            for (int64_t c = j; c <= ju; ++c) { double t = A(j, c); A(j, c) = A(j + p, c); A(j + p, c) = t; }
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;
        }
        const double piv = A(j, j);
        for (int64_t r = 1; r <= km; ++r) {
            const double l = A(j + r, j) / piv;
            A(j + r, j) = l;
            for (int64_t c = j + 1; c <= ju; ++c) A(j + r, c) -= l * A(j, c);
            b[j + r] -= l * b[j];
        }
    }
    for (int64_t j = n - 1; j >= 0; --j) {
        double s = b[j];
        int64_t cmax = j + kv < n - 1 ? j + kv : n - 1;
        for (int64_t c = j + 1; c <= cmax; ++c) s -= A(j, c) * b[c];
        b[j] = s / A(j, j);
    }
    return 0;
}
"""


@functools.lru_cache(maxsize=1)
def _band_solver():
    """The compiled band solver (ctypes), or None without a C compiler."""
    import ctypes

    from .cbuild import CompilerNotFound, compile_library

    try:
        lib = ctypes.CDLL(str(compile_library(_BAND_C, stem="symspiral_band_solve")))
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


def _pattern(J):
    p = getattr(J, "_symspiral_pattern", None)
    # attributes do not survive scipy operations, so a present one belongs to this very matrix;
    # the checks guard against in-place edits of its structure
    if p is not None and J.shape == p.shape and len(J.indices) == len(p.indices) and J.format == "csc":
        return p
    return None


def _factor(A, x):
    try:
        return spla.splu(sps.csc_matrix(A))
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SingularJacobian(A, x) from exc


def newton_step(J, f, col_scale=None):
    """Newton step for a square J, or the minimum-norm step for a wide J."""
    m, n = J.shape
    pat = _pattern(J) if m == n else None
    if pat is not None and pat.band is not None:
        step = pat.solve(J, -np.asarray(f, float))
    elif m == n:
        lu = _factor(J, None)
        step = lu.solve(-f)
    elif m < n:
        # minimum-norm step z of JD z = -f from the augmented system [[I, (JD)ᵀ], [JD, 0]]:
        # its condition is that of JD, where the normal equations (JD)(JD)ᵀ would square it
        d = col_scale if col_scale is not None else np.ones(n)
        JD = sps.csr_matrix(J @ sps.diags(d))
        K = sps.bmat([[sps.identity(n), JD.T], [JD, None]], format="csc")
        lu = _factor(K, None)
        z = lu.solve(np.concatenate([np.zeros(n), -f]))[:n]
        step = d * z
    else:
        raise ValueError(f"overdetermined system: {m} equations for {n} unknowns")
    if not np.all(np.isfinite(step)):
        raise SingularJacobian(J, None)
    return step


def _line_search(fun, x, f, step, lock, norm0, min_alpha):
    """Backtracking from α = 1 (halving to ``min_alpha``) with the fraction-to-boundary rule:
    locked unknowns keep their sign and shrink at most 10× in one step.  Armijo test on ‖f‖₂."""
    alpha = 1.0
    shrink = lock & (step * x < 0)
    if np.any(shrink):
        alpha = min(1.0, float(np.min(0.9 * np.abs(x[shrink]) / np.abs(step[shrink]))))
    while True:
        xt = x + alpha * step
        ft, Jt = fun(xt)
        nt = float(np.linalg.norm(ft))
        if np.isfinite(nt) and nt <= (1.0 - 1e-4 * alpha) * norm0:
            return True, xt, ft, Jt, alpha
        alpha *= 0.5
        if alpha < min_alpha * 0.999 or alpha < 1e-12:
            return False, x, f, None, 0.0


def _lm_search(fun, x, f, J, col_scale, lock, norm0, tries):
    """Levenberg–Marquardt steps δ = −D Aᵀ(AAᵀ + λI)⁻¹ f, A = JD, for growing λ; the first that
    passes the Armijo test (full step) is taken.  As λ → 0 this is the Newton / minimum-norm step."""
    d = col_scale if col_scale is not None else np.ones(len(x))
    A = sps.csr_matrix(J @ sps.diags(d))
    AAt = sps.csc_matrix(A @ A.T)
    lam = 1e-3 * max(float(AAt.diagonal().max()), 1e-300)
    eye = sps.identity(AAt.shape[0], format="csc")
    for _ in range(tries):
        lu = _factor(AAt + lam * eye, x)
        step = d * (A.T @ lu.solve(-f))
        ok, xt, ft, Jt, _ = _line_search(fun, x, f, step, lock, norm0, min_alpha=1.0)
        if ok:
            return True, xt, ft, Jt
        lam *= 4.0
    return False, x, f, None


def roundoff_floor(J, x) -> float:
    """16 eps max_i Σ_j |J_ij| |x_j|: the residual's uncertainty from rounding x alone."""
    if J.shape[0] == 0:
        return 0.0
    pat = _pattern(J)
    ax = pat.abs_matvec(J, x) if pat is not None else abs(J) @ np.abs(x)
    return float(16 * np.finfo(float).eps * np.max(ax))


def newton(
    fun: Callable,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    maxiter: int = 50,
    col_scale: Optional[np.ndarray] = None,
    sign_locked: Optional[np.ndarray] = None,
    callback: Optional[Callable] = None,
) -> NewtonResult:
    """Solve ``f(x) = 0`` by damped Newton.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (f, J)`` with ``f`` of shape (m,) and ``J`` a scipy sparse (m, n) matrix.
    x0 : ndarray, shape (n,)
    tol : float
        Target for ‖f‖∞.
    maxiter : int
        Cap on Newton steps.
    col_scale : ndarray, optional
        Characteristic size of each unknown (the D of the minimum-norm step).
    sign_locked : ndarray of bool, optional
        Unknowns whose sign must not change (and that may not shrink by more than 10× a step).
    callback : callable, optional
        Called as ``callback(iteration, x, residual)`` after each evaluation.

    Raises
    ------
    SingularJacobian
        When a step cannot be computed; the caller names the dependent equations.
    """
    x = np.array(x0, dtype=float)
    lock = np.zeros(len(x), bool) if sign_locked is None else np.asarray(sign_locked, bool)
    f, J = fun(x)
    history = []
    it = 0
    msg = ""
    while True:
        r = float(np.max(np.abs(f))) if len(f) else 0.0
        history.append(r)
        if callback is not None:
            callback(it, x, r)
        target = max(tol, roundoff_floor(J, x))
        if not np.isfinite(r):
            msg = "residual is not finite"
            break
        if r <= target:
            # polish to round-off: full steps while each at least halves the residual
            floor = roundoff_floor(J, x)
            for _ in range(3):
                if r <= floor or it >= maxiter:
                    break
                try:
                    xt = x + newton_step(J, f, col_scale)
                except SingularJacobian:
                    break
                ft, Jt = fun(xt)
                rt = float(np.max(np.abs(ft)))
                if not rt <= 0.5 * r:
                    break
                x, f, J, r = xt, ft, Jt, rt
                it += 1
                history.append(r)
            return NewtonResult(x, True, it, r, history, "converged")
        if it >= maxiter:
            msg = f"iteration cap ({maxiter}) reached"
            break
        try:
            step = newton_step(J, f, col_scale)
        except SingularJacobian as exc:
            exc.x = x
            raise
        norm0 = float(np.linalg.norm(f))
        accepted, xt, ft, Jt, alpha = _line_search(fun, x, f, step, lock, norm0, min_alpha=2.0**-12)
        if not accepted:
            # the Newton direction is too nonlinear to follow: Levenberg–Marquardt steps instead
            accepted, xt, ft, Jt = _lm_search(fun, x, f, J, col_scale, lock, norm0, 30)
        it += 1
        if not accepted:
            msg = "no step reduces the residual (round-off level reached or a poor start)"
            break
        x, f, J = xt, ft, Jt
    r = history[-1]
    target = max(tol, roundoff_floor(J, x))
    return NewtonResult(x, r <= target, it, r, history, msg)
