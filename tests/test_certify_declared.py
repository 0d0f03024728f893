"""Declared families with elementary profiles: verified at the working precision and certified.

Each family below is declared the way a user would (a curvature or radius profile in t, a, b), solved
on 8 points of a convex spiral, verified at 50 digits and certified with Arb's rigorous integration
of the chord integrals (:mod:`symspiral.certify_quad`).  Independent truth: the span enclosures
against mpmath's tanh–sinh quadrature of the derived integrals at 60 digits, and the certified box
against a 60-digit solution computed without python-flint (mpmath quadrature, no Arb).
"""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral.families import Family

flint = pytest.importorskip("flint")
import mpmath  # noqa: E402

mp = mpmath.mp

from symspiral.verify import certify_quad as CQ  # noqa: E402
V = importlib.import_module("symspiral.verify")  # the module (ss.verify is the function)
from symspiral.verify.assembly import arb_span_evaluator  # noqa: E402
from symspiral.verify.interval import mpf_to_arb  # noqa: E402

_third = sp.Rational(1, 3)


def _radius_quadratic_heading(t, a, b, L):
    """θ − θ_a = L ∫ dτ / (a + (b − a) τ²): arctan or artanh by the sign of a(b − a) (declared,
    and checked against the integral by the derivation)."""
    c = b - a
    return L * sp.Piecewise((sp.atan(t * sp.sqrt(c / a)) / (a * sp.sqrt(c / a)), a * c > 0),
                            (sp.atanh(t * sp.sqrt(-c / a)) / (a * sp.sqrt(-c / a)), a * c < 0),
                            (t / a, True))


#: name -> declaration; one per class of elementary profile (names unique to this file: the
#: evaluators are cached by family key)
DECLARED = {
    "decl-bloss": dict(curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)),
    "decl-quintic": dict(curvature=lambda t, a, b: a + (b - a) * (10 * t**3 - 15 * t**4 + 6 * t**5)),
    "decl-sine": dict(curvature=lambda t, a, b: a + (b - a) * (t - sp.sin(2 * sp.pi * t) / (2 * sp.pi))),
    "decl-exp": dict(curvature=lambda t, a, b: a * sp.exp(t * sp.log(b / a)), positive_only=True),
    "decl-radius-quadratic": dict(radius=lambda t, a, b: a + (b - a) * t**2, heading=_radius_quadratic_heading,
                                  chord_method="quadrature"),
    "decl-rational": dict(curvature=lambda t, a, b: (a + (2 * b - a) * t) / (1 + t), chord_method="quadrature"),
    "decl-sqrt": dict(curvature=lambda t, a, b: sp.sqrt(a**2 + (b**2 - a**2) * t), positive_only=True,
                      chord_method="quadrature"),
    "decl-power": dict(curvature=lambda t, a, b: (a**_third + (b**_third - a**_third) * t) ** 3, positive_only=True,
                       chord_method="quadrature"),
}
for _name, _decl in DECLARED.items():
    ss.register_family(Family(name=_name, **_decl))

_s = np.linspace(0.0, 2.2, 8)
POINTS = np.c_[np.cos(_s), np.sin(_s)] * np.exp(0.25 * _s)[:, None]  # curvature positive throughout


@pytest.fixture(scope="module")
def splines():
    return {}


def _spline(cache, name):
    if name not in cache:
        spl = ss.interpolate(POINTS, kind=name, tol=1e-14)
        assert spl.converged
        cache[name] = spl
    return cache[name]


def _contains(ball, value) -> bool:
    with mp.workdps(80):  # mp.mpf() would round a 60-digit value to the default precision
        return bool(flint.arb(ball).contains(mpf_to_arb(mp.mpf(value))))


def _mp_span(name, args, dps=60):
    """The span's residuals and Jacobian in mpmath: tanh–sinh quadrature of the derived integrals."""
    from symspiral.symbolic import derive
    from symspiral.symbolic.functions import plain

    d = derive(name)
    exprs = [plain(e) for e in list(d.residuals) + list(d.jacobian)]
    f = sp.lambdify(list(d.args), exprs, modules="mpmath")
    with mp.workdps(dps):
        return [mp.mpf(v) for v in f(*(mp.mpf(float(a)) for a in args))]


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_span_enclosures_contain_the_mpmath_values(name):
    """At a point and over a box of the unknowns, the balls hold mpmath's 60-digit values."""
    func, why = arb_span_evaluator(name)
    assert func is not None, why
    c = (0.9, 0.7, 0.45, 0.3, 0.1, 0.4, 0.2)  # a, b, L, θa, θb, dx, dy (doubles: exact)
    ref = _mp_span(name, c)
    old = flint.ctx.prec
    flint.ctx.prec = 200
    try:
        out = func(*(flint.arb(v) for v in c))
        for k, (o, r) in enumerate(zip(out, ref)):
            if type(o) is int:
                assert abs(float(r)) < 1e-55, (k, r)
                continue
            assert _contains(o, r), (name, k, o, r)
            bits = 180 if k < 3 else CQ.JAC_BITS - 10  # the residuals to the working precision
            assert float(o.rad()) < 2.0 ** -bits * max(1.0, abs(float(r))), (name, k, o)
        r = 1e-4  # a box: the enclosure holds the values at its corners
        box = [flint.arb(v, r * abs(v)) if k < 5 else flint.arb(v) for k, v in enumerate(c)]
        out = func(*box)
        corner = [float(flint.arb(v * (1 + r * s)).mid()) if k < 5 else v
                  for k, (v, s) in enumerate(zip(c, (1, -1, 1, -1, 1, 1, 1)))]
        for o, v in zip(out, _mp_span(name, corner, dps=30)):
            if type(o) is not int:
                assert _contains(o, v)
    finally:
        flint.ctx.prec = old


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_declared_family_verifies_and_certifies(name, splines):
    spl = _spline(splines, name)
    rep = ss.verify(spl, dps=50, certify=True)
    assert rep.verified and rep.certified, rep.message
    assert rep.residual <= 1e-50 and rep.quadrature_error <= 1e-50  # the working precision
    assert rep.box_radius < 1e-45 and rep.certified_digits >= 12


