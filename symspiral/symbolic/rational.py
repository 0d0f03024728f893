r"""Headings of curvature profiles rational in t, in forms finite at their removable singularities.

κ(t) = N(t)/D(t) with coefficients in the end values: the polynomial part is integrated directly,
the rest split into partial fractions over the factors of D irreducible over the coefficients'
field (``sympy.apart``), and each term integrated from 0 to t in closed form:

* linear factor x + βτ (x = value at τ = 0), power 1:  ∫ c/(x + βτ) = c t · logdiv(x, x + βt), finite as
  β → 0 (the circle of a log spiral) and for x + βt near 0 (a corner);
* linear factor, power k ≥ 2:  ∫ c/(x + βτ)^k = c t Σ_{j=0}^{k−2} y^j x^{k−2−j} / ((k − 1) x^{k−1} y^{k−1}),
  y = x + βt (no division by β);
* quadratic factor Q(τ) = α + βτ + γτ², power 1, numerator p:  with D = β² − 4αγ,

      ∫_0^t dτ/Q = (4t/w) · atan_sqrt_x(−D t²/w²),   w = 2α √(Q(t)/α) + 2α + βt,

  the half-angle form of the arctan (D < 0) and artanh (D > 0) antiderivatives, valid on every span
  where Q keeps its sign on [0, t] (|2α + βt| < 2√(αQ) when D < 0, and 2α + βτ keeps the sign of α
  when D > 0, so w ≠ 0) and finite at D = 0, where the arctan and artanh forms meet;
  a numerator q τ adds (q/(2γ)) [(βt + γt²) logdiv(α, Q(t)) − β ∫ dτ/Q], used only when γ is a nonzero
  number.

Terms whose coefficients divide by an expression in the end values (two factors that merge for some
end values, e.g. 1/((a + t)(b + t))) or factors of degree three and more give None: the caller falls
back to quadrature.  Every result is checked by :func:`symspiral.symbolic.derive.check_heading`
before it is used.
"""

from __future__ import annotations

import sympy as sp

from .functions import atan_sqrt_x, logdiv

__all__ = ["rational_heading"]


def _safe_coefficient(c, t) -> bool:
    """A coefficient whose denominator is a number or a product of powers of symbols (end values,
    never zero on a valid span of a radius family; of a curvature family a zero there is a pole the
    check finds)."""
    if c.has(t):
        return False
    den = sp.denom(sp.together(c))
    return all(f.is_Number or f.is_Symbol or (f.is_Pow and f.base.is_Symbol) for f in sp.Mul.make_args(den))


def _linear_term(c, x, beta, k, t):
    if k == 1:
        return c * t * logdiv(x, x + beta * t)
    y = x + beta * t
    m = k - 1
    return c * t * sp.Add(*[y**j * x ** (m - 1 - j) for j in range(m)]) / (m * x**m * y**m)


def _quadratic_integral(alpha, beta, gamma, t):
    """∫_0^t dτ/(α + βτ + γτ²) in the half-angle form (module docstring)."""
    Q = alpha + beta * t + gamma * t**2
    D = beta**2 - 4 * alpha * gamma
    w = 2 * alpha * sp.sqrt(Q / alpha) + 2 * alpha + beta * t
    return 4 * t / w * atan_sqrt_x(sp.expand(-D) * t**2 / w**2)


def _term(term, t):
    """∫_0^t of one partial fraction ``term``, or None."""
    num, den = sp.fraction(sp.factor(term))
    const, facs = sp.factor_list(den)
    tf = [(f, k) for f, k in facs if f.has(t)]
    rest = sp.Mul(*[f**k for f, k in facs if not f.has(t)]) * const
    if len(tf) != 1:
        return None
    f, k = tf[0]
    P = sp.Poly(f, t)
    n = sp.Poly(num, t)
    deg = P.degree()
    if deg == 1:
        if n.degree() > 0:
            return None
        c = sp.cancel(n.as_expr() / rest)
        if not _safe_coefficient(c, t):
            return None
        beta, x = P.all_coeffs()
        return _linear_term(c, x, beta, k, t)
    if deg == 2 and k == 1 and n.degree() <= 1:
        gamma, beta, alpha = P.all_coeffs()
        q, p = (n.all_coeffs() if n.degree() == 1 else [sp.Integer(0), n.as_expr()])
        p, q = sp.cancel(p / rest), sp.cancel(q / rest)
        if not (_safe_coefficient(p, t) and _safe_coefficient(q, t)):
            return None
        I0 = _quadratic_integral(alpha, beta, gamma, t)
        if q == 0:
            return p * I0
        if not (gamma.is_Number and gamma != 0):
            return None
        Q = alpha + beta * t + gamma * t**2
        return (p - q * beta / (2 * gamma)) * I0 + q / (2 * gamma) * (beta * t + gamma * t**2) * logdiv(alpha, Q)
    return None


