"""Points of quadrature-chord spans from their tables on graded meshes (an end radius near the pole of the
curvature) against mpmath at 30 digits and the per-point rule; spans whose panels the tables' predicted
doublings choose, against mpmath; a declared family's pole test from its profile alone against the profile
sampled directly; the fair step's closure restoration of a closed lac:2 contour to round-off, kept for a repeat."""

import mpmath as mp
import numpy as np

import symspiral as ss
from symspiral.codegen import evaluation as ev
from symspiral.codegen.kernels import family_kernels
from symspiral.core import fit_fair as F
from test_fit_points import _lac2_chord


def _table(fk, a, b, L):
    ev._TABLES.clear()
    return ev._point_table(fk, a, b, L, ())


def test_graded_spans_points_from_their_tables_match_mpmath():
    fk = family_kernels("lac:2", "auto")
    rng = np.random.default_rng(11)
    n = 8
    a = rng.uniform(0.5, 3.0, n) * rng.choice([-1.0, 1.0], n)
    b = a * 10 ** rng.uniform(-11, -0.7, n)  # the end radius at t = 1 near zero
    a[::2], b[::2] = b[::2].copy(), a[::2].copy()  # and at t = 0 on every other span
    L = rng.uniform(0.02, 1.0, n)
    tab = _table(fk, a, b, L)
    assert not tab.uniform.any() and tab.series.all()  # every span graded, its series resolved
    idx = np.repeat(np.arange(n), 3)
    t = np.concatenate([[0.0, 1.0, 1.0 - 1e-9], rng.uniform(0, 1, 3 * n - 3)])
    z, dz = fk.chord_points(t, a, b, L, index=idx, derivatives=True)
    for k in range(len(t)):
        ex = _lac2_chord(a[idx[k]], b[idx[k]], L[idx[k]], t[k])
        assert max(abs(ex[c] - z[c, k]) for c in (0, 1)) < 4e-15 * L[idx[k]], k
    zr, dzr = fk._per_point(t, idx, a, b, L, (), True)  # a graded quadrature per point, as before the tables
    assert np.abs(z - zr).max() < 4e-15 * L.max()
    # the derivatives: as the per-point rule's within 1e-12 of the span's largest where the end radii's ratio
    # is above 1e-6 (nearer the pole ∂/∂a grows like 1/a, and both rules' agree with mpmath's differences only
    # to 1e-13 .. 1e-8 of it, the table's the nearer in 5 of the 6 spans of this set measured so)
    assert np.all(np.isfinite(dz))
    ratio = np.minimum(np.abs(a), np.abs(b)) / np.maximum(np.abs(a), np.abs(b))
    for i in np.flatnonzero(ratio > 1e-6):
        j = idx == i
        assert np.abs(dz[..., j] - dzr[..., j]).max() <= 1e-12 * np.abs(dzr[..., j]).max(), i


def test_predicted_doublings_resolve_turning_and_near_pole_uniform_spans():
    fk = family_kernels("lac:2", "auto")
    # a span turning about 13 radians, two whose end radius is a quarter to a third of the other (uniform
    # meshes whose series need 16-64 panels), a near circle
    a = np.array([1.0, 0.043, 0.156, 0.7])
    b = np.array([1.5, 0.156, 0.045, 0.71])
    L = np.array([16.0, 0.0225, 0.03, 0.5])
    tab = _table(fk, a, b, L)
    assert tab.uniform.all() and tab.series.all()
    assert tab.p[0] >= 16 and tab.p[1] >= 8 and tab.p[2] >= 8 and tab.p[3] == 1  # (1, 1, 1 panels to start)
    t = np.array([0.0, 0.13, 0.5, 0.999, 1.0, 0.3, 0.77, 0.01])
    idx = np.array([0, 0, 0, 0, 1, 1, 2, 3])
    z, _ = fk.chord_points(t, a, b, L, index=idx)
    for k in range(len(t)):
        ex = _lac2_chord(a[idx[k]], b[idx[k]], L[idx[k]], t[k])
        assert max(abs(ex[c] - z[c, k]) for c in (0, 1)) < 8e-15 * L[idx[k]], k


