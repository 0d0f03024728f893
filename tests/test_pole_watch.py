"""The compiled Newton's early stops (``ws_newton`` in ``whole_solve_engine.c``) against the same runs with
them switched off (the engine's ``_watch_hook``): the pole watch, which ends a log-spiral run whose merged end
heads for its spiral's pole, and the open mixed run's stall stop.  The truth is the full run: on held-out
point sets (jittered superellipses, sines, spirals, noisy ellipse arcs, random smooth walks) a watched run
either is the full run to the bit or ends early with the verdict ``core.fast._pole_knot`` gives the full
run, and ``interpolate`` ends with the same spline either way."""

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


def _superellipse_10() -> np.ndarray:
    """benchmarks/bench_spiro.contour(10): |x/300|^2.5 + |y/200|^2.5 = 1 at jittered angles (seed 1)."""
    rng = np.random.default_rng(1)
    a = 2 * np.pi * (np.arange(10) + rng.uniform(-0.3, 0.3, 10)) / 10
    c, s = np.cos(a), np.sin(a)
    return np.c_[300 * np.sign(c) * np.abs(c) ** 0.8, 200 * np.sign(s) * np.abs(s) ** 0.8]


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


def _verdict(p: np.ndarray, out: np.ndarray, hist) -> object:
    n = len(p) - 1
    c, h = fast._frame(p)
    return fast._pole_knot(out[:n + 1], hist, (p - c) / h, [0, n])


def _bits(a) -> np.ndarray:
    return np.asarray(a, float).view(np.uint64)


@needs_compiled
def test_the_pole_watch_ends_only_runs_the_full_run_leaves_at_a_pole():
    fired = converged = earlier = 0
    for p in _held_out(26, 2500):
        on, u_on = _thin(p, True)
        off, u_off = _thin(p, False)
        if isinstance(on, list) and on[0] == fast.POLE_STATUS:
            fired += 1
            assert isinstance(off, list), "the watch ended a run that converges"
            full = _verdict(p, u_off, off[3])
            assert full is not None, "the watch ended a run the full run's verdict does not put at a pole"
            # the same run, ended earlier (or at its last iterate, without the line search that finds no descent)
            assert on[1] <= off[1] and on[3] == off[3][:len(on[3])]
            earlier += on[1] < off[1]
            pole = fast._thin_pole(p, u_on, on)[0]
            assert pole.knot == full == _verdict(p, u_on, on[3])  # the same knot, as _pole_knot finds it too
            continue
        # not ended by the watch: the full run, to the bit
        assert type(on) is type(off)
        if isinstance(on, tuple):
            converged += 1
            assert on == off and np.array_equal(_bits(u_on[:3 * len(p) - 1]), _bits(u_off[:3 * len(p) - 1]))
        elif isinstance(on, list):  # another failure: the same last iterate
            assert on == off and np.array_equal(_bits(u_on[:3 * len(p) - 1]), _bits(u_off[:3 * len(p) - 1]))
        else:
            assert on == off
    assert fired >= 30 and earlier >= 20 and converged >= 1000  # the sets reach both outcomes


@needs_compiled
@pytest.mark.filterwarnings("ignore::symspiral.errors.LoopWarning")
def test_interpolate_ends_with_the_same_spline_with_and_without_the_watch():
    sets = _held_out(2026, 1500)
    faster = {"pole": 0, "mixed": 0}
    for i, p in enumerate(sets):
        r, _ = _thin(p, True)
        pole = isinstance(r, list) and r[0] == fast.POLE_STATUS
        mixed = isinstance(r, int) and r == 5 and i % 3 == 0  # inflecting data: the mixed route (a third)
        if not (pole or mixed):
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
        if isinstance(a, Exception):
            continue  # no spline either way (the messages count the steps taken)
        assert a.families == b.families and a.constraints == b.constraints
        for k in ("rho", "ds", "theta"):
            assert np.array_equal(_bits(getattr(a, k)), _bits(getattr(b, k))), k
        assert [name for name, _ in a.routes] == [name for name, _ in b.routes]
        assert a.iterations <= b.iterations
        faster["pole" if pole else "mixed"] += a.iterations < b.iterations
        if pole:  # the general compiled route finds the same pole (its own call of the engine)
            _, start = fast.interpolate_compiled(p, SplineOptions.parse({"end_tangents": "not-a-knot"}), 1e-12, 50)
            assert isinstance(start, fast.Pole) and start.iterations == r[1]
    assert faster["pole"] >= 15 and faster["mixed"] >= 1


@needs_compiled
def test_the_superellipse_routes_as_before_in_fewer_steps():
    # the 10-point jittered superellipse of benchmarks/results/closed.md: the log-spiral run heads for the
    # pole at knot 0, kind="auto" takes the clothoid spline
    p = _superellipse_10()
    on, u_on = _thin(p, True)
    off, u_off = _thin(p, False)
    assert on[0] == fast.POLE_STATUS and isinstance(off, list) and off[0] != fast.POLE_STATUS
    assert _verdict(p, u_off, off[3]) == 0 == fast._thin_pole(p, u_on, on)[0].knot
    assert on[1] < off[1]
    with _Watch(False):
        before = symspiral.interpolate(p)
    sp = symspiral.interpolate(p)
    assert sp.families == ("clothoid",) * 9 == before.families
    for k in ("rho", "kappa", "ds", "theta"):
        assert np.array_equal(_bits(getattr(sp, k)), _bits(getattr(before, k))), k
    assert sp.routes[0] == ("compiled", on[1]) and before.routes[0] == ("compiled", off[1])
    assert [r[0] for r in sp.routes] == [r[0] for r in before.routes]
    assert sp.iterations == before.iterations - (off[1] - on[1])
