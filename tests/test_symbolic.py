"""Symbolic layer: the derivation against the paper's equations, mpmath and finite differences."""

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from symspiral import derive
from symspiral.codegen.bundle import make_bundle
from symspiral.codegen.kernels import family_kernels
from symspiral.numeric import special
from symspiral.symbolic import SYMBOLS, log1p_x

S = SYMBOLS
rng = np.random.default_rng(7)


def test_declared_forms_check_out():
    checks = derive("logspiral").verify()
    assert set(checks) == {"heading", "heading_double", "chord_quadrature", "chord_double", "chord_closed_form"}
    assert max(checks[k] for k in ("heading", "chord_quadrature", "chord_closed_form")) < 1e-20
    assert max(checks["heading_double"], checks["chord_double"]) < 1e-14  # a few ulps in double precision


def test_heading_derivative_is_curvature():
    d = derive("logspiral")
    lhs = sp.diff(d.heading, S["t"]) / S["L"]  # dθ/ds with s = L t
    plain = lhs.rewrite(sp.log)
    for _ in range(5):
        vals = {S["a"]: rng.uniform(0.5, 2), S["b"]: rng.uniform(0.5, 3), S["L"]: rng.uniform(0.2, 3), S["t"]: rng.uniform(0.05, 1)}
        assert abs((plain - d.curvature).evalf(30, subs=vals)) < 1e-25


def test_paper_eq7_8_equal_the_derived_chord():
    """Eqs. (7)-(8) as printed, with θ_i = 0, against the chord the toolkit uses."""
    d = derive("logspiral")
    a, b, L, t = S["a"], S["b"], S["L"], S["t"]
    dr = b - a
    th = d.heading
    g = lambda q: sp.exp(dr / L * q) * sp.Matrix([dr * sp.cos(q) + L * sp.sin(q), dr * sp.sin(q) - L * sp.cos(q)])
    paper = a * L / (L**2 + dr**2) * (g(th) - g(0))
    for _ in range(5):
        vals = {a: rng.uniform(0.5, 2), b: rng.uniform(0.5, 3), L: rng.uniform(0.2, 3), t: rng.uniform(0.05, 1)}
        for k in range(2):
            v1 = paper[k].rewrite(sp.log).evalf(30, subs=vals)
            v2 = d.chord[k].rewrite(sp.log).evalf(30, subs=vals)
            assert abs(v1 - v2) < 1e-25


def test_paper_eq10_is_a_multiple_of_the_angle_residual():
    """Eq. (10): Δs log(ρ_b/ρ_a) − Δθ Δρ = Δρ × (θ_a + φ − θ_b): same roots but the false branch Δρ = 0."""
    d = derive("logspiral")
    a, b, L = S["a"], S["b"], S["L"]
    dth = S["theta_b"] - S["theta_a"]
    eq10 = L * sp.log(b / a) - dth * (b - a)
    diff = sp.expand_log(sp.simplify((eq10 - (b - a) * d.residuals[2]).rewrite(sp.log)), force=True)
    assert sp.simplify(diff) == 0


def test_special_functions_against_mpmath():
    mp.mp.dps = 50
    xs = np.concatenate([[-0.9, -0.5, -0.1000001, -0.0999999, 0.0999999, 0.1000001, 0.5, 3.0, 20.0],
                         -np.logspace(-17, -1, 30), np.logspace(-17, -1, 30), [0.0]])
    for x in xs:
        for f, mf in ((special.log1p_x, special.mp_log1p_x), (special.dlog1p_x, special.mp_dlog1p_x)):
            ref = mf(mp.mpf(float(x)))
            got = float(f(np.array(x)))
            # 1e-15 relative (~4.5 ulp): dlog1p_x's formula branch (|x| >= 0.5) loses ~2 eps/|x|
            assert abs(got - ref) <= 1e-15 * abs(ref), (f.__name__, x, got, ref)


def test_symbolic_function_series_and_derivative():
    x = sp.Symbol("x")
    assert sp.series(log1p_x(x), x, 0, 3).removeO() == 1 - x / 2 + x**2 / 3
    assert log1p_x(0) == 1
    assert sp.simplify(sp.diff(log1p_x(x), x).rewrite(sp.log) - sp.diff(sp.log(1 + x) / x, x)) == 0


def _random_spans(m, near_circle=False):
    ra = rng.uniform(0.3, 3, m) * rng.choice([-1, 1], m)
    ratio = 1 + (rng.uniform(-1e-9, 1e-9, m) if near_circle else rng.uniform(-0.7, 2.0, m))
    rb = ra * ratio
    L = rng.uniform(0.1, 3, m)
    tha, thb = rng.uniform(-4, 4, m), rng.uniform(-4, 4, m)
    dx, dy = rng.uniform(-2, 2, m), rng.uniform(-2, 2, m)
    return ra, rb, L, tha, thb, dx, dy


@pytest.mark.parametrize("near_circle", [False, True])
def test_jacobian_against_finite_differences(near_circle):
    k = family_kernels("logspiral").span
    args = _random_spans(40, near_circle)
    J = k(*args)["jacobian"]
    for j in range(5):
        h = 1e-6 * np.maximum(1.0, np.abs(args[j]))
        up = list(args); dn = list(args)
        up[j] = args[j] + h
        dn[j] = args[j] - h
        fd = (k(*up)["residual"] - k(*dn)["residual"]) / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-7), j


def test_numpy_kernel_matches_mpmath_kernel():
    kn = family_kernels("logspiral", "numpy").span
    km = family_kernels("logspiral", "mpmath").span
    args = _random_spans(10)
    out = kn(*args)
    mp.mp.dps = 40
    for i in range(10):
        ref = km(*[mp.mpf(float(a[i])) for a in args])
        for name in ("residual", "jacobian"):
            got = out[name][..., i]
            r = np.array(ref[name].tolist(), dtype=float)
            assert np.allclose(got, r, rtol=1e-13, atol=1e-13 * np.abs(r).max())


def test_circle_is_the_limit():
    """Δρ → 0: the kernels are finite and continuous, and give the circle exactly at Δρ = 0."""
    k = family_kernels("logspiral").curve
    t = np.linspace(0, 1, 7)
    R, L = 1.7, 2.3
    exact = k(t, R, R, L)
    phi = L * t / R
    assert np.allclose(exact["x"], R * np.sin(phi), atol=1e-15)
    assert np.allclose(exact["y"], R * (1 - np.cos(phi)), atol=1e-15)
    near = k(t, R, R * (1 + 1e-12), L)
    assert np.allclose(near["x"], exact["x"], atol=1e-11) and np.allclose(near["y"], exact["y"], atol=1e-11)


def test_bundle_rejects_missing_arguments():
    x, y = sp.symbols("x y")
    with pytest.raises(ValueError, match="not arguments: y"):
        make_bundle((x,), {"f": x + y})


def test_derivation_is_inspectable():
    d = derive("logspiral")
    tex = d.latex()
    assert "log1p" in tex["heading"] or "log" in tex["heading"]
    assert d.jacobian.shape == (3, 5)
    # substituting numbers: heading of a span with ρ 1 -> 2 over L = 1 is log 2
    assert abs(float(d.evaluate(d.heading, a=1.0, b=2.0, L=1.0, t=1)) - np.log(2)) < 1e-15
