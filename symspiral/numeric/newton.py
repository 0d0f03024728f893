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

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

__all__ = ["NewtonResult", "SingularJacobian", "newton", "newton_step", "roundoff_floor"]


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
    return float(16 * np.finfo(float).eps * np.max(abs(J) @ np.abs(x)))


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
