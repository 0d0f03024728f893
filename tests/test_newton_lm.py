"""The general Newton's Levenberg–Marquardt search (``numeric.newton._lm_search``): the products of J made
once per search, and its early end where no larger damping can pass (``_lm_hopeless``), give the same
solve as the full search of 30 tries."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import symspiral
import symspiral.numeric.newton as N
from symspiral.core.solver import solve


def _sets():
    t = np.linspace(0, 6 * np.pi, 10)
    out = [np.c_[t, np.sin(t)]]  # no not-a-knot clothoid spline near any start: two runs end in failed searches
    rng = np.random.default_rng(5)
    out += [np.cumsum(rng.normal(size=(n, 2)), axis=0) for n in (6, 8, 10)]
    return out


def _solve(p):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve(symspiral.build_problem(p, kind="clothoid"), maxiter=50)


@pytest.mark.parametrize("i", range(len(_sets())))
def test_early_end_is_the_full_search(i, monkeypatch):
    p = _sets()[i]
    full_tries, hopeless = [], []
    search = N._lm_search

    def counted(fun, *a):
        n = [0]

        def f(x):
            n[0] += 1
            return fun(x)

        r = search(f, *a)
        full_tries.append((r[0], n[0]))
        return r

    monkeypatch.setattr(N, "_lm_search", counted)
    a = _solve(p)
    early = list(full_tries)
    full_tries.clear()
    monkeypatch.setattr(N, "_lm_hopeless", lambda *args: hopeless.append(1) and False)  # the whole search
    b = _solve(p)
    assert a.converged == b.converged and a.iterations == b.iterations and a.message == b.message
    assert a.history == b.history and np.array_equal(a.u.view(np.uint64), b.u.view(np.uint64))
    assert [ok for ok, _ in early] == [ok for ok, _ in full_tries]
    assert all(k <= m for (_, k), (_, m) in zip(early, full_tries))
    if i == 0:  # the failed searches end early there
        assert sum(k for _, k in early) < sum(m for _, m in full_tries) - 40


def test_hopeless_never_stops_a_search_a_later_try_passes():
    # every failed try of every search in these solves: where _lm_hopeless says so, no try with a larger
    # damping (any fraction of its step) passes the Armijo test
    seen = [0, 0]
    search = N._lm_search

    def check(fun, solver, x, f, J, lock, norm0, tries, sqrt):
        lam, steps = 1e-3, []
        for _ in range(tries):
            try:
                step = solver.lm_step(J, f, lam)
                ft, _ = fun(x + step)
            except Exception:  # noqa: BLE001
                break
            steps.append((step, float(np.sqrt((ft * ft).sum()))))
            lam *= 4.0
        for k, (step, nt) in enumerate(steps):
            if nt <= (1 - 1e-4) * norm0 or not N._lm_hopeless(f, J, step, nt, norm0):
                continue
            seen[0] += 1
            for later, _ in steps[k + 1:k + 6]:  # the next five (their steps shrink by about 4 each)
                for alpha in (1.0, 0.5, 0.1):
                    ft, _ = fun(x + alpha * later)
                    assert np.sqrt((ft * ft).sum()) > (1 - 1e-4 * alpha) * norm0
                    seen[1] += 1
        return search(fun, solver, x, f, J, lock, norm0, tries, sqrt)

    N._lm_search = check
    try:
        for p in _sets()[:2]:
            _solve(p)
    finally:
        N._lm_search = search
    assert seen[0] >= 2 and seen[1] > 20  # the rule did fire, and was checked
