"""The compiled Newton's early stop on the open mixed run's stall (``ws_newton`` in ``whole_solve_engine.c``)
against the same runs with it switched off (the engine's ``_watch_hook``): ``interpolate`` ends with the same
spline either way on held-out point sets (jittered superellipses, sines, spirals, noisy ellipse arcs, random
smooth walks).  And no early stop on the log spiral's runs: sampled log spirals whose compiled run passes near
the spiral's pole and then converges are recovered (a pole watch that ended such runs at the verdict
``core.fast._pole_knot`` gives failed runs was tried and withdrawn: it ended runs that converge)."""

from __future__ import annotations

import numpy as np
import pytest

import symspiral
from symspiral.codegen.whole_solve import _module_or_reason, compiled_available
from symspiral.core import fast
from symspiral.core.options import SplineOptions

needs_compiled = pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")


def _held_out(seed: int, count: int) -> list:
    """Point sets of 4 to 40 points, five kinds in turn (none of them the sets the watch was tuned on)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        n = int(rng.choice([4, 5, 6, 7, 8, 10, 12, 15, 20, 40]))
        kind = k % 5
        if kind == 0:  # a superellipse at jittered angles, open
            ex, (a, b), j = rng.uniform(1.5, 4.0), rng.uniform(100, 400, 2), rng.uniform(0, 0.45)
            t = 2 * np.pi * (np.arange(n) + rng.uniform(-j, j, n)) / n * rng.uniform(0.5, 1.0)
            c, s = np.cos(t), np.sin(t)
            p = np.c_[a * np.sign(c) * np.abs(c) ** (2 / ex), b * np.sign(s) * np.abs(s) ** (2 / ex)]
        elif kind == 1:  # a sine, maybe noisy
            x = np.linspace(0, rng.uniform(1, 20), n)
            amp = rng.uniform(0.1, 3.0)
            p = np.c_[x, amp * np.sin(rng.uniform(0.3, 3.0) * x + rng.uniform(0, 6.3))]
            p[:, 1] += rng.normal(0, rng.choice([0, 1e-2]) * amp, n)
        elif kind == 2:  # a log or an Archimedean spiral
            t = np.linspace(0, 2 * np.pi * rng.uniform(0.3, 3.0), n)
            r = np.exp(rng.uniform(-0.3, 0.3) * t) if rng.random() < 0.5 else 1 + rng.uniform(0.05, 1) * t
            p = np.c_[r * np.cos(t), r * np.sin(t)]
        elif kind == 3:  # a noisy ellipse arc
            a, b = rng.uniform(0.5, 5, 2)
            t = rng.uniform(0, 6.3) + np.sort(rng.uniform(0, rng.uniform(0.5, 6.0), n))
            p = np.c_[a * np.cos(t), b * np.sin(t)] + rng.normal(0, rng.choice([0, 1e-2, 3e-2]) * min(a, b), (n, 2))
        else:  # a walk whose heading turns smoothly
            th = np.cumsum(np.cumsum(rng.normal(0, rng.uniform(0.05, 0.8), n)) * rng.uniform(0.06, 0.3))
            step = rng.uniform(0.5, 1.5, n)
            p = np.cumsum(np.c_[step * np.cos(th), step * np.sin(th)], axis=0)
        out.append(np.ascontiguousarray(p, float))
    return out


class _Watch:
    """The engine's early stops on or off within a block (the value before restored)."""

    def __init__(self, on: bool, *families):
        self.on, self.mods = on, [_module_or_reason(f)[0] for f in families or ("logspiral", "mixed")]

    def __enter__(self):
        self.before = [m._watch_hook(self.on) for m in self.mods]

    def __exit__(self, *exc):
        for m, b in zip(self.mods, self.before):
            m._watch_hook(b)


def _thin(p: np.ndarray, on: bool):
    mod = _module_or_reason("logspiral")[0]
    out = np.empty(3 * len(p) + 2)
    with _Watch(on, "logspiral"):
        r = mod.thin(p, 0, 1e-12, 50, out, True)
    return r, out


def _bits(a) -> np.ndarray:
    return np.asarray(a, float).view(np.uint64)


