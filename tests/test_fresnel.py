"""The clothoid chord in closed form (symspiral.special.fresnel) and per-span quadrature panels."""

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral.codegen.kernels import MAX_PANELS, family_kernels
from symspiral.errors import ConvergenceError
from symspiral.families.clothoid import FAMILY, QUADRATURE
from symspiral.special import fresnel
from symspiral.special.fresnel import C_SERIES_LIMIT, aux_fresnel, clothoid_moments, mp_clothoid_moments
from symspiral.symbolic.functions import CLOTHOID_MOMENTS

EPS = np.finfo(float).eps


def _quad_moments(b, c, dps=50):
    """M_0, M_1, M_2 by mpmath quadrature at ``dps`` digits (intervals of about half a turn)."""
    with mp.workdps(dps):
        b, c = mp.mpf(b), mp.mpf(c)
        pts = mp.linspace(0, 1, int((abs(b) + abs(c)) / 3) + 2)
        return tuple(mp.quad(lambda t: t**k * mp.expj(b * t + c * t * t / 2), pts) for k in range(3))


def _sample(n, seed):
    """(b, c) log-uniform over |b| ≤ 1e3, |c| ≤ 1e4 with both signs, exact zeros and the series switch."""
    rng = np.random.default_rng(seed)
    b = rng.choice([-1, 1], n) * 10 ** rng.uniform(-8, 3, n) * (rng.random(n) > 0.05)
    c = rng.choice([-1, 1], n) * 10 ** rng.uniform(-10, 4, n) * (rng.random(n) > 0.05)
    c[:4] = [C_SERIES_LIMIT, -C_SERIES_LIMIT, np.nextafter(C_SERIES_LIMIT, 9), 1e4]
    b[:4] = [-2.0, 1e3, 0.5, -1e3]
    return b, c


def test_mpmath_reference_is_mpmath_quadrature():
    """The erf reduction (the mpmath twin) against mpmath quadrature at 50 digits, incl. the line and circle."""
    pts = [(0.3, 0.2), (0.0, 0.0), (2.5, 0.0), (100.0, 1e-3), (-50.0, 200.0), (1.0, 1e-9), (-7.0, 9.0),
           (40.0, -300.0), (0.0, 1e-12)]
    with mp.workdps(50):
        for b, c in pts:
            q = _quad_moments(b, c)
            e = mp_clothoid_moments(b, c)
            for x, y in zip(q, e):
                assert abs(x - y) < mp.mpf(10) ** -45


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_moments_over_the_whole_range(backend):
    """F, M1, M2 (numpy and C) to the integral's own conditioning, (1 + |b| + |c|/2)·eps absolute (units of L),
    on both branches (series in c, Fresnel form) over |c| ≤ 1e4 and |b| ≤ 1e3."""
    b, c = _sample(400, 7)
    if backend == "numpy":
        got = [v for M in clothoid_moments(b, c) for v in (M.real, M.imag)]
    else:
        from symspiral.codegen.bundle import make_bundle

        bs, cs = sp.symbols("b c", real=True)
        k = make_bundle((bs, cs), {"m": sp.Matrix([f(bs, cs) for f in CLOTHOID_MOMENTS])}, "c", name="test_moments")
        if getattr(k, "backend", "") != "c":
            pytest.skip("no C compiler")
        got = list(k(b, c)["m"])
    worst = 0.0
    with mp.workdps(50):
        for i in range(len(b)):
            ref = [float(getattr(M, p)) for M in mp_clothoid_moments(b[i], c[i]) for p in ("real", "imag")]
            cond = 1.0 + abs(b[i]) + abs(c[i]) / 2
            worst = max(worst, max(abs(got[j][i] - ref[j]) for j in range(6)) / (cond * EPS))
    assert worst < 8.0, worst


