"""The minimal G1 Hermite clothoid (symspiral.numeric.g1_clothoid) and the clothoid starts made from it,
checked against G2lib (the ``Clothoids`` package, Bertolazzi–Frego's own library), mpmath and a
direct scan of the scalar equation."""

import warnings

import mpmath as mp
import numpy as np
import pytest

import symspiral as ss
from symspiral.errors import LoopWarning
from symspiral.numeric.g1_clothoid import g1_clothoid


def _g(A, d, f0, nodes=200):
    """g(A) = ∫_0^1 sin(φ0 + δt − A t(1−t)) dt by a 200-node rule (not the module's 40)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    t, w = (x + 1) / 2, w / 2
    return np.sin(f0[..., None] + d[..., None] * t - A[..., None] * t * (1 - t)) @ w


def test_the_bracket_holds_one_root():
    """The module's bracket: g changes sign exactly once on (0, 3(φ0+φ1)] for reduced end angles."""
    a = np.linspace(-np.pi, np.pi, 41)[1:-1]
    f0, f1 = (v.ravel() for v in np.meshgrid(a, a))
    keep = np.abs(f0 + f1) > 1e-9
    f0, f1 = f0[keep], f1[keep]
    sig, d = f0 + f1, f1 - f0
    frac = np.linspace(0, 1, 161)
    changes = []
    for k in range(0, len(sig), 64):  # in row blocks: 64 × 161 × 200 nodes at a time, not 1521 × 161 × 200
        s_, d_, f_ = sig[k:k + 64, None], d[k:k + 64, None], f0[k:k + 64, None]
        y = _g(3 * s_ * frac, np.repeat(d_, len(frac), 1), np.repeat(f_, len(frac), 1))
        changes.append(np.count_nonzero(np.sign(y[:, 1:]) != np.sign(y[:, :-1]), axis=1))
    changes = np.concatenate(changes)
    assert changes.shape == sig.shape and np.all(changes == 1)


def test_end_conditions_in_mpmath():
    """The fitted clothoid reaches p1 with tangent θ1: its end point integrated in mpmath at 30 digits."""
    rng = np.random.default_rng(11)
    mp.mp.dps = 30
    for _ in range(6):
        p0, p1 = rng.normal(size=2), rng.normal(size=2)
        t0, t1 = rng.uniform(-4, 4, 2)
        k0, k1, L, turn = (float(v[0]) for v in g1_clothoid(p0, t0, p1, t1))
        th = lambda s: t0 + k0 * s + (k1 - k0) * s * s / (2 * L)  # noqa: E731
        x = mp.quad(lambda s: mp.cos(th(s)), [0, L])
        y = mp.quad(lambda s: mp.sin(th(s)), [0, L])
        chord = np.hypot(*(p1 - p0))
        assert abs(float(x) + p0[0] - p1[0]) < 1e-12 * max(1, L) and abs(float(y) + p0[1] - p1[1]) < 1e-12 * max(1, L)
        assert abs(np.angle(np.exp(1j * (th(L) - t1)))) < 1e-12
        assert L > chord and abs(turn) < 2 * np.pi


def test_against_g2lib_random_inputs():
    Clothoids = pytest.importorskip("Clothoids")
    rng = np.random.default_rng(3)
    m = 2000
    P0, P1 = rng.normal(size=(m, 2)), rng.normal(size=(m, 2))
    T0, T1 = rng.uniform(-10, 10, m), rng.uniform(-10, 10, m)
    k0, k1, L, _ = g1_clothoid(P0, T0, P1, T1)
    for i in range(m):
        c = Clothoids.ClothoidCurve("peer")
        c.build_G1(*P0[i], T0[i], *P1[i], T1[i])
        # relative to the length (near-circles winding almost once are conditioned ~1e4: 1e-9)
        assert abs(c.length() - L[i]) <= 1e-9 * L[i]
        assert abs(c.kappa(0.0) - k0[i]) * L[i] <= 1e-9 and abs(c.kappa(c.length()) - k1[i]) * L[i] <= 1e-9


def test_hermite_interpolate_is_g2libs_minimal_clothoid():
    """304 seeded end-angle pairs in [-2.5, 2.5]²: interpolate's one clothoid span has G2lib's length."""
    Clothoids = pytest.importorskip("Clothoids")
    th = np.random.default_rng(24).uniform(-2.5, 2.5, size=(304, 2))
    th = np.vstack([th, [[2.081, 1.392], [-2.259, -0.870]]])  # the two cases that went astray before
    for a0, a1 in th:
        c = Clothoids.ClothoidCurve("peer")
        c.build_G1(0.0, 0.0, a0, 1.0, 0.0, a1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", LoopWarning)  # angles near ±2.5 make minimal clothoids of 3 chords
            sp = ss.interpolate([[0, 0], [1, 0]], kind="clothoid", end_tangents=(a0, a1))
        assert abs(sp.ds[0] - c.length()) <= 1e-10
        assert abs(sp.kappa[0] - c.kappa(0.0)) <= 1e-9 and abs(sp.kappa[1] - c.kappa(c.length())) <= 1e-9


def test_rough_random_walk_converges_without_loops():
    """A 60-point random walk with zig-zags (turns of -177° and +155° at points 44 and 45): the
    clothoid spline converges with no looping span (the cubic's tangents at the zig-zag points led
    to spans 44 and 51 winding once; solved again from the circle tangents there and the minimal G1
    clothoids), each span G2lib's minimal clothoid between its solved tangents."""
    P = np.cumsum(np.random.default_rng(5).normal(size=(60, 2)), 0)
    for end_tangents in ("cubic", "free"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", LoopWarning)
            sp = ss.interpolate(P, kind="clothoid", end_tangents=end_tangents)
        assert sp.converged and sp.residual <= 1e-10 and sp.warnings == ()
        assert np.abs(sp.position(sp.s) - P).max() <= 1e-9 * np.abs(P).max()
        chord = np.hypot(*np.diff(P, axis=0).T)
        assert np.all(sp.ds <= 2.5 * chord)
        k0, k1, L, _ = g1_clothoid(P[:-1], sp.theta[:-1], P[1:], sp.theta[1:])
        assert np.allclose(L, sp.ds, rtol=1e-8)  # every span is the minimal clothoid of its tangents
        Clothoids = pytest.importorskip("Clothoids")
        for i in (43, 44, 45, 50, 51, 52):
            c = Clothoids.ClothoidCurve("peer")
            c.build_G1(*P[i], sp.theta[i], *P[i + 1], sp.theta[i + 1])
            assert abs(c.length() - sp.ds[i]) <= 1e-9 * sp.ds[i]