@needs_compiled
@pytest.mark.filterwarnings("ignore::symspiral.errors.LoopWarning")
def test_interpolate_ends_with_the_same_spline_with_and_without_the_watch():
    sets = _held_out(2026, 1500)
    faster = compared = 0
    for i, p in enumerate(sets):
        if i % 3:
            continue
        r, _ = _thin(p, True)
        if not (isinstance(r, int) and r == 5):  # inflecting data (the log spiral's thin entry declines): the mixed route
            continue
        got = {}
        for on in (True, False):
            with _Watch(on):
                try:
                    got[on] = symspiral.interpolate(p)
                except symspiral.ConvergenceError as e:
                    got[on] = e
        a, b = got[True], got[False]
        assert type(a) is type(b)
        compared += 1
        if isinstance(a, Exception):
            continue  # no spline either way (the messages count the steps taken)
        assert a.families == b.families and a.constraints == b.constraints
        for k in ("rho", "ds", "theta"):
            assert np.array_equal(_bits(getattr(a, k)), _bits(getattr(b, k))), k
        assert [name for name, _ in a.routes] == [name for name, _ in b.routes]
        assert a.iterations <= b.iterations
        faster += a.iterations < b.iterations
    assert compared >= 50 and faster >= 1


def _log_spiral(b: float, turn: float, n: int) -> np.ndarray:
    """n points of the log spiral r = exp(b t) at equal steps of t from 0 to -turn (towards its pole)."""
    t = np.linspace(0.0, -turn, n)
    r = np.exp(b * t)
    return np.ascontiguousarray(np.c_[r * np.cos(t), r * np.sin(t)])


#: sampled log spirals whose compiled run converges (to the sampled spiral) after passing through what a pole
#: watch would read as heading for the pole: the end radius below 0.01 mean chords, falling, the residual not
#: halved over 4 steps
_CONVERGING_NEAR_POLE = [(0.3, 20.0, 10, False), (0.5, 14.0, 8, True), (0.8, 10.0, 7, True), (0.2, 34.2, 20, False),
                         (0.3, 24.2, 12, True)]


@needs_compiled
@pytest.mark.parametrize("b, turn, n, outward", _CONVERGING_NEAR_POLE)
def test_no_early_stop_on_runs_that_pass_near_the_pole(b, turn, n, outward):
    # the truth: the full run (watch off) converges; the watched run must be that run
    p = _log_spiral(b, turn, n)
    if outward:  # from the pole outwards
        p = np.ascontiguousarray(p[::-1])
    off, u_off = _thin(p, False)
    assert isinstance(off, tuple), "the full run converges on these sets"
    on, u_on = _thin(p, True)
    assert isinstance(on, tuple), f"the watch ended a run that converges ({on[:3] if isinstance(on, list) else on})"
    assert on == off and np.array_equal(_bits(u_on[:3 * len(p) - 1]), _bits(u_off[:3 * len(p) - 1]))


@needs_compiled
def test_interpolate_recovers_a_sampled_log_spiral_near_its_pole():
    # independent truth: data sampled from r = exp(b t) are interpolated by that log spiral itself (not-a-knot
    # ends hold on one spiral), whose radius of curvature at the sample of radius r is r sqrt(1 + b^2)
    b = 0.3
    t = np.linspace(0.0, -20.0, 10)
    p = _log_spiral(b, 20.0, 10)
    sp = symspiral.interpolate(p)
    assert sp.families == ("logspiral",) * 9
    assert np.allclose(np.abs(sp.rho), np.exp(b * t) * np.hypot(1.0, b), rtol=1e-9, atol=0)


#: five noisy samples of a log spiral, each chord about 16 times the one before (a tiny end chord at the pole
#: side): the compiled run converges to a log-spiral spline (residual 2e-14); with a pole watch, interpolate raised
_TINY_END_CHORD = np.array([[3.1369812133526666e-08, -7.614164755007223e-08],
                            [-8.45577097864879e-07, 1.0333331488894194e-06],
                            [1.7988773083348797e-05, -1.2044409725890596e-05],
                            [-0.0003358420463343579, 0.00010205052610056828],
                            [0.005691081305784528, 0.0]])


@needs_compiled
def test_a_tiny_end_chord_that_converges_is_no_failure():
    off, _ = _thin(_TINY_END_CHORD, False)
    assert isinstance(off, tuple)  # the full run converges
    sp = symspiral.interpolate(_TINY_END_CHORD)
    assert sp.converged and sp.families == ("logspiral",) * 4
    chord = np.hypot(*np.diff(_TINY_END_CHORD, axis=0).T)
    assert np.all(sp.ds > chord * (1 - 1e-12))  # a span is no shorter than its chord
