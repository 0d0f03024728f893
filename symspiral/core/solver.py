"""``solve``: a :class:`~symspiral.core.problem.Problem` -> :class:`Solution`, and ``interpolate``,
the composition points -> problem -> solution -> :class:`~symspiral.core.spline.Spline`.

One Newton (:func:`symspiral.numeric.newton.newton`) serves every path: a single system, stacked
batches (:func:`solve_many`), the reduced formulation.  :func:`interpolate` runs the whole solve in
one compiled call where its options are ones the compiled engine covers (:mod:`symspiral.core.fast`,
:mod:`symspiral.codegen.whole_solve`); what that engine declines takes the general path, and an
iterate it does not bring to convergence continues in the general Newton with the steps that are left
of ``maxiter`` (:func:`_after_compiled`); the steps of the runs on the path to the result are reported (not those of
a fallback from another start that failed as well).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Optional, Sequence

import numpy as np

from symspiral.core.constraints import Tangent, resolve, row_to_dict
from ..errors import ConvergenceError, InputError, LoopWarning
from ..numeric.newton import NewtonResult, SingularJacobian, SparseStep, last_step_final, newton
from ..validate import BACKENDS as _BACKENDS  # one list of back ends, read by the checks too
from . import fast as _fast  # the thin paths of interpolate
from .problem import Problem, build_problem
from .start import circle_start as _circle_start  # also the typed problems' second start (topology.py)

if TYPE_CHECKING:
    from .options import SplineOptions

__all__ = ["Solution", "solve", "solve_many", "interpolate", "resolve_backend", "spline_from_solution"]


@dataclass
class Solution:
    """The outcome of :func:`solve`: the unknowns (solve frame), how Newton went, the final rows."""

    problem: Problem
    u: np.ndarray
    converged: bool
    iterations: int
    residual: float
    history: list = field(default_factory=list)
    message: str = ""
    rows: list = field(default_factory=list)
    path: str = "general"
    #: the Newton runs whose steps ``iterations`` and ``history`` hold, ``(label, steps)`` in order
    #: (:attr:`Spline.routes <symspiral.core.spline.Spline.routes>`); empty: one run
    routes: tuple = ()


_WARNED: set = set()


def resolve_backend(backend: str) -> str:
    """The kernel back end ``backend`` names: ``"auto"`` is ``"c"`` where a C compiler exists (or
    the kernels are already built), else ``"numpy"`` with one warning saying why."""
    if not isinstance(backend, str) or backend not in _BACKENDS:
        raise InputError(f"backend must be one of {', '.join(_BACKENDS)}, not {backend!r:.60}")
    if backend == "compiled":
        backend = "c"
    if backend != "auto":
        return backend
    from ..numeric.cbuild import find_compiler

    if find_compiler() is not None:
        return "c"
    if "auto" not in _WARNED:
        _WARNED.add("auto")
        warnings.warn("no C compiler found (set $CC or install gcc/clang): symspiral uses its numpy kernels, "
                      "which are slower", RuntimeWarning, stacklevel=3)
    return "numpy"


def _explain_singular(system, J) -> str:
    labels = system.labels()
    m, N = J.shape
    if m * N > 4e6:
        return "the Jacobian is singular: some constraints are dependent or inconsistent"
    A = J.toarray()
    generic = "the Jacobian is singular: some constraints are dependent or inconsistent"
    if not np.all(np.isfinite(A)):  # no null space to name (LAPACK's SVD does not converge on such entries)
        return generic + ", or the start left the families' range (a non-finite Jacobian entry)"
    try:
        U, s, Vt = np.linalg.svd(A if m <= N else A.T)
    except np.linalg.LinAlgError:
        return generic
    null = U[:, -1] if m <= N else Vt[-1]
    w = np.abs(null)
    involved = [labels[i] for i in np.flatnonzero(w > 0.1 * w.max())]
    user = [lab for lab in involved if not lab.startswith(("interpolation", "tangent continuity"))]
    names = user if user else involved
    return "dependent equations (the Jacobian is singular): " + "; ".join(names[:8]) + (
        " …" if len(names) > 8 else ""
    ) + ". Remove or change one of these constraints."


class _Lost(Exception):
    """Newton is lost: the watch below says where."""

    def __init__(self, message, x, r, history):
        super().__init__(message)
        self.x, self.r, self.history = x, r, history


#: Newton watch: residual progress over this many steps, the collapse and loop thresholds (core.options)
from .options import (_POLE, COLLAPSE, LOOP_RATIO, POLE_RADIUS, POLE_STEPS, STALL_RATIO,  # noqa: E402, F401
                      STALL_STEPS, _stalled)  # (the compiled route reads them too)


def _watch(problem: Problem, system):
    """A Newton callback that ends a hopeless iteration with a message saying which and where: the
    residual has not fallen by 10 % over 12 steps, a radius next to a radius-family span collapses to
    zero, or a span grows past 100 chords (the iteration is looping)."""
    lay = problem.layout
    hist: list = []
    locked = system.sign_locked()[: lay.K + 1] & ~lay.is_kappa
    chord = system.chord
    mean = float(np.mean(chord)) if len(chord) else 1.0
    ds_cols = lay.ds(np.arange(lay.n))
    # the outer radius knots of merged spans at the curve's ends (the not-a-knot ends: knot 0, knot K)
    ends = sorted({int(c) for r in problem.rows if r.kind.name == "merge" for c in (r.cols[0], r.cols[2])
                   if int(c) in (0, lay.K) and locked[int(c)]})
    pole: list = []  # the smallest such radius after each step

    def watch(it, x, r):
        hist.append(float(r))
        if len(hist) > STALL_STEPS and hist[-1] > STALL_RATIO * hist[-1 - STALL_STEPS] and hist[-1] > 1e-8:
            raise _Lost(f"Newton stalls: the residual fell only from {hist[-1 - STALL_STEPS]:.2e} to {hist[-1]:.2e} "
                        f"over the last {STALL_STEPS} steps", x, r, hist)
        knots = np.abs(x[: lay.K + 1])
        small = np.flatnonzero(locked & (knots < COLLAPSE * mean))
        if len(small):
            raise _Lost(f"the radius at knot {int(small[0])} collapses to zero", x, r, hist)
        if ends:
            # a merged end arc (one log spiral over two spans, its radius linear in arclength) whose radius
            # at the end point shrinks while Newton makes no progress: the arc's spiral is heading for its
            # pole there, a limit that is no spline (the tangent at the pole is undefined), and the stall
            # rule above would take STALL_STEPS steps to say so
            pole.append(min(float(knots[j]) for j in ends))
            if len(hist) > POLE_STEPS and max(pole[-POLE_STEPS:]) < POLE_RADIUS * mean and \
                    hist[-1] > 0.5 * hist[-1 - POLE_STEPS] and hist[-1] > 1e-8:
                j = min(ends, key=lambda j: knots[j])
                raise _Lost(f"the radius at knot {j} {_POLE} (the end arc's log spiral has its pole at the end "
                            f"point)", x, r, hist)
        long = np.flatnonzero(x[ds_cols] > LOOP_RATIO * chord)
        if len(long):
            i = int(long[0])
            raise _Lost(f"span {i} grows to {float(x[ds_cols[i]] / chord[i]):.0f} times its chord: the iteration "
                        f"is looping", x, r, hist)

    return watch


def _newton_on(problem: Problem, system, start, *, tol, maxiter, callback) -> NewtonResult:
    """The general Newton on one problem's system (full or reduced formulation), watched
    (:func:`_watch`) so a hopeless iteration ends early with a message."""
    watch = _watch(problem, system) if problem.formulation == "full" else None

    def cb(it, x, r):
        if watch is not None:
            watch(it, x, r)
        if callback is not None:
            callback(it, problem.to_data_units(x) if problem.formulation == "full" else x, r)

    try:
        if problem.formulation == "reduced":
            from .reduced import ReducedSystem

            red = ReducedSystem(system)
            res = newton(red.evaluate, red.reduce(start), tol=tol, maxiter=maxiter,
                         solver=SparseStep(red.column_scale(float(np.mean(system.chord)))),
                         sign_locked=red.sign_locked(), callback=callback and cb)
            res.x = red.expand(res.x)
            return res
        return newton(system.evaluate, start, tol=tol, maxiter=maxiter, solver=SparseStep(system.column_scale()),
                      sign_locked=system.sign_locked(), callback=cb)
    except _Lost as lost:
        return NewtonResult(np.array(lost.x, float), False, len(lost.history) - 1, float(lost.r), list(lost.history),
                            str(lost))
    except SingularJacobian as exc:
        if exc.x is None or np.array_equal(exc.x, start):
            _, J0 = system.evaluate(start)  # singular at the start: the equations themselves are dependent
            raise InputError(_explain_singular(system, J0)) from None
        f1, _ = system.evaluate(exc.x)
        r = float(np.max(np.abs(f1)))
        return NewtonResult(exc.x, False, maxiter, r, [r], "the Jacobian became singular on the way")


#: the finish's level: max_i |f_i| / (u T_i) of the double rows, half the verdict's bound 4 (the rows'
#: own rounding, about u T_i, comes on top of what the exact evaluation sees)
FINISH_LEVEL = 2.0
_U = 2.0 ** -53


def finish_needed(history: Sequence[float]) -> bool:
    """Whether the finish can change a converged iterate whose residual history (max |f|) is ``history``:
    False where the last step, a full one (it cut the residual a thousandfold), contracted so that the
    next would move the rows by r1³/r0² ≤ 1e-19 (r0, r1 the two residuals before the last), i.e. the
    iterate is the solution rounded to doubles; True with fewer than three residuals (no estimate).
    The rule is :func:`~symspiral.numeric.newton.last_step_final`'s (the general Newton's own finish
    reads it too, and takes the finish also where a row is far above its own rounding, ``newton._FAR_ABOVE``,
    which a history of max |f| over rows of different sizes cannot show); the engine's ``ws_finish_needed``
    (``codegen/whole_solve_engine.c``) reads the history alone, as this function does, with ``chord=True``
    after a step that reused the last factors (the general Newton takes no such steps)."""
    return not last_step_final(history)


def rounding_ratio(system, f: np.ndarray, J, u: np.ndarray) -> float:
    """max_i |f_i| / (u T_i) of the double rows ``f`` at ``u`` (J their Jacobian), ``T_i`` the verdict's
    (:func:`symspiral.verify`): Σ_j |J_ij| |u_j| plus, on a span's chord rows, |Δx|/c + 1 (the points'
    rounding), and on constraint rows at least Σ_j |J_ij| s_j (s_j the unknown's unit, System.column_scale)."""
    T = abs(J) @ np.abs(u)
    n = len(system.chord)
    if len(T) > 3 * n:
        T[3 * n:] = np.maximum(T[3 * n:], (abs(J) @ system.column_scale(float(np.mean(system.chord))))[3 * n:])
    T[0:3 * n:3] += np.abs(system.dp[:, 0]) / system.chord + 1
    T[1:3 * n:3] += np.abs(system.dp[:, 1]) / system.chord + 1
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.abs(f) / (_U * T)
    q[(T == 0) & (f == 0)] = 0.0
    q[np.isnan(q)] = np.inf
    return float(np.max(q, initial=0.0))


def _finished(system, x: np.ndarray, history: Sequence[float], steps: int = 3) -> np.ndarray:
    """A converged square solve's iterate ``x`` finished to its rows' rounding level.

    Newton's stopping rule (:func:`symspiral.numeric.newton.newton`), max_i |f_i| ≤ max(tol, 16 eps
    max_i T_i), is global: rows whose T_i is small are accepted far above their own rounding level u T_i,
    which the verdict judges row by row (|f_i| ≤ 4 u T_i): a tangent row of perturbed Kuroda Fig. 3 data
    was left at 6 to 9 u T_i by the last quadratic step.  Here: nothing where the history shows the last
    step final (:func:`finish_needed`); else one evaluation and the ratio (O(n), no factorization), and
    full Newton steps only while some row is above :data:`FINISH_LEVEL`, each lowering the ratio by half,
    at most ``steps``, and none after a step whose quadratic contraction says the next would not reach the
    level (as the engine's ``ws_finish``)."""
    if not finish_needed(history):
        return x
    from ..numeric.newton import newton_step

    with np.errstate(all="ignore"):
        f, J = system.evaluate(x)
        best = rounding_ratio(system, f, J, x)
        r = float(np.max(np.abs(f), initial=0.0))
        cs = system.column_scale()
        for _ in range(steps):
            if not best > FINISH_LEVEL:
                break
            try:
                y = x + newton_step(J, f, col_scale=cs)
            except (SingularJacobian, ValueError, RuntimeError):
                break
            f2, J2 = system.evaluate(y)
            q = rounding_ratio(system, f2, J2, y)
            if not (np.all(np.isfinite(f2)) and q < best):
                break  # no lower: keep what there is
            r2 = float(np.max(np.abs(f2), initial=0.0))
            x, f, J = y, f2, J2
            if q > 0.5 * best or (r > 0.0 and q * (r2 / r) ** 2 <= FINISH_LEVEL):
                break  # the rows' own rounding met, or the next step would not reach the level
            best, r = q, r2
    return x


def solve(problem: Problem, *, backend: str = "auto", tol: float = 1e-12, maxiter: int = 50,
          callback: Optional[Callable] = None, start: Optional[np.ndarray] = None,
          start_maxiter: Optional[int] = None, handed_over: bool = False) -> Solution:
    """Solve a problem by damped Newton (Kuroda et al. 1998, eq. (13)).

    Parameters
    ----------
    problem : Problem
    backend : {"auto", "numpy", "c", "symengine"}
        Kernel back end (``"auto"``: compiled C where a compiler exists).
    tol : float
        Target for the max scaled residual (never below its round-off level).
    maxiter : int
        Newton iteration cap of each run (the first, and each fallback from another start).
    callback : callable, optional
        ``callback(iteration, u, residual)`` after each Newton evaluation (u in the data's units).
    start : ndarray, optional
        Start vector (solve frame); default the problem's.
    start_maxiter : int, optional
        Cap of the first run, from ``start``, where it is less than ``maxiter``: the steps that are
        left where ``start`` is another run's iterate (the compiled solve's, :func:`_after_compiled`).
    handed_over : bool
        ``start`` is another run's iterate (the compiled solve's): a Jacobian singular there is that
        run's failure, a solution that did not converge, not an InputError about the problem.

    Returns
    -------
    Solution
        Converged or not; the caller decides whether that is an error.
    """
    tol = _check_tol(tol)
    maxiter = _check_maxiter(maxiter)
    first_cap = maxiter if start_maxiter is None else min(maxiter, _check_maxiter(start_maxiter))
    backend = resolve_backend(backend)
    u0 = problem.u0 if start is None else start
    system = problem.system(backend)
    if start is None and problem.alt_u0 is not None:
        with np.errstate(all="ignore"):
            r0 = np.max(np.abs(system.evaluate(u0)[0]))
            r1 = np.max(np.abs(system.evaluate(problem.alt_u0)[0]))
        if r1 < r0:
            u0 = problem.alt_u0
    try:
        res = _newton_on(problem, system, u0.copy(), tol=tol, maxiter=first_cap, callback=callback)
    except InputError:
        if not handed_over:
            raise
        # singular at another run's iterate (the compiled solve's, a radius collapsed there): that run's
        # failure, not the data's (the fallbacks below, where the layout has some, start again elsewhere)
        with np.errstate(all="ignore"):
            r = float(np.max(np.abs(system.evaluate(u0)[0])))
        res = NewtonResult(np.array(u0, float), False, 0, r, [r], "the Jacobian is singular at the iterate handed over")
    runs = [("general", int(res.iterations))]  # the runs whose steps res holds (Solution.routes)
    if not res.converged and start is not None and problem.layout.is_kappa.any():
        # a given start (the compiled solve's iterate) that went astray: the problem's own start
        # (the minimal G1 clothoids on clothoid spans, core.start.clothoid_g1_start)
        res1 = _newton_on(problem, system, problem.u0.copy(), tol=tol, maxiter=maxiter, callback=callback)
        if res1.converged:
            runs.append(("general: own start", int(res1.iterations)))
            res1.iterations += res.iterations
            res1.history = list(res.history) + list(res1.history)
            res = res1
    if not res.converged and problem.layout.is_kappa.any():
        # curvature knots (clothoid spans): the cubic's curvature can overshoot where the data turn
        # sharply (the tips of an elongated closed contour); start again from the circles through
        # each knot and its neighbours
        u1 = _circle_start(problem, problem.u0)
        try:
            res1 = _newton_on(problem, system, u1, tol=tol, maxiter=maxiter, callback=callback)
        except InputError:
            res1 = None
        if res1 is not None and res1.converged:
            runs.append(("general: circle start", int(res1.iterations)))
            res1.iterations += res.iterations
            res1.history = list(res.history) + list(res1.history)
            res = res1
    rows = list(problem.rows)
    n, n_eq, n_unk = problem.n, problem.n_equations, problem.n_unknowns
    if not res.converged and n_eq < n_unk:
        # the minimum-norm iteration strayed: pin the free end tangents (then interior ones) at the
        # cubic's values, as many as the system lacks, and solve that; its solution solves this one
        lay = problem.layout
        pinned = {r.cols[0] for r in rows if r.kind.name == "tangent"}
        order = [i for i in ([] if lay.closed else [0, n]) + list(range(1, n)) if i not in lay.corners]
        extra = [Tangent(i, float(problem.u0[lay.theta(i)])) for i in order if int(lay.theta(i)) not in pinned]
        extra = resolve(extra[: n_unk - n_eq], lay)
        p2 = problem.with_rows(extra)
        try:
            res2 = _newton_on(p2, p2.system(backend), problem.u0.copy(), tol=tol, maxiter=maxiter, callback=callback)
        except InputError:  # those pins are dependent on the other rows: this fallback does not apply
            res2 = None
        if res2 is not None and res2.converged:
            # report every Newton step taken, the strayed ones included
            runs.append(("general: pinned tangents", int(res2.iterations)))
            res2.iterations += res.iterations
            res2.history = res.history + res2.history
            res, rows = res2, rows + extra
    if not res.converged and any(r.target for r in problem.rows) and _POLE not in str(res.message):
        # (not where a merged end arc heads for its pole: that is no pin's doing, and without the pins
        # the system has the same merged end; the caller's fallback, the cubic's ends, is what helps)
        try:
            cont = _continuation(problem, backend, tol, maxiter)
        except InputError:  # the problem without its pins is singular: no continuation from there
            cont = None
        if isinstance(cont, str):  # the pins are out of the family's reach: said in the failure's message
            res.message = f"{res.message}; {cont}"
        elif cont is not None:
            cont.iterations += res.iterations
            cont.history = [float(h) for h in res.history] + cont.history
            cont.routes = tuple(runs) + cont.routes
            return cont
    x = res.x
    if res.converged and problem.formulation == "full" and n_eq == n_unk and len(rows) == len(problem.rows):
        x = _finished(system, x, res.history)  # rows at their own rounding level (the verdict's)
    return Solution(problem, x, bool(res.converged), int(res.iterations), float(res.residual),
                    [float(h) for h in res.history], res.message, rows, routes=tuple(runs))


def _routes(sol: Solution) -> tuple:
    """The runs of ``sol`` (:attr:`Solution.routes`), one ``("general", steps)`` where it recorded none."""
    return tuple(sol.routes) or (("general", int(sol.iterations)),)


def _after_failed(spline, sol: Solution, runs: tuple) -> None:
    """The figures of ``spline`` (made by the caller: a frozen dataclass, set in place), solved after the
    failed ``sol``, count that solve's steps first: ``routes`` its runs then ``runs`` (the spline's own),
    ``iterations`` both, ``residual_history`` both in order."""
    _after_runs(spline, _routes(sol), int(sol.iterations), sol.history, runs)


def _after_runs(spline, first: tuple, iterations: int, history, runs: tuple) -> None:
    """:func:`_after_failed`'s figures from the earlier runs as numbers: ``first`` their routes, ``iterations``
    their steps, ``history`` their residuals; ``runs`` the routes of ``spline``'s own solve."""
    d = spline.__dict__
    d["routes"] = tuple(first) + tuple(runs)
    d["iterations"] = int(spline.iterations) + int(iterations)
    d["residual_history"] = tuple(float(h) for h in history) + tuple(spline.residual_history)


def _spline_routes(spline, label: str = "compiled") -> tuple:
    """The runs of a solved ``spline`` (:attr:`Spline.routes`), one ``(label, steps)`` where it recorded none."""
    return tuple(spline.routes) or ((label, int(spline.iterations)),)


def _after_looping(again, looped, looped_label: str, label: str) -> None:
    """The figures of ``again``, the converged spline that replaces the converged but looping ``looped``
    (solved again from another start), count ``looped``'s runs first: its solve is on the path to the
    result (its loops asked for the second).  ``looped_label`` names ``looped``'s run where it recorded
    none (``"compiled"``, ``"general"``); ``label`` the first run of ``again``'s solve (its start), its
    further runs (the general path's other starts) named with the prefix ``"unlooped: "``."""
    own = _spline_routes(again, "general")
    _after_runs(again, _spline_routes(looped, looped_label), int(looped.iterations), looped.residual_history,
                ((label, own[0][1]),) + tuple(("unlooped: " + name, k) for name, k in own[1:]))


def _after_compiled(problem: Problem, it, backend, tol, maxiter, callback) -> Solution:
    """The general route of ``problem`` after a compiled Newton that did not converge (``it``, a
    :class:`~symspiral.core.fast.Iterate`): ``maxiter`` caps the steps of one run from one start, the
    compiled run's and the general Newton's that continues from its iterate together.

    The general Newton takes the ``maxiter − it.iterations`` steps that are left from the compiled
    iterate (never worse than the start the two routes share, the cubic's with the circle repair of
    radii: the engine's line search accepts only steps that lower the residual).  Where the compiled
    run took the whole cap, no step is left: its iterate is the failed solve, ``"iteration cap
    (maxiter) reached"``, which bounds the work asked for, so no fallback runs after it.

    A lost compiled run is no run to continue under its budget but a failed one, after which the
    general path, as after each of its own failed runs, starts again under the whole cap: where
    ``it.restart`` says so (merged clothoid ends), from the problem's own start; where the run
    stalled by the general Newton's own rule (:func:`_stalled`, which the engine does not apply: a
    log-spiral run that wanders on to the cap with its residual at 2.8e1, a clothoid run at 2.1),
    from its iterate (``"general: fresh cap"``).  The figures hold the runs on the path to the result: ``iterations`` their
    steps, ``history`` the compiled run's residuals then the general runs' (each from its start,
    evaluated), ``routes`` the runs."""
    cap = f"iteration cap ({maxiter}) reached"
    first = ("compiled", int(it.iterations))
    if it.restart:
        sol = solve(problem, backend=backend, tol=tol, maxiter=maxiter, callback=callback)
        runs = _routes(sol)
        runs = (("general: own start", runs[0][1]),) + runs[1:]
    elif _stalled(it.history):
        sol = solve(problem, backend=backend, tol=tol, maxiter=maxiter, callback=callback, start=it.u,
                    handed_over=True)
        runs = _routes(sol)
        runs = (("general: fresh cap", runs[0][1]),) + runs[1:]
    else:
        left = maxiter - int(it.iterations)
        if left <= 0:
            return Solution(problem, np.array(it.u, float), False, int(it.iterations), float(it.residual),
                            [float(h) for h in it.history], cap, list(problem.rows), "compiled", (first,))
        sol = solve(problem, backend=backend, tol=tol, maxiter=maxiter, callback=callback, start=it.u,
                    start_maxiter=left, handed_over=True)
        if str(sol.message) == f"iteration cap ({left}) reached":
            sol.message = cap  # the user's cap: the compiled steps took the rest
        runs = _routes(sol)
    sol.routes = (first,) + runs
    sol.iterations += int(it.iterations)
    sol.history = [float(h) for h in it.history] + list(sol.history)
    return sol


def _auto_compiled(points, options, problem, sol, backend, tol, maxiter, callback):
    """:func:`_auto_fallback`'s clothoid spline from the compiled solve, where it converges to a spline
    that does not loop (the spline the general clothoid solve finds, to rounding: its merged ends are
    compiled too): ``(spline, None)``; else ``(None, it)``: the compiled run's
    :class:`~symspiral.core.fast.Iterate` where it did not converge (whose steps
    :func:`_auto_fallback`'s solve then counts), or None.  Its figures count the failed solve's
    Newton steps too, as :func:`_auto_fallback`'s do."""
    from ..families import curvature_mask

    if backend != "c" or callback is not None or curvature_mask(problem.families).all() or \
            str(sol.message).startswith("iteration cap"):
        return None, None
    from .fast import Iterate, interpolate_compiled

    spline, it = interpolate_compiled(points, options.replace(kind="clothoid"), tol, maxiter)
    if spline is None or _looping_spans(spline):
        return None, (it if isinstance(it, Iterate) else None)
    _after_failed(spline, sol, (("clothoid: compiled", int(spline.iterations)),))  # as _auto_fallback's
    return spline, None


def _auto_after_pole(points, options, pole, tol, maxiter, backend: str = "auto"):
    """``kind="auto"`` whose compiled log-spiral solve (merged ends) heads for a pole (``pole``, a
    :class:`~symspiral.core.fast.Pole`): the spline :func:`_auto_compiled` then makes, the compiled
    clothoid solve's where it converges to a spline that does not loop, made at once, without the
    general problem that the failed run's record would need (its Python start was 0.8 ms of a 1.2 ms
    solve of 10 points); else None, and the caller takes that path.

    The same spline and figures: the failed run's ``("compiled", steps)`` and history first, as
    :func:`_after_failed` records them from the :class:`Solution` made of the pole.  (The
    engine's log-spiral solve ran, so its spans are log spirals, not clothoids alone, and the pole's
    message is no iteration cap: :func:`_auto_compiled`'s own conditions hold.)

    ``options`` None: ``interpolate(points)`` with no options (its thin path, ``backend`` its back end):
    the clothoid spline of :func:`~symspiral.core.fast.interpolate_thin_clothoid` (the same compiled
    solve in one call, its loop screen :func:`_looping_spans`'s), and ``(spline, flagged)`` is returned
    (``flagged``: ``_warn_loops`` is to measure it); where that call declines, the route above decides."""
    if options is None:
        thin = _fast.interpolate_thin_clothoid(points, backend, tol, maxiter)
        if thin is None:
            from .options import SplineOptions

            spline = _auto_after_pole(points, SplineOptions.parse({}), pole, tol, maxiter)
            return None if spline is None else (spline, True)
        spline = thin[0]
    else:
        spline, _ = _fast.interpolate_compiled(points, options.replace(kind="clothoid"), tol, maxiter)
        if spline is None or _looping_spans(spline):
            return None
    _after_runs(spline, (("compiled", int(pole.iterations)),), int(pole.iterations), pole.history,
                (("clothoid: compiled", int(spline.iterations)),))
    return thin if options is None else spline


def _auto_fallback(points, options, problem, sol, backend, tol, maxiter, callback, compiled=None):
    """``kind="auto"`` whose log-spiral spans did not converge: a G2 log-spiral spline may not exist
    there (sparse samples of an eccentric curve; Kuroda et al.'s radii must stay positive), so the
    clothoid, whose curvature may pass through zero, takes every span; the first solution otherwise
    (and when the first stopped at the iteration cap, which bounds the work asked for).  Where the
    clothoid problem's compiled Newton ran and did not converge (``compiled``, an
    :class:`~symspiral.core.fast.Iterate`), the general Newton solves it from its own start (under the
    whole cap: another start), and the figures count the compiled run's steps too."""
    from ..families import curvature_mask

    if curvature_mask(problem.families).all() or str(sol.message).startswith("iteration cap"):
        return sol  # clothoids already, or the caller's cap on the work: no second solve
    from .options import SplineOptions

    try:
        alt = build_problem(points, SplineOptions.parse(options).replace(kind="clothoid"))
        if compiled is not None:  # from the clothoid problem's own start, as without the compiled run
            sol2 = _after_compiled(alt, dataclasses.replace(compiled, restart=True), backend, tol, maxiter,
                                   callback)
        else:
            sol2 = solve(alt, backend=backend, tol=tol, maxiter=maxiter, callback=callback)
    except InputError:
        return sol
    if not sol2.converged:
        return sol
    sol2.routes = _routes(sol) + tuple(("clothoid: " + label, k) for label, k in _routes(sol2))
    sol2.iterations += sol.iterations
    sol2.history = list(sol.history) + list(sol2.history)
    return sol2


def _pin_value(row, u_data):
    """The parameter value with which ``row`` (a pin of one unknown) holds at ``u_data``."""
    v = float(u_data[row.cols[0]])
    name = row.kind.name
    if name in ("tangent", "radius", "curvature_k"):
        return v
    if name in ("curvature", "radius_k"):
        return 1.0 / v if v != 0 else None
    return None


def _boundary_at(problem: Problem, a: tuple, b: tuple) -> Optional[tuple]:
    """Where the radii of two solutions ``a`` and ``b`` of a continuation, ``(λ, u)`` each (solve frame),
    extrapolated linearly in λ, first leave (0, ∞): ``(λ0, knot, what)`` with ``what`` "straightens"
    (its curvature 1/ρ, extrapolated linearly, reaches zero), the least λ0 beyond b's; None when no
    radius heads there or the family has none (clothoids).  A radius shrinking toward zero is not
    extrapolated: a curvature growing linearly in λ makes ρ = 1/(a + bλ) fall convexly, so a line
    through two of its values meets zero long before ρ does (11 points of an Archimedean spiral in
    ``logspiral`` whose pinned end tangents the continuation meets with ρ₀ falling from 12 to 0.5)."""
    lay = problem.layout
    if lay.is_kappa.all():
        return None
    la, ua = a[0], problem.to_data_units(a[1])[: lay.K + 1]
    lb, ub = b[0], problem.to_data_units(b[1])[: lay.K + 1]
    best = None
    with np.errstate(all="ignore"):
        for vals, what in (((1.0 / ua, 1.0 / ub), "straightens"),):
            va, vb = vals
            dv = vb - va
            toward = ~lay.is_kappa & np.isfinite(va) & np.isfinite(vb) & (va * vb > 0) & (dv * vb < 0)
            if not toward.any():
                continue
            lam0 = np.where(toward, lb - vb * (lb - la) / np.where(dv != 0, dv, 1.0), np.inf)
            j = int(np.argmin(lam0))
            if np.isfinite(lam0[j]) and (best is None or lam0[j] < best[0]):
                best = (float(lam0[j]), j, what)
    return best


_CONT_MIN_STEP = 1.0 / 64  # the continuation's least step in λ
_CONT_PROBE = 1.0 / 16  # its step after the whole one failed: a short one that shows where the radii head
_CONT_RUNS = 40  # Newton runs of one continuation at most
_CONT_FAR = 0.5  # the λ before which two probes' extrapolated radii leaving (0, ∞) end the continuation


def _continuation(problem: Problem, backend, tol, maxiter):
    """Pins the Newton iteration could not meet from the cubic start, met by continuation: solve the
    problem without its pins of single unknowns, then move each pinned value from the one that
    solution has to the one asked for, λ from 0 to 1, each step started from the last solution: the
    whole way first, then, after a failed step, from the last solution on in steps halved on each
    failure (doubled after each success) down to 1/64.  A pin that some solution satisfies is met this
    way even where the first iteration wanders.

    A radius family's radii must stay in (0, ∞): where a step fails beyond the λ at which the radii of
    the last two solutions, extrapolated, leave it (a knot's curvature heading through zero: the pinned
    end tangent needs an inflection there), the pins are out of the family's reach along this path and
    the continuation stops at once (after the whole step's failure, a short probe step tells).  Returns
    the Solution, or None, or a string: why it stopped there (the caller's failure message adds it)."""
    pins = [r for r in problem.rows if r.target]
    rest = [r for r in problem.rows if not r.target]
    base = Problem(problem.points, problem.data_points, problem.layout, problem.families, rest, problem.u0,
                   problem.frame, problem.knot_sign, problem.free_points, "free", problem.formulation, problem.lines)
    free = solve(base, backend=backend, tol=tol, maxiter=maxiter, start=problem.u0.copy())
    if not free.converged:
        return None
    u_data = problem.to_data_units(free.u)
    start_vals = [_pin_value(r, u_data) for r in pins]
    if any(v is None for v in start_vals):
        return None
    its, hist = free.iterations, list(free.history)
    runs = [("unpinned: " + label, k) for label, k in free.routes]  # the solve without the pins
    lam, u, h = 0.0, free.u.copy(), 1.0
    path = [(lam, u)]  # the solutions met: (λ, u)
    res, failed_at = None, None  # failed_at: the least λ beyond the last solution whose step failed

    def out_of_reach():
        edge = _boundary_at(problem, path[-2], path[-1]) if len(path) >= 2 and failed_at is not None else None
        if edge is None or edge[0] > failed_at:
            return None
        point = int(np.searchsorted(problem.layout.k, edge[1]))  # (the radius's point: a double knot has two)
        return (f"the pinned values are out of reach: on the way to them (by continuation from the spline "
                f"without them) the radius at knot {point} {edge[2]} at {edge[0]:.2g} of the way, which no "
                f"span of {problem.families[0]} takes")

    def run(target, u):
        nonlocal its, hist
        rows = rest + [type(r)(r.kind, r.cols, ((1 - target) * v0 + target * r.params[0],), r.label, r.target)
                       for r, v0 in zip(pins, start_vals)]
        step_prob = problem.with_rows([])
        step_prob.rows = rows
        res = _newton_on(step_prob, step_prob.system(backend), u.copy(), tol=tol, maxiter=maxiter, callback=None)
        its += res.iterations
        hist += [float(hh) for hh in res.history]
        runs.append(("continuation", int(res.iterations)))
        return res

    probes, probe_failed = [], None  # two short steps first, in a radius family: where both say its radii
    if not problem.layout.is_kappa.all():  # leave (0, ∞) before half the way, the pins are out of its reach
        for k in (1, 2):
            pr = run(k * _CONT_PROBE, (probes[-1] if probes else path[0])[1])
            if not pr.converged:
                probe_failed = k * _CONT_PROBE
                break
            probes.append((k * _CONT_PROBE, pr.x))
        if len(probes) == 2:
            e1 = _boundary_at(problem, path[0], probes[0])
            e2 = _boundary_at(problem, probes[0], probes[1])
            if e1 is not None and e2 is not None and max(e1[0], e2[0]) <= _CONT_FAR:
                failed_at = 1.0
                path += probes
                return out_of_reach()
    for _ in range(_CONT_RUNS):
        target = min(1.0, lam + h)
        res = run(target, u)
        if not res.converged and target == 1.0 and lam == 0.0 and (probes or probe_failed is not None):
            # the whole way failed: on from the probes' last solution (short of the probe that failed)
            path += probes
            lam, u = path[-1]
            failed_at = 1.0 if probe_failed is None else probe_failed
            h = 2 * _CONT_PROBE if probe_failed is None else 0.5 * (probe_failed - lam)
            probes, probe_failed = [], None
            continue
        if res.converged:
            lam, u = target, res.x
            path.append((lam, u))
            if lam >= 1.0:
                return Solution(problem, u, True, its, float(res.residual), hist, "converged (by continuation "
                                "from the solution without the pinned values)", list(problem.rows),
                                "continuation", tuple(runs))
            h = min(2.0 * h, 1.0 - lam)
            if failed_at is not None and failed_at <= lam:
                failed_at = None
            why = out_of_reach()
            if why:
                return why
            continue
        failed_at = target if failed_at is None else min(failed_at, target)
        why = out_of_reach()
        if why:
            return why
        h = _CONT_PROBE if len(path) == 1 and h == 1.0 else 0.5 * h
        if h < _CONT_MIN_STEP:
            return None
    return None


def solve_many(problems: Sequence[Problem], *, backend: str = "auto", tol: float = 1e-12,
               maxiter: int = 50) -> list:
    """Solve independent problems together: one stacked block-diagonal system, one kernel call per
    family and evaluation, one Newton with per-problem masks.  A problem whose iteration fails
    there is solved again on its own by :func:`solve` (with its fallbacks).  Returns one
    :class:`Solution` per problem."""
    from .system import System

    tol = _check_tol(tol)
    maxiter = _check_maxiter(maxiter)
    backend = resolve_backend(backend)
    out: list = [None] * len(problems)
    todo = [i for i, p in enumerate(problems) if p.formulation == "full"]
    if len(todo) > 1:
        stack = System.stacked([problems[i].block() for i in todo], backend)
        u0 = np.concatenate([problems[i].u0 for i in todo])
        try:
            res = newton(stack.evaluate, u0, tol=tol, maxiter=maxiter, solver=SparseStep(stack.column_scale()),
                         sign_locked=stack.sign_locked(),
                         blocks=(stack.block_of_rows, stack.block_of_cols, len(todo)))
        except SingularJacobian:
            res = None
        if res is not None:
            for k, i in enumerate(todo):
                if res.converged[k]:
                    u = res.x[stack.u_off[k] : stack.u_off[k + 1]].copy()
                    out[i] = Solution(problems[i], u, True, int(res.iterations[k]), float(res.residual[k]),
                                      [float(h) for h in res.history[k]], "converged", list(problems[i].rows))
    for i, p in enumerate(problems):
        if out[i] is None:
            out[i] = solve(p, backend=backend, tol=tol, maxiter=maxiter)
    return out


# ----------------------------------------------------------------------------- the spline
def spline_from_solution(sol: Solution):
    """The :class:`~symspiral.core.spline.Spline` of a solution, in the data's units."""
    from symspiral.core.spline import Spline

    prob = sol.problem
    lay = prob.layout
    n = lay.n
    u = prob.to_data_units(sol.u) if prob.frame.scale != 1.0 or lay.free_points else sol.u
    knots = u[: lay.K + 1]
    is_k = lay.is_kappa
    with np.errstate(divide="ignore"):
        rho = np.where(is_k, 1.0 / knots, knots)
        kappa = np.where(is_k, knots, 1.0 / knots) if is_k.any() else None
    p = prob.data_points
    if lay.free_points:
        p = p.copy()
        x, y = lay.point_xy(np.arange(len(lay.free_points)))
        p[list(lay.free_points)] = np.c_[u[x], u[y]]
    spline = Spline(
        points=p,
        rho=rho,
        kappa=kappa,
        ds=u[lay.ds(np.arange(n))].copy(),
        theta=u[lay.theta_knot(np.arange(lay.T + 1))].copy(),
        multiplicity=lay.multiplicity,
        families=prob.families,
        iterations=sol.iterations,
        residual=sol.residual,
        converged=sol.converged,
        residual_history=tuple(sol.history),
        routes=tuple(sol.routes) if len(sol.routes) > 1 else (),
        constraints=tuple(row_to_dict(r) for r in sol.rows),
        free_points=tuple(prob.free_points),
        tangent_multiplicity=lay.tangent_multiplicity,
        closed=lay.closed,
        lines=tuple(prob.lines),
    )
    from symspiral.symbolic.poles import check_span_poles

    check_span_poles(spline)  # a declared profile with a pole inside a span: named, not returned
    return spline


def _check_tol(tol) -> float:
    if type(tol) is float and 0 < tol <= 0.1:  # the common case, without loading the checks' module
        return tol
    from ..validate import positive_tolerance

    return positive_tolerance(tol, "tol")


def _check_maxiter(maxiter) -> int:
    if type(maxiter) is int and 0 <= maxiter <= 100_000:  # as validate.MAX_ITER (a test checks they agree)
        return maxiter
    from ..validate import MAX_ITER, integer

    return integer(maxiter, "maxiter", 0, MAX_ITER)


_MONOTONE_CURVATURE = ("logspiral", "lac")  # radius families: |κ| between its end values on every span
_LENGTH_RATIO, _MAX_TURNING = 2.5, 2 * math.pi  # as symspiral.diagnostics (a test checks they agree)


def _looping(spline) -> np.ndarray:
    """The spans that loop, measured (:func:`symspiral.diagnostics.loop_warnings`' test): longer than
    2.5 chords or turning by more than 2π."""
    from symspiral.diagnostics import span_turning

    chord = np.hypot(*np.diff(spline.points, axis=0).T)
    return np.flatnonzero((spline.ds > _LENGTH_RATIO * chord) | (span_turning(spline) > _MAX_TURNING))


def _unlooped(points, options: SplineOptions, spline, backend, tol, maxiter):
    """A converged clothoid spline with looping spans, solved again where a start that does not loop
    leads to one: or None.

    The start: at the points of the looping spans, the tangent of the circle through each point and
    its two neighbours (a hairpin at a zig-zag point, where the cubic's tangent sends the span round
    a loop), then every clothoid span the minimal G1 clothoid between its tangents
    (:func:`~symspiral.core.start.clothoid_g1_start`, Bertolazzi and Frego's branch).  That start may
    wind by whole turns less than the first solution, so a tangent row (an end tangent) takes the
    same direction in the start's winding: θ + 2πk is the same tangent.  Kept when it converges with
    fewer looping spans.  Open curves only (a closed contour's winding is fixed)."""
    import dataclasses

    from .start import circle_tangents, clothoid_g1_start

    if options.closed or spline.kappa is None:
        return None
    bad = _looping(spline)
    if not len(bad):
        return None
    try:
        problem = build_problem(points, options)
    except InputError:
        return None
    lay, p, u = problem.layout, problem.points, problem.u0.copy()
    tc = circle_tangents(p)
    for j in sorted({j for i in bad.tolist() for j in (i, i + 1) if 0 < j < len(p) - 1}):
        try:
            col = lay.theta(j)
        except (InputError, IndexError, ValueError):  # a corner: two tangents there
            continue
        u[col] = tc[j - 1] + 2 * math.pi * round((u[col] - tc[j - 1]) / (2 * math.pi))
    u = clothoid_g1_start(u, p, lay, problem.families, problem.lines)
    rows = []
    for r in problem.rows:
        if r.kind.name == "tangent" and r.target == "theta" and len(r.cols) == 1:
            k = round((u[r.cols[0]] - r.params[0]) / (2 * math.pi))
            r = dataclasses.replace(r, params=(r.params[0] + 2 * math.pi * k,) + tuple(r.params[1:]))
        rows.append(r)
    problem = dataclasses.replace(problem, rows=rows, _system={})
    sol = solve(problem, backend=backend, tol=tol, maxiter=maxiter, start=u)
    if not sol.converged:
        return None
    again = spline_from_solution(sol)
    return again if len(_looping(again)) < len(bad) else None


def _looping_spans(spline) -> int:
    """How many spans are longer than 2.5 chords or turn by more than 2π (bounds as in
    :func:`_warn_loops`: a clothoid span turns by at most Δs · max(|κ_a|, |κ_b|); a span of a family
    that cannot inflect (the log spiral beside clothoid spans, ``kind="auto"``) by |θ_b − θ_a| exactly,
    which Δs · max(|κ_a|, |κ_b|) overstates many times where its radius is small at one end)."""
    d = np.diff(spline.points, axis=0)
    ds, kap = spline.ds, np.abs(spline.kappa)
    if len(kap) == len(ds) + 1:  # single knots (the compiled clothoid solve's): span i has knots i, i + 1
        ka, kb = kap[:-1], kap[1:]
    else:
        ia, ib = spline.layout.span_radii()
        ka, kb = kap[ia], kap[ib]
    turn = ds * np.maximum(ka, kb)
    distinct = set(spline.families)
    mono = [f for f in distinct if str(f).split(":")[0] in _MONOTONE_CURVATURE]
    if mono and len(mono) < len(distinct):  # mixed families: the monotone ones' own turning (a few keys)
        fams = np.array(spline.families, dtype=object)
        is_mono = fams == mono[0]
        for f in mono[1:]:
            is_mono |= fams == f
        ta, tb = spline.span_thetas()
        turn = np.where(np.asarray(is_mono, bool), np.abs(tb - ta), turn)
    bad = (ds * ds > _LENGTH_RATIO**2 * np.einsum("ij,ij->i", d, d)) | (turn > _MAX_TURNING)
    return int(np.count_nonzero(bad))


def _any_reversal(points: np.ndarray, closed: bool) -> bool:
    """Whether the chords into and out of some data point are opposite (the test of
    :func:`symspiral.diagnostics.reversals`: cross product within 1e-10 of the lengths' product, dot
    product negative); plain floats for a few points, where numpy's calls cost more than the loop."""
    if closed or len(points) >= 32:
        from symspiral.diagnostics import reversals

        return bool(reversals(points, closed))
    pts = points.tolist()
    for (x0, y0), (x1, y1), (x2, y2) in zip(pts, pts[1:], pts[2:]):
        ax, ay, bx, by = x1 - x0, y1 - y0, x2 - x1, y2 - y1
        cross, dot = ax * by - ay * bx, ax * bx + ay * by
        if dot < 0 and cross * cross <= 1e-20 * (ax * ax + ay * ay) * (bx * bx + by * by):
            return True
    return False


def _warn_loops(spline) -> None:
    """Warn (:class:`~symspiral.errors.LoopWarning`) when a converged spline has a span that loops.

    Cheap figures first: a span of a family that cannot inflect (log spiral, log-aesthetic) has a
    monotone heading, so it turns by |θ_b − θ_a| exactly; a clothoid span's |κ| is linear, so it turns
    by at most Δs · max(|κ_a|, |κ_b|).  Only when one of these or the length ratio exceeds the
    thresholds is the spline measured (:func:`symspiral.diagnostics.loop_warnings`)."""
    ds = spline.ds
    fams = set(spline.families)
    radius_only = all(str(f).split(":")[0] in _MONOTONE_CURVATURE for f in fams)
    simple = radius_only or all(str(f).split(":")[0] in _MONOTONE_CURVATURE + ("clothoid",) for f in fams)
    if radius_only and len(ds) < 64 and not spline.tangent_multiplicity:
        # a few spans: plain floats are cheaper than numpy calls; the heading of a span that cannot
        # inflect is monotone, so its turning is |θ_b − θ_a| exactly
        pts, th = spline.points.tolist(), spline.theta.tolist()
        flagged = False
        for i, L in enumerate(ds.tolist()):
            (x0, y0), (x1, y1) = pts[i], pts[i + 1]
            if L > _LENGTH_RATIO * math.hypot(x1 - x0, y1 - y0) or abs(th[i + 1] - th[i]) > _MAX_TURNING:
                flagged = True
                break
    elif simple:
        # turning: |θ_b − θ_a| on spans that cannot inflect, at most Δs · max(|κ_a|, |κ_b|) on a clothoid
        chord = np.hypot(*np.diff(spline.points, axis=0).T)
        kap = np.abs(spline.kappa) if spline.kappa is not None else 1.0 / np.abs(spline.rho)
        if len(kap) == len(ds) + 1:  # single knots: span i has knots i, i + 1 (no layout built)
            ka, kb = kap[:-1], kap[1:]
        else:
            ia, ib = spline.layout.span_radii()
            ka, kb = kap[ia], kap[ib]
        ta, tb = spline.span_thetas()
        from symspiral.families import curvature_mask

        curv = curvature_mask(tuple(fams))[0] if len(fams) == 1 else curvature_mask(spline.families)
        turn = np.where(curv, ds * np.maximum(ka, kb), np.abs(tb - ta))
        flagged = bool(np.any(ds > _LENGTH_RATIO * chord) or np.any(turn > _MAX_TURNING))
    else:  # a declared family: the compiled heading's turning where its module is loaded, else measure
        flagged = _declared_turning_flag(spline)
    if not flagged:  # data turning back by 180° at a point: the curve doubles back there
        flagged = _any_reversal(spline.points, spline.closed)
    if flagged and spline.warnings:
        warnings.warn("; ".join(spline.warnings), LoopWarning, stacklevel=3)


def _declared_turning_flag(spline) -> bool:
    """Whether a spline of one declared family may loop, from cheap figures: its spans' length ratios
    and the turning the compiled module's heading gives at 65 points per span (as
    :func:`symspiral.diagnostics.span_turning` samples it); True (measure) without the module, or
    within 10 % of the threshold (the measurement then decides)."""
    fams = set(spline.families)
    if len(fams) != 1 or spline.tangent_multiplicity:
        return True
    from ..codegen.whole_solve import span_turning

    a, b = spline.span_end_values()
    turn = span_turning(fams.pop(), a, b, spline.ds)
    if turn is None:
        return True
    chord = np.hypot(*np.diff(spline.points, axis=0).T)
    return bool(np.any(spline.ds > _LENGTH_RATIO * chord) or not np.all(turn <= 0.9 * _MAX_TURNING))


#: a turn at a data point above this (radians, 170°) is a hairpin for the failure message
_HAIRPIN = math.radians(170.0)


def _hairpin_hint(p: np.ndarray, closed: bool) -> str:
    """The failure message's note on hairpins: data points where the chords turn by more than 170°
    (a random walk of 10,000 steps has hundreds), through which a G2 spline of spiral spans must
    double back and may not exist; "" where there are none."""
    q = np.vstack([p[-2:-1], p]) if closed and len(p) > 2 else p
    d = np.diff(q, axis=0)
    if len(d) < 2:
        return ""
    a, b = d[:-1], d[1:]
    with np.errstate(all="ignore"):
        turn = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ij,ij->i", a, b)))
    hit = np.flatnonzero(turn > _HAIRPIN)
    if not len(hit):
        return ""
    first = int(hit[0]) + (0 if closed else 1)
    return (f"; the data turn back by more than 170° at {len(hit)} point(s) (the first: point {first}), "
            f"where the curve must double back in a hairpin: fit the data instead of interpolating them, or "
            f"thin them there")


def _failure(spline, sol: Solution):
    hint = ""
    rho = spline.rho
    scale = float(np.mean(np.hypot(*np.diff(sol.problem.data_points, axis=0).T)))
    small = np.flatnonzero(np.isfinite(rho) & (np.abs(rho) < 1e-3 * scale))
    if len(small):
        hint = (f"; the radius at knot {int(small[0])} shrinks to zero: these data may admit no spline "
                f"of this kind with these end conditions (try end_tangents='free', other end "
                f"tangents, a clothoid span, or more points)")
    hint += _hairpin_hint(np.asarray(sol.problem.data_points, float), bool(sol.problem.layout.closed))
    return ConvergenceError(
        f"Newton did not converge after {sol.iterations} iterations: residual {sol.residual:.3e} "
        f"({sol.message}){hint}",
        result=spline,
    )


def interpolate(points, spline_options=None, *, tol: float = 1e-12, maxiter: int = 50, backend: str = "auto",
                raise_on_failure: bool = True, callback=None, polish=None, **options):
    """Curvature-continuous spiral spline through ``points`` (Kuroda, Kuragano, Kubo 1998).

    ``build_problem(points, **options)`` → :func:`solve` → :func:`spline_from_solution`.

    Parameters
    ----------
    points : array_like, shape (n+1, 2)
        Data points p_0 … p_n.
    spline_options : SplineOptions, optional
        The options below parsed once (:class:`~symspiral.core.options.SplineOptions`), for a caller
        that solves many times with the same ones; keywords given beside it override its values.
    end_tangents : "not-a-knot", "cubic", "free" or (float, float)
        End conditions.  ``"not-a-knot"`` (default): the first two spans are one arc and so are the
        last two (Kuroda's merge, Fig. 2(d), at both ends), so that samples of one log spiral (of one
        clothoid with ``kind="clothoid"``) give that curve back; an end keeps the cubic's tangent
        where its merge is not well posed (3 points, a double knot at point 1 or n − 1, end spans
        of two families or of a family other than the log spiral and the clothoid; a merge asked
        for there stands for that end), ``formulation="reduced"`` keeps the cubic's, and closed contours, point types and straight spans take each piece cubic's
        tangents.  ``"cubic"``: the cubic C² interpolant's end tangents, the paper's (Fig. 2(c));
        ``"free"``: none (minimum-norm Newton, Fig. 4); or two tangent angles in radians.  Other
        constraints come on top of the end condition, as they always did.  Where the not-a-knot
        system does not converge (merged end spans may admit no spline where the data bend sharply
        near an end), the cubic's end tangents are solved instead (the spline's ``constraints``
        record which); not where not-a-knot names the cubic's ends already (closed contours, point
        types, straight spans, the reduced formulation): that would be the same solve again.
    tangents : dict, optional
        ``{point: angle}`` tangent angle constraints (radians, taken modulo 2π on the branch nearest
        the cubic's tangent there).
    radii, curvatures : dict, optional
        ``{point: value}`` signed radius (curvature) constraints, positive where the curve turns
        left; at a double knot the value is ``(value, "before" | "after")``.
    merge : sequence of int
        Span i in ``merge``: spans i and i+1 form one spiral arc (Fig. 2(d)).
    multiplicity : sequence of int, optional
        Knot multiplicities m_i ∈ {1, 2} (eq. (4)), ends 1; 2 lets the radius jump (G1) at point i.
    constraints : sequence
        More constraints: :class:`~symspiral.core.constraints.Tangent`, ``Radius``, ``Curvature``,
        ``Merge``, ``Equation``, or expressions in the unknowns ``rho_j``, ``ds_i``, ``theta_i``
        (``"ds_0 - ds_1"``).
    kind : str
        Segment family: ``"auto"`` (default: log spirals wherever the data do not inflect, a
        clothoid span where they do — Kuroda et al. sec. 6.1, Fig. 5), ``"logspiral"`` (the paper's
        pure family: an inflection is an error), ``"clothoid"``, ``"lac"`` with ``alpha`` (or
        ``"lac:ALPHA"``).  Where the log-spiral spans of ``"auto"`` do not converge (a G2
        log-spiral spline may not exist on sparse samples of an eccentric curve), every span is
        made a clothoid span and solved again.
    alpha : float, optional
        LCG slope of ``kind="lac"`` (1 log spiral, −1 clothoid, 0 Nielsen, 2 circle involute).
    span_kinds : dict, optional
        ``{span: family}`` overrides per span (``{3: "clothoid"}``).
    segments_per_span : int
        Split every span into this many segments of equal arclength (sec. 6.2), merged by default.
    release : sequence of int
        Data spans whose segments are *not* merged into one arc.
    formulation : {"full", "reduced"}
        ``"full"``: the unknowns of eq. (11) (sparse, O(n)); ``"reduced"``: θ_1…θ_n eliminated
        through eq. (10), the paper's slower alternative (dense Jacobian), for comparison.
    tol : float
        Newton target for the max scaled residual (lengths relative to the span chord, angles in
        radians); never below the residuals' round-off level.
    maxiter : int
        Cap on the Newton steps from one start, its compiled and general routes together: where the
        compiled engine stops short of convergence, the general Newton goes on from its iterate with
        the steps that are left (none where the engine took them all: the solve stops at the cap).
        A run from another start or of another system (the general problem's own start after the
        engine's merged clothoid ends, the iterate of an engine run that stalled by the general
        Newton's rule, circle starts, ``kind="auto"``'s clothoid spans, the cubic's end tangents)
        runs under the cap again.  The spline's ``iterations``, ``residual_history`` and ``routes``
        count the runs on the path to the result (a fallback run that fails as well is not counted).
    backend : {"auto", "numpy", "c", "symengine"}
        Kernel back end; ``"auto"`` is compiled C where a C compiler exists, else numpy.
    raise_on_failure : bool
        Raise :class:`~symspiral.errors.ConvergenceError` when Newton does not converge (default);
        otherwise return the last iterate with ``converged=False``.
    callback : callable, optional
        ``callback(iteration, u, residual)`` after each Newton evaluation.
    polish : bool or "double", optional
        True: the stored unknowns refined to the correctly rounded solution
        (:func:`symspiral.polish`); "double": double-precision Newton steps on the data's own
        equations until every residual is at its rounding level; False: the solver's iterate as
        it is.  Default None: "double" where the solver's stopping rule can leave residuals above
        their rows' rounding level (minimum-norm systems, quadrature families), else False.  The
        compiled solve of a family other than the log spiral and the clothoid takes those steps
        inside its engine (also with False), so None adds nothing there.

    Returns
    -------
    Spline

    Raises
    ------
    InputError
        Bad points or options, an inflection in the data with ``kind="logspiral"``, too many or
        dependent constraints.
    ConvergenceError
        Newton did not converge (the message gives the iterations and the residual reached).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 6)
    >>> sp = interpolate(np.c_[2 * np.cos(a), 2 * np.sin(a)], end_tangents=(np.pi / 2, 3 * np.pi / 2))
    >>> bool(np.allclose(sp.rho, 2.0, atol=1e-10))   # points on a circle of radius 2, its end tangents
    True
    """
    if spline_options is None and callback is None and polish is None and raise_on_failure is True:
        thin = None
        given = options
        if "closed" in options and options["closed"] is False:  # the default said: the routes taken without it
            given = {k: v for k, v in options.items() if k != "closed"}
        if not given:
            thin = _fast.interpolate_thin(points, backend, tol, maxiter, True, True)  # the common small solve, see there
        elif len(given) <= 2 and given.get("closed") is True:  # closed=True, maybe a kind: the same
            kind = "auto" if len(given) == 1 else given.get("kind")
            if kind is not None:
                thin = _fast.interpolate_thin_closed(points, kind, backend, tol, maxiter)
        elif len(given) == 1 and type(given.get("kind")) is str and given["kind"] == "clothoid":
            thin = _fast.interpolate_thin_clothoid(points, backend, tol, maxiter)  # open clothoids: the same
        if thin is not None and thin[1] is None:  # a merged log-spiral end at its pole: kind="auto"'s clothoid
            thin = _auto_after_pole(points, None, thin[0], tol, maxiter, backend)  # None: the route below
        if thin is not None:
            if thin[1]:
                _warn_loops(thin[0])  # near a loop threshold: measured as below
            return thin[0]
    from .options import SplineOptions

    if spline_options is not None and not isinstance(spline_options, SplineOptions):
        raise InputError(f"interpolate takes the points and then the options as keywords (or one SplineOptions), "
                         f"not {type(spline_options).__name__}")
    opts = SplineOptions.parse(options) if spline_options is None else \
        (spline_options.replace(**options) if options else spline_options)  # parsed once for every stage below
    if polish not in (None, True, False, "double"):
        raise InputError(f"polish must be True, False or 'double', not {polish!r}")
    backend = resolve_backend(backend)
    tol, maxiter = _check_tol(tol), _check_maxiter(maxiter)
    if not isinstance(raise_on_failure, (bool, np.bool_)):
        raise InputError(f"raise_on_failure must be True or False, not {raise_on_failure!r}")
    if callback is not None and not callable(callback):
        raise InputError(f"callback must be callable, not {callback!r}")
    start, spline, sol = None, None, None
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # overflow on the way is handled by the line search
        if backend == "c" and callback is None:
            from .fast import interpolate_compiled

            spline, start = interpolate_compiled(points, opts, tol, maxiter)
            if isinstance(start, _fast.Pole) and opts.auto:
                spline = _auto_after_pole(points, opts, start, tol, maxiter)  # None: the path below
        engine = spline is not None  # the compiled engine solved it, its rounding-level finish included
        if spline is not None and spline.kappa is not None and len(set(spline.families)) == 1 and \
                _looping_spans(spline):  # (a mixed spline's compiled start is the general problem's own)
            # the compiled solve's own (cubic) start led to a looping clothoid spline: solve again from
            # the minimal G1 clothoids (core.start.clothoid_g1_start), keep the one that loops less
            sol = solve(build_problem(points, opts), backend=backend, tol=tol, maxiter=maxiter)
            again = spline_from_solution(sol) if sol.converged else None
            if again is not None and _looping_spans(again) < _looping_spans(spline):
                _after_looping(again, spline, "compiled", "unlooped: own start")  # both solves' steps
                spline, engine = again, False
            sol = None
        if spline is None:
            problem = build_problem(points, opts)
            if isinstance(start, _fast.Pole):
                # the compiled solve's merged end arc heads for its spiral's pole, which no Newton from
                # there leaves: its iterate as the failed solve, the fallbacks at once
                sol = Solution(problem, np.array(start.u, float), False, start.iterations, start.residual,
                               list(start.history), start.message, list(problem.rows), "compiled",
                               (("compiled", int(start.iterations)),))
            elif start is not None:  # (a core.fast.Iterate) the general Newton goes on under what is left
                sol = _after_compiled(problem, start, backend, tol, maxiter, callback)
            else:
                sol = solve(problem, backend=backend, tol=tol, maxiter=maxiter, callback=callback)
            if not sol.converged and opts.auto:
                again, it = _auto_compiled(points, opts, problem, sol, backend, tol, maxiter, callback)
                if again is not None:
                    spline, engine, sol = again, True, None
                else:
                    sol = _auto_fallback(points, opts, problem, sol, backend, tol, maxiter, callback, it)
            if sol is not None:
                spline = spline_from_solution(sol)
    if sol is not None and not sol.converged:
        if isinstance(opts.end_tangents, str) and opts.end_tangents == "not-a-knot" and not opts.ends_are_cubic \
                and not str(sol.message).startswith("iteration cap") and (opts.auto or _merged_ends(sol)):
            # merged end spans may admit no spline where the data bend sharply near an end (a
            # curvature that grows without bound there): the paper's cubic end tangents, as the
            # spline's records then say (not on the iteration cap: that bounds the work asked for;
            # nor where not-a-knot already names the cubic's ends, a closed contour's periodic cubic
            # among them: SplineOptions.ends_are_cubic, the same solve again)
            try:
                cubic = interpolate(points, opts.replace(end_tangents="cubic"), tol=tol, maxiter=maxiter,
                                    backend=backend, raise_on_failure=True, callback=callback, polish=polish)
            except ConvergenceError:
                pass
            else:  # its figures count the not-a-knot solve's steps too (as kind="auto"'s fallback's do)
                _after_failed(cubic, sol, tuple(("cubic ends: " + label, k) for label, k in cubic.routes) or
                              (("cubic ends", int(cubic.iterations)),))
                return cubic
        if raise_on_failure:
            raise _failure(spline, sol)
        return spline
    if spline.kappa is not None and _looping_spans(spline):
        # loops that a start through the data's hairpins may avoid: solved again from there
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            again = _unlooped(points, opts, spline, backend, tol, maxiter)
        if again is not None:
            _after_looping(again, spline, "compiled" if engine else "general", "unlooped: hairpin start")
            # the general path solved it: its default polish applies (the engine's finish was the looping one's)
            spline, engine = again, False
    _warn_loops(spline)  # a loop never passes silently
    return _polished(spline, polish, compiled=engine)


def _merged_ends(sol: Solution) -> bool:
    """Whether the failed not-a-knot solve ``sol`` merged an end's spans (a merge row among its rows):
    where it merged none (each end kept the cubic's tangent: a log-aesthetic or declared family, whose
    merge row is not its own arc), the cubic's ends are the same solve again (not so for ``kind="auto"``,
    whose clothoid fallback merges its ends where its log spirals did not)."""
    rows = getattr(getattr(sol, "problem", None), "rows", None)
    if rows is None:
        return True
    return any(r.kind.name == "merge" for r in rows)


def _polished(spline, polish, compiled: bool = False):
    """``spline`` polished as ``interpolate``'s ``polish`` option asks (see there).

    By default the double-precision finish runs where the solver's global stopping rule can leave rows
    above their rounding level: wide systems, and families other than the log spiral and the clothoid
    (quadrature chords, declared forms; a quadratic-radius or lac:0.5 spline was seen at 20x its rows'
    rounding level), and general-path splines with merge rows (the default not-a-knot ends) and
    clothoid spans or free points.  A spline from the compiled engine (``compiled``: always square)
    has had that finish inside the engine (``ws_finish`` in ``codegen/whole_solve_engine.c``, built
    into the kernels of every family but the log spiral and the clothoid), so it is not repeated from
    Python here."""
    if polish is None:  # the compiled solve takes square systems only: no layout to build for it
        wide = not compiled and spline.layout.size > 3 * len(spline.ds) + len(spline.constraints)
        quad = bool(set(spline.families) - {"logspiral", "clothoid"})
        # the general Newton's stopping rule on merged (not-a-knot) ends was seen to leave a tangent
        # row at 1e4 times its rounding level (300 points, kind="auto" with clothoid spans; two
        # segments per span: 41 times)
        # (the compiled solve's merged clothoid ends had that finish in its engine; no free point is in
        # a spline of the compiled solve, single or batched)
        merged = not compiled and ("clothoid" in spline.families or bool(spline.free_points)) and \
            any(c.get("kind") == "merge" for c in spline.constraints)
        polish = "double" if wide or (quad and not compiled) or merged else False
    if polish is False:
        return spline
    if polish not in (True, "double"):
        raise InputError(f"polish must be True, False or 'double', not {polish!r}")
    from symspiral.hooks import provided  # verify/polish.py's, registered by verify (which sits above core)

    return provided("finish")(spline) if polish == "double" else provided("polish")(spline)
