"""Spiro lists with cubic-curvature points (``o``, ``[``, ``]``) verify: the spline ``from_spiro`` builds
from libspiro's solution satisfies its own equations to rounding level, and is still libspiro's curve."""
import numpy as np
import pytest

import symspiral as ss
from symspiral.errors import ConvergenceError


def _lists(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(4, 12))
        closed = bool(rng.random() < 0.5)
        if closed:
            t = np.sort(rng.uniform(0, 2 * np.pi, n))
            r = 1 + 0.3 * rng.random(n)
            x, y = r * np.cos(t), r * np.sin(t)
        else:
            t = np.linspace(0, 3, n)
            x, y = t + 0.1 * rng.normal(size=n), np.sin(2 * t) + 0.1 * rng.normal(size=n)
        letters = list(rng.choice(list("cccoov"), n))
        if rng.random() < 0.6 and n > 5:
            i = int(rng.integers(1, n - 2))
            letters[i], letters[i + 1] = "[", "]"
        if not closed:
            letters[0], letters[-1] = "{", "}"
        if set(letters) & set("o[]"):
            yield [(float(a), float(b), c) for a, b, c in zip(x, y, letters)]


def test_spiro_lists_with_cubic_spans_verify():
    # before the double finish in from_spiro, 11 of 135 lists of a sweep like this one failed verify (rows at 4-56
    # times their rounding level: libspiro's coefficients carried over to kappa, theta and lengths)
    n = 0
    for cps in _lists(1, 30):
        try:
            sp = ss.from_spiro(cps)
        except ConvergenceError:  # libspiro's own equations have no solution there
            continue
        n += 1
        rep = ss.verify(sp, dps=30)
        assert rep.verified, (cps, rep.failures)
    assert n >= 15


def test_spiro_finish_keeps_libspiros_curve():
    # the finish moves the curve by rounding only: the same list solved by the peer's equations alone
    # (the finish disabled through the hook) and by from_spiro
    import symspiral.hooks as hooks

    fin = hooks.provided("finish")
    moved = []
    try:
        for cps in _lists(3, 20):
            hooks.provide("finish", lambda s, **kw: s)
            try:
                raw = ss.from_spiro(cps)
            except ConvergenceError:
                continue
            finally:
                hooks.provide("finish", fin)
            sp = ss.from_spiro(cps)
            size = np.ptp(np.asarray(cps)[:, :2].astype(float), axis=0).max()
            moved.append(np.abs(raw.sample(40)[1] - sp.sample(40)[1]).max() / size)
    finally:
        hooks.provide("finish", fin)
    assert len(moved) >= 10
    assert max(moved) < 1e-13
