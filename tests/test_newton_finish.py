"""Newton's finish: rows above their own rounding level after the global stopping rule.

The truth is :func:`symspiral.verify` at 30 digits (its row-by-row bound |f_i| <= 4 u T_i), and the
iteration with the finish switched off (``FINISH_LEVEL = inf``: the stopping rule without it) for
what must not change.  The data are log-spiral arcs r = exp(t/4) sampled at t = 4 (i / (n - 1))^p.
"""

from __future__ import annotations

import numpy as np
import pytest

import symspiral as ss
import symspiral.numeric.newton as nw
from symspiral.core.problem import build_problem
from symspiral.core.system import System
from symspiral.numeric.newton import SparseStep, newton


def _arc(n: int, power: float, offset: float = 0.0) -> np.ndarray:
    t = 4.0 * (np.arange(n) / (n - 1)) ** power
    r = np.exp(0.25 * t)
    return np.c_[r * np.cos(t) + offset, r * np.sin(t) + offset]


def _ratio(res_x, system) -> float:
    """max_i |f_i| / (eps (|J| |x|)_i): the finish's own measure."""
    f, J = system.evaluate(res_x)
    return float(np.max(np.abs(f) / (np.finfo(float).eps * (abs(J) @ np.abs(res_x)))))


def test_reduced_formulation_verifies_after_the_finish(monkeypatch):
    """20 points, the reduced formulation (no finish after it in the solver): without the finish the
    global floor leaves the end tangent's row at 9 u T, over verify's bound; with it, under the bound."""
    p = _arc(20, 1.5)
    s = ss.interpolate(p, kind="logspiral", formulation="reduced")
    v = ss.verify(s, dps=30)
    assert v.verified and v.backward_error <= 4.0, v.message
    monkeypatch.setattr(nw, "FINISH_LEVEL", np.inf)
    s0 = ss.interpolate(p, kind="logspiral", formulation="reduced")
    v0 = ss.verify(s0, dps=30)
    assert not v0.verified and v0.backward_error > 4.0  # the defect the finish removes
    # the finish's steps are not Newton's figures: iterations and history are the converged iterate's
    assert s.iterations == s0.iterations and s.residual_history == s0.residual_history


def _single(problem):
    system = problem.system("numpy")
    return newton(system.evaluate, problem.u0.copy(), solver=SparseStep(system.column_scale()),
                  sign_locked=system.sign_locked()), system


@pytest.mark.parametrize("n,power", [(10, 1.0), (14, 2.0)])
def test_at_rounding_no_step(monkeypatch, n, power):
    """Iterates whose rows are already under the level take no finish step: the same bits as without it."""
    problem = build_problem(_arc(n, power), kind="logspiral")
    res, system = _single(problem)
    assert res.converged and _ratio(res.x, system) <= nw.FINISH_LEVEL
    monkeypatch.setattr(nw, "FINISH_LEVEL", np.inf)
    res0, _ = _single(problem)
    assert np.array_equal(res.x, res0.x) and res.history == res0.history


def test_finish_reaches_the_rows_rounding(monkeypatch):
    """A full-formulation iterate the global floor leaves above its rows' level: the finish brings every
    row under it, and lowers verify's measure of the same iterate."""
    problem = build_problem(_arc(20, 1.5), kind="logspiral")
    res, system = _single(problem)
    monkeypatch.setattr(nw, "FINISH_LEVEL", np.inf)
    res0, _ = _single(problem)
    assert _ratio(res0.x, system) > 2.0  # above the level before the finish (the case is not vacuous)
    assert _ratio(res.x, system) <= 2.0
    assert res.iterations == res0.iterations and res.residual == res0.residual


def test_blocks_finish_as_single_systems():
    """A stacked batch finishes block by block: each block's bits are those of its system alone (one of
    them takes finish steps, the other none)."""
    problems = [build_problem(_arc(20, 1.5), kind="logspiral"), build_problem(_arc(10, 1.0), kind="logspiral")]
    stack = System.stacked([p.block() for p in problems], "numpy")
    u0 = np.concatenate([p.u0 for p in problems])
    res = newton(stack.evaluate, u0, solver=SparseStep(stack.column_scale()), sign_locked=stack.sign_locked(),
                 blocks=(stack.block_of_rows, stack.block_of_cols, len(problems)))
    assert bool(np.all(res.converged))
    for k, p in enumerate(problems):
        alone, _ = _single(p)
        assert np.array_equal(res.x[stack.u_off[k]:stack.u_off[k + 1]], alone.x)
        assert [float(h) for h in res.history[k]] == [float(h) for h in alone.history]
