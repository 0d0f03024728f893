"""The fair step's linear programs on scipy's vendored HiGHS object (symspiral/core/lp.py) against
scipy.optimize.linprog: the same optima, the cutting-plane rounds warm on one model, and a fit alike."""

import numpy as np
import pytest
from scipy.optimize import linprog

import symspiral as ss
from symspiral.core import fit_fair as F
from symspiral.core import lp

needs_highs = pytest.mark.skipif(not lp._HIGHS, reason="scipy without its HiGHS bindings: linprog only")


def _program(seed: int, n: int = 10, m: int = 120):
    """A random program feasible at a known point, with free, one-sided and two-sided bounds and two
    equalities."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n))
    A[:, : n // 2] *= rng.random((m, n // 2)) < 0.5  # some sparse columns
    x0 = rng.uniform(-0.5, 0.5, n)
    b = A @ x0 + rng.uniform(0.0, 1.0, m)
    C = rng.normal(size=(2, n))
    bounds = np.column_stack([np.full(n, -1.0), np.full(n, 1.0)])
    bounds[1] = (-np.inf, 1.0)
    bounds[2] = (-1.0, np.inf)
    bounds[3] = (-np.inf, np.inf)
    return rng.normal(size=n), A, b, C, C @ x0, bounds


@needs_highs
@pytest.mark.parametrize("seed", [1, 2])
def test_dual_on_highs_matches_linprog_and_its_primal(seed, monkeypatch):
    c, A, b, C, d, bounds = _program(seed)
    ref = linprog(c, A_ub=A, b_ub=b, A_eq=C, b_eq=d, bounds=bounds, method="highs")
    z = lp.solve_dual(c, A, b, C, d, bounds)
    monkeypatch.setattr(lp, "USE_HIGHS", False)  # the same program through linprog
    z_lin = lp.solve_dual(c, A, b, C, d, bounds)
    assert ref.status == 0 and z is not None and z_lin is not None
    assert np.max(np.abs(z - z_lin)) < 1e-12  # the same model, the same simplex: the same vertex
    assert np.max(A @ z - b) < 1e-7 and np.max(np.abs(C @ z - d)) < 1e-7
    assert np.all(z >= bounds[:, 0] - 1e-9) and np.all(z <= bounds[:, 1] + 1e-9)
    assert abs(c @ z - ref.fun) < 1e-7 * max(1.0, abs(ref.fun))


@needs_highs
def test_rows_added_to_the_solved_program_reach_the_whole_programs_optimum():
    # a cutting-plane loop: half the rows, then the rest added to the model solved (warm), against the
    # whole program solved fresh; and few simplex iterations for the rows added
    c, A, b, C, d, bounds = _program(3, m=200)
    whole = lp.Dual(c, A, b, C, d, bounds)
    z_ref = whole.solve()
    part = lp.Dual(c, A[:100], b[:100], C, d, bounds)
    z_half = part.solve()
    cold = part.iterations
    assert np.max(A[100:] @ z_half - b[100:]) > 1e-6  # the rows left out were violated
    part.add_rows(A[100:], b[100:])
    z = part.solve()
    assert abs(c @ z - c @ z_ref) < 1e-9 * max(1.0, abs(c @ z_ref))
    assert np.max(A @ z - b) < 1e-7 and np.max(np.abs(C @ z - d)) < 1e-7
    assert part.iterations - cold < whole.iterations  # went on from the basis kept


@needs_highs
def test_infeasible_program_gives_none_on_both_paths(monkeypatch):
    c, A, b, C, d, bounds = _program(4)
    bad = np.vstack([A, np.eye(len(c))[:1]])  # x_0 ≤ −2 against x_0 ≥ −1
    assert lp.solve_dual(c, bad, np.append(b, -2.0), C, d, bounds) is None
    assert lp.solve_primal(c, bad, np.append(b, -2.0), C, d, bounds) is None
    monkeypatch.setattr(lp, "USE_HIGHS", False)
    assert lp.solve_dual(c, bad, np.append(b, -2.0), C, d, bounds) is None
    assert lp.solve_primal(c, bad, np.append(b, -2.0), C, d, bounds) is None


@needs_highs
def test_primal_on_highs_matches_linprog(monkeypatch):
    c, A, b, C, d, bounds = _program(5)
    x = lp.solve_primal(c, A, b, C, d, bounds)
    ref = linprog(c, A_ub=A, b_ub=b, A_eq=C, b_eq=d, bounds=bounds, method="highs")
    assert x is not None and abs(c @ x - ref.fun) < 1e-9 * max(1.0, abs(ref.fun))
    assert np.max(A @ x - b) < 1e-7


def test_fit_alike_on_highs_and_through_linprog(monkeypatch):
    # a small noisy fit whose fair step solves its programs either way: the same curve (the fresh
    # programs are the same models; the warm cutting-plane rounds may in general reach another optimal
    # vertex of a degenerate program, not on this case)
    rng = np.random.default_rng(8)
    u = np.linspace(0.3, 2.6, 100)
    q = np.c_[2.5 * np.cos(u), np.sin(u)]
    size = float(np.hypot(*np.ptp(q, axis=0)))
    q = q + rng.normal(0.0, 1e-3 * size, q.shape)
    tol = 3e-3 * size
    programs = []
    solve = lp.Dual.solve
    monkeypatch.setattr(lp.Dual, "solve", lambda self: programs.append(1) or solve(self))
    a = ss.fit(q, tol)
    n_programs = len(programs)
    monkeypatch.setattr(lp, "USE_HIGHS", False)
    b = ss.fit(q, tol)
    assert n_programs > 0  # the fair step ran its programs
    assert a.n_spans == b.n_spans and a.fairness["extrema"] == b.fairness["extrema"]
    assert a.max_distance <= tol and b.max_distance <= tol
    s = np.linspace(0.0, 1.0, 200)
    assert np.max(np.abs(a.spline.position(s * a.spline.length) - b.spline.position(s * b.spline.length))) < 1e-9 * size


@pytest.mark.parametrize("families", [None, ("lac:2",) * 6])
def test_closure_from_the_kept_chain_is_the_chain_computed_again(families):
    # a closed contour's closure residuals come from the chain its _Geom computed: the same numbers as
    # a chain from the same start computed again (the end left open), and the held residuals alone
    # (rows=False) those of the full constraints
    rng = np.random.default_rng(9)
    kap, L = rng.uniform(0.8, 1.4, 7), rng.uniform(0.8, 1.2, 6)
    g = F._Geom(kap, L, 0.3, [0.2, -0.1], True, families=families)
    res, P = g.closure()
    theta, P2 = F.chain(kap, L, 0.3, [0.2, -0.1], g.families)
    assert np.array_equal(P, P2) and not np.allclose(P[-1], P[0])  # the open end, not the closed one
    w = 2 * np.pi * round((theta[-1] - theta[0]) / (2 * np.pi))
    assert np.array_equal(res, [P2[-1, 0] - P2[0, 0], P2[-1, 1] - P2[0, 1], theta[-1] - theta[0] - w, kap[-1] - kap[0]])
    assert np.array_equal(F._held(g, rows=False)[0], F._held(g)[0])
    g.closure()[1][-1] = 0.0  # a caller's change to the returned chain leaves the kept one alone
    assert np.array_equal(g.closure()[1], P2)


def test_held_residuals_alone_are_those_of_the_full_constraints():
    rng = np.random.default_rng(10)
    kap, L = rng.uniform(0.8, 1.4, 7), rng.uniform(0.8, 1.2, 6)
    hold = F.Hold(start_angle=0.3, end_angle=2.0, start_kappa=1.0, end_kappa=1.1, start_point=np.zeros(2),
                  end_point=np.array([1.0, 2.0]))
    g = F._Geom(kap, L, 0.3, [0.0, 0.0], False, hold=hold)
    res, C = F._held(g)
    assert len(res) == 5 and C.shape == (5, len(L) + 5)
    assert np.array_equal(F._held(g, rows=False)[0], res) and F._held(g, rows=False)[1] is None


@needs_highs
def test_bindings_that_fail_their_first_program_give_way_to_linprog(monkeypatch):
    # a changed private interface (here: the model refused) is found on first use, not inside a fit
    def refused(*a, **k):
        raise TypeError("passModel(): incompatible function arguments")

    monkeypatch.setattr(lp, "_HIGHS", True)
    monkeypatch.setattr(lp, "_CHECKED", [False])
    monkeypatch.setattr(lp, "_pass", refused)
    assert not lp.have_highs()
    c, A, b, C, d, bounds = _program(11)
    ref = linprog(c, A_ub=A, b_ub=b, A_eq=C, b_eq=d, bounds=bounds, method="highs")
    z = lp.solve_dual(c, A, b, C, d, bounds)  # through linprog now
    assert z is not None and abs(c @ z - ref.fun) < 1e-7 * max(1.0, abs(ref.fun))


@needs_highs
def test_program_highs_refuses_gets_linprogs_answer_not_an_error(monkeypatch):
    # a column no residual depends on, scaled by the fair step's floor (1e-300), puts 1e300 in the
    # pattern's and the closure's rows: HiGHS refuses such a model (past its large_matrix_value); the direct
    # path gives what linprog gives there (its model error: None), not a ValueError that ended the fair step
    # and dropped the fairest curve it had found (seed 31's 202-point superellipse: 24 extrema, not 8)
    c, A, b, C, d, bounds = _program(12)
    A = np.vstack([A, np.eye(len(c))[2] * 1e300])
    b = np.append(b, 1.0)
    direct = [lp.solve_dual(c, A, b, C, d, bounds), lp.solve_primal(c, A, b, C, d, bounds)]
    warm = lp.Dual(c, A[:-1], b[:-1], C, d, bounds)
    assert warm.solve() is not None
    warm.add_rows(A[-1:], b[-1:])  # the same row added to a program solved
    direct.append(warm.solve())
    monkeypatch.setattr(lp, "USE_HIGHS", False)
    through = [lp.solve_dual(c, A, b, C, d, bounds), lp.solve_primal(c, A, b, C, d, bounds)]
    assert through == [None, None] and direct == [None, None, None]


def test_columns_of_rows_are_the_nonzeros_row_by_row():
    # the CSC of the matrix whose columns are R's rows, from one pass over R: the same arrays as the nonzeros
    # taken by np.nonzero (row by row), on random sparse rows with empty rows, signed zeros and no rows
    from symspiral.core.lp import _columns_of_rows

    rng = np.random.default_rng(12)
    for shape in ((0, 5), (1, 1), (7, 3), (300, 41)):
        R = rng.normal(size=shape)
        R[rng.random(shape) < 0.6] = 0.0
        if shape[0] > 3:
            R[2] = 0.0
            R[3, ::2] = -0.0
        starts, cols, vals = _columns_of_rows(R, 11)
        nz = R != 0.0
        assert np.array_equal(cols, np.nonzero(nz)[1]) and cols.dtype == np.int32
        assert np.array_equal(vals, R[nz])
        assert np.array_equal(starts, 11 + np.concatenate([[0], np.cumsum(nz.sum(axis=1))[:-1]]) if len(R) else starts)
        dense = np.zeros((shape[1], shape[0]))  # columns rebuilt from the CSC: R's transpose
        bounds = np.append(starts - 11, len(vals)) if len(R) else np.zeros(1, int)
        for j in range(len(R)):
            dense[cols[bounds[j]:bounds[j + 1]], j] = vals[bounds[j]:bounds[j + 1]]
        assert np.array_equal(dense, R.T)
