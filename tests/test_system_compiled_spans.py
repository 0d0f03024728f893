"""The general Newton's span rows of a quadrature family by the compiled span kernel
(:meth:`symspiral.core.system.System._compiled_span`) against the general kernel's and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

import symspiral as ss
import symspiral.core.system as system
from symspiral.codegen import evaluation
from symspiral.codegen.whole_solve import compiled_available, compiled_span

AVAILABLE, WHY = compiled_available("lac:2")
needs_compiler = pytest.mark.skipif(not AVAILABLE, reason=f"compiled whole solve unavailable: {WHY}")

PROFILE = "a + (b - a)*t**2"  # the declared radius family of docs/families.md


def _points(m: int = 12):
    """An open arc of an ellipse (one turning sign: every span a radius span)."""
    u = np.linspace(0.3, 2.6, m)
    return np.c_[3.0 * np.cos(u), np.sin(u)]


def _sine(m: int = 14):
    x = np.linspace(0.0, 2.0 * np.pi, m)
    return np.c_[x, np.sin(x)]


def _kind(name: str) -> str:
    return ss.declare_family(radius=PROFILE).key if name == "profile" else name


def _both(prob, u):
    """System.evaluate at ``u`` with the compiled span kernel and with the general kernel."""
    out = []
    for flag in (True, False):
        old = system._COMPILED_SPANS
        system._COMPILED_SPANS = flag
        try:
            f, J = prob.system("c").evaluate(u)
        finally:
            system._COMPILED_SPANS = old
        out.append((f, J.toarray()))
    return out


@needs_compiler
@pytest.mark.parametrize("name", ["lac:2", "lac:-1", "lac:0.5", "profile"])
def test_rows_equal_the_general_kernels(name):
    """Residuals and Jacobian of a radius family's problem, at its start and at a point moved off it: the
    compiled rows within a few ulps of the general kernel's (both converged quadratures of one chord)."""
    prob = ss.build_problem(_points(), kind=_kind(name))
    assert compiled_span(prob.families[0]) is not None
    rng = np.random.default_rng(3)
    for u in (prob.u0, prob.u0 * (1.0 + 1e-3 * rng.standard_normal(prob.u0.shape))):
        (fc, Jc), (fg, Jg) = _both(prob, u)
        np.testing.assert_allclose(fc, fg, rtol=0, atol=1e-14 * max(1.0, np.abs(fg).max()))
        np.testing.assert_allclose(Jc, Jg, rtol=0, atol=1e-13 * max(1.0, np.abs(Jg).max()))


@needs_compiler
def test_mixed_rows_and_finite_differences():
    """A problem mixing ``lac:2`` and clothoid spans (the fit's mixed interpolants): the compiled rows
    equal the general ones, and their Jacobian is the residuals' central differences."""
    p = _sine()
    kinds = {3: "clothoid", 6: "clothoid", 9: "clothoid"}
    try:
        prob = ss.build_problem(p, kind="lac:2", span_kinds=kinds)
    except ss.InputError:
        pytest.skip("the sine's spans do not take lac:2 with these clothoids")
    fams = set(prob.families)
    assert fams == {"lac:2", "clothoid"}, fams
    u = prob.u0
    (fc, Jc), (fg, Jg) = _both(prob, u)
    np.testing.assert_allclose(fc, fg, rtol=0, atol=1e-14 * max(1.0, np.abs(fg).max()))
    np.testing.assert_allclose(Jc, Jg, rtol=0, atol=1e-13 * max(1.0, np.abs(Jg).max()))
    sysc = prob.system("c")
    fd = np.empty_like(Jc)
    for j in range(len(u)):
        h = 1e-6 * max(1.0, abs(u[j]))
        up, um = u.copy(), u.copy()
        up[j] += h
        um[j] -= h
        fd[:, j] = (sysc.evaluate(up)[0] - sysc.evaluate(um)[0]) / (2 * h)
    np.testing.assert_allclose(Jc, fd, rtol=0, atol=1e-6 * max(1.0, np.abs(Jc).max()))


@needs_compiler
def test_no_general_span_kernel_in_a_general_newton(monkeypatch):
    """The general Newton of a ``lac:2`` problem (the compiled whole solve declined: ``backend="c"``'s
    general path asked for) calls the general span kernel not once, and finds the interpolant that the
    general kernel finds (to the solve's tolerance)."""
    from symspiral.core.solver import _newton_on

    prob = ss.build_problem(_points(16), kind="lac:2")
    calls = []
    real = evaluation.FamilyKernels.span

    def counted(self, *args):
        calls.append(self.family.key)
        return real(self, *args)

    monkeypatch.setattr(evaluation.FamilyKernels, "span", counted)
    res = _newton_on(prob, prob.system("c"), prob.u0, tol=1e-12, maxiter=50, callback=None)
    assert res.converged and not calls
    monkeypatch.setattr(system, "_COMPILED_SPANS", False)
    ref = _newton_on(prob, prob.system("c"), prob.u0, tol=1e-12, maxiter=50, callback=None)
    assert ref.converged and calls
    np.testing.assert_allclose(res.x, ref.x, rtol=0, atol=1e-11 * np.abs(ref.x).max())


@needs_compiler
def test_a_value_that_is_not_finite_takes_the_general_kernel(monkeypatch):
    """Where the compiled kernel gives a value that is not finite (a span past its panel cap, a trial step
    out of the family's domain), those spans are evaluated by the general kernel, which names or NaNs
    them as before: here the compiled kernel forced to NaN gives the general rows exactly."""
    import symspiral.codegen.whole_solve as ws

    prob = ss.build_problem(_points(), kind="lac:2")
    (fg, Jg) = _both(prob, prob.u0)[1]
    real = ws.compiled_span

    def nan_kernel(family):
        kern = real(family)

        def span(X):
            r, j = kern(X)
            r = r.copy()
            r[0, 0] = np.nan
            return r, j

        return span

    monkeypatch.setattr(ws, "compiled_span", nan_kernel)
    fresh = ss.build_problem(_points(), kind="lac:2")  # (a new system: the kernel is looked up once per system)
    f, J = fresh.system("c").evaluate(fresh.u0)
    np.testing.assert_array_equal(f, fg)
    np.testing.assert_array_equal(J.toarray(), Jg)
