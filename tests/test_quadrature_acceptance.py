"""The compiled quadrature's acceptance (``whole_solve_quadrature.h``, ``ws_chord``) near a radius root,
and the compiled finish after a chord step (``ws_finish_needed``).

A radius family's span whose end radius is small has its curvature's singularity (the radius root)
just past that end: the panels' Gauss–Legendre sums converge slowly there, and agreement of the 8- and
16-node rules no longer says the 16-node error is far below it.  The kernel now predicts each panel's
16-node error from three rules (4, 8, 16 nodes) and accepts a level only when the prediction is below
u = 2^-53 of the chord.

Independent truth: the chord integral in mpmath at 50 digits (``mp.quad`` of the family's heading,
integrated by hand, on a mesh graded towards the root), and the verdict of :func:`symspiral.verify` (the stored doubles'
residual at 30 digits against the rows' rounding level).  The cases are formulas: samples of a
parabola near its vertex and of an ellipse, whose compiled solves failed the verdict before (55.7 u T
and 5.71 u T).
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen import whole_solve as ws

U = 2.0 ** -53


def _module(name):
    mod, why = ws._module_or_reason(name)  # private: the loaded module itself (its span kernel)
    if mod is None:
        pytest.skip(f"no compiled solve for {name}: {why}")
    return mod


def _route(monkeypatch):
    """A list that records whether each compiled solve returned the spline (the compiled route)."""
    import symspiral.core.fast as fast

    seen, real = [], fast.interpolate_compiled

    def spy(*a, **k):
        r = real(*a, **k)
        seen.append(r[0] is not None)
        return r

    monkeypatch.setattr(fast, "interpolate_compiled", spy)
    return seen


def test_compiled_solve_near_a_small_radius_verifies(monkeypatch):
    """Six samples of the parabola y = x²/(2r), r = 0.13, near its vertex (radius r there, about 10 at
    the ends) in lac:2: the compiled solve (no general route) satisfies every row to the verdict's
    rounding level (it was 55.7 u T; a declared quadratic radius family's, 171 u T at r = 0.042, is in
    benchmarks/sweep_verify_compiled.py: its derivation for the verdict costs 3 s here)."""
    kind, r = "lac:2", 0.13
    x = np.linspace(-1.0, 1.0, 6)
    pts = np.c_[x, x ** 2 / (2 * r)]
    _module(kind)
    seen = _route(monkeypatch)
    s = ss.interpolate(pts, kind=kind)
    assert seen == [True] and not s.routes
    v = ss.verify(s, dps=30)
    assert v.verified and v.backward_error <= 4.0, v.message


def test_log_spiral_with_given_tangents_is_finished_after_a_chord_step(monkeypatch):
    """Sixteen samples of an ellipse arc with its own end tangents: Newton's last step in the engine
    reuses the factors of the step before (rows below 1e-10), whose contraction is linear; the finish
    is not skipped, and the verdict passes."""
    e, t0, t1 = 2.6, 0.1, 2.9
    t = np.linspace(t0, t1, 16)
    pts = np.c_[e * np.cos(t), np.sin(t)] * 7.3
    ta, tb = (math.atan2(math.cos(u), -e * math.sin(u)) for u in (t0, t1))
    seen = _route(monkeypatch)
    s = ss.interpolate(pts, kind="logspiral", end_tangents=(ta, tb))
    if not seen:
        pytest.skip("no compiled solve")
    assert seen == [True] and not s.routes
    v = ss.verify(s, dps=20)
    assert v.verified and v.backward_error <= 4.0, v.message


def test_last_step_final_after_a_chord_step_is_the_linear_rule():
    """The rule shared with the engine: a Newton step's rows r1³/r0², a chord step's r1²/r0."""
    from symspiral.numeric.newton import last_step_final

    hist = [2.5e-6, 6.8e-11, 3.8e-15]  # (r1/r0)² r1 = 5e-20, r1²/r0 = 1.8e-15
    assert last_step_final(hist) and not last_step_final(hist, chord=True)
    assert last_step_final([1e-6, 1e-13, 1e-17], chord=True)  # r1²/r0 = 1e-20


def test_far_iterates_take_inexact_steps_and_the_solve_verifies(monkeypatch):
    """Twelve samples of the ellipse arc (3 cos t, sin t), t in [0.2, 2π − 0.2] (a lac:2 fit's data), with
    end tangents 0.05 rad off the curve's: the engine's first steps are inexact (the chord to a fraction
    of the residual), the last ones and the judged rows at u; the compiled solve satisfies every row to
    the verdict's rounding level at 30 digits (base, the quadrature accepted on the 8-node agreement:
    6.8 u T)."""
    t0, t1 = 0.2, 2 * math.pi - 0.2
    t = np.linspace(t0, t1, 12)
    pts = np.c_[3 * np.cos(t), np.sin(t)]
    ta, tb = (math.atan2(math.cos(u), -3 * math.sin(u)) + d for u, d in ((t0, 0.05), (t1, -0.05)))
    _module("lac:2")
    seen = _route(monkeypatch)
    s = ss.interpolate(pts, kind="lac:2", end_tangents=(ta, tb))
    assert seen == [True] and not s.routes
    v = ss.verify(s, dps=30)
    assert v.verified and v.backward_error <= 4.0, v.message


def test_a_solve_stopped_on_an_inexact_step_leaves_the_quadrature_at_u():
    """A compiled solve capped after one (inexact) Newton step reports a finite residual, lower than the
    start's, and the span kernel called afterwards on the same thread is at u again (the near-root spans
    against mpmath at 50 digits, below: a target left loose fails them)."""
    x = np.linspace(-1.0, 1.0, 6)
    pts = np.c_[x, x ** 2 / (2 * 0.13)]
    _module("lac:2")
    r1 = ws.compiled_solve(pts, family="lac:2", maxiter=1)
    assert r1.status != "converged" and r1.iterations == 1
    assert np.isfinite(r1.history).all() and r1.history[-1] < r1.history[0] and r1.residual == r1.history[-1]
    test_chord_near_a_radius_root_against_mpmath(2)


@pytest.mark.parametrize("alpha", [2, 0.5])
def test_chord_near_a_radius_root_against_mpmath(alpha):
    """The compiled span rows of ``lac:alpha`` spans whose end radius is 1/30 to 1/120 of the other (the
    radius root within 2e-4 to 7e-5 of that end for lac:2) against the chord at 50 digits: within a few
    u of the chord (the 16-node panels accepted on the 8-node rule's agreement were 146 u off).  The
    reference heading is the calculus of the family's definition, not the derived expression:
    ρ^α = A + B t (A = a^α, B = b^α − a^α), θ(t) = L ∫_0^t ρ^-1 = L ((A + B t)^q − A^q) / (B q),
    q = 1 − 1/α."""
    mod = _module(f"lac:{alpha:g}")
    a = np.array([1.7317, 1.0, 2.0, 0.9])
    b = a / np.array([70.7, 30.0, 45.0, 120.0])
    L = np.array([0.15, 0.4, 1.1, 0.3]) * (1.0 if alpha == 2 else 0.1)  # (α = 0.5: these spans turn far more)
    m = len(a)
    X = np.ascontiguousarray(np.stack([a, b, L, [0.3, -1.0, 2.0, 0.0], [1.0, 0.0, 0.0, 0.5],
                                       [0.1, 0.2, -0.3, 0.05], [0.0, 0.1, 0.2, -0.1]]))
    out = np.empty((18, m))
    mod.span(X, out)
    assert np.isfinite(out[:3]).all()
    with mp.workdps(50):
        mesh = [mp.mpf(0)] + [1 - mp.mpf(2) ** -k for k in range(2, 40, 2)] + [mp.mpf(1)]  # graded towards t = 1
        al = mp.mpf(alpha)
        q = 1 - 1 / al
        for j in range(m):
            aj, bj, Lj, ta = (mp.mpf(float(v)) for v in X[:4, j])
            A, B = aj ** al, bj ** al - aj ** al
            z = Lj * mp.quad(lambda t: mp.expj(Lj * ((A + B * t) ** q - A ** q) / (B * q)), mesh)
            w = mp.expj(ta) * z
            ref = [float(w.real - X[5, j]), float(w.imag - X[6, j])]
            c = max(abs(float(z.real)), abs(float(z.imag)))
            # u of the chord for the quadrature, ~3 u of it and u of |Δp| for the rotation and subtraction
            tol = 5 * U * c + U * float(max(abs(X[5, j]), abs(X[6, j])))
            np.testing.assert_allclose(out[:2, j], ref, rtol=0, atol=tol, err_msg=f"span {j}")
            # the tangent row: θ(1) against the same formula
            np.testing.assert_allclose(out[2, j], float(ta + Lj * ((A + B) ** q - A ** q) / (B * q) - X[4, j]),
                                       rtol=0, atol=8 * U * max(1.0, abs(float(ta)), abs(float(X[4, j]))))


def test_chord_with_its_radius_root_just_past_the_end_is_resolved():
    """A lac:2 span whose end radius is 1/3000 of the other: ρ² = A + B t has its root 1.1e-7 past t = 1,
    beyond what 4,096 uniform panels resolve to u (the kernel gave NaN rows); the mesh graded towards the
    ends gives the chord within a few u against mpmath at 50 digits (the family's calculus, as above)."""
    mod = _module("lac:2")
    a, b, L = 1.3, 1.3 / 3000.0, 0.35
    X = np.ascontiguousarray(np.array([[a], [b], [L], [0.2], [1.0], [0.1], [0.05]]))
    out = np.empty((18, 1))
    mod.span(X, out)
    with mp.workdps(50):
        A, B = mp.mpf(a) ** 2, mp.mpf(b) ** 2 - mp.mpf(a) ** 2
        Lm = mp.mpf(L)
        mesh = [mp.mpf(0)] + [1 - mp.mpf(2) ** -k for k in range(1, 60, 2)] + [mp.mpf(1)]
        z = Lm * mp.quad(lambda t: mp.expj(2 * Lm * (mp.sqrt(A + B * t) - mp.sqrt(A)) / B), mesh)
        w = mp.expj(mp.mpf(0.2)) * z
        ref = [float(w.real - mp.mpf(0.1)), float(w.imag - mp.mpf(0.05))]
        c = max(abs(float(z.real)), abs(float(z.imag)))
    np.testing.assert_allclose(out[:2, 0], ref, rtol=0, atol=5 * U * c + U * 0.1)
