r"""Chord integrals of a heading without closed form, at the working precision, in one pass.

A family whose heading has no closed form (a radius profile such as Bloss's
``a + (b − a)(3t² − 2t³)``, whose ``∫ dτ/ρ`` sympy leaves unevaluated) has derived span expressions
with integrals inside integrals: ``∫_0^1 F(t, ∫_0^t g_k(τ) dτ, …) dt``.  Nested adaptive quadrature
(``mpmath.quad`` or ``acb.integral`` around ``mpmath.quad``) evaluates every inner integral anew at
each outer node, thousands of times per span at 50 digits.  Here the inner integrals are
*cumulative*: on each panel of [0, 1] the inner integrands are sampled at the ``N + 1``
Chebyshev–Lobatto points ``x_j = −cos(jπ/N)`` and integrated spectrally,

.. math:: \int_{t_0}^{t(x_i)} g\,dτ = \tfrac{h}{2} \sum_j S_{ij}\, g(t(x_j)), \qquad
          S = A\,C,

with ``C`` the Chebyshev coefficients of the interpolant (discrete cosine transform of the
samples) and ``A`` the antiderivatives of ``T_k`` from −1 at the points (``∫ T_k = T_{k+1}/(2(k+1))
− T_{k−1}/(2(k−1))``; Trefethen, *Spectral Methods in MATLAB*, ch. 12; Clenshaw and Curtis 1960),
so the heading is known at every node at once; the outer integrals are Clenshaw–Curtis sums with the
weights ``S_{N,j}`` on the same nodes.  For integrands analytic near [0, 1] the error falls
geometrically in ``N``.

Accuracy: levels of increasing resolution (one panel with 16, 32, 64 intervals, then 2, 4, …, 64
panels of 64), each a complete recomputation; the error of the last level is estimated from the
differences of the last three as ``mpmath`` estimates its quadrature errors (``10^{D1²/D2}`` with
``D1, D2`` the decimal logarithms of the last and the last-but-one differences), and the levels stop
once it is below ``2^-prec`` relative.  This is an **estimate**, not a bound: a spline verified with
it is verified, not certified (the certificate's enclosures are Arb's, :mod:`symspiral.verify.certify_quad`).
The estimate is recorded in the tracker (``tracker.error``), so :func:`symspiral.verify` reports
integrals it could not resolve to the working precision.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Optional

from .certify_quad import _top_integrals  # the Integral nodes not inside another

__all__ = ["nested_span_evaluator", "spectral_rule"]

#: (panels, intervals per panel) of the successive levels
LEVELS = ((1, 16), (1, 32), (1, 64), (2, 64), (4, 64), (8, 64), (16, 64), (32, 64), (64, 64))


@functools.lru_cache(maxsize=32)
def spectral_rule(N: int, prec: int):
    """``(x, S)`` at ``prec`` bits: the Chebyshev–Lobatto points ``x_j = −cos(jπ/N)`` on [−1, 1]
    (increasing) and the integration matrix ``S_ij = ∫_{−1}^{x_i} ℓ_j`` of the interpolant's
    Lagrange basis ``ℓ_j`` (rows of mpf; the last row is the Clenshaw–Curtis weights)."""
    from mpmath import mp

    with mp.workprec(prec + 20):
        c = [mp.cos(mp.pi * m / N) for m in range(2 * N)]  # cos(mπ/N)

        def T(k, j):  # T_k(x_j), x_j = −cos(jπ/N) = cos(π − jπ/N)
            v = c[(k * j) % (2 * N)]
            return -v if k % 2 else v

        x = [-c[j] for j in range(N + 1)]
        # coefficients from values: c_k = (2/N) Σ_j'' f_j T_k(x_j), first and last halved (both sums)
        C = []
        for k in range(N + 1):
            row = []
            for j in range(N + 1):
                w = mp.mpf(1) if 0 < j < N else mp.mpf(0.5)
                row.append(w * T(k, j) * 2 / N)
            if k in (0, N):
                row = [v / 2 for v in row]
            C.append(row)
        # A_ik = ∫_{-1}^{x_i} T_k (T_{N+1} at the points from the same table)
        A = []
        for i in range(N + 1):
            xi = x[i]
            row = [xi + 1, (xi * xi - 1) / 2]
            for k in range(2, N + 1):
                hi = T(k + 1, i) / (2 * (k + 1)) - T(k - 1, i) / (2 * (k - 1))
                lo = (-1) ** (k + 1) / mp.mpf(2 * (k + 1)) - (-1) ** (k - 1) / mp.mpf(2 * (k - 1))
                row.append(hi - lo)
            A.append(row[: N + 1])
        S = _matmul(A, C, prec + 20)
    with mp.workprec(prec):
        return [+v for v in x], [[+v for v in row] for row in S]


def _matmul(A, C, prec: int):
    """The product of two square mpf matrices (lists of rows) at ``prec`` bits: Arb's matrix product
    when python-flint is installed (the ball's midpoint; its radius is far below 2^-prec), else
    mpmath's exact dot products."""
    from mpmath import mp

    try:
        import flint
    except ImportError:
        return [[mp.fdot(A[i], (row[j] for row in C)) for j in range(len(C[0]))] for i in range(len(A))]
    from .balls import arf_to_mpf as _arf_to_mpf, mpf_to_arb

    old, flint.ctx.prec = flint.ctx.prec, prec
    try:
        P = flint.arb_mat([[mpf_to_arb(v) for v in row] for row in A]) * \
            flint.arb_mat([[mpf_to_arb(v) for v in row] for row in C])
        return [[_arf_to_mpf(P[i, j].mid(), math.nan) for j in range(P.ncols())] for i in range(P.nrows())]
    finally:
        flint.ctx.prec = old


@functools.lru_cache(maxsize=32)
def _arb_rule(N: int, prec: int):
    """:func:`spectral_rule` as Arb objects: the points (arb) and S (arb_mat)."""
    import flint

    from .balls import mpf_to_arb

    x, S = spectral_rule(N, prec)
    old, flint.ctx.prec = flint.ctx.prec, prec
    try:
        return [mpf_to_arb(v) for v in x], flint.arb_mat([[mpf_to_arb(v) for v in row] for row in S]), \
            flint.arb_mat([[mpf_to_arb(v) for v in S[N]]])
    finally:
        flint.ctx.prec = old


class _Plan:
    """The integrals of a family's span expressions: cumulative inner integrands ``g_k(s)``, outer
    integrands ``F_m(t, q)`` (q: the inner integrals from 0 to t), and the lambdified outputs."""

    def __init__(self, d):
        import sympy as sp

        from ..special import registry

        t = d.symbols["t"]
        args = tuple(d.args)
        exprs = list(d.residuals) + list(d.jacobian)
        s = sp.Dummy("s")
        inner: list = []  # integrands g_k(s)
        outer: list = []  # integrand F_m(t, q_k) with the inner nodes replaced
        full: dict = {}  # top-level integral over [0, 1] of an inner-kind integrand -> k
        outer_of: dict = {}  # top-level outer node -> m
        q = []

        def inner_index(g) -> int:
            if g not in inner:
                inner.append(g)
                q.append(sp.Dummy(f"q{len(inner) - 1}"))
            return inner.index(g)

        for e in exprs:
            for node in _top_integrals(e):
                (v, lo, hi), *more = node.limits
                if more or lo != 0 or hi != 1:
                    raise ValueError(f"an integral over {node.limits}")
                body = node.function
                inside = _top_integrals(body)
                if not inside:  # a plain integral over [0, 1] (the heading's end): a cumulative one at 1
                    full[node] = inner_index(body.subs(v, s))
                    continue
                rep = {}
                for sub in inside:
                    (w, lo2, hi2), *more2 = sub.limits
                    if more2 or lo2 != 0 or hi2 != v or _top_integrals(sub.function):
                        raise ValueError("an inner integral other than ∫_0^t g(τ) dτ")
                    rep[sub] = q[inner_index(sub.function.subs(w, s))]
                if node not in outer_of:
                    outer_of[node] = len(outer)
                    outer.append(body.xreplace(rep).subs(v, t))
        if not outer and not full:
            raise ValueError("no integrals")
        mods = [{r.name: r.mpmath for r in registry.records()}, "mpmath"]
        self.inner_f = sp.lambdify((s,) + args, inner, modules=mods, cse=True, docstring_limit=0)
        self.outer_f = sp.lambdify((t,) + args + tuple(q), outer, modules=mods, cse=True,
                                   docstring_limit=0) if outer else None
        o_syms = sp.symbols(f"_o0:{len(outer)}")
        f_syms = sp.symbols(f"_f0:{len(full)}")
        sub = {node: o_syms[m] for node, m in outer_of.items()}
        sub.update({node: f_syms[i] for i, node in enumerate(full)})
        self.full_index = list(full.values())
        self.final = sp.lambdify(args + o_syms + f_syms, [e.xreplace(sub) for e in exprs], modules=mods,
                                 cse=True, docstring_limit=0)
        self.K, self.M = len(inner), len(outer)
        self.arb = None
        try:
            import flint  # noqa: F401

            from .certify_quad import _lambdify
            from .interval import arb_namespace

            ns = arb_namespace()
            self.arb = (_lambdify((s,) + args, inner, ns),
                        _lambdify((t,) + args + tuple(q), outer, ns) if outer else None)
        except (ImportError, ValueError, TypeError):  # no python-flint, or an expression Arb cannot print
            self.arb = None


@functools.lru_cache(maxsize=None)
def _plan(family):
    from ..symbolic import derive

    return _Plan(derive(family))


def _level(plan: _Plan, args, panels: int, N: int, check) -> list:
    """The outer integrals and the cumulative integrals at 1 (one list) at one resolution."""
    from mpmath import mp

    x, S = spectral_rule(N, mp.prec)
    h = mp.mpf(1) / panels
    half = h / 2
    K, M = plan.K, plan.M
    outer = [mp.mpf(0)] * M
    base = [mp.mpf(0)] * K  # the inner integrals from 0 to the panel's start
    w = S[N]
    for p in range(panels):
        check()
        t0 = p * h
        ts = [t0 + half * (xj + 1) for xj in x]
        g = [plan.inner_f(tj, *args) for tj in ts]  # (N + 1) x K
        cum = [[base[k] + half * mp.fdot(S[i], (g[j][k] for j in range(N + 1))) for k in range(K)]
               for i in range(N + 1)]
        if M:
            F = [plan.outer_f(tj, *args, *cum[i]) for i, tj in enumerate(ts)]
            for m in range(M):
                outer[m] += half * mp.fdot(w, (F[j][m] for j in range(N + 1)))
        base = cum[N]
    return outer + [base[k] for k in plan.full_index]


def _level_arb(plan: _Plan, args, panels: int, N: int, check) -> list:
    """:func:`_level` in Arb balls (python-flint): the inner and outer sums as matrix products."""
    import flint

    A = flint.arb
    x, S, w = _arb_rule(N, flint.ctx.prec)
    inner_f, outer_f = plan.arb
    h = A(1) / panels
    half = h / 2
    K, M = plan.K, plan.M
    outer = flint.arb_mat(1, M) if M else None
    base = [A(0)] * K
    for p in range(panels):
        check()
        t0 = p * h
        ts = [t0 + half * (xj + 1) for xj in x]
        G = flint.arb_mat([list(inner_f(tj, *args)) for tj in ts])  # (N + 1) x K
        cum = S * G
        rows = [[base[k] + half * cum[i, k] for k in range(K)] for i in range(N + 1)]
        if M:
            F = flint.arb_mat([list(outer_f(tj, *args, *rows[i])) for i, tj in enumerate(ts)])
            part = w * F
            outer = outer + flint.arb_mat([[half * part[0, m] for m in range(M)]])
        base = rows[N]
    return ([outer[0, m] for m in range(M)] if M else []) + [base[k] for k in plan.full_index]


def _estimate(history: list) -> float:
    """Error estimate of the last level from the last three (mpmath's rule), relative to max(1, |v|)."""
    from mpmath import mp

    last = history[-1]
    if len(history) < 3:
        return float("inf")
    worst = 0.0
    for i, v in enumerate(last):
        scale = max(1, abs(v))
        d1 = abs(v - history[-2][i]) / scale
        d2 = abs(v - history[-3][i]) / scale
        if d1 == 0:
            continue
        if d2 == 0:  # the last-but-one and the first agree, the last differs: take the difference
            worst = max(worst, float(d1))
            continue
        D1, D2 = mp.log10(d1), mp.log10(d2)
        e = min(0, max(D1 * D1 / D2 if D2 < 0 else D1, 2 * D1, -mp.dps))
        worst = max(worst, float(mp.mpf(10) ** e))
    return worst


def nested_span_evaluator(family, tracker, check: Callable[[], None] = lambda: None) -> Optional[Callable]:
    """``func(a, b, L, θa, θb, dx, dy) -> [r0, r1, r2, J00 … J24]`` in mpmath for a family whose span
    expressions nest integrals (None when they do not, or nest them in another shape).

    Levels (:data:`LEVELS`) until the estimated error is below ``2^(8 − prec)``; the estimate (of the
    outputs' integrals, relative to max(1, |value|)) goes to ``tracker.error``.  ``check()`` is called
    once per panel (the caller's time limit)."""
    import sympy as sp

    from ..symbolic import derive

    d = derive(family)
    exprs = list(d.residuals) + list(d.jacobian)
    t = d.symbols["t"]
    nested = any(_top_integrals(node.function) for e in exprs for node in _top_integrals(e)
                 for (v, *_l) in node.limits)
    if not nested:
        return None
    try:
        plan = _plan(family)
    except (ValueError, TypeError, NotImplementedError):
        return None

    def levels(args, level):
        from mpmath import mp

        goal = float(mp.ldexp(1, 8 - mp.prec))
        history: list = []
        err = float("inf")
        for panels, N in LEVELS:
            history.append(level(plan, args, panels, N, check))
            err = _estimate(history)
            if err <= goal:
                break
        return history[-1], err

    def evaluate(*args):
        from mpmath import mp

        if plan.arb is not None:  # the same sums in Arb balls (C speed); the midpoints returned
            import flint

            from .balls import arf_to_mpf as _arf_to_mpf, mpf_to_arb

            old, flint.ctx.prec = flint.ctx.prec, mp.prec
            try:
                vals, err = levels([mpf_to_arb(v) for v in args], _level_arb)
                rad = max((float(v.rad()) / max(1.0, abs(float(v.mid()))) for v in vals), default=0.0)
                if all(v.is_finite() for v in vals):
                    err = max(err, rad)
                    vals = [_arf_to_mpf(v.mid(), math.nan) for v in vals]
                else:
                    vals = None
            finally:
                flint.ctx.prec = old
            if vals is None:  # a ball Arb cannot bound (a branch cut reached): mpmath below
                vals, err = levels(args, _level)
        else:
            vals, err = levels(args, _level)
        tracker.error = max(tracker.error, err)
        out = plan.final(*args, *vals)
        return [mp.mpf(v) if not isinstance(v, mp.mpf) else v for v in out]

    return evaluate
