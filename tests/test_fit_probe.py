"""Fits of curves from benchmarks/sweep_fit_probe.py that showed a fault, each checked against an independent
truth: exact samples of a known curve, distances by brute force on dense samples of the fitted spline."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import symspiral as ss
from symspiral.errors import ConvergenceError


def _brute(spline, q, per_point=200):
    """Largest distance of q to the polyline of dense samples of the spline: each point against the chords on
    both sides of its nearest sample (the curve is within the chords' sagitta, here below 1e-9 of tol)."""
    s = np.linspace(0, spline.length, per_point * len(q) + 1)
    c = spline.position(s)
    _, k = cKDTree(c).query(q)
    best = np.full(len(q), np.inf)
    for a in (np.clip(k - 1, 0, len(c) - 2), np.clip(k, 0, len(c) - 2)):
        p0, e = c[a], c[a + 1] - c[a]
        w = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.hypot(*(q - p0 - w[:, None] * e).T))
    return float(best.max())


def _involute(m):
    """Exact samples of the involute of the unit circle, centred near the origin on a grid of doubles that
    a shift by 1e6 keeps exactly (the points' bits at the offset are the same points)."""
    t = np.linspace(0.5, 4 * np.pi, m)
    q = np.c_[np.cos(t) + t * np.sin(t), np.sin(t) - t * np.cos(t)]
    q = q - np.round(q.min(0) / 2 + q.max(0) / 2)
    return (q + 1e6) - 1e6


@pytest.mark.parametrize("kind", ["auto", "clothoid", "lac:2"])
def test_a_fit_far_from_the_origin_is_the_fit_near_it_moved(kind):
    # the solve frame never shifts the data: at 1e6 the fit's distances and equations carried six digits
    # fewer of the curve, and its knots and spans came out otherwise (12 spans against 10 in auto)
    q = _involute(150)
    far = q + 1e6
    assert np.array_equal(far - 1e6, q)
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    near, moved = ss.fit(q, tol, kind=kind), ss.fit(far, tol, kind=kind)
    assert moved.n_spans == near.n_spans
    assert moved.max_distance == pytest.approx(near.max_distance, rel=1e-6)
    assert _brute(moved.spline, far) <= tol * (1 + 1e-6)
    s = np.linspace(0, near.spline.length, 500)
    assert np.max(np.abs(moved.spline.position(s) - 1e6 - near.spline.position(s))) < 1e-6 * tol


@pytest.mark.parametrize("kind, closed", [("auto", False), ("clothoid", False), ("lac:2", False), ("auto", True)])
def test_a_fit_far_from_the_origin_verifies_as_the_fit_near_it(kind, closed):
    # the moved knots are rounded at 1e6 (the fit moved them off the data points): each span's end then
    # missed the next knot by that rounding, 2e4-4e5 times its equations' rounding level, and verify refused
    # the spline it verified near the origin
    if closed:
        t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
        q = np.c_[2 * np.cos(t) + 0.6 * np.cos(2 * t), 2 * np.sin(t) - 0.6 * np.sin(2 * t)]
        q = (q + 1e6) - 1e6
    else:
        q = _involute(150)
    far = q + 1e6
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    near, moved = ss.fit(q, tol, kind=kind, closed=closed), ss.fit(far, tol, kind=kind, closed=closed)
    assert ss.verify(near.spline).verified
    report = ss.verify(moved.spline)
    assert report.verified, report.message
    assert _brute(moved.spline, far) <= tol * (1 + 1e-6)


def test_a_failed_fit_far_from_the_origin_returns_its_spline_in_place():
    q = _involute(150) + np.array([1e6, -2e6])
    tol = 1e-5 * float(np.hypot(*np.ptp(q, axis=0)))
    with pytest.raises(ConvergenceError) as err:
        ss.fit(q, tol, max_spans=3)
    res = err.value.result
    assert res is not None
    assert _brute(res.spline, q) == pytest.approx(res.max_distance, rel=1e-3)


def test_a_closed_fit_far_from_the_origin_is_the_fit_near_it_moved():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)  # a hypotrochoid without cusps (6 curvature extrema)
    q = np.c_[2 * np.cos(t) + 0.6 * np.cos(2 * t), 2 * np.sin(t) - 0.6 * np.sin(2 * t)]
    q = (q - 5e5) + 5e5  # (on the grid that the move by -5e5 keeps)
    far = q - 5e5
    assert np.array_equal(far + 5e5, q)
    tol = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    near, moved = ss.fit(q, tol, closed=True), ss.fit(far, tol, closed=True)
    assert moved.spline.closed and moved.n_spans == near.n_spans
    assert _brute(moved.spline, far) <= tol * (1 + 1e-6)
    assert moved.fairness["extrema"] == near.fairness["extrema"] == 6


@pytest.mark.parametrize("kind, words", [("lac:1,2", "lac takes 1 parameter (lac:ALPHA), got 2"),
                                         ("spiro:0.5", "spiro takes 3 parameters (spiro:P,Q,LAM), got 1")])
