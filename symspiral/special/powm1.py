r"""``powm1_x(x, q) = ((1 + x)^q − 1)/(q x)`` (1 at x = 0, ``log1p_x(x)`` at q = 0) and ∂/∂x of it.

The heading of a log-aesthetic span (ρ^α linear in arclength) is ``(L t/ρ_a) powm1_x(x t, 1 − 1/α)``
with x = (ρ_b^α − ρ_a^α)/ρ_a^α, finite on the circle x → 0.  Series:
``powm1_x = Σ_{j≥1} binom(q, j)/q · x^{j−1}`` (coefficients :func:`pow_coefficients`, by the
recurrence c_j = c_{j−1} (q − j)/(j + 1)), summed with 64 terms for |x| < 1/2; the formulas through
``expm1(q log1p(x))`` beyond.  In C each constant exponent q of a kernel gets its own functions with
the coefficient table printed at generation time (``powm1_x_q0``, ...); a symbolic q takes the
generic functions, which compute the coefficients on the fly.  No interval enclosures.
"""

from __future__ import annotations

import numpy as np

from ._forms import SERIES_TERMS, guarded_dps, se_horner, se_switch, series_or_formula, sympy_function
from .log1p import dlog1p_x, log1p_x, mp_dlog1p_x, mp_log1p_x, se_dlog1p_x, se_log1p_x
from .record import SpecialFunction, c_array

__all__ = ["powm1_x", "dpowm1_x", "mp_powm1_x", "mp_dpowm1_x", "pow_coefficients"]

CUT = 0.5


def pow_coefficients(q: float, n: int = SERIES_TERMS + 1) -> np.ndarray:
    """c_j = binom(q, j)/q for j = 1..n (c_1 = 1): powm1_x(x, q) = Σ c_j x^(j−1)."""
    c = np.empty(n)
    c[0] = 1.0
    for j in range(1, n):
        c[j] = c[j - 1] * (q - j) / (j + 1)
    return c


def _dcoef(c):
    return np.arange(1, len(c)) * c[1:]  # coefficients of x^(j−2), j = 2..n


def powm1_x(x, q):
    """``((1+x)**q − 1)/(q x)``: 1 at x = 0, ``log1p(x)/x`` at q = 0; the series for |x| < 1/2."""
    q = float(q)
    if q == 0.0:
        return log1p_x(x)
    c = pow_coefficients(q)
    return series_or_formula(x, CUT, lambda z: np.polyval(c[::-1], z), lambda z: np.expm1(q * np.log1p(z)) / (q * z))


def dpowm1_x(x, q):
    """∂/∂x of :func:`powm1_x`: ``((1+x)**(q−1) − powm1_x(x, q))/x``; the series for |x| < 1/2."""
    q = float(q)
    if q == 0.0:
        return dlog1p_x(x)
    d = _dcoef(pow_coefficients(q))
    return series_or_formula(
        x, CUT, lambda z: np.polyval(d[::-1], z),
        lambda z: (np.exp((q - 1) * np.log1p(z)) - np.expm1(q * np.log1p(z)) / (q * z)) / z)


def mp_powm1_x(x, q):
    import mpmath as mp

    x, q = mp.mpmathify(x), mp.mpmathify(q)
    if x == 0:
        return mp.mpf(1)
    if q == 0:
        return mp_log1p_x(x)
    return mp.expm1(q * mp.log1p(x)) / (q * x)


def mp_dpowm1_x(x, q):
    import mpmath as mp

    x, q = mp.mpmathify(x), mp.mpmathify(q)
    if x == 0:
        return (q - 1) / 2
    if q == 0:
        return mp_dlog1p_x(x)
    with mp.workdps(guarded_dps(x)):
        return +((mp.power(1 + x, q - 1) - mp.expm1(q * mp.log1p(x)) / (q * x)) / x)


