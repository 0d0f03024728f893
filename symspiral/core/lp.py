"""Linear programs of the fair step (:mod:`symspiral.core.fit_fair`) on one HiGHS model changed in place.

:func:`scipy.optimize.linprog` builds a fresh HiGHS model for every call and reads its result back
through Python: on the fair step's programs (80 columns, 1,000–2,000 rows) that wrapper cost about as
much CPU time as HiGHS's own solve (validation of every option, a Python loop over the columns for
the bound marginals, the result object).  Here the same model is handed to the HiGHS object that scipy
vendors (``scipy.optimize._highspy._core``, private: its import is guarded, and without it every
program goes through :func:`~scipy.optimize.linprog` with the same options and the same model, so a
program solved from scratch gives the same vertex on both paths), and a cutting-plane loop adds its rows
to the model it has solved, HiGHS starting again from the optimal basis kept (on the linprog path each
round is solved from scratch: where a program is degenerate the two may end at different optimal
vertices, of the same objective).

:class:`Dual` is the fair step's program min c·z subject to A_ub z ≤ b_ub, A_eq z = b_eq and bounds
lo ≤ z ≤ hi, held as its dual (a basis of the columns' size for a tall program):

.. math:: \\max\\; -b_{ub}^T y + b_{eq}^T μ + lo^T α − hi^T β \\quad
          \\text{s.t.}\\; -A_{ub}^T y + A_{eq}^T μ + α − β = c,\\; y, α, β ≥ 0,

solved by the dual simplex with the primal z read from the equality rows' multipliers (−z at the
optimum, by strong duality).  A primal row added is a dual column added: the optimal basis stays
primal feasible for the dual, and the simplex goes on from it.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

__all__ = ["Dual", "solve_dual", "solve_primal", "have_highs"]

try:  # scipy's vendored HiGHS bindings (private; scipy >= 1.15)
    from scipy.optimize._highspy import _core as _hc

    _HIGHS = hasattr(_hc, "_Highs") and hasattr(_hc._Highs, "addCols")
except ImportError:  # pragma: no cover - depends on the scipy installed
    _hc, _HIGHS = None, False

USE_HIGHS = True  # False: every program through scipy.optimize.linprog (the tests compare both)


_CHECKED = [False]


def have_highs() -> bool:
    """Whether programs go to the HiGHS object directly (else through :func:`scipy.optimize.linprog`):
    the bindings import and, on first use, solve a small program as :func:`scipy.optimize.linprog` does
    (a private interface that changed would otherwise fail inside a fit)."""
    global _HIGHS
    if _HIGHS and not _CHECKED[0]:
        _CHECKED[0] = True
        try:
            z = Dual(np.array([1.0, 1.0]), np.array([[-1.0, -2.0]]), np.array([-2.0]), None, None,
                     np.array([[0.0, np.inf], [0.0, 3.0]])).solve()  # min x + y, x + 2y ≥ 2: (0, 1)
            _HIGHS = z is not None and bool(np.allclose(z, [0.0, 1.0], atol=1e-9))
        except Exception:  # noqa: BLE001 - any failure of the private bindings: linprog instead
            _HIGHS = False
    return _HIGHS and USE_HIGHS


def _columns_of_rows(R: np.ndarray, start: int = 0):
    """CSC (starts, indices, values) of the matrix whose columns are the rows of the dense ``R``, its
    first column's entries at offset ``start`` (nonzeros taken row by row: column order)."""
    R = np.ascontiguousarray(R, float)
    nz = R != 0.0
    starts = start + np.concatenate([[0], np.cumsum(np.count_nonzero(nz, axis=1))[:-1]]) if len(R) else np.zeros(0)
    flat = np.flatnonzero(nz)  # (row-major: the nonzeros row by row, as R[nz]; one pass, not np.nonzero's two)
    cols = (flat % R.shape[1]).astype(np.int32) if R.ndim == 2 and R.shape[1] else flat.astype(np.int32)
    return starts.astype(np.int32), cols, R.ravel()[flat]


def _new_highs(presolve: bool, maxiter: Optional[int]):
    """A silent HiGHS object with linprog's options for ``method="highs-ds"`` (the dual simplex)."""
    h = _hc._Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("log_to_console", False)
    h.setOptionValue("presolve", "on" if presolve else "off")
    h.setOptionValue("solver", "simplex")
    # serial: the same pivots as HiGHS's default ("choose"), 7 % less CPU time on the fair step's programs
    h.setOptionValue("parallel", "off")
    h.setOptionValue("simplex_strategy", int(_hc.simplex_constants.SimplexStrategy.kSimplexStrategyDual))
    h.setOptionValue("highs_debug_level", int(_hc.HighsDebugLevel.kHighsDebugLevelNone))
    if maxiter is not None:
        h.setOptionValue("simplex_iteration_limit", int(maxiter))
    return h


