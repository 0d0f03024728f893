"""The fair step for every family (symspiral.core.fit_fair.fair_fit): the linearisation of a spline of
any family against finite differences of its exact chain; noisy held-out ellipses and sines at 3σ fitted
with kind = clothoid, auto, logspiral, lac, a declared family, with end tangents and closed, each with
no more curvature extrema than the exact curve and within tol (the reported distance and a brute-force
one), the requested family kept and the end conditions held."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.core import fit_fair as F
from symspiral.core.fit_points import _evaluate, _make_state
from test_fit_heldout import brute_distance, held_out, noisy_held_out

# a declared family: the curvature a cubic blend of the end values (monotone on each span)
BLEND = ss.declare_family(curvature="a + (b - a)*(3*t**2 - 2*t**3)", name="fair-test-blend")


@pytest.mark.parametrize("fam", ["clothoid", "logspiral", "lac:2", BLEND.key,
                                 "clothoid+lac:2", "clothoid+logspiral"])
def test_family_rows_match_finite_differences_of_the_chain(fam):
    # (a radius family beside clothoid spans: its knots there are curvature knots, the rows in κ alike)
    rng = np.random.default_rng(5)
    n, m = 6, 40
    kap, L = rng.uniform(0.5, 2.0, n + 1), rng.uniform(0.2, 1.0, n)
    fams = (fam,) * n if "+" not in fam else tuple(fam.split("+")[i % 3 != 1] for i in range(n))
    k, t = rng.integers(0, n, m), rng.uniform(0, 1, m)

    def points(kap, L, th0, p0):
        th, P = F.chain(kap, L, th0, p0, fams)
        st = _make_state(fams, kap, L, th, P, False)
        return _evaluate(st, st.u, k, t)["p"], th, P

    th0, p0 = 0.4, np.array([0.3, -0.2])
    c, th, P = points(kap, L, th0, p0)
    e = rng.normal(size=(m, 2))
    e /= np.hypot(*e.T)[:, None]
    J, V = F.family_rows(fams, kap, L, th, P, k, t, c, e)
    h = 1e-6
    for col in range(n + 5):
        dx = np.zeros(n + 5)
        dx[col] = h
        eps = dx[3]  # the scale: lengths times 1 + ε, curvatures over it (a point's fraction t unchanged)
        c2, _, _ = points((kap + dx[4:]) / (1 + eps), L * (1 + eps), th0 + dx[2], p0 + dx[:2])
        fd = np.einsum("mc,mc->m", e, c2 - c) / h
        # forward differences: O(h) truncation, against derivatives of order one
        assert np.allclose(J[:, col], fd, atol=5e-6 * max(1.0, np.abs(fd).max())), (fam, col)
    for i in range(n + 1):  # the turning's derivatives
        d = np.zeros(n + 1)
        d[i] = h
        th2, _ = F.chain(kap + d, L, th0, p0, fams)
        assert abs((th2[-1] - th[-1]) / h - V[i]) < 5e-6 * max(1.0, abs(V[i])), (fam, i)
    if fam == "clothoid":  # the general rows are the clothoid's closed forms
        assert np.allclose(J, F.sensitivity_rows(kap, L, th, P, k, t * L[k], c, e), atol=1e-8)


def _check(res, q, tol, ext, family=None):
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag, (res.max_distance / tol, d / tol)
    assert res.fairness["extrema"] <= ext, (res.fairness["extrema"], ext)
    assert not res.spline.warnings
    if family is not None:
        assert set(res.spline.families) == {family}


@pytest.mark.parametrize("kind", ["clothoid", "auto", "logspiral", BLEND.key])
def test_noisy_ellipse_each_kind(kind):
    q, closed, ext, tol = noisy_held_out(5, "ellipse", 400)
    res = ss.fit(q, tol, kind=kind, closed=closed)
    _check(res, q, tol, ext, None if kind == "auto" else kind)


def test_noisy_ellipse_log_aesthetic():
    q, closed, ext, tol = noisy_held_out(1, "ellipse", 400)
    res = ss.fit(q, tol, kind="lac", alpha=2.0, closed=closed)
    _check(res, q, tol, ext, "lac:2")


@pytest.mark.parametrize("kind", ["clothoid", "auto", BLEND.key])
def test_noisy_sine_each_kind(kind):
    q, closed, ext, tol = noisy_held_out(4, "sine", 400)
    res = ss.fit(q, tol, kind=kind, closed=closed)
    _check(res, q, tol, ext, None if kind == "auto" else kind)


# (lac:2 on an inflecting noisy sine, refused here before, takes clothoid spans at the inflections like the
# log spiral: tests/test_fit_families.py::test_radius_family_fit_with_clothoid_spans_at_inflections)


@pytest.mark.parametrize("kind", ["clothoid", "logspiral", BLEND.key])
def test_noisy_ellipse_with_end_tangents_keeps_them(kind):
    rng = np.random.default_rng(1)
    clean, closed, ext = held_out(rng, "ellipse", 600)
    sig = 1e-3 * float(np.hypot(*np.ptp(clean, axis=0)))
    q = clean + rng.normal(0, sig, clean.shape)
    tol = 3 * sig
    d0, d1 = clean[1] - clean[0], clean[-1] - clean[-2]
    ends = (float(np.arctan2(d0[1], d0[0])), float(np.arctan2(d1[1], d1[0])))
    res = ss.fit(q, tol, kind=kind, end_tangents=ends)
    _check(res, q, tol, ext, kind)
    th = np.asarray(res.spline.theta, float)
    for got, want in ((th[0], ends[0]), (th[-1], ends[1])):
        assert abs((got - want + np.pi) % (2 * np.pi) - np.pi) < 1e-9


def test_noisy_closed_superellipse_in_log_spirals():
    q, closed, ext, tol = noisy_held_out(4, "superellipse", 600)
    assert closed
    res = ss.fit(q, tol, kind="logspiral", closed=True)
    _check(res, q, tol, ext, "logspiral")
    assert res.fairness["max_jump"] < 1e-6 * float(np.max(np.abs(res.spline.curvature(res.spline.s))))