#: four of the points (three spans), for the properties that need no more: each span's high-precision
#: quadratures dominate these tests' time
FEW = POINTS[::2]


def _gap(rep, ref, points=POINTS):
    """Largest relative distance (in the verifier's units w) between two high-precision solutions."""
    scale = float(np.mean(np.hypot(*np.diff(points, axis=0).T)))
    with mp.workdps(90):
        w = V._weights(rep.unknowns, rep.solution, scale)
        return max(abs(a - b) / wj for a, b, wj in zip(ref.solution, rep.solution, w))


@pytest.mark.parametrize("name", ["decl-sine", "decl-radius-quadratic", "decl-sqrt"])
def test_certified_box_contains_the_80_digit_solution(name, splines):
    """The box certified around the 50-digit solution holds the solution found at 80 digits."""
    spl = _spline(splines, name)
    rep = ss.verify(spl, dps=50, certify=True)
    assert rep.certified, rep.message
    ref = ss.verify(spl, dps=80)
    assert ref.verified and ref.residual < 1e-80, ref.message
    gap = _gap(rep, ref)
    assert 0 < gap <= rep.box_radius + 1e-78, (float(gap), rep.box_radius)


def test_certified_box_contains_a_solution_found_without_arb(monkeypatch):
    """The Arb-certified box holds the solution Newton finds at 60 digits with mpmath's own
    quadrature (python-flint hidden): two quadratures, one zero."""
    spl = ss.interpolate(FEW, kind="decl-rational", tol=1e-14)
    rep = ss.verify(spl, dps=50, certify=True)
    assert rep.certified, rep.message
    V._span_evaluator.cache_clear()
    monkeypatch.setitem(sys.modules, "flint", None)  # import flint raises ImportError
    try:
        ref = ss.verify(spl, dps=60)
    finally:
        monkeypatch.undo()
        V._span_evaluator.cache_clear()  # the evaluators built without Arb are not kept
    assert ref.verified and ref.quadrature_error < 1e-60, ref.message
    # the box's relative radius, plus the 60-digit reference's own error (residual ~1e-60)
    assert 0 < _gap(rep, ref, FEW) <= rep.box_radius + 1e-59, (float(_gap(rep, ref, FEW)), rep.box_radius)


def test_without_python_flint_the_sine_transition_verifies_but_is_not_certified(monkeypatch):
    """mpmath quadrature taken to the working precision (its error estimate checked): the Newton
    iteration reaches the working precision; without Arb nothing is certified, and the report says so."""
    spl = ss.interpolate(FEW, kind="decl-sine", tol=1e-14)
    V._span_evaluator.cache_clear()
    monkeypatch.setitem(sys.modules, "flint", None)
    try:
        rep = ss.verify(spl, dps=30, certify=True)
    finally:
        monkeypatch.undo()
        V._span_evaluator.cache_clear()
    assert rep.converged and rep.residual <= 1e-30 and 0 < rep.quadrature_error <= 1e-30, rep.message
    assert not rep.certified and "python-flint" in rep.message


# ---------------------------------------------------------------- functions without a ball version
def test_a_profile_with_gamma_is_reported_not_certifiable():
    """A profile with Γ (no ball version here): verified in mpmath, the certificate names Γ, no exception."""
    g = sp.gamma(_third) / 10
    ss.register_family(Family(name="decl-gamma", curvature=lambda t, a, b: a + (b - a) * (t + g * t * (1 - t))))
    spl = ss.interpolate(FEW, kind="decl-gamma", tol=1e-14)
    rep = ss.verify(spl, dps=30, certify=True)
    assert rep.converged and rep.digits >= 12, rep.message
    # the verdict: a requested certificate that fails leaves the spline unverified; without
    # certify=True the residual rows within their rounding bound verify it
    assert not rep.certified and not rep.verified
    assert "not certifiable: gamma" in rep.message, rep.message
    assert ss.verify(spl, dps=30).verified


def test_a_profile_with_besselj_is_named_not_a_crash():
    ss.register_family(Family(name="decl-bessel", chord_method="quadrature",
                              curvature=lambda t, a, b: a + (b - a) * sp.besselj(1, t) / sp.besselj(1, 1)))
    func, why = CQ.span_evaluator("decl-bessel")
    assert func is None and why.startswith("not certifiable: besselj")
    assert arb_span_evaluator("decl-bessel") == (None, why)
