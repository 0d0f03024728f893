"""``interpolate_many``: many independent splines solved together, one kernel call per Newton iteration.

Each spline is set up exactly as :func:`symspiral.interpolate` sets it up (its checks, end
conditions, constraint rows and cubic starting values).  The systems are then stacked into one
block-diagonal system: the spans of all splines go through one vectorized kernel call per family and
per evaluation, constraint rows of one kind through one call, and one sparse (banded) factorization
gives every spline's Newton step (a block-diagonal matrix decouples, so the minimum-norm step of the
whole is the minimum-norm step of each block).  Line search, stopping and the polish to round-off
are per spline, with convergence masks: a spline that is done stops moving, and one whose Newton
iteration fails (no descent, singular block, iteration cap) is solved again on its own by
:func:`~symspiral.interpolate`, with its Levenberg–Marquardt and minimum-norm fallbacks.  A spline
whose input is invalid yields its :class:`~symspiral.errors.InputError` in the result list; none of
this stops the others.

``executor="dask"`` splits the point sets into chunks and solves each chunk this way on the workers
of a ``dask.distributed`` client (a ``LocalCluster`` unless a client is given).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Iterable, Sequence

import numpy as np

from .errors import ConvergenceError, InputError
from .numeric.newton import FixedPattern, SingularJacobian, newton_step
from .spline import Spline

__all__ = ["interpolate_many"]

_EPS16 = 16 * np.finfo(float).eps
# options the stacked solver handles itself; anything else is passed to the per-spline set-up
_SOLVER_OPTIONS = ("tol", "maxiter", "raise_on_failure", "callback")


def interpolate_many(
    point_sets: Iterable,
    *,
    executor: str | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    errors: str = "return",
    **options,
) -> list:
    """Solve many independent splines with one vectorized kernel call per Newton iteration.

    Parameters
    ----------
    point_sets : iterable of array_like, each of shape (n_k + 1, 2)
        The data points of each spline (sizes may differ).
    executor : {None, "dask"}
        ``None``: in this process.  ``"dask"``: chunks of ``chunk_size`` point sets are solved on the
        workers of ``client`` (a ``dask.distributed.Client``; by default one on a new ``LocalCluster``,
        closed afterwards).
    client : dask.distributed.Client, optional
    chunk_size : int, optional
        Point sets per dask task (default: about four tasks per worker).
    errors : {"return", "raise"}
        An invalid point set gives its :class:`~symspiral.errors.InputError` in the result list
        (``"return"``), or raises it (``"raise"``).
    **options
        Options of :func:`symspiral.interpolate` (``end_tangents``, ``kind``, ``backend``, ``tol``,
        ``maxiter``, constraints, …), the same for every spline.  ``raise_on_failure`` defaults to
        False here: a spline that does not converge is returned with ``converged=False``.

    Returns
    -------
    list
        One :class:`~symspiral.spline.Spline` per point set, in order (or an ``InputError``).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 6)
    >>> sets = [np.c_[r * np.cos(a), r * np.sin(a)] for r in (1.0, 2.0, 3.0)]
    >>> [round(float(s.rho[0]), 9) for s in interpolate_many(sets)]
    [1.0, 2.0, 3.0]
    """
    point_sets = list(point_sets)
    if errors not in ("return", "raise"):
        raise ValueError(f"errors must be 'return' or 'raise', not {errors!r}")
    if executor is None:
        return _solve_local(point_sets, errors=errors, **options)
    if executor == "dask":
        return _solve_dask(point_sets, client=client, chunk_size=chunk_size, errors=errors, **options)
    raise ValueError(f"unknown executor {executor!r}: use None or 'dask'")


# ----------------------------------------------------------------------------- dask
def _chunk_job(chunk, errors, options):
    """Worker task: solve a chunk locally; splines travel as JSON (plain data)."""
    out = []
    for s in _solve_local(chunk, errors="return", **options):
        out.append(("spline", s.to_json()) if isinstance(s, Spline) else ("error", str(s)))
    return out


def _solve_dask(point_sets, *, client, chunk_size, errors, **options):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("executor='dask' needs dask.distributed: pip install 'symspiral[dask]'") from exc
    own = client is None
    if own:
        cluster = LocalCluster(processes=True, threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
        size = chunk_size or max(1, -(-len(point_sets) // (4 * workers)))
        chunks = [[np.asarray(p, float) for p in point_sets[i : i + size]] for i in range(0, len(point_sets), size)]
        futures = client.map(_chunk_job, chunks, errors=errors, options=options, pure=False)
        results = client.gather(futures)
    finally:
        if own:
            client.close()
            cluster.close()
    out = []
    for part in results:
        for kind, payload in part:
            if kind == "spline":
                out.append(Spline.from_json(payload))
            else:
                exc = InputError(payload)
                if errors == "raise":
                    raise exc
                out.append(exc)
    return out


# ----------------------------------------------------------------------------- set-up
@dataclasses.dataclass
class _Problem:
    """One spline's system, start and solver state inside the stack."""

    index: int
    points: np.ndarray
    template: Spline
    system: Any
    u0: np.ndarray


