"""Small open splines whose compiled log-spiral solve fails: the routes ``interpolate`` takes after it.

``kind="auto"`` with merged (not-a-knot) log-spiral ends heading for a pole goes to the compiled clothoid
spline at once (``core.solver._auto_after_pole``), without building the general problem; the spline and
its figures are those of the general path through ``_auto_compiled``, which the test takes by switching
the shortcut off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import symspiral
import symspiral.core.solver as S
from symspiral.codegen.whole_solve import compiled_available

pytestmark = pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")


def _superellipse(n, seed, jitter=0.3):
    """n points of |x/300|^2.5 + |y/200|^2.5 = 1 at jittered angles, counter-clockwise (an open list)."""
    rng = np.random.default_rng(seed)
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-jitter, jitter, n)) / n
    c, s = np.cos(a), np.sin(a)
    return np.c_[300 * np.sign(c) * np.abs(c) ** 0.8, 200 * np.sign(s) * np.abs(s) ** 0.8]


def _fields(sp):
    return {f.name: getattr(sp, f.name) for f in dataclasses.fields(sp)}


def _same(a, b):
    for k, v in _fields(a).items():
        w = getattr(b, k)
        if isinstance(v, np.ndarray):
            assert v.dtype == w.dtype and v.shape == w.shape and v.tobytes() == w.tobytes(), k
        else:
            assert v == w, k


@pytest.mark.parametrize("n, seed", [(10, 1), (13, 2)])
def test_a_pole_goes_to_the_compiled_clothoid_without_the_general_problem(n, seed):
    p = _superellipse(n, seed)
    built, orig = [], S.build_problem
    S.build_problem = lambda *a, **k: built.append(1) or orig(*a, **k)
    try:
        sp = symspiral.interpolate(p)
        assert not built  # the general problem was not made
        shortcut, thin = S._auto_after_pole, S._fast.interpolate_thin
        S._auto_after_pole = lambda *a, **k: None  # the general path through _auto_compiled
        # the thin entry's own shortcut (its auto) off as well: the pole comes back as (Pole, None)
        S._fast.interpolate_thin = lambda *a: thin(*a[:5])
        try:
            ref = symspiral.interpolate(p)
        finally:
            S._auto_after_pole, S._fast.interpolate_thin = shortcut, thin
        assert built  # ... which did build it
    finally:
        S.build_problem = orig
    assert [r[0] for r in sp.routes] == ["compiled", "clothoid: compiled"]
    assert set(sp.families) == {"clothoid"}
    _same(sp, ref)
    # the figures: the failed log-spiral run's steps and residuals, then the clothoid run's
    c = symspiral.interpolate(p, kind="clothoid")
    assert sp.iterations == sp.routes[0][1] + c.iterations
    assert sp.residual_history[-len(c.residual_history):] == c.residual_history
    assert np.array_equal(sp.theta, c.theta) and np.array_equal(sp.ds, c.ds)


def test_the_thin_entry_finds_the_pole_the_compiled_route_finds():
    """The thin entry's failed run (its history and last iterate, solve frame) gives the Pole that
    interpolate_compiled finds by solving again: the same steps, residuals, iterate and knot; and where
    no end is at a pole (a run that did not converge otherwise) neither finds one."""
    from symspiral.core import fast

    seen = 0
    for n, seed in [(10, 1), (13, 2), (8, 3), (9, 2)]:  # (8, 3), (9, 2): the general Newton continues there
        p = _superellipse(n, seed)
        thin = fast.interpolate_thin(p, "auto", 1e-12, 50, True)
        _, start = fast.interpolate_compiled(p, {}, 1e-12, 50)
        if isinstance(start, fast.Pole):
            seen += 1
            got = thin[0]
            assert thin[1] is None and isinstance(got, fast.Pole)
            assert (got.iterations, got.residual, got.history, got.knot) == \
                (start.iterations, start.residual, start.history, start.knot)
            assert got.u.tobytes() == np.asarray(start.u, float).tobytes()
        else:
            assert thin is None and fast.interpolate_thin(p, "auto", 1e-12, 50) is None
    assert seen == 2
