"""The compiled not-a-knot start and the finish's a-priori stop (the large-n shortcuts of the log spiral engine).

The start takes the cubic's values with its knot radii refined past the cubic's O(h^2) curvature
(``ws_refine_radii``), sets the end knots' radii so that the two merge rows vanish and the free end tangents
so that the end spans' heading rows vanish (``ws_nak_start``), then solves the rows of the 12 spans at each
end with the merge row (``ws_end_solve``).  The finish stops after a
full Newton step whose rows' second-order truncation, ½ (J(x + s) − J(x)) s, is below a tenth of their
rounding unit.  Independent truth: the merge rows and the log spiral's turning in closed form (numpy), the exact log
spiral the points are sampled from (its radius is linear in arclength: the spline recovers it), and
:func:`symspiral.verify` in mpmath.
"""

from __future__ import annotations

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.whole_solve import _module_or_reason, compiled_available, compiled_solve

pytestmark = pytest.mark.skipif(not compiled_available()[0], reason="no C compiler: the compiled solve is not built")


def _spiral(n, turns, k):
    a = np.linspace(0.0, 2 * np.pi * turns, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(k * a)[:, None]


def _merge_rows(rho, ds):
    """core.constraints.Merge at both ends: the radius linear in arclength across spans 0, 1 and n-2, n-1."""
    return np.array([(rho[1] - rho[0]) / ds[0] - (rho[2] - rho[1]) / ds[1],
                     (rho[-2] - rho[-3]) / ds[-2] - (rho[-1] - rho[-2]) / ds[-1]])


def _turn(ra, rb, L):
    """A log-spiral span's turning: rho linear in arclength, d theta / ds = 1 / rho."""
    return L * np.log(rb / ra) / (rb - ra)


@pytest.mark.parametrize("n, turns, k", [(1001, 5, 0.05), (1500, 2, 0.2)])
def test_start_zeroes_the_merge_rows_and_the_end_headings(n, turns, k):
    """From 1,000 spans (ws_nak_start, then ws_end_solve); below, the cubic's start to the bit (the next
    test).  The end blocks' rows are solved to rounding: the heading rows to a few ulps of the angles."""
    p = _spiral(n, turns, k)
    r = compiled_solve(p, end_tangents="free", merge=[0, n - 3], maxiter=0)  # the start (n - 1 spans), unsolved
    c = compiled_solve(p, end_tangents="cubic", maxiter=0)  # the cubic's start
    assert r.status == c.status == "iteration cap"
    np.testing.assert_allclose(_merge_rows(r.rho, r.ds), 0.0, atol=1e-12 * np.abs(r.rho).max() / r.ds.min())
    assert np.abs(_merge_rows(c.rho, c.ds)).max() > 1e-9  # the cubic's own end radii do not zero them
    ulp = np.spacing(np.abs(r.theta).max())
    np.testing.assert_allclose(r.theta[1] - r.theta[0], _turn(r.rho[0], r.rho[1], r.ds[0]), rtol=0, atol=8 * ulp)
    np.testing.assert_allclose(r.theta[-1] - r.theta[-2], _turn(r.rho[-2], r.rho[-1], r.ds[-1]), rtol=0, atol=8 * ulp)
    # outside the end blocks (12 spans each) the lengths and angles are the cubic's to the bit
    assert np.array_equal(r.ds[12:-12], c.ds[12:-12]) and np.array_equal(r.theta[13:-13], c.theta[13:-13])


@pytest.mark.parametrize("n, turns, k", [(1001, 5, 0.05), (1500, 2, 0.2), (3001, 20, 0.01)])
def test_start_radii_refined_and_end_blocks_solved(n, turns, k):
    """Against the exact log spiral the points are sampled from (the not-a-knot spline through them is the
    spiral, rho = sqrt(1 + k^2) e^(k lambda)).  Inside, the refined radii (ws_refine_radii: the cubic's
    curvature without its h^2 f''''/12 term) have a thousandth of the cubic's error or less (seen
    8.2e-5 -> 1.0e-7, 5.4e-6 -> 7.9e-9, 1.5e-4 -> 5.0e-8).  In the solved end blocks (ws_end_solve) the
    radii, lengths and angles are no worse than inside (the radii seen at 2e-3 to 0.3 of the inside's),
    where the cubic's radii are 8.5 times worse than its own inside."""
    lam = np.linspace(0.0, 2 * np.pi * turns, n)
    e = np.exp(k * lam)
    p = np.c_[np.cos(lam), np.sin(lam)] * e[:, None]
    r = compiled_solve(p, end_tangents="free", merge=[0, n - 3], maxiter=0)
    c = compiled_solve(p, end_tangents="cubic", maxiter=0)
    rho = np.sqrt(1 + k * k) * e
    er, ec = np.abs(r.rho / rho - 1), np.abs(c.rho / rho - 1)
    inside = slice(13, -13)
    assert er[inside].max() <= 1e-3 * ec[inside].max()
    assert np.r_[er[:12], er[-12:]].max() <= er[inside].max()  # knots 0 .. 11 solved, 12 held
    assert np.r_[ec[:13], ec[-13:]].max() > 5 * ec[inside].max()  # the cubic's boundary layer
    ed = np.abs(r.ds / (np.sqrt(1 + k * k) / k * np.diff(e)) - 1)
    assert np.r_[ed[:12], ed[-12:]].max() <= ed[12:-12].max()
    th = lam + np.arctan(1 / k)
    et = np.abs((r.theta - r.theta[0]) - (th - th[0]))
    assert np.r_[et[:13], et[-13:]].max() <= et[inside].max()


def test_small_splines_keep_the_cubic_start():
    p = _spiral(1000, 5, 0.05)  # 999 spans
    r = compiled_solve(p, end_tangents="free", merge=[0, len(p) - 3], maxiter=0)
    c = compiled_solve(p, end_tangents="cubic", maxiter=0)
    assert np.array_equal(r.u, c.u)


def test_not_a_knot_solve_verifies():
    """300 points, 3 turns: Newton's last step leaves rows above their rounding level (91 u T_i); the
    finish's chord step brings them to 1.6."""
    sp = ss.interpolate(_spiral(300, 3, 0.1))
    rep = ss.verify(sp)
    assert rep.verified, rep.message


def test_a_converged_start_takes_one_full_step_and_stops():
    """10^5 points of a 3-turn log spiral r = e^(k lambda): the start is converged (rows below Newton's
    floor), the finish takes one full step (ratio ~8e3 -> ~3) and no chord step after it.  A log spiral's
    radius of curvature is linear in arclength, so the not-a-knot spline through its points is the spiral
    itself: rho = sqrt(1 + k^2) e^(k lambda), arclength sqrt(1 + k^2) / k (e^(k lambda_b) - e^(k lambda_a)),
    tangent angle lambda + atan(1 / k)."""
    k = 0.1
    p = _spiral(100_000, 3, k)
    lam = np.linspace(0.0, 2 * np.pi * 3, len(p))
    mod = _module_or_reason("logspiral")[0]
    ss.interpolate(p[:50])
    mod._phase_times(True)
    sp = ss.interpolate(p)
    ph = mod._phase_times(False)
    chords = mod._resolves()
    assert sp.iterations == 0
    assert (ph[4], ph[5], chords) == (2, 1, 0), (ph[4], ph[5], chords)  # evaluations, LU solves, chord steps
    e = np.exp(k * lam)
    # the radii's forward error is that of a second difference over spans of 1.9e-4 of their length scale
    # (6.2e-8 here, the same before this start and stop: a conditioning, not a tolerance of the solve)
    np.testing.assert_allclose(sp.rho, np.sqrt(1 + k * k) * e, rtol=2e-7)
    np.testing.assert_allclose(sp.ds, np.sqrt(1 + k * k) / k * np.diff(e), rtol=1e-10)  # seen 2.0e-11
    th = lam + np.arctan(1 / k)
    np.testing.assert_allclose(sp.theta - sp.theta[0], th - th[0], rtol=0, atol=2e-11)  # seen 3.1e-12


def test_fall_back_to_the_cubic_start_solves_from_it():
    """Where Newton from the not-a-knot start fails, the solve runs again from the cubic's start
    (ws_solve_one).  The module's test hook takes the start from 3 spans and discards its outcome as a
    failure: the spline must then be, to the bit, the one solved from the cubic's start alone (the start's
    threshold above the spans), and differ from the one the not-a-knot start gives (its first residual)."""
    mod = _module_or_reason("logspiral")[0]
    p = _spiral(40, 1.5, 0.1)
    before = mod._nak_start_hook()
    try:
        mod._nak_start_hook(3, False)
        nak = ss.interpolate(p)
        mod._nak_start_hook(3, True)
        fell_back = ss.interpolate(p)
        mod._nak_start_hook(10**9, False)
        cubic = ss.interpolate(p)
    finally:
        mod._nak_start_hook(*before)
    assert mod._nak_start_hook() == before
    assert nak.residual_history[0] != cubic.residual_history[0]  # the hook's start was taken
    for name in ("rho", "ds", "theta"):
        assert np.array_equal(getattr(fell_back, name), getattr(cubic, name)), name
    assert fell_back.residual_history == cubic.residual_history
    assert fell_back.iterations == cubic.iterations


def test_a_last_newton_step_below_rounding_ends_the_solve():
    """10,000 points of the 20-turn log spiral r = e^(0.01 lambda) (bench_scaling's): one Newton step from the
    refined start (rows 3.5e-11) on fresh factors, whose evaluation estimates the rows' truncation at 3.6e-6
    of their rounding (<= WS_FINISH_TRUNC): the iterate is final, no finish step after it (before: a chord
    step and a third evaluation, for a rounding).  The spline is the spiral itself (its radius is linear in
    arclength): radii, lengths and angles against the closed form (seen 1.3e-11, 2.6e-12, 8.5e-14)."""
    k = 0.01
    p = _spiral(10_000, 20, k)
    lam = np.linspace(0.0, 2 * np.pi * 20, len(p))
    mod = _module_or_reason("logspiral")[0]
    ss.interpolate(p[:50])
    mod._phase_times(True)
    mod._resolves()
    sp = ss.interpolate(p)
    ph = mod._phase_times(False)
    chords = mod._resolves()
    assert sp.iterations == 1
    assert (ph[4], ph[5], chords) == (2, 1, 0), (ph[4], ph[5], chords)  # evaluations, LU solves, chord steps
    e = np.exp(k * lam)
    np.testing.assert_allclose(sp.rho, np.sqrt(1 + k * k) * e, rtol=1e-10)
    np.testing.assert_allclose(sp.ds, np.sqrt(1 + k * k) / k * np.diff(e), rtol=1e-11)
    th = lam + np.arctan(1 / k)
    np.testing.assert_allclose(sp.theta - sp.theta[0], th - th[0], rtol=0, atol=1e-12)


def test_refined_radii_no_worse_than_the_cubics_on_a_random_mesh():
    """2,000 points of a log spiral at uniformly random parameters (sorted): the mesh is not smooth, so the
    refinement's f'''' estimate is noise at some knots (ws_refine_radii skips knots whose spans' lengths differ
    by more than the shorter).  The start's worst radius (against the converged spline) stays the cubic's
    order (seen 1.7e-3 for both; without that guard 7.8e-3, and one more Newton step than from the cubic's
    start)."""
    n = 2000
    t = np.sort(np.random.default_rng(0).uniform(0.0, 1.0, n))
    t[0], t[-1] = 0.0, 1.0
    a = 6 * np.pi * t
    p = np.c_[np.cos(a), np.sin(a)] * np.exp(0.1 * a)[:, None]
    mod = _module_or_reason("logspiral")[0]
    sp = ss.interpolate(p)
    err = []
    before = mod._nak_start_hook()
    try:
        for spans in (1000, 10**9):  # the not-a-knot start, then the cubic's
            mod._nak_start_hook(spans, False)
            r = compiled_solve(p, end_tangents="free", merge=[0, n - 3], maxiter=0)
            err.append(np.abs(r.rho / sp.rho - 1).max())
    finally:
        mod._nak_start_hook(*before)
    assert err[0] <= 1.5 * err[1], err