def test_declared_pole_test_from_the_profile_alone():
    # the package's lazy name first (its submodule loaded by its own path would be bound to the name
    # `derive`, not the function: symspiral.symbolic.poles does the same)
    from symspiral.symbolic import derive  # noqa: F401
    from symspiral.symbolic.derive import profile_derivation

    fam = ss.declare_family(radius="a + (b - a)*t**2", name="tables-test-profile")
    rng = np.random.default_rng(2)
    a, b = rng.uniform(-2, 2, 400), rng.uniform(-2, 2, 400)
    bad = profile_derivation(fam.key).pole_mask(a, b)
    tg = np.linspace(0, 1, 2001)[:, None]
    rho = a[None] + (b - a)[None] * tg**2  # the radius sampled directly: a zero inside, or a sign change
    zero = (rho.min(axis=0) <= 0) & (rho.max(axis=0) >= 0)
    assert np.array_equal(bad, zero)


def test_closure_of_a_closed_lac_contour_restored_to_round_off():
    u = np.linspace(0, 2 * np.pi, 13)[:-1]
    p = np.c_[2.0 * np.cos(u), np.sin(u)]
    sp = ss.interpolate(p, kind="lac:2", closed=True)
    kappa = 1.0 / np.asarray(sp.rho, float)
    L, th = np.asarray(sp.ds, float), np.asarray(sp.theta, float)
    rng = np.random.default_rng(1)
    k2 = kappa * (1 + 0.05 * rng.standard_normal(len(kappa)))  # a step's change of the knot curvatures
    k2[-1] = k2[0]
    geom = F._Geom(k2, L, th[0], np.asarray(sp.points, float)[0], True, None, sp.families)
    F._CLOSED.clear()
    before = np.max(np.abs(F._held(geom, rows=False)[0]))
    out = F._close(geom)
    after = np.max(np.abs(F._held(out, rows=False)[0]))
    assert before > 1e-3 and after < 1e-14
    assert F._close(geom) is out  # asked again for the same curve: the restoration kept
    assert np.max(np.abs(out.kappa - k2)) < 0.2 * np.max(np.abs(k2))


def test_kept_restorations_survive_an_eviction_between_lookup_and_read(monkeypatch):
    # another thread's _close evicting the entry between `key in _CLOSED` and `_CLOSED[key]` (simulated: the
    # membership test evicts it) must not raise KeyError out of the fair step; nor an eviction of the oldest
    # entry by another thread before this one pops it
    u = np.linspace(0, 2 * np.pi, 13)[:-1]
    sp = ss.interpolate(np.c_[2.0 * np.cos(u), np.sin(u)], kind="lac:2", closed=True)
    kappa = 1.0 / np.asarray(sp.rho, float)
    L, th = np.asarray(sp.ds, float), np.asarray(sp.theta, float)
    k2 = kappa * (1 + 1e-3 * np.random.default_rng(3).standard_normal(len(kappa)))
    k2[-1] = k2[0]
    geom = F._Geom(k2, L, th[0], np.asarray(sp.points, float)[0], True, None, sp.families)

    class Racing(dict):
        evict = False

        def __contains__(self, k):
            found = dict.__contains__(self, k)
            if self.evict:
                self.clear()  # evicted by another thread meanwhile
            return found

        def pop(self, k, *default):
            dict.pop(self, k, None)  # another thread popped it first
            return dict.pop(self, k, *default)

    cache = Racing()
    monkeypatch.setattr(F, "_CLOSED", cache)
    out = F._close(geom)
    cache.evict = True
    assert np.array_equal(F._close(geom).kappa, out.kappa)  # the kept one, or the same restoration again
    cache.evict = False
    dict.update(cache, {i: None for i in range(8)})  # full: the next restoration evicts the oldest
    again = F._close(F._Geom(k2 * (1 + 1e-9), L, th[0], np.asarray(sp.points, float)[0], True, None, sp.families))
    assert np.max(np.abs(F._held(out, rows=False)[0])) < 1e-14 and np.max(np.abs(F._held(again, rows=False)[0])) < 1e-14


