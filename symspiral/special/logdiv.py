r"""``logdiv(a, b) = log(b/a)/(b − a)`` for a, b of one sign (1/a at b = a), and its two derivatives.

The log spiral's heading over a fraction t of a span is ``L t · logdiv(ρ_a, ρ(t))`` (Kuroda et al.
1998, eq. (6)).  With two arguments it stays accurate when ρ_b/ρ_a is far from 1, where a
one-argument ``log1p(x)/x`` with x = Δρ/ρ_a would lose digits forming x near −1 (a corner, ρ → 0).
Near b = a (|b/a − 1| < 1/2) all three go through :mod:`.log1p` of the exact difference
x = (b − a)/a: ``logdiv = log1p_x(x)/a``, ``∂_a = −log1p_x(x)/a² − dlog1p_x(x) b/a³``,
``∂_b = dlog1p_x(x)/a²``; elsewhere the formulas.  The enclosures use the same identities with the
enclosures of :mod:`.log1p`.  In C the three are also one call (``symspiral_logdiv3``) when a kernel
needs them on equal arguments.
"""

from __future__ import annotations

import numpy as np

from ._forms import guarded_dps, log_samples, sympy_function
from .log1p import (arb_dlog1p_x, arb_log1p_x, dlog1p_x, iv_dlog1p_x, iv_log1p_x, log1p_x, se_dlog1p_x,
                    se_log1p_x)
from .record import FusedGroup, SpecialFunction

__all__ = ["logdiv", "dlogdiv_a", "dlogdiv_b", "mp_logdiv", "mp_dlogdiv_a", "mp_dlogdiv_b"]

CUT = 0.5  # |b/a − 1| below: through log1p_x of (b − a)/a


def _near(a, b):
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    r = b / a
    near = np.abs(r - 1.0) < CUT
    return a, b, r, near, np.where(near, (b - a) / a, 0.0)


def logdiv(a, b):
    """``log(b/a)/(b − a)`` (1/a at b = a)."""
    a, b, r, near, x = _near(a, b)
    with np.errstate(all="ignore"):
        far = np.log(r) / (b - a)
    return np.where(near, log1p_x(x) / a, far)


def dlogdiv_a(a, b):
    """∂/∂a of :func:`logdiv`."""
    a, b, r, near, x = _near(a, b)
    with np.errstate(all="ignore"):
        far = (np.log(r) / (b - a) - 1.0 / a) / (b - a)
    return np.where(near, -log1p_x(x) / a**2 - dlog1p_x(x) * r / a**2, far)


def dlogdiv_b(a, b):
    """∂/∂b of :func:`logdiv`."""
    a, b, r, near, x = _near(a, b)
    with np.errstate(all="ignore"):
        far = (1.0 / b - np.log(r) / (b - a)) / (b - a)
    return np.where(near, dlog1p_x(x) / a**2, far)


def mp_logdiv(a, b):
    import mpmath as mp

    a, b = mp.mpmathify(a), mp.mpmathify(b)
    # log1p of the exact difference: log(b/a) would round b/a first and lose the digits of b − a
    return 1 / a if a == b else mp.log1p((b - a) / a) / (b - a)


def _mp_guarded(f, a, b):
    import mpmath as mp

    a, b = mp.mpmathify(a), mp.mpmathify(b)
    with mp.workdps(guarded_dps((b - a) / a)):
        return +f(a, b)


def mp_dlogdiv_a(a, b):
    import mpmath as mp

    if mp.mpmathify(a) == mp.mpmathify(b):
        return -1 / (2 * mp.mpmathify(a) ** 2)
    return _mp_guarded(lambda a, b: (mp.log(b / a) / (b - a) - 1 / a) / (b - a), a, b)


def mp_dlogdiv_b(a, b):
    import mpmath as mp

    if mp.mpmathify(a) == mp.mpmathify(b):
        return -1 / (2 * mp.mpmathify(a) ** 2)
    return _mp_guarded(lambda a, b: (1 / b - mp.log(b / a) / (b - a)) / (b - a), a, b)


C_LOGDIV = f"""static inline double logdiv(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < {CUT!r}) return log1p_x((b - a) / a) / a;
    return log(r) / (b - a);
}}
"""
C_DLOGDIV_A = f"""static inline double dlogdiv_a(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < {CUT!r}) {{
        double x = (b - a) / a;
        return -log1p_x(x) / (a * a) - dlog1p_x(x) * r / (a * a);
    }}
    return (log(r) / (b - a) - 1.0 / a) / (b - a);
}}
"""
C_DLOGDIV_B = f"""static inline double dlogdiv_b(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < {CUT!r}) return dlog1p_x((b - a) / a) / (a * a);
    return (1.0 / b - log(r) / (b - a)) / (b - a);
}}
"""
C_LOGDIV3 = f"""/* logdiv, dlogdiv_a, dlogdiv_b at once: the same branches and expressions as the three above */
static inline void symspiral_logdiv3(double a, double b, double *v, double *da, double *db) {{
    double r = b / a;
    if (fabs(r - 1.0) < {CUT!r}) {{
        double x = (b - a) / a;
        double l = log1p_x(x), d = dlog1p_x(x);
        *v = l / a;
        *da = -l / (a * a) - d * r / (a * a);
        *db = d / (a * a);
        return;
    }}
    double lg = log(r);
    *v = lg / (b - a);
    *da = (lg / (b - a) - 1.0 / a) / (b - a);
    *db = (1.0 / b - lg / (b - a)) / (b - a);
}}
"""


def se_logdiv(a, b):
    import symengine as se

    from ._forms import se_switch

    return se_switch(se_log1p_x((b - a) / a) / a, b / a - 1, se.log(b / a) / (b - a))