def _pass(h, cost, col_lo, col_hi, row_lo, row_hi, starts, index, value) -> bool:
    """The LP min cost·x, row_lo ≤ A x ≤ row_hi, col_lo ≤ x ≤ col_hi (A by CSC) handed to HiGHS ``h``
    through its array interface (a HighsLp's vector members are filled element by element: ten times
    slower on these sizes); False when HiGHS refuses it (a coefficient past its ``large_matrix_value``,
    1e15, or not finite), as linprog's own model error."""
    nc, nr = len(cost), len(row_lo)
    st = h.passModel(nc, nr, len(value), int(_hc.MatrixFormat.kColwise), int(_hc.ObjSense.kMinimize), 0.0,
                     np.ascontiguousarray(cost, float), np.ascontiguousarray(col_lo, float),
                     np.ascontiguousarray(col_hi, float), np.ascontiguousarray(row_lo, float),
                     np.ascontiguousarray(row_hi, float), np.ascontiguousarray(starts, np.int32),
                     np.ascontiguousarray(index, np.int32), np.ascontiguousarray(value, float),
                     np.zeros(nc, np.int32))  # every column continuous
    return st != _hc.HighsStatus.kError


_STATUS = None


def _scipy_status(model_status) -> int:
    """linprog's status for a HiGHS model status: 0 optimal, 1 a limit, 2 infeasible, 3 unbounded, 4 other."""
    global _STATUS
    if _STATUS is None:
        s = _hc.HighsModelStatus
        _STATUS = {s.kOptimal: 0, s.kTimeLimit: 1, s.kIterationLimit: 1, s.kInfeasible: 2, s.kUnbounded: 3,
                   s.kModelError: 2}
    return _STATUS.get(model_status, 4)


class Dual:
    """The program min cost·z, A_ub z ≤ b_ub, A_eq z = b_eq, bounds[:, 0] ≤ z ≤ bounds[:, 1], held as its
    dual (module docstring); :meth:`add_rows` adds rows to A_ub in place, :meth:`solve` solves it from the
    last basis.  Dense blocks are handed over by their nonzeros (the difference rows of a curvature
    pattern, the bounds' unit columns)."""

    def __init__(self, cost, A_ub, b_ub, A_eq, b_eq, bounds):
        self.cost = np.asarray(cost, float)
        self.n = n = len(self.cost)
        self.bounds = np.asarray(bounds, float)
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        fl, fh = np.flatnonzero(np.isfinite(lo)), np.flatnonzero(np.isfinite(hi))
        self.A_eq = None if A_eq is None or len(A_eq) == 0 else np.asarray(A_eq, float)
        self.b_eq = None if self.A_eq is None else np.asarray(b_eq, float)
        k_eq = 0 if self.A_eq is None else self.A_eq.shape[0]
        self._ub = [np.asarray(A_ub, float)]  # the primal's rows, kept for the fallbacks
        self._b = [np.asarray(b_ub, float)]
        m = self._ub[0].shape[0]
        # the dual's columns: y (one per A_ub row), μ (free, one per equality), α (lower bounds), β (upper)
        obj = np.concatenate([self._b[0]] + ([-self.b_eq] if k_eq else []) + [-lo[fl], hi[fh]])
        clo = np.zeros(len(obj))
        clo[m:m + k_eq] = -np.inf
        self._cols = [(-self._ub[0], obj[:m], clo[:m])]
        if k_eq:
            self._cols.append((self.A_eq, obj[m:m + k_eq], clo[m:m + k_eq]))
        eye = np.eye(n)
        self._cols.append((np.vstack([eye[fl], -eye[fh]]), obj[m + k_eq:], clo[m + k_eq:]))
        self.ncols = len(obj)
        self._h = None
        self.iterations = 0  # simplex iterations summed over the solves (0 on the linprog path)
        if have_highs():
            self._h = _new_highs(False, None)
            starts, idx, val = [], [], []
            at = 0
            for R, _, _ in self._cols:
                s, i, v = _columns_of_rows(R, at)
                starts.append(s), idx.append(i), val.append(v)
                at += len(v)
            if not _pass(self._h, obj, np.where(np.isinf(clo), -_hc.kHighsInf, clo),
                         np.full(self.ncols, _hc.kHighsInf), self.cost, self.cost,
                         np.append(np.concatenate(starts), at), np.concatenate(idx), np.concatenate(val)):
                self._h = None  # refused: this program through linprog, whose answer (a model error) it gives

    def add_rows(self, A_rows, b_rows) -> None:
        """Rows a·z ≤ b added to A_ub (columns of the dual, nonbasic at zero in the basis kept)."""
        A_rows, b_rows = np.asarray(A_rows, float), np.asarray(b_rows, float)
        if not len(b_rows):
            return
        self._ub.append(A_rows)
        self._b.append(b_rows)
        self._cols.append((-A_rows, b_rows, np.zeros(len(b_rows))))
        self.ncols += len(b_rows)
        if self._h is not None:
            s, i, v = _columns_of_rows(-A_rows)
            st = self._h.addCols(len(b_rows), b_rows, np.zeros(len(b_rows)), np.full(len(b_rows), _hc.kHighsInf),
                                 len(v), s, i, v)
            if st == _hc.HighsStatus.kError:
                self._h = None  # refused: the whole program (kept in _cols) through linprog from here

    def solve(self) -> Optional[np.ndarray]:
        """The primal optimum z, or None when the program is infeasible.  A dual simplex that stalls on a
        degenerate program (past 5 iterations per row and column in this solve) gives
        way to the primal by interior point."""
        # (no presolve: on these dense, small programs it costs more than it saves); a degenerate program
        # can stall the simplex (seen on the primal: 45,000 iterations on 700 rows)
        limit = 5 * (self.ncols + self.n)
        if self._h is not None:
            h = self._h
            h.setOptionValue("simplex_iteration_limit", int(limit))
            h.run()
            status = _scipy_status(h.getModelStatus())
            self.iterations += int(h.getInfo().simplex_iteration_count)  # (counted per run)
            if status == 0:
                return -np.asarray(h.getSolution().row_dual, float)
        else:
            from scipy.optimize import linprog

            R = np.vstack([c[0] for c in self._cols])
            out = linprog(np.concatenate([c[1] for c in self._cols]), A_eq=R.T, b_eq=self.cost,
                          bounds=np.column_stack([np.concatenate([c[2] for c in self._cols]),
                                                  np.full(self.ncols, np.inf)]),
                          method="highs-ds", options={"presolve": False, "maxiter": limit})
            status = out.status
            if status == 0:
                return -np.asarray(out.eqlin.marginals, float)
        if status in (2, 3):  # the dual infeasible or unbounded: the primal infeasible (its cost is bounded)
            return None
        from scipy.optimize import linprog

        out = linprog(self.cost, A_ub=np.vstack(self._ub), b_ub=np.concatenate(self._b), A_eq=self.A_eq,
                      b_eq=self.b_eq, bounds=self.bounds, method="highs-ipm")
        return out.x if out.status == 0 else None


