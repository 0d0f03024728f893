"""Special functions with a removable singularity, as sympy functions with stable numeric twins.

``log1p_x(x) = log(1 + x) / x`` (equal to 1 at x = 0) is what turns the log-spiral heading
``(L / Δρ) log(ρ_b / ρ_a)`` into a form that stays finite on the circle, Δρ → 0
(Kuroda et al. 1998, eq. (6) and (10) as printed divide by Δρ).  Its derivative
``dlog1p_x(x) = (1/(1 + x) - log1p_x(x)) / x`` (equal to -1/2 at x = 0) appears in the Jacobian.

The numeric implementations (numpy and mpmath) are registered for code generation in
:mod:`symspiral.codegen`; their series branches are tested against mpmath at 50 digits.
"""

from __future__ import annotations

import sympy as sp

__all__ = ["log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x", "expm1_x", "dexpm1_x", "logdiv", "dlogdiv_a", "dlogdiv_b",
           "clothoid_moment", "CLOTHOID_MOMENTS", "SPECIAL_FUNCTIONS", "plain"]


class log1p_x(sp.Function):
    r"""``log(1 + x) / x``, continued by 1 at x = 0.

    .. math:: \operatorname{log1p\_x}(x) = \frac{\log(1+x)}{x} = \sum_{k\ge0} \frac{(-x)^k}{k+1}
    """

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.Integer(1)
        if x.is_Number:
            return sp.log(1 + x) / x
        return None

    def fdiff(self, argindex=1):
        return dlog1p_x(self.args[0])

    def _eval_rewrite_as_log(self, x, **kwargs):
        return sp.log(1 + x) / x

    def _eval_nseries(self, x, n, logx, cdir=0):
        return self.rewrite(sp.log)._eval_nseries(x, n, logx, cdir)

    def _eval_is_real(self):
        return self.args[0].is_real


class dlog1p_x(sp.Function):
    r"""Derivative of :class:`log1p_x`: ``(1/(1+x) - log(1+x)/x) / x``, continued by -1/2 at x = 0.

    .. math:: \sum_{k\ge1} (-1)^k \frac{k}{k+1} x^{k-1}
    """

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.Rational(-1, 2)
        if x.is_Number:
            return (1 / (1 + x) - sp.log(1 + x) / x) / x
        return None

    def fdiff(self, argindex=1):
        x = self.args[0]
        # d/dx [(1/(1+x) - f)/x] = (-1/(1+x)^2 - f')/x - (1/(1+x) - f)/x^2, with f' = this function
        return (-1 / (1 + x) ** 2 - 2 * dlog1p_x(x)) / x

    def _eval_rewrite_as_log(self, x, **kwargs):
        return (1 / (1 + x) - sp.log(1 + x) / x) / x

    def _eval_is_real(self):
        return self.args[0].is_real


class powm1_x(sp.Function):
    r"""``((1 + x)**q − 1) / (q x)``, continued by 1 at x = 0 and by ``log1p_x`` at q = 0.

    The heading of a log-aesthetic span (ρ^α linear in arclength) is ``(L t/ρ_a) powm1_x(x t, 1 − 1/α)``
    with x = (ρ_b^α − ρ_a^α)/ρ_a^α; this form is finite on the circle x → 0.

    .. math:: \operatorname{powm1\_x}(x, q) = \sum_{j\ge1} \frac{1}{q}\binom{q}{j} x^{j-1}
    """

    nargs = 2

    @classmethod
    def eval(cls, x, q):
        if x.is_zero:
            return sp.Integer(1)
        if q.is_zero:
            return log1p_x(x)
        if x.is_Number and q.is_Number:
            return ((1 + x) ** q - 1) / (q * x)
        return None

    def fdiff(self, argindex=1):
        if argindex != 1:
            raise sp.ArgumentIndexError(self, argindex)
        return dpowm1_x(*self.args)

    def _eval_rewrite_as_log(self, x, q, **kwargs):
        return ((1 + x) ** q - 1) / (q * x)

    def _eval_is_real(self):
        return self.args[0].is_real