def _setup(points, options):
    """System and start of one spline, exactly as ``interpolate`` builds them (no Newton step)."""
    from .constraints import row_from_dict
    from .interpolate import interpolate
    from .system import System

    starts = []
    setup_opts = {k: v for k, v in options.items() if k not in _SOLVER_OPTIONS}
    tmpl = interpolate(points, maxiter=0, raise_on_failure=False, callback=lambda it, u, r: starts.append(u.copy()),
                       **setup_opts)
    lay = tmpl.layout
    rows = [row_from_dict(dict(c), lay) for c in tmpl.constraints]
    system = System(np.asarray(tmpl.points, float), lay, tuple(tmpl.families), rows,
                    backend=options.get("backend", "numpy"))
    if not starts or len(starts[0]) != system.n_unknowns or len(system._free):
        return tmpl, None, None  # a layout this solver does not stack (free points): solved alone
    return tmpl, system, starts[0]


def _solve_alone(points, options):
    from .interpolate import interpolate

    opts = dict(options)
    opts["raise_on_failure"] = False
    return interpolate(points, **opts)


def _solve_local(point_sets: Sequence, *, errors: str, **options) -> list:
    options = dict(options)
    options.setdefault("raise_on_failure", False)
    raise_on_failure = bool(options["raise_on_failure"])
    out: list = [None] * len(point_sets)
    problems: list[_Problem] = []
    alone = []
    for i, pts in enumerate(point_sets):
        try:
            tmpl, system, u0 = _setup(pts, options)
        except InputError as exc:
            if errors == "raise":
                raise
            out[i] = exc
            continue
        if system is None or options.get("callback") is not None:
            alone.append(i)
        else:
            problems.append(_Problem(i, np.asarray(tmpl.points, float), tmpl, system, u0))
    if problems:
        stack = _Stack(problems)
        tol = float(options.get("tol", 1e-12))
        maxiter = int(options.get("maxiter", 50))
        for prob, (x, ok, its, hist) in zip(problems, stack.solve(tol, maxiter)):
            if ok:
                out[prob.index] = _spline(prob, x, its, hist)
            else:
                alone.append(prob.index)
    for i in sorted(alone):
        try:
            out[i] = _solve_alone(point_sets[i], options)
        except InputError as exc:
            if errors == "raise":
                raise
            out[i] = exc
    if raise_on_failure:
        for s in out:
            if isinstance(s, Spline) and not s.converged:
                raise ConvergenceError(f"a spline of the batch did not converge: residual {s.residual:.3e}", result=s)
    return out


def _spline(prob: _Problem, u: np.ndarray, iterations: int, history: list) -> Spline:
    lay = prob.system.layout
    n = lay.n
    knots = u[: lay.K + 1]
    is_k = np.array([lay.kind(j) == "kappa" for j in range(lay.K + 1)], bool)
    with np.errstate(divide="ignore"):
        rho = np.where(is_k, 1.0 / knots, knots)
        kappa = np.where(is_k, knots, 1.0 / knots) if is_k.any() else None
    return dataclasses.replace(
        prob.template,
        rho=rho,
        kappa=kappa,
        ds=u[lay.ds(np.arange(n))].copy(),
        theta=u[lay.theta(np.arange(n + 1))].copy(),
        iterations=int(iterations),
        residual=float(history[-1]),
        converged=True,
        residual_history=tuple(history),
    )


