"""``interpolate_many``: many independent splines solved together.

Where the options are ones the compiled whole solve covers (log spirals; end tangents, tangent pins,
merges, double knots), the point sets of one length are stacked and go through one compiled call
(``solve_stack`` in ``codegen/whole_solve_engine.c``: each set framed, solved and its unknowns scaled
to data units), which releases the GIL: ``executor="threads"`` runs chunks of the sets on several
threads at once, with results bit-identical to the serial call (each set is solved on its own, whatever
chunk it is in).  One more compiled call (``build_splines``) makes the ``Spline`` objects.

Sets whose options the stack does not take but :func:`symspiral.interpolate` gives its compiled engine
(clothoid splines, closed contours, declared families) are solved one by one by ``interpolate`` itself,
so they are its splines to the last bit.  The other point sets (options outside the compiled engine)
go the general way: each spline's :class:`~symspiral.core.problem.Problem` is
built by the same ``build_problem`` as :func:`symspiral.interpolate` uses (its checks, end
conditions, constraint rows and cubic starting values); :func:`symspiral.core.solver.solve_many`
then stacks the systems into one block-diagonal system
(:meth:`System.stacked <symspiral.core.system.System.stacked>`) with one Newton and per-spline
convergence masks, and a spline whose stacked iteration fails is solved again on its own by
:func:`~symspiral.interpolate`, with its Levenberg–Marquardt and minimum-norm fallbacks.  A spline
whose input is invalid yields its :class:`~symspiral.errors.InputError` in the result list; none of
this stops the others.

``executor="dask"`` sends chunks to the workers of a ``dask.distributed`` client: one given
(``client=``, any cluster), else a local cluster of threads in this process, or of worker processes
with ``processes=True`` (which needs the calling script's ``if __name__ == "__main__":`` guard; its
absence is detected before any process starts).  A chunk whose task fails (its worker died) is
submitted once more; if it fails again each of its sets gets a :class:`BatchError` naming its index.
"""

from __future__ import annotations

import _thread
import ast
import dataclasses
import gc
import operator
import os
import sys
import threading
import warnings
from typing import Any, Iterable, Optional, Sequence

import numpy as np

from ..errors import InputError, SymspiralError
from symspiral.core.spline import Spline

__all__ = ["interpolate_many", "BatchError"]

_EXECUTORS = (None, "serial", "threads", "dask")


class BatchError(SymspiralError, RuntimeError):
    """A point set of ``interpolate_many`` that was not solved because its chunk failed twice on the
    executor (a Dask worker died while solving it, or the task raised); ``index`` is its position."""

    exit_code = 1

    def __init__(self, message: str, index: int):
        super().__init__(message)
        self.index = index


