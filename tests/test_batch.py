"""``interpolate_many``: same splines as one-by-one solving, per-spline status, the Dask executor."""

from __future__ import annotations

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
    # its last iterate), the other converges; the cap is set from the spline's own count, so the
    # test does not depend on which spline happens to be hard
    easy = np.c_[np.cos(np.linspace(0, 2, 6)), np.sin(np.linspace(0, 2, 6))] * 3.0  # a circle: few steps
    hard = np.c_[np.linspace(0, 4, 9), 0.05 * np.linspace(0, 4, 9) ** 3 + 0.3 * np.linspace(0, 4, 9) ** 2]
    # the paper's end condition: with the default (not-a-knot) the circle takes one step more and the
    # cap would let the other converge too
    need_easy = ss.interpolate(easy, end_tangents="cubic").iterations
    need_hard = ss.interpolate(hard, end_tangents="cubic").iterations
    assert need_hard > need_easy
    res = interpolate_many([easy, hard], maxiter=need_easy, end_tangents="cubic")
    assert all(isinstance(s, ss.Spline) for s in res)
    assert res[0].converged and not res[1].converged
    assert res[1].iterations <= need_easy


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
