"""Noisy data grow from smoothed data first (``fit_grow.noisy_for``): the raw points' capped growth, over
tol on such data, is not run where the smoothed data's fit is within tol; the result is the one the raw
points' growth run first gives.  The smoothed data are kept for a second fit of the same data and tol.
A fair step told that a curve of fewer extrema is known (``below``) tries only simpler patterns."""

from __future__ import annotations

import numpy as np

import symspiral as ss
from symspiral.core import fit_grow as G
from symspiral.core.problem import Frame

from test_fit_heldout import brute_distance, held_out, noisy_held_out


def test_noise_near_tol_is_predicted_and_the_raw_growth_is_over_tol_there():
    q, _, _, tol = noisy_held_out(41, "ellipse", 300)  # σ = 1e-3 of the diagonal, tol = 3σ
    frame = Frame.of(q)
    qf, tf = frame.to_frame(q), tol / frame.scale
    free = 300 - 37  # the points that are not knots of the raw growth capped at 37 knots (fit's m // 8)
    assert G.noisy_for(qf, tf, free, False)
    assert not G.noisy_for(qf, 2 * tf, free, False)  # tol = 6σ: above σ√(2 ln 263) = 3.3σ
    assert G.grow(qf, qf, tf, "clothoid", False, None, "auto", cap=37, stall=3).max_distance > tf  # as predicted
    u = np.linspace(0.2, 2 * np.pi - 0.2, 300)  # exact samples: no noise, the raw points first as before
    c = np.c_[3 * np.cos(u), np.sin(u)]
    cf = Frame.of(c).to_frame(c)
    assert not G.noisy_for(cf, 1e-4, free, False)


def test_noisy_fit_skips_the_raw_growth_with_the_same_result(monkeypatch):
    q, _, _, tol = noisy_held_out(12, "sine", 300)
    calls = []
    smooth = G.smooth

    def counted(*a, **k):
        calls.append(len(a[0]))
        return smooth(*a, **k)

    monkeypatch.setattr(G, "smooth", counted)
    G._LAST_SMOOTHED[0] = None
    a = ss.fit(q, tol, kind="clothoid")
    assert not any("(data points)" in p["action"] for p in a.passes), [p["action"] for p in a.passes]
    assert calls == [300]
    monkeypatch.setattr(G, "noisy_for", lambda *args: False)  # the order before: raw points' growth first
    b = ss.fit(q, tol, kind="clothoid")
    assert any("(data points)" in p["action"] for p in b.passes)  # run, over tol, and not kept
    assert calls == [300]  # the same data and tol: smoothed once
    assert a.max_distance <= tol and b.max_distance <= tol
    for x, y in ((a.spline.points, b.spline.points), (a.spline.kappa, b.spline.kappa), (a.spline.ds, b.spline.ds)):
        np.testing.assert_array_equal(x, y)


def test_fair_step_below_tries_only_simpler_patterns(monkeypatch):
    """``fair_fit(..., below=b)`` (a radius family's fit that knows a curve of b − 1 extrema): every pattern
    it tries has fewer than b extrema, and so has its result; without it, patterns as complex are tried."""
    from symspiral.core import fit_fair as FF
    from symspiral.core.fairness import fairness

    q, _, _, tol = noisy_held_out(7, "sine", 300)  # its grown clothoid fit: 6 extrema, faired to 4
    frame = Frame.of(q)
    qf, tf = frame.to_frame(q), tol / frame.scale
    z = G.smooth(qf, 0.95 * tf, False)
    g = G.prune(qf, z, G.grow(qf, z, tf, "clothoid", False, None, "auto"), tf, "clothoid", False, None, "auto")
    seen = []
    for name in ("_try", "_polish"):
        inner = getattr(FF, name)

        def spy(start, sig, *a, _inner=inner, **k):
            seen.append(int(np.count_nonzero(np.diff(np.sign(sig)))))  # the pattern's extrema (open curve)
            return _inner(start, sig, *a, **k)

        monkeypatch.setattr(FF, name, spy)
    own = FF.patterns(g.state.curvature(), g.state.L(), False, 0)[0][1]
    free = FF.fair_fit(g, qf, tf, "clothoid", "clothoid", False, None, "auto")
    tried, seen[:] = list(seen), []
    below = own - 2
    out = FF.fair_fit(g, qf, tf, "clothoid", "clothoid", False, None, "auto", below=below)
    assert seen and max(seen) < below and max(tried) >= below, (own, tried, seen)
    if out is not None:
        state, spans, t, d = out
        assert d.max() <= tf and FF.patterns(state.curvature(), state.L(), False, 0)[0][1] < below
    assert free is not None  # (the unrestricted step finds a fairer curve here)


