"""A failed solve is not retried under the cubic's end tangents where not-a-knot names them already (a closed
contour's periodic cubic among them); a looping clothoid spline solved again counts both solves; the spline
JSON carries ``routes``."""

import json
import warnings

import numpy as np
import pytest

import symspiral as ss
import symspiral.core.fast as fast
import symspiral.core.solver as solver
from symspiral.core.options import SplineOptions
from symspiral.core.problem import build_problem
from symspiral.errors import ConvergenceError, InputError


def _walk(seed: int, n: int) -> np.ndarray:
    return np.cumsum(np.random.default_rng(seed).normal(size=(n, 2)), axis=0)


def _flat_ellipse(seed: int) -> np.ndarray:
    """Seven points at random angles on an ellipse of axes 20 and 1 (convex, near degenerate)."""
    a = np.sort(np.random.default_rng(seed).uniform(0, 2 * np.pi, 7))
    return np.c_[20 * np.cos(a), np.sin(a)]


def _rows(problem) -> list:
    return [(r.kind.name, tuple(int(c) for c in r.cols), tuple(r.params), r.label) for r in problem.rows]


# a closed contour that fails in the clothoid (Newton stalls) and one that fails in lac:2 (a radius collapses)
FAILING = [(_walk(21, 8), "clothoid"), (_flat_ellipse(23), "lac:2")]


@pytest.mark.parametrize("points, kind", FAILING, ids=["clothoid-walk", "lac2-flat-ellipse"])
def test_a_failed_closed_contour_is_solved_once_and_reported(monkeypatch, points, kind):
    """Counted at the compiled closed solve and at ``interpolate`` (whose retry under the cubic's ends called
    itself and solved the contour a second time): one of each.  The failure reported is the solve's own:
    the same figures as with ``end_tangents="cubic"`` said outright (the same problem, never retried)."""
    calls = {"compiled": 0, "interpolate": 0}
    inner_compiled, inner_interpolate = fast._closed_compiled, solver.interpolate

    def compiled(*args):
        calls["compiled"] += 1
        return inner_compiled(*args)

    def interpolate(*args, **kw):
        calls["interpolate"] += 1
        return inner_interpolate(*args, **kw)

    monkeypatch.setattr(fast, "_closed_compiled", compiled)
    monkeypatch.setattr(solver, "interpolate", interpolate)
    with pytest.raises(ConvergenceError) as exc:
        solver.interpolate(points, closed=True, kind=kind)
    assert calls == {"compiled": 1, "interpolate": 1}, calls
    failed = exc.value.result
    assert not failed.converged and failed.closed
    assert str(exc.value).startswith(f"Newton did not converge after {failed.iterations} iterations: "
                                     f"residual {failed.residual:.3e}")
    if failed.routes:
        assert failed.iterations == sum(k for _, k in failed.routes)
    assert len(failed.residual_history) == failed.iterations + max(1, len(failed.routes))
    with pytest.raises(ConvergenceError) as exc2:
        solver.interpolate(points, closed=True, kind=kind, end_tangents="cubic")
    other = exc2.value.result
    assert (other.iterations, other.residual, other.routes) == (failed.iterations, failed.residual, failed.routes)
    assert np.array_equal(other.rho, failed.rho) and np.array_equal(other.theta, failed.theta)
    back = solver.interpolate(points, closed=True, kind=kind, raise_on_failure=False)
    assert not back.converged and back.iterations == failed.iterations and np.array_equal(back.ds, failed.ds)


def test_ends_are_cubic_where_both_end_conditions_build_one_problem():
    """Where ``SplineOptions.ends_are_cubic`` holds, not-a-knot and the cubic's ends build the same start and
    the same rows (so a retry would solve the same problem); where it does not, the rows differ."""
    open_pts = np.array([[0, 0], [1, 0.2], [2, 0], [3, 0.5], [4, 1.5], [5, 3.0]], float)
    closed_pts = _flat_ellipse(1) * [0.2, 2.0]
    same = [(closed_pts, dict(closed=True, kind="lac:2")), (closed_pts, dict(closed=True, kind="clothoid")),
            (open_pts, dict(formulation="reduced")), (open_pts, dict(lines=[1])),
            (open_pts, dict(point_types=["g2", "g2", "corner", "g2", "g2", "g2"]))]
    for p, kw in same:
        assert SplineOptions.parse(kw).ends_are_cubic, kw
        a, b = build_problem(p, end_tangents="not-a-knot", **kw), build_problem(p, end_tangents="cubic", **kw)
        assert np.array_equal(a.u0, b.u0) and _rows(a) == _rows(b), kw
    for kw in ({}, dict(kind="clothoid"), dict(point_types=["g2"] * 6)):
        assert not SplineOptions.parse(kw).ends_are_cubic, kw
        assert _rows(build_problem(open_pts, **kw)) != _rows(build_problem(open_pts, end_tangents="cubic", **kw))