N1 = SERIES_TERMS + 1
C_POWM1 = f"""/* generic q (coefficients on the fly); a constant q gets a specialised table */
static inline double powm1_x(double x, double q) {{
    if (q == 0.0) return log1p_x(x);
    if (fabs(x) < {CUT!r}) {{
        double c[{N1}];
        c[0] = 1.0;
        for (int j = 1; j < {N1}; ++j) c[j] = c[j - 1] * (q - j) / (j + 1);
        double y = 0.0;
        for (int j = {N1 - 1}; j >= 0; --j) y = y * x + c[j];
        return y;
    }}
    return expm1(q * log1p(x)) / (q * x);
}}
"""
C_DPOWM1 = f"""static inline double dpowm1_x(double x, double q) {{
    if (q == 0.0) return dlog1p_x(x);
    if (fabs(x) < {CUT!r}) {{
        double c[{N1}];
        c[0] = 1.0;
        for (int j = 1; j < {N1}; ++j) c[j] = c[j - 1] * (q - j) / (j + 1);
        double y = 0.0;
        for (int j = {N1 - 1}; j >= 1; --j) y = y * x + j * c[j];
        return y;
    }}
    return (exp((q - 1) * log1p(x)) - expm1(q * log1p(x)) / (q * x)) / x;
}}
"""


def c_specialise(consts: tuple, tag: str) -> str:
    """``powm1_x_TAG(x)`` and ``dpowm1_x_TAG(x)`` for the constant exponent ``consts[0]``."""
    q = float(consts[0])
    c = pow_coefficients(q)
    d = _dcoef(c)
    qs = repr(q)
    return (c_array(f"SYMSPIRAL_POW_{tag}", c[::-1]) + c_array(f"SYMSPIRAL_DPOW_{tag}", d[::-1])
            + f"""static inline double powm1_x_{tag}(double x) {{
    if (fabs(x) < {CUT!r}) return symspiral_poly(SYMSPIRAL_POW_{tag}, {len(c)}, x);
    return expm1({qs} * log1p(x)) / ({qs} * x);
}}
static inline double dpowm1_x_{tag}(double x) {{
    if (fabs(x) < {CUT!r}) return symspiral_poly(SYMSPIRAL_DPOW_{tag}, {len(d)}, x);
    return (exp(({qs} - 1) * log1p(x)) - expm1({qs} * log1p(x)) / ({qs} * x)) / x;
}}
""")


def _q(q) -> float:
    from ..codegen.symengine_backend import SymengineUnavailable

    try:
        return float(q)
    except (TypeError, RuntimeError) as exc:
        raise SymengineUnavailable("powm1_x with a symbolic exponent is not supported by this back end") from exc


def se_powm1_x(x, q):
    import symengine as se

    qf = _q(q)
    if qf == 0.0:
        return se_log1p_x(x)
    return se_switch(se_horner(pow_coefficients(qf)[::-1], x), x, (se.exp(q * se.log(1 + x)) - 1) / (q * x))


def se_dpowm1_x(x, q):
    import symengine as se

    qf = _q(q)
    if qf == 0.0:
        return se_dlog1p_x(x)
    d = _dcoef(pow_coefficients(qf))
    lg = se.log(1 + x)
    return se_switch(se_horner(d[::-1], x), x, (se.exp((q - 1) * lg) - (se.exp(q * lg) - 1) / (q * x)) / x)


def _def_powm1(x, q):
    return ((1 + x) ** q - 1) / (q * x)


def _def_dpowm1(x, q):
    return ((1 + x) ** (q - 1) - ((1 + x) ** q - 1) / (q * x)) / x


def _eval_q0(name):
    def ev(x, q):
        return sympy_function(name)(x) if q.is_zero else None

    return ev


def _samples():
    from ._forms import log_samples

    x = log_samples(-15, np.log10(0.95), 24)
    x = np.concatenate([x, [0.4999, 0.5001, -0.4999, -0.5001, 3.0, 20.0]])
    qs = (1 / 3, -1.5, 0.7, 2.0)  # q = 1 − 1/α for α = 3/2, 0.4, 10/3, −1
    return np.tile(x, len(qs)), np.repeat(qs, len(x))


from ._forms import acb_nan, acb_near_zero, acb_right_half, acb_series, acb_terms  # noqa: E402
from .log1p import acb_dlog1p_x, acb_log1p_x  # noqa: E402


def _powm1_coefs(q, N: int) -> list:
    """c_j = binom(q, j+1)/q = Π_{i≤j} (q − i) / (j+1)!, j ≤ N (the series of powm1_x(·, q))."""
    import flint

    c = [flint.arb(1)]
    for j in range(1, N + 1):
        c.append(c[-1] * (q - j) / (j + 1))
    return c