def test_aux_fresnel_both_branches():
    x = np.r_[np.linspace(0, 3, 31), np.nextafter(3, 4), np.linspace(3.1, 12, 30), 50.0, 1e4]
    got = aux_fresnel(x)
    with mp.workdps(40):
        for xi, g in zip(x, got):
            X = mp.mpf(xi)  # squared in mpmath, not in float
            ref = complex(mp.expj(-(X * X + mp.pi / 4)) * mp.expj(mp.pi / 4) / 2 * mp.erfc(mp.expj(-mp.pi / 4) * X))
            assert abs(g - ref) <= 4e-15 * abs(ref)


def test_forms_derived_in_sympy():
    f = fresnel.derive_forms()
    assert f["phase_square"] == 0 and f["dt_dy"] == 0 and f["ode"] == 0 and f["ibp0"] == 0 and f["ibp1"] == 0
    # sympy's own antiderivative (Fresnel/erf form) and the auxiliary form used here agree with the twin
    b, c = sp.Symbol("b", real=True), sp.Symbol("c", positive=True)
    K = f["K_erfc"]
    for bv, cv in [(0.7, 5.0), (-3.0, 11.0), (20.0, 6.0)]:
        with mp.workdps(30):
            ref = mp_clothoid_moments(bv, cv)[0]
        ref = sp.Float(ref.real, 30) + sp.I * sp.Float(ref.imag, 30)
        for form in (f["fresnel"], f["fresnel_form"].replace(sp.Function("K"), K)):
            assert abs(complex((form.subs({b: sp.Float(bv, 30), c: sp.Float(cv, 30)}) - ref).evalf(30))) < 1e-25
    # the series in c: coefficient of c^k is (i t²/2)^k / k!
    t, cs = sorted(f["series"].free_symbols, key=lambda v: v.name != "t")
    assert sp.expand(f["series"] - sum((sp.I * cs * t**2 / 2) ** k / sp.factorial(k) for k in range(4))) == 0


def _spans(m, seed=3):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-3, 3, m), rng.uniform(-3, 3, m)
    L = rng.uniform(0.1, 3, m)
    a[:3], b[:3] = [1.0, 0.0, 2.0], [1.0, 0.0, -2.0]  # circle, line, symmetric inflection
    return a, b, L


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_closed_chord_matches_the_quadrature_chord(backend):
    """The declared closed form against the quadrature family it replaces: residuals and Jacobians to 1e-14·L."""
    a, b, L = _spans(60)
    rng = np.random.default_rng(1)
    args = (a, b, L, rng.uniform(-3, 3, 60), rng.uniform(-3, 3, 60), rng.normal(size=60), rng.normal(size=60))
    closed = family_kernels(FAMILY, backend).span(*args)
    quad = family_kernels(QUADRATURE, "numpy").span(*args)
    scale = np.maximum(L, 1.0)
    assert np.max(np.abs(closed["residual"] - quad["residual"]) / scale) < 1e-14
    assert np.max(np.abs(closed["jacobian"] - quad["jacobian"]) / scale**2) < 1e-13


def test_closed_chord_jacobian_against_finite_differences():
    a, b, L = _spans(20, seed=9)
    k = family_kernels("clothoid")
    assert k.method == "closed"
    th = np.zeros(20)
    J = k.span(a, b, L, th + 0.3, th, th, th)["jacobian"]
    x0 = [a, b, L]
    for j in range(3):
        h = 1e-6 * np.maximum(1, np.abs(x0[j]))
        up = [v + (h if i == j else 0) for i, v in enumerate(x0)]
        dn = [v - (h if i == j else 0) for i, v in enumerate(x0)]
        fd = (k.span(*up, th + 0.3, th, th, th)["residual"] - k.span(*dn, th + 0.3, th, th, th)["residual"]) / (2 * h)
        assert np.max(np.abs(fd - J[:, j])) < 1e-7


def test_partial_chord_of_a_clothoid_span():
    """curve(t) of the closed family against the quadrature family's partial chords."""
    a, b, L = _spans(8)
    t = np.linspace(0, 1, 8)
    c1 = family_kernels(FAMILY).curve(t, a, b, L)
    c2 = family_kernels(QUADRATURE).curve(t, a, b, L)
    assert np.max(np.abs(c1["x"] - c2["x"])) < 1e-14 * L.max() and np.max(np.abs(c1["y"] - c2["y"])) < 1e-14 * L.max()