def test_a_looping_compiled_clothoid_solved_again_counts_both_solves():
    """The compiled clothoid spline of this walk (cubic ends) converges with a looping span; ``interpolate``
    solves it again from the general problem's own start and keeps that spline, whose figures now count the
    compiled run first: the routes, the steps and the residual history of both, against the two solves run
    here one by one."""
    p = _walk(9, 15)
    first, _ = fast.interpolate_compiled(p, {"kind": "clothoid", "end_tangents": "cubic"}, 1e-12, 50)
    assert first is not None and solver._looping_spans(first) > 0
    sol = solver.solve(build_problem(p, kind="clothoid", end_tangents="cubic"), backend="c")
    again = solver.spline_from_solution(sol)
    assert sol.converged and sol.routes == (("general", sol.iterations),)
    assert solver._looping_spans(again) < solver._looping_spans(first)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(p, kind="clothoid", end_tangents="cubic")
    assert s.routes == (("compiled", first.iterations), ("unlooped: own start", sol.iterations))
    assert s.iterations == first.iterations + sol.iterations
    assert s.residual_history == tuple(first.residual_history) + tuple(sol.history)
    assert np.array_equal(s.kappa, again.kappa) and np.array_equal(s.theta, again.theta)


def test_a_looping_clothoid_solved_again_from_the_hairpins_counts_both_solves(monkeypatch):
    """The 60-point walk of test_clothoid_g1 (free ends): its general clothoid spline loops, and the solve from
    the circles' tangents at the hairpins replaces it; the figures are both solves', counted at the entry."""
    seen = []
    inner = solver._unlooped

    def unlooped(points, options, spline, *args):
        again = inner(points, options, spline, *args)
        if again is not None:
            seen.append((spline.iterations, tuple(spline.residual_history), again.iterations,
                         tuple(again.residual_history)))
        return again

    monkeypatch.setattr(solver, "_unlooped", unlooped)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(_walk(5, 60), kind="clothoid", end_tangents="free")
    assert len(seen) == 1, seen
    k0, h0, k1, h1 = seen[0]
    assert s.routes == (("general", k0), ("unlooped: hairpin start", k1))
    assert s.iterations == k0 + k1 and s.residual_history == h0 + h1


def test_routes_round_trip_through_the_spline_json(tmp_path):
    """``routes`` is written as ``[[name, steps], ...]`` and read back; a spline of one run writes none, and a
    file without the field (older ones) reads as one run; malformed entries are refused, naming the field."""
    from symspiral.io import read_spline

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(_walk(9, 15), kind="clothoid", end_tangents="cubic")
    assert len(s.routes) == 2
    d = json.loads(s.to_json())
    assert d["routes"] == [[name, k] for name, k in s.routes]
    back = ss.Spline.from_json(s.to_json())
    assert back.routes == s.routes and back.iterations == s.iterations
    path = tmp_path / "s.json"
    s.to_json(path)
    assert read_spline(str(path)).routes == s.routes
    del d["routes"]
    assert ss.Spline.from_dict(d).routes == ()
    one = ss.interpolate([[0, 0], [1, 0.3], [2, 0.4], [3, 0.2]])
    assert one.routes == () and "routes" not in one.to_dict()
    for bad in ([["compiled", -1]], [["compiled"]], [[3, 4]], "compiled", [["\x1b[2J", 1]], [["x", 1.5]]):
        d["routes"] = bad
        with pytest.raises(InputError, match="route"):
            ss.Spline.from_dict(d)


def test_a_compiled_spline_replaced_from_the_hairpins_gets_the_general_paths_polish():
    """This walk's compiled clothoid spline (not-a-knot ends) loops and the general solve from the hairpins'
    circle tangents replaces it: the result is a general-path spline with merge rows and clothoid spans, so
    the default polish is the double-precision finish (as ``polish="double"``), not the engine's none; its
    routes name both solves and it verifies at 30 digits."""
    p = _walk(42, 15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = ss.interpolate(p, kind="clothoid")
        done = ss.interpolate(p, kind="clothoid", polish="double")
        raw = ss.interpolate(p, kind="clothoid", polish=False)
    assert [name for name, _ in s.routes] == ["compiled", "unlooped: hairpin start"], s.routes
    assert any(c.get("kind") == "merge" for c in s.constraints) and set(s.families) == {"clothoid"}
    assert not np.array_equal(raw.theta, done.theta)  # the finish moves this spline: the check can fail
    for a, b in ((s.theta, done.theta), (s.kappa, done.kappa), (s.ds, done.ds)):
        assert np.array_equal(a, b)
    assert ss.verify(s, dps=30).verified


@pytest.mark.parametrize("seed", [8, 11])
def test_parsed_options_keep_a_looping_closed_contour_closed(seed):
    """A looping spline's re-solve (``_unlooped``) reads the parsed options, not the keywords: given a
    parsed SplineOptions (as the cubic-ends retry passes them) it solved the default open problem and
    returned an open spline with log-spiral spans for a closed clothoid contour."""
    p = np.cumsum(np.random.default_rng(seed).normal(size=(12, 2)), 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = ss.interpolate(p, SplineOptions.parse(dict(kind="clothoid", closed=True)))
        b = ss.interpolate(p, kind="clothoid", closed=True)
    assert a.closed and set(a.families) == {"clothoid"}
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.rho, b.rho) and a.routes == b.routes