def solve_dual(cost, A_ub, b_ub, A_eq, b_eq, bounds) -> Optional[np.ndarray]:
    """min cost·z subject to A_ub z ≤ b_ub, A_eq z = b_eq, bounds[:, 0] ≤ z ≤ bounds[:, 1], solved as its
    dual (:class:`Dual`); None when infeasible."""
    return Dual(cost, A_ub, b_ub, A_eq, b_eq, bounds).solve()


def solve_primal(cost, A_ub, b_ub, A_eq, b_eq, bounds) -> Optional[np.ndarray]:
    """min cost·x subject to A_ub x ≤ b_ub, A_eq x = b_eq, bounds[:, 0] ≤ x ≤ bounds[:, 1] as given
    (HiGHS's presolve on, then its dual simplex: linprog's ``method="highs"``); None unless optimal."""
    cost, A_ub, b_ub = np.asarray(cost, float), np.asarray(A_ub, float), np.asarray(b_ub, float)
    bounds = np.asarray(bounds, float)
    if not have_highs():
        from scipy.optimize import linprog

        out = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
        return out.x if out.status == 0 else None
    rows = [A_ub] if A_eq is None else [A_ub, np.asarray(A_eq, float)]
    A = np.vstack(rows)
    inf = _hc.kHighsInf
    lhs = np.concatenate([np.full(len(b_ub), -inf)] + ([] if A_eq is None else [np.asarray(b_eq, float)]))
    rhs = np.concatenate([b_ub] + ([] if A_eq is None else [np.asarray(b_eq, float)]))
    s, i, v = _columns_of_rows(np.ascontiguousarray(A.T))
    h = _new_highs(True, None)
    if not _pass(h, cost, bounds[:, 0], bounds[:, 1], lhs, rhs, np.append(s, len(v)), i, v):
        return None  # refused (linprog's status: a model error)
    h.run()
    if _scipy_status(h.getModelStatus()) != 0:
        return None
    return np.asarray(h.getSolution().col_value, float)
