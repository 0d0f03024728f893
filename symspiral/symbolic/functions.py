"""Special functions with a removable singularity, as sympy functions made from their records.

Each function is declared once, as a record in :mod:`symspiral.special` (its defining formula, the
value at the removable singularity, its derivatives and every numeric and interval form); its sympy
class is made from that record (:func:`function_of`, in ``special/_sympy_classes.py``) and named here,
so ``log1p_x(x)`` evaluates to 1 at x = 0, differentiates to ``dlog1p_x(x)``, and ``rewrite(sp.log)``
(or :func:`plain`) gives the defining formula.  ``log1p_x(x) = log(1 + x)/x`` turns the log-spiral heading
``(L / Δρ) log(ρ_b / ρ_a)`` into a form finite on the circle (Kuroda et al. 1998, eqs. (6), (10)).
"""

from __future__ import annotations

from ..special._sympy_classes import (MOMENT_CLASSES as _MOMENT_CLASSES, clothoid_moment, function_named, function_of,
                                      prec_to_dps, special_functions)  # noqa: F401  (prec_to_dps: its former path)

__all__ = ["log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x", "expm1_x", "dexpm1_x", "logdiv", "dlogdiv_a", "dlogdiv_b",
           "atan_sqrt_x", "datan_sqrt_x",
           "clothoid_moment", "CLOTHOID_MOMENTS", "SPECIAL_FUNCTIONS", "function_of", "function_named",
           "special_functions", "plain"]


#: the six with numeric twins: Re/Im of M_0, M_1, M_2 (chord and Jacobian of a clothoid span)
CLOTHOID_MOMENTS = tuple(clothoid_moment(n, p) for n in range(3) for p in ("cos", "sin"))

log1p_x = function_named("log1p_x")
dlog1p_x = function_named("dlog1p_x")
powm1_x = function_named("powm1_x")
dpowm1_x = function_named("dpowm1_x")
expm1_x = function_named("expm1_x")
dexpm1_x = function_named("dexpm1_x")
logdiv = function_named("logdiv")
dlogdiv_a = function_named("dlogdiv_a")
dlogdiv_b = function_named("dlogdiv_b")
atan_sqrt_x = function_named("atan_sqrt_x")
datan_sqrt_x = function_named("datan_sqrt_x")

#: the built-in stable special functions (code generation reads the registry, which may hold more)
SPECIAL_FUNCTIONS = (log1p_x, dlog1p_x, powm1_x, dpowm1_x, expm1_x, dexpm1_x, logdiv, dlogdiv_a, dlogdiv_b,
                     atan_sqrt_x, datan_sqrt_x, *CLOTHOID_MOMENTS)


def plain(expr):
    """Replace the stable special functions by their defining formulas."""
    for f in special_functions() + tuple(_MOMENT_CLASSES.values()):
        expr = expr.replace(f, lambda *args, f=f: f(*args)._eval_rewrite_as_log(*args))
    return expr
