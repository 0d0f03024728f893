"""fit and interpolate in the log-aesthetic families on exact data their interpolants once failed on
(benchmarks/sweep_fit_unseen.py found both): samples of the limaçon r = 1 + cos(t)/2, whose curvature
touches zero at t = π, and a sparse subset of a log spiral whose cubic end tangent no ``lac:-1`` spline
meets.  Distances are checked by brute force against dense samples of the fitted curve; the failing
interpolant's work is counted in Newton runs, not timed."""

import numpy as np
import pytest

import symspiral as ss
import symspiral.core.solver as S
from symspiral.errors import ConvergenceError
from test_fit_unseen import brute


def limacon(m: int) -> np.ndarray:
    """m points of r = 1 + cos(t)/2, evenly spaced in t from t = 0: the curvature is zero at t = π
    (a = 2b), a data point when m is even."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    return (1 + 0.5 * np.cos(t))[:, None] * np.c_[np.cos(t), np.sin(t)]


def spiral_points(u: np.ndarray, b: float = 0.03) -> np.ndarray:
    return np.exp(b * u)[:, None] * np.c_[np.cos(u), np.sin(u)]


# nine points of the log spiral r = exp(0.03 u) on 1.5 turns: the first span turns by 147°, then 7 points
# 29° apart, then a span of 205° to the end (a growth's first subset of unevenly spaced samples)
NINE_U = np.r_[0.0, 2.5695 + 0.5064 * np.arange(7), 3 * np.pi]


def _clothoid_curvature_at_pi(q):
    """The curvature of the periodic clothoid interpolant of q at its knot nearest t = π."""
    sp = ss.interpolate(q, kind="clothoid", closed=True)
    return float(sp.kappa[len(q) // 2])


@pytest.mark.parametrize("kind", ["lac:-1", "lac:0.5"])
def test_limacon_flat_point_is_fitted_within_tol(kind):
    """The growth's subsets of the limaçon all hold the flat point t = π as a knot, where the G2
    interpolant overshoots to a curvature of the other sign (measured on the clothoid interpolant: no
    radius span takes it); the fit once ended in ConvergenceError at 8 spans.  A clothoid span at the flat
    point, as at an inflection, interpolates them: within tol by brute force."""
    q = limacon(150)
    assert _clothoid_curvature_at_pi(q[::15]) < 0  # the reason, measured: 10 knots, one of them at π
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind=kind, closed=True)
    assert res.max_distance <= tol
    assert brute(res.spline, q, True) <= 1.001 * tol
    fams = set(res.spline.families)
    assert kind in fams  # the family's own spans, a clothoid at most where it cannot go
    assert sum(f == "clothoid" for f in res.spline.families) <= 4


def test_limacon_fit_at_the_sweeps_size():
    """2,000 points at tol 1e-5 of the diagonal in lac:-1 (the sweep's failing case, seed 1)."""
    q = limacon(2000)
    tol = 1e-5 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:-1", closed=True)
    assert brute(res.spline, q, True, per_point=20) <= 1.001 * tol


def _count_newton_runs(fn):
    runs, orig = [], S._newton_on

    def counted(*a, **k):
        r = orig(*a, **k)
        runs.append(int(r.iterations))
        return r

    S._newton_on = counted
    try:
        try:
            out = fn()
        except ConvergenceError as exc:
            out = exc
    finally:
        S._newton_on = orig
    return out, runs


def test_unreachable_end_tangent_fails_in_few_newton_runs():
    """The nine points' cubic end tangents: on the way there from the free-ended spline the last knot's
    curvature falls to zero (at about 0.27 of the way), so no ``lac:-1`` spline with those tangents lies
    on that path.  The continuation once took 7 rounds of 1 to 64 steps from the start (about 40 Newton
    runs, 2,000 evaluations, 2 s) and again under the cubic's ends, the same problem; now two short
    probe steps say so, and the error names the knot."""
    p = spiral_points(NINE_U)
    out, runs = _count_newton_runs(lambda: ss.interpolate(p, kind="lac:-1"))
    assert isinstance(out, ConvergenceError)
    assert "out of reach" in str(out) and "knot 8 straightens" in str(out)
    assert len(runs) <= 6 and sum(runs) <= 60, runs
    # the free-ended spline exists (the growth's next try), and its end curvature is of the spiral's sign
    free = ss.interpolate(p, kind="lac:-1", end_tangents="free")
    assert np.all(np.asarray(free.rho) > 0)


@pytest.mark.parametrize("turn", [-0.05, 0.1, 0.3])
def test_reachable_pins_still_met_by_continuation(turn):
    """The continuation still meets pins that are reachable: the free spline's last tangent turned by
    ``turn`` (short of the straightening the nine points' cubic tangent needs, or the other way), each met
    (the old schedule of 1-64 steps from the start met the same three), radii positive."""
    p = spiral_points(NINE_U)
    free = ss.interpolate(p, kind="lac:-1", end_tangents="free")
    a0, a1 = float(free.theta[0]), float(free.theta[-1])
    prob = ss.build_problem(p, kind="lac:-1", end_tangents=(a0, a1 + turn))
    sol = S._continuation(prob, S.resolve_backend("auto"), 1e-12, 50)
    assert not isinstance(sol, str) and sol is not None and sol.converged
    sp = S.spline_from_solution(sol)
    assert abs(sp.theta[-1] - (a1 + turn)) < 1e-9 and abs(sp.theta[0] - a0) < 1e-9
    assert np.all(np.asarray(sp.rho) > 0)


def test_log_spiral_uneven_samples_fit_in_lac():
    """Exact samples of the log spiral in runs 8x sparser and denser (the growth's first subset is the
    nine points above, whose interpolant fails): within tol in lac:-1 by brute force."""
    lo = np.linspace(0, 2.5695, 12, endpoint=False)
    hi = np.linspace(2.5695, 5.6012, 200, endpoint=False)
    end = np.linspace(5.6012, 3 * np.pi, 16)
    q = spiral_points(np.r_[lo, hi, end])
    tol = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:-1")
    assert brute(res.spline, q, False) <= 1.001 * tol


def _limacon_offset(m: int) -> np.ndarray:
    """m points of r = 1 + cos(t)/2 from t = 0.1: the flat point t = π falls between two samples."""
    t = 0.1 + np.linspace(0, 2 * np.pi, m, endpoint=False)
    return (1 + 0.5 * np.cos(t))[:, None] * np.c_[np.cos(t), np.sin(t)]



def _inflections(m: int = 200_001) -> int:
    """Sign changes of the epitrochoid's curvature (its exact parametrisation, central differences)."""
    t = np.linspace(0, 2 * np.pi, m)
    h = 1e-5
    d1 = (_epi(t + h) - _epi(t - h)) / (2 * h)
    d2 = (_epi(t + h) - 2 * _epi(t) + _epi(t - h)) / h**2
    k = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return int(np.count_nonzero(np.diff(np.sign(k)) != 0))


def _epi(t):
    return np.c_[4 * np.cos(t) - 0.5 * np.cos(4 * t), 4 * np.sin(t) - 0.5 * np.sin(4 * t)]


def test_mixed_fallback_not_where_density_helps_limacon():
    """The flat point between samples: a denser subset of the family's own spans interpolates where one
    failed (the fit of 29 lac:-1 spans, within tol): no clothoid span is taken there."""
    q = _limacon_offset(150)
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:-1", closed=True)
    assert brute(res.spline, q, True) <= 1.001 * tol
    assert "clothoid" not in res.spline.families


def test_mixed_fallback_not_where_density_helps_epitrochoid():
    """4 e^{it} - e^{4it}/2 in lac:-1: clothoid spans at its inflections only (one each), as the
    family's growth gives when a failing 32-knot subset is made denser (64 knots interpolate)."""
    q = _epi(np.linspace(0, 2 * np.pi, 600, endpoint=False))
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:-1", closed=True)
    assert brute(res.spline, q, True) <= 1.001 * tol
    n_infl = _inflections()
    assert n_infl == 6
    assert sum(f == "clothoid" for f in res.spline.families) <= n_infl


# 11 points of the Archimedean spiral r = t and end tangents the logspiral spline meets by continuation,
# its first radius falling from 12 to 0.51 on the way (convexly: a line through two early values meets
# zero at λ ≈ 0.27, which said "out of reach" though the spline exists)
ARCH_T = np.array([1.6145, 1.8663, 4.686, 4.8758, 4.9809, 5.4628, 6.2592, 6.8368, 7.6705, 8.1528, 8.6563])
ARCH_ENDS = (2.5071, 10.9984)


def test_shrinking_radius_is_not_out_of_reach():
    p = np.c_[ARCH_T * np.cos(ARCH_T), ARCH_T * np.sin(ARCH_T)]
    sp = ss.interpolate(p, kind="logspiral", end_tangents=ARCH_ENDS)
    assert abs(sp.theta[0] - ARCH_ENDS[0]) < 1e-9 and abs(sp.theta[-1] - ARCH_ENDS[1]) < 1e-9
    rho = np.asarray(sp.rho, float)
    assert np.all(np.isfinite(rho)) and np.all(rho > 0)
    assert ss.verify(sp).converged  # the equations met at 50 digits (an independent check of the spline)


def test_out_of_reach_names_the_point_at_a_double_knot():
    """A double knot at point 2 adds a radius before point 8's: the message still names point 8 (the
    nine points' last), not radius index 9, which is no point of the spline."""
    p = spiral_points(NINE_U)
    with pytest.raises(ConvergenceError, match="out of reach") as exc:
        ss.interpolate(p, kind="lac:-1", multiplicity=[1, 1, 2, 1, 1, 1, 1, 1, 1])
    assert "knot 8 straightens" in str(exc.value)


def test_large_data_keep_the_reduced_sets_mixed_fallback():
    """Over fit_grow._LARGE points the knots grow on a reduced set first; where that growth took the mixed
    fallback (the limaçon's flat point), the full set's growth starts from its knots with clothoid spans
    again, not from the family's own interpolant (which fails there at every density: 528 spans, 6 extrema,
    on the full set's 24,000 points, against 29 spans on 2,000 points of the same curve at the same tol)."""
    from symspiral.core import fit_grow as G

    m = G._LARGE + 4000
    q = limacon(m)
    tol = 1e-5 * float(np.hypot(*np.ptp(q, axis=0)))
    small = ss.fit(limacon(2000), tol, kind="lac:-1", closed=True)
    res = ss.fit(q, tol, kind="lac:-1", closed=True)
    assert brute(res.spline, q, True, per_point=4) <= 1.001 * tol
    assert res.n_spans <= 2 * small.n_spans
    assert res.fairness["extrema"] <= small.fairness["extrema"]