def test_panels_are_chosen_per_span():
    k = family_kernels("lac:2")
    a = np.array([1.0, 1.0])
    b = np.array([1.2, 1.2])
    L = np.array([0.5, 60.0])  # one short span, one turning about 55 radians
    P = k.panels_per_span(a, b, L)
    assert P[0] == 1 and P[1] >= 32
    # the short span's chord is the same whether or not it is evaluated beside the long one
    alone = k.span(a[:1], b[:1], L[:1], 0.0, 0.0, 0.0, 0.0)["residual"]
    both = k.span(a, b, L, 0.0, 0.0, 0.0, 0.0)["residual"]
    assert np.array_equal(alone[:, 0], both[:, 0])


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_a_span_past_the_panel_cap_is_named(backend):
    k = family_kernels("lac:2", backend)
    m = 50
    a, b, L = np.ones(m), np.full(m, 1.1), np.full(m, 0.5)
    L[17] = 3.0 * MAX_PANELS  # turns about 2.9 · MAX_PANELS radians
    with pytest.raises(ConvergenceError, match=r"lac:2 span 17 .*more than 4096 panels"):
        k.span(a, b, L, 0.0, 0.0, 0.0, 0.0)
    # for Newton trial steps: NaN for that span only, the others as usual
    from symspiral.codegen.kernels import panel_cap_policy

    with panel_cap_policy("nan"):
        r = k.span(a, b, L, 0.0, 0.0, 0.0, 0.0)["residual"]
    assert np.isnan(r[:2, 17]).all() and np.isfinite(np.delete(r, 17, axis=1)).all()
    assert np.array_equal(np.delete(r, 17, axis=1), np.delete(k.span(a, b, 0.5 + 0 * L, 0.0, 0.0, 0.0, 0.0)["residual"], 17, axis=1))


def test_clothoid_spline_solves_with_the_closed_chord():
    """A clothoid spline through points sampled from an exact clothoid recovers its curvatures."""
    s = np.linspace(0, 3, 7)
    kap0, c = 0.2, 0.35  # κ(s) = kap0 + c s
    th = kap0 * s + c * s**2 / 2
    ss_ = np.linspace(0, 3, 3001)
    thh = kap0 * ss_ + c * ss_**2 / 2
    from scipy.integrate import cumulative_simpson

    x = cumulative_simpson(np.cos(thh), x=ss_, initial=0)
    y = cumulative_simpson(np.sin(thh), x=ss_, initial=0)
    pts = np.c_[x[::500], y[::500]]
    sp_ = ss.interpolate(pts, kind="clothoid", end_tangents=(th[0], th[-1]))
    assert sp_.converged
    kap = sp_.curvature(sp_.s)
    assert np.max(np.abs(kap - (kap0 + c * s))) < 1e-6


def test_memory_follows_the_nodes_used():
    """20,000 short spans beside one turning ~2,000 radians: the short ones stay on one panel, so the
    peak is tens of MB (one shared panel count would be 12 outputs × 32,768 nodes × 20,001 spans ≈ 63 GB)."""
    import tracemalloc

    k = family_kernels("lac:2")
    m = 20001
    a, b, L = np.ones(m), np.full(m, 1.1), np.full(m, 0.3)
    L[-1] = 2000.0
    tracemalloc.start()
    try:
        out = k.span(a, b, L, 0.0, 0.0, 0.0, 0.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert np.all(np.isfinite(out["residual"]))
    assert peak < 300e6, peak


def test_numpy_twins_share_one_evaluation_but_never_a_stale_one():
    tw = fresnel.NUMPY_TWINS
    b, c = np.array([0.3, 2.0]), np.array([0.1, 7.0])
    first = tw["clothoid_sin1"](b, c).copy()
    b[0] = 5.0  # the same array object, changed in place
    again = tw["clothoid_sin1"](b, c)
    assert again[0] != first[0] and again[1] == first[1]
    assert again[0] == clothoid_moments(5.0, 0.1)[1].imag