def _powm1_bound(qa, j: int):
    """m_j = Π_{i≤j} (|q| + i)/(j+1)! ≥ |c_j| (upper bound, exact-ish arb)."""
    import flint

    m = flint.arb(1)
    for i in range(1, j + 1):
        m = m * (qa + i) / (i + 1)
    return m


def acb_powm1_x(z, q):
    """((1+z)^q − 1)/(q z) (1 at z = 0, log1p_x at q = 0) on a ball.

    Near 0: Σ c_j z^j with |c_j| ≤ m_j = Π_{i≤j}(|q|+i)/(j+1)!, whose ratio
    m_{j+1}/m_j = (|q|+j+1)/(j+2) is at most max(1, (|q|+N+1)/(N+2)) beyond N.  Elsewhere
    expm1(q log1p z)/(q z) where Re(1+z) > 0.
    """
    import flint

    z, q = flint.acb(z), flint.acb(q).real
    if q.is_zero():
        return acb_log1p_x(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        c = _powm1_coefs(q, N)
        qa = flint.arb(abs(q).upper())
        ratio = max(flint.arb(1), (qa + N + 1) / (N + 2), key=lambda v: float(v.upper()))
        return acb_series(z, lambda j: c[j], N, _powm1_bound(qa, N), ratio)
    if not acb_right_half(z) or z.abs_lower() == 0:
        return acb_nan()
    return (q * z.log1p()).expm1() / (q * z)


def acb_dpowm1_x(z, q):
    """∂/∂z powm1_x = ((1+z)^(q−1) − powm1_x(z, q))/z ((q − 1)/2 at 0).

    Near 0: Σ (j+1) c_{j+1} z^j, |(j+1) c_{j+1}| ≤ (j+1) m_{j+1}, ratio ≤ (1 + 1/(N+1)) ρ_{N+1}."""
    import flint

    z, q = flint.acb(z), flint.acb(q).real
    if q.is_zero():
        return acb_dlog1p_x(z)
    u = acb_near_zero(z)
    if u is not None:
        N = acb_terms(u, flint.ctx.prec)
        c = _powm1_coefs(q, N + 1)
        qa = flint.arb(abs(q).upper())
        rho = max(flint.arb(1), (qa + N + 2) / (N + 3), key=lambda v: float(v.upper()))
        ratio = (1 + flint.arb(1) / (N + 1)) * rho
        return acb_series(z, lambda j: (j + 1) * c[j + 1], N, (N + 1) * _powm1_bound(qa, N + 1), ratio)
    if not acb_right_half(z) or z.abs_lower() == 0:
        return acb_nan()
    return (((q - 1) * z.log1p()).exp() - acb_powm1_x(z, q)) / z


POWM1_X = SpecialFunction(
    name="powm1_x", nargs=2, definition=_def_powm1, numpy=powm1_x, mpmath=mp_powm1_x, c=C_POWM1,
    c_needs=("log1p_x",), limit=lambda x, q: 1 if x.is_zero else None, evaluate=_eval_q0("log1p_x"),
    derivatives=(lambda x, q: sympy_function("dpowm1_x")(x, q), None), series_limit=CUT,
    symengine=se_powm1_x, c_constant_args=(1,), c_specialise=c_specialise, c_group="powm1", acb=acb_powm1_x,
    samples=_samples,
    doc="((1 + x)^q − 1)/(q x), 1 at x = 0")

DPOWM1_X = SpecialFunction(
    name="dpowm1_x", nargs=2, definition=_def_dpowm1, numpy=dpowm1_x, mpmath=mp_dpowm1_x, c=C_DPOWM1,
    c_needs=("dlog1p_x",), limit=lambda x, q: (q - 1) / 2 if x.is_zero else None, evaluate=_eval_q0("dlog1p_x"),
    series_limit=CUT, symengine=se_dpowm1_x, c_constant_args=(1,), c_specialise=c_specialise, c_group="powm1",
    acb=acb_dpowm1_x, samples=_samples,
    # just above |x| = 1/2 the formula subtracts powm1_x from (1 + x)^(q−1), about ten times their
    # difference at q = 0.7: measured 10 eps there, so 16 eps (the other records: 8)
    rel_tol=16 * 2.0**-52, real=False, doc="∂/∂x powm1_x, (q − 1)/2 at x = 0")

#: registered by :mod:`.registry`, in this order
RECORDS = (POWM1_X, DPOWM1_X)
