"""Verifying a family whose heading has no closed form (:mod:`symspiral.verify.nested_quad`).

The Bloss *radius* ρ(t) = a + (b − a)(3t² − 2t³): ``∫ dτ/ρ`` has no closed form sympy finds, so
the derived chord integrals nest the heading's integral.  Independent truth: exact antiderivatives
of polynomials for the spectral rule; ``mpmath.quad`` nested at 55 digits (tanh–sinh, a different
rule) for a span's residuals and Jacobian; a 1e-9 edit of a stored value must fail verification;
the time limit must stop a verification inside its certificate stage.
"""

from __future__ import annotations

import functools
import importlib
import json
import sys
import time

import numpy as np
import pytest
from mpmath import mp

import symspiral as ss
from symspiral.families import Family
from symspiral.verify.nested_quad import nested_span_evaluator, spectral_rule

NQ = importlib.import_module("symspiral.verify.nested_quad")

ss.register_family(Family(name="nq-bloss-radius", radius=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)))

_s = np.linspace(0.0, 2.5, 10)
SPIRAL = np.c_[np.cos(_s), np.sin(_s)] * np.exp(0.25 * _s)[:, None]


class _Tracker:
    error = 0.0


@pytest.mark.parametrize("N", [16, 64])
def test_spectral_rule_integrates_polynomials_exactly(N):
    """∫_{-1}^{x_i} p for p of degree ≤ N from its values at the N + 1 points, to the working precision."""
    with mp.workdps(60):
        x, S = spectral_rule(N, mp.prec)
        assert x[0] == -1 and x[-1] == 1 and all(a < b for a, b in zip(x, x[1:]))
        rng = np.random.default_rng(N)
        c = [mp.mpf(float(v)) for v in rng.uniform(-1, 1, N + 1)]

        def p(v):
            return mp.polyval(c[::-1], v)

        def P(v):  # its antiderivative, exactly
            return mp.polyval([ck / (k + 1) for k, ck in enumerate(c)][::-1] + [0], v)

        vals = [p(v) for v in x]
        for i in range(N + 1):
            got = mp.fdot(S[i], vals)
            assert abs(got - (P(x[i]) - P(-1))) < mp.mpf(10) ** -55
        assert abs(mp.fsum(S[N]) - 2) < mp.mpf(10) ** -55  # the Clenshaw–Curtis weights
        # one degree more is not integrated exactly by the last row (the rule is not a stub)
        q = [v ** (N + 2) for v in x]
        assert abs(mp.fdot(S[N], q) - mp.mpf(2) / (N + 3)) > mp.mpf(10) ** -40


def _rho(a, b):
    return lambda s: a + (b - a) * (3 * s**2 - 2 * s**3)


@functools.cache
def _reference_at(args, dps):
    a, b, L, ta, tb, dx, dy = args
    rho = _rho(a, b)
    th = lambda s: L * mp.quad(lambda u: 1 / rho(u), [0, s])  # noqa: E731
    z = mp.quad(lambda s: L * mp.expj(th(s)), [0, 1])  # x + iy: each nested heading integral once for both
    zx, zy = z.real, z.imag
    return (mp.cos(ta) * zx - mp.sin(ta) * zy - dx, mp.sin(ta) * zx + mp.cos(ta) * zy - dy, th(1) + ta - tb)


def _reference(args):
    """The span's x residual and heading row by nested tanh–sinh quadrature at 55 digits (the nested
    integral is the cost: computed once per process for both parametrisations of the test below)."""
    return list(_reference_at(tuple(args), mp.dps))


def _heading_reference(args):
    """The span's heading row alone, θ_a + L ∫ dτ/ρ − θ_b by tanh–sinh: the third entry of
    :func:`_reference` without the nested chord integral it does not need."""
    a, b, L, ta, tb = args[:5]
    rho = _rho(a, b)
    return L * mp.quad(lambda u: 1 / rho(u), [0, 1]) + ta - tb


@pytest.mark.xdist_group("nq_reference")  # one process: the second case takes the cached nested reference
@pytest.mark.parametrize("flint_off", [False, True])
def test_nested_span_matches_nested_tanh_sinh(flint_off, monkeypatch):
    if flint_off:
        monkeypatch.setitem(sys.modules, "flint", None)
        NQ._plan.cache_clear()
    try:
        tr = _Tracker()
        f = nested_span_evaluator("nq-bloss-radius", tr)
        assert f is not None
        with mp.workdps(60):
            args = [mp.mpf(v) for v in (1.3, 0.8, 0.9, 0.2, 1.1, 0.5, 0.6)]
            out = f(*args)
            ref = _reference(args)
        for k in range(3):
            assert abs(out[k] - ref[k]) < mp.mpf(10) ** -50, (k, out[k], ref[k])
        assert 0 < tr.error < 1e-55
        # the Jacobian's L column of the heading row: ∫ dτ/ρ, against a finite difference of the reference
        with mp.workdps(60):
            h = mp.mpf(10) ** -20
            up = _heading_reference(args[:2] + [args[2] + h] + args[3:])
            dn = _heading_reference(args[:2] + [args[2] - h] + args[3:])
            assert abs(out[3 + 10 + 2] - (up - dn) / (2 * h)) < mp.mpf(10) ** -30
    finally:
        NQ._plan.cache_clear()


@pytest.fixture(scope="module")
def bloss_verified():
    """The Bloss-radius spline of SPIRAL and its 50-digit verification, with the CPU time it took
    (time.process_time: the verification's own cost, not the machine's load); shared by the two tests
    below (one xdist group), for which it also makes the derivations and rules."""
    spl = ss.interpolate(SPIRAL, kind="nq-bloss-radius")
    t0 = time.process_time()
    rep = ss.verify(spl, dps=50)
    return spl, rep, time.process_time() - t0


@pytest.mark.xdist_group("nq_bloss_verified")
def test_a_bloss_radius_spline_verifies_at_50_digits_in_seconds(bloss_verified):
    spl, rep, took = bloss_verified
    assert spl.converged
    assert rep.verified and rep.converged, rep.message
    assert rep.quadrature_error < 1e-50
    assert took < 60, took  # CPU seconds; minutes before the cumulative quadrature (a generous bound)
    d = json.loads(spl.to_json())
    d["theta"][3] *= 1 + 1e-9
    bad = ss.verify(ss.Spline.from_json(json.dumps(d)), dps=50)
    assert not bad.verified and bad.backward_error > 1e3


@pytest.mark.xdist_group("nq_bloss_verified")
def test_the_time_limit_stops_inside_the_certificate(bloss_verified):
    """The certificate of a nested-heading spline takes several seconds (Arb's nested integrals); a
    limit of 2 s stops it within one span evaluation, with the stage named."""
    pytest.importorskip("flint")
    spl = bloss_verified[0]  # derivations and rules made: the limit measures the verification itself
    t0 = time.process_time()
    rep = ss.verify(spl, dps=50, certify=True, timeout=2.0)
    took = time.process_time() - t0
    assert not rep.verified and not rep.certified
    assert "stopped by the time limit of 2 s" in rep.message, rep.message
    # the limit is wall-clock time, so at most 2 s of CPU pass before it; then one span evaluation (a few
    # CPU seconds at most). Measured in CPU time: a loaded machine stretches the wall time of that
    # evaluation, not its CPU time, so this bound holds under any load
    assert took < 2.0 + 5.0, took
