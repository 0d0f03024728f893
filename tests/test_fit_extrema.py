"""No more curvature extrema than the curve: exact curves sampled, fitted, and the fit's curvature extrema
counted on a dense evaluation of its curvature against the exact curve's (from the curve's own map).  The
cases are ones whose grown fit left a spurious maximum and minimum next to each other (sparse samples of a
superellipse and of an epitrochoid in ``lac:2``: 12 and 20 extrema at 260edf0 for curves of 8 and 12)."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.core.fairness import fairness
from symspiral.core.fit_extrema import extremum_knots
from test_fit_unseen import brute


def count_extrema(kappa: np.ndarray, closed: bool, rel: float = 1e-6) -> int:
    """Sign changes of the differences of sampled curvatures (changes below ``rel`` of the range ignored)."""
    dk = np.diff(kappa)
    sig = np.sign(dk[np.abs(dk) > rel * (kappa.max() - kappa.min())])
    n = int(np.count_nonzero(sig[1:] != sig[:-1]))
    return n + int(closed and sig.size > 1 and sig[0] != sig[-1])


def exact_extrema(f, lo: float, hi: float, closed: bool) -> int:
    """Curvature extrema of the parametric curve f on [lo, hi] by differences of f on a dense grid."""
    u = np.linspace(lo, hi, 40001)[:-1] if closed else np.linspace(lo, hi, 40001)
    h = 1e-5 * (hi - lo)
    d1 = (f(u + h) - f(u - h)) / (2 * h)
    d2 = (f(u + h) - 2 * f(u) + f(u - h)) / (h * h)
    kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    return count_extrema(kap, closed)


def fitted_extrema(spline, closed: bool) -> int:
    s = np.union1d(np.linspace(0, spline.length, 50001), spline.s)
    return count_extrema(np.asarray(spline.curvature(s), float), closed)


def superellipse(e: float, r: float):
    return lambda u: np.c_[r * np.sign(np.cos(u)) * np.abs(np.cos(u)) ** (2 / e),
                           np.sign(np.sin(u)) * np.abs(np.sin(u)) ** (2 / e)]


def epitrochoid(u):
    return np.c_[4 * np.cos(u) - 0.4 * np.cos(4 * u), 4 * np.sin(u) - 0.4 * np.sin(4 * u)]


def warped(m: int) -> np.ndarray:
    """m parameters round the circle, denser and sparser in three waves (a monotone warp)."""
    u = np.linspace(0, 2 * np.pi, m, endpoint=False)
    return u + 0.35 * np.sin(3 * u) / 3


CASES = [  # (curve, parameters, kind, tol relative to the diagonal)
    pytest.param(superellipse(4.5, 2.0), np.linspace(0, 2 * np.pi, 150, endpoint=False), "lac:2", 1e-4,
                 id="superellipse-4.5-lac2"),
    pytest.param(superellipse(4.0, 2.0), np.linspace(0, 2 * np.pi, 150, endpoint=False), "lac:2", 1e-4,
                 id="superellipse-4-lac2"),
    pytest.param(epitrochoid, warped(150), "lac:2", 1e-4, id="epitrochoid-uneven-lac2"),
]


@pytest.mark.parametrize("f, u, kind, rel", CASES)
def test_no_more_extrema_than_the_curve(f, u, kind, rel):
    q = f(u)
    tol = rel * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind=kind, closed=True)
    exact = exact_extrema(f, 0.0, 2 * np.pi, True)
    assert exact in (8, 12)  # (the curves' own: a superellipse's 4 corners and 4 flats, the lobes' 3 each)
    assert fitted_extrema(res.spline, True) <= exact
    assert brute(res.spline, q, True) <= tol * (1 + 1e-6)
    assert res.max_distance <= tol


def test_extremum_knots_names_every_extremum():
    """extremum_knots finds as many extrema as fairness counts, each at a knot of a clothoid spline (κ linear
    on each span) where the knots' curvatures turn."""
    t = np.linspace(0, 3, 15)
    q = np.c_[t, 0.3 * np.sin(2 * t) + 0.02 * np.cos(9 * t)]
    sp = ss.interpolate(q, kind="clothoid")
    at, kap = extremum_knots(sp, False)
    assert len(at) == fitted_extrema(sp, False) == fairness(sp)["extrema"] > 0
    kn = np.asarray(sp.curvature(np.asarray(sp.s)), float)
    d = np.diff(kn)
    turns = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])) + 1  # knots where the knots' curvatures turn
    assert set(turns.tolist()) == set(at.tolist())
    np.testing.assert_allclose(kap, kn[at])


