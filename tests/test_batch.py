"""``interpolate_many``: same splines as one-by-one solving, per-spline status; threads (the compiled batch
without the GIL) and Dask (local threads, processes and the main guard, a cluster of separate processes, a
worker that dies) with the serial results to the last bit."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.core.batch import interpolate_many


def _spirals(k, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(k):
        n = int(rng.integers(4, 15))
        a = np.linspace(0, rng.uniform(1.0, 2.5) * np.pi, n)
        r = 1 + rng.uniform(0.1, 0.5) * a
        out.append(np.c_[r * np.cos(a), r * np.sin(a)] * rng.uniform(0.5, 3.0))
    return out


def test_batch_matches_single_solves():
    sets = _spirals(12)
    many = interpolate_many(sets)
    for p, s in zip(sets, many):
        ref = ss.interpolate(p)
        assert s.converged
        np.testing.assert_allclose(s.rho, ref.rho, rtol=1e-11)
        np.testing.assert_allclose(s.ds, ref.ds, rtol=1e-11)
        np.testing.assert_allclose(s.theta, ref.theta, rtol=1e-11, atol=1e-12)
        assert s.residual <= 1e-11
        assert len(s.points) == len(p)


def test_batch_mixed_options_and_clothoids():
    sets = _spirals(4, seed=1)
    free = interpolate_many(sets, end_tangents="free")
    for p, s in zip(sets, free):
        ref = ss.interpolate(p, end_tangents="free")
        np.testing.assert_allclose(s.rho, ref.rho, rtol=1e-8)
    s_pts = [np.c_[np.linspace(0, 3, 7), np.sin(np.linspace(0, 3, 7))]]
    cl = interpolate_many(s_pts, kind="clothoid")
    ref = ss.interpolate(s_pts[0], kind="clothoid")
    np.testing.assert_allclose(cl[0].ds, ref.ds, rtol=1e-10)


def test_one_failure_does_not_sink_the_batch():
    sets = _spirals(3)
    # (collinear points were the failing set here; kind="auto" now makes them a straight line)
    bad = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])  # coincident points
    out = interpolate_many([sets[0], bad, sets[1], sets[2]])
    assert isinstance(out[1], ss.InputError) and "coincide" in str(out[1])
    assert all(isinstance(s, ss.Spline) and s.converged for s in (out[0], out[2], out[3]))
    with pytest.raises(ss.InputError):
        interpolate_many([bad], errors="raise")
    # an iteration cap that one spline needs more steps than: that one comes back unconverged (with
    # its last iterate), the other converges, each as interpolate has it under that cap (its compiled
    # solve, then the general Newton from that iterate under the cap again); the cap is the least at
    # which interpolate converges on one and not on the other, so the test does not depend on which
    # spline happens to be hard
    easy = np.c_[np.cos(np.linspace(0, 2, 6)), np.sin(np.linspace(0, 2, 6))] * 3.0  # a circle: few steps
    hard = np.c_[np.linspace(0, 4, 9), 0.05 * np.linspace(0, 4, 9) ** 3 + 0.3 * np.linspace(0, 4, 9) ** 2]
    # the paper's end condition: with the default (not-a-knot) the circle takes one step more and the
    # cap would let the other converge too
    def alone(p, cap):
        return ss.interpolate(p, end_tangents="cubic", maxiter=cap, raise_on_failure=False)

    cap = next(m for m in range(1, 8) if alone(easy, m).converged != alone(hard, m).converged)
    res = interpolate_many([easy, hard], maxiter=cap, end_tangents="cubic")
    assert all(isinstance(s, ss.Spline) for s in res)
    assert res[0].converged != res[1].converged
    _assert_same(res, [alone(easy, cap), alone(hard, cap)])
    assert max(s.iterations for s in res) <= cap


def test_batch_with_c_kernels():
    from symspiral.codegen.c_backend import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    sets = _spirals(5, seed=2)
    a, b = interpolate_many(sets, backend="c"), interpolate_many(sets)
    for s, t in zip(a, b):
        np.testing.assert_allclose(s.rho, t.rho, rtol=1e-11)


def test_dask_executor_on_a_local_cluster():
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    sets = _spirals(6, seed=3)
    try:
        cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                           dashboard_address=None)
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"a local dask cluster cannot start here: {exc}")
    with cluster, distributed.Client(cluster) as client:
        out = interpolate_many(sets + [np.zeros((3, 2))], executor="dask", client=client, chunk_size=2)
        assert interpolate_many([], executor="dask", client=client) == []  # no chunks (was UnboundLocalError)
        # a solve of several runs (the compiled Newton, then the general one): its routes come back too
        walk = np.cumsum(np.random.default_rng(14).normal(size=(10, 2)), 0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            (far,) = interpolate_many([walk], executor="dask", client=client, kind="clothoid")
            near = ss.interpolate(walk, kind="clothoid", raise_on_failure=False)
    assert len(near.routes) >= 2 and far.routes == near.routes and far.iterations == near.iterations
    assert far.residual_history == near.residual_history
    assert isinstance(out[-1], ss.InputError)
    for p, s in zip(sets, out):
        np.testing.assert_allclose(s.rho, ss.interpolate(p).rho, rtol=1e-11)


@pytest.mark.parametrize("options", [{}, {"end_tangents": "free", "tangents": {0: 0.3, -1: 2.0}},
                                     {"multiplicity": [1, 1, 1, 2, 1, 1, 1, 1], "merge": [5]},
                                     {"end_tangents": (1.6, 4.0), "tangents": {3: 3.0}}])
def test_compiled_batch_builds_the_splines_interpolate_builds(options):
    """The batch's bulk route (sets stacked by length, framed together, splines built from the packed
    outputs) gives every field exactly as ``interpolate`` does, set by set; sets it cannot take (a NaN,
    collinear points, another length than the multiplicities) come out as interpolate has them."""
    from symspiral.codegen.whole_solve import compiled_available

    if not compiled_available()[0]:
        pytest.skip("no compiled whole solve here")
    rng = np.random.default_rng(11)
    sets = []
    for k in range(14):
        a = np.linspace(0, rng.uniform(1.0, 2.0) * np.pi, 8 if k % 3 else 9)
        r = np.exp(rng.uniform(0.05, 0.3) * a)
        sets.append(np.c_[r * np.cos(a), r * np.sin(a)] * rng.uniform(1e-3, 1e3) + rng.uniform(-5, 5, 2))
    sets[4] = sets[4].copy()
    sets[4][2, 0] = np.nan
    sets[7] = np.c_[np.arange(8.0), np.zeros(8)]
    sets[9] = sets[9].tolist()  # a nested list is read like an array
    many = interpolate_many(sets, **options)
    fields = ("points", "rho", "ds", "theta", "multiplicity", "families", "iterations", "residual", "converged",
              "residual_history", "constraints", "kappa", "free_points")
    for p, s in zip(sets, many):
        try:
            ref = ss.interpolate(p, raise_on_failure=False, **options)
        except ss.InputError as exc:
            assert isinstance(s, ss.InputError) and str(s) == str(exc)
            continue
        assert isinstance(s, ss.Spline)
        for f in fields:
            a, b = getattr(s, f), getattr(ref, f)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                assert np.array_equal(a, b, equal_nan=True), f
            else:
                assert a == b, f
        assert s.warnings == ref.warnings


# ----------------------------------------------------------------------------- threads, dask, bad input
_FIELDS = ("points", "rho", "ds", "theta", "multiplicity", "families", "iterations", "residual", "converged",
           "residual_history", "constraints", "kappa", "free_points", "closed", "routes", "tangent_multiplicity",
           "lines")


def _assert_same(a, b):
    """Two result lists entry by entry, to the last bit (errors: same type and message)."""
    assert len(a) == len(b)
    for k, (s, t) in enumerate(zip(a, b)):
        assert type(s) is type(t), k
        if not isinstance(s, ss.Spline):
            assert str(s) == str(t), k
            continue
        for f in _FIELDS:
            x, y = getattr(s, f), getattr(t, f)
            if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
                assert np.array_equal(x, y, equal_nan=True), (k, f)
            else:
                assert x == y, (k, f)


def _mixed_sets(k=40, seed=5):
    """Open spirals of several lengths, a straight run (the general path), invalid sets, a nested list."""
    sets = _spirals(k, seed=seed)
    sets[3] = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])  # coincident points: an InputError
    sets[11] = np.c_[np.arange(6.0), np.zeros(6)]  # collinear: kind="auto" makes it a line (general path)
    sets[17] = sets[17].copy()
    sets[17][1, 1] = np.nan  # an InputError
    sets[23] = sets[23].tolist()
    return sets


def _compiled():
    from symspiral.codegen.whole_solve import compiled_available

    if not compiled_available()[0]:
        pytest.skip("no compiled whole solve here")


def test_threads_give_the_serial_results_bit_for_bit():
    _compiled()
    sets = _mixed_sets()
    ref = interpolate_many(sets)
    assert isinstance(ref[3], ss.InputError) and isinstance(ref[17], ss.InputError)
    for workers, chunk in ((2, None), (2, 3), (3, 1)):
        _assert_same(interpolate_many(sets, executor="threads", workers=workers, chunk_size=chunk), ref)
    _assert_same(interpolate_many(sets, executor="threads", workers=2, end_tangents="free"),
                 interpolate_many(sets, end_tangents="free"))
    same = [sets[0]] * 5
    _assert_same(interpolate_many(np.stack(same)), interpolate_many(same))  # a 3-D array: one stack
    with pytest.raises(ss.InputError, match="coincide"):
        interpolate_many(sets, executor="threads", workers=2, chunk_size=2, errors="raise")


def test_the_threads_chunks_cover_every_set_once_longest_first():
    from symspiral.core.batch import _MIN_CHUNK, _slices

    for sizes, workers, size in (([10000], 2, None), ([300, 7, 1000], 3, None), ([50, 3], 2, 4), ([1], 2, None)):
        chunks = _slices(sizes, workers, size)
        for k, G in enumerate(sizes):  # each group's sets once, in order, by contiguous chunks
            mine = [(a, b) for g, a, b in chunks if g == k]
            assert [a for a, _ in mine] == [0] + [b for _, b in mine[:-1]] and mine[-1][1] == G
        lengths = [b - a for _, a, b in chunks]
        if size:
            assert all(m == size for (g, a, b), m in zip(chunks, lengths) if b < sizes[g])
        else:  # at most 1 / workers of what is left, at least _MIN_CHUNK but a group's last; decreasing
            left = sum(sizes)
            for (g, a, b), m in zip(chunks, lengths):
                assert m <= max(_MIN_CHUNK, -(-left // workers)) and (m >= _MIN_CHUNK or b == sizes[g])
                left -= m
    # 10,000 sets on 2 threads: few calls, and the last chunks short (the threads end together)
    lengths = [b - a for _, a, b in _slices([10000], 2, None)]
    assert len(lengths) <= 12 and lengths[0] == 5000 and max(lengths[-3:]) < 2 * _MIN_CHUNK


def test_the_threads_chunks_of_a_long_batch_are_the_serial_splines_and_a_failure_is_raised():
    # enough sets for several decreasing chunks of each stack (two lengths, a 3-D array), sets the stack leaves to
    # interpolate (an inflection: the general path; a NaN: an InputError) among them; a task that raises stops
    # the threads and is raised in the caller
    import symspiral.core.batch as batch

    _compiled()
    sets = _ten_point_sets(400) + [p[:7] for p in _ten_point_sets(150, seed=4)]
    sets[5] = np.c_[np.linspace(0, 3, 10), np.sin(np.linspace(0, 6, 10))]  # inflects
    sets[200] = sets[200].copy()
    sets[200][2, 0] = np.nan
    ref = interpolate_many(sets)
    assert isinstance(ref[200], ss.InputError) and isinstance(ref[5], ss.Spline)
    _assert_same(interpolate_many(sets, executor="threads", workers=2), ref)
    stack = np.stack(sets[:400:3])
    _assert_same(interpolate_many(stack, executor="threads", workers=3), interpolate_many(stack))
    calls = []
    real = batch._solve_group

    def failing(mod, out, idx, *args):
        calls.append(len(idx))
        if len(calls) == 3:
            raise RuntimeError("chunk 3 failed")
        return real(mod, out, idx, *args)

    batch._solve_group = failing
    try:
        with pytest.raises(RuntimeError, match="chunk 3 failed"):
            interpolate_many(sets, executor="threads", workers=2)
    finally:
        batch._solve_group = real
    assert 3 <= len(calls) < len(batch._slices([400, 150], 2, None))  # no chunk taken after the failure but
    # the one the other thread was solving


def _stack(count, seed=7):
    """``count`` framed ten-point spirals packed for the compiled call, and the call itself."""
    from symspiral.codegen.whole_solve import _encode, _module_or_reason, solve_packed
    from _frames import frames_stacked

    rng = np.random.default_rng(seed)
    a = np.linspace(0.0, 2 * np.pi, 10)
    P = np.stack([np.c_[np.cos(a), np.sin(a)] * np.exp(rng.uniform(0.03, 0.3) * a)[:, None] for _ in range(count)])
    centre, scale, _ = frames_stacked(P)
    Q = ((P - centre[:, None, :]) / scale[:, None, None]).reshape(-1, 2)
    mod, enc = _module_or_reason("logspiral")[0], _encode("cubic", None, None, None, ())
    return lambda: solve_packed(mod, Q, np.full(count, 10, np.int64), np.ones(count, bool), enc, 1e-12, 50)


def _same_raw(a, b):
    assert np.array_equal(a["u"], b["u"]) and np.array_equal(a["info"], b["info"])
    assert np.array_equal(a["resid"], b["resid"])
    for s in range(len(a["info"])):  # the history up to its length (the rest of the buffer is not written)
        hl = a["info"][s, 3]
        assert np.array_equal(a["hist"][s, :hl], b["hist"][s, :hl])


def test_the_compiled_batch_releases_the_gil_and_solves_on_two_threads_at_once():
    """While one thread is inside the compiled batch, Python runs on another (it could not if the call
    held the GIL); two batches at once, and single solves meanwhile, give the serial results (each call
    has its own work buffers)."""
    import threading

    _compiled()
    call = _stack(30000)
    ref = call()
    import time

    box = {}

    def timed():
        box["t0"] = time.perf_counter()
        box["r"] = call()
        box["t1"] = time.perf_counter()

    t = threading.Thread(target=timed)
    stamps = []
    t.start()
    while t.is_alive():  # a held GIL would stop this loop for the whole compiled call
        stamps.append(time.perf_counter())
    t.join()
    _same_raw(box["r"], ref)
    t0, t1 = box["t0"], box["t1"]
    inside = [t0] + [x for x in stamps if t0 < x < t1] + [t1]
    gap = float(np.diff(inside).max())
    assert gap < 0.5 * (t1 - t0), (gap, t1 - t0)  # the longest pause of this loop during the call: the OS's
    pts = _spirals(6, seed=9)
    alone = [ss.interpolate(p) for p in pts]
    outs = [None, None]
    threads = [threading.Thread(target=lambda k=k: outs.__setitem__(k, call())) for k in range(2)]
    for th in threads:
        th.start()
    during = [ss.interpolate(p) for p in pts]  # solve_one while the batches hold the kept buffers
    for th in threads:
        th.join()
    for r in outs:
        _same_raw(r, ref)
    _assert_same(during, alone)


def test_bad_executor_options_are_named():
    sets = _spirals(2)
    for kwargs, match in (({"executor": "process"}, "unknown executor"), ({"workers": 0}, "workers"),
                          ({"chunk_size": 1.5}, "chunk_size"), ({"executor": "threads", "processes": True},
                                                                "processes=True is for executor='dask'"),
                          ({"client": object()}, "client= is for executor='dask'"),
                          ({"progress": "yes"}, "progress"), ({"errors": "ignore"}, "errors")):
        with pytest.raises(ss.InputError, match=match):
            interpolate_many(sets, **kwargs)
    with pytest.raises(ss.InputError, match="list of point arrays"):
        interpolate_many("points.csv")


def test_progress_bar_on_stderr(capsys):
    sets = _spirals(5)
    out = interpolate_many(sets, progress=True, chunk_size=2)
    err = capsys.readouterr().err
    assert "5" in err  # tqdm's bar or the plain counter, with the total
    _assert_same(out, interpolate_many(sets))
    interpolate_many(sets, executor="threads", workers=2, chunk_size=2, progress=True)
    assert "5" in capsys.readouterr().err
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as c, \
            distributed.Client(c) as client:
        _assert_same(interpolate_many(sets, executor="dask", client=client, chunk_size=2, progress=True), out)
    assert "5" in capsys.readouterr().err


def _run_script(path, cwd, timeout=240):
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(path)], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=env)


_NO_GUARD = """
import time, numpy as np, symspiral as ss
a = np.linspace(0, 2, 8)
sets = [np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None] * r for r in (1.0, 2.0, 3.0)] + [np.zeros((3, 2))]
out = ss.interpolate_many(sets, executor="dask", workers=2)
ref = ss.interpolate_many(sets)
print("threads", [type(s).__name__ for s in out],
      all(np.array_equal(s.rho, t.rho) for s, t in zip(out[:3], ref[:3])), flush=True)