class dpowm1_x(sp.Function):
    r"""∂/∂x of :class:`powm1_x`: ``((1 + x)**(q − 1) − powm1_x(x, q)) / x``, (q − 1)/2 at x = 0."""

    nargs = 2

    @classmethod
    def eval(cls, x, q):
        if x.is_zero:
            return (q - 1) / 2
        if q.is_zero:
            return dlog1p_x(x)
        if x.is_Number and q.is_Number:
            return ((1 + x) ** (q - 1) - ((1 + x) ** q - 1) / (q * x)) / x
        return None

    def _eval_rewrite_as_log(self, x, q, **kwargs):
        return ((1 + x) ** (q - 1) - ((1 + x) ** q - 1) / (q * x)) / x


class expm1_x(sp.Function):
    r"""``(exp(y) − 1) / y``, continued by 1 at y = 0 (heading of Nielsen's spiral, α = 0)."""

    nargs = 1

    @classmethod
    def eval(cls, y):
        if y.is_zero:
            return sp.Integer(1)
        if y.is_Number:
            return (sp.exp(y) - 1) / y
        return None

    def fdiff(self, argindex=1):
        return dexpm1_x(self.args[0])

    def _eval_rewrite_as_log(self, y, **kwargs):
        return (sp.exp(y) - 1) / y

    def _eval_is_real(self):
        return self.args[0].is_real


class dexpm1_x(sp.Function):
    r"""Derivative of :class:`expm1_x`: ``(exp(y) − expm1_x(y)) / y``, 1/2 at y = 0."""

    nargs = 1

    @classmethod
    def eval(cls, y):
        if y.is_zero:
            return sp.Rational(1, 2)
        if y.is_Number:
            return (sp.exp(y) - (sp.exp(y) - 1) / y) / y
        return None

    def _eval_rewrite_as_log(self, y, **kwargs):
        return (sp.exp(y) - (sp.exp(y) - 1) / y) / y


class logdiv(sp.Function):
    r"""``log(b/a) / (b − a)`` for a, b of one sign, continued by ``1/a`` at b = a.

    The log spiral's heading over a fraction t of a span is ``L t · logdiv(ρ_a, ρ(t))`` (eq. (6)).
    With two arguments it stays accurate when ρ_b/ρ_a is far from 1 — a one-argument form
    ``log1p(x)/x`` with x = Δρ/ρ_a loses digits forming x near −1, i.e. near a corner where ρ → 0.
    """

    nargs = 2

    @classmethod
    def eval(cls, a, b):
        if (a - b).is_zero:
            return 1 / a
        if a.is_Number and b.is_Number:
            return sp.log(b / a) / (b - a)
        return None

    def fdiff(self, argindex=1):
        a, b = self.args
        if argindex == 1:
            return dlogdiv_a(a, b)
        if argindex == 2:
            return dlogdiv_b(a, b)
        raise sp.ArgumentIndexError(self, argindex)

    def _eval_rewrite_as_log(self, a, b, **kwargs):
        return sp.log(b / a) / (b - a)

    def _eval_is_real(self):
        return self.args[0].is_real and self.args[1].is_real


class dlogdiv_a(sp.Function):
    r"""∂/∂a of :class:`logdiv`: ``(logdiv(a, b) − 1/a)/(b − a)``, −1/(2a²) at b = a."""

    nargs = 2

    @classmethod
    def eval(cls, a, b):
        if (a - b).is_zero:
            return -1 / (2 * a**2)
        return None

    def _eval_rewrite_as_log(self, a, b, **kwargs):
        return (sp.log(b / a) / (b - a) - 1 / a) / (b - a)


class dlogdiv_b(sp.Function):
    r"""∂/∂b of :class:`logdiv`: ``(1/b − logdiv(a, b))/(b − a)``, −1/(2a²) at b = a."""

    nargs = 2

    @classmethod
    def eval(cls, a, b):
        if (a - b).is_zero:
            return -1 / (2 * a**2)
        return None

    def _eval_rewrite_as_log(self, a, b, **kwargs):
        return (1 / b - sp.log(b / a) / (b - a)) / (b - a)