def test_the_pass_keeps_a_fit_as_fair_as_the_curve():
    """An arc of an ellipse (one curvature extremum, at its vertex) fitted in every radius family: the pass
    leaves its one extremum, within tol."""
    u = np.linspace(-1.2, 1.4, 400)
    q = np.c_[3 * np.cos(u), np.sin(u)]
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    for kind in ("lac:-1", "lac:2", "logspiral"):
        res = ss.fit(q, tol, kind=kind)
        assert fitted_extrema(res.spline, False) <= 1
        assert brute(res.spline, q, False) <= tol * (1 + 1e-6)


def bezier_s(seed: int):
    """A cubic Bézier S curve (control points perturbed by ``seed``, as benchmarks/sweep_fit_unseen.py
    makes them) and its parameter range."""
    rng = np.random.default_rng(seed)
    P = np.array([[0, 0], [1.2, 0.1], [-0.2, 0.9], [1, 1]]) * [2.0, 1.0] + rng.uniform(-0.05, 0.05, (4, 2))
    return lambda u: (((1 - u) ** 3)[:, None] * P[0] + (3 * u * (1 - u) ** 2)[:, None] * P[1]
                      + (3 * u ** 2 * (1 - u))[:, None] * P[2] + (u ** 3)[:, None] * P[3])


@pytest.mark.parametrize("scale", [1 - 2.0**-52, 1.0, 1 + 2.0**-52, 1 + 2.0**-51, 1 + 2.0**-50])
def test_a_fair_step_result_gets_the_pass_too(scale):
    """A Bézier S of 150 points in lac:0.5 at 1e-2 of its size: the fair step's result had an extremum next
    to the curve's start that the curve has not (3 against the curve's 2, at 08c130c, at some of these
    scalings of the data by a few ulps); the pass, run on the fair step's knots too, leaves the curve's 2."""
    f = bezier_s(445233328)
    q = f(np.linspace(0, 1, 150)) * scale
    tol = 1e-2 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:0.5")
    exact = exact_extrema(f, 0.0, 1.0, False)
    assert exact == 2  # (an S: one maximum and one minimum of curvature)
    assert fitted_extrema(res.spline, False) <= exact
    assert brute(res.spline, q, False) <= tol * (1 + 1e-6)
    assert res.max_distance <= tol


def _counting(monkeypatch):
    """The pass wrapped so that its interpolants and its full O(m) measures of the distances are counted."""
    import symspiral.core.fit_extrema as X
    import symspiral.core.fit_grow as G

    calls = {"interpolant": 0, "full": 0, "passes": []}
    real = (G._interpolant, G.distances, G._measure, X.drop_extremum_pairs)

    def counted(name, f):
        def wrapped(*a, **k):
            calls[name] += 1
            return f(*a, **k)
        return wrapped

    def drop(q, g, *a, **k):
        before = dict(calls)
        monkeypatch.setattr(G, "_interpolant", counted("interpolant", real[0]))
        monkeypatch.setattr(G, "distances", counted("full", real[1]))
        monkeypatch.setattr(G, "_measure", lambda *a_, **k_: (calls.__setitem__("full", calls["full"] + 1),
                                                               real[2](*a_, **k_))[1])
        try:
            out = real[3](q, g, *a, **k)
        finally:
            monkeypatch.setattr(G, "_interpolant", real[0])
            monkeypatch.setattr(G, "distances", real[1])
            monkeypatch.setattr(G, "_measure", real[2])
        calls["passes"].append((calls["interpolant"] - before["interpolant"], calls["full"] - before["full"],
                                g.extrema - (g.extrema if out is None else out.extrema)))
        return out

    monkeypatch.setattr(X, "drop_extremum_pairs", drop)
    return calls


def test_failed_trials_do_not_measure_every_point(monkeypatch):
    """The sparse superellipse: the pass tries many knot sets and keeps a few; a full measure of the
    distances of all the points is made only for a trial within tol near its changed knots and with fewer
    extrema (at 08c130c every trial made one)."""
    calls = _counting(monkeypatch)
    f = superellipse(4.5, 2.0)
    q = f(np.linspace(0, 2 * np.pi, 150, endpoint=False))
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:2", closed=True)
    assert fitted_extrema(res.spline, True) <= 8
    trials, full, removed = map(sum, zip(*calls["passes"]))
    assert removed >= 2
    assert full <= removed  # (one per kept trial: each removes one extremum or more)
    assert trials >= full + 3  # (trials rejected without one)