# ----------------------------------------------------------------------------- the stacked system
class _Stack:
    """The block-diagonal system of several splines: one kernel call per family and evaluation."""

    def __init__(self, problems: list[_Problem]):
        from .codegen.kernels import family_kernels

        self.problems = problems
        systems = [p.system for p in problems]
        self.K = len(systems)
        nu = np.array([s.n_unknowns for s in systems])
        ne = np.array([s.n_equations for s in systems])
        self.u_off = np.concatenate([[0], np.cumsum(nu)])
        self.r_off = np.concatenate([[0], np.cumsum(ne)])
        self.N, self.M = int(self.u_off[-1]), int(self.r_off[-1])
        # spans of all splines, in one list: global unknown columns, Δp, chord, inverse flags, row of x
        cols, dps, chords, inv_a, inv_b, fam, row0 = [], [], [], [], [], [], []
        for k, s in enumerate(systems):
            cols.append(s.span_cols + self.u_off[k])
            dps.append(s.dp)
            chords.append(s.chord)
            inv_a.append(s._inv_a)
            inv_b.append(s._inv_b)
            fam += list(s.families)
            row0.append(self.r_off[k] + 3 * np.arange(s.layout.n))
        self.span_cols_t = np.ascontiguousarray(np.concatenate(cols).T)
        self.dp_t = np.ascontiguousarray(np.concatenate(dps).T)
        self.inv_chord = 1.0 / np.concatenate(chords)
        self.inv_a, self.inv_b = np.concatenate(inv_a), np.concatenate(inv_b)
        self.any_inv = bool(self.inv_a.any() or self.inv_b.any())
        self.S = len(fam)
        fam = np.array(fam)
        self.groups = [(f, np.flatnonzero(fam == f)) for f in dict.fromkeys(fam.tolist())]
        backend = systems[0].backend
        self.kernels = {f: family_kernels(f, backend) for f, _ in self.groups}
        row0 = np.concatenate(row0)
        span_rows = (row0[None, :] + np.arange(3)[:, None])  # (3, S)
        self.span_rows = span_rows
        # constraint rows of one kind across all splines
        by_kind: dict = {}
        for k, s in enumerate(systems):
            n = s.layout.n
            for kind, idx, ccols, params in s._groups:
                by_kind.setdefault((kind, ccols.shape[1], params.shape[1]), []).append(
                    (self.r_off[k] + 3 * n + idx, ccols + self.u_off[k], params))
        self.cgroups = []
        for (kind, _, _), parts in by_kind.items():
            self.cgroups.append((kind, np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                                 np.concatenate([p[2] for p in parts])))
        # the fixed pattern: span entries in (3, 5, S) order, then constraint gradients
        rr = [np.broadcast_to(span_rows[:, None, :], (3, 5, self.S)).ravel()]
        cc = [np.broadcast_to(self.span_cols_t[None], (3, 5, self.S)).ravel()]
        for _, rows, ccols, _ in self.cgroups:
            rr.append(np.repeat(rows, ccols.shape[1]))
            cc.append(ccols.ravel())
        self.pattern = FixedPattern(np.concatenate(rr), np.concatenate(cc), (self.M, self.N))
        self.nnz = len(self.pattern.entry_rows) if not self.pattern._dups else None
        self.col_scale = np.concatenate([s.column_scale(float(np.mean(s.chord))) for s in systems])
        self.lock = np.concatenate([s.sign_locked() for s in systems])
        self.row_block = np.repeat(np.arange(self.K), ne)
        self.col_block = np.repeat(np.arange(self.K), nu)

    def evaluate(self, U):
        S = self.S
        X = np.empty((7, S))
        np.take(U, self.span_cols_t, out=X[:5])
        X[5:] = self.dp_t
        V = X[:5]
        if self.any_inv:
            V[0, self.inv_a] = 1.0 / V[0, self.inv_a]
            V[1, self.inv_b] = 1.0 / V[1, self.inv_b]
        data = np.empty(15 * S + sum(c.shape[0] * c.shape[1] for _, _, c, _ in self.cgroups))
        jac = data[: 15 * S].reshape(3, 5, S)
        res = np.empty((3, S))
        for fam, idx in self.groups:
            kern = self.kernels[fam]
            out = kern.span_stacked(X) if len(self.groups) == 1 else kern.span(*X[:, idx])
            res[:, idx] = out["residual"]
            jac[:, :, idx] = out["jacobian"]
        if self.any_inv:
            jac[:, 0, self.inv_a] *= -(V[0, self.inv_a] ** 2)
            jac[:, 1, self.inv_b] *= -(V[1, self.inv_b] ** 2)
        res[0:2] *= self.inv_chord
        jac[0:2] *= self.inv_chord
        f = np.empty(self.M)
        f[self.span_rows] = res
        k = 15 * S
        for kind, rows, ccols, params in self.cgroups:
            args = [U[ccols[:, j]] for j in range(ccols.shape[1])] + [params[:, j] for j in range(params.shape[1])]
            out = kind.kernel(*args)
            f[rows] = out["value"]
            g = out["grad"].T
            data[k : k + g.size] = g.ravel()
            k += g.size
        return f, self.pattern.matrix(data)

    # per-block reductions
    def _block_max(self, v_rows):
        out = np.zeros(self.K)
        np.maximum.at(out, self.row_block, v_rows)
        return out

    def _block_norm2(self, f):
        return np.sqrt(np.bincount(self.row_block, weights=f * f, minlength=self.K))

    def solve(self, tol: float, maxiter: int):
        """Damped Newton per block with masks; returns ``(u, converged, iterations, history)`` per spline."""
        K = self.K
        U = np.concatenate([p.u0 for p in self.problems]).astype(float)
        f, J = self.evaluate(U)
        done = np.zeros(K, bool)  # converged (and polished)
        failed = np.zeros(K, bool)
        polish = np.full(K, -1)  # ≥ 0: polishing steps taken after convergence
        its = np.zeros(K, int)
        hist: list[list] = [[] for _ in range(K)]
        r = self._block_max(np.abs(f))
        for k in range(K):
            hist[k].append(float(r[k]))
        while True:
            floor = _EPS16 * self._block_max(self.pattern.abs_matvec(J, U))
            bad = ~np.isfinite(r)
            failed |= bad & ~done
            newly = ~done & ~failed & (polish < 0) & (r <= np.maximum(tol, floor))
            polish[newly] = 0
            # polishing blocks finish at round-off, after 3 steps, or at the cap
            fin = (polish >= 0) & ~done & ((r <= floor) | (polish >= 3) | (its >= maxiter))
            done |= fin
            failed |= ~done & (polish < 0) & (its >= maxiter)
            active = ~done & ~failed
            if not active.any():
                break
            try:
                step = newton_step(J, f, self.col_scale)
            except SingularJacobian:
                step = self._blockwise_steps(J, f, active, failed)
                active = ~done & ~failed
                if not active.any():
                    break
            step[~active[self.col_block]] = 0.0
            pol = active & (polish >= 0)
            # fraction to the boundary per block
            alpha = np.ones(K)
            shrink = self.lock & (step * U < 0) & active[self.col_block]
            if shrink.any():
                ratio = np.full(self.N, np.inf)
                ratio[shrink] = 0.9 * np.abs(U[shrink]) / np.abs(step[shrink])
                lim = np.full(K, np.inf)
                np.minimum.at(lim, self.col_block, ratio)
                alpha = np.minimum(1.0, lim)
                alpha[pol] = 1.0
            norm0 = self._block_norm2(f)
            pending = active.copy()
            accepted = np.zeros(K, bool)
            Unew, fnew = U.copy(), f.copy()
            consistent = None
            while pending.any():
                Ut = U + (alpha * pending)[self.col_block] * step
                ft, Jt = self.evaluate(Ut)
                nt = self._block_norm2(ft)
                rt = self._block_max(np.abs(ft))
                ok = pending & np.isfinite(nt) & np.where(pol, rt <= 0.5 * r, nt <= (1.0 - 1e-4 * alpha) * norm0)
                if consistent is None:  # every block took its first trial: ft, Jt hold at the new point
                    consistent = bool(np.array_equal(ok, pending))
                Unew[ok[self.col_block]] = Ut[ok[self.col_block]]
                fnew[ok[self.row_block]] = ft[ok[self.row_block]]
                accepted |= ok
                # a polishing block whose full step does not halve the residual is done where it is
                stop_pol = pending & pol & ~ok
                done |= stop_pol
                pending &= ~ok & ~stop_pol
                alpha[pending] *= 0.5
                gave_up = pending & (alpha < 2.0**-12 * 0.999)
                failed |= gave_up
                pending &= ~gave_up
            its[accepted] += 1
            polish[accepted & pol] += 1
            U = Unew
            if consistent:
                f, J = fnew, Jt
            else:
                f, J = self.evaluate(U)
            r = self._block_max(np.abs(f))
            for k in np.flatnonzero(accepted):
                hist[k].append(float(r[k]))
        out = []
        for k in range(K):
            u = U[self.u_off[k] : self.u_off[k + 1]].copy()
            out.append((u, bool(done[k] and not failed[k]), int(its[k]), hist[k]))
        return out

    def _blockwise_steps(self, J, f, active, failed):
        """Newton steps block by block (after a singular stacked factorization); singular blocks fail."""
        Jc = J.tocsr()
        step = np.zeros(self.N)
        for k in np.flatnonzero(active):
            r0, r1 = self.r_off[k], self.r_off[k + 1]
            c0, c1 = self.u_off[k], self.u_off[k + 1]
            try:
                step[c0:c1] = newton_step(Jc[r0:r1, c0:c1].tocsc(), f[r0:r1], self.col_scale[c0:c1])
            except (SingularJacobian, RuntimeError, ValueError):
                failed[k] = True
        return step