t = time.perf_counter()
try:
    ss.interpolate_many(sets, executor="dask", processes=True)
finally:
    print(f"seconds {time.perf_counter() - t:.3f}", flush=True)
"""


def test_dask_from_a_plain_script_threads_by_default_processes_need_the_guard(tmp_path):
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    script = tmp_path / "plain.py"
    script.write_text(_NO_GUARD)
    proc = _run_script(script, tmp_path)
    assert "threads ['Spline', 'Spline', 'Spline', 'InputError'] True" in proc.stdout, proc.stdout + proc.stderr
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("symspiral.errors.InputError: processes=True starts worker processes that run "
                           "plain.py again: put the call under 'if __name__ == \"__main__\":'"), proc.stderr
    seconds = float(proc.stdout.split("seconds ")[1].split()[0])
    assert seconds < 5.0  # detected before any process starts (it takes milliseconds)
    # with the guard, processes=True works and gives the serial results
    guarded = tmp_path / "guarded.py"
    guarded.write_text(
        "import numpy as np, symspiral as ss\n"
        "def main():\n"
        "    a = np.linspace(0, 2, 8)\n"
        "    sets = [np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None] * r for r in (1.0, 2.0, 3.0)]\n"
        "    out = ss.interpolate_many(sets, executor='dask', processes=True, workers=2)\n"
        "    print('same', all(np.array_equal(s.rho, t.rho) for s, t in zip(out, ss.interpolate_many(sets))))\n"
        "if __name__ == '__main__':\n"
        "    main()\n")
    proc = _run_script(guarded, tmp_path)
    assert proc.returncode == 0 and "same True" in proc.stdout, proc.stdout + proc.stderr


def test_the_guard_check_reads_the_script_without_running_it():
    import ast

    from symspiral.core.batch import _is_main_test

    def test(src):
        return _is_main_test(ast.parse(src).body[0].test)

    assert test("if __name__ == '__main__':\n    pass")
    assert test("if '__main__' == __name__:\n    pass")
    assert test("if __name__ == '__main__' and fast:\n    pass")
    assert not test("if __name__ != '__main__':\n    pass")
    assert not test("if name == '__main__':\n    pass")
    assert not test("if __name__ == main():\n    pass")


def _doc_block(marker: str) -> str:
    """The python block of docs/solving.md that holds ``marker``."""
    from pathlib import Path

    from _markdown_blocks import python_blocks

    page = Path(__file__).resolve().parent.parent / "docs" / "solving.md"
    (code,) = [p.values[1] for p in python_blocks(page) if marker in p.values[1]]
    return code


def test_the_manuals_dask_block_runs_as_a_plain_script(tmp_path):
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    script = tmp_path / "many.py"
    script.write_text(_doc_block('executor="dask")'))
    proc = _run_script(script, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A scheduler and two single-thread workers as separate processes (``dask scheduler``, ``dask worker``,
    a scheduler file), stopped afterwards.  The scheduler fails a task at once when its worker dies
    (allowed-failures 0), so the batch's own retry is the one that runs."""
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    folder = tmp_path_factory.mktemp("cluster")
    sfile = folder / "scheduler.json"
    here = str(Path(__file__).resolve().parent)
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0", MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join(p for p in (os.environ.get("PYTHONPATH"), here) if p))
    log = open(folder / "cluster.log", "w")
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--scheduler-file", str(sfile),
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                              cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT)]
    try:
        deadline = time.monotonic() + 60
        while not sfile.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        if not sfile.exists():
            pytest.skip("the dask scheduler did not start: " + (folder / "cluster.log").read_text()[-500:])
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", "worker", "--scheduler-file", str(sfile),
                                       "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                                      cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT))
        with distributed.Client(scheduler_file=str(sfile), timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        yield folder, sfile, env
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:  # the nanny's graceful close waited out a 30 s limit here (the test run's longest teardown)
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        log.close()


@pytest.mark.xdist_group("dask_cluster")  # one worker starts the cluster once for both tests
def test_a_cluster_of_separate_processes_gives_the_serial_results(dask_cluster):
    import distributed

    folder, sfile, env = dask_cluster
    sets = _mixed_sets(30, seed=8)
    with distributed.Client(scheduler_file=str(sfile), timeout=60) as client:
        out = interpolate_many(sets, executor="dask", client=client, chunk_size=4)
        assert client.status == "running"  # a given client stays open
    _assert_same(out, interpolate_many(sets))
    # the manual's cluster script, run as it is in the folder of the scheduler file
    import subprocess
    import sys

    (folder / "batch.py").write_text(_doc_block("scheduler_file="))
    proc = subprocess.run([sys.executable, "batch.py"], cwd=folder, capture_output=True, text=True, timeout=240,
                          env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "True" in proc.stdout and "False" not in proc.stdout, proc.stdout


@pytest.mark.xdist_group("dask_cluster")
def test_a_worker_that_dies_mid_batch(dask_cluster, tmp_path):
    """Its chunk is submitted once more (and then solved); a chunk that kills its worker again is
    reported by index, one BatchError per set, and the other sets are solved."""
    import distributed

    _dask_jobs = pytest.importorskip("_dask_jobs")
    from symspiral.core.batch import BatchError, _solve_dask

    folder, sfile, env = dask_cluster
    sets = _spirals(12, seed=4)
    ref = interpolate_many(sets)
    victim = sets[5].tolist()
    marker = str(tmp_path / "died")
    common = dict(processes=False, workers=None, chunk_size=3, errors="return", progress=False, victim=victim,
                  marker=marker)
    with distributed.Client(scheduler_file=str(sfile), timeout=60) as client:
        once = _solve_dask(sets, client=client, job=_dask_jobs.dies_once, **common)
        import os

        assert os.path.exists(marker)  # a worker did die
        _assert_same(once, ref)
        client.wait_for_workers(2, timeout=120)
        always = _solve_dask(sets, client=client, job=_dask_jobs.dies_always, **common)
    assert [i for i, s in enumerate(always) if isinstance(s, BatchError)] == [3, 4, 5], \
        [str(s) for s in always if isinstance(s, BatchError)]
    assert all(s.index == i and f"point set {i}:" in str(s) and "failed twice" in str(s)
               for i, s in enumerate(always) if isinstance(s, BatchError))
    _assert_same([s for i, s in enumerate(always) if i not in (3, 4, 5)],
                 [s for i, s in enumerate(ref) if i not in (3, 4, 5)])


def test_a_list_of_one_shape_is_one_stack_with_interpolates_splines_to_the_bit():
    # a list of float64 arrays of one shape is stacked at once (no per-set steps); the same sets with
    # one of them given another way (an int array, a nested list) take the per-set reading: both give,
    # set by set, the spline interpolate gives, to the last bit
    _compiled()
    rng = np.random.default_rng(26)
    sets = []
    for _ in range(30):
        a = np.linspace(0, rng.uniform(0.5, 2.5) * np.pi, 10)
        r = np.exp(rng.uniform(0.03, 0.3) * a)
        sets.append(np.c_[r * np.cos(a), r * np.sin(a)] * rng.uniform(1e-2, 1e2) + rng.uniform(-9, 9, 2))
    ref = [ss.interpolate(p, raise_on_failure=False) for p in sets]
    one = interpolate_many(sets)
    assert all(isinstance(s, ss.Spline) for s in one)
    for s, t in zip(one, ref):
        for f in _FIELDS:
            x, y = getattr(s, f), getattr(t, f)
            if isinstance(x, np.ndarray):
                assert x.dtype == y.dtype and np.array_equal(x.view(np.uint64), y.view(np.uint64)), f
            else:
                assert x == y and type(x) is type(y), f
    other = list(sets)
    other[5] = np.round(other[5] * 1000).astype(np.int64)  # integers: read as floats, set by set
    other[9] = other[9].tolist()
    many = interpolate_many(other)
    _assert_same([s for i, s in enumerate(many) if i not in (5, 9)], [s for i, s in enumerate(one) if i not in (5, 9)])
    _assert_same([many[5], many[9]], [ss.interpolate(other[5]), ss.interpolate(other[9])])


def test_the_stack_frames_are_the_thin_paths_frames():
    # the batch's frames (an elementwise minimum and maximum per point over the stack) against the same
    # frames from reductions over the middle axis (Frame.of's min and max over each set's points): the same
    # centres, scales and verdicts on stacks with NaN, infinity, no extent and signed zeros
    from _frames import frames_of_bounds, frames_stacked

    rng = np.random.default_rng(3)
    P = rng.normal(size=(60, 7, 2)) * 10.0 ** rng.integers(-300, 300, (60, 1, 1))
    P[3, 2, 0] = np.nan
    P[4, 1, 1] = np.inf
    P[5, 6, 0] = -np.inf
    P[6] = 0.0
    P[7, :, 0] = 1.0
    P[8, :, 1] = -0.0
    P[9] = [[0.0, -0.0], [-0.0, 0.0]] * 3 + [[0.0, 0.0]]
    P[10, :, 0] = np.nan
    P[11] = 1e308 * np.sign(P[11])  # the half extent stays finite, the sum of the halves too
    for got, ref in zip(frames_stacked(P), frames_of_bounds(P.min(axis=1), P.max(axis=1))):
        assert got.dtype == ref.dtype and got.shape == ref.shape
        assert np.array_equal(got.view(np.uint64), ref.view(np.uint64)) if got.dtype == np.float64 else \
            np.array_equal(got, ref)
    # and Frame.of itself (the toolkit's frame, which the oracle repeats) on every finite set it accepts
    from symspiral.core.problem import Frame

    centre, scale, good = frames_stacked(P)
    for g in np.flatnonzero(good):
        try:
            f = Frame.of(P[g])
        except ss.InputError:  # coordinates too large for a solve (check_magnitude)
            continue
        assert np.array_equal(f.centre, centre[g]) and f.scale == scale[g]


def _ten_point_sets(k, seed=2):
    rng = np.random.default_rng(seed)
    a = np.linspace(0.0, 1.8 * np.pi, 10)
    return [np.c_[np.cos(a), np.sin(a)] * np.exp(rng.uniform(0.03, 0.3) * a)[:, None] * rng.uniform(0.1, 10.0)
            for _ in range(k)]


@pytest.mark.parametrize("options", [{}, {"end_tangents": "cubic"}])
def test_the_batchs_splines_read_pickle_copy_and_write_as_interpolates(options):
    # the compiled batch makes its splines in one compiled call and leaves the constraint records to their
    # first read: every way of reading a spline (the fields, repr, JSON, pickle, copies, dataclasses.replace)
    # gives what interpolate's spline gives, and a pickle holds the records themselves, not their maker
    import copy
    import dataclasses
    import pickle

    from symspiral.core.spline import DEFERRED

    _compiled()
    sets = _ten_point_sets(4)
    refs = [ss.interpolate(p, **options) for p in sets]

    def fresh():  # splines none of whose records was read
        return interpolate_many(sets, **options)

    assert all(DEFERRED + "constraints" in s.__dict__ and "constraints" not in s.__dict__ for s in fresh())
    for s, ref in zip(fresh(), refs):
        t = pickle.loads(pickle.dumps(s))
        assert "constraints" in t.__dict__ and not any(k.startswith(DEFERRED) for k in t.__dict__)
        _assert_same([t], [ref])
    for s, ref in zip(fresh(), refs):
        _assert_same([copy.copy(s), copy.deepcopy(s), dataclasses.replace(s)], [ref] * 3)
    for s, ref in zip(fresh(), refs):
        assert repr(s) == repr(ref) and s.to_json() == ref.to_json()
        assert s.constraints is s.constraints and s.constraints == ref.constraints  # made once, then kept
        assert s.constraints[0] is not refs[0].constraints[0]  # fresh records, none shared
    a, b = fresh()[:2]
    assert a.constraints[0] is not b.constraints[0] and a.constraints[0]["cols"] is not b.constraints[0]["cols"]
    assert ss.Spline.constraints == () and ss.Spline(**{f.name: getattr(refs[0], f.name)
                                                         for f in dataclasses.fields(ss.Spline)}).constraints \
        == refs[0].constraints  # the dataclass's default and __init__ as before


def _tracked_from(roots) -> int:
    """How many objects the cyclic garbage collector tracks among ``roots`` and the containers they hold
    (each counted once; a function, class or module reached is counted, not followed: it is shared)."""
    import gc

    seen, stack = set(), list(roots)
    while stack:
        o = stack.pop()
        if id(o) in seen or not gc.is_tracked(o):
            continue
        seen.add(id(o))
        if isinstance(o, (ss.Spline, dict, list, tuple)):
            stack.extend(gc.get_referents(o))
    return len(seen)


def test_the_batch_leaves_few_objects_to_the_garbage_collector():
    # per spline the object (its fields in the instance, no dict); its residual history (a tuple of floats)
    # is made untracked: the records, made on first read, are not among them
    # (with the field dict they had been 8 more objects a spline, which the collector traversed again and
    # again as they aged).  Counted from the splines themselves, not by the collector's global counter,
    # which also counts what other threads of the process allocate meanwhile (a test run's event loops)
    import gc

    _compiled()
    sets = _ten_point_sets(300)
    gc.disable()  # no pass untracks the histories' tuples before they are counted
    try:
        many = interpolate_many(sets)
        made = _tracked_from(many)
        [s.constraints for s in many]
        with_records = _tracked_from(many)
    finally:
        gc.enable()
    assert all(isinstance(s, ss.Spline) for s in many)
    # 1 a spline in a fresh process; 2 where CPython gives each instance its own dict (after earlier
    # instances of the class spoiled its shared key table: seen in the full test run), which is the
    # interpreter's, not the batch's; with the histories tracked 2 and 3; the batch that built the records
    # at once left 10
    assert made <= 2 * len(sets) + 50, made / len(sets)
    assert not any(gc.is_tracked(s.residual_history) for s in many)
    assert all(type(s.residual_history) is tuple and all(type(r) is float for r in s.residual_history)
               for s in many)
    assert with_records >= made + 5 * len(sets)  # the count can fail: the records do count


def test_the_builders_name_bad_arguments():
    from symspiral.codegen.whole_solve import _module_or_reason

    _compiled()
    mod = _module_or_reason("logspiral")[0]
    out = [None, None]
    with pytest.raises(TypeError, match="build_splines"):
        mod.build_splines(ss.Spline, ("rho",), [[1.0]], (True,), out, [0])
    with pytest.raises(ValueError, match="len\\(where\\)"):
        mod.build_splines(ss.Spline, ("rho",), ([1.0, 2.0],), (True,), out, [0])
    with pytest.raises(IndexError, match="outside out"):
        mod.build_splines(ss.Spline, ("rho",), ([1.0],), (True,), out, [2])
    assert out == [None, None]
    mod.build_splines(ss.Spline, ("rho", "ds"), ([1.0], 3.0), (True, False), out, [1])
    assert out[0] is None and type(out[1]) is ss.Spline and (out[1].rho, out[1].ds) == (1.0, 3.0)
    with pytest.raises(Exception):  # noqa: B017  (the frozen dataclass refuses assignment as ever)
        out[1].rho = 2.0
    v = np.arange(6.0).reshape(2, 3)
    assert mod.row_tuples(v, np.array([2, 3]), np.array([1, 0])) == [(3.0, 4.0, 5.0), (0.0, 1.0)]
    with pytest.raises(IndexError, match="outside"):
        mod.row_tuples(v, np.array([2, 4]), np.array([1]))
    with pytest.raises(IndexError, match="outside"):
        mod.row_tuples(v, np.array([2, 3]), np.array([2]))


@pytest.mark.parametrize("options", [("free", None, [0, 7]), ("cubic", None, ())])
def test_the_stack_call_frames_and_solves_as_the_packed_call(options):
    # solve_stack frames each set in C and writes the unknowns in data units; the packed call takes points
    # framed by frames_stacked (numpy): the same statuses, iterations, histories and row parameters, and
    # the unknowns times the frame's scale, to the bit, on a stack with sets the frame refuses (a NaN, an
    # infinity, no extent) and one whose scale overflows (the solve then refuses it)
    from symspiral.codegen.whole_solve import (
        _encode,
        _module_or_reason,
        solve_packed,
        solve_stack,
    )
    from _frames import frames_stacked

    _compiled()
    mod = _module_or_reason("logspiral")[0]
    P = np.stack(_ten_point_sets(12, seed=8)) + np.random.default_rng(8).uniform(-3, 3, (12, 1, 2))
    P[2, 4, 0] = np.nan
    P[3, 0, 1] = np.inf
    P[4] = 1.5
    P[5] *= 1e308 / np.abs(P[5]).max()
    P[6, :, 1] = -0.0
    end, tangents, merge = options
    enc = _encode(end, tangents, None, None, merge)
    got = solve_stack(mod, P, enc, 1e-12, 50)
    with np.errstate(all="ignore"):  # the refused sets' NaN and infinity
        centre, scale, good = frames_stacked(P)
        Q = (P - centre[:, None, :]) / scale[:, None, None]
    ref = solve_packed(mod, Q.reshape(-1, 2), np.full(12, 10, np.int64), good, enc, 1e-12, 50)
    K1 = got["K1"]
    assert K1 == 10 and got["nrow"] == ref["nrow"]
    st = got["info"][:, 0]
    assert list(st[2:6]) == [5, 5, 5, 5] and (st[[0, 1, 7, 8, 9, 10, 11]] == 0).all()
    ok = good & (ref["info"][:, 0] == 0)
    assert np.array_equal(ok, st == 0)
    for s in np.flatnonzero(ok):  # the packed call's unknowns (sets the frame refused take no room)
        u = ref["u"][ref["u_off"][s]:ref["u_off"][s + 1]]
        want = np.concatenate([u[:K1 + 9] * scale[s], u[K1 + 9:]])
        assert np.array_equal(got["u"][s].view(np.uint64), want.view(np.uint64))
    assert np.array_equal(got["info"][ok], ref["info"][ok])
    for s in np.flatnonzero(ok):
        hl = got["info"][s, 3]
        assert np.array_equal(got["hist"][s, :hl], ref["hist"][s, :hl]) and got["resid"][s] == ref["resid"][s]
    stride = 2 + ref["nc"]
    assert np.array_equal(got["rowpar"][ok, :got["nrow"]], ref["rowpar"].reshape(-1, stride)[ok, :got["nrow"]],
                          equal_nan=True)  # merges: NaN
    with pytest.raises(ValueError, match="float64"):
        mod.solve_stack(P[:, :, :1].copy(), None, 2, 0.0, 0.0, None, None, 1e-12, 50, got["u"], got["info"],
                        got["resid"], got["hist"], got["rowpar"])


def test_the_stack_call_releases_the_gil():
    # while one thread is inside solve_stack (the call interpolate_many's compiled batch makes), Python runs on
    # another: the longest pause of a loop there during the call stays well below the call's length (the
    # packed call's test above holds the same for solve_many)
    import threading
    import time

    from symspiral.codegen.whole_solve import _encode, _module_or_reason, solve_stack

    _compiled()
    mod = _module_or_reason("logspiral")[0]
    rng = np.random.default_rng(5)
    a = np.linspace(0.0, 1.8 * np.pi, 10)
    P = np.c_[np.cos(a), np.sin(a)][None] * np.exp(rng.uniform(0.03, 0.3, (12000, 1, 1)) * a[None, :, None])
    enc = _encode("free", None, None, None, [0, 7])
    box = {}

    def timed():
        box["t0"] = time.perf_counter()
        box["r"] = solve_stack(mod, P, enc, 1e-12, 50)
        box["t1"] = time.perf_counter()

    t = threading.Thread(target=timed)
    stamps = []
    t.start()
    while t.is_alive():  # a held GIL would keep the sleep from returning until the call ends
        stamps.append(time.perf_counter())
        time.sleep(0.0005)
    t.join()
    t0, t1 = box["t0"], box["t1"]
    inside = [t0] + [x for x in stamps if t0 < x < t1] + [t1]
    assert (box["r"]["info"][:, 0] == 0).all()
    assert float(np.diff(inside).max()) < 0.5 * (t1 - t0), (float(np.diff(inside).max()), t1 - t0)


def test_two_threads_reading_a_deferred_record_at_once_get_one_object():
    # both threads inside the records' maker at the same time (a barrier in it): each gets, and the spline
    # keeps, the one value set first (not each its own, nor the default ())
    import threading

    from symspiral.core.spline import DEFERRED

    _compiled()
    s = interpolate_many(_ten_point_sets(2))[0]
    make, arg = s.__dict__[DEFERRED + "constraints"]
    both = threading.Barrier(2, timeout=30)

    def slow(a):
        both.wait()  # the other thread has read the maker too
        return make(a)

    s.__dict__[DEFERRED + "constraints"] = (slow, arg)
    got = [None, None]

    def read(j):
        got[j] = s.constraints

    ts = [threading.Thread(target=read, args=(j,)) for j in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert got[0] is got[1] is s.constraints and len(s.constraints) == 2
    assert DEFERRED + "constraints" not in s.__dict__


def test_options_of_interpolates_engine_outside_the_stack_give_interpolates_splines_to_the_bit():
    """Clothoid splines (a 999-point sine wave, an inflection at its middle: the general stacked Newton had
    left its curvatures 1e-13 from interpolate's, the radius there, their inverse, 3e14) and closed contours:
    the batch solves each as interpolate does, every field equal."""
    _compiled()
    t = np.linspace(0.0, 2.0 * np.pi, 999)
    wave = np.c_[t, np.sin(t)]  # inflects at the middle point
    c = np.linspace(0.0, 2.0 * np.pi, 13)[:-1]
    oval = np.c_[2.0 * np.cos(c), np.sin(c)]
    for sets, options in (([wave, wave[::-1][:40].copy()], {"kind": "clothoid"}),
                          ([oval, 1.5 * oval], {"closed": True, "kind": "clothoid"}),
                          ([oval], {"closed": True})):
        _assert_same(interpolate_many(sets, **options), [ss.interpolate(p, **options) for p in sets])


def test_inflecting_walks_give_interpolates_splines_to_the_bit():
    """Sets the stack declines (10-point random walks that inflect: clothoid spans added by kind="auto")
    are interpolate's to the bit, convergence included: the general stacked Newton, which they took
    before, left 5 of these 30 unconverged where interpolate converges and reached other solutions."""
    import warnings

    from symspiral import InputError, Spline, interpolate

    sets = [np.cumsum(np.random.default_rng(seed).normal(size=(10, 2)), 0) for seed in range(30)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = interpolate_many(sets, errors="return")
        for p, b in zip(sets, got):
            try:
                a = interpolate(p, raise_on_failure=False)
            except InputError as exc:
                assert isinstance(b, InputError) and str(b) == str(exc)
                continue
            assert isinstance(b, Spline) and a.converged == b.converged and a.families == b.families
            for name in ("rho", "ds", "theta"):
                assert np.array_equal(getattr(a, name), getattr(b, name))


def test_the_stacked_fields_are_made_on_first_read_and_kept():
    # the batch leaves rho, ds, theta and residual_history to their first read (views of the stack's
    # unknowns, the history's tuple): none is in a fresh spline's own fields; each read gives interpolate's
    # values, the same object on every read (a view of the stack's one array); a kept spline keeps the
    # stack's arrays; pickles and copies hold the values themselves and every field; a thread reading the
    # field with another gets the one object
    import copy
    import pickle
    import threading

    from symspiral.core.spline import DEFERRED, STACKED, STACKED_FIELDS

    _compiled()
    sets = _ten_point_sets(6, seed=4)
    refs = [ss.interpolate(p) for p in sets]
    many = interpolate_many(sets)
    assert all(STACKED in s.__dict__ and not set(STACKED_FIELDS) & set(s.__dict__) for s in many)
    t = pickle.loads(pickle.dumps(many[1]))  # no field read before: the state makes them
    assert sorted(t.__dict__) == sorted(vars(refs[1])) and not any(k.startswith(DEFERRED) for k in t.__dict__)
    _assert_same([t, copy.deepcopy(many[2])], [refs[1], refs[2]])
    a, b = many[0], many[3]
    assert a.rho is a.rho and a.theta is a.theta and a.residual_history is a.residual_history
    assert a.rho.base is not None and a.rho.base is b.ds.base  # views of the stack's one array, no copies
    assert a.residual_history == refs[0].residual_history and type(a.residual_history[0]) is float
    kept = many[4]
    del many, a, b
    import gc

    gc.collect()
    _assert_same([kept], [refs[4]])  # the stack's arrays live on with the spline
    assert ss.Spline.residual_history == () and not hasattr(ss.Spline, "rho")  # the class as before
    s = interpolate_many(sets[:2])[1]
    got, both = [None, None], threading.Barrier(2, timeout=30)

    def read(j):
        both.wait()
        got[j] = s.theta

    ts = [threading.Thread(target=read, args=(j,)) for j in range(2)]
    for th in ts:
        th.start()
    for th in ts:
        th.join()
    assert got[0] is got[1] is s.theta and np.array_equal(s.theta, refs[1].theta)


def test_the_stack_is_read_in_one_pass_only_from_plain_float64_arrays():
    # stack_points copies a list of float64 (n1, 2) arrays (any strides) into the stack, and declines
    # (False) a subclass, another dtype object (byte-swapped float64), another dtype or shape; a batch
    # with such sets gives, set by set, interpolate's splines
    from symspiral.codegen.whole_solve import _module_or_reason

    _compiled()
    mod = _module_or_reason("logspiral")[0]
    sets = _ten_point_sets(5, seed=9)
    strided = np.asfortranarray(sets[1])  # columns apart: strides (8, 80)
    every = np.vstack([sets[2], sets[2]])[::2]  # every other row of a larger array
    good = [sets[0], strided, every, sets[3]]
    out = np.full((4, 10, 2), np.nan)
    assert mod.stack_points(good, np.ndarray, np.dtype(np.float64), out) is True
    assert np.array_equal(out, np.stack(good))

    class Sub(np.ndarray):
        pass

    odd = {"subclass": sets[4].view(Sub), "byte-swapped": sets[4].astype(">f8"),
           "float32": sets[4].astype(np.float32), "shape": sets[4][:9], "a list": sets[4].tolist()}
    for name, p in odd.items():
        assert mod.stack_points(good + [p], np.ndarray, np.dtype(np.float64), np.empty((5, 10, 2))) is False, name
    batch = good + list(odd.values())
    _assert_same(interpolate_many(batch), [ss.interpolate(p) for p in batch])


def test_the_threads_end_before_a_keyboard_interrupt_or_a_helper_not_started_is_raised():
    # a Ctrl-C while the calling thread waits for a helper's chunk, and a helper that cannot be started, are
    # raised only once every helper has ended (no thread left writing into the call's lists), and the helpers
    # take no task after them
    import signal
    import threading
    import time

    import symspiral.core.batch as batch

    main = threading.main_thread()
    helper_in, main_out, release, ended = threading.Event(), threading.Event(), threading.Event(), []

    def work(task):
        if threading.current_thread() is main:
            helper_in.wait(10)
            main_out.set()
        else:
            helper_in.set()
            release.wait(10)
            ended.append(task)

    def interrupt():
        main_out.wait(10)
        time.sleep(0.2)  # the calling thread waiting for the helper
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.3)
        release.set()

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Thread(target=interrupt, daemon=True).start()
        with pytest.raises(KeyboardInterrupt):
            batch._run_tasks([0, 1], 2, work)
        assert len(ended) == 1  # the helper's chunk ended before the interrupt was raised
    finally:
        signal.signal(signal.SIGINT, previous)
        release.set()

    taken, real = [], batch._thread.start_new_thread
    calls = []

    def start(f, args):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("can't start new thread")
        return real(f, args)

    def slow(task):
        time.sleep(0.02)
        taken.append(task)

    batch._thread.start_new_thread = start
    try:
        with pytest.raises(RuntimeError, match="can't start new thread"):
            batch._run_tasks(list(range(50)), 3, slow)
    finally:
        batch._thread.start_new_thread = real
    n = len(taken)
    time.sleep(0.1)
    assert len(taken) == n < 50  # the started helper ended with its chunk


def test_the_threads_bar_counts_the_sets_left_to_interpolate_when_solved(monkeypatch):
    # sets the compiled stack leaves to interpolate (the slow part of such a batch) count when interpolate has
    # solved them, not with their chunk: the bar is not full while they are still being solved
    import symspiral.core.batch as batch
    import symspiral.core.solver as solver

    _compiled()
    sets = _ten_point_sets(300)
    walks = np.cumsum(np.random.default_rng(14).normal(size=(3, 10, 2)), 1)
    for k, w in zip((5, 150, 290), walks):
        sets[k] = w
    bars, seen, real = [], [], solver.interpolate
    init = batch._Bar.__init__

    def made(self, total):
        init(self, total)
        bars.append(self)

    def counted(*args, **kw):
        seen.append(bars[0].done)
        return real(*args, **kw)

    monkeypatch.setattr(batch._Bar, "__init__", made)
    monkeypatch.setattr(solver, "interpolate", counted)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = interpolate_many(sets, executor="threads", workers=2, progress=True)
    assert len(seen) >= 3 and max(seen) < len(sets) and bars[0].done == len(sets)
    _assert_same(out, interpolate_many(sets))
