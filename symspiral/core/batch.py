"""``interpolate_many``: many independent splines solved together, one kernel call per Newton iteration.

Each spline's :class:`~symspiral.core.problem.Problem` is built by the same ``build_problem`` as
:func:`symspiral.interpolate` uses (its checks, end conditions, constraint rows and cubic starting
values); :func:`symspiral.core.solver.solve_many` then stacks the systems into one block-diagonal
system (:meth:`System.stacked <symspiral.core.system.System.stacked>`): the spans of all splines go through one vectorized kernel call per family and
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

import warnings
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import InputError
from symspiral.core.spline import Spline

__all__ = ["interpolate_many"]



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
        One :class:`~symspiral.core.spline.Spline` per point set, in order (or an ``InputError``).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 6)
    >>> sets = [np.c_[r * np.cos(a), r * np.sin(a)] for r in (1.0, 2.0, 3.0)]
    >>> tangents = (np.pi / 2, 3 * np.pi / 2)            # the circles' own end tangents
    >>> [round(float(s.rho[0]), 9) for s in interpolate_many(sets, end_tangents=tangents)]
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


# ----------------------------------------------------------------------------- local
def _solve_local(point_sets: Sequence, *, errors: str, **options) -> list:
    from .problem import build_problem
    from .solver import _auto_fallback, _failure, interpolate, resolve_backend, solve_many, spline_from_solution

    from .options import SplineOptions

    options = dict(options)
    raise_on_failure = bool(options.pop("raise_on_failure", False))
    solver_opts = {k: options.pop(k) for k in ("tol", "maxiter") if k in options}
    backend = resolve_backend(options.pop("backend", "auto"))
    callback = options.pop("callback", None)
    opts = SplineOptions.parse(options, caller="interpolate")  # parsed once for every set
    from .fast import ALONE

    out: list = [None] * len(point_sets)
    problems, where = [], []
    if backend == "c" and callback is None:
        from .fast import interpolate_many_compiled
        from .solver import _check_maxiter, _check_tol

        tol = _check_tol(solver_opts.get("tol", 1e-12))
        maxiter = _check_maxiter(solver_opts.get("maxiter", 50))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fast = interpolate_many_compiled(point_sets, opts, tol, maxiter)
        if fast is not None:
            out = fast
    for i, pts in enumerate(point_sets):
        if out[i] is not None and out[i] is not ALONE:
            continue
        try:
            if callback is not None or out[i] is ALONE:  # per-iteration reports; or as interpolate goes on
                out[i] = interpolate(pts, opts, backend=backend, callback=callback, **solver_opts,
                                     raise_on_failure=raise_on_failure and out[i] is ALONE)
                continue
            problems.append(build_problem(pts, opts))
            where.append(i)
        except InputError as exc:
            if errors == "raise":
                raise
            out[i] = exc
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for i, p, sol in zip(where, problems, solve_many(problems, backend=backend, **solver_opts)):
            if not sol.converged and opts.auto:
                sol = _auto_fallback(point_sets[i], opts, p, sol, backend, solver_opts.get("tol", 1e-12),
                                     solver_opts.get("maxiter", 50), None)  # as interpolate does
            out[i] = spline_from_solution(sol)
            if raise_on_failure and not sol.converged:
                raise _failure(out[i], sol)
    from .solver import _polished  # interpolate's default finish (minimum-norm and quadrature sets), as there

    return [_polished(s, None) if isinstance(s, Spline) and s.converged and s is not ALONE else s for s in out]
