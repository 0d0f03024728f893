"""One damped Newton–Raphson for every solve (Kuroda et al. 1998, eq. (13)): single systems, stacked
batches of independent systems, any precision.

The loop is written once; what varies is given to it:

* the **linear step** (:class:`SparseStep`: banded LU on the fixed pattern, sparse LU, or the
  minimum-norm step for fewer equations than unknowns; a dense or banded mpmath step for
  verification), an object with ``step(J, f)``, ``abs_matvec(J, x)`` and, optionally,
  ``lm_step(J, f, lam)``;
* the **blocks**: a stacked batch of independent splines is one block-diagonal system; stopping,
  fraction to the boundary, line search and polish are per block, with masks, so a block that is
  done stops moving and one that fails is reported without stopping the others;
* the **arithmetic**: float64 arrays, or numpy object arrays of mpmath numbers (``eps`` and
  ``sqrt`` of the working precision are arguments).

Square systems: the Newton step solves J δ = −f.  Fewer equations than unknowns: the minimum-norm
step δ = −D (JD)ᵀ((JD)(JD)ᵀ)⁻¹ f of the column-scaled Jacobian JD (D: the unknowns'
characteristic sizes, so the step's norm does not mix units), from the sparse augmented system
[[I, (JD)ᵀ], [JD, 0]] (the condition of JD, where (JD)(JD)ᵀ would square it).

Safeguards: a step never moves a sign-locked unknown (radii, arclengths) across zero, nor shrinks it
by more than a factor 10 at once (fraction to the boundary); Armijo backtracking on ‖f‖₂ down to
α = 2⁻¹²; for a single system, Levenberg–Marquardt steps of growing damping when no Newton step
passes.  Stopping: ‖f‖∞ ≤ max(tol, floor), floor = 16 eps maxᵢ (|J| |x|)ᵢ, the change in f that
rounding x alone causes (it grows with |θ| on long spirals and with ρ/Δs on nearly straight spans,
where a fixed tolerance would never be met); then a polish of at most three full steps while each
at least halves the residual.

Finish (float64 only): the floor is global, so a row whose own T_i = (|J| |x|)_i is far below the
largest (a short span in a large contour) can be accepted far above its own rounding level, which
:func:`symspiral.verify.verify` judges row by row (|f_i| ≤ 4 u T_i, u = eps/2, its T_i ≥ (|J| |x|)_i).
While some row has |f_i| > :data:`FINISH_LEVEL` eps (|J| |x|)_i, full Newton steps follow, each kept
only if it lowers that largest ratio, at most ``max_polish``, none after one that does not halve it
(the double rows' own rounding reached).  Their steps are not counted in ``iterations`` and
``history`` (those stay the converged iterate's, as the compiled engine's ``ws_finish``).  An iterate
already at its rows' rounding takes no step: its bits are unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from .band import MAX_BAND, FixedPattern, SingularJacobian, pattern_of

__all__ = ["FixedPattern", "MAX_BAND", "NewtonResult", "SingularJacobian", "SparseStep", "newton", "newton_step",
           "roundoff_floor"]

_EPS = float(np.finfo(float).eps)

#: the finish's level, in units of eps (|J| |x|)_i.  verify's bound is |f_i| <= 4 u T_i with u = eps / 2
#: and T_i = sum_j |df_i/du_j| |u_j| + sum_k |df_i/dd_k| |d_k| + M_i (the data's terms and M_i = 1 on a
#: span's chord rows, units on constraint rows: verify.verdict._row_terms), so T_i >= (|J| |x|)_i and
#: 2 eps (|J| |x|)_i <= 4 u T_i: a row under this level meets verify's bound in double arithmetic.
#: Not lower: (|J| |x|)_i lacks the data's terms, and a lower level had chased the rows' own rounding
#: (79 general log-spiral solves, open, closed, reduced and wide: level 1 changed the bits of 32, level 2
#: of 12, all 12 verifying).
FINISH_LEVEL = 2.0
#: Newton's last step final: the next would change the rows by about r1^3 / r0^2 (quadratic contraction
#: estimated from the two steps before), below a thousandth of u on rows of order 1: no finish
#: (core.solver.finish_needed reads it; the engine's ws_finish_needed is the same rule)
_FINAL = 1e-19
#: a row this many eps (|J| |x|)_i above its rounding is not the solution rounded to doubles, whatever the
#: history says (its max |f| may come from rows of other sizes: a clothoid's κ row in 1/length at 1e-8 scale
#: is 1e8 times a chord row); at a rounded solution the ratio is a few units
_FAR_ABOVE = 1e3


def last_step_final(hist, chord: bool = False) -> bool:
    """Whether the history (max |f| after each step) shows the last step final: a full step (it cut the
    residual a thousandfold) after which the next would move the rows by r1³/r0² ≤ 1e-19 (r0, r1 the
    two residuals before the last), i.e. the iterate is the solution rounded to doubles; False with
    fewer than three residuals (no estimate).  ``chord``: the last step reused the factors of the step
    before (a chord step; the compiled engine's below rows of 1e-10, never this module's Newton), whose
    contraction is linear: its rows are about |J_old − J| |s| ≈ r1²/r0 (the step before's contraction
    r1/r0 continued), which is taken instead of r1³/r0²."""
    if len(hist) < 3:
        return False
    r0, r1, r2 = (float(v) for v in hist[-3:])
    if not (r0 > 0.0 and r1 < r0 and r2 <= 1e-3 * r1):
        return False
    q = r1 / r0
    return (q if chord else q * q) * r1 <= _FINAL


@dataclass
class NewtonResult:
    """Outcome of :func:`newton`: the iterate, the history of ‖f‖∞, and why it stopped.

    For a stacked batch (``blocks=``) ``converged``, ``iterations``, ``residual`` and ``history`` are
    per block (arrays and a list of lists) and ``failed`` marks the blocks whose iteration broke down.
    """

    x: np.ndarray
    converged: bool
    iterations: int
    residual: float
    history: list = field(default_factory=list)
    message: str = ""
    failed: Optional[np.ndarray] = None


# ----------------------------------------------------------------------------- linear steps
def _factor(A, x):
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla

    try:
        return spla.splu(sps.csc_matrix(A))
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SingularJacobian(A, x) from exc


def newton_step(J, f, col_scale=None, engine: str = "auto"):
    """Newton step for a square J (banded LU on its fixed pattern, else sparse LU), or the
    minimum-norm step for a wide J."""
    import scipy.sparse as sps

    m, n = J.shape
    pat = pattern_of(J) if m == n else None
    if pat is not None and pat.band is not None:
        step = pat.solve(J, -np.asarray(f, float), engine=engine)
    elif m == n:
        lu = _factor(J, None)
        step = lu.solve(-f)
    elif m < n:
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


class SparseStep:
    """The double-precision linear step on scipy sparse Jacobians.

    Parameters
    ----------
    col_scale : ndarray, optional
        Characteristic size of each unknown (the D of the minimum-norm and LM steps).
    engine : {"auto", "lapack"}
        Band LU: the compiled solver where present (``"auto"``), or LAPACK's ``dgbsv``.
    """

    def __init__(self, col_scale=None, engine: str = "auto"):
        self.col_scale = col_scale
        self.engine = engine

    def step(self, J, f):
        return newton_step(J, f, self.col_scale, self.engine)

    @staticmethod
    def abs_matvec(J, x):
        pat = pattern_of(J)
        return pat.abs_matvec(J, x) if pat is not None else abs(J) @ np.abs(x)

    def lm_prepare(self, J):
        """What :meth:`lm_step` computes from ``J`` alone, whatever λ: ``(d, A, AAᵀ, max diag(AAᵀ), I)``.
        A search over λ at one iterate (:func:`_lm_search`) makes it once: the same numbers as
        computing it in every step (on 10 points these products were 0.6 of a step's 0.8 ms)."""
        import scipy.sparse as sps
        d = self.col_scale if self.col_scale is not None else np.ones(J.shape[1])
        A = sps.csr_matrix(J @ sps.diags(d))
        AAt = sps.csc_matrix(A @ A.T)
        return d, A, AAt, max(float(AAt.diagonal().max()), 1e-300), sps.identity(AAt.shape[0], format="csc")

    def lm_step(self, J, f, lam_rel, prepared=None):
        """δ = −D Aᵀ(AAᵀ + λI)⁻¹ f, A = JD, λ = lam_rel · max diag(AAᵀ); ``prepared``: :meth:`lm_prepare`'s
        tuple for this ``J``."""
        d, A, AAt, big, eye = prepared if prepared is not None else self.lm_prepare(J)
        lam = lam_rel * big
        lu = _factor(AAt + lam * eye, None)
        return d * (A.T @ lu.solve(-f))


def _row_ratio(f, ax, eps, B) -> np.ndarray:
    """Per block max_i |f_i| / (eps (|J| |x|)_i) (``ax`` the row sums): a zero row counts 0, a nonzero
    row with no rounding term (or a value not finite) infinity."""
    a = np.abs(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = a / (eps * ax)
    q[a == 0] = 0.0
    q[~np.isfinite(q)] = np.inf
    return B.max(q)


def roundoff_floor(J, x, solver=None, eps: float = _EPS) -> float:
    """16 eps max_i Σ_j |J_ij| |x_j|: the residual's uncertainty from rounding x alone."""
    if J.shape[0] == 0:
        return 0.0
    ax = (solver or SparseStep).abs_matvec(J, x)
    return 16 * eps * np.max(ax)


# ----------------------------------------------------------------------------- blocks
class _Blocks:
    """Per-block reductions over rows and columns (one block: plain reductions)."""

    def __init__(self, blocks, m, n):
        if blocks is None:
            self.K, self.rows, self.cols = 1, None, None
        else:
            self.rows, self.cols = np.asarray(blocks[0]), np.asarray(blocks[1])
            self.K = int(blocks[2])
        self.single = self.rows is None

    def max(self, v):
        if self.single:
            return np.array([np.max(v)]) if len(v) else np.zeros(1)
        out = np.zeros(self.K)
        np.maximum.at(out, self.rows, v)
        return out

    def norm2(self, f, sqrt):
        if self.single:
            return np.array([sqrt((f * f).sum())])
        return np.sqrt(np.bincount(self.rows, weights=f * f, minlength=self.K))

    def min_cols(self, v):
        if self.single:
            return np.array([np.min(v)]) if len(v) else np.array([np.inf])
        out = np.full(self.K, np.inf)
        np.minimum.at(out, self.cols, v)
        return out

    def on_cols(self, per_block):
        return per_block[0] if self.single else per_block[self.cols]

    def on_rows(self, per_block):
        return per_block[0] if self.single else per_block[self.rows]


def _finite(v):
    try:
        return np.isfinite(v)
    except TypeError:  # object arrays of mpmath numbers
        return np.array([bool(abs(x) < float("inf")) for x in np.ravel(v)]).reshape(np.shape(v))


def newton(
    fun: Callable,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    maxiter: int = 50,
    col_scale: Optional[np.ndarray] = None,
    sign_locked: Optional[np.ndarray] = None,
    callback: Optional[Callable] = None,
    solver=None,
    blocks=None,
    eps: float = _EPS,
    sqrt: Callable = np.sqrt,
    lm: bool = True,
    max_polish: int = 3,
) -> NewtonResult:
    """Solve ``f(x) = 0`` by damped Newton.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (f, J)``: ``f`` of shape (m,), ``J`` in the form ``solver`` takes (scipy sparse
        for :class:`SparseStep`).
    x0 : ndarray, shape (n,)
    tol : float
        Target for ‖f‖∞ (per block).
    maxiter : int
        Cap on Newton steps (per block).
    col_scale : ndarray, optional
        Characteristic size of each unknown (the D of the minimum-norm step).
    sign_locked : ndarray of bool, optional
        Unknowns whose sign must not change (and that may not shrink by more than 10× a step).
    callback : callable, optional
        ``callback(iteration, x, residual)`` after each evaluation (single systems).
    solver : object, optional
        The linear step (default :class:`SparseStep` with ``col_scale``).
    blocks : (row_block, col_block, K), optional
        Block index of every row and every unknown of a block-diagonal system of K independent
        systems; stopping, line search and polish are then per block.
    eps, sqrt
        Unit round-off and square root of the arithmetic (float64 by default; mpmath's for
        object arrays of mpmath numbers).
    lm : bool
        Levenberg–Marquardt steps when no Newton step passes the line search (single systems with
        a solver that has ``lm_step``).
    max_polish : int
        Full steps after convergence while each at least halves the residual; in float64, also the cap
        on the finish's steps (module docstring; 0: no finish).

    Raises
    ------
    SingularJacobian
        When a step cannot be computed for a single system (the caller names the dependent
        equations); in a batch the singular block is marked failed instead.
    """
    solver = solver if solver is not None else SparseStep(col_scale)
    x = np.array(x0, dtype=object if np.asarray(x0).dtype == object else float)
    n = len(x)
    lock = np.zeros(n, bool) if sign_locked is None else np.asarray(sign_locked, bool)
    f, J = fun(x)
    B = _Blocks(blocks, len(f), n)
    K = B.K
    done = np.zeros(K, bool)
    failed = np.zeros(K, bool)
    polish = np.full(K, -1)  # ≥ 0: polishing steps taken after convergence
    its = np.zeros(K, int)
    r = B.max(np.abs(f))
    hist: list = [[r[k]] for k in range(K)]
    msg = ""
    # the finish (module docstring): float64 rows only (an mpmath Newton's rows have no such rounding)
    can_finish = x.dtype != object and max_polish > 0 and len(f) > 0
    fmode = np.zeros(K, bool)  # blocks in the finish
    fsteps = np.zeros(K, int)
    fstop = np.zeros(K, bool)  # the last finish step met the rows' own rounding
    q = np.zeros(K)  # the finish's ratio at x (where it is computed)
    r_conv = r.copy()  # the residual of the converged iterate, reported after a finish
    if callback is not None:
        callback(0, x, r[0])
    while True:
        ax = solver.abs_matvec(J, x) if len(f) else None
        floor = 16 * eps * B.max(ax) if len(f) else np.zeros(K)
        # a Jacobian with an infinite entry (a radius family's span with an end radius under its closed
        # forms' rounding) has no rounding floor: tol alone judges it (an infinite floor had passed any residual)
        floor = np.where(_finite(floor), floor, 0)
        bad = ~_finite(r)
        if bad.any() and B.single:
            msg = "residual is not finite"
        failed |= bad & ~done
        newly = ~done & ~failed & (polish < 0) & (r <= np.maximum(tol, floor))
        polish[newly] = 0
        fin = (polish >= 0) & ~done & ~fmode & ((r <= floor) | (polish >= max_polish) | (its >= maxiter))
        if can_finish:
            # where the global floor is met, or the finish goes on: rows above their own rounding level
            ask = (fin & (r <= floor)) | (fmode & ~done & ~failed)
            if ask.any():
                q = np.where(ask, _row_ratio(f, ax, eps, B), 0.0)
                for k in np.flatnonzero(ask & ~fmode):
                    # the history's estimate holds for rows of one size; a row far above its own rounding
                    # (a constraint row in 1/length at tiny scale had set r0) says the step was not final
                    ask[k] = q[k] > _FAR_ABOVE or not last_step_final(hist[k])
                q = np.where(ask, q, 0.0)
            if ask.any():
                go = ask & (q > FINISH_LEVEL) & (fsteps < max_polish) & ~fstop
                r_conv[go & ~fmode] = r[go & ~fmode]
                done |= (fin | fmode) & ~go
                fin &= ~go
                fmode |= go
        done |= fin
        capped = ~done & ~failed & (polish < 0) & (its >= maxiter)
        if capped.any() and B.single:
            msg = f"iteration cap ({maxiter}) reached"
        failed |= capped
        active = ~done & ~failed
        if not active.any():
            break
        pol = active & (polish >= 0)
        try:
            step = solver.step(J, f)
        except SingularJacobian as exc:
            if pol.all():  # a singular polish step: stop where it is
                done |= pol
                continue
            if B.single:
                exc.x = x
                raise
            step = _blockwise_steps(solver, J, f, B, active, failed)
            active = ~done & ~failed
            pol &= active
            if not active.any():
                break
        if not B.single:
            step[~active[B.cols]] = 0.0
        # fraction to the boundary, per block (not while polishing: full steps only)
        alpha = np.ones(K)
        shrink = lock & (step * x < 0)
        if not B.single:
            shrink &= active[B.cols]
        if shrink.any():
            ratio = np.full(n, np.inf)
            ratio[shrink] = 0.9 * np.abs(x[shrink] / step[shrink]).astype(float)
            alpha = np.minimum(1.0, B.min_cols(ratio))
            alpha[pol] = 1.0
        norm0 = B.norm2(f, sqrt)
        pending = active.copy()
        accepted = np.zeros(K, bool)
        x_new, f_new = x.copy(), f.copy()
        J_last, consistent = None, None
        while pending.any():
            xt = x + B.on_cols(alpha * pending) * step
            try:
                ft, Jt = fun(xt)
                nt, rt = B.norm2(ft, sqrt), B.max(np.abs(ft))
                fin_t = _finite(nt)
            except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
                ft = Jt = None
                nt = rt = np.zeros(K)
                fin_t = np.zeros(K, bool)
            ok = pending & fin_t & np.where(pol, rt <= 0.5 * r, nt <= (1.0 - 1e-4 * alpha) * norm0)
            ftry = pending & fmode
            if ftry.any():  # a finish step is kept where it lowers the largest row ratio; after one that
                # does not halve it the rows' own rounding is met (a step from a truncated iterate contracts
                # far more), and the finish stops there (as the engine's ws_finish)
                qt = _row_ratio(ft, solver.abs_matvec(Jt, xt), eps, B) if ft is not None else np.full(K, np.inf)
                ok = np.where(ftry, fin_t & (qt < q), ok)
                fstop |= ok & ftry & (qt > 0.5 * q)
            if B.single:
                if ok[0]:
                    x_new, f_new, J_last, consistent = xt, ft, Jt, True
            else:
                if consistent is None:  # every block took its first trial: ft, Jt hold at the new point
                    consistent = bool(np.array_equal(ok, pending))
                    J_last = Jt
                x_new[ok[B.cols]] = xt[ok[B.cols]]
                f_new[ok[B.rows]] = ft[ok[B.rows]]
            accepted |= ok
            stop_pol = pending & pol & ~ok  # a polish step that does not halve: done where it is
            done |= stop_pol
            pending &= ~ok & ~stop_pol
            alpha[pending] *= 0.5
            gave_up = pending & (alpha < 2.0**-12 * 0.999)
            pending &= ~gave_up
            if gave_up.any():
                if B.single and lm and hasattr(solver, "lm_step"):
                    lm_ok, x_lm, f_lm, J_lm = _lm_search(fun, solver, x, f, J, lock, norm0[0], 30, sqrt)
                    if lm_ok:
                        accepted[:] = True
                        x_new, f_new, J_last, consistent = x_lm, f_lm, J_lm, True
                        continue
                failed |= gave_up
                if B.single:
                    msg = "no step reduces the residual (round-off level reached or a poor start)"
        counted = accepted & ~fmode  # the finish's steps are not Newton's figures
        its[counted] += 1
        polish[counted & pol] += 1
        fsteps[accepted & fmode] += 1
        x = x_new
        if consistent and J_last is not None:
            f, J = f_new, J_last
        else:
            f, J = fun(x)
        r = B.max(np.abs(f))
        for k in np.flatnonzero(counted):
            hist[k].append(r[k])
        if callback is not None and counted.any():
            callback(int(its[0]), x, r[0])
    conv = done & ~failed
    r = np.where(fmode, r_conv, r)  # a finished block reports its converged iterate's residual
    if B.single:
        if conv[0]:
            msg = "converged"
        return NewtonResult(x, bool(conv[0]), int(its[0]), r[0], hist[0], msg)
    return NewtonResult(x, conv, its, r, hist, "", failed)


def _lm_search(fun, solver, x, f, J, lock, norm0, tries, sqrt):
    """Levenberg–Marquardt steps for growing λ; the first that passes the Armijo test (full step)
    is taken.  As λ → 0 this is the Newton / minimum-norm step.

    The search ends early where no larger λ can pass (:func:`_lm_hopeless`: an iterate near a minimum
    of ‖f‖ that is no root, where the tries would go on to λ = 4²⁹·10⁻³ with ever smaller steps); it
    takes the tries it would have taken otherwise, so the solve is the same."""
    lam = 1e-3
    # the products of J that do not depend on λ, once for the search (a solver without lm_prepare: each step)
    prepared = solver.lm_prepare(J) if hasattr(solver, "lm_prepare") else None
    for _ in range(tries):
        try:
            step = solver.lm_step(J, f, lam) if prepared is None else solver.lm_step(J, f, lam, prepared)
        except SingularJacobian:
            lam *= 4.0
            continue
        shrink = lock & (step * x < 0)
        alpha = 1.0
        if np.any(shrink):
            alpha = min(1.0, float(np.min(0.9 * np.abs(x[shrink] / step[shrink]))))
        xt = x + alpha * step
        try:
            ft, Jt = fun(xt)
        except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            lam *= 4.0
            continue
        nt = sqrt((ft * ft).sum())
        if bool(_finite(np.array([nt]))[0]) and nt <= (1.0 - 1e-4 * alpha) * norm0:
            return True, xt, ft, Jt
        if alpha == 1.0 and _lm_hopeless(f, J, step, nt, norm0):
            break
        lam *= 4.0
    return False, x, f, None


def _lm_hopeless(f, J, step, nt: float, norm0: float) -> bool:
    """Whether no LM step for a larger λ than that of ``step`` (which failed the Armijo test at its full
    length, ‖f(x + δ)‖ = ``nt``) can pass it, at any fraction α of its length.

    The linear model of the step: f + Jδ(λ) = Σ λ/(σᵢ² + λ) (uᵢᵀf) uᵢ in the singular basis of A = JD
    (δ = −D Aᵀ(AAᵀ + λI)⁻¹ f), so the model's decrease of ‖f‖² along αδ is 2αa − α²b with
    a = Σ cᵢ² σᵢ²/(σᵢ² + λ) ≥ b ≥ 0 (cᵢ = uᵢᵀf), which falls as λ grows; per unit α at most 2a, and
    2a ≤ 2(‖f‖² − ‖f + Jδ‖²) (the model's own decrease at α = 1 is 2a − b ≥ a).  Armijo asks a
    decrease of ‖f‖ by 10⁻⁴ α ‖f‖, of ‖f‖² by about 2·10⁻⁴ α ‖f‖².  The nonlinear rest,
    ‖f(x + δ)‖ − ‖f + Jδ‖, is of second order in the step and the step shrinks as λ grows, so it is
    bounded by this step's.  Hopeless where even four times the model's decrease, with twice that rest,
    stays below the test's: the ratios of 1 − ‖f + Jδ‖/‖f‖ and of the rest to ‖f‖ (float64 only)."""
    if not (isinstance(norm0, float) and norm0 > 0 and np.isfinite(nt)) or f.dtype != np.float64:
        return False
    model = float(np.sqrt(np.sum((f + J @ step) ** 2))) / norm0
    rest = abs(nt / norm0 - model)
    return 4.0 * (1.0 - model) + 8.0 * rest < 0.999e-4


def _blockwise_steps(solver, J, f, B, active, failed):
    """Newton steps block by block (after a singular stacked factorization); singular blocks fail."""
    Jc = J.tocsr()
    step = np.zeros(J.shape[1])
    r_idx = [np.flatnonzero(B.rows == k) for k in range(B.K)]
    for k in np.flatnonzero(active):
        rows = r_idx[k]
        cols = np.flatnonzero(B.cols == k)
        d = getattr(solver, "col_scale", None)
        try:
            step[cols] = newton_step(Jc[rows][:, cols].tocsc(), f[rows], None if d is None else d[cols])
        except (SingularJacobian, RuntimeError, ValueError):
            failed[k] = True
    return step