def test_profile_derivation_names_a_profile_with_other_names():
    # the pole test's profile alone checks what derive checks first: a profile using a name other than t, a, b
    # and the span parameters is an InputError naming it (it was a TypeError from sympy's float conversion)
    import pytest
    import sympy as sp

    from symspiral.errors import InputError
    from symspiral.symbolic import derive  # noqa: F401
    from symspiral.symbolic.derive import profile_derivation

    c = sp.Symbol("c")
    ss.register_family(ss.Family(name="tables-test-extra", radius=lambda t, a, b: a + (b - a) * t + c * t * (1 - t)))
    with pytest.raises(InputError, match="uses c"):
        profile_derivation("tables-test-extra").pole_mask(np.array([1.0]), np.array([2.0]))


def test_integrals_before_each_panel_are_compensated_sums():
    """The tables' integrals before each panel (``cum``) against the exact (rational) sums of the panels'
    own integrals h c_0, on a lac:2 span turning about 490 radians (1,024 panels; its partial chords pass
    near zero, far below the panels' summed sizes): within u |S| + γ_k² Σ|x| of each, the bound of the
    compensated running sum (Ogita, Rump and Oishi's Sum2); a plain running sum misses it by hundreds of
    ulps.  And the span's points against mpmath at 50 digits: the sums add at most 2u |z| (≤ 2.2e-16 L),
    the partial panel's series its tail bound 2e-16 L, the panels' own rounding the rest (4e-16 L: measured
    at most 3.1e-16 L on such spans)."""
    from fractions import Fraction

    fk = family_kernels("lac:2", "auto")
    a, b, L = np.array([1.0]), np.array([1.2]), np.array([539.0])  # turning 2L/(a + b) = 490 radians
    tab = _table(fk, a, b, L)
    k = int(tab.p[0])
    assert tab.uniform[0] and tab.series[0] and k >= 512
    full = tab.C[:, :k, 0] / k  # each panel's integral h c_0 (uniform panels), as the builder forms it
    u = 2.0**-53
    for row in range(8):
        acc, mag = Fraction(0), 0.0
        worst = 0.0
        for i in range(k):
            bound = u * abs(float(acc)) + (i * u / (1 - i * u)) ** 2 * mag
            worst = max(worst, abs(Fraction(float(tab.cum[row, i])) - acc) / Fraction(bound or 1e-300))
            acc += Fraction(float(full[row, i]))
            mag += abs(float(full[row, i]))
        assert worst <= 1, (row, float(worst))
    t = np.array([1.0, 1.0 - 1e-9, 0.999, 0.6180339887, 0.25])
    z, _ = fk.chord_points(t, a, b, L, index=np.zeros(len(t), np.int64))
    with mp.workdps(50):  # the chord in closed form: in ρ (as test_fit_points._lac2_chord) θ = α (ρ − a) with
        # α = 2L/(b² − a²), dt = 2ρ dρ/(b² − a²), and ∫ ρ e^{iθ} dρ = e^{iθ} (ρ/(iα) + 1/α²)
        A, B, LL = mp.mpf(1), mp.mpf("1.2"), mp.mpf(539)
        kk = B * B - A * A
        al = 2 * LL / kk
        F = lambda p: mp.expj(al * (p - A)) * (p / (1j * al) + 1 / al**2)  # noqa: E731
        for j, tj in enumerate(t.tolist()):
            ex = LL * 2 / kk * (F(mp.sqrt(A * A + kk * mp.mpf(tj))) - F(A))
            assert max(abs(float(ex.real) - z[0, j]), abs(float(ex.imag) - z[1, j])) <= 4e-16 * 539.0, j
