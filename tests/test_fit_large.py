"""fit's cheaper paths: the knot-moving pass's KKT solves on small structures, foot points by sweeps
over the points not yet at their foot, large data grown on a reduced set, and the progress shown on a
terminal for a fit of several seconds."""

import os
import subprocess
import sys

import numpy as np
import pytest

import symspiral as ss
from symspiral.core import fit as F
from symspiral.core.fit_points import _evaluate, _project
from symspiral.errors import ConvergenceError

from test_fit_heldout import brute_distance


def _road(m, seed, noise=1e-3):
    """m points of y = sin x + 0.3 sin 2.3x on [0, 10] with Gaussian noise of ``noise`` of the size, and σ."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 10, m)
    q = np.c_[x, np.sin(x) + 0.3 * np.sin(2.3 * x)]
    sigma = noise * float(np.hypot(*np.ptp(q, axis=0)))
    return q + rng.normal(0, sigma, q.shape), sigma


def test_kkt_solve_with_arrays_and_sparse_matrices_matches_a_dense_solve():
    import scipy.sparse as sps

    rng = np.random.default_rng(3)
    N, k = 30, 11
    B = rng.normal(size=(N, N))
    H = B @ B.T + N * np.eye(N)
    A = rng.normal(size=(k, N))
    g, c = rng.normal(size=N), rng.normal(size=k)
    K = np.block([[H, A.T], [A, np.zeros((k, k))]])
    want = np.linalg.solve(K, -np.concatenate([g, c]))[:N]  # the same system by LAPACK, independently
    for HH, AA in ((H, A), (sps.csr_matrix(H), sps.csr_matrix(A))):
        x = F._kkt_solve(HH, AA, g, c)
        assert np.max(np.abs(x - want)) <= 1e-12 * np.max(np.abs(want))
        assert np.max(np.abs(A @ x + c)) <= 1e-12 * np.max(np.abs(c))  # the constraint rows hold
    A[3] = A[1]  # dependent constraint rows: singular, reported as None
    assert F._kkt_solve(H, A, g, c) is None


def test_constraint_rows_as_arrays_equal_the_sparse_ones():
    a = np.linspace(0.2, 2 * np.pi - 0.2, 400)
    q = np.c_[3 * np.cos(a), np.sin(a)] / 3
    state, _, _ = F._start(q, "clothoid", False, None, 12)
    rows = F._SpanRows(state, "numpy")
    assert rows.dense
    u = state.u + 1e-4 * np.random.default_rng(0).normal(size=state.u.size)
    f, C = rows.evaluate(u)
    rows.dense = False
    f2, C2 = rows.evaluate(u)
    assert np.array_equal(f, f2)
    assert np.max(np.abs(C - C2.toarray())) == 0.0


def test_foot_points_of_offset_samples_are_the_samples():
    """Points offset by h along the normal of a fitted spline at known (span, t): the foot point of
    each is its sample, its distance |h| (|h| below the radius of curvature); started from a fraction
    off, the sweeps over the points not yet at their foot reach them."""
    a = np.linspace(0.2, 2 * np.pi - 0.2, 500)
    q = np.c_[3 * np.cos(a), np.sin(a)] / 3
    state, _, _ = F._start(q, "clothoid", False, None, 10)
    rng = np.random.default_rng(5)
    m = 3000
    spans = np.sort(rng.integers(0, state.n, m))
    t = rng.uniform(0.05, 0.95, m)
    spans[0], t[0], spans[-1], t[-1] = 0, 0.0, state.n - 1, 1.0
    ev = _evaluate(state, state.u, spans, t)
    k = np.abs(ev["kappa"])
    h = rng.uniform(-0.3, 0.3, m) / np.maximum(k, 1.0)
    h[[0, -1]] = 0.0
    normal = np.c_[-np.sin(ev["phi"]), np.cos(ev["phi"])]
    pts = ev["p"] + h[:, None] * normal
    sp, tt = _project(state, state.u, pts, spans, np.clip(t + rng.uniform(-0.04, 0.04, m), 0, 1), "numpy",
                      sweeps=12)
    assert np.array_equal(sp, spans)
    assert np.max(np.abs(tt - t)) < 1e-10
    d = np.hypot(*(pts - _evaluate(state, state.u, sp, tt)["p"]).T)
    assert np.max(np.abs(d - np.abs(h))) < 1e-12


def test_large_noisy_data_fit_within_tol_through_a_reduced_set():
    q, sigma = _road(25_000, 1)
    tol = 6 * sigma  # the largest of 25,000 normal draws is about 4.2 σ
    res = ss.fit(q, tol)
    assert any("of the points" in p["action"] for p in res.passes)  # grown on the reduced set first
    assert res.max_distance <= tol
    d, sag = brute_distance(res.spline, q, per_point=10)
    assert d <= tol + sag
    assert abs(d - res.max_distance) <= sag + 1e-9 * tol  # the reported distance is the measured one


def test_large_data_at_three_sigma_fit_within_tol_with_local_knots():
    """At tol = 3σ about 70 of 25,000 points lie beyond tol of the true curve: no smooth curve reaches them,
    and a fit used to be refused here.  A curve with knots added near them does: within tol by the
    reported distance and by dense samples, the added knots reported."""
    q, sigma = _road(25_000, 2)
    tol = 3 * sigma
    res = ss.fit(q, tol)
    assert res.max_distance <= tol
    assert res.local_knots > 0 and any("local knots" in p["action"] for p in res.passes)
    d, sag = brute_distance(res.spline, q, per_point=10)
    assert d <= tol + sag
    assert abs(d - res.max_distance) <= sag + 1e-9 * tol  # the reported distance is the measured one
    assert len(res.distances) == len(q)
    # each distance is its own point's: the points nearest the curve's knots are near zero
    # (the distances are in the data's order, not in the order of their feet along the curve)
    worst = int(np.argmax(res.distances))
    d1, sag1 = brute_distance(res.spline, q[[worst]], per_point=200_000)
    assert abs(d1 - res.distances[worst]) <= sag1 + 1e-9 * tol


def test_bumps_put_every_point_in_its_tube_and_stay_wide_where_they_can():
    """:func:`fit_grow._bump_offsets` on noise: |r − s| ≤ half at every point (the construction's
    guarantee), s = 0 far from the points over their tube, and the bumps wider than their own point."""
    from symspiral.core.fit_grow import _bump_offsets

    rng = np.random.default_rng(4)
    m = 20_000
    a = np.sort(rng.uniform(0, 10, m))
    r = rng.normal(size=m)
    half = np.full(m, 3.0)
    over = np.flatnonzero(np.abs(r) > half)
    assert len(over) > 20
    s = _bump_offsets(a, r, half, over, 256, False, 10.0)
    assert np.all(np.abs(r - s) <= half * (1 + 1e-12))
    assert np.all(np.abs(s[over]) >= np.abs(r[over]) - 3.0 - 1e-12)
    near = np.zeros(m, bool)
    for j in over:
        near[max(j - 256, 0): j + 257] = True
    assert np.all(s[~near] == 0.0)
    assert np.count_nonzero(s) > 5 * len(over)  # (not only the points themselves)
    # closed: a bump across the seam wraps round
    s = _bump_offsets(a, r, half, over, 256, True, 10.0)
    assert np.all(np.abs(r - s) <= half * (1 + 1e-12))


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_cli_shows_progress_on_a_terminal_for_a_long_fit(tmp_path):
    import select

    q, sigma = _road(40_000, 1)
    src = tmp_path / "p.csv"
    np.savetxt(src, q, delimiter=",")
    master, slave = os.openpty()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    p = subprocess.Popen([sys.executable, "-m", "symspiral", "fit", str(src), "--tol", repr(6 * sigma), "-o",
                          str(tmp_path / "s.json")], stderr=slave, stdout=subprocess.DEVNULL, env=env)
    os.close(slave)
    out = b""
    while True:
        r, _, _ = select.select([master], [], [], 1.0)
        if r:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            out += chunk
        elif p.poll() is not None:
            break
    os.close(master)
    assert p.wait() == 0
    text = out.decode()
    # a fit of several seconds (read, fit, write): the bar (or, without tqdm, a line a second) shows
    assert "fit: pass" in text or "it/s" in text or "pass/s" in text, text
    assert "largest distance" in text


def test_masked_spans_are_the_spans_holding_a_masked_point():
    """:func:`fit_grow._masked_spans` against a loop over the spans and their points (ends included; a
    closed contour's last span ends at point 0)."""
    from symspiral.core.fit_grow import _masked_spans

    rng = np.random.default_rng(8)
    for closed in (False, True):
        for _ in range(20):
            m = int(rng.integers(12, 200))
            mask = rng.random(m) < rng.uniform(0.0, 0.2)
            inner = np.sort(rng.choice(np.arange(1, m - 1), int(rng.integers(1, m // 3)), replace=False))
            idx = np.concatenate([[0], inner] if closed else [[0], inner, [m - 1]])
            ends = list(idx) + ([m] if closed else [])
            want = [i for i in range(len(ends) - 1)
                    if any(mask[j % m] for j in range(ends[i], ends[i + 1] + 1))]
            assert _masked_spans(mask, idx, closed).tolist() == want


def _lac_spans_keep_their_sign(sp):
    """Whether every non-clothoid span's sampled curvature keeps one sign (a radius family's span)."""
    L = np.asarray(sp.ds, float)
    S = np.concatenate([[0.0], np.cumsum(L)])
    for i, fam in enumerate(sp.families):
        if str(fam) == "clothoid":
            continue
        k = sp.curvature(np.linspace(S[i], S[i + 1], 9)[1:-1])
        if not (np.all(k > 0) or np.all(k < 0)):
            return False
    return True


def _assert_within_tol_with_clothoid_bumps(res, q, tol):
    """A radius-family fit with local knots: within tol (reported and by dense samples), its spans the
    family's and the bumps' clothoids, and the family's spans keep their curvature's sign."""
    assert res.max_distance <= tol and res.local_knots > 0
    d, sag = brute_distance(res.spline, q, per_point=10)
    assert d <= tol + sag
    assert {str(f) for f in res.spline.families} == {"lac:2", "clothoid"}
    assert _lac_spans_keep_their_sign(res.spline)


def test_large_noisy_data_in_a_radius_family_fit_with_clothoid_bumps():
    """lac:2 at tol = 3σ on 25,000 points: the local knots' bumps inflect, which no radius span takes, so
    their spans are clothoids and the base curve between them keeps the family's spans.  Within tol by
    dense samples, with knots near the ~70 points beyond tol only (the family's own Newton on the bumped
    knots used to fail until every other point was a knot: 12,093 spans)."""
    q, sigma = _road(25_000, 2)
    tol = 3 * sigma
    res = ss.fit(q, tol, kind="lac:2")
    _assert_within_tol_with_clothoid_bumps(res, q, tol)
    assert res.n_spans < len(q) / 10


def test_large_noisy_closed_contour_in_a_radius_family_fit_with_clothoid_bumps():
    """A closed held-out superellipse, 21,000 points at tol = 3σ, in lac:2: the bumps' clothoid spans from
    the periodic clothoid interpolant; within tol by dense samples (refused before, after 16 s)."""
    from test_fit_heldout import noisy_held_out

    q, closed, _, tol = noisy_held_out(3, "superellipse", 21_000)
    assert closed
    res = ss.fit(q, tol, closed=True, kind="lac:2")
    _assert_within_tol_with_clothoid_bumps(res, q, tol)


def test_noisy_data_just_below_the_large_count_in_a_radius_family_fit_with_clothoid_bumps_last():
    """19,999 noisy road points at tol = 3σ in lac:2: the family's own bumps (up to 20,000 points) leave tol
    (refused after 33 s of CPU, as 20,001 points were not); the bumps' clothoid spans of larger data, tried
    last, fit within tol by dense samples."""
    q, sigma = _road(19_999, 44)
    tol = 3 * sigma
    res = ss.fit(q, tol, kind="lac:2")
    _assert_within_tol_with_clothoid_bumps(res, q, tol)