def test_a_family_key_with_the_wrong_parameter_count_is_an_input_error(kind, words):
    # the factory was called with them: TypeError "lac_family() takes 1 positional argument but 2 were given"
    from symspiral.errors import InputError

    t = np.linspace(0, 2, 30)
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        ss.fit(np.c_[t, np.sin(t)], 1e-3, kind=kind)


def test_unknown_family_lists_each_factory_with_its_parameters():
    from symspiral.errors import InputError

    with pytest.raises(InputError, match=r"lac:ALPHA.*spiro:P,Q,LAM"):
        ss.get_family("spiral")


def _noisy_probe_case(curve, m, rel, uneven, seed):
    """150 samples of an exact curve with Gaussian noise σ = ``rel`` of their diagonal, as the probe
    (benchmarks/sweep_fit_probe.py) draws them from one seeded generator: the curve parameter's increments
    (uneven: uniform in [1, 5]), then the noise; the noisy points and σ."""
    from scipy.special import fresnel

    rng = np.random.default_rng(seed)
    if uneven:
        inc = rng.uniform(1, 5, m - 1)
        t = np.concatenate([[0], np.cumsum(inc)]) / inc.sum()
    else:
        t = np.linspace(0, 1, m)
    if curve == "cornu":  # κ(s) = s for s in [-2.6, 3.2]: the tangent turns 3.4 and 5.1 rad either side
        S, C = fresnel((-2.6 + 5.8 * t) / np.sqrt(np.pi))
        q = np.sqrt(np.pi) * np.c_[C, S]
    else:  # the damped spiral r = e^(-u/5) (2 + sin 3u), u in [0, 4π]: 12 curvature extrema
        a = 4 * np.pi * t
        r = np.exp(-a / 5) * (2 + np.sin(3 * a))
        q = np.c_[r * np.cos(a), r * np.sin(a)]
    sigma = rel * float(np.hypot(*np.ptp(q, axis=0)))
    return q + rng.normal(0, sigma, q.shape), sigma


def test_a_sparse_noisy_cornu_piece_at_three_sigma_is_fitted_fairly():
    # refused once as "tol below the noise" (a 57-knot fit with 48 curvature extrema): the data smoothed
    # within 0.95 tol grew to 1.01 tol; smoothed less (0.8 tol) they grow within tol on about a dozen knots
    q, sigma = _noisy_probe_case("cornu", 150, 1e-3, True, 173229648)
    res = ss.fit(q, 3 * sigma, kind="clothoid")
    assert _brute(res.spline, q) <= 3 * sigma * (1 + 1e-6)
    assert res.n_spans <= 20
    assert res.fairness["extrema"] <= 2  # (the exact clothoid has none)


def test_a_sparse_noisy_damped_spiral_at_three_sigma_is_fitted():
    # refused once (55 knots, 28 extrema); the fit within tol has 28 curvature extrema against the exact
    # curve's 12 (150 points over two turns: the noise at 3σ is followed in places)
    q, sigma = _noisy_probe_case("damped", 150, 1e-3, False, 888623540)
    res = ss.fit(q, 3 * sigma, kind="clothoid")
    assert _brute(res.spline, q) <= 3 * sigma * (1 + 1e-6)


def test_the_sparse_noisy_cornu_piece_at_one_sigma_is_still_refused():
    q, sigma = _noisy_probe_case("cornu", 150, 1e-3, True, 173229648)
    with pytest.raises(ConvergenceError, match="below the noise") as err:
        ss.fit(q, sigma, kind="clothoid")
    assert err.value.result is not None
    assert _brute(err.value.result.spline, q) <= sigma * (1 + 1e-6)


def test_a_factory_with_a_defaulted_parameter_takes_keys_with_or_without_it(monkeypatch):
    # the count check took every positional parameter as needed: 'lacd:2' was refused ("takes 2 parameters")
    # although the factory's call lacd(2.0) is valid, as it was before the check
    from symspiral.errors import InputError
    from symspiral.families import lac_family, registry

    def lacd(alpha, shift=0.0):
        return lac_family(alpha + shift)

    monkeypatch.setitem(registry._FACTORIES, "lacd", lacd)
    assert ss.get_family("lacd:2").key == lac_family(2.0).key
    assert ss.get_family("lacd:2,1").key == lac_family(3.0).key
    with pytest.raises(InputError, match=r"lacd takes 1 to 2 parameters \(lacd:ALPHA,SHIFT\), got 3"):
        ss.get_family("lacd:2,1,1")


def test_a_bare_spline_on_an_error_is_moved_back_as_a_fit_result_is():
    # an error raised below fit() may carry a plain Spline: it is moved to the data's place too, and finished
    from symspiral.core.fit import _moved

    t = np.linspace(0.2, 1.4, 8)
    sp = ss.interpolate(np.c_[3 * np.cos(t), np.sin(t)])
    shift = np.array([1048576.0, -524288.0])
    moved = _moved(sp, shift)
    s = np.linspace(0, sp.length, 50)
    assert np.abs(moved.position(s) - sp.position(s) - shift).max() < 1e-9
    assert ss.verify(moved).verified
    assert _moved("not a spline", shift) == "not a spline"
