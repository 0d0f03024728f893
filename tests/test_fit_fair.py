"""Curvature extrema removed within tol (symspiral.core.fit_fair): the linearised distances against
finite differences of the exact clothoid chain, the pattern hierarchies, noisy held-out fits at 3σ with
no more extrema than the exact curve (distances checked by brute force), and the error for tol below
the noise."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.core import fit_fair as F
from symspiral.core.fit_points import _evaluate, _make_state
from test_fit_heldout import brute_distance, noisy_held_out


def _points(kap, L, th0, p0, k, x):
    th, P = F.chain(kap, L, th0, p0)
    st = _make_state(("clothoid",) * len(L), kap, L, th, P, False)
    return _evaluate(st, st.u, k, x / L[k])["p"], th, P


def test_sensitivity_rows_match_finite_differences():
    rng = np.random.default_rng(5)
    n = 7
    kap, L = rng.uniform(-1.5, 2.0, n + 1), rng.uniform(0.2, 1.0, n)
    th0, p0 = 0.4, np.array([0.3, -0.2])
    k = rng.integers(0, n, 60)
    x = rng.uniform(0, 1, 60) * L[k]
    c, th, P = _points(kap, L, th0, p0, k, x)
    e = rng.normal(size=(60, 2))
    e /= np.hypot(*e.T)[:, None]
    J = F.sensitivity_rows(kap, L, th, P, k, x, c, e)
    h = 1e-6
    for col in range(n + 5):
        dx = np.zeros(n + 5)
        dx[col] = h
        eps = dx[3]  # the scale: lengths times 1 + ε, curvatures over it (the points' arclengths too)
        c2, _, _ = _points((kap + dx[4:]) / (1 + eps), L * (1 + eps), th0 + dx[2], p0 + dx[:2], k, x * (1 + eps))
        fd = np.einsum("mc,mc->m", e, c2 - c) / h
        assert np.allclose(J[:, col], fd, atol=2e-5 * max(1.0, np.abs(fd).max())), col


def test_chain_heading_is_the_integral_of_the_curvature():
    kap, L = np.array([0.0, 1.0, -0.5, 0.25]), np.array([1.0, 0.5, 2.0])
    th, P = F.chain(kap, L, 0.1, [0.0, 0.0])
    assert np.allclose(np.diff(th), L * 0.5 * (kap[:-1] + kap[1:]))
    # an arc of curvature 2 and length π/4: a quarter of the circle of radius 1/2 about (0, 1/2)
    th, P = F.chain(np.array([2.0, 2.0]), np.array([np.pi / 4]), 0.0, [0.0, 0.0])
    assert np.allclose(P[-1], [0.5, 0.5]) and np.isclose(th[-1], np.pi / 2)


@pytest.mark.parametrize("closed", [False, True])
def test_pattern_hierarchies_have_fewer_extrema_each(closed):
    rng = np.random.default_rng(9)
    n = 40
    s = np.linspace(0, 2 * np.pi, n + 1)
    kap = np.cos(2 * s) + 0.05 * rng.normal(size=n + 1)
    if closed:
        kap[-1] = kap[0]
    L = np.full(n, 2 * np.pi / n)
    floor = 4 if closed else 0
    for pats in (F.patterns(kap, L, closed, floor), F.persistence_patterns(np.diff(kap), closed, floor)):
        counts = [c for _, c in pats]
        assert counts == sorted(counts, reverse=True) and len(set(counts)) == len(counts)
        assert counts[-1] >= floor
        for sig, c in pats:  # each count is the sign changes of its pattern
            ch = int(np.count_nonzero(sig[1:] != sig[:-1])) + (int(sig[0] != sig[-1]) if closed else 0)
            assert ch == c
        own = np.sign(np.diff(kap))
        assert np.array_equal(pats[0][0], own)
    # the smoothed hierarchy reaches the extrema of cos 2s itself: 3 inside (0, 2π), 4 round the circle
    assert (4 if closed else 3) in [c for _, c in F.patterns(kap, L, closed, floor)]


@pytest.mark.parametrize("seed,family,m,rel", [(38, "logspiral", 600, 1e-3), (32, "superellipse", 450, 1e-4),
                                               (33, "sine", 600, 1e-3), (34, "ellipse", 700, 1e-3)])
def test_noisy_fit_at_three_sigma_has_no_more_extrema_than_the_exact_curve(seed, family, m, rel):
    q, closed, ext, tol = noisy_held_out(seed, family, m, rel)
    res = ss.fit(q, tol, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag
    assert res.fairness["extrema"] <= ext, (res.fairness["extrema"], ext)
    assert res.fairness["max_jump"] < 1e-6 * max(1.0, float(np.max(np.abs(res.spline.curvature(res.spline.s)))))
    assert not res.spline.warnings
    # no knot the curve does not need (inside an arc, or on a clothoid's line of curvature): the fair step's
    # programs leave such knots (σ Δκ ≥ 0 met with equality), and it removes them (3 of these 4 fits had 1-2)
    sp = res.spline
    assert not F._redundant(F._Geom(sp.kappa, sp.ds, 0.0, np.zeros(2), False, families=sp.families)).any()


def test_fair_step_keeps_the_data_within_tol_and_lowers_the_extrema():
    # the step on its own: from the grown clothoid fit (more extrema) to a fairer one, distances measured
    from symspiral.core import fit_grow as G
    from symspiral.core.problem import Frame

    q, closed, ext, tol = noisy_held_out(41, "logspiral", 600, 1e-3)
    frame = Frame.of(q)
    qf = frame.to_frame(q)
    tol_f = tol / frame.scale
    z = G.smooth(qf, 0.95 * tol_f, closed)
    g = G.grow(qf, z, tol_f, "clothoid", closed, None, "numpy")
    g = G.prune(qf, z, g, tol_f, "clothoid", closed, None, "numpy")
    before = F.patterns(g.state.curvature(), g.state.L(), closed, 0)[0][1]
    out = F.fair_extrema(g.state, g.spans, g.t, qf, tol_f, "numpy")
    if before == 0:
        assert out is None
        return
    assert out is not None
    state, spans, t, d = out
    assert d.max() <= tol_f
    after = F.patterns(state.curvature(), state.L(), closed, 0)[0][1]
    assert after < before
    # the state is a G2 clothoid chain: its knots are where the chain of its curvatures puts them
    th, P = F.chain(state.curvature(), state.L(), state.theta()[0], state.xy()[0])
    assert np.allclose(P, state.xy(), atol=1e-12) and np.allclose(th, state.theta(), atol=1e-12)


def test_tol_below_the_noise_reports_the_best_splines_measured_distance():
    q, closed, ext, tol = noisy_held_out(35, "sine", 300, 1e-3)
    with pytest.raises(ss.ConvergenceError) as e:
        ss.fit(q, tol / 6, closed=closed)  # tol = σ / 2
    res = e.value.result
    d, sag = brute_distance(res.spline, q)
    assert abs(d - res.max_distance) <= sag + 1e-9
    assert f"{res.max_distance:.3g}" in str(e.value)


def test_chain_and_restoration_rows_share_one_point_table(monkeypatch):
    # a quadrature family's chain and the closure's rows (every span's end derivatives) of the same spans:
    # one point table built, not two; the chain's knots are the spans' own end points
    from symspiral.codegen import evaluation as E

    rng = np.random.default_rng(5)
    n = 7
    kap, L = 1.0 + 0.3 * rng.uniform(-1, 1, n + 1), rng.uniform(0.4, 0.9, n)
    fams = ("lac:2",) * n
    monkeypatch.setattr(E, "_TABLES", {})
    built = []
    real = E._point_table
    monkeypatch.setattr(E, "_point_table", lambda fk, a, b, L_, span: (built.append(len(E._TABLES)),
                                                                        real(fk, a, b, L_, span))[1])
    g = F._Geom(kap, L, 0.3, [0.2, -0.1], True, families=fams)
    F._closure_rows(g)
    assert len(E._TABLES) == 1 and len(built) >= 2  # asked for twice (or more), built once
    st = _make_state(fams, kap, L, g.theta, g._open, False)
    ends = _evaluate(st, st.u, np.arange(n), np.ones(n))
    assert np.allclose(ends["p"], g._open[1:], atol=1e-13) and np.allclose(ends["phi"], g.theta[1:], atol=1e-13)


@pytest.mark.parametrize("fam", ["lac:2", "logspiral", "lac:3", "mixed"])
def test_restoration_on_chords_matches_the_chains_newton(fam, monkeypatch):
    # a closed contour of other families than the clothoid, its closure broken as by a step of a linear
    # program (δκ, a scale): restored on its spans' chords (_close_chords: the kernels' own chord and turning
    # derivatives, no point table) and by the chains' Newton alone (_close: family_rows, tested against finite
    # differences of the chain): both closed to round-off in the chain's arithmetic (the point tables'), with
    # the same knot curvatures and lengths (one minimum-norm Newton, its rows alike to the chain's finite
    # differences); clothoid spans among lac:2 ones ("mixed") too, their curvature knots' turning rows in κ
    rng = np.random.default_rng(11)
    n = 9
    fams = tuple(("clothoid" if i % 3 == 1 else "lac:2") if fam == "mixed" else fam for i in range(n))
    kap, L = 1.0 + 0.05 * rng.normal(size=n + 1), np.full(n, 2 * np.pi / n)
    kap[-1] = kap[0]
    monkeypatch.setattr(F, "_CLOSED", {})
    monkeypatch.setattr(F, "_CHORD_NEWTON", True)  # (off in fits)
    circle = F._restored_from(kap, L, 0.2, [0.1, -0.3], True, F.Hold(), fams)
    assert np.max(np.abs(F._held(circle, rows=False)[0])) < 1e-13
    kp, Lp = circle.kappa + 0.08 * rng.normal(size=n + 1), circle.L * 1.02
    assert np.max(np.abs(F._held(F._Geom(kp, Lp, 0.2, [0.1, -0.3], True, families=fams), rows=False)[0])) > 1e-2
    out = {}
    for chords in (True, False):
        monkeypatch.setattr(F, "_CLOSED", {})
        monkeypatch.setattr(F, "_CHORD_NEWTON", chords)
        out[chords] = F._restored_from(kp, Lp, 0.2, [0.1, -0.3], True, F.Hold(), fams)
    for g in out.values():
        assert np.max(np.abs(F._held(g, rows=False)[0])) < 1e-13
    assert np.max(np.abs(out[True].kappa - kp)) > 1e-3  # (the closure was restored by a real change)
    # the chains' Newton is itself reproducible only to ~5e-12 here (its turning rows are central
    # differences of step 1e-6: a start moved by one ulp moves its result by 2e-12 to 7e-12), so the two
    # agree to that; the first step, from the same start, to rounding (the kernel's own turning
    # derivatives instead of the chains' differences: 1e-11 apart there, up to 9e-10 in whole fits)
    assert np.allclose(out[True].kappa, out[False].kappa, rtol=0, atol=5e-11)
    assert np.allclose(out[True].L, out[False].L, rtol=0, atol=5e-11)
    g = F._Geom(kp, Lp, 0.2, [0.1, -0.3], True, families=fams)
    res, C = F._held(g)
    dx = -np.linalg.lstsq(C[:, 3:], res, rcond=None)[0]
    k1, L1 = F._close_chords(kp, Lp, 0.2, np.array([0.1, -0.3]), fams, iters=1)
    assert np.max(np.abs(dx)) > 1e-2
    assert np.allclose(k1, (kp + dx[1:]) / (1.0 + dx[0]), rtol=0, atol=1e-13)
    assert np.allclose(L1, Lp * (1.0 + dx[0]), rtol=0, atol=1e-13)


def test_restoration_refuses_a_collapsed_contour(monkeypatch):
    # the closure's equations (end point, turning 2π, κ_n = κ_0) are also met by the contour shrunk to a
    # point (lengths → 0, |κ| → ∞): from a start far from closed the minimum-norm Newton can end there, the
    # scale 1 + ε driven to 0.  Both restorations refuse it (a refused step of the fit), not return it
    rng = np.random.default_rng(0)
    n = 8
    fams = ("lac:2",) * n
    kap = 1.0 + 0.05 * rng.normal(size=n + 1)
    kap[-1] = kap[0]
    kp = kap + rng.uniform(0.1, 0.6) * rng.normal(size=n + 1)
    Lp = np.full(n, 2 * np.pi / n) * (1 + 0.3 * rng.normal())
    k2, L2 = F._close_chords(kp, Lp, 0.0, np.zeros(2), fams)  # (the Newton alone: collapsed)
    assert abs(np.sum(L2)) < 1e-9 * np.sum(Lp) and np.max(np.abs(k2)) > 1e9
    for chords in (True, False):
        monkeypatch.setattr(F, "_CLOSED", {})
        monkeypatch.setattr(F, "_CHORD_NEWTON", chords)
        with pytest.raises(ValueError, match="collapsed"):
            F._restored_from(kp, Lp, 0.0, [0.0, 0.0], True, F.Hold(), fams)
    # a restoration from near closed is kept (the same contour scaled by 1.01: closed again nearby)
    monkeypatch.setattr(F, "_CLOSED", {})
    circle = F._restored_from(kap, np.full(n, 2 * np.pi / n), 0.0, [0.0, 0.0], True, F.Hold(), fams)
    g = F._restored_from(circle.kappa + 0.01 * rng.normal(size=n + 1), circle.L * 1.01, 0.0, [0.0, 0.0], True,
                         F.Hold(), fams)
    assert np.max(np.abs(F._held(g, rows=False)[0])) < 1e-13 and np.all(g.L > 0)


def test_closed_fit_with_chords_is_the_chains_fit(monkeypatch):
    # a whole closed lac:2 fit (noisy superellipse, 200 points) with its closure restored on the chords and
    # on the chains alone: the same spans, knots and lengths.  (The fair step's linear programs choose
    # between near-equal steps: in some 500-point fits a difference of 1e-12 in a restoration, or one data
    # point moved by one ulp, changes the spans (benchmarks/results/fit_families.md), which is why the
    # chords' restoration is off in fits; this fit is stable to both, so it checks that the flag's path
    # runs a whole fit to the chains' result, not the rounding-level agreement tested above)
    q, closed, _, tol = noisy_held_out(3, "superellipse", 200)
    assert closed
    out = {}
    for chords in (True, False):
        monkeypatch.setattr(F, "_CLOSED", {})
        monkeypatch.setattr(F, "_CHORD_NEWTON", chords)
        out[chords] = ss.fit(q, tol, kind="lac:2", closed=True)
    a, b = out[True].spline, out[False].spline
    assert out[True].n_spans == out[False].n_spans
    assert np.allclose(a.ds, b.ds, rtol=0, atol=1e-9)
    assert np.allclose(a.points, b.points, rtol=0, atol=1e-9)


@pytest.mark.parametrize("fam", ["clothoid", "logspiral", "lac:2"])
def test_split_keeps_the_curve_and_its_pattern(fam):
    # spans divided at their middles: the same curve (points compared at the same arclengths) and the
    # same sign pattern, for the families whose κ, ρ or κ^-α is linear on a span
    rng = np.random.default_rng(3)
    n = 6
    kap, L = np.sort(rng.uniform(0.5, 2.0, n + 1)), rng.uniform(0.3, 1.0, n)
    fams = (fam,) * n
    th, P = F.chain(kap, L, 0.2, [0.1, -0.3], fams)
    st = _make_state(fams, kap, L, th, P, False)
    k, t = rng.integers(0, n, 30), rng.uniform(0, 1, 30)
    q = _evaluate(st, st.u, k, t)["p"] + 1e-3 * rng.normal(size=(30, 2))
    cur = F._Curve(kap, L, float(th[0]), P[0], False, q, k, t, "numpy", families=fams)
    sig = F.patterns(kap, L, False, 0)[0][0]
    mask = np.array([True, False, True, True, False, True])
    new, sig2 = F._split(cur, sig, q, mask, "numpy")
    assert len(new.L) == n + 4 and np.isclose(new.L.sum(), L.sum())
    assert np.array_equal(sig2, np.repeat(sig, 1 + mask.astype(int)))
    assert np.allclose(new.d, cur.d, atol=1e-12)  # the data's distances to the curve unchanged
    s_old = np.concatenate([[0.0], np.cumsum(L)])
    s_new = np.concatenate([[0.0], np.cumsum(new.L)])
    x = np.linspace(0, L.sum(), 41)[1:-1]
    pts = []
    for s_, c in ((s_old, cur), (s_new, new)):
        j = np.minimum(np.searchsorted(s_, x, side="right") - 1, len(c.L) - 1)
        pts.append(_evaluate(c.state, c.state.u, j, (x - s_[j]) / c.L[j])["p"])
    assert np.allclose(pts[0], pts[1], atol=1e-10)


@pytest.mark.parametrize("fam,closed", [("clothoid", False), ("clothoid", True), ("logspiral", False), ("lac:2", False)])
def test_merge_undoes_split(fam, closed):
    # knots put in by _split at the middles of spans and removed again by _merge: the same knots, span
    # lengths, pattern and distances (the kept knots' values are the old ones, for every family)
    rng = np.random.default_rng(4)
    n = 6
    kap, L = np.sort(rng.uniform(0.5, 2.0, n + 1)), rng.uniform(0.3, 1.0, n)
    if closed:  # a circle's knots perturbed, then closed by the fair step's own Newton
        kap, L = 1.0 + 0.05 * rng.normal(size=n + 1), np.full(n, 2 * np.pi / n)
        kap[-1] = kap[0]
    fams = (fam,) * n
    geom = F._Geom(kap, L, 0.2, [0.1, -0.3], closed, families=fams)
    if closed:
        geom = F._close(geom)
    st = _make_state(fams, geom.kappa, geom.L, geom.theta, geom.P, closed)
    k, t = rng.integers(0, n, 30), rng.uniform(0, 1, 30)
    q = _evaluate(st, st.u, k, t)["p"] + 1e-3 * rng.normal(size=(30, 2))
    cur = F._Curve(geom.kappa, geom.L, float(geom.theta[0]), geom.P[0], closed, q, k, t, "numpy", families=fams)
    sig = np.sign(np.diff(cur.kappa) + 1e-300)
    mask = np.array([True, False, True, True, False, True])
    half, sig2 = F._split(cur, sig, q, mask, "numpy")
    drop = np.zeros(len(half.kappa), bool)
    first = np.concatenate([[0], np.cumsum(1 + mask.astype(int))])[:-1]
    drop[first[mask] + 1] = True  # the knots _split put in
    back, sig3 = F._merge(half, sig2, q, drop, "numpy")
    assert np.allclose(back.kappa, cur.kappa, rtol=0, atol=1e-12) and np.allclose(back.L, cur.L, rtol=0, atol=1e-12)
    assert np.array_equal(sig3, sig) and np.allclose(back.d, cur.d, atol=1e-10)


@pytest.mark.parametrize("fam", ["clothoid", "lac:2"])
def test_knots_inside_an_arc_or_a_clothoid_are_removed_and_the_curve_kept(fam):
    # knot 2 inside an arc (κ 0.8 at knots 1-3), knot 5 on the line of curvature of knots 4 and 6 (a clothoid
    # of two spans; for lac:2, ρ² linear, not the same span: kept), knot 8 off its neighbours' line by 1e-9
    # of the largest curvature (a change of the curve: kept)
    L = np.array([0.5, 0.4, 0.6, 0.5, 0.3, 0.6, 0.4, 0.5, 0.7])
    kap = np.array([0.5, 0.8, 0.8, 0.8, 1.1, 0.0, 1.4, 1.2, 0.0, 1.0])
    kap[5] = kap[4] + (kap[6] - kap[4]) * L[4] / (L[4] + L[5])
    kap[8] = kap[7] + (kap[9] - kap[7]) * L[7] / (L[7] + L[8]) + 1.4e-9
    fams = (fam,) * len(L)
    geom = F._Geom(kap, L, 0.2, [0.1, -0.3], False, families=fams)
    want = np.zeros(len(kap), bool)
    want[2] = True
    want[5] = fam == "clothoid"
    assert np.array_equal(F._redundant(geom), want)
    rng = np.random.default_rng(6)
    st = _make_state(fams, geom.kappa, geom.L, geom.theta, geom.P, False)
    u = np.sort(np.r_[0.0, rng.uniform(0, len(L), 38), len(L)])  # the data in order, from end to end
    k = np.minimum(u.astype(int), len(L) - 1)
    t = u - k
    q = _evaluate(st, st.u, k, t)["p"] + 1e-3 * rng.normal(size=(40, 2))
    cur = F._Curve(geom.kappa, geom.L, float(geom.theta[0]), geom.P[0], False, q, k, t, "numpy", families=fams)
    assert cur.dmax < 5e-3
    new = F._without_redundant(cur, q, 5e-3, "numpy")
    assert len(new.L) == len(L) - int(want.sum()) and not F._redundant(new).any()
    assert np.allclose(new.d, cur.d, rtol=0, atol=1e-12)  # the data's distances unchanged
    s_old = np.concatenate([[0.0], np.cumsum(cur.L)])
    s_new = np.concatenate([[0.0], np.cumsum(new.L)])
    xs = np.linspace(0, L.sum(), 53)[1:-1]
    pts = []
    for s_, c in ((s_old, cur), (s_new, new)):
        j = np.minimum(np.searchsorted(s_, xs, side="right") - 1, len(c.L) - 1)
        pts.append(_evaluate(c.state, c.state.u, j, (xs - s_[j]) / c.L[j])["p"])
    assert np.allclose(pts[0], pts[1], rtol=0, atol=1e-12)  # every point of the curve where it was
    assert F._without_redundant(cur, q, 0.5 * cur.dmax, "numpy") is cur  # over tol (as measured): kept as it is


def test_removal_rows_make_a_knot_removable_without_moving_the_curve():
    # a clothoid knot moved onto its neighbours' interpolant by a change x with g + (dg/dx) x = 0 (the
    # equalities _merge_back adds to its program): removing it then leaves every point of the curve
    # where it was, at the same arclength; and g is zero where the knot is on the interpolant already
    rng = np.random.default_rng(8)
    n = 7
    kap, L = rng.uniform(-1.0, 1.5, n + 1), rng.uniform(0.3, 1.0, n)
    q = rng.normal(size=(12, 2))
    cur = F._Curve(kap, L, 0.3, np.zeros(2), False, q, rng.integers(0, n, 12), rng.uniform(0, 1, 12), "numpy")
    drop = np.zeros(n + 1, bool)
    drop[[2, 3, 5]] = True  # two neighbours and one alone
    g, C = F._removal_rows(cur, drop)
    x = np.zeros(n + 5)
    x[4:] = np.linalg.lstsq(C[:, 4:], -g, rcond=None)[0]
    moved = F._apply(cur, x, q, "numpy")
    assert np.allclose(F._removal_rows(moved, drop)[0], 0.0, atol=1e-12)
    back, _ = F._merge(moved, np.ones(n), q, drop, "numpy")
    s_old = np.concatenate([[0.0], np.cumsum(moved.L)])
    s_new = np.concatenate([[0.0], np.cumsum(back.L)])
    xs = np.linspace(0, L.sum(), 37)[1:-1]
    pts = []
    for s_, c in ((s_old, moved), (s_new, back)):
        j = np.minimum(np.searchsorted(s_, xs, side="right") - 1, len(c.L) - 1)
        pts.append(_evaluate(c.state, c.state.u, j, (xs - s_[j]) / c.L[j])["p"])
    assert np.allclose(pts[0], pts[1], atol=1e-12)
    g0, _ = F._removal_rows(back, np.zeros(len(back.kappa), bool))
    assert len(g0) == 0


def test_end_point_distance_is_exact_in_the_linear_program():
    # the last data point lies beyond the curve's end, at 1/32 of a turn from its tangent (between the
    # octagon's directions): with no step allowed the program's largest distance is the measured one
    kap, L = np.array([1.0, 1.0, 1.0]), np.array([0.5, 0.5])
    th, P = F.chain(kap, L, 0.0, [0.0, 0.0])
    st = _make_state(("clothoid",) * 2, kap, L, th, P, False)
    k = np.array([0, 0, 1, 1, 1])
    t = np.array([0.0, 0.5, 0.2, 0.6, 1.0])
    q = _evaluate(st, st.u, k, t)["p"]
    a = th[-1] + np.pi / 32
    q[-1] = P[-1] + 0.01 * np.array([np.cos(a), np.sin(a)])
    cur = F._Curve(kap, L, 0.0, P[0], False, q, k, t, "numpy")
    assert cur.dmax == pytest.approx(0.01, rel=1e-6) and 4 in cur.ends
    sig = F.patterns(kap, L, False, 0)[0][0]
    sel = F._select(cur, 0.02, np.zeros(len(q), bool))
    x, t_lin = F._step(cur, sel, sig, np.zeros(3), 0.0, 1.0)
    assert np.allclose(x, 0.0) and t_lin == pytest.approx(cur.dmax, rel=1e-7)


def test_a_pattern_that_fits_only_with_more_spans_is_found(monkeypatch):
    # a noisy ellipse arc without a vertex: its monotone curvature misses tol at the grown fit's knots and
    # fits once the spans where the steps stall are divided (the fair step's last stage)
    q, closed, ext, tol = noisy_held_out(64, "ellipse", 500, 1e-4)
    calls = []
    split = F._split
    monkeypatch.setattr(F, "_split", lambda *a: calls.append(1) or split(*a))
    res = ss.fit(q, tol, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag
    assert calls and res.fairness["extrema"] <= ext == 0


def test_linear_program_solved_as_its_dual_matches_the_primal():
    # the fair step's programs go to HiGHS as their duals (F._solve_lp): the primal recovered from the
    # dual's multipliers is feasible and optimal (its cost that of scipy's primal solve), and an infeasible
    # program gives None
    from scipy.optimize import linprog

    rng = np.random.default_rng(4)
    n, m = 12, 90
    A = rng.normal(size=(m, n))
    x0 = rng.uniform(-0.5, 0.5, n)
    b = A @ x0 + rng.uniform(0.0, 1.0, m)  # feasible at x0
    C = rng.normal(size=(2, n))
    d = C @ x0
    c = rng.normal(size=n)
    bounds = np.column_stack([np.full(n, -1.0), np.full(n, 1.0)])
    bounds[3] = (-np.inf, 1.0)  # a free lower bound and a free upper one too
    bounds[5] = (-1.0, np.inf)
    x = F._solve_lp(c, A, b, C, d, bounds)
    ref = linprog(c, A_ub=A, b_ub=b, A_eq=C, b_eq=d, bounds=bounds, method="highs")
    assert ref.status == 0 and x is not None
    assert np.max(A @ x - b) < 1e-7 and np.max(np.abs(C @ x - d)) < 1e-7
    assert np.all(x >= bounds[:, 0] - 1e-9) and np.all(x <= bounds[:, 1] + 1e-9)
    assert abs(c @ x - ref.fun) < 1e-7 * max(1.0, abs(ref.fun))
    # x_0 ≤ −2 against the bound x_0 ≥ −1: no point
    bad = np.vstack([A, np.eye(n)[:1]])
    assert F._solve_lp(c, bad, np.append(b, -2.0), C, d, bounds) is None


def test_one_sided_rows_with_cutting_planes_solve_the_whole_program(monkeypatch):
    # a step with each residual's own side only, the violated other sides added (cutting planes), reaches
    # the optimum of the program with both sides of every residual (data 0.01 off the curve on random
    # sides; the simplest pattern in a big trust region swings residuals to their other side)
    rng = np.random.default_rng(21)
    n = 8
    kap, L = rng.uniform(-1.0, 2.0, n + 1), rng.uniform(0.3, 1.0, n)
    th, P = F.chain(kap, L, 0.2, [0.1, -0.3])
    st = _make_state(("clothoid",) * n, kap, L, th, P, False)
    k, t = np.repeat(np.arange(n), 6), np.tile(np.linspace(0.05, 0.95, 6), n)
    ev = _evaluate(st, st.u, k, t)
    nrm = np.stack([-np.sin(ev["phi"]), np.cos(ev["phi"])], axis=1)
    q = ev["p"] + 0.01 * np.sign(rng.normal(size=len(k)))[:, None] * nrm
    cur = F._Curve(kap, L, float(th[0]), P[0], False, q, k, t, "numpy")
    sig = F.patterns(kap, L, False, 0)[-1][0]
    p = F._projection(cur, sig)
    scale = float(np.ptp(kap))
    sel = np.arange(len(cur.r))
    rows = []  # the primal rows of each program solved (the cutting-plane rounds)
    solve = F.lp.Dual.solve
    monkeypatch.setattr(F.lp.Dual, "solve", lambda self: rows.append(sum(map(len, self._b))) or solve(self))
    x1, t1 = F._step(cur, sel, sig, p, 1.0, scale)
    assert len(rows) >= 2 and rows[1] > rows[0]  # other sides were added
    monkeypatch.setattr(F, "_ONE_SIDED", np.inf)  # every residual with both rows from the start
    x2, t2 = F._step(cur, sel, sig, p, 1.0, scale)
    assert t1 == pytest.approx(t2, rel=1e-9) and t1 > 2 * cur.dmax


def _held_out_sequence(seed: int, k: int):
    """Case k of a seed's sequence of held-out noisy curves, as benchmarks/bench_fit_fair.py draws them (the
    families in turn, 150–2,000 points, noise 1e-4 then 1e-3 of the size in blocks of four, tol = 3σ)."""
    from test_fit_heldout import held_out

    rng = np.random.default_rng(seed)
    for i in range(k + 1):
        family = ("ellipse", "superellipse", "sine", "logspiral")[i % 4]
        q, closed, ext = held_out(rng, family, int(rng.integers(150, 2001)))
        sigma = (1e-4, 1e-3)[(i // 4) % 2] * float(np.hypot(*np.ptp(q, axis=0)))
        q = q + rng.normal(0, sigma, q.shape)
    return q, closed, ext, 3 * sigma


def test_steps_holding_every_residual_reach_the_exact_curves_extrema(monkeypatch):
    # seed 7's 1,318-point closed superellipse at 3σ (bench_fit_fair.py): the pattern search stops at 12
    # extrema; from that curve, its spans divided, steps holding every residual (F._polish) reach a curve
    # of the exact curve's 8 within tol (distances by brute force, extrema of dense samples)
    q, closed, ext, tol = _held_out_sequence(7, 5)
    assert len(q) == 1318 and closed and ext == 8
    found = []
    polish = F._polish

    def counted(*a, **k):
        out = polish(*a, **k)
        found.append(out is not None)
        return out

    merged = []
    merge_back = F._merge_back

    def merges(cur, *a, **k):  # the last stage's added knots removed again: spans before and after
        out = merge_back(cur, *a, **k)
        merged.append((len(cur.L), len(out[0].L)))
        return out

    monkeypatch.setattr(F, "_polish", counted)
    monkeypatch.setattr(F, "_merge_back", merges)
    res = ss.fit(q, tol, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag
    assert res.fairness["extrema"] <= ext and any(found)
    # (52 spans after the division, 31 merged back: the grown fit had 26)
    assert merged and merged[-1][1] < 0.75 * merged[-1][0] and res.n_spans == merged[-1][1]


def test_polish_gate_is_a_relaxation_of_the_whole_program(monkeypatch):
    # the last stage gives a pattern up when its first program on a few residuals per span is over tol: a
    # subset of the rows, so its optimum is at or below that of every residual (the same step otherwise)
    rng = np.random.default_rng(8)
    n = 10
    kap, L = rng.uniform(-1.0, 2.0, n + 1), rng.uniform(0.3, 1.0, n)
    th, P = F.chain(kap, L, 0.2, [0.1, -0.3])
    st = _make_state(("clothoid",) * n, kap, L, th, P, False)
    k, t = np.repeat(np.arange(n), 12), np.tile(np.linspace(0.04, 0.96, 12), n)
    ev = _evaluate(st, st.u, k, t)
    nrm = np.stack([-np.sin(ev["phi"]), np.cos(ev["phi"])], axis=1)
    q = ev["p"] + 0.01 * rng.normal(size=len(k))[:, None] * nrm
    cur = F._Curve(kap, L, float(th[0]), P[0], False, q, k, t, "numpy")
    scale = float(np.ptp(kap))
    for sig, _ in F.patterns(kap, L, False, 0)[1:]:
        p = F._projection(cur, sig)
        few = F._select(cur, 0.02, np.zeros(len(q), bool), per_span=1)
        assert len(few) < len(cur.r)
        _, t_few = F._step(cur, few, sig, p, 0.5, scale)
        _, t_all = F._step(cur, np.arange(len(cur.r)), sig, p, 0.5, scale)
        assert t_few <= t_all * (1 + 1e-9) + 1e-12
    # a pattern whose program of every residual would count more than ``largest`` is not tried at all
    # (counted where _polish's programs are solved: its steps' lp.Dual and its projection's lp.solve_primal)
    calls = []
    solve, primal = F.lp.Dual.solve, F.lp.solve_primal
    monkeypatch.setattr(F.lp.Dual, "solve", lambda self: calls.append("dual") or solve(self))
    monkeypatch.setattr(F.lp, "solve_primal", lambda *a: calls.append("primal") or primal(*a))
    budget = [24.0]
    assert F._polish(cur, sig, q, 0.02, "numpy", budget, largest=len(cur.r) * (n + 6) / F._PROGRAM / 2) is None
    assert not calls and budget == [24.0]
    one = [1.0]  # the counter sees a pattern tried (one program: its relaxation, then the budget spent)
    F._polish(cur, sig, q, 0.02, "numpy", one, largest=len(cur.r) * (n + 6) / F._PROGRAM * 2)
    assert "primal" in calls and "dual" in calls and one[0] <= 0.0


def test_step_with_a_knot_no_selected_residual_depends_on_is_solved():
    # residuals on every span but the last: the last knot's column of the linearised distances is zero; the
    # step's program is still feasible (that knot free within its trust region) and solved, not refused as
    # a model of 1e300 coefficients (its column scaled by a floor of 1e-300) and taken for infeasible
    rng = np.random.default_rng(8)
    n = 10
    kap, L = rng.uniform(-1.0, 2.0, n + 1), rng.uniform(0.3, 1.0, n)
    th, P = F.chain(kap, L, 0.2, [0.1, -0.3])
    st = _make_state(("clothoid",) * n, kap, L, th, P, False)
    k, t = np.repeat(np.arange(n), 12), np.tile(np.linspace(0.04, 0.96, 12), n)
    ev = _evaluate(st, st.u, k, t)
    nrm = np.stack([-np.sin(ev["phi"]), np.cos(ev["phi"])], axis=1)
    q = ev["p"] + 0.01 * rng.normal(size=len(k))[:, None] * nrm
    cur = F._Curve(kap, L, float(th[0]), P[0], False, q, k, t, "numpy")
    sig = F.patterns(kap, L, False, 0)[1][0]
    p = F._projection(cur, sig)
    scale = float(np.ptp(kap))
    sel = np.flatnonzero(k < n - 1)
    out = F._step(cur, sel, sig, p, 0.5, scale)
    assert out is not None
    x, t_sel = out
    _, t_all = F._step(cur, np.arange(len(k)), sig, p, 0.5, scale)
    assert t_sel <= t_all * (1 + 1e-9)  # a relaxation of the program on every residual
    new = kap + x[4:]
    assert np.all(sig * np.diff(new) >= -1e-9 * scale)  # the pattern held
    assert abs(x[4 + n] - p[n]) <= 0.5 * scale * (1 + 1e-9)  # the free knot within its trust region


@pytest.mark.parametrize("fam", ["clothoid", "logspiral", "lac:2"])
def test_split_knots_are_removable_by_the_removal_rows_and_merged_back(fam):
    # knots _split put in are exactly removable (the family's own profile through them): their removal rows'
    # residuals vanish, and _merge_back of the split curve, which is the curve itself, joins every one of them
    # (the curvature's linear interpolant held them off by 3-5 % of κ for the log spiral and lac:2)
    rng = np.random.default_rng(4)
    n = 6
    kap, L = np.sort(rng.uniform(0.5, 2.0, n + 1)), rng.uniform(0.3, 1.0, n)
    fams = (fam,) * n
    geom = F._Geom(kap, L, 0.2, [0.1, -0.3], False, families=fams)
    st = _make_state(fams, geom.kappa, geom.L, geom.theta, geom.P, False)
    k, t = np.repeat(np.arange(n), 20), np.tile(np.linspace(0.0, 0.95, 20), n)
    t[-1] = 1.0
    q = _evaluate(st, st.u, k, t)["p"]
    cur = F._Curve(geom.kappa, geom.L, float(geom.theta[0]), geom.P[0], False, q, k, t, "numpy", families=fams)
    half, sig2 = F._split(cur, np.ones(n), q, np.ones(n, bool), "numpy")
    added = np.zeros(len(half.kappa), bool)
    added[1::2] = True
    g, _ = F._removal_rows(half, added)
    assert np.abs(g).max() < 1e-12
    out, _ = F._merge_back(half, sig2, added, q, 1e-5 * L.sum(), "numpy", [12.0])
    assert len(out.L) == n and out.dmax <= 1e-5 * L.sum()


def test_an_attempt_made_again_is_taken_as_it_was(monkeypatch):
    # the two hierarchies share patterns tried from the same curve: with the replay no (start, pattern)
    # is solved twice, and the fit is the same, bit for bit, as with every attempt solved again
    q, closed, _, tol = noisy_held_out(3, "ellipse", 60)
    real, calls = F._try, []

    def counted(base, sigma, *a, **k):
        calls.append((id(base), np.asarray(sigma).tobytes()))
        return real(base, sigma, *a, **k)

    monkeypatch.setattr(F, "_try", counted)
    out = {}
    for replay in (False, True):
        monkeypatch.setattr(F, "_REPLAY", replay)
        calls.clear()
        res = ss.fit(q, tol, kind="clothoid", closed=closed)
        out[replay] = (np.asarray(res.spline.knot_values), np.asarray(res.spline.knots), len(calls), len(set(calls)))
    assert out[False][2] > out[False][3]  # (the case has attempts made again)
    assert out[True][2] == out[True][3] == out[False][3]
    assert np.array_equal(out[True][0], out[False][0]) and np.array_equal(out[True][1], out[False][1])


@pytest.mark.parametrize("fam,closed", [("lac:2", True), ("lac:2", False), ("clothoid", True), ("mixed", False)])
def test_a_restored_curve_taken_with_its_chain_is_the_curve_chained_again(fam, closed):
    # _apply hands the restored geometry's own chain to its _Curve: every number of that curve (knots,
    # angles, foot points, distances, residuals) equals, to the bit, the curve chained again from the
    # restored geometry's first angle and knot (the old path)
    rng = np.random.default_rng(17)
    n = 7
    # (closed: near a unit circle, which the restoration closes)
    kap = 1.0 + (0.02 if closed else 0.2) * rng.uniform(-1, 1, n + 1)
    L = 2 * np.pi / n * (1.0 + 0.02 * rng.uniform(-1, 1, n)) if closed else rng.uniform(0.5, 0.9, n)
    fams = ("clothoid", "lac:2") * 3 + ("lac:2",) if fam == "mixed" else (fam,) * n
    th, P = F.chain(kap, L, 0.3, [0.2, -0.1], fams)
    st = _make_state(fams, kap, L, th, P, False)
    k, t = np.sort(rng.integers(0, n, 60)), rng.uniform(0, 1, 60)
    q = _evaluate(st, st.u, k, t)["p"] + 1e-3 * rng.normal(size=(60, 2))
    geom = F._restored_from(kap * (1 + 1e-3 * rng.normal(size=n + 1)), L, 0.3, np.array([0.2, -0.1]), closed,
                            F.Hold(), fams)
    args = (geom.kappa, geom.L, geom.theta[0], geom.P[0], closed, q, k, t, "auto", geom.hold, fams)
    old, new = F._Curve(*args), F._Curve(*args, chained=geom)
    for name in ("theta", "P", "spans", "t", "c", "d", "r", "e"):
        assert np.array_equal(getattr(old, name), getattr(new, name)), name
    assert np.array_equal(old.closure()[0], new.closure()[0])
    # (a curve whose chain differs is not taken for it: the check itself can fail)
    other = F._Curve(geom.kappa * 1.01, geom.L, geom.theta[0], geom.P[0], closed, q, k, t, "auto", geom.hold, fams)
    assert not np.array_equal(other.P, new.P)


@pytest.mark.parametrize("fam", ["lac:2", "logspiral", "lac:-1", "clothoid"])
def test_heading_differences_in_one_call_are_the_four_calls(fam):
    # the central differences' four headings of every span from one kernel call: to the bit those of four
    # calls (each span's heading its own), and near the kernel's own derivatives (finite differences hold)
    from symspiral.core.fit_points import span_headings

    rng = np.random.default_rng(8)
    n = 37
    a, b, L = 0.5 + rng.uniform(0, 2, n), 0.5 + rng.uniform(0, 2, n), rng.uniform(0.1, 1.5, n)
    da, db = F._heading_differences(fam, a, b, L)
    one = np.ones(n)
    ha, hb = 1e-6 * np.maximum(np.abs(a), 1e-8), 1e-6 * np.maximum(np.abs(b), 1e-8)
    ref_a = (span_headings(fam, one, a + ha, b, L) - span_headings(fam, one, a - ha, b, L)) / (2 * ha)
    ref_b = (span_headings(fam, one, a, b + hb, L) - span_headings(fam, one, a, b - hb, L)) / (2 * hb)
    assert np.array_equal(da, ref_a) and np.array_equal(db, ref_b)
    h = 1e-4 * a  # (a coarser difference: the same derivative to its truncation)
    coarse = (span_headings(fam, one, a + h, b, L) - span_headings(fam, one, a - h, b, L)) / (2 * h)
    assert np.allclose(da, coarse, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("fam", ["lac:2", "mixed"])
def test_rows_of_points_at_span_ends_are_those_evaluated_there(fam):
    # family_rows reads the rows of points at t = 1 from its evaluation of every span's end: the same
    # numbers as the points evaluated on their own (t a hair below 1 takes that path and differs)
    rng = np.random.default_rng(4)
    n = 6
    fams = ("clothoid", "lac:2", "lac:2", "clothoid", "lac:2", "lac:2") if fam == "mixed" else (fam,) * n
    kap, L = 0.6 + rng.uniform(0, 1, n + 1), rng.uniform(0.3, 0.8, n)
    th, P = F.chain(kap, L, 0.1, [0.0, 0.2], fams)
    st = _make_state(fams, kap, L, th, P, False)
    k = np.array([n - 1, 2, 0, n - 1])
    e = rng.normal(size=(4, 2))
    e /= np.hypot(*e.T)[:, None]
    for t in (np.ones(4), np.full(4, 1.0 - 1e-9)):
        c = _evaluate(st, st.u, k, t)["p"]
        rows, V = F.family_rows(fams, kap, L, th, P, k, t, c, e)
        # the reference: each point's derivative rows evaluated at its own (span, t)
        Dp = _evaluate(st, st.u, k, t, derivatives=True)["D"]
        a, b, inv_a, inv_b = st.end_values()
        cda = np.where(inv_a, 1.0, np.where(st.radius_span, -a * a, 1.0))
        cdb = np.where(inv_b, 1.0, np.where(st.radius_span, -b * b, 1.0))
        jj = np.arange(4)
        assert np.array_equal(rows[jj, 5 + k], np.einsum("mc,mc->m", e, Dp[:, :, 4] * cdb[k][:, None]))
        if t[0] == 1.0:
            ends = rows
    assert not np.array_equal(ends, rows)  # (the rows do depend on t: the comparison can fail)