def rational_heading(curvature: sp.Expr, t: sp.Symbol, L: sp.Symbol) -> sp.Expr | None:
    """L ∫_0^t κ(τ) dτ for κ rational in ``t``, in the stable forms of the module docstring, or None."""
    k = sp.cancel(sp.together(curvature))
    if not k.is_rational_function(t):
        return None
    num, den = sp.fraction(k)
    if not den.has(t):
        tau = sp.Dummy("tau")
        return L * sp.integrate(k.subs(t, tau), (tau, 0, t))
    Pn, Pd = sp.Poly(num, t), sp.Poly(den, t)
    if any(sp.degree(f, t) > 2 for f, _ in sp.factor_list(den)[1]):
        return None
    q, r = sp.div(Pn, Pd)
    tau = sp.Dummy("tau")
    out = sp.integrate(q.as_expr().subs(t, tau), (tau, 0, t)) if not q.is_zero else sp.Integer(0)
    if not r.is_zero:
        try:
            frac = sp.apart(r.as_expr() / Pd.as_expr(), t)
        except (NotImplementedError, sp.PolynomialError):
            return None
        for term in sp.Add.make_args(frac):
            part = _term(term, t)
            if part is None:
                return None
            out += part
    return L * out


def _power_of_linear(rest, t):
    """(α, β, p) when ``rest`` is (α + βt)^p with p a number, else None."""
    if rest.is_Pow and rest.exp.is_Number and not rest.exp.has(t):
        base = sp.expand(rest.base)
        if base.is_polynomial(t) and sp.degree(base, t) == 1:
            beta, alpha = sp.Poly(base, t).all_coeffs()
            return alpha, beta, rest.exp
    return None


def _exponent_rate(rest, t):
    """(λ, μ) when ``rest`` is exp(λt + μ) or B^(λ't + μ') (B free of t), else None."""
    if isinstance(rest, sp.exp):
        arg = sp.expand(rest.args[0])
    elif rest.is_Pow and not rest.base.has(t) and rest.exp.has(t):
        arg = sp.expand(rest.exp * sp.log(rest.base))
    else:
        return None
    if not (arg.is_polynomial(t) and sp.degree(arg, t) == 1):
        return None
    lam, mu = sp.Poly(arg, t).all_coeffs()
    return lam, mu


def elementary_heading(curvature: sp.Expr, t: sp.Symbol, L: sp.Symbol) -> sp.Expr | None:
    """L ∫_0^t κ dτ for κ a sum of terms c·τ^k, c·exp(λτ + μ) (or B^(λτ)) and c·(α + βτ)^p, c free of τ,
    in forms finite as λ → 0 and β → 0, or None:

    * ∫_0^t e^{λτ} dτ = t · expm1_x(λt)                      (Nielsen's spiral; the exponential transition)
    * ∫_0^t (α + βτ)^p dτ = α^p t · powm1_x(βt/α, p + 1)    (p = −1: log1p_x; the log-aesthetic headings)
    """
    from .functions import expm1_x, powm1_x

    out = sp.Integer(0)
    tau = sp.Dummy("tau")
    for term in sp.Add.make_args(sp.expand(curvature, power_base=False, power_exp=False, log=False)):
        c, rest = term.as_independent(t, as_Add=False)
        if rest == 1 or (rest.is_polynomial(t)):
            out += sp.integrate(term.subs(t, tau), (tau, 0, t))
            continue
        er = _exponent_rate(rest, t)
        if er is not None:
            lam, mu = er
            out += c * sp.exp(mu) * t * expm1_x(lam * t)
            continue
        pl = _power_of_linear(rest, t)
        if pl is not None:
            alpha, beta, p = pl
            out += c * alpha**p * t * powm1_x(beta * t / alpha, p + 1)
            continue
        return None
    return L * out
