"""Held solves (given or cubic end tangents, closed contours) end with every row at its own rounding level.

Newton's stopping rule is global (max_i |f_i| <= max(tol, 16 eps max_i T_i)); the verdict is per row
(|f_i| <= 4 u T_i).  Independent truth: :func:`symspiral.verify`, which evaluates the stored doubles'
rows in mpmath.  Before the finish ran on held solves, 5 of the 39 perturbed Kuroda Fig. 3 sets below
failed it (a tangent row left at 6 to 9 u T_i by Newton's last quadratic step), as did the 1,000-point
20-turn spiral with cubic ends (a tangent row at 886 u T_i) and the 100-point closed ellipse (72 u T_i).
"""

from __future__ import annotations

import json
import pathlib
import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.core.solver import finish_needed, rounding_ratio
from symspiral.errors import ConvergenceError, InputError

DATA = pathlib.Path(__file__).resolve().parents[1] / "paper_figures" / "data"


def _fig3():
    return np.array(json.loads((DATA / "kuroda_fig3.json").read_text())["points"], float)


def _perturbed_fig3(seed):
    return _fig3() + np.random.default_rng(seed).normal(0.0, 0.3, (8, 2))


def _spiral_20_turns(n):
    a = np.linspace(0.0, 40 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]


@pytest.mark.parametrize("seed", range(39))
def test_perturbed_fig3_with_cubic_ends_verifies(seed):
    """Kuroda Fig. 3 with normal(0, 0.3) noise, the paper's cubic end tangents, kind="auto" (log
    spirals, clothoid spans where the data inflect: both the compiled and the general path)."""
    sp = ss.interpolate(_perturbed_fig3(seed), end_tangents="cubic")
    rep = ss.verify(sp)
    assert rep.verified, rep.message


@pytest.mark.parametrize("seed", [0, 1, 5, 6, 21])
def test_perturbed_fig3_with_given_ends_verifies(seed):
    """The sets that failed, with their cubic's end tangents given as numbers (the END_GIVEN route)."""
    P = _perturbed_fig3(seed)
    th = ss.cubic_interpolant(P).tangent_angles()
    sp = ss.interpolate(P, end_tangents=(float(th[0]), float(th[-1])))
    rep = ss.verify(sp)
    assert rep.verified, rep.message


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_1000_point_spiral_with_cubic_ends_verifies(backend):
    sp = ss.interpolate(_spiral_20_turns(1000), end_tangents="cubic", backend=backend)
    rep = ss.verify(sp)
    assert rep.verified, rep.message


@pytest.mark.parametrize("kind", ["logspiral", "clothoid"])
def test_closed_ellipse_verifies(kind):
    a = 2 * np.pi * np.arange(100) / 100
    sp = ss.interpolate(np.c_[3 * np.cos(a), 2 * np.sin(a)], closed=True, kind=kind)
    rep = ss.verify(sp)
    assert rep.verified, rep.message


def test_rounding_ratio_against_the_verdict(monkeypatch):
    """The double rows' ratio max |f_i| / (u T_i) is the verdict's backward error up to the rows' own
    rounding: both above the bound on an unfinished iterate, both at rounding level after the finish."""
    import symspiral.numeric.newton as nw
    from symspiral.core.problem import build_problem
    from symspiral.core.solver import _finished
    from symspiral.numeric.newton import SparseStep, newton

    P = _perturbed_fig3(0)
    problem = build_problem(P, end_tangents="cubic", kind="logspiral")
    system = problem.system("numpy")

    def run():
        return newton(system.evaluate, problem.u0.copy(), tol=1e-12, solver=SparseStep(system.column_scale()),
                      sign_locked=system.sign_locked())

    own = run()  # Newton's own per-row finish (numeric.newton.FINISH_LEVEL) already reaches the level
    f, J = system.evaluate(own.x)
    assert rounding_ratio(system, f, J, own.x) <= 2
    monkeypatch.setattr(nw, "FINISH_LEVEL", np.inf)  # the iterate of the global stopping rule alone
    res = run()
    assert res.converged
    f, J = system.evaluate(res.x)
    q = rounding_ratio(system, f, J, res.x)
    x = _finished(system, res.x, res.history)
    f2, J2 = system.evaluate(x)
    q2 = rounding_ratio(system, f2, J2, x)
    assert q > 4 and q2 <= 2, (q, q2)
    from symspiral.core.solver import Solution, spline_from_solution

    def verdict(u):
        sol = Solution(problem, u, True, res.iterations, res.residual, res.history, "", list(problem.rows))
        return ss.verify(spline_from_solution(sol))

    before, after = verdict(res.x), verdict(x)
    assert not before.verified and before.backward_error == pytest.approx(q, rel=0.3)
    assert after.verified and after.backward_error <= 3


def test_finish_needed_reads_the_contraction():
    assert finish_needed([1.0]) and finish_needed([1e-3, 1e-9])
    assert finish_needed([6.7e-5, 2.9e-8, 5.2e-15])  # quadratic, but the next step still moves 5e-15
    assert not finish_needed([1e-4, 1e-10, 1e-22])  # r1^3 / r0^2 = 1e-22: final
    assert finish_needed([1e-4, 1e-10, 1e-12])  # a damped last step (no thousandfold cut)


def test_auto_random_walk_start_is_finite():
    """kind="auto" on random walks: a curvature knot shared by a clothoid span and a log-spiral span kept
    the clothoid fit's curvature of the other sign, so the log spiral's radius passed through zero and
    the start's rows were not finite (32 of 40 walks of 100 points); the 10,000-point walk ended in
    "residual nan" at 0 iterations."""
    from symspiral.core.problem import build_problem

    for s in range(10):
        p = np.cumsum(np.random.default_rng(s).normal(size=(100, 2)), 0)
        pr = build_problem(p, kind="auto")
        f, _ = pr.system("numpy").evaluate(pr.u0)
        assert np.isfinite(f).all(), s
    p = np.cumsum(np.random.default_rng(1).normal(size=(30, 2)), 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sp = ss.interpolate(p, kind="auto")
        except (ConvergenceError, InputError) as exc:  # a named failure, not a NaN start
            assert "nan" not in str(exc)
        else:
            assert ss.verify(sp).verified


def test_a_walk_that_does_not_converge_names_its_hairpins():
    """A 60-point random walk (seed 1: turns of 176° to 179° at six points) with kind="clothoid" has no
    converging solve on any route; the error says where the data turn back (the turns measured here
    independently, from the chords' headings)."""
    p = np.cumsum(np.random.default_rng(1).normal(size=(60, 2)), 0)
    h = np.unwrap(np.arctan2(*np.diff(p, axis=0)[:, ::-1].T))
    turn = np.degrees(np.abs(np.diff(h)))
    turn = np.minimum(turn % 360, 360 - turn % 360)
    first = int(np.flatnonzero(turn > 170)[0]) + 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ConvergenceError, match=rf"turn back by more than 170° at {int((turn > 170).sum())} "
                                                   rf"point\(s\) \(the first: point {first}\)"):
            ss.interpolate(p, kind="clothoid")