def test_the_curves_own_extrema_are_not_tried(monkeypatch):
    """An exact ellipse arc (3 cos t, sin t), t in [0.2, 2π − 0.2], 600 points in lac:2 at 1e-3 of its size:
    its fit has the curve's 3 extrema, two curvature changes of the curve's whole range apart; the pass
    tries no interpolant there (at 08c130c: 24, none kept)."""
    calls = _counting(monkeypatch)
    u = np.linspace(0.2, 2 * np.pi - 0.2, 600)
    q = np.c_[3 * np.cos(u), np.sin(u)]
    tol = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac:2")
    assert fitted_extrema(res.spline, False) == exact_extrema(lambda t: np.c_[3 * np.cos(t), np.sin(t)],
                                                              0.2, 2 * np.pi - 0.2, False) == 3
    assert calls["passes"] and all(p[0] == 0 for p in calls["passes"])


def test_near_distances_are_the_full_measures_own():
    """The distances the pass measures first (the points near the changed knots) are those the full
    measure gives at the same points, so that their largest bounds the full measure's from below."""
    import symspiral.core.fit_grow as G
    from symspiral.core.fit_extrema import _near, near_distances

    for closed in (False, True):
        u = np.linspace(0, 2 * np.pi, 300, endpoint=not closed)
        q = np.c_[2 * np.cos(u), np.sin(u)] + 1e-3 * np.c_[np.sin(7 * u), np.cos(5 * u)]
        idx = np.arange(0, 300, 20) if closed else np.append(np.arange(0, 299, 20), 299)
        keep = np.delete(idx, [4, 9])
        _, state, _ = G._interpolant(q, keep, "lac:2", closed, None, "auto")
        _, _, d = G.distances(state, q, keep, "auto")
        for st in [(4,), (9,), (1,), (len(idx) - 2,)]:
            which = _near(idx, st, len(q), closed)
            assert len(which) > 0 and (closed or (0 not in which and 299 not in which))
            np.testing.assert_allclose(near_distances(state, q, keep, which, "auto"), d[which], rtol=0, atol=1e-13)


def test_knots_as_data_recovers_the_interpolated_points():
    """The knots of an interpolant of a subset of the data name that subset (an open curve and a closed
    one, the closed one's knots starting anywhere)."""
    from symspiral.core.fit_extrema import knots_as_data

    u = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    q = np.c_[2 * np.cos(u), np.sin(u) + 0.2 * np.sin(3 * u)]
    sub = np.array([0, 13, 40, 77, 101, 150, 188])
    sp = ss.interpolate(q[sub], kind="clothoid", closed=True)
    np.testing.assert_array_equal(knots_as_data(q, np.asarray(sp.points), True), sub)
    sp = ss.interpolate(q[np.roll(sub, 3)], kind="clothoid", closed=True)
    np.testing.assert_array_equal(knots_as_data(q, np.asarray(sp.points), True), sub)
    sub = np.array([0, 30, 64, 120, 199])
    sp = ss.interpolate(q[sub], kind="clothoid")
    np.testing.assert_array_equal(knots_as_data(q, np.asarray(sp.points), False), sub)


def test_no_pair_pass_where_the_clothoid_knots_interpolant_is_already_fairer(monkeypatch):
    # a noisy 2,000-point sine in lac:2 (bench_fit_families row 12): the family's own grown fit has 22 extrema,
    # the family's interpolant of the clothoid fit's knots 5, and the fit returns the latter. The pass on the
    # former (24 interpolants, then the fair step again) changed nothing there; it is not run, and the fit is
    # the one it returns with the pass run (each spline's knots, families and distance to the bit)
    import symspiral.core.fit as F
    import symspiral.core.fit_extrema as FE
    from test_fit_heldout import held_out

    rng = np.random.default_rng(12)
    q, closed, _ = held_out(rng, "sine", 2000)
    sig = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    q = q + rng.normal(0, sig, q.shape)
    calls = []
    real = FE.drop_extremum_pairs
    monkeypatch.setattr(FE, "drop_extremum_pairs", lambda *a, **k: calls.append(a[3]) or real(*a, **k))
    res = ss.fit(q, 3 * sig, kind="lac:2", closed=closed)
    assert "lac:2" not in calls
    monkeypatch.setattr(F, "_NO_PAIRS_BEHIND_ROUTE", False)
    ref = ss.fit(q, 3 * sig, kind="lac:2", closed=closed)
    assert "lac:2" in calls  # (the pass ran on the family's own fit there)
    assert np.array_equal(res.spline.points, ref.spline.points) and res.spline.families == ref.spline.families
    assert res.max_distance == ref.max_distance and res.fairness["extrema"] == ref.fairness["extrema"]
