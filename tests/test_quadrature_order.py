"""The compiled quadrature of a declared family with a polynomial heading: one Gauss–Legendre rule per
span whose order comes from an a priori bound (``whole_solve_quadrature.h``, ``ws_poly_order``), the
finish left out when Newton's last step already contracted below the rows' rounding, and the loop
check's turning taken from the heading's coefficients where they show it monotone.

Independent truth: the chord integral in mpmath at 40 digits (``mp.quad`` of the derived heading,
checked dθ/dt = Lκ by ``derive``), the n-node Gauss–Legendre sum computed in mpmath from the
Legendre polynomial's roots (not numpy's rule), the verdict's backward error of the stored doubles
at 30 digits (:func:`symspiral.verify`), and :func:`symspiral.diagnostics.span_turning`.  The families
are declared here; none is shipped.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral.codegen import whole_solve as ws
from symspiral.families import Family, register_family

FAMILIES = {
    # a quintic smoothstep transition (degree-6 heading) and a cubic one with a curvature bump
    "oq_quintic": Family(name="oq_quintic", curvature=lambda t, a, b: a + (b - a) * (10 * t**3 - 15 * t**4 + 6 * t**5)),
    "oq_bump": Family(name="oq_bump", curvature=lambda t, a, b: a + (b - a) * t + 4 * (a + b) * t * (1 - t)),
}


def _module(name):
    register_family(FAMILIES[name])
    mod, why = ws._module_or_reason(name)  # private: the loaded module itself (its span kernel)
    if mod is None:
        pytest.skip(f"no compiled solve for {name}: {why}")
    return mod


def _orders(name, a, b, L):
    """The bound's order per span, recomputed here from the derived heading's coefficients (sympy) and
    the bound's constants; 0 where the bound asks for more than the one-rule maximum."""
    from symspiral.symbolic import derive

    d = derive(FAMILIES[name])
    S = d.symbols
    co = ws._heading_coefficients(d.heading, S["t"])
    f = sp.lambdify((S["a"], S["b"], S["L"]), co, "numpy")
    c = np.array([np.broadcast_to(v, np.shape(a)) for v in f(a, b, L)], float)
    rho = np.array(ws._BOUND_RHO)
    R = 0.5 * (rho + 1 / rho)
    C = np.log(32 / 15) - np.log(rho**2 - 1) - np.log(ws._BOUND_EPS)
    S_ = sum(np.abs(c[k])[:, None] * R[None, :] ** k for k in range(1, len(co)))
    n = np.maximum(np.ceil(((S_ + C) / (2 * np.log(rho))).min(axis=1)), 0) + 1  # the theorem's n + 1 nodes
    return np.where(n <= ws._BOUND_MAX_NODES, n, 0).astype(int), d


def _gauss_legendre_mp(n):
    """Nodes and weights of the n-node rule on [0, 1] at the working precision (Newton on P_n)."""
    x0, _ = np.polynomial.legendre.leggauss(n)
    xs, ws_ = [], []
    for g in x0:
        x = mp.mpf(g)
        for _ in range(8):
            p, q = mp.legendre(n, x), mp.legendre(n - 1, x)
            dp = n * (x * p - q) / (x**2 - 1)
            x -= p / dp
        p, q = mp.legendre(n, x), mp.legendre(n - 1, x)
        dp = n * (x * p - q) / (x**2 - 1)
        xs.append((x + 1) / 2)
        ws_.append(1 / ((1 - x**2) * dp**2))  # 2 / ((1 - x^2) P'^2), halved for [0, 1]
    return xs, ws_


