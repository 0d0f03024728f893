"""Certificates of clothoid and quadrature-chord splines: Arb enclosures of the chord integrals."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import symspiral as ss

flint = pytest.importorskip("flint")
mpmath = pytest.importorskip("mpmath")
mp = mpmath.mp

from symspiral.verify import certify_quad as CQ  # noqa: E402
from symspiral.interval import mpf_to_arb  # noqa: E402
from symspiral.special import registry  # noqa: E402

PTS = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.6], [3.0, 0.3]])
S_CURVE = np.array([[0, 0], [1, 0.6], [2, 0.7], [3, 0.2], [4, -0.5], [5, -0.6], [6, -0.1]], float)


@pytest.fixture(autouse=True)
def _prec():
    old = flint.ctx.prec
    flint.ctx.prec = 200
    with mp.workprec(200):
        yield
    flint.ctx.prec = old


def _contains(ball, value) -> bool:
    """The Arb ball (arb or acb) contains the mpmath number."""
    z = mp.mpc(value)
    return bool(flint.acb(ball).contains(flint.acb(mpf_to_arb(z.real), mpf_to_arb(z.imag))))


# ---------------------------------------------------------------- the stable functions on balls
_REF = {  # the defining formulas in mpmath at 50 digits (removable singularity at 0 taken by limits)
    "log1p_x": lambda z, q: mp.log1p(z) / z,
    "dlog1p_x": lambda z, q: (1 / (1 + z) - mp.log1p(z) / z) / z,
    "expm1_x": lambda z, q: mp.expm1(z) / z,
    "dexpm1_x": lambda z, q: (mp.exp(z) - mp.expm1(z) / z) / z,
    "powm1_x": lambda z, q: mp.expm1(q * mp.log1p(z)) / (q * z),
    "dpowm1_x": lambda z, q: (mp.exp((q - 1) * mp.log1p(z)) - mp.expm1(q * mp.log1p(z)) / (q * z)) / z,
}


@pytest.mark.parametrize("name", sorted(_REF))
@pytest.mark.parametrize("q", [-1.0, 0.5, 3.25, -7.0])
def test_stable_functions_enclose_mpmath_at_50_digits(name, q):
    fn = registry.get(name).acb  # the record's complex-ball form
    two = name.startswith(("powm1", "dpowm1"))
    for z in [1e-30, -3e-9, 0.01, -0.1 + 0.05j, 0.3, 0.7 - 0.2j, -0.6, 4.0, 0.12 + 0.0j]:
        with mp.workdps(200):  # the formulas cancel near 0: 200 digits leave 50 at z = 1e-30
            ref = _REF[name](mp.mpc(z), mp.mpf(q))
        arg = flint.acb(z)
        got = fn(arg, flint.arb(q)) if two else fn(arg)
        assert got.is_finite() and _contains(got, ref), (name, z, got, ref)
        assert float(abs(got).rad()) < 1e-50 * max(1.0, float(abs(ref)))  # tight at a point


@pytest.mark.parametrize("name", sorted(_REF))
def test_stable_functions_on_balls_through_zero(name):
    """A ball around the removable singularity (the series branch) encloses every value in it."""
    fn = registry.get(name).acb  # the record's complex-ball form
    two = name.startswith(("powm1", "dpowm1"))
    q = 0.5
    ball = flint.acb(flint.arb(0, 0.3), flint.arb(0, 0.1))
    got = fn(ball, flint.arb(q)) if two else fn(ball)
    assert got.is_finite()
    rng = np.random.default_rng(1)
    for _ in range(20):
        z = complex(rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.1))
        with mp.workdps(120):
            assert _contains(got, _REF[name](mp.mpc(z), mp.mpf(q)))
    # a ball through 0 reaching |z| ≥ 1/2 has no bound here: the integrator must subdivide
    wide = flint.acb(flint.arb(0, 0.9))
    assert not (fn(wide, flint.arb(q)) if two else fn(wide)).is_finite()


# ---------------------------------------------------------------- span enclosures
def _mp_span(family, args, dps=50):
    """Residuals and Jacobian of the span in mpmath: mpmath.quad of the derived integrals (the special
    functions replaced by their defining formulas and integrals)."""
    import sympy as sp

    from symspiral.symbolic import derive
    from symspiral.symbolic.functions import plain

    d = derive(family)
    exprs = [plain(e) for e in list(d.residuals) + list(d.jacobian)]
    f = sp.lambdify(list(d.args), exprs, modules="mpmath")
    with mp.workdps(dps + 20):
        return [mp.mpf(v) for v in f(*(mp.mpf(float(a)) for a in args))]  # doubles: exact


@pytest.mark.parametrize("family,args", [
    ("clothoid", (0.4, -1.3, 1.7, 0.3, 0.1, 1.2, 0.4)),
    ("clothoid", (0.0, 0.0, 1.1, 0.0, 0.0, 1.0, 0.0)),  # the straight line: c = b = 0
    ("lac:0.5", (0.8, 2.5, 1.4, 0.2, 1.0, 1.0, 0.5)),
    ("lac:0.5", (-0.8, -2.5, 1.4, 0.2, 1.0, 1.0, 0.5)),  # the mirror image (turning right)
    ("lac:0", (1.5, 0.7, 1.0, -0.3, 0.5, 0.8, 0.2)),
])
def test_span_enclosure_contains_the_50_digit_values(family, args):
    func, why = CQ.span_evaluator(family)
    assert func is not None, why
    out = func(*(flint.arb(a) for a in args))
    ref = _mp_span(family, args)
    for k, (o, r) in enumerate(zip(out, ref)):
        if type(o) is int:
            assert abs(float(r)) == 0.0
            continue
        assert _contains(o, r), (k, o, r)
        bits = 190 if k < 3 else CQ.JAC_BITS - 10
        assert float(o.rad()) < 2.0 ** -bits * max(1.0, abs(float(r))), (k, o)


def test_span_enclosure_over_a_box_contains_every_point_jacobian():
    """Over a box of the unknowns the enclosure holds the Jacobian at every point (J(X), not J(c))."""
    c = (0.8, 2.5, 1.4, 0.2, 1.0, 1.0, 0.5)
    r = 1e-3
    func, _ = CQ.span_evaluator("lac:0.5")
    box = [flint.arb(v, r * abs(v)) if k < 5 else flint.arb(v) for k, v in enumerate(c)]
    out = func(*box)
    rng = np.random.default_rng(3)
    for _ in range(3):
        pt = [v * (1 + r * rng.uniform(-1, 1)) if k < 5 else v for k, v in enumerate(c)]
        pt = [float(flint.arb(v).mid()) if k >= 5 else v for k, v in enumerate(pt)]
        ref = _mp_span("lac:0.5", pt, dps=30)
        for o, v in zip(out, ref):
            if type(o) is not int:
                assert _contains(o, v)
    # the box's Jacobian is genuinely wider than the point's
    point = func(*(flint.arb(v) for v in c))
    assert float(out[3].rad()) > 1e3 * float(point[3].rad())


# ---------------------------------------------------------------- certified splines
def _edit(spline, key, index, rel):
    d = json.loads(spline.to_json())
    d[key][index] *= 1 + rel
    return ss.Spline.from_json(json.dumps(d))


@pytest.mark.parametrize("kind,pts", [("clothoid", PTS), ("auto", S_CURVE), ("lac:0.5", PTS)])
def test_quadrature_and_clothoid_splines_are_certified(kind, pts):
    sp = ss.interpolate(pts, kind=kind, tol=1e-14)
    fams = set(sp.families)
    if kind == "auto":
        assert fams == {"logspiral", "clothoid"}  # a mixed spline
    rep = ss.verify(sp, dps=40, certify=True)
    assert rep.certified and rep.verified, rep.message
    assert rep.certified_digits >= 12 and rep.box_radius < 1e-30
    # the same file with one value changed by 1e-9: a solution is still proved, but not the stored one
    bad = ss.verify(_edit(sp, "theta", 1, 1e-9), dps=40, certify=True)
    assert not bad.verified  # certified: the proof of the exact solution, which the stored values miss
    assert bad.certified_digits is not None and bad.certified_digits < 12, bad.message


def test_without_python_flint_the_report_says_what_is_missing(monkeypatch):
    sp = ss.interpolate(PTS, kind="clothoid")
    monkeypatch.setitem(sys.modules, "flint", None)  # import flint raises ImportError
    rep = ss.verify(sp, dps=30, certify=True)
    assert rep.converged and not rep.certified
    assert "python-flint" in rep.message and "symspiral[certify]" in rep.message


def test_the_mpmath_engine_says_it_needs_arb():
    rep = ss.verify(ss.interpolate(PTS, kind="lac:0.5"), dps=30, certify=True, engine="mpmath")
    assert rep.converged and not rep.certified and "python-flint" in rep.message


# ---------------------------------------------------------------- the sympy -> Arb translation
def test_piecewise_on_balls_never_compares_complex_numbers():
    """A condition is decided on balls (three-valued): a ball across it joins both branches, a
    complex ball gives no decision, and nothing raises (python-flint's ``acb < acb`` does)."""
    import sympy as sp

    x = sp.Symbol("x", real=True)
    f = CQ._lambdify([x], sp.Piecewise((x, x > 0), (-2 * x, sp.Ne(x, 0)), (7, True)))
    with pytest.raises(TypeError):  # what the generated code must never do
        _ = flint.acb(1) > 0
    assert _contains(f(flint.acb(0.5)), 0.5) and float(f(flint.acb(0.5)).rad()) == 0
    assert _contains(f(flint.acb(-0.5)), 1.0)
    assert _contains(f(flint.acb(0)), 7)
    across = f(flint.acb(flint.arb(0, 0.1)))  # both sides of 0: every branch that may be taken
    for v in (0.1, 0.2, 7):
        assert _contains(across, v)
    z = f(flint.acb(1, 1))  # a complex argument: no ordering, the union of the possible branches
    assert _contains(z, mp.mpc(1, 1)) and _contains(z, mp.mpc(-2, -2))


def test_constants_are_made_at_the_working_precision():
    """π, e in the printed code are balls of the current precision, not of the moment of printing
    (a 53-bit π capped the sine transition's chord at 1e-17)."""
    import sympy as sp

    x = sp.Symbol("x", real=True)
    f = CQ._lambdify([x], sp.sin(2 * sp.pi * x) / (2 * sp.pi) + sp.E)
    flint.ctx.prec = 400
    got = f(flint.acb(flint.arb(1) / 3))
    with mp.workprec(450):
        ref = mp.sin(2 * mp.pi / 3) / (2 * mp.pi) + mp.e
        assert _contains(got, ref) and float(abs(got).rad()) < 2.0 ** -390


def test_branch_cut_functions_take_the_analytic_flag():
    """∫_0^1 √t dt = 2/3 and ∫_0^1 log(t + 1/100) dt: the branch point at the end of the path (or
    near it) is handled by subdivision, not integrated across."""
    import sympy as sp

    t, an = sp.Symbol("t", positive=True), sp.Symbol("_an")
    c, d = mp.mpf(1) / 100, mp.mpf(101) / 100
    for expr, exact in [(sp.sqrt(t), mp.mpf(2) / 3),
                        (sp.log(t + sp.Rational(1, 100)), d * mp.log(d) - c * mp.log(c) - 1)]:
        g = CQ._lambdify([t, an], expr)
        got = flint.acb.integral(lambda x, a: g(x, a), 0, 1)
        assert got.is_finite() and _contains(got, exact), (expr, got)
        assert float(abs(got).rad()) < 1e-40


def test_functions_without_a_ball_version_are_named():
    import sympy as sp

    t, a = sp.symbols("t a", real=True)
    assert CQ.not_certifiable([sp.gamma(t) + sp.sin(t), sp.besselj(0, t) * a]) == ["besselj", "gamma"]
    assert CQ.not_certifiable([sp.Piecewise((sp.atan(t), t > 0), (sp.atanh(t), True)), sp.sqrt(t) ** a]) == []


def test_a_heading_without_closed_form_is_enclosed_by_nested_integration():
    """A heading left as ``L ∫_0^t κ dτ`` (no closed form) inside the chord's integrand: the inner
    integral is enclosed on every call, and the span's balls hold the 50-digit values of the same
    profile with its closed-form heading (mpmath quadrature), at a point and over a box."""
    import sympy as sp

    from symspiral.families import Family

    tau = sp.Dummy("tau")

    def prof(t, a, b):
        return a + (b - a) * (t - sp.sin(2 * sp.pi * t) / (2 * sp.pi))

    ss.register_family(Family(name="cq-nested-sine", curvature=prof, chord_method="quadrature",
                              heading=lambda t, a, b, L: L * sp.Integral(prof(tau, a, b), (tau, 0, t))))
    ss.register_family(Family(name="cq-closed-sine", curvature=prof))
    func, why = CQ.span_evaluator("cq-nested-sine")
    assert func is not None, why
    c = (0.4, 1.3, 1.7, 0.3, 0.1, 1.2, 0.4)
    ref = _mp_span("cq-closed-sine", c)
    out = func(*(flint.arb(v) for v in c))
    for k, (o, r) in enumerate(zip(out, ref)):
        if type(o) is not int:
            assert _contains(o, r), (k, o, r)
            assert float(o.rad()) < 2.0 ** -(185 if k < 3 else CQ.JAC_BITS - 10) * max(1.0, abs(float(r)))
    box = [flint.arb(v, 1e-6 * abs(v)) if k < 5 else flint.arb(v) for k, v in enumerate(c)]
    wide = func(*box)
    for o, r in zip(wide, ref):
        if type(o) is not int:
            assert _contains(o, r) and float(o.rad()) < 1e-3
