"""The double-precision and mpmath forms of the stable special functions (numpy, vectorised).

Each function is declared once, as a record in :mod:`symspiral.special` (with its sympy definition,
series, C, symengine and interval forms); this module re-exports the numpy and mpmath forms of the
built-in ones by name, for numeric code that wants them without the registry.
"""

from __future__ import annotations

from ..special.expm1 import dexpm1_x, expm1_x, mp_dexpm1_x, mp_expm1_x
from ..special.log1p import dlog1p_x, log1p_x, mp_dlog1p_x, mp_log1p_x
from ..special.logdiv import dlogdiv_a, dlogdiv_b, logdiv, mp_dlogdiv_a, mp_dlogdiv_b, mp_logdiv
from ..special.powm1 import dpowm1_x, mp_dpowm1_x, mp_powm1_x, powm1_x

__all__ = ["log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x", "expm1_x", "dexpm1_x", "logdiv", "dlogdiv_a", "dlogdiv_b",
           "mp_log1p_x", "mp_dlog1p_x", "mp_powm1_x", "mp_dpowm1_x", "mp_expm1_x", "mp_dexpm1_x", "mp_logdiv",
           "mp_dlogdiv_a", "mp_dlogdiv_b"]