def test_a_family_interpolant_as_fair_as_the_clothoid_fit_skips_the_familys_fair_step(monkeypatch):
    """A radius family's fit whose interpolant of the clothoid fit's knots has no more curvature extrema than
    that clothoid fit (``fit._ROUTE_AS_FAIR``) returns it without running the family's own fair step: its result
    has the same extrema as with that step, no more spans, and is within tol by dense samples of the curve."""
    from symspiral.core import fit as F

    rng = np.random.default_rng(23)  # benchmarks/bench_fit_families.py's row 3: noise that inflects the arc
    q, closed, _ = held_out(rng, "ellipse", 400)
    sig = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    q = q + rng.normal(0, sig, q.shape)
    tol = 3 * sig
    calls = []
    inner = F._fair_step

    def spy(*a, **k):
        calls.append(k.get("below", a[14] if len(a) > 14 else None))  # (given by position in _fit_grown)
        return inner(*a, **k)

    monkeypatch.setattr(F, "_fair_step", spy)
    a = ss.fit(q, tol, kind="logspiral", closed=closed)
    skipped = list(calls)
    calls.clear()
    monkeypatch.setattr(F, "_ROUTE_AS_FAIR", False)
    b = ss.fit(q, tol, kind="logspiral", closed=closed)
    assert all(c is None for c in skipped) and any(c is not None for c in calls), (skipped, calls)
    assert a.passes[-1]["action"] == "logspiral spans on the clothoid fit's knots"
    assert a.fairness["extrema"] == b.fairness["extrema"] and a.n_spans <= b.n_spans
    d, sag = brute_distance(a.spline, q)
    assert a.max_distance <= tol and d - sag <= tol


def test_prune_measures_a_refused_knot_subset_once(monkeypatch):
    # knot removal halves its batch after a refused subset; where the halved batch picks the same knots
    # (fewer non-adjacent ones to take than the batch), that subset is not interpolated and measured again
    # (exact samples of an ellipse arc, 200 points: one such subset at the first fit's prune); every
    # subset tried is measured at most once and the pruned fit is within tol
    import collections

    from symspiral.core import fit_grow as G
    from symspiral.core.problem import Frame

    u = np.linspace(0.2, 2 * np.pi - 0.2, 200)
    q = np.c_[3 * np.cos(u), np.sin(u)]
    frame = Frame.of(q)
    qf = frame.to_frame(q)
    tf = 1e-3 * float(np.hypot(*np.ptp(q, axis=0))) / frame.scale
    g = G.grow(qf, qf, tf, "clothoid", False, None, "auto", n0=8, stall=3, cap=max(16, min(200 // 8, 200)))
    assert g.max_distance <= tf
    seen = collections.Counter()
    real = G._measure
    monkeypatch.setattr(G, "_measure", lambda q_, z, idx, *a, **k: (seen.update([np.asarray(idx).tobytes()]),
                                                                    real(q_, z, idx, *a, **k))[1])
    out = G.prune(qf, qf, g, tf, "clothoid", False, None, "auto")
    assert seen and max(seen.values()) == 1
    assert out.max_distance <= tf and len(out.idx) < len(g.idx)