def se_dlogdiv_a(a, b):
    import symengine as se

    from ._forms import se_switch

    x = (b - a) / a
    return se_switch(-se_log1p_x(x) / a**2 - se_dlog1p_x(x) * (b / a) / a**2, b / a - 1,
                     (se.log(b / a) / (b - a) - 1 / a) / (b - a))


def se_dlogdiv_b(a, b):
    import symengine as se

    from ._forms import se_switch

    return se_switch(se_dlog1p_x((b - a) / a) / a**2, b / a - 1, (1 / b - se.log(b / a) / (b - a)) / (b - a))


def iv_logdiv(a, b):
    """Enclosure of ``log(b/a)/(b − a)`` as ``log1p_x(x)/a``, x = (b − a)/a."""
    from mpmath import iv

    a, b = iv.mpf(a), iv.mpf(b)
    return iv_log1p_x((b - a) / a) / a


def iv_dlogdiv_a(a, b):
    """Enclosure of ∂/∂a logdiv(a, b) = −log1p_x(x)/a² − dlog1p_x(x) b/a³, x = (b − a)/a."""
    from mpmath import iv

    a, b = iv.mpf(a), iv.mpf(b)
    x = (b - a) / a
    return -iv_log1p_x(x) / a**2 - iv_dlog1p_x(x) * b / a**3


def iv_dlogdiv_b(a, b):
    """Enclosure of ∂/∂b logdiv(a, b) = dlog1p_x(x)/a², x = (b − a)/a."""
    from mpmath import iv

    a, b = iv.mpf(a), iv.mpf(b)
    return iv_dlog1p_x((b - a) / a) / a**2


def arb_logdiv(a, b):
    return arb_log1p_x((b - a) / a) / a


def arb_dlogdiv_a(a, b):
    x = (b - a) / a
    return -arb_log1p_x(x) / a**2 - arb_dlog1p_x(x) * b / a**3


def arb_dlogdiv_b(a, b):
    return arb_dlog1p_x((b - a) / a) / a**2


def _def_logdiv(a, b):
    import sympy as sp

    return sp.log(b / a) / (b - a)


def _def_da(a, b):
    import sympy as sp

    return (sp.log(b / a) / (b - a) - 1 / a) / (b - a)


def _def_db(a, b):
    import sympy as sp

    return (1 / b - sp.log(b / a) / (b - a)) / (b - a)


def _samples():
    """b = a(1 + x) over x from near −1 to 20 (both sides of b = a down to 1e-15), a of both signs."""
    x = log_samples(-15, np.log10(0.95), 30)
    x = np.concatenate([x, [0.4999, 0.5001, -0.4999, -0.5001, 3.0, 20.0]])
    a = np.concatenate([np.full(len(x), 0.7), np.full(len(x), -2.5e3), np.full(len(x), 3e-4)])
    x = np.tile(x, 3)
    return a, a * (1.0 + x)


def _at_equal(value):
    def limit(a, b):
        return value(a) if (a - b).is_zero else None

    return limit


from .log1p import acb_dlog1p_x, acb_log1p_x  # noqa: E402


def acb_logdiv(a, b):
    """log(b/a)/(b − a) = log1p_x((b − a)/a)/a."""
    return acb_log1p_x((b - a) / a) / a


def acb_dlogdiv_a(a, b):
    x = (b - a) / a
    return -acb_log1p_x(x) / a**2 - acb_dlog1p_x(x) * b / a**3


def acb_dlogdiv_b(a, b):
    return acb_dlog1p_x((b - a) / a) / a**2


LOGDIV = SpecialFunction(
    name="logdiv", nargs=2, definition=_def_logdiv, numpy=logdiv, mpmath=mp_logdiv, c=C_LOGDIV,
    c_needs=("log1p_x",), limit=_at_equal(lambda a: 1 / a),
    derivatives=(lambda a, b: sympy_function("dlogdiv_a")(a, b), lambda a, b: sympy_function("dlogdiv_b")(a, b)),
    series_limit=CUT, symengine=se_logdiv, iv=iv_logdiv, arb=arb_logdiv, acb=acb_logdiv, samples=_samples,
    doc="log(b/a)/(b − a), 1/a at b = a")

DLOGDIV_A = SpecialFunction(
    name="dlogdiv_a", nargs=2, definition=_def_da, numpy=dlogdiv_a, mpmath=mp_dlogdiv_a, c=C_DLOGDIV_A,
    c_needs=("log1p_x", "dlog1p_x"), limit=_at_equal(lambda a: -1 / (2 * a**2)), series_limit=CUT,
    symengine=se_dlogdiv_a, iv=iv_dlogdiv_a, arb=arb_dlogdiv_a, acb=acb_dlogdiv_a, samples=_samples, real=False,
    doc="∂/∂a logdiv")

DLOGDIV_B = SpecialFunction(
    name="dlogdiv_b", nargs=2, definition=_def_db, numpy=dlogdiv_b, mpmath=mp_dlogdiv_b, c=C_DLOGDIV_B,
    c_needs=("log1p_x", "dlog1p_x"), limit=_at_equal(lambda a: -1 / (2 * a**2)), series_limit=CUT,
    symengine=se_dlogdiv_b, iv=iv_dlogdiv_b, arb=arb_dlogdiv_b, acb=acb_dlogdiv_b, samples=_samples, real=False,
    doc="∂/∂b logdiv")

LOGDIV3 = FusedGroup(("logdiv", "dlogdiv_a", "dlogdiv_b"), "symspiral_logdiv3", "ld", C_LOGDIV3)

#: registered by :mod:`.registry`, in this order
RECORDS = (LOGDIV, DLOGDIV_A, DLOGDIV_B)
FUSED = (LOGDIV3,)