def _spans(m, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-2, 2, m), rng.uniform(-2, 2, m)
    L = np.exp(rng.uniform(np.log(1e-3), np.log(4.0), m))  # from nearly straight to several radians
    return a, b, L


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_the_chosen_order_is_accurate_far_below_rounding(name):
    """For each span the order the bound picks has a true Gauss–Legendre error (mpmath, 40 digits)
    below 2^-63 of the span length, the value the bound promises; the orders met cover small and
    large ones and the adaptive panels beyond."""
    a, b, L = _spans(60, 11)
    n, d = _orders(name, a, b, L)
    assert len(set(n[n > 0])) >= 5 and (n == 0).any(), n
    S = d.symbols
    head = sp.lambdify((S["t"], S["a"], S["b"], S["L"]), d.heading, "mpmath")
    rules = {}
    with mp.workdps(40):
        for j in np.flatnonzero(n > 0):
            aj, bj, Lj = (mp.mpf(float(v)) for v in (a[j], b[j], L[j]))
            g = lambda t: mp.expj(head(t, aj, bj, Lj))  # noqa: E731
            exact = mp.quad(g, mp.linspace(0, 1, 9))
            xs, w = rules.setdefault(int(n[j]), _gauss_legendre_mp(int(n[j])))
            approx = mp.fsum(wk * g(xk) for xk, wk in zip(xs, w))
            assert abs(approx - exact) <= ws._BOUND_EPS, (j, int(n[j]), float(abs(approx - exact)))


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_compiled_chord_against_mpmath_on_both_paths(name):
    """The compiled span rows (one rule, or the adaptive panels where the bound asks for more than 16
    nodes) against the chord integral at 30 digits: within the double sums' rounding of the span
    length; the Jacobian against central differences of the kernel."""
    mod = _module(name)
    a, b, L = _spans(40, 5)
    n, d = _orders(name, a, b, L)
    rng = np.random.default_rng(2)
    X = np.ascontiguousarray(np.stack([a, b, L, rng.uniform(-3, 3, 40), rng.uniform(-3, 3, 40),
                                       rng.normal(size=40), rng.normal(size=40)]))
    out = np.empty((18, 40))
    mod.span(X, out)
    S = d.symbols
    head = sp.lambdify((S["t"], S["a"], S["b"], S["L"]), d.heading, "mpmath")
    with mp.workdps(30):
        for j in range(40):
            aj, bj, Lj, ta = (mp.mpf(float(v)) for v in X[:4, j])
            z = Lj * mp.expj(ta) * mp.quad(lambda t: mp.expj(head(t, aj, bj, Lj)), mp.linspace(0, 1, 9))
            ref = [float(z.real - X[5, j]), float(z.imag - X[6, j]), float(ta + head(1, aj, bj, Lj) - X[4, j])]
            # the rows are differences of O(L) doubles: a few ulps of max(1, L) (n <= 16 terms per sum)
            tol = 8 * 2.2e-16 * max(1.0, float(Lj), abs(float(X[5, j])), abs(float(X[6, j])))
            np.testing.assert_allclose(out[:3, j], ref, rtol=0, atol=tol, err_msg=f"span {j}, order {n[j]}")
    h = 1e-6
    for c in range(5):
        Xp, Xm = X.copy(), X.copy()
        Xp[c] += h
        Xm[c] -= h
        op, om = np.empty((18, 40)), np.empty((18, 40))
        mod.span(Xp, op)
        mod.span(Xm, om)
        np.testing.assert_allclose(out[3 + c:18:5], (op[:3] - om[:3]) / (2 * h), rtol=1e-6, atol=1e-6)


def _sets(n):
    x = np.linspace(0, 4 * np.pi, n)
    yield np.c_[x, np.sin(x)]
    s = np.linspace(0, 2.2, n)
    yield np.c_[np.cos(s), np.sin(s)] * np.exp(0.25 * s)[:, None]
    th = np.linspace(0, 1.5 * np.pi, n)
    yield np.c_[np.cos(th), 2 * np.sin(th)]


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_solves_end_at_the_rows_rounding_level(name):
    """Engine solves (polish=False: the engine's own iterate) of several point sets verify at 30 digits
    with a backward error of at most 1.5 u T_i (the double rows' own rounding is about 1: a finish
    chasing it moves the iterate by as much), inside the verdict's 4; where Newton's last step
    contracted below the rounding (a wave of 400 points), no finish step is taken."""
    mod = _module(name)
    skipped = 0
    for pts in _sets(400):
        mod._phase_times(True)
        s = ss.interpolate(pts, kind=name, polish=False)
        evals, steps = mod._phase_times(False)[4:]
        rep = ss.verify(s, dps=30)
        assert rep.verified and rep.backward_error <= 1.5, rep.message
        h = s.residual_history
        skipped += evals == len(h)
        if len(h) >= 3 and (h[-2] / h[-3]) ** 2 * h[-2] <= 1e-19 and h[-1] <= 1e-3 * h[-2]:
            assert evals == len(h) and steps == len(h) - 1, (evals, steps, h)
    assert skipped, "no solve here left the finish out"


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_loop_check_turning_equals_the_sampled_turning(name):
    """The compiled span_turning (|θ(1)| on spans whose coefficients show the heading monotone, the
    samples elsewhere) equals diagnostics.span_turning on a spline with and without inflections, and
    on spans long enough to turn past a full turn."""
    import dataclasses

    from symspiral.diagnostics import span_turning

    _module(name)
    x = np.linspace(0, 4 * np.pi, 60)
    s = ss.interpolate(np.c_[x, np.sin(x)], kind=name)
    for spl in (s, dataclasses.replace(s, ds=s.ds * 40.0)):
        a, b = spl.span_end_values()
        fast = ws.span_turning(name, a, b, spl.ds)
        np.testing.assert_allclose(fast, span_turning(spl), rtol=1e-9, atol=1e-12)