def interpolate_many(
    point_sets: Iterable,
    *,
    executor: str | None = None,
    workers: int | None = None,
    client: Any = None,
    processes: bool = False,
    chunk_size: int | None = None,
    progress: bool = False,
    errors: str = "return",
    **options,
) -> list:
    """Solve many independent splines together: one compiled call per chunk of point sets.

    Parameters
    ----------
    point_sets : iterable of array_like, each of shape (n_k + 1, 2), or an array (S, n + 1, 2)
        The data points of each spline (sizes may differ).
    executor : {None, "serial", "threads", "dask"}
        ``None`` or ``"serial"``: in this thread.  ``"threads"``: chunks on ``workers`` threads of this
        process (the compiled solve runs without the GIL).  ``"dask"``: chunks on the workers of
        ``client``; without a client, on a local cluster of ``workers`` threads made for this call
        (no ``__main__`` guard needed), or of ``workers`` processes with ``processes=True``.
    workers : int, optional
        Threads (or processes) for ``"threads"`` and a local Dask cluster (default: the CPU count).
    client : dask.distributed.Client, optional
        A client of any cluster (``Client(scheduler_file=...)``, ``Client("tcp://...")``); it stays open.
    processes : bool
        ``executor="dask"`` without a client: a local cluster of worker processes instead of threads.
        They re-import the calling script, so the call must sit under ``if __name__ == "__main__":``;
        without that guard an :class:`~symspiral.errors.InputError` says so before anything starts.
    chunk_size : int, optional
        Point sets per chunk (default: with ``"threads"`` on the compiled batch, chunks of decreasing length,
        1 / ``workers`` of the sets left and at least 64; else about four chunks per worker; 2,000 for a serial
        progress bar).
    progress : bool
        Show a progress bar on stderr: tqdm's where installed, else a one-line counter rewritten in place
        (with ``executor="dask"``, advanced as the chunks come back).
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
        One :class:`~symspiral.core.spline.Spline` per point set, in order, or the ``InputError`` of an
        invalid set, or a :class:`BatchError` for a set whose chunk failed twice on the executor.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 6)
    >>> sets = [np.c_[r * np.cos(a), r * np.sin(a)] for r in (1.0, 2.0, 3.0)]
    >>> tangents = (np.pi / 2, 3 * np.pi / 2)            # the circles' own end tangents
    >>> [round(float(s.rho[0]), 9) for s in interpolate_many(sets, end_tangents=tangents)]
    [1.0, 2.0, 3.0]
    >>> [round(float(s.rho[0]), 9) for s in interpolate_many(sets, end_tangents=tangents, executor="threads")]
    [1.0, 2.0, 3.0]
    """
    if not (isinstance(point_sets, np.ndarray) and point_sets.ndim == 3):
        if isinstance(point_sets, (str, bytes, dict)) or not hasattr(point_sets, "__iter__"):
            raise InputError(f"point_sets must be a list of point arrays, not {type(point_sets).__name__}")
        point_sets = list(point_sets)
    if errors not in ("return", "raise"):
        raise InputError(f"errors must be 'return' or 'raise', not {errors!r:.40}")
    if not isinstance(executor, (str, type(None))) or executor not in _EXECUTORS:
        raise InputError(f"unknown executor {executor!r:.40}: use None, 'serial', 'threads' or 'dask'")
    workers = _count(workers, "workers")
    chunk_size = _count(chunk_size, "chunk_size")
    if not isinstance(processes, (bool, np.bool_)):
        raise InputError(f"processes must be True or False, not {processes!r:.40}")
    if not isinstance(progress, (bool, np.bool_)):
        raise InputError(f"progress must be True or False, not {progress!r:.40}")
    if client is not None and executor != "dask":
        raise InputError("client= is for executor='dask': add executor='dask' (or leave the client out)")
    if processes and (executor != "dask" or client is not None):
        raise InputError("processes=True is for executor='dask' without a client (a local cluster of processes)")
    if executor == "dask":
        return _solve_dask(point_sets, client=client, processes=bool(processes), workers=workers,
                           chunk_size=chunk_size, errors=errors, progress=bool(progress), **options)
    S = len(point_sets)
    if executor == "threads":
        workers = workers or _cpus()
        if workers > 1 and S > 1:
            return _solve_threads(point_sets, workers, chunk_size, errors, bool(progress), options)
    if not progress:
        return _solve_local(point_sets, errors=errors, **options)
    size = chunk_size or 2000
    bar, out = _Bar(S), []
    try:
        for i in range(0, S, size):
            part = _solve_local(point_sets[i:i + size], errors=errors, **options)
            out += part
            bar.update(len(part))
    finally:
        bar.close()
    return out


def _count(value, name: str) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name} must be a positive integer (or None for the default), not {value!r:.40}")
    return int(value)


def _cpus() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return max(1, os.cpu_count() or 1)


class _Bar:
    """A progress bar on stderr: tqdm's where installed, else a line ``solved k of n`` rewritten in place."""

    def __init__(self, total: int):
        self.total, self.done, self._lock = total, 0, threading.Lock()
        try:
            from tqdm import tqdm
        except ImportError:
            self._tqdm = None
            self._write()
        else:
            self._tqdm = tqdm(total=total, unit="splines", file=sys.stderr)

    def _write(self):
        sys.stderr.write(f"\rinterpolate_many: solved {self.done:,} of {self.total:,}")
        sys.stderr.flush()

    def update(self, k: int):
        with self._lock:
            self.done += k
            if self._tqdm is not None:
                self._tqdm.update(k)
            else:
                self._write()

    def close(self):
        if self._tqdm is not None:
            self._tqdm.close()
        else:
            sys.stderr.write("\n")
            sys.stderr.flush()