class _ClothoidMoment(sp.Function):
    r"""One real part of the clothoid moment M_n(b, c) = ∫_0^1 t^n e^{i(bt + ct²/2)} dt.

    ``clothoid_cos<n>(b, c)`` = ∫ t^n cos φ dt, ``clothoid_sin<n>(b, c)`` = ∫ t^n sin φ dt.  The canonical
    chord of a clothoid span is L (cos0, sin0)(κ_a L, (κ_b − κ_a) L); the derivatives follow from
    ∂φ/∂b = t, ∂φ/∂c = t²/2 (numeric forms: :mod:`symspiral.special.fresnel`, n ≤ 2).
    """

    nargs = 2
    _n = 0
    _part = "cos"

    @classmethod
    def eval(cls, b, c):
        if b.is_zero and c.is_zero:  # the straight line
            return sp.Rational(1, cls._n + 1) if cls._part == "cos" else sp.Integer(0)
        nb, nc = sp.expand(b), sp.expand(c)  # one canonical form of the arguments, so that equal
        if nb != b or nc != c:  # calls are recognised (and evaluated once) by the kernels
            return cls(nb, nc)
        return None

    def fdiff(self, argindex=1):
        b, c = self.args
        if argindex not in (1, 2):
            raise sp.ArgumentIndexError(self, argindex)
        k = self._n + argindex  # d/db brings t, d/dc brings t²/2
        scale = 1 if argindex == 1 else sp.Rational(1, 2)
        if self._part == "cos":
            return -scale * clothoid_moment(k, "sin")(b, c)
        return scale * clothoid_moment(k, "cos")(b, c)

    def _eval_rewrite_as_log(self, b, c, **kwargs):  # plain(): the defining integral
        t = sp.Dummy("t")
        f = sp.cos if self._part == "cos" else sp.sin
        return sp.Integral(t**self._n * f(b * t + c * t**2 / 2), (t, 0, 1))

    def _eval_evalf(self, prec):
        import mpmath as mp

        from ..special.fresnel import mp_clothoid_moments

        if self._n > 2:
            return self._eval_rewrite_as_log(*self.args).evalf(prec_to_dps(prec))
        with mp.workprec(prec):
            v = mp_clothoid_moments(*(mp.mpf(a.evalf(prec_to_dps(prec) + 5)) for a in self.args))[self._n]
            return sp.Float(v.real if self._part == "cos" else v.imag, prec_to_dps(prec))

    def _eval_is_real(self):
        return self.args[0].is_real and self.args[1].is_real


def prec_to_dps(prec: int) -> int:
    return max(1, int(round(int(prec) / 3.3219280948873626) - 1))


_MOMENT_CLASSES: dict = {}


def clothoid_moment(n: int, part: str):
    """The sympy function ``clothoid_<part><n>`` (part "cos" or "sin"), created once."""
    key = (int(n), part)
    if key not in _MOMENT_CLASSES:
        _MOMENT_CLASSES[key] = type(f"clothoid_{part}{int(n)}", (_ClothoidMoment,), {"_n": int(n), "_part": part})
    return _MOMENT_CLASSES[key]


#: the six with numeric twins: Re/Im of M_0, M_1, M_2 (chord and Jacobian of a clothoid span)
CLOTHOID_MOMENTS = tuple(clothoid_moment(n, p) for n in range(3) for p in ("cos", "sin"))


#: every stable special function, by name (code generation registers their numeric twins)
SPECIAL_FUNCTIONS = (log1p_x, dlog1p_x, powm1_x, dpowm1_x, expm1_x, dexpm1_x, logdiv, dlogdiv_a, dlogdiv_b,
                     *CLOTHOID_MOMENTS)


def plain(expr):
    """Replace the stable special functions by their defining formulas."""
    for f in SPECIAL_FUNCTIONS + tuple(_MOMENT_CLASSES.values()):
        expr = expr.replace(f, lambda *args, f=f: f(*args)._eval_rewrite_as_log(*args))
    return expr
