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

__all__ = ["log1p_x", "dlog1p_x"]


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
