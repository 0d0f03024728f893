"""``maxiter`` caps the Newton steps from one start, the compiled engine's and the general Newton's that
continues from its iterate together; a spline's ``iterations``, ``residual_history`` and ``routes`` count
the steps of the runs on the path to the result, whichever route took them."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.whole_solve import compiled_available
from symspiral.core import fast
from symspiral.core.problem import build_problem
from symspiral.core.solver import _stalled, solve

AVAILABLE, WHY = compiled_available("logspiral")
needs_compiler = pytest.mark.skipif(not AVAILABLE, reason=f"compiled whole solve unavailable: {WHY}")


def _spiral() -> np.ndarray:
    """Ten samples of the log spiral r = e^{0.2 a} over 1.8π: four compiled steps at the default ends."""
    a = np.linspace(0.0, 1.8 * np.pi, 10)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None]


def _oval() -> np.ndarray:
    """36 jittered samples of an ellipse: as a closed clothoid contour, the compiled Newton finds no
    descent after 5 steps and the general Newton (Levenberg–Marquardt) goes on from its iterate."""
    rng = np.random.default_rng(13)
    t = np.linspace(0, 2 * np.pi, 36, endpoint=False) + rng.uniform(-0.1, 0.1, 36)
    a, b = rng.uniform(0.5, 2, 2)
    return np.c_[a * np.cos(t), b * np.sin(t)]


def _figures_agree(s) -> None:
    """``iterations`` is the sum of the runs' steps, and ``residual_history`` holds each run's start and
    the residual after each of its steps."""
    runs = s.routes or (("one run", s.iterations),)
    assert sum(k for _, k in runs) == s.iterations
    assert len(s.residual_history) == s.iterations + len(runs)


def _capped(p, m: int, **kw):
    """The unconverged spline of ``interpolate(p, maxiter=m)``, which must raise naming the cap."""
    with pytest.raises(ss.ConvergenceError, match=rf"after {m} iterations: .*\(iteration cap \({m}\) reached\)") \
            as exc:
        ss.interpolate(p, maxiter=m, **kw)
    return exc.value.result


@needs_compiler
@pytest.mark.parametrize("kw", [{}, {"closed": True}], ids=["open", "closed"])
def test_a_cap_below_the_steps_needed_stops_there(kw):
    # the compiled route stopped at the cap once went on in the general Newton with a fresh budget and
    # reported that run alone (maxiter=3 here: "1 iteration", a history from 1.6e-9, where 4 were taken)
    p = _spiral() if not kw else np.c_[2.0 * np.cos(np.linspace(0, 2 * np.pi, 9)[:-1]),
                                       np.sin(np.linspace(0, 2 * np.pi, 9)[:-1])]
    full = ss.interpolate(p, **kw)
    k = full.iterations
    assert full.converged and full.routes == () and k >= 3
    for m in range(1, k):
        s = _capped(p, m, **kw)
        assert not s.converged and s.iterations == m and s.routes == ()
        # the capped solve is the uncapped one stopped after m steps: the same iterates, the same residuals
        assert s.residual_history == full.residual_history[:m + 1]
        again = ss.interpolate(p, maxiter=m, raise_on_failure=False, **kw)
        assert again.residual_history == s.residual_history and np.array_equal(again.rho, s.rho)
    s = ss.interpolate(p, maxiter=k, **kw)
    assert s.converged and s.iterations == k and np.array_equal(s.rho, full.rho)


@needs_compiler
def test_the_general_newton_goes_on_from_the_compiled_iterate_with_the_steps_left():
    p, kw = _oval(), {"closed": True, "kind": "clothoid"}
    spline, it = fast.interpolate_compiled(p, kw, 1e-12, 50)
    assert spline is None and not it.restart and 0 < it.iterations < 50 and not _stalled(it.history)
    assert len(it.history) == it.iterations + 1 and it.history[-1] <= it.history[0]  # descent only
    k1 = it.iterations
    s = ss.interpolate(p, **kw)
    assert s.converged and s.routes[0] == ("compiled", k1) and s.routes[1][0] == "general"
    _figures_agree(s)
    # the general run is the general Newton from the compiled iterate under the steps left (solved here
    # on its own): the history is the compiled run's, then that run's, which starts where the other ended
    g = solve(build_problem(p, **kw), start=it.u, maxiter=50 - k1)
    assert g.converged and s.iterations == k1 + g.iterations <= 50
    assert s.residual_history == it.history + tuple(g.history)
    assert s.residual_history[k1 + 1] == pytest.approx(s.residual_history[k1], rel=1e-9)  # one iterate, two routes
    # one step short of that: the general run stops at the cap, the steps of both routes counted
    m = s.iterations - 1
    r = _capped(p, m, **kw)
    assert r.iterations == m and r.routes[:2] == (("compiled", k1), ("general", m - k1))
    assert r.residual_history[:m + 2] == s.residual_history[:m + 2]
    # a cap the compiled run takes whole: no general step is left, and none is taken
    r = _capped(p, k1, **kw)
    assert r.iterations == k1 and r.routes == () and r.residual_history == it.history


@needs_compiler
def test_a_compiled_run_that_stalls_on_to_the_cap_does_not_block_the_fallbacks():
    # an ellipse arc whose log-spiral Newton in the engine (which has no stall rule) wanders to the cap
    # with its residual at 2.8e1: by the general Newton's rule it was lost, not short of steps, so
    # kind="auto" still takes its clothoid spans, and every step is reported
    t = np.linspace(0, 4.0, 6)
    p = np.c_[np.cos(t), 0.4 * np.sin(t)]
    _, it = fast.interpolate_compiled(p, {}, 1e-12, 50)
    assert it.iterations == 50 and _stalled(it.history)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(p)
        ref = ss.interpolate(p, kind="clothoid")
    assert s.converged and set(s.families) == {"clothoid"}
    assert np.array_equal(s.kappa, ref.kappa) and np.array_equal(s.theta, ref.theta)
    assert s.routes[0] == ("compiled", 50) and s.routes[1][0] == "general: fresh cap"
    assert s.routes[-1] == ("clothoid: compiled", ref.iterations)
    _figures_agree(s)
    assert s.residual_history[:51] == it.history and s.residual_history[-ref.iterations - 1:] == ref.residual_history


@needs_compiler
def test_the_batch_reports_as_interpolate():
    sets = [_spiral(), 3.0 * _spiral()[::-1] @ np.array([[0.0, 1.0], [-1.0, 0.0]])]
    for m in (2, 50):
        out = ss.interpolate_many(sets, maxiter=m)
        for p, b in zip(sets, out):
            s = ss.interpolate(p, maxiter=m, raise_on_failure=False)
            assert b.converged == s.converged == (m == 50)
            assert b.iterations == s.iterations <= m and b.residual_history == s.residual_history
            assert b.routes == s.routes
    kw = {"closed": True, "kind": "clothoid"}
    for m in (21, 50):
        (b,) = ss.interpolate_many([_oval()], maxiter=m, **kw)
        s = ss.interpolate(_oval(), maxiter=m, raise_on_failure=False, **kw)
        assert b.routes == s.routes and b.iterations == s.iterations and b.residual_history == s.residual_history
        assert b.converged == (m == 50) and len(b.routes) >= 2


@needs_compiler
def test_the_cubic_ends_fallback_counts_the_failed_not_a_knot_solve():
    # a random walk whose merged clothoid ends converge on neither route: the spline is the cubic ends'
    # solve, to the bit, and its figures hold the failed not-a-knot runs before that solve's own
    p = np.cumsum(np.random.default_rng(14).normal(size=(10, 2)), 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(p, kind="clothoid")
        ref = ss.interpolate(p, kind="clothoid", end_tangents="cubic")
    assert s.constraints == ref.constraints and s.constraints[0]["kind"] == "tangent"
    assert np.array_equal(s.kappa, ref.kappa) and np.array_equal(s.theta, ref.theta)
    tail = len(ref.routes) or 1
    assert s.routes[0][0] == "compiled" and all(label.startswith("cubic ends") for label, _ in s.routes[-tail:])
    assert not any(label.startswith("cubic ends") for label, _ in s.routes[:-tail])
    assert s.iterations > ref.iterations and s.residual_history[-len(ref.residual_history):] == ref.residual_history
    _figures_agree(s)
