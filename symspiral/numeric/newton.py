"""Sparse Newton–Raphson with a minimum-norm step for underdetermined systems (Kuroda et al. eq. (13)).

Square systems: the Newton step solves J δ = −f by sparse LU.  Fewer equations than unknowns: the
minimum-norm step δ = −D (JD)ᵀ((JD)(JD)ᵀ)⁻¹ f, the Moore–Penrose inverse of the column-scaled
Jacobian JD applied to f, with (JD)(JD)ᵀ factored sparse (never a dense pseudo-inverse).  D scales
unknowns of length by a characteristic length, so the step's norm does not mix units.

Safeguards: a step never moves a sign-locked unknown (radii, arclengths) across zero, nor shrinks
it by more than a factor 10 at once (fraction to the boundary); Armijo backtracking on ‖f‖₂; an
iteration cap.  Stopping: ‖f‖∞ ≤ max(tol, floor(x)), ``floor`` the round-off level of the
residuals at x, or a step that no longer reduces ‖f‖ (round-off reached; then ``converged`` tells
whether that level is within the tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

__all__ = ["NewtonResult", "SingularJacobian", "newton"]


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


def _factor(A, x):
    try:
        return spla.splu(sps.csc_matrix(A))
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SingularJacobian(A, x) from exc


def newton_step(J, f, col_scale=None):
    """Newton step for a square J, or the minimum-norm step for a wide J."""
    m, n = J.shape
    if m == n:
        lu = _factor(J, None)
        step = lu.solve(-f)
    elif m < n:
        D = sps.diags(col_scale if col_scale is not None else np.ones(n))
        JD = sps.csr_matrix(J @ D)
        lu = _factor(JD @ JD.T, None)
        step = D @ (JD.T @ lu.solve(-f))
    else:
        raise ValueError(f"overdetermined system: {m} equations for {n} unknowns")
    if not np.all(np.isfinite(step)):
        raise SingularJacobian(J, None)
    return step


def newton(
    fun: Callable,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    maxiter: int = 50,
    col_scale: Optional[np.ndarray] = None,
    sign_locked: Optional[np.ndarray] = None,
    floor: Optional[Callable] = None,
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
    floor : callable, optional
        ``floor(x)`` -> round-off level of ‖f‖∞ at x; the target is ``max(tol, floor(x))``.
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
        target = max(tol, floor(x) if floor is not None else 0.0)
        if not np.isfinite(r):
            msg = "residual is not finite"
            break
        if r <= target:
            return NewtonResult(x, True, it, r, history, "converged")
        if it >= maxiter:
            msg = f"iteration cap ({maxiter}) reached"
            break
        try:
            step = newton_step(J, f, col_scale)
        except SingularJacobian as exc:
            exc.x = x
            raise
        # fraction to the boundary: locked unknowns keep their sign and shrink at most 10x
        alpha = 1.0
        shrink = lock & (step * x < 0)
        if np.any(shrink):
            alpha = min(1.0, float(np.min(0.9 * np.abs(x[shrink]) / np.abs(step[shrink]))))
        norm0 = float(np.linalg.norm(f))
        accepted = False
        for _ in range(40):
            xt = x + alpha * step
            ft, Jt = fun(xt)
            nt = float(np.linalg.norm(ft))
            if np.isfinite(nt) and nt <= (1.0 - 1e-4 * alpha) * norm0:
                accepted = True
                break
            alpha *= 0.5
        it += 1
        if not accepted:
            msg = "no step reduces the residual (round-off level reached or a poor start)"
            break
        x, f, J = xt, ft, Jt
    r = history[-1]
    target = max(tol, floor(x) if floor is not None else 0.0)
    return NewtonResult(x, r <= target, it, r, history, msg)