# ----------------------------------------------------------------------------- threads
def _solve_threads(point_sets, workers: int, chunk_size, errors: str, progress: bool, options: dict) -> list:
    """The sets on ``workers`` threads, each exactly as the serial call solves it: where the compiled batch takes
    them, its stacks made once here and their chunks solved and built on the threads (:func:`_compiled_batch`);
    else chunks of the sets, each by :func:`_solve_local`."""
    from concurrent.futures import ThreadPoolExecutor

    S = len(point_sets)
    bar = _Bar(S) if progress else None
    # the compiled batch: the stacks made once here, their chunks solved and built on the threads
    try:
        out = _solve_local(point_sets, errors=errors, _parallel=(workers, chunk_size, bar), **options)
    except BaseException:
        if bar is not None:
            bar.close()
        raise
    if out is not None:
        if bar is not None:
            bar.update(S - bar.done)  # the sets solved after the stacks' chunks (one by one, the general path)
            bar.close()
        return out
    # options the compiled batch does not take: chunks of the sets, each solved as the serial call solves it
    size = chunk_size or max(1, -(-S // (4 * workers)))
    starts = range(0, S, size)

    def job(i):
        part = _solve_local(point_sets[i:i + size], errors=errors, **options)
        if bar is not None:
            bar.update(len(part))
        return part

    out: list = []
    try:
        with ThreadPoolExecutor(max_workers=min(workers, len(starts))) as pool:
            for part in pool.map(job, starts):  # in order; an error="raise" error surfaces here
                out += part
    finally:
        if bar is not None:
            bar.close()
    return out


# ----------------------------------------------------------------------------- dask
def _chunk_job(chunk, options):
    """Worker task: solve a chunk locally; splines travel as JSON (plain data, their ``routes`` included),
    errors as their message."""
    return [("spline", s.to_json()) if isinstance(s, Spline) else ("error", str(s))
            for s in _solve_local(chunk, errors="return", **options)]


def _unguarded_main_call() -> Optional[str]:
    """Where the calling script runs this call at its top level, outside ``if __name__ == "__main__":``,
    its file name; else None.

    Worker processes started by spawn (or forkserver) import the main script again; a call at its top
    level then runs once more in every worker, which cannot start (``Nanny failed to start``).  The
    script's frame on the call stack says which line it is executing, and its source, parsed with
    :mod:`ast` (nothing is run), says whether that line sits in such a guard."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not path:
        return None  # an interactive session, python -c, a notebook: nothing is imported again
    frame = sys._getframe(1)
    while frame is not None and not (frame.f_globals is main.__dict__ and frame.f_code.co_name == "<module>"):
        frame = frame.f_back
    if frame is None:
        return None  # the script's top level has finished (a call from a callback, atexit, ...)
    line = frame.f_lineno
    try:
        with open(path, "rb") as fh:
            tree = ast.parse(fh.read(), filename=str(path))
    except (OSError, SyntaxError, ValueError):
        return path  # unreadable: assume the worst, the message says what to check
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_main_test(node.test):
            body_start, body_end = node.body[0].lineno, max(getattr(n, "end_lineno", n.lineno) for n in node.body)
            if body_start <= line <= body_end:
                return None
    return path


def _is_main_test(test: ast.expr) -> bool:
    """``__name__ == "__main__"`` (either way round), alone or in an ``and``."""
    if isinstance(test, ast.BoolOp) and isinstance(test.op, ast.And):
        return any(_is_main_test(v) for v in test.values)
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1 and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = [test.left, test.comparators[0]]
    return any(isinstance(a, ast.Name) and a.id == "__name__" for a in sides) and \
        any(isinstance(a, ast.Constant) and a.value == "__main__" for a in sides)


def _spawns_processes() -> bool:
    """Whether dask's worker processes start by spawn or forkserver (they import the main module again)."""
    try:
        import dask

        method = dask.config.get("distributed.worker.multiprocessing-method", "spawn")
    except Exception:  # noqa: BLE001
        method = "spawn"
    return method in ("spawn", "forkserver")


def _solve_dask(point_sets, *, client, processes, workers, chunk_size, errors, progress, job=_chunk_job, **options):
    """The dask executor; ``job(chunk, options)`` is the task (``_chunk_job``; the tests put one in that kills its worker)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("executor='dask' needs dask.distributed: pip install 'symspiral[dask]'") from exc
    own = client is None
    cluster = None
    if own:
        import dask

        if processes and _spawns_processes():
            script = _unguarded_main_call()
            if script is not None:
                raise InputError(f"processes=True starts worker processes that run {os.path.basename(script)} "
                                 "again: put the call under 'if __name__ == \"__main__\":' (or leave processes "
                                 "out: the default local cluster of threads needs no guard)")
        n = workers or _cpus()
        # a worker that dies fails its task at once (KilledWorker), so that the chunk's one retry below
        # is the only one
        with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
            if processes:
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            else:
                cluster = LocalCluster(n_workers=1, threads_per_worker=n, processes=False, dashboard_address=None)
        client = Client(cluster, set_as_default=False)
    try:
        nworkers = sum(w.get("nthreads", 1) for w in client.scheduler_info().get("workers", {}).values()) or 1
        S = len(point_sets)
        size = chunk_size or max(1, -(-S // (4 * nworkers)))
        starts = list(range(0, S, size))
        # the sets as given (lists stay lists): the workers read them as the serial call does
        chunks = [list(point_sets[i:i + size]) for i in starts]
        results = _run_chunks(client, job, chunks, options, progress)
    finally:
        if own:
            client.close()
            cluster.close()
    out = []
    for start, chunk, part in zip(starts, chunks, results):
        if isinstance(part, BaseException):
            for k in range(len(chunk)):
                out.append(BatchError(f"point set {start + k}: its chunk (point sets {start} to "
                                      f"{start + len(chunk) - 1}) failed twice on the dask workers: "
                                      f"{type(part).__name__}: {part}", start + k))
            if errors == "raise":
                raise out[-len(chunk)]
            continue
        for kind, payload in part:
            if kind == "spline":
                out.append(Spline.from_json(payload))
            else:
                exc = InputError(payload)
                if errors == "raise":
                    raise exc
                out.append(exc)
    return out


def _run_chunks(client, job, chunks: list, options: dict, progress: bool) -> list:
    """``job(chunk, options)`` of every chunk on the client's workers: its result, or, where the task
    failed twice (submitted once more after the first failure), the second exception.

    Each result is brought to the client as soon as its task ends.  A result left on a worker is lost
    when that worker dies later (in this pass, or while a retried chunk kills it again), and the
    scheduler then computes it once more, so a status read after the fact can find it unfinished."""
    import asyncio

    from dask.distributed import as_completed

    def outcome(future):  # its result, fetched now, or what it failed with (a lost and failed result too)
        try:
            return future.result()
        except (Exception, asyncio.CancelledError) as exc:  # noqa: BLE001  (the job's or the cluster's)
            return exc

    out: list = [None] * len(chunks)
    with client.as_current():  # as_completed() finds the client it works with this way
        futures = client.map(job, chunks, options=options, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        bar = _Bar(sum(map(len, chunks))) if progress else None
        try:
            for f in as_completed(futures):  # done or failed: fetched at once, not read after the others
                out[index[f.key]] = outcome(f)
                if bar is not None:
                    bar.update(len(chunks[index[f.key]]))
        finally:
            if bar is not None:
                bar.close()
        del futures  # the results are here now: nothing held on a worker can be lost any more
        failed = [i for i, res in enumerate(out) if isinstance(res, BaseException)]
        workers = _worker_count(client) if failed else 0
        for k, i in enumerate(failed):  # once more, one at a time: a chunk that kills its worker again takes
            _await_workers(client, workers)  # no other down; not onto a worker the last retry killed
            before = _worker_addresses(client)
            out[i] = outcome(client.submit(job, chunks[i], options=options, pure=False))
            if k + 1 < len(failed) and _worker_lost(out[i]):  # the scheduler must see the dead worker
                _await_departure(client, before)  # gone before the count above can tell it was restarted
    return out


def _worker_count(client) -> int:
    return len(_worker_addresses(client))


def _worker_lost(exc) -> bool:
    """Whether a task's outcome ``exc`` says its worker died (not that the job raised)."""
    import asyncio

    try:
        from distributed.scheduler import KilledWorker
    except ImportError:  # pragma: no cover
        return False
    return isinstance(exc, (KilledWorker, asyncio.CancelledError))


def _worker_addresses(client) -> set:
    try:  # every worker (scheduler_info() lists only the first five on some distributed releases)
        return set(client.nthreads())
    except Exception:  # noqa: BLE001  (no list: the retries do not wait)
        return set()


def _await_departure(client, before: set, timeout: float = 30.0) -> None:
    """Until one of the workers in ``before`` has left the scheduler's list (a task's failure reaches the
    client before the scheduler has removed the worker that died running it), at most ``timeout``
    seconds."""
    import time

    deadline = time.monotonic() + timeout
    while before and time.monotonic() < deadline:
        if not before <= _worker_addresses(client):
            return
        time.sleep(0.05)


def _await_workers(client, n: int, timeout: float = 60.0) -> None:
    """Until the cluster has ``n`` workers again (a killed worker's nanny restarts it), at most ``timeout``
    seconds; a cluster that stays smaller is used as it is."""
    if n > 0:
        try:
            client.wait_for_workers(n, timeout=timeout)
        except Exception:  # noqa: BLE001  (timed out: the retry runs on the workers there are)
            pass


# ----------------------------------------------------------------------------- local
def _solve_local(point_sets: Sequence, *, errors: str, _parallel=None, **options) -> Optional[list]:
    """The sets solved in this process: the compiled batch where it takes them (``_parallel``: its chunks on
    threads, see :func:`_compiled_batch`; None is returned where it does not take them), the others one by one
    or by the general stacked Newton."""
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

    S = len(point_sets)
    out: list = [None] * S
    compiled = 0
    bar = None if _parallel is None else _parallel[2]  # executor="threads"'s progress bar, if any
    if backend == "c" and callback is None and S:
        from .solver import _check_maxiter, _check_tol

        tol = _check_tol(solver_opts.get("tol", 1e-12))
        maxiter = _check_maxiter(solver_opts.get("maxiter", 50))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fast = _compiled_batch(point_sets, opts, tol, maxiter, _parallel)
        if fast is not None:
            out, todo = fast
            compiled = 1
    if _parallel is not None and not compiled:
        return None  # not the compiled batch: the caller's chunks instead
    # the sets still to solve (all but the compiled batch's splines)
    if not compiled:
        todo = range(S)
    if not compiled and backend == "c" and callback is None and _engine_takes(opts):
        # options interpolate gives its compiled engine (clothoid splines, closed contours, declared
        # families, radius or curvature constraints) but the stacked batch does not take: each set as
        # interpolate solves it (its engine, loop screens and finish), not by the general stacked Newton,
        # which reaches another iterate within the tolerance (a 200-point sine wave, kind="clothoid": radii
        # 1.9e-5 apart, 1 iteration against interpolate's 2).
        for i in todo:
            out[i] = ALONE
    problems, where = [], []
    for i in todo:
        pts = point_sets[i]
        try:
            if callback is not None or out[i] is ALONE:  # per-iteration reports; or as interpolate goes on
                out[i] = interpolate(pts, opts, backend=backend, callback=callback, **solver_opts,
                                     raise_on_failure=raise_on_failure and out[i] is ALONE)
                if bar is not None:
                    bar.update(1)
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

    # The general stacked Newton's splines only (options outside the compiled engine): the default finish
    # interpolate gives its general path's; interpolate's own splines (ALONE) are finished as it finishes.
    for i in where:
        s = out[i]
        if isinstance(s, Spline) and s.converged:
            out[i] = _polished(s, None)
    return out


# ----------------------------------------------------------------------------- the compiled batch
_F8 = np.dtype(np.float64)
_DTYPE_SHAPE = operator.attrgetter("dtype", "shape")


def _engine_takes(opts) -> bool:
    """Whether ``interpolate`` with these options (a SplineOptions) tries its compiled engine first: options
    it covers and the family's module available."""
    from ..codegen.whole_solve import compiled_available

    fast = opts.fast
    return fast is not None and compiled_available(fast.get("family", "logspiral"))[0]


def _compiled_batch(point_sets, options: dict, tol: float, maxiter: int, parallel=None) -> Optional[tuple]:
    """The compiled batch: one compiled call per length of point set (``parallel``: (workers, chunk size or
    None, progress bar or None), the stacks cut into chunks (:func:`_slices`) solved on that many threads).
    Entries the compiled solve declined or did not bring to convergence are :data:`~symspiral.core.fast.ALONE`
    (solved one by one by ``interpolate``, which goes on from the compiled iterate or takes its general path);
    the others are the converged splines, exactly as ``interpolate`` builds them.  Python work per set: reading its array (none for a 3-D array), building its ``Spline``.  Returns
    (that list, the indices of its entries that are None or ALONE, in order), or None."""
    from ..codegen.whole_solve import _encode, _module_or_reason
    from .fast import _ends_resolved, _points
    from .options import SplineOptions

    opts = SplineOptions.parse(options).fast
    if opts is None or opts.get("radii") or opts.get("curvatures") or opts.get("closed") or \
            opts.get("family", "logspiral") != "logspiral":
        return None  # radii and curvatures scale with each set's frame: not one set of options; closed
        # contours and clothoid splines: interpolate one by one (_solve_local)
    mod = _module_or_reason("logspiral")[0]
    if mod is None:
        return None
    S = len(point_sets)
    out: list = [None] * S
    left = np.ones(S, bool)  # the sets with no spline made here (solved by _solve_local, one by one)
    mult = opts.get("multiplicity")
    mt = tuple(int(m) for m in mult) if mult is not None else None
    groups = []  # (indices, stacked points (G, n1, 2), the sets' own arrays or None)
    if isinstance(point_sets, np.ndarray):  # (S, n1, 2): one stack as it is
        P = point_sets
        if P.dtype.kind in "fiu" and P.shape[2] == 2 and P.shape[1] >= 3:
            groups.append((np.arange(S), np.array(P, dtype=float), None))
    else:
        first = point_sets[0]
        if type(point_sets) is list and type(first) is np.ndarray and first.ndim == 2 and len(first) >= 3:
            # every set a float64 array of one shape (the common batch): checked and copied in one pass in C
            P = np.empty((S, len(first), 2))
            if mod.stack_points(point_sets, np.ndarray, _F8, P):
                groups.append((np.arange(S), P, point_sets))
        if not groups:
            try:  # the same test in Python (a tuple of sets, a float64 dtype object of its own)
                kinds = set(map(_DTYPE_SHAPE, point_sets))  # (dtype, shape) of each, read in C
            except (AttributeError, TypeError):  # a list among them, or anything else: read one by one
                kinds = ()
            if len(kinds) == 1:
                dt, shape = next(iter(kinds))
                if dt == _F8 and len(shape) == 2 and shape[1] == 2 and shape[0] >= 3 and \
                        set(map(type, point_sets)) == {np.ndarray}:
                    # one copy in C (np.stack would make a view of each set in Python first)
                    groups.append((np.arange(S), np.concatenate(point_sets).reshape(S, shape[0], 2), point_sets))
    if not groups and not isinstance(point_sets, np.ndarray):
        by_len: dict = {}
        for i, p in enumerate(point_sets):
            if type(p) is not np.ndarray or p.dtype != _F8 or p.ndim != 2 or p.shape[1] != 2:
                p = _points(p)  # a list, another dtype: read strictly (None: the general path says why)
                if p is None:
                    continue
            elif len(p) < 3:
                continue
            g = by_len.setdefault(len(p), ([], []))
            g[0].append(i)
            g[1].append(p)
        for n1, (idx, arrs) in by_len.items():
            groups.append((np.array(idx, np.intp), np.stack(arrs), arrs))
    given = opts
    stacks = []  # (indices, points, arrays, encoded options, options) of the groups the stack solves
    for idx, P, arrays in groups:
        n1 = P.shape[1]
        if mt is not None and len(mt) != n1:
            continue  # the general path names the mismatch
        opts = _ends_resolved(given, n1 - 1)  # not-a-knot: the merges of this length's end spans
        enc = None if opts is None else \
            _encode(opts.get("end_tangents", "cubic"), opts.get("tangents"), None, None, opts.get("merge", ()))
        if enc is None:
            continue  # the general path
        stacks.append((idx, P, arrays, enc, opts))
    if parallel is None:
        for idx, P, arrays, enc, opts in stacks:
            if not _solve_group(mod, out, idx, P, arrays, enc, tol, maxiter, mult, mt, opts, left):
                return None
    else:
        if mult is not None and np.ndim(mult) != 1:
            return None  # as solve_stack declines it (the whole batch then goes the general way)
        workers, size, bar = parallel
        builders: dict = {}  # each stack's, made on its first chunk

        def work(task):
            k, a, b = task
            idx, P, arrays, enc, opts = stacks[k]
            _solve_group(mod, out, idx[a:b], P[a:b], None if arrays is None else arrays[a:b], enc, tol, maxiter,
                         mult, mt, opts, left, builders, k)
            if bar is not None:  # the splines built (those left to interpolate count when it has solved them)
                bar.update(b - a - int(np.count_nonzero(left[idx[a:b]])))

        enabled = gc.isenabled()
        gc.disable()  # the splines are acyclic: no collection while the threads make them (_build's switch is
        try:  # process-wide: one thread's would turn it on under another's build)
            # the collector's pass over the new splines by the first thread out of chunks, while the others
            # still solve theirs (not after all have ended, when it is the last thing left)
            _run_tasks(_slices([len(t[0]) for t in stacks], workers, size), workers, work,
                       (lambda: gc.collect(0)) if enabled else None)
        finally:
            if enabled:
                gc.enable()
    return out, np.flatnonzero(left).tolist()


# the default chunks of executor="threads" (_slices): at most a 1 / workers share of the sets left, at
# least this many sets (ten-point sets: about 0.6 ms of solving, against some 25 µs of Python a chunk)
_MIN_CHUNK = 64


def _slices(sizes: list, workers: int, size: Optional[int]) -> list:
    """The chunks (group, start, stop) of groups of ``sizes`` sets for ``workers`` threads taking them in turn:
    ``size`` sets each where given, else decreasing (guided): a chunk is 1 / workers of the sets not yet taken, at
    least :data:`_MIN_CHUNK`, so that the first chunks are long (few calls, few hand-overs of the GIL: 1 / (2
    workers) was measured 1-3 % slower on 2 threads) and the last are short (the threads end together: the wait
    for the last chunk is at most a short chunk's solve)."""
    left = sum(sizes)
    out = []
    for k, G in enumerate(sizes):
        a = 0
        while a < G:
            m = size or max(_MIN_CHUNK, -(-left // workers))
            b = min(G, a + m)
            out.append((k, a, b))
            left -= b - a
            a = b
    return out


def _run_tasks(tasks: list, workers: int, work, first_out=None) -> None:
    """``work(task)`` for every task, on ``workers`` threads (this one and ``workers - 1`` more), each thread
    taking the next task not yet taken when it is done with its last; ``first_out()`` (if given) by the first
    thread that finds none left.  The first exception of a task is raised here once all threads have stopped
    (they take no task after it)."""
    lock, it, failed, out = threading.Lock(), iter(tasks), [], []

    def loop():
        while not failed:
            with lock:
                task = next(it, None)
                first = task is None and not out
                if first:
                    out.append(True)
            if task is None:
                if first and first_out is not None and len(tasks) > 1:
                    first_out()
                return
            try:
                work(task)
            except BaseException as exc:  # noqa: BLE001  (raised below, in the calling thread)
                failed.append(exc)

    ended = threading.Semaphore(0)

    def helper():
        try:
            loop()
        finally:
            ended.release()

    # started by _thread (threading.Thread.start waits until the new thread runs: this thread's own chunk
    # would start only then, on a loaded machine a millisecond later)
    started = 0
    try:
        for _ in range(min(workers, len(tasks)) - 1):
            _thread.start_new_thread(helper, ())
            started += 1
        loop()
    except BaseException as exc:
        # a helper that could not be started, a KeyboardInterrupt between two tasks: the helpers take no
        # task after it
        failed.append(exc)
        raise
    finally:
        # every helper ended before this call does (they write into the caller's lists); a KeyboardInterrupt
        # while waiting stops them after their chunks and is raised then
        waited = 0
        while waited < started:
            try:
                ended.acquire()
            except BaseException as exc:  # noqa: BLE001  (raised below, once the helpers have ended)
                failed.append(exc)
            else:
                waited += 1
    if failed:
        raise failed[0]


def _solve_group(mod, out: list, idx: np.ndarray, P: np.ndarray, arrays, enc, tol: float, maxiter: int, mult, mt,
                 opts: dict, left: np.ndarray, builders: Optional[dict] = None, key=None) -> bool:
    """One stack of sets of one length (or a chunk of one): framed and solved in one compiled call, splines
    built (their entries of ``left`` cleared; by ``builders[key]``, made and kept there on the first chunk)."""
    from ..codegen.whole_solve import solve_stack
    from .fast import ALONE

    n1 = P.shape[1]
    raw = solve_stack(mod, P, enc, tol, maxiter, mult)
    if raw is None:
        return False
    status = raw["info"][:, 0]
    for s in np.flatnonzero(status != 0).tolist():
        # not converged (no descent, the iteration cap, singular, not finite): interpolate goes on from the
        # compiled iterate (the general Newton, Levenberg–Marquardt), so these are solved by interpolate;
        # "not handled" (5: sets that inflect, clothoid spans added) by interpolate too, whose general path
        # has fallbacks the general stacked Newton lacks (random 10-point walks: 5 of 30 converged by
        # interpolate, not by the stack, and others reached another solution)
        out[idx[s]] = ALONE
    conv = np.flatnonzero(status == 0)
    left[idx[conv]] = False
    if len(conv):
        if arrays is None:  # a 3-D array given: rows of its float copy
            points = list(P[conv])
        else:  # each spline's points are the array it was given (read as floats), as interpolate's are
            points = list(arrays) if len(conv) == len(arrays) else [arrays[k] for k in conv.tolist()]
        builder = None if builders is None else builders.get(key)
        if builder is None:
            builder = _Builder(mod, n1, opts, mt, int(raw["K1"]), raw["nc"], raw["nrow"])
            if builders is not None:
                builders[key] = builder  # (two threads may both make one: the same)
        builder(out, idx[conv].tolist(), points, raw, conv)
    return True


class _StackRows:
    """The arrays of one compiled call that its splines read their stacked fields from
    (:class:`~symspiral.core.spline._Stacked`): ``u`` (C, N), each converged set's unknowns in data units
    (knot values, lengths, angles), ``its`` and ``resid`` (C,), their Newton steps and final residuals, and
    ``hist`` (C, H) with ``hlen`` (C,) int64, their residual histories (made into tuples by the compiled
    module's ``row_tuples``, ``mod``)."""

    __slots__ = ("u", "k1", "n", "its", "resid", "hist", "hlen", "mod")

    def __init__(self, u: np.ndarray, k1: int, n: int, its: np.ndarray, resid: np.ndarray, hist: np.ndarray,
                 hlen: np.ndarray, mod):
        self.u, self.k1, self.n, self.its, self.resid = u, k1, n, its, resid
        self.hist, self.hlen, self.mod = hist, hlen, mod

    def field(self, name: str, k: int):
        """Spline ``k``'s field ``name``: a row view of ``u`` (as ``interpolate``'s arrays are views of its
        unknowns), or the history as a tuple of floats."""
        if name == "rho":
            return self.u[k, :self.k1]
        if name == "ds":
            return self.u[k, self.k1:self.k1 + self.n]
        if name == "theta":
            return self.u[k, self.k1 + self.n:]
        if name == "iterations":
            return int(self.its[k])
        if name == "residual":
            return float(self.resid[k])
        if name == "residual_history":
            # a tuple of floats made in C, not tracked by the garbage collector (as the eager batch made them)
            return self.mod.row_tuples(self.hist, self.hlen, np.array([k], np.int64))[0]
        raise AttributeError(name)


def _class_default(cls, name: str, plain: dict) -> bool:
    """Whether the field ``name``'s default is an immutable constant that the class itself holds (the dataclass
    keeps each plain default as a class attribute), so that an instance without its own value reads that
    very object: None, a bool, a number, a str or the empty tuple."""
    if name not in plain:
        return False
    v = plain[name]
    return getattr(cls, name, plain) is v and (v is None or type(v) in (bool, int, float, str) or v == ())


class _Builder:
    """Makes the ``Spline`` of each converged set from the packed outputs (every set of the stack has the same
    unknowns, so each output is a 2-D array cut row by row): the same values, in the same floating-point
    operations, as ``interpolate`` builds them.

    The objects are made by the compiled module's ``build_splines`` in one call: per spline one object, its
    fields set as ``object.__setattr__`` sets them (where the dataclass ``__init__`` puts them), no Python
    code.  Its ``points`` are the array it was given (as ``interpolate``'s are; rows of a float copy for a
    3-D array).  Its ``rho``, ``ds``, ``theta``, ``iterations``, ``residual`` and ``residual_history`` are
    made on their first read (:class:`~symspiral.core.spline._Stacked`) from the stack's arrays, which the
    splines share (a :class:`_StackRows`) with their row, an int: row views of the stack's unknowns
    (G, 3 n + 2), written in data units by the compiled call (no copies), an int, a float and a tuple of the
    history's floats.  So a spline kept keeps the arrays of its whole stack alive (8 (3 n + 6 + H) bytes per
    spline of the stack, H the longest
    history).  Its constraint records (fresh dicts and lists each, :func:`~symspiral.core.fast._filler`)
    are made on their first read too (:class:`~symspiral.core.spline._Deferred`).  The ones read, pickled
    or written are those ``interpolate`` makes.  The collector is off while the objects are made (they are
    acyclic).

    Made once for a stack (``n1`` points a set, options ``opts``, multiplicity ``mt``, ``K1`` knots, ``nc``
    constraint rows of which ``nrow`` recorded): the fields in order, which are each spline's own and the values
    all share; called (:meth:`__call__`) on the outputs of the whole stack or of each of its chunks."""

    def __init__(self, mod, n1: int, opts: dict, mt, K1: int, nc: int, nrow: int):
        from .fast import _filler, _row_template, _spline_defaults
        from .spline import DEFERRED, STACKED, STACKED_FIELDS

        self.mod, self.K1, self.n, self.nc, self.nrow = mod, K1, n1 - 1, nc, nrow
        cls, plain, made = _spline_defaults()
        self.cls, self.made = cls, made
        fill = _filler(template := _row_template(n1, opts, K1))
        self.fill, self.tangents = fill, any(tangent for _, tangent in template)
        # each spline's own values (lists of one per spline, made per call); None: the stack's record
        own = {"points", STACKED + "_row"} | {name for name, _ in made}
        shared = {"multiplicity": mt or (1,) * n1, "families": ("logspiral",) * (n1 - 1), STACKED: None}
        if self.tangents:  # records with each spline's tangents: its own maker
            own.add(DEFERRED + "constraints")
        else:  # no parameters (the default not-a-knot merges): one maker for all
            shared[DEFERRED + "constraints"] = (fill, ())
        names, each, fixed = [], [], []  # fixed: the value all share, or a placeholder (each spline's, the record)
        for f in dataclasses.fields(cls):  # every field in the dataclass's order (as __init__ sets them)
            if f.name in STACKED_FIELDS:
                continue  # read from the stack's arrays on first read
            name = DEFERRED + "constraints" if f.name == "constraints" else f.name
            if name not in own and name not in shared and _class_default(cls, name, plain):
                continue  # converged True, kappa None, the empty tuples: the class's own value is read
            names.append(name)
            each.append(name in own)
            fixed.append(None if name in own else shared[name] if name in shared else plain[name])
        for name in (STACKED, STACKED + "_row"):
            names.append(name)
            each.append(name in own)
            fixed.append(None)
        self.names, self.each, self.fixed = tuple(names), tuple(each), fixed
        self.at = {name: q for q, name in enumerate(names)}  # where the per-call values go
        self.keys = (STACKED, STACKED + "_row", DEFERRED + "constraints")

    def __call__(self, out: list, where: list, points: list, raw: dict, conv: np.ndarray) -> None:
        """The splines of the sets ``conv`` of a stack's (or chunk's) outputs ``raw`` (:func:`solve_stack
        <symspiral.codegen.whole_solve.solve_stack>`), their points ``points``, put at ``out[where[k]]``."""
        stacked, row, cons = self.keys
        C = len(where)
        enabled = gc.isenabled()
        gc.disable()
        try:
            every = C == len(raw["u"])
            U = raw["u"] if every else raw["u"][conv]  # (C, N): each spline's unknowns, data units
            info = raw["info"] if every else raw["info"][conv]
            hlen = info[:, 3]
            H = raw["hist"][:, :int(hlen.max())] if every else raw["hist"][conv, :int(hlen.max())]
            # H copied: the (G, maxiter + 1) array is freed
            rows = _StackRows(U, self.K1, self.n, info[:, 2], raw["resid"] if every else raw["resid"][conv],
                              np.ascontiguousarray(H), np.ascontiguousarray(hlen, np.int64), self.mod)
            values, at = list(self.fixed), self.at
            values[at["points"]] = points
            values[at[row]] = list(range(C))
            values[at[stacked]] = rows
            if self.tangents:
                rp = raw["rowpar"].reshape(-1, 2 + self.nc)[conv, :self.nrow].tolist()
                values[at[cons]] = list(zip([self.fill] * C, map(tuple, rp)))
            for name, factory in self.made:  # fields with a default factory (none today): a fresh value each
                values[at[name]] = [factory() for _ in range(C)]
            self.mod.build_splines(self.cls, self.names, tuple(values), self.each, out, where)
        finally:
            if enabled:
                gc.enable()
